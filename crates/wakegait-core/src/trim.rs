//! Trim: the periodic equilibrium of level flight (DESIGN.md §8).
//!
//! **Cycle-mean accelerations.** With the body held at speed U along +x and pitch θ
//! (the constrained mode) and the primer ω applied to the gait, the run settles into a periodic
//! motion; over its last cycle the robot's linear momentum and its angular momentum about the
//! centre of mass are periodic, so their rates average to zero and the cycle-mean balance is
//! that of the external loads alone:
//!
//! ```text
//!   a_x = F̄_x / M,   a_z = F̄_z / M − g,   q̇ = τ̄_y / J̄_yy,
//!   τ = M_aero,o − (R r_c(t)) × F_aero   (moment about the system COM, gravity exerts none),
//! ```
//!
//! with J̄ the cycle-mean composite inertia ([`crate::dynamics`]). The free motion's own wobble
//! is neglected in this average (the classical averaging assumption of flapping-flight trim,
//! e.g. Taha, Hajj & Nayfeh 2012, Nonlinear Dyn. 70:907); the residual is therefore the
//! averaged model's, and a free flight started at trim drifts slowly by the wobble's effect.
//! q̇ is the rate of the body-y rate (positive nose down, see [`crate::dynamics`]).
//!
//! **Unknowns.** Body pitch θ, primer frequency f and, for three-axes morphing, the primer's
//! sweep offset Δψ (the pitch-moment control); the amplitude scale κ stays at the case's value.
//! Without a sweep (other presets) only (θ, f) are solved and q̇ is reported as it falls.
//!
//! **Solver.** Damped Newton with a forward-difference Jacobian (steps 1e-4 rad, 1e-3 f, 1e-4
//! rad), iterates projected on the bounds, backtracking on |r|²; converged when every residual
//! component is below [`TrimParams::tolerance`]. Otherwise the result says why (the cycle-mean
//! lift reached against the weight, at the best point found).

use crate::ParamError;
use crate::dynamics::{MassProperties, Primer, composite, cycle_mean_composite};
use crate::geometry::Wing;
use crate::kinematics::{Kinematics, Morphing};
use crate::simulation::{CaseParams, SimError, simulate};
use crate::wake::WakeMode;

/// Bounds and tolerances of the trim search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimParams {
    /// Body pitch bounds \[rad\].
    pub pitch_bounds: (f64, f64),
    /// Lower primer bounds, per component.
    pub primer_lower: Primer,
    /// Upper primer bounds, per component.
    pub primer_upper: Primer,
    /// Residual tolerance per component (m/s², m/s², 1/s²).
    pub tolerance: f64,
    /// Newton iterations.
    pub max_iterations: usize,
    /// Steps per cycle of the evaluation runs.
    pub steps_per_cycle: usize,
    /// Cycles of each evaluation run (the mean is over the last).
    pub cycles: usize,
}

/// The trim's answer.
#[derive(Debug, Clone, PartialEq)]
pub struct TrimResult {
    /// True if every residual component is below [`TrimParams::tolerance`].
    pub trimmed: bool,
    /// Primer at the returned point (the trim primer ω* when `trimmed`).
    pub primer: Primer,
    /// Body pitch \[rad\].
    pub body_pitch: f64,
    /// [a_x m/s², a_z m/s², q̇ 1/s²] at `primer`, `body_pitch`.
    pub residual: [f64; 3],
    /// Cycle-mean lift F̄_z at the returned point \[N\].
    pub mean_lift: f64,
    /// Cycle-mean thrust F̄_x at the returned point \[N\].
    pub mean_thrust: f64,
    /// Weight M g \[N\].
    pub weight: f64,
    /// Largest cycle-mean lift met during the search \[N\].
    pub max_lift: f64,
    /// Primer at which `max_lift` was met.
    pub max_lift_primer: Primer,
    /// Evaluations (constrained runs) made.
    pub evaluations: usize,
    /// Why there is no trim (empty when trimmed).
    pub reason: String,
    /// Jacobian ∂(a_x, a_z, q̇)/∂(θ, f, κ, Δψ) at the returned point (columns in that order).
    pub jacobian: [[f64; 4]; 3],
}

/// The cycle-mean balance at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleMean {
    /// \[a_x, a_z, q̇\] (m/s², m/s², 1/s²).
    pub acceleration: [f64; 3],
    /// Cycle-mean aerodynamic force along inertial +z, F̄_z \[N\].
    pub lift: f64,
    /// Cycle-mean aerodynamic force along inertial +x, F̄_x \[N\].
    pub thrust: f64,
}

