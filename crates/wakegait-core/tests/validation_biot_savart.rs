//! Validation of the straight-segment Biot–Savart kernels (DESIGN.md §6, §10).
//!
//! References:
//! * finite segment: u = Γ (cos θ1 − cos θ2)/(4π h) (Katz & Plotkin 2001, *Low-Speed
//!   Aerodynamics*, 2nd ed., ch. 2, finite vortex segment); infinite line Γ/(2π h);
//! * regular N-gon of circumradius R at its centre: N Γ tan(π/N)/(2π R) → Γ/(2R) (circular
//!   ring, DESIGN.md §10);
//! * far field of a small ring: point vortex dipole u = (3(m·r̂)r̂ − m)/(4π r³), m = Γ A n̂
//!   (standard, e.g. Saffman 1992, *Vortex Dynamics*);
//! * Lamb–Oseen vortex: v(ρ) = Γ/(2πρ)(1 − e^{−ρ²/r_c²}), peak at ρ = 1.12091 r_c.
//!
//! Units: m, m²/s, m/s. Every tolerance is justified where it is asserted.

use proptest::prelude::*;
use std::f64::consts::PI;
use wakegait_core::biot_savart::{
    CoreModel, LAMB_OSEEN_ALPHA, LAMB_OSEEN_PEAK_RADIUS, Points, Segments, induced_velocity,
    induced_velocity_serial, segment_velocity,
};
use wakegait_core::fixtures::{kernel_throughput_case, scaled_targets};

/// `assert_close!(actual, expected, rel, abs [, context...])`: |a − e| ≤ rel·|e| + abs,
/// printing both tolerances and the error on failure.
macro_rules! assert_close {
    ($a:expr, $e:expr, $rel:expr, $abs:expr) => {
        assert_close!($a, $e, $rel, $abs, "")
    };
    ($a:expr, $e:expr, $rel:expr, $abs:expr, $($ctx:tt)+) => {{
        let (a, e, rel, abs): (f64, f64, f64, f64) = ($a, $e, $rel, $abs);
        let err = (a - e).abs();
        assert!(
            err <= rel * e.abs() + abs,
            "assert_close failed [{}]: actual = {a:e}, expected = {e:e}, |error| = {err:e}; \
             allowed rel = {rel:e} (·|e| = {:e}) + abs = {abs:e}",
            format!($($ctx)+),
            rel * e.abs()
        );
    }};
}

