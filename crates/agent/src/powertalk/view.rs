//! What one DER learns in a PTCh: the roster of heard DERs with their capacities
//! (contention phase) and the wireless links (token phase), and the digests that let DERs
//! detect that their views disagree.
//!
//! Digests are FNV-1a (32 bit) over a canonical byte encoding:
//! - roster: `U` (u16, big endian), then per member in ascending id: `id` (u8), capacity
//!   code (u16, big endian);
//! - a token message ([`message_digest`]): roster ‖ sender id (u8) ‖ number of link bits
//!   (u16) ‖ link bits packed MSB first, folded to 8 bits by XOR of the four bytes;
//! - a whole view ([`View::digest`]): roster ‖ per row in roster order: 0 if missing, else
//!   1 ‖ link bits packed MSB first.
//!
//! Each token message carries the digest of its sender's roster mixed with its own id and
//! links, so the `U − 1` digests a DER receives are independent 8-bit checks of its roster:
//! a roster disagreement goes unnoticed with probability about `2^(−8·(U−1))`.

use crate::powertalk::bits::Bits;
use crate::powertalk::frame::{ContentionFrame, token_row_bits};

/// FNV-1a, 32 bit.
#[derive(Clone, Copy, Debug)]
pub struct Fnv1a(u32);

impl Fnv1a {
    const OFFSET: u32 = 0x811c_9dc5;
    const PRIME: u32 = 0x0100_0193;

    pub fn new() -> Fnv1a {
        Fnv1a(Self::OFFSET)
    }

    pub fn write(&mut self, bytes: impl IntoIterator<Item = u8>) {
        for b in bytes {
            self.0 = (self.0 ^ u32::from(b)).wrapping_mul(Self::PRIME);
        }
    }

    pub fn finish(self) -> u32 {
        self.0
    }
}

impl Default for Fnv1a {
    fn default() -> Fnv1a {
        Fnv1a::new()
    }
}

/// A 32-bit digest folded to 8 bits (XOR of its bytes).
pub fn fold8(digest: u32) -> u8 {
    digest.to_be_bytes().iter().fold(0, |a, b| a ^ b)
}

/// The DERs heard in the contention phase, in ascending id: the token-phase order.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct Roster {
    members: Vec<ContentionFrame>,
}

impl Roster {
    /// The roster of the frames heard, in any order. Repeats of a frame count once; an id
    /// heard with two different capacities (a misconfiguration or a spoof) is left out, so
    /// every DER that heard the same frames builds the same roster.
    pub fn new(heard: impl IntoIterator<Item = ContentionFrame>) -> Roster {
        let mut all: Vec<ContentionFrame> = heard.into_iter().collect();
        all.sort();
        all.dedup();
        let members = all
            .chunk_by(|a, b| a.id == b.id)
            .filter_map(|same_id| match same_id {
                [f] => Some(*f),
                _ => None,
            })
            .collect();
        Roster { members }
    }

    pub fn members(&self) -> &[ContentionFrame] {
        &self.members
    }

    /// U, the number of members.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// Roster position (= token-phase order) of DER `id`.
    pub fn position(&self, id: u8) -> Option<usize> {
        self.members.binary_search_by_key(&id, |f| f.id).ok()
    }

    /// The link bits of the member at `position`: bit j is `is_neighbour(id of member
    /// position + 1 + j)`. Neighbours that are not in the roster cannot be reported.
    pub fn row(&self, position: usize, is_neighbour: impl Fn(u8) -> bool) -> Bits {
        self.members
            .iter()
            .skip(position + 1)
            .map(|f| is_neighbour(f.id))
            .collect()
    }

    fn hash_into(&self, h: &mut Fnv1a) {
        h.write((self.members.len() as u16).to_be_bytes());
        for f in &self.members {
            h.write([f.id]);
            h.write(f.capacity.code().to_be_bytes());
        }
    }

    /// Digest of the roster alone.
    pub fn digest(&self) -> u32 {
        let mut h = Fnv1a::new();
        self.hash_into(&mut h);
        h.finish()
    }
}

/// The digest field of the token message sent by the member at `position` with `links`.
///
/// # Panics
/// When `position` is not in the roster.
pub fn message_digest(roster: &Roster, position: usize, links: &Bits) -> u8 {
    let mut h = Fnv1a::new();
    roster.hash_into(&mut h);
    h.write([roster.members[position].id]);
    h.write((links.len() as u16).to_be_bytes());
    h.write(links.to_bytes());
    fold8(h.finish())
}

/// A DER's view after (part of) the token phase.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct View {
    roster: Roster,
    rows: Vec<Option<Bits>>,
}

impl View {
    /// A view with the links still unknown.
    pub fn new(roster: Roster) -> View {
        View {
            rows: vec![None; roster.len()],
            roster,
        }
    }

    pub fn roster(&self) -> &Roster {
        &self.roster
    }

