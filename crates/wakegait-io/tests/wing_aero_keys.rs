//! The case-file keys of issue 9 item 6: `wing.pitch_axis`, `wing.profile_drag` and
//! `flight.density` up to 2000 kg/m³ (liquids), their ranges, and a water case that runs.
//!
//! Water case: the paper case's three-axes armwing (DESIGN.md §12), one cycle, no wake, in
//! water (ρ = 998 kg/m³) and in air. Reference: the ULLT state does not depend on ρ (DESIGN.md
//! §5: Γ and λ follow from the kinematics alone) and every load is proportional to ρ, so the
//! forces and moments of the water case equal the air case's times 998/1.225. Tolerance 1e-12
//! relative to the largest force component (round-off).

use wakegait_core::geometry::PitchAxis;
use wakegait_core::simulation::simulate;
use wakegait_io::config::{ConfigError, parse_cases};

fn case(extra_flight: &str, extra_wing: &str) -> String {
    format!(
        "name = \"w\"\n[flight]\n{extra_flight}\n[wing]\nplanform = \"armwing\"\nproximal_chord = 0.17\ndistal_sweep_deg = 20.0\n{extra_wing}\n[gait]\nmorphing = \"three-axes\"\n[solver]\nelements = 20\nsteps_per_cycle = 50\ncycles = 1\n[wake]\nmode = \"off\"\n[output]\nvtk = false\nfigures = false\n"
    )
}

#[test]
fn keys_reach_the_model() {
    let c = parse_cases(&case(
        "density = 998.0",
        "pitch_axis = 0.25\nprofile_drag = 0.02",
    ))
    .unwrap()
    .remove(0);
    assert_eq!(c.params.wing.pitch_axis, PitchAxis::ChordFraction(0.25));
    assert_eq!(c.params.aero.profile_drag, 0.02);
    assert_eq!(c.params.aero.density, 998.0);
    // Defaults keep the earlier behaviour.
    let d = parse_cases(&case("", "")).unwrap().remove(0);
    assert_eq!(d.params.wing.pitch_axis, PitchAxis::SegmentAxis);
    assert_eq!(d.params.aero.profile_drag, 0.0);
    assert_eq!(d.params.aero.density, 1.225);
}

#[test]
fn out_of_range_values_name_the_field_and_range() {
    for (flight, wing, field, range) in [
        (
            "",
            "pitch_axis = 1.5",
            "wing.pitch_axis",
            "0 <= wing.pitch_axis <= 1",
        ),
        (
            "",
            "pitch_axis = -0.1",
            "wing.pitch_axis",
            "0 <= wing.pitch_axis <= 1",
        ),
        (
            "",
            "profile_drag = -0.01",
            "wing.profile_drag",
            "0 <= wing.profile_drag <= 2",
        ),
        (
            "",
            "profile_drag = 3.0",
            "wing.profile_drag",
            "0 <= wing.profile_drag <= 2",
        ),
        (
            "density = 2500.0",
            "",
            "flight.density",
            "0 <= flight.density <= 2000",
        ),
        (
            "density = -1.0",
            "",
            "flight.density",
            "0 <= flight.density <= 2000",
        ),
    ] {
        match parse_cases(&case(flight, wing)) {
            Err(e @ ConfigError::Invalid { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(field) && msg.contains(range), "{msg}");
            }
            other => panic!("{flight} {wing}: expected an invalid-field error, got {other:?}"),
        }
    }
}

#[test]
fn a_water_case_runs_and_its_loads_scale_with_density() {
    let run = |flight: &str| {
        let c = parse_cases(&case(flight, "")).unwrap().remove(0);
        simulate(&c.params, &mut |_| {}).unwrap()
    };
    let (air, water) = (run("density = 1.225"), run("density = 998.0"));
    let ratio = 998.0 / 1.225;
    let peak = air
        .records
        .iter()
        .map(|r| r.force.amax())
        .fold(0.0_f64, f64::max);
    assert!(peak > 0.0);
    for (a, w) in air.records.iter().zip(&water.records) {
        assert_eq!(a.gamma, w.gamma, "Γ does not depend on the density");
        assert!((w.force - a.force * ratio).amax() <= 1e-12 * peak * ratio);
        assert!((w.moment - a.moment * ratio).amax() <= 1e-12 * peak * ratio);
    }
}
