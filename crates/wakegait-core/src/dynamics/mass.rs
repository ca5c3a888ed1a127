//! Mass properties of the robot and its composite quantities at a shape (DESIGN.md §8).
//!
//! The robot is five rigid bodies: the core body (mass m_b, centre of mass c_b and inertia I_b
//! about it, body frame) and, per wing, the proximal and distal segments (mass m_k, centre of
//! mass c_k^loc and diagonal inertia I_k^loc about it in segment coordinates, see
//! [`crate::kinematics::SegmentFrame`]; the right wing mirrors the left in y).
//!
//! Composite quantities at shape q_a(t) (body frame; [`composite`]):
//! - total mass M, centre of mass `r_c = Σ m_k c_k / M`, its rate ṙ_c;
//! - inertia about the system COM `J = Σ_k [R_k I_k^loc R_kᵀ + m_k (|d_k|² 1 − d_k d_kᵀ)]`,
//!   `d_k = c_k − r_c`;
//! - relative angular momentum `h = Σ_k [m_k d_k × ḋ_k + R_k I_k^loc R_kᵀ ω_k,rel]`.
//!
//! [`system_momentum`] sums P and H over the five bodies directly, independently of this
//! algebra (the momentum test of `tests/validation_dynamics.rs` uses it to verify [`composite`]).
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

use nalgebra::Matrix3;

use crate::ParamError;
use crate::geometry::{Side, WingParams};
use crate::kinematics::{BodyState, ShapeState, V3, segment_frames};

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
