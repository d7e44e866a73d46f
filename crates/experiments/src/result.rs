//! Every experiment's `result.json` as one typed value: the CLI writes these structs, the
//! report and the Python package read them, so a field renamed is a compile error in each.
//!
//! Each result has an `experiment` field naming its experiment (`realizations`,
//! `topologies`, `attack`, `campaign`, `security`); [`ExperimentResult::from_json`] reads it
//! first, then the whole file as that experiment's struct, which must match it exactly
//! (unknown fields are errors).

use super::attack::AttackResult;
use super::campaign::result::CampaignResult;
use super::realizations::RealizationsResult;
use super::security::result::SecurityResult;
use super::topologies::TopologiesResult;
use serde::{Deserialize, Serialize};

/// The `result.json` of one experiment.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ExperimentResult {
    Realizations(RealizationsResult),
    Topologies(TopologiesResult),
    Attack(AttackResult),
    Campaign(Box<CampaignResult>),
    Security(Box<SecurityResult>),
}

/// Why a `result.json` cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ResultError {
    /// Not JSON, or no object.
    #[error("not a JSON object: {0}")]
    Json(serde_json::Error),
    /// The experiment named, but fields missing, of the wrong type, or unknown.
    #[error("not the result of the {experiment} experiment of this sdmg: {error}")]
    Mismatch {
        experiment: &'static str,
        error: serde_json::Error,
    },
}

/// The `experiment` field, whatever else the object holds.
#[derive(Deserialize)]
struct Tag {
    experiment: Option<serde_json::Value>,
}

impl ExperimentResult {
    /// The experiment's name, the value of its `experiment` field.
    pub fn experiment(&self) -> &'static str {
        match self {
            ExperimentResult::Realizations(_) => "realizations",
            ExperimentResult::Topologies(_) => "topologies",
            ExperimentResult::Attack(_) => "attack",
            ExperimentResult::Campaign(_) => "campaign",
            ExperimentResult::Security(_) => "security",
        }
    }

    /// Reads a `result.json`: `Ok(None)` for a JSON object whose `experiment` is none of
    /// these (or missing), an error for text that is not a JSON object or an experiment's
    /// result that does not match its struct.
    pub fn from_json(text: &str) -> Result<Option<ExperimentResult>, ResultError> {
        let tag: Tag = serde_json::from_str(text).map_err(ResultError::Json)?;
        let Some(serde_json::Value::String(name)) = tag.experiment else {
            return Ok(None);
        };
        fn parse<'a, T: Deserialize<'a>>(
            text: &'a str,
            experiment: &'static str,
        ) -> Result<T, ResultError> {
            serde_json::from_str(text).map_err(|error| ResultError::Mismatch { experiment, error })
        }
        Ok(Some(match name.as_str() {
            "realizations" => ExperimentResult::Realizations(parse(text, "realizations")?),
            "topologies" => ExperimentResult::Topologies(parse(text, "topologies")?),
            "attack" => ExperimentResult::Attack(parse(text, "attack")?),
            "campaign" => ExperimentResult::Campaign(parse(text, "campaign")?),
            "security" => ExperimentResult::Security(parse(text, "security")?),
            _ => return Ok(None),
        }))
    }
}

/// Declares the `result.json` struct of an experiment made of simulated runs (the campaign,
/// the security matrix): the seven header fields both begin with, in this order, then the
/// experiment's own. One declaration, so the two headers cannot drift apart; a macro rather
/// than a `#[serde(flatten)]` field, which would lose `deny_unknown_fields` and the line of
/// a malformed field in the error.
macro_rules! runs_result {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $($(#[$field_meta:meta])* pub $field:ident: $ty:ty,)*
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            /// The experiment: `"campaign"` or `"security"`.
            pub experiment: $crate::Kind,
            /// The scenario's name.
            pub scenario: String,
            /// The seed every run's random streams are drawn from.
            pub seed: u64,
            /// N: the campaign's variants, the matrix's runs per cell.
            pub runs: u64,
            /// Tertiary periods per run.
            pub periods_per_run: u64,
            /// T^tc [s]
            pub tertiary_period: f64,
            /// Every run's simulated time, `periods_per_run` · T^tc [s] (the campaign's
            /// `--duration`, the matrix's `[run] duration`).
            pub duration: f64,
            $($(#[$field_meta])* pub $field: $ty,)*
        }
    };
}
pub(crate) use runs_result;
