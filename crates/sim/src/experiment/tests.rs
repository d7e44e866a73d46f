//! Tests of the experiments against independent computations, and of sharding and threads.

mod independent;
mod sharding;

use super::{Header, Kind};
use crate::scenario::CASE_STUDY;

/// The realizations experiment on the case study with `n` draws and `seed`.
fn realizations_header(seed: u64, n: u64) -> Header {
    Header::new(Kind::Realizations, CASE_STUDY.to_string(), seed, n, None)
}

/// The topologies experiment on the case study.
fn topologies_header(seed: u64, graphs: u64, n: u64) -> Header {
    Header::new(
        Kind::Topologies,
        CASE_STUDY.to_string(),
        seed,
        n,
        Some(graphs),
    )
}
