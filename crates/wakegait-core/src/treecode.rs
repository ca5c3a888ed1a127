//! Fast summation of the straight-segment Biot–Savart kernel (DESIGN.md §6): a Barnes–Hut
//! treecode with Cartesian Taylor expansions of vector (vorticity) moments.
//!
//! # Equations
//!
//! A segment A→B of circulation Γ is the line vorticity ω(y) dV = Γ r0 dt, y = A + t r0,
//! t ∈ [0, 1], r0 = B − A. The singular velocity of a vorticity distribution is
//!
//! u(x) = (1/4π) ∫ ∇ₓφ(x − y) × ω(y) dy,   φ(r) = 1/|r|.
//!
//! For the segments of a tree node with expansion centre c (the centre of the node's box),
//! write y = c + d and expand in d (Lindsay & Krasny 2001, *J. Comput. Phys.* 172, 879, §3):
//!
//! φ(R − d) = Σₖ aₖ(R) dᵏ,   aₖ(R) = (1/k!) (−∂_R)ᵏ φ(R),   R = x − c,
//!
//! with multi-indices k = (k₁, k₂, k₃), dᵏ = d₁^k₁ d₂^k₂ d₃^k₃, k! = k₁!k₂!k₃!. Then
//!
//! u(x) = −(1/4π) Σ_{|k|≤p} Σᵢ (kᵢ+1) a_{k+eᵢ}(R) eᵢ × Mₖ,   Mₖ = Σ_segments Γ r0 ∫₀¹ dᵏ dt.
//!
//! The vector moments Mₖ (|k| ≤ p) are computed exactly at the leaves (Gauss–Legendre in t with
//! ⌊p/2⌋+1 points, exact for the degree-p polynomial) and shifted to the parents with the binomial
//! theorem (M2M). So the finite length of every segment is part of the expansion: the order-0
//! term is the vortex element α = Σ Γ(B − A), the higher orders carry its dipole, quadrupole, …
//! moments. The Taylor coefficients follow the recurrence of Lindsay & Krasny (2001) for the
//! regularized kernel, here with zero smoothing (δ = 0):
//!
//! |k| |R|² aₖ − (2|k|−1) Σᵢ Rᵢ a_{k−eᵢ} + (|k|−1) Σᵢ a_{k−2eᵢ} = 0,   a₀ = 1/|R|.
//!
//! # Tree
//!
//! Segments are first separated into three direction classes (the axis of the largest
//! component of B − A), then each class is bisected at the median midpoint along the longest
//! axis down to `leaf_size` segments (coincident midpoints stay in one leaf). A node stores its
//! box centre c (the expansion centre), its radius r_n (largest distance from c to an end point,
//! so the ball contains the whole segments), S = Σ|Γ|ℓ, and the cone (axis, half-angle β)
//! containing its segments' line directions. Targets are grouped spatially in batches of 8
//! (one SIMD vector) with centre c_b and radius r_b.
//!
//! # Acceptance criterion (error-controlled) and near field
//!
//! A node is evaluated by its expansion for a whole batch when, with D_c = |c − c_b| − r_b
//! (smallest target distance from c), θ_e = r_n/D_c and D = D_c − r_n (smallest distance to a
//! segment), all of these hold (see `Tree::accept`):
//!
//! 1. θ_e ≤ θ (default 0.75; the series converges for θ_e < 1);
//! 2. truncation: S (p+2) θ_e^{p+1} / (4π D_c² (1−θ_e)²) ≤ 1.0 · tol · U_ref — the Legendre
//!    bound Σ_{n>p} (n+1) θ_eⁿ of the remainder of the degree-p expansion of ∇(1/r);
//! 3. regularization: the far field is the singular kernel, and for one segment
//!    |u_reg − u_sing| = (1 − g(ρ)) |u_sing| ≤ |Γ| ℓ ρ (1 − g(ρ)) / (4π D³) (because
//!    |cos θ1 − cos θ2| = ∫ ρ²/r³ ds ≤ ℓρ²/D³), so the node's error is at most
//!    S · sup_{ρ≥ρ_min} ρ(1 − g(ρ)) / (4π D³) ≤ 0.03 · tol · U_ref, where ρ_min is a lower
//!    bound of the distance from the batch to the segments' (infinite) lines, from the direction
//!    cone. sup ρ(1 − g) is 0.43 r_c (Lamb–Oseen) or 0.40 r_c (Vatistas) when nothing is known.
//!
//! Otherwise the node is opened; the segments of opened leaves are summed directly with the
//! regularized SIMD kernel of [`crate::biot_savart`].
//!
//! Criterion 3 is what the regularization costs: the core models regularize on the distance
//! from the segment's *infinite line*, so a segment changes the velocity at a target near the
//! extension of its line even from far away (by up to ~0.4 r_c/D times its far field). In a
//! wake sheet every target lies near the lines of its own row and column of the lattice, so
//! those segments stay in the near field out to a distance D ∝ (r_c S/(tol U))^{1/3}. With the
//! singular kernel (`CoreModel::None`) only criteria 1–2 apply and the tree is 2–3× cheaper.
//!
//! # Accuracy contract
//!
//! `tolerance` bounds the error in the max norm relative to the largest velocity:
//!
//! max_targets |u_tree − u_direct| ≤ tolerance · max_targets |u_direct|.
//!
//! U_ref is a lower bound of max |u_direct|, raised in two deterministic rounds: first the
//! exact maximum over 64 sampled targets; then every 8th batch is evaluated with that scale and
//! U_ref becomes max(U_ref, max |u_tree|/(1 + tol)) over those batches, which is used for all
//! other batches. The per-node estimates are conservative but their sum over the far nodes is
//! not bounded, so the contract is a calibrated heuristic, not a theorem: on random segment
//! clouds and the flapping-wake sheet (tests/treecode.rs, `calibration_table`) the measured
//! error stays 3–50× below the tolerance for 1e-2 ≥ tol ≥ 1e-6. The order p is chosen from the
//! tolerance for speed (3, 4, 5, 7, 9 for tol ≥ 1e-3, 1e-5, 1e-7, 1e-9, below) and is also the
//! lowest order accepted (order 2 at tol 1e-6 gave 1.9× the tolerance: with fewer terms the
//! per-node estimates add up); `order` (higher) and `theta` can be set explicitly.
//!
//! # Cost and determinism
//!
//! Building the tree is O(N log N) (serial); evaluation is O(M log N) for M targets (parallel
//! over batches with rayon), plus the near field, which is constant per target for a fixed
//! segment density. The result for each target is a fixed-order sum (far nodes in traversal
//! order, then near segments in tree order) that depends on the batches and the tree only, never
//! on the number of threads (bitwise).
//!
//! References: Barnes & Hut (1986), *Nature* 324, 446; Lindsay & Krasny (2001), *J. Comput.
//! Phys.* 172, 879 (Cartesian Taylor treecode for vortex sheets); DESIGN.md §6.
//!
//! Units: positions \[m\], circulation [m²/s], velocity \[m/s\].

