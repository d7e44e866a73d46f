//! The two frames of the resilient protocol, each protected by a CRC-8 (the generator of
//! [`crate::powertalk::crc`]).
//!
//! Claim (contention and recovery rounds), [`CLAIM_BITS`] = 30 symbols:
//!
//! ```text
//!  0 1 2         9 10                    21 22           29
//! +-+-+-----------+------------------------+---------------+
//! |1|0|  id (8)   |  capacity (12, log)    |   CRC-8 (8)   |   CRC over id ‖ capacity
//! +-+-+-----------+------------------------+---------------+
//! ```
//!
//! Announcement (one per busy interval of the rounds, in interval order), `11 + L` symbols
//! with `L = M − 1` link bits for `M` intervals:
//!
//! ```text
//! +-+-+---------+----------------------+-----------+
//! |1|0| partial | links (M − 1)        | CRC-8 (8) |
//! +-+-+---------+----------------------+-----------+
//!        CRC over [slot index (16) ‖ claim (20)] ‖ partial ‖ links
//! ```
//!
//! One link bit per *other* interval `i` in interval order: 1 when the DER that claimed
//! interval `i` is a wireless neighbour of the sender. `partial` = 1 when the sender failed to
//! decode some interval that was not a collision: its zero bits may then mean "unknown". The
//! slot index and the sender's claim (id and capacity code, as received in the rounds) are
//! implicit: known to the receiver, they enter the CRC, so a message heard in the wrong slot,
//! or checked against a claim that was misread, fails the check.

use crate::powertalk::bits::Bits;
use crate::powertalk::capacity::{CapacityRange, WIDE_CAPACITY_BITS, WideCapacity};
use crate::powertalk::crc::{CRC_BITS, crc8};
use crate::powertalk::frame::{FrameError, ID_BITS, PREAMBLE};

/// Symbols of a claim: preamble + id + capacity + CRC.
pub const CLAIM_BITS: usize = PREAMBLE.len() + ID_BITS + WIDE_CAPACITY_BITS + CRC_BITS;
/// Symbols of an announcement besides its link bits: preamble, partial, CRC.
pub const ANNOUNCE_OVERHEAD_BITS: usize = PREAMBLE.len() + 1 + CRC_BITS;

/// Symbols of the announcement among `intervals` (M) busy intervals.
pub fn announce_bits(intervals: usize) -> usize {
    ANNOUNCE_OVERHEAD_BITS + intervals.saturating_sub(1)
}

/// A DER's claim: its id and P_{u,M}.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Claim {
    pub id: u8,
    pub capacity: WideCapacity,
}

impl Claim {
    /// The claim of DER `id` with capacity `watts` [W], validated.
    pub fn new(id: u32, watts: f64) -> Result<Claim, FrameError> {
        Ok(Claim {
            id: u8::try_from(id).map_err(|_| FrameError::Id(id))?,
            capacity: WideCapacity::from_watts(watts)
                .map_err(|CapacityRange(w)| FrameError::WideCapacity(w))?,
        })
    }

    fn push_fields(&self, b: &mut Bits) {
        b.push_uint(self.id.into(), ID_BITS);
        b.push_uint(self.capacity.code().into(), WIDE_CAPACITY_BITS);
    }

    fn read_fields(b: &Bits, at: usize) -> Claim {
        Claim {
            id: b.uint(at, ID_BITS).expect("length checked") as u8,
            capacity: WideCapacity::from_code(
                b.uint(at + ID_BITS, WIDE_CAPACITY_BITS)
                    .expect("length checked") as u16,
            )
            .expect("12-bit field"),
        }
    }

    /// The [`CLAIM_BITS`] symbols, preamble first.
    pub fn encode(&self) -> Bits {
        let mut payload = Bits::new();
        self.push_fields(&mut payload);
        let mut b: Bits = PREAMBLE.into_iter().collect();
        b.extend_from(&payload);
        b.push_uint(crc8(payload.iter()).into(), CRC_BITS);
        b
    }

    /// Decodes a claim, preamble included.
    pub fn decode(bits: &Bits) -> Result<Claim, FrameError> {
        check_frame(bits, CLAIM_BITS)?;
        let at = PREAMBLE.len();
        let payload = bits.slice(at, CLAIM_BITS - CRC_BITS);
        let crc = bits
            .uint(CLAIM_BITS - CRC_BITS, CRC_BITS)
            .expect("length checked");
        if u64::from(crc8(payload.iter())) != crc {
            return Err(FrameError::Crc);
        }
        Ok(Claim::read_fields(bits, at))
    }
}

