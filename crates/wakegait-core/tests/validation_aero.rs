//! Validation: the unsteady lifting line with Wagner's function (DESIGN.md §5, §10).
//!
//! 1. Wagner (sudden start): rectangular wing, AR = 10⁴ (span 10 km, chord 1 m), α = 2°, U = 1
//!    m/s, impulsive start from ξ = 0. Reference: R. T. Jones' Φ(s), s = 2Ut/c. Quantity: mid-span
//!    C_L(t)/(a0 sin α). Tolerance 1e-3 absolute: the 3-D correction at mid-span is ≈ 2/AR = 2e-4
//!    and the order-3 Rosenbrock-W integration at Δs = 0.04 semichords changes C_L/(a0 sin α)
//!    by 5e-9 when Δt is halved.
//! 2. Theodorsen (harmonic heave, no added mass): same wing, h = h0 sin ωt, h0ω/U = 0.01.
//!    Reference: Jones' C(k) = 1 − Σ ψ_j ik/(ik + ε_j), what the state space represents exactly,
//!    tolerance 2e-3 relative in amplitude and 2e-3 rad in phase (3-D effects ≈ 2/AR, residual
//!    Wagner transient e^{−0.0455·s} < 1e-5 after s ≥ 300, the order-3 integration at 200
//!    steps per period ≈ (2π/200)³ = 3e-5);
//!    and the exact C(k) = H1⁽²⁾/(H1⁽²⁾ + i H0⁽²⁾) (Bessel functions from libm), tolerance 2.5 %
//!    in magnitude (Jones' approximation error for k ≤ 2, DESIGN.md §10).
//! 3. Steady elliptic wing at AR = 4, 6, 8, 12, α = 3°: C_L = 2π sin α/(1 + 2/AR) within 1e-4
//!    relative (the model is linear in w/U = sin α; the elliptic Γ is the single Fourier mode
//!    a_1 exactly, the force tilt adds O(δ²) ≈ 1e-4) and the 2πα/(1 + 2/AR) within 1e-3
//!    (sin α/α = 0.99954); C_Di = C_L²/(π AR) within 2e-3 relative (the lift is tilted by
//!    atan(δ cos α/(1 − δ sin α)) instead of δ = w_ind/U: relative difference δ sin α ≤ 1e-3).

mod common;

use std::f64::consts::PI;
use wakegait_core::aero::WagnerCoefficients;
use wakegait_core::geometry::Planform;
use wakegait_core::kinematics::BodyParams;
use wakegait_core::simulation::simulate;

#[test]
fn wagner_sudden_start_follows_jones_phi() {
    let alpha = 2f64.to_radians();
    let mut case = common::rigid_case(Planform::Rectangular, 1e4, 1.0, alpha);
    // Δt = 0.02 c/U = 0.04 semichords; 2500 steps = 100 semichords.
    case.solver.time_step = 0.02;
    case.solver.steps = 2500;
    let r = simulate(&case, &mut |_| {}).unwrap();
    let mid = case.solver.elements / 2;
    let wagner = WagnerCoefficients::default();
    let mut worst: f64 = 0.0;
    for rec in &r.records {
        let s = 2.0 * rec.t / 1.0;
        let normalized = rec.lift_coefficient[mid] / (2.0 * PI * alpha.sin());
        worst = worst.max((normalized - wagner.phi(s)).abs());
        assert_close!(normalized, wagner.phi(s), 0.0, 1e-3);
    }
    // Φ(0) = 0.5: the first record is the impulsive start.
    assert_close!(
        r.records[0].lift_coefficient[mid] / (2.0 * PI * alpha.sin()),
        0.5,
        0.0,
        1e-3
    );
    assert!(worst > 0.0);
    // The bound circulation lags behind the lift (unsteady Kutta–Joukowski): at s = 1 the
    // circulation is below ½ U c C_L.
    let rec = &r.records[25];
    assert!(rec.gamma[mid] < 0.5 * 1.0 * 1.0 * rec.lift_coefficient[mid]);
}

/// Complex numbers as (re, im) to avoid a dependency for one test.
fn cmul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}
fn cdiv(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let d = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
}
fn cabs(a: (f64, f64)) -> f64 {
    a.0.hypot(a.1)
}

/// Jones' approximation of Theodorsen's function.
fn theodorsen_jones(k: f64) -> (f64, f64) {
    let w = WagnerCoefficients::default();
    let mut c = (1.0, 0.0);
    for j in 0..2 {
        let t = cdiv((0.0, k * w.psi[j]), (w.eps[j], k));
        c = (c.0 - t.0, c.1 - t.1);
    }
    c
}

/// Exact Theodorsen function from Hankel functions of the second kind, H_n = J_n − i Y_n.
fn theodorsen_exact(k: f64) -> (f64, f64) {
    let h1 = (libm::j1(k), -libm::y1(k));
    let h0 = (libm::j0(k), -libm::y0(k));
    let ih0 = cmul((0.0, 1.0), h0);
    cdiv(h1, (h1.0 + ih0.0, h1.1 + ih0.1))
}

