//! The Gaussian-filament vorticity row loop in SIMD lanes: consecutive grid points
//! x_i = x0 + i·h_x of one grid row against one segment, N points per vector (f64: N = 4 on
//! AVX2 + FMA, pulp's `V3`; N = 2 on NEON, pulp's `Neon`), written once over [`pulp::Simd`]
//! (DESIGN.md §6 "Vector paths", §7). The scalar path keeps the scalar loop of
//! [`super::vorticity`] unchanged, bit for bit.
//!
//! Per lane, with ξ = (x − A)·t, ρ² = |x − A − ξt|², q = ρ²/σ², x₁ = −ξ/σ, x₂ = (ℓ − ξ)/σ
//! (the same operations in the same order as the scalar `GaussSegment::eval`, no fused
//! multiply-adds, so q, x₁, x₂ are bitwise the scalar ones), the kernel is
//!
//! ω/(Γ/(πσ²)) = e^{−q}·½[erf(x₂) − erf(x₁)] = `gauss_axial`(q, x₁, x₂):
//!
//! - x₁ ≥ 0: ½[E(x₁) − E(x₂)]; x₂ ≤ 0: ½[E(−x₂) − E(−x₁)]; else e^{−q} − ½[E(−x₁) + E(x₂)],
//!
//! with E(y) = e^{−q}·erfc(y) for y ≥ 0. Each lane takes E at u = |x₁| and v = |x₂| and the
//! three results are blended by the masks x₁ ≥ 0 and x₁ < 0 < x₂ (no per-lane branch).
//!
//! **E(y) in lanes** (W. J. Cody, Math. Comp. 23 (1969) 631–637, the ranges of
//! [`super::erf`]): E(y) = e^{−a}·F(y) with
//!
//! | range | a | F(y) |
//! |---|---|---|
//! | y ≤ 0.46875 | q | 1 − y·P(y²)/Q(y²) (Cody's erf) |
//! | 0.46875 < y ≤ 4 | q + y² | R₁(y) = P₁(y)/Q₁(y) |
//! | 4 < y < 26.543 | q + y² | (1/√π − s⁻¹·N(s)/D(s))/y, s = y², as one division (below) |
//! | y ≥ 26.543 | — | 0 (the scalar code's underflow of erfc) |
//!
//! and the factors F blended by the range masks. The polynomials are Cody's, evaluated by
//! Estrin's scheme with fused multiply-adds (a shorter dependency chain than the scalar
//! code's Horner scheme, which bounds the vector loop's speed; every coefficient and argument
//! is positive, so both are within a few ulp of the exact value and of each other). A range's polynomial is evaluated only when
//! some lane of the vector is in it (a branch per vector, not per lane: which ranges are
//! evaluated changes the speed, never a lane's value, as the kernels' `all_gt`). The tail
//! multiplies Cody's numerator and denominator in w = 1/y² by s⁵ (s = y², y clamped to the
//! range), N(s) = P₅ + P₀s + … + P₄s⁵, D(s) = 1 + Q₀s + … + Q₄s⁵, all coefficients positive
//! (no cancellation in Horner's scheme), and F = (1/√π·sD − N)/(sD·y): one division instead of
//! the scalar code's three, a few ulp from it. The tail's values are below 1.6e−8·e^{−q}, so
//! they never dominate a cancellation.
//!
//! **e^{−a} in lanes** (Cody & Waite 1980, as `biot_savart::lanes`): −a = k ln2 + r with
//! k = round(−a log₂e) by adding and subtracting 1.5·2^52, ln 2 split in a 32-bit head and a
//! tail, |r| ≤ ln2/2; e^r = 1 + expm1(r) with the kernels' degree-12 Taylor polynomial (Estrin,
//! fused multiply-adds, error < 2e−16|r|); 2^k from the exponent bits (`pulp_lanes`), as
//! 2^{k₁}·2^{k−k₁} with k₁ = max(k, −1022) so that results below 2^{−1022} go to subnormals and
//! 0 like the standard library's `exp` (a is clamped to 760, where e^{−a} is 0). Error ≈ 1 ulp.
//!
//! **Accuracy** (measured in `tests/vorticity_lanes.rs`): E and `gauss_axial` agree with the
//! scalar functions to a few ulp relative (tolerance 1e−14) wherever the value is ≥ 1e−300,
//! except where the third branch cancels (e^{−q} − ½[E(u) + E(v)] with both terms near
//! e^{−q}: a short segment, |x₁|, |x₂| ≪ 1), where the scalar and the lane value both carry an
//! absolute error of a few ulp of e^{−q} and agree to that; zero where the scalar is zero
//! (y ≥ 26.543, or e^{−a} below the subnormals).
//!
//! **Row tails**: the row i0..=i1 is taken in vectors of N consecutive points from i0; the
//! last vector is padded with the points that follow i1 (computed, finite, discarded), and every
//! lane runs the same instructions on its own x_i, so a point's value does not depend on where
//! its row interval starts or ends. Vectorized across grid points, never across segments: each
//! point still sums its segments in segment order, so results stay bitwise independent of the
//! thread count.
//!
//! **Paths**: AVX2 + FMA (pulp `V3`) on x86-64, also on AVX-512 CPUs (no AVX-512 instantiation
//! is written: the `Avx512` path runs this loop on `V3`); NEON (pulp `Neon`) on aarch64; the
//! unchanged scalar loop on `WAKEGAIT_SIMD=scalar`.

