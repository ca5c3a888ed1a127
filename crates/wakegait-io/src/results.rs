//! Result files of a case (DESIGN.md §11): `forces.csv`, `circulation.csv`, `kinematics.csv`,
//! `wake_points.csv` and the per-case part of `summary.json`. Text is built in memory and
//! written atomically; column names are a contract (columns may be added, not renamed).

use std::fmt::Write as _;
use std::path::Path;

use serde_json::{Value, json};
use wakegait_core::geometry::Planform;
use wakegait_core::metrics::cycle_loads;
use wakegait_core::simulation::SimulationResult;
use wakegait_core::wake::WakeStructure;

use crate::atomic::write_atomic;
use crate::config::Case;

/// `t,fx,fy,fz,mx,my,mz,lift,thrust` [s, N, N·m], one row per step.
pub fn forces_csv(r: &SimulationResult) -> String {
    let mut s = String::from("t,fx,fy,fz,mx,my,mz,lift,thrust\n");
    for rec in &r.records {
        let (f, m) = (rec.force, rec.moment);
        let _ = writeln!(
            s,
            "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
            rec.t, f.x, f.y, f.z, m.x, m.y, m.z, f.z, f.x
        );
    }
    s
}

/// `t,element,s,gamma,lift_coefficient` [s, -, m, m²/s, -].
pub fn circulation_csv(r: &SimulationResult) -> String {
    let mut s = String::from("t,element,s,gamma,lift_coefficient\n");
    for rec in &r.records {
        for (i, g) in rec.gamma.iter().enumerate() {
            let _ = writeln!(
                s,
                "{:.9e},{i},{:.9e},{:.9e},{:.9e}",
                rec.t, r.elements.s[i], g, rec.lift_coefficient[i]
            );
        }
    }
    s
}

/// `t,phase_deg,humerus_deg,radius_deg,sweep_deg,pitch_deg` of the left wing, `tip_x,tip_y,tip_z`
/// (the left wing tip's quarter chord in the body frame \[m\]), plus the right wing's angles
/// (`right_*`).
pub fn kinematics_csv(r: &SimulationResult) -> String {
    let mut s = String::from(
        "t,phase_deg,humerus_deg,radius_deg,sweep_deg,pitch_deg,tip_x,tip_y,tip_z,right_humerus_deg,right_radius_deg,right_sweep_deg,right_pitch_deg\n",
    );
    for rec in &r.records {
        let (l, q) = (rec.left, rec.right);
        let _ = writeln!(
            s,
            "{:.9e},{:.6},{:.6},{:.6},{:.6},{:.6},{:.9e},{:.9e},{:.9e},{:.6},{:.6},{:.6},{:.6}",
            rec.t,
            rec.phase.to_degrees(),
            l.humerus.to_degrees(),
            l.radius.to_degrees(),
            l.sweep.to_degrees(),
            l.pitch.to_degrees(),
            rec.left_tip.x,
            rec.left_tip.y,
            rec.left_tip.z,
            q.humerus.to_degrees(),
            q.radius.to_degrees(),
            q.sweep.to_degrees(),
            q.pitch.to_degrees()
        );
    }
    s
}

/// `row,col,x,y,z,gamma` of the wake structure W (gamma empty where no ring is behind).
pub fn wake_points_csv(w: &WakeStructure) -> String {
    let mut s = String::from("row,col,x,y,z,gamma\n");
    for r in 0..w.rows {
        for c in 0..w.columns {
            let k = r * w.columns + c;
            let p = w.points[k];
            let g = w.gamma[k].map(|g| format!("{g:.9e}")).unwrap_or_default();
            let _ = writeln!(s, "{r},{c},{:.9e},{:.9e},{:.9e},{g}", p.x, p.y, p.z);
        }
    }
    s
}

/// `row,vortex,kind,x,y,z,gamma,core_radius` of the rolled-up vortex nodes of the last cycle
/// (row = shedding step; positions relative to the body origin, as in `wake_points.csv`).
pub fn wake_vortices_csv(v: &[wakegait_core::wake::rollup::WakeVortex]) -> String {
    let mut s = String::from("row,vortex,kind,x,y,z,gamma,core_radius\n");
    for w in v {
        let p = w.position;
        let _ = writeln!(
            s,
            "{},{},{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
            w.shed_step,
            w.vortex,
            w.kind.name(),
            p.x,
            p.y,
            p.z,
            w.gamma,
            w.core_radius
        );
    }
    s
}