#[test]
fn exact_theodorsen_matches_tables() {
    // C(0.5) = 0.59794 − 0.15071 i (STACK.md, scipy tables); 5 decimals.
    let c = theodorsen_exact(0.5);
    assert_close!(c.0, 0.59794, 0.0, 1e-5);
    assert_close!(c.1, -0.15071, 0.0, 1e-5);
}

#[test]
fn harmonic_heave_follows_theodorsen() {
    let chord = 1.0;
    let u = 1.0;
    for k in [0.05, 0.1, 0.3, 0.5, 1.0, 2.0] {
        let omega = 2.0 * u * k / chord;
        let period = 2.0 * PI / omega;
        let steps_per_period = 200;
        // At least 300 semichords of transient, then whole periods.
        let periods = ((300.0 * chord / (2.0 * u)) / period).ceil() as usize + 2;
        let h0 = 0.01 * u / omega;
        let mut case = common::rigid_case(Planform::Rectangular, 1e4, chord, 0.0);
        case.aero.added_mass = false;
        case.gait.frequency = 1.0 / period;
        case.body = BodyParams {
            speed: u,
            pitch: 0.0,
            heave_amplitude: h0,
        };
        case.solver.time_step = period / steps_per_period as f64;
        case.solver.steps = periods * steps_per_period;
        let r = simulate(&case, &mut |_| {}).unwrap();
        let mid = case.solver.elements / 2;
        // First harmonic of C_L over the last period, (2/N) Σ C_L e^{−iωt}.
        let last = r.last_cycle(steps_per_period);
        let (mut re, mut im) = (0.0, 0.0);
        for rec in last {
            re += rec.lift_coefficient[mid] * (omega * rec.t).cos();
            im -= rec.lift_coefficient[mid] * (omega * rec.t).sin();
        }
        let n = last.len() as f64;
        let measured = (2.0 * re / n, 2.0 * im / n);
        // Input α(t) = w/U = −ḣ/U = Re[A e^{iωt}] with A = −h0 ω/U.
        let a = -h0 * omega / u;
        let response = (measured.0 / (2.0 * PI * a), measured.1 / (2.0 * PI * a));
        let jones = theodorsen_jones(k);
        let exact = theodorsen_exact(k);
        assert_close!(cabs(response), cabs(jones), 2e-3, 0.0);
        let phase_err = (response.1.atan2(response.0) - jones.1.atan2(jones.0)).abs();
        assert!(phase_err < 2e-3, "k = {k}: phase error {phase_err:.2e} rad");
        assert_close!(cabs(response), cabs(exact), 0.025, 0.0);
        eprintln!(
            "k={k}: |C| model {:.5} jones {:.5} exact {:.5}; phase model {:.4} jones {:.4} exact {:.4}",
            cabs(response),
            cabs(jones),
            cabs(exact),
            response.1.atan2(response.0),
            jones.1.atan2(jones.0),
            exact.1.atan2(exact.0)
        );
    }
}

#[test]
fn steady_elliptic_wing_matches_lifting_line() {
    let alpha = 3f64.to_radians();
    for ar in [4.0, 6.0, 8.0, 12.0] {
        let mean_chord = 0.1;
        let span = ar * mean_chord;
        let case = common::settled_elliptic_case(span, mean_chord, alpha);
        let r = simulate(&case, &mut |_| {}).unwrap();
        let q_s = 0.5 * 1.225 * 1.0 * r.reference_area();
        let f = r.records.last().unwrap().force;
        let cl = f.z / q_s;
        let cdi = -f.x / q_s;
        let ar_exact = span * span / r.reference_area();
        assert_close!(
            cl,
            2.0 * PI * alpha.sin() / (1.0 + 2.0 / ar_exact),
            1e-4,
            0.0
        );
        assert_close!(cl, 2.0 * PI * alpha / (1.0 + 2.0 / ar_exact), 1e-3, 0.0);
        assert_close!(cdi, cl * cl / (PI * ar_exact), 2e-3, 0.0);
        // Uniform downwash: the circulation is elliptic, Γ_i / c_i the same for all elements.
        let g = &r.records.last().unwrap().gamma;
        let chords = r.elements.chords();
        let ratio0 = g[0] / chords[0];
        for i in 0..g.len() {
            assert_close!(g[i] / chords[i], ratio0, 1e-8, 0.0);
        }
        // ... which is the single Fourier mode a_1 sin θ (a = S⁻¹ Γ): higher modes vanish to
        // the 1e-8 relative level of the steady state.
        let ll = wakegait_core::aero::LiftingLine::new(&r.elements, case.aero);
        let mut xi = g.clone();
        xi.resize(3 * g.len(), 0.0);
        let a = ll.fourier_coefficients(&xi);
        for ak in &a[1..] {
            assert!(ak.abs() < 1e-7 * a[0].abs(), "a = {a:?}");
        }
    }
}
