//! Time-step convergence of the free wake: runs the paper-case armwing (three-axes gait) with
//! several wake settings and prints, for rows shed at the same step as in the first (reference)
//! run, the largest and the median distance over the span at a few ages.
//!
//! ```sh
//! cargo run --release -p wakegait-cli --example wake_convergence              # README table
//! cargo run --release -p wakegait-cli --example wake_convergence -- \
//!     --steps-per-cycle 200 --cycles 1 '1|core_radius = 0.04' '2|core_radius = 0.04'
//! ```
//!
//! Each variant is `k|extra`: `k` = `wake.shed_every_steps`, `extra` = more `[wake]` lines
//! separated by `;`. Without variants: `1|`, `2|`, `4|` at 200 steps per cycle (the first is
//! the reference, Δt_w = T/200).

use std::time::Instant;
use wakegait_core::simulation::{SimulationResult, simulate};
use wakegait_io::config;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut steps_per_cycle = 200usize;
    let mut cycles = 1usize;
    let mut elements = 40usize;
    let mut variants = vec![];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || -> Result<usize, Box<dyn std::error::Error>> {
            Ok(args.next().ok_or(format!("{a} needs a value"))?.parse()?)
        };
        match a.as_str() {
            "--steps-per-cycle" => steps_per_cycle = value()?,
            "--cycles" => cycles = value()?,
            "--elements" => elements = value()?,
            _ => variants.push(a),
        }
    }
    if variants.is_empty() {
        variants = ["1|", "2|", "4|"].map(String::from).to_vec();
    }
    let mut runs: Vec<(String, SimulationResult)> = vec![];
    for v in &variants {
        let (k, extra) = v.split_once('|').ok_or("a variant is `k|extra`")?;
        let text = format!(
            "name = \"convergence\"\n[wing]\nplanform = \"armwing\"\nproximal_chord = 0.17\n\
             distal_sweep_deg = 20.0\n[gait]\nmorphing = \"three-axes\"\n[solver]\n\
             elements = {elements}\nsteps_per_cycle = {steps_per_cycle}\ncycles = {cycles}\n\
             [wake]\nmode = \"free\"\nshed_every_steps = {k}\n{}\n[output]\nvtk = false\n\
             figures = false\n",
            extra.replace(';', "\n")
        );
        let case = config::parse_cases(&text)?.remove(0);
        let t = Instant::now();
        let r = simulate(&case.params, &mut |_| {})?;
        println!(
            "{v:>28}: {:.2} s, {} wake points",
            t.elapsed().as_secs_f64(),
            r.final_wake.points.len()
        );
        runs.push((v.clone(), r));
    }
    let reference = &runs[0].1.final_wake;
    let last = reference.shed_step.last().copied().unwrap_or(0);
    let ages: Vec<usize> = [4, 10, 20, 40, 60, 100, 140, 180]
        .iter()
        .map(|&a| a * steps_per_cycle / 200)
        .filter(|&a| a > 0 && a <= last)
        .collect();
    println!(
        "distance to the reference row shed at the same step, max / median over the span [mm]"
    );
    print!("{:>28}", "age [steps]");
    for a in &ages {
        print!(" {a:>13}");
    }
    println!();
    for (v, r) in &runs[1..] {
        let w = &r.final_wake;
        print!("{v:>28}");
        for &age in &ages {
            let step = last - age;
            let (Some(ri), Some(bi)) = (
                w.shed_step.iter().position(|&s| s == step),
                reference.shed_step.iter().position(|&s| s == step),
            ) else {
                print!(" {:>13}", "–");
                continue;
            };
            let mut d: Vec<f64> = w
                .row(ri)
                .iter()
                .zip(reference.row(bi))
                .map(|(p, q)| (p - q).norm() * 1e3)
                .collect();
            d.sort_by(f64::total_cmp);
            print!(" {:>6.2}/{:<6.2}", d[d.len() - 1], d[d.len() / 2]);
        }
        println!();
    }
    Ok(())
}
