//! Gait design: the design space, the wake-matching cost, target resampling, the bat reference
//! gait and the derivative-free searches (DESIGN.md §9).
//!
//! # Design vector
//! `d = (d_1 … d_k)`, each variable with box bounds `[lower, upper]`, kept in the canonical
//! order of [`DesignVariable::all`] and in *interface units* (metres for the chord, degrees for
//! angles, a bare factor for the linkage scale) so that logs and reports read directly:
//! - `proximal_chord` c_p \[m\] and `distal_sweep_deg` Λ_d \[deg\]: the paper's design space
//!   (DESIGN.md §3; the tip chord c_t follows from the mean-chord constraint);
//! - `<shape>_<coefficient>_deg` for the shape variables humerus, radius, sweep and pitch with
//!   the coefficients `mean`, `amplitude` and `phase` of the output function (DESIGN.md §4).
//!   Writing the fundamental as `a_1 cos φ + b_1 sin φ = A cos(φ − φ_0)` (A = hypot(a_1, b_1),
//!   φ_0 = atan2(b_1, a_1)), a new amplitude A′ scales *every* harmonic by A′/A and a new phase
//!   φ_0′ delays the whole oscillating part by Δ = φ_0′ − φ_0, i.e. q(φ) → q(φ − Δ) (harmonic m
//!   is rotated by mΔ), so the waveform's shape is kept. A series without a fundamental
//!   (A = 0) gets `A′ cos(φ − φ_0′)` added. Both wings are changed alike (symmetric design).
//! - `linkage_scale` [-]: every link length and ground pivot of the published Kinetic Sculpture
//!   linkage except the crank scaled by this factor (the same rule as the case-file key
//!   `gait.linkage_scale`; see `LinkageParams::scaled`).
//!
//! Infeasible designs are rejected with a reason, never clipped and never a panic: a tip chord
//! `c_t ≤ 0` (the error of [`Wing::new`]) and a linkage that does not close over the cycle
//! (checked at 360 crank angles before simulating, and again by the simulation itself).
//!
//! # Cost
//! With the wake structure W(d) (rows = shedding steps of the last cycle, columns = span
//! stations, positions relative to the body at the end of the run; [`WakeStructure`]) and a
//! target W_d on the same layout,
//!
//! ```text
//! J(d) = (1/N) Σ_p |W_p(d) − W_d,p|²   \[m²\],   RMS = √J   (reported in mm)
//! ```
//!
//! over all N = rows × columns points (DESIGN.md §9). Where both wakes carry ring
//! circulations, their RMS difference is reported as a diagnostic; it is not part of J.
//! Note that with a prescribed wake, W is the trailing-edge path itself, so J measures
//! kinematics and planform only; a free wake adds the roll-up caused by the circulation.
//!
//! # Resampling rule (targets with another layout)
//! A target with R_t rows and C_t columns is interpolated onto the simulated layout (R rows,
//! C columns) bilinearly in *cycle phase* and *span fraction*:
//! - row r of a layout with R rows was shed at the cycle fraction `(r + 1)/R` (rows equally
//!   spaced in phase over one cycle, the newest row shed at the end of the cycle); target rows
//!   are interpolated linearly in that fraction, and extrapolated linearly from the first two
//!   target rows for the few simulated rows shed before the first target row;
//! - column j of the simulated layout sits at the span fraction η_j = 2 s_j / L of its element
//!   edge (η = −1 right tip, +1 left tip: the cosine-spaced element edges of DESIGN.md §3 with
//!   the edges nearest to the wing roots moved onto them, [`crate::geometry::edge_stations`]);
//!   target columns sit at the same cosine rule ([`ColumnSpacing::Cosine`], what the program
//!   writes) or at equally spaced span fractions ([`ColumnSpacing::Uniform`], typical of
//!   external data), ordered right tip to left tip;
//! - ring circulations are interpolated the same way at the rings' mid-edge span fractions;
//!   a ring is left without circulation if any of its target neighbours has none.
//!
//! The program's own wake at another resolution (steps per cycle, elements) therefore maps to
//! the simulated layout with an interpolation error of second order in the spacings (first
//! order at the wrist kink of the trailing edge).
//!
//! # Searches
//! All searches work in the unit cube `u = (d − lower)/(upper − lower)` and map back to
//! interface units for evaluation; results are identical for any number of threads.
//! - [`Method::Grid`]: a full factorial sweep, `points[i]` equally spaced values per variable
//!   including both bounds, first variable fastest; one parallel batch.
//! - [`Method::NelderMead`]: Nelder & Mead (1965) with the dimension-adaptive coefficients of
//!   Gao & Han (2012, Comput. Optim. Appl. 51:259) — α = 1, β = 1 + 2/n, γ = 0.75 − 1/(2n),
//!   δ = 1 − 1/n (the classical 1, 2, ½, ½ for n = 2). Bounds by projection: every trial point
//!   is clamped onto the box (as scipy's bounded Nelder–Mead does). Written here rather than
//!   taken from `argmin` because argmin's Nelder–Mead has no bounds (a sigmoid or sine
//!   transform would make bound optima unreachable and distort the simplex), evaluates one
//!   point at a time, and cannot replay a log of known evaluations. Each iteration evaluates
//!   the reflection and the expansion point together as one parallel batch (the expansion is
//!   wasted when the reflection is not the new best: fewer wall-clock rounds for a few more
//!   evaluations); contractions and shrinks follow the classical rules, shrinks in parallel.
//!   Converged when the simplex fits in a cube of side `x_tolerance` (unit coordinates) and
//!   its costs spread less than `cost_tolerance_m2`; then restarted from the best vertex with
//!   half the previous initial step, up to `restarts` times, while a restart still improves.
//! - [`Method::CmaEs`]: the (μ/μ_w, λ)-CMA-ES with the default strategy parameters of
//!   Hansen (2016, "The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772, Table 1):
//!   λ = 4 + ⌊3 ln n⌋, μ = ⌊λ/2⌋, log weights, cumulation c_σ, c_c, rank-one c_1, rank-μ c_μ,
//!   damping d_σ, h_σ stall of p_c. Seeded ([`SplitMix64`] + Box–Muller), so a run is
//!   reproducible. Bounds: a candidate outside the box is resampled up to 10 times, then
//!   clamped; the update uses the point actually evaluated. One generation = one parallel
//!   batch. Converged when σ · max √eig(C) < `x_tolerance`.
//!
//! Infeasible or failed evaluations rank last (cost +∞). Every evaluation goes through one
//! memo keyed by the bit pattern of d: a point already known (from `known`, e.g. a resumed
//! log, or earlier in the run) is never evaluated again, and `max_evaluations` counts distinct
//! points, so a resumed search replays the same decisions and ends with the same result.
//!
//! # Bat reference (DESIGN.md §9)
//! [`BatReference`] holds the bat numbers with their sources and scales them to the robot's
//! flight condition by matching the Strouhal number St = f A / U (A = peak-to-peak tip
//! excursion); see its documentation for every number and its reasoning.

use std::collections::{HashMap, HashSet};
use std::f64::consts::PI;
use std::time::Instant;

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rayon::prelude::*;

use crate::biot_savart::SplitMix64;
use crate::geometry::{BladeElements, Planform, Wing};
use crate::kinematics::{FourierSeries, Kinematics, Morphing, ShapeFunctions};
use crate::linkage::LinkageParams;
use crate::simulation::CaseParams;
use crate::wake::WakeStructure;

// ---------------------------------------------------------------------------------------------
// Design variables and the design space
// ---------------------------------------------------------------------------------------------

/// A shape variable of DESIGN.md §4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ShapeVariable {
    Humerus,
    Radius,
    Sweep,
    Pitch,
}

impl ShapeVariable {
    pub const ALL: [ShapeVariable; 4] = [Self::Humerus, Self::Radius, Self::Sweep, Self::Pitch];

    /// The case-file name (`gait.shape.<name>`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Humerus => "humerus",
            Self::Radius => "radius",
            Self::Sweep => "sweep",
            Self::Pitch => "pitch",
        }
    }
}

/// A coefficient of an output function (see the module docs for the amplitude/phase rule).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Coefficient {
    /// Mean a_0 \[deg\].
    Mean,
    /// Amplitude A of the fundamental \[deg\] (higher harmonics scaled along).
    Amplitude,
    /// Phase φ_0 of the fundamental, `A cos(φ − φ_0)` \[deg\] (higher harmonics shifted along).
    Phase,
}

impl Coefficient {
    pub const ALL: [Coefficient; 3] = [Self::Mean, Self::Amplitude, Self::Phase];

    pub fn name(self) -> &'static str {
        match self {
            Self::Mean => "mean",
            Self::Amplitude => "amplitude",
            Self::Phase => "phase",
        }
    }
}

