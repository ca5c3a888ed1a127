//! Biot–Savart kernels for straight vortex segments (DESIGN.md §6).
//!
//! This module knows nothing of wings or wakes: plain structure-of-arrays in, velocities out.
//!
//! # Equations
//!
//! For a segment A→B with circulation Γ and a target point P, with r1 = P−A, r2 = P−B,
//! r0 = B−A, the singular induced velocity is (Katz & Plotkin 2001, *Low-Speed Aerodynamics*,
//! 2nd ed., the vortex line element of ch. 10; DESIGN.md §6)
//!
//! u = Γ/(4π) · (r1×r2)/|r1×r2|² · r0·(r1/|r1| − r2/|r2|),
//!
//! which equals Γ(cos θ1 − cos θ2)/(4πh) with h the distance from the segment's line and θ1, θ2
//! the angles between r0 and r1, r2. Regularization multiplies it by a factor g(ρ) of the
//! distance ρ = |r1×r2|/|r0| from the segment's (infinite) line, see [`CoreModel`]:
//!
//! | model | g(ρ) | reference |
//! |---|---|---|
//! | [`CoreModel::None`] | 1 (0 on the line, where ‖r1×r2‖² < 10⁻²⁴ ℓ⁴) | – |
//! | [`CoreModel::LambOseen`] (default) | 1 − exp(−ρ²/r_c²) | Lamb–Oseen vortex; DESIGN.md §6 |
//! | [`CoreModel::Vatistas`] | ρ²/√(r_c⁴ + ρ⁴) | Vatistas, Kozel & Mih (1991), *Exp. Fluids* 11, n = 2 |
//!
//! The regularized kernels are written so that no division by |r1×r2|² remains:
//! Lamb–Oseen: g/|r1×r2|² = h(x)/(ℓ² r_c²) with x = ρ²/r_c² and h(x) = (1 − e^{−x})/x, h(0) = 1;
//! Vatistas: g/|r1×r2|² = 1/√(ℓ⁴ r_c⁴ + |r1×r2|⁴). Every model therefore returns a finite value
//! everywhere: at the end points (velocity 0), on the segment's line (0), at zero distance and
//! for zero-length segments (they induce nothing).
//!
//! A Lamb–Oseen line vortex has its peak tangential velocity at ρ = [`LAMB_OSEEN_PEAK_RADIUS`]·r_c
//! = 1.12091 r_c, where v_max = 0.638 Γ/(2π r_c) (see [`LAMB_OSEEN_ALPHA`]).
//!
//! # Kernels
//!
//! * [`segment_velocity`] — scalar reference implementation of one interaction.
//! * [`induced_velocity`] — direct O(N·M) sum, vectorized over targets (8 targets per SIMD
//!   vector, AVX-512 with run-time detection; portable scalar fallback otherwise) and parallel
//!   over chunks of targets with rayon.
//! * [`induced_velocity_serial`] — the same vector kernel on the calling thread.
//!
//! Each target's velocity is the sum over segments **in index order**, computed by the same
//! instruction sequence whatever the target's position in a vector or chunk, so the results are
//! bitwise identical for any thread count (only the instruction set chosen at run time matters).
//!
//! # Vector implementation
//!
//! Targets are the SIMD lanes; each segment's constants (A, r0, ℓ², two model constants:
//! 72 bytes, see `Prepared`) are broadcast, so a target's sum runs in segment order with no
//! horizontal reduction. The AVX-512 path uses `std::arch` intrinsics behind run-time detection
//! (pulp's AVX-512 backend needs its `x86-v4` feature, not enabled in the workspace, and its
//! portable trait has no `rsqrt14`/`scalef`); other CPUs get a scalar fallback of the same
//! algorithm. In the AVX-512 path:
//!
//! * 1/|r| = `vrsqrt14pd` refined by one fourth-order Householder step (error ≈ (35/128) e⁴,
//!   e < 2⁻¹³, i.e. < 1e-17 before rounding);
//! * 1/x = `vrcp14pd` refined to third order (1 + e + e² + e³), for the singular model's
//!   1/|r1×r2|² and Lamb–Oseen's 1/x;
//! * Lamb–Oseen h(x) = (1 − e^{−x})/x with 1 − e^{−x} by Cody–Waite reduction x = −k ln2 − r,
//!   |r| ≤ ln2/2, a degree-12 Taylor polynomial of expm1(r) (error < 2e-16 |r|) and `vscalefpd`.
//!   When all 8 lanes are outside the core (x > 40), 1 − e^{−x} rounds to exactly 1.0 and the
//!   exponential is skipped: speed depends on the geometry, the bits do not.
//!
//! The segment loop is software-pipelined over three segments (geometry, square roots, core
//! factor and accumulation) because one interaction is a ~70-cycle dependency chain.
//!
//! Cost per 8 interactions, in 512-bit instructions on the two FMA ports: ≈ 55 (Lamb–Oseen
//! outside the core, Vatistas, singular) and ≈ 75 (Lamb–Oseen inside the core). At the measured
//! peak of ≈ 4.6e9 FMA instructions/s per core (2.3 GHz × 2 ports) that bounds the kernel at
//! ≈ 6.7e8 (resp. 4.9e8) interactions/s per thread. Measured (benches/kernels.rs, which also
//! prints the instruction slots used): 4.1e8 (Lamb–Oseen), 5.8e8 (singular) per thread,
//! 8.2e8 and 9.4e8 on 2 threads, i.e. 60–80 % of that bound; the rest is the latency of the
//! dependency chain. The tests compare the vector kernel against [`segment_velocity`] at 1e-12.
//!
//! Units: positions \[m\], circulation [m²/s], velocity \[m/s\], core radius \[m\].

use rayon::prelude::*;

