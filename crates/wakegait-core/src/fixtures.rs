//! Deterministic test and benchmark geometry (not public API: compiled for the crate's own
//! tests and with the `bench-fixtures` feature, which the CLI's `wakegait bench`, the core's
//! integration tests and its benches enable; hidden from the docs).
//!
//! Units: positions \[m\], circulation [m²/s].

use crate::aero::{AeroModel, AeroParams};
use crate::biot_savart::{CoreModel, Points, Segments};
use crate::geometry::{Mount, Planform, Spacing, WingParams};
use crate::kinematics::{BodyParams, FourierSeries, GaitParams, Morphing};
pub use crate::rng::SplitMix64;
use crate::simulation::{CaseParams, SolverParams};
pub use crate::treecode::fixture::wake_sheet_case;
use crate::uvlm::{BoundCore, MotionVelocity, TrailingLeg, UvlmParams, UvlmWakeStep};
use crate::wake::{CoreGrowth, CoreGrowthLaw, Symmetry, WakeMode, WakeParams};

/// Deterministic geometry for kernel throughput benchmarks (the CLI `wakegait bench` times
/// it): `n_segments` segments with random midpoints in the unit cube [0, 1]³ m, random
/// directions, lengths uniform in [0.005, 0.05] m and Γ uniform in [−1, 1] m²/s; `n_targets`
/// targets uniform in the same cube. The kernel is branch-free, so its speed does not depend on
/// the geometry.
pub fn kernel_throughput_case(
    n_targets: usize,
    n_segments: usize,
    seed: u64,
) -> (Segments, Points) {
    let mut rng = SplitMix64::new(seed);
    let mut segs = Segments::with_capacity(n_segments);
    for _ in 0..n_segments {
        let m = [rng.next_f64(), rng.next_f64(), rng.next_f64()];
        let len = rng.uniform(0.005, 0.05);
        let (ct, phi) = (
            rng.uniform(-1.0, 1.0),
            rng.uniform(0.0, std::f64::consts::TAU),
        );
        let st = (1.0 - ct * ct).sqrt();
        let h = [
            0.5 * len * st * phi.cos(),
            0.5 * len * st * phi.sin(),
            0.5 * len * ct,
        ];
        segs.push(
            [m[0] - h[0], m[1] - h[1], m[2] - h[2]],
            [m[0] + h[0], m[1] + h[1], m[2] + h[2]],
            rng.uniform(-1.0, 1.0),
        );
    }
    let mut pts = Points::with_capacity(n_targets);
    for _ in 0..n_targets {
        pts.push([rng.next_f64(), rng.next_f64(), rng.next_f64()]);
    }
    (segs, pts)
}

