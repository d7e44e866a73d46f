//! Measurement noise of the DERs' bus-voltage sensors: independent Gaussian samples of
//! standard deviation σ (`[powertalk] noise`), one seeded stream per DER.
//!
//! Every DER draws one sample per primary period (5.4 million in a minute of the case study),
//! so the streams are xoshiro256++ generators, several times cheaper than ChaCha8 per draw,
//! each seeded from the DER's ChaCha sub-stream of the run's seed.

use crate::rng::{Purpose, stream};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

pub struct Noise {
    /// σ [V rms].
    sigma: f64,
    streams: Vec<Xoshiro256PlusPlus>,
}

impl Noise {
    pub fn new(seed: u64, ders: usize, sigma: f64) -> Noise {
        Noise {
            sigma,
            streams: (0..ders as u64)
                .map(|u| Xoshiro256PlusPlus::from_rng(&mut stream(seed, Purpose::Noise, u)))
                .collect(),
        }
    }

    /// One noise sample [V] for DER `u`.
    #[inline]
    pub fn sample(&mut self, u: usize) -> f64 {
        if self.sigma == 0.0 {
            return 0.0;
        }
        let z: f64 = self.streams[u].sample(StandardNormal);
        self.sigma * z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn has_the_configured_spread() {
        let mut n = Noise::new(3, 2, 0.05);
        let xs: Vec<f64> = (0..100_000).map(|_| n.sample(1)).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        // Standard errors: σ/√n for the mean, ≈ σ²·√(2/n) for the variance.
        assert!(mean.abs() < 5.0 * 0.05 / 316.0, "mean {mean}");
        assert!(
            (var - 0.0025).abs() < 5.0 * 0.0025 * (2.0f64 / 1e5).sqrt(),
            "var {var}"
        );
        assert_eq!(Noise::new(3, 2, 0.0).sample(0), 0.0);
    }
}