/// Oseen's constant α = 1.25643: the root of e^α = 1 + 2α. A Lamb–Oseen vortex
/// v(ρ) = Γ/(2πρ)·(1 − e^{−ρ²/r_c²}) peaks at ρ² = α r_c². It is also the constant of the viscous
/// core-growth law r_c² = r_c0² + 4 α δ ν t (DESIGN.md §6).
pub const LAMB_OSEEN_ALPHA: f64 = 1.256_431_208_626_17;

/// Radius of peak tangential velocity of a Lamb–Oseen vortex in units of the core radius:
/// ρ_peak / r_c = √α = 1.12091 (DESIGN.md §6). The peak velocity there is
/// (1 − e^{−α})/√α · Γ/(2π r_c) ≈ 0.638 Γ/(2π r_c).
pub const LAMB_OSEEN_PEAK_RADIUS: f64 = 1.120_906_422_778_534;

/// Vortex core model for the regularized kernel (DESIGN.md §6).
///
/// A radius ≤ 0 or not finite means no regularization (same as [`CoreModel::None`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CoreModel {
    /// Singular kernel; still finite (zero) on the segment's line and at its ends.
    None,
    /// Lamb–Oseen factor 1 − exp(−ρ²/r_c²). `radius` = r_c \[m\].
    LambOseen {
        /// Core radius r_c \[m\].
        radius: f64,
    },
    /// Vatistas n = 2 factor ρ²/sqrt(r_c⁴ + ρ⁴). `radius` = r_c \[m\].
    Vatistas {
        /// Core radius r_c \[m\].
        radius: f64,
    },
}

impl Default for CoreModel {
    /// Lamb–Oseen with r_c = 0.01 m (≈ 0.07 c̄ of the paper case, DESIGN.md §6).
    fn default() -> Self {
        CoreModel::LambOseen { radius: 0.01 }
    }
}

impl CoreModel {
    /// The core radius r_c \[m\] if the model regularizes (radius > 0 and finite), else `None`.
    pub fn radius(&self) -> Option<f64> {
        match *self {
            CoreModel::None => None,
            CoreModel::LambOseen { radius } | CoreModel::Vatistas { radius } => {
                (radius.is_finite() && radius > 0.0).then_some(radius)
            }
        }
    }

    /// The model with an invalid radius (≤ 0, NaN, ∞) mapped to [`CoreModel::None`].
    fn resolved(self) -> CoreModel {
        match self.radius() {
            Some(_) => self,
            None => CoreModel::None,
        }
    }
}

/// Straight vortex segments as structure of arrays. All vectors have the same length n.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Segments {
    /// Start point A, x \[m\], len = n.
    pub ax: Vec<f64>,
    /// Start point A, y \[m\], len = n.
    pub ay: Vec<f64>,
    /// Start point A, z \[m\], len = n.
    pub az: Vec<f64>,
    /// End point B, x \[m\], len = n.
    pub bx: Vec<f64>,
    /// End point B, y \[m\], len = n.
    pub by: Vec<f64>,
    /// End point B, z \[m\], len = n.
    pub bz: Vec<f64>,
    /// Circulation Γ [m²/s], positive by the right-hand rule about A→B, len = n.
    pub gamma: Vec<f64>,
    /// Per-segment core radius r_c \[m\] (e.g. grown with age), len = n, or empty: then every
    /// segment has the radius of the [`CoreModel`]. Used by the regularized models only (the
    /// model chooses the core function; [`CoreModel::None`] ignores it).
    pub core_radius: Vec<f64>,
}

impl Segments {
    /// No segments, with room for `n` (and no per-segment core radii).
    pub fn with_capacity(n: usize) -> Self {
        Self {
            ax: Vec::with_capacity(n),
            ay: Vec::with_capacity(n),
            az: Vec::with_capacity(n),
            bx: Vec::with_capacity(n),
            by: Vec::with_capacity(n),
            bz: Vec::with_capacity(n),
            gamma: Vec::with_capacity(n),
            core_radius: Vec::new(),
        }
    }
    /// Number of segments n.
    pub fn len(&self) -> usize {
        self.gamma.len()
    }
    /// True if there are no segments.
    pub fn is_empty(&self) -> bool {
        self.gamma.is_empty()
    }
    /// Removes all segments and core radii, keeping the capacity.
    pub fn clear(&mut self) {
        self.ax.clear();
        self.ay.clear();
        self.az.clear();
        self.bx.clear();
        self.by.clear();
        self.bz.clear();
        self.gamma.clear();
        self.core_radius.clear();
    }
    /// Appends segment `a`→`b` \[m\] with circulation `gamma` [m²/s].
    pub fn push(&mut self, a: [f64; 3], b: [f64; 3], gamma: f64) {
        self.ax.push(a[0]);
        self.ay.push(a[1]);
        self.az.push(a[2]);
        self.bx.push(b[0]);
        self.by.push(b[1]);
        self.bz.push(b[2]);
        self.gamma.push(gamma);
    }
    /// Start point A of segment `i` \[m\].
    pub fn a(&self, i: usize) -> [f64; 3] {
        [self.ax[i], self.ay[i], self.az[i]]
    }
    /// End point B of segment `i` \[m\].
    pub fn b(&self, i: usize) -> [f64; 3] {
        [self.bx[i], self.by[i], self.bz[i]]
    }
    /// Core radius of segment `i` \[m\]: its own if `core_radius` is set, else `default`.
    pub fn core_radius_or(&self, i: usize, default: f64) -> f64 {
        self.core_radius.get(i).copied().unwrap_or(default)
    }
    /// Largest core radius \[m\]: `default` and every per-segment radius (NaN-free max).
    pub fn max_core_radius(&self, default: f64) -> f64 {
        self.core_radius.iter().fold(default, |m, &r| m.max(r))
    }
    /// Panics if the arrays differ in length (an internal bug, not a user error).
    pub(crate) fn assert_consistent(&self) {
        let n = self.gamma.len();
        assert!(
            [&self.ax, &self.ay, &self.az, &self.bx, &self.by, &self.bz]
                .iter()
                .all(|v| v.len() == n),
            "Segments: all arrays must have the same length"
        );
        assert!(
            self.core_radius.is_empty() || self.core_radius.len() == n,
            "Segments: core_radius must be empty or have one entry per segment"
        );
    }
}

