//! Validation: velocity and vorticity fields (DESIGN.md §7).
//!
//! References and quantities:
//! - erf/erfc (Cody 1969) against `libm` (a port of the FreeBSD msun implementation, an
//!   independent algorithm), sampled densely on [−30, 30].
//! - Gaussian filament vorticity ω = Γ t exp(−ρ²/σ²)/(πσ²)·½[erf((ℓ−ξ)/σ) + erf(ξ/σ)]:
//!   * its flux through planes cutting the middle of an isolated long segment equals Γ
//!     (trapezoidal quadrature, spectrally accurate for a Gaussian);
//!   * at the middle of a long segment it equals the Lamb–Oseen vorticity Γ/(πr_c²)e^{−ρ²/r_c²};
//!   * it matches the central-difference curl of the Lamb–Oseen-regularized Biot–Savart velocity
//!     (σ = r_c) on the mid-plane of a long segment, with an error that falls as the ends recede;
//!   * its finite-difference divergence equals Γ[G_σ(x−A) − G_σ(x−B)] for one segment and
//!     vanishes (to the O(h²) truncation error) for a closed polygonal ring;
//!   * binned and unbinned evaluation agree within the proven cutoff bound
//!     Σ|Γ|/(πσ²)·e^{−c²};
//! - every parallel function gives bitwise identical results with 1, 2 and 3 threads.
//!
//! Case parameters are SI: positions [m], Γ [m²/s], σ = r_c [m], vorticity [1/s].

use std::f64::consts::PI;
use wakegait_core::biot_savart::{CoreModel, Points, Segments};
use wakegait_core::field::{
    FieldParams, Grid, GridResolution, VorticityMethod, curl_on_grid, divergence_on_grid, erf,
    erfc, segment_vorticity, velocity_at, velocity_on_grid, vorticity_at, vorticity_field,
    vorticity_on_grid,
};

/// SplitMix64, for seeded test geometry without an RNG dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |m, x| m.max(x.abs()))
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Cody's approximations carry ~18 significant digits; what is left is round-off in the rational
/// evaluation and exp. Measured: erf 2.2e−16 absolute (1 ulp of 1), erfc 8.9e−16 relative up to
/// x = 26 (result down to 1e−296). Tolerances: 4e−16 and 4e−15.
#[test]
fn erf_matches_libm() {
    let (mut e_abs, mut c_rel) = (0.0f64, 0.0f64);
    let n = 600_000;
    for i in 0..=n {
        let x = -30.0 + 60.0 * i as f64 / n as f64;
        e_abs = e_abs.max((erf(x) - libm::erf(x)).abs());
        let c = libm::erfc(x);
        if c > 1e-300 {
            c_rel = c_rel.max(((erfc(x) - c) / c).abs());
        }
    }
    eprintln!("erf max abs err {e_abs:.2e}, erfc max rel err {c_rel:.2e}");
    assert!(e_abs <= 4e-16, "erf abs err {e_abs:e}");
    assert!(c_rel <= 4e-15, "erfc rel err {c_rel:e}");
    // Special points.
    assert_eq!(erf(0.0), 0.0);
    assert_eq!(erf(f64::INFINITY), 1.0);
    assert_eq!(erf(f64::NEG_INFINITY), -1.0);
    assert_eq!(erfc(f64::INFINITY), 0.0);
    assert_eq!(erfc(f64::NEG_INFINITY), 2.0);
    assert!(erf(f64::NAN).is_nan() && erfc(f64::NAN).is_nan());
    assert!((erf(1e-300) - 2.0 / PI.sqrt() * 1e-300).abs() < 1e-315);
}

