//! Validation: the vortex-ring lattice and wake motion (DESIGN.md §6, §10).

mod common;

use std::collections::HashMap;
use wakegait_core::biot_savart::{CoreModel, Points, Segments, induced_velocity};
use wakegait_core::geometry::Planform;
use wakegait_core::kinematics::{BodyParams, FourierSeries, Morphing};
use wakegait_core::simulation::{CaseParams, simulate};
use wakegait_core::treecode::Summation;
use wakegait_core::wake::{BoundLattice, WakeMode, WakeParams};

/// A flapping rigid rectangular wing with a free wake: 12 elements, 24 steps per cycle, 2 cycles.
fn flapping_case(mode: WakeMode) -> CaseParams {
    let mut c = common::paper_case(
        Morphing::Rigid {
            flap: FourierSeries::sine(30f64.to_radians()),
            pitch: FourierSeries::constant(0.0),
        },
        Planform::Rectangular,
        12,
        24,
        2,
    );
    c.body = BodyParams {
        speed: 1.0,
        pitch: 5f64.to_radians(),
        heave_amplitude: 0.0,
    };
    c.wake = WakeParams {
        mode,
        ..Default::default()
    };
    c
}

/// The paper-case three-axes armwing (c_p = 0.17 m, Λ_d = 20°) with a free wake.
fn armwing_case(elements: usize, steps_per_cycle: usize, cycles: usize) -> CaseParams {
    let mut c = common::paper_case(
        Morphing::ThreeAxes(wakegait_core::kinematics::presets::three_axes()),
        Planform::Armwing {
            proximal_chord: 0.17,
            distal_sweep: 20f64.to_radians(),
        },
        elements,
        steps_per_cycle,
        cycles,
    );
    c.wake.mode = WakeMode::Free;
    c
}

/// Wing + wake segments at the end of a run.
fn final_lattice(r: &wakegait_core::simulation::SimulationResult) -> Segments {
    let bound = BoundLattice {
        quarter_chord: &r.final_wing.edge_quarter_chord,
        gamma: &r.records.last().unwrap().gamma,
    };
    let mut segs = Segments::default();
    r.final_wake.segments(Some(&bound), &mut segs);
    segs
}

fn key(p: [f64; 3]) -> [i64; 3] {
    [
        (p[0] * 1e9).round() as i64,
        (p[1] * 1e9).round() as i64,
        (p[2] * 1e9).round() as i64,
    ]
}

#[test]
fn vortex_lines_do_not_end_at_lattice_nodes() {
    // Kelvin/Helmholtz on the lattice: at every node the circulation flowing in equals the
    // circulation flowing out (each merged edge is the difference of its two rings, so the
    // ring sums telescope). Tolerance: round-off of a handful of additions, 1e-12 of max |Γ|.
    // Also with a wake time step of 3 steps, ending between sheds (step 47, last row shed at
    // 45): the bound ring then reaches back from the quarter chord to that row.
    // Every case here is on Aerobat's mount: the body elements bridge the 38 mm gap between the
    // wing roots (DESIGN.md §3), so the balance also holds at the root nodes; the three-axes
    // armwing feathers its roots out of the symmetry plane.
    let mut between = flapping_case(WakeMode::Free);
    between.wake.shed_interval = 3;
    between.solver.steps = 47;
    for case in [
        flapping_case(WakeMode::Free),
        between,
        armwing_case(12, 24, 2),
    ] {
        let r = simulate(&case, &mut |_| {}).unwrap();
        assert!(r.wing.root_gap > 0.03, "a body gap");
        check_node_balance(&final_lattice(&r));
    }
}

fn check_node_balance(segs: &Segments) {
    let mut balance: HashMap<[i64; 3], f64> = HashMap::new();
    let mut scale: f64 = 0.0;
    for s in 0..segs.len() {
        *balance
            .entry(key([segs.ax[s], segs.ay[s], segs.az[s]]))
            .or_default() -= segs.gamma[s];
        *balance
            .entry(key([segs.bx[s], segs.by[s], segs.bz[s]]))
            .or_default() += segs.gamma[s];
        scale = scale.max(segs.gamma[s].abs());
    }
    assert!(scale > 0.0);
    for (node, b) in balance {
        assert!(
            b.abs() < 1e-12 * scale,
            "node {node:?}: net circulation {b:e}"
        );
    }
}