/// Evaluates cycle-mean accelerations (module docs) at primer `primer`, body pitch `pitch`
/// \[rad\].
/// `grid` = (steps per cycle, cycles) of the constrained run; the case's speed is used.
pub fn cycle_mean(
    case: &CaseParams,
    mass: &MassProperties,
    gravity: f64,
    primer: &Primer,
    pitch: f64,
    grid: (usize, usize),
) -> Result<CycleMean, SimError> {
    let (steps_per_cycle, cycles) = grid;
    let mut c = case.clone();
    c.gait = primer.apply(&case.gait)?;
    c.body.pitch = pitch;
    c.body.heave_amplitude = 0.0;
    c.wake.mode = WakeMode::Off;
    c.snapshot_steps.clear();
    c.aero.min_airspeed = case.aero.min_airspeed;
    c.solver.time_step = 1.0 / (c.gait.frequency * steps_per_cycle as f64);
    c.solver.steps = steps_per_cycle * cycles;
    // The trim model predicts the free-flight plant, whose loads (dynamics::body::LoadModel::record) do not yet
    // include the non-circulatory pitching couple (crate::aero): leave it out here too.
    c.aero.pitching_couple = false;
    let r = simulate(&c, &mut |_| {})?;
    let last = r.last_cycle(steps_per_cycle);
    let rb = c.body.state(0.0, 0.0, 0.0).attitude;
    let (mut f, mut tau) = (
        crate::kinematics::V3::zeros(),
        crate::kinematics::V3::zeros(),
    );
    for rec in last {
        let comp = composite(mass, &rec.left, &rec.right, &c.wing);
        f += rec.force;
        tau += rec.moment - (rb * comp.com).cross(&rec.force);
    }
    let k = last.len().max(1) as f64;
    let (f, tau) = (f / k, tau / k);
    let kin = Kinematics {
        wing: Wing::new(c.wing)?,
        elements: r.elements.clone(),
        gait: c.gait.clone(),
        body: c.body,
    };
    let jm = cycle_mean_composite(mass, &kin, 64)?;
    let m = mass.total_mass();
    // Pitch acceleration about the body y axis: τ̄ in body axes over J̄_yy.
    let tau_b = rb.transpose() * tau;
    Ok(CycleMean {
        acceleration: [f.x / m, f.z / m - gravity, tau_b.y / jm.inertia[(1, 1)]],
        lift: f.z,
        thrust: f.x,
    })
}

fn has_sweep(case: &CaseParams) -> bool {
    matches!(case.gait.left, Morphing::ThreeAxes(_))
}

