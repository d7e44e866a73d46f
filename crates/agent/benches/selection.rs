//! VSC-set selection: the exhaustive Alg. 1 against the branch and bound, and the branch
//! and bound (plain and robust rule) from 32 to 255 DERs.
//!
//! `U = 9` is the paper's case study. Every other instance is built from a fixed seed (see
//! [`layout`]), so every run times the same problems.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{CASE_CAPACITIES, CASE_POSITIONS};
use divan::{Bencher, black_box};
use sdmg_agent::selection::{Demand, Fixed, Problem, select, select_exhaustive, select_robust};
use std::time::Instant;

fn main() {
    divan::main();
}

/// `rho`, the wireless range of the case study [m].
const RHO: f64 = 175.0;

/// The paper's case study: DERs 1..=9, `mu` = 14.44 kW, `sigma` = 1.2 kW, `p_abs` = 0.01.
fn case_study() -> Problem {
    problem(
        &CASE_POSITIONS,
        CASE_CAPACITIES.to_vec(),
        14440.0,
        1200.0,
        RHO,
    )
}

/// SplitMix64 (Steele et al.): a tiny deterministic generator, so the bench's problems never
/// change with a version of `rand`.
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

/// How the DERs of a [`layout`] are placed and linked.
#[derive(Clone, Copy, Debug)]
enum Kind {
    /// Uniform in a square of side `200 m * sqrt(U)`, linked within `rho` = 175 m: about the
    /// case study's density (2.4 links per DER on average, several components).
    Sparse,
    /// The same positions linked within `0.75 * side`: about 80 % of all pairs.
    Dense,
    /// The campaign's kind of layout (examples/fourteen-ders.toml): a grid of 150 m x 140 m,
    /// ±30 m of jitter, `rho` = 175 m, so each DER is linked to its grid neighbours; as
    /// square as `U` allows.
    Lattice,
}

/// `U` DERs placed by `kind`; capacities uniform in [1, 4] kW, rounded to 10 W (the paper's
/// `p_min`, `p_max`). The demand scales with `U` from the case study as the sum of `U / 9`
/// independent copies would: `mu = 14440 W * U / 9` (64 % of the mean total capacity),
/// `sigma = 1200 W * sqrt(U / 9)`. Then about 40 % of the capacity must be VSC, so the
/// branch and bound goes through several cardinalities before the answer (for [`SEED`]
/// and `U = 16`, sparse: 6 of 16 DERs, `J^cq` = 9.5e-3, just under `p_abs`; 27 links, a
/// 12-DER component).
fn layout(kind: Kind, u: usize, seed: u64) -> Problem {
    let mut rng = SplitMix64(seed);
    let side = 200.0 * (u as f64).sqrt();
    let columns = (u as f64).sqrt().ceil() as usize;
    let pos: Vec<(f64, f64)> = (0..u)
        .map(|i| match kind {
            Kind::Sparse | Kind::Dense => (side * rng.unit(), side * rng.unit()),
            Kind::Lattice => (
                150.0 * (i % columns) as f64 + 60.0 * rng.unit() - 30.0,
                140.0 * (i / columns) as f64 + 60.0 * rng.unit() - 30.0,
            ),
        })
        .collect();
    let capacity = (0..u)
        .map(|_| (100.0 + 300.0 * rng.unit()).round() * 10.0)
        .collect();
    let scale = u as f64 / 9.0;
    let rho = match kind {
        Kind::Dense => 0.75 * side,
        Kind::Sparse | Kind::Lattice => RHO,
    };
    problem(&pos, capacity, 14440.0 * scale, 1200.0 * scale.sqrt(), rho)
}

fn problem(pos: &[(f64, f64)], capacity: Vec<f64>, mean: f64, std: f64, rho: f64) -> Problem {
    let n = pos.len();
    let mut links = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            if (pos[a].0 - pos[b].0).hypot(pos[a].1 - pos[b].1) <= rho {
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

/// The seed of every single-instance bench beyond the case study.
const SEED: u64 = 0x5d3c_0016;

/// How many seeds (`SEED`, `SEED + 1`, ..) a family bench solves per iteration: its time
/// divided by this is the mean cost of one call on that kind of layout.
const FAMILY: u64 = 16;

fn instance(u: usize) -> Problem {
    match u {
        9 => case_study(),
        _ => layout(Kind::Sparse, u, SEED),
    }
}

fn family(kind: Kind, u: usize) -> Vec<Problem> {
    (0..FAMILY).map(|s| layout(kind, u, SEED + s)).collect()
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

const SIZES: [usize; 4] = [32, 64, 128, 255];

const KINDS: [Kind; 3] = [Kind::Sparse, Kind::Dense, Kind::Lattice];

impl core::fmt::Display for Kind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        core::fmt::Debug::fmt(self, f)
    }
}

/// The problem of `kind` and `U` DERs from [`SEED`].
#[divan::bench(consts = SIZES, args = KINDS)]
fn plain<const U: usize>(bencher: Bencher, kind: Kind) {
    let p = layout(kind, U, SEED);
    bencher.bench_local(|| select(black_box(&p)));
}

/// [`FAMILY`] problems of `kind` per iteration: the typical cost.
#[divan::bench(consts = SIZES, args = [Kind::Dense, Kind::Lattice], sample_count = 20)]
fn family_of<const U: usize>(bencher: Bencher, kind: Kind) {
    let ps = family(kind, U);
    bencher.bench_local(|| ps.iter().map(|p| select(black_box(p))).collect::<Vec<_>>());
}

/// The slowest of the [`FAMILY`] lattices (by the fastest of three timed calls each): the
/// worst case seen.
#[divan::bench(consts = SIZES, sample_count = 20)]
fn slowest_lattice<const U: usize>(bencher: Bencher) {
    let time = |p: &Problem| {
        let start = Instant::now();
        black_box(select(p)).ok();
        start.elapsed()
    };
    let slowest = family(Kind::Lattice, U)
        .into_iter()
        .max_by_key(|p| (0..3).map(|_| time(p)).min())
        .expect("a family has members");
    bencher.bench_local(|| select(black_box(&slowest)));
}

/// The robust rule on the problem of `kind` and `U` DERs from [`SEED`].
#[divan::bench(consts = SIZES, args = [Kind::Dense, Kind::Lattice])]
fn robust<const U: usize>(bencher: Bencher, kind: Kind) {
    let p = layout(kind, U, SEED);
    bencher.bench_local(|| select_robust(black_box(&p)));
}