use crate::biot_savart::{self, CoreModel, LANES, Points, Prepared, Segments, TargetLanes};
use rayon::prelude::*;
use std::ops::Range;

const FOUR_PI: f64 = 4.0 * std::f64::consts::PI;
/// Highest expansion order supported.
pub const MAX_ORDER: usize = 12;

/// Parameters of the treecode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TreecodeParams {
    /// Requested accuracy, dimensionless: max |u_tree − u_direct| ≤ tolerance · max |u_direct|
    /// over the targets (see the module docs). Default 1e-4. Values that are not finite or
    /// below 1e-12 make the treecode fall back to direct summation.
    pub tolerance: f64,
    /// Largest number of segments in a leaf. Default 32; values < 1 are taken as 1.
    pub leaf_size: usize,
    /// Taylor expansion order p; `None` = chosen from `tolerance` (3, 4, 5, 7, 9 for
    /// tolerance ≥ 1e-3, 1e-5, 1e-7, 1e-9, below). An explicit order is raised to that value if
    /// lower (with fewer terms the per-node error estimates add up beyond the tolerance: order 2
    /// gave 1.9× the tolerance at 1e-6) and capped at [`MAX_ORDER`].
    pub order: Option<usize>,
    /// Largest opening ratio θ ∈ (0, 1) (node radius / distance from the node centre) at which
    /// an expansion may be used; `None` = 0.75. The error criteria usually bind first.
    pub theta: Option<f64>,
}

impl Default for TreecodeParams {
    fn default() -> Self {
        Self {
            tolerance: 1e-4,
            leaf_size: 32,
            order: None,
            theta: None,
        }
    }
}

impl TreecodeParams {
    /// Params with the given tolerance and defaults otherwise.
    pub fn with_tolerance(tolerance: f64) -> Self {
        Self {
            tolerance,
            ..Self::default()
        }
    }

    /// (order p, θ) actually used: explicit values (order at least the table's), else the
    /// calibrated table.
    pub fn order_and_theta(&self) -> (usize, f64) {
        let (p, theta) = auto_order_theta(self.tolerance);
        let p = self.order.unwrap_or(p).max(p).min(MAX_ORDER);
        let theta = match self.theta {
            Some(t) if t.is_finite() && t > 0.0 && t < 1.0 => t,
            _ => theta,
        };
        (p, theta)
    }
}

/// (p, θ) for a tolerance: the cheapest order measured on the wake sheet (benches/kernels.rs);
/// the accuracy itself is controlled by the error estimates of [`Tree::accept`], θ only caps
/// the opening ratio.
fn auto_order_theta(tol: f64) -> (usize, f64) {
    const TABLE: [(f64, usize); 4] = [(1e-3, 3), (1e-5, 4), (1e-7, 5), (1e-9, 7)];
    for &(t, p) in &TABLE {
        if tol >= t {
            return (p, DEFAULT_THETA);
        }
    }
    (9, DEFAULT_THETA)
}

/// Default cap on the opening ratio r_n/|x − c| (the Taylor series converges for ratios < 1).
const DEFAULT_THETA: f64 = 0.75;

/// How to sum the Biot–Savart kernel over all segments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Summation {
    /// Direct O(N·M) summation ([`biot_savart::induced_velocity`]).
    Direct,
    /// Treecode with the given parameters.
    Treecode(TreecodeParams),
    /// Direct below `min_interactions` = n_segments · n_targets, treecode above.
    Auto {
        /// Threshold on n_segments · n_targets (dimensionless).
        min_interactions: f64,
        /// Treecode parameters above the threshold.
        tree: TreecodeParams,
    },
}

/// Interaction count n_segments · n_targets above which the treecode (default parameters) beats
/// the direct sum: measured on a wake moving itself (benches/kernels.rs, 2 threads, AVX-512),
/// break-even near 8e6 (4009 segments × 2005 targets: direct and tree both 12 ms); the tree
/// wins 1.2× at 3.2e7 and 2.7× at 5.1e8 (32035 × 16018).
pub const AUTO_MIN_INTERACTIONS: f64 = 1e7;

