//! Wing planforms and blade elements (DESIGN.md §3).
//!
//! Each wing is a chain of two rigid, flat segments: proximal (shoulder to wrist, span `l_p`)
//! and distal (wrist to tip, span `l_d`). Span coordinates `r` are arc lengths measured from the
//! shoulder along the segments' spanwise axes; folding changes the projected span, never `r`.
//!
//! Flat-segment coordinates (before any rotation, left wing): `x` chordwise, positive forward
//! (towards the leading edge), `r` spanwise outboard, `z` normal. A section at `r` has its
//! leading edge at `x = x_le(r)` and its trailing edge at `x = x_le(r) − c(r)`; the quarter- and
//! three-quarter-chord points are at `x_le − c/4` and `x_le − 3c/4`.
//!
//! Planforms (all have the same mean chord `c̄` = area / arc-length span):
//! - armwing: proximal chord `c_p` with a straight leading edge (`x_le = 0`); distal chord
//!   linear from `c_p` at the wrist to the tip chord `c_t`, leading edge swept back by `Λ_d`
//!   (`x_le = −(r − l_p) tan Λ_d`). The mean-chord constraint
//!   `c̄ (l_p + l_d) = c_p l_p + ½ (c_p + c_t) l_d` gives
//!   `c_t = 2 (c̄ (l_p + l_d) − c_p l_p) / l_d − c_p`; `c_t ≤ 0` is an error, never clipped.
//!   The rectangular wing is the special case `c_p = c̄, Λ_d = 0`.
//! - rectangular: `c = c̄`, `x_le = 0`.
//! - elliptic: `c = c_0 sqrt(1 − (r/l)²)` with `c_0 = 4 c̄ / π`, straight quarter-chord line
//!   (`x_le = c/4`), the classical lifting-line verification wing.
//!
//! The wrist position `l_p` is a kinematic joint for every planform (a rectangular wing can
//! fold too); only the armwing's chord and sweep depend on it.
//!
//! Blade elements: the lifting line of the whole span, tip to tip, with total arc length
//! `L = 2 l`, is split into `n` elements (`n/2` per wing, `n` even). Edge stations use cosine
//! spacing `s_j = −(L/2) cos(jπ/n)`, `j = 0..n`; `s < 0` is the right wing (body `y < 0`), `s > 0`
//! the left wing. Element `i` has its collocation station at the arc-length midpoint
//! `s_i = (s_i + s_{i+1})/2`, its chord `c_i = c(|s_i|)`, width `Δs_i = s_{i+1} − s_i`, and
//! `θ_i = arccos(−2 s_i / L) ∈ (0, π)`. Body gap `r_s = 0` (the paper case).
//!
//! **Pitch (feathering) axis** ([`PitchAxis`]): the feathering rotation α_f turns each segment
//! about a straight spanwise line `x = x_a` of the flat planform (parallel to the segment's
//! spanwise axis; see [`crate::kinematics`]). [`PitchAxis::SegmentAxis`] (default) is `x_a = 0`:
//! the leading-edge spar of the rectangular wing and of the armwing's proximal segment (the
//! swept hand wing's leading edge lies behind it), the quarter-chord line of the elliptic wing.
//! [`PitchAxis::ChordFraction`]`(f)` puts it at the fraction `f` of the **root** chord behind
//! the root leading edge, `x_a = x_le(0) − f c(0)`: on a straight rectangular wing that is `f`
//! of every chord (f = 0 leading edge, ¼ quarter chord, ½ mid-chord); on a tapered or swept wing
//! the line is straight, so it sits at other fractions of the outboard chords.

use std::f64::consts::PI;

use crate::ParamError;

/// Planform shape of one wing (both wings are mirror images).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Planform {
    /// Armwing with proximal chord `proximal_chord` \[m\] and distal leading-edge sweep
    /// `distal_sweep` \[rad\]; the tip chord follows from the mean-chord constraint.
    Armwing {
        proximal_chord: f64,
        distal_sweep: f64,
    },
    /// Constant chord equal to the mean chord.
    Rectangular,
    /// Elliptic chord distribution with the given mean chord.
    Elliptic,
}

/// Where the feathering axis lies (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum PitchAxis {
    /// The flat-segment spanwise axis x = 0 (leading edge of the rectangular wing and the
    /// armwing's proximal segment, quarter chord of the elliptic wing).
    #[default]
    SegmentAxis,
    /// At this fraction of the root chord behind the root leading edge (0 ≤ f ≤ 1), a straight
    /// line parallel to the span.
    ChordFraction(f64),
}

