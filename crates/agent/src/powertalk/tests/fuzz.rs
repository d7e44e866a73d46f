//! Fuzz target of the power-talk receiver: whatever samples it hears on the bus, it gives one
//! reception of exactly the frame's length, and the frame checks on it (the crate's own among
//! them) never panic. The decoders' targets are in `tests/powertalk_fuzz.rs`. Cases:
//! [`crate::fuzz::cases`] (`SDMG_FUZZ_CASES`, default 256); docs/security.md has the long run.

use crate::powertalk::frame::ContentionFrame;
use crate::powertalk::phy::{Detector, PhyTiming};
use crate::powertalk::resilient::frames::{ClaimTag, frame_shaped};
use crate::powertalk::rx::{Amplitude, FrameRx};
use crate::time::{Instant, Span};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(crate::fuzz::cases()))]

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