impl Default for Summation {
    fn default() -> Self {
        Summation::Auto {
            min_interactions: AUTO_MIN_INTERACTIONS,
            tree: TreecodeParams::default(),
        }
    }
}

impl Summation {
    /// Treecode parameters if a sum of `n_segments` × `n_targets` interactions is to use the
    /// treecode, `None` for direct summation. `auto_scale` multiplies the `Auto` threshold (1
    /// for the f64 direct kernel; a faster direct kernel moves the break-even up).
    pub fn tree_for(
        &self,
        n_segments: usize,
        n_targets: usize,
        auto_scale: f64,
    ) -> Option<TreecodeParams> {
        match *self {
            Summation::Direct => None,
            Summation::Treecode(p) => Some(p),
            Summation::Auto {
                min_interactions,
                tree,
            } => {
                let n = n_segments as f64 * n_targets as f64;
                (n >= min_interactions * auto_scale).then_some(tree)
            }
        }
    }
}

/// Velocity \[m/s\] at every target induced by all segments with the chosen summation;
/// `out` has `targets.len()` entries and is overwritten. Parallel over targets with rayon's
/// current pool; results do not depend on the number of threads.
pub fn induced_velocity_summed(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    summation: &Summation,
    out: &mut [[f64; 3]],
) {
    match summation.tree_for(segments.len(), targets.len(), 1.0) {
        Some(p) => {
            induced_velocity_treecode(segments, targets, core, &p, out);
        }
        None => biot_savart::induced_velocity(segments, targets, core, out),
    }
}

/// Work counters of one treecode evaluation (for benchmarks and tests).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TreecodeStats {
    /// Expansion order p used.
    pub order: usize,
    /// Opening ratio θ used.
    pub theta: f64,
    /// Number of tree nodes.
    pub nodes: usize,
    /// U_ref \[m/s\]: the velocity scale of the error budget of the second round (a lower bound
    /// of max |u_direct|, see the module docs).
    pub velocity_scale: f64,
    /// Target–node far-field expansion evaluations.
    pub far_evaluations: usize,
    /// Target–segment direct (near-field) interactions.
    pub near_interactions: usize,
}

