//! Attackers of the wireless data plane. One file per kind of attack.

pub mod jammer;

pub use jammer::Jammer;
