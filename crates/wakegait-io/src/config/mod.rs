//! Case files (TOML, DESIGN.md §11): raw serde structs, `[[case]]` overrides and the one
//! validation step that turns raw input into checked [`Case`]s.
//!
//! Every key is optional; unknown keys are errors. A file is one case, or has `[[case]]`
//! entries (each with a `name`) whose sections override the top-level ones key by key.
//! Degrees only here (`*_deg`); everything handed to the core is SI.
//! Validation errors name the key path (`case[2] "robot" wing.proximal_chord`), the value and
//! the allowed range; the CLI turns every [`ConfigError`] into exit code 2.

//!
//! Layout: [`raw`] holds the serde structs of the file (one per section); the private sibling
//! modules validate one section each (`sections`: wing, flight, gait, solver; `body`: free
//! flight; `wake`: the wake), and `validate` assembles a [`Case`] from them in pipeline order.

mod body;
pub mod raw;
mod sections;
mod wake;

pub use body::{FlightModel, GovernorSettings, validate_body};
pub use raw::*;
pub use sections::{MAX_DENSITY, MAX_PROFILE_DRAG};
use sections::{validate_flight, validate_gait, validate_solver, validate_wing};
use wake::validate_wake;

use thiserror::Error;
use wakegait_core::ParamError;
use wakegait_core::aero::{AeroModel, AeroParams};
use wakegait_core::biot_savart::CoreModel;
use wakegait_core::dynamics::{
    FlightDynamics, FreeFlightParams, MAX_FREE_FLIGHT_DENSITY, MassProperties, Primer,
    STANDARD_GRAVITY, SegmentMass, attitude_from_euler,
};
use wakegait_core::geometry::{
    BladeElements, Mount, PitchAxis, Planform, Spacing, Wing, WingParams,
};
use wakegait_core::kinematics::DEFAULT_FREQUENCY;
use wakegait_core::kinematics::{
    BodyParams, FourierSeries, GaitParams, Morphing, ShapeFunctions, presets,
};
use wakegait_core::kinematics::{BodyState, V3};
use wakegait_core::linkage::LinkageParams;
use wakegait_core::simulation::{CaseParams, SolverParams};
use wakegait_core::simulation::{DEFAULT_CYCLES, DEFAULT_ELEMENTS, DEFAULT_STEPS_PER_CYCLE};
use wakegait_core::treecode::{Summation, TreecodeParams};
use wakegait_core::uvlm::{MAX_CHORDWISE_PANELS, UvlmParams};
use wakegait_core::wake::{
    AgeLimit, CoreGrowth, CoreGrowthLaw, DEFAULT_BHAGWAT_LEISHMAN_A1, DEFAULT_CORE_GROWTH_DELTA,
    DEFAULT_FAR_WAKE_OMEGA_DT, DEFAULT_FREEZE_AFTER_CYCLES, FarWake, Precision, RingCirculation,
    Rollup, Symmetry, WakeIntegrator, WakeMode, WakeParams, default_shed_interval,
    rollup::{DEFAULT_ROLLUP, DEFAULT_ROLLUP_AGE_CYCLES},
};

/// The built-in default case file: the paper comparison of DESIGN.md §12.
pub const DEFAULT_CASE_TOML: &str = include_str!("../default_case.toml");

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

