//! The wake-matching cost J and the resampling of targets with another layout (DESIGN.md §9;
//! rules in the parent module's docs).

use super::*;

// ---------------------------------------------------------------------------------------------
// Cost and resampling
// ---------------------------------------------------------------------------------------------

/// How well a wake matches the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WakeMatch {
    /// J = mean |W − W_d|² \[m²\].
    pub cost_m2: f64,
    /// RMS difference of the ring circulations where both wakes have one [m²/s].
    pub circulation_rms: Option<f64>,
}

impl WakeMatch {
    /// RMS distance √J \[m\].
    pub fn rms_m(&self) -> f64 {
        self.cost_m2.sqrt()
    }
}

/// The cost J between two wake structures on the same layout.
pub fn wake_match(w: &WakeStructure, target: &WakeStructure) -> Result<WakeMatch, DesignError> {
    if w.rows != target.rows || w.columns != target.columns || w.points.is_empty() {
        return Err(DesignError::Layout {
            rows: w.rows,
            columns: w.columns,
            target_rows: target.rows,
            target_columns: target.columns,
        });
    }
    let n = w.points.len().min(target.points.len());
    let cost = w
        .points
        .iter()
        .zip(&target.points)
        .map(|(a, b)| (a - b).norm_squared())
        .sum::<f64>()
        / n as f64;
    let (mut sum, mut count) = (0.0, 0usize);
    for (a, b) in w.gamma.iter().zip(&target.gamma) {
        if let (Some(a), Some(b)) = (a, b) {
            sum += (a - b) * (a - b);
            count += 1;
        }
    }
    Ok(WakeMatch {
        cost_m2: cost,
        circulation_rms: (count > 0).then(|| (sum / count as f64).sqrt()),
    })
}

/// Span positions of a target's columns (ordered right tip to left tip).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColumnSpacing {
    /// The program's element edges (default): `η_j = 2 s_j / L` of
    /// [`crate::geometry::edge_stations`], i.e. `−cos(jπ/(C − 1))` with the edges nearest to the
    /// wing roots moved onto them (body-gap fraction `g/L`, 0 for a centre-line mount).
    #[default]
    Cosine,
    /// `η_j = −1 + 2j/(C − 1)`.
    Uniform,
}

impl ColumnSpacing {
    /// Span fractions η ∈ [−1, 1] of `columns` columns; `gap_fraction` = g/L is the body-gap
    /// fraction the program's layout ([`ColumnSpacing::Cosine`]) was made with.
    pub fn span_fractions(self, columns: usize, gap_fraction: f64) -> Vec<f64> {
        let n = columns.max(2) - 1;
        match self {
            Self::Cosine if n >= 4 && n.is_multiple_of(2) => {
                crate::geometry::edge_stations(n, 2.0, 2.0 * gap_fraction)
            }
            Self::Cosine => (0..=n).map(|j| -(j as f64 * PI / n as f64).cos()).collect(),
            Self::Uniform => (0..=n).map(|j| -1.0 + 2.0 * j as f64 / n as f64).collect(),
        }
    }
}

/// Index and weight of `v` in the increasing sequence `knots` for linear interpolation
/// (extrapolating from the end intervals).
fn locate(knots: &[f64], v: f64) -> (usize, f64) {
    let k = knots.len();
    let mut i = knots.partition_point(|&x| x <= v).saturating_sub(1);
    i = i.min(k - 2);
    let t = (v - knots[i]) / (knots[i + 1] - knots[i]);
    (i, t)
}

/// Resamples `target` onto the program's layout with `rows` × `columns` and body-gap fraction
/// `gap_fraction` = g/L (rule in the module docs; a [`ColumnSpacing::Cosine`] target is taken to
/// come from a wing with the same gap fraction). A target already on that layout with the
/// program's columns is returned unchanged.
pub fn resample(
    target: &WakeStructure,
    spacing: ColumnSpacing,
    rows: usize,
    columns: usize,
    gap_fraction: f64,
) -> Result<WakeStructure, DesignError> {
    let (rt, ct) = (target.rows, target.columns);
    if rt < 2 || ct < 2 || target.points.len() != rt * ct || target.gamma.len() != rt * ct {
        return Err(DesignError::Target(format!(
            "a target needs at least 2 rows and 2 columns with one point each (has {rt} x {ct}, {} points)",
            target.points.len()
        )));
    }
    if rows < 1 || columns < 2 {
        return Err(DesignError::Target(format!(
            "cannot resample onto {rows} x {columns}"
        )));
    }
    if rows == rt && columns == ct && spacing == ColumnSpacing::Cosine {
        return Ok(target.clone());
    }
    let row_knots: Vec<f64> = (0..rt).map(|r| (r + 1) as f64 / rt as f64).collect();
    let col_knots = spacing.span_fractions(ct, gap_fraction);
    let ring_knots: Vec<f64> = col_knots.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let own = ColumnSpacing::Cosine.span_fractions(columns, gap_fraction);
    let mut points = Vec::with_capacity(rows * columns);
    let mut gamma = Vec::with_capacity(rows * columns);
    for r in 0..rows {
        let (i, s) = locate(&row_knots, (r + 1) as f64 / rows as f64);
        for j in 0..columns {
            let (k, t) = locate(&col_knots, own[j]);
            let p = |a: usize, b: usize| target.points[a * ct + b];
            let q = (p(i, k) * (1.0 - t) + p(i, k + 1) * t) * (1.0 - s)
                + (p(i + 1, k) * (1.0 - t) + p(i + 1, k + 1) * t) * s;
            points.push(q);
            let g = if j + 1 < columns && ring_knots.len() >= 2 {
                let (k, t) = locate(&ring_knots, 0.5 * (own[j] + own[j + 1]));
                let g = |a: usize, b: usize| target.gamma[a * ct + b];
                match (g(i, k), g(i, k + 1), g(i + 1, k), g(i + 1, k + 1)) {
                    (Some(a), Some(b), Some(c), Some(d)) => {
                        Some((a * (1.0 - t) + b * t) * (1.0 - s) + (c * (1.0 - t) + d * t) * s)
                    }
                    _ => None,
                }
            } else if j + 1 < columns && ring_knots.len() == 1 {
                match (target.gamma[i * ct], target.gamma[(i + 1) * ct]) {
                    (Some(a), Some(c)) => Some(a * (1.0 - s) + c * s),
                    _ => None,
                }
            } else {
                None
            };
            gamma.push(g);
        }
    }
    Ok(WakeStructure {
        rows,
        columns,
        points,
        gamma,
    })
}
