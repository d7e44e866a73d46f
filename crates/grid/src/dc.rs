//! The DC steady state of a [`Network`]: capacitors open, inductors short (equations in
//! [`crate::equations`]). Used as an oracle for the transient solver and for the ideal-case
//! metric (every terminal a droop-controlled voltage source, `v = v_ref − r i`).

use crate::equations::{
    bus_load_conductance, check_grounded, dc_matrix, load_conductances, network_pattern,
};
use crate::error::{Analysis, Element, GridError};
use crate::linsolve::{LinearSolver, SolverChoice};
use crate::model::{Bound, Network, check_len, check_load_resistance, check_value};

/// How a converter terminal behaves in the DC steady state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TerminalModel {
    /// An ideal current source: `I` \[A\] into the bus (a current-source-controlled converter,
    /// or the steady value of a commanded injection).
    Current(f64),
    /// A voltage source `E` \[V\] behind a resistance `r` \[Ω\] (finite, `> 0`): the terminal
    /// current into the bus is `(E − v)/r`. A droop-controlled voltage-source converter
    /// `v = v_ref − r_u i_u` is `Thevenin { emf: v_ref, resistance: r_u }`.
    Thevenin {
        /// `E`, the open-circuit voltage \[V\] (`v_ref` of a droop).
        emf: f64,
        /// `r`, the source resistance \[Ω\] (the virtual droop resistance `r_u`).
        resistance: f64,
    },
    /// A current source `I_N` \[A\] in parallel with a conductance `G_N` \[S\] (finite, `> 0`):
    /// the terminal current into the bus is `I_N − G_N v` (the paper's CSC model, a current
    /// generator with internal resistance `r_d = 1/G_N`).
    Norton {
        /// `I_N`, the short-circuit current \[A\].
        current: f64,
        /// `G_N`, the parallel conductance \[S\].
        conductance: f64,
    },
}

impl TerminalModel {
    /// `(I_eq, G_eq)`: the Norton equivalent, terminal current `I_eq − G_eq v`.
    fn norton(self, index: usize) -> Result<(f64, f64), GridError> {
        let check =
            |quantity, value, bound| check_value(Element::Terminal, index, quantity, value, bound);
        match self {
            TerminalModel::Current(i) => {
                check("current [A]", i, Bound::Finite)?;
                Ok((i, 0.0))
            }
            TerminalModel::Thevenin { emf, resistance } => {
                check("emf [V]", emf, Bound::Finite)?;
                check("resistance [Ω]", resistance, Bound::Positive)?;
                Ok((emf / resistance, 1.0 / resistance))
            }
            TerminalModel::Norton {
                current,
                conductance,
            } => {
                check("current [A]", current, Bound::Finite)?;
                check("conductance [S]", conductance, Bound::Positive)?;
                Ok((current, conductance))
            }
        }
    }
}

/// A DC operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct DcSolution {
    /// Bus voltages `v_b` \[V\], by bus index.
    pub bus_voltages: Vec<f64>,
    /// Line currents `i_l = (v_f − v_t)/R_l` \[A\], from → to, by line index.
    pub line_currents: Vec<f64>,
    /// Terminal currents into their bus \[A\], by terminal index.
    pub terminal_currents: Vec<f64>,
    /// Load currents `v_b / R_k` \[A\], by load index.
    pub load_currents: Vec<f64>,
}

/// Solves the DC steady state of `net` with the given terminal models (one per terminal) and
/// load resistances `R_k` \[Ω\] (one per load, `> 0`, `f64::INFINITY` for an open load).
///
/// Errors: [`GridError::LengthMismatch`], [`GridError::InvalidValue`], and
/// [`GridError::Singular`] when a connected part of the network has neither a load nor a
/// Thevenin/Norton terminal (its voltage is undetermined in DC; its lowest bus is named).
pub fn dc_operating_point(
    net: &Network,
    terminals: &[TerminalModel],
    load_resistances: &[f64],
) -> Result<DcSolution, GridError> {
    check_len(
        "terminal models (one per terminal)",
        net.n_terminals(),
        terminals.len(),
    )?;
    check_len("load resistances", net.n_loads(), load_resistances.len())?;
    for (k, &r) in load_resistances.iter().enumerate() {
        check_load_resistance(k, r)?;
    }
    let norton: Vec<(f64, f64)> = terminals
        .iter()
        .enumerate()
        .map(|(j, t)| t.norton(j))
        .collect::<Result<_, _>>()?;
    let load_g = load_conductances(load_resistances);
    let mut shunt = bus_load_conductance(net, &load_g);
    let mut rhs = vec![0.0; net.n_buses()];
    for (t, &(i_eq, g_eq)) in net.terminals().iter().zip(&norton) {
        shunt[t.bus] += g_eq;
        rhs[t.bus] += i_eq;
    }
    let grounded: Vec<bool> = shunt.iter().map(|&g| g > 0.0).collect();
    check_grounded(net, &grounded, Analysis::Dc)?;
    let pattern = network_pattern(net);
    let y = dc_matrix(net, &shunt, &pattern);
    let mut solver = LinearSolver::new(&y, SolverChoice::Auto, Analysis::Dc)?;
    let mut v = vec![0.0; net.n_buses()];
    solver.solve(&rhs, &mut v);
    if !v.iter().all(|x| x.is_finite()) {
        return Err(GridError::NumericallySingular {
            analysis: Analysis::Dc,
        });
    }
    let line_currents = net
        .lines()
        .iter()
        .map(|l| (v[l.from] - v[l.to]) / l.resistance)
        .collect();
    let terminal_currents = net
        .terminals()
        .iter()
        .zip(&norton)
        .map(|(t, &(i_eq, g_eq))| i_eq - g_eq * v[t.bus])
        .collect();
    let load_currents = net
        .loads()
        .iter()
        .zip(&load_g)
        .map(|(l, &g)| v[l.bus] * g)
        .collect();
    Ok(DcSolution {
        bus_voltages: v,
        line_currents,
        terminal_currents,
        load_currents,
    })
}
