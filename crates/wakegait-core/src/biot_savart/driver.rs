//! The direct-sum driver shared by the f64 and f32 kernels (DESIGN.md §6): the three-stage
//! software pipeline over segments, the target vectors and their tails, and the rayon chunking.
//!
//! For a segment with constants A, r0 = B − A, ℓ² = |r0|², m1, m2 and a target vector P, the
//! first stage forms r1 = P − A, r2 = r1 − r0, c = r1 × r2, |c|², |r1|² + tiny, |r2|² + tiny,
//! d1 = r0·r1 and d2 = d1 − ℓ² = r0·r2; the second (per precision and core model, [`Body`])
//! takes the square roots, the third scales: u += s · c with s = Γ/(4π) g(ρ)/|c|² · dot,
//! dot = r0·(r1/|r1| − r2/|r2|) (Katz & Plotkin 2001, ch. 10). One interaction is a ~70-cycle
//! dependency chain, so three segments are in flight: geometry of j+2, square roots of j+1,
//! core factor and accumulation of j.
//!
//! Determinism: each target's velocity is the sum over segments **in index order**, computed by
//! the same instruction sequence whatever the target's lane, vector or chunk (tail lanes repeat
//! the last target and are discarded), so results are bitwise independent of the thread count
//! and of which other targets are evaluated; only the instruction set chosen at run time
//! ([`Isa`]) matters.
//!
//! Inlining: every function on the hot path is `#[inline(always)]` and free of closures, so
//! that it compiles inside the `#[target_feature(enable = "avx512f")]` entry of each precision
//! (an out-of-line SIMD helper would lose the feature).

use super::Points;
use super::lanes::{Lanes, Real};
use rayon::prelude::*;

/// Targets per f64 vector (AVX-512 f64 lanes; the fallback mimics it).
pub(crate) const F64_LANES: usize = 8;
/// Targets per f32 vector (AVX-512 f32 lanes; the fallback mimics it).
pub(crate) const F32_LANES: usize = 16;

/// One f64 target vector: x, y, z of [`F64_LANES`] targets \[m\] (also its accumulators).
pub(crate) type TargetLanes64 = [[f64; F64_LANES]; 3];

/// Which kernel body is compiled for a prepared segment set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Model {
    /// Singular kernel.
    None,
    /// Lamb–Oseen core.
    LambOseen,
    /// Vatistas n = 2 core.
    Vatistas,
    /// Scully (Vatistas n = 1) core; no AVX-512 body (the AVX-512 path runs AVX2's).
    Scully,
}

/// [`Model::None`] as a const-generic parameter of the kernel bodies.
pub(crate) const MODEL_NONE: u8 = 0;
/// [`Model::LambOseen`] as a const-generic parameter.
pub(crate) const MODEL_LAMB_OSEEN: u8 = 1;
/// [`Model::Vatistas`] as a const-generic parameter.
pub(crate) const MODEL_VATISTAS: u8 = 2;
/// [`Model::Scully`] as a const-generic parameter.
pub(crate) const MODEL_SCULLY: u8 = 3;

/// Instruction set request: `Auto` takes the process's path ([`crate::simd::simd_path`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Isa {
    /// The path chosen for the process (`WAKEGAIT_SIMD`, else the fastest the CPU has).
    Auto,
    /// The portable fallback whatever the CPU (tests).
    Scalar,
    /// This path; the caller has checked that the CPU supports it
    /// ([`crate::simd::SimdPath::is_supported`]).
    Path(crate::simd::SimdPath),
}

impl Isa {
    /// The path to run.
    #[inline]
    pub(crate) fn path(self) -> crate::simd::SimdPath {
        match self {
            Isa::Auto => crate::simd::simd_path(),
            Isa::Scalar => crate::simd::SimdPath::Scalar,
            Isa::Path(p) => p,
        }
    }

    /// The path for the kernels of `model`: [`Isa::path`], except that a model without an
    /// AVX-512 body ([`Model::has_avx512_body`]) runs AVX2 in place of AVX-512
    /// ([`crate::simd::without_avx512`]).
    pub(crate) fn path_for(self, model: Model) -> crate::simd::SimdPath {
        if model.has_avx512_body() {
            self.path()
        } else {
            crate::simd::without_avx512(self.path())
        }
    }
}

impl Model {
    /// False for the Scully model, whose sums run the AVX2 body on an AVX-512 host (module
    /// docs of [`crate::simd`]).
    pub(crate) fn has_avx512_body(self) -> bool {
        !matches!(self, Model::Scully)
    }
}

