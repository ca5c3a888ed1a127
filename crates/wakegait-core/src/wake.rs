//! Vortex-ring lattice of the wing and its wake (DESIGN.md §6).
//!
//! **Rows.** The wake is a list of rows of `n + 1` points (one per element edge), oldest
//! first. Every time step the trailing-edge points are shed as a new row, carrying the
//! element circulations `Γ_i(t)` at that instant. The bound vortex is the quarter-chord row of
//! the wing; the newest wake row coincides with the current trailing edge.
//!
//! **Rings.** Strip k (k = 1..R, between row k−1 (older, "back") and row k (newer, "front"))
//! holds ring i with circulation `G_k[i]` = the circulation row k had when it was shed (the ring
//! *behind* a point carries that point's shedding circulation); the bound strip R+1 between the
//! newest row (trailing edge) and the quarter-chord line carries the current `Γ_i`. Ring i is
//! traversed `front[i+1] → front[i] → back[i] → back[i+1]`, so Γ > 0 puts the bound vortex along
//! −e_s (lift for a wing flying +x, see [`crate::aero`]).
//!
//! **Merged edges.** Shared edges are single segments carrying the difference of their two
//! rings, so each edge is evaluated once and total circulation is conserved by construction:
//! - spanwise (shed vorticity) at row k, `row_k[i] → row_k[i+1]`: `G_{k+1}[i] − G_k[i]`;
//! - streamwise (trailed vorticity) at column j of strip k, `row_{k−1}[j] → row_k[j]`:
//!   `G_k[j−1] − G_k[j]` (with G = 0 outside 0..n and outside the strips).
//!   Segments with exactly zero circulation (e.g. the trailing edge at shedding) are skipped.
//!
//! **Motion.** `Free`: each point moves with the induced velocity of the whole system (bound +
//! wake), by [`WakeIntegrator::RungeKutta4`] (default) or RK3 with the wing's lattice at the
//! stage times (order, stability and the Γ interpolation between aero steps:
//! [`crate::wake_step`]'s module docs and [`WakeIntegrator`]), or by Adams–Bashforth 2
//! `x ← x + Δt (3/2 u_n − 1/2 u_{n−1})` (first step of a point: Euler), which is unstable for
//! the rotation near a core (DESIGN.md §6); `Prescribed`: points stay where they were shed
//! (inertial frame); `Off`: no wake.
//!
//! **Ring circulation.** By default ([`RingCirculation::MidInterval`]) the ring between the rows
//! shed at t_(k−1) and t_k carries ½(Γ(t_(k−1)) + Γ(t_k)), so each spanwise edge holds the
//! vorticity shed around the time its row was shed (second order in Δt_w; measured: the wake's
//! difference under halving of Δt_w falls 2–3×, docs/free-wake.md, "Convergence").
//! Rows older than `max_age` can be frozen (still induce, stop moving) or dropped.
//!
//! **Wake time step.** The wake does not feed back into the loads, so its time resolution is
//! its own: with `shed_interval = k` a row is shed every k-th aero step (carrying Γ(t) of
//! that step) and a free wake is advanced by one step of Δt_w = k Δt (case files default to
//! [`default_shed_interval`], ≈ T/50). Between sheds the bound ring reaches back from the quarter
//! chord to the newest row (the TE has moved on by < k Δt); Kelvin's theorem holds as before.
//! Rows are U k Δt apart: the sheet stays smooth while that spacing is at most about the core
//! radius. The cost of a free wake falls like k⁻³ (k× fewer targets, sources and
//! evaluations). The same option as `DTfvw` of OpenFAST's free vortex wake module (Shaler
//! et al. 2020, NREL/TP-5000-75959).
//!
//! **Core growth** (default, DESIGN.md §6): σ² = (σ0² + 4 δ ν τ)·ℓ₀/ℓ with τ the age of a
//! segment (spanwise edge: its row; streamwise edge: the mean of its two rows; bound vortex:
//! 0), σ the Gaussian radius of the kernel's Lamb–Oseen factor 1 − exp(−ρ²/σ²), δ = 1 +
//! a₁|Γ|/ν per segment (Bhagwat–Leishman, Γ the segment's own circulation) or a constant, and
//! ℓ₀/ℓ the strain correction (ℓ₀ the segment's length when its newer row was shed; see
//! [`CoreGrowth`]). The Biot–Savart sums then use a core radius per segment; the treecode
//! bounds its regularization error with the largest.
//!
//! **Precision.** With [`Precision::F32`] the direct sums of the free wake run in single
//! precision (positions and the time integration stay f64): relative velocity errors ≈ 1e-6,
//! far below the wake's time-discretization error (docs/free-wake.md, "Convergence").
//!
//! **Mirror symmetry.** With [`Symmetry::Auto`] and a gait that drives both wings the same way
//! (the body moves only in its plane of symmetry x–z), the flow is mirror-symmetric about y = 0:
//! u(x, −y, z) = (u, −v, w)(x, y, z). Column j of a row is the mirror of column n − j (span
//! stations are symmetric), so the induced velocity is summed at columns 0..=n/2 only (all
//! segments, both halves, still induce) and mirrored to the others; the centre column gets
//! v = 0 exactly. This halves the cost of a free wake and is exact for a symmetric case; it also
//! keeps the wake symmetric, i.e. it suppresses antisymmetric instabilities that round-off would
//! otherwise seed ([`Symmetry::Off`] evaluates every point).
//! The wake does not feed back into the loads (DESIGN.md §6: the ULLT downwash is the Fourier
//! formula of §5).

pub mod rollup;

