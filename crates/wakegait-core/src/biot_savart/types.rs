//! Inputs of the Biot–Savart kernels (DESIGN.md §6): straight vortex segments and target
//! points as structure of arrays, and the vortex core model.
//!
//! Conventions: a segment runs from A to B and carries the circulation Γ, positive by the
//! right-hand rule about A→B; all arrays of one set have the same length (n segments, m
//! points). Units: positions \[m\], circulation [m²/s], core radius \[m\].
//!
//! The core models regularize the singular kernel by a factor g(ρ) of the distance ρ from the
//! segment's line (table in [`crate::biot_savart`]): Lamb–Oseen 1 − exp(−ρ²/r_c²), the viscous
//! line vortex whose peak velocity sits at ρ = √α r_c ([`LAMB_OSEEN_ALPHA`]); Vatistas n = 2,
//! ρ²/√(r_c⁴ + ρ⁴) (Vatistas, Kozel & Mih 1991, *Exp. Fluids* 11); Scully, ρ²/(ρ² + r_c²)
//! (Scully 1975, MIT ASRL TR 178-1; Vatistas, Kozel & Mih 1991 with n = 1), whose peak
//! velocity Γ/(4π r_c) sits at ρ = r_c. For the Vatistas and Scully models r_c is the
//! radius of peak tangential velocity; for Lamb–Oseen it is the Gaussian radius σ.

/// Oseen's constant α = 1.25643: the root of e^α = 1 + 2α. A Lamb–Oseen vortex
/// v(ρ) = Γ/(2πρ)·(1 − e^{−ρ²/r_c²}) peaks at ρ² = α r_c². It is also the constant of the viscous
/// core-growth law r_c² = r_c0² + 4 α δ ν t (DESIGN.md §6).
pub const LAMB_OSEEN_ALPHA: f64 = 1.256_431_208_626_17;

/// Radius of peak tangential velocity of a Lamb–Oseen vortex in units of the core radius:
/// ρ_peak / r_c = √α = 1.12091 (DESIGN.md §6). The peak velocity there is
/// (1 − e^{−α})/√α · Γ/(2π r_c) ≈ 0.638 Γ/(2π r_c).
pub const LAMB_OSEEN_PEAK_RADIUS: f64 = 1.120_906_422_778_534;

/// Vortex core model for the regularized kernel (DESIGN.md §6).
///
/// A radius ≤ 0 or not finite means no regularization (same as [`CoreModel::None`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CoreModel {
    /// Singular kernel; still finite (zero) on the segment's line and at its ends.
    None,
    /// Lamb–Oseen factor 1 − exp(−ρ²/r_c²). `radius` = r_c \[m\].
    LambOseen {
        /// Core radius r_c \[m\].
        radius: f64,
    },
    /// Vatistas n = 2 factor ρ²/sqrt(r_c⁴ + ρ⁴). `radius` = r_c \[m\].
    Vatistas {
        /// Core radius r_c \[m\].
        radius: f64,
    },
    /// Scully (Vatistas n = 1) factor ρ²/(ρ² + r_c²): on a segment
    /// u = Γ/(4π) (r1×r2)/(|r1×r2|² + ℓ² r_c²) · r0·(r1/|r1| − r2/|r2|). `radius` = r_c \[m\],
    /// the radius of peak velocity Γ/(4π r_c) of a line vortex.
    ///
    /// This is PteraSoftware's kernel: 5.1.0's `_aerodynamics_functions.py`,
    /// `_collapsed_velocities_from_line_vortices` (and its `_expanded_` twin), adds
    /// c₂ = ℓ² r_c² to |r1×r2|² in the Biot–Savart law of Nguyen et al. (2016), with
    /// r_c² = r_c0² + 4λ(ν + a₁|Γ|)·age, λ = 1.25643 ("Lamb's constant"), a₁ = 10⁻⁴
    /// ("Squire's parameter", Ananthan & Leishman 2004), age 0 on the bound rings, (c + 1)Δt on
    /// the wake ring c rows behind the trailing edge, and r_c0 = 0.03 × the wing's standard
    /// mean chord (`unsteady_ring_vortex_lattice_method.py`). Its r_c is this radius; its
    /// growth is [`crate::wake::CoreGrowth`]'s Bhagwat–Leishman law with ν' = λν and a₁' = λa₁
    /// (see `fixtures::ptera_flap_case`). (The GitHub sources of 2025-08, v3.x,
    /// `aerodynamics.py`, have the same kernel without r_c0: singular bound rings.)
    Scully {
        /// Core radius r_c \[m\].
        radius: f64,
    },
}

impl Default for CoreModel {
    /// Lamb–Oseen with r_c = 0.01 m (≈ 0.07 c̄ of the paper case, DESIGN.md §6).
    fn default() -> Self {
        CoreModel::LambOseen { radius: 0.01 }
    }
}

impl CoreModel {
    /// The core radius r_c \[m\] if the model regularizes (radius > 0 and finite), else `None`.
    pub fn radius(&self) -> Option<f64> {
        match *self {
            CoreModel::None => None,
            CoreModel::LambOseen { radius }
            | CoreModel::Vatistas { radius }
            | CoreModel::Scully { radius } => {
                (radius.is_finite() && radius > 0.0).then_some(radius)
            }
        }
    }

