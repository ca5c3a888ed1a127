//! The UVLM against PteraSoftware 5.1.0's UVLM on its own flapping case, method for method
//! (data and provenance: `tests/data/ptera_flap/README.md`).
//!
//! Case: rigid rectangular wing, span 0.34 m, chord 0.15 m, root on the centre line, 1 m/s,
//! 5° angle of attack (body pitch), ρ = 1.225, each semi-wing rolling θ = 30° sin(2π 2 t)
//! about the body x-axis, 4 chordwise × 10 uniform spanwise panels per semi-wing (20 spanwise
//! elements, uniform spacing), free wake, Δt = T/30, 3 cycles. Coefficients on S = 0.051 m²,
//! q = ½ρU². PteraSoftware's method, reproduced here: rings at the quarter-panel points,
//! collocation at ¾ panel, every step the trailing ring's circulation shed and the wake
//! moved by forward Euler with the velocity of every vortex, loads Σ ρ Γ_e (V_e × l_e) +
//! ρ ∂G/∂t A n; its vortex cores: Scully's ρ²/(ρ² + r_c²) (Scully 1975; Vatistas, Kozel &
//! Mih 1991, n = 1), here [`CoreModel::Scully`](wakegait_core::biot_savart::CoreModel), with
//! r_c0 = 0.03 c̄ on the bound and wake rings and r_c² = r_c0² + 4·1.25643 (ν + 10⁻⁴|Γ|) age
//! on the wake, ν = 15.06e-6 m²/s (PteraSoftware 5.1.0: `_aerodynamics_functions.py`,
//! `_collapsed_velocities_from_line_vortices`, and `unsteady_ring_vortex_lattice_method.py`,
//! `wing_r_c0 = 0.03 * standard_mean_chord`; the older GitHub sources, v3.x, have no r_c0: a
//! singular bound kernel and r_c² = 4·1.25643 (ν + 10⁻⁴|Γ|) age). Measured: every mean and
//! RMS within 3 %, correlations ≥ 0.9999 (`uvlm_matches_pterasoftware_on_its_flapping_case`).
//!
//! Also PteraSoftware's convergence idea (last-cycle means under refinement of panels and
//! time step; `last_cycle_means_converge_under_refinement`, the ignored
//! `ptera_convergence_table`) and the differences of method as experiments (the ignored
//! `differences_of_method`: the Vatistas n = 2 core instead of Scully's, the singular bound
//! kernel, the growth without its Γ term); README "UVLM" and docs/uvlm.md have the tables.

use std::path::PathBuf;

use wakegait_core::fixtures::ptera_flap_case;
use wakegait_core::simulation::{CaseParams, simulate};

const S_REF: f64 = 0.051;
const Q_INF: f64 = 0.6125;

/// (step, C_L, C_T) of PteraSoftware's last cycle.
fn ptera_last_cycle() -> Vec<(usize, f64, f64)> {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/ptera_flap/lift_history.csv");
    let text = std::fs::read_to_string(path).expect("reference data");
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (is, icl, ict) = (col("step"), col("CL"), col("CT"));
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[is].parse().unwrap(),
                v[icl].parse().unwrap(),
                v[ict].parse().unwrap(),
            )
        })
        .collect()
}

/// (C_L, C_T) per step (0..=steps).
fn coefficients(case: &CaseParams) -> Vec<(f64, f64)> {
    let r = simulate(case, &mut |_| {}).expect("run");
    r.records
        .iter()
        .map(|x| (x.force.z / (Q_INF * S_REF), x.force.x / (Q_INF * S_REF)))
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}
fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let (ma, mb) = (mean(a), mean(b));
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