/// Points (targets) as structure of arrays. All vectors have the same length m.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Points {
    /// x \[m\], len = m.
    pub x: Vec<f64>,
    /// y \[m\], len = m.
    pub y: Vec<f64>,
    /// z \[m\], len = m.
    pub z: Vec<f64>,
}

impl Points {
    /// No points, with room for `m`.
    pub fn with_capacity(m: usize) -> Self {
        Self {
            x: Vec::with_capacity(m),
            y: Vec::with_capacity(m),
            z: Vec::with_capacity(m),
        }
    }
    /// Number of points m.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// True if there are no points.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Appends point `p` \[m\].
    pub fn push(&mut self, p: [f64; 3]) {
        self.x.push(p[0]);
        self.y.push(p[1]);
        self.z.push(p[2]);
    }
    /// Point `i` \[m\].
    pub fn get(&self, i: usize) -> [f64; 3] {
        [self.x[i], self.y[i], self.z[i]]
    }
    pub(crate) fn assert_consistent(&self) {
        assert!(
            self.y.len() == self.x.len() && self.z.len() == self.x.len(),
            "Points: x, y, z must have the same length"
        );
    }
}

const FOUR_PI: f64 = 4.0 * std::f64::consts::PI;
/// Floor for squared lengths \[m²\] so that 1/√ stays finite at the end points.
const TINY_SQ: f64 = 1e-300;
/// Relative threshold for "on the line" of the singular kernel: |r1×r2|² < 1e-24 ℓ⁴.
const ON_LINE_REL: f64 = 1e-24;
/// Above this x = ρ²/r_c², e^{−x} < 2e-22 and is dropped.
const X_MAX: f64 = 50.0;
/// Above this x = ρ²/r_c², e^{−x} < 4.3e-18 < 2⁻⁵⁴ and 1 − e^{−x} rounds to exactly 1.0.
const X_FAST: f64 = 40.0;

/// Velocity of one segment at one point \[m/s\]: the scalar reference implementation.
///
/// `a`, `b` end points \[m\], `gamma` circulation [m²/s], `p` target \[m\].
pub fn segment_velocity(
    a: [f64; 3],
    b: [f64; 3],
    gamma: f64,
    p: [f64; 3],
    core: CoreModel,
) -> [f64; 3] {
    let r1 = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    let r0 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let r2 = [r1[0] - r0[0], r1[1] - r0[1], r1[2] - r0[2]];
    let c = [
        r1[1] * r2[2] - r1[2] * r2[1],
        r1[2] * r2[0] - r1[0] * r2[2],
        r1[0] * r2[1] - r1[1] * r2[0],
    ];
    let c2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    let l0sq = r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2];
    if l0sq < TINY_SQ {
        return [0.0; 3];
    }
    let n1sq = (r1[0] * r1[0] + r1[1] * r1[1] + r1[2] * r1[2]).max(TINY_SQ);
    let n2sq = (r2[0] * r2[0] + r2[1] * r2[1] + r2[2] * r2[2]).max(TINY_SQ);
    // g(ρ)/|r1×r2|², written without dividing by |r1×r2|² where the model allows it.
    let factor = match core.resolved() {
        CoreModel::None => {
            if c2 <= ON_LINE_REL * l0sq * l0sq {
                return [0.0; 3];
            }
            1.0 / c2
        }
        CoreModel::LambOseen { radius } => {
            let k = 1.0 / (l0sq * radius * radius);
            let x = (c2 * k).max(TINY_SQ);
            // h(x) = (1 − e^{−x})/x, accurate for small x thanks to expm1.
            k * (-(-x.min(X_MAX)).exp_m1() / x)
        }
        CoreModel::Vatistas { radius } => {
            let q = l0sq * l0sq * radius.powi(4);
            1.0 / (q + c2 * c2).max(TINY_SQ).sqrt()
        }
    };
    let d1 = r0[0] * r1[0] + r0[1] * r1[1] + r0[2] * r1[2];
    let d2 = d1 - l0sq;
    let dot = d1 / n1sq.sqrt() - d2 / n2sq.sqrt();
    let s = gamma / FOUR_PI * factor * dot;
    [s * c[0], s * c[1], s * c[2]]
}

// ---------------------------------------------------------------------------------------------
// Prepared segments and the vector kernel
// ---------------------------------------------------------------------------------------------

/// Number of targets per SIMD vector (f64 lanes of AVX-512; the scalar fallback mimics it).
pub(crate) const LANES: usize = 8;

/// One target vector: x, y, z of [`LANES`] targets \[m\].
pub(crate) type TargetLanes = [[f64; LANES]; 3];

/// Which kernel body is compiled for the segments of a [`Prepared`] set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Model {
    None,
    LambOseen,
    Vatistas,
}

/// Per-segment constants in the order the kernel reads them (72 bytes each):
/// A \[m\], r0 = B − A \[m\], ℓ² \[m²\], m1, m2 (model dependent, see [`Prepared::new`]).
pub(crate) type SegCoef = [f64; 9];

/// Segments preprocessed for the vector kernel (array of structures, read sequentially).
#[derive(Debug, Clone)]
pub(crate) struct Prepared {
    model: Model,
    coef: Vec<SegCoef>,
}

