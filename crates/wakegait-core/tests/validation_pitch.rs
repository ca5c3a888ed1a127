//! Validation: the pitch (feathering) axis anywhere along the chord, the non-circulatory
//! pitching couple and the profile drag (DESIGN.md §5, §10; issue 9 item 6).
//!
//! 1. **Theodorsen, harmonic pitch about several axes.** Reference: Theodorsen (1935, NACA
//!    Report 496), lift and pitching moment of a flat plate pitching as α = α0 sin ωt about an
//!    axis a·b behind mid-chord (formulas in `wakegait_core::aero`), with R. T. Jones' C(k) =
//!    1 − Σ ψ_j ik/(ik + ε_j), which the Wagner state space represents exactly. Case: rigid
//!    rectangular wing, span 10 km, chord 1 m (AR = 10⁴), U = 1 m/s, ρ = 1.225 kg/m³, α0 = 0.5°,
//!    axes at the leading edge, quarter chord, mid-chord and ¾ chord (`wing.pitch_axis` = 0,
//!    0.25, 0.5, 0.75; a = −1, −½, 0, ½), reduced frequencies k = ωb/U = 0.1, 0.3, 0.6, 1.0;
//!    200 steps per period after ≥ 300 semichords of transient. Quantity: the complex first
//!    harmonic of the vertical force and of the nose-up moment about the axis over the last
//!    period (moment from the one about the body origin: M_axis = M_o − x_a × F). Tolerance:
//!    lift 2e-3 of |L̄|, moment 2e-3 of (|M̄| + b|L̄|) (a lift error δL at an arm ~b moves the
//!    moment by b δL; the quarter-chord moment alone vanishes as k → 0). Error budget: 3-D
//!    effects ≈ 2/AR = 2e-4, the order-3 integration at 200 steps per period ≈ 3e-5, the
//!    residual Wagner transient e^{−0.0455·300} ≈ 1e-6, the non-linearity of sin α, cos α and of
//!    the force tilt ≈ α0² = 8e-5. Measured: lift errors 3e-5 … 3.3e-4 of |L̄| (largest at
//!    k = 0.1, the 3-D effect), moment errors ≤ 6 % of the moment tolerance. The test also checks that the non-circulatory couple
//!    (πρb⁴/8 α̈ + πρb³U/2 α̇) exceeds 5× the moment tolerance at k ≥ 0.3, so it would fail
//!    without it.
//! 2. **Axis points stay on the axis.** A rigid wing feathering about x_a: every point of the
//!    axis line keeps its position and has zero velocity; other points move as R_y(−α) about
//!    it (positions to 1e-15 m, velocities against a centred difference to 1e-7 m/s).
//! 3. **Profile drag of a steady wing.** Rectangular (AR 4) and elliptic (AR 8) wings at
//!    α = 4°, U = 1 m/s, C_d0 = 0.02: the drag rises by exactly C_d0 q S (S = Σ c_i Δs_i: every
//!    element's in-plane relative wind is U along −x, so the added force is ½ρU²c_i C_d0 Δs_i
//!    along −x) and the lift is unchanged; tolerance 1e-12 relative (round-off).

mod common;

use std::f64::consts::PI;
use wakegait_core::aero::WagnerCoefficients;
use wakegait_core::geometry::{PitchAxis, Planform};
use wakegait_core::kinematics::{FourierSeries, GaitParams, Kinematics, Morphing};
use wakegait_core::simulation::simulate;

type C = (f64, f64);
fn cmul(a: C, b: C) -> C {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}
fn cdiv(a: C, b: C) -> C {
    let d = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
}
fn cadd(a: C, b: C) -> C {
    (a.0 + b.0, a.1 + b.1)
}
fn scale(a: C, s: f64) -> C {
    (a.0 * s, a.1 * s)
}
fn cabs(a: C) -> f64 {
    a.0.hypot(a.1)
}

fn theodorsen_jones(k: f64) -> C {
    let w = WagnerCoefficients::default();
    let mut c = (1.0, 0.0);
    for j in 0..2 {
        let t = cdiv((0.0, k * w.psi[j]), (w.eps[j], k));
        c = (c.0 - t.0, c.1 - t.1);
    }
    c
}

