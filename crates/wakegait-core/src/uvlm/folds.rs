//! Folded rings: a check of the UVLM's lattice at every output step (uvlm.rs module docs,
//! "Folded rings"; docs/uvlm.md, "Trailing legs and the time step").
//!
//! A ring's collocation point x_c must lie inside its own ring: the no-penetration condition
//! at x_c is then dominated by the ring's own legs, and the influence matrix is diagonally
//! strong. Where the ring's rear leg is carried past x_c (the tip rings of a morphing wing whose
//! trailing edge moves along the span faster than its strip is wide, before
//! [`super::TrailingLeg::StepFraction`] limited that motion), x_c crosses one of the ring's own
//! legs and the matrix passes through singular (σ_min 8.4 → 0.067 → 8.4 within 0.001 s on the
//! three-axes preset). Sampling σ_min at 50 phases missed every such instant; this check sees
//! the geometry that causes it at every step.
//!
//! **Test.** Ring (p, i) has the vertices V_{p,i+1} → V_{p,i} → V_{p+1,i} → V_{p+1,i+1} (the
//! traversal of [`super::Lattice`]), n the panel's normal. With the ring's orientation
//! σ = sign(A·n), A = ½ Σ_k V_k × V_{k+1} its area vector, and for each leg a → b the signed
//! distance d = σ ((b − a) × (x_c − a))·n / |b − a| of x_c from the leg's line in the plane
//! normal to n, x_c is inside iff every d ≥ 0. A ring is **folded** where some d < −10⁻⁹ of
//! the span; its depth is −min d \[m\]. Inactive gap panels (module docs, "Morphing wings")
//! have no collocation point and are skipped. The check is of the kinematics alone (the
//! lattice does not depend on the solution), so `check`, `run` and `design` report it
//! before or beside a run, like [`super::wing_crossing`].

use super::{SimError, case_columns, lattice_at, phase_span};
use crate::aero::AeroModel;
use crate::geometry::Section;
use crate::simulation::CaseParams;

/// The deepest folded ring of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldedRing {
    /// How far the collocation point lies outside its ring \[m\].
    pub depth: f64,
    /// Time \[s\].
    pub time: f64,
    /// Chordwise panel p (0 at the leading edge).
    pub panel: usize,
    /// Spanwise strip i of the lattice (its columns, wrist gaps included).
    pub strip: usize,
    /// The wing section of the strip's first column (side, segment, span position from the
    /// segment's root; a body section between the two wing roots).
    pub section: Section,
    /// Width of that strip at the trailing ring's rear leg \[m\].
    pub strip_width: f64,
}

/// Where the UVLM's rings fold over their collocation points during a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingFolds {
    /// Output steps (of 0..=`solver.steps`) with at least one folded ring.
    pub steps: usize,
    /// Gait phase of the first and last folded step within a cycle \[rad\], in [0, 2π)
    /// (as [`super::WingCrossing::first_phase`]).
    pub first_phase: f64,
    /// See `first_phase` \[rad\].
    pub last_phase: f64,
    /// The deepest fold.
    pub deepest: FoldedRing,
}

/// The rings of `case`'s UVLM lattice that fold over their own collocation points at some
/// output step (module docs); `None` if none does, or if the case runs the lifting line.
pub fn folded_rings(case: &CaseParams) -> Result<Option<RingFolds>, SimError> {
    let AeroModel::Uvlm(params) = case.aero.model else {
        return Ok(None);
    };
    let (cols, active) = case_columns(case)?;
    let dt = case.solver.time_step;
    let tol = 1e-9 * case.wing.span;
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut deepest: Option<FoldedRing> = None;
    let mut phases = Vec::new();
    for step in 0..=case.solver.steps {
        let t = step as f64 * dt;
        let lat = lattice_at(&cols.kin, &params, t, dt, 1e-4 * dt)?;
        let cols_n = lat.n + 1;
        let mut folded = false;
        for &c in &active {
            let (p, i) = (c / lat.n, c % lat.n);
            let v = |r: usize, j: usize| lat.vertex[r * cols_n + j];
            let ring = [v(p, i + 1), v(p, i), v(p + 1, i), v(p + 1, i + 1)];
            let n = lat.normal[c];
            let x = lat.colloc[c];
            let area = (0..4).fold(crate::kinematics::V3::zeros(), |s, k| {
                s + ring[k].cross(&ring[(k + 1) % 4])
            });
            let sigma = if area.dot(&n) < 0.0 { -1.0 } else { 1.0 };
            let d = (0..4)
                .filter_map(|k| {
                    let (a, b) = (ring[k], ring[(k + 1) % 4]);
                    let len = (b - a).norm();
                    (len > 0.0).then(|| sigma * (b - a).cross(&(x - a)).dot(&n) / len)
                })
                .fold(f64::INFINITY, f64::min);
            if d < -tol {
                folded = true;
                if deepest.is_none_or(|f| -d > f.depth) {
                    let m = lat.m;
                    deepest = Some(FoldedRing {
                        depth: -d,
                        time: t,
                        panel: p,
                        strip: i,
                        section: cols.kin.elements.edges[i],
                        strip_width: (v(m, i + 1) - v(m, i)).norm(),
                    });
                }
            }
        }
        if folded {
            phases.push(case.gait.phase(t).rem_euclid(two_pi));
        }
    }
    let Some(deepest) = deepest else {
        return Ok(None);
    };
    let (first_phase, last_phase) = phase_span(&mut phases);
    Ok(Some(RingFolds {
        steps: phases.len(),
        first_phase,
        last_phase,
        deepest,
    }))
}
