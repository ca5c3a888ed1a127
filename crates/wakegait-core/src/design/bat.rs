//! The bat reference gait, the built-in design target (DESIGN.md §9).

use super::*;

// ---------------------------------------------------------------------------------------------
// Bat reference gait
// ---------------------------------------------------------------------------------------------

/// The bat gait used as the default design target (DESIGN.md §9), with every number's source.
///
/// Measured or published:
/// - species *Cynopterus brachyotis* flying in a wind tunnel with Trefftz-plane PIV, whose
///   wake is a closed-loop ring vortex per wing (tip vortex, a weak counter-rotating vortex near
///   the body, a small distal vortex system at the end of the upstroke): Hubel, Riskin, Swartz
///   & Breuer 2010, J. Exp. Biol. 213:3427. `mass_kg` = 0.035 (the 30–40 g of that species) and
///   `speed` = 5 m/s (the lower of the two reported speed groups);
/// - `span` = 0.38 m: the middle of the genus' 0.31–0.46 m wingspan range (DESIGN.md §9);
/// - wingbeat frequency `f = 5.54 − 3.068 log10 m − 2.857 log10 V` [Hz, kg, m/s] and stroke
///   amplitude (peak to peak) `θ = 56.92 + 5.18 V + 16.06 log10 S` [deg, m/s, m²] (±15°), from
///   23 species: Bullen & McKenzie 2002, J. Exp. Biol. 205:2615. With the numbers here:
///   f = 8.01 Hz, θ = 56.8°;
/// - Strouhal number, stroke amplitude and downstroke ratio do not change with size across
///   pteropodids (Riskin et al. 2010, J. Exp. Biol. 213:4110), which is what licenses scaling
///   the bat to the robot by St = f A / U. With the tip excursion of a fully extended wing,
///   A = b sin(θ/2) = 0.181 m, St = 0.29 (inside the 0.2–0.4 band of cruising flyers);
/// - the wing is extended in the downstroke and sharply retracted in the upstroke (Tian et al.
///   2006, AIAA 2006-2865).
///
/// Chosen here (not measured), with the reasoning:
/// - `aspect_ratio` = 6 for the wing area S = b²/AR = 0.024 m² (a typical value for small
///   fruit bats; it enters θ only through 16.06 log10 S: ±1 in AR moves θ by ≈ 1.2°);
/// - `upstroke_span_ratio` = 0.6: projected span at mid-upstroke over mid-downstroke, a
///   strongly folded upstroke; the fold angle E that produces it is solved on the robot's
///   two-segment wing;
/// - the fold follows `g(φ) = ((1 + cos φ_b)/2)²` (zero in mid-downstroke, one in
///   mid-upstroke, flat through the downstroke, sharp in the upstroke): radius
///   θ6 = θ5 − E g, sweep ψ = `sweep_amplitude_deg` · g (30°, as the robot's three-axes
///   preset) and feathering α_f = F g: no feathering through the downstroke (the extended wing
///   meets the air at the angle its flapping speed gives) and a supinated, unloaded upstroke:
///   F solved so that the area-weighted mean effective angle of attack of the wing is zero at
///   mid-upstroke (no net quasi-steady lift; the slow arm wing then lifts a little and the
///   fast hand wing pushes down, cf. Hubel et al.'s negative-lift distal vortex);
/// - humerus θ5 = B sin φ_b about the horizontal (DESIGN.md §2 phase convention in the bat's
///   own phase φ_b; downstroke φ_b ∈ (π/2, 3π/2)), B solved so that the robot-size wing at the
///   robot's f and U has the bat's St (its tip path computed with the folding);
/// - planform: the robot's span, mean chord, proximal span and mount (so both wakes have the same
///   size) with a bat-like taper: armwing `proximal_chord_ratio` · c̄ = 1.2 c̄ (broad arm wing)
///   and `distal_sweep_deg` = 15° (swept, narrower hand wing);
/// - the bat phase is locked to the robot gait: φ_b = φ − φ_h + π/2 with φ_h the phase of the
///   robot's humerus fundamental, so that both downstrokes shed the same wake rows.
///
/// At the paper case (U = 1 m/s, f = 2 Hz, b = 0.34 m, Aerobat's mount: wings of 150.9 mm arc
/// length on shoulders 38.2 mm apart) this gives B = 27.85°, E = 55.24°, F = 3.98° and a
/// peak-to-peak tip excursion of 0.1448 m (`examples/bat-reference.toml`).
/// What the model then sheds (checked in `tests/design.rs`): the cycle's peak outboard
/// circulation in the downstroke (the tip vortex); at mid-downstroke a root circulation of
/// about a quarter of the outboard one, so the inboard trailed vorticity is a weak
/// counter-rotating root vortex (the circulation is continuous across the body: the gap between
/// the wing roots is bridged by body elements);
/// negative hand-wing circulation late in the upstroke; and upstroke wake rows about 0.4 times
/// as wide as the downstroke's. The circulation lags the kinematics by ≈ 45–60° of phase at
/// this reduced frequency (k = π f c̄ / U ≈ 0.94), so the early upstroke still carries the
/// downstroke's circulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatReference {
    /// Body mass \[kg\].
    pub mass_kg: f64,
    /// Flight speed [m/s].
    pub speed: f64,
    /// Wingspan \[m\].
    pub span: f64,
    /// Aspect ratio b²/S [-].
    pub aspect_ratio: f64,
    /// Projected span at mid-upstroke / mid-downstroke [-], in (0, 1).
    pub upstroke_span_ratio: f64,
    /// Hand-wing sweep at mid-upstroke \[deg\].
    pub sweep_amplitude_deg: f64,

    /// Armwing proximal chord / mean chord [-].
    pub proximal_chord_ratio: f64,
    /// Armwing distal sweep \[deg\].
    pub distal_sweep_deg: f64,
}

