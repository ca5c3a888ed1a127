//! Unsteady vortex-lattice method (UVLM): loads that see the wake (DESIGN.md §5b; Katz &
//! Plotkin 2001, *Low-Speed Aerodynamics*, 2nd ed., §13.8–13.12; the formulation of
//! PteraSoftware 5.1, Urban et al.).
//!
//! **Lattice.** The wing's mean surface is cut into `m = chordwise_panels` chordwise × n
//! spanwise panels, the spanwise edges being the blade-element edges of
//! [`crate::geometry::BladeElements`] (cosine or uniform spacing). On a flat segment the
//! point at chord fraction f of edge j is `P(f, j) = LE_j + f (TE_j − LE_j)` (exact: the pose
//! is affine in the chordwise coordinate). Panel (p, i), p = 0..m (leading edge first),
//! i = 0..n, spans the fractions p/m … (p+1)/m. It carries a vortex ring of circulation
//! G_{p,i} whose vertex rows are at the fractions `f_r = (r + ¼)/m`, r = 0..=m: the leading
//! leg at the panel's quarter-panel point, the trailing leg at the next panel's, the last
//! ring's trailing leg ¼ panel behind the trailing edge. The collocation point is at the
//! three-quarter-panel point `f = (p + ¾)/m`, mid-span of the panel; the normal n_{p,i} is
//! the normalized cross product of the panel's diagonals (up for a level wing, the
//! [`crate::kinematics`] n = e_c × e_s) and its area A_{p,i} = |d1 × d2|/2.
//!
//! **Morphing wings** (DESIGN.md §5b). A blade element that straddles a wrist has one end on
//! the proximal segment and one on the distal, whose poses differ once the wing folds with
//! feathering or sweeps its hand wing: one quad through its four corners would be a twisted,
//! even self-crossing "bow tie" (with the three-axes preset the hand wing's root trailing edge
//! lies up to c sin 30° inboard of the wrist), and that panel's near-singular influence made
//! the non-physical loads of the three-axes paper case (−8.6 N of lift). So on a gait that is
//! not rigid the lattice's spanwise columns are the element edges plus the wrist section in
//! each segment's pose: the straddling element becomes two panels, each flat on its own
//! segment, with an inactive gap panel (no ring, no collocation point; G = 0) between the two
//! wrist columns. Each segment is then a lattice of its own, its side legs at the wrist free
//! trailing vortices (they cancel when the two wrist columns coincide, e.g. a one-axis fold
//! about the chord); the wake is shed from every column (the gap sheds G = 0), so it has the
//! columns + 1 points per row, not n + 1. Per blade element the outputs take the
//! width-weighted trailing rings of its panels.
//!
//! **Hand-wing membrane** (DESIGN.md §5b). The kinematics (DESIGN.md §4) turn the hand wing
//! as a rigid plate about the wrist's leading-edge point: sweep ψ rotates its root chord about
//! the wrist, and feathering about each segment's own spar gives the two segments' wrist
//! chords different directions once the wing folds. As a plate the swept hand wing would cross
//! the arm wing (its root trailing edge lies c sin ψ = 75 mm inboard of the wrist at ψ = 30°,
//! 87 % of its trailing edge inboard of the wrist section): a lattice on intersecting surfaces
//! is singular (smallest singular value 4·10⁻⁴ on the three-axes paper case at 40 × 4). A
//! wing membrane cannot do that: it is one sheet, continuous along the wrist section. The
//! UVLM therefore panels the hand wing as a **ruled membrane**: each hand section keeps its
//! leading-edge point and chord length from the pose, and its chord runs parallel to the arm
//! wing's wrist chord, `TE = LE + c d_w` (d_w the unit chord of the wrist section in the arm
//! wing's pose, same wing). The membrane meets the arm wing along the whole wrist chord, never
//! folds back over it, and a swept hand wing becomes a swept wing with chords parallel to the
//! wrist's (the hand's strips keep cos ψ of their width); with ψ = 0 and no feathering the two
//! surfaces coincide. The rule applies to three-axes gaits (the only ones that sweep or
//! feather a folding wing; other gaits keep the pose's surface bit for bit) and
//! `tests/validation_uvlm_geometry.rs` checks it: the cycle-mean loads are continuous in ψ
//! through 0 (differences halve with ψ), and the lattice stays regular. [`check_gait`] takes
//! |ψ| ≤ 60° (half the strip width). The lifting line keeps the pose's own section frames, so
//! on a swept or feathered folding hand wing the two models also differ in geometry.
//!
//! **Bound cores.** [`BoundCore::PanelChordFraction`] (the default) caps each edge's core
//! radius at half the narrowest active strip it borders, min(r_c, w/2), and a spanwise edge's
//! also at half the chord c_p of each ring it bounds, min(r_c, w/2, c_p/2) (a collocation point
//! lies w/2 from its ring's side legs and c_p/2 from its front and rear legs): a core wider
//! than that flattens the ring's own influence (the 4.5 mm default on the 0.5 mm cosine tip
//! strips of 40 elements, and on the body strips where the two roots' trailing edges meet,
//! left smallest singular values of 2.6·10⁻³ and 7·10⁻⁵; on an elliptic wing's tip, whose
//! panels are 0.02 c̄ long at 4 × 20, the 0.03 c̄ core made the shedding diverge exponentially
//! at Δt ≤ 0.25 c̄/U, C_L 4.9·10³³ after 2 spans, `tests/validation_uvlm_elliptic.rs`). The newest wake row's spanwise
//! edges on the trailing legs take the legs' radius, so the two still cancel. With the cap
//! and the membrane the three-axes paper case at 40 × 4 has smallest singular value 1.32
//! over 50 phases of the cycle (condition ≤ 6.8·10²; the one-axis case 5.66); sampled 4000
//! times per cycle it dips to 2.2·10⁻³ at phase 124.8° and 0.19 at 72.5°, where the wings
//! cross (the arm roots' trailing-edge rings, the hand tips; "Known limit" below), and
//! nowhere else since the trailing legs leave along the flow's part normal to the trailing
//! edge ([`TrailingLeg::StepFraction`]; measured with its spanwise limit, before its
//! displacement was also taken along the surface). An explicit [`BoundCore::Model`] is used as given.
//!
//! **Folded rings** ([`folded_rings`], uvlm/folds.rs). At every output step each active ring's
//! collocation point is tested against its own ring (inside iff it lies on the inner side of
//! all four legs, in the plane normal to the panel): a point outside makes the influence
//! matrix near-singular, as the tip rings did before [`TrailingLeg::StepFraction`] limited
//! their rear legs (σ_min 0.067). `run`, `check` and `design` report the folds
//! (`summary.json` `uvlm_folded_rings`, a warning). On the paper cases at 40 × 4 and T/100 only
//! the arm roots' trailing rings fold, inside the wings' crossing below (three-axes preset:
//! 15 steps at 75.6°–126.0°, 18.5 mm outside a 3.3 mm root strip; robot: 18 steps at
//! 72°–133°, 21.8 mm); the one-axis case and PteraSoftware's have none.
//!
//! **Known limit: the two wings meet under the body.** On the three-axes preset the two
//! surfaces cross the body's symmetry plane at phase 72°–126° ([`wing_crossing`], 40
//! elements, 100 steps per cycle): the membrane's hand-wing tips by 17.3 mm (trailing edges)
//! and the arm wings' root trailing edges by 8.2 mm (roots on the centre line, feathered 20°
//! about the leading-edge spar). The pose's own hand-wing sections stay on their sides: the
//! hand wings cross because of the membrane rule above (each hand chord parallel to the
//! feathered wrist chord), not because of the gait. The UVLM's loads show it (single-step
//! force jumps of the order of the peak force at 40 × 4); the lifting line, which sees only
//! the quarter-chord line, does not. Runs report the crossing (`summary.json`
//! `wing_crossing`, and a warning). Measured on the preset without sweep at 20 × 2 panels,
//! prescribed wake, T/50: the largest step change of |F| is 0.88 N (peak 0.71 N) with the
//! leading-edge spar, 0.05 N (peak 0.11 N) with the pitch axis at ¼ chord
//! (`wing.pitch_axis = 0.25`), whose surfaces still cross, by less (membrane hand wings
//! 13.0 mm without sweep, 8.3 mm with the preset's sweep).
//!
//! Ring and edge conventions are the wake's ([`crate::wake`]): ring (p, i) is traversed
//! `front[i+1] → front[i] → back[i] → back[i+1]`, so G > 0 puts the bound vortex along −e_s and
//! makes lift. Shared edges are single segments with the difference of their two rings:
//! spanwise edge at row r, `V_{r,i} → V_{r,i+1}`: G_{r−1,i} − G_{r,i}; streamwise edge at
//! column j, `V_{r+1,j} → V_{r,j}`: G_{r,j−1} − G_{r,j} (G = 0 outside the lattice).
//!
//! **No penetration** at every collocation point x_c (K&P eq. 13.18–13.20):
//!
//! ```text
//! Σ_rings a_{c,k} G_k = −(V_rel(x_c) + u_wake(x_c)) · n_c,   a_{c,k} = u_ring k(x_c; G = 1) · n_c
//! ```
//!
//! with V_rel = −v(x_c) the air velocity relative to the moving surface (the wing's own
//! motion and the body's; v by central differences of the analytic pose, δ = 10⁻⁴ Δt,
//! relative error ~10⁻⁸) and u_wake the velocity of the whole shed wake (free or prescribed,
//! with its core model and core growth), summed through
//! [`crate::biot_savart::induced_velocity_with`]. The influence matrix is built edge by
//! edge: each unit edge's velocity at all collocation points through the f64 direct kernel
//! [`crate::biot_savart::induced_velocity_serial`] (vectorized over the points on the
//! machine's SIMD path, agreeing with the scalar [`crate::biot_savart::segment_velocity`] to
//! ~1e-12 relative; one rayon task per edge, so the matrix is bitwise the same for any thread
//! count), with [`UvlmParams::bound_core`] (default Vatistas 0.12 c̄/m capped per edge), then
//! LU-factorized (nalgebra) once per step, or once per run when the lattice is the same
//! relative to the body at every step (a rigid wing moving rigidly).
//!
//! **Symmetric cases.** When the case is mirror-symmetric about y = 0
//! ([`crate::simulation::CaseParams::uses_mirror_symmetry`], the condition under which the
//! wake's sums are mirrored too) the lattice, the wake and so the right-hand side are
//! symmetric, and so is the solution: ring (p, np − 1 − i) carries ring (p, i)'s G. The solve
//! then keeps the left half's rings: rows at their collocation points, and each column the sum
//! of a ring's and its mirror ring's influence, Σ_(k ∈ half) (a_{c,k} + a_{c,k'}) G_k = b_c, half
//! the influence matrix's targets and an eighth of its LU (the same solution to round-off,
//! `tests/validation_uvlm.rs`).
//!
//! **Kutta condition and wake.** Every step the trailing-edge ring's circulation is shed:
//! after the solve at t_s the wake points move (free wake) and a new row is shed at the
//! trailing ring's rear vertices at t_{s+1}, so the newest wake ring (between that row and the
//! previous one) carries G_{m−1,i}(t_s) ([`crate::wake::RingCirculation::AtShedding`], forced
//! for this model). The rear vertices lie a quarter of the step's relative
//! motion behind the trailing edge, along the surface ([`TrailingLeg::StepFraction`]: the
//! sheet leaves the edge tangentially, and the part of the kinematic V_rel normal to the
//! surface, which the bound vorticity's downwash cancels at the edge, made the loads depend
//! on Δt). The wake rows are the case's [`crate::wake::Wake`]; its points move with
//! the velocity induced by the bound rings (with the wake's core model, age 0) and the wake, by
//! forward Euler ([`UvlmWakeStep::Euler`], PteraSoftware's) or by the case's integrator
//! (Adams–Bashforth 2; a Runge–Kutta integrator with the wing's lattice at the stage times and
//! its circulation held at G(t_s), the old rows extrapolated as the lifting line's far wake).
//! With `wake.shed_interval` = k > 1 the rows shed between multiples of k are merged into
//! their neighbours once k newer rows exist, the wake moves at the multiples of k over the
//! wake step Δt_w = kΔt (the lifting line's, [`crate::wake_step`]; forward Euler moves every
//! aero step), and rows older than τ_c roll up into filaments
//! ([`crate::wake::rollup`]), so the UVLM's wake has the lifting line's rows and far wake
//! (module `wake_motion`). The wake's velocity at the collocation points and edge midpoints is
//! summed in the case's precision (`wake.precision`, f32 by default), the newest row's legs in
//! f64 with the bound kernel.
//!
//! **Loads** (unsteady Kutta–Joukowski with the unsteady Bernoulli term, K&P §13.12 in
//! PteraSoftware's form):
//!
//! ```text
//! F = Σ_edges ρ Γ_e (V_e × l_e) + Σ_panels ρ (∂G_{p,i}/∂t) A_{p,i} n_{p,i}
//! ```
//!
//! Γ_e the edge's merged circulation (the trailing-edge rear leg: G_{m−1,i}(t_s) − G_{m−1,i}(t_{s−1}),
//! merged with the newest wake ring), l_e = B − A, and V_e the velocity of the air relative to
//! the edge's midpoint: V_rel + bound rings + wake. ∂G/∂t is the backward difference
//! (G(t_s) − G(t_{s−1}))/Δt (0 at t = 0), acting at the collocation point. PteraSoftware splits
//! shared legs half and half between the two panels; the sum is the same. The moment is about
//! the body origin; the aerodynamic power is P = Σ F_k·V_rel,k + F_x U at the points of
//! action ([`crate::simulation::StepRecord::aero_power`]).
//!
//! **Outputs per spanwise station**: Γ_i = G_{m−1,i} (the chordwise sum of the bound vorticity,
//! what the station sheds) and C_L,i = 2Γ_i/(U_i c_i) with the guarded chordwise airspeed U_i
//! at the quarter chord. With one chordwise panel the model is a wake-coupled lifting line
//! (Weissinger's ¼–¾ rule).
//!
//! Sign conventions as [`crate::aero`]; frames as [`crate::kinematics`]; units SI.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use crate::NumericalError;
use crate::ParamError;
use crate::aero::chordwise_airspeed;
use crate::biot_savart::induced_velocity_serial;
use crate::biot_savart::{CoreModel, Points, Segments, SumOptions, induced_velocity_with};
use crate::geometry::{BladeElements, Section, Segment, Wing};
use crate::kinematics::Morphing;
use crate::kinematics::{Detail, Kinematics, V3, WingState};
use crate::simulation::{CaseParams, Progress, SimError, SimulationResult, Snapshot, StepRecord};
use crate::wake::{AgeLimit, RingCirculation, Wake, WakeIntegrator, WakeMode};
use crate::wake_step::{FarWakeState, WakeStepper};

