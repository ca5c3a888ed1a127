//! Unsteady lifting line with Wagner's function in state-space form (DESIGN.md §5), after
//! Boutet & Dimitriadis (2018), with the factors DESIGN.md restores.
//!
//! Per element i (n elements, see [`crate::geometry`]), with chord c_i, chordwise airspeed
//! U_i = |V_rel − (V_rel·e_s) e_s| at the quarter chord (guarded from below by
//! `min_airspeed`) and kinematic input w_i = V_rel(3/4 chord) · n_i:
//!
//! - circulation `Γ_i = Σ_k a_k sin(kθ_i)`, k = 1..n, a_k [m²/s];
//! - Prandtl downwash `w_ind,i = (1/(2L)) Σ_k k a_k sin(kθ_i)/sin θ_i` (L = tip-to-tip arc
//!   length; the seed's matrix drops k and 1/(2L));
//! - effective input `w_eff,i = w_i − w_ind,i`;
//! - R. T. Jones' Wagner function `Φ(s) = 1 − ψ_1 e^{−ε_1 s} − ψ_2 e^{−ε_2 s}` in semichords
//!   (ds/dt = 2U_i/c_i), as two lag states per element:
//!   `dλ_k,i/dt = (2U_i/c_i)(−ε_k λ_k,i + w_eff,i/U_i)`;
//! - circulatory lift coefficient `C_L,i = a0 [Φ(0) w_eff,i/U_i + Σ_k ψ_k ε_k λ_k,i]`;
//! - unsteady Kutta–Joukowski `ρ U_i Γ_i + ρ c_i dΓ_i/dt = ½ ρ U_i² c_i C_L,i`, i.e.
//!   `S ȧ = g` with `S_ik = sin(kθ_i)` (constant; inverted once) and
//!   `g_i = −(U_i/c_i) Γ_i + ½ U_i² C_L,i`.
//!
//! State ξ = (a, λ_1, λ_2), 3n numbers, stored as the equivalent (Γ = S a, λ_1, λ_2) (see
//! [`LiftingLine`]), integrated by [`crate::integrator`] (a Rosenbrock-W scheme, order 3).
//! Steady limit: λ_k → w_eff/(U ε_k), C_L → a0 w_eff/U, Γ = ½ U c C_L (classical lifting line).
//!
//! **Forces** per element (inertial frame):
//! - circulatory lift `½ ρ U_i² c_i C_L,i Δs_i` along `e_s × V̂_eff`, with the effective
//!   velocity `V_eff = (V_rel·e_c) e_c + (U_i C_L,i/a0) n` (V_rel with its normal component
//!   replaced by the one that produces C_L quasi-steadily, DESIGN.md §5, Izraelevitz et al. 2017),
//!   acting at the quarter chord;
//! - leading-edge suction of the non-circulatory singularity (below, switched with the added
//!   mass) along e_c, added to the circulatory force;
//! - added mass (switchable) `ρ (π c_i²/4) (dw_mid/dt) Δs_i` along n at mid-chord, where
//!   `w_mid = V_rel(mid-chord)·n`; dw_mid/dt is supplied by the caller;
//! - non-circulatory pitching couple (with the added mass), see below;
//! - profile drag (optional, C_d0 = `profile_drag`, default 0) `½ ρ U_i² c_i C_d0 Δs_i` along the
//!   in-plane relative wind at the quarter chord, `V_rel − (V_rel·e_s) e_s` (the velocity whose
//!   magnitude is U_i), acting at the quarter chord: a steady wing's drag rises by C_d0 q S.
//!
//! **Non-circulatory pitching couple.** Theodorsen (1935, NACA Report 496) for a flat plate of
//! semichord b pitching (α) and plunging (h, down positive) about an axis a·b behind mid-chord:
//!
//! ```text
//! L   = π ρ b² (ḧ + U α̇ − b a α̈) + 2π ρ U b C(k) Q,       Q = U α + ḣ + b (½ − a) α̇
//! M_a = π ρ b² (b a ḧ − U b (½ − a) α̇ − b² (⅛ + a²) α̈) + 2π ρ U b² (a + ½) C(k) Q
//! ```
//!
//! (M_a nose-up about the axis.) The model's circulatory lift (Jones' C(k) through the Wagner
//! states, input Q = w at ¾ chord) acts at the quarter chord, (a + ½) b ahead of the axis: the
//! last term. Its added-mass force πρb² dw_mid/dt at mid-chord (w_mid = U α + ḣ − a b α̇) is the
//! first lift term and, with its arm a b, gives π ρ b³ (a ḧ + a U α̇ − a² b α̈) of the moment.
//! What remains of Theodorsen's non-circulatory moment is a couple independent of the axis:
//! `C = −(π/2) ρ U b³ α̇ − (π/8) ρ b⁴ α̈` (the apparent rotational inertia πρb⁴/8 and the
//! U α̇ damping term). Per element it is written with the chordwise gradient of the normal
//! velocity, g = 2 (w_¾ − w_mid) (= b α̇ for a rigid section: w grows by α̇ per metre aft):
//! `C_i = −(π ρ b_i²/2) (U_i g_i + ¼ b_i ġ_i) Δs_i`, b_i = c_i/2, as a moment about −e_s
//! (nose-up, e_c × n = −e_s). It adds no force, so the lift is unchanged.
//!
//! **Leading-edge suction** (Garrick 1936, NACA Report 567). The chordwise force of a thin
//! plate towards its leading edge is `S = π ρ c s²` per unit span, with s the strength of the
//! leading-edge singularity in velocity units: the circulatory part `W_c = U C_L/a0`
//! (= C(k) Q in 2-D) less the non-circulatory `b α̇/2 = g/2`, i.e. `s = W_c − g/2` (with
//! g = 2 (w_¾ − w_mid) as below; quasi-steadily s = w_mid, the thin-airfoil A0 U). The
//! circulatory force ⊥ V_eff carries `½ ρ c a0 W_c² Δs` along e_c (its chordwise part,
//! `L_c W_c/|V_eff|`), which is all of S in pure plunge (g = 0) but misses the terms in g when
//! the section pitches: [`LiftingLine::element_force`] adds them,
//! `ΔS_i = ½ ρ c_i a0 (g_i²/4 − W_c,i g_i) Δs_i` along e_c, so that the chordwise force is
//! `½ ρ c a0 (W_c − g/2)²` (Garrick's S for a0 = 2π; a0 scales the whole singularity). It acts
//! at the leading edge, on the chord line through the quarter chord, so its moment about any
//! point and its power (F·v on a rigid section) are those of the same force at the quarter
//! chord, where it is added to the circulatory force. With the normal forces tilted by the
//! pitch (their directions n and e_s × V_eff turn with the section), the x-force is Garrick's
//! `T = S − N α`; its mean with P̄ satisfies Garrick's energy balance P̄ − T̄ U = (energy left
//! in the wake), which depends on Q alone (`tests/validation_garrick.rs`). Without ΔS (the
//! model before issue 20) a pitching plate's thrust was too large by `π ρ c (W_c g − g²/4)`,
//! up to 2× at k = 2.
//!
//! Sign convention: Γ > 0 produces lift along `e_s × V_eff` (up for a level wing flying +x);
//! the corresponding bound vortex points along −e_s.