#![allow(clippy::excessive_precision)]

use super::erf::cody::{A, B, C, D, P, Q, SQRPI, THRESH, XBIG, XSMALL};
use super::vorticity::GaussSegment;
use crate::biot_savart::lanes::INV_FACTORIALS;
use crate::biot_savart::pulp_lanes::{EXP_SHIFT_F64, ROUND_F64, Token};
use crate::simd::SimdPath;
use pulp::{Simd, bytemuck};

/// e^{−a} is 0 in f64 beyond a ≈ 745.13; arguments are clamped here (k stays ≥ −1097).
const EXP_ARG_MAX: f64 = 760.0;
/// ln 2 to 32 bits (k·LN2_HI is exact for |k| < 2^21), as `pulp_lanes`.
const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000);
/// ln 2 − LN2_HI.
const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76);

/// The lane code a [`SimdPath`] runs for the vorticity rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RowLanes {
    /// AVX2 + FMA, 4 f64 lanes (the `Avx2` path, and the `Avx512` path).
    #[cfg(target_arch = "x86_64")]
    V3,
    /// NEON, 2 f64 lanes.
    #[cfg(target_arch = "aarch64")]
    Neon,
    /// The scalar code.
    Scalar,
}

impl RowLanes {
    /// The lanes for `path` (AVX-512 CPUs have AVX2 + FMA; checked here all the same).
    pub(crate) fn for_path(path: SimdPath) -> Self {
        match path {
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 | SimdPath::Avx2 if pulp::x86::V3::is_available() => RowLanes::V3,
            #[cfg(target_arch = "aarch64")]
            SimdPath::Neon if pulp::aarch64::Neon::is_available() => RowLanes::Neon,
            _ => RowLanes::Scalar,
        }
    }
}

#[inline(always)]
fn load<S: Simd, const N: usize>(x: &[f64; N]) -> S::f64s {
    bytemuck::cast_slice::<f64, S::f64s>(x)[0]
}

#[inline(always)]
fn store<S: Simd, const N: usize>(v: S::f64s) -> [f64; N] {
    let mut out = [0.0; N];
    bytemuck::cast_slice_mut::<f64, S::f64s>(&mut out)[0] = v;
    out
}

/// True if some lane of `m` is set.
#[inline(always)]
fn any<S: Simd>(s: S, m: S::m64s) -> bool {
    s.first_true_m64s(m) < S::F64_LANES
}

