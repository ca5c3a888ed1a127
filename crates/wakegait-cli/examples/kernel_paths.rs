//! Direct-kernel throughput per SIMD path and precision, measured in thread CPU time (issue 17).
//!
//! ```sh
//! cargo run --release -p wakegait-cli --example kernel_paths [-- ROUNDS]
//! ```
//!
//! For every path this CPU supports, the f64 and f32 direct sums (Lamb–Oseen r_c = 0.01 m,
//! `kernel_throughput_case(1024, 8192, 7)`, on the calling thread) run in alternation, ROUNDS
//! times (default 5), so that every row sees the same machine load. Each run is timed by the
//! thread's CPU time (`/proc/thread-self/schedstat`: the time it ran, not the time it waited
//! for a core), which is what a loaded shared machine can still measure (caches are shared
//! all the same); the best of the rounds is printed, in interactions per CPU second, with the
//! wall-clock rate beside it, and the ratio f32/f64 per path. On other systems than Linux the
//! CPU time is not available and only the wall clock is printed.

use std::time::Instant;
use wakegait_core::biot_savart::{CoreModel, Precision, induced_velocity_direct_on};
use wakegait_core::fixtures::kernel_throughput_case;
use wakegait_core::simd;

/// CPU time of the calling thread \[s\] (Linux), if available.
fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let rounds: usize = match std::env::args().nth(1) {
        Some(a) => a.parse()?,
        None => 5,
    };
    let (nt, ns) = (1024, 8192);
    let (segs, pts) = kernel_throughput_case(nt, ns, 7);
    let core = CoreModel::LambOseen { radius: 0.01 };
    let mut out = vec![[0.0; 3]; pts.len()];
    let inter = (nt * ns) as f64;
    let paths = simd::supported_paths();
    let precs = [("f64", Precision::F64), ("f32", Precision::F32)];
    // best (cpu, wall) per (path, precision)
    let mut best = vec![[(f64::INFINITY, f64::INFINITY); 2]; paths.len()];
    for _ in 0..rounds {
        for (i, &path) in paths.iter().enumerate() {
            for (j, &(_, prec)) in precs.iter().enumerate() {
                let c0 = thread_cpu();
                let t0 = Instant::now();
                induced_velocity_direct_on(path, prec, &segs, &pts, core, false, &mut out)?;
                let wall = t0.elapsed().as_secs_f64();
                let cpu = match (c0, thread_cpu()) {
                    (Some(a), Some(b)) => b - a,
                    _ => f64::NAN,
                };
                let b = &mut best[i][j];
                b.0 = b.0.min(cpu);
                b.1 = b.1.min(wall);
            }
        }
    }
    println!(
        "CPU: {}; {nt} × {ns}, Lamb–Oseen r_c = 0.01 m, 1 thread, best of {rounds} alternating rounds",
        simd::cpu_name()
    );
    println!();
    println!(
        "| path | f64 [int/CPU s] | f32 [int/CPU s] | f32/f64 | f64 wall [int/s] | f32 wall [int/s] |"
    );
    println!("|---|---|---|---|---|---|");
    for (i, path) in paths.iter().enumerate() {
        let [(c64, w64), (c32, w32)] = best[i];
        println!(
            "| {path} | {:.3e} | {:.3e} | {:.2} | {:.3e} | {:.3e} |",
            inter / c64,
            inter / c32,
            c64 / c32,
            inter / w64,
            inter / w32
        );
    }
    Ok(())
}
