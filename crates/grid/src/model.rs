//! The network model: plain, validated data and nothing else.
//!
//! A [`Network`] holds
//! - buses `b = 0..n_b`, each with a capacitance to ground `C_b` \[F\] (`C_b = 0` for a purely
//!   resistive junction; the paper's single bus has `C_DC = 2.2 mF`);
//! - lines `l`, series `R_l` \[Ω\] `> 0` and `L_l` \[H\] `>= 0` from bus `f_l` to bus `t_l`; the line
//!   current `i_l` \[A\] is positive from `f_l` to `t_l`;
//! - loads `k`, a constant resistance `R_k` \[Ω\] from a bus to ground (the nominal value is stored
//!   here, the simulation can change it: load steps); `R_k = +inf` is an open load;
//! - terminals `j`, converter outputs seen as ideal current injections `u_j` \[A\] into a bus,
//!   commanded every step.
//!
//! The equations are in [`crate::equations`], the solvers in [`crate::transient`] and
//! [`crate::dc`].

use crate::error::{Element, GridError};

/// A bus (network node) with its capacitance to ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bus {
    /// `C_b`, capacitance from the bus to ground \[F\], finite and `>= 0`.
    pub capacitance: f64,
}

/// A line: series resistance and inductance between two buses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// `f_l`, the bus the line current leaves (positive direction from → to).
    pub from: usize,
    /// `t_l`, the bus the line current enters.
    pub to: usize,
    /// `R_l`, series resistance \[Ω\], finite and `> 0`.
    pub resistance: f64,
    /// `L_l`, series inductance \[H\], finite and `>= 0` (`0`: a purely resistive line).
    pub inductance: f64,
}

/// A constant-resistance load from a bus to ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Load {
    /// The bus the load is connected to.
    pub bus: usize,
    /// `R_k`, nominal resistance \[Ω\], `> 0`; `f64::INFINITY` is an open (disconnected) load.
    pub resistance: f64,
}

/// A converter terminal: an ideal current injection `u_j` \[A\] into a bus (positive into the bus).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Terminal {
    /// The bus the converter feeds.
    pub bus: usize,
}

/// A validated DC network (see the [module docs](self) for the symbols).
///
/// Construct it with [`Network::new`] or [`NetworkBuilder`]; the fields can only be read.
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    buses: Vec<Bus>,
    lines: Vec<Line>,
    loads: Vec<Load>,
    terminals: Vec<Terminal>,
}

/// Checks a load resistance `R_k` \[Ω\]: `> 0`, `+inf` allowed (open load).
/// What a value of the network must be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Bound {
    Finite,
    /// Finite and `>= 0` (a capacitance, an inductance).
    NonNegative,
    /// Finite and `> 0` (a line's resistance, a conductance).
    Positive,
    /// `> 0`, infinite allowed (a load's resistance: an open load).
    PositiveOrOpen,
}

impl Bound {
    fn holds(self, value: f64) -> bool {
        match self {
            Bound::Finite => value.is_finite(),
            Bound::NonNegative => value.is_finite() && value >= 0.0,
            Bound::Positive => value.is_finite() && value > 0.0,
            Bound::PositiveOrOpen => value > 0.0,
        }
    }

    fn expected(self) -> &'static str {
        match self {
            Bound::Finite => "finite",
            Bound::NonNegative => "finite and >= 0",
            Bound::Positive => "finite and > 0",
            Bound::PositiveOrOpen => "> 0 (f64::INFINITY for an open load)",
        }
    }
}

/// `value`, the `quantity` of `element` number `index`, within `bound`; else the error that
/// names it.
pub(crate) fn check_value(
    element: Element,
    index: usize,
    quantity: &'static str,
    value: f64,
    bound: Bound,
) -> Result<(), GridError> {
    if bound.holds(value) {
        return Ok(());
    }
    Err(GridError::InvalidValue {
        element,
        index,
        quantity,
        value,
        expected: bound.expected(),
    })
}

/// A slice of `what` of length `got` where `expected` were asked for.
#[inline]
pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), GridError> {
    if got == expected {
        return Ok(());
    }
    Err(GridError::LengthMismatch {
        what,
        expected,
        got,
    })
}

/// R_k [Ω] of load `index`: `> 0`, `f64::INFINITY` for an open load.
pub(crate) fn check_load_resistance(index: usize, ohms: f64) -> Result<(), GridError> {
    check_value(
        Element::Load,
        index,
        "resistance [Ω]",
        ohms,
        Bound::PositiveOrOpen,
    )
}

fn check_bus(element: Element, index: usize, bus: usize, n_buses: usize) -> Result<(), GridError> {
    if bus >= n_buses {
        return Err(GridError::BusOutOfRange {
            element,
            index,
            bus,
            n_buses,
        });
    }
    Ok(())
}

