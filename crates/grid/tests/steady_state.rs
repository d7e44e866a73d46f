//! Transient steady state vs the DC operating point, and the DC solver vs independent checks.

mod common;

use common::network;
use sdmg_grid::{
    DcSolution, Network, NetworkBuilder, SolverChoice, TerminalModel, Transient, dc_operating_point,
};

/// A meshed 6-bus network: a ring 0-1-2-3-4-5 with chords 0-3 and 1-4, mixed L = 0 and
/// L > 0 lines, bus 2 a resistive junction (C = 0) with a load, bus 5 a junction reached
/// through L = 0 lines only, terminals on 4 buses.
fn meshed6() -> Network {
    let caps = [2.2e-3, 1.0e-3, 0.0, 1.5e-3, 0.8e-3, 0.0];
    let lines = [
        (0, 1, 0.05, 60e-6),
        (1, 2, 0.08, 0.0),
        (2, 3, 0.04, 40e-6),
        (3, 4, 0.10, 0.0),
        (4, 5, 0.06, 0.0),
        (5, 0, 0.07, 0.0),
        (0, 3, 0.12, 100e-6),
        (1, 4, 0.09, 80e-6),
    ];
    let loads = [(2, 12.0), (4, 20.0), (5, 30.0), (1, 25.0)];
    network(&caps, &lines, &loads, &[0, 1, 3, 4])
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

/// Max KCL residual over the buses of a DC solution [A], and the largest current [A].
fn kcl_residual(net: &Network, dc: &DcSolution) -> (f64, f64) {
    let mut res = vec![0.0; net.n_buses()];
    let mut scale: f64 = 0.0;
    for (t, &i) in net.terminals().iter().zip(&dc.terminal_currents) {
        res[t.bus] += i;
        scale = scale.max(i.abs());
    }
    for (l, &i) in net.loads().iter().zip(&dc.load_currents) {
        res[l.bus] -= i;
        scale = scale.max(i.abs());
    }
    for (l, &i) in net.lines().iter().zip(&dc.line_currents) {
        res[l.from] -= i;
        res[l.to] += i;
        scale = scale.max(i.abs());
    }
    (res.iter().fold(0.0f64, |m, r| m.max(r.abs())), scale)
}

#[test]
fn transient_steady_state_equals_dc_operating_point() {
    let net = meshed6();
    let u = [30.0, 10.0, 25.0, 12.0];
    let models: Vec<TerminalModel> = u.iter().map(|&i| TerminalModel::Current(i)).collect();
    let dc = dc_operating_point(&net, &models, &net.nominal_load_resistances()).unwrap();
    for choice in [SolverChoice::Dense, SolverChoice::Sparse] {
        // From zero: converge (slowest mode τ ≈ ΣC · R_eq ≈ 30 ms; 1.5 s is ≈ 50 τ).
        let mut sim = Transient::with_solver(&net, 1e-4, choice).unwrap();
        for _ in 0..15_000 {
            sim.step(&u).unwrap();
        }
        let mut worst: f64 = 0.0;
        for (b, &v) in sim.bus_voltages().iter().enumerate() {
            worst = worst.max(rel(v, dc.bus_voltages[b]));
        }
        for (l, &i) in sim.line_currents().iter().enumerate() {
            worst = worst.max(rel(i, dc.line_currents[l]));
        }
        for (k, &i) in sim.load_currents().iter().enumerate() {
            worst = worst.max(rel(i, dc.load_currents[k]));
        }
        eprintln!("{choice:?}: steady state vs DC, max relative deviation {worst:.2e}");
        assert!(worst < 1e-9, "{choice:?}: {worst}");

        // From the DC point: stays (it is the exact fixed point of the scheme).
        let mut sim = Transient::with_solver(&net, 1e-4, choice).unwrap();
        sim.set_state_from_dc(&dc).unwrap();
        for _ in 0..1000 {
            sim.step(&u).unwrap();
        }
        for (b, &v) in sim.bus_voltages().iter().enumerate() {
            assert!(rel(v, dc.bus_voltages[b]) < 1e-12, "bus {b}");
        }
        for (l, &i) in sim.line_currents().iter().enumerate() {
            assert!(rel(i, dc.line_currents[l]) < 1e-12, "line {l}");
        }
    }
}

/// The converter in the loop: droop-controlled terminals fed back explicitly every step,
/// u_j = (E_j − v_bus)/r_j, settle at the Thevenin DC operating point.
#[test]
fn droop_feedback_settles_at_thevenin_dc_point() {
    let net = meshed6();
    let models = [
        TerminalModel::Thevenin {
            emf: 380.0,
            resistance: 0.385,
        },
        TerminalModel::Thevenin {
            emf: 381.0,
            resistance: 0.5,
        },
        TerminalModel::Current(20.0),
        TerminalModel::Norton {
            current: 15.0,
            conductance: 1.0 / 50.0,
        },
    ];
    let dc = dc_operating_point(&net, &models, &net.nominal_load_resistances()).unwrap();
    let mut sim = Transient::new(&net, 1e-4).unwrap();
    sim.set_uniform_voltage(370.0).unwrap();
    let mut u = [0.0; 4];
    for _ in 0..20_000 {
        let v = sim.bus_voltages();
        for (j, (t, m)) in net.terminals().iter().zip(&models).enumerate() {
            u[j] = match *m {
                TerminalModel::Thevenin { emf, resistance } => (emf - v[t.bus]) / resistance,
                TerminalModel::Current(i) => i,
                TerminalModel::Norton {
                    current,
                    conductance,
                } => current - conductance * v[t.bus],
            };
        }
        sim.step(&u).unwrap();
    }
    for (b, &v) in sim.bus_voltages().iter().enumerate() {
        assert!(
            rel(v, dc.bus_voltages[b]) < 1e-9,
            "bus {b}: {v} vs {}",
            dc.bus_voltages[b]
        );
    }
    for (j, &i) in u.iter().enumerate() {
        assert!((i - dc.terminal_currents[j]).abs() < 1e-6, "terminal {j}");
    }
}

#[test]
fn dc_kcl_residual_is_tiny() {
    for net in [
        meshed6(),
        common::meshed(10, 4, 1),
        common::meshed(200, 5, 2),
    ] {
        let models: Vec<TerminalModel> = (0..net.n_terminals())
            .map(|j| {
                if j % 3 == 0 {
                    TerminalModel::Thevenin {
                        emf: 380.0 + j as f64 * 0.1,
                        resistance: 0.385,
                    }
                } else {
                    TerminalModel::Current(5.0 + j as f64)
                }
            })
            .collect();
        let dc = dc_operating_point(&net, &models, &net.nominal_load_resistances()).unwrap();
        let (res, scale) = kcl_residual(&net, &dc);
        eprintln!(
            "{} buses: KCL residual {res:.2e} A (currents up to {scale:.1} A)",
            net.n_buses()
        );
        assert!(res < 1e-9 * scale.max(1.0), "KCL residual {res}");
        for (t, (m, &i)) in net
            .terminals()
            .iter()
            .zip(models.iter().zip(&dc.terminal_currents))
        {
            if let TerminalModel::Thevenin { emf, resistance } = *m {
                assert!((dc.bus_voltages[t.bus] - (emf - resistance * i)).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn dc_two_bus_by_hand() {
    // Bus 0: a 400 V source behind 1 Ω; line 1 Ω (+ inductance, shorted in DC); bus 1: 8 Ω.
    let mut nb = NetworkBuilder::new();
    let b0 = nb.add_bus(1e-3);
    let b1 = nb.add_bus(0.0);
    nb.add_line(b0, b1, 1.0, 1e-3);
    nb.add_load(b1, 8.0);
    nb.add_terminal(b0);
    let net = nb.build().unwrap();
    let dc = dc_operating_point(
        &net,
        &[TerminalModel::Thevenin {
            emf: 400.0,
            resistance: 1.0,
        }],
        &[8.0],
    )
    .unwrap();
    // i = 400 / (1 + 1 + 8) = 40 A.
    assert!((dc.terminal_currents[0] - 40.0).abs() < 1e-12);
    assert!((dc.line_currents[0] - 40.0).abs() < 1e-12);
    assert!((dc.bus_voltages[b0] - 360.0).abs() < 1e-12);
    assert!((dc.bus_voltages[b1] - 320.0).abs() < 1e-12);
    assert!((dc.load_currents[0] - 40.0).abs() < 1e-12);

    // Current source 10 A at bus 0 with 10 Ω there, 1 Ω line, 10 Ω at bus 1:
    // v0 = 10 · (10 ∥ 11) = 110/21 · 10, v1 = v0 · 10/11.
    let mut nb = NetworkBuilder::new();
    let b0 = nb.add_bus(0.0);
    let b1 = nb.add_bus(0.0);
    nb.add_line(b1, b0, 1.0, 0.0); // reversed direction: current from 1 to 0 is negative
    nb.add_load(b0, 10.0);
    nb.add_load(b1, 10.0);
    nb.add_terminal(b0);
    let net = nb.build().unwrap();
    let dc = dc_operating_point(&net, &[TerminalModel::Current(10.0)], &[10.0, 10.0]).unwrap();
    let v0 = 10.0 * 110.0 / 21.0;
    assert!((dc.bus_voltages[b0] - v0).abs() < 1e-12);
    assert!((dc.bus_voltages[b1] - v0 * 10.0 / 11.0).abs() < 1e-12);
    assert!((dc.line_currents[0] + v0 / 11.0).abs() < 1e-12);
}

/// The dense-inverse and sparse-LU paths give the same trajectory.
#[test]
fn dense_and_sparse_transients_agree() {
    let net = common::meshed(24, 4, 7);
    let u = common::injections_for(&net, 1.0);
    let mut d = Transient::with_solver(&net, 1e-4, SolverChoice::Dense).unwrap();
    let mut s = Transient::with_solver(&net, 1e-4, SolverChoice::Sparse).unwrap();
    assert!(d.uses_dense_solver() && !s.uses_dense_solver());
    for k in 0..2000 {
        let scale = if k < 1000 { 1.0 } else { 0.7 };
        let uk: Vec<f64> = u.iter().map(|x| x * scale).collect();
        d.step(&uk).unwrap();
        s.step(&uk).unwrap();
    }
    for (a, b) in d.bus_voltages().iter().zip(s.bus_voltages()) {
        assert!(rel(*a, *b) < 1e-10);
    }
    for (a, b) in d.line_currents().iter().zip(s.line_currents()) {
        assert!(rel(*a, *b) < 1e-10);
    }
}

/// The scalar fast path of the single-bus case equals the general path (forced by the sparse
/// solver) step for step, through load changes.
#[test]
fn single_bus_fast_path_matches_general_path() {
    let net = common::single_bus_9_terminals();
    let mut fast = Transient::new(&net, 1e-4).unwrap();
    let mut general = Transient::with_solver(&net, 1e-4, SolverChoice::Sparse).unwrap();
    for sim in [&mut fast, &mut general] {
        sim.set_uniform_voltage(380.0).unwrap();
    }
    for k in 0..5000u32 {
        if k == 2500 {
            fast.set_load_resistance(0, 7.0).unwrap();
            general.set_load_resistance(0, 7.0).unwrap();
        }
        let u: Vec<f64> = (0..9).map(|j| 4.0 + ((k + j) as f64 * 0.1).sin()).collect();
        fast.step(&u).unwrap();
        general.step(&u).unwrap();
        assert!(
            rel(fast.bus_voltages()[0], general.bus_voltages()[0]) < 1e-12,
            "step {k}"
        );
        assert!(rel(fast.load_currents()[0], general.load_currents()[0]) < 1e-12);
    }
    assert_eq!(fast.time(), general.time());
}

/// Terminals listed in any bus order give the same result as sorted ones.
#[test]
fn terminal_order_does_not_matter() {
    let build = |reversed: bool| {
        let mut nb = NetworkBuilder::new();
        for c in [1e-3, 2e-3, 0.0] {
            nb.add_bus(c);
        }
        nb.add_line(0, 1, 0.1, 50e-6);
        nb.add_line(1, 2, 0.1, 0.0);
        nb.add_load(2, 10.0);
        let buses = [0, 1, 0, 2, 1];
        let order: Vec<usize> = if reversed {
            buses.iter().rev().copied().collect()
        } else {
            buses.to_vec()
        };
        for b in order {
            nb.add_terminal(b);
        }
        nb.build().unwrap()
    };
    let mut a = Transient::new(&build(false), 1e-4).unwrap();
    let mut b = Transient::new(&build(true), 1e-4).unwrap();
    let u = [10.0, 5.0, 7.0, 3.0, 1.0];
    let u_rev: Vec<f64> = u.iter().rev().copied().collect();
    for _ in 0..500 {
        a.step(&u).unwrap();
        b.step(&u_rev).unwrap();
    }
    for (x, y) in a.bus_voltages().iter().zip(b.bus_voltages()) {
        assert!(rel(*x, *y) < 1e-12);
    }
}
