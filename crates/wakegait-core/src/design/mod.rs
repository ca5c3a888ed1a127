//! Gait design: the design space, the wake-matching cost, target resampling, the bat reference
//! gait and the derivative-free searches (DESIGN.md §9).
//!
//! # Design vector
//! `d = (d_1 … d_k)`, each variable with box bounds `[lower, upper]`, kept in the canonical
//! order of [`DesignVariable::all`] and in *interface units* (metres for the chord, degrees for
//! angles, a bare factor for the linkage scale) so that logs and reports read directly:
//! - `proximal_chord` c_p \[m\] and `distal_sweep_deg` Λ_d \[deg\]: the paper's design space
//!   (DESIGN.md §3; the tip chord c_t follows from the mean-chord constraint);
//! - `<shape>_<coefficient>_deg` for the shape variables humerus, radius, sweep and pitch with
//!   the coefficients `mean`, `amplitude` and `phase` of the output function (DESIGN.md §4).
//!   Writing the fundamental as `a_1 cos φ + b_1 sin φ = A cos(φ − φ_0)` (A = hypot(a_1, b_1),
//!   φ_0 = atan2(b_1, a_1)), a new amplitude A′ scales *every* harmonic by A′/A and a new phase
//!   φ_0′ delays the whole oscillating part by Δ = φ_0′ − φ_0, i.e. q(φ) → q(φ − Δ) (harmonic m
//!   is rotated by mΔ), so the waveform's shape is kept. A series without a fundamental
//!   (A = 0) gets `A′ cos(φ − φ_0′)` added. Both wings are changed alike (symmetric design).
//! - `linkage_scale` [-]: every link length and ground pivot of the published Kinetic Sculpture
//!   linkage except the crank scaled by this factor (the same rule as the case-file key
//!   `gait.linkage_scale`; see `LinkageParams::scaled`).
//!
//! Infeasible designs are rejected with a reason, never clipped and never a panic: a tip chord
//! `c_t ≤ 0` (the error of [`Wing::new`]) and a linkage that does not close over the cycle
//! (checked at 360 crank angles before simulating, and again by the simulation itself).
//!
//! # Cost
//! With the wake structure W(d) (rows = shedding steps of the last cycle, columns = span
//! stations, positions relative to the body at the end of the run; [`WakeStructure`]) and a
//! target W_d on the same layout,
//!
//! ```text
//! J(d) = (1/N) Σ_p |W_p(d) − W_d,p|²   \[m²\],   RMS = √J   (reported in mm)
//! ```
//!
//! over all N = rows × columns points (DESIGN.md §9). Where both wakes carry ring
//! circulations, their RMS difference is reported as a diagnostic; it is not part of J.
//! Note that with a prescribed wake, W is the trailing-edge path itself, so J measures
//! kinematics and planform only; a free wake adds the roll-up caused by the circulation.
//!
//! # Resampling rule (targets with another layout)
//! A target with R_t rows and C_t columns is interpolated onto the simulated layout (R rows,
//! C columns) bilinearly in *cycle phase* and *span fraction*:
//! - row r of a layout with R rows was shed at the cycle fraction `(r + 1)/R` (rows equally
//!   spaced in phase over one cycle, the newest row shed at the end of the cycle); target rows
//!   are interpolated linearly in that fraction, and extrapolated linearly from the first two
//!   target rows for the few simulated rows shed before the first target row;
//! - column j of the simulated layout sits at the span fraction η_j = 2 s_j / L of its element
//!   edge (η = −1 right tip, +1 left tip: the cosine-spaced element edges of DESIGN.md §3 with
//!   the edges nearest to the wing roots moved onto them, [`crate::geometry::edge_stations`]);
//!   target columns sit at the same cosine rule ([`ColumnSpacing::Cosine`], what the program
//!   writes) or at equally spaced span fractions ([`ColumnSpacing::Uniform`], typical of
//!   external data), ordered right tip to left tip;
//! - ring circulations are interpolated the same way at the rings' mid-edge span fractions;
//!   a ring is left without circulation if any of its target neighbours has none.
//!
//! The program's own wake at another resolution (steps per cycle, elements) therefore maps to
//! the simulated layout with an interpolation error of second order in the spacings (first
//! order at the wrist kink of the trailing edge).
//!
//! # Searches
//! All searches work in the unit cube `u = (d − lower)/(upper − lower)` and map back to
//! interface units for evaluation; results are identical for any number of threads.
//! - [`Method::Grid`]: a full factorial sweep, `points[i]` equally spaced values per variable
//!   including both bounds, first variable fastest; one parallel batch.
//! - [`Method::NelderMead`]: Nelder & Mead (1965) with the dimension-adaptive coefficients of
//!   Gao & Han (2012, Comput. Optim. Appl. 51:259) — α = 1, β = 1 + 2/n, γ = 0.75 − 1/(2n),
//!   δ = 1 − 1/n (the classical 1, 2, ½, ½ for n = 2). Bounds by projection: every trial point
//!   is clamped onto the box (as scipy's bounded Nelder–Mead does). Written here rather than
//!   taken from `argmin` because argmin's Nelder–Mead has no bounds (a sigmoid or sine
//!   transform would make bound optima unreachable and distort the simplex), evaluates one
//!   point at a time, and cannot replay a log of known evaluations. Each iteration evaluates
//!   the reflection and the expansion point together as one parallel batch (the expansion is
//!   wasted when the reflection is not the new best: fewer wall-clock rounds for a few more
//!   evaluations); contractions and shrinks follow the classical rules, shrinks in parallel.
//!   Converged when the simplex fits in a cube of side `x_tolerance` (unit coordinates) and
//!   its costs spread less than `cost_tolerance_m2`; then restarted from the best vertex with
//!   half the previous initial step, up to `restarts` times, while a restart still improves.
//! - [`Method::CmaEs`]: the (μ/μ_w, λ)-CMA-ES with the default strategy parameters of
//!   Hansen (2016, "The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772, Table 1):
//!   λ = 4 + ⌊3 ln n⌋, μ = ⌊λ/2⌋, log weights, cumulation c_σ, c_c, rank-one c_1, rank-μ c_μ,
//!   damping d_σ, h_σ stall of p_c. Seeded ([`SplitMix64`] + Box–Muller), so a run is
//!   reproducible. Bounds: a candidate outside the box is resampled up to 10 times, then
//!   clamped; the update uses the point actually evaluated. One generation = one parallel
//!   batch. Converged when σ · max √eig(C) < `x_tolerance`.
//!
//! Infeasible or failed evaluations rank last (cost +∞). Every evaluation goes through one
//! memo keyed by the bit pattern of d: a point already known (from `known`, e.g. a resumed
//! log, or earlier in the run) is never evaluated again, and `max_evaluations` counts distinct
//! points, so a resumed search replays the same decisions and ends with the same result.
//!
//! # Bat reference (DESIGN.md §9)
//! [`BatReference`] holds the bat numbers with their sources and scales them to the robot's
//! flight condition by matching the Strouhal number St = f A / U (A = peak-to-peak tip
//! excursion); see its documentation for every number and its reasoning.

//!
//! Layout: [`space`] (variables, bounds, applying d to a case), [`cost`] (J and resampling),
//! [`mod@objective`] (apply → simulate → W → match: the one objective), [`bat`] (the bat reference), [`mod@search`] (options, results, the memoized evaluator, grid),
//! `nelder_mead_method` and `cma_es_method` (the two optimizers).

use std::collections::{HashMap, HashSet};
use std::f64::consts::PI;
use std::time::Instant;

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rayon::prelude::*;

use crate::biot_savart::SplitMix64;
use crate::geometry::{BladeElements, Planform, Wing};
use crate::kinematics::{FourierSeries, Kinematics, Morphing, ShapeFunctions};
use crate::linkage::LinkageParams;
use crate::simulation::CaseParams;
use crate::wake::WakeStructure;
use crate::{NumericalError, ParamError};

pub mod bat;
mod cma_es_method;
pub mod cost;
mod nelder_mead_method;
pub mod objective;
pub mod search;
pub mod space;

pub use bat::*;
use cma_es_method::*;
pub use cost::*;
use nelder_mead_method::*;
pub use objective::*;
pub use search::*;
pub use space::*;
