//! Marching cubes (DESIGN.md §7; Lorensen & Cline 1987, Bloyd/Bourke table).
//!
//! What is proved here:
//! - the table is crack-free and consistently oriented: every one of the 256 single-cube cases
//!   gives a manifold patch with its boundary on the cube faces, and every pair of face-adjacent
//!   cubes (3 axes × 2¹² sign patterns) gives a manifold with no boundary edge inside the pair
//!   and no misoriented edge;
//! - a sphere (distance field) gives a closed surface with χ = 2 whose area and volume converge
//!   at second order (errors at h, h/2, h/4 are printed and asserted);
//! - a torus gives χ = 0;
//! - random smooth fields (sums of Gaussians of both signs, proptest) give closed,
//!   consistently oriented surfaces with positive volume when the level set stays inside the grid;
//! - the mesh does not depend on the thread count.

use proptest::prelude::*;
use std::collections::HashMap;
use std::f64::consts::PI;
use wakegait_core::field::Grid;
use wakegait_core::field::isosurface::{CORNERS, EDGE_CORNERS, TriMesh, marching_cubes};

fn sample(grid: &Grid, mut f: impl FnMut([f64; 3]) -> f64) -> Vec<f64> {
    let mut v = Vec::with_capacity(grid.len());
    for k in 0..grid.dims[2] {
        for j in 0..grid.dims[1] {
            for i in 0..grid.dims[0] {
                v.push(f(grid.point(i, j, k)));
            }
        }
    }
    v
}

/// Undirected edges used by exactly one triangle, as vertex pairs.
fn boundary_edges(mesh: &TriMesh) -> Vec<(u32, u32)> {
    let mut count: HashMap<(u32, u32), usize> = HashMap::new();
    for t in &mesh.triangles {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    count
        .into_iter()
        .filter(|&(_, c)| c == 1)
        .map(|(e, _)| e)
        .collect()
}

/// True if both points lie on one face of the box [0, top].
fn on_common_face(p: [f64; 3], q: [f64; 3], top: [f64; 3]) -> bool {
    (0..3).any(|a| (p[a] == 0.0 && q[a] == 0.0) || (p[a] == top[a] && q[a] == top[a]))
}

/// Σ over triangles of (area vector)·(mean vertex normal): positive when the triangle winding
/// agrees with the gradient normals.
fn winding_vs_normals(mesh: &TriMesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| mesh.vertices[v as usize]);
            let (u, w) = (
                [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
                [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
            );
            let area = [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ];
            let n = t.iter().fold([0.0; 3], |s, &v| {
                let m = mesh.normals[v as usize];
                [s[0] + m[0], s[1] + m[1], s[2] + m[2]]
            });
            area[0] * n[0] + area[1] * n[1] + area[2] * n[2]
        })
        .sum()
}

/// All 256 cases on a single cube (values ±1, level 0: vertices at edge midpoints).
#[test]
fn every_single_cube_case_is_a_manifold_patch() {
    let grid = Grid::new([0.0; 3], [1.0; 3], [2, 2, 2]).unwrap();
    for case in 0..256usize {
        let mut field = vec![0.0; 8];
        for (c, off) in CORNERS.iter().enumerate() {
            field[grid.index(off[0], off[1], off[2])] =
                if (case >> c) & 1 == 1 { -1.0 } else { 1.0 };
        }
        let mesh = marching_cubes(&field, &grid, 0.0).unwrap();
        let cut = EDGE_CORNERS
            .iter()
            .filter(|[a, b]| ((case >> a) & 1) != ((case >> b) & 1))
            .count();
        assert_eq!(
            mesh.vertices.len(),
            cut,
            "case {case}: one welded vertex per cut edge"
        );
        let s = mesh.edge_stats();
        assert_eq!(
            (s.non_manifold, s.misoriented),
            (0, 0),
            "case {case}: {s:?}"
        );
        for (a, b) in boundary_edges(&mesh) {
            let (p, q) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
            assert!(
                on_common_face(p, q, [1.0; 3]),
                "case {case}: boundary edge {p:?}–{q:?} crosses the cube"
            );
        }
        // Ambiguous faces (documented rule): a boundary segment on a face with a diagonal sign
        // pattern cuts off a *below* corner, the one shared by the two cube edges it joins.
        for (a, b) in boundary_edges(&mesh) {
            let (p, q) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
            let (ap, aq) = (
                (0..3).find(|&i| p[i] == 0.5).unwrap(),
                (0..3).find(|&i| q[i] == 0.5).unwrap(),
            );
            let mut corner = p;
            corner[ap] = q[ap];
            let mut face = [[0.0; 3]; 4];
            for (n, f) in face.iter_mut().enumerate() {
                *f = corner;
                f[ap] = (n & 1) as f64;
                f[aq] = (n >> 1) as f64;
            }
            let below =
                |c: [f64; 3]| field[grid.index(c[0] as usize, c[1] as usize, c[2] as usize)] < 0.0;
            let ambiguous = below(face[0]) == below(face[3])
                && below(face[1]) == below(face[2])
                && below(face[0]) != below(face[1]);
            if ambiguous {
                assert!(
                    below(corner),
                    "case {case}: ambiguous face joins the below corners at {corner:?}"
                );
            }
        }
        if cut > 0 {
            assert!(
                winding_vs_normals(&mesh) > 0.0,
                "case {case}: winding disagrees with −∇f"
            );
        }
    }
}