use crate::biot_savart::{CoreModel, Points, Segments, SumOptions, induced_velocity_with};
use crate::kinematics::V3;
use crate::treecode::Summation;
pub use rollup::{Rollup, RowNodes, VortexKind, VortexNode};

pub use crate::biot_savart::Precision;

/// How the wake moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WakeMode {
    /// Points move with the induced velocity (default).
    #[default]
    Free,
    /// Points stay where they were shed.
    Prescribed,
    /// No wake is shed.
    Off,
}

/// What happens to rows older than the age limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AgeLimit {
    /// Old rows stop moving but still induce velocity.
    Freeze {
        /// Age limit in time steps.
        max_age_steps: usize,
    },
    /// Old rows are removed.
    Drop {
        /// Age limit in time steps.
        max_age_steps: usize,
    },
}

/// Use of the left–right mirror symmetry of the flow (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Symmetry {
    /// Mirror the induced velocity when the case is symmetric (default).
    #[default]
    Auto,
    /// Always evaluate every wake point.
    Off,
}

/// Viscous core growth (DESIGN.md §6; Bhagwat & Leishman 2002, *J. Am. Helicopter Soc.* 47,
/// 157; Ananthan & Leishman 2004, *J. Am. Helicopter Soc.* 49, 176): a filament of age τ,
/// circulation Γ and length ℓ (ℓ₀ when it was shed) has the core radius
///
///   σ² = (σ0² + 4 δ ν τ) · ℓ₀/ℓ,
///
/// σ0 the radius of the [`CoreModel`], δ from the [`CoreGrowthLaw`] (Bhagwat–Leishman: δ = 1 +
/// a₁|Γ|/ν, per filament; or a constant eddy-viscosity factor), and the factor ℓ₀/ℓ the
/// strain correction (a filament's core area shrinks as it is stretched, volume conservation;
/// [`CoreGrowth::strain_correction`]).
///
/// The law is written for the radius the kernel uses: the Lamb–Oseen factor of
/// [`crate::biot_savart`] is 1 − exp(−ρ²/σ²), the velocity of a diffusing line vortex
/// (ω ∝ exp(−ρ²/(4ν t))), so σ² grows by exactly 4 δ ν per second. OpenFAST's OLAF writes the
/// same law for the peak-velocity radius r_c = 1.12 σ, r_c² = r_c0² + 4·1.25643·δν τ with the
/// factor 1 − exp(−1.25643 ρ²/r_c²); applying that form to σ grows the core 1.26× too fast.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoreGrowth {
    /// The eddy-viscosity factor δ (default [`CoreGrowthLaw::default`], Bhagwat–Leishman).
    pub law: CoreGrowthLaw,
    /// Kinematic viscosity ν [m²/s] (default 1.5e-5, air at 20 °C).
    pub kinematic_viscosity: f64,
    /// Strain correction σ² ∝ ℓ₀/ℓ (default true). Applied to the segments whose length at
    /// shedding the wake knows (see [`Wake::segments_at_time`]); the bound vortex and the
    /// newest strip (age 0) are not corrected.
    pub strain_correction: bool,
}

/// How the eddy-viscosity factor δ of [`CoreGrowth`] is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CoreGrowthLaw {
    /// A constant δ (dimensionless, ≥ 1; 1 = laminar diffusion; OpenFAST OLAF's guidance
    /// 1–1000, its default 100; this crate's earlier default [`DEFAULT_CORE_GROWTH_DELTA`]).
    Constant {
        /// δ (dimensionless).
        delta: f64,
    },
    /// Bhagwat & Leishman's δ = 1 + a₁|Γ|/ν per filament, Γ the filament's circulation (the
    /// measured law for tip vortices; default a₁ = [`DEFAULT_BHAGWAT_LEISHMAN_A1`]).
    BhagwatLeishman {
        /// a₁ (dimensionless, ≥ 0).
        a1: f64,
    },
}

/// Default: the constant δ = [`DEFAULT_CORE_GROWTH_DELTA`] of the earlier releases. The
/// measured law ([`CoreGrowthLaw::BhagwatLeishman`]) is an option, not the default: with it
/// the rolled-up wake ([`rollup`]) of the paper case does not converge under halving of the
/// wake time step (nodes of the last cycle 20/113 mm median/p95, impulse 55 %), where at
/// δ = 500 it does (0.49/2.6 mm, 1.9 %; docs/free-wake.md, "Round 6").
impl Default for CoreGrowthLaw {
    fn default() -> Self {
        Self::Constant {
            delta: DEFAULT_CORE_GROWTH_DELTA,
        }
    }
}

/// Bhagwat & Leishman's a₁ = 6.5·10⁻⁵ (Bhagwat & Leishman 2002, fitted to measured tip
/// vortices; Ananthan & Leishman 2004 give 10⁻⁴ for flapping wings, PteraSoftware's value):
/// δ ≈ 1.5 at Γ/ν ≈ 8000, the paper case's tip vortex.
pub const DEFAULT_BHAGWAT_LEISHMAN_A1: f64 = 6.5e-5;

/// Default δ of [`CoreGrowthLaw::Constant`]: 500, inside OpenFAST OLAF's guidance 1–1000 (its
/// default is 100; Shaler et al. 2020, NREL/TP-5000-75959). The smallest of 100, 200, 300, 500,
/// 1000 for which the lattice W of the paper-size case converged pointwise under halving of the
/// wake time step (median < 1 mm, p95 < 5 mm): an eddy viscosity Γ/(δν) ≈ 20, about 300× the
/// measured law (DESIGN.md §6, "Which viscosity").
pub const DEFAULT_CORE_GROWTH_DELTA: f64 = 500.0;

