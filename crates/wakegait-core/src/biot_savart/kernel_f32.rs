//! Single-precision direct Biot–Savart kernel for free-wake velocity sums (DESIGN.md §6).
//!
//! The physics is that of [`biot_savart`](crate::biot_savart) (the f64 kernel, with which it
//! shares the lane operations, the segment pipeline and the chunking of `driver`): for a segment A→B with
//! circulation Γ and a target P, with r1 = P−A, r2 = P−B, r0 = B−A,
//!
//! u = Γ/(4π) · g(ρ) (r1×r2)/|r1×r2|² · r0·(r1/|r1| − r2/|r2|),
//!
//! ρ = |r1×r2|/ℓ the distance from the segment's infinite line, ℓ = |r0| (Katz & Plotkin 2001,
//! *Low-Speed Aerodynamics*, 2nd ed., ch. 10), with the same four [`CoreModel`]s, the same
//! g(ρ) and the same treatment of radius ≤ 0 or non-finite (= no core). Only the scaling of
//! the core factor differs, to stay inside the f32 range: with x = |r1×r2|² k and
//! m1 = Γ k/(4π),
//!
//! | model | k | Γ/(4π) · g(ρ)/‖r1×r2‖² |
//! |---|---|---|
//! | [`CoreModel::None`] | 1/ℓ⁴, x = (ρ/ℓ)² | Γ/(4π)/(‖r1×r2‖² + 10⁻³⁰) where x > 10⁻²⁴ (the f64 kernel's on-line test), else 0 |
//! | [`CoreModel::LambOseen`] | 1/(ℓ² r_c²), x = ρ²/r_c² | m1 (1 − e^{−x})/x |
//! | [`CoreModel::Vatistas`] | 1/(ℓ² r_c²), x = ρ²/r_c² | m1/√(1 + x²) |
//! | [`CoreModel::Scully`] | 1/(ℓ² r_c²), x = ρ²/r_c² | m1/(1 + x) |
//!
//! (Scully, like Vatistas, caps x at 10¹⁸ so that 1 + x stays finite; it has no AVX-512 body
//! and runs the AVX2 (pulp `V3`) instantiation of the one-division stages on an AVX-512 host,
//! see [`crate::simd`].)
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
//! * **Approximations** (in `avx512_f32`). 1/√x: `vrsqrt14ps` (|ε| < 2⁻¹⁴) and one Newton step, error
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
//! and accumulation of j; measured 0–10 % faster than the plain loop; the pipeline of `driver`,
//! shared with f64). Each target's velocity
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

use super::driver::{
    self, Body, Consts, F32_LANES as LANES, Geom, Isa, MODEL_LAMB_OSEEN, MODEL_NONE, MODEL_SCULLY,
    MODEL_VATISTAS, Model, VectorKernel,
};
use super::lanes::{Lanes, Scalar};
#[allow(unused_imports)]
use super::pulp_lanes::P32;
use super::{CoreModel, FOUR_PI, Points, Segments};
use crate::simd::SimdPath;
use std::ops::Range;

/// Segments per f32 partial sum; each block sum is added to the target's f64 accumulator.
const BLOCK: usize = 64;

/// Above this x = ρ²/r_c², 1 − e^{−x} rounds to exactly 1.0f32 (see the module docs).
pub(super) const X_FAST: f32 = 18.0;

/// One target vector: x, y, z of [`LANES`] targets in the local frame \[m\].
pub(super) type TargetLanes = [[f32; LANES]; 3];

/// f64 accumulators of one target vector \[m/s\].
pub(super) type AccLanes = [[f64; LANES]; 3];

/// Per-segment constants in the order the kernel reads them (36 bytes each):
/// A \[m\] (local frame), r0 = B − A \[m\], ℓ² \[m²\], m1, k (see [`Prepared32::new`]).
pub(super) type SegCoef = [f32; 9];

/// Added to squared lengths \[m²\] and to x so that 1/√ and 1/x stay finite at exact zeros; it
/// changes a value only below ≈ 2e-23, where the result does not depend on it.
pub(super) const TINY: f32 = 1e-30;
/// The singular model's "on the line" threshold on x = (ρ/ℓ)², the f64 kernel's
/// |r1×r2|² ≤ 10⁻²⁴ ℓ⁴.
pub(super) const ON_LINE: f32 = 1e-24;
/// x is clamped here before the exponential (e^{−20} is far below f32 resolution of 1 − e^{−x}).
pub(super) const X_MAX: f32 = 20.0;