impl Network {
    /// Validates and builds a network.
    ///
    /// Errors: no bus, a bus index out of range, a line from a bus to itself, a non-finite or
    /// negative capacitance or inductance, a line resistance that is not finite and `> 0`, a load
    /// resistance that is not `> 0`. Structural singularity depends on the analysis and is
    /// checked by [`crate::Transient::new`] and [`crate::dc_operating_point`].
    pub fn new(
        buses: Vec<Bus>,
        lines: Vec<Line>,
        loads: Vec<Load>,
        terminals: Vec<Terminal>,
    ) -> Result<Self, GridError> {
        let n = buses.len();
        if n == 0 {
            return Err(GridError::NoBuses);
        }
        for (b, bus) in buses.iter().enumerate() {
            let c = bus.capacitance;
            check_value(Element::Bus, b, "capacitance [F]", c, Bound::NonNegative)?;
        }
        for (l, line) in lines.iter().enumerate() {
            check_bus(Element::Line, l, line.from, n)?;
            check_bus(Element::Line, l, line.to, n)?;
            if line.from == line.to {
                return Err(GridError::SelfLoop {
                    line: l,
                    bus: line.from,
                });
            }
            let (r, h) = (line.resistance, line.inductance);
            check_value(Element::Line, l, "resistance [Ω]", r, Bound::Positive)?;
            check_value(Element::Line, l, "inductance [H]", h, Bound::NonNegative)?;
        }
        for (k, load) in loads.iter().enumerate() {
            check_bus(Element::Load, k, load.bus, n)?;
            check_load_resistance(k, load.resistance)?;
        }
        for (j, t) in terminals.iter().enumerate() {
            check_bus(Element::Terminal, j, t.bus, n)?;
        }
        Ok(Self {
            buses,
            lines,
            loads,
            terminals,
        })
    }

    /// The buses, indexed by bus number.
    pub fn buses(&self) -> &[Bus] {
        &self.buses
    }
    /// The lines, indexed by line number.
    pub fn lines(&self) -> &[Line] {
        &self.lines
    }
    /// The loads with their nominal resistances, indexed by load number.
    pub fn loads(&self) -> &[Load] {
        &self.loads
    }
    /// The converter terminals, indexed by terminal number.
    pub fn terminals(&self) -> &[Terminal] {
        &self.terminals
    }
    /// Number of buses `n_b`.
    pub fn n_buses(&self) -> usize {
        self.buses.len()
    }
    /// Number of lines.
    pub fn n_lines(&self) -> usize {
        self.lines.len()
    }
    /// Number of loads.
    pub fn n_loads(&self) -> usize {
        self.loads.len()
    }
    /// Number of converter terminals.
    pub fn n_terminals(&self) -> usize {
        self.terminals.len()
    }
    /// The nominal load resistances `R_k` \[Ω\], in load order.
    pub fn nominal_load_resistances(&self) -> Vec<f64> {
        self.loads.iter().map(|l| l.resistance).collect()
    }
}

/// Incremental construction of a [`Network`]; each `add_*` returns the new element's index.
///
/// ```
/// use sdmg_grid::NetworkBuilder;
/// let mut nb = NetworkBuilder::new();
/// let bus = nb.add_bus(2.2e-3); // C_DC [F]
/// nb.add_load(bus, 10.0); // [Ω]
/// for _ in 0..9 {
///     nb.add_terminal(bus);
/// }
/// let net = nb.build().unwrap();
/// assert_eq!(net.n_terminals(), 9);
/// ```
#[derive(Debug, Clone, Default)]
pub struct NetworkBuilder {
    buses: Vec<Bus>,
    lines: Vec<Line>,
    loads: Vec<Load>,
    terminals: Vec<Terminal>,
}

impl NetworkBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }
    /// Adds a bus with capacitance `C_b` \[F\] to ground.
    pub fn add_bus(&mut self, capacitance: f64) -> usize {
        self.buses.push(Bus { capacitance });
        self.buses.len() - 1
    }
    /// Adds a line from `from` to `to` with series resistance `R` \[Ω\] and inductance `L` \[H\].
    pub fn add_line(&mut self, from: usize, to: usize, resistance: f64, inductance: f64) -> usize {
        self.lines.push(Line {
            from,
            to,
            resistance,
            inductance,
        });
        self.lines.len() - 1
    }
    /// Adds a load of nominal resistance `R` \[Ω\] at `bus`.
    pub fn add_load(&mut self, bus: usize, resistance: f64) -> usize {
        self.loads.push(Load { bus, resistance });
        self.loads.len() - 1
    }
    /// Adds a converter terminal (current injection) at `bus`.
    pub fn add_terminal(&mut self, bus: usize) -> usize {
        self.terminals.push(Terminal { bus });
        self.terminals.len() - 1
    }
    /// Validates everything (see [`Network::new`]).
    pub fn build(self) -> Result<Network, GridError> {
        Network::new(self.buses, self.lines, self.loads, self.terminals)
    }
}
