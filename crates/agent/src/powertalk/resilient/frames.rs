//! The two frames of the resilient protocol, each protected by a CRC-8 (the generator of
//! [`crate::powertalk::crc`]).
//!
//! Claim in its own slot of the main round, [`SLOT_CLAIM_BITS`] = 22 symbols (the slot is
//! the sender's, so its id is implicit, known to every receiver, and checked by the CRC):
//!
//! ```text
//!  0 1 2                    13 14           21
//! +-+-+------------------------+---------------+
//! |1|0|  capacity (12, log)    |   CRC-8 (8)   |   CRC over id ‖ capacity
//! +-+-+------------------------+---------------+
//! ```
//!
//! Claim in a recovery round or a repair (contention: the sender is not known in advance),
//! [`CLAIM_BITS`] = 30 symbols, the same CRC:
//!
//! ```text
//!  0 1 2         9 10                    21 22           29
//! +-+-+-----------+------------------------+---------------+
//! |1|0|  id (8)   |  capacity (12, log)    |   CRC-8 (8)   |   CRC over id ‖ capacity
//! +-+-+-----------+------------------------+---------------+
//! ```
//!
//! Announcement (one slot per commissioned DER, in id order), `10 + L` symbols for `M`
//! commissioned DERs, with a link field of `L` symbols ([`LinkCoding`]):
//!
//! ```text
//! +-+-+----------------------+-----------+
//! |1|0| links (L)            | CRC-8 (8) |
//! +-+-+----------------------+-----------+
//!     CRC over [slot index (16) ‖ claim (20) ‖ roster (M × (1 + 20))] ‖ links
//! ```
//!
//! The links are one bit per *other* slot `i` in slot order, 1 when the DER of slot `i`
//! claimed and is a wireless neighbour of the sender (`L = M − 1`), or, where that is
//! shorter (`M` > 40), a count and up to [`LINK_LIST`] = 6 other slots' indices of
//! `⌈log2(M − 1)⌉` bits each (`L = 3 + 6·⌈log2(M − 1)⌉`, 51 symbols at `M = 255` against 254),
//! so that the announcements cost `O(M)` symbols in all, not `O(M²)`. The implicit fields
//! are known to a receiver that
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
use hmac::{Hmac, KeyInit, Mac};
use sha2::Sha256;

type HmacSha256 = Hmac<Sha256>;

/// Largest tag a claim carries [symbols]: the tag is a truncated HMAC-SHA256 read as a u64.
pub const MAX_TAG_BITS: usize = 64;

/// A short authentication tag on every claim (`[security] frame_tag`, docs/security.md):
///
/// ```text
/// claim' = claim (CLAIM_BITS symbols) ‖ tag (b symbols)
/// tag    = the first b bits of HMAC-SHA256(K_id, "sdmg-claim" ‖ k (u64 LE) ‖ claim's symbols)
/// K_id   = HMAC-SHA256(K_ptch, "sdmg-der-key" ‖ id as u32 LE)
/// K_ptch = HMAC-SHA256(secret, "sdmg-ptch-key")
/// ```
///
/// with `k` the tertiary period (a claim recorded in one period is refused in the next). Every
/// DER holds `K_ptch` from commissioning, as it holds the data plane's keys. RustCrypto's
/// `hmac` over `sha2`; the tag is compared as one word, without an early exit. A claim whose
/// tag fails is dropped as a CRC failure is. `Copy`, so that the commissioning data stays
/// `Copy`; [`ClaimTag::NONE`] sends plain claims.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct ClaimTag {
    /// b, 0 for none.
    bits: u8,
    /// K_ptch.
    key: [u8; 32],
}

impl std::fmt::Debug for ClaimTag {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The key stays out of logs and summaries.
        f.debug_struct("ClaimTag")
            .field("bits", &self.bits)
            .finish_non_exhaustive()
    }
}

