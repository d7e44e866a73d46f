//! sdmg-experiments: the experiments of sdmg, each a pure function of its header, run by one
//! pipeline ([`pipeline`]: a [`Source`] and a [`Request`] make the header and the [`Sweep`],
//! which runs whole or as one shard in a thread pool of its own) that the CLI and the Python
//! package both call.
//!
//! The paper's Monte-Carlo experiments on the voltage-source-set selection (Results,
//! "DVSSS and control quality improvement"), as sweeps that shard and parallelize without
//! changing their result.
//!
//! - [`realizations`] (Fig. 9): N draws of the capacities `P_M` on the scenario's wireless
//!   graph; DVSSS against the scenario's static set;
//! - [`topologies`] (Fig. 10): G wireless layouts, N draws of `P_M` and `P_d` on each;
//! - [`campaign`]: N random fault variants of the scenario (jammer, losses, load steps,
//!   trips), each simulated under DVSSS and under the static set;
//! - [`security`]: the attack × defence matrix, N runs per cell;
//! - [`pipeline`]: source → seed → header → experiment → the whole run or one `--shard K/N`
//!   slice → output, and the merge of shard files, with a progress callback;
//! - [`attack`]: the result of the attack experiment (three simulations, run by the CLI);
//! - [`result`]: every experiment's `result.json` as one typed value;
//! - [`schema`]: the JSON Schema of each `result.json` and the schema of each table;
//! - [`shard`]: `--shard K/N` slices, shard files and their merge;
//! - [`stats`]: quartiles, boxplot statistics, empirical CDFs; [`draw`]: the random draws.
//!
//! An experiment is a pure function of its [`Header`] (scenario text, seed, sizes): record
//! `i` of the index range depends on the seed and `i` only (its own random stream, see
//! [`sdmg_sim::rng`]), records are collected in index order whatever the thread count, and
//! every statistic is reduced from the full record list in index order. So one run, any
//! thread count, and any set of shards merged give the same bytes.

mod error;
mod header;
mod sweep;

pub mod attack;
pub mod campaign;
pub mod draw;
pub mod pipeline;
pub mod realizations;
pub mod result;
pub mod schema;
pub mod security;
pub mod shard;
pub mod stats;
pub mod tables;
pub mod topologies;

pub use error::ExperimentError;
pub use header::{CampaignParams, Header, Kind, MAX_INDEX};
pub use pipeline::{Job, Output, Request, Source, Sweep};
pub use sweep::{compute, run};

use schemars::JsonSchema;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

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

    /// Number of indices: by default the header's N (`--realizations`, `--runs`), one
    /// record per draw or run.
    fn len(&self) -> u64 {
        self.header().realizations
    }

    /// Whether the index range is empty (never, for a validated experiment).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The record of index `i` (`i < len()`); a function of the header and `i` only.
    fn record(&self, i: u64) -> Result<Self::Record, ExperimentError>;

    /// The index a record was computed for.
    fn index_of(record: &Self::Record) -> u64;

    /// Why `record` (of index [`Experiment::index_of`], `< len()`) cannot be one of this
    /// experiment's: `sdmg experiment merge` reads records from shard files, which may have
    /// been edited, so every id must be one of the scenario's and every number in its range
    /// (or equal to what the header and index give, where that is cheap to recompute).
    fn check(&self, record: &Self::Record) -> Result<(), String>;

    /// The result from every record, in index order (`records[i]` is index `i`).
    fn finish(&self, records: &[Self::Record]) -> Result<Self::Output, ExperimentError>;
}

/// What both draw sweeps (realizations, topologies) start from: the header's scenario with
/// its `[generation]`, `1 <= N <= 2^32` checked, and the selection problem of its online
/// DERs at their listed capacities.
#[derive(Debug)]
pub(crate) struct DrawBase {
    pub scenario: sdmg_sim::scenario::Scenario,
    pub generation: sdmg_sim::scenario::Generation,
    /// The problem of the online DERs.
    pub problem: sdmg_agent::selection::Problem,
    /// Indices into `scenario.ders` of the problem's DERs.
    pub members: Vec<usize>,
}

