//! Gait design (DESIGN.md §9): design vector application, the cost J, the resampling rule,
//! the bat reference and the three searches.
//!
//! Twin experiments: a target simulated at a known design d* = (c_p, Λ_d) = (0.143 m, 17.3°)
//! inside the bounds [0.08, 0.20] m × [0, 40]° must be recovered by each method. The
//! tolerance comes from the cost landscape: near d* (where J = 0 exactly) the wake is linear
//! in the design, W(d* + δ) ≈ W(d*) + A δ, so RMS(d* + δ)² ≈ δᵀ G δ with the Gram matrix
//! G = AᵀA / N of the wake sensitivities (computed here by finite differences). A search that
//! ends at RMS ≤ ε is then within |δ_i| ≤ ε √((G⁻¹)_ii) of d* in variable i; the tests allow
//! twice that (the linearisation is checked against the simulated RMS). Nelder–Mead and
//! CMA-ES must reach ε = 0.01 mm (their x tolerance of 10⁻⁴ of the range is far finer); the
//! grid's ε is the smallest linearised RMS among the four grid nodes around d* (measured
//! landscape: 1.21 mm of RMS per mm of c_p, 1.54 mm per degree of Λ_d, correlation −0.89, so
//! the tolerances are ≈ 3.6e-5 m and 0.028° for ε = 0.01 mm).
//!
//! Small cases keep the suite fast: 16 elements, 30 steps per cycle, 2 cycles, prescribed wake.

use std::sync::Mutex;

use wakegait_core::aero::AeroParams;
use wakegait_core::design::*;
use wakegait_core::geometry::{Mount, Planform, WingParams};
use wakegait_core::kinematics::{BodyParams, FourierSeries, GaitParams, Morphing, presets};
use wakegait_core::linkage::LinkageParams;
use wakegait_core::simulation::{CaseParams, SolverParams, simulate};
use wakegait_core::wake::{WakeMode, WakeParams, WakeStructure};

/// Body-gap fraction g/L of the design wing (Aerobat's mount, 0.34 m span: 38.24 mm).
static GAP: std::sync::LazyLock<f64> =
    std::sync::LazyLock::new(|| wakegait_core::geometry::Mount::Aerobat.root_gap() / 0.34);
const TRUE_CP: f64 = 0.143;
const TRUE_SWEEP: f64 = 17.3;

fn case(elements: usize, steps_per_cycle: usize, cycles: usize, mode: WakeMode) -> CaseParams {
    CaseParams {
        wing: WingParams {
            span: 0.34,
            mean_chord: 0.15,
            proximal_span: 0.05,
            planform: Planform::Armwing {
                proximal_chord: 0.15,
                distal_sweep: 0.0,
            },
            mount: Mount::Aerobat,
            pitch_axis: Default::default(),
        },
        gait: GaitParams::symmetric(2.0, 0.0, Morphing::ThreeAxes(presets::three_axes())),
        body: BodyParams::default(),
        aero: AeroParams {
            min_airspeed: 0.05,
            added_mass: false,
            ..AeroParams::default()
        },
        solver: SolverParams {
            elements,
            time_step: 0.5 / steps_per_cycle as f64,
            steps: cycles * steps_per_cycle,
        },
        wake: WakeParams {
            mode,
            ..Default::default()
        },
        snapshot_steps: vec![],
    }
}

fn small() -> CaseParams {
    case(16, 30, 2, WakeMode::Prescribed)
}

fn space() -> DesignSpace {
    DesignSpace::new(vec![
        Bounds {
            variable: DesignVariable::DistalSweep,
            lower: 0.0,
            upper: 40.0,
        },
        Bounds {
            variable: DesignVariable::ProximalChord,
            lower: 0.08,
            upper: 0.20,
        },
    ])
    .unwrap()
}

fn steps_per_cycle(p: &CaseParams) -> usize {
    (1.0 / (p.gait.frequency * p.solver.time_step)).round() as usize
}

fn wake_of(p: &CaseParams) -> WakeStructure {
    let r = simulate(p, &mut |_| {}).unwrap();
    WakeStructure::from_wake(
        &r.final_wake,
        &r.final_wing.body_position,
        steps_per_cycle(p),
    )
}

/// The search objective: the core's one [`objective`] (the CLI and Python use it too).
fn evaluate_with<'a>(
    space: &'a DesignSpace,
    base: &'a CaseParams,
    target: &'a WakeStructure,
) -> impl Fn(&[f64]) -> Evaluation + Sync + 'a {
    move |x: &[f64]| objective(space, base, target, steps_per_cycle(base), x)
}

