//! UVLM timings and the paper case under both models (issue 19).
//!
//! ```sh
//! cargo run --release -p wakegait-cli --example uvlm_bench
//! ```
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
    let case = ptera_flap_case(4, 10, 30);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t0 = Instant::now();
        let r = simulate(&case, &mut |_| {})?;
        best = best.min(t0.elapsed().as_secs_f64());
        std::hint::black_box(r);
    }
    println!(
        "PteraSoftware case (4x10 per semi-wing, 90 steps, free wake): {best:.4} s (min of 5)"
    );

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
