//! Validation of the `[wing]`, `[flight]` (constrained mode), `[gait]` and `[solver]`
//! sections (DESIGN.md §2–§5, §11), with their details: the mount, the lifting-line validation
//! keys and the Fourier overrides. Defaults come from the core's `Default` impls and constants.

use super::*;

/// Converts a degree series override (radians). An override replaces the preset's whole series
/// of that variable: keys it does not name are zero (no mean, no cos or sin terms), never the
/// preset's.
pub(super) fn series(
    ctx: &str,
    field: &str,
    raw: Option<&RawSeries>,
    preset: FourierSeries,
) -> Result<FourierSeries, ConfigError> {
    let Some(raw) = raw else { return Ok(preset) };
    let conv = |name: &str, v: &[f64]| -> Result<Vec<f64>, ConfigError> {
        if v.len() > 20 {
            return Err(ConfigError::invalid(
                ctx,
                &format!("{field}.{name}"),
                format!("{} coefficients", v.len()),
                "at most 20 harmonics",
            ));
        }
        v.iter()
            .enumerate()
            .map(|(m, x)| {
                check_range(
                    ctx,
                    &format!("{field}.{name}[{m}]"),
                    *x,
                    -360.0,
                    360.0,
                    false,
                )
                .map(f64::to_radians)
            })
            .collect()
    };
    let mean = match raw.mean {
        Some(m) => {
            check_range(ctx, &format!("{field}.mean"), m, -180.0, 180.0, false)?.to_radians()
        }
        None => 0.0,
    };
    let cos = match &raw.cos {
        Some(c) => conv("cos", c)?,
        None => vec![],
    };
    let sin = match &raw.sin {
        Some(s) => conv("sin", s)?,
        None => vec![],
    };
    Ok(FourierSeries { mean, cos, sin })
}

/// Largest `flight.density` [kg/m³]: liquids too (water 998, water-tunnel experiments; glycerol
/// mixtures up to ≈ 1260), with margin. (0 is allowed: vacuum, for free-flight checks.)
pub const MAX_DENSITY: f64 = 2000.0;

/// Largest `wing.profile_drag` C_d0 (a flat plate broadside is ≈ 2).
pub const MAX_PROFILE_DRAG: f64 = 2.0;

/// `wing.pitch_axis` (fraction of the root chord, 0 ≤ f ≤ 1; unset = the flat-segment axis
/// x = 0: the leading-edge spar of the rectangular wing and the armwing, the quarter chord of
/// the elliptic wing) and `wing.profile_drag` (C_d0, 0 ≤ C_d0 ≤ 2, default 0).
pub(super) fn validate_wing_aero(ctx: &str, wr: &RawWing) -> Result<(PitchAxis, f64), ConfigError> {
    let pitch_axis = match wr.pitch_axis {
        None => PitchAxis::SegmentAxis,
        Some(f) => {
            PitchAxis::ChordFraction(check_range(ctx, "wing.pitch_axis", f, 0.0, 1.0, false)?)
        }
    };
    let profile_drag = check_range(
        ctx,
        "wing.profile_drag",
        wr.profile_drag.unwrap_or(0.0),
        0.0,
        MAX_PROFILE_DRAG,
        false,
    )?;
    Ok((pitch_axis, profile_drag))
}

/// `wing.mount` and `wing.body_gap`: Aerobat's shoulders for the presets built on its linkage,
/// the centre line for `rigid` (DESIGN.md §3, §4).
pub(super) fn validate_mount(
    ctx: &str,
    wr: &RawWing,
    kind: RawMorphing,
    span: f64,
) -> Result<Mount, ConfigError> {
    let default = if kind == RawMorphing::Rigid {
        RawMount::Straight
    } else {
        RawMount::Aerobat
    };
    Ok(match wr.mount.unwrap_or(default) {
        RawMount::Aerobat => {
            if wr.body_gap.is_some() {
                return Err(ConfigError::invalid(
                    ctx,
                    "wing.body_gap",
                    "(set)",
                    "only with wing.mount = \"straight\" (Aerobat's gap follows from its shoulders)",
                ));
            }
            Mount::Aerobat
        }
        RawMount::Straight => Mount::Straight {
            body_gap: check_range(
                ctx,
                "wing.body_gap",
                wr.body_gap.unwrap_or(0.0),
                0.0,
                0.5 * span,
                false,
            )?,
        },
    })
}

