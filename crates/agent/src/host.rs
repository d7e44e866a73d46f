//! Driving controllers through their contract: what every host does at each instant it wakes
//! one, and [`Pair`], the hosts' shape in one type (a virtual clock, endpoints on a plant, a
//! wire between them, in the style of quinn-proto's test `Pair`).
//!
//! A host wakes an endpoint at its own instants (a sample every T^pc, a packet's arrival) and
//! at the endpoint's deadlines. [`drive`] does both in order: every timer due *before* the
//! host's instant fires at its own deadline ([`Endpoint::poll_timeout`],
//! [`Endpoint::handle_timeout`]), then the input is handled at the host's instant, and every
//! output is handed on with the instant it came out at. A deadline that falls on the host's
//! instant is the input's: a sample fires the timers due at its time itself, after taking its
//! measurement.
//!
//! [`Pair::step`] is one sample instant of every endpoint, the shape of the simulator's step:
//! each endpoint in turn is driven with its sample (the [`Plant`] measures it and acts on its
//! outputs), the packets of the instant then reach every other endpoint the wire connects, and
//! the plant advances to the next sample. The simulator's world does the same with the
//! channel and the grid as its wire and plant, firing the timers through
//! [`fire_timeouts_before`].

use crate::agent::{Agent, Input, Output};
use crate::packet::Packet;
use crate::time::{Instant, Span};

/// A sans-IO state machine as its host sees it: inputs at the host's instants, deadlines, and
/// outputs queued until polled. [`Agent`] is the one every host runs; the agent's own tests
/// drive parts of it ([`crate::dvsss::Dvsss`]) the same way.
pub trait Endpoint {
    /// What the host hands it (a sample, a packet, a tertiary event).
    type Input<'a>;
    /// What it queues for the host.
    type Output;
    /// What crosses the wire between endpoints.
    type Packet;

    /// Takes `input` at `now`; its outputs wait for [`Endpoint::poll`].
    fn handle(&mut self, now: Instant, input: Self::Input<'_>);
    /// The earliest deadline: call [`Endpoint::handle_timeout`] then, unless an input comes
    /// first.
    fn poll_timeout(&self) -> Option<Instant>;
    /// Fires every timer due at `now`.
    fn handle_timeout(&mut self, now: Instant);
    /// The next queued output.
    fn poll(&mut self) -> Option<Self::Output>;
    /// The packet `out` sends, or `out` itself if it sends none.
    fn transmit(out: Self::Output) -> Result<Self::Packet, Self::Output>;
    /// `packet`, delivered by the wire at `now`.
    fn receive(&mut self, now: Instant, packet: &Self::Packet);
}

impl Endpoint for Agent {
    type Input<'a> = Input<'a>;
    type Output = Output;
    type Packet = Packet;

    #[inline(always)]
    fn handle(&mut self, now: Instant, input: Input<'_>) {
        Agent::handle(self, now, input);
    }

    #[inline(always)]
    fn poll_timeout(&self) -> Option<Instant> {
        Agent::poll_timeout(self)
    }

    #[inline(always)]
    fn handle_timeout(&mut self, now: Instant) {
        Agent::handle_timeout(self, now);
    }

    #[inline(always)]
    fn poll(&mut self) -> Option<Output> {
        Agent::poll(self)
    }

    #[inline(always)]
    fn transmit(out: Output) -> Result<Packet, Output> {
        match out {
            Output::Transmit(p) => Ok(p),
            other => Err(other),
        }
    }

