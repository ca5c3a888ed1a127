//! Lanes of the direct kernels on pulp's SIMD types (AVX2 + FMA `V3` on x86-64, `Neon` on
//! aarch64): one generic implementation of [`Lanes`] and [`CodyWaite`] over [`pulp::Simd`]
//! (DESIGN.md §6, "Vector paths").
//!
//! Written once for every pulp instruction set; the per-ISA part is [`Token`] (how to obtain
//! the zero-sized token inside a function compiled for that instruction set). The refinements
//! differ from AVX-512's (`avx512_f64`, `avx512_f32`), which have `rsqrt14`, `rcp14`,
//! `roundscale` and `scalef`:
//!
//! * 1/√x and 1/x are a correctly rounded square root and division (on Zen 3 `vsqrtpd` and
//!   `vdivpd` are not the bottleneck; an `rsqrt` estimate plus Newton measured no faster);
//! * round-to-nearest by adding and subtracting 1.5·2^52 (f32: 1.5·2^23), exact for |k| < 2^51;
//! * 2^k for integral k ∈ [−1022, 0] (f32: [−126, 0]) built in the exponent bits: f64 adds
//!   1.5·2^20 so that k lands in the low bits of the high 32-bit word, shifts the u32 lanes left
//!   by 20 (the low word is 0) and adds the bits of 1.0; f32 adds 1.5·2^23, shifts left by 23
//!   and adds the bits of 1.0. Exact: the same 2^k as `vscalef`.
//!
//! 1 − e^{−x} is then the same Cody–Waite reduction and Taylor polynomial as on AVX-512
//! ([`super::lanes::one_minus_exp_neg_cw`]), with fused multiply-adds, so the two paths agree
//! to the last bits of the polynomial (a few ulp).

use super::lanes::{CodyWaite, INV_FACTORIALS, Lanes, one_minus_exp_neg_cw};
use pulp::Simd;
use pulp::bytemuck;

/// A pulp instruction set whose token can be conjured inside a function compiled for it.
pub(crate) trait Token: Simd {
    /// The token.
    ///
    /// # Safety
    /// Only inside code that runs after the instruction set was detected (the dispatch in
    /// `kernel_f64`/`kernel_f32` checks [`crate::simd::simd_path`]).
    unsafe fn token() -> Self;
}

#[cfg(target_arch = "x86_64")]
impl Token for pulp::x86::V3 {
    #[inline(always)]
    unsafe fn token() -> Self {
        // SAFETY: see the trait.
        unsafe { pulp::x86::V3::new_unchecked() }
    }
}

#[cfg(target_arch = "aarch64")]
impl Token for pulp::aarch64::Neon {
    #[inline(always)]
    unsafe fn token() -> Self {
        // SAFETY: see the trait.
        unsafe { pulp::aarch64::Neon::new_unchecked() }
    }
}

#[inline(always)]
fn tok<S: Token>() -> S {
    // SAFETY: a `P64<S>`/`P32<S>` value only exists inside code dispatched to `S` (see
    // `Token::token`).
    unsafe { S::token() }
}

/// f64 lanes of instruction set `S` (N = `S::F64_LANES`).
#[derive(Clone, Copy)]
pub(crate) struct P64<S: Simd>(S::f64s);

/// f32 lanes of instruction set `S` (N = `S::F32_LANES`).
#[derive(Clone, Copy)]
pub(crate) struct P32<S: Simd>(S::f32s);