/// Writes `wake_vortices.csv` into `dir` (atomically, as the other tables).
pub fn write_wake_vortices(
    dir: &Path,
    v: &[wakegait_core::wake::rollup::WakeVortex],
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    write_atomic(
        &dir.join("wake_vortices.csv"),
        wake_vortices_csv(v).as_bytes(),
    )
}

/// The summary entry of one case: the contract keys plus the run's facts.
pub fn case_summary(case: &Case, r: &SimulationResult, wall_time_s: f64) -> Value {
    // DESIGN.md §12: cycle-mean loads, coefficients and power, computed by the core
    // (η and L̄/P̄ are null when P̄ ≤ 0, e.g. a wing extracting energy from the air).
    let loads = cycle_loads(
        r,
        case.steps_per_cycle,
        case.params.aero.density,
        case.params.body.speed,
    );
    let mean = loads.force;
    let (planform, c_p, sweep_deg) = match case.params.wing.planform {
        Planform::Armwing {
            proximal_chord,
            distal_sweep,
        } => ("armwing", proximal_chord, distal_sweep.to_degrees()),
        Planform::Rectangular => ("rectangular", r.wing.proximal_chord, 0.0),
        Planform::Elliptic => ("elliptic", r.wing.proximal_chord, 0.0),
    };
    json!({
        "name": case.name,
        "reference_area_m2": loads.reference_area,
        "mean_lift_N": mean.z,
        "mean_thrust_N": mean.x,
        "mean_side_force_N": mean.y,
        "mean_lift_coefficient": loads.lift_coefficient,
        "mean_aero_power_W": loads.power,
        "propulsive_efficiency": loads.propulsive_efficiency,
        "lift_per_power_N_per_W": loads.lift_per_power,
        "mean_thrust_coefficient": loads.thrust_coefficient,
        "elements": r.elements.n,
        "steps": r.records.len() - 1,
        "steps_per_cycle": case.steps_per_cycle,
        "cycles": case.cycles(),
        "time_step_s": r.time_step,
        "ullt_integrator": wakegait_core::integrator::SCHEME,
        "morphing": case.morphing_name,
        "planform": planform,
        "proximal_chord_m": c_p,
        "tip_chord_m": r.wing.tip_chord,
        "distal_sweep_deg": sweep_deg,
        "wake_points": r.final_wake.points.len(),
        "wall_time_s": wall_time_s,
    })
}

/// `summary.json`'s `wing_crossing`: null, or where the two wings pass through each other
/// ([`wakegait_core::uvlm::wing_crossing`]; phases in degrees as everywhere at the interface),
/// with the deepest point of the arm and of the hand wings (null where they do not cross).
fn wing_crossing_json(c: Option<&wakegait_core::uvlm::WingCrossing>) -> Value {
    let point = |p: &Option<wakegait_core::uvlm::CrossingPoint>| match p {
        None => Value::Null,
        Some(p) => json!({
            "depth_m": p.depth,
            "time_s": p.time,
            "span_position_m": p.section.r,
            "side": side_name(p.section.side),
            "edge": if p.trailing_edge { "trailing" } else { "leading" },
        }),
    };
    match c {
        None => Value::Null,
        Some(c) => json!({
            "steps": c.steps,
            "first_phase_deg": c.first_phase.to_degrees(),
            "last_phase_deg": c.last_phase.to_degrees(),
            "arm_wings": point(&c.arm),
            "hand_wings": point(&c.hand),
        }),
    }
}

fn side_name(s: wakegait_core::geometry::Side) -> &'static str {
    match s {
        wakegait_core::geometry::Side::Left => "left",
        wakegait_core::geometry::Side::Right => "right",
    }
}

