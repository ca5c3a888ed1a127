//! Convergence of the paper case (DESIGN.md §5, §12): three-axes morphing, robot-like armwing
//! (c_p = 0.17 m, Λ_d = 20°), U = 1 m/s, f = 2 Hz, no wake (the wake does not feed back into
//! the loads). Quantity: cycle-mean lift and thrust of the third cycle.
//!
//! - Time step: 100 → 200 steps per cycle. The order-3 integration error is tiny (see the order
//!   test below); the remaining Δt dependence is the added-mass/shedding sampling, so the change
//!   must be < 0.5 % of the peak-to-peak lift.
//! - Elements: 40 → 80. The lifting line converges like O(1/n²) away from the tips and the tip
//!   loading like O(1/n); the change must be < 2 % of the peak-to-peak lift (measured change is
//!   recorded in the pin below).

mod common;

use wakegait_core::geometry::Planform;
use wakegait_core::kinematics::{Morphing, presets};
use wakegait_core::simulation::simulate;

fn run(elements: usize, steps: usize) -> (f64, f64, f64) {
    let planform = Planform::Armwing {
        proximal_chord: 0.17,
        distal_sweep: 20f64.to_radians(),
    };
    let case = common::paper_case(
        Morphing::ThreeAxes(presets::three_axes()),
        planform,
        elements,
        steps,
        3,
    );
    let r = simulate(&case, &mut |_| {}).unwrap();
    let mean = r.mean_force_last_cycle(steps);
    let last = r.last_cycle(steps);
    let (lo, hi) = last.iter().fold((f64::MAX, f64::MIN), |(a, b), x| {
        (a.min(x.force.z), b.max(x.force.z))
    });
    (mean.z, mean.x, hi - lo)
}

#[test]
fn cycle_mean_converges_in_time_step_and_elements() {
    let (l1, t1, p2p) = run(40, 100);
    let (l2, t2, _) = run(40, 200);
    let (l3, t3, _) = run(80, 100);
    eprintln!("lift {l1:.6} {l2:.6} {l3:.6} thrust {t1:.6} {t2:.6} {t3:.6} p2p {p2p:.4}");
    assert!((l2 - l1).abs() < 5e-3 * p2p, "Δt halved: lift {l1} → {l2}");
    assert!(
        (t2 - t1).abs() < 5e-3 * p2p,
        "Δt halved: thrust {t1} → {t2}"
    );
    assert!(
        (l3 - l1).abs() < 2e-2 * p2p,
        "elements doubled: lift {l1} → {l3}"
    );
    assert!(
        (t3 - t1).abs() < 2e-2 * p2p,
        "elements doubled: thrust {t1} → {t3}"
    );
}

/// Differences e(Δt) = max |Γ_Δt − Γ_{Δt/2}| over every element at the 25 common output times
/// of the second cycle of the paper case above (three-axes morphing, armwing c_p = 0.17 m,
/// Λ_d = 20°, U = 1 m/s, f = 2 Hz, from rest) for the given steps per cycle (each twice the
/// previous, multiples of 25); also returns max |Γ|.
fn gamma_differences(elements: usize, steps_list: &[usize]) -> (Vec<f64>, f64) {
    let planform = Planform::Armwing {
        proximal_chord: 0.17,
        distal_sweep: 20f64.to_radians(),
    };
    let gammas: Vec<Vec<Vec<f64>>> = steps_list
        .iter()
        .map(|&steps| {
            let case = common::paper_case(
                Morphing::ThreeAxes(presets::three_axes()),
                planform,
                elements,
                steps,
                2,
            );
            let r = simulate(&case, &mut |_| {}).unwrap();
            let stride = steps / 25;
            (0..25)
                .map(|m| r.records[steps + (m + 1) * stride].gamma.clone())
                .collect()
        })
        .collect();
    let diff = |a: &Vec<Vec<f64>>, b: &Vec<Vec<f64>>| {
        a.iter()
            .zip(b)
            .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
            .fold(0.0_f64, f64::max)
    };
    let e = gammas.windows(2).map(|w| diff(&w[0], &w[1])).collect();
    let scale = gammas
        .last()
        .into_iter()
        .flatten()
        .flatten()
        .fold(0.0_f64, |a, g| a.max(g.abs()));
    (e, scale)
}

/// Order of the ULLT time integration (DESIGN.md §5; [`wakegait_core::integrator`]: ROS34PW2,
/// a Rosenbrock-W scheme of order 3). With 12 and 20 elements the tip modes are resolved at
/// these steps, so the scheme's classical order shows: for order p the ratio
/// e(Δt)/e(Δt/2) of [`gamma_differences`] tends to 2^p = 8. Steps per cycle 50 … 3200.
/// Measured ratios: 6.3, 7.2, 7.6, 7.8, 7.9 (12 elements), 5.7, 6.8, 7.3, 7.6, 7.8 (20).
/// Asserted: the ratios rise, and the finest lies in [7, 9] (order 2.8–3.2).
#[test]
fn ullt_integration_is_third_order_in_time_step() {
    for elements in [12, 20] {
        let (e, scale) = gamma_differences(elements, &[50, 100, 200, 400, 800, 1600, 3200]);
        let ratios: Vec<f64> = e.windows(2).map(|w| w[0] / w[1]).collect();
        eprintln!("{elements} elements: max |Γ| {scale:.4}, e = {e:?}, ratios {ratios:.2?}");
        assert!(
            ratios.windows(2).all(|w| w[0] < w[1]),
            "{elements} elements: ratios do not approach the asymptotic order: {ratios:?}"
        );
        let finest = *ratios.last().unwrap();
        assert!(
            (7.0..=9.0).contains(&finest),
            "{elements} elements: e(Δt)/e(Δt/2) = {finest:.2}, expected ≈ 8 (order 3)"
        );
    }
}

/// The same differences at 40, 80 and 160 elements, where the narrow tip elements are stiff
/// (h·ρ ≈ 15, 50, 210 at 100 steps per cycle, from the sub-steps RK4 needed). For stiff modes whose h·λ is neither small nor
/// large, one-step linearly implicit schemes show the classical order reduction of stiff
/// problems with time-dependent data (Hairer & Wanner, Solving ODEs II, §IV.15; here also the
/// approximate Jacobian, r = U_i/u ≠ 1): the ratios stay below 8 over the practical range.
/// Steps per cycle 50 … 800. Asserted: every ratio ≥ 4.5 (effective order ≥ 2.2; measured
/// 5.7, 6.8, 5.8 at 40 elements, 5.7, 6.6, 5.5 at 80 and 5.7, 6.6, 5.3 at 160) and, at the
/// default 100 steps per cycle, a Δt error below 1e-4 of max |Γ| (measured 4.5e-5).
#[test]
fn stiff_tip_modes_reduce_the_order_only_mildly() {
    for elements in [40, 80, 160] {
        let (e, scale) = gamma_differences(elements, &[50, 100, 200, 400, 800]);
        let ratios: Vec<f64> = e.windows(2).map(|w| w[0] / w[1]).collect();
        eprintln!("{elements} elements: max |Γ| {scale:.4}, e = {e:?}, ratios {ratios:.2?}");
        for r in &ratios {
            assert!(
                *r >= 4.5,
                "{elements} elements: ratio {r:.2} < 4.5: {ratios:?}"
            );
        }
        assert!(
            e[1] < 1e-4 * scale,
            "{elements} elements: e(T/100) = {:.2e}",
            e[1]
        );
    }
}
