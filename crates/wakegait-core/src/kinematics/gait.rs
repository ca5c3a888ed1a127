//! The gait (DESIGN.md §4): the shape variables as truncated Fourier series of the gait phase
//! φ = 2π f t + φ0, the morphing presets (one-axis, three-axes, kinetic sculpture, rigid) and
//! the gait parameters (frequency, phase offset, per-wing morphing).
//!
//! Conventions and the pose these angles drive: see [`crate::kinematics`].

use std::f64::consts::PI;

use crate::NumericalError;
use crate::linkage::LinkageParams;

/// A truncated Fourier series of the gait phase, `q(φ) = mean + Σ_m (cos_m cos mφ + sin_m sin mφ)` \[rad\].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FourierSeries {
    /// Mean (constant term) \[rad\].
    pub mean: f64,
    /// Cosine coefficients for m = 1.. \[rad\].
    pub cos: Vec<f64>,
    /// Sine coefficients for m = 1.. \[rad\].
    pub sin: Vec<f64>,
}

impl FourierSeries {
    /// The constant `mean` \[rad\], no harmonics.
    pub fn constant(mean: f64) -> Self {
        Self {
            mean,
            cos: vec![],
            sin: vec![],
        }
    }
    /// `amplitude · sin φ`.
    pub fn sine(amplitude: f64) -> Self {
        Self {
            mean: 0.0,
            cos: vec![],
            sin: vec![amplitude],
        }
    }
    /// Value and derivative with respect to φ, `(q, dq/dφ)`.
    pub fn eval(&self, phase: f64) -> (f64, f64) {
        let mut q = self.mean;
        let mut dq = 0.0;
        let harmonics = self.cos.len().max(self.sin.len());
        for m in 1..=harmonics {
            let (s, c) = (m as f64 * phase).sin_cos();
            let a = self.cos.get(m - 1).copied().unwrap_or(0.0);
            let b = self.sin.get(m - 1).copied().unwrap_or(0.0);
            q += a * c + b * s;
            dq += m as f64 * (b * c - a * s);
        }
        (q, dq)
    }
    /// Least-squares fit of `harmonics` harmonics to `samples` equally spaced values over one cycle.
    pub fn fit(samples: &[f64], harmonics: usize) -> Self {
        let n = samples.len() as f64;
        let mean = samples.iter().sum::<f64>() / n;
        let mut cos = Vec::with_capacity(harmonics);
        let mut sin = Vec::with_capacity(harmonics);
        for m in 1..=harmonics {
            let (mut a, mut b) = (0.0, 0.0);
            for (k, v) in samples.iter().enumerate() {
                let phi = 2.0 * PI * k as f64 / n;
                a += v * (m as f64 * phi).cos();
                b += v * (m as f64 * phi).sin();
            }
            cos.push(2.0 * a / n);
            sin.push(2.0 * b / n);
        }
        Self { mean, cos, sin }
    }
}

/// Shape variables of one wing \[rad\] and their rates [rad/s].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShapeState {
    /// Humerus angle θ5 \[rad\].
    pub humerus: f64,
    /// Radius angle θ6 \[rad\].
    pub radius: f64,
    /// Distal sweep ψ \[rad\].
    pub sweep: f64,
    /// Feathering α_f \[rad\].
    pub pitch: f64,
    /// dθ5/dt \[rad/s\].
    pub humerus_rate: f64,
    /// dθ6/dt \[rad/s\].
    pub radius_rate: f64,
    /// dψ/dt \[rad/s\].
    pub sweep_rate: f64,
    /// dα_f/dt \[rad/s\].
    pub pitch_rate: f64,
}

/// Fourier output functions of the four shape variables \[rad\].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ShapeFunctions {
    /// Humerus angle θ5(φ) \[rad\].
    pub humerus: FourierSeries,
    /// Radius angle θ6(φ) \[rad\].
    pub radius: FourierSeries,
    /// Distal sweep ψ(φ) \[rad\].
    pub sweep: FourierSeries,
    /// Feathering α_f(φ) \[rad\].
    pub pitch: FourierSeries,
}

