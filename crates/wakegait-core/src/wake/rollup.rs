//! Roll-up of the near wake into vortex filaments (DESIGN.md §6, "Which viscosity").
//!
//! At physical viscosity a free vortex *sheet* is Kelvin–Helmholtz unstable (growth ≈
//! γ/(2eσ)), so, as rotorcraft free-wake codes and OpenFAST's OLAF do, the lattice of
//! [`crate::wake`] is kept only up to an age τ_c ([`Rollup::age`]); then each row's trailed
//! vorticity is consolidated into a few vortex nodes.
//!
//! **Runs.** Row r is the meeting line of strips r and r + 1 (ring circulations G_i of
//! [`crate::wake`]); the trailed circulation of a strip at column j (j = 0..=n) is
//! T_j = G_(j−1) − G_j (G_(−1) = G_n = 0), the strength of its streamwise edge (directed from
//! the older row to the newer), and the row's is their mean, t_j = ½(T_j^(r) + T_j^(r+1)) (one
//! strip for the oldest and newest rows). Each half-wing (left: columns 0..n/2, right:
//! n/2+1..=n, the centre column n/2 a node of its own) is cut into maximal runs of columns whose
//! t_j has one sign (a zero joins the run it is in, or the next one); each run becomes one node:
//!
//!   Γ_m = Σ_(j∈m) t_j,   x_m = Σ_(j∈m) t_j x_j / Σ_(j∈m) t_j
//!
//! (its circulation and its circulation-weighted centroid; the plain mean where Σ t_j = 0).
//! The run at the tip is the `tip` vortex, the one next to the centre the `root` vortex, any
//! other an `inner` one; where the sign of dΓ/ds changes (e.g. a tip vortex whose sign
//! changes over the stroke, or a counter-rotating root vortex) the runs, and so the vortices,
//! are separate: opposite circulations never cancel.
//!
//! **Topology (Kelvin).** Consolidation moves every point j of the row onto its node x_m; the
//! lattice's edges and their circulations are unchanged. Spanwise edges inside a node have
//! zero length and are dropped; streamwise edges between the same two nodes of consecutive
//! rows are merged into one filament carrying their sum, and the spanwise edges between two
//! nodes are the shed links. Every point of the lattice balanced before (edge circulations are
//! differences of ring circulations), so every node balances after, and the total circulation
//! is unchanged: exact, not approximate (tested to round-off). The filament between two
//! consolidated rows carries Σ T_j over its columns, T_j the strip's trailed strengths; its
//! core is the shed core grown by its age with its own Γ ([`super::CoreGrowth`]), not the
//! run's spread, which would smear the vortex again.
//!
//! **Impulse.** The linear impulse of a filament system (per unit density) is
//! I = ½ ∫ x × ω dV = ½ Σ_segments Γ (a × b) for straight segments a → b
//! ([`filament_impulse`]). Putting each run at its circulation-weighted centroid keeps the
//! first moment Σ t_j x_j of the row's trailed vorticity along the row; I changes through the
//! two strips' T_j differing from their mean t_j, the shed vorticity inside a run (its edges
//! collapse), and, in a distorted sheet, through Σ T_j b_j × f_j ≠ (Σ T_j) B × F over a run
//! (measured and tested, `tests/rollup.rs`: 2.2 % for a flat wake, 7.0 % for a free wake at
//! δ = 500 consolidated after the fact; 12–21 % at physical viscosity, where the free wake is
//! chaotic).
//!
//! **Mirror symmetry.** With `mirror` the right half is the exact mirror of the left (owner
//! map reflected, positions y → −y, Γ_m → −Γ_m since t_(n−j) = −t_j for a symmetric Γ), so
//! the coincident points of a node keep receiving one velocity under the mirrored sums.

use super::Wake;
use crate::biot_savart::Segments;
use crate::kinematics::V3;

