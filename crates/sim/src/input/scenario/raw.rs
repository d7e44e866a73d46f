//! The raw serde layer: the file as written, every key optional and spanned so that the
//! validation in `validate.rs` can point at the offending text. No defaults, no checks here
//! except what serde does itself (unknown keys, TOML types, enum spellings).
//!
//! The same types give the format's JSON Schema (`sdmg schema`, [`super::json_schema`]): a
//! field's doc comment is its description, its `schemars(with)` its type without the span, and
//! the bounds that `validate.rs` checks on the key alone are added where JSON Schema can say
//! them, never stricter than `validate.rs` (the schema accepts every file `sdmg` accepts).

use schemars::JsonSchema;
use serde::Deserialize;
use toml::Spanned;

/// An optional key with the byte span of its value.
pub(crate) type Opt<T> = Option<Spanned<T>>;

/// A scenario of sdmg: one microgrid run (docs/scenario.md). Every key but `[[der]]` is
/// optional and defaults to Table II of the paper; units are SI.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Scenario")]
pub(crate) struct RawScenario {
    /// Name of the scenario, shown in outputs. Default "unnamed".
    #[schemars(with = "Option<String>")]
    pub name: Opt<String>,
    /// Seed of every random stream of the run (capacity draws, noise, packet losses). Default 0.
    #[schemars(with = "Option<i64>", range(min = 0))]
    pub seed: Opt<i64>,
    /// The DC network: reference voltage, buses, lines.
    #[schemars(with = "Option<RawGrid>")]
    pub grid: Option<Spanned<RawGrid>>,
    /// The distributed energy resources (at least one; at most 255 under policy = "dynamic").
    #[schemars(with = "Vec<RawDer>", length(min = 1))]
    pub der: Option<Vec<Spanned<RawDer>>>,
    /// The loads, constant resistances v_ref² / power.
    #[schemars(with = "Option<Vec<RawLoad>>")]
    pub load: Option<Vec<Spanned<RawLoad>>>,
    /// Statistics of the power demand used by the selection's metric J^cq.
    #[schemars(with = "Option<RawDemand>")]
    pub demand: Option<Spanned<RawDemand>>,
    /// Present: every DER's capacity is redrawn uniformly in [min, max] each tertiary period.
    #[schemars(with = "Option<RawGeneration>")]
    pub generation: Option<Spanned<RawGeneration>>,
    /// The voltage-source selection (DVSSS, Alg. 1) or a static set.
    #[schemars(with = "Option<RawSelection>")]
    pub selection: Option<Spanned<RawSelection>>,
    /// The wireless network of the DERs (unit-disk graph).
    #[schemars(with = "Option<RawWireless>")]
    pub wireless: Option<Spanned<RawWireless>>,
    /// The defences of the wireless data plane and of the power-talk claims (docs/security.md).
    #[schemars(with = "Option<RawSecurity>")]
    pub security: Option<Spanned<RawSecurity>>,
    /// The hierarchical control: droop, primary, secondary and tertiary periods and gains.
    #[schemars(with = "Option<RawControl>")]
    pub control: Option<Spanned<RawControl>>,
    /// The power-talk channel (PTCh): bits sent over the DC bus by deviating v_ref.
    #[schemars(with = "Option<RawPowerTalk>")]
    pub powertalk: Option<Spanned<RawPowerTalk>>,
    /// The run's length.
    #[schemars(with = "Option<RawRun>")]
    pub run: Option<Spanned<RawRun>>,
    /// Events in time: load steps, trips, joins and attacks; the keys depend on `kind`.
    #[schemars(with = "Option<Vec<super::schema::Event>>")]
    pub event: Option<Vec<Spanned<super::events::RawEvent>>>,
}

/// `[grid]`: the DC network.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Grid")]
pub(crate) struct RawGrid {
    /// v_ref, reference (nominal) bus voltage [V]. Default 380.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub v_ref: Opt<f64>,
    /// C_DC, bus capacitance [F]: of the single bus "bus" without [[grid.bus]], else the
    /// default of each listed bus. Default 2.2e-3.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub capacitance: Opt<f64>,
    /// The buses; without any, the grid is the paper's single bus, whose id is "bus".
    #[schemars(with = "Option<Vec<RawBus>>")]
    pub bus: Option<Vec<Spanned<RawBus>>>,
    /// The lines between buses (parallel lines allowed).
    #[schemars(with = "Option<Vec<RawLine>>")]
    pub line: Option<Vec<Spanned<RawLine>>>,
}

