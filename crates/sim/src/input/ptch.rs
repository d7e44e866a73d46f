//! The dimensioning of the power-talk channel as `sdmg ptch` computes and prints it (`--json`):
//! the resilient protocol's ([`sdmg_agent::powertalk::resilient::layout`]) and the paper's
//! (eqs. pc, cf), from a scenario's values or the defaults with overrides ([`Request`]).
//! One typed output ([`Output`]) for the CLI and the Python package.

use crate::scenario::powertalk::{self, MAX_CAPACITY, MAX_ID};
use crate::scenario::{Control, PowerTalk, Protocol, Scenario};
use sdmg_agent::powertalk::capacity::{
    WIDE_CAPACITY_BITS, WIDE_MAX_WATTS, WIDE_MIN_WATTS, WIDE_RESOLUTION,
};
use sdmg_agent::powertalk::dimensioning::{DimensionError, Ptch, PtchParams, dimension};
use sdmg_agent::powertalk::frame::{CAPACITY_BITS, CAPACITY_STEP};
use sdmg_agent::powertalk::resilient::frames::{CLAIM_BITS, SLOT_CLAIM_BITS, announce_bits};
use sdmg_agent::powertalk::resilient::layout::{ResilientLayout, SENSE_Z};
use serde::{Deserialize, Serialize};

/// The values that override a scenario's (or the defaults): `sdmg ptch`'s flags, one field
/// each (`ders` is `--ders`, …). Messages name the flags.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Request {
    /// The channel's protocol; `None`: the scenario's, else resilient.
    pub protocol: Option<Protocol>,
    pub ders: Option<usize>,
    pub edges: Option<usize>,
    pub target_pc: Option<f64>,
    pub slot: Option<f64>,
    pub bits: Option<u32>,
    pub symbol: Option<f64>,
    pub guard: Option<f64>,
    /// R, 0 to 8.
    pub recovery_rounds: Option<u32>,
    /// B_r, 2 to 10 000.
    pub recovery_window: Option<u32>,
    /// V_max, 1 to 256.
    pub max_sources: Option<u32>,
    pub noise: Option<f64>,
    pub sample_period: Option<f64>,
    pub tertiary_period: Option<f64>,
    pub discovery: Option<f64>,
    /// 1 to 256.
    pub tag_bits: Option<u32>,
}

impl Request {
    /// The flags that only the resilient protocol uses, with whether each was given.
    fn resilient_only(&self) -> [(&'static str, bool); 8] {
        [
            ("--tag-bits", self.tag_bits.is_some()),
            ("--max-sources", self.max_sources.is_some()),
            ("--recovery-rounds", self.recovery_rounds.is_some()),
            ("--recovery-window", self.recovery_window.is_some()),
            ("--noise", self.noise.is_some()),
            ("--sample-period", self.sample_period.is_some()),
            ("--tertiary-period", self.tertiary_period.is_some()),
            ("--discovery", self.discovery.is_some()),
        ]
    }

    /// The ranges that the CLI's parser enforces on its integer flags.
    fn check_ranges(&self) -> Result<(), String> {
        let ranges = [
            ("--recovery-rounds", self.recovery_rounds, 0, 8),
            ("--recovery-window", self.recovery_window, 2, 10_000),
            ("--max-sources", self.max_sources, 1, 256),
            ("--tag-bits", self.tag_bits, 1, 256),
        ];
        for (flag, value, lo, hi) in ranges {
            if let Some(v) = value
                && !(lo..=hi).contains(&v)
            {
                return Err(format!("{flag}: {v} is not in {lo}..={hi}"));
            }
        }
        Ok(())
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
        edges: crate::wireless::unit_disk_links(&online, scenario.wireless.range).len(),
        target_pc: pt.target_pc,
        slot: pt.slot,
        bits: pt.bits,
        symbol: pt.symbol,
        guard: pt.guard,
    }
}

/// What the flags start from: a scenario's values, or the defaults.
struct Base<'a> {
    paper: PtchParams,
    powertalk: PowerTalk,
    control: Control,
    /// Every `[[der]]`, online or not.
    commissioned: usize,
    /// `[security] frame_tag` (0: none).
    frame_tag: usize,
    /// The scenario's file name, for the messages.
    scenario: Option<&'a str>,
}

impl<'a> Base<'a> {
    fn of(scenario: Option<(&Scenario, &'a str)>) -> Base<'a> {
        match scenario {
            Some((s, origin)) => Base {
                paper: params_of(s),
                powertalk: s.powertalk,
                control: s.control,
                commissioned: s.ders.len(),
                frame_tag: s.security.frame_tag,
                scenario: Some(origin),
            },
            None => Base {
                paper: PtchParams::PAPER,
                powertalk: PowerTalk::default(),
                control: Control::default(),
                commissioned: PtchParams::PAPER.ders,
                frame_tag: 0,
                scenario: None,
            },
        }
    }
}

/// A duration flag (or the value it defaults to): finite and > 0.
fn positive(flag: &str, what: &str, value: f64) -> Result<f64, String> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(format!(
            "{flag}: {what} must be a finite number > 0 s, got {value}"
        ))
    }
}

