//! The paper's Monte-Carlo experiments on the voltage-source-set selection (Results,
//! "DVSSS and control quality improvement"), as sweeps that shard and parallelize without
//! changing their result.
//!
//! - [`realizations`] (Fig. 9): N draws of the capacities `P_M` on the scenario's wireless
//!   graph; DVSSS against the scenario's static set;
//! - [`topologies`] (Fig. 10): G wireless layouts, N draws of `P_M` and `P_d` on each;
//! - [`campaign`]: N random fault variants of the scenario (jammer, losses, load steps,
//!   trips), each simulated under DVSSS and under the static set;
//! - [`shard`]: `--shard K/N` slices, shard files and their merge;
//! - [`stats`]: quartiles, boxplot statistics, empirical CDFs; [`draw`]: the random draws.
//!
//! An experiment is a pure function of its [`Header`] (scenario text, seed, sizes): record
//! `i` of the index range depends on the seed and `i` only (its own random stream, see
//! [`crate::rng`]), records are collected in index order whatever the thread count, and
//! every statistic is reduced from the full record list in index order. So one run, any
//! thread count, and any set of shards merged give the same bytes.

mod error;
mod header;
mod sweep;

pub mod campaign;
pub mod draw;
pub mod realizations;
pub mod shard;
pub mod stats;
pub mod topologies;

#[cfg(test)]
mod tests;

pub use error::ExperimentError;
pub use header::{CampaignParams, Header, Kind, MAX_INDEX};
pub use sweep::{compute, run};

use serde::Serialize;
use serde::de::DeserializeOwned;

/// An experiment as an index range `0..len()` of independent records and a reduction of
/// all of them into the result.
pub trait Experiment: Sync {
    /// What one index produces; shard files hold these.
    type Record: Serialize + DeserializeOwned + Send;
    /// The reduced result.
    type Output: Send;

    /// The fewest records a worker takes at once: batches keep the scheduling overhead of
    /// records that take microseconds small; records that take long want 1.
    const BATCH: usize = 16;

    /// What the experiment is; shards of one experiment have equal headers.
    fn header(&self) -> &Header;

    /// Number of indices.
    fn len(&self) -> u64;

    /// Whether the index range is empty (never, for a validated experiment).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The record of index `i` (`i < len()`); a function of the header and `i` only.
    fn record(&self, i: u64) -> Result<Self::Record, ExperimentError>;

    /// The index a record was computed for.
    fn index_of(record: &Self::Record) -> u64;

    /// The result from every record, in index order (`records[i]` is index `i`).
    fn finish(&self, records: &[Self::Record]) -> Result<Self::Output, ExperimentError>;
}

/// `[min, max]` [W] of the capacity draws, as reported.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GenerationOut {
    /// p_min [W]
    pub min: f64,
    /// p_max [W]
    pub max: f64,
}

/// `P_d ~ N(μ, σ²)` [W], as reported.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DemandOut {
    /// μ [W]
    pub mean: f64,
    /// σ [W]
    pub std: f64,
}
