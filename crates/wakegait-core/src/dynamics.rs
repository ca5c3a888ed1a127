//! Free flight: the zero dynamics of the seed's cascade model (DESIGN.md §8).
//!
//! **Model.** The robot is five rigid bodies: the core body (mass m_b, centre of mass c_b and
//! inertia I_b about it, body frame) and, per wing, the proximal and distal segments (mass m_k,
//! centre of mass c_k^loc and diagonal inertia I_k^loc about it in segment coordinates, see
//! [`crate::kinematics::SegmentFrame`]). The shape variables follow the output function exactly
//! (y1 = q_a − h_d(φ, ω) = 0: the joint inputs u are whatever enforces it), so the segments'
//! body-frame poses are known functions of time and the remaining (zero) dynamics are those of
//! x_z = (q_u, q̇_u): body position, attitude and their rates, driven by gravity, the
//! aerodynamic loads of §5 and the inertial reaction of the moving wings.
//!
//! Composite quantities at shape q_a(t) (body frame; [`composite`]):
//! - total mass M, centre of mass `r_c = Σ m_k c_k / M`, its rate ṙ_c;
//! - inertia about the system COM `J = Σ_k [R_k I_k^loc R_kᵀ + m_k (|d_k|² 1 − d_k d_kᵀ)]`,
//!   `d_k = c_k − r_c`;
//! - relative angular momentum `h = Σ_k [m_k d_k × ḋ_k + R_k I_k^loc R_kᵀ ω_k,rel]`.
//!
//! With body attitude R, body rate ω_B and origin velocity ṗ_b, the linear momentum and the
//! angular momentum about the system COM p_c = p_b + R r_c are (inertial frame)
//! `P = M (ṗ_b + R(ω_B × r_c + ṙ_c))`, `H = R (J ω_B + h)`.
//! The integrated state is X = (p_c, P, R, H) (R as a unit quaternion), with
//!
//! ```text
//!   ṗ_c = P / M,   Ṗ = F_aero + M g,   Ṙ = R [ω_B]×,   Ḣ = τ_aero,c = M_aero,o − (R r_c) × F_aero,
//!   ω_B = J⁻¹ (Rᵀ H − h),   ṗ_b = P/M − R(ω_B × r_c + ṙ_c),   p_b = p_c − R r_c,
//! ```
//!
//! M_aero,o being the aerodynamic moment about the body origin. The wings' inertial reaction
//! (COM shift, inertia change, relative momentum h) enters through r_c(t), J(t) and h(t): the
//! body wobbles although P and H of the whole robot are conserved in vacuum (the momentum
//! test of `tests/validation_dynamics.rs` checks this through an independent direct sum,
//! [`system_momentum`]). Integrating momenta rather than (ṗ_b, ω_B) needs no segment
//! accelerations and no mass-matrix derivative (the Newton–Euler form follows by
//! differentiating P and H).
//!
//! **Partitioned time stepping** (body and aerodynamic state advanced alternately; the body's
//! time scale is a cycle, the aerodynamic one c/U), per step t0 → t1 = t0 + Δt:
//! 1. predictor: X integrated by RK4 (two half steps) with the load extrapolated linearly from
//!    the last two steps, F(t) = F0 + (t − t0)(F0 − F_{−1})/Δt;
//! 2. aerodynamic state ξ advanced in one call ([`advance_aero`]) with the kinematic inputs of
//!    the predicted body at t0, t0 + Δt/2 and t1;
//! 3. loads at t1 (the body's acceleration in the added-mass term dw/dt is that of the
//!    predicted state);
//! 4. corrector: X integrated again from t0 with the load linear between F0 and F1
//!    (trapezoidal in the load), and the wing state at t1 re-evaluated with the corrected body.
//!
//! The load is linear in time to O(Δt²), so the scheme is second order in Δt (the body RK4 and
//! the aerodynamic RK4 are fourth order on their own); `tests/validation_dynamics.rs` measures
//! the order.
//!
//! **Added mass and the body's acceleration (a limitation).** The added-mass force (§5) uses
//! dw/dt of the wing's motion with the body's velocity and rate held over the difference
//! quotient: the part of the air's added mass that reacts to the body's own linear and angular
//! acceleration is left out. Coupling it explicitly was tried and is unstable: the wings'
//! rotational added mass about the body's pitch and roll axes (≈ ρ π c²/4 · b · x² ≈ 4e-5
//! kg·m² for pitch) exceeds the robot's own inertia there, the classical added-mass
//! instability of partitioned schemes; doing it right needs the added-mass matrix in the
//! body's mass matrix (not built). In heave it is ≈ 7 g of air against 41 g of robot.
//!
//! Gravity g = (0, 0, −g0) with g0 = 9.80665 m/s² (inertial z up, DESIGN.md §2).
//!
//! **Euler angles** (outputs only; the state is a quaternion): R = R_z(ψ) R_y(−θ) R_x(φ) with
//! roll φ (positive: right wing down), pitch θ (positive: nose up, as `flight.body_pitch_deg`)
//! and yaw ψ (positive: nose to the left, about +z). Body rates (p, q, r) are the components
//! of ω_B on the body axes x (forward), y (left), z (up); a positive q pitches the nose down.
//!
//! **Mass properties** ([`MassProperties::aerobat`]): Aerobat's public MuJoCo model (DESIGN.md
//! §8): core body 30 g; per side the humerus link 1.705 g with its COM at (24.3, −4.8, −24.3) mm
//! in the MuJoCo link frame, the radius/hand link 3.711 g. The MuJoCo link frame is not ours:
//! its first axis runs along the link (24.3 mm ≈ half the 48.4 mm shoulder-to-wrist length),
//! so it maps to our spanwise (r) axis; its third axis carries the other large offset and is
//! taken as chordwise, the link's mass (with the membrane it carries) lying 24.3 mm behind the
//! leading-edge spar (our x = −24.3 mm); the second (−4.8 mm) is then the normal. This mapping
//! is an assumption stated here, not read from the model's frames. The hand link's COM is not in
//! DESIGN.md: half-way along the distal segment, 24.3 mm behind its leading edge, like the
//! humerus (an estimate). Inertias: the MuJoCo core inertia diag(1.905e-3, 6.87e-4, 2.261e-3)
//! kg·m² is far above what a 30 g, 0.1 m body can have (~1e-5 kg·m²), so the default is a
//! documented estimate instead: a uniform box 100 × 40 × 30 mm (x, y, z) of 30 g; segments are
//! uniform rods along their span (m l²/12 about the chordwise and normal axes), all configurable.