/// Vector version: |a − e| ≤ rel·|e| + abs (Euclidean norms).
macro_rules! assert_close3 {
    ($a:expr, $e:expr, $rel:expr, $abs:expr) => {
        assert_close3!($a, $e, $rel, $abs, "")
    };
    ($a:expr, $e:expr, $rel:expr, $abs:expr, $($ctx:tt)+) => {{
        let (a, e, rel, abs): ([f64; 3], [f64; 3], f64, f64) = ($a, $e, $rel, $abs);
        let err = norm([a[0] - e[0], a[1] - e[1], a[2] - e[2]]);
        assert!(
            err <= rel * norm(e) + abs,
            "assert_close3 failed [{}]: actual = {a:?}, expected = {e:?}, |error| = {err:e}; \
             allowed rel = {rel:e} (·|e| = {:e}) + abs = {abs:e}",
            format!($($ctx)+),
            rel * norm(e)
        );
    }};
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

const MODELS: [CoreModel; 4] = [
    CoreModel::None,
    CoreModel::LambOseen { radius: 0.01 },
    CoreModel::Vatistas { radius: 0.01 },
    CoreModel::Scully { radius: 0.01 },
];

/// The fast kernel for a single segment at a single point.
fn fast_one(a: [f64; 3], b: [f64; 3], g: f64, p: [f64; 3], core: CoreModel) -> [f64; 3] {
    let mut s = Segments::default();
    s.push(a, b, g);
    let mut t = Points::default();
    t.push(p);
    let mut out = [[f64::NAN; 3]];
    induced_velocity(&s, &t, core, &mut out);
    out[0]
}

/// Closed form Γ(cos θ1 − cos θ2)/(4π h) with direction (r0 × r1)/|r0 × r1|.
fn closed_form(a: [f64; 3], b: [f64; 3], g: f64, p: [f64; 3]) -> [f64; 3] {
    let r0 = sub(b, a);
    let r1 = sub(p, a);
    let r2 = sub(p, b);
    let c = cross(r0, r1);
    let h = norm(c) / norm(r0);
    let cos1 = dot(r0, r1) / (norm(r0) * norm(r1));
    let cos2 = dot(r0, r2) / (norm(r0) * norm(r2));
    let mag = g * (cos1 - cos2) / (4.0 * PI * h);
    let e = norm(c);
    [mag * c[0] / e, mag * c[1] / e, mag * c[2] / e]
}

/// The core factor g(ρ) of each model (DESIGN.md §6).
fn core_factor(core: CoreModel, rho: f64) -> f64 {
    match core {
        CoreModel::None => 1.0,
        CoreModel::LambOseen { radius } => 1.0 - (-(rho * rho) / (radius * radius)).exp(),
        CoreModel::Vatistas { radius } => rho * rho / (radius.powi(4) + rho.powi(4)).sqrt(),
        CoreModel::Scully { radius } => rho * rho / (rho * rho + radius * radius),
    }
}

/// Distance from p to the line through a and b.
fn line_distance(a: [f64; 3], b: [f64; 3], p: [f64; 3]) -> f64 {
    norm(cross(sub(b, a), sub(p, a))) / norm(sub(b, a))
}

#[test]
fn finite_segment_matches_closed_form() {
    let (a, b, g) = ([0.1, -0.2, 0.05], [0.6, 0.3, -0.1], 1.7);
    let pts = [
        [0.3, 0.4, 0.2],     // beside the segment
        [2.0, -1.0, 3.0],    // far
        [0.35, 0.05, 0.5],   // above the middle
        [1.0, 0.7, -0.2],    // beyond B, off the line
        [-0.3, 0.1, 0.1],    // behind A
        [0.35, 0.05, -0.06], // 2 cm from the middle: inside the cores' influence
    ];
    for p in pts {
        for core in MODELS {
            // Closed form times the model's core factor of the line distance.
            let expected =
                closed_form(a, b, g, p).map(|v| v * core_factor(core, line_distance(a, b, p)));
            // Two arithmetic routes to the same number: 1e-12 covers the cancellation in
            // cos θ1 − cos θ2 at the far point (|r|/ℓ ≈ 5, ~100 ulp).
            assert_close3!(
                segment_velocity(a, b, g, p, core),
                expected,
                1e-12,
                0.0,
                "ref {core:?} {p:?}"
            );
            assert_close3!(
                fast_one(a, b, g, p, core),
                expected,
                1e-12,
                0.0,
                "fast {core:?} {p:?}"
            );
        }
    }
}

#[test]
fn infinite_line_limit() {
    // Segment from −L to L along z, point at distance h: u = Γ/(2πh) · L/√(L² + h²); with
    // L = 1e4 h the finite-length factor is 1 − 5e-9, so 1e-8 relative.
    let (h, g) = (0.05, 2.0);
    let l = 1e4 * h;
    for core in [CoreModel::None, CoreModel::LambOseen { radius: 0.001 }] {
        let u = fast_one([0.0, 0.0, -l], [0.0, 0.0, l], g, [h, 0.0, 0.0], core);
        assert_close!(u[1], g / (2.0 * PI * h), 1e-8, 0.0, "{core:?}");
        assert_close!(u[0], 0.0, 0.0, 1e-15);
        assert_close!(u[2], 0.0, 0.0, 1e-15);
    }
}

#[test]
fn one_segment_equals_its_two_halves() {
    // The halves lie on the same line, so even the regularized kernels (which depend on the
    // distance from the line) add up exactly; 1e-12 is round-off of the three evaluations.
    let (a, b, g) = ([0.0, 0.0, 0.0], [0.3, 0.1, -0.2], 0.8);
    let m = [0.15, 0.05, -0.1];
    let (_, pts) = kernel_throughput_case(64, 1, 7);
    for core in MODELS {
        for i in 0..pts.len() {
            let p = pts.get(i);
            let whole = segment_velocity(a, b, g, p, core);
            let h1 = segment_velocity(a, m, g, p, core);
            let h2 = segment_velocity(m, b, g, p, core);
            let sum = [h1[0] + h2[0], h1[1] + h2[1], h1[2] + h2[2]];
            let scale = norm(h1) + norm(h2);
            assert_close3!(whole, sum, 0.0, 1e-12 * scale, "{core:?} {p:?}");
        }
    }
}

/// Regular N-gon of circumradius r in the z = 0 plane, counter-clockwise (+z circulation).
fn ngon(n: usize, r: f64, g: f64, center: [f64; 3]) -> Segments {
    let mut s = Segments::default();
    let pt = |k: usize| {
        let t = 2.0 * PI * k as f64 / n as f64;
        [center[0] + r * t.cos(), center[1] + r * t.sin(), center[2]]
    };
    for k in 0..n {
        s.push(pt(k), pt(k + 1), g);
    }
    s
}

#[test]
fn regular_polygon_ring_centre() {
    let (r, g) = (0.2, 1.3);
    let mut centre = Points::default();
    centre.push([0.0; 3]);
    let mut last = 0.0;
    for n in [3, 4, 6, 8, 64, 1024] {
        let ring = ngon(n, r, g, [0.0; 3]);
        let expected = n as f64 * g * (PI / n as f64).tan() / (2.0 * PI * r);
        // r_c = r/100 ≪ apothem: the core factor is 1 − e^{−(100 cos(π/N))²} = 1.
        for core in [CoreModel::None, CoreModel::LambOseen { radius: r / 100.0 }] {
            let mut out = [[0.0; 3]];
            induced_velocity(&ring, &centre, core, &mut out);
            // Sum of N equal terms: round-off grows like N ulp; 1e-12 covers N = 1024.
            assert_close!(out[0][2], expected, 1e-12, 0.0, "N = {n}, {core:?}");
            assert_close!(out[0][0], 0.0, 0.0, 1e-12 * expected);
            last = out[0][2];
        }
        // Converges to the circular ring Γ/(2R) from above: N tan(π/N)/π = 1 + π²/(3N²) + O(N⁻⁴),
        // the series being accurate to 1 % of its first term for N ≥ 64.
        let ring_limit = g / (2.0 * r);
        assert!(last >= ring_limit);
        if n >= 64 {
            assert_close!(
                last,
                ring_limit,
                1.01 * PI * PI / (3.0 * (n * n) as f64),
                1e-15,
                "N = {n}"
            );
        }
    }
}

#[test]
fn small_ring_far_field_is_a_dipole() {
    // Ring radius a = 1 cm, 256 sides, seen from r = 1 m: the next term after the dipole is
    // O((a/r)²) = 1e-4 relative, so 3e-4.
    let (a, g, n) = (0.01, 0.7, 256);
    let ring = ngon(n, a, g, [0.0; 3]);
    let area = 0.5 * n as f64 * a * a * (2.0 * PI / n as f64).sin();
    let m = [0.0, 0.0, g * area];
    let mut pts = Points::default();
    let dirs = [
        [1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.6, 0.0, 0.8],
        [0.3, -0.5, 0.812],
    ];
    for d in dirs {
        let l = norm(d);
        pts.push([d[0] / l, d[1] / l, d[2] / l]);
    }
    // Singular kernel: with a core the in-plane points sit within r_c of the lines of the two
    // sides whose extensions pass by them, and the line-distance regularization changes those
    // sides' far field by O(r_c/r) (0.3 % here, see the treecode docs). The axial point is
    // checked with the default core too.
    let mut out = vec![[0.0; 3]; pts.len()];
    induced_velocity(&ring, &pts, CoreModel::None, &mut out);
    let mut axial = vec![[0.0; 3]; pts.len()];
    induced_velocity(&ring, &pts, CoreModel::default(), &mut axial);
    assert_close3!(
        axial[1],
        out[1],
        1e-12,
        0.0,
        "axial point, Lamb–Oseen vs singular"
    );
    for (i, u) in out.iter().enumerate() {
        let x = pts.get(i);
        let r = norm(x);
        let rh = [x[0] / r, x[1] / r, x[2] / r];
        let mr = dot(m, rh);
        let dip = [
            (3.0 * mr * rh[0] - m[0]) / (4.0 * PI * r.powi(3)),
            (3.0 * mr * rh[1] - m[1]) / (4.0 * PI * r.powi(3)),
            (3.0 * mr * rh[2] - m[2]) / (4.0 * PI * r.powi(3)),
        ];
        assert_close3!(*u, dip, 3e-4, 0.0, "x = {x:?}");
    }
}

#[test]
fn regularized_kernels_finite_and_bounded_at_singular_points() {
    let (a, b, g) = ([0.0, 0.0, 0.0], [0.05, 0.0, 0.0], 1.0);
    let rc: f64 = 0.01;
    let mut pts = vec![
        a,
        b,
        [0.025, 0.0, 0.0],   // on the segment
        [0.08, 0.0, 0.0],    // on the line, beyond B
        [-0.02, 0.0, 0.0],   // on the line, behind A
        [0.025, 1e-12, 0.0], // almost on the segment
        [0.05, 1e-160, 0.0], // at B within 1e-160
    ];
    // A dense grid around the segment, including its core.
    for i in 0..41 {
        for j in 0..21 {
            pts.push([
                -0.02 + 0.0025 * i as f64,
                0.002 * j as f64 - 0.02,
                0.0007 * j as f64,
            ]);
        }
    }
    // |u| = Γ/(4πρ)|cos θ1 − cos θ2| g(ρ) ≤ Γ/(2π) · max_ρ g(ρ)/ρ:
    // Lamb–Oseen: max (1 − e^{−s²})/s at s = ρ/r_c = 1.12091 is 0.638/r_c;
    // Vatistas: max ρ/√(r_c⁴ + ρ⁴) = 1/(√2 r_c) at ρ = r_c;
    // Scully: max ρ/(ρ² + r_c²) = 1/(2 r_c) at ρ = r_c.
    let bound_lo =
        g / (2.0 * PI * rc) * (1.0 - (-LAMB_OSEEN_ALPHA).exp()) / LAMB_OSEEN_ALPHA.sqrt();
    let bound_va = g / (2.0 * PI * rc) / 2f64.sqrt();
    let bound_sc = g / (4.0 * PI * rc);
    for &p in &pts {
        for (core, bound) in [
            (CoreModel::LambOseen { radius: rc }, bound_lo),
            (CoreModel::Vatistas { radius: rc }, bound_va),
            (CoreModel::Scully { radius: rc }, bound_sc),
            (CoreModel::None, f64::INFINITY),
        ] {
            for u in [
                segment_velocity(a, b, g, p, core),
                fast_one(a, b, g, p, core),
            ] {
                assert!(u.iter().all(|v| v.is_finite()), "{core:?} at {p:?}: {u:?}");
                assert!(
                    norm(u) <= bound * (1.0 + 1e-12),
                    "{core:?} at {p:?}: |u| = {}",
                    norm(u)
                );
            }
        }
    }
    // Zero-length segment and zero distance: exactly nothing.
    for core in MODELS {
        assert_eq!(segment_velocity(a, a, g, a, core), [0.0; 3]);
        assert_eq!(fast_one(a, a, g, a, core), [0.0; 3]);
        assert_eq!(fast_one(a, a, g, [0.1, 0.2, 0.3], core), [0.0; 3]);
        // Exactly on the line the velocity vanishes by symmetry.
        for p in &pts[..5] {
            assert_eq!(norm(fast_one(a, b, g, *p, core)), 0.0, "{core:?} at {p:?}");
        }
    }
    // Invalid radii mean "no regularization", not NaN.
    for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let p = [0.02, 0.03, 0.0];
        let u = fast_one(a, b, g, p, CoreModel::LambOseen { radius: r });
        assert_eq!(u, fast_one(a, b, g, p, CoreModel::None), "radius {r}");
    }
}

