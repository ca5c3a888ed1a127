//! Roll-up of the near wake (`wakegait_core::wake::rollup`, DESIGN.md §6).
//!
//! Case: the paper's flight condition (0.34 m span, 0.15 m chord, U = 1 m/s, f = 2 Hz), the
//! three-axes gait, a free wake at the default core growth (constant δ = 500), 16 elements,
//! 40 steps per cycle, 2 cycles, rows rolled up at τ_c = T/4. Checked:
//! - Kelvin: every point of the lattice (wing + near wake + rolled-up filaments) balances
//!   (Σ Γ in = Σ Γ out) to round-off, and each row's node circulations sum to its total
//!   trailed circulation (zero) — exact by construction, so the tolerance is round-off;
//! - impulse: consolidation changes the wake's linear impulse ½ Σ Γ a × b by a measured,
//!   pinned fraction;
//! - sign changes of dΓ/ds give separate vortices of opposite sign;
//! - a mirror-symmetric case stays mirror-symmetric through the roll-up.

mod common;

use std::collections::HashMap;
use wakegait_core::biot_savart::Segments;
use wakegait_core::geometry::Planform;
use wakegait_core::kinematics::Morphing;
use wakegait_core::simulation::{CaseParams, simulate};
use wakegait_core::wake::rollup::{Rollup, VortexKind, consolidate_row, filament_impulse};
use wakegait_core::wake::{BoundLattice, Wake, WakeMode};

fn case(rollup: Option<f64>) -> CaseParams {
    let mut c = common::paper_case(
        Morphing::ThreeAxes(wakegait_core::kinematics::presets::three_axes()),
        Planform::Rectangular,
        16,
        40,
        2,
    );
    c.wake.mode = WakeMode::Free;
    c.wake.rollup = rollup.map(|cycles| Rollup { age: cycles * 0.5 });
    c
}

/// Largest |Σ Γ| over the distinct points of `segs` (in minus out), and the largest |Γ|.
fn worst_imbalance(segs: &Segments) -> (f64, f64) {
    let key = |p: [f64; 3]| p.map(f64::to_bits);
    let mut net: HashMap<[u64; 3], f64> = HashMap::new();
    let mut gmax = 0.0f64;
    for i in 0..segs.len() {
        *net.entry(key(segs.a(i))).or_default() -= segs.gamma[i];
        *net.entry(key(segs.b(i))).or_default() += segs.gamma[i];
        gmax = gmax.max(segs.gamma[i].abs());
    }
    (net.values().fold(0.0f64, |a, b| a.max(b.abs())), gmax)
}

#[test]
fn rolled_up_wake_balances_at_every_node_and_keeps_its_circulation() {
    let c = case(Some(0.25));
    let r = simulate(&c, &mut |_| {}).unwrap();
    let w = &r.final_wake;
    assert!(
        w.rolled_rows() > 40,
        "most rows rolled up: {}",
        w.rolled_rows()
    );
    let bound = BoundLattice {
        quarter_chord: &r.final_wing.edge_quarter_chord,
        gamma: &r.records.last().unwrap().gamma,
    };
    let mut segs = Segments::default();
    w.segments(Some(&bound), &mut segs);
    let (worst, gmax) = worst_imbalance(&segs);
    // Round-off of sums of a few ring differences.
    assert!(worst < 1e-13 * gmax.max(1.0), "node imbalance {worst:e}");
    // Far fewer segments than the lattice would have.
    let lattice_segments = w.rows() * (2 * 16 + 1);
    assert!(segs.len() < lattice_segments / 2, "{} segments", segs.len());
    for row in 0..w.rolled_rows() {
        let nodes = w.row_nodes(row).unwrap();
        let total: f64 = nodes.nodes.iter().map(|n| n.gamma).sum();
        let scale: f64 = w
            .row_circulation(row)
            .iter()
            .fold(0.0, |a, g| a.max(g.abs()));
        // Σ_j d_j = Γ_(−1) − Γ_n = 0: round-off of the run sums.
        assert!(
            total.abs() < 1e-13 * scale.max(1e-3),
            "row {row}: {total:e}"
        );
        assert_eq!(nodes.owner.len(), w.columns);
        assert_eq!(nodes.nodes[0].kind, VortexKind::Tip);
    }
}

/// Relative change of the whole wake's impulse when every row but the 10 youngest (T/4) of
/// the final wake of a run without roll-up is consolidated afterwards.
fn impulse_change(mode: WakeMode) -> f64 {
    let mut c = case(None);
    c.wake.mode = mode;
    let r = simulate(&c, &mut |_| {}).unwrap();
    let w0 = r.final_wake.clone();
    let mut w = w0.clone();
    while w.rolled_rows() + 10 < w.rows() {
        w.consolidate_next(true);
    }
    let (mut s0, mut s1) = (Segments::default(), Segments::default());
    w0.segments(None, &mut s0);
    w.segments(None, &mut s1);
    let (i0, i1) = (filament_impulse(&s0), filament_impulse(&s1));
    (i1 - i0).norm() / i0.norm()
}