/// Long isolated segment along z (ℓ = 40σ, Γ = 0.3 m²/s, σ = 0.01 m). Flux of ω through the
/// plane z = 0.3σ and through a plane tilted 35° about x, both sampled ±7σ (±7σ/cos 35° along
/// the tilt) with h = σ/10 by the trapezoidal rule. Expected Γ·½[erf((ℓ/2 − z)/σ) +
/// erf((ℓ/2 + z)/σ)] = Γ to 1e−170 on the axis. Quadrature error ~ e^{−π²σ²/h²} (negligible),
/// truncation ~ e^{−49}; the tilted plane also sees the axial fall-off, still ~e^{−(20σ)²/σ²}.
/// Measured 1.5e−14 and 3.6e−15; tolerance 1e−13 relative (round-off of ~2e4 summands).
#[test]
fn flux_through_planes_is_gamma() {
    let (gamma, sigma) = (0.3, 0.01);
    let half = 20.0 * sigma;
    let mut s = Segments::default();
    s.push([0.0, 0.0, -half], [0.0, 0.0, half], gamma);
    for tilt_deg in [0.0f64, 35.0] {
        let (st, ct) = tilt_deg.to_radians().sin_cos();
        // Plane through (0, 0, z0) spanned by e_x and (0, cos, sin); normal (0, −sin, cos).
        let (z0, h) = (0.3 * sigma, 0.1 * sigma);
        let (nu, nv) = (70, (70.0 / ct).ceil() as i64);
        let mut pts = Points::default();
        for v in -nv..=nv {
            for u in -nu..=nu {
                let (a, b) = (u as f64 * h, v as f64 * h);
                pts.push([a, b * ct, z0 + b * st]);
            }
        }
        let w = vorticity_at(&s, &pts, sigma).unwrap();
        let flux: f64 = w.iter().map(|w| w[1] * -st + w[2] * ct).sum::<f64>() * h * h;
        let err = flux / gamma - 1.0;
        eprintln!("flux at tilt {tilt_deg}°: rel err {err:.2e}");
        assert!(err.abs() < 1e-13, "tilt {tilt_deg}: flux {flux}");
    }
}

/// Mid-plane of a long segment (ℓ = 60σ): ω equals the Lamb–Oseen vorticity Γ/(πσ²)e^{−ρ²/σ²}
/// with the erf factor erf(30) = 1 in double precision. Tolerance 1e−14 relative to the peak.
#[test]
fn long_segment_midplane_is_lamb_oseen() {
    let (gamma, rc) = (0.25, 0.012);
    let (a, b) = (
        [0.1, -0.2, 0.05],
        [0.1 + 60.0 * rc * 0.6, -0.2, 0.05 + 60.0 * rc * 0.8],
    );
    let t = [0.6, 0.0, 0.8];
    let mid = [0.5 * (a[0] + b[0]), -0.2, 0.5 * (a[2] + b[2])];
    let peak = gamma / (PI * rc * rc);
    for rho_rc in [0.0, 0.3, 1.0, 2.0, 3.5] {
        // Offset perpendicular to t: e_y and (0.8, 0, −0.6).
        let rho = rho_rc * rc;
        let p = [
            mid[0] + 0.8 * rho * 0.6,
            mid[1] + rho * 0.8,
            mid[2] - 0.6 * rho * 0.6,
        ];
        let w = segment_vorticity(a, b, gamma, p, rc);
        let want = peak * (-rho_rc * rho_rc).exp();
        for c in 0..3 {
            assert!(
                (w[c] - want * t[c]).abs() < 1e-14 * peak,
                "ρ = {rho_rc} r_c, component {c}"
            );
        }
    }
}