/// Kinematic viscosity of air at 20 °C [m²/s].
pub const AIR_KINEMATIC_VISCOSITY: f64 = 1.5e-5;

impl Default for CoreGrowth {
    fn default() -> Self {
        Self {
            law: CoreGrowthLaw::default(),
            kinematic_viscosity: AIR_KINEMATIC_VISCOSITY,
            strain_correction: false,
        }
    }
}

impl CoreGrowth {
    /// A constant-δ law with the default viscosity and no strain correction (the model of
    /// the earlier releases).
    pub fn constant(delta: f64) -> Self {
        Self {
            law: CoreGrowthLaw::Constant { delta },
            kinematic_viscosity: AIR_KINEMATIC_VISCOSITY,
            strain_correction: false,
        }
    }

    /// The measured law (DESIGN.md §6): Bhagwat–Leishman δ = 1 + a₁|Γ|/ν with a₁ =
    /// [`DEFAULT_BHAGWAT_LEISHMAN_A1`], the default viscosity and the strain correction.
    pub fn bhagwat_leishman() -> Self {
        Self {
            law: CoreGrowthLaw::BhagwatLeishman {
                a1: DEFAULT_BHAGWAT_LEISHMAN_A1,
            },
            kinematic_viscosity: AIR_KINEMATIC_VISCOSITY,
            strain_correction: true,
        }
    }

    /// The eddy-viscosity factor δ of a filament of circulation `gamma` [m²/s].
    pub fn delta(&self, gamma: f64) -> f64 {
        match self.law {
            CoreGrowthLaw::Constant { delta } => delta,
            CoreGrowthLaw::BhagwatLeishman { a1 } => {
                1.0 + a1 * gamma.abs() / self.kinematic_viscosity
            }
        }
    }

    /// Core radius σ \[m\] at age `age` \[s\] of a core that started at `r0` \[m\], for a
    /// filament of circulation `gamma` [m²/s], without strain: σ² = σ0² + 4δ(Γ)ν·age.
    pub fn radius(&self, r0: f64, age: f64, gamma: f64) -> f64 {
        (r0 * r0 + 4.0 * self.delta(gamma) * self.kinematic_viscosity * age.max(0.0)).sqrt()
    }

    /// As [`CoreGrowth::radius`] with the strain correction σ² · ℓ₀/ℓ, `stretch` = ℓ/ℓ₀ (the
    /// factor is left out when the law has none, or `stretch` is not a positive finite number).
    pub fn radius_stretched(&self, r0: f64, age: f64, gamma: f64, stretch: f64) -> f64 {
        let s = self.radius(r0, age, gamma);
        if self.strain_correction && stretch.is_finite() && stretch > 0.0 {
            s / stretch.sqrt()
        } else {
            s
        }
    }

    /// Growth rate of σ², 4δν [m²/s], for a filament of circulation `gamma`.
    pub fn rate(&self, gamma: f64) -> f64 {
        4.0 * self.delta(gamma) * self.kinematic_viscosity
    }
}

/// Time integrator of the free wake's points (see the module docs for order and stability).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WakeIntegrator {
    /// Adams–Bashforth 2 (one velocity evaluation per wake step; first step Euler). Second
    /// order, but it amplifies a rotation at every step size (×2.0 per step at ΩΔt = 1.35,
    /// ×1.13 at 0.68; DESIGN.md §6).
    AdamsBashforth2,
    /// Kutta's third-order Runge–Kutta (3 evaluations per step), stable for a rotation rate Ω
    /// while ΩΔt ≤ √3.
    RungeKutta3,
    /// Classical fourth-order Runge–Kutta (4 evaluations per step), stable while ΩΔt ≤ 2√2
    /// (default).
    #[default]
    RungeKutta4,
}

/// How a Runge–Kutta wake step evaluates the velocity induced by the old wake (see
/// [`crate::wake_step`], "Far wake").
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FarWake {
    /// Every segment at every stage (plain Runge–Kutta).
    EveryStage,
    /// Rows old enough that their grown cores turn slower than `max_omega_dt / Δt_w`
    /// (Ω = Γ_max/(2πσ²) ≤ max_omega_dt/Δt_w) are summed once per wake step and their
    /// velocity is extrapolated linearly in time to the stage times; the young rows and the
    /// wing are summed at every stage. Second order in the old rows' part, the Runge–Kutta
    /// order in the rest. Needs core growth (without it no row ever qualifies).
    Extrapolated {
        /// Bound on Ω·Δt_w of the old rows (dimensionless, 0 < value ≤ 0.5).
        max_omega_dt: f64,
    },
}

/// Default bound on Ω·Δt_w of the rows whose velocity [`FarWake::Extrapolated`] extrapolates
/// (docs/free-wake.md, "Extrapolated far wake": its effect on W is measured there).
pub const DEFAULT_FAR_WAKE_OMEGA_DT: f64 = 0.1;

impl Default for FarWake {
    fn default() -> Self {
        FarWake::Extrapolated {
            max_omega_dt: DEFAULT_FAR_WAKE_OMEGA_DT,
        }
    }
}

