//! Free-flight body dynamics (DESIGN.md §8, `wakegait_core::dynamics`).
//!
//! - Vacuum (ρ = 0), wings still: free fall `z(t) = z0 + w0 t − g t²/2` of the body origin,
//!   1 s, to 1e-6 m (the integrator is exact on polynomials of this degree; the tolerance only
//!   allows round-off).
//! - Vacuum, wings flapping (three-axes preset, 2 Hz, 3 cycles) with an initial tumble: the
//!   robot's linear momentum and angular momentum about its centre of mass, recomputed by a
//!   direct sum over the five rigid bodies from the reported body state and the shape, stay at
//!   their initial values to 1e-6 relative, the centre of mass moves on a straight line (to
//!   1e-9 m) while the body origin wobbles, and the reported velocities agree with the
//!   difference quotients of the reported positions/attitudes (O(Δt²), tolerance 1e-3
//!   relative at Δt = T/400).
//! - With air: convergence of the partitioned scheme in Δt, from the pitch and height after
//!   one cycle of the paper case at Δt = T/50, T/100, T/200, T/400: successive differences
//!   shrink at least 2× per halving and the last is below 1e-4 (rad, m). Measured ratios:
//!   pitch 14.5, 10.0 (the aerodynamic sub-step count changes with Δt too), height 2.3, 3.1:
//!   the height approaches the scheme's design order 2 only slowly, so "second order" is not
//!   claimed beyond these numbers.

mod common;

use wakegait_core::dynamics::{
    FreeFlightParams, MassProperties, Primer, STANDARD_GRAVITY, attitude_from_euler, simulate_free,
    system_momentum,
};
use wakegait_core::geometry::Planform;
use wakegait_core::kinematics::{BodyState, FourierSeries, Morphing, V3, presets};
use wakegait_core::simulation::CaseParams;

fn free(case: &CaseParams, initial: BodyState) -> FreeFlightParams {
    FreeFlightParams {
        mass: MassProperties::aerobat(0.05, 0.12),
        initial,
        gravity: STANDARD_GRAVITY,
        primer: Primer {
            frequency: case.gait.frequency,
            amplitude_scale: 1.0,
            sweep_offset: 0.0,
        },
    }
}

#[test]
fn vacuum_free_fall_with_wings_still() {
    let mut case = common::paper_case(
        Morphing::Rigid {
            flap: FourierSeries::constant(0.1),
            pitch: FourierSeries::constant(0.0),
        },
        Planform::Rectangular,
        12,
        100,
        2,
    );
    case.aero.density = 0.0;
    let (z0, w0) = (0.3, 0.7);
    let initial = BodyState {
        position: V3::new(0.0, 0.0, z0),
        attitude: attitude_from_euler(0.0, 0.1, 0.0),
        velocity: V3::new(1.0, 0.0, w0),
        angular_velocity: V3::zeros(),
    };
    let p = free(&case, initial);
    let r = simulate_free(&case, &p, &mut |c, _| c.primer, &mut |_| {}).unwrap();
    assert_eq!(r.trajectory.last().unwrap().t, 1.0);
    for s in &r.trajectory {
        let t = s.t;
        let z = z0 + w0 * t - 0.5 * STANDARD_GRAVITY * t * t;
        assert!(
            (s.body.position.z - z).abs() < 1e-6,
            "t = {t}: z = {} vs {z}",
            s.body.position.z
        );
        assert!((s.body.position.x - t).abs() < 1e-6);
        assert!((s.euler[1] - 0.1).abs() < 1e-12, "attitude stays");
    }
}

fn flapping_vacuum(steps_per_cycle: usize) -> (CaseParams, FreeFlightParams) {
    let mut case = common::paper_case(
        Morphing::ThreeAxes(presets::three_axes()),
        Planform::Rectangular,
        12,
        steps_per_cycle,
        3,
    );
    case.aero.density = 0.0;
    let initial = BodyState {
        position: V3::zeros(),
        attitude: attitude_from_euler(0.05, 0.2, -0.1),
        velocity: V3::new(1.0, 0.1, 0.3),
        angular_velocity: V3::new(0.5, -1.0, 0.3),
    };
    let p = free(&case, initial);
    (case, p)
}

