//! Attacks on the microgrid's cyber layer, an open set: one file per kind, each a scenario
//! event (`[[event]] kind = "…"`) documented in docs/scenario.md and docs/security.md.
//!
//! A kind is a validated description (an [`AttackKind`], a variant of [`Spec`]) parsed from
//! the event's keys, and a runtime ([`Attack`]) built from it when the run starts. Its file
//! declares its keys once ([`crate::keys::keys!`]: names, rules, units, docs), from which
//! come its readers, its part of the canonical TOML (`scenario/write.rs`) and its JSON Schema
//! (`scenario/schema.rs`); its parser reads them in order and checks what relates them. The
//! wireless channel and the DER roles consult the runtimes only through the [`Attack`] trait:
//! whether a DER is jammed, what the attacker overhears, which receptions of it the attacker
//! suppresses and what it injects, what a compromised DER sends on the wireless network and
//! what it claims on power talk; the bus, through the same trait, asks what power an
//! attacker's device draws from it.
//!
//! A new attack is one new file (its declaration, an [`AttackKind`] and its runtime) plus one
//! line in the registry below ([`attacks!`]), which declares its module and gives [`Spec`]'s
//! variant, [`KINDS`], [`Spec::parse`], [`Spec::kind`], [`Spec::build`], the writer's and the
//! schema's dispatch; the scenario parser, the validator, the simulation loop and the channel
//! do not change.

pub mod bias;

pub mod set;

pub use jammer::Jammer;

use crate::keys::{Key, KeySet, KeyWriter, Keys, Read, ScenarioError};
use schemars::{Schema, SchemaGenerator};
use sdmg_agent::dvsss::claims::Lie;
use sdmg_agent::time::{Instant, Span};
use std::fmt::Debug;

/// A kind's validated event and the keys it declares.
pub(crate) trait Keyed {
    /// Its keys, `kind` and examples, declared once.
    type Keys: KeySet;

    /// Its keys as the canonical TOML writes them (`parse` of them gives `self` back).
    fn keys(&self) -> Self::Keys;
}

/// A kind whose declared keys are its validated event as they are.
impl<K: KeySet + Clone> Keyed for K {
    type Keys = K;

    fn keys(&self) -> K {
        self.clone()
    }
}

/// One kind of attack: its validated event (the implementor), the keys it declares
/// ([`Keyed`]), its parser and its runtime. Registered in [`attacks!`].
pub(crate) trait AttackKind: Keyed + Clone + Debug + PartialEq + Sized {
    /// What runs.
    type Runtime: Attack + 'static;

