//! Where do the physical wake's iso-surface fragments come from? (issue 18 item 6.)
//!
//! Runs one case of a case file (default `examples/physical-wake.toml`, case
//! `three-axes-rectangular`) twice: at its wake time step and at half of it (`shed_every_steps`
//! halved, or the aero steps doubled if it is 1), takes the lattice at the three figure phases
//! and evaluates both ω_x fields on **one** grid (spacing `H_MM`, default 5 mm) over the wing and
//! [`FRAME_CYCLES`] cycles of wake behind it. Per age bin (distance behind the wing's trailing
//! edge in units of U T) it prints:
//! - `V`, `V½`: the volume where ω_x ≥ 100 1/s in each run \[10⁻⁵ m³\];
//! - `J`: their overlap |A ∩ B| / |A ∪ B| on the grid (1: the same vortices at the same places;
//!   a chaotic wake drops towards 0 with age);
//! - `frag`: the share of the +100 surface's area (coarse run) in components holding < 2 % of
//!   the whole surface, for the components whose centroid lies in the bin, and their count.
//!
//! Also per phase: the share of surface area in the young wake (< 1 U T behind the wing).
//! `cargo run --release -p wakegait-cli --example iso_chaos -- [CASE.toml] [case name]`
use wakegait_cli::post::{FRAME_CYCLES, figure_phases};
use wakegait_core::field::{Grid, GridResolution, marching_cubes, vorticity_field};
use wakegait_core::simulation::{SimulationResult, simulate};
use wakegait_io::config::{self, Case};

fn run(case: &Case) -> Result<SimulationResult, Box<dyn std::error::Error>> {
    let mut case = case.clone();
    case.params.snapshot_steps = figure_phases(&case).iter().map(|p| p.step).collect();
    Ok(simulate(&case.params, &mut |_| {})?)
}

