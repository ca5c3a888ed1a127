//! The paper comparison (DESIGN.md §12): the shed vortex strengths of the three default wings.
//!
//! The strengths come from the bound circulation, which the wake does not feed back into
//! (DESIGN.md §6), so the cases run here without a wake (fast) and give the same numbers as the
//! free-wake default run.

use wakegait_core::metrics::vortex_strengths;
use wakegait_core::simulation::simulate;
use wakegait_core::wake::WakeMode;
use wakegait_io::config::{DEFAULT_CASE_TOML, parse_cases};

fn strengths() -> Vec<(String, f64, f64, f64)> {
    parse_cases(DEFAULT_CASE_TOML)
        .unwrap()
        .into_iter()
        .map(|mut c| {
            c.params.wake.mode = WakeMode::Off;
            c.params.snapshot_steps.clear();
            let r = simulate(&c.params, &mut |_| {}).unwrap();
            let s = vortex_strengths(r.last_cycle(c.steps_per_cycle));
            eprintln!(
                "{}: downstroke {:.5} upstroke {:.5} positive {:.5} negative {:.5} m²/s",
                c.name, s.downstroke, s.upstroke, s.peak_positive, s.peak_negative
            );
            (c.name, s.downstroke, s.upstroke, s.peak_negative)
        })
        .collect()
}

#[test]
fn paper_case_vortex_strength_ordering() {
    let s = strengths();
    let get = |n: &str| s.iter().find(|x| x.0 == n).map(|x| (x.1, x.2)).unwrap();
    let negative = |n: &str| s.iter().find(|x| x.0 == n).map(|x| x.3).unwrap();
    let (_, one_up) = get("one-axis-rectangular");
    let (rect_down, rect_up) = get("three-axes-rectangular");
    let (robot_down, robot_up) = get("three-axes-robot");
    // The seed's observations (DESIGN.md §12): the one-axis wing sheds the largest upstroke
    // vortices and the robot design the smallest — the model agrees.
    assert!(
        one_up > rect_up && rect_up > robot_up,
        "upstroke: {one_up} > {rect_up} > {robot_up}"
    );
    // The seed also reports the robot's downstroke vortices larger than the rectangular
    // three-axes wing's. The model disagrees (docs/paper-comparison.md, "Why the peak metric
    // disagrees on the downstroke"): the designed armwing
    // (c_p = 0.1763 m > c̄, tip chord 0.0976 m) carries less chord where the wing moves
    // fastest, and the linear model's Γ = ½ U c C_L follows the chord, so its downstroke peak
    // is 4.5 % lower. Pinned at today's values on Aerobat's wing pose with half-strokes by the
    // tip (regression pin, 1e-3 relative: the time integrator changes them by < 1e-5).
    assert!(
        robot_down < rect_down,
        "documented disagreement: robot {robot_down} vs rectangular {rect_down}"
    );
    // Sign-resolved (README): the negative-lift vortex is weakest for the one-axis wing. Pins.
    for (name, pin) in [
        ("one-axis-rectangular", 0.07685),
        ("three-axes-rectangular", 0.09738),
        ("three-axes-robot", 0.09161),
    ] {
        let got = negative(name);
        assert!(
            (got - pin).abs() < 1e-3 * pin,
            "{name}: pin {pin}, measured {got}"
        );
    }
    for (got, pin) in [
        (one_up, 0.13321),
        (rect_up, 0.11931),
        (robot_up, 0.11403),
        (rect_down, 0.12232),
        (robot_down, 0.11680),
    ] {
        assert!((got - pin).abs() < 1e-3 * pin, "pin {pin}: measured {got}");
    }
}