#[test]
fn merged_edges_equal_the_sum_of_individual_rings() {
    // The merged lattice and the same rings summed one by one (4 segments each) induce the same
    // velocity: 1e-12 relative (round-off of the two summation orders).
    let r = simulate(&flapping_case(WakeMode::Prescribed), &mut |_| {}).unwrap();
    let w = &r.final_wake;
    let mut merged = Segments::default();
    w.segments(None, &mut merged);
    let mut rings = Segments::default();
    let n = w.columns - 1;
    for k in 1..w.rows() {
        let (back, front) = (w.row(k - 1), w.row(k));
        for i in 0..n {
            let g = w.ring_gamma(k, i);
            let c = [front[i + 1], front[i], back[i], back[i + 1]];
            for e in 0..4 {
                let (a, b) = (c[e], c[(e + 1) % 4]);
                rings.push([a.x, a.y, a.z], [b.x, b.y, b.z], g);
            }
        }
    }
    let mut targets = Points::default();
    for k in 0..40 {
        let t = k as f64 / 40.0;
        targets.push([0.5 - 1.0 * t, 0.3 * (t * 7.0).sin(), 0.05 * (t * 3.0).cos()]);
    }
    let core = CoreModel::LambOseen { radius: 0.01 };
    let (mut u1, mut u2) = (vec![[0.0; 3]; 40], vec![[0.0; 3]; 40]);
    induced_velocity(&merged, &targets, core, &mut u1);
    induced_velocity(&rings, &targets, core, &mut u2);
    let scale = u2
        .iter()
        .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
        .fold(0.0, f64::max);
    assert!(scale > 0.0);
    for (a, b) in u1.iter().zip(&u2) {
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() < 1e-12 * scale);
        }
    }
    // Shared edges are merged: R·n spanwise + (R − 1)(n + 1) streamwise segments at most,
    // against 4 per ring.
    assert!(merged.len() <= w.rows() * n + (w.rows() - 1) * (n + 1));
    assert!(merged.len() < rings.len() * 6 / 10);
}

#[test]
fn induced_field_is_divergence_free() {
    // Central differences (h = 2 mm, 5 core radii from any segment is not guaranteed, so use the
    // O(h²) truncation bound): |∇·u| h / |u| below 1e-3 at points away from the sheet.
    let r = simulate(&flapping_case(WakeMode::Free), &mut |_| {}).unwrap();
    let segs = final_lattice(&r);
    let core = CoreModel::LambOseen { radius: 0.01 };
    let h = 2e-3;
    let x0 = r.final_wing.body_position;
    for k in 0..12 {
        let p = [
            x0.x - 0.1 - 0.05 * k as f64,
            0.04 * (k as f64 - 6.0),
            0.15 + 0.01 * k as f64,
        ];
        let mut pts = Points::default();
        for d in 0..3 {
            for s in [-1.0, 1.0] {
                let mut q = p;
                q[d] += s * h;
                pts.push(q);
            }
        }
        pts.push(p);
        let mut u = vec![[0.0; 3]; 7];
        induced_velocity(&segs, &pts, core, &mut u);
        let div = (u[1][0] - u[0][0] + u[3][1] - u[2][1] + u[5][2] - u[4][2]) / (2.0 * h);
        let mag = (u[6][0].powi(2) + u[6][1].powi(2) + u[6][2].powi(2)).sqrt();
        assert!(
            div.abs() * h < 1e-3 * mag + 1e-12,
            "point {p:?}: div {div:e}, |u| {mag:e}"
        );
    }
}