/// 2^k for integral k ∈ [−1022, 0], built in the exponent bits (as `pulp_lanes`).
#[inline(always)]
fn exp2_int<S: Simd>(s: S, k: S::f64s) -> S::f64s {
    let t = s.add_f64s(k, s.splat_f64s(EXP_SHIFT_F64));
    let u: S::u32s = bytemuck::cast(t);
    let u = s.wrapping_dyn_shl_u32s(u, s.splat_u32s(20));
    let v: S::u64s = bytemuck::cast(u);
    let v = s.add_u64s(v, s.splat_u64s(1.0f64.to_bits()));
    bytemuck::cast(v)
}

/// expm1(r), |r| ≤ ln2/2: the kernels' degree-12 Taylor polynomial, Estrin's scheme.
#[inline(always)]
fn expm1_reduced<S: Simd>(s: S, r: S::f64s) -> S::f64s {
    let c = |i: usize| s.splat_f64s(INV_FACTORIALS[i]);
    let fma = |a, b, c| s.mul_add_f64s(a, b, c);
    let r2 = s.mul_f64s(r, r);
    let r4 = s.mul_f64s(r2, r2);
    let r8 = s.mul_f64s(r4, r4);
    let e0 = fma(c(1), r, c(0));
    let e1 = fma(c(3), r, c(2));
    let e2 = fma(c(5), r, c(4));
    let e3 = fma(c(7), r, c(6));
    let e4 = fma(c(9), r, c(8));
    let e5 = fma(c(11), r, c(10));
    let f0 = fma(e1, r2, e0);
    let f1 = fma(e3, r2, e2);
    let f2 = fma(e5, r2, e4);
    s.mul_f64s(fma(f2, r8, fma(f1, r4, f0)), r)
}

/// e^{−a} for a ≥ 0 (module docs).
#[inline(always)]
fn exp_neg<S: Simd>(s: S, a: S::f64s) -> S::f64s {
    let z = s.neg_f64s(s.min_f64s(a, s.splat_f64s(EXP_ARG_MAX)));
    let m = s.splat_f64s(ROUND_F64);
    let k = s.sub_f64s(
        s.add_f64s(s.mul_f64s(z, s.splat_f64s(std::f64::consts::LOG2_E)), m),
        m,
    );
    let r = s.negate_mul_add_f64s(k, s.splat_f64s(LN2_HI), z);
    let r = s.negate_mul_add_f64s(k, s.splat_f64s(LN2_LO), r);
    let e = s.add_f64s(s.splat_f64s(1.0), expm1_reduced(s, r));
    let k1 = s.max_f64s(k, s.splat_f64s(-1022.0));
    let k2 = s.sub_f64s(k, k1);
    s.mul_f64s(s.mul_f64s(e, exp2_int(s, k1)), exp2_int(s, k2))
}

/// 1 − erf(y) for 0 ≤ y ≤ THRESH: Cody's erf (module docs).
#[inline(always)]
fn one_minus_erf_small<S: Simd>(s: S, y: S::f64s) -> S::f64s {
    let ysq = s.select_f64s(
        s.greater_than_f64s(y, s.splat_f64s(XSMALL)),
        s.mul_f64s(y, y),
        s.splat_f64s(0.0),
    );
    // Cody's A4 w⁴ + A0 w³ + A1 w² + A2 w + A3 and w⁴ + B0 w³ + B1 w² + B2 w + B3, w = y²,
    // by Estrin's scheme.
    let fma = |a, b, c| s.mul_add_f64s(a, b, c);
    let k = |c: f64| s.splat_f64s(c);
    let w2 = s.mul_f64s(ysq, ysq);
    let xnum = fma(
        fma(k(A[4]), w2, fma(k(A[0]), ysq, k(A[1]))),
        w2,
        fma(k(A[2]), ysq, k(A[3])),
    );
    let xden = fma(
        s.add_f64s(w2, fma(k(B[0]), ysq, k(B[1]))),
        w2,
        fma(k(B[2]), ysq, k(B[3])),
    );
    let erf = s.div_f64s(s.mul_f64s(y, xnum), xden);
    s.sub_f64s(s.splat_f64s(1.0), erf)
}