use nalgebra::{Matrix3, UnitQuaternion};

use crate::NumericalError;
use crate::ParamError;
use crate::aero::{AeroInput, AeroOutputs, LiftingLine};
use crate::biot_savart::Segments;
use crate::geometry::{BladeElements, Side, Wing, WingParams};
use crate::kinematics::{
    BodyState, Detail, GaitParams, Kinematics, Morphing, ShapeState, V3, WingState, segment_frames,
};
use crate::simulation::{CaseParams, Progress, SimError, SimulationResult, StepRecord, fill_input};
use crate::wake::{AgeLimit, BoundLattice, Wake, WakeMode};

/// Standard gravity g0 [m/s²] (CGPM 1901).
pub const STANDARD_GRAVITY: f64 = 9.806_65;

/// Mass properties of one wing segment (left wing; mirrored for the right one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentMass {
    /// Mass \[kg\] (≥ 0).
    pub mass: f64,
    /// Centre of mass in segment coordinates (x chordwise forward, r spanwise from the segment's
    /// joint, z normal) \[m\].
    pub com: V3,
    /// Principal moments of inertia about the COM along the segment axes (x, r, z) [kg·m²].
    pub inertia: V3,
}

/// Mass properties of the robot (DESIGN.md §8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Core body mass \[kg\] (> 0).
    pub body_mass: f64,
    /// Core body centre of mass in the body frame \[m\].
    pub body_com: V3,
    /// Core body principal moments of inertia about its COM along body x, y, z [kg·m²].
    pub body_inertia: V3,
    /// Proximal (arm-wing) segment of each wing.
    pub proximal: SegmentMass,
    /// Distal (hand-wing) segment of each wing.
    pub distal: SegmentMass,
}

impl MassProperties {
    /// Aerobat (see the module docs for sources and estimates); `proximal_span` and
    /// `distal_span` \[m\] set the segment rods' lengths and the hand link's COM.
    pub fn aerobat(proximal_span: f64, distal_span: f64) -> Self {
        let box_inertia = |m: f64, a: f64, b: f64| m * (a * a + b * b) / 12.0;
        let (lx, ly, lz, mb) = (0.10, 0.04, 0.03, 0.030);
        let rod = |m: f64, l: f64| V3::new(m * l * l / 12.0, 0.0, m * l * l / 12.0);
        Self {
            body_mass: mb,
            body_com: V3::new(-0.0375, 0.0, 0.0),
            body_inertia: V3::new(
                box_inertia(mb, ly, lz),
                box_inertia(mb, lx, lz),
                box_inertia(mb, lx, ly),
            ),
            proximal: SegmentMass {
                mass: 1.705e-3,
                com: V3::new(-0.0243, 0.0243, -0.0048),
                inertia: rod(1.705e-3, proximal_span),
            },
            distal: SegmentMass {
                mass: 3.711e-3,
                com: V3::new(-0.0243, 0.5 * distal_span, 0.0),
                inertia: rod(3.711e-3, distal_span),
            },
        }
    }

    /// Total mass M \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.body_mass + 2.0 * (self.proximal.mass + self.distal.mass)
    }

    /// Checks the values (masses ≥ 0, body mass > 0, inertias ≥ 0, all finite).
    pub fn check(&self) -> Result<(), ParamError> {
        ParamError::check_positive("body.mass", self.body_mass)?;
        for (name, m) in [
            ("body.proximal_mass", self.proximal.mass),
            ("body.distal_mass", self.distal.mass),
        ] {
            ParamError::check_range(name, m, 0.0, 1e3)?;
        }
        for (name, v) in [
            ("body.inertia", self.body_inertia),
            ("body.proximal_inertia", self.proximal.inertia),
            ("body.distal_inertia", self.distal.inertia),
        ] {
            for c in v.iter() {
                ParamError::check_range(name, *c, 0.0, 1e3)?;
            }
        }
        Ok(())
    }
}

/// The robot's composite mass properties at one shape (body frame; see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Composite {
    /// Total mass M \[kg\].
    pub mass: f64,
    /// System centre of mass r_c \[m\].
    pub com: V3,
    /// Rate of the system centre of mass ṙ_c \[m/s\].
    pub com_rate: V3,
    /// Inertia about the system COM J [kg·m²].
    pub inertia: Matrix3<f64>,
    /// Relative angular momentum h about the system COM [kg·m²/s].
    pub relative_momentum: V3,
}

/// One rigid body of the robot at one shape: mass, COM and its rate, inertia about its COM
/// and its angular velocity relative to the body (all body frame).
struct Part {
    mass: f64,
    com: V3,
    com_rate: V3,
    inertia: Matrix3<f64>,
    omega_rel: V3,
}