#[test]
fn consolidation_keeps_the_wake_impulse_to_the_measured_accuracy() {
    // Measured 2026-12-22 (16 elements, T/40, two cycles, the wake's lattice without the bound
    // strip, a closed system): a prescribed (flat, undistorted) wake changes by 2.2 %, the
    // residual of the strips' trailed strengths differing from the row's mean and of the shed
    // vorticity inside a run collapsing; a free wake at the default δ = 500 by 7.0 %: its
    // sheet is distorted before it rolls up, and a centroid per run does not keep the bilinear
    // Σ T b × f of a wound-up run. Physics bound for the flat wake, regression pin for the
    // free one. (At the physical δ the free wake is chaotic: 12 % on the AVX2 path, 21 % with
    // WAKEGAIT_SIMD=scalar; not pinned.)
    let flat = impulse_change(WakeMode::Prescribed);
    assert!(flat < 0.03, "prescribed wake: impulse changed by {flat:e}");
    let free = impulse_change(WakeMode::Free);
    assert!(free < 0.15, "free wake: impulse changed by {free:e}");
}

#[test]
fn opposite_signs_of_the_trailed_vorticity_are_separate_vortices() {
    // One row of 8 elements whose Γ changes sign along each half-wing: Γ = (0.1, 0.2, −0.1,
    // −0.05 | mirrored): d = Γ_(j−1) − Γ_j changes sign twice per half, so each half gets a tip
    // (d < 0), an inner (d > 0) and a root (d < 0) vortex whose circulations sum with the
    // centre's to zero.
    let mut w = Wake::new(9);
    let te: Vec<_> = (0..9)
        .map(|j| wakegait_core::kinematics::V3::new(0.0, 0.04 * j as f64 - 0.16, 0.0))
        .collect();
    let g = [0.1, 0.2, -0.1, -0.05, -0.05, -0.1, 0.2, 0.1];
    w.shed(0, &te, &g);
    let (nodes, pos) = consolidate_row(&w, 0, false);
    let kinds: Vec<_> = nodes.nodes.iter().map(|n| n.kind).collect();
    use VortexKind::*;
    assert_eq!(kinds, [Tip, Inner, Root, Centre, Root, Inner, Tip]);
    let gam: Vec<f64> = nodes.nodes.iter().map(|n| n.gamma).collect();
    // Left: d = (−0.1, −0.1 | 0.3 | −0.05); centre 0; right mirrored with opposite sign.
    let want = [-0.2, 0.3, -0.05, 0.0, 0.05, -0.3, 0.2];
    for (a, b) in gam.iter().zip(want) {
        assert!((a - b).abs() < 1e-15, "{gam:?}");
    }
    // The tip vortex sits at the circulation-weighted centroid of columns 0 and 1.
    assert!((pos[0].y - (-0.14)).abs() < 1e-15);
    // Mirror consolidation gives the same nodes.
    let (m, mpos) = consolidate_row(&w, 0, true);
    assert_eq!(m.owner, nodes.owner);
    for (a, b) in mpos.iter().zip(&pos) {
        assert!((a - b).norm() < 1e-15);
    }
}

#[test]
fn a_symmetric_run_stays_symmetric_through_the_roll_up() {
    let c = case(Some(0.25));
    assert!(c.uses_mirror_symmetry());
    let r = simulate(&c, &mut |_| {}).unwrap();
    let w = &r.final_wake;
    let n = w.columns - 1;
    for row in 0..w.rows() {
        let p = w.row(row);
        for j in 0..=n {
            let (a, b) = (p[j], p[n - j]);
            assert_eq!((a.x, a.z), (b.x, b.z), "row {row} column {j}");
            assert_eq!(a.y, -b.y, "row {row} column {j}");
        }
    }
}

/// The paper case of [`case`] at the physical core growth, with the wake time step `shed`
/// aero steps of T/100.
fn physical(shed: usize) -> wakegait_core::simulation::CaseParams {
    let mut c = common::paper_case(
        Morphing::ThreeAxes(wakegait_core::kinematics::presets::three_axes()),
        Planform::Rectangular,
        16,
        100,
        2,
    );
    c.wake.mode = WakeMode::Free;
    c.wake.core_growth = Some(wakegait_core::wake::CoreGrowth::bhagwat_leishman());
    c.wake.shed_interval = shed;
    c.wake.rollup = Some(Rollup { age: 0.25 * 0.5 });
    c
}

