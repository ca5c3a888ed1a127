//! Biot–Savart kernel and treecode benchmarks (plain timing main, no criterion).
//!
//! Run: `cargo bench -p wakegait-core --bench kernels` (optionally `-- quick` for smaller
//! repetitions, `-- kernel` for sections 1–2 only). Every timing is the best of several runs, because the 2-core machine is shared;
//! treat the numbers as ratios. Prints:
//! 1. the measured peak of the vector unit (independent AVX-512 FMAs) per thread;
//! 2. direct-kernel throughput (interactions/s) per core model, 1 thread and all threads;
//! 3. treecode vs direct on a flapping vortex-ring wake at growing N with a fixed target count;
//! 4. the direct/treecode crossover used for `Summation::Auto`.

use wakegait_core::biot_savart::{
    CoreModel, Points, Segments, induced_velocity, induced_velocity_serial, kernel_isa,
};
use wakegait_core::fixtures::wake_sheet_case;
use wakegait_core::fixtures::{best_of, kernel_throughput_case};
use wakegait_core::treecode::{TreecodeParams, induced_velocity_treecode};

fn one_thread<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("thread pool")
        .install(f)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn fma_chains(n: usize) -> f64 {
    use std::arch::x86_64::*;
    let mut a = [_mm512_set1_pd(1.0); 16];
    let b = _mm512_set1_pd(0.999_999);
    let c = _mm512_set1_pd(1e-7);
    for _ in 0..n {
        for x in a.iter_mut() {
            *x = _mm512_fmadd_pd(*x, b, c);
        }
    }
    let mut s = _mm512_setzero_pd();
    for x in a {
        s = _mm512_add_pd(s, x);
    }
    _mm512_reduce_add_pd(s)
}

/// Peak rate of 512-bit FMA instructions on one thread [1/s], or 0 without AVX-512.
fn fma_peak() -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            let n = 2_000_000;
            let mut sink = 0.0;
            // SAFETY: AVX-512F was detected just above.
            let t = best_of(2, || sink += unsafe { fma_chains(std::hint::black_box(n)) });
            std::hint::black_box(sink);
            return (16 * n) as f64 / t;
        }
    }
    0.0
}

