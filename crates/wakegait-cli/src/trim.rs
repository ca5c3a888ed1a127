//! `wakegait trim CASE.toml [--out DIR]` and free-flight runs (DESIGN.md §8): trim per case
//! (`trim.json`), and for `flight.dynamics = "free"` the coupled run with the primer fixed or
//! set by the reference governor, `trajectory.csv` and `figures/trajectory.png`.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::{Value, json};
use wakegait_core::dynamics::{FlightDynamics, FreeFlightResult, PRIMER_NAMES, simulate_free};
use wakegait_core::governor::{Governor, GovernorParams, TrimModel};
use wakegait_core::trim::{TrimParams, TrimResult, trim};
use wakegait_io::atomic::write_atomic;
use wakegait_io::config::{self, Case};
use wakegait_plot::{LineChart, Panel, Series, line_chart};

use crate::Failure;

/// Body pitch bounds of the trim search \[deg\].
const TRIM_PITCH_BOUNDS_DEG: (f64, f64) = (-45.0, 60.0);
/// Residual tolerance of the trim per component (m/s², m/s², 1/s²).
const TRIM_TOLERANCE: f64 = 1e-4;

fn run_err(case: &Case) -> impl FnOnce(wakegait_core::simulation::SimError) -> Failure {
    Failure::simulation(format!("case {}", case.name))
}

/// Evaluation grid of the trim: the case's steps per cycle and cycles (at least 3, so the
/// Wagner lag states have settled into the periodic motion).
fn trim_grid(case: &Case) -> (usize, usize) {
    (
        case.steps_per_cycle,
        (case.cycles().round() as usize).max(3),
    )
}

/// The trim of one case at its speed.
pub fn trim_case(case: &Case) -> Result<TrimResult, Failure> {
    let fm = &case.flight_model;
    let (steps_per_cycle, cycles) = trim_grid(case);
    let params = TrimParams {
        pitch_bounds: (
            TRIM_PITCH_BOUNDS_DEG.0.to_radians(),
            TRIM_PITCH_BOUNDS_DEG.1.to_radians(),
        ),
        primer_lower: fm.primer_lower,
        primer_upper: fm.primer_upper,
        tolerance: TRIM_TOLERANCE,
        max_iterations: 30,
        steps_per_cycle,
        cycles,
    };
    trim(
        &case.params,
        &fm.free.mass,
        fm.free.gravity,
        &fm.free.primer,
        case.params.body.pitch,
        &params,
    )
    .map_err(run_err(case))
}

fn trim_json(case: &Case, t: &TrimResult) -> Value {
    json!({
        "name": case.name,
        "trimmed": t.trimmed,
        "speed_mps": case.params.body.speed,
        "primer": {
            "frequency_hz": t.primer.frequency,
            "amplitude_scale": t.primer.amplitude_scale,
            "sweep_offset_deg": t.primer.sweep_offset.to_degrees(),
        },
        "body_pitch_deg": t.body_pitch.to_degrees(),
        "residual_acceleration_mps2": t.residual,
        "mean_lift_N": t.mean_lift,
        "mean_thrust_N": t.mean_thrust,
        "weight_N": t.weight,
        "max_lift_N": t.max_lift,
        "evaluations": t.evaluations,
        "reason": t.reason,
    })
}

/// `wakegait trim`: one `trim.json` per case; exit 0 also when there is no trim.
pub fn trim_command(path: &Path, out: &Path) -> Result<(), Failure> {
    let cases = config::load_cases(path)?;
    for case in &cases {
        let t = trim_case(case)?;
        let dir = out.join(&case.name);
        std::fs::create_dir_all(&dir).map_err(Failure::create(&dir))?;
        let text = serde_json::to_string_pretty(&trim_json(case, &t))
            .map_err(Failure::step("trim.json"))?;
        let file = dir.join("trim.json");
        write_atomic(&file, text.as_bytes()).map_err(Failure::write(&file))?;
        if t.trimmed {
            println!(
                "{}: trimmed at {:.2} m/s: frequency {:.3} Hz, amplitude scale {:.3}, sweep offset {:.2} deg, body pitch {:.2} deg (residual {:.1e}, {:.1e} m/s², {:.1e} 1/s²)",
                case.name,
                case.params.body.speed,
                t.primer.frequency,
                t.primer.amplitude_scale,
                t.primer.sweep_offset.to_degrees(),
                t.body_pitch.to_degrees(),
                t.residual[0],
                t.residual[1],
                t.residual[2]
            );
        } else {
            println!(
                "{}: no trim at {:.2} m/s: {}",
                case.name, case.params.body.speed, t.reason
            );
        }
    }
    eprintln!(
        "wrote trim.json for {} case(s) to {}",
        cases.len(),
        out.display()
    );
    Ok(())
}

