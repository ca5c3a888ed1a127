//! Velocity and vorticity fields on points and regular 3-D grids (DESIGN.md §7).
//!
//! # Grid
//!
//! A [`Grid`] is a VTK ImageData lattice: point (i, j, k) sits at
//! `origin + (i·hx, j·hy, k·hz)` and has the linear index `i + nx·(j + ny·k)` (x fastest).
//! Every per-point array in this module and in [`crate::isosurface`] uses that order.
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
//! 1. **Gaussian-smoothed filaments** (local, cheap). Each segment A→B of circulation Γ, unit
//!    tangent t, length ℓ is a vortex filament convolved with the normalized 3-D Gaussian
//!    G_σ(r) = exp(−r²/σ²)/(π^{3/2} σ³). With ξ = (x − A)·t the axial coordinate of x from A and
//!    ρ its distance from the segment's line, the convolution has the closed form
//!
//!    ω(x) = Γ t · exp(−ρ²/σ²)/(πσ²) · ½[erf((ℓ − ξ)/σ) + erf(ξ/σ)].
//!
//!    Properties: the flux of ω through any plane cutting the middle of a long segment is Γ; an
//!    infinite line gives ω = Γ/(πσ²)·exp(−ρ²/σ²), which is exactly the vorticity of the
//!    Lamb–Oseen vortex u_θ = Γ/(2πρ)·(1 − exp(−ρ²/r_c²)). So **σ = r_c** makes this field the
//!    vorticity of the Lamb–Oseen-regularized velocity of [`CoreModel::LambOseen`] along the
//!    middle of long filaments. Near segment ends the two differ: the regularized finite segment's
//!    velocity is not the Biot–Savart integral of a smoothed vorticity, and an open segment's
//!    velocity has curl Γ/(4π)·∇(1/|x−B| − 1/|x−A|) outside the core; the difference decays like
//!    (r_c/d)² with the distance d to the nearest segment end (tested in
//!    `tests/validation_field.rs`). ∇·ω = Γ[G_σ(x−A) − G_σ(x−B)] per segment, which cancels for
//!    closed loops, so the field of a closed lattice is exactly divergence-free.
//!
//!    [`vorticity_on_grid`] ignores a segment beyond `cutoff_sigmas·σ` (distance to the segment,
//!    not its line). The dropped part is at most |Γ|/(πσ²)·exp(−c²) per segment, c the cutoff in
//!    σ (1.1e−7 of the peak core vorticity at the default c = 4). Segments are binned by the grid
//!    planes their cutoff capsule crosses, and each plane gathers only the rows and x-intervals
//!    inside each capsule, so the cost is linear in the grid size plus the segment count.
//!    [`vorticity_at`] is the unbinned reference (every segment at every point).
//!
//! 2. **Curl of the velocity** ([`curl_on_grid`]): second-order central differences inside,
//!    second-order one-sided differences on the grid faces (first order on an axis with two
//!    points, zero on an axis with one). Truncation error O(h²·∂³u).
//!
//! # erf
//!
//! [`erf`] and [`erfc`] use W. J. Cody's rational Chebyshev approximations (Cody, "Rational
//! Chebyshev approximations for the error function", Math. Comp. 23 (1969) 631–637; coefficients of
//! the Netlib SPECFUN routine CALERF). Tested against `libm` to 4e−16 absolute (erf) and 4e−15
//! relative (erfc) in `tests/validation_field.rs`.
//!
//! # Determinism
//!
//! Every parallel loop splits work at boundaries that do not depend on the thread count
//! (fixed point chunks, grid planes), and each output value is summed in a fixed order (segment
//! index), so results are bitwise identical for any number of threads.
//!
//! Units: positions \[m\], circulation [m²/s], velocity [m/s], vorticity [1/s], σ \[m\].

use crate::biot_savart::{CoreModel, Points, Segments, SumOptions, induced_velocity_with};
use crate::error::ParamError;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Largest number of points a grid constructor accepts (a guard against a typo in a spacing
/// turning into an allocation failure; 2³¹ points already need 51 GB for a velocity field).
pub const MAX_GRID_POINTS: usize = 1 << 31;

/// Default Gaussian cutoff of [`vorticity_on_grid`] in units of σ: truncation ≤ e^{−16} ≈ 1.1e−7
/// of the peak core vorticity per segment.
pub const DEFAULT_CUTOFF_SIGMAS: f64 = 4.0;

/// Default core radius r_c = σ \[m\]: about 0.07 c̄, 1 cm in the paper case (DESIGN.md §6).
pub const DEFAULT_CORE_RADIUS: f64 = 0.01;

/// Points evaluated per parallel task by the velocity functions.
const VELOCITY_CHUNK: usize = 256;

// ---------------------------------------------------------------------------------------------
// Grid
// ---------------------------------------------------------------------------------------------

/// A regular 3-D lattice of points (VTK ImageData layout, x fastest).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Position of point (0, 0, 0) \[m\].
    pub origin: [f64; 3],
    /// Distance between neighbouring points along x, y, z \[m\]; each finite and > 0.
    pub spacing: [f64; 3],
    /// Number of points along x, y, z; point index = i + nx·(j + ny·k).
    pub dims: [usize; 3],
}

/// How [`Grid::around`] chooses the resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GridResolution {
    /// The same spacing on every axis \[m\], > 0.
    Spacing(f64),
    /// The finest cubic spacing whose grid has at most this many points (≥ 2^d, d the number
    /// of axes with positive extent).
    MaxPoints(usize),
}