/// One design variable, in interface units (see [`DesignVariable::unit`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum DesignVariable {
    /// Armwing proximal chord c_p \[m\].
    ProximalChord,
    /// Armwing distal leading-edge sweep Λ_d \[deg\].
    DistalSweep,
    /// A Fourier coefficient of a shape variable's output function \[deg\].
    Shape {
        variable: ShapeVariable,
        coefficient: Coefficient,
    },
    /// Kinetic Sculpture link-length scale [-].
    LinkageScale,
}

impl DesignVariable {
    /// Every variable, in the canonical order used for design vectors, logs and reports.
    pub fn all() -> Vec<DesignVariable> {
        let mut v = vec![Self::ProximalChord, Self::DistalSweep];
        for variable in ShapeVariable::ALL {
            for coefficient in Coefficient::ALL {
                v.push(Self::Shape {
                    variable,
                    coefficient,
                });
            }
        }
        v.push(Self::LinkageScale);
        v
    }

    /// The `[design.variables]` key: `proximal_chord`, `distal_sweep_deg`,
    /// `humerus_amplitude_deg`, …, `linkage_scale`.
    pub fn name(&self) -> String {
        match self {
            Self::ProximalChord => "proximal_chord".into(),
            Self::DistalSweep => "distal_sweep_deg".into(),
            Self::Shape {
                variable,
                coefficient,
            } => format!("{}_{}_deg", variable.name(), coefficient.name()),
            Self::LinkageScale => "linkage_scale".into(),
        }
    }

    /// Parses a `[design.variables]` key.
    pub fn from_name(name: &str) -> Option<DesignVariable> {
        Self::all().into_iter().find(|v| v.name() == name)
    }

    /// Unit of the interface value: `"m"`, `"deg"` or `"-"`.
    pub fn unit(&self) -> &'static str {
        match self {
            Self::ProximalChord => "m",
            Self::DistalSweep | Self::Shape { .. } => "deg",
            Self::LinkageScale => "-",
        }
    }

    /// An axis label with the unit, e.g. `"proximal chord c_p \[m\]"`.
    pub fn label(&self) -> String {
        match self {
            Self::ProximalChord => "proximal chord c_p [m]".into(),
            Self::DistalSweep => "distal sweep Λ_d [deg]".into(),
            Self::Shape {
                variable,
                coefficient,
            } => format!("{} {} [deg]", variable.name(), coefficient.name()),
            Self::LinkageScale => "linkage scale [-]".into(),
        }
    }
}

/// A variable with its box bounds `lower < upper` (interface units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub variable: DesignVariable,
    pub lower: f64,
    pub upper: f64,
}

/// The design space: distinct variables in canonical order with finite bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSpace {
    bounds: Vec<Bounds>,
}

impl DesignSpace {
    /// Sorts the variables into canonical order and checks them (at least one, no duplicates,
    /// finite `lower < upper`).
    pub fn new(mut bounds: Vec<Bounds>) -> Result<Self, DesignError> {
        if bounds.is_empty() {
            return Err(DesignError::Space("at least one design variable".into()));
        }
        bounds.sort_by_key(|b| b.variable);
        for w in bounds.windows(2) {
            if w[0].variable == w[1].variable {
                return Err(DesignError::Space(format!(
                    "{} appears twice",
                    w[0].variable.name()
                )));
            }
        }
        for b in &bounds {
            if !(b.lower.is_finite() && b.upper.is_finite() && b.lower < b.upper) {
                return Err(DesignError::Space(format!(
                    "{} = [{}, {}]: allowed finite bounds with lower < upper",
                    b.variable.name(),
                    b.lower,
                    b.upper
                )));
            }
        }
        Ok(Self { bounds })
    }

    pub fn bounds(&self) -> &[Bounds] {
        &self.bounds
    }

    pub fn dim(&self) -> usize {
        self.bounds.len()
    }

    /// Variable names in order.
    pub fn names(&self) -> Vec<String> {
        self.bounds.iter().map(|b| b.variable.name()).collect()
    }

    /// Position of `variable` in the design vector.
    pub fn index_of(&self, variable: DesignVariable) -> Option<usize> {
        self.bounds.iter().position(|b| b.variable == variable)
    }

    /// Unit-cube coordinates of `x`.
    pub fn to_unit(&self, x: &[f64]) -> Vec<f64> {
        self.bounds
            .iter()
            .zip(x)
            .map(|(b, v)| (v - b.lower) / (b.upper - b.lower))
            .collect()
    }

    /// Interface values of unit-cube coordinates `u` (clamped onto the box; u = 1 gives
    /// exactly `upper`).
    pub fn from_unit(&self, u: &[f64]) -> Vec<f64> {
        self.bounds
            .iter()
            .zip(u)
            .map(|(b, &t)| {
                let t = t.clamp(0.0, 1.0);
                if t == 1.0 {
                    b.upper
                } else {
                    (b.lower + t * (b.upper - b.lower)).clamp(b.lower, b.upper)
                }
            })
            .collect()
    }

    /// True if `x` has the right length and lies in the box.
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.dim()
            && self
                .bounds
                .iter()
                .zip(x)
                .all(|(b, v)| *v >= b.lower && *v <= b.upper)
    }

    /// Checks that every variable exists for the base case (armwing planform for c_p and
    /// Λ_d, a Fourier-driven shape variable, the linkage for `linkage_scale`). The message
    /// names the variable and what it needs.
    pub fn check_applicable(&self, base: &CaseParams) -> Result<(), DesignError> {
        for b in &self.bounds {
            let ok = match b.variable {
                DesignVariable::ProximalChord | DesignVariable::DistalSweep => {
                    matches!(base.wing.planform, Planform::Armwing { .. })
                }
                DesignVariable::Shape { variable, .. } => {
                    let mut left = base.gait.left.clone();
                    let mut right = base.gait.right.clone();
                    series_mut(&mut left, variable).is_some()
                        && series_mut(&mut right, variable).is_some()
                }
                DesignVariable::LinkageScale => {
                    matches!(base.gait.left, Morphing::KineticSculpture(_))
                        && matches!(base.gait.right, Morphing::KineticSculpture(_))
                }
            };
            if !ok {
                let needs = match b.variable {
                    DesignVariable::ProximalChord | DesignVariable::DistalSweep => {
                        "wing.planform = \"armwing\"".to_string()
                    }
                    DesignVariable::Shape { variable, .. } => match variable {
                        ShapeVariable::Humerus => "a Fourier-driven gait (gait.morphing = \"one-axis\", \"three-axes\" or \"rigid\")".into(),
                        ShapeVariable::Radius => "gait.morphing = \"one-axis\" or \"three-axes\"".into(),
                        ShapeVariable::Sweep => "gait.morphing = \"three-axes\"".into(),
                        ShapeVariable::Pitch => "gait.morphing = \"three-axes\" or \"rigid\"".into(),
                    },
                    DesignVariable::LinkageScale => "gait.morphing = \"kinetic-sculpture\"".into(),
                };
                return Err(DesignError::Space(format!(
                    "{} needs {needs}",
                    b.variable.name()
                )));
            }
        }
        Ok(())
    }

    /// The case with design `x` applied, or the reason why `x` is infeasible.
    pub fn apply(&self, base: &CaseParams, x: &[f64]) -> Result<CaseParams, String> {
        if x.len() != self.dim() {
            return Err(format!(
                "design vector has {} values, the design space {}",
                x.len(),
                self.dim()
            ));
        }
        if let Some((b, v)) = self.bounds.iter().zip(x).find(|(_, v)| !v.is_finite()) {
            return Err(format!("{} = {v} is not finite", b.variable.name()));
        }
        let mut p = base.clone();
        let mut shape: HashMap<ShapeVariable, [Option<f64>; 3]> = HashMap::new();
        let mut linkage_scale = None;
        for (b, &v) in self.bounds.iter().zip(x) {
            match b.variable {
                DesignVariable::ProximalChord => match &mut p.wing.planform {
                    Planform::Armwing { proximal_chord, .. } => *proximal_chord = v,
                    _ => return Err("proximal_chord needs an armwing planform".into()),
                },
                DesignVariable::DistalSweep => match &mut p.wing.planform {
                    Planform::Armwing { distal_sweep, .. } => *distal_sweep = v.to_radians(),
                    _ => return Err("distal_sweep_deg needs an armwing planform".into()),
                },
                DesignVariable::Shape {
                    variable,
                    coefficient,
                } => {
                    let slot = match coefficient {
                        Coefficient::Mean => 0,
                        Coefficient::Amplitude => 1,
                        Coefficient::Phase => 2,
                    };
                    shape.entry(variable).or_default()[slot] = Some(v.to_radians());
                }
                DesignVariable::LinkageScale => linkage_scale = Some(v),
            }
        }
        for morphing in [&mut p.gait.left, &mut p.gait.right] {
            for (&variable, &[mean, amplitude, phase]) in &shape {
                let series = series_mut(morphing, variable).ok_or_else(|| {
                    format!(
                        "gait has no Fourier output function for {}",
                        variable.name()
                    )
                })?;
                reshape(series, mean, amplitude, phase);
            }
            if let Some(scale) = linkage_scale {
                match morphing {
                    Morphing::KineticSculpture(link) => {
                        // The scale is relative to the published lengths, as `gait.linkage_scale`.
                        let scaled = LinkageParams::default().scaled(scale);
                        scaled
                            .check_closes(360)
                            .map_err(|e| format!("linkage_scale = {scale}: {e}"))?;
                        *link = scaled;
                    }
                    _ => return Err("linkage_scale needs the kinetic-sculpture gait".into()),
                }
            }
        }
        let wing = Wing::new(p.wing).map_err(|e| e.to_string())?;
        BladeElements::new(&wing, p.solver.elements).map_err(|e| e.to_string())?;
        Ok(p)
    }
}