/// An explicit Runge–Kutta tableau: nodes c, the strictly lower rows of a (row i has i
/// entries), weights b.
pub type Tableau = (&'static [f64], &'static [&'static [f64]], &'static [f64]);

impl WakeIntegrator {
    /// Butcher tableau (c, a, b) of the Runge–Kutta methods; None for Adams–Bashforth.
    pub fn tableau(self) -> Option<Tableau> {
        match self {
            Self::AdamsBashforth2 => None,
            Self::RungeKutta3 => Some((
                &[0.0, 0.5, 1.0],
                &[&[], &[0.5], &[-1.0, 2.0]],
                &[1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0],
            )),
            Self::RungeKutta4 => Some((
                &[0.0, 0.5, 0.5, 1.0],
                &[&[], &[0.5], &[0.0, 0.5], &[0.0, 0.0, 1.0]],
                &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
            )),
        }
    }
}

/// Default number of wake rows per gait cycle, i.e. the default wake time step
/// Δt_w ≈ T/50 (see [`default_shed_interval`] and docs/free-wake.md,
/// "Defaults of the free wake").
pub const DEFAULT_WAKE_ROWS_PER_CYCLE: usize = 50;

/// Default wake time step in aero steps for `steps_per_cycle` steps per cycle: the largest
/// divisor k of `steps_per_cycle` with at least [`DEFAULT_WAKE_ROWS_PER_CYCLE`] rows per cycle
/// (k = 2 at 100 steps per cycle; 1 when there are fewer steps than that).
pub fn default_shed_interval(steps_per_cycle: usize) -> usize {
    (1..=steps_per_cycle.max(1))
        .rev()
        .find(|&k| {
            steps_per_cycle.is_multiple_of(k) && steps_per_cycle / k >= DEFAULT_WAKE_ROWS_PER_CYCLE
        })
        .unwrap_or(1)
}

/// Default age limit of a case file's free wake in gait cycles: none, every row moves. A case
/// file's free wake rolls up by default ([`rollup::DEFAULT_ROLLUP`]), so the old wake is a few
/// filaments per row and moving it costs little (docs/free-wake.md, "Round 6"; earlier
/// releases froze rows older than one cycle). Case files turn a limit into
/// [`WakeParams::age_limit`] (steps); the core's [`WakeParams::default`] has no limit.
pub const DEFAULT_FREEZE_AFTER_CYCLES: Option<f64> = None;

/// Wake parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct WakeParams {
    /// How the wake moves (default free).
    pub mode: WakeMode,
    /// Vortex core of all segments (default [`CoreModel::default`]).
    pub core: CoreModel,
    /// Direct or tree summation of the Biot–Savart sums (default: automatic).
    pub summation: Summation,
    /// What happens to old rows (default None: rows never age out).
    pub age_limit: Option<AgeLimit>,
    /// Whether a symmetric case evaluates only one half of the wake (default: auto).
    pub symmetry: Symmetry,
    /// Wake time step in aero steps, k ≥ 1 (default 1): a row is shed and the wake advanced
    /// by Δt_w = k Δt every k-th step (see the module docs).
    pub shed_interval: usize,
    /// Arithmetic of direct sums of the free wake (default f32).
    pub precision: Precision,
    /// Core radius growing with the age of each segment (default: [`CoreGrowth::default`],
    /// the constant δ; None = constant core).
    pub core_growth: Option<CoreGrowth>,
    /// Time integrator of a free wake (default [`WakeIntegrator::RungeKutta4`]).
    pub integrator: WakeIntegrator,
    /// Circulation of the wake rings (default [`RingCirculation::MidInterval`]).
    pub ring_circulation: RingCirculation,
    /// How Runge–Kutta steps sum the old wake (default [`FarWake::Extrapolated`]).
    pub far_wake: FarWake,
    /// Roll-up of rows older than τ_c into vortex filaments ([`rollup`]; default None: the
    /// core does not know the cycle length; a case file's free wake with a core rolls up
    /// ([`rollup::DEFAULT_ROLLUP`]) at [`rollup::DEFAULT_ROLLUP_AGE_CYCLES`]).
    pub rollup: Option<Rollup>,
}

impl Default for WakeParams {
    fn default() -> Self {
        Self {
            mode: WakeMode::Free,
            core: CoreModel::default(),
            summation: Summation::default(),
            age_limit: None,
            symmetry: Symmetry::Auto,
            shed_interval: 1,
            precision: Precision::F32,
            core_growth: Some(CoreGrowth::default()),
            integrator: WakeIntegrator::default(),
            ring_circulation: RingCirculation::default(),
            far_wake: FarWake::default(),
            rollup: None,
        }
    }
}

/// The shed wake: rows of points (oldest first) with their shedding circulations.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Wake {
    /// Points per row, n + 1.
    pub columns: usize,
    /// Point positions \[m\], row-major (row r, column j at r·columns + j).
    pub points: Vec<V3>,
    /// Circulation of each element when the row was shed [m²/s], row-major with n per row.
    pub row_gamma: Vec<f64>,
    /// Time step index at which each row was shed.
    pub shed_step: Vec<usize>,
    /// Previous induced velocity of each point (for Adams–Bashforth) [m/s]; None if new.
    pub previous_velocity: Vec<Option<V3>>,
    /// Circulation of the ring between two rows (see [`RingCirculation`]).
    pub ring_circulation: RingCirculation,
    /// Length \[m\] of each streamwise edge when its newer row was shed (the edge from row
    /// r − 1 to row r at column j, at r·columns + j; 0 for row 0), for the strain correction
    /// of [`CoreGrowth`].
    pub stream_length0: Vec<f64>,
    /// Length \[m\] of each spanwise edge when its row was shed (row-major, n per row).
    pub span_length0: Vec<f64>,
    /// The consolidation of the rolled-up rows, which are the oldest ones: entry r belongs
    /// to row r (see [`rollup`]); empty without roll-up.
    pub nodes: Vec<RowNodes>,
}

