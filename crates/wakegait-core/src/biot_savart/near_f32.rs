//! The f32 kernel on 8 targets × 2 segments per AVX-512 vector, for the treecode's near field
//! (DESIGN.md §6; the physics, the constants and the precision model are those of
//! `kernel_f32`, whose second and third pipeline stages this reuses unchanged).
//!
//! The treecode evaluates its near field on batches of 8 targets (one f64 vector), while the
//! f32 kernel fills 16 lanes. Here the 16 lanes hold the 8 targets twice,
//! lanes (2i, 2i + 1) = target i, and each step takes two consecutive segments (j, j + 1) of a
//! range: their constants are stored as interleaved pairs (c_j, c_{j+1}) and broadcast as one
//! 64-bit value, so the even lanes see segment j and the odd lanes segment j + 1. A range of
//! odd length ends with a pair (c_last, 0): all-zero constants contribute exactly 0 (as the
//! degenerate segments of `kernel_f32`). Per target, the even and odd lanes are accumulated in
//! f32 over blocks of 32 pairs (64 segments, as in `kernel_f32`), each block sum is widened to
//! f64, and the two f64 lane sums are added at the end: a fixed order that depends on the
//! ranges only (bitwise independent of the thread count).
//!
//! Precision: that of `kernel_f32` (≈ 1e-6 of max |u| for the regularized models; local origin
//! = the centre of the segments' bounding box). Cost: ≈ 47 AVX-512 instructions per 16
//! interactions outside the core (Lamb–Oseen) against ≈ 55 per 8 for the f64 kernel.
//!
//! Other paths (AVX2, NEON, scalar) need no pairing: 8 targets are one AVX2 f32 vector (two
//! NEON vectors, or 8 scalar lanes), so [`PairedF32`] holds the plain `kernel_f32` constants
//! in the caller's order and runs `kernel_f32`'s pulp/scalar body on each range, in blocks of
//! 64 segments per range (issue 17: the near field was f64 there, and the treecode on AVX2 spent
//! ≈ 90 % of its time in it).
//!
//! The Scully model has no AVX-512 body: on an AVX-512 host its near field is laid out and run
//! as on AVX2 (plain constants, pulp `V3`; [`crate::simd`], "Models without an AVX-512 body").
//!
//! Units: positions \[m\], circulation [m²/s], velocity \[m/s\].

use super::driver::{F64_LANES, TargetLanes64};
use super::{CoreModel, Segments};
use std::ops::Range;

/// The constants of two segments, coefficient-major: `[c][0]` of the first, `[c][1]` of the
/// second (see `kernel_f32` for the nine constants).
type PairCoef = [[f32; 2]; 9];

/// Segments prepared for the f32 near-field kernel, in a caller-given order.
pub(crate) struct PairedF32 {
    model: super::driver::Model,
    /// Local origin O \[m\] of the f32 coordinates.
    origin: [f64; 3],
    /// The path the constants were laid out for.
    path: crate::simd::SimdPath,
    /// AVX-512: `even[q]` = segments (2q, 2q + 1); `odd[q]` = (2q + 1, 2q + 2) (a missing
    /// second segment past the end is all zeros). Empty on other paths.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))] // read by the AVX-512 kernel
    even: Vec<PairCoef>,
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    odd: Vec<PairCoef>,
    /// Other paths: the `kernel_f32` constants in order. Empty on AVX-512.
    plain: Vec<super::kernel_f32::SegCoef>,
}

impl PairedF32 {
    /// The segments in the order `order` (indices into `segments`, e.g. the treecode's leaf
    /// order), laid out for the process's path.
    pub(crate) fn from_order(
        segments: &Segments,
        core: CoreModel,
        order: &[usize],
        parallel: bool,
    ) -> Self {
        let p = super::kernel_f32::Prepared32::from_order(segments, core, Some(order), parallel);
        let path = super::driver::Isa::Auto.path_for(p.model);
        if path == crate::simd::SimdPath::Avx512 {
            let c = &p.coef;
            let pair = |i: usize| -> PairCoef {
                let second = c.get(i + 1).copied().unwrap_or([0.0; 9]);
                std::array::from_fn(|k| [c[i][k], second[k]])
            };
            let even = (0..c.len()).step_by(2).map(pair).collect();
            let odd = (1..c.len()).step_by(2).map(pair).collect();
            return Self {
                model: p.model,
                origin: p.origin,
                path,
                even,
                odd,
                plain: Vec::new(),
            };
        }
        Self {
            model: p.model,
            origin: p.origin,
            path,
            even: Vec::new(),
            odd: Vec::new(),
            plain: p.coef,
        }
    }