/// c[0] y⁷ + c[1] y⁶ + … + c[7] by Estrin's scheme (y2 = y², y4 = y⁴).
#[inline(always)]
fn estrin7<S: Simd>(s: S, c: &[f64], y: S::f64s, y2: S::f64s, y4: S::f64s) -> S::f64s {
    let fma = |a, b, c| s.mul_add_f64s(a, b, c);
    let k = |x: f64| s.splat_f64s(x);
    let p01 = fma(k(c[6]), y, k(c[7]));
    let p23 = fma(k(c[4]), y, k(c[5]));
    let p45 = fma(k(c[2]), y, k(c[3]));
    let p67 = fma(k(c[0]), y, k(c[1]));
    fma(fma(p67, y2, p45), y4, fma(p23, y2, p01))
}

/// R₁(y) = erfc(y)·e^{y²} for THRESH < y ≤ 4 (module docs).
#[inline(always)]
fn erfc_mid<S: Simd>(s: S, y: S::f64s) -> S::f64s {
    // Cody's C8 y⁸ + C0 y⁷ + … + C6 y + C7 and y⁸ + D0 y⁷ + … + D6 y + D7 by Estrin's
    // scheme (the coefficient of y^j is C[7 − j], D[7 − j] for j < 8).
    let fma = |a, b, c| s.mul_add_f64s(a, b, c);
    let k = |c: f64| s.splat_f64s(c);
    let y2 = s.mul_f64s(y, y);
    let y4 = s.mul_f64s(y2, y2);
    let y8 = s.mul_f64s(y4, y4);
    let xnum = fma(k(C[8]), y8, estrin7(s, &C, y, y2, y4));
    let xden = s.add_f64s(y8, estrin7(s, &D, y, y2, y4));
    s.div_f64s(xnum, xden)
}

/// R₂(y) = erfc(y)·e^{y²} for 4 < y < XBIG with one division (module docs); y is clamped to
/// [4, XBIG] (the caller discards the other lanes).
#[inline(always)]
fn erfc_tail<S: Simd>(s: S, y: S::f64s) -> S::f64s {
    let y = s.min_f64s(s.max_f64s(y, s.splat_f64s(4.0)), s.splat_f64s(XBIG));
    let sq = s.mul_f64s(y, y);
    let fma = |a, b, c| s.mul_add_f64s(a, b, c);
    // N(s) = P5 + P0 s + P1 s² + P2 s³ + P3 s⁴ + P4 s⁵, D(s) = 1 + Q0 s + … + Q4 s⁵, by
    // Estrin's scheme.
    let k = |c: f64| s.splat_f64s(c);
    let s2 = s.mul_f64s(sq, sq);
    let s4 = s.mul_f64s(s2, s2);
    let num = fma(
        fma(k(P[4]), sq, k(P[3])),
        s4,
        fma(fma(k(P[2]), sq, k(P[1])), s2, fma(k(P[0]), sq, k(P[5]))),
    );
    let den = fma(
        fma(k(Q[4]), sq, k(Q[3])),
        s4,
        fma(fma(k(Q[2]), sq, k(Q[1])), s2, fma(k(Q[0]), sq, k(1.0))),
    );
    let sd = s.mul_f64s(sq, den);
    let top = fma(s.splat_f64s(SQRPI), sd, s.neg_f64s(num));
    s.div_f64s(top, s.mul_f64s(sd, y))
}

/// The ranges of y ≥ 0: y ≤ THRESH, THRESH < y ≤ 4, 4 < y < XBIG (beyond: none, E = 0).
#[derive(Clone, Copy)]
struct Ranges<S: Simd> {
    small: S::m64s,
    mid: S::m64s,
    tail: S::m64s,
}

