//! `wakegait run`: validate every case first (nothing is written on invalid input), then
//! simulate each case and write its folder, then `summary.json` over all cases.

use std::path::Path;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Value, json};
use wakegait_core::simulation::{SimulationResult, simulate};
use wakegait_core::wake::{WakeMode, WakeStructure};
use wakegait_io::atomic::write_atomic;
use wakegait_io::config::{self, Case};
use wakegait_io::results;

use crate::Failure;
use crate::figures;
use crate::post;
use wakegait_core::field::FieldParams;
use wakegait_core::metrics::{self, vortex_strengths};

fn stage_bar(name: &str) -> ProgressBar {
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{prefix:>24} {spinner} {msg} ({elapsed})")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.set_prefix(name.to_string());
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    bar
}

pub fn run(case_file: Option<&Path>, out: &Path) -> Result<(), Failure> {
    let cases = match case_file {
        Some(p) => config::load_cases(p)?,
        None => config::parse_cases(config::DEFAULT_CASE_TOML)?,
    };
    run_cases(&cases, Some(out), true)?;
    Ok(())
}

/// One simulated case: its checked input, the result, the wake structure W of the last cycle
/// (`None` without a wake) and its `summary.json` entry.
pub struct CaseRun {
    pub case: Case,
    pub result: SimulationResult,
    pub wake: Option<WakeStructure>,
    pub summary: Value,
}

/// Simulates `cases` in order. With `out`, writes everything `wakegait run` writes (case
/// folders, figures, `summary.json`); without it writes nothing and skips the figures and
/// their post-processing (so `omega_x_100_volume_m3` is absent and `postprocessing_time_s` is
/// 0). `progress` shows the progress bars on stderr.
pub fn run_cases(
    cases: &[Case],
    out: Option<&Path>,
    progress: bool,
) -> Result<Vec<CaseRun>, Failure> {
    let mut runs = Vec::new();
    let mut summaries = Vec::new();
    let mut comparison = Vec::new();
    for (k, case) in cases.iter().enumerate() {
        let started = Instant::now();
        let mut case = case.clone();
        let figures_on = out.is_some() && case.output.figures;
        let phases = if figures_on && case.params.wake.mode != WakeMode::Off {
            post::figure_phases(&case)
        } else {
            vec![]
        };
        case.params
            .snapshot_steps
            .extend(phases.iter().map(|p| p.step));
        case.params.snapshot_steps.sort_unstable();
        case.params.snapshot_steps.dedup();
        let case = &case;
        let free = crate::trim::run_free(case)?;
        let result = match &free {
            Some((f, _)) => f.result.clone(),
            None => simulate_with_progress(case, k, cases.len(), progress)?,
        };
        let sim_time = started.elapsed().as_secs_f64();
        let wake = if case.params.wake.mode != WakeMode::Off {
            Some(
                wakegait_core::design::objective::wake_structure(
                    &case.params,
                    &result,
                    case.steps_per_cycle,
                )
                .map_err(Failure::simulation(format!("case \"{}\"", case.name)))?,
            )
        } else {
            None
        };
        let dir = out.map(|o| o.join(&case.name)).unwrap_or_default();
        if out.is_some() {
            results::write_case_tables(&dir, &result, wake.as_ref())
                .map_err(Failure::write(&dir))?;
            if case.params.wake.rollup.is_some() && case.params.wake.mode != WakeMode::Off {
                let v = wakegait_core::wake::rollup::last_cycle_vortices(
                    &result.final_wake,
                    &case.params.wake,
                    &result.final_wing.body_position,
                    case.steps_per_cycle,
                    result.final_wing.t,
                    result.time_step,
                );
                results::write_wake_vortices(&dir, &v).map_err(Failure::write(&dir))?;
            }
            if case.output.vtk && case.params.wake.mode != WakeMode::Off {
                results::write_vtk_series(
                    &dir.join("wake"),
                    &result,
                    &case.params.wake,
                    case.params.solver.time_step,
                )
                .map_err(Failure::write(&dir))?;
            }
        }
        let strengths = vortex_strengths(result.last_cycle(case.steps_per_cycle));
        let mut post_time = 0.0;
        if figures_on {
            let t = Instant::now();
            figures::write_case_figures(&dir.join("figures"), case, &result)?;
            if !phases.is_empty() {
                let bar = stage_bar(&case.name);
                let p = post::post_process(&dir, case, &result, &phases, |s| {
                    bar.set_message(s.to_string())
                })?;
                bar.finish_and_clear();
                comparison.push((
                    case.name.clone(),
                    p,
                    strengths.clone(),
                    result.last_cycle(case.steps_per_cycle).to_vec(),
                ));
            }
            post_time = t.elapsed().as_secs_f64();
        }
        let mut summary = results::case_summary(case, &result, started.elapsed().as_secs_f64());
        if let Some((f, extra)) = &free {
            if out.is_some() {
                crate::trim::write_free_outputs(&dir, case, f)?;
            }
            summary["free_flight"] = extra.clone();
        }
        let geometry = results::geometry_report(&case.name, &case.params)
            .map_err(Failure::simulation(format!("case \"{}\"", case.name)))?;
        summary["wing_crossing"] = geometry.wing_crossing;
        summary["uvlm_folded_rings"] = geometry.folded_rings;
        for w in geometry.warnings {
            eprintln!("{w}");
        }
        summary["simulation_time_s"] = json!(sim_time);
        summary["postprocessing_time_s"] = json!(post_time);
        summary["downstroke_vortex_strength"] = json!(strengths.downstroke);
        summary["upstroke_vortex_strength"] = json!(strengths.upstroke);
        summary["downstroke_vortex_sign"] = json!(strengths.downstroke_sign);
        summary["upstroke_vortex_sign"] = json!(strengths.upstroke_sign);
        if let Some(v) = half_stroke_volumes(case, &result, false)? {
            summary["downstroke_omega_x_volume_m3"] = v.0;
            summary["upstroke_omega_x_volume_m3"] = v.1;
        }
        if let Some(v) = half_stroke_volumes(case, &result, true)? {
            summary["downstroke_omega_x_volume_as_shed_m3"] = v.0;
            summary["upstroke_omega_x_volume_as_shed_m3"] = v.1;
        }
        summary["mean_downstroke_circulation"] = json!(strengths.mean_downstroke);
        summary["mean_upstroke_circulation"] = json!(strengths.mean_upstroke);
        summary["downstroke_fraction"] = json!(strengths.downstroke_fraction);
        summary["peak_positive_circulation"] = json!(strengths.peak_positive);
        summary["peak_negative_circulation"] = json!(strengths.peak_negative);
        if let Some((_, p, _, _)) = comparison.last().filter(|c| c.0 == case.name) {
            summary["omega_x_100_volume_m3"] = json!(p.omega_volume_100);
            summary["iso_fragment_share"] = crate::post::fragments_json(&p.iso_fragments);
            summary["iso_grid"] = crate::post::iso_grids_json(&p.iso_grids);
        }
        summaries.push(summary.clone());
        runs.push(CaseRun {
            case: case.clone(),
            result,
            wake,
            summary,
        });
    }
    let Some(out) = out else {
        return Ok(runs);
    };
    std::fs::create_dir_all(out).map_err(Failure::write(out))?;
    if comparison.len() > 1 {
        figures::write_comparison(out, &comparison)?;
    }
    let text = serde_json::to_string_pretty(&json!({ "cases": summaries }))
        .map_err(Failure::step("summary.json"))?;
    let path = out.join("summary.json");
    write_atomic(&path, text.as_bytes()).map_err(Failure::write(&path))?;
    eprintln!("wrote {} case(s) to {}", cases.len(), out.display());
    Ok(runs)
}

