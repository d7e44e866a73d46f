//! The main round of the resilient channel: one claim slot per commissioned DER, in id order.
//!
//! ```text
//!  t_c0         + T^cl          + 2·T^cl                        + U·T^cl
//!  | slot 0: claim | T^s | τ | slot 1: claim | T^s | τ | … | slot U − 1 | …
//!    the 1st commissioned id  the 2nd                         the U-th
//! ```
//!
//! The commissioned ids are known to every DER, so the schedule is too: no contention, no
//! collision and no carrier sensing, and the round costs `U·T^cl` however many DERs are on
//! the bus (the paper's CSMA needs a window `B` that grows as `U²` for a given probability
//! of no collision). A DER sends its claim in its own slot without its id, which the slot
//! gives and the CRC covers ([`Claim::encode_in_slot`]). Every DER, the sender included,
//! receives every slot from its own samples: a slot with a frame in it, received or dropped,
//! is logged as a busy interval, as a CSMA round logs them; a slot without one (its DER off
//! the bus, or not taking part) is not.

use crate::powertalk::phy::{Burst, Detector, PhyTiming};
use crate::powertalk::resilient::frames::{Claim, ClaimTag};
use crate::powertalk::resilient::ids::IdSet;
use crate::powertalk::resilient::round::Busy;
use crate::powertalk::rx::{Amplitude, FrameRx, Reception};
use crate::time::{Instant, Span};

/// One DER in the main round.
#[derive(Clone, Debug)]
pub struct ClaimSlots {
    phy: PhyTiming,
    det: Detector,
    start: Instant,
    /// T^cl, one slot: the claim, the settling T^s and the guard τ.
    slot: Span,
    /// T^w − T^s after the last slot, before the request slot's reference window.
    tail: Span,
    commissioned: IdSet,
    /// This DER's slot and claim, when it sends one.
    own: Option<(usize, Claim)>,
    /// The slot being received.
    k: usize,
    rx: Option<FrameRx>,
    burst: Option<Burst>,
    log: Vec<Busy>,
    /// The claims' tag and the tertiary period it covers.
    tag: ClaimTag,
    period: u64,
}

impl ClaimSlots {
    /// The round from `start` with slots of `(slot, tail)`: `slot` (T^cl) per `commissioned`
    /// id, then the quiet `tail`. With `own` this DER sends its claim in its slot (its id must
    /// be commissioned); without it, it only listens. Claims carry `tag` for tertiary period
    /// `period`.
    pub fn new(
        phy: &PhyTiming,
        det: Detector,
        start: Instant,
        (slot, tail): (Span, Span),
        commissioned: IdSet,
        own: Option<Claim>,
        (tag, period): (ClaimTag, u64),
    ) -> ClaimSlots {
        let own = own.and_then(|c| commissioned.rank(c.id).map(|k| (k, c)));
        let mut s = ClaimSlots {
            phy: *phy,
            det,
            start,
            slot,
            tail,
            commissioned,
            own,
            k: 0,
            rx: None,
            burst: own.map(|(k, c)| {
                Burst::new(phy, start + slot.times(k), tag.encode_in_slot(&c, period))
            }),
            log: Vec::with_capacity(commissioned.len()),
            tag,
            period,
        };
        s.open(0);
        s
    }

    fn slot_start(&self, k: usize) -> Instant {
        self.start + self.slot.times(k)
    }

    fn open(&mut self, k: usize) {
        self.k = k;
        self.rx = (k < self.commissioned.len()).then(|| {
            FrameRx::new(
                &self.phy,
                &self.det,
                self.slot_start(k),
                self.tag.slot_claim_bits(),
                Amplitude::Preamble,
            )
        });
    }

