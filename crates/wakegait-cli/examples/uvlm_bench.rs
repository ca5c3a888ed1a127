//! UVLM timings and the paper case under both models (issue 19).
//!
//! ```sh
//! cargo run --release -p wakegait-cli --example uvlm_bench [ptera | ptera-f32 N]
//! ```
//!
//! With the argument `ptera` only part 1 runs; with `ptera-f32 N` only its default-arithmetic
//! run, N times (for a profiler).
//!
//! 1. PteraSoftware's flapping case at its resolution and with its method (4 × 10 panels per
//!    semi-wing, Δt = T/30, 3 cycles, free wake by forward Euler, direct f64 sums; the case of
//!    `crates/wakegait-core/tests/validation_uvlm_ptera.rs`), min of 5 warm runs.
//! 2. The paper case's three wings (built-in case file) with the lifting line and the UVLM
//!    (4 chordwise panels, 40 elements, 100 steps per cycle, 3 cycles, the case's free wake):
//!    wall time per case, mean lift, thrust, power, η = T̄U/P̄, L̄/P̄ over the last cycle (the
//!    three-axes wings with the UVLM's ruled hand-wing membrane, uvlm.rs "Hand-wing membrane").

use std::time::Instant;
use wakegait_core::aero::AeroModel;
use wakegait_core::biot_savart::kernel_isa;
use wakegait_core::fixtures::ptera_flap_case;
use wakegait_core::simulation::simulate;
use wakegait_core::uvlm::UvlmParams;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!(
        "kernel ISA: {}, rayon threads: {}",
        kernel_isa(),
        rayon::current_num_threads()
    );
    // With PteraSoftware's method (f64 direct sums), then with wakegait's default arithmetic
    // of the wake's sums (f32, `Summation::Auto`): same panels, step and method otherwise.
    let case = ptera_flap_case(4, 10, 30);
    let mut case32 = case.clone();
    case32.wake.precision = wakegait_core::wake::Precision::F32;
    case32.wake.summation = wakegait_core::treecode::Summation::default();
    // `ptera-f32 N`: only the default-arithmetic run, N times (for a profiler).
    if std::env::args().nth(1).as_deref() == Some("ptera-f32") {
        let n: usize = std::env::args()
            .nth(2)
            .and_then(|a| a.parse().ok())
            .unwrap_or(20);
        let t0 = Instant::now();
        for _ in 0..n {
            simulate(&case32, &mut |_| {})?;
        }
        println!(
            "{n} runs, f32 sums: {:.4} s each",
            t0.elapsed().as_secs_f64() / n as f64
        );
        return Ok(());
    }
    let mut forces = Vec::new();
    for (label, c) in [("f64 direct sums", &case), ("f32 sums (default)", &case32)] {
        let mut best = f64::INFINITY;
        let mut last = None;
        for _ in 0..5 {
            let t0 = Instant::now();
            let r = simulate(c, &mut |_| {})?;
            best = best.min(t0.elapsed().as_secs_f64());
            last = Some(r);
        }
        let r = last.expect("five runs");
        println!(
            "PteraSoftware case (4x10 per semi-wing, 90 steps, free wake), {label}: {best:.4} s (min of 5)"
        );
        forces.push(r.records.iter().map(|s| s.force).collect::<Vec<_>>());
    }
    // How far the f32 sums move the loads: largest |ΔF| over the run against the peak |F|.
    let peak = forces[0].iter().fold(0.0_f64, |m, f| m.max(f.norm()));
    let diff = forces[0]
        .iter()
        .zip(&forces[1])
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).norm()));
    println!(
        "  f32 against f64 sums: max |dF| {diff:.3e} N = {:.2e} of the peak |F|",
        diff / peak
    );
    if std::env::args().nth(1).as_deref() == Some("ptera") {
        return Ok(());
    }

    let cases = wakegait_io::config::parse_cases(wakegait_io::config::DEFAULT_CASE_TOML)?;
    for model in ["ullt", "uvlm"] {
        for c in &cases {
            let mut p = c.params.clone();
            p.snapshot_steps.clear();
            if model == "uvlm" {
                p.aero.model = AeroModel::Uvlm(UvlmParams::default());
            }
            let t0 = Instant::now();
            let r = match simulate(&p, &mut |_| {}) {
                Ok(r) => r,
                // A gait the model cannot represent (uvlm::check_gait) or a failed run.
                Err(e) => {
                    println!("{model} {:26} refused: {e}", c.name);
                    continue;
                }
            };
            let wall = t0.elapsed().as_secs_f64();
            let spc = c.steps_per_cycle;
            let f = r.mean_force_last_cycle(spc);
            let pw = r.mean_power_last_cycle(spc);
            let u = p.body.speed;
            println!(
                "{model} {:26} wall {wall:6.2} s  lift {:8.5} N  thrust {:8.5} N  power {:8.5} W  eta {:7.4}  L/P {:7.4} N/W",
                c.name,
                f.z,
                f.x,
                pw,
                f.x * u / pw,
                f.z / pw
            );
        }
    }
    Ok(())
}
