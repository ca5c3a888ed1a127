//! Velocity and vorticity fields on points and regular 3-D grids, and their iso-surfaces
//! (DESIGN.md §7).
//!
//! # Pipeline
//!
//! lattice (wing + wake segments, [`crate::simulation::Snapshot::lattice`], with each segment's
//! own grown core) → [`Grid`] ([`grid`]) → velocity ([`velocity_on_grid`], this module) and
//! vorticity ([`vorticity_field`], by the [`VorticityMethod`] of [`FieldParams`]: Gaussian
//! filaments in [`vorticity`], or the curl of the velocity by the finite differences of
//! [`differences`]) → ω_x iso-surfaces ([`isosurface`], marching cubes). [`FieldParams`] is the
//! one place that holds the field choices: the velocity core, the vorticity method, its cut-off
//! in core radii and its floor; its `Default` is the one source of those numbers.
//!
//! | module | concept |
//! |---|---|
//! | [`grid`] | [`Grid`], [`GridResolution`]: VTK ImageData lattices (x fastest) |
//! | this module | [`FieldParams`], [`VorticityMethod`]; velocity on points and grids |
//! | [`vorticity`] | Gaussian-smoothed filament vorticity (closed form, binned) |
//! | [`differences`] | curl and divergence on grids (second-order differences) |
//! | [`erf`](mod@erf) | Cody's erf/erfc (Math. Comp. 23, 1969) |
//! | [`isosurface`] | marching cubes, [`TriMesh`] and its checks (area, volume, topology) |
//!
//! # Velocity
//!
//! u(x) = Σ_s u_s(x), the regularized Biot–Savart sum over straight segments of
//! [`crate::biot_savart`] (DESIGN.md §6), evaluated in parallel over fixed chunks of points. The
//! `*_with` variants take the evaluator as a closure, so a fast summation (treecode) can replace
//! the direct sum without touching the grid code.
//!
//! # Vorticity
//!
//! Two methods ([`VorticityMethod`]); a figure must say which one it shows.
//!
//! 1. **Gaussian-smoothed filaments** (local, cheap): each segment is a vortex filament
//!    convolved with a 3-D Gaussian of radius σ, in closed form with erf ([`vorticity`] has the
//!    equation and its properties). σ = r_c makes it the vorticity of the Lamb–Oseen core the
//!    velocity uses, away from segment ends; each segment uses its own (grown) core radius.
//!    Truncated at `cutoff_sigmas`·σ (error ≤ e^{−c²} of the peak, 1.1e−7 at c = 4) and where a
//!    segment's contribution drops below `floor` [1/s].
//! 2. **Curl of the velocity** ([`curl_on_grid`]): second-order central differences inside,
//!    second-order one-sided differences on the grid faces. Truncation error O(h²·∂³u).
//!
//! # Determinism
//!
//! Every parallel loop splits work at boundaries that do not depend on the thread count
//! (fixed point chunks, grid planes), and each output value is summed in a fixed order (segment
//! index), so results are bitwise identical for any number of threads.
//!
//! Units: positions \[m\], circulation [m²/s], velocity [m/s], vorticity [1/s], σ \[m\].
//
// Layout: `field.rs` is the module root (not `field/mod.rs`) so that edits to the velocity
// functions below merge across the split.

use crate::biot_savart::{CoreModel, Points, Segments, SumOptions, induced_velocity_with};
use crate::error::ParamError;
use rayon::prelude::*;

pub mod differences;
pub mod erf;
pub mod grid;
pub mod isosurface;
mod mc_tables;
mod vec3;
pub mod vorticity;
mod vorticity_lanes;

pub use differences::{curl_on_grid, divergence_on_grid};
pub use erf::{erf, erfc};
pub use grid::{CELLS_PER_CORE, Grid, GridResolution, MAX_GRID_POINTS};
pub use isosurface::{CORNERS, EDGE_CORNERS, EdgeStats, TriMesh, marching_cubes};
pub use vorticity::{segment_vorticity, vorticity_at, vorticity_on_grid, vorticity_on_grid_above};

/// Default Gaussian cutoff of the filament vorticity in units of σ: truncation ≤ e^{−16} ≈
/// 1.1e−7 of the peak core vorticity per segment.
pub const DEFAULT_CUTOFF_SIGMAS: f64 = 4.0;