    /// Adds to `acc` the velocity at the targets `p` (world frame) of the segments in each
    /// range of `ranges` (positions in the order given to [`PairedF32::from_order`]).
    pub(crate) fn accumulate(
        &self,
        ranges: &[Range<usize>],
        p: &TargetLanes64,
        acc: &mut TargetLanes64,
    ) {
        #[cfg(target_arch = "x86_64")]
        if self.path == crate::simd::SimdPath::Avx512 {
            // SAFETY: the AVX-512 layout is only built when AVX-512F was detected (see
            // `from_order`).
            unsafe { avx512::accumulate(self, ranges, p, acc) };
            return;
        }
        let mut p8 = [[0.0f32; F64_LANES]; 3];
        for l in 0..F64_LANES {
            let q = super::kernel_f32::to_local([p[0][l], p[1][l], p[2][l]], self.origin);
            for e in 0..3 {
                p8[e][l] = q[e];
            }
        }
        super::kernel_f32::accumulate_pulp::<F64_LANES>(
            self.path,
            self.model,
            &self.plain,
            ranges,
            &p8,
            acc,
        );
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::super::avx512_f32::Z;
    use super::super::driver::{
        Body, Consts, F32_LANES, Geom, MODEL_LAMB_OSEEN, MODEL_NONE, MODEL_SCULLY, MODEL_VATISTAS,
        Model, stage_geom_with,
    };
    use super::super::kernel_f32::{F32, ON_LINE, TINY, X_CAP, X_FAST, X_MAX, to_local};
    use super::super::lanes::Lanes;
    use super::{F64_LANES, PairCoef, PairedF32, Range, TargetLanes64};
    use std::arch::x86_64::*;

    /// Pairs per f32 partial sum (64 segments, the block of `kernel_f32`).
    const BLOCK_PAIRS: usize = 32;

    /// (c_first, c_second) broadcast to the even and odd lanes.
    #[inline(always)]
    fn splat_pair(v: &[f32; 2]) -> Z {
        // SAFETY: `v` is 8 readable bytes; AVX-512F is enabled in every caller.
        unsafe {
            let bits = std::ptr::read_unaligned(v.as_ptr().cast::<i64>());
            Z(_mm512_castsi512_ps(_mm512_set1_epi64(bits)))
        }
    }

    /// `driver::stage_geom` with the constants of a segment pair.
    #[inline(always)]
    fn stage_geom(s: &PairCoef, p: &[Z; 3], tiny: Z) -> Geom<Z> {
        stage_geom_with::<f32, F32_LANES, Z>(|k| splat_pair(&s[k]), p, tiny)
    }

    #[inline(always)]
    fn stage_accumulate<const M: u8>(g: &Geom<Z>, k: &Consts<Z>, u: &mut [Z; 3]) {
        let s = <F32 as Body<f32, F32_LANES>>::scale::<Z, M>(g, k);
        u[0] = s.mul_add(g.c[0], u[0]);
        u[1] = s.mul_add(g.c[1], u[1]);
        u[2] = s.mul_add(g.c[2], u[2]);
    }

    #[inline(always)]
    fn dot<const M: u8>(g: Geom<Z>, k: &Consts<Z>) -> Geom<Z> {
        <F32 as Body<f32, F32_LANES>>::dot::<Z, M>(g, k)
    }

    /// `driver::pipeline` over segment pairs (three pairs in flight).
    #[inline(always)]
    fn pipeline<const M: u8>(pairs: &[PairCoef], pv: &[Z; 3], k: &Consts<Z>, u: &mut [Z; 3]) {
        let mut it = pairs.iter();
        if let Some(s0) = it.next() {
            let g0 = stage_geom(s0, pv, k.tiny);
            if let Some(s1) = it.next() {
                let mut b = dot::<M>(g0, k);
                let mut a = stage_geom(s1, pv, k.tiny);
                for s in it {
                    let next = stage_geom(s, pv, k.tiny);
                    stage_accumulate::<M>(&b, k, u);
                    b = dot::<M>(a, k);
                    a = next;
                }
                stage_accumulate::<M>(&b, k, u);
                stage_accumulate::<M>(&dot::<M>(a, k), k, u);
            } else {
                stage_accumulate::<M>(&dot::<M>(g0, k), k, u);
            }
        }
    }

    /// Blocks of [`BLOCK_PAIRS`] pairs, each summed in f32 and added to the f64 `acc`.
    #[inline(always)]
    fn blocks<const M: u8>(
        pairs: &[PairCoef],
        pv: &[Z; 3],
        k: &Consts<Z>,
        acc: &mut [[f64; F32_LANES]; 3],
    ) {
        for block in pairs.chunks(BLOCK_PAIRS) {
            let mut u = [Z::zero(); 3];
            pipeline::<M>(block, pv, k, &mut u);
            u[0].add_to_f64(&mut acc[0]);
            u[1].add_to_f64(&mut acc[1]);
            u[2].add_to_f64(&mut acc[2]);
        }
    }

    #[inline(always)]
    fn ranges_model<const M: u8>(
        prep: &PairedF32,
        ranges: &[Range<usize>],
        pv: &[Z; 3],
        acc: &mut [[f64; F32_LANES]; 3],
    ) {
        let k = Consts {
            zero: Z::zero(),
            tiny: Z::splat(TINY),
            one: Z::splat(1.0),
            on_line: Z::splat(ON_LINE),
            xmax: Z::splat(X_MAX),
            xfast: Z::splat(X_FAST),
            xcap: Z::splat(X_CAP),
        };
        for r in ranges {
            let (s, n) = (r.start, r.len());
            if n == 0 {
                continue;
            }
            let table = if s % 2 == 0 { &prep.even } else { &prep.odd };
            let q = s / 2;
            let full = n / 2;
            blocks::<M>(&table[q..q + full], pv, &k, acc);
            if n % 2 == 1 {
                // The last segment with an all-zero partner (contributes exactly 0).
                let mut last = table[q + full];
                for c in last.iter_mut() {
                    c[1] = 0.0;
                }
                blocks::<M>(std::slice::from_ref(&last), pv, &k, acc);
            }
        }
    }

    /// # Safety
    /// The CPU must support AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn accumulate(
        prep: &PairedF32,
        ranges: &[Range<usize>],
        p: &TargetLanes64,
        out: &mut TargetLanes64,
    ) {
        let mut p16 = [[0.0f32; F32_LANES]; 3];
        for l in 0..F64_LANES {
            let q = to_local([p[0][l], p[1][l], p[2][l]], prep.origin);
            for e in 0..3 {
                p16[e][2 * l] = q[e];
                p16[e][2 * l + 1] = q[e];
            }
        }
        let pv = [Z::load(&p16[0]), Z::load(&p16[1]), Z::load(&p16[2])];
        let mut acc = [[0.0f64; F32_LANES]; 3];
        match prep.model {
            Model::None => ranges_model::<MODEL_NONE>(prep, ranges, &pv, &mut acc),
            Model::LambOseen => ranges_model::<MODEL_LAMB_OSEEN>(prep, ranges, &pv, &mut acc),
            Model::Vatistas => ranges_model::<MODEL_VATISTAS>(prep, ranges, &pv, &mut acc),
            // Never laid out for AVX-512 (`from_order`); the arm keeps the match total.
            Model::Scully => ranges_model::<MODEL_SCULLY>(prep, ranges, &pv, &mut acc),
        }
        for e in 0..3 {
            for l in 0..F64_LANES {
                out[e][l] += acc[e][2 * l] + acc[e][2 * l + 1];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    //! The paired f32 near-field kernel against the f64 kernel on the same ranges.
    use super::*;
    use crate::biot_savart::Prepared;
    use crate::fixtures::kernel_throughput_case;

    #[test]
    fn paired_f32_matches_the_f64_kernel_on_ranges_of_any_parity() {
        // Random cloud in the unit cube, Lamb–Oseen r_c = 0.01 m and Vatistas and singular
        // cores, a permuted order and ranges with even and odd starts and lengths (including
        // length 1 and 0). f32 rounding of the geometry gives ≈ 2e-6 of max |u| (regularized)
        // and ≈ 1e-5 (singular, see `kernel_f32`): bounds 2e-5 and 1e-4.
        let (segs, pts) = kernel_throughput_case(64, 301, 11);
        let order: Vec<usize> = (0..segs.len()).map(|i| (i * 37) % segs.len()).collect();
        let ranges = vec![0..7, 8..9, 9..9, 13..40, 41..42, 51..300, 300..301];
        for (core, bound) in [
            (CoreModel::LambOseen { radius: 0.01 }, 2e-5),
            (CoreModel::Vatistas { radius: 0.01 }, 2e-5),
            (CoreModel::Scully { radius: 0.01 }, 2e-5),
            (CoreModel::None, 1e-4),
        ] {
            let p32 = PairedF32::from_order(&segs, core, &order, false);
            let p64 = Prepared::from_order(&segs, core, Some(&order), false);
            let (mut err, mut umax): (f64, f64) = (0.0, 0.0);
            for c in 0..pts.len() / F64_LANES {
                let mut p = [[0.0; F64_LANES]; 3];
                for l in 0..F64_LANES {
                    let q = pts.get(c * F64_LANES + l);
                    for e in 0..3 {
                        p[e][l] = q[e];
                    }
                }
                let (mut a32, mut a64) = ([[0.0; F64_LANES]; 3], [[0.0; F64_LANES]; 3]);
                p32.accumulate(&ranges, &p, &mut a32);
                p64.accumulate(&ranges, &p, &mut a64);
                for l in 0..F64_LANES {
                    let d: f64 = (0..3).map(|e| (a32[e][l] - a64[e][l]).powi(2)).sum();
                    let u: f64 = (0..3).map(|e| a64[e][l].powi(2)).sum();
                    err = err.max(d.sqrt());
                    umax = umax.max(u.sqrt());
                }
            }
            assert!(umax > 0.0);
            assert!(err <= bound * umax, "{core:?}: {:e}", err / umax);
            assert!(err > 0.0, "{core:?}: f32 identical to f64?");
        }
    }
}
