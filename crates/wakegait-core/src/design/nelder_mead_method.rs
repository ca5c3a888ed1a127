//! Bounded Nelder–Mead with restarts in the unit cube (parent module docs).

use super::*;

pub(super) fn nelder_mead(ev: &mut Evaluator, o: &NelderMeadOptions) -> (StopReason, usize) {
    let n = ev.space.dim();
    let nf = n as f64;
    // Gao & Han's coefficients reduce to the classical ones at n = 2; they degenerate at n = 1
    // (δ = 0), where the classical ones are used.
    let (alpha, beta, gamma, delta) = if n >= 2 {
        (1.0, 1.0 + 2.0 / nf, 0.75 - 0.5 / nf, 1.0 - 1.0 / nf)
    } else {
        (1.0, 2.0, 0.5, 0.5)
    };
    let mut start = match &o.start {
        Some(s) => ev.space.to_unit(s),
        None => vec![0.5; n],
    };
    let mut step = o.initial_step;
    let mut iterations = 0;
    let mut previous_best = f64::INFINITY;
    for restart in 0..=o.restarts {
        // Initial simplex, stepping inwards where a step would leave the box.
        let mut simplex: Vec<Vec<f64>> = vec![start.clone()];
        for i in 0..n {
            let mut v = start.clone();
            v[i] = if v[i] + step <= 1.0 {
                v[i] + step
            } else {
                v[i] - step
            };
            simplex.push(clamp_unit(&v));
        }
        let costs = ev.batch(&simplex);
        let Some(mut f) = costs.into_iter().collect::<Option<Vec<f64>>>() else {
            return (StopReason::Budget, iterations);
        };
        loop {
            // Order: best first; ties keep the older vertex first (stable sort).
            let mut order: Vec<usize> = (0..=n).collect();
            order.sort_by(|&a, &b| f[a].total_cmp(&f[b]));
            simplex = order.iter().map(|&i| simplex[i].clone()).collect();
            f = order.iter().map(|&i| f[i]).collect();
            let diameter = simplex[1..]
                .iter()
                .flat_map(|v| v.iter().zip(&simplex[0]).map(|(a, b)| (a - b).abs()))
                .fold(0.0, f64::max);
            let spread = f[n] - f[0];
            if diameter <= o.x_tolerance && spread <= o.cost_tolerance_m2 {
                break;
            }
            if ev.exhausted() {
                return (StopReason::Budget, iterations);
            }
            iterations += 1;
            let mut centroid = vec![0.0; n];
            for v in &simplex[..n] {
                for (c, x) in centroid.iter_mut().zip(v) {
                    *c += x / nf;
                }
            }
            let dir: Vec<f64> = centroid
                .iter()
                .zip(&simplex[n])
                .map(|(c, w)| c - w)
                .collect();
            let along = |t: f64| -> Vec<f64> {
                clamp_unit(
                    &centroid
                        .iter()
                        .zip(&dir)
                        .map(|(c, d)| c + t * d)
                        .collect::<Vec<_>>(),
                )
            };
            let xr = along(alpha);
            let xe = along(alpha * beta);
            let res = ev.batch(&[xr.clone(), xe.clone()]);
            let Some(fr) = res[0] else {
                return (StopReason::Budget, iterations);
            };
            let fe = res[1].unwrap_or(f64::INFINITY);
            if fr < f[0] {
                if fe < fr {
                    simplex[n] = xe;
                    f[n] = fe;
                } else {
                    simplex[n] = xr;
                    f[n] = fr;
                }
                continue;
            }
            if fr < f[n - 1] {
                simplex[n] = xr;
                f[n] = fr;
                continue;
            }
            let (xc, outside) = if fr < f[n] {
                (along(alpha * gamma), true)
            } else {
                (along(-gamma), false)
            };
            let Some(fc) = ev.batch(std::slice::from_ref(&xc))[0] else {
                return (StopReason::Budget, iterations);
            };
            if (outside && fc <= fr) || (!outside && fc < f[n]) {
                simplex[n] = xc;
                f[n] = fc;
                continue;
            }
            // Shrink towards the best vertex.
            let shrunk: Vec<Vec<f64>> = simplex[1..]
                .iter()
                .map(|v| {
                    clamp_unit(
                        &v.iter()
                            .zip(&simplex[0])
                            .map(|(x, b)| b + delta * (x - b))
                            .collect::<Vec<_>>(),
                    )
                })
                .collect();
            let res = ev.batch(&shrunk);
            for (k, (v, c)) in shrunk.into_iter().zip(res).enumerate() {
                let Some(c) = c else {
                    return (StopReason::Budget, iterations);
                };
                simplex[k + 1] = v;
                f[k + 1] = c;
            }
        }
        // Converged: restart from the best vertex while restarts still improve.
        let best = f[0];
        if restart > 0 && !(best < previous_best - o.cost_tolerance_m2) {
            break;
        }
        previous_best = previous_best.min(best);
        start = simplex[0].clone();
        step = (0.5 * step).max(10.0 * o.x_tolerance);
    }
    (StopReason::Converged, iterations)
}
