//! The scenario file format (TOML) and the validated [`Scenario`] it becomes.
//!
//! Two layers keep data and validation apart: `raw` mirrors the file (every key optional,
//! spanned, unknown keys rejected by serde) and `validate` turns it into a [`Scenario`] with every
//! default filled in from Table II of the paper, every reference resolved to an index and every
//! constraint checked. Errors carry the file, line, column and key ([`ScenarioError`]).
//!
//! The format is documented for users in `docs/scenario.md`; [`CASE_STUDY`] is the paper's case
//! study as a commented file.

// Units are written `[s]`, `[V]`, … in doc comments, which rustdoc would take for links.
#![allow(rustdoc::broken_intra_doc_links)]

mod events;
pub mod powertalk;
mod raw;
mod schema;
mod validate;
mod warning;
mod write;

use std::path::Path;

pub use crate::keys::{ErrorKind, ScenarioError};
pub use schema::json_schema;
/// The form of the secondary control's equations: the controller's own type.
pub use sdmg_agent::secondary::SecondaryForm;
pub use warning::{ScenarioWarning, Site, Validated};

/// The paper's case study (Results section, Table II) as a commented scenario file;
/// `sdmg example` prints it.
pub const CASE_STUDY: &str = include_str!("case_study.toml");

/// A validated scenario: every default filled, every reference resolved to an index.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name of the scenario, shown in outputs (default `"unnamed"`).
    pub name: String,
    /// Seed of every random stream of a run (default 0).
    pub seed: u64,
    /// The DC network: reference voltage, buses, lines.
    pub grid: Grid,
    /// The DERs, set `U`, in ascending `id` order (whatever the file order); never empty.
    pub ders: Vec<Der>,
    /// The loads, in file order (possibly none).
    pub loads: Vec<Load>,
    /// Statistics of the power demand `P_d ~ N(μ, σ²)` used by `J^cq`.
    pub demand: Demand,
    /// Random DER capacities; `None` keeps the capacities of the file for the whole run.
    pub generation: Option<Generation>,
    /// Selection of the voltage source set `V`.
    pub selection: Selection,
    /// Wireless network parameters.
    pub wireless: Wireless,
    /// `[security]`, the defences of the data plane (docs/security.md).
    pub security: Security,
    /// Primary and secondary control parameters and periods.
    pub control: Control,
    /// Power-talk channel parameters.
    pub powertalk: PowerTalk,
    /// Length of the run.
    pub run: Run,
    /// Events in file order; see [`Scenario::events_by_time`].
    pub events: Vec<Event>,
}

/// The DC network.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// v_ref, reference (nominal) bus voltage [V]
    pub v_ref: f64,
    /// Buses; a file without `[[grid.bus]]` gives the single bus `"bus"`. Never empty.
    pub buses: Vec<Bus>,
    /// Lines between buses (none on a one-bus grid).
    pub lines: Vec<Line>,
}

/// A bus of the DC network.
#[derive(Debug, Clone, PartialEq)]
pub struct Bus {
    /// Unique name, referenced by DERs, loads and lines.
    pub id: String,
    /// C_DC, capacitance to ground at the bus (the DERs' output filters) [F]
    pub capacitance: f64,
}

/// A line (series R–L) between two distinct buses.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Index into [`Grid::buses`].
    pub from: usize,
    /// Index into [`Grid::buses`], different from `from`.
    pub to: usize,
    /// Series resistance [Ω], > 0
    pub resistance: f64,
    /// Series inductance [H], >= 0 (0: purely resistive)
    pub inductance: f64,
}

/// How a DER's converter is allowed to operate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    /// VSC or CSC as the selection decides (default).
    Auto,
    /// Always voltage source control (always in `V`).
    Vsc,
    /// Always current source control (never in `V`).
    Csc,
}

