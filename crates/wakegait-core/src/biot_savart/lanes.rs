//! SIMD lanes of the direct kernels: the operations the kernel body needs on a vector of N
//! targets, written once for f64 (N = 8) and f32 (N = 16), and the portable fallback.
//!
//! Conventions: the targets are the lanes, one segment's constants are broadcast to all of
//! them, so a target's sum runs in segment order with no horizontal reduction (DESIGN.md §6).
//! Every lane is computed independently by the same instruction sequence: a target's result
//! does not depend on its lane. The AVX-512 implementations live in `avx512_f64` and
//! `avx512_f32` (only their intrinsics and their precision's refinement of 1/√x, 1/x and
//! 1 − e^{−x} differ); [`Scalar`] is the fallback on other CPUs: plain arrays, unfused
//! multiply-adds, exact 1/√x and 1/x, and the standard library's `exp_m1`, so it agrees with
//! the vector path to a few ulp per interaction (not bitwise).

use std::ops::{Add, Div, Mul, Sub};

/// A floating-point element type of the kernels (f64 or f32).
pub(crate) trait Real:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
{
    /// 0.
    const ZERO: Self;
    /// 1.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))] // used by the AVX-512 Cody–Waite exp
    const ONE: Self;
    /// √self, correctly rounded.
    fn sqrt(self) -> Self;
    /// 1/√self (correctly rounded square root, then one division).
    fn rsqrt(self) -> Self;
    /// 1/self.
    fn recip(self) -> Self;
    /// Above this, 1 − e^{−x} via `exp_m1` is exactly 1.0 (the kernels' X_FAST: 40 in f64,
    /// 18 in f32; checked by the unit tests below).
    const ONE_MINUS_EXP_IS_ONE: Self;
    /// 1 − e^{−self}, via `exp_m1` (exactly 1.0 above [`Real::ONE_MINUS_EXP_IS_ONE`], without
    /// the call).
    fn one_minus_exp_neg(self) -> Self;
    /// IEEE max (NaN-ignoring, as `f64::max`).
    fn max(self, b: Self) -> Self;
    /// IEEE min (NaN-ignoring, as `f64::min`).
    fn min(self, b: Self) -> Self;
    /// Exact conversion to f64.
    fn to_f64(self) -> f64;
}

macro_rules! impl_real {
    ($t:ty, $one_above:expr) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const ONE_MINUS_EXP_IS_ONE: Self = $one_above;
            #[inline(always)]
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            #[inline(always)]
            fn rsqrt(self) -> Self {
                1.0 / <$t>::sqrt(self)
            }
            #[inline(always)]
            fn recip(self) -> Self {
                1.0 / self
            }
            #[inline(always)]
            fn one_minus_exp_neg(self) -> Self {
                // The same bits as the call (tests below), a branch instead of a libm call per
                // lane outside the core (the scalar path skips the exponential per lane, the
                // vector paths per vector).
                if self > Self::ONE_MINUS_EXP_IS_ONE {
                    1.0
                } else {
                    -(-self).exp_m1()
                }
            }
            #[inline(always)]
            fn max(self, b: Self) -> Self {
                <$t>::max(self, b)
            }
            #[inline(always)]
            fn min(self, b: Self) -> Self {
                <$t>::min(self, b)
            }
            #[inline(always)]
            fn to_f64(self) -> f64 {
                f64::from(self)
            }
        }
    };
}
impl_real!(f64, super::X_FAST);
impl_real!(f32, super::kernel_f32::X_FAST);

