//! Validation of the `[wake]` section (DESIGN.md §6).

use super::*;

/// The `[wake]` section: every default comes from [`WakeParams::default`] (and
/// [`default_shed_interval`] for the wake time step), so the core states each default once.
pub(super) fn validate_wake(
    ctx: &str,
    wk: &RawWake,
    span: f64,
    steps_per_cycle: usize,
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
            min_interactions: AUTO_MIN_INTERACTIONS,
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
    // δ: absent = the default growth (none for a core without radius); 0 = no growth.
    let default_growth = d.core_growth.unwrap_or_default();
    let delta = match wk.core_growth_delta {
        None if core.radius().is_none() || d.core_growth.is_none() => None,
        None => Some(default_growth.eddy_viscosity_factor),
        Some(0.0) => None,
        Some(v) => {
            if core.radius().is_none() {
                return Err(ConfigError::invalid(
                    ctx,
                    "wake.core_growth_delta",
                    v,
                    "0 (no growth) with core_model = \"none\" (no core to grow)",
                ));
            }
            Some(check_range(
                ctx,
                "wake.core_growth_delta",
                v,
                1.0,
                1e4,
                false,
            )?)
        }
    };
    let kinematic_viscosity = check_range(
        ctx,
        "wake.kinematic_viscosity",
        wk.kinematic_viscosity
            .unwrap_or(default_growth.kinematic_viscosity),
        0.0,
        1e-2,
        true,
    )?;
    let core_growth = delta.map(|eddy_viscosity_factor| CoreGrowth {
        eddy_viscosity_factor,
        kinematic_viscosity,
    });
    let far_wake = far_wake(ctx, wk, d.far_wake)?;
    Ok(WakeParams {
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
