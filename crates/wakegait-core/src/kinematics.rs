//! Shape variables, output functions and point kinematics (DESIGN.md §2, §4).
//!
//! **Shape variables** per wing: humerus angle θ5 (proximal segment) and radius angle θ6
//! (distal segment), absolute rotations about the body x-axis measured from the outboard
//! horizontal, positive tip-up; distal sweep ψ (rotation of the distal segment about its own
//! normal, positive sweeps the hand wing back towards −x); feathering α_f about the spanwise
//! axis (positive leading edge up). This is our interpretation of the seed's "one-axis" (θ5, θ6)
//! and "three-axes" (θ5, θ6, ψ, α_f) morphing (DESIGN.md §4 names the counts, not the axes).
//!
//! **Pose** of a point with flat-segment coordinates q = (x, r', 0) (see [`crate::geometry`];
//! r' = r on the proximal segment, r − l_p on the distal one), left wing, body frame
//! (DESIGN.md §4 "Wing pose"), with the shoulder pivot S and the humerus offset o of the
//! [`Mount`] (Aerobat: S = (0, 20.673, 7.524) mm, o = (0, −1.553, 5.796) mm):
//! - proximal: `r_B = S + R_x(θ5) (o + R_y(−α_f) q)`;
//! - distal: `r_B = W + R_d q`, `R_d = R_x(θ6) R_z(ψ) R_y(−α_f)`, wrist
//!   `W = S + R_x(θ5) (o + (0, l_p, 0))` (Aerobat: `S + R_x(θ5)(0, 48.447, 5.796)` mm, 6.82°
//!   above the θ5 direction).
//!
//! With the linkage's θ6 ≤ −1.6° the hand wing always points below the horizontal, a property
//! of the mechanism. The shoulder offset keeps each tip on its own side of the body
//! (`tests/validation_kinematics.rs` checks it over whole cycles of every preset).
//!
//! **Pitch axis.** The feathering turns each segment about the spanwise line x = x_a of the flat
//! planform ([`crate::geometry::PitchAxis`]; x_a = 0 by default), i.e. q is replaced by
//! `a + R_y(−α_f)(q − a)` with a = (x_a, 0, 0) before the segment rotation without feathering.
//! Since R_p and R_d already contain R_y(−α_f), this is `R q'` with the local shift
//! `q' = q − a + R_y(α_f) a` (and `q̇' = α̇_f ∂R_y(α_f)/∂α_f a` in the velocity): the axis
//! points stay on the unfeathered segment axis line whatever α_f.
//!
//! The right wing is the mirror image `M = diag(1, −1, 1)` of a left wing driven by the right
//! wing's own shape variables, so asymmetric gaits are represented (nothing assumes symmetry).
//! Velocities are analytic: `Ṙ` by the product rule from the shape-variable rates (Fourier
//! derivative or the linkage's velocity equations), never finite differences.
//!
//! **Body sections** (the gap between the wing roots, [`Segment::Body`]): a point at signed
//! arc length s and chord fraction f lies on the straight line between the two wings' root
//! points at that chord fraction, `p = ½(p_L + p_R) + (s/g)(p_L − p_R)` (g the root gap), with
//! the velocity interpolated the same way; its chord direction is the interpolated root chord
//! made normal to the line. This bridges the gap with a ruled surface that meets both wing
//! roots exactly (the lattice has no hole there) and is exactly mirror-symmetric for a
//! symmetric gait. The centre edge s = 0 is the midpoint of the two root points also when
//! g = 0 (the two roots meet there; with feathering they leave the symmetry plane on opposite
//! sides).

//! **Body** (DESIGN.md §2, §8): in the constrained mode ([`BodyParams`]) it flies at constant
//! speed U along inertial +x with fixed pitch attitude (`R_b = R_y(−pitch)`, nose up positive)
//! and an optional heave `z = A sin φ`; in free flight any [`BodyState`] (position, attitude,
//! velocity, body-frame rate ω_B) is given per evaluation ([`Kinematics::evaluate_with_body`]):
//! `r_I = p_b + R_b r_B`, `v_I = ṗ_b + R_b (ω_B × r_B + ṙ_B)`; the air is still, `V_rel = −v_I`.
//! Segment frames for the body's inertia come from [`segment_frames`] only.
//!
//! **Frames per element**: chord direction `e_c` (towards the leading edge), span direction
//! `e_s` along increasing arc length s (right tip → left tip on both wings), normal
//! `n = e_c × e_s` (up for a level wing). Gait phase `φ = 2π f t + φ_0`.

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