use nalgebra::DMatrix;
use std::f64::consts::PI;

use crate::geometry::{BladeElements, Spacing};
use crate::kinematics::V3;
use crate::uvlm::UvlmParams;

/// Coefficients of the two-term exponential Wagner approximation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WagnerCoefficients {
    /// Amplitudes ψ_1, ψ_2 (dimensionless).
    pub psi: [f64; 2],
    /// Exponents per semichord of travel.
    pub eps: [f64; 2],
}

impl Default for WagnerCoefficients {
    /// R. T. Jones (1938/1940): ψ = (0.165, 0.335), ε = (0.0455, 0.3), Φ(0) = 0.5.
    fn default() -> Self {
        Self {
            psi: [0.165, 0.335],
            eps: [0.0455, 0.3],
        }
    }
}

impl WagnerCoefficients {
    /// Φ(0) = 1 − ψ_1 − ψ_2.
    pub fn phi0(&self) -> f64 {
        1.0 - self.psi[0] - self.psi[1]
    }
    /// Φ(s), s in semichords.
    pub fn phi(&self, s: f64) -> f64 {
        1.0 - self.psi[0] * (-self.eps[0] * s).exp() - self.psi[1] * (-self.eps[1] * s).exp()
    }
}

/// Aerodynamic model parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AeroParams {
    /// Air density ρ [kg/m³].
    pub density: f64,
    /// Sectional lift slope a0 [1/rad], thin airfoil 2π.
    pub lift_slope: f64,
    /// Wagner-function approximation (default R. T. Jones').
    pub wagner: WagnerCoefficients,
    /// Include the non-circulatory loads: the added-mass normal force and pitching couple.
    pub added_mass: bool,
    /// Profile drag coefficient C_d0 (≥ 0; 0 = inviscid).
    pub profile_drag: f64,
    /// Include the non-circulatory pitching couple (with `added_mass`; default true). The
    /// free-flight loads of [`crate::dynamics`] do not include it (nor the profile drag) yet,
    /// and the trim model of [`crate::trim`] switches it off to predict that plant.
    pub pitching_couple: bool,
    /// The aerodynamic model: this lifting line (default) or the UVLM of [`crate::uvlm`].
    pub model: AeroModel,
    /// Spanwise spacing of the blade elements (default cosine), for either model.
    pub spanwise_spacing: Spacing,
    /// Lower bound on U_i [m/s] (a wing section moving edgewise at zero airspeed); set from
    /// the flight speed by [`AeroParams::guard_for_speed`] (default: that of the paper case's
    /// U = 1 m/s).
    pub min_airspeed: f64,
}

