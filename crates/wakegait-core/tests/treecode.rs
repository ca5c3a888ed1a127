//! Treecode against direct summation (DESIGN.md §6).
//!
//! Reference: the direct regularized sum `biot_savart::induced_velocity` (itself validated in
//! tests/validation_biot_savart.rs). Quantity: the treecode's accuracy contract,
//! max_targets |u_tree − u_direct| ≤ tolerance · max_targets |u_direct|, asserted as stated
//! (no extra slack) on random segment clouds and on a flapping vortex-ring wake, with targets
//! inside the cloud, at segment end points and within 0.1 mm of segments, for tolerances 1e-2,
//! 1e-4 and 1e-6; plus thread-count determinism, the summation modes and degenerate inputs.

use wakegait_core::biot_savart::{
    CoreModel, Points, Precision, Segments, SumOptions, induced_velocity, induced_velocity_with,
};
use wakegait_core::fixtures::{
    kernel_throughput_case, scaled_targets, target_stride, wake_sheet_case,
};
use wakegait_core::treecode::{
    AutoThresholds, MAX_ORDER, Summation, TreecodeParams, TreecodeStats, induced_velocity_treecode,
};

/// The summation entry point with f64 direct sums (what `treecode::induced_velocity_summed`
/// did before issue 13 moved the choice into `biot_savart::induced_velocity_with`).
fn induced_velocity_summed(
    segs: &Segments,
    pts: &Points,
    core: CoreModel,
    summation: &Summation,
    out: &mut [[f64; 3]],
) {
    let opts = SumOptions {
        core,
        summation: *summation,
        precision: Precision::F64,
    };
    induced_velocity_with(segs, pts, &opts, out);
}