/// `text` (a case file) with each `key = value` line of `lines` (separated by `;` or newlines)
/// replacing the first line of `text` that sets `key`, or, if none does, added at the top of
/// the `[section]` table. For variants of the built-in case (examples, tests); a key that is
/// neither present nor in a `[section]` table of `text` is left out.
pub fn with_overrides(text: &str, section: &str, lines: &str) -> String {
    let mut text = text.to_string();
    let header = format!("[{section}]\n");
    for l in lines.split([';', '\n']).filter(|l| !l.trim().is_empty()) {
        let key = l.split('=').next().unwrap_or("").trim();
        let found = text
            .lines()
            .find(|line| line.split('=').next().map(str::trim) == Some(key))
            .map(str::to_string);
        text = match found {
            Some(line) => text.replacen(&line, l.trim(), 1),
            None => text.replacen(&header, &format!("{header}{}\n", l.trim()), 1),
        };
    }
    text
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

/// One case: each section in pipeline order (DESIGN.md §1), then the case.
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
    let kind = raw
        .gait
        .as_ref()
        .and_then(|g| g.morphing)
        .unwrap_or(RawMorphing::ThreeAxes);
    let (wing, checked_wing, profile_drag) =
        validate_wing(ctx, &raw.wing.clone().unwrap_or_default(), kind)?;
    let (body, density) = validate_flight(ctx, &raw.flight.clone().unwrap_or_default(), wing.span)?;
    let span = wing.span;
    let (gait, morphing_name) = validate_gait(ctx, &raw.gait.clone().unwrap_or_default(), kind)?;
    let sr = raw.solver.clone().unwrap_or_default();
    let (solver, steps_per_cycle) = validate_solver(ctx, &sr, &checked_wing, gait.frequency)?;
    let (model, spanwise_spacing) = validate_aero(ctx, &raw.aero.clone().unwrap_or_default(), &sr)?;
    let aero = AeroParams {
        density,
        profile_drag,
        added_mass: sr.added_mass.unwrap_or(AeroParams::default().added_mass),
        model,
        spanwise_spacing,
        ..AeroParams::default()
    }
    .guard_for_speed(body.speed);

    let wake = validate_wake(
        ctx,
        &raw.wake.clone().unwrap_or_default(),
        span,
        steps_per_cycle,
        1.0 / gait.frequency,
    )?;
    let mode = wake.mode;
    // The UVLM's hand-wing membrane takes |sweep| <= 60 deg (the rule is
    // wakegait_core::uvlm::check_gait's, docs/uvlm.md, "Morphing wings").
    if matches!(model, AeroModel::Uvlm(_)) {
        wakegait_core::uvlm::check_gait(&gait).map_err(|e| {
            ConfigError::invalid(
                ctx,
                &e.parameter,
                format!(
                    "{:.3} (largest, deg; gait.morphing = \"{morphing_name}\")",
                    e.value
                ),
                e.allowed.clone(),
            )
        })?;
    }
    if matches!(model, AeroModel::Uvlm(_)) && mode == WakeMode::Off {
        return Err(ConfigError::invalid(
            ctx,
            "wake.mode",
            "\"off\"",
            "\"free\" or \"prescribed\" with aero.model = \"uvlm\" (its Kutta condition sheds the wake)",
        ));
    }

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
        (0..=solver.steps).step_by(vtk_every).collect()
    } else {
        vec![]
    };

    let params = CaseParams {
        wing,
        gait,
        body,
        aero,
        solver,
        wake,
        snapshot_steps,
    };
    let flight_model = validate_body(ctx, raw, &params)?;
    if matches!(params.aero.model, AeroModel::Uvlm(_))
        && flight_model.dynamics == FlightDynamics::Free
    {
        return Err(ConfigError::invalid(
            ctx,
            "aero.model",
            "\"uvlm\"",
            "\"ullt\" with flight.dynamics = \"free\" (free flight integrates the lifting line)",
        ));
    }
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

/// `[aero]` and `solver.spanwise_spacing`: the model and the spanwise spacing.
fn validate_aero(
    ctx: &str,
    ra: &RawAero,
    sr: &RawSolver,
) -> Result<(AeroModel, Spacing), ConfigError> {
    let spacing = match sr.spanwise_spacing {
        None => AeroParams::default().spanwise_spacing,
        Some(RawSpacing::Cosine) => Spacing::Cosine,
        Some(RawSpacing::Uniform) => Spacing::Uniform,
    };
    let model = match ra.model.unwrap_or(RawAeroModel::Ullt) {
        RawAeroModel::Ullt => {
            forbid(
                ctx,
                "aero.chordwise_panels",
                ra.chordwise_panels.is_some(),
                "only with aero.model = \"uvlm\"",
            )?;
            AeroModel::Ullt
        }
        RawAeroModel::Uvlm => {
            let d = UvlmParams::default();
            let chordwise_panels = check_int(
                ctx,
                "aero.chordwise_panels",
                ra.chordwise_panels.unwrap_or(d.chordwise_panels as i64),
                1,
                MAX_CHORDWISE_PANELS as i64,
            )?;
            AeroModel::Uvlm(UvlmParams {
                chordwise_panels,
                ..d
            })
        }
    };
    Ok((model, spacing))
}

/// The error for a key that may not be set here.
pub(super) fn forbid(ctx: &str, key: &str, present: bool, why: &str) -> Result<(), ConfigError> {
    if present {
        Err(ConfigError::invalid(ctx, key, "(set)", why.to_string()))
    } else {
        Ok(())
    }
}