/// Exhaustive crack test: two cubes sharing a face, every sign pattern of their 12 corners,
/// along each axis. A boundary edge not on the outer faces of the pair would be a crack.
#[test]
fn every_pair_of_adjacent_cubes_is_crack_free_and_consistently_oriented() {
    for axis in 0..3 {
        let mut dims = [2, 2, 2];
        dims[axis] = 3;
        let grid = Grid::new([0.0; 3], [1.0; 3], dims).unwrap();
        let top = grid.max_corner();
        for pattern in 0..(1u32 << 12) {
            let field: Vec<f64> = (0..12)
                .map(|p| if (pattern >> p) & 1 == 1 { -1.0 } else { 1.0 })
                .collect();
            let mesh = marching_cubes(&field, &grid, 0.0).unwrap();
            let s = mesh.edge_stats();
            assert_eq!(
                (s.non_manifold, s.misoriented),
                (0, 0),
                "axis {axis}, pattern {pattern:012b}: {s:?}"
            );
            for (a, b) in boundary_edges(&mesh) {
                let (p, q) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
                assert!(
                    on_common_face(p, q, top),
                    "axis {axis}, pattern {pattern:012b}: crack {p:?}–{q:?}"
                );
            }
        }
    }
}

fn sphere_mesh(r: f64, h: f64) -> TriMesh {
    // Centre off the lattice so that no grid value is exactly at the level.
    let c = [0.0131, -0.0077, 0.0043];
    let half = 1.5 * r;
    let grid = Grid::around(
        [c[0] - half, c[1] - half, c[2] - half],
        [c[0] + half, c[1] + half, c[2] + half],
        0.0,
        wakegait_core::field::GridResolution::Spacing(h),
    )
    .unwrap();
    let f = sample(&grid, |p| {
        r - ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt()
    });
    marching_cubes(&f, &grid, 0.0).unwrap()
}

/// A level the field never reaches gives no triangles, and an area of +0 (not the −0 of
/// `f64::sum` over nothing, which `summary.json` printed as `"area_m2": -0.0`).
#[test]
fn empty_surface_has_positive_zero_area() {
    let grid = Grid::new([0.0; 3], [0.1; 3], [4, 4, 4]).unwrap();
    let m = marching_cubes(&sample(&grid, |_| 0.0), &grid, 1.0).unwrap();
    assert!(m.triangles.is_empty());
    let a = m.area();
    assert!(a == 0.0 && a.is_sign_positive(), "area {a:?}");
}

