//! Decentralized voltage-source-set selection (DVSSS): one DER's tertiary timeline.
//!
//! Every tertiary period `k` (start `t_k`), each DER:
//! ```text
//! t_k            t_k+T^d                                                      PTCh end
//!  | discovery    | settle | baseline | contention (CSMA, T^c) | token phase (T^cf) | τ |
//!  | hellos over  | secondary control suspended, corrections held ───────────────────|
//!  | the wireless | bits over the DC bus (power talk) ──────────────────────────────|
//!                                                                    selection, mode
//! ```
//! 1. discovery: hello beacons every `hello_period` for `T^d`; a neighbour is a DER heard
//!    within `neighbour_timeout` before the end of discovery (a jammed DER drops out);
//! 2. power-talk channel: after a settling time (at least `τ`), the baseline `v_0` is averaged, then the
//!    contention phase carries (id, `P_{u,M}`) and the token phase the neighbour lists with a
//!    digest of the sender's roster;
//! 3. each DER runs the selection on its own view and sets its mode.
//!
//! Safe rule when views can differ: a DER whose view is complete (every token message of its
//! roster received, each carrying the digest of the same roster) applies the selection; a DER
//! whose view is incomplete becomes (or stays) a VSC. Complete views are identical (same
//! roster, same rows), so they select the same non-empty set; hence some DER is a VSC either
//! way. See docs/model.md.

pub mod claims;

use crate::powertalk::capacity::{WIDE_MAX_WATTS, WideCapacity};
use crate::powertalk::dimensioning::{DimensionError, PtchParams, dimension_layout};
use crate::powertalk::frame::{Capacity, ContentionFrame, FrameError};
use crate::powertalk::phy::{Detector, PhyParams, PhyTiming, WindowMean};
use crate::powertalk::resilient::channel::ResilientChannel;
use crate::powertalk::resilient::frames::{Claim, ClaimTag};
use crate::powertalk::resilient::ids::IdSet;
use crate::powertalk::resilient::layout::{ResilientLayout, ResilientParams, dimension_resilient};
use crate::powertalk::station::{ContentionStation, Dropped, Heard, TokenStation};
use crate::powertalk::view::Fnv1a;
use crate::selection::{Demand, Fixed, Problem, phi, select, select_robust};
use crate::time::{Instant, Span, period};
use claims::{ClaimChecks, Lie};

/// Largest capacity a contention frame of the paper protocol carries [W].
const PAPER_MAX_WATTS: f64 = 10_230.0;

/// Carrier-sense threshold θ as a fraction of the expected amplitude a^pt/V.
pub const SENSE_THRESHOLD: f64 = 0.7;

/// Band of the symbol-level collision rule, wider than the PHY's default 0.5: converters on
/// their current limit make the symbols of one frame unequal by up to a factor of two. Below
/// 1 it still flags every 2-way collision of distinct frames (a disagreeing symbol is 0 while
/// the preamble is 2·a_eff); 3-way collisions are left to the CRC (docs/model.md).
pub const COLLISION_BAND: f64 = 0.9;

/// Parameters shared by all DERs (commissioning).
#[derive(Clone, Debug, PartialEq)]
pub struct DvsssConfig {
    /// T^d, neighbour discovery at the start of every tertiary period [s].
    pub discovery: f64,
    /// Interval between hello beacons during discovery [s].
    pub hello_period: f64,
    /// A neighbour counts if heard within this time before the end of discovery [s].
    pub neighbour_timeout: f64,
    /// Power-talk symbol period, amplitude and guard.
    pub phy: PhyParams,
    /// σ_s, CSMA virtual slot [s].
    pub slot: f64,
    /// p*_c, target probability of a collision-free contention phase.
    pub target_pc: f64,
    /// Settling time after the secondary control is suspended, before the baseline [s]; at
    /// least τ. It also lets the transient of an event at the PTCh start die out.
    pub settle: f64,
    /// Averaging window of the baseline voltage v_0 [s].
    pub baseline: f64,
    /// Demand statistics for J^cq.
    pub demand: Demand,
    /// p_abs.
    pub p_abs: f64,
    /// DERs with a fixed mode, by id.
    pub fixed: Vec<(u32, Fixed)>,
    /// Which power-talk protocol the channel runs.
    pub protocol: Protocol,
    /// Prefer voltage-source sets that stay connected when any one member leaves
    /// ([`select_robust`]); `false` runs Alg. 1 as the paper states it.
    pub robust: bool,
    /// Power-talk plausibility: the commissioned ratings and the link rules
    /// ([`claims`]; default: no check).
    pub claims: ClaimChecks,
}

/// The power-talk protocol of the channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Protocol {
    /// The paper's: one CSMA contention phase (collided DERs are left out), the token phase
    /// in roster order, and a DER whose view is incomplete holds the voltage. `B` and `T^c`
    /// follow the previous period's roster, the carrier-sense threshold the previous `V`.
    Paper,
    /// Recovery rounds for the DERs whose claim did not get through, announcements by
    /// interval whose CRC binds every claim, thresholds for any voltage-source set, and a
    /// channel dimensioned once for the commissioned DERs (docs/powertalk.md).
    Resilient(ResilientSettings),
}

