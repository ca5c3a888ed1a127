//! Case-file rules that are easy to get wrong: Fourier overrides replace the whole series, and
//! the wing mount (DESIGN.md §3, §4) follows the gait preset unless the case names it.

use wakegait_core::geometry::Mount;
use wakegait_core::kinematics::Morphing;
use wakegait_io::config::{ConfigError, parse_cases};

fn one(text: &str) -> wakegait_io::config::Case {
    parse_cases(text).unwrap().remove(0)
}

fn invalid_field(text: &str) -> String {
    match parse_cases(text) {
        Err(ConfigError::Invalid { field, .. }) => field,
        other => panic!("expected an invalid field, got {other:?}"),
    }
}

/// `[gait.shape.humerus] sin = [30.0]` means θ5 = 30° sin φ: the preset's mean, cosine terms and
/// higher harmonics are gone, not silently kept.
#[test]
fn an_override_replaces_the_whole_series() {
    let c = one("[gait]\nmorphing = \"three-axes\"\n[gait.shape.humerus]\nsin = [30.0]\n");
    let Morphing::ThreeAxes(f) = &c.params.gait.left else {
        panic!("three-axes")
    };
    assert_eq!(f.humerus.mean, 0.0);
    assert!(f.humerus.cos.is_empty());
    assert_eq!(f.humerus.sin, vec![30f64.to_radians()]);
    // Variables that are not overridden keep the preset.
    assert_eq!(f.radius, wakegait_core::kinematics::presets::radius());
    // A mean alone is a constant angle.
    let c = one("[gait]\nmorphing = \"one-axis\"\n[gait.shape.radius]\nmean = -10.0\n");
    let Morphing::OneAxis { radius, .. } = &c.params.gait.left else {
        panic!("one-axis")
    };
    assert_eq!(radius.eval(1.234), ((-10f64).to_radians(), 0.0));
}

#[test]
fn the_mount_follows_the_preset_unless_named() {
    for (morphing, mount) in [
        ("one-axis", Mount::Aerobat),
        ("three-axes", Mount::Aerobat),
        ("kinetic-sculpture", Mount::Aerobat),
        ("rigid", Mount::CENTRE_LINE),
    ] {
        let c = one(&format!("[gait]\nmorphing = \"{morphing}\"\n"));
        assert_eq!(c.params.wing.mount, mount, "{morphing}");
    }
    let c = one("[wing]\nmount = \"straight\"\nbody_gap = 0.04\n");
    assert_eq!(c.params.wing.mount, Mount::Straight { body_gap: 0.04 });
    let c = one("[gait]\nmorphing = \"rigid\"\n[wing]\nmount = \"aerobat\"\n");
    assert_eq!(c.params.wing.mount, Mount::Aerobat);
    assert_eq!(
        invalid_field("[wing]\nmount = \"aerobat\"\nbody_gap = 0.04\n"),
        "wing.body_gap"
    );
    assert_eq!(
        invalid_field("[wing]\nmount = \"straight\"\nbody_gap = -0.01\n"),
        "wing.body_gap"
    );
    // Aerobat's roots are 38.2 mm apart: a 4 cm span leaves no wing.
    assert_eq!(
        invalid_field("[wing]\nspan = 0.035\nmean_chord = 0.01\nproximal_span = 0.001\n"),
        "wing.span"
    );
}

/// `wake.core_model` takes every core of the kernels, each with `wake.core_radius` (the same
/// radius key for Lamb–Oseen, Vatistas and Scully); an unknown name is an error that lists the
/// allowed values.
#[test]
fn every_core_model_parses_and_an_unknown_one_lists_the_allowed_values() {
    use wakegait_core::biot_savart::CoreModel;
    for (name, want) in [
        ("lamb-oseen", CoreModel::LambOseen { radius: 0.004 }),
        ("vatistas", CoreModel::Vatistas { radius: 0.004 }),
        ("scully", CoreModel::Scully { radius: 0.004 }),
        ("none", CoreModel::None),
    ] {
        let c = one(&format!(
            "[wake]\ncore_model = \"{name}\"\ncore_radius = 0.004\ncore_growth = \"none\"\nrollup = false\n"
        ));
        assert_eq!(c.params.wake.core, want, "{name}");
    }
    let e = parse_cases("[wake]\ncore_model = \"rankine\"\n")
        .unwrap_err()
        .to_string();
    for allowed in ["lamb-oseen", "vatistas", "scully", "none"] {
        assert!(e.contains(allowed), "{e}");
    }
    assert!(e.contains("rankine") && e.contains("core_model"), "{e}");
}
