//! Micro-benchmark of the Gaussian-filament vorticity on a grid (`field::vorticity`, the row
//! loop of `field/vorticity_lanes.rs`) on every SIMD path this CPU has, alternated in one
//! process, on one thread: grid points per second, wall time and the thread's CPU time.
//!
//! The case is the ignored timing test of `tests/validation_field.rs` at 2.5·10⁵ points: a
//! wake-like lattice of 25 000 segments (125 shed rows × 100 span stations, 0.5 m × 0.34 m,
//! heaving ±5 cm), σ = 1 cm, default cutoff 4σ, no floor.
//!
//! `cargo run --release -p wakegait-core --example vorticity_rows -- [ROUNDS]` (default 3).

use std::time::Instant;
use wakegait_core::field::vorticity::vorticity_on_grid_above_on;
use wakegait_core::field::{Grid, GridResolution};
use wakegait_core::fixtures::heaving_wake_lattice;
use wakegait_core::simd::{cpu_name, supported_paths};

/// CPU time of the calling thread [s] (Linux `/proc/thread-self/stat`, clock ticks of 10 ms);
/// None elsewhere.
fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let rest = s.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let (u, k): (f64, f64) = (f.get(11)?.parse().ok()?, f.get(12)?.parse().ok()?);
    Some((u + k) / 100.0)
}

fn main() {
    let rounds: usize = match std::env::args().nth(1) {
        None => 3,
        Some(a) => match a.parse() {
            Ok(n) if n > 0 => n,
            _ => {
                eprintln!("usage: vorticity_rows [ROUNDS > 0]");
                std::process::exit(2);
            }
        },
    };
    let s = heaving_wake_lattice(125, 100);
    let grid = match Grid::around_segments(&s, 0.04, GridResolution::MaxPoints(250_000)) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("grid: {e}");
            std::process::exit(1);
        }
    };
    println!("CPU: {}", cpu_name());
    println!(
        "{} segments, grid {:?} = {} points (h = {:.2} mm), σ = 1 cm, cutoff 4σ, 1 thread",
        s.len(),
        grid.dims,
        grid.len(),
        grid.spacing[0] * 1e3
    );
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("thread pool: {e}");
            std::process::exit(1);
        }
    };
    let paths = supported_paths();
    let mut best = vec![(f64::INFINITY, f64::INFINITY); paths.len()];
    for round in 0..rounds {
        for (n, &path) in paths.iter().enumerate() {
            let (w0, c0) = (Instant::now(), thread_cpu());
            let w = pool.install(|| {
                let c0 = thread_cpu();
                let w = vorticity_on_grid_above_on(path, &s, &grid, 0.01, 4.0, 0.0);
                (w, c0, thread_cpu())
            });
            let wall = w0.elapsed().as_secs_f64();
            let _ = c0;
            let (result, c_start, c_end) = w;
            if let Err(e) = result {
                eprintln!("{path}: {e}");
                std::process::exit(1);
            }
            let cpu = match (c_start, c_end) {
                (Some(a), Some(b)) => b - a,
                _ => f64::NAN,
            };
            best[n].0 = best[n].0.min(wall);
            best[n].1 = best[n].1.min(cpu);
            println!(
                "round {round} path {path:>6}: {wall:.3} s wall, {cpu:.2} s CPU, {:.3e} points/s",
                grid.len() as f64 / wall
            );
        }
    }
    for (n, path) in paths.iter().enumerate() {
        println!(
            "best path {path:>6}: {:.3} s wall, {:.2} s CPU, {:.3e} grid points/s (wall)",
            best[n].0,
            best[n].1,
            grid.len() as f64 / best[n].0
        );
    }
}
