//! One time step of a free wake with the wing's lattice at the stage times (DESIGN.md §6).
//!
//! **Integrator.** The wake points x_p move with the induced velocity of the whole lattice,
//! dx_p/dt = u(x, t), where the lattice at time t is the wake (its points at their current
//! positions, each segment's core grown to its age at t) plus the bound ring of the wing at t.
//! With [`WakeIntegrator::RungeKutta4`] (default) or [`WakeIntegrator::RungeKutta3`] one wake
//! step Δt_w = k Δt (k = `shed_interval`) from t0 to t1 evaluates u at the stage times
//! t0 + c_i Δt_w (c = 0, ½, ½, 1 or 0, ½, 1) with
//! - the wing's quarter-chord line from the kinematics at that time
//!   ([`Kinematics::evaluate_detail`], exact);
//! - the bound circulation Γ(t) from the aero steps already taken: at an aero step it is that
//!   step's Γ; between two (k odd, c = ½) it is the cubic Lagrange interpolant through the four
//!   nearest recorded steps (error O(Δt⁴), the order of RK4; fewer nodes during the first three
//!   steps);
//! - core radii grown to the age at the stage time (σ² = (σ0² + 4δν·age)·ℓ₀/ℓ,
//!   [`crate::wake::CoreGrowth`]).
//!
//! Order (for a smooth velocity field): 4 (RK4), 3 (RK3); AB2 is 2. Stability for the rotation
//! of a point near a vortex core, dx/dt = Ω × x, i.e. eigenvalues ±iΩ with
//! Ω ≈ Γ/(2πσ²) (≈ 270 1/s at σ = 1 cm, Γ = 0.17 m²/s in the paper case): RK4 is stable for
//! ΩΔt_w ≤ 2√2 = 2.83 (amplification |1 + z + z²/2 + z³/6 + z⁴/24| ≤ 1 at z = iΩΔt), RK3 for
//! ΩΔt_w ≤ √3 = 1.73; Adams–Bashforth 2 is unstable at every step (×2.0 per step at
//! ΩΔt_w = 1.35, ×1.13 at 0.68). Near the wing the cores are youngest (σ = σ0), and with
//! core growth Ω falls like 1/σ² with age.
//!
//! The newest row (shed at t0 at the trailing edge) moves like every other free row; the row
//! shed at t1 is appended after the step (see [`crate::simulation`]).
//!
//! **Far wake** ([`FarWake::Extrapolated`], default). The stiffness that rules out AB2 sits in
//! the young cores: with core growth a row of age τ has σ² = σ0² + 4δν·τ, so the rotation it
//! can induce, Ω ≤ Γ_max/(2πσ²) (Γ_max the largest shed circulation so far), falls below
//! ε/Δt_w once τ ≥ τ_s = (Γ_max Δt_w/(2πε) − σ0²)/(4δν) (ε = `max_omega_dt`, default 0.1).
//! The velocity u = u_Y + u_S is split by source: u_Y of the wing and the rows younger than
//! τ_s at t0 (row groups R.., see [`Wake::segments_at_time_in`]) is summed at every stage;
//! u_S of the old rows (groups 0..R) once per wake step, at t0, and taken at the stage time
//! t0 + cΔt_w as u_S(t0) + c·(u_S(t0) − u_S(t0 − Δt_w)), where u_S(t0 − Δt_w) is the velocity
//! of the same old rows at each point's previous start position (kept by [`FarWakeState`]; the
//! row that turns old during a step is summed separately at its start so the difference is
//! always over one set of sources). That is an AB2-like linear extrapolation along each point's
//! path: local error O(Δt_w³), global O(Δt_w²) with a constant ∝ Ω_S² of the slow part. For
//! a rotation at Ω_S Δt_w ≤ ε its growth per step is of the order of AB2's,
//! |ξ| ≈ 1 + (Ω_S Δt_w)⁴/4 ≤ 1 + 2.6e-5 at ε = 0.1 (not derived for the combined scheme; the
//! measured W differences in docs/free-wake.md, "Extrapolated far wake", are the check). A point without a previous sample (a new row, or a step after the set of old rows
//! changed otherwise, e.g. rows dropped or Γ_max grown) takes u_S(t0) constant over that step.
//! Cost: one full sum plus R − 1 cheap stage sums per step instead of four full ones. With
//! [`FarWake::EveryStage`], or without core growth, every stage sums everything.

