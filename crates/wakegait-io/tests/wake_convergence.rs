//! Time-step convergence of the free wake (issue 10; README "Free wake").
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
//!   at this resolution the time integrator is not what limits the convergence, see README).
//!   The growth law itself is pinned exactly in `wakegait-core/tests/core_growth.rs`.

use wakegait_core::simulation::simulate;
use wakegait_io::config::{self, Case};

fn case(elements: usize, steps_per_cycle: usize, shed: Option<usize>) -> Case {
    let mut text = config::DEFAULT_CASE_TOML.to_string();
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
    let last = *a.shed_step.last().unwrap();
    let since = (last + 1).saturating_sub(coarse.steps_per_cycle);
    let mut d: Vec<f64> = a
        .matched_row_distances(&b, since)
        .iter()
        .map(|x| x.2)
        .collect();
    assert!(d.len() >= coarse.steps_per_cycle / k * (elements + 1) / 2);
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