mod folds;
mod wake_motion;

pub use folds::{FoldedRing, RingFolds, folded_rings};

/// Default chordwise panels of the UVLM (PteraSoftware's case and K&P's examples use 4).
pub const DEFAULT_CHORDWISE_PANELS: usize = 4;
/// Largest number of chordwise panels a case file may ask for.
pub const MAX_CHORDWISE_PANELS: usize = 64;

/// How the UVLM moves its free wake (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UvlmWakeStep {
    /// The case's [`crate::wake::WakeParams::integrator`] (default).
    #[default]
    CaseIntegrator,
    /// Forward Euler with the velocity at t_s (PteraSoftware's).
    Euler,
}

/// Velocity of the wing's points in the no-penetration condition and the loads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MotionVelocity {
    /// The pose's rate at t (central differences of the analytic pose, δ = 10⁻⁴ Δt; default).
    #[default]
    Exact,
    /// The backward difference (x(t) − x(t − Δt))/Δt, PteraSoftware's: the velocity of
    /// t − Δt/2, i.e. the motion lags by half a step (a phase lag of π/N at N steps per cycle).
    BackwardDifference,
}

/// Where the trailing ring's rear leg (and so the newest wake row) lies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrailingLeg {
    /// At the trailing edge plus a fraction of the step's relative motion along the surface,
    /// `TE + q Δt V_t(TE)` (K&P §13.8: q = 0.2–0.3 of the distance the trailing edge travels
    /// in a step; PteraSoftware uses q = ¼ with the whole V_rel). V_t is V_rel without its
    /// part along the surface's normal (ĉ × ŝ, from the chords of the column and its
    /// neighbours and the trailing edge's span direction ŝ), and its part along ŝ is limited
    /// to a quarter of the narrowest active strip beside the column. Default q = ¼.
    ///
    /// **Along the surface.** The sheet leaves the trailing edge tangentially (the Kutta
    /// condition: no flow around the edge); the kinematic V_rel alone is not tangent where
    /// the wing plunges fast, but the air's velocity at the edge is, because the bound
    /// vorticity's downwash cancels the normal part there. With the whole V_rel the newest
    /// shed vortex sat up to q Δt |V_rel·n| off the surface (6 mm at the paper case's tips at
    /// T/100, ⅙ of a panel chord), and the loads depended on that offset, i.e. on Δt: the
    /// one-axis case's mean thrust at T/100 was 4.12 mN with q = ¼, 4.64 with q = 0.1 and
    /// −2.89 with q = ½, against 4.82 at T/400 (free and prescribed wake alike). In the
    /// surface: 4.67 mN at T/100, the same T/400 limit, and Theodorsen's plunge (whose
    /// normal velocity is small) unchanged to 2·10⁻⁵ (docs/uvlm.md, "The rear leg along the
    /// surface").
    ///
    /// **The spanwise limit** keeps a narrow strip's trailing ring from folding over its own
    /// collocation point: a morphing wing's tips move along the span faster than a cosine tip
    /// strip is wide. On the three-axes preset at 40 elements the tip strip is 0.52 mm wide
    /// and its trailing edge moves outboard at 0.88 m/s at phase 295°, so the whole
    /// `q Δt V_rel` put the tip ring's rear leg 1.1 mm inboard and its collocation point
    /// outside the ring, across the ring's own tip leg: the influence matrix passed through
    /// singular (σ_min 8.4 → 0.067 within 0.001 s with the ¼-chord pitch axis; 0.022 at 297°
    /// with the spar axis, sampling σ_min 4000 times per cycle) and the loads spiked for one
    /// step (0.42 N on a 0.16 N peak). The limit binds only on the few strips narrower than
    /// 4 q Δt |V_rel·ŝ| (the outer four of 40 cosine elements at T/100); dropping the whole
    /// spanwise part instead also regularized the lattice but moved the three-axes case's
    /// thrust at T/100 further from its T/200 value (docs/uvlm.md, "Trailing legs and the
    /// time step").
    StepFraction(f64),
    /// PteraSoftware's rule: `TE + q Δt V_rel(TE)` with the whole relative velocity, normal
    /// part included (its backward-difference velocity of a rolling point also has a small
    /// spanwise part, the chord of the arc). Kept for the method-for-method check
    /// (`fixtures::ptera_flap_case`).
    StepFractionWholeVelocity(f64),
    /// A quarter panel behind the trailing edge along the chord (the steady VLM's rule).
    QuarterPanel,
}

impl TrailingLeg {
    /// The default: ¼ of the step's relative motion along the surface, normal to the
    /// trailing edge (its spanwise part limited).
    pub const QUARTER_STEP: TrailingLeg = TrailingLeg::StepFraction(0.25);
    /// PteraSoftware's: ¼ of the step's whole relative motion.
    pub const PTERA: TrailingLeg = TrailingLeg::StepFractionWholeVelocity(0.25);
}