#[inline(always)]
fn ranges<S: Simd>(s: S, y: S::f64s) -> Ranges<S> {
    let (thresh, four) = (s.splat_f64s(THRESH), s.splat_f64s(4.0));
    Ranges {
        small: s.less_than_or_equal_f64s(y, thresh),
        mid: s.and_m64s(
            s.greater_than_f64s(y, thresh),
            s.less_than_or_equal_f64s(y, four),
        ),
        tail: s.and_m64s(
            s.greater_than_f64s(y, four),
            s.less_than_f64s(y, s.splat_f64s(XBIG)),
        ),
    }
}

/// F(y) of the module docs (0 for y ≥ XBIG), each range's polynomial only if some lane is in it.
#[inline(always)]
fn factor<S: Simd>(s: S, y: S::f64s, r: Ranges<S>) -> S::f64s {
    let mut f = s.splat_f64s(0.0);
    if any(s, r.small) {
        f = s.select_f64s(r.small, one_minus_erf_small(s, y), f);
    }
    if any(s, r.mid) {
        f = s.select_f64s(r.mid, erfc_mid(s, y), f);
    }
    if any(s, r.tail) {
        f = s.select_f64s(r.tail, erfc_tail(s, y), f);
    }
    f
}

/// E(y) = e^{−a}·F(y) (module docs) given `eq` = e^{−q} in the lanes of the small range: the
/// exponential of q + y² only if some lane is in the middle or tail range.
#[inline(always)]
fn exp_erfc_with<S: Simd>(s: S, q: S::f64s, eq: S::f64s, y: S::f64s, r: Ranges<S>) -> S::f64s {
    let f = factor(s, y, r);
    let e = if any(s, s.or_m64s(r.mid, r.tail)) {
        s.select_f64s(r.small, eq, exp_neg(s, s.add_f64s(q, s.mul_f64s(y, y))))
    } else {
        eq
    };
    s.mul_f64s(e, f)
}

/// e^{−q}·erfc(y) for y ≥ 0, q ≥ 0, in lanes (module docs).
#[inline(always)]
fn exp_erfc<S: Simd>(s: S, q: S::f64s, y: S::f64s) -> S::f64s {
    let r = ranges(s, y);
    let eq = if any(s, r.small) {
        exp_neg(s, q)
    } else {
        s.splat_f64s(0.0)
    };
    exp_erfc_with(s, q, eq, y, r)
}

/// e^{−q}·½[erf(x2) − erf(x1)] for x1 ≤ x2, q ≥ 0, in lanes: the scalar `gauss_axial`'s three
/// branches blended by masks (module docs). e^{−q} is computed once, if some lane needs it
/// (a small-range E or the branch x1 < 0 < x2); the lanes' values are those of [`exp_erfc`].
#[inline(always)]
fn gauss_axial<S: Simd>(s: S, q: S::f64s, x1: S::f64s, x2: S::f64s) -> S::f64s {
    let (half, zero) = (s.splat_f64s(0.5), s.splat_f64s(0.0));
    let (u, v) = (s.abs_f64s(x1), s.abs_f64s(x2));
    let (ru, rv) = (ranges(s, u), ranges(s, v));
    let across = s.and_m64s(s.less_than_f64s(x1, zero), s.greater_than_f64s(x2, zero));
    let eq = if any(s, s.or_m64s(s.or_m64s(ru.small, rv.small), across)) {
        exp_neg(s, q)
    } else {
        zero
    };
    let eu = exp_erfc_with(s, q, eq, u, ru);
    let ev = exp_erfc_with(s, q, eq, v, rv);
    // x1 ≥ 0: ½[E(x1) − E(x2)]; x2 ≤ 0 (so x1 < 0): ½[E(−x2) − E(−x1)].
    let right = s.greater_than_or_equal_f64s(x1, zero);
    let out = s.select_f64s(
        right,
        s.mul_f64s(half, s.sub_f64s(eu, ev)),
        s.mul_f64s(half, s.sub_f64s(ev, eu)),
    );
    // x1 < 0 < x2: e^{−q} − ½[E(−x1) + E(x2)].
    let r3 = s.sub_f64s(eq, s.mul_f64s(half, s.add_f64s(eu, ev)));
    s.select_f64s(across, r3, out)
}

