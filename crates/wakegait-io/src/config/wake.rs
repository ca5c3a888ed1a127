//! Validation of the `[wake]` section (DESIGN.md §6).

use super::*;

/// The `[wake]` section: every default comes from [`WakeParams::default`] (and
/// [`default_shed_interval`] for the wake time step), so the core states each default once.
pub(super) fn validate_wake(
    ctx: &str,
    wk: &RawWake,
    span: f64,
    steps_per_cycle: usize,
    cycle_time: f64,
) -> Result<WakeParams, ConfigError> {
    let d = WakeParams::default();
    let mode = match wk.mode.unwrap_or(match d.mode {
        WakeMode::Free => RawWakeMode::Free,
        WakeMode::Prescribed => RawWakeMode::Prescribed,
        WakeMode::Off => RawWakeMode::Off,
    }) {
        RawWakeMode::Free => WakeMode::Free,
        RawWakeMode::Prescribed => WakeMode::Prescribed,
        RawWakeMode::Off => WakeMode::Off,
    };
    let radius = check_range(
        ctx,
        "wake.core_radius",
        wk.core_radius
            .unwrap_or(d.core.radius().unwrap_or(f64::NAN)),
        0.0,
        span,
        true,
    )?;
    let core = match wk.core_model.unwrap_or(RawCoreModel::LambOseen) {
        RawCoreModel::LambOseen => CoreModel::LambOseen { radius },
        RawCoreModel::Vatistas => CoreModel::Vatistas { radius },
        RawCoreModel::Scully => CoreModel::Scully { radius },
        RawCoreModel::None => CoreModel::None,
    };
    let age_limit = match (wk.max_age_cycles, wk.age_action) {
        (None, None) => DEFAULT_FREEZE_AFTER_CYCLES.map(|a| AgeLimit::Freeze {
            max_age_steps: ((a * steps_per_cycle as f64).round() as usize).max(1),
        }),
        (None, Some(RawAgeAction::None)) => None,
        (Some(a), Some(RawAgeAction::None)) => {
            return Err(ConfigError::invalid(
                ctx,
                "wake.max_age_cycles",
                a,
                "absent with wake.age_action = \"none\" (no age limit)",
            ));
        }
        (None, Some(_)) => {
            return Err(ConfigError::invalid(
                ctx,
                "wake.max_age_cycles",
                "(missing)",
                "set together with wake.age_action",
            ));
        }
        (Some(a), action) => {
            let a = check_range(ctx, "wake.max_age_cycles", a, 0.0, 1e4, true)?;
            let max_age_steps = ((a * steps_per_cycle as f64).round() as usize).max(1);
            Some(match action.unwrap_or(RawAgeAction::Freeze) {
                RawAgeAction::Freeze => AgeLimit::Freeze { max_age_steps },
                RawAgeAction::Drop => AgeLimit::Drop { max_age_steps },
                RawAgeAction::None => unreachable!("handled above"),
            })
        }
    };
    let tree = match wk.tree_tolerance {
        Some(tol) => TreecodeParams::with_tolerance(check_range(
            ctx,
            "wake.tree_tolerance",
            tol,
            0.0,
            0.1,
            true,
        )?),
        None => TreecodeParams::default(),
    };
    let summation = match wk.summation.unwrap_or(RawSummation::Auto) {
        RawSummation::Auto => Summation::Auto {
            thresholds: None,
            tree,
        },
        RawSummation::Direct => Summation::Direct,
        RawSummation::Tree => Summation::Treecode(tree),
    };
    let shed_interval = check_int(
        ctx,
        "wake.shed_every_steps",
        wk.shed_every_steps
            .unwrap_or(default_shed_interval(steps_per_cycle) as i64),
        1,
        steps_per_cycle.max(1) as i64,
    )?;
    if !steps_per_cycle.is_multiple_of(shed_interval) {
        return Err(ConfigError::invalid(
            ctx,
            "wake.shed_every_steps",
            shed_interval,
            format!("a divisor of the {steps_per_cycle} steps per cycle"),
        ));
    }
    let core_growth = core_growth(ctx, wk, d.core_growth, core.radius().is_some())?;
    let far_wake = far_wake(ctx, wk, d.far_wake)?;
    let rollup_default = DEFAULT_ROLLUP && mode == WakeMode::Free && core.radius().is_some();
    let rollup = rollup(ctx, wk, cycle_time, rollup_default)?;
    Ok(WakeParams {
        rollup,
        far_wake,
        core_growth,
        shed_interval,
        precision: match wk.precision.unwrap_or(match d.precision {
            Precision::F64 => RawPrecision::F64,
            Precision::F32 => RawPrecision::F32,
        }) {
            RawPrecision::F64 => Precision::F64,
            RawPrecision::F32 => Precision::F32,
        },
        mode,
        core,
        age_limit,
        summation,
        symmetry: match wk.symmetry.unwrap_or(RawSymmetry::Auto) {
            RawSymmetry::Auto => Symmetry::Auto,
            RawSymmetry::Off => Symmetry::Off,
        },
        integrator: match wk.integrator {
            None => d.integrator,
            Some(RawIntegrator::AdamsBashforth2) => WakeIntegrator::AdamsBashforth2,
            Some(RawIntegrator::RungeKutta3) => WakeIntegrator::RungeKutta3,
            Some(RawIntegrator::RungeKutta4) => WakeIntegrator::RungeKutta4,
        },
        ring_circulation: match wk.ring_circulation {
            None => d.ring_circulation,
            Some(RawRingCirculation::MidInterval) => RingCirculation::MidInterval,
            Some(RawRingCirculation::AtShedding) => RingCirculation::AtShedding,
        },
    })
}