/// Sphere r = 0.3 m from its distance field f = r − |x − c| (positive inside), level 0.
/// Exact area 4πr², volume 4/3·πr³. The vertices lie on the sphere to O(h²) (linear
/// interpolation of a field with curvature 1/r) and the flat triangles cut inside it by O(h²/r),
/// so both errors should fall about fourfold per halving of h. Measured (both negative: the
/// polyhedron is inscribed): area 8.8e−3, 2.2e−3, 5.4e−4 and volume 1.65e−2, 4.1e−3, 1.03e−3 at
/// h = r/6, r/12, r/24 (ratio 4.0). Asserted: each halving at least 3.5× smaller, and the
/// h = r/24 errors below 1e−3 (area) and 2e−3 (volume), twice the measured values.
#[test]
fn sphere_is_closed_and_area_volume_converge() {
    let r = 0.3;
    let (area, vol) = (4.0 * PI * r * r, 4.0 / 3.0 * PI * r.powi(3));
    let mut errs = Vec::new();
    for div in [6.0, 12.0, 24.0] {
        let h = r / div;
        let m = sphere_mesh(r, h);
        let s = m.edge_stats();
        assert_eq!(
            (s.boundary, s.non_manifold, s.misoriented),
            (0, 0, 0),
            "h = r/{div}: {s:?}"
        );
        assert_eq!(m.euler_characteristic(), 2, "h = r/{div}");
        let (ea, ev) = (m.area() / area - 1.0, m.enclosed_volume() / vol - 1.0);
        eprintln!(
            "sphere h = r/{div}: {} triangles, area err {ea:.3e}, volume err {ev:.3e}",
            m.len()
        );
        errs.push((ea.abs(), ev.abs()));
        // Normals: −∇f is the outward radial direction; its centred differences of |x − c| are
        // accurate to O(h²/r²). Measured min cos 0.999986 (h = r/6) to 0.99999993 (h = r/24);
        // asserted > 0.9999 (0.8°).
        let c = [0.0131, -0.0077, 0.0043];
        let mut min_cos = 1.0f64;
        for (p, n) in m.vertices.iter().zip(&m.normals) {
            let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            min_cos = min_cos.min((d[0] * n[0] + d[1] * n[1] + d[2] * n[2]) / len);
        }
        eprintln!("sphere h = r/{div}: min cos(normal, radial) = {min_cos:.8}");
        assert!(
            min_cos > 0.9999,
            "h = r/{div}: normal off radial, cos = {min_cos}"
        );
    }
    for w in errs.windows(2) {
        assert!(
            w[1].0 < w[0].0 / 3.5 && w[1].1 < w[0].1 / 3.5,
            "not converging at second order: {errs:?}"
        );
    }
    let (ea, ev) = errs[2];
    assert!(ea < 1e-3 && ev < 2e-3, "h = r/24 errors {ea:.2e}, {ev:.2e}");
}

/// Regression pin (not a physics tolerance): today's sphere area and volume at h = r/12.
#[test]
fn pin_sphere_h_r12() {
    let m = sphere_mesh(0.3, 0.025);
    let (a, v) = (m.area(), m.enclosed_volume());
    eprintln!(
        "pin: area {a:.15e}, volume {v:.15e}, {} vertices, {} triangles",
        m.vertices.len(),
        m.len()
    );
    assert!((a / PIN_SPHERE_AREA - 1.0).abs() < 1e-12, "area {a:.15e}");
    assert!(
        (v / PIN_SPHERE_VOLUME - 1.0).abs() < 1e-12,
        "volume {v:.15e}"
    );
}
const PIN_SPHERE_AREA: f64 = 1.12852183929809;
const PIN_SPHERE_VOLUME: f64 = 1.126337426292334e-1;

/// Torus R = 0.3 m, a = 0.1 m: χ = 0, area 4π²Ra, volume 2π²Ra². With h = a/8 the
/// discretization errors are O((h/a)²) as for the sphere: measured −8.8e−4 (area) and −3.1e−3
/// (volume); asserted below 3e−3 and 6e−3.
#[test]
fn torus_has_euler_characteristic_zero() {
    let (rr, a) = (0.3, 0.1);
    let h = a / 8.0;
    let grid = Grid::around(
        [-0.42, -0.42, -0.12],
        [0.42, 0.42, 0.12],
        0.0,
        wakegait_core::field::GridResolution::Spacing(h),
    )
    .unwrap();
    let f = sample(&grid, |p| {
        let q = (p[0] * p[0] + p[1] * p[1]).sqrt() - rr;
        a - (q * q + p[2] * p[2]).sqrt()
    });
    let m = marching_cubes(&f, &grid, 0.0).unwrap();
    let s = m.edge_stats();
    assert_eq!(
        (s.boundary, s.non_manifold, s.misoriented),
        (0, 0, 0),
        "{s:?}"
    );
    assert_eq!(m.euler_characteristic(), 0);
    let (ea, ev) = (
        m.area() / (4.0 * PI * PI * rr * a) - 1.0,
        m.enclosed_volume() / (2.0 * PI * PI * rr * a * a) - 1.0,
    );
    eprintln!("torus: area err {ea:.3e}, volume err {ev:.3e}");
    assert!(ea.abs() < 3e-3 && ev.abs() < 6e-3);
}

/// A field whose values hit the level exactly (integers −1, 0, 1, level 0) still gives a
/// combinatorially closed, consistently oriented mesh: classification is f ≥ level vs f < level,
/// vertices merely sit on grid points. (Regression guard for the degenerate case.)
#[test]
fn values_exactly_at_level_stay_closed() {
    let grid = Grid::new([0.0; 3], [1.0; 3], [14, 14, 14]).unwrap();
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let f = sample(&grid, |p| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let interior = p.iter().all(|&c| c > 0.5 && c < 12.5);
        if interior {
            (state % 3) as f64 - 1.0
        } else {
            -1.0
        }
    });
    let m = marching_cubes(&f, &grid, 0.0).unwrap();
    assert!(!m.is_empty());
    let s = m.edge_stats();
    assert_eq!(
        (s.boundary, s.non_manifold, s.misoriented),
        (0, 0, 0),
        "{s:?}"
    );
    assert_eq!(m.euler_characteristic() % 2, 0);
}

