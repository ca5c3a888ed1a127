//! Error types of the core library: user parameters out of range ([`ParamError`]) and
//! numerical failures during a simulation ([`NumericalError`]), kept apart.

use thiserror::Error;

/// A parameter outside its allowed range. `parameter` is the case-file key path
/// (e.g. `wing.proximal_chord`) so the interface can report it unchanged.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{parameter} = {value}: allowed {allowed}")]
pub struct ParamError {
    /// Case-file key path of the parameter, e.g. `wing.proximal_chord`.
    pub parameter: String,
    /// The rejected value, in the parameter's own unit.
    pub value: f64,
    /// The allowed range in words, e.g. `a finite value > 0`.
    pub allowed: String,
}

impl ParamError {
    /// The error for `parameter` with the rejected `value` and the `allowed` range.
    pub fn new(parameter: &str, value: f64, allowed: String) -> Self {
        Self {
            parameter: parameter.to_string(),
            value,
            allowed,
        }
    }

    /// Ok if `value` is finite and > 0.
    pub fn check_positive(parameter: &str, value: f64) -> Result<(), ParamError> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(Self::new(parameter, value, "a finite value > 0".into()))
        }
    }

    /// Ok if `value` is finite and within `[lo, hi]`.
    pub fn check_range(parameter: &str, value: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
        if value.is_finite() && value >= lo && value <= hi {
            Ok(())
        } else {
            Err(Self::new(
                parameter,
                value,
                format!("{lo} <= value <= {hi}"),
            ))
        }
    }
}

/// A numerical failure while time marching.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NumericalError {
    /// A state or derived quantity became NaN or infinite.
    #[error("non-finite {quantity} at time step {step} (t = {time:.6} s), element {element}")]
    NonFinite {
        /// What became non-finite, e.g. `circulation`.
        quantity: &'static str,
        /// Time step index (0 outside the time stepping).
        step: usize,
        /// Simulation time t \[s\].
        time: f64,
        /// Index of the offending blade element or wake column (0 if none applies).
        element: usize,
    },
    /// A quantity exceeded its sanity limit: the solution is blowing up.
    #[error(
        "{quantity} exploded at time step {step} (t = {time:.6} s), element {element}: |value| = {value:.3e} > {limit:.3e}"
    )]
    Exploded {
        /// What exceeded its limit, e.g. `wake point velocity`.
        quantity: &'static str,
        /// Time step index (0 outside the time stepping).
        step: usize,
        /// Simulation time t \[s\].
        time: f64,
        /// Index of the offending blade element or wake column (0 if none applies).
        element: usize,
        /// Magnitude reached, in the quantity's unit.
        value: f64,
        /// The limit it exceeded, in the quantity's unit.
        limit: f64,
    },
    /// A loop of the Kinetic Sculpture linkage has no closed assembly (or a singular rate
    /// system) at this crank angle.
    #[error(
        "the Kinetic Sculpture linkage does not close at crank angle {crank_deg:.3} deg (loop {loop_index})"
    )]
    LinkageOpen {
        /// Crank angle θ1 \[deg\].
        crank_deg: f64,
        /// The loop that failed: 1, 2 or 3 (the loop-closure equations of [`crate::linkage`]).
        loop_index: usize,
    },
}
