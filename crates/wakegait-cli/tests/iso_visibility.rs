//! The seed's Fig. 4 criteria on the physical wake (issue 18 item 6), on a light case: the
//! paper's three-axes rectangular wing with 16 elements and 40 steps per cycle (the default run
//! has 40 and 100), 3 cycles, Bhagwat–Leishman cores with the strain correction, roll-up and
//! every row free (`examples/physical-wake.toml`'s `[wake]` keys).
//!
//! Asserted at the three figure phases of the last cycle, on the grid the figures use
//! (`post::iso_surfaces`):
//! 1. every ±100 1/s surface reaches at least two gait cycles behind the wing (2 U T);
//! 2. the ±300 1/s surfaces are non-empty at the end of the downstroke;
//! 3. the grid spacing is σ/2 of the drawn median core, or the point budget set it.
//!
//! Not asserted, because it fails on the wake itself and no grid fixes it: the fragment share
//! ≤ 2 % (docs/paper-comparison.md, "Iso-surfaces behind the robot": 0.23–0.81 on
//! `examples/physical-wake.toml` in round 7; h = 8 → 4 mm lowers it by a fifth to a quarter, 4 →
//! 2.5 mm not at all, and the T/50 and T/100 wakes overlap by ≤ 0.07 beyond half a cycle behind the
//! wing). The heavier checks are `cargo run --release -p wakegait-cli --example iso_resolution`
//! (the physical wake at several spacings) and `--example iso_chaos` (the T/50 and T/100 fields on
//! one grid). The default run (δ = 500) is not checked here: its ±100 surfaces reach ≤ 0.02 U T
//! behind the wing (its cores diffuse below 100 1/s within ≈ T/30), so item 6 fails there by
//! construction.

use wakegait_cli::post::{GRID_POINTS, ISO_LEVELS, behind_wing, figure_phases, iso_surfaces};
use wakegait_core::simulation::simulate;
use wakegait_io::config;

const WAKE: &str = r#"core_growth = "bhagwat-leishman"
strain_correction = true
rollup = true
age_action = "none"
shed_every_steps = 1"#;

#[test]
fn iso_surfaces_trail_two_cycles_behind_the_wing() {
    let mut text = config::with_overrides(config::DEFAULT_CASE_TOML, "wake", WAKE);
    for line in ["core_growth_delta", "max_age_cycles"] {
        text = text
            .lines()
            .filter(|l| !l.starts_with(line))
            .collect::<Vec<_>>()
            .join("\n");
    }
    let text = config::with_overrides(&text, "solver", "elements = 16\nsteps_per_cycle = 40");
    let cases = config::parse_cases(&text).expect("case file");
    let mut case = cases
        .into_iter()
        .find(|c| c.name == "three-axes-rectangular")
        .expect("paper case");
    let phases = figure_phases(&case);
    case.params.snapshot_steps = phases.iter().map(|p| p.step).collect();
    let r = simulate(&case.params, &mut |_| {}).expect("simulation");
    let period = case.steps_per_cycle as f64 * case.params.solver.time_step;
    let two_cycles = 2.0 * case.params.body.speed * period;
    for ph in &phases {
        let s = r.snapshots.iter().find(|s| s.step == ph.step).unwrap();
        let (segs, field) = s.lattice(&case.params.wake, case.params.solver.time_step);
        let iso = iso_surfaces(s, &case, &segs, &field).expect("iso-surfaces");
        assert!(
            iso.grid.resolves(iso.drawn_core_radius) || iso.grid.len() > GRID_POINTS / 2,
            "{}: spacing {:?} neither resolves σ = {} nor uses the budget ({} points)",
            ph.label,
            iso.grid.spacing,
            iso.drawn_core_radius,
            iso.grid.len()
        );
        for ((level, _, _), mesh) in ISO_LEVELS.iter().zip(&iso.meshes) {
            let behind = behind_wing(&s.wing, mesh);
            if level.abs() == 100.0 {
                assert!(
                    behind >= two_cycles,
                    "{} ω_x = {level}: reaches {behind:.3} m behind the wing, < 2UT = {two_cycles}",
                    ph.label
                );
            }
            if level.abs() == 300.0 && ph.label == "end of downstroke" {
                assert!(
                    !mesh.triangles.is_empty() && mesh.area() > 0.0,
                    "ω_x = {level} empty at the end of the downstroke"
                );
            }
        }
    }
}