#[test]
fn steady_wing_in_prescribed_mode_sheds_rows_u_dt_apart_with_the_bound_circulation() {
    let mut c = common::rigid_case(Planform::Rectangular, 0.6, 0.1, 4f64.to_radians());
    c.wake = WakeParams {
        mode: WakeMode::Prescribed,
        ..Default::default()
    };
    c.solver.time_step = 0.004;
    c.solver.steps = 50;
    let r = simulate(&c, &mut |_| {}).unwrap();
    let w = &r.final_wake;
    assert_eq!(w.rows(), 51);
    let u_dt = 1.0 * 0.004;
    for k in 1..w.rows() {
        for j in 0..w.columns {
            let d = w.row(k)[j] - w.row(k - 1)[j];
            // The body pitch is constant, so the trailing edge moves exactly U Δt along x.
            assert!(
                (d.x - u_dt).abs() < 1e-12 && d.y.abs() < 1e-12 && d.z.abs() < 1e-12,
                "row {k} col {j}: {d:?}"
            );
        }
        // Each row carries the bound circulation of its shedding step.
        for i in 0..w.columns - 1 {
            assert_eq!(w.row_circulation(k)[i], r.records[k].gamma[i]);
        }
    }
}

#[test]
fn free_wake_behind_a_lifting_wing_moves_down() {
    let mut c = common::rigid_case(Planform::Rectangular, 0.6, 0.1, 6f64.to_radians());
    c.wake = WakeParams {
        mode: WakeMode::Free,
        ..Default::default()
    };
    c.solver.time_step = 0.005;
    c.solver.steps = 80;
    let free = simulate(&c, &mut |_| {}).unwrap();
    c.wake.mode = WakeMode::Prescribed;
    let fixed = simulate(&c, &mut |_| {}).unwrap();
    // Mid-span points between the starting vortex (row 0, whose roll-up lifts its neighbours)
    // and the wing: downwash of the bound and starting vortices moves them below where they
    // were shed.
    let mid = free.final_wake.columns / 2;
    for k in 15..75 {
        let dz = free.final_wake.row(k)[mid].z - fixed.final_wake.row(k)[mid].z;
        assert!(dz < 0.0, "row {k}: Δz = {dz}");
    }
    // Tip vortices roll up: the tip points move inboard.
    let tip = free.final_wake.row(10)[0].y - fixed.final_wake.row(10)[0].y;
    assert!(tip > 0.0, "right tip moves towards +y (inboard): {tip}");
}

#[test]
fn free_wake_does_not_depend_on_thread_count() {
    // Direct and tree summation are fixed-order sums per target: 1e-12 relative.
    use wakegait_core::wake::Precision;
    for (summation, precision) in [
        (Summation::Direct, Precision::F64),
        (Summation::default(), Precision::F64),
        (Summation::Direct, Precision::F32),
    ] {
        let mut c = flapping_case(WakeMode::Free);
        c.wake.summation = summation;
        c.wake.precision = precision;
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let a = one.install(|| simulate(&c, &mut |_| {}).unwrap());
        let b = simulate(&c, &mut |_| {}).unwrap();
        for (p, q) in a.final_wake.points.iter().zip(&b.final_wake.points) {
            assert!((p - q).norm() <= 1e-12 * p.norm().max(1.0));
        }
    }
}

#[test]
fn frozen_rows_stop_moving_and_dropped_rows_disappear() {
    use wakegait_core::wake::AgeLimit;
    let mut c = flapping_case(WakeMode::Free);
    c.wake.age_limit = Some(AgeLimit::Freeze { max_age_steps: 12 });
    let r = simulate(&c, &mut |_| {}).unwrap();
    let free = simulate(&flapping_case(WakeMode::Free), &mut |_| {}).unwrap();
    let prescribed = simulate(&flapping_case(WakeMode::Prescribed), &mut |_| {}).unwrap();
    let w = &r.final_wake;
    // The oldest row moved during its first 12 steps only: it differs from both the prescribed
    // (never moved) and the fully free (moved every step) wake.
    let (a, b, p) = (
        w.row(0)[3],
        free.final_wake.row(0)[3],
        prescribed.final_wake.row(0)[3],
    );
    assert!((a - p).norm() > 1e-6 && (a - b).norm() > 1e-6);
    // The newest rows (younger than the age limit) are not frozen: all three differ from the
    // prescribed wake the same way until the first freeze matters (first 12 steps identical).
    let last = w.rows() - 1;
    assert_eq!(
        w.row(last)[3],
        prescribed.final_wake.row(last)[3],
        "the row shed this step has not moved"
    );
    c.wake.age_limit = Some(AgeLimit::Drop { max_age_steps: 12 });
    let d = simulate(&c, &mut |_| {}).unwrap();
    assert_eq!(
        d.final_wake.rows(),
        13,
        "rows older than 12 steps are dropped"
    );
}