/// What the kinematics alone tell about a case's surfaces, as `run`, `check` and `design`
/// report it: the wing crossing ([`wakegait_core::uvlm::wing_crossing`]) and the UVLM's folded
/// rings ([`wakegait_core::uvlm::folded_rings`]) as `summary.json` entries, and the warnings
/// the CLI prints for case `case`.
pub struct GeometryReport {
    /// `wing_crossing` (`wing_crossing_json`).
    pub wing_crossing: Value,
    /// `uvlm_folded_rings` (`folded_rings_json`; null for the lifting line).
    pub folded_rings: Value,
    /// The warnings, each a line for stderr.
    pub warnings: Vec<String>,
}

/// The [`GeometryReport`] of `params` for case `case`.
pub fn geometry_report(
    case: &str,
    params: &wakegait_core::simulation::CaseParams,
) -> Result<GeometryReport, wakegait_core::simulation::SimError> {
    let c = wakegait_core::uvlm::wing_crossing(params)?;
    let f = wakegait_core::uvlm::folded_rings(params)?;
    let uvlm = matches!(params.aero.model, wakegait_core::aero::AeroModel::Uvlm(_));
    Ok(GeometryReport {
        wing_crossing: wing_crossing_json(c.as_ref()),
        folded_rings: folded_rings_json(f.as_ref()),
        warnings: [
            wing_crossing_warning(case, c.as_ref(), uvlm),
            f.as_ref().map(|f| folded_rings_warning(case, f)),
        ]
        .into_iter()
        .flatten()
        .collect(),
    })
}

/// `summary.json`'s `uvlm_folded_rings`: null, or the output steps at which a ring of the
/// UVLM's lattice folds over its own collocation point ([`wakegait_core::uvlm::folded_rings`]),
/// their phase span in degrees and the deepest fold.
fn folded_rings_json(f: Option<&wakegait_core::uvlm::RingFolds>) -> Value {
    match f {
        None => Value::Null,
        Some(f) => json!({
            "steps": f.steps,
            "first_phase_deg": f.first_phase.to_degrees(),
            "last_phase_deg": f.last_phase.to_degrees(),
            "deepest": {
                "depth_m": f.deepest.depth,
                "time_s": f.deepest.time,
                "chordwise_panel": f.deepest.panel,
                "strip": f.deepest.strip,
                "strip_width_m": f.deepest.strip_width,
                "segment": segment_name(f.deepest.section.segment),
                "side": side_name(f.deepest.section.side),
                "span_position_m": f.deepest.section.r,
            },
        }),
    }
}

fn segment_name(s: wakegait_core::geometry::Segment) -> &'static str {
    match s {
        wakegait_core::geometry::Segment::Body => "body",
        wakegait_core::geometry::Segment::Proximal => "arm",
        wakegait_core::geometry::Segment::Distal => "hand",
    }
}

/// The warning the CLI prints for folded rings.
fn folded_rings_warning(case: &str, f: &wakegait_core::uvlm::RingFolds) -> String {
    let d = &f.deepest;
    format!(
        "warning: case \"{case}\": UVLM rings fold over their own collocation points at phase \
         {:.0}°–{:.0}° ({} steps; deepest {:.1} mm outside its ring at t = {:.3} s, chordwise \
         panel {} (0 at the leading edge) of the {} strip {:.1} mm wide at {:.3} m on the {} side): \
         the influence matrix \
         is near-singular there and the UVLM's loads at those steps are not to be trusted \
         (summary.json \"uvlm_folded_rings\", README \"UVLM\")",
        f.first_phase.to_degrees(),
        f.last_phase.to_degrees(),
        f.steps,
        d.depth * 1e3,
        d.time,
        d.panel,
        segment_name(d.section.segment),
        d.strip_width * 1e3,
        d.section.r,
        side_name(d.section.side),
    )
}