/// The announcement sent in the slot of the sender's interval.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Announcement {
    /// The sender's claim: implicit, checked by the CRC.
    pub claim: Claim,
    /// Some zero link bit may stand for an interval the sender could not identify.
    pub partial: bool,
    /// Bit per other interval, in interval order (the sender's own skipped).
    pub links: Bits,
}

impl Announcement {
    fn crc(slot: usize, claim: &Claim, body: &Bits) -> u8 {
        let mut implicit = Bits::new();
        implicit.push_uint(slot as u64, 16);
        claim.push_fields(&mut implicit);
        crc8(implicit.iter().chain(body.iter()))
    }

    fn body(&self) -> Bits {
        let mut body = Bits::new();
        body.push(self.partial);
        body.extend_from(&self.links);
        body
    }

    /// The symbols sent in announcement slot `slot`.
    pub fn encode(&self, slot: usize) -> Bits {
        let body = self.body();
        let mut b: Bits = PREAMBLE.into_iter().collect();
        b.extend_from(&body);
        b.push_uint(Self::crc(slot, &self.claim, &body).into(), CRC_BITS);
        b
    }

    /// Decodes the announcement of slot `slot` with `link_bits` link bits, sent by the DER
    /// whose claim this receiver decoded as `claim`.
    pub fn decode(
        bits: &Bits,
        slot: usize,
        link_bits: usize,
        claim: Claim,
    ) -> Result<Announcement, FrameError> {
        let n = ANNOUNCE_OVERHEAD_BITS + link_bits;
        check_frame(bits, n)?;
        let body = bits.slice(PREAMBLE.len(), n - CRC_BITS);
        let crc = bits.uint(n - CRC_BITS, CRC_BITS).expect("length checked");
        if u64::from(Self::crc(slot, &claim, &body)) != crc {
            return Err(FrameError::Crc);
        }
        Ok(Announcement {
            claim,
            partial: body.get(0).expect("length checked"),
            links: body.slice(1, body.len()),
        })
    }
}

fn check_frame(bits: &Bits, expected: usize) -> Result<(), FrameError> {
    if bits.len() != expected {
        return Err(FrameError::Length {
            expected,
            got: bits.len(),
        });
    }
    if bits.slice(0, PREAMBLE.len()).iter().ne(PREAMBLE) {
        return Err(FrameError::Preamble);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_round_trip_and_detect_single_errors() {
        let c = Claim::new(200, 20_000.0).unwrap();
        let b = c.encode();
        assert_eq!(b.len(), CLAIM_BITS);
        assert_eq!(Claim::decode(&b), Ok(c));
        for i in PREAMBLE.len()..CLAIM_BITS {
            let mut e = b;
            e.flip(i);
            assert_eq!(Claim::decode(&e), Err(FrameError::Crc), "bit {i}");
        }
        assert!(Claim::new(256, 1.0).is_err());
        assert!(Claim::new(1, 2.0e6).is_err());
    }

    #[test]
    fn announcements_round_trip_and_are_bound_to_their_slot_and_claim() {
        let links: Bits = [true, false, true, true].into_iter().collect();
        let claim = Claim::new(7, 3000.0).unwrap();
        let a = Announcement {
            claim,
            partial: true,
            links,
        };
        let b = a.encode(3);
        assert_eq!(b.len(), announce_bits(5));
        assert_eq!(Announcement::decode(&b, 3, 4, claim), Ok(a));
        // Heard in the wrong slot, or checked against a misread claim: the CRC fails.
        assert_eq!(Announcement::decode(&b, 4, 4, claim), Err(FrameError::Crc));
        let misread = Claim::new(7, 3010.0).unwrap();
        assert_eq!(
            Announcement::decode(&b, 3, 4, misread),
            Err(FrameError::Crc)
        );
        assert!(Announcement::decode(&b, 3, 5, claim).is_err());
        for i in PREAMBLE.len()..b.len() {
            let mut e = b;
            e.flip(i);
            assert_eq!(
                Announcement::decode(&e, 3, 4, claim),
                Err(FrameError::Crc),
                "bit {i}"
            );
        }
    }
}