/// Parameters of the wing pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WingParams {
    /// Tip-to-tip span when fully extended, `b = 2 l` \[m\] (> 0).
    pub span: f64,
    /// Mean chord `c̄` = area / arc-length span \[m\] (> 0).
    pub mean_chord: f64,
    /// Proximal (shoulder-to-wrist) span `l_p` \[m\], 0 < l_p < b/2.
    pub proximal_span: f64,
    pub planform: Planform,
    /// Feathering axis (default: the flat-segment axis x = 0).
    pub pitch_axis: PitchAxis,
}

impl Default for WingParams {
    /// The paper case (DESIGN.md §1, §3): b = 0.34 m, c̄ = 0.15 m, l_p = 0.05 m, rectangular.
    fn default() -> Self {
        Self {
            span: 0.34,
            mean_chord: 0.15,
            proximal_span: 0.05,
            planform: Planform::Rectangular,
            pitch_axis: PitchAxis::SegmentAxis,
        }
    }
}

/// Which rigid segment of a wing a section belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Segment {
    Proximal,
    Distal,
}

/// Which wing a station belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Body `y < 0`, arc length `s < 0`.
    Right,
    /// Body `y > 0`, arc length `s > 0`.
    Left,
}

/// A chordwise section at span coordinate `r` of one wing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Span coordinate from the shoulder \[m\].
    pub r: f64,
    /// Chord \[m\].
    pub chord: f64,
    /// Leading-edge chordwise position in flat-segment coordinates \[m\] (positive forward).
    pub x_le: f64,
    pub segment: Segment,
    pub side: Side,
}

impl Section {
    /// Chordwise position of the point at `fraction` of the chord behind the leading edge \[m\].
    pub fn x_at(&self, fraction: f64) -> f64 {
        self.x_le - fraction * self.chord
    }
}

/// A checked wing: planform functions of the span coordinate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wing {
    pub params: WingParams,
    /// Semi-span (arc length of one wing) `l = l_p + l_d` \[m\].
    pub semi_span: f64,
    /// Distal span `l_d` \[m\].
    pub distal_span: f64,
    /// Root (proximal) chord \[m\].
    pub proximal_chord: f64,
    /// Tip chord \[m\] (0 for the elliptic wing).
    pub tip_chord: f64,
}

impl Wing {
    /// Checks the parameters (ranges and the armwing's tip chord).
    pub fn new(params: WingParams) -> Result<Self, ParamError> {
        let WingParams {
            span,
            mean_chord,
            proximal_span,
            planform,
            pitch_axis,
        } = params;
        ParamError::check_positive("wing.span", span)?;
        if let PitchAxis::ChordFraction(f) = pitch_axis {
            ParamError::check_range("wing.pitch_axis", f, 0.0, 1.0)?;
        }
        ParamError::check_positive("wing.mean_chord", mean_chord)?;
        let semi_span = 0.5 * span;
        if !(proximal_span > 0.0 && proximal_span < semi_span) {
            return Err(ParamError::new(
                "wing.proximal_span",
                proximal_span,
                format!("0 < proximal_span < span/2 = {semi_span} m"),
            ));
        }
        let distal_span = semi_span - proximal_span;
        let (proximal_chord, tip_chord) = match planform {
            Planform::Rectangular => (mean_chord, mean_chord),
            Planform::Elliptic => (4.0 * mean_chord / PI, 0.0),
            Planform::Armwing {
                proximal_chord,
                distal_sweep,
            } => {
                ParamError::check_positive("wing.proximal_chord", proximal_chord)?;
                let limit = 89.0_f64.to_radians();
                if !(distal_sweep.abs() < limit) {
                    return Err(ParamError::new(
                        "wing.distal_sweep_deg",
                        distal_sweep.to_degrees(),
                        "-89 < distal_sweep_deg < 89".into(),
                    ));
                }
                let tip = armwing_tip_chord(mean_chord, proximal_span, distal_span, proximal_chord);
                if !(tip > 0.0) {
                    let c_max =
                        (2.0 * mean_chord * semi_span) / (2.0 * proximal_span + distal_span);
                    return Err(ParamError::new(
                        "wing.proximal_chord",
                        proximal_chord,
                        format!(
                            "proximal_chord < {c_max:.6} m: the mean-chord constraint gives a tip chord of {tip:.6} m (must be > 0)"
                        ),
                    ));
                }
                (proximal_chord, tip)
            }
        };
        Ok(Self {
            params,
            semi_span,
            distal_span,
            proximal_chord,
            tip_chord,
        })
    }

    /// Chordwise position x_a of the feathering axis in flat-segment coordinates \[m\]
    /// (positive forward; see [`PitchAxis`]).
    pub fn pitch_axis_x(&self) -> f64 {
        match self.params.pitch_axis {
            PitchAxis::SegmentAxis => 0.0,
            PitchAxis::ChordFraction(f) => self.section(0.0, Side::Left).x_at(f),
        }
    }

