//! The primer ω (DESIGN.md §8): the slowly varying gait parameters a governor sets once per
//! cycle (frequency f, amplitude scale κ of the oscillating Fourier part, distal-sweep offset
//! Δψ), applied to a base gait by [`Primer::apply`].

use crate::ParamError;
use crate::kinematics::{GaitParams, Morphing};

/// The primer ω (DESIGN.md §8): slowly varying gait parameters, held constant within a cycle.
///
/// - `frequency` f \[Hz\]: replaces the gait's frequency (phase continuous at the change);
/// - `amplitude_scale` κ: multiplies the oscillating part (all harmonics, not the mean) of
///   every Fourier shape variable (humerus, radius, sweep, feathering); must be 1 for the
///   `kinetic-sculpture` linkage (its stroke is set by the links);
/// - `sweep_offset` Δψ \[rad\]: added to the mean distal sweep (three-axes morphing only): it
///   moves the hand wing's lift aft or forward, the pitch-moment control of the primer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Primer {
    /// Gait frequency f \[Hz\].
    pub frequency: f64,
    /// Scale κ of the oscillating part of every Fourier shape variable \[-\].
    pub amplitude_scale: f64,
    /// Offset Δψ of the mean distal sweep \[rad\].
    pub sweep_offset: f64,
}

/// Number of primer components.
pub const PRIMER_LEN: usize = 3;

/// Names of the primer components, in [`Primer::to_array`] order (CSV headers).
pub const PRIMER_NAMES: [&str; PRIMER_LEN] =
    ["frequency_hz", "amplitude_scale", "sweep_offset_deg"];

impl Primer {
    /// The components (f \[Hz\], κ \[-\], Δψ \[rad\]), in [`PRIMER_NAMES`] order.
    pub fn to_array(&self) -> [f64; PRIMER_LEN] {
        [self.frequency, self.amplitude_scale, self.sweep_offset]
    }
    /// The primer of components `a` in [`Primer::to_array`] order and units.
    pub fn from_array(a: [f64; PRIMER_LEN]) -> Self {
        Self {
            frequency: a[0],
            amplitude_scale: a[1],
            sweep_offset: a[2],
        }
    }

    /// The gait `base` with this primer applied; the phase offset is left to the caller.
    pub fn apply(&self, base: &GaitParams) -> Result<GaitParams, ParamError> {
        ParamError::check_positive("primer.frequency", self.frequency)?;
        let k = self.amplitude_scale;
        ParamError::check_range("primer.amplitude_scale", k, 0.0, 10.0)?;
        let scale = |f: &crate::kinematics::FourierSeries| crate::kinematics::FourierSeries {
            mean: f.mean,
            cos: f.cos.iter().map(|c| c * k).collect(),
            sin: f.sin.iter().map(|c| c * k).collect(),
        };
        let morph = |m: &Morphing| -> Result<Morphing, ParamError> {
            Ok(match m {
                Morphing::Rigid { flap, pitch } => {
                    self.no_sweep()?;
                    Morphing::Rigid {
                        flap: scale(flap),
                        pitch: scale(pitch),
                    }
                }
                Morphing::OneAxis { humerus, radius } => {
                    self.no_sweep()?;
                    Morphing::OneAxis {
                        humerus: scale(humerus),
                        radius: scale(radius),
                    }
                }
                Morphing::ThreeAxes(f) => {
                    let mut sweep = scale(&f.sweep);
                    sweep.mean += self.sweep_offset;
                    Morphing::ThreeAxes(crate::kinematics::ShapeFunctions {
                        humerus: scale(&f.humerus),
                        radius: scale(&f.radius),
                        sweep,
                        pitch: scale(&f.pitch),
                    })
                }
                Morphing::KineticSculpture(l) => {
                    self.no_sweep()?;
                    if k != 1.0 {
                        return Err(ParamError::new(
                            "primer.amplitude_scale",
                            k,
                            "1 with the kinetic-sculpture linkage".into(),
                        ));
                    }
                    Morphing::KineticSculpture(*l)
                }
            })
        };
        Ok(GaitParams {
            frequency: self.frequency,
            phase_offset: base.phase_offset,
            left: morph(&base.left)?,
            right: morph(&base.right)?,
        })
    }

    fn no_sweep(&self) -> Result<(), ParamError> {
        if self.sweep_offset != 0.0 {
            return Err(ParamError::new(
                "primer.sweep_offset_deg",
                self.sweep_offset.to_degrees(),
                "0 unless gait.morphing = \"three-axes\"".into(),
            ));
        }
        Ok(())
    }
}
