//! The Gaussian-filament vorticity row loop in SIMD lanes (`field/vorticity_lanes.rs`, issue 17)
//! against the scalar code, `libm` and the unbinned reference, on every SIMD path this CPU
//! supports (the vector paths are called explicitly, so this runs the lanes also under
//! `WAKEGAIT_SIMD=scalar`):
//!
//! - the lane e^{−q}·erfc(x) against the scalar `exp_erfc` (same formula, other exp and, in
//!   the tail, one division instead of three) and against `libm`, across Cody's three ranges,
//!   their boundaries 0.46875 and 4 (± a few ulp), the tail to the underflow at 26.543, large q;
//! - the lane `gauss_axial` against the scalar one and `libm` on its three branches (x1 ≥ 0,
//!   x2 ≤ 0, x1 < 0 < x2), at ±0, x1 = x2, and on random samples; independent of the lane a
//!   value lands in;
//! - `vorticity_on_grid_above_on` per path against the scalar path and against `vorticity_at`;
//!   the scalar path bitwise pinned to the code before the vectorization; a single segment's grid
//!   row bitwise equal to the lane function; values independent of where a row is cut; bitwise
//!   independence of the thread count per path.

use std::f64::consts::PI;
use wakegait_core::biot_savart::{Points, Segments};
use wakegait_core::field::erf::exp_erfc;
use wakegait_core::field::vorticity::{
    exp_erfc_on, gauss_axial, gauss_axial_on, vorticity_on_grid_above_on,
};
use wakegait_core::field::{Grid, GridResolution, vorticity_at, vorticity_on_grid_above};
use wakegait_core::simd::{SimdPath, supported_paths};

const EPS: f64 = f64::EPSILON;

/// SplitMix64, for seeded test geometry without an RNG dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// The vector paths this CPU has (the scalar path is the reference).
fn vector_paths() -> Vec<SimdPath> {
    supported_paths()
        .into_iter()
        .filter(|p| *p != SimdPath::Scalar)
        .collect()
}

/// x values: dense on [0, 30], and a few ulp around the range boundaries 0.46875, 4 and the
/// underflow 26.543.
fn x_samples() -> Vec<f64> {
    let mut xs: Vec<f64> = (0..=30_000).map(|i| i as f64 * 1e-3).collect();
    for b in [0.46875f64, 4.0, 26.543] {
        let (mut lo, mut hi) = (b, b);
        xs.push(b);
        for _ in 0..4 {
            lo = lo.next_down();
            hi = hi.next_up();
            xs.push(lo);
            xs.push(hi);
        }
    }
    xs.extend([
        0.0, 1e-300, 1e-17, 1.11e-16, 2e-16, 1e-8, 26.0, 26.5, 27.0, 40.0, 1e10,
    ]);
    xs
}