#[test]
fn uvlm_matches_pterasoftware_on_its_flapping_case() {
    let reference = ptera_last_cycle();
    assert_eq!(reference.len(), 30);
    let case = ptera_flap_case(4, 10, 30);
    let ours = coefficients(&case);
    let (mut cl, mut ct, mut pcl, mut pct) = (vec![], vec![], vec![], vec![]);
    for &(step, l, t) in &reference {
        cl.push(ours[step].0);
        ct.push(ours[step].1);
        pcl.push(l);
        pct.push(t);
    }
    let rows = [
        ("mean C_L", mean(&cl), mean(&pcl)),
        ("mean C_T", mean(&ct), mean(&pct)),
        ("RMS C_L", rms(&cl), rms(&pcl)),
        ("RMS C_T", rms(&ct), rms(&pct)),
    ];
    for (name, a, b) in rows {
        println!(
            "{name}: wakegait {a:.5}  PteraSoftware {b:.5}  ratio {:.4}",
            a / b
        );
    }
    let (rl, rt) = (correlation(&cl, &pcl), correlation(&ct, &pct));
    println!("correlation C_L {rl:.5}, C_T {rt:.5}");
    for (s, (a, b)) in reference.iter().zip(cl.iter().zip(&ct)) {
        println!("{:3} {:9.5} {:9.5} | {:9.5} {:9.5}", s.0, a, s.1, b, s.2);
    }
    // Measured (4×10, Δt = T/30, PteraSoftware's Scully cores and growth): mean C_L 0.2577 vs
    // 0.2545 (+1.3 %), mean C_T 0.1806 vs 0.1846 (−2.1 %), RMS C_L 1.3720 vs 1.3681
    // (+0.3 %), RMS C_T 0.2483 vs 0.2497 (−0.6 %), correlations 0.99998 (C_L) and 0.99993
    // (C_T). (With the Vatistas n = 2 stand-in of the same r_c0 the means were −2.8 % and
    // −8.0 %, the amplitudes −4.6 % and −6.1 %: `differences_of_method`.) Remaining
    // differences of method: PteraSoftware grows each ring's four legs with the ring's |Γ|
    // and age (c + 1)Δt, wakegait merges shared legs into one filament with the difference
    // of the two rings' Γ and the age of its rows (spanwise edge: its row's; streamwise: the
    // mean of its two rows'; the offset was not measured); and the first step. Tolerances: the 3 % for each and its 0.995 for the correlations.
    let tolerance = [0.03, 0.03, 0.03, 0.03];
    for ((name, a, b), tol) in rows.into_iter().zip(tolerance) {
        assert!(
            ((a - b) / b).abs() <= tol,
            "{name}: {a} vs PteraSoftware {b}"
        );
    }
    assert!(rl >= 0.995 && rt >= 0.995, "correlations {rl}, {rt}");
}

/// Last-cycle mean (C_L, C_T) (steps 2N + 1 … 3N, N = `spc`) of `case`.
fn last_cycle_means_of(case: &CaseParams, spc: usize) -> (f64, f64) {
    let c = coefficients(case);
    let last = &c[2 * spc + 1..=3 * spc];
    let cl: Vec<f64> = last.iter().map(|x| x.0).collect();
    let ct: Vec<f64> = last.iter().map(|x| x.1).collect();
    (mean(&cl), mean(&ct))
}

/// The same at `nc` × `ns` panels per semi-wing and `spc` steps per cycle.
fn last_cycle_means(nc: usize, ns: usize, spc: usize) -> (f64, f64) {
    last_cycle_means_of(&ptera_flap_case(nc, ns, spc), spc)
}

fn change(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (b.0 / a.0 - 1.0, b.1 / a.1 - 1.0)
}