impl DrawBase {
    /// The base of `kind`'s sweep of `header`; `origin` names the scenario in messages.
    pub(crate) fn new(header: &Header, origin: &str, kind: Kind) -> Result<Self, ExperimentError> {
        let scenario = header.scenario(origin)?;
        let generation = header::generation(&scenario, origin, kind)?;
        header::size("--realizations", header.realizations)?;
        let capacity: Vec<f64> = scenario.ders.iter().map(|d| d.capacity).collect();
        let online: Vec<bool> = scenario.ders.iter().map(|d| d.online).collect();
        let (problem, members) = sdmg_sim::selection::problem(&scenario, &capacity, &online);
        Ok(DrawBase {
            scenario,
            generation,
            problem,
            members,
        })
    }

    /// The capacities `P_{u,M}` [W] of the problem's DERs from one draw of every DER's
    /// ([`draw::capacities`]) from `rng`.
    pub(crate) fn capacities(&self, rng: &mut impl rand::Rng) -> Vec<f64> {
        let drawn = draw::capacities(rng, self.scenario.ders.len(), self.generation);
        self.members.iter().map(|&u| drawn[u]).collect()
    }
}

/// What one index of a draw sweep selects: the DVSSS set of its problem and that set's
/// `J^cq` (a record of the topologies experiment; the realizations experiment's adds the
/// static set's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Selected {
    /// The index: r (realizations), or the flattened `(g − 1)·N + r` (topologies).
    pub index: u64,
    /// The DVSSS set `V`, ascending ids.
    pub vsc: Vec<u32>,
    /// `J^cq` of the DVSSS set.
    pub j_dynamic: f64,
}

impl Selected {
    /// DVSSS on `p`, the problem of index `index`; `origin` and `place` (`realization 3`)
    /// name it in the error when no set is admissible.
    pub(crate) fn select(
        p: &sdmg_agent::selection::Problem,
        index: u64,
        origin: &str,
        place: impl FnOnce() -> String,
    ) -> Result<Selected, ExperimentError> {
        let chosen =
            sdmg_agent::selection::select(p).map_err(|source| ExperimentError::Selection {
                origin: origin.to_string(),
                place: place(),
                source,
            })?;
        Ok(Selected {
            index,
            vsc: chosen.vsc,
            j_dynamic: chosen.j_cq,
        })
    }

    /// Why this record, read from a shard, is not what DVSSS selects on `p`, its problem.
    pub(crate) fn check(&self, p: &sdmg_agent::selection::Problem) -> Result<(), String> {
        check_vsc(&self.vsc, p)?;
        check_j_cq("its `j_dynamic`", self.j_dynamic, p, &self.vsc)
    }
}

/// The scenario's `[selection] static` set, which `experiment` needs.
pub(crate) fn listed_static_set(
    scenario: &sdmg_sim::scenario::Scenario,
    origin: &str,
    experiment: &'static str,
) -> Result<Vec<u32>, ExperimentError> {
    scenario
        .selection
        .static_set
        .clone()
        .ok_or_else(|| ExperimentError::NoStaticSet {
            origin: origin.to_string(),
            experiment,
        })
}

/// Checks that `ids` (`what` in messages) are strictly ascending DER ids of `known`
/// (ascending).
pub(crate) fn check_ids(what: &str, ids: &[u32], known: &[u32]) -> Result<(), String> {
    if let Some(w) = ids.windows(2).find(|w| w[0] >= w[1]) {
        return Err(format!(
            "{what} lists DER {} after DER {}: ids must be strictly ascending",
            w[1], w[0]
        ));
    }
    match ids.iter().find(|id| known.binary_search(id).is_err()) {
        Some(id) => Err(format!(
            "{what} has DER {id}, which is not one of the experiment's DERs {known:?}"
        )),
        None => Ok(()),
    }
}

/// Checks that `x` (`what` in messages) is a probability: a finite number in [0, 1].
pub(crate) fn check_probability(what: &str, x: f64) -> Result<(), String> {
    if (0.0..=1.0).contains(&x) {
        Ok(())
    } else {
        Err(format!("{what} = {x:e} is not a probability in [0, 1]"))
    }
}

