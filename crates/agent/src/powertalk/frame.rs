//! Frame layouts of the power-talk channel, each protected by a CRC-8 so that a corrupted
//! or collided frame is dropped, never misread.
//!
//! Contention frame (CSMA phase), [`CONTENTION_FRAME_BITS`] = 28 symbols:
//!
//! ```text
//!  0 1 2         9 10             19 20           27
//! +-+-+-----------+----------------+---------------+
//! |1|0|  id (8)   | capacity (10)  |   CRC-8 (8)   |   CRC over id ‖ capacity
//! +-+-+-----------+----------------+---------------+
//!  preamble
//! ```
//!
//! Token message (contention-free phase) of the DER at position `k` of the roster of `U`
//! heard DERs (ascending id), [`token_message_bits`]`(k, U)` = `(U − 1 − k) + 16` symbols:
//!
//! ```text
//! +---------------------------+------------+-----------+
//! | links (U − 1 − k)         | digest (8) | CRC-8 (8) |   CRC over [sender id] ‖ links ‖ digest
//! +---------------------------+------------+-----------+
//! ```
//!
//! Link bit `j` is 1 when the sender has the DER at position `k + 1 + j` as a wireless
//! neighbour: each edge is sent once, by its lower-id end. The sender id is not sent; it is
//! known from the schedule and enters the CRC as an implicit field, so a message received in
//! the wrong token slot (receivers disagreeing on the schedule) always fails the CRC (the
//! difference is a burst of at most 8 bits). The digest is
//! [`view::message_digest`](crate::powertalk::view::message_digest) of the sender's roster,
//! id and links. Token messages carry no preamble: their receivers use the amplitude learned
//! from the same DER's contention frame.

use crate::powertalk::bits::Bits;
use crate::powertalk::crc::{CRC_BITS, crc8};

/// Preamble of the contention frame. Its first symbol is a 1 so that colliding transmitters
/// add up on the bus (`+k·a_eff`) while carrier sensing; `1 0` lets the receiver learn the
/// amplitude `â = (s_0 − s_1)/2` independently of a baseline error `(s_0 + s_1)/2`.
pub const PREAMBLE: [bool; 2] = [true, false];
/// Width of the DER id field [bits]: ids 0..=255.
pub const ID_BITS: usize = 8;
/// Width of the capacity field [bits].
pub const CAPACITY_BITS: usize = 10;
/// Quantization step of P_{u,M} [W]: 10 W is 1 % of the smallest capacity of the case study
/// (1 kW), and 10 bits cover 0..=10.23 kW.
pub const CAPACITY_STEP: f64 = 10.0;
/// Width of the view-digest field of a token message [bits].
pub const DIGEST_BITS: usize = 8;
/// b_c, symbols of a contention frame: preamble + id + capacity + CRC = 28.
pub const CONTENTION_FRAME_BITS: usize = PREAMBLE.len() + ID_BITS + CAPACITY_BITS + CRC_BITS;
/// Fixed part (digest + CRC) of a token message [bits].
pub const TOKEN_OVERHEAD_BITS: usize = DIGEST_BITS + CRC_BITS;

/// Link bits of the token message at roster `position` among `members` DERs: one per DER
/// after it in the roster.
pub fn token_row_bits(position: usize, members: usize) -> usize {
    members.saturating_sub(position + 1)
}

/// Symbols of the token message at roster `position` among `members` DERs.
pub fn token_message_bits(position: usize, members: usize) -> usize {
    token_row_bits(position, members) + TOKEN_OVERHEAD_BITS
}

/// Symbols of all token messages of `members` DERs: `U·16 + U(U − 1)/2`.
pub fn token_phase_bits(members: usize) -> usize {
    members * TOKEN_OVERHEAD_BITS + members * members.saturating_sub(1) / 2
}

/// Why a frame cannot be encoded or was not accepted.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FrameError {
    #[error("DER id {0} does not fit in {ID_BITS} bits")]
    Id(u32),
    #[error("capacity {0} W is not a finite number in 0..=10230 W")]
    Capacity(f64),
    #[error("capacity {0} W is not a finite number in 0 ..= 1 000 000 W")]
    WideCapacity(f64),
    #[error("frame of {got} symbols, expected {expected}")]
    Length { expected: usize, got: usize },
    #[error("preamble is not 1 0")]
    Preamble,
    #[error("CRC mismatch")]
    Crc,
    /// A tagged claim whose tag does not match ([`crate::powertalk::resilient::frames::ClaimTag`]).
    #[error("authentication tag mismatch")]
    Tag,
}

/// P_{u,M} quantized in steps of [`CAPACITY_STEP`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Capacity(u16);

impl Capacity {
    /// Largest code.
    pub const MAX_CODE: u16 = (1 << CAPACITY_BITS) - 1;

