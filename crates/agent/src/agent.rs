//! The per-DER controller as one sans-IO state machine.
//!
//! The caller owns the clock and the IO: every primary period it feeds the measured output
//! voltage and current ([`Agent::handle_sample`]) and applies the current command
//! ([`Agent::poll_command`]); it carries the packets of [`Agent::poll_transmit`] over its
//! wireless network and hands received ones to [`Agent::handle_packet`]; at the tertiary
//! level it assigns the role ([`Agent::set_role`]).

use crate::dvsss::{Dvsss, Outcome, Step};
use crate::packet::{Gossip, Hello, Packet};
use crate::primary::Primary;
use crate::secondary::{Secondary, SecondaryGains};

/// A CSC takes over the voltage when the bus leaves ±2 % of v_ref ...
pub const WATCHDOG_BAND: f64 = 0.02;
/// ... for this many consecutive primary samples (0.5 ms at T^pc = 1e-4 s).
pub const WATCHDOG_SAMPLES: u32 = 5;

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

/// Fixed parameters of one DER's controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentConfig {
    /// DER id.
    pub id: u32,
    /// v_ref, reference voltage [V].
    pub v_ref: f64,
    /// r_u, droop resistance [Ω].
    pub droop: f64,
    /// T^pc, primary period [s].
    pub primary_period: f64,
    /// K^pc_p [A/V].
    pub kp_primary: f64,
    /// K^pc_i [A/(V·s)].
    pub ki_primary: f64,
    /// τ_f, time constant of the filter on the current in the droop term [s].
    pub current_filter: f64,
    /// The secondary control, or `None` for droop only.
    pub secondary: Option<SecondaryGains>,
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
    command: f64,
    fresh: bool,
    /// At most a gossip and a hello per sample.
    outbox: [Option<Packet>; 2],
    /// Index k of the next secondary tick, at k·T^sc.
    next_tick: u64,
    suspended: bool,
    /// The tertiary timeline, when the agent selects its own mode (dynamic policy).
    dvsss: Option<Box<Dvsss>>,
    /// Consecutive CSC samples outside the watchdog band.
    watch: u32,
    /// A CSC that took over the voltage on its own (see [`WATCHDOG_BAND`]).
    emergency: bool,
    /// A DVSSS decision was taken since the last [`Agent::take_decision`].
    decided: bool,
}

impl Agent {
    /// A controller that starts at time `now` [s] in `role`, assuming output voltage v_ref and
    /// zero current until the first sample.
    pub fn new(config: AgentConfig, role: Role, now: f64) -> Agent {
        let limit = rating(&config, role.capacity);
        let gains = config.secondary.unwrap_or(SecondaryGains {
            kp_v: 0.0,
            ki_v: 0.0,
            kp_i: 0.0,
            ki_i: 0.0,
            period: 1.0,
            limit: 0.0,
        });
        let mut agent = Agent {
            primary: Primary::new(
                config.v_ref,
                config.droop,
                config.kp_primary,
                config.ki_primary,
                config.primary_period,
                limit,
                config.current_filter,
            ),
            secondary: Secondary::new(config.v_ref, &gains),
            last: (config.v_ref, 0.0),
            command: 0.0,
            fresh: false,
            outbox: [None, None],
            next_tick: 0,
            suspended: false,
            dvsss: None,
            watch: 0,
            emergency: false,
            decided: false,
            role,
            config,
        };
        agent.next_tick = agent.first_tick_after(now);
        if role.mode == Mode::Vsc {
            agent.secondary.set_share(role.alpha, role.vsc_count);
            agent.secondary.start(config.v_ref, 0.0, 0.0, 0.0);
        }
        agent
    }

    /// Starts from a steady state: output voltage `v` [V] and current `i` [A] with zero
    /// secondary corrections, so that the first commands continue the present current.
    pub fn prime(&mut self, v: f64, i: f64) {
        self.last = (v, i);
        if self.role.mode == Mode::Vsc {
            self.primary.reset_to(i, v, i, 0.0);
            self.secondary.start(v, i, 0.0, 0.0);
        }
    }

    pub fn id(&self) -> u32 {
        self.config.id
    }