/// `[wing]`: planform, span, chords, mount and the lifting-line validation keys. Defaults from
/// [`WingParams::default`]. Returns the parameters, the checked wing and C_d0.
pub(super) fn validate_wing(
    ctx: &str,
    wr: &RawWing,
    kind: RawMorphing,
) -> Result<(WingParams, Wing, f64), ConfigError> {
    let d = WingParams::default();
    let span = check_range(ctx, "wing.span", wr.span.unwrap_or(d.span), 0.0, 1e5, true)?;
    let mean_chord = check_range(
        ctx,
        "wing.mean_chord",
        wr.mean_chord.unwrap_or(d.mean_chord),
        0.0,
        span,
        true,
    )?;
    let proximal_span = wr.proximal_span.unwrap_or(d.proximal_span.min(0.25 * span));
    let planform_kind = wr.planform.unwrap_or(RawPlanform::Armwing);
    if planform_kind != RawPlanform::Armwing {
        for (key, present) in [
            ("wing.proximal_chord", wr.proximal_chord.is_some()),
            ("wing.distal_sweep_deg", wr.distal_sweep_deg.is_some()),
        ] {
            if present {
                return Err(ConfigError::invalid(
                    ctx,
                    key,
                    "(set)",
                    "only with wing.planform = \"armwing\"",
                ));
            }
        }
    }
    let planform = match planform_kind {
        RawPlanform::Rectangular => Planform::Rectangular,
        RawPlanform::Elliptic => Planform::Elliptic,
        RawPlanform::Armwing => Planform::Armwing {
            proximal_chord: wr.proximal_chord.unwrap_or(mean_chord),
            distal_sweep: check_range(
                ctx,
                "wing.distal_sweep_deg",
                wr.distal_sweep_deg.unwrap_or(0.0),
                -89.0,
                89.0,
                false,
            )?
            .to_radians(),
        },
    };
    let mount = validate_mount(ctx, wr, kind, span)?;
    let (pitch_axis, profile_drag) = validate_wing_aero(ctx, wr)?;
    let wing = WingParams {
        span,
        mean_chord,
        proximal_span,
        planform,
        mount,
        pitch_axis,
    };
    let checked_wing = Wing::new(wing).map_err(|e| ConfigError::from_param(ctx, e))?;

    Ok((wing, checked_wing, profile_drag))
}

/// `[flight]` of the constrained mode: speed, density, body pitch and heave (the free-flight
/// keys are [`validate_body`]'s). Defaults from [`BodyParams::default`] and
/// [`AeroParams::default`].
pub(super) fn validate_flight(
    ctx: &str,
    fl: &RawFlight,
    span: f64,
) -> Result<(BodyParams, f64), ConfigError> {
    let (body, aero) = (BodyParams::default(), AeroParams::default());
    let speed = check_range(
        ctx,
        "flight.speed",
        fl.speed.unwrap_or(body.speed),
        0.0,
        100.0,
        true,
    )?;
    let density = check_range(
        ctx,
        "flight.density",
        fl.density.unwrap_or(aero.density),
        0.0,
        MAX_DENSITY,
        false,
    )?;
    let pitch = check_range(
        ctx,
        "flight.body_pitch_deg",
        fl.body_pitch_deg.unwrap_or(body.pitch.to_degrees()),
        -90.0,
        90.0,
        false,
    )?
    .to_radians();

    let heave = check_range(
        ctx,
        "flight.heave_amplitude",
        fl.heave_amplitude.unwrap_or(body.heave_amplitude),
        0.0,
        10.0 * span,
        false,
    )?;
    Ok((
        BodyParams {
            speed,
            pitch,
            heave_amplitude: heave,
        },
        density,
    ))
}

