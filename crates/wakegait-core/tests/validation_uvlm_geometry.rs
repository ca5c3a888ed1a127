//! The UVLM's lattice on the paper's three-axes gaits (uvlm.rs "Swept hand wings", "Bound
//! cores"; DESIGN.md §5b).
//!
//! 1. **Regular influence matrix.** The paper case (span 0.34 m, c̄ 0.15 m, Aerobat mount)
//!    with the three-axes preset (fold, feathering 20°, hand sweep 0…30°) at the default
//!    40 cosine elements × 4 chordwise panels: the smallest singular value of the influence
//!    matrix over 50 phases of a cycle. Before the membrane rule and the capped bound core it
//!    was 4.1·10⁻⁴ (cond 2.8·10⁵): the rotated hand wing crossed the arm wing, and the
//!    0.12 c̄/m = 4.5 mm core was 9× wider than the 0.5 mm cosine tip strips and the body
//!    strips where the feathered roots' trailing edges cross. Measured now (round 8): 1.317
//!    (cond 6.8·10²; 1.291 and 6.9·10² before the rear leg moved along the surface); the one-axis preset 5.66. Bound: ≥ 0.05 and cond ≤ 3·10⁴, two orders
//!    of magnitude above the singular lattice and below its conditioning. Fifty phases miss
//!    narrow singular instants: sampled 4000 times per cycle the preset's σ_min dips to
//!    2.2·10⁻³ at phase 124.8° (the arm roots' trailing-edge rings meeting on the symmetry
//!    plane) and 0.19 at 72.5° (the hand tips), both where the wings cross (item 4).
//! 5. **Tip trailing legs** (uvlm.rs `TrailingLeg::StepFraction`): over phase 290°–320°,
//!    where nothing crosses, σ_min ≥ 5 with the spar and the ¼-chord pitch axis (measured
//!    7.75 and 8.32; the rear leg displaced along the whole V_rel made it dip to 0.022 and
//!    0.27).
//! 2. **Loads continuous in ψ through 0.** The three-axes gait with a constant sweep ψ₀
//!    (ψ₀ = 0 takes the pose's own surface, ψ₀ ≠ 0 the sheared membrane): the cycle-mean lift
//!    and thrust at ψ₀ = ±1°, ±2° differ from ψ₀ = 0 by amounts that halve with ψ₀ (a jump
//!    at 0 would not shrink). Bound: the ratio of the ±1° to the ±2° differences ≤ 0.65 (a
//!    smooth function: 0.5 + O(ψ₀)) on each side and each load.
//! 3. **The three-axes preset runs** (light: 20 elements × 2 panels, prescribed wake, 50
//!    steps per cycle, one cycle): no single-step spikes — the largest change of |F| between
//!    steps ≤ 0.4 of the cycle's largest |F| (a smooth signal with 3 harmonics changes by
//!    ≈ 3 · 2π/50 ≈ 0.38 of its amplitude per step at most; the rotated hand wing gave
//!    −8.6 N spikes on a 0.1 N signal).
//! 4. **Where the wings cross** (`uvlm::wing_crossing`, uvlm.rs "Known limit"): the preset's
//!    membrane hand wings cross the symmetry plane by 17.283 mm, the arm wings' roots by
//!    8.2385 mm, at phase 72°–126°; the pose's own hand wings do not; the one-axis preset
//!    does not cross. Geometry, the same on every path: pinned to 1e-6 m. The other depths
//!    the docs quote (the robot's armwings, the designs of docs/design.md, "With the UVLM",
//!    the ¼-chord pitch axis) to their printed 0.1 mm.

mod common;

use wakegait_core::aero::AeroModel;
use wakegait_core::geometry::Planform;
use wakegait_core::kinematics::{FourierSeries, Morphing, ShapeFunctions, presets};
use wakegait_core::simulation::{CaseParams, simulate};
use wakegait_core::uvlm::{UvlmParams, influence_singular_values, wing_crossing};
use wakegait_core::wake::WakeMode;

fn uvlm_case(morphing: Morphing, elements: usize, m: usize, spc: usize) -> CaseParams {
    let mut c = common::paper_case(morphing, Planform::Rectangular, elements, spc, 1);
    c.wake.mode = WakeMode::Prescribed;
    c.aero.model = AeroModel::Uvlm(UvlmParams {
        chordwise_panels: m,
        ..UvlmParams::default()
    });
    c
}

