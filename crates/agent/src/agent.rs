//! The per-DER controller as one sans-IO state machine.
//!
//! # The run-loop contract
//!
//! The caller owns the clock and the IO. Every input goes in through [`Agent::handle`] as
//! an [`Input`] with the time it happens; every output comes out through [`Agent::poll`] as
//! an [`Output`]:
//!
//! 1. once per primary period `T^pc`, at `t = n·T^pc`: [`Input::Sample`] with the measured
//!    output voltage and current, then [`Agent::poll`] until `None`. The outputs of a sample
//!    are one [`Output::Command`] (the current command to hold for the next `T^pc`), the
//!    packets to broadcast ([`Output::Transmit`]), a DVSSS decision when the power-talk
//!    channel ends ([`Output::Decision`]) and the events [`Output::TookOver`] and
//!    [`Output::SteppedDown`];
//! 2. every packet the wireless network delivers: [`Input::Packet`] (it takes effect in the
//!    running secondary period);
//! 3. at each tertiary period's start [`Input::PeriodStart`]; under the static policy the
//!    tertiary level's [`Input::Role`]; after a trip the DER's return [`Input::Join`]; in an
//!    attack study, a compromised firmware's claims [`Input::Compromise`];
//! 4. before the first sample, if the converter is already running, [`Input::Steady`] with
//!    its operating point;
//! 5. between samples, at [`Agent::poll_timeout`], [`Agent::handle_timeout`], then
//!    [`Agent::poll`]: the earliest deadline of the timer table ([`Agent::timers`]: the
//!    secondary tick, the next hello beacon, the end of discovery). A sample fires the
//!    timers due at its time itself, after taking its measurement, so a caller that samples
//!    every T^pc (the simulator, the FMU) never needs it; one that wakes the agent only
//!    when it must, between samples, does. Power talk itself reads the bus at every sample.
//!    [`crate::host::drive`] is this loop for one instant, and [`crate::host::Pair`] the
//!    loop of every host: agents on a plant, a sample each per step, their packets then
//!    delivered at the sample's instant. The simulator's world (and through it the FMU) runs
//!    that step with the grid and the wireless channel, firing the timers through
//!    [`crate::host::fire_timeouts_before`]; the agent's tests run it on ideal buses.
//!
//! An agent is built in one step from one [`AgentConfig`] ([`Agent::new`]); with
//! [`AgentConfig::dvsss`] it selects its own mode at the end of every power-talk channel, its
//! DVSSS state machine internal to it.
//!
//! Time is an [`Instant`], integer nanoseconds on the caller's clock: the secondary ticks at
//! k·T^sc compare exactly with samples at n·T^pc, and so do discovery, the hello beacons
//! and the neighbour timeout in [`Dvsss`]. Power talk does too, from the baseline window to
//! the channel's end: its points are [`Instant`]s and its lengths [`crate::time::Span`]s,
//! converted once from the configured seconds, with no epsilon anywhere.
//!
//! The agent never reads a clock, never sends, never blocks: the same code runs in the
//! simulator (`crates/sim`) and outside it (the FMU of `crates/fmu`). [`Agent::mode`],
//! [`Agent::in_ptch`], [`Agent::voltage_reference`] and [`Agent::outcome`] are queries of its
//! state and change nothing; the decision itself comes out as [`Output::Decision`].

use std::collections::VecDeque;

use crate::time::{Instant, period};

use crate::dvsss::claims::Lie;
use crate::dvsss::{Dvsss, DvsssConfig, InForce, Outcome, SetupError, Step};
use crate::packet::{Gossip, Hello, Packet};
use crate::primary::{Primary, PrimaryGains};
use crate::secondary::{Secondary, SecondaryGains};
use std::sync::Arc;

use crate::watchdog::Watchdog;
pub use crate::watchdog::{
    WATCHDOG_BAND, WATCHDOG_DRIFT, WATCHDOG_FAR, WATCHDOG_STEP, WATCHDOG_STEPS, WATCHDOG_TIME,
};

/// T^cut [s]: a VSC of an agreed set that hears no other VSC for this long is cut off from the
/// wireless network (docs/model.md, "A VSC cut off from the network"). With a packet loss p
/// on its one link to the set, a connected VSC misses every packet of T^cut with probability
/// p^(T^cut/T^sc): 1e-15 at p = 0.5 and T^sc = 10 ms.
pub const CUT_OFF_TIME: f64 = 0.5;
/// How long a neighbour's states must stay implausible in a row before it is flagged [s].
pub const FLAG_AFTER: f64 = 1.0;

/// What the caller hands an agent (see the module doc for when).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Input<'a> {
    /// One primary period's measurement: output voltage `v` [V] and current `i` [A]
    /// (positive when injecting).
    Sample { v: f64, i: f64 },
    /// A packet received from the wireless network.
    Packet(&'a Packet),
    /// Tertiary period `period` starts, with this DER's capacity P_{u,M} [W] and, for the
    /// DVSSS back-off counter, a uniform draw in [0, 1) from the caller.
    PeriodStart {
        period: u64,
        capacity: f64,
        draw: f64,
    },
    /// The tertiary level assigns the role of the coming period.
    Role(Role),
    /// The DER is back on the bus after a trip, in `role` (a current source until the next
    /// selection): a power-talk channel it was part of is abandoned, it joins the next one.
    Join(Role),
    /// The converter is in steady state at output voltage `v` [V] and current `i` [A]: the
    /// loops start there with zero secondary corrections, so that the next commands continue
    /// the present current (a run's start, an FMU's initialization).
    Steady { v: f64, i: f64 },
    /// Attack modelling only: a compromised firmware's power-talk claims from now on
    /// (`Some`), or the honest firmware again (`None`). The simulator's `insider` event sends
    /// it before a period starts; an honest controller is never handed one.
    Compromise(Option<&'a Lie>),
}

/// What an agent asks of the caller, one at a time from [`Agent::poll`].
#[derive(Clone, Debug, PartialEq)]
pub enum Output {
    /// The converter's current command [A], to hold for the next primary period.
    Command(f64),
    /// A packet to broadcast on the wireless network.
    Transmit(Packet),
    /// The DVSSS decision at the end of a power-talk channel: the view and the mode taken.
    Decision(Box<Outcome>),
    /// This CSC took the bus over by its watchdog (no voltage source left).
    TookOver,
    /// This VSC left the voltage-source set, cut off from the wireless network.
    SteppedDown,
    /// A neighbour's gossip has been implausible (its voltage estimate far from this DER's
    /// own measurement: `[security] plausibility`) for [`FLAG_AFTER`] in a row, each state
    /// refused; once per sender per period.
    Flagged(u32),
}

/// A deadline of the agent's timer table ([`Agent::timers`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Timer {
    /// k·T^sc: a gossiping VSC's secondary step and broadcast.
    Secondary,
    /// The next hello beacon (DVSSS discovery, and the resilient channel for its report).
    Hello,
    /// The end of DVSSS discovery: the power-talk channel starts.
    Discovery,
}

