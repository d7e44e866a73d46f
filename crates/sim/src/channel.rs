//! The wireless data plane: unit-disk links of range ρ, independent packet losses, and the
//! attacks of the scenario ([`crate::attack::Attack`]): jammers silence DERs, listeners
//! overhear datagrams, injectors put their own on the air. The channel holds every attack of
//! the run; the bus asks the ones with a device on it for their power
//! ([`Channel::bus_power`]).

use crate::attack::{Attack, Injection};
use crate::rng::{Purpose, stream};
use crate::wireless::unit_disk_links;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A broadcast medium between DERs (indexed like the scenario's DERs).
#[derive(Debug)]
pub struct Channel {
    positions: Vec<[f64; 2]>,
    /// Neighbours within range of each DER, ascending.
    neighbours: Vec<Vec<usize>>,
    /// Packet-loss probability of each reception.
    loss: f64,
    attacks: Vec<Box<dyn Attack>>,
    rng: ChaCha8Rng,
    /// The losses of injected datagrams: a stream of their own, so that an attack leaves the
    /// honest packets' draws as they were.
    injected_rng: ChaCha8Rng,
    /// Per DER: silenced by a jammer at the time of the last `refresh`.
    jammed: Vec<bool>,
    /// When some attack's jamming may change next [s].
    next_change: f64,
    /// Whether some attack listens to the air.
    listening: bool,
    /// Whether some attack changes DERs' own packets (an insider).
    tampering: bool,
    /// Injections of the running step.
    injections: Vec<Injection>,
    /// The attacks with a device on a bus ([`Attack::bus`]), by position in `attacks`.
    on_bus: Vec<usize>,
}

impl Channel {
    pub fn new(positions: Vec<[f64; 2]>, range: f64, loss: f64, seed: u64) -> Self {
        let n = positions.len();
        let mut neighbours = vec![Vec::new(); n];
        for (a, b) in unit_disk_links(&positions, range) {
            neighbours[a].push(b);
            neighbours[b].push(a);
        }
        for list in &mut neighbours {
            list.sort_unstable();
        }
        Channel {
            positions,
            neighbours,
            loss,
            attacks: Vec::new(),
            rng: stream(seed, Purpose::PacketLoss, 0),
            injected_rng: stream(seed, Purpose::PacketLoss, 1),
            jammed: vec![false; n],
            next_change: f64::INFINITY,
            listening: false,
            tampering: false,
            injections: Vec::new(),
            on_bus: Vec::new(),
        }
    }

    pub fn add_attack(&mut self, attack: Box<dyn Attack>) {
        self.listening |= attack.listens();
        self.tampering |= attack.tampers();
        if attack.bus().is_some() {
            self.on_bus.push(self.attacks.len());
        }
        self.attacks.push(attack);
    }

    /// The buses (indices) of the attackers' devices, one per attack with a device, in the
    /// order of [`Channel::bus_power`].
    pub fn attack_buses(&self) -> Vec<usize> {
        self.on_bus
            .iter()
            .filter_map(|&a| self.attacks[a].bus())
            .collect()
    }

    /// The power each attacker's device draws over the step from `t` [W], into `out` (one
    /// per [`Channel::attack_buses`] entry).
    #[inline]
    pub fn bus_power(&mut self, t: f64, out: &mut [f64]) {
        for (&a, p) in self.on_bus.iter().zip(out) {
            *p = self.attacks[a].bus_power(t);
        }
    }

    /// Recomputes which DERs are jammed at time `t` [s] and when that may change next.
    pub fn refresh(&mut self, t: f64) {
        for (u, p) in self.positions.iter().enumerate() {
            self.jammed[u] = self.attacks.iter().any(|a| a.jams(t, *p));
        }
        self.next_change = self
            .attacks
            .iter()
            .map(|a| a.next_change(t))
            .fold(f64::INFINITY, f64::min);
    }

    /// Refreshes when a jammer may have switched by `t + half` [s]: a switch takes effect at
    /// the step nearest to it.
    #[inline]
    pub fn refresh_due(&mut self, t: f64, half: f64) {
        if t + half >= self.next_change {
            self.refresh(t + half);
        }
    }

    pub fn is_jammed(&self, u: usize) -> bool {
        self.jammed[u]
    }

    pub fn neighbours(&self, u: usize) -> &[usize] {
        &self.neighbours[u]
    }

    /// Whether some attack listens to the air ([`Channel::overhear`] is then worth calling).
    #[inline]
    pub fn listening(&self) -> bool {
        self.listening
    }

    /// Lets the attacks that tamper change the packet DER `from` is about to send at `t`.
    #[inline]
    pub fn tamper(&mut self, t: f64, from: usize, packet: &mut sdmg_agent::Packet) {
        if !self.tampering {
            return;
        }
        for a in &mut self.attacks {
            a.outgoing(t, from, packet);
        }
    }

    /// What DER `u` claims on power talk in the channel of the period starting at `t` [s]
    /// with capacity `capacity` [W]: the first attack that compromised it says
    /// ([`Attack::power_talk`]); `None` for an honest DER.
    pub fn power_talk(
        &self,
        t: f64,
        u: usize,
        capacity: f64,
    ) -> Option<sdmg_agent::dvsss::claims::Lie> {
        self.attacks
            .iter()
            .find_map(|a| a.power_talk(t, u, capacity))
    }

    /// Hands the attacks that listen the datagram `wire` that DER `from` sent at `t` (unless
    /// a jammer silenced it).
    pub fn overhear(&mut self, t: f64, from: usize, wire: &[u8]) {
        if self.jammed[from] {
            return;
        }
        for a in &mut self.attacks {
            if a.listens() {
                a.overhear(t, from, wire);
            }
        }
    }

    /// The attackers' datagrams of the step at `t`: calls `deliver(to, wire)` for each one
    /// that reaches its receiver (not jammed, not lost).
    pub fn inject(&mut self, t: f64, mut deliver: impl FnMut(usize, &[u8])) {
        if self.attacks.is_empty() {
            return;
        }
        let mut out = std::mem::take(&mut self.injections);
        for a in &mut self.attacks {
            a.inject(t, &mut out);
        }
        for i in out.drain(..) {
            if self.jammed[i.to] {
                continue;
            }
            if self.loss > 0.0 && self.injected_rng.random::<f64>() < self.loss {
                continue;
            }
            deliver(i.to, &i.wire);
        }
        self.injections = out;
    }

    /// Broadcasts from `from`: calls `deliver(v)` for each neighbour `v` that receives it.
    /// A jammed sender reaches nobody, a jammed receiver hears nothing, and each remaining
    /// reception is lost independently with the loss probability (one draw per reception, in
    /// ascending receiver order, so runs are reproducible); a reception that an attack
    /// suppresses ([`Attack::suppresses`], of the datagram last handed to
    /// [`Channel::overhear`]) is not delivered either.
    pub fn broadcast(&mut self, from: usize, mut deliver: impl FnMut(usize)) {
        if self.jammed[from] {
            return;
        }
        for &v in &self.neighbours[from] {
            if self.jammed[v] {
                continue;
            }
            if self.loss > 0.0 && self.rng.random::<f64>() < self.loss {
                continue;
            }
            // After the draw, so that the honest receptions' draws stay as they were.
            if self.listening && self.attacks.iter().any(|a| a.suppresses(from, v)) {
                continue;
            }
            deliver(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attack::Jammer;

    fn line_of_three() -> Channel {
        Channel::new(vec![[0.0, 0.0], [100.0, 0.0], [200.0, 0.0]], 150.0, 0.0, 1)
    }

    #[test]
    fn reaches_neighbours_in_range_only() {
        let mut c = line_of_three();
        let mut got = Vec::new();
        c.broadcast(0, |v| got.push(v));
        assert_eq!(got, [1]);
        got.clear();
        c.broadcast(1, |v| got.push(v));
        assert_eq!(got, [0, 2]);
    }

    #[test]
    fn jammed_ders_neither_send_nor_receive() {
        let mut c = line_of_three();
        c.add_attack(Box::new(Jammer::constant(
            [0.0, 0.0],
            10.0,
            1.0,
            f64::INFINITY,
        )));
        c.refresh(2.0);
        let mut got = Vec::new();
        c.broadcast(0, |v| got.push(v));
        assert!(got.is_empty());
        c.broadcast(1, |v| got.push(v));
        assert_eq!(got, [2]);
    }

    #[test]
    fn loses_the_configured_fraction() {
        let mut c = Channel::new(vec![[0.0, 0.0], [1.0, 0.0]], 10.0, 0.3, 42);
        let n = 100_000;
        let mut received = 0;
        for _ in 0..n {
            c.broadcast(0, |_| received += 1);
        }
        let p = 1.0 - received as f64 / n as f64;
        // 5 standard deviations of a binomial proportion.
        let tol = 5.0 * (0.3f64 * 0.7 / n as f64).sqrt();
        assert!((p - 0.3).abs() < tol, "loss {p}");
    }
}
