//! The body's equations of motion in momentum form and the aerodynamic loads at an instant
//! (DESIGN.md §8).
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
//! [`super::mass::system_momentum`]). Integrating momenta rather than (ṗ_b, ω_B) needs no segment
//! accelerations and no mass-matrix derivative (the Newton–Euler form follows by
//! differentiating P and H).
//!
//! **Euler angles** (outputs only; the state is a quaternion): R = R_z(ψ) R_y(−θ) R_x(φ) with
//! roll φ (positive: right wing down), pitch θ (positive: nose up, as `flight.body_pitch_deg`)
//! and yaw ψ (positive: nose to the left, about +z). Body rates (p, q, r) are the components
//! of ω_B on the body axes x (forward), y (left), z (up); a positive q pitches the nose down.
//!
//! The loads on the body are those of the one step assembly of [`crate::simulation`] (the
//! element forces of §5 with profile drag and the non-circulatory couple), with the power
//! relative to the body's rigid motion; the added-mass dw/dt is a central difference over
//! ±10⁻⁴ Δt with the body extrapolated at its own rates (`extrapolate`; see
//! [`crate::dynamics::free_flight`] for what that leaves out).

use nalgebra::{Matrix3, UnitQuaternion};

use super::mass::{Composite, MassProperties, composite};
use crate::NumericalError;
use crate::kinematics::{BodyState, Kinematics, ShapeState, V3};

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
pub(super) struct MomentumState {
    pub(super) com: V3,
    pub(super) momentum: V3,
    pub(super) attitude: UnitQuaternion<f64>,
    pub(super) angular_momentum: V3,
}

/// External load on the body over a step: force and moment about the body origin, linear in
/// time: value(t0 + τ) = value0 + τ · slope.
#[derive(Debug, Clone, Copy)]
pub(super) struct Load {
    pub(super) force: V3,
    pub(super) moment: V3,
    pub(super) force_slope: V3,
    pub(super) moment_slope: V3,
}

impl Load {
    pub(super) fn at(&self, tau: f64) -> (V3, V3) {
        (
            self.force + self.force_slope * tau,
            self.moment + self.moment_slope * tau,
        )
    }
}

/// The body model: mass properties, gravity, and the gait that moves the wings.
pub(super) struct BodyModel<'a> {
    pub(super) mass: &'a MassProperties,
    pub(super) gravity: f64,
    pub(super) kin: &'a Kinematics,
}

/// X and its time derivative's building blocks at one instant.
pub(super) struct Derived {
    pub(super) body: BodyState,
    /// ω_B-dependent COM offset R r_c (inertial) \[m\].
    pub(super) com_offset: V3,
}

impl BodyModel<'_> {
    pub(super) fn shapes(&self, t: f64) -> Result<(ShapeState, ShapeState), NumericalError> {
        let g = &self.kin.gait;
        let (phase, rate) = (g.phase(t), 2.0 * std::f64::consts::PI * g.frequency);
        Ok((g.left.shape(phase, rate)?, g.right.shape(phase, rate)?))
    }

    pub(super) fn composite(&self, t: f64) -> Result<Composite, NumericalError> {
        let (l, r) = self.shapes(t)?;
        Ok(composite(self.mass, &l, &r, &self.kin.wing.params))
    }

    pub(super) fn derive(&self, t: f64, x: &MomentumState) -> Result<Derived, NumericalError> {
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

    pub(super) fn state_of(
        &self,
        t: f64,
        body: &BodyState,
    ) -> Result<MomentumState, NumericalError> {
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

    pub(super) fn derivative(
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
    pub(super) fn rk4(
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
    pub(super) fn step(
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

/// The body state a short time `h` away, by a first-order extrapolation with the state's own
/// rates (for the added-mass dw/dt difference quotient).
pub(super) fn extrapolate(b: &BodyState, accel: V3, alpha: V3, h: f64) -> BodyState {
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
    pub(super) fn euler_angles_round_trip() {
        let (r, p, y) = (0.3, -0.4, 1.1);
        let e = euler_angles(&attitude_from_euler(r, p, y));
        assert!((e[0] - r).abs() < 1e-12 && (e[1] - p).abs() < 1e-12 && (e[2] - y).abs() < 1e-12);
        // Nose-up pitch: the body x-axis points up.
        let m = attitude_from_euler(0.0, 0.2, 0.0);
        assert!((m * V3::x()).z > 0.0);
    }
}
