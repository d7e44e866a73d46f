//! Fuzz targets of the power-talk decoders: whatever bits a decoder is given, decoding never
//! panics, and a frame it accepts is exactly the encoding of what it returns (so a
//! CRC-checked frame is never misread as another one). The receiver's target, on bus samples,
//! is a unit test (`src/powertalk/tests/fuzz.rs`). Cases per target:
//! [`sdmg_agent::fuzz::cases`] (`SDMG_FUZZ_CASES`, default 256); docs/security.md has the long
//! run.

use proptest::prelude::*;
use sdmg_agent::powertalk::bits::{Bits, MAX_BITS};
use sdmg_agent::powertalk::capacity::WideCapacity;
use sdmg_agent::powertalk::frame::{
    CONTENTION_FRAME_BITS, Capacity, ContentionFrame, FrameError, TOKEN_OVERHEAD_BITS, TokenMessage,
};
use sdmg_agent::powertalk::resilient::frames::{Announcement, CLAIM_BITS, Claim};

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

/// What decoding `bits` as a frame of `len` symbols with a preamble and a CRC may give:
/// `reencoded`, the accepted frame's encoding, is `bits` itself; a length error names `len`
/// and the length given; anything else is a preamble or CRC error.
fn fixed_length(
    reencoded: Result<Bits, FrameError>,
    bits: &Bits,
    len: usize,
) -> Result<(), TestCaseError> {
    match reencoded {
        Ok(frame) => prop_assert_eq!(&frame, bits),
        Err(FrameError::Length { expected, got }) => {
            prop_assert_eq!((expected, got), (len, bits.len()));
        }
        Err(e) => prop_assert!(matches!(e, FrameError::Preamble | FrameError::Crc), "{e}"),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(sdmg_agent::fuzz::cases()))]

    #[test]
    fn fuzz_contention_frame_decode(
        bits in prop_oneof![
            any_bits(),
            (any::<u8>(), 0..=Capacity::MAX_CODE).prop_flat_map(|(id, code)| damaged(
                ContentionFrame { id, capacity: Capacity::from_code(code).unwrap() }.encode()
            )),
        ],
    ) {
        let decoded = ContentionFrame::decode(&bits);
        fixed_length(decoded.map(|f| f.encode()), &bits, CONTENTION_FRAME_BITS)?;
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
        fixed_length(Claim::decode(&bits).map(|c| c.encode()), &bits, CLAIM_BITS)?;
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
}
