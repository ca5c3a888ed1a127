//! Validation: the half-stroke metrics of DESIGN.md §12 (`metrics`).
//!
//! The paper-case three-axes rectangular wing with a prescribed wake (16 elements, 40 steps per
//! cycle, 2 cycles), so the shed rings lie exactly on the trailing-edge path:
//! 1. [`rings_shed_in`] splits the rings of the last cycle into the two half-strokes with no
//!    ring lost or counted twice, each by the half-stroke of the step its front row was shed in
//!    (the tip rule, [`HalfStroke::of`]).
//! 2. [`half_stroke_volumes`] as shed (σ0): both half-strokes enclose vorticity above 100 1/s,
//!    and for a symmetric gait ω_x is antisymmetric about y = 0, so the ω_x ≥ +100 and
//!    ω_x ≤ −100 volumes agree to the grid's discretization (tolerance 3 %: the marching-cubes
//!    volume on a grid of ≤ 2·10⁵ points whose nodes need not be symmetric; measured ~0.3 %
//!    on the default run).
//! 3. With the default core growth (δ = 500) the vorticity has diffused: every volume is
//!    smaller than the as-shed one (the reason docs/paper-comparison.md, "Volumes",
//!    gives for reading the as-shed numbers).
//! 4. [`cycle_loads`] of a steady rigid elliptic wing (AR 8, α = 3°, no wake, settled for 600
//!    semichords as in `validation_aero.rs`): C_L = 2π sin α/(1 + 2/AR) within 1e-4 relative
//!    and C_T = −C_Di = −C_L²/(π AR) within 2e-3 relative (the tolerances of the lifting-line
//!    test there: linear model, force tilt O(δ²)); a steady wing needs no flapping power, so
//!    η and L̄/P̄ are undefined (`None`) unless round-off makes P̄ positive.

mod common;

use wakegait_core::geometry::Planform;
use wakegait_core::kinematics::{Morphing, presets};
use wakegait_core::metrics::{HalfStroke, cycle_loads, half_stroke_volumes, rings_shed_in};
use wakegait_core::simulation::simulate;
use wakegait_core::wake::WakeMode;

#[test]
fn half_strokes_partition_the_last_cycle_and_enclose_symmetric_volumes() {
    let spc = 40;
    let mut case = common::paper_case(
        Morphing::ThreeAxes(presets::three_axes()),
        Planform::Rectangular,
        16,
        spc,
        2,
    );
    case.wake.mode = WakeMode::Prescribed;
    let r = simulate(&case, &mut |_| {}).unwrap();
    let last = r.records.len() - 1;
    let first = last - spc;

    // 1. Partition of the last cycle's rings.
    let mut counted = 0;
    for half in [HalfStroke::Down, HalfStroke::Up] {
        let parts = rings_shed_in(&r, spc, half);
        assert!(!parts.is_empty(), "{half:?}: no rings");
        for w in &parts {
            // A part holds rows a−1..=b: rings a..=b, each named by its front row.
            for &step in &w.shed_step[1..] {
                assert!(step > first && step <= last);
                assert_eq!(HalfStroke::of(&r.records[step]), half, "step {step}");
                counted += 1;
            }
        }
    }
    let in_cycle = r
        .final_wake
        .shed_step
        .iter()
        .filter(|&&s| s > first && s <= last)
        .count();
    assert_eq!(counted, in_cycle);

    // 2. As shed: non-zero, antisymmetric ω_x.
    let levels = [100.0, -100.0];
    let shed = half_stroke_volumes(&r, spc, &case.wake, &levels, 200_000, 0.1, true)
        .unwrap()
        .unwrap();
    for (name, v) in [("down", &shed.downstroke), ("up", &shed.upstroke)] {
        eprintln!("{name}: V(+100) {:.4e} m³, V(−100) {:.4e} m³", v[0], v[1]);
        assert!(v[0] > 0.0 && v[1] > 0.0, "{name}: {v:?}");
        assert!((v[0] / v[1] - 1.0).abs() < 0.03, "{name}: {v:?}");
    }

    // 3. Grown cores (the default δ = 500): less vorticity above the levels.
    assert!(case.wake.core_growth.is_some());
    let grown = half_stroke_volumes(&r, spc, &case.wake, &levels, 200_000, 0.1, false)
        .unwrap()
        .unwrap();
    for (g, s) in grown
        .downstroke
        .iter()
        .chain(&grown.upstroke)
        .zip(shed.downstroke.iter().chain(&shed.upstroke))
    {
        assert!(g < s, "grown {g} vs as shed {s}");
    }
}

#[test]
fn cycle_coefficients_of_a_steady_elliptic_wing_match_lifting_line() {
    use std::f64::consts::PI;
    let (alpha, ar, mean_chord) = (3f64.to_radians(), 8.0, 0.1);
    let span = ar * mean_chord;
    let case = common::settled_elliptic_case(span, mean_chord, alpha);
    let r = simulate(&case, &mut |_| {}).unwrap();
    // The last 20 steps are settled to 1e-12: their mean is the steady state.
    let loads = cycle_loads(&r, 20, case.aero.density, case.body.speed);
    let ar_exact = span * span / loads.reference_area;
    let cl = 2.0 * PI * alpha.sin() / (1.0 + 2.0 / ar_exact);
    assert_close!(loads.lift_coefficient, cl, 1e-4, 0.0);
    assert_close!(
        loads.thrust_coefficient,
        -cl * cl / (PI * ar_exact),
        2e-3,
        0.0
    );
    assert_close!(
        loads.dynamic_pressure,
        0.5 * case.aero.density * case.body.speed.powi(2),
        1e-15,
        0.0
    );
    assert_close!(
        loads.force.z,
        cl * loads.dynamic_pressure * loads.reference_area,
        1e-4,
        0.0
    );
    assert!(
        loads.power.abs() < 1e-12 * loads.force.norm(),
        "P = {}",
        loads.power
    );
    if loads.power <= 0.0 {
        assert!(loads.propulsive_efficiency.is_none() && loads.lift_per_power.is_none());
    }
}