#[test]
fn regularized_equals_singular_far_from_the_core() {
    let (a, b, g) = ([0.0, 0.0, 0.0], [0.05, 0.0, 0.0], 1.0);
    let rc = 0.001;
    // Lamb–Oseen at ρ = 10 r_c: factor 1 − e^{−100}, so equal to round-off (1e-13).
    let p = [0.02, 10.0 * rc, 0.0];
    let sing = fast_one(a, b, g, p, CoreModel::None);
    assert_close3!(
        fast_one(a, b, g, p, CoreModel::LambOseen { radius: rc }),
        sing,
        1e-13,
        0.0
    );
    // Vatistas at ρ = 100 r_c: factor 1/√(1 + 1e-8) = 1 − 5e-9.
    let p = [0.02, 100.0 * rc, 0.0];
    let sing = fast_one(a, b, g, p, CoreModel::None);
    let va = fast_one(a, b, g, p, CoreModel::Vatistas { radius: rc });
    assert_close3!(va, sing, 6e-9, 0.0);
    assert_close!(
        norm(va) / norm(sing),
        1.0 / (1.0f64 + 1e-8).sqrt(),
        1e-13,
        0.0
    );
}

#[test]
fn scully_line_vortex_profile_and_peak() {
    // Scully (Vatistas n = 1): an infinite line vortex has u_θ = Γ/(2π) · ρ/(ρ² + r_c²),
    // peak Γ/(4π r_c) at ρ = r_c. A segment from −L to L, L = 100 m, stands in for the line:
    // at its middle the finite-length factor is L/√(L² + ρ²) = 1 − ρ²/(2L²) ≥ 1 − 5e-7 for
    // ρ ≤ 0.1 m, and the Scully factor of the segment is exactly that of the line (it depends
    // on the distance from the line only), so 1e-6 relative covers the profile; round-off is
    // ≲ ε |r1||r2|/|r1×r2| ≈ 1e-16 · L/ρ ≤ 1e-11.
    let rc = 0.01;
    let (l, g) = (100.0, 1.3);
    let core = CoreModel::Scully { radius: rc };
    let (a, b) = ([0.0, 0.0, -l], [0.0, 0.0, l]);
    let exact = |rho: f64| g / (2.0 * PI) * rho / (rho * rho + rc * rc);
    for s in [0.01, 0.1, 0.5, 0.9, 1.0, 1.1, 2.0, 5.0, 10.0] {
        let rho = s * rc;
        let p = [rho, 0.0, 0.0];
        for u in [
            segment_velocity(a, b, g, p, core),
            fast_one(a, b, g, p, core),
        ] {
            // Right-hand rule about +z at +x: the velocity is +y.
            assert_close!(u[1], exact(rho), 1e-6, 0.0, "ρ = {s} r_c");
            assert_close!(u[0], 0.0, 0.0, 1e-12 * exact(rho));
            assert_close!(u[2], 0.0, 0.0, 1e-12 * exact(rho));
        }
    }
    // The peak by golden-section search on the vector kernel: at ρ = r_c (a flat maximum,
    // |u| resolved to ~1e-16, so ρ to ~1e-8 relative; 1e-6), of Γ/(4π r_c) (1e-6, the
    // finite-length factor).
    let speed = |rho: f64| norm(fast_one(a, b, g, [rho, 0.0, 0.0], core));
    assert_close!(peak_radius(speed, 0.5 * rc, 2.0 * rc) / rc, 1.0, 1e-6, 0.0);
    assert_close!(speed(rc), g / (4.0 * PI * rc), 1e-6, 0.0);
    // Far from the core the factor is 1 − r_c²/ρ² + O(ρ⁻⁴): at ρ = 100 r_c, 1/(1 + 1e-4).
    let p = [100.0 * rc, 0.0, 0.0];
    let ratio = norm(fast_one(a, b, g, p, core)) / norm(fast_one(a, b, g, p, CoreModel::None));
    assert_close!(ratio, 1.0 / (1.0 + 1e-4), 1e-12, 0.0);
}

