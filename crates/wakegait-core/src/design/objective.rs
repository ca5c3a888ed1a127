//! The objective of every search (DESIGN.md §9): apply a design d to the base case, simulate,
//! take its wake structure W (the last cycle, relative to the body at the end of the run) and
//! match it to the target W_d. One function, used by the CLI, Python and the tests, so a design
//! is classified the same way everywhere: a design the parameter checks reject (e.g. a tip
//! chord ≤ 0) or whose linkage does not close is infeasible; any other simulation failure or a
//! layout mismatch is a failure.

use super::*;
use crate::NumericalError;
use crate::simulation::{SimError, simulate};

/// The wake structure W of a simulated case (`steps_per_cycle` output steps per gait cycle).
pub fn wake_of(case: &CaseParams, steps_per_cycle: usize) -> Result<WakeStructure, SimError> {
    let r = simulate(case, &mut |_| {})?;
    wake_structure(case, &r, steps_per_cycle)
}

/// The wake structure W of the result `r` of `case` (one definition for the design search and
/// a run's `wake_points.csv`): the UVLM's lattice wake is taken on the lifting line's layout
/// first (element edges, a row per wake step, [`crate::uvlm::element_wake`]).
pub fn wake_structure(
    case: &CaseParams,
    r: &crate::simulation::SimulationResult,
    steps_per_cycle: usize,
) -> Result<WakeStructure, SimError> {
    let element;
    let wake = match case.aero.model {
        crate::aero::AeroModel::Uvlm(_) => {
            element = crate::uvlm::element_wake(case, &r.final_wake)?;
            &element
        }
        _ => &r.final_wake,
    };
    Ok(WakeStructure::from_wake(
        wake,
        &r.final_wing.body_position,
        steps_per_cycle,
    ))
}

/// One design evaluation: apply `x` (interface units) to `base`, simulate, compare W with
/// `target` (already on the design's layout, see [`resample`]).
pub fn objective(
    space: &DesignSpace,
    base: &CaseParams,
    target: &WakeStructure,
    steps_per_cycle: usize,
    x: &[f64],
) -> Evaluation {
    let p = match space.apply(base, x) {
        Ok(p) => p,
        Err(reason) => return Evaluation::Infeasible(reason.to_string()),
    };
    match wake_of(&p, steps_per_cycle) {
        Ok(w) => match wake_match(&w, target) {
            Ok(m) => Evaluation::Ok(m),
            Err(e) => Evaluation::Failed(e.to_string()),
        },
        Err(SimError::Param(e)) => Evaluation::Infeasible(e.to_string()),
        Err(SimError::Numerical(e @ NumericalError::LinkageOpen { .. })) => {
            Evaluation::Infeasible(e.to_string())
        }
        Err(e) => Evaluation::Failed(e.to_string()),
    }
}