fn twin_target() -> WakeStructure {
    let s = space();
    wake_of(&s.apply(&small(), &[TRUE_CP, TRUE_SWEEP]).unwrap())
}

fn quiet() -> impl Observer {
    |_: &Record| {}
}

/// Gram matrix G (2×2, in m² per unit of each variable) of the wake sensitivities at d*.
fn gram(s: &DesignSpace, base: &CaseParams) -> [[f64; 2]; 2] {
    let w0 = wake_of(&s.apply(base, &[TRUE_CP, TRUE_SWEEP]).unwrap());
    let h = [1e-4, 0.01];
    let cols: Vec<Vec<[f64; 3]>> = (0..2)
        .map(|i| {
            let mut x = [TRUE_CP, TRUE_SWEEP];
            x[i] += h[i];
            let w = wake_of(&s.apply(base, &x).unwrap());
            w.points
                .iter()
                .zip(&w0.points)
                .map(|(a, b)| {
                    let d = (a - b) / h[i];
                    [d.x, d.y, d.z]
                })
                .collect()
        })
        .collect();
    let n = w0.points.len() as f64;
    let dot = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        a.iter()
            .zip(b)
            .map(|(p, q)| p[0] * q[0] + p[1] * q[1] + p[2] * q[2])
            .sum::<f64>()
            / n
    };
    [
        [dot(&cols[0], &cols[0]), dot(&cols[0], &cols[1])],
        [dot(&cols[1], &cols[0]), dot(&cols[1], &cols[1])],
    ]
}

/// √((G⁻¹)_ii) for i = 0, 1: the design error per unit RMS [unit of variable / m].
fn error_per_rms(g: [[f64; 2]; 2]) -> [f64; 2] {
    let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
    assert!(det > 0.0, "G must be positive definite: {g:?}");
    [(g[1][1] / det).sqrt(), (g[0][0] / det).sqrt()]
}

#[test]
fn variables_have_names_units_and_canonical_order() {
    let s = space();
    assert_eq!(s.names(), vec!["proximal_chord", "distal_sweep_deg"]);
    for v in DesignVariable::all() {
        assert_eq!(DesignVariable::from_name(&v.name()), Some(v));
    }
    assert_eq!(
        DesignVariable::from_name("humerus_amplitude_deg"),
        Some(DesignVariable::Shape {
            variable: ShapeVariable::Humerus,
            coefficient: Coefficient::Amplitude
        })
    );
    assert_eq!(DesignVariable::from_name("spam"), None);
    let reversed = DesignSpace::new(vec![Bounds {
        variable: DesignVariable::ProximalChord,
        lower: 0.2,
        upper: 0.1,
    }]);
    assert!(
        matches!(&reversed, Err(DesignError::Space(m)) if m.contains("proximal_chord") && m.contains("lower < upper")),
        "{reversed:?}"
    );
    assert_eq!(s.from_unit(&[1.0, 1.0]), vec![0.20, 40.0]);
    assert_eq!(s.from_unit(&[-0.5, 2.0]), vec![0.08, 40.0]);
}

#[test]
fn apply_sets_the_planform_and_rejects_a_non_positive_tip_chord() {
    let s = space();
    let p = s.apply(&small(), &[0.12, 25.0]).unwrap();
    match p.wing.planform {
        Planform::Armwing {
            proximal_chord,
            distal_sweep,
        } => {
            assert_eq!(proximal_chord, 0.12);
            assert!((distal_sweep - 25f64.to_radians()).abs() < 1e-15);
        }
        other => panic!("{other:?}"),
    }
    // c_t = 2 (c̄ l − c_p l_p)/l_d − c_p ≤ 0 for c_p ≥ 0.2318 m.
    let wide = DesignSpace::new(vec![Bounds {
        variable: DesignVariable::ProximalChord,
        lower: 0.08,
        upper: 0.30,
    }])
    .unwrap();
    let err = wide.apply(&small(), &[0.25]).unwrap_err().to_string();
    assert!(
        err.contains("proximal_chord") && err.contains("tip chord"),
        "{err}"
    );
    // Not applicable to a rectangular wing.
    let mut rect = small();
    rect.wing.planform = Planform::Rectangular;
    let e = s.check_applicable(&rect).unwrap_err().to_string();
    assert!(e.contains("proximal_chord") && e.contains("armwing"), "{e}");
}

