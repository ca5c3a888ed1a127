//! Evaluation: velocity scale, target batches, acceptance test and the traversal (see the
//! parent module for the criterion and the accuracy contract).

use super::build::{
    M2L_TRUNC_SHARE, N_SAMPLE, Node, REG_BUDGET, ROUND0_STRIDE, Reg, TRUNC_BUDGET, Tree, dist2,
    norm,
};
use super::dual::{LocalTables, M2lScratch, l2p};
use super::far::far_field;
use super::tables::Tables;
use super::{FOUR_PI, TreecodeStats};
use crate::biot_savart::{LANES, Points, TargetLanes};
use std::ops::Range;

impl Tree {
    /// Lower bound of max |u_direct| over the targets: the exact (direct) maximum over an
    /// evenly spaced sample of [`N_SAMPLE`] targets \[m/s\].
    fn velocity_scale(&self, targets: &Points) -> f64 {
        let m = targets.len();
        let ns = m.min(N_SAMPLE);
        let all = 0..self.prep.len();
        let mut umax: f64 = 0.0;
        let mut j = 0;
        while j < ns {
            let mut p = [[0.0; LANES]; 3];
            let cnt = (ns - j).min(LANES);
            for l in 0..LANES {
                let t = ((j + l.min(cnt - 1)) * m) / ns;
                p[0][l] = targets.x[t];
                p[1][l] = targets.y[t];
                p[2][l] = targets.z[t];
            }
            let mut acc = [[0.0; LANES]; 3];
            self.prep
                .accumulate(std::slice::from_ref(&all), &p, &mut acc);
            for l in 0..cnt {
                let u = (acc[0][l].powi(2) + acc[1][l].powi(2) + acc[2][l].powi(2)).sqrt();
                if u.is_finite() {
                    umax = umax.max(u);
                }
            }
            j += cnt;
        }
        umax
    }

    pub(super) fn evaluate(&self, targets: &Points, out: &mut [[f64; 3]]) -> TreecodeStats {
        targets.assert_consistent();
        assert_eq!(
            out.len(),
            targets.len(),
            "out must have one entry per target"
        );
        let mut stats = TreecodeStats {
            order: self.tables.p,
            theta: self.theta,
            nodes: self.nodes.len(),
            ..TreecodeStats::default()
        };
        if targets.is_empty() {
            return stats;
        }
        // Two deterministic rounds: every ROUND0_STRIDE-th batch (spread over the targets, as
        // batches are in spatial order) with the sampled scale, then the others with the scale
        // raised to what round 0 found: max |u_direct| ≥ |u_tree| / (1 + tolerance).
        let batches = target_batches(targets);
        let sampled = self.velocity_scale(targets);
        let eps_of = |u_ref: f64| {
            let scale = self.tolerance * u_ref;
            (TRUNC_BUDGET * scale, REG_BUDGET * scale)
        };
        let (ids0, ids1): (Vec<usize>, Vec<usize>) =
            (0..batches.len()).partition(|i| i % ROUND0_STRIDE == 0);
        let mut first = vec![([[0.0; LANES]; 3], 0, 0); ids0.len()];
        let mut n_m2l = self.evaluate_dual(targets, &batches, &ids0, eps_of(sampled), &mut first);
        let mut u_ref = sampled;
        for (&bi, (acc, _, _)) in ids0.iter().zip(&first) {
            for l in 0..batches[bi].idx.len() {
                let u = (acc[0][l].powi(2) + acc[1][l].powi(2) + acc[2][l].powi(2)).sqrt();
                if u.is_finite() {
                    u_ref = u_ref.max(u / (1.0 + self.tolerance));
                }
            }
        }
        stats.velocity_scale = u_ref;
        let mut second = vec![([[0.0; LANES]; 3], 0, 0); ids1.len()];
        n_m2l += self.evaluate_dual(targets, &batches, &ids1, eps_of(u_ref), &mut second);
        stats.local_expansions = n_m2l;
        for (&bi, (acc, n_far, n_near)) in ids0.iter().zip(&first).chain(ids1.iter().zip(&second)) {
            let b = &batches[bi];
            for (l, &t) in b.idx.iter().enumerate() {
                out[t] = [acc[0][l], acc[1][l], acc[2][l]];
            }
            stats.far_evaluations += n_far * b.idx.len();
            stats.near_interactions += n_near * b.idx.len();
        }
        stats
    }

