//! Aerobat's Kinetic Sculpture linkage: humerus and radius angles from the crank angle
//! (DESIGN.md §4, "embodied morphing").
//!
//! A planar, crank-driven chain of loops in body-(y outboard, z up) coordinates \[mm\]. With
//! `e(φ) = (cos φ, sin φ)` and `R(φ)` the 2-D rotation, the loop-closure equations are
//!
//! 1. `P1 + L1 e(θ1) + L2a e(θ2) = P5 + R(θ5 − α3)(−L3b, L3c)`
//! 2. `P1 + L1 e(θ1) + R(θ2)(L2b, L2c) + L4 e(θ3) = P8 + R(θ8)(−L5a, L5b)`
//! 3. `P8 + R(θ8)(L5c, L5d) + L6 e(θ9) = P5 + R(θ5)(L3a + L3c sin α3, L3c cos α3) + R(θ6)(L7b, L7c)`
//!
//! with `θ1` the crank angle. Each loop has two unknown angles and is solved in closed form as
//! a circle–circle intersection (the joint lies at a known distance from two known points); the
//! assembly branch of each loop (which of the two intersections) is a parameter whose default
//! reproduces the published reference solution (θ1 = 0 → θ5 = −62.5°, θ6 = −17.3°). The angular
//! rates come from the differentiated loop equations: every term `θ̇ J r` shares the 90°
//! rotation `J`, so each loop gives a 2×2 linear system `Σ θ̇_k r_k = 0` for its two unknown
//! rates. Nothing is differenced numerically.
//!
//! Link lengths as published with the public Aerobat simulator (DESIGN.md §4): L1 = 7.5 (crank),
//! L2a = 35, L2b = 5 cos 35°, L2c = 5 sin 35°, L3a = 50, L3b = 6.71, L3c = 6, L4 = 36,
//! L5a = 11.18, L5b = 10, L5c = 78.78, L5d = −3.89, L6 = 36, L7b = 35, L7c = 15; P1 = (−10, −9.8),
//! P5 = 22 (cos 20°, sin 20°), P8 = 22 (sin 25°, cos 25°), α3 = −15°. Units cancel in the angles;
//! lengths stay in mm inside this module only.

use crate::NumericalError;

type V2 = [f64; 2];

/// Link lengths \[mm\], ground pivots \[mm\] and the humerus bend \[rad\] of the linkage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkageParams {
    /// Crank length L1 (term `L1 e(θ1)`, loops 1 and 2) \[mm\].
    pub l1: f64,
    /// Link 2 from the crank tip to the humerus joint, L2a (loop 1) \[mm\].
    pub l2a: f64,
    /// Link 2 offset `(L2b, L2c)` from the crank tip to link 4's joint, along-link component L2b
    /// (loop 2) \[mm\].
    pub l2b: f64,
    /// Link 2 offset `(L2b, L2c)` from the crank tip to link 4's joint, transverse component L2c
    /// (loop 2) \[mm\].
    pub l2c: f64,
    /// Humerus (link 3) offset `(L3a + L3c sin α3, L3c cos α3)` from P5 to the elbow, length
    /// L3a (loop 3) \[mm\].
    pub l3a: f64,
    /// Humerus offset `(−L3b, L3c)` from P5 to link 2's joint, component L3b (loop 1) \[mm\].
    pub l3b: f64,
    /// Humerus offset `(−L3b, L3c)` from P5 to link 2's joint, component L3c (loop 1; also the bent
    /// humerus of [`crate::geometry::Mount::Aerobat`]) \[mm\].
    pub l3c: f64,
    /// Link 4 length L4 (term `L4 e(θ3)`, loop 2) \[mm\].
    pub l4: f64,
    /// Link 5 offset `(−L5a, L5b)` from P8 to link 4's joint, component L5a (loop 2) \[mm\].
    pub l5a: f64,
    /// Link 5 offset `(−L5a, L5b)` from P8 to link 4's joint, component L5b (loop 2) \[mm\].
    pub l5b: f64,
    /// Link 5 offset `(L5c, L5d)` from P8 to link 6's joint, component L5c (loop 3) \[mm\].
    pub l5c: f64,
    /// Link 5 offset `(L5c, L5d)` from P8 to link 6's joint, component L5d (loop 3) \[mm\].
    pub l5d: f64,
    /// Link 6 length L6 (term `L6 e(θ9)`, loop 3) \[mm\].
    pub l6: f64,
    /// Radius (link 7) offset `(L7b, L7c)` from the elbow to link 6's joint, component L7b
    /// (loop 3) \[mm\].
    pub l7b: f64,
    /// Radius (link 7) offset `(L7b, L7c)` from the elbow to link 6's joint, component L7c
    /// (loop 3) \[mm\].
    pub l7c: f64,
    /// Ground pivot P1 of the crank (y, z) \[mm\].
    pub p1: V2,
    /// Ground pivot P5 of the humerus, the shoulder (y, z) \[mm\].
    pub p5: V2,
    /// Ground pivot P8 of link 5 (y, z) \[mm\].
    pub p8: V2,
    /// Humerus bend α3 \[rad\].
    pub alpha3: f64,
    /// Assembly branch (+1 or −1) of loops 1, 2, 3.
    pub branches: [f64; 3],
}