/// The commissioning data of the resilient protocol.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResilientSettings {
    /// U, the commissioned DERs (online or not): the main round has a slot for each.
    pub ders: usize,
    /// The most voltage sources the sensing is dimensioned for (θ follows `min(U,
    /// max_sources)`).
    pub max_sources: usize,
    /// T^pc, the sampling period of the bus voltage [s].
    pub sample_period: f64,
    /// σ, rms noise of one bus-voltage sample [V].
    pub noise: f64,
    /// R, recovery rounds.
    pub rounds: usize,
    /// B_r, back-off window of a recovery round.
    pub recovery_window: u64,
    /// K, claims that fit in one recovery round.
    pub recovery_frames: usize,
    /// T^tc, the tertiary period [s]: the channel must be over before the next one.
    pub tertiary_period: f64,
    /// The commissioned DERs' ids (U of them): announcement slot `k` belongs to the `k`-th.
    pub commissioned: IdSet,
    /// The authentication tag on every claim ([`ClaimTag::NONE`]: plain claims).
    pub tag: ClaimTag,
}

impl ResilientSettings {
    /// The dimensioning inputs with the channel's PHY and smallest slot σ_s [s].
    pub fn params(&self, phy: PhyParams, slot: f64) -> ResilientParams {
        ResilientParams {
            ders: self.ders,
            max_sources: self.max_sources,
            slot,
            phy,
            sample_period: self.sample_period,
            noise: self.noise,
            rounds: self.rounds,
            recovery_window: self.recovery_window,
            recovery_frames: self.recovery_frames,
        }
    }
}

impl DvsssConfig {
    /// The resilient channel's dimensioning for this configuration, if it runs it.
    pub fn resilient_layout(&self) -> Option<Result<ResilientLayout, DimensionError>> {
        let Protocol::Resilient(r) = self.protocol else {
            return None;
        };
        Some(dimension_resilient(&r.params(self.phy, self.slot)).map(|l| l.with_tag(r.tag.bits())))
    }

    /// The paper protocol's power-talk parameters for U = `ders` (one bit a link, no edge
    /// dimensioned in advance).
    pub fn paper_params(&self, ders: usize) -> PtchParams {
        PtchParams {
            ders,
            edges: 0,
            target_pc: self.target_pc,
            slot: self.slot,
            bits: 1,
            symbol: self.phy.symbol,
            guard: self.phy.guard,
        }
    }
}

/// What one DER decided at the end of a PTCh, and what it saw.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Tertiary period k.
    pub period: u64,
    /// Start of the PTCh (secondary suspended).
    pub ptch_start: Instant,
    /// End of the PTCh (selection applied).
    pub ptch_end: Instant,
    /// Baseline v_0 [V].
    pub baseline: f64,
    /// When this DER's own contention frame started, if it sent one.
    pub sent_at: Option<Instant>,
    /// Neighbours found by discovery (ids, ascending).
    pub neighbours: Vec<u32>,
    /// The decoded view: (id, P_{u,M} [W]) of the roster, ascending id.
    pub roster: Vec<(u32, f64)>,
    /// The decoded wireless edges, (a, b) with a < b.
    pub edges: Vec<(u32, u32)>,
    /// Every token message of the roster was received.
    pub complete: bool,
    /// Why the view is not complete (resilient protocol), for diagnostics.
    pub doubt: Option<String>,
    /// The DERs that reported themselves cut off from the wireless network at the channel's
    /// end (resilient protocol); their links are not in `edges`.
    pub cut_off: Vec<u32>,
    /// The DERs taken out of the candidates, as disowned by [`claims::EXCLUDE_AFTER`] or
    /// more of their claimed neighbours (`[security] exclude_flagged`); ascending.
    pub excluded: Vec<u32>,
    /// Digest of the view.
    pub digest: u32,
    /// The selection on this view (sorted ids), if it succeeded.
    pub selected: Option<Vec<u32>>,
    /// The mode taken, with α_u and V.
    pub vsc: bool,
    pub alpha: f64,
    pub vsc_count: usize,
}

/// The most a cut-off VSC leaves the rest of its set to supply or absorb, as a share of the
/// rest's capacity (see [`Dvsss::may_step_down`]): a fifth kept for load steps and symbols.
pub const STEP_DOWN_LOAD: f64 = 0.8;

/// The role a DER is in as the channel begins, kept in doubt (resilient protocol).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InForce {
    /// A current source.
    Csc,
    /// A voltage source with its share.
    Vsc {
        /// α_u, share of the VSC current.
        alpha: f64,
        /// V, number of VSCs.
        vsc_count: usize,
    },
}

/// Returned by [`Dvsss::handle_sample`] when the timeline moves on.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// Nothing to do.
    None,
    /// The PTCh starts: suspend the secondary control.
    Suspend,
    /// The PTCh is over: resume the secondary control and take this decision.
    Done,
}

