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

/// 10 meshed buses, all capacitive (dense inverse).
#[divan::bench]
fn meshed_10(bencher: Bencher) {
    bench_steps(bencher, common::meshed(10, 0, 10), SolverChoice::Auto);
}

/// 10 meshed buses, every 4th a C = 0 junction (dense inverse + algebraic subsystem).
#[divan::bench]
fn meshed_10_with_junctions(bencher: Bencher) {
    bench_steps(bencher, common::meshed(10, 4, 10), SolverChoice::Auto);
}

/// 10 meshed buses through the sparse LU (for comparison with the dense path).
#[divan::bench]
fn meshed_10_sparse(bencher: Bencher) {
    bench_steps(bencher, common::meshed(10, 0, 10), SolverChoice::Sparse);
}

/// 200 meshed buses, all capacitive (sparse LU).
#[divan::bench]
fn meshed_200(bencher: Bencher) {
    bench_steps(bencher, common::meshed(200, 0, 200), SolverChoice::Auto);
}

/// 200 meshed buses, every 4th a C = 0 junction (sparse LU + algebraic subsystem).
#[divan::bench]
fn meshed_200_with_junctions(bencher: Bencher) {
    bench_steps(bencher, common::meshed(200, 4, 200), SolverChoice::Auto);
}

/// 200 meshed buses through the dense inverse (for comparison with the sparse path).
#[divan::bench]
fn meshed_200_dense(bencher: Bencher) {
    bench_steps(bencher, common::meshed(200, 0, 200), SolverChoice::Dense);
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
#[divan::bench(args = [16, 32, 48, 64, 96, 128])]
fn crossover_dense(bencher: Bencher, n: usize) {
    bench_steps(bencher, common::meshed(n, 0, n as u64), SolverChoice::Dense);
}

/// See [`crossover_dense`].
#[divan::bench(args = [16, 32, 48, 64, 96, 128])]
fn crossover_sparse(bencher: Bencher, n: usize) {
    bench_steps(
        bencher,
        common::meshed(n, 0, n as u64),
        SolverChoice::Sparse,
    );
}