/// A distributed energy resource `u ∈ U` and its power-electronic converter.
#[derive(Debug, Clone, PartialEq)]
pub struct Der {
    /// u, the DER's id (positive, unique); also its address in the networks
    pub id: u32,
    /// Position in the plane [m], for the wireless unit-disk graph and jammers
    pub position: [f64; 2],
    /// P_{u,M}, capacity (maximum produced power) [W]; redrawn every tertiary period when
    /// [`Scenario::generation`] is set
    pub capacity: f64,
    /// The commissioned rating [W], the most P_{u,M} can be: known to every DER, which caps
    /// a power-talk claim above it (`[security] claims`). `[[der]] rating`, by default the
    /// capacity, or `[generation] max` when capacities are drawn; never below either.
    pub rating: f64,
    /// Index into [`Grid::buses`] of the bus the converter feeds.
    pub bus: usize,
    /// r_u, droop (virtual) resistance [Ω]
    pub droop: f64,
    /// Allowed operation mode.
    pub mode: Mode,
    /// Whether the DER is connected at t = 0; `false` for a DER that joins by a `join` event.
    pub online: bool,
}

/// A load, modelled as the constant resistance `v_ref² / power`.
#[derive(Debug, Clone, PartialEq)]
pub struct Load {
    /// Unique name (default `load1`, `load2`, … in file order).
    pub id: String,
    /// Index into [`Grid::buses`].
    pub bus: usize,
    /// P_d, power drawn at v_ref [W], > 0
    pub power: f64,
}

impl Load {
    /// The load's resistance `v_ref² / P` [Ω] for reference voltage `v_ref` [V].
    pub fn resistance(&self, v_ref: f64) -> f64 {
        v_ref * v_ref / self.power
    }
}

/// Gaussian power demand statistics, `P_d ~ N(μ, σ²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demand {
    /// μ, mean power demand [W]
    pub mean: f64,
    /// σ, standard deviation of the power demand [W] (Table II prints σ² = 1.44 kW, i.e.
    /// σ² = 1.44 (kW)², σ = 1.2 kW)
    pub std: f64,
}

impl Demand {
    /// σ², variance of the power demand [W²]
    pub fn variance(&self) -> f64 {
        self.std * self.std
    }
}

impl Default for Demand {
    fn default() -> Self {
        Demand {
            mean: 14_440.0,
            std: 1_200.0,
        }
    }
}

/// Random DER capacities: at each tertiary period every capacity is drawn uniformly in
/// `[min, max]` from the run's seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Generation {
    /// p_min, lower bound of the capacity draw [W]
    pub min: f64,
    /// p_max, upper bound of the capacity draw [W]
    pub max: f64,
}

impl Default for Generation {
    fn default() -> Self {
        Generation {
            min: 1_000.0,
            max: 4_000.0,
        }
    }
}

/// How the voltage source set `V` is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Policy {
    /// DVSSS: Alg. 1 run every tertiary period over power talk (default).
    Dynamic,
    /// The fixed set [`Selection::static_set`], as in the state of the art.
    Static,
}

/// Selection of the voltage source set `V`.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// p_abs, highest allowed probability that VSC DERs absorb power, in (0, 1)
    pub p_abs: f64,
    /// Dynamic (DVSSS) or static.
    pub policy: Policy,
    /// The static VSC set (DER ids, ascending, each an existing DER): the set used when
    /// `policy` is [`Policy::Static`] (then always `Some`), the comparison set otherwise.
    pub static_set: Option<Vec<u32>>,
    /// DVSSS prefers sets that stay connected when any one member leaves
    /// (`sdmg_agent::selection::select_robust`, docs/model.md). Default: on with the
    /// resilient protocol, off with `protocol = "paper"` (Alg. 1 as printed).
    pub robust: bool,
}

impl Selection {
    /// The fixed VSC set when the policy is static, `None` when it is dynamic.
    pub fn fixed_set(&self) -> Option<&[u32]> {
        match self.policy {
            Policy::Static => self.static_set.as_deref(),
            Policy::Dynamic => None,
        }
    }
}

impl Default for Selection {
    fn default() -> Self {
        Selection {
            p_abs: 0.01,
            policy: Policy::Dynamic,
            static_set: None,
            robust: true,
        }
    }
}

