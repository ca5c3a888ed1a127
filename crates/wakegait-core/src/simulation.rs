//! Time marching of the wing (ULLT + Wagner), its body and its wake over gait cycles (DESIGN.md
//! §5, §6, §8): the one time loop of constrained and free flight (`run`).
//!
//! Each step m (t_{m−1} → t_m = m Δt), with the wake time step k = `wake.shed_interval`
//! (1 = every step; see [`crate::wake`]):
//! 1. free wake, when m − 1 is a multiple of k: with Adams–Bashforth 2, the induced velocity
//!    at every moving wake point from the lattice at t_{m−1} (mirrored for a symmetric gait;
//!    per-segment cores with core growth); with Runge–Kutta (default) only a stage-1 velocity
//!    reused from a snapshot taken at t_{m−1}, if any;
//! 2. the plant's step (`Plant::step`): the body's path over the step (prescribed, or
//!    predicted by a free body, `BodyMotion`); the aerodynamic state ξ = (Γ, λ) advanced by
//!    one step of the Rosenbrock-W scheme of [`crate::integrator`] (order 3, not limited by
//!    the stiffness of the tip elements), with the kinematic inputs at its four stage times;
//! 3. loads at t_m, one assembly for both modes (`record`: added mass and the pitching
//!    couple use dw_mid/dt and ġ from centred differences of the normal velocities,
//!    δ = 10⁻⁴ Δt: accurate to ~10⁻⁸ relative, far below the model error; profile drag with
//!    C_d0 > 0); a free body is then corrected with them and the loads re-assembled on it;
//! 4. when m is a multiple of k: wake points moved to t_m over Δt_w = k Δt (a free wake: RK4
//!    or RK3 with the wing's quarter chord and Γ at the stage times, [`crate::wake_step`], the
//!    wing on the prescribed kinematics or the free body's path; or AB2 with the velocity of
//!    step 1), then a new row is shed from the trailing edge at t_m with Γ(t_m); rows older
//!    than τ_c are then rolled up ([`crate::wake::rollup`]).
//!
//! Initial condition: ξ = 0 at t = 0 (impulsive start), which is what the Wagner
//! verification needs; for gaits, transient cycles are discarded by the caller's averages.
//! Numerical blow-up (a non-finite state or |Γ| beyond a physical bound) stops the run with
//! a [`NumericalError`] naming the step and element; nothing after it is returned.

use crate::NumericalError;
use crate::ParamError;
use crate::aero::{AeroInput, AeroModel, AeroOutputs, AeroParams, LiftingLine, chordwise_airspeed};
use crate::biot_savart::Segments;
use crate::geometry::{BladeElements, Wing, WingParams};
use crate::integrator::{RosenbrockW, STAGE_TIMES};
use crate::kinematics::{
    BodyParams, BodyState, Detail, GaitParams, Kinematics, ShapeState, V3, WingState,
};
use crate::wake::{AgeLimit, BoundLattice, Symmetry, Wake, WakeMode, WakeParams};
use crate::wake_step::{FarWakeState, WakeStepper, uses_stages};

/// Default blade elements over the whole span (the paper case, DESIGN.md §11).
pub const DEFAULT_ELEMENTS: usize = 40;
/// Default output steps per gait cycle (DESIGN.md §11).
pub const DEFAULT_STEPS_PER_CYCLE: usize = 100;
/// Default number of gait cycles (DESIGN.md §11; the first two are the transient).
pub const DEFAULT_CYCLES: usize = 3;

/// Time discretization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverParams {
    /// Blade elements over the whole span (even, ≥ 4).
    pub elements: usize,
    /// Time step Δt \[s\] (> 0).
    pub time_step: f64,
    /// Number of steps.
    pub steps: usize,
}

/// Everything that defines one simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseParams {
    /// Wing pair: planform, span and mount.
    pub wing: WingParams,
    /// Gait: frequency, phase offset and each wing's morphing.
    pub gait: GaitParams,
    /// Prescribed body motion: flight speed, pitch attitude, heave.
    pub body: BodyParams,
    /// Aerodynamic model parameters.
    pub aero: AeroParams,
    /// Time discretization.
    pub solver: SolverParams,
    /// Wake model parameters.
    pub wake: WakeParams,
    /// Steps at which a full snapshot (wing + wake) is kept for output, ascending.
    pub snapshot_steps: Vec<usize>,
}

impl CaseParams {
    /// The checked wing, its blade elements and the kinematics of this case.
    pub fn kinematics(&self) -> Result<Kinematics, ParamError> {
        let wing = Wing::new(self.wing)?;
        let elements =
            BladeElements::with_spacing(&wing, self.solver.elements, self.aero.spanwise_spacing)?;
        Ok(Kinematics {
            wing,
            elements,
            gait: self.gait.clone(),
            body: self.body,
        })
    }

    /// True if the induced velocity of the wake may be mirrored about y = 0 (see
    /// [`crate::wake`]): both wings driven the same way (the wing geometry and the body motion
    /// are always symmetric) and [`Symmetry::Auto`].
    pub fn uses_mirror_symmetry(&self) -> bool {
        self.wake.symmetry == Symmetry::Auto && self.gait.left == self.gait.right
    }
}