/// ω from the closed form vs the central-difference curl of the Lamb–Oseen-regularized velocity
/// with r_c = σ (DESIGN.md §6/§7), on the mid-plane of a segment along z of length L, over
/// ρ ≤ 3 r_c (3-plane grid, h = r_c/40).
///
/// The two fields are not identical: (i) an open segment's velocity has curl
/// Γ/(4π)∇(1/|x−B| − 1/|x−A|) outside its core, ≈ 2Γ/(πL²) along t at the mid-plane, i.e.
/// 2(r_c/L)² of the peak Γ/(πr_c²); (ii) the central differences err by O(h²∂³u) ≈
/// (h/r_c)²·C of the peak. Measured: 5.5e−3, 8.8e−4, 3.1e−4 at L = 20, 50, 200 r_c against
/// end-term estimates 5.0e−3, 8.0e−4, 5.0e−5, so the FD floor is ≈ 3e−4 (C ≈ 0.5). Asserted: for
/// L = 20 and 50 r_c the error is within [0.5, 1.5]× the end-term estimate plus the 3e−4 floor,
/// and at L = 200 r_c below 5e−4.
#[test]
fn gaussian_matches_curl_of_lamb_oseen_velocity_away_from_ends() {
    let (gamma, rc) = (0.2, 0.01);
    let peak = gamma / (PI * rc * rc);
    let h = rc / 40.0;
    let grid = Grid::new([-3.0 * rc, -3.0 * rc, -h], [h; 3], [241, 241, 3]).unwrap();
    let mut errs = Vec::new();
    for l_rc in [20.0, 50.0, 200.0] {
        let half = 0.5 * l_rc * rc;
        let mut s = Segments::default();
        s.push([0.0, 0.0, -half], [0.0, 0.0, half], gamma);
        let u = velocity_on_grid(&s, &grid, CoreModel::LambOseen { radius: rc });
        let curl = curl_on_grid(&u, &grid);
        let w = vorticity_on_grid(&s, &grid, rc, 6.0).unwrap();
        // Mid-plane (k = 1), interior points within 3 r_c.
        let mut err = 0.0f64;
        for j in 1..240 {
            for i in 1..240 {
                let idx = grid.index(i, j, 1);
                let p = grid.point(i, j, 1);
                if p[0].hypot(p[1]) <= 3.0 * rc {
                    let d = [
                        curl[idx][0] - w[idx][0],
                        curl[idx][1] - w[idx][1],
                        curl[idx][2] - w[idx][2],
                    ];
                    err = err.max(norm(d) / peak);
                }
            }
        }
        let end_term = 2.0 / (l_rc * l_rc);
        eprintln!(
            "L = {l_rc} r_c: max |curl u − ω| / peak = {err:.3e} (end term estimate {end_term:.1e})"
        );
        errs.push(err);
    }
    for (err, l_rc) in errs.iter().zip([20.0, 50.0]) {
        let end_term = 2.0 / (l_rc * l_rc);
        assert!(
            *err > 0.5 * end_term && *err < 1.5 * end_term + 3e-4,
            "L = {l_rc} r_c: {errs:?}"
        );
    }
    assert!(errs[2] < 5e-4, "L = 200 r_c: {errs:?}");
    assert!(errs[0] > errs[1] && errs[1] > errs[2], "{errs:?}");
}

