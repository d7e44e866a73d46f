//! The controller that runs on each power-electronic converter (PEC) of a DC microgrid.
//!
//! It is a sans-IO state machine: it never reads a clock, opens a socket or draws a random
//! number of its own. The caller feeds it measurements, packets and time, and polls it for
//! converter commands and outgoing packets. The same code therefore runs in the simulator
//! (`sdmg-sim`) and, later, in a networked runtime.
//!
//! Modules are named for the concepts of the paper (Danzi et al., *Software-Defined
//! Microgrid Control for Resilience Against Cyber Attacks*):
//! - [`agent`]: the per-DER state machine tying the levels together;
//! - [`primary`]: droop + PI voltage loop of a voltage-source converter;
//! - [`secondary`]: robust broadcast gossip and the two secondary PI loops;
//! - [`selection`]: the voltage-source-set selection (Alg. 1) and the quality metric `J^cq`;
//! - [`dvsss`]: the tertiary timeline: discovery, the power-talk channel, selection, mode;
//! - [`powertalk`]: signalling over the DC bus: PHY, frames, CSMA and token phases, views.

pub mod agent;
pub mod auth;
pub mod dvsss;
pub mod fuzz;
pub mod host;
pub mod packet;
pub mod pi;
pub mod powertalk;
pub mod primary;
pub mod secondary;
pub mod selection;
#[cfg(test)]
mod testing;
pub mod time;
pub mod watchdog;

pub use agent::{Agent, AgentConfig, Commissioning, Input, Mode, Output, Role, Timer};
pub use packet::{Gossip, Hello, Packet};
pub use time::Instant;