impl Default for BatReference {
    fn default() -> Self {
        Self {
            mass_kg: 0.035,
            speed: 5.0,
            span: 0.38,
            aspect_ratio: 6.0,
            upstroke_span_ratio: 0.6,
            sweep_amplitude_deg: 30.0,

            proximal_chord_ratio: 1.2,
            distal_sweep_deg: 15.0,
        }
    }
}

/// Blade elements of the kinematic evaluations that solve the bat scaling: a fine set for the
/// area-weighted angle of attack and a coarse one (its edges include both tips and the root)
/// for the tip path and the projected span. Fixed, so the bat gait does not depend on the
/// design case's element count.
pub const SCALING_ELEMENTS: usize = 80;
/// Coarse blade elements of the bat scaling: tip path and projected span (see
/// [`SCALING_ELEMENTS`]).
pub const SCALING_ELEMENTS_COARSE: usize = 8;

/// The bat reference at the robot's flight condition.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaledBat {
    /// The simulation case of the bat gait (the robot's solver, wake and flight settings).
    pub params: CaseParams,
    /// Bat wingbeat frequency f \[Hz\].
    pub bat_frequency_hz: f64,
    /// Bat stroke amplitude θ, peak to peak \[deg\].
    pub bat_stroke_amplitude_deg: f64,
    /// Bat tip excursion A = b sin(θ/2) \[m\].
    pub bat_tip_excursion_m: f64,
    /// St = f A / U of the bat, matched by the robot-size gait [-].
    pub strouhal: f64,
    /// Peak-to-peak tip excursion of the scaled gait \[m\].
    pub tip_excursion_m: f64,
    /// Humerus amplitude B of the scaled gait \[deg\].
    pub flap_amplitude_deg: f64,
    /// Fold angle E of the scaled gait \[deg\].
    pub fold_deg: f64,
    /// Upstroke feathering F of the scaled gait \[deg\].
    pub feather_deg: f64,
    /// Achieved projected-span ratio mid-upstroke / mid-downstroke [-].
    pub upstroke_span_ratio: f64,
    /// Phase φ_h of the robot's humerus fundamental the bat is locked to \[deg\].
    pub phase_lock_deg: f64,
}

