//! What `wakegait design` writes after its search (DESIGN.md §9, §11): `design.json` (the best
//! design, the search's counts and times, the case and, for the bat reference, its numbers)
//! and the figures in `DIR/figures/`: `wake_comparison.png` (target and best wake side by side,
//! oblique and side views), `convergence.png` and, for a grid, `rms_map.png`.

use std::path::Path;

use serde_json::{Value, json};
use wakegait_core::design::{self, BatReference, DesignSpace, Evaluation, Record, ScaledBat};
use wakegait_core::geometry::{Planform, Wing};
use wakegait_core::simulation::CaseParams;
use wakegait_core::wake::{WakeMode, WakeStructure};
use wakegait_io::atomic::write_atomic;
use wakegait_io::config::Case;
use wakegait_io::design_config::DesignConfig;
use wakegait_plot::{
    Camera, ColorbarSpec, Colormap, HeatMap, LineChart, MeshColor, Panel, Polyline, Scene,
    SceneMesh, Series, compose_grid, heat_map, line_chart, render_scene,
};

use crate::Failure;

#[allow(clippy::too_many_arguments)]
pub(super) fn design_json(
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
    let bytes = png.map_err(Failure::figure(format!("figure {}", path.display())))?;
    write_atomic(path, &bytes).map_err(Failure::write(path))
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

pub(super) fn wake_figure(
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
            images.push(render_scene(&scene).map_err(Failure::figure("wake view"))?);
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

pub(super) fn convergence_figure(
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
pub(super) fn rms_map(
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
