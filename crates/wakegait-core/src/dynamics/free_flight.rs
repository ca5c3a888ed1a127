//! Free flight: the partitioned body–aerodynamics–wake loop (DESIGN.md §8).
//!
//! **Partitioned time stepping** (body and aerodynamic state advanced alternately; the body's
//! time scale is a cycle, the aerodynamic one c/U), per step t0 → t1 = t0 + Δt:
//! 1. predictor: X integrated by RK4 (two half steps) with the load extrapolated linearly from
//!    the last two steps, F(t) = F0 + (t − t0)(F0 − F_{−1})/Δt;
//! 2. aerodynamic state ξ advanced in one call ([`advance_aero`]) with the kinematic inputs of
//!    the predicted body at t0, t0 + Δt/2 and t1;
//! 3. loads at t1 (the body's acceleration in the added-mass term dw/dt is that of the
//!    predicted state);
//! 4. corrector: X integrated again from t0 with the load linear between F0 and F1
//!    (trapezoidal in the load), and the wing state at t1 re-evaluated with the corrected body.
//!
//! The load is linear in time to O(Δt²), so the scheme is second order in Δt (the body RK4 and
//! the aerodynamic RK4 are fourth order on their own); `tests/validation_dynamics.rs` measures
//! the order.
//!
//! **Added mass and the body's acceleration (a limitation).** The added-mass force (§5) uses
//! dw/dt of the wing's motion with the body's velocity and rate held over the difference
//! quotient: the part of the air's added mass that reacts to the body's own linear and angular
//! acceleration is left out. Coupling it explicitly was tried and is unstable: the wings'
//! rotational added mass about the body's pitch and roll axes (≈ ρ π c²/4 · b · x² ≈ 4e-5
//! kg·m² for pitch) exceeds the robot's own inertia there, the classical added-mass
//! instability of partitioned schemes; doing it right needs the added-mass matrix in the
//! body's mass matrix (not built). In heave it is ≈ 7 g of air against 41 g of robot.

use crate::NumericalError;
use crate::ParamError;
use crate::aero::{AeroInput, AeroOutputs, LiftingLine};
use crate::biot_savart::Segments;
use crate::geometry::{BladeElements, Wing};
use crate::kinematics::{BodyState, Detail, Kinematics, V3, WingState};
use crate::simulation::{CaseParams, Progress, SimError, SimulationResult, fill_input};
use crate::wake::{AgeLimit, BoundLattice, Wake, WakeMode};

use super::body::{BodyModel, Load, LoadModel, MomentumState, euler_angles};
use super::mass::MassProperties;
use super::primer::Primer;

/// Everything free flight adds to a [`CaseParams`].
#[derive(Debug, Clone, PartialEq)]
pub struct FreeFlightParams {
    /// Mass properties of the robot.
    pub mass: MassProperties,
    /// Initial body state (position, attitude, origin velocity, body rate).
    pub initial: BodyState,
    /// Gravitational acceleration g0 [m/s²] (≥ 0), along −z.
    pub gravity: f64,
    /// Primer of the first cycle.
    pub primer: Primer,
}

/// What a primer policy (the reference governor, or a fixed primer) sees at a cycle start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleStart {
    /// Index of the cycle about to start (0 = first).
    pub cycle: usize,
    /// Time of the cycle start \[s\].
    pub t: f64,
    /// Body state at the cycle start.
    pub body: BodyState,
    /// Primer of the cycle that just ended.
    pub primer: Primer,
}

/// One body sample per time step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    /// Time \[s\].
    pub t: f64,
    /// Body state at `t`.
    pub body: BodyState,
    /// Roll, pitch, yaw \[rad\] (see the module docs).
    pub euler: [f64; 3],
    /// Primer in effect over the step ending at `t`.
    pub primer: Primer,
    /// System centre of mass (inertial) \[m\].
    pub com: V3,
    /// Linear momentum P of the robot, inertial frame \[kg·m/s\].
    pub momentum: V3,
    /// Angular momentum H of the robot about its centre of mass, inertial frame \[kg·m²/s\].
    pub angular_momentum: V3,
}

/// A free-flight run: the usual result (loads, wake) plus the body's trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeFlightResult {
    /// Loads, snapshots and the final wake, as in a constrained run.
    pub result: SimulationResult,
    /// len steps + 1.
    pub trajectory: Vec<TrajectorySample>,
    /// Primer of each cycle, in order.
    pub primers: Vec<Primer>,
}