impl Prepared {
    /// m1, m2 per model:
    /// * None: m1 = Γ/(4π), m2 = 10⁻²⁴ ℓ⁴ (on-line threshold of |r1×r2|²);
    /// * Lamb–Oseen: m1 = Γ/(4π)·k, m2 = k = 1/(ℓ² r_c²);
    /// * Vatistas: m1 = Γ/(4π), m2 = ℓ⁴ r_c⁴.
    ///
    /// Zero-length segments get Γ = 0 and harmless constants, so they add exactly 0.
    pub(crate) fn new(segments: &Segments, core: CoreModel, parallel: bool) -> Self {
        Self::from_order(segments, core, None, parallel)
    }

    /// As [`Prepared::new`] with the segments taken in the order `order` (indices into
    /// `segments`), used by the treecode. `parallel`: use rayon's current pool.
    pub(crate) fn from_order(
        segments: &Segments,
        core: CoreModel,
        order: Option<&[usize]>,
        parallel: bool,
    ) -> Self {
        segments.assert_consistent();
        let core = core.resolved();
        let model = match core {
            CoreModel::None => Model::None,
            CoreModel::LambOseen { .. } => Model::LambOseen,
            CoreModel::Vatistas { .. } => Model::Vatistas,
        };
        let rc = core.radius().unwrap_or(0.0);
        let n = order.map_or(segments.len(), <[usize]>::len);
        let one = |j| {
            let i = order.map_or(j, |o| o[j]);
            let a = segments.a(i);
            let b = segments.b(i);
            let r0 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let l0sq = r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2];
            let mut gs = segments.gamma[i] / FOUR_PI;
            if !(l0sq >= TINY_SQ) {
                // Zero-length (or NaN) segment: no contribution at all.
                return [a[0], a[1], a[2], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
            }
            let rc = segments.core_radius_or(i, rc);
            let (m1, m2) = match model {
                Model::None => (gs, ON_LINE_REL * l0sq * l0sq),
                Model::LambOseen => {
                    let k = 1.0 / (l0sq * rc * rc);
                    if !k.is_finite() {
                        gs = 0.0;
                    }
                    (gs * k, if k.is_finite() { k } else { 0.0 })
                }
                Model::Vatistas => (gs, l0sq * l0sq * rc.powi(4)),
            };
            [a[0], a[1], a[2], r0[0], r0[1], r0[2], l0sq, m1, m2]
        };
        let coef = if parallel {
            (0..n).into_par_iter().map(one).collect()
        } else {
            (0..n).map(one).collect()
        };
        Self { model, coef }
    }

    pub(crate) fn len(&self) -> usize {
        self.coef.len()
    }

    /// Adds to `acc` the velocity at the targets `p` of the prepared segments in each range of
    /// `ranges`, ranges in order and segments in index order.
    pub(crate) fn accumulate(
        &self,
        ranges: &[std::ops::Range<usize>],
        p: &TargetLanes,
        acc: &mut TargetLanes,
    ) {
        #[cfg(target_arch = "x86_64")]
        {
            if has_avx512() {
                // SAFETY: the CPU supports AVX-512F (checked at run time just above).
                unsafe { avx512::accumulate(self.model, &self.coef, ranges, p, acc) };
                return;
            }
        }
        accumulate_generic::<Scalar8>(self.model, &self.coef, ranges, p, acc);
    }
}

/// True if the AVX-512 kernels can run on this CPU.
#[cfg(target_arch = "x86_64")]
pub(crate) fn has_avx512() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
}

/// Name of the instruction set the kernels use on this CPU ("avx512" or "scalar"), for
/// benchmark reports.
pub fn kernel_isa() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx512() {
            return "avx512";
        }
    }
    "scalar"
}

/// The operations the kernel body needs on a vector of [`LANES`] f64.
trait Lanes: Copy {
    fn splat(x: f64) -> Self;
    fn load(x: &[f64; LANES]) -> Self;
    fn store(self, out: &mut [f64; LANES]);
    fn add(self, b: Self) -> Self;
    fn sub(self, b: Self) -> Self;
    fn mul(self, b: Self) -> Self;
    /// self·b + c
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// self·b − c
    fn mul_sub(self, b: Self, c: Self) -> Self;
    /// c − self·b
    fn neg_mul_add(self, b: Self, c: Self) -> Self;
    fn max(self, b: Self) -> Self;
    fn min(self, b: Self) -> Self;
    /// 1/√self for self > 0 normal.
    fn rsqrt(self) -> Self;
    /// 1/self for self normal.
    fn recip(self) -> Self;
    /// 1 − e^{−self} for 0 ≤ self ≤ 50, accurate relative to the result.
    fn one_minus_exp_neg(self) -> Self;
    /// `a` where self > thr, else 0.
    fn keep_gt(self, thr: Self, a: Self) -> Self;
    /// True if every lane of self is > thr.
    fn all_gt(self, thr: Self) -> bool;
}

/// Portable fallback: plain arrays, scalar operations.
#[derive(Clone, Copy)]
struct Scalar8([f64; LANES]);

impl Scalar8 {
    #[inline(always)]
    fn map2(self, b: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Scalar8(std::array::from_fn(|l| f(self.0[l], b.0[l])))
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Scalar8(self.0.map(f))
    }
}

