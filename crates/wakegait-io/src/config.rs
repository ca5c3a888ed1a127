//! Case files (TOML, DESIGN.md §11): raw serde structs, `[[case]]` overrides and the one
//! validation step that turns raw input into checked [`Case`]s.
//!
//! Every key is optional; unknown keys are errors. A file is one case, or has `[[case]]`
//! entries (each with a `name`) whose sections override the top-level ones key by key.
//! Degrees only here (`*_deg`); everything handed to the core is SI.
//! Validation errors name the key path (`case[2] "robot" wing.proximal_chord`), the value and
//! the allowed range; the CLI turns every [`ConfigError`] into exit code 2.

use serde::Deserialize;
use thiserror::Error;
use wakegait_core::ParamError;
use wakegait_core::aero::AeroParams;
use wakegait_core::biot_savart::CoreModel;
use wakegait_core::dynamics::{
    FlightDynamics, FreeFlightParams, MassProperties, Primer, STANDARD_GRAVITY, SegmentMass,
    attitude_from_euler,
};
use wakegait_core::geometry::{BladeElements, Mount, PitchAxis, Planform, Wing, WingParams};
use wakegait_core::kinematics::{
    BodyParams, FourierSeries, GaitParams, Morphing, ShapeFunctions, presets,
};
use wakegait_core::kinematics::{BodyState, V3};
use wakegait_core::linkage::LinkageParams;
use wakegait_core::simulation::{CaseParams, SolverParams};
use wakegait_core::treecode::{AUTO_MIN_INTERACTIONS, Summation, TreecodeParams};
use wakegait_core::wake::{
    AgeLimit, CoreGrowth, DEFAULT_FREEZE_AFTER_CYCLES, Precision, RingCirculation, Symmetry,
    WakeIntegrator, WakeMode, WakeParams, default_shed_interval,
};

/// The built-in default case file: the paper comparison of DESIGN.md §12.
pub const DEFAULT_CASE_TOML: &str = include_str!("default_case.toml");

/// A configuration problem: exit code 2, nothing written.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("cannot read case file {path}: {message}")]
    Read { path: String, message: String },
    #[error("invalid case file: {0}")]
    Parse(String),
    #[error("{context}{field} = {value}: allowed {allowed}")]
    Invalid {
        context: String,
        field: String,
        value: String,
        allowed: String,
    },
}

