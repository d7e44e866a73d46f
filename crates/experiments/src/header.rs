//! What defines an experiment: its kind, the scenario text, the seed and the sizes.

use super::ExperimentError;
use sdmg_sim::scenario::{Generation, Scenario, ScenarioError, Site, Validated};
use serde::{Deserialize, Serialize};

/// The largest number of realizations (and of graphs): the random stream of index `i` starts
/// at word `i·2^36` of a ChaCha stream whose position has 68 bits, so indices from `2^32` on
/// would repeat earlier streams.
pub const MAX_INDEX: u64 = 1 << 32;

/// Which experiment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Fig. 9: draws of `P_M` on the scenario's graph ([`super::realizations`]).
    Realizations,
    /// Fig. 10: random wireless layouts ([`super::topologies`]).
    Topologies,
    /// The fault campaign: variants of the scenario under DVSSS and the static set
    /// ([`super::campaign`]).
    Campaign,
    /// The attack × defence matrix ([`super::security`]).
    Security,
}

impl Kind {
    /// The subcommand's name.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Realizations => "realizations",
            Kind::Topologies => "topologies",
            Kind::Campaign => "campaign",
            Kind::Security => "security",
        }
    }

    /// What one index of the experiment is, in the plural: `draws` or `runs`.
    pub fn unit(self) -> &'static str {
        match self {
            Kind::Realizations | Kind::Topologies => "draws",
            Kind::Campaign | Kind::Security => "runs",
        }
    }

    /// The flag that sets N: `--realizations` or `--runs`.
    pub fn size_flag(self) -> &'static str {
        match self {
            Kind::Realizations | Kind::Topologies => "--realizations",
            Kind::Campaign | Kind::Security => "--runs",
        }
    }
}

/// What a campaign's runs are, beyond the scenario and the seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignParams {
    /// Tertiary periods per run; the duration is `periods · T^tc`.
    pub periods: u64,
    /// Whether the variants draw DER trips (false with `--no-trips`).
    pub trips: bool,
}

/// Everything an experiment's result depends on. Shards of one experiment carry equal
/// headers; a shard file is self-contained (the scenario travels as text), so shards can be
/// merged on a machine that never saw the scenario file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// Which experiment.
    pub experiment: Kind,
    /// Version of `sdmg-sim` that computes the records: the draws and the selection rule may
    /// change between versions, so shards of different versions do not merge.
    pub sdmg: String,
    /// Seed of every random stream of the experiment.
    pub seed: u64,
    /// N, realizations (per graph, for the topologies experiment); the runs of a campaign;
    /// the runs per cell of the security matrix.
    pub realizations: u64,
    /// G, wireless layouts (topologies experiment only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub graphs: Option<u64>,
    /// The campaign's duration and trips (campaign only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub campaign: Option<CampaignParams>,
    /// The scenario file's text (TOML).
    pub scenario: String,
}

impl Header {
    /// A header for this version of `sdmg-sim`.
    pub fn new(
        experiment: Kind,
        scenario: String,
        seed: u64,
        realizations: u64,
        graphs: Option<u64>,
    ) -> Header {
        Header {
            experiment,
            sdmg: env!("CARGO_PKG_VERSION").to_string(),
            seed,
            realizations,
            graphs,
            campaign: None,
            scenario,
        }
    }

    /// The header of a campaign of `runs` variants.
    pub fn campaign(scenario: String, seed: u64, runs: u64, params: CampaignParams) -> Header {
        Header {
            campaign: Some(params),
            ..Header::new(Kind::Campaign, scenario, seed, runs, None)
        }
    }

    /// The scenario, validated; `origin` names it in messages.
    pub(super) fn scenario(&self, origin: &str) -> Result<Scenario, ExperimentError> {
        Ok(Scenario::from_toml_str(&self.scenario, origin)?)
    }

    /// The scenario, validated, its power-talk channel checked to fit the tertiary period by
    /// `fit` ([`sdmg_sim::fit::check`] as the scenario's policy runs it,
    /// [`sdmg_sim::fit::check_dvsss`] for DVSSS whatever its policy): what an experiment that
    /// simulates needs. A misfit is reported at the text's line.
    pub(super) fn fitted_scenario(
        &self,
        origin: &str,
        fit: fn(&Scenario, &Site) -> Result<(), ScenarioError>,
    ) -> Result<Scenario, ExperimentError> {
        let v = Validated::from_toml_str(&self.scenario, origin)?;
        fit(&v.scenario, &v.site)?;
        Ok(v.scenario)
    }
}

/// The scenario's `[generation]`, which the realizations and topologies experiments draw from.
pub(super) fn generation(
    scenario: &Scenario,
    origin: &str,
    kind: Kind,
) -> Result<Generation, ExperimentError> {
    scenario
        .generation
        .ok_or_else(|| ExperimentError::NoGeneration {
            origin: origin.to_string(),
            experiment: kind.name(),
        })
}

/// Checks `1 <= value <= MAX_INDEX`.
pub(super) fn size(what: &'static str, value: u64) -> Result<u64, ExperimentError> {
    if (1..=MAX_INDEX).contains(&value) {
        Ok(value)
    } else {
        Err(ExperimentError::BadSize {
            what,
            value,
            max: MAX_INDEX,
        })
    }
}