/// Loads and shape at one time step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// Step index m (0 = the initial state at t = 0).
    pub step: usize,
    /// Time t_m \[s\].
    pub t: f64,
    /// Gait phase φ \[rad\].
    pub phase: f64,
    /// Shape variables of the left wing \[rad\] and their rates \[rad/s\].
    pub left: ShapeState,
    /// Shape variables of the right wing \[rad\] and their rates \[rad/s\].
    pub right: ShapeState,
    /// Total aerodynamic force \[N\], inertial frame.
    pub force: V3,
    /// Total aerodynamic moment about the body origin \[N·m\], inertial frame.
    pub moment: V3,
    /// Γ_i [m²/s], len n.
    pub gamma: Vec<f64>,
    /// Circulatory lift coefficient C_L,i, len n.
    pub lift_coefficient: Vec<f64>,
    /// Left wing tip (quarter chord) in the body frame \[m\].
    pub left_tip: V3,
    /// Velocity of the left wing tip (quarter chord) in the body frame \[m/s\].
    pub left_tip_velocity: V3,
    /// Aerodynamic power of the flapping motion \[W\] (DESIGN.md §12): P = −Σ F_i·(v_i − v_ref)
    /// over the element forces at their points of action (circulatory and profile drag at the
    /// quarter chord, added mass at mid-chord; v_i = −V_rel the point's inertial velocity), plus
    /// −M_i α̇_i of the non-circulatory couple with the section's nose-up pitch rate relative
    /// to the air α̇_i = g_i/b_i (g = 2 (w_¾ − w_mid), b = c/2). The reference motion v_ref is
    /// uniform flight at the flight speed U (constrained mode: a prescribed heave counts as
    /// flapping motion) or the body's rigid motion (free flight). With it the propulsive
    /// efficiency is η = T̄U/P̄ (Garrick 1936; `tests/validation_power.rs`); −Σ F_i·v_i itself,
    /// the power left in the wake, is P − T U.
    pub aero_power: f64,
}

/// Wing and wake at one saved step.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Step index m of the snapshot.
    pub step: usize,
    /// Time t_m \[s\].
    pub t: f64,
    /// Wing state at t_m (inertial frame).
    pub wing: WingState,
    /// Circulation Γ_i of each element \[m²/s\], len n.
    pub gamma: Vec<f64>,
    /// The shed wake at t_m, after this step's shedding.
    pub wake: Wake,
    /// Induced velocity at the wake points [m/s] (free wake only; empty otherwise).
    pub wake_velocity: Vec<V3>,
    /// The wing's own vortex segments when they are not the quarter-chord strip of `gamma`
    /// and `wing`: the UVLM's rings (edges with their merged circulations, no core radii;
    /// [`crate::uvlm`]). None for the lifting line.
    pub wing_segments: Option<Segments>,
}

/// Progress reported to an observer after every step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Steps done so far (1 ..= `steps`).
    pub step: usize,
    /// Total steps of the run.
    pub steps: usize,
    /// Number of wake points after this step.
    pub wake_points: usize,
}

/// The result of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationResult {
    /// Blade elements of the run (n elements).
    pub elements: BladeElements,
    /// The checked wing.
    pub wing: Wing,
    /// Time step Δt \[s\].
    pub time_step: f64,
    /// Integrator steps per output step: always 1. The Rosenbrock-W scheme of
    /// [`crate::integrator`] is stable at any Δt (the explicit RK4 it replaced needed sub-steps
    /// growing like n²), so the output step is the integrator's step.
    pub substeps: usize,
    /// One record per step, including t = 0 (len steps + 1).
    pub records: Vec<StepRecord>,
    /// Snapshots at the [`CaseParams::snapshot_steps`] within the run, ascending.
    pub snapshots: Vec<Snapshot>,
    /// The wing state at the end of the run.
    pub final_wing: WingState,
    /// The wake at the end of the run.
    pub final_wake: Wake,
}

impl SimulationResult {
    /// Records of the last `steps_per_cycle` steps (the last full cycle), excluding its start.
    pub fn last_cycle(&self, steps_per_cycle: usize) -> &[StepRecord] {
        let n = self.records.len();
        &self.records[n.saturating_sub(steps_per_cycle)..]
    }

    /// Mean aerodynamic power over the last cycle \[W\] (see [`StepRecord::aero_power`]).
    pub fn mean_power_last_cycle(&self, steps_per_cycle: usize) -> f64 {
        let r = self.last_cycle(steps_per_cycle);
        r.iter().map(|x| x.aero_power).sum::<f64>() / r.len().max(1) as f64
    }

    /// Mean force over the last cycle \[N\].
    pub fn mean_force_last_cycle(&self, steps_per_cycle: usize) -> V3 {
        let r = self.last_cycle(steps_per_cycle);
        r.iter().fold(V3::zeros(), |a, x| a + x.force) / r.len().max(1) as f64
    }

    /// Discrete reference area Σ c_i Δs_i \[m²\].
    pub fn reference_area(&self) -> f64 {
        self.elements.area()
    }
}

/// Runs the simulation. `observer` is called after every step (progress bars live outside).
pub fn simulate(
    case: &CaseParams,
    observer: &mut dyn FnMut(Progress),
) -> Result<SimulationResult, SimError> {
    // The seam of the aerodynamic models: the UVLM runs its own loop (crate::uvlm).
    if let AeroModel::Uvlm(params) = case.aero.model {
        return crate::uvlm::simulate(case, &params, observer);
    }
    ParamError::check_positive("solver.time_step", case.solver.time_step)?;
    ParamError::check_positive("flight.speed", case.body.speed)?;
    ParamError::check_positive("gait.frequency", case.gait.frequency)?;
    let kin = case.kinematics()?;
    let ll = LiftingLine::new(&kin.elements, case.aero);
    let (mut plant, rec0) = Plant::new(kin, &ll, Prescribed, case.solver.time_step)?;
    let run = run(
        case,
        &ll,
        &mut plant,
        rec0,
        case.uses_mirror_symmetry(),
        &mut |_| Ok(()),
        observer,
    )?;
    Ok(run.into_result(plant))
}

