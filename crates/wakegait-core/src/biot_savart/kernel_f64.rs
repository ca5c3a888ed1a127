//! The f64 direct kernel (DESIGN.md §6): u = Γ/(4π) · g(ρ)/|r1×r2|² · (r1×r2) ·
//! r0·(r1/|r1| − r2/|r2|) summed over segments in index order, 8 targets per vector.
//!
//! Per-segment constants (72 bytes, see [`Prepared::new`]): A \[m\], r0 = B − A \[m\], ℓ² \[m²\]
//! and two model constants m1, m2, so that the core factor needs no division by |r1×r2|²:
//!
//! | model | m1 | m2 | Γ/(4π) g(ρ)/|r1×r2|² |
//! |---|---|---|---|
//! | singular | Γ/(4π) | 10⁻²⁴ ℓ⁴ | m1/|r1×r2|² where |r1×r2|² > m2, else 0 |
//! | Lamb–Oseen | Γ k/(4π) | k = 1/(ℓ² r_c²) | m1 (1 − e^{−x})/x, x = |r1×r2|² k = ρ²/r_c² |
//! | Vatistas | Γ/(4π) | ℓ⁴ r_c⁴ | m1/√(|r1×r2|⁴ + m2) |
//! | Scully (Vatistas n = 1) | Γ/(4π) | ℓ² r_c² | m1/(|r1×r2|² + m2), no square root |
//!
//! # Vector implementation
//!
//! The AVX-512 path uses `std::arch` intrinsics behind run-time detection (pulp's AVX-512
//! backend needs its `x86-v4` feature, not enabled in the workspace, and its portable trait has
//! no `rsqrt14`/`scalef`); other CPUs get the portable fallback of the same algorithm. The
//! refinements of 1/√x, 1/x and 1 − e^{−x} are documented in `avx512_f64`. When all 8 lanes
//! are outside the core (x > 40), 1 − e^{−x} rounds to exactly 1.0 and the exponential is
//! skipped: speed depends on the geometry, the bits do not. The segment loop is the shared
//! three-stage pipeline of `driver`.
//!
//! The Scully model has no AVX-512 body: on an AVX-512 host it runs the AVX2 (pulp `V3`)
//! instantiation of [`F64OneDiv`] ([`crate::simd`], "Models without an AVX-512 body"); its
//! [`F64`] branch is compiled but only reached by the scalar-lane tests.
//!
//! Cost per 8 interactions, in 512-bit instructions on the two FMA ports: ≈ 55 (Lamb–Oseen
//! outside the core, Vatistas, singular) and ≈ 75 (Lamb–Oseen inside the core). At the measured
//! peak of ≈ 4.6e9 FMA instructions/s per core (2.3 GHz × 2 ports) that bounds the kernel at
//! ≈ 6.7e8 (resp. 4.9e8) interactions/s per thread. Measured (benches/kernels.rs, which also
//! prints the instruction slots used): 4.1e8 (Lamb–Oseen), 5.8e8 (singular) per thread,
//! 8.2e8 and 9.4e8 on 2 threads, i.e. 60–80 % of that bound; the rest is the latency of the
//! dependency chain. The tests compare the vector kernel against
//! [`segment_velocity`](super::segment_velocity) at 1e-12.
//!
//! Units: positions \[m\], circulation [m²/s], velocity \[m/s\], core radius \[m\].

use super::driver::{
    self, Body, Consts, F64_LANES as LANES, Geom, Isa, MODEL_LAMB_OSEEN, MODEL_NONE, MODEL_SCULLY,
    MODEL_VATISTAS, Model, TargetLanes64 as TargetLanes, VectorKernel,
};
use super::lanes::{Lanes, Scalar};
#[allow(unused_imports)]
use super::pulp_lanes::P64;
use super::{CoreModel, FOUR_PI, ON_LINE_REL, Points, Segments, TINY_SQ, X_FAST, X_MAX};
use crate::simd::SimdPath;

/// Per-segment constants in the order the kernel reads them: A, r0, ℓ², m1, m2.
pub(crate) type SegCoef = [f64; 9];

/// The portable f64 lanes.
type Scalar8 = Scalar<f64, LANES>;

