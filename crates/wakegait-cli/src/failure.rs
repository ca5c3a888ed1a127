//! [`Failure`]: every error of the command's pipelines, typed, with its exit code (DESIGN.md
//! §11; README "CLI", exit codes): **2** for input the user can fix (case files, `[design]`
//! sections, targets, a `--resume` log: nothing is written), **1** for a failure while running
//! (I/O with the path, a figure, a simulation's numerical failure, an infeasible best design, no
//! feasible design at all). The message (`Display`) is what `wakegait` prints after `error: `;
//! the typed sources stay reachable through [`std::error::Error::source`].

use std::path::{Path, PathBuf};

use wakegait_core::design::{ApplyError, DesignError};
use wakegait_core::error::ParamError;
use wakegait_core::simulation::SimError;
use wakegait_io::config::ConfigError;
use wakegait_plot::PlotError;

use crate::design::DesignInputError;
use crate::design::resume::ResumeError;

/// A boxed error from a library step (field, iso-surface, VTK or glTF encoding, metrics).
pub type BoxedError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// An error of a `wakegait` pipeline, with its exit code ([`Failure::exit_code`]).
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    // ---- Invalid input: exit code 2. ----
    /// Invalid input described in words (which file or key, the value, what is allowed).
    #[error("{0}")]
    Input(String),
    /// An invalid case file or `[design]` section.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A design space, search option or target the core rejects.
    #[error(transparent)]
    Design(#[from] DesignError),
    /// A parameter out of range (e.g. the design case's wing).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// An unusable `--resume` log or fingerprint file.
    #[error(transparent)]
    Resume(#[from] ResumeError),
    /// An unusable design case or target.
    #[error(transparent)]
    DesignInput(#[from] DesignInputError),
    /// An input file or folder that cannot be read (e.g. a run folder given to the viewer).
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// An input file that cannot be parsed (a VTK, `.pvd` or JSON file of a run folder).
    #[error("{}: {source}", path.display())]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// The parser's error.
        source: BoxedError,
    },

    // ---- Failures while running: exit code 1. ----
    /// A file or folder could not be written or created.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// `"write"`, `"create"` or `"append to"`.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A figure or view could not be drawn.
    #[error("{what}: {source}")]
    Figure {
        /// Which figure (`figure <path>`) or view (`wake view`).
        what: String,
        /// The plotting error.
        source: PlotError,
    },
    /// A simulation failed (a numerical blow-up, a linkage that does not close, …).
    #[error("{what}: {source}")]
    Simulation {
        /// Which simulation: `case <name>`, `target case "<name>"`, `bat reference`,
        /// `best design`.
        what: String,
        /// The core's error (with time step and element for numerical failures).
        source: SimError,
    },
    /// The best design of a search cannot be applied to the case again.
    #[error("best design: {0}")]
    BestDesign(#[source] ApplyError),
    /// Every design of a search was infeasible or failed.
    #[error(
        "no feasible design among {evaluations} evaluations (first reason: {first_reason}); see {}",
        log.display()
    )]
    NoFeasibleDesign {
        /// Evaluations done.
        evaluations: usize,
        /// The first infeasible or failed evaluation's reason.
        first_reason: String,
        /// The evaluations log.
        log: PathBuf,
    },
    /// A trim-dependent run whose trim did not converge.
    #[error("case {case}: the governor needs a trim, and there is none: {reason}")]
    NotTrimmed {
        /// The case.
        case: String,
        /// Why the trim stopped.
        reason: String,
    },
    /// A failed computation or encoding step of a library (field, iso-surface, VTK, glTF,
    /// metrics, JSON, thread pool).
    #[error("{what}: {source}")]
    Step {
        /// Which step.
        what: String,
        /// The library's error.
        source: BoxedError,
    },
}

impl Failure {
    /// 2 for invalid input, 1 for a failure while running.
    pub fn exit_code(&self) -> u8 {
        if self.is_input() { 2 } else { 1 }
    }

    /// True for invalid input (exit code 2, nothing written).
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            Self::Input(_)
                | Self::Config(_)
                | Self::Design(_)
                | Self::Param(_)
                | Self::Resume(_)
                | Self::DesignInput(_)
                | Self::Read { .. }
                | Self::Unreadable { .. }
        )
    }

    /// `map_err` adapter: the file `path` could not be written.
    pub fn write(path: &Path) -> impl Fn(std::io::Error) -> Failure + '_ {
        move |source| Failure::Io {
            action: "write",
            path: path.to_path_buf(),
            source,
        }
    }

    /// `map_err` adapter: the input `path` could not be read (exit code 2).
    pub fn read(path: &Path) -> impl Fn(std::io::Error) -> Failure + '_ {
        move |source| Failure::Read {
            path: path.to_path_buf(),
            source,
        }
    }

    /// `map_err` adapter: the input file `path` could not be parsed (exit code 2).
    pub fn unreadable<E>(path: &Path) -> impl FnOnce(E) -> Failure + '_
    where
        E: std::error::Error + Send + Sync + 'static,
    {
        move |source| Failure::Unreadable {
            path: path.to_path_buf(),
            source: Box::new(source),
        }
    }

    /// `map_err` adapter: the folder `path` could not be created.
    pub fn create(path: &Path) -> impl Fn(std::io::Error) -> Failure + '_ {
        move |source| Failure::Io {
            action: "create",
            path: path.to_path_buf(),
            source,
        }
    }

    /// `map_err` adapter: the figure or view `what` could not be drawn.
    pub fn figure(what: impl Into<String>) -> impl FnOnce(PlotError) -> Failure {
        let what = what.into();
        move |source| Failure::Figure { what, source }
    }

    /// `map_err` adapter: the simulation `what` failed.
    pub fn simulation(what: impl Into<String>) -> impl FnOnce(SimError) -> Failure {
        let what = what.into();
        move |source| Failure::Simulation { what, source }
    }

    /// `map_err` adapter: the library step `what` failed.
    pub fn step<E>(what: impl Into<String>) -> impl FnOnce(E) -> Failure
    where
        E: std::error::Error + Send + Sync + 'static,
    {
        let what = what.into();
        move |source| Failure::Step {
            what,
            source: Box::new(source),
        }
    }
}