/// Operating mode of a dual-mode converter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// Voltage-source control: droop + PI, member of the secondary consensus.
    Vsc,
    /// Current-source control: injects its capacity, silent on the wireless network.
    Csc,
}

impl Mode {
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Vsc => "vsc",
            Mode::Csc => "csc",
        }
    }
}

/// What the tertiary level (the selection) assigns to a DER for one period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Role {
    pub mode: Mode,
    /// P_{u,M}, capacity for this period [W].
    pub capacity: f64,
    /// α_u, share of the VSC current (eq. alpha); unused in CSC mode.
    pub alpha: f64,
    /// V, number of VSC DERs (β_u = 1/V); unused in CSC mode.
    pub vsc_count: usize,
}

/// The tertiary level of an agent that selects its own mode (dynamic policy).
#[derive(Clone, Debug, PartialEq)]
pub struct Commissioning {
    /// What every DER shares (one allocation for all of them).
    pub config: Arc<DvsssConfig>,
    /// U, the DERs online before the first period.
    pub ders: usize,
    /// V, the voltage sources before the first period.
    pub vsc_count: usize,
}

/// Fixed parameters of one DER's controller.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentConfig {
    /// DER id.
    pub id: u32,
    /// v_ref, reference voltage [V].
    pub v_ref: f64,
    /// r_u, droop resistance [Ω].
    pub droop: f64,
    /// The primary loop: T^pc, K^pc_p, K^pc_i, τ_f.
    pub primary: PrimaryGains,
    /// The secondary control, or `None` for droop only.
    pub secondary: Option<SecondaryGains>,
    /// The mode fixed by the scenario (`mode = "vsc"` / `"csc"`), `None` when the selection
    /// decides. The watchdog never turns a fixed CSC into a VSC.
    pub fixed: Option<Mode>,
    /// DVSSS, when the agent selects its own mode at the end of every power-talk channel;
    /// `None` when the tertiary level assigns every role ([`Input::Role`]).
    pub dvsss: Option<Commissioning>,
}

/// One DER's controller.
#[derive(Clone, Debug)]
pub struct Agent {
    config: AgentConfig,
    role: Role,
    primary: Primary,
    secondary: Secondary,
    /// The last measured (v [V], i [A]).
    last: (f64, f64),
    /// The power-talk current step [A] in the last command (resilient protocol).
    symbol_current: f64,
    /// What [`Agent::poll`] hands out next.
    outputs: Outbox,
    /// Senders flagged ([`Output::Flagged`]) since the role was last assigned.
    flagged: Vec<u32>,
    /// (sender, implausible states received from it in a row).
    implausible: Vec<(u32, u32)>,
    /// Index k of the next secondary tick, at k·T^sc.
    next_tick: u64,
    /// T^sc [ns], when there is a secondary control.
    secondary_nanos: Option<u64>,
    /// The secondary control is held while the power-talk channel deviates the bus.
    suspended: bool,
    /// The tertiary timeline, when the agent selects its own mode (dynamic policy).
    dvsss: Option<Box<Dvsss>>,
    /// What the converter does now (`role` is what the tertiary level assigned).
    control: Control,
    /// The earliest deadline of the timer table as of the last input: every input and
    /// timeout ends by setting it, so that [`Agent::poll_timeout`] costs a host nothing.
    deadline: Option<Instant>,
}

/// The outputs not yet polled, first in first out. The oldest is kept in the agent itself: a
/// sample's one output (its command) is then handed over without touching a buffer of its
/// own, which a host stepping a thousand agents finds out of the cache every step.
#[derive(Clone, Debug, Default)]
struct Outbox {
    /// The oldest output; `None` only when `rest` is empty too.
    first: Option<Output>,
    rest: VecDeque<Output>,
}

impl Outbox {
    #[inline]
    fn push_back(&mut self, output: Output) {
        if self.first.is_none() {
            self.first = Some(output);
        } else {
            self.rest.push_back(output);
        }
    }

    #[inline]
    fn pop_front(&mut self) -> Option<Output> {
        let first = self.first.take();
        if first.is_some() && !self.rest.is_empty() {
            self.first = self.rest.pop_front();
        }
        first
    }

    fn retain(&mut self, keep: impl Fn(&Output) -> bool) {
        let mut all: VecDeque<Output> = self.first.take().into_iter().collect();
        all.append(&mut self.rest);
        all.retain(keep);
        self.first = all.pop_front();
        self.rest = all;
    }
}

/// What the converter does, with the state that only that holds.
#[derive(Clone, Debug)]
enum Control {
    /// A current source injecting its capacity; its watchdog judges the bus.
    Csc(Watchdog),
    /// A voltage source of the assigned set: droop and PI, and the secondary control.
    Vsc(Links),
    /// A CSC that took the bus over by its watchdog: a VSC on plain droop, no secondary
    /// control, until the next role.
    Emergency,
    /// A VSC of the set that left it, cut off from the wireless network: a current source
    /// until the next channel or role.
    SteppedDown(Watchdog),
}

/// A VSC's hold on the rest of its set over the wireless network.
#[derive(Clone, Copy, Debug, Default)]
struct Links {
    /// Consecutive secondary periods in which no other VSC was heard.
    unheard: u32,
    /// The set's current [A] estimated after the last secondary period in which another VSC
    /// was heard: s̄_u, the per-unit current, which under proportional sharing is the whole
    /// set's current (V·ī_u in the paper's form).
    heard_share: Option<f64>,
}