#[derive(Debug, Clone)]
struct Blob {
    c: [f64; 3],
    w: f64,
    amp: f64,
}

fn blob_field(blobs: &[Blob]) -> impl Fn([f64; 3]) -> f64 + '_ {
    move |p| {
        blobs
            .iter()
            .map(|b| {
                let d2 =
                    (p[0] - b.c[0]).powi(2) + (p[1] - b.c[1]).powi(2) + (p[2] - b.c[2]).powi(2);
                b.amp * (-d2 / (b.w * b.w)).exp()
            })
            .sum()
    }
}

fn blob_strategy() -> impl Strategy<Value = Blob> {
    (
        [0.3..0.7f64, 0.3..0.7f64, 0.3..0.7f64],
        0.04..0.14f64,
        -1.0..1.5f64,
    )
        .prop_map(|(c, w, amp)| Blob { c, w, amp })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    /// Sums of 1–7 Gaussians of both signs on a 41³ grid of the unit cube, level a random
    /// fraction of the maximum, kept above the largest boundary value so that the level set does
    /// not touch the grid boundary: closed, manifold, consistently oriented, positive volume,
    /// even Euler characteristic.
    #[test]
    fn random_smooth_fields_give_closed_surfaces(blobs in prop::collection::vec(blob_strategy(), 1..8), frac in 0.05..0.9f64) {
        let grid = Grid::new([0.0; 3], [0.025; 3], [41, 41, 41]).unwrap();
        let f = sample(&grid, blob_field(&blobs));
        let fmax = f.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let [nx, ny, nz] = grid.dims;
        let mut bmax = f64::NEG_INFINITY;
        for k in 0..nz { for j in 0..ny { for i in 0..nx {
            if i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1 {
                bmax = bmax.max(f[grid.index(i, j, k)]);
            }
        }}}
        let level = frac * fmax;
        prop_assume!(fmax > 0.0 && level > bmax + 1e-9);
        let m = marching_cubes(&f, &grid, level).unwrap();
        prop_assume!(!m.is_empty());
        let s = m.edge_stats();
        prop_assert_eq!((s.boundary, s.non_manifold, s.misoriented), (0, 0, 0), "{:?}", s);
        prop_assert!(m.enclosed_volume() > 0.0);
        prop_assert_eq!(m.euler_characteristic() % 2, 0);
        prop_assert!(winding_vs_normals(&m) > 0.0);
    }
}

/// Same mesh, bit for bit, with 1, 2 and 3 threads.
#[test]
fn mesh_does_not_depend_on_thread_count() {
    let blobs = vec![
        Blob {
            c: [0.4, 0.5, 0.45],
            w: 0.12,
            amp: 1.0,
        },
        Blob {
            c: [0.6, 0.45, 0.55],
            w: 0.1,
            amp: 0.9,
        },
        Blob {
            c: [0.5, 0.6, 0.5],
            w: 0.06,
            amp: -0.7,
        },
    ];
    let grid = Grid::new([0.0; 3], [0.0125; 3], [81, 81, 81]).unwrap();
    let f = sample(&grid, blob_field(&blobs));
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| marching_cubes(&f, &grid, 0.3).unwrap())
    };
    let one = run(1);
    assert!(one.len() > 1000);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

#[test]
fn fragment_share_counts_the_area_of_small_components() {
    // A unit right triangle pair (area 1, one component: they share an edge) and a separate
    // small triangle of area 0.01: the small one holds 0.01/1.01 of the area, < 2 % each.
    let m = TriMesh {
        vertices: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [5.0, 0.0, 0.0],
            [5.2, 0.0, 0.0],
            [5.0, 0.1, 0.0],
        ],
        normals: vec![[0.0, 0.0, 1.0]; 7],
        triangles: vec![[0, 1, 2], [0, 2, 3], [4, 5, 6]],
    };
    let areas = m.component_areas();
    assert_eq!(areas.len(), 2);
    assert!((areas[0] - 1.0).abs() < 1e-15 && (areas[1] - 0.01).abs() < 1e-15);
    assert!((m.fragment_share(0.02) - 0.01 / 1.01).abs() < 1e-15);
    // Below the fraction of no component: no fragments; an empty mesh: 0.
    assert_eq!(m.fragment_share(0.005), 0.0);
    assert_eq!(TriMesh::default().fragment_share(0.02), 0.0);
}
