//! `sdmg ptch`: dimensioning of the power-talk channel, for the resilient protocol
//! ([`sdmg_agent::powertalk::resilient::layout`]) and for the paper's (eqs. pc, cf).

use super::{load_scenario, print_json};
use crate::error::{CliError, Result};
use sdmg_agent::powertalk::capacity::{
    WIDE_CAPACITY_BITS, WIDE_MAX_WATTS, WIDE_MIN_WATTS, WIDE_RESOLUTION,
};
use sdmg_agent::powertalk::dimensioning::{
    DimensionError, Ptch, PtchParams, dimension, dimension_layout,
};
use sdmg_agent::powertalk::frame::{CAPACITY_BITS, CAPACITY_STEP};
use sdmg_agent::powertalk::resilient::frames::{CLAIM_BITS, announce_bits};
use sdmg_agent::powertalk::resilient::layout::{ResilientLayout, SENSE_Z, WEAKEST_MARGIN};
use sdmg_sim::dvsss::{self, MAX_CAPACITY, MAX_ID};
use sdmg_sim::scenario::{Control, PowerTalk, Protocol, Scenario};
use serde::Serialize;
use std::path::PathBuf;

/// The protocol whose channel is dimensioned.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProtocolArg {
    /// Recovery rounds, announcements by interval, a threshold for any voltage-source set
    Resilient,
    /// The paper's: one contention phase and the token phase
    Paper,
}

/// Flags override the values taken from `--scenario`; without a scenario the defaults are
/// the paper's (U = 9 DERs in a full mesh, Table II) and the resilient protocol's.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The channel's protocol [default: the scenario's, else resilient]
    #[arg(long, value_enum, value_name = "PROTOCOL")]
    protocol: Option<ProtocolArg>,
    /// U, number of DERs [default: 9, or the scenario's: its online DERs for the paper
    /// protocol, all its DERs (commissioned, online or not) for the resilient one]
    #[arg(long, value_name = "U")]
    ders: Option<usize>,
    /// e, number of wireless-graph edges (paper protocol) [default: 36, a full mesh of 9, or
    /// the scenario's graph]
    #[arg(long, value_name = "E")]
    edges: Option<usize>,
    /// p*_c, target probability of a collision-free contention phase [default: 0.8]
    #[arg(long, value_name = "P")]
    target_pc: Option<f64>,
    /// σ_s, CSMA virtual slot [s] [default: 0.003]
    #[arg(long, value_name = "S")]
    slot: Option<f64>,
    /// b, bits per frame (paper protocol) [default: 8]
    #[arg(long, value_name = "B")]
    bits: Option<u32>,
    /// T^pt, symbol period [s] [default: 0.01]
    #[arg(long, value_name = "S")]
    symbol: Option<f64>,
    /// τ, guard time [s] [default: 0.0028]
    #[arg(long, value_name = "S")]
    guard: Option<f64>,
    /// R, recovery rounds after the main round (resilient protocol) [default: 3, or the
    /// scenario's]
    #[arg(long, value_name = "R", value_parser = clap::value_parser!(u32).range(0..=8))]
    recovery_rounds: Option<u32>,
    /// B_r, back-off window of each recovery round [slots] (resilient protocol) [default: 20,
    /// or the scenario's]
    #[arg(long, value_name = "B_R", value_parser = clap::value_parser!(u32).range(2..=10_000))]
    recovery_window: Option<u32>,
    /// σ, rms noise of one bus-voltage sample [V] (resilient protocol) [default: 0.01, or the
    /// scenario's powertalk.noise]
    #[arg(long, value_name = "SIGMA")]
    noise: Option<f64>,
    /// T^pc, sampling period of the bus voltage [s] (resilient protocol) [default: 1e-4, or
    /// the scenario's control.primary_period]
    #[arg(long, value_name = "T")]
    sample_period: Option<f64>,
    /// T^tc, tertiary period, for the fit check [s] (resilient protocol) [default: 20, or the
    /// scenario's]
    #[arg(long, value_name = "T")]
    tertiary_period: Option<f64>,
    /// T^d, neighbour discovery before the channel, for the fit check [s] (resilient
    /// protocol) [default: 10, or the scenario's]
    #[arg(long, value_name = "T")]
    discovery: Option<f64>,
    /// b, symbols of an authentication tag on every claim: prints what it costs and whether
    /// the channel still fits T^tc − T^d (resilient protocol) [default: the scenario's
    /// security.frame_tag, else none]
    #[arg(long, value_name = "B", value_parser = clap::value_parser!(u32).range(1..=256))]
    tag_bits: Option<u32>,
    /// Take U and e from the scenario's DERs and wireless graph, the rest from its [powertalk]
    /// and [control]
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Print one JSON object instead of the readable summary
    #[arg(long)]
    json: bool,
}

