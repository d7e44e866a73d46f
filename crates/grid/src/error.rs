//! The one error type of the crate: every bad input and every numerical failure is a
//! [`GridError`], never a panic.

use std::fmt;

/// The kind of network element an error refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Element {
    /// A bus (node) of the network.
    Bus,
    /// A line (series R-L branch) between two buses.
    Line,
    /// A constant-resistance load at a bus.
    Load,
    /// A converter terminal (current injection) at a bus.
    Terminal,
}

impl fmt::Display for Element {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Element::Bus => "bus",
            Element::Line => "line",
            Element::Load => "load",
            Element::Terminal => "terminal",
        })
    }
}

/// Which linear system an error about singularity refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Analysis {
    /// The transient nodal system (capacitors as conductances `2C/h`, R-L lines as
    /// their trapezoidal companion conductance).
    Transient,
    /// The DC steady-state system (capacitors open, inductors short).
    Dc,
}

impl fmt::Display for Analysis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Analysis::Transient => "transient",
            Analysis::Dc => "DC",
        })
    }
}

impl Analysis {
    fn singular_reason(self) -> &'static str {
        match self {
            Analysis::Transient => {
                "no bus connected to it (through lines) has a capacitance or a load, so its \
                 voltage is undetermined"
            }
            Analysis::Dc => {
                "no bus connected to it (through lines) has a load or a Thevenin terminal, so \
                 its DC voltage is undetermined (capacitors are open in DC)"
            }
        }
    }
}

/// A state quantity of the transient simulation, named in [`GridError::NonFinite`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// The voltage of bus `.0` \[V\].
    BusVoltage(usize),
    /// The current of line `.0` \[A\].
    LineCurrent(usize),
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Quantity::BusVoltage(b) => write!(f, "voltage of bus {b}"),
            Quantity::LineCurrent(l) => write!(f, "current of line {l}"),
        }
    }
}

/// Everything that can go wrong in `sdmg-grid`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GridError {
    /// A network must have at least one bus.
    #[error("the network has no bus")]
    NoBuses,

    /// An element refers to a bus that does not exist.
    #[error("{element} {index} refers to bus {bus}, but the network has {n_buses} buses")]
    BusOutOfRange {
        /// The kind of the element holding the bad reference.
        element: Element,
        /// The index of that element.
        index: usize,
        /// The bad bus index.
        bus: usize,
        /// The number of buses of the network.
        n_buses: usize,
    },

    /// A line from a bus to the same bus.
    #[error("line {line} connects bus {bus} to itself")]
    SelfLoop {
        /// The index of the line.
        line: usize,
        /// The bus at both of its ends.
        bus: usize,
    },

    /// A parameter or input value that is non-finite or out of its range.
    #[error("{element} {index}: {quantity} = {value} is invalid, it must be {expected}")]
    InvalidValue {
        /// The kind of element the value belongs to.
        element: Element,
        /// The index of that element.
        index: usize,
        /// The name of the quantity, with its unit.
        quantity: &'static str,
        /// The rejected value.
        value: f64,
        /// The valid range, in words.
        expected: &'static str,
    },

    /// The time step is non-finite or not positive.
    #[error("time step h = {0} s is invalid, it must be finite and > 0")]
    InvalidTimeStep(f64),

    /// An element index (for example the load of `set_load_resistance`) that does not exist.
    #[error("{element} index {index} is out of range: the network has {count}")]
    IndexOutOfRange {
        /// The kind of element.
        element: Element,
        /// The bad index.
        index: usize,
        /// The number of such elements in the network.
        count: usize,
    },

    /// A slice argument with the wrong length.
    #[error("expected {expected} {what}, got {got}")]
    LengthMismatch {
        /// What the slice holds.
        what: &'static str,
        /// The required length.
        expected: usize,
        /// The given length.
        got: usize,
    },

    /// The nodal system is structurally singular: some bus (the lowest-numbered bus of its
    /// connected component is named) has no path to ground.
    #[error("singular {analysis} system at bus {bus}: {}", analysis.singular_reason())]
    Singular {
        /// The lowest-numbered bus of the floating part of the network.
        bus: usize,
        /// Which system is singular.
        analysis: Analysis,
    },

    /// The numerical factorization failed or produced non-finite factors although the
    /// system is structurally regular (extreme parameter ratios).
    #[error("the {analysis} nodal matrix is numerically singular (extreme parameter ratios?)")]
    NumericallySingular {
        /// Which system failed.
        analysis: Analysis,
    },

    /// A step produced a non-finite state; the state was left as it was before the step.
    #[error("non-finite {quantity} at t = {time} s")]
    NonFinite {
        /// The time at the end of the failed step \[s\].
        time: f64,
        /// The first non-finite quantity found.
        quantity: Quantity,
    },
}
