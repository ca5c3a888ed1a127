//! The design search's evaluations log `evaluations.csv` (DESIGN.md §9, §11): its writer and
//! the parser that `wakegait design --resume` reads it back with.
//!
//! # Format
//! One header line, then one line per finished evaluation, each ending in `\n`:
//!
//! ```text
//! index,<variable 1>,…,<variable k>,cost_m2,rms_mm,circulation_rms_m2_s,status,reason,wall_time_s
//! ```
//!
//! - `index`: position in the search's request order (0-based integer);
//! - one column per design variable, in interface units (metres, degrees, bare factors; the
//!   order of [`wakegait_core::design::DesignSpace::names`]);
//! - `cost_m2` J \[m²\] and `circulation_rms_m2_s` \[m²/s\] in `{:e}` form, `rms_mm` = √J·10³
//!   (written for people; the parser ignores it), all three empty unless `status` is `ok`
//!   (`circulation_rms_m2_s` is also empty when a wake carries no circulations);
//! - `status`: `ok` | `infeasible` | `failed`; `reason`: double-quoted (a quote is doubled,
//!   line breaks become spaces), `""` for `ok`;
//! - `wall_time_s` \[s\].
//!
//! Numbers are written in Rust's shortest round-trip form, so a parsed line gives back the
//! bit-identical design vector and cost ([`record_line`] ∘ [`parse_log`] is the identity on
//! records, checked by the fuzz test `crates/wakegait-io/tests/fuzz_inputs.rs`).
//!
//! # Parsing rules
//! A log whose text does not end in `\n` has a torn last line (a kill during a write); that
//! line is dropped and reported in [`ParsedLog::torn`]. Everything else must be exact: the
//! header must equal [`log_header`] for the case's variables, each line must have k + 7
//! fields, `index` must be an unsigned integer, design values finite, an `ok` line's cost a
//! finite J ≥ 0 and its circulation RMS empty or finite ≥ 0, the wall time finite ≥ 0, the
//! status one of the three words. A rejection is a [`LogLineError`] naming the 1-based line
//! and the field ([`LogProblem`]); it never panics, whatever the bytes (fuzzed with 10⁶
//! inputs).

use std::fmt::Write as _;

use wakegait_core::design::{Evaluation, Record, WakeMatch};

/// Header line of the log for the design variables `names` (with its `\n`).
pub fn log_header(names: &[String]) -> String {
    format!(
        "index,{},cost_m2,rms_mm,circulation_rms_m2_s,status,reason,wall_time_s\n",
        names.join(",")
    )
}

/// The log line of one record (without the `\n`).
pub fn record_line(r: &Record) -> String {
    let mut s = format!("{}", r.index);
    for v in &r.x {
        let _ = write!(s, ",{v}");
    }
    match &r.evaluation {
        Evaluation::Ok(m) => {
            let g = m
                .circulation_rms
                .map(|g| format!("{g:e}"))
                .unwrap_or_default();
            let _ = write!(s, ",{:e},{},{g},ok,\"\"", m.cost_m2, m.cost_m2.sqrt() * 1e3);
        }
        Evaluation::Infeasible(reason) | Evaluation::Failed(reason) => {
            let quoted = reason.replace(['\n', '\r'], " ").replace('"', "\"\"");
            let _ = write!(s, ",,,,{},\"{quoted}\"", r.evaluation.status());
        }
    }
    let _ = write!(s, ",{}", r.wall_time_s);
    s
}

/// The whole log text of `records` (header and one line each).
pub fn log_text(names: &[String], records: &[Record]) -> String {
    let mut text = log_header(names);
    for r in records {
        text.push_str(&record_line(r));
        text.push('\n');
    }
    text
}

/// A log read back: its records in file order and whether a torn last line was dropped.
#[derive(Debug, Clone, PartialEq)]
pub struct ParsedLog {
    /// The complete lines' records.
    pub records: Vec<Record>,
    /// True if the text did not end in `\n` (the partial last line was dropped).
    pub torn: bool,
}