impl ConfigError {
    fn invalid(
        ctx: &str,
        field: &str,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        ConfigError::Invalid {
            context: ctx.to_string(),
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
    fn from_param(ctx: &str, e: ParamError) -> Self {
        Self::invalid(ctx, &e.parameter, e.value, e.allowed)
    }
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawFlight {
    pub speed: Option<f64>,
    pub density: Option<f64>,
    pub body_pitch_deg: Option<f64>,
    pub heave_amplitude: Option<f64>,
    /// Body dynamics: "constrained" (default) or "free" (see [`validate_body`]).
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
    /// Arithmetic of the free wake's direct sums: "f64" (default) or "f32".
    pub precision: Option<RawPrecision>,
    /// Eddy-viscosity coefficient δ of the core growth σ² = σ0² + 4δν·age (default 100; 0 = no
    /// growth).
    pub core_growth_delta: Option<f64>,
    /// Kinematic viscosity ν of the core growth [m²/s] (default 1.5e-5, air).
    pub kinematic_viscosity: Option<f64>,
    /// Time integrator of a free wake: "runge-kutta4" (default), "runge-kutta3" or
    /// "adams-bashforth2".
    pub integrator: Option<RawIntegrator>,
    /// Circulation of a wake ring: "mid-interval" (default) or "at-shedding".
    pub ring_circulation: Option<RawRingCirculation>,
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

/// Output options of a case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputOptions {
    pub figures: bool,
    pub vtk: bool,
    /// VTK snapshot interval \[steps\].
    pub vtk_every: usize,
}

/// A checked case, ready to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub name: String,
    pub params: CaseParams,
    /// Output steps per gait cycle.
    pub steps_per_cycle: usize,
    pub output: OutputOptions,
    /// The case's `[design]` table, checked by the design module when used.
    pub design: Option<toml::Table>,
    /// Morphing preset name as written in the file.
    pub morphing_name: String,
    /// Body model, dynamics mode, primer and governor (`[body]`, `[primer]`, `[governor]`).
    pub flight_model: FlightModel,
}

impl Case {
    /// Number of gait cycles simulated (may be fractional with `duration`).
    pub fn cycles(&self) -> f64 {
        self.params.solver.steps as f64 / self.steps_per_cycle as f64
    }
}

/// Parses and validates a case file's text.
pub fn parse_cases(text: &str) -> Result<Vec<Case>, ConfigError> {
    // Strict pass: unknown keys and wrong types with line numbers.
    let table: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
    let _: RawCase = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
    let mut top = table.clone();
    let entries = top.remove("case");
    let mut raws = Vec::new();
    match entries {
        None => {
            let raw: RawCase = toml::Value::Table(top)
                .try_into()
                .map_err(|e: toml::de::Error| ConfigError::Parse(e.to_string()))?;
            raws.push((String::new(), raw));
        }
        Some(toml::Value::Array(items)) => {
            if items.is_empty() {
                return Err(ConfigError::invalid(
                    "",
                    "case",
                    "[]",
                    "at least one [[case]] entry",
                ));
            }
            for (k, item) in items.into_iter().enumerate() {
                let toml::Value::Table(t) = item else {
                    return Err(ConfigError::invalid(
                        "",
                        &format!("case[{k}]"),
                        "a non-table",
                        "a [[case]] table",
                    ));
                };
                let mut merged = top.clone();
                replace_time_specification(&mut merged, &t);
                deep_merge(&mut merged, t);
                let raw: RawCase = toml::Value::Table(merged)
                    .try_into()
                    .map_err(|e: toml::de::Error| ConfigError::Parse(format!("case[{k}]: {e}")))?;
                let label = format!("case[{k}] \"{}\" ", raw.name.clone().unwrap_or_default());
                if raw.case.is_some() {
                    return Err(ConfigError::invalid(
                        &label,
                        "case",
                        "(nested)",
                        "[[case]] entries only at the top level",
                    ));
                }
                if raw.name.as_deref().is_none_or(str::is_empty) {
                    return Err(ConfigError::invalid(
                        &format!("case[{k}] "),
                        "name",
                        "(missing)",
                        "a non-empty case name",
                    ));
                }
                raws.push((label, raw));
            }
        }
        Some(_) => {
            return Err(ConfigError::invalid(
                "",
                "case",
                "a non-array",
                "[[case]] tables",
            ));
        }
    }
    let cases = raws
        .iter()
        .map(|(ctx, raw)| validate(ctx, raw))
        .collect::<Result<Vec<_>, _>>()?;
    for (i, a) in cases.iter().enumerate() {
        if cases[..i].iter().any(|b| b.name == a.name) {
            return Err(ConfigError::invalid(
                "",
                "name",
                &a.name,
                "unique case names",
            ));
        }
    }
    Ok(cases)
}

/// Reads and validates a case file.
pub fn load_cases(path: &std::path::Path) -> Result<Vec<Case>, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    parse_cases(&text)
}

/// The two ways of giving the time grid replace each other: a `[[case]]` that sets
/// `solver.duration`/`solver.time_step` drops the inherited `steps_per_cycle`/`cycles`, and
/// the other way round, so an override never combines the two.
fn replace_time_specification(base: &mut toml::Table, over: &toml::Table) {
    let Some(toml::Value::Table(o)) = over.get("solver") else {
        return;
    };
    let Some(toml::Value::Table(b)) = base.get_mut("solver") else {
        return;
    };
    let by_duration = o.contains_key("duration") || o.contains_key("time_step");
    let by_cycles = o.contains_key("steps_per_cycle") || o.contains_key("cycles");
    if by_duration && !by_cycles {
        b.remove("steps_per_cycle");
        b.remove("cycles");
    } else if by_cycles && !by_duration {
        b.remove("duration");
        b.remove("time_step");
    }
}

fn deep_merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => deep_merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

fn check_range(
    ctx: &str,
    field: &str,
    v: f64,
    lo: f64,
    hi: f64,
    open_lo: bool,
) -> Result<f64, ConfigError> {
    let ok = v.is_finite() && v <= hi && if open_lo { v > lo } else { v >= lo };
    if ok {
        Ok(v)
    } else {
        let op = if open_lo { "<" } else { "<=" };
        Err(ConfigError::invalid(
            ctx,
            field,
            v,
            format!("{lo} {op} {field} <= {hi}"),
        ))
    }
}

fn check_int(ctx: &str, field: &str, v: i64, lo: i64, hi: i64) -> Result<usize, ConfigError> {
    if v >= lo && v <= hi {
        Ok(v as usize)
    } else {
        Err(ConfigError::invalid(
            ctx,
            field,
            v,
            format!("an integer {lo} <= {field} <= {hi}"),
        ))
    }
}

/// Converts a degree series override (radians). An override replaces the preset's whole series
/// of that variable: keys it does not name are zero (no mean, no cos or sin terms), never the
/// preset's.
fn series(
    ctx: &str,
    field: &str,
    raw: Option<&RawSeries>,
    preset: FourierSeries,
) -> Result<FourierSeries, ConfigError> {
    let Some(raw) = raw else { return Ok(preset) };
    let conv = |name: &str, v: &[f64]| -> Result<Vec<f64>, ConfigError> {
        if v.len() > 20 {
            return Err(ConfigError::invalid(
                ctx,
                &format!("{field}.{name}"),
                format!("{} coefficients", v.len()),
                "at most 20 harmonics",
            ));
        }
        v.iter()
            .enumerate()
            .map(|(m, x)| {
                check_range(
                    ctx,
                    &format!("{field}.{name}[{m}]"),
                    *x,
                    -360.0,
                    360.0,
                    false,
                )
                .map(f64::to_radians)
            })
            .collect()
    };
    let mean = match raw.mean {
        Some(m) => {
            check_range(ctx, &format!("{field}.mean"), m, -180.0, 180.0, false)?.to_radians()
        }
        None => 0.0,
    };
    let cos = match &raw.cos {
        Some(c) => conv("cos", c)?,
        None => vec![],
    };
    let sin = match &raw.sin {
        Some(s) => conv("sin", s)?,
        None => vec![],
    };
    Ok(FourierSeries { mean, cos, sin })
}

/// Largest `flight.density` [kg/m³]: liquids too (water 998, water-tunnel experiments; glycerol
/// mixtures up to ≈ 1260), with margin. (0 is allowed: vacuum, for free-flight checks.)
pub const MAX_DENSITY: f64 = 2000.0;

/// Largest `wing.profile_drag` C_d0 (a flat plate broadside is ≈ 2).
pub const MAX_PROFILE_DRAG: f64 = 2.0;

/// `wing.pitch_axis` (fraction of the root chord, 0 ≤ f ≤ 1; unset = the flat-segment axis
/// x = 0: the leading-edge spar of the rectangular wing and the armwing, the quarter chord of
/// the elliptic wing) and `wing.profile_drag` (C_d0, 0 ≤ C_d0 ≤ 2, default 0).
fn validate_wing_aero(ctx: &str, wr: &RawWing) -> Result<(PitchAxis, f64), ConfigError> {
    let pitch_axis = match wr.pitch_axis {
        None => PitchAxis::SegmentAxis,
        Some(f) => {
            PitchAxis::ChordFraction(check_range(ctx, "wing.pitch_axis", f, 0.0, 1.0, false)?)
        }
    };
    let profile_drag = check_range(
        ctx,
        "wing.profile_drag",
        wr.profile_drag.unwrap_or(0.0),
        0.0,
        MAX_PROFILE_DRAG,
        false,
    )?;
    Ok((pitch_axis, profile_drag))
}

/// `wing.mount` and `wing.body_gap`: Aerobat's shoulders for the presets built on its linkage,
/// the centre line for `rigid` (DESIGN.md §3, §4).
fn validate_mount(
    ctx: &str,
    wr: &RawWing,
    kind: RawMorphing,
    span: f64,
) -> Result<Mount, ConfigError> {
    let default = if kind == RawMorphing::Rigid {
        RawMount::Straight
    } else {
        RawMount::Aerobat
    };
    Ok(match wr.mount.unwrap_or(default) {
        RawMount::Aerobat => {
            if wr.body_gap.is_some() {
                return Err(ConfigError::invalid(
                    ctx,
                    "wing.body_gap",
                    "(set)",
                    "only with wing.mount = \"straight\" (Aerobat's gap follows from its shoulders)",
                ));
            }
            Mount::Aerobat
        }
        RawMount::Straight => Mount::Straight {
            body_gap: check_range(
                ctx,
                "wing.body_gap",
                wr.body_gap.unwrap_or(0.0),
                0.0,
                0.5 * span,
                false,
            )?,
        },
    })
}

fn validate(ctx: &str, raw: &RawCase) -> Result<Case, ConfigError> {
    let name = raw.name.clone().unwrap_or_else(|| "case".to_string());
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        || name.starts_with('.')
    {
        return Err(ConfigError::invalid(
            ctx,
            "name",
            format!("{name:?}"),
            "letters, digits, '-', '_' and '.' (it names the output folder)",
        ));
    }
    let fl = raw.flight.clone().unwrap_or_default();
    let speed = check_range(
        ctx,
        "flight.speed",
        fl.speed.unwrap_or(1.0),
        0.0,
        100.0,
        true,
    )?;
    let density = check_range(
        ctx,
        "flight.density",
        fl.density.unwrap_or(1.225),
        0.0,
        MAX_DENSITY,
        false,
    )?;
    let pitch = check_range(
        ctx,
        "flight.body_pitch_deg",
        fl.body_pitch_deg.unwrap_or(0.0),
        -90.0,
        90.0,
        false,
    )?
    .to_radians();

    let wr = raw.wing.clone().unwrap_or_default();
    let span = check_range(ctx, "wing.span", wr.span.unwrap_or(0.34), 0.0, 1e5, true)?;
    let heave = check_range(
        ctx,
        "flight.heave_amplitude",
        fl.heave_amplitude.unwrap_or(0.0),
        0.0,
        10.0 * span,
        false,
    )?;
    let mean_chord = check_range(
        ctx,
        "wing.mean_chord",
        wr.mean_chord.unwrap_or(0.15),
        0.0,
        span,
        true,
    )?;
    let proximal_span = wr.proximal_span.unwrap_or(0.05_f64.min(0.25 * span));
    let planform_kind = wr.planform.unwrap_or(RawPlanform::Armwing);
    if planform_kind != RawPlanform::Armwing {
        for (key, present) in [
            ("wing.proximal_chord", wr.proximal_chord.is_some()),
            ("wing.distal_sweep_deg", wr.distal_sweep_deg.is_some()),
        ] {
            if present {
                return Err(ConfigError::invalid(
                    ctx,
                    key,
                    "(set)",
                    "only with wing.planform = \"armwing\"",
                ));
            }
        }
    }
    let planform = match planform_kind {
        RawPlanform::Rectangular => Planform::Rectangular,
        RawPlanform::Elliptic => Planform::Elliptic,
        RawPlanform::Armwing => Planform::Armwing {
            proximal_chord: wr.proximal_chord.unwrap_or(mean_chord),
            distal_sweep: check_range(
                ctx,
                "wing.distal_sweep_deg",
                wr.distal_sweep_deg.unwrap_or(0.0),
                -89.0,
                89.0,
                false,
            )?
            .to_radians(),
        },
    };
    let kind = raw
        .gait
        .as_ref()
        .and_then(|g| g.morphing)
        .unwrap_or(RawMorphing::ThreeAxes);
    let mount = validate_mount(ctx, &wr, kind, span)?;
    let (pitch_axis, profile_drag) = validate_wing_aero(ctx, &wr)?;
    let wing = WingParams {
        span,
        mean_chord,
        proximal_span,
        planform,
        mount,
        pitch_axis,
    };
    let checked_wing = Wing::new(wing).map_err(|e| ConfigError::from_param(ctx, e))?;

    let gr = raw.gait.clone().unwrap_or_default();
    let frequency = check_range(
        ctx,
        "gait.frequency",
        gr.frequency.unwrap_or(2.0),
        0.0,
        1000.0,
        true,
    )?;
    let phase_offset = check_range(
        ctx,
        "gait.phase_offset_deg",
        gr.phase_offset_deg.unwrap_or(0.0),
        -360.0,
        360.0,
        false,
    )?
    .to_radians();
    let shape = gr.shape.clone().unwrap_or_default();
    let forbid = |key: &str, present: bool, why: &str| -> Result<(), ConfigError> {
        if present {
            Err(ConfigError::invalid(ctx, key, "(set)", why.to_string()))
        } else {
            Ok(())
        }
    };
    if kind != RawMorphing::KineticSculpture {
        forbid(
            "gait.linkage_scale",
            gr.linkage_scale.is_some(),
            "only with gait.morphing = \"kinetic-sculpture\"",
        )?;
    }
    let morphing_name = match kind {
        RawMorphing::OneAxis => "one-axis",
        RawMorphing::ThreeAxes => "three-axes",
        RawMorphing::KineticSculpture => "kinetic-sculpture",
        RawMorphing::Rigid => "rigid",
    }
    .to_string();
    let morphing = match kind {
        RawMorphing::Rigid => {
            forbid(
                "gait.shape.radius",
                shape.radius.is_some(),
                "no radius with morphing = \"rigid\" (it follows the humerus)",
            )?;
            forbid(
                "gait.shape.sweep",
                shape.sweep.is_some(),
                "no sweep with morphing = \"rigid\"",
            )?;
            Morphing::Rigid {
                flap: series(
                    ctx,
                    "gait.shape.humerus",
                    shape.humerus.as_ref(),
                    FourierSeries::constant(0.0),
                )?,
                pitch: series(
                    ctx,
                    "gait.shape.pitch",
                    shape.pitch.as_ref(),
                    FourierSeries::constant(0.0),
                )?,
            }
        }
        RawMorphing::OneAxis => {
            forbid(
                "gait.shape.sweep",
                shape.sweep.is_some(),
                "sweep only with morphing = \"three-axes\"",
            )?;
            forbid(
                "gait.shape.pitch",
                shape.pitch.is_some(),
                "pitch only with morphing = \"three-axes\" or \"rigid\"",
            )?;
            Morphing::OneAxis {
                humerus: series(
                    ctx,
                    "gait.shape.humerus",
                    shape.humerus.as_ref(),
                    presets::humerus(),
                )?,
                radius: series(
                    ctx,
                    "gait.shape.radius",
                    shape.radius.as_ref(),
                    presets::radius(),
                )?,
            }
        }
        RawMorphing::ThreeAxes => Morphing::ThreeAxes(ShapeFunctions {
            humerus: series(
                ctx,
                "gait.shape.humerus",
                shape.humerus.as_ref(),
                presets::humerus(),
            )?,
            radius: series(
                ctx,
                "gait.shape.radius",
                shape.radius.as_ref(),
                presets::radius(),
            )?,
            sweep: series(
                ctx,
                "gait.shape.sweep",
                shape.sweep.as_ref(),
                presets::sweep(),
            )?,
            pitch: series(
                ctx,
                "gait.shape.pitch",
                shape.pitch.as_ref(),
                presets::pitch(),
            )?,
        }),
        RawMorphing::KineticSculpture => {
            forbid(
                "gait.shape",
                gr.shape.is_some(),
                "no Fourier shape with morphing = \"kinetic-sculpture\" (the linkage sets the angles)",
            )?;
            let scale = check_range(
                ctx,
                "gait.linkage_scale",
                gr.linkage_scale.unwrap_or(1.0),
                0.5,
                2.0,
                false,
            )?;
            let link = LinkageParams::default().scaled(scale);
            link.check_closes(360).map_err(|e| {
                ConfigError::invalid(
                    ctx,
                    "gait.linkage_scale",
                    scale,
                    format!("a linkage that closes over the whole cycle ({e})"),
                )
            })?;
            Morphing::KineticSculpture(link)
        }
    };
    let gait = GaitParams::symmetric(frequency, phase_offset, morphing);

    let sr = raw.solver.clone().unwrap_or_default();
    let elements = sr.elements.unwrap_or(40);
    if elements % 2 != 0 || !(4..=400).contains(&elements) {
        return Err(ConfigError::invalid(
            ctx,
            "solver.elements",
            elements,
            "an even integer 4 <= elements <= 400",
        ));
    }
    let elements = elements as usize;
    BladeElements::new(&checked_wing, elements).map_err(|e| ConfigError::from_param(ctx, e))?;
    let period = 1.0 / frequency;
    let (time_step, steps, steps_per_cycle) = match (sr.duration, sr.time_step) {
        (Some(duration), Some(time_step)) => {
            for (k, present) in [
                ("solver.steps_per_cycle", sr.steps_per_cycle.is_some()),
                ("solver.cycles", sr.cycles.is_some()),
            ] {
                forbid(
                    k,
                    present,
                    "not together with solver.duration and solver.time_step",
                )?;
            }
            let duration = check_range(ctx, "solver.duration", duration, 0.0, 1e6, true)?;
            let time_step = check_range(ctx, "solver.time_step", time_step, 0.0, duration, true)?;
            let steps = (duration / time_step).round() as i64;
            let steps = check_int(
                ctx,
                "solver.duration / solver.time_step",
                steps,
                1,
                10_000_000,
            )?;
            let spc = ((period / time_step).round() as usize).max(1);
            (time_step, steps, spc)
        }
        (None, None) => {
            let spc = check_int(
                ctx,
                "solver.steps_per_cycle",
                sr.steps_per_cycle.unwrap_or(100),
                8,
                100_000,
            )?;
            let cycles = check_int(ctx, "solver.cycles", sr.cycles.unwrap_or(3), 1, 1000)?;
            (period / spc as f64, spc * cycles, spc)
        }
        (Some(_), None) => {
            return Err(ConfigError::invalid(
                ctx,
                "solver.time_step",
                "(missing)",
                "set together with solver.duration",
            ));
        }
        (None, Some(_)) => {
            return Err(ConfigError::invalid(
                ctx,
                "solver.duration",
                "(missing)",
                "set together with solver.time_step",
            ));
        }
    };
    let aero = AeroParams {
        density,
        profile_drag,
        added_mass: sr.added_mass.unwrap_or(true),
        min_airspeed: 0.05 * speed,
        ..AeroParams::default()
    };

    let wake = validate_wake(
        ctx,
        &raw.wake.clone().unwrap_or_default(),
        span,
        steps_per_cycle,
    )?;
    let mode = wake.mode;

    let out = raw.output.clone().unwrap_or_default();
    let vtk_every = check_int(
        ctx,
        "output.vtk_every",
        out.vtk_every
            .unwrap_or((steps_per_cycle / 10).max(1) as i64),
        1,
        1_000_000,
    )?;
    let output = OutputOptions {
        figures: out.figures.unwrap_or(true),
        vtk: out.vtk.unwrap_or(true),
        vtk_every,
    };
    let snapshot_steps = if output.vtk && mode != WakeMode::Off {
        (0..=steps).step_by(vtk_every).collect()
    } else {
        vec![]
    };

    let params = CaseParams {
        wing,
        gait,
        body: BodyParams {
            speed,
            pitch,
            heave_amplitude: heave,
        },
        aero,
        solver: SolverParams {
            elements,
            time_step,
            steps,
        },
        wake,
        snapshot_steps,
    };
    let flight_model = validate_body(ctx, raw, &params)?;
    Ok(Case {
        flight_model,
        name,
        params,
        steps_per_cycle,
        output,
        design: raw.design.clone(),
        morphing_name,
    })
}

/// `flight.dynamics`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RawDynamics {
    Constrained,
    Free,
}

