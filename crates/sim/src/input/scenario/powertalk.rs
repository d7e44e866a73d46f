//! The power-talk channel a scenario commissions: the agents' shared DVSSS configuration, the
//! limits of the power-talk frames, and the channel's dimensioning and timing, which
//! validation checks against the tertiary period and the attacks on the bus can work out.

use super::{Control, Mode, PowerTalk, Protocol as ScenarioProtocol, Scenario, Security};
use sdmg_agent::dvsss::claims::ClaimChecks;
use sdmg_agent::dvsss::{DvsssConfig, Protocol, ResilientSettings};
use sdmg_agent::powertalk::capacity::WIDE_MAX_WATTS;
use sdmg_agent::powertalk::dimensioning::{
    DimensionError, LayoutPtch, PtchParams, dimension_layout,
};
use sdmg_agent::powertalk::phy::PhyParams;
use sdmg_agent::powertalk::resilient::frames::ClaimTag;
use sdmg_agent::powertalk::resilient::ids::IdSet;
use sdmg_agent::powertalk::resilient::layout::{ResilientLayout, dimension_resilient};
use sdmg_agent::selection::{Demand, Fixed};
use sdmg_agent::time::Span;

/// Largest DER id a frame carries.
pub const MAX_ID: u32 = 255;
/// Largest capacity a contention frame of the paper protocol carries [W].
pub const MAX_CAPACITY: f64 = 10_230.0;
/// K, claims that fit in one recovery round of the resilient protocol.
pub const RECOVERY_FRAMES: usize = 2;
/// A neighbour counts if heard within this time before the end of discovery [s].
pub const NEIGHBOUR_TIMEOUT: f64 = 1.0;
/// Baseline averaging window at the start of the PTCh, in symbol periods.
pub const BASELINE_SYMBOLS: f64 = 2.0;
/// Settling time after the suspension of the secondary control [s]: long enough for the
/// droop transient of a load step at that instant (~0.1 s in the case study) to die out.
pub const SETTLE: f64 = 0.1;

/// The resilient protocol's commissioning data for `ders` (U) commissioned DERs.
pub fn settings(pt: &PowerTalk, control: &Control, ders: usize) -> ResilientSettings {
    ResilientSettings {
        ders,
        max_sources: pt.max_sources as usize,
        sample_period: control.primary_period,
        noise: pt.noise,
        rounds: pt.recovery_rounds as usize,
        recovery_window: u64::from(pt.recovery_window),
        recovery_frames: RECOVERY_FRAMES,
        tertiary_period: control.tertiary_period,
        commissioned: IdSet::first(ders),
        tag: ClaimTag::NONE,
    }
}

/// `r` with the claims' tag of `[security] frame_tag` (keys from its secret).
pub fn tagged(r: ResilientSettings, security: &Security) -> ResilientSettings {
    ResilientSettings {
        // Validated: at most MAX_TAG_BITS.
        tag: ClaimTag::new(security.frame_tag, security.secret.as_bytes())
            .unwrap_or(ClaimTag::NONE),
        ..r
    }
}

/// The resilient channel's dimensioning, for claims with `r`'s tag.
pub fn layout(pt: &PowerTalk, r: &ResilientSettings) -> Result<ResilientLayout, DimensionError> {
    dimension_resilient(&r.params(phy(pt), pt.slot)).map(|l| l.with_tag(r.tag.bits()))
}

/// The signalling parameters of `[powertalk]`.
fn phy(pt: &PowerTalk) -> PhyParams {
    PhyParams {
        symbol: pt.symbol,
        amplitude: pt.amplitude,
        guard: pt.guard,
    }
}

/// What a resilient channel needs around its phases, from the end of discovery to the
/// decision [s].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelOverhead {
    /// Settling after the suspension of the secondary control (at least τ).
    pub settle: f64,
    /// The baseline v_0's window.
    pub baseline: f64,
    /// Two samples of margin before the next period.
    pub margin: f64,
}

impl ChannelOverhead {
    pub fn of(layout: &ResilientLayout, sample_period: f64) -> ChannelOverhead {
        ChannelOverhead {
            settle: SETTLE.max(layout.guard),
            baseline: BASELINE_SYMBOLS * layout.symbol,
            margin: 2.0 * sample_period,
        }
    }

    /// The whole channel around `phases` [s] of rounds, announcements and repair.
    pub fn around(&self, phases: f64) -> f64 {
        self.settle + self.baseline + phases + self.margin
    }
}

/// From the end of discovery to the decision at worst, with `slots` (U) announcement slots:
/// settling, baseline, rounds, announcements, repair, and the margin before the next
/// period [s].
pub fn channel_time(layout: &ResilientLayout, slots: usize, sample_period: f64) -> f64 {
    ChannelOverhead::of(layout, sample_period).around(layout.t_channel(slots))
}

