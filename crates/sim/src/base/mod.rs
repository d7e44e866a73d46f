//! Layer 0, base: what every other layer reads through. A module here imports from no other
//! layer.

pub mod keys;
pub mod rng;
pub mod wireless;
