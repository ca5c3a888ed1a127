//! Integration tests of the `wakegait` binary: bad input gives exit code 2 with the field named
//! and writes nothing; a valid run writes the contract files (DESIGN.md §11).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wakegait"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wakegait-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run_case(tag: &str, toml: &str) -> (Output, PathBuf) {
    let dir = temp_dir(tag);
    let case = dir.join("case.toml");
    std::fs::write(&case, toml).unwrap();
    let out = dir.join("out");
    let o = bin()
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    (o, out)
}

fn assert_input_error(tag: &str, toml: &str, must_contain: &[&str]) {
    let (o, out) = run_case(tag, toml);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{tag}: exit code, stderr: {err}");
    for m in must_contain {
        assert!(err.contains(m), "{tag}: stderr should name {m:?}: {err}");
    }
    assert!(
        !out.exists(),
        "{tag}: nothing may be written on invalid input"
    );
    // `check` agrees.
    let case = out.parent().unwrap().join("case.toml");
    let c = bin().arg("check").arg(&case).output().unwrap();
    assert_eq!(c.status.code(), Some(2), "{tag}: check exit code");
}

const SMALL: &str =
    "[solver]\nelements = 8\nsteps_per_cycle = 20\ncycles = 1\n[output]\nfigures = false\n";

#[test]
fn unknown_keys_are_errors() {
    assert_input_error("unknown-top", "nmae = \"x\"\n", &["nmae"]);
    assert_input_error("unknown-flight", "[flight]\nsped = 1.0\n", &["sped"]);
    assert_input_error(
        "unknown-case",
        "[[case]]\nname = \"a\"\nwing = { spam = 1 }\n",
        &["spam"],
    );
}

#[test]
fn wrong_types_are_errors() {
    assert_input_error("type-speed", "[flight]\nspeed = \"fast\"\n", &["speed"]);
    assert_input_error(
        "type-morphing",
        "[gait]\nmorphing = \"two-axes\"\n",
        &["two-axes", "three-axes"],
    );
}

#[test]
fn out_of_range_values_name_the_field_value_and_range() {
    assert_input_error(
        "speed",
        "[flight]\nspeed = 0.0\n",
        &["flight.speed", "0", "allowed"],
    );
    assert_input_error(
        "speed-neg",
        "[flight]\nspeed = -1.0\n",
        &["flight.speed", "-1"],
    );
    assert_input_error(
        "odd-elements",
        "[solver]\nelements = 41\n",
        &["solver.elements", "41", "even"],
    );
    assert_input_error(
        "few-elements",
        "[solver]\nelements = 2\n",
        &["solver.elements", "2"],
    );
    assert_input_error(
        "tip-chord",
        "[wing]\nplanform = \"armwing\"\nproximal_chord = 0.3\n",
        &["wing.proximal_chord", "0.3", "tip chord"],
    );
    assert_input_error(
        "proximal-span",
        "[wing]\nproximal_span = 0.17\n",
        &["wing.proximal_span", "0.17"],
    );
    assert_input_error("frequency", "[gait]\nfrequency = 0\n", &["gait.frequency"]);
    assert_input_error(
        "steps",
        "[solver]\nsteps_per_cycle = 3\n",
        &["solver.steps_per_cycle", "3"],
    );
    assert_input_error(
        "core",
        "[wake]\ncore_radius = -0.01\n",
        &["wake.core_radius"],
    );
    assert_input_error(
        "shed-divisor",
        "[wake]\nshed_every_steps = 3\n",
        &[
            "wake.shed_every_steps",
            "3",
            "divisor of the 100 steps per cycle",
        ],
    );
    assert_input_error(
        "shed-zero",
        "[wake]\nshed_every_steps = 0\n",
        &["wake.shed_every_steps", "0", "1 <="],
    );
    assert_input_error(
        "core-growth-delta",
        "[wake]\ncore_growth_delta = 0.5\n",
        &["wake.core_growth_delta", "0.5", "1 <="],
    );
    assert_input_error(
        "core-growth-nu",
        "[wake]\nkinematic_viscosity = -1e-5\n",
        &["wake.kinematic_viscosity", "-0.00001"],
    );
    assert_input_error(
        "age-none-with-age",
        "[wake]\nmax_age_cycles = 1.0\nage_action = \"none\"\n",
        &["wake.max_age_cycles", "absent"],
    );
    assert_input_error(
        "core-growth-no-core",
        "[wake]\ncore_model = \"none\"\ncore_growth_delta = 10.0\n",
        &["wake.core_growth_delta", "no core to grow"],
    );
    assert_input_error(
        "symmetry",
        "[wake]\nsymmetry = \"mirror\"\n",
        &["mirror", "auto", "off"],
    );
    assert_input_error("nan", "[flight]\nspeed = nan\n", &["flight.speed", "NaN"]);
    assert_input_error("case-name", "[[case]]\nwing = { span = 0.3 }\n", &["name"]);
    assert_input_error(
        "case-override",
        "[[case]]\nname = \"ok\"\n[[case]]\nname = \"bad\"\nflight = { speed = -2.0 }\n",
        &["case[1]", "bad", "flight.speed"],
    );
    assert_input_error(
        "growth-law-mix",
        "[wake]\ncore_growth = \"bhagwat-leishman\"\ncore_growth_delta = 5.0\n",
        &["wake.core_growth_delta", "5", "bhagwat-leishman"],
    );
    assert_input_error(
        "growth-a1",
        "[wake]\ncore_growth = \"bhagwat-leishman\"\ncore_growth_a1 = -1.0\n",
        &["wake.core_growth_a1", "-1", "0 <="],
    );
    assert_input_error(
        "rollup-age",
        "[wake]\nrollup_age_cycles = 0.0\n",
        &["wake.rollup_age_cycles", "0", "0 <"],
    );
    assert_input_error(
        "rollup-off-age",
        "[wake]\nrollup = false\nrollup_age_cycles = 0.5\n",
        &["wake.rollup_age_cycles", "rollup = false"],
    );
    assert_input_error(
        "rigid-radius",
        "[gait]\nmorphing = \"rigid\"\n[gait.shape.radius]\nmean = 1.0\n",
        &["gait.shape.radius"],
    );
}

