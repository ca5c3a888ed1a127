//! The UVLM's steady elliptic wing against the closed forms (DESIGN.md §5b; issue 19 item 4).
//!
//! Flat elliptic plate, AR = b/c̄ = 8 (c̄ = 0.15 m, b = 1.2 m), α = 3° (body pitch), U = 1 m/s,
//! prescribed planar wake, Δt = c̄/U, run for 6 spans of travel (48 steps), cosine spacing.
//! Coefficients on the exact planform area S = b c̄, q = ½ρU².
//!
//! References: C_L from Helmbold's lifting-surface slope C_Lα = 2π AR/(2 + √(AR² + 4)), not
//! Prandtl's lifting line 2π AR/(AR + 2): a vortex lattice is a lifting surface, and at AR 8
//! the two closed forms differ by 2.4 %, more than the discretization error to be resolved
//! (Prandtl's is the AR → ∞ limit of Helmbold's). Induced drag: C_Di = C_L²/(π AR) (e = 1, the
//! elliptic loading), compared with the UVLM's own C_L, i.e. the span efficiency
//! e = C_L²/(π AR C_Di) of the near-field (Kutta–Joukowski on the bound legs) drag.
//!
//! Kernels: singular bound rings (K&P's classic VLM) and a singular wake without core growth,
//! for the closed forms. The default bound core (Vatistas 0.12 c̄/m, capped per edge) diverged
//! exponentially on this planform with cosine spacing at Δt ≤ 0.25 c̄/U until its radius was
//! also capped at half the chord of the rings it bounds (round 7; before: C_L 4.9·10³³ after
//! 2 spans at m = 4, n = 20): `default_bound_core_is_stable_at_small_time_steps` checks it.
//!
//! Measured (`elliptic_wing_table`; Helmbold C_L = 0.25687, Prandtl 0.26319), m = 2, with the
//! trailing ring's rear leg along the plate (uvlm.rs `TrailingLeg::StepFraction`; round 8):
//!
//! | n (spanwise) | C_L | vs Helmbold | e − 1 |
//! |---|---|---|---|
//! | 10 | 0.256234 | −0.25 % | 0.139 |
//! | 20 | 0.254643 | −0.87 % | 0.073 |
//! | 40 | 0.252952 | −1.52 % | 0.040 |
//! | 80 | 0.251858 | −1.95 % | 0.023 |
//! | 160 | 0.251238 | −2.19 % | 0.015 |
//!
//! C_L's successive differences 1.59, 1.69, 1.09, 0.62 ·10⁻³: about first order in 1/n once
//! n ≥ 40 (ratio 1.76), limit (Richardson) ≈ 0.2504, −2.5 % from Helmbold's formula (itself an
//! approximate lifting-surface correction). e − 1 → 0 at order ≈ 0.6–0.9 in 1/n (ratios 1.9,
//! 1.8, 1.7, 1.6; at m = 1: 2.1, 2.1, 2.2, 2.7). Chordwise at n = 20: C_L 0.254595, 0.254643,
//! 0.254647, 0.254647 for m = 1, 2, 4, 8 (converged in m long before n), e − 1 = 0.062, 0.073,
//! 0.071, 0.068. The starting vortex and Δt: at n = 40, 20 spans of travel at Δt = 0.5 c̄/U
//! give C_L +0.04 % and e − 1 0.042 instead of 0.040 (a bias common to all resolutions);
//! Δt = 0.25 … 1 c̄/U moves C_L by ≤ 0.035 %. With the rear leg along the kinematic V_rel (the
//! free stream, 3° off the plate; before round 8's change) the rows were 0.256291, 0.254717,
//! 0.253064, 0.252048, 0.251564 (differences ratio 2.1, limit ≈ 0.2511, and uniform spacing
//! converged to the same value): the near wake's direction at the trailing edge moves C_L by
//! 0.02–0.13 %.

mod common;

use wakegait_core::aero::{AeroModel, AeroParams};
use wakegait_core::biot_savart::CoreModel;
use wakegait_core::geometry::Planform;
use wakegait_core::simulation::{CaseParams, SolverParams, simulate};
use wakegait_core::uvlm::{BoundCore, UvlmParams};
use wakegait_core::wake::{WakeMode, WakeParams};

