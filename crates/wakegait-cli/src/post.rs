//! Post-processing of a case (DESIGN.md §7): vorticity grids, ω_x iso-surfaces, y–z sections
//! near the left wing, the wing coloured by Γ and the wake structure seen from two angles.
//! Physics comes from the core (`field`, `isosurface`, `metrics`); this module only chooses
//! what to compute for the figures and writes the files.
//!
//! Vorticity is built by the core's [`vorticity_field`] with the [`FieldParams`] that
//! [`Snapshot::lattice`] returns with the lattice ([`FieldParams::for_core`]: the Gaussian-smoothed
//! filament closed form with σ = each segment's own core radius, i.e. the vorticity of the
//! Lamb–Oseen core the velocity uses, grown with the segment's age when the wake's cores grow;
//! the core's default cutoff and floor), on a grid around the wing and [`FRAME_CYCLES`] cycles
//! of wake behind it ([`iso_surfaces`]; spacing σ/2 of the drawn median core within the budget
//! [`GRID_POINTS`]). Section arrows use the same segments and cores.

use std::path::Path;

use wakegait_core::aero::AeroModel;
use wakegait_core::biot_savart::{Points, Precision, Segments, SumOptions, induced_velocity_with};
use wakegait_core::field::isosurface::{TriMesh, marching_cubes};
use wakegait_core::field::{
    DEFAULT_CORE_RADIUS, FieldParams, Grid, GridResolution, drawn_core_radius, velocity_at_with,
    vorticity_field,
};
use wakegait_core::kinematics::{V3, WingState};
use wakegait_core::metrics::HalfStroke;
use wakegait_core::simulation::{SimulationResult, Snapshot};
use wakegait_core::wake::Wake;
use wakegait_io::atomic::write_atomic;
use wakegait_io::config::Case;
use wakegait_io::vtk::{
    DataArray, Encoding, ImageData, PolyData, imagedata_xml_encoded, polydata_xml_encoded,
};
use wakegait_plot::{
    Camera, ColorbarSpec, Colormap, MeshColor, Overlay, Polyline, Scene, SceneMesh, SectionPlot,
    compose_grid, render_scene, sections_figure,
};

use crate::Failure;

/// ω_x iso-levels [1/s] and their colours (DESIGN.md §7: red, magenta, blue, cyan).
pub const ISO_LEVELS: [(f64, [u8; 3], &str); 4] = [
    (300.0, [214, 39, 40], "ω_x = +300 1/s"),
    (100.0, [227, 119, 194], "ω_x = +100 1/s"),
    (-300.0, [31, 119, 180], "ω_x = −300 1/s"),
    (-100.0, [23, 190, 207], "ω_x = −100 1/s"),
];

/// |ω_x| [1/s] below which the `grid_*.vti` files store 0 (1 % of the lowest default
/// iso-level, 100 1/s).
pub const VTK_ZERO_OMEGA: f64 = 1.0;

/// Point budget of the figures' vorticity grid per snapshot: the cost bound of
/// [`GridResolution::Resolving`] (docs/paper-comparison.md, "Iso-surfaces behind the robot": its
/// cost and output size).
pub const GRID_POINTS: usize = 400_000;

/// Point budget of the grid of each half-stroke's volumes ([`wakegait_core::metrics::half_stroke_volumes`]).
pub const VOLUME_GRID_POINTS: usize = 400_000;

/// Camera azimuth and elevation \[deg\] of the iso-surface figures: from the side and above,
/// the robot at the right and its wake trailing to the left (the seed's Fig. 4).
pub const ISO_VIEW: (f64, f64) = (-120.0, 20.0);

/// A chosen instant of the last cycle.
#[derive(Debug, Clone)]
pub struct FigurePhase {
    pub label: String,
    pub step: usize,
}