impl Agent {
    /// A controller that starts at time `now` in `role`, assuming output voltage v_ref and
    /// zero current until the first sample. Fails when the DVSSS cannot be commissioned (an
    /// id a frame cannot carry, a resilient channel that cannot be dimensioned).
    pub fn new(config: AgentConfig, role: Role, now: Instant) -> Result<Agent, SetupError> {
        let dvsss = match &config.dvsss {
            Some(c) => Some(Box::new(Dvsss::new(
                DvsssConfig::clone(&c.config),
                config.id,
                c.ders,
                c.vsc_count,
            )?)),
            None => None,
        };
        let limit = rating(&config, role.capacity);
        let gains = config.secondary.unwrap_or(SecondaryGains {
            kp_v: 0.0,
            ki_v: 0.0,
            kp_i: 0.0,
            ki_i: 0.0,
            period: 1.0,
            limit: 0.0,
            form: Default::default(),
            trim: 0,
            plausibility: 0.0,
        });
        let mut agent = Agent {
            primary: Primary::new(config.v_ref, config.droop, &config.primary, limit),
            secondary: Secondary::new(config.v_ref, &gains),
            last: (config.v_ref, 0.0),
            symbol_current: 0.0,
            outputs: Outbox::default(),
            flagged: Vec::new(),
            implausible: Vec::new(),
            next_tick: 0,
            secondary_nanos: config.secondary.map(|g| period(g.period).as_nanos() as u64),
            suspended: false,
            dvsss,
            control: match role.mode {
                Mode::Vsc => Control::Vsc(Links::default()),
                Mode::Csc => Control::Csc(Watchdog::new(config.primary.period)),
            },
            role,
            config,
            deadline: None,
        };
        agent.next_tick = agent.first_tick_after(now);
        if role.mode == Mode::Vsc {
            agent.secondary.set_share(role.alpha, role.vsc_count);
            agent.secondary.start(agent.config.v_ref, 0.0, 0.0, 0.0);
        }
        agent.deadline = agent.earliest();
        Ok(agent)
    }

    /// [`Input::Steady`].
    fn prime(&mut self, v: f64, i: f64) {
        self.last = (v, i);
        if self.mode() == Mode::Vsc {
            self.primary.reset_to(i, v, i, 0.0);
            self.secondary.start(v, i, 0.0, 0.0);
        }
    }

    pub fn id(&self) -> u32 {
        self.config.id
    }

    /// The mode the converter is in now (a takeover or a step-down changes it within the
    /// assigned role).
    #[inline]
    pub fn mode(&self) -> Mode {
        match self.control {
            Control::Vsc(_) | Control::Emergency => Mode::Vsc,
            Control::Csc(_) | Control::SteppedDown(_) => Mode::Csc,
        }
    }

    /// The role in force, with the mode the converter is in now.
    pub fn role(&self) -> Role {
        Role {
            mode: self.mode(),
            ..self.role
        }
    }

    pub fn config(&self) -> &AgentConfig {
        &self.config
    }

    /// Starts tertiary period `period` at `now` with this DER's capacity P_{u,M} [W] and,
    /// for the DVSSS back-off counter, a uniform draw in [0, 1) from the caller.
    fn start_period(&mut self, now: Instant, period: u64, capacity: f64, draw: f64) {
        self.role.capacity = capacity;
        self.primary.set_limit(rating(&self.config, capacity));
        let vsc = self.mode() == Mode::Vsc;
        if let Some(d) = self.dvsss.as_mut() {
            if vsc && let Some(alpha) = d.updated_alpha(capacity) {
                self.role.alpha = alpha;
                self.secondary.set_share(alpha, self.role.vsc_count);
            }
            d.start_period(now, period, capacity, draw);
        }
    }

    /// The DER is back on the bus at `now` after a trip, in `role` (a current source until
    /// the next selection): a power-talk channel it was part of is abandoned, it joins the
    /// next period's.
    fn join(&mut self, now: Instant, role: Role) {
        if let Some(d) = self.dvsss.as_mut() {
            d.abort();
        }
        self.suspend_secondary(now, false);
        self.set_role(now, role);
    }

    /// [`Input::Compromise`].
    fn compromise(&mut self, lie: Option<&Lie>) {
        if let Some(d) = self.dvsss.as_mut() {
            d.compromise(lie.cloned());
        }
    }