use std::f64::consts::PI;

const C: f64 = 0.15;
const AR: f64 = 8.0;
const ALPHA_DEG: f64 = 3.0;
/// Δt in c̄/U and the run's length in spans (module docs: the converged steady state does not
/// depend on Δt; the starting vortex 6 spans behind leaves a bias common to all resolutions).
const DT_CHORDS: f64 = 1.0;
const TRAVEL_SPANS: f64 = 6.0;

/// `m` × `elements` panels, Δt = `dt_chords` c̄/U, run for `travel_spans` spans.
fn elliptic_case(m: usize, elements: usize, dt_chords: f64, travel_spans: f64) -> CaseParams {
    let mut case = common::rigid_case(Planform::Elliptic, AR * C, C, ALPHA_DEG.to_radians());
    let dt = dt_chords * C;
    case.aero = AeroParams {
        model: AeroModel::Uvlm(UvlmParams {
            chordwise_panels: m,
            bound_core: BoundCore::Model(CoreModel::None),
            ..UvlmParams::default()
        }),
        added_mass: false,
        ..AeroParams::default()
    };
    case.solver = SolverParams {
        elements,
        time_step: dt,
        steps: (travel_spans * case.wing.span / dt).round() as usize,
    };
    case.wake = WakeParams {
        mode: WakeMode::Prescribed,
        core: CoreModel::None,
        core_growth: None,
        ..WakeParams::default()
    };
    case
}

/// (C_L, e) of the last step: C_L on S = b c̄, e = C_L²/(π AR C_Di).
fn lift_and_efficiency(m: usize, n: usize) -> (f64, f64) {
    lift_and_efficiency_at(m, n, DT_CHORDS, TRAVEL_SPANS)
}

fn lift_and_efficiency_at(m: usize, n: usize, dt_chords: f64, travel_spans: f64) -> (f64, f64) {
    let case = elliptic_case(m, n, dt_chords, travel_spans);
    let r = simulate(&case, &mut |_| {}).unwrap();
    let f = r.records.last().unwrap().force;
    let qs = 0.5 * 1.225 * case.wing.span * case.wing.mean_chord;
    let (cl, cdi) = (f.z / qs, -f.x / qs);
    (cl, cl * cl / (PI * AR * cdi))
}

fn helmbold() -> f64 {
    2.0 * PI * AR / (2.0 + (AR * AR + 4.0).sqrt()) * ALPHA_DEG.to_radians()
}

/// Spanwise refinement n = 40, 80, 160 at m = 2 (≈ 5 s in the test profile).
#[test]
fn elliptic_wing_lift_and_induced_drag_converge_in_spanwise_panels() {
    let runs: Vec<(f64, f64)> = [40, 80, 160]
        .iter()
        .map(|&n| lift_and_efficiency(2, n))
        .collect();
    let h = helmbold();
    for ((cl, e), n) in runs.iter().zip([40, 80, 160]) {
        println!(
            "n {n}: C_L {cl:.6} ({:+.2} % vs Helmbold), e {e:.4}",
            100.0 * (cl / h - 1.0)
        );
    }
    // C_L within 3 % of Helmbold: measured −1.5 … −2.2 %, converging to −2.5 % (module docs).
    for (cl, _) in &runs {
        assert!((cl / h - 1.0).abs() < 0.03, "C_L {cl} vs Helmbold {h}");
    }
    // First order in 1/n: the ratio of successive differences is 2 (measured 1.76; 2.10
    // with the rear leg along the free stream, module docs).
    let (d1, d2) = (runs[0].0 - runs[1].0, runs[1].0 - runs[2].0);
    let ratio = d1 / d2;
    assert!((1.6..2.5).contains(&ratio), "difference ratio {ratio}");
    // Span efficiency → 1 from above, monotonically (measured e − 1 = 0.040, 0.023, 0.015).
    let excess: Vec<f64> = runs.iter().map(|r| r.1 - 1.0).collect();
    assert!(excess[0] > excess[1] && excess[1] > excess[2] && excess[2] > 0.0);
    assert!(excess[2] < 0.02, "e − 1 = {} at n = 160", excess[2]);
}