/// Three instants of the last cycle: mid-downstroke (fastest downward tip), the bottom of
/// the stroke and mid-upstroke (fastest upward tip), found from the kinematics alone so
/// they can be requested as snapshots before the run (half-strokes by the tip, DESIGN.md §2).
pub fn figure_phases(case: &Case) -> Vec<FigurePhase> {
    let p = &case.params;
    let steps = p.solver.steps;
    let spc = case.steps_per_cycle.min(steps);
    let first = steps - spc + 1;
    let kin = p.kinematics().ok();
    let tip_velocity = |s: usize| -> V3 {
        let t = s as f64 * p.solver.time_step;
        kin.as_ref()
            .and_then(|k| k.left_tip(t).ok())
            .map(|(_, v)| v)
            .unwrap_or_else(V3::zeros)
    };
    let rate = |s: usize| tip_velocity(s).z;
    let steps_in: Vec<usize> = (first..=steps).collect();
    let by = |f: &dyn Fn(usize) -> f64| {
        steps_in
            .iter()
            .copied()
            .max_by(|a, b| f(*a).total_cmp(&f(*b)))
            .unwrap_or(steps)
    };
    let mid_down = by(&|s| -rate(s));
    let mid_up = by(&|s| rate(s));
    // Bottom of the stroke: first step after mid-downstroke in the upstroke (the core's
    // half-stroke rule, by the tip).
    let bottom = steps_in
        .iter()
        .copied()
        .cycle()
        .skip_while(|&s| s != mid_down)
        .take(spc)
        .find(|&s| HalfStroke::of_tip_velocity(&tip_velocity(s)) == HalfStroke::Up)
        .unwrap_or(steps);
    let mut phases = vec![
        FigurePhase {
            label: "mid-downstroke".into(),
            step: mid_down,
        },
        FigurePhase {
            label: "end of downstroke".into(),
            step: bottom,
        },
        FigurePhase {
            label: "mid-upstroke".into(),
            step: mid_up,
        },
    ];
    phases.sort_by_key(|f| f.step);
    phases
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Failure + '_ {
    Failure::write(path)
}

fn png(path: &Path, bytes: Result<Vec<u8>, wakegait_plot::PlotError>) -> Result<(), Failure> {
    let b = bytes.map_err(Failure::figure(format!("figure {}", path.display())))?;
    write_atomic(path, &b).map_err(io(path))
}

fn arr(v: &V3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// All segments of wing + wake at a snapshot, with the cores the velocity used (grown with
/// age), and the field parameters of the figures (the core's defaults: Gaussian filaments,
/// σ = each segment's own core, default cutoff and floor; [`Snapshot::lattice`]).
/// The UVLM's wake of a morphing wing has one column per lattice column (two at each wrist,
/// uvlm.rs "Morphing wings"), not one per blade-element edge: it cannot be joined to the
/// blade elements' bound lattice, so its fields are the wake's alone (the bound vorticity on
/// the wing is left out of the figures).
fn lattice(s: &Snapshot, case: &Case) -> (Segments, FieldParams) {
    let (p, dt) = (&case.params.wake, case.params.solver.time_step);
    if s.wake.columns == s.wing.edge_quarter_chord.len() {
        return s.lattice(p, dt);
    }
    let mut segments = Segments::default();
    match (&p.core_growth, p.core.radius()) {
        (Some(growth), Some(r0)) => {
            s.wake
                .segments_at_time(None, growth, r0, s.step as f64 * dt, dt, &mut segments)
        }
        _ => s.wake.segments(None, &mut segments),
    }
    (segments, FieldParams::for_core(p.core))
}

/// Gait cycles of wake behind the wing that the iso-surface figures frame (the seed's Fig. 4
/// shows the vortices of the last strokes trailing behind the robot; issue 18 asks for two
/// cycles at least).
pub const FRAME_CYCLES: f64 = 2.5;

/// Bounding box of the wing and of the wake points at most `length` \[m\] behind the wing's
/// rearmost trailing-edge point (in x).
fn frame_box(s: &Snapshot, length: f64) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::MAX; 3];
    let mut hi = [f64::MIN; 3];
    let mut add = |p: &V3| {
        for (d, v) in arr(p).iter().enumerate() {
            lo[d] = lo[d].min(*v);
            hi[d] = hi[d].max(*v);
        }
    };
    let x_min = wing_rear(&s.wing) - length;
    s.wake
        .points
        .iter()
        .filter(|p| p.x >= x_min)
        .for_each(&mut add);
    s.wing.edge_leading.iter().for_each(&mut add);
    s.wing.edge_trailing.iter().for_each(&mut add);
    (lo, hi)
}