use crate::NumericalError;
use crate::geometry::{BladeElements, Mount, Section, Segment, Side, Wing};

/// A 3-vector in double precision: positions \[m\], velocities \[m/s\], unit directions.
pub type V3 = Vector3<f64>;

mod gait;
pub use gait::{
    DEFAULT_FREQUENCY, FourierSeries, GaitParams, Morphing, ShapeFunctions, ShapeState, presets,
};

/// Body motion: constant forward speed, fixed pitch attitude, optional heave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyParams {
    /// Forward speed U [m/s] (> 0).
    pub speed: f64,
    /// Pitch attitude (angle of attack of the body x-axis) \[rad\].
    pub pitch: f64,
    /// Heave amplitude A \[m\]: z = A sin φ.
    pub heave_amplitude: f64,
}

impl BodyParams {
    /// The prescribed body state at time `t` and gait phase `phase` advancing at
    /// `phase_rate` = 2πf: p_b = (U t, 0, A sin φ), R = R_y(−pitch), no rotation rate.
    pub fn state(&self, t: f64, phase: f64, phase_rate: f64) -> BodyState {
        let (rb, _) = rot_y(-self.pitch);
        let (u, a) = (self.speed, self.heave_amplitude);
        BodyState {
            position: V3::new(u * t, 0.0, a * phase.sin()),
            attitude: rb,
            velocity: V3::new(u, 0.0, a * phase_rate * phase.cos()),
            angular_velocity: V3::zeros(),
        }
    }
}

/// The body's state at one instant (DESIGN.md §2, §8): what the free-flight dynamics
/// ([`crate::dynamics`]) integrates and what the constrained mode prescribes
/// ([`BodyParams::state`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// Body origin (shoulder midpoint) p_b, inertial frame \[m\].
    pub position: V3,
    /// Body-to-inertial rotation R(q_E).
    pub attitude: Matrix3<f64>,
    /// Velocity of the body origin ṗ_b, inertial frame [m/s].
    pub velocity: V3,
    /// Angular velocity ω_B, body frame [rad/s] (Ṙ = R \[ω_B\]×).
    pub angular_velocity: V3,
}

impl Default for BodyState {
    fn default() -> Self {
        Self {
            position: V3::zeros(),
            attitude: Matrix3::identity(),
            velocity: V3::zeros(),
            angular_velocity: V3::zeros(),
        }
    }
}

/// A rigid wing segment's frame in the body frame: a material point with segment coordinates
/// q (flat-segment coordinates of [`crate::geometry`], offset so that the segment's joint is at
/// q = 0) is at `origin + rotation · q`.
///
/// For the right wing the frame is the mirror image `M = diag(1, −1, 1)` of a left wing driven
/// by the right wing's shape variables: `origin = M o`, `rotation = M R M` (a proper rotation),
/// so its segment coordinates are mirrored too (q' = M q): a mass property given for the left
/// wing (centre of mass c, inertia I) is `M c`, `M I M` on the right wing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentFrame {
    /// Joint (segment origin) in the body frame \[m\].
    pub origin: V3,
    /// Segment-to-body rotation.
    pub rotation: Matrix3<f64>,
    /// Rate of the origin in the body frame [m/s].
    pub origin_rate: V3,
    /// Angular velocity of the segment relative to the body, body frame [rad/s]
    /// (`Ṙ = [ω]× R`).
    pub angular_velocity: V3,
}