/// The operations the kernel body needs on a vector of `N` elements of `T`.
pub(crate) trait Lanes<T: Real, const N: usize>: Copy {
    /// All lanes = `x`.
    fn splat(x: T) -> Self;
    /// All lanes 0.
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(T::ZERO)
    }
    /// Unaligned load.
    fn load(x: &[T; N]) -> Self;
    /// Unaligned store.
    fn store(self, out: &mut [T; N]);
    /// `acc += self`, lane by lane, in f64 (exact conversion, one f64 rounding).
    fn add_to_f64(self, acc: &mut [f64; N]);
    /// self + b
    fn add(self, b: Self) -> Self;
    /// self − b
    fn sub(self, b: Self) -> Self;
    /// self · b
    fn mul(self, b: Self) -> Self;
    /// self·b + c
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// self·b − c
    fn mul_sub(self, b: Self, c: Self) -> Self;
    /// c − self·b
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))] // used by the AVX-512 paths
    fn neg_mul_add(self, b: Self, c: Self) -> Self;
    /// Lane-wise max.
    fn max(self, b: Self) -> Self;
    /// Lane-wise min.
    fn min(self, b: Self) -> Self;
    /// √self for self ≥ 0 (correctly rounded on the pulp and scalar paths; the default, used
    /// by no path, is self·rsqrt(self)).
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.mul(self.rsqrt())
    }
    /// self / b (correctly rounded on the pulp and scalar paths; the default, used by no path,
    /// is self·recip(b)).
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        self.mul(b.recip())
    }
    /// 1/√self for self > 0 normal.
    fn rsqrt(self) -> Self;
    /// 1/self for self > 0 normal.
    fn recip(self) -> Self;
    /// 1 − e^{−self} for 0 ≤ self ≤ the precision's X_MAX, accurate relative to the result.
    fn one_minus_exp_neg(self) -> Self;
    /// `a` where self > thr, else 0.
    fn keep_gt(self, thr: Self, a: Self) -> Self;
    /// `a` where self > thr, else `b`.
    fn select_gt(self, thr: Self, a: Self, b: Self) -> Self;
    /// True if every lane of self is > thr.
    fn all_gt(self, thr: Self) -> bool;
}

/// Portable fallback: plain arrays, scalar operations.
#[derive(Clone, Copy)]
pub(crate) struct Scalar<T, const N: usize>(pub(crate) [T; N]);

impl<T: Real, const N: usize> Scalar<T, N> {
    #[inline(always)]
    fn map2(self, b: Self, f: impl Fn(T, T) -> T) -> Self {
        Scalar(std::array::from_fn(|l| f(self.0[l], b.0[l])))
    }
    #[inline(always)]
    fn map(self, f: impl Fn(T) -> T) -> Self {
        Scalar(self.0.map(f))
    }
}

impl<T: Real, const N: usize> Lanes<T, N> for Scalar<T, N> {
    #[inline(always)]
    fn splat(x: T) -> Self {
        Scalar([x; N])
    }
    #[inline(always)]
    fn load(x: &[T; N]) -> Self {
        Scalar(*x)
    }
    #[inline(always)]
    fn store(self, out: &mut [T; N]) {
        *out = self.0;
    }
    #[inline(always)]
    fn add_to_f64(self, acc: &mut [f64; N]) {
        for (a, &v) in acc.iter_mut().zip(self.0.iter()) {
            *a += v.to_f64();
        }
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        self.map2(b, |x, y| x + y)
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        self.map2(b, |x, y| x - y)
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        self.map2(b, |x, y| x * y)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Scalar(std::array::from_fn(|l| self.0[l] * b.0[l] + c.0[l]))
    }
    #[inline(always)]
    fn mul_sub(self, b: Self, c: Self) -> Self {
        Scalar(std::array::from_fn(|l| self.0[l] * b.0[l] - c.0[l]))
    }
    #[inline(always)]
    fn neg_mul_add(self, b: Self, c: Self) -> Self {
        Scalar(std::array::from_fn(|l| c.0[l] - self.0[l] * b.0[l]))
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        self.map2(b, T::max)
    }
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        self.map2(b, T::min)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(T::sqrt)
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        self.map2(b, |x, y| x / y)
    }
    #[inline(always)]
    fn rsqrt(self) -> Self {
        self.map(T::rsqrt)
    }
    #[inline(always)]
    fn recip(self) -> Self {
        self.map(T::recip)
    }
    #[inline(always)]
    fn one_minus_exp_neg(self) -> Self {
        self.map(T::one_minus_exp_neg)
    }
    #[inline(always)]
    fn keep_gt(self, thr: Self, a: Self) -> Self {
        Scalar(std::array::from_fn(|l| {
            if self.0[l] > thr.0[l] {
                a.0[l]
            } else {
                T::ZERO
            }
        }))
    }
    #[inline(always)]
    fn select_gt(self, thr: Self, a: Self, b: Self) -> Self {
        Scalar(std::array::from_fn(|l| {
            if self.0[l] > thr.0[l] { a.0[l] } else { b.0[l] }
        }))
    }
    #[inline(always)]
    fn all_gt(self, thr: Self) -> bool {
        self.0.iter().zip(thr.0.iter()).all(|(x, t)| x > t)
    }
}