/// The defences of the wireless data plane and of the power-talk claims (docs/security.md).
#[derive(Debug, Clone, PartialEq)]
pub struct Security {
    /// Every gossip and hello packet carries an HMAC-SHA256 tag, a counter and is checked
    /// against a replay window ([`sdmg_agent::auth`]).
    pub authentication: bool,
    /// The network secret the DERs' keys are derived from at commissioning.
    pub secret: String,
    /// F of the resilient consensus (W-MSR): the F largest and F smallest neighbour states
    /// dropped per component; 0: plain averaging.
    pub trim: usize,
    /// A neighbour's voltage estimate farther than this share of v_ref from the VSC's own
    /// measurement is refused and its sender flagged; 0: no check.
    pub plausibility: f64,
    /// b, symbols of the authentication tag on every power-talk claim (resilient protocol,
    /// [`sdmg_agent::powertalk::resilient::frames::ClaimTag`]); 0: none.
    pub frame_tag: usize,
    /// Power-talk plausibility: a capacity claim above the DER's rating is capped at it, and
    /// a link counts only when both its ends announce it (resilient protocol).
    pub claims: bool,
    /// The reaction to a flag: a DER claims no link to the DERs it flagged, and a DER that two
    /// or more of its claimed neighbours disown is no voltage-source candidate.
    pub exclude_flagged: bool,
}

/// The secret of a scenario that sets none: public, for simulation only.
pub const DEFAULT_SECRET: &str = "sdmg-commissioning-secret";

impl Default for Security {
    fn default() -> Self {
        Security {
            authentication: true,
            secret: DEFAULT_SECRET.to_owned(),
            trim: 0,
            plausibility: 0.0,
            frame_tag: 0,
            claims: true,
            exclude_flagged: true,
        }
    }
}

/// The wireless data-plane network.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wireless {
    /// ρ, communication range of the unit-disk graph [m]
    pub range: f64,
    /// Packet-loss probability of every wireless packet, in [0, 1)
    pub loss: f64,
}

impl Default for Wireless {
    fn default() -> Self {
        Wireless {
            range: 175.0,
            loss: 0.0,
        }
    }
}

/// Primary (droop + PI) and secondary (gossip + PI) control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Control {
    /// Whether the distributed secondary control runs (false: droop control only)
    pub secondary: bool,
    /// r_d, default droop (virtual) resistance of every DER [Ω]
    pub droop: f64,
    /// T^pc, primary control period [s]
    pub primary_period: f64,
    /// T^sc, secondary control period [s], a whole multiple of T^pc
    pub secondary_period: f64,
    /// T^tc, tertiary control period [s] (DVSSS and power talk period T^e), a whole multiple of
    /// T^sc
    pub tertiary_period: f64,
    /// K^pc_p, proportional gain of the primary PI controller
    pub kp_primary: f64,
    /// K^pc_i, integral gain of the primary PI controller [1/s]
    pub ki_primary: f64,
    /// K^sc_{v,p}, proportional gain of the secondary voltage PI controller
    pub kp_v: f64,
    /// K^sc_{v,i}, integral gain of the secondary voltage PI controller [1/s]
    pub ki_v: f64,
    /// K^sc_{i,p}, proportional gain of the secondary current PI controller [Ω]
    pub kp_i: f64,
    /// K^sc_{i,i}, integral gain of the secondary current PI controller [Ω/s]
    pub ki_i: f64,
    /// τ_f, time constant of the first-order filter on the output current in the droop term
    /// r_u·i_u [s]; 0 disables it (not in the paper: see docs/model.md)
    pub current_filter: f64,
    /// Which equations the secondary control runs (`secondary_form`)
    pub secondary_form: SecondaryForm,
}

impl Control {
    /// T^sc / T^pc, primary periods per secondary period (>= 1)
    pub fn primary_per_secondary(&self) -> u64 {
        whole_ratio(self.secondary_period, self.primary_period)
    }

    /// T^tc / T^sc, secondary periods per tertiary period (>= 1)
    pub fn secondary_per_tertiary(&self) -> u64 {
        whole_ratio(self.tertiary_period, self.secondary_period)
    }