/// How the body moves over a step: prescribed (`Prescribed`, the constrained mode) or
/// integrated with the loads (free flight, [`crate::dynamics`]). The one time loop
/// (`Plant::step`, `run`) asks it for the body's path over the step; a prescribed body has
/// none to predict or correct (the wing's inputs are exact at any time).
pub(crate) trait BodyMotion: Clone {
    /// The body's predicted states at t0 + Δt/2 and t1 = t0 + Δt, or `None` if prescribed
    /// (the default).
    fn predict(
        &mut self,
        _kin: &Kinematics,
        _t0: f64,
        _dt: f64,
    ) -> Result<Option<[BodyState; 2]>, SimError> {
        Ok(None)
    }
    /// The body at t1 corrected with the loads (force, moment about the body origin) at t1
    /// of the predicted path, or `None` if prescribed (the default).
    fn correct(
        &mut self,
        _kin: &Kinematics,
        _t0: f64,
        _dt: f64,
        _load: (V3, V3),
    ) -> Result<Option<BodyState>, SimError> {
        Ok(None)
    }
    /// The step's final loads at t1 (the next predictor's); a prescribed body ignores them.
    fn accept(&mut self, _load: (V3, V3)) {}
    /// The wing at time `tau` near the body's current state (at time `t`): exact for a
    /// prescribed body; for a free body the state extrapolated at its own rates (for the
    /// added-mass difference quotient and the initial state, `tau` = `t`).
    fn wing_near(
        &self,
        kin: &Kinematics,
        t: f64,
        tau: f64,
        detail: Detail,
        ws: &mut WingState,
    ) -> Result<(), NumericalError>;
    /// The reference motion of the power (inertial velocity, inertial angular velocity):
    /// uniform flight at U for a prescribed body, the body's rigid motion for a free one
    /// ([`StepRecord::aero_power`]).
    fn reference(&self, kin: &Kinematics) -> (V3, V3);
    /// The body's current state, or `None` if prescribed (the default).
    fn state(&self) -> Option<BodyState> {
        None
    }
    /// The corrected body at t0 + Δt/2 and t1 of the last step (`None` if prescribed, the
    /// default): the wing's path for the wake's stage times ([`crate::wake_step`]).
    fn step_path(&self) -> Option<[BodyState; 2]> {
        None
    }
}

/// The constrained mode's body: [`BodyParams`] (speed, attitude, heave), exact at any time.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Prescribed;

impl BodyMotion for Prescribed {
    fn wing_near(
        &self,
        kin: &Kinematics,
        _: f64,
        tau: f64,
        detail: Detail,
        ws: &mut WingState,
    ) -> Result<(), NumericalError> {
        kin.evaluate_detail(tau, detail, ws)
    }
    fn reference(&self, kin: &Kinematics) -> (V3, V3) {
        (V3::new(kin.body.speed, 0.0, 0.0), V3::zeros())
    }
}

/// Everything the loads depend on at the end of a step: gait, body, aerodynamic state, wing
/// state and inputs. The wake is not part of it: in this model it is moved and shed but never
/// feeds back on the loads (the lifting line's Wagner states carry the wake's effect on the
/// wing, §5), so a copy of a plant stepped forward predicts the run's loads and body exactly
/// (the reference governor's rollouts, `crate::dynamics::Predictor`).
#[derive(Clone)]
pub(crate) struct Plant<B> {
    /// The kinematics in effect (free flight: the gait of the current cycle's primer).
    pub kin: Kinematics,
    /// The body's motion.
    pub body: B,
    /// Aerodynamic state ξ = (Γ, λ1, λ2).
    pub xi: Vec<f64>,
    integrator: RosenbrockW,
    /// Wing state (full detail), lifting-line input and outputs at the current time.
    pub ws0: WingState,
    pub in0: AeroInput,
    pub out: AeroOutputs,
    ws1: WingState,
    in1: AeroInput,
    ws_a: WingState,
    in_stage: [AeroInput; 3],
    /// Steps taken; the time step Δt \[s\].
    pub step: usize,
    pub dt: f64,
}

impl<B: BodyMotion> Plant<B> {
    /// The plant at t = 0 (ξ = 0, the impulsive start) and the record of t = 0.
    pub fn new(
        kin: Kinematics,
        ll: &LiftingLine,
        body: B,
        dt: f64,
    ) -> Result<(Self, StepRecord), SimError> {
        let mut p = Self {
            xi: vec![0.0; ll.state_len()],
            integrator: RosenbrockW::new(ll, dt),
            ws0: WingState::default(),
            in0: AeroInput::default(),
            out: AeroOutputs::default(),
            ws1: WingState::default(),
            in1: AeroInput::default(),
            ws_a: WingState::default(),
            in_stage: Default::default(),
            step: 0,
            dt,
            kin,
            body,
        };
        p.body
            .wing_near(&p.kin, 0.0, 0.0, Detail::Full, &mut p.ws0)?;
        fill_input(&p.ws0, &ll.params, &mut p.in0);
        ll.outputs(&p.xi, &p.in0, &mut p.out);
        let rates = load_rates(ll, &p.ws0, dt, &mut |tau, ws| {
            p.body.wing_near(&p.kin, 0.0, tau, Detail::Elements, ws)
        })?;
        let rec = record(
            0,
            &p.ws0,
            ll,
            &p.out,
            &p.in0,
            &rates,
            p.body.reference(&p.kin),
        );
        p.body.accept((rec.force, rec.moment));
        Ok((p, rec))
    }