#[test]
fn amplitude_and_phase_scale_and_delay_the_whole_waveform() {
    let base = small();
    let s = DesignSpace::new(vec![
        Bounds {
            variable: DesignVariable::Shape {
                variable: ShapeVariable::Humerus,
                coefficient: Coefficient::Amplitude,
            },
            lower: 0.0,
            upper: 90.0,
        },
        Bounds {
            variable: DesignVariable::Shape {
                variable: ShapeVariable::Humerus,
                coefficient: Coefficient::Phase,
            },
            lower: -180.0,
            upper: 180.0,
        },
        Bounds {
            variable: DesignVariable::Shape {
                variable: ShapeVariable::Humerus,
                coefficient: Coefficient::Mean,
            },
            lower: -45.0,
            upper: 45.0,
        },
    ])
    .unwrap();
    let old = presets::humerus();
    let (a0, p0) = fundamental(&old);
    let (amp, phase, mean) = (30.0_f64, 20.0_f64, -5.0_f64);
    // Canonical order: mean, amplitude, phase.
    let p = s.apply(&base, &[mean, amp, phase]).unwrap();
    let Morphing::ThreeAxes(f) = &p.gait.left else {
        panic!()
    };
    assert_eq!(p.gait.left, p.gait.right, "both wings change alike");
    let (a1, p1) = fundamental(&f.humerus);
    assert!((a1 - amp.to_radians()).abs() < 1e-12);
    assert!((p1 - phase.to_radians()).abs() < 1e-12);
    let k = amp.to_radians() / a0;
    let d = phase.to_radians() - p0;
    for i in 0..24 {
        let phi = i as f64 * 0.3;
        let want = mean.to_radians() + k * (old.eval(phi - d).0 - old.mean);
        assert!((f.humerus.eval(phi).0 - want).abs() < 1e-12, "phase {phi}");
    }
    // A series without a fundamental gets one.
    let mut rigid = base.clone();
    rigid.gait = GaitParams::symmetric(
        2.0,
        0.0,
        Morphing::Rigid {
            flap: FourierSeries::constant(0.0),
            pitch: FourierSeries::constant(0.0),
        },
    );
    let p = s.apply(&rigid, &[0.0, amp, phase]).unwrap();
    let Morphing::Rigid { flap, .. } = &p.gait.left else {
        panic!()
    };
    let (a, ph) = fundamental(flap);
    assert!((a - amp.to_radians()).abs() < 1e-12 && (ph - phase.to_radians()).abs() < 1e-12);
    // Sweep is not a variable of a one-axis gait.
    let mut one = base.clone();
    one.gait = GaitParams::symmetric(
        2.0,
        0.0,
        Morphing::OneAxis {
            humerus: presets::humerus(),
            radius: presets::radius(),
        },
    );
    let sweep = DesignSpace::new(vec![Bounds {
        variable: DesignVariable::Shape {
            variable: ShapeVariable::Sweep,
            coefficient: Coefficient::Amplitude,
        },
        lower: 0.0,
        upper: 30.0,
    }])
    .unwrap();
    let e = sweep.check_applicable(&one).unwrap_err().to_string();
    assert!(
        e.contains("sweep_amplitude_deg") && e.contains("three-axes"),
        "{e}"
    );
}

#[test]
fn a_linkage_that_does_not_close_is_infeasible_not_a_crash() {
    let mut base = small();
    base.gait = GaitParams::symmetric(
        2.0,
        0.0,
        Morphing::KineticSculpture(LinkageParams::default()),
    );
    let s = DesignSpace::new(vec![Bounds {
        variable: DesignVariable::LinkageScale,
        lower: 0.3,
        upper: 2.0,
    }])
    .unwrap();
    s.check_applicable(&base).unwrap();
    let p = s.apply(&base, &[1.0]).unwrap();
    assert_eq!(
        p.gait.left,
        Morphing::KineticSculpture(LinkageParams::default())
    );
    let err = s.apply(&base, &[0.3]).unwrap_err().to_string();
    assert!(
        err.contains("linkage_scale") && err.contains("does not close"),
        "{err}"
    );
    // A whole sweep over the range runs, with the open linkages reported.
    let target = wake_of(&p);
    let eval = evaluate_with(&s, &base, &target);
    let r = search(
        &s,
        &SearchOptions {
            method: Method::Grid(GridOptions { points: vec![6] }),
            max_evaluations: 6,
        },
        &eval,
        &[],
        &quiet(),
    )
    .unwrap();
    assert!(r.records.iter().any(
        |r| matches!(&r.evaluation, Evaluation::Infeasible(m) if m.contains("does not close"))
    ));
    assert!(r.best.is_some());
}