impl ClaimTag {
    /// Plain claims.
    pub const NONE: ClaimTag = ClaimTag {
        bits: 0,
        key: [0; 32],
    };

    /// Tags of `bits` symbols (1 ..= [`MAX_TAG_BITS`]; 0 is [`ClaimTag::NONE`]) under keys
    /// derived from the commissioning `secret`; `None` for more than [`MAX_TAG_BITS`].
    pub fn new(bits: usize, secret: &[u8]) -> Option<ClaimTag> {
        if bits == 0 {
            return Some(ClaimTag::NONE);
        }
        if bits > MAX_TAG_BITS {
            return None;
        }
        let mut m = HmacSha256::new_from_slice(secret).expect("HMAC takes any key length");
        m.update(b"sdmg-ptch-key");
        Some(ClaimTag {
            bits: bits as u8,
            key: m.finalize().into_bytes().into(),
        })
    }

    /// b [symbols].
    pub fn bits(&self) -> usize {
        self.bits.into()
    }

    /// Symbols of a claim with its tag.
    pub fn claim_bits(&self) -> usize {
        CLAIM_BITS + self.bits()
    }

    /// Symbols of a claim in its own slot with its tag.
    pub fn slot_claim_bits(&self) -> usize {
        SLOT_CLAIM_BITS + self.bits()
    }

    /// The tag of the claim's symbols `claim` in period `period`, in its low b bits.
    fn tag(&self, claim: &Bits, id: u8, period: u64) -> u64 {
        let mut k = HmacSha256::new_from_slice(&self.key).expect("HMAC takes any key length");
        k.update(b"sdmg-der-key");
        k.update(&u32::from(id).to_le_bytes());
        let der_key: [u8; 32] = k.finalize().into_bytes().into();
        let mut m = HmacSha256::new_from_slice(&der_key).expect("HMAC takes any key length");
        m.update(b"sdmg-claim");
        m.update(&period.to_le_bytes());
        m.update(&[claim.len() as u8]);
        for byte in claim.to_bytes() {
            m.update(&[byte]);
        }
        let mac = m.finalize().into_bytes();
        let first = u64::from_be_bytes(mac[..8].try_into().expect("32-byte MAC"));
        first >> (64 - self.bits())
    }

    /// The symbols of `claim` in period `period`: the claim, then its tag.
    pub fn encode(&self, claim: &Claim, period: u64) -> Bits {
        let mut b = claim.encode();
        if self.bits > 0 {
            let tag = self.tag(&b, claim.id, period);
            b.push_uint(tag, self.bits());
        }
        b
    }

    /// The symbols of `claim` in its own slot in period `period`: the claim without its id,
    /// then the tag of the whole claim (the same tag as [`ClaimTag::encode`]'s).
    pub fn encode_in_slot(&self, claim: &Claim, period: u64) -> Bits {
        let mut b = claim.encode_in_slot();
        if self.bits > 0 {
            let tag = self.tag(&claim.encode(), claim.id, period);
            b.push_uint(tag, self.bits());
        }
        b
    }

    /// Decodes the claim of DER `id` in its own slot in period `period` and checks its tag.
    pub fn decode_in_slot(&self, bits: &Bits, id: u8, period: u64) -> Result<Claim, FrameError> {
        check_frame(bits, self.slot_claim_bits())?;
        let claim = Claim::decode_in_slot(&bits.slice(0, SLOT_CLAIM_BITS), id)?;
        if self.bits > 0 {
            let sent = bits
                .uint(SLOT_CLAIM_BITS, self.bits())
                .expect("length checked");
            if sent ^ self.tag(&claim.encode(), id, period) != 0 {
                return Err(FrameError::Tag);
            }
        }
        Ok(claim)
    }

    /// The claim of DER `id` of a reception in its slot in period `period`.
    pub(crate) fn receive_in_slot(
        &self,
        r: &Reception,
        id: u8,
        period: u64,
    ) -> Result<Claim, Dropped> {
        Dropped::check(r).and_then(|()| {
            self.decode_in_slot(&r.bits, id, period)
                .map_err(Dropped::frame)
        })
    }

