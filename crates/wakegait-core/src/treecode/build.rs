//! Source tree: direction classes, median bisection, node geometry and moments (see the
//! parent module for the equations and the acceptance criterion).

// Tree
// ---------------------------------------------------------------------------------------------

use super::far::scaled_moments;
use super::tables::{Tables, gauss_legendre01, m2m};
use super::{MAX_ORDER, TreecodeParams};
use crate::biot_savart::{CoreModel, PairedF32, Prepared, Segments};
use rayon::prelude::*;
use std::ops::Range;

#[derive(Debug, Clone)]
pub(super) struct Node {
    /// Expansion centre c (box centre) \[m\].
    pub(super) center: [f64; 3],
    /// Largest distance from c to an end point of the node's segments \[m\].
    pub(super) radius: f64,
    /// Σ |Γ| ℓ over the node's segments [m³/s].
    pub(super) strength: f64,
    /// Unit axis of the cone containing the node's segment lines (undirected).
    pub(super) axis: [f64; 3],
    /// cos and sin of the cone's half-angle β (cos β = 0: any direction).
    pub(super) cos_beta: f64,
    pub(super) sin_beta: f64,
    /// Largest distance of an end point from the axis line through c (the node radius when
    /// the node has no direction cone) \[m\].
    pub(super) perp_radius: f64,
    /// Segments range in tree order.
    pub(super) range: Range<usize>,
    /// Children node indices (both or none).
    pub(super) children: Option<[usize; 2]>,
}

/// How the far-field error of a node is bounded (see `Tree::classify`).
#[derive(Debug, Clone, Copy)]
pub(super) enum Reg {
    None,
    LambOseen(f64),
    Vatistas(f64),
    Scully(f64),
}

impl Reg {
    /// sup over ρ ≥ ρ_min of ρ·(1 − g(ρ)) \[m\], the bound of the singular-vs-regularized
    /// difference of one segment: |u_reg − u_sing| ≤ |Γ| ℓ/(4π D³) · ρ (1 − g(ρ)), because
    /// |cos θ1 − cos θ2| = ∫ ρ²/r³ ds ≤ ℓ ρ²/D³ (D = distance from the segment).
    pub(super) fn bound(self, rho_min: f64) -> f64 {
        match self {
            Reg::None => 0.0,
            Reg::LambOseen(rc) => {
                // max of ρ e^{−ρ²/rc²} is rc/√(2e) at ρ = rc/√2.
                let rho = rho_min.max(rc * std::f64::consts::FRAC_1_SQRT_2);
                rho * (-(rho * rho) / (rc * rc)).exp()
            }
            Reg::Vatistas(rc) => {
                // ρ (1 − 1/√(1 + (rc/ρ)⁴)) peaks (≈ 0.40 rc) near ρ = 0.6 rc.
                let rho = rho_min.max(0.6 * rc);
                let q = (rc / rho).powi(4);
                rho * q / ((1.0 + q).sqrt() * ((1.0 + q).sqrt() + 1.0))
            }
            Reg::Scully(rc) => {
                // ρ (1 − ρ²/(ρ² + rc²)) = ρ rc²/(ρ² + rc²) peaks (rc/2) at ρ = rc and falls
                // like rc²/ρ beyond: the slowest tail of the models.
                let rho = rho_min.max(rc);
                rho * rc * rc / (rho * rho + rc * rc)
            }
        }
    }
}