    /// Re-evaluates the wing state and input at the current time (after the gait or the body
    /// changed at a cycle boundary, free flight).
    pub fn refresh(&mut self, ll: &LiftingLine) -> Result<(), NumericalError> {
        let t = self.ws0.t;
        self.body
            .wing_near(&self.kin, t, t, Detail::Full, &mut self.ws0)?;
        fill_input(&self.ws0, &ll.params, &mut self.in0);
        ll.outputs(&self.xi, &self.in0, &mut self.out);
        Ok(())
    }

    /// One step t0 → t1 = t0 + Δt; returns the record at t1 (the one assembly of the step's
    /// loads, `record`). With a moving body (free flight, DESIGN.md §8):
    /// 1. predictor: the body's path over the step from the loads of the last two steps;
    /// 2. ξ advanced by one Rosenbrock-W step ([`crate::integrator`]) with the kinematic
    ///    inputs of the predicted body (exact at t0 + Δt/2 and t1, the quadratic through
    ///    t0, t0 + Δt/2, t1 at the inner stage times, error O(Δt³));
    /// 3. loads at t1 on the predicted body;
    /// 4. corrector: the body again from t0 with the load linear between t0 and t1, the wing
    ///    and the loads at t1 re-evaluated on it (the added-mass rates of step 3 reused: the
    ///    two body states differ by O(Δt³)).
    ///
    /// A prescribed body skips 1 and 4, and its inputs are exact at every stage time.
    pub fn step(&mut self, ll: &LiftingLine) -> Result<StepRecord, SimError> {
        let dt = self.dt;
        self.step += 1;
        let step = self.step;
        let t0 = (step - 1) as f64 * dt;
        let t1 = t0 + dt;
        let kin = &self.kin;
        let aero = &ll.params;
        match self.body.predict(kin, t0, dt)? {
            None => {
                kin.evaluate_into(t1, &mut self.ws1)?;
                fill_input(&self.ws1, aero, &mut self.in1);
                for (s, inp) in self.in_stage[..2].iter_mut().enumerate() {
                    kin.evaluate_detail(
                        t0 + STAGE_TIMES[s + 1] * dt,
                        Detail::Elements,
                        &mut self.ws_a,
                    )?;
                    fill_input(&self.ws_a, aero, inp);
                }
            }
            Some([half, end]) => {
                kin.evaluate_with_body(t0 + 0.5 * dt, Detail::Elements, &half, &mut self.ws_a)?;
                let [a, b, mid] = &mut self.in_stage;
                fill_input(&self.ws_a, aero, mid);
                kin.evaluate_with_body(t1, Detail::Elements, &end, &mut self.ws1)?;
                fill_input(&self.ws1, aero, &mut self.in1);
                for (inp, tau) in [(a, STAGE_TIMES[1]), (b, STAGE_TIMES[2])] {
                    quadratic_input([&self.in0, &*mid, &self.in1], tau, inp);
                }
            }
        }
        let [s1, s2, _] = &self.in_stage;
        self.integrator
            .step(ll, &mut self.xi, [&self.in0, s1, s2, &self.in1]);
        check_state(&self.xi, ll.n, step, t1)?;
        ll.outputs(&self.xi, &self.in1, &mut self.out);
        check_circulation(&self.out.gamma, &self.in1, ll, step, t1)?;
        let body = &self.body;
        let rates = load_rates(ll, &self.ws1, dt, &mut |tau, ws| {
            body.wing_near(kin, t1, tau, Detail::Elements, ws)
        })?;
        let mut rec = record(
            step,
            &self.ws1,
            ll,
            &self.out,
            &self.in1,
            &rates,
            body.reference(kin),
        );
        if let Some(b1) = self.body.correct(kin, t0, dt, (rec.force, rec.moment))? {
            kin.evaluate_with_body(t1, Detail::Full, &b1, &mut self.ws1)?;
            fill_input(&self.ws1, aero, &mut self.in1);
            ll.outputs(&self.xi, &self.in1, &mut self.out);
            rec = record(
                step,
                &self.ws1,
                ll,
                &self.out,
                &self.in1,
                &rates,
                self.body.reference(kin),
            );
        }
        self.body.accept((rec.force, rec.moment));
        std::mem::swap(&mut self.ws0, &mut self.ws1);
        std::mem::swap(&mut self.in0, &mut self.in1);
        Ok(rec)
    }
}

/// The input at the fraction `tau` of a step from the quadratic through its values at the
/// step's start, middle and end.
fn quadratic_input(nodes: [&AeroInput; 3], tau: f64, out: &mut AeroInput) {
    let w = [
        2.0 * (tau - 0.5) * (tau - 1.0),
        -4.0 * tau * (tau - 1.0),
        2.0 * tau * (tau - 0.5),
    ];
    let len = nodes[0].airspeed.len();
    out.airspeed.clear();
    out.normal_velocity.clear();
    for i in 0..len {
        out.airspeed
            .push((0..3).map(|j| w[j] * nodes[j].airspeed[i]).sum());
        out.normal_velocity
            .push((0..3).map(|j| w[j] * nodes[j].normal_velocity[i]).sum());
    }
}

/// What `run` returns besides the plant: records, snapshots and the wake.
pub(crate) struct Run {
    pub records: Vec<StepRecord>,
    pub snapshots: Vec<Snapshot>,
    pub wake: Wake,
}

impl Run {
    /// The run's [`SimulationResult`] with the plant's final wing.
    pub fn into_result<B>(self, plant: Plant<B>) -> SimulationResult {
        SimulationResult {
            elements: plant.kin.elements.clone(),
            wing: plant.kin.wing,
            time_step: plant.dt,
            substeps: 1,
            records: self.records,
            snapshots: self.snapshots,
            final_wing: plant.ws0,
            final_wake: self.wake,
        }
    }
}