/// PteraSoftware's convergence idea (its `convergence` module): the last cycle's mean loads
/// change ≤ 1 % under refinement of the panels and of the time step. Light version: Δt
/// T/30 → T/60 at 4 × 10 and chordwise 4 → 8 at T/60 (≈ 15 s). Measured with PteraSoftware's
/// Scully cores: C_L −0.10 % (met) and +1.21 % (not met: the fixed 4.5 mm core is a quarter
/// of the 18.75 mm panel chord at 8 chordwise panels, and Scully's wide core, factor 0.5 at
/// ρ = r_c, does not approach the singular limit under refinement at fixed core; with the
/// Vatistas stand-in it was +0.42 %); C_T +8.1 % and −1.4 % (not met in Δt: mean thrust
/// converges with the time step at about third order, see `ptera_convergence_table`).
/// Tolerances: the criterion where met, else the measured change rounded up, so a regression
/// shows.
#[test]
fn last_cycle_means_converge_under_refinement() {
    let base = last_cycle_means(4, 10, 30);
    let fine_t = last_cycle_means(4, 10, 60);
    let fine_c = last_cycle_means(8, 10, 60);
    let (dt_l, dt_t) = change(base, fine_t);
    let (dc_l, dc_t) = change(fine_t, fine_c);
    println!(
        "Δt T/30 → T/60: C_L {:+.2} %, C_T {:+.2} %",
        100.0 * dt_l,
        100.0 * dt_t
    );
    println!(
        "chordwise 4 → 8 at T/60: C_L {:+.2} %, C_T {:+.2} %",
        100.0 * dc_l,
        100.0 * dc_t
    );
    assert!(
        dt_l.abs() <= 0.01 && dc_l.abs() <= 0.015,
        "C_L {dt_l}, {dc_l}"
    );
    assert!(
        dt_t.abs() <= 0.09 && dc_t.abs() <= 0.02,
        "C_T {dt_t}, {dc_t}"
    );
    // At PteraSoftware's resolution the time step, not the panels, limits the mean thrust.
    assert!(dc_t.abs() < dt_t.abs());
}

/// The refinement table of docs/uvlm.md ("Convergence on PteraSoftware's case"): panels and
/// time step.
#[test]
#[ignore = "≈ 3 min in release: cargo test --release -p wakegait-core --test validation_uvlm_ptera -- --ignored --nocapture ptera_convergence_table"]
fn ptera_convergence_table() {
    let grid = [
        (4, 10, 30),
        (4, 10, 60),
        (4, 10, 120),
        (8, 10, 30),
        (8, 10, 60),
        (8, 10, 120),
        (16, 10, 60),
        (4, 20, 30),
        (4, 20, 60),
        (8, 20, 60),
        (8, 20, 120),
        (16, 10, 120),
    ];
    let r: Vec<(f64, f64)> = grid
        .iter()
        .map(|&(nc, ns, spc)| {
            let m = last_cycle_means(nc, ns, spc);
            println!(
                "{nc:2} × {ns} T/{spc:3}: mean C_L {:.5}, C_T {:.5}",
                m.0, m.1
            );
            m
        })
        .collect();
    // Time step at 4 × 10: C_T's change shrinks 8.1 % → 1.1 % (order ≈ 2.8); C_L ≤ 0.1 %.
    let (a, b) = (change(r[0], r[1]), change(r[1], r[2]));
    assert!(
        b.1.abs() < 0.25 * a.1.abs() && b.1.abs() < 0.015,
        "{a:?} {b:?}"
    );
    assert!(a.0.abs() < 0.01 && b.0.abs() < 0.01);
    // C_L meets the 1 % criterion under refinement of the time step and of the span from
    // T/60 on (measured −0.18 %, +0.59 %, +0.66 %) ...
    for (i, j) in [(9, 10), (1, 8), (4, 9)] {
        let d = change(r[i], r[j]);
        assert!(
            d.0.abs() <= 0.01,
            "{:?} → {:?}: C_L {}",
            grid[i],
            grid[j],
            d.0
        );
    }
    // ... but not chordwise: +1.21 %, +1.29 %, +1.27 %, +1.18 %, +1.40 % (4 → 8 and 8 → 16 at
    // T/60 and T/120, 4 → 8 at 20 spanwise), not shrinking, because PteraSoftware's core is a
    // fixed 0.03 c̄ = 4.5 mm whatever the panel (half a panel chord at 16) and Scully's
    // 1 − g = r_c²/(ρ² + r_c²) reaches the neighbouring panels. Bound: measured rounded up.
    for (i, j) in [(1, 4), (4, 6), (8, 9), (2, 5), (5, 11)] {
        let d = change(r[i], r[j]);
        assert!(
            d.0 > 0.0 && d.0 <= 0.015,
            "{:?} → {:?}: C_L {}",
            grid[i],
            grid[j],
            d.0
        );
    }
}

