//! The `[design]` section of a case file (DESIGN.md §9, §11) and the design target reader.
//!
//! ```toml
//! [design]
//! target = "runs/three-axes-robot/wake_points.csv"  # or { case = "bat.toml" } or "bat-reference"
//! method = "nelder-mead"                            # "grid" | "nelder-mead" | "cma-es"
//! max_evaluations = 150
//! [design.variables]                                # name = [lower, upper]
//! proximal_chord = [0.08, 0.20]
//! distal_sweep_deg = [0.0, 40.0]
//! ```
//!
//! Keys (unknown keys are errors; every error names the key, the value and what is allowed):
//! - `target` (required): a `wake_points.csv` path (relative to the case file's folder), a
//!   table `{ case = "file.toml", name = "case-name" }` (another case file, simulated first;
//!   `name` picks one of its `[[case]]` entries and may be left out for a one-case file) or the
//!   built-in `"bat-reference"` (`wakegait_core::design::BatReference`);
//! - `target_columns` (file targets only): `"cosine"` (default, the program's own span
//!   stations) or `"uniform"` (equally spaced span fractions), see the resampling rule in
//!   `wakegait_core::design`;
//! - `method` (default `"nelder-mead"`) and `max_evaluations` (default 150, 1..=100000);
//! - `[design.variables]` (required): `name = [lower, upper]` with `lower < upper`, names from
//!   `wakegait_core::design::DesignVariable::name` (`proximal_chord` \[m\], `distal_sweep_deg`,
//!   `<humerus|radius|sweep|pitch>_<mean|amplitude|phase>_deg`, `linkage_scale` [-]);
//! - grid: `grid_points` = one count for every variable or a table `{ name = count }`
//!   (default ⌊max_evaluations^(1/k)⌋ per variable; the product may not exceed
//!   `max_evaluations`);
//! - Nelder–Mead: `start = { name = value }` (default: the centre of the box),
//!   `initial_step` (fraction of each range, default 0.25), `x_tolerance` (fraction of each
//!   range, default 1e-4), `cost_tolerance_m2` (default 1e-12), `restarts` (default 2);
//! - CMA-ES: `start`, `initial_step` (σ_0 as a fraction of each range, default 0.3),
//!   `x_tolerance`, `population` (default 4 + ⌊3 ln k⌋) and `seed` (default 1).
//!
//! The wake file reader accepts the columns `row,col,x,y,z[,gamma]` in any order (other
//! columns are ignored), integer `row`/`col` from 0, finite coordinates \[m\] and an empty or
//! finite `gamma` [m²/s]; every (row, col) of the rectangle 0..R × 0..C must appear exactly
//! once, with R, C ≥ 2.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use wakegait_core::design::{
    Bounds, CmaEsOptions, ColumnSpacing, DesignSpace, DesignVariable, GridOptions, Method,
    NelderMeadOptions, SearchOptions, check_options,
};
use wakegait_core::kinematics::V3;
use wakegait_core::wake::{WakeMode, WakeStructure};

use crate::config::{Case, ConfigError};

/// Where the desired wake W_d comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum TargetSpec {
    /// A `wake_points.csv`-format file.
    File {
        path: PathBuf,
        spacing: ColumnSpacing,
    },
    /// Another case, simulated first.
    Case { path: PathBuf, name: Option<String> },
    /// The built-in bat reference gait.
    BatReference,
}

impl TargetSpec {
    /// A one-line description for reports.
    pub fn describe(&self) -> String {
        match self {
            Self::File { path, spacing } => format!(
                "file {} ({} columns)",
                path.display(),
                match spacing {
                    ColumnSpacing::Cosine => "cosine",
                    ColumnSpacing::Uniform => "uniform",
                }
            ),
            Self::Case { path, name } => match name {
                Some(n) => format!("case \"{n}\" of {}", path.display()),
                None => format!("case file {}", path.display()),
            },
            Self::BatReference => "bat-reference".into(),
        }
    }
}

