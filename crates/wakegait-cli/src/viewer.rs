//! `wakegait view DIR` (and `wakegait run --view`): the browser viewer `DIR/viewer/index.html`
//! (DESIGN.md §11, outputs). It shows, per case and saved step, the wing and the wake lattice
//! coloured by circulation Γ and the ω_x iso-surfaces (DESIGN.md §7: +300 red, +100 magenta,
//! −300 blue, −100 cyan 1/s, the figure phases only) with orbit/zoom, a time slider over the
//! saved steps, toggles for the wing, the wake and each iso level, and a case selector.
//!
//! Input: the files a run wrote — `DIR/summary.json` (case order), `DIR/<case>/wake/wing.pvd`
//! and `wake.pvd` with their `.vtp` steps, `iso_{p300,p100,m300,m100}_NNNNN.vtp` — so a viewer
//! can be made for any earlier run with `output.vtk = true`.
//!
//! Output, in `DIR/viewer/`: `data/<k>/NNNNN.glb` (binary glTF 2.0, [`wakegait_io::gltf`]; one
//! file per case k and step, nodes `wing`, `wake`, `iso_p300`, …), the same bytes as
//! `data/<k>/NNNNN.js` (a classic script that sets a base64 string: a page opened from disk
//! may not `fetch` local files), `manifest.js` (cases, steps, times, Γ range), `index.html`,
//! and three.js r187 with OrbitControls and GLTFLoader bundled as one classic script
//! (`three.bundle.js`, MIT licence in `LICENSE-three`; how it was built:
//! `assets/viewer/README.md`). No network is used.
//!
//! Colours: Γ through the figures' RdBu map on a symmetric range ±max|Γ| over the case's
//! shown steps (blue = negative, as in `figures/wake_structure.png`); wake vertices carry the
//! mean Γ of their adjacent rings, wing vertices the mean of the neighbouring elements (Γ = 0
//! beyond a tip). At most [`MAX_STEPS`] steps per case are shown (evenly spaced, plus every
//! step with iso-surfaces), which keeps the folder small.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use wakegait_io::atomic::write_atomic;
use wakegait_io::gltf::{GlbMesh, glb};
use wakegait_io::vtk::{PolyData, base64_encode as base64, read_polydata, read_pvd};
use wakegait_plot::Colormap;

use crate::Failure;

/// Most saved steps per case in the viewer.
pub const MAX_STEPS: usize = 60;

const INDEX_HTML: &str = include_str!("../assets/viewer/index.html");
const THREE_BUNDLE: &str = include_str!("../assets/viewer/three.bundle.js");
const THREE_LICENSE: &str = include_str!("../assets/viewer/LICENSE-three");

/// The ω_x iso levels as written by the post-processing: file tag, label, sRGB + opacity (the
/// figures' colours and opacities, `post::ISO_LEVELS`).
const ISO: [(&str, &str, [f32; 4]); 4] = [
    ("p300", "ω_x = +300 1/s", [0.839, 0.153, 0.157, 1.0]),
    ("p100", "ω_x = +100 1/s", [0.890, 0.467, 0.761, 0.45]),
    ("m300", "ω_x = −300 1/s", [0.122, 0.467, 0.706, 1.0]),
    ("m100", "ω_x = −100 1/s", [0.090, 0.745, 0.812, 0.45]),
];

/// What was written.
#[derive(Debug, Clone)]
pub struct ViewerSummary {
    /// `DIR/viewer/index.html`.
    pub index: PathBuf,
    /// Cases shown, with the number of steps each.
    pub cases: Vec<(String, usize)>,
    /// All `.glb` files written.
    pub glb_files: Vec<PathBuf>,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Failure + '_ {
    Failure::write(path)
}

fn read(path: &Path) -> Result<String, Failure> {
    std::fs::read_to_string(path).map_err(Failure::read(path))
}

fn polydata(path: &Path) -> Result<PolyData, Failure> {
    read_polydata(&read(path)?).map_err(Failure::unreadable(path))
}