use crate::aero::AeroInput;
use crate::biot_savart::Segments;
use crate::field::FieldParams;
use crate::kinematics::{BodyState, Detail, Kinematics, V3, WingState};
use crate::simulation::{SimError, StepRecord, check_wake_velocity};
use crate::wake::{BoundLattice, CoreGrowth, FarWake, Wake, WakeIntegrator, WakeParams};

/// Fixed data of the wake steps of one run.
pub(crate) struct WakeStepper<'a> {
    pub kin: &'a Kinematics,
    pub params: &'a WakeParams,
    /// Sum at one half of the columns and mirror (see [`crate::wake`]).
    pub mirror: bool,
    /// Aero time step Δt \[s\].
    pub time_step: f64,
    /// Flight speed \[m/s\] (bound of the wake-velocity check).
    pub speed: f64,
    /// A free body's path at every half step (index 2m = step m, 2m + 1 = m + ½; the stage
    /// times of RK3 and RK4 all fall on these), which the wing then rides instead of the
    /// prescribed [`Kinematics::body`] (free flight, [`crate::dynamics`]); `None`: prescribed.
    pub body_path: Option<&'a [BodyState]>,
}

impl WakeStepper<'_> {
    /// Advances the free rows `first_free_row..` of `wake` from step `step1 − k` to `step1`
    /// (records hold Γ up to `step1`). `k1`: the stage-1 velocity if already known; `input`:
    /// the aero input at `step1` (its airspeeds bound the velocity check).
    /// `far` carries the old rows' velocities between steps ([`FarWake::Extrapolated`]).
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &self,
        wake: &mut Wake,
        input: &AeroInput,
        records: &[StepRecord],
        step1: usize,
        k: usize,
        first_free_row: usize,
        k1: Option<Vec<V3>>,
        segments: &mut Segments,
        far: &mut FarWakeState,
    ) -> Result<(), SimError> {
        if let Some(split) = self.far_split(wake, step1 - k, k) {
            return self.step_split(
                wake,
                input,
                records,
                (step1, k),
                first_free_row,
                k1,
                segments,
                far,
                split,
            );
        }
        far.clear();
        let dt = self.time_step;
        let step0 = step1 - k;
        let mut ws = WingState::default();
        let mut gamma = Vec::new();
        let method = self.params.integrator;
        let dt_w = k as f64 * dt;
        wake.step_runge_kutta(method, dt_w, first_free_row, k1, |w, c| {
            let t = self.wing_at(records, (step0, k), c, &mut ws, &mut gamma)?;
            let bound = BoundLattice {
                quarter_chord: &ws.edge_quarter_chord,
                gamma: &gamma,
            };
            stage_segments(w, &bound, self.params, t, dt, segments);
            let u = w.induced_velocity(segments, self.params, first_free_row, self.mirror);
            check_wake_velocity(&u, input, self.speed, w.columns, step1, t)?;
            Ok::<_, SimError>(u)
        })
    }
}