impl Args {
    /// The flags that only the resilient protocol uses, with whether each was given.
    fn resilient_only(&self) -> [(&'static str, bool); 7] {
        [
            ("--tag-bits", self.tag_bits.is_some()),
            ("--recovery-rounds", self.recovery_rounds.is_some()),
            ("--recovery-window", self.recovery_window.is_some()),
            ("--noise", self.noise.is_some()),
            ("--sample-period", self.sample_period.is_some()),
            ("--tertiary-period", self.tertiary_period.is_some()),
            ("--discovery", self.discovery.is_some()),
        ]
    }
}

/// The channel parameters of a scenario: its online DERs, their unit-disk wireless graph and
/// its `[powertalk]` section.
pub fn params_of(scenario: &Scenario) -> PtchParams {
    let online: Vec<[f64; 2]> = scenario
        .ders
        .iter()
        .filter(|d| d.online)
        .map(|d| d.position)
        .collect();
    let pt = &scenario.powertalk;
    PtchParams {
        ders: online.len(),
        edges: sdmg_sim::wireless::unit_disk_links(&online, scenario.wireless.range).len(),
        target_pc: pt.target_pc,
        slot: pt.slot,
        bits: pt.bits,
        symbol: pt.symbol,
        guard: pt.guard,
    }
}

/// What the flags start from: a scenario's values, or the defaults.
struct Base {
    paper: PtchParams,
    powertalk: PowerTalk,
    control: Control,
    /// Every `[[der]]`, online or not.
    commissioned: usize,
    /// `[security] frame_tag` (0: none).
    frame_tag: usize,
    /// Where U of the paper protocol came from, for the error when it is 0.
    scenario: Option<PathBuf>,
}

impl Base {
    fn of(args: &Args) -> Result<Base> {
        Ok(match &args.scenario {
            Some(path) => {
                let s = load_scenario(path)?;
                Base {
                    paper: params_of(&s),
                    powertalk: s.powertalk,
                    control: s.control,
                    commissioned: s.ders.len(),
                    frame_tag: s.security.frame_tag,
                    scenario: Some(path.clone()),
                }
            }
            None => Base {
                paper: PtchParams::PAPER,
                powertalk: PowerTalk::default(),
                control: Control::default(),
                commissioned: PtchParams::PAPER.ders,
                frame_tag: 0,
                scenario: None,
            },
        })
    }
}

/// A duration flag (or the value it defaults to): finite and > 0.
fn positive(flag: &str, what: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CliError::input(format!(
            "{flag}: {what} must be a finite number > 0 s, got {value}"
        )))
    }
}

pub fn run(args: &Args) -> Result<()> {
    let base = Base::of(args)?;
    let p = PtchParams {
        ders: args.ders.unwrap_or(base.paper.ders),
        edges: args.edges.unwrap_or(base.paper.edges),
        target_pc: args.target_pc.unwrap_or(base.paper.target_pc),
        slot: args.slot.unwrap_or(base.paper.slot),
        bits: args.bits.unwrap_or(base.paper.bits),
        symbol: args.symbol.unwrap_or(base.paper.symbol),
        guard: args.guard.unwrap_or(base.paper.guard),
    };
    if let (0, None, Some(path)) = (p.ders, args.ders, &base.scenario) {
        return Err(CliError::input(format!(
            "{}: no DER is online, and the paper's dimensioning (shown for either protocol) \
             counts the online DERs: pass --ders U",
            path.display()
        )));
    }
    let protocol = match args.protocol {
        Some(ProtocolArg::Resilient) => Protocol::Resilient,
        Some(ProtocolArg::Paper) => Protocol::Paper,
        None => base.powertalk.protocol,
    };
    let d = dimension(&p).map_err(|e| dimension_error(&e, args))?;
    let resilient = match protocol {
        Protocol::Paper => {
            let given: Vec<&str> = args
                .resilient_only()
                .into_iter()
                .filter_map(|(flag, set)| set.then_some(flag))
                .collect();
            if !given.is_empty() {
                let from = if args.protocol.is_some() {
                    "--protocol paper"
                } else {
                    "the scenario's protocol = \"paper\""
                };
                let verb = if given.len() == 1 { "applies" } else { "apply" };
                return Err(CliError::input(format!(
                    "{} only {verb} to the resilient protocol, and {from} was chosen: \
                     pass --protocol resilient, or leave them out",
                    given.join(", ")
                )));
            }
            None
        }
        Protocol::Resilient => Some(resilient(args, &base, &p)?),
    };
    let out = Output {
        paper: PaperJson::from(&d),
        resilient,
    };
    if args.json {
        return print_json(&out);
    }
    match &out.resilient {
        Some(r) => {
            print!("{}", describe_resilient(r));
            println!("\nThe paper's dimensioning (--protocol paper), for comparison:");
            print!("{}", describe(&p, &d));
        }
        None => {
            print!("{}", describe(&p, &d));
            print!("{}", describe_layout(&p)?);
        }
    }
    Ok(())
}

