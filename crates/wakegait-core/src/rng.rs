//! SplitMix64 (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number generators",
//! OOPSLA): the crate's tiny deterministic generator (seeded design searches, benchmark and test
//! geometry), so the core needs no RNG dependency. State x ← x + 0x9E3779B97F4A7C15, output a
//! 64-bit mix of x; uniform doubles from the top 53 bits. Not public API: the design module
//! uses it, and the `bench-fixtures` feature re-exports it for tests and benchmarks.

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
    #[cfg_attr(not(any(test, feature = "bench-fixtures")), allow(dead_code))]
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}