fn parts(
    mp: &MassProperties,
    left: &ShapeState,
    right: &ShapeState,
    wing: &WingParams,
) -> [Part; 5] {
    let m = Matrix3::from_diagonal(&V3::new(1.0, -1.0, 1.0));
    let seg = |shape: &ShapeState, side: Side, k: usize, s: &SegmentMass| {
        let f = segment_frames(shape, wing.proximal_span, &wing.mount, side)[k];
        let (c_loc, i_loc) = match side {
            Side::Left => (s.com, Matrix3::from_diagonal(&s.inertia)),
            Side::Right => (m * s.com, m * Matrix3::from_diagonal(&s.inertia) * m),
        };
        let arm = f.rotation * c_loc;
        Part {
            mass: s.mass,
            com: f.origin + arm,
            com_rate: f.origin_rate + f.angular_velocity.cross(&arm),
            inertia: f.rotation * i_loc * f.rotation.transpose(),
            omega_rel: f.angular_velocity,
        }
    };
    [
        Part {
            mass: mp.body_mass,
            com: mp.body_com,
            com_rate: V3::zeros(),
            inertia: Matrix3::from_diagonal(&mp.body_inertia),
            omega_rel: V3::zeros(),
        },
        seg(left, Side::Left, 0, &mp.proximal),
        seg(left, Side::Left, 1, &mp.distal),
        seg(right, Side::Right, 0, &mp.proximal),
        seg(right, Side::Right, 1, &mp.distal),
    ]
}

/// Composite mass properties at shapes `left`, `right` of wing `wing`.
pub fn composite(
    mp: &MassProperties,
    left: &ShapeState,
    right: &ShapeState,
    wing: &WingParams,
) -> Composite {
    let parts = parts(mp, left, right, wing);
    let mass: f64 = parts.iter().map(|p| p.mass).sum();
    let com = parts.iter().fold(V3::zeros(), |a, p| a + p.com * p.mass) / mass;
    let com_rate = parts
        .iter()
        .fold(V3::zeros(), |a, p| a + p.com_rate * p.mass)
        / mass;
    let mut inertia = Matrix3::zeros();
    let mut h = V3::zeros();
    for p in &parts {
        let d = p.com - com;
        inertia +=
            p.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * p.mass;
        h += d.cross(&(p.com_rate - com_rate)) * p.mass + p.inertia * p.omega_rel;
    }
    Composite {
        mass,
        com,
        com_rate,
        inertia,
        relative_momentum: h,
    }
}

/// Linear momentum P, angular momentum about the system COM H (inertial frame) and the system
/// COM position, by a direct sum over the five rigid bodies: `Σ m_k v_k` and
/// `Σ [m_k (x_k − x_c) × v_k + R R_k I_k R_kᵀ Rᵀ Ω_k]` with `v_k = ṗ_b + R(ω_B × c_k + ċ_k)`,
/// `Ω_k = R(ω_B + ω_k,rel)`. Independent of [`composite`]'s algebra (used to verify it).
pub fn system_momentum(
    mp: &MassProperties,
    body: &BodyState,
    left: &ShapeState,
    right: &ShapeState,
    wing: &WingParams,
) -> (V3, V3, V3) {
    let parts = parts(mp, left, right, wing);
    let r = body.attitude;
    let x: Vec<V3> = parts.iter().map(|p| body.position + r * p.com).collect();
    let v: Vec<V3> = parts
        .iter()
        .map(|p| body.velocity + r * (body.angular_velocity.cross(&p.com) + p.com_rate))
        .collect();
    let mass: f64 = parts.iter().map(|p| p.mass).sum();
    let xc = parts
        .iter()
        .zip(&x)
        .fold(V3::zeros(), |a, (p, x)| a + x * p.mass)
        / mass;
    let mut lin = V3::zeros();
    let mut ang = V3::zeros();
    for (k, p) in parts.iter().enumerate() {
        lin += v[k] * p.mass;
        let spin = r * p.inertia * r.transpose() * (r * (body.angular_velocity + p.omega_rel));
        ang += (x[k] - xc).cross(&v[k]) * p.mass + spin;
    }
    (lin, ang, xc)
}

/// The primer ω (DESIGN.md §8): slowly varying gait parameters, held constant within a cycle.
///
/// - `frequency` f \[Hz\]: replaces the gait's frequency (phase continuous at the change);
/// - `amplitude_scale` κ: multiplies the oscillating part (all harmonics, not the mean) of
///   every Fourier shape variable (humerus, radius, sweep, feathering); must be 1 for the
///   `kinetic-sculpture` linkage (its stroke is set by the links);
/// - `sweep_offset` Δψ \[rad\]: added to the mean distal sweep (three-axes morphing only): it
///   moves the hand wing's lift aft or forward, the pitch-moment control of the primer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Primer {
    /// Gait frequency f \[Hz\].
    pub frequency: f64,
    /// Scale κ of the oscillating part of every Fourier shape variable \[-\].
    pub amplitude_scale: f64,
    /// Offset Δψ of the mean distal sweep \[rad\].
    pub sweep_offset: f64,
}

/// Number of primer components.
pub const PRIMER_LEN: usize = 3;

/// Names of the primer components, in [`Primer::to_array`] order (CSV headers).
pub const PRIMER_NAMES: [&str; PRIMER_LEN] =
    ["frequency_hz", "amplitude_scale", "sweep_offset_deg"];

impl Primer {
    /// The components (f \[Hz\], κ \[-\], Δψ \[rad\]), in [`PRIMER_NAMES`] order.
    pub fn to_array(&self) -> [f64; PRIMER_LEN] {
        [self.frequency, self.amplitude_scale, self.sweep_offset]
    }
    /// The primer of components `a` in [`Primer::to_array`] order and units.
    pub fn from_array(a: [f64; PRIMER_LEN]) -> Self {
        Self {
            frequency: a[0],
            amplitude_scale: a[1],
            sweep_offset: a[2],
        }
    }