/// Truncation-error estimate allowed per far-field interaction, in units of tolerance·U_ref.
/// The estimate uses Σ|Γ|ℓ and is pessimistic for one node, but the far nodes of a target add
/// up: 2 left errors up to 0.6·tolerance (order 5, tol 1e-6) and above the tolerance for order 3
/// at 1e-6; 1 keeps them ≤ 0.36·tolerance for every order and leaf size tried
/// (`calibration_table` in tests/treecode.rs).
pub(super) const TRUNC_BUDGET: f64 = 1.0;
/// Share of the truncation budget allowed to one M2L translation (local expansion of a
/// source node about a target-node centre). The local expansion's truncation estimate
/// (θ_m = (r_n + r_T)/|c_T − c_n|) is less pessimistic than the point estimate: with the
/// full budget the largest error on the `field_treecode` grid (155 rows, 1 % subset) was
/// 1.2e-4 of the subset's max |u| at tolerance 1e-4 (5.0e-5 without M2L), with 0.3 it is
/// 8.2e-5, with 0.5 9.2e-5.
pub(super) const M2L_TRUNC_SHARE: f64 = 0.3;
/// Regularization-error bound allowed per far-field interaction, in units of tolerance·U_ref.
/// The bound is nearly attained for targets close to a far segment's line, and the far nodes
/// along that line add up coherently, hence a small share per node (1 gave errors of
/// 1.3·tolerance on the wake sheet, 0.1 up to 0.4·tolerance, 0.03 ≤ 0.25·tolerance).
pub(super) const REG_BUDGET: f64 = 0.03;
/// Number of targets sampled (exactly, by direct summation) for the first velocity scale.
pub(super) const N_SAMPLE: usize = 64;
/// One target batch in this many is evaluated first to raise the velocity scale U_ref.
pub(super) const ROUND0_STRIDE: usize = 8;
/// The near field is summed in f32 ([`PairedF32`], errors ≈ 1e-6 of max |u|) for regularized
/// cores at tolerances at least this, in f64 otherwise (module docs, "Near field in f32").
pub(super) const F32_NEAR_MIN_TOLERANCE: f64 = 1e-4;

/// A source tree with moments, ready to evaluate velocities at targets.
pub(super) struct Tree {
    pub(super) tables: Tables,
    pub(super) theta: f64,
    pub(super) reg: Reg,
    /// `reg.bound(0.0)`: sup ρ(1 − g(ρ)) \[m\].
    pub(super) reg_sup: f64,
    pub(super) tolerance: f64,
    pub(super) nodes: Vec<Node>,
    /// Scaled moments of each node (see [`scaled_moments`]), n_m per node, in [`Tables`]
    /// order [m³/s · mᵏ].
    pub(super) moments: Vec<[f64; 6]>,
    /// Vector moments of each node divided by k! (M'_k = M_k/k!, see `dual::LocalTables`),
    /// n_m per node, for the local expansions (M2L) [m³/s · mᵏ].
    pub(super) raw_moments: Vec<[f64; 3]>,
    /// `raw_moments` as padded rows for the vector gather of the M2L (`dual::moment_rows`),
    /// and their stride per node.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    // read by the AVX-512 M2L gather
    pub(super) moment_rows: Vec<f64>,
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(super) moment_stride: usize,
    pub(super) prep: Prepared,
    /// The near field's f32 kernel, if used (see [`F32_NEAR_MIN_TOLERANCE`]).
    pub(super) prep32: Option<PairedF32>,
}

/// Direction class of a segment: the axis of its largest |component| (0 for zero length).
fn class_of(r0: [f64; 3]) -> usize {
    let a = r0.map(f64::abs);
    if a[1] > a[0] && a[1] >= a[2] {
        1
    } else if a[2] > a[0] && a[2] > a[1] {
        2
    } else {
        0
    }
}

