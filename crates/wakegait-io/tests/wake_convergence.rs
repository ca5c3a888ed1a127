//! Time-step convergence of the free wake (issue 10; docs/free-wake.md, "Convergence").
//!
//! These tests pin the **lattice** model of issue 10 (constant δ = 500, no roll-up), kept as
//! an option since issue 18 made the roll-up the default (the core growth default is still
//! δ = 500: the Bhagwat–Leishman law does not converge, docs/free-wake.md, "Round 7").
//!
//! Case: the built-in `three-axes-rectangular` case (rectangular wing, 0.34 m span, 0.15 m
//! chord, U = 1 m/s, f = 2 Hz), fully free (no frozen rows), 2 cycles, every other `[wake]`
//! key at its default. Quantity: W (the rows of the last cycle) at the default wake time step
//! Δt_w and at Δt_w/2 (k/2 aero steps when k is even, else the aero step halved too), rows
//! matched by shedding step: median and 95th percentile of the point distances over all of W.
//!
//! - `converges_at_the_default_resolution` (ignored, ~1 min in release): the issue's
//!   criterion, median < 1 mm and p95 < 5 mm at 40 elements and 100 steps per cycle (measured
//!   0.45 / 4.0 mm; `cargo run --release -p wakegait-cli --example wake_convergence`).
//! - `converges_at_a_coarse_resolution` (16 elements, 50 steps per cycle, so Δt_w = T/50
//!   against T/100 with the aero step halved too): measured median 0.43 mm, p95 4.4 mm.
//!   Tolerances 0.8 mm and 6 mm: the classical ring circulation (`at-shedding`, first order)
//!   gives 1.54 / 7.3 mm and OLAF's default growth δ = 100 gives 1.8 / 103 mm, so either
//!   regression fails here. Adams–Bashforth 2 instead of RK4 gives 0.33 / 3.4 mm (it passes:
//!   at this resolution the time integrator is not what limits the convergence, see
//!   docs/free-wake.md, "Convergence").
//!   The growth law itself is pinned exactly in `wakegait-core/tests/core_growth.rs`.

use wakegait_core::simulation::simulate;
use wakegait_io::config::{self, Case};

fn case(elements: usize, steps_per_cycle: usize, shed: Option<usize>) -> Case {
    case_with(elements, steps_per_cycle, shed, "")
}

/// As [`case`], with `wake_lines` added to the `[wake]` section.
fn case_with(
    elements: usize,
    steps_per_cycle: usize,
    shed: Option<usize>,
    wake_lines: &str,
) -> Case {
    // The lattice model these tests pin: constant δ = 500, no roll-up (the defaults before
    // issue 18; a sheet at the physical δ does not converge pointwise, DESIGN.md §6).
    let lines = format!(
        "core_growth = \"constant\"\ncore_growth_delta = 500.0\nrollup = false\n{wake_lines}"
    );
    let mut text = config::with_overrides(config::DEFAULT_CASE_TOML, "wake", &lines);
    text = text.replace("max_age_cycles = 1.0", "");
    text = text.replace("age_action = \"freeze\"", "age_action = \"none\"");
    text = text.replace("cycles = 3", "cycles = 2");
    text = text.replace("elements = 40", &format!("elements = {elements}"));
    text = text.replace(
        "steps_per_cycle = 100",
        &format!("steps_per_cycle = {steps_per_cycle}"),
    );
    // The file states the default wake time step for 100 steps per cycle; let the default
    // rule choose it here unless a value is asked for.
    let k = shed
        .map(|k| format!("shed_every_steps = {k}"))
        .unwrap_or_default();
    text = text.replace("shed_every_steps = 2", &k);
    text = text.replace("vtk = true", "vtk = false");
    text = text.replace("figures = true", "figures = false");
    config::parse_cases(&text)
        .unwrap()
        .into_iter()
        .find(|c| c.name == "three-axes-rectangular")
        .unwrap()
}