/// Circulation of the wake ring between the rows shed at t_(k−1) and t_k.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RingCirculation {
    /// Γ(t_k), the circulation when its newer row was shed (the classical lattice): the shed
    /// vortex Γ(t_(k+1)) − Γ(t_k) then sits on row k, half a row behind the middle of the
    /// interval it was shed in, an O(Δt_w) error of the wake's induced velocity.
    AtShedding,
    /// ½(Γ(t_(k−1)) + Γ(t_k)), the circulation at the middle of the interval (default): the
    /// shed vortex on row k is the vorticity shed over t_(k−½) … t_(k+½), centred on the row,
    /// so the lattice is a second-order (midpoint) discretization of the shed sheet. The
    /// newest spanwise edge carries Γ(t) − ½(Γ(t_(R−1)) + Γ(t_R)). Kelvin's theorem holds as
    /// before (edges are differences of ring circulations).
    #[default]
    MidInterval,
}

/// The wing's part of the lattice at one instant. Its trailing edge is the newest wake row
/// (shed at this instant), so only the quarter-chord line is needed.
pub struct BoundLattice<'a> {
    /// Quarter-chord edge points \[m\], len n + 1.
    pub quarter_chord: &'a [V3],
    /// Γ_i [m²/s], len n.
    pub gamma: &'a [f64],
}