/// Geometry of one segment at the target lanes (first pipeline stage).
#[derive(Clone, Copy)]
pub(crate) struct Geom<V> {
    /// r1 × r2 \[m²\].
    pub(crate) c: [V; 3],
    /// |r1 × r2|² [m⁴].
    pub(crate) c2: V,
    /// |r1|² + tiny, |r2|² + tiny \[m²\] (the second stage may reuse them, see [`Body`]).
    pub(crate) n1sq: V,
    pub(crate) n2sq: V,
    /// r0·r1, r0·r2 \[m²\]; after the second stage `d1` holds dot = r0·(r1/|r1| − r2/|r2|)
    /// \[m\] (or what the precision's [`Body`] documents).
    pub(crate) d1: V,
    pub(crate) d2: V,
    /// The segment's model constants m1, m2 (per precision and model).
    pub(crate) m1: V,
    pub(crate) m2: V,
}

/// Broadcast constants of the kernel body (each precision uses those it needs).
#[derive(Clone, Copy)]
pub(crate) struct Consts<V> {
    /// 0.
    pub(crate) zero: V,
    /// Added to squared lengths so that 1/√ stays finite at exact zeros.
    pub(crate) tiny: V,
    /// 1.
    pub(crate) one: V,
    /// Singular model's on-line threshold (f32).
    pub(crate) on_line: V,
    /// Clamp of x = ρ²/r_c² before the exponential.
    pub(crate) xmax: V,
    /// Above this x, 1 − e^{−x} rounds to exactly 1 and the exponential is skipped.
    pub(crate) xfast: V,
    /// Vatistas and Scully cap on x (f32).
    pub(crate) xcap: V,
}

/// The precision- and model-specific second and third stages.
pub(crate) trait Body<T: Real, const N: usize> {
    /// Software-pipelined over three segments ([`pipeline`]), or one segment at a time,
    /// leaving the overlap to the out-of-order core (fewer live registers: the 16 of AVX2).
    const PIPELINED: bool = true;
    /// Second stage: the square roots (`d1` := dot, or the precision's documented variant).
    fn dot<V: Lanes<T, N>, const M: u8>(g: Geom<V>, c: &Consts<V>) -> Geom<V>;
    /// Third stage's scale s, so that u += s · (r1 × r2).
    fn scale<V: Lanes<T, N>, const M: u8>(g: &Geom<V>, c: &Consts<V>) -> V;
}

/// First pipeline stage for segment constants `s` = [A, r0, ℓ², m1, m2] at targets `p`.
#[inline(always)]
pub(crate) fn stage_geom<T: Real, const N: usize, V: Lanes<T, N>>(
    s: &[T; 9],
    p: &[V; 3],
    tiny: V,
) -> Geom<V> {
    stage_geom_with(|k| V::splat(s[k]), p, tiny)
}

/// [`stage_geom`] with the segment constant k as a vector `s(k)` (one segment broadcast to
/// every lane, or, in `near_f32`, a segment pair to the even and odd lanes).
#[inline(always)]
pub(crate) fn stage_geom_with<T: Real, const N: usize, V: Lanes<T, N>>(
    s: impl Fn(usize) -> V,
    p: &[V; 3],
    tiny: V,
) -> Geom<V> {
    let r1x = p[0].sub(s(0));
    let r1y = p[1].sub(s(1));
    let r1z = p[2].sub(s(2));
    let r0x = s(3);
    let r0y = s(4);
    let r0z = s(5);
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
        // + tiny instead of max(·, tiny): free inside the FMA chain, and it changes the result
        // only where |r|² is of the order of tiny.
        n1sq: r1x.mul_add(r1x, r1y.mul_add(r1y, r1z.mul_add(r1z, tiny))),
        n2sq: r2x.mul_add(r2x, r2y.mul_add(r2y, r2z.mul_add(r2z, tiny))),
        d1,
        d2: d1.sub(s(6)),
        m1: s(7),
        m2: s(8),
    }
}

/// Third pipeline stage: u += s · (r1 × r2).
#[inline(always)]
fn stage_accumulate<T: Real, const N: usize, V: Lanes<T, N>, B: Body<T, N>, const M: u8>(
    g: &Geom<V>,
    k: &Consts<V>,
    u: &mut [V; 3],
) {
    let s = B::scale::<V, M>(g, k);
    u[0] = s.mul_add(g.c[0], u[0]);
    u[1] = s.mul_add(g.c[1], u[1]);
    u[2] = s.mul_add(g.c[2], u[2]);
}

