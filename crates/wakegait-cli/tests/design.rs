//! `wakegait design` end to end (DESIGN.md §9, §11): twin experiments through the binary for
//! each method, resume after a kill and after a budget stop, bad targets and bad `[design]`
//! sections (exit 2, nothing written), a target written by `wakegait run` at another
//! resolution, and the shipped bat-reference example against the built-in target.
//!
//! Cases are small (16 elements, 30 steps per cycle, 2 cycles, prescribed wake: a few ms per
//! evaluation); the kill test uses 24 elements and 60 steps so that the search runs long
//! enough to be interrupted. Tolerances of the twin experiments: the core tests
//! (`wakegait-core/tests/design.rs`) derive the linearised bound from the cost landscape
//! (c_p to ≈ 4e-5 m and Λ_d to ≈ 0.03° for an RMS of 0.01 mm); here, through CSV and JSON,
//! the looser 1 mm and 0.5° check that the command line delivers the same recovery, and the
//! grid's best node must lie within one grid spacing of the truth.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wakegait"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wakegait-design-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const TRUE_CP: f64 = 0.143;
const TRUE_SWEEP: f64 = 17.3;

fn solver(elements: usize, spc: usize, cycles: usize) -> String {
    format!(
        "[solver]\nelements = {elements}\nsteps_per_cycle = {spc}\ncycles = {cycles}\n[wake]\nmode = \"prescribed\"\n[output]\nvtk = false\nfigures = false\n"
    )
}

fn truth(elements: usize, spc: usize) -> String {
    format!(
        "name = \"truth\"\n[gait]\nmorphing = \"three-axes\"\n[wing]\nplanform = \"armwing\"\nproximal_chord = {TRUE_CP}\ndistal_sweep_deg = {TRUE_SWEEP}\n{}",
        solver(elements, spc, 2)
    )
}

