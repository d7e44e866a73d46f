//! Layer 3, runtime: one run in time. Imports from every layer below.

pub mod channel;
pub mod network;
pub mod noise;
pub mod world;
