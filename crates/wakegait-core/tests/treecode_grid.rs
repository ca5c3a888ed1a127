//! Treecode with local expansions (target tree, M2L) on a field grid around a wake sheet
//! (DESIGN.md §6), against direct summation.
//!
//! Reference: the direct regularized sum `biot_savart::induced_velocity`. Quantity: the
//! accuracy contract max |u_tree − u_direct| ≤ tolerance · max |u_direct| over a regular grid
//! enclosing the flapping wake sheet (the `field_treecode` example's geometry, smaller), for
//! tolerances 1e-2, 1e-4 and 1e-6, with the local expansions actually used; bitwise
//! independence of the thread count on the same grid (the dual traversal forks with rayon);
//! and the work per target (counts, not timings) growing far slower than N.

use wakegait_core::biot_savart::{CoreModel, Points, induced_velocity};
use wakegait_core::fixtures::wake_sheet_case;
use wakegait_core::treecode::{TreecodeParams, induced_velocity_treecode};

/// A grid of nx × ny × nz points over the segments' bounding box enlarged by 5 cm.
fn grid_around(segs: &wakegait_core::biot_savart::Segments, n: [usize; 3]) -> Points {
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for s in 0..segs.len() {
        for p in [segs.a(s), segs.b(s)] {
            for d in 0..3 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
    }
    let mut pts = Points::default();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let f = |d: usize, q: usize| {
                    lo[d] - 0.05 + (hi[d] - lo[d] + 0.1) * q as f64 / (n[d] - 1) as f64
                };
                pts.push([f(0, i), f(1, j), f(2, k)]);
            }
        }
    }
    pts
}

fn max_rel_err(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let norm = |u: &[f64; 3]| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    let e = a
        .iter()
        .zip(b)
        .map(|(x, y)| norm(&[x[0] - y[0], x[1] - y[1], x[2] - y[2]]))
        .fold(0.0, f64::max);
    e / b.iter().map(norm).fold(0.0, f64::max)
}

#[test]
fn field_grid_meets_tolerance_with_local_expansions() {
    let segs = wake_sheet_case(41, 120);
    let pts = grid_around(&segs, [40, 24, 12]);
    for core in [CoreModel::default(), CoreModel::None] {
        let mut direct = vec![[0.0; 3]; pts.len()];
        induced_velocity(&segs, &pts, core, &mut direct);
        for tol in [1e-2, 1e-4, 1e-6] {
            let mut tree = vec![[0.0; 3]; pts.len()];
            let prm = TreecodeParams::with_tolerance(tol);
            let st = induced_velocity_treecode(&segs, &pts, core, &prm, &mut tree);
            let err = max_rel_err(&tree, &direct);
            println!(
                "{core:?} tolerance {tol:e}: error/tolerance {:.3}, M2L {}, far/target {:.0}, near/target {:.0}",
                err / tol,
                st.local_expansions,
                st.far_evaluations as f64 / pts.len() as f64,
                st.near_interactions as f64 / pts.len() as f64
            );
            assert!(err <= tol, "{core:?} tolerance {tol:e}: {err:e} ({st:?})");
            // The local expansions must carry part of the far field (else this proves
            // nothing about them).
            assert!(st.local_expansions > 0, "{core:?} {tol:e}: no M2L ({st:?})");
        }
    }
}

#[test]
fn field_grid_is_thread_count_independent() {
    let segs = wake_sheet_case(41, 120);
    // 11 520 targets = 1440 batches: the dual traversal forks (above 64 batches per node).
    let pts = grid_around(&segs, [40, 24, 12]);
    let prm = TreecodeParams::default();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let mut out = vec![[0.0; 3]; pts.len()];
        let st = pool.install(|| {
            induced_velocity_treecode(&segs, &pts, CoreModel::default(), &prm, &mut out)
        });
        (out, st)
    };
    let (one, s1) = run(1);
    let (two, s2) = run(2);
    let (three, s3) = run(3);
    assert!(s1.local_expansions > 0);
    assert_eq!(one, two);
    assert_eq!(one, three);
    assert_eq!(s1, s2);
    assert_eq!(s1, s3);
}

#[test]
fn field_grid_work_per_target_grows_like_log_n() {
    // The example's geometry at constant density: rows ×2 and grid points ×2 per step (N ×4
    // over the test). Direct work per target grows 4×; the treecode's like log N plus the
    // near field, which is constant at a fixed density once the wake is longer than the
    // regularization's near-field range (≈ 0.4 m here: shorter wakes, 40–160 rows, still grow
    // 2× in work per target over the same 4×). Counts, not timings: one point
    // evaluation (order 4) costs about as much as 20 direct interactions, one M2L (per source
    // node, 8 per SIMD vector) about as much as 5 point evaluations of a batch of 8 targets.
    let work = |rows: usize, side: [usize; 3]| {
        let segs = wake_sheet_case(41, rows);
        let pts = grid_around(&segs, side);
        let mut out = vec![[0.0; 3]; pts.len()];
        let st = induced_velocity_treecode(
            &segs,
            &pts,
            CoreModel::default(),
            &TreecodeParams::default(),
            &mut out,
        );
        let n = pts.len() as f64;
        let w = st.near_interactions as f64 / n
            + 20.0 * st.far_evaluations as f64 / n
            + 20.0 * 5.0 * st.local_expansions as f64 / n;
        println!(
            "{} segments × {} targets: work per target {w:.0} ({st:?})",
            segs.len(),
            pts.len()
        );
        w
    };
    let w1 = work(160, [40, 10, 5]);
    let w2 = work(320, [80, 10, 5]);
    let w3 = work(640, [160, 10, 5]);
    assert!(
        w3 / w1 < 1.75,
        "work per target {w1} → {w2} → {w3} for 4× the segments and targets"
    );
}
