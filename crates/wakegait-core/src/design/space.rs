//! Design variables and the design space (DESIGN.md §9): what a design vector d means and how
//! it is applied to a case.

use super::*;

// ---------------------------------------------------------------------------------------------
// Design variables and the design space
// ---------------------------------------------------------------------------------------------

/// A shape variable of DESIGN.md §4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ShapeVariable {
    /// Humerus angle θ5 of the proximal segment (the flap of a rigid wing).
    Humerus,
    /// Radius angle θ6 of the distal segment.
    Radius,
    /// Distal sweep ψ.
    Sweep,
    /// Feathering α_f about the spanwise axis (the pitch of a rigid wing).
    Pitch,
}

impl ShapeVariable {
    /// Every shape variable, in canonical order.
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
    /// Every coefficient, in canonical order.
    pub const ALL: [Coefficient; 3] = [Self::Mean, Self::Amplitude, Self::Phase];

    /// The name in `[design.variables]` keys (`<shape>_<name>_deg`).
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
        /// The shape variable.
        variable: ShapeVariable,
        /// The coefficient of its output function.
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
    /// The design variable.
    pub variable: DesignVariable,
    /// Lower bound, in the variable's interface unit ([`DesignVariable::unit`]).
    pub lower: f64,
    /// Upper bound, in the variable's interface unit.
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

    /// The variables with their bounds, in canonical order.
    pub fn bounds(&self) -> &[Bounds] {
        &self.bounds
    }

    /// Number of design variables k (the length of a design vector).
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

    /// The case with design `x` applied, or why `x` is infeasible ([`ApplyError`]).
    pub fn apply(&self, base: &CaseParams, x: &[f64]) -> Result<CaseParams, ApplyError> {
        if x.len() != self.dim() {
            return Err(ApplyError::Length {
                values: x.len(),
                dim: self.dim(),
            });
        }
        if let Some((b, &value)) = self.bounds.iter().zip(x).find(|(_, v)| !v.is_finite()) {
            return Err(ApplyError::NotFinite {
                variable: b.variable,
                value,
            });
        }
        let mut p = base.clone();
        let mut shape: HashMap<ShapeVariable, [Option<f64>; 3]> = HashMap::new();
        let mut linkage_scale = None;
        for (b, &v) in self.bounds.iter().zip(x) {
            match b.variable {
                DesignVariable::ProximalChord => match &mut p.wing.planform {
                    Planform::Armwing { proximal_chord, .. } => *proximal_chord = v,
                    _ => return Err(ApplyError::NeedsArmwing(b.variable)),
                },
                DesignVariable::DistalSweep => match &mut p.wing.planform {
                    Planform::Armwing { distal_sweep, .. } => *distal_sweep = v.to_radians(),
                    _ => return Err(ApplyError::NeedsArmwing(b.variable)),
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
                let series =
                    series_mut(morphing, variable).ok_or(ApplyError::NoFourierSeries(variable))?;
                reshape(series, mean, amplitude, phase);
            }
            if let Some(scale) = linkage_scale {
                match morphing {
                    Morphing::KineticSculpture(link) => {
                        // The scale is relative to the published lengths, as `gait.linkage_scale`.
                        let scaled = LinkageParams::default().scaled(scale);
                        scaled
                            .check_closes(360)
                            .map_err(|source| ApplyError::LinkageOpen { scale, source })?;
                        *link = scaled;
                    }
                    _ => return Err(ApplyError::NeedsKineticSculpture),
                }
            }
        }
        let wing = Wing::new(p.wing)?;
        BladeElements::new(&wing, p.solver.elements)?;
        Ok(p)
    }
}

/// Why a design vector cannot be applied to a case: the design is infeasible
/// ([`DesignSpace::apply`]; the objective logs the message as the `infeasible` reason).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApplyError {
    /// A design vector of the wrong length.
    #[error("design vector has {values} values, the design space {dim}")]
    Length {
        /// Values given.
        values: usize,
        /// Variables of the design space.
        dim: usize,
    },
    /// A NaN or infinite design value.
    #[error("{} = {value} is not finite", variable.name())]
    NotFinite {
        /// The variable.
        variable: DesignVariable,
        /// The value given, in the variable's interface unit.
        value: f64,
    },
    /// `proximal_chord` or `distal_sweep_deg` on a wing that is not an armwing.
    #[error("{} needs an armwing planform", .0.name())]
    NeedsArmwing(DesignVariable),
    /// A shape variable the gait does not drive by a Fourier series.
    #[error("gait has no Fourier output function for {}", .0.name())]
    NoFourierSeries(ShapeVariable),
    /// `linkage_scale` on a gait without the linkage.
    #[error("linkage_scale needs the kinetic-sculpture gait")]
    NeedsKineticSculpture,
    /// A linkage scale whose linkage does not close over the cycle.
    #[error("linkage_scale = {scale}: {source}")]
    LinkageOpen {
        /// The scale [-].
        scale: f64,
        /// Where the linkage opens.
        source: NumericalError,
    },
    /// The resulting wing or its blade elements are out of range (e.g. a tip chord ≤ 0): the
    /// parameter's case-file key, the value and the allowed range.
    #[error(transparent)]
    Param(#[from] ParamError),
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