#[test]
fn mirror_symmetry_gives_the_full_evaluation_and_a_mirrored_wake() {
    use wakegait_core::wake::Symmetry;
    // The three-axes armwing (sweep, pitch and fold) with its free wake: mirroring the induced
    // velocity of columns 0..=n/2 must reproduce the full evaluation. The full evaluation is
    // symmetric only up to round-off, and the free lattice wake amplifies that asymmetry
    // (measured max |y_j + y_{n−j}| of the full run: 2e-16 m after 8 steps, 3e-14 after 16,
    // 4e-12 after 24, 7e-10 after 32, 4e-4 after 48 — the grid-scale instability of the
    // vortex sheet, docs/free-wake.md), so the comparison is made after 16 steps with
    // a tolerance of 1e-12 m (40× the measured asymmetry).
    let mut c = armwing_case(12, 24, 2);
    c.solver.steps = 16;
    c.wake.mode = WakeMode::Free;
    // f64 sums: the comparison is at f64 round-off (the default f32 sums differ by ~3e-9 m).
    c.wake.precision = wakegait_core::wake::Precision::F64;
    assert!(c.uses_mirror_symmetry());
    let mirrored = simulate(&c, &mut |_| {}).unwrap();
    c.wake.symmetry = Symmetry::Off;
    assert!(!c.uses_mirror_symmetry());
    let full = simulate(&c, &mut |_| {}).unwrap();
    let mut worst = 0.0f64;
    for (p, q) in mirrored
        .final_wake
        .points
        .iter()
        .zip(&full.final_wake.points)
    {
        worst = worst.max((p - q).norm());
    }
    assert!(worst < 1e-12, "mirrored vs full wake: {worst:e} m");
    // The mirrored wake is symmetric: column j is the image of column n − j.
    let w = &mirrored.final_wake;
    let n = w.columns - 1;
    for k in 0..w.rows() {
        let row = w.row(k);
        for j in 0..=n {
            let (a, b) = (row[j], row[n - j]);
            assert!(
                (a.x - b.x).abs() < 1e-12 && (a.y + b.y).abs() < 1e-12 && (a.z - b.z).abs() < 1e-12,
                "row {k} col {j}: {a:?} vs {b:?}"
            );
        }
    }
    // A gait that drives the wings differently is never mirrored.
    let mut asym = c.clone();
    asym.wake.symmetry = Symmetry::Auto;
    asym.gait.left = Morphing::Rigid {
        flap: FourierSeries::sine(30f64.to_radians()),
        pitch: FourierSeries::constant(0.0),
    };
    assert!(!asym.uses_mirror_symmetry());
}

#[test]
fn snapshots_reuse_their_velocities_without_changing_the_wake() {
    // A snapshot's wake velocities are reused by the next wake step: the wake must be
    // bitwise the one of a run without snapshots.
    let mut c = flapping_case(WakeMode::Free);
    let plain = simulate(&c, &mut |_| {}).unwrap();
    c.snapshot_steps = (0..=c.solver.steps).collect();
    let snap = simulate(&c, &mut |_| {}).unwrap();
    assert_eq!(plain.final_wake.points, snap.final_wake.points);
    assert_eq!(snap.snapshots.len(), c.solver.steps + 1);
}