    /// T^tc / T^pc, primary periods per tertiary period (>= 1)
    pub fn primary_per_tertiary(&self) -> u64 {
        self.primary_per_secondary() * self.secondary_per_tertiary()
    }
}

/// `a / b` rounded to the nearest integer, saturating (validation guarantees it is whole).
fn whole_ratio(a: f64, b: f64) -> u64 {
    (a / b).round() as u64
}

impl Default for Control {
    fn default() -> Self {
        Control {
            secondary: true,
            droop: 0.385,
            primary_period: 1e-4,
            secondary_period: 1e-2,
            tertiary_period: 20.0,
            kp_primary: 3.0,
            ki_primary: 170.0,
            kp_v: 0.1,
            ki_v: 20.0,
            kp_i: 0.1,
            ki_i: 20.0,
            current_filter: 1e-3,
            secondary_form: SecondaryForm::Consistent,
        }
    }
}

/// The power-talk channel (PTCh): binary modulation of v_ref over the DC bus with CSMA access.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerTalk {
    /// σ_s, CSMA virtual slot (carrier-sensing duration) [s]
    pub slot: f64,
    /// b, bits of one power-talk packet, >= 1
    pub bits: u32,
    /// T^pt, symbol period [s]
    pub symbol: f64,
    /// a^pt, symbol amplitude (deviation of v_ref) [V]
    pub amplitude: f64,
    /// τ, guard time / observation lag for the bus to settle [s]
    pub guard: f64,
    /// p*_c, target probability of a collision-free contention phase, in (0, 1)
    pub target_pc: f64,
    /// T^d, neighbour discovery duration before each PTCh [s]
    pub discovery: f64,
    /// RMS of the bus-voltage measurement noise seen by the power-talk receivers [V]
    pub noise: f64,
    /// The channel's protocol (default: the resilient one; "paper" reproduces the paper).
    pub protocol: Protocol,
    /// R, recovery rounds of the resilient protocol after the main contention round
    pub recovery_rounds: u32,
    /// B_r, back-off window of each recovery round [slots]
    pub recovery_window: u32,
    /// V_max, the most voltage sources the resilient channel's sensing is dimensioned for
    /// (its threshold follows `a^pt/(1.25·min(U, V_max))`)
    pub max_sources: u32,
}

/// The power-talk protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Protocol {
    /// A claim slot per commissioned DER, recovery rounds, announcements by commissioned DER,
    /// thresholds for any voltage-source set up to `max_sources` (docs/powertalk.md,
    /// "Resilient protocol"); the default.
    Resilient,
    /// The paper's: one contention phase, the token phase in roster order, no
    /// retransmission. Reproduces Table III and Fig. 8 as printed.
    Paper,
}

impl Protocol {
    pub fn as_str(self) -> &'static str {
        match self {
            Protocol::Resilient => "resilient",
            Protocol::Paper => "paper",
        }
    }
}

impl PowerTalk {
    /// T^dt = b·T^pt + τ, duration of one DER's transmission [s]
    pub fn transmission_time(&self) -> f64 {
        f64::from(self.bits) * self.symbol + self.guard
    }
}

impl Default for PowerTalk {
    fn default() -> Self {
        PowerTalk {
            slot: 0.003,
            bits: 8,
            symbol: 0.01,
            amplitude: 0.5,
            guard: 0.0028,
            target_pc: 0.8,
            discovery: 10.0,
            noise: 0.01,
            protocol: Protocol::Resilient,
            recovery_rounds: 3,
            recovery_window: 20,
            max_sources: 16,
        }
    }
}

/// The run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    /// Simulated time [s] (default 3 T^tc)
    pub duration: f64,
}

/// Something that happens at a given time.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Time of the event [s], >= 0
    pub at: f64,
    /// What happens.
    pub kind: EventKind,
}