/// `wake.far_wake` and `wake.far_wake_omega_dt` (defaults from `default`).
fn far_wake(ctx: &str, wk: &RawWake, default: FarWake) -> Result<FarWake, ConfigError> {
    let default_bound = match default {
        FarWake::Extrapolated { max_omega_dt } => max_omega_dt,
        FarWake::EveryStage => DEFAULT_FAR_WAKE_OMEGA_DT,
    };
    let bound = wk
        .far_wake_omega_dt
        .map(|v| check_range(ctx, "wake.far_wake_omega_dt", v, 0.0, 0.5, true))
        .transpose()?
        .unwrap_or(default_bound);
    Ok(match wk.far_wake {
        None => match default {
            FarWake::Extrapolated { .. } => FarWake::Extrapolated {
                max_omega_dt: bound,
            },
            FarWake::EveryStage => FarWake::EveryStage,
        },
        Some(RawFarWake::Extrapolated) => FarWake::Extrapolated {
            max_omega_dt: bound,
        },
        Some(RawFarWake::EveryStage) => FarWake::EveryStage,
    })
}

/// `wake.core_growth`, `core_growth_a1`, `core_growth_delta`, `kinematic_viscosity` and
/// `strain_correction` (defaults from `default`, the core's). A `core_growth_delta` without
/// `core_growth` selects the constant law (case files written before the Bhagwat–Leishman
/// default); 0 there turns growth off.
fn core_growth(
    ctx: &str,
    wk: &RawWake,
    default: Option<CoreGrowth>,
    has_core: bool,
) -> Result<Option<CoreGrowth>, ConfigError> {
    let base = default.unwrap_or_default();
    let kind = match (wk.core_growth, wk.core_growth_delta) {
        (Some(k), _) => k,
        (None, Some(0.0)) => RawCoreGrowth::None,
        (None, Some(_)) => RawCoreGrowth::Constant,
        (None, None) => match default.map(|g| g.law) {
            None => RawCoreGrowth::None,
            Some(_) if !has_core => RawCoreGrowth::None,
            Some(CoreGrowthLaw::Constant { .. }) => RawCoreGrowth::Constant,
            Some(CoreGrowthLaw::BhagwatLeishman { .. }) => RawCoreGrowth::BhagwatLeishman,
        },
    };
    let misplaced = |field: &str, value: f64, law: &str| {
        Err(ConfigError::invalid(
            ctx,
            field,
            value,
            format!("absent with wake.core_growth = \"{law}\""),
        ))
    };
    let law = match kind {
        RawCoreGrowth::None => {
            if let Some(a1) = wk.core_growth_a1 {
                return misplaced("wake.core_growth_a1", a1, "none");
            }
            if let Some(v) = wk.core_growth_delta.filter(|&v| v != 0.0) {
                return misplaced("wake.core_growth_delta", v, "none");
            }
            return Ok(None);
        }
        RawCoreGrowth::Constant => {
            if let Some(a1) = wk.core_growth_a1 {
                return misplaced("wake.core_growth_a1", a1, "constant");
            }
            let d = match base.law {
                CoreGrowthLaw::Constant { delta } => delta,
                CoreGrowthLaw::BhagwatLeishman { .. } => DEFAULT_CORE_GROWTH_DELTA,
            };
            let v = wk.core_growth_delta.unwrap_or(d);
            CoreGrowthLaw::Constant {
                delta: check_range(ctx, "wake.core_growth_delta", v, 1.0, 1e4, false)?,
            }
        }
        RawCoreGrowth::BhagwatLeishman => {
            if let Some(v) = wk.core_growth_delta {
                return misplaced("wake.core_growth_delta", v, "bhagwat-leishman");
            }
            let d = match base.law {
                CoreGrowthLaw::BhagwatLeishman { a1 } => a1,
                CoreGrowthLaw::Constant { .. } => DEFAULT_BHAGWAT_LEISHMAN_A1,
            };
            let v = wk.core_growth_a1.unwrap_or(d);
            CoreGrowthLaw::BhagwatLeishman {
                a1: check_range(ctx, "wake.core_growth_a1", v, 0.0, 1e-1, false)?,
            }
        }
    };
    if !has_core {
        let field = match wk.core_growth_delta {
            Some(_) if wk.core_growth.is_none() => "wake.core_growth_delta",
            _ => "wake.core_growth",
        };
        return Err(ConfigError::invalid(
            ctx,
            field,
            match law {
                CoreGrowthLaw::Constant { delta } => format!("constant (delta {delta})"),
                CoreGrowthLaw::BhagwatLeishman { .. } => "bhagwat-leishman".into(),
            },
            "\"none\" (or core_growth_delta = 0) with core_model = \"none\" (no core to grow)",
        ));
    }
    let kinematic_viscosity = check_range(
        ctx,
        "wake.kinematic_viscosity",
        wk.kinematic_viscosity.unwrap_or(base.kinematic_viscosity),
        0.0,
        1e-2,
        true,
    )?;
    Ok(Some(CoreGrowth {
        law,
        kinematic_viscosity,
        strain_correction: wk.strain_correction.unwrap_or(base.strain_correction),
    }))
}