/// Advances the aerodynamic state ξ over one output step Δt = `dt` with kinematic inputs at
/// its start, middle and end, in `substeps` classical RK4 sub-steps (inputs between the nodes
/// from the quadratic through them). The one call per step the free-flight loop makes into the
/// aerodynamic integrator.
pub fn advance_aero(
    ll: &LiftingLine,
    xi: &mut [f64],
    dt: f64,
    substeps: usize,
    nodes: [&AeroInput; 3],
) {
    let n = xi.len();
    let m = substeps.max(1);
    let h = dt / m as f64;
    let mut out = AeroOutputs::default();
    let mut k: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; n]);
    let mut tmp = vec![0.0; n];
    let mut inp: [AeroInput; 3] = Default::default();
    let quad = |tau: f64, out: &mut AeroInput| {
        let w = [
            2.0 * (tau - 0.5) * (tau - 1.0),
            -4.0 * tau * (tau - 1.0),
            2.0 * tau * (tau - 0.5),
        ];
        let len = nodes[0].airspeed.len();
        out.airspeed.resize(len, 0.0);
        out.normal_velocity.resize(len, 0.0);
        for i in 0..len {
            out.airspeed[i] = (0..3).map(|j| w[j] * nodes[j].airspeed[i]).sum();
            out.normal_velocity[i] = (0..3).map(|j| w[j] * nodes[j].normal_velocity[i]).sum();
        }
    };
    for s in 0..m {
        let tau = s as f64 / m as f64;
        let dtau = 1.0 / m as f64;
        let [i0, ih, i1] = &mut inp;
        let (n0, nh, n1): (&AeroInput, &AeroInput, &AeroInput) = if m == 1 {
            (nodes[0], nodes[1], nodes[2])
        } else {
            quad(tau, i0);
            quad(tau + 0.5 * dtau, ih);
            quad(tau + dtau, i1);
            (i0, ih, i1)
        };
        let [k1, k2, k3, k4] = &mut k;
        ll.derivative(xi, n0, &mut out, k1);
        axpy(xi, 0.5 * h, k1, &mut tmp);
        ll.derivative(&tmp, nh, &mut out, k2);
        axpy(xi, 0.5 * h, k2, &mut tmp);
        ll.derivative(&tmp, nh, &mut out, k3);
        axpy(xi, h, k3, &mut tmp);
        ll.derivative(&tmp, n1, &mut out, k4);
        for i in 0..n {
            xi[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

fn axpy(x: &[f64], a: f64, y: &[f64], out: &mut [f64]) {
    for i in 0..x.len() {
        out[i] = x[i] + a * y[i];
    }
}

fn check_finite(xi: &[f64], step: usize, time: f64, n: usize) -> Result<(), NumericalError> {
    if let Some(idx) = xi.iter().position(|v| !v.is_finite()) {
        return Err(NumericalError::NonFinite {
            quantity: "aerodynamic state ξ (free flight)",
            step,
            time,
            element: idx % n,
        });
    }
    Ok(())
}

/// Free flight (DESIGN.md §8): integrates the body state from `free.initial` together with the
/// aerodynamic state and the wake; `policy` sets the primer at every cycle start (the
/// reference governor, or a constant primer). The case's [`crate::kinematics::BodyParams`] is
/// not used. The wake follows the body's real path (it is shed from the trailing edge of the
/// flying wing); mirror symmetry of the wake is never used (the body may roll or yaw).
pub fn simulate_free(
    case: &CaseParams,
    free: &FreeFlightParams,
    policy: &mut dyn FnMut(&CycleStart) -> Primer,
    observer: &mut dyn FnMut(Progress),
) -> Result<FreeFlightResult, SimError> {
    let wing = Wing::new(case.wing)?;
    let elements = BladeElements::new(&wing, case.solver.elements)?;
    ParamError::check_positive("solver.time_step", case.solver.time_step)?;
    ParamError::check_range("flight.gravity", free.gravity, 0.0, 1e3)?;
    free.mass.check()?;
    let dt = case.solver.time_step;
    let steps = case.solver.steps;
    let n = elements.n;
    let ll = LiftingLine::new(&elements, case.aero);
    // The policy sets the first cycle's primer too (from the initial state).
    let mut primer = policy(&CycleStart {
        cycle: 0,
        t: 0.0,
        body: free.initial,
        primer: free.primer,
    });
    let mut gait = primer.apply(&case.gait)?;
    let mut kin = Kinematics {
        wing,
        elements: elements.clone(),
        gait: gait.clone(),
        body: case.body,
    };
    // RK4 sub-steps for the aerodynamic state: the stability estimate of the constrained run
    // at the initial speed (with its own 25 % margin).
    // The ULLT's stiffness grows linearly with the airspeed, so each step scales that count by
    // the ratio of the fastest element airspeed to the probe's.
    let (substeps, probe_airspeed) = {
        let mut probe = kin.clone();
        probe.body.speed = free.initial.velocity.norm().max(case.body.speed);
        let mut scratch = AeroOutputs::default();
        let m =
            crate::simulation::stable_substeps(&probe, &ll, &case.aero, dt, steps, &mut scratch)?;
        let (mut ws, mut input, mut u_max) = (WingState::default(), AeroInput::default(), 0.0_f64);
        let period = probe.gait.period();
        for k in 0..64 {
            probe.evaluate_detail(period * k as f64 / 64.0, Detail::Elements, &mut ws)?;
            fill_input(&ws, &case.aero, &mut input);
            u_max = input.airspeed.iter().fold(u_max, |a, &b| a.max(b));
        }
        (m, u_max)
    };
    let mut max_substeps = substeps;

    let mut body = free.initial;
    let model_state = |kin: &Kinematics, t: f64, b: &BodyState| {
        BodyModel {
            mass: &free.mass,
            gravity: free.gravity,
            kin,
        }
        .state_of(t, b)
    };
    let mut x = model_state(&kin, 0.0, &body)?;
    let mut xi = vec![0.0; ll.state_len()];
    let mut out = AeroOutputs::default();
    let mut ws0 = WingState::default();
    kin.evaluate_with_body(0.0, Detail::Full, &body, &mut ws0)?;
    let mut in0 = AeroInput::default();
    fill_input(&ws0, &case.aero, &mut in0);
    ll.outputs(&xi, &in0, &mut out);
    let loads = LoadModel { ll: &ll, dt };
    let rec0 = loads.record(&kin, 0, &ws0, &body, (&in0, &out), &mut None)?;
    let (mut f0, mut m0) = (rec0.force, rec0.moment);
    let (mut f_prev, mut m_prev) = (f0, m0);
    let mut records = vec![rec0];
    let mut wake = Wake::new(n + 1);
    let k_shed = case.wake.shed_interval.max(1);
    if case.wake.mode != WakeMode::Off {
        wake.shed(0, &ws0.edge_trailing, &out.gamma);
    }
    let sample = |t: f64, b: &BodyState, x: &MomentumState, p: Primer| TrajectorySample {
        t,
        body: *b,
        euler: euler_angles(&b.attitude),
        primer: p,
        com: x.com,
        momentum: x.momentum,
        angular_momentum: x.angular_momentum,
    };
    let mut trajectory = vec![sample(0.0, &body, &x, primer)];
    let mut primers = vec![primer];
    let mut snapshots = Vec::new();
    let mut segments = Segments::default();
    let mut ws_half = WingState::default();
    let mut ws1 = WingState::default();
    let mut in_half = AeroInput::default();
    let mut in1 = AeroInput::default();
    // Gait phase elapsed since t = 0 and the next cycle boundary.
    let phase0 = gait.phase(0.0);
    let mut cycle = 0usize;
    let two_pi = 2.0 * std::f64::consts::PI;

    for step in 1..=steps {
        let t0 = (step - 1) as f64 * dt;
        let t1 = t0 + dt;
        let model = BodyModel {
            mass: &free.mass,
            gravity: free.gravity,
            kin: &kin,
        };
        // 1. Predictor with the load extrapolated from the last two steps.
        let pred = Load {
            force: f0,
            moment: m0,
            force_slope: (f0 - f_prev) / dt,
            moment_slope: (m0 - m_prev) / dt,
        };
        let (xh, x1p) = model.step(t0, dt, &x, &pred)?;
        let bh = model.derive(t0 + 0.5 * dt, &xh)?.body;
        let b1p = model.derive(t1, &x1p)?.body;
        // 2. Aerodynamic state with the predicted body path.
        kin.evaluate_with_body(t0 + 0.5 * dt, Detail::Elements, &bh, &mut ws_half)?;
        fill_input(&ws_half, &case.aero, &mut in_half);
        kin.evaluate_with_body(t1, Detail::Elements, &b1p, &mut ws1)?;
        fill_input(&ws1, &case.aero, &mut in1);
        let u_now = [&in0, &in_half, &in1]
            .iter()
            .flat_map(|i| i.airspeed.iter())
            .fold(0.0_f64, |a, &b| a.max(b));
        let m = ((substeps as f64) * u_now / probe_airspeed)
            .ceil()
            .max(substeps as f64);
        if m > crate::simulation::MAX_SUBSTEPS as f64 {
            return Err(NumericalError::Exploded {
                quantity: "RK4 sub-steps needed for stability (free flight)",
                step,
                time: t1,
                element: 0,
                value: m,
                limit: crate::simulation::MAX_SUBSTEPS as f64,
            }
            .into());
        }
        max_substeps = max_substeps.max(m as usize);
        advance_aero(&ll, &mut xi, dt, m as usize, [&in0, &in_half, &in1]);
        check_finite(&xi, step, t1, n)?;
        // 3. Loads at t1 with the predicted body.
        ll.outputs(&xi, &in1, &mut out);
        // dw/dt of the added mass is computed once per step, at the predicted state, and reused
        // for the corrected load (the two body states differ by O(Δt³)).
        let mut accel = None;
        let rec_p = loads.record(&kin, step, &ws1, &b1p, (&in1, &out), &mut accel)?;
        // 4. Corrector: the load linear between t0 and t1.
        let corr = Load {
            force: f0,
            moment: m0,
            force_slope: (rec_p.force - f0) / dt,
            moment_slope: (rec_p.moment - m0) / dt,
        };
        let (_, x1) = model.step(t0, dt, &x, &corr)?;
        let b1 = model.derive(t1, &x1)?.body;
        kin.evaluate_with_body(t1, Detail::Full, &b1, &mut ws1)?;
        fill_input(&ws1, &case.aero, &mut in1);
        ll.outputs(&xi, &in1, &mut out);
        let rec = loads.record(&kin, step, &ws1, &b1, (&in1, &out), &mut accel)?;
        (f_prev, m_prev) = (f0, m0);
        (f0, m0) = (rec.force, rec.moment);
        records.push(rec);
        body = b1;
        x = x1;

        // Wake: induced motion of a free wake (from the lattice at t0), then shedding at t1.
        if case.wake.mode != WakeMode::Off && step.is_multiple_of(k_shed) {
            if case.wake.mode == WakeMode::Free && wake.rows() > 0 {
                let first_free = match case.wake.age_limit {
                    Some(AgeLimit::Freeze { max_age_steps }) => {
                        wake.first_row_shed_at_or_after(step.saturating_sub(max_age_steps))
                    }
                    _ => 0,
                };
                let bound = BoundLattice {
                    quarter_chord: &ws0.edge_quarter_chord,
                    gamma: &records[step - k_shed].gamma,
                };
                match (&case.wake.core_growth, case.wake.core.radius()) {
                    (Some(g), Some(r0)) => wake.segments_with_core_growth(
                        Some(&bound),
                        g,
                        r0,
                        step - k_shed,
                        dt,
                        &mut segments,
                    ),
                    _ => wake.segments(Some(&bound), &mut segments),
                }
                let u = wake.induced_velocity(&segments, &case.wake, first_free, false);
                wake.advance(&u, k_shed as f64 * dt, first_free);
            }
            wake.shed(step, &ws1.edge_trailing, &out.gamma);
            wake.drop_aged(case.wake.age_limit, step);
        }
        std::mem::swap(&mut ws0, &mut ws1);
        std::mem::swap(&mut in0, &mut in1);
        if case.snapshot_steps.binary_search(&step).is_ok() {
            snapshots.push(crate::simulation::Snapshot {
                step,
                t: t1,
                wing: ws0.clone(),
                gamma: out.gamma.clone(),
                wake: wake.clone(),
                wake_velocity: Vec::new(),
            });
        }
        trajectory.push(sample(t1, &body, &x, primer));

        // Cycle boundary: the primer policy sets the next cycle's primer (phase continuous).
        let elapsed = gait.phase(t1) - phase0;
        if elapsed >= two_pi * (cycle + 1) as f64 - 1e-9 * two_pi && step < steps {
            cycle += 1;
            let next = policy(&CycleStart {
                cycle,
                t: t1,
                body,
                primer,
            });
            if next != primer {
                let phase_now = gait.phase(t1);
                let mut g = next.apply(&case.gait)?;
                g.phase_offset = phase_now - two_pi * g.frequency * t1;
                // Keep the elapsed-phase bookkeeping: phase0 stays the phase at t = 0 of the
                // first gait; elapsed = phase(t) − phase0 continues from the boundary.
                gait = g;
                kin.gait = gait.clone();
                primer = next;
                // Momentum is continuous across the change; the wing rates jump with the
                // frequency, so the body velocities are re-derived from X.
                body = BodyModel {
                    mass: &free.mass,
                    gravity: free.gravity,
                    kin: &kin,
                }
                .derive(t1, &x)?
                .body;
                kin.evaluate_with_body(t1, Detail::Full, &body, &mut ws0)?;
                fill_input(&ws0, &case.aero, &mut in0);
            }
            primers.push(primer);
        }
        observer(Progress {
            step,
            steps,
            wake_points: wake.points.len(),
        });
    }
    Ok(FreeFlightResult {
        result: SimulationResult {
            elements,
            wing,
            time_step: dt,
            substeps: max_substeps,
            records,
            snapshots,
            final_wing: ws0,
            final_wake: wake,
        },
        trajectory,
        primers,
    })
}