/// The one time loop of constrained and free flight (the module docs' steps 1–4): `plant`
/// (fresh from [`Plant::new`]) is stepped `case.solver.steps` times, its wake moved by
/// [`crate::wake_step`] on the wing's path (the prescribed kinematics, or the free body's
/// corrected path at the half steps) and shed. `between` runs after each step's wake and
/// snapshot (free flight: the trajectory sample and the primer policy at a cycle end).
pub(crate) fn run<B: BodyMotion>(
    case: &CaseParams,
    ll: &LiftingLine,
    plant: &mut Plant<B>,
    rec0: StepRecord,
    mirror: bool,
    between: &mut dyn FnMut(&mut Plant<B>) -> Result<(), SimError>,
    observer: &mut dyn FnMut(Progress),
) -> Result<Run, SimError> {
    let n = ll.n;
    // Bound of the wake-velocity check, with the element airspeeds (check_wake_velocity).
    let speed = plant.kin.body.speed;
    let dt = plant.dt;
    let steps = case.solver.steps;
    let mut scratch = AeroOutputs::default();
    let mut records = Vec::with_capacity(steps + 1);
    records.push(rec0);
    let mut snapshots = Vec::new();
    let mut wake = Wake::new(n + 1);
    wake.ring_circulation = case.wake.ring_circulation;
    let mut segments = Segments::default();
    // The free body's corrected path at every half step (index 2m = step m), for the wake's
    // stage times; `None` for a prescribed body.
    let mut path: Option<Vec<BodyState>> = plant.body.state().map(|b| vec![b]);
    if case.wake.mode != WakeMode::Off {
        wake.shed(0, &plant.ws0.edge_trailing, &plant.out.gamma);
    }
    let mut next_snapshot = case.snapshot_steps.iter().peekable();
    while next_snapshot.peek().is_some_and(|&&s| s == 0) {
        next_snapshot.next();
        snapshots.push(snapshot(
            0,
            &plant.ws0,
            &plant.out.gamma,
            &wake,
            case,
            mirror,
            &mut segments,
        ));
    }
    let k = case.wake.shed_interval.max(1);
    let mut wake_velocity: Option<(Option<Vec<V3>>, usize)> = None;
    let mut far_wake = FarWakeState::default();
    for step in 1..=steps {
        let t0 = (step - 1) as f64 * dt;
        // 1. Wake velocity from the lattice at t0 (before the wing moves), at the start of each
        //    wake step (k = shed_interval aero steps; t0 is then the time of the newest row).
        //    Rows older than a freeze age neither move nor need a velocity (they still induce).
        //    With a Runge–Kutta wake integrator only the stage-1 velocity is taken here (from a
        //    snapshot at t0, if any); the stages are evaluated in step 4 ([`crate::wake_step`]).
        if (step - 1).is_multiple_of(k) && case.wake.mode == WakeMode::Free && wake.rows() > 0 {
            let frozen_before = match case.wake.age_limit {
                Some(AgeLimit::Freeze { max_age_steps }) => {
                    (step - 1).saturating_sub(max_age_steps)
                }
                _ => 0,
            };
            let first_free_row = wake.first_row_shed_at_or_after(frozen_before);
            let stepper = wake_stepper(case, &plant.kin, mirror, dt, speed, path.as_deref());
            // A snapshot taken at the end of the previous step holds the same lattice's
            // velocities at every point: reuse them.
            let reused = match snapshots.last() {
                Some(s)
                    if s.step == step - 1
                        && first_free_row == 0
                        && !stepper.splits(&wake, step - 1, k) =>
                {
                    Some(s.wake_velocity.clone())
                }
                _ => None,
            };
            let u = match reused {
                Some(u) => Some(u),
                None if !uses_stages(case.wake.integrator) => {
                    ll.outputs(&plant.xi, &plant.in0, &mut scratch);
                    let bound = BoundLattice {
                        quarter_chord: &plant.ws0.edge_quarter_chord,
                        gamma: &scratch.gamma,
                    };
                    lattice_segments(&wake, &bound, &case.wake, step - 1, dt, &mut segments);
                    Some(wake.induced_velocity(&segments, &case.wake, first_free_row, mirror))
                }
                None => None,
            };
            if let Some(u) = &u {
                check_wake_velocity(u, &plant.in0, speed, n + 1, step, t0)?;
            }
            wake_velocity = Some((u, first_free_row));
        }

        // 2.–3. The plant's step: body (if free), ξ, loads at t1.
        records.push(plant.step(ll)?);
        if let (Some(path), Some(p)) = (&mut path, plant.body.step_path()) {
            path.extend(p);
        }

        // 4. Wake motion (one wake step Δt_w = k Δt) and shedding, every k-th step.
        if case.wake.mode != WakeMode::Off && step.is_multiple_of(k) {
            match wake_velocity.take() {
                Some((u, first_free_row)) if uses_stages(case.wake.integrator) => {
                    let stepper =
                        wake_stepper(case, &plant.kin, mirror, dt, speed, path.as_deref());
                    stepper.step(
                        &mut wake,
                        &plant.in0,
                        &records,
                        step,
                        k,
                        first_free_row,
                        u,
                        &mut segments,
                        &mut far_wake,
                    )?;
                }
                Some((Some(u), first_free_row)) => wake.advance(&u, k as f64 * dt, first_free_row),
                _ => {}
            }
            wake.shed(step, &plant.ws0.edge_trailing, &plant.out.gamma);
            wake.drop_aged(case.wake.age_limit, step);
            if let Some(rollup) = &case.wake.rollup
                && wake.roll_up(rollup, step as f64 * dt, dt, mirror) > 0
            {
                // The consolidated rows' points moved: their old-row velocities are not of
                // this lattice any more (crate::wake_step, "Far wake").
                far_wake.clear();
            }
        }
        while next_snapshot.peek().is_some_and(|&&s| s == step) {
            next_snapshot.next();
            snapshots.push(snapshot(
                step,
                &plant.ws0,
                &plant.out.gamma,
                &wake,
                case,
                mirror,
                &mut segments,
            ));
        }
        between(plant)?;
        observer(Progress {
            step,
            steps,
            wake_points: wake.points.len(),
        });
    }
    Ok(Run {
        records,
        snapshots,
        wake,
    })
}