/// Lane e^{−q}·erfc(x) against the scalar `exp_erfc` on the three ranges, their boundaries
/// and the tail, for q from 0 to beyond the underflow of exp.
///
/// Both compute e^{−a}·F with bitwise the same argument a (q, or q + x² rounded the same
/// way); the lanes evaluate Cody's polynomials by Estrin's scheme with fused multiply-adds
/// (the scalar code by Horner's, unfused) and the tail with one division instead of three, a
/// few ulp apart, and the lane exp is within ≈ 1 ulp of the standard library's. Measured
/// (AVX2, Zen 3): 1.05e−15 relative (4.7ε). Asserted: 1e−14 relative where the
/// scalar value is ≥ 1e−300 (the brief's accuracy target; the difference is a few ulp), below
/// 1e−300 both within 1e−300 of each other, and exactly 0 where the scalar value is 0.
///
/// Against `libm` (e^{−q} from `libm::exp`, erfc from `libm::erfc`, where the product is a
/// normal number and x ≤ 26): the fused form's own error is the rounding of a = q + x²,
/// ≈ a·ε/2 relative (Cody's split of x² is not applied to the fused argument, see `erf.rs`),
/// so the tolerance is 8ε + a·ε. Measured: 1.02e−13 relative (at a ≈ 700, within a·ε).
#[test]
fn lane_exp_erfc_matches_scalar_and_libm() {
    let xs = x_samples();
    let qs = [
        0.0, 1e-12, 0.3, 2.0, 16.0, 81.0, 300.0, 650.0, 700.0, 740.0, 760.0, 900.0,
    ];
    let (mut q_all, mut x_all) = (vec![], vec![]);
    for &q in &qs {
        for &x in &xs {
            q_all.push(q);
            x_all.push(x);
        }
    }
    for path in vector_paths() {
        let mut got = vec![f64::NAN; x_all.len()];
        exp_erfc_on(path, &q_all, &x_all, &mut got).unwrap();
        let (mut rel, mut rel_libm, mut tiny, mut zeros) = (0.0f64, 0.0f64, 0usize, 0usize);
        for i in 0..got.len() {
            let (q, x, g) = (q_all[i], x_all[i], got[i]);
            let want = exp_erfc(q, x);
            if want >= 1e-300 {
                let r = ((g - want) / want).abs();
                rel = rel.max(r);
                assert!(r <= 1e-14, "{path}: q {q}, x {x:e}: {g:e} vs {want:e}");
            } else if want == 0.0 {
                zeros += 1;
                assert_eq!(
                    g, 0.0,
                    "{path}: q {q}, x {x:e}: {g:e} where the scalar is 0"
                );
            } else {
                tiny += 1;
                assert!((g - want).abs() <= 1e-300, "{path}: q {q}, x {x:e}");
            }
            let l = libm::exp(-q) * libm::erfc(x);
            if x <= 26.0 && l >= 1e-300 {
                let r = ((g - l) / l).abs();
                rel_libm = rel_libm.max(r);
                let a = if x <= 0.46875 { q } else { q + x * x };
                assert!(
                    r <= 8.0 * EPS + a * EPS,
                    "{path}: q {q}, x {x:e} vs libm: {r:e}"
                );
            }
        }
        eprintln!(
            "{path}: exp_erfc lanes vs scalar max rel {rel:.2e}; vs libm max rel {rel_libm:.2e}; \
             {zeros} exact zeros, {tiny} values below 1e-300"
        );
        assert!(zeros > 1000, "the underflow is exercised");
    }
}

/// Cases of `gauss_axial` on its three branches: (q, x1, x2).
fn axial_cases() -> Vec<(f64, f64, f64)> {
    let mut v = vec![
        (0.0, -3.0, -1.0),
        (0.3, -1.0, 2.0),
        (1.2, 0.2, 0.4),
        (2.0, 0.5, 0.7),
        (0.1, 4.5, 6.0),
        (4.0, -6.0, -5.0),
        (9.0, -0.1, 0.3),
        (0.0, 0.0, 0.0),
        (0.0, -0.0, 0.0),
        (0.5, -0.0, 1.0),
        (0.5, -1.0, -0.0),
        (0.5, 0.0, 1.0),
        (0.5, 6.0, 6.5),
        (0.5, -6.5, -6.0),
        (0.0, 0.46875, 4.0),
        (0.0, -4.0, -0.46875),
        (0.0, -4.0, 0.46875),
        (3.0, 26.0, 27.0),
        (3.0, -30.0, 30.0),
        (3.0, -1e3, 1e3),
        (700.0, -1.0, 1.0),
        (800.0, -1.0, 1.0),
        (0.0, 30.0, 31.0),
        (2.5, 1.0, 1.0),
        (2.5, -2.0, -2.0),
    ];
    let mut rng = Rng(17);
    for _ in 0..200_000 {
        let q = if rng.next() < 0.2 {
            rng.range(0.0, 1e-3)
        } else {
            rng.range(0.0, 40.0)
        };
        let x1 = rng.range(-30.0, 30.0);
        let len = 10f64.powf(rng.range(-6.0, 1.8));
        v.push((q, x1, x1 + len));
    }
    // Straddling x1 < 0 < x2, short and long segments.
    for _ in 0..50_000 {
        let q = rng.range(0.0, 20.0);
        let len = 10f64.powf(rng.range(-6.0, 1.8));
        let x1 = -len * rng.range(1e-9, 1.0);
        v.push((q, x1, x1 + len));
    }
    v
}

