//! Validation: per-segment core radii and viscous core growth (DESIGN.md §6).

mod common;

use wakegait_core::biot_savart::{CoreModel, Points, induced_velocity, induced_velocity_f32};
use wakegait_core::fixtures::SplitMix64;
use wakegait_core::fixtures::wake_sheet_case;
use wakegait_core::geometry::Planform;
use wakegait_core::kinematics::Morphing;
use wakegait_core::simulation::simulate;
use wakegait_core::treecode::{TreecodeParams, induced_velocity_treecode};
use wakegait_core::wake::{BoundLattice, CoreGrowth, CoreGrowthLaw, WakeMode};

fn max_abs(u: &[[f64; 3]]) -> f64 {
    u.iter()
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .fold(0.0, f64::max)
}

fn max_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max)
}

/// Targets at the sheet's nodes, shifted off them by a fraction of a core radius.
fn sheet_targets(segs: &wakegait_core::biot_savart::Segments) -> Points {
    let mut pts = Points::default();
    for s in 0..segs.len() {
        pts.push([segs.ax[s], segs.ay[s] + 0.003, segs.az[s] - 0.002]);
    }
    pts
}

#[test]
fn per_segment_radius_equal_to_the_model_radius_changes_nothing() {
    // The per-segment constant k = 1/(ℓ² r_c²) is computed from the same numbers, so the f64
    // and f32 kernels must give bitwise the same result.
    let mut segs = wake_sheet_case(21, 40);
    let pts = sheet_targets(&segs);
    for core in [
        CoreModel::LambOseen { radius: 0.01 },
        CoreModel::Vatistas { radius: 0.01 },
        CoreModel::Scully { radius: 0.01 },
    ] {
        let mut plain = vec![[0.0; 3]; pts.len()];
        let mut per = vec![[0.0; 3]; pts.len()];
        segs.core_radius.clear();
        induced_velocity(&segs, &pts, core, &mut plain);
        segs.core_radius = vec![0.01; segs.len()];
        let other = core.with_radius(0.5);
        induced_velocity(&segs, &pts, other, &mut per);
        assert_eq!(plain, per, "{core:?}");
        segs.core_radius.clear();
        induced_velocity_f32(&segs, &pts, core, &mut plain);
        segs.core_radius = vec![0.01; segs.len()];
        induced_velocity_f32(&segs, &pts, other, &mut per);
        assert_eq!(plain, per, "f32 {core:?}");
    }
}

#[test]
fn mixed_core_radii_treecode_and_f32_agree_with_direct_summation() {
    // Radii 0.005–0.04 m on a flapping sheet, targets near the nodes. Treecode: its contract,
    // max error ≤ tol · max|u| (here tol = 1e-4; the regularization bound uses the largest
    // radius, which is conservative). f32: ≈ 1e-6 of max|u| on this sheet with one radius
    // (tests/biot_savart_f32.rs); 2e-5 allows for the smaller cores' larger gradients.
    let mut segs = wake_sheet_case(41, 100);
    let mut rng = SplitMix64::new(11);
    segs.core_radius = (0..segs.len()).map(|_| rng.uniform(0.005, 0.04)).collect();
    let pts = sheet_targets(&segs);
    let core = CoreModel::LambOseen { radius: 0.01 };
    let mut direct = vec![[0.0; 3]; pts.len()];
    induced_velocity(&segs, &pts, core, &mut direct);
    let scale = max_abs(&direct);
    let mut tree = vec![[0.0; 3]; pts.len()];
    let tol = 1e-4;
    let stats = induced_velocity_treecode(
        &segs,
        &pts,
        core,
        &TreecodeParams::with_tolerance(tol),
        &mut tree,
    );
    assert!(stats.far_evaluations > 0, "the tree must use expansions");
    let err = max_diff(&tree, &direct) / scale;
    assert!(err <= tol, "treecode error {err:e} of max |u|");
    let mut single = vec![[0.0; 3]; pts.len()];
    induced_velocity_f32(&segs, &pts, core, &mut single);
    let err = max_diff(&single, &direct) / scale;
    assert!(err <= 2e-5, "f32 error {err:e} of max |u|");
    // The radii matter: one common radius gives a different field.
    let mut common_core = vec![[0.0; 3]; pts.len()];
    segs.core_radius.clear();
    induced_velocity(&segs, &pts, core, &mut common_core);
    assert!(max_diff(&common_core, &direct) > 1e-3 * scale);
}