/// The warning the CLI prints for a crossing: where the hand wings cross (a collision), and
/// under the UVLM (`uvlm`) for any crossing (its lattice sees it); `None` otherwise (the arm
/// wings' roots overlapping inside the body change nothing for the lifting line).
fn wing_crossing_warning(
    case: &str,
    c: Option<&wakegait_core::uvlm::WingCrossing>,
    uvlm: bool,
) -> Option<String> {
    let c = c.filter(|c| uvlm || c.hand.is_some())?;
    let part = |name: &str, p: &Option<wakegait_core::uvlm::CrossingPoint>| {
        p.map(|p| {
            format!(
                "the {name} wings by {:.1} mm ({} edge of the {} one, {:.3} m from its root, t = {:.3} s)",
                p.depth * 1e3,
                if p.trailing_edge { "trailing" } else { "leading" },
                side_name(p.section.side),
                p.section.r,
                p.time
            )
        })
    };
    let parts: Vec<String> = [part("hand", &c.hand), part("arm", &c.arm)]
        .into_iter()
        .flatten()
        .collect();
    Some(format!(
        "warning: case \"{case}\": the two wings cross the symmetry plane at phase {:.0}°–{:.0}° \
         ({} steps): {}. Hand wings that cross would collide on a robot, arm wings crossing at \
         their roots overlap inside the body; the UVLM's loads jump at such steps \
         (summary.json \"wing_crossing\", README \"UVLM\", known limit)",
        c.first_phase.to_degrees(),
        c.last_phase.to_degrees(),
        c.steps,
        parts.join("; ")
    ))
}

/// Writes the CSV files of one case into `dir` (created if needed).
pub fn write_case_tables(
    dir: &Path,
    r: &SimulationResult,
    wake: Option<&WakeStructure>,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    write_atomic(&dir.join("forces.csv"), forces_csv(r).as_bytes())?;
    write_atomic(&dir.join("circulation.csv"), circulation_csv(r).as_bytes())?;
    write_atomic(&dir.join("kinematics.csv"), kinematics_csv(r).as_bytes())?;
    if let Some(w) = wake {
        write_atomic(&dir.join("wake_points.csv"), wake_points_csv(w).as_bytes())?;
    }
    Ok(())
}

/// The wing at one snapshot as quads from leading to trailing edge, Γ per element as cell data.
pub fn wing_polydata(
    ws: &wakegait_core::kinematics::WingState,
    gamma: &[f64],
) -> crate::vtk::PolyData {
    let mut points: Vec<[f64; 3]> = ws.edge_leading.iter().map(|p| [p.x, p.y, p.z]).collect();
    points.extend(ws.edge_trailing.iter().map(|p| [p.x, p.y, p.z]));
    let polys = ws
        .element_quads()
        .map(|q| q.iter().map(|&k| k as u32).collect())
        .collect();
    crate::vtk::PolyData {
        points,
        polys,
        lines: vec![],
        point_data: vec![],
        cell_data: vec![crate::vtk::DataArray::scalars("gamma", gamma.to_vec())],
    }
}

/// The wake lattice at one snapshot: its rings ([`wakegait_core::wake::Wake::ring_quads`]) with
/// the ring circulation as cell data and the induced velocity of every point as point data.
pub fn wake_polydata(
    wake: &wakegait_core::wake::Wake,
    velocity: &[wakegait_core::kinematics::V3],
) -> crate::vtk::PolyData {
    let c = wake.columns;
    let points = wake.points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let (polys, gamma) = wake
        .ring_quads()
        .map(|(q, g)| (q.iter().map(|&k| k as u32).collect::<Vec<u32>>(), g))
        .unzip();
    let mut point_data = vec![];
    if velocity.len() == wake.points.len() {
        let v: Vec<[f64; 3]> = velocity.iter().map(|u| [u.x, u.y, u.z]).collect();
        point_data.push(crate::vtk::DataArray::vectors("velocity", &v));
    }
    let age: Vec<f64> = (0..wake.rows())
        .flat_map(|r| std::iter::repeat_n(wake.shed_step[r] as f64, c))
        .collect();
    point_data.push(crate::vtk::DataArray::scalars("shed_step", age));
    crate::vtk::PolyData {
        points,
        polys,
        lines: vec![],
        point_data,
        cell_data: vec![crate::vtk::DataArray::scalars("gamma", gamma)],
    }
}