/// `[gait]`: frequency, phase offset and the morphing preset with its Fourier overrides (an
/// override replaces the whole series, [`series`]) or the linkage scale. Returns the gait and
/// the preset's name.
pub(super) fn validate_gait(
    ctx: &str,
    gr: &RawGait,
    kind: RawMorphing,
) -> Result<(GaitParams, String), ConfigError> {
    let frequency = check_range(
        ctx,
        "gait.frequency",
        gr.frequency.unwrap_or(DEFAULT_FREQUENCY),
        0.0,
        1000.0,
        true,
    )?;
    let phase_offset = check_range(
        ctx,
        "gait.phase_offset_deg",
        gr.phase_offset_deg.unwrap_or(0.0),
        -360.0,
        360.0,
        false,
    )?
    .to_radians();
    let shape = gr.shape.clone().unwrap_or_default();
    let forbid = |key: &str, present: bool, why: &str| forbid(ctx, key, present, why);
    if kind != RawMorphing::KineticSculpture {
        forbid(
            "gait.linkage_scale",
            gr.linkage_scale.is_some(),
            "only with gait.morphing = \"kinetic-sculpture\"",
        )?;
    }
    let morphing_name = match kind {
        RawMorphing::OneAxis => "one-axis",
        RawMorphing::ThreeAxes => "three-axes",
        RawMorphing::KineticSculpture => "kinetic-sculpture",
        RawMorphing::Rigid => "rigid",
    }
    .to_string();
    let morphing = match kind {
        RawMorphing::Rigid => {
            forbid(
                "gait.shape.radius",
                shape.radius.is_some(),
                "no radius with morphing = \"rigid\" (it follows the humerus)",
            )?;
            forbid(
                "gait.shape.sweep",
                shape.sweep.is_some(),
                "no sweep with morphing = \"rigid\"",
            )?;
            Morphing::Rigid {
                flap: series(
                    ctx,
                    "gait.shape.humerus",
                    shape.humerus.as_ref(),
                    FourierSeries::constant(0.0),
                )?,
                pitch: series(
                    ctx,
                    "gait.shape.pitch",
                    shape.pitch.as_ref(),
                    FourierSeries::constant(0.0),
                )?,
            }
        }
        RawMorphing::OneAxis => {
            forbid(
                "gait.shape.sweep",
                shape.sweep.is_some(),
                "sweep only with morphing = \"three-axes\"",
            )?;
            forbid(
                "gait.shape.pitch",
                shape.pitch.is_some(),
                "pitch only with morphing = \"three-axes\" or \"rigid\"",
            )?;
            Morphing::OneAxis {
                humerus: series(
                    ctx,
                    "gait.shape.humerus",
                    shape.humerus.as_ref(),
                    presets::humerus(),
                )?,
                radius: series(
                    ctx,
                    "gait.shape.radius",
                    shape.radius.as_ref(),
                    presets::radius(),
                )?,
            }
        }
        RawMorphing::ThreeAxes => Morphing::ThreeAxes(ShapeFunctions {
            humerus: series(
                ctx,
                "gait.shape.humerus",
                shape.humerus.as_ref(),
                presets::humerus(),
            )?,
            radius: series(
                ctx,
                "gait.shape.radius",
                shape.radius.as_ref(),
                presets::radius(),
            )?,
            sweep: series(
                ctx,
                "gait.shape.sweep",
                shape.sweep.as_ref(),
                presets::sweep(),
            )?,
            pitch: series(
                ctx,
                "gait.shape.pitch",
                shape.pitch.as_ref(),
                presets::pitch(),
            )?,
        }),
        RawMorphing::KineticSculpture => {
            forbid(
                "gait.shape",
                gr.shape.is_some(),
                "no Fourier shape with morphing = \"kinetic-sculpture\" (the linkage sets the angles)",
            )?;
            let scale = check_range(
                ctx,
                "gait.linkage_scale",
                gr.linkage_scale.unwrap_or(1.0),
                0.5,
                2.0,
                false,
            )?;
            let link = LinkageParams::default().scaled(scale);
            link.check_closes(360).map_err(|e| {
                ConfigError::invalid(
                    ctx,
                    "gait.linkage_scale",
                    scale,
                    format!("a linkage that closes over the whole cycle ({e})"),
                )
            })?;
            Morphing::KineticSculpture(link)
        }
    };
    let gait = GaitParams::symmetric(frequency, phase_offset, morphing);

    Ok((gait, morphing_name))
}