#[test]
fn cost_is_the_mean_squared_point_distance() {
    let w = twin_target();
    let m = wake_match(&w, &w).unwrap();
    assert_eq!(m.cost_m2, 0.0);
    assert_eq!(m.circulation_rms, Some(0.0));
    let mut shifted = w.clone();
    for p in &mut shifted.points {
        p.x += 0.001;
        p.y -= 0.002;
        p.z += 0.002;
    }
    let m = wake_match(&shifted, &w).unwrap();
    assert!((m.cost_m2 - 9e-6).abs() < 1e-15, "{}", m.cost_m2);
    assert!((m.rms_m() - 0.003).abs() < 1e-12);
    let mut short = w.clone();
    short.rows -= 1;
    short.points.truncate(short.rows * short.columns);
    short.gamma.truncate(short.rows * short.columns);
    assert!(matches!(
        wake_match(&short, &w),
        Err(DesignError::Layout { .. })
    ));
}

#[test]
fn resampling_is_exact_for_fields_linear_in_phase_and_span_fraction() {
    // A target on 7 rows x 5 uniform columns whose points are linear in (cycle fraction f,
    // span fraction η): bilinear resampling onto 30 x 17 cosine columns must reproduce the
    // linear field exactly, including the rows before the first target row (extrapolated).
    let (rt, ct) = (7, 5);
    let field =
        |f: f64, eta: f64| nalgebra::Vector3::new(0.3 * f - 0.1, 0.17 * eta, 0.02 * f + 0.01 * eta);
    let mut t = WakeStructure {
        rows: rt,
        columns: ct,
        ..Default::default()
    };
    for r in 0..rt {
        for j in 0..ct {
            t.points.push(field(
                (r + 1) as f64 / rt as f64,
                ColumnSpacing::Uniform.span_fractions(ct, *GAP)[j],
            ));
            t.gamma.push((j + 1 < ct).then_some(1.0 + r as f64));
        }
    }
    let out = resample(&t, ColumnSpacing::Uniform, 30, 17, *GAP).unwrap();
    assert_eq!((out.rows, out.columns), (30, 17));
    for r in 0..30 {
        for j in 0..17 {
            let want = field(
                (r + 1) as f64 / 30.0,
                ColumnSpacing::Cosine.span_fractions(17, *GAP)[j],
            );
            assert!(
                (out.points[r * 17 + j] - want).norm() < 1e-14,
                "row {r} col {j}"
            );
        }
        assert!(out.gamma[r * 17 + 16].is_none());
        let want_gamma = 1.0 + ((r + 1) as f64 / 30.0 * rt as f64 - 1.0);
        assert!((out.gamma[r * 17].unwrap() - want_gamma).abs() < 1e-12);
    }
    // Same layout and cosine spacing: unchanged.
    let w = twin_target();
    assert_eq!(
        resample(&w, ColumnSpacing::Cosine, w.rows, w.columns, *GAP).unwrap(),
        w
    );
}

#[test]
fn resampled_own_wake_at_another_resolution_costs_almost_nothing_at_the_true_design() {
    // Target: the true design simulated with 24 elements and 48 steps per cycle; the search
    // layout has 16 elements and 30 steps. The resampled target differs from the design's
    // own wake by interpolation error only, far below the cost of a small design change.
    let s = space();
    let fine = case(24, 48, 2, WakeMode::Prescribed);
    let target = wake_of(&s.apply(&fine, &[TRUE_CP, TRUE_SWEEP]).unwrap());
    let w = wake_of(&s.apply(&small(), &[TRUE_CP, TRUE_SWEEP]).unwrap());
    let resampled = resample(&target, ColumnSpacing::Cosine, w.rows, w.columns, *GAP).unwrap();
    let at_truth = wake_match(&w, &resampled).unwrap().rms_m();
    let nearby = wake_of(
        &s.apply(&small(), &[TRUE_CP + 0.005, TRUE_SWEEP + 2.0])
            .unwrap(),
    );
    let off = wake_match(&nearby, &resampled).unwrap().rms_m();
    println!(
        "resampled target: RMS at the true design {:.4} mm, at (+5 mm, +2 deg) {:.3} mm",
        at_truth * 1e3,
        off * 1e3
    );
    assert!(at_truth < 0.5e-3, "RMS at the true design {at_truth} m");
    assert!(at_truth < 0.1 * off, "{at_truth} vs {off}");
    // The searches find the true design through the resampled target.
    let base = small();
    let eval = evaluate_with(&s, &base, &resampled);
    let r = search(
        &s,
        &SearchOptions {
            method: Method::NelderMead(NelderMeadOptions::default()),
            max_evaluations: 150,
        },
        &eval,
        &[],
        &quiet(),
    )
    .unwrap();
    let best = r.best.unwrap();
    println!("resampled twin: best {:?}", best.x);
    assert!((best.x[0] - TRUE_CP).abs() < 2e-3 && (best.x[1] - TRUE_SWEEP).abs() < 1.0);
}