impl Wake {
    /// An empty wake with `columns` points per row (n + 1).
    pub fn new(columns: usize) -> Self {
        Self {
            columns,
            ..Default::default()
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.shed_step.len()
    }

    /// Row `r`'s points.
    pub fn row(&self, r: usize) -> &[V3] {
        &self.points[r * self.columns..(r + 1) * self.columns]
    }

    /// Row `r`'s shedding circulations, len n.
    pub fn row_circulation(&self, r: usize) -> &[f64] {
        let n = self.columns - 1;
        &self.row_gamma[r * n..(r + 1) * n]
    }

    /// Circulation [m²/s] of ring i of strip k (between rows k − 1 and k, 1 ≤ k < rows), by
    /// [`Wake::ring_circulation`].
    pub fn ring_gamma(&self, k: usize, i: usize) -> f64 {
        let n = self.columns - 1;
        match self.ring_circulation {
            RingCirculation::AtShedding => self.row_gamma[k * n + i],
            RingCirculation::MidInterval => {
                0.5 * (self.row_gamma[k * n + i] + self.row_gamma[(k - 1) * n + i])
            }
        }
    }

    /// Appends a row shed at `step` from the trailing edge with circulations `gamma`.
    pub fn shed(&mut self, step: usize, trailing_edge: &[V3], gamma: &[f64]) {
        debug_assert_eq!(trailing_edge.len(), self.columns);
        if let Some(r) = self.rows().checked_sub(1) {
            let prev = self.row(r).to_vec();
            self.stream_length0
                .extend(prev.iter().zip(trailing_edge).map(|(a, b)| (b - a).norm()));
        } else {
            self.stream_length0
                .extend(std::iter::repeat_n(0.0, trailing_edge.len()));
        }
        self.span_length0
            .extend(trailing_edge.windows(2).map(|w| (w[1] - w[0]).norm()));
        self.points.extend_from_slice(trailing_edge);
        self.row_gamma.extend_from_slice(gamma);
        self.shed_step.push(step);
        self.previous_velocity
            .extend(std::iter::repeat_n(None, self.columns));
    }

    /// A copy of the rows `rows` (a range of row indices) as a wake of its own.
    pub fn sub_rows(&self, rows: std::ops::Range<usize>) -> Wake {
        let (c, n) = (self.columns, self.columns - 1);
        let (a, b) = (rows.start, rows.end);
        let slice = |v: &[f64], w: usize| v.get(a * w..b * w).unwrap_or(&[]).to_vec();
        Wake {
            columns: c,
            points: self.points[a * c..b * c].to_vec(),
            row_gamma: self.row_gamma[a * n..b * n].to_vec(),
            shed_step: self.shed_step[a..b].to_vec(),
            ring_circulation: self.ring_circulation,
            previous_velocity: self.previous_velocity[a * c..b * c].to_vec(),
            stream_length0: slice(&self.stream_length0, c),
            span_length0: slice(&self.span_length0, n),
            nodes: self
                .nodes
                .get(a..b.min(self.nodes.len()))
                .unwrap_or(&[])
                .to_vec(),
        }
    }

    /// Removes the `count` oldest rows.
    pub fn drop_oldest(&mut self, count: usize) {
        let count = count.min(self.rows());
        let n = self.columns - 1;
        self.points.drain(..count * self.columns);
        self.previous_velocity.drain(..count * self.columns);
        self.stream_length0
            .drain(..(count * self.columns).min(self.stream_length0.len()));
        self.span_length0
            .drain(..(count * n).min(self.span_length0.len()));
        self.nodes.drain(..count.min(self.nodes.len()));
        self.row_gamma.drain(..count * n);
        self.shed_step.drain(..count);
    }

    /// Applies an [`AgeLimit::Drop`] at time step `step`: removes the rows shed more than
    /// `max_age_steps` aero steps ago (frozen rows and `None` are left alone).
    pub fn drop_aged(&mut self, limit: Option<AgeLimit>, step: usize) {
        if let Some(AgeLimit::Drop { max_age_steps }) = limit {
            let old = self
                .shed_step
                .iter()
                .take_while(|&&s| s + max_age_steps < step)
                .count();
            self.drop_oldest(old);
        }
    }

    /// All merged segments of the lattice: wake plus, if given, the bound strip.
    pub fn segments(&self, bound: Option<&BoundLattice>, out: &mut Segments) {
        self.lattice_segments(bound, None, out);
    }

    /// As [`Wake::segments`], with each segment's core radius grown with its age (see
    /// [`CoreGrowth`]): a spanwise edge has the age of its row, a streamwise edge the mean age
    /// of its two rows, and the bound vortex (quarter chord) age 0. `step` is the current time
    /// step, `time_step` Δt \[s\], `r0` the initial core radius \[m\].
    pub fn segments_with_core_growth(
        &self,
        bound: Option<&BoundLattice>,
        growth: &CoreGrowth,
        r0: f64,
        step: usize,
        time_step: f64,
        out: &mut Segments,
    ) {
        let ages = (growth, r0, step, time_step);
        self.lattice_segments(bound, Some(ages), out);
    }

    /// As [`Wake::segments_with_core_growth`] at any time `time` \[s\] (e.g. a Runge–Kutta
    /// stage between two sheds): a row shed at step s has the age `time − s·time_step`.
    pub fn segments_at_time(
        &self,
        bound: Option<&BoundLattice>,
        growth: &CoreGrowth,
        r0: f64,
        time: f64,
        time_step: f64,
        out: &mut Segments,
    ) {
        self.lattice_segments_aged(
            bound,
            Some((growth, r0, time, time_step)),
            0..usize::MAX,
            out,
        );
    }

    /// As [`Wake::segments_at_time`], but only the segments of the row groups `groups`: group k
    /// holds the spanwise edge on row k and the streamwise edges from row k − 1 to row k (group
    /// `rows()` is the bound vortex and the edges from the newest row to it). The groups are
    /// pushed in this order by every lattice builder, so the groups 0..R and R.. of one lattice
    /// together are exactly its segments, with the same strengths and cores.
    #[allow(clippy::too_many_arguments)]
    pub fn segments_at_time_in(
        &self,
        bound: Option<&BoundLattice>,
        growth: &CoreGrowth,
        r0: f64,
        time: f64,
        time_step: f64,
        groups: std::ops::Range<usize>,
        out: &mut Segments,
    ) {
        self.lattice_segments_aged(bound, Some((growth, r0, time, time_step)), groups, out);
    }

    fn lattice_segments(
        &self,
        bound: Option<&BoundLattice>,
        growth: Option<(&CoreGrowth, f64, usize, f64)>,
        out: &mut Segments,
    ) {
        let aged = growth.map(|(g, r0, step, dt)| (g, r0, step as f64 * dt, dt));
        self.lattice_segments_aged(bound, aged, 0..usize::MAX, out);
    }

    /// The merged segments of the row groups `groups` (see [`Wake::segments_at_time_in`]); with
    /// `growth = (law, r0, time, Δt)` each gets its core radius.
    fn lattice_segments_aged(
        &self,
        bound: Option<&BoundLattice>,
        growth: Option<(&CoreGrowth, f64, f64, f64)>,
        groups: std::ops::Range<usize>,
        out: &mut Segments,
    ) {
        out.clear();
        let n = self.columns - 1;
        let rows = self.rows();
        // Rows of the combined lattice: wake rows 0..rows, then the quarter chord.
        let total_rows = rows + usize::from(bound.is_some());
        let row_points = |k: usize| -> &[V3] {
            if k < rows {
                self.row(k)
            } else {
                bound.map(|b| b.quarter_chord).unwrap_or(&[])
            }
        };
        // G_k for strip k (between rows k−1 and k), k = 1..total_rows−1; zero elsewhere.
        let strip_gamma = |k: usize, i: usize| -> f64 {
            if k == 0 || k >= total_rows || i >= n {
                0.0
            } else if k < rows {
                self.ring_gamma(k, i)
            } else {
                bound.map(|b| b.gamma[i]).unwrap_or(0.0)
            }
        };
        // Age [s] of row k of the combined lattice (the quarter chord is new).
        let age = |k: usize| -> f64 {
            match growth {
                Some((_, _, time, dt)) if k < rows => {
                    (time - self.shed_step[k] as f64 * dt).max(0.0)
                }
                _ => 0.0,
            }
        };
        // ℓ/ℓ₀ of a segment whose length at shedding is `l0` (None: no correction).
        let stretch = |a: &V3, b: &V3, l0: Option<f64>| match l0 {
            Some(l0) if l0 > 0.0 => (b - a).norm() / l0,
            _ => f64::NAN,
        };
        let mut push = |a: &V3, b: &V3, g: f64, age: f64, l0: Option<f64>| {
            // Zero circulation, or a zero-length edge inside a rolled-up node: no segment.
            if g != 0.0 && a != b {
                out.push([a.x, a.y, a.z], [b.x, b.y, b.z], g);
                if let Some((law, r0, _, _)) = growth {
                    out.core_radius
                        .push(law.radius_stretched(r0, age, g, stretch(a, b, l0)));
                }
            }
        };
        let cols = self.columns;
        let rolled = self.nodes.len().min(rows);
        // Lengths at shedding, for the strain correction: lattice edges only (a shed link
        // between two nodes, or a filament from a node to a lattice point, is a new segment
        // whose length at shedding is not the edge's).
        let span0 = |k: usize, i: usize| {
            (k < rows && k >= rolled)
                .then(|| self.span_length0.get(k * n + i).copied())
                .flatten()
        };
        let stream0 = |k: usize, j: usize| {
            (k < rows && k != rolled)
                .then(|| self.stream_length0.get(k * cols + j).copied())
                .flatten()
        };
        for k in groups.start..groups.end.min(total_rows) {
            let pts = row_points(k);
            for i in 0..n {
                push(
                    &pts[i],
                    &pts[i + 1],
                    strip_gamma(k + 1, i) - strip_gamma(k, i),
                    age(k),
                    span0(k, i),
                );
            }
            if k >= 1 {
                let back = row_points(k - 1);
                let edge_age = 0.5 * (age(k - 1) + age(k));
                // Consecutive edges between the same two points (columns of the same nodes of
                // two rolled-up rows) merge into one filament: Γ summed, ℓ₀ |Γ|-weighted.
                let mut pending: Option<(usize, f64, f64, f64)> = None; // (j, Γ, Σ|Γ|ℓ₀, Σ|Γ|)
                let flush =
                    |p: Option<(usize, f64, f64, f64)>,
                     push: &mut dyn FnMut(usize, f64, Option<f64>)| {
                        if let Some((j, g, lw, w)) = p {
                            let l0 = stream0(k, j).map(|l| if w > 0.0 { lw / w } else { l });
                            push(j, g, l0);
                        }
                    };
                let mut emit =
                    |j: usize, g: f64, l0: Option<f64>| push(&back[j], &pts[j], g, edge_age, l0);
                for j in 0..=n {
                    let left = if j >= 1 { strip_gamma(k, j - 1) } else { 0.0 };
                    let g = left - strip_gamma(k, j);
                    let l0 = stream0(k, j).unwrap_or(0.0);
                    match pending {
                        Some((pj, pg, lw, w))
                            if k < rolled && back[pj] == back[j] && pts[pj] == pts[j] =>
                        {
                            pending = Some((pj, pg + g, lw + g.abs() * l0, w + g.abs()));
                        }
                        _ => {
                            flush(pending.take(), &mut emit);
                            pending = Some((j, g, g.abs() * l0, g.abs()));
                        }
                    }
                }
                flush(pending.take(), &mut emit);
            }
        }
    }

    /// Distances \[m\] between the points of rows shed at the same step in `self` and
    /// `other` (same number of columns), for rows shed at or after `since_step`:
    /// (shed step, column, distance), oldest first. Rows without a partner are skipped (e.g. a
    /// wake shed every 2 steps against one shed every step: every second row of the finer).
    pub fn matched_row_distances(
        &self,
        other: &Wake,
        since_step: usize,
    ) -> Vec<(usize, usize, f64)> {
        let mut out = vec![];
        if self.columns != other.columns {
            return out;
        }
        for r in self.first_row_shed_at_or_after(since_step)..self.rows() {
            let step = self.shed_step[r];
            let Ok(q) = other.shed_step.binary_search(&step) else {
                continue;
            };
            for (j, (a, b)) in self.row(r).iter().zip(other.row(q)).enumerate() {
                out.push((step, j, (a - b).norm()));
            }
        }
        out
    }

    /// The wake's rings as quads over [`Wake::points`]: strip k (1 ≤ k < rows, oldest first),
    /// element i has the points (row k − 1: i, i + 1; row k: i + 1, i) and the circulation
    /// [`Wake::ring_gamma`]. The one mesh convention of the wake for every output.
    pub fn ring_quads(&self) -> impl Iterator<Item = ([usize; 4], f64)> + '_ {
        let c = self.columns;
        (1..self.rows()).flat_map(move |k| {
            (0..c.saturating_sub(1)).map(move |i| {
                let (a, b) = ((k - 1) * c + i, k * c + i);
                ([a, a + 1, b + 1, b], self.ring_gamma(k, i))
            })
        })
    }

