//! The wireless data plane: unit-disk links of range ρ and independent packet losses. A
//! jammed DER ([`Channel::jammed_mut`], set from the attacks by the world) neither sends nor
//! receives; the attacks themselves are beside the channel ([`crate::attack::set`]).

use crate::attack::Injection;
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
    rng: ChaCha8Rng,
    /// The losses of injected datagrams: a stream of their own, so that an attack leaves the
    /// honest packets' draws as they were.
    injected_rng: ChaCha8Rng,
    /// Per DER: silenced by a jammer.
    jammed: Vec<bool>,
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
            rng: stream(seed, Purpose::PacketLoss, 0),
            injected_rng: stream(seed, Purpose::PacketLoss, 1),
            jammed: vec![false; n],
        }
    }

    /// The positions and the jammed flags to set from them
    /// ([`crate::attack::set::Attacks::jam`]).
    pub fn jammed_mut(&mut self) -> (&[[f64; 2]], &mut [bool]) {
        (&self.positions, &mut self.jammed)
    }

    pub fn is_jammed(&self, u: usize) -> bool {
        self.jammed[u]
    }

    pub fn neighbours(&self, u: usize) -> &[usize] {
        &self.neighbours[u]
    }

    /// Calls `deliver(to, wire)` for each of the attackers' datagrams `injections` that
    /// reaches its receiver (not jammed, not lost), emptying it.
    pub fn deliver(
        &mut self,
        injections: &mut Vec<Injection>,
        mut deliver: impl FnMut(usize, &[u8]),
    ) {
        for i in injections.drain(..) {
            if self.jammed[i.to] {
                continue;
            }
            if self.loss > 0.0 && self.injected_rng.random::<f64>() < self.loss {
                continue;
            }
            deliver(i.to, &i.wire);
        }
    }

    /// Broadcasts from `from`: calls `deliver(v)` for each neighbour `v` that receives it.
    /// A jammed sender reaches nobody, a jammed receiver hears nothing, and each remaining
    /// reception is lost independently with the loss probability (one draw per reception, in
    /// ascending receiver order, so runs are reproducible).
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
            deliver(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attack::Jammer;
    use crate::attack::set::Attacks;
    use sdmg_agent::Instant;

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
        let mut attacks = Attacks::default();
        let start = Instant::from_secs(1.0);
        attacks.add(Box::new(Jammer::constant([0.0, 0.0], 10.0, start, None)));
        let (positions, jammed) = c.jammed_mut();
        attacks.jam(Instant::from_secs(2.0), positions, jammed);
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