/// What is wrong with one line of the log.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LogProblem {
    /// The header does not list this case's design variables.
    #[error("header {found:?} does not match this case's variables (expected {expected:?})")]
    Header {
        /// The header line found (without `\n`).
        found: String,
        /// The header this case needs (without `\n`).
        expected: String,
    },
    /// A line with the wrong number of comma-separated fields.
    #[error("{found} fields, expected {expected}")]
    FieldCount {
        /// Fields found.
        found: usize,
        /// Fields needed: k design variables + 7.
        expected: usize,
    },
    /// `index` is not an unsigned integer.
    #[error("index = {text:?}: allowed an unsigned integer")]
    Index {
        /// The field's text.
        text: String,
    },
    /// A numeric field that does not parse as a number.
    #[error("{field} = {text:?} is not a number")]
    NotANumber {
        /// The column name.
        field: String,
        /// The field's text.
        text: String,
    },
    /// A number outside its allowed range.
    #[error("{field} = {value}: allowed {allowed}")]
    OutOfRange {
        /// The column name.
        field: String,
        /// The value read.
        value: f64,
        /// The allowed range in words.
        allowed: &'static str,
    },
    /// An unknown status word.
    #[error("status {text:?}: allowed \"ok\", \"infeasible\" or \"failed\"")]
    Status {
        /// The field's text.
        text: String,
    },
}

/// A rejected log: the 1-based line and what is wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {problem}")]
pub struct LogLineError {
    /// 1-based line number (1 = the header).
    pub line: usize,
    /// What is wrong.
    pub problem: LogProblem,
}

/// Splits one CSV line (double-quoted fields may hold commas and doubled quotes).
fn split_csv(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                if let Some(f) = fields.last_mut() {
                    f.push('"');
                }
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(String::new()),
            (c, _) => {
                if let Some(f) = fields.last_mut() {
                    f.push(c);
                }
            }
        }
    }
    fields
}