/// Default σ \[m\] of the filament vorticity ([`VorticityMethod::default`]) and the σ given to
/// the singular kernel's vorticity ([`FieldParams::for_core`]): the radius of the default
/// velocity core [`CoreModel::default`] (1 cm, about 0.07 c̄ of the paper case, DESIGN.md §6;
/// a unit test keeps the two equal).
pub const DEFAULT_CORE_RADIUS: f64 = 0.01;

/// Default floor of the filament vorticity [1/s]: a segment's contribution below it is dropped
/// ([`vorticity_on_grid_above`]). 10⁻³ of the weakest vortex the figures show (the
/// ω_x = ±100 1/s iso-surfaces, DESIGN.md §7), and what bounds the cost of wide, weak grown
/// cores (a core grown to 10 σ0 peaks 100× lower and reaches only where it exceeds the floor).
pub const DEFAULT_VORTICITY_FLOOR: f64 = 0.1;

/// Points evaluated per parallel task by the velocity functions.
const VELOCITY_CHUNK: usize = 256;

// ---------------------------------------------------------------------------------------------
// Parameters
// ---------------------------------------------------------------------------------------------

/// How vorticity is computed on a grid (DESIGN.md §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VorticityMethod {
    /// Closed-form Gaussian-smoothed filaments, binned ([`vorticity_on_grid_above`]). `sigma` =
    /// σ \[m\] of segments without their own core radius (use σ = r_c to match a Lamb–Oseen
    /// core), `cutoff_sigmas` = cutoff distance / σ, `floor` [1/s] = contributions dropped below.
    GaussianFilament {
        /// Gaussian smoothing radius σ \[m\] (segments with their own
        /// [`Segments::core_radius`] use theirs).
        sigma: f64,
        /// Cutoff distance in units of σ (dimensionless).
        cutoff_sigmas: f64,
        /// Each segment's contribution below this is dropped [1/s] (≥ 0; 0 keeps the whole
        /// field within the cutoff).
        floor: f64,
    },
    /// Central-difference curl of the regularized velocity on the grid ([`curl_on_grid`]).
    /// Costs one full Biot–Savart evaluation per grid point.
    CurlOfVelocity,
}

impl Default for VorticityMethod {
    /// `GaussianFilament { sigma: DEFAULT_CORE_RADIUS, cutoff_sigmas: DEFAULT_CUTOFF_SIGMAS,
    /// floor: DEFAULT_VORTICITY_FLOOR }`.
    fn default() -> Self {
        Self::GaussianFilament {
            sigma: DEFAULT_CORE_RADIUS,
            cutoff_sigmas: DEFAULT_CUTOFF_SIGMAS,
            floor: DEFAULT_VORTICITY_FLOOR,
        }
    }
}

impl VorticityMethod {
    /// Gaussian filaments consistent with a velocity core model, unfloored: σ = r_c, the
    /// default cutoff, floor 0 (the closed form everywhere within the cutoff; exact for a
    /// Lamb–Oseen core far from segment ends, an approximation for Vatistas and Scully). `None` for the
    /// singular kernel, whose vorticity is concentrated on the lines. The figures use
    /// [`FieldParams::for_core`] (with the default floor) instead.
    pub fn gaussian_for_core(core: CoreModel) -> Option<Self> {
        match core {
            CoreModel::None => None,
            CoreModel::LambOseen { radius }
            | CoreModel::Vatistas { radius }
            | CoreModel::Scully { radius } => Some(Self::GaussianFilament {
                sigma: radius,
                cutoff_sigmas: DEFAULT_CUTOFF_SIGMAS,
                floor: 0.0,
            }),
        }
    }

    /// σ \[m\] of the Gaussian filaments (`None` for the curl).
    pub fn sigma(&self) -> Option<f64> {
        match *self {
            Self::GaussianFilament { sigma, .. } => Some(sigma),
            Self::CurlOfVelocity => None,
        }
    }

    /// The floor [1/s] of the Gaussian filaments (0 for the curl, which drops nothing).
    pub fn floor(&self) -> f64 {
        match *self {
            Self::GaussianFilament { floor, .. } => floor,
            Self::CurlOfVelocity => 0.0,
        }
    }
}

/// Parameters of the field computations: the one place that holds the velocity core, the
/// vorticity method, its cutoff and its floor (DESIGN.md §7). `Default`: the defaults of
/// [`CoreModel`] and [`VorticityMethod`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FieldParams {
    /// Core model of the velocity kernel. Default [`CoreModel::default`] (Lamb–Oseen,
    /// r_c = 1 cm, DESIGN.md §6).
    pub core: CoreModel,
    /// Vorticity method. Default Gaussian filaments with σ = r_c, a 4σ cutoff and a 0.1 1/s
    /// floor ([`VorticityMethod::default`]).
    pub vorticity: VorticityMethod,
}

