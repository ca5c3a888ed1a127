//! Time-step convergence of the free wake (issue 10, docs/free-wake.md): the built-in
//! `three-axes-rectangular` case, fully free (no frozen rows), 2 cycles, defaults otherwise,
//! run at its wake time step Δt_w and at Δt_w/2. Rows of W (the last cycle) are matched by
//! shedding step; the table gives the median and the 95th percentile of the distance over all
//! of W and by age. With a rolled-up wake (the default, issue 18 item 5) it also prints, per
//! cycle of age (0 = W), the distances of the vortex nodes (rows by shedding step, nodes by
//! kind in span order, `rollup::matched_nodes`), the largest change of a node's circulation
//! and the change of the rows' linear impulse (`rollup::rows_impulse`). docs/free-wake.md,
//! "Round 6": `-- --cycles 3 'rollup = true'` and the physical variant
//! `'core_growth = "bhagwat-leishman";strain_correction = true'`.
//!
//! ```sh
//! cargo run --release -p wakegait-cli --example wake_convergence                  # defaults
//! cargo run --release -p wakegait-cli --example wake_convergence -- \
//!     'integrator = "adams-bashforth2"' 'core_growth_delta = 1.0'                   # variants
//! ```
//!
//! Round 7 (docs/free-wake.md, "Round 7"): `--by-age` adds, per node kind, the
//! node distances by age in bins of T/8 (where the two runs part) and the length over core
//! radius of the rolled-up segments; every rolled-up run also prints, per cycle of age, the
//! vortices of `rollup::matched_vortices` (nodes of one kind, side and sign over consecutive
//! rows: |Γ|-weighted centroids, their largest difference also relative to U·age, the
//! peers' "distance travelled") and the impulse per half cycle. `--fine-elements N` compares
//! against N elements at the same time step instead (only the vortex nodes compare then).
//! A perturbation test of the same case: `--reference 'core_radius = 0.0100001'`.
//!
//! Each argument is one variant: extra `[wake]` lines (separated by `;`) applied to both runs;
//! `--cycles N`, `--elements N` and `--steps-per-cycle N` change the case. Δt_w/2 is a wake
//! step of k/2 aero steps if k is even, else the aero step is halved too. With
//! `--reference LINES` the second run is not at Δt_w/2 but the same case with LINES applied
//! after the variant's (e.g. `--reference 'far_wake = "every-stage"'` measures what the
//! extrapolated far wake changes at one time step).

use std::time::Instant;
use wakegait_core::biot_savart::Segments;
use wakegait_core::simulation::simulate;
use wakegait_core::wake::Wake;
use wakegait_core::wake::rollup::{
    VortexKind, filament_segments, matched_nodes, matched_vortices, rows_impulse,
};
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