/// max |a − b| / max |b| over the targets.
fn max_rel_err(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let mut e: f64 = 0.0;
    let mut m: f64 = 0.0;
    for (x, y) in a.iter().zip(b) {
        e = e.max(((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt());
        m = m.max((y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt());
    }
    e / m
}

/// Adds targets at every `step`-th segment's start point, 1e-4 m off its midpoint and 1e-6 m
/// from its line beyond its end.
fn add_close_targets(segs: &Segments, pts: &mut Points, step: usize) {
    for i in (0..segs.len()).step_by(step) {
        let (a, b) = (segs.a(i), segs.b(i));
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        // A unit vector roughly perpendicular to the segment.
        let mut n = if d[0].abs() < d[1].abs() {
            [0.0, -d[2], d[1]]
        } else {
            [-d[2], 0.0, d[0]]
        };
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-300);
        n = n.map(|v| v / l);
        pts.push(a);
        pts.push([
            0.5 * (a[0] + b[0]) + 1e-4 * n[0],
            0.5 * (a[1] + b[1]) + 1e-4 * n[1],
            0.5 * (a[2] + b[2]) + 1e-4 * n[2],
        ]);
        pts.push([
            b[0] + 0.5 * d[0] + 1e-6 * n[0],
            b[1] + 0.5 * d[1] + 1e-6 * n[1],
            b[2] + 0.5 * d[2] + 1e-6 * n[2],
        ]);
    }
}

/// Runs direct and treecode for each tolerance and asserts the contract; returns the stats.
fn check_case(name: &str, segs: &Segments, pts: &Points, core: CoreModel) -> Vec<TreecodeStats> {
    let mut direct = vec![[0.0; 3]; pts.len()];
    induced_velocity(segs, pts, core, &mut direct);
    let mut all = Vec::new();
    for tol in [1e-2, 1e-4, 1e-6] {
        let mut tree = vec![[0.0; 3]; pts.len()];
        let stats = induced_velocity_treecode(
            segs,
            pts,
            core,
            &TreecodeParams::with_tolerance(tol),
            &mut tree,
        );
        let err = max_rel_err(&tree, &direct);
        assert!(
            err <= tol,
            "{name}, {core:?}, tolerance {tol:e}: max error / max |u| = {err:e} ({stats:?})"
        );
        // The treecode must actually use expansions (otherwise this test proves nothing).
        // Scully's core changes the singular field by 1 − g = r_c²/(ρ² + r_c²) ≈ (r_c/ρ)²,
        // 1 % at ρ = 10 r_c (Vatistas: ≈ (r_c/ρ)⁴/2), so its regularization criterion keeps
        // a 1 m cloud with r_c = 0.01 m in the near field below 1e-2: expansions are asked
        // of it at 1e-2 only.
        let far_from = if matches!(core, CoreModel::Scully { .. }) {
            1e-2
        } else {
            1e-4
        };
        assert!(
            stats.far_evaluations > 0 || tol < far_from,
            "{name} {core:?} {tol:e}: no far field used"
        );
        all.push(stats);
    }
    all
}

#[test]
fn random_cloud_meets_tolerance() {
    // Not thinned by WAKEGAIT_TEST_SCALE: with few targets the target batches are too large for
    // any far field (the test would no longer check expansions); `.ci/aarch64` skips it.
    let (segs, mut pts) = kernel_throughput_case(1500, 6000, 42);
    add_close_targets(&segs, &mut pts, 40);
    for core in [
        CoreModel::default(),
        CoreModel::None,
        CoreModel::Vatistas { radius: 0.01 },
        CoreModel::Scully { radius: 0.01 },
    ] {
        check_case("random cloud", &segs, &pts, core);
    }
}

#[test]
fn wake_sheet_meets_tolerance() {
    // 40 span stations × 200 rows of rings shed over one flapping cycle (2 Hz, 2.5 ms steps),
    // circulation varying in time and span; targets: lattice points (end points of up to four
    // segments), ring centres 1 mm above and below the sheet, and points near segments.
    let segs = wake_sheet_case(40, 200);
    let mut pts = Points::default();
    for i in (0..segs.len()).step_by(5 * target_stride()) {
        let (a, b) = (segs.a(i), segs.b(i));
        pts.push(a);
        let m = [
            0.5 * (a[0] + b[0]),
            0.5 * (a[1] + b[1]),
            0.5 * (a[2] + b[2]),
        ];
        pts.push([
            m[0] - 0.001,
            m[1] + 0.002,
            m[2] + if i % 2 == 0 { 0.001 } else { -0.001 },
        ]);
    }
    add_close_targets(&segs, &mut pts, 97 * target_stride());
    for core in [CoreModel::default(), CoreModel::None] {
        let stats = check_case("wake sheet", &segs, &pts, core);
        // At 1e-2 the tree must do well under a quarter of the direct work.
        let near = stats[0].near_interactions as f64 / (segs.len() * pts.len()) as f64;
        assert!(near < 0.25, "{core:?}: near-field share {near}");
    }
}

#[test]
fn explicit_orders_and_theta_meet_tolerance() {
    // The acceptance test bounds the error for every order at or above the tolerance's own
    // (4 at 1e-4); lower explicit orders are raised to it.
    let (segs, pts) = kernel_throughput_case(scaled_targets(600), 3000, 9);
    let core = CoreModel::default();
    let mut direct = vec![[0.0; 3]; pts.len()];
    induced_velocity(&segs, &pts, core, &mut direct);
    for order in [0, 2, 4, 6, 9, 12, 20] {
        for theta in [0.3, 0.75] {
            let prm = TreecodeParams {
                order: Some(order),
                theta: Some(theta),
                ..TreecodeParams::with_tolerance(1e-4)
            };
            let mut tree = vec![[0.0; 3]; pts.len()];
            let st = induced_velocity_treecode(&segs, &pts, core, &prm, &mut tree);
            assert_eq!((st.order, st.theta), (order.clamp(4, MAX_ORDER), theta));
            let err = max_rel_err(&tree, &direct);
            assert!(err <= 1e-4, "p = {order}, θ = {theta}: {err:e}");
        }
    }
}

#[test]
fn treecode_is_thread_count_independent() {
    let segs = wake_sheet_case(30, 100);
    let (_, pts) = kernel_throughput_case(scaled_targets(3000), 0, 3);
    let pts = Points {
        x: pts.x.iter().map(|x| -0.25 * x).collect(),
        y: pts.y.iter().map(|y| 0.34 * (y - 0.5)).collect(),
        z: pts.z.iter().map(|z| 0.1 * (z - 0.5)).collect(),
    };
    for core in [CoreModel::default(), CoreModel::None] {
        let s = Summation::Treecode(TreecodeParams::default());
        let mut par = vec![[0.0; 3]; pts.len()];
        induced_velocity_summed(&segs, &pts, core, &s, &mut par);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let mut seq = vec![[0.0; 3]; pts.len()];
        one.install(|| induced_velocity_summed(&segs, &pts, core, &s, &mut seq));
        let three = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let mut tri = vec![[0.0; 3]; pts.len()];
        three.install(|| induced_velocity_summed(&segs, &pts, core, &s, &mut tri));
        // Batches, tree and summation order do not depend on the pool: bitwise equal.
        assert_eq!(par, seq, "{core:?}");
        assert_eq!(par, tri, "{core:?}");
    }
}

#[test]
fn summation_modes_dispatch_as_documented() {
    let (segs, pts) = kernel_throughput_case(500, 2000, 1);
    let core = CoreModel::default();
    let run = |s: &Summation| {
        let mut o = vec![[0.0; 3]; pts.len()];
        induced_velocity_summed(&segs, &pts, core, s, &mut o);
        o
    };
    let mut direct = vec![[0.0; 3]; pts.len()];
    induced_velocity(&segs, &pts, core, &mut direct);
    let tree_p = TreecodeParams::default();
    assert_eq!(run(&Summation::Direct), direct);
    let n = (segs.len() * pts.len()) as f64;
    assert_eq!(
        run(&Summation::Auto {
            thresholds: Some(AutoThresholds {
                f64_direct: n + 1.0,
                f32_direct: n + 1.0
            }),
            tree: tree_p
        }),
        direct
    );
    let tree = run(&Summation::Treecode(tree_p));
    assert_eq!(
        run(&Summation::Auto {
            thresholds: Some(AutoThresholds {
                f64_direct: n,
                f32_direct: n
            }),
            tree: tree_p
        }),
        tree
    );
    assert_ne!(
        tree, direct,
        "the treecode path should differ in round-off at least"
    );
    // Per precision: at exactly n the f64 threshold switches to the tree, the larger f32 one
    // stays direct; Direct and Treecode ignore the precision.
    let auto = Summation::Auto {
        thresholds: Some(AutoThresholds {
            f64_direct: n,
            f32_direct: 100.0 * n,
        }),
        tree: tree_p,
    };
    assert_eq!(
        auto.tree_for(segs.len(), pts.len(), Precision::F64),
        Some(tree_p)
    );
    assert_eq!(auto.tree_for(segs.len(), pts.len(), Precision::F32), None);
    for precision in [Precision::F64, Precision::F32] {
        assert_eq!(
            Summation::Direct.tree_for(segs.len(), pts.len(), precision),
            None
        );
        assert_eq!(
            Summation::Treecode(tree_p).tree_for(1, 1, precision),
            Some(tree_p)
        );
    }
    // Not a usable tolerance → direct summation.
    for tol in [f64::NAN, 0.0, -1.0, 1e-13] {
        assert_eq!(
            run(&Summation::Treecode(TreecodeParams::with_tolerance(tol))),
            direct,
            "{tol}"
        );
    }
    // The default is Auto with the path's thresholds and default tree parameters.
    match Summation::default() {
        Summation::Auto { thresholds, tree } => {
            assert_eq!(thresholds, None);
            assert_eq!(tree, TreecodeParams::default());
            assert_eq!(tree.tolerance, 1e-4);
        }
        other => panic!("default summation is {other:?}"),
    }
}

#[test]
fn degenerate_inputs() {
    let prm = TreecodeParams::default();
    let core = CoreModel::default();
    // No segments: zero velocity.
    let (_, pts) = kernel_throughput_case(20, 0, 2);
    let mut out = vec![[1.0; 3]; pts.len()];
    induced_velocity_treecode(&Segments::default(), &pts, core, &prm, &mut out);
    assert!(out.iter().all(|u| *u == [0.0; 3]));
    // No targets.
    let (segs, _) = kernel_throughput_case(0, 100, 2);
    induced_velocity_treecode(&segs, &Points::default(), core, &prm, &mut []);
    // Many identical and zero-length segments (a degenerate tree), leaf size 0 taken as 1.
    let mut same = Segments::default();
    for i in 0..3000 {
        if i % 3 == 0 {
            same.push([0.5; 3], [0.5; 3], 1.0);
        } else {
            same.push([0.4, 0.5, 0.5], [0.6, 0.5, 0.5], 1e-3);
        }
    }
    let (_, pts) = kernel_throughput_case(200, 0, 5);
    let mut direct = vec![[0.0; 3]; pts.len()];
    induced_velocity(&same, &pts, core, &mut direct);
    for leaf_size in [0, 1, 32] {
        let mut tree = vec![[0.0; 3]; pts.len()];
        induced_velocity_treecode(
            &same,
            &pts,
            core,
            &TreecodeParams { leaf_size, ..prm },
            &mut tree,
        );
        let e = max_rel_err(&tree, &direct);
        assert!(e <= prm.tolerance, "leaf size {leaf_size}: {e:e}");
    }
    // Non-finite coordinates must not panic (garbage in, garbage out for those targets).
    let mut bad = segs.clone();
    bad.ax[3] = f64::NAN;
    bad.by[7] = f64::INFINITY;
    let mut bp = pts.clone();
    bp.x[0] = f64::NAN;
    let mut out = vec![[0.0; 3]; bp.len()];
    induced_velocity_treecode(&bad, &bp, core, &prm, &mut out);
}

#[test]
fn work_grows_like_n_log_n() {
    // The same 2000 targets for each wake; segments grow 16× (N ≈ 4k → 64k). Direct work
    // per target grows 16×; a treecode's grows like log N (ratio 16/12 ≈ 1.3) plus the
    // near field, which is constant for a fixed lattice spacing. Counts, not timings.
    let work = |rows: usize, core: CoreModel| {
        let segs = wake_sheet_case(41, rows);
        // Targets fixed in space: 2000 points over the youngest 25 rows (x ∈ [−62.5, 0] mm),
        // so their density, and the near field per target, does not change with the wake length.
        let (_, raw) = kernel_throughput_case(2000, 0, 17);
        let pts = Points {
            x: raw.x.iter().map(|x| -0.0625 * x).collect(),
            y: raw.y.iter().map(|y| 0.34 * (y - 0.5)).collect(),
            z: raw.z.iter().map(|z| 0.06 * (z - 0.5)).collect(),
        };
        let mut out = vec![[0.0; 3]; pts.len()];
        let st = induced_velocity_treecode(&segs, &pts, core, &TreecodeParams::default(), &mut out);
        // One far-field evaluation (order 4) costs about as much as 20 direct interactions.
        (st.near_interactions as f64 + 20.0 * st.far_evaluations as f64) / pts.len() as f64
    };
    for core in [CoreModel::None, CoreModel::default()] {
        let (w1, w2) = (work(25, core), work(400, core));
        assert!(
            w2 / w1 < 4.0,
            "{core:?}: work per target {w1} → {w2} for 16× the segments"
        );
    }
}

/// Calibration aid (not a check): errors, work counters and times for leaf sizes and orders
/// on the wake sheet. Run with `cargo test --release --test treecode -- --ignored --nocapture`.
#[test]
#[ignore]
fn calibration_table() {
    let segs = wake_sheet_case(41, 400);
    let mut pts = Points::default();
    for i in (0..segs.len()).step_by(4) {
        let a = segs.a(i);
        pts.push([a[0] + 0.001, a[1], a[2] + 0.002]);
    }
    for core in [CoreModel::default(), CoreModel::None] {
        let mut direct = vec![[0.0; 3]; pts.len()];
        let t = std::time::Instant::now();
        induced_velocity(&segs, &pts, core, &mut direct);
        println!(
            "{core:?}: {} segments × {} targets, direct {:?}",
            segs.len(),
            pts.len(),
            t.elapsed()
        );
        for tol in [1e-2, 1e-4, 1e-6] {
            for leaf_size in [32] {
                for order in [None, Some(2), Some(8)] {
                    let prm = TreecodeParams {
                        leaf_size,
                        order,
                        ..TreecodeParams::with_tolerance(tol)
                    };
                    let mut tree = vec![[0.0; 3]; pts.len()];
                    let t = std::time::Instant::now();
                    let st = induced_velocity_treecode(&segs, &pts, core, &prm, &mut tree);
                    println!(
                        "tol {tol:.0e} leaf {leaf_size} p {} err/tol {:.3} time {:?} far/target {} near/target {}",
                        st.order,
                        max_rel_err(&tree, &direct) / tol,
                        t.elapsed(),
                        st.far_evaluations / pts.len(),
                        st.near_interactions / pts.len()
                    );
                }
            }
        }
    }
}
