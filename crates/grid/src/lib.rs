//! The DC network of a microgrid in time: buses, lines, loads and converter injections.
//!
//! - [`model`]: the data — [`Network`] (validated) of [`Bus`]es (capacitance `C_b` \[F\]),
//!   [`Line`]s (series `R_l` \[Ω\], `L_l` \[H\]), [`Load`]s (resistance `R_k` \[Ω\]) and converter
//!   [`Terminal`]s (current injections `u_j` \[A\]), built with [`Network::new`] or
//!   [`NetworkBuilder`];
//! - [`equations`]: the DAE, its trapezoidal / zero-order-hold discretization (derived there)
//!   and the nodal matrices;
//! - [`Transient`]: the fixed-step time simulation (`h = T^pc = 1e-4 s` in the paper's case
//!   study), one prefactorized solve per step, no allocation;
//! - [`dc_operating_point`]: the DC steady state with terminals as current sources or
//!   Thevenin/Norton sources (droop-controlled converters), an oracle for the transient.
//!
//! Every bad input or numerical failure is a [`GridError`]; nothing panics.
//!
//! ```
//! use sdmg_grid::{NetworkBuilder, TerminalModel, Transient, dc_operating_point};
//! let mut nb = NetworkBuilder::new();
//! let pcc = nb.add_bus(2.2e-3);
//! let far = nb.add_bus(1.0e-3);
//! nb.add_line(pcc, far, 0.05, 50e-6); // 50 mΩ, 50 µH
//! nb.add_load(far, 10.0);
//! nb.add_terminal(pcc);
//! let net = nb.build().unwrap();
//!
//! // DC oracle: a droop-controlled source, v = 380 V − 0.385 Ω · i.
//! let model = [TerminalModel::Thevenin { emf: 380.0, resistance: 0.385 }];
//! let dc = dc_operating_point(&net, &model, &[10.0]).unwrap();
//!
//! // The transient, started there and fed the same current, stays there.
//! let mut sim = Transient::new(&net, 1e-4).unwrap();
//! sim.set_state_from_dc(&dc).unwrap();
//! for _ in 0..1000 {
//!     sim.step(&dc.terminal_currents).unwrap();
//! }
//! assert!((sim.bus_voltages()[far] - dc.bus_voltages[far]).abs() < 1e-9);
//! ```

pub mod dc;
pub mod equations;
pub mod error;
mod linsolve;
pub mod model;
pub mod transient;

pub use dc::{DcSolution, TerminalModel, dc_operating_point};
pub use error::{Analysis, Element, GridError, Quantity};
pub use linsolve::{DENSE_MAX_NODES, SolverChoice};
pub use model::{Bus, Line, Load, Network, NetworkBuilder, Terminal};
pub use transient::Transient;

#[cfg(test)]
mod tests {
    /// The simulation objects can move to (and be shared with) other threads.
    #[test]
    fn public_types_are_send_and_sync() {
        fn check<T: Send + Sync>() {}
        check::<crate::Network>();
        check::<crate::Transient>();
        check::<crate::DcSolution>();
        check::<crate::GridError>();
    }
}
