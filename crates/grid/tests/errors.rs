//! Every bad input is a clear `GridError`, never a panic; failed steps leave the state as it was.

use sdmg_grid::{
    Analysis, Bus, Element, GridError, Line, Load, Network, NetworkBuilder, Quantity, Terminal,
    TerminalModel, Transient, dc_operating_point,
};

fn two_bus() -> Network {
    let mut nb = NetworkBuilder::new();
    nb.add_bus(1e-3);
    nb.add_bus(1e-3);
    nb.add_line(0, 1, 0.1, 1e-4);
    nb.add_load(1, 10.0);
    nb.add_terminal(0);
    nb.add_terminal(0);
    nb.build().unwrap()
}

#[test]
fn network_validation() {
    assert_eq!(
        Network::new(vec![], vec![], vec![], vec![]),
        Err(GridError::NoBuses)
    );
    let bus = Bus { capacitance: 1e-3 };
    let line = |from, to, resistance, inductance| Line {
        from,
        to,
        resistance,
        inductance,
    };
    let err = Network::new(vec![bus], vec![line(0, 3, 0.1, 0.0)], vec![], vec![]).unwrap_err();
    assert_eq!(
        err,
        GridError::BusOutOfRange {
            element: Element::Line,
            index: 0,
            bus: 3,
            n_buses: 1
        }
    );
    assert_eq!(
        err.to_string(),
        "line 0 refers to bus 3, but the network has 1 buses"
    );
    assert_eq!(
        Network::new(vec![bus], vec![line(0, 0, 0.1, 0.0)], vec![], vec![]),
        Err(GridError::SelfLoop { line: 0, bus: 0 })
    );
    for (r, l) in [
        (0.0, 0.0),
        (-1.0, 0.0),
        (f64::NAN, 0.0),
        (f64::INFINITY, 0.0),
        (1.0, -1.0),
        (1.0, f64::NAN),
    ] {
        let err = Network::new(vec![bus, bus], vec![line(0, 1, r, l)], vec![], vec![]).unwrap_err();
        assert!(
            matches!(
                err,
                GridError::InvalidValue {
                    element: Element::Line,
                    index: 0,
                    ..
                }
            ),
            "R = {r}, L = {l}: {err}"
        );
    }
    for c in [-1e-3, f64::NAN, f64::INFINITY] {
        let err = Network::new(vec![Bus { capacitance: c }], vec![], vec![], vec![]).unwrap_err();
        assert!(matches!(
            err,
            GridError::InvalidValue {
                element: Element::Bus,
                index: 0,
                ..
            }
        ));
    }
    for r in [0.0, -5.0, f64::NAN] {
        let err = Network::new(
            vec![bus],
            vec![],
            vec![Load {
                bus: 0,
                resistance: r,
            }],
            vec![],
        )
        .unwrap_err();
        assert!(matches!(
            err,
            GridError::InvalidValue {
                element: Element::Load,
                index: 0,
                ..
            }
        ));
    }
    // An open load is fine.
    Network::new(
        vec![bus],
        vec![],
        vec![Load {
            bus: 0,
            resistance: f64::INFINITY,
        }],
        vec![],
    )
    .unwrap();
    let err = Network::new(
        vec![bus],
        vec![],
        vec![Load {
            bus: 1,
            resistance: 1.0,
        }],
        vec![],
    )
    .unwrap_err();
    assert!(matches!(
        err,
        GridError::BusOutOfRange {
            element: Element::Load,
            ..
        }
    ));
    let err = Network::new(vec![bus], vec![], vec![], vec![Terminal { bus: 2 }]).unwrap_err();
    assert!(matches!(
        err,
        GridError::BusOutOfRange {
            element: Element::Terminal,
            bus: 2,
            ..
        }
    ));
}

#[test]
fn singular_transient_network_names_the_bus() {
    // Buses 2 and 3 (C = 0, no load) hang together, isolated from the rest.
    let mut nb = NetworkBuilder::new();
    nb.add_bus(1e-3);
    nb.add_bus(0.0);
    nb.add_bus(0.0);
    nb.add_bus(0.0);
    nb.add_line(0, 1, 0.1, 0.0);
    nb.add_line(3, 2, 0.1, 1e-4);
    let net = nb.build().unwrap();
    let err = Transient::new(&net, 1e-4).unwrap_err();
    assert_eq!(
        err,
        GridError::Singular {
            bus: 2,
            analysis: Analysis::Transient
        }
    );
    assert!(err.to_string().contains("bus 2"), "{err}");
    // In DC the capacitor is open too: bus 0 floats (no load, no source resistance).
    let err = dc_operating_point(&net, &[], &[]).unwrap_err();
    assert_eq!(
        err,
        GridError::Singular {
            bus: 0,
            analysis: Analysis::Dc
        }
    );
}