/// ∇·ω by central differences (3-plane slab grids, h = σ/8 and σ/16):
/// - one open segment: equals Γ[G_σ(x−A) − G_σ(x−B)], G_σ = e^{−r²/σ²}/(π^{3/2}σ³), to the
///   O(h²) truncation error;
/// - a closed 48-gon ring (radius 4σ): the end terms cancel, so ∇·ω is only that truncation
///   error, falling about fourfold with h.
///
/// Scale: S = Γ/(π^{3/2}σ³), the divergence peak at an open end.
#[test]
fn vorticity_divergence_single_segment_and_closed_ring() {
    let (gamma, sigma) = (0.15, 0.01f64);
    let scale = gamma / (PI.powf(1.5) * sigma.powi(3));
    let g3 = |r: [f64; 3], c: [f64; 3]| {
        let d2 = (r[0] - c[0]).powi(2) + (r[1] - c[1]).powi(2) + (r[2] - c[2]).powi(2);
        (-d2 / (sigma * sigma)).exp() / (PI.powf(1.5) * sigma.powi(3))
    };
    let slab = |h: f64, lo: [f64; 2], hi: [f64; 2]| {
        let n = [
            ((hi[0] - lo[0]) / h).round() as usize + 1,
            ((hi[1] - lo[1]) / h).round() as usize + 1,
        ];
        Grid::new([lo[0], lo[1], -h], [h; 3], [n[0], n[1], 3]).unwrap()
    };
    let interior_max = |grid: &Grid, f: &dyn Fn(usize, [f64; 3]) -> f64| {
        let mut m = 0.0f64;
        for j in 1..grid.dims[1] - 1 {
            for i in 1..grid.dims[0] - 1 {
                m = m.max(f(grid.index(i, j, 1), grid.point(i, j, 1)).abs());
            }
        }
        m
    };

    // One segment in the z = 0 plane.
    let (a, b) = ([-0.02, -0.005, 0.0], [0.02, 0.01, 0.0]);
    let mut seg = Segments::default();
    seg.push(a, b, gamma);
    let mut seg_errs = Vec::new();
    for h in [sigma / 8.0, sigma / 16.0] {
        let grid = slab(h, [-0.05, -0.04], [0.05, 0.045]);
        let w = vorticity_on_grid(&seg, &grid, sigma, 6.0).unwrap();
        let div = divergence_on_grid(&w, &grid);
        let err = interior_max(&grid, &|idx, p| div[idx] - gamma * (g3(p, a) - g3(p, b))) / scale;
        seg_errs.push(err);
    }

    // Closed ring in the z = 0 plane.
    let (r, n) = (4.0 * sigma, 48);
    let mut ring = Segments::default();
    for i in 0..n {
        let (t0, t1) = (
            2.0 * PI * i as f64 / n as f64,
            2.0 * PI * (i + 1) as f64 / n as f64,
        );
        ring.push(
            [r * t0.cos(), r * t0.sin(), 0.0],
            [r * t1.cos(), r * t1.sin(), 0.0],
            gamma,
        );
    }
    let mut ring_divs = Vec::new();
    for h in [sigma / 8.0, sigma / 16.0] {
        let grid = slab(h, [-0.075, -0.075], [0.075, 0.075]);
        let w = vorticity_on_grid(&ring, &grid, sigma, 6.0).unwrap();
        let div = divergence_on_grid(&w, &grid);
        ring_divs.push(interior_max(&grid, &|idx, _| div[idx]) / scale);
    }
    eprintln!("single segment: max |∇·ω − Γ(G_A − G_B)| / S = {seg_errs:?}");
    eprintln!("closed ring:    max |∇·ω| / S = {ring_divs:?}");
    // FD truncation (h/σ)²·O(1). Measured at h = σ/8, σ/16: segment 8.0e−3, 2.0e−3; ring
    // 5.1e−3, 1.3e−3 (ratio 3.9–4.0). Asserted: < 1.6e−2 at σ/8, and ≥ 3.5× smaller at σ/16.
    for errs in [&seg_errs, &ring_divs] {
        assert!(errs[0] < 1.6e-2, "{errs:?}");
        assert!(errs[1] < errs[0] / 3.5, "not second order: {errs:?}");
    }
}

/// Binned (cutoff c·σ) vs unbinned evaluation on a grid around a random polyline of 200
/// segments with random Γ. Proven bound per point: Σ|Γ|/(πσ²)·e^{−c²} (a dropped segment is
/// farther than cσ from the point, and then its kernel is below e^{−c²}·|Γ|/(πσ²)); plus
/// 1e−13 of the peak for summation order. Checked for c = 2, 3, 4 and 9. Measured: 1.3e1, 8.5e−2,
/// 7.5e−5, 4e−31 [1/s], about 1.1 % of the bound for c ≤ 4 (the bound sums every |Γ|, while only
/// the nearest dropped segments matter); the error must also exceed 0.1 % of the bound for c ≤ 4,
/// so the test would notice a cutoff that drops nothing.
#[test]
fn binned_matches_unbinned_within_cutoff_bound() {
    let sigma = 0.006;
    let mut rng = Rng(7);
    let mut s = Segments::default();
    let mut p = [0.05, 0.05, 0.05];
    for _ in 0..200 {
        let q = [0, 1, 2].map(|a| (p[a] + rng.range(-0.008, 0.008)).clamp(0.0, 0.1));
        s.push(p, q, rng.range(-0.05, 0.08));
        p = q;
    }
    let grid = Grid::around_segments(&s, 2.0 * sigma, GridResolution::Spacing(0.0035)).unwrap();
    let reference = vorticity_at(&s, &grid.points(), sigma).unwrap();
    let sum_gamma: f64 = s.gamma.iter().map(|g| g.abs()).sum();
    let peak = s.gamma.iter().fold(0.0f64, |m, g| m.max(g.abs())) / (PI * sigma * sigma);
    for c in [2.0, 3.0, 4.0, 9.0] {
        let binned = vorticity_on_grid(&s, &grid, sigma, c).unwrap();
        let err = max_abs(
            binned
                .iter()
                .zip(&reference)
                .map(|(a, b)| norm([a[0] - b[0], a[1] - b[1], a[2] - b[2]])),
        );
        let bound = sum_gamma / (PI * sigma * sigma) * (-c * c).exp() + 1e-13 * peak;
        eprintln!(
            "cutoff {c}σ: max err {err:.3e}, bound {bound:.3e} ({} points)",
            grid.len()
        );
        assert!(err <= bound, "cutoff {c}: {err:e} > {bound:e}");
        if c < 5.0 {
            assert!(
                err > 1e-3 * bound,
                "cutoff {c}: the cutoff has no visible effect ({err:e})"
            );
        }
    }
}