impl Tree {
    pub(super) fn build(segments: &Segments, core: CoreModel, params: &TreecodeParams) -> Self {
        segments.assert_consistent();
        let (p, theta) = params.order_and_theta();
        let tables = Tables::new(p);
        let leaf = params.leaf_size.max(1);
        let n = segments.len();
        let r0 = |i: usize| {
            let (a, b) = (segments.a(i), segments.b(i));
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]]
        };
        let mid: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let (a, b) = (segments.a(i), segments.b(i));
                [
                    0.5 * (a[0] + b[0]),
                    0.5 * (a[1] + b[1]),
                    0.5 * (a[2] + b[2]),
                ]
            })
            .collect();
        let class: Vec<usize> = (0..n).map(|i| class_of(r0(i))).collect();
        // Direction classes first (stable, deterministic), then space.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| class[i]);
        let mut nodes = Vec::new();
        if n > 0 {
            split(&mut nodes, &mut order, &mid, &class, leaf);
        }
        // Node geometry in parallel (each node reads only its own segments).
        nodes.par_iter_mut().for_each(|node| {
            let idx = &order[node.range.clone()];
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for &i in idx {
                for e in [segments.a(i), segments.b(i)] {
                    for d in 0..3 {
                        lo[d] = lo[d].min(e[d]);
                        hi[d] = hi[d].max(e[d]);
                    }
                }
            }
            let c = [
                0.5 * (lo[0] + hi[0]),
                0.5 * (lo[1] + hi[1]),
                0.5 * (lo[2] + hi[2]),
            ];
            let mut r2: f64 = 0.0;
            let mut strength = 0.0;
            let mut axis = [0.0; 3];
            for &i in idx {
                for e in [segments.a(i), segments.b(i)] {
                    r2 = r2.max(dist2(e, c));
                }
                let v = r0(i);
                strength += segments.gamma[i].abs() * norm(v);
                // Align the line direction with its class axis, weight by length.
                let sgn = if v[class[i]] < 0.0 { -1.0 } else { 1.0 };
                for d in 0..3 {
                    axis[d] += sgn * v[d];
                }
            }
            let la = norm(axis);
            let mut cos_beta = 0.0;
            let pure = idx.first().map(|&i| class[i]) == idx.last().map(|&i| class[i]);
            if pure && la > 0.0 {
                axis = axis.map(|v| v / la);
                cos_beta = idx
                    .iter()
                    .map(|&i| {
                        let v = r0(i);
                        let l = norm(v);
                        if l > 0.0 {
                            (v[0] * axis[0] + v[1] * axis[1] + v[2] * axis[2]).abs() / l
                        } else {
                            1.0
                        }
                    })
                    .fold(1.0, f64::min);
            }
            node.center = c;
            // NaN coordinates give a NaN radius: such a node always fails the acceptance test.
            node.radius = if r2.is_nan() { f64::NAN } else { r2.sqrt() };
            node.strength = strength;
            node.axis = axis;
            node.cos_beta = if cos_beta.is_finite() {
                cos_beta.clamp(0.0, 1.0)
            } else {
                0.0
            };
            node.sin_beta = (1.0 - node.cos_beta * node.cos_beta).sqrt();
            node.perp_radius = if node.cos_beta > 0.0 {
                let mut rp: f64 = 0.0;
                for &i in idx {
                    for e in [segments.a(i), segments.b(i)] {
                        let v = [e[0] - c[0], e[1] - c[1], e[2] - c[2]];
                        let va = v[0] * axis[0] + v[1] * axis[1] + v[2] * axis[2];
                        rp = rp.max((v[0] * v[0] + v[1] * v[1] + v[2] * v[2] - va * va).max(0.0));
                    }
                }
                rp.sqrt()
            } else {
                node.radius
            };
        });
        let raw_moments = compute_moments(&tables, &nodes, &order, segments);
        let moments = scaled_moments(&tables, &raw_moments);
        let raw_moments = super::dual::m2l_moments(&tables, raw_moments);
        let (moment_rows, moment_stride) = super::dual::moment_rows(&tables, &raw_moments);
        // Per-segment cores (core growth): the regularization bound uses the largest radius.
        let reg = match (core, core.radius()) {
            (CoreModel::LambOseen { .. }, Some(rc)) => Reg::LambOseen(segments.max_core_radius(rc)),
            (CoreModel::Vatistas { .. }, Some(rc)) => Reg::Vatistas(segments.max_core_radius(rc)),
            (CoreModel::Scully { .. }, Some(rc)) => Reg::Scully(segments.max_core_radius(rc)),
            _ => Reg::None,
        };
        let prep = Prepared::from_order(segments, core, Some(&order), true);
        let prep32 = if params.tolerance >= F32_NEAR_MIN_TOLERANCE && !matches!(reg, Reg::None) {
            Some(PairedF32::from_order(segments, core, &order, true))
        } else {
            None
        };
        Self {
            tables,
            theta,
            reg,
            reg_sup: reg.bound(0.0),
            tolerance: params.tolerance,
            nodes,
            moments,
            raw_moments,
            moment_rows,
            moment_stride,
            prep,
            prep32,
        }
    }
}

pub(super) fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

