//! The local expansion (M2L, L2L, L2P) against the point evaluation of the same source
//! expansion (`far_field`), and the exactness of the L2L shift.
use super::*;
use crate::biot_savart::{CoreModel, kernel_throughput_case};
use crate::treecode::TreecodeParams;
use crate::treecode::far::far_field;

/// Targets: 8 points in a ball of radius ≤ 0.2 about `c`.
fn lanes_about(c: [f64; 3]) -> TargetLanes {
    let mut p = [[0.0; LANES]; 3];
    for l in 0..LANES {
        let f = l as f64 / LANES as f64;
        let off = [0.1 * (6.0 * f).cos(), 0.1 * (6.0 * f).sin(), 0.2 * f - 0.1];
        for e in 0..3 {
            p[e][l] = c[e] + off[e];
        }
    }
    p
}

/// max over lanes of |a − b| / max |b|.
fn rel(a: &TargetLanes, b: &TargetLanes) -> f64 {
    let (mut e, mut m): (f64, f64) = (0.0, 0.0);
    for l in 0..LANES {
        let d = (0..3)
            .map(|i| (a[i][l] - b[i][l]).powi(2))
            .sum::<f64>()
            .sqrt();
        let n = (0..3).map(|i| b[i][l].powi(2)).sum::<f64>().sqrt();
        e = e.max(d);
        m = m.max(n);
    }
    e / m
}

/// Local expansion of every node about `c`, evaluated at `p`, and the point evaluation.
fn both(order: usize, c: [f64; 3], shift: Option<[f64; 3]>) -> (TargetLanes, TargetLanes) {
    let (segs, _) = kernel_throughput_case(0, 400, 8);
    let prm = TreecodeParams {
        order: Some(order),
        ..TreecodeParams::default()
    };
    let tree = Tree::build(&segs, CoreModel::None, &prm);
    let t = &tree.tables;
    let lt = LocalTables::new(t);
    let nodes: Vec<usize> = (0..tree.nodes.len()).collect();
    let mut local = vec![[0.0; 3]; t.n_m];
    let mut s = M2lScratch::new(t);
    tree.m2l(&lt, &nodes, c, &mut local, &mut s);
    let (local, centre) = match shift {
        Some(d) => (
            l2l(t, &lt, &local, d),
            [c[0] + d[0], c[1] + d[1], c[2] + d[2]],
        ),
        None => (local, c),
    };
    let p = lanes_about(centre);
    let mut via_local = [[0.0; LANES]; 3];
    l2p(t, &local, centre, &p, &mut via_local);
    let mut point = [[0.0; LANES]; 3];
    let mut a = vec![[0.0; LANES]; t.n_a + 1];
    far_field(&tree, &nodes, &p, &mut point, &mut a);
    (via_local, point)
}

#[test]
fn local_expansion_converges_to_the_point_expansion() {
    // Segments in the unit cube (node radii ≤ √3/2), targets within 0.2 of a centre 4.5 m
    // from the cube's centre: θ_m ≤ (0.87 + 0.2)/4.5 ≈ 0.24, so the degree-p local
    // polynomial differs from the point evaluation by O(θ_m^{p+1}).
    let c = [4.0, 2.5, 0.5];
    let (l4, p4) = both(4, c, None);
    let (l8, p8) = both(8, c, None);
    let (e4, e8) = (rel(&l4, &p4), rel(&l8, &p8));
    assert!(e4 < 0.24f64.powi(5), "order 4: {e4:e}");
    assert!(e8 < 0.24f64.powi(9), "order 8: {e8:e}");
    assert!(
        e8 < 0.05 * e4,
        "no convergence with the order: {e4:e} → {e8:e}"
    );
}

#[test]
fn vector_moment_gather_is_the_scalar_gather() {
    // The 8 × 8 transposes move data only: bitwise equal to reading `raw_moments`, with
    // zeros past the chunk, for full and partial chunks and orders 3 (3 n_m = 60, a
    // padded last block) and 4 (105).
    #[cfg(target_arch = "x86_64")]
    {
        if !crate::biot_savart::has_avx512() {
            return;
        }
        let (segs, _) = kernel_throughput_case(0, 400, 8);
        for order in [3, 4] {
            let prm = TreecodeParams {
                order: Some(order),
                tolerance: 1e-3,
                ..TreecodeParams::default()
            };
            let tree = Tree::build(&segs, CoreModel::None, &prm);
            let n_m = tree.tables.n_m;
            let nodes: Vec<usize> = (0..tree.nodes.len()).rev().collect();
            for len in [8, 5, 1] {
                let chunk = &nodes[3..3 + len];
                let mut out = vec![[f64::NAN; LANES]; 3 * n_m];
                // SAFETY: AVX-512F was detected just above.
                unsafe { gather_moments_avx512(&tree, chunk, &mut out) };
                for k in 0..n_m {
                    for e in 0..3 {
                        for l in 0..LANES {
                            let want = chunk
                                .get(l)
                                .map_or(0.0, |&ni| tree.raw_moments[ni * n_m + k][e]);
                            assert_eq!(out[3 * k + e][l].to_bits(), want.to_bits());
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn l2l_shift_is_exact() {
    // Shifting the expansion centre by δ re-centres the same polynomial: evaluating the
    // shifted expansion at the same points as the unshifted one (targets about c + δ in
    // both cases) agrees to round-off.
    let (c, d) = ([4.0, 2.5, 0.5], [0.05, -0.03, 0.02]);
    let (shifted, _) = both(6, c, Some(d));
    // The unshifted expansion about c evaluated at the targets about c + δ.
    let (segs, _) = kernel_throughput_case(0, 400, 8);
    let prm = TreecodeParams {
        order: Some(6),
        ..TreecodeParams::default()
    };
    let tree = Tree::build(&segs, CoreModel::None, &prm);
    let t = &tree.tables;
    let lt = LocalTables::new(t);
    let nodes: Vec<usize> = (0..tree.nodes.len()).collect();
    let mut local = vec![[0.0; 3]; t.n_m];
    tree.m2l(&lt, &nodes, c, &mut local, &mut M2lScratch::new(t));
    let p = lanes_about([c[0] + d[0], c[1] + d[1], c[2] + d[2]]);
    let mut direct = [[0.0; LANES]; 3];
    l2p(t, &local, c, &p, &mut direct);
    let e = rel(&shifted, &direct);
    // A few hundred terms of size ≤ max|u|: round-off ≲ 1e-13.
    assert!(e < 1e-12, "L2L: {e:e}");
}