fn cell_array<'a>(p: &'a PolyData, name: &str) -> Option<&'a [f64]> {
    p.cell_data
        .iter()
        .find(|a| a.name == name && a.components == 1)
        .map(|a| a.values.as_slice())
}

fn point_vectors(p: &PolyData, name: &str) -> Vec<[f64; 3]> {
    p.point_data
        .iter()
        .find(|a| a.name == name && a.components == 3 && a.n_tuples() == p.points.len())
        .map(|a| a.values.chunks(3).map(|c| [c[0], c[1], c[2]]).collect())
        .unwrap_or_default()
}

/// Polygons fanned into triangles, with the per-vertex mean of the cell values `cell`
/// (polys come after lines in the cell order).
fn triangles_and_vertex_means(p: &PolyData, cell: Option<&[f64]>) -> (Vec<[u32; 3]>, Vec<f64>) {
    let mut tris = Vec::new();
    let (mut acc, mut cnt) = (vec![0.0; p.points.len()], vec![0.0; p.points.len()]);
    for (k, poly) in p.polys.iter().enumerate() {
        for i in 1..poly.len().saturating_sub(1) {
            tris.push([poly[0], poly[i], poly[i + 1]]);
        }
        if let Some(v) = cell.and_then(|c| c.get(p.lines.len() + k)) {
            for &i in poly {
                acc[i as usize] += v;
                cnt[i as usize] += 1.0;
            }
        }
    }
    let means = acc
        .iter()
        .zip(&cnt)
        .map(|(a, n)| if *n > 0.0 { a / n } else { 0.0 })
        .collect();
    (tris, means)
}

/// glTF colours are linear (spec §3.9.2): the sRGB colour map is decoded (IEC 61966-2-1).
fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn gamma_colors(values: &[f64], range: f64) -> Vec<[u8; 4]> {
    values
        .iter()
        .map(|g| {
            let c = Colormap::RdBu.map(0.5 + 0.5 * g / range);
            let l = |v: u8| (srgb_to_linear(v as f64 / 255.0) * 255.0).round() as u8;
            [l(c[0]), l(c[1]), l(c[2]), 255]
        })
        .collect()
}

/// Step number of a file named `<prefix>NNNNN.vtp`.
fn step_of(file: &str, prefix: &str) -> Option<usize> {
    file.strip_prefix(prefix)?
        .strip_suffix(".vtp")?
        .parse()
        .ok()
}

