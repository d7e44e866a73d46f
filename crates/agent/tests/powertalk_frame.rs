//! Tests of the power-talk frames: the layouts and the capacity code, round trips of every
//! field, and the CRC-8 catching low-weight errors, bursts, random corruption and a token
//! message heard in the wrong sender's slot.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sdmg_agent::powertalk::bits::Bits;
use sdmg_agent::powertalk::frame::{
    CONTENTION_FRAME_BITS, Capacity, ContentionFrame, FrameError, PREAMBLE, TOKEN_OVERHEAD_BITS,
    TokenMessage, token_message_bits, token_phase_bits, token_row_bits,
};

/// Bits protected by the contention frame's CRC: everything after the preamble.
const PROTECTED: std::ops::Range<usize> = PREAMBLE.len()..CONTENTION_FRAME_BITS;

fn random_frame(rng: &mut ChaCha8Rng) -> ContentionFrame {
    ContentionFrame {
        id: rng.random(),
        capacity: Capacity::from_code(rng.random_range(0..=Capacity::MAX_CODE)).unwrap(),
    }
}

/// All error patterns of weight 1..=3 within `range`.
fn low_weight_patterns(range: std::ops::Range<usize>) -> Vec<Vec<usize>> {
    let v: Vec<usize> = range.collect();
    let mut out = Vec::new();
    for (a, &i) in v.iter().enumerate() {
        out.push(vec![i]);
        for (b, &j) in v.iter().enumerate().skip(a + 1) {
            out.push(vec![i, j]);
            for &k in &v[b + 1..] {
                out.push(vec![i, j, k]);
            }
        }
    }
    out
}

/// All bursts of length 1..=8 within `range`: first and last bit flipped, any inner bits.
fn bursts(range: std::ops::Range<usize>) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    for len in 1..=8usize {
        for start in range.start..=range.end.saturating_sub(len) {
            let inner = len.saturating_sub(2);
            for mask in 0..(1u32 << inner) {
                let mut p = vec![start];
                p.extend(
                    (0..inner)
                        .filter(|&j| mask >> j & 1 == 1)
                        .map(|j| start + 1 + j),
                );
                if len > 1 {
                    p.push(start + len - 1);
                }
                out.push(p);
            }
        }
    }
    out
}

fn corrupt(bits: &Bits, pattern: &[usize]) -> Bits {
    let mut b = *bits;
    for &i in pattern {
        b.flip(i);
    }
    b
}

#[test]
fn layout_lengths() {
    assert_eq!(CONTENTION_FRAME_BITS, 28);
    assert_eq!(TOKEN_OVERHEAD_BITS, 16);
    assert_eq!(token_row_bits(0, 9), 8);
    assert_eq!(token_row_bits(8, 9), 0);
    assert_eq!(token_message_bits(3, 9), 21);
    assert_eq!(
        token_phase_bits(9),
        (0..9).map(|k| token_message_bits(k, 9)).sum::<usize>()
    );
    assert_eq!(token_phase_bits(9), 180);
    assert_eq!(token_phase_bits(0), 0);
    // The longest message of 256 DERs fits a Bits.
    assert!(token_message_bits(0, 256) <= sdmg_agent::powertalk::bits::MAX_BITS);
}

#[test]
fn capacity_quantization() {
    assert_eq!(Capacity::from_watts(0.0).unwrap().code(), 0);
    assert_eq!(Capacity::from_watts(3804.9).unwrap().watts(), 3800.0);
    assert_eq!(Capacity::from_watts(3805.1).unwrap().watts(), 3810.0);
    assert_eq!(Capacity::from_watts(10234.0).unwrap().code(), 1023);
    for bad in [-5.1, 10235.1, f64::NAN, f64::INFINITY] {
        assert!(Capacity::from_watts(bad).is_err(), "{bad}");
    }
    assert_eq!(Capacity::from_code(1024), None);
    assert_eq!(ContentionFrame::new(256, 1000.0), Err(FrameError::Id(256)));
}