/// The frames of the proximal and distal segments of one wing for shape `shape`
/// (DESIGN.md §4): the single place the body dynamics reads the wing pose from.
///
/// Rates are analytic (product rule on the rotation chain). Accelerations are not needed: the
/// free-flight dynamics integrates momenta ([`crate::dynamics`]), whose equations contain only
/// positions and velocities of the segments.
pub fn segment_frames(
    shape: &ShapeState,
    proximal_span: f64,
    mount: &Mount,
    side: Side,
) -> [SegmentFrame; 2] {
    let pose = WingPose::new(shape, proximal_span, mount);
    let axial = |r: &Matrix3<f64>, r_dot: &Matrix3<f64>| {
        let w = r_dot * r.transpose();
        V3::new(
            0.5 * (w[(2, 1)] - w[(1, 2)]),
            0.5 * (w[(0, 2)] - w[(2, 0)]),
            0.5 * (w[(1, 0)] - w[(0, 1)]),
        )
    };
    let frames = [
        SegmentFrame {
            origin: pose.root,
            rotation: pose.rp,
            origin_rate: pose.root_dot,
            angular_velocity: axial(&pose.rp, &pose.rp_dot),
        },
        SegmentFrame {
            origin: pose.wrist,
            rotation: pose.rd,
            origin_rate: pose.wrist_dot,
            angular_velocity: axial(&pose.rd, &pose.rd_dot),
        },
    ];
    match side {
        Side::Left => frames,
        Side::Right => {
            let m = Matrix3::from_diagonal(&V3::new(1.0, -1.0, 1.0));
            frames.map(|f| SegmentFrame {
                origin: mirror(f.origin),
                rotation: m * f.rotation * m,
                origin_rate: mirror(f.origin_rate),
                // An axial vector mirrors with det(M) = −1: ω' = −M ω.
                angular_velocity: -mirror(f.angular_velocity),
            })
        }
    }
}

impl Default for BodyParams {
    fn default() -> Self {
        Self {
            speed: 1.0,
            pitch: 0.0,
            heave_amplitude: 0.0,
        }
    }
}

/// Everything about the wing at one instant (inertial frame), per element (len n) and per
/// element edge (len n + 1).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WingState {
    /// Time t \[s\].
    pub t: f64,
    /// Gait phase φ \[rad\].
    pub phase: f64,
    /// Shape variables of the left wing.
    pub left: ShapeState,
    /// Shape variables of the right wing.
    pub right: ShapeState,
    /// Body origin (shoulder midpoint) p_b \[m\].
    pub body_position: V3,
    /// Quarter-chord points of the elements \[m\], len = n.
    pub quarter_chord: Vec<V3>,
    /// Three-quarter-chord points of the elements \[m\], len = n.
    pub three_quarter_chord: Vec<V3>,
    /// Mid-chord points of the elements \[m\], len = n.
    pub mid_chord: Vec<V3>,
    /// Relative air velocity V_rel = −v_I at the quarter-chord points \[m/s\], len = n.
    pub vrel_quarter_chord: Vec<V3>,
    /// Relative air velocity at the three-quarter-chord points \[m/s\], len = n.
    pub vrel_three_quarter_chord: Vec<V3>,
    /// Relative air velocity at the mid-chord points \[m/s\], len = n.
    pub vrel_mid_chord: Vec<V3>,
    /// Unit chord vectors e_c (towards the leading edge), len = n.
    pub e_chord: Vec<V3>,
    /// Unit span vectors e_s (towards increasing s), len = n.
    pub e_span: Vec<V3>,
    /// Unit normals n = e_c × e_s, len = n.
    pub normal: Vec<V3>,
    /// Quarter-chord point of the left wing's tip in the body frame \[m\].
    pub left_tip: V3,
    /// Velocity of [`WingState::left_tip`] in the body frame \[m/s\] (what splits the cycle
    /// into half-strokes, DESIGN.md §2).
    pub left_tip_velocity: V3,
    /// Leading-edge points of the element edges \[m\], len = n + 1 (empty with
    /// [`Detail::Elements`]).
    pub edge_leading: Vec<V3>,
    /// Quarter-chord points of the element edges \[m\], len = n + 1 (empty with
    /// [`Detail::Elements`]).
    pub edge_quarter_chord: Vec<V3>,
    /// Trailing-edge points of the element edges \[m\], len = n + 1 (empty with
    /// [`Detail::Elements`]).
    pub edge_trailing: Vec<V3>,
}

impl WingState {
    /// The wing's surface as one quad per element over the points [leading edges…, trailing
    /// edges…] (2(n + 1) points): element i is (i, i + 1, m + i + 1, m + i), m = n + 1, i.e.
    /// leading edge → trailing edge. The one mesh convention of the wing for every output.
    pub fn element_quads(&self) -> impl Iterator<Item = [usize; 4]> {
        let m = self.edge_leading.len();
        (0..m.saturating_sub(1)).map(move |i| [i, i + 1, m + i + 1, m + i])
    }
}