impl FieldParams {
    /// The defaults for a wake's velocity core: `core` for the velocity, Gaussian filaments
    /// with σ = its radius ([`DEFAULT_CORE_RADIUS`] for the singular kernel) and the default
    /// cutoff and floor. What [`crate::simulation::Snapshot::lattice`] returns and the figures,
    /// VTK grids and half-stroke volumes use.
    pub fn for_core(core: CoreModel) -> Self {
        let defaults = Self::default();
        let vorticity = match defaults.vorticity {
            VorticityMethod::GaussianFilament {
                sigma,
                cutoff_sigmas,
                floor,
            } => VorticityMethod::GaussianFilament {
                sigma: match core {
                    CoreModel::None => sigma,
                    CoreModel::LambOseen { radius }
                    | CoreModel::Vatistas { radius }
                    | CoreModel::Scully { radius } => radius,
                },
                cutoff_sigmas,
                floor,
            },
            VorticityMethod::CurlOfVelocity => VorticityMethod::CurlOfVelocity,
        };
        Self { core, vorticity }
    }

    /// Ok if the core radius, σ and the cutoff are finite and > 0 and the floor finite and ≥ 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        match self.core {
            CoreModel::None => {}
            CoreModel::LambOseen { radius }
            | CoreModel::Vatistas { radius }
            | CoreModel::Scully { radius } => {
                ParamError::check_positive("field.core.radius", radius)?
            }
        }
        if let VorticityMethod::GaussianFilament {
            sigma,
            cutoff_sigmas,
            floor,
        } = self.vorticity
        {
            ParamError::check_positive("field.vorticity.sigma", sigma)?;
            ParamError::check_positive("field.vorticity.cutoff_sigmas", cutoff_sigmas)?;
            if !(floor >= 0.0 && floor.is_finite()) {
                return Err(ParamError::new(
                    "field.vorticity.floor",
                    floor,
                    ">= 0 and finite".into(),
                ));
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Velocity
// ---------------------------------------------------------------------------------------------

/// Evaluates `eval(chunk_points, chunk_out)` over fixed chunks of `points` in parallel and
/// returns the velocity at every point [m/s]. `eval` must overwrite `chunk_out` (one entry per
/// chunk point) and must not depend on which other points share the chunk.
pub fn velocity_at_with<F>(points: &Points, eval: F) -> Vec<[f64; 3]>
where
    F: Fn(&Points, &mut [[f64; 3]]) + Sync,
{
    let n = points.len();
    assert!(points.y.len() == n && points.z.len() == n);
    let mut out = vec![[0.0; 3]; n];
    out.par_chunks_mut(VELOCITY_CHUNK)
        .enumerate()
        .for_each(|(c, o)| {
            let r = c * VELOCITY_CHUNK..c * VELOCITY_CHUNK + o.len();
            let mut chunk = Points::default();
            chunk.x.extend_from_slice(&points.x[r.clone()]);
            chunk.y.extend_from_slice(&points.y[r.clone()]);
            chunk.z.extend_from_slice(&points.z[r]);
            eval(&chunk, o);
        });
    out
}

/// As [`velocity_at_with`], at every grid point (index order).
pub fn velocity_on_grid_with<F>(grid: &Grid, eval: F) -> Vec<[f64; 3]>
where
    F: Fn(&Points, &mut [[f64; 3]]) + Sync,
{
    let mut out = vec![[0.0; 3]; grid.len()];
    out.par_chunks_mut(VELOCITY_CHUNK)
        .enumerate()
        .for_each(|(c, o)| {
            let mut chunk = Points::default();
            for idx in c * VELOCITY_CHUNK..c * VELOCITY_CHUNK + o.len() {
                let [i, j, k] = grid.ijk(idx);
                chunk.push(grid.point(i, j, k));
            }
            eval(&chunk, o);
        });
    out
}

/// Regularized Biot–Savart velocity of all segments at every point [m/s] (direct sum).
pub fn velocity_at(segments: &Segments, points: &Points, core: CoreModel) -> Vec<[f64; 3]> {
    let opts = SumOptions::direct_f64(core);
    velocity_at_with(points, |p, o| induced_velocity_with(segments, p, &opts, o))
}

/// Regularized Biot–Savart velocity of all segments at every grid point [m/s] (direct sum).
pub fn velocity_on_grid(segments: &Segments, grid: &Grid, core: CoreModel) -> Vec<[f64; 3]> {
    let opts = SumOptions::direct_f64(core);
    velocity_on_grid_with(grid, |p, o| induced_velocity_with(segments, p, &opts, o))
}

// ---------------------------------------------------------------------------------------------
// Which cores a grid must resolve
// ---------------------------------------------------------------------------------------------

/// The Gaussian core radius σ \[m\] that an iso-surface at |ω| = `level` [1/s] draws, for
/// choosing its grid ([`GridResolution::Resolving`]): the |Γ|ℓ-weighted `quantile` (0..=1) of
/// the core radii of the segments whose own peak vorticity |Γ|/(πσ²) (the centre of a
/// Gaussian filament, [`vorticity`]) reaches `level` (segments without their own radius have
/// `sigma_default`). Weighting by |Γ|ℓ (a segment's integral of |ω|) counts cores by how much
/// of the surface they make, not by how many segments they are cut into. `None` if no segment
/// reaches the level or `quantile` is outside 0..=1.
pub fn drawn_core_radius(
    segments: &Segments,
    sigma_default: f64,
    level: f64,
    quantile: f64,
) -> Option<f64> {
    if !(0.0..=1.0).contains(&quantile) {
        return None;
    }
    let mut cores: Vec<(f64, f64)> = (0..segments.len())
        .filter_map(|i| {
            let sigma = segments.core_radius_or(i, sigma_default);
            let g = segments.gamma[i].abs();
            let (a, b) = (segments.a(i), segments.b(i));
            let len = (0..3).map(|d| (a[d] - b[d]).powi(2)).sum::<f64>().sqrt();
            (g / (std::f64::consts::PI * sigma * sigma) >= level && len > 0.0)
                .then_some((sigma, g * len))
        })
        .collect();
    cores.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = cores.iter().map(|c| c.1).sum();
    let mut acc = 0.0;
    for &(sigma, w) in &cores {
        acc += w;
        if acc >= quantile * total {
            return Some(sigma);
        }
    }
    cores.last().map(|c| c.0)
}

// ---------------------------------------------------------------------------------------------
// Vorticity by method
// ---------------------------------------------------------------------------------------------

/// Vorticity on a grid by the method of `params` [1/s]. `CurlOfVelocity` evaluates the
/// regularized velocity with `params.core` at every grid point first.
pub fn vorticity_field(
    segments: &Segments,
    grid: &Grid,
    params: &FieldParams,
) -> Result<Vec<[f64; 3]>, ParamError> {
    params.validate()?;
    match params.vorticity {
        VorticityMethod::GaussianFilament {
            sigma,
            cutoff_sigmas,
            floor,
        } => vorticity_on_grid_above(segments, grid, sigma, cutoff_sigmas, floor),
        VorticityMethod::CurlOfVelocity => {
            grid.validate()?;
            Ok(curl_on_grid(
                &velocity_on_grid(segments, grid, params.core),
                grid,
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawn_core_radius_weighs_cores_by_circulation_and_length() {
        let mut s = Segments::default();
        // A strong thin core (σ = 2 mm, 1 m long), a strong wide one (σ = 8 mm, 3 m long) and a
        // weak one that never reaches 100 1/s (Γ/(πσ²) = 32 1/s).
        s.push([0.0; 3], [1.0, 0.0, 0.0], 0.1);
        s.core_radius.push(0.002);
        s.push([0.0; 3], [3.0, 0.0, 0.0], 0.1);
        s.core_radius.push(0.008);
        s.push([0.0; 3], [10.0, 0.0, 0.0], 0.01);
        s.core_radius.push(0.01);
        assert_eq!(drawn_core_radius(&s, 0.01, 100.0, 0.0), Some(0.002));
        assert_eq!(drawn_core_radius(&s, 0.01, 100.0, 0.25), Some(0.002));
        assert_eq!(drawn_core_radius(&s, 0.01, 100.0, 0.5), Some(0.008));
        assert_eq!(drawn_core_radius(&s, 0.01, 1e6, 0.5), None);
        assert_eq!(drawn_core_radius(&s, 0.01, 100.0, 1.5), None);
    }

    #[test]
    fn default_sigma_is_the_default_core_radius() {
        assert_eq!(CoreModel::default().radius(), Some(DEFAULT_CORE_RADIUS));
        let d = FieldParams::default();
        assert_eq!(d, FieldParams::for_core(CoreModel::default()));
        assert_eq!(d.vorticity.sigma(), Some(DEFAULT_CORE_RADIUS));
    }
}