/// Segments preprocessed for the f64 vector kernel (array of structures, read sequentially).
#[derive(Debug, Clone)]
pub(crate) struct Prepared {
    pub(super) model: Model,
    pub(super) coef: Vec<SegCoef>,
}

impl Prepared {
    /// m1, m2 per model:
    /// * None: m1 = Γ/(4π), m2 = 10⁻²⁴ ℓ⁴ (on-line threshold of |r1×r2|²);
    /// * Lamb–Oseen: m1 = Γ/(4π)·k, m2 = k = 1/(ℓ² r_c²);
    /// * Vatistas: m1 = Γ/(4π), m2 = ℓ⁴ r_c⁴;
    /// * Scully: m1 = Γ/(4π), m2 = ℓ² r_c².
    ///
    /// Zero-length segments get Γ = 0 and harmless constants, so they add exactly 0.
    pub(crate) fn new(segments: &Segments, core: CoreModel, parallel: bool) -> Self {
        Self::from_order(segments, core, None, parallel)
    }

    /// As [`Prepared::new`] with the segments taken in the order `order` (indices into
    /// `segments`), used by the treecode. `parallel`: use rayon's current pool.
    pub(crate) fn from_order(
        segments: &Segments,
        core: CoreModel,
        order: Option<&[usize]>,
        parallel: bool,
    ) -> Self {
        segments.assert_consistent();
        let core = core.resolved();
        let model = match core {
            CoreModel::None => Model::None,
            CoreModel::LambOseen { .. } => Model::LambOseen,
            CoreModel::Vatistas { .. } => Model::Vatistas,
            CoreModel::Scully { .. } => Model::Scully,
        };
        let rc = core.radius().unwrap_or(0.0);
        let n = order.map_or(segments.len(), <[usize]>::len);
        let one = |j| {
            let i = order.map_or(j, |o| o[j]);
            let a = segments.a(i);
            let b = segments.b(i);
            let r0 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let l0sq = r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2];
            let mut gs = segments.gamma[i] / FOUR_PI;
            if !(l0sq >= TINY_SQ) {
                // Zero-length (or NaN) segment: no contribution at all.
                return [a[0], a[1], a[2], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
            }
            let rc = segments.core_radius_or(i, rc);
            let (m1, m2) = match model {
                Model::None => (gs, ON_LINE_REL * l0sq * l0sq),
                Model::LambOseen => {
                    let k = 1.0 / (l0sq * rc * rc);
                    if !k.is_finite() {
                        gs = 0.0;
                    }
                    (gs * k, if k.is_finite() { k } else { 0.0 })
                }
                Model::Vatistas => (gs, l0sq * l0sq * rc.powi(4)),
                Model::Scully => (gs, l0sq * rc * rc),
            };
            [a[0], a[1], a[2], r0[0], r0[1], r0[2], l0sq, m1, m2]
        };
        let coef = driver::collect_coef(n, parallel, one);
        Self { model, coef }
    }

    pub(crate) fn len(&self) -> usize {
        self.coef.len()
    }

    /// Adds to `acc` the velocity at the targets `p` of the prepared segments in each range of
    /// `ranges`, ranges in order and segments in index order.
    pub(crate) fn accumulate(
        &self,
        ranges: &[std::ops::Range<usize>],
        p: &TargetLanes,
        acc: &mut TargetLanes,
    ) {
        self.accumulate_isa(ranges, p, acc, Isa::Auto);
    }

    /// As [`Prepared::accumulate`] with the instruction set `isa`.
    fn accumulate_isa(
        &self,
        ranges: &[std::ops::Range<usize>],
        p: &TargetLanes,
        acc: &mut TargetLanes,
        isa: Isa,
    ) {
        match isa.path_for(self.model) {
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => {
                // SAFETY: the path is only selected when the CPU supports AVX-512F.
                unsafe { super::avx512_f64::accumulate(self.model, &self.coef, ranges, p, acc) };
            }
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => {
                // SAFETY: the path is only selected when the CPU supports AVX2 and FMA.
                unsafe { accumulate_v3(self.model, &self.coef, ranges, p, acc) };
            }
            #[cfg(target_arch = "aarch64")]
            SimdPath::Neon => {
                // SAFETY: the path is only selected when the CPU supports NEON.
                unsafe { accumulate_neon(self.model, &self.coef, ranges, p, acc) };
            }
            _ => {
                accumulate_body::<Scalar8, LANES, F64OneDiv>(self.model, &self.coef, ranges, p, acc)
            }
        }
    }
}