fn wake_stepper<'a>(
    case: &'a CaseParams,
    kin: &'a Kinematics,
    mirror: bool,
    time_step: f64,
    speed: f64,
    body_path: Option<&'a [BodyState]>,
) -> WakeStepper<'a> {
    WakeStepper {
        kin,
        params: &case.wake,
        mirror,
        time_step,
        speed,
        body_path,
    }
}

/// Any failure of [`simulate`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// An invalid parameter.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A numerical failure during the run (blow-up).
    #[error(transparent)]
    Numerical(#[from] NumericalError),
}

/// The ULLT's kinematic inputs (chordwise airspeed, guarded; normal velocity at the ¾ chord)
/// of a wing state.
pub(crate) fn fill_input(ws: &WingState, aero: &AeroParams, input: &mut AeroInput) {
    input.airspeed.clear();
    input.normal_velocity.clear();
    for i in 0..ws.e_span.len() {
        input.airspeed.push(chordwise_airspeed(
            &ws.vrel_quarter_chord[i],
            &ws.e_span[i],
            aero.min_airspeed,
        ));
        input
            .normal_velocity
            .push(ws.vrel_three_quarter_chord[i].dot(&ws.normal[i]));
    }
}

fn check_state(xi: &[f64], n: usize, step: usize, time: f64) -> Result<(), NumericalError> {
    if let Some(idx) = xi.iter().position(|v| !v.is_finite()) {
        let quantity = match idx / n {
            0 => "circulation Γ",
            1 => "Wagner lag state λ1",
            _ => "Wagner lag state λ2",
        };
        return Err(NumericalError::NonFinite {
            quantity,
            step,
            time,
            element: idx % n,
        });
    }
    Ok(())
}

/// Wake points may not move faster than 100 times the fastest wing section (or the flight
/// speed): a regularized wake induces at most ~Γ/r_c, far below that, so a faster point means
/// the wake has blown up (e.g. a core radius far too small for the time step).
pub(crate) fn check_wake_velocity(
    u: &[V3],
    input: &AeroInput,
    speed: f64,
    columns: usize,
    step: usize,
    time: f64,
) -> Result<(), NumericalError> {
    let u_ref = input.airspeed.iter().fold(speed, |a, &b| a.max(b));
    let limit = 100.0 * u_ref;
    for (idx, v) in u.iter().enumerate() {
        let element = idx % columns;
        if !v.iter().all(|c| c.is_finite()) {
            return Err(NumericalError::NonFinite {
                quantity: "wake point velocity",
                step,
                time,
                element,
            });
        }
        if v.norm() > limit {
            return Err(NumericalError::Exploded {
                quantity: "wake point velocity",
                step,
                time,
                element,
                value: v.norm(),
                limit,
            });
        }
    }
    Ok(())
}

/// |Γ_i| may not exceed 100 U_i c_i: ten times the circulation of a section at C_L = 20
/// (⅟₂ U c C_L), far beyond anything the linear model produces for sensible input.
fn check_circulation(
    gamma: &[f64],
    input: &AeroInput,
    ll: &LiftingLine,
    step: usize,
    time: f64,
) -> Result<(), NumericalError> {
    let u_max = input.airspeed.iter().fold(0.0_f64, |a, &b| a.max(b));
    let limit = 100.0 * u_max * ll.chord.iter().fold(0.0_f64, |a, &b| a.max(b));
    for (i, g) in gamma.iter().enumerate() {
        if !g.is_finite() {
            return Err(NumericalError::NonFinite {
                quantity: "circulation",
                step,
                time,
                element: i,
            });
        }
        if g.abs() > limit {
            return Err(NumericalError::Exploded {
                quantity: "circulation",
                step,
                time,
                element: i,
                value: g.abs(),
                limit,
            });
        }
    }
    Ok(())
}

/// dw_mid/dt and the rate of the chordwise normal-velocity gradient g = 2 (w_¾ − w_mid) of
/// each element at the wing state `ws` (for the added-mass force and the non-circulatory
/// couple, crate::aero), by centred differences over ±δ, δ = 10⁻⁴ Δt, of the normal velocities
/// of `wing_at(t ± δ)` (the prescribed kinematics, exact; or the free body extrapolated at its
/// own rates, see [`crate::dynamics::free_flight`]). Zero without added mass or fluid.
fn load_rates(
    ll: &LiftingLine,
    ws: &WingState,
    dt: f64,
    wing_at: &mut dyn FnMut(f64, &mut WingState) -> Result<(), NumericalError>,
) -> Result<Vec<(f64, f64)>, NumericalError> {
    if !(ll.params.added_mass && ll.params.density > 0.0) {
        return Ok(vec![(0.0, 0.0); ll.n]);
    }
    let h = 1e-4 * dt;
    let (mut wp, mut wm) = (WingState::default(), WingState::default());
    wing_at(ws.t + h, &mut wp)?;
    wing_at(ws.t - h, &mut wm)?;
    Ok((0..ll.n)
        .map(|i| {
            let ((mp, gp), (mm, gm)) = (normal_velocities(&wp, i), normal_velocities(&wm, i));
            ((mp - mm) / (2.0 * h), (gp - gm) / (2.0 * h))
        })
        .collect())
}