    /// The nearest code to `watts` [W]; an error when not finite, negative or above
    /// `MAX_CODE·CAPACITY_STEP` (+ half a step).
    pub fn from_watts(watts: f64) -> Result<Capacity, FrameError> {
        let code = (watts / CAPACITY_STEP).round();
        if !(0.0..=f64::from(Self::MAX_CODE)).contains(&code) {
            return Err(FrameError::Capacity(watts));
        }
        Ok(Capacity(code as u16))
    }

    pub fn from_code(code: u16) -> Option<Capacity> {
        (code <= Self::MAX_CODE).then_some(Capacity(code))
    }

    pub fn code(self) -> u16 {
        self.0
    }

    /// The quantized capacity [W]; every DER, the sender included, should use this value.
    pub fn watts(self) -> f64 {
        f64::from(self.0) * CAPACITY_STEP
    }
}

/// The contention-phase frame of one DER: its id and P_{u,M}.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ContentionFrame {
    pub id: u8,
    pub capacity: Capacity,
}

impl ContentionFrame {
    /// The frame of DER `id` with capacity `watts` [W], validated.
    pub fn new(id: u32, watts: f64) -> Result<ContentionFrame, FrameError> {
        Ok(ContentionFrame {
            id: u8::try_from(id).map_err(|_| FrameError::Id(id))?,
            capacity: Capacity::from_watts(watts)?,
        })
    }

    fn payload(&self) -> Bits {
        let mut b = Bits::new();
        b.push_uint(self.id.into(), ID_BITS);
        b.push_uint(self.capacity.code().into(), CAPACITY_BITS);
        b
    }

    /// The [`CONTENTION_FRAME_BITS`] symbols, preamble first.
    pub fn encode(&self) -> Bits {
        let payload = self.payload();
        let mut b: Bits = PREAMBLE.into_iter().collect();
        b.extend_from(&payload);
        b.push_uint(crc8(payload.iter()).into(), CRC_BITS);
        b
    }

    /// Decodes the symbols of a contention frame, preamble included.
    pub fn decode(bits: &Bits) -> Result<ContentionFrame, FrameError> {
        if bits.len() != CONTENTION_FRAME_BITS {
            return Err(FrameError::Length {
                expected: CONTENTION_FRAME_BITS,
                got: bits.len(),
            });
        }
        if bits.slice(0, PREAMBLE.len()).iter().ne(PREAMBLE) {
            return Err(FrameError::Preamble);
        }
        let at = PREAMBLE.len();
        let payload = bits.slice(at, at + ID_BITS + CAPACITY_BITS);
        let crc = bits
            .uint(at + payload.len(), CRC_BITS)
            .expect("length checked");
        if u64::from(crc8(payload.iter())) != crc {
            return Err(FrameError::Crc);
        }
        let field = |at, width| payload.uint(at, width).expect("length checked");
        Ok(ContentionFrame {
            id: field(0, ID_BITS) as u8,
            capacity: Capacity::from_code(field(ID_BITS, CAPACITY_BITS) as u16)
                .expect("10-bit field"),
        })
    }
}

/// The token-phase message of one DER: its links to the DERs after it in the roster and its
/// view digest.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TokenMessage {
    /// Link bit j: neighbour of the DER at roster position `k + 1 + j`.
    pub links: Bits,
    /// Low [`DIGEST_BITS`] bits of the sender's view digest.
    pub digest: u8,
}

impl TokenMessage {
    fn crc(sender: u8, links: &Bits, digest: u8) -> u8 {
        let mut implicit = Bits::new();
        implicit.push_uint(sender.into(), ID_BITS);
        crc8(
            implicit
                .iter()
                .chain(links.iter())
                .chain((0..DIGEST_BITS).rev().map(|k| (digest >> k) & 1 == 1)),
        )
    }

    /// The symbols sent by DER `sender`.
    pub fn encode(&self, sender: u8) -> Bits {
        let mut b = self.links;
        b.push_uint(self.digest.into(), DIGEST_BITS);
        b.push_uint(Self::crc(sender, &self.links, self.digest).into(), CRC_BITS);
        b
    }

    /// Decodes the message expected from `sender` with `row_bits` link bits.
    pub fn decode(bits: &Bits, sender: u8, row_bits: usize) -> Result<TokenMessage, FrameError> {
        // Saturating: no frame is that long, so an absurd `row_bits` is a length error.
        let expected = row_bits.saturating_add(TOKEN_OVERHEAD_BITS);
        if bits.len() != expected {
            return Err(FrameError::Length {
                expected,
                got: bits.len(),
            });
        }
        let links = bits.slice(0, row_bits);
        let digest = bits.uint(row_bits, DIGEST_BITS).expect("length checked") as u8;
        let crc = bits
            .uint(row_bits + DIGEST_BITS, CRC_BITS)
            .expect("length checked");
        if u64::from(Self::crc(sender, &links, digest)) != crc {
            return Err(FrameError::Crc);
        }
        Ok(TokenMessage { links, digest })
    }
}
