//! Derivatives of grid fields by finite differences (DESIGN.md §7): the curl (vorticity of a
//! velocity field, [`crate::field::VorticityMethod::CurlOfVelocity`]) and the divergence.
//!
//! On each axis of a [`Grid`] with n points and spacing h, ∂f/∂x at point m is
//!
//! - (f_{m+1} − f_{m−1})/(2h) inside (second order, truncation −h²/6·f‴),
//! - (−3f_0 + 4f_1 − f_2)/(2h) and (3f_{n−1} − 4f_{n−2} + f_{n−3})/(2h) on the faces (second
//!   order one-sided, truncation h²/3·f‴),
//! - (f_1 − f_0)/h on an axis with two points (first order), 0 on an axis with one.
//!
//! So the curl and the divergence carry an O(h²·∂³u) truncation error. Parallel over grid
//! planes (one task per plane, each value computed independently), so the result does not
//! depend on the thread count. Units: \[field\]/m.

use super::Grid;
use rayon::prelude::*;

/// ∂f/∂x_axis at grid point `ijk`, with `f(index)` the value at a linear index: central
/// differences inside, second-order one-sided on the faces, first order on an axis with two
/// points, zero on an axis with one.
#[inline]
pub(super) fn axis_derivative(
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
    per_grid_point(grid, |ijk| {
        let d = |axis: usize, comp: usize| axis_derivative(grid, ijk, axis, |m| velocity[m][comp]);
        [d(1, 2) - d(2, 1), d(2, 0) - d(0, 2), d(0, 1) - d(1, 0)]
    })
}

/// ∇·v of a vector field on the grid (index order), same stencils as [`curl_on_grid`].
pub fn divergence_on_grid(field: &[[f64; 3]], grid: &Grid) -> Vec<f64> {
    assert_eq!(field.len(), grid.len(), "one vector per grid point");
    per_grid_point(grid, |ijk| {
        (0..3)
            .map(|a| axis_derivative(grid, ijk, a, |m| field[m][a]))
            .sum()
    })
}

/// `value(ijk)` at every grid point, in index order, one parallel task per z-plane.
fn per_grid_point<T: Copy + Default + Send>(
    grid: &Grid,
    value: impl Fn([usize; 3]) -> T + Sync,
) -> Vec<T> {
    let mut out = vec![T::default(); grid.len()];
    if out.is_empty() {
        return out;
    }
    let plane_len = grid.dims[0] * grid.dims[1];
    out.par_chunks_mut(plane_len)
        .enumerate()
        .for_each(|(k, plane)| {
            for (p, v) in plane.iter_mut().enumerate() {
                *v = value([p % grid.dims[0], p / grid.dims[0], k]);
            }
        });
    out
}