/// The free-flight run of a case with `flight.dynamics = "free"` (None otherwise). With the
/// governor the trim is computed first and the run starts from the trim primer.
pub fn run_free(case: &Case) -> Result<Option<(FreeFlightResult, Value)>, Failure> {
    let fm = &case.flight_model;
    if fm.dynamics != FlightDynamics::Free {
        return Ok(None);
    }
    let mut free = fm.free.clone();
    let mut extra = json!({ "dynamics": "free" });
    let result = match &fm.governor {
        None => simulate_free(&case.params, &free, &mut |c| c.primer, &mut |_| {})
            .map_err(run_err(case))?,
        Some(g) => {
            let t = trim_case(case)?;
            if !t.trimmed {
                return Err(Failure::NotTrimmed {
                    case: case.name.clone(),
                    reason: t.reason.to_string(),
                });
            }
            let model = TrimModel::from_trim(
                &case.params,
                &fm.free.mass,
                fm.free.gravity,
                &t,
                trim_grid(case),
            )
            .map_err(run_err(case))?;
            let mut gov = Governor::new(
                GovernorParams {
                    pitch_band: g.pitch_band,
                    sink_band: g.sink_band,
                    lower: fm.primer_lower,
                    upper: fm.primer_upper,
                    horizon_cycles: g.horizon_cycles,
                    tightening: g.tightening,
                },
                model,
            );
            free.primer = t.primer;
            let r = simulate_free(&case.params, &free, &mut |c| gov.update(c), &mut |_| {})
                .map_err(run_err(case))?;
            extra["trim"] = trim_json(case, &t);
            extra["governor_decisions_infeasible"] = json!(gov.log.iter().filter(|d| !d.2).count());
            r
        }
    };
    let tr = &result.trajectory;
    let pitch: Vec<f64> = tr.iter().map(|s| s.euler[1].to_degrees()).collect();
    let sink: Vec<f64> = tr.iter().map(|s| -s.body.velocity.z).collect();
    let fold = |v: &[f64], f: fn(f64, f64) -> f64, init: f64| v.iter().copied().fold(init, f);
    extra["pitch_range_deg"] = json!([
        fold(&pitch, f64::min, f64::INFINITY),
        fold(&pitch, f64::max, f64::NEG_INFINITY)
    ]);
    extra["sink_rate_range_mps"] = json!([
        fold(&sink, f64::min, f64::INFINITY),
        fold(&sink, f64::max, f64::NEG_INFINITY)
    ]);
    if let Some(last) = tr.last() {
        extra["final_position_m"] = json!([
            last.body.position.x,
            last.body.position.y,
            last.body.position.z
        ]);
    }
    Ok(Some((result, extra)))
}

/// `trajectory.csv`: `t,x,y,z,roll_deg,pitch_deg,yaw_deg,u,v,w,p,q,r` then the primer.
pub fn trajectory_csv(r: &FreeFlightResult) -> String {
    let mut s = String::from("t,x,y,z,roll_deg,pitch_deg,yaw_deg,u,v,w,p,q,r");
    for n in PRIMER_NAMES {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for p in &r.trajectory {
        let b = &p.body;
        let vb = b.attitude.transpose() * b.velocity;
        let w = b.angular_velocity;
        let pr = p.primer;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            p.t,
            b.position.x,
            b.position.y,
            b.position.z,
            p.euler[0].to_degrees(),
            p.euler[1].to_degrees(),
            p.euler[2].to_degrees(),
            vb.x,
            vb.y,
            vb.z,
            w.x,
            w.y,
            w.z,
            pr.frequency,
            pr.amplitude_scale,
            pr.sweep_offset.to_degrees()
        );
    }
    s
}

/// Writes `trajectory.csv` and `figures/trajectory.png` (height, attitude, primer over time).
pub fn write_free_outputs(dir: &Path, case: &Case, r: &FreeFlightResult) -> Result<(), Failure> {
    let io = Failure::write;
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let file = dir.join("trajectory.csv");
    write_atomic(&file, trajectory_csv(r).as_bytes()).map_err(io(&file))?;
    if !case.output.figures {
        return Ok(());
    }
    let t: Vec<f64> = r.trajectory.iter().map(|s| s.t).collect();
    let col = |f: &dyn Fn(&wakegait_core::dynamics::TrajectorySample) -> f64| -> Vec<f64> {
        r.trajectory.iter().map(f).collect()
    };
    let panel = |label: &str, series: Vec<Series>| Panel {
        x_label: "t [s]".into(),
        y_label: label.into(),
        series,
        ..Default::default()
    };
    let mut panels = vec![
        panel(
            "height z [m]",
            vec![Series::new("z", t.clone(), col(&|s| s.body.position.z))],
        ),
        panel(
            "attitude [deg]",
            vec![
                Series::new("roll", t.clone(), col(&|s| s.euler[0].to_degrees())),
                Series::new("pitch", t.clone(), col(&|s| s.euler[1].to_degrees())),
                Series::new("yaw", t.clone(), col(&|s| s.euler[2].to_degrees())),
            ],
        ),
        panel(
            "velocity [m/s]",
            vec![
                Series::new("forward ẋ", t.clone(), col(&|s| s.body.velocity.x)),
                Series::new("sink −ż", t.clone(), col(&|s| -s.body.velocity.z)),
            ],
        ),
        panel(
            "primer frequency [Hz]",
            vec![Series::new("f", t.clone(), col(&|s| s.primer.frequency))],
        ),
        panel(
            "primer sweep offset [deg]",
            vec![Series::new(
                "Δψ",
                t.clone(),
                col(&|s| s.primer.sweep_offset.to_degrees()),
            )],
        ),
    ];
    if let Some(g) = &case.flight_model.governor {
        panels[1].hlines = vec![
            (g.pitch_band.0.to_degrees(), "pitch band".into()),
            (g.pitch_band.1.to_degrees(), String::new()),
        ];
        panels[2].hlines = vec![
            (g.sink_band.0, "sink band".into()),
            (g.sink_band.1, String::new()),
        ];
    }
    let chart = LineChart {
        title: format!("{}: free flight", case.name),
        height: 1400,
        panels,
        ..Default::default()
    };
    let figs = dir.join("figures");
    std::fs::create_dir_all(&figs).map_err(io(&figs))?;
    let png = line_chart(&chart).map_err(Failure::figure("figure trajectory.png"))?;
    let file = figs.join("trajectory.png");
    write_atomic(&file, &png).map_err(io(&file))
}
