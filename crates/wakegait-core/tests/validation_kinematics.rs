//! Validation: output functions and point kinematics (DESIGN.md §2, §4).

use std::f64::consts::PI;
use wakegait_core::geometry::{BladeElements, Planform, Wing, WingParams};
use wakegait_core::kinematics::{
    BodyParams, FourierSeries, GaitParams, Kinematics, Morphing, presets,
};
use wakegait_core::linkage::LinkageParams;

fn linkage_fit() -> (FourierSeries, FourierSeries) {
    let p = LinkageParams::default();
    let (mut t5, mut t6) = (vec![], vec![]);
    for k in 0..360 {
        let s = p.solve(2.0 * PI * k as f64 / 360.0, 1.0).unwrap();
        t5.push(s.theta5);
        t6.push(s.theta6);
    }
    (FourierSeries::fit(&t5, 3), FourierSeries::fit(&t6, 3))
}

#[test]
fn preset_coefficients_are_the_linkage_fit() {
    let (h, r) = linkage_fit();
    let deg = |f: &FourierSeries| {
        (
            f.mean.to_degrees(),
            f.cos.iter().map(|v| v.to_degrees()).collect::<Vec<_>>(),
            f.sin.iter().map(|v| v.to_degrees()).collect::<Vec<_>>(),
        )
    };
    eprintln!(
        "humerus {:?}\nradius {:?}\nphase {}",
        deg(&h),
        deg(&r),
        h.sin[0].atan2(h.cos[0]).to_degrees()
    );
    // The preset constants are printed with 4 decimals in degrees: tolerance 1e-4 deg.
    let (ph, pr) = (presets::humerus(), presets::radius());
    for (a, b) in [(&h, &ph), (&r, &pr)] {
        assert!((a.mean - b.mean).to_degrees().abs() < 1e-4);
        for m in 0..3 {
            assert!((a.cos[m] - b.cos[m]).to_degrees().abs() < 1e-4);
            assert!((a.sin[m] - b.sin[m]).to_degrees().abs() < 1e-4);
        }
    }
    let phase = h.sin[0].atan2(h.cos[0]).to_degrees();
    assert!((phase - presets::HUMERUS_PHASE_DEG).abs() < 1e-4);
}

/// Analytic point velocities (DESIGN.md §4: from the Fourier derivatives or the linkage's
/// velocity equations) against central differences of the positions, for every preset, both
/// wings, heave and body pitch. h = 1e-6 s: difference error O(h² |r'''|) ≈ 1e-9 m/s, round-off
/// ≈ 1e-16/1e-6 = 1e-10; tolerance 1e-6 m/s.
#[test]
fn analytic_velocities_match_finite_differences_of_positions() {
    let wing = Wing::new(WingParams {
        span: 0.34,
        mean_chord: 0.15,
        proximal_span: 0.05,
        planform: Planform::Armwing {
            proximal_chord: 0.17,
            distal_sweep: 20f64.to_radians(),
        },
        pitch_axis: Default::default(),
    })
    .unwrap();
    let elements = BladeElements::new(&wing, 12).unwrap();
    let morphings = [
        Morphing::Rigid {
            flap: FourierSeries::sine(0.5),
            pitch: FourierSeries::sine(0.2),
        },
        Morphing::OneAxis {
            humerus: presets::humerus(),
            radius: presets::radius(),
        },
        Morphing::ThreeAxes(presets::three_axes()),
        Morphing::KineticSculpture(LinkageParams::default()),
    ];
    for m in morphings {
        let kin = Kinematics {
            wing,
            elements: elements.clone(),
            gait: GaitParams::symmetric(2.0, 0.3, m),
            body: BodyParams {
                speed: 1.0,
                pitch: 0.1,
                heave_amplitude: 0.02,
            },
        };
        let h = 1e-6;
        for k in 0..10 {
            let t = 0.05 * k as f64;
            let (s, sp, sm) = (
                kin.evaluate(t).unwrap(),
                kin.evaluate(t + h).unwrap(),
                kin.evaluate(t - h).unwrap(),
            );
            for i in 0..elements.n {
                for (v, p_plus, p_minus) in [
                    (
                        s.vrel_quarter_chord[i],
                        sp.quarter_chord[i],
                        sm.quarter_chord[i],
                    ),
                    (
                        s.vrel_three_quarter_chord[i],
                        sp.three_quarter_chord[i],
                        sm.three_quarter_chord[i],
                    ),
                    (s.vrel_mid_chord[i], sp.mid_chord[i], sm.mid_chord[i]),
                ] {
                    let fd = -(p_plus - p_minus) / (2.0 * h);
                    assert!((v - fd).norm() < 1e-6, "t {t} element {i}: {v:?} vs {fd:?}");
                }
                // The element frame is orthonormal and right-handed (n = e_c × e_s).
                assert!(
                    (s.e_chord[i].norm() - 1.0).abs() < 1e-12
                        && (s.e_span[i].norm() - 1.0).abs() < 1e-12
                );
                assert!(s.e_chord[i].dot(&s.e_span[i]).abs() < 1e-12);
                assert!((s.normal[i] - s.e_chord[i].cross(&s.e_span[i])).norm() < 1e-12);
            }
        }
    }
}

/// The left wing is the mirror image of the right one for a symmetric gait.
#[test]
fn left_wing_mirrors_right_wing() {
    let wing = Wing::new(WingParams::default()).unwrap();
    let elements = BladeElements::new(&wing, 16).unwrap();
    let kin = Kinematics {
        wing,
        elements,
        gait: GaitParams::symmetric(2.0, 0.0, Morphing::ThreeAxes(presets::three_axes())),
        body: BodyParams::default(),
    };
    let s = kin.evaluate(0.137).unwrap();
    for i in 0..8 {
        let (a, b) = (s.quarter_chord[i], s.quarter_chord[15 - i]);
        assert!(
            (a.x - b.x).abs() < 1e-14 && (a.y + b.y).abs() < 1e-14 && (a.z - b.z).abs() < 1e-14
        );
        // Normals are mirror images too (both point up for a level wing).
        let (n1, n2) = (s.normal[i], s.normal[15 - i]);
        assert!(
            (n1.x - n2.x).abs() < 1e-14
                && (n1.y + n2.y).abs() < 1e-14
                && (n1.z - n2.z).abs() < 1e-14
        );
    }
}
