//! The announcement phase of the resilient channel: one slot per commissioned DER, in id
//! order, each of the same length.
//!
//! The schedule depends only on the commissioned ids and on the phase's start, *not* on what
//! any DER decoded or sensed in the rounds: a DER that missed a claim, or sensed a busy
//! interval the others did not (the tail of a load step crossing the threshold), still sends
//! and listens in the right slots, so a miss cannot shift anybody's messages (the paper
//! protocol's token schedule depends on the roster). A DER sends in its slot when its own
//! claim got through; the slots of DERs that did not, or are off the bus, stay silent. Slots
//! that would end after the channel's deadline are left out by everyone alike.

use crate::powertalk::bits::Bits;
use crate::powertalk::phy::{Burst, Detector, PhyTiming};
use crate::powertalk::resilient::frames::{Announcement, Claim, announce_bits, frame_shaped};
use crate::powertalk::rx::{Amplitude, FrameRx};
use crate::powertalk::station::Dropped;
use crate::time::{Instant, Span};

/// The announcement slots of `M` busy intervals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnnounceSchedule {
    start: Instant,
    intervals: usize,
    slot: Span,
    /// T^w − T^s after the last slot, before the next reference window.
    tail: Span,
    symbol: Span,
    usable: usize,
}

impl AnnounceSchedule {
    /// `intervals` (M) slots from `start`, each of the message, the settling `settle` (T^s)
    /// and the guard, then the quiet `tail` (T^w − T^s), the whole ending by `deadline`.
    pub fn new(
        phy: &PhyTiming,
        start: Instant,
        intervals: usize,
        (settle, tail): (Span, Span),
        deadline: Instant,
    ) -> AnnounceSchedule {
        let slot = phy.symbol.times(announce_bits(intervals)) + settle + phy.guard;
        let fit = deadline.span_since(start + tail).whole(slot) as usize;
        AnnounceSchedule {
            start,
            intervals,
            slot,
            tail,
            symbol: phy.symbol,
            usable: fit.min(intervals),
        }
    }

    /// M.
    pub fn intervals(&self) -> usize {
        self.intervals
    }

    /// Slots that fit before the deadline.
    pub fn usable(&self) -> usize {
        self.usable
    }

    /// Link bits of every announcement, M − 1.
    pub fn link_bits(&self) -> usize {
        self.intervals.saturating_sub(1)
    }

    /// Start of slot `j`.
    pub fn slot_start(&self, j: usize) -> Instant {
        self.start + self.slot.times(j)
    }

    /// Symbols of every announcement.
    pub fn bits(&self) -> usize {
        announce_bits(self.intervals)
    }

    /// End of the phase: of the last usable slot, guard included, and the quiet tail.
    pub fn end(&self) -> Instant {
        self.slot_start(self.usable) + self.tail
    }

    /// Symbol period.
    pub fn symbol(&self) -> Span {
        self.symbol
    }
}

/// What one slot carried at this DER.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SlotRx {
    /// An announcement, intact, from a DER that identified every interval as this one did.
    Decoded(Announcement),
    /// Nothing was sent (no step of θ on the bus).
    Empty,
    /// Something was sent but not accepted: garbled, or from a DER that identified the
    /// intervals otherwise.
    Garbled(Dropped),
    /// A well-formed frame (preamble, every symbol clear) in the slot of an interval whose
    /// claim this DER did not receive: it cannot check the message.
    Unverifiable,
    /// Energy without the shape of a frame in the slot of an interval whose claim this DER
    /// did not receive: a disturbance of the bus (a load step), not an announcement.
    Disturbed,
    /// This DER's own slot, its announcement intact on the bus.
    Own(Announcement),
    /// This DER's own slot, its announcement spoiled on the bus (a disturbance, or a slipped
    /// slot grid): its row is lost for the others too.
    OwnLost,
}