#[test]
fn lamb_oseen_peak_at_documented_radius() {
    // α solves e^α = 1 + 2α (Newton to machine precision) and ρ_peak/r_c = √α.
    let mut al: f64 = 1.25;
    for _ in 0..50 {
        al -= (al.exp() - 1.0 - 2.0 * al) / (al.exp() - 2.0);
    }
    assert_close!(LAMB_OSEEN_ALPHA, al, 1e-15, 0.0);
    assert_close!(LAMB_OSEEN_PEAK_RADIUS, al.sqrt(), 1e-13, 0.0);
    assert_close!(LAMB_OSEEN_PEAK_RADIUS, 1.12091, 1e-5, 0.0);
    // A 2000 r_c long segment approximates the line vortex (finite-length factor 1 − 1e-6 at
    // the middle). Golden-section search for the maximum of |u(ρ)|.
    let rc = 0.01;
    let (a, b, g) = ([0.0, 0.0, -10.0], [0.0, 0.0, 10.0], 1.0);
    let speed = |rho: f64| {
        norm(fast_one(
            a,
            b,
            g,
            [rho, 0.0, 0.0],
            CoreModel::LambOseen { radius: rc },
        ))
    };
    // A maximum is flat: |u| is resolved to ~1e-16, so ρ to ~√(1e-16) relative ≈ 1e-8; 1e-6.
    assert_close!(
        peak_radius(speed, 0.5 * rc, 2.0 * rc) / rc,
        LAMB_OSEEN_PEAK_RADIUS,
        1e-6,
        0.0
    );
    // Peak speed (1 − e^{−α})/√α · Γ/(2π r_c) = 0.638 Γ/(2π r_c), finite-length factor 1e-6.
    let vmax = (1.0 - (-al).exp()) / al.sqrt() * g / (2.0 * PI * rc);
    assert_close!(speed(LAMB_OSEEN_PEAK_RADIUS * rc), vmax, 2e-6, 0.0);
    // Regression pin (today's value, not physics): the peak coefficient.
    assert_close!(
        (1.0 - (-al).exp()) / al.sqrt(),
        0.638_172_686_338_951_5,
        1e-12,
        0.0,
        "pin"
    );
}