impl Default for LinkageParams {
    fn default() -> Self {
        let d = f64::to_radians;
        Self {
            l1: 7.5,
            l2a: 35.0,
            l2b: 5.0 * d(35.0).cos(),
            l2c: 5.0 * d(35.0).sin(),
            l3a: 50.0,
            l3b: 6.71,
            l3c: 6.0,
            l4: 36.0,
            l5a: 11.18,
            l5b: 10.0,
            l5c: 78.78,
            l5d: -3.89,
            l6: 36.0,
            l7b: 35.0,
            l7c: 15.0,
            p1: [-10.0, -9.8],
            p5: [22.0 * d(20.0).cos(), 22.0 * d(20.0).sin()],
            p8: [22.0 * d(25.0).sin(), 22.0 * d(25.0).cos()],
            alpha3: d(-15.0),
            branches: DEFAULT_BRANCHES,
        }
    }
}

/// Branches that reproduce the reference solution of DESIGN.md §4.
pub const DEFAULT_BRANCHES: [f64; 3] = [1.0, 1.0, 1.0];

/// All loop angles \[rad\] and their rates [rad/s] at one crank angle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkageState {
    /// Crank angle θ1 \[rad\].
    pub theta1: f64,
    /// Angle θ2 of link 2 \[rad\].
    pub theta2: f64,
    /// Angle θ3 of link 4 \[rad\].
    pub theta3: f64,
    /// Humerus angle θ5 \[rad\].
    pub theta5: f64,
    /// Radius angle θ6 \[rad\].
    pub theta6: f64,
    /// Angle θ8 of link 5 about P8 \[rad\].
    pub theta8: f64,
    /// Angle θ9 of link 6 \[rad\].
    pub theta9: f64,
    /// Crank rate dθ1/dt \[rad/s\] (the given one).
    pub rate1: f64,
    /// dθ2/dt \[rad/s\].
    pub rate2: f64,
    /// dθ3/dt \[rad/s\].
    pub rate3: f64,
    /// Humerus rate dθ5/dt \[rad/s\].
    pub rate5: f64,
    /// Radius rate dθ6/dt \[rad/s\].
    pub rate6: f64,
    /// dθ8/dt \[rad/s\].
    pub rate8: f64,
    /// dθ9/dt \[rad/s\].
    pub rate9: f64,
}

fn e(a: f64) -> V2 {
    [a.cos(), a.sin()]
}
fn rot(a: f64, v: V2) -> V2 {
    let (s, c) = a.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}
fn add(a: V2, b: V2) -> V2 {
    [a[0] + b[0], a[1] + b[1]]
}
fn sub(a: V2, b: V2) -> V2 {
    [a[0] - b[0], a[1] - b[1]]
}
fn scale(k: f64, a: V2) -> V2 {
    [k * a[0], k * a[1]]
}
fn angle(v: V2) -> f64 {
    v[1].atan2(v[0])
}
fn norm(v: V2) -> f64 {
    v[0].hypot(v[1])
}

/// Intersection of the circle (c1, r1) with the circle (c2, r2) on branch `sign`.
fn circle_intersection(c1: V2, r1: f64, c2: V2, r2: f64, sign: f64) -> Option<V2> {
    let d_vec = sub(c2, c1);
    let d = norm(d_vec);
    if !(d > 0.0) {
        return None;
    }
    let a = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d);
    let h2 = r1 * r1 - a * a;
    if !(h2 >= 0.0) {
        return None;
    }
    let ex = scale(1.0 / d, d_vec);
    let ey = [-ex[1], ex[0]];
    Some(add(add(c1, scale(a, ex)), scale(sign * h2.sqrt(), ey)))
}

/// Solve `[c1 c2] [x; y] = rhs` (columns c1, c2).
fn solve2(c1: V2, c2: V2, rhs: V2) -> Option<(f64, f64)> {
    let det = c1[0] * c2[1] - c2[0] * c1[1];
    if det.abs() < 1e-12 * (norm(c1) * norm(c2)).max(1e-300) {
        return None;
    }
    Some((
        (rhs[0] * c2[1] - c2[0] * rhs[1]) / det,
        (c1[0] * rhs[1] - rhs[0] * c1[1]) / det,
    ))
}