/// What an [`Event`] does.
#[derive(Debug, Clone, PartialEq)]
pub enum EventKind {
    /// A load changes its power (at v_ref).
    Load {
        /// Index into [`Scenario::loads`].
        load: usize,
        /// New power drawn at v_ref [W], > 0
        power: f64,
    },
    /// An attack on the cyber layer (a jammer, forged or replayed packets: [`crate::attack`]).
    Attack(crate::attack::Spec),
    /// A DER disconnects from the grid and the networks.
    Trip {
        /// Index into [`Scenario::ders`].
        der: usize,
    },
    /// An offline DER connects (plug and play).
    Join {
        /// Index into [`Scenario::ders`].
        der: usize,
    },
}

impl EventKind {
    /// A constant jammer of the disk of `radius` [m] around `center` [m], on until `until` [s]
    /// (`None`: the end of the run).
    pub fn jam(center: [f64; 2], radius: f64, until: Option<f64>) -> EventKind {
        EventKind::Attack(crate::attack::Spec::Jam(
            crate::attack::jammer::Jam::constant(center, radius, until),
        ))
    }

    /// Whether it is a jammer.
    pub fn is_jam(&self) -> bool {
        matches!(self, EventKind::Attack(crate::attack::Spec::Jam(_)))
    }
}

impl Scenario {
    /// Reads, parses and validates a scenario file; messages name the file as given. The
    /// warnings are dropped: [`Validated::from_path`] keeps them.
    pub fn from_path(path: &Path) -> Result<Scenario, ScenarioError> {
        Validated::from_path(path).map(|v| v.scenario)
    }

    /// Parses and validates the bytes of a scenario file (UTF-8 checked first); `origin` is
    /// the file name shown in messages. The warnings are dropped ([`Validated::from_bytes`]).
    pub fn from_bytes(bytes: Vec<u8>, origin: &str) -> Result<Scenario, ScenarioError> {
        Validated::from_bytes(bytes, origin).map(|v| v.scenario)
    }

    /// Parses and validates scenario text; `origin` is the file name shown in messages. The
    /// warnings are dropped ([`Validated::from_toml_str`]).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        Validated::from_toml_str(text, origin).map(|v| v.scenario)
    }

    /// The paper's case study ([`CASE_STUDY`]).
    pub fn case_study() -> Scenario {
        Scenario::from_toml_str(CASE_STUDY, "case_study.toml")
            .expect("the embedded case study is valid (tested)")
    }

    /// Index into [`Scenario::ders`] of the DER with this id.
    pub fn der_index(&self, id: u32) -> Option<usize> {
        self.ders.binary_search_by_key(&id, |d| d.id).ok()
    }

    /// Index into [`Grid::buses`] of the bus with this id.
    pub fn bus_index(&self, id: &str) -> Option<usize> {
        self.grid.buses.iter().position(|b| b.id == id)
    }

    /// Index into [`Scenario::loads`] of the load with this id.
    pub fn load_index(&self, id: &str) -> Option<usize> {
        self.loads.iter().position(|l| l.id == id)
    }

    /// The DER positions [m], in [`Scenario::ders`] order.
    pub fn positions(&self) -> Vec<[f64; 2]> {
        self.ders.iter().map(|d| d.position).collect()
    }

    /// The links of the wireless unit-disk graph with range ρ, as pairs of DER indices.
    pub fn wireless_links(&self) -> Vec<(usize, usize)> {
        crate::wireless::unit_disk_links(&self.positions(), self.wireless.range)
    }

    /// (at [s], power [W]) of every `load` event of load `load` (index), in file order.
    pub fn load_steps(&self, load: usize) -> Vec<(f64, f64)> {
        self.events
            .iter()
            .filter_map(|e| match e.kind {
                EventKind::Load { load: l, power } if l == load => Some((e.at, power)),
                _ => None,
            })
            .collect()
    }

    /// The events sorted by time; events at the same time keep their file order.
    pub fn events_by_time(&self) -> Vec<&Event> {
        let mut events: Vec<&Event> = self.events.iter().collect();
        events.sort_by(|a, b| a.at.total_cmp(&b.at));
        events
    }
}
