//! Closed-form checks of the UVLM (DESIGN.md §5b).
//!
//! Steady rectangular wings at α = 5° (body pitch), prescribed wake, U = 1 m/s, c = 0.15 m,
//! run for 6.7 chords of travel (the starting vortex is then ≥ 6.7 c behind the wing).
//! Reference: Helmbold's lifting-surface slope C_Lα = 2π AR/(2 + √(AR² + 4)), which the
//! vortex lattice is known to reproduce within a few per cent for rectangular wings (Katz &
//! Plotkin §12.3). Tolerance 4 %: the residual starting-vortex downwash (≈ 1–2 % at 6.7 c)
//! plus Helmbold's own approximation and the bound core (measured: −0.35 % at AR 2.27 with the
//! default Vatistas core of 0.12 c̄/m capped per edge at half its strip's width, uvlm.rs
//! "Bound cores"; +3.0 % uncapped, where the 4.5 mm core is wider than the 2 mm cosine tip
//! panels at 20 elements; +0.5 % with the singular kernel). At AR 8 the same run
//! gives −6.9 %: after 6.7 chords the wake is only 0.8 spans long, not yet steady, so the test
//! keeps AR 2.27 (2.9 spans of wake); a longer run at higher AR is left to do. And the convergence in chordwise panels: successive
//! differences of C_L for m = 1, 2, 4, 8 shrink (measured: 0.46 %, 0.30 %, 0.24 % of C_L at
//! AR 20 with the default core, which shrinks with m; 0.78 %, 0.49 %, 0.39 % with the singular
//! kernel: slower than first order in 1/m at this spanwise resolution).

use wakegait_core::aero::{AeroModel, AeroParams};
use wakegait_core::geometry::{Mount, Planform, WingParams};
use wakegait_core::kinematics::{BodyParams, FourierSeries, GaitParams, Morphing};
use wakegait_core::simulation::{CaseParams, SolverParams, simulate};
use wakegait_core::uvlm::UvlmParams;
use wakegait_core::wake::{WakeMode, WakeParams};

fn steady_case(span: f64, m: usize, elements: usize) -> CaseParams {
    CaseParams {
        wing: WingParams {
            span,
            mean_chord: 0.15,
            proximal_span: 0.25 * span,
            planform: Planform::Rectangular,
            mount: Mount::CENTRE_LINE,
            pitch_axis: Default::default(),
        },
        gait: GaitParams::symmetric(
            2.0,
            0.0,
            Morphing::Rigid {
                flap: FourierSeries::constant(0.0),
                pitch: FourierSeries::constant(0.0),
            },
        ),
        body: BodyParams {
            speed: 1.0,
            pitch: 5f64.to_radians(),
            heave_amplitude: 0.0,
        },
        aero: AeroParams {
            model: AeroModel::Uvlm(UvlmParams {
                chordwise_panels: m,
                ..UvlmParams::default()
            }),
            added_mass: false,
            ..AeroParams::default()
        },
        solver: SolverParams {
            elements,
            time_step: 1.0 / 80.0,
            steps: 80,
        },
        wake: WakeParams {
            mode: WakeMode::Prescribed,
            ..WakeParams::default()
        },
        snapshot_steps: vec![],
    }
}

fn lift_coefficient(case: &CaseParams) -> f64 {
    let r = simulate(case, &mut |_| {}).unwrap();
    let f = r.records.last().unwrap().force;
    f.z / (0.5 * 1.225 * r.reference_area())
}

#[test]
fn steady_rectangular_wing_follows_helmbold() {
    let (span, elements) = (0.34, 20);
    let ar = span / 0.15;
    let slope = 2.0 * std::f64::consts::PI * ar / (2.0 + (ar * ar + 4.0).sqrt());
    let cl = lift_coefficient(&steady_case(span, 4, elements));
    let expected = slope * 5f64.to_radians();
    println!("AR {ar:.2}: C_L {cl:.5}, Helmbold {expected:.5}");
    assert!(
        (cl / expected - 1.0).abs() < 0.04,
        "AR {ar}: {cl} vs {expected}"
    );
}

#[test]
fn lift_converges_with_chordwise_panels() {
    let cls: Vec<f64> = [1, 2, 4, 8]
        .iter()
        .map(|&m| lift_coefficient(&steady_case(3.0, m, 8)))
        .collect();
    let d: Vec<f64> = cls.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    println!("C_L {cls:?}, differences {d:?}");
    assert!(d[1] < d[0] && d[2] < d[1], "{d:?}");
    assert!(d[2] < 0.005 * cls[3]);
}

