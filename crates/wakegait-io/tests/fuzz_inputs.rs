//! Fuzzing the inputs a user hands the program (issue 13): case files, `[design]` sections,
//! design targets (`wake_points.csv`) and the evaluations log that `wakegait design --resume`
//! reads back (`evaluations.csv`, [`wakegait_io::evaluations`]). Each input is a random mutation of a valid one — a value
//! replaced by one of another type or out of range (NaN, ±∞, huge, negative, empty, nested), a
//! key deleted or invented, a table duplicated, bytes flipped, inserted, deleted or the text cut —
//! and must be accepted or rejected with a [`ConfigError`], never a panic. A rejection that names
//! a field must name a non-empty one with the allowed range. A rejected log names its line
//! (within the file) and, for a bad number, its column; an accepted log gives records that
//! write and read back bit-identical and that a search replays without a panic.
//!
//! Count: `WAKEGAIT_FUZZ_INPUTS` inputs per target (default 10 000, what CI runs; the long run
//! reported in docs/validation.md ("Inputs fuzzed") used 1 000 000: `WAKEGAIT_FUZZ_INPUTS=1000000
//! cargo test --release -p wakegait-io --test fuzz_inputs -- --nocapture`). Seeded, so a failure
//! repeats; the failing input is printed.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use wakegait_core::design::{
    self, Bounds, DesignSpace, DesignVariable, Evaluation, Method, NelderMeadOptions, Record,
    SearchOptions, WakeMatch,
};
use wakegait_io::config::{ConfigError, DEFAULT_CASE_TOML, parse_cases};
use wakegait_io::design_config::{parse_design, parse_wake_points};
use wakegait_io::evaluations::{LogProblem, log_text, parse_log};

/// xorshift64*: a tiny seeded generator (no RNG dependency).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
}

fn inputs() -> usize {
    std::env::var("WAKEGAIT_FUZZ_INPUTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}

/// A random TOML value of a random type, biased towards the edges validation must catch.
fn random_value(rng: &mut Rng) -> toml::Value {
    use toml::Value as V;
    match rng.below(12) {
        0 => V::Float(*rng.pick(&[
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -1.0,
            0.0,
            -0.0,
            1e308,
            -1e308,
            1e-300,
            0.5,
            2.0,
            1e5,
        ])),
        1 => V::Integer(*rng.pick(&[0, -1, 1, 2, 3, 7, 1_000_000, i64::MAX, i64::MIN])),
        2 => V::Float(
            (rng.next() as f64 / u64::MAX as f64 - 0.5) * 10f64.powi(rng.below(8) as i32 - 3),
        ),
        3 => V::Boolean(rng.below(2) == 0),
        4 => V::String(
            rng.pick(&[
                "",
                "free",
                "armwing",
                "three-axes",
                "kinetic-sculpture",
                "lamb-oseen",
                "scully",
                "nelder-mead",
                "grid",
                "bat-reference",
                "../../etc/passwd",
                "é\u{0}",
                "a b",
                "-",
            ])
            .to_string(),
        ),
        5 => V::Array(vec![]),
        6 => V::Array(
            (0..rng.below(30))
                .map(|_| V::Float(rng.next() as f64 / 1e18))
                .collect(),
        ),
        7 => V::Array(vec![V::String("x".into()), V::Integer(1)]),
        8 => {
            let mut t = toml::Table::new();
            t.insert("mean".into(), V::Float(1.0));
            V::Table(t)
        }
        9 => V::Table(toml::Table::new()),
        10 => V::Float(
            rng.pick(&[0.001, 0.01, 0.05, 0.1, 0.2, 0.34, 1.0, 89.0, 90.0, 360.0])
                * if rng.below(2) == 0 { 1.0 } else { -1.0 },
        ),
        _ => V::Integer(rng.below(5000) as i64 - 100),
    }
}

/// All key paths of a table (tables and arrays of tables descended).
fn paths(t: &toml::Table, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    for (k, v) in t {
        prefix.push(k.clone());
        out.push(prefix.clone());
        match v {
            toml::Value::Table(sub) => paths(sub, prefix, out),
            toml::Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    if let toml::Value::Table(sub) = item {
                        prefix.push(format!("#{i}"));
                        paths(sub, prefix, out);
                        prefix.pop();
                    }
                }
            }
            _ => {}
        }
        prefix.pop();
    }
}