    pub fn mode(&self) -> Mode {
        self.role.mode
    }

    pub fn role(&self) -> Role {
        self.role
    }

    pub fn config(&self) -> &AgentConfig {
        &self.config
    }

    /// Hands the agent its tertiary timeline: from then on it selects its own mode at the
    /// end of every power-talk channel (dynamic policy).
    pub fn enable_dvsss(&mut self, dvsss: Dvsss) {
        self.dvsss = Some(Box::new(dvsss));
    }

    /// Starts tertiary period `period` at `now` [s] with this DER's capacity P_{u,M} [W] and,
    /// for the DVSSS back-off counter, a uniform draw in [0, 1) from the caller.
    pub fn start_period(&mut self, now: f64, period: u64, capacity: f64, draw: f64) {
        self.role.capacity = capacity;
        self.primary.set_limit(rating(&self.config, capacity));
        if let Some(d) = self.dvsss.as_mut() {
            if self.role.mode == Mode::Vsc
                && let Some(alpha) = d.updated_alpha(capacity)
            {
                self.role.alpha = alpha;
                self.secondary.set_share(alpha, self.role.vsc_count);
            }
            d.start_period(now, period, capacity, draw);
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

    /// Did this CSC take over the voltage on its own?
    pub fn is_emergency(&self) -> bool {
        self.emergency
    }

    /// (δx^v, δx^i) [V]; zero in CSC mode, in an emergency takeover and without secondary
    /// control.
    pub fn corrections(&self) -> (f64, f64) {
        match (self.role.mode, self.config.secondary) {
            (Mode::Vsc, Some(_)) if !self.emergency => self.secondary.corrections(),
            _ => (0.0, 0.0),
        }
    }

    fn gossiping(&self) -> bool {
        self.role.mode == Mode::Vsc
            && self.config.secondary.is_some()
            && !self.suspended
            && !self.emergency
    }

    fn push(&mut self, packet: Packet) {
        if let Some(slot) = self.outbox.iter_mut().find(|s| s.is_none()) {
            *slot = Some(packet);
        }
    }

    /// The consensus state a_u = [v̄_u, ī_u/α_u].
    pub fn estimate(&self) -> [f64; 2] {
        self.secondary.estimate()
    }

    fn secondary_period(&self) -> Option<f64> {
        self.config.secondary.map(|g| g.period)
    }

    fn first_tick_after(&self, now: f64) -> u64 {
        match self.secondary_period() {
            // Ticks are compared with half a primary period of slack (see handle_sample).
            Some(t) => ((now + 0.5 * self.config.primary_period) / t).floor() as u64 + 1,
            None => u64::MAX,
        }
    }

    /// The time of the next secondary tick [s], when one is due in the present mode.
    pub fn poll_timeout(&self) -> Option<f64> {
        let t = self.secondary_period()?;
        self.gossiping().then_some(self.next_tick as f64 * t)
    }

    /// One primary period: the measured output voltage `v` [V] and current `i` [A] (positive
    /// when injecting) at time `now` [s]. Runs the secondary step when its tick is due.
    #[inline]
    pub fn handle_sample(&mut self, now: f64, v: f64, i: f64) {
        self.last = (v, i);
        let mut deviation = 0.0;
        if self.dvsss.is_some() {
            deviation = self.tertiary(now, v);
        }
        if self.role.mode == Mode::Csc {
            self.watchdog(now, v, i);
        }
        self.command = match self.role.mode {
            // Power talk from a CSC: the current step equivalent to a reference step a^pt
            // behind its droop resistance.
            Mode::Csc => self.role.capacity / self.config.v_ref + deviation / self.config.droop,
            Mode::Vsc => {
                if let Some(period) = self.secondary_period() {
                    let tick = self.next_tick as f64 * period;
                    let gossiping = self.gossiping();
                    if gossiping {
                        self.secondary.accumulate(v, i);
                    }
                    if now + 0.5 * self.config.primary_period >= tick {
                        self.next_tick += 1;
                        if gossiping {
                            let a = self.secondary.step();
                            self.push(Packet::Gossip(Gossip {
                                from: self.config.id,
                                period: self.next_tick - 1,
                                v_bar: a[0],
                                i_bar_pu: a[1],
                            }));
                        }
                    }
                }
                let correction = self.corrections();
                let command = self
                    .primary
                    .command(v, i, correction.0 + correction.1 + deviation);
                // A converter on its current limit cannot follow a reference step: it signals
                // with the equivalent current step instead, beyond the limit by at most a^pt/r_u.
                if deviation != 0.0 && self.primary.saturated() {
                    command + deviation / self.config.droop
                } else {
                    command
                }
            }
        };
        self.fresh = true;
    }

    /// The DVSSS timeline at one sample; returns the power-talk deviation [V].
    fn tertiary(&mut self, now: f64, v: f64) -> f64 {
        let Some(d) = self.dvsss.as_mut() else {
            return 0.0;
        };
        let step = d.handle_sample(now, v);
        let hello = d.poll_hello(now).then_some(d.period());
        match step {
            Step::None => {}
            Step::Suspend => self.suspend_secondary(now, true),
            Step::Done => self.apply_outcome(now),
        }
        if let Some(period) = hello {
            let from = self.config.id;
            self.push(Packet::Hello(Hello { from, period }));
        }
        self.dvsss.as_ref().map_or(0.0, |d| d.deviation(now))
    }

    fn apply_outcome(&mut self, now: f64) {
        let Some(o) = self.outcome() else {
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
        self.decided = true;
    }

    /// Whether the agent took a DVSSS decision since the last call (then see [`Agent::outcome`]).
    #[inline]
    pub fn take_decision(&mut self) -> bool {
        std::mem::take(&mut self.decided)
    }

    /// A CSC that sees the bus leave the band (no VSC left, e.g. after a trip) becomes a VSC
    /// on plain droop until the next selection.
    fn watchdog(&mut self, now: f64, v: f64, i: f64) {
        if (v - self.config.v_ref).abs() <= WATCHDOG_BAND * self.config.v_ref {
            self.watch = 0;
            return;
        }
        self.watch += 1;
        if self.watch < WATCHDOG_SAMPLES {
            return;
        }
        self.watch = 0;
        self.emergency = true;
        self.role.mode = Mode::Vsc;
        self.primary.reset_to(i, v, i, 0.0);
        self.next_tick = self.first_tick_after(now);
    }

    /// The converter's current command [A] computed from the latest sample, once per sample.
    #[inline]
    pub fn poll_command(&mut self) -> Option<f64> {
        std::mem::take(&mut self.fresh).then_some(self.command)
    }

    /// A packet to broadcast on the wireless network, if one is pending; call until `None`.
    pub fn poll_transmit(&mut self) -> Option<Packet> {
        self.outbox.iter_mut().find_map(Option::take)
    }

    /// A packet received from the wireless network at time `now` [s].
    pub fn handle_packet(&mut self, now: f64, packet: &Packet) {
        if packet.from() == self.config.id {
            return;
        }
        match packet {
            Packet::Gossip(g) if self.gossiping() => self.secondary.receive(g.v_bar, g.i_bar_pu),
            Packet::Gossip(_) => {}
            Packet::Hello(h) => {
                if let Some(d) = self.dvsss.as_mut() {
                    d.handle_hello(now, h.from);
                }
            }
        }
    }

    /// Holds the secondary corrections and stops gossiping (`true`), or resumes (`false`);
    /// used while the power-talk channel deviates the bus voltage.
    pub fn suspend_secondary(&mut self, now: f64, suspend: bool) {
        if suspend == self.suspended {
            return;
        }
        self.suspended = suspend;
        self.outbox = [None, None];
        if !suspend {
            self.secondary.discard_period();
            self.next_tick = self.first_tick_after(now);
        }
    }

    /// Assigns the role of the coming period at time `now` [s]. A switch to VSC is bumpless:
    /// the voltage loop starts from the present current, and the correction from the value
    /// that puts the droop reference at the present voltage.
    pub fn set_role(&mut self, now: f64, role: Role) {
        let was = if self.emergency {
            // An emergency VSC rejoins the secondary control like a CSC switching over.
            Mode::Csc
        } else {
            self.role.mode
        };
        self.emergency = false;
        self.watch = 0;
        self.role = role;
        self.primary.set_limit(rating(&self.config, role.capacity));
        match role.mode {
            Mode::Csc => {
                self.outbox = [None, None];
            }
            Mode::Vsc => {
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

    fn config(id: u32, secondary: bool) -> AgentConfig {
        AgentConfig {
            id,
            v_ref: 380.0,
            droop: 0.385,
            primary_period: 1e-4,
            kp_primary: 3.0,
            ki_primary: 170.0,
            current_filter: 1e-3,
            secondary: secondary.then_some(SecondaryGains {
                kp_v: 0.1,
                ki_v: 20.0,
                kp_i: 0.1,
                ki_i: 20.0,
                period: 1e-2,
                limit: 20.0,
            }),
        }
    }

    fn vsc(capacity: f64, alpha: f64, n: usize) -> Role {
        Role {
            mode: Mode::Vsc,
            capacity,
            alpha,
            vsc_count: n,
        }
    }

    #[test]
    fn csc_injects_its_capacity_and_stays_silent() {
        let role = Role {
            mode: Mode::Csc,
            capacity: 1900.0,
            alpha: 0.0,
            vsc_count: 0,
        };
        let mut a = Agent::new(config(3, true), role, 0.0);
        for k in 0..300 {
            a.handle_sample(k as f64 * 1e-4, 379.0, 5.0);
            assert_eq!(a.poll_command(), Some(5.0));
            assert_eq!(a.poll_transmit(), None);
        }
        assert_eq!(a.poll_timeout(), None);
    }

    #[test]
    fn vsc_gossips_once_per_secondary_period() {
        let mut a = Agent::new(config(1, true), vsc(3000.0, 0.5, 2), 0.0);
        let mut sent = Vec::new();
        for k in 0..=1000 {
            // 0.1 s of samples at T^pc = 1e-4 s, both ends included.
            a.handle_sample(k as f64 * 1e-4, 380.0, 4.0);
            assert!(a.poll_command().is_some());
            assert_eq!(a.poll_command(), None, "one command per sample");
            if let Some(p) = a.poll_transmit() {
                sent.push((k, p));
            }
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
        let mut a = Agent::new(config(1, true), vsc(3000.0, 1.0, 1), 0.0);
        for k in 0..500 {
            a.handle_sample(k as f64 * 1e-4, 378.0, 4.0);
        }
        let held = a.corrections();
        assert!(held.0 > 0.0);
        a.suspend_secondary(0.05, true);
        for k in 500..1500 {
            a.handle_sample(k as f64 * 1e-4, 370.0, 4.0);
            assert_eq!(a.poll_transmit(), None);
        }
        assert_eq!(a.corrections(), held);
        a.suspend_secondary(0.15, false);
        for k in 1500..1700 {
            a.handle_sample(k as f64 * 1e-4, 370.0, 4.0);
        }
        assert!(a.corrections().0 > held.0);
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
            let mut a = Agent::new(config(2, secondary), csc, 0.0);
            a.handle_sample(0.0, 379.2, 10.0);
            assert_eq!(a.poll_command(), Some(10.0));
            a.set_role(1e-4, vsc(3800.0, 0.3, 3));
            a.handle_sample(1e-4, 379.2, 10.0);
            let i = a.poll_command().unwrap();
            assert!((i - 10.0).abs() < 1e-9, "secondary={secondary}: {i}");
        }
    }

    #[test]
    fn ignores_own_and_unwanted_packets() {
        let mut a = Agent::new(config(1, true), vsc(3000.0, 1.0, 1), 0.0);
        let own = Packet::Gossip(Gossip {
            from: 1,
            period: 0,
            v_bar: 0.0,
            i_bar_pu: 0.0,
        });
        a.handle_packet(0.0, &own);
        for k in 0..=100 {
            a.handle_sample(k as f64 * 1e-4, 380.0, 0.0);
        }
        // With its own zero-voltage packet counted, v̄ would have dropped.
        assert!((a.estimate()[0] - 380.0).abs() < 1e-9);
    }
}