/// `[[grid.bus]]`: a bus of the grid.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Bus")]
pub(crate) struct RawBus {
    /// Name of the bus: unique, non-empty, no comma, quote or line break (it names CSV columns).
    #[schemars(with = "String", length(min = 1))]
    pub id: Opt<String>,
    /// C_DC, capacitance to ground at the bus [F]. Default grid.capacitance.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub capacitance: Opt<f64>,
}

/// `[[grid.line]]`: a line between two buses.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Line")]
pub(crate) struct RawLine {
    /// The bus id at one end.
    #[schemars(with = "String")]
    pub from: Opt<String>,
    /// The bus id at the other end (not `from`).
    #[schemars(with = "String")]
    pub to: Opt<String>,
    /// Series resistance [Ω].
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub resistance: Opt<f64>,
    /// Series inductance [H]; 0: purely resistive. Default 0.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub inductance: Opt<f64>,
}

/// A DER's converter mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
#[schemars(rename = "Mode")]
pub(crate) enum RawMode {
    Auto,
    Vsc,
    Csc,
}

/// `[[der]]`: a distributed energy resource and its converter.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Der")]
pub(crate) struct RawDer {
    /// u, the DER id, also its address on the networks: unique (1 ..= 255 under policy =
    /// "dynamic").
    #[schemars(with = "i64", range(min = 1, max = 4294967295_i64))]
    pub id: Opt<i64>,
    /// Position [x, y] in the plane [m], for the wireless graph and jammers.
    // a `Vec` and not `[f64; 2]`: serde's array impl silently drops extra elements
    #[schemars(with = "Vec<f64>", length(equal = 2))]
    pub position: Opt<Vec<f64>>,
    /// P_{u,M}, capacity (maximum produced power) [W].
    #[schemars(with = "f64", range(min = 0))]
    pub capacity: Opt<f64>,
    /// The commissioned rating [W], known to every DER: a power-talk claim above it is capped
    /// at it ([security] claims). At least `capacity` ([generation] max with [generation]).
    /// Default `capacity`, or [generation] max.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub rating: Opt<f64>,
    /// The bus the converter feeds; required when the grid has two or more buses.
    #[schemars(with = "Option<String>")]
    pub bus: Opt<String>,
    /// r_u, droop (virtual) resistance [Ω]. Default [control] droop.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub droop: Opt<f64>,
    /// "auto": the selection decides VSC or CSC; "vsc": always a voltage source; "csc":
    /// always a current source. Default "auto".
    #[schemars(with = "Option<RawMode>")]
    pub mode: Opt<RawMode>,
    /// Connected at t = 0; false for a DER that plugs in later with a "join" event. Default
    /// true.
    #[schemars(with = "Option<bool>")]
    pub online: Opt<bool>,
}

/// `[[load]]`: a constant-resistance load.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Load")]
pub(crate) struct RawLoad {
    /// Name, referenced by "load" events: unique, non-empty, no comma, quote or line break.
    /// Default "load1", "load2", … by position in the file.
    #[schemars(with = "Option<String>", length(min = 1))]
    pub id: Opt<String>,
    /// The bus the load is on; required when the grid has two or more buses.
    #[schemars(with = "Option<String>")]
    pub bus: Opt<String>,
    /// P_d, power drawn at v_ref [W]; the load is the resistance v_ref² / power.
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub power: Opt<f64>,
}

/// `[demand]`: the demand statistics of the selection's metric J^cq = 1 − Q((Σ_{u∉V} P_u − μ)/σ).
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Demand")]
pub(crate) struct RawDemand {
    /// μ, mean power demand [W]. Default 14440.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub mean: Opt<f64>,
    /// σ, standard deviation of the power demand [W]. Default 1200.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub std: Opt<f64>,
}

/// `[generation]`: present, every DER's capacity is redrawn uniformly in [min, max] at each
/// tertiary period.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Generation")]
pub(crate) struct RawGeneration {
    /// p_min, lower bound of the draw [W]. Default 1000.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub min: Opt<f64>,
    /// p_max, upper bound of the draw [W], >= min. Default 4000.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub max: Opt<f64>,
}

/// How the voltage sources are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
#[schemars(rename = "Policy")]
pub(crate) enum RawPolicy {
    Dynamic,
    Static,
}