/// (median, p95) [m] of the distances between W at the default Δt_w and at Δt_w/2.
fn halving_difference(elements: usize, steps_per_cycle: usize) -> (f64, f64) {
    let coarse = case(elements, steps_per_cycle, None);
    let k = coarse.params.wake.shed_interval;
    let (fine, scale) = if k.is_multiple_of(2) {
        (case(elements, steps_per_cycle, Some(k / 2)), 1)
    } else {
        (case(elements, 2 * steps_per_cycle, Some(k)), 2)
    };
    let a = simulate(&coarse.params, &mut |_| {}).unwrap().final_wake;
    let mut b = simulate(&fine.params, &mut |_| {}).unwrap().final_wake;
    if scale == 2 {
        // Fine steps are half as long: step 2s of the fine run is step s of the coarse one.
        let mut w = wakegait_core::wake::Wake::new(b.columns);
        for r in 0..b.rows() {
            if b.shed_step[r].is_multiple_of(2) {
                w.shed(b.shed_step[r] / 2, b.row(r), b.row_circulation(r));
            }
        }
        b = w;
    }
    w_distances(&a, &b, coarse.steps_per_cycle, k, elements)
}

/// (median, p95) [m] of the distances between the rows of W (the last cycle of `a`) and their
/// partners in `b`.
fn w_distances(
    a: &wakegait_core::wake::Wake,
    b: &wakegait_core::wake::Wake,
    steps_per_cycle: usize,
    k: usize,
    elements: usize,
) -> (f64, f64) {
    let last = *a.shed_step.last().unwrap();
    let since = (last + 1).saturating_sub(steps_per_cycle);
    let mut d: Vec<f64> = a
        .matched_row_distances(b, since)
        .iter()
        .map(|x| x.2)
        .collect();
    assert!(d.len() >= steps_per_cycle / k * (elements + 1) / 2);
    d.sort_by(f64::total_cmp);
    let at = |p: f64| d[((d.len() - 1) as f64 * p).round() as usize];
    (at(0.5), at(0.95))
}

#[test]
fn converges_at_a_coarse_resolution() {
    let (median, p95) = halving_difference(16, 50);
    assert!(median < 0.8e-3, "median {median:e} m");
    assert!(p95 < 6e-3, "p95 {p95:e} m");
}

#[test]
#[ignore = "about a minute in release; the issue's criterion at the default resolution"]
fn converges_at_the_default_resolution() {
    let (median, p95) = halving_difference(40, 100);
    assert!(median < 1e-3, "median {median:e} m");
    assert!(p95 < 5e-3, "p95 {p95:e} m");
}

/// (median, p95) [m] of W with the extrapolated far wake (`lines` added) against every stage
/// summed, at T/50 (50 aero steps per cycle, a row every step).
fn far_wake_difference(elements: usize, lines: &str) -> (f64, f64) {
    let run = |lines: &str| {
        let c = case_with(elements, 50, Some(1), lines);
        simulate(&c.params, &mut |_| {}).unwrap().final_wake
    };
    let a = run(lines);
    let b = run("far_wake = \"every-stage\"");
    w_distances(&a, &b, 50, 1, elements)
}

/// The extrapolated far wake (default, `wake_step.rs` "Far wake") against summing every stage.
/// Its error is set by the bound ε on Ω·Δt_w of the extrapolated rows, not by Δt_w (the
/// split age scales with Δt_w). Measured at 40 elements (`wake_convergence --reference
/// 'far_wake = "every-stage"'`): ε = 0.1 0.034/0.084 mm, ε = 0.3 0.15/0.71 mm; holding the old
/// rows' velocity constant over the step instead of extrapolating it gives 0.29/0.95 mm, so
/// the bounds below (0.05/0.3 mm, a tenth of the time-step error) fail without the slope.
#[test]
fn extrapolated_far_wake_is_far_below_the_time_step_error() {
    let (m1, p1) = far_wake_difference(16, "");
    let (m3, p3) = far_wake_difference(16, "far_wake_omega_dt = 0.3");
    eprintln!("extrapolated vs every stage at T/50: eps 0.1 {m1:e}/{p1:e} m, 0.3 {m3:e}/{p3:e} m");
    // A tenth of the wake's own time-step error at T/50 (median 0.43 mm, p95 4.4 mm).
    assert!(m1 < 0.05e-3 && p1 < 0.3e-3, "eps 0.1: {m1:e} / {p1:e} m");
    // The error follows ε.
    assert!(m3 > 2.0 * m1 && p3 > 2.0 * p1, "eps 0.3: {m3:e} / {p3:e} m");
}

