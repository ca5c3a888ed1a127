//! The UVLM's free wake: its Runge–Kutta step with the far wake extrapolated, and the wake
//! time step (DESIGN.md §5b, §6).
//!
//! **Far wake.** As the lifting line's wake ([`crate::wake_step`], "Far wake"), a Runge–Kutta
//! step of the UVLM's wake splits the velocity by source, u = u_Y + u_S: the rows younger than
//! τ_s (where the grown cores can no longer turn faster than ε/Δt_w,
//! [`crate::wake_step::WakeStepper::far_split`]) and the wing's lattice at the stage time are
//! summed at every stage; the old rows once per step at t0, extrapolated linearly along each
//! point's path, u_S(t0 + cΔt_w) ≈ u_S(t0) + c (u_S(t0) − u_S(t0 − Δt_w))
//! ([`FarWakeState`]). The same criterion, state and error as the lifting line's; only the
//! wing's part differs (the UVLM's rings at the stage time with G(t_s), instead of the
//! quarter-chord line).
//!
//! **Wake time step** (`wake.shed_interval` = k). The Kutta condition sheds the trailing
//! ring's circulation every aero step, and the wake moves every step. With k > 1 the rows shed
//! between two multiples of k are merged into their neighbours once k newer rows exist (so
//! the k rings behind the trailing edge always span one aero step each): row r (between rows
//! r − 1 and r + 1) is removed and the two rings it separated become one, with the
//! circulation weighted by their streamwise lengths at shedding,
//!
//! ```text
//! G' = (G_r ℓ_r + G_(r+1) ℓ_(r+1)) / (ℓ_r + ℓ_(r+1))     (ℓ the mean of a ring's two streamwise edges)
//! ```
//!
//! which keeps the two rings' impulse Σ G A as shed (equal to the mean for equal rows) and
//! Kelvin's theorem exactly (edges stay differences of ring circulations): the shed vortex
//! G_(r+1) − G_r of row r moves to rows r ± 1 in the proportions ℓ_(r+1) : ℓ_r, an O(Δt_w)
//! displacement like the lifting line's wake rows at Δt_w = kΔt. So the wake keeps a row every
//! k steps (the rows the lifting line sheds), plus the k newest rings, one step long, the
//! newest carrying the Kutta condition. k = 1 is the classical lattice (PteraSoftware's).
//!
//! **Why k rows deep.** Merging the second-newest row as soon as the newest exists (rounds
//! 6–7) made the ring next to the trailing edge alternate between one and two aero steps long;
//! the wing felt it as a load ripple of period 2Δt: on the one-axis preset (UVLM 40 × 4, T/100,
//! k = 2) the force's median step-to-step second difference was 4.4 mN (peak |F| 68 mN), 9×
//! that at k = 1 (0.49 mN), with the prescribed wake as with the free one, so the thinning,
//! not the wake's motion, made it. Merging k rows deep takes it to 0.66 mN (prescribed wake
//! 0.59 mN; 2 and 4 rows deep at k = 4: 0.76 and 0.70 mN, 3.2 mN at one row deep), and the
//! peak |F| to 62.5 mN (62.3 at k = 1) (`tests/validation_uvlm.rs`,
//! `thinned_wake_does_not_ripple_the_loads`).
//!
//! The wake also **moves** on the wake step (the Runge–Kutta integrators and AB2; forward
//! Euler, PteraSoftware's, moves every aero step): at an aero step s that is a multiple of k
//! every row older than k steps is one shed at a multiple of k (the others are merged), so the
//! wake is the lifting line's at t_s but for its k newest rings; it moves in one step from t_s to t_(s+k), the wing's lattice at the
//! stage times t_s + cΔt_w with its circulation held at G(t_s). The solves at t_(s+1) …
//! t_(s+k−1) see the old rows already at t_(s+k) (an O(Δt_w) displacement, u_ind (k − 1)Δt,
//! like the lifting line's rows that wait for the next wake step) and the rows shed since at
//! the trailing edge where they were shed. Extrapolating G linearly over the step instead was
//! tried and did not reduce the error (rounds 6–7, when the thinning dominated it: the mean
//! force's difference to k = 1 was 4.9·10⁻⁴ N at k = 2 moving on Δt_w, 4.7·10⁻⁴ N moving
//! every step). With the rows merged k deep it is 9.9·10⁻⁵ N at k = 2 and 9.3·10⁻⁵ N at k = 4,
//! 0.3 % of the mean force (`tests/validation_uvlm.rs`, `free_wake_step_keeps_the_mean_force`).
//! Cost: the wake's sums (two thirds of a paper-case run) fall by k.