    /// How node `node` enters batch `b`: [`Use::Local`] if [`Tree::accept_local`] accepts it
    /// about the batch centre, else [`Use::Point`] if the point-evaluation test accepts it,
    /// else [`Use::Open`] (the regularization test is the same for both, done once).
    ///
    /// Point-evaluation test of node `node` for batch `b` with absolute error budget `eps` \[m/s\]:
    /// * r_n ≤ θ·D_c, D_c = |c_n − c_b| − r_b (every target at least r_n/θ from the centre);
    /// * truncation estimate S (p+2) θ_e^{p+1} / (4π D_c² (1 − θ_e)²) ≤ eps, θ_e = r_n/D_c,
    ///   S = Σ|Γ|ℓ (Legendre bound of the remainder of the degree-p expansion of ∇(1/r));
    /// * regularization bound S · sup_{ρ≥ρ_min} ρ(1 − g(ρ)) / (4π D³) ≤ eps, D = D_c − r_n,
    ///   with ρ_min a lower bound of the distance from a target to a segment line (the larger of
    ///   the direction-cone and the line-offset bounds of the module docs).
    fn classify(&self, node: &Node, b: &Batch, eps: (f64, f64)) -> Use {
        let w = [
            b.center[0] - node.center[0],
            b.center[1] - node.center[1],
            b.center[2] - node.center[2],
        ];
        let d = norm(w);
        let rw = node.radius + b.radius;
        let dc = d - b.radius;
        let found = if rw <= self.theta * d
            && self.truncation_ok(node.strength, rw / d, d, M2L_TRUNC_SHARE * eps.0)
        {
            Use::Local
        } else if node.radius <= self.theta * dc
            && self.truncation_ok(node.strength, node.radius / dc, dc, eps.0)
        {
            Use::Point
        } else {
            return Use::Open;
        };
        if self.regularization_ok(node, w, b.radius, eps.1) {
            found
        } else {
            Use::Open
        }
    }

    /// Acceptance of node `node` for a local expansion about `center` valid in the ball of
    /// radius `radius` (M2L, see the module docs): the same tests as the point evaluation ([`Tree::classify`]) with the
    /// truncation of the degree-p Taylor polynomial in w = y − d, |w| ≤ r_n + r_T at distance
    /// |c_T − c_n|: θ_m = (r_n + r_T)/|c_T − c_n| ≤ θ and
    /// S (p+2) θ_m^{p+1} / (4π |c_T − c_n|² (1 − θ_m)²) ≤ eps.
    pub(super) fn accept_local(
        &self,
        node: &Node,
        center: [f64; 3],
        radius: f64,
        eps: (f64, f64),
    ) -> bool {
        let w = [
            center[0] - node.center[0],
            center[1] - node.center[1],
            center[2] - node.center[2],
        ];
        let d = norm(w);
        let rw = node.radius + radius;
        if !(rw <= self.theta * d) {
            return false;
        }
        self.truncation_ok(node.strength, rw / d, d, M2L_TRUNC_SHARE * eps.0)
            && self.regularization_ok(node, w, radius, eps.1)
    }

    /// Truncation estimate S (p+2) θ^{p+1} / (4π D² (1 − θ)²) ≤ eps.
    fn truncation_ok(&self, s: f64, te: f64, dc: f64, eps: f64) -> bool {
        let p = self.tables.p as i32;
        let trunc =
            s * f64::from(p + 2) * te.powi(p + 1) / (FOUR_PI * dc * dc * (1.0 - te).powi(2));
        trunc <= eps
    }