/// The bound rings' vortex core.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BoundCore {
    /// Vatistas n = 2 with radius `fraction` × c̄/m, a fraction of the mean panel chord, capped
    /// per edge at half the narrowest strip it borders (module docs, "Bound cores"; the
    /// default 0.12 is PteraSoftware's 0.03 c̄ at its m = 4, and shrinks with refinement so
    /// that the lattice converges to the singular kernel's limit). A finite core keeps the lattice regular when a collocation point comes
    /// close to another segment's legs or to the newest wake row, which happens on folding
    /// wings: the one-axis paper case at 40 × 4 panels with the singular kernel has thrust
    /// spikes of 0.5 N in single steps (mean thrust 10.8 mN) where the 0.03 c̄ core gives a
    /// smooth cycle (6.2 mN).
    PanelChordFraction(f64),
    /// An explicit core model ([`CoreModel::None`]: the singular kernel of K&P).
    Model(CoreModel),
}

impl BoundCore {
    /// Vatistas n = 2 of 0.12 c̄/m.
    pub const DEFAULT: BoundCore = BoundCore::PanelChordFraction(0.12);

    /// The base core model and whether its radius is capped per edge at half the strip
    /// width (module docs, "Bound cores"; [`BoundCore::PanelChordFraction`] only).
    fn resolve(self, mean_chord: f64, m: usize) -> (CoreModel, bool) {
        (
            self.model(mean_chord, m),
            matches!(self, BoundCore::PanelChordFraction(_)),
        )
    }

    /// The core model (before the per-edge cap) for a wing of mean chord `mean_chord` \[m\]
    /// with `m` chordwise panels.
    pub fn model(self, mean_chord: f64, m: usize) -> CoreModel {
        match self {
            BoundCore::PanelChordFraction(f) => CoreModel::Vatistas {
                radius: f * mean_chord / m as f64,
            },
            BoundCore::Model(m) => m,
        }
    }
}

/// Parameters of the UVLM.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvlmParams {
    /// Chordwise panels m (≥ 1; default [`DEFAULT_CHORDWISE_PANELS`]).
    pub chordwise_panels: usize,
    /// Core of the bound rings in the influence matrix, the load velocities and the newest
    /// wake row's legs on the wing (default [`BoundCore::DEFAULT`]). The velocity the bound
    /// rings induce at wake points always uses the wake's core.
    pub bound_core: BoundCore,
    /// How the free wake moves (default: the case's integrator).
    pub wake_step: UvlmWakeStep,
    /// The wing's point velocities (default exact).
    pub motion_velocity: MotionVelocity,
    /// The trailing ring's rear leg (default [`TrailingLeg::QUARTER_STEP`]).
    pub trailing_leg: TrailingLeg,
}

impl Default for UvlmParams {
    fn default() -> Self {
        Self {
            chordwise_panels: DEFAULT_CHORDWISE_PANELS,
            bound_core: BoundCore::DEFAULT,
            wake_step: UvlmWakeStep::default(),
            motion_velocity: MotionVelocity::default(),
            trailing_leg: TrailingLeg::QUARTER_STEP,
        }
    }
}

/// The vortex lattice of the wing at one instant.
struct Lattice {
    m: usize,
    n: usize,
    /// Ring vertices, row-major (m + 1) × (n + 1) \[m\].
    vertex: Vec<V3>,
    /// Relative air velocity at the ring vertices [m/s].
    vertex_vrel: Vec<V3>,
    /// Collocation points, m × n.
    colloc: Vec<V3>,
    colloc_vrel: Vec<V3>,
    normal: Vec<V3>,
    area: Vec<f64>,
    /// Unique edges: (a, b) vertex indices; spanwise first ((m+1) n), then streamwise
    /// (m (n+1)).
    edges: Vec<(usize, usize)>,
    /// Per strip (len n): an inactive gap between two segments at a wrist.
    gap: Vec<bool>,
    /// The bound core of every edge (module docs, "Bound cores").
    cores: Vec<CoreModel>,
}

impl Lattice {
    fn spanwise(&self, r: usize, i: usize) -> usize {
        r * self.n + i
    }
    fn streamwise(&self, r: usize, j: usize) -> usize {
        (self.m + 1) * self.n + r * (self.n + 1) + j
    }

    /// The four edges of ring (p, i) with the sign of the ring's circulation on each: −1 on
    /// span edge (p, i), +1 on (p+1, i), −1 on stream edge (p, i), +1 on (p, i+1) (module
    /// docs).
    fn ring_edges(&self, p: usize, i: usize) -> [(usize, f64); 4] {
        [
            (self.spanwise(p, i), -1.0),
            (self.spanwise(p + 1, i), 1.0),
            (self.streamwise(p, i), -1.0),
            (self.streamwise(p, i + 1), 1.0),
        ]
    }

    /// Merged circulation of every edge for ring circulations `g` (m × n): the signed sum of
    /// the (at most two) rings it bounds, in ring order.
    fn edge_gamma(&self, g: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.edges.len()];
        for p in 0..self.m {
            for i in 0..self.n {
                for (e, sign) in self.ring_edges(p, i) {
                    out[e] += sign * g[p * self.n + i];
                }
            }
        }
        out
    }

    /// The edges as segments with circulations `gamma` (zero ones skipped if `skip_zero`).
    /// (With their bound cores' radii, if any.)
    fn segments(&self, gamma: &[f64], out: &mut Segments) {
        out.clear();
        for (e, &(a, b)) in self.edges.iter().enumerate() {
            if gamma[e] != 0.0 {
                let (pa, pb) = (self.vertex[a], self.vertex[b]);
                out.push([pa.x, pa.y, pa.z], [pb.x, pb.y, pb.z], gamma[e]);
                if let Some(r) = self.cores[e].radius() {
                    out.core_radius.push(r);
                }
            }
        }
    }

    fn midpoints(&self) -> Vec<V3> {
        self.edges
            .iter()
            .map(|&(a, b)| (self.vertex[a] + self.vertex[b]) * 0.5)
            .collect()
    }

    /// The trailing ring's rear vertices (the row the wake is shed from), len n + 1.
    fn trailing_row(&self) -> &[V3] {
        &self.vertex[self.m * (self.n + 1)..]
    }

    /// Width of strip i at vertex row r \[m\] (distance between its two columns).
    fn strip_width(&self, r: usize, i: usize) -> f64 {
        let cols = self.n + 1;
        (self.vertex[r * cols + i + 1] - self.vertex[r * cols + i]).norm()
    }

    /// Chord of ring (p, i) \[m\]: the mean length of its two streamwise edges.
    fn ring_chord(&self, p: usize, i: usize) -> f64 {
        let cols = self.n + 1;
        let len = |j: usize| (self.vertex[(p + 1) * cols + j] - self.vertex[p * cols + j]).norm();
        0.5 * (len(i) + len(i + 1))
    }

    /// The bound core of every edge (module docs, "Bound cores"): `core` of radius r_c
    /// (uncapped if `capped` is false), else with the radius capped at half the narrowest
    /// active strip the edge borders, min(r_c, w/2), and for a spanwise edge also at half the
    /// chord of each ring it bounds.
    fn edge_cores(&self, core: CoreModel, capped: bool) -> Vec<CoreModel> {
        let ne = self.edges.len();
        if !capped {
            return vec![core; ne];
        }
        let (m, n) = (self.m, self.n);
        let cap = |rc: f64, w: f64| -> f64 { if w > 0.0 { rc.min(0.5 * w) } else { rc } };
        let radius_of = |rc: f64, e: usize| -> f64 {
            if e < (m + 1) * n {
                let (r, i) = (e / n, e % n);
                if self.gap[i] {
                    rc
                } else {
                    // The strip's width and the chord of each ring the edge bounds.
                    let mut out = cap(rc, self.strip_width(r, i));
                    for p in [r.wrapping_sub(1), r] {
                        if p < m {
                            out = cap(out, self.ring_chord(p, i));
                        }
                    }
                    out
                }
            } else {
                let k = e - (m + 1) * n;
                let (r, j) = (k / (n + 1), k % (n + 1));
                let mut out = rc;
                for i in [j.wrapping_sub(1), j] {
                    if i < n && !self.gap[i] {
                        out = cap(out, self.strip_width(r, i).min(self.strip_width(r + 1, i)));
                    }
                }
                out
            }
        };
        (0..ne)
            .map(|e| match core.radius() {
                Some(radius) => core.with_radius(radius_of(radius, e)),
                None => core,
            })
            .collect()
    }

    /// The core radius of the trailing ring's rear leg of strip i (the newest wake row's
    /// spanwise edge is evaluated with it, so that the two cancel in a steady state), or
    /// `None` for a core-free kernel.
    fn trailing_core_radius(&self, i: usize) -> Option<f64> {
        self.cores[self.spanwise(self.m, i)].radius()
    }

    /// Influence matrix a_{c,k} (row c = collocation, column k = ring), with the edges'
    /// bound cores.
    fn influence(&self) -> DMatrix<f64> {
        let all: Vec<usize> = (0..self.m * self.n).collect();
        self.influence_rows(&all)
    }

    /// The rows `rows` (collocation indices) of [`Lattice::influence`], in that order: row r
    /// of the result is collocation point `rows[r]`, column k ring k.
    fn influence_rows(&self, rows: &[usize]) -> DMatrix<f64> {
        let (m, n) = (self.m, self.n);
        let nr = rows.len();
        // Normal velocity at the collocation points of every unit edge (module docs).
        let ne = self.edges.len();
        let mut w = vec![0.0; ne * nr];
        let colloc: Vec<V3> = rows.iter().map(|&c| self.colloc[c]).collect();
        let normals: Vec<V3> = rows.iter().map(|&c| self.normal[c]).collect();
        let targets = to_points(&colloc);
        w.par_chunks_mut(nr.max(1))
            .zip(self.edges.par_iter().zip(self.cores.par_iter()))
            .for_each_init(
                || (Segments::default(), vec![[0.0; 3]; nr]),
                |(seg, u), (row, (&(a, b), &core))| {
                    let (pa, pb) = (self.vertex[a], self.vertex[b]);
                    seg.clear();
                    seg.push([pa.x, pa.y, pa.z], [pb.x, pb.y, pb.z], 1.0);
                    u.fill([0.0; 3]);
                    induced_velocity_serial(seg, &targets, core, u);
                    for ((r, v), nrm) in row.iter_mut().zip(u.iter()).zip(&normals) {
                        *r = V3::new(v[0], v[1], v[2]).dot(nrm);
                    }
                },
            );
        let mut a = DMatrix::zeros(nr, m * n);
        for p in 0..m {
            for i in 0..n {
                let k = p * n + i;
                let terms = self.ring_edges(p, i);
                for r in 0..nr {
                    let mut s = 0.0;
                    for &(e, sign) in &terms {
                        s += sign * w[e * nr + r];
                    }
                    a[(r, k)] = s;
                }
            }
        }
        a
    }
}