/// The row loop of one segment (module docs): adds ω at (x0 + i·hx, y, z), i ∈ i0..=i1, to
/// `row[i]`, in vectors of N points from i0, the last one padded.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn row_generic<S: Simd, const N: usize>(
    s: S,
    seg: &GaussSegment,
    x0: f64,
    hx: f64,
    (i0, i1): (usize, usize),
    y: f64,
    z: f64,
    row: &mut [[f64; 3]],
) {
    let t = seg.t;
    let inv = s.splat_f64s(seg.inv_sigma);
    let (dy, dz) = (y - seg.a[1], z - seg.a[2]);
    let (dyt, dzt) = (s.splat_f64s(dy * t[1]), s.splat_f64s(dz * t[2]));
    let (vdy, vdz) = (s.splat_f64s(dy), s.splat_f64s(dz));
    let tv = t.map(|c| s.splat_f64s(c));
    let (vx0, vhx, va0) = (s.splat_f64s(x0), s.splat_f64s(hx), s.splat_f64s(seg.a[0]));
    let (len, amp) = (s.splat_f64s(seg.len), s.splat_f64s(seg.amp));
    let mut i = i0;
    while i <= i1 {
        let idx: [f64; N] = std::array::from_fn(|l| (i + l) as f64);
        // The scalar operations, in order: x = x0 + i·hx, d = p − A, ξ = d·t, perp = d − ξt,
        // q = (perp·perp)·(1/σ)·(1/σ), x1 = (−ξ)/σ, x2 = (ℓ − ξ)/σ.
        let x = s.add_f64s(vx0, s.mul_f64s(load::<S, N>(&idx), vhx));
        let d0 = s.sub_f64s(x, va0);
        let xi = s.add_f64s(s.add_f64s(s.mul_f64s(d0, tv[0]), dyt), dzt);
        let p0 = s.sub_f64s(d0, s.mul_f64s(xi, tv[0]));
        let p1 = s.sub_f64s(vdy, s.mul_f64s(xi, tv[1]));
        let p2 = s.sub_f64s(vdz, s.mul_f64s(xi, tv[2]));
        let pp = s.add_f64s(
            s.add_f64s(s.mul_f64s(p0, p0), s.mul_f64s(p1, p1)),
            s.mul_f64s(p2, p2),
        );
        let q = s.mul_f64s(s.mul_f64s(pp, inv), inv);
        let x1 = s.mul_f64s(s.neg_f64s(xi), inv);
        let x2 = s.mul_f64s(s.sub_f64s(len, xi), inv);
        let v: [f64; N] = store::<S, N>(s.mul_f64s(amp, gauss_axial(s, q, x1, x2)));
        let n = N.min(i1 + 1 - i);
        for (w, &v) in row[i..i + n].iter_mut().zip(&v) {
            w[0] += v * t[0];
            w[1] += v * t[1];
            w[2] += v * t[2];
        }
        i += N;
    }
}

/// The lane E (`x2` = None) or `gauss_axial` over slices, the last vector padded with 0.
#[inline(always)]
fn map_generic<S: Simd, const N: usize>(
    s: S,
    q: &[f64],
    x1: &[f64],
    x2: Option<&[f64]>,
    out: &mut [f64],
) {
    let lane = |v: &[f64], i: usize| -> [f64; N] {
        std::array::from_fn(|l| v.get(i + l).copied().unwrap_or(0.0))
    };
    for i in (0..out.len()).step_by(N) {
        let (qv, av) = (load::<S, N>(&lane(q, i)), load::<S, N>(&lane(x1, i)));
        let r = match x2 {
            Some(x2) => gauss_axial(s, qv, av, load::<S, N>(&lane(x2, i))),
            None => exp_erfc(s, qv, av),
        };
        let r: [f64; N] = store::<S, N>(r);
        let n = N.min(out.len() - i);
        out[i..i + n].copy_from_slice(&r[..n]);
    }
}