impl VectorKernel<LANES> for Prepared {
    #[inline]
    fn eval(&self, targets: &Points, first: usize, n: usize, isa: Isa) -> TargetLanes {
        let all = 0..self.len();
        let p = gather_lanes(targets, first, n);
        let mut acc = [[0.0; LANES]; 3];
        self.accumulate_isa(std::slice::from_ref(&all), &p, &mut acc, isa);
        acc
    }
}

/// Loads targets `first..first + n` (1 ≤ n ≤ 8) into lanes; missing lanes repeat the last
/// target (their results are discarded; every lane is computed independently).
fn gather_lanes(targets: &Points, first: usize, n: usize) -> TargetLanes {
    driver::gather(targets, first, n, |p| p)
}

/// The f64 second and third stages.
pub(crate) struct F64;

impl<const N: usize> Body<f64, N> for F64 {
    /// dot = r0·(r1/|r1| − r2/|r2|), stored in `d1`.
    #[inline(always)]
    fn dot<V: Lanes<f64, N>, const M: u8>(mut g: Geom<V>, _: &Consts<V>) -> Geom<V> {
        g.d1 = g.d1.mul_sub(g.n1sq.rsqrt(), g.d2.mul(g.n2sq.rsqrt()));
        g
    }

    /// s = Γ/(4π) g(ρ)/|r1×r2|² · dot (m1, m2: see [`Prepared::new`]).
    #[inline(always)]
    fn scale<V: Lanes<f64, N>, const M: u8>(g: &Geom<V>, k: &Consts<V>) -> V {
        let factor = match M {
            MODEL_NONE => g.c2.keep_gt(g.m2, g.m1.mul(g.c2.max(k.tiny).recip())),
            MODEL_LAMB_OSEEN => {
                // x = ρ²/r_c²; m1·h(x) with h(x) = (1 − e^{−x})/x. Where every lane is outside
                // the core (x > X_FAST) 1 − e^{−x} rounds to exactly 1.0 and 1.0·y = y, so
                // skipping the exponential changes speed, never bits.
                let x = g.c2.mul(g.m2).max(k.tiny);
                let mut h = x.recip();
                if !x.all_gt(k.xfast) {
                    h = x.min(k.xmax).one_minus_exp_neg().mul(h);
                }
                g.m1.mul(h)
            }
            MODEL_SCULLY => g.m1.mul(g.c2.add(g.m2).max(k.tiny).recip()),
            _ => g.m1.mul(g.c2.mul_add(g.c2, g.m2).max(k.tiny).rsqrt()),
        };
        factor.mul(g.d1)
    }
}

/// The f64 second and third stages of the paths without a reciprocal estimate (AVX2, NEON,
/// scalar), where every square root and division is a full-latency instruction on one
/// divider: the regularized models take **two square roots and one division** per
/// interaction instead of [`F64`]'s four (or five) divider operations. With q1 = |r1|,
/// q2 = |r2| (the squares + tiny),
///
/// h(x)·dot = (1 − e^{−x})/x · (d1/q1 − d2/q2) = (1 − e^{−x}) (d1 q2 − d2 q1) / (x q1 q2)
///
/// (Vatistas: x q1 q2 → q1 q2 √(|r1×r2|⁴ + m2); Scully: → q1 q2 (|r1×r2|² + m2), one
/// division and no third square root). The denominator is floored at tiny, which
/// changes a value only where x q1 q2 < 10⁻³⁰⁰, i.e. |r1×r2| ≲ 10⁻¹⁵⁰ m² (the interaction is
/// 0 there to the last bit of any result). The singular model keeps [`F64`]'s form (its on-line
/// threshold and 1/|r1×r2|² have no such floor). Measured on the AVX2 Zen 3: see
/// docs/performance.md, "AVX2 on an AVX2-only CPU (Zen 3)".
pub(crate) struct F64OneDiv;