    /// Decodes a claim of period `period` and checks its tag.
    pub fn decode(&self, bits: &Bits, period: u64) -> Result<Claim, FrameError> {
        if self.bits == 0 {
            return Claim::decode(bits);
        }
        check_frame(bits, self.claim_bits())?;
        let body = bits.slice(0, CLAIM_BITS);
        let claim = Claim::decode(&body)?;
        let sent = bits.uint(CLAIM_BITS, self.bits()).expect("length checked");
        let expected = self.tag(&body, claim.id, period);
        if sent ^ expected != 0 {
            return Err(FrameError::Tag);
        }
        Ok(claim)
    }

    /// The claim of a reception in period `period`: clean symbols, the frame, its CRC and
    /// its tag.
    pub(crate) fn receive(&self, r: &Reception, period: u64) -> Result<Claim, Dropped> {
        Dropped::check(r).and_then(|()| self.decode(&r.bits, period).map_err(Dropped::frame))
    }
}

/// Symbols of a claim: preamble + id + capacity + CRC.
pub const CLAIM_BITS: usize = PREAMBLE.len() + ID_BITS + WIDE_CAPACITY_BITS + CRC_BITS;
/// Symbols of a claim in its own slot: preamble + capacity + CRC (the id is the slot's).
pub const SLOT_CLAIM_BITS: usize = PREAMBLE.len() + WIDE_CAPACITY_BITS + CRC_BITS;
/// Symbols of an announcement besides its link bits: preamble and CRC.
pub const ANNOUNCE_OVERHEAD_BITS: usize = PREAMBLE.len() + CRC_BITS;

/// Symbols of the announcement among `intervals` (M) slots, one per commissioned DER.
pub fn announce_bits(intervals: usize) -> usize {
    ANNOUNCE_OVERHEAD_BITS + LinkCoding::for_slots(intervals).field_bits()
}

/// The most links an announcement lists when it lists them ([`LinkCoding::List`]).
pub const LINK_LIST: usize = 6;

/// How an announcement among `M` slots carries its links to the `M − 1` other slots: the
/// shorter of a bit per other slot and a list of at most [`LINK_LIST`] of them. A DER with
/// more linked neighbours lists those of the largest claims (the sets the selection picks are
/// made of them); the link of a pair is kept when either end reports it, so a graph of listed
/// links is a subgraph of the true one, and a set connected in it is connected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkCoding {
    /// One bit per other slot.
    Bitmap {
        /// M − 1.
        others: usize,
    },
    /// A count of `count_bits` bits, then `LINK_LIST` indices of `index_bits` bits (the
    /// unused ones zero).
    List {
        /// M − 1.
        others: usize,
        count_bits: usize,
        index_bits: usize,
    },
}

impl LinkCoding {
    /// The coding among `m` slots.
    pub fn for_slots(m: usize) -> LinkCoding {
        let others = m.saturating_sub(1);
        let index_bits = bits_for(others);
        let count_bits = bits_for(LINK_LIST + 1);
        if count_bits + LINK_LIST * index_bits < others {
            LinkCoding::List {
                others,
                count_bits,
                index_bits,
            }
        } else {
            LinkCoding::Bitmap { others }
        }
    }

    /// Symbols of the link field.
    pub fn field_bits(&self) -> usize {
        match *self {
            LinkCoding::Bitmap { others } => others,
            LinkCoding::List {
                count_bits,
                index_bits,
                ..
            } => count_bits + LINK_LIST * index_bits,
        }
    }

    /// The most links the field carries.
    pub fn capacity(&self) -> usize {
        match *self {
            LinkCoding::Bitmap { others } => others,
            LinkCoding::List { .. } => LINK_LIST,
        }
    }