    /// The last DVSSS outcome (view and decision), if any.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.dvsss.as_ref()?.outcome()
    }

    /// Is the power-talk channel running at this agent?
    pub fn in_ptch(&self) -> bool {
        self.dvsss.as_ref().is_some_and(|d| d.in_ptch())
    }

    /// v*_u [V], the droop reference that the last command of a VSC tracked (with the
    /// secondary corrections and, under the paper's protocol, the power-talk symbol); `None`
    /// in CSC mode. For a plant whose converter model closes its own voltage loop.
    pub fn voltage_reference(&self) -> Option<f64> {
        (self.mode() == Mode::Vsc).then(|| self.primary.last_reference())
    }

    /// Did this CSC take over the voltage on its own?
    pub fn is_emergency(&self) -> bool {
        matches!(self.control, Control::Emergency)
    }

    /// (δx^v, δx^i) [V]; zero in CSC mode, in an emergency takeover and without secondary
    /// control.
    pub fn corrections(&self) -> (f64, f64) {
        match (&self.control, self.config.secondary) {
            (Control::Vsc(_), Some(_)) => self.secondary.corrections(),
            _ => (0.0, 0.0),
        }
    }

    fn gossiping(&self) -> bool {
        matches!(self.control, Control::Vsc(_))
            && self.config.secondary.is_some()
            && !self.suspended
    }

    #[inline]
    fn push(&mut self, packet: Packet) {
        self.outputs.push_back(Output::Transmit(packet));
    }

    /// Drops the packets not yet polled (a suspension or a switch to CSC silences the DER).
    fn drop_transmits(&mut self) {
        self.outputs.retain(|o| !matches!(o, Output::Transmit(_)));
    }

    /// Hands the agent one input at time `now` (see the module doc for the contract).
    #[inline(always)]
    pub fn handle(&mut self, now: Instant, input: Input<'_>) {
        match input {
            Input::Sample { v, i } => self.handle_sample(now, v, i),
            Input::Packet(p) => self.handle_packet(now, p),
            Input::PeriodStart {
                period,
                capacity,
                draw,
            } => self.start_period(now, period, capacity, draw),
            Input::Role(role) => self.set_role(now, role),
            Input::Join(role) => self.join(now, role),
            Input::Steady { v, i } => self.prime(v, i),
            Input::Compromise(lie) => self.compromise(lie),
        }
        self.deadline = self.earliest();
    }

    /// The next output, until `None`; call after every [`Agent::handle`] of a sample.
    #[inline]
    pub fn poll(&mut self) -> Option<Output> {
        self.outputs.pop_front()
    }

    /// The consensus state a_u = [v̄_u, ī_u/α_u] (consistent form) or [v̄_u, ī_u] (the
    /// paper's form).
    pub fn estimate(&self) -> [f64; 2] {
        self.secondary.estimate()
    }

    fn secondary_period(&self) -> Option<f64> {
        self.config.secondary.map(|g| g.period)
    }

    /// The index of the first secondary tick after `now`: ticks are at k·T^sc.
    fn first_tick_after(&self, now: Instant) -> u64 {
        match self.secondary_nanos {
            Some(t) => now.nanos() / t + 1,
            None => u64::MAX,
        }
    }

    /// The timer table: when each deadline falls, if it is set in the present state.
    #[inline]
    pub fn timers(&self) -> [(Timer, Option<Instant>); 3] {
        let secondary = self
            .secondary_nanos
            .filter(|_| self.gossiping())
            .map(|t| Instant::from_nanos(self.next_tick.saturating_mul(t)));
        let dvsss = self.dvsss.as_deref();
        [
            (Timer::Secondary, secondary),
            (Timer::Hello, dvsss.and_then(Dvsss::next_hello)),
            (Timer::Discovery, dvsss.and_then(Dvsss::discovery_end)),
        ]
    }

    /// The earliest deadline of the timer table ([`Agent::timers`]): call
    /// [`Agent::handle_timeout`] then, unless a sample comes first.
    #[inline]
    pub fn poll_timeout(&self) -> Option<Instant> {
        self.deadline
    }

    /// The earliest deadline of [`Agent::timers`] (computed after every input: the same
    /// minimum, in fewer looks at the state).
    #[inline]
    fn earliest(&self) -> Option<Instant> {
        let secondary = match self.secondary_nanos {
            Some(t) if self.gossiping() => {
                Some(Instant::from_nanos(self.next_tick.saturating_mul(t)))
            }
            _ => None,
        };
        match (secondary, self.dvsss.as_deref().and_then(Dvsss::deadline)) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// Fires every timer due at `now` without a sample: the end of discovery (the channel
    /// starts, the secondary control is suspended), a hello beacon, a VSC's secondary step
    /// (on the samples since the last one) with its gossip. A sample fires the timers due at
    /// its time itself, after taking its measurement, so a caller that samples every T^pc
    /// need not call this.
    pub fn handle_timeout(&mut self, now: Instant) {
        if let Some(d) = self.dvsss.as_mut() {
            let step = d.handle_timeout(now);
            let hello = d.poll_hello(now);
            self.apply_step(now, step);
            if hello {
                self.push_hello();
            }
        }
        if self.mode() == Mode::Vsc {
            self.fire_secondary(now);
        }
        self.deadline = self.earliest();
    }

    /// The secondary tick at k·T^sc, if due at `now`: the next tick is set, and a gossiping
    /// VSC runs its secondary step and broadcasts its state.
    #[inline]
    fn fire_secondary(&mut self, now: Instant) {
        let Some(period) = self.secondary_nanos else {
            return;
        };
        if now.nanos() < self.next_tick.saturating_mul(period) {
            return;
        }
        let gossiping = self.gossiping();
        self.next_tick += 1;
        if gossiping && let Some(a) = self.secondary_tick() {
            self.push(Packet::Gossip(Gossip {
                from: self.config.id,
                period: self.next_tick - 1,
                v_bar: a[0],
                i_bar_pu: a[1],
            }));
        }
    }

    #[cold]
    fn push_hello(&mut self) {
        if let Some(d) = self.dvsss.as_ref() {
            let (from, period) = (self.config.id, d.period());
            self.push(Packet::Hello(Hello { from, period }));
        }
    }

    /// One primary period: the measured output voltage `v` [V] and current `i` [A] (positive
    /// when injecting) at time `now`. Runs the secondary step when its tick is due.
    #[inline]
    fn handle_sample(&mut self, now: Instant, v: f64, i: f64) {
        self.last = (v, i);
        let mut deviation = 0.0;
        if self.dvsss.is_some() {
            deviation = self.tertiary(now, v);
            if self.signals_current() {
                // Upward-only symbols (1: +2a^pt, 0: nothing): the others answer by giving
                // current back, which a converter near its limit can always do
                // (docs/powertalk.md, "Physical layer, for any voltage-source set").
                deviation += deviation.abs();
            }
        }
        self.watchdog(now, v, i);
        let command = match self.mode() {
            // Power talk from a CSC: the current step equivalent to a reference step a^pt
            // behind its droop resistance.
            Mode::Csc => self.role.capacity / self.config.v_ref + deviation / self.config.droop,
            Mode::Vsc => {
                if self.secondary_nanos.is_some() {
                    if self.gossiping() {
                        self.secondary.accumulate(v, i);
                    }
                    self.fire_secondary(now);
                }
                let correction = self.corrections();
                let correction = correction.0 + correction.1;
                if self.signals_current() {
                    // Like a CSC: the same current step from every transmitter, whatever its
                    // droop and headroom, so the bus answers every DER alike. The loop sees
                    // the current without the step it added itself, or it would undo it.
                    let step = deviation / self.config.droop;
                    let own = std::mem::replace(&mut self.symbol_current, step);
                    self.primary.command(v, i - own, correction) + step
                } else {
                    self.reference_symbol(v, i, correction, deviation)
                }
            }
        };
        self.outputs.push_back(Output::Command(command));
    }

    /// One secondary period of a gossiping VSC; returns the state to broadcast, or `None`
    /// when the VSC left the set. A VSC of an agreed set that has heard no other VSC for
    /// [`CUT_OFF_TIME`] leaves the set when the rest can do without it (see
    /// [`Dvsss::may_step_down`]): it becomes a CSC for the rest of the period, and the rest
    /// of the set shares the load among itself instead of regulating against it.
    fn secondary_tick(&mut self) -> Option<[f64; 2]> {
        let heard = self.secondary.heard();
        let (cut_off_periods, lag_periods) = (self.cut_off_periods(), self.lag_periods());
        if let Control::Vsc(links) = &mut self.control {
            links.unheard = if heard {
                0
            } else {
                links.unheard.saturating_add(1)
            };
            let power = links.heard_share.map(|s| s * self.config.v_ref);
            // Silence right after the decision may be a DER still in the channel (it sensed
            // a request slot otherwise and runs one more repair round and the report): a VSC
            // that has heard no other since its role began waits for them too.
            let silence = match power {
                Some(_) => cut_off_periods,
                None => cut_off_periods.saturating_add(lag_periods),
            };
            if links.unheard == silence
                && self.dvsss.as_ref().and_then(|d| d.may_step_down(power)) == Some(true)
            {
                self.symbol_current = 0.0;
                self.drop_transmits();
                self.control = Control::SteppedDown(Watchdog::new(self.config.primary.period));
                self.outputs.push_back(Output::SteppedDown);
                return None;
            }
        }
        let a = self.secondary.step(self.primary.saturation());
        if heard && let Control::Vsc(links) = &mut self.control {
            links.heard_share = Some(self.secondary.set_current(a));
        }
        Some(a)
    }

    /// T^cut in secondary periods (at least one).
    fn cut_off_periods(&self) -> u32 {
        let t = self.secondary_period().unwrap_or(1.0);
        ((CUT_OFF_TIME / t).ceil() as u32).max(1)
    }

    /// [`Dvsss::channel_lag`] in secondary periods (0 without the resilient protocol).
    fn lag_periods(&self) -> u32 {
        let t = self.secondary_period().unwrap_or(1.0);
        let lag = self.dvsss.as_ref().and_then(|d| d.channel_lag());
        lag.map_or(0, |lag| (lag / t).ceil() as u32)
    }

    /// The paper protocol's VSC symbol: the droop reference deviated by the symbol.
    #[inline]
    fn reference_symbol(&mut self, v: f64, i: f64, correction: f64, deviation: f64) -> f64 {
        let command = self.primary.command(v, i, correction + deviation);
        // A converter on its current limit cannot follow a reference step: it signals with
        // the equivalent current step instead, beyond the limit by at most a^pt/r_u.
        if deviation != 0.0 && self.primary.saturated() {
            command + deviation / self.config.droop
        } else {
            command
        }
    }

    /// The resilient protocol's physical layer (see [`Dvsss::signals_current`]).
    #[inline]
    fn signals_current(&self) -> bool {
        self.dvsss.as_ref().is_some_and(|d| d.signals_current())
    }

    /// The DVSSS timeline at one sample; returns the power-talk deviation [V].
    fn tertiary(&mut self, now: Instant, v: f64) -> f64 {
        let Some(d) = self.dvsss.as_mut() else {
            return 0.0;
        };
        let step = d.handle_sample(now, v);
        let hello = d.poll_hello(now);
        self.apply_step(now, step);
        if hello {
            self.push_hello();
        }
        self.dvsss.as_ref().map_or(0.0, |d| d.deviation(now))
    }

    /// What the DVSSS timeline's step asks of the agent.
    #[inline]
    fn apply_step(&mut self, now: Instant, step: Step) {
        match step {
            Step::None => {}
            Step::Suspend => {
                if matches!(self.control, Control::SteppedDown(_)) {
                    // The channel runs on the decided roles: a VSC that left the set for the
                    // rest of the period is back in it (its assigned role is still the
                    // VSC's), and the next decision sees it afresh.
                    self.set_role(now, self.role);
                }
                // An emergency VSC has no share to keep: in doubt it holds the voltage as
                // before, with α_u and V from its own view.
                let in_force = match (self.role.mode, &self.control) {
                    (_, Control::Emergency) => None,
                    (Mode::Vsc, _) => Some(InForce::Vsc {
                        alpha: self.role.alpha,
                        vsc_count: self.role.vsc_count,
                    }),
                    (Mode::Csc, _) => Some(InForce::Csc),
                };
                if let Some(d) = self.dvsss.as_mut() {
                    d.set_role_in_force(in_force);
                }
                self.suspend_secondary(now, true)
            }
            Step::Done => self.apply_outcome(now),
        }
    }

    fn apply_outcome(&mut self, now: Instant) {
        let Some(o) = self.outcome().cloned() else {
            return;
        };
        let role = Role {
            mode: if o.vsc { Mode::Vsc } else { Mode::Csc },
            capacity: self.role.capacity,
            alpha: o.alpha,
            vsc_count: o.vsc_count,
        };
        self.suspend_secondary(now, false);
        self.set_role(now, role);
        self.outputs.push_back(Output::Decision(Box::new(o)));
    }

    /// A CSC that sees the bus run away (no VSC left, e.g. after a trip) becomes a VSC on
    /// plain droop until the next selection (see [`Watchdog`]). Never a DER fixed to CSC.
    #[inline]
    fn watchdog(&mut self, now: Instant, v: f64, i: f64) {
        let (Control::Csc(w) | Control::SteppedDown(w)) = &mut self.control else {
            return;
        };
        if self.config.fixed == Some(Mode::Csc) {
            return;
        }
        if !w.runs_away(v, self.config.v_ref) {
            return;
        }
        self.control = Control::Emergency;
        self.outputs.push_back(Output::TookOver);
        self.primary.reset_to(i, v, i, 0.0);
        self.next_tick = self.first_tick_after(now);
    }

    /// A packet received from the wireless network at time `now`.
    fn handle_packet(&mut self, now: Instant, packet: &Packet) {
        if packet.from() == self.config.id {
            return;
        }
        match packet {
            Packet::Gossip(g) if self.gossiping() => {
                let plausible = self.secondary.receive(g.v_bar, g.i_bar_pu);
                self.judge(g.from, plausible);
            }
            Packet::Gossip(_) => {}
            Packet::Hello(h) => {
                if let Some(d) = self.dvsss.as_mut() {
                    d.handle_hello(now, h.from);
                }
            }
        }
    }

    /// Counts a sender's implausible states in a row ([`SecondaryGains::plausibility`]; each
    /// is refused) and flags it once they have lasted [`FLAG_AFTER`]: a transient that
    /// sags the bus under every estimate (an overload, a trip) passes within it.
    fn judge(&mut self, from: u32, plausible: bool) {
        let k = match self.implausible.iter().position(|(id, _)| *id == from) {
            Some(k) => k,
            None if plausible => return,
            None => {
                self.implausible.push((from, 0));
                self.implausible.len() - 1
            }
        };
        let needed = (FLAG_AFTER / self.secondary_period().unwrap_or(1.0)).ceil() as u32;
        let entry = &mut self.implausible[k].1;
        *entry = if plausible {
            0
        } else {
            entry.saturating_add(1)
        };
        if *entry >= needed.max(1) && !self.flagged.contains(&from) {
            self.flagged.push(from);
            self.outputs.push_back(Output::Flagged(from));
            // The reaction (`[security] exclude_flagged`): no link claimed to it any more.
            if let Some(d) = self.dvsss.as_mut() {
                d.distrust(from);
            }
        }
    }

    /// Holds the secondary corrections and stops gossiping (`true`), or resumes (`false`);
    /// used while the power-talk channel deviates the bus voltage.
    fn suspend_secondary(&mut self, now: Instant, suspend: bool) {
        if suspend == self.suspended {
            return;
        }
        self.suspended = suspend;
        self.drop_transmits();
        if !suspend {
            self.secondary.discard_period();
            self.next_tick = self.first_tick_after(now);
            // The channel's silence on the wireless network is not a cut-off.
            if let Control::Vsc(links) = &mut self.control {
                links.unheard = 0;
            }
        }
    }

    /// Assigns the role of the coming period at time `now`. A switch to VSC is bumpless:
    /// the voltage loop starts from the present current, and the correction from the value
    /// that puts the droop reference at the present voltage.
    fn set_role(&mut self, now: Instant, role: Role) {
        // An emergency VSC rejoins the secondary control like a CSC switching over.
        let was = match self.control {
            Control::Vsc(_) => Mode::Vsc,
            _ => Mode::Csc,
        };
        self.symbol_current = 0.0;
        self.flagged.clear();
        self.implausible.clear();
        self.role = role;
        self.primary.set_limit(rating(&self.config, role.capacity));
        match role.mode {
            Mode::Csc => {
                // The watchdog judges only the samples of the new role.
                self.control = Control::Csc(Watchdog::new(self.config.primary.period));
                self.drop_transmits();
            }
            Mode::Vsc => {
                self.control = Control::Vsc(Links::default());
                self.secondary.set_share(role.alpha, role.vsc_count);
                if was == Mode::Csc {
                    let (v, i) = self.last;
                    let correction = if self.config.secondary.is_some() {
                        v - self.primary.reference(i, 0.0)
                    } else {
                        0.0
                    };
                    self.secondary.start(v, i, correction, 0.0);
                    self.primary.reset_to(i, v, i, correction);
                    self.next_tick = self.first_tick_after(now);
                }
            }
        }
    }
}

