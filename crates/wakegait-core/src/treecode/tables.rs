//! Multi-index tables, Gauss–Legendre rule and the moment shift (M2M) of the treecode
//! (see the parent module for the equations).

use super::MAX_ORDER;

/// Multi-indices |k| ≤ p + 1 ordered by total degree, with the recurrence's neighbours.
#[derive(Debug, Clone)]
pub(super) struct Tables {
    /// Expansion order p.
    pub(super) p: usize,
    /// Number of moments (|k| ≤ p) = C(p+3, 3).
    pub(super) n_m: usize,
    /// Number of coefficients aₖ (|k| ≤ p+1) = C(p+4, 3); row n_a of the scratch is zero.
    pub(super) n_a: usize,
    /// The multi-indices, len n_a.
    pub(super) k: Vec<[usize; 3]>,
    /// For each k (|k| ≥ 1): (2n−1)/n and (n−1)/n, n = |k|.
    pub(super) c1: Vec<f64>,
    pub(super) c2: Vec<f64>,
    /// Index of k − eᵢ (or n_a) and k − 2eᵢ (or n_a).
    pub(super) m1: Vec<[usize; 3]>,
    pub(super) m2: Vec<[usize; 3]>,
    /// For each moment k: index of k + eᵢ.
    pub(super) up: Vec<[usize; 3]>,
    /// Index of multi-index (k₁, k₂, k₃) at (k₁·dim + k₂)·dim + k₃, dim = p + 2.
    pub(super) lookup: Vec<usize>,
    pub(super) dim: usize,
}

impl Tables {
    pub(super) fn new(p: usize) -> Self {
        let q = p + 1;
        let mut k = Vec::new();
        for n in 0..=q {
            for k1 in (0..=n).rev() {
                for k2 in (0..=n - k1).rev() {
                    k.push([k1, k2, n - k1 - k2]);
                }
            }
        }
        let n_a = k.len();
        let n_m = k.iter().filter(|m| m.iter().sum::<usize>() <= p).count();
        let dim = q + 1;
        let mut lookup = vec![usize::MAX; dim * dim * dim];
        for (i, m) in k.iter().enumerate() {
            lookup[(m[0] * dim + m[1]) * dim + m[2]] = i;
        }
        let find = |m: [isize; 3]| -> usize {
            if m.iter().any(|&v| v < 0) {
                return n_a;
            }
            let m = m.map(|v| v as usize);
            if m.iter().sum::<usize>() > q {
                return n_a;
            }
            lookup[(m[0] * dim + m[1]) * dim + m[2]]
        };
        let mut c1 = vec![0.0; n_a];
        let mut c2 = vec![0.0; n_a];
        let mut m1 = vec![[n_a; 3]; n_a];
        let mut m2 = vec![[n_a; 3]; n_a];
        let mut up = vec![[n_a; 3]; n_m];
        for (i, m) in k.iter().enumerate() {
            let n = m.iter().sum::<usize>() as f64;
            let mi = m.map(|v| v as isize);
            if n > 0.0 {
                c1[i] = (2.0 * n - 1.0) / n;
                c2[i] = (n - 1.0) / n;
            }
            for d in 0..3 {
                let mut a = mi;
                a[d] -= 1;
                m1[i][d] = find(a);
                a[d] -= 1;
                m2[i][d] = find(a);
                if i < n_m {
                    let mut b = mi;
                    b[d] += 1;
                    up[i][d] = find(b);
                }
            }
        }
        Self {
            p,
            n_m,
            n_a,
            k,
            c1,
            c2,
            m1,
            m2,
            up,
            lookup,
            dim,
        }
    }
}

/// Gauss–Legendre nodes and weights on [0, 1] (Newton iteration on P_n, n ≥ 1).
pub(super) fn gauss_legendre01(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for j in 2..=n {
                let jf = j as f64;
                let p2 = ((2.0 * jf - 1.0) * x * p1 - (jf - 1.0) * p0) / jf;
                p0 = p1;
                p1 = p2;
            }
            // p1 = P_n(x), p0 = P_{n−1}(x).
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push((0.5 * (1.0 - x), 0.5 * w));
    }
    out
}

/// Adds to `parent` the child moments shifted by δ = c_child − c_parent:
/// M^p_k = Σ_{j≤k} C(k, j) δ^{k−j} M^c_j.
pub(super) fn m2m(
    t: &Tables,
    child: &[[f64; 3]],
    delta: [f64; 3],
    parent: &mut [[f64; 3]],
    pw: &mut [[f64; 3]],
) {
    let p = t.p;
    pw[0] = [1.0; 3];
    for j in 1..=p {
        for e in 0..3 {
            pw[j][e] = pw[j - 1][e] * delta[e];
        }
    }
    let mut choose = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
    for n in 0..=p {
        choose[n][0] = 1.0;
        for k in 1..=n {
            choose[n][k] = choose[n][k - 1] * (n + 1 - k) as f64 / k as f64;
        }
    }
    let binom = |n: usize, k: usize| choose[n][k];
    let (dim, lookup) = (t.dim, &t.lookup);
    for (ki, k) in t.k[..t.n_m].iter().enumerate() {
        let mut acc = [0.0; 3];
        for j0 in 0..=k[0] {
            let f0 = binom(k[0], j0) * pw[k[0] - j0][0];
            for j1 in 0..=k[1] {
                let f1 = f0 * binom(k[1], j1) * pw[k[1] - j1][1];
                for j2 in 0..=k[2] {
                    let f = f1 * binom(k[2], j2) * pw[k[2] - j2][2];
                    let mj = &child[lookup[(j0 * dim + j1) * dim + j2]];
                    acc[0] += f * mj[0];
                    acc[1] += f * mj[1];
                    acc[2] += f * mj[2];
                }
            }
        }
        for e in 0..3 {
            parent[ki][e] += acc[e];
        }
    }
}