impl Lanes for Scalar8 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Scalar8([x; LANES])
    }
    #[inline(always)]
    fn load(x: &[f64; LANES]) -> Self {
        Scalar8(*x)
    }
    #[inline(always)]
    fn store(self, out: &mut [f64; LANES]) {
        *out = self.0;
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        self.map2(b, |x, y| x + y)
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        self.map2(b, |x, y| x - y)
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        self.map2(b, |x, y| x * y)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Scalar8(std::array::from_fn(|l| self.0[l] * b.0[l] + c.0[l]))
    }
    #[inline(always)]
    fn mul_sub(self, b: Self, c: Self) -> Self {
        Scalar8(std::array::from_fn(|l| self.0[l] * b.0[l] - c.0[l]))
    }
    #[inline(always)]
    fn neg_mul_add(self, b: Self, c: Self) -> Self {
        Scalar8(std::array::from_fn(|l| c.0[l] - self.0[l] * b.0[l]))
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        self.map2(b, f64::max)
    }
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        self.map2(b, f64::min)
    }
    #[inline(always)]
    fn rsqrt(self) -> Self {
        self.map(|x| 1.0 / x.sqrt())
    }
    #[inline(always)]
    fn recip(self) -> Self {
        self.map(|x| 1.0 / x)
    }
    #[inline(always)]
    fn one_minus_exp_neg(self) -> Self {
        self.map(|x| -(-x).exp_m1())
    }
    #[inline(always)]
    fn keep_gt(self, thr: Self, a: Self) -> Self {
        Scalar8(std::array::from_fn(|l| {
            if self.0[l] > thr.0[l] { a.0[l] } else { 0.0 }
        }))
    }
    #[inline(always)]
    fn all_gt(self, thr: Self) -> bool {
        self.0.iter().zip(thr.0.iter()).all(|(x, t)| x > t)
    }
}

/// Geometry of one segment at the target lanes (first pipeline stage).
#[derive(Clone, Copy)]
struct Geom<V> {
    /// r1 × r2 \[m²\].
    c: [V; 3],
    /// |r1 × r2|² [m⁴].
    c2: V,
    /// |r1|² + 1e-300, |r2|² + 1e-300 \[m²\].
    n1sq: V,
    n2sq: V,
    /// r0·r1, r0·r2 \[m²\].
    d1: V,
    d2: V,
    /// The segment's model constants m1, m2.
    m1: V,
    m2: V,
}

#[inline(always)]
fn stage_geom<V: Lanes>(s: &SegCoef, p: &[V; 3], tiny: V) -> Geom<V> {
    let r1x = p[0].sub(V::splat(s[0]));
    let r1y = p[1].sub(V::splat(s[1]));
    let r1z = p[2].sub(V::splat(s[2]));
    let r0x = V::splat(s[3]);
    let r0y = V::splat(s[4]);
    let r0z = V::splat(s[5]);
    let r2x = r1x.sub(r0x);
    let r2y = r1y.sub(r0y);
    let r2z = r1z.sub(r0z);
    let cx = r1y.mul_sub(r2z, r1z.mul(r2y));
    let cy = r1z.mul_sub(r2x, r1x.mul(r2z));
    let cz = r1x.mul_sub(r2y, r1y.mul(r2x));
    let d1 = r0x.mul_add(r1x, r0y.mul_add(r1y, r0z.mul(r1z)));
    Geom {
        c: [cx, cy, cz],
        c2: cx.mul_add(cx, cy.mul_add(cy, cz.mul(cz))),
        // + 1e-300 instead of max(·, 1e-300): free inside the FMA chain, and it changes the
        // result only for |r|² < 1e-284 m².
        n1sq: r1x.mul_add(r1x, r1y.mul_add(r1y, r1z.mul_add(r1z, tiny))),
        n2sq: r2x.mul_add(r2x, r2y.mul_add(r2y, r2z.mul_add(r2z, tiny))),
        d1,
        d2: d1.sub(V::splat(s[6])),
        m1: V::splat(s[7]),
        m2: V::splat(s[8]),
    }
}

/// Constants of the second stage.
#[derive(Clone, Copy)]
struct Consts<V> {
    tiny: V,
    xmax: V,
    xfast: V,
}

/// g(ρ)/|r1×r2|² · Γ/(4π) for one segment at the lanes (see [`Prepared::new`] for m1, m2).
#[inline(always)]
fn factor<V: Lanes, const MODEL: u8>(g: &Geom<V>, k: &Consts<V>) -> V {
    match MODEL {
        MODEL_NONE => g.c2.keep_gt(g.m2, g.m1.mul(g.c2.max(k.tiny).recip())),
        MODEL_LAMB_OSEEN => {
            // x = ρ²/r_c²; m1·h(x) with h(x) = (1 − e^{−x})/x. Where every lane is outside the
            // core (x > X_FAST) 1 − e^{−x} rounds to exactly 1.0 and 1.0·y = y, so skipping the
            // exponential changes speed, never bits.
            let x = g.c2.mul(g.m2).max(k.tiny);
            let mut h = x.recip();
            if !x.all_gt(k.xfast) {
                h = x.min(k.xmax).one_minus_exp_neg().mul(h);
            }
            g.m1.mul(h)
        }
        _ => g.m1.mul(g.c2.mul_add(g.c2, g.m2).max(k.tiny).rsqrt()),
    }
}

/// Second pipeline stage: dot = r0·(r1/|r1| − r2/|r2|) (stored in `d1`).
#[inline(always)]
fn stage_dot<V: Lanes>(mut g: Geom<V>) -> Geom<V> {
    g.d1 = g.d1.mul_sub(g.n1sq.rsqrt(), g.d2.mul(g.n2sq.rsqrt()));
    g
}

/// Third pipeline stage: u += factor · dot · (r1 × r2).
#[inline(always)]
fn stage_accumulate<V: Lanes, const MODEL: u8>(g: &Geom<V>, k: &Consts<V>, u: &mut [V; 3]) {
    let s = factor::<V, MODEL>(g, k).mul(g.d1);
    u[0] = s.mul_add(g.c[0], u[0]);
    u[1] = s.mul_add(g.c[1], u[1]);
    u[2] = s.mul_add(g.c[2], u[2]);
}