/// The table holding the last key of `path`, and that key.
fn parent<'a>(t: &'a mut toml::Table, path: &[String]) -> Option<(&'a mut toml::Table, String)> {
    let (last, head) = path.split_last()?;
    let mut cur = t;
    let mut iter = head.iter().peekable();
    while let Some(k) = iter.next() {
        let next = cur.get_mut(k)?;
        cur = match next {
            toml::Value::Table(sub) => sub,
            toml::Value::Array(items) => {
                let idx: usize = iter.next()?.strip_prefix('#')?.parse().ok()?;
                match items.get_mut(idx)? {
                    toml::Value::Table(sub) => sub,
                    _ => return None,
                }
            }
            _ => return None,
        };
    }
    if last.starts_with('#') {
        return None;
    }
    Some((cur, last.clone()))
}

/// One structural mutation of a TOML document, or a byte-level one of its text.
fn mutate_toml(rng: &mut Rng, text: &str) -> String {
    let mut table: toml::Table = toml::from_str(text).expect("seed inputs are valid TOML");
    for _ in 0..1 + rng.below(3) {
        let mut all = vec![];
        paths(&table, &mut vec![], &mut all);
        if all.is_empty() {
            break;
        }
        let path = rng.pick(&all).clone();
        let kind = rng.below(6);
        let Some((holder, key)) = parent(&mut table, &path) else {
            continue;
        };
        match kind {
            0..=2 => {
                holder.insert(key, random_value(rng));
            }
            3 => {
                holder.remove(&key);
            }
            4 => {
                let invented = format!("{key}_{}", rng.below(100));
                holder.insert(invented, random_value(rng));
            }
            _ => {
                if let Some(v) = holder.get(&key).cloned() {
                    holder.insert(format!("{key}x"), v);
                }
            }
        }
    }
    let mut out = toml::to_string(&table).unwrap_or_default();
    if rng.below(4) == 0 {
        out = mutate_bytes(rng, &out);
    }
    out
}