/// The channel of `req` over `scenario` (its values and its file name, for the messages) or
/// the defaults: the paper's six numbers always, the resilient channel when the protocol is
/// resilient. Also the paper protocol's parameters, which the CLI's text shows. An error is a
/// bad input, said in one line naming the flag (and the scenario's key).
pub fn dimension_request(
    req: &Request,
    scenario: Option<(&Scenario, &str)>,
) -> Result<(PtchParams, Ptch, Output), String> {
    req.check_ranges()?;
    let base = Base::of(scenario);
    let p = PtchParams {
        ders: req.ders.unwrap_or(base.paper.ders),
        edges: req.edges.unwrap_or(base.paper.edges),
        target_pc: req.target_pc.unwrap_or(base.paper.target_pc),
        slot: req.slot.unwrap_or(base.paper.slot),
        bits: req.bits.unwrap_or(base.paper.bits),
        symbol: req.symbol.unwrap_or(base.paper.symbol),
        guard: req.guard.unwrap_or(base.paper.guard),
    };
    if let (0, None, Some(path)) = (p.ders, req.ders, base.scenario) {
        return Err(format!(
            "{path}: no DER is online, and the paper's dimensioning (shown for either protocol) \
             counts the online DERs: pass --ders U"
        ));
    }
    let protocol = req.protocol.unwrap_or(base.powertalk.protocol);
    let d = dimension(&p).map_err(|e| dimension_error(&e, base.scenario))?;
    let resilient = match protocol {
        Protocol::Paper => {
            let given: Vec<&str> = req
                .resilient_only()
                .into_iter()
                .filter_map(|(flag, set)| set.then_some(flag))
                .collect();
            if !given.is_empty() {
                let from = if req.protocol.is_some() {
                    "--protocol paper"
                } else {
                    "the scenario's protocol = \"paper\""
                };
                let verb = if given.len() == 1 { "applies" } else { "apply" };
                return Err(format!(
                    "{} only {verb} to the resilient protocol, and {from} was chosen: \
                     pass --protocol resilient, or leave them out",
                    given.join(", ")
                ));
            }
            None
        }
        Protocol::Resilient => Some(resilient(req, &base, &p)?),
    };
    let out = Output {
        paper: d,
        resilient,
    };
    Ok((p, d, out))
}

/// The resilient channel for the flags over `base`; `p` carries the flags shared with the
/// paper protocol (σ_s, T^pt, τ, p*_c).
fn resilient(req: &Request, base: &Base<'_>, p: &PtchParams) -> Result<Resilient, String> {
    let mut pt = base.powertalk;
    pt.slot = p.slot;
    pt.symbol = p.symbol;
    pt.guard = p.guard;
    pt.target_pc = p.target_pc;
    if let Some(r) = req.recovery_rounds {
        pt.recovery_rounds = r;
    }
    if let Some(w) = req.recovery_window {
        pt.recovery_window = w;
    }
    if let Some(v) = req.max_sources {
        pt.max_sources = v;
    }
    if let Some(noise) = req.noise {
        if !(noise.is_finite() && noise >= 0.0) {
            return Err(format!(
                "--noise: the rms noise σ must be a finite number >= 0 V, got {noise}"
            ));
        }
        pt.noise = noise;
    }
    let mut control = base.control;
    if let Some(t) = req.sample_period {
        control.primary_period = positive("--sample-period", "the sampling period T^pc", t)?;
    }
    if let Some(t) = req.tertiary_period {
        control.tertiary_period = positive("--tertiary-period", "the tertiary period T^tc", t)?;
    }
    if let Some(t) = req.discovery {
        pt.discovery = positive("--discovery", "the neighbour discovery T^d", t)?;
    }
    if pt.discovery >= control.tertiary_period {
        return Err(format!(
            "--discovery: the neighbour discovery T^d = {} s must be shorter than the tertiary \
             period T^tc = {} s (--tertiary-period): the channel runs after it in each period",
            pt.discovery, control.tertiary_period
        ));
    }
    let ders = req.ders.unwrap_or(base.commissioned);
    if ders > MAX_ID as usize {
        return Err(format!(
            "--ders: the resilient protocol's claims carry 8-bit DER ids (1 to {MAX_ID}), so at \
             most {MAX_ID} DERs, got U = {ders}"
        ));
    }
    let tag = match req.tag_bits {
        Some(b) => Some(b as usize),
        None => (base.frame_tag > 0).then_some(base.frame_tag),
    };
    Resilient::dimension(&pt, &control, ders, tag).map_err(|e| dimension_error(&e, base.scenario))
}

/// A parameter set that cannot be dimensioned, with the flag (and the scenario's key) to
/// change.
fn dimension_error(e: &DimensionError, scenario: Option<&str>) -> String {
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
    match scenario {
        Some(path) => format!("{flag} (or powertalk.{key} of {path}): {e}"),
        None => format!("{flag}: {e}"),
    }
}