impl BatReference {
    /// Wing area S = b²/AR \[m²\].
    pub fn wing_area(&self) -> f64 {
        self.span * self.span / self.aspect_ratio
    }

    /// Wingbeat frequency (Bullen & McKenzie 2002) \[Hz\].
    pub fn frequency(&self) -> f64 {
        5.54 - 3.068 * self.mass_kg.log10() - 2.857 * self.speed.log10()
    }

    /// Peak-to-peak stroke amplitude (Bullen & McKenzie 2002) \[deg\].
    pub fn stroke_amplitude_deg(&self) -> f64 {
        56.92 + 5.18 * self.speed + 16.06 * self.wing_area().log10()
    }

    /// Peak-to-peak tip excursion of the extended wing, A = b sin(θ/2) \[m\].
    pub fn tip_excursion(&self) -> f64 {
        self.span * (0.5 * self.stroke_amplitude_deg().to_radians()).sin()
    }

    /// St = f A / U [-].
    pub fn strouhal(&self) -> f64 {
        self.frequency() * self.tip_excursion() / self.speed
    }

    /// The bat gait scaled to the flight condition, wing size, solver and wake settings of
    /// `robot` (see the type docs).
    pub fn scaled(&self, robot: &CaseParams) -> Result<ScaledBat, DesignError> {
        let bad = |m: String| DesignError::BatReference(m);
        if !(self.upstroke_span_ratio > 0.0 && self.upstroke_span_ratio < 1.0) {
            return Err(bad(format!(
                "upstroke_span_ratio = {}: allowed 0 < ratio < 1",
                self.upstroke_span_ratio
            )));
        }
        let phase_lock = humerus_phase(&robot.gait.left)?;
        let mut params = robot.clone();
        params.snapshot_steps.clear();
        params.wing.planform = Planform::Armwing {
            proximal_chord: self.proximal_chord_ratio * robot.wing.mean_chord,
            distal_sweep: self.distal_sweep_deg.to_radians(),
        };
        let wing = Wing::new(params.wing).map_err(|e| bad(e.to_string()))?;
        let elements =
            BladeElements::new(&wing, SCALING_ELEMENTS).map_err(|e| bad(e.to_string()))?;
        let coarse =
            BladeElements::new(&wing, SCALING_ELEMENTS_COARSE).map_err(|e| bad(e.to_string()))?;
        let frequency = robot.gait.frequency;
        let delta = phase_lock - 0.5 * PI;
        let gait_of = |flap: f64, fold: f64, feather: f64| {
            let mut g = robot.gait.clone();
            g.left = Morphing::ThreeAxes(self.shape_functions(flap, fold, feather, delta));
            g.right = g.left.clone();
            g
        };
        let kin_of = |flap: f64, fold: f64, feather: f64, elements: &BladeElements| Kinematics {
            wing,
            elements: elements.clone(),
            gait: gait_of(flap, fold, feather),
            body: robot.body,
        };
        // Time at which the bat phase is φ_b.
        let t_of = |phi_b: f64| (phi_b + delta - robot.gait.phase_offset) / (2.0 * PI * frequency);
        let span_at = |kin: &Kinematics, phi_b: f64| -> Result<f64, DesignError> {
            let ws = kin.evaluate(t_of(phi_b)).map_err(|e| bad(e.to_string()))?;
            let ys = ws
                .edge_quarter_chord
                .iter()
                .map(|p| p.y - ws.body_position.y);
            let (lo, hi) = ys.fold((f64::MAX, f64::MIN), |(a, b), y| (a.min(y), b.max(y)));
            Ok(hi - lo)
        };
        // Projected span ratio at mid-upstroke (θ5 = 0 there whatever B is).
        let ratio_of = |fold: f64, feather: f64| -> Result<f64, DesignError> {
            let kin = kin_of(0.0, fold, feather, &coarse);
            Ok(span_at(&kin, 0.0)? / span_at(&kin, PI)?)
        };
        // Peak-to-peak height of the left tip over a cycle: the extremes of 90 samples, each
        // refined by a golden-section search over the neighbouring samples.
        let excursion = |flap: f64, fold: f64, feather: f64| -> Result<f64, DesignError> {
            let kin = kin_of(flap, fold, feather, &coarse);
            let n = coarse.n;
            let z = |phi_b: f64| -> Result<f64, DesignError> {
                let ws = kin.evaluate(t_of(phi_b)).map_err(|e| bad(e.to_string()))?;
                Ok(ws.edge_quarter_chord[n].z - ws.body_position.z)
            };
            let samples = 90;
            let step = 2.0 * PI / samples as f64;
            let zs = (0..samples)
                .map(|k| z(k as f64 * step))
                .collect::<Result<Vec<_>, _>>()?;
            let arg = |sign: f64| {
                (0..samples)
                    .max_by(|&a, &b| (sign * zs[a]).total_cmp(&(sign * zs[b])))
                    .unwrap_or(0)
            };
            let refine = |k: usize, sign: f64| -> Result<f64, DesignError> {
                let g = 0.5 * (5f64.sqrt() - 1.0);
                let (mut a, mut b) = ((k as f64 - 1.0) * step, (k as f64 + 1.0) * step);
                let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
                let (mut fc, mut fd) = (sign * z(c)?, sign * z(d)?);
                while b - a > 1e-9 {
                    if fc > fd {
                        b = d;
                        d = c;
                        fd = fc;
                        c = b - g * (b - a);
                        fc = sign * z(c)?;
                    } else {
                        a = c;
                        c = d;
                        fc = fd;
                        d = a + g * (b - a);
                        fd = sign * z(d)?;
                    }
                }
                Ok(sign * fc.max(fd).max(sign * zs[k]))
            };
            Ok(refine(arg(1.0), 1.0)? - refine(arg(-1.0), -1.0)?)
        };
        // Area-weighted mean effective angle of attack, Σ c_i Δs_i atan2(V_rel·n, −V_rel·e_c) /
        // Σ c_i Δs_i, over the left wing at mid-upstroke (zero: no quasi-steady net lift).
        let upstroke_aoa = |flap: f64, fold: f64, feather: f64| -> Result<f64, DesignError> {
            let ws = kin_of(flap, fold, feather, &elements)
                .evaluate(t_of(0.0))
                .map_err(|e| bad(e.to_string()))?;
            let (mut sum, mut area) = (0.0, 0.0);
            for i in (0..elements.n).filter(|&i| elements.s[i] > 0.0) {
                let v = ws.vrel_three_quarter_chord[i];
                let a = elements.sections[i].chord * elements.ds[i];
                sum += a * v.dot(&ws.normal[i]).atan2(-v.dot(&ws.e_chord[i]));
                area += a;
            }
            Ok(sum / area)
        };
        let strouhal = self.strouhal();
        let wanted = strouhal * robot.body.speed / frequency;
        let (mut flap, mut fold, mut feather) = (0.0, 0.0, 0.0);
        // E, B and F are weakly coupled (feathering turns the swept chord, which changes the
        // projected span and the tip height a little): alternate the three one-dimensional
        // solves until they settle.
        for _ in 0..50 {
            let previous = [flap, fold, feather];
            fold = bisect(
                |e| ratio_of(e, feather).map(|r| self.upstroke_span_ratio - r),
                0.0,
                90f64.to_radians(),
            )?
            .ok_or_else(|| {
                bad(format!(
                    "no fold angle in [0, 90] deg gives an upstroke span ratio of {}",
                    self.upstroke_span_ratio
                ))
            })?;
            flap = bisect(
                |b| excursion(b, fold, feather).map(|a| a - wanted),
                0.0,
                85f64.to_radians(),
            )?
            .ok_or_else(|| {
                bad(format!(
                    "St = {strouhal:.3} needs a tip excursion of {wanted:.4} m at f = {frequency} Hz, U = {} m/s: more than the wing reaches with a humerus amplitude up to 85 deg",
                    robot.body.speed
                ))
            })?;
            feather = bisect(
                |f| upstroke_aoa(flap, fold, f),
                -80f64.to_radians(),
                80f64.to_radians(),
            )?
            .ok_or_else(|| {
                bad("no upstroke feathering in [-80, 80] deg unloads the wing".into())
            })?;
            let change = previous
                .iter()
                .zip([flap, fold, feather])
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
            if change < 1e-11 {
                break;
            }
        }
        params.gait = gait_of(flap, fold, feather);
        Ok(ScaledBat {
            params,
            bat_frequency_hz: self.frequency(),
            bat_stroke_amplitude_deg: self.stroke_amplitude_deg(),
            bat_tip_excursion_m: self.tip_excursion(),
            strouhal,
            tip_excursion_m: excursion(flap, fold, feather)?,
            flap_amplitude_deg: flap.to_degrees(),
            fold_deg: fold.to_degrees(),
            feather_deg: feather.to_degrees(),
            upstroke_span_ratio: ratio_of(fold, feather)?,
            phase_lock_deg: phase_lock.to_degrees(),
        })
    }