/// Rotation about x by `a` and its derivative with respect to `a`.
fn rot_x(a: f64) -> (Matrix3<f64>, Matrix3<f64>) {
    let (s, c) = a.sin_cos();
    (
        Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        Matrix3::new(0.0, 0.0, 0.0, 0.0, -s, -c, 0.0, c, -s),
    )
}
fn rot_y(a: f64) -> (Matrix3<f64>, Matrix3<f64>) {
    let (s, c) = a.sin_cos();
    (
        Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        Matrix3::new(-s, 0.0, c, 0.0, 0.0, 0.0, -c, 0.0, -s),
    )
}
fn rot_z(a: f64) -> (Matrix3<f64>, Matrix3<f64>) {
    let (s, c) = a.sin_cos();
    (
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
        Matrix3::new(-s, -c, 0.0, c, -s, 0.0, 0.0, 0.0, 0.0),
    )
}

/// Segment rotations, root and wrist of one (left-frame) wing in the body frame.
struct WingPose {
    /// Feathering angle α_f and rate, and the pitch-axis position x_a \[m\] (flat segment).
    feather: (f64, f64, f64),
    rp: Matrix3<f64>,
    rp_dot: Matrix3<f64>,
    rd: Matrix3<f64>,
    rd_dot: Matrix3<f64>,
    /// Root point `S + R_x(θ5) o` and its velocity.
    root: V3,
    root_dot: V3,
    wrist: V3,
    wrist_dot: V3,
}

impl WingPose {
    fn new(q: &ShapeState, proximal_span: f64, mount: &Mount) -> Self {
        let (rx5, drx5) = rot_x(q.humerus);
        let (rx6, drx6) = rot_x(q.radius);
        let (ry, dry) = rot_y(-q.pitch);
        let (rz, drz) = rot_z(q.sweep);
        let rp = rx5 * ry;
        let rp_dot = drx5 * ry * q.humerus_rate - rx5 * dry * q.pitch_rate;
        let rd = rx6 * rz * ry;
        let rd_dot = drx6 * rz * ry * q.radius_rate + rx6 * drz * ry * q.sweep_rate
            - rx6 * rz * dry * q.pitch_rate;
        let shoulder = V3::from(mount.shoulder());
        let [oy, oz] = mount.humerus_offset();
        let offset = V3::new(0.0, oy, oz);
        let to_wrist = offset + V3::new(0.0, proximal_span, 0.0);
        Self {
            feather: (q.pitch, q.pitch_rate, 0.0),
            root: shoulder + rx5 * offset,
            root_dot: drx5 * offset * q.humerus_rate,
            wrist: shoulder + rx5 * to_wrist,
            wrist_dot: drx5 * to_wrist * q.humerus_rate,
            rp,
            rp_dot,
            rd,
            rd_dot,
        }
    }

    /// Feathering about the spanwise line x = `x_a` of the flat segment instead of x = 0.
    fn with_pitch_axis(mut self, x_a: f64) -> Self {
        self.feather.2 = x_a;
        self
    }

    /// The flat-segment point q shifted so that the feathering in R turns it about the pitch
    /// axis: q' = q − a + R_y(α_f) a, and q̇' (module documentation).
    fn about_pitch_axis(&self, q: V3) -> (V3, V3) {
        let (pitch, rate, x_a) = self.feather;
        if x_a == 0.0 {
            return (q, V3::zeros());
        }
        let (s, c) = pitch.sin_cos();
        // R_y(α) a = x_a (cos α, 0, −sin α).
        let shift = V3::new(x_a * (c - 1.0), 0.0, -x_a * s);
        (q + shift, V3::new(-x_a * s, 0.0, -x_a * c) * rate)
    }

    /// Body-frame position and velocity of a flat-segment point of a wing section.
    fn point(&self, sec: &Section, fraction: f64, proximal_span: f64) -> (V3, V3) {
        match sec.segment {
            Segment::Distal => {
                let q = V3::new(sec.x_at(fraction), sec.r - proximal_span, 0.0);
                let (q, q_dot) = self.about_pitch_axis(q);
                (
                    self.wrist + self.rd * q,
                    self.wrist_dot + self.rd_dot * q + self.rd * q_dot,
                )
            }
            // Body sections are interpolated by the caller from the root sections (r = 0).
            Segment::Proximal | Segment::Body => {
                let r = if sec.segment == Segment::Body {
                    0.0
                } else {
                    sec.r
                };
                let q = V3::new(sec.x_at(fraction), r, 0.0);
                let (q, q_dot) = self.about_pitch_axis(q);
                (
                    self.root + self.rp * q,
                    self.root_dot + self.rp_dot * q + self.rp * q_dot,
                )
            }
        }
    }

