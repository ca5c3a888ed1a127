//! The case file's sections as plain serde structs (`deny_unknown_fields`): what the file may
//! say, before any range check. Validation lives in the sibling modules.

use serde::Deserialize;

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawFlight {
    pub speed: Option<f64>,
    pub density: Option<f64>,
    pub body_pitch_deg: Option<f64>,
    pub heave_amplitude: Option<f64>,
    /// Body dynamics: "constrained" (default) or "free" (see [`super::validate_body`]).
    pub dynamics: Option<RawDynamics>,
    pub roll_deg: Option<f64>,
    pub yaw_deg: Option<f64>,
    pub climb_rate: Option<f64>,
    pub rates_deg_s: Option<Vec<f64>>,
    pub gravity: Option<f64>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawMorphing {
    OneAxis,
    ThreeAxes,
    KineticSculpture,
    Rigid,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawSeries {
    pub mean: Option<f64>,
    pub cos: Option<Vec<f64>>,
    pub sin: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawShape {
    pub humerus: Option<RawSeries>,
    pub radius: Option<RawSeries>,
    pub sweep: Option<RawSeries>,
    pub pitch: Option<RawSeries>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawGait {
    pub frequency: Option<f64>,
    pub morphing: Option<RawMorphing>,
    pub phase_offset_deg: Option<f64>,
    pub shape: Option<RawShape>,
    /// Kinetic Sculpture link-length scale factors (1 = published lengths).
    pub linkage_scale: Option<f64>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawPlanform {
    Armwing,
    Rectangular,
    Elliptic,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawWing {
    pub planform: Option<RawPlanform>,
    pub span: Option<f64>,
    pub mean_chord: Option<f64>,
    pub proximal_span: Option<f64>,
    pub proximal_chord: Option<f64>,
    pub distal_sweep_deg: Option<f64>,
    /// Feathering axis: fraction of the root chord behind the root leading edge.
    pub pitch_axis: Option<f64>,
    /// Profile drag coefficient C_d0.
    pub profile_drag: Option<f64>,
    /// Shoulder geometry: "aerobat" (default for the linkage presets) or "straight" (default
    /// for "rigid").
    pub mount: Option<RawMount>,
    /// Gap between the shoulders of a straight mount \[m\] (default 0: the centre line).
    pub body_gap: Option<f64>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawMount {
    Aerobat,
    Straight,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawSolver {
    pub elements: Option<i64>,
    pub steps_per_cycle: Option<i64>,
    pub cycles: Option<i64>,
    pub duration: Option<f64>,
    pub time_step: Option<f64>,
    pub added_mass: Option<bool>,
    /// Spanwise spacing of the blade elements: "cosine" (default) or "uniform".
    pub spanwise_spacing: Option<RawSpacing>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawSpacing {
    Cosine,
    Uniform,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawAeroModel {
    Ullt,
    Uvlm,
}

/// `[aero]`: the aerodynamic model.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawAero {
    /// "ullt" (default) or "uvlm".
    pub model: Option<RawAeroModel>,
    /// Chordwise panels of the UVLM (default 4).
    pub chordwise_panels: Option<i64>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawWakeMode {
    Free,
    Prescribed,
    Off,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawCoreModel {
    LambOseen,
    Vatistas,
    Scully,
    None,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawPrecision {
    F64,
    F32,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawSymmetry {
    Auto,
    Off,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawAgeAction {
    Freeze,
    Drop,
    /// Every row stays free (no age limit).
    None,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawWake {
    pub mode: Option<RawWakeMode>,
    pub core_model: Option<RawCoreModel>,
    pub core_radius: Option<f64>,
    /// Rows older than this many gait cycles are frozen or dropped.
    pub max_age_cycles: Option<f64>,
    pub age_action: Option<RawAgeAction>,
    /// Relative accuracy of the treecode summation.
    pub tree_tolerance: Option<f64>,
    /// Biot–Savart summation: "auto" (default), "direct" or "tree".
    pub summation: Option<RawSummation>,
    /// Mirror symmetry of the free wake: "auto" (default, used when both wings have the same
    /// gait) or "off".
    pub symmetry: Option<RawSymmetry>,
    /// Wake time step in aero steps: a row is shed (and the wake advanced) every k steps.
    pub shed_every_steps: Option<i64>,
    /// Arithmetic of the free wake's direct sums: "f32" or "f64" (default: the core's
    /// `WakeParams::default()`, as for every key of this section).
    pub precision: Option<RawPrecision>,
    /// Core growth law: "bhagwat-leishman" (default), "constant" or "none".
    pub core_growth: Option<RawCoreGrowth>,
    /// a₁ of the Bhagwat–Leishman law δ = 1 + a₁|Γ|/ν.
    pub core_growth_a1: Option<f64>,
    /// Eddy-viscosity coefficient δ of the constant law σ² = σ0² + 4δν·age (0 = no growth);
    /// alone (without `core_growth`) it selects the constant law, as in earlier case files.
    pub core_growth_delta: Option<f64>,
    /// Strain correction of the core growth (σ² ∝ ℓ₀/ℓ).
    pub strain_correction: Option<bool>,
    /// Roll-up of the near wake into vortex filaments (default true for a free wake).
    pub rollup: Option<bool>,
    /// Age τ_c of the roll-up in gait cycles.
    pub rollup_age_cycles: Option<f64>,
    /// Kinematic viscosity ν of the core growth [m²/s].
    pub kinematic_viscosity: Option<f64>,
    /// Time integrator of a free wake: "runge-kutta4", "runge-kutta3" or "adams-bashforth2".
    pub integrator: Option<RawIntegrator>,
    /// Circulation of a wake ring: "mid-interval" or "at-shedding".
    pub ring_circulation: Option<RawRingCirculation>,
    /// How Runge–Kutta wake steps sum the old rows: "extrapolated" or "every-stage".
    pub far_wake: Option<RawFarWake>,
    /// Bound on Ω·Δt_w of the rows "extrapolated" sums once per step (0 < value ≤ 0.5).
    pub far_wake_omega_dt: Option<f64>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawCoreGrowth {
    BhagwatLeishman,
    Constant,
    None,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawFarWake {
    Extrapolated,
    EveryStage,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawRingCirculation {
    MidInterval,
    AtShedding,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawIntegrator {
    AdamsBashforth2,
    RungeKutta3,
    RungeKutta4,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawSummation {
    Auto,
    Direct,
    Tree,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    pub figures: Option<bool>,
    pub vtk: Option<bool>,
    /// Save a VTK snapshot every this many steps.
    pub vtk_every: Option<i64>,
}

/// One case's sections (after merging `[[case]]` overrides).
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawCase {
    pub name: Option<String>,
    pub flight: Option<RawFlight>,
    pub gait: Option<RawGait>,
    pub wing: Option<RawWing>,
    pub solver: Option<RawSolver>,
    pub aero: Option<RawAero>,
    pub wake: Option<RawWake>,
    pub output: Option<RawOutput>,
    pub body: Option<RawBody>,
    pub primer: Option<RawPrimer>,
    pub governor: Option<RawGovernor>,
    pub design: Option<toml::Table>,
    /// `[[case]]` entries (top level only; the strict first pass parses the whole file into
    /// this one struct so errors keep their line numbers).
    pub case: Option<Vec<RawCase>>,
}

/// `flight.dynamics`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawDynamics {
    Constrained,
    Free,
}

/// `[body]`: mass properties (DESIGN.md §8; defaults [`wakegait_core::dynamics::MassProperties::aerobat`]).
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawBody {
    pub mass: Option<f64>,
    pub com: Option<Vec<f64>>,
    pub inertia: Option<Vec<f64>>,
    pub proximal_mass: Option<f64>,
    pub proximal_com: Option<Vec<f64>>,
    pub proximal_inertia: Option<Vec<f64>>,
    pub distal_mass: Option<f64>,
    pub distal_com: Option<Vec<f64>>,
    pub distal_inertia: Option<Vec<f64>>,
}

/// `[primer]`: initial primer and its bounds.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawPrimer {
    pub frequency: Option<f64>,
    pub amplitude_scale: Option<f64>,
    pub sweep_offset_deg: Option<f64>,
    pub frequency_bounds: Option<Vec<f64>>,
    pub amplitude_scale_bounds: Option<Vec<f64>>,
    pub sweep_offset_bounds_deg: Option<Vec<f64>>,
}

/// `[governor]`: the reference governor's constraints.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawGovernor {
    pub enabled: Option<bool>,
    pub pitch_band_deg: Option<Vec<f64>>,
    pub sink_rate_band: Option<Vec<f64>>,
    pub horizon_cycles: Option<i64>,
    pub tightening: Option<f64>,
}
