//! UVLM against Garrick (1936): mean thrust and power of a heaving and pitching strip
//! (DESIGN.md §5b; closed form and conventions in `tests/common/garrick.rs`, the lifting
//! line's check in `validation_garrick.rs`).
//!
//! Rigid rectangular wing, c = 0.15 m, span 10⁴ c, 8 elements, U = 1 m/s, ρ = 1.225,
//! prescribed planar wake without core growth; heave h0 cos ωt′ with ωh0/U = 0.01 and pitch
//! θ0 cos(ωt′ + ψ), θ0 = 0.5°, about ¼ or ¾ chord (the lifting line's amplitudes: linear
//! theory); means over the last of the periods run.

mod common;

use common::garrick::{garrick, theodorsen_exact};
use std::f64::consts::PI;
use wakegait_core::aero::{AeroModel, AeroParams};
use wakegait_core::geometry::{Mount, PitchAxis, Planform, WingParams};
use wakegait_core::kinematics::{BodyParams, FourierSeries, GaitParams, Morphing};
use wakegait_core::simulation::{CaseParams, SolverParams, simulate};
use wakegait_core::uvlm::UvlmParams;
use wakegait_core::wake::{WakeMode, WakeParams};

const THETA0_DEG: f64 = 0.5;
const HEAVE_VELOCITY: f64 = 0.01;

/// (C_T, C_P) of the UVLM for one motion.
fn uvlm(k: f64, fraction: f64, psi: f64, m: usize, spp: usize, periods: usize) -> (f64, f64) {
    let (c, u, rho) = (0.15, 1.0, 1.225);
    let b = 0.5 * c;
    let span = 1e4 * c;
    let omega = k * u / b;
    let period = 2.0 * PI / omega;
    let theta0 = THETA0_DEG.to_radians();
    let case = CaseParams {
        wing: WingParams {
            span,
            mean_chord: c,
            proximal_span: 0.25 * span,
            planform: Planform::Rectangular,
            mount: Mount::CENTRE_LINE,
            pitch_axis: PitchAxis::ChordFraction(fraction),
        },
        // Heave z = h0 sin φ and pitch θ0 sin(φ + ψ) are h0 cos ωt′ and θ0 cos(ωt′ + ψ) with
        // ωt′ = φ − π/2 (validation_garrick.rs).
        gait: GaitParams::symmetric(
            1.0 / period,
            0.0,
            Morphing::Rigid {
                flap: FourierSeries::constant(0.0),
                pitch: FourierSeries {
                    mean: 0.0,
                    cos: vec![theta0 * psi.sin()],
                    sin: vec![theta0 * psi.cos()],
                },
            },
        ),
        body: BodyParams {
            speed: u,
            pitch: 0.0,
            heave_amplitude: HEAVE_VELOCITY * u / omega,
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
            time_step: period / spp as f64,
            steps: periods * spp,
        },
        wake: WakeParams {
            mode: WakeMode::Prescribed,
            core_growth: None,
            ..WakeParams::default()
        },
        snapshot_steps: vec![],
    };
    let r = simulate(&case, &mut |_| {}).unwrap();
    let area = r.reference_area();
    let thrust = r.mean_force_last_cycle(spp).x;
    let power = r.mean_power_last_cycle(spp);
    (
        thrust / (0.5 * rho * u * u * area),
        power / (0.5 * rho * u * u * u * area),
    )
}

/// (UVLM error of C_T, of C_P) on the scale |C_T| + C_P of Garrick (exact C(k)).
fn compare(
    k: f64,
    fraction: f64,
    psi_deg: f64,
    m: usize,
    spp: usize,
    periods: usize,
) -> (f64, f64) {
    let psi = psi_deg.to_radians();
    let (ct, cp) = uvlm(k, fraction, psi, m, spp, periods);
    let b_over_u = 1.0;
    let h0_over_b = HEAVE_VELOCITY / k * b_over_u;
    let (ct_g, cp_g) = garrick(
        k,
        h0_over_b,
        THETA0_DEG.to_radians(),
        2.0 * fraction - 1.0,
        psi,
        theodorsen_exact(k),
    );
    let scale = ct_g.abs() + cp_g.abs();
    let (et, ep) = ((ct - ct_g).abs() / scale, (cp - cp_g).abs() / scale);
    println!(
        "axis {fraction:.2} k {k:.2} psi {psi_deg:5.1}: C_T {ct:+.4e} (Garrick {ct_g:+.4e}) err {et:.2e}; C_P {cp:+.4e} ({cp_g:+.4e}) err {ep:.2e}"
    );
    (et, ep)
}

/// Periods covering at least 50 semichords of travel, at least 2, plus the measured one.
fn periods_for(k: f64) -> usize {
    ((50.0 / (2.0 * PI / k)).ceil() as usize).max(2) + 1
}

/// Light CI version: k = 0.5, ψ = 0° and 90°, both axes, 4 × 8 panels, 40 steps per period
/// (a wake row every 0.16 c). Tolerance 10 % of |C_T| + C_P: the same resolution gives the
/// plunge lift amplitude to 6.7 % (`validation_uvlm_theodorsen.rs`, first order in panels and
/// step), thrust and power are quadratic in it; measured worst 6.1 % (C_P, ¼ chord, ψ = 0°).
/// Other phases at this resolution reach 25 % where thrust and power are both small (see
/// [`garrick_sweep`]); these four are the phases of large thrust or power.
#[test]
fn heave_and_pitch_thrust_and_power_follow_garrick() {
    for fraction in [0.25, 0.75] {
        for psi in [0.0, 90.0] {
            let (et, ep) = compare(0.5, fraction, psi, 4, 40, 4);
            assert!(et < 0.1 && ep < 0.1, "axis {fraction} psi {psi}: {et} {ep}");
        }
    }
}

/// The sweep: axes ¼ and ¾ chord, ψ = 0° … 180° in 15° steps, k = 0.1, 0.25, 0.5, 1,
/// 20/k steps per period (a wake row every 0.16 c), 4 × 8 panels (7 min in release on 2
/// loaded cores). Measured worst error on |C_T| + C_P per (axis, k): ¼: 0.33 %, 2.1 %, 22 %,
/// 91 %; ¾: 0.32 %, 5.4 %, 25 %, 59 %. At k ≤ 0.25 (≥ 80 steps per period) the UVLM meets
/// Garrick; at 40 and 20 steps per period the first-order lag of the time discretization
/// (validation_uvlm_theodorsen.rs) dominates where thrust and power are both small (¼ chord
/// near ψ = 45–60°, ¾ chord near ψ = 120–135°, where |C_T| + C_P is a tenth of its largest).
/// Asserted: k ≤ 0.25 within 6 %; k = 0.5 and 1 printed.
#[test]
#[ignore = "7 min in release: the full sweep; the CI test runs k = 0.5 at four phases"]
fn garrick_sweep() {
    let mut worst: f64 = 0.0;
    for k in [0.1_f64, 0.25, 0.5, 1.0] {
        let spp = (20.0 / k).round() as usize;
        for fraction in [0.25, 0.75] {
            for j in 0..=12 {
                let (et, ep) = compare(k, fraction, 15.0 * j as f64, 4, spp, periods_for(k));
                if k <= 0.25 {
                    worst = worst.max(et).max(ep);
                }
            }
        }
    }
    println!("worst error at k <= 0.25: {worst:.3e}");
    assert!(worst < 0.06, "{worst}");
}