/// Finds the trim at the case's speed (module docs). `start` is the initial primer, `pitch0`
/// the initial body pitch \[rad\].
pub fn trim(
    case: &CaseParams,
    mass: &MassProperties,
    gravity: f64,
    start: &Primer,
    pitch0: f64,
    params: &TrimParams,
) -> Result<TrimResult, SimError> {
    ParamError::check_range("trim.tolerance", params.tolerance, 1e-12, 1.0)?;
    let grid = (params.steps_per_cycle, params.cycles);
    let sweep = has_sweep(case);
    let lo = [
        params.pitch_bounds.0,
        params.primer_lower.frequency,
        params.primer_lower.sweep_offset,
    ];
    let hi = [
        params.pitch_bounds.1,
        params.primer_upper.frequency,
        params.primer_upper.sweep_offset,
    ];
    let unknowns = if sweep { 3 } else { 2 };
    let to_point = |z: &[f64; 3]| {
        (
            Primer {
                frequency: z[1],
                amplitude_scale: start.amplitude_scale,
                sweep_offset: if sweep { z[2] } else { 0.0 },
            },
            z[0],
        )
    };
    let mut evaluations = 0usize;
    let mut max_lift = f64::NEG_INFINITY;
    let mut max_lift_primer = *start;
    let mut eval = |z: &[f64; 3]| -> Result<CycleMean, SimError> {
        let (p, th) = to_point(z);
        evaluations += 1;
        let cm = cycle_mean(case, mass, gravity, &p, th, grid)?;
        if cm.lift > max_lift {
            max_lift = cm.lift;
            max_lift_primer = p;
        }
        Ok(cm)
    };
    let clamp = |z: &mut [f64; 3]| {
        for i in 0..3 {
            z[i] = z[i].clamp(lo[i], hi[i]);
        }
    };
    let norm2 = |r: &[f64; 3], k: usize| r[..k].iter().map(|v| v * v).sum::<f64>();
    let mut z = [pitch0, start.frequency, start.sweep_offset];
    clamp(&mut z);
    let mut cm = eval(&z)?;
    let steps = [1e-4, 1e-3 * z[1].max(0.1), 1e-4];
    let mut jac = [[0.0; 3]; 3];
    for _ in 0..params.max_iterations {
        let r = cm.acceleration;
        if r[..unknowns].iter().all(|v| v.abs() < params.tolerance) {
            break;
        }
        // Forward-difference Jacobian (stepping inwards at an upper bound).
        for j in 0..unknowns {
            let mut zp = z;
            let h = if z[j] + steps[j] > hi[j] {
                -steps[j]
            } else {
                steps[j]
            };
            zp[j] += h;
            let cp = eval(&zp)?;
            for i in 0..3 {
                jac[i][j] = (cp.acceleration[i] - r[i]) / h;
            }
        }
        let Some(dz) = solve(&jac, &r, unknowns) else {
            break;
        };
        // Backtracking on |r|² along the projected Newton direction.
        let mut lambda = 1.0;
        let mut improved = false;
        for _ in 0..8 {
            let mut zn = z;
            for j in 0..unknowns {
                zn[j] -= lambda * dz[j];
            }
            clamp(&mut zn);
            let cn = eval(&zn)?;
            if norm2(&cn.acceleration, unknowns) < norm2(&r, unknowns) {
                z = zn;
                cm = cn;
                improved = true;
                break;
            }
            lambda *= 0.5;
        }
        if !improved {
            break;
        }
    }
    let r = cm.acceleration;
    let trimmed = r[..unknowns].iter().all(|v| v.abs() < params.tolerance)
        && (sweep || r[2].abs() < params.tolerance);
    // Full Jacobian at the answer (θ, f, κ, Δψ) for the governor's sensitivities.
    let (p_end, th_end) = to_point(&z);
    let mut jacobian = [[0.0; 4]; 3];
    let base = [
        th_end,
        p_end.frequency,
        p_end.amplitude_scale,
        p_end.sweep_offset,
    ];
    let hs = [1e-4, 1e-3 * p_end.frequency, 1e-3, 1e-4];
    for j in 0..4 {
        if j == 3 && !sweep {
            continue;
        }
        let mut b = base;
        b[j] += hs[j];
        let p = Primer {
            frequency: b[1],
            amplitude_scale: b[2],
            sweep_offset: b[3],
        };
        let cp = cycle_mean(case, mass, gravity, &p, b[0], grid)?;
        evaluations += 1;
        for i in 0..3 {
            jacobian[i][j] = (cp.acceleration[i] - r[i]) / hs[j];
        }
    }
    let weight = mass.total_mass() * gravity;
    if !trimmed {
        // The lift at the highest admissible frequency and amplitude, at the pitch reached.
        let p = Primer {
            frequency: params.primer_upper.frequency,
            amplitude_scale: if matches!(case.gait.left, Morphing::KineticSculpture(_)) {
                1.0
            } else {
                params.primer_upper.amplitude_scale
            },
            sweep_offset: p_end.sweep_offset,
        };
        let cm = cycle_mean(case, mass, gravity, &p, th_end, grid)?;
        evaluations += 1;
        if cm.lift > max_lift {
            max_lift = cm.lift;
            max_lift_primer = p;
        }
    }
    let reason = if trimmed {
        String::new()
    } else if max_lift < weight {
        format!(
            "cycle-mean lift at most {max_lift:.3} N (frequency {:.2} Hz, amplitude scale {:.2}) against a weight of {weight:.3} N at the admissible primers tried (up to the upper bounds)",
            max_lift_primer.frequency, max_lift_primer.amplitude_scale
        )
    } else if !sweep && r[2].abs() >= params.tolerance {
        format!(
            "the pitch acceleration {:.3} 1/s² cannot be balanced: the primer has no pitch-moment control without the three-axes sweep",
            r[2]
        )
    } else {
        format!(
            "no admissible primer and pitch balance the cycle-mean loads (residual a_x = {:.3e} m/s², a_z = {:.3e} m/s², q̇ = {:.3e} 1/s² at the best point)",
            r[0], r[1], r[2]
        )
    };
    Ok(TrimResult {
        trimmed,
        primer: p_end,
        body_pitch: th_end,
        residual: r,
        mean_lift: cm.lift,
        mean_thrust: cm.thrust,
        weight,
        max_lift,
        max_lift_primer,
        evaluations,
        reason,
        jacobian,
    })
}

/// Solves the leading k×k block of `a` x = `b` (Gaussian elimination with partial pivoting).
fn solve(a: &[[f64; 3]; 3], b: &[f64; 3], k: usize) -> Option<[f64; 3]> {
    let mut m = [[0.0; 4]; 3];
    for i in 0..k {
        for j in 0..k {
            m[i][j] = a[i][j];
        }
        m[i][3] = b[i];
    }
    for c in 0..k {
        let p = (c..k).max_by(|&x, &y| m[x][c].abs().total_cmp(&m[y][c].abs()))?;
        if m[p][c].abs() < 1e-300 || !m[p][c].is_finite() {
            return None;
        }
        m.swap(c, p);
        for r in 0..k {
            if r != c {
                let f = m[r][c] / m[c][c];
                for j in c..4 {
                    m[r][j] -= f * m[c][j];
                }
            }
        }
    }
    let mut x = [0.0; 3];
    for i in 0..k {
        x[i] = m[i][3] / m[i][i];
    }
    Some(x)
}