/// The Fourier series driving `variable` in `morphing`, if any.
fn series_mut(morphing: &mut Morphing, variable: ShapeVariable) -> Option<&mut FourierSeries> {
    match (morphing, variable) {
        (Morphing::ThreeAxes(f), v) => Some(match v {
            ShapeVariable::Humerus => &mut f.humerus,
            ShapeVariable::Radius => &mut f.radius,
            ShapeVariable::Sweep => &mut f.sweep,
            ShapeVariable::Pitch => &mut f.pitch,
        }),
        (Morphing::OneAxis { humerus, .. }, ShapeVariable::Humerus) => Some(humerus),
        (Morphing::OneAxis { radius, .. }, ShapeVariable::Radius) => Some(radius),
        (Morphing::Rigid { flap, .. }, ShapeVariable::Humerus) => Some(flap),
        (Morphing::Rigid { pitch, .. }, ShapeVariable::Pitch) => Some(pitch),
        _ => None,
    }
}

/// Amplitude A and phase φ_0 of the fundamental, `a_1 cos φ + b_1 sin φ = A cos(φ − φ_0)`.
pub fn fundamental(series: &FourierSeries) -> (f64, f64) {
    let a = series.cos.first().copied().unwrap_or(0.0);
    let b = series.sin.first().copied().unwrap_or(0.0);
    let amp = a.hypot(b);
    (amp, if amp > 0.0 { b.atan2(a) } else { 0.0 })
}

/// The series of `q(φ − delta)`: harmonic m rotated by m·delta \[rad\].
pub fn delayed(series: &FourierSeries, delta: f64) -> FourierSeries {
    let h = series.cos.len().max(series.sin.len());
    let mut out = FourierSeries {
        mean: series.mean,
        cos: vec![0.0; h],
        sin: vec![0.0; h],
    };
    for m in 0..h {
        let a = series.cos.get(m).copied().unwrap_or(0.0);
        let b = series.sin.get(m).copied().unwrap_or(0.0);
        let (s, c) = ((m + 1) as f64 * delta).sin_cos();
        out.cos[m] = a * c - b * s;
        out.sin[m] = a * s + b * c;
    }
    out
}

/// Applies new mean / amplitude / phase \[rad\] to a series (rule in the module docs).
fn reshape(
    series: &mut FourierSeries,
    mean: Option<f64>,
    amplitude: Option<f64>,
    phase: Option<f64>,
) {
    if let Some(m) = mean {
        series.mean = m;
    }
    if amplitude.is_none() && phase.is_none() {
        return;
    }
    let (a0, p0) = fundamental(series);
    let a1 = amplitude.unwrap_or(a0);
    let p1 = phase.unwrap_or(p0);
    if a0 > 1e-12 {
        let mut s = delayed(series, p1 - p0);
        let k = a1 / a0;
        s.cos
            .iter_mut()
            .chain(s.sin.iter_mut())
            .for_each(|c| *c *= k);
        *series = s;
    } else {
        if series.cos.is_empty() {
            series.cos.push(0.0);
        }
        if series.sin.is_empty() {
            series.sin.push(0.0);
        }
        series.cos[0] = a1 * p1.cos();
        series.sin[0] = a1 * p1.sin();
    }
}

// ---------------------------------------------------------------------------------------------
// Cost and resampling
// ---------------------------------------------------------------------------------------------

/// How well a wake matches the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WakeMatch {
    /// J = mean |W − W_d|² \[m²\].
    pub cost_m2: f64,
    /// RMS difference of the ring circulations where both wakes have one [m²/s].
    pub circulation_rms: Option<f64>,
}

impl WakeMatch {
    /// RMS distance √J \[m\].
    pub fn rms_m(&self) -> f64 {
        self.cost_m2.sqrt()
    }
}

/// The cost J between two wake structures on the same layout.
pub fn wake_match(w: &WakeStructure, target: &WakeStructure) -> Result<WakeMatch, DesignError> {
    if w.rows != target.rows || w.columns != target.columns || w.points.is_empty() {
        return Err(DesignError::Layout {
            rows: w.rows,
            columns: w.columns,
            target_rows: target.rows,
            target_columns: target.columns,
        });
    }
    let n = w.points.len().min(target.points.len());
    let cost = w
        .points
        .iter()
        .zip(&target.points)
        .map(|(a, b)| (a - b).norm_squared())
        .sum::<f64>()
        / n as f64;
    let (mut sum, mut count) = (0.0, 0usize);
    for (a, b) in w.gamma.iter().zip(&target.gamma) {
        if let (Some(a), Some(b)) = (a, b) {
            sum += (a - b) * (a - b);
            count += 1;
        }
    }
    Ok(WakeMatch {
        cost_m2: cost,
        circulation_rms: (count > 0).then(|| (sum / count as f64).sqrt()),
    })
}

/// Span positions of a target's columns (ordered right tip to left tip).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColumnSpacing {
    /// The program's element edges (default): `η_j = 2 s_j / L` of
    /// [`crate::geometry::edge_stations`], i.e. `−cos(jπ/(C − 1))` with the edges nearest to the
    /// wing roots moved onto them (body-gap fraction `g/L`, 0 for a centre-line mount).
    #[default]
    Cosine,
    /// `η_j = −1 + 2j/(C − 1)`.
    Uniform,
}

impl ColumnSpacing {
    /// Span fractions η ∈ [−1, 1] of `columns` columns; `gap_fraction` = g/L is the body-gap
    /// fraction the program's layout ([`ColumnSpacing::Cosine`]) was made with.
    pub fn span_fractions(self, columns: usize, gap_fraction: f64) -> Vec<f64> {
        let n = columns.max(2) - 1;
        match self {
            Self::Cosine if n >= 4 && n.is_multiple_of(2) => {
                crate::geometry::edge_stations(n, 2.0, 2.0 * gap_fraction)
            }
            Self::Cosine => (0..=n).map(|j| -(j as f64 * PI / n as f64).cos()).collect(),
            Self::Uniform => (0..=n).map(|j| -1.0 + 2.0 * j as f64 / n as f64).collect(),
        }
    }
}

/// Index and weight of `v` in the increasing sequence `knots` for linear interpolation
/// (extrapolating from the end intervals).
fn locate(knots: &[f64], v: f64) -> (usize, f64) {
    let k = knots.len();
    let mut i = knots.partition_point(|&x| x <= v).saturating_sub(1);
    i = i.min(k - 2);
    let t = (v - knots[i]) / (knots[i + 1] - knots[i]);
    (i, t)
}

/// Resamples `target` onto the program's layout with `rows` × `columns` and body-gap fraction
/// `gap_fraction` = g/L (rule in the module docs; a [`ColumnSpacing::Cosine`] target is taken to
/// come from a wing with the same gap fraction). A target already on that layout with the
/// program's columns is returned unchanged.
pub fn resample(
    target: &WakeStructure,
    spacing: ColumnSpacing,
    rows: usize,
    columns: usize,
    gap_fraction: f64,
) -> Result<WakeStructure, DesignError> {
    let (rt, ct) = (target.rows, target.columns);
    if rt < 2 || ct < 2 || target.points.len() != rt * ct || target.gamma.len() != rt * ct {
        return Err(DesignError::Target(format!(
            "a target needs at least 2 rows and 2 columns with one point each (has {rt} x {ct}, {} points)",
            target.points.len()
        )));
    }
    if rows < 1 || columns < 2 {
        return Err(DesignError::Target(format!(
            "cannot resample onto {rows} x {columns}"
        )));
    }
    if rows == rt && columns == ct && spacing == ColumnSpacing::Cosine {
        return Ok(target.clone());
    }
    let row_knots: Vec<f64> = (0..rt).map(|r| (r + 1) as f64 / rt as f64).collect();
    let col_knots = spacing.span_fractions(ct, gap_fraction);
    let ring_knots: Vec<f64> = col_knots.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let own = ColumnSpacing::Cosine.span_fractions(columns, gap_fraction);
    let mut points = Vec::with_capacity(rows * columns);
    let mut gamma = Vec::with_capacity(rows * columns);
    for r in 0..rows {
        let (i, s) = locate(&row_knots, (r + 1) as f64 / rows as f64);
        for j in 0..columns {
            let (k, t) = locate(&col_knots, own[j]);
            let p = |a: usize, b: usize| target.points[a * ct + b];
            let q = (p(i, k) * (1.0 - t) + p(i, k + 1) * t) * (1.0 - s)
                + (p(i + 1, k) * (1.0 - t) + p(i + 1, k + 1) * t) * s;
            points.push(q);
            let g = if j + 1 < columns && ring_knots.len() >= 2 {
                let (k, t) = locate(&ring_knots, 0.5 * (own[j] + own[j + 1]));
                let g = |a: usize, b: usize| target.gamma[a * ct + b];
                match (g(i, k), g(i, k + 1), g(i + 1, k), g(i + 1, k + 1)) {
                    (Some(a), Some(b), Some(c), Some(d)) => {
                        Some((a * (1.0 - t) + b * t) * (1.0 - s) + (c * (1.0 - t) + d * t) * s)
                    }
                    _ => None,
                }
            } else if j + 1 < columns && ring_knots.len() == 1 {
                match (target.gamma[i * ct], target.gamma[(i + 1) * ct]) {
                    (Some(a), Some(c)) => Some(a * (1.0 - s) + c * s),
                    _ => None,
                }
            } else {
                None
            };
            gamma.push(g);
        }
    }
    Ok(WakeStructure {
        rows,
        columns,
        points,
        gamma,
    })
}