    #[inline(always)]
    fn receive(&mut self, now: Instant, packet: &Packet) {
        Agent::handle(self, now, Input::Packet(packet));
    }
}

/// Fires `endpoint`'s timers due before `now`, hands it `input` at `now`, and gives every
/// output to `on` with the instant it came out at, in order.
#[inline(always)]
pub fn drive<E: Endpoint>(
    endpoint: &mut E,
    now: Instant,
    input: E::Input<'_>,
    mut on: impl FnMut(Instant, E::Output),
) {
    timeouts_before(endpoint, now, &mut on);
    endpoint.handle(now, input);
    while let Some(out) = endpoint.poll() {
        on(now, out);
    }
}

/// Fires, each at its deadline, every timer of `endpoint` due before `now`, and gives their
/// outputs to `on`.
#[inline(always)]
pub fn timeouts_before<E: Endpoint>(
    endpoint: &mut E,
    now: Instant,
    on: &mut impl FnMut(Instant, E::Output),
) {
    if endpoint.poll_timeout().is_some_and(|at| at < now) {
        fire_before(endpoint, now, &mut |at, endpoint: &mut E| {
            while let Some(out) = endpoint.poll() {
                on(at, out);
            }
        });
    }
}

/// Fires, each at its deadline, every timer of `agent` due before `now`, leaving their
/// outputs queued: for a host that handles every output at its own instant anyway (the
/// simulator's world, which polls after the sample that follows).
#[inline(always)]
pub fn fire_timeouts_before(agent: &mut Agent, now: Instant) {
    if agent.poll_timeout().is_some_and(|at| at < now) {
        fire_before(agent, now, &mut |_, _| {});
    }
}

/// The loop of [`timeouts_before`], out of the host's hot path (a host that samples every
/// T^pc finds every deadline on a sample, and never gets here): `after(at, endpoint)` after
/// each timer's firing.
#[cold]
#[inline(never)]
fn fire_before<E: Endpoint>(
    endpoint: &mut E,
    now: Instant,
    after: &mut dyn FnMut(Instant, &mut E),
) {
    let mut last = None;
    while let Some(at) = endpoint.poll_timeout().filter(|&at| at < now) {
        // Every timer moves its deadline on when it fires; one that did not would fire
        // forever here.
        debug_assert!(last < Some(at), "a timer did not move on from {at:?}");
        if last >= Some(at) {
            break;
        }
        last = Some(at);
        endpoint.handle_timeout(at);
        after(at, endpoint);
    }
}

/// What the endpoints of a [`Pair`] sit on: what each one measures, what it acts on, which
/// packets reach whom, and how it moves between samples.
pub trait Plant<E: Endpoint> {
    /// Endpoint `u`'s sample at `now` (its measurement), taken before it acts.
    fn sample(&mut self, u: usize, now: Instant) -> E::Input<'static>;
    /// Endpoint `u`'s output `out` at `at` that sends no packet.
    fn output(&mut self, u: usize, at: Instant, out: E::Output);
    /// Whether a packet of endpoint `from` reaches endpoint `to` (`to ≠ from`): every
    /// packet reaches everyone unless the plant says otherwise.
    fn reaches(&self, _from: usize, _to: usize) -> bool {
        true
    }
    /// The plant moves on from the sample at `now` to the next one, `h` later, under what the
    /// endpoints commanded.
    fn advance(&mut self, endpoints: &[E], now: Instant, h: Span);
}

/// Endpoints on a [`Plant`] sampled together every `h` on a virtual clock, with a lossless
/// wire that delivers each packet at the sample it is sent (the shape of the simulator's
/// step; quinn-proto's test `Pair`, for controllers).
pub struct Pair<E: Endpoint, P> {
    pub endpoints: Vec<E>,
    pub plant: P,
    /// t, the virtual clock: the next sample's instant.
    pub now: Instant,
    /// h, the sampling period.
    pub h: Span,
    /// The packets of the present sample, with their sender's index.
    wire: Vec<(usize, E::Packet)>,
}

impl<E: Endpoint, P: Plant<E>> Pair<E, P> {
    /// `endpoints` on `plant`, sampled every `h` from the origin.
    pub fn new(endpoints: Vec<E>, plant: P, h: Span) -> Self {
        Pair {
            endpoints,
            plant,
            now: Instant::ZERO,
            h,
            wire: Vec::new(),
        }
    }

    /// One sample at `now`: every endpoint in turn is [`drive`]n with its sample, its packets
    /// go on the wire and its other outputs to the plant; then every packet reaches the
    /// endpoints the plant lets it, the plant advances by `h`, and so does the clock.
    pub fn step(&mut self) {
        let now = self.now;
        let (plant, wire) = (&mut self.plant, &mut self.wire);
        for (u, e) in self.endpoints.iter_mut().enumerate() {
            let sample = plant.sample(u, now);
            drive(e, now, sample, |at, out| match E::transmit(out) {
                Ok(p) => wire.push((u, p)),
                Err(out) => plant.output(u, at, out),
            });
        }
        for (from, p) in wire.drain(..) {
            for (to, e) in self.endpoints.iter_mut().enumerate() {
                if to != from && plant.reaches(from, to) {
                    e.receive(now, &p);
                }
            }
        }
        plant.advance(&self.endpoints, now, self.h);
        self.now = now + self.h;
    }