    /// Output functions of the bat gait with humerus amplitude `flap`, fold `fold` and
    /// upstroke feathering `feather` \[rad\], written in the bat phase and delayed by
    /// `delta` = φ_h − π/2 \[rad\].
    pub fn shape_functions(
        &self,
        flap: f64,
        fold: f64,
        feather: f64,
        delta: f64,
    ) -> ShapeFunctions {
        // g(φ) = ((1 + cos φ)/2)² = 3/8 + cos φ / 2 + cos 2φ / 8.
        let g = |amp: f64| FourierSeries {
            mean: 0.375 * amp,
            cos: vec![0.5 * amp, 0.125 * amp],
            sin: vec![0.0, 0.0],
        };
        let humerus = FourierSeries {
            mean: 0.0,
            cos: vec![0.0, 0.0],
            sin: vec![flap, 0.0],
        };
        let fold_series = g(-fold);
        let radius = FourierSeries {
            mean: fold_series.mean,
            cos: fold_series.cos.clone(),
            sin: vec![flap, 0.0],
        };
        ShapeFunctions {
            humerus: delayed(&humerus, delta),
            radius: delayed(&radius, delta),
            sweep: delayed(&g(self.sweep_amplitude_deg.to_radians()), delta),
            pitch: delayed(&g(feather), delta),
        }
    }
}

