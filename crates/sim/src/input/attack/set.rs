//! The attacks of a run, as the world asks them: who is jammed and until when, what the
//! radios overhear and inject, what an insider changes in its own packets and claims on
//! power talk, and what the devices on the bus draw. The wireless channel
//! ([`crate::channel`]) knows none of this: it carries packets between the DERs it is told
//! are not jammed.

use super::{Attack, Injection};
use sdmg_agent::Packet;
use sdmg_agent::dvsss::claims::Lie;
use sdmg_agent::time::{Instant, Span};

/// Every attack of a run, in the order of the scenario's events by time.
#[derive(Debug, Default)]
pub struct Attacks {
    list: Vec<Box<dyn Attack>>,
    /// When some attack's jamming may change next; `None`: never.
    next_change: Option<Instant>,
    /// Whether some attack listens to the air.
    listening: bool,
    /// Whether some attack changes DERs' own packets (an insider).
    tampering: bool,
    /// The attacks with a device on a bus ([`Attack::bus`]), by position in `list`.
    on_bus: Vec<usize>,
}

impl Attacks {
    pub fn add(&mut self, attack: Box<dyn Attack>) {
        self.listening |= attack.listens();
        self.tampering |= attack.tampers();
        if attack.bus().is_some() {
            self.on_bus.push(self.list.len());
        }
        self.list.push(attack);
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// The buses (indices) of the attackers' devices, one per attack with a device, in the
    /// order of [`Attacks::bus_power`].
    pub fn buses(&self) -> Vec<usize> {
        self.on_bus
            .iter()
            .filter_map(|&a| self.list[a].bus())
            .collect()
    }

    /// The power each attacker's device draws over the step from `now` [W], into `out` (one
    /// per [`Attacks::buses`] entry).
    #[inline]
    pub fn bus_power(&mut self, now: Instant, out: &mut [f64]) {
        for (&a, p) in self.on_bus.iter().zip(out) {
            *p = self.list[a].bus_power(now);
        }
    }

    /// Which of the DERs at `positions` [m] are jammed at `now`, into `jammed`; and when
    /// that may change next.
    pub fn jam(&mut self, now: Instant, positions: &[[f64; 2]], jammed: &mut [bool]) {
        for (j, p) in jammed.iter_mut().zip(positions) {
            *j = self.list.iter().any(|a| a.jams(now, *p));
        }
        self.next_change = self.list.iter().filter_map(|a| a.next_change(now)).min();
    }

    /// Whether a jammer may have switched by `now + half`: a switch takes effect at the step
    /// nearest to it, so the world asks [`Attacks::jam`] again at `now + half` when this says
    /// so.
    #[inline]
    pub fn jam_due(&self, now: Instant, half: Span) -> bool {
        self.next_change.is_some_and(|c| now + half >= c)
    }

    /// Whether some attack listens to the air ([`Attacks::overhear`] is then worth calling).
    #[inline]
    pub fn listening(&self) -> bool {
        self.listening
    }

    /// Lets the attacks that tamper change the packet DER `from` is about to send at `now`.
    #[inline]
    pub fn tamper(&mut self, now: Instant, from: usize, packet: &mut Packet) {
        if !self.tampering {
            return;
        }
        for a in &mut self.list {
            a.outgoing(now, from, packet);
        }
    }

    /// What DER `u` claims on power talk in the channel of the period starting at `now` with
    /// capacity `capacity` [W]: the first attack that compromised it says
    /// ([`Attack::power_talk`]); `None` for an honest DER.
    pub fn power_talk(&self, now: Instant, u: usize, capacity: f64) -> Option<Lie> {
        self.list
            .iter()
            .find_map(|a| a.power_talk(now, u, capacity))
    }

    /// Hands the attacks that listen the datagram `wire` that DER `from` sent at `now`.
    pub fn overhear(&mut self, now: Instant, from: usize, wire: &[u8]) {
        for a in &mut self.list {
            if a.listens() {
                a.overhear(now, from, wire);
            }
        }
    }

    /// Whether an attack keeps DER `to` from receiving the datagram of DER `from` last handed
    /// to [`Attacks::overhear`] ([`Attack::suppresses`]). Asked of each reception that the
    /// channel delivers, after its loss draw, so that the honest receptions' draws stay as
    /// they are.
    #[inline]
    pub fn suppresses(&self, from: usize, to: usize) -> bool {
        self.listening && self.list.iter().any(|a| a.suppresses(from, to))
    }

    /// The attackers' datagrams of the step at `now`, pushed to `out`.
    pub fn inject(&mut self, now: Instant, out: &mut Vec<Injection>) {
        for a in &mut self.list {
            a.inject(now, out);
        }
    }
}