    /// `steps` samples.
    pub fn run(&mut self, steps: u64) {
        for _ in 0..steps {
            self.step();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Packet;
    use crate::testing::{agent_config, vsc_role};

    /// A VSC gossips every T^sc = 10 ms; a host that wakes it every 25 ms only (no sample in
    /// between) still sees every tick's gossip, each at its own deadline.
    #[test]
    fn timers_between_the_host_s_instants_fire_at_their_deadlines() {
        let mut agent = Agent::new(
            agent_config(1, true),
            vsc_role(3000.0, 1.0, 1),
            Instant::ZERO,
        )
        .unwrap();
        let mut gossip = Vec::new();
        let mut commands = Vec::new();
        for k in 1..=4u64 {
            let now = Instant::from_nanos(k * 25_000_000);
            drive(
                &mut agent,
                now,
                Input::Sample { v: 380.0, i: 5.0 },
                |at, out| match out {
                    Output::Transmit(Packet::Gossip(g)) => gossip.push((at, g.period)),
                    Output::Command(_) => commands.push(at),
                    other => panic!("unexpected {other:?}"),
                },
            );
        }
        let ms = |x: u64| Instant::from_nanos(x * 1_000_000);
        // Tick k falls at k·T^sc and carries period k.
        let ticks: Vec<(Instant, u64)> = (1..=10).map(|k| (ms(10 * k), k)).collect();
        assert_eq!(gossip, ticks);
        assert_eq!(commands, [ms(25), ms(50), ms(75), ms(100)]);
    }

    /// A host that samples every T^pc finds every deadline on a sample: `drive` then fires no
    /// timer itself and the agent behaves as if only handed samples.
    #[test]
    fn a_host_sampling_every_primary_period_fires_no_timer_itself() {
        let new = || {
            Agent::new(
                agent_config(1, true),
                vsc_role(3000.0, 1.0, 1),
                Instant::ZERO,
            )
        };
        let (mut driven, mut sampled) = (new().unwrap(), new().unwrap());
        for n in 1..=2_000u64 {
            let now = Instant::from_nanos(n * 100_000);
            let input = Input::Sample {
                v: 379.0 + (n % 7) as f64 * 0.1,
                i: 5.0,
            };
            let mut a = Vec::new();
            drive(&mut driven, now, input, |at, out| {
                assert_eq!(at, now, "a timer fired before the sample");
                a.push(out);
            });
            sampled.handle(now, input);
            let b: Vec<Output> = std::iter::from_fn(|| sampled.poll()).collect();
            assert_eq!(a, b, "sample {n}");
        }
    }

    /// An endpoint with one timer every `tick` from the origin: at each it queues the
    /// packet (its id, the deadline) and the output `Tick(deadline)`; a sample queues
    /// `Sampled(now)`; it keeps what reaches it.
    struct Ticker {
        id: u8,
        tick: u64,
        next: u64,
        queue: std::collections::VecDeque<Event>,
        heard: Vec<(Instant, (u8, Instant))>,
    }

    #[derive(Debug, PartialEq)]
    enum Event {
        Tick(Instant),
        Sampled(Instant),
        Send(u8, Instant),
    }

    impl Endpoint for Ticker {
        type Input<'a> = ();
        type Output = Event;
        type Packet = (u8, Instant);

        fn handle(&mut self, now: Instant, (): ()) {
            if self.poll_timeout() == Some(now) {
                self.handle_timeout(now);
            }
            self.queue.push_back(Event::Sampled(now));
        }
        fn poll_timeout(&self) -> Option<Instant> {
            Some(Instant::from_nanos(self.next * self.tick))
        }
        fn handle_timeout(&mut self, now: Instant) {
            let due = Instant::from_nanos(self.next * self.tick);
            assert_eq!(now, due, "a timer fired off its deadline");
            self.next += 1;
            self.queue.push_back(Event::Tick(due));
            self.queue.push_back(Event::Send(self.id, due));
        }
        fn poll(&mut self) -> Option<Event> {
            self.queue.pop_front()
        }
        fn transmit(out: Event) -> Result<(u8, Instant), Event> {
            match out {
                Event::Send(id, at) => Ok((id, at)),
                other => Err(other),
            }
        }
        fn receive(&mut self, now: Instant, packet: &(u8, Instant)) {
            self.heard.push((now, *packet));
        }
    }

    /// What the tickers' plant saw: each output with its endpoint and instant, and the
    /// instants it advanced from.
    #[derive(Default)]
    struct Log {
        outputs: Vec<(usize, Instant, Event)>,
        advanced: Vec<(Instant, Span)>,
    }

    impl Plant<Ticker> for Log {
        fn sample(&mut self, _: usize, _: Instant) {}
        fn output(&mut self, u: usize, at: Instant, out: Event) {
            self.outputs.push((u, at, out));
        }
        // Endpoint 2 hears no one and no one hears it.
        fn reaches(&self, from: usize, to: usize) -> bool {
            from != 2 && to != 2
        }
        fn advance(&mut self, _: &[Ticker], now: Instant, h: Span) {
            self.advanced.push((now, h));
        }
    }

    /// Three endpoints ticking every 10, 15 and 10 ms, sampled every 25 ms: each one's
    /// deadlines between samples fire in order at their own instants, its outputs reach the
    /// plant with those instants and before the sample's, and its packets reach the others
    /// the wire connects at the sample they come out with, never their sender.
    #[test]
    fn the_pair_fires_deadlines_in_order_and_delivers_outputs() {
        let ms = |x: u64| Instant::from_nanos(x * 1_000_000);
        let ticker = |id: u8, tick_ms: u64| Ticker {
            id,
            tick: tick_ms * 1_000_000,
            next: 1,
            queue: Default::default(),
            heard: Vec::new(),
        };
        let h = Span::from_nanos(25_000_000);
        let endpoints = vec![ticker(0, 10), ticker(1, 15), ticker(2, 10)];
        let mut pair = Pair::new(endpoints, Log::default(), h);
        pair.run(3);
        assert_eq!(pair.now, ms(75));
        assert_eq!(pair.plant.advanced, [(ms(0), h), (ms(25), h), (ms(50), h)]);
        // Endpoint u's outputs as the plant saw them: `S25` its sample at 25 ms, `T30` its
        // timer's at 30 ms; each with the instant it names.
        let of = |u: usize| -> String {
            let log = pair.plant.outputs.iter().filter(|(w, ..)| *w == u);
            let words: Vec<String> = log
                .map(|(_, at, e)| {
                    let (word, due) = match e {
                        Event::Tick(due) => ('T', due),
                        Event::Sampled(due) => ('S', due),
                        Event::Send(..) => unreachable!("a packet went to the plant"),
                    };
                    assert_eq!(at, due);
                    format!("{word}{}", due.nanos() / 1_000_000)
                })
                .collect();
            words.join(" ")
        };
        assert_eq!(of(0), "S0 T10 T20 S25 T30 T40 T50 S50");
        assert_eq!(of(1), "S0 T15 S25 T30 T45 S50");
        let heard = |u: usize| pair.endpoints[u].heard.clone();
        let from =
            |id: u8, at: u64, sent: Vec<u64>| sent.into_iter().map(move |s| (ms(at), (id, ms(s))));
        let zero: Vec<_> = from(1, 25, vec![15])
            .chain(from(1, 50, vec![30, 45]))
            .collect();
        assert_eq!(heard(0), zero);
        let one: Vec<_> = from(0, 25, vec![10, 20])
            .chain(from(0, 50, vec![30, 40, 50]))
            .collect();
        assert_eq!(heard(1), one);
        assert!(heard(2).is_empty());
        assert_eq!(
            pair.endpoints[2].next, 6,
            "endpoint 2's timers fired all the same"
        );
    }

    /// The deadline the agent keeps after every input is the minimum of its timer table,
    /// through discovery, the channel and the decision (a DVSSS agent sampling a bus at
    /// v_ref).
    #[test]
    fn the_kept_deadline_is_the_timer_table_s_minimum() {
        use crate::testing::with_dvsss;
        let table = |a: &Agent| a.timers().into_iter().filter_map(|(_, at)| at).min();
        let mut a = Agent::new(
            with_dvsss(agent_config(3, true)),
            vsc_role(2000.0, 0.5, 2),
            Instant::ZERO,
        )
        .unwrap();
        assert_eq!(a.poll_timeout(), table(&a));
        a.handle(
            Instant::ZERO,
            Input::PeriodStart {
                period: 0,
                capacity: 2000.0,
                draw: 0.5,
            },
        );
        assert_eq!(a.poll_timeout(), table(&a));
        let mut seen = std::collections::BTreeSet::new();
        for n in 1..=200_000u64 {
            let now = Instant::from_nanos(n * 100_000);
            drive(&mut a, now, Input::Sample { v: 380.0, i: 5.0 }, |_, _| {});
            assert_eq!(a.poll_timeout(), table(&a), "after the sample at {now:?}");
            seen.insert(a.timers().map(|(_, at)| at.is_some()));
        }
        // The run went through states with different timers set.
        assert!(seen.len() >= 3, "{seen:?}");
    }
}
