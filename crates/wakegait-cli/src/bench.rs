//! `wakegait bench`: wall-clock timings of the hot paths, printed as a Markdown table. Numbers
//! on a shared 2-core machine are indicative; each entry is the best of several repetitions.
//!
//! Header: the CPU's name and the SIMD path in use (`WAKEGAIT_SIMD`). Rows: Biot–Savart kernel
//! throughput per supported SIMD path (1 thread, f64 and f32), then on the path in use (1 thread and all threads, Lamb–Oseen, f64 and f32), treecode
//! against direct summation on a flapping-wake sheet at growing size (time, speed-up, error),
//! `Summation::Auto`'s break-even on the path in use against its table (also alone:
//! `wakegait bench --auto-thresholds`),
//! one gait cycle of the ULLT without wake at 20/40/80/160 elements, the free-wake rigid flapping case
//! (`examples/rigid-flapping.toml`), the free-wake paper case (all points; mirror symmetry; a
//! row every 2 steps; frozen old wake) and one design-sized evaluation with a prescribed wake.

use wakegait_core::biot_savart::{
    CoreModel, Points, Precision, Segments, SumMethod, SumOptions, induced_velocity_direct_on,
    induced_velocity_with,
};
use wakegait_core::fixtures::wake_sheet_case;
use wakegait_core::fixtures::{best_of, kernel_throughput_case};
use wakegait_core::simd;
use wakegait_core::simulation::simulate;
use wakegait_core::treecode::{AutoThresholds, Summation, TreecodeParams};
use wakegait_io::config;

use crate::Failure;

/// The summation entry point with `summation` and `precision` (what every caller uses).
fn sum(
    segs: &Segments,
    pts: &Points,
    core: CoreModel,
    summation: Summation,
    precision: Precision,
    out: &mut [[f64; 3]],
) {
    let opts = SumOptions {
        core,
        summation,
        precision,
    };
    induced_velocity_with(segs, pts, &opts, out);
}

fn case_from(text: &str) -> Result<config::Case, Failure> {
    Ok(config::parse_cases(text)?.remove(0))
}

fn row(name: &str, size: &str, value: String) {
    println!("| {name} | {size} | {value} |");
}

const RIGID_FLAPPING: &str = include_str!("../../../examples/rigid-flapping.toml");

fn paper_case(elements: usize, steps: usize, cycles: usize, wake: &str) -> String {
    paper_case_with(elements, steps, cycles, wake, "")
}

/// The paper case with extra `[wake]` lines.
fn paper_case_with(
    elements: usize,
    steps: usize,
    cycles: usize,
    wake: &str,
    extra: &str,
) -> String {
    format!(
        "name = \"b\"\n[wing]\nplanform = \"armwing\"\nproximal_chord = 0.17\ndistal_sweep_deg = 20.0\n[gait]\nmorphing = \"three-axes\"\n[solver]\nelements = {elements}\nsteps_per_cycle = {steps}\ncycles = {cycles}\n[wake]\nmode = \"{wake}\"\n{extra}[output]\nvtk = false\nfigures = false\n"
    )
}

fn time_case(text: &str, reps: usize) -> Result<f64, Failure> {
    let case = case_from(text)?;
    let mut err = None;
    let t = best_of(reps, || {
        if let Err(e) = simulate(&case.params, &mut |_| {}) {
            err = Some(e);
        }
    });
    match err {
        Some(e) => Err(Failure::simulation("bench case")(e)),
        None => Ok(t),
    }
}