    /// Regularization bound for targets in the ball (c_n + w, `radius`) (see [`Tree::classify`]).
    fn regularization_ok(&self, node: &Node, w: [f64; 3], radius: f64, eps_r: f64) -> bool {
        let d = norm(w);
        let dc = d - radius;
        let s = node.strength;
        if let Reg::None = self.reg {
            return true;
        }
        let dmin = dc - node.radius;
        let scale = s / (FOUR_PI * dmin * dmin * dmin);
        // Cheap test first: the bound without any direction information.
        if scale * self.reg_sup <= eps_r {
            return true;
        }
        if node.cos_beta <= 0.0 || !(d > 0.0) {
            return false;
        }
        // (a) ρ_min from the cone: sin(φ − (β + γ)) by angle-sum identities, sin γ = r/d.
        let wa = (w[0] * node.axis[0] + w[1] * node.axis[1] + w[2] * node.axis[2]).abs();
        let cphi = (wa / d).min(1.0);
        let sphi = (1.0 - cphi * cphi).max(0.0).sqrt();
        let (cb, sb) = (node.cos_beta, node.sin_beta);
        let sg = (radius / d).min(1.0);
        let cg = (1.0 - sg * sg).max(0.0).sqrt();
        let cbg = cb * cg - sb * sg;
        let rho_cone = if cbg > 0.0 {
            let sbg = sb * cg + cb * sg;
            let sin_ang = (sphi * cbg - cphi * sbg).max(0.0);
            (dc * sin_ang - node.radius).max(0.0)
        } else {
            0.0
        };
        // (b) ρ_min from the lines' offsets: every line passes within r_⊥ of the axis through
        // c_n and is within β of it, so ρ ≥ |w_⊥| − r − r_⊥ − 2 sin(β/2) (|w| + r + r_n).
        let w_perp = (d * d - wa * wa).max(0.0).sqrt();
        let tilt = (2.0 * (1.0 - cb)).max(0.0).sqrt();
        let rho_perp = w_perp - radius - node.perp_radius - tilt * (d + radius + node.radius);
        let rho_min = rho_cone.max(rho_perp);
        if !(rho_min > 0.0) {
            return false;
        }
        scale * self.reg.bound(rho_min) <= eps_r
    }

    /// Velocity at the batch `b`: the source nodes `start` and their descendants, as a local
    /// expansion about the batch centre (M2L, added to the inherited `local`, if any) where
    /// [`Tree::accept_local`] allows, else as point evaluations of their expansions where
    /// the point-evaluation test allows ([`Tree::classify`]), else opened, down to direct sums over leaves. Returns the
    /// batch result and the number of M2L translations.
    pub(super) fn evaluate_batch(
        &self,
        targets: &Points,
        b: &Batch,
        start: &[usize],
        local: Option<&[[f64; 3]]>,
        eps: (f64, f64),
        scratch: &mut Scratch,
    ) -> ((TargetLanes, usize, usize), usize) {
        let mut p = [[0.0; LANES]; 3];
        for l in 0..LANES {
            let t = b.idx[l.min(b.idx.len() - 1)];
            p[0][l] = targets.x[t];
            p[1][l] = targets.y[t];
            p[2][l] = targets.z[t];
        }
        let mut acc = [[0.0; LANES]; 3];
        scratch.far.clear();
        scratch.near.clear();
        scratch.local_nodes.clear();
        scratch.stack.clear();
        scratch.stack.extend(start.iter().rev());
        while let Some(ni) = scratch.stack.pop() {
            let node = &self.nodes[ni];
            let how = self.classify(node, b, eps);
            if let Use::Local = how {
                scratch.local_nodes.push(ni);
            } else if let Use::Point = how {
                scratch.far.push(ni);
            } else if let Some([c0, c1]) = node.children {
                scratch.stack.push(c1);
                scratch.stack.push(c0);
            } else {
                match scratch.near.last_mut() {
                    Some(last) if last.end == node.range.start => last.end = node.range.end,
                    _ => scratch.near.push(node.range.clone()),
                }
            }
        }
        let n_m2l = scratch.local_nodes.len();
        if n_m2l > 0 {
            let mut l = match local {
                Some(l) => l.to_vec(),
                None => vec![[0.0; 3]; self.tables.n_m],
            };
            let lt = &scratch.lt;
            self.m2l(lt, &scratch.local_nodes, b.center, &mut l, &mut scratch.m2l);
            l2p(&self.tables, &l, b.center, &p, &mut acc);
        } else if let Some(local) = local {
            l2p(&self.tables, local, b.center, &p, &mut acc);
        }
        let n_far = scratch.far.len();
        let n_near = scratch.near.iter().map(|r| r.len()).sum::<usize>();
        far_field(self, &scratch.far, &p, &mut acc, &mut scratch.a);
        match &self.prep32 {
            Some(p32) => p32.accumulate(&scratch.near, &p, &mut acc),
            None => self.prep.accumulate(&scratch.near, &p, &mut acc),
        }
        ((acc, n_far, n_near), n_m2l)
    }
}

