//! The SIMD path of the hot loops, chosen once per process (DESIGN.md §6, "Vector paths").
//!
//! The Biot–Savart kernels and the treecode are written once over lanes (`biot_savart::lanes`)
//! and compiled for each instruction set, and so is the field's vorticity row loop
//! (`field/vorticity_lanes.rs`: pulp `V3` on the AVX2 and AVX-512 paths, `Neon`, or the scalar
//! loop); which one runs is decided here, once, and cached:
//!
//! | path | lanes f64 / f32 | CPUs |
//! |---|---|---|
//! | [`SimdPath::Avx512`] | 8 / 16 | x86-64 with AVX-512F (pulp's `V4`: Zen 4, Ice Lake and later) |
//! | [`SimdPath::Avx2`] | 4 / 8 | x86-64 with AVX2 + FMA (pulp's `V3`: Haswell, Zen 1–3) |
//! | [`SimdPath::Neon`] | 2 / 4 | aarch64 (Apple Silicon, Graviton) |
//! | [`SimdPath::Scalar`] | 1 | any CPU: plain scalar code (also what the others are tested against) |
//!
//! The environment variable `WAKEGAIT_SIMD` = `auto` (default) | `avx512` | `avx2` | `neon` |
//! `scalar` forces a path (tests, benchmarks, reproducing another machine's numbers); a path
//! this CPU cannot run, or an unknown name, is a [`SimdError`] naming what the CPU supports.
//! Front ends call [`check_simd_env`] before any work and report it as invalid input; the core
//! itself then uses [`simd_path`], which never fails.
//!
//! **Models without an AVX-512 body.** The Scully core ([`crate::biot_savart::CoreModel::Scully`])
//! has no AVX-512 kernel (nobody could run one where it was written): on the AVX-512 path its
//! sums run the AVX2 + FMA instantiation ([`without_avx512`]), which every AVX-512F CPU supports
//! (pulp's `V4` implies `V3`); a CPU with AVX-512F but without AVX2 + FMA, if one existed, would
//! get the scalar code. Results of the Scully model on an AVX-512 host are therefore those of
//! the AVX2 path, bitwise.
//!
//! Reproducibility: for one path, results are bitwise the same for any thread count. Between
//! paths the arithmetic differs (fused or not, refined estimates or exact square roots, lane
//! count), so results agree per interaction to ~1e-12 relative in f64 and ~1e-6 in f32.

use std::sync::OnceLock;

/// An instruction-set path of the vector kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimdPath {
    /// AVX-512F (x86-64, pulp's `V4`).
    Avx512,
    /// AVX2 + FMA (x86-64, pulp's `V3`).
    Avx2,
    /// NEON (aarch64).
    Neon,
    /// Portable scalar code.
    Scalar,
}

impl SimdPath {
    /// Every path, fastest first.
    pub const ALL: [SimdPath; 4] = [
        SimdPath::Avx512,
        SimdPath::Avx2,
        SimdPath::Neon,
        SimdPath::Scalar,
    ];

    /// The name used by `WAKEGAIT_SIMD` and in reports.
    pub fn name(self) -> &'static str {
        match self {
            SimdPath::Avx512 => "avx512",
            SimdPath::Avx2 => "avx2",
            SimdPath::Neon => "neon",
            SimdPath::Scalar => "scalar",
        }
    }

    /// True if this CPU can run the path (detected at run time).
    pub fn is_supported(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => pulp::x86::V4::is_available(),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => pulp::x86::V3::is_available(),
            #[cfg(target_arch = "aarch64")]
            SimdPath::Neon => pulp::aarch64::Neon::is_available(),
            SimdPath::Scalar => true,
            #[allow(unreachable_patterns)]
            _ => false,
        }
    }
}

impl std::fmt::Display for SimdPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An unusable `WAKEGAIT_SIMD` value.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "WAKEGAIT_SIMD = {value:?}: {reason}; allowed on this CPU: auto, {}",
    supported_names()
)]
pub struct SimdError {
    /// The value of the variable.
    pub value: String,
    /// Why it cannot be used.
    pub reason: &'static str,
}