#[test]
fn filaments_are_the_rolled_up_part_of_the_lattice_with_its_cores() {
    use wakegait_core::wake::rollup::filament_segments;
    let c = physical(2);
    let r = simulate(&c, &mut |_| {}).unwrap();
    let w = &r.final_wake;
    let dt = c.solver.time_step;
    let time = c.solver.steps as f64 * dt;
    let (g, r0) = (c.wake.core_growth.unwrap(), c.wake.core.radius().unwrap());
    let mut fil = Segments::default();
    filament_segments(w, &c.wake, time, dt, &mut fil);
    let (mut rest, mut all) = (Segments::default(), Segments::default());
    w.segments_at_time_in(
        None,
        &g,
        r0,
        time,
        dt,
        w.rolled_rows()..usize::MAX,
        &mut rest,
    );
    w.segments_at_time(None, &g, r0, time, dt, &mut all);
    // The filaments and the rest of the lattice are exactly the lattice: same segments, same
    // strengths and cores, in order.
    assert!(!fil.is_empty() && !rest.is_empty());
    assert_eq!(fil.len() + rest.len(), all.len());
    assert_eq!(fil.core_radius.len(), fil.len());
    for i in 0..fil.len() {
        assert_eq!(fil.a(i), all.a(i));
        assert_eq!(fil.b(i), all.b(i));
        assert_eq!(fil.gamma[i], all.gamma[i]);
        assert_eq!(fil.core_radius[i], all.core_radius[i]);
        assert!(fil.core_radius[i].is_finite() && fil.core_radius[i] > 0.0);
    }
    // The filaments end on nodes: every endpoint of a filament is a rolled-up row's node.
    let nodes: Vec<_> = (0..w.rolled_rows())
        .flat_map(|k| {
            let n = w.row_nodes(k).unwrap();
            (0..n.nodes.len())
                .map(|m| n.position(w, k, m))
                .collect::<Vec<_>>()
        })
        .collect();
    for i in 0..fil.len() {
        for p in [fil.a(i), fil.b(i)] {
            let p = wakegait_core::kinematics::V3::new(p[0], p[1], p[2]);
            assert!(nodes.contains(&p), "filament {i} ends off the nodes");
        }
    }
}

#[test]
fn node_circulations_converge_under_halving_of_the_wake_time_step() {
    // Issue 18 item 5, the part that converges: the rolled-up circulations Γ_m are set by the
    // wing's Γ(t) (the wake does not feed back), so between Δt_w = T/40 and T/80 the node
    // kinds agree row by row and Γ_m agrees to the mid-interval rings' O(Δt_w²): the 1 %
    // at the default T/50 against T/100 (measured 2026-12-22: 0.8 % of the largest at 20
    // elements; 0.2 % at T/100 against T/200: second order; 1.2 % at T/40 against T/80). Node *positions* do not converge at physical viscosity
    // (docs/free-wake.md, "Round 6"): not pinned here.
    use wakegait_core::wake::rollup::matched_nodes;
    let a = simulate(&physical(2), &mut |_| {}).unwrap();
    let b = simulate(&physical(1), &mut |_| {}).unwrap();
    let (aw, bw) = (&a.final_wake, &b.final_wake);
    let since = aw.shed_step.last().unwrap() + 1 - 100;
    let (pairs, unmatched) = matched_nodes(aw, bw, since);
    assert!(pairs.len() > 40, "{} node pairs", pairs.len());
    assert!(unmatched <= 1, "{unmatched} rows split differently");
    let scale = pairs
        .iter()
        .fold(0.0f64, |m, p| m.max(p.gamma.0.abs()).max(p.gamma.1.abs()));
    let worst = pairs
        .iter()
        .fold(0.0f64, |m, p| m.max((p.gamma.0 - p.gamma.1).abs()));
    assert!(scale > 0.01, "largest node circulation {scale}");
    assert!(worst < 0.01 * scale, "ΔΓ {worst:e} of {scale}");
}

#[test]
fn vortices_group_the_nodes_of_one_kind_side_and_sign_over_consecutive_rows() {
    // `matched_vortices` (the circulation-weighted vortex centroids of the convergence study,
    // docs/free-wake.md, "Round 7"): every non-centre node with Γ_m ≠ 0 of the rolled-up rows
    // belongs to exactly one vortex; each vortex is of one sign; the tip vortex changes sign
    // over the stroke, so each side has tip vortices of both signs; a wake matched with
    // itself has identical centroids and circulations.
    use wakegait_core::wake::rollup::matched_vortices;
    let r = simulate(&case(Some(0.25)), &mut |_| {}).unwrap();
    let w = &r.final_wake;
    let steps = 0..usize::MAX;
    let v = matched_vortices(w, w, steps);
    let nodes: usize = (0..w.rolled_rows())
        .map(|row| {
            let n = w.row_nodes(row).unwrap();
            n.nodes
                .iter()
                .filter(|x| x.kind != VortexKind::Centre && x.gamma != 0.0)
                .count()
        })
        .sum();
    assert!(w.rolled_rows() > 40, "{} rolled-up rows", w.rolled_rows());
    assert_eq!(v.iter().map(|x| x.rows).sum::<usize>(), nodes);
    for x in &v {
        assert!(x.rows >= 1 && x.steps.0 <= x.steps.1);
        assert_eq!(x.centroid.0, x.centroid.1);
        assert_eq!(x.gamma.0, x.gamma.1);
        assert_eq!(x.gamma.0.signum(), x.sign, "{x:?}");
    }
    for side in [-1.0, 1.0] {
        for sign in [-1.0, 1.0] {
            assert!(
                v.iter().any(|x| x.kind == VortexKind::Tip
                    && x.sign == sign
                    && x.centroid.0.y * side > 0.0),
                "no tip vortex of sign {sign} on side {side}"
            );
        }
    }
}
