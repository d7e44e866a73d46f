//! The raw serde layer: the file as written, every key optional and spanned so that the
//! validation in `validate.rs` can point at the offending text. No defaults, no checks here
//! except what serde does itself (unknown keys, TOML types, enum spellings).

use serde::Deserialize;
use toml::Spanned;

/// An optional key with the byte span of its value.
pub(crate) type Opt<T> = Option<Spanned<T>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScenario {
    pub name: Opt<String>,
    pub seed: Opt<i64>,
    pub grid: Option<Spanned<RawGrid>>,
    pub der: Option<Vec<Spanned<RawDer>>>,
    pub load: Option<Vec<Spanned<RawLoad>>>,
    pub demand: Option<Spanned<RawDemand>>,
    pub generation: Option<Spanned<RawGeneration>>,
    pub selection: Option<Spanned<RawSelection>>,
    pub wireless: Option<Spanned<RawWireless>>,
    pub security: Option<Spanned<RawSecurity>>,
    pub control: Option<Spanned<RawControl>>,
    pub powertalk: Option<Spanned<RawPowerTalk>>,
    pub run: Option<Spanned<RawRun>>,
    pub event: Option<Vec<Spanned<super::events::RawEvent>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGrid {
    pub v_ref: Opt<f64>,
    pub capacitance: Opt<f64>,
    pub bus: Option<Vec<Spanned<RawBus>>>,
    pub line: Option<Vec<Spanned<RawLine>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBus {
    pub id: Opt<String>,
    pub capacitance: Opt<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLine {
    pub from: Opt<String>,
    pub to: Opt<String>,
    pub resistance: Opt<f64>,
    pub inductance: Opt<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum RawMode {
    Auto,
    Vsc,
    Csc,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDer {
    pub id: Opt<i64>,
    /// a `Vec` and not `[f64; 2]`: serde's array impl silently drops extra elements
    pub position: Opt<Vec<f64>>,
    pub capacity: Opt<f64>,
    pub rating: Opt<f64>,
    pub bus: Opt<String>,
    pub droop: Opt<f64>,
    pub mode: Opt<RawMode>,
    pub online: Opt<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLoad {
    pub id: Opt<String>,
    pub bus: Opt<String>,
    pub power: Opt<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDemand {
    pub mean: Opt<f64>,
    pub std: Opt<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGeneration {
    pub min: Opt<f64>,
    pub max: Opt<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum RawPolicy {
    Dynamic,
    Static,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSelection {
    pub p_abs: Opt<f64>,
    pub policy: Opt<RawPolicy>,
    #[serde(rename = "static")]
    pub static_set: Opt<Vec<Spanned<i64>>>,
    pub robust: Opt<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSecurity {
    pub authentication: Opt<bool>,
    pub secret: Opt<String>,
    pub trim: Opt<i64>,
    pub plausibility: Opt<f64>,
    pub frame_tag: Opt<i64>,
    pub claims: Opt<bool>,
    pub exclude_flagged: Opt<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWireless {
    pub range: Opt<f64>,
    pub loss: Opt<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawControl {
    pub secondary: Opt<bool>,
    pub droop: Opt<f64>,
    pub primary_period: Opt<f64>,
    pub secondary_period: Opt<f64>,
    pub tertiary_period: Opt<f64>,
    pub kp_primary: Opt<f64>,
    pub ki_primary: Opt<f64>,
    pub kp_v: Opt<f64>,
    pub ki_v: Opt<f64>,
    pub kp_i: Opt<f64>,
    pub ki_i: Opt<f64>,
    pub current_filter: Opt<f64>,
    pub secondary_form: Opt<RawSecondaryForm>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum RawSecondaryForm {
    Consistent,
    Paper,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPowerTalk {
    pub slot: Opt<f64>,
    pub bits: Opt<i64>,
    pub symbol: Opt<f64>,
    pub amplitude: Opt<f64>,
    pub guard: Opt<f64>,
    pub target_pc: Opt<f64>,
    pub discovery: Opt<f64>,
    pub noise: Opt<f64>,
    pub protocol: Opt<RawProtocol>,
    pub recovery_rounds: Opt<i64>,
    pub recovery_window: Opt<i64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum RawProtocol {
    Resilient,
    Paper,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRun {
    pub duration: Opt<f64>,
}