/// Theodorsen's lift, nose-up moment about the axis and the non-circulatory couple per unit
/// span, complex amplitudes for α = Re[ᾱ e^{iωt}] (pure pitch).
fn theodorsen_pitch(rho: f64, u: f64, b: f64, a: f64, omega: f64, alpha: C) -> (C, C, C) {
    let k = omega * b / u;
    let ck = theodorsen_jones(k);
    let i_omega = (0.0, omega);
    let alpha_dot = cmul(i_omega, alpha);
    let alpha_ddot = scale(alpha, -omega * omega);
    // Q = U α + b (½ − a) α̇ (the ¾-chord normal velocity).
    let q = cadd(scale(alpha, u), scale(alpha_dot, b * (0.5 - a)));
    let circulatory = cmul(ck, q);
    let lift = cadd(
        scale(
            cadd(scale(alpha_dot, u), scale(alpha_ddot, -b * a)),
            PI * rho * b * b,
        ),
        scale(circulatory, 2.0 * PI * rho * u * b),
    );
    let moment = cadd(
        scale(
            cadd(
                scale(alpha_dot, -u * b * (0.5 - a)),
                scale(alpha_ddot, -b * b * (0.125 + a * a)),
            ),
            PI * rho * b * b,
        ),
        scale(circulatory, 2.0 * PI * rho * u * b * b * (a + 0.5)),
    );
    let couple = cadd(
        scale(alpha_dot, -0.5 * PI * rho * u * b * b * b),
        scale(alpha_ddot, -0.125 * PI * rho * b * b * b * b),
    );
    (lift, moment, couple)
}

fn rigid_pitching_case(
    fraction: f64,
    omega: f64,
    alpha0: f64,
) -> wakegait_core::simulation::CaseParams {
    let mut case = common::rigid_case(Planform::Rectangular, 1e4, 1.0, 0.0);
    case.wing.pitch_axis = PitchAxis::ChordFraction(fraction);
    case.gait = GaitParams::symmetric(
        omega / (2.0 * PI),
        0.0,
        Morphing::Rigid {
            flap: FourierSeries::constant(0.0),
            pitch: FourierSeries {
                mean: 0.0,
                cos: vec![0.0],
                sin: vec![alpha0],
            },
        },
    );
    case
}

#[test]
fn harmonic_pitch_about_several_axes_follows_theodorsen() {
    let (chord, u, rho) = (1.0, 1.0, 1.225);
    let b = 0.5 * chord;
    let alpha0 = 0.5f64.to_radians();
    for fraction in [0.0, 0.25, 0.5, 0.75] {
        let a = 2.0 * fraction - 1.0;
        let x_a = -fraction * chord;
        for k in [0.1, 0.3, 0.6, 1.0] {
            let omega = k * u / b;
            let period = 2.0 * PI / omega;
            let steps_per_period = 200;
            let periods = ((300.0 * b / u) / period).ceil() as usize + 2;
            let mut case = rigid_pitching_case(fraction, omega, alpha0);
            case.solver.time_step = period / steps_per_period as f64;
            case.solver.steps = periods * steps_per_period;
            let r = simulate(&case, &mut |_| {}).unwrap();
            let span: f64 = r.elements.ds.iter().sum();
            let last = r.last_cycle(steps_per_period);
            let n = last.len() as f64;
            let (mut lift, mut moment) = ((0.0, 0.0), (0.0, 0.0));
            for rec in last {
                let e = ((omega * rec.t).cos(), -(omega * rec.t).sin());
                let nose_up = -(rec.moment.y + x_a * rec.force.z);
                lift = cadd(lift, scale(e, 2.0 * rec.force.z / (n * span)));
                moment = cadd(moment, scale(e, 2.0 * nose_up / (n * span)));
            }
            // α0 sin ωt = Re[−i α0 e^{iωt}].
            let (l_ref, m_ref, couple) = theodorsen_pitch(rho, u, b, a, omega, (0.0, -alpha0));
            let l_tol = 2e-3 * cabs(l_ref);
            let m_tol = 2e-3 * (cabs(m_ref) + b * cabs(l_ref));
            let (dl, dm) = (
                cabs(cadd(lift, scale(l_ref, -1.0))),
                cabs(cadd(moment, scale(m_ref, -1.0))),
            );
            eprintln!(
                "axis {fraction:.2} k {k:.1}: |L| {:.4e} err {:.1e} ({:.1e} rel); |M| {:.4e} err {:.1e} (tol {:.1e}); |couple| {:.2e}",
                cabs(l_ref),
                dl,
                dl / cabs(l_ref),
                cabs(m_ref),
                dm,
                m_tol,
                cabs(couple)
            );
            assert!(
                dl <= l_tol,
                "axis {fraction}, k = {k}: lift error {dl:.3e} > {l_tol:.3e}"
            );
            assert!(
                dm <= m_tol,
                "axis {fraction}, k = {k}: moment error {dm:.3e} > {m_tol:.3e}"
            );
            if k >= 0.3 {
                assert!(
                    cabs(couple) > 5.0 * m_tol,
                    "the couple is not tested at k = {k}"
                );
            }
        }
    }
}