/// Regression pin (not a physics tolerance): Σ|ω| over the binned ring field of the divergence
/// test at h = σ/8, default cutoff.
#[test]
fn pin_ring_vorticity_sum() {
    let (gamma, sigma) = (0.15, 0.01);
    let mut ring = Segments::default();
    let (r, n) = (4.0 * sigma, 48);
    for i in 0..n {
        let (t0, t1) = (
            2.0 * PI * i as f64 / n as f64,
            2.0 * PI * (i + 1) as f64 / n as f64,
        );
        ring.push(
            [r * t0.cos(), r * t0.sin(), 0.0],
            [r * t1.cos(), r * t1.sin(), 0.0],
            gamma,
        );
    }
    let grid =
        Grid::around_segments(&ring, 3.0 * sigma, GridResolution::Spacing(sigma / 8.0)).unwrap();
    let params = FieldParams {
        core: CoreModel::LambOseen { radius: sigma },
        vorticity: VorticityMethod::gaussian_for_core(CoreModel::LambOseen { radius: sigma })
            .unwrap(),
    };
    let w = vorticity_field(&ring, &grid, &params).unwrap();
    let total: f64 = w.iter().map(|v| norm(*v)).sum();
    // Sanity: ∫|ω| dV ≈ Γ × perimeter, less a few % because overlapping contributions of
    // segments with different tangents add as vectors (σ/r = 1/4 here).
    let ratio =
        total * (sigma / 8.0).powi(3) / (gamma * 2.0 * n as f64 * r * (PI / n as f64).sin());
    eprintln!("pin: Σ|ω| = {total:.15e}, ∫|ω|dV / (Γ·perimeter) = {ratio:.6}");
    assert!(ratio > 0.9 && ratio <= 1.0, "{ratio}");
    assert!(
        (total / PIN_RING_SUM - 1.0).abs() < 1e-12,
        "Σ|ω| = {total:.15e}"
    );
}
const PIN_RING_SUM: f64 = 1.896430376226177e7;

/// Every parallel field function gives the same bits with 1, 2 and 3 threads.
#[test]
fn fields_do_not_depend_on_thread_count() {
    let mut rng = Rng(11);
    let mut s = Segments::default();
    for _ in 0..60 {
        let a = [
            rng.range(0.0, 0.1),
            rng.range(0.0, 0.1),
            rng.range(0.0, 0.1),
        ];
        let b = [
            a[0] + rng.range(-0.02, 0.02),
            a[1] + rng.range(-0.02, 0.02),
            a[2] + rng.range(-0.02, 0.02),
        ];
        s.push(a, b, rng.range(-0.1, 0.1));
    }
    let grid = Grid::around_segments(&s, 0.01, GridResolution::MaxPoints(30_000)).unwrap();
    let pts = grid.points();
    let core = CoreModel::LambOseen { radius: 0.01 };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let u = velocity_on_grid(&s, &grid, core);
                let c = curl_on_grid(&u, &grid);
                (
                    u,
                    c,
                    velocity_at(&s, &pts, core),
                    vorticity_on_grid(&s, &grid, 0.01, 4.0).unwrap(),
                    vorticity_at(&s, &pts, 0.01).unwrap(),
                )
            })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
    // The grid and point versions of the velocity agree exactly (same points, same kernel).
    assert_eq!(one.0, one.2);
}

