//! Power talk: bits sent over the DC bus by deviating the droop reference.
//!
//! Building blocks, bottom up (see docs/powertalk.md):
//! - [`phy`]: antipodal modulation ([`phy::Burst`]), the averaging sign demodulator,
//!   carrier sensing and the analytical error rates;
//! - [`bits`], [`crc`]: bit strings and the CRC-8 of every frame;
//! - [`frame`]: the contention frame (id, P_{u,M}) and the token message (links, digest);
//! - [`rx`]: reception of one frame with the symbol-level collision rule;
//! - [`view`]: roster (token order), links and the view digests;
//! - [`mac`]: the CSMA contention phase as a state machine per DER;
//! - [`schedule`]: the token schedule of the contention-free phase;
//! - [`station`]: per-DER drivers of both phases, fed one bus-voltage sample at a time;
//! - [`dimensioning`]: B, T^c, T^cf, T^PTCh for the paper's formula and for these frames;
//! - [`capacity`]: P_{u,M} on a 12-bit logarithmic scale, 1 W to 1 MW;
//! - [`resilient`]: the resilient channel (recovery rounds, announcements by interval).

pub mod bits;
pub mod capacity;
pub mod crc;
pub mod dimensioning;
pub mod frame;
pub mod mac;
pub mod phy;
pub mod resilient;
pub mod rx;
pub mod schedule;
pub mod station;
pub mod view;

#[cfg(test)]
mod tests;
