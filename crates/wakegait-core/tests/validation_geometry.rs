//! Validation: planforms, blade elements and symmetry (DESIGN.md §3, §4).

mod common;

use proptest::prelude::*;
use wakegait_core::geometry::{
    BladeElements, Mount, Planform, Side, Wing, WingParams, armwing_tip_chord,
};
use wakegait_core::kinematics::{Morphing, presets};
use wakegait_core::simulation::simulate;

fn armwing(c_p: f64, sweep_deg: f64) -> WingParams {
    WingParams {
        span: 0.34,
        mean_chord: 0.15,
        proximal_span: 0.05,
        planform: Planform::Armwing {
            proximal_chord: c_p,
            distal_sweep: sweep_deg.to_radians(),
        },
        mount: Mount::CENTRE_LINE,
        pitch_axis: Default::default(),
    }
}

/// Area of one wing by fine midpoint quadrature of c(r) [m²].
fn quadrature_area(w: &Wing) -> f64 {
    let n = 200_000;
    let h = w.semi_span / n as f64;
    (0..n)
        .map(|k| w.section((k as f64 + 0.5) * h, Side::Left).chord * h)
        .sum()
}

proptest! {
    /// The mean-chord constraint c̄ (l_p + l_d) = c_p l_p + ½(c_p + c_t) l_d holds for every
    /// valid design: relative 1e-6 (midpoint quadrature of a piecewise-linear chord with 2e5
    /// cells; the kink at the wrist costs O(h) ≈ 1e-7).
    #[test]
    fn mean_chord_constraint_holds(c_p in 0.05f64..0.19, sweep in -40.0f64..40.0) {
        let w = Wing::new(armwing(c_p, sweep)).unwrap();
        let area = quadrature_area(&w);
        prop_assert!((area / w.semi_span - 0.15).abs() < 1e-6 * 0.15, "mean chord {}", area / w.semi_span);
        prop_assert!(w.tip_chord > 0.0);
        prop_assert!((w.tip_chord - armwing_tip_chord(0.15, 0.05, 0.12, c_p)).abs() < 1e-15);
    }
}

#[test]
fn rectangular_wing_is_the_armwing_special_case() {
    let a = Wing::new(armwing(0.15, 0.0)).unwrap();
    let r = Wing::new(WingParams {
        planform: Planform::Rectangular,
        ..armwing(0.15, 0.0)
    })
    .unwrap();
    assert!((a.tip_chord - 0.15).abs() < 1e-15);
    for k in 0..=34 {
        let rr = k as f64 * 0.005;
        let (sa, sr) = (a.section(rr, Side::Left), r.section(rr, Side::Left));
        assert!((sa.chord - sr.chord).abs() < 1e-15 && (sa.x_le - sr.x_le).abs() < 1e-15);
    }
}

#[test]
fn non_positive_tip_chord_is_an_error_not_a_clip() {
    // c_t = 2(0.15·0.17 − c_p·0.05)/0.12 − c_p ≤ 0 for c_p ≥ 0.2318 m.
    let e = Wing::new(armwing(0.24, 10.0)).unwrap_err();
    assert_eq!(e.parameter, "wing.proximal_chord");
    assert!(e.allowed.contains("tip chord"));
}

#[test]
fn blade_elements_are_cosine_spaced_and_symmetric() {
    let w = Wing::new(armwing(0.17, 20.0)).unwrap();
    let e = BladeElements::new(&w, 40).unwrap();
    let l = 0.34;
    for j in 0..=40 {
        let expect = -0.5 * l * (j as f64 * std::f64::consts::PI / 40.0).cos();
        assert!((e.edge_s[j] - expect).abs() < 1e-15);
    }
    assert!((e.ds.iter().sum::<f64>() - l).abs() < 1e-14);
    for i in 0..40 {
        assert!((e.s[i] + e.s[39 - i]).abs() < 1e-15, "stations mirror");
        assert!((e.sections[i].chord - e.sections[39 - i].chord).abs() < 1e-15);
        assert!(e.theta[i] > 0.0 && e.theta[i] < std::f64::consts::PI);
    }
    assert!(BladeElements::new(&w, 41).is_err());
    assert!(BladeElements::new(&w, 2).is_err());
}

#[test]
fn symmetric_gait_gives_symmetric_circulation_and_no_side_force_or_roll() {
    let m = Morphing::ThreeAxes(presets::three_axes());
    let case = common::paper_case(
        m,
        Planform::Armwing {
            proximal_chord: 0.17,
            distal_sweep: 20f64.to_radians(),
        },
        40,
        100,
        2,
    );
    let r = simulate(&case, &mut |_| {}).unwrap();
    let scale_g = r
        .records
        .iter()
        .flat_map(|x| x.gamma.iter())
        .fold(0.0f64, |a, b| a.max(b.abs()));
    let scale_f = r.records.iter().fold(0.0f64, |a, x| a.max(x.force.norm()));
    let scale_m = r.records.iter().fold(0.0f64, |a, x| a.max(x.moment.norm()));
    for rec in &r.records {
        for i in 0..20 {
            // Mirror symmetry is exact up to round-off (1e-12 of the largest Γ; loads summed over 40
            // elements in a fixed order: 1e-11).
            assert!((rec.gamma[i] - rec.gamma[39 - i]).abs() < 1e-12 * scale_g);
        }
        assert!(
            rec.force.y.abs() < 1e-11 * scale_f,
            "side force {}",
            rec.force.y
        );
        assert!(
            rec.moment.x.abs() < 1e-11 * scale_m,
            "roll moment {}",
            rec.moment.x
        );
        assert!(
            rec.moment.z.abs() < 1e-11 * scale_m,
            "yaw moment {}",
            rec.moment.z
        );
    }
}

#[test]
fn asymmetric_gait_gives_side_force_and_roll() {
    use wakegait_core::kinematics::FourierSeries;
    let mut case = common::paper_case(
        Morphing::OneAxis {
            humerus: presets::humerus(),
            radius: presets::radius(),
        },
        Planform::Rectangular,
        20,
        60,
        2,
    );
    // Right wing flaps with 60 % of the amplitude: the model must not assume symmetry.
    let h = presets::humerus();
    let weak = FourierSeries {
        mean: h.mean,
        cos: h.cos.iter().map(|c| 0.6 * c).collect(),
        sin: h.sin.iter().map(|c| 0.6 * c).collect(),
    };
    case.gait.right = Morphing::OneAxis {
        humerus: weak,
        radius: presets::radius(),
    };
    let r = simulate(&case, &mut |_| {}).unwrap();
    let roll = r
        .records
        .iter()
        .fold(0.0f64, |a, x| a.max(x.moment.x.abs()));
    let lift = r.records.iter().fold(0.0f64, |a, x| a.max(x.force.z.abs()));
    assert!(
        roll > 1e-3 * lift * 0.17,
        "roll moment {roll} should be significant"
    );
}