/// The resilient channel for the flags over `base`; `p` carries the flags shared with the
/// paper protocol (σ_s, T^pt, τ, p*_c).
fn resilient(args: &Args, base: &Base, p: &PtchParams) -> Result<Resilient> {
    let mut pt = base.powertalk;
    pt.slot = p.slot;
    pt.symbol = p.symbol;
    pt.guard = p.guard;
    pt.target_pc = p.target_pc;
    if let Some(r) = args.recovery_rounds {
        pt.recovery_rounds = r;
    }
    if let Some(w) = args.recovery_window {
        pt.recovery_window = w;
    }
    if let Some(noise) = args.noise {
        if !(noise.is_finite() && noise >= 0.0) {
            return Err(CliError::input(format!(
                "--noise: the rms noise σ must be a finite number >= 0 V, got {noise}"
            )));
        }
        pt.noise = noise;
    }
    let mut control = base.control;
    if let Some(t) = args.sample_period {
        control.primary_period = positive("--sample-period", "the sampling period T^pc", t)?;
    }
    if let Some(t) = args.tertiary_period {
        control.tertiary_period = positive("--tertiary-period", "the tertiary period T^tc", t)?;
    }
    if let Some(t) = args.discovery {
        pt.discovery = positive("--discovery", "the neighbour discovery T^d", t)?;
    }
    if pt.discovery >= control.tertiary_period {
        return Err(CliError::input(format!(
            "--discovery: the neighbour discovery T^d = {} s must be shorter than the tertiary \
             period T^tc = {} s (--tertiary-period): the channel runs after it in each period",
            pt.discovery, control.tertiary_period
        )));
    }
    let ders = args.ders.unwrap_or(base.commissioned);
    if ders > MAX_ID as usize {
        return Err(CliError::input(format!(
            "--ders: the resilient protocol's claims carry 8-bit DER ids (1 to {MAX_ID}), so at \
             most {MAX_ID} DERs, got U = {ders}"
        )));
    }
    let tag = match args.tag_bits {
        Some(b) => Some(b as usize),
        None => (base.frame_tag > 0).then_some(base.frame_tag),
    };
    Resilient::dimension(&pt, &control, ders, tag).map_err(|e| dimension_error(&e, args))
}

/// A parameter set that cannot be dimensioned, with the flag (and the scenario's key) to
/// change.
fn dimension_error(e: &DimensionError, args: &Args) -> CliError {
    let (flag, key) = match e {
        DimensionError::Guard(_) | DimensionError::GuardNotShorter { .. } => ("--guard", "guard"),
        DimensionError::Duration { name, .. } if name.starts_with("slot") => ("--slot", "slot"),
        DimensionError::Duration { name, .. } if name.starts_with("symbol") => {
            ("--symbol", "symbol")
        }
        DimensionError::Duration { .. } => ("--sample-period", "control.primary_period"),
        DimensionError::TargetPc(_) => ("--target-pc", "target_pc"),
        DimensionError::NoBits => ("--bits", "bits"),
        DimensionError::NoDers
        | DimensionError::TooManyDers(_)
        | DimensionError::WindowTooLarge { .. } => ("--ders", "[[der]]"),
        DimensionError::Overflow { .. } => ("--slot, --symbol, --guard", "slot, symbol, guard"),
    };
    match &args.scenario {
        Some(path) => CliError::input(format!(
            "{flag} (or powertalk.{key} of {}): {e}",
            path.display()
        )),
        None => CliError::input(format!("{flag}: {e}")),
    }
}

/// The resilient channel a scenario's simulation runs (its `[powertalk]` and `[control]`,
/// every commissioned DER), as `sdmg ptch --scenario` prints it.
pub fn resilient_of(scenario: &Scenario) -> Result<Resilient> {
    let ders = scenario.ders.len();
    let tag = (scenario.security.frame_tag > 0).then_some(scenario.security.frame_tag);
    Resilient::dimension(&scenario.powertalk, &scenario.control, ders, tag).map_err(CliError::run)
}