/// Vector lanes (AVX-512, and pulp's in `pulp_lanes`) that evaluate 1 − e^{−x} by Cody–Waite reduction (Cody & Waite 1980,
/// *Software Manual for the Elementary Functions*, ch. 6): −x = k ln2 + r with k = round(−x
/// log₂e) and |r| ≤ ln2/2, ln2 = `LN2_HI` + `LN2_LO` split so that k·`LN2_HI` is exact; then
/// e^{−x} − 1 = 2^k expm1(r) + 2^k − 1, i.e. 1 − e^{−x} = (1 − 2^k) − 2^k expm1(r), accurate
/// relative to itself for small x. Each precision gives its split and its polynomial.
pub(crate) trait CodyWaite<T: Real, const N: usize>: Lanes<T, N> {
    /// log₂e.
    const LOG2E: T;
    /// Leading bits of ln 2.
    const LN2_HI: T;
    /// ln 2 − `LN2_HI`.
    const LN2_LO: T;
    /// Round to the nearest integer (ties to even).
    fn round_nearest(self) -> Self;
    /// 2^self for integral self (`vscalef`, or exponent bits in `pulp_lanes`).
    fn exp2_int(self) -> Self;
    /// expm1(r) for |r| ≤ ln2/2.
    fn expm1_reduced(r: Self) -> Self;
}

/// 1/(i+1)!, i = 0..12: the Taylor coefficients of expm1(r)/r (each a correctly rounded f64
/// division of exact operands; `as f32` of the first seven equals the f32 divisions bitwise).
pub(crate) const INV_FACTORIALS: [f64; 12] = [
    1.0,
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362880.0,
    1.0 / 3628800.0,
    1.0 / 39916800.0,
    1.0 / 479001600.0,
];

/// `round_nearest` and `exp2_int` of [`CodyWaite`] for the AVX-512 wrapper `$z` (one
/// instruction each: `roundscale` to the nearest integer, `scalef(1, k)` = 2^k).
#[cfg(target_arch = "x86_64")]
macro_rules! avx512_cody_waite_ops {
    ($z:ident, $roundscale:ident, $scalef:ident, $set1:ident) => {
        #[inline(always)]
        fn round_nearest(self) -> Self {
            $z(unsafe { $roundscale::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(self.0) })
        }
        #[inline(always)]
        fn exp2_int(self) -> Self {
            $z(unsafe { $scalef($set1(1.0), self.0) })
        }
    };
}
#[cfg(target_arch = "x86_64")]
pub(crate) use avx512_cody_waite_ops;

/// 1 − e^{−x} for 0 ≤ x ≤ the precision's X_MAX (see [`CodyWaite`]).
#[inline(always)]
pub(crate) fn one_minus_exp_neg_cw<T: Real, const N: usize, V: CodyWaite<T, N>>(x: V) -> V {
    let z = V::zero().sub(x);
    let k = z.mul(V::splat(V::LOG2E)).round_nearest();
    let r = k.neg_mul_add(V::splat(V::LN2_HI), z);
    let r = k.neg_mul_add(V::splat(V::LN2_LO), r);
    let p = V::expm1_reduced(r);
    let two_k = k.exp2_int();
    two_k.neg_mul_add(p, V::splat(T::ONE).sub(two_k))
}