    /// Records the link bits of the member at `position`.
    ///
    /// # Panics
    /// When `position` is outside the roster or `links` has the wrong length.
    pub fn set_row(&mut self, position: usize, links: Bits) {
        assert_eq!(links.len(), token_row_bits(position, self.roster.len()));
        self.rows[position] = Some(links);
    }

    pub fn row(&self, position: usize) -> Option<&Bits> {
        self.rows.get(position)?.as_ref()
    }

    /// Whether every member's links were received.
    pub fn is_complete(&self) -> bool {
        self.rows.iter().all(Option::is_some)
    }

    /// Roster positions whose links are missing.
    pub fn missing(&self) -> impl Iterator<Item = usize> + '_ {
        self.rows
            .iter()
            .enumerate()
            .filter(|(_, r)| r.is_none())
            .map(|(k, _)| k)
    }

    /// The wireless links known, as (lower id, higher id) pairs in roster order.
    pub fn edges(&self) -> impl Iterator<Item = (u8, u8)> + '_ {
        let m = self.roster.members();
        self.rows.iter().enumerate().flat_map(move |(k, row)| {
            row.iter().flat_map(move |r| {
                r.iter()
                    .enumerate()
                    .filter(|(_, b)| *b)
                    .map(move |(j, _)| (m[k].id, m[k + 1 + j].id))
            })
        })
    }

    /// Digest of the whole view: roster and rows, missing rows marked.
    pub fn digest(&self) -> u32 {
        let mut h = Fnv1a::new();
        self.roster.hash_into(&mut h);
        for row in &self.rows {
            match row {
                None => h.write([0]),
                Some(r) => {
                    h.write([1]);
                    h.write(r.to_bytes());
                }
            }
        }
        h.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::powertalk::frame::Capacity;

    fn frame(id: u8, watts: f64) -> ContentionFrame {
        ContentionFrame {
            id,
            capacity: Capacity::from_watts(watts).unwrap(),
        }
    }

    #[test]
    fn fnv1a_reference_values() {
        let h = |s: &[u8]| {
            let mut f = Fnv1a::new();
            f.write(s.iter().copied());
            f.finish()
        };
        assert_eq!(h(b""), 0x811c_9dc5);
        assert_eq!(h(b"a"), 0xe40c_292c);
        assert_eq!(h(b"foobar"), 0xbf9c_f968);
    }

    #[test]
    fn roster_is_sorted_deduplicated_and_drops_clashes() {
        let r = Roster::new([
            frame(5, 1000.0),
            frame(2, 3000.0),
            frame(9, 2000.0),
            frame(5, 1000.0),
            frame(7, 1500.0),
            frame(7, 1600.0),
        ]);
        let ids: Vec<u8> = r.members().iter().map(|f| f.id).collect();
        assert_eq!(ids, [2, 5, 9]);
        assert_eq!(r.position(9), Some(2));
        assert_eq!(r.position(7), None);
        let row = r.row(0, |id| id == 9);
        assert_eq!(format!("{row:?}"), "Bits(01)");
    }

    #[test]
    fn digests_are_stable_and_order_independent() {
        let a = Roster::new([frame(1, 1000.0), frame(2, 2000.0), frame(3, 3000.0)]);
        let b = Roster::new([frame(3, 3000.0), frame(1, 1000.0), frame(2, 2000.0)]);
        assert_eq!(a.digest(), b.digest());
        // Pinned so that a change of the canonical encoding is a deliberate one: DERs
        // running different versions would otherwise disagree silently. Checked by hand:
        // FNV-1a over 00 03 | 01 00 64 | 02 00 c8 | 03 01 2c.
        assert_eq!(a.digest(), 0xb9a6_a915);
        let c = Roster::new([frame(1, 1000.0), frame(2, 2010.0), frame(3, 3000.0)]);
        assert_ne!(a.digest(), c.digest());
        let links: Bits = [true, false].into_iter().collect();
        assert_eq!(message_digest(&a, 0, &links), message_digest(&b, 0, &links));
        let mut other = links;
        other.flip(1);
        assert_ne!(message_digest(&a, 0, &links), message_digest(&a, 0, &other));
        assert_ne!(message_digest(&a, 0, &links), message_digest(&c, 0, &links));
    }

    #[test]
    fn view_edges_and_completeness() {
        let r = Roster::new([frame(1, 1000.0), frame(4, 2000.0), frame(6, 3000.0)]);
        let mut v = View::new(r.clone());
        assert!(!v.is_complete());
        let d0 = v.digest();
        v.set_row(0, r.row(0, |id| id == 6));
        v.set_row(1, r.row(1, |id| id == 6));
        assert_eq!(v.missing().collect::<Vec<_>>(), [2]);
        v.set_row(2, Bits::new());
        assert!(v.is_complete());
        assert_eq!(v.edges().collect::<Vec<_>>(), [(1, 6), (4, 6)]);
        assert_ne!(v.digest(), d0);
        let mut w = View::new(r);
        w.set_row(2, Bits::new());
        w.set_row(1, v.row(1).copied().unwrap());
        w.set_row(0, v.row(0).copied().unwrap());
        assert_eq!(v.digest(), w.digest());
    }
}
