//! Velocity of N_t field points (a regular grid around the wake) induced by N_s wake segments:
//! treecode (tolerance 1e-4, Lamb–Oseen core r_c = 1 cm) against the direct sum, whose time
//! is measured on a 1 % subset of the targets and scaled. Shows the treecode's cost growing
//! like N log N (N = N_s + N_t) and its work counters (DESIGN.md §6).
//!
//! `cargo run --release -p wakegait-cli --example field_treecode [-- max_rows]`
//!
//! `max_rows` (default 1235, i.e. 100 075 segments × 10⁶ points) drops the larger rows.
//! "tree CPU" is the process's user + system time over the treecode call (all threads, from
//! `/proc/self/stat` at 100 ticks/s, Linux; "n/a" elsewhere): on a machine shared with other
//! jobs it shows the work where the wall time shows the load.

use std::time::Instant;

use wakegait_core::biot_savart::{CoreModel, Points, induced_velocity};
use wakegait_core::fixtures::wake_sheet_case;
use wakegait_core::treecode::{TreecodeParams, induced_velocity_treecode};

/// User + system CPU time of this process \[s\] (all threads), if `/proc/self/stat` is there.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses and may contain spaces).
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of the whole line, 12 and 13 after the name.
    let ticks = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn main() {
    let max_rows: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1235);
    let core = CoreModel::LambOseen { radius: 0.01 };
    println!(
        "| segments N_s | grid points N_t | tree [s] | tree CPU [s] | tree / (N log₂ N) [ns] | direct (scaled from 1 %) [s] | speed-up | max error / max \\|u\\| (1 % subset) | near / target | far / target | M2L |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for (rows, side) in [(155, 50), (309, 63), (618, 79), (1235, 100)] {
        if rows > max_rows {
            continue;
        }
        let segs = wake_sheet_case(41, rows);
        let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
        for s in 0..segs.len() {
            for p in [segs.a(s), segs.b(s)] {
                for d in 0..3 {
                    lo[d] = lo[d].min(p[d]);
                    hi[d] = hi[d].max(p[d]);
                }
            }
        }
        let mut targets = Points::default();
        for k in 0..side {
            for j in 0..side {
                for i in 0..side {
                    let f = |d: usize, q: usize| {
                        lo[d] - 0.05 + (hi[d] - lo[d] + 0.1) * q as f64 / (side - 1) as f64
                    };
                    targets.push([f(0, i), f(1, j), f(2, k)]);
                }
            }
        }
        let n = targets.len();
        let mut tree = vec![[0.0; 3]; n];
        let cpu0 = cpu_seconds();
        let t = Instant::now();
        let st =
            induced_velocity_treecode(&segs, &targets, core, &TreecodeParams::default(), &mut tree);
        let t_tree = t.elapsed().as_secs_f64();
        let cpu = match (cpu0, cpu_seconds()) {
            (Some(a), Some(b)) => format!("{:.1}", b - a),
            _ => "n/a".to_string(),
        };
        let mut subset = Points::default();
        let idx: Vec<usize> = (0..n).step_by(100).collect();
        for &i in &idx {
            subset.push([targets.x[i], targets.y[i], targets.z[i]]);
        }
        let mut direct = vec![[0.0; 3]; idx.len()];
        let t = Instant::now();
        induced_velocity(&segs, &subset, core, &mut direct);
        let t_direct = t.elapsed().as_secs_f64() * n as f64 / idx.len() as f64;
        let norm = |u: &[f64; 3]| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        let umax = direct.iter().map(norm).fold(0.0, f64::max);
        let err = idx
            .iter()
            .zip(&direct)
            .map(|(&i, d)| norm(&[tree[i][0] - d[0], tree[i][1] - d[1], tree[i][2] - d[2]]))
            .fold(0.0, f64::max);
        let big_n = (segs.len() + n) as f64;
        println!(
            "| {} | {} | {:.2} | {} | {:.0} | {:.1} | {:.0}× | {:.1e} | {:.0} | {:.0} | {:.2e} |",
            segs.len(),
            n,
            t_tree,
            cpu,
            t_tree / (big_n * big_n.log2()) * 1e9,
            t_direct,
            t_direct / t_tree,
            err / umax,
            st.near_interactions as f64 / n as f64,
            st.far_evaluations as f64 / n as f64,
            st.local_expansions as f64,
        );
    }
}
