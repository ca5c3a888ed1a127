//! Deterministic test and benchmark geometry (not public API: compiled for the crate's own
//! tests and with the `bench-fixtures` feature, which the CLI's `wakegait bench`, the core's
//! integration tests and its benches enable; hidden from the docs).
//!
//! Units: positions \[m\], circulation [m²/s].

use crate::biot_savart::{Points, Segments};
pub use crate::rng::SplitMix64;
pub use crate::treecode::fixture::wake_sheet_case;

/// Deterministic geometry for kernel throughput benchmarks (the CLI `wakegait bench` times
/// it): `n_segments` segments with random midpoints in the unit cube [0, 1]³ m, random
/// directions, lengths uniform in [0.005, 0.05] m and Γ uniform in [−1, 1] m²/s; `n_targets`
/// targets uniform in the same cube. The kernel is branch-free, so its speed does not depend on
/// the geometry.
pub fn kernel_throughput_case(
    n_targets: usize,
    n_segments: usize,
    seed: u64,
) -> (Segments, Points) {
    let mut rng = SplitMix64::new(seed);
    let mut segs = Segments::with_capacity(n_segments);
    for _ in 0..n_segments {
        let m = [rng.next_f64(), rng.next_f64(), rng.next_f64()];
        let len = rng.uniform(0.005, 0.05);
        let (ct, phi) = (
            rng.uniform(-1.0, 1.0),
            rng.uniform(0.0, std::f64::consts::TAU),
        );
        let st = (1.0 - ct * ct).sqrt();
        let h = [
            0.5 * len * st * phi.cos(),
            0.5 * len * st * phi.sin(),
            0.5 * len * ct,
        ];
        segs.push(
            [m[0] - h[0], m[1] - h[1], m[2] - h[2]],
            [m[0] + h[0], m[1] + h[1], m[2] + h[2]],
            rng.uniform(-1.0, 1.0),
        );
    }
    let mut pts = Points::with_capacity(n_targets);
    for _ in 0..n_targets {
        pts.push([rng.next_f64(), rng.next_f64(), rng.next_f64()]);
    }
    (segs, pts)
}

/// Best wall time of `reps` runs of `f` \[s\] (benchmarks, never assertions).
pub fn best_of(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = std::time::Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}