/// (smallest σ_min, largest condition number) over 50 phases of a cycle.
fn conditioning(case: &CaseParams) -> (f64, f64) {
    let AeroModel::Uvlm(p) = case.aero.model else {
        unreachable!()
    };
    let period = case.gait.period();
    (0..50).fold((f64::INFINITY, 0.0_f64), |(lo, cond), k| {
        let (a, b) = influence_singular_values(case, &p, k as f64 * period / 50.0).unwrap();
        (lo.min(a), cond.max(b / a))
    })
}

/// The trailing ring's rear leg keeps its spanwise displacement within a quarter of the
/// narrowest strip beside it (uvlm.rs, `TrailingLeg::StepFraction`): the three-axes preset's
/// 0.52 mm tip strips (40 cosine elements) move outboard faster than their width per quarter
/// step at phase 290°–320°, where no part of the wings crosses the symmetry plane. With the
/// whole V_rel the
/// tip ring's collocation point crossed its own tip leg and the influence matrix passed
/// through singular: smallest σ_min over 401 phases there 0.022 (spar axis) and 0.27 (¼-chord
/// axis; 0.067 at its exact instant, t = 0.41011 s). Measured with the spanwise part limited:
/// 7.75 and 8.32 (the displacement along the surface; 7.74 and 8.32 with its normal part). Asserted: ≥ 5 (the one-axis preset's smallest over the cycle is 5.65).
#[test]
fn tip_trailing_legs_keep_the_lattice_regular() {
    use wakegait_core::geometry::PitchAxis;
    for axis in [None, Some(0.25)] {
        let mut c = uvlm_case(Morphing::ThreeAxes(presets::three_axes()), 40, 4, 100);
        if let Some(a) = axis {
            c.wing.pitch_axis = PitchAxis::ChordFraction(a);
        }
        let AeroModel::Uvlm(p) = c.aero.model else {
            unreachable!()
        };
        let period = c.gait.period();
        let lo = (0..=400)
            .map(|k| {
                let phase = (290.0 + 30.0 * k as f64 / 400.0) / 360.0;
                influence_singular_values(&c, &p, phase * period).unwrap().0
            })
            .fold(f64::INFINITY, f64::min);
        println!("pitch axis {axis:?}: smallest sigma_min over 290-320 deg {lo:.4e}");
        assert!(lo >= 5.0, "pitch axis {axis:?}: smallest sigma_min {lo:e}");
    }
}

#[test]
fn three_axes_lattice_is_regular() {
    let (s3, c3) = conditioning(&uvlm_case(
        Morphing::ThreeAxes(presets::three_axes()),
        40,
        4,
        100,
    ));
    let (s1, c1) = conditioning(&uvlm_case(
        Morphing::OneAxis {
            humerus: presets::humerus(),
            radius: presets::radius(),
        },
        40,
        4,
        100,
    ));
    println!(
        "three-axes: sigma_min {s3:.4e}, cond {c3:.3e}; one-axis: sigma_min {s1:.4e}, cond {c1:.3e}"
    );
    assert!(s3 >= 0.05 && c3 <= 3e4, "three-axes: {s3}, {c3}");
    assert!(s1 >= 0.05 && c1 <= 3e4, "one-axis: {s1}, {c1}");
}

fn swept(psi_deg: f64) -> Morphing {
    Morphing::ThreeAxes(ShapeFunctions {
        sweep: FourierSeries::constant(psi_deg.to_radians()),
        ..presets::three_axes()
    })
}

/// Cycle-mean (lift, thrust) [N] of the light three-axes case with constant sweep ψ₀.
fn mean_loads(psi_deg: f64) -> (f64, f64) {
    let c = uvlm_case(swept(psi_deg), 20, 2, 40);
    let r = simulate(&c, &mut |_| {}).unwrap();
    let f = r.mean_force_last_cycle(40);
    (f.z, f.x)
}