/// Which aerodynamic model computes the loads (`[aero] model`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AeroModel {
    /// The unsteady lifting line of this module (default).
    #[default]
    Ullt,
    /// The unsteady vortex-lattice method of [`crate::uvlm`].
    Uvlm(UvlmParams),
}

/// The airspeed guard as a fraction of the flight speed, U_i ≥ 0.05 U (docs/model-choices.md,
/// "Airspeed guard"): a section moving edgewise at zero chordwise airspeed would divide by U_i in
/// the lag states' input w_eff/U_i. The one place the rule is written (case files and the core
/// alike).
pub const MIN_AIRSPEED_FRACTION: f64 = 0.05;

impl AeroParams {
    /// These parameters with the airspeed guard of flight speed `speed` [m/s]:
    /// `min_airspeed` = [`MIN_AIRSPEED_FRACTION`] · speed.
    pub fn guard_for_speed(self, speed: f64) -> Self {
        Self {
            min_airspeed: MIN_AIRSPEED_FRACTION * speed,
            ..self
        }
    }
}

impl Default for AeroParams {
    fn default() -> Self {
        Self {
            density: 1.225,
            lift_slope: 2.0 * PI,
            wagner: WagnerCoefficients::default(),
            added_mass: true,
            profile_drag: 0.0,
            pitching_couple: true,
            model: AeroModel::Ullt,
            spanwise_spacing: Spacing::Cosine,
            // The guard of the default flight speed, crate::kinematics::BodyParams::default.
            min_airspeed: MIN_AIRSPEED_FRACTION * 1.0,
        }
    }
}

/// The kinematic inputs of the model at one instant, per element.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AeroInput {
    /// Chordwise airspeed U_i [m/s] (already guarded), len n.
    pub airspeed: Vec<f64>,
    /// Normal velocity at the three-quarter chord w_i [m/s], len n.
    pub normal_velocity: Vec<f64>,
}