/// What every tertiary period of a simulated run holds in a shard record (a campaign's
/// [`campaign::measure::PeriodMeasure`], a security run's
/// [`security::measure::PeriodFigures`]): k (from 0), V (the DERs in VSC mode at its end),
/// `[min, max]` of every bus voltage over it [V], and its figures that are numbers >= 0
/// where present, by their names (`` `j_sc` ``, …).
pub(crate) type PeriodCore<'a> = (u64, &'a [u32], [f64; 2], Vec<(&'static str, Option<f64>)>);

/// How messages name a run of a record and what bounds its periods.
pub(crate) struct RunOf<'a> {
    /// The run as a subject: `its dynamic run`, or `it` for a record of one run.
    pub run: &'a str,
    /// Its possessive: `its dynamic run's`, or `its`.
    pub runs: &'a str,
    /// What fixes the most periods, and that number: `the campaign's`, 3.
    pub most: (&'a str, u64),
}

/// Checks the periods of a run read from a shard: at most `of.most` of them, numbered from
/// 0, each with V of the DERs `ids`, its figures >= 0 and a `[min, max]` band (`core` gives
/// them); then `more`, what else its kind of period holds, given `at(what)`, the period's
/// name in messages.
pub(crate) fn check_periods<P>(
    of: &RunOf<'_>,
    periods: &[P],
    ids: &[u32],
    core: fn(&P) -> PeriodCore<'_>,
    more: impl Fn(&P, &dyn Fn(&str) -> String) -> Result<(), String>,
) -> Result<(), String> {
    let (whose, most) = of.most;
    if periods.len() as u64 > most {
        return Err(format!(
            "{} has {} periods, more than {whose} {most}",
            of.run,
            periods.len()
        ));
    }
    for (k, p) in periods.iter().enumerate() {
        let at = |what: &str| format!("{} period {k} {what}", of.runs);
        let (index, vsc, band, non_negative) = core(p);
        if index != k as u64 {
            return Err(format!("{} is numbered {index}", at("")));
        }
        check_ids(&at("`vsc`"), vsc, ids)?;
        if let Some((what, x)) = non_negative
            .into_iter()
            .find_map(|(what, x)| x.filter(|x| x.is_nan() || *x < 0.0).map(|x| (what, x)))
        {
            return Err(format!("{} = {x:e} is not a number >= 0", at(what)));
        }
        if band[0].partial_cmp(&band[1]).is_none_or(|o| o.is_gt()) {
            return Err(format!(
                "{} {band:?} is not a [min, max] band",
                at("`v_band`")
            ));
        }
        more(p, &at)?;
    }
    Ok(())
}

/// Checks that `record`'s `J^cq` (`what`) of `set` is the one the problem gives, bit for bit
/// (records hold `j_cq` as computed, and JSON round-trips every f64).
pub(crate) fn check_j_cq(
    what: &str,
    recorded: f64,
    problem: &sdmg_agent::selection::Problem,
    set: &[u32],
) -> Result<(), String> {
    check_probability(what, recorded)?;
    let j = sdmg_agent::selection::j_cq(problem, |i| set.contains(&problem.ids[i]));
    if recorded.to_bits() == j.to_bits() {
        Ok(())
    } else {
        Err(format!(
            "{what} = {recorded:e}, but the draws of this index give J^cq = {j:e} for that set"
        ))
    }
}

/// Checks that a DVSSS set `vsc` of `problem` is not empty, has only its DERs, ascending,
/// and respects their fixed modes.
pub(crate) fn check_vsc(
    vsc: &[u32],
    problem: &sdmg_agent::selection::Problem,
) -> Result<(), String> {
    use sdmg_agent::selection::Fixed;
    if vsc.is_empty() {
        return Err("its DVSSS set `vsc` is empty: a selection has at least one VSC".to_string());
    }
    check_ids("its DVSSS set `vsc`", vsc, &problem.ids)?;
    for (id, fixed) in problem.ids.iter().zip(&problem.fixed) {
        let listed = vsc.contains(id);
        match fixed {
            Fixed::Vsc if !listed => {
                return Err(format!(
                    "its DVSSS set `vsc` lacks DER {id}, which has mode = \"vsc\""
                ));
            }
            Fixed::Csc if listed => {
                return Err(format!(
                    "its DVSSS set `vsc` has DER {id}, which has mode = \"csc\""
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

/// `[min, max]` [W] of the capacity draws, as reported.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GenerationOut {
    /// p_min [W]
    pub min: f64,
    /// p_max [W]
    pub max: f64,
}

/// `P_d ~ N(μ, σ²)` [W], as reported.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DemandOut {
    /// μ [W]
    pub mean: f64,
    /// σ [W]
    pub std: f64,
}
