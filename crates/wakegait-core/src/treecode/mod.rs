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
//! containing its segments' line directions, and r_⊥, the largest distance of an end point
//! from the cone's axis line through c. Targets are grouped spatially in batches of 8 (one SIMD
//! vector) with centre c_b and radius r_b; a binary *target tree* over the spatially ordered
//! batches (index halving, each node's ball enclosing its children's balls) groups them further
//! (module `dual`).
//!
//! # Dual traversal and local expansions
//!
//! Each target node T (centre c_T, radius r_T) receives a list of candidate source nodes from
//! its parent and a local expansion (a degree-p Taylor polynomial about c_T):
//!
//! u(c_T + y) = Σ_{|j|≤p} L_j y^j,
//! L_j = −(1/4π) (−1)^{|j|} Σ_{|k|≤p−|j|} C(k+j, j) G_{k+j}(R₀) × M_k,
//! G_m = ((m₁+1) a_{m+e₁}, (m₂+1) a_{m+e₂}, (m₃+1) a_{m+e₃}),  R₀ = c_T − c,
//!
//! (M2L; C(k+j, j) = Π C(kᵢ+jᵢ, jᵢ) = (k+j)!/(k! j!), which `dual` factorizes into
//! (k+j)! G_{k+j} × (M_k/k!) and a factor 1/j! per output, so that each term is a bare cross
//! product), which is exactly the degree-p Taylor polynomial of
//! ∇φ(R₀ + w) in w = y − d, |w| ≤ r_n + r_T (Greengard & Rokhlin 1987 for the scheme;
//! Cartesian form as in Lindsay & Krasny 2001). A candidate whose test 1–3 below passes with
//! the local-expansion truncation (θ_m = (r_n + r_T)/|R₀| ≤ θ and
//! S (p+2) θ_m^{p+1} / (4π |R₀|² (1−θ_m)²) ≤ 0.3 · tol · U_ref, criterion 3 with the ball of T)
//! is translated into T's local expansion (8 source nodes per SIMD vector); otherwise it is
//! opened if it is larger than T, else passed down to T's children. Local expansions are
//! shifted to the children exactly (L2L: L'_i = Σ_{j≥i} C(j, i) δ^{j−i} L_j). At a batch the
//! remaining candidates are, in this order of preference, translated (M2L about the batch
//! centre), evaluated by their expansion at the 8 targets (tests 1–3 below), opened, or summed
//! directly (leaves); then the local polynomial is evaluated at the targets (L2P). The share 0.3
//! of the truncation budget for M2L is calibrated: the local estimate is less pessimistic than
//! the point estimate (with the full budget the grid of `field_treecode`, 155 rows, gave 1.2e-4
//! of its max |u| at tol 1e-4; with 0.3 8.2e-5; without M2L 5.0e-5).
//!
//! # Acceptance criterion (error-controlled) and near field
//!
//! A node is evaluated by its expansion for a whole batch when, with D_c = |c − c_b| − r_b
//! (smallest target distance from c), θ_e = r_n/D_c and D = D_c − r_n (smallest distance to a
//! segment), all of these hold (see `Tree::classify`):
//!
//! 1. θ_e ≤ θ (default 0.75; the series converges for θ_e < 1);
//! 2. truncation: S (p+2) θ_e^{p+1} / (4π D_c² (1−θ_e)²) ≤ 1.0 · tol · U_ref — the Legendre
//!    bound Σ_{n>p} (n+1) θ_eⁿ of the remainder of the degree-p expansion of ∇(1/r);
//! 3. regularization: the far field is the singular kernel, and for one segment
//!    |u_reg − u_sing| = (1 − g(ρ)) |u_sing| ≤ |Γ| ℓ ρ (1 − g(ρ)) / (4π D³) (because
//!    |cos θ1 − cos θ2| = ∫ ρ²/r³ ds ≤ ℓρ²/D³), so the node's error is at most
//!    S · sup_{ρ≥ρ_min} ρ(1 − g(ρ)) / (4π D³) ≤ 0.03 · tol · U_ref, where ρ_min is a lower
//!    bound of the distance from the batch to the segments' (infinite) lines, the larger of
//!    (a) the direction-cone bound D_c sin(φ − β − asin(r_b/|c − c_b|)) − r_n (φ: angle of
//!    c_b − c to the cone axis a) and (b) the line-offset bound
//!    |w_⊥| − r_b − r_⊥ − 2 sin(β/2) (|w| + r_b + r_n), w = c_b − c, w_⊥ its part normal to a
//!    (every line passes through an end point within r_⊥ of the axis line and its direction t
//!    has |t − a| ≤ 2 sin(β/2), so |(x − e) × t| ≥ |(x − e)_⊥| − |x − e| |t − a|); (b) is the
//!    sharper one for nodes elongated along their lines (rows of spanwise or streamwise wake
//!    edges). sup ρ(1 − g) is 0.43 r_c (Lamb–Oseen), 0.40 r_c (Vatistas) or 0.5 r_c (Scully,
//!    whose ρ(1 − g) = ρ r_c²/(ρ² + r_c²) falls only like r_c²/ρ, so its near field reaches
//!    farther) when nothing is known.
//!
//! Otherwise the node is opened; the segments of opened leaves are summed directly with the
//! regularized SIMD kernel of [`crate::biot_savart`].
//!
//! # Near field in f32
//!
//! For the regularized cores (Lamb–Oseen, Vatistas, Scully) at `tolerance` ≥ 1e-4 the near field uses
//! the f32 kernel (`biot_savart::near_f32`: the 8 batch targets twice in the 16 f32 lanes, two
//! consecutive segments per step), whose error, ≈ 1e-6 of max |u| (9e-7 on a random cloud
//! against the f64 kernel, its unit test; `kernel_f32` for the precision model), is ≤ 1 % of
//! the tolerance there, on every SIMD path; below 1e-4 and for the singular kernel (whose f32
//! error grows near the segments' lines) it stays f64. It is 2.2× faster than the f64
//! near field on the grid below (perf samples of the near field: 10 300 → 4 630).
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
//! exact maximum over 64 sampled targets; then every 8th batch is evaluated (with its own
//! target tree) with that scale and
//! U_ref becomes max(U_ref, max |u_tree|/(1 + tol)) over those batches, which is used for all
//! other batches. The per-node estimates are conservative but their sum over the far nodes is
//! not bounded, so the contract is a calibrated heuristic, not a theorem: on random segment
//! clouds and the flapping-wake sheet (tests/treecode.rs, `calibration_table`) the measured
//! error stays 3–50× below the tolerance for 1e-2 ≥ tol ≥ 1e-6, and on a field grid around
//! the sheet with the local expansions (tests/treecode_grid.rs) 0.07–0.20 of it. The order p is chosen from the
//! tolerance for speed (3, 4, 5, 7, 9 for tol ≥ 1e-3, 1e-5, 1e-7, 1e-9, below) and is also the
//! lowest order accepted (order 2 at tol 1e-6 gave 1.9× the tolerance: with fewer terms the
//! per-node estimates add up); `order` (higher) and `theta` can be set explicitly.
//!
//! # Cost and determinism
//!
//! Building the source tree is O(N log N) (serial median splits), the target batches O(M log M);
//! evaluation is O((N + M) log(N + M)) for a fixed density of segments and targets: the far
//! field per target is a bounded number of local-expansion levels and point evaluations, plus
//! the near field, which is constant per target. The traversal forks with `rayon::join` at
//! target nodes above 64 batches. The result for each target is a fixed-order sum (the local
//! polynomial, then point evaluations in traversal order, then near segments in tree order)
//! whose terms depend on the two trees only, never on the number of threads (bitwise; tested in
//! tests/treecode.rs and tests/treecode_grid.rs).
//!
//! Measured on the wake-sheet grid of `examples/field_treecode.rs` (100 075 segments, 10⁶
//! targets, r_c = 1 cm, tol 1e-4): see docs/treecode.md. Profile of that case
//! (perf, 50 098 segments × 493 039 targets) with the f64 near field and the unfactorized
//! M2L: M2L 34 %, near field (f64 direct kernel) 25 %, point evaluations 12 %, traversal and
//! acceptance tests 20 %. With the f32 near field, the moment gather of the M2L by 8 × 8
//! register transposes and the factorized M2L (leaf size 32) the same run (the perf samples include the
//! example's 1 % direct check): M2L 31 %, point evaluations 15 %, f32 near field 14 %,
//! traversal 10 %, regularization test 8 %, f64 direct check 7 %. Full example, A/B alternated
//! 3 + 3 runs on the 2-core machine while another job ran (so both slower than quiet):
//! 100 075 × 10⁶ row 4.65–5.28 s wall, 8.7–9.8 s CPU against 6.29–6.55 s, 12.0–12.5 s
//! before (whole process CPU ratio 0.79), error 7.5e-5 of max |u| (7.7e-5 before). A wake
//! moving itself (wake sheet, targets = every second start point, best of 7): 7 978 × 3 989
//! 0.022 s (0.033 before), 32 035 × 16 018 0.108 s (0.152), 64 030 × 32 015 0.25 s (0.35).
//! With the singular kernel a
//! similar case (48 640 segments × 493 039 targets, before the batch-level M2L) took 2.6× less
//! CPU time (near field 304 instead of 1276 interactions per target): the regularization test
//! 3 is what keeps most of a wake's neighbourhood direct.
//!
//! References: Barnes & Hut (1986), *Nature* 324, 446; Greengard & Rokhlin (1987), *J. Comput.
//! Phys.* 73, 325 (local expansions, translations); Lindsay & Krasny (2001), *J. Comput.
//! Phys.* 172, 879 (Cartesian Taylor treecode for vortex sheets); DESIGN.md §6.
//!
//! Units: positions \[m\], circulation [m²/s], velocity \[m/s\].

