//! Regular 3-D grids of points (DESIGN.md §7).
//!
//! A [`Grid`] is a VTK ImageData lattice: point (i, j, k) sits at
//! `origin + (i·hx, j·hy, k·hz)` and has the linear index `i + nx·(j + ny·k)` (x fastest).
//! Every per-point array of [`crate::field`] (velocity, vorticity, iso-surface input) uses that
//! order. [`Grid::around`] builds the grid covering a box with cubic cells, from a spacing, a
//! point budget, or the core it must resolve within a budget ([`GridResolution::Resolving`]:
//! h = σ/[`CELLS_PER_CORE`], the budget's spacing where that is finer than it allows; the figures
//! and half-stroke volumes choose σ by [`crate::field::drawn_core_radius`]); every constructor validates (finite origin, spacing > 0,
//! at most [`MAX_GRID_POINTS`] points) and returns a [`ParamError`] naming the field otherwise.
//!
//! Units: positions and spacings \[m\].

use crate::biot_savart::{Points, Segments};
use crate::error::ParamError;

/// Largest number of points a grid constructor accepts (a guard against a typo in a spacing
/// turning into an allocation failure; 2³¹ points already need 51 GB for a velocity field).
pub const MAX_GRID_POINTS: usize = 1 << 31;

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
    /// A spacing that resolves a vortex core of Gaussian radius `sigma` \[m\] (> 0):
    /// h = σ/[`CELLS_PER_CORE`], unless that grid would have more than `max_points` points; then
    /// the spacing of [`GridResolution::MaxPoints`]`(max_points)` (a cost bound, coarser than
    /// σ/2: [`Grid::resolves`] says which one was taken).
    Resolving {
        /// Gaussian core radius σ \[m\] the grid must resolve.
        sigma: f64,
        /// Point budget (the cost bound).
        max_points: usize,
    },
}

/// Grid cells per Gaussian core radius σ that [`GridResolution::Resolving`] asks for: h ≤ σ/2.
/// A Gaussian core e^(−ρ²/σ²) sampled at h = σ/2 has its iso-tube at a level ω ≥ e^(−1) of
/// its peak (radius ≥ σ) at least 4 cells across, so marching cubes cannot miss or pinch it
/// between grid points.
pub const CELLS_PER_CORE: f64 = 2.0;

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
            GridResolution::Resolving { sigma, max_points } => {
                ParamError::check_positive("grid.sigma", sigma)?;
                let fine = sigma / CELLS_PER_CORE;
                if count(fine).iter().product::<f64>() <= max_points as f64 {
                    fine
                } else {
                    let coarse =
                        Self::around(min, max, margin, GridResolution::MaxPoints(max_points))?;
                    return Ok(coarse);
                }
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

    /// True if the largest spacing is at most σ/[`CELLS_PER_CORE`]: the grid resolves a
    /// Gaussian core of radius `sigma` \[m\].
    pub fn resolves(&self, sigma: f64) -> bool {
        self.spacing.iter().fold(0.0f64, |a, &h| a.max(h)) <= sigma / CELLS_PER_CORE * (1.0 + 1e-12)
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

/// Grid indices m with lo ≤ origin + m·h ≤ hi, clamped to 0..n; None if empty.
pub(super) fn index_range(
    lo: f64,
    hi: f64,
    origin: f64,
    h: f64,
    n: usize,
) -> Option<(usize, usize)> {
    let a = ((lo - origin) / h).ceil().max(0.0);
    let b = ((hi - origin) / h).floor().min(n as f64 - 1.0);
    // Also rejects NaN.
    if a <= b {
        Some((a as usize, b as usize))
    } else {
        None
    }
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
    fn resolving_grid_takes_sigma_over_two_within_the_budget() {
        let (min, max) = ([0.0; 3], [0.1, 0.05, 0.05]);
        let fine = GridResolution::Resolving {
            sigma: 0.01,
            max_points: 1_000_000,
        };
        let g = Grid::around(min, max, 0.0, fine).unwrap();
        assert_eq!(g.spacing, [0.005; 3]);
        assert!(g.resolves(0.01) && !g.resolves(0.009));
        // Over budget: the budget's spacing, which does not resolve σ.
        let tight = GridResolution::Resolving {
            sigma: 0.001,
            max_points: 10_000,
        };
        let g = Grid::around(min, max, 0.0, tight).unwrap();
        assert!(g.len() <= 10_000 && !g.resolves(0.001));
        assert_eq!(
            g,
            Grid::around(min, max, 0.0, GridResolution::MaxPoints(10_000)).unwrap()
        );
        let bad = GridResolution::Resolving {
            sigma: 0.0,
            max_points: 10_000,
        };
        assert!(Grid::around(min, max, 0.0, bad).is_err());
    }
}
