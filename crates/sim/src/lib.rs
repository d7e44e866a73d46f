//! The sdmg co-simulation, in four layers (docs/architecture.md; a module imports from its own
//! layer or a lower one, `scripts/modgraph crates/sim/src` checks it):
//!
//! - base: [`keys`] (what every event parser reads through, and [`keys::ScenarioError`]),
//!   [`rng`] (seeded streams), [`wireless`] (unit-disk geometry);
//! - input: [`scenario`] (the TOML format, its defaults, validation, the power-talk channel it
//!   commissions), [`attack`] (one file per attack: its keys and its behaviour, and the
//!   registry), [`selection`] and [`generation`] (the tertiary level's inputs), [`ptch`] (the
//!   dimensioning report);
//! - output: [`series`] (the time-series schema and its sinks), [`summary`], [`table`] (typed
//!   tables and their CSV and Parquet writers), [`metrics`];
//! - runtime: [`world`] (the co-simulation loop), [`channel`] (the wireless data plane),
//!   [`network`] (the scenario's grid for `sdmg-grid`), [`noise`].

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