#[test]
fn points_on_the_pitch_axis_do_not_move() {
    let alpha0 = 20f64.to_radians();
    let fraction = 0.4;
    let mut case = rigid_pitching_case(fraction, 2.0 * PI, alpha0);
    case.body.speed = 0.0;
    let wing = wakegait_core::geometry::Wing::new(case.wing).unwrap();
    let elements = wakegait_core::geometry::BladeElements::new(&wing, 20).unwrap();
    let kin = Kinematics {
        wing,
        elements: elements.clone(),
        gait: case.gait.clone(),
        body: case.body,
    };
    let x_a = wing.pitch_axis_x();
    assert_close!(x_a, -0.4, 1e-15, 0.0);
    let t0 = kin.evaluate(0.0).unwrap();
    for t in [0.1, 0.37, 0.8] {
        let s = kin.evaluate(t).unwrap();
        let alpha = alpha0 * (2.0 * PI * t).sin();
        for i in 0..elements.n {
            // The quarter chord lies (x_q − x_a) ahead of the axis; R_y(−α) turns it about the
            // axis point (x_a, y, 0): nose up raises it by (x_q − x_a) sin α.
            let arm = -0.25 - x_a;
            let p = s.quarter_chord[i];
            let y = t0.quarter_chord[i].y;
            assert_close!(p.x, x_a + arm * alpha.cos(), 0.0, 1e-15);
            assert_close!(p.z, arm * alpha.sin(), 0.0, 1e-15);
            assert_close!(p.y, y, 0.0, 1e-15);
            // Velocity against a centred difference of the positions (still air: V_rel = −v).
            let h = 1e-6;
            let (sp, sm) = (kin.evaluate(t + h).unwrap(), kin.evaluate(t - h).unwrap());
            let v = (sp.quarter_chord[i] - sm.quarter_chord[i]) / (2.0 * h);
            assert!(
                (v + s.vrel_quarter_chord[i]).norm() < 1e-7,
                "velocity at element {i}"
            );
        }
    }
}

#[test]
fn profile_drag_of_a_steady_wing_rises_by_cd0_q_s() {
    let alpha = 4f64.to_radians();
    let cd0 = 0.02;
    for (planform, ar) in [(Planform::Rectangular, 4.0), (Planform::Elliptic, 8.0)] {
        let mean_chord = 0.1;
        let mut case = common::rigid_case(planform, ar * mean_chord, mean_chord, alpha);
        case.solver.elements = 24;
        case.solver.time_step = 0.05 * mean_chord;
        case.solver.steps = 2000;
        let base = simulate(&case, &mut |_| {}).unwrap();
        case.aero.profile_drag = cd0;
        let with = simulate(&case, &mut |_| {}).unwrap();
        let (f0, f1) = (
            base.records.last().unwrap().force,
            with.records.last().unwrap().force,
        );
        let q_s = 0.5 * case.aero.density * 1.0 * base.reference_area();
        assert_close!(-(f1.x - f0.x), cd0 * q_s, 1e-12, 0.0);
        assert_close!(f1.z, f0.z, 1e-12, 0.0);
        assert_close!(f1.y, f0.y, 0.0, 1e-15);
    }
}