/// x of the wing's rearmost trailing-edge point \[m\].
fn wing_rear(w: &WingState) -> f64 {
    w.edge_trailing.iter().map(|p| p.x).fold(f64::MAX, f64::min)
}

/// How far an iso-surface reaches behind the wing \[m\]: the wing's rearmost trailing-edge x
/// minus the surface's smallest x (0 for an empty surface).
pub fn behind_wing(w: &WingState, mesh: &TriMesh) -> f64 {
    mesh.vertices
        .iter()
        .map(|v| wing_rear(w) - v[0])
        .fold(0.0, f64::max)
}

/// The ω_x field and iso-surfaces of one snapshot, as the figures draw them.
pub struct IsoSurfaces {
    /// The grid: the wing and [`FRAME_CYCLES`] cycles of wake behind it (margin 3 σ0), spacing
    /// [`GridResolution::Resolving`] the drawn cores within [`GRID_POINTS`].
    pub grid: Grid,
    /// ω_x at the grid points [1/s].
    pub omega_x: Vec<f64>,
    /// One mesh per [`ISO_LEVELS`] entry (same order); negative levels enclose ω_x ≤ level.
    pub meshes: Vec<TriMesh>,
    /// The core radius the grid is chosen for \[m\]: the |Γ|ℓ-weighted median core of the
    /// segments reaching the lowest level ([`drawn_core_radius`]; σ0 if none).
    pub drawn_core_radius: f64,
}

/// [`IsoSurfaces`] of a snapshot's lattice `segs` (with its `field` parameters).
pub fn iso_surfaces(
    s: &Snapshot,
    case: &Case,
    segs: &Segments,
    field: &FieldParams,
) -> Result<IsoSurfaces, Failure> {
    let sigma0 = field.vorticity.sigma().unwrap_or(DEFAULT_CORE_RADIUS);
    let lowest = ISO_LEVELS.iter().fold(f64::MAX, |a, l| a.min(l.0.abs()));
    let drawn = drawn_core_radius(segs, sigma0, lowest, 0.5).unwrap_or(sigma0);
    let period = case.steps_per_cycle as f64 * case.params.solver.time_step;
    let (lo, hi) = frame_box(s, FRAME_CYCLES * case.params.body.speed * period);
    let resolution = GridResolution::Resolving {
        sigma: drawn,
        max_points: GRID_POINTS,
    };
    let grid = Grid::around(lo, hi, 3.0 * sigma0, resolution).map_err(Failure::step("grid"))?;
    let omega = vorticity_field(segs, &grid, field).map_err(Failure::step("vorticity"))?;
    let omega_x: Vec<f64> = omega.iter().map(|w| w[0]).collect();
    let neg: Vec<f64> = omega_x.iter().map(|v| -v).collect();
    let meshes = ISO_LEVELS
        .iter()
        .map(|&(level, _, _)| {
            // Negative levels: negate field and level so the inside is where ω_x ≤ level.
            if level > 0.0 {
                marching_cubes(&omega_x, &grid, level)
            } else {
                marching_cubes(&neg, &grid, -level)
            }
            .map_err(Failure::step("iso-surface"))
        })
        .collect::<Result<_, _>>()?;
    Ok(IsoSurfaces {
        grid,
        omega_x,
        meshes,
        drawn_core_radius: drawn,
    })
}

/// Triangles of the wing (leading-to-trailing-edge quads) and per-vertex Γ (mean of the
/// neighbouring elements).
fn wing_mesh(ws: &WingState, gamma: &[f64]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<f64>) {
    let m = ws.edge_leading.len();
    let mut v: Vec<[f64; 3]> = ws.edge_leading.iter().map(arr).collect();
    v.extend(ws.edge_trailing.iter().map(arr));
    let tris = ws.element_quads().flat_map(split_quad).collect();
    let node: Vec<f64> = (0..m)
        .map(|j| {
            let l = if j > 0 { gamma[j - 1] } else { 0.0 };
            let r = if j < m - 1 { gamma[j] } else { 0.0 };
            // Mean of the neighbouring elements (beyond a tip Γ = 0).
            0.5 * (l + r)
        })
        .collect();
    let mut vals = node.clone();
    vals.extend(node);
    (v, tris, vals)
}

