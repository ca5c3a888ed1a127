//! Free flight: the free body of the one time loop (DESIGN.md §8).
//!
//! Free flight runs in the loop of [`crate::simulation`] (the same aerodynamic step, load
//! assembly, wake step and shedding as a constrained run); what it adds is the body
//! (`FreeBody`, a `BodyMotion`) and the gait's cycles with their primer policy.
//!
//! **Partitioned time stepping** (body and aerodynamic state advanced alternately; the body's
//! time scale is a cycle, the aerodynamic one c/U), per step t0 → t1 = t0 + Δt
//! (`Plant::step`):
//! 1. predictor: X integrated by RK4 (two half steps) with the load extrapolated linearly from
//!    the last two steps, F(t) = F0 + (t − t0)(F0 − F_{−1})/Δt;
//! 2. aerodynamic state ξ advanced by one Rosenbrock-W step ([`crate::integrator`], as in a
//!    constrained run) with the kinematic inputs of the predicted body at t0 + Δt/2 and t1
//!    (and the quadratic through t0, t0 + Δt/2, t1 at the scheme's inner stage times);
//! 3. loads at t1 on the predicted body (the one assembly: circulatory, added mass, profile
//!    drag and the non-circulatory pitching couple, §5);
//! 4. corrector: X integrated again from t0 with the load linear between F0 and F1
//!    (trapezoidal in the load), and the wing state and loads at t1 re-evaluated with the
//!    corrected body.
//!
//! The load is linear in time to O(Δt²), so the scheme is second order in Δt (the body RK4 is
//! fourth order on its own, the Rosenbrock-W step third); `tests/validation_dynamics.rs`
//! measures the order. The wake is moved by [`crate::wake_step`] with the wing on the body's
//! corrected path at the half steps (the stage times of its Runge–Kutta schemes).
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
use crate::aero::LiftingLine;
use crate::geometry::{BladeElements, Wing};
use crate::kinematics::{BodyState, Detail, Kinematics, V3, WingState};
use crate::simulation::{
    BodyMotion, CaseParams, Plant, Progress, SimError, SimulationResult, StepRecord, run,
};

use super::body::{BodyModel, Load, MomentumState, euler_angles, extrapolate};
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

/// The free body of the one time loop (`crate::simulation::Plant`): the momentum state X,
/// integrated by [`BodyModel::step`] (RK4, two half steps) under the load linear over the
/// step: extrapolated from the last two steps' loads to predict, between t0's and the
/// predicted t1's to correct (module docs).
#[derive(Debug, Clone, Copy)]
struct FreeBody {
    mass: MassProperties,
    gravity: f64,
    x: MomentumState,
    /// The body at the current time (after a prediction: the predicted one at t1).
    body: BodyState,
    /// Loads (force, moment about the body origin) at the last two steps.
    load: (V3, V3),
    load_prev: (V3, V3),
    /// The corrected body at t0 + Δt/2 and t1 of the last step.
    path: Option<[BodyState; 2]>,
}

impl FreeBody {
    fn model<'a>(&'a self, kin: &'a Kinematics) -> BodyModel<'a> {
        BodyModel {
            mass: &self.mass,
            gravity: self.gravity,
            kin,
        }
    }

    /// The body's path over t0 → t0 + Δt under `load`: states at the half step and the end.
    fn path_under(
        &self,
        kin: &Kinematics,
        t0: f64,
        dt: f64,
        load: &Load,
    ) -> Result<(MomentumState, [BodyState; 2]), NumericalError> {
        let model = self.model(kin);
        let (xh, x1) = model.step(t0, dt, &self.x, load)?;
        let bh = model.derive(t0 + 0.5 * dt, &xh)?.body;
        let b1 = model.derive(t0 + dt, &x1)?.body;
        Ok((x1, [bh, b1]))
    }
}

impl BodyMotion for FreeBody {
    fn predict(
        &mut self,
        kin: &Kinematics,
        t0: f64,
        dt: f64,
    ) -> Result<Option<[BodyState; 2]>, SimError> {
        let ((f0, m0), (f_prev, m_prev)) = (self.load, self.load_prev);
        let pred = Load {
            force: f0,
            moment: m0,
            force_slope: (f0 - f_prev) / dt,
            moment_slope: (m0 - m_prev) / dt,
        };
        let (_, path) = self.path_under(kin, t0, dt, &pred)?;
        self.body = path[1];
        Ok(Some(path))
    }