#[test]
fn loads_are_continuous_in_sweep_through_zero() {
    let zero = mean_loads(0.0);
    let mut report = Vec::new();
    for side in [1.0, -1.0] {
        let one = mean_loads(side);
        let two = mean_loads(2.0 * side);
        for (k, name) in [(0, "lift"), (1, "thrust")] {
            let pick = |v: (f64, f64)| if k == 0 { v.0 } else { v.1 };
            let d1 = (pick(one) - pick(zero)).abs();
            let d2 = (pick(two) - pick(zero)).abs();
            report.push(format!(
                "{name} side {side}: F(0) {:.6e}, |dF| at 1 deg {d1:.3e}, at 2 deg {d2:.3e}, ratio {:.3}",
                pick(zero),
                d1 / d2
            ));
            assert!(
                d2 > 0.0 && d1 / d2 <= 0.65,
                "{name}, side {side}: {d1} vs {d2}"
            );
        }
    }
    println!("{}", report.join("\n"));
}

#[test]
fn the_three_axes_preset_crosses_its_wings_under_the_body() {
    // The crossing is geometry: the same kinematics on every path and machine (rounding moves
    // a depth by ~1e-16 m), so the measured values are pinned to their printed digits.
    let three = uvlm_case(Morphing::ThreeAxes(presets::three_axes()), 40, 4, 100);
    let x = wing_crossing(&three)
        .unwrap()
        .expect("the preset's hand wings cross");
    let (a, b) = (x.first_phase.to_degrees(), x.last_phase.to_degrees());
    println!(
        "three-axes, UVLM membrane: {} steps, phase {a:.1}..{b:.1} deg",
        x.steps
    );
    println!("  hand {:?}\n  arm {:?}", x.hand, x.arm);
    // Measured: 16 of 101 steps, phase 72.0..126.0 deg (steps of 3.6 deg); the hand wings'
    // tips 17.283 mm across at t = 0.13 s (the right tip, r = 0.15088 m; its mirror, the
    // left tip, as deep), trailing edge.
    assert_eq!(x.steps, 16);
    assert!(
        (a - 72.0).abs() < 1e-9 && (b - 126.0).abs() < 1e-9,
        "{a}, {b}"
    );
    let h = x.hand.expect("the hand wings cross");
    assert!((h.depth - 0.017283).abs() < 1e-6, "{h:?}");
    assert!(
        h.trailing_edge && (h.section.r - 0.15088).abs() < 1e-5,
        "{h:?}"
    );
    // The arm wings' root trailing edges (feathered about the leading-edge spar, roots on the
    // centre line): 8.238 mm at t = 0.14 s, the same on both surfaces.
    let a = x.arm.expect("the arm wings' roots cross");
    assert!(
        (a.depth - 0.0082385).abs() < 1e-6 && a.section.r == 0.0,
        "{a:?}"
    );
    // The lifting line's surface, the pose's own hand-wing sections: its hand wings stay on
    // their sides; what crosses there is the UVLM's membrane (uvlm.rs "Known limit").
    let mut ullt = three.clone();
    ullt.aero.model = AeroModel::Ullt;
    let y = wing_crossing(&ullt)
        .unwrap()
        .expect("the pose's arm wings cross");
    println!(
        "three-axes, pose sections:\n  hand {:?}\n  arm {:?}",
        y.hand, y.arm
    );
    assert_eq!(y.hand, None);
    assert_eq!(y.arm, x.arm);
    // The one-axis preset folds in the stroke plane only: no crossing.
    let one = uvlm_case(
        Morphing::OneAxis {
            humerus: presets::humerus(),
            radius: presets::radius(),
        },
        40,
        4,
        100,
    );
    assert_eq!(wing_crossing(&one).unwrap(), None);
}

