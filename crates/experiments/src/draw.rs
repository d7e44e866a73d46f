//! The random draws of the experiments, each from its own seeded stream ([`sdmg_sim::rng`]).
//!
//! The order of the draws within a stream is part of the definition of the experiments (a
//! test re-derives the numbers from it):
//! - a realization's capacities `P_{u,M}` first, one `random_range(p_min..=p_max)` per DER in
//!   scenario (id) order, online or not, as [`sdmg_sim::generation`] draws them;
//! - then, in the topologies experiment, the demand `P_d = μ + σ·z`, `z` by Box–Muller from
//!   two uniforms;
//! - a random layout: one word for the realizations' seed, then `x` and `y` of every DER.

use rand::Rng;
use schemars::JsonSchema;
use sdmg_sim::scenario::Generation;

/// `P_{u,M}` [W] of `ders` DERs, uniform in `[p_min, p_max]`.
pub fn capacities(rng: &mut impl Rng, ders: usize, g: Generation) -> Vec<f64> {
    (0..ders).map(|_| rng.random_range(g.min..=g.max)).collect()
}

/// A standard normal variate `z = sqrt(−2 ln u₁)·cos(2π u₂)` (Box–Muller, cosine branch),
/// `u₁ = 1 − U₁ ∈ (0, 1]`, `u₂ = U₂ ∈ [0, 1)` from two `random::<f64>()` draws `U₁`, `U₂`.
///
/// With libm's `log` and `cos` rather than the platform's, so the draws are the same bits
/// everywhere. `|z| <= sqrt(2·53·ln 2) ≈ 8.6`: no draw is absurd.
pub fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(core::f64::consts::TAU * u2)
}

/// The axis-aligned bounding box of a set of positions [m].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Area {
    /// `[x_min, x_max]` [m]
    pub x: [f64; 2],
    /// `[y_min, y_max]` [m]
    pub y: [f64; 2],
}

impl Area {
    /// The bounding box of `positions` (not empty).
    pub fn around(positions: &[[f64; 2]]) -> Area {
        let mut a = Area {
            x: [f64::INFINITY, f64::NEG_INFINITY],
            y: [f64::INFINITY, f64::NEG_INFINITY],
        };
        for p in positions {
            a.x = [a.x[0].min(p[0]), a.x[1].max(p[0])];
            a.y = [a.y[0].min(p[1]), a.y[1].max(p[1])];
        }
        a
    }
}

/// A random layout: the seed of the layout's realizations, then `ders` positions [m]
/// uniform in `area` (`x` then `y` of each DER).
///
/// # Panics
/// When the area's width or height is not finite (`rand` cannot draw in such a range);
/// [`super::topologies::Topologies::new`] refuses those positions first.
pub fn layout(rng: &mut impl Rng, ders: usize, area: Area) -> (u64, Vec<[f64; 2]>) {
    let seed = rng.next_u64();
    let positions = (0..ders)
        .map(|_| {
            let x = rng.random_range(area.x[0]..=area.x[1]);
            let y = rng.random_range(area.y[0]..=area.y[1]);
            [x, y]
        })
        .collect();
    (seed, positions)
}