/// The `--json` object. The paper's six keys always (the paper protocol prints exactly
/// these); `resilient` as well when the protocol is the resilient one. Durations in seconds.
#[derive(Serialize, Debug)]
pub struct Output {
    #[serde(flatten)]
    pub paper: PaperJson,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resilient: Option<Resilient>,
}

/// The paper's dimensioning, eqs. (pc) and (cf).
#[derive(Serialize, Debug)]
pub struct PaperJson {
    pub backoff_window: u64,
    pub p_c: f64,
    pub t_dt: f64,
    pub t_contention: f64,
    pub t_contention_free: f64,
    pub t_ptch: f64,
}

impl From<&Ptch> for PaperJson {
    fn from(d: &Ptch) -> Self {
        PaperJson {
            backoff_window: d.backoff_window,
            p_c: d.p_c,
            t_dt: d.t_dt,
            t_contention: d.t_contention,
            t_contention_free: d.t_contention_free,
            t_ptch: d.t_ptch,
        }
    }
}

/// The resilient channel as dimensioned (layout module doc), with its fit in the tertiary
/// period and its miss probability. Durations in seconds, voltages in volts.
#[derive(Serialize, Debug)]
pub struct Resilient {
    /// U, the commissioned DERs.
    pub ders: usize,
    /// a^pt.
    pub amplitude: f64,
    /// σ, rms noise of one sample.
    pub noise: f64,
    /// T^pc.
    pub sample_period: f64,
    /// a_min = a^pt/(1.25·U).
    pub weakest: f64,
    /// θ = a_min/2.
    pub threshold: f64,
    /// z: n is the smallest count with θ/(σ·√(2/n)) ≥ z.
    pub sense_z: f64,
    /// n, samples of each carrier-sense window.
    pub sense_samples: usize,
    /// σ_s' = max(σ_s, τ + n·T^pc).
    pub slot: f64,
    /// T^s, settling after every transmission.
    pub settle: f64,
    /// Symbols of a claim.
    pub claim_symbols: usize,
    /// T^dt' = claim + T^s + τ + n·T^pc.
    pub t_dt: f64,
    /// B of the main round.
    pub backoff_window: u64,
    /// p*_c, the target B is dimensioned for.
    pub target_pc: f64,
    /// p_c of the main round.
    pub p_c: f64,
    /// T^c = U·T^dt' + B·σ_s'.
    pub t_contention: f64,
    /// R.
    pub rounds: usize,
    /// B_r.
    pub recovery_window: u64,
    /// K, claims that fit in a recovery round.
    pub recovery_frames: usize,
    /// T^q, one request slot.
    pub t_request: f64,
    /// T^r = K·T^dt' + B_r·σ_s', one recovery round.
    pub t_round: f64,
    /// Each recovery round, in order.
    pub recovery: Vec<RecoveryRound>,
    /// The announcements: one slot per commissioned DER, M = U.
    pub announcements: Vec<Announcements>,
    /// T^rep(U) = (U + 1)·T^q + T^dt': the repair of a missed claim after the
    /// announcements (its request slot, one slot per commissioned DER, the claim sent again).
    pub t_repair: f64,
    /// T^rp(U) = (U + 1)·T^q: the report of the DERs cut off from the wireless network at
    /// the channel's end (its request slot, one slot per commissioned DER).
    pub t_report: f64,
    /// T^c + T^q + T^a(U) + T^q + T^q (the repair's and the report's request slots, idle).
    pub t_channel_quiet: f64,
    /// T^c + R·(T^q + T^r) + T^a(U) + T^rep(U) + T^rp(U).
    pub t_channel: f64,
    /// The worst case within the tertiary period, after the discovery.
    pub fit: Fit,
    /// Carrier-sense error probability per slot, Q(θ/(σ·√(2/n))).
    pub p_sense: f64,
    /// Slots a DER senses over every round, B + R·(B_r + 1).
    pub sense_slots: f64,
    /// The carrier-sense part of p_miss, U·slots·p_sense.
    pub p_miss_sense: f64,
    /// The MAC part: some claim never gets through the rounds.
    pub p_unresolved: f64,
    /// P(some online DER is missing from the roster), per channel.
    pub p_miss: f64,
    /// The capacity field of a claim, against the paper protocol's.
    pub capacity: CapacityField,
    /// What a tag on every claim costs (`--tag-bits`, or the scenario's `frame_tag`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tag: Option<TagCost>,
}

