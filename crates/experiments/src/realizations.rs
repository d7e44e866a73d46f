//! Fig. 9 of the paper: DVSSS over N realizations of the capacities on the scenario's
//! wireless graph, against the scenario's static set.
//!
//! Realization `r` draws `P_{u,M}` for every DER from `stream(seed, Purpose::Experiment, r)`
//! ([`super::draw::capacities`]); the problem is that of the online DERs on the unit-disk
//! graph of their positions, with the scenario's `μ`, `σ`, `p_abs` and modes
//! ([`sdmg_sim::selection::problem`]). The DVSSS set is [`select`]'s; the static set
//! `[selection] static` is evaluated with the same `J^cq` (its offline DERs are absent).

use super::header::{generation, size};
use super::stats::{BoxStats, Cdf, SetCount, box_stats, log_grid, set_histogram};
use super::stats::{set_key, sorted};
use super::sweep::check_complete;
use super::{DemandOut, Experiment, ExperimentError, GenerationOut, Header, Kind, draw};
use sdmg_agent::selection::{Problem, j_cq, select};
use sdmg_sim::rng::{Purpose, stream};
use sdmg_sim::scenario::{Generation, Scenario};
use sdmg_sim::selection::problem;
use sdmg_sim::summary::OrderedMap;
use sdmg_sim::wireless::components;
use serde::{Deserialize, Serialize};

/// The experiment, validated and ready to compute.
#[derive(Debug)]
pub struct Realizations {
    header: Header,
    origin: String,
    scenario: Scenario,
    generation: Generation,
    /// The problem of the online DERs; its capacities are replaced at every draw.
    base: Problem,
    /// Indices into `scenario.ders` of the problem's DERs.
    members: Vec<usize>,
    /// The static set's ids, ascending.
    static_set: Vec<u32>,
    /// For each DER of the problem, whether it is in the static set.
    in_static: Vec<bool>,
}

/// What realization `index` gives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sample {
    /// r, the realization.
    pub index: u64,
    /// The DVSSS set `V`, ascending ids.
    pub vsc: Vec<u32>,
    /// `J^cq` of the DVSSS set.
    pub j_dynamic: f64,
    /// `J^cq` of the static set.
    pub j_static: f64,
}

/// One policy's statistics over the draws.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyResult {
    /// The static set (static policy only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub set: Option<Vec<u32>>,
    /// Draws with `J^cq < p_abs`.
    pub below_p_abs: u64,
    /// Their fraction, the empirical `P(J^cq < p_abs)`.
    pub p_below_p_abs: f64,
    /// The distribution of `J^cq`.
    pub j_cq: BoxStats,
}

/// `result.json` of the realizations experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealizationsResult {
    /// `"realizations"`.
    pub experiment: Kind,
    /// The scenario's name.
    pub scenario: String,
    pub seed: u64,
    /// N.
    pub realizations: u64,
    /// p_abs.
    pub p_abs: f64,
    /// `P_d ~ N(μ, σ²)` [W].
    pub demand: DemandOut,
    /// `[p_min, p_max]` [W] of the draws.
    pub generation: GenerationOut,
    /// The online DERs, the problem's.
    pub ders: Vec<u32>,
    /// The wireless subgraphs `U_1 .. U_ω`, in order of their smallest id.
    pub subgraphs: Vec<Vec<u32>>,
    /// DVSSS.
    pub dynamic: PolicyResult,
    /// The static set.
    #[serde(rename = "static")]
    pub static_policy: PolicyResult,
    /// Draws in which the static set had a strictly lower `J^cq` than DVSSS.
    pub static_better: u64,
    /// Number of distinct DVSSS sets.
    pub distinct_sets: usize,
    /// DVSSS set (ids joined by ",") → draws that selected it, most frequent first.
    pub sets: OrderedMap<u64>,
}

/// Everything the realizations experiment reports.
#[derive(Clone, Debug, PartialEq)]
pub struct RealizationsOutput {
    /// `result.json`.
    pub result: RealizationsResult,
    /// Fig. 9a: the DVSSS sets by frequency (as `result.sets`).
    pub histogram: Vec<SetCount>,
    /// Fig. 9b: the empirical `P(J^cq < x)` of both policies on [`log_grid`].
    pub cdf: Cdf,
    /// Every realization, in index order.
    pub samples: Vec<Sample>,
}

