//! Learning the pose prior's Gaussian mixture from samples of joint angles
//! by expectation-maximisation (offline: `examples/pose_prior.rs`).
//!
//! Design: k-means++ seeds and a few Lloyd rounds start the components,
//! then EM with full covariances, each regularised by `reg` on its
//! diagonal (a floor on every angle's spread, so a component cannot
//! collapse onto a few nearly equal frames). A component left with fewer
//! than DIM + 1 samples' worth of responsibility (too few for a
//! non-singular covariance) is started again at the sample the mixture
//! explains worst (each restart at another one). Deterministic for a seed.

use super::prior::{log_sum_exp, Angles, Component, Cov, Mixture, DIM};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Learns `k` components from `samples` in `iterations` EM rounds.
pub fn learn(samples: &[Angles], k: usize, iterations: u32, reg: f64, seed: u64) -> Mixture {
    assert!(
        samples.len() > k * (DIM + 1),
        "too few samples for {k} components"
    );
    let mut rng = SmallRng::seed_from_u64(seed);
    let means = kmeans(samples, k, &mut rng);
    let mut resp = vec![0.0; samples.len() * k];
    // How well the model explains each sample (here: minus the squared
    // distance to the nearest mean; then the log-density).
    let mut fit = vec![0.0; samples.len()];
    for (n, x) in samples.iter().enumerate() {
        let near = nearest(&means, x);
        resp[n * k + near] = 1.0;
        fit[n] = -(x - means[near]).norm_squared();
    }
    let mut mix = maximise(samples, &resp, &fit, k, reg);
    for _ in 0..iterations {
        expect(&mix, samples, &mut resp, &mut fit);
        mix = maximise(samples, &resp, &fit, k, reg);
    }
    mix
}

/// The mean log-density of `samples` under `mix`.
pub fn mean_log_density(mix: &Mixture, samples: &[Angles]) -> f64 {
    samples.iter().map(|x| mix.log_density(x)).sum::<f64>() / samples.len() as f64
}

fn nearest(means: &[Angles], x: &Angles) -> usize {
    (0..means.len())
        .min_by(|&a, &b| {
            (x - means[a])
                .norm_squared()
                .total_cmp(&(x - means[b]).norm_squared())
        })
        .unwrap_or(0)
}

/// k-means++ seeding and ten Lloyd rounds.
fn kmeans(samples: &[Angles], k: usize, rng: &mut SmallRng) -> Vec<Angles> {
    let mut means = vec![samples[rng.random_range(0..samples.len())]];
    let mut d2: Vec<f64> = samples
        .iter()
        .map(|x| (x - means[0]).norm_squared())
        .collect();
    while means.len() < k {
        let total: f64 = d2.iter().sum();
        assert!(
            total > 0.0 && total.is_finite(),
            "fewer distinct samples than components"
        );
        let mut pick = rng.random_range(0.0..total);
        // Only a sample away from every mean (d > 0) takes pick below 0.
        let i = (d2.iter().position(|&d| {
            pick -= d;
            pick < 0.0
        }))
        .or_else(|| d2.iter().rposition(|&d| d > 0.0))
        .expect("a sample away from the means");
        means.push(samples[i]);
        for (d, x) in d2.iter_mut().zip(samples) {
            *d = d.min((x - samples[i]).norm_squared());
        }
    }
    for _ in 0..10 {
        let mut sum = vec![(Angles::zeros(), 0usize); k];
        for x in samples {
            let s = &mut sum[nearest(&means, x)];
            s.0 += x;
            s.1 += 1;
        }
        for (m, (s, n)) in means.iter_mut().zip(sum) {
            if n > 0 {
                *m = s / n as f64;
            }
        }
    }
    means
}

