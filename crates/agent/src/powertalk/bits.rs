//! Fixed-capacity bit strings: the symbols of one power-talk frame, in transmission order.
//!
//! Fields are written most significant bit first. A [`Bits`] lives on the stack (no heap
//! allocation), so a receiver can be created speculatively in every CSMA slot.

use std::fmt;

/// Capacity of a [`Bits`] [bits]. The longest frame of this crate is a token message of the
/// first of 256 DERs: 255 link bits + 8 digest bits + 8 CRC bits = 271 bits.
pub const MAX_BITS: usize = 320;

const WORDS: usize = MAX_BITS / 64;

/// A bit string of at most [`MAX_BITS`] bits.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Bits {
    words: [u64; WORDS],
    len: u16,
}

impl Bits {
    /// The empty string.
    pub const fn new() -> Bits {
        Bits {
            words: [0; WORDS],
            len: 0,
        }
    }

    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Appends one bit.
    ///
    /// # Panics
    /// When the string already holds [`MAX_BITS`] bits: frame lengths are bounded by the
    /// layout constants, so this is a programming error, not bad input.
    pub fn push(&mut self, bit: bool) {
        let i = self.len();
        assert!(i < MAX_BITS, "Bits overflow: more than {MAX_BITS} bits");
        if bit {
            self.words[i / 64] |= 1 << (i % 64);
        }
        self.len += 1;
    }

    /// Appends the `width` low bits of `value`, most significant first.
    pub fn push_uint(&mut self, value: u64, width: usize) {
        debug_assert!(width <= 64);
        for k in (0..width).rev() {
            self.push((value >> k) & 1 == 1);
        }
    }

    /// Appends all bits of `other`.
    pub fn extend_from(&mut self, other: &Bits) {
        for b in other.iter() {
            self.push(b);
        }
    }

    /// Bit `i`, or `None` past the end.
    pub fn get(&self, i: usize) -> Option<bool> {
        (i < self.len()).then(|| (self.words[i / 64] >> (i % 64)) & 1 == 1)
    }

    /// Inverts bit `i` (no-op past the end); used to inject errors in tests and studies.
    pub fn flip(&mut self, i: usize) {
        if i < self.len() {
            self.words[i / 64] ^= 1 << (i % 64);
        }
    }

    /// The unsigned field of `width` bits starting at bit `at`, or `None` if it does not fit.
    pub fn uint(&self, at: usize, width: usize) -> Option<u64> {
        if width > 64 || at + width > self.len() {
            return None;
        }
        Some((at..at + width).fold(0, |acc, i| (acc << 1) | u64::from(self.bit(i))))
    }

    /// The bits in `start..end` (clamped to the string).
    pub fn slice(&self, start: usize, end: usize) -> Bits {
        let end = end.min(self.len());
        (start.min(end)..end).map(|i| self.bit(i)).collect()
    }

    pub fn iter(&self) -> impl ExactSizeIterator<Item = bool> + '_ {
        (0..self.len()).map(|i| self.bit(i))
    }

    /// Number of ones.
    pub fn count_ones(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// The bytes of the string, packed most significant bit first and zero-padded: the
    /// canonical form hashed by the view digests.
    pub fn to_bytes(&self) -> impl Iterator<Item = u8> + '_ {
        (0..self.len().div_ceil(8)).map(|k| {
            (0..8).fold(0u8, |acc, j| {
                (acc << 1) | u8::from(self.get(8 * k + j).unwrap_or(false))
            })
        })
    }

    fn bit(&self, i: usize) -> bool {
        (self.words[i / 64] >> (i % 64)) & 1 == 1
    }
}

impl FromIterator<bool> for Bits {
    fn from_iter<I: IntoIterator<Item = bool>>(iter: I) -> Bits {
        let mut b = Bits::new();
        for bit in iter {
            b.push(bit);
        }
        b
    }
}

impl From<&[bool]> for Bits {
    fn from(bits: &[bool]) -> Bits {
        bits.iter().copied().collect()
    }
}

impl fmt::Debug for Bits {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Bits(")?;
        for b in self.iter() {
            f.write_str(if b { "1" } else { "0" })?;
        }
        write!(f, ")")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_round_trip_msb_first() {
        let mut b = Bits::new();
        b.push_uint(0b10, 2);
        b.push_uint(0xA5, 8);
        b.push_uint(1000, 10);
        assert_eq!(b.len(), 20);
        assert_eq!(b.uint(0, 2), Some(0b10));
        assert_eq!(b.uint(2, 8), Some(0xA5));
        assert_eq!(b.uint(10, 10), Some(1000));
        assert_eq!(b.uint(11, 10), None);
        assert_eq!(b.get(0), Some(true));
        assert_eq!(b.get(1), Some(false));
        assert_eq!(b.get(20), None);
        assert_eq!(format!("{:?}", b.slice(0, 4)), "Bits(1010)");
    }

    #[test]
    fn fills_to_capacity_across_words() {
        let b: Bits = (0..MAX_BITS).map(|i| i % 3 == 0).collect();
        assert_eq!(b.len(), MAX_BITS);
        assert!((0..MAX_BITS).all(|i| b.get(i) == Some(i % 3 == 0)));
        assert_eq!(b.count_ones(), MAX_BITS.div_ceil(3));
        let mut c = b;
        c.flip(200);
        assert_ne!(b, c);
        c.flip(200);
        assert_eq!(b, c);
    }

    #[test]
    #[should_panic(expected = "overflow")]
    fn overflow_panics() {
        let mut b: Bits = (0..MAX_BITS).map(|_| true).collect();
        b.push(false);
    }

    #[test]
    fn bytes_are_msb_first_zero_padded() {
        let mut b = Bits::new();
        b.push_uint(0xC3, 8);
        b.push_uint(0b101, 3);
        assert_eq!(b.to_bytes().collect::<Vec<_>>(), vec![0xC3, 0b1010_0000]);
    }
}