/// One DER in the announcement phase.
#[derive(Clone, Debug)]
pub struct AnnounceStation {
    phy: PhyTiming,
    det: Detector,
    schedule: AnnounceSchedule,
    /// The claim received for each interval, if any.
    claims: Vec<Option<Claim>>,
    own: Option<(usize, Announcement)>,
    burst: Option<Burst>,
    next: usize,
    rx: Option<FrameRx>,
    slots: Vec<SlotRx>,
    /// The symbols of every slot that passed the symbol checks, to check them again once a
    /// missed claim is repaired.
    received: Vec<Option<Bits>>,
}

impl AnnounceStation {
    /// `claims`: the claim this DER received for each interval; `own`: the interval it owns
    /// and its announcement, if any.
    pub fn new(
        phy: &PhyTiming,
        det: Detector,
        schedule: AnnounceSchedule,
        claims: Vec<Option<Claim>>,
        own: Option<(usize, Announcement)>,
    ) -> AnnounceStation {
        let burst = own
            .filter(|&(j, _)| j < schedule.usable())
            .map(|(j, a)| Burst::new(phy, schedule.slot_start(j), a.encode(j, &claims)));
        AnnounceStation {
            phy: *phy,
            det,
            schedule,
            claims,
            own,
            burst,
            next: 0,
            rx: None,
            slots: Vec::with_capacity(schedule.usable()),
            received: Vec::with_capacity(schedule.usable()),
        }
    }

    /// One bus-voltage sample `v` [V] at `t`.
    pub fn handle_sample(&mut self, t: Instant, v: f64) {
        while self.rx.is_none() && self.next < self.schedule.usable() {
            let start = self.schedule.slot_start(self.next);
            if t < start {
                return;
            }
            // Its own slot too: a DER receives its own announcement from the bus, and counts
            // its own row only if it survived there, as the others do.
            self.rx = Some(FrameRx::new(
                &self.phy,
                &self.det,
                start,
                self.schedule.bits(),
                Amplitude::Preamble,
            ));
        }
        let Some(rx) = &mut self.rx else { return };
        let Some(r) = rx.push(t, v) else { return };
        // NaN (no samples) counts as nothing sent.
        let slot = if r.swing.is_nan() || r.swing < self.det.threshold {
            SlotRx::Empty
        } else if let Some(claim) = self.claims.get(self.next).copied().flatten() {
            match Dropped::check(&r).and_then(|()| {
                Announcement::decode(
                    &r.bits,
                    self.next,
                    self.schedule.link_bits(),
                    claim,
                    &self.claims,
                )
                .map_err(Dropped::frame)
            }) {
                Ok(a) => SlotRx::Decoded(a),
                Err(e) => SlotRx::Garbled(e),
            }
        } else if frame_shaped(&r) {
            SlotRx::Unverifiable
        } else {
            SlotRx::Disturbed
        };
        let slot = match (self.own, slot) {
            (Some((j, a)), SlotRx::Decoded(_)) if j == self.next => SlotRx::Own(a),
            (Some((j, _)), _) if j == self.next => SlotRx::OwnLost,
            (_, slot) => slot,
        };
        self.slots.push(slot);
        self.received
            .push((!r.swing.is_nan() && Dropped::check(&r).is_ok()).then_some(r.bits));
        self.rx = None;
        self.next += 1;
    }

