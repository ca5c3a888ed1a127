//! Wake metrics that compare gaits (DESIGN.md §12): the strength of the vortices shed in the
//! downstroke and in the upstroke.
//!
//! **Half-strokes** (DESIGN.md §2). The half-strokes belong to the wing tip, which carries the
//! tip vortex: a step belongs to the downstroke while the left wing's tip moves down in the body
//! frame (ż_tip < 0), otherwise to the upstroke. On Aerobat's linkage the hand wing lags the
//! humerus by about 48°, so the humerus rate would put the hand wing's downstroke vortex into
//! the "upstroke" for ~16 % of the cycle. This is the one place the rule is written.
//!
//! **Vortex strength of a half-stroke** [m²/s]: the largest spanwise peak of |Γ(s)| shed
//! during it, `max_t max_i |Γ_i(t)|`. For a distribution that rises from zero at the tip to a
//! peak, the trailed vorticity between the tip and the peak carries exactly the peak circulation
//! and rolls up into the tip vortex, so this is the circulation of the tip vortex shed in that
//! half-stroke (the vortex-ring strength of the seed's Figs. 4–6). The mean over the half-stroke
//! of the spanwise peak is reported too (`mean_*`), which also weighs how long the vortex is shed.
//! Because Γ lags the kinematics, the largest positive and negative Γ of the cycle are reported
//! as well (sign-resolved vortex strengths).
//!
//! **Cycle-mean loads** ([`cycle_loads`]): the mean force F̄ over the last cycle (inertial
//! frame; lift L̄ = F̄_z, thrust T̄ = F̄_x), the coefficients C_L = L̄/(qS) and C_T = T̄/(qS) with
//! q = ½ρU² and S the planform area of both wings ([`SimulationResult::reference_area`]), the
//! mean aerodynamic power P̄ ([`StepRecord::aero_power`]), Garrick's propulsive efficiency
//! η = T̄U/P̄ and the lift per unit power L̄/P̄ (both undefined for P̄ ≤ 0, a wing extracting
//! energy from the air). Checked against the steady elliptic wing, C_L = 2π sin α/(1 + 2/AR),
//! C_T = −C_L²/(πAR), in `tests/validation_metrics.rs`.

use crate::ParamError;
use crate::biot_savart::Segments;
use crate::field::{
    DEFAULT_CUTOFF_SIGMAS, FieldParams, Grid, GridResolution, VorticityMethod, drawn_core_radius,
    marching_cubes, vorticity_field,
};
use crate::kinematics::V3;
use crate::simulation::{SimulationResult, StepRecord};
use crate::wake::{Wake, WakeParams};

/// Cycle-mean loads of a run and their coefficients (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleLoads {
    /// Mean force F̄ over the last cycle, inertial frame \[N\]: lift = z, thrust = x, side = y.
    pub force: V3,
    /// Mean aerodynamic power P̄ over the last cycle \[W\] ([`StepRecord::aero_power`]).
    pub power: f64,
    /// Reference area S: planform area of both wings \[m²\].
    pub reference_area: f64,
    /// Dynamic pressure q = ½ρU² \[Pa\].
    pub dynamic_pressure: f64,
    /// C_L = F̄_z/(qS) \[-\].
    pub lift_coefficient: f64,
    /// C_T = F̄_x/(qS) \[-\].
    pub thrust_coefficient: f64,
    /// η = T̄U/P̄ \[-\]; `None` when P̄ ≤ 0.
    pub propulsive_efficiency: Option<f64>,
    /// L̄/P̄ \[N/W\]; `None` when P̄ ≤ 0.
    pub lift_per_power: Option<f64>,
}

/// [`CycleLoads`] of the last `steps_per_cycle` steps of `result` in air of density `density`
/// \[kg/m³\] at flight speed `speed` \[m/s\].
pub fn cycle_loads(
    result: &SimulationResult,
    steps_per_cycle: usize,
    density: f64,
    speed: f64,
) -> CycleLoads {
    let force = result.mean_force_last_cycle(steps_per_cycle);
    let reference_area = result.reference_area();
    let q = 0.5 * density * speed.powi(2);
    let power = result.mean_power_last_cycle(steps_per_cycle);
    CycleLoads {
        force,
        power,
        reference_area,
        dynamic_pressure: q,
        lift_coefficient: force.z / (q * reference_area),
        thrust_coefficient: force.x / (q * reference_area),
        propulsive_efficiency: (power > 0.0).then(|| force.x * speed / power),
        lift_per_power: (power > 0.0).then(|| force.z / power),
    }
}

/// Which half of the gait cycle a step belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HalfStroke {
    /// The left wing's tip moves down in the body frame (ż_tip < 0).
    Down,
    /// The left wing's tip moves up or is at rest (ż_tip ≥ 0).
    Up,
}