/// Percentile `p` of `(value, weight)` pairs by weight (the value below which that share of the
/// total weight lies).
fn weighted_percentile(v: &mut [(f64, f64)], p: f64) -> f64 {
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = v.iter().map(|x| x.1).sum();
    let mut acc = 0.0;
    for x in v.iter() {
        acc += x.1;
        if acc >= p * total {
            return x.0;
        }
    }
    f64::NAN
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut cycles = 2usize;
    let mut elements = None;
    let mut spc = None;
    let mut reference: Option<String> = None;
    let mut by_age = false;
    let mut fine_elements = None;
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
            "--by-age" => by_age = true,
            "--fine-elements" => fine_elements = Some(value()?),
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
        let fine = if let Some(e) = fine_elements {
            // Spanwise refinement at the same time step: only the vortex nodes compare.
            case(v, cycles, Some(e), spc)?
        } else if let Some(r) = &reference {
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
        if aw.rolled_rows() > 0 && scale == 1 && by_age {
            // Where the two runs' vortices part: node distances by kind and age (bins of
            // T/8, from the roll-up on), median/p95 [mm].
            let (pairs, _) = matched_nodes(aw, &bw, 0);
            // Length over core radius of the rolled-up filaments (the coarse run's).
            let mut segs = Segments::default();
            let time = a.records.len().saturating_sub(1) as f64 * a.time_step;
            filament_segments(aw, &coarse.params.wake, time, a.time_step, &mut segs);
            let mut ratio: Vec<f64> = (0..segs.len())
                .filter(|&i| !segs.core_radius.is_empty() && segs.core_radius[i] > 0.0)
                .map(|i| {
                    let (p, q) = (segs.a(i), segs.b(i));
                    let l = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2))
                        .sqrt();
                    l / segs.core_radius[i]
                })
                .collect();
            ratio.sort_by(f64::total_cmp);
            // The core rotation Ω·Δt_w = |Γ|Δt_w/(2πσ²) of the rolled-up filaments (RK4 is
            // stable for ≤ 2√2 at points inside a core): the largest, and the share of |Γ|ℓ
            // above 2√2.
            let dt_w = coarse.params.wake.shed_interval as f64 * a.time_step;
            let (mut omax, mut above, mut total) = (0.0f64, 0.0, 0.0);
            for i in 0..segs.len() {
                let Some(&r) = segs.core_radius.get(i) else {
                    continue;
                };
                let (p, q) = (segs.a(i), segs.b(i));
                let l =
                    ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2)).sqrt();
                let g = segs.gamma[i].abs();
                let w = g * dt_w / (2.0 * std::f64::consts::PI * r * r);
                omax = omax.max(w);
                total += g * l;
                if w > 2.0 * std::f64::consts::SQRT_2 {
                    above += g * l;
                }
            }
            println!(
                "{:>40}  rolled-up segments: {} with l/sigma median {:.2}, p95 {:.2}, max {:.2}; \
                 Omega*dt_w max {omax:.2}, share of |Gamma|l above 2.83: {:.1} %",
                "",
                ratio.len(),
                percentile(&ratio, 0.5),
                percentile(&ratio, 0.95),
                ratio.last().copied().unwrap_or(f64::NAN),
                100.0 * above / total.max(1e-300)
            );
            // The pair with the largest circulation change: both rows' nodes.
            if let Some(w) = pairs.iter().max_by(|x, y| {
                (x.gamma.0 - x.gamma.1)
                    .abs()
                    .total_cmp(&(y.gamma.0 - y.gamma.1).abs())
            }) {
                let show = |wk: &Wake| {
                    let r = wk.first_row_shed_at_or_after(w.shed_step);
                    wk.row_nodes(r)
                        .map(|n| {
                            n.nodes
                                .iter()
                                .map(|v| format!("{}:{:.4}", v.kind.name(), v.gamma))
                                .collect::<Vec<_>>()
                                .join(" ")
                        })
                        .unwrap_or_default()
                };
                println!(
                    "{:>40}  largest dGamma at step {} ({}): {} | {}",
                    "",
                    w.shed_step,
                    w.kind.name(),
                    show(aw),
                    show(&bw)
                );
            }
            let bins = 8 * cycles;
            for kind in [VortexKind::Tip, VortexKind::Root, VortexKind::Inner] {
                print!("{:>40}  {:>5} by age (T/8 bins):", "", kind.name());
                for bin in 0..bins {
                    let mut s: Vec<f64> = pairs
                        .iter()
                        .filter(|p| {
                            let age = (last - p.shed_step) as f64 / spc_a as f64;
                            p.kind == kind && (age * 8.0).floor() as usize == bin
                        })
                        .map(|p| p.distance * 1e3)
                        .collect();
                    if s.is_empty() {
                        print!(" -");
                        continue;
                    }
                    s.sort_by(f64::total_cmp);
                    print!(" {:.1}/{:.1}", percentile(&s, 0.5), percentile(&s, 0.95));
                }
                println!();
            }
        }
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
                // Weighted by the nodes' |Γ_m| (where the circulation is).
                let mut wdist: Vec<(f64, f64)> = pairs
                    .iter()
                    .map(|p| (p.distance * 1e3, p.gamma.0.abs()))
                    .collect();
                let (w50, w95) = (
                    weighted_percentile(&mut wdist, 0.5),
                    weighted_percentile(&mut wdist, 0.95),
                );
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
                // The vortices (per kind, side and sign over consecutive rows, e.g. the tip
                // vortex of a half-stroke): |Γ|-weighted centroids and mean circulations.
                let vort = matched_vortices(aw, &bw, start..end);
                let speed = coarse.params.body.speed;
                let dt_a = a.time_step;
                let mut cd: Vec<f64> = vort
                    .iter()
                    .map(|v| (v.centroid.0 - v.centroid.1).norm() * 1e3)
                    .collect();
                cd.sort_by(f64::total_cmp);
                let rel = vort.iter().fold(0.0f64, |m, v| {
                    let age = (last as f64 - 0.5 * (v.steps.0 + v.steps.1) as f64) * dt_a;
                    m.max((v.centroid.0 - v.centroid.1).norm() / (speed * age).max(1e-300))
                });
                let big: Vec<_> = vort.iter().filter(|v| v.rows >= 3).collect();
                let mut cdb: Vec<f64> = big
                    .iter()
                    .map(|v| (v.centroid.0 - v.centroid.1).norm() * 1e3)
                    .collect();
                cdb.sort_by(f64::total_cmp);
                let vg = vort.iter().fold(0.0f64, |m, v| {
                    m.max((v.gamma.0 - v.gamma.1).abs() / gscale.max(1e-300))
                });
                // Impulse per half cycle.
                let mid = start + (end - start) / 2;
                let half = |r: std::ops::Range<usize>| {
                    let (x, y) = (rows_impulse(aw, r.clone()), rows_impulse(&bw, r));
                    100.0 * (x - y).norm() / y.norm().max(1e-300)
                };
                println!(
                    "{:>40}  age {age}-{} T: {} vortices ({} of >= 3 rows): centroids median/max \
                     {:.2}/{:.2} mm ({:.2}/{:.2} mm of >= 3 rows; max {:.2} % of U*age), mean \
                     Gamma {:.2e}; impulse per half cycle {:.2} %, {:.2} %",
                    "",
                    age + 1,
                    vort.len(),
                    big.len(),
                    percentile(&cd, 0.5),
                    cd.last().copied().unwrap_or(f64::NAN),
                    percentile(&cdb, 0.5),
                    cdb.last().copied().unwrap_or(f64::NAN),
                    100.0 * rel,
                    vg,
                    half(start..mid),
                    half(mid..end),
                );
                println!(
                    "{:>40}  age {age}-{} T: nodes {:.2}/{:.2} mm (|Gamma|-weighted {w50:.2}/{w95:.2}; \
                     tips {:.2}/{:.2}), \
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