/// Vatistas: x is capped here (ρ = 10⁹ r_c) so that 1 + x² stays finite in f32.
pub(super) const X_CAP: f32 = 1e18;

/// Segments preprocessed for the f32 kernel.
#[derive(Debug, Clone)]
pub(super) struct Prepared32 {
    pub(super) model: Model,
    /// Local origin O \[m\] (centre of the segments' bounding box).
    pub(super) origin: [f64; 3],
    pub(super) coef: Vec<SegCoef>,
}

impl Prepared32 {
    /// m1 and k per model: None m1 = Γ/(4π), k = 1/ℓ⁴; Lamb–Oseen, Vatistas and Scully
    /// m1 = Γ k/(4π), k = 1/(ℓ² r_c²). ℓ is that of the f32 end points. Degenerate segments
    /// (f32 end points equal or not finite, k or m1 not finite in f32) get all-zero constants
    /// and contribute exactly 0.
    fn new(segments: &Segments, core: CoreModel, parallel: bool) -> Self {
        Self::from_order(segments, core, None, parallel)
    }

    /// As [`Prepared32::new`] with the segments taken in the order `order` (indices into
    /// `segments`; the origin is that of all segments), used by the treecode's near field.
    pub(super) fn from_order(
        segments: &Segments,
        core: CoreModel,
        order: Option<&[usize]>,
        parallel: bool,
    ) -> Self {
        segments.assert_consistent();
        let rc = core.radius();
        let model = match (core, rc) {
            (CoreModel::LambOseen { .. }, Some(_)) => Model::LambOseen,
            (CoreModel::Vatistas { .. }, Some(_)) => Model::Vatistas,
            (CoreModel::Scully { .. }, Some(_)) => Model::Scully,
            _ => Model::None,
        };
        let rc = rc.unwrap_or(0.0);
        let origin = bounding_box_centre(segments);
        let n = order.map_or(segments.len(), <[usize]>::len);
        let one = |j: usize| -> SegCoef {
            let i = order.map_or(j, |o| o[j]);
            let a = to_local(segments.a(i), origin);
            let b = to_local(segments.b(i), origin);
            let r0 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let r064 = r0.map(f64::from);
            let l0sq = r064[0] * r064[0] + r064[1] * r064[1] + r064[2] * r064[2];
            let k = match model {
                Model::None => 1.0 / (l0sq * l0sq),
                _ => {
                    let rc = segments.core_radius_or(i, rc);
                    1.0 / (l0sq * rc * rc)
                }
            };
            let gs = segments.gamma[i] / FOUR_PI;
            let m1 = if model == Model::None { gs } else { gs * k };
            let (k32, m132, l32) = (k as f32, m1 as f32, l0sq as f32);
            if !(l0sq > 0.0) || !k32.is_finite() || !m132.is_finite() || !l32.is_finite() {
                return [0.0; 9];
            }
            [a[0], a[1], a[2], r0[0], r0[1], r0[2], l32, m132, k32]
        };
        let coef = driver::collect_coef(n, parallel, one);
        Self {
            model,
            origin,
            coef,
        }
    }

    /// Adds to `acc` the velocity at the targets `p` of all segments, in index order.
    fn accumulate(&self, p: &TargetLanes, acc: &mut AccLanes, isa: Isa) {
        match isa.path_for(self.model) {
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => {
                // SAFETY: the path is only selected when the CPU supports AVX-512F.
                unsafe { super::avx512_f32::accumulate(self.model, &self.coef, p, acc) };
            }
            path => {
                let all = 0..self.coef.len();
                let r = std::slice::from_ref(&all);
                accumulate_pulp::<LANES>(path, self.model, &self.coef, r, p, acc);
            }
        }
    }
}

