//! What `wakegait design` reads and checks before it computes anything (DESIGN.md §9, §11):
//! the design case file must hold one case with at least one full gait cycle, and the target's
//! input — a `wake_points.csv` file, another case file (one case, or the one named, with a wake
//! and a full cycle) or the built-in bat reference — must be usable. Every rejection is a
//! [`DesignInputError`] (exit code 2) naming the key, the value and what is allowed.

use std::path::PathBuf;

use wakegait_core::design::ColumnSpacing;
use wakegait_core::wake::{WakeMode, WakeStructure};
use wakegait_io::config::{self, Case, ConfigError};
use wakegait_io::design_config::{self, TargetSpec};

use crate::Failure;

/// What the target is made from, after validation.
pub enum TargetInput {
    /// A wake structure read from a file, with its column spacing.
    Points(WakeStructure, ColumnSpacing),
    /// Another case, simulated with the design case's settings.
    Case(Box<Case>),
    /// The built-in bat reference.
    Bat,
}

/// An unusable design case or target: exit code 2.
#[derive(Debug, thiserror::Error)]
pub enum DesignInputError {
    /// The design case file holds other than one case.
    #[error(
        "{}: {} cases ({}): a design case file holds one case",
        path.display(),
        names.len(),
        names.join(", ")
    )]
    CaseCount {
        /// The design case file.
        path: PathBuf,
        /// Names of its cases.
        names: Vec<String>,
    },
    /// Fewer steps than one gait cycle.
    #[error(
        "solver: {steps} steps with {steps_per_cycle} steps per cycle: allowed at least one full gait cycle (the wake structure is the last cycle)"
    )]
    TooFewSteps {
        /// `solver.steps`.
        steps: usize,
        /// Steps per gait cycle.
        steps_per_cycle: usize,
    },
    /// The target case file is invalid.
    #[error("design.target = {{ case = \"{}\" }}: {source}", path.display())]
    TargetCase {
        /// The target case file.
        path: PathBuf,
        /// What is wrong with it.
        source: ConfigError,
    },
    /// `design.target.name` names no case of the target file.
    #[error(
        "design.target.name = \"{name}\": allowed one of the cases of {}: {}",
        path.display(),
        names.join(", ")
    )]
    TargetName {
        /// The name given.
        name: String,
        /// The target case file.
        path: PathBuf,
        /// Its cases.
        names: Vec<String>,
    },
    /// A target case file with several cases and no `name`.
    #[error(
        "design.target: {} has {} cases: add name = \"…\" (one of {})",
        path.display(),
        names.len(),
        names.join(", ")
    )]
    TargetAmbiguous {
        /// The target case file.
        path: PathBuf,
        /// Its cases.
        names: Vec<String>,
    },
    /// A target case without a wake or a full cycle.
    #[error(
        "design.target case \"{name}\": needs a wake (wake.mode \"free\" or \"prescribed\") and at least one full cycle"
    )]
    TargetWithoutWake {
        /// The target case.
        name: String,
    },
}

/// Reads and checks what the target is made from (the file, or the other case file).
pub fn target_input(target: &TargetSpec) -> Result<TargetInput, Failure> {
    Ok(match target {
        TargetSpec::File { path, spacing } => {
            TargetInput::Points(design_config::read_wake_points(path)?, *spacing)
        }
        TargetSpec::Case { path, name } => {
            let mut cs =
                config::load_cases(path).map_err(|source| DesignInputError::TargetCase {
                    path: path.clone(),
                    source,
                })?;
            let names = || cs.iter().map(|c| c.name.clone()).collect::<Vec<_>>();
            let picked = match name {
                Some(n) => cs.iter().position(|c| &c.name == n).ok_or_else(|| {
                    DesignInputError::TargetName {
                        name: n.clone(),
                        path: path.clone(),
                        names: names(),
                    }
                })?,
                None if cs.len() == 1 => 0,
                None => {
                    return Err(DesignInputError::TargetAmbiguous {
                        path: path.clone(),
                        names: names(),
                    }
                    .into());
                }
            };
            let t = cs.swap_remove(picked);
            if t.params.wake.mode == WakeMode::Off || t.params.solver.steps < t.steps_per_cycle {
                return Err(DesignInputError::TargetWithoutWake { name: t.name }.into());
            }
            TargetInput::Case(Box::new(t))
        }
        TargetSpec::BatReference => TargetInput::Bat,
    })
}