fn twin(method: Method, max_evaluations: usize) -> (SearchResult, [f64; 2], [[f64; 2]; 2]) {
    let s = space();
    let target = twin_target();
    let base = small();
    let eval = evaluate_with(&s, &base, &target);
    let r = search(
        &s,
        &SearchOptions {
            method,
            max_evaluations,
        },
        &eval,
        &[],
        &quiet(),
    )
    .unwrap();
    let g = gram(&s, &base);
    (r, error_per_rms(g), g)
}

fn check_twin(name: &str, r: &SearchResult, per_rms: [f64; 2], g: [[f64; 2]; 2], eps: f64) {
    let best = r.best.as_ref().unwrap();
    let rms = best.evaluation.cost().sqrt();
    let d = [best.x[0] - TRUE_CP, best.x[1] - TRUE_SWEEP];
    let lin = (d[0] * d[0] * g[0][0] + 2.0 * d[0] * d[1] * g[0][1] + d[1] * d[1] * g[1][1]).sqrt();
    let tol = [2.0 * eps * per_rms[0], 2.0 * eps * per_rms[1]];
    println!(
        "{name}: {} evaluations ({:?}), best c_p = {:.6} m (error {:.2e} m, tol {:.2e}), Λ_d = {:.4} deg (error {:.2e} deg, tol {:.2e}); RMS {:.2e} mm (linearised {:.2e} mm)",
        r.records.len(),
        r.stop,
        best.x[0],
        d[0],
        tol[0],
        best.x[1],
        d[1],
        tol[1],
        rms * 1e3,
        lin * 1e3
    );
    assert!(rms <= eps, "{name}: RMS {rms} m > {eps} m");
    assert!(
        d[0].abs() <= tol[0],
        "{name}: c_p error {} > {}",
        d[0],
        tol[0]
    );
    assert!(
        d[1].abs() <= tol[1],
        "{name}: sweep error {} > {}",
        d[1],
        tol[1]
    );
}

#[test]
fn twin_experiment_nelder_mead() {
    let (r, per_rms, g) = twin(Method::NelderMead(NelderMeadOptions::default()), 150);
    println!(
        "landscape: RMS per unit error: {:.3} mm per mm of c_p, {:.3} mm per deg of Λ_d; correlation {:.3}",
        g[0][0].sqrt(),
        g[1][1].sqrt() * 1e3,
        g[0][1] / (g[0][0] * g[1][1]).sqrt()
    );
    check_twin("nelder-mead", &r, per_rms, g, 1e-5);
}

#[test]
fn twin_experiment_cma_es() {
    let (r, per_rms, g) = twin(Method::CmaEs(CmaEsOptions::default()), 300);
    check_twin("cma-es", &r, per_rms, g, 1e-5);
}

#[test]
fn twin_experiment_grid() {
    let points = vec![7, 7];
    let (r, per_rms, g) = twin(
        Method::Grid(GridOptions {
            points: points.clone(),
        }),
        49,
    );
    assert_eq!(r.stop, StopReason::GridComplete);
    assert_eq!(r.records.len(), 49);
    // ε: the smallest linearised RMS among the four nodes of the grid cell holding d* (the
    // bowl is strongly correlated, ρ ≈ −0.89, so the best node need not be the nearest one).
    let h = [0.12 / 6.0, 40.0 / 6.0];
    let lin = |d: [f64; 2]| {
        (d[0] * d[0] * g[0][0] + 2.0 * d[0] * d[1] * g[0][1] + d[1] * d[1] * g[1][1]).sqrt()
    };
    let cell = [
        0.08 + ((TRUE_CP - 0.08) / h[0]).floor() * h[0],
        (TRUE_SWEEP / h[1]).floor() * h[1],
    ];
    let eps = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
        .iter()
        .map(|(a, b)| {
            lin([
                cell[0] + a * h[0] - TRUE_CP,
                cell[1] + b * h[1] - TRUE_SWEEP,
            ])
        })
        .fold(f64::MAX, f64::min);
    check_twin("grid 7x7", &r, per_rms, g, 1.05 * eps);
    // and the best node is one of the nodes around d*.
    let best = r.best.unwrap();
    assert!((best.x[0] - TRUE_CP).abs() <= h[0] && (best.x[1] - TRUE_SWEEP).abs() <= h[1]);
}

