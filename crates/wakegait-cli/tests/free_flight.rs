//! Free flight end to end (issues 11, 21): `wakegait trim` on the governor example (trims,
//! residual below 1e-3) and on the paper condition (no trim, says why, exit 0); `wakegait run`
//! of the governor example keeps the pitch band and the sink-rate band at every step of its 10
//! cycles with every decision admissible, from the trim and from ±3° and +5° pitch (the starts
//! of issue 21's table the seed's averaged governor lost), and the same start with the trim
//! primer held fixed (no governor) leaves them; from +13° no primer keeps the bands, and
//! the run says so (stderr and `summary.json`) at cycle 0, before the band is left.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wakegait"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wakegait-free-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn example(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    std::fs::read_to_string(p).unwrap()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn trim(tag: &str, toml: &str) -> serde_json::Value {
    let d = temp_dir(tag);
    let case = d.join("case.toml");
    std::fs::write(&case, toml).unwrap();
    let out = bin()
        .arg("trim")
        .arg(&case)
        .arg("--out")
        .arg(d.join("out"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dir = std::fs::read_dir(d.join("out"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let mut v = json(&dir.join("trim.json"));
    v["stdout"] = String::from_utf8_lossy(&out.stdout).into();
    v
}

#[test]
fn governor_example_trims_with_a_small_residual() {
    let t = trim("trim-ok", &example("free-flight.toml"));
    assert_eq!(t["trimmed"], true, "{t}");
    for r in t["residual_acceleration_mps2"].as_array().unwrap() {
        assert!(r.as_f64().unwrap().abs() < 1e-3, "{t}");
    }
    // Level flight: the lift carries the weight.
    let (l, w) = (
        t["mean_lift_N"].as_f64().unwrap(),
        t["weight_N"].as_f64().unwrap(),
    );
    assert!((l - w).abs() < 1e-3 * w, "{t}");
}

#[test]
fn paper_condition_has_no_trim_and_says_why() {
    let t = trim("trim-paper", &example("free-flight-paper.toml"));
    assert_eq!(t["trimmed"], false, "{t}");
    let reason = t["reason"].as_str().unwrap();
    assert!(
        reason.contains("lift") && reason.contains("weight"),
        "{reason}"
    );
    assert!(
        t["max_lift_N"].as_f64().unwrap() < 0.5 * t["weight_N"].as_f64().unwrap(),
        "{t}"
    );
    assert!(t["stdout"].as_str().unwrap().contains("no trim"), "{t}");
}

struct Run {
    pitch: Vec<f64>,
    sink: Vec<f64>,
    dir: PathBuf,
    free_flight: serde_json::Value,
    stderr: String,
}

fn run_ranges(tag: &str, toml: &str) -> (Vec<f64>, Vec<f64>, PathBuf) {
    let r = run_case(tag, toml);
    (r.pitch, r.sink, r.dir)
}

fn run_case(tag: &str, toml: &str) -> Run {
    let d = temp_dir(tag);
    let case = d.join("case.toml");
    std::fs::write(
        &case,
        toml.replace("vtk = false", "vtk = false\nfigures = false"),
    )
    .unwrap();
    let out = bin()
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(d.join("out"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = json(&d.join("out/summary.json"));
    let ff = &s["cases"][0]["free_flight"];
    let v = |k: &str| {
        ff[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    Run {
        pitch: v("pitch_range_deg"),
        sink: v("sink_rate_range_mps"),
        dir: d.join("out/free-flight"),
        free_flight: ff.clone(),
        stderr: String::from_utf8_lossy(&out.stderr).into(),
    }
}

/// The example's pitch band [deg]: its trim 13.97° ± 15° (15.23° before issue 20).
const BAND: (f64, f64) = (-1.03, 28.97);

/// The example with the initial pitch `pitch_deg` (trim 13.97°; 15.23° before issue 20).
fn start_at(pitch_deg: f64) -> String {
    example("free-flight.toml").replace(
        "body_pitch_deg = 18.97 ",
        &format!("body_pitch_deg = {pitch_deg} "),
    )
}

#[test]
fn governor_keeps_its_bands_near_trim_with_every_decision_admissible() {
    // Issue 21: from ±3° the seed's governor left the sink band (1.68 m/s) and from the trim
    // itself it reported 2 infeasible decisions. Starts: trim 13.97° and ±3°.
    for p in [10.97, 13.97, 16.97] {
        let r = run_case(&format!("near-{p}"), &start_at(p));
        println!("start {p}°: pitch {:?} deg, sink {:?} m/s", r.pitch, r.sink);
        assert!(
            r.pitch[0] >= BAND.0 && r.pitch[1] <= BAND.1,
            "{p}: {:?}",
            r.pitch
        );
        assert!(r.sink[0] >= -1.5 && r.sink[1] <= 1.5, "{p}: {:?}", r.sink);
        assert_eq!(r.free_flight["governor_decisions_infeasible"], 0, "{p}");
        assert_eq!(r.free_flight["inside_bands"], true, "{p}");
        // One decision per cycle: 10 cycles at the case's frequency, one more when the primer's
        // higher frequency fits an 11th into the run's duration.
        let decisions = r.free_flight["governor_decisions"]
            .as_array()
            .unwrap()
            .len();
        assert!((10..=11).contains(&decisions), "{p}: {decisions}");
        assert!(!r.stderr.contains("no admissible primer"), "{}", r.stderr);
    }
}

#[test]
fn governor_reports_the_start_it_cannot_hold_before_the_band_is_left() {
    // 26.97° (+13° from the trim): the pitch or the sink rate overshoots its band in the
    // first cycle whatever the primer; the governor says so at cycle 0 with the predicted value
    // of the worst one.
    let r = run_case("far", &start_at(26.97));
    println!(
        "start 26.97°: pitch {:?} deg, sink {:?} m/s",
        r.pitch, r.sink
    );
    assert!(
        r.pitch[1] > BAND.1 || r.sink[0] < -1.5 || r.sink[1] > 1.5,
        "{:?} {:?}",
        r.pitch,
        r.sink
    );
    assert_eq!(r.free_flight["inside_bands"], false);
    assert_eq!(r.free_flight["governor_first_infeasible_cycle"], 0);
    let d = &r.free_flight["governor_decisions"][0];
    assert_eq!(d["admissible"], false);
    let w = &d["predicted_worst"];
    let (value, excess) = (w["value"].as_f64().unwrap(), w["excess"].as_f64().unwrap());
    assert!(excess > 0.0, "{w}");
    match w["constraint"].as_str().unwrap() {
        "pitch" => assert!(!(BAND.0..=BAND.1).contains(&value), "{w}"),
        "sink_rate" => {
            assert!(!(-1.5..=1.5).contains(&value), "{w}");
            // Exact for cycle 0 (before the next decision); later it is a look-ahead with the
            // primer held, which the next decisions may avoid.
            let next = r.free_flight["governor_decisions"][1]["t_s"]
                .as_f64()
                .unwrap();
            if w["t_s"].as_f64().unwrap() <= next {
                assert!(r.sink[0] < -1.5 || r.sink[1] > 1.5, "{:?}", r.sink);
            }
        }
        other => panic!("unexpected constraint {other}: {w}"),
    }
    assert!(
        r.stderr.contains("no admissible primer for cycle 0"),
        "{}",
        r.stderr
    );
    // The prediction of cycle 0 is exact: the predicted worst pitch is the flown one if it
    // falls in cycle 0 (same steps, same arithmetic).
    let csv = std::fs::read_to_string(r.dir.join("trajectory.csv")).unwrap();
    let t_worst = w["t_s"].as_f64().unwrap();
    let flown = csv
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|x| x.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .find(|v| (v[0] - t_worst).abs() < 1e-9)
        .unwrap();
    // trajectory.csv has the pitch (column 5), not the sink rate: compare when pitch is worst.
    if w["constraint"] == "pitch" {
        assert!(
            (flown[5] - value).abs() < 1e-9,
            "flown {} vs predicted {value}",
            flown[5]
        );
    }
}

#[test]
fn governor_keeps_the_constraints_and_the_fixed_primer_does_not() {
    let toml = example("free-flight.toml");
    let (pitch, sink, dir) = run_ranges("gov", &toml);
    println!("governed: pitch {pitch:?} deg, sink {sink:?} m/s");
    assert!(
        pitch[0] >= BAND.0 && pitch[1] <= BAND.1,
        "pitch band left: {pitch:?}"
    );
    assert!(
        sink[0] >= -1.5 && sink[1] <= 1.5,
        "sink band left: {sink:?}"
    );
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,x,y,z,roll_deg,pitch_deg,yaw_deg,u,v,w,p,q,r,frequency_hz,amplitude_scale,sweep_offset_deg"
    );
    assert_eq!(lines.count(), 1001, "10 cycles of 100 steps plus t = 0");

    // The same start, the trim primer held (numbers of the trim test), no governor.
    let fixed = toml.replace("enabled = true", "enabled = false").replace(
        "frequency_bounds = [2.85, 6.65]",
        "frequency_bounds = [2.85, 6.65]\nfrequency = 5.103\nsweep_offset_deg = -7.06",
    );
    let (pitch, sink, _) = run_ranges("nogov", &fixed);
    println!("fixed primer: pitch {pitch:?} deg, sink {sink:?} m/s");
    assert!(pitch[0] < BAND.0 || pitch[1] > BAND.1 || sink[0] < -1.5 || sink[1] > 1.5);
}

#[test]
fn monte_carlo_small_seeded_set_has_no_violation() {
    // Issue 21 item 2 in small (the 200-start set is in docs/free-flight.md, "Over many starts"): 8
    // seeded starts around the trim (pitch ±10°, speed ±20 %, pitch rate ±50°/s, sink ±0.5 m/s), 4
    // cycles each. Every governed run keeps both bands or was reported infeasible before leaving
    // them.
    use wakegait_cli::monte_carlo::{Outcome, Spread, monte_carlo};
    let toml = example("free-flight.toml").replace("cycles = 10", "cycles = 4");
    let case = &wakegait_io::config::parse_cases(&toml).unwrap()[0];
    let mc = monte_carlo(case, 8, 3, &Spread::default()).unwrap();
    let [kept, reported, violated] = mc.governed_counts();
    let [fixed_kept, _, fixed_left] = mc.fixed_counts();
    println!(
        "governed: kept {kept}, reported {reported}, violated {violated}; fixed primer: kept {fixed_kept}, left {fixed_left}"
    );
    assert_eq!(violated, 0, "{:#?}", mc.starts);
    assert_eq!(kept + reported, 8);
    // Not vacuous: the set holds starts the trim primer alone does not keep in the bands.
    assert!(fixed_left >= 1, "{:#?}", mc.starts);
    for s in &mc.starts {
        if s.governed == Outcome::Reported {
            assert!(s.first_report_t.unwrap() <= s.governed_exit_t.unwrap());
        }
    }
    // Thread-count independence: the first starts on one thread give the same results.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| monte_carlo(case, 3, 3, &Spread::default()).unwrap());
    assert_eq!(one.starts[..], mc.starts[..3]);
}

#[test]
fn trim_envelope_writes_the_trim_per_speed_and_a_figure() {
    // `wakegait trim --envelope` at 6 m/s (the governor example's trim, 5.103 Hz, 13.97°) and
    // 1 m/s (no trim: the pitch reaches the search bound with thrust unbalanced).
    let d = temp_dir("envelope");
    let case = d.join("case.toml");
    std::fs::write(&case, example("free-flight.toml")).unwrap();
    let out = bin()
        .args(["trim", "--envelope", "--speeds", "1,6", "--out"])
        .arg(d.join("out"))
        .arg(&case)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dir = d.join("out/free-flight");
    let csv = std::fs::read_to_string(dir.join("envelope.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "speed_mps,trimmed,frequency_hz,amplitude_scale,sweep_offset_deg,body_pitch_deg,residual_ax_mps2,residual_az_mps2,residual_qdot_1ps2,lift_to_weight,max_lift_to_weight"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 2);
    let num = |r: &Vec<String>, k: usize| r[k].parse::<f64>().unwrap();
    assert_eq!(rows[0][1], "false", "{csv}");
    assert_eq!(rows[1][1], "true", "{csv}");
    // The same trim as `wakegait trim` at the case's speed (tolerance 1e-4 per component).
    assert!((num(&rows[1], 2) - 5.103).abs() < 2e-3, "{csv}");
    assert!((num(&rows[1], 5) - 13.97).abs() < 2e-2, "{csv}");
    assert!((num(&rows[1], 9) - 1.0).abs() < 1e-3, "{csv}");
    let png = std::fs::read(dir.join("envelope.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // A speed outside (0, 100] m/s is refused with exit 2.
    let bad = bin()
        .args(["trim", "--envelope", "--speeds", "0", "--out"])
        .arg(d.join("bad"))
        .arg(&case)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--speeds"));
}