    /// The gait `base` with this primer applied; the phase offset is left to the caller.
    pub fn apply(&self, base: &GaitParams) -> Result<GaitParams, ParamError> {
        ParamError::check_positive("primer.frequency", self.frequency)?;
        let k = self.amplitude_scale;
        ParamError::check_range("primer.amplitude_scale", k, 0.0, 10.0)?;
        let scale = |f: &crate::kinematics::FourierSeries| crate::kinematics::FourierSeries {
            mean: f.mean,
            cos: f.cos.iter().map(|c| c * k).collect(),
            sin: f.sin.iter().map(|c| c * k).collect(),
        };
        let morph = |m: &Morphing| -> Result<Morphing, ParamError> {
            Ok(match m {
                Morphing::Rigid { flap, pitch } => {
                    self.no_sweep()?;
                    Morphing::Rigid {
                        flap: scale(flap),
                        pitch: scale(pitch),
                    }
                }
                Morphing::OneAxis { humerus, radius } => {
                    self.no_sweep()?;
                    Morphing::OneAxis {
                        humerus: scale(humerus),
                        radius: scale(radius),
                    }
                }
                Morphing::ThreeAxes(f) => {
                    let mut sweep = scale(&f.sweep);
                    sweep.mean += self.sweep_offset;
                    Morphing::ThreeAxes(crate::kinematics::ShapeFunctions {
                        humerus: scale(&f.humerus),
                        radius: scale(&f.radius),
                        sweep,
                        pitch: scale(&f.pitch),
                    })
                }
                Morphing::KineticSculpture(l) => {
                    self.no_sweep()?;
                    if k != 1.0 {
                        return Err(ParamError::new(
                            "primer.amplitude_scale",
                            k,
                            "1 with the kinetic-sculpture linkage".into(),
                        ));
                    }
                    Morphing::KineticSculpture(*l)
                }
            })
        };
        Ok(GaitParams {
            frequency: self.frequency,
            phase_offset: base.phase_offset,
            left: morph(&base.left)?,
            right: morph(&base.right)?,
        })
    }

    fn no_sweep(&self) -> Result<(), ParamError> {
        if self.sweep_offset != 0.0 {
            return Err(ParamError::new(
                "primer.sweep_offset_deg",
                self.sweep_offset.to_degrees(),
                "0 unless gait.morphing = \"three-axes\"".into(),
            ));
        }
        Ok(())
    }
}

/// `flight.dynamics`: the body prescribed (today's behaviour) or integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FlightDynamics {
    /// Constant speed and attitude ([`crate::kinematics::BodyParams`]); the default.
    #[default]
    Constrained,
    /// The body state integrated by [`simulate_free`].
    Free,
}

/// Everything free flight adds to a [`CaseParams`].
#[derive(Debug, Clone, PartialEq)]
pub struct FreeFlightParams {
    /// Mass properties of the robot.
    pub mass: MassProperties,
    /// Initial body state (position, attitude, origin velocity, body rate).
    pub initial: BodyState,
    /// Gravitational acceleration g0 [m/s²] (≥ 0), along −z.
    pub gravity: f64,
    /// Primer of the first cycle.
    pub primer: Primer,
}

/// What a primer policy (the reference governor, or a fixed primer) sees at a cycle start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleStart {
    /// Index of the cycle about to start (0 = first).
    pub cycle: usize,
    /// Time of the cycle start \[s\].
    pub t: f64,
    /// Body state at the cycle start.
    pub body: BodyState,
    /// Primer of the cycle that just ended.
    pub primer: Primer,
}

/// One body sample per time step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    /// Time \[s\].
    pub t: f64,
    /// Body state at `t`.
    pub body: BodyState,
    /// Roll, pitch, yaw \[rad\] (see the module docs).
    pub euler: [f64; 3],
    /// Primer in effect over the step ending at `t`.
    pub primer: Primer,
    /// System centre of mass (inertial) \[m\].
    pub com: V3,
    /// Linear momentum P of the robot, inertial frame \[kg·m/s\].
    pub momentum: V3,
    /// Angular momentum H of the robot about its centre of mass, inertial frame \[kg·m²/s\].
    pub angular_momentum: V3,
}

/// A free-flight run: the usual result (loads, wake) plus the body's trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeFlightResult {
    /// Loads, snapshots and the final wake, as in a constrained run.
    pub result: SimulationResult,
    /// len steps + 1.
    pub trajectory: Vec<TrajectorySample>,
    /// Primer of each cycle, in order.
    pub primers: Vec<Primer>,
}

/// Roll, pitch, yaw of R = R_z(ψ) R_y(−θ) R_x(φ) \[rad\].
pub fn euler_angles(r: &Matrix3<f64>) -> [f64; 3] {
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let pitch = r[(2, 0)].clamp(-1.0, 1.0).asin();
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    [roll, pitch, yaw]
}

/// R = R_z(yaw) R_y(−pitch) R_x(roll).
pub fn attitude_from_euler(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let q = UnitQuaternion::from_axis_angle(&V3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&V3::y_axis(), -pitch)
        * UnitQuaternion::from_axis_angle(&V3::x_axis(), roll);
    q.to_rotation_matrix().into_inner()
}

/// Integrated body state X = (p_c, P, q, H).
#[derive(Debug, Clone, Copy, PartialEq)]
struct MomentumState {
    com: V3,
    momentum: V3,
    attitude: UnitQuaternion<f64>,
    angular_momentum: V3,
}

/// External load on the body over a step: force and moment about the body origin, linear in
/// time: value(t0 + τ) = value0 + τ · slope.
#[derive(Debug, Clone, Copy)]
struct Load {
    force: V3,
    moment: V3,
    force_slope: V3,
    moment_slope: V3,
}

impl Load {
    fn at(&self, tau: f64) -> (V3, V3) {
        (
            self.force + self.force_slope * tau,
            self.moment + self.moment_slope * tau,
        )
    }
}

/// The body model: mass properties, gravity, and the gait that moves the wings.
struct BodyModel<'a> {
    mass: &'a MassProperties,
    gravity: f64,
    kin: &'a Kinematics,
}

/// X and its time derivative's building blocks at one instant.
struct Derived {
    body: BodyState,
    /// ω_B-dependent COM offset R r_c (inertial) \[m\].
    com_offset: V3,
}