pub(super) fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// Bisection of `order` into a binary tree (preorder numbering): a node holding several
/// direction classes splits at the first class boundary, a single-class node at the median
/// midpoint along its longest axis, down to `leaf` segments.
fn split(
    nodes: &mut Vec<Node>,
    order: &mut [usize],
    mid: &[[f64; 3]],
    class: &[usize],
    leaf: usize,
) {
    // Iterative with an explicit stack to avoid deep recursion on degenerate input.
    let mut stack = vec![(0, order.len(), usize::MAX, 0usize)];
    while let Some((s, e, parent, slot)) = stack.pop() {
        let me = nodes.len();
        nodes.push(Node {
            center: [0.0; 3],
            radius: 0.0,
            strength: 0.0,
            axis: [0.0; 3],
            cos_beta: 0.0,
            sin_beta: 1.0,
            perp_radius: 0.0,
            range: s..e,
            children: None,
        });
        if parent != usize::MAX {
            let ch = nodes[parent].children.get_or_insert([0, 0]);
            ch[slot] = me;
        }
        let n = e - s;
        let c0 = class[order[s]];
        let h = if class[order[e - 1]] != c0 {
            order[s..e].partition_point(|&i| class[i] == c0)
        } else {
            if n <= leaf {
                continue;
            }
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for &i in &order[s..e] {
                for d in 0..3 {
                    lo[d] = lo[d].min(mid[i][d]);
                    hi[d] = hi[d].max(mid[i][d]);
                }
            }
            let mut axis = 0;
            for d in 1..3 {
                if hi[d] - lo[d] > hi[axis] - lo[axis] {
                    axis = d;
                }
            }
            // Coincident midpoints: splitting would create co-located nodes whose error
            // budgets add up without any gain in separation, so keep them as one leaf.
            if !(hi[axis] - lo[axis] > 0.0) {
                continue;
            }
            let h = n / 2;
            order[s..e].select_nth_unstable_by(h, |&i, &j| mid[i][axis].total_cmp(&mid[j][axis]));
            h
        };
        // Push the second child first so the first is numbered (and visited) first.
        stack.push((s + h, e, me, 1));
        stack.push((s, s + h, me, 0));
    }
}

/// Moments of every node: leaves from their segments, internal nodes by M2M from children.
fn compute_moments(t: &Tables, nodes: &[Node], order: &[usize], segs: &Segments) -> Vec<[f64; 3]> {
    let n_m = t.n_m;
    let mut m = vec![[0.0; 3]; n_m * nodes.len()];
    let gl = gauss_legendre01(t.p / 2 + 1);
    let p = t.p;
    // Leaves in parallel, straight from their segments (each leaf owns its slice of `m`).
    m.par_chunks_mut(n_m)
        .zip(nodes.par_iter())
        .for_each(|(mine, node)| {
            if node.children.is_some() {
                return;
            }
            let c = node.center;
            let mut pw = [[0.0; 3]; MAX_ORDER + 1];
            for &i in &order[node.range.clone()] {
                let a = segs.a(i);
                let b = segs.b(i);
                let r0 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let g = segs.gamma[i];
                for &(tq, wq) in &gl {
                    let d = [
                        a[0] + tq * r0[0] - c[0],
                        a[1] + tq * r0[1] - c[1],
                        a[2] + tq * r0[2] - c[2],
                    ];
                    pw[0] = [1.0; 3];
                    for j in 1..=p {
                        for e in 0..3 {
                            pw[j][e] = pw[j - 1][e] * d[e];
                        }
                    }
                    let s = g * wq;
                    let v = [s * r0[0], s * r0[1], s * r0[2]];
                    for (mk, k) in mine.iter_mut().zip(&t.k[..n_m]) {
                        let f = pw[k[0]][0] * pw[k[1]][1] * pw[k[2]][2];
                        mk[0] += f * v[0];
                        mk[1] += f * v[1];
                        mk[2] += f * v[2];
                    }
                }
            }
        });
    // Internal nodes by M2M, serially: nodes are in preorder, so children (larger indices)
    // are done before their parent when going backwards.
    let mut pw = vec![[0.0; 3]; p + 1];
    for ni in (0..nodes.len()).rev() {
        let node = &nodes[ni];
        if let Some(ch) = node.children {
            let c = node.center;
            let (head, tail) = m.split_at_mut((ni + 1) * n_m);
            let mine = &mut head[ni * n_m..];
            for cj in ch {
                let cc = nodes[cj].center;
                let child = &tail[(cj - ni - 1) * n_m..(cj - ni) * n_m];
                let delta = [cc[0] - c[0], cc[1] - c[1], cc[2] - c[2]];
                m2m(t, child, delta, mine, &mut pw);
            }
        }
    }
    m
}