/// Default roll-up age τ_c in gait cycles (case files turn it into [`Rollup::age`]): T/4, the
/// issue's starting point (an e-folding time of the sheet's Kelvin–Helmholtz growth at physical
/// viscosity, DESIGN.md §6).
pub const DEFAULT_ROLLUP_AGE_CYCLES: f64 = 0.25;

/// Whether a case file's free wake (with a vortex core) rolls up by default: yes. Measured
/// (docs/free-wake.md, "Round 6"): at the default constant δ the rolled-up wake converges under
/// halving of Δt_w (nodes of W 0.49/2.6 mm median/p95, Γ 0.8 %, impulse 1.9 % at 40
/// elements) and costs less than the fully free lattice; at the physical δ
/// ([`super::CoreGrowth::bhagwat_leishman`]) it does not converge (nodes 20/113 mm).
pub const DEFAULT_ROLLUP: bool = true;

/// When rows are consolidated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rollup {
    /// Age τ_c \[s\] at which a row's trailed vorticity is consolidated (> 0).
    pub age: f64,
}

/// Which vortex of a half-wing a node is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VortexKind {
    /// The run at the wing tip.
    Tip,
    /// The run next to the centre (the root of the half-wing).
    Root,
    /// Any run between the tip and the root.
    Inner,
    /// The centre column (the two half-wings' common root point).
    Centre,
}

impl VortexKind {
    /// The name used in output files (`tip`, `root`, `inner`, `centre`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Tip => "tip",
            Self::Root => "root",
            Self::Inner => "inner",
            Self::Centre => "centre",
        }
    }
}

/// One vortex node of a consolidated row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VortexNode {
    /// Which vortex it is.
    pub kind: VortexKind,
    /// Trailed circulation of the run, Σ t_j [m²/s] (sign as the wake's streamwise edges).
    pub gamma: f64,
}

/// The consolidation of one row: which node each column went to, and the nodes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RowNodes {
    /// Node index of each column, len columns (n + 1).
    pub owner: Vec<usize>,
    /// The nodes, ordered along the span (left tip first).
    pub nodes: Vec<VortexNode>,
}

impl RowNodes {
    /// Position \[m\] of node `m` in row `r` of `wake` (the position of its columns).
    pub fn position(&self, wake: &Wake, r: usize, m: usize) -> V3 {
        let j = self.owner.iter().position(|&o| o == m).unwrap_or(0);
        wake.row(r)[j]
    }
}

/// A half-wing's runs of one sign of `d`: (columns, Σ d, Σ w·x, Σ w) per run, in the order
/// the columns are given (`w` the centroid weights).
fn runs(
    cols: impl Iterator<Item = usize>,
    d: &[f64],
    w: &[f64],
    pts: &[V3],
) -> Vec<(Vec<usize>, f64, V3, f64)> {
    let mut out: Vec<(Vec<usize>, f64, V3, f64)> = vec![];
    let mut sign = 0.0_f64;
    for j in cols {
        let s = if d[j] > 0.0 {
            1.0
        } else if d[j] < 0.0 {
            -1.0
        } else {
            0.0
        };
        let new_run = out.is_empty() || (s != 0.0 && sign != 0.0 && s != sign);
        if new_run {
            out.push((vec![], 0.0, V3::zeros(), 0.0));
            sign = 0.0;
        }
        if s != 0.0 {
            sign = s;
        }
        let run = out.last_mut().expect("a run was pushed");
        run.0.push(j);
        run.1 += d[j];
        run.2 += pts[j] * w[j];
        run.3 += w[j];
    }
    out
}

