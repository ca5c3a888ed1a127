//! Validation: aerodynamic power and propulsive efficiency (DESIGN.md §12).
//!
//! 1. Steady wing in uniform flight: no flapping motion, so the flapping power is zero to
//!    round-off (every point moves with the reference motion), whatever the loads.
//! 2. Harmonic plunge of a very-high-aspect-ratio rigid wing (AR 10⁴, c = 1 m, U = 1 m/s,
//!    amplitude ωh0/U = 0.01) against Garrick (1936, NACA Report 567): per unit span, mean
//!    input power P̄ = πρ U b ω² h0² F and mean thrust T̄ = πρ b ω² h0² (F² + G²), so
//!    η = (F² + G²)/F, with C(k) = F + iG (Jones' form: what the state space represents).
//!    The added mass does no net work over a cycle. Tolerances 5e-3 on P̄, T̄ and η: the
//!    Theodorsen test of the lift (validation_aero.rs) holds |C| to 2e-3 at these k, thrust and
//!    power are quadratic in it, and the force tilt adds O(α²) = 1e-4.

mod common;

use std::f64::consts::PI;
use wakegait_core::aero::WagnerCoefficients;
use wakegait_core::geometry::Planform;
use wakegait_core::kinematics::BodyParams;
use wakegait_core::simulation::simulate;

#[test]
fn a_steady_wing_needs_no_flapping_power() {
    let case = common::rigid_case(Planform::Rectangular, 1.2, 0.1, 5f64.to_radians());
    let r = simulate(&case, &mut |_| {}).unwrap();
    let last = r.records.last().unwrap();
    assert!(last.force.x.abs() > 1e-4, "the wing has drag");
    for rec in &r.records {
        assert!(
            rec.aero_power.abs() < 1e-12 * rec.force.norm().max(1e-300),
            "step {}: P = {}",
            rec.step,
            rec.aero_power
        );
    }
}

fn jones(k: f64) -> (f64, f64) {
    let w = WagnerCoefficients::default();
    let (mut f, mut g) = (1.0, 0.0);
    for j in 0..2 {
        // ψ ik/(ik + ε) = ψ k (k + iε)/(k² + ε²)
        let d = k * k + w.eps[j] * w.eps[j];
        f -= w.psi[j] * k * k / d;
        g -= w.psi[j] * k * w.eps[j] / d;
    }
    (f, g)
}

#[test]
fn harmonic_plunge_power_and_efficiency_follow_garrick() {
    let (chord, u, rho, span) = (1.0, 1.0, 1.225, 1e4);
    let b = 0.5 * chord;
    for k in [0.1, 0.5, 1.0] {
        let omega = 2.0 * u * k / chord;
        let period = 2.0 * PI / omega;
        let steps_per_period = 200;
        let periods = ((300.0 * chord / (2.0 * u)) / period).ceil() as usize + 2;
        let h0 = 0.01 * u / omega;
        let mut case = common::rigid_case(Planform::Rectangular, span, chord, 0.0);
        case.gait.frequency = 1.0 / period;
        case.body = BodyParams {
            speed: u,
            pitch: 0.0,
            heave_amplitude: h0,
        };
        case.solver.time_step = period / steps_per_period as f64;
        case.solver.steps = periods * steps_per_period;
        let r = simulate(&case, &mut |_| {}).unwrap();
        let power = r.mean_power_last_cycle(steps_per_period) / span;
        let thrust = r.mean_force_last_cycle(steps_per_period).x / span;
        let (f, g) = jones(k);
        let p_ref = PI * rho * u * b * omega * omega * h0 * h0 * f;
        let t_ref = PI * rho * b * omega * omega * h0 * h0 * (f * f + g * g);
        let eta = thrust * u / power;
        eprintln!(
            "k = {k}: P {power:.6e} (Garrick {p_ref:.6e}), T {thrust:.6e} ({t_ref:.6e}), η {eta:.5} ({:.5})",
            (f * f + g * g) / f
        );
        assert!((power / p_ref - 1.0).abs() < 5e-3, "k {k}: power");
        assert!((thrust / t_ref - 1.0).abs() < 5e-3, "k {k}: thrust");
        assert!(
            (eta / ((f * f + g * g) / f) - 1.0).abs() < 5e-3,
            "k {k}: efficiency"
        );
    }
}
