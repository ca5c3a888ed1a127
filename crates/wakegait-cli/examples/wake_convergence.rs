//! Time-step convergence of the free wake (issue 10, README "Free wake"): the built-in
//! `three-axes-rectangular` case, fully free (no frozen rows), 2 cycles, defaults otherwise,
//! run at its wake time step Δt_w and at Δt_w/2. Rows of W (the last cycle) are matched by
//! shedding step; the table gives the median and the 95th percentile of the distance over all
//! of W and by age. With a rolled-up wake (the default, issue 18 item 5) it also prints, per
//! cycle of age (0 = W), the distances of the vortex nodes (rows by shedding step, nodes by
//! kind in span order, `rollup::matched_nodes`), the largest change of a node's circulation
//! and the change of the rows' linear impulse (`rollup::rows_impulse`). README "Free wake",
//! round 6: `-- --cycles 3 'rollup = true'` and the physical variant
//! `'core_growth = "bhagwat-leishman";strain_correction = true'`.
//!
//! ```sh
//! cargo run --release -p wakegait-cli --example wake_convergence                  # defaults
//! cargo run --release -p wakegait-cli --example wake_convergence -- \
//!     'integrator = "adams-bashforth2"' 'core_growth_delta = 1.0'                   # variants
//! ```
//!
//! Each argument is one variant: extra `[wake]` lines (separated by `;`) applied to both runs;
//! `--cycles N`, `--elements N` and `--steps-per-cycle N` change the case. Δt_w/2 is a wake
//! step of k/2 aero steps if k is even, else the aero step is halved too. With
//! `--reference LINES` the second run is not at Δt_w/2 but the same case with LINES applied
//! after the variant's (e.g. `--reference 'far_wake = "every-stage"'` measures what the
//! extrapolated far wake changes at one time step).

use std::time::Instant;
use wakegait_core::simulation::simulate;
use wakegait_core::wake::Wake;
use wakegait_core::wake::rollup::{VortexKind, matched_nodes, rows_impulse};
use wakegait_io::config::{self, Case};