/// `[selection]`: the voltage-source selection.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Selection")]
pub(crate) struct RawSelection {
    /// p_abs, highest allowed probability that the VSC DERs absorb power (J^cq < p_abs), in
    /// (0, 1). Default 0.01.
    #[schemars(
        with = "Option<f64>",
        extend("exclusiveMinimum" = 0, "exclusiveMaximum" = 1)
    )]
    pub p_abs: Opt<f64>,
    /// "dynamic": DVSSS, Alg. 1 every tertiary period; "static": the set `static` for the
    /// whole run. Default "dynamic".
    #[schemars(with = "Option<RawPolicy>")]
    pub policy: Opt<RawPolicy>,
    /// V, the static voltage-source set (policy = "static", where it is required), or the
    /// commissioning set (policy = "dynamic"): existing DER ids, each once.
    #[serde(rename = "static")]
    #[schemars(with = "Option<Vec<super::schema::DerId>>", length(min = 1), extend("uniqueItems" = true))]
    pub static_set: Opt<Vec<Spanned<i64>>>,
    /// Prefer, among the feasible sets, those that stay connected without any one member.
    /// Default true; false with [powertalk] protocol = "paper".
    #[schemars(with = "Option<bool>")]
    pub robust: Opt<bool>,
}

/// `[security]`: the defences of the wireless data plane and of the power-talk claims.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Security")]
pub(crate) struct RawSecurity {
    /// Every gossip and hello packet carries an HMAC-SHA256 tag, a counter and its send time;
    /// forged, altered, replayed and stale packets are refused. Default true.
    #[schemars(with = "Option<bool>")]
    pub authentication: Opt<bool>,
    /// The network secret the DERs' keys are derived from at commissioning. Default a fixed
    /// public string.
    #[schemars(with = "Option<String>", length(min = 1))]
    pub secret: Opt<String>,
    /// F, resilient consensus (W-MSR): each VSC drops the F_u largest and smallest neighbour
    /// states around its own. Default 0.
    #[schemars(with = "Option<i64>", range(min = 0, max = 8))]
    pub trim: Opt<i64>,
    /// A neighbour's gossiped voltage estimate farther than this share of v_ref from the VSC's
    /// own measurement is refused, and its sender flagged after 1 s; 0: off. In [0, 1).
    /// Default 0.
    #[schemars(with = "Option<f64>", range(min = 0), extend("exclusiveMaximum" = 1))]
    pub plausibility: Opt<f64>,
    /// b, symbols of an HMAC tag on every power-talk claim (resilient protocol); 0: off.
    /// Default 0.
    #[schemars(
        with = "Option<i64>",
        range(min = 0, max = sdmg_agent::powertalk::resilient::frames::MAX_TAG_BITS)
    )]
    pub frame_tag: Opt<i64>,
    /// Power-talk plausibility: a capacity claim above the DER's rating is capped at it, and
    /// (resilient protocol) a link counts only when both its ends announce it. Default true.
    #[schemars(with = "Option<bool>")]
    pub claims: Opt<bool>,
    /// A DER claims no link to the DERs it flagged, and a DER disowned by two or more of its
    /// claimed neighbours is no voltage-source candidate. Default true.
    #[schemars(with = "Option<bool>")]
    pub exclude_flagged: Opt<bool>,
}

/// `[wireless]`: the DERs' wireless network.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Wireless")]
pub(crate) struct RawWireless {
    /// ρ, communication range [m]: two DERs are neighbours when at most ρ apart. Default 175.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub range: Opt<f64>,
    /// Probability that a wireless packet is lost, in [0, 1). Default 0.
    #[schemars(with = "Option<f64>", range(min = 0), extend("exclusiveMaximum" = 1))]
    pub loss: Opt<f64>,
}