/// Responsibilities of every component for every sample (rows of `k`),
/// and each sample's log-density (less the constant common to all).
fn expect(mix: &Mixture, samples: &[Angles], resp: &mut [f64], fit: &mut [f64]) {
    let k = mix.components.len();
    for ((x, r), f) in samples.iter().zip(resp.chunks_mut(k)).zip(fit.iter_mut()) {
        for (c, v) in mix.components.iter().zip(r.iter_mut()) {
            *v = -c.cost(x);
        }
        *f = log_sum_exp(r.iter().copied());
        r.iter_mut().for_each(|v| *v = (*v - *f).exp());
    }
}

fn maximise(samples: &[Angles], resp: &[f64], fit: &[f64], k: usize, reg: f64) -> Mixture {
    let n = samples.len() as f64;
    let mut comps = Vec::with_capacity(k);
    let mut restarted: Vec<usize> = Vec::new();
    for j in 0..k {
        let r = |i: usize| resp[i * k + j];
        let mut nk: f64 = (0..samples.len()).map(r).sum();
        let mut mean = Angles::zeros();
        let mut cov = Cov::zeros();
        if nk < (DIM + 1) as f64 {
            // Starved: restart at the worst-explained sample not taken by
            // another restart, spread as all.
            let worst = (0..samples.len())
                .filter(|i| !restarted.contains(i))
                .min_by(|&a, &b| fit[a].total_cmp(&fit[b]))
                .unwrap_or(0);
            restarted.push(worst);
            mean = samples[worst];
            for x in samples {
                let d = x - mean;
                cov += d * d.transpose() / n;
            }
            nk = DIM as f64 + 1.0;
        } else {
            for (i, x) in samples.iter().enumerate() {
                mean += x * r(i);
            }
            mean /= nk;
            for (i, x) in samples.iter().enumerate() {
                let d = x - mean;
                cov += d * d.transpose() * r(i);
            }
            cov /= nk;
        }
        cov += Cov::identity() * reg;
        let c = Component::new(nk / n, mean, cov);
        comps.push(c.expect("a regularised covariance is positive definite"));
    }
    let total: f64 = comps.iter().map(|c| c.weight).sum();
    let comps = (comps.into_iter())
        .map(|c| Component::new(c.weight / total, c.mean, c.cov).expect("as before"))
        .collect();
    Mixture::new(comps)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn recovers_two_separate_clusters() {
        let mut rng = SmallRng::seed_from_u64(7);
        let noise = Normal::new(0.0, 1.0).unwrap();
        let mut samples = Vec::new();
        for i in 0..3000 {
            let (centre, spread) = if i % 4 == 0 { (1.5, 0.1) } else { (-0.5, 0.3) };
            let mut x = Angles::from_fn(|_, _| centre + spread * noise.sample(&mut rng));
            // A correlation the full covariance must find.
            x[1] = x[0] + 0.02 * noise.sample(&mut rng);
            samples.push(x);
        }
        let mix = learn(&samples, 2, 30, 1e-4, 1);
        let mut by_mean: Vec<&Component> = mix.components.iter().collect();
        by_mean.sort_by(|a, b| a.mean[0].total_cmp(&b.mean[0]));
        let (lo, hi) = (by_mean[0], by_mean[1]);
        assert!((lo.weight - 0.75).abs() < 0.02 && (hi.weight - 0.25).abs() < 0.02);
        assert!((lo.mean[5] + 0.5).abs() < 0.03 && (hi.mean[5] - 1.5).abs() < 0.02);
        assert!((lo.cov[(5, 5)] - 0.09).abs() < 0.01 && (hi.cov[(5, 5)] - 0.01).abs() < 0.002);
        let corr = lo.cov[(0, 1)] / (lo.cov[(0, 0)] * lo.cov[(1, 1)]).sqrt();
        assert!(corr > 0.99, "correlation {corr}");
        // Two components explain the data better than one.
        let one = learn(&samples, 1, 5, 1e-4, 1);
        assert!(mean_log_density(&mix, &samples) > mean_log_density(&one, &samples) + 1.0);
    }
}