#[test]
fn segment_cores_grow_with_their_age() {
    // A prescribed wake (rows stay put): spanwise edges of row k have the age of row k,
    // streamwise edges the mean age of their two rows, the bound vortex age 0; each radius is
    // σ² = σ0² + 4δν·age (the law of the kernel's Gaussian core, DESIGN.md §6: not OLAF's
    // peak-radius form with α = 1.25643, which grows σ 1.26× too fast), compared to round-off.
    let c = common::rigid_flapping_prescribed_case();
    let r = simulate(&c, &mut |_| {}).unwrap();
    let w = &r.final_wake;
    let growth = CoreGrowth::constant(40.0);
    let bound = BoundLattice {
        quarter_chord: &r.final_wing.edge_quarter_chord,
        gamma: &r.records.last().unwrap().gamma,
    };
    let (r0, step, dt) = (0.01, c.solver.steps, c.solver.time_step);
    let mut segs = Default::default();
    w.segments_with_core_growth(Some(&bound), &growth, r0, step, dt, &mut segs);
    let mut plain = Default::default();
    w.segments(Some(&bound), &mut plain);
    assert_eq!(
        segs.gamma, plain.gamma,
        "the same segments, in the same order"
    );
    assert_eq!(segs.core_radius.len(), segs.len());
    let expected = |age: f64| (r0 * r0 + 4.0 * 40.0 * 1.5e-5 * age).sqrt();
    // Age of each end point: found by position (wake rows, or the quarter chord: age 0).
    let key = |p: [f64; 3]| p.map(|x| (x * 1e9).round() as i64);
    let mut age_of = std::collections::HashMap::new();
    for q in &r.final_wing.edge_quarter_chord {
        age_of.insert(key([q.x, q.y, q.z]), 0.0);
    }
    for k in 0..w.rows() {
        let age = (step - w.shed_step[k]) as f64 * dt;
        for q in w.row(k) {
            age_of.entry(key([q.x, q.y, q.z])).or_insert(age);
        }
    }
    let (mut spanwise, mut streamwise) = (0, 0);
    for i in 0..segs.len() {
        let (a, b) = (age_of[&key(segs.a(i))], age_of[&key(segs.b(i))]);
        // Spanwise edges join points of one row (same age); streamwise edges two rows.
        if a == b {
            spanwise += 1;
        } else {
            streamwise += 1;
        }
        let want = expected(0.5 * (a + b));
        assert!(
            (segs.core_radius[i] - want).abs() < 1e-15,
            "segment {i}: r_c {} vs {want} (ages {a}, {b})",
            segs.core_radius[i]
        );
    }
    assert!(spanwise > 0 && streamwise > 0);
}

#[test]
fn core_growth_changes_the_free_wake_and_keeps_it_finite() {
    let mut c = common::paper_case(
        Morphing::ThreeAxes(wakegait_core::kinematics::presets::three_axes()),
        Planform::Rectangular,
        12,
        24,
        2,
    );
    c.wake.mode = WakeMode::Free;
    c.wake.core_growth = None;
    let plain = simulate(&c, &mut |_| {}).unwrap();
    c.wake.core_growth = Some(CoreGrowth::constant(40.0));
    let grown = simulate(&c, &mut |_| {}).unwrap();
    let mut worst = 0.0f64;
    for (p, q) in grown.final_wake.points.iter().zip(&plain.final_wake.points) {
        assert!(p.iter().all(|x| x.is_finite()));
        worst = worst.max((p - q).norm());
    }
    // The core of a two-cycle-old row grows from 1 cm to ≈ 5 cm: its motion differs by far
    // more than round-off (measured ≫ 1 mm).
    assert!(worst > 1e-3, "core growth had no effect: {worst:e} m");
}