/// The wake sheet as triangles with the ring circulation per vertex (mean of adjacent rings).
fn wake_mesh(w: &Wake) -> (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<f64>) {
    let v: Vec<[f64; 3]> = w.points.iter().map(arr).collect();
    let mut tris = vec![];
    let mut acc = vec![0.0; v.len()];
    let mut cnt = vec![0.0; v.len()];
    for (q, g) in w.ring_quads() {
        tris.extend(split_quad(q));
        for k in q {
            acc[k] += g;
            cnt[k] += 1.0;
        }
    }
    let vals = acc
        .iter()
        .zip(&cnt)
        .map(|(a, n)| if *n > 0.0 { a / n } else { 0.0 })
        .collect();
    (v, tris, vals)
}

/// A quad (a, b, c, d) as the triangles (a, b, c) and (a, c, d).
fn split_quad(q: [usize; 4]) -> [[u32; 3]; 2] {
    let [a, b, c, d] = q.map(|k| k as u32);
    [[a, b, c], [a, c, d]]
}

fn symmetric_range(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, b| a.max(b.abs())).max(1e-12)
}

fn mesh_to_polydata(m: &TriMesh) -> PolyData {
    PolyData {
        points: m.vertices.clone(),
        polys: m.triangles.iter().map(|t| t.to_vec()).collect(),
        lines: vec![],
        point_data: vec![DataArray::vectors("normal", &m.normals)],
        cell_data: vec![],
    }
}

/// Everything post-processed for one case, for the comparison figure and summary.
pub struct CasePost {
    /// Iso-surface views (PNG) per figure phase.
    pub iso_views: Vec<Vec<u8>>,
    /// Volume enclosed by |ω_x| > 100 1/s at each phase \[m³\].
    pub omega_volume_100: Vec<f64>,
    /// Per iso-surface (phase × level): the share of its area in components that each hold
    /// < 2 % of it ([`TriMesh::fragment_share`]) and its component count.
    pub iso_fragments: Vec<IsoFragments>,
    /// The iso-surface grid of each figure phase.
    pub iso_grids: Vec<IsoGrid>,
}

/// The grid of one phase's iso-surfaces: its spacing against the core it should resolve.
pub struct IsoGrid {
    pub step: usize,
    pub phase: String,
    /// Cubic spacing h \[m\].
    pub spacing: f64,
    pub points: usize,
    /// [`IsoSurfaces::drawn_core_radius`] \[m\].
    pub drawn_core_radius: f64,
    /// h ≤ σ/2 for that core (false: the point budget [`GRID_POINTS`] set h).
    pub resolves: bool,
}

/// Fragmentation of one iso-surface (issue 10: coherent surfaces have `share` ≤ 0.02).
pub struct IsoFragments {
    pub step: usize,
    pub phase: String,
    /// ω_x level [1/s].
    pub level: f64,
    pub share: f64,
    pub components: usize,
    /// Total area of the surface \[m²\] ([`TriMesh::area`]).
    pub area: f64,
    /// [`behind_wing`] \[m\].
    pub behind_wing: f64,
}

/// Components holding less than this fraction of an iso-surface's area count as fragments.
pub const FRAGMENT_FRACTION: f64 = 0.02;

