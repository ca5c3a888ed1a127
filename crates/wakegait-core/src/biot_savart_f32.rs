//! Single-precision direct Biot–Savart kernel for free-wake velocity sums (DESIGN.md §6).
//!
//! The physics is that of [`biot_savart`](crate::biot_savart): for a segment A→B with
//! circulation Γ and a target P, with r1 = P−A, r2 = P−B, r0 = B−A,
//!
//! u = Γ/(4π) · g(ρ) (r1×r2)/|r1×r2|² · r0·(r1/|r1| − r2/|r2|),
//!
//! ρ = |r1×r2|/ℓ the distance from the segment's infinite line, ℓ = |r0| (Katz & Plotkin 2001,
//! *Low-Speed Aerodynamics*, 2nd ed., ch. 10), with the same three [`CoreModel`]s, the same
//! g(ρ) and the same treatment of radius ≤ 0 or non-finite (= no core). Only the scaling of
//! the core factor differs, to stay inside the f32 range: with x = |r1×r2|² k and
//! m1 = Γ k/(4π),
//!
//! | model | k | Γ/(4π) · g(ρ)/‖r1×r2‖² |
//! |---|---|---|
//! | [`CoreModel::None`] | 1/ℓ⁴, x = (ρ/ℓ)² | Γ/(4π)/(‖r1×r2‖² + 10⁻³⁰) where x > 10⁻²⁴ (the f64 kernel's on-line test), else 0 |
//! | [`CoreModel::LambOseen`] | 1/(ℓ² r_c²), x = ρ²/r_c² | m1 (1 − e^{−x})/x |
//! | [`CoreModel::Vatistas`] | 1/(ℓ² r_c²), x = ρ²/r_c² | m1/√(1 + x²) |
//!
//! For the singular model beyond the segment's ends (d1 = r0·r1 and d2 = r0·r2 of the same
//! sign) the product with the dot factor is evaluated in the cancellation-free form that follows
//! from d1²|r2|² − d2²|r1|² = |r1×r2|² (d1 + d2):
//!
//! r0·(r1/|r1| − r2/|r2|) / |r1×r2|² = (d1 + d2) / (|r1|²|r2|² (d1/|r1| + d2/|r2|)).
//!
//! Every model is finite everywhere (within the f32 range below): exactly zero at the end
//! points, on the line where r1×r2 is exactly 0 in f32, and for zero-length segments.
//!
//! # Precision model
//!
//! Arithmetic is f32 (unit roundoff u = 2⁻²⁴ ≈ 6e-8); inputs and outputs are f64.
//!
//! * **Local origin.** All coordinates are shifted, in f64, to the centre O of the segments'
//!   bounding box and then rounded to f32, so a wake metres from the world origin loses no
//!   resolution: a point moves by ≤ √3·u·R (R = the largest |coordinate − O|; 1.5e-8 m per
//!   coordinate for a box of half-size 0.25 m). r1 = P−A and r2 = r1−r0 are formed per
//!   interaction from these f32 points, and r0 = B−A once per segment *in f32 from the rounded
//!   end points*, so a target that is an end point in f64 gets r1 = 0 or r2 = 0 bitwise and the
//!   interaction is exactly 0, as in the f64 kernel. This rounding is a consistent perturbation
//!   of the geometry; it changes one interaction by ≲ 2√3·u·R·|∇u|, i.e. up to
//!   ≈ 3.5·u·R·Γ/(2π r_c²) inside a core, and it dominates the error on random clouds
//!   (≈ 1–2e-6 of max|u| with r_c = 0.01 m in a unit cube; 5–15e-6 for the singular model,
//!   whose gradient Γ/(2π ρ²) near a line is unbounded).
//! * **Cancellation.** r1×r2 cancels for far targets, relative error u·|r1||r2|/|r1×r2|, i.e.
//!   ≈ u·Γ/(4π d) absolute at distance d in any direction; r0·(r1/|r1| − r2/|r2|) cancels beyond
//!   the segment's ends, absolute error ≈ u·ℓ, which the factor g(ρ)/(ρℓ) turns into
//!   ≤ u·Γ/(4π max(ρ, r_c)) for the regularized models; for the singular model it would be
//!   u·Γ/(4πρ), unbounded near the line's extension (3e-5 of max|u| on a flapping wake sheet
//!   with nearly collinear spanwise edges), hence the form above. All these are random in sign
//!   and ≲ √N·u·Γ/(4π d̄) over N segments.
//! * **Summation.** Each target's velocity is accumulated in f32 over blocks of 64 segments;
//!   each block sum is converted exactly to f64 and added to an f64 accumulator, so the
//!   accumulation error is that of 64 terms (≈ 8u of the block's largest term), independent of
//!   N. (Blocks of 256 double the arithmetic error on the wake sheet, blocks of 32 gain
//!   little; the flush costs ≈ 1 %.)
//! * **Approximations.** 1/√x: `vrsqrt14ps` (|ε| < 2⁻¹⁴) and one Newton step, error
//!   (3/8)(2ε)² < 2⁻²⁷; 1/x: `vrcp14ps` and one Newton step, error ε² < 2⁻²⁸; Lamb–Oseen
//!   1 − e^{−x} by Cody–Waite reduction −x = k ln2 + r, |r| ≤ ln2/2 (ln2 split into a 9-bit
//!   head, so k·ln2_hi is exact), expm1(r) by its degree-7 Taylor polynomial (truncation
//!   r⁷/8! < 1.5e-8 < u relative) by Estrin's scheme, and `vscalefps`; the result
//!   (1 − 2^k) − 2^k expm1(r) is accurate relative to itself for small x. When all 16 lanes
//!   have x > 18 the exponential is skipped: there k ≤ −26, so 1 − 2^k and 1 − 2^k expm1(r)
//!   both round to exactly 1.0f32 (e^{−18} = 1.5e-8 < 2⁻²⁵, half an ulp below 1; k ≤ −25,
//!   x ≳ 16.98, would just suffice, 18 leaves a margin), so skipping changes speed, never bits
//!   (the unit tests check every f32 in (18, 20]).
//!
//! Measured against [`biot_savart::induced_velocity`](crate::biot_savart::induced_velocity)
//! (tests/biot_savart_f32.rs), max_targets |u_f32 − u_f64| / max_targets |u_f64|:
//!
//! | case | singular | Lamb–Oseen r_c = 0.01 m | Vatistas r_c = 0.01 m |
//! |---|---|---|---|
//! | random cloud, 2048 targets × 8192 segments, unit cube | 5.0e-6, 6.6e-6 | 1.9e-6, 1.3e-6 | 2.1e-6, 1.4e-6 |
//! | the same 6 m from the world origin (512 × 4096) | 1.5e-5 | 1.8e-6 | 2.0e-6 |
//! | wake sheet 41×100 (8140 segments) at its own lattice points | 1.2e-6 | 5.9e-7 | 6.6e-7 |
//!
//! On the f32-rounded geometry (representation error removed) the arithmetic error alone is
//! 1–6e-7 in all these cases. Two-float coordinates (r1 = (P_hi − A_hi) + (P_lo − A_lo)) would
//! remove the representation error (measured: all cases ≤ 6e-7) for 6 more instructions per
//! interaction (≈ 10–15 % slower); not done.
//!
//! **Range.** f32 limits the inputs to |coordinates − O| ≲ 1e9 m, ρ/r_c ≲ 1e19 (Vatistas: x
//! is capped at 10¹⁸, i.e. ρ ≤ 10⁹ r_c, so that 1 + x² stays finite) and Γ k/(4π) < 3.4e38;
//! segments for which k or m1 overflows, and segments whose f32 end points coincide, are treated
//! as zero-length and contribute 0. The singular model is as singular as in f64 and more
//! visibly so: a target on a segment's line in f64 is in general ~u·R off it in f32 and gets a
//! velocity ~Γ/(4π u R).
//!
//! # Kernel
//!
//! As in the f64 kernel: targets are the SIMD lanes (16 f32 lanes of AVX-512, with run-time
//! detection; a portable scalar fallback of the same algorithm otherwise), each segment's nine
//! f32 constants (A, r0, ℓ², m1, k: 36 bytes) are broadcast, and the segment loop is
//! software-pipelined over three segments (geometry of j+2, square roots of j+1, core factor
//! and accumulation of j; measured 0–10 % faster than the plain loop). Each target's velocity
//! is the sum over segments **in index order**, with the same instruction sequence and the same
//! block boundaries whatever its lane or chunk, and the origin O depends on the segments only,
//! so the results are bitwise independent of the thread count and of which other targets are
//! evaluated (only the instruction set chosen at run time matters).
//!
//! Cost per 16 interactions, 512-bit arithmetic instructions in the compiled loop: 47
//! (Lamb–Oseen outside the core), ≈ 84 inside it, 50 (Vatistas), 57 (singular), against
//! ≈ 55–75 per **8** in the f64 kernel. Measured on the benchmark case (4096 targets × 16384
//! segments, `kernel_throughput_case(4096, 16384, 7)`, 2-core AVX-512 Xeon shared with other
//! jobs, best of 5), interactions/s:
//!
//! | core model | f32, 1 thread | f64, 1 thread | f32, 2 threads | f64, 2 threads |
//! |---|---|---|---|---|
//! | Lamb–Oseen r_c = 0.01 m (default) | 1.03e9 | 4.25e8 | 2.08e9 | 7.3e8 |
//! | Lamb–Oseen r_c = 10 m (all in core) | 8.6e8 | 3.7e8 | 1.60e9 | 6.3e8 |
//! | Vatistas r_c = 0.01 m | 1.27e9 | 5.6e8 | 2.17e9 | 1.02e9 |
//! | none (singular) | 1.04e9 | 5.9e8 | 1.88e9 | 1.14e9 |
//!
//! i.e. 2.2–2.8× for the regularized models, 1.65–1.75× for the singular one (its
//! cancellation-free branch costs 10 instructions, and it is the f64 kernel's fastest model).
//! Run: `cargo test --release -p wakegait-core --test biot_savart_f32 -- --ignored
//! --nocapture throughput`.
//!
//! Units: positions \[m\], circulation [m²/s], velocity \[m/s\], core radius \[m\].