mod build;
mod dual;
mod eval;
mod far;
#[cfg(any(test, feature = "bench-fixtures"))]
pub(crate) mod fixture;
mod tables;

use crate::biot_savart::{self, CoreModel, Points, Precision, Segments};
use crate::simd::SimdPath;
use build::Tree;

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
    /// Largest number of segments in a leaf. Default 64 (with the f32 near field, 64 was 5–14 %
    /// faster than 32 on the `field_treecode` grid, 100 075 × 10⁶: 4.20, 4.47 s against 4.88,
    /// 4.69 s, error 5.3e-5 against 7.5e-5, and as fast on a wake moving itself, 8 000–64 000
    /// segments); values < 1 are taken as 1.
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
            leaf_size: 64,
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
/// the accuracy itself is controlled by the error estimates of `Tree::classify`, θ only caps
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
    /// Direct below a threshold on the interaction count n_segments · n_targets, treecode from
    /// it on; the threshold depends on the precision of the direct sum it replaces.
    Auto {
        /// The thresholds; `None` (the default) = the row of [`AutoThresholds::for_path`] for
        /// the SIMD path in use ([`crate::simd::simd_path`]), so the choice depends on the path
        /// (forced by `WAKEGAIT_SIMD`), never on anything else about the machine.
        thresholds: Option<AutoThresholds>,
        /// Treecode parameters above the threshold.
        tree: TreecodeParams,
    },
}