/// Evaluations in a resumed search: a prefix of an earlier log is reused, the rest evaluated,
/// no known design evaluated again, and the result is the same.
fn resume_check(method: Method, max_evaluations: usize, prefix: usize) {
    let s = space();
    let target = twin_target();
    let base = small();
    let eval = evaluate_with(&s, &base, &target);
    let options = SearchOptions {
        method,
        max_evaluations,
    };
    let full = search(&s, &options, &eval, &[], &quiet()).unwrap();
    assert!(full.records.len() > prefix);
    // "Interrupted" after `prefix` evaluations that finished in some other order.
    let mut known: Vec<Record> = full.records[..prefix].to_vec();
    known.reverse();
    let called = Mutex::new(Vec::<Vec<f64>>::new());
    let counting = |x: &[f64]| {
        called.lock().unwrap().push(x.to_vec());
        eval(x)
    };
    let seen = Mutex::new(0usize);
    let observer = |_: &Record| *seen.lock().unwrap() += 1;
    let resumed = search(&s, &options, &counting, &known, &observer).unwrap();
    let called = called.into_inner().unwrap();
    assert_eq!(resumed.reused_evaluations, prefix);
    assert_eq!(resumed.new_evaluations, full.records.len() - prefix);
    assert_eq!(called.len(), full.records.len() - prefix);
    assert_eq!(*seen.lock().unwrap(), called.len());
    for x in &called {
        assert!(!known.iter().any(|k| &k.x == x), "{x:?} evaluated again");
    }
    let id = |r: &Option<Record>| {
        r.as_ref()
            .map(|r| (r.index, r.x.clone(), r.evaluation.clone()))
    };
    assert_eq!(id(&resumed.best), id(&full.best));
    assert_eq!(resumed.stop, full.stop);
    let strip = |r: &[Record]| -> Vec<(usize, Vec<f64>, Evaluation)> {
        r.iter()
            .map(|r| (r.index, r.x.clone(), r.evaluation.clone()))
            .collect()
    };
    assert_eq!(strip(&resumed.records), strip(&full.records));
}

#[test]
fn resumed_nelder_mead_repeats_nothing_and_ends_the_same() {
    resume_check(Method::NelderMead(NelderMeadOptions::default()), 60, 17);
}

#[test]
fn resumed_cma_es_repeats_nothing_and_ends_the_same() {
    resume_check(Method::CmaEs(CmaEsOptions::default()), 40, 15);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let s = space();
    let target = twin_target();
    let base = small();
    let eval = evaluate_with(&s, &base, &target);
    let run = |threads: usize, method: Method| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                search(
                    &s,
                    &SearchOptions {
                        method,
                        max_evaluations: 40,
                    },
                    &eval,
                    &[],
                    &quiet(),
                )
                .unwrap()
            })
    };
    for method in [
        Method::CmaEs(CmaEsOptions {
            seed: 7,
            ..Default::default()
        }),
        Method::NelderMead(NelderMeadOptions::default()),
    ] {
        let a = run(1, method.clone());
        let b = run(3, method);
        let strip = |r: &SearchResult| -> Vec<(Vec<f64>, Evaluation)> {
            r.records
                .iter()
                .map(|r| (r.x.clone(), r.evaluation.clone()))
                .collect()
        };
        assert_eq!(strip(&a), strip(&b));
    }
}

#[test]
fn infeasible_designs_are_logged_with_a_reason_and_the_search_goes_on() {
    // Bounds reaching past the tip-chord limit c_p < 0.2318 m.
    let s = DesignSpace::new(vec![
        Bounds {
            variable: DesignVariable::ProximalChord,
            lower: 0.08,
            upper: 0.30,
        },
        Bounds {
            variable: DesignVariable::DistalSweep,
            lower: 0.0,
            upper: 40.0,
        },
    ])
    .unwrap();
    let target = twin_target();
    let base = small();
    let eval = evaluate_with(&s, &base, &target);
    let grid = search(
        &s,
        &SearchOptions {
            method: Method::Grid(GridOptions { points: vec![5, 3] }),
            max_evaluations: 15,
        },
        &eval,
        &[],
        &quiet(),
    )
    .unwrap();
    let infeasible: Vec<&Record> = grid
        .records
        .iter()
        .filter(|r| r.evaluation.status() == "infeasible")
        .collect();
    assert_eq!(infeasible.len(), 6, "c_p = 0.245 and 0.30 rows");
    assert!(infeasible.iter().all(|r| r.x[0] > 0.2318));
    for method in [
        Method::NelderMead(NelderMeadOptions {
            start: Some(vec![0.25, 20.0]),
            ..Default::default()
        }),
        Method::CmaEs(CmaEsOptions::default()),
    ] {
        let r = search(
            &s,
            &SearchOptions {
                method,
                max_evaluations: 200,
            },
            &eval,
            &[],
            &quiet(),
        )
        .unwrap();
        let best = r.best.unwrap();
        assert!(
            (best.x[0] - TRUE_CP).abs() < 1e-3,
            "{:?} {:?}",
            best.x,
            r.stop
        );
    }
}

