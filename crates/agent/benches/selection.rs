//! VSC-set selection: the exhaustive Alg. 1 against the branch and bound.
//!
//! `U = 9` is the paper's case study. `U = 16` is a random geometric graph from a fixed
//! seed (see [`random_geometric`]), so every run times the same problem.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{CASE_CAPACITIES, CASE_POSITIONS};
use divan::{Bencher, black_box};
use sdmg_agent::selection::{Demand, Fixed, Problem, select, select_exhaustive};

fn main() {
    divan::main();
}

/// `rho`, the wireless range of the case study [m].
const RHO: f64 = 175.0;

/// The paper's case study: DERs 1..=9, `mu` = 14.44 kW, `sigma` = 1.2 kW, `p_abs` = 0.01.
fn case_study() -> Problem {
    problem(&CASE_POSITIONS, CASE_CAPACITIES.to_vec(), 14440.0, 1200.0)
}

/// SplitMix64 (Steele et al.): a tiny deterministic generator, so the bench's problem never
/// changes with a version of `rand`.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 bits.
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `U` DERs uniform in a square of side `200 m * sqrt(U)` (600 m .. 800 m for `U` = 9 ..
/// 16, about the case study's density), linked within `rho` = 175 m; capacities uniform in
/// [1, 4] kW, rounded to 10 W (the paper's `p_min`, `p_max`). The demand scales with `U`
/// from the case study as the sum of `U / 9` independent copies would: `mu = 14440 W * U /
/// 9`, `sigma = 1200 W * sqrt(U / 9)`. Then about half the capacity must be VSC, so the
/// branch and bound goes through several cardinalities before the answer (for `SEED`: 6
/// of 16 DERs, `J^cq` = 9.5e-3, just under `p_abs`; 27 links, a 12-DER component).
fn random_geometric(u: usize, seed: u64) -> Problem {
    let mut rng = SplitMix64(seed);
    let side = 200.0 * (u as f64).sqrt();
    let pos: Vec<(f64, f64)> = (0..u)
        .map(|_| (side * rng.unit(), side * rng.unit()))
        .collect();
    let capacity = (0..u)
        .map(|_| (100.0 + 300.0 * rng.unit()).round() * 10.0)
        .collect();
    let scale = u as f64 / 9.0;
    problem(&pos, capacity, 14440.0 * scale, 1200.0 * scale.sqrt())
}

fn problem(pos: &[(f64, f64)], capacity: Vec<f64>, mean: f64, std: f64) -> Problem {
    let n = pos.len();
    let mut links = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            if (pos[a].0 - pos[b].0).hypot(pos[a].1 - pos[b].1) <= RHO {
                links.push((a, b));
            }
        }
    }
    Problem {
        ids: (1..=n as u32).collect(),
        capacity,
        fixed: vec![Fixed::Auto; n],
        links,
        demand: Demand { mean, std },
        p_abs: 0.01,
    }
}

/// The seed of the `U = 16` graph.
const SEED: u64 = 0x5d3c_0016;

fn instance(u: usize) -> Problem {
    match u {
        9 => case_study(),
        _ => random_geometric(u, SEED),
    }
}

#[divan::bench(args = [9, 16])]
fn exhaustive(bencher: Bencher, u: usize) {
    let p = instance(u);
    // Both searches must agree, or the comparison means nothing.
    assert_eq!(select(&p), select_exhaustive(&p));
    bencher.bench_local(|| select_exhaustive(black_box(&p)));
}

#[divan::bench(args = [9, 16])]
fn fast(bencher: Bencher, u: usize) {
    let p = instance(u);
    bencher.bench_local(|| select(black_box(&p)));
}