// ---------------------------------------------------------------------------------------------
// Bat reference gait
// ---------------------------------------------------------------------------------------------

/// The bat gait used as the default design target (DESIGN.md §9), with every number's source.
///
/// Measured or published:
/// - species *Cynopterus brachyotis* flying in a wind tunnel with Trefftz-plane PIV, whose
///   wake is a closed-loop ring vortex per wing (tip vortex, a weak counter-rotating vortex near
///   the body, a small distal vortex system at the end of the upstroke): Hubel, Riskin, Swartz
///   & Breuer 2010, J. Exp. Biol. 213:3427. `mass_kg` = 0.035 (the 30–40 g of that species) and
///   `speed` = 5 m/s (the lower of the two reported speed groups);
/// - `span` = 0.38 m: the middle of the genus' 0.31–0.46 m wingspan range (DESIGN.md §9);
/// - wingbeat frequency `f = 5.54 − 3.068 log10 m − 2.857 log10 V` [Hz, kg, m/s] and stroke
///   amplitude (peak to peak) `θ = 56.92 + 5.18 V + 16.06 log10 S` [deg, m/s, m²] (±15°), from
///   23 species: Bullen & McKenzie 2002, J. Exp. Biol. 205:2615. With the numbers here:
///   f = 8.01 Hz, θ = 56.8°;
/// - Strouhal number, stroke amplitude and downstroke ratio do not change with size across
///   pteropodids (Riskin et al. 2010, J. Exp. Biol. 213:4110), which is what licenses scaling
///   the bat to the robot by St = f A / U. With the tip excursion of a fully extended wing,
///   A = b sin(θ/2) = 0.181 m, St = 0.29 (inside the 0.2–0.4 band of cruising flyers);
/// - the wing is extended in the downstroke and sharply retracted in the upstroke (Tian et al.
///   2006, AIAA 2006-2865).
///
/// Chosen here (not measured), with the reasoning:
/// - `aspect_ratio` = 6 for the wing area S = b²/AR = 0.024 m² (a typical value for small
///   fruit bats; it enters θ only through 16.06 log10 S: ±1 in AR moves θ by ≈ 1.2°);
/// - `upstroke_span_ratio` = 0.6: projected span at mid-upstroke over mid-downstroke, a
///   strongly folded upstroke; the fold angle E that produces it is solved on the robot's
///   two-segment wing;
/// - the fold follows `g(φ) = ((1 + cos φ_b)/2)²` (zero in mid-downstroke, one in
///   mid-upstroke, flat through the downstroke, sharp in the upstroke): radius
///   θ6 = θ5 − E g, sweep ψ = `sweep_amplitude_deg` · g (30°, as the robot's three-axes
///   preset) and feathering α_f = F g: no feathering through the downstroke (the extended wing
///   meets the air at the angle its flapping speed gives) and a supinated, unloaded upstroke:
///   F solved so that the area-weighted mean effective angle of attack of the wing is zero at
///   mid-upstroke (no net quasi-steady lift; the slow arm wing then lifts a little and the
///   fast hand wing pushes down, cf. Hubel et al.'s negative-lift distal vortex);
/// - humerus θ5 = B sin φ_b about the horizontal (DESIGN.md §2 phase convention in the bat's
///   own phase φ_b; downstroke φ_b ∈ (π/2, 3π/2)), B solved so that the robot-size wing at the
///   robot's f and U has the bat's St (its tip path computed with the folding);
/// - planform: the robot's span, mean chord, proximal span and mount (so both wakes have the same
///   size) with a bat-like taper: armwing `proximal_chord_ratio` · c̄ = 1.2 c̄ (broad arm wing)
///   and `distal_sweep_deg` = 15° (swept, narrower hand wing);
/// - the bat phase is locked to the robot gait: φ_b = φ − φ_h + π/2 with φ_h the phase of the
///   robot's humerus fundamental, so that both downstrokes shed the same wake rows.
///
/// At the paper case (U = 1 m/s, f = 2 Hz, b = 0.34 m, Aerobat's mount: wings of 150.9 mm arc
/// length on shoulders 38.2 mm apart) this gives B = 27.85°, E = 55.24°, F = 3.98° and a
/// peak-to-peak tip excursion of 0.1448 m (`examples/bat-reference.toml`).
/// What the model then sheds (checked in `tests/design.rs`): the cycle's peak outboard
/// circulation in the downstroke (the tip vortex); at mid-downstroke a root circulation of
/// about a quarter of the outboard one, so the inboard trailed vorticity is a weak
/// counter-rotating root vortex (the circulation is continuous across the body: the gap between
/// the wing roots is bridged by body elements);
/// negative hand-wing circulation late in the upstroke; and upstroke wake rows about 0.4 times
/// as wide as the downstroke's. The circulation lags the kinematics by ≈ 45–60° of phase at
/// this reduced frequency (k = π f c̄ / U ≈ 0.94), so the early upstroke still carries the
/// downstroke's circulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatReference {
    /// Body mass \[kg\].
    pub mass_kg: f64,
    /// Flight speed [m/s].
    pub speed: f64,
    /// Wingspan \[m\].
    pub span: f64,
    /// Aspect ratio b²/S [-].
    pub aspect_ratio: f64,
    /// Projected span at mid-upstroke / mid-downstroke [-], in (0, 1).
    pub upstroke_span_ratio: f64,
    /// Hand-wing sweep at mid-upstroke \[deg\].
    pub sweep_amplitude_deg: f64,

    /// Armwing proximal chord / mean chord [-].
    pub proximal_chord_ratio: f64,
    /// Armwing distal sweep \[deg\].
    pub distal_sweep_deg: f64,
}

impl Default for BatReference {
    fn default() -> Self {
        Self {
            mass_kg: 0.035,
            speed: 5.0,
            span: 0.38,
            aspect_ratio: 6.0,
            upstroke_span_ratio: 0.6,
            sweep_amplitude_deg: 30.0,

            proximal_chord_ratio: 1.2,
            distal_sweep_deg: 15.0,
        }
    }
}

/// Blade elements of the kinematic evaluations that solve the bat scaling: a fine set for the
/// area-weighted angle of attack and a coarse one (its edges include both tips and the root)
/// for the tip path and the projected span. Fixed, so the bat gait does not depend on the
/// design case's element count.
pub const SCALING_ELEMENTS: usize = 80;
pub const SCALING_ELEMENTS_COARSE: usize = 8;

/// The bat reference at the robot's flight condition.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaledBat {
    /// The simulation case of the bat gait (the robot's solver, wake and flight settings).
    pub params: CaseParams,
    /// Bat wingbeat frequency \[Hz\], stroke amplitude (peak to peak) \[deg\], tip excursion \[m\].
    pub bat_frequency_hz: f64,
    pub bat_stroke_amplitude_deg: f64,
    pub bat_tip_excursion_m: f64,
    /// St = f A / U of the bat, matched by the robot-size gait [-].
    pub strouhal: f64,
    /// Peak-to-peak tip excursion of the scaled gait \[m\].
    pub tip_excursion_m: f64,
    /// Humerus amplitude B, fold angle E and upstroke feathering F \[deg\] of the scaled gait.
    pub flap_amplitude_deg: f64,
    pub fold_deg: f64,
    pub feather_deg: f64,
    /// Achieved projected-span ratio mid-upstroke / mid-downstroke [-].
    pub upstroke_span_ratio: f64,
    /// Phase φ_h of the robot's humerus fundamental the bat is locked to \[deg\].
    pub phase_lock_deg: f64,
}