/// Phase φ_h of the humerus fundamental of a gait \[rad\] (π/2, the DESIGN.md §2 convention,
/// for a gait without one).
pub fn humerus_phase(morphing: &Morphing) -> Result<f64, DesignError> {
    let series = match morphing {
        Morphing::ThreeAxes(f) => f.humerus.clone(),
        Morphing::OneAxis { humerus, .. } => humerus.clone(),
        Morphing::Rigid { flap, .. } => flap.clone(),
        Morphing::KineticSculpture(link) => {
            let samples = (0..360)
                .map(|k| {
                    link.solve(2.0 * PI * k as f64 / 360.0, 1.0)
                        .map(|s| s.theta5)
                        .map_err(|e| DesignError::BatReference(e.to_string()))
                })
                .collect::<Result<Vec<_>, _>>()?;
            FourierSeries::fit(&samples, 1)
        }
    };
    let (amp, phase) = fundamental(&series);
    Ok(if amp > 1e-9 { phase } else { 0.5 * PI })
}

/// A root of the increasing-or-decreasing `f` on [lo, hi] by bisection (None without a sign
/// change), to an interval of 1e-13.
fn bisect(
    f: impl Fn(f64) -> Result<f64, DesignError>,
    lo: f64,
    hi: f64,
) -> Result<Option<f64>, DesignError> {
    let (mut a, mut b) = (lo, hi);
    let (fa, fb) = (f(a)?, f(b)?);
    if fa == 0.0 {
        return Ok(Some(a));
    }
    if !(fa * fb <= 0.0) {
        return Ok(None);
    }
    while b - a > 1e-13 {
        let m = 0.5 * (a + b);
        let fm = f(m)?;
        if (fm <= 0.0) == (fa <= 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    Ok(Some(0.5 * (a + b)))
}