/// The ULLT operator: fixed matrices for one set of blade elements.
///
/// The state is stored as ξ = (Γ, λ_1, λ_2) rather than (a, λ_1, λ_2): Γ = S a with the
/// constant, invertible S, so the two are the same state space. In Γ the Kutta–Joukowski
/// equation is diagonal, `dΓ_i/dt = g_i`, and the downwash is one product with the constant
/// matrix `M = D S⁻¹` (D_ik = k sin(kθ_i)/(2L sin θ_i)): one n×n mat-vec per right-hand side
/// instead of three. The Fourier coefficients are `a = S⁻¹ Γ` ([`LiftingLine::fourier_coefficients`]).
#[derive(Debug, Clone)]
pub struct LiftingLine {
    /// Model parameters.
    pub params: AeroParams,
    /// Number of elements n.
    pub n: usize,
    /// Chords c_i \[m\], len = n.
    pub chord: Vec<f64>,
    /// Element widths Δs_i \[m\], len = n.
    pub ds: Vec<f64>,
    /// S⁻¹, row-major n×n.
    sin_k_theta_inv: Vec<f64>,
    /// M = D S⁻¹ [1/m], row-major n×n: w_ind = M Γ.
    downwash_of_gamma: Vec<f64>,
}

/// Quantities derived from the state at one instant, per element.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AeroOutputs {
    /// Γ_i [m²/s].
    pub gamma: Vec<f64>,
    /// Prandtl downwash w_ind,i [m/s].
    pub induced_downwash: Vec<f64>,
    /// Effective input w_eff,i [m/s].
    pub effective_normal_velocity: Vec<f64>,
    /// Circulatory lift coefficient C_L,i.
    pub lift_coefficient: Vec<f64>,
}

use crate::integrator::matvec;

impl LiftingLine {
    /// The operator of `elements`: builds S⁻¹ and M = D S⁻¹ once.
    pub fn new(elements: &BladeElements, params: AeroParams) -> Self {
        let n = elements.n;
        let l = elements.total_arc_length;
        let mut s = DMatrix::zeros(n, n);
        let mut d = DMatrix::zeros(n, n);
        for i in 0..n {
            let th = elements.theta[i];
            for k in 1..=n {
                let skt = (k as f64 * th).sin();
                s[(i, k - 1)] = skt;
                d[(i, k - 1)] = k as f64 * skt / (2.0 * l * th.sin());
            }
        }
        // S is a sine-series collocation matrix on distinct θ_i in (0, π): non-singular.
        let inv = s
            .try_inverse()
            .expect("sine collocation matrix is invertible");
        let m = &d * &inv;
        let row_major =
            |a: &DMatrix<f64>| (0..n * n).map(|k| a[(k / n, k % n)]).collect::<Vec<f64>>();
        Self {
            params,
            n,
            chord: elements.chords(),
            ds: elements.ds.clone(),
            sin_k_theta_inv: row_major(&inv),
            downwash_of_gamma: row_major(&m),
        }
    }

    /// Length of the state vector ξ = (Γ, λ_1, λ_2).
    pub fn state_len(&self) -> usize {
        3 * self.n
    }

    /// Fourier coefficients a_k = (S⁻¹ Γ)_k [m²/s] of the state.
    pub fn fourier_coefficients(&self, xi: &[f64]) -> Vec<f64> {
        let mut a = vec![0.0; self.n];
        matvec(&self.sin_k_theta_inv, &xi[..self.n], &mut a);
        a
    }