impl BodyModel<'_> {
    fn shapes(&self, t: f64) -> Result<(ShapeState, ShapeState), NumericalError> {
        let g = &self.kin.gait;
        let (phase, rate) = (g.phase(t), 2.0 * std::f64::consts::PI * g.frequency);
        Ok((g.left.shape(phase, rate)?, g.right.shape(phase, rate)?))
    }

    fn composite(&self, t: f64) -> Result<Composite, NumericalError> {
        let (l, r) = self.shapes(t)?;
        Ok(composite(self.mass, &l, &r, &self.kin.wing.params))
    }

    fn derive(&self, t: f64, x: &MomentumState) -> Result<Derived, NumericalError> {
        let c = self.composite(t)?;
        let r = x.attitude.to_rotation_matrix().into_inner();
        let rhs = r.transpose() * x.angular_momentum - c.relative_momentum;
        let omega = c
            .inertia
            .lu()
            .solve(&rhs)
            .ok_or(NumericalError::NonFinite {
                quantity: "body inertia (singular)",
                step: 0,
                time: t,
                element: 0,
            })?;
        let com_offset = r * c.com;
        let body = BodyState {
            position: x.com - com_offset,
            attitude: r,
            velocity: x.momentum / c.mass - r * (omega.cross(&c.com) + c.com_rate),
            angular_velocity: omega,
        };
        Ok(Derived { body, com_offset })
    }

    fn state_of(&self, t: f64, body: &BodyState) -> Result<MomentumState, NumericalError> {
        let c = self.composite(t)?;
        let r = body.attitude;
        let q =
            UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r));
        Ok(MomentumState {
            com: body.position + r * c.com,
            momentum: (body.velocity + r * (body.angular_velocity.cross(&c.com) + c.com_rate))
                * c.mass,
            attitude: q,
            angular_momentum: r * (c.inertia * body.angular_velocity + c.relative_momentum),
        })
    }

    fn derivative(
        &self,
        t: f64,
        x: &MomentumState,
        load: (V3, V3),
    ) -> Result<[V3; 4], NumericalError> {
        let d = self.derive(t, x)?;
        let (f, m_o) = load;
        let mass = self.mass.total_mass();
        Ok([
            x.momentum / mass,
            f + V3::new(0.0, 0.0, -self.gravity * mass),
            d.body.angular_velocity,
            m_o - d.com_offset.cross(&f),
        ])
    }

    /// One RK4 step of length `h` from time `t` (τ = time since the load's origin).
    fn rk4(
        &self,
        t: f64,
        tau: f64,
        h: f64,
        x: &MomentumState,
        load: &Load,
    ) -> Result<MomentumState, NumericalError> {
        let add = |x: &MomentumState, k: &[V3; 4], s: f64| {
            let w = k[2] * s;
            // q̇ = ½ q ⊗ (0, ω_B): an exact rotation by ω_B s for the stage.
            let dq = UnitQuaternion::from_scaled_axis(w);
            MomentumState {
                com: x.com + k[0] * s,
                momentum: x.momentum + k[1] * s,
                attitude: x.attitude * dq,
                angular_momentum: x.angular_momentum + k[3] * s,
            }
        };
        let k1 = self.derivative(t, x, load.at(tau))?;
        let x2 = add(x, &k1, 0.5 * h);
        let k2 = self.derivative(t + 0.5 * h, &x2, load.at(tau + 0.5 * h))?;
        let x3 = add(x, &k2, 0.5 * h);
        let k3 = self.derivative(t + 0.5 * h, &x3, load.at(tau + 0.5 * h))?;
        let x4 = add(x, &k3, h);
        let k4 = self.derivative(t + h, &x4, load.at(tau + h))?;
        let mut k = [V3::zeros(); 4];
        for i in 0..4 {
            k[i] = (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]) / 6.0;
        }
        // Attitude: the RK4 average body rate as one exact rotation (quaternion stays unit;
        // the rate is ω_B, so this is a 4th-order Lie–Euler/RK4 hybrid, see the tests' order).
        let mut out = add(x, &k, h);
        out.attitude = UnitQuaternion::new_normalize(out.attitude.into_inner());
        Ok(out)
    }

    /// State after Δt from (t0, x0) under `load`, and the state at the half step.
    fn step(
        &self,
        t0: f64,
        dt: f64,
        x0: &MomentumState,
        load: &Load,
    ) -> Result<(MomentumState, MomentumState), NumericalError> {
        let half = self.rk4(t0, 0.0, 0.5 * dt, x0, load)?;
        let full = self.rk4(t0 + 0.5 * dt, 0.5 * dt, 0.5 * dt, &half, load)?;
        Ok((half, full))
    }
}