fn max_err(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let mut e: f64 = 0.0;
    let mut m: f64 = 0.0;
    for (x, y) in a.iter().zip(b) {
        let d = ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt();
        e = e.max(d);
        m = m.max((y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt());
    }
    e / m
}

/// Wake sheet with about `n` segments (41 span stations, 81 segments per row) and `m`
/// targets fixed in space over the youngest 25 rows (x ∈ [−62.5, 0] mm, the whole span,
/// |z| ≤ 3 cm), so the target density does not change with N.
fn wake_case(n: usize, m: usize) -> (Segments, Points) {
    let rows = (n / 81).max(1);
    let segs = wake_sheet_case(41, rows);
    let (_, raw) = kernel_throughput_case(m, 0, 17);
    let pts = Points {
        x: raw.x.iter().map(|x| -0.0625 * x).collect(),
        y: raw.y.iter().map(|y| 0.34 * (y - 0.5)).collect(),
        z: raw.z.iter().map(|z| 0.06 * (z - 0.5)).collect(),
    };
    (segs, pts)
}

/// Wake sheet with about `n` segments whose targets are its own lattice points (every second
/// segment's start point): the free-wake use case.
fn self_case(n: usize) -> (Segments, Points) {
    let segs = wake_sheet_case(41, (n / 81).max(1));
    let mut pts = Points::default();
    for i in (0..segs.len()).step_by(2) {
        pts.push(segs.a(i));
    }
    (segs, pts)
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let reps = if quick { 2 } else { 5 };
    let threads = rayon::current_num_threads();
    println!(
        "# wakegait-core kernels benchmark (isa = {}, threads = {threads})",
        kernel_isa()
    );

    // 1. Peak of the vector unit.
    let peak = fma_peak();
    println!(
        "\n## vector unit: {:.3e} zmm FMA/s per thread = {:.1} GFLOP/s (8 lanes × 2 flops)",
        peak,
        peak * 16.0 / 1e9
    );

    // 2. Direct kernel throughput.
    let (nt, ns) = (4096, 16384);
    let (segs, pts) = kernel_throughput_case(nt, ns, 1);
    let mut out = vec![[0.0; 3]; nt];
    let n = (nt * ns) as f64;
    println!(
        "\n## direct kernel, {nt} targets × {ns} segments, f64, interactions/s (best of {reps})"
    );
    println!(
        "| core model | 1 thread | {threads} threads | FMA-port slots per 8 interactions (1 thread) |"
    );
    println!("|---|---|---|---|");
    let models = [
        ("Lamb–Oseen r_c = 0.01 m (default)", CoreModel::default()),
        (
            "Lamb–Oseen r_c = 10 m (all in core)",
            CoreModel::LambOseen { radius: 10.0 },
        ),
        (
            "Vatistas r_c = 0.01 m",
            CoreModel::Vatistas { radius: 0.01 },
        ),
        (
            "Scully r_c = 0.01 m (AVX2 body on AVX-512)",
            CoreModel::Scully { radius: 0.01 },
        ),
        ("none (singular)", CoreModel::None),
    ];
    for (name, core) in models {
        // Interleave the peak measurement with the kernel's so both see the same machine load.
        let (mut t1, mut pk) = (f64::INFINITY, 0.0f64);
        for _ in 0..reps {
            pk = pk.max(fma_peak());
            t1 = t1.min(one_thread(|| {
                best_of(1, || induced_velocity_serial(&segs, &pts, core, &mut out))
            }));
        }
        let tn = best_of(reps, || induced_velocity(&segs, &pts, core, &mut out));
        let r1 = n / t1;
        // 512-bit instruction slots the FMA ports offered per 8 interactions at that rate.
        let slots = if pk > 0.0 { pk / r1 * 8.0 } else { f64::NAN };
        println!("| {name} | {r1:.3e} | {:.3e} | {slots:.0} |", n / tn);
    }
    println!(
        "(the kernel issues ≈ 55 such instructions per 8 interactions outside the core, ≈ 75 inside)"
    );

    if std::env::args().any(|a| a == "kernel") {
        return;
    }

    // 3. Treecode vs direct on the wake at growing N.
    let m = 4096;
    println!("\n## treecode vs direct, flapping ring wake, {m} targets, Lamb–Oseen r_c = 0.01 m");
    println!(
        "| N segments | direct [s] | tol | p | θ | tree [s] | speed-up | max err / max|u| | far evals/target | near/target | tree s/(N log2 N) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let sizes: &[usize] = if quick {
        &[1000, 4000, 16000]
    } else {
        &[1000, 4000, 16000, 64000]
    };
    for core in [CoreModel::default(), CoreModel::None] {
        if core == CoreModel::None {
            println!("| (singular kernel) |  |  |  |  |  |  |  |  |  |  |");
        }
        for &nn in sizes {
            let (segs, pts) = wake_case(nn, m);
            let mut direct = vec![[0.0; 3]; m];
            let td = best_of(reps.min(3), || {
                induced_velocity(&segs, &pts, core, &mut direct)
            });
            for tol in [1e-2, 1e-4, 1e-6] {
                let prm = TreecodeParams::with_tolerance(tol);
                let mut tree = vec![[0.0; 3]; m];
                let mut stats = Default::default();
                let tt = best_of(reps.min(3), || {
                    stats = induced_velocity_treecode(&segs, &pts, core, &prm, &mut tree)
                });
                let nl = segs.len() as f64 * (segs.len() as f64).log2();
                println!(
                    "| {} | {td:.4} | {tol:.0e} | {} | {} | {tt:.4} | {:.2} | {:.2e} | {:.0} | {:.0} | {:.2e} |",
                    segs.len(),
                    stats.order,
                    stats.theta,
                    td / tt,
                    max_err(&tree, &direct),
                    stats.far_evaluations as f64 / m as f64,
                    stats.near_interactions as f64 / m as f64,
                    tt / nl
                );
            }
        }
    }

    // 4. Crossover for Summation::Auto: segments = targets = n (a wake moving itself).
    println!("\n## crossover (targets = the wake's own lattice points, default tree params)");
    println!("| n segments × targets | interactions | direct [s] | tree [s] |");
    println!("|---|---|---|---|");
    for nn in [500, 1000, 2000, 4000, 8000, 16000, 32000] {
        let (segs, pts) = self_case(nn);
        let mut o = vec![[0.0; 3]; pts.len()];
        let core = CoreModel::default();
        let td = best_of(reps, || induced_velocity(&segs, &pts, core, &mut o));
        let prm = TreecodeParams::default();
        let tt = best_of(reps, || {
            induced_velocity_treecode(&segs, &pts, core, &prm, &mut o);
        });
        println!(
            "| {} × {} | {:.2e} | {td:.4} | {tt:.4} |",
            segs.len(),
            pts.len(),
            (segs.len() * pts.len()) as f64
        );
    }
}
