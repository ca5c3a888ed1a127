//! The error function erf(x) = 2/√π ∫₀ˣ e^{−t²} dt and erfc(x) = 1 − erf(x), for the
//! Gaussian-filament vorticity of [`crate::field::vorticity`] (DESIGN.md §7).
//!
//! W. J. Cody's rational Chebyshev approximations (Cody, "Rational Chebyshev approximations for
//! the error function", Math. Comp. 23 (1969) 631–637; coefficients of the Netlib SPECFUN
//! routine CALERF), in three ranges of y = |x|:
//!
//! - y ≤ 0.46875: erf(x) = x·P(x²)/Q(x²);
//! - 0.46875 < y ≤ 4: erfc(y) = e^{−y²}·R₁(y);
//! - y > 4: erfc(y) = e^{−y²}/y·(1/√π + R₂(1/y²)/y²), underflowing to 0 beyond y ≈ 26.5.
//!
//! e^{−y²} is computed as e^{−y₁²}·e^{−(y−y₁)(y+y₁)} with y₁ = ⌊16y⌋/16 (Cody's split, which
//! keeps the tail's relative accuracy). `exp_erfc` fuses a Gaussian factor e^{−q} into the
//! same exponential for the filament kernel. Tested against `libm` to 4e−16 absolute (erf) and
//! 4e−15 relative (erfc) in `tests/validation_field.rs`.

/// The error function erf(x) = 2/√π ∫₀ˣ e^{−t²} dt (Cody 1969; see the module docs).
pub fn erf(x: f64) -> f64 {
    cody::calerf(x, false)
}

/// The complementary error function erfc(x) = 1 − erf(x), accurate in relative terms in the
/// tail up to x ≈ 26.5, beyond which it underflows to 0.
pub fn erfc(x: f64) -> f64 {
    cody::calerf(x, true)
}

/// e^{−q}·erfc(x) for x ≥ 0 with one exp (relative error ~ (q + x²)·ε, i.e. ≤ 1e−14 within a
/// 9σ cutoff). Public for the tests of the SIMD lanes (`field::vorticity::exp_erfc_on`).
#[inline]
pub fn exp_erfc(q: f64, x: f64) -> f64 {
    cody::exp_erfc(q, x)
}

pub(in crate::field) mod cody {
    //! W. J. Cody's CALERF (Netlib SPECFUN), Math. Comp. 23 (1969) 631–637. The coefficients
    //! are kept at their published precision.
    #![allow(clippy::excessive_precision)]

    /// 1/√π.
    pub(in crate::field) const SQRPI: f64 = 5.6418958354775628695e-1;
    pub(in crate::field) const THRESH: f64 = 0.46875;
    pub(in crate::field) const XSMALL: f64 = 1.11e-16;
    /// erfc(x) underflows beyond this.
    pub(in crate::field) const XBIG: f64 = 26.543;

    pub(in crate::field) const A: [f64; 5] = [
        3.16112374387056560e00,
        1.13864154151050156e02,
        3.77485237685302021e02,
        3.20937758913846947e03,
        1.85777706184603153e-1,
    ];
    pub(in crate::field) const B: [f64; 4] = [
        2.36012909523441209e01,
        2.44024637934444173e02,
        1.28261652607737228e03,
        2.84423683343917062e03,
    ];
    pub(in crate::field) const C: [f64; 9] = [
        5.64188496988670089e-1,
        8.88314979438837594e00,
        6.61191906371416295e01,
        2.98635138197400131e02,
        8.81952221241769090e02,
        1.71204761263407058e03,
        2.05107837782607147e03,
        1.23033935479799725e03,
        2.15311535474403846e-8,
    ];
    pub(in crate::field) const D: [f64; 8] = [
        1.57449261107098347e01,
        1.17693950891312499e02,
        5.37181101862009858e02,
        1.62138957456669019e03,
        3.29079923573345963e03,
        4.36261909014324716e03,
        3.43936767414372164e03,
        1.23033935480374942e03,
    ];
    pub(in crate::field) const P: [f64; 6] = [
        3.05326634961232344e-1,
        3.60344899949804439e-1,
        1.25781726111229246e-1,
        1.60837851487422766e-2,
        6.58749161529837803e-4,
        1.63153871373020978e-2,
    ];
    pub(in crate::field) const Q: [f64; 5] = [
        2.56852019228982242e00,
        1.87295284992346047e00,
        5.27905102951428412e-1,
        6.05183413124413191e-2,
        2.33520497626869185e-3,
    ];

    /// erf(x) for |x| ≤ THRESH.
    #[inline]
    fn erf_small(x: f64) -> f64 {
        let y = x.abs();
        let ysq = if y > XSMALL { y * y } else { 0.0 };
        let mut xnum = A[4] * ysq;
        let mut xden = ysq;
        for i in 0..3 {
            xnum = (xnum + A[i]) * ysq;
            xden = (xden + B[i]) * ysq;
        }
        x * (xnum + A[3]) / (xden + B[3])
    }

    /// R(y) = erfc(y)·e^{y²} for THRESH < y ≤ 4.
    #[inline]
    fn erfc_mid(y: f64) -> f64 {
        let mut xnum = C[8] * y;
        let mut xden = y;
        for i in 0..7 {
            xnum = (xnum + C[i]) * y;
            xden = (xden + D[i]) * y;
        }
        (xnum + C[7]) / (xden + D[7])
    }

    /// R(y) = erfc(y)·e^{y²} for y > 4.
    #[inline]
    fn erfc_tail(y: f64) -> f64 {
        let ysq = 1.0 / (y * y);
        let mut xnum = P[5] * ysq;
        let mut xden = ysq;
        for i in 0..4 {
            xnum = (xnum + P[i]) * ysq;
            xden = (xden + Q[i]) * ysq;
        }
        (SQRPI - ysq * (xnum + P[4]) / (xden + Q[4])) / y
    }

    /// exp(−y²)·r computed as exp(−y₁²)·exp(−(y−y₁)(y+y₁)) with y₁ = ⌊16y⌋/16, Cody's split
    /// that keeps the relative accuracy of the tail.
    #[inline]
    fn scaled(y: f64, r: f64) -> f64 {
        let ysq = (y * 16.0).trunc() / 16.0;
        let del = (y - ysq) * (y + ysq);
        (-ysq * ysq).exp() * (-del).exp() * r
    }

    pub(super) fn calerf(x: f64, complement: bool) -> f64 {
        let y = x.abs();
        if y <= THRESH {
            let r = erf_small(x);
            return if complement { 1.0 - r } else { r };
        }
        // erfc(|x|)
        let r = if y <= 4.0 {
            scaled(y, erfc_mid(y))
        } else if y < XBIG {
            scaled(y, erfc_tail(y))
        } else if y.is_nan() {
            return f64::NAN;
        } else {
            0.0
        };
        match (complement, x < 0.0) {
            (false, false) => (0.5 - r) + 0.5,
            (false, true) => -((0.5 - r) + 0.5),
            (true, false) => r,
            (true, true) => 2.0 - r,
        }
    }

    /// e^{−q}·erfc(x) for x ≥ 0, with one exp (relative error ~ (q + x²)·ε, i.e. ≤ 1e−14
    /// within a 9σ cutoff).
    #[inline]
    pub(super) fn exp_erfc(q: f64, x: f64) -> f64 {
        if x <= THRESH {
            (-q).exp() * (1.0 - erf_small(x))
        } else if x <= 4.0 {
            (-(q + x * x)).exp() * erfc_mid(x)
        } else if x < XBIG {
            (-(q + x * x)).exp() * erfc_tail(x)
        } else {
            0.0
        }
    }
}