    /// Index of the first row shed at or after `step` (rows are oldest first).
    pub fn first_row_shed_at_or_after(&self, step: usize) -> usize {
        self.shed_step.partition_point(|&s| s < step)
    }

    /// Induced velocity of `segments` at the points of rows `first_row..` [m/s] (row-major).
    /// With `mirror`, the lattice must be mirror-symmetric about y = 0 (column j ↔ n − j): the
    /// sum runs over columns 0..=n/2 and the rest is mirrored (see the module docs).
    pub fn induced_velocity(
        &self,
        segments: &Segments,
        params: &WakeParams,
        first_row: usize,
        mirror: bool,
    ) -> Vec<V3> {
        let first = first_row.min(self.rows()) * self.columns;
        let cols = self.columns;
        // Columns summed per row: all, or the half with the centre column.
        let summed = if mirror { cols / 2 + 1 } else { cols };
        let mut targets = Points::default();
        // A rolled-up row's columns sit on a few nodes: one target per node (`index` maps
        // each summed point to its target).
        let mut index = Vec::with_capacity(self.points.len() - first);
        let mut node_target = Vec::new();
        for (r, row) in (first_row.min(self.rows())..).zip(self.points[first..].chunks_exact(cols))
        {
            match self.nodes.get(r) {
                Some(nodes) => {
                    node_target.clear();
                    node_target.resize(nodes.nodes.len(), usize::MAX);
                    for (p, &o) in row[..summed].iter().zip(&nodes.owner) {
                        if node_target[o] == usize::MAX {
                            node_target[o] = targets.len();
                            targets.push([p.x, p.y, p.z]);
                        }
                        index.push(node_target[o]);
                    }
                }
                None => {
                    for p in &row[..summed] {
                        index.push(targets.len());
                        targets.push([p.x, p.y, p.z]);
                    }
                }
            }
        }
        let mut sums = vec![[0.0; 3]; targets.len()];
        let opts = SumOptions {
            core: params.core,
            summation: params.summation,
            precision: params.precision,
        };
        induced_velocity_with(segments, &targets, &opts, &mut sums);
        let out: Vec<[f64; 3]> = index.iter().map(|&t| sums[t]).collect();
        if !mirror {
            return out.into_iter().map(|u| V3::new(u[0], u[1], u[2])).collect();
        }
        let mut u = Vec::with_capacity(self.points.len() - first);
        for half in out.chunks_exact(summed) {
            for j in 0..cols {
                let (v, sign) = if j < summed {
                    (half[j], 1.0)
                } else {
                    (half[cols - 1 - j], -1.0)
                };
                let vy = if 2 * j + 1 == cols { 0.0 } else { sign * v[1] };
                u.push(V3::new(v[0], vy, v[2]));
            }
        }
        u
    }