impl Grid {
    /// A grid with the given origin \[m\], spacing \[m\] and point counts, validated.
    pub fn new(origin: [f64; 3], spacing: [f64; 3], dims: [usize; 3]) -> Result<Self, ParamError> {
        let g = Self {
            origin,
            spacing,
            dims,
        };
        g.validate()?;
        Ok(g)
    }

    /// Ok if the origin is finite, every spacing finite and > 0, every count ≥ 1 and the total
    /// within [`MAX_GRID_POINTS`].
    pub fn validate(&self) -> Result<(), ParamError> {
        for a in 0..3 {
            if !self.origin[a].is_finite() {
                return Err(ParamError::new(
                    "grid.origin",
                    self.origin[a],
                    "finite".into(),
                ));
            }
            ParamError::check_positive("grid.spacing", self.spacing[a])?;
            if self.dims[a] == 0 {
                return Err(ParamError::new("grid.dims", 0.0, ">= 1".into()));
            }
        }
        let total = self.dims.iter().map(|&d| d as f64).product::<f64>();
        if total > MAX_GRID_POINTS as f64 {
            return Err(ParamError::new(
                "grid points",
                total,
                format!("<= {MAX_GRID_POINTS}"),
            ));
        }
        Ok(())
    }

    /// The grid covering the box [min − margin, max + margin] (per axis), centred on it, with
    /// cubic cells. The covered box is at least as large as requested (the point count is
    /// rounded up along each axis, or the spacing up for [`GridResolution::MaxPoints`]).
    pub fn around(
        min: [f64; 3],
        max: [f64; 3],
        margin: f64,
        resolution: GridResolution,
    ) -> Result<Self, ParamError> {
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(ParamError::new(
                "grid.margin",
                margin,
                "a finite value >= 0".into(),
            ));
        }
        let mut len = [0.0; 3];
        let mut centre = [0.0; 3];
        for a in 0..3 {
            if !(min[a].is_finite() && max[a].is_finite() && min[a] <= max[a]) {
                return Err(ParamError::new(
                    "grid box",
                    max[a] - min[a],
                    "finite bounds with min <= max".into(),
                ));
            }
            len[a] = max[a] - min[a] + 2.0 * margin;
            centre[a] = 0.5 * (min[a] + max[a]);
        }
        let count = |h: f64| -> [f64; 3] { len.map(|l| (l / h).ceil() + 1.0) };
        let h = match resolution {
            GridResolution::Spacing(h) => {
                ParamError::check_positive("grid.spacing", h)?;
                h
            }
            GridResolution::MaxPoints(n) => {
                let positive: Vec<f64> = len.iter().copied().filter(|&l| l > 0.0).collect();
                if positive.is_empty() {
                    return Err(ParamError::new(
                        "grid.margin",
                        margin,
                        "> 0 when the box is a single point".into(),
                    ));
                }
                let need = 1usize << positive.len();
                if n < need {
                    return Err(ParamError::new(
                        "grid.max_points",
                        n as f64,
                        format!(">= {need}"),
                    ));
                }
                let d = positive.len() as f64;
                let mut h = (positive.iter().product::<f64>() / n as f64).powf(1.0 / d);
                // The rounding up in `count` makes the first guess too fine; coarsen until it
                // fits. Each axis count tends to 2 as h grows, so this terminates.
                while count(h).iter().product::<f64>() > n as f64 {
                    h *= 1.0 + 1e-3;
                }
                h
            }
        };
        let c = count(h);
        let total = c.iter().product::<f64>();
        if !(total <= MAX_GRID_POINTS as f64) {
            return Err(ParamError::new(
                "grid points",
                total,
                format!("<= {MAX_GRID_POINTS}"),
            ));
        }
        let dims = c.map(|n| n as usize);
        let origin = [0, 1, 2].map(|a| centre[a] - 0.5 * (dims[a] - 1) as f64 * h);
        Self::new(origin, [h; 3], dims)
    }

    /// [`Grid::around`] the bounding box of `points`.
    pub fn around_points(
        points: &Points,
        margin: f64,
        resolution: GridResolution,
    ) -> Result<Self, ParamError> {
        assert!(points.y.len() == points.x.len() && points.z.len() == points.x.len());
        let (min, max) = bounding_box(
            points
                .x
                .iter()
                .zip(&points.y)
                .zip(&points.z)
                .map(|((&x, &y), &z)| [x, y, z]),
        )?;
        Self::around(min, max, margin, resolution)
    }

    /// [`Grid::around`] the bounding box of the segments' end points.
    pub fn around_segments(
        segments: &Segments,
        margin: f64,
        resolution: GridResolution,
    ) -> Result<Self, ParamError> {
        let n = segments.len();
        let s = segments;
        assert!(
            [&s.ax, &s.ay, &s.az, &s.bx, &s.by, &s.bz]
                .iter()
                .all(|v| v.len() == n)
        );
        let ends = (0..n).flat_map(|i| [[s.ax[i], s.ay[i], s.az[i]], [s.bx[i], s.by[i], s.bz[i]]]);
        let (min, max) = bounding_box(ends)?;
        Self::around(min, max, margin, resolution)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// True if the grid has no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Linear index of point (i, j, k).
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// (i, j, k) of a linear index.
    #[inline]
    pub fn ijk(&self, index: usize) -> [usize; 3] {
        let (nx, ny) = (self.dims[0], self.dims[1]);
        [index % nx, (index / nx) % ny, index / (nx * ny)]
    }

    /// Position of point (i, j, k) \[m\].
    #[inline]
    pub fn point(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        [
            self.origin[0] + i as f64 * self.spacing[0],
            self.origin[1] + j as f64 * self.spacing[1],
            self.origin[2] + k as f64 * self.spacing[2],
        ]
    }

    /// Position of the last point (nx−1, ny−1, nz−1) \[m\] (the origin for an empty grid).
    pub fn max_corner(&self) -> [f64; 3] {
        let d = self.dims.map(|n| n.saturating_sub(1));
        self.point(d[0], d[1], d[2])
    }

    /// All points, in index order.
    pub fn points(&self) -> Points {
        let n = self.len();
        let mut p = Points::default();
        p.x.reserve(n);
        p.y.reserve(n);
        p.z.reserve(n);
        for k in 0..self.dims[2] {
            for j in 0..self.dims[1] {
                for i in 0..self.dims[0] {
                    p.push(self.point(i, j, k));
                }
            }
        }
        p
    }
}