    /// The section at span coordinate `r ∈ [0, l]` of the wing on `side`.
    pub fn section(&self, r: f64, side: Side) -> Section {
        let r = r.clamp(0.0, self.semi_span);
        let lp = self.params.proximal_span;
        let segment = if r <= lp {
            Segment::Proximal
        } else {
            Segment::Distal
        };
        let (chord, x_le) = match self.params.planform {
            Planform::Rectangular => (self.params.mean_chord, 0.0),
            Planform::Elliptic => {
                let q = r / self.semi_span;
                let c = self.proximal_chord * (1.0 - q * q).max(0.0).sqrt();
                (c, 0.25 * c)
            }
            Planform::Armwing { distal_sweep, .. } => {
                if r <= lp {
                    (self.proximal_chord, 0.0)
                } else {
                    let f = (r - lp) / self.distal_span;
                    let c = self.proximal_chord + (self.tip_chord - self.proximal_chord) * f;
                    (c, -(r - lp) * distal_sweep.tan())
                }
            }
        };
        Section {
            r,
            chord,
            x_le,
            segment,
            side,
        }
    }

    /// Planform area of both wings, exact \[m²\] (= c̄ · b by construction).
    pub fn area(&self) -> f64 {
        self.params.mean_chord * self.params.span
    }
}

/// Tip chord from the mean-chord constraint (DESIGN.md §3) \[m\]; may be ≤ 0 (invalid design).
pub fn armwing_tip_chord(
    mean_chord: f64,
    proximal_span: f64,
    distal_span: f64,
    proximal_chord: f64,
) -> f64 {
    2.0 * (mean_chord * (proximal_span + distal_span) - proximal_chord * proximal_span)
        / distal_span
        - proximal_chord
}

/// Blade elements over the whole span (see the module docs for the stations).
#[derive(Debug, Clone, PartialEq)]
pub struct BladeElements {
    /// Number of elements `n` (even, ≥ 4).
    pub n: usize,
    /// Total arc length `L` tip to tip \[m\].
    pub total_arc_length: f64,
    /// Edge stations `s_j` \[m\], len = n + 1.
    pub edge_s: Vec<f64>,
    /// Edge sections, len = n + 1 (the root edge `j = n/2` is on the left wing at `r = 0`;
    /// [`crate::kinematics`] places it midway between the two wings' root points).
    pub edges: Vec<Section>,
    /// Collocation stations `s_i` \[m\], len = n.
    pub s: Vec<f64>,
    /// Element widths `Δs_i` \[m\], len = n.
    pub ds: Vec<f64>,
    /// `θ_i` \[rad\], len = n.
    pub theta: Vec<f64>,
    /// Collocation sections (chord, leading edge, segment, side), len = n.
    pub sections: Vec<Section>,
}

impl BladeElements {
    pub fn new(wing: &Wing, n: usize) -> Result<Self, ParamError> {
        if n < 4 || !n.is_multiple_of(2) {
            return Err(ParamError::new(
                "solver.elements",
                n as f64,
                "an even integer >= 4".into(),
            ));
        }
        let half = wing.semi_span;
        let total = 2.0 * half;
        let edge_s: Vec<f64> = (0..=n)
            .map(|j| -half * (j as f64 * PI / n as f64).cos())
            .collect();
        // Exact zero at the root so both wings share the root station, and exactly
        // antisymmetric stations (s_{n−j} = −s_j) so that the two wings mirror bit for bit.
        let mut edge_s = edge_s;
        edge_s[n / 2] = 0.0;
        for j in n / 2 + 1..=n {
            edge_s[j] = -edge_s[n - j];
        }
        let side_of = |s: f64| if s < 0.0 { Side::Right } else { Side::Left };
        let edges = edge_s
            .iter()
            .map(|&s| wing.section(s.abs(), side_of(s)))
            .collect();
        let s: Vec<f64> = edge_s.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        let ds = edge_s.windows(2).map(|w| w[1] - w[0]).collect();
        let theta = s.iter().map(|&si| (-2.0 * si / total).acos()).collect();
        let sections = s
            .iter()
            .map(|&si| wing.section(si.abs(), side_of(si)))
            .collect();
        Ok(Self {
            n,
            total_arc_length: total,
            edge_s,
            edges,
            s,
            ds,
            theta,
            sections,
        })
    }

    /// Chords of the elements \[m\], len = n.
    pub fn chords(&self) -> Vec<f64> {
        self.sections.iter().map(|s| s.chord).collect()
    }

    /// Discrete planform area Σ c_i Δs_i \[m²\].
    pub fn area(&self) -> f64 {
        self.sections
            .iter()
            .zip(&self.ds)
            .map(|(s, ds)| s.chord * ds)
            .sum()
    }
}