/// Fields, iso-surfaces, sections and views of one case.
pub fn post_process(
    dir: &Path,
    case: &Case,
    r: &SimulationResult,
    phases: &[FigurePhase],
    mut stage: impl FnMut(&str),
) -> Result<CasePost, Failure> {
    let figs = dir.join("figures");
    let vtk = dir.join("wake");
    std::fs::create_dir_all(&figs).map_err(io(&figs))?;
    if case.output.vtk {
        std::fs::create_dir_all(&vtk).map_err(io(&vtk))?;
    }
    let c_mean = case.params.wing.mean_chord;
    let mut post = CasePost {
        iso_views: vec![],
        omega_volume_100: vec![],
        iso_fragments: vec![],
        iso_grids: vec![],
    };
    let mut sections = vec![];
    let mut wing_views = vec![];
    let mut titles = vec![];
    for ph in phases {
        let Some(s) = r.snapshots.iter().find(|s| s.step == ph.step) else {
            continue;
        };
        stage(&format!("fields at {}", ph.label));
        let (segs, field) = lattice(s, case);
        let iso = iso_surfaces(s, case, &segs, &field)?;
        let grid = iso.grid;
        let wx = &iso.omega_x;
        let mut meshes = vec![];
        let mut legend = vec![];
        let mut vol100 = 0.0;
        for ((level, color, label), mesh) in ISO_LEVELS.into_iter().zip(iso.meshes) {
            if level.abs() == 100.0 {
                vol100 += mesh.enclosed_volume().abs();
            }
            post.iso_fragments.push(IsoFragments {
                step: s.step,
                phase: ph.label.clone(),
                level,
                share: mesh.fragment_share(FRAGMENT_FRACTION),
                components: mesh.component_areas().len(),
                area: mesh.area(),
                behind_wing: behind_wing(&s.wing, &mesh),
            });
            if case.output.vtk {
                let sign = if level > 0.0 { "p" } else { "m" };
                let path = vtk.join(format!(
                    "iso_{sign}{:03}_{:05}.vtp",
                    level.abs() as i64,
                    s.step
                ));
                let xml = polydata_xml_encoded(&mesh_to_polydata(&mesh), Encoding::ZlibF32)
                    .map_err(Failure::step(path.display().to_string()))?;
                write_atomic(&path, xml.as_bytes()).map_err(io(&path))?;
            }
            if !mesh.triangles.is_empty() {
                let opacity = if level.abs() < 200.0 { 0.45 } else { 1.0 };
                meshes.push(SceneMesh {
                    vertices: mesh.vertices,
                    triangles: mesh.triangles,
                    color: MeshColor::Uniform(color),
                    opacity,
                    ..Default::default()
                });
                legend.push((color, label.to_string()));
            }
        }
        post.iso_grids.push(IsoGrid {
            step: s.step,
            phase: ph.label.clone(),
            spacing: grid.spacing[0],
            points: grid.len(),
            drawn_core_radius: iso.drawn_core_radius,
            resolves: grid.resolves(iso.drawn_core_radius),
        });
        post.omega_volume_100.push(vol100);
        if case.output.vtk {
            let path = vtk.join(format!("grid_{:05}.vti", s.step));
            let img = ImageData {
                origin: grid.origin,
                spacing: grid.spacing,
                dims: grid.dims,
                // |ω_x| below VTK_ZERO_OMEGA is written as 0: invisible next to the lowest
                // iso-level, and the diffuse tails of grown cores then compress to almost nothing.
                point_data: vec![DataArray::scalars(
                    "omega_x",
                    wx.iter()
                        .map(|&v| if v.abs() < VTK_ZERO_OMEGA { 0.0 } else { v })
                        .collect(),
                )],
            };
            let xml = imagedata_xml_encoded(&img, Encoding::ZlibF32)
                .map_err(Failure::step(path.display().to_string()))?;
            write_atomic(&path, xml.as_bytes()).map_err(io(&path))?;
        }
        let (wv, wt, _) = wing_mesh(&s.wing, &s.gamma);
        meshes.push(SceneMesh {
            vertices: wv,
            triangles: wt,
            color: MeshColor::Uniform([120, 120, 120]),
            ..Default::default()
        });
        let mut scene = Scene {
            width: 1200,
            height: 650,
            title: format!(
                "{}: ω_x iso-surfaces, {} (t = {:.3} s)",
                case.name, ph.label, s.t
            ),
            meshes,
            legend,
            ..Default::default()
        };
        scene.fit_camera(ISO_VIEW.0, ISO_VIEW.1);
        let view = render_scene(&scene).map_err(Failure::figure("iso view"))?;
        png(
            &figs.join(format!("iso_{:05}.png", s.step)),
            Ok(view.clone()),
        )?;
        post.iso_views.push(view);

        // y–z section just behind the left wing: x half a chord behind the trailing edge root.
        stage(&format!("section at {}", ph.label));
        let x_plane = s.wing.body_position.x - 1.5 * c_mean;
        let span = case.params.wing.span;
        let (ny, nz) = (121, 121);
        let (y0, y1, z0, z1) = (-0.1 * span, 0.9 * span, -0.8 * span, 0.6 * span);
        let plane = Grid {
            origin: [x_plane, y0, z0 + s.wing.body_position.z],
            spacing: [
                1.0,
                (y1 - y0) / (ny - 1) as f64,
                (z1 - z0) / (nz - 1) as f64,
            ],
            dims: [1, ny, nz],
        };
        let om = vorticity_field(&segs, &plane, &field).map_err(Failure::step("section"))?;
        let values: Vec<f64> = om.iter().map(|w| w[0]).collect();
        let mut pts = Points::default();
        let stride = 8;
        for k in (0..nz).step_by(stride) {
            for j in (0..ny).step_by(stride) {
                pts.push(plane.point(0, j, k));
            }
        }
        // f64 sums (a figure, not the hot loop), with the case's summation.
        let opts = SumOptions {
            core: case.params.wake.core,
            summation: case.params.wake.summation,
            precision: Precision::F64,
        };
        let u = velocity_at_with(&pts, |p, o| induced_velocity_with(&segs, p, &opts, o));
        let arrows = (0..pts.len())
            .map(|k| ([pts.y[k], pts.z[k]], [u[k][1], u[k][2]]))
            .collect();
        // The wing's chord-plane trace at the section: its trailing edge (left wing) projected.
        let te: Vec<[f64; 2]> = s
            .wing
            .edge_trailing
            .iter()
            .filter(|p| p.y >= -1e-9)
            .map(|p| [p.y, p.z])
            .collect();
        sections.push(SectionPlot {
            title: format!("{} (t = {:.3} s)", ph.label, s.t),
            x_label: "y [m]".into(),
            y_label: "z [m]".into(),
            colorbar_label: "ω_x [1/s]".into(),
            x: (0..ny).map(|j| y0 + j as f64 * plane.spacing[1]).collect(),
            y: (0..nz)
                .map(|k| plane.origin[2] + k as f64 * plane.spacing[2])
                .collect(),
            values,
            arrows,
            arrow_unit: "m/s".into(),
            overlays: vec![Overlay {
                points: te,
                color: [40, 40, 40],
                width_px: 3.0,
                closed: false,
                fill: None,
            }],
            width: 620,
            height: 640,
            ..Default::default()
        });

        // The wing coloured by Γ.
        let (wv, wt, wg) = wing_mesh(&s.wing, &s.gamma);
        let g = symmetric_range(&s.gamma);
        let mut scene = Scene {
            width: 800,
            height: 600,
            title: format!("Γ on the wing, {}", ph.label),
            meshes: vec![SceneMesh {
                vertices: wv,
                triangles: wt,
                color: MeshColor::PerVertexScalar {
                    values: wg,
                    min: -g,
                    max: g,
                    colormap: Colormap::RdBu,
                },
                ..Default::default()
            }],
            colorbar: Some(ColorbarSpec {
                label: "Γ [m²/s]".into(),
                min: -g,
                max: g,
                colormap: Colormap::RdBu,
            }),
            ..Default::default()
        };
        // Under the UVLM, its chordwise panels (on the hand-wing membrane, uvlm.rs).
        if matches!(case.params.aero.model, AeroModel::Uvlm(_)) {
            let lines = wakegait_core::uvlm::panel_lines(&case.params, s.t)
                .map_err(Failure::step("UVLM panels"))?;
            scene.polylines = lines
                .into_iter()
                .map(|points| Polyline {
                    points,
                    color: [30, 30, 30],
                    width_px: 1.0,
                })
                .collect();
        }
        scene.fit_camera(-150.0, 35.0);
        wing_views.push(render_scene(&scene).map_err(Failure::figure("wing view"))?);
        titles.push(ph.label.clone());
    }
    if !sections.is_empty() {
        stage("figures");
        png(
            &figs.join("sections.png"),
            sections_figure(
                &sections,
                &format!(
                    "{}: ω_x (Gaussian filament vorticity) and (v, w) in a y–z plane ½ c̄ behind the trailing edge",
                    case.name
                ),
            ),
        )?;
        png(
            &figs.join("wing_gamma.png"),
            compose_grid(
                &wing_views,
                wing_views.len(),
                &titles,
                &format!("{}: circulation on the wing", case.name),
            ),
        )?;
    }
    wake_structure_figure(&figs, case, r)?;
    Ok(post)
}