    /// The event from its keys, read in declaration order through `k`.
    fn parse(k: &Read<'_, Self::Keys>) -> Result<Self, ScenarioError>;
    /// The runtime of the attack that starts at `at`.
    fn build(&self, at: Instant, env: &Env<'_>) -> Self::Runtime;
}

/// A registered kind, as the schema and the tests see it.
pub struct Registered {
    /// Its `kind`.
    pub kind: &'static str,
    /// Its keys, as declared.
    pub keys: &'static [Key],
    /// Example events of the kind as TOML keys without `at` and `kind`
    /// ([`KeySet::EXAMPLES`]).
    pub examples: &'static [&'static str],
    /// The schema of an event of the kind, without its `kind` tag.
    pub schema: fn(&mut SchemaGenerator) -> Schema,
}

impl Registered {
    fn of<A: AttackKind>() -> Registered {
        Registered {
            kind: A::Keys::KIND,
            keys: A::Keys::KEYS,
            examples: A::Keys::EXAMPLES,
            schema: A::Keys::schema,
        }
    }
}

/// The registry: one line per kind, `module::Type`, with the doc of its [`Spec`] variant.
/// Declares the modules and generates [`Spec`], [`KINDS`], [`registry`] and the dispatch.
macro_rules! attacks {
    ($($(#[doc = $doc:tt])* $module:ident :: $kind:ident,)*) => {
        $(pub mod $module;)*

        /// A validated attack of a scenario event.
        #[derive(Clone, Debug, PartialEq)]
        pub enum Spec {
            $($(#[doc = $doc])* $kind($module::$kind),)*
        }

        /// The `kind` values of the attacks, in the order of [`Spec`].
        pub const KINDS: &[&str] = &[$(kind_of::<$module::$kind>(),)*];

        /// Every registered kind, in the order of [`Spec`].
        pub fn registry() -> Vec<Registered> {
            vec![$(Registered::of::<$module::$kind>(),)*]
        }

        impl Spec {
            /// Parses the attack `kind` of an event at `at` [s] from its keys; `None` when
            /// `kind` is no attack.
            pub(crate) fn parse(
                kind: &str,
                at: f64,
                f: &dyn Keys,
            ) -> Option<Result<Spec, ScenarioError>> {
                $(if kind == kind_of::<$module::$kind>() {
                    let k = Read::new(f, at);
                    return Some(<$module::$kind as AttackKind>::parse(&k).map(Spec::$kind));
                })*
                None
            }

            /// The event's `kind`.
            pub fn kind(&self) -> &'static str {
                match self {
                    $(Spec::$kind(_) => kind_of::<$module::$kind>(),)*
                }
            }

            /// The runtime of the attack that starts at `at`.
            pub fn build(&self, at: Instant, env: &Env<'_>) -> Box<dyn Attack> {
                match self {
                    $(Spec::$kind(a) => Box::new(<$module::$kind as AttackKind>::build(a, at, env)),)*
                }
            }

            /// Writes the event's keys but `at` and `kind`, in declaration order.
            pub(crate) fn write_keys(&self, w: &mut dyn KeyWriter) {
                match self {
                    $(Spec::$kind(a) => Keyed::keys(a).write(w),)*
                }
            }
        }
    };
}

attacks! {
    /// Denial of service: a disk where no DER sends or receives ([`jammer`]).
    jammer::Jam,
    /// False data injection: forged gossip in another DER's name ([`forge`]).
    forge::Forge,
    /// Recorded packets sent again later ([`replay`]).
    replay::Replay,
    /// A compromised DER biasing its own gossip ([`insider`]).
    insider::Insider,
    /// A device on a bus modulating its power against power talk ([`interference`]).
    interference::Interference,
    /// Captured datagrams delivered late ([`delay`]).
    delay::Delay,
}

/// The `kind` of attack `A`.
const fn kind_of<A: AttackKind>() -> &'static str {
    A::Keys::KIND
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
    /// T^cl, one claim slot of the main round (the k-th commissioned DER's starts k·T^cl
    /// after t_c0).
    pub claim_slot: Span,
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

    /// Whether DER `to` (index) is kept from receiving the datagram of DER `from` that
    /// [`Attack::overhear`] was handed last: a selective jam of what the attacker captured, to
    /// send it itself. Asked for each reception of that datagram (after its loss draw) of an
    /// attack that [`Attack::listens`].
    fn suppresses(&self, _from: usize, _to: usize) -> bool {
        false
    }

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

/// A radio's position and range [m]: as the event gives them, or by default at the DERs'
/// centroid and reaching every DER (a mast over the grid).
pub(crate) fn radio(
    env: &Env<'_>,
    position: Option<[f64; 2]>,
    range: Option<f64>,
) -> ([f64; 2], f64) {
    let position = position.unwrap_or_else(|| {
        let n = env.positions.len().max(1) as f64;
        let (x, y) = env
            .positions
            .iter()
            .fold((0.0, 0.0), |(x, y), p| (x + p[0], y + p[1]));
        [x / n, y / n]
    });
    let range = range.unwrap_or_else(|| {
        env.positions
            .iter()
            .map(|p| ((p[0] - position[0]).powi(2) + (p[1] - position[1]).powi(2)).sqrt())
            .fold(0.0, f64::max)
    });
    (position, range)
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