#[test]
fn budget_limits_the_distinct_evaluations() {
    let s = space();
    let target = twin_target();
    let base = small();
    let eval = evaluate_with(&s, &base, &target);
    for method in [
        Method::NelderMead(NelderMeadOptions::default()),
        Method::CmaEs(CmaEsOptions::default()),
    ] {
        let r = search(
            &s,
            &SearchOptions {
                method,
                max_evaluations: 11,
            },
            &eval,
            &[],
            &quiet(),
        )
        .unwrap();
        assert_eq!(r.records.len(), 11);
        assert_eq!(r.stop, StopReason::Budget);
        let mut xs: Vec<Vec<u64>> = r
            .records
            .iter()
            .map(|r| r.x.iter().map(|v| v.to_bits()).collect())
            .collect();
        xs.sort();
        xs.dedup();
        assert_eq!(xs.len(), 11, "distinct designs");
    }
    let bad = check_options(
        &s,
        &SearchOptions {
            method: Method::Grid(GridOptions {
                points: vec![20, 20],
            }),
            max_evaluations: 150,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        bad.contains("design.grid_points") && bad.contains("400"),
        "{bad}"
    );
}

#[test]
fn one_variable_nelder_mead_converges() {
    let s = DesignSpace::new(vec![Bounds {
        variable: DesignVariable::DistalSweep,
        lower: 0.0,
        upper: 40.0,
    }])
    .unwrap();
    let mut base = small();
    base.wing.planform = Planform::Armwing {
        proximal_chord: TRUE_CP,
        distal_sweep: 0.0,
    };
    let target = wake_of(&s.apply(&base, &[TRUE_SWEEP]).unwrap());
    let eval = evaluate_with(&s, &base, &target);
    let r = search(
        &s,
        &SearchOptions {
            method: Method::NelderMead(NelderMeadOptions::default()),
            max_evaluations: 100,
        },
        &eval,
        &[],
        &quiet(),
    )
    .unwrap();
    assert_eq!(r.stop, StopReason::Converged);
    assert!((r.best.unwrap().x[0] - TRUE_SWEEP).abs() < 0.05);
}

#[test]
fn bat_reference_numbers_and_strouhal_scaling() {
    let bat = BatReference::default();
    println!(
        "bat: S = {:.6} m², f = {:.4} Hz, θ = {:.3} deg, A = {:.4} m, St = {:.4}",
        bat.wing_area(),
        bat.frequency(),
        bat.stroke_amplitude_deg(),
        bat.tip_excursion(),
        bat.strouhal()
    );
    // Bullen & McKenzie (2002) at m = 0.035 kg, V = 5 m/s, S = 0.38²/6 m² (pins of today's
    // values; the formulas are in the type docs).
    assert!((bat.wing_area() - 0.024_066_7).abs() < 1e-6);
    assert!(
        (bat.frequency() - 8.0098).abs() < 1e-3,
        "{}",
        bat.frequency()
    );
    assert!((0.2..0.4).contains(&bat.strouhal()), "cruising band");

    let robot = case(20, 40, 3, WakeMode::Prescribed);
    let s = bat.scaled(&robot).unwrap();
    println!(
        "bat reference at the robot condition: F = {:.3}, B = {:.3} deg, E = {:.3} deg, A = {:.4} m, span ratio {:.4}, phase lock {:.2} deg",
        s.feather_deg,
        s.flap_amplitude_deg,
        s.fold_deg,
        s.tip_excursion_m,
        s.upstroke_span_ratio,
        s.phase_lock_deg
    );
    // St matched: A = St U / f.
    assert!((s.tip_excursion_m - s.strouhal * 1.0 / 2.0).abs() < 1e-9);
    assert!((s.upstroke_span_ratio - 0.6).abs() < 1e-9);
    assert!((s.phase_lock_deg - presets::HUMERUS_PHASE_DEG).abs() < 1e-3);

    // The wake: strong downstroke circulation, weak upstroke, folded (narrower) upstroke rows.
    let r = simulate(&s.params, &mut |_| {}).unwrap();
    let spc = 40;
    let last = r.last_cycle(spc);
    // Outboard (3/4 semi-span) and root elements of the left wing.
    let l = 0.17;
    let outboard = (0..r.elements.n)
        .min_by(|&a, &b| {
            (r.elements.s[a] - 0.75 * l)
                .abs()
                .total_cmp(&(r.elements.s[b] - 0.75 * l).abs())
        })
        .unwrap();
    let root = r.elements.n / 2;
    // The cycle's peak outboard circulation (the tip vortex) is shed in the downstroke, and
    // the hand wing carries negative circulation late in the upstroke (Hubel et al.'s
    // negative-lift distal vortex system). The circulation lags the kinematics by ≈ 45–60° of
    // phase at this reduced frequency (k = π f c̄ / U ≈ 0.94), so the early upstroke still
    // carries the downstroke's circulation; half-stroke averages are therefore not compared.
    let peak = last
        .iter()
        .max_by(|a, b| a.gamma[outboard].total_cmp(&b.gamma[outboard]))
        .unwrap();
    println!(
        "peak outboard Γ {:.4} m²/s at humerus rate {:.2} rad/s",
        peak.gamma[outboard], peak.left.humerus_rate
    );
    assert!(peak.left.humerus_rate < 0.0, "peak in the downstroke");
    let distal_negative = last.iter().any(|rec| {
        rec.left.humerus_rate > 0.0 && rec.gamma[outboard] < -0.2 * peak.gamma[outboard]
    });
    assert!(
        distal_negative,
        "negative-lift distal vortex system in the upstroke"
    );
    // Mid-downstroke (fastest humerus descent): Γ peaks outboard, so the trailed vorticity
    // inboard is a counter-rotating root vortex, weaker than the tip vortex (Γ_root > 0).
    let mid = last
        .iter()
        .min_by(|a, b| a.left.humerus_rate.total_cmp(&b.left.humerus_rate))
        .unwrap();
    let (g_root, g_out) = (mid.gamma[root], mid.gamma[outboard]);
    println!("mid-downstroke: Γ root {g_root:.4}, outboard {g_out:.4} m²/s");
    assert!(g_root > 0.0 && g_root < 0.5 * g_out);
    let w = WakeStructure::from_wake(&r.final_wake, &r.final_wing.body_position, spc);
    let width = |row: usize| {
        let pts = &w.points[row * w.columns..(row + 1) * w.columns];
        let (lo, hi) = pts
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.y), b.max(p.y)));
        hi - lo
    };
    let widths: Vec<f64> = (0..w.rows).map(width).collect();
    let (wmin, wmax) = widths
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    println!("wake row width: {wmin:.4} .. {wmax:.4} m");
    assert!(wmin < 0.75 * wmax, "folded upstroke rows are narrower");
}

