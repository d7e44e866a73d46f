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
//! Announcement (one slot per commissioned DER, in id order), `10 + L` symbols with
//! `L = M − 1` link bits for `M` commissioned DERs:
//!
//! ```text
//! +-+-+----------------------+-----------+
//! |1|0| links (M − 1)        | CRC-8 (8) |
//! +-+-+----------------------+-----------+
//!     CRC over [slot index (16) ‖ claim (20) ‖ roster (M × (1 + 20))] ‖ links
//! ```
//!
//! One link bit per *other* slot `i` in slot order: 1 when the DER of slot `i` claimed and is
//! a wireless neighbour of the sender. The implicit fields are known to a receiver that
//! decoded the rounds as the sender did: the slot index, the sender's claim, and the sender's
//! **roster** by slot (a 1 and the claim's id and capacity code where it holds that DER's
//! claim, a 0 where it does not). They enter the CRC, so a message is accepted only by a
//! receiver with the sender's roster: a zero bit then always means "not a neighbour", never
//! "unknown"; a message checked against a misread claim, or sent by a DER that missed a claim
//! the receiver has (or has one the receiver missed) fails the check and is not used.

use crate::powertalk::bits::Bits;
use crate::powertalk::capacity::{CapacityRange, WIDE_CAPACITY_BITS, WideCapacity};
use crate::powertalk::crc::{CRC_BITS, crc8};
use crate::powertalk::frame::{FrameError, ID_BITS, PREAMBLE};
use crate::powertalk::rx::Reception;
use crate::powertalk::station::Dropped;

/// Symbols of a claim: preamble + id + capacity + CRC.
pub const CLAIM_BITS: usize = PREAMBLE.len() + ID_BITS + WIDE_CAPACITY_BITS + CRC_BITS;
/// Symbols of an announcement besides its link bits: preamble and CRC.
pub const ANNOUNCE_OVERHEAD_BITS: usize = PREAMBLE.len() + CRC_BITS;

/// Symbols of the announcement among `intervals` (M) slots, one per commissioned DER.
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
    /// The claim of a reception: clean symbols, then the frame and its CRC.
    pub(crate) fn receive(r: &Reception) -> Result<Claim, Dropped> {
        Dropped::check(r).and_then(|()| Claim::decode(&r.bits).map_err(Dropped::frame))
    }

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

/// The announcement sent in the sender's slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Announcement {
    /// The sender's claim: implicit, checked by the CRC.
    pub claim: Claim,
    /// Bit per other slot, in slot order (the sender's own skipped).
    pub links: Bits,
}

impl Announcement {
    /// The CRC over the implicit fields (slot, claim, the roster by slot) and the links.
    fn crc(slot: usize, claim: &Claim, identified: &[Option<Claim>], links: &Bits) -> u8 {
        let mut implicit: Vec<bool> = Vec::with_capacity(36 + 21 * identified.len());
        let mut field = Bits::new();
        field.push_uint(slot as u64, 16);
        claim.push_fields(&mut field);
        implicit.extend(field.iter());
        for id in identified {
            implicit.push(id.is_some());
            if let Some(c) = id {
                let mut f = Bits::new();
                c.push_fields(&mut f);
                implicit.extend(f.iter());
            }
        }
        crc8(implicit.into_iter().chain(links.iter()))
    }

    /// The symbols sent in announcement slot `slot` by a DER that identified the intervals
    /// as `identified`.
    pub fn encode(&self, slot: usize, identified: &[Option<Claim>]) -> Bits {
        let mut b: Bits = PREAMBLE.into_iter().collect();
        b.extend_from(&self.links);
        let crc = Self::crc(slot, &self.claim, identified, &self.links);
        b.push_uint(crc.into(), CRC_BITS);
        b
    }

    /// Decodes the announcement of slot `slot` with `link_bits` link bits, sent by the DER
    /// whose claim this receiver decoded as `claim`, by a receiver that identified the
    /// intervals as `identified`.
    pub fn decode(
        bits: &Bits,
        slot: usize,
        link_bits: usize,
        claim: Claim,
        identified: &[Option<Claim>],
    ) -> Result<Announcement, FrameError> {
        // Saturating: no frame is that long, so an absurd `link_bits` is a length error.
        let n = ANNOUNCE_OVERHEAD_BITS.saturating_add(link_bits);
        check_frame(bits, n)?;
        let links = bits.slice(PREAMBLE.len(), n - CRC_BITS);
        let crc = bits.uint(n - CRC_BITS, CRC_BITS).expect("length checked");
        if u64::from(Self::crc(slot, &claim, identified, &links)) != crc {
            return Err(FrameError::Crc);
        }
        Ok(Announcement { claim, links })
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

/// Whether a reception has the shape of a frame: clean symbols, the preamble, and a payload
/// that is not one symbol throughout. A step of the bus (a load step) or its decaying tail
/// fails one of these: a step inside the preamble's first symbol reads as `1 0 0 … 0`, one
/// later as a bad preamble or symbols outside the collision band. A genuine announcement
/// whose links and CRC are all zeros (probability 2⁻⁸ for a DER without links) would be taken
/// for a disturbance by a DER that missed its claim (docs/powertalk.md).
pub(crate) fn frame_shaped(r: &Reception) -> bool {
    let payload = r.bits.slice(PREAMBLE.len(), r.bits.len());
    Dropped::check(r).is_ok()
        && check_frame(&r.bits, r.bits.len()).is_ok()
        && payload.iter().any(|b| b)
        && payload.iter().any(|b| !b)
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
    fn announcements_are_bound_to_their_slot_claim_and_identification() {
        let links: Bits = [true, false, true, true].into_iter().collect();
        let claim = Claim::new(7, 3000.0).unwrap();
        let other = Claim::new(2, 1500.0).unwrap();
        let ids = [Some(other), None, Some(claim), Some(other), None];
        let a = Announcement { claim, links };
        let b = a.encode(2, &ids);
        assert_eq!(b.len(), announce_bits(5));
        assert_eq!(Announcement::decode(&b, 2, 4, claim, &ids), Ok(a));
        // Heard in the wrong slot, checked against a misread claim, or by a receiver that
        // identified one interval otherwise (missed it, or has it where the sender has not):
        // the CRC fails.
        assert_eq!(
            Announcement::decode(&b, 3, 4, claim, &ids),
            Err(FrameError::Crc)
        );
        let misread = Claim::new(7, 3010.0).unwrap();
        assert_eq!(
            Announcement::decode(&b, 2, 4, misread, &ids),
            Err(FrameError::Crc)
        );
        let missed = [None, None, Some(claim), Some(other), None];
        assert_eq!(
            Announcement::decode(&b, 2, 4, claim, &missed),
            Err(FrameError::Crc)
        );
        let more = [Some(other), Some(other), Some(claim), Some(other), None];
        assert_eq!(
            Announcement::decode(&b, 2, 4, claim, &more),
            Err(FrameError::Crc)
        );
        assert!(Announcement::decode(&b, 2, 5, claim, &ids).is_err());
        for i in PREAMBLE.len()..b.len() {
            let mut e = b;
            e.flip(i);
            assert_eq!(
                Announcement::decode(&e, 2, 4, claim, &ids),
                Err(FrameError::Crc),
                "bit {i}"
            );
        }
    }
}