/// The consolidation of row `r` of `wake` (see the module docs): the owner map, the nodes and
/// their positions.
pub fn consolidate_row(wake: &Wake, r: usize, mirror: bool) -> (RowNodes, Vec<V3>) {
    let cols = wake.columns;
    let n = cols - 1;
    let centre = n / 2;
    let g = wake.row_circulation(r);
    let pts = wake.row(r);
    let jump = |g: &dyn Fn(usize) -> f64, j: usize| {
        let left = if j >= 1 { g(j - 1) } else { 0.0 };
        let right = if j < n { g(j) } else { 0.0 };
        left - right
    };
    // t_j, the mean trailed strength of the two strips that meet at the row (the strips'
    // edges are what the nodes replace); the row's own jumps d_j where it has no strip.
    let d: Vec<f64> = (0..cols).map(|j| jump(&|i| g[i], j)).collect();
    let rows = wake.rows();
    let strips: Vec<usize> = [r, r + 1]
        .into_iter()
        .filter(|&k| k >= 1 && k < rows)
        .collect();
    let t: Vec<f64> = if strips.is_empty() {
        d.clone()
    } else {
        (0..cols)
            .map(|j| {
                strips
                    .iter()
                    .map(|&k| jump(&|i| wake.ring_gamma(k, i), j))
                    .sum::<f64>()
                    / strips.len() as f64
            })
            .collect()
    };
    let centroid = |run: &(Vec<usize>, f64, V3, f64)| {
        if run.3 != 0.0 {
            run.2 / run.3
        } else {
            run.0.iter().fold(V3::zeros(), |a, &j| a + pts[j]) / run.0.len() as f64
        }
    };
    let kind = |i: usize, count: usize| match i {
        0 => VortexKind::Tip,
        i if i + 1 == count => VortexKind::Root,
        _ => VortexKind::Inner,
    };
    let left = runs(0..centre, &t, &t, pts);
    let mut owner = vec![0; cols];
    let mut nodes = vec![];
    let mut pos = vec![];
    for (i, run) in left.iter().enumerate() {
        for &j in &run.0 {
            owner[j] = nodes.len();
        }
        nodes.push(VortexNode {
            kind: kind(i, left.len()),
            gamma: run.1,
        });
        pos.push(centroid(run));
    }
    owner[centre] = nodes.len();
    nodes.push(VortexNode {
        kind: VortexKind::Centre,
        gamma: t[centre],
    });
    pos.push(pts[centre]);
    if mirror {
        // The right half is the left's mirror image, outermost node last.
        let m_left = left.len();
        for j in centre + 1..cols {
            owner[j] = 2 * m_left - owner[n - j];
        }
        for i in (0..m_left).rev() {
            nodes.push(VortexNode {
                kind: nodes[i].kind,
                gamma: -nodes[i].gamma,
            });
            let p = pos[i];
            pos.push(V3::new(p.x, -p.y, p.z));
        }
    } else {
        // From the right tip inwards, then stored root first (ordered along the span).
        let right = runs((centre + 1..cols).rev(), &t, &t, pts);
        let base = nodes.len();
        let m = right.len();
        for (i, run) in right.iter().enumerate().rev() {
            for &j in &run.0 {
                owner[j] = base + (m - 1 - i);
            }
            nodes.push(VortexNode {
                kind: kind(i, m),
                gamma: run.1,
            });
            pos.push(centroid(run));
        }
    }
    (RowNodes { owner, nodes }, pos)
}

impl Wake {
    /// Number of consolidated rows (the oldest rows, `0..rolled_rows()`).
    pub fn rolled_rows(&self) -> usize {
        self.nodes.len()
    }

    /// The consolidation of row `r`, if it is rolled up.
    pub fn row_nodes(&self, r: usize) -> Option<&RowNodes> {
        self.nodes.get(r)
    }

    /// Consolidates the oldest row that is not yet rolled up (see the module docs): its
    /// points move onto their nodes. Returns false if every row is consolidated.
    pub fn consolidate_next(&mut self, mirror: bool) -> bool {
        let r = self.nodes.len();
        if r >= self.rows() {
            return false;
        }
        let (nodes, pos) = consolidate_row(self, r, mirror);
        let c = self.columns;
        for j in 0..c {
            self.points[r * c + j] = pos[nodes.owner[j]];
            self.previous_velocity[r * c + j] = None;
        }
        self.nodes.push(nodes);
        true
    }