/// The channel with a b-symbol authentication tag on every claim (`ResilientLayout::with_tag`,
/// `[security] frame_tag`), against the untagged one. Durations in seconds.
#[derive(Serialize, Debug)]
pub struct TagCost {
    /// b.
    pub bits: usize,
    /// b·T^pt, added to every claim.
    pub t_frame: f64,
    /// T^dt' with the tag.
    pub t_dt: f64,
    /// T^c with the tag.
    pub t_contention: f64,
    /// T^r with the tag.
    pub t_round: f64,
    /// T^rep(U) with the tag.
    pub t_repair: f64,
    /// Claims of the worst case: U + R·K + 1.
    pub claims: usize,
    /// T^PTCh without a collision, with the tag.
    pub t_channel_quiet: f64,
    /// T^PTCh at worst, with the tag.
    pub t_channel: f64,
    /// t_channel minus the untagged worst case, claims·b·T^pt.
    pub t_extra: f64,
    /// settle + baseline + t_channel + margin.
    pub needed: f64,
    /// needed ≤ T^tc − T^d.
    pub fits: bool,
    /// T^tc − T^d − needed (negative: by how much it does not fit).
    pub spare: f64,
    /// The shortest T^tc the tagged worst case fits, T^d + needed.
    pub min_tertiary_period: f64,
}

/// One recovery round, times from the start of the main round.
#[derive(Serialize, Debug)]
pub struct RecoveryRound {
    /// 1 ..= R.
    pub round: usize,
    /// B_r.
    pub window: u64,
    /// K.
    pub claims: usize,
    /// T^q of the request slot before it.
    pub t_request: f64,
    /// T^r.
    pub t_round: f64,
    /// When it starts, after its request slot, if every earlier round ran.
    pub start: f64,
    /// When it ends at the latest.
    pub end: f64,
}

/// The announcements of M slots (one per commissioned DER).
#[derive(Serialize, Debug)]
pub struct Announcements {
    /// M.
    pub intervals: usize,
    /// Symbols of one announcement (11 + M − 1).
    pub symbols: usize,
    /// One announcement slot, settling and guard included.
    pub t_slot: f64,
    /// T^a(M) = M·t_slot.
    pub t_announce: f64,
}

/// Whether the worst-case channel fits in T^tc − T^d (as `sdmg simulate` requires).
#[derive(Serialize, Debug)]
pub struct Fit {
    /// T^tc.
    pub tertiary_period: f64,
    /// T^d.
    pub discovery: f64,
    /// T^tc − T^d.
    pub budget: f64,
    /// Settling after the discovery, max(0.1 s, τ).
    pub settle: f64,
    /// Baseline averaging at the start of the channel.
    pub baseline: f64,
    /// Two samples of margin before the next period, 2·T^pc.
    pub margin: f64,
    /// settle + baseline + t_channel + margin.
    pub needed: f64,
    /// The same without a collision (t_channel_quiet).
    pub needed_quiet: f64,
    /// needed ≤ budget.
    pub fits: bool,
    /// budget − needed (negative: by how much it does not fit).
    pub spare: f64,
}

/// A claim's capacity field and what it costs over the paper protocol's.
#[derive(Serialize, Debug)]
pub struct CapacityField {
    /// Bits of the field (logarithmic scale).
    pub bits: usize,
    /// Smallest non-zero capacity [W].
    pub min_watts: f64,
    /// Largest capacity [W].
    pub max_watts: f64,
    /// Worst relative quantization error in [min_watts, max_watts].
    pub resolution: f64,
    /// The paper protocol's field: bits, step [W], largest capacity [W].
    pub paper_bits: usize,
    pub paper_step_watts: f64,
    pub paper_max_watts: f64,
    /// Symbols more per claim than the paper protocol's field.
    pub extra_symbols: usize,
    /// What they cost in the main round, U·extra·T^pt.
    pub t_extra: f64,
}

impl Resilient {
    /// The channel of `ders` commissioned DERs under `pt` and `control`, dimensioned as the
    /// simulator dimensions it.
    fn dimension(
        pt: &PowerTalk,
        control: &Control,
        ders: usize,
        tag: Option<usize>,
    ) -> std::result::Result<Resilient, DimensionError> {
        let settings = dvsss::settings(pt, control, ders);
        let layout = dvsss::layout(pt, &settings)?;
        let mut r = Resilient::new(&layout, pt, control);
        r.tag = tag.map(|bits| TagCost::new(&layout, bits, pt, control));
        Ok(r)
    }

