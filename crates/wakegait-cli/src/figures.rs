//! The PNG figures of a case: turns simulation results into the plot crate's plain inputs and
//! writes the files atomically.

use std::f64::consts::PI;
use std::path::Path;

use wakegait_core::metrics::HalfStroke;
use wakegait_core::simulation::SimulationResult;
use wakegait_io::atomic::write_atomic;
use wakegait_io::config::Case;
use wakegait_plot::{LineChart, Panel, Series, line_chart};

use crate::Failure;

fn write_png(path: &Path, png: Result<Vec<u8>, wakegait_plot::PlotError>) -> Result<(), Failure> {
    let bytes = png.map_err(Failure::figure(format!("figure {}", path.display())))?;
    write_atomic(path, &bytes).map_err(Failure::write(path))
}

/// Phase of the last cycle as a fraction t/T ∈ [0, 1] for each record of it.
fn cycle_fraction(case: &Case, r: &SimulationResult) -> Vec<f64> {
    let period = 1.0 / case.params.gait.frequency;
    let last = r.last_cycle(case.steps_per_cycle);
    let t0 = last.first().map(|x| x.t).unwrap_or(0.0) - r.time_step;
    last.iter().map(|x| (x.t - t0) / period).collect()
}

/// Intervals of the last cycle in the downstroke ([`HalfStroke`]: the left tip moves down), as
/// t/T.
fn downstrokes(case: &Case, r: &SimulationResult) -> Vec<(f64, f64)> {
    let x = cycle_fraction(case, r);
    let last = r.last_cycle(case.steps_per_cycle);
    let mut out = vec![];
    let mut start = None;
    for (k, rec) in last.iter().enumerate() {
        let down = HalfStroke::of(rec) == HalfStroke::Down;
        match (down, start) {
            (true, None) => start = Some(x[k]),
            (false, Some(s)) => {
                out.push((s, x[k]));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(&e)) = (start, x.last()) {
        out.push((s, e));
    }
    out
}

pub fn write_case_figures(dir: &Path, case: &Case, r: &SimulationResult) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(Failure::create(dir))?;
    let last = r.last_cycle(case.steps_per_cycle);
    let x = cycle_fraction(case, r);
    let lift: Vec<f64> = last.iter().map(|s| s.force.z).collect();
    let thrust: Vec<f64> = last.iter().map(|s| s.force.x).collect();
    // Cycle means from the core (the F̄ of summary.json's mean_lift_N / mean_thrust_N).
    let mean = r.mean_force_last_cycle(case.steps_per_cycle);
    let shade = downstrokes(case, r);
    let panel = |label: &str, y: Vec<f64>, m: f64, color: [u8; 3]| Panel {
        x_label: "t/T (last cycle) [-]".into(),
        y_label: label.into(),
        series: vec![Series {
            label: String::new(),
            x: x.clone(),
            y,
            color: Some(color),
            ..Default::default()
        }],
        hlines: vec![(m, format!("cycle mean {m:.4} N"))],
        shade: shade.clone(),
        shade_label: "downstroke".into(),
        x_range: Some((0.0, 1.0)),
        ..Default::default()
    };
    let chart = LineChart {
        title: format!("{}: forces over the last gait cycle", case.name),
        panels: vec![
            panel("lift [N]", lift, mean.z, [0, 114, 178]),
            panel("thrust [N]", thrust, mean.x, [213, 94, 0]),
        ],
        ..Default::default()
    };
    write_png(&dir.join("forces.png"), line_chart(&chart))?;

    // Γ(s) over the span at eight phases of the last cycle.
    let mut series = vec![];
    let spc = case.steps_per_cycle;
    for k in 0..8 {
        let idx = (k * spc / 8).min(last.len().saturating_sub(1));
        let rec = &last[idx];
        let phase_deg = (rec.phase.rem_euclid(2.0 * PI)).to_degrees();
        series.push(Series {
            label: format!("phase {phase_deg:.0}°"),
            x: r.elements.s.clone(),
            y: rec.gamma.clone(),
            ..Default::default()
        });
    }
    let chart = LineChart {
        title: format!("{}: circulation over the span", case.name),
        panels: vec![Panel {
            x_label: "arc length s (right tip < 0 < left tip) [m]".into(),
            y_label: "Γ [m²/s]".into(),
            series,
            hlines: vec![(0.0, String::new())],
            ..Default::default()
        }],
        ..Default::default()
    };
    write_png(&dir.join("circulation.png"), line_chart(&chart))?;
    Ok(())
}

/// One case's contribution to the comparison figure.
pub type Compared = (
    String,
    crate::post::CasePost,
    wakegait_core::metrics::VortexStrengths,
    Vec<wakegait_core::simulation::StepRecord>,
);

/// `DIR/comparison.png`: the shed vortex strength over the last cycle for every case, and
/// `DIR/comparison_wakes.png`: the iso-surface views of all cases side by side.
pub fn write_comparison(out: &Path, cases: &[Compared]) -> Result<(), Failure> {
    let mut series = vec![];
    for (name, _, s, records) in cases {
        let n = records.len().max(1) as f64;
        series.push(Series {
            label: format!(
                "{name} (down {:.3}, up {:.3} m²/s)",
                s.downstroke, s.upstroke
            ),
            x: (0..records.len()).map(|k| (k + 1) as f64 / n).collect(),
            y: s.peak_per_step.clone(),
            ..Default::default()
        });
    }
    let chart = LineChart {
        title: "shed vortex strength: spanwise peak |Γ| over the last cycle".into(),
        panels: vec![Panel {
            x_label: "t/T (last cycle) [-]".into(),
            y_label: "max over span |Γ| [m²/s]".into(),
            series,
            x_range: Some((0.0, 1.0)),
            ..Default::default()
        }],
        ..Default::default()
    };
    write_png(&out.join("comparison.png"), line_chart(&chart))?;
    let mut images = vec![];
    let mut titles = vec![];
    for (name, post, _, _) in cases {
        for (k, v) in post.iso_views.iter().enumerate() {
            images.push(v.clone());
            titles.push(format!("{name} ({})", k + 1));
        }
    }
    let columns = cases
        .first()
        .map(|c| c.1.iso_views.len())
        .unwrap_or(1)
        .max(1);
    if !images.is_empty() {
        write_png(
            &out.join("comparison_wakes.png"),
            wakegait_plot::compose_grid(
                &images,
                columns,
                &titles,
                "ω_x iso-surfaces (red +300, magenta +100, blue −300, cyan −100 1/s): one row per case",
            ),
        )?;
    }
    Ok(())
}
