//! The case-file keys of issue 19: `[aero] model`, `aero.chordwise_panels` and
//! `solver.spanwise_spacing` reach the model, default to the lifting line with cosine spacing
//! (bit for bit the earlier case), and bad values name the field, the value and the range.

use wakegait_core::aero::AeroModel;
use wakegait_core::geometry::Spacing;
use wakegait_core::simulation::simulate;
use wakegait_io::config::parse_cases;

fn case(aero: &str, solver: &str, wake_mode: &str) -> String {
    format!(
        "name = \"a\"\n[gait]\nmorphing = \"rigid\"\n[solver]\nelements = 8\nsteps_per_cycle = 20\ncycles = 1\n{solver}\n[aero]\n{aero}\n[wake]\nmode = \"{wake_mode}\"\n[output]\nvtk = false\nfigures = false\n"
    )
}

#[test]
fn keys_reach_the_model_and_defaults_are_unchanged() {
    let d = parse_cases(&case("", "", "prescribed")).unwrap().remove(0);
    assert_eq!(d.params.aero.model, AeroModel::Ullt);
    assert_eq!(d.params.aero.spanwise_spacing, Spacing::Cosine);
    let u = parse_cases(&case(
        "model = \"uvlm\"\nchordwise_panels = 3",
        "spanwise_spacing = \"uniform\"",
        "prescribed",
    ))
    .unwrap()
    .remove(0);
    match u.params.aero.model {
        AeroModel::Uvlm(p) => assert_eq!(p.chordwise_panels, 3),
        other => panic!("{other:?}"),
    }
    assert_eq!(u.params.aero.spanwise_spacing, Spacing::Uniform);
    // The UVLM runs from a case file, with uniform stations.
    let r = simulate(&u.params, &mut |_| {}).unwrap();
    assert_eq!(r.records.len(), 21);
    assert!(
        r.records
            .iter()
            .all(|x| x.force.iter().all(|v| v.is_finite()))
    );
    let ds = &r.elements.ds;
    assert!(ds.iter().all(|w| (w - ds[0]).abs() < 1e-12));
    // An explicit "ullt" is the default case exactly.
    let e = parse_cases(&case(
        "model = \"ullt\"",
        "spanwise_spacing = \"cosine\"",
        "prescribed",
    ))
    .unwrap()
    .remove(0);
    assert_eq!(e.params, d.params);
}

#[test]
fn bad_values_name_the_field_and_range() {
    for (aero, solver, mode, field) in [
        (
            "model = \"uvlm\"\nchordwise_panels = 0",
            "",
            "free",
            "aero.chordwise_panels",
        ),
        (
            "model = \"uvlm\"\nchordwise_panels = 65",
            "",
            "free",
            "aero.chordwise_panels",
        ),
        ("chordwise_panels = 4", "", "free", "aero.chordwise_panels"),
        ("model = \"uvlm\"", "", "off", "wake.mode"),
        ("model = \"vlm\"", "", "free", "model"),
        (
            "",
            "spanwise_spacing = \"linear\"",
            "free",
            "spanwise_spacing",
        ),
    ] {
        let err = parse_cases(&case(aero, solver, mode))
            .unwrap_err()
            .to_string();
        assert!(err.contains(field), "{aero} {solver}: {err}");
    }
    let err = parse_cases(&case("model = \"uvlm\"\nchordwise_panels = 0", "", "free"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("64") && err.contains('0'), "{err}");
}

#[test]
fn uvlm_takes_folding_and_swept_gaits_and_refuses_an_extreme_sweep() {
    // Folding gaits (the wrist split into two flat panels) and the three-axes preset (hand
    // wing swept back up to 30 deg: the ruled membrane, uvlm.rs "Hand-wing membrane") are
    // accepted; a sweep beyond 60 deg is an input error naming the sweep and the range.
    let with = |morphing: &str| {
        case("model = \"uvlm\"", "", "prescribed").replace(
            "morphing = \"rigid\"",
            &format!("morphing = \"{morphing}\""),
        )
    };
    for morphing in ["one-axis", "kinetic-sculpture", "three-axes"] {
        let cases = parse_cases(&with(morphing)).unwrap_or_else(|e| panic!("{morphing}: {e}"));
        assert!(matches!(cases[0].params.aero.model, AeroModel::Uvlm(_)));
    }
    let extreme =
        with("three-axes").replace("[solver]", "[gait.shape.sweep]\nmean = 70.0\n[solver]");
    let err = parse_cases(&extreme).unwrap_err().to_string();
    assert!(
        err.contains("gait.shape.sweep")
            && err.contains("three-axes")
            && err.contains("70.000")
            && err.contains("within ±60 deg"),
        "{err}"
    );
}