    fn new(l: &ResilientLayout, pt: &PowerTalk, control: &Control) -> Resilient {
        let u = l.ders;
        let tpc = control.primary_period;
        let recovery = (1..=l.rounds)
            .map(|r| {
                let start =
                    l.t_contention + (r - 1) as f64 * (l.t_request + l.t_round) + l.t_request;
                RecoveryRound {
                    round: r,
                    window: l.recovery_window,
                    claims: l.recovery_frames,
                    t_request: l.t_request,
                    t_round: l.t_round,
                    start,
                    end: start + l.t_round,
                }
            })
            .collect();
        let announcements = [u]
            .into_iter()
            .map(|m| Announcements {
                intervals: m,
                symbols: announce_bits(m),
                t_slot: l.announce_slot(m),
                t_announce: l.t_announce(m),
            })
            .collect();
        let budget = control.tertiary_period - pt.discovery;
        let needed = dvsss::channel_time(l, u, tpc);
        let around = dvsss::ChannelOverhead::of(l, tpc);
        let miss = l.miss();
        let extra_symbols = WIDE_CAPACITY_BITS - CAPACITY_BITS;
        Resilient {
            ders: u,
            amplitude: pt.amplitude,
            noise: pt.noise,
            sample_period: tpc,
            weakest: l.weakest,
            threshold: l.threshold,
            sense_z: SENSE_Z,
            sense_samples: l.sense_samples,
            slot: l.slot,
            settle: l.settle,
            claim_symbols: CLAIM_BITS,
            t_dt: l.t_dt,
            backoff_window: l.backoff_window,
            target_pc: pt.target_pc,
            p_c: l.p_c,
            t_contention: l.t_contention,
            rounds: l.rounds,
            recovery_window: l.recovery_window,
            recovery_frames: l.recovery_frames,
            t_request: l.t_request,
            t_round: l.t_round,
            recovery,
            announcements,
            t_repair: l.t_repair(u),
            t_report: l.t_report(u),
            t_channel_quiet: l.t_channel_quiet(u),
            t_channel: l.t_channel(u),
            fit: Fit {
                tertiary_period: control.tertiary_period,
                discovery: pt.discovery,
                budget,
                settle: around.settle,
                baseline: around.baseline,
                margin: around.margin,
                needed,
                needed_quiet: around.around(l.t_channel_quiet(u)),
                fits: needed <= budget,
                spare: budget - needed,
            },
            p_sense: l.p_sense,
            sense_slots: miss.sensed_slots,
            p_miss_sense: miss.p_sense_total,
            p_unresolved: miss.p_unresolved,
            p_miss: miss.p_miss,
            capacity: CapacityField {
                bits: WIDE_CAPACITY_BITS,
                min_watts: WIDE_MIN_WATTS,
                max_watts: WIDE_MAX_WATTS,
                resolution: WIDE_RESOLUTION,
                paper_bits: CAPACITY_BITS,
                paper_step_watts: CAPACITY_STEP,
                paper_max_watts: MAX_CAPACITY,
                extra_symbols,
                t_extra: u as f64 * extra_symbols as f64 * l.symbol,
            },
            tag: None,
        }
    }
}

impl TagCost {
    fn new(l: &ResilientLayout, bits: usize, pt: &PowerTalk, control: &Control) -> TagCost {
        let u = l.ders;
        let t = l.with_tag(bits);
        let tpc = control.primary_period;
        let needed = dvsss::channel_time(&t, u, tpc);
        let budget = control.tertiary_period - pt.discovery;
        TagCost {
            bits,
            t_frame: bits as f64 * l.symbol,
            t_dt: t.t_dt,
            t_contention: t.t_contention,
            t_round: t.t_round,
            t_repair: t.t_repair(u),
            claims: u + l.rounds * l.recovery_frames + 1,
            t_channel_quiet: t.t_channel_quiet(u),
            t_channel: t.t_channel(u),
            t_extra: t.t_channel(u) - l.t_channel(u),
            needed,
            fits: needed <= budget,
            spare: budget - needed,
            min_tertiary_period: pt.discovery + needed,
        }
    }
}

/// `w` [W] in W, kW or MW.
fn watts(w: f64) -> String {
    match w {
        w if w >= 1e6 => format!("{} MW", w / 1e6),
        w if w >= 1e3 => format!("{} kW", w / 1e3),
        w => format!("{w} W"),
    }
}