/// A checked `[design]` section.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignConfig {
    pub space: DesignSpace,
    pub search: SearchOptions,
    pub target: TargetSpec,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum RawMethod {
    Grid,
    NelderMead,
    CmaEs,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum RawSpacing {
    Cosine,
    Uniform,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawDesign {
    target: Option<toml::Value>,
    target_columns: Option<RawSpacing>,
    method: Option<RawMethod>,
    max_evaluations: Option<i64>,
    grid_points: Option<toml::Value>,
    start: Option<toml::Table>,
    initial_step: Option<f64>,
    x_tolerance: Option<f64>,
    cost_tolerance_m2: Option<f64>,
    restarts: Option<i64>,
    population: Option<i64>,
    seed: Option<i64>,
    variables: Option<toml::Table>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCaseTarget {
    case: String,
    name: Option<String>,
}

fn invalid(field: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> ConfigError {
    ConfigError::Invalid {
        context: String::new(),
        field: field.to_string(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Allowed range of a variable's bounds (`lower`, `upper`, lower bound open).
fn allowed_range(v: DesignVariable, case: &Case) -> (f64, f64, bool) {
    use wakegait_core::design::Coefficient;
    match v {
        DesignVariable::ProximalChord => (0.0, case.params.wing.span, true),
        DesignVariable::DistalSweep => (-88.9, 88.9, false),
        DesignVariable::Shape { coefficient, .. } => match coefficient {
            Coefficient::Mean => (-180.0, 180.0, false),
            Coefficient::Amplitude => (0.0, 180.0, false),
            Coefficient::Phase => (-360.0, 360.0, false),
        },
        DesignVariable::LinkageScale => (0.5, 2.0, false),
    }
}

/// One design point for `case`: `values` = `{ name = value }` (interface units, the names of
/// `[design.variables]`) and `target` (a `design.target` value; `None`: the case's own
/// `design.target`). Checks names and values like a search does (a value must lie in the
/// variable's allowed range) and returns the design configuration (its search options are the
/// defaults and unused) with the design vector in the space's canonical order.
pub fn parse_design_point(
    case: &Case,
    values: &toml::Table,
    target: Option<toml::Value>,
    base_dir: &Path,
) -> Result<(DesignConfig, Vec<f64>), ConfigError> {
    let mut variables = toml::Table::new();
    let mut chosen = Vec::new();
    for (name, value) in values {
        let field = format!("design.variables.{name}");
        let variable = DesignVariable::from_name(name).ok_or_else(|| {
            let names: Vec<String> = DesignVariable::all().iter().map(|v| v.name()).collect();
            invalid(
                &field,
                "(unknown variable)",
                format!("one of {}", names.join(", ")),
            )
        })?;
        let Some(v) = number(value).filter(|v| v.is_finite()) else {
            return Err(invalid(&field, value, "a finite number"));
        };
        let (lo, hi, open) = allowed_range(variable, case);
        let low_ok = if open { v > lo } else { v >= lo };
        if !(low_ok && v <= hi) {
            let op = if open { "<" } else { "<=" };
            return Err(invalid(
                &field,
                v,
                format!("{lo} {op} value <= {hi} [{}]", variable.unit()),
            ));
        }
        // Bounds only for the checks of `parse_design`; the point itself is `v`.
        let bounds = if v < hi { [v, hi] } else { [lo, v] };
        variables.insert(
            name.clone(),
            toml::Value::Array(bounds.iter().map(|b| toml::Value::Float(*b)).collect()),
        );
        chosen.push((variable, v));
    }
    let mut table = toml::Table::new();
    let own = case.design.as_ref();
    match target {
        Some(t) => {
            table.insert("target".into(), t);
        }
        None => {
            for key in ["target", "target_columns"] {
                if let Some(v) = own.and_then(|d| d.get(key)) {
                    table.insert(key.into(), v.clone());
                }
            }
        }
    }
    table.insert("variables".into(), toml::Value::Table(variables));
    let point_case = Case {
        design: Some(table),
        ..case.clone()
    };
    let cfg = parse_design(&point_case, base_dir)?;
    let x = cfg
        .space
        .bounds()
        .iter()
        .map(|b| {
            chosen
                .iter()
                .find(|(v, _)| *v == b.variable)
                .map(|(_, x)| *x)
                .unwrap_or(b.lower)
        })
        .collect();
    Ok((cfg, x))
}

/// Checks `case.design` against the case and returns the design configuration. Relative target
/// paths are resolved against `base_dir` (the case file's folder).
pub fn parse_design(case: &Case, base_dir: &Path) -> Result<DesignConfig, ConfigError> {
    let Some(table) = &case.design else {
        return Err(invalid(
            "design",
            "(missing)",
            "a [design] section with target and [design.variables]",
        ));
    };
    let raw: RawDesign = toml::Value::Table(table.clone())
        .try_into()
        .map_err(|e: toml::de::Error| ConfigError::Parse(format!("[design]: {e}")))?;
    if case.params.wake.mode == WakeMode::Off {
        return Err(invalid(
            "wake.mode",
            "\"off\"",
            "\"free\" or \"prescribed\" for a design search (the cost compares wakes)",
        ));
    }

    // Variables.
    let Some(vars) = &raw.variables else {
        return Err(invalid(
            "design.variables",
            "(missing)",
            "a table of name = [lower, upper]",
        ));
    };
    if vars.is_empty() {
        return Err(invalid(
            "design.variables",
            "{}",
            "at least one variable, e.g. proximal_chord = [0.08, 0.20]",
        ));
    }
    let names = || {
        DesignVariable::all()
            .iter()
            .map(|v| v.name())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut bounds = Vec::new();
    for (name, value) in vars {
        let field = format!("design.variables.{name}");
        let variable = DesignVariable::from_name(name)
            .ok_or_else(|| invalid(&field, "(unknown variable)", format!("one of {}", names())))?;
        let pair = match value {
            toml::Value::Array(a) if a.len() == 2 => (number(&a[0]), number(&a[1])),
            _ => (None, None),
        };
        let (Some(lower), Some(upper)) = pair else {
            return Err(invalid(&field, value, "[lower, upper] (two numbers)"));
        };
        if !(lower.is_finite() && upper.is_finite() && lower < upper) {
            return Err(invalid(
                &field,
                format!("[{lower}, {upper}]"),
                "[lower, upper] with lower < upper",
            ));
        }
        let (lo, hi, open) = allowed_range(variable, case);
        let low_ok = if open { lower > lo } else { lower >= lo };
        if !(low_ok && upper <= hi) {
            let op = if open { "<" } else { "<=" };
            return Err(invalid(
                &field,
                format!("[{lower}, {upper}]"),
                format!("{lo} {op} lower < upper <= {hi} [{}]", variable.unit()),
            ));
        }
        let single = DesignSpace::new(vec![Bounds {
            variable,
            lower,
            upper,
        }])
        .map_err(|e| invalid(&field, format!("[{lower}, {upper}]"), e.to_string()))?;
        if let Err(e) = single.check_applicable(&case.params) {
            let msg = e.to_string();
            let needs = msg.split(" needs ").nth(1).unwrap_or(&msg).to_string();
            return Err(invalid(&field, "(set)", format!("only with {needs}")));
        }
        bounds.push(Bounds {
            variable,
            lower,
            upper,
        });
    }
    let space = DesignSpace::new(bounds).map_err(|e| ConfigError::Parse(e.to_string()))?;

    // Target.
    let target = match &raw.target {
        None => {
            return Err(invalid(
                "design.target",
                "(missing)",
                "a wake_points.csv path, { case = \"file.toml\" } or \"bat-reference\"",
            ));
        }
        Some(toml::Value::String(s)) if s == "bat-reference" => TargetSpec::BatReference,
        Some(toml::Value::String(s)) if s.trim().is_empty() => {
            return Err(invalid(
                "design.target",
                "\"\"",
                "a wake_points.csv path, { case = \"file.toml\" } or \"bat-reference\"",
            ));
        }
        Some(toml::Value::String(s)) => TargetSpec::File {
            path: base_dir.join(s),
            spacing: match raw.target_columns.unwrap_or(RawSpacing::Cosine) {
                RawSpacing::Cosine => ColumnSpacing::Cosine,
                RawSpacing::Uniform => ColumnSpacing::Uniform,
            },
        },
        Some(v @ toml::Value::Table(_)) => {
            let t: RawCaseTarget = v
                .clone()
                .try_into()
                .map_err(|e: toml::de::Error| ConfigError::Parse(format!("design.target: {e}")))?;
            TargetSpec::Case {
                path: base_dir.join(t.case),
                name: t.name,
            }
        }
        Some(other) => {
            return Err(invalid(
                "design.target",
                other,
                "a wake_points.csv path, { case = \"file.toml\" } or \"bat-reference\"",
            ));
        }
    };
    if raw.target_columns.is_some() && !matches!(target, TargetSpec::File { .. }) {
        return Err(invalid(
            "design.target_columns",
            "(set)",
            "only with a wake_points.csv target",
        ));
    }

    // Search options.
    let method_kind = raw.method.unwrap_or(RawMethod::NelderMead);
    let max_evaluations = raw.max_evaluations.unwrap_or(150);
    if !(1..=100_000).contains(&max_evaluations) {
        return Err(invalid(
            "design.max_evaluations",
            max_evaluations,
            "an integer 1 <= max_evaluations <= 100000",
        ));
    }
    let max_evaluations = max_evaluations as usize;
    let only = |key: &str, present: bool, methods: &str| -> Result<(), ConfigError> {
        if present {
            Err(invalid(
                &format!("design.{key}"),
                "(set)",
                format!("only with method = {methods}"),
            ))
        } else {
            Ok(())
        }
    };
    let grid_only = method_kind == RawMethod::Grid;
    only(
        "grid_points",
        raw.grid_points.is_some() && !grid_only,
        "\"grid\"",
    )?;
    for (key, present) in [
        ("start", raw.start.is_some()),
        ("initial_step", raw.initial_step.is_some()),
        ("x_tolerance", raw.x_tolerance.is_some()),
    ] {
        only(key, present && grid_only, "\"nelder-mead\" or \"cma-es\"")?;
    }
    let nm = method_kind == RawMethod::NelderMead;
    let cma = method_kind == RawMethod::CmaEs;
    only(
        "cost_tolerance_m2",
        raw.cost_tolerance_m2.is_some() && !nm,
        "\"nelder-mead\"",
    )?;
    only("restarts", raw.restarts.is_some() && !nm, "\"nelder-mead\"")?;
    only("population", raw.population.is_some() && !cma, "\"cma-es\"")?;
    only("seed", raw.seed.is_some() && !cma, "\"cma-es\"")?;

    let start = match &raw.start {
        None => None,
        Some(t) => {
            let mut x: Vec<f64> = space
                .bounds()
                .iter()
                .map(|b| 0.5 * (b.lower + b.upper))
                .collect();
            for (name, value) in t {
                let field = format!("design.start.{name}");
                let idx = DesignVariable::from_name(name)
                    .and_then(|v| space.index_of(v))
                    .ok_or_else(|| {
                        invalid(&field, "(not a design variable)", space.names().join(", "))
                    })?;
                let b = space.bounds()[idx];
                let v = number(value)
                    .filter(|v| *v >= b.lower && *v <= b.upper)
                    .ok_or_else(|| {
                        invalid(
                            &field,
                            value,
                            format!("a number within the bounds [{}, {}]", b.lower, b.upper),
                        )
                    })?;
                x[idx] = v;
            }
            Some(x)
        }
    };
    let fraction = |key: &str, v: Option<f64>, default: f64| -> Result<f64, ConfigError> {
        let v = v.unwrap_or(default);
        if v.is_finite() && v > 0.0 && v <= 1.0 {
            Ok(v)
        } else {
            Err(invalid(
                &format!("design.{key}"),
                v,
                format!("0 < {key} <= 1 (a fraction of each variable's range)"),
            ))
        }
    };
    let method = match method_kind {
        RawMethod::Grid => {
            let k = space.dim();
            let default = ((max_evaluations as f64).powf(1.0 / k as f64) + 1e-9).floor() as i64;
            let counts: BTreeMap<String, i64> = match &raw.grid_points {
                None => space.names().into_iter().map(|n| (n, default)).collect(),
                Some(toml::Value::Integer(n)) => {
                    space.names().into_iter().map(|name| (name, *n)).collect()
                }
                Some(toml::Value::Table(t)) => {
                    let mut m = BTreeMap::new();
                    for (name, v) in t {
                        if DesignVariable::from_name(name)
                            .and_then(|v| space.index_of(v))
                            .is_none()
                        {
                            return Err(invalid(
                                &format!("design.grid_points.{name}"),
                                "(not a design variable)",
                                space.names().join(", "),
                            ));
                        }
                        let Some(n) = v.as_integer() else {
                            return Err(invalid(
                                &format!("design.grid_points.{name}"),
                                v,
                                "an integer >= 2",
                            ));
                        };
                        m.insert(name.clone(), n);
                    }
                    for name in space.names() {
                        m.entry(name).or_insert(default);
                    }
                    m
                }
                Some(other) => {
                    return Err(invalid(
                        "design.grid_points",
                        other,
                        "an integer or a table { name = count }",
                    ));
                }
            };
            let mut points = Vec::new();
            for name in space.names() {
                let n = counts[&name];
                if !(2..=10_000).contains(&n) {
                    return Err(invalid(
                        &format!("design.grid_points ({name})"),
                        n,
                        "an integer 2 <= grid_points <= 10000 (raise max_evaluations for a finer default grid)",
                    ));
                }
                points.push(n as usize);
            }
            let total = points
                .iter()
                .try_fold(1usize, |a, &p| a.checked_mul(p))
                .unwrap_or(usize::MAX);
            if total > max_evaluations {
                return Err(invalid(
                    "design.grid_points",
                    format!(
                        "{} = {total} points",
                        points
                            .iter()
                            .map(|p| p.to_string())
                            .collect::<Vec<_>>()
                            .join(" x ")
                    ),
                    format!("at most max_evaluations = {max_evaluations} points"),
                ));
            }
            Method::Grid(GridOptions { points })
        }
        RawMethod::NelderMead => {
            let d = NelderMeadOptions::default();
            let cost_tolerance_m2 = raw.cost_tolerance_m2.unwrap_or(d.cost_tolerance_m2);
            if !(cost_tolerance_m2.is_finite() && cost_tolerance_m2 >= 0.0) {
                return Err(invalid(
                    "design.cost_tolerance_m2",
                    cost_tolerance_m2,
                    "a finite value >= 0 [m²]",
                ));
            }
            let restarts = raw.restarts.unwrap_or(d.restarts as i64);
            if !(0..=100).contains(&restarts) {
                return Err(invalid(
                    "design.restarts",
                    restarts,
                    "an integer 0 <= restarts <= 100",
                ));
            }
            Method::NelderMead(NelderMeadOptions {
                start,
                initial_step: fraction("initial_step", raw.initial_step, d.initial_step)?,
                x_tolerance: fraction("x_tolerance", raw.x_tolerance, d.x_tolerance)?,
                cost_tolerance_m2,
                restarts: restarts as usize,
            })
        }
        RawMethod::CmaEs => {
            let d = CmaEsOptions::default();
            let population = match raw.population {
                None => None,
                Some(p) if (2..=10_000).contains(&p) => Some(p as usize),
                Some(p) => {
                    return Err(invalid(
                        "design.population",
                        p,
                        "an integer 2 <= population <= 10000",
                    ));
                }
            };
            let seed = raw.seed.unwrap_or(d.seed as i64);
            if seed < 0 {
                return Err(invalid("design.seed", seed, "an integer >= 0"));
            }
            Method::CmaEs(CmaEsOptions {
                start,
                initial_sigma: fraction("initial_step", raw.initial_step, d.initial_sigma)?,
                population,
                seed: seed as u64,
                x_tolerance: fraction("x_tolerance", raw.x_tolerance, d.x_tolerance)?,
            })
        }
    };
    let search = SearchOptions {
        method,
        max_evaluations,
    };
    check_options(&space, &search).map_err(|e| ConfigError::Parse(e.to_string()))?;
    Ok(DesignConfig {
        space,
        search,
        target,
    })
}

/// Reads a `wake_points.csv`-format file (see the module docs).
pub fn read_wake_points(path: &Path) -> Result<WakeStructure, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    parse_wake_points(&text, &path.display().to_string())
}

/// Parses `wake_points.csv` text; `source` names the file in errors.
pub fn parse_wake_points(text: &str, source: &str) -> Result<WakeStructure, ConfigError> {
    let bad = |line: usize, message: String| {
        ConfigError::Parse(format!("design target {source}, line {line}: {message}"))
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((hl, header)) = lines.next() else {
        return Err(ConfigError::Parse(format!(
            "design target {source}: empty file (expected the header row,col,x,y,z,gamma and points)"
        )));
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |name: &str| names.iter().position(|n| *n == name);
    let required = ["row", "col", "x", "y", "z"];
    let missing: Vec<&str> = required
        .iter()
        .copied()
        .filter(|n| col(n).is_none())
        .collect();
    if !missing.is_empty() {
        return Err(bad(
            hl,
            format!(
                "header \"{header}\" lacks the column(s) {}: expected row,col,x,y,z[,gamma]",
                missing.join(", ")
            ),
        ));
    }
    let idx: Vec<usize> = required.iter().map(|n| col(n).unwrap_or(0)).collect();
    let gamma_col = col("gamma");
    let mut entries: Vec<(usize, usize, V3, Option<f64>)> = Vec::new();
    for (ln, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(bad(
                ln,
                format!(
                    "{} fields, the header has {} ({})",
                    fields.len(),
                    names.len(),
                    names.join(",")
                ),
            ));
        }
        let int = |k: usize| -> Result<usize, ConfigError> {
            fields[idx[k]].parse::<usize>().map_err(|_| {
                bad(
                    ln,
                    format!(
                        "{} = \"{}\": allowed an integer >= 0",
                        required[k], fields[idx[k]]
                    ),
                )
            })
        };
        let real = |k: usize| -> Result<f64, ConfigError> {
            match fields[idx[k]].parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(bad(
                    ln,
                    format!(
                        "{} = \"{}\": allowed a finite number [m]",
                        required[k], fields[idx[k]]
                    ),
                )),
            }
        };
        let (r, c) = (int(0)?, int(1)?);
        if r > 1_000_000 || c > 100_000 {
            return Err(bad(
                ln,
                format!("row {r}, col {c}: implausibly large index"),
            ));
        }
        let p = V3::new(real(2)?, real(3)?, real(4)?);
        let g = match gamma_col.map(|k| fields[k]) {
            None | Some("") => None,
            Some(s) => match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Some(v),
                _ => {
                    return Err(bad(
                        ln,
                        format!("gamma = \"{s}\": allowed empty or a finite number [m²/s]"),
                    ));
                }
            },
        };
        entries.push((r, c, p, g));
    }
    if entries.is_empty() {
        return Err(ConfigError::Parse(format!(
            "design target {source}: no points after the header"
        )));
    }
    let rows = entries.iter().map(|e| e.0).max().unwrap_or(0) + 1;
    let columns = entries.iter().map(|e| e.1).max().unwrap_or(0) + 1;
    if rows < 2 || columns < 2 {
        return Err(ConfigError::Parse(format!(
            "design target {source}: {rows} row(s) x {columns} column(s): allowed at least 2 x 2"
        )));
    }
    let mut points: Vec<Option<V3>> = vec![None; rows * columns];
    let mut gamma = vec![None; rows * columns];
    for (r, c, p, g) in entries {
        let k = r * columns + c;
        if points[k].is_some() {
            return Err(ConfigError::Parse(format!(
                "design target {source}: row {r}, col {c} appears twice"
            )));
        }
        points[k] = Some(p);
        gamma[k] = g;
    }
    if let Some(k) = points.iter().position(Option::is_none) {
        return Err(ConfigError::Parse(format!(
            "design target {source}: row {}, col {} is missing ({rows} rows x {columns} columns expected, every point once)",
            k / columns,
            k % columns
        )));
    }
    Ok(WakeStructure {
        rows,
        columns,
        points: points.into_iter().map(|p| p.unwrap_or_default()).collect(),
        gamma,
    })
}
