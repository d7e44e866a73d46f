//! Why an experiment cannot run: every variant is bad input, with what to do about it.

use sdmg_agent::selection::SelectionError;
use sdmg_sim::scenario::ScenarioError;

/// An experiment that cannot be set up or computed from its inputs.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// The scenario text does not parse or validate.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The experiment draws `P_M` but the scenario has no `[generation]`.
    #[error(
        "{origin}: the scenario has no [generation] section, but the {experiment} experiment draws \
         every capacity P_M uniformly in [min, max]; add `[generation]` with `min` and `max` [W] \
         (an empty section takes 1000 and 4000 W)"
    )]
    NoGeneration {
        /// The scenario file.
        origin: String,
        /// `realizations` or `topologies`.
        experiment: &'static str,
    },
    /// The experiment compares with `[selection] static`, which is missing.
    #[error(
        "{origin}: the scenario has no static set, but the {experiment} experiment compares DVSSS \
         with it; add e.g. `static = [1, 2, 4, 5]` (DER ids) under [selection]"
    )]
    NoStaticSet {
        /// The scenario file.
        origin: String,
        /// `realizations` or `campaign`.
        experiment: &'static str,
    },
    /// The static set cannot run with `policy = "static"` (the campaign's static runs).
    #[error("{origin}: selection.static: {message}")]
    StaticSet {
        /// The scenario file.
        origin: String,
        /// Why.
        message: String,
    },
    /// The campaign's duration is not a positive whole number of tertiary periods.
    #[error("{what} must be a positive whole number of tertiary periods, {message}")]
    Duration {
        /// `--duration`, or the scenario's `run.duration`.
        what: String,
        /// The value and T^tc.
        message: String,
    },
    /// A shard's header lacks what its experiment needs.
    #[error("{origin}: {detail}")]
    Header {
        /// The shard or scenario.
        origin: String,
        /// What is missing.
        detail: String,
    },
    /// The DERs' positions span an area the random layouts cannot draw in.
    #[error("{origin}: {detail}")]
    Area {
        /// The scenario file.
        origin: String,
        /// Which axis, and its span.
        detail: String,
    },
    /// The simulator refuses the scenario (before its first step).
    #[error("{origin}: cannot simulate the {policy} runs: {message}")]
    Setup {
        /// The scenario file.
        origin: String,
        /// `dynamic` or `static`.
        policy: &'static str,
        /// The simulator's reason.
        message: String,
    },
    /// A size is zero or beyond what the random streams keep apart.
    #[error("{what} must be between 1 and {max}, got {value}")]
    BadSize {
        /// `--realizations`, `--graphs` or `--runs`.
        what: &'static str,
        /// The value given.
        value: u64,
        /// The largest allowed.
        max: u64,
    },
    /// The selection has no answer for one draw (e.g. DERs fixed to `vsc` that a random
    /// layout disconnects).
    #[error("{origin}: {place}: {source}")]
    Selection {
        /// The scenario file.
        origin: String,
        /// Which draw, e.g. `realization 17` or `graph 3, realization 17`.
        place: String,
        /// Why.
        source: SelectionError,
    },
    /// `finish` was given other records than one per index, in order.
    #[error(
        "the records do not cover the experiment's {len} indices once each, in order: {detail}"
    )]
    Incomplete {
        /// Number of indices of the experiment.
        len: u64,
        /// What is wrong.
        detail: String,
    },
}