/// The tolerance of lane against scalar `gauss_axial`: 1e−14 of the value, plus 8ε of the
/// magnitude of the terms whose difference it is — ½[E(|x1|) + E(|x2|)] on the branches
/// x1 ≥ 0 and x2 ≤ 0, e^{−q} on x1 < 0 < x2 (e^{−q} − ½[E(−x1) + E(x2)]). Each term is
/// computed to a few ulp by both (the lane E within 4.7ε of the scalar one, measured; the
/// lane e^{−q} within an ulp of the standard library's), so where the terms nearly cancel
/// (x1 ≈ x2 on one side, or a short segment across ξ = 0) both results carry an absolute
/// error of a few ulp of the terms, whatever their own size: the scalar value is no better
/// there than the lanes'.
fn axial_tol(q: f64, x1: f64, x2: f64, want: f64) -> f64 {
    let terms = if x1 < 0.0 && x2 > 0.0 {
        (-q).exp()
    } else {
        0.5 * (exp_erfc(q, x1.abs()) + exp_erfc(q, x2.abs()))
    };
    1e-14 * want.abs() + 8.0 * EPS * terms
}

/// Lane `gauss_axial` against the scalar one (tolerance [`axial_tol`], and 1e−14 relative
/// where the terms do not cancel; exactly 0 where the scalar is 0) and against the direct formula with `libm` (e^{−q}·½[erf(x2) − erf(x1)], where
/// |x1|, |x2| ≤ 6 so that erf's differences keep their accuracy: 2e−15·e^{−q} + 1e−13 of the
/// value, the scalar kernel's unit test's bound plus the fused argument's rounding).
/// Measured (AVX2, Zen 3): 1.6e−15 relative where the terms do not cancel, at most 0.35 of
/// the tolerance anywhere; 1.4e−15·e^{−q} from `libm`.
#[test]
fn lane_gauss_axial_matches_scalar_and_libm_on_three_branches() {
    let cases = axial_cases();
    let q: Vec<f64> = cases.iter().map(|c| c.0).collect();
    let x1: Vec<f64> = cases.iter().map(|c| c.1).collect();
    let x2: Vec<f64> = cases.iter().map(|c| c.2).collect();
    let mut branches = [0usize; 3];
    for c in &cases {
        branches[if c.1 >= 0.0 {
            0
        } else if c.2 <= 0.0 {
            1
        } else {
            2
        }] += 1;
    }
    assert!(branches.iter().all(|&n| n > 10_000), "{branches:?}");
    for path in vector_paths() {
        let mut got = vec![f64::NAN; cases.len()];
        gauss_axial_on(path, &q, &x1, &x2, &mut got).unwrap();
        let (mut rel, mut worst_tol, mut vs_libm) = (0.0f64, 0.0f64, 0.0f64);
        for (i, &(q, a, b)) in cases.iter().enumerate() {
            let want = gauss_axial(q, a, b);
            let g = got[i];
            if want == 0.0 {
                assert_eq!(g, 0.0, "{path}: ({q}, {a}, {b})");
                continue;
            }
            let d = (g - want).abs();
            if want.abs() >= 1e-300 {
                let tol = axial_tol(q, a, b, want);
                assert!(d <= tol, "{path}: ({q}, {a}, {b}): {g:e} vs {want:e}");
                worst_tol = worst_tol.max(d / tol);
                // Relative error where the terms do not cancel (value ≥ ¼ of them).
                if want.abs() >= 0.25 * (tol - 1e-14 * want.abs()) / (8.0 * EPS) {
                    rel = rel.max(d / want.abs());
                }
            } else {
                assert!(d <= 1e-300, "{path}: ({q}, {a}, {b}): {g:e} vs {want:e}");
            }
            if a.abs() <= 6.0 && b.abs() <= 6.0 {
                let e = (-q).exp();
                let direct = e * 0.5 * (libm::erf(b) - libm::erf(a));
                let dl = (g - direct).abs();
                assert!(
                    dl <= 2e-15 * e + 1e-13 * direct.abs(),
                    "{path}: ({q}, {a}, {b}) vs libm: {g:e} vs {direct:e}"
                );
                vs_libm = vs_libm.max(dl / e);
            }
        }
        assert!(rel <= 1e-14, "{path}: {rel:e}");
        eprintln!(
            "{path}: gauss_axial lanes vs scalar: max rel {rel:.2e} (value ≥ ¼ of its terms), \
             max err / tolerance {worst_tol:.3}; vs libm max err {vs_libm:.2e}·e^-q; \
             {branches:?} cases per branch"
        );
        // A value does not depend on its lane: the same inputs shifted by 1..3 lanes.
        for shift in 1..4 {
            let pad = |v: &[f64], fill: f64| {
                let mut p = vec![fill; shift];
                p.extend_from_slice(&v[..4099]);
                p
            };
            let (qs, as_, bs) = (pad(&q, 0.7), pad(&x1, -0.2), pad(&x2, 0.9));
            let mut out = vec![f64::NAN; qs.len()];
            gauss_axial_on(path, &qs, &as_, &bs, &mut out).unwrap();
            for i in 0..4099 {
                assert_eq!(
                    out[i + shift].to_bits(),
                    got[i].to_bits(),
                    "{path}: lane shift {shift}, case {i}"
                );
            }
        }
    }
}