/// Treecode summation with explicit parameters, returning its work counters; `out` as in
/// [`induced_velocity_summed`]. Falls back to direct summation (counters of a direct sum) when
/// `params.tolerance` is not finite or below 1e-12.
pub fn induced_velocity_treecode(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    params: &TreecodeParams,
    out: &mut [[f64; 3]],
) -> TreecodeStats {
    if params.tolerance.is_finite() && params.tolerance >= 1e-12 {
        Tree::build(segments, core, params).evaluate(targets, out)
    } else {
        biot_savart::induced_velocity(segments, targets, core, out);
        TreecodeStats {
            near_interactions: segments.len() * targets.len(),
            ..TreecodeStats::default()
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Multi-index tables
// ---------------------------------------------------------------------------------------------

/// Multi-indices |k| ≤ p + 1 ordered by total degree, with the recurrence's neighbours.
#[derive(Debug, Clone)]
struct Tables {
    /// Expansion order p.
    p: usize,
    /// Number of moments (|k| ≤ p) = C(p+3, 3).
    n_m: usize,
    /// Number of coefficients aₖ (|k| ≤ p+1) = C(p+4, 3); row n_a of the scratch is zero.
    n_a: usize,
    /// The multi-indices, len n_a.
    k: Vec<[usize; 3]>,
    /// For each k (|k| ≥ 1): (2n−1)/n and (n−1)/n, n = |k|.
    c1: Vec<f64>,
    c2: Vec<f64>,
    /// Index of k − eᵢ (or n_a) and k − 2eᵢ (or n_a).
    m1: Vec<[usize; 3]>,
    m2: Vec<[usize; 3]>,
    /// For each moment k: index of k + eᵢ.
    up: Vec<[usize; 3]>,
    /// Index of multi-index (k₁, k₂, k₃) at (k₁·dim + k₂)·dim + k₃, dim = p + 2.
    lookup: Vec<usize>,
    dim: usize,
}

impl Tables {
    fn new(p: usize) -> Self {
        let q = p + 1;
        let mut k = Vec::new();
        for n in 0..=q {
            for k1 in (0..=n).rev() {
                for k2 in (0..=n - k1).rev() {
                    k.push([k1, k2, n - k1 - k2]);
                }
            }
        }
        let n_a = k.len();
        let n_m = k.iter().filter(|m| m.iter().sum::<usize>() <= p).count();
        let dim = q + 1;
        let mut lookup = vec![usize::MAX; dim * dim * dim];
        for (i, m) in k.iter().enumerate() {
            lookup[(m[0] * dim + m[1]) * dim + m[2]] = i;
        }
        let find = |m: [isize; 3]| -> usize {
            if m.iter().any(|&v| v < 0) {
                return n_a;
            }
            let m = m.map(|v| v as usize);
            if m.iter().sum::<usize>() > q {
                return n_a;
            }
            lookup[(m[0] * dim + m[1]) * dim + m[2]]
        };
        let mut c1 = vec![0.0; n_a];
        let mut c2 = vec![0.0; n_a];
        let mut m1 = vec![[n_a; 3]; n_a];
        let mut m2 = vec![[n_a; 3]; n_a];
        let mut up = vec![[n_a; 3]; n_m];
        for (i, m) in k.iter().enumerate() {
            let n = m.iter().sum::<usize>() as f64;
            let mi = m.map(|v| v as isize);
            if n > 0.0 {
                c1[i] = (2.0 * n - 1.0) / n;
                c2[i] = (n - 1.0) / n;
            }
            for d in 0..3 {
                let mut a = mi;
                a[d] -= 1;
                m1[i][d] = find(a);
                a[d] -= 1;
                m2[i][d] = find(a);
                if i < n_m {
                    let mut b = mi;
                    b[d] += 1;
                    up[i][d] = find(b);
                }
            }
        }
        Self {
            p,
            n_m,
            n_a,
            k,
            c1,
            c2,
            m1,
            m2,
            up,
            lookup,
            dim,
        }
    }
}

/// Gauss–Legendre nodes and weights on [0, 1] (Newton iteration on P_n, n ≥ 1).
fn gauss_legendre01(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for j in 2..=n {
                let jf = j as f64;
                let p2 = ((2.0 * jf - 1.0) * x * p1 - (jf - 1.0) * p0) / jf;
                p0 = p1;
                p1 = p2;
            }
            // p1 = P_n(x), p0 = P_{n−1}(x).
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push((0.5 * (1.0 - x), 0.5 * w));
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Tree
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Clone)]
struct Node {
    /// Expansion centre c (box centre) \[m\].
    center: [f64; 3],
    /// Largest distance from c to an end point of the node's segments \[m\].
    radius: f64,
    /// Σ |Γ| ℓ over the node's segments [m³/s].
    strength: f64,
    /// Unit axis of the cone containing the node's segment lines (undirected).
    axis: [f64; 3],
    /// cos and sin of the cone's half-angle β (cos β = 0: any direction).
    cos_beta: f64,
    sin_beta: f64,
    /// Segments range in tree order.
    range: Range<usize>,
    /// Children node indices (both or none).
    children: Option<[usize; 2]>,
}

/// How the far-field error of a node is bounded (see [`Tree::accept`]).
#[derive(Debug, Clone, Copy)]
enum Reg {
    None,
    LambOseen(f64),
    Vatistas(f64),
}

impl Reg {
    /// sup over ρ ≥ ρ_min of ρ·(1 − g(ρ)) \[m\], the bound of the singular-vs-regularized
    /// difference of one segment: |u_reg − u_sing| ≤ |Γ| ℓ/(4π D³) · ρ (1 − g(ρ)), because
    /// |cos θ1 − cos θ2| = ∫ ρ²/r³ ds ≤ ℓ ρ²/D³ (D = distance from the segment).
    fn bound(self, rho_min: f64) -> f64 {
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
        }
    }
}

/// Truncation-error estimate allowed per far-field interaction, in units of tolerance·U_ref.
/// The estimate uses Σ|Γ|ℓ and is pessimistic for one node, but the far nodes of a target add
/// up: 2 left errors up to 0.6·tolerance (order 5, tol 1e-6) and above the tolerance for order 3
/// at 1e-6; 1 keeps them ≤ 0.36·tolerance for every order and leaf size tried
/// (`calibration_table` in tests/treecode.rs).
const TRUNC_BUDGET: f64 = 1.0;
/// Regularization-error bound allowed per far-field interaction, in units of tolerance·U_ref.
/// The bound is nearly attained for targets close to a far segment's line, and the far nodes
/// along that line add up coherently, hence a small share per node (1 gave errors of
/// 1.3·tolerance on the wake sheet, 0.1 up to 0.4·tolerance, 0.03 ≤ 0.25·tolerance).
const REG_BUDGET: f64 = 0.03;
/// Number of targets sampled (exactly, by direct summation) for the first velocity scale.
const N_SAMPLE: usize = 64;
/// One target batch in this many is evaluated first to raise the velocity scale U_ref.
const ROUND0_STRIDE: usize = 8;

/// A source tree with moments, ready to evaluate velocities at targets.
struct Tree {
    tables: Tables,
    theta: f64,
    reg: Reg,
    tolerance: f64,
    nodes: Vec<Node>,
    /// Scaled moments of each node (see [`scaled_moments`]), n_m per node, in [`Tables`]
    /// order [m³/s · mᵏ].
    moments: Vec<[f64; 6]>,
    prep: Prepared,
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
    fn build(segments: &Segments, core: CoreModel, params: &TreecodeParams) -> Self {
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
        });
        let moments = scaled_moments(&tables, &compute_moments(&tables, &nodes, &order, segments));
        // Per-segment cores (core growth): the regularization bound uses the largest radius.
        let reg = match (core, core.radius()) {
            (CoreModel::LambOseen { .. }, Some(rc)) => Reg::LambOseen(segments.max_core_radius(rc)),
            (CoreModel::Vatistas { .. }, Some(rc)) => Reg::Vatistas(segments.max_core_radius(rc)),
            _ => Reg::None,
        };
        let prep = Prepared::from_order(segments, core, Some(&order), true);
        Self {
            tables,
            theta,
            reg,
            tolerance: params.tolerance,
            nodes,
            moments,
            prep,
        }
    }

    /// Lower bound of max |u_direct| over the targets: the exact (direct) maximum over an
    /// evenly spaced sample of [`N_SAMPLE`] targets \[m/s\].
    fn velocity_scale(&self, targets: &Points) -> f64 {
        let m = targets.len();
        let ns = m.min(N_SAMPLE);
        let all = 0..self.prep.len();
        let mut umax: f64 = 0.0;
        let mut j = 0;
        while j < ns {
            let mut p = [[0.0; LANES]; 3];
            let cnt = (ns - j).min(LANES);
            for l in 0..LANES {
                let t = ((j + l.min(cnt - 1)) * m) / ns;
                p[0][l] = targets.x[t];
                p[1][l] = targets.y[t];
                p[2][l] = targets.z[t];
            }
            let mut acc = [[0.0; LANES]; 3];
            self.prep
                .accumulate(std::slice::from_ref(&all), &p, &mut acc);
            for l in 0..cnt {
                let u = (acc[0][l].powi(2) + acc[1][l].powi(2) + acc[2][l].powi(2)).sqrt();
                if u.is_finite() {
                    umax = umax.max(u);
                }
            }
            j += cnt;
        }
        umax
    }

    fn evaluate(&self, targets: &Points, out: &mut [[f64; 3]]) -> TreecodeStats {
        targets.assert_consistent();
        assert_eq!(
            out.len(),
            targets.len(),
            "out must have one entry per target"
        );
        let mut stats = TreecodeStats {
            order: self.tables.p,
            theta: self.theta,
            nodes: self.nodes.len(),
            ..TreecodeStats::default()
        };
        if targets.is_empty() {
            return stats;
        }
        // Two deterministic rounds: every ROUND0_STRIDE-th batch (spread over the targets, as
        // batches are in spatial order) with the sampled scale, then the others with the scale
        // raised to what round 0 found: max |u_direct| ≥ |u_tree| / (1 + tolerance).
        let batches = target_batches(targets);
        let sampled = self.velocity_scale(targets);
        let run = |round0: bool, u_ref: f64| {
            let scale = self.tolerance * u_ref;
            let eps = (TRUNC_BUDGET * scale, REG_BUDGET * scale);
            batches
                .par_iter()
                .enumerate()
                .map_init(
                    || Scratch::new(&self.tables),
                    |scratch, (i, b)| {
                        if (i % ROUND0_STRIDE == 0) == round0 {
                            Some(self.evaluate_batch(targets, b, eps, scratch))
                        } else {
                            None
                        }
                    },
                )
                .collect::<Vec<_>>()
        };
        let first = run(true, sampled);
        let mut u_ref = sampled;
        for (b, r) in batches.iter().zip(&first) {
            if let Some((acc, _, _)) = r {
                for l in 0..b.idx.len() {
                    let u = (acc[0][l].powi(2) + acc[1][l].powi(2) + acc[2][l].powi(2)).sqrt();
                    if u.is_finite() {
                        u_ref = u_ref.max(u / (1.0 + self.tolerance));
                    }
                }
            }
        }
        stats.velocity_scale = u_ref;
        let second = run(false, u_ref);
        let results: Vec<(TargetLanes, usize, usize)> = first
            .into_iter()
            .zip(second)
            .map(|(a, b)| a.or(b).unwrap_or(([[0.0; LANES]; 3], 0, 0)))
            .collect();
        for (b, (acc, n_far, n_near)) in batches.iter().zip(results.iter()) {
            for (l, &t) in b.idx.iter().enumerate() {
                out[t] = [acc[0][l], acc[1][l], acc[2][l]];
            }
            stats.far_evaluations += n_far * b.idx.len();
            stats.near_interactions += n_near * b.idx.len();
        }
        stats
    }

    /// Acceptance test of node `node` for batch `b` with absolute error budget `eps` \[m/s\]:
    /// * r_n ≤ θ·D_c, D_c = |c_n − c_b| − r_b (every target at least r_n/θ from the centre);
    /// * truncation estimate S (p+2) θ_e^{p+1} / (4π D_c² (1 − θ_e)²) ≤ eps, θ_e = r_n/D_c,
    ///   S = Σ|Γ|ℓ (Legendre bound of the remainder of the degree-p expansion of ∇(1/r));
    /// * regularization bound S · sup_{ρ≥ρ_min} ρ(1 − g(ρ)) / (4π D³) ≤ eps, D = D_c − r_n,
    ///   with ρ_min ≥ D_c sin(φ − β − asin(r_b/|c_n − c_b|)) − r_n the smallest distance from a
    ///   target to a segment line (φ: angle between c_b − c_n and the node's direction cone of
    ///   half-angle β).
    fn accept(&self, node: &Node, b: &Batch, eps: (f64, f64)) -> bool {
        let (eps, eps_r) = eps;
        let w = [
            b.center[0] - node.center[0],
            b.center[1] - node.center[1],
            b.center[2] - node.center[2],
        ];
        let d = norm(w);
        let dc = d - b.radius;
        if !(node.radius <= self.theta * dc) {
            return false;
        }
        let te = node.radius / dc;
        let p = self.tables.p as i32;
        let s = node.strength;
        let trunc =
            s * f64::from(p + 2) * te.powi(p + 1) / (FOUR_PI * dc * dc * (1.0 - te).powi(2));
        if !(trunc <= eps) {
            return false;
        }
        if let Reg::None = self.reg {
            return true;
        }
        let dmin = dc - node.radius;
        let scale = s / (FOUR_PI * dmin * dmin * dmin);
        // Cheap test first: the bound without any direction information.
        if scale * self.reg.bound(0.0) <= eps_r {
            return true;
        }
        if node.cos_beta <= 0.0 || !(d > 0.0) {
            return false;
        }
        // ρ_min from the cone: sin(φ − (β + γ)) by angle-sum identities, sin γ = r_b/d.
        let cphi =
            ((w[0] * node.axis[0] + w[1] * node.axis[1] + w[2] * node.axis[2]).abs() / d).min(1.0);
        let sphi = (1.0 - cphi * cphi).max(0.0).sqrt();
        let (cb, sb) = (node.cos_beta, node.sin_beta);
        let sg = (b.radius / d).min(1.0);
        let cg = (1.0 - sg * sg).max(0.0).sqrt();
        let cbg = cb * cg - sb * sg;
        if cbg <= 0.0 {
            return false;
        }
        let sbg = sb * cg + cb * sg;
        let sin_ang = (sphi * cbg - cphi * sbg).max(0.0);
        let rho_min = (dc * sin_ang - node.radius).max(0.0);
        scale * self.reg.bound(rho_min) <= eps_r
    }

    fn evaluate_batch(
        &self,
        targets: &Points,
        b: &Batch,
        eps: (f64, f64),
        scratch: &mut Scratch,
    ) -> (TargetLanes, usize, usize) {
        let mut p = [[0.0; LANES]; 3];
        for l in 0..LANES {
            let t = b.idx[l.min(b.idx.len() - 1)];
            p[0][l] = targets.x[t];
            p[1][l] = targets.y[t];
            p[2][l] = targets.z[t];
        }
        let mut acc = [[0.0; LANES]; 3];
        if self.nodes.is_empty() {
            return (acc, 0, 0);
        }
        scratch.far.clear();
        scratch.near.clear();
        scratch.stack.clear();
        scratch.stack.push(0);
        while let Some(ni) = scratch.stack.pop() {
            let node = &self.nodes[ni];
            if self.accept(node, b, eps) {
                scratch.far.push(ni);
            } else if let Some([c0, c1]) = node.children {
                scratch.stack.push(c1);
                scratch.stack.push(c0);
            } else {
                match scratch.near.last_mut() {
                    Some(last) if last.end == node.range.start => last.end = node.range.end,
                    _ => scratch.near.push(node.range.clone()),
                }
            }
        }
        let n_far = scratch.far.len();
        let n_near = scratch.near.iter().map(|r| r.len()).sum::<usize>();
        far_field(self, &scratch.far, &p, &mut acc, &mut scratch.a);
        self.prep.accumulate(&scratch.near, &p, &mut acc);
        (acc, n_far, n_near)
    }
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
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