use crate::biot_savart::{CoreModel, Points, Segments};
use rayon::prelude::*;

/// Number of targets per SIMD vector (f32 lanes of AVX-512; the scalar fallback mimics it).
const LANES: usize = 16;

/// Segments per f32 partial sum; each block sum is added to the target's f64 accumulator.
const BLOCK: usize = 64;

/// Above this x = ρ²/r_c², 1 − e^{−x} rounds to exactly 1.0f32 (see the module docs).
const X_FAST: f32 = 18.0;

/// One target vector: x, y, z of [`LANES`] targets in the local frame \[m\].
type TargetLanes = [[f32; LANES]; 3];

/// f64 accumulators of one target vector \[m/s\].
type AccLanes = [[f64; LANES]; 3];

/// Per-segment constants in the order the kernel reads them (36 bytes each):
/// A \[m\] (local frame), r0 = B − A \[m\], ℓ² \[m²\], m1, k (see [`Prepared32::new`]).
type SegCoef = [f32; 9];

const FOUR_PI: f64 = 4.0 * std::f64::consts::PI;
/// Added to squared lengths \[m²\] and to x so that 1/√ and 1/x stay finite at exact zeros; it
/// changes a value only below ≈ 2e-23, where the result does not depend on it.
const TINY: f32 = 1e-30;
/// The singular model's "on the line" threshold on x = (ρ/ℓ)², the f64 kernel's
/// |r1×r2|² ≤ 10⁻²⁴ ℓ⁴.
const ON_LINE: f32 = 1e-24;
/// x is clamped here before the exponential (e^{−20} is far below f32 resolution of 1 − e^{−x}).
const X_MAX: f32 = 20.0;

