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
//! | module | concept |
//! |---|---|
//! | [`mass`] | mass properties of the five bodies, composite COM/inertia/relative momentum, direct momentum sum |
//! | [`primer`] | the primer ω: slowly varying gait parameters, one per cycle |
//! | [`body`] | the momentum state X = (p_c, P, R, H), its derivative and RK4 step, Euler angles, the aerodynamic loads at an instant |
//! | [`free_flight`] | the free body of the one time loop and its cycles ([`simulate_free`]) |
//!
//! Gravity g = (0, 0, −g0) with g0 = 9.80665 m/s² (inertial z up, DESIGN.md §2).
//!
//! Units: SI (kg, m, s, rad); `_deg` only in the CSV names of [`PRIMER_NAMES`].

pub mod body;
pub mod free_flight;
pub mod mass;
pub mod primer;

pub use body::{attitude_from_euler, cycle_mean_composite, euler_angles};
pub use free_flight::{
    CycleStart, FreeFlightParams, FreeFlightResult, Predictor, TrajectorySample, simulate_free,
};
pub use mass::{Composite, MassProperties, SegmentMass, composite, system_momentum};
pub use primer::{PRIMER_LEN, PRIMER_NAMES, Primer};

/// Largest fluid density of free flight [kg/m³]. The body's displaced-fluid inertia (its added
/// mass) is not modelled: for Aerobat's core, ≈ 100 × 40 × 30 mm (the inertia estimate of
/// [`MassProperties::aerobat`]), V ≈ 1.2e-4 m³, taken as a sphere of that volume (added-mass
/// coefficient ½, Lamb 1932 §92) it is ½ ρ V = 0.6 g at 10 kg/m³, 1.5 % of the 40.8 g robot
/// (0.07 g, 0.2 %, in air), and 60 g, more than the robot, in water. Free flight is refused
/// above this density (`wakegait-io`'s validation of `flight.density`); constrained runs are
/// not limited (their body motion is prescribed).
pub const MAX_FREE_FLIGHT_DENSITY: f64 = 10.0;

/// Standard gravity g0 [m/s²] (CGPM 1901).
pub const STANDARD_GRAVITY: f64 = 9.806_65;
/// `flight.dynamics`: the body prescribed (today's behaviour) or integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FlightDynamics {
    /// Constant speed and attitude ([`crate::kinematics::BodyParams`]); the default.
    #[default]
    Constrained,
    /// The body state integrated by [`simulate_free`].
    Free,
}