    fn correct(
        &mut self,
        kin: &Kinematics,
        t0: f64,
        dt: f64,
        (f1, m1): (V3, V3),
    ) -> Result<Option<BodyState>, SimError> {
        let (f0, m0) = self.load;
        let corr = Load {
            force: f0,
            moment: m0,
            force_slope: (f1 - f0) / dt,
            moment_slope: (m1 - m0) / dt,
        };
        let (x1, path) = self.path_under(kin, t0, dt, &corr)?;
        self.x = x1;
        self.body = path[1];
        self.path = Some(path);
        Ok(Some(path[1]))
    }

    fn accept(&mut self, load: (V3, V3)) {
        self.load_prev = self.load;
        self.load = load;
    }

    fn wing_near(
        &self,
        kin: &Kinematics,
        t: f64,
        tau: f64,
        detail: Detail,
        ws: &mut WingState,
    ) -> Result<(), NumericalError> {
        // The body's accelerations are left out (module docs, "Added mass").
        let body = if tau == t {
            self.body
        } else {
            extrapolate(&self.body, V3::zeros(), V3::zeros(), tau - t)
        };
        kin.evaluate_with_body(tau, detail, &body, ws)
    }

    fn reference(&self, _: &Kinematics) -> (V3, V3) {
        (
            self.body.velocity,
            self.body.attitude * self.body.angular_velocity,
        )
    }

    fn state(&self) -> Option<BodyState> {
        Some(self.body)
    }

    fn step_path(&self) -> Option<[BodyState; 2]> {
        self.path
    }
}

/// What is fixed for one free-flight run: the case, the free-flight parameters, the lifting
/// line and the wing.
struct Setup<'a> {
    case: &'a CaseParams,
    free: &'a FreeFlightParams,
    ll: LiftingLine,
    elements: BladeElements,
    wing: Wing,
}

/// The gait's cycles of a free-flight run: the primer of the current cycle, the cycles
/// completed and the gait phase at t = 0.
#[derive(Debug, Clone, Copy)]
struct Cycles {
    primer: Primer,
    cycle: usize,
    phase0: f64,
}

impl Cycles {
    /// The plant at t = 0 with `primer`, its cycles and the record of t = 0.
    fn start(s: &Setup, primer: Primer) -> Result<(Plant<FreeBody>, Self, StepRecord), SimError> {
        let gait = primer.apply(&s.case.gait)?;
        let kin = Kinematics {
            wing: s.wing,
            elements: s.elements.clone(),
            gait,
            body: s.case.body,
        };
        let body = s.free.initial;
        let x = BodyModel {
            mass: &s.free.mass,
            gravity: s.free.gravity,
            kin: &kin,
        }
        .state_of(0.0, &body)?;
        let phase0 = kin.gait.phase(0.0);
        let free = FreeBody {
            mass: s.free.mass,
            gravity: s.free.gravity,
            x,
            body,
            load: (V3::zeros(), V3::zeros()),
            load_prev: (V3::zeros(), V3::zeros()),
            path: None,
        };
        let (mut plant, rec0) = Plant::new(kin, &s.ll, free, s.case.solver.time_step)?;
        // The first predictor extrapolates nothing (no load before t = 0).
        plant.body.load_prev = plant.body.load;
        let cycles = Self {
            primer,
            cycle: 0,
            phase0,
        };
        Ok((plant, cycles, rec0))
    }

    /// The trajectory sample of the plant's current state.
    fn sample(&self, plant: &Plant<FreeBody>) -> TrajectorySample {
        let b = &plant.body;
        TrajectorySample {
            t: plant.ws0.t,
            body: b.body,
            euler: euler_angles(&b.body.attitude),
            primer: self.primer,
            com: b.x.com,
            momentum: b.x.momentum,
            angular_momentum: b.x.angular_momentum,
        }
    }

    /// True when the gait has completed cycle `self.cycle` at the plant's current time.
    fn ended(&self, plant: &Plant<FreeBody>) -> bool {
        let two_pi = 2.0 * std::f64::consts::PI;
        let elapsed = plant.kin.gait.phase(plant.ws0.t) - self.phase0;
        elapsed >= two_pi * (self.cycle + 1) as f64 - 1e-9 * two_pi
    }

    /// Starts the next cycle with primer `next` (phase continuous; momentum continuous, the
    /// body velocities re-derived from X because the wing rates jump with the frequency).
    fn begin(&mut self, s: &Setup, p: &mut Plant<FreeBody>, next: Primer) -> Result<(), SimError> {
        self.cycle += 1;
        if next == self.primer {
            return Ok(());
        }
        let t1 = p.ws0.t;
        let phase_now = p.kin.gait.phase(t1);
        let mut g = next.apply(&s.case.gait)?;
        g.phase_offset = phase_now - 2.0 * std::f64::consts::PI * g.frequency * t1;
        // phase0 stays the phase at t = 0 of the first gait; elapsed = phase(t) − phase0
        // continues from the boundary.
        p.kin.gait = g;
        self.primer = next;
        p.body.body = p.body.model(&p.kin).derive(t1, &p.body.x)?.body;
        p.refresh(&s.ll)?;
        Ok(())
    }
}