    /// Chord and spanwise unit vectors (left-wing frame) of a wing section's segment.
    fn axes(&self, segment: Segment) -> (V3, V3) {
        let rot = if segment == Segment::Distal {
            &self.rd
        } else {
            &self.rp
        };
        (rot.column(0).into_owned(), rot.column(1).into_owned())
    }
}

/// How much of the wing state to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detail {
    /// Element points, velocities and frames only.
    Elements,
    /// Also the leading-edge, quarter-chord and trailing-edge points of every edge.
    Full,
}

/// Evaluates the wing's pose and velocities at any time.
#[derive(Debug, Clone, PartialEq)]
pub struct Kinematics {
    /// The checked wing pair.
    pub wing: Wing,
    /// Blade elements of the wing pair (n elements).
    pub elements: BladeElements,
    /// The gait: frequency, phase offset and each wing's morphing.
    pub gait: GaitParams,
    /// Body motion of the constrained mode.
    pub body: BodyParams,
}

fn mirror(v: V3) -> V3 {
    V3::new(v.x, -v.y, v.z)
}

impl Kinematics {
    /// Fills `state` for time `t` (buffers are reused), including the element edges.
    pub fn evaluate_into(&self, t: f64, state: &mut WingState) -> Result<(), NumericalError> {
        self.evaluate_detail(t, Detail::Full, state)
    }

    /// Fills `state` for time `t` with the requested detail; with [`Detail::Elements`] the edge
    /// vectors are left empty (what the aerodynamic inputs need, at half the cost).
    pub fn evaluate_detail(
        &self,
        t: f64,
        detail: Detail,
        state: &mut WingState,
    ) -> Result<(), NumericalError> {
        let phase = self.gait.phase(t);
        let omega = 2.0 * PI * self.gait.frequency;
        let body = self.body.state(t, phase, omega);
        self.evaluate_with_body(t, detail, &body, state)
    }

