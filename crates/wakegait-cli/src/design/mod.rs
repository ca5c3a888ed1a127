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
//!
//! Layout: this file holds the pipeline (validation, target, search with its progress bar and
//! the log observer); [`input`] checks the design case and the target's input; [`resume`]
//! reads the log back and checks the fingerprint (the log's
//! format and parser are [`wakegait_io::evaluations`], a library function the fuzz tests
//! drive); `report` writes `design.json` and the figures.

use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use wakegait_core::design::{
    self, BatReference, ColumnSpacing, Evaluation, Method, Observer, Record, ScaledBat,
};
use wakegait_core::simulation::CaseParams;
use wakegait_core::wake::WakeStructure;
use wakegait_io::atomic::{append_line_durable, write_atomic};
use wakegait_io::config::{self, Case};
use wakegait_io::design_config;
use wakegait_io::evaluations::{ParsedLog, log_header, log_text, record_line};
use wakegait_io::results::{geometry_report, wake_points_csv};

use crate::Failure;

pub mod input;
mod report;
pub mod resume;

pub use input::{DesignInputError, TargetInput, target_input};

const LOG: &str = "evaluations.csv";
const INPUT: &str = "design_input.json";

pub fn design(case_path: &Path, out: &Path, resume: bool) -> Result<(), Failure> {
    let started = Instant::now();
    // 1. Validation.
    let cases = config::load_cases(case_path)?;
    if cases.len() != 1 {
        return Err(DesignInputError::CaseCount {
            path: case_path.to_path_buf(),
            names: cases.iter().map(|c| c.name.clone()).collect(),
        }
        .into());
    }
    let case = &cases[0];
    let base_dir = case_path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let cfg = design_config::parse_design(case, base_dir)?;
    let spc = case.steps_per_cycle;
    if case.params.solver.steps < spc {
        return Err(DesignInputError::TooFewSteps {
            steps: case.params.solver.steps,
            steps_per_cycle: spc,
        }
        .into());
    }
    let columns = case.params.solver.elements + 1;
    let base = design_base(case);
    let target_input = target_input(&cfg.target)?;
    let log_path = out.join(LOG);
    let input_path = out.join(INPUT);
    let names = cfg.space.names();
    let resuming = resume && log_path.exists();
    let ParsedLog {
        records: known,
        torn,
    } = if resuming {
        resume::read_log(&log_path, &names)?
    } else {
        ParsedLog {
            records: Vec::new(),
            torn: false,
        }
    };
    let fingerprint = resume::fingerprint(&base, &names, &cfg.target, &target_input);
    if resuming {
        resume::check_fingerprint(&input_path, &log_path, &fingerprint)?;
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
    std::fs::create_dir_all(out).map_err(Failure::write(out))?;
    if !resuming {
        if log_path.exists() {
            eprintln!(
                "starting a new search: {} is replaced (use --resume to continue it)",
                log_path.display()
            );
        }
        write_atomic(&log_path, log_header(&names).as_bytes())
            .map_err(Failure::write(&log_path))?;
    } else if torn {
        // Rewrite without the torn tail so that new lines start on a line of their own.
        write_atomic(&log_path, log_text(&names, &known).as_bytes())
            .map_err(Failure::write(&log_path))?;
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
    write_json(&input_path, &input_json)?;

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
    let result = design::search(&cfg.space, &cfg.search, &evaluate, &known, &observer)?;
    let search_time = search_start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if let Some(e) = observer.error.into_inner().unwrap_or(None) {
        return Err(e);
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
        return Err(Failure::NoFeasibleDesign {
            evaluations: result.records.len(),
            first_reason: reason,
            log: log_path,
        });
    };

    // 5. Results.
    let best_params = cfg
        .space
        .apply(&base, &best.x)
        .map_err(Failure::BestDesign)?;
    let best_wake = wake_of(&best_params, spc).map_err(Failure::simulation("best design"))?;
    for (file, w) in [
        ("target_wake_points.csv", &target),
        ("best_wake_points.csv", &best_wake),
    ] {
        let p = out.join(file);
        write_atomic(&p, wake_points_csv(w).as_bytes()).map_err(Failure::write(&p))?;
    }
    let figures = out.join("figures");
    std::fs::create_dir_all(&figures).map_err(Failure::write(&figures))?;
    let rms_mm = best.evaluation.cost().sqrt() * 1e3;
    report::wake_figure(&figures, case, &target, &best_wake, &best, &cfg.space)?;
    report::convergence_figure(&figures, case, &cfg, &result.records)?;
    if matches!(cfg.search.method, Method::Grid(_)) && cfg.space.dim() >= 2 {
        report::rms_map(&figures, case, &cfg.space, &result.records, &best)?;
    }
    // Where the best design's wings cross and its UVLM rings fold (uvlm::wing_crossing,
    // uvlm::folded_rings; design.json and warnings).
    let geometry = geometry_report(&format!("{} (best design)", case.name), &best_params)
        .map_err(Failure::simulation("best design"))?;
    for w in &geometry.warnings {
        eprintln!("{w}");
    }
    let mut summary = report::design_json(
        case,
        case_path,
        &cfg,
        &result,
        &best,
        &best_params,
        bat.as_ref(),
        [started.elapsed().as_secs_f64(), search_time, target_time],
    );
    summary["best_wing_crossing"] = geometry.wing_crossing;
    summary["best_uvlm_folded_rings"] = geometry.folded_rings;
    write_json(&out.join("design.json"), &summary)?;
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

/// Writes `value` as pretty-printed JSON, atomically.
fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(value).map_err(Failure::step("JSON"))?;
    write_atomic(path, text.as_bytes()).map_err(Failure::write(path))
}

/// The case as the design evaluates it: no snapshots, no added mass (it changes the loads, not
/// the circulation or the wake).
pub fn design_base(case: &Case) -> CaseParams {
    let mut base = case.params.clone();
    base.snapshot_steps.clear();
    base.aero.added_mass = false;
    base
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
        .map_err(Failure::Param)?;
    // W has one row per wake time step: steps per cycle / shed interval rows.
    let rows = spc / base.wake.shed_interval.max(1);
    let resample = |w: &WakeStructure, spacing| {
        design::resample(w, spacing, rows, columns, gap_fraction).map_err(Failure::Design)
    };
    match input {
        TargetInput::Points(w, spacing) => Ok((resample(&w, spacing)?, None)),
        TargetInput::Case(t) => {
            eprintln!("simulating the target case \"{}\"", t.name);
            let mut p = t.params.clone();
            p.snapshot_steps.clear();
            p.aero.added_mass = false;
            let w = wake_of(&p, t.steps_per_cycle)
                .map_err(Failure::simulation(format!("target case \"{}\"", t.name)))?;
            Ok((resample(&w, ColumnSpacing::Cosine)?, None))
        }
        TargetInput::Bat => {
            let bat = BatReference::default().scaled(base)?;
            eprintln!(
                "simulating the bat reference (St = {:.3}, humerus amplitude {:.2} deg, fold {:.2} deg)",
                bat.strouhal, bat.flap_amplitude_deg, bat.fold_deg
            );
            let w = wake_of(&bat.params, spc).map_err(Failure::simulation("bat reference"))?;
            Ok((resample(&w, ColumnSpacing::Cosine)?, Some(bat)))
        }
    }
}

/// Appends every finished evaluation to the log and drives the progress bar.
struct LogObserver<'a> {
    path: &'a Path,
    bar: ProgressBar,
    best: Mutex<f64>,
    error: Mutex<Option<Failure>>,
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
        if let Err(source) = append_line_durable(self.path, &record_line(r))
            && let Ok(mut slot) = self.error.lock()
            && slot.is_none()
        {
            *slot = Some(Failure::Io {
                action: "append to",
                path: self.path.to_path_buf(),
                source,
            });
        }
        self.progress(r);
    }
    fn reused(&self, r: &Record) {
        self.progress(r);
    }
}
