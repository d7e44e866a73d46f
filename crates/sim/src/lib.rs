//! The sdmg co-simulation, in four layers, one folder each (docs/architecture.md; a module
//! imports from its own layer or a lower one, `scripts/modgraph crates/sim/src` checks it):
//!
//! - base: [`keys`] (what every event parser reads through, and [`keys::ScenarioError`]),
//!   [`rng`] (seeded streams), [`wireless`] (unit-disk geometry);
//! - input: [`scenario`] (the TOML format, its defaults, validation, the power-talk channel it
//!   commissions), [`attack`] (one file per attack: its keys and its behaviour, and the
//!   registry), [`selection`] and [`generation`] (the tertiary level's inputs), [`ptch`] (the
//!   dimensioning report), [`fit`] (whether the channel fits the tertiary period, which a
//!   DVSSS run requires);
//! - output: [`series`] (the time-series schema and its sinks), [`summary`], [`table`] (typed
//!   tables and their CSV and Parquet writers), [`metrics`];
//! - runtime: [`world`] (the co-simulation loop), [`channel`] (the wireless data plane),
//!   [`network`] (the scenario's grid for `sdmg-grid`), [`noise`].

pub mod base;
pub mod input;
pub mod output;
pub mod runtime;

// Each module by its own name too (`sdmg_sim::scenario`, `crate::world`): the layers are
// folders, the paths the concepts.
pub use base::{keys, rng, wireless};
pub use input::{attack, fit, generation, ptch, scenario, selection};
pub use output::{metrics, series, summary, table};
pub use runtime::{channel, network, noise, world};

pub use series::{DerMode, RowSink};
pub use world::{
    CyberError, CyberLayer, Options, Progress, RunError, RunFailure, Simulation, run, run_partial,
    run_to,
};