/// Timing of one design evaluation at the size (3 cycles, 40 elements, 100 steps per
/// cycle): `cargo test --release -p wakegait-core --test design -- --ignored --nocapture`.
#[test]
#[ignore]
fn evaluation_time() {
    let s = space();
    let target_p = s
        .apply(
            &case(40, 100, 3, WakeMode::Prescribed),
            &[TRUE_CP, TRUE_SWEEP],
        )
        .unwrap();
    let target = wake_of(&target_p);
    for mode in [WakeMode::Prescribed, WakeMode::Free] {
        let base = case(40, 100, 3, mode);
        let eval = evaluate_with(&s, &base, &target);
        let reps = if mode == WakeMode::Free { 1 } else { 5 };
        let mut best = f64::MAX;
        for _ in 0..reps {
            let t = std::time::Instant::now();
            let e = eval(&[0.16, 25.0]);
            best = best.min(t.elapsed().as_secs_f64());
            assert_eq!(e.status(), "ok");
        }
        println!("{mode:?}: one design evaluation {:.1} ms", best * 1e3);
    }
}

#[test]
#[ignore]
fn print_bat_reference_shape_functions() {
    let s = BatReference::default()
        .scaled(&case(40, 100, 3, WakeMode::Free))
        .unwrap();
    let Morphing::ThreeAxes(f) = &s.params.gait.left else {
        panic!()
    };
    for (name, q) in [
        ("humerus", &f.humerus),
        ("radius", &f.radius),
        ("sweep", &f.sweep),
        ("pitch", &f.pitch),
    ] {
        let d = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{:.6}", x.to_degrees()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "[gait.shape.{name}]\nmean = {:.6}\ncos = [{}]\nsin = [{}]",
            q.mean.to_degrees(),
            d(&q.cos),
            d(&q.sin)
        );
    }
    println!("{s:#?}");
}