/// Adds to `u` the velocity at the targets `pv` of the segments `segs`, in order, pipelined
/// over three segments (see the module docs).
#[inline(always)]
pub(crate) fn pipeline<'a, T, const N: usize, V, B, const M: u8>(
    mut segs: impl Iterator<Item = &'a [T; 9]>,
    pv: &[V; 3],
    k: &Consts<V>,
    u: &mut [V; 3],
) where
    T: Real + 'a,
    V: Lanes<T, N>,
    B: Body<T, N>,
{
    // Written without closures or Option combinators (see the module docs on inlining).
    if !B::PIPELINED {
        for s in segs {
            let g = B::dot::<V, M>(stage_geom(s, pv, k.tiny), k);
            stage_accumulate::<T, N, V, B, M>(&g, k, u);
        }
        return;
    }
    if let Some(s0) = segs.next() {
        let g0 = stage_geom(s0, pv, k.tiny);
        if let Some(s1) = segs.next() {
            let mut b = B::dot::<V, M>(g0, k);
            let mut a = stage_geom(s1, pv, k.tiny);
            for s in segs {
                let next = stage_geom(s, pv, k.tiny);
                stage_accumulate::<T, N, V, B, M>(&b, k, u);
                b = B::dot::<V, M>(a, k);
                a = next;
            }
            stage_accumulate::<T, N, V, B, M>(&b, k, u);
            stage_accumulate::<T, N, V, B, M>(&B::dot::<V, M>(a, k), k, u);
        } else {
            stage_accumulate::<T, N, V, B, M>(&B::dot::<V, M>(g0, k), k, u);
        }
    }
}

/// Loads targets `first..first + n` (1 ≤ n ≤ N) into lanes, each point mapped by `to_lane`
/// (identity in f64, the local f32 frame in f32); missing lanes repeat the last target (their
/// results are discarded; every lane is computed independently).
#[inline]
pub(crate) fn gather<T: Real, const N: usize>(
    targets: &Points,
    first: usize,
    n: usize,
    to_lane: impl Fn([f64; 3]) -> [T; 3],
) -> [[T; N]; 3] {
    let mut p = [[T::ZERO; N]; 3];
    for l in 0..N {
        let q = to_lane(targets.get(first + l.min(n - 1)));
        p[0][l] = q[0];
        p[1][l] = q[1];
        p[2][l] = q[2];
    }
    p
}

/// A prepared segment set of one precision, evaluated one vector of N targets at a time.
pub(crate) trait VectorKernel<const N: usize>: Sync {
    /// Velocity \[m/s\] at targets `first..first + n` (1 ≤ n ≤ N; lanes ≥ n are don't-care).
    fn eval(&self, targets: &Points, first: usize, n: usize, isa: Isa) -> [[f64; N]; 3];
}

/// Evaluates targets `start..start + out.len()` into `out` (one task of the direct sum).
fn direct_chunk<const N: usize, K: VectorKernel<N>>(
    kernel: &K,
    targets: &Points,
    start: usize,
    out: &mut [[f64; 3]],
    isa: Isa,
) {
    for (v, o) in out.chunks_mut(N).enumerate() {
        let acc = kernel.eval(targets, start + v * N, o.len(), isa);
        for (l, ol) in o.iter_mut().enumerate() {
            *ol = [acc[0][l], acc[1][l], acc[2][l]];
        }
    }
}

/// Panics unless `out` has one entry per target and `targets` is consistent (internal bugs of
/// the caller, not user errors).
pub(crate) fn check_io(targets: &Points, out: &[[f64; 3]]) {
    targets.assert_consistent();
    assert_eq!(
        out.len(),
        targets.len(),
        "out must have one entry per target"
    );
}

/// The direct sum at all targets into `out` (overwritten), in tasks of 4 vectors: on rayon's
/// current pool if `parallel`, else on the calling thread (bitwise the same). Four vectors per
/// task let 2 threads balance down to ~100 targets with < 1 % task overhead for ≳ 100 segments.
pub(crate) fn run<const N: usize, K: VectorKernel<N>>(
    kernel: &K,
    targets: &Points,
    out: &mut [[f64; 3]],
    parallel: bool,
    isa: Isa,
) {
    let chunk = 4 * N;
    if parallel {
        out.par_chunks_mut(chunk)
            .enumerate()
            .for_each(|(c, o)| direct_chunk(kernel, targets, c * chunk, o, isa));
    } else {
        for (c, o) in out.chunks_mut(chunk).enumerate() {
            direct_chunk(kernel, targets, c * chunk, o, isa);
        }
    }
}

/// `(0..n).map(one).collect()`, on rayon's current pool if `parallel` (same result).
pub(crate) fn collect_coef<C: Send>(
    n: usize,
    parallel: bool,
    one: impl Fn(usize) -> C + Sync + Send,
) -> Vec<C> {
    if parallel {
        (0..n).into_par_iter().map(one).collect()
    } else {
        (0..n).map(one).collect()
    }
}