/// The names of the paths this CPU supports, comma-separated.
pub(crate) fn supported_names() -> String {
    supported_paths()
        .iter()
        .map(|p| p.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The paths this CPU supports, fastest first (always ends with [`SimdPath::Scalar`]).
pub fn supported_paths() -> Vec<SimdPath> {
    SimdPath::ALL
        .into_iter()
        .filter(|p| p.is_supported())
        .collect()
}

/// The fastest path this CPU supports.
pub fn best_path() -> SimdPath {
    supported_paths()[0]
}

/// Parses a `WAKEGAIT_SIMD` value (`None`: unset) into the path to use on this CPU.
pub fn parse_simd(value: Option<&str>) -> Result<SimdPath, SimdError> {
    let Some(raw) = value else {
        return Ok(best_path());
    };
    let v = raw.trim().to_ascii_lowercase();
    if v.is_empty() || v == "auto" {
        return Ok(best_path());
    }
    let Some(path) = SimdPath::ALL.into_iter().find(|p| p.name() == v) else {
        return Err(SimdError {
            value: raw.to_string(),
            reason: "unknown path (auto, avx512, avx2, neon or scalar)",
        });
    };
    if path.is_supported() {
        Ok(path)
    } else {
        Err(SimdError {
            value: raw.to_string(),
            reason: "this CPU does not support that instruction set",
        })
    }
}

fn cached() -> &'static Result<SimdPath, SimdError> {
    static PATH: OnceLock<Result<SimdPath, SimdError>> = OnceLock::new();
    PATH.get_or_init(|| parse_simd(std::env::var("WAKEGAIT_SIMD").ok().as_deref()))
}

/// Checks `WAKEGAIT_SIMD` (read once per process): the path in use, or why the value cannot
/// be used. Front ends call it first and report the error as invalid input.
pub fn check_simd_env() -> Result<SimdPath, SimdError> {
    cached().clone()
}

/// The path the kernels use: `WAKEGAIT_SIMD` if valid, else the fastest the CPU supports
/// (front ends have refused an invalid value already, see [`check_simd_env`]).
#[inline]
pub fn simd_path() -> SimdPath {
    match cached() {
        Ok(p) => *p,
        Err(_) => best_path(),
    }
}

/// The path a kernel without an AVX-512 body runs when the process's path is `path`: AVX2
/// (if the CPU has it, else scalar) in place of AVX-512, `path` otherwise (module docs,
/// "Models without an AVX-512 body").
pub fn without_avx512(path: SimdPath) -> SimdPath {
    match path {
        SimdPath::Avx512 if SimdPath::Avx2.is_supported() => SimdPath::Avx2,
        SimdPath::Avx512 => SimdPath::Scalar,
        p => p,
    }
}

/// The CPU's model name (`/proc/cpuinfo` on Linux), its vendor/family/model numbers when
/// known, for benchmark reports; "unknown CPU" elsewhere.
pub fn cpu_name() -> String {
    let Ok(info) = std::fs::read_to_string("/proc/cpuinfo") else {
        return format!("unknown CPU ({})", std::env::consts::ARCH);
    };
    let field = |key: &str| {
        info.lines()
            .find(|l| l.split(':').next().is_some_and(|k| k.trim() == key))
            .and_then(|l| l.split_once(':'))
            .map(|(_, v)| v.trim().to_string())
    };
    let name = field("model name")
        .or_else(|| field("CPU part").map(|p| format!("ARM CPU part {p}")))
        .unwrap_or_else(|| format!("unknown CPU ({})", std::env::consts::ARCH));
    match (field("cpu family"), field("model")) {
        (Some(fam), Some(model)) => format!("{name} (family {fam} model {model})"),
        _ => name,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_without_an_avx512_body_run_avx2_in_its_place() {
        // Every AVX-512F CPU has AVX2 + FMA, so on a real AVX-512 host this is AVX2; the
        // scalar fallback only for a CPU that lacks them (the mapping is pure: it runs here).
        let want = if SimdPath::Avx2.is_supported() {
            SimdPath::Avx2
        } else {
            SimdPath::Scalar
        };
        assert_eq!(without_avx512(SimdPath::Avx512), want);
        for p in [SimdPath::Avx2, SimdPath::Neon, SimdPath::Scalar] {
            assert_eq!(without_avx512(p), p);
        }
        if SimdPath::Avx512.is_supported() {
            assert_eq!(without_avx512(SimdPath::Avx512), SimdPath::Avx2);
        }
    }

    #[test]
    fn parse_accepts_auto_and_supported_paths_and_names_the_supported_ones_otherwise() {
        assert_eq!(parse_simd(None), Ok(best_path()));
        assert_eq!(parse_simd(Some("auto")), Ok(best_path()));
        assert_eq!(parse_simd(Some(" Scalar ")), Ok(SimdPath::Scalar));
        for p in supported_paths() {
            assert_eq!(parse_simd(Some(p.name())), Ok(p));
        }
        let e = parse_simd(Some("sse9")).unwrap_err().to_string();
        assert!(e.contains("sse9") && e.contains("scalar"), "{e}");
        for p in SimdPath::ALL.into_iter().filter(|p| !p.is_supported()) {
            let e = parse_simd(Some(p.name())).unwrap_err().to_string();
            assert!(
                e.contains("does not support") && e.contains("scalar"),
                "{e}"
            );
        }
    }
}