/// A design case file (small layout) with the given `[design]` body (without the variables).
fn design_case(design: &str) -> String {
    format!(
        "name = \"d\"\n[gait]\nmorphing = \"three-axes\"\n[wing]\nplanform = \"armwing\"\n{}[design]\n{design}\n[design.variables]\nproximal_chord = [0.08, 0.20]\ndistal_sweep_deg = [0.0, 40.0]\n",
        solver(16, 30, 2)
    )
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn run_design(case: &Path, out: &Path, resume: bool) -> Output {
    let mut c = bin();
    c.arg("design").arg(case).arg("--out").arg(out);
    if resume {
        c.arg("--resume");
    }
    c.output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Data rows of an evaluations.csv (header dropped).
fn log_rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn twin_experiment_each_method_from_the_command_line() {
    let dir = temp_dir("twin");
    write(&dir, "truth.toml", &truth(16, 30));
    for (method, extra) in [
        ("grid", "grid_points = 7\nmax_evaluations = 49"),
        ("nelder-mead", "max_evaluations = 150"),
        ("cma-es", "max_evaluations = 200"),
    ] {
        let case = write(
            &dir,
            &format!("{method}.toml"),
            &design_case(&format!(
                "target = {{ case = \"truth.toml\" }}\nmethod = \"{method}\"\n{extra}"
            )),
        );
        let out = dir.join(format!("out-{method}"));
        let o = run_design(&case, &out, false);
        assert_eq!(o.status.code(), Some(0), "{method}: {}", stderr(&o));
        let d = json(&out.join("design.json"));
        let cp = d["best"]["proximal_chord"].as_f64().unwrap();
        let sweep = d["best"]["distal_sweep_deg"].as_f64().unwrap();
        let rms = d["rms_mm"].as_f64().unwrap();
        println!(
            "{method}: c_p {cp:.6} m, Λ_d {sweep:.4} deg, RMS {rms:.4} mm, {} evaluations",
            d["evaluations"]
        );
        assert_eq!(d["method"], method);
        for key in ["cost_m2", "evaluations", "wall_time_s"] {
            assert!(d[key].is_number(), "{method}: design.json {key}");
        }
        assert!((d["cost_m2"].as_f64().unwrap().sqrt() * 1e3 - rms).abs() < 1e-9);
        // The best design's wing crossing (uvlm::wing_crossing) is in design.json, and under
        // the lifting line a warning is printed exactly when its hand wings cross.
        let crossing = d
            .get("best_wing_crossing")
            .expect("design.json best_wing_crossing");
        let hands = !crossing.is_null() && !crossing["hand_wings"].is_null();
        // The UVLM's folded rings (uvlm::folded_rings): null under the lifting line.
        assert!(
            d.get("best_uvlm_folded_rings")
                .expect("design.json best_uvlm_folded_rings")
                .is_null()
        );
        assert_eq!(
            stderr(&o).contains("(best design)\": the two wings cross"),
            hands,
            "{crossing}"
        );
        if method == "grid" {
            assert!((cp - TRUE_CP).abs() <= 0.02 && (sweep - TRUE_SWEEP).abs() <= 40.0 / 6.0);
            assert!(out.join("figures/rms_map.png").exists());
        } else {
            assert!((cp - TRUE_CP).abs() < 1e-3, "{method}: c_p {cp}");
            assert!((sweep - TRUE_SWEEP).abs() < 0.5, "{method}: sweep {sweep}");
            assert!(rms < 0.05, "{method}: RMS {rms} mm");
        }
        for f in [
            "figures/wake_comparison.png",
            "figures/convergence.png",
            "target_wake_points.csv",
            "best_wake_points.csv",
        ] {
            assert!(out.join(f).exists(), "{method}: {f}");
        }
        let log = std::fs::read_to_string(out.join("evaluations.csv")).unwrap();
        assert!(log.starts_with(
            "index,proximal_chord,distal_sweep_deg,cost_m2,rms_mm,circulation_rms_m2_s,status,reason,wall_time_s\n"
        ));
        assert_eq!(
            log.lines().count() - 1,
            d["evaluations"].as_u64().unwrap() as usize,
            "{method}: one log row per evaluation"
        );
    }
}

/// Distinct (x, cost) rows of a log, and whether any design appears twice.
fn row_set(path: &Path) -> (BTreeSet<(String, String, String)>, bool) {
    let rows = log_rows(path);
    let mut set = BTreeSet::new();
    let mut xs = BTreeSet::new();
    let mut repeated = false;
    for r in &rows {
        repeated |= !xs.insert((r[1].clone(), r[2].clone()));
        set.insert((r[1].clone(), r[2].clone(), r[3].clone()));
    }
    (set, repeated)
}

#[test]
fn resume_after_a_kill_repeats_nothing_and_ends_the_same() {
    // A mid-size layout (24 elements, 60 steps per cycle: ≈ 20 ms per evaluation in the test
    // profile) so that the kill lands mid-search.
    let dir = temp_dir("kill");
    write(&dir, "truth.toml", &truth(24, 60));
    let text = design_case(
        "target = { case = \"truth.toml\" }\nmethod = \"cma-es\"\nmax_evaluations = 60",
    )
    .replace(&solver(16, 30, 2), &solver(24, 60, 2));
    let case = write(&dir, "case.toml", &text);
    let reference = dir.join("reference");
    let o = run_design(&case, &reference, false);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    let out = dir.join("killed");
    let mut child = bin()
        .arg("design")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let log = out.join("evaluations.csv");
    let started = Instant::now();
    let mut killed = false;
    while started.elapsed() < Duration::from_secs(120) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        let lines = std::fs::read_to_string(&log)
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if lines > 8 {
            child.kill().unwrap();
            killed = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.wait();
    assert!(killed, "the search finished before it could be interrupted");
    assert!(
        !out.join("design.json").exists(),
        "interrupted before the end"
    );
    let before = log_rows(&log).len();
    println!("killed after {before} logged evaluations");
    assert!(before < 60, "{before} evaluations logged before the kill");

    let o = run_design(&case, &out, true);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (a, b) = (
        json(&reference.join("design.json")),
        json(&out.join("design.json")),
    );
    assert_eq!(a["best"], b["best"]);
    assert_eq!(a["cost_m2"], b["cost_m2"]);
    assert_eq!(a["evaluations"], b["evaluations"]);
    let reused = b["reused_evaluations"].as_u64().unwrap() as usize;
    assert!(
        reused >= before.saturating_sub(1) && reused <= before,
        "{reused} reused of {before}"
    );
    assert_eq!(
        b["new_evaluations"].as_u64().unwrap() as usize + reused,
        a["evaluations"].as_u64().unwrap() as usize
    );
    let (ra, dup_a) = row_set(&reference.join("evaluations.csv"));
    let (rb, dup_b) = row_set(&log);
    assert!(!dup_a && !dup_b, "no design evaluated twice");
    assert_eq!(ra, rb, "the same designs with the same costs");
}

#[test]
fn resume_after_a_budget_stop_continues_the_same_search() {
    let dir = temp_dir("budget");
    write(&dir, "truth.toml", &truth(16, 30));
    let case_with = |n: usize| {
        design_case(&format!(
            "target = {{ case = \"truth.toml\" }}\nmethod = \"nelder-mead\"\nmax_evaluations = {n}"
        ))
    };
    let full = write(&dir, "full.toml", &case_with(40));
    let o = run_design(&full, &dir.join("full"), false);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let short = write(&dir, "short.toml", &case_with(12));
    let out = dir.join("grown");
    let o = run_design(&short, &out, false);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(log_rows(&out.join("evaluations.csv")).len(), 12);
    // The budget is not part of the fingerprint: a larger one continues the search.
    let o = run_design(&full, &out, true);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (a, b) = (
        json(&dir.join("full/design.json")),
        json(&out.join("design.json")),
    );
    assert_eq!(a["best"], b["best"]);
    assert_eq!(b["reused_evaluations"], 12);
    assert_eq!(b["new_evaluations"], 28);
    let (ra, _) = row_set(&dir.join("full/evaluations.csv"));
    let (rb, dup) = row_set(&out.join("evaluations.csv"));
    assert!(!dup);
    assert_eq!(ra, rb);
    // A changed target is refused.
    write(&dir, "truth.toml", &truth(16, 30).replace("0.143", "0.150"));
    let o = run_design(&full, &out, true);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
}

fn assert_input_error(tag: &str, case_text: &str, files: &[(&str, &str)], must_contain: &[&str]) {
    let dir = temp_dir(tag);
    for (name, text) in files {
        write(&dir, name, text);
    }
    let case = write(&dir, "case.toml", case_text);
    let out = dir.join("out");
    let o = run_design(&case, &out, false);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{tag}: exit code, stderr: {err}");
    for m in must_contain {
        assert!(err.contains(m), "{tag}: stderr should contain {m:?}: {err}");
    }
    assert!(
        !out.exists(),
        "{tag}: nothing may be written on invalid input"
    );
}

#[test]
fn bad_targets_are_input_errors() {
    let file_target = design_case("target = \"target.csv\"");
    assert_input_error("missing-file", &file_target, &[], &["target.csv"]);
    assert_input_error(
        "wrong-columns",
        &file_target,
        &[("target.csv", "row,col,a,b,c\n0,0,1,2,3\n")],
        &["target.csv", "x, y, z"],
    );
    let grid = |v: &str| {
        let mut s = String::from("row,col,x,y,z,gamma\n");
        for r in 0..3 {
            for c in 0..3 {
                let x = if r == 1 && c == 2 {
                    v.to_string()
                } else {
                    "0.1".into()
                };
                s.push_str(&format!("{r},{c},{x},0.0,0.0,\n"));
            }
        }
        s
    };
    assert_input_error(
        "nan",
        &file_target,
        &[("target.csv", &grid("NaN"))],
        &["line 7", "x = \"NaN\"", "finite"],
    );
    assert_input_error("empty", &file_target, &[("target.csv", "")], &["empty"]);
    assert_input_error(
        "header-only",
        &file_target,
        &[("target.csv", "row,col,x,y,z,gamma\n")],
        &["no points"],
    );
    let mut holey = grid("0.1");
    holey = holey.replace("1,1,0.1,0.0,0.0,\n", "");
    assert_input_error(
        "missing-point",
        &file_target,
        &[("target.csv", &holey)],
        &["row 1, col 1 is missing"],
    );
    assert_input_error(
        "missing-target-case",
        &design_case("target = { case = \"nope.toml\" }"),
        &[],
        &["nope.toml"],
    );
    assert_input_error(
        "bad-target-type",
        &design_case("target = 3"),
        &[],
        &["design.target", "bat-reference"],
    );
    assert_input_error(
        "no-target",
        &design_case("method = \"grid\""),
        &[],
        &["design.target", "missing"],
    );
}

#[test]
fn bad_design_sections_are_input_errors() {
    let body = |vars: &str| {
        format!(
            "name = \"d\"\n[wing]\nplanform = \"armwing\"\n{}[design]\ntarget = \"bat-reference\"\n[design.variables]\n{vars}\n",
            solver(16, 30, 2)
        )
    };
    assert_input_error(
        "reversed",
        &body("proximal_chord = [0.20, 0.08]"),
        &[],
        &[
            "design.variables.proximal_chord",
            "[0.2, 0.08]",
            "lower < upper",
        ],
    );
    assert_input_error(
        "unknown-variable",
        &body("chord = [0.1, 0.2]"),
        &[],
        &[
            "design.variables.chord",
            "unknown variable",
            "proximal_chord",
        ],
    );
    assert_input_error(
        "not-a-pair",
        &body("distal_sweep_deg = [0.0]"),
        &[],
        &["design.variables.distal_sweep_deg", "[lower, upper]"],
    );
    assert_input_error(
        "out-of-range",
        &body("distal_sweep_deg = [0.0, 95.0]"),
        &[],
        &["design.variables.distal_sweep_deg", "88.9"],
    );
    assert_input_error("no-variables", &body(""), &[], &["design.variables"]);
    assert_input_error(
        "unknown-key",
        &design_case("target = \"bat-reference\"\nmethd = \"grid\""),
        &[],
        &["methd"],
    );
    assert_input_error(
        "unknown-method",
        &design_case("target = \"bat-reference\"\nmethod = \"simplex\""),
        &[],
        &["simplex", "nelder-mead"],
    );
    assert_input_error(
        "grid-too-big",
        &design_case(
            "target = \"bat-reference\"\nmethod = \"grid\"\ngrid_points = 20\nmax_evaluations = 150",
        ),
        &[],
        &["design.grid_points", "400", "150"],
    );
    assert_input_error(
        "option-for-other-method",
        &design_case("target = \"bat-reference\"\nmethod = \"grid\"\nseed = 3"),
        &[],
        &["design.seed", "cma-es"],
    );
    assert_input_error(
        "start-outside",
        &design_case("target = \"bat-reference\"\nstart = { proximal_chord = 0.5 }"),
        &[],
        &["design.start.proximal_chord", "bounds"],
    );
    assert_input_error(
        "not-applicable",
        &body("proximal_chord = [0.1, 0.2]")
            .replace("planform = \"armwing\"", "planform = \"rectangular\""),
        &[],
        &["design.variables.proximal_chord", "armwing"],
    );
    assert_input_error(
        "linkage-scale-needs-linkage",
        &body("linkage_scale = [0.9, 1.1]"),
        &[],
        &["design.variables.linkage_scale", "kinetic-sculpture"],
    );
    assert_input_error(
        "wake-off",
        &design_case("target = \"bat-reference\"")
            .replace("mode = \"prescribed\"", "mode = \"off\""),
        &[],
        &["wake.mode", "off"],
    );
    assert_input_error(
        "no-design-section",
        &format!("name = \"d\"\n{}", solver(16, 30, 2)),
        &[],
        &["design", "missing"],
    );
    assert_input_error(
        "two-cases",
        &format!(
            "{}[[case]]\nname = \"a\"\n[[case]]\nname = \"b\"\n",
            design_case("target = \"bat-reference\"").replace("name = \"d\"\n", "")
        ),
        &[],
        &["2 cases", "one case"],
    );
}

#[test]
fn a_run_output_at_another_resolution_is_a_valid_target() {
    // `wakegait run` writes the truth at 24 elements and 48 steps per cycle; the design runs
    // on 16 x 30 and resamples. At the true design the cost is interpolation error only.
    let dir = temp_dir("resample");
    let truth_case = write(&dir, "truth.toml", &truth(24, 48));
    let o = bin()
        .arg("run")
        .arg(&truth_case)
        .arg("--out")
        .arg(dir.join("runs"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.join("runs/truth/wake_points.csv").exists());
    let case = write(
        &dir,
        "design.toml",
        &design_case(
            "target = \"runs/truth/wake_points.csv\"\nmethod = \"nelder-mead\"\nmax_evaluations = 2\nstart = { proximal_chord = 0.143, distal_sweep_deg = 17.3 }\ninitial_step = 0.05",
        ),
    );
    let o = run_design(&case, &dir.join("out"), false);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rows = log_rows(&dir.join("out/evaluations.csv"));
    let at_truth = rows
        .iter()
        .find(|r| r[1] == "0.143" && r[2] == "17.3")
        .expect("the start design is evaluated");
    let rms_truth: f64 = at_truth[4].parse().unwrap();
    let rms_other: f64 = rows
        .iter()
        .find(|r| r[1] != "0.143" || r[2] != "17.3")
        .unwrap()[4]
        .parse()
        .unwrap();
    println!(
        "resampled run output: RMS {rms_truth:.4} mm at the true design, {rms_other:.3} mm one step away"
    );
    assert!(rms_truth < 0.5, "{rms_truth} mm");
    assert!(rms_truth < 0.1 * rms_other);
}

#[test]
fn the_bat_reference_example_is_the_builtin_target() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let example = wakegait_io::config::load_cases(&root.join("examples/bat-reference.toml"))
        .unwrap()
        .remove(0);
    let robot = wakegait_io::config::load_cases(&root.join("examples/robot-design.toml"))
        .unwrap()
        .remove(0);
    let built_in = wakegait_core::design::BatReference::default()
        .scaled(&robot.params)
        .unwrap();
    assert_eq!(example.params.wing, built_in.params.wing);
    use wakegait_core::kinematics::{FourierSeries, Morphing};
    let (Morphing::ThreeAxes(a), Morphing::ThreeAxes(b)) =
        (&example.params.gait.left, &built_in.params.gait.left)
    else {
        panic!("three-axes gaits expected")
    };
    // The built-in's coefficients as the example file writes them (to regenerate the file).
    for (name, f) in [
        ("humerus", &b.humerus),
        ("radius", &b.radius),
        ("sweep", &b.sweep),
        ("pitch", &b.pitch),
    ] {
        let deg = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{:.6}", x.to_degrees()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        eprintln!(
            "[gait.shape.{name}]\nmean = {:.6}\ncos = [{}]\nsin = [{}]\n",
            f.mean.to_degrees(),
            deg(&f.cos),
            deg(&f.sin)
        );
    }
    eprintln!(
        "St {:.3}, humerus amplitude {:.2} deg, fold {:.2} deg, feathering {:.2} deg",
        built_in.strouhal, built_in.flap_amplitude_deg, built_in.fold_deg, built_in.feather_deg
    );
    let close = |x: &FourierSeries, y: &FourierSeries| {
        let tol = 2e-6_f64.to_radians();
        assert!((x.mean - y.mean).abs() < tol, "{x:?} {y:?}");
        for (p, q) in x.cos.iter().zip(&y.cos).chain(x.sin.iter().zip(&y.sin)) {
            assert!((p - q).abs() < tol, "{x:?} {y:?}");
        }
    };
    close(&a.humerus, &b.humerus);
    close(&a.radius, &b.radius);
    close(&a.sweep, &b.sweep);
    close(&a.pitch, &b.pitch);
    assert_eq!(
        example.params.gait.frequency,
        built_in.params.gait.frequency
    );
}

/// The physical-wake design files (issue 18 item 7, docs/design.md, "On the physical wake")
/// parse, carry a `[design]` table, and run on the physical wake: Bhagwat–Leishman cores with
/// the strain correction, roll-up and every row free, in the design and in the twin's truth
/// alike.
#[test]
fn the_physical_wake_design_examples_use_the_physical_wake() {
    use wakegait_core::wake::CoreGrowthLaw;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    for (file, design) in [
        ("design-twin-physical.toml", true),
        ("design-twin-physical-local.toml", true),
        ("robot-design-physical.toml", true),
        ("twin-truth-physical.toml", false),
    ] {
        let case = wakegait_io::config::load_cases(&root.join(file))
            .unwrap_or_else(|e| panic!("{file}: {e}"))
            .remove(0);
        assert_eq!(case.design.is_some(), design, "{file}");
        let w = &case.params.wake;
        let growth = w.core_growth.expect("core growth");
        assert!(
            matches!(growth.law, CoreGrowthLaw::BhagwatLeishman { .. }),
            "{file}: {growth:?}"
        );
        assert!(growth.strain_correction, "{file}");
        assert!(w.rollup.is_some(), "{file}");
        assert!(w.age_limit.is_none(), "{file}: every row free");
    }
}