    /// Consolidates every row of age ≥ τ_c at time `time` \[s\] (a row shed at step s has
    /// the age `time − s·time_step`). Returns the number of rows consolidated.
    pub fn roll_up(&mut self, rollup: &Rollup, time: f64, time_step: f64, mirror: bool) -> usize {
        let mut count = 0;
        while let Some(&s) = self.shed_step.get(self.nodes.len()) {
            // A relative slack of 1e-9 steps so a row exactly τ_c old is consolidated.
            if time - s as f64 * time_step < rollup.age - 1e-9 * time_step {
                break;
            }
            self.consolidate_next(mirror);
            count += 1;
        }
        count
    }
}

/// Linear impulse per unit density of straight vortex segments, I/ρ = ½ Σ Γ (a × b) [m⁴/s]
/// (see the module docs; origin independent for a closed system).
pub fn filament_impulse(segments: &Segments) -> V3 {
    let mut sum = V3::zeros();
    for i in 0..segments.len() {
        let (a, b) = (segments.a(i), segments.b(i));
        let a = V3::new(a[0], a[1], a[2]);
        let b = V3::new(b[0], b[1], b[2]);
        sum += a.cross(&b) * segments.gamma[i];
    }
    sum * 0.5
}

/// One consolidated vortex node of the last full cycle (the rows of `wake_vortices.csv`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WakeVortex {
    /// Step at which its row was shed.
    pub shed_step: usize,
    /// Index of the node in its row (ordered along the span).
    pub vortex: usize,
    /// Which vortex it is.
    pub kind: VortexKind,
    /// Position relative to the body origin at the end of the run \[m\] (as W's points).
    pub position: V3,
    /// Trailed circulation Γ_m [m²/s].
    pub gamma: f64,
    /// Core radius \[m\]: the initial core grown by its age with its Γ (no strain factor),
    /// σ0 where there is no growth; 0 for a wake without a core.
    pub core_radius: f64,
}

/// The vortex nodes of the rolled-up rows shed during the last `steps_per_cycle` steps (the
/// rows of [`crate::wake::WakeStructure::from_wake`]), at time `time` \[s\] (aero step
/// `time_step`), positions relative to `body_position`.
pub fn last_cycle_vortices(
    wake: &Wake,
    params: &super::WakeParams,
    body_position: &V3,
    steps_per_cycle: usize,
    time: f64,
    time_step: f64,
) -> Vec<WakeVortex> {
    let last = wake.shed_step.last().copied().unwrap_or(0);
    let first = wake
        .shed_step
        .partition_point(|&s| s + steps_per_cycle <= last);
    let r0 = params.core.radius().unwrap_or(0.0);
    let mut out = vec![];
    for r in first..wake.rolled_rows() {
        let nodes = &wake.nodes[r];
        let age = time - wake.shed_step[r] as f64 * time_step;
        for (m, node) in nodes.nodes.iter().enumerate() {
            let core_radius = match (&params.core_growth, params.core.radius()) {
                (Some(g), Some(r0)) => g.radius(r0, age, node.gamma),
                _ => r0,
            };
            out.push(WakeVortex {
                shed_step: wake.shed_step[r],
                vortex: m,
                kind: node.kind,
                position: nodes.position(wake, r, m) - body_position,
                gamma: node.gamma,
                core_radius,
            });
        }
    }
    out
}

/// One pair of matched vortex nodes of two runs of a case (see [`matched_nodes`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodePair {
    /// Shedding step of the matched rows.
    pub shed_step: usize,
    /// Which vortex the two nodes are.
    pub kind: VortexKind,
    /// Distance between the nodes \[m\].
    pub distance: f64,
    /// Their trailed circulations Γ_m [m²/s] (self's, other's).
    pub gamma: (f64, f64),
}

