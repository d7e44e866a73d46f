//! The fault campaign: does DVSSS keep the grid controlled when things go wrong?
//!
//! Run `i` draws a variant of the scenario ([`variant`]: run seed, jammer, packet loss, load
//! steps, a trip) and simulates it twice with the co-simulation loop ([`sdmg_sim::run`], the
//! time series discarded): with `policy = "dynamic"` (DVSSS over power talk) and with
//! `policy = "static"` (the scenario's `[selection] static`). Each tertiary period of both
//! runs is reduced to a [`measure::PeriodMeasure`]; [`result`] reduces all of them.
//!
//! A run is a function of the header (scenario text, seed, runs, periods, trips) and `i`, so
//! the campaign shards and parallelizes like the other experiments without changing a byte.

pub mod measure;
pub mod result;
pub mod setup;
pub mod variant;

use super::header::size;
use super::sweep::check_complete;
use super::{CampaignParams, Experiment, ExperimentError, Header};
use measure::{PeriodMeasure, PolicyRun};
use result::CampaignOutput;
use sdmg_sim::scenario::{Policy, Scenario};
use sdmg_sim::{Options, RunError, run_partial};
use serde::{Deserialize, Serialize};
use variant::{Space, Variant};

/// The campaign, validated and ready to run.
#[derive(Debug)]
pub struct Campaign {
    header: Header,
    origin: String,
    scenario: Scenario,
    params: CampaignParams,
    /// D = periods · T^tc [s]
    duration: f64,
    /// The static runs' set, ascending ids.
    static_set: Vec<u32>,
    space: Space,
}

/// What run `index` gives: both policies' periods.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRecord {
    /// i, the run.
    pub index: u64,
    /// DVSSS.
    pub dynamic: PolicyRun,
    /// The static set.
    #[serde(rename = "static")]
    pub static_policy: PolicyRun,
}

impl Campaign {
    /// Validates the header: the scenario parses, its channel fits as DVSSS runs it, it has a static set that can run, the
    /// header has the campaign's parameters with at least one period, `1 <= runs <= 2^32`.
    /// `origin` names the scenario in messages.
    pub fn new(header: Header, origin: &str) -> Result<Campaign, ExperimentError> {
        // Its DVSSS runs are of any scenario, whatever its own policy.
        let scenario = header.fitted_scenario(origin, sdmg_sim::fit::check_dvsss)?;
        size("--runs", header.realizations)?;
        let params = header.campaign.ok_or_else(|| ExperimentError::Header {
            origin: origin.to_string(),
            detail: "a campaign header needs `campaign` (periods and trips)".to_string(),
        })?;
        if !(1..=setup::MAX_PERIODS).contains(&params.periods) {
            return Err(ExperimentError::Header {
                origin: origin.to_string(),
                detail: format!(
                    "a campaign needs 1 to {} tertiary periods per run, got {}",
                    setup::MAX_PERIODS,
                    params.periods
                ),
            });
        }
        let static_set = setup::static_set(&scenario, origin)?;
        let duration = params.periods as f64 * scenario.control.tertiary_period;
        let space = Space::new(&scenario, params.periods, params.trips);
        Ok(Campaign {
            header,
            origin: origin.to_string(),
            scenario,
            params,
            duration,
            static_set,
            space,
        })
    }

    /// The validated scenario (before any variant).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// D [s], the duration of every run.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The periods per run and whether trips are drawn.
    pub fn params(&self) -> CampaignParams {
        self.params
    }

    /// What the variants are drawn from.
    pub fn space(&self) -> &Space {
        &self.space
    }

    /// Variant `i`.
    pub fn variant(&self, i: u64) -> Variant {
        self.space.draw(self.header.seed, i)
    }

    /// The scenario that run `i` simulates under `policy`: the base scenario with variant `i`'s
    /// seed, loss, jammer, load steps and trip, for the campaign's duration (to simulate or
    /// plot one run of a campaign on its own).
    pub fn run_scenario(&self, i: u64, policy: Policy) -> Scenario {
        self.variant(i)
            .scenario(&self.scenario, policy, self.duration)
    }

    /// Simulates variant `v` under `policy`. A numerical blow-up ends the run early and is
    /// recorded in it; a scenario the simulator refuses is an error.
    pub fn simulate(&self, v: &Variant, policy: Policy) -> Result<PolicyRun, ExperimentError> {
        let s = v.scenario(&self.scenario, policy, self.duration);
        // One row at the start and one at the end, into nothing: the summary is what counts.
        let options = Options {
            record_every: self.duration,
        };
        match run_partial(&s, &options, std::io::sink(), &mut |_, _| {}) {
            Ok(summary) => Ok(PolicyRun::of(&summary)),
            Err(failure) => match (failure.error, failure.partial) {
                (RunError::Setup(message), _) => Err(ExperimentError::Setup {
                    origin: self.origin.clone(),
                    policy: match policy {
                        Policy::Dynamic => "dynamic",
                        Policy::Static => "static",
                    },
                    message,
                }),
                (_, Some(summary)) => Ok(PolicyRun::of(&summary)),
                (error, None) => Ok(PolicyRun {
                    periods: Vec::new(),
                    error: Some(error.to_string()),
                }),
            },
        }
    }
}

impl Experiment for Campaign {
    type Record = RunRecord;
    type Output = CampaignOutput;

    /// A run takes a tenth of a second or more: one at a time, so two runs use two cores.
    const BATCH: usize = 1;

    fn header(&self) -> &Header {
        &self.header
    }

    fn record(&self, i: u64) -> Result<RunRecord, ExperimentError> {
        let v = self.variant(i);
        Ok(RunRecord {
            index: i,
            dynamic: self.simulate(&v, Policy::Dynamic)?,
            static_policy: self.simulate(&v, Policy::Static)?,
        })
    }

    fn index_of(record: &RunRecord) -> u64 {
        record.index
    }

    fn check(&self, record: &RunRecord) -> Result<(), String> {
        let ids: Vec<u32> = self.scenario.ders.iter().map(|d| d.id).collect();
        for (policy, run) in [
            ("dynamic", &record.dynamic),
            ("static", &record.static_policy),
        ] {
            let of = super::RunOf {
                run: &format!("its {policy} run"),
                runs: &format!("its {policy} run's"),
                most: ("the campaign's", self.params.periods),
            };
            let core: fn(&PeriodMeasure) -> super::PeriodCore<'_> = |p| {
                let figures = vec![("`j_sc`", p.j_sc), ("`load`", p.load)];
                (p.index, &p.vsc[..], p.v_band, figures)
            };
            super::check_periods(&of, &run.periods, &ids, core, |p, at| {
                super::check_probability(&at("`j_cq`"), p.j_cq)?;
                if let Some(c) = p.collisions.filter(|&c| c as usize > ids.len()) {
                    return Err(format!(
                        "{} = {c}, more than the {} DERs",
                        at("`collisions`"),
                        ids.len()
                    ));
                }
                match &p.missing {
                    Some(missing) => super::check_ids(&at("`missing`"), missing, &ids),
                    None => Ok(()),
                }
            })?;
        }
        Ok(())
    }

    fn finish(&self, records: &[RunRecord]) -> Result<CampaignOutput, ExperimentError> {
        check_complete::<Self>(records, self.len())?;
        Ok(result::reduce(self, records))
    }
}