impl<const N: usize> Body<f64, N> for F64OneDiv {
    /// One segment at a time: on the AVX2 Zen 3 as fast as the three-stage pipeline or
    /// faster (fewer spills of the 16 registers; design evaluation 2.62-2.77 s against
    /// 2.86-2.88 s CPU, 1 thread, loaded).
    const PIPELINED: bool = false;
    /// Regularized models: `d1` := d1 q2 − d2 q1 \[m³\], `n1sq` := q1 q2 \[m²\].
    #[inline(always)]
    fn dot<V: Lanes<f64, N>, const M: u8>(mut g: Geom<V>, k: &Consts<V>) -> Geom<V> {
        if M == MODEL_NONE {
            return <F64 as Body<f64, N>>::dot::<V, M>(g, k);
        }
        let q1 = g.n1sq.sqrt();
        let q2 = g.n2sq.sqrt();
        g.d1 = g.d1.mul_sub(q2, g.d2.mul(q1));
        g.n1sq = q1.mul(q2);
        g
    }

    #[inline(always)]
    fn scale<V: Lanes<f64, N>, const M: u8>(g: &Geom<V>, k: &Consts<V>) -> V {
        match M {
            MODEL_NONE => <F64 as Body<f64, N>>::scale::<V, M>(g, k),
            MODEL_LAMB_OSEEN => {
                // As in F64: where every lane has x > X_FAST, 1 − e^{−x} is exactly 1.0.
                let x = g.c2.mul(g.m2).max(k.tiny);
                let den = x.mul(g.n1sq).max(k.tiny);
                let num = if x.all_gt(k.xfast) {
                    g.d1
                } else {
                    x.min(k.xmax).one_minus_exp_neg().mul(g.d1)
                };
                g.m1.mul(num.div(den))
            }
            MODEL_SCULLY => {
                let w = g.c2.add(g.m2);
                g.m1.mul(g.d1.div(w.mul(g.n1sq).max(k.tiny)))
            }
            _ => {
                let w = g.c2.mul_add(g.c2, g.m2).max(k.tiny).sqrt();
                g.m1.mul(g.d1.div(w.mul(g.n1sq).max(k.tiny)))
            }
        }
    }
}

/// The kernel body for the model of a prepared set with the AVX-512 stages [`F64`] (see
/// [`accumulate_model`]).
/// Only the AVX-512 kernels (x86_64) use these stages: AVX2, NEON and scalar take the
/// one-division body.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) fn accumulate_generic<V: Lanes<f64, N>, const N: usize>(
    model: Model,
    coef: &[SegCoef],
    ranges: &[std::ops::Range<usize>],
    p: &[[f64; N]; 3],
    acc: &mut [[f64; N]; 3],
) {
    accumulate_body::<V, N, F64>(model, coef, ranges, p, acc);
}

/// The kernel body for the model of a prepared set with the stages `B`.
#[inline(always)]
pub(super) fn accumulate_body<V: Lanes<f64, N>, const N: usize, B: Body<f64, N>>(
    model: Model,
    coef: &[SegCoef],
    ranges: &[std::ops::Range<usize>],
    p: &[[f64; N]; 3],
    acc: &mut [[f64; N]; 3],
) {
    match model {
        Model::None => accumulate_model::<V, N, B, MODEL_NONE>(coef, ranges, p, acc),
        Model::LambOseen => accumulate_model::<V, N, B, MODEL_LAMB_OSEEN>(coef, ranges, p, acc),
        Model::Vatistas => accumulate_model::<V, N, B, MODEL_VATISTAS>(coef, ranges, p, acc),
        Model::Scully => accumulate_model::<V, N, B, MODEL_SCULLY>(coef, ranges, p, acc),
    }
}