/// Builds the lattice at time t from the wing state at t, with the velocities
/// (wp − wm)/`span` of the states `wp`, `wm` a time `span` apart.
fn lattice(
    m: usize,
    (ws, wp, wm): (&WingState, &WingState, &WingState),
    span: f64,
    (trailing, gap): (TrailingLeg, &[bool]),
    dt: f64,
) -> Lattice {
    let cols = ws.edge_leading.len();
    let n = cols - 1;
    let at = |s: &WingState, f: f64, j: usize| -> V3 {
        s.edge_leading[j] + (s.edge_trailing[j] - s.edge_leading[j]) * f
    };
    let vrel = |f: f64, j: usize| -> V3 { -(at(wp, f, j) - at(wm, f, j)) / span };
    // The rear leg's displacement q Δt V_rel at column j in the surface, its spanwise part
    // limited to a quarter of the narrowest active strip beside the column
    // (TrailingLeg::StepFraction): ĉ the unit chord of the column and its neighbours, ŝ the
    // unit span direction there, the trailing edge's tangent without its part along ĉ (an
    // elliptic tip's trailing edge turns chordwise and its tip chord is zero; its strips are
    // as wide as their spanwise extent), ĉ × ŝ the surface's normal.
    let te = |j: usize| at(ws, 1.0, j);
    let (lo, hi) = (
        |j: usize| j.saturating_sub(1),
        |j: usize| (j + 1).min(cols - 1),
    );
    let leg = |j: usize, d: V3| -> V3 {
        let c = (lo(j)..=hi(j))
            .map(|k| te(k) - ws.edge_leading[k])
            .sum::<V3>()
            .try_normalize(0.0)
            .unwrap_or_else(V3::zeros);
        let across = |v: V3| v - c * v.dot(&c);
        let s = across(te(hi(j)) - te(lo(j)))
            .try_normalize(0.0)
            .unwrap_or_else(V3::zeros);
        let width = |i: usize| (!gap[i]).then(|| across(te(i + 1) - te(i)).norm());
        let w = [j.checked_sub(1), (j < n).then_some(j)]
            .into_iter()
            .flatten()
            .filter_map(width)
            .fold(f64::INFINITY, f64::min);
        // The part along the surface's normal ĉ × ŝ is dropped: the sheet leaves the trailing
        // edge along the surface (module docs, "Kutta condition and wake").
        let normal = c.cross(&s);
        let d = d - normal * d.dot(&normal);
        let ds = d.dot(&s);
        let limit = 0.25 * w;
        d - s * (ds - ds.clamp(-limit, limit))
    };
    let mut vertex = Vec::with_capacity((m + 1) * cols);
    let mut vertex_vrel = Vec::with_capacity((m + 1) * cols);
    for r in 0..=m {
        let f = (r as f64 + 0.25) / m as f64;
        for j in 0..cols {
            match (r == m, trailing) {
                (true, TrailingLeg::StepFraction(q)) => {
                    let v = vrel(1.0, j);
                    vertex.push(te(j) + leg(j, v * (q * dt)));
                    vertex_vrel.push(v);
                }
                (true, TrailingLeg::StepFractionWholeVelocity(q)) => {
                    let v = vrel(1.0, j);
                    vertex.push(at(ws, 1.0, j) + v * (q * dt));
                    vertex_vrel.push(v);
                }
                _ => {
                    vertex.push(at(ws, f, j));
                    vertex_vrel.push(vrel(f, j));
                }
            }
        }
    }
    let mut colloc = Vec::with_capacity(m * n);
    let mut colloc_vrel = Vec::with_capacity(m * n);
    let mut normal = Vec::with_capacity(m * n);
    let mut area = Vec::with_capacity(m * n);
    for p in 0..m {
        let (f0, f1) = (p as f64 / m as f64, (p + 1) as f64 / m as f64);
        let fc = (p as f64 + 0.75) / m as f64;
        for i in 0..n {
            colloc.push((at(ws, fc, i) + at(ws, fc, i + 1)) * 0.5);
            colloc_vrel.push((vrel(fc, i) + vrel(fc, i + 1)) * 0.5);
            // Diagonals: front_i − back_{i+1} and front_{i+1} − back_i; d1 × d2 ≈ 2 e_c × e_s.
            let d1 = at(ws, f0, i) - at(ws, f1, i + 1);
            let d2 = at(ws, f0, i + 1) - at(ws, f1, i);
            let c = d1.cross(&d2);
            let norm = c.norm();
            normal.push(if norm > 0.0 { c / norm } else { V3::z() });
            area.push(0.5 * norm);
        }
    }
    let mut edges = Vec::with_capacity((m + 1) * n + m * cols);
    for r in 0..=m {
        for i in 0..n {
            edges.push((r * cols + i, r * cols + i + 1));
        }
    }
    for r in 0..m {
        for j in 0..cols {
            edges.push(((r + 1) * cols + j, r * cols + j));
        }
    }
    Lattice {
        m,
        n,
        vertex,
        vertex_vrel,
        colloc,
        colloc_vrel,
        normal,
        area,
        edges,
        gap: gap.to_vec(),
        cores: Vec::new(),
    }
}

/// Removes the segments `row[i] → row[i+1]` (bitwise the same end points) and returns how
/// many there were.
fn remove_row_edges(segs: &mut Segments, row: &[V3]) -> usize {
    let is_edge = |k: usize| -> bool {
        let (a, b) = (segs.a(k), segs.b(k));
        row.windows(2)
            .any(|w| a == [w[0].x, w[0].y, w[0].z] && b == [w[1].x, w[1].y, w[1].z])
    };
    let keep: Vec<bool> = (0..segs.len()).map(|k| !is_edge(k)).collect();
    let removed = keep.iter().filter(|&&k| !k).count();
    if removed == 0 {
        return 0;
    }
    let mut out = Segments::default();
    for (k, &kp) in keep.iter().enumerate() {
        if kp {
            out.push(segs.a(k), segs.b(k), segs.gamma[k]);
            if !segs.core_radius.is_empty() {
                out.core_radius.push(segs.core_radius[k]);
            }
        }
    }
    *segs = out;
    removed
}

/// Whether the hand wing's membrane differs from the pose's own surface (module docs,
/// "Hand-wing membrane"): a three-axes gait that sweeps or feathers.
fn hand_membrane(kin: &Kinematics) -> bool {
    let zero = crate::kinematics::FourierSeries::default();
    let ruled =
        |m: &Morphing| matches!(m, Morphing::ThreeAxes(f) if f.sweep != zero || f.pitch != zero);
    ruled(&kin.gait.left) || ruled(&kin.gait.right)
}

/// The membrane's edge sections at time `t` (module docs, "Hand-wing membrane"): the pose's
/// edges, and if `ruled`, every distal edge's trailing edge moved to `LE + c d_w`, with c the
/// section's chord and d_w the unit chord of the same wing's wrist section in the arm wing's
/// pose (the [`Columns`] column of the proximal segment at r = l_p).
fn membrane_state(
    kin: &Kinematics,
    ruled: bool,
    t: f64,
    out: &mut WingState,
) -> Result<(), NumericalError> {
    kin.evaluate_detail(t, Detail::Full, out)?;
    if !ruled {
        return Ok(());
    }
    let lp = kin.wing.params.proximal_span;
    let edges = &kin.elements.edges;
    let wrist_chord = |side: crate::geometry::Side| -> Option<V3> {
        let j = edges.iter().position(|s| {
            s.segment == Segment::Proximal && s.side == side && (s.r - lp).abs() <= 1e-12 * lp
        })?;
        (out.edge_trailing[j] - out.edge_leading[j]).try_normalize(0.0)
    };
    let chords = [
        wrist_chord(crate::geometry::Side::Left),
        wrist_chord(crate::geometry::Side::Right),
    ];
    for (j, sec) in edges.iter().enumerate() {
        if sec.segment != Segment::Distal {
            continue;
        }
        let k = usize::from(sec.side != crate::geometry::Side::Left);
        if let Some(d) = chords[k] {
            let c = (out.edge_trailing[j] - out.edge_leading[j]).norm();
            out.edge_trailing[j] = out.edge_leading[j] + d * c;
        }
    }
    Ok(())
}

