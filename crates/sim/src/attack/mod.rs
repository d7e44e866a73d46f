//! Attacks on the microgrid's cyber layer, an open set: one file per kind, each a scenario
//! event (`[[event]] kind = "…"`) documented in docs/scenario.md and docs/security.md.
//!
//! A kind is a validated description ([`Spec`], parsed by its own module from the event's
//! keys) and a runtime ([`Attack`]) built from it when the run starts. The wireless channel
//! and the DER roles consult the runtimes only through the [`Attack`] trait: whether a DER is
//! jammed, what the attacker overhears and what it injects, what a compromised DER sends on
//! the wireless network and what it claims on power talk; the bus, through the same trait,
//! asks what power an attacker's device draws from it. A new attack is
//! one new file plus, here, a variant of [`Spec`], its `kind` in [`KINDS`] and its arm in
//! [`Spec::parse`], [`Spec::kind`] and [`Spec::build`]; the scenario parser, the validator,
//! the simulation loop and the channel do not change.

pub mod bias;
pub mod forge;
pub mod insider;
pub mod interference;
pub mod jammer;
pub mod replay;
pub mod set;

pub use jammer::Jammer;

use crate::keys::{Keys, ScenarioError};
use sdmg_agent::dvsss::claims::Lie;
use sdmg_agent::time::{Instant, Span};
use std::fmt::Debug;

/// A validated attack of a scenario event.
#[derive(Clone, Debug, PartialEq)]
pub enum Spec {
    /// Denial of service: a disk where no DER sends or receives ([`jammer`]).
    Jam(jammer::Jam),
    /// False data injection: forged gossip in another DER's name ([`forge`]).
    Forge(forge::Forge),
    /// Recorded packets sent again later ([`replay`]).
    Replay(replay::Replay),
    /// A compromised DER biasing its own gossip ([`insider`]).
    Insider(insider::Insider),
    /// A device on a bus modulating its power against power talk ([`interference`]).
    Interference(interference::Interference),
}

/// The `kind` values of the attacks, in the order of [`Spec`].
pub const KINDS: [&str; 5] = ["jam", "forge", "replay", "insider", "interference"];

impl Spec {
    /// Parses the attack `kind` of an event at `at` [s] from its keys; `None` when `kind` is
    /// no attack.
    pub(crate) fn parse(kind: &str, at: f64, f: &dyn Keys) -> Option<Result<Spec, ScenarioError>> {
        Some(match kind {
            "jam" => jammer::Jam::parse(at, f).map(Spec::Jam),
            "forge" => forge::Forge::parse(at, f).map(Spec::Forge),
            "replay" => replay::Replay::parse(at, f).map(Spec::Replay),
            "insider" => insider::Insider::parse(at, f).map(Spec::Insider),
            "interference" => interference::Interference::parse(at, f).map(Spec::Interference),
            _ => return None,
        })
    }

    /// The event's `kind`.
    pub fn kind(&self) -> &'static str {
        match self {
            Spec::Jam(_) => "jam",
            Spec::Forge(_) => "forge",
            Spec::Replay(_) => "replay",
            Spec::Insider(_) => "insider",
            Spec::Interference(_) => "interference",
        }
    }

    /// The runtime of the attack that starts at `at`.
    pub fn build(&self, at: Instant, env: &Env<'_>) -> Box<dyn Attack> {
        match self {
            Spec::Jam(j) => Box::new(j.build(at, env)),
            Spec::Forge(f) => Box::new(f.build(at, env)),
            Spec::Replay(r) => Box::new(r.build(at, env)),
            Spec::Insider(i) => Box::new(i.build(at, env)),
            Spec::Interference(i) => Box::new(i.build(at, env)),
        }
    }
}

/// What an attack may know of the grid when it is built.
#[derive(Clone, Copy, Debug)]
pub struct Env<'a> {
    /// DER positions [m], by index.
    pub positions: &'a [[f64; 2]],
    /// DER ids, by index.
    pub ids: &'a [u32],
    /// T^sc, the secondary period (the rate of gossip).
    pub secondary_period: Span,
    /// T^tc and T^d: when neighbour discovery runs.
    pub tertiary_period: Span,
    pub discovery: Span,
    /// ρ, the wireless range [m].
    pub range: f64,
    /// Whether the data plane is authenticated (the attacker knows the format, not the keys).
    pub authenticated: bool,
    /// T^pt, the power-talk symbol period.
    pub symbol: Span,
    /// The power-talk channel's timing, the same in every period (the protocol is public);
    /// `None` when no resilient channel runs (static policy, paper protocol).
    pub ptch: Option<ChannelTiming>,
    /// The scenario's seed, and the event's position among the scenario's events (an
    /// attack's own random stream).
    pub seed: u64,
    pub index: usize,
}

