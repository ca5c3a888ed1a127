//! Reference governor for the primer (DESIGN.md §8).
//!
//! Once per gait cycle the governor picks the primer ω for the next cycle: the admissible ω
//! closest to the trim primer ω* whose predicted flight keeps the constraints (body pitch band,
//! sink-rate band, primer bounds) over a horizon of `horizon_cycles` cycles with ω held. This is
//! the command-governor form of the reference governor (Gilbert & Kolmanovsky 2002, Automatica
//! 38:2063; survey: Garone, Di Cairano & Kolmanovsky 2017, Automatica 75:306): the reference is
//! changed as little as possible, only when the prediction says the constraints would be left.
//!
//! **Prediction model** (the cycle-averaged zero dynamics, g_z of §8): around the trim
//! (speed U, pitch θ*, ω*), with s = (Δu, Δw, Δθ, q_n) (forward and vertical velocity
//! deviations, pitch deviation, nose-up pitch rate q_n = −ω_B,y),
//!
//! ```text
//!   d(Δu)/dt = a_x,  d(Δw)/dt = a_z,  d(q_n)/dt = −q̇,  d(Δθ)/dt = q_n,
//!   (a_x, a_z, q̇) = J_θ (Δθ − Δw/U) + J_U Δu + J_ω Δω − d_p q_n,
//! ```
//!
//! J the cycle-mean sensitivities from the trim ([`crate::trim::TrimResult::jacobian`]; the
//! vertical velocity changes the angle of attack by −Δw/U) and d_p a pitch-rate damping
//! estimate (quasi-steady: the wing's normal velocity from q_n at the chordwise lever arm of
//! the lift, `d_p = J_θ,q̇ · x_ac / U`, x_ac the distance from the COM to the quarter chord).
//! The prediction is linear in Δω, so the constraints are half-spaces in ω; the governor
//! projects ω* on their intersection with the primer box (Dykstra's alternating projections,
//! Boyle & Dykstra 1986, which converge to the Euclidean projection) and, if that intersection
//! is empty, takes the ω of least worst-case violation from a grid over the box.
//! Primer components are scaled by their bound widths so that "closest" is dimensionless.

use crate::dynamics::{CycleStart, MassProperties, PRIMER_LEN, Primer, euler_angles};
use crate::simulation::{CaseParams, SimError};
use crate::trim::{TrimResult, cycle_mean};

/// Constraints and horizon of the governor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GovernorParams {
    /// Body pitch band (nose up positive) \[rad\].
    pub pitch_band: (f64, f64),
    /// Sink-rate band (sink = −ż, positive down) [m/s].
    pub sink_band: (f64, f64),
    /// Lower primer bounds, per component.
    pub lower: Primer,
    /// Upper primer bounds, per component.
    pub upper: Primer,
    /// Prediction horizon \[cycles\] (≥ 1).
    pub horizon_cycles: usize,
    /// Fraction of each band's half-width kept as a margin in the prediction (0 ≤ · < 1):
    /// constraint tightening for the averaged model's error (as in robust reference
    /// governors, Garone et al. 2017 §5).
    pub tightening: f64,
}

/// The linearized cycle-averaged model around a trim point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimModel {
    /// Trim flight speed U \[m/s\].
    pub speed: f64,
    /// Trim body pitch θ* \[rad\].
    pub pitch: f64,
    /// Trim primer ω*.
    pub primer: Primer,
    /// ∂(a_x, a_z, q̇)/∂(θ, f, κ, Δψ).
    pub jacobian: [[f64; 4]; 3],
    /// ∂(a_x, a_z, q̇)/∂U [1/s, 1/s, 1/(m·s)].
    pub speed_derivative: [f64; 3],
    /// Pitch-rate damping d_p [1/s] (module docs).
    pub pitch_damping: f64,
}

impl TrimModel {
    /// The model at `trim` for `case` (its speed): the trim's Jacobian, one more constrained
    /// evaluation for ∂/∂U (step 1 % of U), and the pitch damping with the lever arm from the
    /// system COM (cycle mean over the wing's chordwise position) to the 3/4-chord line, where
    /// the lifting line samples the normal velocity (x = −¾ c̄ in the body frame).
    pub fn from_trim(
        case: &CaseParams,
        mass: &MassProperties,
        gravity: f64,
        trim: &TrimResult,
        grid: (usize, usize),
    ) -> Result<Self, SimError> {
        let u = case.body.speed;
        let du = 0.01 * u;
        let mut c = case.clone();
        c.body.speed = u + du;
        let cm = cycle_mean(&c, mass, gravity, &trim.primer, trim.body_pitch, grid)?;
        let speed_derivative: [f64; 3] =
            std::array::from_fn(|i| (cm.acceleration[i] - trim.residual[i]) / du);
        let x_com = mass.body_com.x * mass.body_mass / mass.total_mass();
        let lever = (x_com + 0.75 * case.wing.mean_chord).abs();
        Ok(Self {
            speed: u,
            pitch: trim.body_pitch,
            primer: trim.primer,
            jacobian: trim.jacobian,
            speed_derivative,
            pitch_damping: (trim.jacobian[2][0] * lever / u).max(0.0),
        })
    }
}

