//! The single-precision direct kernel `biot_savart_f32` against the f64 kernel (DESIGN.md §6).
//!
//! Reference: `biot_savart::induced_velocity` (f64, validated in tests/validation_biot_savart.rs
//! against closed-form segment, ring and Lamb–Oseen results). Quantities: the error
//! max_targets |u_f32 − u_f64| / max_targets |u_f64| on random segment clouds and on a flapping
//! wake sheet whose own lattice points are the targets, for all three core models; exact zeros
//! where the f64 kernel has them; boundedness in the core; bitwise independence of the thread
//! count and of the target set; the portable fallback against the AVX-512 path.
//!
//! Error model (u = 2⁻²⁴ ≈ 6.0e-8, the f32 unit roundoff), which sets the tolerances:
//! * **representation**: every point is rounded to f32 in a frame centred on the segments'
//!   bounding box, a displacement ≤ √3·u·R (R = the largest |coordinate − centre|). Target and
//!   end points together move one interaction by ≲ 2·√3·u·R·G_ij, with G_ij the gradient scale
//!   of segment j at target i: |Γ|/(2π d²)·min(1, ℓ/d) at distance d from the segment, d ≥ r_c
//!   for the regularized models (their gradient is at most Γ/(2π r_c²)). [`representation`]
//!   sums this over the segments, per target. It dominates on random clouds.
//! * **arithmetic**: a few u per operation chain, the cancellation in r1×r2 for far targets
//!   (u·d/ℓ relative, i.e. ≈ u·Γ/(4π d) absolute, random in sign), and the f32 partial sums
//!   over blocks of 64 segments (≈ √64·u = 8u of a block's largest term). Asserted alone, on
//!   the f32-rounded geometry: [`ARITH_TOL`].
//!
//! Every test prints what it measured (`-- --nocapture`).

use wakegait_core::biot_savart::{
    CoreModel, Points, Segments, induced_velocity, induced_velocity_f32,
    induced_velocity_f32_scalar, induced_velocity_f32_serial, induced_velocity_serial,
    segment_velocity,
};
use wakegait_core::fixtures::{SplitMix64, best_of, kernel_throughput_case};
use wakegait_core::fixtures::{scaled_targets, target_stride, wake_sheet_case};

/// f32 unit roundoff 2⁻²⁴.
const U: f64 = 1.0 / 16_777_216.0;

/// The four core models at the wake's default core radius r_c = 0.01 m.
const MODELS: [(&str, CoreModel); 4] = [
    ("none", CoreModel::None),
    ("lamb-oseen", CoreModel::LambOseen { radius: 0.01 }),
    ("vatistas", CoreModel::Vatistas { radius: 0.01 }),
    ("scully", CoreModel::Scully { radius: 0.01 }),
];

/// Arithmetic error alone, relative to max |u|: 32 u ≈ 1.9e-6. The f32 block sums of 64 terms
/// contribute ≈ 8u of the block's largest term and each interaction a few u (the far-field
/// r1×r2 cancellation adds u·Γ/(4π d) per far segment, ≈ √N·u·Γ/(4π d̄) ≈ 2e-7 m/s for 8192
/// segments at d̄ ≈ 0.5 m): 32 u leaves a factor ≥ 3 over the measured ≤ 5e-7, and is ~100×
/// below what an algorithmic slip (a wrong polynomial coefficient, a missing Newton step:
/// ≥ 1e-4) would give.
const ARITH_TOL: f64 = 32.0 * U;

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// (max |a − b|, max |b|) over the targets.
fn max_err(a: &[[f64; 3]], b: &[[f64; 3]]) -> (f64, f64) {
    let mut e: f64 = 0.0;
    let mut m: f64 = 0.0;
    for (x, y) in a.iter().zip(b) {
        e = e.max(norm(sub(*x, *y)));
        m = m.max(norm(*y));
    }
    (e, m)
}

fn f64_ref(segs: &Segments, pts: &Points, core: CoreModel) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; pts.len()];
    induced_velocity(segs, pts, core, &mut out);
    out
}

fn f32_par(segs: &Segments, pts: &Points, core: CoreModel) -> Vec<[f64; 3]> {
    let mut out = vec![[f64::NAN; 3]; pts.len()];
    induced_velocity_f32(segs, pts, core, &mut out);
    out
}