/// `[body]`: mass properties (DESIGN.md §8; defaults [`MassProperties::aerobat`]).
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

/// The governor's constraints as configured (the trim supplies its model at run time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GovernorSettings {
    /// Pitch band \[rad\].
    pub pitch_band: (f64, f64),
    /// Sink-rate band [m/s] (sink = −ż).
    pub sink_band: (f64, f64),
    pub horizon_cycles: usize,
    /// Constraint tightening fraction (see `GovernorParams::tightening`).
    pub tightening: f64,
}

/// Body model, dynamics mode, primer and governor of a case.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightModel {
    pub dynamics: FlightDynamics,
    /// Mass properties, initial state (from `[flight]`), gravity and initial primer.
    pub free: FreeFlightParams,
    pub primer_lower: Primer,
    pub primer_upper: Primer,
    /// `[governor] enabled = true`.
    pub governor: Option<GovernorSettings>,
}

fn vec3(
    ctx: &str,
    field: &str,
    v: Option<&Vec<f64>>,
    default: V3,
    lo: f64,
    hi: f64,
) -> Result<V3, ConfigError> {
    let Some(v) = v else { return Ok(default) };
    if v.len() != 3 {
        return Err(ConfigError::invalid(
            ctx,
            field,
            format!("{} values", v.len()),
            "3 values [x, y, z]",
        ));
    }
    for (k, x) in v.iter().enumerate() {
        check_range(ctx, &format!("{field}[{k}]"), *x, lo, hi, false)?;
    }
    Ok(V3::new(v[0], v[1], v[2]))
}