    /// The field for `links`, a bit per other slot (a list keeps the first
    /// [`LinkCoding::capacity`] links).
    fn encode(&self, links: &Bits) -> Bits {
        let LinkCoding::List {
            count_bits,
            index_bits,
            ..
        } = *self
        else {
            return *links;
        };
        let listed: Vec<usize> = links
            .iter()
            .enumerate()
            .filter(|&(_, b)| b)
            .map(|(i, _)| i)
            .take(LINK_LIST)
            .collect();
        let mut field = Bits::new();
        field.push_uint(listed.len() as u64, count_bits);
        for k in 0..LINK_LIST {
            field.push_uint(listed.get(k).map_or(0, |&i| i as u64), index_bits);
        }
        field
    }

    /// The links, a bit per other slot, of a field; `None` when it is no field of this
    /// coding (a count beyond the list, an index beyond the slots, indices out of order, or
    /// an unused index not zero).
    fn decode(&self, field: &Bits) -> Option<Bits> {
        let LinkCoding::List {
            others,
            count_bits,
            index_bits,
        } = *self
        else {
            return Some(*field);
        };
        let count = field.uint(0, count_bits)? as usize;
        if count > LINK_LIST {
            return None;
        }
        let mut links: Bits = std::iter::repeat_n(false, others).collect();
        let mut last = None;
        for k in 0..LINK_LIST {
            let i = field.uint(count_bits + k * index_bits, index_bits)? as usize;
            if k >= count {
                if i != 0 {
                    return None;
                }
                continue;
            }
            if i >= others || last.is_some_and(|l| l >= i) {
                return None;
            }
            links.flip(i);
            last = Some(i);
        }
        Some(links)
    }
}