impl WakeStepper<'_> {
    /// True if the wake step starting at `step0` (k aero steps long) extrapolates old rows:
    /// its stage-1 velocity is then summed in two parts, so a snapshot's (one sum) is not
    /// reused, which keeps a run bitwise independent of its snapshots.
    pub fn splits(&self, wake: &Wake, step0: usize, k: usize) -> bool {
        self.far_split(wake, step0, k).is_some()
    }

    /// If the old rows' velocity is to be extrapolated: the core growth law, σ0 and the
    /// number of rows that are old at the step's start and at its end, R and R_next.
    pub(crate) fn far_split(&self, wake: &Wake, step0: usize, k: usize) -> Option<FarSplit> {
        let FarWake::Extrapolated { max_omega_dt } = self.params.far_wake else {
            return None;
        };
        if !uses_stages(self.params.integrator) {
            return None;
        }
        let growth = self.params.core_growth.as_ref()?;
        let r0 = self.params.core.radius()?;
        let dt = self.time_step;
        let dt_w = k as f64 * dt;
        let gamma_max = wake.row_gamma.iter().fold(0.0_f64, |m, g| m.max(g.abs()));
        // The slowest growth of a filament that can turn at Γ_max: δ at Γ_max (δ grows with
        // |Γ| under Bhagwat–Leishman; a weaker filament turns slower at the same σ). The
        // strain correction can thin an old core; the bound Ω·Δt_w ≤ ε is then an estimate.
        let rate = growth.rate(gamma_max);
        if !(rate > 0.0 && max_omega_dt > 0.0) || wake.rows() == 0 {
            return None;
        }
        // Ω = Γ_max/(2πσ²) ≤ ε/Δt_w  ⇔  σ² ≥ Γ_max Δt_w/(2πε).
        let sigma2 = gamma_max * dt_w / (2.0 * std::f64::consts::PI * max_omega_dt);
        let min_age = ((sigma2 - r0 * r0) / rate).max(0.0);
        let t0 = step0 as f64 * dt;
        let old = |t: f64| {
            wake.shed_step
                .partition_point(|&s| t - s as f64 * dt >= min_age)
        };
        let (r_old, r_next) = (old(t0), old(t0 + dt_w));
        (r_next > 0).then_some(FarSplit {
            growth: *growth,
            r0,
            r_old,
            r_next,
        })
    }

    /// The wing's quarter chord and Γ at the stage time t0 + cΔt_w (see the module docs).
    fn wing_at(
        &self,
        records: &[StepRecord],
        (step0, k): (usize, usize),
        c: f64,
        ws: &mut WingState,
        gamma: &mut Vec<f64>,
    ) -> Result<f64, SimError> {
        let dt = self.time_step;
        let tau = step0 as f64 + c * k as f64;
        // At an aero step, the time exactly as `simulate` computes it ((m − 1)Δt + Δt), so a
        // velocity reused from a snapshot is bitwise the one computed here.
        let t_kin = if c == 0.0 && step0 > 0 {
            (step0 - 1) as f64 * dt + dt
        } else {
            tau * dt
        };
        match self.body_path {
            None => self.kin.evaluate_detail(t_kin, Detail::Full, ws)?,
            Some(path) => {
                let body = &path[(2.0 * tau).round() as usize];
                self.kin.evaluate_with_body(t_kin, Detail::Full, body, ws)?
            }
        }
        gamma_at(records, tau, gamma);
        Ok(tau * dt)
    }

    /// One Runge–Kutta wake step with the old rows `0..R` extrapolated (module docs, "Far
    /// wake"); `split` = (R, R_next) from [`WakeStepper::far_split`].
    #[allow(clippy::too_many_arguments)]
    fn step_split(
        &self,
        wake: &mut Wake,
        input: &AeroInput,
        records: &[StepRecord],
        (step1, k): (usize, usize),
        first_free_row: usize,
        k1: Option<Vec<V3>>,
        segments: &mut Segments,
        far: &mut FarWakeState,
        split: FarSplit,
    ) -> Result<(), SimError> {
        let dt = self.time_step;
        let step0 = step1 - k;
        let FarSplit {
            growth,
            r0,
            r_old,
            r_next,
        } = split;
        let growth = &growth;
        let sum = |w: &Wake, segs: &Segments| -> Vec<V3> {
            if segs.is_empty() {
                vec![V3::zeros(); w.points.len() - first_free_row.min(w.rows()) * w.columns]
            } else {
                w.induced_velocity(segs, self.params, first_free_row, self.mirror)
            }
        };
        let mut ws = WingState::default();
        let mut gamma = Vec::new();
        // Stage 1 (t0): the old rows, the row(s) turning old during the step, the rest.
        let t0 = self.wing_at(records, (step0, k), 0.0, &mut ws, &mut gamma)?;
        let bound = BoundLattice {
            quarter_chord: &ws.edge_quarter_chord,
            gamma: &gamma,
        };
        let mut part = Segments::default();
        let lattice = |groups: std::ops::Range<usize>, out: &mut Segments| {
            wake.segments_at_time_in(Some(&bound), growth, r0, t0, dt, groups, out)
        };
        lattice(0..r_old, &mut part);
        let u_old = sum(wake, &part);
        lattice(r_old..r_next, &mut part);
        let u_turning = sum(wake, &part);
        let k1 = match k1 {
            Some(u) => u,
            None => {
                lattice(r_old..usize::MAX, segments);
                let mut u = sum(wake, segments);
                for (a, b) in u.iter_mut().zip(&u_old) {
                    *a += b;
                }
                u
            }
        };
        check_wake_velocity(&k1, input, self.speed, wake.columns, step1, t0)?;
        let slope = far.slope(wake, first_free_row, r_old, &u_old);
        far.store(wake, first_free_row, r_next, &u_old, &u_turning);
        let dt_w = k as f64 * dt;
        wake.step_runge_kutta(
            self.params.integrator,
            dt_w,
            first_free_row,
            Some(k1),
            |w, c| {
                let t = self.wing_at(records, (step0, k), c, &mut ws, &mut gamma)?;
                let bound = BoundLattice {
                    quarter_chord: &ws.edge_quarter_chord,
                    gamma: &gamma,
                };
                w.segments_at_time_in(Some(&bound), growth, r0, t, dt, r_old..usize::MAX, segments);
                let mut u = sum(w, segments);
                for ((a, b), d) in u.iter_mut().zip(&u_old).zip(&slope) {
                    *a += b + d * c;
                }
                check_wake_velocity(&u, input, self.speed, w.columns, step1, t)?;
                Ok::<_, SimError>(u)
            },
        )
    }
}

