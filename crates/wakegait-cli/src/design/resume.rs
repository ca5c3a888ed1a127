//! `wakegait design --resume`: reading back `DIR/evaluations.csv` (format and parser in
//! [`wakegait_io::evaluations`]) and checking that it belongs to this case through the
//! fingerprint in `DIR/design_input.json` (DESIGN.md §9, §11).
//!
//! The fingerprint is FNV-1a (64 bit) of the checked case as the design evaluates it, the
//! variable names and the target's input — not of the bounds, method or budget, which may
//! change between runs. Every rejection is a [`ResumeError`] (exit code 2) naming the file, and
//! for the log the line and the field; nothing is written before these checks pass.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;
use wakegait_core::design::BatReference;
use wakegait_core::simulation::CaseParams;
use wakegait_io::design_config::TargetSpec;
use wakegait_io::evaluations::{LogLineError, ParsedLog, parse_log};

use super::TargetInput;

/// An unusable `--resume` input: exit code 2 (run without `--resume` to start over).
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    /// The log cannot be read.
    #[error("--resume: cannot read {}: {source}", path.display())]
    ReadLog {
        /// `DIR/evaluations.csv`.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A line of the log is malformed.
    #[error("--resume: {} {source} (run without --resume to start over)", path.display())]
    Log {
        /// `DIR/evaluations.csv`.
        path: PathBuf,
        /// The line and what is wrong with it.
        source: LogLineError,
    },
    /// `design_input.json` is missing or unreadable.
    #[error(
        "--resume: cannot read {} ({source}); it records which case the log belongs to",
        path.display()
    )]
    ReadInput {
        /// `DIR/design_input.json`.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// `design_input.json` is not JSON.
    #[error("--resume: {}: {source}", path.display())]
    InputJson {
        /// `DIR/design_input.json`.
        path: PathBuf,
        /// The parser's error (line and column).
        source: serde_json::Error,
    },
    /// The log was written for another case, target or solver setting.
    #[error(
        "--resume: {} was written for another case, target or solver setting (fingerprint {here} here, {saved} in {}); run without --resume to start over, or use another --out",
        log.display(),
        input.display()
    )]
    Fingerprint {
        /// `DIR/evaluations.csv`.
        log: PathBuf,
        /// `DIR/design_input.json`.
        input: PathBuf,
        /// This case's fingerprint.
        here: String,
        /// The saved one (`?` if absent).
        saved: String,
    },
}

/// Reads and parses the log of an earlier run for the design variables `names`.
pub fn read_log(path: &Path, names: &[String]) -> Result<ParsedLog, ResumeError> {
    let text = std::fs::read_to_string(path).map_err(|source| ResumeError::ReadLog {
        path: path.to_path_buf(),
        source,
    })?;
    parse_log(&text, names).map_err(|source| ResumeError::Log {
        path: path.to_path_buf(),
        source,
    })
}

/// Checks that `input_path` (`design_input.json`) records `fingerprint`, i.e. that the log at
/// `log_path` belongs to this case.
pub fn check_fingerprint(
    input_path: &Path,
    log_path: &Path,
    fingerprint: &str,
) -> Result<(), ResumeError> {
    let text = std::fs::read_to_string(input_path).map_err(|source| ResumeError::ReadInput {
        path: input_path.to_path_buf(),
        source,
    })?;
    let saved: Value = serde_json::from_str(&text).map_err(|source| ResumeError::InputJson {
        path: input_path.to_path_buf(),
        source,
    })?;
    if saved["fingerprint"].as_str() != Some(fingerprint) {
        return Err(ResumeError::Fingerprint {
            log: log_path.to_path_buf(),
            input: input_path.to_path_buf(),
            here: fingerprint.to_string(),
            saved: saved["fingerprint"].as_str().unwrap_or("?").to_string(),
        });
    }
    Ok(())
}

/// FNV-1a (64 bit) of the inputs that decide what an evaluation returns.
pub(super) fn fingerprint(
    base: &CaseParams,
    names: &[String],
    spec: &TargetSpec,
    input: &TargetInput,
) -> String {
    let mut text = format!("{base:?}|{names:?}|");
    match input {
        TargetInput::Points(w, spacing) => {
            let _ = write!(text, "{w:?}|{spacing:?}");
        }
        TargetInput::Case(c) => {
            let _ = write!(text, "{:?}|{}", c.params, c.steps_per_cycle);
        }
        TargetInput::Bat => {
            let _ = write!(text, "{:?}|{spec:?}", BatReference::default());
        }
    }
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}
