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

/// Order of the ULLT time integration (DESIGN.md §5; [`wakegait_core::integrator`]:
/// ROS34PW2, a Rosenbrock-W scheme of order 3). Case: the paper case above (three-axes
/// morphing, armwing c_p = 0.17 m, Λ_d = 20°, U = 1 m/s, f = 2 Hz), 40 and 80 elements, two
/// cycles from rest at 50, 100, 200, 400, 800 steps per cycle. Quantity: Γ of every element at
/// the 25 common output times of the second cycle; e(Δt) = max |Γ_Δt − Γ_{Δt/2}|. For a scheme
/// of order p the ratio e(Δt)/e(Δt/2) tends to 2^p = 8 from below as the stiff tip modes
/// (h·ρ ≈ 15–60 at 100 steps) leave the pre-asymptotic range. Measured: ratios 5.5, 6.7, 7.3
/// (40 elements) and 5.6, 6.5, 7.1 (80); e = 7.6e-6 m²/s at 100 steps per cycle (5e-5 of
/// max |Γ|). Asserted: the ratios rise, and the finest lies in [6.5, 9.5] (order 2.7–3.2).
#[test]
fn ullt_integration_is_third_order_in_time_step() {
    let planform = Planform::Armwing {
        proximal_chord: 0.17,
        distal_sweep: 20f64.to_radians(),
    };
    for elements in [40, 80] {
        let gammas: Vec<Vec<Vec<f64>>> = [50, 100, 200, 400, 800]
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
        let e: Vec<f64> = (0..4).map(|j| diff(&gammas[j], &gammas[j + 1])).collect();
        let scale = gammas[4]
            .iter()
            .flatten()
            .fold(0.0_f64, |a, g| a.max(g.abs()));
        eprintln!(
            "{elements} elements: max |Γ| {scale:.4}, e = {e:?}, ratios {:.2} {:.2} {:.2}",
            e[0] / e[1],
            e[1] / e[2],
            e[2] / e[3]
        );
        let ratio = e[2] / e[3];
        assert!(
            e[0] / e[1] < e[1] / e[2] && e[1] / e[2] < ratio,
            "{elements} elements: ratios do not approach the asymptotic order: e = {e:?}"
        );
        assert!(
            (6.5..=9.5).contains(&ratio),
            "{elements} elements: e(Δt)/e(Δt/2) = {ratio:.2}, expected ≈ 8 (order 3); e = {e:?}"
        );
    }
}