/// Adds to `parent` the child moments shifted by δ = c_child − c_parent:
/// M^p_k = Σ_{j≤k} C(k, j) δ^{k−j} M^c_j.
fn m2m(
    t: &Tables,
    child: &[[f64; 3]],
    delta: [f64; 3],
    parent: &mut [[f64; 3]],
    pw: &mut [[f64; 3]],
) {
    let p = t.p;
    pw[0] = [1.0; 3];
    for j in 1..=p {
        for e in 0..3 {
            pw[j][e] = pw[j - 1][e] * delta[e];
        }
    }
    let mut choose = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
    for n in 0..=p {
        choose[n][0] = 1.0;
        for k in 1..=n {
            choose[n][k] = choose[n][k - 1] * (n + 1 - k) as f64 / k as f64;
        }
    }
    let binom = |n: usize, k: usize| choose[n][k];
    let (dim, lookup) = (t.dim, &t.lookup);
    for (ki, k) in t.k[..t.n_m].iter().enumerate() {
        let mut acc = [0.0; 3];
        for j0 in 0..=k[0] {
            let f0 = binom(k[0], j0) * pw[k[0] - j0][0];
            for j1 in 0..=k[1] {
                let f1 = f0 * binom(k[1], j1) * pw[k[1] - j1][1];
                for j2 in 0..=k[2] {
                    let f = f1 * binom(k[2], j2) * pw[k[2] - j2][2];
                    let mj = &child[lookup[(j0 * dim + j1) * dim + j2]];
                    acc[0] += f * mj[0];
                    acc[1] += f * mj[1];
                    acc[2] += f * mj[2];
                }
            }
        }
        for e in 0..3 {
            parent[ki][e] += acc[e];
        }
    }
}