use super::{Lattice, push_bound};
use crate::NumericalError;
use crate::biot_savart::Segments;
use crate::kinematics::V3;
use crate::simulation::CaseParams;
use crate::wake::Wake;
use crate::wake_step::{FarSplit, FarWakeState};

/// The wing's part of the lattice at a stage: (stage fraction c, lattice at t0 + cΔt or None
/// for the lattice at t0).
pub(super) type StageLattice<'a> = dyn FnMut(f64) -> Result<Option<Lattice>, NumericalError> + 'a;

/// One Runge–Kutta step (length Δt_w = kΔt, from aero step `step`) of the free rows
/// `first_free_row..` with the old rows `0..split.r_old` extrapolated (module docs).
/// `lat`/`edge_g`: the wing's lattice at t0 and its edge circulations (held over the step);
/// `stage_lattice(c)` the lattice at t0 + cΔt_w;
/// `check` the blow-up check of a velocity.
#[allow(clippy::too_many_arguments)]
pub(super) fn step_split(
    wake: &mut Wake,
    case: &CaseParams,
    split: FarSplit,
    (step, k, first_free_row, mirror): (usize, usize, usize, bool),
    (lat, edge_g): (&Lattice, &[f64]),
    stage_lattice: &mut StageLattice,
    check: &dyn Fn(&[V3]) -> Result<(), NumericalError>,
    far: &mut FarWakeState,
) -> Result<(), NumericalError> {
    let dt = case.solver.time_step;
    let dt_w = k as f64 * dt;
    let FarSplit {
        growth,
        r0,
        r_old,
        r_next,
    } = split;
    let t0 = step as f64 * dt;
    let sum = |w: &Wake, segs: &Segments| -> Vec<V3> {
        if segs.is_empty() {
            vec![V3::zeros(); w.points.len() - first_free_row.min(w.rows()) * w.columns]
        } else {
            w.induced_velocity(segs, &case.wake, first_free_row, mirror)
        }
    };
    let mut part = Segments::default();
    wake.segments_at_time_in(None, &growth, r0, t0, dt, 0..r_old, &mut part);
    let u_old = sum(wake, &part);
    wake.segments_at_time_in(None, &growth, r0, t0, dt, r_old..r_next, &mut part);
    let u_turning = sum(wake, &part);
    let mut young = Segments::default();
    wake.segments_at_time_in(None, &growth, r0, t0, dt, r_old..usize::MAX, &mut young);
    push_bound(lat, edge_g, Some(r0), &mut young);
    let mut k1 = sum(wake, &young);
    for (a, b) in k1.iter_mut().zip(&u_old) {
        *a += b;
    }
    check(&k1)?;
    let slope = far.slope(wake, first_free_row, r_old, &u_old);
    far.store(wake, first_free_row, r_next, &u_old, &u_turning);
    wake.step_runge_kutta(
        case.wake.integrator,
        dt_w,
        first_free_row,
        Some(k1),
        |w, c| {
            let t = t0 + c * dt_w;
            w.segments_at_time_in(None, &growth, r0, t, dt, r_old..usize::MAX, &mut young);
            let stage = stage_lattice(c)?;
            push_bound(stage.as_ref().unwrap_or(lat), edge_g, Some(r0), &mut young);
            let mut u = sum(w, &young);
            for ((a, b), d) in u.iter_mut().zip(&u_old).zip(&slope) {
                *a += b + d * c;
            }
            check(&u)?;
            Ok(u)
        },
    )
}

/// After a shed: with a wake time step of `k` aero steps, merges the row with k newer rows if
/// it was not shed at a multiple of k (module docs, "Why k rows deep"). Clears `far` if that
/// row was one of its sources.
pub(super) fn thin_rows(wake: &mut Wake, k: usize, far: &mut FarWakeState) {
    let rows = wake.rows();
    if k <= 1 || rows < k + 2 {
        return;
    }
    let r = rows - 1 - k;
    if wake.shed_step[r].is_multiple_of(k) || r < wake.nodes.len() {
        return;
    }
    if far.has_source(wake.shed_step[r]) {
        far.clear();
    }
    merge_row(wake, r);
}