/// Vatistas: x is capped here (ρ = 10⁹ r_c) so that 1 + x² stays finite in f32.
const X_CAP: f32 = 1e18;

/// Targets per rayon task: 4 vectors.
const CHUNK_TARGETS: usize = 4 * LANES;

const MODEL_NONE: u8 = 0;
const MODEL_LAMB_OSEEN: u8 = 1;
const MODEL_VATISTAS: u8 = 2;

/// Instruction set request: `Auto` takes AVX-512 when the CPU has it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Isa {
    Auto,
    Scalar,
}

/// Segments preprocessed for the f32 kernel.
#[derive(Debug, Clone)]
struct Prepared32 {
    model: u8,
    /// Local origin O \[m\] (centre of the segments' bounding box).
    origin: [f64; 3],
    coef: Vec<SegCoef>,
}

impl Prepared32 {
    /// m1 and k per model: None m1 = Γ/(4π), k = 1/ℓ⁴; Lamb–Oseen and Vatistas
    /// m1 = Γ k/(4π), k = 1/(ℓ² r_c²). ℓ is that of the f32 end points. Degenerate segments
    /// (f32 end points equal or not finite, k or m1 not finite in f32) get all-zero constants
    /// and contribute exactly 0.
    fn new(segments: &Segments, core: CoreModel, parallel: bool) -> Self {
        segments.assert_consistent();
        let rc = core.radius();
        let model = match (core, rc) {
            (CoreModel::LambOseen { .. }, Some(_)) => MODEL_LAMB_OSEEN,
            (CoreModel::Vatistas { .. }, Some(_)) => MODEL_VATISTAS,
            _ => MODEL_NONE,
        };
        let rc = rc.unwrap_or(0.0);
        let origin = bounding_box_centre(segments);
        let one = |i: usize| -> SegCoef {
            let a = to_local(segments.a(i), origin);
            let b = to_local(segments.b(i), origin);
            let r0 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let r064 = r0.map(f64::from);
            let l0sq = r064[0] * r064[0] + r064[1] * r064[1] + r064[2] * r064[2];
            let k = match model {
                MODEL_NONE => 1.0 / (l0sq * l0sq),
                _ => {
                    let rc = segments.core_radius_or(i, rc);
                    1.0 / (l0sq * rc * rc)
                }
            };
            let gs = segments.gamma[i] / FOUR_PI;
            let m1 = if model == MODEL_NONE { gs } else { gs * k };
            let (k32, m132, l32) = (k as f32, m1 as f32, l0sq as f32);
            if !(l0sq > 0.0) || !k32.is_finite() || !m132.is_finite() || !l32.is_finite() {
                return [0.0; 9];
            }
            [a[0], a[1], a[2], r0[0], r0[1], r0[2], l32, m132, k32]
        };
        let n = segments.len();
        let coef = if parallel {
            (0..n).into_par_iter().map(one).collect()
        } else {
            (0..n).map(one).collect()
        };
        Self {
            model,
            origin,
            coef,
        }
    }

    /// Adds to `acc` the velocity at the targets `p` of all segments, in index order.
    fn accumulate(&self, p: &TargetLanes, acc: &mut AccLanes, isa: Isa) {
        #[cfg(target_arch = "x86_64")]
        {
            if isa == Isa::Auto && crate::biot_savart::has_avx512() {
                // SAFETY: the CPU supports AVX-512F (checked at run time just above).
                unsafe { avx512::accumulate(self.model, &self.coef, p, acc) };
                return;
            }
        }
        let _ = isa;
        accumulate_generic::<Scalar16>(self.model, &self.coef, p, acc);
    }
}