/// A chain of 120 segments: short (0.5 mm), medium (8 mm) and long (4 cm) steps, so that the
/// rows see all three branches and all three erfc ranges; own core radii 2–12 mm; grid
/// spacing 2.7 mm around it. σ default 6 mm.
fn wake_case() -> (Segments, Grid) {
    let mut rng = Rng(2026);
    let mut s = Segments::default();
    let mut radii = Vec::new();
    let mut p = [0.05, 0.05, 0.05];
    for i in 0..120 {
        let step = if i % 7 == 0 {
            0.04
        } else if i % 3 == 0 {
            0.0005
        } else {
            0.008
        };
        let q = [0, 1, 2].map(|a| (p[a] + rng.range(-step, step)).clamp(0.0, 0.1));
        s.push(p, q, rng.range(-0.05, 0.08));
        radii.push(rng.range(0.002, 0.012));
        p = q;
    }
    s.core_radius = radii;
    let grid = Grid::around_segments(&s, 0.02, GridResolution::Spacing(0.0027)).unwrap();
    (s, grid)
}

/// The largest |Γ_i|/(πσ_i²), the scale of a single term [1/s].
fn peak(s: &Segments) -> f64 {
    (0..s.len()).fold(0.0f64, |m, i| {
        m.max(s.gamma[i].abs() / (PI * s.core_radius[i] * s.core_radius[i]))
    })
}

