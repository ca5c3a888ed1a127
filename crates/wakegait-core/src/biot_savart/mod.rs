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
//! | [`CoreModel::Scully`] | ρ²/(ρ² + r_c²) | Scully (1975), MIT ASRL TR 178-1; Vatistas, Kozel & Mih (1991), n = 1; PteraSoftware's core |
//!
//! The regularized kernels are written so that no division by |r1×r2|² remains:
//! Lamb–Oseen: g/|r1×r2|² = h(x)/(ℓ² r_c²) with x = ρ²/r_c² and h(x) = (1 − e^{−x})/x, h(0) = 1;
//! Vatistas: g/|r1×r2|² = 1/√(ℓ⁴ r_c⁴ + |r1×r2|⁴); Scully: g/|r1×r2|² = 1/(|r1×r2|² + ℓ² r_c²)
//! (no square root). Every model therefore returns a finite value
//! everywhere: at the end points (velocity 0), on the segment's line (0), at zero distance and
//! for zero-length segments (they induce nothing).
//!
//! A Lamb–Oseen line vortex has its peak tangential velocity at ρ = [`LAMB_OSEEN_PEAK_RADIUS`]·r_c
//! = 1.12091 r_c, where v_max = 0.638 Γ/(2π r_c) (see [`LAMB_OSEEN_ALPHA`]). An infinite
//! Scully line vortex has u_θ = Γ/(2π) · ρ/(ρ² + r_c²), peak Γ/(4π r_c) at ρ = r_c.
//!
//! **AVX-512.** The Scully model has no AVX-512 body: on an AVX-512 host its sums (f64,
//! f32 and the treecode's f32 near field) run the AVX2 + FMA (pulp `V3`) instantiation,
//! which every AVX-512F CPU also supports ([`crate::simd`], "Models without an AVX-512
//! body"); the other models keep their AVX-512 kernels.
//!
//! # Kernels and entry point
//!
//! * [`induced_velocity_with`] — **the** entry point of a velocity sum: chooses direct f64,
//!   direct f32 or the treecode from [`SumOptions`] (summation × precision).
//! * [`segment_velocity`] — scalar reference implementation of one interaction.
//! * [`induced_velocity`] — direct O(N·M) sum in f64, vectorized over targets (8 per SIMD
//!   vector, AVX-512 with run-time detection; portable scalar fallback otherwise) and parallel
//!   over chunks of targets with rayon; [`induced_velocity_serial`] on the calling thread.
//! * [`induced_velocity_f32`] — the same sum in single precision (16 targets per vector,
//!   ≈ 2.5× the throughput, relative errors ≈ 1e-6), [`induced_velocity_f32_serial`].
//!
//! Each target's velocity is the sum over segments **in index order**, computed by the same
//! instruction sequence whatever the target's position in a vector or chunk, so the results are
//! bitwise identical for any thread count (only the instruction set chosen at run time matters).
//!
//! # Module map
//!
//! | file | content |
//! |---|---|
//! | `types.rs` | [`CoreModel`], [`Segments`], [`Points`] |
//! | `sum.rs` | [`SumOptions`], [`Precision`], [`induced_velocity_with`] |
//! | `lanes.rs` | the lane operations (`Real`, `Lanes`, `CodyWaite`: 1 − e^{−x}) and the portable fallback, both precisions |
//! | `driver.rs` | the three-stage segment pipeline, target vectors, rayon chunking, both precisions |
//! | `kernel_f64.rs`, `kernel_f32.rs` | per precision: segment constants, core factors, public sums |
//! | `avx512_f64.rs`, `avx512_f32.rs` | the AVX-512 intrinsics and refinements of each precision |
//! | `near_f32.rs` | the f32 kernel on 8 targets × 2 segments per vector (the treecode's near field) |
//!
//! Units: positions \[m\], circulation [m²/s], velocity \[m/s\], core radius \[m\].

#[cfg(target_arch = "x86_64")]
mod avx512_f32;
#[cfg(target_arch = "x86_64")]
mod avx512_f64;
mod driver;
mod kernel_f32;
mod kernel_f64;
pub(crate) mod lanes;
mod near_f32;
pub(crate) mod pulp_lanes;
mod sum;
mod types;

pub use kernel_f32::{
    induced_velocity_f32, induced_velocity_f32_scalar, induced_velocity_f32_serial,
};
pub use kernel_f64::{induced_velocity, induced_velocity_serial};
pub use sum::{
    Precision, SumMethod, SumOptions, induced_velocity_direct_on, induced_velocity_with,
};
pub use types::{CoreModel, LAMB_OSEEN_ALPHA, LAMB_OSEEN_PEAK_RADIUS, Points, Segments};

pub(crate) use driver::{F64_LANES as LANES, TargetLanes64 as TargetLanes};
pub(crate) use kernel_f64::Prepared;
pub(crate) use near_f32::PairedF32;

/// For the crate's unit tests (the treecode's among them).
#[cfg(test)]
pub(crate) use crate::fixtures::kernel_throughput_case;

pub(crate) const FOUR_PI: f64 = 4.0 * std::f64::consts::PI;
/// Floor for squared lengths \[m²\] so that 1/√ stays finite at the end points.
pub(crate) const TINY_SQ: f64 = 1e-300;
/// Relative threshold for "on the line" of the singular kernel: |r1×r2|² < 1e-24 ℓ⁴.
pub(crate) const ON_LINE_REL: f64 = 1e-24;
/// Above this x = ρ²/r_c², e^{−x} < 2e-22 and is dropped.
pub(crate) const X_MAX: f64 = 50.0;
/// Above this x = ρ²/r_c², e^{−x} < 4.3e-18 < 2⁻⁵⁴ and 1 − e^{−x} rounds to exactly 1.0.
pub(crate) const X_FAST: f64 = 40.0;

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
        CoreModel::Scully { radius } => 1.0 / (c2 + l0sq * radius * radius).max(TINY_SQ),
    };
    let d1 = r0[0] * r1[0] + r0[1] * r1[1] + r0[2] * r1[2];
    let d2 = d1 - l0sq;
    let dot = d1 / n1sq.sqrt() - d2 / n2sq.sqrt();
    let s = gamma / FOUR_PI * factor * dot;
    [s * c[0], s * c[1], s * c[2]]
}

/// True if the AVX-512 kernels run: the CPU has AVX-512F and `WAKEGAIT_SIMD` does not force
/// another path ([`crate::simd::simd_path`]).
#[cfg(target_arch = "x86_64")]
#[cfg_attr(not(test), allow(dead_code))] // the AVX-512 modules' tests
pub(crate) fn has_avx512() -> bool {
    crate::simd::simd_path() == crate::simd::SimdPath::Avx512
}

/// Name of the instruction-set path the kernels use ("avx512", "avx2", "neon" or "scalar"),
/// for benchmark reports (see [`crate::simd`]).
pub fn kernel_isa() -> &'static str {
    crate::simd::simd_path().name()
}