/// Bits of an index in `0..n` (at least 1).
fn bits_for(n: usize) -> usize {
    (usize::BITS - n.saturating_sub(1).leading_zeros()).max(1) as usize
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

    /// The [`SLOT_CLAIM_BITS`] symbols sent in the sender's own slot: the id is left out,
    /// but the CRC covers it, so a claim heard in another DER's slot fails.
    pub fn encode_in_slot(&self) -> Bits {
        let mut fields = Bits::new();
        self.push_fields(&mut fields);
        let mut b: Bits = PREAMBLE.into_iter().collect();
        b.push_uint(self.capacity.code().into(), WIDE_CAPACITY_BITS);
        b.push_uint(crc8(fields.iter()).into(), CRC_BITS);
        b
    }

    /// Decodes the claim of DER `id` sent in its own slot, preamble included.
    pub fn decode_in_slot(bits: &Bits, id: u8) -> Result<Claim, FrameError> {
        check_frame(bits, SLOT_CLAIM_BITS)?;
        let at = PREAMBLE.len();
        let code = bits.uint(at, WIDE_CAPACITY_BITS).expect("length checked") as u16;
        let claim = Claim {
            id,
            capacity: WideCapacity::from_code(code).expect("12-bit field"),
        };
        let mut fields = Bits::new();
        claim.push_fields(&mut fields);
        let crc = bits
            .uint(at + WIDE_CAPACITY_BITS, CRC_BITS)
            .expect("length checked");
        if u64::from(crc8(fields.iter())) != crc {
            return Err(FrameError::Crc);
        }
        Ok(claim)
    }

    /// Decodes a claim, preamble included (a reception's claim: [`ClaimTag::receive`]).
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
    /// The CRC over the implicit fields (slot, claim, the roster by slot) and the link field.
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
        let field = LinkCoding::for_slots(identified.len()).encode(&self.links);
        let mut b: Bits = PREAMBLE.into_iter().collect();
        b.extend_from(&field);
        let crc = Self::crc(slot, &self.claim, identified, &field);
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
        let coding = LinkCoding::for_slots(link_bits.saturating_add(1));
        // Saturating: no frame is that long, so an absurd `link_bits` is a length error.
        let n = ANNOUNCE_OVERHEAD_BITS.saturating_add(coding.field_bits());
        check_frame(bits, n)?;
        let field = bits.slice(PREAMBLE.len(), n - CRC_BITS);
        let crc = bits.uint(n - CRC_BITS, CRC_BITS).expect("length checked");
        if u64::from(Self::crc(slot, &claim, identified, &field)) != crc {
            return Err(FrameError::Crc);
        }
        // A field that passed its CRC but is no list of this coding is as corrupt.
        let links = coding.decode(&field).ok_or(FrameError::Crc)?;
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

    /// A tagged claim decodes under the same key and period; another key, another period,
    /// another id or capacity, a flipped tag bit, or the tag left off (zeros, as a device
    /// that imitates a claim without the key sends it) is refused.
    #[test]
    fn a_claim_tag_binds_key_period_and_contents() {
        let tag = ClaimTag::new(16, b"secret").unwrap();
        assert_eq!(tag.bits(), 16);
        assert_eq!(tag.claim_bits(), CLAIM_BITS + 16);
        let c = Claim::new(4, 2900.0).unwrap();
        let b = tag.encode(&c, 7);
        assert_eq!(b.len(), CLAIM_BITS + 16);
        assert_eq!(b.slice(0, CLAIM_BITS), c.encode());
        assert_eq!(tag.decode(&b, 7), Ok(c));
        assert_eq!(tag.decode(&b, 8), Err(FrameError::Tag));
        let other = ClaimTag::new(16, b"other").unwrap();
        assert_eq!(other.decode(&b, 7), Err(FrameError::Tag));
        for i in CLAIM_BITS..b.len() {
            let mut e = b;
            e.flip(i);
            assert_eq!(tag.decode(&e, 7), Err(FrameError::Tag), "bit {i}");
        }
        let forged = Claim::new(4, 9000.0).unwrap();
        let mut zeros = forged.encode();
        zeros.push_uint(0, 16);
        assert_eq!(tag.decode(&zeros, 7), Err(FrameError::Tag));
        // Another DER's key: the same claim bits under id 5 get another tag.
        let five = Claim::new(5, 2900.0).unwrap();
        assert_ne!(
            tag.encode(&five, 7).slice(CLAIM_BITS, CLAIM_BITS + 16),
            b.slice(CLAIM_BITS, CLAIM_BITS + 16)
        );
        // Lengths: the plain claim is not a tagged one, nor the reverse.
        assert!(matches!(
            tag.decode(&c.encode(), 7),
            Err(FrameError::Length { .. })
        ));
        assert!(matches!(
            ClaimTag::NONE.decode(&b, 7),
            Err(FrameError::Length { .. })
        ));
        assert_eq!(ClaimTag::NONE.encode(&c, 7), c.encode());
        // 1 to 64 bits; 0 is none.
        assert_eq!(ClaimTag::new(0, b"secret"), Some(ClaimTag::NONE));
        assert!(ClaimTag::new(64, b"secret").is_some());
        assert!(ClaimTag::new(65, b"secret").is_none());
        let wide = ClaimTag::new(64, b"secret").unwrap();
        assert_eq!(wide.decode(&wide.encode(&c, 0), 0), Ok(c));
        // The key stays out of Debug.
        assert_eq!(format!("{tag:?}"), "ClaimTag { bits: 16, .. }");
    }

    /// A claim in its own slot carries no id; heard as another DER's, or with any symbol
    /// flipped, its CRC fails; its tag is the contention claim's.
    #[test]
    fn slot_claims_are_bound_to_their_slot() {
        let c = Claim::new(37, 2900.0).unwrap();
        let b = c.encode_in_slot();
        assert_eq!(b.len(), SLOT_CLAIM_BITS);
        assert_eq!(Claim::decode_in_slot(&b, 37), Ok(c));
        for other in [0, 36, 38, 255] {
            assert_eq!(
                Claim::decode_in_slot(&b, other),
                Err(FrameError::Crc),
                "{other}"
            );
        }
        for i in PREAMBLE.len()..SLOT_CLAIM_BITS {
            let mut e = b;
            e.flip(i);
            assert_eq!(
                Claim::decode_in_slot(&e, 37),
                Err(FrameError::Crc),
                "bit {i}"
            );
        }
        let tag = ClaimTag::new(16, b"secret").unwrap();
        let tb = tag.encode_in_slot(&c, 7);
        assert_eq!(tb.len(), tag.slot_claim_bits());
        assert_eq!(tag.decode_in_slot(&tb, 37, 7), Ok(c));
        assert_eq!(tag.decode_in_slot(&tb, 37, 8), Err(FrameError::Tag));
        assert_eq!(
            tb.slice(SLOT_CLAIM_BITS, tb.len()),
            tag.encode(&c, 7).slice(CLAIM_BITS, CLAIM_BITS + 16)
        );
        assert_eq!(ClaimTag::NONE.encode_in_slot(&c, 7), b);
        assert_eq!(ClaimTag::NONE.decode_in_slot(&b, 37, 3), Ok(c));
    }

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

    /// Up to 40 slots the links are a bit per other slot; beyond, a list of at most six,
    /// which decodes to the same bits; a malformed list is refused.
    #[test]
    fn links_are_listed_where_a_list_is_shorter() {
        assert_eq!(LinkCoding::for_slots(9), LinkCoding::Bitmap { others: 8 });
        assert_eq!(LinkCoding::for_slots(40), LinkCoding::Bitmap { others: 39 });
        assert_eq!(LinkCoding::for_slots(41).field_bits(), 3 + 6 * 6);
        let list = LinkCoding::for_slots(255);
        assert_eq!(
            list,
            LinkCoding::List {
                others: 254,
                count_bits: 3,
                index_bits: 8
            }
        );
        assert_eq!((list.field_bits(), list.capacity()), (51, LINK_LIST));
        assert_eq!(announce_bits(255), 61);
        assert_eq!(LinkCoding::for_slots(64).field_bits(), 3 + 6 * 6);
        // The coding's length never exceeds the bitmap's, and grows as log M beyond 40.
        for m in 2..=256 {
            assert!(LinkCoding::for_slots(m).field_bits() < m, "{m}");
        }
        let mut links: Bits = std::iter::repeat_n(false, 254).collect();
        for i in [0, 3, 100, 253] {
            links.flip(i);
        }
        let field = list.encode(&links);
        assert_eq!(field.len(), 51);
        assert_eq!(list.decode(&field), Some(links));
        // Repeated, out of order, beyond the slots, a count beyond the list, a stray index.
        let field_of = |count: u64, indices: &[u64]| {
            let mut b = Bits::new();
            b.push_uint(count, 3);
            for k in 0..LINK_LIST {
                b.push_uint(indices.get(k).copied().unwrap_or(0), 8);
            }
            b
        };
        assert_eq!(list.decode(&field_of(2, &[3, 3])), None, "a repeated index");
        assert_eq!(list.decode(&field_of(2, &[9, 3])), None, "out of order");
        assert_eq!(
            list.decode(&field_of(1, &[254])),
            None,
            "index 254 of 254 others"
        );
        assert_eq!(list.decode(&field_of(7, &[])), None, "seven of six");
        assert_eq!(
            list.decode(&field_of(0, &[5])),
            None,
            "an unused index not zero"
        );
        assert_eq!(
            list.decode(&field_of(2, &[3, 9])).map(|b| b.get(9)),
            Some(Some(true))
        );
        // Through the frame: encoded in slot 7 of 255, decoded as the same announcement.
        let claim = Claim::new(8, 3000.0).unwrap();
        let ids: Vec<Option<Claim>> = (1..=255u32).map(|id| Claim::new(id, 1000.0).ok()).collect();
        let a = Announcement { claim, links };
        let b = a.encode(7, &ids);
        assert_eq!(b.len(), 61);
        assert_eq!(Announcement::decode(&b, 7, 254, claim, &ids), Ok(a));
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