/// Centre of the segments' bounding box: the kernel's local origin (module docs).
fn centre(segs: &Segments) -> [f64; 3] {
    let mut o = [0.0; 3];
    for (d, (a, b)) in [
        (&segs.ax, &segs.bx),
        (&segs.ay, &segs.by),
        (&segs.az, &segs.bz),
    ]
    .into_iter()
    .enumerate()
    {
        let lo = a.iter().chain(b).copied().fold(f64::INFINITY, f64::min);
        let hi = a.iter().chain(b).copied().fold(f64::NEG_INFINITY, f64::max);
        o[d] = 0.5 * lo + 0.5 * hi;
    }
    o
}

/// Distance [m] from `p` to the segment a→b (0 on it).
fn distance_to_segment(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    let r0 = sub(b, a);
    let r1 = sub(p, a);
    let l2 = r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2];
    let t = if l2 > 0.0 {
        ((r1[0] * r0[0] + r1[1] * r0[1] + r1[2] * r0[2]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    norm([r1[0] - t * r0[0], r1[1] - t * r0[1], r1[2] - t * r0[2]])
}

/// Representation error model [m/s] per target: 2·√3·u·R·Σ_j G_ij (module docs). Segments
/// through the target itself (d = 0: end points, or on the segment) are skipped: both kernels
/// give them exactly 0 (tested separately).
fn representation(segs: &Segments, pts: &Points, core: CoreModel) -> Vec<f64> {
    let o = centre(segs);
    let mut r: f64 = 0.0;
    for p in (0..segs.len())
        .flat_map(|j| [segs.a(j), segs.b(j)])
        .chain((0..pts.len()).map(|i| pts.get(i)))
    {
        for d in 0..3 {
            r = r.max((p[d] - o[d]).abs());
        }
    }
    let rc = core.radius().unwrap_or(0.0);
    (0..pts.len())
        .map(|i| {
            let p = pts.get(i);
            let g: f64 = (0..segs.len())
                .map(|j| {
                    let (a, b) = (segs.a(j), segs.b(j));
                    let d = distance_to_segment(p, a, b);
                    if d == 0.0 {
                        return 0.0;
                    }
                    let d = d.max(rc);
                    let l = norm(sub(b, a));
                    segs.gamma[j].abs() / (2.0 * std::f64::consts::PI * d * d) * (l / d).min(1.0)
                })
                .sum();
            2.0 * 3f64.sqrt() * U * r * g
        })
        .collect()
}

/// The points of `segs` and `pts` rounded exactly as the kernel rounds them (to f32 in the frame
/// of the bounding-box centre), back in f64.
fn rounded(segs: &Segments, pts: &Points) -> (Segments, Points) {
    let o = centre(segs);
    let r = |v: &[f64], d: usize| -> Vec<f64> {
        v.iter()
            .map(|x| o[d] + f64::from((x - o[d]) as f32))
            .collect()
    };
    (
        Segments {
            ax: r(&segs.ax, 0),
            ay: r(&segs.ay, 1),
            az: r(&segs.az, 2),
            bx: r(&segs.bx, 0),
            by: r(&segs.by, 1),
            bz: r(&segs.bz, 2),
            gamma: segs.gamma.clone(),
            core_radius: segs.core_radius.clone(),
        },
        Points {
            x: r(&pts.x, 0),
            y: r(&pts.y, 1),
            z: r(&pts.z, 2),
        },
    )
}

/// The flapping wake sheet (41 span stations, 100 rows: 8140 segments, 0.25 m × 0.34 m) with
/// every segment's start point as a target: the free-wake use case, where every target is an
/// end point of up to four segments, 2.5–8.5 mm from its neighbours and, near the root, almost
/// on the extension of the neighbouring spanwise edges.
fn wake_self_case() -> (Segments, Points) {
    let segs = wake_sheet_case(41, 100);
    let mut pts = Points::with_capacity(segs.len());
    for i in (0..segs.len()).step_by(target_stride()) {
        pts.push(segs.a(i));
    }
    (segs, pts)
}

/// The test cases of the error contract.
fn contract_cases() -> Vec<(String, Segments, Points)> {
    let mut cases = Vec::new();
    // Unit cube, R = 0.5 m, ℓ ∈ [5, 50] mm, |Γ| ≤ 1 m²/s, 2048 targets × 8192 segments.
    for seed in [1, 2] {
        let (s, p) = kernel_throughput_case(scaled_targets(2048), 8192, seed);
        cases.push((format!("random cloud seed {seed}"), s, p));
    }
    // The same kind of cloud 6 m from the world origin: the local origin keeps R = 0.5 m.
    let (mut s, mut p) = kernel_throughput_case(scaled_targets(512), 4096, 5);
    let t = [3.0, -2.0, 5.0];
    for (v, d) in [
        (&mut s.ax, 0),
        (&mut s.ay, 1),
        (&mut s.az, 2),
        (&mut s.bx, 0),
        (&mut s.by, 1),
        (&mut s.bz, 2),
        (&mut p.x, 0),
        (&mut p.y, 1),
        (&mut p.z, 2),
    ] {
        v.iter_mut().for_each(|x| *x += t[d]);
    }
    cases.push(("cloud translated by (3, −2, 5) m".into(), s, p));
    let (s, p) = wake_self_case();
    cases.push(("wake sheet 41×100 at its lattice points".into(), s, p));
    cases
}

#[test]
fn matches_f64_within_the_error_model() {
    // Per target i: |u_f32 − u_f64| ≤ representation_i + ARITH_TOL·max|u_f64|. Measured
    // (max over targets, relative to max|u_f64|): 1.3–2.1e-6 (Lamb–Oseen, Vatistas) and
    // 5–7e-6 (singular) on the clouds, 0.6–1.2e-6 on the wake sheet; the model allows
    // 1e-5–1e-4 (printed): it is a worst case in which all rounding errors align.
    println!("| case | model | max|Δu|/max|u| | model bound/max|u| | worst Δu_i/bound_i |");
    println!("|---|---|---|---|---|");
    for (case, segs, pts) in contract_cases() {
        // The model depends on the core radius only (none or 0.01 m here): compute it twice.
        let rep_none = representation(&segs, &pts, CoreModel::None);
        let rep_core = representation(&segs, &pts, MODELS[1].1);
        for (name, core) in MODELS {
            let reference = f64_ref(&segs, &pts, core);
            let fast = f32_par(&segs, &pts, core);
            assert!(
                fast.iter().flatten().all(|v| v.is_finite()),
                "{case} {name}"
            );
            let rep = if core.radius().is_some() {
                &rep_core
            } else {
                &rep_none
            };
            let (e, m) = max_err(&fast, &reference);
            let mut worst: f64 = 0.0;
            for (i, (u, r)) in fast.iter().zip(&reference).enumerate() {
                let err = norm(sub(*u, *r));
                let bound = rep[i] + ARITH_TOL * m;
                worst = worst.max(err / bound);
                assert!(
                    err <= bound,
                    "{case} {name} target {i}: |Δu| = {err:e} > {bound:e} ({u:?} vs {r:?})"
                );
            }
            let rmax = rep.iter().copied().fold(0.0, f64::max);
            println!(
                "| {case} | {name} | {:.2e} | {:.2e} | {worst:.2} |",
                e / m,
                rmax / m + ARITH_TOL
            );
        }
    }
}

#[test]
fn arithmetic_error_alone_at_the_f32_rounded_geometry() {
    // The f64 kernel on the geometry rounded exactly as the f32 kernel rounds it removes the
    // representation error; what remains is the f32 arithmetic: ≤ ARITH_TOL·max|u|. Measured:
    // 1–5e-7.
    for (case, segs, pts) in contract_cases() {
        let (rs, rp) = rounded(&segs, &pts);
        for (name, core) in MODELS {
            let fast = f32_par(&segs, &pts, core);
            let (e, m) = max_err(&fast, &f64_ref(&rs, &rp, core));
            println!("{case}, {name}: arithmetic error {:.2e} of max|u|", e / m);
            assert!(
                e <= ARITH_TOL * m,
                "{case} {name}: {e:e} > {:e}",
                ARITH_TOL * m
            );
        }
    }
}

#[test]
fn exact_zeros_where_the_f64_kernel_has_them() {
    // End points (generic coordinates), points on the segment's line (coordinates exact in f32
    // in the local frame, so the line is a line in f32 too) and zero-length segments.
    let mut rng = SplitMix64::new(11);
    for (name, core) in MODELS {
        for _ in 0..20 {
            let a = [
                rng.uniform(-2.0, 2.0),
                rng.uniform(-2.0, 2.0),
                rng.uniform(-2.0, 2.0),
            ];
            let b = [
                a[0] + rng.uniform(-0.1, 0.1),
                a[1] + rng.uniform(-0.1, 0.1),
                a[2] + rng.uniform(-0.1, 0.1),
            ];
            let mut segs = Segments::default();
            segs.push(a, b, rng.uniform(-1.0, 1.0));
            let mut pts = Points::default();
            pts.push(a);
            pts.push(b);
            let f64v = f64_ref(&segs, &pts, core);
            let f32v = f32_par(&segs, &pts, core);
            assert_eq!(f64v, vec![[0.0; 3]; 2], "{name}: f64 end points");
            assert_eq!(f32v, vec![[0.0; 3]; 2], "{name}: f32 end points");
        }
        // On the line x ∈ ℝ, y = 0.5, z = −0.125 of a segment 0.25 → 0.75: before, inside,
        // at the midpoint, beyond.
        let mut segs = Segments::default();
        segs.push([0.25, 0.5, -0.125], [0.75, 0.5, -0.125], 0.7);
        let mut pts = Points::default();
        for x in [-3.0, 0.0, 0.25, 0.3, 0.5, 0.625, 0.75, 1.0, 7.5] {
            pts.push([x, 0.5, -0.125]);
        }
        let n = pts.len();
        assert_eq!(
            f64_ref(&segs, &pts, core),
            vec![[0.0; 3]; n],
            "{name}: f64 line"
        );
        assert_eq!(
            f32_par(&segs, &pts, core),
            vec![[0.0; 3]; n],
            "{name}: f32 line"
        );
        // Zero-length segments (several, with Γ ≠ 0) at targets near, at and far from them.
        let mut segs = Segments::default();
        for i in 0..40 {
            let p = [0.1 * i as f64, -0.3, 0.2];
            segs.push(p, p, 1.0 + i as f64);
        }
        let mut pts = Points::default();
        for i in 0..40 {
            pts.push([0.1 * i as f64, -0.3, 0.2]);
            pts.push([0.1 * i as f64 + 1e-7, -0.3, 0.2 + 1e-3]);
        }
        let n = pts.len();
        assert_eq!(
            f64_ref(&segs, &pts, core),
            vec![[0.0; 3]; n],
            "{name}: f64 zero-length"
        );
        assert_eq!(
            f32_par(&segs, &pts, core),
            vec![[0.0; 3]; n],
            "{name}: f32 zero-length"
        );
    }
}

#[test]
fn finite_and_bounded_near_the_core() {
    // A 0.2 m segment along a generic direction; targets at distances ρ ∈ {0, 1e-12 … 3 r_c}
    // from its line at its midpoint, near its ends and beyond them, plus points 1e-9 m from
    // the end points. Everything must be finite. The regularized models are bounded by the
    // infinite line's peak: Lamb–Oseen 0.6382·Γ/(2π r_c), Vatistas (n = 2) max ρ/√(r_c⁴ + ρ⁴)
    // = 1/(√2 r_c) → 0.7072·Γ/(2π r_c), Scully max ρ/(ρ² + r_c²) = 1/(2 r_c) → 0.5·Γ/(2π r_c);
    // allowed 1e-4 above (f32 rounding, ≲ 1e-5 of the
    // peak by the error model, ≪ that). Near the regularized core the f32 result must also
    // match f64 within the error model (representation + ARITH_TOL of the peak).
    let rc = 0.01;
    let a = [0.31, -0.12, 0.07];
    let dir = [0.6, 0.48, 0.64]; // unit vector
    let len = 0.2;
    let b = [
        a[0] + len * dir[0],
        a[1] + len * dir[1],
        a[2] + len * dir[2],
    ];
    let perp = [0.8, -0.6, 0.0]; // ⟂ dir, unit
    let gamma = 0.37;
    let mut segs = Segments::default();
    segs.push(a, b, gamma);
    let mut pts = Points::default();
    for s in [-0.1, 0.0, 1e-6, 0.02, 0.5, 0.98, 1.0, 1.1] {
        for rho in [
            0.0,
            1e-12,
            1e-9,
            1e-6,
            1e-4,
            1e-3,
            0.5 * rc,
            rc,
            1.12 * rc,
            3.0 * rc,
        ] {
            pts.push([
                a[0] + s * len * dir[0] + rho * perp[0],
                a[1] + s * len * dir[1] + rho * perp[1],
                a[2] + s * len * dir[2] + rho * perp[2],
            ]);
        }
    }
    for p in [a, b] {
        for d in 0..3 {
            let mut q = p;
            q[d] += 1e-9;
            pts.push(q);
        }
    }
    let v0 = gamma / (2.0 * std::f64::consts::PI * rc);
    for (name, core) in MODELS {
        let f32v = f32_par(&segs, &pts, core);
        assert!(
            f32v.iter().flatten().all(|v| v.is_finite()),
            "{name}: non-finite"
        );
        let peak = match core {
            CoreModel::LambOseen { .. } => 0.6382 * v0,
            CoreModel::Vatistas { .. } => 0.7072 * v0,
            CoreModel::Scully { .. } => 0.5 * v0,
            CoreModel::None => continue,
        };
        let f64v = f64_ref(&segs, &pts, core);
        let rep = representation(&segs, &pts, core);
        let mut worst: f64 = 0.0;
        for (i, (u, r)) in f32v.iter().zip(&f64v).enumerate() {
            assert!(
                norm(*u) <= peak * (1.0 + 1e-4),
                "{name} target {i}: |u| = {:e}",
                norm(*u)
            );
            let e = norm(sub(*u, *r));
            worst = worst.max(e / peak);
            assert!(
                e <= rep[i] + ARITH_TOL * peak,
                "{name} target {i}: {u:?} vs f64 {r:?}"
            );
        }
        println!("near the core, {name}: max |Δu| = {worst:.2e} of the peak velocity");
    }
}

/// Scale [m/s] of the arithmetic error of one interaction of magnitude `mag` (a few u each):
/// * |u|: rounding along the operation chains;
/// * |Γ|/(4π d), d = |r1|: r1×r2 cancels for far targets, relative error u·|r1||r2|/|r1×r2|,
///   i.e. ≈ u·Γ/(4π d) absolute whatever the direction;
/// * regularized models only, |Γ|/(4π max(ρ, r_c)): beyond the segment's ends the two cosines
///   of r0·(r1/|r1| − r2/|r2|) cancel, absolute error u·ℓ, amplified by g(ρ)/(ρℓ) ≤
///   1/(ℓ max(ρ, r_c)). The singular model evaluates that region in a cancellation-free form.
fn arith_scale(
    a: [f64; 3],
    b: [f64; 3],
    gamma: f64,
    p: [f64; 3],
    core: CoreModel,
    mag: f64,
) -> f64 {
    let (r0, r1) = (sub(b, a), sub(p, a));
    let d = norm(r1);
    let rho = norm([
        r1[1] * r0[2] - r1[2] * r0[1],
        r1[2] * r0[0] - r1[0] * r0[2],
        r1[0] * r0[1] - r1[1] * r0[0],
    ]) / norm(r0);
    let g = gamma.abs() / (4.0 * std::f64::consts::PI);
    let beyond = match core.radius() {
        Some(rc) => g / rho.max(rc),
        None => 0.0,
    };
    mag + g / d + beyond
}

#[test]
fn agrees_with_segment_velocity_for_single_interactions() {
    // One segment, one target at a time, random geometry (d ≤ 0.5 m, ℓ ≤ 0.09 m): within the
    // representation model plus 16u·(per-interaction arithmetic scale, `arith_scale`).
    let mut rng = SplitMix64::new(23);
    let mut worst: f64 = 0.0;
    for (name, core) in MODELS {
        for _ in 0..300 {
            let a = [
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            ];
            let b = [
                a[0] + rng.uniform(-0.05, 0.05),
                a[1] + rng.uniform(-0.05, 0.05),
                a[2] + rng.uniform(-0.05, 0.05),
            ];
            let p = [
                a[0] + rng.uniform(-0.3, 0.3),
                a[1] + rng.uniform(-0.3, 0.3),
                a[2] + rng.uniform(-0.3, 0.3),
            ];
            let gamma = rng.uniform(-1.0, 1.0);
            let mut segs = Segments::default();
            segs.push(a, b, gamma);
            let mut pts = Points::default();
            pts.push(p);
            let u = f32_par(&segs, &pts, core)[0];
            let r = segment_velocity(a, b, gamma, p, core);
            let bound = representation(&segs, &pts, core)[0]
                + 16.0 * U * arith_scale(a, b, gamma, p, core, norm(r));
            let e = norm(sub(u, r));
            worst = worst.max(e / bound);
            assert!(e <= bound, "{name}: {u:?} vs {r:?}: {e:e} > {bound:e}");
        }
    }
    println!("single interactions: worst error / bound = {worst:.2}");
}

/// The singular velocity for a target beyond the segment's ends (d1 d2 > 0), in f64 by the
/// cancellation-free form u = Γ/(4π) (r0×r1)(d1 + d2)/(|r1||r2| (d1|r2| + d2|r1|)) (from
/// d1²|r2|² − d2²|r1|² = |r1×r2|²(d1 + d2)): the f64 kernel's direct form has lost all its
/// digits for ρ/d ≲ 1e-7, so it cannot serve as the reference there.
fn singular_beyond_the_ends(a: [f64; 3], b: [f64; 3], gamma: f64, p: [f64; 3]) -> [f64; 3] {
    let (r0, r1) = (sub(b, a), sub(p, a));
    let r2 = sub(p, b);
    let c = [
        r0[1] * r1[2] - r0[2] * r1[1],
        r0[2] * r1[0] - r0[0] * r1[2],
        r0[0] * r1[1] - r0[1] * r1[0],
    ];
    let dot = |x: [f64; 3], y: [f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let (d1, d2) = (dot(r0, r1), dot(r0, r2));
    assert!(d1 * d2 > 0.0, "not beyond the ends");
    let (n1, n2) = (norm(r1), norm(r2));
    let s = gamma / (4.0 * std::f64::consts::PI) * (d1 + d2) / (n1 * n2 * (d1 * n2 + d2 * n1));
    c.map(|v| s * v)
}

#[test]
fn singular_model_near_the_extension_of_the_line() {
    // Targets beyond a segment's ends, at distance ρ from its line: there the two cosines
    // nearly coincide and the direct form of r0·(r1/|r1| − r2/|r2|) would lose all digits
    // (relative error u·d³/(ℓρ²) ≈ 50 for ρ = 1e-4 ℓ at d = 2ℓ, absolute u·Γ/(4πρ)). The
    // kernel's cancellation-free form must keep it within the same bound as everywhere else:
    // representation model + 16u·`arith_scale`, without the 1/ρ term.
    let a = [0.1, 0.2, -0.05];
    let dir = [0.36, 0.48, 0.8]; // unit
    let perp = [0.8, -0.6, 0.0]; // ⟂ dir, unit
    let len = 0.01;
    let b = [
        a[0] + len * dir[0],
        a[1] + len * dir[1],
        a[2] + len * dir[2],
    ];
    let gamma = 0.2;
    let mut segs = Segments::default();
    segs.push(a, b, gamma);
    let mut worst: f64 = 0.0;
    for t in [-30.0, -5.0, -1.0, -0.1, 1.1, 2.0, 6.0, 40.0] {
        for rho in [1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 0.1] {
            let rho = rho * len;
            let p: [f64; 3] = std::array::from_fn(|d| a[d] + t * len * dir[d] + rho * perp[d]);
            let mut pts = Points::default();
            pts.push(p);
            let u = f32_par(&segs, &pts, CoreModel::None)[0];
            let r = singular_beyond_the_ends(a, b, gamma, p);
            let bound = representation(&segs, &pts, CoreModel::None)[0]
                + 16.0 * U * arith_scale(a, b, gamma, p, CoreModel::None, norm(r));
            let e = norm(sub(u, r));
            worst = worst.max(e / bound);
            assert!(e <= bound, "t = {t}, ρ = {rho:e}: {u:?} vs {r:?}");
        }
    }
    println!("singular kernel beyond the ends: worst error / bound = {worst:.2}");
}

#[test]
fn bitwise_independent_of_thread_count_and_serial() {
    let (segs, pts) = kernel_throughput_case(scaled_targets(1000), 3000, 9);
    let (wsegs, wpts) = wake_self_case();
    for (segs, pts) in [(&segs, &pts), (&wsegs, &wpts)] {
        for (_, core) in MODELS {
            let default_pool = f32_par(segs, pts, core);
            let one = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap()
                .install(|| f32_par(segs, pts, core));
            let three = rayon::ThreadPoolBuilder::new()
                .num_threads(3)
                .build()
                .unwrap()
                .install(|| f32_par(segs, pts, core));
            let mut serial = vec![[0.0; 3]; pts.len()];
            induced_velocity_f32_serial(segs, pts, core, &mut serial);
            let bits = |v: &[[f64; 3]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&default_pool), bits(&one), "{core:?}: 1 thread");
            assert_eq!(bits(&default_pool), bits(&three), "{core:?}: 3 threads");
            assert_eq!(bits(&default_pool), bits(&serial), "{core:?}: serial");
        }
    }
}

#[test]
fn scalar_fallback_agrees_with_the_vector_path() {
    // Both are the same f32 algorithm; they differ by the 1/√, 1/x (≤ 2⁻²⁷ after Newton) and
    // expm1 approximations and by FMA vs separate rounding, on the same f32 coordinates: an
    // arithmetic difference only, ≤ 2·ARITH_TOL·max|u| (both within ARITH_TOL of the exact
    // sum on that geometry). On a non-AVX-512 machine both paths are the fallback and agree
    // bitwise. The fallback alone must also meet the contract against f64.
    let (segs, mut pts) = kernel_throughput_case(scaled_targets(700), 2000, 4);
    // A shorter wake (30 rows, 2470 segments) at its own lattice points: the scalar path is slow.
    let wsegs = wake_sheet_case(41, 30);
    let mut wpts = Points::default();
    for i in (0..wsegs.len()).step_by(target_stride()) {
        wpts.push(wsegs.a(i));
    }
    for i in (0..segs.len()).step_by(50 * target_stride()) {
        pts.push(segs.a(i));
        pts.push(segs.b(i));
    }
    for (case, segs, pts) in [("cloud", &segs, &pts), ("wake", &wsegs, &wpts)] {
        for (name, core) in MODELS {
            let fast = f32_par(segs, pts, core);
            let mut slow = vec![[0.0; 3]; pts.len()];
            induced_velocity_f32_scalar(segs, pts, core, &mut slow);
            assert!(slow.iter().flatten().all(|v| v.is_finite()));
            let (e, m) = max_err(&fast, &slow);
            println!("scalar vs vector, {case} {name}: rel {:.2e}", e / m);
            assert!(
                e <= 2.0 * ARITH_TOL * m,
                "{case} {name}: {e:e} vs max {m:e}"
            );
            let reference = f64_ref(segs, pts, core);
            let rep = representation(segs, pts, core);
            let m64 = reference.iter().map(|v| norm(*v)).fold(0.0, f64::max);
            for (i, (u, r)) in slow.iter().zip(&reference).enumerate() {
                let e64 = norm(sub(*u, *r));
                assert!(
                    e64 <= rep[i] + ARITH_TOL * m64,
                    "{case} {name} {i}: scalar vs f64"
                );
            }
        }
    }
}

#[test]
fn target_counts_not_multiple_of_16_and_empty_inputs() {
    // A target's result depends only on its own coordinates and the segments (lanes and chunks
    // are independent, padding lanes repeat a real target), so any sub-range of the targets
    // gives bitwise the same values as the full set.
    let (segs, pts) = kernel_throughput_case(200, 777, 13);
    for (_, core) in MODELS {
        let full = f32_par(&segs, &pts, core);
        for (start, n) in [
            (0, 1),
            (3, 15),
            (5, 16),
            (17, 17),
            (0, 63),
            (40, 65),
            (99, 101),
        ] {
            let sub = Points {
                x: pts.x[start..start + n].to_vec(),
                y: pts.y[start..start + n].to_vec(),
                z: pts.z[start..start + n].to_vec(),
            };
            let part = f32_par(&segs, &sub, core);
            let mut part_serial = vec![[0.0; 3]; n];
            induced_velocity_f32_serial(&segs, &sub, core, &mut part_serial);
            for (i, (u, v)) in part.iter().zip(&part_serial).enumerate() {
                let w = full[start + i];
                assert_eq!(
                    u.map(f64::to_bits),
                    w.map(f64::to_bits),
                    "{core:?} {start}+{i}"
                );
                assert_eq!(
                    v.map(f64::to_bits),
                    w.map(f64::to_bits),
                    "{core:?} {start}+{i}"
                );
            }
        }
        // No targets: nothing to do.
        let mut none: Vec<[f64; 3]> = Vec::new();
        induced_velocity_f32(&segs, &Points::default(), core, &mut none);
        induced_velocity_f32_serial(&segs, &Points::default(), core, &mut none);
        induced_velocity_f32_scalar(&segs, &Points::default(), core, &mut none);
        // No segments: zero velocity everywhere (out is overwritten).
        let mut out = vec![[f64::NAN; 3]; pts.len()];
        induced_velocity_f32(&Segments::default(), &pts, core, &mut out);
        assert_eq!(out, vec![[0.0; 3]; pts.len()]);
        let mut out = vec![[f64::NAN; 3]; pts.len()];
        induced_velocity_f32_serial(&Segments::default(), &pts, core, &mut out);
        assert_eq!(out, vec![[0.0; 3]; pts.len()]);
    }
}

#[test]
#[should_panic(expected = "one entry per target")]
fn wrong_output_length_panics() {
    let (segs, pts) = kernel_throughput_case(10, 10, 1);
    let mut out = vec![[0.0; 3]; 9];
    induced_velocity_f32(&segs, &pts, CoreModel::default(), &mut out);
}

/// Throughput of the f32 and f64 direct kernels on 4096 targets × 16384 segments
/// (`kernel_throughput_case(4096, 16384, 7)`), 1 thread and all threads, best of 5.
/// Run: `cargo test --release -p wakegait-core --test biot_savart_f32 -- --ignored --nocapture`.
#[test]
#[ignore = "benchmark"]
fn throughput_f32_vs_f64() {
    let (nt, ns) = (4096, 16384);
    let (segs, pts) = kernel_throughput_case(nt, ns, 7);
    let n = (nt * ns) as f64;
    let mut out = vec![[0.0; 3]; nt];
    let threads = rayon::current_num_threads();
    let pool1 = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    println!("| kernel | core | 1 thread [int/s] | {threads} threads [int/s] |");
    println!("|---|---|---|---|");
    for core in [
        CoreModel::LambOseen { radius: 0.01 },
        CoreModel::LambOseen { radius: 10.0 },
        CoreModel::Vatistas { radius: 0.01 },
        CoreModel::Scully { radius: 0.01 },
        CoreModel::None,
    ] {
        let (mut t32, mut t64) = (f64::INFINITY, f64::INFINITY);
        let (mut t32n, mut t64n) = (f64::INFINITY, f64::INFINITY);
        // Interleaved, so both kernels see the same machine load.
        for _ in 0..5 {
            t32 = t32.min(pool1.install(|| {
                best_of(1, || {
                    induced_velocity_f32_serial(&segs, &pts, core, &mut out)
                })
            }));
            t64 =
                t64.min(pool1.install(|| {
                    best_of(1, || induced_velocity_serial(&segs, &pts, core, &mut out))
                }));
            t32n = t32n.min(best_of(1, || {
                induced_velocity_f32(&segs, &pts, core, &mut out)
            }));
            t64n = t64n.min(best_of(1, || induced_velocity(&segs, &pts, core, &mut out)));
        }
        println!("| f32 | {core:?} | {:.3e} | {:.3e} |", n / t32, n / t32n);
        println!("| f64 | {core:?} | {:.3e} | {:.3e} |", n / t64, n / t64n);
        println!("| ratio | | {:.2} | {:.2} |", t64 / t32, t64n / t32n);
    }
}