/// The resilient channel a scenario's simulation runs (its `[powertalk]` and `[control]`,
/// every commissioned DER), as `sdmg ptch --scenario` prints it.
pub fn resilient_of(scenario: &Scenario) -> Result<Resilient, DimensionError> {
    let ders = scenario.ders.len();
    let tag = (scenario.security.frame_tag > 0).then_some(scenario.security.frame_tag);
    Resilient::dimension(&scenario.powertalk, &scenario.control, ders, tag)
}

/// The `--json` object. The paper's six keys always (the paper protocol prints exactly
/// these); `resilient` as well when the protocol is the resilient one. Durations in seconds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Output {
    #[serde(flatten)]
    /// The paper's dimensioning, eqs. (pc) and (cf).
    pub paper: Ptch,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resilient: Option<Resilient>,
}

/// The resilient channel as dimensioned (layout module doc), with its fit in the tertiary
/// period and its miss probability. Durations in seconds, voltages in volts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Resilient {
    /// U, the commissioned DERs.
    pub ders: usize,
    /// a^pt.
    pub amplitude: f64,
    /// σ, rms noise of one sample.
    pub noise: f64,
    /// T^pc.
    pub sample_period: f64,
    /// V_max = min(U, max_sources), the most voltage sources the sensing is dimensioned for.
    pub sources: usize,
    /// a_min = a^pt/(1.25·V_max).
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
    /// T^w = max(T^s, 40 ms), the quiet time before a carrier-sense reference window.
    pub quiet: f64,
    /// N, samples averaged in each symbol.
    pub symbol_samples: usize,
    /// Symbols of a claim in its slot of the main round (no id).
    pub slot_claim_symbols: usize,
    /// T^cl = claim + T^s + τ, one slot of the main round.
    pub claim_slot: f64,
    /// T^c = U·T^cl + T^w − T^s, the main round and its quiet end.
    pub t_main: f64,
    /// Symbols of a claim with its id (recovery rounds, repair).
    pub claim_symbols: usize,
    /// T^dt' = claim + T^w + τ + n·T^pc.
    pub t_dt: f64,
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
    /// Slots a DER senses at worst, R·(B_r + 1) + 2·(U + 1).
    pub sense_slots: f64,
    /// The carrier-sense part of p_miss, U·slots·p_sense.
    pub p_miss_sense: f64,
    /// p_f, a claim of the main round lost at one receiver (noise at a_min).
    pub p_frame: f64,
    /// P(some DER misses some claim of the main round), 1 − (1 − p_f)^(U²).
    pub p_main: f64,
    /// P(some online DER missing from some roster within one repair round), per channel.
    pub p_miss: f64,
    /// The capacity field of a claim, against the paper protocol's.
    pub capacity: CapacityField,
    /// What a tag on every claim costs (`--tag-bits`, or the scenario's `frame_tag`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tag: Option<TagCost>,
}

/// The channel with a b-symbol authentication tag on every claim (`ResilientLayout::with_tag`,
/// `[security] frame_tag`), against the untagged one. Durations in seconds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TagCost {
    /// b.
    pub bits: usize,
    /// b·T^pt, added to every claim.
    pub t_frame: f64,
    /// T^dt' with the tag.
    pub t_dt: f64,
    /// T^c with the tag.
    pub t_main: f64,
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    pub fn dimension(
        pt: &PowerTalk,
        control: &Control,
        ders: usize,
        tag: Option<usize>,
    ) -> Result<Resilient, DimensionError> {
        let settings = powertalk::settings(pt, control, ders);
        let layout = powertalk::layout(pt, &settings)?;
        let mut r = Resilient::new(&layout, pt, control);
        r.tag = tag.map(|bits| TagCost::new(&layout, bits, pt, control));
        Ok(r)
    }

    fn new(l: &ResilientLayout, pt: &PowerTalk, control: &Control) -> Resilient {
        let u = l.ders;
        let tpc = control.primary_period;
        let recovery = (1..=l.rounds)
            .map(|r| {
                let start = l.t_main + (r - 1) as f64 * (l.t_request + l.t_round) + l.t_request;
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
        let needed = powertalk::channel_time(l, u, tpc);
        let around = powertalk::ChannelOverhead::of(l, tpc);
        let miss = l.miss();
        let extra_symbols = WIDE_CAPACITY_BITS - CAPACITY_BITS;
        Resilient {
            ders: u,
            amplitude: pt.amplitude,
            noise: pt.noise,
            sample_period: tpc,
            sources: l.sources,
            weakest: l.weakest,
            threshold: l.threshold,
            sense_z: SENSE_Z,
            sense_samples: l.sense_samples,
            slot: l.slot,
            settle: l.settle,
            quiet: l.quiet,
            symbol_samples: l.symbol_samples,
            slot_claim_symbols: SLOT_CLAIM_BITS,
            claim_slot: l.claim_slot,
            t_main: l.t_main,
            claim_symbols: CLAIM_BITS,
            t_dt: l.t_dt,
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
            p_frame: miss.p_frame,
            p_main: miss.p_main,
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
        let needed = powertalk::channel_time(&t, u, tpc);
        let budget = control.tertiary_period - pt.discovery;
        TagCost {
            bits,
            t_frame: bits as f64 * l.symbol,
            t_dt: t.t_dt,
            t_main: t.t_main,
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