#[test]
fn fast_kernel_matches_scalar_reference() {
    // One segment at near, far, end-point, on-line and in-core points.
    let (a, b, g) = ([0.1, 0.2, 0.3], [0.13, 0.18, 0.33], -0.9);
    let r0 = sub(b, a);
    let along = |t: f64| [a[0] + t * r0[0], a[1] + t * r0[1], a[2] + t * r0[2]];
    let mut pts = vec![a, b, along(0.5), along(1.5), along(-2.0), along(1.0 + 1e-9)];
    let off = [0.3, 0.5, 0.1];
    for s in [1e-9, 1e-6, 1e-3, 0.005, 0.01, 0.02, 0.1, 1.0, 10.0] {
        for t in [-1.0, 0.0, 0.3, 1.0, 2.0] {
            let q = along(t);
            pts.push([q[0] + s * off[0], q[1] + s * off[1], q[2] + s * off[2]]);
        }
    }
    for core in MODELS {
        for p in &pts {
            let r = segment_velocity(a, b, g, *p, core);
            let f = fast_one(a, b, g, *p, core);
            // Same formula, different √/÷/exp implementations (each ≲ 4 ulp): 1e-12 relative
            // covers the cancellation in r0·(r1/|r1| − r2/|r2|) at the far points (|r|/ℓ ≤ 250).
            // Near the line's extension that difference is pure round-off (~1e-16 ℓ), which
            // the kernel turns into |g(ρ)Γ|·1e-16/(4πρ) of noise: allow 1e-14·|Γ| g(ρ)/(4πρ).
            // Close to the line r1 × r2 itself cancels (the fast kernel fuses one product):
            // relative error ≈ ε |r1||r2|/|r1 × r2|, allowed as 4e-16 times that ratio.
            let rho = line_distance(a, b, *p);
            let noise = if rho > 0.0 {
                1e-14 * g.abs() * core_factor(core, rho) / (4.0 * PI * rho)
            } else {
                0.0
            };
            // Close to an end point r0·r2 = r0·r1 − ℓ² cancels: relative ε ℓ/min(|r1|, |r2|).
            let (r1, r2) = (sub(*p, a), sub(*p, b));
            let c = norm(cross(r1, r2));
            let near_end = norm(r1).min(norm(r2));
            let mut cond = if c > 0.0 {
                4e-16 * norm(r1) * norm(r2) / c
            } else {
                0.0
            };
            if near_end > 0.0 {
                cond += 4e-16 * norm(r0) / near_end;
            }
            // On the line itself both give round-off around 0: floor 1e-14·|Γ|/ℓ.
            let floor = 1e-14 * g.abs() / norm(r0);
            assert_close3!(f, r, 1e-12 + cond, noise + floor, "{core:?} at {p:?}");
        }
    }
    // Sums over a random cloud, checked against a scalar sum of the reference.
    let (segs, pts) = kernel_throughput_case(100, 777, 11);
    for core in MODELS {
        let mut out = vec![[0.0; 3]; pts.len()];
        induced_velocity(&segs, &pts, core, &mut out);
        for (i, u) in out.iter().enumerate() {
            let p = pts.get(i);
            let mut sum = [0.0; 3];
            let mut mag = 0.0;
            for s in 0..segs.len() {
                let v = segment_velocity(segs.a(s), segs.b(s), segs.gamma[s], p, core);
                mag += norm(v);
                for d in 0..3 {
                    sum[d] += v[d];
                }
            }
            // Round-off of 777 terms relative to the sum of magnitudes.
            assert_close3!(*u, sum, 0.0, 1e-12 * mag, "{core:?} target {i}");
        }
    }
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let (segs, pts) = kernel_throughput_case(scaled_targets(1000), 3000, 5);
    for core in MODELS {
        let mut par = vec![[0.0; 3]; pts.len()];
        induced_velocity(&segs, &pts, core, &mut par);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let mut seq = vec![[0.0; 3]; pts.len()];
        one.install(|| induced_velocity(&segs, &pts, core, &mut seq));
        let mut ser = vec![[0.0; 3]; pts.len()];
        induced_velocity_serial(&segs, &pts, core, &mut ser);
        // Each target is the same fixed-order sum whatever the chunking: bitwise equal
        // (stronger than the 1e-12 relative the conventions ask for).
        assert_eq!(par, seq, "{core:?}");
        assert_eq!(par, ser, "{core:?}");
    }
}