impl HalfStroke {
    /// The half-stroke of a left-tip velocity in the body frame [m/s].
    pub fn of_tip_velocity(v: &V3) -> Self {
        if v.z < 0.0 {
            HalfStroke::Down
        } else {
            HalfStroke::Up
        }
    }

    /// The half-stroke of a step.
    pub fn of(record: &StepRecord) -> Self {
        Self::of_tip_velocity(&record.left_tip_velocity)
    }
}

/// Shed vortex strengths over one cycle.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VortexStrengths {
    /// Peak |Γ| over the downstroke \[m²/s\].
    pub downstroke: f64,
    /// Peak |Γ| over the upstroke \[m²/s\].
    pub upstroke: f64,
    /// Sign (+1 or −1) of the circulation at the downstroke peak: +1 is lift-producing
    /// (DESIGN.md §5).
    pub downstroke_sign: f64,
    /// Sign (+1 or −1) of the circulation at the upstroke peak.
    pub upstroke_sign: f64,
    /// Mean of the spanwise peak |Γ| over the downstroke \[m²/s\].
    pub mean_downstroke: f64,
    /// Mean of the spanwise peak |Γ| over the upstroke \[m²/s\].
    pub mean_upstroke: f64,
    /// Largest positive Γ_i over the whole cycle \[m²/s\] (≥ 0): the lift-producing
    /// tip-vortex circulation, whatever the half-stroke.
    ///
    /// The bound circulation lags the kinematics (the unsteady Kutta–Joukowski lag c/U is
    /// 0.15 s against a 0.5 s period in the paper case), so the early upstroke still sheds
    /// downstroke-signed circulation; this and `peak_negative` separate the vortices by sign
    /// instead of time.
    pub peak_positive: f64,
    /// Largest −Γ_i over the whole cycle \[m²/s\] (≥ 0, a magnitude): the negative-lift
    /// tip-vortex circulation, whatever the half-stroke (see `peak_positive`).
    pub peak_negative: f64,
    /// Fraction of the cycle spent in the downstroke.
    pub downstroke_fraction: f64,
    /// Spanwise peak |Γ| of every step of the cycle [m²/s], same order as the records.
    pub peak_per_step: Vec<f64>,
}

/// Vortex strengths of the records of one cycle (e.g. `SimulationResult::last_cycle`).
pub fn vortex_strengths(cycle: &[StepRecord]) -> VortexStrengths {
    let mut v = VortexStrengths::default();
    let (mut n_down, mut n_up) = (0usize, 0usize);
    for rec in cycle {
        let peak = rec.gamma.iter().fold(0.0f64, |a, g| a.max(g.abs()));
        let signed = rec
            .gamma
            .iter()
            .copied()
            .find(|g| g.abs() == peak)
            .unwrap_or(0.0);
        let sign = if signed < 0.0 { -1.0 } else { 1.0 };
        for g in &rec.gamma {
            v.peak_positive = v.peak_positive.max(*g);
            v.peak_negative = v.peak_negative.max(-*g);
        }
        v.peak_per_step.push(peak);
        match HalfStroke::of(rec) {
            HalfStroke::Down => {
                if peak > v.downstroke || n_down == 0 {
                    v.downstroke_sign = sign;
                }
                v.downstroke = v.downstroke.max(peak);
                v.mean_downstroke += peak;
                n_down += 1;
            }
            HalfStroke::Up => {
                if peak > v.upstroke || n_up == 0 {
                    v.upstroke_sign = sign;
                }
                v.upstroke = v.upstroke.max(peak);
                v.mean_upstroke += peak;
                n_up += 1;
            }
        }
    }
    v.mean_downstroke /= n_down.max(1) as f64;
    v.mean_upstroke /= n_up.max(1) as f64;
    v.downstroke_fraction = n_down as f64 / cycle.len().max(1) as f64;
    v
}

/// Volumes inside the ω_x iso-surfaces of the vorticity shed in each half-stroke of the last
/// cycle (the reading of the seed's Fig. 4).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HalfStrokeVolumes {
    /// ω_x levels [1/s]; a positive level encloses ω_x ≥ level, a negative one ω_x ≤ level.
    pub levels: Vec<f64>,
    /// Volume inside each level of the downstroke's wake \[m³\], len = `levels.len()`.
    pub downstroke: Vec<f64>,
    /// Volume inside each level of the upstroke's wake \[m³\], len = `levels.len()`.
    pub upstroke: Vec<f64>,
}