/// A flapping wing as the rigid preset and as the same motion written as a morphing gait
/// (radius = humerus, no sweep, constant feathering): the morphing gait's lattice splits the
/// wrist-straddling element into two panels with a zero-width gap between coincident wrist
/// columns (uvlm.rs, "Morphing wings"), whose free side legs must cancel. Measured: equal to
/// round-off for the first 6 steps, then within 3e-7 of the peak force (a difference not yet
/// traced; not the treecode, not core growth); tolerance 1e-5 of the peak, far below the
/// ~1 % a wrong wrist treatment makes.
#[test]
fn split_wrist_with_coincident_columns_is_the_rigid_lattice() {
    use wakegait_core::kinematics::ShapeFunctions;
    let flap = FourierSeries::sine(25f64.to_radians());
    let feather = FourierSeries::constant(4f64.to_radians());
    // 8 uniform elements: an edge lies on each wrist (r = l/2), so the split adds only the
    // zero-width gap and no panel.
    let mut rigid = steady_case(0.34, 2, 8);
    rigid.aero.spanwise_spacing = wakegait_core::geometry::Spacing::Uniform;
    // Without core growth: a grown core depends on each filament's own |Γ|, so the two
    // coincident side legs (G_l and −G_r) are cored differently from their merged leg.
    rigid.wake.core_growth = None;
    // Direct sums: the treecode's clusters (and so its 1e-7 error) change with the extra
    // columns.
    rigid.wake.summation = wakegait_core::treecode::Summation::Direct;
    rigid.solver.steps = 30;
    rigid.solver.time_step = 1.0 / 60.0;
    rigid.gait = GaitParams::symmetric(
        2.0,
        0.0,
        Morphing::Rigid {
            flap: flap.clone(),
            pitch: feather.clone(),
        },
    );
    let mut morph = rigid.clone();
    morph.gait = GaitParams::symmetric(
        2.0,
        0.0,
        Morphing::ThreeAxes(ShapeFunctions {
            humerus: flap.clone(),
            radius: flap,
            sweep: FourierSeries::constant(0.0),
            pitch: feather,
        }),
    );
    let a = simulate(&rigid, &mut |_| {}).unwrap();
    let b = simulate(&morph, &mut |_| {}).unwrap();
    assert!(
        b.final_wake.columns > a.final_wake.columns,
        "the wrists were split"
    );
    let peak = a.records.iter().fold(0.0_f64, |m, r| m.max(r.force.norm()));
    assert!(peak > 1e-3);
    let gmax = a
        .records
        .iter()
        .flat_map(|r| r.gamma.iter())
        .fold(0.0_f64, |m, g| m.max(g.abs()));
    for (x, y) in a.records.iter().zip(&b.records) {
        assert!((x.force - y.force).norm() <= 1e-5 * peak, "step {}", x.step);
        for (g, h) in x.gamma.iter().zip(&y.gamma) {
            assert!((g - h).abs() <= 1e-5 * gmax, "step {}", x.step);
        }
    }
}

/// A rigid wing flapping 25° at 2 Hz, U = 1 m/s, 12 elements × 2 panels, 48 steps per cycle,
/// `steps` steps, with the wake `mode` (the wake-step tests below).
fn flapping_case(mode: WakeMode, steps: usize) -> CaseParams {
    let mut case = steady_case(0.34, 2, 12);
    case.gait = GaitParams::symmetric(
        2.0,
        0.0,
        Morphing::Rigid {
            flap: FourierSeries::sine(25f64.to_radians()),
            pitch: FourierSeries::constant(0.0),
        },
    );
    case.wake.mode = mode;
    case.solver.time_step = 1.0 / 96.0;
    case.solver.steps = steps;
    case
}

/// The force of every step from step 48 (the second cycle of `flapping_case`) with the wake
/// rows thinned to every `k`-th (`wake.shed_interval`).
fn forces_from_step_48(case: &CaseParams, k: usize) -> Vec<wakegait_core::kinematics::V3> {
    let mut c = case.clone();
    c.wake.shed_interval = k;
    simulate(&c, &mut |_| {}).unwrap().records[48..]
        .iter()
        .map(|x| x.force)
        .collect()
}