/// The wake structure (sheet coloured by ring circulation) and the wing, from two angles.
pub fn wake_structure_figure(
    figs: &Path,
    case: &Case,
    r: &SimulationResult,
) -> Result<(), Failure> {
    if r.final_wake.rows() < 2 {
        return Ok(());
    }
    let last = r
        .records
        .last()
        .map(|x| x.gamma.clone())
        .unwrap_or_default();
    let (v, t, g) = wake_mesh(&r.final_wake);
    let range = symmetric_range(&g);
    let (wv, wt, _) = wing_mesh(&r.final_wing, &last);
    let tip: Vec<[f64; 3]> = (0..r.final_wake.rows())
        .map(|k| arr(&r.final_wake.row(k)[r.final_wake.columns - 1]))
        .collect();
    // The two views render in parallel (each is a serial software rasterization).
    let view = |(az, el, name): (f64, f64, &str)| -> Result<Vec<u8>, Failure> {
        let mut scene = Scene {
            width: 1000,
            height: 700,
            title: name.into(),
            meshes: vec![
                SceneMesh {
                    vertices: v.clone(),
                    triangles: t.clone(),
                    color: MeshColor::PerVertexScalar {
                        values: g.clone(),
                        min: -range,
                        max: range,
                        colormap: Colormap::RdBu,
                    },
                    opacity: 1.0,
                    ..Default::default()
                },
                SceneMesh {
                    vertices: wv.clone(),
                    triangles: wt.clone(),
                    color: MeshColor::Uniform([90, 90, 90]),
                    ..Default::default()
                },
            ],
            polylines: vec![Polyline {
                points: tip.clone(),
                color: [0, 0, 0],
                width_px: 1.5,
            }],
            colorbar: Some(ColorbarSpec {
                label: "ring Γ [m²/s]".into(),
                min: -range,
                max: range,
                colormap: Colormap::RdBu,
            }),
            ..Default::default()
        };
        scene.fit_camera(az, el);
        if el == 0.0 {
            scene.camera = Camera {
                orthographic: true,
                ..scene.camera
            };
        }
        render_scene(&scene).map_err(Failure::figure("wake view"))
    };
    let (oblique, side) = rayon::join(
        || view((-130.0, 25.0, "oblique view")),
        || view((-90.0, 0.0, "side view (from the right)")),
    );
    let views = [oblique?, side?];
    png(
        &figs.join("wake_structure.png"),
        compose_grid(
            &views,
            2,
            &[],
            &format!(
                "{}: wake structure at the end of the run (left-wing tip path in black)",
                case.name
            ),
        ),
    )
}

/// `summary.json`'s `iso_fragment_share`: one entry per iso-surface.
pub fn fragments_json(f: &[IsoFragments]) -> serde_json::Value {
    serde_json::Value::Array(
        f.iter()
            .map(|x| {
                serde_json::json!({
                    "step": x.step,
                    "phase": x.phase,
                    "level_1_s": x.level,
                    "share": x.share,
                    "components": x.components,
                    "area_m2": x.area,
                    "behind_wing_m": x.behind_wing,
                })
            })
            .collect(),
    )
}

/// `summary.json`'s `iso_grid`: the grid of each figure phase's iso-surfaces.
pub fn iso_grids_json(g: &[IsoGrid]) -> serde_json::Value {
    serde_json::Value::Array(
        g.iter()
            .map(|x| {
                serde_json::json!({
                    "step": x.step,
                    "phase": x.phase,
                    "spacing_m": x.spacing,
                    "points": x.points,
                    "drawn_core_radius_m": x.drawn_core_radius,
                    "resolves_drawn_core": x.resolves,
                })
            })
            .collect(),
    )
}