    /// Γ, w_ind, w_eff and C_L for state `xi` and inputs.
    pub fn outputs(&self, xi: &[f64], input: &AeroInput, out: &mut AeroOutputs) {
        let n = self.n;
        let (l1, l2) = (&xi[n..2 * n], &xi[2 * n..3 * n]);
        for v in [
            &mut out.gamma,
            &mut out.induced_downwash,
            &mut out.effective_normal_velocity,
            &mut out.lift_coefficient,
        ] {
            v.resize(n, 0.0);
        }
        out.gamma.copy_from_slice(&xi[..n]);
        matvec(&self.downwash_of_gamma, &xi[..n], &mut out.induced_downwash);
        let w = &self.params.wagner;
        let phi0 = w.phi0();
        for i in 0..n {
            let weff = input.normal_velocity[i] - out.induced_downwash[i];
            out.effective_normal_velocity[i] = weff;
            out.lift_coefficient[i] = self.params.lift_slope
                * (phi0 * weff / input.airspeed[i]
                    + w.psi[0] * w.eps[0] * l1[i]
                    + w.psi[1] * w.eps[1] * l2[i]);
        }
    }

    /// dξ/dt for state `xi` and inputs; `scratch` holds the outputs (reused buffers).
    pub fn derivative(
        &self,
        xi: &[f64],
        input: &AeroInput,
        scratch: &mut AeroOutputs,
        dxi: &mut [f64],
    ) {
        scratch.induced_downwash.resize(self.n, 0.0);
        matvec(
            &self.downwash_of_gamma,
            &xi[..self.n],
            &mut scratch.induced_downwash,
        );
        self.derivative_with_downwash(xi, &scratch.induced_downwash, input, dxi);
    }

    /// dξ/dt for state `xi` whose Prandtl downwash `w_ind = M Γ` [m/s] (len n) is already
    /// known (the integrator of [`crate::integrator`] carries it along its stages, so a stage
    /// costs no extra mat-vec): element-local, O(n).
    pub fn derivative_with_downwash(
        &self,
        xi: &[f64],
        downwash: &[f64],
        input: &AeroInput,
        dxi: &mut [f64],
    ) {
        let n = self.n;
        let w = &self.params.wagner;
        let (phi0, a0) = (w.phi0(), self.params.lift_slope);
        let (g, l1, l2) = (&xi[..n], &xi[n..2 * n], &xi[2 * n..3 * n]);
        for i in 0..n {
            let u = input.airspeed[i];
            let c = self.chord[i];
            let rate = 2.0 * u / c;
            let alpha = (input.normal_velocity[i] - downwash[i]) / u;
            let cl =
                a0 * (phi0 * alpha + w.psi[0] * w.eps[0] * l1[i] + w.psi[1] * w.eps[1] * l2[i]);
            dxi[n + i] = rate * (-w.eps[0] * l1[i] + alpha);
            dxi[2 * n + i] = rate * (-w.eps[1] * l2[i] + alpha);
            dxi[i] = -(u / c) * g[i] + 0.5 * u * u * cl;
        }
    }

    /// M = D S⁻¹ [1/m], row-major n×n: the Prandtl downwash of a circulation distribution,
    /// w_ind = M Γ.
    pub fn downwash_matrix(&self) -> &[f64] {
        &self.downwash_of_gamma
    }