/// The vortex nodes of `a` and `b` (two runs of one case, e.g. at two time steps) matched for
/// a convergence study: rows shed at the same step and rolled up in both, from `since_step`
/// on; nodes by kind in their order along the span. A row pair whose node kinds differ (a run
/// split differently) is not matched and counted in the second value returned.
pub fn matched_nodes(a: &Wake, b: &Wake, since_step: usize) -> (Vec<NodePair>, usize) {
    let mut out = vec![];
    let mut unmatched = 0;
    for r in a.first_row_shed_at_or_after(since_step)..a.rolled_rows() {
        let step = a.shed_step[r];
        let Ok(q) = b.shed_step.binary_search(&step) else {
            continue;
        };
        let (Some(na), Some(nb)) = (a.row_nodes(r), b.row_nodes(q)) else {
            continue;
        };
        let kinds = |n: &RowNodes| n.nodes.iter().map(|v| v.kind).collect::<Vec<_>>();
        if kinds(na) != kinds(nb) {
            unmatched += 1;
            continue;
        }
        for (m, (va, vb)) in na.nodes.iter().zip(&nb.nodes).enumerate() {
            out.push(NodePair {
                shed_step: step,
                kind: va.kind,
                distance: (na.position(a, r, m) - nb.position(b, q, m)).norm(),
                gamma: (va.gamma, vb.gamma),
            });
        }
    }
    (out, unmatched)
}

/// Linear impulse per unit density [m⁴/s] of the rows of `wake` shed in `steps` (aero steps,
/// half-open), as a closed ring system of their own: the strips between those rows, rolled-up
/// filaments included ([`filament_impulse`] of [`Wake::sub_rows`]).
pub fn rows_impulse(wake: &Wake, steps: std::ops::Range<usize>) -> V3 {
    let a = wake.first_row_shed_at_or_after(steps.start);
    let b = wake.first_row_shed_at_or_after(steps.end).max(a);
    let mut segs = Segments::default();
    wake.sub_rows(a..b).segments(None, &mut segs);
    filament_impulse(&segs)
}

/// The rolled-up filaments of `wake` at time `time` \[s\] (aero step `time_step`): the
/// segments of the consolidated rows (the shed links on them and the filaments between them,
/// row groups `0..rolled_rows()` of [`Wake::segments_at_time_in`]) with their circulations and,
/// in `core_radius`, the cores the wake's velocity uses (grown with age when `params` grows
/// them; empty without a core growth law). Empty when no row is rolled up.
pub fn filament_segments(
    wake: &Wake,
    params: &super::WakeParams,
    time: f64,
    time_step: f64,
    out: &mut Segments,
) {
    out.clear();
    let groups = 0..wake.rolled_rows();
    if groups.is_empty() {
        return;
    }
    let growth = match (&params.core_growth, params.core.radius()) {
        (Some(g), Some(r0)) => Some((g, r0, time, time_step)),
        _ => None,
    };
    wake.lattice_segments_aged(None, growth, groups, out);
}

/// One vortex of a rolled-up wake matched between two runs (see [`matched_vortices`]): the
/// nodes of one kind, side and sign over consecutive rolled-up rows (e.g. the tip vortex of
/// one half-stroke).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VortexPair {
    /// Which vortex.
    pub kind: VortexKind,
    /// Sign of its circulation (±1).
    pub sign: f64,
    /// Shedding steps of its first and last row.
    pub steps: (usize, usize),
    /// Number of rows (nodes) it spans.
    pub rows: usize,
    /// Its |Γ|-weighted centroids in the two runs \[m\].
    pub centroid: (V3, V3),
    /// Its mean circulation Σ Γ_m / rows in the two runs [m²/s].
    pub gamma: (f64, f64),
}