/// The converter's current rating [A]: its capacity at the reference voltage.
fn rating(config: &AgentConfig, capacity: f64) -> f64 {
    capacity / config.v_ref
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{
        Probe, agent_config as config, command, csc_role, transmits, vsc_role as vsc, with_dvsss,
    };

    #[test]
    fn the_outbox_is_first_in_first_out() {
        let (mut outbox, mut reference) = (Outbox::default(), VecDeque::new());
        let mut next = 0u32;
        // Pushes and pops interleaved: 0 to 3 pushes, then 0 to 2 pops, repeatedly.
        for round in 0..200u32 {
            for _ in 0..round % 4 {
                let o = if next % 3 == 0 {
                    Output::Command(f64::from(next))
                } else {
                    Output::Flagged(next)
                };
                outbox.push_back(o.clone());
                reference.push_back(o);
                next += 1;
            }
            if round % 7 == 0 {
                outbox.retain(|o| !matches!(o, Output::Command(_)));
                reference.retain(|o| !matches!(o, Output::Command(_)));
            }
            for _ in 0..round % 3 {
                assert_eq!(outbox.pop_front(), reference.pop_front());
            }
        }
        while let Some(o) = reference.pop_front() {
            assert_eq!(outbox.pop_front(), Some(o));
        }
        assert_eq!(outbox.pop_front(), None);
    }

    #[test]
    fn csc_injects_its_capacity_and_stays_silent() {
        let role = Role {
            mode: Mode::Csc,
            capacity: 1900.0,
            alpha: 0.0,
            vsc_count: 0,
        };
        let mut a = Probe::new(config(3, true), role);
        for _ in 0..300 {
            let out = a.sample(379.0, 5.0);
            assert_eq!(out, [Output::Command(5.0)]);
        }
        assert_eq!(a.poll_timeout(), None);
    }

    #[test]
    fn vsc_gossips_once_per_secondary_period() {
        let mut a = Probe::new(config(1, true), vsc(3000.0, 0.5, 2));
        let mut sent = Vec::new();
        for k in 0..=1000 {
            // 0.1 s of samples at T^pc = 1e-4 s, both ends included.
            let out = a.sample(380.0, 4.0);
            command(&out);
            sent.extend(transmits(&out).into_iter().map(|p| (k, *p)));
        }
        assert_eq!(sent.len(), 10);
        for (n, (k, p)) in sent.iter().enumerate() {
            assert_eq!(*k, 100 * (n + 1), "tick at k·T^sc");
            let Packet::Gossip(g) = p else {
                panic!("a gossip packet, got {p:?}")
            };
            assert_eq!(g.from, 1);
            assert_eq!(g.period, n as u64 + 1);
        }
    }

    #[test]
    fn suspension_holds_the_corrections() {
        let mut a = Probe::new(config(1, true), vsc(3000.0, 1.0, 1));
        for _ in 0..500 {
            a.sample(378.0, 4.0);
        }
        let held = a.corrections();
        assert!(held.0 > 0.0);
        let now = a.now();
        a.agent.suspend_secondary(now, true);
        for _ in 500..1500 {
            let out = a.sample(370.0, 4.0);
            assert!(transmits(&out).is_empty());
        }
        assert_eq!(a.corrections(), held);
        let now = a.now();
        a.agent.suspend_secondary(now, false);
        for _ in 1500..1700 {
            a.sample(370.0, 4.0);
        }
        assert!(a.corrections().0 > held.0);
    }

    #[test]
    fn the_secondary_tick_fires_between_samples() {
        let mut a = Probe::new(config(1, true), vsc(3000.0, 0.5, 2));
        for _ in 0..50 {
            a.sample(380.0, 4.0);
        }
        let tick = Instant::from_secs(0.01);
        assert_eq!(a.timers()[0], (Timer::Secondary, Some(tick)));
        assert_eq!(a.poll_timeout(), Some(tick));
        // Before its time nothing fires.
        a.agent.handle_timeout(Instant::from_secs(0.009));
        assert_eq!(a.agent.poll(), None);
        a.agent.handle_timeout(tick);
        let out: Vec<Output> = std::iter::from_fn(|| a.agent.poll()).collect();
        assert!(
            matches!(&out[..], [Output::Transmit(Packet::Gossip(g))] if g.period == 1),
            "{out:?}"
        );
        assert_eq!(a.poll_timeout(), Some(Instant::from_secs(0.02)));
        // The samples up to the next tick do not gossip again.
        for _ in 50..199 {
            assert!(transmits(&a.sample(380.0, 4.0)).is_empty());
        }
        // A CSC has no deadline.
        let b = Probe::new(config(2, true), csc_role(1000.0));
        assert_eq!(b.poll_timeout(), None);
    }

    #[test]
    fn discovery_s_timers_fire_without_samples() {
        let mut a = Probe::new(with_dvsss(config(3, true)), csc_role(2000.0));
        assert_eq!(a.poll_timeout(), None, "idle before the first period");
        a.input(Input::PeriodStart {
            period: 0,
            capacity: 2000.0,
            draw: 0.5,
        });
        // Hellos every 10 ms from the period's start, discovery until 50 ms.
        assert_eq!(
            a.timers()[1..],
            [
                (Timer::Hello, Some(Instant::ZERO)),
                (Timer::Discovery, Some(Instant::from_secs(0.05)))
            ]
        );
        let mut hellos = 0;
        // Every timer due up to the end of discovery, none after.
        let past = Instant::from_nanos(50_000_001);
        crate::host::timeouts_before(&mut a.agent, past, &mut |_, out| {
            assert!(
                matches!(out, Output::Transmit(Packet::Hello(h)) if h.from == 3),
                "{out:?}"
            );
            hellos += 1;
        });
        // At 0, 10, …, 40 ms: at 50 ms discovery ends first, and the paper protocol's channel
        // sends none. The channel has started, without a sample.
        assert_eq!(hellos, 5);
        assert!(a.in_ptch());
        assert_eq!(a.timers()[2], (Timer::Discovery, None));
        // Samples every T^pc fire the same timers at the same times.
        let mut b = Probe::new(with_dvsss(config(3, true)), csc_role(2000.0));
        b.input(Input::PeriodStart {
            period: 0,
            capacity: 2000.0,
            draw: 0.5,
        });
        let mut sampled = Vec::new();
        while !b.in_ptch() {
            let k = b.n;
            sampled.extend(
                transmits(&b.sample(380.0, 2000.0 / 380.0))
                    .iter()
                    .map(|_| k),
            );
        }
        assert_eq!(sampled, [0, 100, 200, 300, 400]);
        assert_eq!(b.n, 501, "the channel starts at the sample of 50 ms");
    }

    #[test]
    fn switching_to_vsc_is_bumpless() {
        let csc = Role {
            mode: Mode::Csc,
            capacity: 3800.0,
            alpha: 0.0,
            vsc_count: 0,
        };
        for secondary in [false, true] {
            let mut a = Probe::new(config(2, secondary), csc);
            assert_eq!(command(&a.sample(379.2, 10.0)), 10.0);
            a.input(Input::Role(vsc(3800.0, 0.3, 3)));
            let i = command(&a.sample(379.2, 10.0));
            assert!((i - 10.0).abs() < 1e-9, "secondary={secondary}: {i}");
        }
    }

    #[test]
    fn ignores_own_and_unwanted_packets() {
        let mut a = Probe::new(config(1, true), vsc(3000.0, 1.0, 1));
        let own = Packet::Gossip(Gossip {
            from: 1,
            period: 0,
            v_bar: 0.0,
            i_bar_pu: 0.0,
        });
        a.input(Input::Packet(&own));
        for _ in 0..=100 {
            a.sample(380.0, 0.0);
        }
        // With its own zero-voltage packet counted, v̄ would have dropped.
        assert!((a.estimate()[0] - 380.0).abs() < 1e-9);
    }

    /// Two VSCs of 3 and 1 kW with the secondary control on one ideal bus under a 3.8 kW load,
    /// through the contract only ([`crate::testing::one_bus`]): after 2 s the bus is back at
    /// v_ref and the currents share 3 : 1 (the droop alone leaves the bus low and shares
    /// equally, which puts the small one on its limit); then a load step down to 2.85 kW is
    /// shared the same way.
    #[test]
    fn two_vscs_restore_the_voltage_and_share_in_proportion() {
        use crate::testing::one_bus;
        let run = |secondary: bool| {
            let agents = vec![
                Agent::new(config(1, secondary), vsc(3000.0, 0.75, 2), Instant::ZERO).unwrap(),
                Agent::new(config(2, secondary), vsc(1000.0, 0.25, 2), Instant::ZERO).unwrap(),
            ];
            let mut pair = one_bus(agents, 2.2e-3, 380.0 * 380.0 / 3800.0, 380.0, 1e-4);
            pair.run(20_000);
            let before = (pair.plant.v, pair.plant.currents.clone());
            pair.plant.resistance = 380.0 * 380.0 / 2850.0;
            pair.run(20_000);
            let bus = pair.plant;
            assert!(bus.events.is_empty(), "{:?}", bus.events);
            (before, (bus.v, bus.currents))
        };
        let (before, after) = run(true);
        for (v, i) in [before, after] {
            assert!((v - 380.0).abs() < 0.05, "v = {v}");
            assert!((i[0] / i[1] - 3.0).abs() < 0.01, "i = {i:?}");
        }
        // With the droop alone both would take 5 A: the 1 kW one sits on its 2.63 A limit.
        let ((v, i), _) = run(false);
        assert!(v < 379.0, "droop only: v = {v}");
        assert!(
            (i[1] - 1000.0 / 380.0).abs() < 1e-9,
            "droop only: i = {i:?}"
        );
    }

    // The watchdog, at T^pc = 1e-4 s on a 380 V bus.

    const T: f64 = 1e-4;

    /// Feeds samples `k` of `range` at voltage `v(k)` and returns the first sample after which
    /// the agent is a VSC, which must say so ([`Output::TookOver`]); until then it must inject
    /// its capacity.
    fn takeover(a: &mut Probe, range: std::ops::Range<u64>, v: impl Fn(u64) -> f64) -> Option<u64> {
        let i = a.role().capacity / 380.0;
        for k in range {
            assert_eq!(a.n, k, "samples in sequence");
            let out = a.sample(v(k), i);
            let took = out.contains(&Output::TookOver);
            if a.mode() == Mode::Vsc {
                assert!(a.is_emergency() && took, "sample {k}: {out:?}");
                return Some(k);
            }
            assert!(!took, "sample {k}");
            assert_eq!(command(&out), i, "sample {k}");
        }
        None
    }

    /// Seconds since sample `start`.
    fn since(k: u64, start: u64) -> f64 {
        k.saturating_sub(start) as f64 * T
    }

    #[test]
    fn a_switching_transient_inside_the_band_is_not_a_loss() {
        // +2.2 % as after a new set is applied: up in 1 ms, held 2 ms, gone with τ = 1 ms.
        let bump = |k: u64| {
            let t = since(k, 200);
            let x = match t {
                _ if k < 200 => 0.0,
                t if t < 1e-3 => t / 1e-3,
                t if t < 3e-3 => 1.0,
                t => (-(t - 3e-3) / 1e-3).exp(),
            };
            380.0 * (1.0 + 0.022 * x)
        };
        let mut a = Probe::new(config(4, true), csc_role(3000.0));
        assert_eq!(takeover(&mut a, 0..400, bump), None);
        // Also right after the role was (re)assigned, as every agent's is when a set applies.
        a.input(Input::Role(csc_role(3000.0)));
        assert_eq!(takeover(&mut a, 400..600, |k| bump(k - 200)), None);
    }

    #[test]
    fn a_steady_droop_offset_is_not_a_loss() {
        // Droop only, no secondary restoration: the bus sits 5 % low for a second.
        let mut a = Probe::new(config(4, false), csc_role(3000.0));
        assert_eq!(takeover(&mut a, 0..10_000, |_| 0.95 * 380.0), None);
    }

    #[test]
    fn a_vsc_response_outside_the_band_is_not_a_loss() {
        // A droop-only bus 3.5 % low steps 2.5 % further with the droop filter's τ_f = 1 ms,
        // and one 4.4 % low steps 1 % further with τ = 5 ms (a high droop, as in the sim
        // test): outside the band and moving away, but settling a few % off.
        for (from, by, tau) in [(0.035, 0.025, 1e-3), (0.044, 0.01, 5e-3)] {
            let step = |k: u64| {
                let x = if k < 200 {
                    0.0
                } else {
                    1.0 - (-since(k, 200) / tau).exp()
                };
                380.0 * (1.0 - from - by * x)
            };
            let mut a = Probe::new(config(4, false), csc_role(3000.0));
            assert_eq!(takeover(&mut a, 0..1000, step), None, "τ = {tau} s");
        }
    }

    /// The bus after its only VSC tripped at sample 200: CSCs injecting `csc` [W] into a load of
    /// `load` [W] at v_ref on C_DC = 2.2 mF.
    fn no_vsc(csc: f64, load: f64) -> impl Fn(u64) -> f64 {
        let r = 380.0 * 380.0 / load;
        let (end, tau) = (csc / 380.0 * r, r * 2.2e-3);
        move |k| end + (380.0 - end) * (-since(k, 200) / tau).exp()
    }

    #[test]
    fn a_bus_without_vsc_is_taken_over_as_it_leaves_the_band() {
        // 12 kW of CSCs into 9 kW (the sim test of the tripped sole VSC), and 10 kW into the
        // case study's 14.4 kW.
        for (csc, load) in [(12_000.0, 9000.0), (10_000.0, 14_440.0)] {
            let v = no_vsc(csc, load);
            let out = (0..)
                .find(|&k| (v(k) - 380.0).abs() > WATCHDOG_BAND * 380.0)
                .unwrap();
            let mut a = Probe::new(config(4, true), csc_role(6000.0));
            let k = takeover(&mut a, 0..1000, &v).expect("a takeover");
            assert!(
                k >= out,
                "{csc} W into {load} W: at {k}, before leaving the band at {out}"
            );
            assert!(
                since(k, out) <= 1e-9 || since(k, 200) <= WATCHDOG_TIME + 1e-9,
                "{csc} W into {load} W: at {k}, out of the band at {out}"
            );
        }
    }

    #[test]
    fn far_off_is_taken_over_whatever_the_trend() {
        // A drift of 0.1 V/ms, too slow for the trend, reaches −10 % at sample 3800.
        let mut a = Probe::new(config(4, true), csc_role(3000.0));
        let k = takeover(&mut a, 0..10_000, |k| 380.0 - 0.01 * k as f64).unwrap();
        let persistence = (WATCHDOG_TIME / T).round() as u64;
        assert_eq!(k, 3801 + persistence);
        // A dead bus, as a joiner finds it after every DER tripped.
        let mut a = Probe::new(config(4, true), csc_role(3000.0));
        let k = takeover(&mut a, 0..1000, |_| 0.0).unwrap();
        assert_eq!(k, persistence);
    }

    #[test]
    fn a_fixed_csc_is_never_taken_over() {
        let fixed = AgentConfig {
            fixed: Some(Mode::Csc),
            ..config(4, true)
        };
        let mut a = Probe::new(fixed, csc_role(6000.0));
        assert_eq!(takeover(&mut a, 0..2000, no_vsc(12_000.0, 9000.0)), None);
        assert_eq!(takeover(&mut a, 2000..4000, |_| 0.0), None);
    }
}