    /// Circulatory and added-mass force of element `i` (DESIGN.md §5) for chordwise airspeed
    /// `airspeed`, circulatory lift coefficient `lift_coefficient`, the relative velocity at the
    /// quarter chord, the element frame (e_c, e_s, n), dw_mid/dt [m/s²] and the chordwise
    /// normal-velocity gradient g = 2 (w_¾ − w_mid) [m/s]. The circulatory force includes the
    /// leading-edge suction of the pitching section (module documentation).
    #[allow(clippy::too_many_arguments)]
    pub fn element_force(
        &self,
        i: usize,
        airspeed: f64,
        lift_coefficient: f64,
        vrel_quarter_chord: &V3,
        frame: (&V3, &V3, &V3),
        normal_acceleration_mid: f64,
        normal_velocity_gradient: f64,
    ) -> ElementForce {
        let params = &self.params;
        let (chord, ds) = (self.chord[i], self.ds[i]);
        let (e_chord, e_span, normal) = frame;
        let v_eff = e_chord * vrel_quarter_chord.dot(e_chord)
            + normal * (airspeed * lift_coefficient / params.lift_slope);
        let dir = e_span.cross(&v_eff);
        let norm = dir.norm();
        let lift = 0.5 * params.density * airspeed * airspeed * chord * lift_coefficient * ds;
        let circulatory = if norm > 0.0 {
            dir * (lift / norm)
        } else {
            V3::zeros()
        };
        // Leading-edge suction of the non-circulatory singularity, ½ ρ c a0 (g²/4 − W_c g) Δs
        // along e_c (towards the leading edge): with the circulatory force's chordwise part
        // ½ ρ c a0 W_c² Δs, Garrick's S = ½ ρ c a0 (W_c − g/2)² Δs (module documentation).
        // Non-circulatory like the added mass: off with it.
        let suction = if params.added_mass {
            let w_c = airspeed * lift_coefficient / params.lift_slope;
            let g = normal_velocity_gradient;
            e_chord
                * (0.5 * params.density * chord * params.lift_slope * (0.25 * g * g - w_c * g) * ds)
        } else {
            V3::zeros()
        };
        let circulatory = circulatory + suction;
        let added_mass = if params.added_mass {
            normal * (params.density * PI * chord * chord / 4.0 * normal_acceleration_mid * ds)
        } else {
            V3::zeros()
        };
        ElementForce {
            circulatory,
            added_mass,
        }
    }
}

impl LiftingLine {
    /// Non-circulatory pitching couple of element `i` [N·m] (module documentation) for the
    /// chordwise airspeed U_i, the normal-velocity gradient g_i = 2 (w_¾ − w_mid) [m/s] and its
    /// rate ġ_i [m/s²]; zero without added mass or with `pitching_couple` off.
    pub fn element_couple(
        &self,
        i: usize,
        airspeed: f64,
        gradient: f64,
        gradient_rate: f64,
        e_span: &V3,
    ) -> V3 {
        if !(self.params.added_mass && self.params.pitching_couple) {
            return V3::zeros();
        }
        let b = 0.5 * self.chord[i];
        let nose_up = -0.5
            * PI
            * self.params.density
            * b
            * b
            * (airspeed * gradient + 0.25 * b * gradient_rate)
            * self.ds[i];
        -e_span * nose_up
    }

    /// Profile drag of element `i` \[N\] along the in-plane relative wind at the quarter chord
    /// (module documentation), acting at the quarter chord; zero when C_d0 = 0.
    pub fn element_profile_drag(&self, i: usize, vrel_quarter_chord: &V3, e_span: &V3) -> V3 {
        let cd0 = self.params.profile_drag;
        if cd0 == 0.0 {
            return V3::zeros();
        }
        let inplane = vrel_quarter_chord - e_span * vrel_quarter_chord.dot(e_span);
        let u = inplane.norm();
        if u == 0.0 {
            return V3::zeros();
        }
        inplane * (0.5 * self.params.density * u * self.chord[i] * cd0 * self.ds[i])
    }
}

/// Chordwise airspeed U_i at a point: the relative velocity projected on the plane normal to
/// the span direction, guarded from below by `min_airspeed` [m/s].
pub fn chordwise_airspeed(vrel: &V3, e_span: &V3, min_airspeed: f64) -> f64 {
    let inplane = vrel - e_span * vrel.dot(e_span);
    inplane.norm().max(min_airspeed)
}

/// Force of one element (inertial frame) \[N\] and its points of action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementForce {
    /// Circulatory force with the leading-edge suction of a pitching section (along the chord,
    /// so equivalently at the leading edge), acting at the quarter chord \[N\].
    pub circulatory: V3,
    /// Added-mass force, acting at mid-chord \[N\].
    pub added_mass: V3,
}