/// Interaction counts n_segments · n_targets from which [`Summation::Auto`] uses the treecode
/// (default parameters) instead of the direct sum of each precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoThresholds {
    /// Against the f64 direct sum ([`Precision::F64`](crate::biot_savart::Precision)).
    pub f64_direct: f64,
    /// Against the f32 direct sum ([`Precision::F32`](crate::biot_savart::Precision)).
    pub f32_direct: f64,
}

impl AutoThresholds {
    /// The measured table, one row per SIMD path (the one place these numbers live). Each is
    /// the break-even of the treecode (defaults: tol 1e-4, leaf 64) against the direct sum on
    /// a wake sheet moving itself (`wake_sheet_case(41, rows)`, targets = the segments' start
    /// points, Lamb–Oseen r_c = 1 cm, all threads of a 2-core machine), rounded to the nearest
    /// 1, 2 or 5 × 10ⁿ (near the break-even both methods take about as long, and the tree's
    /// error is bounded by its tolerance either way, so only the speed depends on this choice):
    ///
    /// | path | f64 direct | f32 direct | measured |
    /// |---|---|---|---|
    /// | avx512 | 1e7 | 1e9 | [`AVX512`](Self::AVX512) |
    /// | avx2 | 5e5 | 5e7 | [`AVX2`](Self::AVX2) |
    /// | neon | 5e5 | 5e7 | not measured (no ARM hardware; qemu cannot time it): AVX2's row, the nearest vector path |
    /// | scalar | 1e7 | 1e7 | [`SCALAR`](Self::SCALAR) |
    ///
    /// Re-measure a row with `WAKEGAIT_SIMD=<path> wakegait bench --auto-thresholds` (its last
    /// two rows print the measured break-even next to this table's value).
    pub const fn for_path(path: SimdPath) -> Self {
        match path {
            SimdPath::Avx512 => Self::AVX512,
            SimdPath::Avx2 | SimdPath::Neon => Self::AVX2,
            SimdPath::Scalar => Self::SCALAR,
        }
    }