#[test]
fn missing_file_is_an_input_error() {
    let o = bin()
        .args([
            "run",
            "/nonexistent/case.toml",
            "--out",
            "/tmp/wakegait-never",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/case.toml"));
}

#[test]
fn numerical_failure_is_reported_with_step_and_exit_1() {
    // Singular by construction, not by chaos: every row older than one step is dropped, so the
    // oldest remaining row's spanwise edges carry the full ring circulation Γ (a starting
    // vortex, not a difference of rings) a distance |u_TE| Δt behind the newest row. With the
    // singular kernel that vortex induces ≈ Γ/(2π |u_TE| Δt) there: at Δt = 1e-5 s it grows
    // with Γ(t) past the limit of 100 × the fastest section airspeed at step 51 (t = 0.5 ms,
    // 2.51e2 > 1.67e2 m/s) on every SIMD path alike (checked with WAKEGAIT_SIMD = avx512, avx2
    // and scalar: same step, same value to four digits), long before a wake could roll up; with
    // Δt = 2e-5 s it fails later (t = 1.2 ms), with the old rows frozen instead of dropped never.
    // f64 sums: the f32 kernel is ~u R off a singular line (biot_savart::kernel_f32 docs).
    // (The former case, a free singular wake rolled up by AB2 at 10 steps per cycle, blew up
    // or not depending on how the sums round: step 37 on AVX-512, never on AVX2 or scalar.)
    let (o, _) = run_case(
        "blowup",
        "[solver]\nelements = 20\nduration = 0.001\ntime_step = 1e-5\n[wake]\nmode = \"free\"\ncore_model = \"none\"\nprecision = \"f64\"\nshed_every_steps = 1\nmax_age_cycles = 1e-9\nage_action = \"drop\"\n[output]\nfigures = false\nvtk = false\n",
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("time step 51") && err.contains("wake point velocity"),
        "{err}"
    );
}

#[test]
fn an_unusable_simd_path_is_invalid_input() {
    let o = bin()
        .args(["config", "--print-default"])
        .env("WAKEGAIT_SIMD", "sse9")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("WAKEGAIT_SIMD") && err.contains("sse9") && err.contains("scalar"),
        "{err}"
    );
}

fn header(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .next()
        .unwrap_or_default()
        .to_string()
}

#[test]
fn valid_run_writes_the_contract_files() {
    let (o, out) = run_case("valid", &format!("name = \"small\"\n{SMALL}"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d = out.join("small");
    assert_eq!(
        header(&d.join("forces.csv")),
        "t,fx,fy,fz,mx,my,mz,lift,thrust"
    );
    assert!(header(&d.join("circulation.csv")).starts_with("t,element,s,gamma"));
    assert!(
        header(&d.join("kinematics.csv"))
            .starts_with("t,phase_deg,humerus_deg,radius_deg,sweep_deg,pitch_deg")
    );
    assert_eq!(header(&d.join("wake_points.csv")), "row,col,x,y,z,gamma");
    // 21 rows of forces (t = 0 and 20 steps); 20 wake rows of 9 points.
    assert_eq!(
        std::fs::read_to_string(d.join("forces.csv"))
            .unwrap()
            .lines()
            .count(),
        22
    );
    assert_eq!(
        std::fs::read_to_string(d.join("wake_points.csv"))
            .unwrap()
            .lines()
            .count(),
        1 + 20 * 9
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let c = &summary["cases"][0];
    for key in [
        "name",
        "reference_area_m2",
        "mean_lift_N",
        "mean_thrust_N",
        "elements",
        "steps",
        "wall_time_s",
    ] {
        assert!(!c[key].is_null(), "summary key {key}");
    }
    assert_eq!(c["elements"], 8);
    assert!(d.join("wake").join("wake.pvd").exists());
    // No temporary files are left behind.
    for e in std::fs::read_dir(&d).unwrap() {
        assert!(!e.unwrap().file_name().to_string_lossy().contains(".tmp"));
    }
}

/// Every file under `dir` (relative paths, sorted) with, for a CSV, its header and line count.
fn output_set(dir: &Path) -> Vec<(String, Option<(String, usize)>)> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<(String, Option<(String, usize)>)>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
                continue;
            }
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().to_string();
            let csv = (p.extension().is_some_and(|x| x == "csv")).then(|| {
                let text = std::fs::read_to_string(&p).unwrap();
                (header(&p), text.lines().count())
            });
            out.push((rel, csv));
        }
    }
    let mut out = vec![];
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Issue 19, item 2: a UVLM run of the default case's one-axis wing (small grid, figures and
/// VTK on) writes the same files as the lifting line's, every CSV with the same header and,
/// apart from the rolled-up vortex list, the same number of rows (forces and circulation per
/// step and element, W on the element layout with a row per wake step).
#[test]
fn a_uvlm_run_writes_the_same_outputs() {
    let case = |model: &str| {
        format!(
            "name = \"m\"\n[gait]\nmorphing = \"one-axis\"\n[solver]\nelements = 8\nsteps_per_cycle = 20\ncycles = 1\n[aero]\nmodel = \"{model}\"\n[output]\nvtk_every = 10\n"
        )
    };
    let mut sets = vec![];
    for model in ["ullt", "uvlm"] {
        let (o, out) = run_case(&format!("outputs-{model}"), &case(model));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{model}: {err}");
        // The one-axis gait keeps each wing on its side and its rings unfolded: no warning,
        // null entries.
        assert!(!err.contains("warning"), "{model}: {err}");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert!(summary["cases"][0]["wing_crossing"].is_null(), "{summary}");
        assert!(
            summary["cases"][0]["uvlm_folded_rings"].is_null(),
            "{summary}"
        );
        let mut set = output_set(&out);
        for (name, csv) in &mut set {
            // The number of rolled-up vortices depends on the wake, not on the layout.
            if name.ends_with("wake_vortices.csv") {
                *csv = csv.take().map(|(h, _)| (h, 0));
            }
        }
        // Filament snapshots exist once rows have rolled up: the UVLM sheds at the end of a
        // step (t + Δt), so its first rolled row comes one snapshot earlier.
        set.retain(|(n, _)| !n.contains("filaments_"));
        sets.push(set);
    }
    let names: Vec<&String> = sets[0].iter().map(|(n, _)| n).collect();
    assert!(names.iter().any(|n| n.ends_with("wake_points.csv")));
    assert!(names.iter().any(|n| n.ends_with(".png")));
    assert!(names.iter().any(|n| n.ends_with(".vtp")));
    assert_eq!(sets[0], sets[1]);
}

#[test]
fn print_default_is_a_valid_case_file() {
    let o = bin().args(["config", "--print-default"]).output().unwrap();
    assert!(o.status.success());
    let dir = temp_dir("default");
    let p = dir.join("default.toml");
    std::fs::write(&p, &o.stdout).unwrap();
    let c = bin().arg("check").arg(&p).output().unwrap();
    assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    let text = String::from_utf8_lossy(&c.stdout);
    for name in [
        "one-axis-rectangular",
        "three-axes-rectangular",
        "three-axes-robot",
    ] {
        assert!(text.contains(name));
    }
}

/// `wakegait check` says where a gait's wings cross before anything runs: the three-axes
/// preset's membrane hand wings cross under the UVLM (a warning), the lifting line's pose
/// hand wings do not (its arm roots do, inside the body: no warning). Under the UVLM it also
/// says where the lattice's rings fold (uvlm::folded_rings: the arm roots inside the
/// crossing); the lifting line has no lattice.
#[test]
fn check_warns_where_the_wings_cross() {
    let dir = temp_dir("check-crossing");
    for (model, warns) in [("uvlm", true), ("ullt", false)] {
        let p = dir.join(format!("{model}.toml"));
        std::fs::write(
            &p,
            format!(
                "name = \"x\"\n[gait]\nmorphing = \"three-axes\"\n[aero]\nmodel = \"{model}\"\n"
            ),
        )
        .unwrap();
        let c = bin().arg("check").arg(&p).output().unwrap();
        let err = String::from_utf8_lossy(&c.stderr);
        assert!(c.status.success(), "{model}: {err}");
        assert!(String::from_utf8_lossy(&c.stdout).contains("x: ok (three-axes morphing"));
        assert_eq!(
            err.contains("warning: case \"x\": the two wings cross the symmetry plane")
                && err.contains("the hand wings by"),
            warns,
            "{model}: {err}"
        );
        assert_eq!(
            err.contains("warning: case \"x\": UVLM rings fold"),
            warns,
            "{model}: {err}"
        );
    }
}

#[test]
fn a_case_may_replace_the_inherited_time_grid() {
    // Top level gives steps_per_cycle/cycles; a [[case]] switching to duration/time_step
    // replaces them instead of conflicting with them. Setting both kinds in one table is an error.
    let dir = temp_dir("time-grid");
    let p = dir.join("c.toml");
    std::fs::write(
        &p,
        "[solver]\nsteps_per_cycle = 40\ncycles = 2\n[[case]]\nname = \"a\"\n[[case]]\nname = \"b\"\nsolver = { duration = 0.6, time_step = 0.01 }\n",
    )
    .unwrap();
    let c = bin().arg("check").arg(&p).output().unwrap();
    assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    assert!(
        String::from_utf8_lossy(&c.stdout)
            .contains("b: ok (three-axes morphing, 40 elements, 60 steps")
    );
    assert_input_error(
        "time-grid-both",
        "[solver]\nsteps_per_cycle = 40\nduration = 0.6\ntime_step = 0.01\n",
        &["solver.steps_per_cycle", "solver.duration"],
    );
}

/// A small free-wake run with figures and VTK: every PNG decodes with a non-trivial picture,
/// every `.vtp`/`.vti` parses with the point/cell counts it declares, and the `.pvd` indexes
/// list existing files (DESIGN.md §11; issue 4's "every figure file is a valid PNG").
#[test]
fn figures_and_vtk_files_of_a_run_are_valid() {
    use wakegait_io::vtk::{read_imagedata, read_polydata, read_pvd};
    let (o, out) = run_case(
        "figures",
        "name = \"fig\"\n[solver]\nelements = 8\nsteps_per_cycle = 20\ncycles = 2\n[output]\nvtk_every = 10\n",
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Progress bars stay quiet when stderr is not a terminal (here: a pipe).
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !err.contains('\r') && !err.contains("steps") && err.lines().count() == 1,
        "stderr: {err:?}"
    );
    let d = out.join("fig");
    let figs: Vec<_> = std::fs::read_dir(d.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    for name in [
        "forces.png",
        "circulation.png",
        "wake_structure.png",
        "sections.png",
        "wing_gamma.png",
    ] {
        assert!(
            figs.iter().any(|p| p.ends_with(name)),
            "missing figure {name}"
        );
    }
    assert_eq!(
        figs.iter()
            .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("iso_"))
            .count(),
        3
    );
    for p in &figs {
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(p).unwrap()));
        let mut reader = decoder
            .read_info()
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert!(
            info.width >= 400 && info.height >= 300,
            "{}: {}×{}",
            p.display(),
            info.width,
            info.height
        );
        // Non-trivial content: many distinct colours, not a blank canvas.
        let px = info.color_type.samples();
        let mut colours = std::collections::HashSet::new();
        for c in buf[..info.buffer_size()].chunks(px) {
            colours.insert(c.to_vec());
        }
        assert!(
            colours.len() > 50,
            "{}: only {} colours",
            p.display(),
            colours.len()
        );
    }
    let wake = d.join("wake");
    let mut polys = 0;
    for e in std::fs::read_dir(&wake).unwrap() {
        let p = e.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        match p.extension().and_then(|x| x.to_str()) {
            Some("vtp") => {
                let pd = read_polydata(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                assert!(
                    !pd.points.is_empty()
                        || p.file_name().unwrap().to_string_lossy().starts_with("iso_")
                );
                polys += 1;
            }
            Some("vti") => {
                let g = read_imagedata(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                assert_eq!(
                    g.point_data[0].values.len(),
                    g.dims.iter().product::<usize>()
                );
            }
            Some("pvd") => {
                for entry in read_pvd(&text).unwrap() {
                    assert!(
                        wake.join(&entry.file).exists(),
                        "{} lists {}",
                        p.display(),
                        entry.file
                    );
                }
            }
            _ => {}
        }
    }
    // 5 snapshots (steps 0, 10, …, 40) × wing + wake, plus 4 iso-levels × 3 phases.
    assert!(polys >= 10 + 12, "{polys} .vtp files");
}

/// The UVLM on the three-axes preset (ruled hand-wing membrane, a wake with two columns per
/// wrist) runs through the whole output chain, figures included (the field lattice used to
/// index the wrist columns as blade-element columns and panic), and says that its wings cross
/// under the body (uvlm.rs "Known limit"; the preset's membrane hand wings cross by 17 mm at
/// 100 steps per cycle, validation_uvlm_geometry.rs): a warning on stderr and the
/// `wing_crossing` entry of summary.json; and that rings of its lattice fold there (uvlm/folds.rs:
/// measured at these panels, 2 steps at 90°–120°, an arm root's ring 36.7 mm outside).
#[test]
fn uvlm_three_axes_run_writes_its_figures() {
    let toml = r#"
name = "uvlm3"
[gait]
morphing = "three-axes"
[solver]
elements = 8
steps_per_cycle = 12
cycles = 1
[aero]
model = "uvlm"
chordwise_panels = 2
[wake]
mode = "prescribed"
[output]
figures = true
vtk = false
"#;
    let (o, out) = run_case("uvlm3", toml);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("warning: case \"uvlm3\": the two wings cross the symmetry plane")
            && err.contains("the hand wings by"),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let c = &summary["cases"][0]["wing_crossing"];
    // At 12 steps per cycle the steps at 90° and 120° are among the crossing ones (72°–126°).
    assert!(c["steps"].as_u64().unwrap() >= 2, "{c}");
    let depth = c["hand_wings"]["depth_m"].as_f64().unwrap();
    assert!(depth > 0.005 && depth <= 0.0173, "{c}");
    assert_eq!(c["hand_wings"]["edge"], "trailing", "{c}");
    let f = &summary["cases"][0]["uvlm_folded_rings"];
    assert!(
        err.contains("warning: case \"uvlm3\": UVLM rings fold"),
        "{err}"
    );
    assert!(f["steps"].as_u64().unwrap() >= 1, "{f}");
    assert!(
        f["first_phase_deg"].as_f64().unwrap() >= c["first_phase_deg"].as_f64().unwrap() - 1e-9
            && f["last_phase_deg"].as_f64().unwrap()
                <= c["last_phase_deg"].as_f64().unwrap() + 1e-9,
        "{f} within {c}"
    );
    assert_eq!(f["deepest"]["segment"], "arm", "{f}");
    let figs = out.join("uvlm3").join("figures");
    for f in ["wing_gamma.png", "forces.png"] {
        let len = std::fs::metadata(figs.join(f))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(len > 1000, "{f}: {len} bytes");
    }
}