#[derive(Clone, Debug)]
enum Phase {
    Idle,
    Discovery {
        until: Instant,
    },
    Baseline {
        ptch_start: Instant,
        mean: WindowMean,
        contention_start: Instant,
    },
    Contention {
        ptch_start: Instant,
        baseline: f64,
        det: Detector,
        station: Box<ContentionStation>,
    },
    Token {
        ptch_start: Instant,
        baseline: f64,
        sent_at: Option<Instant>,
        /// Frames of the contention phase dropped as collisions (two or more DERs each).
        collided: usize,
        station: Box<TokenStation>,
    },
    /// The resilient protocol's rounds and announcements.
    Resilient {
        ptch_start: Instant,
        baseline: f64,
        channel: Box<ResilientChannel>,
    },
}

/// A decoded view as [`Dvsss::conclude`] takes it.
struct View {
    /// (id, P_{u,M} [W]), ascending id.
    roster: Vec<(u32, f64)>,
    /// Wireless links (a, b), a < b.
    edges: Vec<(u32, u32)>,
    /// Links announced by one end only, (claimant, other end).
    one_sided: Vec<(u32, u32)>,
    complete: bool,
}

/// One DER's DVSSS state machine, internal to its [`crate::Agent`].
#[derive(Clone, Debug)]
pub(crate) struct Dvsss {
    config: DvsssConfig,
    id: u32,
    phase: Phase,
    period: u64,
    /// P_{u,M} of the running period [W].
    capacity: f64,
    /// Uniform draw in [0, 1) supplied by the caller for the back-off counter.
    draw: f64,
    /// When the next hello beacon is due (none outside discovery and the channel).
    next_hello: Option<Instant>,
    /// Last time each DER was heard (id, t).
    heard: Vec<(u32, Instant)>,
    neighbours: Vec<u32>,
    /// U of the previous period (B and T^c follow it, as in the paper).
    ders: usize,
    /// V in force, for the expected power-talk amplitude a^pt/V.
    vsc_count: usize,
    outcome: Option<Outcome>,
    /// The role in force when the channel began: the resilient protocol's role in doubt (see
    /// [`Dvsss::set_role_in_force`]); `None` if not told.
    in_force: Option<InForce>,
    /// The resilient protocol's settings and dimensioning, fixed for the run.
    resilient: Option<(ResilientSettings, ResilientLayout)>,
    /// The DERs this one flagged ([`Dvsss::distrust`]), ascending: with
    /// [`ClaimChecks::exclude_flagged`] it claims no link to them, for the rest of the run.
    distrusted: Vec<u32>,
    /// A compromised firmware's claims ([`Dvsss::compromise`]); `None` on an honest DER.
    lie: Option<Lie>,
    /// Start of the running tertiary period.
    period_start: Instant,
    /// The neighbour timeout and the hello period in nanoseconds.
    neighbour_timeout: u64,
    hello_period: std::time::Duration,
    /// The power-talk timing in nanoseconds, converted once from the configuration: T^pt and
    /// τ, the settling before the baseline (at least τ), the baseline's window, and from a
    /// period's start to the resilient channel's deadline (T^tc less two samples).
    phy: PhyTiming,
    settle: Span,
    baseline: Span,
    resilient_deadline: Span,
}