/// `[control]`: the hierarchical control.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Control")]
pub(crate) struct RawControl {
    /// Run the distributed secondary control (false: droop control only). Default true.
    #[schemars(with = "Option<bool>")]
    pub secondary: Opt<bool>,
    /// r_d, default droop resistance of every DER [Ω]. Default 0.385.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub droop: Opt<f64>,
    /// T^pc, primary control (sampling) period [s]. Default 1e-4.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub primary_period: Opt<f64>,
    /// T^sc, secondary control period (one gossip round) [s], a whole multiple of
    /// primary_period. Default 1e-2.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub secondary_period: Opt<f64>,
    /// T^tc, tertiary period [s] (DVSSS, power-talk channel, capacity draws), a whole multiple
    /// of secondary_period. Default 20.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub tertiary_period: Opt<f64>,
    /// K^pc_p, proportional gain of the primary PI. Default 3.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub kp_primary: Opt<f64>,
    /// K^pc_i, integral gain of the primary PI [1/s]. Default 170.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub ki_primary: Opt<f64>,
    /// K^sc_{v,p}, proportional gain of the secondary voltage PI. Default 0.1.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub kp_v: Opt<f64>,
    /// K^sc_{v,i}, integral gain of the secondary voltage PI [1/s]. Default 20.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub ki_v: Opt<f64>,
    /// K^sc_{i,p}, proportional gain of the secondary current PI [Ω]. Default 0.1.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub kp_i: Opt<f64>,
    /// K^sc_{i,i}, integral gain of the secondary current PI [Ω/s]. Default 20.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub ki_i: Opt<f64>,
    /// τ_f, time constant of the low-pass filter on the output current in the droop term [s];
    /// 0 disables it. Default 1e-3.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub current_filter: Opt<f64>,
    /// Which equations the secondary control runs: "consistent" (sdmg's self-consistent form)
    /// or "paper" (the paper's as printed). Default "consistent".
    #[schemars(with = "Option<RawSecondaryForm>")]
    pub secondary_form: Opt<RawSecondaryForm>,
}

/// The secondary control's equations (docs/model.md, "Secondary control").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
#[schemars(rename = "SecondaryForm")]
pub(crate) enum RawSecondaryForm {
    Consistent,
    Paper,
}

/// `[powertalk]`: the power-talk channel (PTCh), bits sent over the DC bus by deviating v_ref.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "PowerTalk")]
pub(crate) struct RawPowerTalk {
    /// σ_s, CSMA virtual slot (carrier-sensing duration) [s], at least control.primary_period
    /// under DVSSS. Default 0.003.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub slot: Opt<f64>,
    /// b, bits of a power-talk packet. Default 8.
    #[schemars(with = "Option<i64>", range(min = 1, max = 64))]
    pub bits: Opt<i64>,
    /// T^pt, symbol period [s]. Default 0.01.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub symbol: Opt<f64>,
    /// a^pt, symbol amplitude (deviation of v_ref) [V], at most 5 % of grid.v_ref under DVSSS.
    /// Default 0.5.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub amplitude: Opt<f64>,
    /// τ, guard time: lag before a symbol is observed [s], shorter than `symbol` under DVSSS.
    /// Default 0.0028.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub guard: Opt<f64>,
    /// p*_c, target probability of a collision-free contention phase, in (0, 1). Default 0.8.
    #[schemars(
        with = "Option<f64>",
        extend("exclusiveMinimum" = 0, "exclusiveMaximum" = 1)
    )]
    pub target_pc: Opt<f64>,
    /// T^d, neighbour discovery before each PTCh [s], shorter than control.tertiary_period.
    /// Default 10.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub discovery: Opt<f64>,
    /// σ, rms Gaussian noise of the DERs' bus-voltage samples during the channel [V].
    /// Default 0.01.
    #[schemars(with = "Option<f64>", range(min = 0))]
    pub noise: Opt<f64>,
    /// "resilient" (recovery rounds, announcements by interval) or "paper" (the paper's
    /// channel as printed). Default "resilient".
    #[schemars(with = "Option<RawProtocol>")]
    pub protocol: Opt<RawProtocol>,
    /// R, resilient protocol: recovery rounds after the main round. Default 3.
    #[schemars(with = "Option<i64>", range(min = 0, max = 8))]
    pub recovery_rounds: Opt<i64>,
    /// B_r, resilient protocol: back-off window of a recovery round [slots]. Default 20.
    #[schemars(with = "Option<i64>", range(min = 2, max = 10000))]
    pub recovery_window: Opt<i64>,
    /// V_max, resilient protocol: the most voltage sources its carrier sensing is
    /// dimensioned for. Default 16.
    #[schemars(with = "Option<i64>", range(min = 1, max = 256))]
    pub max_sources: Opt<i64>,
}

/// The power-talk protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
#[schemars(rename = "Protocol")]
pub(crate) enum RawProtocol {
    Resilient,
    Paper,
}

/// `[run]`: the run's length.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Run")]
pub(crate) struct RawRun {
    /// Simulated time [s]. Default 3 × control.tertiary_period.
    #[schemars(with = "Option<f64>", extend("exclusiveMinimum" = 0))]
    pub duration: Opt<f64>,
}
