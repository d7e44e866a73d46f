//! The token schedule of the contention-free phase.
//!
//! The token passes in the roster order (ascending id of the DERs heard in the contention
//! phase). The message of the DER at position `k` of `U` has a length fixed by `k` and `U`
//! alone ([`token_message_bits`]), so every DER computes the whole schedule from its roster,
//! before the phase starts and without decoding any header: a message lost to noise does not
//! desynchronize the later ones. Each message is followed by the guard τ for the bus to
//! settle:
//!
//! ```text
//!  t_cf                                                                        t_cf + T^cf
//!  | pos 0: (U−1)+16 symbols | τ | pos 1: (U−2)+16 | τ | ... | pos U−1: 0+16 | τ |
//! ```
//!
//! `T^cf = (16·U + U(U − 1)/2)·T^pt + U·τ`, independent of the number of edges `e`.

use crate::powertalk::frame::{TOKEN_OVERHEAD_BITS, token_message_bits, token_row_bits};
use crate::powertalk::phy::{PhyParams, TIME_EPS};

/// The token slot of one roster position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TokenSlot {
    /// Roster position k.
    pub position: usize,
    /// Start of the first symbol [s].
    pub start: f64,
    /// End of the last symbol [s]; the slot lasts until `end + τ`.
    pub end: f64,
    /// Symbols of the message.
    pub bits: usize,
    /// Link bits of the message.
    pub row_bits: usize,
}

/// The schedule of the token phase for a roster of `members` DERs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TokenSchedule {
    start: f64,
    symbol: f64,
    guard: f64,
    members: usize,
}

impl TokenSchedule {
    /// The phase starting at `start` [s] (end of the contention phase) for `members` (U).
    pub fn new(phy: &PhyParams, start: f64, members: usize) -> TokenSchedule {
        TokenSchedule {
            start,
            symbol: phy.symbol,
            guard: phy.guard,
            members,
        }
    }

    /// U.
    pub fn members(&self) -> usize {
        self.members
    }

    /// Symbols sent before position `k`: `16·k + Σ_{j<k} (U − 1 − j)`.
    fn bits_before(&self, k: usize) -> usize {
        let u = self.members;
        // Σ_{j<k} (u − 1 − j) = k·(u − 1) − k(k − 1)/2, for k ≤ u.
        k * TOKEN_OVERHEAD_BITS + k * u.saturating_sub(1) - k * k.saturating_sub(1) / 2
    }

    /// The slot of roster position `k`, or `None` past the roster.
    pub fn slot(&self, k: usize) -> Option<TokenSlot> {
        if k >= self.members {
            return None;
        }
        let start = self.start + self.bits_before(k) as f64 * self.symbol + k as f64 * self.guard;
        let bits = token_message_bits(k, self.members);
        Some(TokenSlot {
            position: k,
            start,
            end: start + bits as f64 * self.symbol,
            bits,
            row_bits: token_row_bits(k, self.members),
        })
    }

    /// The slot in progress or next at time `t` [s]: the first whose `end + τ` is after `t`.
    pub fn slot_at(&self, t: f64) -> Option<TokenSlot> {
        (0..self.members)
            .filter_map(|k| self.slot(k))
            .find(|s| t < s.end + self.guard - TIME_EPS)
    }

    /// T^cf, duration of the phase [s].
    pub fn duration(&self) -> f64 {
        self.bits_before(self.members) as f64 * self.symbol + self.members as f64 * self.guard
    }

    /// End of the phase [s]: the PTCh ends here and the secondary control resumes.
    pub fn end(&self) -> f64 {
        self.start + self.duration()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::powertalk::frame::token_phase_bits;

    #[test]
    fn slots_are_back_to_back_with_guards() {
        let phy = PhyParams::PAPER;
        for u in [1, 2, 9, 30] {
            let s = TokenSchedule::new(&phy, 100.0, u);
            let mut t = 100.0;
            for k in 0..u {
                let slot = s.slot(k).unwrap();
                assert!((slot.start - t).abs() < 1e-9, "U={u} k={k}");
                assert_eq!(slot.bits, slot.row_bits + 16);
                assert_eq!(slot.row_bits, u - 1 - k);
                t = slot.end + phy.guard;
                assert_eq!(s.slot_at(slot.start), Some(slot));
                assert_eq!(s.slot_at(slot.end + 0.5 * phy.guard), Some(slot));
            }
            assert!((s.end() - t).abs() < 1e-9);
            assert_eq!(s.slot(u), None);
            assert_eq!(s.slot_at(s.end()), None);
            let want = token_phase_bits(u) as f64 * phy.symbol + u as f64 * phy.guard;
            assert!((s.duration() - want).abs() < 1e-12);
        }
    }

    #[test]
    fn paper_nine_ders() {
        // 9·16 + 36 = 180 symbols + 9 guards.
        let s = TokenSchedule::new(&PhyParams::PAPER, 0.0, 9);
        assert!((s.duration() - 1.8252).abs() < 1e-12);
    }
}
