//! Gaussian-smoothed filament vorticity on points and grids (DESIGN.md §7,
//! [`crate::field::VorticityMethod::GaussianFilament`]).
//!
//! **Gaussian-smoothed filaments** (local, cheap). Each segment A→B of circulation Γ, unit
//! tangent t, length ℓ is a vortex filament convolved with the normalized 3-D Gaussian
//! G_σ(r) = exp(−r²/σ²)/(π^{3/2} σ³). With ξ = (x − A)·t the axial coordinate of x from A and
//! ρ its distance from the segment's line, the convolution has the closed form
//!
//! ω(x) = Γ t · exp(−ρ²/σ²)/(πσ²) · ½[erf((ℓ − ξ)/σ) + erf(ξ/σ)].
//!
//! Properties: the flux of ω through any plane cutting the middle of a long segment is Γ; an
//! infinite line gives ω = Γ/(πσ²)·exp(−ρ²/σ²), which is exactly the vorticity of the
//! Lamb–Oseen vortex u_θ = Γ/(2πρ)·(1 − exp(−ρ²/r_c²)). So **σ = r_c** makes this field the
//! vorticity of the Lamb–Oseen-regularized velocity of [`CoreModel::LambOseen`](crate::biot_savart::CoreModel::LambOseen) along the
//! middle of long filaments. Near segment ends the two differ: the regularized finite segment's
//! velocity is not the Biot–Savart integral of a smoothed vorticity, and an open segment's
//! velocity has curl Γ/(4π)·∇(1/|x−B| − 1/|x−A|) outside the core; the difference decays like
//! (r_c/d)² with the distance d to the nearest segment end (tested in
//! `tests/validation_field.rs`). ∇·ω = Γ[G_σ(x−A) − G_σ(x−B)] per segment, which cancels for
//! closed loops, so the field of a closed lattice is exactly divergence-free.
//!
//! [`vorticity_on_grid`] ignores a segment beyond `cutoff_sigmas·σ` (distance to the segment,
//! not its line). The dropped part is at most |Γ|/(πσ²)·exp(−c²) per segment, c the cutoff in
//! σ (1.1e−7 of the peak core vorticity at the default c = 4). Segments are binned by the grid
//! planes their cutoff capsule crosses, and each plane gathers only the rows and x-intervals
//! inside each capsule, so the cost is linear in the grid size plus the segment count.
//! [`vorticity_at`] is the unbinned reference (every segment at every point).
//!
//! Each segment uses its own core radius σ_i ([`Segments::core_radius`], e.g. grown with its
//! age) when it is set, else the σ passed in. [`vorticity_on_grid_above`] also drops each
//! segment where its own contribution is below a floor (see there).
//!
//! Determinism: the grid functions run one task per grid plane, the point function one per
//! point, and every value is summed in segment order, so results are bitwise identical for any
//! number of threads.
//!
//! Units: positions \[m\], circulation [m²/s], vorticity [1/s], σ \[m\].

use super::erf::exp_erfc;
use super::grid::{Grid, index_range};
use super::vec3::{dot, sub};
use super::vorticity_lanes::{self, RowLanes};
use crate::biot_savart::{Points, Segments};
use crate::error::ParamError;
use crate::simd::{SimdPath, simd_path};
use rayon::prelude::*;
use std::f64::consts::PI;