/// The split of one wake step's sources (see [`WakeStepper::far_split`]).
pub(crate) struct FarSplit {
    pub(crate) growth: CoreGrowth,
    pub(crate) r0: f64,
    /// Rows old at the step's start (groups 0..r_old are summed once).
    pub(crate) r_old: usize,
    /// Rows old at the step's end.
    pub(crate) r_next: usize,
}

/// The old rows' velocity between the wake steps of [`FarWake::Extrapolated`] (module docs).
#[derive(Debug, Default)]
pub struct FarWakeState {
    /// The old rows the stored velocities are of: shed steps of the oldest and the newest.
    sources: Option<(usize, usize)>,
    /// Shed steps of the target rows, oldest first.
    rows: Vec<usize>,
    /// Velocity \[m/s\] induced by `sources` at each target point's start of the previous
    /// step, row-major.
    velocity: Vec<V3>,
}

impl FarWakeState {
    /// True if the row shed at `shed_step` lies among the old rows whose velocities are
    /// stored (a change to that row invalidates them).
    pub(crate) fn has_source(&self, shed_step: usize) -> bool {
        self.sources
            .is_some_and(|(a, b)| a <= shed_step && shed_step <= b)
    }

    /// Forgets the stored velocities.
    pub fn clear(&mut self) {
        self.sources = None;
        self.rows.clear();
        self.velocity.clear();
    }

    /// The old rows `0..r_old` of `wake` as (oldest, newest) shed steps.
    fn key(wake: &Wake, r_old: usize) -> Option<(usize, usize)> {
        (r_old > 0).then(|| (wake.shed_step[0], wake.shed_step[r_old - 1]))
    }

    /// u_S(t0) − u_S(t0 − Δt_w) at every target point (rows `first_row..`), zero where the
    /// previous value is not of the same old rows or the point is new.
    pub(crate) fn slope(
        &self,
        wake: &Wake,
        first_row: usize,
        r_old: usize,
        u_old: &[V3],
    ) -> Vec<V3> {
        let mut d = vec![V3::zeros(); u_old.len()];
        if self.sources.is_none() || self.sources != Self::key(wake, r_old) {
            return d;
        }
        let cols = wake.columns;
        for (m, r) in (first_row.min(wake.rows())..wake.rows()).enumerate() {
            if let Ok(q) = self.rows.binary_search(&wake.shed_step[r]) {
                for j in 0..cols {
                    d[m * cols + j] = u_old[m * cols + j] - self.velocity[q * cols + j];
                }
            }
        }
        d
    }

    /// Keeps u_S + u_turning, the velocity of the rows `0..r_next` (old at the next step's
    /// start), at the current points.
    pub(crate) fn store(
        &mut self,
        wake: &Wake,
        first_row: usize,
        r_next: usize,
        u_old: &[V3],
        u_turning: &[V3],
    ) {
        self.sources = Self::key(wake, r_next);
        self.rows.clear();
        self.rows
            .extend_from_slice(&wake.shed_step[first_row.min(wake.rows())..]);
        self.velocity.clear();
        self.velocity
            .extend(u_old.iter().zip(u_turning).map(|(a, b)| a + b));
    }
}