/// The paper protocol's channel for `ders` (U) DERs with this crate's frames.
pub fn paper_layout(pt: &PowerTalk, ders: usize) -> Result<LayoutPtch, DimensionError> {
    dimension_layout(&PtchParams {
        ders,
        edges: 0,
        target_pc: pt.target_pc,
        slot: pt.slot,
        bits: 1,
        symbol: pt.symbol,
        guard: pt.guard,
    })
}

/// From the end of discovery to the paper protocol's decision: settling, baseline, both
/// phases and the trailing guard [s].
pub fn paper_channel_time(pt: &PowerTalk, layout: &LayoutPtch) -> f64 {
    SETTLE.max(pt.guard) + BASELINE_SYMBOLS * pt.symbol + layout.t_ptch + pt.guard
}

/// When the resilient channel runs in each period, as an attacker on the bus can work out from
/// the public protocol and the scenario: `None` under the static policy, the paper protocol,
/// or a channel that cannot be dimensioned (the run refuses it anyway).
pub fn channel_timing(s: &Scenario) -> Option<crate::attack::ChannelTiming> {
    use super::Policy;
    if s.selection.policy != Policy::Dynamic || s.powertalk.protocol != ScenarioProtocol::Resilient
    {
        return None;
    }
    let pt = &s.powertalk;
    let r = tagged(settings(pt, &s.control, s.ders.len()), &s.security);
    let layout = layout(pt, &r).ok()?;
    let overhead = ChannelOverhead::of(&layout, s.control.primary_period);
    Some(crate::attack::ChannelTiming {
        // As the agents' timeline adds them: each part on the nanosecond grid.
        start: Span::from_secs(pt.discovery)
            + Span::from_secs(overhead.settle)
            + Span::from_secs(overhead.baseline),
        length: Span::from_secs(layout.t_channel(s.ders.len())),
        claim_slot: layout.timing().claim_slot,
        tag_bits: r.tag.bits(),
    })
}

/// The configuration every agent shares (commissioning data).
pub fn config(s: &Scenario) -> DvsssConfig {
    let pt = &s.powertalk;
    DvsssConfig {
        protocol: match pt.protocol {
            ScenarioProtocol::Paper => Protocol::Paper,
            ScenarioProtocol::Resilient => Protocol::Resilient(ResilientSettings {
                commissioned: s
                    .ders
                    .iter()
                    .filter_map(|d| u8::try_from(d.id).ok())
                    .collect(),
                ..tagged(settings(pt, &s.control, s.ders.len()), &s.security)
            }),
        },
        discovery: pt.discovery,
        hello_period: s.control.secondary_period,
        neighbour_timeout: NEIGHBOUR_TIMEOUT.min(pt.discovery),
        phy: phy(pt),
        slot: pt.slot,
        target_pc: pt.target_pc,
        settle: SETTLE,
        baseline: BASELINE_SYMBOLS * pt.symbol,
        demand: Demand {
            mean: s.demand.mean,
            std: s.demand.std,
        },
        p_abs: s.selection.p_abs,
        robust: s.selection.robust,
        fixed: s
            .ders
            .iter()
            .filter_map(|d| match d.mode {
                Mode::Auto => None,
                Mode::Vsc => Some((d.id, Fixed::Vsc)),
                Mode::Csc => Some((d.id, Fixed::Csc)),
            })
            .collect(),
        claims: ClaimChecks {
            ratings: if s.security.claims {
                s.ders.iter().map(|d| (d.id, d.rating)).collect()
            } else {
                Vec::new()
            },
            mutual_links: s.security.claims,
            exclude_flagged: s.security.exclude_flagged,
        },
    }
}

/// Why a scenario cannot run the dynamic policy: what the power-talk frames cannot carry.
pub fn check(s: &Scenario) -> Result<(), String> {
    if let Some(d) = s.ders.iter().find(|d| d.id > MAX_ID) {
        return Err(format!(
            "DER id {} does not fit a power-talk frame (ids 1 to {MAX_ID} with the dynamic policy)",
            d.id
        ));
    }
    let largest = match s.generation {
        Some(g) => g.max,
        None => s.ders.iter().map(|d| d.capacity).fold(0.0, f64::max),
    };
    let (limit, how) = match s.powertalk.protocol {
        ScenarioProtocol::Paper => (MAX_CAPACITY, "in steps of 10 W with protocol = \"paper\""),
        ScenarioProtocol::Resilient => {
            (WIDE_MAX_WATTS, "within ±0.17 % with the resilient protocol")
        }
    };
    if largest > limit {
        let shown = if largest < 1e6 {
            format!("{largest}")
        } else {
            format!("{largest:e}")
        };
        return Err(format!(
            "a capacity of {shown} W does not fit a power-talk frame (at most {limit} W {how})"
        ));
    }
    Ok(())
}