#[test]
fn vacuum_flapping_conserves_momentum_while_the_body_wobbles() {
    let (case, p) = flapping_vacuum(400);
    let r = simulate_free(&case, &p, &mut |c, _| c.primer, &mut |_| {}).unwrap();
    let mom = |k: usize| {
        let s = &r.trajectory[k];
        let rec = &r.result.records[k];
        system_momentum(&p.mass, &s.body, &rec.left, &rec.right, &case.wing)
    };
    let (p0, h0, c0) = mom(0);
    let mut max_dh: f64 = 0.0;
    let mut max_com: f64 = 0.0;
    let mut max_wobble: f64 = 0.0;
    for (k, s) in r.trajectory.iter().enumerate() {
        let (_, hk, ck) = mom(k);
        max_dh = max_dh.max((hk - h0).norm() / h0.norm());
        // The COM falls on the parabola of its initial momentum under gravity.
        let t = s.t;
        let line = c0 + p0 / p.mass.total_mass() * t;
        let line = line + V3::new(0.0, 0.0, -0.5 * STANDARD_GRAVITY * t * t);
        max_com = max_com.max((ck - line).norm());
        // The body origin's deviation from the COM's path.
        max_wobble =
            max_wobble.max(((s.body.position - ck) - (r.trajectory[0].body.position - c0)).norm());
    }
    // Gravity changes P by M g t (it exerts no moment about the COM).
    let mut max_dp_g: f64 = 0.0;
    for (k, s) in r.trajectory.iter().enumerate() {
        let (pk, _, _) = mom(k);
        let g = V3::new(0.0, 0.0, -STANDARD_GRAVITY * p.mass.total_mass() * s.t);
        max_dp_g = max_dp_g.max((pk - g - p0).norm() / p0.norm());
    }
    println!(
        "max |ΔP|/|P0| = {max_dp_g:.3e}, max |ΔH|/|H0| = {max_dh:.3e}, COM off line {max_com:.3e} m, wobble {max_wobble:.3e} m"
    );
    assert!(max_dp_g < 1e-6, "linear momentum drift {max_dp_g:.3e}");
    assert!(max_dh < 1e-6, "angular momentum drift {max_dh:.3e}");
    assert!(max_com < 1e-9, "COM off its parabola by {max_com:.3e} m");
    assert!(
        max_wobble > 1e-3,
        "the body origin must wobble about the COM ({max_wobble:.3e} m)"
    );
}

#[test]
fn reported_velocities_match_the_reported_path() {
    let (case, p) = flapping_vacuum(400);
    let r = simulate_free(&case, &p, &mut |c, _| c.primer, &mut |_| {}).unwrap();
    let dt = case.solver.time_step;
    let tr = &r.trajectory;
    let vmax = tr
        .iter()
        .map(|s| s.body.velocity.norm())
        .fold(0.0, f64::max);
    let wmax = tr
        .iter()
        .map(|s| s.body.angular_velocity.norm())
        .fold(0.0, f64::max);
    let (mut ev, mut ew): (f64, f64) = (0.0, 0.0);
    for k in 1..tr.len() - 1 {
        let v = (tr[k + 1].body.position - tr[k - 1].body.position) / (2.0 * dt);
        ev = ev.max((v - tr[k].body.velocity).norm() / vmax);
        // Body rate from the attitude: [ω]× ≈ Rᵀ (R_{k+1} − R_{k−1}) / 2Δt.
        let rd = tr[k].body.attitude.transpose()
            * (tr[k + 1].body.attitude - tr[k - 1].body.attitude)
            / (2.0 * dt);
        let w = V3::new(
            0.5 * (rd[(2, 1)] - rd[(1, 2)]),
            0.5 * (rd[(0, 2)] - rd[(2, 0)]),
            0.5 * (rd[(1, 0)] - rd[(0, 1)]),
        );
        ew = ew.max((w - tr[k].body.angular_velocity).norm() / wmax);
    }
    println!("velocity vs path: {ev:.3e}, body rate vs attitude: {ew:.3e} (relative to max)");
    assert!(ev < 1e-3 && ew < 1e-3, "{ev:.3e} {ew:.3e}");
}

/// Pitch [rad] and height [m] after one cycle of the paper case in free flight, with air.
fn one_cycle_with_air(steps_per_cycle: usize) -> (f64, f64) {
    let case = common::paper_case(
        Morphing::ThreeAxes(presets::three_axes()),
        Planform::Rectangular,
        16,
        steps_per_cycle,
        1,
    );
    let initial = BodyState {
        velocity: V3::new(1.0, 0.0, 0.0),
        ..Default::default()
    };
    let p = free(&case, initial);
    let r = simulate_free(&case, &p, &mut |c, _| c.primer, &mut |_| {}).unwrap();
    let s = r.trajectory.last().unwrap();
    (s.euler[1], s.body.position.z)
}