/// Volumes inside the ω_x iso-surfaces (the levels of [`post::ISO_LEVELS`]) of the vorticity
/// shed in each half-stroke of the last cycle, as `{"+100": m³, …}` objects (DESIGN.md §12; no
/// wake or no core: none).
fn half_stroke_volumes(
    case: &Case,
    result: &SimulationResult,
    as_shed: bool,
) -> Result<Option<(serde_json::Value, serde_json::Value)>, Failure> {
    if case.params.wake.mode == WakeMode::Off {
        return Ok(None);
    }
    let levels: Vec<f64> = post::ISO_LEVELS.iter().map(|l| l.0).collect();
    let Some(v) = metrics::half_stroke_volumes(
        result,
        case.steps_per_cycle,
        &case.params.wake,
        &levels,
        post::VOLUME_GRID_POINTS,
        FieldParams::for_core(case.params.wake.core)
            .vorticity
            .floor(),
        as_shed,
    )
    .map_err(Failure::step("half-stroke volumes"))?
    else {
        return Ok(None);
    };
    let obj = |vols: &[f64]| {
        let mut m = serde_json::Map::new();
        for (l, v) in levels.iter().zip(vols) {
            m.insert(format!("{l:+}"), json!(v));
        }
        serde_json::Value::Object(m)
    };
    Ok(Some((obj(&v.downstroke), obj(&v.upstroke))))
}

fn simulate_with_progress(
    case: &Case,
    index: usize,
    count: usize,
    progress: bool,
) -> Result<SimulationResult, Failure> {
    let bar = if progress {
        ProgressBar::new(case.params.solver.steps as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix:>24} [{bar:30}] {pos}/{len} steps {msg} ({elapsed})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(format!("({}/{}) {}", index + 1, count, case.name));
    let result = simulate(&case.params, &mut |p| {
        bar.set_position(p.step as u64);
        if p.step % 10 == 0 {
            bar.set_message(format!("{} wake points", p.wake_points));
        }
    });
    bar.finish_and_clear();
    result.map_err(Failure::simulation(format!("case {}", case.name)))
}