/// Advances the aerodynamic state ξ over one output step Δt = `dt` with kinematic inputs at
/// its start, middle and end, in `substeps` classical RK4 sub-steps (inputs between the nodes
/// from the quadratic through them). The one call per step the free-flight loop makes into the
/// aerodynamic integrator.
pub fn advance_aero(
    ll: &LiftingLine,
    xi: &mut [f64],
    dt: f64,
    substeps: usize,
    nodes: [&AeroInput; 3],
) {
    let n = xi.len();
    let m = substeps.max(1);
    let h = dt / m as f64;
    let mut out = AeroOutputs::default();
    let mut k: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; n]);
    let mut tmp = vec![0.0; n];
    let mut inp: [AeroInput; 3] = Default::default();
    let quad = |tau: f64, out: &mut AeroInput| {
        let w = [
            2.0 * (tau - 0.5) * (tau - 1.0),
            -4.0 * tau * (tau - 1.0),
            2.0 * tau * (tau - 0.5),
        ];
        let len = nodes[0].airspeed.len();
        out.airspeed.resize(len, 0.0);
        out.normal_velocity.resize(len, 0.0);
        for i in 0..len {
            out.airspeed[i] = (0..3).map(|j| w[j] * nodes[j].airspeed[i]).sum();
            out.normal_velocity[i] = (0..3).map(|j| w[j] * nodes[j].normal_velocity[i]).sum();
        }
    };
    for s in 0..m {
        let tau = s as f64 / m as f64;
        let dtau = 1.0 / m as f64;
        let [i0, ih, i1] = &mut inp;
        let (n0, nh, n1): (&AeroInput, &AeroInput, &AeroInput) = if m == 1 {
            (nodes[0], nodes[1], nodes[2])
        } else {
            quad(tau, i0);
            quad(tau + 0.5 * dtau, ih);
            quad(tau + dtau, i1);
            (i0, ih, i1)
        };
        let [k1, k2, k3, k4] = &mut k;
        ll.derivative(xi, n0, &mut out, k1);
        axpy(xi, 0.5 * h, k1, &mut tmp);
        ll.derivative(&tmp, nh, &mut out, k2);
        axpy(xi, 0.5 * h, k2, &mut tmp);
        ll.derivative(&tmp, nh, &mut out, k3);
        axpy(xi, h, k3, &mut tmp);
        ll.derivative(&tmp, n1, &mut out, k4);
        for i in 0..n {
            xi[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

fn axpy(x: &[f64], a: f64, y: &[f64], out: &mut [f64]) {
    for i in 0..x.len() {
        out[i] = x[i] + a * y[i];
    }
}

/// The body state a short time `h` away, by a first-order extrapolation with the state's own
/// rates (for the added-mass dw/dt difference quotient).
fn extrapolate(b: &BodyState, accel: V3, alpha: V3, h: f64) -> BodyState {
    let dr = UnitQuaternion::from_scaled_axis(b.angular_velocity * h)
        .to_rotation_matrix()
        .into_inner();
    BodyState {
        position: b.position + b.velocity * h + accel * (0.5 * h * h),
        attitude: b.attitude * dr,
        velocity: b.velocity + accel * h,
        angular_velocity: b.angular_velocity + alpha * h,
    }
}

/// Loads and the step record at one instant (as `simulation`'s constrained record).
#[allow(clippy::too_many_arguments)]
fn loads(
    step: usize,
    kin: &Kinematics,
    ws: &WingState,
    body: &BodyState,
    rates: (V3, V3),
    ll: &LiftingLine,
    out: &AeroOutputs,
    input: &AeroInput,
    dt: f64,
    accel_cache: &mut Option<Vec<f64>>,
) -> Result<StepRecord, NumericalError> {
    let accel = if let Some(a) = accel_cache.take() {
        a
    } else if ll.params.added_mass && ll.params.density > 0.0 {
        let h = 1e-4 * dt;
        let (mut wp, mut wm) = (WingState::default(), WingState::default());
        let bp = extrapolate(body, rates.0, rates.1, h);
        let bm = extrapolate(body, rates.0, rates.1, -h);
        kin.evaluate_with_body(ws.t + h, Detail::Elements, &bp, &mut wp)?;
        kin.evaluate_with_body(ws.t - h, Detail::Elements, &bm, &mut wm)?;
        (0..ll.n)
            .map(|i| {
                (wp.vrel_mid_chord[i].dot(&wp.normal[i]) - wm.vrel_mid_chord[i].dot(&wm.normal[i]))
                    / (2.0 * h)
            })
            .collect()
    } else {
        vec![0.0; ll.n]
    };
    let mut force = V3::zeros();
    let mut moment = V3::zeros();
    let mut aero_power = 0.0;
    *accel_cache = Some(accel.clone());
    for i in 0..ll.n {
        let f = ll.element_force(
            i,
            input.airspeed[i],
            out.lift_coefficient[i],
            &ws.vrel_quarter_chord[i],
            (&ws.e_chord[i], &ws.e_span[i], &ws.normal[i]),
            accel[i],
        );
        force += f.circulatory + f.added_mass;
        moment += (ws.quarter_chord[i] - ws.body_position).cross(&f.circulatory)
            + (ws.mid_chord[i] - ws.body_position).cross(&f.added_mass);
        aero_power +=
            f.circulatory.dot(&ws.vrel_quarter_chord[i]) + f.added_mass.dot(&ws.vrel_mid_chord[i]);
    }
    // Relative to the body's rigid motion (StepRecord::aero_power): + F·ṗ_b + M_b·ω.
    aero_power += force.dot(&body.velocity) + moment.dot(&(body.attitude * body.angular_velocity));
    Ok(StepRecord {
        step,
        t: ws.t,
        phase: ws.phase,
        left: ws.left,
        right: ws.right,
        left_tip: ws.left_tip,
        left_tip_velocity: ws.left_tip_velocity,
        force,
        moment,
        gamma: out.gamma.clone(),
        lift_coefficient: out.lift_coefficient.clone(),
        aero_power,
    })
}

fn check_finite(xi: &[f64], step: usize, time: f64, n: usize) -> Result<(), NumericalError> {
    if let Some(idx) = xi.iter().position(|v| !v.is_finite()) {
        return Err(NumericalError::NonFinite {
            quantity: "aerodynamic state ξ (free flight)",
            step,
            time,
            element: idx % n,
        });
    }
    Ok(())
}

/// Free flight (DESIGN.md §8): integrates the body state from `free.initial` together with the
/// aerodynamic state and the wake; `policy` sets the primer at every cycle start (the
/// reference governor, or a constant primer). The case's [`crate::kinematics::BodyParams`] is
/// not used. The wake follows the body's real path (it is shed from the trailing edge of the
/// flying wing); mirror symmetry of the wake is never used (the body may roll or yaw).
pub fn simulate_free(
    case: &CaseParams,
    free: &FreeFlightParams,
    policy: &mut dyn FnMut(&CycleStart) -> Primer,
    observer: &mut dyn FnMut(Progress),
) -> Result<FreeFlightResult, SimError> {
    let wing = Wing::new(case.wing)?;
    let elements = BladeElements::new(&wing, case.solver.elements)?;
    ParamError::check_positive("solver.time_step", case.solver.time_step)?;
    ParamError::check_range("flight.gravity", free.gravity, 0.0, 1e3)?;
    free.mass.check()?;
    let dt = case.solver.time_step;
    let steps = case.solver.steps;
    let n = elements.n;
    let ll = LiftingLine::new(&elements, case.aero);
    // The policy sets the first cycle's primer too (from the initial state).
    let mut primer = policy(&CycleStart {
        cycle: 0,
        t: 0.0,
        body: free.initial,
        primer: free.primer,
    });
    let mut gait = primer.apply(&case.gait)?;
    let mut kin = Kinematics {
        wing,
        elements: elements.clone(),
        gait: gait.clone(),
        body: case.body,
    };
    // RK4 sub-steps for the aerodynamic state: the stability estimate of the constrained run
    // at the initial speed (with its own 25 % margin).
    // The ULLT's stiffness grows linearly with the airspeed, so each step scales that count by
    // the ratio of the fastest element airspeed to the probe's.
    let (substeps, probe_airspeed) = {
        let mut probe = kin.clone();
        probe.body.speed = free.initial.velocity.norm().max(case.body.speed);
        let mut scratch = AeroOutputs::default();
        let m =
            crate::simulation::stable_substeps(&probe, &ll, &case.aero, dt, steps, &mut scratch)?;
        let (mut ws, mut input, mut u_max) = (WingState::default(), AeroInput::default(), 0.0_f64);
        let period = probe.gait.period();
        for k in 0..64 {
            probe.evaluate_detail(period * k as f64 / 64.0, Detail::Elements, &mut ws)?;
            fill_input(&ws, &case.aero, &mut input);
            u_max = input.airspeed.iter().fold(u_max, |a, &b| a.max(b));
        }
        (m, u_max)
    };
    let mut max_substeps = substeps;

    let mut body = free.initial;
    let model_state = |kin: &Kinematics, t: f64, b: &BodyState| {
        BodyModel {
            mass: &free.mass,
            gravity: free.gravity,
            kin,
        }
        .state_of(t, b)
    };
    let mut x = model_state(&kin, 0.0, &body)?;
    let mut xi = vec![0.0; ll.state_len()];
    let mut out = AeroOutputs::default();
    let mut ws0 = WingState::default();
    kin.evaluate_with_body(0.0, Detail::Full, &body, &mut ws0)?;
    let mut in0 = AeroInput::default();
    fill_input(&ws0, &case.aero, &mut in0);
    ll.outputs(&xi, &in0, &mut out);
    let rates = (V3::zeros(), V3::zeros());
    let rec0 = loads(0, &kin, &ws0, &body, rates, &ll, &out, &in0, dt, &mut None)?;
    let (mut f0, mut m0) = (rec0.force, rec0.moment);
    let (mut f_prev, mut m_prev) = (f0, m0);
    let mut records = vec![rec0];
    let mut wake = Wake::new(n + 1);
    let k_shed = case.wake.shed_interval.max(1);
    if case.wake.mode != WakeMode::Off {
        wake.shed(0, &ws0.edge_trailing, &out.gamma);
    }
    let sample = |t: f64, b: &BodyState, x: &MomentumState, p: Primer| TrajectorySample {
        t,
        body: *b,
        euler: euler_angles(&b.attitude),
        primer: p,
        com: x.com,
        momentum: x.momentum,
        angular_momentum: x.angular_momentum,
    };
    let mut trajectory = vec![sample(0.0, &body, &x, primer)];
    let mut primers = vec![primer];
    let mut snapshots = Vec::new();
    let mut segments = Segments::default();
    let mut ws_half = WingState::default();
    let mut ws1 = WingState::default();
    let mut in_half = AeroInput::default();
    let mut in1 = AeroInput::default();
    // Gait phase elapsed since t = 0 and the next cycle boundary.
    let phase0 = gait.phase(0.0);
    let mut cycle = 0usize;
    let two_pi = 2.0 * std::f64::consts::PI;

    for step in 1..=steps {
        let t0 = (step - 1) as f64 * dt;
        let t1 = t0 + dt;
        let model = BodyModel {
            mass: &free.mass,
            gravity: free.gravity,
            kin: &kin,
        };
        // 1. Predictor with the load extrapolated from the last two steps.
        let pred = Load {
            force: f0,
            moment: m0,
            force_slope: (f0 - f_prev) / dt,
            moment_slope: (m0 - m_prev) / dt,
        };
        let (xh, x1p) = model.step(t0, dt, &x, &pred)?;
        let bh = model.derive(t0 + 0.5 * dt, &xh)?.body;
        let b1p = model.derive(t1, &x1p)?.body;
        // 2. Aerodynamic state with the predicted body path.
        kin.evaluate_with_body(t0 + 0.5 * dt, Detail::Elements, &bh, &mut ws_half)?;
        fill_input(&ws_half, &case.aero, &mut in_half);
        kin.evaluate_with_body(t1, Detail::Elements, &b1p, &mut ws1)?;
        fill_input(&ws1, &case.aero, &mut in1);
        let u_now = [&in0, &in_half, &in1]
            .iter()
            .flat_map(|i| i.airspeed.iter())
            .fold(0.0_f64, |a, &b| a.max(b));
        let m = ((substeps as f64) * u_now / probe_airspeed)
            .ceil()
            .max(substeps as f64);
        if m > crate::simulation::MAX_SUBSTEPS as f64 {
            return Err(NumericalError::Exploded {
                quantity: "RK4 sub-steps needed for stability (free flight)",
                step,
                time: t1,
                element: 0,
                value: m,
                limit: crate::simulation::MAX_SUBSTEPS as f64,
            }
            .into());
        }
        max_substeps = max_substeps.max(m as usize);
        advance_aero(&ll, &mut xi, dt, m as usize, [&in0, &in_half, &in1]);
        check_finite(&xi, step, t1, n)?;
        // 3. Loads at t1 with the predicted body.
        ll.outputs(&xi, &in1, &mut out);
        let rates_p = (V3::zeros(), V3::zeros());
        // dw/dt of the added mass is computed once per step, at the predicted state, and reused
        // for the corrected load (the two body states differ by O(Δt³)).
        let mut accel = None;
        let rec_p = loads(
            step, &kin, &ws1, &b1p, rates_p, &ll, &out, &in1, dt, &mut accel,
        )?;
        // 4. Corrector: the load linear between t0 and t1.
        let corr = Load {
            force: f0,
            moment: m0,
            force_slope: (rec_p.force - f0) / dt,
            moment_slope: (rec_p.moment - m0) / dt,
        };
        let (_, x1) = model.step(t0, dt, &x, &corr)?;
        let b1 = model.derive(t1, &x1)?.body;
        kin.evaluate_with_body(t1, Detail::Full, &b1, &mut ws1)?;
        fill_input(&ws1, &case.aero, &mut in1);
        ll.outputs(&xi, &in1, &mut out);
        let rates = (V3::zeros(), V3::zeros());
        let rec = loads(
            step, &kin, &ws1, &b1, rates, &ll, &out, &in1, dt, &mut accel,
        )?;
        (f_prev, m_prev) = (f0, m0);
        (f0, m0) = (rec.force, rec.moment);
        records.push(rec);
        body = b1;
        x = x1;

        // Wake: induced motion of a free wake (from the lattice at t0), then shedding at t1.
        if case.wake.mode != WakeMode::Off && step.is_multiple_of(k_shed) {
            if case.wake.mode == WakeMode::Free && wake.rows() > 0 {
                let first_free = match case.wake.age_limit {
                    Some(AgeLimit::Freeze { max_age_steps }) => {
                        wake.first_row_shed_at_or_after(step.saturating_sub(max_age_steps))
                    }
                    _ => 0,
                };
                let bound = BoundLattice {
                    quarter_chord: &ws0.edge_quarter_chord,
                    gamma: &records[step - k_shed].gamma,
                };
                match (&case.wake.core_growth, case.wake.core.radius()) {
                    (Some(g), Some(r0)) => wake.segments_with_core_growth(
                        Some(&bound),
                        g,
                        r0,
                        step - k_shed,
                        dt,
                        &mut segments,
                    ),
                    _ => wake.segments(Some(&bound), &mut segments),
                }
                let u = wake.induced_velocity(&segments, &case.wake, first_free, false);
                wake.advance(&u, k_shed as f64 * dt, first_free);
            }
            wake.shed(step, &ws1.edge_trailing, &out.gamma);
            wake.drop_aged(case.wake.age_limit, step);
        }
        std::mem::swap(&mut ws0, &mut ws1);
        std::mem::swap(&mut in0, &mut in1);
        if case.snapshot_steps.binary_search(&step).is_ok() {
            snapshots.push(crate::simulation::Snapshot {
                step,
                t: t1,
                wing: ws0.clone(),
                gamma: out.gamma.clone(),
                wake: wake.clone(),
                wake_velocity: Vec::new(),
            });
        }
        trajectory.push(sample(t1, &body, &x, primer));

        // Cycle boundary: the primer policy sets the next cycle's primer (phase continuous).
        let elapsed = gait.phase(t1) - phase0;
        if elapsed >= two_pi * (cycle + 1) as f64 - 1e-9 * two_pi && step < steps {
            cycle += 1;
            let next = policy(&CycleStart {
                cycle,
                t: t1,
                body,
                primer,
            });
            if next != primer {
                let phase_now = gait.phase(t1);
                let mut g = next.apply(&case.gait)?;
                g.phase_offset = phase_now - two_pi * g.frequency * t1;
                // Keep the elapsed-phase bookkeeping: phase0 stays the phase at t = 0 of the
                // first gait; elapsed = phase(t) − phase0 continues from the boundary.
                gait = g;
                kin.gait = gait.clone();
                primer = next;
                // Momentum is continuous across the change; the wing rates jump with the
                // frequency, so the body velocities are re-derived from X.
                body = BodyModel {
                    mass: &free.mass,
                    gravity: free.gravity,
                    kin: &kin,
                }
                .derive(t1, &x)?
                .body;
                kin.evaluate_with_body(t1, Detail::Full, &body, &mut ws0)?;
                fill_input(&ws0, &case.aero, &mut in0);
            }
            primers.push(primer);
        }
        observer(Progress {
            step,
            steps,
            wake_points: wake.points.len(),
        });
    }
    Ok(FreeFlightResult {
        result: SimulationResult {
            elements,
            wing,
            time_step: dt,
            substeps: max_substeps,
            records,
            snapshots,
            final_wing: ws0,
            final_wake: wake,
        },
        trajectory,
        primers,
    })
}

/// Mean composite inertia and COM over one cycle of `kin`'s gait (for the governor and trim).
pub fn cycle_mean_composite(
    mass: &MassProperties,
    kin: &Kinematics,
    samples: usize,
) -> Result<Composite, NumericalError> {
    let model = BodyModel {
        mass,
        gravity: 0.0,
        kin,
    };
    let period = kin.gait.period();
    let mut acc: Option<Composite> = None;
    for k in 0..samples {
        let c = model.composite(period * k as f64 / samples as f64)?;
        acc = Some(match acc {
            None => c,
            Some(a) => Composite {
                mass: a.mass,
                com: a.com + c.com,
                com_rate: a.com_rate + c.com_rate,
                inertia: a.inertia + c.inertia,
                relative_momentum: a.relative_momentum + c.relative_momentum,
            },
        });
    }
    let s = samples.max(1) as f64;
    let a = acc.ok_or(NumericalError::NonFinite {
        quantity: "cycle-mean inertia (no samples)",
        step: 0,
        time: 0.0,
        element: 0,
    })?;
    Ok(Composite {
        mass: a.mass,
        com: a.com / s,
        com_rate: a.com_rate / s,
        inertia: a.inertia / s,
        relative_momentum: a.relative_momentum / s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_angles_round_trip() {
        let (r, p, y) = (0.3, -0.4, 1.1);
        let e = euler_angles(&attitude_from_euler(r, p, y));
        assert!((e[0] - r).abs() < 1e-12 && (e[1] - p).abs() < 1e-12 && (e[2] - y).abs() < 1e-12);
        // Nose-up pitch: the body x-axis points up.
        let m = attitude_from_euler(0.0, 0.2, 0.0);
        assert!((m * V3::x()).z > 0.0);
    }
}