/// One segment prepared for the Gaussian vorticity kernel.
#[derive(Debug, Clone, Copy)]
pub(super) struct GaussSegment {
    pub(super) a: [f64; 3],
    b: [f64; 3],
    /// Unit tangent A→B.
    pub(super) t: [f64; 3],
    /// Length ℓ \[m\].
    pub(super) len: f64,
    /// Γ/(πσ²) [1/s].
    pub(super) amp: f64,
    /// 1/σ [1/m] of this segment.
    pub(super) inv_sigma: f64,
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
/// ([`super::DEFAULT_CUTOFF_SIGMAS`] = 4). Segments with non-finite data are ignored.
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
///
/// The row loop runs on the process's SIMD path ([`crate::simd::simd_path`]; see
/// `field/vorticity_lanes.rs`): 4 grid points per vector on AVX2 (also on AVX-512 CPUs), 2 on
/// NEON, the scalar loop on `WAKEGAIT_SIMD=scalar`. Paths agree to a few ulp per term.
pub fn vorticity_on_grid_above(
    segments: &Segments,
    grid: &Grid,
    sigma: f64,
    cutoff_sigmas: f64,
    floor: f64,
) -> Result<Vec<[f64; 3]>, ParamError> {
    vorticity_on_grid_above_on(simd_path(), segments, grid, sigma, cutoff_sigmas, floor)
}

/// As [`vorticity_on_grid_above`] on the SIMD path `path` (not the process's choice): for
/// tests that compare the paths in one process, and benchmarks. `SimdPath::Scalar` is the
/// scalar loop, bit for bit the code before the row loop was vectorized. Errors as
/// [`vorticity_on_grid_above`], and if this CPU does not support `path`.
pub fn vorticity_on_grid_above_on(
    path: SimdPath,
    segments: &Segments,
    grid: &Grid,
    sigma: f64,
    cutoff_sigmas: f64,
    floor: f64,
) -> Result<Vec<[f64; 3]>, ParamError> {
    check_path(path)?;
    grid_above(
        RowLanes::for_path(path),
        segments,
        grid,
        sigma,
        cutoff_sigmas,
        floor,
    )
}

/// A [`ParamError`] if this CPU cannot run `path`.
fn check_path(path: SimdPath) -> Result<(), ParamError> {
    if path.is_supported() {
        Ok(())
    } else {
        Err(ParamError::new(
            &format!("SIMD path {path}"),
            f64::NAN,
            format!(
                "a path this CPU supports: {}",
                crate::simd::supported_names()
            ),
        ))
    }
}

/// The binned grid evaluation on the row lanes `lanes`.
fn grid_above(
    lanes: RowLanes,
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
                    if vorticity_lanes::row(lanes, s, x0, hx, (i0, i1), y, z, row) {
                        continue;
                    }
                    // The scalar path.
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

/// e^{−q}·½[erf(x2) − erf(x1)] for x1 ≤ x2 and q ≥ 0: the Gaussian and axial factors of the
/// filament kernel, fused so that each erfc shares one exp with the Gaussian
/// (e^{−q}·erfc(x) = e^{−(q+x²)}·R(x), R Cody's rational part). Tails use erfc, so there is
/// no cancellation when both x1 and x2 are on the same side.
///
/// Public for the tests of the SIMD lanes (`tests/vorticity_lanes.rs`), which compare
/// [`gauss_axial_on`] against it.
#[inline]
pub fn gauss_axial(q: f64, x1: f64, x2: f64) -> f64 {
    if x1 >= 0.0 {
        0.5 * (exp_erfc(q, x1) - exp_erfc(q, x2))
    } else if x2 <= 0.0 {
        0.5 * (exp_erfc(q, -x2) - exp_erfc(q, -x1))
    } else {
        (-q).exp() - 0.5 * (exp_erfc(q, -x1) + exp_erfc(q, x2))
    }
}

/// [`gauss_axial`] over slices (`out[i] = gauss_axial(q[i], x1[i], x2[i])`, x1 ≤ x2, q ≥ 0) on
/// the SIMD lanes of `path` (`SimdPath::Scalar`: the scalar function): the arithmetic of the
/// grid's row loop, for its tests. Errors if this CPU does not support `path`.
///
/// # Panics
/// If the slices' lengths differ.
pub fn gauss_axial_on(
    path: SimdPath,
    q: &[f64],
    x1: &[f64],
    x2: &[f64],
    out: &mut [f64],
) -> Result<(), ParamError> {
    check_path(path)?;
    assert!(q.len() == out.len() && x1.len() == out.len() && x2.len() == out.len());
    if !vorticity_lanes::map(RowLanes::for_path(path), q, x1, Some(x2), out) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = gauss_axial(q[i], x1[i], x2[i]);
        }
    }
    Ok(())
}

/// e^{−q}·erfc(x) (x ≥ 0, q ≥ 0) over slices on the SIMD lanes of `path`
/// (`SimdPath::Scalar`: [`super::erf::exp_erfc`]), for the tests of the lanes. Errors if this
/// CPU does not support `path`.
///
/// # Panics
/// If the slices' lengths differ.
pub fn exp_erfc_on(
    path: SimdPath,
    q: &[f64],
    x: &[f64],
    out: &mut [f64],
) -> Result<(), ParamError> {
    check_path(path)?;
    assert!(q.len() == out.len() && x.len() == out.len());
    if !vorticity_lanes::map(RowLanes::for_path(path), q, x, None, out) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = exp_erfc(q[i], x[i]);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