    /// The same model with the core radius `radius` \[m\] ([`CoreModel::None`] stays None).
    pub fn with_radius(self, radius: f64) -> CoreModel {
        match self {
            CoreModel::None => CoreModel::None,
            CoreModel::LambOseen { .. } => CoreModel::LambOseen { radius },
            CoreModel::Vatistas { .. } => CoreModel::Vatistas { radius },
            CoreModel::Scully { .. } => CoreModel::Scully { radius },
        }
    }

    /// The model with an invalid radius (≤ 0, NaN, ∞) mapped to [`CoreModel::None`].
    pub(crate) fn resolved(self) -> CoreModel {
        match self.radius() {
            Some(_) => self,
            None => CoreModel::None,
        }
    }
}

/// Straight vortex segments as structure of arrays. All vectors have the same length n.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Segments {
    /// Start point A, x \[m\], len = n.
    pub ax: Vec<f64>,
    /// Start point A, y \[m\], len = n.
    pub ay: Vec<f64>,
    /// Start point A, z \[m\], len = n.
    pub az: Vec<f64>,
    /// End point B, x \[m\], len = n.
    pub bx: Vec<f64>,
    /// End point B, y \[m\], len = n.
    pub by: Vec<f64>,
    /// End point B, z \[m\], len = n.
    pub bz: Vec<f64>,
    /// Circulation Γ [m²/s], positive by the right-hand rule about A→B, len = n.
    pub gamma: Vec<f64>,
    /// Per-segment core radius r_c \[m\] (e.g. grown with age), len = n, or empty: then every
    /// segment has the radius of the [`CoreModel`]. Used by the regularized models only (the
    /// model chooses the core function; [`CoreModel::None`] ignores it).
    pub core_radius: Vec<f64>,
}

impl Segments {
    /// No segments, with room for `n` (and no per-segment core radii).
    pub fn with_capacity(n: usize) -> Self {
        Self {
            ax: Vec::with_capacity(n),
            ay: Vec::with_capacity(n),
            az: Vec::with_capacity(n),
            bx: Vec::with_capacity(n),
            by: Vec::with_capacity(n),
            bz: Vec::with_capacity(n),
            gamma: Vec::with_capacity(n),
            core_radius: Vec::new(),
        }
    }
    /// Number of segments n.
    pub fn len(&self) -> usize {
        self.gamma.len()
    }
    /// True if there are no segments.
    pub fn is_empty(&self) -> bool {
        self.gamma.is_empty()
    }
    /// Removes all segments and core radii, keeping the capacity.
    pub fn clear(&mut self) {
        self.ax.clear();
        self.ay.clear();
        self.az.clear();
        self.bx.clear();
        self.by.clear();
        self.bz.clear();
        self.gamma.clear();
        self.core_radius.clear();
    }
    /// Appends segment `a`→`b` \[m\] with circulation `gamma` [m²/s].
    pub fn push(&mut self, a: [f64; 3], b: [f64; 3], gamma: f64) {
        self.ax.push(a[0]);
        self.ay.push(a[1]);
        self.az.push(a[2]);
        self.bx.push(b[0]);
        self.by.push(b[1]);
        self.bz.push(b[2]);
        self.gamma.push(gamma);
    }
    /// Start point A of segment `i` \[m\].
    pub fn a(&self, i: usize) -> [f64; 3] {
        [self.ax[i], self.ay[i], self.az[i]]
    }
    /// End point B of segment `i` \[m\].
    pub fn b(&self, i: usize) -> [f64; 3] {
        [self.bx[i], self.by[i], self.bz[i]]
    }
    /// Core radius of segment `i` \[m\]: its own if `core_radius` is set, else `default`.
    pub fn core_radius_or(&self, i: usize, default: f64) -> f64 {
        self.core_radius.get(i).copied().unwrap_or(default)
    }
    /// Largest core radius \[m\]: `default` and every per-segment radius (NaN-free max).
    pub fn max_core_radius(&self, default: f64) -> f64 {
        self.core_radius.iter().fold(default, |m, &r| m.max(r))
    }
    /// Panics if the arrays differ in length (an internal bug, not a user error).
    pub(crate) fn assert_consistent(&self) {
        let n = self.gamma.len();
        assert!(
            [&self.ax, &self.ay, &self.az, &self.bx, &self.by, &self.bz]
                .iter()
                .all(|v| v.len() == n),
            "Segments: all arrays must have the same length"
        );
        assert!(
            self.core_radius.is_empty() || self.core_radius.len() == n,
            "Segments: core_radius must be empty or have one entry per segment"
        );
    }
}

/// Points (targets) as structure of arrays. All vectors have the same length m.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Points {
    /// x \[m\], len = m.
    pub x: Vec<f64>,
    /// y \[m\], len = m.
    pub y: Vec<f64>,
    /// z \[m\], len = m.
    pub z: Vec<f64>,
}

impl Points {
    /// No points, with room for `m`.
    pub fn with_capacity(m: usize) -> Self {
        Self {
            x: Vec::with_capacity(m),
            y: Vec::with_capacity(m),
            z: Vec::with_capacity(m),
        }
    }
    /// Number of points m.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// True if there are no points.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Appends point `p` \[m\].
    pub fn push(&mut self, p: [f64; 3]) {
        self.x.push(p[0]);
        self.y.push(p[1]);
        self.z.push(p[2]);
    }
    /// Point `i` \[m\].
    pub fn get(&self, i: usize) -> [f64; 3] {
        [self.x[i], self.y[i], self.z[i]]
    }
    pub(crate) fn assert_consistent(&self) {
        assert!(
            self.y.len() == self.x.len() && self.z.len() == self.x.len(),
            "Points: x, y, z must have the same length"
        );
    }
}