/// The governor's view of the run at a cycle start: predicts the flight of the coming cycles
/// for a candidate primer by stepping a copy of the plant (exactly the run's own steps, the
/// wake left out because it does not act on the loads, [`crate::simulation`]'s plant).
pub struct Predictor<'a> {
    setup: &'a Setup<'a>,
    plant: &'a Plant<FreeBody>,
    cycles: Cycles,
}

impl Predictor<'_> {
    /// The body samples of the next `cycles` cycles flown with `primer` held (one per step,
    /// the cycle start excluded). At t = 0 the run is restarted with `primer`, as the run does.
    pub fn predict(
        &self,
        primer: &Primer,
        cycles: usize,
    ) -> Result<Vec<TrajectorySample>, SimError> {
        let s = self.setup;
        let (mut p, mut c) = if self.plant.step == 0 {
            let (p, c, _) = Cycles::start(s, *primer)?;
            (p, c)
        } else {
            let (mut p, mut c) = (self.plant.clone(), self.cycles);
            c.begin(s, &mut p, *primer)?;
            (p, c)
        };
        let mut out = Vec::with_capacity(cycles * s.case.solver.steps.max(1));
        let mut done = 0;
        while done < cycles.max(1) {
            p.step(&s.ll)?;
            out.push(c.sample(&p));
            if c.ended(&p) {
                done += 1;
                if done < cycles {
                    c.begin(s, &mut p, *primer)?;
                }
            }
        }
        Ok(out)
    }
}

/// Free flight (DESIGN.md §8): integrates the body state from `free.initial` together with the
/// aerodynamic state and the wake, in the one time loop of [`crate::simulation`]; `policy`
/// sets the primer at every cycle start (the reference governor, which may
/// [`Predictor::predict`] candidate primers, or a constant primer). The case's
/// [`crate::kinematics::BodyParams`] is not used. The wake follows the body's real path (it is
/// shed from the trailing edge of the flying wing and moved by [`crate::wake_step`] with the
/// wing on the body's corrected path); mirror symmetry of the wake is never used (the body
/// may roll or yaw).
pub fn simulate_free(
    case: &CaseParams,
    free: &FreeFlightParams,
    policy: &mut dyn FnMut(&CycleStart, &Predictor) -> Primer,
    observer: &mut dyn FnMut(Progress),
) -> Result<FreeFlightResult, SimError> {
    ParamError::check_positive("solver.time_step", case.solver.time_step)?;
    ParamError::check_range("flight.gravity", free.gravity, 0.0, 1e3)?;
    free.mass.check()?;
    let wing = Wing::new(case.wing)?;
    let elements =
        BladeElements::with_spacing(&wing, case.solver.elements, case.aero.spanwise_spacing)?;
    let setup = Setup {
        case,
        free,
        ll: LiftingLine::new(&elements, case.aero),
        elements,
        wing,
    };
    let s = &setup;
    // The policy sets the first cycle's primer too (from the initial state).
    let (mut plant, mut cycles, mut rec0) = Cycles::start(s, free.primer)?;
    let first = policy(
        &CycleStart {
            cycle: 0,
            t: 0.0,
            body: free.initial,
            primer: free.primer,
        },
        &Predictor {
            setup: s,
            plant: &plant,
            cycles,
        },
    );
    if first != free.primer {
        (plant, cycles, rec0) = Cycles::start(s, first)?;
    }
    let mut trajectory = vec![cycles.sample(&plant)];
    let mut primers = vec![cycles.primer];
    let steps = case.solver.steps;
    let run = run(
        case,
        &s.ll,
        &mut plant,
        rec0,
        false,
        &mut |plant| {
            trajectory.push(cycles.sample(plant));
            // Cycle boundary: the primer policy sets the next cycle's primer (phase
            // continuous).
            if cycles.ended(plant) && plant.step < steps {
                let next = policy(
                    &CycleStart {
                        cycle: cycles.cycle + 1,
                        t: plant.ws0.t,
                        body: plant.body.body,
                        primer: cycles.primer,
                    },
                    &Predictor {
                        setup: s,
                        plant,
                        cycles,
                    },
                );
                cycles.begin(s, plant, next)?;
                primers.push(cycles.primer);
            }
            Ok(())
        },
        observer,
    )?;
    Ok(FreeFlightResult {
        result: run.into_result(plant),
        trajectory,
        primers,
    })
}