/// When the resilient power-talk channel runs within each tertiary period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelTiming {
    /// From the period's start to the main round's first slot t_c0: T^d, the settling and
    /// the baseline.
    pub start: Span,
    /// The channel's phases at worst, from t_c0 (T^PTCh's worst case).
    pub length: Span,
    /// b, symbols of the tag the DERs' claims carry (`[security] frame_tag`; 0: none).
    pub tag_bits: usize,
}

/// A datagram put on the air by an attacker for one receiver.
#[derive(Clone, Debug, PartialEq)]
pub struct Injection {
    /// Receiving DER, by index.
    pub to: usize,
    /// The bytes as received (a sealed datagram when the data plane is authenticated, else
    /// `Packet::encode`'s).
    pub wire: Vec<u8>,
}

/// A running attack, as the wireless channel and the bus see it. Times are the run's
/// [`Instant`]s, on the primary period's grid.
pub trait Attack: Debug + Send {
    /// Whether a DER at `position` [m] can neither send nor receive at `now`.
    fn jams(&self, _now: Instant, _position: [f64; 2]) -> bool {
        false
    }

    /// The next instant after `now` at which [`Attack::jams`] may change; `None`: never.
    fn next_change(&self, _now: Instant) -> Option<Instant> {
        None
    }

    /// Whether the attack listens to the air (the channel then hands it every datagram).
    fn listens(&self) -> bool {
        false
    }

    /// A datagram DER `from` (index) sent at `now`, as on the air.
    fn overhear(&mut self, _now: Instant, _from: usize, _wire: &[u8]) {}

    /// The datagrams the attacker sends at `now`, pushed to `out`. Called once a primary step.
    fn inject(&mut self, _now: Instant, _out: &mut Vec<Injection>) {}

    /// Whether the attack changes DERs' own packets before they are sent (an insider).
    fn tampers(&self) -> bool {
        false
    }

    /// A packet DER `from` (index) is about to send at `now`, before it is sealed.
    fn outgoing(&mut self, _now: Instant, _from: usize, _packet: &mut sdmg_agent::Packet) {}

    /// The bus (index) on which the attack has a device; `None`: none. The world gives each
    /// such attack a terminal on its bus.
    fn bus(&self) -> Option<usize> {
        None
    }

    /// The power the device draws from its bus over the primary step from `now` [W]
    /// (negative: it injects), as a current `P/v_ref`. Called once a step for an attack with
    /// a [`Attack::bus`].
    fn bus_power(&mut self, _now: Instant) -> f64 {
        0.0
    }

    /// What DER `der` (index), if compromised, claims on power talk in the channel of the
    /// tertiary period starting at `period_start`, its true capacity being `capacity` [W];
    /// `None`: the truth. Asked for every DER at every period's start (dynamic policy).
    fn power_talk(&self, _period_start: Instant, _der: usize, _capacity: f64) -> Option<Lie> {
        None
    }
}

/// Whether an attack that runs from `start` until `until` (`None`: for ever) runs at `now`.
#[inline]
pub(crate) fn running(now: Instant, start: Instant, until: Option<Instant>) -> bool {
    now >= start && until.is_none_or(|u| now < u)
}

/// `until` [s] of an event as an instant (`None`: never).
pub(crate) fn instant(until: Option<f64>) -> Option<Instant> {
    until.map(Instant::from_secs)
}

/// The DERs in range of a radio at `position` with range `range` [m], by index.
pub(crate) fn in_range(env: &Env<'_>, position: [f64; 2], range: f64) -> Vec<usize> {
    env.positions
        .iter()
        .enumerate()
        .filter(|(_, p)| crate::wireless::in_disk(position, range, **p))
        .map(|(u, _)| u)
        .collect()
}