/// The differences of method from PteraSoftware (module docs), as experiments on the 4 × 10,
/// T/30 case, not a tuning: each replaces one of PteraSoftware's choices in the fixture by
/// another and measures how far the last-cycle means move. (1) The core form: Vatistas n = 2
/// instead of Scully at the same r_c0 and growth, on the bound and wake rings (the earlier
/// fixture), and on the bound rings only. (2) The singular bound kernel (Scully wake kept).
/// (3) The Γ-independent growth δν' = λν (a₁ = 0). Measured values: docs/uvlm.md,
/// "Differences of method".
#[test]
#[ignore = "experiment (≈ 5 s in release): cargo test --release -p wakegait-core --test validation_uvlm_ptera -- --ignored --nocapture differences_of_method"]
fn differences_of_method() {
    use wakegait_core::aero::AeroModel;
    use wakegait_core::biot_savart::CoreModel;
    use wakegait_core::uvlm::BoundCore;
    use wakegait_core::wake::{CoreGrowth, CoreGrowthLaw};
    let rc0 = 0.03 * 0.15;
    let base = last_cycle_means(4, 10, 30);
    let with = |bound: Option<CoreModel>, wake: Option<CoreModel>, a1: Option<f64>| {
        let mut case = ptera_flap_case(4, 10, 30);
        if let (AeroModel::Uvlm(p), Some(core)) = (&mut case.aero.model, bound) {
            p.bound_core = BoundCore::Model(core);
        }
        if let Some(core) = wake {
            case.wake.core = core;
        }
        if let (Some(g), Some(a1)) = (case.wake.core_growth.as_mut(), a1) {
            g.law = CoreGrowthLaw::BhagwatLeishman { a1 };
        }
        last_cycle_means_of(&case, 30)
    };
    let vatistas = CoreModel::Vatistas { radius: rc0 };
    let both = change(base, with(Some(vatistas), Some(vatistas), None));
    let bound_only = change(base, with(Some(vatistas), None, None));
    let singular = change(base, with(Some(CoreModel::None), None, None));
    let laminar = change(base, with(None, None, Some(0.0)));
    for (name, d) in [
        ("Vatistas n = 2 bound and wake", both),
        ("Vatistas n = 2 bound only", bound_only),
        ("singular bound", singular),
        ("growth without the 1e-4 |Γ| term", laminar),
    ] {
        println!(
            "{name}: mean C_L {:+.2} %, C_T {:+.2} %",
            100.0 * d.0,
            100.0 * d.1
        );
    }
    // The fixture's growth law is PteraSoftware's (Bhagwat–Leishman form of it).
    let g = ptera_flap_case(4, 10, 30).wake.core_growth.expect("growth");
    let expect = CoreGrowth {
        law: CoreGrowthLaw::BhagwatLeishman { a1: 1.25643e-4 },
        kinematic_viscosity: 1.25643 * 15.06e-6,
        strain_correction: false,
    };
    assert_eq!(g, expect);
    // The core form moves the means: Scully's wider core (factor 0.5 at ρ = r_c against
    // Vatistas' 0.71) raises lift and thrust.
    assert!(both.0 < -0.01 && both.1 < -0.02, "{both:?}");
    // The Γ term of the growth is a small effect here.
    assert!(
        laminar.0.abs() < 0.01 && laminar.1.abs() < 0.01,
        "{laminar:?}"
    );
}