/// Per-component (area, centroid x) of a mesh, components by shared vertices.
fn components(m: &wakegait_core::field::TriMesh) -> Vec<(f64, f64)> {
    let n = m.vertices.len();
    let mut p: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for t in &m.triangles {
        let a = find(&mut p, t[0] as usize);
        for &v in &t[1..] {
            let b = find(&mut p, v as usize);
            if a != b {
                p[b] = a;
            }
        }
    }
    let mut idx = vec![usize::MAX; n];
    let mut out: Vec<(f64, f64)> = vec![];
    for t in &m.triangles {
        let r = find(&mut p, t[0] as usize);
        if idx[r] == usize::MAX {
            idx[r] = out.len();
            out.push((0.0, 0.0));
        }
        let [a, b, c] = t.map(|i| m.vertices[i as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let cr = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let area = 0.5 * (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
        let e = &mut out[idx[r]];
        e.0 += area;
        e.1 += area * (a[0] + b[0] + c[0]) / 3.0;
    }
    out.into_iter()
        .map(|(a, ax)| (a, ax / a.max(1e-300)))
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or("examples/physical-wake.toml".into());
    let name = args.next().unwrap_or("three-axes-rectangular".into());
    let h = std::env::var("H_MM").map_or(5.0, |v| v.parse().unwrap()) * 1e-3;
    let case = config::load_cases(std::path::Path::new(&path))?
        .into_iter()
        .find(|c| c.name == name)
        .ok_or("no such case")?;
    let mut fine = case.clone();
    if fine.params.wake.shed_interval % 2 == 0 {
        fine.params.wake.shed_interval /= 2;
        println!(
            "wake time step T/{} against T/{}",
            case.steps_per_cycle / case.params.wake.shed_interval,
            case.steps_per_cycle / fine.params.wake.shed_interval
        );
    } else {
        return Err("shed_every_steps must be even (halve it for the finer run)".into());
    }
    let (ra, rb) = (run(&case)?, run(&fine)?);
    let u = case.params.body.speed;
    let ut = u * case.steps_per_cycle as f64 * case.params.solver.time_step;
    let bins = [0.0, 0.5, 1.0, 1.5, 2.0, FRAME_CYCLES];
    for ph in figure_phases(&case) {
        let sa = ra.snapshots.iter().find(|s| s.step == ph.step).unwrap();
        let sb = rb.snapshots.iter().find(|s| s.step == ph.step).unwrap();
        let rear = sa
            .wing
            .edge_trailing
            .iter()
            .map(|p| p.x)
            .fold(f64::MAX, f64::min);
        let (la, fa) = sa.lattice(&case.params.wake, case.params.solver.time_step);
        let (lb, fb) = sb.lattice(&fine.params.wake, fine.params.solver.time_step);
        // One grid: x from FRAME_CYCLES U T behind the wing to its leading edge, y and z over
        // both wakes (within that x range).
        let mut lo = [rear - FRAME_CYCLES * ut, f64::MAX, f64::MAX];
        let mut hi = [f64::MIN; 3];
        for s in [sa, sb] {
            for p in s.wake.points.iter().chain(&s.wing.edge_leading) {
                if p.x >= lo[0] {
                    lo[1] = lo[1].min(p.y);
                    lo[2] = lo[2].min(p.z);
                    hi[0] = hi[0].max(p.x);
                    hi[1] = hi[1].max(p.y);
                    hi[2] = hi[2].max(p.z);
                }
            }
        }
        let grid = Grid::around(lo, hi, 0.03, GridResolution::Spacing(h))?;
        let wa: Vec<f64> = vorticity_field(&la, &grid, &fa)?
            .iter()
            .map(|w| w[0])
            .collect();
        let wb: Vec<f64> = vorticity_field(&lb, &grid, &fb)?
            .iter()
            .map(|w| w[0])
            .collect();
        let mesh = marching_cubes(&wa, &grid, 100.0)?;
        let comps = components(&mesh);
        let total: f64 = comps.iter().map(|c| c.0).sum();
        println!(
            "## {} step {} ({:.2}M points, h = {:.1} mm): +100 surface {} components, fragment share {:.3}",
            ph.label,
            ph.step,
            grid.len() as f64 * 1e-6,
            h * 1e3,
            comps.len(),
            mesh.fragment_share(0.02)
        );
        println!(
            "| behind wing [UT] | V | V½ | J | area share | frag share of bin area | frag comps |"
        );
        println!("|---|---|---|---|---|---|---|");
        let cell = h * h * h;
        for w in bins.windows(2) {
            let (x1, x0) = (rear - w[0] * ut, rear - w[1] * ut);
            let (mut va, mut vb, mut both, mut either) = (0usize, 0usize, 0usize, 0usize);
            for idx in 0..grid.len() {
                let x = grid.origin[0] + grid.ijk(idx)[0] as f64 * h;
                // The first bin also holds the wing's own box (x > rear).
                if x < x0 || (x >= x1 && w[0] > 0.0) {
                    continue;
                }
                let (a, b) = (wa[idx] >= 100.0, wb[idx] >= 100.0);
                va += a as usize;
                vb += b as usize;
                both += (a && b) as usize;
                either += (a || b) as usize;
            }
            let in_bin = |c: &&(f64, f64)| c.1 >= x0 && (c.1 < x1 || w[0] == 0.0);
            let bin_area: f64 = comps.iter().filter(in_bin).map(|c| c.0).sum();
            let frag: Vec<f64> = comps
                .iter()
                .filter(in_bin)
                .filter(|c| c.0 < 0.02 * total)
                .map(|c| c.0)
                .collect();
            println!(
                "| {:.1}–{:.1} | {:.2} | {:.2} | {:.2} | {:.3} | {:.3} | {} |",
                w[0],
                w[1],
                va as f64 * cell * 1e5,
                vb as f64 * cell * 1e5,
                both as f64 / either.max(1) as f64,
                bin_area / total,
                frag.iter().sum::<f64>() / bin_area.max(1e-300),
                frag.len()
            );
        }
    }
    Ok(())
}