impl BatReference {
    /// Wing area S = b²/AR \[m²\].
    pub fn wing_area(&self) -> f64 {
        self.span * self.span / self.aspect_ratio
    }

    /// Wingbeat frequency (Bullen & McKenzie 2002) \[Hz\].
    pub fn frequency(&self) -> f64 {
        5.54 - 3.068 * self.mass_kg.log10() - 2.857 * self.speed.log10()
    }

    /// Peak-to-peak stroke amplitude (Bullen & McKenzie 2002) \[deg\].
    pub fn stroke_amplitude_deg(&self) -> f64 {
        56.92 + 5.18 * self.speed + 16.06 * self.wing_area().log10()
    }

    /// Peak-to-peak tip excursion of the extended wing, A = b sin(θ/2) \[m\].
    pub fn tip_excursion(&self) -> f64 {
        self.span * (0.5 * self.stroke_amplitude_deg().to_radians()).sin()
    }

    /// St = f A / U [-].
    pub fn strouhal(&self) -> f64 {
        self.frequency() * self.tip_excursion() / self.speed
    }

    /// The bat gait scaled to the flight condition, wing size, solver and wake settings of
    /// `robot` (see the type docs).
    pub fn scaled(&self, robot: &CaseParams) -> Result<ScaledBat, DesignError> {
        let bad = |m: String| DesignError::BatReference(m);
        if !(self.upstroke_span_ratio > 0.0 && self.upstroke_span_ratio < 1.0) {
            return Err(bad(format!(
                "upstroke_span_ratio = {}: allowed 0 < ratio < 1",
                self.upstroke_span_ratio
            )));
        }
        let phase_lock = humerus_phase(&robot.gait.left)?;
        let mut params = robot.clone();
        params.snapshot_steps.clear();
        params.wing.planform = Planform::Armwing {
            proximal_chord: self.proximal_chord_ratio * robot.wing.mean_chord,
            distal_sweep: self.distal_sweep_deg.to_radians(),
        };
        let wing = Wing::new(params.wing).map_err(|e| bad(e.to_string()))?;
        let elements =
            BladeElements::new(&wing, SCALING_ELEMENTS).map_err(|e| bad(e.to_string()))?;
        let coarse =
            BladeElements::new(&wing, SCALING_ELEMENTS_COARSE).map_err(|e| bad(e.to_string()))?;
        let frequency = robot.gait.frequency;
        let delta = phase_lock - 0.5 * PI;
        let gait_of = |flap: f64, fold: f64, feather: f64| {
            let mut g = robot.gait.clone();
            g.left = Morphing::ThreeAxes(self.shape_functions(flap, fold, feather, delta));
            g.right = g.left.clone();
            g
        };
        let kin_of = |flap: f64, fold: f64, feather: f64, elements: &BladeElements| Kinematics {
            wing,
            elements: elements.clone(),
            gait: gait_of(flap, fold, feather),
            body: robot.body,
        };
        // Time at which the bat phase is φ_b.
        let t_of = |phi_b: f64| (phi_b + delta - robot.gait.phase_offset) / (2.0 * PI * frequency);
        let span_at = |kin: &Kinematics, phi_b: f64| -> Result<f64, DesignError> {
            let ws = kin.evaluate(t_of(phi_b)).map_err(|e| bad(e.to_string()))?;
            let ys = ws
                .edge_quarter_chord
                .iter()
                .map(|p| p.y - ws.body_position.y);
            let (lo, hi) = ys.fold((f64::MAX, f64::MIN), |(a, b), y| (a.min(y), b.max(y)));
            Ok(hi - lo)
        };
        // Projected span ratio at mid-upstroke (θ5 = 0 there whatever B is).
        let ratio_of = |fold: f64, feather: f64| -> Result<f64, DesignError> {
            let kin = kin_of(0.0, fold, feather, &coarse);
            Ok(span_at(&kin, 0.0)? / span_at(&kin, PI)?)
        };
        // Peak-to-peak height of the left tip over a cycle: the extremes of 90 samples, each
        // refined by a golden-section search over the neighbouring samples.
        let excursion = |flap: f64, fold: f64, feather: f64| -> Result<f64, DesignError> {
            let kin = kin_of(flap, fold, feather, &coarse);
            let n = coarse.n;
            let z = |phi_b: f64| -> Result<f64, DesignError> {
                let ws = kin.evaluate(t_of(phi_b)).map_err(|e| bad(e.to_string()))?;
                Ok(ws.edge_quarter_chord[n].z - ws.body_position.z)
            };
            let samples = 90;
            let step = 2.0 * PI / samples as f64;
            let zs = (0..samples)
                .map(|k| z(k as f64 * step))
                .collect::<Result<Vec<_>, _>>()?;
            let arg = |sign: f64| {
                (0..samples)
                    .max_by(|&a, &b| (sign * zs[a]).total_cmp(&(sign * zs[b])))
                    .unwrap_or(0)
            };
            let refine = |k: usize, sign: f64| -> Result<f64, DesignError> {
                let g = 0.5 * (5f64.sqrt() - 1.0);
                let (mut a, mut b) = ((k as f64 - 1.0) * step, (k as f64 + 1.0) * step);
                let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
                let (mut fc, mut fd) = (sign * z(c)?, sign * z(d)?);
                while b - a > 1e-9 {
                    if fc > fd {
                        b = d;
                        d = c;
                        fd = fc;
                        c = b - g * (b - a);
                        fc = sign * z(c)?;
                    } else {
                        a = c;
                        c = d;
                        fc = fd;
                        d = a + g * (b - a);
                        fd = sign * z(d)?;
                    }
                }
                Ok(sign * fc.max(fd).max(sign * zs[k]))
            };
            Ok(refine(arg(1.0), 1.0)? - refine(arg(-1.0), -1.0)?)
        };
        // Area-weighted mean effective angle of attack, Σ c_i Δs_i atan2(V_rel·n, −V_rel·e_c) /
        // Σ c_i Δs_i, over the left wing at mid-upstroke (zero: no quasi-steady net lift).
        let upstroke_aoa = |flap: f64, fold: f64, feather: f64| -> Result<f64, DesignError> {
            let ws = kin_of(flap, fold, feather, &elements)
                .evaluate(t_of(0.0))
                .map_err(|e| bad(e.to_string()))?;
            let (mut sum, mut area) = (0.0, 0.0);
            for i in (0..elements.n).filter(|&i| elements.s[i] > 0.0) {
                let v = ws.vrel_three_quarter_chord[i];
                let a = elements.sections[i].chord * elements.ds[i];
                sum += a * v.dot(&ws.normal[i]).atan2(-v.dot(&ws.e_chord[i]));
                area += a;
            }
            Ok(sum / area)
        };
        let strouhal = self.strouhal();
        let wanted = strouhal * robot.body.speed / frequency;
        let (mut flap, mut fold, mut feather) = (0.0, 0.0, 0.0);
        // E, B and F are weakly coupled (feathering turns the swept chord, which changes the
        // projected span and the tip height a little): alternate the three one-dimensional
        // solves until they settle.
        for _ in 0..50 {
            let previous = [flap, fold, feather];
            fold = bisect(
                |e| ratio_of(e, feather).map(|r| self.upstroke_span_ratio - r),
                0.0,
                90f64.to_radians(),
            )?
            .ok_or_else(|| {
                bad(format!(
                    "no fold angle in [0, 90] deg gives an upstroke span ratio of {}",
                    self.upstroke_span_ratio
                ))
            })?;
            flap = bisect(
                |b| excursion(b, fold, feather).map(|a| a - wanted),
                0.0,
                85f64.to_radians(),
            )?
            .ok_or_else(|| {
                bad(format!(
                    "St = {strouhal:.3} needs a tip excursion of {wanted:.4} m at f = {frequency} Hz, U = {} m/s: more than the wing reaches with a humerus amplitude up to 85 deg",
                    robot.body.speed
                ))
            })?;
            feather = bisect(
                |f| upstroke_aoa(flap, fold, f),
                -80f64.to_radians(),
                80f64.to_radians(),
            )?
            .ok_or_else(|| {
                bad("no upstroke feathering in [-80, 80] deg unloads the wing".into())
            })?;
            let change = previous
                .iter()
                .zip([flap, fold, feather])
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
            if change < 1e-11 {
                break;
            }
        }
        params.gait = gait_of(flap, fold, feather);
        Ok(ScaledBat {
            params,
            bat_frequency_hz: self.frequency(),
            bat_stroke_amplitude_deg: self.stroke_amplitude_deg(),
            bat_tip_excursion_m: self.tip_excursion(),
            strouhal,
            tip_excursion_m: excursion(flap, fold, feather)?,
            flap_amplitude_deg: flap.to_degrees(),
            fold_deg: fold.to_degrees(),
            feather_deg: feather.to_degrees(),
            upstroke_span_ratio: ratio_of(fold, feather)?,
            phase_lock_deg: phase_lock.to_degrees(),
        })
    }