/// wakegait's default arithmetic of the wake's sums (f32, `Summation::Auto`) on the same case
/// moves the loads by round-off only: every step's force within 1e-5 of the peak force of the
/// f64 direct-sum run (measured 4.2e-7; f32 carries ~1e-7 per term, which the free wake
/// carries over 90 steps). This is what the `uvlm_bench` timing of the f32 run relies on.
#[test]
fn default_f32_sums_give_the_f64_loads() {
    let case = ptera_flap_case(4, 10, 30);
    let mut case32 = case.clone();
    case32.wake.precision = wakegait_core::wake::Precision::F32;
    case32.wake.summation = wakegait_core::treecode::Summation::default();
    let a = simulate(&case, &mut |_| {}).expect("run");
    let b = simulate(&case32, &mut |_| {}).expect("run");
    let peak = a.records.iter().fold(0.0_f64, |m, r| m.max(r.force.norm()));
    let diff = a
        .records
        .iter()
        .zip(&b.records)
        .fold(0.0_f64, |m, (x, y)| m.max((x.force - y.force).norm()));
    println!(
        "f32 against f64 sums: max |dF| {:.2e} of the peak",
        diff / peak
    );
    assert!(peak > 0.0 && diff <= 1e-5 * peak, "{diff} of {peak}");
}

/// The default rear leg (`TrailingLeg::StepFraction`: its displacement along the surface,
/// the spanwise part limited) against PteraSoftware's own rule (`TrailingLeg::PTERA`, the
/// whole V_rel, the fixture's) on PteraSoftware's case, both against PteraSoftware's
/// reference: what the default's difference of method does on the method-for-method case.
/// The rules differ by the rear leg's offset normal to the surface, q Δt |V_rel·n|, up to
/// 4.6 mm at the tips (rolling at 1.1 m/s, Δt = T/30), an eighth of a panel chord. Measured:
/// PteraSoftware's rule +1.3 / −2.1 / +0.3 / −0.6 % (mean C_L, mean C_T, RMS C_L, RMS C_T
/// against PteraSoftware), the default −0.6 / −3.7 / −0.6 / −2.0 %, correlations 1.00000 /
/// 0.99993: the rules differ by 0.9–1.9 %. Asserted: ≤ 2.5 % between the rules in each, and
/// correlations ≥ 0.9999 for the default.
#[test]
fn default_trailing_leg_on_ptera_s_case() {
    use wakegait_core::aero::AeroModel;
    use wakegait_core::uvlm::TrailingLeg;
    let reference = ptera_last_cycle();
    let ptera = ptera_flap_case(4, 10, 30);
    let mut default = ptera.clone();
    let AeroModel::Uvlm(p) = &mut default.aero.model else {
        unreachable!()
    };
    assert_eq!(p.trailing_leg, TrailingLeg::PTERA);
    p.trailing_leg = TrailingLeg::QUARTER_STEP;
    let (pcl, pct): (Vec<f64>, Vec<f64>) = reference.iter().map(|r| (r.1, r.2)).unzip();
    let mut stats = vec![];
    for (label, case) in [("PteraSoftware's rule", &ptera), ("default", &default)] {
        let c = coefficients(case);
        let (cl, ct): (Vec<f64>, Vec<f64>) = reference.iter().map(|r| c[r.0]).unzip();
        stats.push((
            [mean(&cl), mean(&ct), rms(&cl), rms(&ct)],
            correlation(&cl, &pcl).min(correlation(&ct, &pct)),
        ));
        println!(
            "{label}: mean C_L {:.4} ({:+.1} %), mean C_T {:.4} ({:+.1} %), RMS C_L {:.4} \
             ({:+.1} %), RMS C_T {:.4} ({:+.1} %), correlation {:.5} / {:.5}",
            mean(&cl),
            100.0 * (mean(&cl) / mean(&pcl) - 1.0),
            mean(&ct),
            100.0 * (mean(&ct) / mean(&pct) - 1.0),
            rms(&cl),
            100.0 * (rms(&cl) / rms(&pcl) - 1.0),
            rms(&ct),
            100.0 * (rms(&ct) / rms(&pct) - 1.0),
            correlation(&cl, &pcl),
            correlation(&ct, &pct)
        );
    }
    let ((rule, _), (ours, corr)) = (stats[0], stats[1]);
    for (a, b) in ours.iter().zip(rule) {
        assert!(
            ((a - b) / b).abs() <= 0.025,
            "default {a} vs PteraSoftware's rule {b}"
        );
    }
    assert!(corr >= 0.9999, "correlation {corr}");
}