/// How the shape variables of one wing are driven (DESIGN.md §4 presets).
#[derive(Debug, Clone, PartialEq)]
pub enum Morphing {
    /// No folding: the radius follows the humerus (the flap angle), no sweep; feathering allowed.
    Rigid {
        /// Flap angle θ5 = θ6(φ) \[rad\].
        flap: FourierSeries,
        /// Feathering α_f(φ) \[rad\].
        pitch: FourierSeries,
    },
    /// Humerus and radius from Fourier series; no sweep, no feathering.
    OneAxis {
        /// Humerus angle θ5(φ) \[rad\].
        humerus: FourierSeries,
        /// Radius angle θ6(φ) \[rad\].
        radius: FourierSeries,
    },
    /// All four shape variables from Fourier series.
    ThreeAxes(ShapeFunctions),
    /// Humerus and radius from the Kinetic Sculpture linkage with crank angle = gait phase.
    KineticSculpture(LinkageParams),
}

impl Morphing {
    /// Shape variables at gait phase `phase` \[rad\] advancing at `phase_rate` = 2πf [rad/s].
    pub fn shape(&self, phase: f64, phase_rate: f64) -> Result<ShapeState, NumericalError> {
        let ev = |f: &FourierSeries| {
            let (q, dq) = f.eval(phase);
            (q, dq * phase_rate)
        };
        Ok(match self {
            Morphing::Rigid { flap, pitch } => {
                let (b, db) = ev(flap);
                let (p, dp) = ev(pitch);
                ShapeState {
                    humerus: b,
                    radius: b,
                    pitch: p,
                    humerus_rate: db,
                    radius_rate: db,
                    pitch_rate: dp,
                    ..Default::default()
                }
            }
            Morphing::OneAxis { humerus, radius } => {
                let (h, dh) = ev(humerus);
                let (r, dr) = ev(radius);
                ShapeState {
                    humerus: h,
                    radius: r,
                    humerus_rate: dh,
                    radius_rate: dr,
                    ..Default::default()
                }
            }
            Morphing::ThreeAxes(f) => {
                let (h, dh) = ev(&f.humerus);
                let (r, dr) = ev(&f.radius);
                let (s, ds) = ev(&f.sweep);
                let (p, dp) = ev(&f.pitch);
                ShapeState {
                    humerus: h,
                    radius: r,
                    sweep: s,
                    pitch: p,
                    humerus_rate: dh,
                    radius_rate: dr,
                    sweep_rate: ds,
                    pitch_rate: dp,
                }
            }
            Morphing::KineticSculpture(link) => {
                let s = link.solve(phase, phase_rate)?;
                ShapeState {
                    humerus: s.theta5,
                    radius: s.theta6,
                    humerus_rate: s.rate5,
                    radius_rate: s.rate6,
                    ..Default::default()
                }
            }
        })
    }
}

/// Default output functions, in radians, fitted to the Kinetic Sculpture linkage.
///
/// Source: a 3-harmonic least-squares Fourier fit of θ5(φ) and θ6(φ) of [`LinkageParams::default`]
/// over one crank revolution (360 samples; `tests/validation_kinematics.rs` recomputes the fit
/// and checks these numbers). Crank angle = gait phase.
pub mod presets {
    use super::{FourierSeries, ShapeFunctions};

    /// Humerus θ5 \[deg\]: mean, cos_1..3, sin_1..3.
    pub const HUMERUS_DEG: (f64, [f64; 3], [f64; 3]) = (
        -23.106_8,
        [-39.512_9, -0.619_8, 0.103_5],
        [-36.326_7, -3.543_3, -2.849_2],
    );
    /// Radius θ6 \[deg\]: mean, cos_1..3, sin_1..3.
    pub const RADIUS_DEG: (f64, [f64; 3], [f64; 3]) = (
        -60.521_1,
        [36.140_5, 5.153_6, 1.769_6],
        [-45.853_0, -4.716_3, 3.396_8],
    );
    /// Phase φ_0 of the humerus fundamental, θ5 ≈ mean + A cos(φ − φ_0) \[deg\].
    pub const HUMERUS_PHASE_DEG: f64 = -137.405_7;
    /// Three-axes feathering amplitude \[deg\]: α_f = −A_p sin(φ − φ_0), leading edge down in the
    /// downstroke (θ̇5 < 0) and up in the upstroke. 20° is a moderate value that keeps the
    /// effective angle of attack of the fast-moving distal wing closer to the linear range
    /// (the tip's plunge speed is ≈ 2 U in the paper case); chosen, not measured.
    pub const PITCH_AMPLITUDE_DEG: f64 = 20.0;
    /// Three-axes distal sweep amplitude \[deg\]: ψ = (A_s/2)(1 − sin(φ − φ_0)), zero at
    /// mid-downstroke (extended wing) and A_s at mid-upstroke (hand wing swept back), after
    /// the observation that bats extend the wing in the downstroke and sharply retract it in the
    /// upstroke (Tian et al. 2006, DESIGN.md §9). Chosen, not measured.
    pub const SWEEP_AMPLITUDE_DEG: f64 = 30.0;

