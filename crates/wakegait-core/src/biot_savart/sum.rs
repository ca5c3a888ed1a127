//! The one entry point of a Biot–Savart velocity sum (DESIGN.md §6):
//! u(x_i) = Σ_j K(x_i; A_j, B_j, Γ_j, r_c,j) over all segments j at every target i, evaluated
//! by one of three methods chosen here and nowhere else:
//!
//! | [`Summation`] | [`Precision::F64`] | [`Precision::F32`] |
//! |---|---|---|
//! | `Direct` | direct f64 ([`induced_velocity`]) | direct f32 ([`induced_velocity_f32`]) |
//! | `Treecode(p)` | treecode (f64) | treecode (f64) |
//! | `Auto { thresholds, .. }` | treecode if N·M ≥ `f64_direct`, else direct f64 | treecode if N·M ≥ `f32_direct`, else direct f32 |
//!
//! N segments, M targets. `Auto`'s thresholds ([`crate::treecode::AutoThresholds`]) are by default the measured
//! row of the SIMD path in use ([`crate::treecode::AutoThresholds::for_path`], [`crate::simd::simd_path`]): the
//! break-even of tree and direct sum depends on how fast each runs on that instruction set, so
//! the same case may be summed directly on one path and by the treecode on another (results
//! then differ within the treecode's tolerance, not by round-off only); forcing the path
//! (`WAKEGAIT_SIMD`) gives the same choice on every machine, and `Direct` or `Treecode` pin it. The treecode ([`crate::treecode`], Lindsay & Krasny 2001) is f64
//! only; its error is bounded by its tolerance relative to max |u|. The f32 direct sum has
//! relative errors ≈ 1e-6 of max |u| (see [`induced_velocity_f32`]). Every method is
//! parallel over targets on rayon's current pool and bitwise independent of the thread count.
//!
//! Mirror symmetry is not folded in here: which target is the mirror image of which, and which
//! component flips, is a property of the wake's lattice (column j ↔ n − j of a row, the centre
//! column's v = 0), so [`crate::wake::Wake::induced_velocity`] passes the half of its points as
//! the targets and mirrors the result itself.
//!
//! Units: positions \[m\], circulation [m²/s], velocity \[m/s\].

use super::{CoreModel, Points, Segments, induced_velocity, induced_velocity_f32};
use crate::simd::SimdPath;
use crate::treecode::{Summation, TreecodeParams, induced_velocity_treecode};

/// Arithmetic of the direct Biot–Savart sums.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Precision {
    /// f64 kernel ([`induced_velocity`]).
    F64,
    /// f32 kernel ([`induced_velocity_f32`], ≈ 2.5× the throughput, errors ≈ 1e-6 of the
    /// largest velocity) for direct sums; treecode sums stay f64 (default: these errors are
    /// far below the wake's discretization error).
    #[default]
    F32,
}

/// How a velocity sum is evaluated: the kernel's core model, the summation and the precision
/// of direct sums. The default is the wake's: Lamb–Oseen r_c = 0.01 m, [`Summation::Auto`],
/// [`Precision::F32`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SumOptions {
    /// Vortex core model (per-segment radii, if any, come with the [`Segments`]).
    pub core: CoreModel,
    /// Direct, treecode or automatic choice by the interaction count.
    pub summation: Summation,
    /// Arithmetic of direct sums (the treecode is f64).
    pub precision: Precision,
}

impl SumOptions {
    /// Direct f64 summation with `core` (the reference of every other method).
    pub fn direct_f64(core: CoreModel) -> Self {
        Self {
            core,
            summation: Summation::Direct,
            precision: Precision::F64,
        }
    }

    /// The method a sum of `n_segments` × `n_targets` interactions uses on the SIMD path in
    /// use (table in the module docs).
    pub fn method(&self, n_segments: usize, n_targets: usize) -> SumMethod {
        self.method_on(crate::simd::simd_path(), n_segments, n_targets)
    }

    /// The method the same sum would use on `path` (tests and benchmarks; `path` need not be
    /// supported by this CPU).
    pub fn method_on(&self, path: SimdPath, n_segments: usize, n_targets: usize) -> SumMethod {
        match (
            self.summation
                .tree_on(path, n_segments, n_targets, self.precision),
            self.precision,
        ) {
            (Some(p), _) => SumMethod::Treecode(p),
            (None, Precision::F64) => SumMethod::DirectF64,
            (None, Precision::F32) => SumMethod::DirectF32,
        }
    }
}

/// A resolved summation method (see [`SumOptions::method`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SumMethod {
    /// Direct sum in f64.
    DirectF64,
    /// Direct sum in f32 arithmetic (f64 in and out).
    DirectF32,
    /// Treecode (f64) with these parameters.
    Treecode(TreecodeParams),
}

/// Velocity \[m/s\] induced at every target by all segments, by the method `opts` selects
/// ([`SumOptions::method`]); `out` has `targets.len()` entries and is overwritten. Parallel
/// over targets on rayon's current pool; results do not depend on the number of threads.
///
/// Panics if `out.len() != targets.len()` or the arrays of `segments` or `targets` differ in
/// length (caller bugs, not user input).
pub fn induced_velocity_with(
    segments: &Segments,
    targets: &Points,
    opts: &SumOptions,
    out: &mut [[f64; 3]],
) {
    match opts.method(segments.len(), targets.len()) {
        SumMethod::DirectF64 => induced_velocity(segments, targets, opts.core, out),
        SumMethod::DirectF32 => induced_velocity_f32(segments, targets, opts.core, out),
        SumMethod::Treecode(p) => {
            induced_velocity_treecode(segments, targets, opts.core, &p, out);
        }
    }
}

/// The direct sum in `precision` on the SIMD path `path` (not the process's choice): for
/// tests that check every path the CPU has, and for benchmark rows per path. `parallel`: on
/// rayon's current pool, else on the calling thread (bitwise the same). `out` has
/// `targets.len()` entries \[m/s\] and is overwritten.
///
/// Errors if this CPU does not support `path` (the message names the paths it does support).
pub fn induced_velocity_direct_on(
    path: crate::simd::SimdPath,
    precision: Precision,
    segments: &Segments,
    targets: &Points,
    core: CoreModel,
    parallel: bool,
    out: &mut [[f64; 3]],
) -> Result<(), crate::simd::SimdError> {
    if !path.is_supported() {
        return Err(crate::simd::SimdError {
            value: path.name().to_string(),
            reason: "this CPU does not support that instruction set",
        });
    }
    let isa = super::driver::Isa::Path(path);
    match precision {
        Precision::F64 => super::kernel_f64::run_isa(segments, targets, core, out, parallel, isa),
        Precision::F32 => super::kernel_f32::run_isa(segments, targets, core, out, parallel, isa),
    }
    Ok(())
}