/// Best wall time of `reps` runs of `f` \[s\] (benchmarks, never assertions).
pub fn best_of(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = std::time::Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The factor `WAKEGAIT_TEST_SCALE` (0 < s ≤ 1, default 1) by which the expensive tests thin
/// their targets under emulation (`.ci/aarch64` runs them under qemu-user with 0.05). Only
/// targets are dropped: the segments, the geometry and every bound asserted at a kept target
/// stay the same. Panics (a test failure) naming the variable on a value outside (0, 1].
pub fn test_scale() -> f64 {
    let Ok(raw) = std::env::var("WAKEGAIT_TEST_SCALE") else {
        return 1.0;
    };
    match raw.trim().parse::<f64>() {
        Ok(s) if s > 0.0 && s <= 1.0 => s,
        _ => panic!("WAKEGAIT_TEST_SCALE = {raw:?}: expected a number in (0, 1]"),
    }
}

/// `n` targets thinned by [`test_scale`]: ⌈s·n⌉, but at least min(n, 100) (so the vector
/// lanes, the padding of a partial chunk and several parallel chunks are still exercised).
pub fn scaled_targets(n: usize) -> usize {
    ((test_scale() * n as f64).ceil() as usize).max(n.min(100))
}

/// The step that keeps one target in `round(1/s)` when a test takes every target of a list
/// (e.g. each lattice point of a wake sheet), [`test_scale`] s; 1 at full scale.
pub fn target_stride() -> usize {
    (1.0 / test_scale()).round().max(1.0) as usize
}

/// PteraSoftware 5.1.0's flapping case (`tests/data/ptera_flap/`, README there) in wakegait's
/// terms, with PteraSoftware's method choices: rigid rectangular wing, span 0.34 m, chord
/// 0.15 m, ±30° roll at 2 Hz, 1 m/s, 5° pitch, UVLM with `nc` chordwise and `ns` spanwise
/// panels per semi-wing (uniform), `spc` steps per cycle, 3 cycles, free wake by forward
/// Euler, direct f64 sums, and PteraSoftware's vortex cores: Scully's ρ²/(ρ² + r_c²) on the
/// bound and wake rings with r_c0 = 0.03 c̄ and, on the wake, r_c² = r_c0² + 4λ(ν + a₁|Γ|)τ,
/// λ = 1.25643, a₁ = 10⁻⁴, ν = 15.06·10⁻⁶ m²/s (PteraSoftware 5.1.0,
/// `_aerodynamics_functions._collapsed_velocities_from_line_vortices` and
/// `unsteady_ring_vortex_lattice_method`'s `wing_r_c0 = 0.03 * standard_mean_chord`; ν from
/// `flap_case.py`), written as the Bhagwat–Leishman law with ν' = λν and a₁' = λa₁
/// (δν' = λ(ν + a₁|Γ|)). Shared by
/// `tests/validation_uvlm_ptera.rs` and the CLI's `uvlm_bench` example.
pub fn ptera_flap_case(nc: usize, ns: usize, spc: usize) -> CaseParams {
    let f = 2.0;
    let rc0 = 0.03 * 0.15;
    let (lamb, squire, nu) = (1.25643, 1e-4, 15.06e-6);
    CaseParams {
        wing: WingParams {
            span: 0.34,
            mean_chord: 0.15,
            proximal_span: 0.085,
            planform: Planform::Rectangular,
            mount: Mount::CENTRE_LINE,
            pitch_axis: Default::default(),
        },
        gait: GaitParams::symmetric(
            f,
            0.0,
            Morphing::Rigid {
                flap: FourierSeries::sine(30f64.to_radians()),
                pitch: FourierSeries::constant(0.0),
            },
        ),
        body: BodyParams {
            speed: 1.0,
            pitch: 5f64.to_radians(),
            heave_amplitude: 0.0,
        },
        aero: AeroParams {
            model: AeroModel::Uvlm(UvlmParams {
                chordwise_panels: nc,
                bound_core: BoundCore::Model(CoreModel::Scully { radius: rc0 }),
                wake_step: UvlmWakeStep::Euler,
                motion_velocity: MotionVelocity::BackwardDifference,
                trailing_leg: TrailingLeg::PTERA,
            }),
            spanwise_spacing: Spacing::Uniform,
            added_mass: false,
            ..AeroParams::default()
        },
        solver: SolverParams {
            elements: 2 * ns,
            time_step: 1.0 / (f * spc as f64),
            steps: 3 * spc,
        },
        wake: WakeParams {
            mode: WakeMode::Free,
            core: CoreModel::Scully { radius: rc0 },
            core_growth: Some(CoreGrowth {
                law: CoreGrowthLaw::BhagwatLeishman { a1: lamb * squire },
                kinematic_viscosity: lamb * nu,
                strain_correction: false,
            }),
            symmetry: Symmetry::Auto,
            precision: crate::wake::Precision::F64,
            summation: crate::treecode::Summation::Direct,
            ..WakeParams::default()
        },
        snapshot_steps: vec![],
    }
}

/// A wake-like lattice: `rows` shed rows × `cols` span stations over 0.5 m × 0.34 m (x from 0,
/// y from −0.17 m), heaving ±5 cm along x with an elliptic spanwise envelope; each node (r, c)
/// has a streamwise (trailing) edge to (r + 1, c) and a spanwise (shed) edge to (r, c + 1),
/// both of Γ = 0.05 cos(2π r/rows) m²/s. 125 × 100 gives 25 000 segments (the vorticity
/// timings of `tests/validation_field.rs` and `examples/vorticity_rows.rs`).
pub fn heaving_wake_lattice(rows: usize, cols: usize) -> Segments {
    use std::f64::consts::PI;
    let node = |r: usize, c: usize| {
        let x = 0.5 * r as f64 / rows as f64;
        let y = -0.17 + 0.34 * c as f64 / cols as f64;
        [
            x,
            y,
            0.05 * (2.0 * PI * x / 0.5).sin() * (1.0 - (y / 0.17).powi(2)).max(0.0).sqrt(),
        ]
    };
    let mut s = Segments::default();
    for r in 0..rows {
        for c in 0..cols {
            let g = 0.05 * (2.0 * PI * r as f64 / rows as f64).cos();
            s.push(node(r, c), node(r + 1, c), g);
            s.push(node(r, c), node(r, c + 1), g);
        }
    }
    s
}