/// The built-in case at its defaults (rolled-up wake, δ = 500, every row free), 16 elements,
/// 100 steps per cycle, 2 cycles, a row every `shed` steps.
fn rolled_case(shed: usize) -> Case {
    let mut text = config::DEFAULT_CASE_TOML.to_string();
    text = text.replace("cycles = 3", "cycles = 2");
    text = text.replace("elements = 40", "elements = 16");
    text = text.replace(
        "shed_every_steps = 2",
        &format!("shed_every_steps = {shed}"),
    );
    text = text.replace("vtk = true", "vtk = false");
    text = text.replace("figures = true", "figures = false");
    config::parse_cases(&text)
        .unwrap()
        .into_iter()
        .find(|c| c.name == "three-axes-rectangular")
        .unwrap()
}

/// Issue 18 item 5 for the default (rolled-up) wake: W's vortex nodes (rows by shedding step,
/// nodes by kind), its circulation-weighted vortex centroids (`rollup::matched_vortices`) and
/// its impulse between Δt_w = T/50 and T/100. Measured (`cargo run --release -p
/// wakegait-cli --example wake_convergence -- --cycles 2 --elements 16 '' 'core_growth =
/// "bhagwat-leishman";strain_correction = false'`, 2026-12-22): nodes 0.39/2.85 mm
/// median/p95, centroids ≤ 1.95 mm, impulse 1.92 %; at the physical δ (Bhagwat–Leishman)
/// 14/78 mm, 22 mm and 21 %, so the bounds (the 1 mm / 5 mm for the nodes, 5 mm for
/// the centroids, 3 % for the impulse) fail for the physical law and pass for δ = 500.
#[test]
fn rolled_up_wake_converges_under_halving_of_the_wake_time_step() {
    use wakegait_core::wake::rollup::{matched_nodes, matched_vortices, rows_impulse};
    let a = simulate(&rolled_case(2).params, &mut |_| {})
        .unwrap()
        .final_wake;
    let b = simulate(&rolled_case(1).params, &mut |_| {})
        .unwrap()
        .final_wake;
    let end = a.shed_step.last().unwrap() + 1;
    let start = end - 100;
    let (pairs, unmatched) = matched_nodes(&a, &b, start);
    assert!(pairs.len() > 200, "{} node pairs", pairs.len());
    assert_eq!(unmatched, 0, "rows split differently");
    let mut d: Vec<f64> = pairs.iter().map(|p| p.distance).collect();
    d.sort_by(f64::total_cmp);
    let at = |p: f64| d[((d.len() - 1) as f64 * p).round() as usize];
    let (median, p95) = (at(0.5), at(0.95));
    let vortices = matched_vortices(&a, &b, start..end);
    assert!(vortices.len() >= 10, "{} vortices", vortices.len());
    let centroid = vortices
        .iter()
        .fold(0.0f64, |m, v| m.max((v.centroid.0 - v.centroid.1).norm()));
    let (ia, ib) = (rows_impulse(&a, start..end), rows_impulse(&b, start..end));
    let impulse = (ia - ib).norm() / ib.norm();
    eprintln!(
        "rolled-up W, T/50 vs T/100: nodes {median:e}/{p95:e} m, centroids {centroid:e} m, \
         impulse {impulse:e}"
    );
    assert!(median < 1e-3 && p95 < 5e-3, "nodes {median:e} / {p95:e} m");
    assert!(centroid < 5e-3, "vortex centroids {centroid:e} m");
    assert!(impulse < 0.03, "impulse {impulse:e}");
}
