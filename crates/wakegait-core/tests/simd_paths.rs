//! Every SIMD path this CPU supports (`wakegait_core::simd`) against the f64 reference
//! `segment_velocity`, in f64 and f32, on the kernel's special points (on the line, at and near
//! the end points, zero length, inside and outside the core, far away) and on a random cloud;
//! and each path bitwise independent of the thread count (DESIGN.md §6, "Vector paths").

use wakegait_core::biot_savart::{
    CoreModel, Points, Precision, Segments, induced_velocity_direct_on, segment_velocity,
};
use wakegait_core::fixtures::kernel_throughput_case;
use wakegait_core::simd::{SimdPath, supported_paths};

const CORES: [CoreModel; 5] = [
    CoreModel::None,
    CoreModel::LambOseen { radius: 0.01 },
    CoreModel::LambOseen { radius: 1.0 },
    CoreModel::Vatistas { radius: 0.02 },
    CoreModel::Scully { radius: 0.02 },
];

fn reference(segs: &Segments, pts: &Points, core: CoreModel) -> Vec<[f64; 3]> {
    (0..pts.len())
        .map(|i| {
            let mut u = [0.0; 3];
            for j in 0..segs.len() {
                let v = segment_velocity(segs.a(j), segs.b(j), segs.gamma[j], pts.get(i), core);
                for d in 0..3 {
                    u[d] += v[d];
                }
            }
            u
        })
        .collect()
}

fn on(
    path: SimdPath,
    prec: Precision,
    segs: &Segments,
    pts: &Points,
    core: CoreModel,
    parallel: bool,
) -> Vec<[f64; 3]> {
    let mut out = vec![[f64::NAN; 3]; pts.len()];
    induced_velocity_direct_on(path, prec, segs, pts, core, parallel, &mut out)
        .expect("supported path");
    out
}

/// One segment A→B (Γ = 1.3) and targets at the kernel's special points, each alone so that
/// every target's error is relative to its own velocity.
fn special_points() -> (Segments, Points) {
    let (a, b) = ([0.1, -0.2, 0.05], [0.6, 0.3, -0.15]);
    let mut segs = Segments::default();
    segs.push(a, b, 1.3);
    // A zero-length segment (contributes nothing).
    segs.push([0.3, 0.3, 0.3], [0.3, 0.3, 0.3], 5.0);
    let r0 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let n = [0.3, -0.1, 0.25]; // not parallel to r0
    let len = (r0.iter().map(|x| x * x).sum::<f64>()).sqrt();
    let perp = {
        // n minus its component along r0, normalized.
        let t = (0..3).map(|d| n[d] * r0[d]).sum::<f64>() / (len * len);
        let p = [n[0] - t * r0[0], n[1] - t * r0[1], n[2] - t * r0[2]];
        let m = (p.iter().map(|x| x * x).sum::<f64>()).sqrt();
        p.map(|x| x / m)
    };
    let at =
        |s: f64, h: f64| -> [f64; 3] { std::array::from_fn(|d| a[d] + s * r0[d] + h * perp[d]) };
    let mut pts = Points::default();
    for (s, h) in [
        (0.5, 0.0),   // on the segment
        (1.7, 0.0),   // on the line beyond B
        (0.0, 0.0),   // A
        (1.0, 0.0),   // B
        (0.0, 1e-3),  // beside A, inside the core
        (0.5, 0.004), // inside the core r_c = 0.01
        (0.3, 0.02),  // near the core edge
        (0.5, 0.2),   // outside the core
        (-0.3, 0.05), // beyond A, off the line
        (40.0, 30.0), // far away
        (0.25, 3e-6), // very close to the line
    ] {
        pts.push(at(s, h));
    }
    pts.push([0.3, 0.3, 0.3]); // on the zero-length segment
    (segs, pts)
}

/// Distance ρ of `p` from the line of segment 0 \[m\].
fn line_distance(segs: &Segments, p: [f64; 3]) -> f64 {
    let (a, b) = (segs.a(0), segs.b(0));
    let r1: [f64; 3] = std::array::from_fn(|d| p[d] - a[d]);
    let r0: [f64; 3] = std::array::from_fn(|d| b[d] - a[d]);
    let c = [
        r1[1] * r0[2] - r1[2] * r0[1],
        r1[2] * r0[0] - r1[0] * r0[2],
        r1[0] * r0[1] - r1[1] * r0[0],
    ];
    let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    n(c) / n(r0)
}

/// κ = |r1||r2|/|r1×r2| of segment 0 at `p` (≥ 1; 1 where r1×r2 = 0 exactly).
fn condition(segs: &Segments, p: [f64; 3]) -> f64 {
    let (a, b) = (segs.a(0), segs.b(0));
    let r1: [f64; 3] = std::array::from_fn(|d| p[d] - a[d]);
    let r2: [f64; 3] = std::array::from_fn(|d| p[d] - b[d]);
    let c = [
        r1[1] * r2[2] - r1[2] * r2[1],
        r1[2] * r2[0] - r1[0] * r2[2],
        r1[0] * r2[1] - r1[1] * r2[0],
    ];
    let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let k = n(r1) * n(r2) / n(c);
    if k.is_finite() { k.max(1.0) } else { 1.0 }
}