fn case(
    extra: &str,
    cycles: usize,
    elements: Option<usize>,
    spc: Option<usize>,
) -> Result<Case, Box<dyn std::error::Error>> {
    // A variant's `key = value` replaces the built-in case's line of that key (or is added to
    // its [wake] section).
    let mut text = config::DEFAULT_CASE_TOML.to_string();
    if extra.contains("core_growth =") {
        // Another law: the built-in file's constant-law line would conflict with it.
        text = text.replace("core_growth_delta = 500.0", "");
    }
    let mut text = config::with_overrides(&text, "wake", extra);
    text = text.replace("max_age_cycles = 1.0", "# (fully free: no frozen rows)");
    text = text.replace("age_action = \"freeze\"", "age_action = \"none\"");
    text = text.replace("cycles = 3", &format!("cycles = {cycles}"));
    if let Some(e) = elements {
        text = text.replace("elements = 40", &format!("elements = {e}"));
    }
    if let Some(s) = spc {
        text = text.replace("steps_per_cycle = 100", &format!("steps_per_cycle = {s}"));
    }
    text = text.replace("vtk = true", "vtk = false");
    text = text.replace("figures = true", "figures = false");
    let cases = config::parse_cases(&text)?;
    cases
        .into_iter()
        .find(|c| c.name == "three-axes-rectangular")
        .ok_or_else(|| "no three-axes-rectangular case".into())
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut cycles = 2usize;
    let mut elements = None;
    let mut spc = None;
    let mut reference: Option<String> = None;
    let mut variants = vec![];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || -> Result<usize, Box<dyn std::error::Error>> {
            Ok(args.next().ok_or(format!("{a} needs a value"))?.parse()?)
        };
        match a.as_str() {
            "--cycles" => cycles = value()?,
            "--elements" => elements = Some(value()?),
            "--steps-per-cycle" => spc = Some(value()?),
            "--reference" => reference = Some(args.next().ok_or("--reference needs lines")?),
            _ => variants.push(a),
        }
    }
    if variants.is_empty() {
        variants.push(String::new());
    }
    println!(
        "three-axes-rectangular, fully free, {cycles} cycles: W at Δt_w against Δt_w/2, \
         rows matched by shedding step [mm]"
    );
    println!(
        "{:>40} {:>9} {:>9} {:>7} {:>7}  by age (T/4 bins): median/p95",
        "variant", "median", "p95", "t_a [s]", "t_b [s]"
    );
    for v in &variants {
        let coarse = case(v, cycles, elements, spc)?;
        let k = coarse.params.wake.shed_interval;
        let fine = if let Some(r) = &reference {
            case(&format!("{v};{r}"), cycles, elements, spc)?
        } else if k.is_multiple_of(2) {
            let mut c = coarse.clone();
            c.params.wake.shed_interval = k / 2;
            c
        } else {
            let s = coarse.steps_per_cycle * 2;
            case(
                &format!("{v};shed_every_steps = {k}"),
                cycles,
                elements,
                Some(s),
            )?
        };
        let t = Instant::now();
        let a = simulate(&coarse.params, &mut |_| {})?;
        let ta = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let b = simulate(&fine.params, &mut |_| {})?;
        let tb = t.elapsed().as_secs_f64();
        // Step indices of the fine run are doubled when its aero step is halved.
        let scale = fine.steps_per_cycle / coarse.steps_per_cycle;
        let mut bw: Wake = b.final_wake.clone();
        if scale > 1 {
            bw.shed_step.iter_mut().for_each(|s| {
                *s = if (*s).is_multiple_of(scale) {
                    *s / scale
                } else {
                    usize::MAX / 2
                }
            });
            // Keep shed_step sorted for the binary search: drop unmatched rows.
            let keep: Vec<usize> = (0..bw.rows())
                .filter(|&r| bw.shed_step[r] != usize::MAX / 2)
                .collect();
            let mut w = Wake::new(bw.columns);
            for r in keep {
                w.shed(bw.shed_step[r], bw.row(r), bw.row_circulation(r));
            }
            bw = w;
        }
        let aw = &a.final_wake;
        let last = aw.shed_step.last().copied().unwrap_or(0);
        let spc_a = coarse.steps_per_cycle;
        // W: the rows shed during the last cycle (WakeStructure::from_wake's choice).
        let since = (last + 1).saturating_sub(spc_a);
        let d = aw.matched_row_distances(&bw, since);
        let mut all: Vec<f64> = d.iter().map(|x| x.2 * 1e3).collect();
        all.sort_by(f64::total_cmp);
        let label = if v.is_empty() {
            "(defaults)"
        } else {
            v.as_str()
        };
        print!(
            "{label:>40} {:>9.3} {:>9.3} {ta:>7.2} {tb:>7.2} ",
            percentile(&all, 0.5),
            percentile(&all, 0.95)
        );
        for bin in 0..4 {
            let mut s: Vec<f64> = d
                .iter()
                .filter(|x| {
                    let age = (last - x.0) as f64 / spc_a as f64;
                    age >= bin as f64 * 0.25 && age < (bin + 1) as f64 * 0.25
                })
                .map(|x| x.2 * 1e3)
                .collect();
            s.sort_by(f64::total_cmp);
            print!(" {:.2}/{:.2}", percentile(&s, 0.5), percentile(&s, 0.95));
        }
        println!();
        // The rolled-up wake (issue 18 item 5), per cycle of age (0 = W, the youngest full
        // cycle): node distances (rows by shedding step, nodes by kind), the largest change
        // of a node's circulation relative to the row's largest, and the rows' impulse.
        if aw.rolled_rows() > 0 && scale == 1 {
            for age in 0..cycles {
                let end = (last + 1).saturating_sub(age * spc_a);
                let start = end.saturating_sub(spc_a);
                let (pairs, unmatched) = matched_nodes(aw, &bw, start);
                let pairs: Vec<_> = pairs.iter().filter(|p| p.shed_step < end).collect();
                let mut dist: Vec<f64> = pairs.iter().map(|p| p.distance * 1e3).collect();
                dist.sort_by(f64::total_cmp);
                let gscale = pairs
                    .iter()
                    .fold(0.0f64, |m, p| m.max(p.gamma.0.abs()).max(p.gamma.1.abs()));
                let dg = pairs
                    .iter()
                    .fold(0.0f64, |m, p| m.max((p.gamma.0 - p.gamma.1).abs()));
                // The fine run's rows up to the coarse run's last shed (same time span).
                let ia = rows_impulse(aw, start..end);
                let ib = rows_impulse(&bw, start..end);
                let tips: Vec<f64> = {
                    let mut v: Vec<f64> = pairs
                        .iter()
                        .filter(|p| p.kind == VortexKind::Tip)
                        .map(|p| p.distance * 1e3)
                        .collect();
                    v.sort_by(f64::total_cmp);
                    v
                };
                println!(
                    "{:>40}  age {age}-{} T: nodes {:.2}/{:.2} mm (tips {:.2}/{:.2}), \
                     dGamma {:.2e} of {gscale:.3}, impulse {:.2} %, {} pairs, {unmatched} rows \
                     split differently",
                    "",
                    age + 1,
                    percentile(&dist, 0.5),
                    percentile(&dist, 0.95),
                    percentile(&tips, 0.5),
                    percentile(&tips, 0.95),
                    dg / gscale.max(1e-300),
                    100.0 * (ia - ib).norm() / ib.norm().max(1e-300),
                    pairs.len(),
                );
            }
        }
    }
    Ok(())
}
