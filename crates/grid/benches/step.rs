//! `Transient::step` cost: the paper's single bus with 9 converter terminals, and meshed
//! networks of 10 and 200 buses (`cargo bench -p sdmg-grid --bench step`).

#[path = "../tests/common/mod.rs"]
mod common;

use divan::Bencher;
use sdmg_grid::{Network, SolverChoice, Transient};

fn main() {
    divan::main();
}

fn bench_steps(bencher: Bencher, net: Network, choice: SolverChoice) {
    let mut sim = Transient::with_solver(&net, 1e-4, choice).unwrap();
    sim.set_uniform_voltage(380.0).unwrap();
    let u = common::injections_for(&net, 1.0);
    bencher.bench_local(|| {
        sim.step(divan::black_box(&u)).unwrap();
    });
}

/// The main case study: 1 bus, 1 load, 9 terminals (dense 1×1 inverse).
#[divan::bench]
fn single_bus_9_terminals(bencher: Bencher) {
    bench_steps(
        bencher,
        common::single_bus_9_terminals(),
        SolverChoice::Auto,
    );
}

/// A meshed network of `buses` buses (seeded by `buses`), every `junction_every`-th a
/// C = 0 junction (0: none), stepped through `choice`.
#[derive(Clone, Copy)]
struct Meshed {
    buses: usize,
    junction_every: usize,
    choice: SolverChoice,
}

impl Meshed {
    const fn new(buses: usize, junction_every: usize, choice: SolverChoice) -> Meshed {
        Meshed {
            buses,
            junction_every,
            choice,
        }
    }
}

impl std::fmt::Display for Meshed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} buses", self.buses)?;
        if self.junction_every > 0 {
            write!(f, ", every {}th a junction", self.junction_every)?;
        }
        write!(f, ", {:?}", self.choice)
    }
}

/// 10 buses take the dense inverse (plus the algebraic subsystem with junctions), 200 the
/// sparse LU; each size also through the other path, for comparison.
const MESHED: [Meshed; 6] = [
    Meshed::new(10, 0, SolverChoice::Auto),
    Meshed::new(10, 4, SolverChoice::Auto),
    Meshed::new(10, 0, SolverChoice::Sparse),
    Meshed::new(200, 0, SolverChoice::Auto),
    Meshed::new(200, 4, SolverChoice::Auto),
    Meshed::new(200, 0, SolverChoice::Dense),
];

#[divan::bench(args = MESHED)]
fn meshed(bencher: Bencher, m: Meshed) {
    let net = common::meshed(m.buses, m.junction_every, m.buses as u64);
    bench_steps(bencher, net, m.choice);
}

/// The paper's run length: 60 s at h = 1e-4 (600 000 steps) of the single bus.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn single_bus_60_s(bencher: Bencher) {
    let net = common::single_bus_9_terminals();
    let u = [380.0 / net.loads()[0].resistance / 9.0; 9];
    bencher.bench_local(|| {
        let mut sim = Transient::new(&net, 1e-4).unwrap();
        sim.set_uniform_voltage(380.0).unwrap();
        for _ in 0..600_000 {
            sim.step(divan::black_box(&u)).unwrap();
        }
        divan::black_box(sim.bus_voltages()[0])
    });
}

/// Dense inverse vs sparse LU around `DENSE_MAX_NODES` (the automatic switch-over).
fn crossover_cases() -> Vec<Meshed> {
    let sizes = [16, 32, 48, 64, 96, 128];
    [SolverChoice::Dense, SolverChoice::Sparse]
        .into_iter()
        .flat_map(|choice| sizes.map(|n| Meshed::new(n, 0, choice)))
        .collect()
}

/// See [`crossover_cases`].
#[divan::bench(args = crossover_cases())]
fn crossover(bencher: Bencher, m: Meshed) {
    meshed(bencher, m);
}
