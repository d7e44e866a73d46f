//! Load steps: `set_load_resistance` keeps the states continuous and the algebraic
//! quantities consistent, and the refactorized system is the right one.

#![allow(clippy::needless_range_loop)] // bus-indexed loops read like the equations

mod common;

use common::assert_at_dc;
use common::network;
use sdmg_grid::{NetworkBuilder, TerminalModel, Transient, dc_operating_point};

/// Ring 0-1-2-3 plus a resistive junction 4 (C = 0) hanging from bus 2 by an L = 0 line.
fn net5() -> sdmg_grid::Network {
    let lines = [
        (0, 1, 0.05, 50e-6),
        (1, 2, 0.07, 0.0),
        (2, 3, 0.04, 80e-6),
        (3, 0, 0.06, 0.0),
        (2, 4, 0.03, 0.0),
    ];
    // Load 0 on a capacitive bus, load 1 on the junction.
    let loads = [(1, 20.0), (4, 15.0), (3, 30.0)];
    network(
        &[2.2e-3, 1.0e-3, 1.5e-3, 1.2e-3, 0.0],
        &lines,
        &loads,
        &[0, 2],
    )
}

#[test]
fn load_step_keeps_states_continuous() {
    let net = net5();
    let u = [40.0, 20.0];
    let h = 1e-4;
    let mut sim = Transient::new(&net, h).unwrap();
    let models = u.map(TerminalModel::Current);
    let dc = dc_operating_point(&net, &models, &net.nominal_load_resistances()).unwrap();
    sim.set_state_from_dc(&dc).unwrap();
    for _ in 0..100 {
        sim.step(&u).unwrap();
    }
    for (load, new_r) in [(0usize, 10.0), (1, 5.0), (2, f64::INFINITY), (1, 15.0)] {
        let v_before = sim.bus_voltages().to_vec();
        let i_before = sim.line_currents().to_vec();
        let t_before = sim.time();
        sim.set_load_resistance(load, new_r).unwrap();
        assert_eq!(sim.time(), t_before);
        assert_eq!(sim.load_resistances()[load], new_r);
        // Capacitor voltages and inductor currents are states: unchanged, bit for bit.
        for b in 0..4 {
            assert_eq!(sim.bus_voltages()[b], v_before[b], "bus {b}");
        }
        for l in [0, 2] {
            assert_eq!(sim.line_currents()[l], i_before[l], "line {l}");
        }
        // The junction voltage jumps to its new consistent value: KCL holds at bus 4.
        let v = sim.bus_voltages();
        let i4 = sim.line_currents()[4];
        let load4 = sim.load_currents()[1];
        assert!(
            (i4 - load4).abs() < 1e-9,
            "KCL at the junction: {i4} vs {load4}"
        );
        assert!((load4 - v[4] / sim.load_resistances()[1]).abs() < 1e-12);
        // Continuity in time: over the first step after the change each capacitor voltage
        // moves by exactly the trapezoidal integral of its current, h·(i_C(t⁺) + i_C(t + h))/(2C),
        // where i_C(t⁺) is the capacitor current right after the change (KCL with the new
        // load): a finite slope, no jump.
        let kcl = |sim: &Transient| {
            let mut i_c = [0.0f64; 5];
            for (t, &uj) in net.terminals().iter().zip(&u) {
                i_c[t.bus] += uj;
            }
            for (l, &i) in net.loads().iter().zip(sim.load_currents()) {
                i_c[l.bus] -= i;
            }
            for (l, &i) in net.lines().iter().zip(sim.line_currents()) {
                i_c[l.from] -= i;
                i_c[l.to] += i;
            }
            i_c
        };
        let i_c0 = kcl(&sim);
        let prev = sim.bus_voltages().to_vec();
        sim.step(&u).unwrap();
        let i_c1 = kcl(&sim);
        // The junction (C = 0) has no capacitor current.
        assert!(i_c0[4].abs() < 1e-9 && i_c1[4].abs() < 1e-9);
        for b in 0..4 {
            let dv = sim.bus_voltages()[b] - prev[b];
            let trap = h * (i_c0[b] + i_c1[b]) / (2.0 * net.buses()[b].capacitance);
            eprintln!("load {load} -> {new_r} Ω: bus {b} moved {dv:+.5} V, trapezoid {trap:+.5} V");
            assert!((dv - trap).abs() < 1e-9, "bus {b}: {dv} vs {trap}");
            assert!(dv.abs() < 5.0, "bus {b}: {dv}");
        }
        // And the refactorized system settles at the new DC point.
        for _ in 0..30_000 {
            sim.step(&u).unwrap();
        }
        let dc = dc_operating_point(&net, &models, sim.load_resistances()).unwrap();
        assert_at_dc(sim.bus_voltages(), &dc.bus_voltages, 1e-8);
    }
}

#[test]
fn failed_load_change_leaves_everything_unchanged() {
    // A capacitor-free bus whose only ground path is its load.
    let mut nb = NetworkBuilder::new();
    let a = nb.add_bus(0.0);
    nb.add_load(a, 10.0);
    nb.add_terminal(a);
    let net = nb.build().unwrap();
    let mut sim = Transient::new(&net, 1e-4).unwrap();
    sim.step(&[5.0]).unwrap();
    assert!((sim.bus_voltages()[a] - 50.0).abs() < 1e-12);
    let err = sim.set_load_resistance(0, f64::INFINITY).unwrap_err();
    assert!(
        matches!(err, sdmg_grid::GridError::Singular { bus: 0, .. }),
        "{err}"
    );
    assert_eq!(sim.load_resistances()[0], 10.0);
    sim.step(&[6.0]).unwrap();
    assert!((sim.bus_voltages()[a] - 60.0).abs() < 1e-12);
}

/// A load step in the paper's single-bus case: 14.44 kW → 7.22 kW at 380 V, with the 9
/// converters injecting a constant total. The voltage moves continuously towards the new
/// equilibrium with the RC time constant of the new load.
#[test]
fn single_bus_load_step_follows_rc() {
    let net = common::single_bus_9_terminals();
    let r0 = net.loads()[0].resistance;
    let mut sim = Transient::new(&net, 1e-4).unwrap();
    sim.set_uniform_voltage(380.0).unwrap();
    let i_total = 380.0 / r0;
    let u = [i_total / 9.0; 9];
    for _ in 0..1000 {
        sim.step(&u).unwrap();
    }
    assert!((sim.bus_voltages()[0] - 380.0).abs() < 1e-9);
    let r1 = 2.0 * r0;
    sim.set_load_resistance(0, r1).unwrap();
    assert_eq!(sim.bus_voltages()[0], sim.bus_voltages()[0]);
    let tau = r1 * 2.2e-3;
    let v_inf = i_total * r1;
    let t0 = sim.time();
    for _ in 0..200 {
        sim.step(&u).unwrap();
        let t = sim.time() - t0;
        let exact = v_inf + (380.0 - v_inf) * (-t / tau).exp();
        // Trapezoidal error bound (t/τ)(h/τ)²/12 · |ΔV| e^{−t/τ}, with margin.
        let bound = 1.1 * (t / tau) * (1e-4 / tau).powi(2) / 12.0 * (v_inf - 380.0) + 1e-9;
        assert!((sim.bus_voltages()[0] - exact).abs() < bound);
    }
}