/// Removes row `r` (1 ≤ r < rows − 1, not rolled up) and merges the two rings it separated
/// (module docs).
pub(super) fn merge_row(wake: &mut Wake, r: usize) {
    let (c, n) = (wake.columns, wake.columns - 1);
    debug_assert!(r >= 1 && r + 1 < wake.rows() && r >= wake.nodes.len());
    // Mean streamwise length at shedding of ring i of strip k (between rows k − 1 and k).
    let length = |w: &Wake, k: usize, i: usize| {
        0.5 * (w.stream_length0[k * c + i] + w.stream_length0[k * c + i + 1])
    };
    for i in 0..n {
        let (la, lb) = (length(wake, r, i), length(wake, r + 1, i));
        let (ga, gb) = (wake.row_gamma[r * n + i], wake.row_gamma[(r + 1) * n + i]);
        wake.row_gamma[(r + 1) * n + i] = if la + lb > 0.0 {
            (ga * la + gb * lb) / (la + lb)
        } else {
            0.5 * (ga + gb)
        };
    }
    for j in 0..c {
        wake.stream_length0[(r + 1) * c + j] += wake.stream_length0[r * c + j];
    }
    wake.points.drain(r * c..(r + 1) * c);
    wake.previous_velocity.drain(r * c..(r + 1) * c);
    wake.stream_length0.drain(r * c..(r + 1) * c);
    wake.span_length0.drain(r * n..(r + 1) * n);
    wake.row_gamma.drain(r * n..(r + 1) * n);
    wake.shed_step.remove(r);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wake::RingCirculation;

    /// A straight wake of `rows` rows (x = −row spacing), 3 columns, ring circulations g(row).
    fn wake(spacing: &[f64], g: &[f64]) -> Wake {
        let mut w = Wake::new(3);
        w.ring_circulation = RingCirculation::AtShedding;
        let mut x = 0.0;
        for (s, (&dx, &gr)) in spacing.iter().zip(g).enumerate() {
            x -= dx;
            let row: Vec<V3> = (0..3).map(|j| V3::new(x, j as f64, 0.0)).collect();
            w.shed(s, &row, &[gr, -gr]);
        }
        w
    }

    /// Σ_strips G ℓ of ring 0 (unit width): the rings' impulse per unit width.
    fn impulse(w: &Wake) -> f64 {
        (1..w.rows())
            .map(|k| {
                let l = 0.5 * (w.stream_length0[k * 3] + w.stream_length0[k * 3 + 1]);
                w.row_circulation(k)[0] * l
            })
            .sum()
    }

    #[test]
    fn merged_rings_keep_impulse() {
        let mut far = FarWakeState::default();
        // Rings of lengths 1 and 3 with G = 2 and 4: the merged ring carries (2 + 12)/4.
        let mut w = wake(&[0.0, 1.0, 3.0, 1.0], &[0.0, 2.0, 4.0, 5.0]);
        let before = impulse(&w);
        merge_row(&mut w, 1);
        assert_eq!(w.shed_step, vec![0, 2, 3]);
        assert_eq!(w.row_circulation(1), &[3.5, -3.5]);
        assert_eq!(w.stream_length0[3..6], [4.0, 4.0, 4.0]);
        assert_eq!(w.points.len(), 9);
        assert!((impulse(&w) - before).abs() < 1e-12);
        // The lattice's edge on the merged row carries the two rings' difference.
        let mut s = Segments::default();
        w.segments(None, &mut s);
        assert!(s.gamma.iter().any(|&g| (g - (5.0 - 3.5)).abs() < 1e-12));
        // thin_rows merges the row with k newer rows unless shed at a multiple of k.
        let mut w = wake(
            &[0.0, 1.0, 3.0, 1.0, 1.0, 1.0],
            &[0.0, 2.0, 4.0, 5.0, 5.0, 5.0],
        );
        thin_rows(&mut w, 3, &mut far);
        assert_eq!(w.shed_step, vec![0, 1, 3, 4, 5]);
        let mut w = wake(&[0.0, 1.0, 1.0, 1.0], &[0.0, 1.0, 1.0, 1.0]);
        thin_rows(&mut w, 2, &mut far);
        assert_eq!(w.shed_step, vec![0, 2, 3]);
        let mut w = wake(&[0.0, 1.0, 1.0, 1.0, 1.0], &[0.0, 1.0, 1.0, 1.0, 1.0]);
        thin_rows(&mut w, 2, &mut far);
        assert_eq!(w.shed_step, vec![0, 1, 2, 3, 4]);
    }
}