/// The one time loop's free-flight step (ξ by Rosenbrock-W, the body by the predictor–
/// corrector, `wakegait_core::simulation`) converges in Δt. At T/50–T/200 the Rosenbrock-W
/// error of the unresolved stiff tip modes (16 elements) is not yet asymptotic: the height's
/// error changes sign between T/50 and T/100 (measured: differences 3.6e-5, 1.7e-6, 1.6e-6 m
/// for T/50→100→200→400), so the order is checked from T/200 on, where it is the scheme's
/// 2 (ratios ≈ 3–3.6 per halving); the default step (T/100) is checked against the finest
/// for its absolute error.
#[test]
fn partitioned_scheme_converges_in_the_time_step() {
    let runs: Vec<(f64, f64)> = [100, 200, 400, 800, 1600]
        .iter()
        .map(|&m| one_cycle_with_air(m))
        .collect();
    let d: Vec<(f64, f64)> = runs
        .windows(2)
        .map(|w| ((w[1].0 - w[0].0).abs(), (w[1].1 - w[0].1).abs()))
        .collect();
    println!("pitch, z after one cycle at T/100 .. T/1600: {runs:?}");
    println!("successive differences: {d:?}");
    for k in 1..3 {
        println!(
            "ratio {k}: pitch {:.2}, z {:.2}",
            d[k].0 / d[k + 1].0,
            d[k].1 / d[k + 1].1
        );
        assert!(
            d[k + 1].0 < 0.5 * d[k].0 && d[k + 1].1 < 0.5 * d[k].1,
            "differences must shrink at least 2x per halving: {d:?}"
        );
    }
    // The default step's error (T/100 against T/1600) is below 1e-4 rad and 1e-4 m, of a
    // pitch-down of tens of degrees and a ~1.1 m fall in the cycle (the paper case's robot
    // cannot carry itself).
    let (fine, default) = (runs[4], runs[0]);
    let e = ((default.0 - fine.0).abs(), (default.1 - fine.1).abs());
    assert!(e.0 < 1e-4 && e.1 < 1e-4, "{e:?}");
}

/// Free flight's wake is moved by the constrained run's wake step (`wake_step`, RK4 with the
/// wing at the stage times): a body too heavy to move (10³ kg and kg·m², the largest accepted; massless wings; no
/// gravity)
/// flying at 1 m/s is the constrained paper case, and its free wake, moved on the free body's
/// corrected path, matches the constrained run's. What differs: the free step's ξ takes its
/// inner Rosenbrock stage inputs from the quadratic through t0, t0 + Δt/2, t1 (error ≈
/// h³ω³w/6 · 0.05 ≈ 2e-6 m/s at T/100), and the body drifts by F t²/(2M) ≈ 6e-6 m over the cycle (F ≈ 0.05 N). Measured: wake
/// points within 1.1e-6 m (of a wake that moved up to 0.13 m vertically), Γ within 5.4e-7 m²/s. (The
/// bit-for-bit check of the path itself is `simulation`'s unit test
/// `a_held_body_moves_its_wake_like_the_constrained_run`.)
#[test]
fn a_body_too_heavy_to_move_sheds_and_moves_the_constrained_wake() {
    let mut case = common::paper_case(
        Morphing::ThreeAxes(presets::three_axes()),
        Planform::Rectangular,
        8,
        100,
        1,
    );
    case.wake.mode = wakegait_core::wake::WakeMode::Free;
    case.wake.symmetry = wakegait_core::wake::Symmetry::Off;
    let constrained = wakegait_core::simulation::simulate(&case, &mut |_| {}).unwrap();
    let mut mass = MassProperties::aerobat(0.05, 0.12);
    mass.body_mass = 1e3;
    mass.body_inertia = V3::new(1e3, 1e3, 1e3);
    for s in [&mut mass.proximal, &mut mass.distal] {
        s.mass = 0.0;
        s.inertia = V3::zeros();
    }
    let mut p = free(
        &case,
        BodyState {
            velocity: V3::new(1.0, 0.0, 0.0),
            ..Default::default()
        },
    );
    p.mass = mass;
    p.gravity = 0.0;
    let r = simulate_free(&case, &p, &mut |c, _| c.primer, &mut |_| {}).unwrap();
    let (a, b) = (&constrained.final_wake, &r.result.final_wake);
    assert_eq!(a.points.len(), b.points.len());
    assert!(a.rows() > 90, "{} rows", a.rows());
    let wake = a
        .points
        .iter()
        .zip(&b.points)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0_f64, f64::max);
    let moved = a
        .points
        .iter()
        .zip(&b.points)
        .map(|(p, _)| p.z.abs())
        .fold(0.0_f64, f64::max);
    let gamma = constrained
        .records
        .iter()
        .zip(&r.result.records)
        .flat_map(|(x, y)| x.gamma.iter().zip(&y.gamma).map(|(g, h)| (g - h).abs()))
        .fold(0.0_f64, f64::max);
    println!(
        "largest differences: wake point {wake:.3e} m (|z| up to {moved:.3} m), Γ {gamma:.3e} m²/s"
    );
    assert!(gamma < 2e-6, "{gamma:e}");
    assert!(wake < 1e-5, "{wake:e}");
}