fn fnv(w: &[[f64; 3]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in w.iter().flatten().flat_map(|c| c.to_bits().to_le_bytes()) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// (cutoff in σ, floor [1/s]) of the grid comparisons.
const GRID_CASES: [(f64, f64); 3] = [(4.0, 0.0), (9.0, 0.0), (6.0, 0.3)];

/// The scalar path is the code before the vectorization, bit for bit: FNV-1a of the output
/// bits of `wake_case`, generated with `vorticity_on_grid_above` at commit 66b09e8 (the
/// parent of this change, where the row loop was scalar on every path). A pin, not physics.
#[test]
fn scalar_path_is_bitwise_the_code_before_the_lanes() {
    let (s, g) = wake_case();
    let pins: [u64; 3] = [
        0xbc98_c53f_b882_7674,
        0xf889_0988_5474_9429,
        0x2139_b957_fea3_76fd,
    ];
    for ((c, f), pin) in GRID_CASES.into_iter().zip(pins) {
        let w = vorticity_on_grid_above_on(SimdPath::Scalar, &s, &g, 0.006, c, f).unwrap();
        assert_eq!(
            fnv(&w),
            pin,
            "cutoff {c}, floor {f}: scalar path bits changed"
        );
    }
}

/// Each vector path against the scalar path, and against the unbinned reference
/// `vorticity_at`, on `wake_case`.
///
/// Every term agrees with the scalar one to 1e−14 of its value plus 4ε of its amplitude (see
/// [`axial_tol`]), each point sums ≤ 120 terms in the same order, so the difference is below
/// 120·(1e−14 + 4ε)·peak + the sums' rounding ≈ 1.3e−12·peak: asserted 2e−12·peak per component.
/// Against `vorticity_at` with the 9σ cutoff (dropped part ≤ Σ|Γ|/(πσ²)·e^{−81}, nothing in
/// f64) the same bound holds. Measured (AVX2, Zen 3): 3.2e−16 of the peak for both.
#[test]
fn grid_lanes_match_scalar_path_and_unbinned_reference() {
    let (s, g) = wake_case();
    let pk = peak(&s);
    let tol = 2e-12 * pk;
    let reference = vorticity_at(&s, &g.points(), 0.006).unwrap();
    for path in vector_paths() {
        for (c, f) in GRID_CASES {
            let scalar = vorticity_on_grid_above_on(SimdPath::Scalar, &s, &g, 0.006, c, f).unwrap();
            let lanes = vorticity_on_grid_above_on(path, &s, &g, 0.006, c, f).unwrap();
            let mut err = 0.0f64;
            let mut same = 0usize;
            for (a, b) in lanes.iter().zip(&scalar) {
                for d in 0..3 {
                    err = err.max((a[d] - b[d]).abs());
                    assert!(
                        (a[d] - b[d]).abs() <= tol,
                        "{path}, cutoff {c}: {a:?} vs {b:?}"
                    );
                }
                same += usize::from(a == b);
            }
            eprintln!(
                "{path}, cutoff {c}σ, floor {f}: max |lanes − scalar| = {:.2e} of the peak \
                 {pk:.3e}/s; {same} of {} points bitwise equal",
                err / pk,
                g.len()
            );
            if c == 9.0 {
                let mut e_ref = 0.0f64;
                for (a, b) in lanes.iter().zip(&reference) {
                    for d in 0..3 {
                        e_ref = e_ref.max((a[d] - b[d]).abs());
                        assert!((a[d] - b[d]).abs() <= tol, "{path} vs vorticity_at");
                    }
                }
                eprintln!(
                    "{path}: max |lanes − vorticity_at| = {:.2e} of the peak",
                    e_ref / pk
                );
            }
        }
    }
}

/// One segment: the grid row is bitwise the lane function (ω = Γ/(πσ²)·gauss_axial(q, x1, x2)·t
/// with q, x1, x2 computed as the kernel does), and a point's value does not depend on where its
/// row is cut (the same grid extended by 1..5 points in x: the common points are bitwise equal,
/// though the padded last vector of each row changes).
#[test]
fn grid_row_is_the_lane_function_and_independent_of_the_row_cut() {
    let (a, b, gamma, sigma) = ([0.013, -0.004, 0.002], [0.061, 0.017, -0.009], 0.07, 0.006);
    let mut s = Segments::default();
    s.push(a, b, gamma);
    let base = Grid::new(
        [-0.02, -0.03, -0.025],
        [0.0019, 0.0023, 0.0021],
        [47, 31, 27],
    )
    .unwrap();
    for path in vector_paths() {
        let w0 = vorticity_on_grid_above_on(path, &s, &base, sigma, 4.0, 0.0).unwrap();
        // The kernel's arithmetic (GaussSegment::new and eval).
        let r0 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let len = (r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2]).sqrt();
        let t = r0.map(|v| v / len);
        let (amp, inv) = (gamma / (PI * sigma * sigma), 1.0 / sigma);
        let (mut qs, mut x1s, mut x2s, mut idx) = (vec![], vec![], vec![], vec![]);
        for (n, w) in w0.iter().enumerate() {
            if *w == [0.0; 3] {
                continue;
            }
            let [i, j, k] = base.ijk(n);
            let p = base.point(i, j, k);
            let d = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
            let xi = d[0] * t[0] + d[1] * t[1] + d[2] * t[2];
            let perp = [d[0] - xi * t[0], d[1] - xi * t[1], d[2] - xi * t[2]];
            qs.push((perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2]) * inv * inv);
            x1s.push(-xi * inv);
            x2s.push((len - xi) * inv);
            idx.push(n);
        }
        assert!(idx.len() > 5000, "{}", idx.len());
        let mut v = vec![0.0; idx.len()];
        gauss_axial_on(path, &qs, &x1s, &x2s, &mut v).unwrap();
        for (m, &n) in idx.iter().enumerate() {
            let want = t.map(|tc| amp * v[m] * tc);
            assert_eq!(w0[n], want, "{path}: point {n}");
        }
        for extra in 1..=5 {
            let dims = [base.dims[0] + extra, base.dims[1], base.dims[2]];
            let wide = Grid::new(base.origin, base.spacing, dims).unwrap();
            let w1 = vorticity_on_grid_above_on(path, &s, &wide, sigma, 4.0, 0.0).unwrap();
            for (n, w) in w0.iter().enumerate() {
                let [i, j, k] = base.ijk(n);
                let m = i + dims[0] * (j + dims[1] * k);
                assert_eq!(*w, w1[m], "{path}: +{extra} points, ({i}, {j}, {k})");
            }
        }
    }
}