/// The lattice at time `t` with the velocities of [`UvlmParams::motion_velocity`].
fn lattice_at(
    kin: &Kinematics,
    params: &UvlmParams,
    t: f64,
    dt: f64,
    h: f64,
) -> Result<Lattice, NumericalError> {
    let (mut ws, mut wp, mut wm) = (
        WingState::default(),
        WingState::default(),
        WingState::default(),
    );
    let ruled = hand_membrane(kin);
    let m = params.chordwise_panels;
    // A gap strip joins the two poses of one wrist section ([`Columns`]): two columns of
    // different segments at the same arc length (a rigid wing's element across the wrist
    // spans a nonzero width).
    let tol = 1e-9 * kin.wing.params.span;
    let gap: Vec<bool> = kin
        .elements
        .edges
        .windows(2)
        .map(|w| {
            w[0].segment != w[1].segment
                && w[0].side == w[1].side
                && w[0].segment != Segment::Body
                && w[1].segment != Segment::Body
                && (w[0].r - w[1].r).abs() <= tol
        })
        .collect();
    membrane_state(kin, ruled, t, &mut ws)?;
    let mut lat = match params.motion_velocity {
        MotionVelocity::Exact => {
            membrane_state(kin, ruled, t + h, &mut wp)?;
            membrane_state(kin, ruled, t - h, &mut wm)?;
            lattice(m, (&ws, &wp, &wm), 2.0 * h, (params.trailing_leg, &gap), dt)
        }
        MotionVelocity::BackwardDifference => {
            membrane_state(kin, ruled, t - dt, &mut wm)?;
            lattice(m, (&ws, &ws, &wm), dt, (params.trailing_leg, &gap), dt)
        }
    };
    let (base, capped) = params.bound_core.resolve(kin.wing.params.mean_chord, m);
    lat.cores = lat.edge_cores(base, capped);
    Ok(lat)
}

/// The lattice's spanwise columns (module docs, "Morphing wings"): the blade-element edges,
/// plus, on a morphing wing, the wrist section once in each segment's pose where the two
/// segments meet, with an inactive gap panel between the two.
struct Columns {
    /// Kinematics whose edge sections are the columns (element sections unchanged).
    kin: Kinematics,
    /// Per panel column (len = columns − 1): the gap between the segments at a wrist.
    gap: Vec<bool>,
    /// Per blade element: its panel columns and their shares of the element's width.
    element_panels: Vec<Vec<(usize, f64)>>,
}

impl Columns {
    fn new(kin: &Kinematics, split_wrists: bool) -> Self {
        let edges = &kin.elements.edges;
        let lp = kin.wing.params.proximal_span;
        let mut sections = Vec::with_capacity(edges.len() + 4);
        let mut gap = Vec::new();
        let mut element_panels = Vec::with_capacity(edges.len() - 1);
        sections.push(edges[0]);
        for k in 0..edges.len() - 1 {
            let (a, b) = (edges[k], edges[k + 1]);
            let wrist = split_wrists
                && a.side == b.side
                && a.segment != b.segment
                && a.segment != Segment::Body
                && b.segment != Segment::Body;
            if !wrist {
                gap.push(false);
                element_panels.push(vec![(sections.len() - 1, 1.0)]);
                sections.push(b);
                continue;
            }
            // The wrist section in a's pose (unless a lies on the wrist), then in b's.
            let width = (a.r - b.r).abs();
            let mut panels = Vec::with_capacity(2);
            let wrist_of = |s: &Section| Section {
                r: lp,
                segment: s.segment,
                ..kin.wing.section(lp, s.side)
            };
            if (a.r - lp).abs() > 1e-12 * lp {
                gap.push(false);
                panels.push((sections.len() - 1, (a.r - lp).abs() / width));
                sections.push(wrist_of(&a));
            }
            gap.push(true);
            sections.push(wrist_of(&b));
            if (b.r - lp).abs() > 1e-12 * lp {
                gap.push(false);
                panels.push((sections.len() - 1, (b.r - lp).abs() / width));
                sections.push(b);
            } else {
                // b lies on the wrist: the column just pushed is b itself.
                *sections.last_mut().expect("pushed") = b;
            }
            element_panels.push(panels);
        }
        let mut elements = kin.elements.clone();
        elements.edges = sections;
        Self {
            kin: Kinematics {
                elements,
                ..kin.clone()
            },
            gap,
            element_panels,
        }
    }
}

/// Phase samples per cycle of [`check_gait`]'s sweep scan.
const SWEEP_SAMPLES: usize = 720;

/// Largest distal sweep |ψ| the UVLM's membrane rule takes \[rad\] (module docs, "Swept hand
/// wings": the hand wing's strips keep cos ψ of their width, half of it at 60°).
pub const MAX_SWEEP: f64 = std::f64::consts::FRAC_PI_3;

/// The gaits the UVLM can represent (module docs, "Swept hand wings"): the distal sweep must
/// stay within ±[`MAX_SWEEP`] over the cycle, else a [`ParamError`] naming
/// `gait.shape.sweep`, its largest magnitude in degrees and the allowed range. The sweep is
/// scanned at 720 phases per cycle on both wings.
pub fn check_gait(gait: &crate::kinematics::GaitParams) -> Result<(), ParamError> {
    let omega = 2.0 * std::f64::consts::PI * gait.frequency;
    let mut max_sweep = 0.0_f64;
    for k in 0..SWEEP_SAMPLES {
        let phase = 2.0 * std::f64::consts::PI * k as f64 / SWEEP_SAMPLES as f64;
        for wing in [&gait.left, &gait.right] {
            // A gait that cannot be evaluated is reported by the simulation itself.
            if let Ok(q) = wing.shape(phase, omega)
                && q.sweep.abs() > max_sweep.abs()
            {
                max_sweep = q.sweep;
            }
        }
    }
    if max_sweep.abs() > MAX_SWEEP {
        return Err(ParamError::new(
            "gait.shape.sweep",
            max_sweep.to_degrees(),
            format!(
                "within ±{:.0} deg over the cycle with aero.model = \"uvlm\" (its hand-wing \
                 membrane keeps cos(sweep) of its span, uvlm.rs \"Swept hand wings\")",
                MAX_SWEEP.to_degrees()
            ),
        ));
    }
    Ok(())
}

/// The kinematics of `case` and the lattice's columns on them (module docs, "Morphing
/// wings"; a rigid wing's segments share one pose, so its wrists need no split).
fn case_kinematics(case: &CaseParams) -> Result<(Kinematics, Columns), SimError> {
    let wing = Wing::new(case.wing)?;
    let elements =
        BladeElements::with_spacing(&wing, case.solver.elements, case.aero.spanwise_spacing)?;
    let kin = Kinematics {
        wing,
        elements,
        gait: case.gait.clone(),
        body: case.body,
    };
    let rigid = |g: &Morphing| matches!(g, Morphing::Rigid { .. });
    let cols = Columns::new(&kin, !(rigid(&case.gait.left) && rigid(&case.gait.right)));
    Ok((kin, cols))
}

/// The lattice's columns and active rings of a case, as [`simulate`] builds them.
fn case_columns(case: &CaseParams) -> Result<(Columns, Vec<usize>), SimError> {
    let (_, cols) = case_kinematics(case)?;
    let np = cols.gap.len();
    let m = match case.aero.model {
        crate::aero::AeroModel::Uvlm(p) => p.chordwise_panels,
        _ => DEFAULT_CHORDWISE_PANELS,
    };
    let active = (0..m * np).filter(|&k| !cols.gap[k % np]).collect();
    Ok((cols, active))
}

/// The smallest and largest singular values of the UVLM's influence matrix (active rings)
/// of `case` at time `t` \[1/m\] with the parameters `params` (a diagnostic of the lattice's
/// regularity: intersecting or folded-through surfaces make the smallest one fall by orders
/// of magnitude; module docs, "Swept hand wings").
pub fn influence_singular_values(
    case: &CaseParams,
    params: &UvlmParams,
    t: f64,
) -> Result<(f64, f64), SimError> {
    let mut case = case.clone();
    case.aero.model = crate::aero::AeroModel::Uvlm(*params);
    let (cols, active) = case_columns(&case)?;
    let dt = case.solver.time_step;
    let lat = lattice_at(&cols.kin, params, t, dt, 1e-4 * dt)?;
    let a = lat.influence().select_rows(&active).select_columns(&active);
    let sv = a.singular_values();
    Ok((sv.min(), sv.max()))
}

/// The UVLM's panels of `case` at time `t` as polylines \[m\] (what the wing figures draw):
/// the spanwise lines at the panel boundaries f = p/m, p = 0..=m, of the membrane (module
/// docs, "Hand-wing membrane"), broken at the wrist gaps, and every column's chord line.
pub fn panel_lines(case: &CaseParams, t: f64) -> Result<Vec<Vec<[f64; 3]>>, SimError> {
    let (cols, _) = case_columns(case)?;
    let m = match case.aero.model {
        crate::aero::AeroModel::Uvlm(p) => p.chordwise_panels,
        _ => DEFAULT_CHORDWISE_PANELS,
    };
    let mut ws = WingState::default();
    membrane_state(&cols.kin, hand_membrane(&cols.kin), t, &mut ws)?;
    let at = |f: f64, j: usize| -> [f64; 3] {
        let p = ws.edge_leading[j] + (ws.edge_trailing[j] - ws.edge_leading[j]) * f;
        [p.x, p.y, p.z]
    };
    let ncol = ws.edge_leading.len();
    let mut out = Vec::new();
    for p in 0..=m {
        let f = p as f64 / m as f64;
        let mut line = vec![at(f, 0)];
        for (i, &gap) in cols.gap.iter().enumerate() {
            if gap {
                out.push(std::mem::take(&mut line));
            }
            line.push(at(f, i + 1));
        }
        out.push(line);
    }
    for j in 0..ncol {
        out.push(vec![at(0.0, j), at(1.0, j)]);
    }
    out.retain(|l| l.len() >= 2);
    Ok(out)
}