fn bounding_box(
    mut pts: impl Iterator<Item = [f64; 3]>,
) -> Result<([f64; 3], [f64; 3]), ParamError> {
    let first = pts
        .next()
        .ok_or_else(|| ParamError::new("grid box points", 0.0, ">= 1 point".into()))?;
    let (mut min, mut max) = (first, first);
    for p in std::iter::once(first).chain(pts) {
        for a in 0..3 {
            if !p[a].is_finite() {
                return Err(ParamError::new(
                    "grid box point coordinate",
                    p[a],
                    "finite".into(),
                ));
            }
            min[a] = min[a].min(p[a]);
            max[a] = max[a].max(p[a]);
        }
    }
    Ok((min, max))
}

// ---------------------------------------------------------------------------------------------
// Parameters
// ---------------------------------------------------------------------------------------------

/// How vorticity is computed on a grid (DESIGN.md §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VorticityMethod {
    /// Closed-form Gaussian-smoothed filaments, binned ([`vorticity_on_grid`]). `sigma` = σ \[m\]
    /// (use σ = r_c to match a Lamb–Oseen core), `cutoff_sigmas` = cutoff distance / σ.
    GaussianFilament {
        /// Gaussian smoothing radius σ \[m\].
        sigma: f64,
        /// Cutoff distance in units of σ (dimensionless).
        cutoff_sigmas: f64,
    },
    /// Central-difference curl of the regularized velocity on the grid ([`curl_on_grid`]).
    /// Costs one full Biot–Savart evaluation per grid point.
    CurlOfVelocity,
}

impl Default for VorticityMethod {
    /// `GaussianFilament { sigma: DEFAULT_CORE_RADIUS, cutoff_sigmas: DEFAULT_CUTOFF_SIGMAS }`.
    fn default() -> Self {
        Self::GaussianFilament {
            sigma: DEFAULT_CORE_RADIUS,
            cutoff_sigmas: DEFAULT_CUTOFF_SIGMAS,
        }
    }
}

impl VorticityMethod {
    /// Gaussian filaments consistent with a velocity core model: σ = r_c (exact for a
    /// Lamb–Oseen core far from segment ends, an approximation for Vatistas). `None` for the
    /// singular kernel, whose vorticity is concentrated on the lines.
    pub fn gaussian_for_core(core: CoreModel) -> Option<Self> {
        match core {
            CoreModel::None => None,
            CoreModel::LambOseen { radius } | CoreModel::Vatistas { radius } => {
                Some(Self::GaussianFilament {
                    sigma: radius,
                    cutoff_sigmas: DEFAULT_CUTOFF_SIGMAS,
                })
            }
        }
    }
}

/// Parameters of the field computations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldParams {
    /// Core model of the velocity kernel. Default Lamb–Oseen, r_c = [`DEFAULT_CORE_RADIUS`]
    /// (DESIGN.md §6).
    pub core: CoreModel,
    /// Vorticity method. Default Gaussian filaments with σ = r_c and a 4σ cutoff.
    pub vorticity: VorticityMethod,
}

impl Default for FieldParams {
    fn default() -> Self {
        Self {
            core: CoreModel::LambOseen {
                radius: DEFAULT_CORE_RADIUS,
            },
            vorticity: VorticityMethod::default(),
        }
    }
}