/// Adds to `acc` the velocity at the targets `p` of every segment of every range, in order,
/// accumulated in the vector registers from `acc`'s values.
#[inline(always)]
fn accumulate_model<V: Lanes<f64, N>, const N: usize, B: Body<f64, N>, const M: u8>(
    coef: &[SegCoef],
    ranges: &[std::ops::Range<usize>],
    p: &[[f64; N]; 3],
    acc: &mut [[f64; N]; 3],
) {
    let pv = [V::load(&p[0]), V::load(&p[1]), V::load(&p[2])];
    let mut u = [V::load(&acc[0]), V::load(&acc[1]), V::load(&acc[2])];
    let k = Consts {
        zero: V::zero(),
        tiny: V::splat(TINY_SQ),
        one: V::splat(1.0),
        on_line: V::splat(ON_LINE_REL),
        xmax: V::splat(X_MAX),
        xfast: V::splat(X_FAST),
        xcap: V::splat(f64::MAX),
    };
    let segs = ranges.iter().flat_map(|r| coef[r.clone()].iter());
    driver::pipeline::<f64, N, V, B, M>(segs, &pv, &k, &mut u);
    u[0].store(&mut acc[0]);
    u[1].store(&mut acc[1]);
    u[2].store(&mut acc[2]);
}

/// Splits the 8 target lanes into `M` vectors of `H` lanes (H·M = 8) and runs the kernel body
/// on each with the lanes `V` (the same segments, in order, for every half).
#[inline(always)]
fn accumulate_split<V: Lanes<f64, H>, const H: usize>(
    model: Model,
    coef: &[SegCoef],
    ranges: &[std::ops::Range<usize>],
    p: &TargetLanes,
    acc: &mut TargetLanes,
) {
    for h in 0..LANES / H {
        let part = |a: &[f64; LANES]| -> [f64; H] { std::array::from_fn(|l| a[h * H + l]) };
        let ph = [part(&p[0]), part(&p[1]), part(&p[2])];
        let mut ah = [part(&acc[0]), part(&acc[1]), part(&acc[2])];
        accumulate_body::<V, H, F64OneDiv>(model, coef, ranges, &ph, &mut ah);
        for d in 0..3 {
            acc[d][h * H..(h + 1) * H].copy_from_slice(&ah[d]);
        }
    }
}

/// The f64 kernel body on AVX2 + FMA (pulp's `V3`, 4 lanes, see `pulp_lanes`).
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn accumulate_v3(
    model: Model,
    coef: &[SegCoef],
    ranges: &[std::ops::Range<usize>],
    p: &TargetLanes,
    acc: &mut TargetLanes,
) {
    accumulate_split::<P64<pulp::x86::V3>, 4>(model, coef, ranges, p, acc);
}

/// The f64 kernel body on NEON (pulp's `Neon`, 2 lanes).
///
/// # Safety
/// The CPU must support NEON.
#[cfg(target_arch = "aarch64")]
#[target_feature(enable = "neon")]
unsafe fn accumulate_neon(
    model: Model,
    coef: &[SegCoef],
    ranges: &[std::ops::Range<usize>],
    p: &TargetLanes,
    acc: &mut TargetLanes,
) {
    accumulate_split::<P64<pulp::aarch64::Neon>, 2>(model, coef, ranges, p, acc);
}

/// The f64 direct sum with the instruction set `isa`, parallel or on the calling thread.
pub(super) fn run_isa(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    out: &mut [[f64; 3]],
    parallel: bool,
    isa: Isa,
) {
    driver::check_io(targets, out);
    let prep = Prepared::new(segments, core, parallel);
    driver::run(&prep, targets, out, parallel, isa);
}

/// Velocity induced at every target by every segment, direct summation in f64, parallel over
/// chunks of targets (rayon's current pool). `out` has `targets.len()` entries \[m/s\]; it is
/// overwritten. Results do not depend on the number of threads (bitwise).
pub fn induced_velocity(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    out: &mut [[f64; 3]],
) {
    driver::check_io(targets, out);
    let prep = Prepared::new(segments, core, true);
    driver::run(&prep, targets, out, true, Isa::Auto);
}

/// As [`induced_velocity`] on the calling thread only; bitwise equal to it.
pub fn induced_velocity_serial(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    out: &mut [[f64; 3]],
) {
    driver::check_io(targets, out);
    let prep = Prepared::new(segments, core, false);
    driver::run(&prep, targets, out, false, Isa::Auto);
}

#[cfg(test)]
mod tests {
    //! The portable fallback must agree with the AVX-512 path (CI machines have AVX-512, so
    //! the fallback is otherwise never exercised).
    use super::*;
    use crate::fixtures::kernel_throughput_case;

