//! The sdmg co-simulation: scenario format, wireless channel, attackers, events and metrics.
//!
//! - [`scenario`]: the TOML format, its defaults (the paper's Table II) and validation;
//! - [`network`]: the scenario's electrical data as a `sdmg-grid` network;
//! - [`wireless`], [`channel`], [`attack`]: the data plane's geometry, losses and jammers;
//! - [`world`]: the co-simulation loop; [`summary`], [`series`], [`metrics`]: its outputs;
//! - [`table`]: typed tables (time series, experiments' tables) and their CSV and Parquet
//!   writers;
//! - [`selection`], [`generation`]: the tertiary level's inputs; [`rng`]: seeded streams.

pub mod attack;
pub mod channel;
pub mod generation;
pub mod keys;
pub mod metrics;
pub mod network;
pub mod noise;
pub mod ptch;
pub mod rng;
pub mod scenario;
pub mod selection;
pub mod series;
pub mod summary;
pub mod table;
pub mod wireless;
pub mod world;

pub use series::{DerMode, RowSink};
pub use world::{
    CyberError, CyberLayer, Options, Progress, RunError, RunFailure, Simulation, run, run_partial,
    run_to,
};