    fn series(c: (f64, [f64; 3], [f64; 3])) -> FourierSeries {
        FourierSeries {
            mean: c.0.to_radians(),
            cos: c.1.iter().map(|v| v.to_radians()).collect(),
            sin: c.2.iter().map(|v| v.to_radians()).collect(),
        }
    }
    /// Humerus θ5(φ) of [`HUMERUS_DEG`] \[rad\].
    pub fn humerus() -> FourierSeries {
        series(HUMERUS_DEG)
    }
    /// Radius θ6(φ) of [`RADIUS_DEG`] \[rad\].
    pub fn radius() -> FourierSeries {
        series(RADIUS_DEG)
    }
    /// `offset − amplitude sin(φ − φ_0)` as a Fourier series \[rad\].
    fn lagged_sine(offset_deg: f64, amplitude_deg: f64) -> FourierSeries {
        let p0 = HUMERUS_PHASE_DEG.to_radians();
        let a = amplitude_deg.to_radians();
        // −a sin(φ − φ0) = −a cos φ0 sin φ + a sin φ0 cos φ
        FourierSeries {
            mean: offset_deg.to_radians(),
            cos: vec![a * p0.sin()],
            sin: vec![-a * p0.cos()],
        }
    }
    /// Three-axes feathering α_f(φ) of [`PITCH_AMPLITUDE_DEG`] \[rad\].
    pub fn pitch() -> FourierSeries {
        lagged_sine(0.0, PITCH_AMPLITUDE_DEG)
    }
    /// Three-axes distal sweep ψ(φ) of [`SWEEP_AMPLITUDE_DEG`] \[rad\].
    pub fn sweep() -> FourierSeries {
        lagged_sine(0.5 * SWEEP_AMPLITUDE_DEG, 0.5 * SWEEP_AMPLITUDE_DEG)
    }
    /// The default three-axes output functions: all four of the above.
    pub fn three_axes() -> ShapeFunctions {
        ShapeFunctions {
            humerus: humerus(),
            radius: radius(),
            sweep: sweep(),
            pitch: pitch(),
        }
    }
}

/// Flapping frequency of the paper case f = 2 Hz (DESIGN.md §1), the default of a case file.
pub const DEFAULT_FREQUENCY: f64 = 2.0;

/// The gait: frequency, phase offset and each wing's morphing.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitParams {
    /// Flapping frequency f \[Hz\] (> 0).
    pub frequency: f64,
    /// Gait phase at t = 0, φ_0 \[rad\].
    pub phase_offset: f64,
    /// Morphing of the left wing (body y > 0).
    pub left: Morphing,
    /// Morphing of the right wing (body y < 0).
    pub right: Morphing,
}

impl GaitParams {
    /// A symmetric gait (both wings driven the same way).
    pub fn symmetric(frequency: f64, phase_offset: f64, morphing: Morphing) -> Self {
        Self {
            frequency,
            phase_offset,
            left: morphing.clone(),
            right: morphing,
        }
    }
    /// Gait period 1/f \[s\].
    pub fn period(&self) -> f64 {
        1.0 / self.frequency
    }
    /// Gait phase φ(t) \[rad\].
    pub fn phase(&self, t: f64) -> f64 {
        2.0 * PI * self.frequency * t + self.phase_offset
    }
}