    #[test]
    fn only_the_scully_model_leaves_the_avx512_path() {
        // The dispatch of every kernel (f64, f32, the f32 near field) goes through
        // `Isa::path_for`: Scully has no AVX-512 body and takes AVX2 in its place; the other
        // models keep the requested path.
        let avx512 = Isa::Path(SimdPath::Avx512);
        for m in [Model::None, Model::LambOseen, Model::Vatistas] {
            assert_eq!(avx512.path_for(m), SimdPath::Avx512, "{m:?}");
        }
        assert_eq!(
            avx512.path_for(Model::Scully),
            crate::simd::without_avx512(SimdPath::Avx512)
        );
        assert_ne!(avx512.path_for(Model::Scully), SimdPath::Avx512);
        for p in [SimdPath::Avx2, SimdPath::Scalar] {
            assert_eq!(Isa::Path(p).path_for(Model::Scully), p);
        }
        assert_eq!(
            Prepared::new(
                &Segments::default(),
                CoreModel::Scully { radius: 0.01 },
                false
            )
            .model,
            Model::Scully
        );
    }

    #[test]
    fn scalar_fallback_matches_vector_path() {
        let (segs, pts) = kernel_throughput_case(64, 500, 3);
        for core in [
            CoreModel::None,
            CoreModel::default(),
            CoreModel::LambOseen { radius: 1.0 },
            CoreModel::Vatistas { radius: 0.02 },
            CoreModel::Scully { radius: 0.02 },
        ] {
            let prep = Prepared::new(&segs, core, false);
            let ranges = [0..100, 100..prep.len()];
            for first in (0..pts.len()).step_by(LANES) {
                let p = gather_lanes(&pts, first, LANES);
                let mut fast = [[0.0; LANES]; 3];
                prep.accumulate(&ranges, &p, &mut fast);
                let mut slow = [[0.0; LANES]; 3];
                accumulate_body::<Scalar8, LANES, F64OneDiv>(
                    prep.model, &prep.coef, &ranges, &p, &mut slow,
                );
                for l in 0..LANES {
                    let mag = (0..3).map(|d| slow[d][l].abs()).fold(0.0, f64::max);
                    for d in 0..3 {
                        // 500 terms, each within a few ulp: 1e-12 of the largest component.
                        assert!(
                            (fast[d][l] - slow[d][l]).abs() <= 1e-12 * mag.max(1e-300),
                            "{core:?} target {} comp {d}: {} vs {}",
                            first + l,
                            fast[d][l],
                            slow[d][l]
                        );
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod pins {
    //! Bit pin of the f64 portable fallback (not reachable through a public function on an
    //! AVX-512 machine): FNV-1a over the output bits on `kernel_throughput_case(203, 515, 29)`,
    //! generated on the code before the f64/f32 driver merge (issue 13). A pin, not physics.
    use super::*;
    use crate::fixtures::kernel_throughput_case;

    #[test]
    fn f64_scalar_fallback_is_bitwise_pinned() {
        let (segs, pts) = kernel_throughput_case(203, 515, 29);
        let mut got = Vec::new();
        for core in [
            CoreModel::None,
            CoreModel::LambOseen { radius: 0.01 },
            CoreModel::LambOseen { radius: 10.0 },
            CoreModel::Vatistas { radius: 0.02 },
        ] {
            let prep = Prepared::new(&segs, core, false);
            let mut out = vec![[f64::NAN; 3]; pts.len()];
            driver::run(&prep, &pts, &mut out, false, Isa::Scalar);
            let mut h: u64 = 0xcbf2_9ce4_8422_2325;
            for b in out.iter().flatten().flat_map(|c| c.to_bits().to_le_bytes()) {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
            got.push(h);
        }
        // Pins in the order of the models above: the singular model's is the pre-refactor
        // output; the regularized ones are those of the one-division stages (issue 17).
        let pins: [u64; 4] = [
            0x7927_991d_b190_577f,
            0xbbe0_8623_bfaf_f24e,
            0xfeed_4991_0a6b_5c78,
            0x993b_a98d_5395_6927,
        ];
        assert_eq!(got, pins, "f64 scalar fallback output bits changed");
    }
}
