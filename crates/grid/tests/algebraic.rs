//! Buses without capacitance: algebraic junctions (with and without converter terminals)
//! and floating junctions between inductive lines.

mod common;

use common::{assert_at_dc, assert_halving_divides, network};
use sdmg_grid::{Network, TerminalModel, Transient, dc_operating_point};

/// 0 (C) --RL-- 1 (C = 0, load, terminal) --R-- 2 (C) --RL-- 3 (C = 0, floating) --RL-- 0.
fn net() -> Network {
    let lines = [
        (0, 1, 0.05, 60e-6),
        (1, 2, 0.08, 0.0),
        (2, 3, 0.04, 40e-6),
        (3, 0, 0.06, 30e-6),
    ];
    network(
        &[2e-3, 0.0, 1e-3, 0.0],
        &lines,
        &[(1, 10.0), (2, 25.0)],
        &[0, 1],
    )
}

/// A commanded injection that changes every step (as a controller's output does).
fn command(k: u64) -> [f64; 2] {
    let t = k as f64;
    [30.0 + 5.0 * (t * 0.37).sin(), 8.0 + 3.0 * (t * 0.71).cos()]
}

fn kcl_at_junction(sim: &Transient, u1: f64) -> f64 {
    // Into bus 1: line 0 current, terminal 1; out: line 1 current, load 0.
    sim.line_currents()[0] + u1 - sim.line_currents()[1] - sim.load_currents()[0]
}

/// Runs with the command held over each coarse step of `h_coarse`, split into `sub` steps.
fn run(h_coarse: f64, sub: u32, coarse_steps: u64) -> Vec<Vec<f64>> {
    let n = net();
    let mut sim = Transient::new(&n, h_coarse / sub as f64).unwrap();
    sim.set_uniform_voltage(300.0).unwrap();
    let mut out = Vec::new();
    for k in 0..coarse_steps {
        let u = command(k);
        for _ in 0..sub {
            sim.step(&u).unwrap();
            // The junction voltage is consistent with the states and the held input.
            assert!(kcl_at_junction(&sim, u[1]).abs() < 1e-9);
        }
        let mut row = sim.bus_voltages().to_vec();
        row.extend_from_slice(sim.line_currents());
        out.push(row);
    }
    out
}

#[test]
fn junction_with_terminal_converges_at_second_order() {
    let h = 1e-4;
    let steps = 200;
    let reference = run(h, 64, steps);
    let mut errors = Vec::new();
    for sub in [1u32, 2, 4] {
        let r = run(h, sub, steps);
        let err = r
            .iter()
            .zip(&reference)
            .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
            .fold(0.0f64, f64::max);
        eprintln!("junction network, h/{sub}: max error vs h/64 reference {err:.3e}");
        errors.push(err);
    }
    assert_halving_divides(&errors, 3.5..4.5);
}

#[test]
fn junctions_reach_the_dc_point() {
    let n = net();
    let u = [30.0, 8.0];
    let dc = dc_operating_point(
        &n,
        &u.map(TerminalModel::Current),
        &n.nominal_load_resistances(),
    )
    .unwrap();
    let mut sim = Transient::new(&n, 1e-4).unwrap();
    for _ in 0..20_000 {
        sim.step(&u).unwrap();
    }
    assert_at_dc(sim.bus_voltages(), &dc.bus_voltages, 1e-9);
    // Starting from the DC point (held injections set first: the junction carries one).
    let mut sim = Transient::new(&n, 1e-4).unwrap();
    sim.set_held_injections(&u).unwrap();
    sim.set_state_from_dc(&dc).unwrap();
    assert!((sim.bus_voltages()[1] - dc.bus_voltages[1]).abs() < 1e-9);
    for _ in 0..100 {
        sim.step(&u).unwrap();
    }
    assert_at_dc(sim.bus_voltages(), &dc.bus_voltages, 1e-10);
}