impl FieldParams {
    /// Ok if the core radius, σ and the cutoff are finite and > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        match self.core {
            CoreModel::None => {}
            CoreModel::LambOseen { radius } | CoreModel::Vatistas { radius } => {
                ParamError::check_positive("field.core.radius", radius)?
            }
        }
        if let VorticityMethod::GaussianFilament {
            sigma,
            cutoff_sigmas,
        } = self.vorticity
        {
            ParamError::check_positive("field.vorticity.sigma", sigma)?;
            ParamError::check_positive("field.vorticity.cutoff_sigmas", cutoff_sigmas)?;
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
// Gaussian filament vorticity
// ---------------------------------------------------------------------------------------------

/// One segment prepared for the Gaussian vorticity kernel.
#[derive(Debug, Clone, Copy)]
struct GaussSegment {
    a: [f64; 3],
    b: [f64; 3],
    /// Unit tangent A→B.
    t: [f64; 3],
    /// Length ℓ \[m\].
    len: f64,
    /// Γ/(πσ²) [1/s].
    amp: f64,
    /// 1/σ [1/m] of this segment.
    inv_sigma: f64,
}

impl GaussSegment {
    /// None for a zero-length segment, zero circulation or any non-finite input (they would
    /// contribute nothing or only NaN).
    fn new(a: [f64; 3], b: [f64; 3], gamma: f64, sigma: f64) -> Option<Self> {
        let r0 = sub(b, a);
        let len = dot(r0, r0).sqrt();
        let finite = a.iter().chain(&b).all(|v| v.is_finite()) && gamma.is_finite();
        if !finite || gamma == 0.0 || len <= 0.0 || !len.is_finite() {
            return None;
        }
        let t = r0.map(|v| v / len);
        Some(Self {
            a,
            b,
            t,
            len,
            amp: gamma / (PI * sigma * sigma),
            inv_sigma: 1.0 / sigma,
        })
    }

    /// |ω| (signed, along t) at p [1/s].
    #[inline]
    fn eval(&self, p: [f64; 3]) -> f64 {
        let inv_sigma = self.inv_sigma;
        let d = sub(p, self.a);
        let xi = dot(d, self.t);
        let perp = [
            d[0] - xi * self.t[0],
            d[1] - xi * self.t[1],
            d[2] - xi * self.t[2],
        ];
        let q = dot(perp, perp) * inv_sigma * inv_sigma;
        self.amp * gauss_axial(q, -xi * inv_sigma, (self.len - xi) * inv_sigma)
    }

    /// The x-interval of the line {(x, y, z)} inside the capsule of radius r around the segment
    /// (a line meets a convex set in an interval: the union of its intersections with the two end
    /// balls and with the finite cylinder).
    fn row_interval(&self, y: f64, z: f64, r: f64) -> Option<(f64, f64)> {
        let r2 = r * r;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for c in [self.a, self.b] {
            let w2 = r2 - (y - c[1]) * (y - c[1]) - (z - c[2]) * (z - c[2]);
            if w2 >= 0.0 {
                let w = w2.sqrt();
                lo = lo.min(c[0] - w);
                hi = hi.max(c[0] + w);
            }
        }
        // Cylinder: with u = x − A_x, ξ(u) = t_x·u + ξ0 and the perpendicular offset
        // q0 + u·q1 are linear in u.
        let t = self.t;
        let (dy, dz) = (y - self.a[1], z - self.a[2]);
        let xi0 = t[1] * dy + t[2] * dz;
        let (mut ulo, mut uhi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut inside = true;
        if t[0].abs() > 1e-12 {
            let (u1, u2) = (-xi0 / t[0], (self.len - xi0) / t[0]);
            ulo = u1.min(u2);
            uhi = u1.max(u2);
        } else if xi0 < 0.0 || xi0 > self.len {
            inside = false;
        }
        let q1 = [1.0 - t[0] * t[0], -t[0] * t[1], -t[0] * t[2]];
        let q0 = [-xi0 * t[0], dy - xi0 * t[1], dz - xi0 * t[2]];
        let (qa, qb, qc) = (dot(q1, q1), dot(q0, q1), dot(q0, q0) - r2);
        if qa > 1e-12 {
            let disc = qb * qb - qa * qc;
            if disc >= 0.0 {
                let s = disc.sqrt();
                ulo = ulo.max((-qb - s) / qa);
                uhi = uhi.min((-qb + s) / qa);
            } else {
                inside = false;
            }
        } else if qc > 0.0 {
            inside = false;
        }
        if inside && ulo <= uhi {
            lo = lo.min(self.a[0] + ulo);
            hi = hi.max(self.a[0] + uhi);
        }
        (lo <= hi).then_some((lo, hi))
    }
}

/// The segments prepared for the Gaussian kernel; each uses its own core radius
/// ([`Segments::core_radius`], e.g. grown with age) if set, else `sigma`.
fn gauss_segments(segments: &Segments, sigma: f64) -> Vec<GaussSegment> {
    let s = segments;
    let n = s.len();
    assert!(
        [&s.ax, &s.ay, &s.az, &s.bx, &s.by, &s.bz]
            .iter()
            .all(|v| v.len() == n)
    );
    (0..n)
        .filter_map(|i| {
            GaussSegment::new(
                [s.ax[i], s.ay[i], s.az[i]],
                [s.bx[i], s.by[i], s.bz[i]],
                s.gamma[i],
                s.core_radius_or(i, sigma),
            )
        })
        .collect()
}

/// Gaussian-smoothed vorticity of one segment A→B with circulation Γ at point p [1/s]
/// (closed form in the module docs). `sigma` \[m\] must be > 0 (not checked here). A zero-length
/// segment gives zero.
pub fn segment_vorticity(
    a: [f64; 3],
    b: [f64; 3],
    gamma: f64,
    p: [f64; 3],
    sigma: f64,
) -> [f64; 3] {
    match GaussSegment::new(a, b, gamma, sigma) {
        Some(s) => s.t.map(|t| t * s.eval(p)),
        None => [0.0; 3],
    }
}

/// Unbinned reference: Gaussian-smoothed vorticity of every segment at every point [1/s]
/// (σ = each segment's own core radius if [`Segments::core_radius`] is set, else `sigma`),
/// parallel over points, each summed in segment order. Cost O(points × segments). Segments with
/// non-finite data are ignored.
pub fn vorticity_at(
    segments: &Segments,
    points: &Points,
    sigma: f64,
) -> Result<Vec<[f64; 3]>, ParamError> {
    ParamError::check_positive("sigma", sigma)?;
    assert!(points.y.len() == points.len() && points.z.len() == points.len());
    let segs = gauss_segments(segments, sigma);
    Ok((0..points.len())
        .into_par_iter()
        .map(|i| {
            let p = [points.x[i], points.y[i], points.z[i]];
            let mut w = [0.0; 3];
            for s in &segs {
                let v = s.eval(p);
                w[0] += v * s.t[0];
                w[1] += v * s.t[1];
                w[2] += v * s.t[2];
            }
            w
        })
        .collect())
}

/// Gaussian-smoothed vorticity on a grid [1/s], binned: a segment contributes only within
/// `cutoff_sigmas·σ` of itself (σ = its own core radius if [`Segments::core_radius`] is set,
/// e.g. grown with age, else `sigma`) (see the module docs for the truncation bound). Parallel over grid
/// planes; each value is summed in segment order, so the result does not depend on the thread
/// count. `sigma` \[m\] and `cutoff_sigmas` must be finite and > 0
/// ([`DEFAULT_CUTOFF_SIGMAS`] = 4). Segments with non-finite data are ignored.
pub fn vorticity_on_grid(
    segments: &Segments,
    grid: &Grid,
    sigma: f64,
    cutoff_sigmas: f64,
) -> Result<Vec<[f64; 3]>, ParamError> {
    vorticity_on_grid_above(segments, grid, sigma, cutoff_sigmas, 0.0)
}

/// As [`vorticity_on_grid`], also dropping each segment where its own contribution is below
/// `floor` [1/s] (≥ 0): segment i reaches only to ρ = σ_i·min(c, √ln(|Γ_i|/(πσ_i²·floor)))
/// and a segment whose peak |Γ_i|/(πσ_i²) is below `floor` is skipped. Each dropped
/// contribution is below `floor`. With grown cores (σ of old segments ≫ σ0) this bounds the
/// cost: a weak, wide old core no longer touches the whole grid.
pub fn vorticity_on_grid_above(
    segments: &Segments,
    grid: &Grid,
    sigma: f64,
    cutoff_sigmas: f64,
    floor: f64,
) -> Result<Vec<[f64; 3]>, ParamError> {
    ParamError::check_positive("sigma", sigma)?;
    if !(floor >= 0.0 && floor.is_finite()) {
        return Err(ParamError::new("floor", floor, ">= 0 and finite".into()));
    }
    ParamError::check_positive("cutoff_sigmas", cutoff_sigmas)?;
    grid.validate()?;
    let mut out = vec![[0.0; 3]; grid.len()];
    let mut segs = gauss_segments(segments, sigma);
    // Reach of each segment in units of its σ (floor: where its contribution drops below it).
    let reach: Vec<f64> = segs
        .iter()
        .map(|s| {
            if floor > 0.0 {
                let r = (s.amp.abs() / floor).ln();
                if r > 0.0 {
                    r.sqrt().min(cutoff_sigmas)
                } else {
                    0.0
                }
            } else {
                cutoff_sigmas
            }
        })
        .collect();
    let keep: Vec<bool> = reach.iter().map(|&r| r > 0.0).collect();
    let mut reach_kept = vec![];
    let mut i = 0;
    segs.retain(|_| {
        let k = keep[i];
        if k {
            reach_kept.push(reach[i]);
        }
        i += 1;
        k
    });
    let reach = reach_kept;
    let radius = cutoff_sigmas * segments.max_core_radius(sigma);
    if !radius.is_finite() {
        return Err(ParamError::new(
            "cutoff_sigmas * sigma",
            radius,
            "finite".into(),
        ));
    }
    let [nx, ny, nz] = grid.dims;
    let ([x0, y0, z0], [hx, hy, hz]) = (grid.origin, grid.spacing);

    // Bin each segment into the planes its capsule crosses (increasing segment index per bin).
    let mut bins: Vec<Vec<usize>> = vec![Vec::new(); nz];
    for (si, s) in segs.iter().enumerate() {
        let radius = reach[si] / s.inv_sigma;
        let (zlo, zhi) = (s.a[2].min(s.b[2]) - radius, s.a[2].max(s.b[2]) + radius);
        if let Some((k0, k1)) = index_range(zlo, zhi, z0, hz, nz) {
            for bin in &mut bins[k0..=k1] {
                bin.push(si);
            }
        }
    }

    out.par_chunks_mut(nx * ny)
        .zip(bins.par_iter())
        .enumerate()
        .for_each(|(k, (plane, bin))| {
            let z = z0 + k as f64 * hz;
            for &si in bin {
                let s = &segs[si];
                let radius = reach[si] / s.inv_sigma;
                let (ylo, yhi) = (s.a[1].min(s.b[1]) - radius, s.a[1].max(s.b[1]) + radius);
                let Some((j0, j1)) = index_range(ylo, yhi, y0, hy, ny) else {
                    continue;
                };
                for j in j0..=j1 {
                    let y = y0 + j as f64 * hy;
                    let Some((xlo, xhi)) = s.row_interval(y, z, radius) else {
                        continue;
                    };
                    let Some((i0, i1)) = index_range(xlo, xhi, x0, hx, nx) else {
                        continue;
                    };
                    let row = &mut plane[j * nx..(j + 1) * nx];
                    for (i, w) in row.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                        let v = s.eval([x0 + i as f64 * hx, y, z]);
                        w[0] += v * s.t[0];
                        w[1] += v * s.t[1];
                        w[2] += v * s.t[2];
                    }
                }
            }
        });
    Ok(out)
}

/// Grid indices m with lo ≤ origin + m·h ≤ hi, clamped to 0..n; None if empty.
fn index_range(lo: f64, hi: f64, origin: f64, h: f64, n: usize) -> Option<(usize, usize)> {
    let a = ((lo - origin) / h).ceil().max(0.0);
    let b = ((hi - origin) / h).floor().min(n as f64 - 1.0);
    // Also rejects NaN.
    if a <= b {
        Some((a as usize, b as usize))
    } else {
        None
    }
}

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
        } => vorticity_on_grid(segments, grid, sigma, cutoff_sigmas),
        VorticityMethod::CurlOfVelocity => {
            grid.validate()?;
            Ok(curl_on_grid(
                &velocity_on_grid(segments, grid, params.core),
                grid,
            ))
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Finite differences
// ---------------------------------------------------------------------------------------------

/// ∂f/∂x_axis at grid point `ijk`, with `f(index)` the value at a linear index: central
/// differences inside, second-order one-sided on the faces, first order on an axis with two
/// points, zero on an axis with one.
#[inline]
pub(crate) fn axis_derivative(
    grid: &Grid,
    ijk: [usize; 3],
    axis: usize,
    f: impl Fn(usize) -> f64,
) -> f64 {
    let n = grid.dims[axis];
    let m = ijk[axis];
    let h = grid.spacing[axis];
    let stride = [1, grid.dims[0], grid.dims[0] * grid.dims[1]][axis];
    let idx = grid.index(ijk[0], ijk[1], ijk[2]);
    match n {
        0 | 1 => 0.0,
        2 => {
            let base = idx - m * stride;
            (f(base + stride) - f(base)) / h
        }
        _ if m == 0 => (-3.0 * f(idx) + 4.0 * f(idx + stride) - f(idx + 2 * stride)) / (2.0 * h),
        _ if m == n - 1 => (3.0 * f(idx) - 4.0 * f(idx - stride) + f(idx - 2 * stride)) / (2.0 * h),
        _ => (f(idx + stride) - f(idx - stride)) / (2.0 * h),
    }
}

/// ∇×v of a vector field on the grid (index order) by finite differences: second-order central
/// inside, second-order one-sided on the grid faces, first order on an axis with two points,
/// zero on an axis with one. Units: \[v\]/m.
pub fn curl_on_grid(velocity: &[[f64; 3]], grid: &Grid) -> Vec<[f64; 3]> {
    assert_eq!(velocity.len(), grid.len(), "one velocity per grid point");
    let mut out = vec![[0.0; 3]; grid.len()];
    if out.is_empty() {
        return out;
    }
    let plane_len = grid.dims[0] * grid.dims[1];
    out.par_chunks_mut(plane_len)
        .enumerate()
        .for_each(|(k, plane)| {
            for (p, w) in plane.iter_mut().enumerate() {
                let ijk = [p % grid.dims[0], p / grid.dims[0], k];
                let d = |axis: usize, comp: usize| {
                    axis_derivative(grid, ijk, axis, |m| velocity[m][comp])
                };
                *w = [d(1, 2) - d(2, 1), d(2, 0) - d(0, 2), d(0, 1) - d(1, 0)];
            }
        });
    out
}

/// ∇·v of a vector field on the grid (index order), same stencils as [`curl_on_grid`].
pub fn divergence_on_grid(field: &[[f64; 3]], grid: &Grid) -> Vec<f64> {
    assert_eq!(field.len(), grid.len(), "one vector per grid point");
    let mut out = vec![0.0; grid.len()];
    if out.is_empty() {
        return out;
    }
    let plane_len = grid.dims[0] * grid.dims[1];
    out.par_chunks_mut(plane_len)
        .enumerate()
        .for_each(|(k, plane)| {
            for (p, dv) in plane.iter_mut().enumerate() {
                let ijk = [p % grid.dims[0], p / grid.dims[0], k];
                *dv = (0..3)
                    .map(|a| axis_derivative(grid, ijk, a, |m| field[m][a]))
                    .sum();
            }
        });
    out
}

// ---------------------------------------------------------------------------------------------
// Error function (Cody 1969)
// ---------------------------------------------------------------------------------------------

/// The error function erf(x) = 2/√π ∫₀ˣ e^{−t²} dt (Cody 1969; see the module docs).
pub fn erf(x: f64) -> f64 {
    cody::calerf(x, false)
}

/// The complementary error function erfc(x) = 1 − erf(x), accurate in relative terms in the
/// tail up to x ≈ 26.5, beyond which it underflows to 0.
pub fn erfc(x: f64) -> f64 {
    cody::calerf(x, true)
}

/// e^{−q}·½[erf(x2) − erf(x1)] for x1 ≤ x2 and q ≥ 0: the Gaussian and axial factors of the
/// filament kernel, fused so that each erfc shares one exp with the Gaussian
/// (e^{−q}·erfc(x) = e^{−(q+x²)}·R(x), R Cody's rational part). Tails use erfc, so there is
/// no cancellation when both x1 and x2 are on the same side.
#[inline]
fn gauss_axial(q: f64, x1: f64, x2: f64) -> f64 {
    if x1 >= 0.0 {
        0.5 * (cody::exp_erfc(q, x1) - cody::exp_erfc(q, x2))
    } else if x2 <= 0.0 {
        0.5 * (cody::exp_erfc(q, -x2) - cody::exp_erfc(q, -x1))
    } else {
        (-q).exp() - 0.5 * (cody::exp_erfc(q, -x1) + cody::exp_erfc(q, x2))
    }
}

mod cody {
    //! W. J. Cody's CALERF (Netlib SPECFUN), Math. Comp. 23 (1969) 631–637. The coefficients
    //! are kept at their published precision.
    #![allow(clippy::excessive_precision)]

    /// 1/√π.
    const SQRPI: f64 = 5.6418958354775628695e-1;
    const THRESH: f64 = 0.46875;
    const XSMALL: f64 = 1.11e-16;
    /// erfc(x) underflows beyond this.
    const XBIG: f64 = 26.543;

    const A: [f64; 5] = [
        3.16112374387056560e00,
        1.13864154151050156e02,
        3.77485237685302021e02,
        3.20937758913846947e03,
        1.85777706184603153e-1,
    ];
    const B: [f64; 4] = [
        2.36012909523441209e01,
        2.44024637934444173e02,
        1.28261652607737228e03,
        2.84423683343917062e03,
    ];
    const C: [f64; 9] = [
        5.64188496988670089e-1,
        8.88314979438837594e00,
        6.61191906371416295e01,
        2.98635138197400131e02,
        8.81952221241769090e02,
        1.71204761263407058e03,
        2.05107837782607147e03,
        1.23033935479799725e03,
        2.15311535474403846e-8,
    ];
    const D: [f64; 8] = [
        1.57449261107098347e01,
        1.17693950891312499e02,
        5.37181101862009858e02,
        1.62138957456669019e03,
        3.29079923573345963e03,
        4.36261909014324716e03,
        3.43936767414372164e03,
        1.23033935480374942e03,
    ];
    const P: [f64; 6] = [
        3.05326634961232344e-1,
        3.60344899949804439e-1,
        1.25781726111229246e-1,
        1.60837851487422766e-2,
        6.58749161529837803e-4,
        1.63153871373020978e-2,
    ];
    const Q: [f64; 5] = [
        2.56852019228982242e00,
        1.87295284992346047e00,
        5.27905102951428412e-1,
        6.05183413124413191e-2,
        2.33520497626869185e-3,
    ];

    /// erf(x) for |x| ≤ THRESH.
    #[inline]
    fn erf_small(x: f64) -> f64 {
        let y = x.abs();
        let ysq = if y > XSMALL { y * y } else { 0.0 };
        let mut xnum = A[4] * ysq;
        let mut xden = ysq;
        for i in 0..3 {
            xnum = (xnum + A[i]) * ysq;
            xden = (xden + B[i]) * ysq;
        }
        x * (xnum + A[3]) / (xden + B[3])
    }

    /// R(y) = erfc(y)·e^{y²} for THRESH < y ≤ 4.
    #[inline]
    fn erfc_mid(y: f64) -> f64 {
        let mut xnum = C[8] * y;
        let mut xden = y;
        for i in 0..7 {
            xnum = (xnum + C[i]) * y;
            xden = (xden + D[i]) * y;
        }
        (xnum + C[7]) / (xden + D[7])
    }

    /// R(y) = erfc(y)·e^{y²} for y > 4.
    #[inline]
    fn erfc_tail(y: f64) -> f64 {
        let ysq = 1.0 / (y * y);
        let mut xnum = P[5] * ysq;
        let mut xden = ysq;
        for i in 0..4 {
            xnum = (xnum + P[i]) * ysq;
            xden = (xden + Q[i]) * ysq;
        }
        (SQRPI - ysq * (xnum + P[4]) / (xden + Q[4])) / y
    }

    /// exp(−y²)·r computed as exp(−y₁²)·exp(−(y−y₁)(y+y₁)) with y₁ = ⌊16y⌋/16, Cody's split
    /// that keeps the relative accuracy of the tail.
    #[inline]
    fn scaled(y: f64, r: f64) -> f64 {
        let ysq = (y * 16.0).trunc() / 16.0;
        let del = (y - ysq) * (y + ysq);
        (-ysq * ysq).exp() * (-del).exp() * r
    }

    pub(super) fn calerf(x: f64, complement: bool) -> f64 {
        let y = x.abs();
        if y <= THRESH {
            let r = erf_small(x);
            return if complement { 1.0 - r } else { r };
        }
        // erfc(|x|)
        let r = if y <= 4.0 {
            scaled(y, erfc_mid(y))
        } else if y < XBIG {
            scaled(y, erfc_tail(y))
        } else if y.is_nan() {
            return f64::NAN;
        } else {
            0.0
        };
        match (complement, x < 0.0) {
            (false, false) => (0.5 - r) + 0.5,
            (false, true) => -((0.5 - r) + 0.5),
            (true, false) => r,
            (true, true) => 2.0 - r,
        }
    }

    /// e^{−q}·erfc(x) for x ≥ 0, with one exp (relative error ~ (q + x²)·ε, i.e. ≤ 1e−14
    /// within a 9σ cutoff).
    #[inline]
    pub(super) fn exp_erfc(q: f64, x: f64) -> f64 {
        if x <= THRESH {
            (-q).exp() * (1.0 - erf_small(x))
        } else if x <= 4.0 {
            (-(q + x * x)).exp() * erfc_mid(x)
        } else if x < XBIG {
            (-(q + x * x)).exp() * erfc_tail(x)
        } else {
            0.0
        }
    }
}

#[inline]
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_index_order_is_x_fastest() {
        let g = Grid::new([1.0, 2.0, 3.0], [0.1, 0.2, 0.3], [3, 4, 5]).unwrap();
        let p = g.points();
        assert_eq!(p.len(), 60);
        for k in 0..5 {
            for j in 0..4 {
                for i in 0..3 {
                    let idx = g.index(i, j, k);
                    assert_eq!(g.ijk(idx), [i, j, k]);
                    assert_eq!([p.x[idx], p.y[idx], p.z[idx]], g.point(i, j, k));
                }
            }
        }
        assert_eq!(g.index(1, 0, 0), 1);
        assert_eq!(g.index(0, 1, 0), 3);
        assert_eq!(g.index(0, 0, 1), 12);
    }

    #[test]
    fn grid_around_covers_box_and_respects_limits() {
        let (min, max) = ([-0.1, 0.0, 0.2], [0.3, 0.05, 0.2]);
        for res in [
            GridResolution::MaxPoints(10_000),
            GridResolution::Spacing(0.01),
        ] {
            let g = Grid::around(min, max, 0.02, res).unwrap();
            let top = g.max_corner();
            for a in 0..3 {
                assert!(g.origin[a] <= min[a] - 0.02 + 1e-12, "{res:?} axis {a}");
                assert!(top[a] >= max[a] + 0.02 - 1e-12, "{res:?} axis {a}");
            }
            if let GridResolution::MaxPoints(n) = res {
                assert!(g.len() <= n && g.len() > n / 2, "{} points", g.len());
            }
        }
        // Flat box (zero extent in z) without margin: one plane of points.
        let g = Grid::around(
            [0.0; 3],
            [1.0, 1.0, 0.0],
            0.0,
            GridResolution::MaxPoints(100),
        )
        .unwrap();
        assert_eq!(g.dims[2], 1);
        assert!(g.len() <= 100);
        // Invalid input gives errors, not panics.
        assert!(Grid::around([0.0; 3], [1.0; 3], -1.0, GridResolution::Spacing(0.1)).is_err());
        assert!(Grid::around([0.0; 3], [1.0; 3], 0.0, GridResolution::Spacing(0.0)).is_err());
        assert!(Grid::around([0.0; 3], [1.0; 3], 0.0, GridResolution::Spacing(1e-9)).is_err());
        assert!(Grid::around([0.0; 3], [1.0; 3], 0.0, GridResolution::MaxPoints(7)).is_err());
        assert!(Grid::around([0.0; 3], [0.0; 3], 0.0, GridResolution::MaxPoints(100)).is_err());
        assert!(
            Grid::around([f64::NAN; 3], [1.0; 3], 0.0, GridResolution::MaxPoints(100)).is_err()
        );
        assert!(
            Grid::around_points(&Points::default(), 0.1, GridResolution::MaxPoints(100)).is_err()
        );
    }

    #[test]
    fn fused_kernel_matches_direct_formula() {
        // e^{−q}·½[erf(x2) − erf(x1)] from libm, on the three branches and the tails.
        let cases: [(f64, f64, f64); 8] = [
            (0.0, -3.0, -1.0),
            (0.3, -1.0, 2.0),
            (1.2, 0.2, 0.4),
            (2.0, 0.5, 0.7),
            (0.1, 4.5, 6.0),
            (4.0, -6.0, -5.0),
            (9.0, -0.1, 0.3),
            (0.0, 0.0, 0.0),
        ];
        for (q, a, b) in cases {
            let want = (-q).exp() * 0.5 * (libm::erf(b) - libm::erf(a));
            let got = gauss_axial(q, a, b);
            assert!(
                (got - want).abs() <= 1e-15 * (-q).exp(),
                "({q}, {a}, {b}): {got:e} vs {want:e}"
            );
        }
        // In the far tail the difference keeps its relative accuracy.
        let d = gauss_axial(0.5, 6.0, 6.5);
        let want = (-0.5f64).exp() * 0.5 * (libm::erfc(6.0) - libm::erfc(6.5));
        assert!(((d - want) / want).abs() < 1e-13);
    }

    #[test]
    fn invalid_sigma_is_an_error() {
        let g = Grid::new([0.0; 3], [0.1; 3], [2, 2, 2]).unwrap();
        let s = Segments::default();
        assert!(vorticity_on_grid(&s, &g, 0.0, 4.0).is_err());
        assert!(vorticity_on_grid(&s, &g, 0.1, f64::NAN).is_err());
        assert!(vorticity_at(&s, &g.points(), -1.0).is_err());
        let bad = Grid {
            spacing: [0.0; 3],
            ..g
        };
        assert!(vorticity_on_grid(&s, &bad, 0.1, 4.0).is_err());
    }

    #[test]
    fn non_finite_and_degenerate_segments_are_ignored() {
        let mut s = Segments::default();
        s.push([0.0; 3], [0.0; 3], 1.0);
        s.push([f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0], 1.0);
        s.push([0.0; 3], [1.0, 0.0, 0.0], f64::INFINITY);
        let g = Grid::new([-0.5; 3], [0.25; 3], [5, 5, 5]).unwrap();
        let w = vorticity_on_grid(&s, &g, 0.1, 4.0).unwrap();
        assert!(w.iter().all(|v| *v == [0.0; 3]));
        assert_eq!(
            segment_vorticity([0.0; 3], [0.0; 3], 1.0, [0.0; 3], 0.1),
            [0.0; 3]
        );
    }
}
