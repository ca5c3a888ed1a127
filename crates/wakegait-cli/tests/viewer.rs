//! `wakegait run --view` and `wakegait view DIR` (the browser viewer): the folder layout, one
//! well-formed `.glb` per case and shown step with the named nodes, the base64 script twins
//! decode to the same bytes, and a folder without VTK files is invalid input (exit 2). The
//! Khronos validator and the headless-browser test run in `.ci/run` (`tests/viewer/*.mjs`).

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wakegait"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wakegait-viewer-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn u32_at(b: &[u8], i: usize) -> usize {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]) as usize
}

/// The JSON chunk of a `.glb` (after checking the header and chunk lengths).
fn glb_json(b: &[u8]) -> serde_json::Value {
    assert_eq!(&b[0..4], b"glTF");
    assert_eq!(u32_at(b, 4), 2);
    assert_eq!(u32_at(b, 8), b.len());
    let j = u32_at(b, 12);
    assert_eq!(&b[16..20], b"JSON");
    serde_json::from_slice(&b[20..20 + j]).unwrap()
}

/// The base64 twin's bytes (the io crate's RFC 4648 decoder, tested there).
fn decode_base64(s: &str) -> Vec<u8> {
    wakegait_io::vtk::base64_decode(s).expect("valid base64")
}

const CASE: &str = r#"
name = "view-test"
[solver]
elements = 8
steps_per_cycle = 20
cycles = 2
[wake]
mode = "free"
[output]
vtk_every = 5
"#;

#[test]
fn run_view_writes_one_glb_per_step_with_script_twins() {
    let dir = temp_dir("run");
    let case = dir.join("case.toml");
    std::fs::write(&case, CASE).unwrap();
    let out = dir.join("out");
    let o = bin()
        .args([
            "run".as_ref(),
            case.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--view".as_ref(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = out.join("viewer");
    for f in [
        "index.html",
        "manifest.js",
        "three.bundle.js",
        "LICENSE-three",
    ] {
        assert!(v.join(f).is_file(), "{f}");
    }
    let manifest = std::fs::read_to_string(v.join("manifest.js")).unwrap();
    let json = manifest
        .trim()
        .strip_prefix("window.WAKEGAIT_VIEWER = ")
        .and_then(|s| s.strip_suffix(';'))
        .unwrap();
    let m: serde_json::Value = serde_json::from_str(json).unwrap();
    let steps = m["cases"][0]["steps"].as_array().unwrap();
    // vtk_every = 5 over 40 steps: steps 0, 5, …, 40, plus the figure phases.
    assert!(steps.len() >= 9, "{} steps", steps.len());
    let mut iso_seen = false;
    for s in steps {
        let step = s["step"].as_u64().unwrap();
        let glb = std::fs::read(v.join(format!("data/0/{step:05}.glb"))).unwrap();
        let doc = glb_json(&glb);
        let names: Vec<&str> = doc["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n["name"].as_str().unwrap())
            .collect();
        assert_eq!(names[0], "wing");
        if step > 0 {
            assert_eq!(names[1], "wake", "step {step}");
        }
        for tag in s["iso"].as_array().unwrap() {
            iso_seen = true;
            assert!(names.contains(&format!("iso_{}", tag.as_str().unwrap()).as_str()));
        }
        let script = std::fs::read_to_string(v.join(s["script"].as_str().unwrap())).unwrap();
        let b64 = script
            .split('"')
            .nth(3)
            .expect("script sets WAKEGAIT_GLB[key] = \"...\"");
        assert_eq!(decode_base64(b64), glb, "step {step}");
    }
    assert!(iso_seen, "the figure phases carry iso-surfaces");
    // `wakegait view` on the same folder writes the same files.
    let first = std::fs::read(v.join("data/0/00040.glb")).unwrap();
    let o = bin().arg("view").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(v.join("data/0/00040.glb")).unwrap(), first);
}

#[test]
fn view_without_vtk_files_is_invalid_input() {
    let dir = temp_dir("novtk");
    let case = dir.join("case.toml");
    std::fs::write(
        &case,
        CASE.replace("vtk_every = 5", "vtk = false\nfigures = false"),
    )
    .unwrap();
    let out = dir.join("out");
    let o = bin()
        .args([
            "run".as_ref(),
            case.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let o = bin().arg("view").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("output.vtk = true"), "{err}");
    assert!(!out.join("viewer").exists());
    let missing: &Path = &dir.join("nothing-here");
    let o = bin().arg("view").arg(missing).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}