/// The break-even of `Summation::Auto` on the SIMD path in use: on a wake sheet moving itself
/// (`wake_sheet_case(41, rows)`, targets = the segments' start points, Lamb–Oseen r_c = 1 cm,
/// all threads), the time of the f64 and f32 direct sums and of the default treecode at
/// growing size, and the interaction counts where the tree becomes faster (log-log
/// interpolation between the two sizes that bracket it), next to the table `Auto` uses
/// (`AutoThresholds::for_path`). The tree runs on the process's path: force another with
/// `WAKEGAIT_SIMD`.
fn auto_thresholds(quick: bool) {
    let path = simd::simd_path();
    let core = CoreModel::LambOseen { radius: 0.01 };
    let rows_list: &[usize] = if quick {
        &[4, 8, 16, 32, 64, 128]
    } else {
        &[3, 4, 6, 8, 11, 16, 23, 32, 45, 64, 90, 128, 180]
    };
    let reps = if quick { 3 } else { 7 };
    // (interactions, direct f64 / tree, direct f32 / tree)
    let mut ratios = Vec::new();
    for &rows in rows_list {
        let segs = wake_sheet_case(41, rows);
        let mut targets = Points::default();
        for s in 0..segs.len() {
            targets.push([segs.ax[s], segs.ay[s], segs.az[s]]);
        }
        let mut out = vec![[0.0; 3]; targets.len()];
        let mut time = |summation, precision| {
            best_of(reps, || {
                sum(&segs, &targets, core, summation, precision, &mut out)
            })
        };
        let d64 = time(Summation::Direct, Precision::F64);
        let d32 = time(Summation::Direct, Precision::F32);
        let tree = time(
            Summation::Treecode(TreecodeParams::default()),
            Precision::F64,
        );
        let n = (segs.len() * targets.len()) as f64;
        ratios.push((n, d64 / tree, d32 / tree));
        let auto = |precision| {
            let opts = SumOptions {
                core,
                summation: Summation::default(),
                precision,
            };
            match opts.method(segs.len(), targets.len()) {
                SumMethod::Treecode(_) => "tree",
                SumMethod::DirectF64 | SumMethod::DirectF32 => "direct",
            }
        };
        row(
            &format!("Summation::Auto break-even, wake sheet, path {path}"),
            &format!("{} × {} = {n:.2e} interactions", segs.len(), targets.len()),
            format!(
                "direct f64 {:.3} ms, direct f32 {:.3} ms, tree {:.3} ms; direct/tree f64 {:.2}, f32 {:.2}; Auto picks {} (f64), {} (f32)",
                d64 * 1e3,
                d32 * 1e3,
                tree * 1e3,
                d64 / tree,
                d32 / tree,
                auto(Precision::F64),
                auto(Precision::F32)
            ),
        );
    }
    let table = AutoThresholds::for_path(path);
    for (label, pick, used) in [
        ("f64", 1usize, table.f64_direct),
        ("f32", 2, table.f32_direct),
    ] {
        let ratio = |r: &(f64, f64, f64)| if pick == 1 { r.1 } else { r.2 };
        let measured = ratios
            .windows(2)
            .find(|w| ratio(&w[0]) < 1.0 && ratio(&w[1]) >= 1.0)
            .map(|w| {
                let (l0, l1) = (w[0].0.ln(), w[1].0.ln());
                let (r0, r1) = (ratio(&w[0]).ln(), ratio(&w[1]).ln());
                format!("{:.2e}", (l0 + (l1 - l0) * (-r0) / (r1 - r0)).exp())
            })
            .unwrap_or_else(|| "outside the sizes measured".to_string());
        row(
            &format!("Summation::Auto break-even, tree vs direct {label}, path {path}"),
            "wake sheet, first size where direct/tree ≥ 1",
            format!(
                "measured {measured} interactions; table (AutoThresholds::for_path) {used:.0e}"
            ),
        );
    }
}