/// Where the two wings of a case pass through each other (module docs, "Known limit: the two
/// wings meet under the body"): the steps at which a point of one wing's surface lies on the
/// other wing's side of the body's symmetry plane (y = the body's y), deeper than 10⁻⁶ of the
/// span. For a mirror-symmetric gait such a point means the two surfaces intersect (each
/// meets the plane along the same curve): hand wings that do would collide on a robot; arm
/// wings that do near their roots overlap inside the body, which the lattice does not model.
#[derive(Debug, Clone, PartialEq)]
pub struct WingCrossing {
    /// Steps of the run (of 0..=`solver.steps`) at which the wings cross.
    pub steps: usize,
    /// Gait phase of the first and last crossing step within a cycle \[rad\], in [0, 2π):
    /// the crossing steps' phases span `first_phase` to `last_phase` going up (through 2π if
    /// `last_phase < first_phase`).
    pub first_phase: f64,
    /// See `first_phase` \[rad\].
    pub last_phase: f64,
    /// The deepest point of the arm wings (proximal segments), if they cross.
    pub arm: Option<CrossingPoint>,
    /// The deepest point of the hand wings (distal segments), if they cross.
    pub hand: Option<CrossingPoint>,
}

/// The deepest point of one segment kind in a [`WingCrossing`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossingPoint {
    /// Depth beyond the symmetry plane \[m\].
    pub depth: f64,
    /// Time \[s\].
    pub time: f64,
    /// The wing section (side, span position from the segment's wing root).
    pub section: Section,
    /// Whether the point is the section's trailing edge (else its leading edge).
    pub trailing_edge: bool,
}

/// The crossing of `case`'s two wings over its run, if any (a check of the kinematics at every
/// output step; `None` if the wings stay on their own sides), on the surface the case's model
/// sees: the UVLM's membrane of [`panel_lines`], or for the lifting line the pose's own
/// sections. The leading- and trailing-edge points of every wing section are tested (a panel
/// is bilinear in them, so its extreme y is at one of them); body sections are not.
pub fn wing_crossing(case: &CaseParams) -> Result<Option<WingCrossing>, SimError> {
    use crate::geometry::Side;
    let (cols, _) = case_columns(case)?;
    let ruled =
        matches!(case.aero.model, crate::aero::AeroModel::Uvlm(_)) && hand_membrane(&cols.kin);
    let tol = 1e-6 * case.wing.span;
    let dt = case.solver.time_step;
    let two_pi = 2.0 * std::f64::consts::PI;
    let edges = &cols.kin.elements.edges;
    let mut ws = WingState::default();
    let (mut arm, mut hand): (Option<CrossingPoint>, Option<CrossingPoint>) = (None, None);
    let mut phases = Vec::new();
    for step in 0..=case.solver.steps {
        let t = step as f64 * dt;
        membrane_state(&cols.kin, ruled, t, &mut ws)?;
        let y0 = ws.body_position.y;
        let mut crossed = false;
        for (j, sec) in edges.iter().enumerate() {
            let deepest = match sec.segment {
                Segment::Body => continue,
                Segment::Proximal => &mut arm,
                Segment::Distal => &mut hand,
            };
            for (p, trailing_edge) in [(ws.edge_leading[j], false), (ws.edge_trailing[j], true)] {
                let depth = match sec.side {
                    Side::Left => y0 - p.y,
                    Side::Right => p.y - y0,
                };
                if depth > tol {
                    crossed = true;
                    if deepest.is_none_or(|d| depth > d.depth) {
                        *deepest = Some(CrossingPoint {
                            depth,
                            time: t,
                            section: *sec,
                            trailing_edge,
                        });
                    }
                }
            }
        }
        if crossed {
            phases.push(case.gait.phase(t).rem_euclid(two_pi));
        }
    }
    if phases.is_empty() {
        return Ok(None);
    }
    let (first_phase, last_phase) = phase_span(&mut phases);
    Ok(Some(WingCrossing {
        steps: phases.len(),
        first_phase,
        last_phase,
        arm,
        hand,
    }))
}

/// The shortest arc [first, last] of the circle [0, 2π) that holds every phase of `phases`
/// (sorted here): it starts after the widest gap between neighbours.
fn phase_span(phases: &mut [f64]) -> (f64, f64) {
    let two_pi = 2.0 * std::f64::consts::PI;
    phases.sort_by(f64::total_cmp);
    let n = phases.len();
    let (mut gap, mut start) = (phases[0] + two_pi - phases[n - 1], 0);
    for k in 1..n {
        if phases[k] - phases[k - 1] > gap {
            (gap, start) = (phases[k] - phases[k - 1], k);
        }
    }
    (phases[start], phases[(start + n - 1) % n])
}

fn to_points(p: &[V3]) -> Points {
    let mut out = Points::with_capacity(p.len());
    for q in p {
        out.push([q.x, q.y, q.z]);
    }
    out
}

/// The mirror partner (about y = 0, column j ↔ np − j) of every target of the wake sum on the
/// wing: the m × np collocation points, then the edge midpoints in [`Lattice::edges`] order.
fn mirror_partners(m: usize, np: usize) -> Vec<usize> {
    let colloc = (0..m).flat_map(|p| (0..np).map(move |i| p * np + (np - 1 - i)));
    let span = (0..=m).flat_map(|r| (0..np).map(move |i| m * np + r * np + (np - 1 - i)));
    let stream =
        (0..m).flat_map(|r| (0..=np).map(move |j| m * np + (m + 1) * np + r * (np + 1) + (np - j)));
    colloc.chain(span).chain(stream).collect()
}

/// [`sum_at`], with `partner` (a mirror-symmetric lattice and segments, see
/// [`mirror_partners`]) summed at one target of each pair and mirrored, (u, v, w) → (u, −v, w)
/// (v = 0 on the symmetry plane).
fn sum_mirrored(
    segments: &Segments,
    targets: &[V3],
    partner: Option<&[usize]>,
    opts: &SumOptions,
) -> Vec<V3> {
    let Some(partner) = partner else {
        return sum_at(segments, targets, opts);
    };
    debug_assert_eq!(partner.len(), targets.len());
    let half: Vec<usize> = (0..targets.len()).filter(|&k| partner[k] >= k).collect();
    let pts: Vec<V3> = half.iter().map(|&k| targets[k]).collect();
    let mut out = vec![V3::zeros(); targets.len()];
    for (&k, u) in half.iter().zip(sum_at(segments, &pts, opts)) {
        let q = partner[k];
        if q == k {
            out[k] = V3::new(u.x, 0.0, u.z);
        } else {
            out[k] = u;
            out[q] = V3::new(u.x, -u.y, u.z);
        }
    }
    out
}

fn sum_at(segments: &Segments, targets: &[V3], opts: &SumOptions) -> Vec<V3> {
    let mut out = vec![[0.0; 3]; targets.len()];
    if !segments.is_empty() && !targets.is_empty() {
        induced_velocity_with(segments, &to_points(targets), opts, &mut out);
    }
    out.into_iter().map(|u| V3::new(u[0], u[1], u[2])).collect()
}

/// The wake's segments at step `step` with the case's cores (grown with age if asked), plus,
/// if `bound` is given, the bound edges with the wake's core at age 0.
fn wake_segments(
    wake: &Wake,
    case: &CaseParams,
    step: usize,
    bound: Option<(&Lattice, &[f64])>,
    out: &mut Segments,
) {
    let dt = case.solver.time_step;
    let r0 = match (&case.wake.core_growth, case.wake.core.radius()) {
        (Some(growth), Some(r0)) => {
            wake.segments_with_core_growth(None, growth, r0, step, dt, out);
            Some(r0)
        }
        _ => {
            wake.segments(None, out);
            None
        }
    };
    if let Some((lat, g)) = bound {
        push_bound(lat, g, r0, out);
    }
}

/// Appends the lattice's edges with circulations `g` (zero ones skipped), with the core
/// radius `r0` each if the segments carry radii.
fn push_bound(lat: &Lattice, g: &[f64], r0: Option<f64>, out: &mut Segments) {
    for (e, &(a, b)) in lat.edges.iter().enumerate() {
        if g[e] != 0.0 {
            let (pa, pb) = (lat.vertex[a], lat.vertex[b]);
            out.push([pa.x, pa.y, pa.z], [pb.x, pb.y, pb.z], g[e]);
            if let Some(r0) = r0 {
                out.core_radius.push(r0);
            }
        }
    }
}