#[test]
fn regression_pin_near_core_value() {
    // Pin (today's value, computed with the scalar reference): Lamb–Oseen default core,
    // unit segment, point 5 mm off its middle. Guards against silent kernel changes.
    let u = segment_velocity(
        [0.0; 3],
        [1.0, 0.0, 0.0],
        1.0,
        [0.5, 0.005, 0.0],
        CoreModel::default(),
    );
    assert_close!(u[2], PIN_NEAR_CORE, 1e-12, 0.0, "pin");
    assert_close3!(
        fast_one(
            [0.0; 3],
            [1.0, 0.0, 0.0],
            1.0,
            [0.5, 0.005, 0.0],
            CoreModel::default()
        ),
        u,
        1e-13,
        0.0
    );
}
const PIN_NEAR_CORE: f64 = 7.040_637_733_362_164;

/// Random rigid motion: rotation from a unit quaternion, then a translation.
fn rigid(q: [f64; 4], t: [f64; 3]) -> impl Fn([f64; 3]) -> [f64; 3] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let [w, x, y, z] = q.map(|v| v / n);
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    move |v: [f64; 3]| {
        [
            r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2] + t[0],
            r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2] + t[1],
            r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2] + t[2],
        ]
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn velocity_is_linear_in_gamma(seed in 0u64..1000, k in -10.0f64..10.0) {
        let (mut segs, pts) = kernel_throughput_case(16, 40, seed);
        for core in MODELS {
            let mut u1 = vec![[0.0; 3]; pts.len()];
            induced_velocity(&segs, &pts, core, &mut u1);
            let orig = segs.gamma.clone();
            segs.gamma.iter_mut().for_each(|g| *g *= k);
            let mut uk = vec![[0.0; 3]; pts.len()];
            induced_velocity(&segs, &pts, core, &mut uk);
            segs.gamma = orig;
            for (a, b) in uk.iter().zip(&u1) {
                // Γ enters as one factor per term: |k|·(40 terms × 1 ulp) relative.
                prop_assert!(norm(sub(*a, b.map(|v| v * k))) <= 1e-13 * k.abs() * (norm(*b) + 1e-3));
            }
        }
    }

    #[test]
    fn field_moves_with_rigid_motion(
        seed in 0u64..1000,
        q in prop::array::uniform4(-1.0f64..1.0),
        t in prop::array::uniform3(-5.0f64..5.0),
    ) {
        prop_assume!(q.iter().map(|v| v * v).sum::<f64>() > 1e-2);
        let (segs, pts) = kernel_throughput_case(16, 40, seed);
        let f = rigid(q, t);
        let rot = rigid(q, [0.0; 3]);
        let mut moved = Segments::default();
        for i in 0..segs.len() {
            moved.push(f(segs.a(i)), f(segs.b(i)), segs.gamma[i]);
        }
        let mut mp = Points::default();
        for i in 0..pts.len() {
            mp.push(f(pts.get(i)));
        }
        for core in MODELS {
            let mut u = vec![[0.0; 3]; pts.len()];
            induced_velocity(&segs, &pts, core, &mut u);
            let mut um = vec![[0.0; 3]; pts.len()];
            induced_velocity(&moved, &mp, core, &mut um);
            for (i, (a, b)) in um.iter().zip(&u).enumerate() {
                // Rotated coordinates carry ~1e-16·|t + x| absolute error; segments ~1 cm
                // long and targets ≳ 1 mm from them amplify it to ≲ 1e-10 relative near a core.
                let e = rot(*b);
                let scale: f64 = u.iter().map(|v| norm(*v)).fold(0.0, f64::max);
                prop_assert!(norm(sub(*a, e)) <= 1e-9 * scale, "{core:?} target {i}: {a:?} vs {e:?}");
            }
        }
    }
}

/// The maximum of a unimodal `speed(ρ)` on [lo, hi] by golden-section search (80 steps: the
/// bracket shrinks by 0.618⁸⁰ ≈ 2e-17, below the flat maximum's resolution).
fn peak_radius(speed: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        let m1 = hi - phi * (hi - lo);
        let m2 = lo + phi * (hi - lo);
        if speed(m1) < speed(m2) {
            lo = m1;
        } else {
            hi = m2;
        }
    }
    0.5 * (lo + hi)
}
