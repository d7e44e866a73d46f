//! The wireless data plane: unit-disk links of range ρ, independent packet losses, jammers.

use crate::attack::Jammer;
use crate::rng::{Purpose, stream};
use crate::wireless::unit_disk_links;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A broadcast medium between DERs (indexed like the scenario's DERs).
#[derive(Clone, Debug)]
pub struct Channel {
    positions: Vec<[f64; 2]>,
    /// Neighbours within range of each DER, ascending.
    neighbours: Vec<Vec<usize>>,
    /// Packet-loss probability of each reception.
    loss: f64,
    jammers: Vec<Jammer>,
    rng: ChaCha8Rng,
    /// Per DER: silenced by a jammer at the time of the last `refresh`.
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
            jammers: Vec::new(),
            rng: stream(seed, Purpose::PacketLoss, 0),
            jammed: vec![false; n],
        }
    }

    pub fn add_jammer(&mut self, jammer: Jammer) {
        self.jammers.push(jammer);
    }

    /// Recomputes which DERs are jammed at time `t` [s]; call when a jammer may have switched.
    pub fn refresh(&mut self, t: f64) {
        for (u, p) in self.positions.iter().enumerate() {
            self.jammed[u] = self.jammers.iter().any(|j| j.blocks(t, *p));
        }
    }

    pub fn is_jammed(&self, u: usize) -> bool {
        self.jammed[u]
    }

    pub fn neighbours(&self, u: usize) -> &[usize] {
        &self.neighbours[u]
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
        c.add_jammer(Jammer {
            center: [0.0, 0.0],
            radius: 10.0,
            start: 1.0,
            until: f64::INFINITY,
        });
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