/// Timing (not a test of correctness): vorticity_on_grid on a ~10⁶-point grid around a
/// wake-like lattice of ~25 000 segments (125 shed rows × 100 span stations, 0.5 m × 0.34 m,
/// heaving ±5 cm), σ = 1 cm, default cutoff. Run with
/// `cargo test --release -p wakegait-core --test validation_field -- --ignored --nocapture`.
#[test]
#[ignore]
fn timing_vorticity_on_grid_1e6_points() {
    let s = wakegait_core::fixtures::heaving_wake_lattice(125, 100);
    let grid = Grid::around_segments(&s, 0.04, GridResolution::MaxPoints(1_000_000)).unwrap();
    let t0 = std::time::Instant::now();
    let w = vorticity_on_grid(&s, &grid, 0.01, 4.0).unwrap();
    let dt = t0.elapsed();
    let threads = rayon::current_num_threads();
    eprintln!(
        "vorticity_on_grid: {} segments, grid {:?} = {} points (h = {:.2} mm), {threads} threads: {:.3} s",
        s.len(),
        grid.dims,
        grid.len(),
        grid.spacing[0] * 1e3,
        dt.as_secs_f64()
    );
    assert!(w.iter().any(|v| norm(*v) > 0.0));
    // Raw kernel cost (unbinned, one thread) for comparison; the binned cost above is about
    // (evaluations ≈ segments × capsule volume / h³) × this.
    let mut few = Segments::default();
    for i in 0..100 {
        few.push(
            [s.ax[i], s.ay[i], s.az[i]],
            [s.bx[i], s.by[i], s.bz[i]],
            s.gamma[i],
        );
    }
    let pts = Grid::around_segments(&few, 0.01, GridResolution::MaxPoints(100_000))
        .unwrap()
        .points();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let t0 = std::time::Instant::now();
    let _ = pool.install(|| vorticity_at(&few, &pts, 0.01).unwrap());
    let per = t0.elapsed().as_secs_f64() * 1e9 / (few.len() * pts.len()) as f64;
    let capsule = 4.0 / 3.0 * PI * 0.04f64.powi(3) + PI * 0.04f64.powi(2) * 0.004;
    let evals = s.len() as f64 * capsule / grid.spacing[0].powi(3);
    eprintln!("kernel: {per:.1} ns per evaluation (1 thread); binned ≈ {evals:.2e} evaluations");
}

#[test]
fn each_segment_uses_its_own_core_radius_and_the_floor_bounds_what_is_dropped() {
    // Two segments with their own σ (1 cm and 4 cm, as grown cores): the binned grid equals the
    // sum of each segment's closed form with its own σ (round-off); with a floor, each point
    // loses at most `floor` per segment.
    let mut segs = Segments::default();
    segs.push([0.0, 0.0, 0.0], [0.2, 0.0, 0.0], 0.1);
    segs.push([0.0, 0.05, 0.02], [0.0, 0.25, 0.02], -0.05);
    segs.core_radius = vec![0.01, 0.04];
    let grid = Grid::new([-0.1, -0.1, -0.1], [0.01, 0.01, 0.01], [31, 41, 21]).unwrap();
    let w = vorticity_on_grid(&segs, &grid, 0.02, 6.0).unwrap();
    let floor = 0.5;
    let wf = wakegait_core::field::vorticity_on_grid_above(&segs, &grid, 0.02, 6.0, floor).unwrap();
    let mut peak = 0.0f64;
    for (idx, (v, vf)) in w.iter().zip(&wf).enumerate() {
        let [i, j, k] = grid.ijk(idx);
        let p = grid.point(i, j, k);
        let mut want = [0.0; 3];
        for s in 0..2 {
            let o = segment_vorticity(segs.a(s), segs.b(s), segs.gamma[s], p, segs.core_radius[s]);
            (0..3).for_each(|c| want[c] += o[c]);
        }
        for c in 0..3 {
            peak = peak.max(want[c].abs());
            // 6σ cutoff: exp(−36) of each peak; round-off of the erf closed form.
            assert!(
                (v[c] - want[c]).abs() < 1e-9 * (1.0 + want[c].abs()),
                "{v:?} vs {want:?}"
            );
            assert!(
                (vf[c] - want[c]).abs() <= 2.0 * floor,
                "floor: {vf:?} vs {want:?}"
            );
        }
    }
    // The 1 cm core peaks at Γ/(πσ²) = 318 1/s; the field is not trivially small.
    assert!(peak > 100.0);
}