/// Every path gives bitwise the same grid with a 1-thread pool, 2 threads and the default pool
/// (one task per grid plane, each point summed in segment order); so does the process's path
/// through `vorticity_on_grid_above`.
#[test]
fn grid_lanes_do_not_depend_on_thread_count() {
    let (s, g) = wake_case();
    let run = |threads: Option<usize>, path: Option<SimdPath>| {
        let f = || match path {
            Some(p) => vorticity_on_grid_above_on(p, &s, &g, 0.006, 4.0, 0.1).unwrap(),
            None => vorticity_on_grid_above(&s, &g, 0.006, 4.0, 0.1).unwrap(),
        };
        match threads {
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(f),
            None => f(),
        }
    };
    let mut paths: Vec<Option<SimdPath>> = supported_paths().into_iter().map(Some).collect();
    paths.push(None);
    for path in paths {
        let one = run(Some(1), path);
        assert!(one.iter().any(|w| *w != [0.0; 3]));
        assert_eq!(
            one,
            run(None, path),
            "{path:?}: 1 thread vs the default pool"
        );
        assert_eq!(one, run(Some(2), path), "{path:?}: 1 vs 2 threads");
    }
}

/// An unsupported path is an error, not a silent fallback.
#[test]
fn unsupported_path_is_an_error() {
    let (s, g) = (
        Segments::default(),
        Grid::new([0.0; 3], [0.1; 3], [2, 2, 2]).unwrap(),
    );
    for p in SimdPath::ALL.into_iter().filter(|p| !p.is_supported()) {
        assert!(vorticity_on_grid_above_on(p, &s, &g, 0.1, 4.0, 0.0).is_err());
        let mut out = [0.0];
        assert!(gauss_axial_on(p, &[0.0], &[0.0], &[1.0], &mut out).is_err());
        assert!(exp_erfc_on(p, &[0.0], &[0.0], &mut out).is_err());
    }
    let _ = Points::default();
}