/// Runs a case with the UVLM (the seam of [`crate::simulation::simulate`]; same results
/// structure as the lifting line's).
pub fn simulate(
    case: &CaseParams,
    params: &UvlmParams,
    observer: &mut dyn FnMut(Progress),
) -> Result<SimulationResult, SimError> {
    let (kin, cols) = case_kinematics(case)?;
    let (wing, elements) = (kin.wing, kin.elements.clone());
    ParamError::check_positive("solver.time_step", case.solver.time_step)?;
    ParamError::check_positive("flight.speed", case.body.speed)?;
    ParamError::check_positive("gait.frequency", case.gait.frequency)?;
    check_gait(&case.gait)?;
    if params.chordwise_panels < 1 || params.chordwise_panels > MAX_CHORDWISE_PANELS {
        return Err(ParamError::new(
            "aero.chordwise_panels",
            params.chordwise_panels as f64,
            format!("an integer in 1..={MAX_CHORDWISE_PANELS}"),
        )
        .into());
    }
    let (n, m) = (elements.n, params.chordwise_panels);
    let np = cols.gap.len();
    // The active rings (not in a gap column), p-major like the lattice.
    let active: Vec<usize> = (0..m * np).filter(|&k| !cols.gap[k % np]).collect();
    let dt = case.solver.time_step;
    let h = 1e-4 * dt;
    let steps = case.solver.steps;
    let rho = case.aero.density;
    let mirror = case.uses_mirror_symmetry();
    let chords = elements.chords();
    // The rings solved for: every active one, or on a mirror-symmetric case those of the left
    // half, each one's mirror ring (p, np − 1 − i) taking its circulation (module docs,
    // "Symmetric cases").
    let ring_partner = |k: usize| (k / np) * np + (np - 1 - k % np);
    let solved: Vec<usize> = active
        .iter()
        .copied()
        .filter(|&k| !mirror || ring_partner(k) >= k)
        .collect();

    let mut wake = Wake::new(np + 1);
    wake.ring_circulation = RingCirculation::AtShedding;
    // The wake's velocity on the wing with the case's precision (f32 by default: relative
    // error ~1e-7 of each term; the newest row's legs are summed with the bound kernel in f64).
    let wake_opts = SumOptions {
        core: case.wake.core,
        summation: case.wake.summation,
        precision: case.wake.precision,
    };
    let shed_interval = case.wake.shed_interval.max(1);
    // A symmetric case sums the wake's velocity on one half of the wing's targets.
    let partner = mirror.then(|| mirror_partners(m, np));
    // The same pairs among the edge midpoints alone (the bound lattice's sum at the loads).
    let mid_partner: Option<Vec<usize>> = partner
        .as_ref()
        .map(|p| p[m * np..].iter().map(|&q| q - m * np).collect());
    let mut far = FarWakeState::default();
    let bound_core = params
        .bound_core
        .model(case.wing.mean_chord, params.chordwise_panels);
    let bound_opts = SumOptions::direct_f64(bound_core);

    let mut records = Vec::with_capacity(steps + 1);
    let mut snapshots = Vec::new();
    let mut next_snapshot = case.snapshot_steps.iter().peekable();
    let mut g_prev = vec![0.0; m * np];
    let mut lu: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>> = None;
    let mut rel_prev: Vec<V3> = Vec::new();
    let mut ws = WingState::default();
    let mut segs = Segments::default();
    let mut bound_segs = Segments::default();
    let mut final_wing = WingState::default();

    for step in 0..=steps {
        let t = step as f64 * dt;
        kin.evaluate_detail(t, Detail::Full, &mut ws)?;
        let lat = lattice_at(&cols.kin, params, t, dt, h)?;
        if step == 0 {
            // The first row: its ring appears after the first shed (the oldest row's
            // circulation is never used with AtShedding).
            wake.shed(0, lat.trailing_row(), &vec![0.0; np]);
        }

        // Influence matrix: reused while the lattice is the same relative to the body.
        let rel: Vec<V3> = lat.vertex.iter().map(|p| p - ws.body_position).collect();
        let same = rel_prev.len() == rel.len()
            && rel
                .iter()
                .zip(&rel_prev)
                .all(|(a, b)| (a - b).amax() <= 1e-12 * case.wing.span);
        if !same || lu.is_none() {
            let rows = lat.influence_rows(&solved);
            let a = DMatrix::from_fn(solved.len(), solved.len(), |r, j| {
                let (k, q) = (solved[j], ring_partner(solved[j]));
                if mirror && q != k {
                    rows[(r, k)] + rows[(r, q)]
                } else {
                    rows[(r, k)]
                }
            });
            lu = Some(a.lu());
        }
        rel_prev = rel;

        // Wake velocity at the collocation points and the edge midpoints (one sum).
        let mids = lat.midpoints();
        let mut targets = lat.colloc.clone();
        targets.extend_from_slice(&mids);
        // The newest wake row's spanwise edges lie on the trailing ring's rear legs: they are
        // evaluated as part of those legs, with the bound kernel (merged circulation
        // G_TE − G_newest), so that the two cancel exactly in a steady state whatever the
        // cores; the rest of the wake with its own cores.
        wake_segments(&wake, case, step, None, &mut segs);
        let newest = remove_row_edges(&mut segs, wake.row(wake.rows() - 1));
        let mut u_wake = sum_mirrored(&segs, &targets, partner.as_deref(), &wake_opts);
        if step > 0 {
            let mut te = Segments::default();
            let row = lat.trailing_row();
            for i in 0..np {
                let (a, b) = (row[i], row[i + 1]);
                te.push([a.x, a.y, a.z], [b.x, b.y, b.z], -g_prev[(m - 1) * np + i]);
                if let Some(r) = lat.trailing_core_radius(i) {
                    te.core_radius.push(r);
                }
            }
            debug_assert!(newest <= np);
            let u_te = sum_mirrored(&te, &targets, partner.as_deref(), &bound_opts);
            for (u, v) in u_wake.iter_mut().zip(u_te) {
                *u += v;
            }
        }
        let (u_wake_c, u_wake_mid) = u_wake.split_at(m * np);

        let rhs = DVector::from_iterator(
            solved.len(),
            solved
                .iter()
                .map(|&c| -(lat.colloc_vrel[c] + u_wake_c[c]).dot(&lat.normal[c])),
        );
        let g_vec = lu
            .as_ref()
            .and_then(|f| f.solve(&rhs))
            .ok_or(NumericalError::NonFinite {
                quantity: "UVLM influence matrix (singular)",
                step,
                time: t,
                element: 0,
            })?;
        let mut g = vec![0.0; m * np];
        for (&k, &v) in solved.iter().zip(g_vec.iter()) {
            g[k] = v;
            if mirror {
                g[ring_partner(k)] = v;
            }
        }
        if let Some(bad) = g.iter().position(|v| !v.is_finite()) {
            return Err(NumericalError::NonFinite {
                quantity: "UVLM ring circulation",
                step,
                time: t,
                element: bad % np,
            }
            .into());
        }

        // Loads.
        let edge_g = lat.edge_gamma(&g);
        lat.segments(&edge_g, &mut bound_segs);
        let u_bound_mid = sum_mirrored(&bound_segs, &mids, mid_partner.as_deref(), &bound_opts);
        // The trailing rear leg merged with the newest wake ring (G_TE at the last step).
        let mut force_g = edge_g.clone();
        if step > 0 {
            for i in 0..np {
                force_g[lat.spanwise(m, i)] -= g_prev[(m - 1) * np + i];
            }
        }
        let mut force = V3::zeros();
        let mut moment = V3::zeros();
        let mut power = 0.0;
        for (e, &(a, b)) in lat.edges.iter().enumerate() {
            if force_g[e] == 0.0 {
                continue;
            }
            let vrel = (lat.vertex_vrel[a] + lat.vertex_vrel[b]) * 0.5;
            let v = vrel + u_bound_mid[e] + u_wake_mid[e];
            let l = lat.vertex[b] - lat.vertex[a];
            let f = v.cross(&l) * (rho * force_g[e]);
            force += f;
            moment += (mids[e] - ws.body_position).cross(&f);
            power += f.dot(&vrel);
        }
        if step > 0 {
            for &c in &active {
                let f = lat.normal[c] * (rho * (g[c] - g_prev[c]) / dt * lat.area[c]);
                force += f;
                moment += (lat.colloc[c] - ws.body_position).cross(&f);
                power += f.dot(&lat.colloc_vrel[c]);
            }
        }
        power += force.x * case.body.speed;
        // What every column sheds, and per blade element the width-weighted trailing ring.
        let shed: Vec<f64> = g[(m - 1) * np..].to_vec();
        let gamma: Vec<f64> = cols
            .element_panels
            .iter()
            .map(|ps| ps.iter().map(|&(k, w)| w * shed[k]).sum())
            .collect();
        let lift_coefficient = (0..n)
            .map(|i| {
                let u = chordwise_airspeed(
                    &ws.vrel_quarter_chord[i],
                    &ws.e_span[i],
                    case.aero.min_airspeed,
                );
                2.0 * gamma[i] / (u * chords[i])
            })
            .collect();
        if !force.iter().all(|v| v.is_finite()) {
            return Err(NumericalError::NonFinite {
                quantity: "UVLM force",
                step,
                time: t,
                element: 0,
            }
            .into());
        }
        records.push(StepRecord {
            step,
            t,
            phase: ws.phase,
            left: ws.left,
            right: ws.right,
            force,
            moment,
            gamma: gamma.clone(),
            lift_coefficient,
            left_tip: ws.left_tip,
            left_tip_velocity: ws.left_tip_velocity,
            aero_power: power,
        });

        // Wake: move (free), then shed the trailing ring's circulation at t_{s+1}.
        if step < steps {
            // The wake moves on its own step Δt_w = kΔt (module docs, "Wake time step"):
            // at multiples of k, from t_s to t_(s+k); forward Euler (PteraSoftware's) moves
            // every aero step.
            let k_move = match params.wake_step {
                UvlmWakeStep::Euler => 1,
                UvlmWakeStep::CaseIntegrator => shed_interval,
            };
            if case.wake.mode == WakeMode::Free && step.is_multiple_of(k_move) {
                let first_free_row = match case.wake.age_limit {
                    Some(AgeLimit::Freeze { max_age_steps }) => {
                        wake.first_row_shed_at_or_after(step.saturating_sub(max_age_steps))
                    }
                    _ => 0,
                };
                move_wake(
                    &mut wake,
                    case,
                    params,
                    &cols.kin,
                    &lat,
                    &edge_g,
                    (step, k_move, first_free_row, mirror, h),
                    &mut segs,
                    &mut far,
                )?;
            }
            let next = lattice_at(&cols.kin, params, t + dt, dt, h)?;
            wake.shed(step + 1, next.trailing_row(), &shed);
            wake_motion::thin_rows(&mut wake, shed_interval, &mut far);
            wake.drop_aged(case.wake.age_limit, step + 1);
            if let Some(rollup) = &case.wake.rollup
                && wake.roll_up(rollup, (step + 1) as f64 * dt, dt, mirror) > 0
            {
                // The consolidated rows' points moved (crate::wake_step, "Far wake").
                far.clear();
            }
        }
        g_prev = g;
        while next_snapshot.peek().is_some_and(|&&s| s == step) {
            next_snapshot.next();
            snapshots.push(Snapshot {
                step,
                t,
                wing: ws.clone(),
                gamma: gamma.clone(),
                wake: wake.clone(),
                wake_velocity: Vec::new(),
                wing_segments: Some(bound_segs.clone()),
            });
        }
        if step > 0 {
            observer(Progress {
                step,
                steps,
                wake_points: wake.points.len(),
            });
        }
        if step == steps {
            final_wing = ws.clone();
        }
    }
    Ok(SimulationResult {
        elements,
        wing,
        time_step: dt,
        substeps: 1,
        records,
        snapshots,
        final_wing,
        final_wake: wake,
    })
}

