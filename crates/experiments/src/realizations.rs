//! Fig. 9 of the paper: DVSSS over N realizations of the capacities on the scenario's
//! wireless graph, against the scenario's static set.
//!
//! Realization `r` draws `P_{u,M}` for every DER from `stream(seed, Purpose::Experiment, r)`
//! ([`super::draw::capacities`]); the problem is that of the online DERs on the unit-disk
//! graph of their positions, with the scenario's `μ`, `σ`, `p_abs` and modes
//! ([`sdmg_sim::selection::problem`]). The DVSSS set is [`select`]'s; the static set
//! `[selection] static` is evaluated with the same `J^cq` (its offline DERs are absent).

use super::stats::{BoxStats, Cdf, SetCount, box_stats, log_grid, set_histogram};
use super::stats::{set_key, sorted};
use super::sweep::check_complete;
use super::{
    DemandOut, DrawBase, Experiment, ExperimentError, GenerationOut, Header, Kind, Selected,
};
use schemars::JsonSchema;
use sdmg_agent::selection::{Problem, j_cq};
use sdmg_sim::rng::{Purpose, stream};
use sdmg_sim::scenario::Scenario;
use sdmg_sim::summary::OrderedMap;
use sdmg_sim::wireless::components;
use serde::{Deserialize, Serialize};

/// The experiment, validated and ready to compute.
#[derive(Debug)]
pub struct Realizations {
    header: Header,
    origin: String,
    /// The scenario and the problem whose capacities are replaced at every draw.
    base: DrawBase,
    /// The static set's ids, ascending.
    static_set: Vec<u32>,
    /// For each DER of the problem, whether it is in the static set.
    in_static: Vec<bool>,
}

/// What realization r gives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sample {
    /// r, the DVSSS set and its `J^cq`.
    #[serde(flatten)]
    pub selected: Selected,
    /// `J^cq` of the static set.
    pub j_static: f64,
}

/// One policy's statistics over the draws.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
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
        let base = DrawBase::new(&header, origin, Kind::Realizations)?;
        let static_set = super::listed_static_set(&base.scenario, origin, "realizations")?;
        let in_static = (base.problem.ids.iter())
            .map(|id| static_set.contains(id))
            .collect();
        Ok(Realizations {
            header,
            origin: origin.to_string(),
            base,
            static_set,
            in_static,
        })
    }

    /// The validated scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.base.scenario
    }

    /// The problem of realization `r`: the base problem with its drawn capacities.
    pub fn problem(&self, r: u64) -> Problem {
        let mut rng = stream(self.header.seed, Purpose::Experiment, r);
        let mut p = self.base.problem.clone();
        p.capacity = self.base.capacities(&mut rng);
        p
    }
}

impl Experiment for Realizations {
    type Record = Sample;
    type Output = RealizationsOutput;

    fn header(&self) -> &Header {
        &self.header
    }

    fn record(&self, r: u64) -> Result<Sample, ExperimentError> {
        let p = self.problem(r);
        Ok(Sample {
            selected: Selected::select(&p, r, &self.origin, || format!("realization {r}"))?,
            j_static: j_cq(&p, |i| self.in_static[i]),
        })
    }

    fn index_of(record: &Sample) -> u64 {
        record.selected.index
    }

    fn check(&self, record: &Sample) -> Result<(), String> {
        let p = self.problem(record.selected.index);
        record.selected.check(&p)?;
        let fixed: Vec<u32> = (0..p.ids.len())
            .filter(|&i| self.in_static[i])
            .map(|i| p.ids[i])
            .collect();
        super::check_j_cq("its `j_static`", record.j_static, &p, &fixed)
    }

    fn finish(&self, records: &[Sample]) -> Result<RealizationsOutput, ExperimentError> {
        check_complete::<Self>(records, self.len())?;
        let p_abs = self.base.scenario.selection.p_abs;
        let dynamic: Vec<f64> = records.iter().map(|s| s.selected.j_dynamic).collect();
        let fixed: Vec<f64> = records.iter().map(|s| s.j_static).collect();
        let histogram = set_histogram(records.iter().map(|s| s.selected.vsc.as_slice()));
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
            scenario: self.base.scenario.name.clone(),
            seed: self.header.seed,
            realizations: self.len(),
            p_abs,
            demand: DemandOut {
                mean: self.base.problem.demand.mean,
                std: self.base.problem.demand.std,
            },
            generation: GenerationOut {
                min: self.base.generation.min,
                max: self.base.generation.max,
            },
            ders: self.base.problem.ids.clone(),
            subgraphs: components(self.base.problem.ids.len(), &self.base.problem.links)
                .into_iter()
                .map(|c| c.into_iter().map(|i| self.base.problem.ids[i]).collect())
                .collect(),
            dynamic: policy(&dynamic, None),
            static_policy: policy(&fixed, Some(self.static_set.clone())),
            static_better: records
                .iter()
                .filter(|s| s.j_static < s.selected.j_dynamic)
                .count() as u64,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sample_is_its_selection_and_j_static_in_one_object() {
        let text = r#"{"index":3,"vsc":[1,4],"j_dynamic":0.25,"j_static":0.5}"#;
        let s: Sample = serde_json::from_str(text).expect("a record");
        assert_eq!((s.selected.index, s.j_static), (3, 0.5));
        assert_eq!(serde_json::to_string(&s).expect("serializes"), text);
        for bad in [
            r#"{"index":3,"vsc":[1,4],"j_dynamic":0.25,"j_static":0.5,"extra":1}"#,
            r#"{"index":3,"vsc":[1,4],"j_static":0.5}"#,
        ] {
            assert!(serde_json::from_str::<Sample>(bad).is_err(), "{bad}");
        }
        let extra = r#"{"index":3,"vsc":[1,4],"j_dynamic":0.25,"extra":1}"#;
        assert!(serde_json::from_str::<crate::topologies::Sample>(extra).is_err());
    }
}
