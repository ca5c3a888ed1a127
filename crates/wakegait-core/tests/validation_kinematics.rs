//! Validation: output functions and point kinematics (DESIGN.md §2, §4).

use std::f64::consts::PI;
use wakegait_core::geometry::{BladeElements, Mount, Planform, Segment, Side, Wing, WingParams};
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
        mount: Mount::Aerobat,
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

/// The linkage-driven presets on Aerobat's mount, whatever the planform.
fn aerobat_cases() -> Vec<(&'static str, Kinematics)> {
    let mut out = vec![];
    for (pname, planform) in [
        ("rectangular", Planform::Rectangular),
        (
            "armwing",
            Planform::Armwing {
                proximal_chord: 0.17,
                distal_sweep: 10f64.to_radians(),
            },
        ),
    ] {
        let wing = Wing::new(WingParams {
            planform,
            ..WingParams::default()
        })
        .unwrap();
        let elements = BladeElements::new(&wing, 40).unwrap();
        for (mname, m) in [
            (
                "one-axis",
                Morphing::OneAxis {
                    humerus: presets::humerus(),
                    radius: presets::radius(),
                },
            ),
            ("three-axes", Morphing::ThreeAxes(presets::three_axes())),
            (
                "kinetic-sculpture",
                Morphing::KineticSculpture(LinkageParams::default()),
            ),
        ] {
            let name: &'static str = Box::leak(format!("{mname} {pname}").into_boxed_str());
            out.push((
                name,
                Kinematics {
                    wing,
                    elements: elements.clone(),
                    gait: GaitParams::symmetric(2.0, 0.0, m),
                    body: BodyParams::default(),
                },
            ));
        }
    }
    out
}

/// DESIGN.md §4 "Wing pose": with the shoulder at P5 and the bent humerus, each tip stays on its
/// own side of the body over whole cycles of every linkage preset (the first implementation,
/// shoulder on the centre line, crossed to y = −23 mm for 17 % of the cycle), every point of the
/// left wing's lifting line too, and the right wing mirrors it. 400 samples per cycle.
#[test]
fn each_tip_stays_on_its_own_side_over_whole_cycles() {
    for (name, kin) in aerobat_cases() {
        let n = kin.elements.n;
        let (mut tip_min, mut point_min) = (f64::INFINITY, f64::INFINITY);
        for k in 0..400 {
            let t = 0.5 * k as f64 / 400.0;
            let (tip, _) = kin.left_tip(t).unwrap();
            tip_min = tip_min.min(tip.y);
            let s = kin.evaluate(t).unwrap();
            for (j, sec) in kin.elements.edges.iter().enumerate() {
                let (q, m) = (s.edge_quarter_chord[j], s.edge_quarter_chord[n - j]);
                assert!((q.y + m.y).abs() < 1e-15 && (q.x - m.x).abs() < 1e-15);
                if sec.side == Side::Left && sec.segment != Segment::Body {
                    point_min = point_min.min(q.y);
                }
            }
        }
        eprintln!("{name}: left tip y >= {tip_min:.5} m, left wing points y >= {point_min:.5} m");
        assert!(
            tip_min > 0.0,
            "{name}: the left tip crosses to y = {tip_min}"
        );
        assert!(
            point_min > 0.0,
            "{name}: a left-wing point crosses to y = {point_min}"
        );
    }
}

/// DESIGN.md §4: the wrist W = S + R_x(θ5)·(0, 48.447, 5.796) mm with S = (0, 20.673, 7.524) mm,
/// written here from DESIGN's numbers (rounded to 1 µm there, so the code's values from the
/// linkage constants are compared to 1e-6 m), and exactly continuous between the proximal and
/// distal formulas (1e-9 m, the tolerance; round-off ~1e-17 m).
#[test]
fn wrist_sits_where_the_design_puts_it() {
    for (name, kin) in aerobat_cases() {
        let lp = kin.wing.params.proximal_span;
        for k in 0..100 {
            let t = 0.5 * k as f64 / 100.0;
            let s = kin.evaluate(t).unwrap();
            let th5 = s.left.humerus;
            let (c, sn) = (th5.cos(), th5.sin());
            let (wy, wz) = (48.447e-3, 5.796e-3);
            let expected = [
                0.0,
                20.673e-3 + c * wy - sn * wz,
                7.524e-3 + sn * wy + c * wz,
            ];
            // Leading edge at the wrist station: the unswept spar of both planforms.
            let (inboard, _) = kin.left_wing_point(t, lp, 0.0).unwrap();
            let (outboard, _) = kin.left_wing_point(t, lp + 1e-12, 0.0).unwrap();
            for d in 0..3 {
                assert!(
                    (inboard[d] - expected[d]).abs() < 1e-6,
                    "{name} t {t}: wrist {inboard:?} vs DESIGN {expected:?}"
                );
            }
            assert!(
                (inboard - outboard).norm() < 1e-9,
                "{name}: wrist continuity"
            );
        }
    }
}