#[test]
fn contention_frame_round_trips_every_field_value() {
    for id in 0..=255u8 {
        for code in [0, 1, 511, 512, 1022, 1023, u16::from(id) * 4] {
            let f = ContentionFrame {
                id,
                capacity: Capacity::from_code(code).unwrap(),
            };
            let bits = f.encode();
            assert_eq!(bits.len(), CONTENTION_FRAME_BITS);
            assert_eq!(bits.get(0), Some(true));
            assert_eq!(bits.get(1), Some(false));
            assert_eq!(ContentionFrame::decode(&bits), Ok(f));
        }
    }
    let f = ContentionFrame::new(7, 2500.0).unwrap();
    let short = f.encode().slice(0, 27);
    assert!(matches!(
        ContentionFrame::decode(&short),
        Err(FrameError::Length { .. })
    ));
}

#[test]
fn contention_frame_detects_low_weight_errors_and_bursts() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut patterns = low_weight_patterns(PROTECTED);
    patterns.extend(bursts(PROTECTED));
    assert_eq!(patterns.len(), 26 + 325 + 2600 + 2559);
    for _ in 0..32 {
        let bits = random_frame(&mut rng).encode();
        for p in &patterns {
            assert_eq!(
                ContentionFrame::decode(&corrupt(&bits, p)),
                Err(FrameError::Crc),
                "{p:?}"
            );
        }
        // The preamble is checked on its own.
        for i in 0..PREAMBLE.len() {
            assert_eq!(
                ContentionFrame::decode(&corrupt(&bits, &[i])),
                Err(FrameError::Preamble)
            );
        }
    }
}

#[test]
fn random_corruption_passes_at_two_to_the_minus_eight() {
    // A uniformly random non-zero error pattern on the 26 protected bits is undetected iff
    // it is a codeword: (2^18 − 1)/(2^26 − 1) ≈ 2^-8.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let trials = 400_000u32;
    let mut passed = 0u32;
    for _ in 0..trials {
        let bits = random_frame(&mut rng).encode();
        let mut b = bits;
        let mut pattern = 0u32;
        while pattern == 0 {
            pattern = rng.random_range(0..1 << 26);
        }
        for j in 0..26 {
            if pattern >> j & 1 == 1 {
                b.flip(PREAMBLE.len() + j);
            }
        }
        if ContentionFrame::decode(&b).is_ok() {
            passed += 1;
        }
    }
    let p = f64::from((1u32 << 18) - 1) / f64::from((1u32 << 26) - 1);
    let mean = p * f64::from(trials);
    let sd = (mean * (1.0 - p)).sqrt();
    assert!(
        (f64::from(passed) - mean).abs() < 5.0 * sd,
        "{passed} undetected, expected {mean:.0} ± {sd:.0}"
    );
}

fn random_links(rng: &mut ChaCha8Rng, n: usize) -> Bits {
    (0..n).map(|_| rng.random_bool(0.5)).collect()
}

#[test]
fn token_message_round_trips() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for row_bits in [0, 1, 5, 8, 100, 255] {
        let m = TokenMessage {
            links: random_links(&mut rng, row_bits),
            digest: rng.random(),
        };
        let bits = m.encode(42);
        assert_eq!(bits.len(), row_bits + TOKEN_OVERHEAD_BITS);
        assert_eq!(TokenMessage::decode(&bits, 42, row_bits), Ok(m));
        assert!(matches!(
            TokenMessage::decode(&bits, 42, row_bits + 1),
            Err(FrameError::Length { .. })
        ));
    }
}

#[test]
fn token_message_detects_errors_bursts_and_a_wrong_sender() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for row_bits in [0, 8, 40] {
        let m = TokenMessage {
            links: random_links(&mut rng, row_bits),
            digest: rng.random(),
        };
        let bits = m.encode(9);
        let n = bits.len();
        let mut patterns = low_weight_patterns(0..n);
        patterns.extend(bursts(0..n));
        for p in &patterns {
            assert_eq!(
                TokenMessage::decode(&corrupt(&bits, p), 9, row_bits),
                Err(FrameError::Crc),
                "{row_bits} {p:?}"
            );
        }
        // Decoded in another DER's token slot: always rejected.
        for sender in 0..=255u8 {
            let bits = m.encode(sender);
            for other in (0..=255u8).filter(|&o| o != sender) {
                assert_eq!(
                    TokenMessage::decode(&bits, other, row_bits),
                    Err(FrameError::Crc)
                );
            }
        }
    }
}