/// `wake.rollup` and `wake.rollup_age_cycles` (τ_c in cycles, default
/// [`DEFAULT_ROLLUP_AGE_CYCLES`]; a row is consolidated at the first shed at which it is at
/// least τ_c old). `default`: whether the wake rolls up when `wake.rollup` is absent
/// ([`DEFAULT_ROLLUP`] for a free wake with a core).
fn rollup(
    ctx: &str,
    wk: &RawWake,
    cycle_time: f64,
    default: bool,
) -> Result<Option<Rollup>, ConfigError> {
    let cycles = wk
        .rollup_age_cycles
        .map(|v| check_range(ctx, "wake.rollup_age_cycles", v, 0.0, 1e3, true))
        .transpose()?;
    // A prescribed wake is not unstable and has no use for it; a wake without a core would
    // make its nodes singular.
    match wk.rollup.unwrap_or(default) {
        false => match cycles {
            Some(v) if wk.rollup == Some(false) => Err(ConfigError::invalid(
                ctx,
                "wake.rollup_age_cycles",
                v,
                "absent with wake.rollup = false",
            )),
            Some(v) => Err(ConfigError::invalid(
                ctx,
                "wake.rollup_age_cycles",
                v,
                "absent without a roll-up (a prescribed wake, or core_model = \"none\")",
            )),
            None => Ok(None),
        },
        true => Ok(Some(Rollup {
            age: cycles.unwrap_or(DEFAULT_ROLLUP_AGE_CYCLES) * cycle_time,
        })),
    }
}