/// The crossings README ("UVLM"), docs/uvlm.md ("Known limit"), docs/design.md ("With the UVLM"),
/// docs/paper-comparison.md ("Under both models") and uvlm.rs quote, each as
/// (depth of the hand wings, of the arm wings) [mm] on the UVLM's membrane and, where quoted,
/// whether the pose's hand wings (the lifting line's surface) cross: 40 elements, 100 steps
/// per cycle (the phases sampled every 3.6°), to the printed digit.
#[test]
fn crossing_depths_quoted_in_the_docs() {
    use wakegait_core::geometry::PitchAxis;
    let armwing = |cp: f64, sweep_deg: f64| {
        let mut c = uvlm_case(Morphing::ThreeAxes(presets::three_axes()), 40, 4, 100);
        c.wing.planform = Planform::Armwing {
            proximal_chord: cp,
            distal_sweep: sweep_deg.to_radians(),
        };
        c
    };
    let quarter = |mut c: CaseParams| {
        c.wing.pitch_axis = PitchAxis::ChordFraction(0.25);
        c
    };
    let mm = |p: Option<wakegait_core::uvlm::CrossingPoint>| p.map(|p| p.depth * 1e3);
    let pose_hand_crosses = |c: &CaseParams| {
        let mut u = c.clone();
        u.aero.model = AeroModel::Ullt;
        wing_crossing(&u).unwrap().is_some_and(|x| x.hand.is_some())
    };
    let three = uvlm_case(Morphing::ThreeAxes(presets::three_axes()), 40, 4, 100);
    let no_sweep = uvlm_case(swept(0.0), 40, 4, 100);
    // (label, case, quoted (hand, arm) depths on the membrane [mm], pose hand wings cross)
    let cases = [
        (
            "built-in robot",
            armwing(0.1763, 10.31),
            Some((7.1, 13.9)),
            Some(false),
        ),
        (
            "UVLM robot optimum, round 7",
            armwing(0.1906, 22.98),
            Some((2.4, 16.9)),
            None,
        ),
        (
            "UVLM robot optimum, round 8",
            armwing(0.189763, 13.904594),
            Some((1.8, 16.7)),
            None,
        ),
        (
            "UVLM robot optimum, round 8, rear leg along the surface",
            armwing(0.188190, 20.600950),
            Some((3.1, 16.4)),
            None,
        ),
        (
            "failed evaluation",
            armwing(0.14, 26.25),
            Some((24.1, 6.1)),
            None,
        ),
        (
            "ULLT robot optimum",
            armwing(0.16538, -4.56),
            None,
            Some(false),
        ),
        ("1/4-chord axis", quarter(three), Some((8.3, 0.2)), None),
        (
            "1/4-chord axis, no sweep",
            quarter(no_sweep),
            Some((13.0, 0.2)),
            Some(true),
        ),
    ];
    for (label, c, quoted, pose) in cases {
        let x = wing_crossing(&c)
            .unwrap()
            .expect("every case here crosses somewhere");
        let (hand, arm) = (mm(x.hand), mm(x.arm));
        println!("{label}: hand {hand:?} mm, arm {arm:?} mm");
        if let Some((h, a)) = quoted {
            let near = |g: Option<f64>, w: f64| g.is_some_and(|g| (g - w).abs() <= 0.05);
            assert!(
                near(hand, h) && near(arm, a),
                "{label}: {hand:?}, {arm:?} vs {h}, {a}"
            );
        }
        if let Some(p) = pose {
            assert_eq!(pose_hand_crosses(&c), p, "{label}: pose hand wings");
        }
    }
}