    /// Output functions of the bat gait with humerus amplitude `flap`, fold `fold` and
    /// upstroke feathering `feather` \[rad\], written in the bat phase and delayed by
    /// `delta` = φ_h − π/2 \[rad\].
    pub fn shape_functions(
        &self,
        flap: f64,
        fold: f64,
        feather: f64,
        delta: f64,
    ) -> ShapeFunctions {
        // g(φ) = ((1 + cos φ)/2)² = 3/8 + cos φ / 2 + cos 2φ / 8.
        let g = |amp: f64| FourierSeries {
            mean: 0.375 * amp,
            cos: vec![0.5 * amp, 0.125 * amp],
            sin: vec![0.0, 0.0],
        };
        let humerus = FourierSeries {
            mean: 0.0,
            cos: vec![0.0, 0.0],
            sin: vec![flap, 0.0],
        };
        let fold_series = g(-fold);
        let radius = FourierSeries {
            mean: fold_series.mean,
            cos: fold_series.cos.clone(),
            sin: vec![flap, 0.0],
        };
        ShapeFunctions {
            humerus: delayed(&humerus, delta),
            radius: delayed(&radius, delta),
            sweep: delayed(&g(self.sweep_amplitude_deg.to_radians()), delta),
            pitch: delayed(&g(feather), delta),
        }
    }
}

/// Phase φ_h of the humerus fundamental of a gait \[rad\] (π/2, the DESIGN.md §2 convention,
/// for a gait without one).
pub fn humerus_phase(morphing: &Morphing) -> Result<f64, DesignError> {
    let series = match morphing {
        Morphing::ThreeAxes(f) => f.humerus.clone(),
        Morphing::OneAxis { humerus, .. } => humerus.clone(),
        Morphing::Rigid { flap, .. } => flap.clone(),
        Morphing::KineticSculpture(link) => {
            let samples = (0..360)
                .map(|k| {
                    link.solve(2.0 * PI * k as f64 / 360.0, 1.0)
                        .map(|s| s.theta5)
                        .map_err(|e| DesignError::BatReference(e.to_string()))
                })
                .collect::<Result<Vec<_>, _>>()?;
            FourierSeries::fit(&samples, 1)
        }
    };
    let (amp, phase) = fundamental(&series);
    Ok(if amp > 1e-9 { phase } else { 0.5 * PI })
}

/// A root of the increasing-or-decreasing `f` on [lo, hi] by bisection (None without a sign
/// change), to an interval of 1e-13.
fn bisect(
    f: impl Fn(f64) -> Result<f64, DesignError>,
    lo: f64,
    hi: f64,
) -> Result<Option<f64>, DesignError> {
    let (mut a, mut b) = (lo, hi);
    let (fa, fb) = (f(a)?, f(b)?);
    if fa == 0.0 {
        return Ok(Some(a));
    }
    if !(fa * fb <= 0.0) {
        return Ok(None);
    }
    while b - a > 1e-13 {
        let m = 0.5 * (a + b);
        let fm = f(m)?;
        if (fm <= 0.0) == (fa <= 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    Ok(Some(0.5 * (a + b)))
}

// ---------------------------------------------------------------------------------------------
// Search
// ---------------------------------------------------------------------------------------------

/// The outcome of evaluating one design (what the evaluation closure returns).
#[derive(Debug, Clone, PartialEq)]
pub enum Evaluation {
    /// Simulated and compared with the target.
    Ok(WakeMatch),
    /// Rejected before or during the simulation as an invalid design (tip chord ≤ 0, linkage
    /// that does not close), with the reason.
    Infeasible(String),
    /// The simulation failed numerically, with the reason.
    Failed(String),
}

impl Evaluation {
    /// J \[m²\] for ranking; +∞ for infeasible and failed designs (and a non-finite J).
    pub fn cost(&self) -> f64 {
        match self {
            Self::Ok(m) if m.cost_m2.is_finite() => m.cost_m2,
            _ => f64::INFINITY,
        }
    }

    /// `"ok"`, `"infeasible"` or `"failed"`.
    pub fn status(&self) -> &'static str {
        match self {
            Self::Ok(_) => "ok",
            Self::Infeasible(_) => "infeasible",
            Self::Failed(_) => "failed",
        }
    }
}

/// One evaluated design.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Position in the search's request order (0-based), the same in a resumed search.
    pub index: usize,
    /// Design vector in interface units, len = dim.
    pub x: Vec<f64>,
    pub evaluation: Evaluation,
    /// Wall time of the evaluation \[s\] (not used by the search).
    pub wall_time_s: f64,
}

/// Receives every evaluation as it finishes (called from worker threads).
pub trait Observer: Sync {
    /// A new evaluation finished.
    fn evaluated(&self, record: &Record);
    /// A known evaluation was reused instead of evaluated.
    fn reused(&self, _record: &Record) {}
}

impl<F: Fn(&Record) + Sync> Observer for F {
    fn evaluated(&self, record: &Record) {
        self(record)
    }
}

/// Grid sweep options.
#[derive(Debug, Clone, PartialEq)]
pub struct GridOptions {
    /// Values per variable (≥ 2, both bounds included), len = dim.
    pub points: Vec<usize>,
}

/// Bounded Nelder–Mead options.
#[derive(Debug, Clone, PartialEq)]
pub struct NelderMeadOptions {
    /// Start point (interface units); default the centre of the box.
    pub start: Option<Vec<f64>>,
    /// Initial simplex edge as a fraction of each range (default 0.25).
    pub initial_step: f64,
    /// Simplex size at convergence, fraction of each range (default 1e-4).
    pub x_tolerance: f64,
    /// Cost spread of the simplex at convergence \[m²\] (default 1e-12 = (1 µm)²).
    pub cost_tolerance_m2: f64,
    /// Restarts from the best point after convergence (default 2).
    pub restarts: usize,
}

impl Default for NelderMeadOptions {
    fn default() -> Self {
        Self {
            start: None,
            initial_step: 0.25,
            x_tolerance: 1e-4,
            cost_tolerance_m2: 1e-12,
            restarts: 2,
        }
    }
}

/// CMA-ES options.
#[derive(Debug, Clone, PartialEq)]
pub struct CmaEsOptions {
    /// Initial mean (interface units); default the centre of the box.
    pub start: Option<Vec<f64>>,
    /// Initial step size σ_0 as a fraction of each range (default 0.3).
    pub initial_sigma: f64,
    /// Population λ (default 4 + ⌊3 ln n⌋).
    pub population: Option<usize>,
    /// RNG seed (default 1).
    pub seed: u64,
    /// σ · max √eig(C) at convergence, fraction of each range (default 1e-4).
    pub x_tolerance: f64,
}

impl Default for CmaEsOptions {
    fn default() -> Self {
        Self {
            start: None,
            initial_sigma: 0.3,
            population: None,
            seed: 1,
            x_tolerance: 1e-4,
        }
    }
}

/// The search algorithm.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    Grid(GridOptions),
    NelderMead(NelderMeadOptions),
    CmaEs(CmaEsOptions),
}

impl Method {
    /// `"grid"`, `"nelder-mead"` or `"cma-es"` (the case-file names).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Grid(_) => "grid",
            Self::NelderMead(_) => "nelder-mead",
            Self::CmaEs(_) => "cma-es",
        }
    }
}

/// What to search with and for how long.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchOptions {
    pub method: Method,
    /// Most distinct designs evaluated (known ones included).
    pub max_evaluations: usize,
}

/// Why a search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// Every grid point evaluated.
    GridComplete,
    /// The optimizer's convergence test passed.
    Converged,
    /// `max_evaluations` reached.
    Budget,
}

impl StopReason {
    pub fn name(self) -> &'static str {
        match self {
            Self::GridComplete => "grid complete",
            Self::Converged => "converged",
            Self::Budget => "max_evaluations reached",
        }
    }
}

/// The result of a search.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// The lowest-cost feasible evaluation (earliest on ties); None if none was feasible.
    pub best: Option<Record>,
    /// Every distinct design of this search in request order (reused ones included).
    pub records: Vec<Record>,
    /// Designs evaluated now / taken from `known`.
    pub new_evaluations: usize,
    pub reused_evaluations: usize,
    pub stop: StopReason,
    /// Optimizer iterations (NM iterations, CMA-ES generations, 1 for a grid).
    pub iterations: usize,
}

/// Design-space, option, layout and target errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    #[error("design.variables: {0}")]
    Space(String),
    #[error("design.{field}: {message}")]
    Option { field: String, message: String },
    #[error(
        "wake layouts differ: {rows} x {columns} simulated, {target_rows} x {target_columns} target (resample the target first)"
    )]
    Layout {
        rows: usize,
        columns: usize,
        target_rows: usize,
        target_columns: usize,
    },
    #[error("design target: {0}")]
    Target(String),
    #[error("bat reference: {0}")]
    BatReference(String),
}