#[test]
fn bhagwat_leishman_grows_each_segment_with_its_own_circulation() {
    // δ = 1 + a₁|Γ|/ν per segment (Bhagwat & Leishman 2002), σ² = σ0² + 4δν·age: in a
    // prescribed wake every segment keeps its length at shedding (ℓ/ℓ₀ = 1 exactly: the same
    // points give the same length), so the strain correction is inert and each radius must
    // equal the closed form to round-off.
    let c = common::rigid_flapping_prescribed_case();
    let r = simulate(&c, &mut |_| {}).unwrap();
    let w = &r.final_wake;
    let growth = CoreGrowth::bhagwat_leishman();
    let CoreGrowthLaw::BhagwatLeishman { a1 } = growth.law else {
        panic!("CoreGrowth::bhagwat_leishman is Bhagwat–Leishman");
    };
    assert_eq!(a1, 6.5e-5);
    let (r0, step, dt) = (0.01, c.solver.steps, c.solver.time_step);
    let mut segs = Default::default();
    w.segments_with_core_growth(None, &growth, r0, step, dt, &mut segs);
    let nu = growth.kinematic_viscosity;
    let key = |p: [f64; 3]| p.map(|x| (x * 1e9).round() as i64);
    let mut age_of = std::collections::HashMap::new();
    for k in 0..w.rows() {
        let age = (step - w.shed_step[k]) as f64 * dt;
        for q in w.row(k) {
            age_of.entry(key([q.x, q.y, q.z])).or_insert(age);
        }
    }
    let mut distinct_delta = std::collections::BTreeSet::new();
    for i in 0..segs.len() {
        let age = 0.5 * (age_of[&key(segs.a(i))] + age_of[&key(segs.b(i))]);
        let delta = 1.0 + a1 * segs.gamma[i].abs() / nu;
        distinct_delta.insert((delta * 1e6) as i64);
        let want = (r0 * r0 + 4.0 * delta * nu * age).sqrt();
        assert!(
            (segs.core_radius[i] - want).abs() < 1e-15,
            "segment {i}: σ {} vs {want}",
            segs.core_radius[i]
        );
    }
    assert!(distinct_delta.len() > 10, "δ varies with the segment's Γ");
}

#[test]
fn strain_correction_thins_a_stretched_core_by_the_square_root_of_the_stretch() {
    // Volume conservation of a core (Ananthan & Leishman 2004): σ² ℓ = const, so a filament
    // stretched 4× has half the radius; compression thickens it. Exact arithmetic identities.
    let g = CoreGrowth::bhagwat_leishman();
    let s = g.radius(0.01, 0.3, 0.1);
    assert!((g.radius_stretched(0.01, 0.3, 0.1, 4.0) - 0.5 * s).abs() < 1e-16);
    assert!((g.radius_stretched(0.01, 0.3, 0.1, 0.25) - 2.0 * s).abs() < 1e-16);
    // Unknown length at shedding (NaN) or the correction off: the diffusion law alone.
    assert_eq!(g.radius_stretched(0.01, 0.3, 0.1, f64::NAN), s);
    let off = CoreGrowth {
        strain_correction: false,
        ..g
    };
    assert_eq!(off.radius_stretched(0.01, 0.3, 0.1, 4.0), s);
    // The constant law ignores Γ.
    let c = CoreGrowth::constant(500.0);
    assert_eq!(c.radius(0.01, 0.3, 0.1), c.radius(0.01, 0.3, 5.0));
}