/// How a source node enters a batch's velocity.
enum Use {
    /// Translated into the batch's local expansion (M2L).
    Local,
    /// Its expansion evaluated at the batch's targets.
    Point,
    /// Opened (children, or direct sum for a leaf).
    Open,
}

/// A batch of up to [`LANES`] targets.
pub(super) struct Batch {
    pub(super) idx: Vec<usize>,
    pub(super) center: [f64; 3],
    pub(super) radius: f64,
}

/// Groups the targets spatially (median bisection into runs of [`LANES`]).
fn target_batches(targets: &Points) -> Vec<Batch> {
    let n = targets.len();
    let pt = |i: usize| targets.get(i);
    let mut order: Vec<usize> = (0..n).collect();
    let mut leaves = Vec::new();
    let mut stack = vec![(0usize, n)];
    while let Some((s, e)) = stack.pop() {
        let m = e - s;
        if m <= LANES {
            leaves.push((s, e));
            continue;
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for &i in &order[s..e] {
            let q = pt(i);
            for d in 0..3 {
                lo[d] = lo[d].min(q[d]);
                hi[d] = hi[d].max(q[d]);
            }
        }
        let mut axis = 0;
        for d in 1..3 {
            if hi[d] - lo[d] > hi[axis] - lo[axis] {
                axis = d;
            }
        }
        // Split at a multiple of LANES so that batches are full.
        let h = (m / 2).div_ceil(LANES) * LANES;
        let h = h.min(m - 1);
        order[s..e].select_nth_unstable_by(h, |&i, &j| pt(i)[axis].total_cmp(&pt(j)[axis]));
        stack.push((s + h, e));
        stack.push((s, s + h));
    }
    leaves.sort_unstable();
    leaves
        .into_iter()
        .map(|(s, e)| {
            let idx = order[s..e].to_vec();
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for &i in &idx {
                let q = pt(i);
                for d in 0..3 {
                    lo[d] = lo[d].min(q[d]);
                    hi[d] = hi[d].max(q[d]);
                }
            }
            let c = [
                0.5 * (lo[0] + hi[0]),
                0.5 * (lo[1] + hi[1]),
                0.5 * (lo[2] + hi[2]),
            ];
            let r = idx
                .iter()
                .map(|&i| dist2(pt(i), c))
                .fold(0.0, f64::max)
                .sqrt();
            Batch {
                idx,
                center: c,
                radius: r,
            }
        })
        .collect()
}

/// Per-thread scratch space of the traversal.
pub(super) struct Scratch {
    /// Taylor coefficients aₖ for the 8 lanes, n_a + 1 rows (the last is zero).
    pub(super) a: Vec<[f64; LANES]>,
    far: Vec<usize>,
    near: Vec<Range<usize>>,
    stack: Vec<usize>,
    /// Source nodes accepted for a local expansion at the batch.
    local_nodes: Vec<usize>,
    pub(super) m2l: M2lScratch,
    /// Index tables of the local expansions.
    pub(super) lt: LocalTables,
}

impl Scratch {
    pub(super) fn new(t: &Tables) -> Self {
        Self {
            a: vec![[0.0; LANES]; t.n_a + 1],
            far: Vec::new(),
            near: Vec::new(),
            stack: Vec::new(),
            local_nodes: Vec::new(),
            m2l: M2lScratch::new(t),
            lt: LocalTables::new(t),
        }
    }
}