    /// One bus-voltage sample `v` [V] at `t`.
    pub fn handle_sample(&mut self, t: Instant, v: f64) {
        while self.k < self.commissioned.len() && t >= self.slot_start(self.k + 1) {
            self.open(self.k + 1);
        }
        if let Some(rx) = &mut self.rx
            && let Some(r) = rx.push(t, v)
        {
            self.close(&r);
            self.rx = None;
        }
    }

    /// Logs slot `k`'s reception unless nothing was sent in it.
    fn close(&mut self, r: &Reception) {
        if r.swing < self.det.threshold {
            return;
        }
        let id = self
            .commissioned
            .id(self.k)
            .expect("a slot per commissioned id");
        self.log.push(Busy {
            start: self.slot_start(self.k),
            amplitude: r.amplitude,
            result: self.tag.receive_in_slot(r, id, self.period),
            own: self.own.is_some_and(|(k, _)| k == self.k),
        });
    }

    /// Deviation of the droop reference at `t` [V] (divide by r_u for a CSC's current).
    #[inline]
    pub fn deviation(&self, t: Instant) -> f64 {
        self.burst.map_or(0.0, |b| b.deviation(t))
    }

    /// Whether this DER sent its claim, and from when.
    pub fn sent_at(&self) -> Option<Instant> {
        self.burst.map(|b| b.start())
    }

    /// End of the round, `U·T^cl + T^w − T^s` after its start.
    pub fn end(&self) -> Instant {
        self.slot_start(self.commissioned.len()) + self.tail
    }

    /// The slots with a frame in them so far, in order.
    pub fn log(&self) -> &[Busy] {
        &self.log
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::powertalk::phy::PhyParams;
    use crate::powertalk::resilient::frames::SLOT_CLAIM_BITS;

    const V0: f64 = 380.0;

    fn det() -> Detector {
        Detector {
            baseline: V0,
            threshold: 0.02,
            band: Detector::BAND,
            midpoint: true,
        }
    }

    /// Ids 2, 5 and 9 commissioned, 2 and 9 sending, on an ideal noiseless bus that adds
    /// every sender's deviation scaled by `a_eff/a^pt`: every station logs the two claims in
    /// slots 0 and 2, slot 1 (DER 5 silent) not at all, and the round lasts 3 slots.
    #[test]
    fn every_station_hears_every_slot_in_order() {
        let phy = PhyParams::PAPER.timing();
        let slot = phy.symbol.times(SLOT_CLAIM_BITS + 4) + phy.guard;
        let mut ids = IdSet::default();
        for id in [2, 5, 9] {
            ids.insert(id);
        }
        let start = Instant::ZERO + Span::from_secs(1.0);
        let claims = [
            Some(Claim::new(2, 1500.0).unwrap()),
            None,
            Some(Claim::new(9, 3200.0).unwrap()),
        ];
        let mut stations: Vec<ClaimSlots> = claims
            .iter()
            .map(|&own| {
                ClaimSlots::new(
                    &phy,
                    det(),
                    start,
                    (slot, Span::ZERO),
                    ids,
                    own,
                    (ClaimTag::NONE, 0),
                )
            })
            .collect();
        assert_eq!(stations[0].end(), start + slot.times(3));
        let dt = Span::from_secs(1e-4);
        let mut t = start;
        while t < stations[0].end() {
            let v = V0 + 0.25 * stations.iter().map(|s| s.deviation(t)).sum::<f64>();
            for s in &mut stations {
                s.handle_sample(t, v);
            }
            t = t + dt;
        }
        for (i, s) in stations.iter().enumerate() {
            let got: Vec<_> = s.log().iter().map(|b| (b.start, b.result, b.own)).collect();
            assert_eq!(
                got,
                [
                    (start, Ok(claims[0].unwrap()), i == 0),
                    (start + slot.times(2), Ok(claims[2].unwrap()), i == 2),
                ],
                "station {i}"
            );
        }
        assert_eq!(stations[1].sent_at(), None);
        assert_eq!(stations[2].sent_at(), Some(start + slot.times(2)));
    }
}
