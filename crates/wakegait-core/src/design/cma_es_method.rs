//! CMA-ES in the unit cube, seeded (parent module docs).

use super::*;

/// Standard normal deviates by Box–Muller from a SplitMix64 stream.
struct Gaussian {
    rng: SplitMix64,
    spare: Option<f64>,
}

impl Gaussian {
    fn next(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - self.rng.next_f64(); // (0, 1]
        let u2 = self.rng.next_f64();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

pub(super) fn cma_es(ev: &mut Evaluator, o: &CmaEsOptions) -> (StopReason, usize) {
    let n = ev.space.dim();
    let nf = n as f64;
    let lambda = o
        .population
        .unwrap_or(4 + (3.0 * nf.ln()).floor() as usize)
        .max(2);
    let mu = lambda / 2;
    let raw: Vec<f64> = (1..=mu)
        .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
        .collect();
    let wsum: f64 = raw.iter().sum();
    let w: Vec<f64> = raw.iter().map(|x| x / wsum).collect();
    let mueff = 1.0 / w.iter().map(|x| x * x).sum::<f64>();
    let cs = (mueff + 2.0) / (nf + mueff + 5.0);
    let ds = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
    let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
    let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
    let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
    let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));

    let mut mean = DVector::from_vec(match &o.start {
        Some(s) => ev.space.to_unit(s),
        None => vec![0.5; n],
    });
    let mut sigma = o.initial_sigma;
    let mut c = DMatrix::<f64>::identity(n, n);
    let mut ps = DVector::<f64>::zeros(n);
    let mut pc = DVector::<f64>::zeros(n);
    let mut gauss = Gaussian {
        rng: SplitMix64::new(o.seed),
        spare: None,
    };
    let mut generation = 0usize;
    loop {
        // C = B D² Bᵀ.
        let eig = SymmetricEigen::new(c.clone());
        let d: DVector<f64> = eig.eigenvalues.map(|v| v.max(1e-300).sqrt());
        let b = eig.eigenvectors.clone();
        let max_d = d.iter().fold(0.0_f64, |a, &v| a.max(v));
        if sigma * max_d < o.x_tolerance {
            return (StopReason::Converged, generation);
        }
        if ev.exhausted() {
            return (StopReason::Budget, generation);
        }
        generation += 1;
        let mut ys: Vec<DVector<f64>> = Vec::with_capacity(lambda);
        let mut xs: Vec<Vec<f64>> = Vec::with_capacity(lambda);
        for _ in 0..lambda {
            let mut tries = 0;
            let x = loop {
                let z = DVector::from_fn(n, |_, _| gauss.next());
                let y = &b * z.component_mul(&d);
                let x = &mean + sigma * &y;
                tries += 1;
                if x.iter().all(|v| (0.0..=1.0).contains(v)) || tries >= 10 {
                    break x;
                }
            };
            let x = clamp_unit(x.as_slice());
            ys.push((DVector::from_vec(x.clone()) - &mean) / sigma);
            xs.push(x);
        }
        let costs = ev.batch(&xs);
        let evaluated = costs.iter().filter(|c| c.is_some()).count();
        if evaluated < lambda {
            return (StopReason::Budget, generation);
        }
        let f: Vec<f64> = costs
            .into_iter()
            .map(|c| c.unwrap_or(f64::INFINITY))
            .collect();
        let mut order: Vec<usize> = (0..lambda).collect();
        order.sort_by(|&a, &b| f[a].total_cmp(&f[b]));
        let mut yw = DVector::<f64>::zeros(n);
        for (i, &k) in order.iter().take(mu).enumerate() {
            yw += w[i] * &ys[k];
        }
        mean += sigma * &yw;
        // C^{-1/2} y_w = B D⁻¹ Bᵀ y_w.
        let inv_sqrt_c_yw = &b * (b.transpose() * &yw).component_div(&d);
        ps = (1.0 - cs) * &ps + (cs * (2.0 - cs) * mueff).sqrt() * inv_sqrt_c_yw;
        let ps_norm = ps.norm();
        let hs = ps_norm / (1.0 - (1.0 - cs).powi(2 * generation as i32)).sqrt()
            < (1.4 + 2.0 / (nf + 1.0)) * chi_n;
        let hs_f = if hs { 1.0 } else { 0.0 };
        pc = (1.0 - cc) * &pc + hs_f * (cc * (2.0 - cc) * mueff).sqrt() * &yw;
        let mut rank_mu = DMatrix::<f64>::zeros(n, n);
        for (i, &k) in order.iter().take(mu).enumerate() {
            rank_mu += w[i] * &ys[k] * ys[k].transpose();
        }
        c = (1.0 - c1 - cmu + (1.0 - hs_f) * c1 * cc * (2.0 - cc)) * &c
            + c1 * &pc * pc.transpose()
            + cmu * rank_mu;
        c = 0.5 * (&c + c.transpose());
        sigma *= ((cs / ds) * (ps_norm / chi_n - 1.0)).exp();
        if !sigma.is_finite() || sigma <= 0.0 {
            return (StopReason::Converged, generation);
        }
    }
}