/// The governor: parameters, model and its decisions.
#[derive(Debug, Clone, PartialEq)]
pub struct Governor {
    /// Constraints and horizon.
    pub params: GovernorParams,
    /// The linearized model of the predictions.
    pub model: TrimModel,
    /// One entry per decision: (cycle, primer chosen, predicted constraints satisfiable).
    pub log: Vec<(usize, Primer, bool)>,
}

/// Predicted (pitch, sink) samples over the horizon for state `s0` and primer deviation `dw`.
fn predict(
    model: &TrimModel,
    s0: [f64; 4],
    dw: [f64; PRIMER_LEN],
    period: f64,
    cycles: usize,
) -> Vec<(f64, f64)> {
    let j = &model.jacobian;
    let per_cycle = 20;
    let h = period / per_cycle as f64;
    let mut s = s0;
    let mut out = Vec::with_capacity(per_cycle * cycles);
    for _ in 0..per_cycle * cycles {
        let [du, dwz, dth, qn] = s;
        let alpha = dth - dwz / model.speed;
        let mut a = [0.0; 3];
        for (i, ai) in a.iter_mut().enumerate() {
            *ai = j[i][0] * alpha
                + model.speed_derivative[i] * du
                + j[i][1] * dw[0]
                + j[i][2] * dw[1]
                + j[i][3] * dw[2];
        }
        let qn_dot = -a[2] - model.pitch_damping * qn;
        // Semi-implicit Euler (symplectic for the pitch oscillator).
        let qn1 = qn + h * qn_dot;
        s = [du + h * a[0], dwz + h * a[1], dth + h * qn1, qn1];
        out.push((model.pitch + s[2], -s[1]));
    }
    out
}

impl Governor {
    /// A governor with an empty log.
    pub fn new(params: GovernorParams, model: TrimModel) -> Self {
        Self {
            params,
            model,
            log: Vec::new(),
        }
    }

    fn violation(&self, samples: &[(f64, f64)]) -> f64 {
        let p = &self.params;
        samples.iter().fold(0.0_f64, |v, &(th, sink)| {
            v.max(p.pitch_band.0 - th)
                .max(th - p.pitch_band.1)
                .max(p.sink_band.0 - sink)
                .max(sink - p.sink_band.1)
        })
    }