/// The free wake's time step (module `uvlm::wake_motion`, "Wake time step"): the wake moves
/// every k aero steps over Δt_w = kΔt (RK4, far wake extrapolated), its rows older than k
/// steps thinned to every k-th. A flapping wing (25° flap, 2 Hz, U = 1 m/s, 12 elements × 2
/// panels, 48 steps per cycle, 1.5 cycles): the mean force of the last half cycle at k = 2
/// and 4 against k = 1. Measured: |ΔF| = 9.87·10⁻⁵ N (k = 2) and 9.32·10⁻⁵ N (k = 4), 0.32 %
/// and 0.31 % of the mean force (0.0304 N); k = 3, 6, 8 gave 1.04·10⁻⁴, 3.6·10⁻⁵, 4.3·10⁻⁵ N,
/// so no first-order trend in k is left above this level. When the second-newest row was
/// merged at once (rounds 6–7) the differences were 4.87·10⁻⁴ and 1.73·10⁻³ N (1.6 % and 5.7 %),
/// first order in k − 1: the thinning of the ring at the trailing edge dominated ("Why k rows
/// deep"). Asserted: ≤ 0.5 % of the mean force at k = 2 and 4 (the old rule fails by 3× and
/// 11×).
#[test]
fn free_wake_step_keeps_the_mean_force() {
    let case = flapping_case(WakeMode::Free, 72);
    let mean = |k: usize| {
        let f = forces_from_step_48(&case, k);
        f.iter().sum::<wakegait_core::kinematics::V3>() / f.len() as f64
    };
    let f1 = mean(1);
    for k in [2, 4] {
        let d = (mean(k) - f1).norm();
        assert!(d > 0.0, "k = {k} gave k = 1's force bit for bit");
        assert!(
            d <= 5e-3 * f1.norm(),
            "k = {k}: {d:e} N of {:e} N",
            f1.norm()
        );
    }
}

/// The thinned wake does not ripple the loads (module `uvlm::wake_motion`, "Why k rows
/// deep"): a flapping wing (25° flap, 2 Hz, U = 1 m/s, 12 elements × 2 panels, 48 steps per
/// cycle, prescribed wake, so only the thinning differs), its force over the second cycle at
/// k = 2 against k = 1. The ripple is the median of the step-to-step second difference
/// |F_(s+1) − 2F_s + F_(s−1)|, which is O(Δt²) for a smooth load. Merging the second-newest
/// row as soon as a newer one existed (rounds 6–7) made the ring next to the trailing edge
/// alternate between one and two steps long: measured here, ripple 1.94e-2 N at k = 2 against
/// 5.16e-4 N at k = 1 (38×); merged k rows deep, 8.66e-4 N (1.7×, the merged rings further
/// back still change length), the series within 0.86 % of k = 1's peak force (65 mN).
/// Asserted: ripple ≤ 3× k = 1's (the old rule fails by 13×), series within 3 % of the peak.
#[test]
fn thinned_wake_does_not_ripple_the_loads() {
    let case = flapping_case(WakeMode::Prescribed, 96);
    let run = |k: usize| forces_from_step_48(&case, k);
    let ripple = |f: &[wakegait_core::kinematics::V3]| {
        let mut d: Vec<f64> = f
            .windows(3)
            .map(|w| (w[2] - 2.0 * w[1] + w[0]).norm())
            .collect();
        d.sort_by(f64::total_cmp);
        d[d.len() / 2]
    };
    let (f1, f2) = (run(1), run(2));
    let (r1, r2) = (ripple(&f1), ripple(&f2));
    eprintln!("ripple k=1 {r1:e} k=2 {r2:e} ratio {}", r2 / r1);
    assert!(r2 <= 3.0 * r1, "ripple k=2 {r2:e} against k=1 {r1:e}");
    let peak = f1.iter().fold(0.0_f64, |m, f| m.max(f.norm()));
    let worst = f1
        .iter()
        .zip(&f2)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).norm()));
    eprintln!("worst {worst:e} peak {peak:e} ratio {}", worst / peak);
    assert!(
        worst <= 0.03 * peak,
        "k=2 differs by {worst:e} N, peak {peak:e} N"
    );
}