    /// Checks every received slot again against `claims`, this DER's roster after the
    /// repair rounds sent the claims of slots `resent` again: a slot whose sender's claim was
    /// missed can now be checked, and a row is also accepted when bound to the roster without
    /// some of the claims sent again (its sender needed them too: it reported no link to
    /// those DERs, whose own rows report them).
    pub fn recheck(&mut self, claims: Vec<Option<Claim>>, resent: &[usize]) {
        let resent: Vec<usize> = resent
            .iter()
            .copied()
            .filter(|&r| r < claims.len())
            .collect();
        self.claims = claims;
        for (j, slot) in self.slots.iter_mut().enumerate() {
            let own = self.own.is_some_and(|(i, _)| i == j);
            let (Some(bits), Some(claim), false) = (self.received[j], self.claims[j], own) else {
                continue;
            };
            if !matches!(
                slot,
                SlotRx::Decoded(_) | SlotRx::Garbled(_) | SlotRx::Unverifiable
            ) {
                continue;
            }
            let link_bits = self.schedule.link_bits();
            // The sender's own claim is in its row whatever it missed.
            let others: Vec<usize> = resent.iter().copied().filter(|&r| r != j).collect();
            let mut result = Announcement::decode(&bits, j, link_bits, claim, &self.claims)
                .map_err(Dropped::frame);
            for without in rosters_without(&self.claims, &others) {
                if result.is_ok() {
                    break;
                }
                if let Ok(a) = Announcement::decode(&bits, j, link_bits, claim, &without) {
                    result = Ok(a);
                }
            }
            *slot = match result {
                Ok(a) => SlotRx::Decoded(a),
                Err(e) => SlotRx::Garbled(e),
            };
        }
    }

    /// Deviation of the droop reference at `t` [V].
    #[inline]
    pub fn deviation(&self, t: Instant) -> f64 {
        self.burst.map_or(0.0, |b| b.deviation(t))
    }

    /// The slots so far, in order.
    pub fn slots(&self) -> &[SlotRx] {
        &self.slots
    }

    pub fn schedule(&self) -> &AnnounceSchedule {
        &self.schedule
    }

    /// End of the phase.
    pub fn end(&self) -> Instant {
        self.schedule.end()
    }

    /// The symbols this DER sent, if any.
    pub fn message(&self) -> Option<&Bits> {
        self.burst.as_ref().map(Burst::bits)
    }
}

/// The rosters `claims` without each non-empty subset of the slots `resent` (every subset of
/// up to [`RESENT_SUBSETS`] slots; beyond, each slot alone and all of them).
fn rosters_without(claims: &[Option<Claim>], resent: &[usize]) -> Vec<Vec<Option<Claim>>> {
    let n = resent.len();
    let subsets: Vec<Vec<usize>> = if n <= RESENT_SUBSETS {
        (1..1usize << n)
            .map(|mask| (0..n).filter(|i| mask & (1 << i) != 0).collect())
            .collect()
    } else {
        (0..n).map(|i| vec![i]).chain([(0..n).collect()]).collect()
    };
    subsets
        .into_iter()
        .map(|subset| {
            let mut without = claims.to_vec();
            for i in subset {
                without[resent[i]] = None;
            }
            without
        })
        .collect()
}

/// Repair rounds whose every combination [`AnnounceStation::recheck`] tries: 4 (15 rosters).
const RESENT_SUBSETS: usize = 4;

#[cfg(test)]
mod tests {
    use super::*;

    fn roster(n: usize) -> Vec<Option<Claim>> {
        (0..n)
            .map(|k| Some(Claim::new(k as u32 + 1, 1000.0).unwrap()))
            .collect()
    }

    /// Which slots each roster lacks.
    fn lacking(rosters: &[Vec<Option<Claim>>]) -> Vec<Vec<usize>> {
        rosters
            .iter()
            .map(|r| (0..r.len()).filter(|&k| r[k].is_none()).collect())
            .collect()
    }

    #[test]
    fn up_to_four_claims_sent_again_every_subset_is_tried() {
        let got = lacking(&rosters_without(&roster(9), &[2, 7]));
        assert_eq!(got, [vec![2], vec![7], vec![2, 7]]);
        assert_eq!(rosters_without(&roster(9), &[0, 3, 5, 8]).len(), 15);
    }

    /// Beyond four (and beyond 32, where a bit mask of u32 would run out), each alone and
    /// all of them.
    #[test]
    fn beyond_four_each_alone_and_all() {
        let resent: Vec<usize> = (0..40).collect();
        let got = lacking(&rosters_without(&roster(40), &resent));
        assert_eq!(got.len(), 41);
        for (i, lack) in got.iter().take(40).enumerate() {
            assert_eq!(lack, &[i]);
        }
        assert_eq!(got[40], resent);
    }
}