/// The UVLM's wake on the lifting line's layout, for the design search's wake structure W
/// (DESIGN.md §9): the columns at the blade-element edges (a morphing wing's wrist columns
/// dropped), each element's ring circulation the width-weighted sum of its panels' (as the
/// per-element Γ of the records), and only the rows shed at multiples of
/// `wake.shed_interval` (the rows the lifting line sheds; the others, among the k newest
/// rows kept by [`simulate`], are merged as the wake merges older ones). `wake` is the [`SimulationResult::final_wake`]
/// of [`simulate`] on `case`.
pub fn element_wake(case: &CaseParams, wake: &Wake) -> Result<Wake, SimError> {
    let (_, cols) = case_kinematics(case)?;
    if wake.columns != cols.gap.len() + 1 {
        return Err(ParamError::new(
            "wake.columns",
            wake.columns as f64,
            format!(
                "{} (the UVLM lattice's columns of this case)",
                cols.gap.len() + 1
            ),
        )
        .into());
    }
    // Element i spans the columns from its first panel's left edge to its last panel's right.
    let mut edge_cols: Vec<usize> = cols.element_panels.iter().map(|p| p[0].0).collect();
    edge_cols.push(
        cols.element_panels
            .last()
            .and_then(|p| p.last())
            .map_or(0, |q| q.0 + 1),
    );
    let k = case.wake.shed_interval.max(1);
    // The k newest rings are one aero step long (module `wake_motion`, "Why k rows deep"):
    // merged here as the wake does once they are older, so every ring spans the lifting
    // line's wake step.
    let mut merged;
    let wake = if k > 1 && wake.rows() >= 3 {
        merged = wake.clone();
        for r in (merged.nodes.len().max(1)..merged.rows() - 1).rev() {
            if !merged.shed_step[r].is_multiple_of(k) {
                wake_motion::merge_row(&mut merged, r);
            }
        }
        &merged
    } else {
        wake
    };
    let mut out = Wake::new(edge_cols.len());
    out.ring_circulation = wake.ring_circulation;
    for r in (0..wake.rows()).filter(|&r| wake.shed_step[r].is_multiple_of(k)) {
        let row: Vec<V3> = edge_cols.iter().map(|&j| wake.row(r)[j]).collect();
        let g = wake.row_circulation(r);
        let gamma: Vec<f64> = cols
            .element_panels
            .iter()
            .map(|ps| ps.iter().map(|&(q, w)| w * g[q]).sum())
            .collect();
        out.shed(wake.shed_step[r], &row, &gamma);
        if let Some(nodes) = wake.nodes.get(r) {
            let mut nodes = nodes.clone();
            nodes.owner = edge_cols.iter().map(|&j| nodes.owner[j]).collect();
            out.nodes.push(nodes);
        }
    }
    Ok(out)
}

/// Moves the free wake over one step (module docs).
#[allow(clippy::too_many_arguments)]
fn move_wake(
    wake: &mut Wake,
    case: &CaseParams,
    params: &UvlmParams,
    kin: &Kinematics,
    lat: &Lattice,
    edge_g: &[f64],
    (step, k, first_free_row, mirror, h): (usize, usize, usize, bool, f64),
    segs: &mut Segments,
    far: &mut FarWakeState,
) -> Result<(), SimError> {
    let dt = case.solver.time_step;
    // The wake step (module docs, "Wake time step").
    let dt_w = k as f64 * dt;
    let limit = 100.0 * (case.body.speed + kin_speed_bound(lat));
    let columns = wake.columns;
    let check = move |u: &[V3]| -> Result<(), NumericalError> {
        for (idx, v) in u.iter().enumerate() {
            if !(v.iter().all(|c| c.is_finite()) && v.norm() <= limit) {
                return Err(NumericalError::Exploded {
                    quantity: "wake point velocity",
                    step,
                    time: step as f64 * dt,
                    element: idx % columns,
                    value: v.norm(),
                    limit,
                });
            }
        }
        Ok(())
    };
    let integrator = match params.wake_step {
        UvlmWakeStep::Euler => None,
        UvlmWakeStep::CaseIntegrator => Some(case.wake.integrator),
    };
    match integrator {
        None | Some(WakeIntegrator::AdamsBashforth2) => {
            wake_segments(wake, case, step, Some((lat, edge_g)), segs);
            let u = wake.induced_velocity(segs, &case.wake, first_free_row, mirror);
            check(&u)?;
            if integrator.is_none() {
                let start = first_free_row.min(wake.rows()) * wake.columns;
                for (q, v) in u.iter().enumerate() {
                    wake.points[start + q] += v * dt_w;
                    wake.previous_velocity[start + q] = Some(*v);
                }
            } else {
                wake.advance(&u, dt_w, first_free_row);
            }
        }
        Some(method) => {
            let t0 = step as f64 * dt;
            let stepper = WakeStepper {
                kin,
                params: &case.wake,
                mirror,
                time_step: dt,
                speed: case.body.speed,
                body_path: None,
            };
            if let Some(split) = stepper.far_split(wake, step, k) {
                let mut stage = |c: f64| {
                    (c != 0.0)
                        .then(|| lattice_at(kin, params, t0 + c * dt_w, dt, h))
                        .transpose()
                };
                wake_motion::step_split(
                    wake,
                    case,
                    split,
                    (step, k, first_free_row, mirror),
                    (lat, edge_g),
                    &mut stage,
                    &check,
                    far,
                )?;
                return Ok(());
            }
            far.clear();
            wake.step_runge_kutta(method, dt_w, first_free_row, None, |w, c| {
                let t = t0 + c * dt_w;
                let stage = if c == 0.0 {
                    None
                } else {
                    Some(lattice_at(kin, params, t, dt, h)?)
                };
                let l = stage.as_ref().unwrap_or(lat);
                let mut s = Segments::default();
                wake_segments(w, case, step, Some((l, edge_g)), &mut s);
                let u = w.induced_velocity(&s, &case.wake, first_free_row, mirror);
                check(&u)?;
                Ok::<_, NumericalError>(u)
            })?;
        }
    }
    Ok(())
}

/// An upper bound on the wing's point speeds relative to the air [m/s] (for the blow-up
/// check of the wake velocity).
fn kin_speed_bound(lat: &Lattice) -> f64 {
    lat.vertex_vrel.iter().fold(0.0_f64, |a, v| a.max(v.norm()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::AeroModel;
    use crate::biot_savart::segment_velocity;

    /// The influence matrix from the scalar reference kernel, edge by edge (the form
    /// [`Lattice::influence`] had before it used the vector kernel).
    fn influence_scalar(lat: &Lattice) -> DMatrix<f64> {
        let nc = lat.m * lat.n;
        let mut a = DMatrix::zeros(nc, nc);
        for p in 0..lat.m {
            for i in 0..lat.n {
                let terms = lat.ring_edges(p, i);
                for c in 0..nc {
                    let x = lat.colloc[c];
                    let mut s = 0.0;
                    for &(e, sign) in &terms {
                        let (va, vb) = lat.edges[e];
                        let (pa, pb) = (lat.vertex[va], lat.vertex[vb]);
                        let u = segment_velocity(
                            [pa.x, pa.y, pa.z],
                            [pb.x, pb.y, pb.z],
                            1.0,
                            [x.x, x.y, x.z],
                            lat.cores[e],
                        );
                        s += sign * V3::new(u[0], u[1], u[2]).dot(&lat.normal[c]);
                    }
                    a[(c, p * lat.n + i)] = s;
                }
            }
        }
        a
    }

    #[test]
    fn phase_span_is_the_shortest_arc_through_every_phase() {
        let d = |x: f64| x.to_radians();
        let deg = |(a, b): (f64, f64)| (a.to_degrees().round(), b.to_degrees().round());
        assert_eq!(
            deg(phase_span(&mut [d(90.0), d(72.0), d(126.0)])),
            (72.0, 126.0)
        );
        // Through 0: 350°, 5°, 20° is the arc 350° → 20°.
        assert_eq!(
            deg(phase_span(&mut [d(5.0), d(350.0), d(20.0)])),
            (350.0, 20.0)
        );
        assert_eq!(deg(phase_span(&mut [d(40.0)])), (40.0, 40.0));
    }

    /// The vector kernel's influence matrix equals the scalar kernel's to 1e-12 of its
    /// largest entry (the kernels' per-interaction agreement, DESIGN.md §6), and it is
    /// bitwise the same on one thread as on the pool's (one task per edge).
    #[test]
    fn influence_matrix_matches_the_scalar_kernel_on_any_thread_count() {
        let case = crate::fixtures::ptera_flap_case(4, 10, 30);
        let AeroModel::Uvlm(params) = case.aero.model else {
            panic!("the PteraSoftware case runs the UVLM");
        };
        let (cols, _) = case_columns(&case).unwrap();
        let dt = case.solver.time_step;
        // A rolled pose (t = T/8), not the symmetric start.
        let t = 0.125 * case.gait.period();
        let lat = lattice_at(&cols.kin, &params, t, dt, 1e-4 * dt).unwrap();
        let a = lat.influence();
        let reference = influence_scalar(&lat);
        let scale = reference.amax();
        let err = (&a - &reference).amax();
        assert!(scale > 0.0 && err <= 1e-12 * scale, "{err} of {scale}");
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| lat.influence());
        assert_eq!(one, a);
    }
}
