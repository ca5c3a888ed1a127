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
//! - core radii grown to the age at the stage time (σ² = σ0² + 4δν·age, [`crate::wake::CoreGrowth`]).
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

use crate::aero::AeroInput;
use crate::biot_savart::Segments;
use crate::field::FieldParams;
use crate::kinematics::{Detail, Kinematics, V3, WingState};
use crate::simulation::{SimError, StepRecord, check_wake_velocity};
use crate::wake::{BoundLattice, Wake, WakeIntegrator, WakeParams};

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
}

impl WakeStepper<'_> {
    /// Advances the free rows `first_free_row..` of `wake` from step `step1 − k` to `step1`
    /// (records hold Γ up to `step1`). `k1`: the stage-1 velocity if already known; `input`:
    /// the aero input at `step1` (its airspeeds bound the velocity check).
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
    ) -> Result<(), SimError> {
        let dt = self.time_step;
        let step0 = step1 - k;
        let mut ws = WingState::default();
        let mut gamma = Vec::new();
        let method = self.params.integrator;
        let dt_w = k as f64 * dt;
        wake.step_runge_kutta(method, dt_w, first_free_row, k1, |w, c| {
            let tau = step0 as f64 + c * k as f64;
            let t = tau * dt;
            // At an aero step, the time exactly as `simulate` computes it ((m − 1)Δt + Δt), so a
            // velocity reused from a snapshot is bitwise the one computed here.
            let t_kin = if c == 0.0 && step0 > 0 {
                (step0 - 1) as f64 * dt + dt
            } else {
                t
            };
            self.kin.evaluate_detail(t_kin, Detail::Full, &mut ws)?;
            gamma_at(records, tau, &mut gamma);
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
