//! UVLM against Theodorsen (1935): the lift of a plunging wing at a high aspect ratio
//! (DESIGN.md §5b; closed form and conventions in `tests/common/garrick.rs`).
//!
//! Rigid rectangular wing, c = 0.15 m, span 10⁴ c (a 2-D strip: 3-D effects ≈ 2/AR = 2e-4),
//! 8 elements, U = 1 m/s, ρ = 1.225, body heave z = h0 sin ωt with ωh0/U = 0.02 (linear
//! theory), prescribed (planar) wake without core growth, m chordwise panels. The first
//! harmonic of the lift per unit span over the last of 4 periods against Theodorsen's
//! L̂ = πρb²(−ω² ĥ_T) + 2πρUb C(k) iω ĥ_T (exact C(k), ĥ_T the downward plunge), both
//! the circulatory and the added-mass part (the UVLM's ∂G/∂t term).

mod common;

use common::garrick::theodorsen_exact;
use nalgebra::Complex;
use std::f64::consts::PI;
use wakegait_core::aero::{AeroModel, AeroParams};
use wakegait_core::geometry::{Mount, Planform, WingParams};
use wakegait_core::kinematics::{BodyParams, FourierSeries, GaitParams, Morphing};
use wakegait_core::simulation::{CaseParams, SolverParams, simulate};
use wakegait_core::uvlm::UvlmParams;
use wakegait_core::wake::{WakeMode, WakeParams};

/// (model, Theodorsen) complex lift amplitude per unit span [N/m] (x(t) = Re x̂ e^{iωt}).
fn plunge(k: f64, m: usize, steps_per_period: usize) -> (Complex<f64>, Complex<f64>) {
    let (c, u, rho) = (0.15, 1.0, 1.225);
    let b = 0.5 * c;
    let span = 1e4 * c;
    let omega = k * u / b;
    let period = 2.0 * PI / omega;
    let h0 = 0.02 * u / omega;
    let periods = 4;
    let case = CaseParams {
        wing: WingParams {
            span,
            mean_chord: c,
            proximal_span: 0.25 * span,
            planform: Planform::Rectangular,
            mount: Mount::CENTRE_LINE,
            pitch_axis: Default::default(),
        },
        gait: GaitParams::symmetric(
            1.0 / period,
            0.0,
            Morphing::Rigid {
                flap: FourierSeries::constant(0.0),
                pitch: FourierSeries::constant(0.0),
            },
        ),
        body: BodyParams {
            speed: u,
            pitch: 0.0,
            heave_amplitude: h0,
        },
        aero: AeroParams {
            model: AeroModel::Uvlm(UvlmParams {
                chordwise_panels: m,
                ..UvlmParams::default()
            }),
            density: rho,
            added_mass: false,
            ..AeroParams::default()
        },
        solver: SolverParams {
            elements: 8,
            time_step: period / steps_per_period as f64,
            steps: periods * steps_per_period,
        },
        wake: WakeParams {
            mode: WakeMode::Prescribed,
            core_growth: None,
            ..WakeParams::default()
        },
        snapshot_steps: vec![],
    };
    let r = simulate(&case, &mut |_| {}).unwrap();
    let last = &r.records[r.records.len() - steps_per_period..];
    let (mut lc, mut ls) = (0.0, 0.0);
    for rec in last {
        let wt = omega * rec.t;
        lc += rec.force.z * wt.cos();
        ls += rec.force.z * wt.sin();
    }
    let scale = 2.0 / steps_per_period as f64 / span;
    let model = Complex::new(lc * scale, -ls * scale);
    // z = h0 sin ωt: ĥ = −i h0 (up), ĥ_T = i h0 (down).
    let ht = Complex::new(0.0, h0);
    let iw = Complex::new(0.0, omega);
    let theory = ht * (-omega * omega) * (PI * rho * b * b)
        + theodorsen_exact(k) * iw * ht * (2.0 * PI * rho * u * b);
    (model, theory)
}

fn error(k: f64, m: usize, spp: usize) -> f64 {
    let (model, theory) = plunge(k, m, spp);
    let err = (model - theory).norm() / theory.norm();
    println!(
        "k {k}: m {m}, {spp} steps/period: |L| {:.6e} vs {:.6e}, phase {:.2} vs {:.2} deg, error {:.2e}",
        model.norm(),
        theory.norm(),
        model.arg().to_degrees(),
        theory.arg().to_degrees(),
        err
    );
    err
}

/// k = 0.5, refining panels and time step together (m, steps per period) = (2, 20) → (4, 40):
/// the error of the complex amplitude is first order (the backward-difference ∂G/∂t and the
/// shedding lag by a fraction of a step; measured 6.7 % at (4, 40), 3.6 % at (8, 80)), so it
/// must fall by at least 1.5× and be below 8 % at (4, 40).
#[test]
fn plunging_wing_lift_converges_to_theodorsen() {
    let coarse = error(0.5, 2, 20);
    let fine = error(0.5, 4, 40);
    assert!(fine < 0.08, "{fine}");
    assert!(coarse / fine > 1.5, "{coarse} -> {fine}");
}

/// The table behind the tolerances (k = 0.2, 0.5, 1 at (4, 40) and (8, 80); 30 s): measured
/// 11.1 → 5.9 %, 6.7 → 3.6 %, 16.2 → 11.4 %.
#[test]
#[ignore = "30 s: the full table; the CI test runs k = 0.5"]
fn plunging_wing_lift_table() {
    for k in [0.2, 0.5, 1.0] {
        let e: Vec<f64> = [(4, 40), (8, 80)]
            .iter()
            .map(|&(m, s)| error(k, m, s))
            .collect();
        assert!(e[1] < e[0], "k {k}: {e:?}");
    }
}