#[test]
fn every_supported_path_matches_the_f64_reference_at_the_special_points() {
    let (segs, pts) = special_points();
    for path in supported_paths() {
        for core in CORES {
            let want = reference(&segs, &pts, core);
            for prec in [Precision::F64, Precision::F32] {
                let got = on(path, prec, &segs, &pts, core, false);
                for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                    let mag = w.iter().map(|x| x.abs()).fold(0.0, f64::max);
                    // f64: a few ulp per interaction (1e-12 leaves 4 orders of margin). f32: the
                    // representation error of the f32 geometry, ≲ 3.5 u R |∇u| (module docs of
                    // kernel_f32): 1e-5 relative plus an absolute floor where the velocity is 0
                    // in f64 (on the line, end points) but the f32 point is ~u R off it — except
                    // the singular kernel on and near its line (targets 0, 1, 10), where that offset is unbounded in
                    // relative terms (checked only for finiteness).
                    // In f64 r1×r2 cancels near the line: its relative rounding error is
                    // u·|r1||r2|/|r1×r2| (κ, ≈ 5e4 at target 10), so 1e-12·κ.
                    // f32: the geometry's rounding moves a point by ≤ √3 u R (R ≤ 0.6 m here)
                    // and changes the velocity by ≲ 3.5 u R Γ/(2π max(ρ, r_c)²) (kernel_f32's
                    // module docs), r1×r2 cancels far away (a few u Γ/(4π d) at distance d from
                    // A, the same docs), plus 1e-5 relative for the arithmetic.
                    let (rel, abs) = match prec {
                        Precision::F64 => (1e-12 * condition(&segs, pts.get(i)), 1e-14),
                        Precision::F32 => {
                            let rho = line_distance(&segs, pts.get(i))
                                .max(core.radius().unwrap_or(0.0))
                                .max(1e-3);
                            let u = 2f64.powi(-24);
                            let q = pts.get(i);
                            let a = segs.a(0);
                            let d = ((0..3).map(|k| (q[k] - a[k]).powi(2)).sum::<f64>())
                                .sqrt()
                                .max(1e-3);
                            let far = 4.0 * u * 1.3 / (4.0 * std::f64::consts::PI * d);
                            let near = 3.5 * u * 0.6 * 1.3 / (std::f64::consts::TAU * rho * rho);
                            (1e-5, near + far)
                        }
                    };
                    let singular_near_line = core == CoreModel::None && [0, 1, 10].contains(&i);
                    for d in 0..3 {
                        assert!(g[d].is_finite(), "{path} {prec:?} {core:?} target {i}");
                        if prec == Precision::F32 && singular_near_line {
                            continue;
                        }
                        assert!(
                            (g[d] - w[d]).abs() <= rel * mag + abs,
                            "{path} {prec:?} {core:?} target {i} comp {d}: {} vs {}",
                            g[d],
                            w[d]
                        );
                    }
                }
                // Exact zeros at the end points (r1 = 0 or r2 = 0 bitwise; the zero-length
                // segment adds exactly 0 everywhere).
                for i in [2, 3] {
                    if prec == Precision::F64 {
                        assert_eq!(got[i], [0.0; 3], "{path} {prec:?} {core:?} target {i}");
                    }
                }
            }
        }
    }
}

#[test]
fn every_supported_path_matches_the_f64_reference_on_a_random_cloud() {
    let (segs, pts) = kernel_throughput_case(67, 300, 11);
    for path in supported_paths() {
        for core in CORES {
            let want = reference(&segs, &pts, core);
            let umax = want
                .iter()
                .map(|u| u.iter().map(|x| x.abs()).fold(0.0, f64::max))
                .fold(0.0, f64::max);
            for prec in [Precision::F64, Precision::F32] {
                let got = on(path, prec, &segs, &pts, core, true);
                // f64: 300 terms of a few ulp each, 1e-12 of max |u|. f32: the measured 5e-6 of
                // max |u| for the singular kernel on a random cloud (kernel_f32's table), 1.5e-6
                // regularized; 3e-5 bounds every path with margin.
                let tol = match prec {
                    Precision::F64 => 1e-12,
                    Precision::F32 => 3e-5,
                };
                for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                    for d in 0..3 {
                        assert!(
                            (g[d] - w[d]).abs() <= tol * umax,
                            "{path} {prec:?} {core:?} target {i} comp {d}: {} vs {}",
                            g[d],
                            w[d]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn every_supported_path_is_bitwise_independent_of_the_thread_count() {
    let (segs, pts) = kernel_throughput_case(203, 515, 29);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap();
    for path in supported_paths() {
        for prec in [Precision::F64, Precision::F32] {
            let core = CoreModel::default();
            let serial = on(path, prec, &segs, &pts, core, false);
            let par = pool.install(|| on(path, prec, &segs, &pts, core, true));
            let same = serial
                .iter()
                .flatten()
                .zip(par.iter().flatten())
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "{path} {prec:?}");
        }
    }
}

#[test]
fn an_unsupported_path_is_an_error_naming_the_supported_ones() {
    let (segs, pts) = special_points();
    let mut out = vec![[0.0; 3]; pts.len()];
    for path in SimdPath::ALL.into_iter().filter(|p| !p.is_supported()) {
        let e = induced_velocity_direct_on(
            path,
            Precision::F64,
            &segs,
            &pts,
            CoreModel::None,
            false,
            &mut out,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(path.name()) && e.contains("scalar"), "{e}");
    }
}