/// w_mid and g = 2 (w_¾ − w_mid) of element `i`.
fn normal_velocities(s: &WingState, i: usize) -> (f64, f64) {
    let w_mid = s.vrel_mid_chord[i].dot(&s.normal[i]);
    (
        w_mid,
        2.0 * (s.vrel_three_quarter_chord[i].dot(&s.normal[i]) - w_mid),
    )
}

/// The step's loads and record (the one assembly of constrained and free flight): the element
/// forces of §5 (circulatory and profile drag at the quarter chord, added mass at mid-chord)
/// and the non-circulatory couple, summed into the force, the moment about the body origin
/// and the power relative to `reference` = (velocity, angular velocity) of the reference
/// motion, inertial ([`StepRecord::aero_power`]); `rates` from `load_rates`.
fn record(
    step: usize,
    ws: &WingState,
    ll: &LiftingLine,
    out: &AeroOutputs,
    input: &AeroInput,
    rates: &[(f64, f64)],
    reference: (V3, V3),
) -> StepRecord {
    let mut force = V3::zeros();
    let mut moment = V3::zeros();
    let mut aero_power = 0.0;
    for i in 0..ll.n {
        let (accel, gradient_rate) = rates[i];
        let gradient = normal_velocities(ws, i).1;
        let f = ll.element_force(
            i,
            input.airspeed[i],
            out.lift_coefficient[i],
            &ws.vrel_quarter_chord[i],
            (&ws.e_chord[i], &ws.e_span[i], &ws.normal[i]),
            accel,
            gradient,
        );
        let drag = ll.element_profile_drag(i, &ws.vrel_quarter_chord[i], &ws.e_span[i]);
        let couple =
            ll.element_couple(i, input.airspeed[i], gradient, gradient_rate, &ws.e_span[i]);
        force += f.circulatory + f.added_mass + drag;
        moment += (ws.quarter_chord[i] - ws.body_position).cross(&(f.circulatory + drag))
            + (ws.mid_chord[i] - ws.body_position).cross(&f.added_mass)
            + couple;
        let pitch_rate = gradient / (0.5 * ll.chord[i]);
        aero_power += (f.circulatory + drag).dot(&ws.vrel_quarter_chord[i])
            + f.added_mass.dot(&ws.vrel_mid_chord[i])
            + couple.dot(&ws.e_span[i]) * pitch_rate;
    }
    // Relative to the reference motion (StepRecord::aero_power): + F·v_ref + M·ω_ref.
    let (v_ref, w_ref) = reference;
    aero_power += force.dot(&v_ref) + moment.dot(&w_ref);
    StepRecord {
        step,
        t: ws.t,
        phase: ws.phase,
        left: ws.left,
        right: ws.right,
        force,
        moment,
        gamma: out.gamma.clone(),
        lift_coefficient: out.lift_coefficient.clone(),
        left_tip: ws.left_tip,
        left_tip_velocity: ws.left_tip_velocity,
        aero_power,
    }
}

/// Wing + wake segments at time step `step`, with grown cores if the case asks for them.
fn lattice_segments(
    wake: &Wake,
    bound: &BoundLattice,
    params: &WakeParams,
    step: usize,
    time_step: f64,
    segments: &mut Segments,
) {
    match (&params.core_growth, params.core.radius()) {
        (Some(growth), Some(r0)) => {
            wake.segments_with_core_growth(Some(bound), growth, r0, step, time_step, segments)
        }
        _ => wake.segments(Some(bound), segments),
    }
}