/// The half-lattice solve of a mirror-symmetric case (uvlm.rs "Symmetric cases") against the
/// full lattice (`wake.symmetry = Off`, every wake point and every ring), on a flapping,
/// feathering wing (rigid, 25° flap, 4° pitch, 12 cosine elements × 3 panels, 40 steps, 2 Hz)
/// with a prescribed wake and with the free wake (20 steps, before the free wake amplifies
/// round-off), f64 direct sums. Bound: 1e-12 of the peak force and of the largest Γ (round-off
/// of the folded columns and the smaller LU; measured 2.3e-15 and 1.3e-15 prescribed,
/// 1.9e-15 and 1.3e-15 free).
#[test]
fn symmetric_half_solve_is_the_full_lattice() {
    let mut base = steady_case(0.34, 3, 12);
    // f64 direct sums: the f32 sums' round-off (1e-7) would hide the solve's.
    base.wake.precision = wakegait_core::wake::Precision::F64;
    base.wake.summation = wakegait_core::treecode::Summation::Direct;
    base.solver.steps = 40;
    base.solver.time_step = 1.0 / 80.0;
    base.gait = GaitParams::symmetric(
        2.0,
        0.0,
        Morphing::Rigid {
            flap: FourierSeries::sine(25f64.to_radians()),
            pitch: FourierSeries::constant(4f64.to_radians()),
        },
    );
    for (mode, steps) in [(WakeMode::Prescribed, 40), (WakeMode::Free, 20)] {
        let mut half = base.clone();
        half.wake.mode = mode;
        half.solver.steps = steps;
        assert!(half.uses_mirror_symmetry());
        let mut full = half.clone();
        full.wake.symmetry = wakegait_core::wake::Symmetry::Off;
        let a = simulate(&half, &mut |_| {}).unwrap();
        let b = simulate(&full, &mut |_| {}).unwrap();
        let peak = b.records.iter().fold(0.0_f64, |m, r| m.max(r.force.norm()));
        let gmax = b
            .records
            .iter()
            .flat_map(|r| r.gamma.iter())
            .fold(0.0_f64, |m, g| m.max(g.abs()));
        assert!(peak > 1e-3 && gmax > 0.0);
        let (mut df, mut dg) = (0.0_f64, 0.0_f64);
        for (x, y) in a.records.iter().zip(&b.records) {
            df = df.max((x.force - y.force).norm() / peak);
            for (g, h) in x.gamma.iter().zip(&y.gamma) {
                dg = dg.max((g - h).abs() / gmax);
            }
        }
        println!("{mode:?}: max |dF| {df:.2e} of the peak, max |dG| {dg:.2e} of the largest");
        assert!(df <= 1e-12 && dg <= 1e-12, "{mode:?}: {df}, {dg}");
    }
}

/// `uvlm::element_wake` (the UVLM's wake on the lifting line's layout, for W) merges the up to
/// k − 1 young rows the wake has not merged yet, as the wake itself merges older ones
/// (`uvlm::wake_motion`, "Why k rows deep"): on a rigid wing (one panel column per element)
/// after 24 steps at k = 2 (rows shed at …, 20, 22, 23, 24), every row it keeps was shed at a multiple of 2, and the ring
/// behind the last young odd row carries the length-weighted circulation of the two rings
/// that row separated (to round-off).
#[test]
fn element_wake_merges_the_young_rows() {
    let mut case = flapping_case(WakeMode::Prescribed, 24);
    case.wake.shed_interval = 2;
    let r = simulate(&case, &mut |_| {}).unwrap();
    let raw = &r.final_wake;
    let out = wakegait_core::uvlm::element_wake(&case, raw).unwrap();
    assert!(
        out.shed_step.iter().all(|s| s % 2 == 0),
        "{:?}",
        out.shed_step
    );
    // The young odd row: among the raw wake's rows shed at an odd step, the newest but one
    // row excluded (the newest is dropped, not merged).
    let rows = raw.shed_step.len();
    let r_odd = (1..rows - 1)
        .rev()
        .find(|&k| raw.shed_step[k] % 2 == 1)
        .expect("an unmerged odd row");
    assert!(rows - 1 - r_odd < 2, "the odd row is one of the k newest");
    let (c, n) = (raw.columns, raw.columns - 1);
    let length = |k: usize, i: usize| {
        0.5 * (raw.stream_length0[k * c + i] + raw.stream_length0[k * c + i + 1])
    };
    let r_next = raw.shed_step[r_odd + 1];
    let k_out = out.shed_step.iter().position(|&s| s == r_next).unwrap();
    let gmax = raw.row_gamma.iter().fold(0.0_f64, |m, g| m.max(g.abs()));
    for i in 0..n {
        let (la, lb) = (length(r_odd, i), length(r_odd + 1, i));
        let (ga, gb) = (
            raw.row_gamma[r_odd * n + i],
            raw.row_gamma[(r_odd + 1) * n + i],
        );
        let want = (ga * la + gb * lb) / (la + lb);
        let got = out.row_circulation(k_out)[i];
        assert!(
            (got - want).abs() <= 1e-12 * gmax,
            "ring {i}: {got} vs {want}"
        );
    }
}