/// The vortices of the rolled-up rows of `a` shed in `steps` (half-open), each matched with
/// the same rows and nodes of `b` (rows by shedding step, nodes by index where the two rows'
/// node kinds agree; other rows are left out of both): a vortex is a maximal run of
/// consecutive rolled-up rows whose node of one kind, side (left of the centre node or right)
/// and rank among that side's nodes of its kind has one sign of Γ_m. Its centroid is
/// Σ|Γ_m| x_m / Σ|Γ_m| (the peers' circulation-weighted vortex centroid; FLOWVPM's
/// convergence measure), its circulation the mean Γ_m.
pub fn matched_vortices(a: &Wake, b: &Wake, steps: std::ops::Range<usize>) -> Vec<VortexPair> {
    type Key = (usize, bool, usize, bool); // (kind, right side, rank, positive)
    let kind_id = |k: VortexKind| k as usize;
    let mut open: Vec<(Key, usize)> = vec![]; // key → index into `acc`, rows of the last row
    // (key, first step, last step, rows, Σ|Γ|x a, Σ|Γ|x b, Σ|Γ| a, Σ|Γ| b, ΣΓ a, ΣΓ b)
    type Acc = (Key, usize, usize, usize, V3, V3, f64, f64, f64, f64);
    let mut acc: Vec<Acc> = vec![];
    let first = a.first_row_shed_at_or_after(steps.start);
    for r in first..a.rolled_rows() {
        let step = a.shed_step[r];
        if step >= steps.end {
            break;
        }
        let matched = b.shed_step.binary_search(&step).ok().and_then(|q| {
            let (na, nb) = (a.row_nodes(r)?, b.row_nodes(q)?);
            let same = na.nodes.len() == nb.nodes.len()
                && na
                    .nodes
                    .iter()
                    .zip(&nb.nodes)
                    .all(|(x, y)| x.kind == y.kind);
            same.then_some((q, na, nb))
        });
        let Some((q, na, nb)) = matched else {
            open.clear();
            continue;
        };
        let centre = na
            .nodes
            .iter()
            .position(|v| v.kind == VortexKind::Centre)
            .unwrap_or(na.nodes.len());
        let mut now: Vec<(Key, usize)> = vec![];
        let mut rank = std::collections::HashMap::new();
        for (m, (va, vb)) in na.nodes.iter().zip(&nb.nodes).enumerate() {
            if va.kind == VortexKind::Centre || va.gamma == 0.0 {
                continue;
            }
            let right = m > centre;
            let counter = rank.entry((kind_id(va.kind), right)).or_insert(0usize);
            let key: Key = (kind_id(va.kind), right, *counter, va.gamma > 0.0);
            *counter += 1;
            let (xa, xb) = (na.position(a, r, m), nb.position(b, q, m));
            let i = match open.iter().find(|(k, _)| *k == key) {
                Some(&(_, i)) => i,
                None => {
                    acc.push((
                        key,
                        step,
                        step,
                        0,
                        V3::zeros(),
                        V3::zeros(),
                        0.0,
                        0.0,
                        0.0,
                        0.0,
                    ));
                    acc.len() - 1
                }
            };
            let e = &mut acc[i];
            e.2 = step;
            e.3 += 1;
            e.4 += xa * va.gamma.abs();
            e.5 += xb * va.gamma.abs();
            e.6 += va.gamma.abs();
            e.7 += vb.gamma.abs();
            e.8 += va.gamma;
            e.9 += vb.gamma;
            now.push((key, i));
        }
        open = now;
    }
    let kinds = [
        VortexKind::Tip,
        VortexKind::Root,
        VortexKind::Inner,
        VortexKind::Centre,
    ];
    acc.into_iter()
        .map(|(key, s0, s1, rows, xa, xb, wa, _wb, ga, gb)| VortexPair {
            kind: kinds[key.0],
            sign: if key.3 { 1.0 } else { -1.0 },
            steps: (s0, s1),
            rows,
            // One weight (a's) for both, so the two centroids are of the same nodes.
            centroid: (xa / wa, xb / wa),
            gamma: (ga / rows as f64, gb / rows as f64),
        })
        .collect()
}