impl VectorKernel<LANES> for Prepared32 {
    #[inline]
    fn eval(&self, targets: &Points, first: usize, n: usize, isa: Isa) -> AccLanes {
        let p = driver::gather(targets, first, n, |q| to_local(q, self.origin));
        let mut acc = [[0.0; LANES]; 3];
        self.accumulate(&p, &mut acc, isa);
        acc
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
pub(super) fn to_local(p: [f64; 3], o: [f64; 3]) -> [f32; 3] {
    [
        (p[0] - o[0]) as f32,
        (p[1] - o[1]) as f32,
        (p[2] - o[2]) as f32,
    ]
}

/// The f32 second and third stages (the f32 kernel's `m2` is its k, see [`Prepared32::new`]).
pub(super) struct F32;

impl<const N: usize> Body<f32, N> for F32 {
    /// Second pipeline stage: the square roots. Regularized models: `d1` := dot =
    /// r0·(r1/|r1| − r2/|r2|) \[m\]. Singular model, see `scale`: `d1` := a, `n1sq` := the
    /// denominator D, `n2sq` := b.
    #[inline(always)]
    fn dot<V: Lanes<f32, N>, const M: u8>(mut g: Geom<V>, c: &Consts<V>) -> Geom<V> {
        let i1 = g.n1sq.rsqrt();
        let i2 = g.n2sq.rsqrt();
        let t2 = g.d2.mul(i2);
        let dot = g.d1.mul_sub(i1, t2);
        if M == MODEL_NONE {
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
    fn scale<V: Lanes<f32, N>, const M: u8>(g: &Geom<V>, c: &Consts<V>) -> V {
        match M {
            MODEL_NONE => {
                // m1 = Γ/(4π), x = (ρ/ℓ)²; s = m1 (a/D) b where x > 10⁻²⁴ (not on the line), else
                // 0: beside the segment a = dot, D = |r1×r2|² + TINY, b = 1; beyond its ends
                // a = (d1 + d2)/(|r1||r2|), D = d1/|r1| + d2/|r2|, b = 1/(|r1||r2|) (ordered so
                // that no intermediate leaves the f32 range before the result does).
                let x = g.c2.mul(g.m2);
                let s = g.d1.mul(g.n1sq.recip()).mul(g.n2sq);
                x.keep_gt(c.on_line, g.m1.mul(s))
            }
            MODEL_LAMB_OSEEN => {
                // x = ρ²/r_c²; m1·h(x), h(x) = (1 − e^{−x})/x. Where every lane is outside the
                // core (x > X_FAST) 1 − e^{−x} is exactly 1.0 and 1.0·y = y: skipping the
                // exponential changes speed, never bits.
                let x = g.c2.mul_add(g.m2, c.tiny);
                let mut h = x.recip();
                if !x.all_gt(c.xfast) {
                    h = x.min(c.xmax).one_minus_exp_neg().mul(h);
                }
                g.m1.mul(h).mul(g.d1)
            }
            MODEL_SCULLY => {
                // x = ρ²/r_c² (capped so that 1 + x stays finite); m1/(1 + x).
                let x = g.c2.mul(g.m2).min(c.xcap);
                g.m1.mul(x.add(c.one).recip()).mul(g.d1)
            }
            _ => {
                // x = ρ²/r_c² (capped so that 1 + x² stays finite); m1/√(1 + x²).
                let x = g.c2.mul(g.m2).min(c.xcap);
                g.m1.mul(x.mul_add(x, c.one).rsqrt()).mul(g.d1)
            }
        }
    }
}

/// The f32 second and third stages of the paths without a reciprocal estimate (AVX2, NEON,
/// scalar): as `kernel_f64::F64OneDiv`, two square roots and one division per interaction for
/// the regularized models instead of [`F32`]'s five divider operations, with q1 = |r1|,
/// q2 = |r2|:
///
/// m1 h(x)·dot = m1 · (1 − e^{−x})(d1 q2 − d2 q1) / max(x q1 q2, tiny)
///
/// (Vatistas: x q1 q2 → q1 q2 √(1 + x²); Scully: → q1 q2 (1 + x)). The floor changes a value only where
/// x q1 q2 < 10⁻³⁰ (ρ ≲ 10⁻¹³ r_c for targets within metres, far below the f32 resolution of
/// the coordinates); m1 multiplies last so that no intermediate leaves the f32 range before
/// the result does. The singular model keeps [`F32`]'s cancellation-free form.
pub(super) struct F32OneDiv;

impl<const N: usize> Body<f32, N> for F32OneDiv {
    /// One segment at a time: on the AVX2 Zen 3 as fast as the three-stage pipeline or
    /// faster (fewer spills of the 16 registers; design evaluation 2.62-2.77 s against
    /// 2.86-2.88 s CPU, 1 thread, loaded).
    const PIPELINED: bool = false;
    /// Regularized models: `d1` := d1 q2 − d2 q1 \[m³\], `n1sq` := q1 q2 \[m²\].
    #[inline(always)]
    fn dot<V: Lanes<f32, N>, const M: u8>(mut g: Geom<V>, c: &Consts<V>) -> Geom<V> {
        if M == MODEL_NONE {
            return <F32 as Body<f32, N>>::dot::<V, M>(g, c);
        }
        let q1 = g.n1sq.sqrt();
        let q2 = g.n2sq.sqrt();
        g.d1 = g.d1.mul_sub(q2, g.d2.mul(q1));
        g.n1sq = q1.mul(q2);
        g
    }

    #[inline(always)]
    fn scale<V: Lanes<f32, N>, const M: u8>(g: &Geom<V>, c: &Consts<V>) -> V {
        match M {
            MODEL_NONE => <F32 as Body<f32, N>>::scale::<V, M>(g, c),
            MODEL_LAMB_OSEEN => {
                // As in F32: where every lane has x > X_FAST, 1 − e^{−x} is exactly 1.0.
                let x = g.c2.mul_add(g.m2, c.tiny);
                let den = x.mul(g.n1sq).max(c.tiny);
                let num = if x.all_gt(c.xfast) {
                    g.d1
                } else {
                    x.min(c.xmax).one_minus_exp_neg().mul(g.d1)
                };
                g.m1.mul(num.div(den))
            }
            MODEL_SCULLY => {
                let x = g.c2.mul(g.m2).min(c.xcap);
                g.m1.mul(g.d1.div(x.add(c.one).mul(g.n1sq).max(c.tiny)))
            }
            _ => {
                let x = g.c2.mul(g.m2).min(c.xcap);
                let w = x.mul_add(x, c.one).sqrt();
                g.m1.mul(g.d1.div(w.mul(g.n1sq).max(c.tiny)))
            }
        }
    }
}

/// The kernel body for the model of a prepared set with the AVX-512 stages [`F32`] (see
/// [`accumulate_model`]).
/// Only the AVX-512 kernels (x86_64) use these stages: AVX2, NEON and scalar take the
/// one-division body.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) fn accumulate_generic<V: Lanes<f32, N>, const N: usize>(
    model: Model,
    coef: &[SegCoef],
    p: &[[f32; N]; 3],
    acc: &mut [[f64; N]; 3],
) {
    accumulate_body::<V, N, F32>(model, coef, std::slice::from_ref(&(0..coef.len())), p, acc);
}

/// The kernel body for the model of a prepared set with the stages `B`.
#[inline(always)]
pub(super) fn accumulate_body<V: Lanes<f32, N>, const N: usize, B: Body<f32, N>>(
    model: Model,
    coef: &[SegCoef],
    ranges: &[Range<usize>],
    p: &[[f32; N]; 3],
    acc: &mut [[f64; N]; 3],
) {
    match model {
        Model::None => accumulate_model::<V, N, B, MODEL_NONE>(coef, ranges, p, acc),
        Model::LambOseen => accumulate_model::<V, N, B, MODEL_LAMB_OSEEN>(coef, ranges, p, acc),
        Model::Vatistas => accumulate_model::<V, N, B, MODEL_VATISTAS>(coef, ranges, p, acc),
        Model::Scully => accumulate_model::<V, N, B, MODEL_SCULLY>(coef, ranges, p, acc),
    }
}

/// Splits the 16 target lanes into vectors of `H` lanes and runs the kernel body on each with
/// the lanes `V` (the same segments and blocks, in order, for every part).
#[inline(always)]
fn accumulate_split<V: Lanes<f32, H>, const H: usize, const L: usize>(
    model: Model,
    coef: &[SegCoef],
    ranges: &[Range<usize>],
    p: &[[f32; L]; 3],
    acc: &mut [[f64; L]; 3],
) {
    for h in 0..L / H {
        let ph: [[f32; H]; 3] = std::array::from_fn(|d| std::array::from_fn(|l| p[d][h * H + l]));
        let mut ah: [[f64; H]; 3] =
            std::array::from_fn(|d| std::array::from_fn(|l| acc[d][h * H + l]));
        accumulate_body::<V, H, F32OneDiv>(model, coef, ranges, &ph, &mut ah);
        for d in 0..3 {
            acc[d][h * H..(h + 1) * H].copy_from_slice(&ah[d]);
        }
    }
}

/// The f32 kernel body on AVX2 + FMA (pulp's `V3`, 8 lanes, see `pulp_lanes`).
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn accumulate_v3<const L: usize>(
    model: Model,
    coef: &[SegCoef],
    ranges: &[Range<usize>],
    p: &[[f32; L]; 3],
    acc: &mut [[f64; L]; 3],
) {
    accumulate_split::<P32<pulp::x86::V3>, 8, L>(model, coef, ranges, p, acc);
}

/// The f32 kernel body on NEON (pulp's `Neon`, 4 lanes).
///
/// # Safety
/// The CPU must support NEON.
#[cfg(target_arch = "aarch64")]
#[target_feature(enable = "neon")]
unsafe fn accumulate_neon<const L: usize>(
    model: Model,
    coef: &[SegCoef],
    ranges: &[Range<usize>],
    p: &[[f32; L]; 3],
    acc: &mut [[f64; L]; 3],
) {
    accumulate_split::<P32<pulp::aarch64::Neon>, 4, L>(model, coef, ranges, p, acc);
}

/// The f32 kernel on the pulp and scalar paths (not AVX-512, which has its own entries) at
/// `L` targets (16 for the direct sum, 8 for the treecode's near field, a multiple of the
/// path's lanes): adds to `acc` the velocity at `p` (local frame) of the segments in each
/// range of `ranges`, ranges in order, each in blocks of [`BLOCK`].
pub(super) fn accumulate_pulp<const L: usize>(
    path: SimdPath,
    model: Model,
    coef: &[SegCoef],
    ranges: &[Range<usize>],
    p: &[[f32; L]; 3],
    acc: &mut [[f64; L]; 3],
) {
    match path {
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx2 => {
            // SAFETY: the path is only selected when the CPU supports AVX2 and FMA.
            unsafe { accumulate_v3::<L>(model, coef, ranges, p, acc) };
        }
        #[cfg(target_arch = "aarch64")]
        SimdPath::Neon => {
            // SAFETY: the path is only selected when the CPU supports NEON.
            unsafe { accumulate_neon::<L>(model, coef, ranges, p, acc) };
        }
        _ => accumulate_body::<Scalar<f32, L>, L, F32OneDiv>(model, coef, ranges, p, acc),
    }
}

/// For every block of [`BLOCK`] segments, in order, sum their velocities at the [`LANES`]
/// targets in f32 (the shared pipeline, segments in index order) and add the block sum to the
/// f64 accumulators.
#[inline(always)]
fn accumulate_model<V: Lanes<f32, N>, const N: usize, B: Body<f32, N>, const M: u8>(
    coef: &[SegCoef],
    ranges: &[Range<usize>],
    p: &[[f32; N]; 3],
    acc: &mut [[f64; N]; 3],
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
    for block in ranges.iter().flat_map(|r| coef[r.clone()].chunks(BLOCK)) {
        let mut u = [V::zero(); 3];
        driver::pipeline::<f32, N, V, B, M>(block.iter(), &pv, &k, &mut u);
        u[0].add_to_f64(&mut acc[0]);
        u[1].add_to_f64(&mut acc[1]);
        u[2].add_to_f64(&mut acc[2]);
    }
}

/// The f32 direct sum with the instruction set `isa`, parallel or on the calling thread.
pub(super) fn run_isa(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    out: &mut [[f64; 3]],
    parallel: bool,
    isa: Isa,
) {
    driver::check_io(targets, out);
    let prep = Prepared32::new(segments, core, parallel);
    driver::run(&prep, targets, out, parallel, isa);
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
    run_isa(segments, targets, core, out, true, Isa::Auto);
}

/// The same on the calling thread only (bitwise equal).
pub fn induced_velocity_f32_serial(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    out: &mut [[f64; 3]],
) {
    run_isa(segments, targets, core, out, false, Isa::Auto);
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
    run_isa(segments, targets, core, out, false, Isa::Scalar);
}