impl LinkageParams {
    /// Solves the three loops at crank angle `crank` \[rad\] with crank rate `crank_rate` [rad/s].
    pub fn solve(&self, crank: f64, crank_rate: f64) -> Result<LinkageState, NumericalError> {
        let open = |loop_index| NumericalError::LinkageOpen {
            crank_deg: crank.to_degrees(),
            loop_index,
        };
        let p = self;
        // Loop 1: joint J at distance L2a from A and |v1| from P5.
        let a1 = scale(p.l1, e(crank));
        let a = add(p.p1, a1);
        let v1 = [-p.l3b, p.l3c];
        let j = circle_intersection(a, p.l2a, p.p5, norm(v1), p.branches[0]).ok_or(open(1))?;
        let theta2 = angle(sub(j, a));
        let theta5 = angle(sub(j, p.p5)) - angle(v1) + p.alpha3;
        // Loop 2: joint K at distance L4 from B and |v2| from P8.
        let u2 = [p.l2b, p.l2c];
        let b = add(a, rot(theta2, u2));
        let v2 = [-p.l5a, p.l5b];
        let k = circle_intersection(b, p.l4, p.p8, norm(v2), p.branches[1]).ok_or(open(2))?;
        let theta3 = angle(sub(k, b));
        let theta8 = angle(sub(k, p.p8)) - angle(v2);
        // Loop 3: joint E at distance L6 from C and |v4| from D.
        let u5 = [p.l5c, p.l5d];
        let c = add(p.p8, rot(theta8, u5));
        let v3 = [p.l3a + p.l3c * p.alpha3.sin(), p.l3c * p.alpha3.cos()];
        let dpt = add(p.p5, rot(theta5, v3));
        let v4 = [p.l7b, p.l7c];
        let e_pt = circle_intersection(c, p.l6, dpt, norm(v4), p.branches[2]).ok_or(open(3))?;
        let theta9 = angle(sub(e_pt, c));
        let theta6 = angle(sub(e_pt, dpt)) - angle(v4);

        // Rates: each loop Σ θ̇_k r_k = 0 with r_k the rotated link vectors.
        let r2 = scale(p.l2a, e(theta2));
        let r5 = rot(theta5 - p.alpha3, v1);
        let (rate2, rate5) = solve2(r2, scale(-1.0, r5), scale(-crank_rate, a1)).ok_or(open(1))?;
        let r3 = scale(p.l4, e(theta3));
        let r8 = rot(theta8, v2);
        let rhs2 = scale(
            -1.0,
            add(scale(crank_rate, a1), scale(rate2, rot(theta2, u2))),
        );
        let (rate3, rate8) = solve2(r3, scale(-1.0, r8), rhs2).ok_or(open(2))?;
        let r9 = scale(p.l6, e(theta9));
        let r6 = rot(theta6, v4);
        let rhs3 = sub(scale(rate5, rot(theta5, v3)), scale(rate8, rot(theta8, u5)));
        let (rate9, rate6) = solve2(r9, scale(-1.0, r6), rhs3).ok_or(open(3))?;

        let wrap = |x: f64| {
            (x + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
        };
        Ok(LinkageState {
            theta1: crank,
            theta2: wrap(theta2),
            theta3: wrap(theta3),
            theta5: wrap(theta5),
            theta6: wrap(theta6),
            theta8: wrap(theta8),
            theta9: wrap(theta9),
            rate1: crank_rate,
            rate2,
            rate3,
            rate5,
            rate6,
            rate8,
            rate9,
        })
    }

    /// The linkage with every link length and pivot position scaled by `scale` except the crank
    /// L1 (the case-file key `gait.linkage_scale`): a longer chain relative to the crank flaps
    /// with a smaller amplitude. α3 and the assembly branches are kept.
    pub fn scaled(&self, scale: f64) -> Self {
        let s2 = |p: V2| [p[0] * scale, p[1] * scale];
        Self {
            l1: self.l1,
            l2a: self.l2a * scale,
            l2b: self.l2b * scale,
            l2c: self.l2c * scale,
            l3a: self.l3a * scale,
            l3b: self.l3b * scale,
            l3c: self.l3c * scale,
            l4: self.l4 * scale,
            l5a: self.l5a * scale,
            l5b: self.l5b * scale,
            l5c: self.l5c * scale,
            l5d: self.l5d * scale,
            l6: self.l6 * scale,
            l7b: self.l7b * scale,
            l7c: self.l7c * scale,
            p1: s2(self.p1),
            p5: s2(self.p5),
            p8: s2(self.p8),
            alpha3: self.alpha3,
            branches: self.branches,
        }
    }

    /// Checks that the linkage closes over a whole crank revolution (`samples` angles).
    pub fn check_closes(&self, samples: usize) -> Result<(), NumericalError> {
        for k in 0..samples.max(1) {
            let crank = 2.0 * std::f64::consts::PI * k as f64 / samples.max(1) as f64;
            self.solve(crank, 1.0)?;
        }
        Ok(())
    }
}