    /// Fills `state` for time `t` with the body in state `body` (free flight, DESIGN.md §8):
    /// `r_I = p_b + R r_B`, `v_I = ṗ_b + R(ω_B × r_B + ṙ_B)`. With ω_B = 0 the arithmetic is
    /// exactly that of the prescribed body (the constrained mode is unchanged bit for bit).
    pub fn evaluate_with_body(
        &self,
        t: f64,
        detail: Detail,
        body: &BodyState,
        state: &mut WingState,
    ) -> Result<(), NumericalError> {
        let phase = self.gait.phase(t);
        let omega = 2.0 * PI * self.gait.frequency;
        let left = self.gait.left.shape(phase, omega)?;
        let right = self.gait.right.shape(phase, omega)?;
        let lp = self.wing.params.proximal_span;
        let mount = self.wing.params.mount;
        let x_a = self.wing.pitch_axis_x();
        let pose_l = WingPose::new(&left, lp, &mount).with_pitch_axis(x_a);
        let pose_r = WingPose::new(&right, lp, &mount).with_pitch_axis(x_a);
        let rb = body.attitude;
        let pb = body.position;
        let vb = body.velocity;
        let wb = body.angular_velocity;
        let rotating = wb != V3::zeros();
        let gap = self.wing.root_gap;

        // Body-frame position and velocity of a wing section's point (mirrored for the right
        // wing); body sections on the line between the two root points.
        let wing_point = |sec: &Section, side: Side, fraction: f64| -> (V3, V3) {
            if side == Side::Left {
                pose_l.point(sec, fraction, lp)
            } else {
                let (p, v) = pose_r.point(sec, fraction, lp);
                (mirror(p), mirror(v))
            }
        };
        let body_point = |sec: &Section, fraction: f64| -> (V3, V3) {
            if sec.segment != Segment::Body {
                return wing_point(sec, sec.side, fraction);
            }
            let (pl, vl) = wing_point(sec, Side::Left, fraction);
            let (pr, vr) = wing_point(sec, Side::Right, fraction);
            let t = if gap > 0.0 { sec.r / gap } else { 0.0 };
            (
                (pl + pr) * 0.5 + (pl - pr) * t,
                (vl + vr) * 0.5 + (vl - vr) * t,
            )
        };
        // Inertial position and relative air velocity of a point.
        let point = |sec: &Section, fraction: f64| -> (V3, V3) {
            let (p, v) = body_point(sec, fraction);
            let v = if rotating { wb.cross(&p) + v } else { v };
            (pb + rb * p, -(vb + rb * v))
        };
        // Chord direction (towards the leading edge) and span direction (increasing s), body
        // frame.
        let axes = |sec: &Section| -> (V3, V3) {
            let of_side = |side: Side| {
                let pose = if side == Side::Left { &pose_l } else { &pose_r };
                let (ec, eo) = pose.axes(sec.segment);
                if side == Side::Left {
                    (ec, eo)
                } else {
                    (mirror(ec), -mirror(eo))
                }
            };
            if sec.segment != Segment::Body {
                return of_side(sec.side);
            }
            let (cl, _) = of_side(Side::Left);
            let (cr, _) = of_side(Side::Right);
            let t = if gap > 0.0 { sec.r / gap } else { 0.0 };
            let es = (wing_point(sec, Side::Left, 0.25).0 - wing_point(sec, Side::Right, 0.25).0)
                .try_normalize(0.0)
                .unwrap_or(V3::y());
            let c = (cl + cr) * 0.5 + (cl - cr) * t;
            let ec = (c - es * c.dot(&es)).try_normalize(0.0).unwrap_or(V3::x());
            (ec, es)
        };
        let n = self.elements.n;
        state.t = t;
        state.phase = phase;
        state.left = left;
        state.right = right;
        state.body_position = pb;
        let tip = self.wing.section(self.wing.semi_span, Side::Left);
        (state.left_tip, state.left_tip_velocity) = pose_l.point(&tip, 0.25, lp);
        for v in [
            &mut state.quarter_chord,
            &mut state.three_quarter_chord,
            &mut state.mid_chord,
            &mut state.vrel_quarter_chord,
            &mut state.vrel_three_quarter_chord,
            &mut state.vrel_mid_chord,
            &mut state.e_chord,
            &mut state.e_span,
            &mut state.normal,
        ] {
            v.clear();
            v.reserve(n);
        }
        for sec in &self.elements.sections {
            let (p25, v25) = point(sec, 0.25);
            let (p75, v75) = point(sec, 0.75);
            let (p50, v50) = point(sec, 0.5);
            let (ec, es) = axes(sec);
            let (ec, es) = (rb * ec, rb * es);
            state.quarter_chord.push(p25);
            state.three_quarter_chord.push(p75);
            state.mid_chord.push(p50);
            state.vrel_quarter_chord.push(v25);
            state.vrel_three_quarter_chord.push(v75);
            state.vrel_mid_chord.push(v50);
            state.normal.push(ec.cross(&es));
            state.e_chord.push(ec);
            state.e_span.push(es);
        }
        for v in [
            &mut state.edge_leading,
            &mut state.edge_quarter_chord,
            &mut state.edge_trailing,
        ] {
            v.clear();
            v.reserve(n + 1);
        }
        if detail == Detail::Elements {
            return Ok(());
        }
        for sec in &self.elements.edges {
            state.edge_leading.push(point(sec, 0.0).0);
            state.edge_quarter_chord.push(point(sec, 0.25).0);
            state.edge_trailing.push(point(sec, 1.0).0);
        }
        Ok(())
    }

    /// Quarter-chord point of the left wing's tip and its velocity in the body frame at time
    /// `t` \[m\], [m/s] (what [`crate::metrics::HalfStroke`] splits the cycle by).
    pub fn left_tip(&self, t: f64) -> Result<(V3, V3), NumericalError> {
        self.left_wing_point(t, self.wing.semi_span, 0.25)
    }

    /// Body-frame position and velocity of the left wing's point at span coordinate `r`
    /// (0 = root, l = tip) and chord fraction `fraction` (0 = leading edge) at time `t`.
    pub fn left_wing_point(
        &self,
        t: f64,
        r: f64,
        fraction: f64,
    ) -> Result<(V3, V3), NumericalError> {
        let omega = 2.0 * PI * self.gait.frequency;
        let left = self.gait.left.shape(self.gait.phase(t), omega)?;
        let lp = self.wing.params.proximal_span;
        let pose = WingPose::new(&left, lp, &self.wing.params.mount);
        Ok(pose.point(&self.wing.section(r, Side::Left), fraction, lp))
    }

    /// A new [`WingState`] at time `t` \[s\], element edges included.
    pub fn evaluate(&self, t: f64) -> Result<WingState, NumericalError> {
        let mut s = WingState::default();
        self.evaluate_into(t, &mut s)?;
        Ok(s)
    }
}