/// DESIGN.md §3: the case's span is the fully extended tip-to-tip width, gap included: with
/// every shape variable zero the tips are `span` apart, and the lifting line's arc length is
/// the span. Aerobat's gap between the wing roots is 2 (20.673 − 1.553) mm = 38.24 mm.
#[test]
fn fully_extended_span_equals_span() {
    let wing = Wing::new(WingParams::default()).unwrap();
    assert!(
        (wing.root_gap - 38.240e-3).abs() < 1e-6,
        "gap {}",
        wing.root_gap
    );
    let elements = BladeElements::new(&wing, 40).unwrap();
    assert!((elements.total_arc_length - 0.34).abs() < 1e-15);
    let kin = Kinematics {
        wing,
        elements,
        gait: GaitParams::symmetric(
            2.0,
            0.0,
            Morphing::Rigid {
                flap: FourierSeries::constant(0.0),
                pitch: FourierSeries::constant(0.0),
            },
        ),
        body: BodyParams::default(),
    };
    let (tip, _) = kin.left_tip(0.0).unwrap();
    assert!((2.0 * tip.y - 0.34).abs() < 1e-15, "tip y {}", tip.y);
    // Body elements bridge the gap: the two edges on the wing roots sit at ±g/2.
    let s = &kin.elements.edge_s;
    let roots: Vec<f64> = kin
        .elements
        .edges
        .iter()
        .zip(s)
        .filter(|(e, _)| e.segment == Segment::Proximal && e.r == 0.0)
        .map(|(_, &s)| s)
        .collect();
    assert_eq!(roots.len(), 2);
    assert!((roots[1] - 0.5 * kin.wing.root_gap).abs() < 1e-15 && roots[0] == -roots[1]);
    let body = kin
        .elements
        .sections
        .iter()
        .filter(|e| e.segment == Segment::Body);
    assert!(body.count() >= 2);
}

/// The centre-line mount (the rigid verification wings) is today's geometry: no gap, the
/// lifting line's arc length is the span and the root meets at y = 0.
#[test]
fn centre_line_mount_has_no_gap() {
    let wing = Wing::new(WingParams {
        mount: Mount::CENTRE_LINE,
        ..WingParams::default()
    })
    .unwrap();
    assert_eq!(wing.root_gap, 0.0);
    assert_eq!(wing.semi_span, 0.17);
    let e = BladeElements::new(&wing, 20).unwrap();
    assert!(e.sections.iter().all(|s| s.segment != Segment::Body));
    assert_eq!(e.edges[10].segment, Segment::Body);
}

/// DESIGN.md §2: half-strokes belong to the wing tip. On Aerobat's linkage the hand wing lags
/// the humerus, so the humerus rate and the tip's vertical velocity disagree for part of the
/// cycle (DESIGN.md: ~16 %); in those steps [`HalfStroke`] follows the tip.
#[test]
fn half_strokes_follow_the_tip_not_the_humerus() {
    use wakegait_core::metrics::HalfStroke;
    let (_, kin) = aerobat_cases()
        .into_iter()
        .find(|(n, _)| n.starts_with("kinetic-sculpture rectangular"))
        .unwrap();
    let samples = 1000;
    let mut disagree = 0;
    for k in 0..samples {
        let t = 0.5 * k as f64 / samples as f64;
        let s = kin.evaluate(t).unwrap();
        let by_tip = HalfStroke::of_tip_velocity(&s.left_tip_velocity);
        assert_eq!(
            by_tip == HalfStroke::Down,
            s.left_tip_velocity.z < 0.0,
            "t {t}"
        );
        let by_humerus = if s.left.humerus_rate < 0.0 {
            HalfStroke::Down
        } else {
            HalfStroke::Up
        };
        if by_tip != by_humerus {
            disagree += 1;
        }
    }
    let share = disagree as f64 / samples as f64;
    eprintln!(
        "humerus and tip disagree for {:.1} % of the cycle",
        100.0 * share
    );
    // Measured 25.6 % on this pose (1000 samples) against DESIGN's estimate of "about 16 %":
    // the tip's height is dominated by the hand wing (θ6 over l_d = 100.9 mm against θ5 over
    // 48.4 mm), which lags the humerus, so the two rules disagree longer than DESIGN's estimate
    // says. Regression pin, ±1 % of the cycle (the sampling resolution is 0.1 %).
    assert!((share - 0.256).abs() < 0.01, "share {share}");
}