/// The simple lane operations, the same text for both precisions (`$w` the wrapper, `$t` the
/// element type, then pulp's operations of that precision).
macro_rules! pulp_simple_ops {
    ($w:ident, $t:ty, $splat:ident, $add:ident, $sub:ident, $mul:ident, $fma:ident,
     $nfma:ident, $max:ident, $min:ident, $gt:ident, $select:ident, $div:ident, $sqrt:ident, $le:ident, $first:ident) => {
        #[inline(always)]
        fn splat(x: $t) -> Self {
            $w(tok::<S>().$splat(x))
        }
        #[inline(always)]
        fn load(x: &[$t; N]) -> Self {
            $w(bytemuck::cast_slice::<$t, _>(x)[0])
        }
        #[inline(always)]
        fn store(self, out: &mut [$t; N]) {
            bytemuck::cast_slice_mut::<$t, _>(out)[0] = self.0;
        }
        #[inline(always)]
        fn add(self, b: Self) -> Self {
            $w(tok::<S>().$add(self.0, b.0))
        }
        #[inline(always)]
        fn sub(self, b: Self) -> Self {
            $w(tok::<S>().$sub(self.0, b.0))
        }
        #[inline(always)]
        fn mul(self, b: Self) -> Self {
            $w(tok::<S>().$mul(self.0, b.0))
        }
        #[inline(always)]
        fn mul_add(self, b: Self, c: Self) -> Self {
            $w(tok::<S>().$fma(self.0, b.0, c.0))
        }
        #[inline(always)]
        fn mul_sub(self, b: Self, c: Self) -> Self {
            let s = tok::<S>();
            $w(s.$fma(self.0, b.0, s.$sub(s.$splat(0.0), c.0)))
        }
        #[inline(always)]
        fn neg_mul_add(self, b: Self, c: Self) -> Self {
            $w(tok::<S>().$nfma(self.0, b.0, c.0))
        }
        #[inline(always)]
        fn max(self, b: Self) -> Self {
            $w(tok::<S>().$max(self.0, b.0))
        }
        #[inline(always)]
        fn min(self, b: Self) -> Self {
            $w(tok::<S>().$min(self.0, b.0))
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            $w(tok::<S>().$sqrt(self.0))
        }
        #[inline(always)]
        fn div(self, b: Self) -> Self {
            $w(tok::<S>().$div(self.0, b.0))
        }
        #[inline(always)]
        fn rsqrt(self) -> Self {
            let s = tok::<S>();
            $w(s.$div(s.$splat(1.0), s.$sqrt(self.0)))
        }
        #[inline(always)]
        fn recip(self) -> Self {
            let s = tok::<S>();
            $w(s.$div(s.$splat(1.0), self.0))
        }
        #[inline(always)]
        fn one_minus_exp_neg(self) -> Self {
            one_minus_exp_neg_cw::<$t, N, Self>(self)
        }
        #[inline(always)]
        fn keep_gt(self, thr: Self, a: Self) -> Self {
            let s = tok::<S>();
            $w(s.$select(s.$gt(self.0, thr.0), a.0, s.$splat(0.0)))
        }
        #[inline(always)]
        fn select_gt(self, thr: Self, a: Self, b: Self) -> Self {
            let s = tok::<S>();
            $w(s.$select(s.$gt(self.0, thr.0), a.0, b.0))
        }
        #[inline(always)]
        fn all_gt(self, thr: Self) -> bool {
            // No lane ≤ thr (a NaN lane counts as > thr here, unlike AVX-512's ordered
            // compare: it only changes whether the exponential is skipped, never a result).
            let s = tok::<S>();
            s.$first(s.$le(self.0, thr.0)) >= N
        }
    };
}

// `N` must equal the instruction set's lane count: `load`/`store` reinterpret `[T; N]` as one
// vector (bytemuck checks the size and panics on a mismatch, an internal bug).
impl<S: Token, const N: usize> Lanes<f64, N> for P64<S> {
    pulp_simple_ops!(
        P64,
        f64,
        splat_f64s,
        add_f64s,
        sub_f64s,
        mul_f64s,
        mul_add_f64s,
        negate_mul_add_f64s,
        max_f64s,
        min_f64s,
        greater_than_f64s,
        select_f64s,
        div_f64s,
        sqrt_f64s,
        less_than_or_equal_f64s,
        first_true_m64s
    );
    #[inline(always)]
    fn add_to_f64(self, acc: &mut [f64; N]) {
        let s = tok::<S>();
        let a = <Self as Lanes<f64, N>>::load(acc);
        <Self as Lanes<f64, N>>::store(P64(s.add_f64s(a.0, self.0)), acc);
    }
}

impl<S: Token, const N: usize> Lanes<f32, N> for P32<S> {
    pulp_simple_ops!(
        P32,
        f32,
        splat_f32s,
        add_f32s,
        sub_f32s,
        mul_f32s,
        mul_add_f32s,
        negate_mul_add_f32s,
        max_f32s,
        min_f32s,
        greater_than_f32s,
        select_f32s,
        div_f32s,
        sqrt_f32s,
        less_than_or_equal_f32s,
        first_true_m32s
    );
    #[inline(always)]
    fn add_to_f64(self, acc: &mut [f64; N]) {
        let mut v = [0f32; N];
        <Self as Lanes<f32, N>>::store(self, &mut v);
        for (a, x) in acc.iter_mut().zip(v) {
            *a += f64::from(x);
        }
    }
}

