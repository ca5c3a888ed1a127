//! Do stretched filaments leave gaps in the vorticity field? (issue 10, item 5; docs/free-wake.md,
//! "Stretched filaments").
//!
//! A Gaussian filament's vorticity is the line integral of a Gaussian of width σ along its
//! segment, so collinear neighbours sum exactly to the tube of their union at any length ℓ;
//! a gap can open only where a line bends between segments, on the outside of the bend, over
//! a distance ~ ℓ·(bend angle), which is negligible while ℓ ≲ σ. This example runs the
//! built-in cases (defaults, and variants given as `[wake]` lines) and reports the
//! distribution of ℓ/σ over the segments of the final lattice and the share of the vorticity
//! (weighted by |Γ|·ℓ, the segment's integral of |ω|) carried by filaments longer than 2σ
//! and 4σ, the ones that could leave gaps at a bend.
//!
//! `cargo run --release -p wakegait-cli --example filament_stretch [-- 'core_growth_delta = 100']`

use wakegait_core::biot_savart::Segments;
use wakegait_core::simulation::simulate;
use wakegait_io::config;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut variants: Vec<String> = std::env::args().skip(1).collect();
    if variants.is_empty() {
        variants.push(String::new());
    }
    println!(
        "| variant | case | segments | l/sigma median | p95 | max | share of |Γ|l with l > 2σ | with l > 4σ |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for v in &variants {
        // A variant's `key = value` replaces the built-in case's line of that key (or is added
        // to its [wake] section).
        let text = config::with_overrides(config::DEFAULT_CASE_TOML, "wake", v);
        for case in config::parse_cases(&text)? {
            let p = &case.params;
            let r = simulate(p, &mut |_| {})?;
            let (Some(growth), Some(r0)) = (p.wake.core_growth, p.wake.core.radius()) else {
                println!("| {v} | {} | no core growth | | | | | |", case.name);
                continue;
            };
            let dt = p.solver.time_step;
            let t_end = p.solver.steps as f64 * dt;
            let mut segs = Segments::default();
            r.final_wake
                .segments_at_time(None, &growth, r0, t_end, dt, &mut segs);
            let mut all = vec![];
            let (mut total, mut over2, mut over4) = (0.0, 0.0, 0.0);
            for i in 0..segs.len() {
                let (a, b) = (segs.a(i), segs.b(i));
                let l =
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                let s = segs.core_radius[i];
                all.push(l / s);
                let w = segs.gamma[i].abs() * l;
                total += w;
                if l > 2.0 * s {
                    over2 += w;
                }
                if l > 4.0 * s {
                    over4 += w;
                }
            }
            all.sort_by(f64::total_cmp);
            println!(
                "| {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.4} | {:.4} |",
                if v.is_empty() { "(defaults)" } else { v },
                case.name,
                all.len(),
                percentile(&all, 0.5),
                percentile(&all, 0.95),
                all.last().copied().unwrap_or(f64::NAN),
                over2 / total,
                over4 / total,
            );
        }
    }
    Ok(())
}