/// Chordwise refinement m = 1, 2, 4 at n = 20: C_L's successive differences shrink and are
/// far below the spanwise discretization error (measured 4.8·10⁻⁵, 3.7·10⁻⁶).
#[test]
fn elliptic_wing_lift_converges_in_chordwise_panels() {
    let cl: Vec<f64> = [1, 2, 4]
        .iter()
        .map(|&m| lift_and_efficiency(m, 20).0)
        .collect();
    let (d1, d2) = ((cl[1] - cl[0]).abs(), (cl[2] - cl[1]).abs());
    println!("C_L {cl:?}, differences {d1:.2e} {d2:.2e}");
    assert!(d2 < d1 && d1 < 5e-4 * cl[2], "{cl:?}");
}

/// The whole table of the module docs (n = 10 … 160, m = 1 … 8).
#[test]
#[ignore = "table, ≈ 30 s in release: cargo test --release -p wakegait-core --test validation_uvlm_elliptic -- --ignored --nocapture"]
fn elliptic_wing_table() {
    let h = helmbold();
    println!(
        "Helmbold C_L {h:.5}, Prandtl {:.5}",
        2.0 * PI * AR / (AR + 2.0) * ALPHA_DEG.to_radians()
    );
    for (dt, travel) in [(1.0, 6.0), (0.5, 10.0), (0.5, 20.0), (0.25, 10.0)] {
        let (cl, e) = lift_and_efficiency_at(2, 40, dt, travel);
        println!(
            "m 2 n 40, Δt {dt} c̄/U, {travel} spans: C_L {cl:.6}, e − 1 = {:.4}",
            e - 1.0
        );
    }
    for m in [1, 2, 4, 8] {
        for n in [10, 20, 40, 80, 160] {
            if m == 8 && n == 160 {
                continue;
            }
            let (cl, e) = lift_and_efficiency(m, n);
            println!(
                "m {m} n {n:3}: C_L {cl:.6} ({:+.2} % vs Helmbold), e − 1 = {:.4}",
                100.0 * (cl / h - 1.0),
                e - 1.0
            );
        }
    }
}

/// The default bound core (Vatistas 0.12 c̄/m, capped per edge at half the strip's width and
/// half each bordering ring's chord, uvlm.rs "Bound cores") at small time steps: m = 4,
/// n = 20, Δt = 0.25 and 0.1 c̄/U, 2 spans of travel. Before the chord cap this case diverged
/// exponentially (C_L 4.9·10³³ at Δt = 0.25 c̄/U: the 0.03 c̄ core was wider than the elliptic
/// tip's 0.02 c̄ panels and flattened their own bound legs' influence). Bounds: no step's
/// |C_L| above 1.5 × Helmbold's (a divergence passes it within a few steps; the impulsive
/// start settles from below), and the last C_L within 1 % of the singular kernel's at the
/// same panels and step (measured +0.16 %, +0.11 %: the core's own discretization effect).
#[test]
fn default_bound_core_is_stable_at_small_time_steps() {
    let h = helmbold();
    for dt in [0.25, 0.1] {
        let mut case = elliptic_case(4, 20, dt, 2.0);
        if let AeroModel::Uvlm(p) = &mut case.aero.model {
            p.bound_core = BoundCore::DEFAULT;
        }
        let r = simulate(&case, &mut |_| {}).unwrap();
        let qs = 0.5 * 1.225 * case.wing.span * case.wing.mean_chord;
        let cl: Vec<f64> = r.records.iter().map(|s| s.force.z / qs).collect();
        let peak = cl.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        let last = *cl.last().unwrap();
        let (singular, _) = lift_and_efficiency_at(4, 20, dt, 2.0);
        println!(
            "dt {dt} c/U: default core C_L {last:.6} (peak {peak:.6}), singular {singular:.6}, {:+.3} %",
            100.0 * (last / singular - 1.0)
        );
        assert!(peak <= 1.5 * h, "dt {dt}: peak |C_L| {peak}");
        assert!(
            (last / singular - 1.0).abs() <= 0.01,
            "dt {dt}: {last} vs {singular}"
        );
    }
}