/// 1.5·2^52: adding and subtracting it rounds an f64 of magnitude < 2^51 to the nearest integer.
pub(crate) const ROUND_F64: f64 = 6_755_399_441_055_744.0;
/// 1.5·2^20: k + this has k (integral, |k| < 2^19) in the low bits of the high 32-bit word.
pub(crate) const EXP_SHIFT_F64: f64 = 1_572_864.0;
/// 1.5·2^23: rounds an f32 of magnitude < 2^22; k + this has k in the low 23 bits.
const ROUND_F32: f32 = 12_582_912.0;

impl<S: Token, const N: usize> CodyWaite<f64, N> for P64<S> {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000); // ln 2 to 32 bits
    const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76); // ln 2 − LN2_HI
    #[inline(always)]
    fn round_nearest(self) -> Self {
        let s = tok::<S>();
        let m = s.splat_f64s(ROUND_F64);
        P64(s.sub_f64s(s.add_f64s(self.0, m), m))
    }
    #[inline(always)]
    fn exp2_int(self) -> Self {
        let s = tok::<S>();
        let t = s.add_f64s(self.0, s.splat_f64s(EXP_SHIFT_F64));
        let u: S::u32s = bytemuck::cast(t);
        let u = s.wrapping_dyn_shl_u32s(u, s.splat_u32s(20));
        let v: S::u64s = bytemuck::cast(u);
        let v = s.add_u64s(v, s.splat_u64s(1.0f64.to_bits()));
        P64(bytemuck::cast(v))
    }
    #[inline(always)]
    fn expm1_reduced(r: Self) -> Self {
        expm1_f64::<Self, N>(r)
    }
}

impl<S: Token, const N: usize> CodyWaite<f32, N> for P32<S> {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = f32::from_bits(0x3F31_8000); // 0.693359375, a 9-bit head
    const LN2_LO: f32 = -2.121_944_4e-4; // ln 2 − LN2_HI
    #[inline(always)]
    fn round_nearest(self) -> Self {
        let s = tok::<S>();
        let m = s.splat_f32s(ROUND_F32);
        P32(s.sub_f32s(s.add_f32s(self.0, m), m))
    }
    #[inline(always)]
    fn exp2_int(self) -> Self {
        let s = tok::<S>();
        let t = s.add_f32s(self.0, s.splat_f32s(ROUND_F32));
        let u: S::u32s = bytemuck::cast(t);
        let u = s.wrapping_dyn_shl_u32s(u, s.splat_u32s(23));
        let u = s.add_u32s(u, s.splat_u32s(1.0f32.to_bits()));
        P32(bytemuck::cast(u))
    }
    #[inline(always)]
    fn expm1_reduced(r: Self) -> Self {
        expm1_f32::<Self, N>(r)
    }
}

/// expm1(r), |r| ≤ ln2/2: the degree-12 Taylor polynomial of the AVX-512 path by Estrin's
/// scheme (error < 2e-16 |r|, see `avx512_f64`).
#[inline(always)]
fn expm1_f64<V: Lanes<f64, N>, const N: usize>(r: V) -> V {
    let c = |i: usize| V::splat(INV_FACTORIALS[i]);
    let r2 = r.mul(r);
    let r4 = r2.mul(r2);
    let r8 = r4.mul(r4);
    let e0 = c(1).mul_add(r, c(0));
    let e1 = c(3).mul_add(r, c(2));
    let e2 = c(5).mul_add(r, c(4));
    let e3 = c(7).mul_add(r, c(6));
    let e4 = c(9).mul_add(r, c(8));
    let e5 = c(11).mul_add(r, c(10));
    let f0 = e1.mul_add(r2, e0);
    let f1 = e3.mul_add(r2, e2);
    let f2 = e5.mul_add(r2, e4);
    let q = f2.mul_add(r8, f1.mul_add(r4, f0));
    q.mul(r)
}

/// expm1(r), |r| ≤ ln2/2: the degree-7 Taylor polynomial of the AVX-512 path (truncation
/// < 1.5e-8 |r|, see `avx512_f32`).
#[inline(always)]
fn expm1_f32<V: Lanes<f32, N>, const N: usize>(r: V) -> V {
    let c = |i: usize| V::splat(INV_FACTORIALS[i] as f32);
    let r2 = r.mul(r);
    let r4 = r2.mul(r2);
    let e0 = c(1).mul_add(r, c(0));
    let e1 = c(3).mul_add(r, c(2));
    let e2 = c(5).mul_add(r, c(4));
    let f0 = e1.mul_add(r2, e0);
    let f1 = c(6).mul_add(r2, e2);
    let q = f1.mul_add(r4, f0);
    q.mul(r)
}