/// Lattice segments at time `t` \[s\] with grown cores if the case asks for them.
pub(crate) fn stage_segments(
    wake: &Wake,
    bound: &BoundLattice,
    params: &WakeParams,
    t: f64,
    time_step: f64,
    segments: &mut Segments,
) {
    match (&params.core_growth, params.core.radius()) {
        (Some(growth), Some(r0)) => {
            wake.segments_at_time(Some(bound), growth, r0, t, time_step, segments)
        }
        _ => wake.segments(Some(bound), segments),
    }
}

/// Γ at the (possibly fractional) step `tau` from the records (one per step, from step 0):
/// the record itself at an integer step, else the Lagrange interpolant through the (up to)
/// four recorded steps nearest to `tau` (cubic: error O(Δt⁴)).
pub(crate) fn gamma_at(records: &[StepRecord], tau: f64, out: &mut Vec<f64>) {
    out.clear();
    let last = records.len() - 1;
    let nearest = tau.round();
    if (tau - nearest).abs() < 1e-9 && nearest >= 0.0 && (nearest as usize) <= last {
        out.extend_from_slice(&records[nearest as usize].gamma);
        return;
    }
    let nodes = (last + 1).min(4);
    // First node: floor(τ) − 1, shifted so all nodes are recorded.
    let first = (tau.floor() as i64 - 1).clamp(0, (last + 1 - nodes) as i64) as usize;
    let idx: Vec<usize> = (first..first + nodes).collect();
    let n = records[0].gamma.len();
    out.resize(n, 0.0);
    for &a in &idx {
        let mut w = 1.0;
        for &b in &idx {
            if a != b {
                w *= (tau - b as f64) / (a as f64 - b as f64);
            }
        }
        for (o, g) in out.iter_mut().zip(&records[a].gamma) {
            *o += w * g;
        }
    }
}

/// True if `method` needs the lattice at stage times (Runge–Kutta), false for AB2.
pub(crate) fn uses_stages(method: WakeIntegrator) -> bool {
    method.tableau().is_some()
}

impl crate::simulation::Snapshot {
    /// The lattice of this snapshot (wing + wake) with the cores the wake's velocity used:
    /// each segment's core radius grown to its age at the snapshot (σ² = σ0² + 4δν·age) when
    /// `params.core_growth` is set, and the [`FieldParams`] of the fields
    /// ([`FieldParams::for_core`]: velocity kernel `params.core`; Gaussian-filament vorticity,
    /// whose σ is then each segment's own radius, with the default cutoff and floor).
    /// `time_step` is the aero Δt \[s\] of the run. The singular kernel (no core) gets
    /// σ = [`crate::field::DEFAULT_CORE_RADIUS`] for the vorticity.
    pub fn lattice(&self, params: &WakeParams, time_step: f64) -> (Segments, FieldParams) {
        let mut segments = Segments::default();
        if let Some(wing) = &self.wing_segments {
            // The UVLM's rings: the wake alone, then the rings with the wake's core at age 0.
            let t = self.step as f64 * time_step;
            let r0 = match (&params.core_growth, params.core.radius()) {
                (Some(growth), Some(r0)) => {
                    self.wake
                        .segments_at_time(None, growth, r0, t, time_step, &mut segments);
                    Some(r0)
                }
                _ => {
                    self.wake.segments(None, &mut segments);
                    None
                }
            };
            for k in 0..wing.len() {
                segments.push(wing.a(k), wing.b(k), wing.gamma[k]);
                if let Some(r0) = r0 {
                    segments.core_radius.push(r0);
                }
            }
            return (segments, FieldParams::for_core(params.core));
        }
        let bound = BoundLattice {
            quarter_chord: &self.wing.edge_quarter_chord,
            gamma: &self.gamma,
        };
        stage_segments(
            &self.wake,
            &bound,
            params,
            self.step as f64 * time_step,
            time_step,
            &mut segments,
        );
        (segments, FieldParams::for_core(params.core))
    }
}