/// A batch of up to [`LANES`] targets.
struct Batch {
    idx: Vec<usize>,
    center: [f64; 3],
    radius: f64,
}

/// Groups the targets spatially (median bisection into runs of [`LANES`]).
fn target_batches(targets: &Points) -> Vec<Batch> {
    let n = targets.len();
    let pt = |i: usize| targets.get(i);
    let mut order: Vec<usize> = (0..n).collect();
    let mut leaves = Vec::new();
    let mut stack = vec![(0usize, n)];
    while let Some((s, e)) = stack.pop() {
        let m = e - s;
        if m <= LANES {
            leaves.push((s, e));
            continue;
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for &i in &order[s..e] {
            let q = pt(i);
            for d in 0..3 {
                lo[d] = lo[d].min(q[d]);
                hi[d] = hi[d].max(q[d]);
            }
        }
        let mut axis = 0;
        for d in 1..3 {
            if hi[d] - lo[d] > hi[axis] - lo[axis] {
                axis = d;
            }
        }
        // Split at a multiple of LANES so that batches are full.
        let h = (m / 2).div_ceil(LANES) * LANES;
        let h = h.min(m - 1);
        order[s..e].select_nth_unstable_by(h, |&i, &j| pt(i)[axis].total_cmp(&pt(j)[axis]));
        stack.push((s + h, e));
        stack.push((s, s + h));
    }
    leaves.sort_unstable();
    leaves
        .into_iter()
        .map(|(s, e)| {
            let idx = order[s..e].to_vec();
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for &i in &idx {
                let q = pt(i);
                for d in 0..3 {
                    lo[d] = lo[d].min(q[d]);
                    hi[d] = hi[d].max(q[d]);
                }
            }
            let c = [
                0.5 * (lo[0] + hi[0]),
                0.5 * (lo[1] + hi[1]),
                0.5 * (lo[2] + hi[2]),
            ];
            let r = idx
                .iter()
                .map(|&i| dist2(pt(i), c))
                .fold(0.0, f64::max)
                .sqrt();
            Batch {
                idx,
                center: c,
                radius: r,
            }
        })
        .collect()
}

/// Per-thread scratch space of the traversal.
struct Scratch {
    /// Taylor coefficients aₖ for the 8 lanes, n_a + 1 rows (the last is zero).
    a: Vec<[f64; LANES]>,
    far: Vec<usize>,
    near: Vec<Range<usize>>,
    stack: Vec<usize>,
}

impl Scratch {
    fn new(t: &Tables) -> Self {
        Self {
            a: vec![[0.0; LANES]; t.n_a + 1],
            far: Vec::new(),
            near: Vec::new(),
            stack: Vec::new(),
        }
    }
}

/// Adds the far-field velocity of the nodes `far` at the targets `p` to `acc`.
fn far_field(
    tree: &Tree,
    far: &[usize],
    p: &TargetLanes,
    acc: &mut TargetLanes,
    a: &mut [[f64; LANES]],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if biot_savart::has_avx512() {
            // SAFETY: AVX-512F is available (checked at run time just above).
            unsafe { far_field_avx512(tree, far, p, acc, a) };
            return;
        }
    }
    far_field_generic::<false>(tree, far, p, acc, a);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
/// # Safety
/// The CPU must support AVX-512F.
unsafe fn far_field_avx512(
    tree: &Tree,
    far: &[usize],
    p: &TargetLanes,
    acc: &mut TargetLanes,
    a: &mut [[f64; LANES]],
) {
    far_field_generic::<true>(tree, far, p, acc, a);
}

/// a·b + c, fused when the target has FMA (`F`), else plain.
#[inline(always)]
fn fma<const F: bool>(a: f64, b: f64, c: f64) -> f64 {
    if F { a.mul_add(b, c) } else { a * b + c }
}

/// Lane-array implementation (fixed-length loops the compiler vectorizes, one SIMD vector per
/// 8-lane loop in the AVX-512 instance).
#[inline(always)]
fn far_field_generic<const F: bool>(
    tree: &Tree,
    far: &[usize],
    p: &TargetLanes,
    acc: &mut TargetLanes,
    a: &mut [[f64; LANES]],
) {
    let t = &tree.tables;
    let n_a = t.n_a;
    assert!(a.len() == n_a + 1);
    a[n_a] = [0.0; LANES];
    for &ni in far {
        let node = &tree.nodes[ni];
        let c = node.center;
        let mut rx = [0.0; LANES];
        let mut ry = [0.0; LANES];
        let mut rz = [0.0; LANES];
        let mut inv_r2 = [0.0; LANES];
        for l in 0..LANES {
            rx[l] = p[0][l] - c[0];
            ry[l] = p[1][l] - c[1];
            rz[l] = p[2][l] - c[2];
            let r2 = fma::<F>(rx[l], rx[l], fma::<F>(ry[l], ry[l], rz[l] * rz[l]));
            inv_r2[l] = 1.0 / r2;
            a[0][l] = inv_r2[l].sqrt();
        }
        // Recurrence for a_k, rows in order of total degree.
        for i in 1..n_a {
            let [x1, y1, z1] = t.m1[i];
            let [x2, y2, z2] = t.m2[i];
            let (c1, c2) = (t.c1[i], t.c2[i]);
            let (ax1, ay1, az1) = (a[x1], a[y1], a[z1]);
            let (ax2, ay2, az2) = (a[x2], a[y2], a[z2]);
            let row = &mut a[i];
            for l in 0..LANES {
                let s1 = fma::<F>(rx[l], ax1[l], fma::<F>(ry[l], ay1[l], rz[l] * az1[l]));
                let s2 = ax2[l] + ay2[l] + az2[l];
                row[l] = inv_r2[l] * fma::<F>(c1, s1, -(c2 * s2));
            }
        }
        // Contraction with the scaled moments W (see `scaled_moments`).
        let w = &tree.moments[ni * t.n_m..(ni + 1) * t.n_m];
        let mut v = [[0.0; LANES]; 6];
        for (ki, wk) in w.iter().enumerate() {
            let [ux, uy, uz] = t.up[ki];
            let (bx, by, bz) = (&a[ux], &a[uy], &a[uz]);
            for l in 0..LANES {
                v[0][l] = fma::<F>(by[l], wk[0], v[0][l]);
                v[1][l] = fma::<F>(bz[l], wk[1], v[1][l]);
                v[2][l] = fma::<F>(bz[l], wk[2], v[2][l]);
                v[3][l] = fma::<F>(bx[l], wk[3], v[3][l]);
                v[4][l] = fma::<F>(bx[l], wk[4], v[4][l]);
                v[5][l] = fma::<F>(by[l], wk[5], v[5][l]);
            }
        }
        for l in 0..LANES {
            acc[0][l] -= (v[0][l] - v[1][l]) * (1.0 / FOUR_PI);
            acc[1][l] -= (v[2][l] - v[3][l]) * (1.0 / FOUR_PI);
            acc[2][l] -= (v[4][l] - v[5][l]) * (1.0 / FOUR_PI);
        }
    }
}

/// The moments pre-multiplied for the contraction: for each k,
/// W = [(k_y+1)M_z, (k_z+1)M_y, (k_z+1)M_x, (k_x+1)M_z, (k_x+1)M_y, (k_y+1)M_x], so that
/// Σᵢ eᵢ × Vᵢ = (W0·a_{k+e_y} − W1·a_{k+e_z}, W2·a_{k+e_z} − W3·a_{k+e_x}, W4·a_{k+e_x} − W5·a_{k+e_y}).
fn scaled_moments(t: &Tables, m: &[[f64; 3]]) -> Vec<[f64; 6]> {
    m.iter()
        .enumerate()
        .map(|(i, mk)| {
            let k = t.k[i % t.n_m];
            let f = k.map(|v| (v + 1) as f64);
            [
                f[1] * mk[2],
                f[2] * mk[1],
                f[2] * mk[0],
                f[0] * mk[2],
                f[0] * mk[1],
                f[1] * mk[0],
            ]
        })
        .collect()
}

/// Deterministic wake-like benchmark/test geometry: a flapping sheet of vortex rings, the
/// lattice of DESIGN.md §6. `n_span` span stations (n_span − 1 rings per row) across the span
/// b = 0.34 m, `n_rows` rings per strip shed every dt = 2.5 ms at U = 1 m/s (row r at
/// x = −U r dt), heave z = 0.05 m · sin(2π f t) · (|y|/(b/2))^1.5 with f = 2 Hz, ring circulation
/// Γ = 0.1 m²/s · (1 + 0.5 sin(2π f t)) · √(1 − (2y/b)²). Each lattice edge appears once and
/// carries the difference of the two rings it separates (spanwise edges: shed vorticity,
/// streamwise edges: trailing vorticity; outer edges the ring's own Γ), so the segment count is
/// (n_rows + 1)(n_span − 1) + n_rows·n_span.
pub fn wake_sheet_case(n_span: usize, n_rows: usize) -> Segments {
    let b = 0.34;
    let dt = 0.0025;
    let f = 2.0;
    let ns = n_span.max(2);
    let tau = std::f64::consts::TAU;
    let y_of = |s: f64| -0.5 * b + b * s / (ns - 1) as f64;
    let point = |r: usize, s: usize| {
        let t = r as f64 * dt;
        let y = y_of(s as f64);
        let z = 0.05 * (tau * f * t).sin() * (y.abs() / (0.5 * b)).powf(1.5);
        [-t, y, z]
    };
    // Ring (r, s) spans rows r..r+1 and stations s..s+1; outside the lattice Γ = 0.
    let ring = |r: isize, s: isize| -> f64 {
        if r < 0 || s < 0 || r >= n_rows as isize || s >= ns as isize - 1 {
            return 0.0;
        }
        let t = (r as f64 + 0.5) * dt;
        let ym = y_of(s as f64 + 0.5);
        0.1 * (1.0 + 0.5 * (tau * f * t).sin()) * (1.0 - (2.0 * ym / b).powi(2)).max(0.0).sqrt()
    };
    let mut segs = Segments::with_capacity((n_rows + 1) * ns * 2);
    // Ring edges circulate p(r,s) → p(r,s+1) → p(r+1,s+1) → p(r+1,s) → back.
    for r in 0..=n_rows {
        for s in 0..ns - 1 {
            // Spanwise edge on row r, direction +s: ring (r, s) minus ring (r−1, s).
            let (ri, si) = (r as isize, s as isize);
            let g = ring(ri, si) - ring(ri - 1, si);
            segs.push(point(r, s), point(r, s + 1), g);
        }
    }
    for r in 0..n_rows {
        for s in 0..ns {
            // Streamwise edge at station s, direction +r: ring (r, s−1) minus ring (r, s).
            let (ri, si) = (r as isize, s as isize);
            let g = ring(ri, si - 1) - ring(ri, si);
            segs.push(point(r, s), point(r + 1, s), g);
        }
    }
    segs
}

#[cfg(test)]
mod tests {
    //! The portable far-field evaluation must agree with the AVX-512 instance.
    use super::*;
    use crate::biot_savart::kernel_throughput_case;

    #[test]
    fn generic_far_field_matches_vector_instance() {
        let (segs, pts) = kernel_throughput_case(16, 400, 8);
        let tree = Tree::build(&segs, CoreModel::None, &TreecodeParams::default());
        let far: Vec<usize> = (0..tree.nodes.len()).collect();
        let mut p = [[0.0; LANES]; 3];
        for l in 0..LANES {
            // Targets well outside the unit cube so every node's expansion converges.
            p[0][l] = 5.0 + pts.x[l];
            p[1][l] = 4.0 + pts.y[l];
            p[2][l] = -3.0 + pts.z[l];
        }
        let mut a = vec![[0.0; LANES]; tree.tables.n_a + 1];
        let mut fast = [[0.0; LANES]; 3];
        far_field(&tree, &far, &p, &mut fast, &mut a);
        let mut slow = [[0.0; LANES]; 3];
        far_field_generic::<false>(&tree, &far, &p, &mut slow, &mut a);
        for l in 0..LANES {
            let mag = (0..3).map(|d| slow[d][l].abs()).fold(0.0, f64::max);
            for d in 0..3 {
                // FMA vs separate rounding over a few hundred terms: 1e-12 relative.
                assert!(
                    (fast[d][l] - slow[d][l]).abs() <= 1e-12 * mag,
                    "lane {l} comp {d}"
                );
            }
        }
    }
}