/// Centre of the bounding box of all end points \[m\] (serial fold, so it is the same for any
/// thread count); the world origin if there are no (finite) segments.
fn bounding_box_centre(segments: &Segments) -> [f64; 3] {
    let mut o = [0.0; 3];
    for (d, (av, bv)) in [
        (&segments.ax, &segments.bx),
        (&segments.ay, &segments.by),
        (&segments.az, &segments.bz),
    ]
    .into_iter()
    .enumerate()
    {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &v in av.iter().chain(bv.iter()) {
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        let c = 0.5 * lo + 0.5 * hi;
        o[d] = if c.is_finite() { c } else { 0.0 };
    }
    o
}

/// Point `p` \[m\] in the local frame of origin `o`, rounded to f32.
#[inline]
fn to_local(p: [f64; 3], o: [f64; 3]) -> [f32; 3] {
    [
        (p[0] - o[0]) as f32,
        (p[1] - o[1]) as f32,
        (p[2] - o[2]) as f32,
    ]
}

/// The operations the kernel body needs on a vector of [`LANES`] f32.
trait Lanes: Copy {
    fn splat(x: f32) -> Self;
    fn zero() -> Self;
    fn load(x: &[f32; LANES]) -> Self;
    /// acc += self, lane by lane, in f64 (exact conversion, one f64 rounding).
    fn add_to_f64(self, acc: &mut [f64; LANES]);
    fn add(self, b: Self) -> Self;
    fn sub(self, b: Self) -> Self;
    fn mul(self, b: Self) -> Self;
    /// self·b + c
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// self·b − c
    fn mul_sub(self, b: Self, c: Self) -> Self;
    /// c − self·b
    fn neg_mul_add(self, b: Self, c: Self) -> Self;
    fn min(self, b: Self) -> Self;
    /// 1/√self for self > 0 normal.
    fn rsqrt(self) -> Self;
    /// 1/self for self > 0 normal.
    fn recip(self) -> Self;
    /// 1 − e^{−self} for 0 ≤ self ≤ [`X_MAX`], accurate relative to the result.
    fn one_minus_exp_neg(self) -> Self;
    /// `a` where self > thr, else 0.
    fn keep_gt(self, thr: Self, a: Self) -> Self;
    /// `a` where self > thr, else `b`.
    fn select_gt(self, thr: Self, a: Self, b: Self) -> Self;
    /// True if every lane of self is > thr.
    fn all_gt(self, thr: Self) -> bool;
}

/// Portable fallback: plain arrays, scalar operations (unfused multiply-adds, exact 1/√, 1/x
/// and `expm1`).
#[derive(Clone, Copy)]
struct Scalar16([f32; LANES]);

impl Scalar16 {
    #[inline(always)]
    fn map2(self, b: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        Scalar16(std::array::from_fn(|l| f(self.0[l], b.0[l])))
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        Scalar16(self.0.map(f))
    }
}

impl Lanes for Scalar16 {
    #[inline(always)]
    fn splat(x: f32) -> Self {
        Scalar16([x; LANES])
    }
    #[inline(always)]
    fn zero() -> Self {
        Scalar16([0.0; LANES])
    }
    #[inline(always)]
    fn load(x: &[f32; LANES]) -> Self {
        Scalar16(*x)
    }
    #[inline(always)]
    fn add_to_f64(self, acc: &mut [f64; LANES]) {
        for (a, &v) in acc.iter_mut().zip(self.0.iter()) {
            *a += f64::from(v);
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
        Scalar16(std::array::from_fn(|l| self.0[l] * b.0[l] + c.0[l]))
    }
    #[inline(always)]
    fn mul_sub(self, b: Self, c: Self) -> Self {
        Scalar16(std::array::from_fn(|l| self.0[l] * b.0[l] - c.0[l]))
    }
    #[inline(always)]
    fn neg_mul_add(self, b: Self, c: Self) -> Self {
        Scalar16(std::array::from_fn(|l| c.0[l] - self.0[l] * b.0[l]))
    }
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        self.map2(b, f32::min)
    }
    #[inline(always)]
    fn rsqrt(self) -> Self {
        self.map(|x| 1.0 / x.sqrt())
    }
    #[inline(always)]
    fn recip(self) -> Self {
        self.map(|x| 1.0 / x)
    }
    #[inline(always)]
    fn one_minus_exp_neg(self) -> Self {
        self.map(|x| -(-x).exp_m1())
    }
    #[inline(always)]
    fn keep_gt(self, thr: Self, a: Self) -> Self {
        Scalar16(std::array::from_fn(|l| {
            if self.0[l] > thr.0[l] { a.0[l] } else { 0.0 }
        }))
    }
    #[inline(always)]
    fn select_gt(self, thr: Self, a: Self, b: Self) -> Self {
        Scalar16(std::array::from_fn(|l| {
            if self.0[l] > thr.0[l] { a.0[l] } else { b.0[l] }
        }))
    }
    #[inline(always)]
    fn all_gt(self, thr: Self) -> bool {
        self.0.iter().zip(thr.0.iter()).all(|(x, t)| x > t)
    }
}

/// Geometry of one segment at the target lanes (first pipeline stage).
#[derive(Clone, Copy)]
struct Geom<V> {
    /// r1 × r2 \[m²\].
    c: [V; 3],
    /// |r1 × r2|² [m⁴].
    c2: V,
    /// |r1|² + TINY, |r2|² + TINY \[m²\].
    n1sq: V,
    n2sq: V,
    /// r0·r1, r0·r2 \[m²\]; after the second stage `d1` holds r0·(r1/|r1| − r2/|r2|) \[m\].
    d1: V,
    d2: V,
    /// The segment's m1 and k.
    m1: V,
    k: V,
}

/// Constants of the kernel body.
#[derive(Clone, Copy)]
struct Consts<V> {
    zero: V,
    tiny: V,
    one: V,
    on_line: V,
    xmax: V,
    xfast: V,
    xcap: V,
}

#[inline(always)]
fn stage_geom<V: Lanes>(s: &SegCoef, p: &[V; 3], tiny: V) -> Geom<V> {
    let r1x = p[0].sub(V::splat(s[0]));
    let r1y = p[1].sub(V::splat(s[1]));
    let r1z = p[2].sub(V::splat(s[2]));
    let r0x = V::splat(s[3]);
    let r0y = V::splat(s[4]);
    let r0z = V::splat(s[5]);
    let r2x = r1x.sub(r0x);
    let r2y = r1y.sub(r0y);
    let r2z = r1z.sub(r0z);
    let cx = r1y.mul_sub(r2z, r1z.mul(r2y));
    let cy = r1z.mul_sub(r2x, r1x.mul(r2z));
    let cz = r1x.mul_sub(r2y, r1y.mul(r2x));
    let d1 = r0x.mul_add(r1x, r0y.mul_add(r1y, r0z.mul(r1z)));
    Geom {
        c: [cx, cy, cz],
        c2: cx.mul_add(cx, cy.mul_add(cy, cz.mul(cz))),
        // + TINY instead of max(·, TINY): free inside the FMA chain.
        n1sq: r1x.mul_add(r1x, r1y.mul_add(r1y, r1z.mul_add(r1z, tiny))),
        n2sq: r2x.mul_add(r2x, r2y.mul_add(r2y, r2z.mul_add(r2z, tiny))),
        d1,
        d2: d1.sub(V::splat(s[6])),
        m1: V::splat(s[7]),
        k: V::splat(s[8]),
    }
}

/// Second pipeline stage: the square roots. Regularized models: `d1` := dot =
/// r0·(r1/|r1| − r2/|r2|) \[m\]. Singular model, see [`scale`]: `d1` := a, `n1sq` := the
/// denominator D, `n2sq` := b.
#[inline(always)]
fn stage_dot<V: Lanes, const MODEL: u8>(mut g: Geom<V>, c: &Consts<V>) -> Geom<V> {
    let i1 = g.n1sq.rsqrt();
    let i2 = g.n2sq.rsqrt();
    let t2 = g.d2.mul(i2);
    let dot = g.d1.mul_sub(i1, t2);
    if MODEL == MODEL_NONE {
        // Beyond the segment's ends (d1 d2 > 0) the two cosines have the same sign and dot
        // cancels, catastrophically near the line's extension (relative error ~ u d³/(ℓ ρ²)):
        // there use the identity d1²|r2|² − d2²|r1|² = |r1×r2|² (d1 + d2), i.e.
        // dot/|r1×r2|² = (d1 + d2)/(|r1|² |r2|² (d1/|r1| + d2/|r2|)), free of cancellation.
        let p = i1.mul(i2);
        let sum = g.d1.mul_add(i1, t2);
        let beyond = g.d1.mul(g.d2);
        g.d1 = beyond.select_gt(c.zero, g.d1.add(g.d2).mul(p), dot);
        g.n1sq = beyond.select_gt(c.zero, sum, g.c2.add(c.tiny));
        g.n2sq = beyond.select_gt(c.zero, p, c.one);
    } else {
        g.d1 = dot;
    }
    g
}

/// s = Γ/(4π) · g(ρ)/|r1×r2|² · dot for one segment at the lanes (m1, k: see
/// [`Prepared32::new`]), so that u = s (r1×r2).
#[inline(always)]
fn scale<V: Lanes, const MODEL: u8>(g: &Geom<V>, c: &Consts<V>) -> V {
    match MODEL {
        MODEL_NONE => {
            // m1 = Γ/(4π), x = (ρ/ℓ)²; s = m1 (a/D) b where x > 10⁻²⁴ (not on the line), else
            // 0: beside the segment a = dot, D = |r1×r2|² + TINY, b = 1; beyond its ends
            // a = (d1 + d2)/(|r1||r2|), D = d1/|r1| + d2/|r2|, b = 1/(|r1||r2|) (ordered so
            // that no intermediate leaves the f32 range before the result does).
            let x = g.c2.mul(g.k);
            let s = g.d1.mul(g.n1sq.recip()).mul(g.n2sq);
            x.keep_gt(c.on_line, g.m1.mul(s))
        }
        MODEL_LAMB_OSEEN => {
            // x = ρ²/r_c²; m1·h(x), h(x) = (1 − e^{−x})/x. Where every lane is outside the
            // core (x > X_FAST) 1 − e^{−x} is exactly 1.0 and 1.0·y = y: skipping the
            // exponential changes speed, never bits.
            let x = g.c2.mul_add(g.k, c.tiny);
            let mut h = x.recip();
            if !x.all_gt(c.xfast) {
                h = x.min(c.xmax).one_minus_exp_neg().mul(h);
            }
            g.m1.mul(h).mul(g.d1)
        }
        _ => {
            // x = ρ²/r_c² (capped so that 1 + x² stays finite); m1/√(1 + x²).
            let x = g.c2.mul(g.k).min(c.xcap);
            g.m1.mul(x.mul_add(x, c.one).rsqrt()).mul(g.d1)
        }
    }
}

/// Third pipeline stage: u += s · (r1 × r2).
#[inline(always)]
fn stage_accumulate<V: Lanes, const MODEL: u8>(g: &Geom<V>, c: &Consts<V>, u: &mut [V; 3]) {
    let s = scale::<V, MODEL>(g, c);
    u[0] = s.mul_add(g.c[0], u[0]);
    u[1] = s.mul_add(g.c[1], u[1]);
    u[2] = s.mul_add(g.c[2], u[2]);
}

#[inline(always)]
fn accumulate_generic<V: Lanes>(model: u8, coef: &[SegCoef], p: &TargetLanes, acc: &mut AccLanes) {
    match model {
        MODEL_NONE => accumulate_model::<V, MODEL_NONE>(coef, p, acc),
        MODEL_LAMB_OSEEN => accumulate_model::<V, MODEL_LAMB_OSEEN>(coef, p, acc),
        _ => accumulate_model::<V, MODEL_VATISTAS>(coef, p, acc),
    }
}

/// The kernel body: for every block of [`BLOCK`] segments, in order, sum their velocities at
/// the [`LANES`] targets in f32 (segments in index order, software-pipelined over three
/// segments) and add the block sum to the f64 accumulators.
#[inline(always)]
fn accumulate_model<V: Lanes, const MODEL: u8>(
    coef: &[SegCoef],
    p: &TargetLanes,
    acc: &mut AccLanes,
) {
    let pv = [V::load(&p[0]), V::load(&p[1]), V::load(&p[2])];
    let k = Consts {
        zero: V::zero(),
        tiny: V::splat(TINY),
        one: V::splat(1.0),
        on_line: V::splat(ON_LINE),
        xmax: V::splat(X_MAX),
        xfast: V::splat(X_FAST),
        xcap: V::splat(X_CAP),
    };
    // Written without closures or Option combinators: everything must inline into the
    // `#[target_feature]` caller (an out-of-line SIMD helper would lose the feature).
    for block in coef.chunks(BLOCK) {
        let mut u = [V::zero(); 3];
        let mut segs = block.iter();
        if let Some(s0) = segs.next() {
            let g0 = stage_geom(s0, &pv, k.tiny);
            if let Some(s1) = segs.next() {
                let mut b = stage_dot::<V, MODEL>(g0, &k);
                let mut a = stage_geom(s1, &pv, k.tiny);
                for s in segs {
                    let next = stage_geom(s, &pv, k.tiny);
                    stage_accumulate::<V, MODEL>(&b, &k, &mut u);
                    b = stage_dot::<V, MODEL>(a, &k);
                    a = next;
                }
                stage_accumulate::<V, MODEL>(&b, &k, &mut u);
                stage_accumulate::<V, MODEL>(&stage_dot::<V, MODEL>(a, &k), &k, &mut u);
            } else {
                stage_accumulate::<V, MODEL>(&stage_dot::<V, MODEL>(g0, &k), &k, &mut u);
            }
        }
        u[0].add_to_f64(&mut acc[0]);
        u[1].add_to_f64(&mut acc[1]);
        u[2].add_to_f64(&mut acc[2]);
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    //! AVX-512F implementation of [`Lanes`](super::Lanes). Only reachable after
    //! `is_x86_feature_detected!("avx512f")`.
    use super::{AccLanes, LANES, Lanes, SegCoef, TargetLanes};
    use std::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub(super) struct Z(pub(super) __m512);

    // SAFETY (whole impl): a `Z` only exists inside functions compiled with
    // `#[target_feature(enable = "avx512f")]`, which are only called after run-time detection,
    // and every method is inlined into them.
    impl Lanes for Z {
        #[inline(always)]
        fn splat(x: f32) -> Self {
            Z(unsafe { _mm512_set1_ps(x) })
        }
        #[inline(always)]
        fn zero() -> Self {
            Z(unsafe { _mm512_setzero_ps() })
        }
        #[inline(always)]
        fn load(x: &[f32; LANES]) -> Self {
            // SAFETY: `x` holds 16 f32 (unaligned load).
            Z(unsafe { _mm512_loadu_ps(x.as_ptr()) })
        }
        #[inline(always)]
        fn add_to_f64(self, acc: &mut [f64; LANES]) {
            // SAFETY: `acc` holds 16 f64 (two unaligned 8-lane loads and stores).
            unsafe {
                let lo = _mm512_cvtps_pd(_mm512_castps512_ps256(self.0));
                let hi = _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(
                    _mm512_castps_pd(self.0),
                )));
                let p = acc.as_mut_ptr();
                _mm512_storeu_pd(p, _mm512_add_pd(_mm512_loadu_pd(p), lo));
                _mm512_storeu_pd(p.add(8), _mm512_add_pd(_mm512_loadu_pd(p.add(8)), hi));
            }
        }
        #[inline(always)]
        fn add(self, b: Self) -> Self {
            Z(unsafe { _mm512_add_ps(self.0, b.0) })
        }
        #[inline(always)]
        fn sub(self, b: Self) -> Self {
            Z(unsafe { _mm512_sub_ps(self.0, b.0) })
        }
        #[inline(always)]
        fn mul(self, b: Self) -> Self {
            Z(unsafe { _mm512_mul_ps(self.0, b.0) })
        }
        #[inline(always)]
        fn mul_add(self, b: Self, c: Self) -> Self {
            Z(unsafe { _mm512_fmadd_ps(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn mul_sub(self, b: Self, c: Self) -> Self {
            Z(unsafe { _mm512_fmsub_ps(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn neg_mul_add(self, b: Self, c: Self) -> Self {
            Z(unsafe { _mm512_fnmadd_ps(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn min(self, b: Self) -> Self {
            Z(unsafe { _mm512_min_ps(self.0, b.0) })
        }
        #[inline(always)]
        fn rsqrt(self) -> Self {
            // y0 with |ε| < 2⁻¹⁴; e = 1 − x y0² ≈ 2ε; 1/√x = y0 (1 − e)^{−1/2}
            // = y0 (1 + e/2 + 3e²/8 + …): one Newton step leaves (3/8) e² < 2⁻²⁷.
            let x = self;
            let y = Z(unsafe { _mm512_rsqrt14_ps(x.0) });
            let e = x.mul(y).neg_mul_add(y, Z::splat(1.0));
            y.mul(Z::splat(0.5)).mul_add(e, y)
        }
        #[inline(always)]
        fn recip(self) -> Self {
            // y0 with |ε| < 2⁻¹⁴; e = 1 − x y0; 1/x = y0 (1 + e + e² + …): error e² < 2⁻²⁸.
            let x = self;
            let y = Z(unsafe { _mm512_rcp14_ps(x.0) });
            let e = x.neg_mul_add(y, Z::splat(1.0));
            y.mul_add(e, y)
        }
        #[inline(always)]
        fn one_minus_exp_neg(self) -> Self {
            // z = −x = k ln2 + r, |r| ≤ ln2/2 (Cody–Waite split of ln2, 9-bit head);
            // e^z − 1 = 2^k (e^r − 1) + 2^k − 1, so 1 − e^z = (1 − 2^k) − 2^k p(r).
            const LN2_HI: f32 = f32::from_bits(0x3F31_8000); // 0.693359375
            const LN2_LO: f32 = -2.121_944_4e-4; // ln 2 − LN2_HI
            let z = Z::zero().sub(self);
            let k = Z(unsafe {
                _mm512_roundscale_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(
                    z.mul(Z::splat(std::f32::consts::LOG2_E)).0,
                )
            });
            let r = k.neg_mul_add(Z::splat(LN2_HI), z);
            let r = k.neg_mul_add(Z::splat(LN2_LO), r);
            // p(r) = e^r − 1 = r (1 + r/2! + … + r⁶/7!), truncation r⁸/8! < 1.5e-8 |r|;
            // Estrin's scheme (3 dependent levels).
            const C: [f32; 7] = [
                1.0,
                1.0 / 2.0,
                1.0 / 6.0,
                1.0 / 24.0,
                1.0 / 120.0,
                1.0 / 720.0,
                1.0 / 5040.0,
            ];
            let r2 = r.mul(r);
            let r4 = r2.mul(r2);
            let e0 = Z::splat(C[1]).mul_add(r, Z::splat(C[0]));
            let e1 = Z::splat(C[3]).mul_add(r, Z::splat(C[2]));
            let e2 = Z::splat(C[5]).mul_add(r, Z::splat(C[4]));
            let f0 = e1.mul_add(r2, e0);
            let f1 = Z::splat(C[6]).mul_add(r2, e2);
            let q = f1.mul_add(r4, f0);
            let p = q.mul(r);
            let two_k = Z(unsafe { _mm512_scalef_ps(_mm512_set1_ps(1.0), k.0) });
            two_k.neg_mul_add(p, Z::splat(1.0).sub(two_k))
        }
        #[inline(always)]
        fn keep_gt(self, thr: Self, a: Self) -> Self {
            Z(unsafe {
                let m = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(self.0, thr.0);
                _mm512_maskz_mov_ps(m, a.0)
            })
        }
        #[inline(always)]
        fn select_gt(self, thr: Self, a: Self, b: Self) -> Self {
            Z(unsafe {
                let m = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(self.0, thr.0);
                _mm512_mask_blend_ps(m, b.0, a.0)
            })
        }
        #[inline(always)]
        fn all_gt(self, thr: Self) -> bool {
            unsafe { _mm512_cmp_ps_mask::<_CMP_GT_OQ>(self.0, thr.0) == 0xFFFF }
        }
    }

    /// # Safety
    /// The CPU must support AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn accumulate(
        model: u8,
        coef: &[SegCoef],
        p: &TargetLanes,
        acc: &mut AccLanes,
    ) {
        super::accumulate_generic::<Z>(model, coef, p, acc);
    }
}

/// Loads targets `first..first + n` (1 ≤ n ≤ [`LANES`]) into lanes in the local frame of
/// `origin`; missing lanes repeat the last target (their results are discarded; every lane is
/// computed independently).
fn gather_lanes(targets: &Points, origin: [f64; 3], first: usize, n: usize) -> TargetLanes {
    let mut p = [[0.0; LANES]; 3];
    for l in 0..LANES {
        let i = first + l.min(n - 1);
        let q = to_local(targets.get(i), origin);
        p[0][l] = q[0];
        p[1][l] = q[1];
        p[2][l] = q[2];
    }
    p
}

/// Evaluates targets `start..start + out.len()` into `out` (one task of the direct sum).
fn direct_chunk(prep: &Prepared32, targets: &Points, start: usize, out: &mut [[f64; 3]], isa: Isa) {
    for (v, o) in out.chunks_mut(LANES).enumerate() {
        let p = gather_lanes(targets, prep.origin, start + v * LANES, o.len());
        let mut acc = [[0.0; LANES]; 3];
        prep.accumulate(&p, &mut acc, isa);
        for (l, ol) in o.iter_mut().enumerate() {
            *ol = [acc[0][l], acc[1][l], acc[2][l]];
        }
    }
}

fn check_io(targets: &Points, out: &[[f64; 3]]) {
    targets.assert_consistent();
    assert_eq!(
        out.len(),
        targets.len(),
        "out must have one entry per target"
    );
}

fn run_serial(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    out: &mut [[f64; 3]],
    isa: Isa,
) {
    check_io(targets, out);
    let prep = Prepared32::new(segments, core, false);
    for (c, o) in out.chunks_mut(CHUNK_TARGETS).enumerate() {
        direct_chunk(&prep, targets, c * CHUNK_TARGETS, o, isa);
    }
}

/// Velocity \[m/s\] induced at every target by every segment, direct summation in single
/// precision (f32 arithmetic, f64 in and out), parallel over chunks of targets with rayon's
/// current pool; `out` has `targets.len()` entries and is overwritten. Bitwise independent of the
/// thread count.
pub fn induced_velocity_f32(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    out: &mut [[f64; 3]],
) {
    check_io(targets, out);
    let prep = Prepared32::new(segments, core, true);
    out.par_chunks_mut(CHUNK_TARGETS)
        .enumerate()
        .for_each(|(c, o)| direct_chunk(&prep, targets, c * CHUNK_TARGETS, o, Isa::Auto));
}

/// The same on the calling thread only (bitwise equal).
pub fn induced_velocity_f32_serial(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    out: &mut [[f64; 3]],
) {
    run_serial(segments, targets, core, out, Isa::Auto);
}

/// The portable scalar fallback of [`induced_velocity_f32`], on the calling thread, whatever the
/// CPU (for tests: machines with AVX-512 never run it otherwise). Agrees with the vector path to
/// f32 accuracy, not bitwise.
#[doc(hidden)]
pub fn induced_velocity_f32_scalar(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    out: &mut [[f64; 3]],
) {
    run_serial(segments, targets, core, out, Isa::Scalar);
}

#[cfg(test)]
mod tests {
    //! The AVX-512 primitives against f64 references, and the exactness the Lamb–Oseen skip
    //! relies on.
    use super::*;

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn primitives(x: &[f32; LANES]) -> [[f32; LANES]; 3] {
        use avx512::Z;
        let v = Z::load(x);
        let mut out = [[0.0; LANES]; 3];
        for (o, r) in out.iter_mut().zip([
            v.rsqrt(),
            v.recip(),
            v.min(Z::splat(X_MAX)).one_minus_exp_neg(),
        ]) {
            let mut tmp = [0.0f32; LANES];
            // SAFETY: `tmp` holds 16 f32.
            unsafe { std::arch::x86_64::_mm512_storeu_ps(tmp.as_mut_ptr(), r.0) };
            *o = tmp;
        }
        out
    }

    /// Runs `primitives` on `xs` in vectors of 16 (None without AVX-512).
    fn run(xs: &[f32]) -> Option<Vec<[f32; 3]>> {
        #[cfg(target_arch = "x86_64")]
        {
            if crate::biot_savart::has_avx512() {
                let mut res = Vec::with_capacity(xs.len());
                for c in xs.chunks(LANES) {
                    let mut x = [c[c.len() - 1]; LANES];
                    x[..c.len()].copy_from_slice(c);
                    // SAFETY: AVX-512F was detected just above.
                    let r = unsafe { primitives(&x) };
                    res.extend((0..c.len()).map(|l| [r[0][l], r[1][l], r[2][l]]));
                }
                return Some(res);
            }
        }
        let _ = xs;
        None
    }

    #[test]
    fn rsqrt_recip_and_one_minus_exp_are_f32_accurate() {
        // Log-spaced x over the whole range the kernel uses: 1/√ and 1/x within 2⁻²³ (the
        // refined estimates are within 2⁻²⁷ before rounding), 1 − e^{−x} within 4 u relative
        // (polynomial truncation < 1.5e-8 plus a few roundings), also for x down to 1e-30.
        let mut xs = Vec::new();
        let mut x = 1e-30f64;
        while x < 1e30 {
            xs.push(x as f32);
            x *= 1.001;
        }
        let Some(r) = run(&xs) else { return };
        for (&x, r) in xs.iter().zip(&r) {
            let xd = f64::from(x);
            let rs = 1.0 / xd.sqrt();
            let rc = 1.0 / xd;
            assert!(
                (f64::from(r[0]) - rs).abs() <= rs * 2f64.powi(-23),
                "rsqrt({x})"
            );
            assert!(
                (f64::from(r[1]) - rc).abs() <= rc * 2f64.powi(-23),
                "recip({x})"
            );
            let e = -(-xd.min(f64::from(X_MAX))).exp_m1();
            assert!(
                (f64::from(r[2]) - e).abs() <= e * 4.0 * 2f64.powi(-24),
                "1 − exp(−{x}): {} vs {e}",
                r[2]
            );
        }
    }

    #[test]
    fn one_minus_exp_is_exactly_one_beyond_x_fast() {
        // Every f32 in (X_FAST, X_MAX] (2²⁰ values), and some beyond (clamped to X_MAX).
        let mut xs = Vec::new();
        let mut x = X_FAST.next_up();
        while x <= X_MAX {
            xs.push(x);
            x = x.next_up();
        }
        xs.extend([25.0, 1e3, 1e30, f32::MAX]);
        let Some(r) = run(&xs) else { return };
        for (&x, r) in xs.iter().zip(&r) {
            assert_eq!(r[2], 1.0, "1 − exp(−{x})");
        }
    }
}
