//! Fuzz targets of the power-talk decoders: whatever symbols a receiver hears, decoding
//! never panics, and a frame it accepts is exactly the encoding of what it returns (so a
//! CRC-checked frame is never misread as another one). Cases per target:
//! [`crate::fuzz::cases`] (`SDMG_FUZZ_CASES`, default 256); docs/security.md has the long run.

use crate::powertalk::bits::{Bits, MAX_BITS};
use crate::powertalk::capacity::WideCapacity;
use crate::powertalk::frame::{
    CONTENTION_FRAME_BITS, Capacity, ContentionFrame, FrameError, TOKEN_OVERHEAD_BITS, TokenMessage,
};
use crate::powertalk::phy::{Detector, PhyTiming};
use crate::powertalk::resilient::frames::{
    Announcement, CLAIM_BITS, Claim, ClaimTag, frame_shaped,
};
use crate::powertalk::rx::{Amplitude, FrameRx};
use crate::time::{Instant, Span};
use proptest::prelude::*;

/// Any bit string a [`Bits`] can hold.
fn any_bits() -> impl Strategy<Value = Bits> {
    prop::collection::vec(any::<bool>(), 0..=MAX_BITS).prop_map(|v| v.into_iter().collect())
}

/// A valid frame with a few bits flipped, some cut off or some added: the inputs that get
/// past the length and preamble checks to the CRC and the fields.
fn damaged(frame: Bits) -> impl Strategy<Value = Bits> {
    (
        prop::collection::vec(0..frame.len(), 0..4),
        0..=frame.len(),
        prop::collection::vec(any::<bool>(), 0..3),
    )
        .prop_map(move |(flips, keep, extra)| {
            let mut b = frame.slice(0, keep);
            for i in flips {
                b.flip(i);
            }
            b.extend_from(&extra.into_iter().collect());
            b
        })
}

fn any_claim() -> impl Strategy<Value = Claim> {
    (any::<u8>(), 0u16..4096).prop_map(|(id, code)| Claim {
        id,
        capacity: WideCapacity::from_code(code).expect("12-bit code"),
    })
}

/// Lengths of link rows: mostly in the range of real rows, sometimes absurd.
fn any_row_bits() -> impl Strategy<Value = usize> {
    prop_oneof![8 => 0usize..=MAX_BITS, 1 => any::<usize>()]
}

fn config() -> ProptestConfig {
    ProptestConfig::with_cases(crate::fuzz::cases())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn fuzz_contention_frame_decode(
        bits in prop_oneof![
            any_bits(),
            (any::<u8>(), 0..=Capacity::MAX_CODE).prop_flat_map(|(id, code)| damaged(
                ContentionFrame { id, capacity: Capacity::from_code(code).unwrap() }.encode()
            )),
        ],
    ) {
        match ContentionFrame::decode(&bits) {
            Ok(frame) => prop_assert_eq!(frame.encode(), bits),
            Err(FrameError::Length { expected, got }) => {
                prop_assert_eq!((expected, got), (CONTENTION_FRAME_BITS, bits.len()));
            }
            Err(e) => prop_assert!(matches!(e, FrameError::Preamble | FrameError::Crc), "{e}"),
        }
    }

    #[test]
    fn fuzz_token_message_decode(
        bits in any_bits(), sender in any::<u8>(), row_bits in any_row_bits(),
    ) {
        match TokenMessage::decode(&bits, sender, row_bits) {
            Ok(m) => {
                prop_assert_eq!(bits.len(), row_bits + TOKEN_OVERHEAD_BITS);
                prop_assert_eq!(m.links.len(), row_bits);
                prop_assert_eq!(m.encode(sender), bits);
            }
            Err(FrameError::Length { got, .. }) => prop_assert_eq!(got, bits.len()),
            Err(e) => prop_assert_eq!(e, FrameError::Crc),
        }
    }

    #[test]
    fn fuzz_claim_decode(
        bits in prop_oneof![any_bits(), any_claim().prop_flat_map(|c| damaged(c.encode()))],
    ) {
        match Claim::decode(&bits) {
            Ok(claim) => prop_assert_eq!(claim.encode(), bits),
            Err(FrameError::Length { expected, got }) => {
                prop_assert_eq!((expected, got), (CLAIM_BITS, bits.len()));
            }
            Err(e) => prop_assert!(matches!(e, FrameError::Preamble | FrameError::Crc), "{e}"),
        }
    }

    #[test]
    fn fuzz_announcement_decode(
        bits in any_bits(),
        slot in prop_oneof![0usize..300, any::<usize>()],
        link_bits in any_row_bits(),
        claim in any_claim(),
        identified in prop::collection::vec(prop::option::of(any_claim()), 0..40),
    ) {
        match Announcement::decode(&bits, slot, link_bits, claim, &identified) {
            Ok(a) => {
                prop_assert_eq!(a.claim, claim);
                prop_assert_eq!(a.links.len(), link_bits);
                prop_assert_eq!(a.encode(slot, &identified), bits);
            }
            Err(FrameError::Length { got, .. }) => prop_assert_eq!(got, bits.len()),
            Err(e) => prop_assert!(matches!(e, FrameError::Preamble | FrameError::Crc), "{e}"),
        }
    }

    /// From bus samples to symbols: any sample values (NaN and infinities included), on any
    /// baseline and threshold, give one reception of exactly the frame's length, and the frame
    /// checks on it never panic.
    #[test]
    fn fuzz_frame_rx_samples(
        symbols in 2usize..=64, // every frame has at least its preamble
        known in prop::option::of(any::<f64>()),
        baseline in any::<f64>(),
        threshold in any::<f64>(),
        band in any::<f64>(),
        midpoint in any::<bool>(),
        samples in prop::collection::vec(any::<f64>(), 0..=64 * 4 + 8),
    ) {
        // 4 samples per symbol, the first in the guard.
        let sample = Span::from_nanos(100_000);
        let phy = PhyTiming { symbol: sample.times(4), amplitude: 0.5, guard: sample };
        let det = Detector { baseline, threshold, band, midpoint };
        let amplitude = known.map_or(Amplitude::Preamble, Amplitude::Known);
        let mut rx = FrameRx::new(&phy, &det, Instant::ZERO, symbols, amplitude);
        let mut received = Vec::new();
        for (k, &v) in samples.iter().enumerate() {
            if let Some(r) = rx.push(Instant::ZERO + sample.times(k), v) {
                received.push((k, r));
            }
        }
        // The last symbol completes at the first sample from the frame's end.
        let complete = samples.len() > 4 * symbols;
        prop_assert_eq!(received.len(), usize::from(complete));
        prop_assert_eq!(rx.is_done(), complete);
        if let Some((k, r)) = received.first() {
            prop_assert_eq!(*k, 4 * symbols);
            prop_assert_eq!(r.bits.len(), symbols);
            let _ = frame_shaped(r);
            let _ = ClaimTag::NONE.receive(r, 0);
            let _ = ClaimTag::new(16, b"k").expect("16 bits").receive(r, 3);
            let _ = ContentionFrame::decode(&r.bits);
        }
    }
}