/// `[solver]`: elements and the time grid (steps per cycle and cycles, or duration and time
/// step). Defaults from [`DEFAULT_ELEMENTS`], [`DEFAULT_STEPS_PER_CYCLE`], [`DEFAULT_CYCLES`].
/// Returns the solver parameters and the steps per cycle.
pub(super) fn validate_solver(
    ctx: &str,
    sr: &RawSolver,
    checked_wing: &Wing,
    frequency: f64,
) -> Result<(SolverParams, usize), ConfigError> {
    let elements = sr.elements.unwrap_or(DEFAULT_ELEMENTS as i64);
    if elements % 2 != 0 || !(4..=400).contains(&elements) {
        return Err(ConfigError::invalid(
            ctx,
            "solver.elements",
            elements,
            "an even integer 4 <= elements <= 400",
        ));
    }
    let elements = elements as usize;
    BladeElements::new(checked_wing, elements).map_err(|e| ConfigError::from_param(ctx, e))?;
    let period = 1.0 / frequency;
    let (time_step, steps, steps_per_cycle) = match (sr.duration, sr.time_step) {
        (Some(duration), Some(time_step)) => {
            for (k, present) in [
                ("solver.steps_per_cycle", sr.steps_per_cycle.is_some()),
                ("solver.cycles", sr.cycles.is_some()),
            ] {
                forbid(
                    ctx,
                    k,
                    present,
                    "not together with solver.duration and solver.time_step",
                )?;
            }
            let duration = check_range(ctx, "solver.duration", duration, 0.0, 1e6, true)?;
            let time_step = check_range(ctx, "solver.time_step", time_step, 0.0, duration, true)?;
            let steps = (duration / time_step).round() as i64;
            let steps = check_int(
                ctx,
                "solver.duration / solver.time_step",
                steps,
                1,
                10_000_000,
            )?;
            let spc = ((period / time_step).round() as usize).max(1);
            (time_step, steps, spc)
        }
        (None, None) => {
            let spc = check_int(
                ctx,
                "solver.steps_per_cycle",
                sr.steps_per_cycle.unwrap_or(DEFAULT_STEPS_PER_CYCLE as i64),
                8,
                100_000,
            )?;
            let cycles = check_int(
                ctx,
                "solver.cycles",
                sr.cycles.unwrap_or(DEFAULT_CYCLES as i64),
                1,
                1000,
            )?;
            (period / spc as f64, spc * cycles, spc)
        }
        (Some(_), None) => {
            return Err(ConfigError::invalid(
                ctx,
                "solver.time_step",
                "(missing)",
                "set together with solver.duration",
            ));
        }
        (None, Some(_)) => {
            return Err(ConfigError::invalid(
                ctx,
                "solver.duration",
                "(missing)",
                "set together with solver.time_step",
            ));
        }
    };
    Ok((
        SolverParams {
            elements,
            time_step,
            steps,
        },
        steps_per_cycle,
    ))
}