/// Why a DER's DVSSS cannot be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SetupError {
    #[error(transparent)]
    Frame(#[from] FrameError),
    #[error("the resilient power-talk channel: {0}")]
    Dimension(#[from] DimensionError),
}

impl Dvsss {
    /// `ders` and `vsc_count` are U and V before the first period (commissioning). The id
    /// must fit a frame (≤ 255); with the paper protocol capacities above 10 230 W are sent
    /// as 10 230 W, with the resilient one above 1 MW as 1 MW.
    pub fn new(
        config: DvsssConfig,
        id: u32,
        ders: usize,
        vsc_count: usize,
    ) -> Result<Dvsss, SetupError> {
        ContentionFrame::new(id, 0.0)?;
        let resilient = match (config.protocol, config.resilient_layout()) {
            (Protocol::Resilient(r), Some(layout)) => Some((r, layout?)),
            _ => None,
        };
        let resilient_deadline = resilient.map_or(Span::ZERO, |(r, _)| {
            Span::from_secs(r.tertiary_period) - Span::period(r.sample_period) * 2
        });
        Ok(Dvsss {
            resilient,
            phy: config.phy.timing(),
            settle: Span::from_secs(config.settle.max(config.phy.guard)),
            baseline: Span::from_secs(config.baseline),
            resilient_deadline,
            period_start: Instant::ZERO,
            neighbour_timeout: period(config.neighbour_timeout).as_nanos() as u64,
            hello_period: period(config.hello_period),
            config,
            id,
            phase: Phase::Idle,
            period: 0,
            capacity: 0.0,
            draw: 0.0,
            next_hello: None,
            heard: Vec::new(),
            neighbours: Vec::new(),
            ders: ders.max(1),
            vsc_count: vsc_count.max(1),
            outcome: None,
            in_force: None,
            distrusted: Vec::new(),
            lie: None,
        })
    }

    /// Starts tertiary period `period` at `now` with this DER's capacity [W] and a uniform
    /// draw in [0, 1) for its back-off counter.
    pub fn start_period(&mut self, now: Instant, period: u64, capacity: f64, draw: f64) {
        self.period = period;
        self.period_start = now;
        self.capacity = capacity;
        self.draw = draw;
        self.next_hello = Some(now);
        self.phase = Phase::Discovery {
            until: now + crate::time::period(self.config.discovery),
        };
    }

    /// This DER flagged DER `id` (its gossip implausible, `Output::Flagged`): with
    /// [`ClaimChecks::exclude_flagged`] its announcements claim no link to `id` from the next
    /// channel on, for the rest of the run (docs/security.md, "Exclusion of a flagged DER").
    pub fn distrust(&mut self, id: u32) {
        if let Err(k) = self.distrusted.binary_search(&id) {
            self.distrusted.insert(k, id);
        }
    }

    /// Installs (or, with `None`, removes) a compromised firmware's power-talk claims from
    /// the next channel on. Attack modelling only (the simulator's `insider` event): an
    /// honest controller never calls it.
    pub fn compromise(&mut self, lie: Option<Lie>) {
        self.lie = lie;
    }

    /// The capacity this DER claims [W]: its own, unless compromised.
    fn claimed_capacity(&self) -> f64 {
        self.lie
            .as_ref()
            .map_or(self.capacity, |l| l.capacity(self.capacity))
    }

    /// The neighbours this DER claims links to: those of discovery, less the DERs it flagged
    /// when [`ClaimChecks::exclude_flagged`] (and as a compromised firmware lies).
    fn claimed_neighbours(&self) -> Vec<u32> {
        claimed_neighbours(
            &self.neighbours,
            &self.distrusted,
            self.lie.as_ref(),
            self.config.claims.exclude_flagged,
            self.id,
        )
    }

    /// A capacity [W] as this protocol's frames carry it (clamped to their range).
    fn quantize(&self, watts: f64) -> f64 {
        if self.resilient.is_some() {
            WideCapacity::from_watts(watts.clamp(0.0, WIDE_MAX_WATTS)).map_or(0.0, |c| c.watts())
        } else {
            Capacity::from_watts(watts.clamp(0.0, PAPER_MAX_WATTS)).map_or(0.0, |c| c.watts())
        }
    }

    /// Tells the timeline the role in force as the channel begins. Under the resilient
    /// protocol a DER in doubt keeps it (docs/powertalk.md, "Decision"); under the paper
    /// protocol, or when never told, it holds the voltage with α_u and V from its own view.
    pub fn set_role_in_force(&mut self, role: Option<InForce>) {
        self.in_force = role;
    }

    /// Whether every transmitter of the channel, VSC or CSC, signals by a current step
    /// `±a^pt/r_u` (the resilient protocol, docs/powertalk.md, "Physical layer"); the paper
    /// protocol modulates a VSC's droop reference instead.
    pub fn signals_current(&self) -> bool {
        self.resilient.is_some()
    }

    /// Leaves the running period's timeline: a DER that was cut off from the bus (a trip) and
    /// comes back has missed part of the channel, so it takes no decision in this period and
    /// waits for the next one.
    pub fn abort(&mut self) {
        self.phase = Phase::Idle;
        self.next_hello = None;
    }

    /// The running tertiary period k.
    pub fn period(&self) -> u64 {
        self.period
    }

    /// Whether the present phase sends hello beacons: discovery, and under the resilient
    /// protocol the channel until its end, for its cut-off report.
    fn beaconing(&self) -> bool {
        match self.phase {
            Phase::Discovery { .. } => true,
            Phase::Baseline { .. } | Phase::Resilient { .. } => self.resilient.is_some(),
            _ => false,
        }
    }

    /// When the next hello beacon is due, if the present phase sends them.
    pub fn next_hello(&self) -> Option<Instant> {
        self.next_hello.filter(|_| self.beaconing())
    }

    /// The earlier of [`Dvsss::next_hello`] and [`Dvsss::discovery_end`], in one look at the
    /// phase.
    #[inline]
    pub fn deadline(&self) -> Option<Instant> {
        match self.phase {
            Phase::Discovery { until } => Some(self.next_hello.map_or(until, |h| h.min(until))),
            Phase::Baseline { .. } | Phase::Resilient { .. } if self.resilient.is_some() => {
                self.next_hello
            }
            _ => None,
        }
    }

    /// The end of discovery, while it runs.
    pub fn discovery_end(&self) -> Option<Instant> {
        match self.phase {
            Phase::Discovery { until } => Some(until),
            _ => None,
        }
    }

    /// Ends discovery at `now` if it is due (without a sample: discovery reads no voltage).
    pub fn handle_timeout(&mut self, now: Instant) -> Step {
        match self.phase {
            Phase::Discovery { until } if now >= until => self.end_discovery(now),
            _ => Step::None,
        }
    }

    /// Whether a hello beacon is due at `now`; call once per sample.
    pub fn poll_hello(&mut self, now: Instant) -> bool {
        let beacon = self.beaconing();
        match self.next_hello {
            Some(due) if beacon && now >= due => {
                self.next_hello = Some(due + self.hello_period);
                true
            }
            _ => false,
        }
    }

    /// A hello beacon from `from` received at `now`.
    pub fn handle_hello(&mut self, now: Instant, from: u32) {
        match self.heard.iter_mut().find(|(id, _)| *id == from) {
            Some(entry) => entry.1 = now,
            None => self.heard.push((from, now)),
        }
    }

    /// The power-talk deviation of this DER's reference at `now` [V] (0 outside its bursts).
    #[inline]
    pub fn deviation(&self, now: Instant) -> f64 {
        match &self.phase {
            Phase::Contention { station, .. } => station.deviation(now),
            Phase::Token { station, .. } => station.deviation(now),
            Phase::Resilient { channel, .. } => channel.deviation(now),
            _ => 0.0,
        }
    }

    /// Is the power-talk channel running (secondary control suspended)?
    pub fn in_ptch(&self) -> bool {
        matches!(
            self.phase,
            Phase::Baseline { .. }
                | Phase::Contention { .. }
                | Phase::Token { .. }
                | Phase::Resilient { .. }
        )
    }

    /// α_u for a new own capacity [W] until the next selection: the last view's capacities of
    /// the other VSCs with this DER's new one (its share follows its own capacity at once).
    pub fn updated_alpha(&self, capacity: f64) -> Option<f64> {
        let o = self.outcome.as_ref()?;
        let set = o.selected.as_ref()?;
        if !o.vsc {
            return None;
        }
        let others: f64 = o
            .roster
            .iter()
            .filter(|(id, _)| *id != self.id && set.contains(id))
            .map(|(_, p)| p)
            .sum();
        let total = others + capacity;
        (total > 0.0).then(|| capacity / total)
    }

    /// The outcome of the last completed PTCh.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// Discovery ends at `at`: the neighbours are those heard within the neighbour timeout,
    /// and the power-talk channel starts with its baseline window.
    fn end_discovery(&mut self, at: Instant) -> Step {
        let since = Instant::from_nanos(at.nanos().saturating_sub(self.neighbour_timeout));
        let mut neighbours: Vec<u32> = heard_since(&self.heard, self.id, since).collect();
        neighbours.sort_unstable();
        self.neighbours = neighbours;
        let from = at + self.settle;
        let contention_start = from + self.baseline;
        self.phase = Phase::Baseline {
            ptch_start: at,
            mean: WindowMean::new(from, contention_start),
            contention_start,
        };
        Step::Suspend
    }

    /// One (noisy) bus-voltage sample `v` [V] at `at`.
    pub fn handle_sample(&mut self, at: Instant, v: f64) -> Step {
        // Heard within the neighbour timeout before `at` (a neighbour in discovery; a DER that
        // hears no other is cut off at the channel's end).
        let since = Instant::from_nanos(at.nanos().saturating_sub(self.neighbour_timeout));
        match &mut self.phase {
            Phase::Idle => Step::None,
            Phase::Discovery { until } => {
                if at < *until {
                    return Step::None;
                }
                self.end_discovery(at)
            }
            Phase::Baseline {
                ptch_start,
                mean,
                contention_start,
            } => {
                if at < *contention_start {
                    mean.push(at, v);
                    return Step::None;
                }
                let (ptch_start, start) = (*ptch_start, *contention_start);
                let baseline = mean.mean().unwrap_or(v);
                self.begin_contention(ptch_start, start, baseline);
                self.handle_sample(at, v)
            }
            Phase::Contention {
                ptch_start,
                baseline,
                det,
                station,
            } => {
                if at < station.end() {
                    station.handle_sample(at, v);
                    return Step::None;
                }
                let sent_at = match station.outcome() {
                    crate::powertalk::mac::Outcome::Sent { start } => Some(start),
                    _ => None,
                };
                let heard: Vec<Heard> = station.heard().collect();
                let collided = station
                    .log()
                    .iter()
                    .filter(|r| r.result == Err(Dropped::Collision))
                    .count();
                let neighbours = claimed_neighbours(
                    &self.neighbours,
                    &self.distrusted,
                    self.lie.as_ref(),
                    self.config.claims.exclude_flagged,
                    self.id,
                );
                let token = TokenStation::new(
                    &self.phy,
                    *det,
                    station.end(),
                    &heard,
                    station.own_id(),
                    |j| neighbours.contains(&u32::from(j)),
                );
                self.phase = Phase::Token {
                    ptch_start: *ptch_start,
                    baseline: *baseline,
                    sent_at,
                    collided,
                    station: Box::new(token),
                };
                self.handle_sample(at, v)
            }
            Phase::Token { station, .. } => {
                if at < station.end() + self.phy.guard {
                    station.handle_sample(at, v);
                    return Step::None;
                }
                self.decide(at);
                Step::Done
            }
            Phase::Resilient { channel, .. } => {
                // Hellos go on during the channel: a DER that hears none at its end reports
                // itself cut off from the wireless network.
                let heard = heard_since(&self.heard, self.id, since).next().is_some();
                channel.set_cut_off(!self.neighbours.is_empty() && !heard);
                if !channel.handle_sample(at, v) {
                    return Step::None;
                }
                self.decide_resilient(at);
                Step::Done
            }
        }
    }

    fn begin_contention(&mut self, ptch_start: Instant, start: Instant, baseline: f64) {
        if let Some((settings, layout)) = self.resilient {
            return self.begin_resilient(settings, layout, ptch_start, start, baseline);
        }
        let params = self.config.paper_params(self.ders);
        // The parameters were validated with the scenario; U >= 1 always.
        let layout = dimension_layout(&params).expect("valid power-talk parameters");
        let counter = ((self.draw * layout.backoff_window as f64) as u64)
            .min(layout.backoff_window.saturating_sub(1));
        let a_eff = self.config.phy.amplitude / self.vsc_count as f64;
        // The threshold sits above half the expected amplitude: the tail of a frame that a
        // saturated converter slows down must not read as the next slot's carrier.
        let det = Detector {
            threshold: SENSE_THRESHOLD * a_eff,
            band: COLLISION_BAND,
            ..Detector::for_amplitude(baseline, a_eff)
        };
        // The id was checked by `new`, the capacity is clamped to the frame's range.
        let own =
            ContentionFrame::new(self.id, self.claimed_capacity().clamp(0.0, PAPER_MAX_WATTS))
                .expect("id and capacity within the frame's range");
        let station = ContentionStation::new(
            &self.phy,
            layout.contention().timing(),
            det,
            start,
            counter,
            own,
        );
        self.phase = Phase::Contention {
            ptch_start,
            baseline,
            det,
            station: Box::new(station),
        };
    }

    fn decide(&mut self, now: Instant) {
        let Phase::Token {
            ptch_start,
            baseline,
            sent_at,
            collided,
            station,
        } = std::mem::replace(&mut self.phase, Phase::Idle)
        else {
            return;
        };
        let view = station.view();
        let roster: Vec<(u32, f64)> = view
            .roster()
            .members()
            .iter()
            .map(|f| (u32::from(f.id), f.capacity.watts()))
            .collect();
        let mut edges: Vec<(u32, u32)> = view
            .edges()
            .map(|(a, b)| (u32::from(a.min(b)), u32::from(a.max(b))))
            .collect();
        edges.sort_unstable();
        let complete = view.is_complete() && !roster.is_empty();
        let digest = view.digest();
        let view = View {
            roster,
            edges,
            one_sided: Vec::new(),
            complete,
        };
        let outcome = self.conclude(ptch_start, now, baseline, sent_at, view);
        // U for the next B and T^c: the roster plus at least two DERs per collision seen on the
        // bus, falling by at most one a period (a trip); a failed channel must not shrink the
        // back-off window, or the next one collides all the more. V sets the expected
        // amplitude a^pt/V: unknown after a failed channel, when as many as U DERs may be
        // holding the voltage.
        let seen = outcome.roster.len() + 2 * collided;
        if complete {
            self.ders = seen.max(self.ders.saturating_sub(1)).max(1);
            self.vsc_count = outcome
                .selected
                .as_ref()
                .map_or(outcome.vsc_count, Vec::len)
                .max(1);
        } else {
            self.ders = self.ders.max(seen).max(1);
            self.vsc_count = self.ders;
        }
        self.outcome = Some(Outcome { digest, ..outcome });
    }

    /// The resilient channel at `start` (the main round), dimensioned once for the run.
    fn begin_resilient(
        &mut self,
        r: ResilientSettings,
        layout: ResilientLayout,
        ptch_start: Instant,
        start: Instant,
        baseline: f64,
    ) {
        let det = Detector {
            baseline,
            threshold: layout.threshold,
            band: COLLISION_BAND,
            midpoint: true,
        };
        // The id was checked by `new`; capacities beyond the frame's range are sent clamped.
        let own = Claim::new(self.id, self.claimed_capacity().clamp(0.0, WIDE_MAX_WATTS))
            .expect("id and capacity within the frame's range");
        let neighbours = self
            .claimed_neighbours()
            .iter()
            .filter_map(|&n| u8::try_from(n).ok())
            .collect();
        // Over two samples before the next period, which restarts the timeline.
        let deadline = self.period_start + self.resilient_deadline;
        let commissioned = if r.commissioned.is_empty() {
            IdSet::first(r.ders)
        } else {
            r.commissioned
        };
        let mut channel = ResilientChannel::new(
            &self.phy,
            det,
            layout,
            start,
            own,
            (r.tag, self.period),
            neighbours,
            commissioned,
            self.draw,
            deadline,
        );
        channel.set_mutual_links(self.config.claims.mutual_links);
        self.phase = Phase::Resilient {
            ptch_start,
            baseline,
            channel: Box::new(channel),
        };
    }

    fn decide_resilient(&mut self, now: Instant) {
        let Phase::Resilient {
            ptch_start,
            baseline,
            channel,
        } = std::mem::replace(&mut self.phase, Phase::Idle)
        else {
            return;
        };
        let Some(view) = channel.view() else {
            return;
        };
        let mut h = Fnv1a::new();
        for &(id, p) in &view.roster {
            h.write(id.to_be_bytes());
            h.write(p.to_bits().to_be_bytes());
        }
        for &(a, b) in &view.edges {
            h.write(a.to_be_bytes());
            h.write(b.to_be_bytes());
        }
        let complete = view.complete;
        h.write([u8::from(complete)]);
        let decoded = View {
            roster: view.roster.clone(),
            edges: view.edges.clone(),
            one_sided: view.one_sided.clone(),
            complete,
        };
        let outcome = self.conclude(ptch_start, now, baseline, channel.sent_at(), decoded);
        let doubt = view.doubt.map(|d| d.to_string());
        self.outcome = Some(Outcome {
            digest: h.finish(),
            doubt,
            cut_off: view.cut_off.clone(),
            ..outcome
        });
    }

    /// The decision on a decoded view. Complete views are identical: apply the selection. In
    /// doubt, hold the voltage (paper protocol) or keep the mode in force (resilient). The
    /// plausibility checks ([`claims`]) come first: claims above their ratings capped, the
    /// DERs disowned by their neighbours out of the candidates.
    fn conclude(
        &self,
        ptch_start: Instant,
        now: Instant,
        baseline: f64,
        sent_at: Option<Instant>,
        view: View,
    ) -> Outcome {
        let View {
            mut roster,
            edges,
            one_sided,
            complete,
        } = view;
        self.config.claims.cap(&mut roster, |w| self.quantize(w));
        let excluded = self.config.claims.excluded(&one_sided);
        let selected = self.select_on(&roster, &edges, &excluded);
        let own_capacity = roster
            .iter()
            .find(|(id, _)| *id == self.id)
            .map_or(self.capacity, |&(_, p)| p);
        let in_set = selected.as_ref().is_some_and(|s| s.contains(&self.id));
        let decided = complete && selected.is_some();
        // In doubt under the resilient protocol, keep the role in force: when every DER is in
        // doubt (converters on their limits, nobody answers a symbol) holding the voltage
        // everywhere made every DER a VSC, and the next channel, answered with a^pt/U, failed
        // too; a VSC kept with α_u and V from its own partial view (α_u = 1, V = 1 when it
        // decoded nobody) would no longer share. The watchdog still takes over if no voltage
        // source is left.
        let kept = (!decided && self.resilient.is_some())
            .then_some(self.in_force)
            .flatten();
        let vsc = match kept {
            Some(InForce::Csc) => false,
            Some(InForce::Vsc { .. }) => true,
            None => !decided || in_set,
        };
        let (alpha, vsc_count) = if let Some(InForce::Vsc { alpha, vsc_count }) = kept {
            (alpha, vsc_count)
        } else if vsc {
            let mut members: Vec<(u32, f64)> = roster
                .iter()
                .copied()
                .filter(|(id, _)| selected.as_ref().is_some_and(|s| s.contains(id)))
                .collect();
            if !in_set {
                members.push((self.id, own_capacity));
            }
            let total: f64 = members.iter().map(|(_, p)| p).sum();
            let alpha = if total > 0.0 {
                own_capacity / total
            } else {
                1.0 / members.len() as f64
            };
            (alpha, members.len())
        } else {
            (0.0, selected.as_ref().map_or(1, Vec::len))
        };
        Outcome {
            period: self.period,
            ptch_start,
            ptch_end: now,
            baseline,
            sent_at,
            neighbours: self.neighbours.clone(),
            roster,
            edges,
            complete,
            doubt: None,
            cut_off: Vec::new(),
            excluded,
            digest: 0,
            selected,
            vsc,
            alpha,
            vsc_count,
        }
    }

    /// The selection of the foundation on a decoded view (the roster is in ascending id order).
    fn select_on(
        &self,
        roster: &[(u32, f64)],
        edges: &[(u32, u32)],
        excluded: &[u32],
    ) -> Option<Vec<u32>> {
        let problem = self.problem_on(roster, edges, excluded);
        let chosen = if self.config.robust {
            select_robust(&problem)
        } else {
            select(&problem)
        };
        chosen.ok().map(|s| s.vsc)
    }

    /// How long after this DER's decision another DER may still be in the channel [s]
    /// (resilient protocol): one more repair round and the report, `T^rep(U) + T^rp(U)`, which
    /// a DER runs when it senses a request slot busy that this one sensed idle (a load step
    /// in the slot can do that).
    pub fn channel_lag(&self) -> Option<f64> {
        let (r, layout) = self.resilient.as_ref()?;
        Some(layout.t_repair(r.ders) + layout.t_report(r.ders))
    }

    /// Whether this VSC may leave the voltage-source set once it is cut off from the wireless
    /// network (resilient protocol; docs/model.md, "A VSC cut off from the network"). `None`
    /// when the rule does not apply: the paper protocol, no complete view, a DER outside the
    /// decided set, or one with no link to another member of it in the decoded graph (it was
    /// never meant to hear one). A jammer silences a disk, so the members linked to this one
    /// may be cut off and leave too: `Some(true)` when the rest `R` of the set, its members
    /// beyond this one's links, holds the bus within its ratings with every other DER
    /// injecting its capacity. With `vsc_power` [W], what the whole set supplied when this VSC
    /// last heard the others: `|vsc_power − Σ_{V∖R} P_{u,M}| ≤ 0.8·Σ_R P_{u,M}`; without it,
    /// under the demand model: `Φ((Σ_{U∖R} P_{u,M} − Σ_R P_{u,M} − μ)/σ) < p_abs` (the chance
    /// that `R` would have to absorb beyond its ratings). `Some(false)` otherwise (also with
    /// `R` empty), and always for a DER fixed to VSC and for the anchor, the member of
    /// largest capacity, so that the set never loses every voltage source.
    pub fn may_step_down(&self, vsc_power: Option<f64>) -> Option<bool> {
        self.resilient.as_ref()?;
        let o = self.outcome.as_ref()?;
        let set = o.selected.as_ref()?;
        if !o.complete || !o.vsc || !set.contains(&self.id) {
            return None;
        }
        let neighbours_of = |v: u32| -> Vec<u32> {
            o.edges
                .iter()
                .filter_map(|&(a, b)| match (a == v, b == v) {
                    (true, _) => Some(b),
                    (_, true) => Some(a),
                    _ => None,
                })
                .collect()
        };
        let mine = neighbours_of(self.id);
        let linked = |j: u32| mine.contains(&j);
        if !set.iter().any(|&j| linked(j)) {
            return None;
        }
        // The anchor, the member of largest capacity (the lowest id among equals), never
        // leaves: whatever the jammer covers, the set keeps a voltage source.
        let capacity_of = |j: u32| o.roster.iter().find(|(id, _)| *id == j).map(|r| r.1);
        // Members by capacity, the lower id first among equals.
        let rank = |a: u32, b: u32| {
            let (pa, pb) = (capacity_of(a).unwrap_or(0.0), capacity_of(b).unwrap_or(0.0));
            pa.total_cmp(&pb).then(b.cmp(&a))
        };
        let anchor = set.iter().copied().max_by(|&a, &b| rank(a, b));
        if self.config.fixed.contains(&(self.id, Fixed::Vsc)) || anchor == Some(self.id) {
            return Some(false);
        }
        // A jammer's disk can cover members that are not linked to each other (its diameter
        // may exceed the wireless range). A member not linked to this one but sharing two
        // neighbours with it, its *shadow*, may be cut off with it: of the two, only the
        // smaller may leave, counting on the larger to stay (the larger never leaves while it
        // has a smaller shadow, which may be counting on it).
        let shadow = |j: u32| {
            j != self.id
                && !linked(j)
                && neighbours_of(j).iter().filter(|k| mine.contains(k)).count() >= 2
        };
        if set.iter().any(|&j| shadow(j) && rank(self.id, j).is_gt()) {
            return Some(false);
        }
        let rest = |j: u32| j != self.id && set.contains(&j) && !linked(j);
        let capacity = |keep: &dyn Fn(u32) -> bool| -> f64 {
            o.roster
                .iter()
                .filter(|(id, _)| keep(*id))
                .map(|(_, p)| p)
                .sum()
        };
        let held = capacity(&rest);
        if held <= 0.0 {
            return Some(false);
        }
        Some(match vsc_power {
            Some(power) => {
                let leaving = capacity(&|id| set.contains(&id) && !rest(id));
                (power - leaving).abs() <= STEP_DOWN_LOAD * held
            }
            None => {
                let injected = capacity(&|id| !rest(id));
                let d = self.config.demand;
                phi((injected - held - d.mean) / d.std) < self.config.p_abs
            }
        })
    }

    /// Alg. 1's input on a decoded view (the roster is in ascending id order), the
    /// `excluded` DERs fixed to CSC unless commissioned as VSCs.
    fn problem_on(&self, roster: &[(u32, f64)], edges: &[(u32, u32)], excluded: &[u32]) -> Problem {
        let index = |id: u32| roster.iter().position(|(r, _)| *r == id);
        Problem {
            ids: roster.iter().map(|(id, _)| *id).collect(),
            capacity: roster.iter().map(|(_, p)| *p).collect(),
            fixed: roster
                .iter()
                .map(
                    |(id, _)| match self.config.fixed.iter().find(|(f, _)| f == id) {
                        Some(&(_, m)) => m,
                        None if excluded.contains(id) => Fixed::Csc,
                        None => Fixed::Auto,
                    },
                )
                .collect(),
            links: edges
                .iter()
                .filter_map(|&(a, b)| Some((index(a)?, index(b)?)))
                .collect(),
            demand: self.config.demand,
            p_abs: self.config.p_abs,
        }
    }
}

/// The neighbours DER `me` claims links to: those of discovery (`neighbours`), less the
/// `distrusted` (ascending) when `exclude` is on, and as a compromised firmware's `lie` says.
fn claimed_neighbours(
    neighbours: &[u32],
    distrusted: &[u32],
    lie: Option<&Lie>,
    exclude: bool,
    me: u32,
) -> Vec<u32> {
    let mut honest = neighbours.to_vec();
    if exclude {
        honest.retain(|j| distrusted.binary_search(j).is_err());
    }
    match lie {
        Some(lie) => lie.neighbours(&honest, me),
        None => honest,
    }
}

/// The other DERs of `heard` (id, last hello) heard at `since` or later, by DER `me`.
fn heard_since(
    heard: &[(u32, Instant)],
    me: u32,
    since: Instant,
) -> impl Iterator<Item = u32> + '_ {
    heard
        .iter()
        .filter(move |&&(id, t)| t >= since && id != me)
        .map(|&(id, _)| id)
}

#[cfg(test)]
mod tests;
