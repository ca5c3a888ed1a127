//! `wakegait design CASE.toml [--out DIR] [--resume]`: the gait design search (DESIGN.md §9).
//!
//! Order of work (nothing is written before the input is known to be valid; invalid input is
//! exit 2):
//! 1. read the case (one case per design file) and its `[design]` section
//!    (`wakegait_io::design_config`), the target's input (a `wake_points.csv` file, another
//!    case file, or the built-in bat reference) and, with `--resume`, `DIR/evaluations.csv` and
//!    the fingerprint in `DIR/design_input.json`;
//! 2. build the target wake W_d (simulating the target case or the bat reference with the
//!    design case's solver, wake and flight settings) and resample it onto the design layout
//!    (steps per cycle × element edges; rule in `wakegait_core::design`);
//! 3. search, evaluating designs in parallel (rayon); every finished evaluation is appended to
//!    `DIR/evaluations.csv` at once, durably (one `fdatasync`ed line), with a progress bar on
//!    stderr (hidden when stderr is not a terminal);
//! 4. write `DIR/design.json`, the target and best wakes (`target_wake_points.csv`,
//!    `best_wake_points.csv`) and the figures in `DIR/figures/`: `wake_comparison.png`
//!    (target and best wake side by side, oblique and side views), `convergence.png` and, for a
//!    grid, `rms_map.png` (RMS over the first two variables, the minimum over any others, with
//!    the best point marked).
//!
//! Design evaluations run without added mass (it changes the loads, not the circulation or
//! the wake) and without snapshots. `evaluations.csv` columns: `index`, one column per design
//! variable (interface units), `cost_m2`, `rms_mm`, `circulation_rms_m2_s`, `status`
//! (`ok` | `infeasible` | `failed`), `reason` (quoted), `wall_time_s`. Numbers are written in
//! Rust's shortest round-trip form, so a resumed search reads back bit-identical values.
//!
//! Resume: with `--resume`, the designs already in `evaluations.csv` are given to the search as
//! known evaluations; the search replays its (deterministic) decisions and evaluates only the
//! designs not yet logged, so its result equals that of an uninterrupted run. A torn last line
//! (a kill during a write) is dropped. The fingerprint (a hash of the checked case, the
//! variable names and the target's input, not of the bounds, method or budget, which may
//! change between runs) must match, else exit 2. Without `--resume` an existing log is
//! replaced.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Value, json};
use wakegait_core::design::{
    self, BatReference, ColumnSpacing, DesignSpace, Evaluation, Method, Observer, Record,
    ScaledBat, WakeMatch,
};
use wakegait_core::geometry::{Planform, Wing};
use wakegait_core::simulation::CaseParams;
use wakegait_core::wake::{WakeMode, WakeStructure};
use wakegait_io::atomic::{append_line_durable, write_atomic};
use wakegait_io::config::{self, Case};
use wakegait_io::design_config::{self, DesignConfig, TargetSpec};
use wakegait_io::results::wake_points_csv;
use wakegait_plot::{
    Camera, ColorbarSpec, Colormap, HeatMap, LineChart, MeshColor, Panel, Polyline, Scene,
    SceneMesh, Series, compose_grid, heat_map, line_chart, render_scene,
};

use crate::Failure;

const LOG: &str = "evaluations.csv";
const INPUT: &str = "design_input.json";

fn io_err(what: &Path) -> impl Fn(std::io::Error) -> Failure + '_ {
    move |e| Failure::Run(format!("cannot write {}: {e}", what.display()))
}

/// What the target is made from, after validation.
pub enum TargetInput {
    Points(WakeStructure, ColumnSpacing),
    Case(Box<Case>),
    Bat,
}