/// A readable account of the resilient channel.
pub fn describe_resilient(r: &Resilient) -> String {
    let mut s = format!(
        "Resilient power-talk channel (--protocol resilient) for U = {u} commissioned DERs\n\
         \x20 weakest transmitter   a_min   = {amin:.4} V   (a^pt/({margin}·U), a^pt = {a} V)\n\
         \x20 carrier-sense level   θ       = {theta:.4} V   (a_min/2, whatever the voltage-source set)\n\
         \x20 sensing window        n       = {n} samples of T^pc = {tpc} s   \
         (θ/(σ·√(2/n)) = {zn:.2} ≥ {z}, σ = {sigma} V)\n\
         \x20 slot                  σ_s'    = {slot:.4} s   (max(σ_s, τ + n·T^pc))\n\
         \x20 one claim             T^dt'   = {tdt:.4} s   ({cb} symbols, settling T^s = {ts:.4} s, \
         τ, n·T^pc)\n\
         \x20 main round            B       = {b}   (p_c = {pc:.4} > p*_c = {tgt})\n\
         \x20                       T^c     = {tc:.4} s   (U·T^dt' + B·σ_s')\n",
        u = r.ders,
        amin = r.weakest,
        margin = WEAKEST_MARGIN,
        a = r.amplitude,
        theta = r.threshold,
        n = r.sense_samples,
        tpc = r.sample_period,
        zn = if r.noise > 0.0 {
            r.threshold / (r.noise * (2.0 / r.sense_samples as f64).sqrt())
        } else {
            f64::INFINITY
        },
        z = r.sense_z,
        sigma = r.noise,
        slot = r.slot,
        tdt = r.t_dt,
        cb = r.claim_symbols,
        ts = r.settle,
        b = r.backoff_window,
        pc = r.p_c,
        tgt = r.target_pc,
        tc = r.t_contention,
    );
    if r.recovery.is_empty() {
        s += "  recovery rounds       none (R = 0): one request slot ends the rounds\n";
    }
    for k in &r.recovery {
        s += &format!(
            "  recovery round {i:<6} T^q + T^r = {tq:.4} + {tr:.4} s   (B_r = {w}, \
             K = {c} claims), ends by {end:.4} s\n",
            i = k.round,
            tq = k.t_request,
            tr = k.t_round,
            w = k.window,
            c = k.claims,
            end = k.end,
        );
    }
    for (i, a) in r.announcements.iter().enumerate() {
        let label = if i == 0 { "announcements" } else { "" };
        let why = "one slot per commissioned DER, T^s, τ";
        s += &format!(
            "  {label:<21} {name:<7} = {t:.4} s   ({m} × {sym} symbols, {why})\n",
            name = format!("T^a({})", a.intervals),
            t = a.t_announce,
            m = a.intervals,
            sym = a.symbols,
        );
    }
    let f = &r.fit;
    let verdict = if f.fits {
        format!("fits, {:.4} s to spare", f.spare)
    } else {
        format!("does NOT fit, {:.4} s too long", -f.spare)
    };
    let hint = if f.fits {
        ""
    } else {
        "  what helps            a longer --tertiary-period, a shorter --discovery, a lower \
         --target-pc, --recovery-rounds or --recovery-window, or --protocol paper\n"
    };
    s += &format!(
        "  repair                T^rep({u}) = {trep:.4} s   ({u1}·T^q + T^dt': request, one slot \
         per DER, the missed claim again)\n\
         \x20 cut-off report        T^rp({u}) = {tcut:.4} s   ({u1}·T^q: request, one slot \
         per DER, raised by a DER that hears no other on the wireless network)\n\
         \x20 channel, no collision T^PTCh  = {tq:.4} s   (T^c + T^q + T^a({u}) + T^q + T^q)\n\
         \x20 channel, worst case   T^PTCh  = {tw:.4} s   (T^c + {rr}·(T^q + T^r) + T^a({u}) + \
         T^rep({u}) + T^rp({u}))\n\
         \x20 fit in T^tc − T^d     {need:.4} s of {budget:.4} s ({ttc} s − {td} s): {verdict}\n\
         \x20                       ({st:.4} s settling + {bl:.4} s baseline + worst case + \
         2·T^pc; {nq:.4} s without a collision)\n\
         {hint}\
         \x20 miss probability      p_miss  = {pm:.3e} per channel (some online DER missing \
         from the roster)\n\
         \x20                       = MAC {pu:.3e} (p_unresolved: a claim never got through)\n\
         \x20                       + carrier sense {ps:.2e} ({u} DERs × {slots} slots × \
         {p1:.2e})\n\
         \x20 capacity field        {cb} bits, log scale {lo} – {hi} within ±{res:.3} % \
         (paper: {pb} bits of {step} W, ≤ {pmax} W)\n\
         \x20                       {x} more symbols per claim: U·{x}·T^pt = {tx:.4} s of the \
         main round\n",
        tq = r.t_channel_quiet,
        tw = r.t_channel,
        trep = r.t_repair,
        tcut = r.t_report,
        u = r.ders,
        u1 = r.ders + 1,
        rr = r.rounds,
        need = f.needed,
        budget = f.budget,
        ttc = f.tertiary_period,
        td = f.discovery,
        st = f.settle,
        bl = f.baseline,
        nq = f.needed_quiet,
        pm = r.p_miss,
        pu = r.p_unresolved,
        ps = r.p_miss_sense,
        slots = r.sense_slots,
        p1 = r.p_sense,
        cb = r.capacity.bits,
        lo = watts(r.capacity.min_watts),
        hi = watts(r.capacity.max_watts),
        res = 100.0 * r.capacity.resolution,
        pb = r.capacity.paper_bits,
        step = r.capacity.paper_step_watts,
        pmax = r.capacity.paper_max_watts,
        x = r.capacity.extra_symbols,
        tx = r.capacity.t_extra,
    );
    if let Some(t) = &r.tag {
        s += &describe_tag(t, r);
    }
    s
}