pub fn bench(quick: bool, auto_only: bool) -> Result<(), Failure> {
    let reps = if quick { 2 } else { 5 };
    let threads = rayon::current_num_threads();
    if auto_only {
        println!(
            "CPU: {}; SIMD path in use: {}; {threads} threads",
            simd::cpu_name(),
            simd::simd_path()
        );
        println!();
        println!("| benchmark | size | result |");
        println!("|---|---|---|");
        auto_thresholds(quick);
        return Ok(());
    }

    // Kernel throughput.
    let (nt, ns) = if quick { (1024, 8192) } else { (4096, 16384) };
    let (segs, pts) = kernel_throughput_case(nt, ns, 7);
    let core = CoreModel::LambOseen { radius: 0.01 };
    let mut out = vec![[0.0; 3]; pts.len()];
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(Failure::step("thread pool"))?;
    println!(
        "CPU: {}; SIMD path in use: {} (supported: {}; WAKEGAIT_SIMD forces one)",
        simd::cpu_name(),
        simd::simd_path(),
        simd::supported_paths()
            .iter()
            .map(|p| p.name())
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!();
    println!("| benchmark | size | result |");
    println!("|---|---|---|");
    // One row per supported path and precision, 1 thread (the rows below use the path in use).
    for path in simd::supported_paths() {
        for (label, precision) in [("f64", Precision::F64), ("f32", Precision::F32)] {
            let mut err = None;
            let t = best_of(reps, || {
                if let Err(e) =
                    induced_velocity_direct_on(path, precision, &segs, &pts, core, false, &mut out)
                {
                    err = Some(e);
                }
            });
            if let Some(e) = err {
                return Err(Failure::Input(e.to_string()));
            }
            row(
                &format!("Biot–Savart kernel, Lamb–Oseen, {label}, 1 thread, path {path}"),
                &format!("{nt} × {ns}"),
                format!("{:.3e} interactions/s", (nt * ns) as f64 / t),
            );
        }
    }
    let mut direct = |precision| sum(&segs, &pts, core, Summation::Direct, precision, &mut out);
    let t1 = one.install(|| best_of(reps, || direct(Precision::F64)));
    let tn = best_of(reps, || direct(Precision::F64));
    let t1_f32 = one.install(|| best_of(reps, || direct(Precision::F32)));
    let tn_f32 = best_of(reps, || direct(Precision::F32));
    let inter = (nt * ns) as f64;
    row(
        "Biot–Savart kernel, Lamb–Oseen, f64, 1 thread",
        &format!("{nt} × {ns}"),
        format!("{:.3e} interactions/s", inter / t1),
    );
    row(
        &format!("Biot–Savart kernel, Lamb–Oseen, f64, {threads} threads"),
        &format!("{nt} × {ns}"),
        format!("{:.3e} interactions/s", inter / tn),
    );
    row(
        "Biot–Savart kernel, Lamb–Oseen, f32, 1 thread",
        &format!("{nt} × {ns}"),
        format!("{:.3e} interactions/s", inter / t1_f32),
    );
    row(
        &format!("Biot–Savart kernel, Lamb–Oseen, f32, {threads} threads"),
        &format!("{nt} × {ns}"),
        format!("{:.3e} interactions/s", inter / tn_f32),
    );

    // Treecode vs direct on a wake sheet, targets = the sheet's own nodes.
    let sizes: &[usize] = if quick {
        &[50, 100]
    } else {
        &[50, 100, 200, 400, 800]
    };
    for &rows in sizes {
        let segs = wake_sheet_case(41, rows);
        let mut targets = Points::default();
        for s in 0..segs.len() {
            targets.push([segs.ax[s], segs.ay[s], segs.az[s]]);
        }
        let mut direct = vec![[0.0; 3]; targets.len()];
        let mut tree = vec![[0.0; 3]; targets.len()];
        let td = best_of(if rows >= 400 { 1 } else { reps }, || {
            let s = Summation::Direct;
            sum(&segs, &targets, core, s, Precision::F64, &mut direct)
        });
        let s = Summation::Treecode(TreecodeParams::default());
        let tt = best_of(reps, || {
            sum(&segs, &targets, core, s, Precision::F64, &mut tree)
        });
        let umax = direct
            .iter()
            .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
            .fold(0.0, f64::max);
        let err = direct
            .iter()
            .zip(&tree)
            .map(|(a, b)| {
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
            })
            .fold(0.0, f64::max);
        row(
            "treecode (tol 1e-4) vs direct, wake sheet",
            &format!("{} segments × {} targets", segs.len(), targets.len()),
            format!(
                "direct {:.1} ms, tree {:.1} ms, speed-up {:.1}×, max error {:.1e} of max |u|",
                td * 1e3,
                tt * 1e3,
                td / tt,
                err / umax
            ),
        );
    }

    auto_thresholds(quick);

    // One gait cycle without wake.
    // Rosenbrock-W (crate::integrator): one step per output step, O(n²) per stage.
    for elements in [20, 40, 80, 160] {
        let t = time_case(&paper_case(elements, 100, 1, "off"), reps)?;
        row(
            "one gait cycle, no wake (ULLT + Wagner, Rosenbrock-W ROS34PW2)",
            &format!("{elements} elements, 100 steps"),
            format!("{:.2} ms", t * 1e3),
        );
    }
    for (label, text) in [
        ("f32 sums, as in the file", RIGID_FLAPPING.to_string()),
        (
            "f64 sums",
            RIGID_FLAPPING.replace("precision = \"f32\"", "precision = \"f64\""),
        ),
    ] {
        let t = time_case(&text, reps)?;
        row(
            &format!("free-wake rigid flapping case (examples/rigid-flapping.toml), {label}"),
            "20 elements, 30 steps/cycle, 3 cycles",
            format!("{:.1} ms", t * 1e3),
        );
    }
    let t = time_case(&paper_case(40, 100, 3, "prescribed"), reps)?;
    row(
        "design evaluation, prescribed wake (paper case)",
        "40 elements, 100 steps/cycle, 3 cycles",
        format!("{:.1} ms", t * 1e3),
    );
    // One design evaluation on the free wake with the defaults every case file gets (RK4 with
    // the extrapolated far wake, δ = 500, T/50, f32, mirror, every row free, rolled up at
    // T/4), with the lattice instead of the roll-up, with the previous defaults (no roll-up,
    // rows older than a cycle frozen), with every stage summed in full, and with AB2.
    for (label, extra) in [
        ("defaults (RK4, extrapolated far wake, roll-up)", ""),
        (
            "defaults but no roll-up (every row free)",
            "rollup = false\n",
        ),
        (
            "defaults but no roll-up, rows older than a cycle frozen",
            "rollup = false\nmax_age_cycles = 1.0\n",
        ),
        (
            "defaults but every RK4 stage summed in full",
            "far_wake = \"every-stage\"\n",
        ),
        ("defaults but AB2", "integrator = \"adams-bashforth2\"\n"),
    ] {
        let t = time_case(&paper_case_with(40, 100, 3, "free", extra), 1)?;
        row(
            &format!("design evaluation, free wake, {label} (paper case)"),
            "40 elements, 100 steps/cycle, 3 cycles",
            format!("{t:.2} s"),
        );
    }
    // One free-wake cycle from rest, a row every step and every 2 steps (mirror, f32).
    for k in [1, 2] {
        let extra = format!("shed_every_steps = {k}\nprecision = \"f32\"\n");
        let t = time_case(&paper_case_with(40, 100, 1, "free", &extra), 1)?;
        row(
            &format!("one free-wake cycle of the paper case, a row every {k} step(s), f32 sums"),
            "40 elements, 100 steps/cycle, 1 cycle",
            format!("{:.3} s", t),
        );
    }
    let cycles = if quick { 1 } else { 3 };
    for (label, extra) in [
        (
            "every point, a row every step, f64",
            "symmetry = \"off\"\nshed_every_steps = 1\nprecision = \"f64\"\nage_action = \"none\"\n",
        ),
        (
            "mirror symmetry, a row every step, f64",
            "shed_every_steps = 1\nprecision = \"f64\"\nage_action = \"none\"\n",
        ),
        (
            "mirror symmetry, a row every 2 steps, f64",
            "shed_every_steps = 2\nprecision = \"f64\"\nage_action = \"none\"\n",
        ),
        (
            "mirror symmetry, a row every 2 steps, f32 sums",
            "shed_every_steps = 2\nprecision = \"f32\"\nage_action = \"none\"\n",
        ),
        (
            "mirror symmetry, a row every 2 steps, f32 sums, frozen after 1 cycle (default run)",
            "shed_every_steps = 2\nprecision = \"f32\"\nmax_age_cycles = 1.0\n",
        ),
    ] {
        let t = time_case(&paper_case_with(40, 100, cycles, "free", extra), 1)?;
        row(
            &format!("free-wake paper case, {label}"),
            &format!("40 elements, 100 steps/cycle, {cycles} cycles"),
            format!("{:.2} s", t),
        );
    }
    Ok(())
}
