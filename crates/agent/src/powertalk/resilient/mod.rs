//! The resilient power-talk channel: the paper's CSMA contention made to hold in every
//! period, layout and seed (docs/powertalk.md, "Resilient protocol").
//!
//! - [`frames`]: the claim (id, P_{u,M} on a 12-bit log scale) and the announcement;
//! - [`layout`]: θ, the sensing window, the rounds and the announcement phase, the miss
//!   probability;
//! - [`slots`]: the main round, one claim slot per commissioned DER;
//! - [`round`]: one DER in one CSMA recovery round, with differential carrier sensing;
//! - [`announce`]: the announcement schedule (one slot per commissioned DER) and station;
//! - [`ids`]: the commissioned ids, which key the announcement slots;
//! - [`channel`]: the whole channel of one DER and the view it leaves.

pub mod announce;
pub mod channel;
pub mod frames;
pub mod ids;
pub mod layout;
pub mod round;
pub mod slots;
