//! Driving an agent through its contract: what every host does at each instant it wakes the
//! agent — the simulator's world (and through it the FMU), the tests' buses.
//!
//! A host wakes the agent at its own instants (a sample every T^pc, a packet's arrival) and at
//! the agent's deadlines. [`drive`] does both in order: every timer due *before* the host's
//! instant fires at its own deadline ([`Agent::poll_timeout`], [`Agent::handle_timeout`]),
//! then the input is handled at the host's instant, and every output is handed on with the
//! instant it came out at. A deadline that falls on the host's instant is the input's: a
//! sample fires the timers due at its time itself, after taking its measurement.

use crate::agent::{Agent, Input, Output};
use crate::time::Instant;

/// Fires `agent`'s timers due before `now`, hands it `input` at `now`, and gives every output
/// to `on` with the instant it came out at, in order.
#[inline(always)]
pub fn drive(
    agent: &mut Agent,
    now: Instant,
    input: Input<'_>,
    mut on: impl FnMut(Instant, Output),
) {
    timeouts_before(agent, now, &mut on);
    agent.handle(now, input);
    while let Some(out) = agent.poll() {
        on(now, out);
    }
}

/// Fires, each at its deadline, every timer of `agent` due before `now`, and gives their
/// outputs to `on`.
#[inline(always)]
pub fn timeouts_before(agent: &mut Agent, now: Instant, on: &mut impl FnMut(Instant, Output)) {
    if agent.poll_timeout().is_some_and(|at| at < now) {
        fire_before(agent, now, &mut |at, agent: &mut Agent| {
            while let Some(out) = agent.poll() {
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
/// T^pc finds every deadline on a sample, and never gets here): `after(at, agent)` after each
/// timer's firing.
#[cold]
#[inline(never)]
fn fire_before(agent: &mut Agent, now: Instant, after: &mut dyn FnMut(Instant, &mut Agent)) {
    let mut last = None;
    while let Some(at) = agent.poll_timeout().filter(|&at| at < now) {
        // Every timer moves its deadline on when it fires; one that did not would fire
        // forever here.
        debug_assert!(last < Some(at), "a timer did not move on from {at:?}");
        if last >= Some(at) {
            break;
        }
        last = Some(at);
        agent.handle_timeout(at);
        after(at, agent);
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
