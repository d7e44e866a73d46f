//! CRC-8 over bit strings: the integrity check of every power-talk frame.
//!
//! Generator `g(x) = x^8 + x^5 + x^3 + x^2 + x + 1` (0x2F, the CRC-8/AUTOSAR polynomial),
//! initial register 0xFF, final XOR 0xFF, bits fed most significant first, no reflection.
//! Why this one (see docs/powertalk.md, "Integrity check"):
//! - any degree-8 generator with a non-zero constant term detects every error burst of
//!   length ≤ 8 (a collided or mistimed field of one byte, such as a wrong implicit sender
//!   id, is always caught);
//! - `g` has the factor `x + 1`, so every odd number of bit errors is detected;
//! - its Hamming distance is 4 (all 1-, 2- and 3-bit errors detected) for up to 119 data
//!   bits, which covers every frame of this crate up to 104 DERs; among the common 8-bit
//!   generators with that property it has the fewest undetectable 4-bit patterns for the
//!   26-bit contention codeword (101, vs 110 for 0x07);
//! - a random (e.g. collided) codeword passes with probability 2^-8.
//!
//! The non-zero initial register makes the all-zero codeword invalid.

/// The generator polynomial without its x^8 term.
pub const CRC8_POLY: u8 = 0x2F;
/// Initial register value.
pub const CRC8_INIT: u8 = 0xFF;
/// Final XOR.
pub const CRC8_XOROUT: u8 = 0xFF;
/// Width of the check [bits].
pub const CRC_BITS: usize = 8;

/// The CRC-8 of a bit sequence, bits in transmission order.
pub fn crc8(bits: impl IntoIterator<Item = bool>) -> u8 {
    let mut reg = CRC8_INIT;
    for b in bits {
        let feedback = (reg >> 7 == 1) ^ b;
        reg <<= 1;
        if feedback {
            reg ^= CRC8_POLY;
        }
    }
    reg ^ CRC8_XOROUT
}

/// The CRC-8 of bytes, each most significant bit first.
pub fn crc8_bytes(bytes: &[u8]) -> u8 {
    crc8(
        bytes
            .iter()
            .flat_map(|&byte| (0..8).rev().map(move |k| (byte >> k) & 1 == 1)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catalogue_check_value() {
        // CRC-8/AUTOSAR in the CRC catalogue: check = 0xDF for "123456789".
        assert_eq!(crc8_bytes(b"123456789"), 0xDF);
    }

    /// Syndrome of a single-bit error at each position of an `n`-bit codeword whose last 8
    /// bits are the CRC: an error pattern is undetected iff its syndromes XOR to zero.
    fn syndromes(data_bits: usize) -> Vec<u8> {
        let n = data_bits + CRC_BITS;
        (0..n)
            .map(|i| {
                // CRC is affine: the syndrome of e is crc(d ^ e_d) ^ crc(d) ^ e_c, independent
                // of d, so compute it at d = 0.
                let base = crc8((0..data_bits).map(|_| false));
                if i < data_bits {
                    crc8((0..data_bits).map(|j| j == i)) ^ base
                } else {
                    1 << (n - 1 - i)
                }
            })
            .collect()
    }

    #[test]
    fn hamming_distance_four_up_to_119_data_bits() {
        for data_bits in [18, 24, 40, 64, 119] {
            let s = syndromes(data_bits);
            let n = s.len();
            let mut seen = std::collections::HashSet::new();
            for &x in &s {
                assert_ne!(x, 0, "1-bit error undetected");
                assert!(seen.insert(x), "2-bit error undetected ({data_bits})");
            }
            for i in 0..n {
                for j in i + 1..n {
                    let x = s[i] ^ s[j];
                    assert!(
                        !(0..n).any(|k| k != i && k != j && s[k] == x),
                        "3-bit error undetected ({data_bits})"
                    );
                }
            }
        }
        // And the bound is tight: at 120 data bits two syndromes coincide.
        let s = syndromes(120);
        let unique: std::collections::HashSet<_> = s.iter().collect();
        assert!(unique.len() < s.len());
    }

    #[test]
    fn odd_weight_errors_are_detected() {
        // x + 1 divides g: every syndrome has odd parity, so an odd number XORs to non-zero.
        assert!(syndromes(200).iter().all(|s| s.count_ones() % 2 == 1));
    }
}