fn band(
    ctx: &str,
    field: &str,
    v: Option<&Vec<f64>>,
    default: (f64, f64),
    lo: f64,
    hi: f64,
) -> Result<(f64, f64), ConfigError> {
    let Some(v) = v else { return Ok(default) };
    if v.len() != 2 || !(v[0] <= v[1]) {
        return Err(ConfigError::invalid(
            ctx,
            field,
            format!("{v:?}"),
            "[lower, upper] with lower <= upper",
        ));
    }
    Ok((
        check_range(ctx, &format!("{field}[0]"), v[0], lo, hi, false)?,
        check_range(ctx, &format!("{field}[1]"), v[1], lo, hi, false)?,
    ))
}

/// Validates `flight.dynamics`, the free-flight initial state keys of `[flight]`, `[body]`,
/// `[primer]` and `[governor]` (DESIGN.md §8).
pub fn validate_body(
    ctx: &str,
    raw: &RawCase,
    params: &CaseParams,
) -> Result<FlightModel, ConfigError> {
    let fl = raw.flight.clone().unwrap_or_default();
    let dynamics = match fl.dynamics.unwrap_or(RawDynamics::Constrained) {
        RawDynamics::Constrained => FlightDynamics::Constrained,
        RawDynamics::Free => FlightDynamics::Free,
    };
    if dynamics == FlightDynamics::Free && params.body.heave_amplitude != 0.0 {
        return Err(ConfigError::invalid(
            ctx,
            "flight.heave_amplitude",
            params.body.heave_amplitude,
            "0 with flight.dynamics = \"free\" (heave is prescribed motion)",
        ));
    }
    let b = raw.body.clone().unwrap_or_default();
    let w = &params.wing;
    let d = MassProperties::aerobat(w.proximal_span, 0.5 * w.span - w.proximal_span);
    let big = 1e3;
    let mass = MassProperties {
        body_mass: check_range(
            ctx,
            "body.mass",
            b.mass.unwrap_or(d.body_mass),
            0.0,
            big,
            true,
        )?,
        body_com: vec3(ctx, "body.com", b.com.as_ref(), d.body_com, -big, big)?,
        body_inertia: vec3(
            ctx,
            "body.inertia",
            b.inertia.as_ref(),
            d.body_inertia,
            0.0,
            big,
        )?,
        proximal: SegmentMass {
            mass: check_range(
                ctx,
                "body.proximal_mass",
                b.proximal_mass.unwrap_or(d.proximal.mass),
                0.0,
                big,
                false,
            )?,
            com: vec3(
                ctx,
                "body.proximal_com",
                b.proximal_com.as_ref(),
                d.proximal.com,
                -big,
                big,
            )?,
            inertia: vec3(
                ctx,
                "body.proximal_inertia",
                b.proximal_inertia.as_ref(),
                d.proximal.inertia,
                0.0,
                big,
            )?,
        },
        distal: SegmentMass {
            mass: check_range(
                ctx,
                "body.distal_mass",
                b.distal_mass.unwrap_or(d.distal.mass),
                0.0,
                big,
                false,
            )?,
            com: vec3(
                ctx,
                "body.distal_com",
                b.distal_com.as_ref(),
                d.distal.com,
                -big,
                big,
            )?,
            inertia: vec3(
                ctx,
                "body.distal_inertia",
                b.distal_inertia.as_ref(),
                d.distal.inertia,
                0.0,
                big,
            )?,
        },
    };
    let deg = std::f64::consts::PI / 180.0;
    let roll = check_range(
        ctx,
        "flight.roll_deg",
        fl.roll_deg.unwrap_or(0.0),
        -180.0,
        180.0,
        false,
    )? * deg;
    let yaw = check_range(
        ctx,
        "flight.yaw_deg",
        fl.yaw_deg.unwrap_or(0.0),
        -180.0,
        180.0,
        false,
    )? * deg;
    let climb = check_range(
        ctx,
        "flight.climb_rate",
        fl.climb_rate.unwrap_or(0.0),
        -100.0,
        100.0,
        false,
    )?;
    let rates = vec3(
        ctx,
        "flight.rates_deg_s",
        fl.rates_deg_s.as_ref(),
        V3::zeros(),
        -1e5,
        1e5,
    )? * deg;
    let gravity = check_range(
        ctx,
        "flight.gravity",
        fl.gravity.unwrap_or(STANDARD_GRAVITY),
        0.0,
        100.0,
        false,
    )?;
    let attitude = attitude_from_euler(roll, params.body.pitch, yaw);
    let initial = BodyState {
        position: V3::zeros(),
        attitude,
        velocity: V3::new(params.body.speed, 0.0, climb),
        angular_velocity: rates,
    };

    let pr = raw.primer.clone().unwrap_or_default();
    let f0 = params.gait.frequency;
    let sweep_ok = matches!(params.gait.left, Morphing::ThreeAxes(_));
    let linkage = matches!(params.gait.left, Morphing::KineticSculpture(_));
    let fb = band(
        ctx,
        "primer.frequency_bounds",
        pr.frequency_bounds.as_ref(),
        (0.5 * f0, 1.5 * f0),
        1e-6,
        1000.0,
    )?;
    let kb = band(
        ctx,
        "primer.amplitude_scale_bounds",
        pr.amplitude_scale_bounds.as_ref(),
        (1.0, 1.0),
        0.0,
        10.0,
    )?;
    let sb_default = if sweep_ok { (-20.0, 20.0) } else { (0.0, 0.0) };
    let sb = band(
        ctx,
        "primer.sweep_offset_bounds_deg",
        pr.sweep_offset_bounds_deg.as_ref(),
        sb_default,
        -90.0,
        90.0,
    )?;
    if !sweep_ok && (sb.0 != 0.0 || sb.1 != 0.0 || pr.sweep_offset_deg.is_some_and(|v| v != 0.0)) {
        return Err(ConfigError::invalid(
            ctx,
            "primer.sweep_offset_deg",
            format!("{sb:?}"),
            "0 unless gait.morphing = \"three-axes\" (no sweep to offset)",
        ));
    }
    if linkage && (kb.0 != 1.0 || kb.1 != 1.0 || pr.amplitude_scale.is_some_and(|v| v != 1.0)) {
        return Err(ConfigError::invalid(
            ctx,
            "primer.amplitude_scale",
            format!("{kb:?}"),
            "1 with gait.morphing = \"kinetic-sculpture\" (the links set the stroke)",
        ));
    }
    let primer = Primer {
        frequency: check_range(
            ctx,
            "primer.frequency",
            pr.frequency.unwrap_or(f0),
            fb.0,
            fb.1,
            false,
        )?,
        amplitude_scale: check_range(
            ctx,
            "primer.amplitude_scale",
            pr.amplitude_scale.unwrap_or(1.0),
            kb.0,
            kb.1,
            false,
        )?,
        sweep_offset: check_range(
            ctx,
            "primer.sweep_offset_deg",
            pr.sweep_offset_deg.unwrap_or(0.0),
            sb.0,
            sb.1,
            false,
        )? * deg,
    };
    primer
        .apply(&params.gait)
        .map_err(|e| ConfigError::from_param(ctx, e))?;
    let primer_lower = Primer {
        frequency: fb.0,
        amplitude_scale: kb.0,
        sweep_offset: sb.0 * deg,
    };
    let primer_upper = Primer {
        frequency: fb.1,
        amplitude_scale: kb.1,
        sweep_offset: sb.1 * deg,
    };

    let gr = raw.governor.clone().unwrap_or_default();
    let governor = if gr.enabled.unwrap_or(false) {
        if dynamics != FlightDynamics::Free {
            return Err(ConfigError::invalid(
                ctx,
                "governor.enabled",
                true,
                "only with flight.dynamics = \"free\"",
            ));
        }
        let pb = band(
            ctx,
            "governor.pitch_band_deg",
            gr.pitch_band_deg.as_ref(),
            (-90.0, 90.0),
            -90.0,
            90.0,
        )?;
        Some(GovernorSettings {
            pitch_band: (pb.0 * deg, pb.1 * deg),
            sink_band: band(
                ctx,
                "governor.sink_rate_band",
                gr.sink_rate_band.as_ref(),
                (-1.0, 1.0),
                -100.0,
                100.0,
            )?,
            horizon_cycles: check_int(
                ctx,
                "governor.horizon_cycles",
                gr.horizon_cycles.unwrap_or(2),
                1,
                100,
            )?,
            tightening: check_range(
                ctx,
                "governor.tightening",
                gr.tightening.unwrap_or(0.0),
                0.0,
                0.9,
                false,
            )?,
        })
    } else {
        None
    };
    let free = FreeFlightParams {
        mass,
        initial,
        gravity,
        primer,
    };
    Ok(FlightModel {
        dynamics,
        free,
        primer_lower,
        primer_upper,
        governor,
    })
}