/// Steps to show: all if few, else `MAX_STEPS` evenly spaced plus the `keep` ones.
fn choose(steps: &[usize], keep: &[usize]) -> Vec<usize> {
    if steps.len() <= MAX_STEPS {
        return steps.to_vec();
    }
    let n = steps.len();
    let mut out: Vec<usize> = (0..MAX_STEPS)
        .map(|k| steps[k * (n - 1) / (MAX_STEPS - 1)])
        .chain(keep.iter().copied().filter(|s| steps.contains(s)))
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// One case folder: the meshes of every shown step.
struct CaseData {
    name: String,
    /// (step, t [s], iso tags present, glb bytes)
    steps: Vec<(usize, f64, Vec<String>, Vec<u8>)>,
    gamma_max: f64,
}

fn case_data(case_dir: &Path, name: &str) -> Result<Option<CaseData>, Failure> {
    let wake_dir = case_dir.join("wake");
    let wing_pvd = wake_dir.join("wing.pvd");
    if !wing_pvd.exists() {
        return Ok(None);
    }
    let pvd = |p: &Path| read_pvd(&read(p)?).map_err(Failure::unreadable(p));
    let wing_entries = pvd(&wing_pvd)?;
    let wake_pvd = wake_dir.join("wake.pvd");
    let wake_entries = if wake_pvd.exists() {
        pvd(&wake_pvd)?
    } else {
        vec![]
    };
    // Iso-surface files by step.
    let mut iso: Vec<(usize, String)> = Vec::new();
    let listing = std::fs::read_dir(&wake_dir).map_err(Failure::read(&wake_dir))?;
    for entry in listing.flatten() {
        let f = entry.file_name().to_string_lossy().to_string();
        for (tag, _, _) in ISO {
            if let Some(s) = step_of(&f, &format!("iso_{tag}_")) {
                iso.push((s, tag.to_string()));
            }
        }
    }
    let steps: Vec<(usize, f64, String)> = wing_entries
        .iter()
        .filter_map(|e| Some((step_of(&e.file, "wing_")?, e.time, e.file.clone())))
        .collect();
    let all: Vec<usize> = steps.iter().map(|s| s.0).collect();
    let iso_steps: Vec<usize> = iso.iter().map(|i| i.0).collect();
    let shown = choose(&all, &iso_steps);
    // Read the shown steps, then colour with the case-wide Γ range.
    struct Raw {
        step: usize,
        t: f64,
        wing: PolyData,
        wake: Option<PolyData>,
        iso: Vec<(String, PolyData)>,
    }
    let mut raws = Vec::new();
    let mut gamma_max = 0.0f64;
    for (step, t, file) in steps.iter().filter(|s| shown.contains(&s.0)) {
        let wing = polydata(&wake_dir.join(file))?;
        let wake_file = wake_entries
            .iter()
            .find(|e| step_of(&e.file, "wake_") == Some(*step))
            .map(|e| wake_dir.join(&e.file));
        let wake = wake_file.map(|f| polydata(&f)).transpose()?;
        for p in std::iter::once(&wing).chain(wake.as_ref()) {
            if let Some(g) = cell_array(p, "gamma") {
                gamma_max = g.iter().fold(gamma_max, |m, v| m.max(v.abs()));
            }
        }
        let mut isos = Vec::new();
        for (tag, _, _) in ISO {
            if iso.iter().any(|(s, t)| s == step && t == tag) {
                let f = wake_dir.join(format!("iso_{tag}_{step:05}.vtp"));
                isos.push((tag.to_string(), polydata(&f)?));
            }
        }
        raws.push(Raw {
            step: *step,
            t: *t,
            wing,
            wake,
            iso: isos,
        });
    }
    let range = gamma_max.max(1e-12);
    let mut out = CaseData {
        name: name.to_string(),
        steps: vec![],
        gamma_max,
    };
    for r in raws {
        let mut meshes = Vec::new();
        // Wing: per-vertex Γ = mean of the adjacent elements, Γ = 0 beyond the tips, as the
        // figures do; a wing vertex borders one or two elements.
        let (wt, wg) = triangles_and_vertex_means(&r.wing, cell_array(&r.wing, "gamma"));
        meshes.push(GlbMesh {
            name: "wing".into(),
            colors: gamma_colors(&wg, range),
            positions: r.wing.points.clone(),
            triangles: wt,
            color: [1.0; 4],
            unlit: true,
            ..Default::default()
        });
        if let Some(w) = &r.wake {
            let (tt, g) = triangles_and_vertex_means(w, cell_array(w, "gamma"));
            meshes.push(GlbMesh {
                name: "wake".into(),
                colors: gamma_colors(&g, range),
                positions: w.points.clone(),
                triangles: tt,
                color: [1.0; 4],
                unlit: true,
                ..Default::default()
            });
        }
        let mut tags = Vec::new();
        for (tag, p) in &r.iso {
            let srgb = ISO
                .iter()
                .find(|i| i.0 == tag)
                .map(|i| i.2)
                .unwrap_or([1.0; 4]);
            let lin = |v: f32| srgb_to_linear(v as f64) as f32;
            let color = [lin(srgb[0]), lin(srgb[1]), lin(srgb[2]), srgb[3]];
            let (tt, _) = triangles_and_vertex_means(p, None);
            if tt.is_empty() {
                continue;
            }
            meshes.push(GlbMesh {
                name: format!("iso_{tag}"),
                normals: point_vectors(p, "normal"),
                positions: p.points.clone(),
                triangles: tt,
                color,
                unlit: false,
                ..Default::default()
            });
            tags.push(tag.clone());
        }
        let bytes = glb(&meshes).map_err(Failure::step(format!("case {name}")))?;
        out.steps.push((r.step, r.t, tags, bytes));
    }
    Ok(Some(out))
}

/// Writes `DIR/viewer/` for the run folder `dir`.
pub fn write_viewer(dir: &Path) -> Result<ViewerSummary, Failure> {
    let summary_path = dir.join("summary.json");
    let summary: Value =
        serde_json::from_str(&read(&summary_path)?).map_err(Failure::unreadable(&summary_path))?;
    let names: Vec<String> = summary["cases"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|c| c["name"].as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    let mut cases = Vec::new();
    for n in &names {
        if let Some(c) = case_data(&dir.join(n), n)? {
            cases.push(c);
        }
    }
    if cases.is_empty() {
        return Err(Failure::Input(format!(
            "{}: no case with wake/wing.pvd among [{}]: the viewer needs a run with output.vtk = true and a wake",
            dir.display(),
            names.join(", ")
        )));
    }
    let vdir = dir.join("viewer");
    let data = vdir.join("data");
    let mut manifest = Vec::new();
    let mut glb_files = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        let cdir = data.join(k.to_string());
        std::fs::create_dir_all(&cdir).map_err(io(&cdir))?;
        let mut steps = Vec::new();
        for (step, t, tags, bytes) in &c.steps {
            let g = cdir.join(format!("{step:05}.glb"));
            write_atomic(&g, bytes).map_err(io(&g))?;
            let js = cdir.join(format!("{step:05}.js"));
            let text = format!(
                "window.WAKEGAIT_GLB = window.WAKEGAIT_GLB || {{}};\nwindow.WAKEGAIT_GLB[\"{k}/{step}\"] = \"{}\";\n",
                base64(bytes)
            );
            write_atomic(&js, text.as_bytes()).map_err(io(&js))?;
            glb_files.push(g);
            steps.push(json!({
                "step": step,
                "t": t,
                "script": format!("data/{k}/{step:05}.js"),
                "iso": tags,
            }));
        }
        manifest.push(json!({
            "name": c.name,
            "gamma_max": c.gamma_max,
            "steps": steps,
        }));
    }
    let levels: Vec<Value> = ISO
        .iter()
        .map(|(tag, label, rgba)| json!({"tag": tag, "label": label, "color": rgba}))
        .collect();
    let manifest = json!({"cases": manifest, "iso_levels": levels});
    let files = [
        (
            "manifest.js",
            format!("window.WAKEGAIT_VIEWER = {manifest};\n"),
        ),
        ("index.html", INDEX_HTML.to_string()),
        ("three.bundle.js", THREE_BUNDLE.to_string()),
        ("LICENSE-three", THREE_LICENSE.to_string()),
    ];
    for (f, text) in files {
        let p = vdir.join(f);
        write_atomic(&p, text.as_bytes()).map_err(io(&p))?;
    }
    Ok(ViewerSummary {
        index: vdir.join("index.html"),
        cases: cases
            .iter()
            .map(|c| (c.name.clone(), c.steps.len()))
            .collect(),
        glb_files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        // RFC 4648 §10 test vectors.
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

    #[test]
    fn chosen_steps_are_spread_and_keep_iso_steps() {
        let all: Vec<usize> = (0..=1000).step_by(5).collect();
        let c = choose(&all, &[333, 335]);
        assert!(c.len() <= MAX_STEPS + 1);
        assert_eq!(c.first(), Some(&0));
        assert_eq!(c.last(), Some(&1000));
        assert!(c.contains(&335) && !c.contains(&333));
        let few: Vec<usize> = vec![0, 10, 20];
        assert_eq!(choose(&few, &[]), few);
    }

    #[test]
    fn quads_fan_into_triangles_with_vertex_means() {
        let p = PolyData {
            points: vec![[0.0; 3]; 6],
            polys: vec![vec![0, 1, 4, 3], vec![1, 2, 5, 4]],
            ..Default::default()
        };
        let (t, m) = triangles_and_vertex_means(&p, Some(&[1.0, 3.0]));
        assert_eq!(t, vec![[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]]);
        assert_eq!(m, vec![1.0, 2.0, 3.0, 1.0, 2.0, 3.0]);
    }
}
