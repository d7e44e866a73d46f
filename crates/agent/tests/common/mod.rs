//! Fixtures shared by the agent's tests, the unit tests (through `crate::testing`) and the
//! integration tests: seeded random streams, Gaussian noise, binomial checks, the ideal bus
//! and the case study's DERs.
//!
//! Tolerances are binomial: a measured count `k` of `n` trials is accepted when
//! `|k − n·p| ≤ 5·√(n·p·(1 − p))`, so a correct implementation fails with probability
//! below 1e-6 per check; every random stream comes from a fixed seed.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// T^pc, primary sampling period [s].
pub const TPC: f64 = 1e-4;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A standard normal draw by Box–Muller (cosine branch; the sine branch is cached).
pub struct Normal {
    spare: Option<f64>,
}

impl Normal {
    pub fn new() -> Normal {
        Normal { spare: None }
    }

    pub fn sample(&mut self, rng: &mut ChaCha8Rng) -> f64 {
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
pub fn assert_binomial(what: &str, k: u64, n: u64, p: f64) -> f64 {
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
pub struct Bus {
    v0: f64,
    gains: Vec<f64>,
    /// Each transmitter's deviation after the lag [V].
    pub y: Vec<f64>,
    alpha: f64,
    sigma: f64,
    normal: Normal,
}

impl Bus {
    /// `gains[j]` = a_eff,j / a^pt.
    pub fn new(v0: f64, gains: Vec<f64>, guard: f64, sigma: f64) -> Bus {
        Bus {
            v0,
            y: vec![0.0; gains.len()],
            gains,
            alpha: 1.0 - (-TPC / (guard / 6.0)).exp(),
            sigma,
            normal: Normal::new(),
        }
    }

    /// New gains for the same transmitters (the voltage sources changed).
    pub fn set_gains(&mut self, gains: Vec<f64>) {
        assert_eq!(gains.len(), self.gains.len());
        self.gains = gains;
    }

    /// The bus voltage without noise [V].
    pub fn clean(&self) -> f64 {
        self.v0
            + self
                .gains
                .iter()
                .zip(&self.y)
                .map(|(g, y)| g * y)
                .sum::<f64>()
    }

    /// One DER's noisy measurement [V].
    pub fn measure(&mut self, rng: &mut ChaCha8Rng) -> f64 {
        self.clean() + self.noise(rng)
    }

    /// One draw of the measurement noise [V].
    pub fn noise(&mut self, rng: &mut ChaCha8Rng) -> f64 {
        self.sigma * self.normal.sample(rng)
    }

    /// The transmitters' reference deviations [V] commanded for the next period.
    pub fn step(&mut self, deviations: impl IntoIterator<Item = f64>) {
        for (y, d) in self.y.iter_mut().zip(deviations) {
            *y += (d - *y) * self.alpha;
        }
    }
}

/// The bus voltage before the power-talk channel [V].
pub const V0: f64 = 380.0;

/// The case study: the capacities [W] of DERs 1..=9.
pub const CASE_CAPACITIES: [f64; 9] = [
    3000.0, 3200.0, 2000.0, 2900.0, 3100.0, 2200.0, 1500.0, 1800.0, 2500.0,
];
/// The case study: the positions [m] of DERs 1..=9.
pub const CASE_POSITIONS: [(f64, f64); 9] = [
    (0.0, 0.0),
    (150.0, 0.0),
    (500.0, 0.0),
    (0.0, 150.0),
    (150.0, 150.0),
    (650.0, 0.0),
    (-150.0, 75.0),
    (575.0, 130.0),
    (300.0, 400.0),
];
/// The case study's wireless links within ρ = 175 m (e = 9), (a, b) with a < b.
pub const CASE_LINKS: [(u8, u8); 9] = [
    (1, 2),
    (1, 4),
    (1, 7),
    (2, 5),
    (3, 6),
    (3, 8),
    (4, 5),
    (4, 7),
    (6, 8),
];