impl Realizations {
    /// Validates the header: the scenario parses, has `[generation]` and a static set, and
    /// `1 <= N <= 2^32`. `origin` names the scenario in messages.
    pub fn new(header: Header, origin: &str) -> Result<Realizations, ExperimentError> {
        let scenario = header.scenario(origin)?;
        let generation = generation(&scenario, origin, Kind::Realizations)?;
        size("--realizations", header.realizations)?;
        let static_set =
            scenario
                .selection
                .static_set
                .clone()
                .ok_or_else(|| ExperimentError::NoStaticSet {
                    origin: origin.to_string(),
                    experiment: Kind::Realizations.name(),
                })?;
        let capacity: Vec<f64> = scenario.ders.iter().map(|d| d.capacity).collect();
        let online: Vec<bool> = scenario.ders.iter().map(|d| d.online).collect();
        let (base, members) = problem(&scenario, &capacity, &online);
        let in_static = base.ids.iter().map(|id| static_set.contains(id)).collect();
        Ok(Realizations {
            header,
            origin: origin.to_string(),
            scenario,
            generation,
            base,
            members,
            static_set,
            in_static,
        })
    }

    /// The validated scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The problem of realization `r`: the base problem with its drawn capacities.
    pub fn problem(&self, r: u64) -> Problem {
        let mut rng = stream(self.header.seed, Purpose::Experiment, r);
        let drawn = draw::capacities(&mut rng, self.scenario.ders.len(), self.generation);
        let mut p = self.base.clone();
        p.capacity = self.members.iter().map(|&u| drawn[u]).collect();
        p
    }
}

impl Experiment for Realizations {
    type Record = Sample;
    type Output = RealizationsOutput;

    fn header(&self) -> &Header {
        &self.header
    }

    fn len(&self) -> u64 {
        self.header.realizations
    }

    fn record(&self, r: u64) -> Result<Sample, ExperimentError> {
        let p = self.problem(r);
        let chosen = select(&p).map_err(|source| ExperimentError::Selection {
            origin: self.origin.clone(),
            place: format!("realization {r}"),
            source,
        })?;
        Ok(Sample {
            index: r,
            vsc: chosen.vsc,
            j_dynamic: chosen.j_cq,
            j_static: j_cq(&p, |i| self.in_static[i]),
        })
    }

    fn index_of(record: &Sample) -> u64 {
        record.index
    }

    fn check(&self, record: &Sample) -> Result<(), String> {
        let p = self.problem(record.index);
        super::check_vsc(&record.vsc, &p)?;
        super::check_j_cq("its `j_dynamic`", record.j_dynamic, &p, &record.vsc)?;
        let fixed: Vec<u32> = (0..p.ids.len())
            .filter(|&i| self.in_static[i])
            .map(|i| p.ids[i])
            .collect();
        super::check_j_cq("its `j_static`", record.j_static, &p, &fixed)
    }

    fn finish(&self, records: &[Sample]) -> Result<RealizationsOutput, ExperimentError> {
        check_complete::<Self>(records, self.len())?;
        let p_abs = self.scenario.selection.p_abs;
        let dynamic: Vec<f64> = records.iter().map(|s| s.j_dynamic).collect();
        let fixed: Vec<f64> = records.iter().map(|s| s.j_static).collect();
        let histogram = set_histogram(records.iter().map(|s| s.vsc.as_slice()));
        let policy = |sample: &[f64], set: Option<Vec<u32>>| {
            let below = sample.iter().filter(|&&j| j < p_abs).count() as u64;
            PolicyResult {
                set,
                below_p_abs: below,
                p_below_p_abs: below as f64 / sample.len() as f64,
                j_cq: box_stats(sample).0,
            }
        };
        let result = RealizationsResult {
            experiment: Kind::Realizations,
            scenario: self.scenario.name.clone(),
            seed: self.header.seed,
            realizations: self.len(),
            p_abs,
            demand: DemandOut {
                mean: self.base.demand.mean,
                std: self.base.demand.std,
            },
            generation: GenerationOut {
                min: self.generation.min,
                max: self.generation.max,
            },
            ders: self.base.ids.clone(),
            subgraphs: components(self.base.ids.len(), &self.base.links)
                .into_iter()
                .map(|c| c.into_iter().map(|i| self.base.ids[i]).collect())
                .collect(),
            dynamic: policy(&dynamic, None),
            static_policy: policy(&fixed, Some(self.static_set.clone())),
            static_better: records.iter().filter(|s| s.j_static < s.j_dynamic).count() as u64,
            distinct_sets: histogram.len(),
            sets: OrderedMap(
                histogram
                    .iter()
                    .map(|c| (set_key(&c.set), c.count))
                    .collect(),
            ),
        };
        let (dynamic, fixed) = (sorted(&dynamic), sorted(&fixed));
        let x = log_grid(&[&dynamic, &fixed]);
        let cdf = Cdf::on(x, &dynamic, &fixed);
        Ok(RealizationsOutput {
            result,
            histogram,
            cdf,
            samples: records.to_vec(),
        })
    }
}