    /// Moves the points of rows `first_row..` by one explicit Runge–Kutta step of length `dt`
    /// \[s\] with the tableau of `method` (see [`WakeIntegrator::tableau`]); older rows stay.
    ///
    /// `velocity(wake, c)` returns the induced velocity at the moving points (row-major, rows
    /// `first_row..`) of `wake` as it stands at the stage time t0 + c·dt: the moving points are
    /// at their stage positions, and the caller supplies the wing's lattice at that time. `k1`,
    /// if given, is the stage-1 velocity (at t0, the current positions), e.g. reused from a
    /// snapshot. `previous_velocity` is set to the stage-1 velocity.
    pub fn step_runge_kutta<E>(
        &mut self,
        method: WakeIntegrator,
        dt: f64,
        first_row: usize,
        k1: Option<Vec<V3>>,
        mut velocity: impl FnMut(&Wake, f64) -> Result<Vec<V3>, E>,
    ) -> Result<(), E> {
        let Some((c, a, b)) = method.tableau() else {
            let u = match k1 {
                Some(u) => u,
                None => velocity(self, 0.0)?,
            };
            self.advance(&u, dt, first_row);
            return Ok(());
        };
        let start = first_row.min(self.rows()) * self.columns;
        let x0: Vec<V3> = self.points[start..].to_vec();
        let mut stages: Vec<Vec<V3>> = Vec::with_capacity(c.len());
        for (i, &ci) in c.iter().enumerate() {
            let k = match (i, &k1) {
                (0, Some(u)) => u.clone(),
                _ => {
                    for (m, x) in x0.iter().enumerate() {
                        let mut p = *x;
                        for (j, &aij) in a[i].iter().enumerate() {
                            if aij != 0.0 {
                                p += stages[j][m] * (aij * dt);
                            }
                        }
                        self.points[start + m] = p;
                    }
                    velocity(self, ci)?
                }
            };
            debug_assert_eq!(k.len(), x0.len());
            stages.push(k);
        }
        for (m, x) in x0.iter().enumerate() {
            let mut p = *x;
            for (j, &bj) in b.iter().enumerate() {
                p += stages[j][m] * (bj * dt);
            }
            self.points[start + m] = p;
            self.previous_velocity[start + m] = Some(stages[0][m]);
        }
        Ok(())
    }

    /// Moves the points of rows `first_row..` by one Adams–Bashforth step with velocities `u`
    /// (one per moving point, row-major); older rows are frozen.
    pub fn advance(&mut self, u: &[V3], dt: f64, first_row: usize) {
        let start = first_row.min(self.rows()) * self.columns;
        debug_assert_eq!(u.len(), self.points.len() - start);
        for (k, un) in u.iter().enumerate() {
            let idx = start + k;
            let step = match self.previous_velocity[idx] {
                Some(prev) => un * 1.5 - prev * 0.5,
                None => *un,
            };
            self.points[idx] += step * dt;
            self.previous_velocity[idx] = Some(*un);
        }
    }
}

/// The wake structure W (DESIGN.md §6, §9): the rows shed during the last full cycle, oldest
/// first (row = shedding step within the cycle, column = span station), positions relative to
/// the body origin at the end of the run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WakeStructure {
    /// Number of rows.
    pub rows: usize,
    /// Points per row (n + 1).
    pub columns: usize,
    /// Positions relative to the body origin \[m\], row-major.
    pub points: Vec<V3>,
    /// Circulation of the ring behind each point (towards older rows) [m²/s], row-major;
    /// None for the last column (no ring) and for the oldest row of the whole wake.
    pub gamma: Vec<Option<f64>>,
}

impl WakeStructure {
    /// Extracts W from the wake at the end of a run: the rows shed during the last
    /// `steps_per_cycle` steps (one cycle; every row with a wake time step of one step).
    pub fn from_wake(wake: &Wake, body_position: &V3, steps_per_cycle: usize) -> Self {
        let total = wake.rows();
        let last = wake.shed_step.last().copied().unwrap_or(0);
        let first = wake
            .shed_step
            .partition_point(|&s| s + steps_per_cycle <= last)
            .min(total);
        let rows = total - first;
        let n = wake.columns.saturating_sub(1);
        let mut points = Vec::with_capacity(rows * wake.columns);
        let mut gamma = Vec::with_capacity(rows * wake.columns);
        for r in first..total {
            for j in 0..wake.columns {
                points.push(wake.row(r)[j] - body_position);
                gamma.push(if j < n && r > 0 {
                    Some(wake.row_circulation(r)[j])
                } else {
                    None
                });
            }
        }
        Self {
            rows,
            columns: wake.columns,
            points,
            gamma,
        }
    }
}