/// The lane operations that are one AVX-512 instruction each, for a wrapper `$z` of the
/// vector type: `$t` the element type, `$n` the lane count, `$full` the all-lanes mask, then
/// the intrinsics (`_pd` or `_ps` forms). Expands to associated items of `impl Lanes`; the
/// refinements (`rsqrt`, `recip`, `one_minus_exp_neg`) and `add_to_f64` are written per
/// precision.
///
/// SAFETY (of the expansion): a wrapper value only exists inside functions compiled with
/// `#[target_feature(enable = "avx512f")]`, which are only called after run-time detection,
/// and every method is inlined into them; loads and stores go through `&[T; N]` of exactly one
/// vector.
#[cfg(target_arch = "x86_64")]
macro_rules! avx512_simple_ops {
    (
        $z:ident, $t:ty, $n:literal, $full:expr,
        $set1:ident, $loadu:ident, $storeu:ident, $add:ident, $sub:ident, $mul:ident,
        $fmadd:ident, $fmsub:ident, $fnmadd:ident, $max:ident, $min:ident, $cmp:ident,
        $maskz_mov:ident, $blend:ident
    ) => {
        #[inline(always)]
        fn splat(x: $t) -> Self {
            $z(unsafe { $set1(x) })
        }
        #[inline(always)]
        fn load(x: &[$t; $n]) -> Self {
            $z(unsafe { $loadu(x.as_ptr()) })
        }
        #[inline(always)]
        fn store(self, out: &mut [$t; $n]) {
            unsafe { $storeu(out.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn add(self, b: Self) -> Self {
            $z(unsafe { $add(self.0, b.0) })
        }
        #[inline(always)]
        fn sub(self, b: Self) -> Self {
            $z(unsafe { $sub(self.0, b.0) })
        }
        #[inline(always)]
        fn mul(self, b: Self) -> Self {
            $z(unsafe { $mul(self.0, b.0) })
        }
        #[inline(always)]
        fn mul_add(self, b: Self, c: Self) -> Self {
            $z(unsafe { $fmadd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn mul_sub(self, b: Self, c: Self) -> Self {
            $z(unsafe { $fmsub(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn neg_mul_add(self, b: Self, c: Self) -> Self {
            $z(unsafe { $fnmadd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn max(self, b: Self) -> Self {
            $z(unsafe { $max(self.0, b.0) })
        }
        #[inline(always)]
        fn min(self, b: Self) -> Self {
            $z(unsafe { $min(self.0, b.0) })
        }
        #[inline(always)]
        fn keep_gt(self, thr: Self, a: Self) -> Self {
            $z(unsafe { $maskz_mov($cmp::<_CMP_GT_OQ>(self.0, thr.0), a.0) })
        }
        #[inline(always)]
        fn select_gt(self, thr: Self, a: Self, b: Self) -> Self {
            $z(unsafe { $blend($cmp::<_CMP_GT_OQ>(self.0, thr.0), b.0, a.0) })
        }
        #[inline(always)]
        fn all_gt(self, thr: Self) -> bool {
            unsafe { $cmp::<_CMP_GT_OQ>(self.0, thr.0) == $full }
        }
    };
}
#[cfg(target_arch = "x86_64")]
pub(crate) use avx512_simple_ops;

#[cfg(test)]
mod tests {
    use super::Real;

    /// The per-lane shortcut of the scalar path changes no bit: `exp_m1` gives exactly −1
    /// above the threshold (every f32 in (18, 20], the clamp X_MAX; f64 on a fine grid of
    /// (40, 50] and its ends).
    #[test]
    fn one_minus_exp_is_exactly_one_above_the_threshold() {
        let mut x = f32::ONE_MINUS_EXP_IS_ONE.next_up();
        while x <= 20.0 {
            assert_eq!(-(-x).exp_m1(), 1.0, "f32 {x}");
            x = x.next_up();
        }
        let t = f64::ONE_MINUS_EXP_IS_ONE;
        for i in 0..=100_000 {
            let x = (t + 10.0 * f64::from(i) / 1e5).max(t.next_up());
            assert_eq!(-(-x).exp_m1(), 1.0, "f64 {x}");
        }
    }
}
