//! A corrupt `--resume` input end to end (issue 13, DESIGN.md §11): `wakegait design --resume`
//! given a corrupt `evaluations.csv` or `design_input.json` is an input error — exit code 2,
//! the message naming the file and, for the log, the line and the field — and it writes
//! nothing: every file of the output folder is left byte for byte as it was, and no file is
//! added. The pipeline runs in-process through the CLI's library (`wakegait_cli::design`)
//! for each corruption, and once through the built binary for the exit code itself. The
//! parser alone is fuzzed with 10⁴ (CI) to 10⁶ inputs in `crates/wakegait-io/tests/fuzz_inputs.rs`.
//!
//! Case: 16 elements, 30 steps per cycle, 2 cycles, prescribed wake (a few ms per evaluation),
//! a Nelder–Mead search of 8 evaluations against a twin target.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use wakegait_cli::design::design;

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wakegait-resume-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const SOLVER: &str = "[solver]\nelements = 16\nsteps_per_cycle = 30\ncycles = 2\n[wake]\nmode = \"prescribed\"\n[output]\nvtk = false\nfigures = false\n";

/// Writes the twin target and the design case into `dir`; returns the case file.
fn design_files(dir: &Path) -> PathBuf {
    std::fs::write(
        dir.join("truth.toml"),
        format!("name = \"truth\"\n[gait]\nmorphing = \"three-axes\"\n[wing]\nplanform = \"armwing\"\nproximal_chord = 0.143\ndistal_sweep_deg = 17.3\n{SOLVER}"),
    )
    .unwrap();
    let case = dir.join("design.toml");
    std::fs::write(
        &case,
        format!("name = \"d\"\n[gait]\nmorphing = \"three-axes\"\n[wing]\nplanform = \"armwing\"\n{SOLVER}[design]\ntarget = {{ case = \"truth.toml\" }}\nmethod = \"nelder-mead\"\nmax_evaluations = 8\n[design.variables]\nproximal_chord = [0.08, 0.20]\ndistal_sweep_deg = [0.0, 40.0]\n"),
    )
    .unwrap();
    case
}

/// Every file below `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(p.clone(), std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

fn copy_dir(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    for (p, bytes) in snapshot(from) {
        let q = to.join(p.strip_prefix(from).unwrap());
        std::fs::create_dir_all(q.parent().unwrap()).unwrap();
        std::fs::write(q, bytes).unwrap();
    }
}

#[test]
fn a_corrupt_resume_input_exits_2_and_writes_nothing() {
    let dir = temp_dir("corrupt");
    let case = design_files(&dir);
    let good = dir.join("good");
    if let Err(f) = design(&case, &good, false) {
        panic!("the uncorrupted design failed: {f}");
    }
    let log = std::fs::read_to_string(good.join("evaluations.csv")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    assert!(lines.len() >= 4, "{log}");
    let replace = |n: usize, line: &str| {
        let mut l = lines.clone();
        l[n] = line;
        format!("{}\n", l.join("\n"))
    };
    let field = |n: usize, j: usize, value: &str| {
        let mut f: Vec<&str> = lines[n].split(',').collect();
        f[j] = value;
        replace(n, &f.join(","))
    };
    // (corrupted file, its text, what the message must hold)
    let corruptions: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "evaluations.csv",
            replace(0, "index,proximal_chord,cost_m2"),
            vec!["line 1", "header"],
        ),
        (
            "evaluations.csv",
            field(2, 1, "0.1x"),
            vec!["line 3", "proximal_chord = \"0.1x\""],
        ),
        (
            "evaluations.csv",
            field(1, 2, "NaN"),
            vec!["line 2", "distal_sweep_deg = NaN"],
        ),
        (
            "evaluations.csv",
            field(3, 3, "-1e-6"),
            vec!["line 4", "cost_m2"],
        ),
        (
            "evaluations.csv",
            field(2, 6, "done"),
            vec!["line 3", "status \"done\""],
        ),
        (
            "evaluations.csv",
            replace(2, "1,0.1"),
            vec!["line 3", "2 fields, expected 9"],
        ),
        (
            "evaluations.csv",
            field(1, 0, "-1"),
            vec!["line 2", "index"],
        ),
        (
            "design_input.json",
            "{\"fingerprint\": ".into(),
            vec!["design_input.json"],
        ),
        (
            "design_input.json",
            "{\"fingerprint\": \"0000000000000000\"}".into(),
            vec!["fingerprint", "written for another case"],
        ),
    ];
    for (k, (file, text, needles)) in corruptions.iter().enumerate() {
        let out = dir.join(format!("corrupt-{k}"));
        copy_dir(&good, &out);
        std::fs::write(out.join(file), text).unwrap();
        let before = snapshot(&out);
        let f = match design(&case, &out, true) {
            Ok(()) => panic!("corruption {k} of {file} was accepted:\n{text}"),
            Err(f) => f,
        };
        let msg = f.to_string();
        assert_eq!(f.exit_code(), 2, "{k}: {msg}");
        assert!(msg.contains("--resume") && msg.contains(file), "{k}: {msg}");
        for n in needles {
            assert!(msg.contains(n), "{k}: {msg:?} lacks {n:?}");
        }
        assert_eq!(snapshot(&out), before, "{k}: the output folder changed");
    }

    // The binary maps the same failure to exit code 2 and prints the message.
    let out = dir.join("corrupt-binary");
    copy_dir(&good, &out);
    std::fs::write(out.join("evaluations.csv"), field(2, 1, "0.1x")).unwrap();
    let before = snapshot(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_wakegait"))
        .arg("design")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .arg("--resume")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("error: --resume:") && stderr.contains("line 3: proximal_chord"),
        "{stderr}"
    );
    assert_eq!(
        snapshot(&out),
        before,
        "the binary changed the output folder"
    );

    // The uncorrupted log resumes: nothing new to evaluate, the same best design.
    let again = dir.join("resumed");
    copy_dir(&good, &again);
    if let Err(f) = design(&case, &again, true) {
        panic!("resuming the uncorrupted log failed: {f}");
    }
    let best = |d: &Path| {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("design.json")).unwrap()).unwrap();
        (v["best"].clone(), v["new_evaluations"].clone())
    };
    assert_eq!(best(&again).0, best(&good).0);
    assert_eq!(best(&again).1, 0);
    let _ = std::fs::remove_dir_all(&dir);
}