#[test]
fn bad_time_steps() {
    let net = two_bus();
    for h in [0.0, -1e-4, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(Transient::new(&net, h), Err(GridError::InvalidTimeStep(_))),
            "h = {h}"
        );
    }
    // 2C/h overflows.
    assert!(matches!(
        Transient::new(&net, 1e-320),
        Err(GridError::InvalidTimeStep(_))
    ));
}

#[test]
fn bad_step_inputs_and_indices() {
    let net = two_bus();
    let mut sim = Transient::new(&net, 1e-4).unwrap();
    assert_eq!(
        sim.step(&[1.0]),
        Err(GridError::LengthMismatch {
            what: "injections (one per terminal)",
            expected: 2,
            got: 1
        })
    );
    let err = sim.step(&[1.0, f64::NAN]).unwrap_err();
    assert!(matches!(
        err,
        GridError::InvalidValue {
            element: Element::Terminal,
            index: 1,
            ..
        }
    ));
    assert_eq!(sim.steps(), 0);
    assert_eq!(
        sim.set_load_resistance(5, 1.0),
        Err(GridError::IndexOutOfRange {
            element: Element::Load,
            index: 5,
            count: 1
        })
    );
    assert!(matches!(
        sim.set_load_resistance(0, -1.0),
        Err(GridError::InvalidValue {
            element: Element::Load,
            index: 0,
            ..
        })
    ));
    assert!(matches!(
        sim.set_load_resistances(&[]),
        Err(GridError::LengthMismatch { .. })
    ));
    assert!(matches!(
        sim.set_state(&[1.0], &[0.0]),
        Err(GridError::LengthMismatch { .. })
    ));
    assert!(matches!(
        sim.set_state(&[1.0, f64::INFINITY], &[0.0]),
        Err(GridError::InvalidValue {
            element: Element::Bus,
            index: 1,
            ..
        })
    ));
    assert!(matches!(
        sim.set_state(&[1.0, 1.0], &[f64::NAN]),
        Err(GridError::InvalidValue {
            element: Element::Line,
            index: 0,
            ..
        })
    ));
}

#[test]
fn non_finite_state_is_reported_and_rolled_back() {
    let net = two_bus();
    let mut sim = Transient::new(&net, 1e-4).unwrap();
    sim.set_uniform_voltage(380.0).unwrap();
    sim.step(&[10.0, 10.0]).unwrap();
    let v = sim.bus_voltages().to_vec();
    let i = sim.line_currents().to_vec();
    // Each injection is finite, their sum overflows to +inf.
    let err = sim.step(&[1.7e308, 1.7e308]).unwrap_err();
    match err {
        GridError::NonFinite { time, quantity } => {
            assert!((time - 2e-4).abs() < 1e-15);
            assert_eq!(quantity, Quantity::BusVoltage(0));
        }
        other => panic!("unexpected {other}"),
    }
    assert!(
        err.to_string()
            .starts_with("non-finite voltage of bus 0 at t = ")
    );
    assert_eq!(sim.bus_voltages(), &v[..]);
    assert_eq!(sim.line_currents(), &i[..]);
    assert_eq!(sim.steps(), 1);
    // And it goes on normally.
    sim.step(&[10.0, 10.0]).unwrap();
    assert_eq!(sim.steps(), 2);
}

#[test]
fn dc_input_validation() {
    let net = two_bus();
    let ok = [TerminalModel::Current(1.0), TerminalModel::Current(2.0)];
    assert!(matches!(
        dc_operating_point(&net, &ok[..1], &[10.0]),
        Err(GridError::LengthMismatch { .. })
    ));
    assert!(matches!(
        dc_operating_point(&net, &ok, &[]),
        Err(GridError::LengthMismatch { .. })
    ));
    assert!(matches!(
        dc_operating_point(&net, &ok, &[0.0]),
        Err(GridError::InvalidValue {
            element: Element::Load,
            ..
        })
    ));
    for bad in [
        TerminalModel::Current(f64::NAN),
        TerminalModel::Thevenin {
            emf: 380.0,
            resistance: 0.0,
        },
        TerminalModel::Thevenin {
            emf: f64::INFINITY,
            resistance: 1.0,
        },
        TerminalModel::Norton {
            current: 1.0,
            conductance: -1.0,
        },
    ] {
        let err = dc_operating_point(&net, &[ok[0], bad], &[10.0]).unwrap_err();
        assert!(
            matches!(
                err,
                GridError::InvalidValue {
                    element: Element::Terminal,
                    index: 1,
                    ..
                }
            ),
            "{err}"
        );
    }
    // Opening the only load leaves only current sources: singular in DC.
    let err = dc_operating_point(&net, &ok, &[f64::INFINITY]).unwrap_err();
    assert_eq!(
        err,
        GridError::Singular {
            bus: 0,
            analysis: Analysis::Dc
        }
    );
    // A Thevenin source grounds it again.
    dc_operating_point(
        &net,
        &[
            ok[0],
            TerminalModel::Thevenin {
                emf: 380.0,
                resistance: 0.4,
            },
        ],
        &[f64::INFINITY],
    )
    .unwrap();
    let _ = NetworkBuilder::new();
}