/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn row_v3(
    seg: &GaussSegment,
    x0: f64,
    hx: f64,
    range: (usize, usize),
    y: f64,
    z: f64,
    row: &mut [[f64; 3]],
) {
    // SAFETY: the caller checked AVX2 + FMA.
    let s = unsafe { <pulp::x86::V3 as Token>::token() };
    row_generic::<_, 4>(s, seg, x0, hx, range, y, z, row);
}

/// # Safety
/// The CPU must support NEON.
#[cfg(target_arch = "aarch64")]
#[target_feature(enable = "neon")]
#[allow(clippy::too_many_arguments)]
unsafe fn row_neon(
    seg: &GaussSegment,
    x0: f64,
    hx: f64,
    range: (usize, usize),
    y: f64,
    z: f64,
    row: &mut [[f64; 3]],
) {
    // SAFETY: the caller checked NEON.
    let s = unsafe { <pulp::aarch64::Neon as Token>::token() };
    row_generic::<_, 2>(s, seg, x0, hx, range, y, z, row);
}

/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn map_v3(q: &[f64], x1: &[f64], x2: Option<&[f64]>, out: &mut [f64]) {
    // SAFETY: the caller checked AVX2 + FMA.
    let s = unsafe { <pulp::x86::V3 as Token>::token() };
    map_generic::<_, 4>(s, q, x1, x2, out);
}

/// # Safety
/// The CPU must support NEON.
#[cfg(target_arch = "aarch64")]
#[target_feature(enable = "neon")]
unsafe fn map_neon(q: &[f64], x1: &[f64], x2: Option<&[f64]>, out: &mut [f64]) {
    // SAFETY: the caller checked NEON.
    let s = unsafe { <pulp::aarch64::Neon as Token>::token() };
    map_generic::<_, 2>(s, q, x1, x2, out);
}

/// Adds segment `seg`'s vorticity at the row points i ∈ range.0..=range.1 on the lanes
/// `lanes`; false (nothing done) on `RowLanes::Scalar`, where the caller runs the scalar loop.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn row(
    lanes: RowLanes,
    seg: &GaussSegment,
    x0: f64,
    hx: f64,
    range: (usize, usize),
    y: f64,
    z: f64,
    row: &mut [[f64; 3]],
) -> bool {
    match lanes {
        #[cfg(target_arch = "x86_64")]
        RowLanes::V3 => {
            // SAFETY: `RowLanes::V3` is only chosen when the CPU has AVX2 + FMA.
            unsafe { row_v3(seg, x0, hx, range, y, z, row) };
            true
        }
        #[cfg(target_arch = "aarch64")]
        RowLanes::Neon => {
            // SAFETY: `RowLanes::Neon` is only chosen when the CPU has NEON.
            unsafe { row_neon(seg, x0, hx, range, y, z, row) };
            true
        }
        RowLanes::Scalar => {
            let _ = (seg, x0, hx, range, y, z, row);
            false
        }
    }
}

/// The lane E (`x2` = None) or `gauss_axial` over slices on `lanes`; false (nothing done) on
/// `RowLanes::Scalar`.
pub(crate) fn map(
    lanes: RowLanes,
    q: &[f64],
    x1: &[f64],
    x2: Option<&[f64]>,
    out: &mut [f64],
) -> bool {
    match lanes {
        #[cfg(target_arch = "x86_64")]
        RowLanes::V3 => {
            // SAFETY: `RowLanes::V3` is only chosen when the CPU has AVX2 + FMA.
            unsafe { map_v3(q, x1, x2, out) };
            true
        }
        #[cfg(target_arch = "aarch64")]
        RowLanes::Neon => {
            // SAFETY: `RowLanes::Neon` is only chosen when the CPU has NEON.
            unsafe { map_neon(q, x1, x2, out) };
            true
        }
        RowLanes::Scalar => {
            let _ = (q, x1, x2, out);
            false
        }
    }
}