/// The wake rings shed in `half` during the last `steps_per_cycle` steps, as a lattice of their
/// own: a ring (between rows k − 1 and k) belongs to the half-stroke of the step at which row k
/// was shed. Shared edges with rings of the other half-stroke carry this ring's full circulation
/// (the other ring is absent), so the sub-lattice is closed.
pub fn rings_shed_in(
    result: &SimulationResult,
    steps_per_cycle: usize,
    half: HalfStroke,
) -> Vec<Wake> {
    let wake = &result.final_wake;
    let last = result.records.len().saturating_sub(1);
    let first = last.saturating_sub(steps_per_cycle);
    let belongs = |k: usize| {
        let step = wake.shed_step[k];
        step > first
            && result
                .records
                .get(step)
                .is_some_and(|r| HalfStroke::of(r) == half)
    };
    let mut runs = vec![];
    let mut k = 1;
    while k < wake.rows() {
        if belongs(k) {
            let start = k;
            while k < wake.rows() && belongs(k) {
                k += 1;
            }
            runs.push((start - 1, k - 1));
        } else {
            k += 1;
        }
    }
    runs.into_iter()
        .map(|(a, b)| wake.sub_rows(a..b + 1))
        .collect()
}

/// [`HalfStrokeVolumes`] of a run's final wake: the Gaussian-filament vorticity
/// ([`vorticity_field`] with Gaussian filaments, each segment's σ its own core radius, grown to
/// its age when `wake.core_growth` is set, as the wake's velocity used; contributions below
/// `floor` [1/s] dropped) of the rings shed in each half-stroke of the last cycle
/// ([`rings_shed_in`]) on a grid around them (margin 3σ of the widest core) whose spacing
/// resolves the |Γ|ℓ-weighted median core that the lowest |level| draws
/// ([`drawn_core_radius`], [`GridResolution::Resolving`]: h ≤ σ/2) within at most `max_points`
/// points, and the volume enclosed by each marching-cubes iso-surface. A wake without a
/// core (singular kernel) has no volumes (`None`).
/// With `as_shed` every segment keeps the initial core σ0 instead (the vorticity at the
/// concentration it was shed with, where the wake has carried it: the reading of a model
/// without diffusion, such as the seed's).
pub fn half_stroke_volumes(
    result: &SimulationResult,
    steps_per_cycle: usize,
    wake: &WakeParams,
    levels: &[f64],
    max_points: usize,
    floor: f64,
    as_shed: bool,
) -> Result<Option<HalfStrokeVolumes>, ParamError> {
    let growth = wake.core_growth.filter(|_| !as_shed);
    let Some(sigma) = wake.core.radius() else {
        return Ok(None);
    };
    let step = result.records.len().saturating_sub(1);
    let volumes = |half: HalfStroke| -> Result<Vec<f64>, ParamError> {
        let mut segments = Segments::default();
        let mut part = Segments::default();
        for w in rings_shed_in(result, steps_per_cycle, half) {
            match &growth {
                Some(g) => {
                    w.segments_with_core_growth(None, g, sigma, step, result.time_step, &mut part)
                }
                None => w.segments(None, &mut part),
            }
            for i in 0..part.len() {
                segments.push(part.a(i), part.b(i), part.gamma[i]);
                if growth.is_some() {
                    segments.core_radius.push(part.core_radius_or(i, sigma));
                }
            }
        }
        if segments.is_empty() {
            return Ok(vec![0.0; levels.len()]);
        }
        let widest = segments.core_radius.iter().fold(sigma, |a, &b| a.max(b));
        // The grid resolves the median core the lowest level draws (h ≤ σ/2) unless that
        // exceeds the budget: a point budget alone would make h follow the box, which a
        // scattered wake can make several times coarser than its cores.
        let lowest = levels.iter().fold(f64::MAX, |a, l| a.min(l.abs()));
        let drawn = drawn_core_radius(&segments, sigma, lowest, 0.5).unwrap_or(sigma);
        let grid = Grid::around_segments(
            &segments,
            3.0 * widest,
            GridResolution::Resolving {
                sigma: drawn,
                max_points,
            },
        )?;
        let field = FieldParams {
            core: wake.core,
            vorticity: VorticityMethod::GaussianFilament {
                sigma,
                cutoff_sigmas: DEFAULT_CUTOFF_SIGMAS,
                floor,
            },
        };
        let omega = vorticity_field(&segments, &grid, &field)?;
        let wx: Vec<f64> = omega.iter().map(|w| w[0]).collect();
        let neg: Vec<f64> = wx.iter().map(|v| -v).collect();
        levels
            .iter()
            .map(|&level| {
                let mesh = if level >= 0.0 {
                    marching_cubes(&wx, &grid, level)?
                } else {
                    marching_cubes(&neg, &grid, -level)?
                };
                Ok(mesh.enclosed_volume().abs())
            })
            .collect()
    };
    Ok(Some(HalfStrokeVolumes {
        levels: levels.to_vec(),
        downstroke: volumes(HalfStroke::Down)?,
        upstroke: volumes(HalfStroke::Up)?,
    }))
}