fn snapshot(
    step: usize,
    ws: &WingState,
    gamma: &[f64],
    wake: &Wake,
    case: &CaseParams,
    mirror: bool,
    segments: &mut Segments,
) -> Snapshot {
    let (params, time_step) = (&case.wake, case.solver.time_step);
    // Velocities only for a free wake (a prescribed wake does not move; skipping them keeps
    // prescribed runs, e.g. design evaluations, free of Biot–Savart sums).
    let wake_velocity = if params.mode != WakeMode::Free || wake.rows() == 0 {
        Vec::new()
    } else {
        let bound = BoundLattice {
            quarter_chord: &ws.edge_quarter_chord,
            gamma,
        };
        lattice_segments(wake, &bound, params, step, time_step, segments);
        wake.induced_velocity(segments, params, 0, mirror)
    };
    Snapshot {
        step,
        t: ws.t,
        wing: ws.clone(),
        gamma: gamma.to_vec(),
        wake: wake.clone(),
        wake_velocity,
        wing_segments: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body held on the prescribed trajectory but reported as a moving body's path: what a
    /// free-flight run's loop does with its wake (the half-step path handed to
    /// [`crate::wake_step`]), with the loads of the prescribed body.
    #[derive(Clone)]
    struct Held {
        start: BodyState,
        path: Option<[BodyState; 2]>,
    }

    fn prescribed_at(kin: &Kinematics, t: f64) -> BodyState {
        let omega = 2.0 * std::f64::consts::PI * kin.gait.frequency;
        kin.body.state(t, kin.gait.phase(t), omega)
    }

    impl BodyMotion for Held {
        fn predict(
            &mut self,
            kin: &Kinematics,
            t0: f64,
            dt: f64,
        ) -> Result<Option<[BodyState; 2]>, SimError> {
            // At the times the wake's stage times are evaluated at (wake_step::wing_at).
            let m = (t0 / dt).round();
            self.path = Some([
                prescribed_at(kin, (m + 0.5) * dt),
                prescribed_at(kin, (m + 1.0) * dt),
            ]);
            Ok(None)
        }
        fn wing_near(
            &self,
            kin: &Kinematics,
            t: f64,
            tau: f64,
            detail: Detail,
            ws: &mut WingState,
        ) -> Result<(), NumericalError> {
            Prescribed.wing_near(kin, t, tau, detail, ws)
        }
        fn reference(&self, kin: &Kinematics) -> (V3, V3) {
            Prescribed.reference(kin)
        }
        fn state(&self) -> Option<BodyState> {
            Some(self.start)
        }
        fn step_path(&self) -> Option<[BodyState; 2]> {
            self.path
        }
    }

    /// Free flight's wake is moved by the constrained run's wake step: a run whose body is
    /// held on the prescribed trajectory and handed to the wake as a moving body's path
    /// (RK4 stages at the half steps, core growth, the old rows extrapolated) has the
    /// constrained run's records bit for bit and its wake to rounding (the path's times
    /// m·Δt and the loop's (m − 1)·Δt + Δt may differ in the last bit).
    #[test]
    fn a_held_body_moves_its_wake_like_the_constrained_run() {
        let mut case = CaseParams {
            wing: WingParams::default(),
            gait: GaitParams::symmetric(
                2.0,
                0.0,
                crate::kinematics::Morphing::ThreeAxes(crate::kinematics::presets::three_axes()),
            ),
            body: BodyParams {
                speed: 1.0,
                pitch: 0.1,
                heave_amplitude: 0.01,
            },
            aero: AeroParams::default(),
            solver: SolverParams {
                elements: 8,
                time_step: 1.0 / 80.0,
                steps: 60,
            },
            wake: WakeParams {
                symmetry: Symmetry::Off,
                ..Default::default()
            },
            snapshot_steps: vec![],
        };
        case.wake.mode = WakeMode::Free;
        let kin = case.kinematics().unwrap();
        let ll = LiftingLine::new(&kin.elements, case.aero);
        let dt = case.solver.time_step;
        let constrained = {
            let (mut p, rec0) = Plant::new(kin.clone(), &ll, Prescribed, dt).unwrap();
            run(
                &case,
                &ll,
                &mut p,
                rec0,
                false,
                &mut |_| Ok(()),
                &mut |_| {},
            )
            .unwrap()
        };
        let held = Held {
            start: prescribed_at(&kin, 0.0),
            path: None,
        };
        let free = {
            let (mut p, rec0) = Plant::new(kin, &ll, held, dt).unwrap();
            run(
                &case,
                &ll,
                &mut p,
                rec0,
                false,
                &mut |_| Ok(()),
                &mut |_| {},
            )
            .unwrap()
        };
        assert_eq!(constrained.records, free.records);
        let (a, b) = (&constrained.wake, &free.wake);
        assert_eq!(a.points.len(), b.points.len());
        assert!(a.rows() > 50, "{} rows", a.rows());
        let d = a
            .points
            .iter()
            .zip(&b.points)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0_f64, f64::max);
        // The wake moved ~0.75 m: 1e-12 m is rounding.
        assert!(d <= 1e-12, "largest point difference {d:e} m");
    }

    /// An exploding wake is reported with the step and the span station (element) of the point.
    #[test]
    fn exploding_wake_velocity_is_reported_with_step_and_element() {
        let input = AeroInput {
            airspeed: vec![1.0, 2.0],
            normal_velocity: vec![0.0; 2],
        };
        let mut u = vec![V3::new(0.1, 0.0, 0.0); 9];
        assert!(check_wake_velocity(&u, &input, 1.0, 3, 7, 0.1).is_ok());
        u[5] = V3::new(0.0, 0.0, 500.0);
        match check_wake_velocity(&u, &input, 1.0, 3, 7, 0.1) {
            Err(NumericalError::Exploded {
                step: 7,
                element: 2,
                limit,
                ..
            }) => assert_eq!(limit, 200.0),
            other => panic!("unexpected {other:?}"),
        }
        u[4] = V3::new(f64::NAN, 0.0, 0.0);
        assert!(matches!(
            check_wake_velocity(&u, &input, 1.0, 3, 7, 0.1),
            Err(NumericalError::NonFinite {
                step: 7,
                element: 1,
                ..
            })
        ));
    }

    #[test]
    fn exploding_circulation_is_reported() {
        let w = crate::geometry::Wing::new(crate::geometry::WingParams::default()).unwrap();
        let e = BladeElements::new(&w, 4).unwrap();
        let ll = LiftingLine::new(&e, AeroParams::default());
        let input = AeroInput {
            airspeed: vec![1.0; 4],
            normal_velocity: vec![0.0; 4],
        };
        assert!(check_circulation(&[0.1, 0.2, 0.2, 0.1], &input, &ll, 3, 0.0).is_ok());
        assert!(matches!(
            check_circulation(&[0.1, 99.0, 0.2, 0.1], &input, &ll, 3, 0.0),
            Err(NumericalError::Exploded {
                step: 3,
                element: 1,
                ..
            })
        ));
        assert!(matches!(
            check_state(
                &[
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    f64::INFINITY,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0
                ],
                4,
                2,
                0.0
            ),
            Err(NumericalError::NonFinite {
                step: 2,
                element: 0,
                quantity: "Wagner lag state λ1",
                ..
            })
        ));
    }
}
