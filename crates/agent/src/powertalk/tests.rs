//! Statistical and end-to-end tests of the power-talk blocks on synthetic bus waveforms.
//!
//! Tolerances are binomial: a measured count `k` of `n` trials is accepted when
//! `|k − n·p| ≤ 5·√(n·p·(1 − p))`, so a correct implementation fails with probability
//! below 1e-6 per check; every random stream comes from a fixed seed.

mod collisions;
mod end_to_end;
mod mac_stats;
mod phy_ber;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// T^pc, primary sampling period [s].
const TPC: f64 = 1e-4;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A standard normal draw by Box–Muller (cosine branch; the sine branch is cached).
struct Normal {
    spare: Option<f64>,
}

impl Normal {
    fn new() -> Normal {
        Normal { spare: None }
    }

    fn sample(&mut self, rng: &mut ChaCha8Rng) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // u1 in (0, 1] so that ln(u1) is finite.
        let u1 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// Asserts that `k` successes in `n` trials are within 5 binomial standard deviations of
/// `n·p`; returns the measured rate.
fn assert_binomial(what: &str, k: u64, n: u64, p: f64) -> f64 {
    let (nf, kf) = (n as f64, k as f64);
    let sd = (nf * p * (1.0 - p)).sqrt();
    assert!(
        (kf - nf * p).abs() <= 5.0 * sd,
        "{what}: {k}/{n} = {:.4e}, expected {:.4e} ± {:.1e} (5 sd)",
        kf / nf,
        p,
        5.0 * sd / nf
    );
    kf / nf
}

/// A single DC bus seen by every DER: each transmitter `j` moves the voltage by
/// `gain_j · deviation_j` through a first-order lag of time constant τ/6 (settled to 0.25 %
/// after τ), and each DER measures it with its own Gaussian noise of `sigma` [V].
struct Bus {
    v0: f64,
    gains: Vec<f64>,
    y: Vec<f64>,
    alpha: f64,
    sigma: f64,
    normal: Normal,
}

impl Bus {
    /// `gains[j]` = a_eff,j / a^pt.
    fn new(v0: f64, gains: Vec<f64>, guard: f64, sigma: f64) -> Bus {
        Bus {
            v0,
            y: vec![0.0; gains.len()],
            gains,
            alpha: 1.0 - (-TPC / (guard / 6.0)).exp(),
            sigma,
            normal: Normal::new(),
        }
    }

    /// One DER's noisy measurement [V].
    fn measure(&mut self, rng: &mut ChaCha8Rng) -> f64 {
        let clean: f64 = self.gains.iter().zip(&self.y).map(|(g, y)| g * y).sum();
        self.v0 + clean + self.sigma * self.normal.sample(rng)
    }

    /// The transmitters' reference deviations [V] commanded for the next period.
    fn step(&mut self, deviations: impl IntoIterator<Item = f64>) {
        for (y, d) in self.y.iter_mut().zip(deviations) {
            *y += (d - *y) * self.alpha;
        }
    }
}

#[test]
fn normal_sampler_moments() {
    let mut r = rng(99);
    let mut n = Normal::new();
    let m = 200_000;
    let xs: Vec<f64> = (0..m).map(|_| n.sample(&mut r)).collect();
    let mean = xs.iter().sum::<f64>() / m as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / m as f64;
    // sd of the mean 1/√m; of the variance √(2/m).
    assert!(mean.abs() < 5.0 / (m as f64).sqrt(), "{mean}");
    assert!((var - 1.0).abs() < 5.0 * (2.0 / m as f64).sqrt(), "{var}");
    let tail = xs.iter().filter(|&&x| x > 2.0).count() as u64;
    assert_binomial(
        "P(Z > 2)",
        tail,
        m as u64,
        crate::powertalk::phy::q_function(2.0),
    );
}