pub fn design(case_path: &Path, out: &Path, resume: bool) -> Result<(), Failure> {
    let started = Instant::now();
    // 1. Validation.
    let cases = config::load_cases(case_path)?;
    if cases.len() != 1 {
        return Err(Failure::Input(format!(
            "{}: {} cases ({}): a design case file holds one case",
            case_path.display(),
            cases.len(),
            cases
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let case = &cases[0];
    let base_dir = case_path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let cfg = design_config::parse_design(case, base_dir)?;
    let spc = case.steps_per_cycle;
    if case.params.solver.steps < spc {
        return Err(Failure::Input(format!(
            "solver: {} steps with {spc} steps per cycle: allowed at least one full gait cycle (the wake structure is the last cycle)",
            case.params.solver.steps
        )));
    }
    let columns = case.params.solver.elements + 1;
    let base = design_base(case);
    let target_input = target_input(&cfg.target)?;
    let log_path = out.join(LOG);
    let input_path = out.join(INPUT);
    let names = cfg.space.names();
    let resuming = resume && log_path.exists();
    let (known, torn) = if resuming {
        read_log(&log_path, &names)?
    } else {
        (Vec::new(), false)
    };
    let fingerprint = fingerprint(&base, &names, &cfg.target, &target_input);
    if resuming {
        let text = std::fs::read_to_string(&input_path).map_err(|e| {
            Failure::Input(format!(
                "--resume: cannot read {} ({e}); it records which case the log belongs to",
                input_path.display()
            ))
        })?;
        let saved: Value = serde_json::from_str(&text)
            .map_err(|e| Failure::Input(format!("--resume: {}: {e}", input_path.display())))?;
        if saved["fingerprint"].as_str() != Some(fingerprint.as_str()) {
            return Err(Failure::Input(format!(
                "--resume: {} was written for another case, target or solver setting (fingerprint {} here, {} in {}); run without --resume to start over, or use another --out",
                log_path.display(),
                fingerprint,
                saved["fingerprint"].as_str().unwrap_or("?"),
                input_path.display()
            )));
        }
    } else if resume {
        eprintln!(
            "--resume: no {} yet, starting a new search",
            log_path.display()
        );
    }

    // 2. The target wake.
    let t0 = Instant::now();
    let (target, bat) = build_target(target_input, &base, spc, columns)?;
    let target_time = t0.elapsed().as_secs_f64();

    // 3. Output folder and log.
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    if !resuming {
        if log_path.exists() {
            eprintln!(
                "starting a new search: {} is replaced (use --resume to continue it)",
                log_path.display()
            );
        }
        write_atomic(&log_path, log_header(&names).as_bytes()).map_err(io_err(&log_path))?;
    } else if torn {
        // Rewrite without the torn tail so that new lines start on a line of their own.
        let mut text = log_header(&names);
        for r in &known {
            text.push_str(&log_line(r));
            text.push('\n');
        }
        write_atomic(&log_path, text.as_bytes()).map_err(io_err(&log_path))?;
    }
    let input_json = json!({
        "fingerprint": fingerprint,
        "case": case.name,
        "case_file": case_path.display().to_string(),
        "target": cfg.target.describe(),
        "variables": names,
        "method": cfg.search.method.name(),
        "max_evaluations": cfg.search.max_evaluations,
    });
    write_atomic(
        &input_path,
        serde_json::to_string_pretty(&input_json)
            .unwrap_or_default()
            .as_bytes(),
    )
    .map_err(io_err(&input_path))?;

    // 4. Search.
    let total = match &cfg.search.method {
        Method::Grid(g) => g.points.iter().product::<usize>(),
        _ => cfg.search.max_evaluations,
    };
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} evaluations {msg} ({elapsed}, eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_prefix(format!("{} {}", case.name, cfg.search.method.name()));
    let observer = LogObserver {
        path: &log_path,
        bar: bar.clone(),
        best: Mutex::new(f64::INFINITY),
        error: Mutex::new(None),
    };
    let evaluate = |x: &[f64]| evaluate(&cfg.space, &base, &target, spc, x);
    let search_start = Instant::now();
    let result = design::search(&cfg.space, &cfg.search, &evaluate, &known, &observer)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let search_time = search_start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if let Some(e) = observer.error.into_inner().unwrap_or(None) {
        return Err(Failure::Run(e));
    }
    let Some(best) = result.best.clone() else {
        let reason = result
            .records
            .iter()
            .find_map(|r| match &r.evaluation {
                Evaluation::Infeasible(m) | Evaluation::Failed(m) => Some(m.clone()),
                Evaluation::Ok(_) => None,
            })
            .unwrap_or_default();
        return Err(Failure::Run(format!(
            "no feasible design among {} evaluations (first reason: {reason}); see {}",
            result.records.len(),
            log_path.display()
        )));
    };

    // 5. Results.
    let best_params = cfg
        .space
        .apply(&base, &best.x)
        .map_err(|e| Failure::Run(format!("best design: {e}")))?;
    let best_wake =
        wake_of(&best_params, spc).map_err(|e| Failure::Run(format!("best design: {e}")))?;
    for (file, w) in [
        ("target_wake_points.csv", &target),
        ("best_wake_points.csv", &best_wake),
    ] {
        let p = out.join(file);
        write_atomic(&p, wake_points_csv(w).as_bytes()).map_err(io_err(&p))?;
    }
    let figures = out.join("figures");
    std::fs::create_dir_all(&figures).map_err(io_err(&figures))?;
    let rms_mm = best.evaluation.cost().sqrt() * 1e3;
    wake_figure(&figures, case, &target, &best_wake, &best, &cfg.space)?;
    convergence_figure(&figures, case, &cfg, &result.records)?;
    if matches!(cfg.search.method, Method::Grid(_)) && cfg.space.dim() >= 2 {
        rms_map(&figures, case, &cfg.space, &result.records, &best)?;
    }
    let summary = design_json(
        case,
        case_path,
        &cfg,
        &result,
        &best,
        &best_params,
        bat.as_ref(),
        [started.elapsed().as_secs_f64(), search_time, target_time],
    );
    let p = out.join("design.json");
    write_atomic(
        &p,
        serde_json::to_string_pretty(&summary)
            .unwrap_or_default()
            .as_bytes(),
    )
    .map_err(io_err(&p))?;
    let best_text = names
        .iter()
        .zip(&best.x)
        .map(|(n, v)| format!("{n} = {v:.6}"))
        .collect::<Vec<_>>()
        .join(", ");
    eprintln!(
        "{}: best {best_text}: RMS {rms_mm:.3} mm after {} evaluations ({} new, {} resumed; {}) in {:.1} s; wrote {}",
        case.name,
        result.records.len(),
        result.new_evaluations,
        result.reused_evaluations,
        result.stop.name(),
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

/// The case as the design evaluates it: no snapshots, no added mass (it changes the loads, not
/// the circulation or the wake).
pub fn design_base(case: &Case) -> CaseParams {
    let mut base = case.params.clone();
    base.snapshot_steps.clear();
    base.aero.added_mass = false;
    base
}

/// Reads and checks what the target is made from (the file, or the other case file).
pub fn target_input(target: &TargetSpec) -> Result<TargetInput, Failure> {
    Ok(match target {
        TargetSpec::File { path, spacing } => {
            TargetInput::Points(design_config::read_wake_points(path)?, *spacing)
        }
        TargetSpec::Case { path, name } => {
            let mut cs = config::load_cases(path).map_err(|e| {
                Failure::Input(format!(
                    "design.target = {{ case = \"{}\" }}: {e}",
                    path.display()
                ))
            })?;
            let picked = match name {
                Some(n) => cs.iter().position(|c| &c.name == n).ok_or_else(|| {
                    Failure::Input(format!(
                        "design.target.name = \"{n}\": allowed one of the cases of {}: {}",
                        path.display(),
                        cs.iter()
                            .map(|c| c.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                })?,
                None if cs.len() == 1 => 0,
                None => {
                    return Err(Failure::Input(format!(
                        "design.target: {} has {} cases: add name = \"…\" (one of {})",
                        path.display(),
                        cs.len(),
                        cs.iter()
                            .map(|c| c.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )));
                }
            };
            let t = cs.swap_remove(picked);
            if t.params.wake.mode == WakeMode::Off || t.params.solver.steps < t.steps_per_cycle {
                return Err(Failure::Input(format!(
                    "design.target case \"{}\": needs a wake (wake.mode \"free\" or \"prescribed\") and at least one full cycle",
                    t.name
                )));
            }
            TargetInput::Case(Box::new(t))
        }
        TargetSpec::BatReference => TargetInput::Bat,
    })
}

/// The core's design objective and wake structure (one definition: [`fn@wakegait_core::design::objective`]).
pub use wakegait_core::design::objective::{objective as evaluate, wake_of};

/// W_d on the design layout, plus the bat reference numbers if used.
pub fn build_target(
    input: TargetInput,
    base: &CaseParams,
    spc: usize,
    columns: usize,
) -> Result<(WakeStructure, Option<ScaledBat>), Failure> {
    let gap_fraction = wakegait_core::geometry::Wing::new(base.wing)
        .map(|w| w.root_gap / base.wing.span)
        .map_err(|e| Failure::Input(e.to_string()))?;
    // W has one row per wake time step: steps per cycle / shed interval rows.
    let rows = spc / base.wake.shed_interval.max(1);
    let resample = |w: &WakeStructure, spacing| {
        design::resample(w, spacing, rows, columns, gap_fraction)
            .map_err(|e| Failure::Input(e.to_string()))
    };
    match input {
        TargetInput::Points(w, spacing) => Ok((resample(&w, spacing)?, None)),
        TargetInput::Case(t) => {
            eprintln!("simulating the target case \"{}\"", t.name);
            let mut p = t.params.clone();
            p.snapshot_steps.clear();
            p.aero.added_mass = false;
            let w = wake_of(&p, t.steps_per_cycle)
                .map_err(|e| Failure::Run(format!("target case \"{}\": {e}", t.name)))?;
            Ok((resample(&w, ColumnSpacing::Cosine)?, None))
        }
        TargetInput::Bat => {
            let bat = BatReference::default()
                .scaled(base)
                .map_err(|e| Failure::Input(e.to_string()))?;
            eprintln!(
                "simulating the bat reference (St = {:.3}, humerus amplitude {:.2} deg, fold {:.2} deg)",
                bat.strouhal, bat.flap_amplitude_deg, bat.fold_deg
            );
            let w = wake_of(&bat.params, spc)
                .map_err(|e| Failure::Run(format!("bat reference: {e}")))?;
            Ok((resample(&w, ColumnSpacing::Cosine)?, Some(bat)))
        }
    }
}

/// FNV-1a (64 bit) of the inputs that decide what an evaluation returns.
fn fingerprint(
    base: &CaseParams,
    names: &[String],
    spec: &TargetSpec,
    input: &TargetInput,
) -> String {
    let mut text = format!("{base:?}|{names:?}|");
    match input {
        TargetInput::Points(w, spacing) => {
            let _ = write!(text, "{w:?}|{spacing:?}");
        }
        TargetInput::Case(c) => {
            let _ = write!(text, "{:?}|{}", c.params, c.steps_per_cycle);
        }
        TargetInput::Bat => {
            let _ = write!(text, "{:?}|{spec:?}", BatReference::default());
        }
    }
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

fn log_header(names: &[String]) -> String {
    format!(
        "index,{},cost_m2,rms_mm,circulation_rms_m2_s,status,reason,wall_time_s\n",
        names.join(",")
    )
}

fn log_line(r: &Record) -> String {
    let mut s = format!("{}", r.index);
    for v in &r.x {
        let _ = write!(s, ",{v}");
    }
    match &r.evaluation {
        Evaluation::Ok(m) => {
            let g = m
                .circulation_rms
                .map(|g| format!("{g:e}"))
                .unwrap_or_default();
            let _ = write!(s, ",{:e},{},{g},ok,\"\"", m.cost_m2, m.cost_m2.sqrt() * 1e3);
        }
        Evaluation::Infeasible(reason) | Evaluation::Failed(reason) => {
            let quoted = reason.replace(['\n', '\r'], " ").replace('"', "\"\"");
            let _ = write!(s, ",,,,{},\"{quoted}\"", r.evaluation.status());
        }
    }
    let _ = write!(s, ",{}", r.wall_time_s);
    s
}

/// Splits one CSV line (double-quoted fields may hold commas and doubled quotes).
fn split_csv(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                if let Some(f) = fields.last_mut() {
                    f.push('"');
                }
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(String::new()),
            (c, _) => {
                if let Some(f) = fields.last_mut() {
                    f.push(c);
                }
            }
        }
    }
    fields
}

/// Reads the log of an earlier run: the records and whether its last line was torn.
fn read_log(path: &Path, names: &[String]) -> Result<(Vec<Record>, bool), Failure> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::Input(format!("--resume: cannot read {}: {e}", path.display())))?;
    let bad = |line: usize, m: String| {
        Failure::Input(format!(
            "--resume: {} line {line}: {m} (run without --resume to start over)",
            path.display()
        ))
    };
    let mut lines: Vec<&str> = text.split('\n').collect();
    // A complete log ends with '\n', leaving an empty last piece; anything else is torn.
    let torn = !lines.last().is_some_and(|l| l.is_empty());
    lines.pop();
    let header = log_header(names);
    if lines.first().map(|h| format!("{h}\n")) != Some(header.clone()) {
        return Err(bad(
            1,
            format!(
                "header {:?} does not match this case's variables (expected {:?})",
                lines.first().unwrap_or(&""),
                header.trim_end()
            ),
        ));
    }
    let k = names.len();
    let mut records = Vec::new();
    for (i, line) in lines.iter().enumerate().skip(1) {
        let f = split_csv(line);
        if f.len() != k + 7 {
            return Err(bad(
                i + 1,
                format!("{} fields, expected {}", f.len(), k + 7),
            ));
        }
        let num = |s: &str, what: &str| -> Result<f64, Failure> {
            s.parse::<f64>()
                .map_err(|_| bad(i + 1, format!("{what} = {s:?} is not a number")))
        };
        let index = f[0]
            .parse::<usize>()
            .map_err(|_| bad(i + 1, format!("index = {:?}", f[0])))?;
        let x = (0..k)
            .map(|j| num(&f[1 + j], &names[j]))
            .collect::<Result<Vec<_>, _>>()?;
        let evaluation = match f[k + 4].as_str() {
            "ok" => Evaluation::Ok(WakeMatch {
                cost_m2: num(&f[k + 1], "cost_m2")?,
                circulation_rms: if f[k + 3].is_empty() {
                    None
                } else {
                    Some(num(&f[k + 3], "circulation_rms_m2_s")?)
                },
            }),
            "infeasible" => Evaluation::Infeasible(f[k + 5].clone()),
            "failed" => Evaluation::Failed(f[k + 5].clone()),
            s => return Err(bad(i + 1, format!("status {s:?}"))),
        };
        let wall_time_s = num(&f[k + 6], "wall_time_s")?;
        records.push(Record {
            index,
            x,
            evaluation,
            wall_time_s,
        });
    }
    Ok((records, torn))
}

/// Appends every finished evaluation to the log and drives the progress bar.
struct LogObserver<'a> {
    path: &'a Path,
    bar: ProgressBar,
    best: Mutex<f64>,
    error: Mutex<Option<String>>,
}

impl LogObserver<'_> {
    fn progress(&self, r: &Record) {
        self.bar.inc(1);
        if let Ok(mut best) = self.best.lock() {
            let c = r.evaluation.cost();
            if c < *best {
                *best = c;
                self.bar
                    .set_message(format!("best RMS {:.3} mm", c.sqrt() * 1e3));
            }
        }
    }
}

impl Observer for LogObserver<'_> {
    fn evaluated(&self, r: &Record) {
        if let Err(e) = append_line_durable(self.path, &log_line(r))
            && let Ok(mut slot) = self.error.lock()
            && slot.is_none()
        {
            *slot = Some(format!("cannot append to {}: {e}", self.path.display()));
        }
        self.progress(r);
    }
    fn reused(&self, r: &Record) {
        self.progress(r);
    }
}

#[allow(clippy::too_many_arguments)]
fn design_json(
    case: &Case,
    case_path: &Path,
    cfg: &DesignConfig,
    result: &design::SearchResult,
    best: &Record,
    best_params: &CaseParams,
    bat: Option<&ScaledBat>,
    [wall, search, target]: [f64; 3],
) -> Value {
    let names = cfg.space.names();
    let mut best_map = serde_json::Map::new();
    for (n, v) in names.iter().zip(&best.x) {
        best_map.insert(n.clone(), json!(v));
    }
    let mut bounds = serde_json::Map::new();
    for b in cfg.space.bounds() {
        bounds.insert(b.variable.name(), json!([b.lower, b.upper]));
    }
    let count = |s: &str| {
        result
            .records
            .iter()
            .filter(|r| r.evaluation.status() == s)
            .count()
    };
    let new_times: Vec<f64> = result
        .records
        .iter()
        .filter(|r| r.evaluation.status() == "ok")
        .map(|r| r.wall_time_s)
        .collect();
    let mean_time = new_times.iter().sum::<f64>() / new_times.len().max(1) as f64;
    let cost = best.evaluation.cost();
    let circulation = match &best.evaluation {
        Evaluation::Ok(m) => m.circulation_rms,
        _ => None,
    };
    let tip_chord = Wing::new(best_params.wing).ok().map(|w| w.tip_chord);
    let planform = match best_params.wing.planform {
        Planform::Armwing {
            proximal_chord,
            distal_sweep,
        } => json!({
            "planform": "armwing",
            "proximal_chord_m": proximal_chord,
            "distal_sweep_deg": distal_sweep.to_degrees(),
            "tip_chord_m": tip_chord,
        }),
        Planform::Rectangular => json!({ "planform": "rectangular" }),
        Planform::Elliptic => json!({ "planform": "elliptic" }),
    };
    let mut v = json!({
        "best": best_map,
        "cost_m2": cost,
        "rms_mm": cost.sqrt() * 1e3,
        "evaluations": result.records.len(),
        "method": cfg.search.method.name(),
        "wall_time_s": wall,
        "search_time_s": search,
        "target_time_s": target,
        "new_evaluations": result.new_evaluations,
        "reused_evaluations": result.reused_evaluations,
        "infeasible_evaluations": count("infeasible"),
        "failed_evaluations": count("failed"),
        "mean_evaluation_time_s": mean_time,
        "stop_reason": result.stop.name(),
        "iterations": result.iterations,
        "best_index": best.index,
        "circulation_rms_m2_s": circulation,
        "max_evaluations": cfg.search.max_evaluations,
        "bounds": bounds,
        "case": case.name,
        "case_file": case_path.display().to_string(),
        "target": cfg.target.describe(),
        "wake_mode": match case.params.wake.mode {
            WakeMode::Free => "free",
            WakeMode::Prescribed => "prescribed",
            WakeMode::Off => "off",
        },
        "morphing": case.morphing_name,
        "elements": case.params.solver.elements,
        "steps_per_cycle": case.steps_per_cycle,
        "cycles": case.cycles(),
        "wing": planform,
    });
    if let Some(b) = bat {
        v["bat_reference"] = json!({
            "species": "Cynopterus brachyotis (Hubel et al. 2010)",
            "mass_kg": BatReference::default().mass_kg,
            "speed_m_s": BatReference::default().speed,
            "span_m": BatReference::default().span,
            "wing_area_m2": BatReference::default().wing_area(),
            "frequency_hz": b.bat_frequency_hz,
            "stroke_amplitude_deg": b.bat_stroke_amplitude_deg,
            "tip_excursion_m": b.bat_tip_excursion_m,
            "strouhal": b.strouhal,
            "scaled_tip_excursion_m": b.tip_excursion_m,
            "humerus_amplitude_deg": b.flap_amplitude_deg,
            "fold_deg": b.fold_deg,
            "upstroke_feathering_deg": b.feather_deg,
            "upstroke_span_ratio": b.upstroke_span_ratio,
            "phase_lock_deg": b.phase_lock_deg,
        });
    }
    v
}

fn write_png(path: &Path, png: Result<Vec<u8>, wakegait_plot::PlotError>) -> Result<(), Failure> {
    let bytes = png.map_err(|e| Failure::Run(format!("figure {}: {e}", path.display())))?;
    write_atomic(path, &bytes).map_err(io_err(path))
}

/// The wake sheet as a mesh: quads between consecutive rows split in two triangles.
struct Sheet {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    /// Vertex circulations: the ring behind the point, its left neighbour's on the last
    /// column, the next row's where a row has none (the oldest row of a whole wake); None if
    /// the wake carries no circulations (an external target).
    gamma: Option<Vec<f64>>,
}

fn sheet(w: &WakeStructure) -> Sheet {
    let c = w.columns;
    let vertices = w.points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let mut triangles = Vec::new();
    for r in 1..w.rows {
        for j in 0..c - 1 {
            let (a, b) = (((r - 1) * c + j) as u32, (r * c + j) as u32);
            triangles.push([a, a + 1, b + 1]);
            triangles.push([a, b + 1, b]);
        }
    }
    let at = |k: usize| {
        w.gamma[k].or_else(|| (k % c == c - 1 && k > 0).then(|| w.gamma[k - 1]).flatten())
    };
    let gamma = (0..w.points.len())
        .map(|k| (k..w.points.len()).step_by(c).find_map(at))
        .collect();
    Sheet {
        vertices,
        triangles,
        gamma,
    }
}

fn tip_paths(w: &WakeStructure, color: [u8; 3]) -> Vec<Polyline> {
    let c = w.columns;
    [0, c - 1]
        .iter()
        .map(|&j| Polyline {
            points: (0..w.rows)
                .map(|r| {
                    let p = w.points[r * c + j];
                    [p.x, p.y, p.z]
                })
                .collect(),
            color,
            width_px: 2.0,
        })
        .collect()
}

fn wake_figure(
    dir: &Path,
    case: &Case,
    target: &WakeStructure,
    best: &WakeStructure,
    best_rec: &Record,
    space: &DesignSpace,
) -> Result<(), Failure> {
    let (ts, bs) = (sheet(target), sheet(best));
    let range = ts
        .gamma
        .iter()
        .chain(bs.gamma.iter())
        .flatten()
        .fold(0.0_f64, |a, &b| a.max(b.abs()))
        .max(1e-12);
    let mesh = |sh: &Sheet, fallback| SceneMesh {
        vertices: sh.vertices.clone(),
        triangles: sh.triangles.clone(),
        color: match &sh.gamma {
            Some(g) => MeshColor::PerVertexScalar {
                values: g.clone(),
                min: -range,
                max: range,
                colormap: Colormap::RdBu,
            },
            None => MeshColor::Uniform(fallback),
        },
        opacity: 0.9,
        ..Default::default()
    };
    let target_mesh = mesh(&ts, [150, 170, 200]);
    let best_mesh = mesh(&bs, [220, 170, 120]);
    let colorbar = (ts.gamma.is_some() || bs.gamma.is_some()).then(|| ColorbarSpec {
        label: "ring Γ [m²/s]".into(),
        min: -range,
        max: range,
        colormap: Colormap::RdBu,
    });
    let best_text = space
        .names()
        .iter()
        .zip(&best_rec.x)
        .map(|(n, v)| format!("{n} = {v:.4}"))
        .collect::<Vec<_>>()
        .join(", ");
    let mut images = Vec::new();
    let mut titles = Vec::new();
    for (az, el, view) in [
        (-130.0, 25.0, "oblique view"),
        (-90.0, 0.0, "side view from the right"),
    ] {
        // One camera for both panels, fitted to both wakes.
        let mut both = Scene {
            width: 900,
            height: 650,
            meshes: vec![target_mesh.clone(), best_mesh.clone()],
            colorbar: colorbar.clone(),
            ..Default::default()
        };
        both.fit_camera(az, el);
        let camera = if el == 0.0 {
            Camera {
                orthographic: true,
                ..both.camera
            }
        } else {
            both.camera
        };
        for (name, m, paths) in [
            ("target W_d", &target_mesh, tip_paths(target, [0, 0, 0])),
            ("best design W", &best_mesh, {
                let mut p = tip_paths(best, [0, 0, 0]);
                p.extend(tip_paths(target, [120, 120, 120]));
                p
            }),
        ] {
            let scene = Scene {
                width: 900,
                height: 650,
                camera,
                meshes: vec![m.clone()],
                polylines: paths,
                colorbar: colorbar.clone(),
                ..Default::default()
            };
            images.push(render_scene(&scene).map_err(|e| Failure::Run(format!("wake view: {e}")))?);
            titles.push(format!("{name}, {view}"));
        }
    }
    write_png(
        &dir.join("wake_comparison.png"),
        compose_grid(
            &images,
            2,
            &titles,
            &format!(
                "{}: target and best wake (RMS {:.3} mm; best {best_text}); tip paths black, target's grey on the right",
                case.name,
                best_rec.evaluation.cost().sqrt() * 1e3
            ),
        ),
    )
}

fn convergence_figure(
    dir: &Path,
    case: &Case,
    cfg: &DesignConfig,
    records: &[Record],
) -> Result<(), Failure> {
    let (mut xs, mut each, mut best) = (vec![], vec![], vec![]);
    let mut running = f64::INFINITY;
    for r in records {
        let c = r.evaluation.cost();
        running = running.min(c);
        xs.push((r.index + 1) as f64);
        each.push(if c.is_finite() {
            c.sqrt() * 1e3
        } else {
            f64::NAN
        });
        best.push(if running.is_finite() {
            running.sqrt() * 1e3
        } else {
            f64::NAN
        });
    }
    if !best.iter().any(|v| v.is_finite()) {
        return Ok(());
    }
    let chart = LineChart {
        title: format!(
            "{}: {} search, RMS distance to the target wake",
            case.name,
            cfg.search.method.name()
        ),
        panels: vec![Panel {
            x_label: "evaluation [-]".into(),
            y_label: "RMS [mm]".into(),
            series: vec![
                Series {
                    label: "each evaluation".into(),
                    x: xs.clone(),
                    y: each,
                    color: Some([170, 170, 170]),
                    width_px: Some(1.0),
                    ..Default::default()
                },
                Series {
                    label: "best so far".into(),
                    x: xs,
                    y: best,
                    color: Some([0, 114, 178]),
                    ..Default::default()
                },
            ],
            ..Default::default()
        }],
        ..Default::default()
    };
    write_png(&dir.join("convergence.png"), line_chart(&chart))
}

/// RMS \[mm\] over the first two variables of a grid (minimum over any further variables).
fn rms_map(
    dir: &Path,
    case: &Case,
    space: &DesignSpace,
    records: &[Record],
    best: &Record,
) -> Result<(), Failure> {
    let axis = |i: usize| {
        let mut v: Vec<f64> = records.iter().map(|r| r.x[i]).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let (x, y) = (axis(0), axis(1));
    if x.len() < 2 || y.len() < 2 {
        return Ok(());
    }
    let mut values = vec![f64::NAN; x.len() * y.len()];
    for r in records {
        let (Ok(i), Ok(j)) = (
            x.binary_search_by(|v| v.total_cmp(&r.x[0])),
            y.binary_search_by(|v| v.total_cmp(&r.x[1])),
        ) else {
            continue;
        };
        let c = r.evaluation.cost();
        if c.is_finite() {
            let v = &mut values[j * x.len() + i];
            *v = if v.is_nan() {
                c.sqrt() * 1e3
            } else {
                v.min(c.sqrt() * 1e3)
            };
        }
    }
    let bounds = space.bounds();
    let more = if space.dim() > 2 {
        " (minimum over the other variables)"
    } else {
        ""
    };
    // A log colour scale when the RMS spans more than a factor 3, so the valley stays visible.
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let log_scale = lo > 0.0 && hi / lo > 3.0;
    let hm = HeatMap {
        title: format!("{}: RMS distance to the target wake{more}", case.name),
        log_scale,
        x_label: bounds[0].variable.label(),
        y_label: bounds[1].variable.label(),
        colorbar_label: "RMS [mm]".into(),
        x,
        y,
        values,
        marker: Some((
            best.x[0],
            best.x[1],
            format!("best: {:.3} mm", best.evaluation.cost().sqrt() * 1e3),
        )),
        nan_label: "infeasible".into(),
        ..Default::default()
    };
    write_png(&dir.join("rms_map.png"), heat_map(&hm))
}