/// `uvlm::folded_rings` (uvlm/folds.rs): a ring whose collocation point lies outside it is
/// found where the lattice folds, and nowhere else.
/// - The one-axis preset and PteraSoftware's case: none.
/// - The three-axes preset (40 × 4, T/100): only inside the wings' crossing (72°–126°), the
///   deepest on an arm wing's root strip, in the trailing row, where the two feathered roots'
///   trailing edges pass through each other on the centre line (measured: 15 steps at
///   75.6°–126.0°, 18.5 mm outside a 3.3 mm strip), the known limit.
/// - Phases 290°–320° (`gait.phase_offset`), where nothing crosses, with the ¼-chord axis:
///   none with the default rear leg; with PteraSoftware's whole-V_rel rear leg the tip rings
///   fold (the σ_min dip of `tip_trailing_legs_keep_the_lattice_regular`), on the hand wing.
/// - The phases reported are gait phases: with a phase offset of 90° (25 steps) the crossing
///   and the folds are at the same phases.
#[test]
fn folded_rings_are_found_where_the_lattice_folds() {
    use wakegait_core::geometry::{PitchAxis, Segment};
    use wakegait_core::uvlm::{TrailingLeg, folded_rings};
    let one_axis = Morphing::OneAxis {
        humerus: presets::humerus(),
        radius: presets::radius(),
    };
    assert_eq!(
        folded_rings(&uvlm_case(one_axis, 40, 4, 100)).unwrap(),
        None
    );
    let ptera = wakegait_core::fixtures::ptera_flap_case(4, 10, 30);
    assert_eq!(folded_rings(&ptera).unwrap(), None);

    let three = uvlm_case(Morphing::ThreeAxes(presets::three_axes()), 40, 4, 100);
    let f = folded_rings(&three)
        .unwrap()
        .expect("folds where the wings cross");
    let x = wing_crossing(&three).unwrap().expect("the wings cross");
    println!(
        "three-axes: {f:?}; crossing {:.1}-{:.1} deg",
        x.first_phase.to_degrees(),
        x.last_phase.to_degrees()
    );
    assert!(f.first_phase >= x.first_phase - 1e-9 && f.last_phase <= x.last_phase + 1e-9);
    assert!(
        f.deepest.section.segment == Segment::Proximal && f.deepest.section.r < 0.01,
        "{f:?}"
    );
    assert_eq!(f.deepest.panel, 3, "{f:?}");
    // The numbers the docs quote (uvlm.rs "Folded rings", docs/uvlm.md), to their printed
    // digits: the preset, the built-in robot, and the preset with PteraSoftware's rear leg.
    let mm = |x: f64| (x * 1e4).round() / 10.0;
    assert_eq!(
        (f.steps, mm(f.deepest.depth), mm(f.deepest.strip_width)),
        (15, 18.5, 3.3)
    );
    let mut robot = three.clone();
    robot.wing.planform = Planform::Armwing {
        proximal_chord: 0.1763,
        distal_sweep: 10.31f64.to_radians(),
    };
    let fr = folded_rings(&robot)
        .unwrap()
        .expect("the robot's rings fold");
    assert_eq!((fr.steps, mm(fr.deepest.depth)), (18, 21.8), "{fr:?}");
    let mut whole = three.clone();
    let AeroModel::Uvlm(p) = &mut whole.aero.model else {
        unreachable!()
    };
    p.trailing_leg = TrailingLeg::PTERA;
    assert_eq!(folded_rings(&whole).unwrap().map(|f| f.steps), Some(68));

    // One cycle of distinct phases (steps 0..=99) from phase 0 and from phase 90°.
    let mut base = three.clone();
    base.solver.steps = 99;
    let mut shifted = base.clone();
    shifted.gait.phase_offset = std::f64::consts::FRAC_PI_2;
    let (f, x) = (
        folded_rings(&base).unwrap().unwrap(),
        wing_crossing(&base).unwrap().unwrap(),
    );
    let (fs, xs) = (
        folded_rings(&shifted).unwrap().unwrap(),
        wing_crossing(&shifted).unwrap().unwrap(),
    );
    assert_eq!((fs.steps, xs.steps), (f.steps, x.steps));
    for (a, b) in [
        (fs.first_phase, f.first_phase),
        (fs.last_phase, f.last_phase),
        (xs.first_phase, x.first_phase),
        (xs.last_phase, x.last_phase),
    ] {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }

    let mut window = three.clone();
    window.wing.pitch_axis = PitchAxis::ChordFraction(0.25);
    window.gait.phase_offset = 290f64.to_radians();
    window.solver.steps = 9; // 290°–322.4° at 3.6° per step
    assert!(wing_crossing(&window).unwrap().is_none());
    assert_eq!(folded_rings(&window).unwrap(), None);
    let AeroModel::Uvlm(p) = &mut window.aero.model else {
        unreachable!()
    };
    p.trailing_leg = TrailingLeg::PTERA;
    let tips = folded_rings(&window)
        .unwrap()
        .expect("PteraSoftware's rule folds the tips");
    println!("290-320 deg, PteraSoftware's rear leg: {tips:?}");
    assert_eq!(tips.deepest.section.segment, Segment::Distal, "{tips:?}");
    // Every step of the window, 0.18 mm outside a 0.52 mm tip strip (docs/uvlm.md).
    assert_eq!(tips.steps, 10, "{tips:?}");
    assert!(
        (tips.deepest.depth * 1e3 * 100.0).round() == 18.0
            && (tips.deepest.strip_width * 1e3 * 100.0).round() == 52.0,
        "{tips:?}"
    );
}