fn option_error(field: &str, message: String) -> DesignError {
    DesignError::Option {
        field: field.into(),
        message,
    }
}

/// Runs the search. `evaluate` maps a design vector (interface units) to its [`Evaluation`];
/// `known` are evaluations from an earlier run (matched by the exact design vector, never
/// repeated); `observer` sees every new evaluation as it finishes.
pub fn search(
    space: &DesignSpace,
    options: &SearchOptions,
    evaluate: &(dyn Fn(&[f64]) -> Evaluation + Sync),
    known: &[Record],
    observer: &dyn Observer,
) -> Result<SearchResult, DesignError> {
    check_options(space, options)?;
    let mut ev = Evaluator {
        space,
        evaluate,
        observer,
        known: known.iter().map(|r| (key(&r.x), r)).collect(),
        done: HashMap::new(),
        records: Vec::new(),
        max: options.max_evaluations,
        new: 0,
        reused: 0,
    };
    let (stop, iterations) = match &options.method {
        Method::Grid(g) => grid(&mut ev, g),
        Method::NelderMead(o) => nelder_mead(&mut ev, o),
        Method::CmaEs(o) => cma_es(&mut ev, o),
    };
    let best = ev
        .records
        .iter()
        .filter(|r| r.evaluation.cost().is_finite())
        .min_by(|a, b| {
            a.evaluation
                .cost()
                .total_cmp(&b.evaluation.cost())
                .then(a.index.cmp(&b.index))
        })
        .cloned();
    Ok(SearchResult {
        best,
        new_evaluations: ev.new,
        reused_evaluations: ev.reused,
        records: ev.records,
        stop,
        iterations,
    })
}

/// Checks the options against the space (the CLI validates the same earlier, with its keys).
pub fn check_options(space: &DesignSpace, options: &SearchOptions) -> Result<(), DesignError> {
    if options.max_evaluations == 0 {
        return Err(option_error("max_evaluations", "must be at least 1".into()));
    }
    let check_start = |start: &Option<Vec<f64>>| -> Result<(), DesignError> {
        if let Some(s) = start
            && !space.contains(s)
        {
            return Err(option_error(
                "start",
                format!("{s:?} must have one value per variable inside the bounds"),
            ));
        }
        Ok(())
    };
    let check_fraction = |field: &str, v: f64, hi: f64| -> Result<(), DesignError> {
        if v.is_finite() && v > 0.0 && v <= hi {
            Ok(())
        } else {
            Err(option_error(
                field,
                format!("{v}: allowed 0 < {field} <= {hi}"),
            ))
        }
    };
    match &options.method {
        Method::Grid(g) => {
            if g.points.len() != space.dim() || g.points.iter().any(|&p| p < 2) {
                return Err(option_error(
                    "grid_points",
                    format!(
                        "{:?}: allowed one count >= 2 per variable ({} variables)",
                        g.points,
                        space.dim()
                    ),
                ));
            }
            let total = g
                .points
                .iter()
                .try_fold(1usize, |a, &p| a.checked_mul(p))
                .unwrap_or(usize::MAX);
            if total > options.max_evaluations {
                return Err(option_error(
                    "grid_points",
                    format!(
                        "{:?} = {total} points: more than max_evaluations = {}",
                        g.points, options.max_evaluations
                    ),
                ));
            }
        }
        Method::NelderMead(o) => {
            check_start(&o.start)?;
            check_fraction("initial_step", o.initial_step, 1.0)?;
            check_fraction("x_tolerance", o.x_tolerance, 1.0)?;
            if !(o.cost_tolerance_m2.is_finite() && o.cost_tolerance_m2 >= 0.0) {
                return Err(option_error(
                    "cost_tolerance_m2",
                    format!("{}: allowed a finite value >= 0", o.cost_tolerance_m2),
                ));
            }
        }
        Method::CmaEs(o) => {
            check_start(&o.start)?;
            check_fraction("initial_step", o.initial_sigma, 1.0)?;
            check_fraction("x_tolerance", o.x_tolerance, 1.0)?;
            if let Some(p) = o.population
                && p < 2
            {
                return Err(option_error(
                    "population",
                    format!("{p}: allowed population >= 2"),
                ));
            }
        }
    }
    Ok(())
}

fn key(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// The memo, budget and parallel batches shared by all methods.
struct Evaluator<'a> {
    space: &'a DesignSpace,
    evaluate: &'a (dyn Fn(&[f64]) -> Evaluation + Sync),
    observer: &'a dyn Observer,
    known: HashMap<Vec<u64>, &'a Record>,
    /// Key → position in `records`.
    done: HashMap<Vec<u64>, usize>,
    records: Vec<Record>,
    max: usize,
    new: usize,
    reused: usize,
}

impl Evaluator<'_> {
    /// Costs of unit-cube points `units` (+∞ for infeasible), None where the budget ran out.
    fn batch(&mut self, units: &[Vec<f64>]) -> Vec<Option<f64>> {
        let xs: Vec<Vec<f64>> = units.iter().map(|u| self.space.from_unit(u)).collect();
        let keys: Vec<Vec<u64>> = xs.iter().map(|x| key(x)).collect();
        // Distinct new points in batch order, within the budget.
        let mut slots: Vec<usize> = Vec::new();
        let mut pending: HashSet<&[u64]> = HashSet::new();
        for (k, kk) in keys.iter().enumerate() {
            if self.done.contains_key(kk) || pending.contains(kk.as_slice()) {
                continue;
            }
            if self.records.len() + slots.len() < self.max {
                pending.insert(kk);
                slots.push(k);
            }
        }
        let first = self.records.len();
        let (evaluate, observer) = (self.evaluate, self.observer);
        let mut fresh: Vec<(usize, usize)> = Vec::new(); // (slot number, batch position)
        let mut out_records: Vec<Option<Record>> = vec![None; slots.len()];
        for (n, &k) in slots.iter().enumerate() {
            if let Some(r) = self.known.get(&keys[k]) {
                let rec = Record {
                    index: first + n,
                    x: xs[k].clone(),
                    evaluation: r.evaluation.clone(),
                    wall_time_s: r.wall_time_s,
                };
                observer.reused(&rec);
                out_records[n] = Some(rec);
                self.reused += 1;
            } else {
                fresh.push((n, k));
            }
        }
        let evaluated: Vec<(usize, Record)> = fresh
            .par_iter()
            .map(|&(n, k)| {
                let started = Instant::now();
                let evaluation = evaluate(&xs[k]);
                let rec = Record {
                    index: first + n,
                    x: xs[k].clone(),
                    evaluation,
                    wall_time_s: started.elapsed().as_secs_f64(),
                };
                observer.evaluated(&rec);
                (n, rec)
            })
            .collect();
        self.new += evaluated.len();
        for (n, rec) in evaluated {
            out_records[n] = Some(rec);
        }
        for (n, rec) in out_records.into_iter().enumerate() {
            if let Some(rec) = rec {
                self.done.insert(keys[slots[n]].clone(), self.records.len());
                self.records.push(rec);
            }
        }
        keys.iter()
            .map(|k| self.done.get(k).map(|&i| self.records[i].evaluation.cost()))
            .collect()
    }

    fn exhausted(&self) -> bool {
        self.records.len() >= self.max
    }
}

fn grid(ev: &mut Evaluator, g: &GridOptions) -> (StopReason, usize) {
    let total: usize = g.points.iter().product();
    let units: Vec<Vec<f64>> = (0..total)
        .map(|mut flat| {
            g.points
                .iter()
                .map(|&p| {
                    let k = flat % p;
                    flat /= p;
                    k as f64 / (p - 1) as f64
                })
                .collect()
        })
        .collect();
    let costs = ev.batch(&units);
    let stop = if costs.iter().all(Option::is_some) {
        StopReason::GridComplete
    } else {
        StopReason::Budget
    };
    (stop, 1)
}

fn clamp_unit(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x.clamp(0.0, 1.0)).collect()
}