/// The rolled-up vortex filaments of a wake (DESIGN.md §6, [`rollup::filament_segments`]):
/// one line cell per segment, with its circulation `gamma` [m²/s] and, when the wake's cores
/// grow, the `core_radius` \[m\] its velocity uses as cell data.
///
/// [`rollup::filament_segments`]: wakegait_core::wake::rollup::filament_segments
pub fn filament_polydata(segs: &wakegait_core::biot_savart::Segments) -> crate::vtk::PolyData {
    let points = (0..segs.len())
        .flat_map(|i| [segs.a(i), segs.b(i)])
        .collect();
    let lines = (0..segs.len() as u32)
        .map(|i| vec![2 * i, 2 * i + 1])
        .collect();
    let mut cell_data = vec![crate::vtk::DataArray::scalars("gamma", segs.gamma.clone())];
    if segs.core_radius.len() == segs.len() {
        cell_data.push(crate::vtk::DataArray::scalars(
            "core_radius",
            segs.core_radius.clone(),
        ));
    }
    crate::vtk::PolyData {
        points,
        polys: vec![],
        lines,
        point_data: vec![],
        cell_data,
    }
}

/// Writes `wing_NNNNN.vtp` and `wake_NNNNN.vtp` (zlib-compressed binary) for every snapshot
/// and the time-series indexes `wing.pvd`, `wake.pvd` (ParaView opens the .pvd files) into
/// `dir`; with a rolled-up wake also `filaments_NNNNN.vtp` and `filaments.pvd`, its vortex
/// filaments with circulation and core ([`filament_polydata`]; `params` and the aero step
/// `time_step` \[s\] give the cores).
pub fn write_vtk_series(
    dir: &Path,
    r: &SimulationResult,
    params: &wakegait_core::wake::WakeParams,
    time_step: f64,
) -> std::io::Result<()> {
    use crate::vtk::{Encoding, PvdEntry, pvd_xml};
    let polydata_xml =
        |p: &crate::vtk::PolyData| crate::vtk::polydata_xml_encoded(p, Encoding::ZlibF32);
    std::fs::create_dir_all(dir)?;
    let bad = |e: crate::vtk::VtkError| {
        std::io::Error::new(std::io::ErrorKind::InvalidData, e.to_string())
    };
    let (mut wing_entries, mut wake_entries, mut filament_entries) = (vec![], vec![], vec![]);
    for s in &r.snapshots {
        let wing_file = format!("wing_{:05}.vtp", s.step);
        let wake_file = format!("wake_{:05}.vtp", s.step);
        write_atomic(
            &dir.join(&wing_file),
            polydata_xml(&wing_polydata(&s.wing, &s.gamma))
                .map_err(bad)?
                .as_bytes(),
        )?;
        write_atomic(
            &dir.join(&wake_file),
            polydata_xml(&wake_polydata(&s.wake, &s.wake_velocity))
                .map_err(bad)?
                .as_bytes(),
        )?;
        if s.wake.rolled_rows() > 0 {
            let mut segs = wakegait_core::biot_savart::Segments::default();
            wakegait_core::wake::rollup::filament_segments(
                &s.wake,
                params,
                s.step as f64 * time_step,
                time_step,
                &mut segs,
            );
            let file = format!("filaments_{:05}.vtp", s.step);
            write_atomic(
                &dir.join(&file),
                polydata_xml(&filament_polydata(&segs))
                    .map_err(bad)?
                    .as_bytes(),
            )?;
            filament_entries.push(PvdEntry {
                time: s.t,
                file,
                part: 0,
            });
        }
        wing_entries.push(PvdEntry {
            time: s.t,
            file: wing_file,
            part: 0,
        });
        wake_entries.push(PvdEntry {
            time: s.t,
            file: wake_file,
            part: 0,
        });
    }
    write_atomic(
        &dir.join("wing.pvd"),
        pvd_xml(&wing_entries).map_err(bad)?.as_bytes(),
    )?;
    write_atomic(
        &dir.join("wake.pvd"),
        pvd_xml(&wake_entries).map_err(bad)?.as_bytes(),
    )?;
    if !filament_entries.is_empty() {
        write_atomic(
            &dir.join("filaments.pvd"),
            pvd_xml(&filament_entries).map_err(bad)?.as_bytes(),
        )?;
    }
    Ok(())
}
