//! Deterministic wake-sheet geometry for tests and benchmarks.

use crate::biot_savart::Segments;

/// Deterministic wake-like benchmark/test geometry: a flapping sheet of vortex rings, the
/// lattice of DESIGN.md §6. `n_span` span stations (n_span − 1 rings per row) across the span
/// b = 0.34 m, `n_rows` rings per strip shed every dt = 2.5 ms at U = 1 m/s (row r at
/// x = −U r dt), heave z = 0.05 m · sin(2π f t) · (|y|/(b/2))^1.5 with f = 2 Hz, ring circulation
/// Γ = 0.1 m²/s · (1 + 0.5 sin(2π f t)) · √(1 − (2y/b)²). Each lattice edge appears once and
/// carries the difference of the two rings it separates (spanwise edges: shed vorticity,
/// streamwise edges: trailing vorticity; outer edges the ring's own Γ), so the segment count is
/// (n_rows + 1)(n_span − 1) + n_rows·n_span.
pub fn wake_sheet_case(n_span: usize, n_rows: usize) -> Segments {
    let b = 0.34;
    let dt = 0.0025;
    let f = 2.0;
    let ns = n_span.max(2);
    let tau = std::f64::consts::TAU;
    let y_of = |s: f64| -0.5 * b + b * s / (ns - 1) as f64;
    let point = |r: usize, s: usize| {
        let t = r as f64 * dt;
        let y = y_of(s as f64);
        let z = 0.05 * (tau * f * t).sin() * (y.abs() / (0.5 * b)).powf(1.5);
        [-t, y, z]
    };
    // Ring (r, s) spans rows r..r+1 and stations s..s+1; outside the lattice Γ = 0.
    let ring = |r: isize, s: isize| -> f64 {
        if r < 0 || s < 0 || r >= n_rows as isize || s >= ns as isize - 1 {
            return 0.0;
        }
        let t = (r as f64 + 0.5) * dt;
        let ym = y_of(s as f64 + 0.5);
        0.1 * (1.0 + 0.5 * (tau * f * t).sin()) * (1.0 - (2.0 * ym / b).powi(2)).max(0.0).sqrt()
    };
    let mut segs = Segments::with_capacity((n_rows + 1) * ns * 2);
    // Ring edges circulate p(r,s) → p(r,s+1) → p(r+1,s+1) → p(r+1,s) → back.
    for r in 0..=n_rows {
        for s in 0..ns - 1 {
            // Spanwise edge on row r, direction +s: ring (r, s) minus ring (r−1, s).
            let (ri, si) = (r as isize, s as isize);
            let g = ring(ri, si) - ring(ri - 1, si);
            segs.push(point(r, s), point(r, s + 1), g);
        }
    }
    for r in 0..n_rows {
        for s in 0..ns {
            // Streamwise edge at station s, direction +r: ring (r, s−1) minus ring (r, s).
            let (ri, si) = (r as isize, s as isize);
            let g = ring(ri, si - 1) - ring(ri, si);
            segs.push(point(r, s), point(r + 1, s), g);
        }
    }
    segs
}