/// The lines of `--tag-bits`.
fn describe_tag(t: &TagCost, r: &Resilient) -> String {
    let verdict = if t.fits {
        format!("fits, {:.4} s to spare", t.spare)
    } else {
        format!(
            "does NOT fit, {:.4} s too long (it fits from T^tc = {:.4} s)",
            -t.spare, t.min_tertiary_period
        )
    };
    format!(
        "  claim tag             b = {b} symbols on every claim: +{tf:.4} s each (b·T^pt)\n\
         \x20                       T^dt' = {tdt:.4} s, T^c = {tc:.4} s, T^r = {tr:.4} s, \
         T^rep({u}) = {trep:.4} s\n\
         \x20                       channel {tq:.4} s without a collision, {tw:.4} s at worst \
         (+{tx:.4} s: {n} claims of the worst case)\n\
         \x20                       fit in T^tc − T^d: {need:.4} s of {budget:.4} s: {verdict}\n",
        b = t.bits,
        tf = t.t_frame,
        tdt = t.t_dt,
        tc = t.t_contention,
        tr = t.t_round,
        u = r.ders,
        trep = t.t_repair,
        tq = t.t_channel_quiet,
        tw = t.t_channel,
        tx = t.t_extra,
        n = t.claims,
        need = t.needed,
        budget = r.fit.budget,
    )
}

/// The same channel with the frames sdmg actually sends: what the integrity checks cost.
pub fn describe_layout(p: &PtchParams) -> Result<String> {
    let l = dimension_layout(p).map_err(CliError::input)?;
    Ok(format!(
        "With sdmg's frames ({fb}-symbol contention frames: preamble, id, capacity, CRC-8; \
         token messages: link bitmap, digest, CRC-8):\n\
         \x20 one transmission       T^dt    = {tdt:.4} s\n\
         \x20 contention (CSMA)      T^c     = {tc:.4} s\n\
         \x20 contention-free        T^cf    = {tcf:.4} s   ({tb} symbols, any e)\n\
         \x20 power-talk channel     T^PTCh  = {t:.4} s   (of which {ti:.4} s integrity checks)\n",
        fb = l.frame_bits,
        tdt = l.t_dt,
        tc = l.t_contention,
        tcf = l.t_contention_free,
        tb = l.token_bits,
        t = l.t_ptch,
        ti = l.t_integrity,
    ))
}

/// A readable account of the dimensioning.
pub fn describe(p: &PtchParams, d: &Ptch) -> String {
    format!(
        "Power-talk channel for U = {u} DERs and e = {e} wireless edges\n\
         \x20 frame b = {b} bits of T^pt = {tpt} s, guard τ = {tau} s, slot σ_s = {slot} s\n\
         \x20 back-off window        B       = {bw}   (p_c = {pc:.4} > p*_c = {tgt})\n\
         \x20 one transmission       T^dt    = {tdt:.4} s\n\
         \x20 contention (CSMA)      T^c     = {tc:.4} s\n\
         \x20 contention-free        T^cf    = {tcf:.4} s\n\
         \x20 power-talk channel     T^PTCh  = {t:.4} s\n",
        u = p.ders,
        e = p.edges,
        b = p.bits,
        tpt = p.symbol,
        tau = p.guard,
        slot = p.slot,
        bw = d.backoff_window,
        pc = d.p_c,
        tgt = p.target_pc,
        tdt = d.t_dt,
        tc = d.t_contention,
        tcf = d.t_contention_free,
        t = d.t_ptch,
    )
}