#[test]
fn a_coarser_wake_time_step_sheds_every_kth_row_of_the_fine_wake() {
    // Prescribed: the wake with shed_interval = 3 is exactly the rows of the every-step wake
    // shed at steps 0, 3, 6, … (same trailing-edge points, same Γ), so W has a third of the rows.
    let fine = simulate(&flapping_case(WakeMode::Prescribed), &mut |_| {}).unwrap();
    let mut c = flapping_case(WakeMode::Prescribed);
    c.wake.shed_interval = 3;
    let coarse = simulate(&c, &mut |_| {}).unwrap();
    let (f, w) = (&fine.final_wake, &coarse.final_wake);
    assert_eq!(w.rows(), c.solver.steps / 3 + 1);
    for r in 0..w.rows() {
        assert_eq!(w.shed_step[r], 3 * r);
        assert_eq!(w.row(r), f.row(3 * r));
        assert_eq!(w.row_circulation(r), f.row_circulation(3 * r));
    }
    let spc = 24;
    let structure = |r: &wakegait_core::simulation::SimulationResult| {
        wakegait_core::wake::WakeStructure::from_wake(
            &r.final_wake,
            &r.final_wing.body_position,
            spc,
        )
    };
    assert_eq!(structure(&fine).rows, spc);
    assert_eq!(structure(&coarse).rows, spc / 3);
}

#[test]
fn free_wake_converges_with_the_wake_time_step() {
    // The three-axes armwing, 20 elements, one cycle at 80 aero steps, with a core radius of
    // 0.04 m (≈ 0.27 c̄): rows of the free wake younger than half a cycle, shed at the same
    // steps, compared with the wake of Δt_w = Δt. Measured max differences: Δt_w = 2Δt 5.8 mm,
    // 4Δt 17 mm (ratio 3: first order, set by the Euler first step of each new point).
    // Asserted: the error falls by at least 2 per halving and stays below 8 mm (r_c/5). With
    // the 0.01 m core of DESIGN.md and no core growth the same comparison does not settle
    // (docs/free-wake.md, "Convergence").
    let case = |k: usize| {
        let mut c = armwing_case(20, 80, 1);
        c.wake.mode = WakeMode::Free;
        c.wake.core = CoreModel::LambOseen { radius: 0.04 };
        c.wake.shed_interval = k;
        simulate(&c, &mut |_| {}).unwrap().final_wake
    };
    let reference = case(1);
    let error = |k: usize| {
        let w = case(k);
        let mut worst = 0.0f64;
        for r in 0..w.rows() {
            if w.shed_step[r] < 40 {
                continue;
            }
            let fine = reference.row(w.shed_step[r]);
            for (p, q) in w.row(r).iter().zip(fine) {
                worst = worst.max((p - q).norm());
            }
        }
        worst
    };
    let (e2, e4) = (error(2), error(4));
    assert!(e2 < 8e-3, "Δt_w = 2Δt: {e2} m");
    assert!(
        e2 < 0.5 * e4,
        "no convergence: {e2} m (2Δt) vs {e4} m (4Δt)"
    );
}

#[test]
fn single_precision_sums_move_the_wake_like_double_precision() {
    use wakegait_core::wake::Precision;
    // The three-axes armwing's free wake after 16 steps (before the grid-scale instability
    // amplifies differences, see `mirror_symmetry_gives_the_full_evaluation_and_a_mirrored_wake`)
    // with f32 and f64 direct sums. The f32 kernel's velocity error is ≈ 1e-6 of the largest
    // velocity (≈ 1 m/s here), so over 16 steps of 1/48 s a point moves ≲ 16 · 1e-6 · 1/48
    // ≈ 3e-7 m differently; measured worst difference 1.3e-6 m (the young sheet already
    // amplifies differences a few times). Tolerance 1e-5 m (1e-3 of the core radius).
    let mut c = armwing_case(12, 24, 1);
    c.solver.steps = 16;
    c.wake.mode = WakeMode::Free;
    c.wake.summation = Summation::Direct;
    c.wake.precision = Precision::F64;
    let double = simulate(&c, &mut |_| {}).unwrap();
    c.wake.precision = Precision::F32;
    let single = simulate(&c, &mut |_| {}).unwrap();
    let mut worst = 0.0f64;
    for (p, q) in single
        .final_wake
        .points
        .iter()
        .zip(&double.final_wake.points)
    {
        worst = worst.max((p - q).norm());
    }
    assert!(worst > 0.0 && worst < 1e-5, "f32 vs f64 wake: {worst:e} m");
}