    /// AVX-512 (measured on an AMD EPYC Zen 4, rounds 3–4; unchanged since, it cannot be
    /// re-measured on an AVX2-only machine): the former `AUTO_MIN_INTERACTIONS` = 1e7 and
    /// 100× that against the f32 direct sum.
    pub const AVX512: Self = Self {
        f64_direct: 1e7,
        f32_direct: 1e9,
    };

    /// AVX2 + FMA, AMD EPYC Zen 3 (family 25 model 1), 2 threads, load average ≈ 7 from other
    /// jobs (`WAKEGAIT_SIMD=avx2 wakegait bench --auto-thresholds`, 2026-12-22): direct/tree
    /// f64 0.55 at 2.8e5, 1.28 at 4.7e5, 1.85 at 1.8e6 (break-even 4.0e5; round 6 estimated
    /// ≈ 7e5 from CPU times); f32 0.80 at 1.4e7, 0.91 at 2.7e7, 1.12 at 5.4e7, 1.45 at 2.1e8
    /// (break-even 3.7e7; round 6: ≈ 4e7).
    pub const AVX2: Self = Self {
        f64_direct: AVX2_F64,
        f32_direct: AVX2_F32,
    };

    /// Scalar, AMD EPYC Zen 3, same run conditions (`WAKEGAIT_SIMD=scalar wakegait bench
    /// --auto-thresholds`): direct/tree f64 0.93 at 6.9e6, 1.36 at 1.4e7, 1.76 at 5.4e7
    /// (break-even 7.9e6); f32 0.79 at 6.9e6, 1.13 at 1.4e7, 1.46 at 5.4e7 (1.1e7). The tree
    /// gains less than on AVX2: its far field and M2L are scalar too.
    pub const SCALAR: Self = Self {
        f64_direct: SCALAR_F64,
        f32_direct: SCALAR_F32,
    };

    /// The threshold against the direct sum in `precision`.
    pub fn for_precision(&self, precision: Precision) -> f64 {
        match precision {
            Precision::F64 => self.f64_direct,
            Precision::F32 => self.f32_direct,
        }
    }
}

const AVX2_F64: f64 = 5e5;
const AVX2_F32: f64 = 5e7;
const SCALAR_F64: f64 = 1e7;
const SCALAR_F32: f64 = 1e7;

impl Default for Summation {
    fn default() -> Self {
        Summation::Auto {
            thresholds: None,
            tree: TreecodeParams::default(),
        }
    }
}

impl Summation {
    /// Treecode parameters if a sum of `n_segments` × `n_targets` interactions whose direct
    /// sum would be in `precision` is to use the treecode on the SIMD path in use, `None` for
    /// direct summation.
    pub fn tree_for(
        &self,
        n_segments: usize,
        n_targets: usize,
        precision: Precision,
    ) -> Option<TreecodeParams> {
        self.tree_on(crate::simd::simd_path(), n_segments, n_targets, precision)
    }

    /// As [`Summation::tree_for`] with `Auto`'s default thresholds taken for `path` (tests and
    /// benchmarks of every path's choice; `path` need not be supported by this CPU).
    pub fn tree_on(
        &self,
        path: SimdPath,
        n_segments: usize,
        n_targets: usize,
        precision: Precision,
    ) -> Option<TreecodeParams> {
        match *self {
            Summation::Direct => None,
            Summation::Treecode(p) => Some(p),
            Summation::Auto { thresholds, tree } => {
                let t = thresholds.unwrap_or(AutoThresholds::for_path(path));
                let n = n_segments as f64 * n_targets as f64;
                (n >= t.for_precision(precision)).then_some(tree)
            }
        }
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
    /// Source-node → target-node translations into local expansions (M2L).
    pub local_expansions: usize,
    /// Target–segment direct (near-field) interactions.
    pub near_interactions: usize,
}

/// Treecode summation with explicit parameters, returning its work counters; `out` has
/// `targets.len()` entries and is overwritten (parallel over targets, results independent of
/// the thread count). The one entry point that chooses between this and direct sums is
/// [`crate::biot_savart::induced_velocity_with`]. Falls back to direct summation (counters of a direct sum) when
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