/// Byte flips, insertions, deletions and truncation (kept valid UTF-8 by lossy conversion).
fn mutate_bytes(rng: &mut Rng, text: &str) -> String {
    let mut b = text.as_bytes().to_vec();
    for _ in 0..1 + rng.below(4) {
        if b.is_empty() {
            break;
        }
        let i = rng.below(b.len());
        match rng.below(5) {
            0 => b[i] ^= 1 << rng.below(8),
            1 => b.insert(i, *rng.pick(b"=[]\"'#,.\n0123456789-+eE")),
            2 => {
                b.remove(i);
            }
            3 => b.truncate(i),
            _ => {
                let j = rng.below(b.len());
                b.swap(i, j);
            }
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// Replaces random comma-separated fields with `fields`, drops or duplicates lines (the text
/// is joined without a final `\n`).
fn mutate_lines(rng: &mut Rng, text: &str, fields: &[&str]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..1 + rng.below(3) {
        let i = rng.below(lines.len());
        match rng.below(4) {
            0 => {
                lines.remove(i);
            }
            1 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            _ => {
                let mut f: Vec<String> = lines[i].split(',').map(str::to_string).collect();
                let j = rng.below(f.len());
                f[j] = rng.pick(fields).to_string();
                lines[i] = f.join(",");
            }
        }
        if lines.is_empty() {
            break;
        }
    }
    lines.join("\n")
}

fn check_error(e: &ConfigError, input: &str) {
    let msg = e.to_string();
    assert!(!msg.is_empty(), "empty message for:\n{input}");
    if let ConfigError::Invalid { field, allowed, .. } = e {
        assert!(
            !field.is_empty() && !allowed.is_empty(),
            "{msg}\nfor:\n{input}"
        );
    }
}

/// Runs `f` on `input`, turning a panic into a test failure that prints the input.
fn no_panic<R>(what: &str, k: usize, input: &str, f: impl FnOnce() -> R) -> R {
    catch_unwind(AssertUnwindSafe(f))
        .unwrap_or_else(|_| panic!("{what} input {k} panicked:\n----\n{input}\n----"))
}

fn seed_case_files() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut seeds = vec![DEFAULT_CASE_TOML.to_string()];
    for f in [
        "robot-design.toml",
        "design-twin.toml",
        "bat-reference.toml",
        "rigid-flapping.toml",
    ] {
        seeds.push(std::fs::read_to_string(root.join(f)).expect("example file"));
    }
    seeds
}

#[test]
fn mutated_case_files_and_design_sections_never_panic() {
    let seeds = seed_case_files();
    let n = inputs();
    let mut rng = Rng(0x5EED_CA5E);
    let (mut accepted, mut rejected, mut designs) = (0usize, 0usize, 0usize);
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    for k in 0..n {
        let seed = rng.pick(&seeds).clone();
        let input = mutate_toml(&mut rng, &seed);
        let result = no_panic("case file", k, &input, || parse_cases(&input));
        match result {
            Ok(cases) => {
                accepted += 1;
                for c in &cases {
                    // What a run does next: the kinematics of every accepted case build.
                    no_panic("kinematics of", k, &input, || {
                        c.params
                            .kinematics()
                            .expect("a checked case has valid kinematics")
                    });
                    if c.design.is_some() {
                        designs += 1;
                        if let Err(e) =
                            no_panic("design section", k, &input, || parse_design(c, &base))
                        {
                            check_error(&e, &input);
                        }
                    }
                }
            }
            Err(e) => {
                rejected += 1;
                check_error(&e, &input);
            }
        }
    }
    eprintln!(
        "{n} mutated case files: {accepted} accepted, {rejected} rejected; {designs} design sections checked"
    );
    assert!(
        accepted > n / 100 && rejected > n / 2,
        "the mutations must exercise both paths"
    );
}

/// Edge values for CSV fields: empty, non-finite, out of range, not a number, a separator.
const EDGE_FIELDS: [&str; 12] = [
    "",
    "nan",
    "inf",
    "-inf",
    "1e400",
    "-0",
    "x",
    "1.5",
    "-3",
    "999999999999",
    ",",
    "0",
];

/// A small `wake_points.csv` as the program writes it.
fn seed_wake_points() -> String {
    let mut s = String::from("row,col,x,y,z,gamma\n");
    for r in 0..4 {
        for c in 0..5 {
            let g = if c < 4 {
                format!("{:.6}", 0.01 * (r + c) as f64)
            } else {
                String::new()
            };
            s.push_str(&format!(
                "{r},{c},{:.6},{:.6},{:.6},{g}\n",
                -0.02 * r as f64,
                0.1 * c as f64 - 0.2,
                0.001 * (r * c) as f64
            ));
        }
    }
    s
}

#[test]
fn mutated_design_targets_never_panic() {
    let seed = seed_wake_points();
    assert!(parse_wake_points(&seed, "seed").is_ok());
    let n = inputs();
    let mut rng = Rng(0x007A_26E7);
    let fields = EDGE_FIELDS;
    let (mut accepted, mut rejected) = (0usize, 0usize);
    for k in 0..n {
        let input = if rng.below(2) == 0 {
            mutate_bytes(&mut rng, &seed)
        } else {
            mutate_lines(&mut rng, &seed, &fields)
        };
        match no_panic("wake_points.csv", k, &input, || {
            parse_wake_points(&input, "fuzz")
        }) {
            Ok(w) => {
                accepted += 1;
                assert_eq!(w.points.len(), w.rows * w.columns, "{input}");
                assert!(
                    w.points.iter().all(|p| p.iter().all(|v| v.is_finite())),
                    "{input}"
                );
            }
            Err(e) => {
                rejected += 1;
                check_error(&e, &input);
            }
        }
    }
    eprintln!("{n} mutated design targets: {accepted} accepted, {rejected} rejected");
    assert!(rejected > n / 2);
}

/// The design space of the resume-log fuzz: the paper's two variables.
fn log_space() -> DesignSpace {
    DesignSpace::new(vec![
        Bounds {
            variable: DesignVariable::ProximalChord,
            lower: 0.08,
            upper: 0.20,
        },
        Bounds {
            variable: DesignVariable::DistalSweep,
            lower: 0.0,
            upper: 40.0,
        },
    ])
    .expect("valid space")
}

fn log_search() -> SearchOptions {
    SearchOptions {
        method: Method::NelderMead(NelderMeadOptions::default()),
        max_evaluations: 24,
    }
}

/// A cheap stand-in for the wake objective: a quadratic bowl, infeasible past c_p = 0.19 m
/// (with a reason holding a comma and quotes, as the tip-chord message may).
fn bowl(x: &[f64]) -> Evaluation {
    if x[0] > 0.19 {
        return Evaluation::Infeasible(format!(
            "wing.tip_chord = {}: allowed > 0, \"c_t\"",
            0.2 - x[0]
        ));
    }
    Evaluation::Ok(WakeMatch {
        cost_m2: (x[0] - 0.143).powi(2) + (1e-3 * (x[1] - 17.3)).powi(2),
        circulation_rms: (x[1] > 20.0).then_some(x[1] * 1e-4),
    })
}

/// Records compared bit for bit (Debug prints the shortest round-trip form, −0 included).
fn bits(records: &[Record]) -> String {
    format!("{records:?}")
}

#[test]
fn mutated_resume_logs_never_panic() {
    let space = log_space();
    let names = space.names();
    let search = |known: &[Record]| {
        design::search(&space, &log_search(), &bowl, known, &|_: &Record| {})
            .expect("valid search options")
    };
    let mut seed_records = search(&[]).records;
    seed_records[1].evaluation = Evaluation::Failed("exploded at step 3, element 2".into());
    let seed = log_text(&names, &seed_records);
    assert_eq!(
        bits(&parse_log(&seed, &names).expect("the seed parses").records),
        bits(&seed_records)
    );
    let columns: Vec<String> = ["index"]
        .into_iter()
        .map(String::from)
        .chain(names.iter().cloned())
        .chain(
            [
                "cost_m2",
                "rms_mm",
                "circulation_rms_m2_s",
                "status",
                "reason",
                "wall_time_s",
            ]
            .map(String::from),
        )
        .collect();
    // The CSV edge values, plus what only the log's columns can get wrong: an index past
    // u64, quotes, status words, a subnormal.
    let fields: Vec<&str> = EDGE_FIELDS
        .into_iter()
        .chain([
            "NaN",
            "18446744073709551616",
            "\"",
            "\"a,b\"",
            "ok",
            "failed",
            "infeasible",
            "1e-320",
        ])
        .collect();
    let n = inputs();
    let mut rng = Rng(0x2E5_0BE5);
    let (mut accepted, mut rejected, mut torn) = (0usize, 0usize, 0usize);
    for k in 0..n {
        let mut input = match rng.below(3) {
            0 => mutate_bytes(&mut rng, &seed),
            _ => mutate_lines(&mut rng, &seed, &fields),
        };
        // mutate_lines drops the final newline; put it back on most inputs so that data lines,
        // not only torn tails, are checked.
        if rng.below(4) != 0 && !input.ends_with('\n') {
            input.push('\n');
        }
        match no_panic("evaluations.csv", k, &input, || parse_log(&input, &names)) {
            Ok(log) => {
                accepted += 1;
                torn += usize::from(log.torn);
                for r in &log.records {
                    assert!(r.x.len() == names.len() && r.x.iter().all(|v| v.is_finite()));
                    assert!(r.wall_time_s.is_finite() && r.wall_time_s >= 0.0, "{input}");
                    if let Evaluation::Ok(m) = &r.evaluation {
                        assert!(m.cost_m2.is_finite() && m.cost_m2 >= 0.0, "{input}");
                    }
                }
                // What the log is for: written again it reads back the same, bit for bit, and
                // a search replays it.
                let again = parse_log(&log_text(&names, &log.records), &names)
                    .unwrap_or_else(|e| panic!("input {k}: rewritten log rejected: {e}\n{input}"));
                assert_eq!(bits(&again.records), bits(&log.records), "{input}");
                let result = no_panic("search replaying", k, &input, || search(&log.records));
                assert!(result.records.len() <= log_search().max_evaluations);
            }
            Err(e) => {
                rejected += 1;
                let msg = e.to_string();
                let lines = input.split('\n').count();
                assert!(e.line >= 1 && e.line <= lines, "{msg}\nfor:\n{input}");
                assert!(msg.starts_with(&format!("line {}: ", e.line)), "{msg}");
                match &e.problem {
                    LogProblem::NotANumber { field, .. } | LogProblem::OutOfRange { field, .. } => {
                        assert!(columns.contains(field), "{msg}")
                    }
                    LogProblem::Header { expected, .. } => {
                        assert_eq!(e.line, 1, "{msg}");
                        assert_eq!(expected, &columns.join(","), "{msg}");
                    }
                    LogProblem::FieldCount { expected, .. } => {
                        assert_eq!(*expected, columns.len(), "{msg}")
                    }
                    LogProblem::Index { .. } | LogProblem::Status { .. } => {}
                }
            }
        }
    }
    eprintln!(
        "{n} mutated evaluation logs: {accepted} accepted ({torn} with a torn last line), {rejected} rejected"
    );
    assert!(
        accepted > n / 20 && rejected > n / 4,
        "the mutations must exercise both paths"
    );
}