/// Parses a log for the design variables `names` (rules in the module docs).
pub fn parse_log(text: &str, names: &[String]) -> Result<ParsedLog, LogLineError> {
    let mut lines: Vec<&str> = text.split('\n').collect();
    // A complete log ends with '\n', leaving an empty last piece; anything else is torn.
    let torn = !lines.last().is_some_and(|l| l.is_empty());
    lines.pop();
    let header = log_header(names);
    let expected_header = header.trim_end_matches('\n');
    let found = lines.first().copied().unwrap_or("");
    if found != expected_header || lines.is_empty() {
        return Err(LogLineError {
            line: 1,
            problem: LogProblem::Header {
                found: found.to_string(),
                expected: expected_header.to_string(),
            },
        });
    }
    let records = lines
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, line)| {
            parse_line(line, names).map_err(|problem| LogLineError {
                line: i + 1,
                problem,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ParsedLog { records, torn })
}

/// A finite number ≥ `min` (`min` = −∞ for any finite value).
fn number(text: &str, field: &str, min: f64) -> Result<f64, LogProblem> {
    let v = text.parse::<f64>().map_err(|_| LogProblem::NotANumber {
        field: field.to_string(),
        text: text.to_string(),
    })?;
    if !v.is_finite() || v < min {
        return Err(LogProblem::OutOfRange {
            field: field.to_string(),
            value: v,
            allowed: if min == f64::NEG_INFINITY {
                "a finite number"
            } else {
                "a finite number >= 0"
            },
        });
    }
    Ok(v)
}

/// One data line.
fn parse_line(line: &str, names: &[String]) -> Result<Record, LogProblem> {
    let f = split_csv(line);
    let k = names.len();
    if f.len() != k + 7 {
        return Err(LogProblem::FieldCount {
            found: f.len(),
            expected: k + 7,
        });
    }
    let index = f[0]
        .parse::<usize>()
        .map_err(|_| LogProblem::Index { text: f[0].clone() })?;
    let x = names
        .iter()
        .zip(&f[1..=k])
        .map(|(n, s)| number(s, n, f64::NEG_INFINITY))
        .collect::<Result<Vec<_>, _>>()?;
    let evaluation = match f[k + 4].as_str() {
        "ok" => Evaluation::Ok(WakeMatch {
            cost_m2: number(&f[k + 1], "cost_m2", 0.0)?,
            circulation_rms: if f[k + 3].is_empty() {
                None
            } else {
                Some(number(&f[k + 3], "circulation_rms_m2_s", 0.0)?)
            },
        }),
        "infeasible" => Evaluation::Infeasible(f[k + 5].clone()),
        "failed" => Evaluation::Failed(f[k + 5].clone()),
        s => {
            return Err(LogProblem::Status {
                text: s.to_string(),
            });
        }
    };
    let wall_time_s = number(&f[k + 6], "wall_time_s", 0.0)?;
    Ok(Record {
        index,
        x,
        evaluation,
        wall_time_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        vec!["proximal_chord".into(), "distal_sweep_deg".into()]
    }

    fn records() -> Vec<Record> {
        vec![
            Record {
                index: 0,
                x: vec![0.143, 17.3],
                evaluation: Evaluation::Ok(WakeMatch {
                    cost_m2: 1.234_567_890_123e-7,
                    circulation_rms: Some(0.1 + 0.2),
                }),
                wall_time_s: 0.012,
            },
            Record {
                index: 1,
                x: vec![0.3, 1.0 / 3.0],
                evaluation: Evaluation::Infeasible("tip chord = -0.01, \"c_t\"\nbelow 0".into()),
                wall_time_s: 0.0,
            },
            Record {
                index: 2,
                x: vec![0.1, 40.0],
                evaluation: Evaluation::Failed("exploded".into()),
                wall_time_s: 1.5,
            },
        ]
    }

    /// The records as the log gives them back: line breaks in a reason become spaces,
    /// everything else is kept exactly.
    fn read_back() -> Vec<Record> {
        let mut r = records();
        r[1].evaluation = Evaluation::Infeasible("tip chord = -0.01, \"c_t\" below 0".into());
        r
    }

    #[test]
    fn written_records_read_back_bit_identical() {
        let text = log_text(&names(), &records());
        let parsed = parse_log(&text, &names()).unwrap();
        assert!(!parsed.torn);
        assert_eq!(parsed.records, read_back());
    }

    #[test]
    fn a_torn_last_line_is_dropped() {
        let text = log_text(&names(), &records());
        let parsed = parse_log(&text[..text.len() - 5], &names()).unwrap();
        assert!(parsed.torn);
        assert_eq!(parsed.records, read_back()[..2]);
    }

    #[test]
    fn rejections_name_the_line_and_the_field() {
        let good = log_text(&names(), &records());
        let lines: Vec<&str> = good.lines().collect();
        let with = |n: usize, line: &str| {
            let mut l = lines.clone();
            l[n] = line;
            format!("{}\n", l.join("\n"))
        };
        let cases = [
            (with(0, "index,a,b"), 1, "header"),
            (with(1, "0,0.1,2"), 2, "3 fields, expected 9"),
            (with(2, "x,0.3,1,,,,infeasible,\"r\",0"), 3, "index = \"x\""),
            (
                with(2, "1,abc,1,,,,infeasible,\"r\",0"),
                3,
                "proximal_chord = \"abc\"",
            ),
            (
                with(2, "1,0.3,inf,,,,infeasible,\"r\",0"),
                3,
                "distal_sweep_deg = inf",
            ),
            (with(1, "0,0.1,1,NaN,,,ok,\"\",0"), 2, "cost_m2 = NaN"),
            (with(1, "0,0.1,1,-1e-3,,,ok,\"\",0"), 2, "cost_m2 = -0.001"),
            (
                with(1, "0,0.1,1,1e-3,,-2,ok,\"\",0"),
                2,
                "circulation_rms_m2_s = -2",
            ),
            (with(3, "2,0.1,1,,,,done,\"\",0"), 4, "status \"done\""),
            (with(3, "2,0.1,1,,,,failed,\"\",-1"), 4, "wall_time_s = -1"),
        ];
        for (text, line, needle) in cases {
            let e = parse_log(&text, &names()).unwrap_err();
            assert_eq!(e.line, line, "{e}");
            assert!(e.to_string().contains(needle), "{e} (wanted {needle:?})");
        }
        // An empty file and a torn header are header errors on line 1.
        for text in ["", "index,proximal_chord"] {
            assert_eq!(parse_log(text, &names()).unwrap_err().line, 1);
        }
    }
}