const MODEL_NONE: u8 = 0;
const MODEL_LAMB_OSEEN: u8 = 1;
const MODEL_VATISTAS: u8 = 2;

/// The kernel body: for every segment of every range, in order, add its velocity at the
/// [`LANES`] targets to the accumulators. Software-pipelined over three segments (geometry of
/// j+2, square roots of j+1, core factor and accumulation of j) so that the long dependency
/// chains overlap; every (target, segment) term is the same instruction sequence and the
/// accumulation order is the segment order.
#[inline(always)]
fn accumulate_generic<V: Lanes>(
    model: Model,
    coef: &[SegCoef],
    ranges: &[std::ops::Range<usize>],
    p: &TargetLanes,
    acc: &mut TargetLanes,
) {
    match model {
        Model::None => accumulate_model::<V, MODEL_NONE>(coef, ranges, p, acc),
        Model::LambOseen => accumulate_model::<V, MODEL_LAMB_OSEEN>(coef, ranges, p, acc),
        Model::Vatistas => accumulate_model::<V, MODEL_VATISTAS>(coef, ranges, p, acc),
    }
}

#[inline(always)]
fn accumulate_model<V: Lanes, const MODEL: u8>(
    coef: &[SegCoef],
    ranges: &[std::ops::Range<usize>],
    p: &TargetLanes,
    acc: &mut TargetLanes,
) {
    let pv = [V::load(&p[0]), V::load(&p[1]), V::load(&p[2])];
    let mut u = [V::load(&acc[0]), V::load(&acc[1]), V::load(&acc[2])];
    let k = Consts {
        tiny: V::splat(TINY_SQ),
        xmax: V::splat(X_MAX),
        xfast: V::splat(X_FAST),
    };
    // Three stages in flight: geometry of segment j+2, square roots of j+1, accumulation of j.
    // Written without closures or Option combinators: everything must inline into the
    // `#[target_feature]` caller (an out-of-line SIMD helper would lose the feature).
    let mut segs = ranges.iter().flat_map(|r| coef[r.clone()].iter());
    if let Some(s0) = segs.next() {
        let g0 = stage_geom(s0, &pv, k.tiny);
        if let Some(s1) = segs.next() {
            let mut b = stage_dot(g0);
            let mut a = stage_geom(s1, &pv, k.tiny);
            for s in segs {
                let next = stage_geom(s, &pv, k.tiny);
                stage_accumulate::<V, MODEL>(&b, &k, &mut u);
                b = stage_dot(a);
                a = next;
            }
            stage_accumulate::<V, MODEL>(&b, &k, &mut u);
            stage_accumulate::<V, MODEL>(&stage_dot(a), &k, &mut u);
        } else {
            stage_accumulate::<V, MODEL>(&stage_dot(g0), &k, &mut u);
        }
    }
    u[0].store(&mut acc[0]);
    u[1].store(&mut acc[1]);
    u[2].store(&mut acc[2]);
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    //! AVX-512F implementation of [`Lanes`](super::Lanes). Only reachable after
    //! `is_x86_feature_detected!("avx512f")`.
    use super::{LANES, Lanes, Model, SegCoef, TargetLanes};
    use std::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub(super) struct Z(__m512d);

    // SAFETY (whole impl): a `Z` only exists inside functions compiled with
    // `#[target_feature(enable = "avx512f")]`, which are only called after run-time detection,
    // and every method is inlined into them.
    impl Lanes for Z {
        #[inline(always)]
        fn splat(x: f64) -> Self {
            Z(unsafe { _mm512_set1_pd(x) })
        }
        #[inline(always)]
        fn load(x: &[f64; LANES]) -> Self {
            // SAFETY: `x` holds 8 f64 (unaligned load).
            Z(unsafe { _mm512_loadu_pd(x.as_ptr()) })
        }
        #[inline(always)]
        fn store(self, out: &mut [f64; LANES]) {
            // SAFETY: `out` holds 8 f64 (unaligned store).
            unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn add(self, b: Self) -> Self {
            Z(unsafe { _mm512_add_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn sub(self, b: Self) -> Self {
            Z(unsafe { _mm512_sub_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn mul(self, b: Self) -> Self {
            Z(unsafe { _mm512_mul_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn mul_add(self, b: Self, c: Self) -> Self {
            Z(unsafe { _mm512_fmadd_pd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn mul_sub(self, b: Self, c: Self) -> Self {
            Z(unsafe { _mm512_fmsub_pd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn neg_mul_add(self, b: Self, c: Self) -> Self {
            Z(unsafe { _mm512_fnmadd_pd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn max(self, b: Self) -> Self {
            Z(unsafe { _mm512_max_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn min(self, b: Self) -> Self {
            Z(unsafe { _mm512_min_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn rsqrt(self) -> Self {
            // y0 with |ε| < 2⁻¹⁴; e = 1 − x y0² ≈ 2ε; 1/√x = y0 (1 − e)^{−1/2}
            // = y0 (1 + e/2 + 3e²/8 + 5e³/16 + O(e⁴)): error ≈ (35/128) e⁴ < 1e-17.
            let x = self;
            let y = Z(unsafe { _mm512_rsqrt14_pd(x.0) });
            let e = x.mul(y).neg_mul_add(y, Z::splat(1.0));
            let poly = e
                .mul_add(Z::splat(5.0 / 16.0), Z::splat(3.0 / 8.0))
                .mul_add(e, Z::splat(0.5));
            y.mul(e.mul(poly)).add(y)
        }
        #[inline(always)]
        fn recip(self) -> Self {
            // y0 with |ε| < 2⁻¹⁴; e = 1 − x y0; 1/x = y0 (1 + e + e² + e³ + O(e⁴)).
            let x = self;
            let y = Z(unsafe { _mm512_rcp14_pd(x.0) });
            let e = x.neg_mul_add(y, Z::splat(1.0));
            let p = e.mul_add(e, e).mul_add(e, e);
            y.mul_add(p, y)
        }
        #[inline(always)]
        fn one_minus_exp_neg(self) -> Self {
            // z = −x = k ln2 + r, |r| ≤ ln2/2 (Cody–Waite split of ln2);
            // e^z − 1 = 2^k (e^r − 1) + 2^k − 1, so 1 − e^z = (1 − 2^k) − 2^k p(r).
            const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000); // ln 2 to 32 bits
            const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76); // ln 2 − LN2_HI
            let z = Z::splat(0.0).sub(self);
            let k = Z(unsafe {
                _mm512_roundscale_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(
                    z.mul(Z::splat(std::f64::consts::LOG2_E)).0,
                )
            });
            let r = k.neg_mul_add(Z::splat(LN2_HI), z);
            let r = k.neg_mul_add(Z::splat(LN2_LO), r);
            // p(r) = e^r − 1 = r (1 + r/2! + … + r¹¹/12!), error < r¹³/13! ≈ 2e-16 |r|.
            const INV_FACT: [f64; 12] = [
                1.0,
                1.0 / 2.0,
                1.0 / 6.0,
                1.0 / 24.0,
                1.0 / 120.0,
                1.0 / 720.0,
                1.0 / 5040.0,
                1.0 / 40320.0,
                1.0 / 362880.0,
                1.0 / 3628800.0,
                1.0 / 39916800.0,
                1.0 / 479001600.0,
            ];
            // Estrin's scheme (4 dependent levels instead of Horner's 11: the latency of this
            // chain, not the FMA count, limits the in-core kernel).
            // (No closure here: everything must inline into the `#[target_feature]` caller.)
            macro_rules! c {
                ($i:expr) => {
                    Z::splat(INV_FACT[$i])
                };
            }
            let r2 = r.mul(r);
            let r4 = r2.mul(r2);
            let r8 = r4.mul(r4);
            let e0 = c!(1).mul_add(r, c!(0));
            let e1 = c!(3).mul_add(r, c!(2));
            let e2 = c!(5).mul_add(r, c!(4));
            let e3 = c!(7).mul_add(r, c!(6));
            let e4 = c!(9).mul_add(r, c!(8));
            let e5 = c!(11).mul_add(r, c!(10));
            let f0 = e1.mul_add(r2, e0);
            let f1 = e3.mul_add(r2, e2);
            let f2 = e5.mul_add(r2, e4);
            let q = f2.mul_add(r8, f1.mul_add(r4, f0));
            let p = q.mul(r);
            let two_k = Z(unsafe { _mm512_scalef_pd(_mm512_set1_pd(1.0), k.0) });
            two_k.neg_mul_add(p, Z::splat(1.0).sub(two_k))
        }
        #[inline(always)]
        fn keep_gt(self, thr: Self, a: Self) -> Self {
            Z(unsafe {
                let m = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, thr.0);
                _mm512_maskz_mov_pd(m, a.0)
            })
        }
        #[inline(always)]
        fn all_gt(self, thr: Self) -> bool {
            unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, thr.0) == 0xFF }
        }
    }

    /// # Safety
    /// The CPU must support AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn accumulate(
        model: Model,
        coef: &[SegCoef],
        ranges: &[std::ops::Range<usize>],
        p: &TargetLanes,
        acc: &mut TargetLanes,
    ) {
        super::accumulate_generic::<Z>(model, coef, ranges, p, acc);
    }
}

/// Targets per rayon task: a few vectors, so that 2 threads balance well down to ~100 targets
/// and the per-task overhead stays below 1 % for ≳ 100 segments.
const CHUNK_TARGETS: usize = 4 * LANES;

/// Evaluates targets `start..start + out.len()` into `out` (one task of the direct sum).
fn direct_chunk(prep: &Prepared, targets: &Points, start: usize, out: &mut [[f64; 3]]) {
    let all = 0..prep.len();
    for (v, o) in out.chunks_mut(LANES).enumerate() {
        let first = start + v * LANES;
        let p = gather_lanes(targets, first, o.len());
        let mut acc = [[0.0; LANES]; 3];
        prep.accumulate(std::slice::from_ref(&all), &p, &mut acc);
        for (l, ol) in o.iter_mut().enumerate() {
            *ol = [acc[0][l], acc[1][l], acc[2][l]];
        }
    }
}

/// Loads targets `first..first + n` (n ≤ [`LANES`]) into lanes; missing lanes repeat the last
/// target (their results are discarded; every lane is computed independently).
pub(crate) fn gather_lanes(targets: &Points, first: usize, n: usize) -> TargetLanes {
    let mut p = [[0.0; LANES]; 3];
    for l in 0..LANES {
        let i = first + l.min(n - 1);
        p[0][l] = targets.x[i];
        p[1][l] = targets.y[i];
        p[2][l] = targets.z[i];
    }
    p
}

/// Velocity induced at every target by every segment, direct summation, parallel over chunks
/// of targets (rayon's current pool). `out` has `targets.len()` entries \[m/s\]; it is
/// overwritten. Results do not depend on the number of threads (bitwise).
pub fn induced_velocity(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    out: &mut [[f64; 3]],
) {
    targets.assert_consistent();
    assert_eq!(
        out.len(),
        targets.len(),
        "out must have one entry per target"
    );
    let prep = Prepared::new(segments, core, true);
    out.par_chunks_mut(CHUNK_TARGETS)
        .enumerate()
        .for_each(|(c, o)| direct_chunk(&prep, targets, c * CHUNK_TARGETS, o));
}

/// As [`induced_velocity`] on the calling thread only; bitwise equal to it.
pub fn induced_velocity_serial(
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    out: &mut [[f64; 3]],
) {
    targets.assert_consistent();
    assert_eq!(
        out.len(),
        targets.len(),
        "out must have one entry per target"
    );
    let prep = Prepared::new(segments, core, false);
    for (c, o) in out.chunks_mut(CHUNK_TARGETS).enumerate() {
        direct_chunk(&prep, targets, c * CHUNK_TARGETS, o);
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny deterministic generator for benchmark
/// geometry, so the core crate needs no RNG dependency.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// The next 64 uniformly distributed bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// Deterministic geometry for kernel throughput benchmarks (the CLI `wakegait bench` times
/// it): `n_segments` segments with random midpoints in the unit cube [0, 1]³ m, random
/// directions, lengths uniform in [0.005, 0.05] m and Γ uniform in [−1, 1] m²/s; `n_targets`
/// targets uniform in the same cube. The kernel is branch-free, so its speed does not depend on
/// the geometry.
pub fn kernel_throughput_case(
    n_targets: usize,
    n_segments: usize,
    seed: u64,
) -> (Segments, Points) {
    let mut rng = SplitMix64::new(seed);
    let mut segs = Segments::with_capacity(n_segments);
    for _ in 0..n_segments {
        let m = [rng.next_f64(), rng.next_f64(), rng.next_f64()];
        let len = rng.uniform(0.005, 0.05);
        let (ct, phi) = (
            rng.uniform(-1.0, 1.0),
            rng.uniform(0.0, std::f64::consts::TAU),
        );
        let st = (1.0 - ct * ct).sqrt();
        let h = [
            0.5 * len * st * phi.cos(),
            0.5 * len * st * phi.sin(),
            0.5 * len * ct,
        ];
        segs.push(
            [m[0] - h[0], m[1] - h[1], m[2] - h[2]],
            [m[0] + h[0], m[1] + h[1], m[2] + h[2]],
            rng.uniform(-1.0, 1.0),
        );
    }
    let mut pts = Points::with_capacity(n_targets);
    for _ in 0..n_targets {
        pts.push([rng.next_f64(), rng.next_f64(), rng.next_f64()]);
    }
    (segs, pts)
}

#[cfg(test)]
mod tests {
    //! The portable fallback must agree with the AVX-512 path (CI machines have AVX-512, so
    //! the fallback is otherwise never exercised).
    use super::*;

    #[test]
    fn scalar_fallback_matches_vector_path() {
        let (segs, pts) = kernel_throughput_case(64, 500, 3);
        for core in [
            CoreModel::None,
            CoreModel::default(),
            CoreModel::LambOseen { radius: 1.0 },
            CoreModel::Vatistas { radius: 0.02 },
        ] {
            let prep = Prepared::new(&segs, core, false);
            let ranges = [0..100, 100..prep.len()];
            for first in (0..pts.len()).step_by(LANES) {
                let p = gather_lanes(&pts, first, LANES);
                let mut fast = [[0.0; LANES]; 3];
                prep.accumulate(&ranges, &p, &mut fast);
                let mut slow = [[0.0; LANES]; 3];
                accumulate_generic::<Scalar8>(prep.model, &prep.coef, &ranges, &p, &mut slow);
                for l in 0..LANES {
                    let mag = (0..3).map(|d| slow[d][l].abs()).fold(0.0, f64::max);
                    for d in 0..3 {
                        // 500 terms, each within a few ulp: 1e-12 of the largest component.
                        assert!(
                            (fast[d][l] - slow[d][l]).abs() <= 1e-12 * mag.max(1e-300),
                            "{core:?} target {} comp {d}: {} vs {}",
                            first + l,
                            fast[d][l],
                            slow[d][l]
                        );
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod pins {
    //! Bit pin of the f64 portable fallback (not reachable through a public function on an
    //! AVX-512 machine): FNV-1a over the output bits on `kernel_throughput_case(203, 515, 29)`,
    //! generated on the code before the f64/f32 driver merge (issue 13). A pin, not physics.
    use super::*;

    #[test]
    fn f64_scalar_fallback_is_bitwise_pinned() {
        let (segs, pts) = kernel_throughput_case(203, 515, 29);
        let mut got = Vec::new();
        for core in [
            CoreModel::None,
            CoreModel::LambOseen { radius: 0.01 },
            CoreModel::LambOseen { radius: 10.0 },
            CoreModel::Vatistas { radius: 0.02 },
        ] {
            let prep = Prepared::new(&segs, core, false);
            let all = [0..prep.len()];
            let mut h: u64 = 0xcbf2_9ce4_8422_2325;
            for first in (0..pts.len()).step_by(LANES) {
                let n = LANES.min(pts.len() - first);
                let p = gather_lanes(&pts, first, n);
                let mut acc = [[0.0; LANES]; 3];
                accumulate_generic::<Scalar8>(prep.model, &prep.coef, &all, &p, &mut acc);
                for l in 0..n {
                    for c in acc {
                        for b in c[l].to_bits().to_le_bytes() {
                            h ^= u64::from(b);
                            h = h.wrapping_mul(0x0000_0100_0000_01b3);
                        }
                    }
                }
            }
            got.push(h);
        }
        // Pins (pre-refactor output), in the order of the models above.
        let pins: [u64; 4] = [
            0x7927_991d_b190_577f,
            0x2e23_2b2b_c1e5_aebc,
            0x5196_719e_6265_6fe5,
            0xb10c_374f_b1c1_145d,
        ];
        assert_eq!(got, pins, "f64 scalar fallback output bits changed");
    }
}