fn nelder_mead(ev: &mut Evaluator, o: &NelderMeadOptions) -> (StopReason, usize) {
    let n = ev.space.dim();
    let nf = n as f64;
    // Gao & Han's coefficients reduce to the classical ones at n = 2; they degenerate at n = 1
    // (δ = 0), where the classical ones are used.
    let (alpha, beta, gamma, delta) = if n >= 2 {
        (1.0, 1.0 + 2.0 / nf, 0.75 - 0.5 / nf, 1.0 - 1.0 / nf)
    } else {
        (1.0, 2.0, 0.5, 0.5)
    };
    let mut start = match &o.start {
        Some(s) => ev.space.to_unit(s),
        None => vec![0.5; n],
    };
    let mut step = o.initial_step;
    let mut iterations = 0;
    let mut previous_best = f64::INFINITY;
    for restart in 0..=o.restarts {
        // Initial simplex, stepping inwards where a step would leave the box.
        let mut simplex: Vec<Vec<f64>> = vec![start.clone()];
        for i in 0..n {
            let mut v = start.clone();
            v[i] = if v[i] + step <= 1.0 {
                v[i] + step
            } else {
                v[i] - step
            };
            simplex.push(clamp_unit(&v));
        }
        let costs = ev.batch(&simplex);
        let Some(mut f) = costs.into_iter().collect::<Option<Vec<f64>>>() else {
            return (StopReason::Budget, iterations);
        };
        loop {
            // Order: best first; ties keep the older vertex first (stable sort).
            let mut order: Vec<usize> = (0..=n).collect();
            order.sort_by(|&a, &b| f[a].total_cmp(&f[b]));
            simplex = order.iter().map(|&i| simplex[i].clone()).collect();
            f = order.iter().map(|&i| f[i]).collect();
            let diameter = simplex[1..]
                .iter()
                .flat_map(|v| v.iter().zip(&simplex[0]).map(|(a, b)| (a - b).abs()))
                .fold(0.0, f64::max);
            let spread = f[n] - f[0];
            if diameter <= o.x_tolerance && spread <= o.cost_tolerance_m2 {
                break;
            }
            if ev.exhausted() {
                return (StopReason::Budget, iterations);
            }
            iterations += 1;
            let mut centroid = vec![0.0; n];
            for v in &simplex[..n] {
                for (c, x) in centroid.iter_mut().zip(v) {
                    *c += x / nf;
                }
            }
            let dir: Vec<f64> = centroid
                .iter()
                .zip(&simplex[n])
                .map(|(c, w)| c - w)
                .collect();
            let along = |t: f64| -> Vec<f64> {
                clamp_unit(
                    &centroid
                        .iter()
                        .zip(&dir)
                        .map(|(c, d)| c + t * d)
                        .collect::<Vec<_>>(),
                )
            };
            let xr = along(alpha);
            let xe = along(alpha * beta);
            let res = ev.batch(&[xr.clone(), xe.clone()]);
            let Some(fr) = res[0] else {
                return (StopReason::Budget, iterations);
            };
            let fe = res[1].unwrap_or(f64::INFINITY);
            if fr < f[0] {
                if fe < fr {
                    simplex[n] = xe;
                    f[n] = fe;
                } else {
                    simplex[n] = xr;
                    f[n] = fr;
                }
                continue;
            }
            if fr < f[n - 1] {
                simplex[n] = xr;
                f[n] = fr;
                continue;
            }
            let (xc, outside) = if fr < f[n] {
                (along(alpha * gamma), true)
            } else {
                (along(-gamma), false)
            };
            let Some(fc) = ev.batch(std::slice::from_ref(&xc))[0] else {
                return (StopReason::Budget, iterations);
            };
            if (outside && fc <= fr) || (!outside && fc < f[n]) {
                simplex[n] = xc;
                f[n] = fc;
                continue;
            }
            // Shrink towards the best vertex.
            let shrunk: Vec<Vec<f64>> = simplex[1..]
                .iter()
                .map(|v| {
                    clamp_unit(
                        &v.iter()
                            .zip(&simplex[0])
                            .map(|(x, b)| b + delta * (x - b))
                            .collect::<Vec<_>>(),
                    )
                })
                .collect();
            let res = ev.batch(&shrunk);
            for (k, (v, c)) in shrunk.into_iter().zip(res).enumerate() {
                let Some(c) = c else {
                    return (StopReason::Budget, iterations);
                };
                simplex[k + 1] = v;
                f[k + 1] = c;
            }
        }
        // Converged: restart from the best vertex while restarts still improve.
        let best = f[0];
        if restart > 0 && !(best < previous_best - o.cost_tolerance_m2) {
            break;
        }
        previous_best = previous_best.min(best);
        start = simplex[0].clone();
        step = (0.5 * step).max(10.0 * o.x_tolerance);
    }
    (StopReason::Converged, iterations)
}

/// Standard normal deviates by Box–Muller from a SplitMix64 stream.
struct Gaussian {
    rng: SplitMix64,
    spare: Option<f64>,
}

impl Gaussian {
    fn next(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - self.rng.next_f64(); // (0, 1]
        let u2 = self.rng.next_f64();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

fn cma_es(ev: &mut Evaluator, o: &CmaEsOptions) -> (StopReason, usize) {
    let n = ev.space.dim();
    let nf = n as f64;
    let lambda = o
        .population
        .unwrap_or(4 + (3.0 * nf.ln()).floor() as usize)
        .max(2);
    let mu = lambda / 2;
    let raw: Vec<f64> = (1..=mu)
        .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
        .collect();
    let wsum: f64 = raw.iter().sum();
    let w: Vec<f64> = raw.iter().map(|x| x / wsum).collect();
    let mueff = 1.0 / w.iter().map(|x| x * x).sum::<f64>();
    let cs = (mueff + 2.0) / (nf + mueff + 5.0);
    let ds = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
    let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
    let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
    let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
    let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));

    let mut mean = DVector::from_vec(match &o.start {
        Some(s) => ev.space.to_unit(s),
        None => vec![0.5; n],
    });
    let mut sigma = o.initial_sigma;
    let mut c = DMatrix::<f64>::identity(n, n);
    let mut ps = DVector::<f64>::zeros(n);
    let mut pc = DVector::<f64>::zeros(n);
    let mut gauss = Gaussian {
        rng: SplitMix64::new(o.seed),
        spare: None,
    };
    let mut generation = 0usize;
    loop {
        // C = B D² Bᵀ.
        let eig = SymmetricEigen::new(c.clone());
        let d: DVector<f64> = eig.eigenvalues.map(|v| v.max(1e-300).sqrt());
        let b = eig.eigenvectors.clone();
        let max_d = d.iter().fold(0.0_f64, |a, &v| a.max(v));
        if sigma * max_d < o.x_tolerance {
            return (StopReason::Converged, generation);
        }
        if ev.exhausted() {
            return (StopReason::Budget, generation);
        }
        generation += 1;
        let mut ys: Vec<DVector<f64>> = Vec::with_capacity(lambda);
        let mut xs: Vec<Vec<f64>> = Vec::with_capacity(lambda);
        for _ in 0..lambda {
            let mut tries = 0;
            let x = loop {
                let z = DVector::from_fn(n, |_, _| gauss.next());
                let y = &b * z.component_mul(&d);
                let x = &mean + sigma * &y;
                tries += 1;
                if x.iter().all(|v| (0.0..=1.0).contains(v)) || tries >= 10 {
                    break x;
                }
            };
            let x = clamp_unit(x.as_slice());
            ys.push((DVector::from_vec(x.clone()) - &mean) / sigma);
            xs.push(x);
        }
        let costs = ev.batch(&xs);
        let evaluated = costs.iter().filter(|c| c.is_some()).count();
        if evaluated < lambda {
            return (StopReason::Budget, generation);
        }
        let f: Vec<f64> = costs
            .into_iter()
            .map(|c| c.unwrap_or(f64::INFINITY))
            .collect();
        let mut order: Vec<usize> = (0..lambda).collect();
        order.sort_by(|&a, &b| f[a].total_cmp(&f[b]));
        let mut yw = DVector::<f64>::zeros(n);
        for (i, &k) in order.iter().take(mu).enumerate() {
            yw += w[i] * &ys[k];
        }
        mean += sigma * &yw;
        // C^{-1/2} y_w = B D⁻¹ Bᵀ y_w.
        let inv_sqrt_c_yw = &b * (b.transpose() * &yw).component_div(&d);
        ps = (1.0 - cs) * &ps + (cs * (2.0 - cs) * mueff).sqrt() * inv_sqrt_c_yw;
        let ps_norm = ps.norm();
        let hs = ps_norm / (1.0 - (1.0 - cs).powi(2 * generation as i32)).sqrt()
            < (1.4 + 2.0 / (nf + 1.0)) * chi_n;
        let hs_f = if hs { 1.0 } else { 0.0 };
        pc = (1.0 - cc) * &pc + hs_f * (cc * (2.0 - cc) * mueff).sqrt() * &yw;
        let mut rank_mu = DMatrix::<f64>::zeros(n, n);
        for (i, &k) in order.iter().take(mu).enumerate() {
            rank_mu += w[i] * &ys[k] * ys[k].transpose();
        }
        c = (1.0 - c1 - cmu + (1.0 - hs_f) * c1 * cc * (2.0 - cc)) * &c
            + c1 * &pc * pc.transpose()
            + cmu * rank_mu;
        c = 0.5 * (&c + c.transpose());
        sigma *= ((cs / ds) * (ps_norm / chi_n - 1.0)).exp();
        if !sigma.is_finite() || sigma <= 0.0 {
            return (StopReason::Converged, generation);
        }
    }
}
