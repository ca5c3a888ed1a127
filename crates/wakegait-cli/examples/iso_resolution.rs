//! Do the iso-surfaces' fragments come from the grid or from the wake? (issue 18 item 6.)
//!
//! Runs a case file (default `examples/physical-wake.toml`), takes the lattice at the three
//! figure phases and draws the ω_x iso-surfaces on grids over the whole wake at several
//! spacings h, printing per surface the component count, the fragment share
//! (`TriMesh::fragment_share(0.02)`), the x-extent behind the wing and the cost.
//!
//! `cargo run --release -p wakegait-cli --example iso_resolution -- [CASE.toml] [h_mm ...]`
use std::time::Instant;
use wakegait_cli::post::{ISO_LEVELS, figure_phases};
use wakegait_core::field::{Grid, GridResolution, marching_cubes, vorticity_field};
use wakegait_core::simulation::simulate;
use wakegait_io::config;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or("examples/physical-wake.toml".into());
    let hs: Vec<f64> = args.map(|a| a.parse::<f64>().unwrap() * 1e-3).collect();
    let hs = if hs.is_empty() {
        vec![0.008, 0.005, 0.0035]
    } else {
        hs
    };
    let only = std::env::var("CASE").ok();
    for mut case in config::load_cases(std::path::Path::new(&path))? {
        if only.as_deref().is_some_and(|o| o != case.name) {
            continue;
        }
        let phases = figure_phases(&case);
        case.params.snapshot_steps = phases.iter().map(|p| p.step).collect();
        let t = Instant::now();
        let r = simulate(&case.params, &mut |_| {})?;
        println!(
            "## {} (simulated in {:.1} s)",
            case.name,
            t.elapsed().as_secs_f64()
        );
        if std::env::var("VOLUMES").is_ok() {
            let levels: Vec<f64> = ISO_LEVELS.iter().map(|l| l.0).collect();
            for n in [400_000, 1_600_000, 6_400_000] {
                let v = wakegait_core::metrics::half_stroke_volumes(
                    &r,
                    case.steps_per_cycle,
                    &case.params.wake,
                    &levels,
                    n,
                    0.1,
                    false,
                )?
                .unwrap();
                println!(
                    "volumes [1e-5 m3] at {n} points: down {:?} up {:?} (levels {:?})",
                    v.downstroke
                        .iter()
                        .map(|x| (x * 1e7).round() / 100.0)
                        .collect::<Vec<_>>(),
                    v.upstroke
                        .iter()
                        .map(|x| (x * 1e7).round() / 100.0)
                        .collect::<Vec<_>>(),
                    levels
                );
            }
            continue;
        }
        for ph in &phases {
            let s = r.snapshots.iter().find(|s| s.step == ph.step).unwrap();
            let (segs, field) = s.lattice(&case.params.wake, case.params.solver.time_step);
            // Core radii weighted by |Γ|ℓ.
            let mut w: Vec<(f64, f64, f64)> = (0..segs.len())
                .map(|i| {
                    let (a, b) = (segs.a(i), segs.b(i));
                    let l = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2))
                        .sqrt();
                    (segs.core_radius_or(i, 0.01), segs.gamma[i].abs() * l, l)
                })
                .collect();
            w.sort_by(|a, b| a.0.total_cmp(&b.0));
            let tot: f64 = w.iter().map(|x| x.1).sum();
            let q = |p: f64| {
                let mut acc = 0.0;
                for x in &w {
                    acc += x.1;
                    if acc >= p * tot {
                        return x.0;
                    }
                }
                f64::NAN
            };
            let mut lens: Vec<f64> = w.iter().map(|x| x.2).collect();
            lens.sort_by(f64::total_cmp);
            let zs = s.wake.points.iter().map(|p| p.z);
            let (zlo, zhi) = zs.fold((f64::MAX, f64::MIN), |a, z| (a.0.min(z), a.1.max(z)));
            println!(
                "segment length p50 {:.1} p99 {:.1} max {:.1} mm; wake z {:.3}..{:.3} m",
                lens[lens.len() / 2] * 1e3,
                lens[lens.len() * 99 / 100] * 1e3,
                lens[lens.len() - 1] * 1e3,
                zlo,
                zhi
            );
            let xw = s
                .wing
                .edge_leading
                .iter()
                .map(|p| p.x)
                .fold(f64::MIN, f64::max);
            println!(
                "### {} step {} t={:.3}: {} segments, σ (|Γ|ℓ-weighted) min {:.2} p1 {:.2} p5 {:.2} p50 {:.2} mm; wing LE x = {:.3}",
                ph.label,
                s.step,
                s.t,
                segs.len(),
                w[0].0 * 1e3,
                q(0.01) * 1e3,
                q(0.05) * 1e3,
                q(0.5) * 1e3,
                xw
            );
            let sigma0 = 0.01;
            for &h in &hs {
                let t = Instant::now();
                let grid = Grid::around_segments(&segs, 3.0 * sigma0, GridResolution::Spacing(h))?;
                let omega = vorticity_field(&segs, &grid, &field)?;
                let tv = t.elapsed().as_secs_f64();
                let mag = std::env::var("MAG").is_ok();
                let wx: Vec<f64> = omega
                    .iter()
                    .map(|w| {
                        if mag {
                            (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt()
                        } else {
                            w[0]
                        }
                    })
                    .collect();
                let neg: Vec<f64> = wx.iter().map(|v| -v).collect();
                let mut line = format!(
                    "h={:.1}mm pts={:.2}M vort {:.2}s |",
                    h * 1e3,
                    grid.len() as f64 * 1e-6,
                    tv
                );
                for (level, _, _) in ISO_LEVELS {
                    let m = if level > 0.0 {
                        marching_cubes(&wx, &grid, level)?
                    } else {
                        marching_cubes(&neg, &grid, -level)?
                    };
                    let xmin = m.vertices.iter().map(|v| v[0]).fold(f64::MAX, f64::min);
                    line += &format!(
                        " {:+}: n={} frag={:.3} behind={:.2}m |",
                        level,
                        m.component_areas().len(),
                        m.fragment_share(0.02),
                        if m.vertices.is_empty() {
                            0.0
                        } else {
                            xw - xmin
                        }
                    );
                }
                println!("{line} total {:.2}s", t.elapsed().as_secs_f64());
            }
        }
    }
    Ok(())
}