/// The `[wake]` section: every default comes from [`WakeParams::default`] (and
/// [`default_shed_interval`] for the wake time step), so the core states each default once.
fn validate_wake(
    ctx: &str,
    wk: &RawWake,
    span: f64,
    steps_per_cycle: usize,
) -> Result<WakeParams, ConfigError> {
    let d = WakeParams::default();
    let mode = match wk.mode.unwrap_or(match d.mode {
        WakeMode::Free => RawWakeMode::Free,
        WakeMode::Prescribed => RawWakeMode::Prescribed,
        WakeMode::Off => RawWakeMode::Off,
    }) {
        RawWakeMode::Free => WakeMode::Free,
        RawWakeMode::Prescribed => WakeMode::Prescribed,
        RawWakeMode::Off => WakeMode::Off,
    };
    let radius = check_range(
        ctx,
        "wake.core_radius",
        wk.core_radius.unwrap_or(d.core.radius().unwrap_or(0.01)),
        0.0,
        span,
        true,
    )?;
    let core = match wk.core_model.unwrap_or(RawCoreModel::LambOseen) {
        RawCoreModel::LambOseen => CoreModel::LambOseen { radius },
        RawCoreModel::Vatistas => CoreModel::Vatistas { radius },
        RawCoreModel::None => CoreModel::None,
    };
    let age_limit = match (wk.max_age_cycles, wk.age_action) {
        (None, None) => DEFAULT_FREEZE_AFTER_CYCLES.map(|a| AgeLimit::Freeze {
            max_age_steps: ((a * steps_per_cycle as f64).round() as usize).max(1),
        }),
        (None, Some(RawAgeAction::None)) => None,
        (Some(a), Some(RawAgeAction::None)) => {
            return Err(ConfigError::invalid(
                ctx,
                "wake.max_age_cycles",
                a,
                "absent with wake.age_action = \"none\" (no age limit)",
            ));
        }
        (None, Some(_)) => {
            return Err(ConfigError::invalid(
                ctx,
                "wake.max_age_cycles",
                "(missing)",
                "set together with wake.age_action",
            ));
        }
        (Some(a), action) => {
            let a = check_range(ctx, "wake.max_age_cycles", a, 0.0, 1e4, true)?;
            let max_age_steps = ((a * steps_per_cycle as f64).round() as usize).max(1);
            Some(match action.unwrap_or(RawAgeAction::Freeze) {
                RawAgeAction::Freeze => AgeLimit::Freeze { max_age_steps },
                RawAgeAction::Drop => AgeLimit::Drop { max_age_steps },
                RawAgeAction::None => unreachable!("handled above"),
            })
        }
    };
    let tree = match wk.tree_tolerance {
        Some(tol) => TreecodeParams::with_tolerance(check_range(
            ctx,
            "wake.tree_tolerance",
            tol,
            0.0,
            0.1,
            true,
        )?),
        None => TreecodeParams::default(),
    };
    let summation = match wk.summation.unwrap_or(RawSummation::Auto) {
        RawSummation::Auto => Summation::Auto {
            min_interactions: AUTO_MIN_INTERACTIONS,
            tree,
        },
        RawSummation::Direct => Summation::Direct,
        RawSummation::Tree => Summation::Treecode(tree),
    };
    let shed_interval = check_int(
        ctx,
        "wake.shed_every_steps",
        wk.shed_every_steps
            .unwrap_or(default_shed_interval(steps_per_cycle) as i64),
        1,
        steps_per_cycle.max(1) as i64,
    )?;
    if !steps_per_cycle.is_multiple_of(shed_interval) {
        return Err(ConfigError::invalid(
            ctx,
            "wake.shed_every_steps",
            shed_interval,
            format!("a divisor of the {steps_per_cycle} steps per cycle"),
        ));
    }
    // δ: absent = the default growth (none for a core without radius); 0 = no growth.
    let default_growth = d.core_growth.unwrap_or_default();
    let delta = match wk.core_growth_delta {
        None if core.radius().is_none() || d.core_growth.is_none() => None,
        None => Some(default_growth.eddy_viscosity_factor),
        Some(0.0) => None,
        Some(v) => {
            if core.radius().is_none() {
                return Err(ConfigError::invalid(
                    ctx,
                    "wake.core_growth_delta",
                    v,
                    "0 (no growth) with core_model = \"none\" (no core to grow)",
                ));
            }
            Some(check_range(
                ctx,
                "wake.core_growth_delta",
                v,
                1.0,
                1e4,
                false,
            )?)
        }
    };
    let kinematic_viscosity = check_range(
        ctx,
        "wake.kinematic_viscosity",
        wk.kinematic_viscosity
            .unwrap_or(default_growth.kinematic_viscosity),
        0.0,
        1e-2,
        true,
    )?;
    let core_growth = delta.map(|eddy_viscosity_factor| CoreGrowth {
        eddy_viscosity_factor,
        kinematic_viscosity,
    });
    Ok(WakeParams {
        core_growth,
        shed_interval,
        precision: match wk.precision.unwrap_or(match d.precision {
            Precision::F64 => RawPrecision::F64,
            Precision::F32 => RawPrecision::F32,
        }) {
            RawPrecision::F64 => Precision::F64,
            RawPrecision::F32 => Precision::F32,
        },
        mode,
        core,
        age_limit,
        summation,
        symmetry: match wk.symmetry.unwrap_or(RawSymmetry::Auto) {
            RawSymmetry::Auto => Symmetry::Auto,
            RawSymmetry::Off => Symmetry::Off,
        },
        integrator: match wk.integrator {
            None => d.integrator,
            Some(RawIntegrator::AdamsBashforth2) => WakeIntegrator::AdamsBashforth2,
            Some(RawIntegrator::RungeKutta3) => WakeIntegrator::RungeKutta3,
            Some(RawIntegrator::RungeKutta4) => WakeIntegrator::RungeKutta4,
        },
        ring_circulation: match wk.ring_circulation {
            None => d.ring_circulation,
            Some(RawRingCirculation::MidInterval) => RingCirculation::MidInterval,
            Some(RawRingCirculation::AtShedding) => RingCirculation::AtShedding,
        },
    })
}