    /// The primer for the cycle starting at `c` (module docs).
    pub fn update(&mut self, c: &CycleStart) -> Primer {
        let m = &self.model;
        let e = euler_angles(&c.body.attitude);
        let s0 = [
            c.body.velocity.x - m.speed,
            c.body.velocity.z,
            e[1] - m.pitch,
            -c.body.angular_velocity.y,
        ];
        let star = m.primer.to_array();
        let lo = self.params.lower.to_array();
        let hi = self.params.upper.to_array();
        let width: Vec<f64> = (0..PRIMER_LEN)
            .map(|i| (hi[i] - lo[i]).max(1e-12))
            .collect();
        let fixed: Vec<bool> = (0..PRIMER_LEN).map(|i| hi[i] - lo[i] <= 1e-12).collect();
        let period = 1.0 / c.primer.frequency.max(1e-6);
        let cycles = self.params.horizon_cycles.max(1);
        // Affine prediction: samples(ω) = base + Σ_i S_i (ω_i − ω*_i), in scaled coordinates.
        let base = predict(m, s0, [0.0; PRIMER_LEN], period, cycles);
        let sens: Vec<Vec<(f64, f64)>> = (0..PRIMER_LEN)
            .map(|i| {
                let mut d = [0.0; PRIMER_LEN];
                d[i] = width[i];
                predict(m, s0, d, period, cycles)
                    .iter()
                    .zip(&base)
                    .map(|(a, b)| (a.0 - b.0, a.1 - b.1))
                    .collect()
            })
            .collect();
        // Half-spaces g·x ≤ b in scaled deviations x_i = (ω_i − ω*_i)/width_i, on the bands
        // tightened by `tightening` of their half-widths (a margin for the model's error).
        let shrink = |b: (f64, f64)| {
            let m = 0.5 * (b.1 - b.0) * self.params.tightening.clamp(0.0, 0.99);
            (b.0 + m, b.1 - m)
        };
        let p = GovernorParams {
            pitch_band: shrink(self.params.pitch_band),
            sink_band: shrink(self.params.sink_band),
            ..self.params
        };
        let mut half: Vec<([f64; PRIMER_LEN], f64)> = Vec::new();
        for k in 0..base.len() {
            let gth: [f64; PRIMER_LEN] =
                std::array::from_fn(|i| if fixed[i] { 0.0 } else { sens[i][k].0 });
            let gs: [f64; PRIMER_LEN] =
                std::array::from_fn(|i| if fixed[i] { 0.0 } else { sens[i][k].1 });
            let neg = |g: [f64; PRIMER_LEN]| g.map(|v| -v);
            half.push((gth, p.pitch_band.1 - base[k].0));
            half.push((neg(gth), base[k].0 - p.pitch_band.0));
            half.push((gs, p.sink_band.1 - base[k].1));
            half.push((neg(gs), base[k].1 - p.sink_band.0));
        }
        let xlo: [f64; PRIMER_LEN] = std::array::from_fn(|i| (lo[i] - star[i]) / width[i]);
        let xhi: [f64; PRIMER_LEN] = std::array::from_fn(|i| (hi[i] - star[i]) / width[i]);
        let feasible = |x: &[f64; PRIMER_LEN]| {
            half.iter().all(|(g, b)| dot(g, x) <= b + 1e-9)
                && (0..PRIMER_LEN).all(|i| x[i] >= xlo[i] - 1e-12 && x[i] <= xhi[i] + 1e-12)
        };
        let x0 = [0.0; PRIMER_LEN];
        let x = if feasible(&x0) {
            Some(x0)
        } else {
            dykstra(&half, &xlo, &xhi, 2000).filter(|x| feasible(x))
        };
        let to_primer = |x: &[f64; PRIMER_LEN]| {
            Primer::from_array(std::array::from_fn(|i| {
                if fixed[i] {
                    star[i].clamp(lo[i], hi[i])
                } else {
                    star[i] + x[i] * width[i]
                }
            }))
        };
        let (chosen, ok) = match x {
            Some(x) => (to_primer(&x), true),
            None => {
                // Least worst-case violation over a grid of the box.
                let n = 9;
                let mut best = (f64::INFINITY, x0);
                for a in 0..n {
                    for b in 0..n {
                        for d in 0..n {
                            let idx = [a, b, d];
                            let x: [f64; PRIMER_LEN] = std::array::from_fn(|i| {
                                if fixed[i] {
                                    0.0
                                } else {
                                    xlo[i] + (xhi[i] - xlo[i]) * idx[i] as f64 / (n - 1) as f64
                                }
                            });
                            let v = half.iter().fold(0.0_f64, |v, (g, b)| v.max(dot(g, &x) - b));
                            let dist = x.iter().map(|v| v * v).sum::<f64>();
                            if v + 1e-9 * dist < best.0 {
                                best = (v + 1e-9 * dist, x);
                            }
                        }
                    }
                }
                (to_primer(&best.1), false)
            }
        };
        let _ = self.violation(&base);
        self.log.push((c.cycle, chosen, ok));
        chosen
    }
}

fn dot(a: &[f64; PRIMER_LEN], b: &[f64; PRIMER_LEN]) -> f64 {
    (0..PRIMER_LEN).map(|i| a[i] * b[i]).sum()
}

/// Dykstra's projection of the origin onto {g·x ≤ b for all half-spaces} ∩ box.
fn dykstra(
    half: &[([f64; PRIMER_LEN], f64)],
    lo: &[f64; PRIMER_LEN],
    hi: &[f64; PRIMER_LEN],
    iterations: usize,
) -> Option<[f64; PRIMER_LEN]> {
    let sets = half.len() + 1;
    let mut x = [0.0; PRIMER_LEN];
    let mut incr = vec![[0.0; PRIMER_LEN]; sets];
    for _ in 0..iterations {
        let prev = x;
        for (k, inc) in incr.iter_mut().enumerate() {
            let y: [f64; PRIMER_LEN] = std::array::from_fn(|i| x[i] + inc[i]);
            let p = if k < half.len() {
                let (g, b) = &half[k];
                let gg = dot(g, g);
                let v = dot(g, &y) - b;
                if v > 0.0 && gg > 0.0 {
                    std::array::from_fn(|i| y[i] - v / gg * g[i])
                } else {
                    y
                }
            } else {
                std::array::from_fn(|i| y[i].clamp(lo[i], hi[i]))
            };
            *inc = std::array::from_fn(|i| y[i] - p[i]);
            x = p;
        }
        if (0..PRIMER_LEN).all(|i| (x[i] - prev[i]).abs() < 1e-12) {
            break;
        }
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}
