//! One DER in one CSMA round of the resilient channel (the main round or a recovery round).
//!
//! The MAC is the paper's ([`Contention`]); what differs from
//! [`crate::powertalk::station::ContentionStation`]:
//! - **differential carrier sensing**: a slot is busy when the mean of its `n` samples after
//!   the guard exceeds the mean of the `n` samples just before the slot by `θ`. A drift of the
//!   bus (a load step during the channel) moves both means alike, so the slot grid survives it;
//! - **midpoint decisions** ([`Detector::midpoint`]): the symbols of a claim are decided
//!   against the midpoint of its own preamble;
//! - a DER without a claim to send (already heard, or not contending) only listens.
//!
//! Every busy interval, received or dropped, is logged in order: the announcement schedule is
//! built from their sequence, which every DER whose carrier sensing is right sees alike.

use crate::powertalk::mac::{Contention, ContentionTiming};
use crate::powertalk::phy::{Burst, Detector, PhyTiming, WindowMean};
use crate::powertalk::resilient::frames::{Claim, ClaimTag};
use crate::powertalk::rx::{Amplitude, FrameRx};
use crate::powertalk::station::{CsmaStation, Dropped};
use crate::time::{Instant, Span};

/// The mean of the last `n` samples (the reference of differential carrier sensing).
#[derive(Clone, Debug, PartialEq)]
pub struct Recent {
    samples: Vec<f64>,
    next: usize,
    filled: bool,
}

impl Recent {
    /// A window of the last `n ≥ 1` samples.
    pub fn new(n: usize) -> Recent {
        Recent {
            samples: vec![0.0; n.max(1)],
            next: 0,
            filled: false,
        }
    }

    pub fn push(&mut self, v: f64) {
        self.samples[self.next] = v;
        self.next += 1;
        if self.next == self.samples.len() {
            self.next = 0;
            self.filled = true;
        }
    }

    /// The mean of the samples held, `None` before the first.
    pub fn mean(&self) -> Option<f64> {
        let held = if self.filled {
            &self.samples[..]
        } else {
            &self.samples[..self.next]
        };
        (!held.is_empty()).then(|| held.iter().sum::<f64>() / held.len() as f64)
    }
}

/// One busy interval of a round as this DER saw it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Busy {
    /// Start of the interval (of the claim's first symbol).
    pub start: Instant,
    /// â, the learned amplitude [V].
    pub amplitude: f64,
    pub result: Result<Claim, Dropped>,
    /// This DER transmitted in this interval.
    pub own: bool,
}

/// One DER in one round.
#[derive(Clone, Debug)]
pub struct RoundStation {
    phy: PhyTiming,
    det: Detector,
    slot: Span,
    mac: Contention,
    own: Option<Claim>,
    recent: Recent,
    /// Mean of the `n` samples before the slot being sensed [V].
    reference: Option<f64>,
    sense: WindowMean,
    rx: Option<FrameRx>,
    burst: Option<Burst>,
    log: Vec<Busy>,
    /// The claims' tag and the tertiary period it covers.
    tag: ClaimTag,
    period: u64,
}

impl CsmaStation for RoundStation {
    fn mac_mut(&mut self) -> &mut Contention {
        &mut self.mac
    }

    fn rx_mut(&mut self) -> &mut Option<FrameRx> {
        &mut self.rx
    }

    /// Differential: the slot's mean against the mean just before it.
    fn slot_busy(&self) -> bool {
        self.det.step_busy(self.sense.mean(), self.reference)
    }

    fn sense(&mut self, t: Instant, v: f64) {
        self.sense.push(t, v);
    }

    fn reception(&self, start: Instant) -> FrameRx {
        let bits = self.tag.claim_bits();
        FrameRx::new(&self.phy, &self.det, start, bits, Amplitude::Preamble)
    }

    fn open_slot(&mut self, start: Instant) {
        self.reference = self.recent.mean();
        self.sense = WindowMean::new(start + self.phy.guard, start + self.slot);
    }

    /// A DER without a claim only listens.
    fn transmit(&mut self, start: Instant) {
        if let Some(own) = self.own {
            let bits = self.tag.encode(&own, self.period);
            self.burst = Some(Burst::new(&self.phy, start, bits));
        }
    }
}

impl RoundStation {
    /// The round starting at `start`. With `own` the DER contends with back-off `counter`
    /// (uniform in `[0, B − 1]`, drawn by the caller); without it, it only listens. `recent`
    /// holds the last samples before `start`. Claims carry `tag` for tertiary period
    /// `period` ([`ClaimTag`]; [`ClaimTag::NONE`]: plain claims).
    pub fn new(
        phy: &PhyTiming,
        params: ContentionTiming,
        det: Detector,
        start: Instant,
        own: Option<(Claim, u64)>,
        recent: Recent,
        (tag, period): (ClaimTag, u64),
    ) -> RoundStation {
        let counter = own.map_or(u64::MAX, |(_, c)| c);
        let mut s = RoundStation {
            phy: *phy,
            det,
            slot: params.slot,
            mac: Contention::new(params, start, counter),
            own: own.map(|(c, _)| c),
            recent,
            reference: None,
            sense: WindowMean::new(start, start),
            rx: None,
            burst: None,
            log: Vec::with_capacity(16),
            tag,
            period,
        };
        s.begin(s.mac.current());
        s
    }

    /// One bus-voltage sample `v` [V] at `t`.
    pub fn handle_sample(&mut self, t: Instant, v: f64) {
        self.follow_mac(t, v);
        self.recent.push(v);
        if let Some(rx) = &mut self.rx
            && let Some(r) = rx.push(t, v)
        {
            let start = rx.start();
            let result = self.tag.receive(&r, self.period);
            let own = self.burst.is_some_and(|b| b.start() == start);
            self.log.push(Busy {
                start,
                amplitude: r.amplitude,
                result,
                own,
            });
            self.rx = None;
        }
    }

    /// Deviation of the droop reference at `t` [V] (divide by r_u for a CSC's current).
    #[inline]
    pub fn deviation(&self, t: Instant) -> f64 {
        self.burst.map_or(0.0, |b| b.deviation(t))
    }

    /// Whether this DER transmitted, and from when.
    pub fn sent_at(&self) -> Option<Instant> {
        self.burst.map(|b| b.start())
    }

    /// End of the round.
    pub fn end(&self) -> Instant {
        self.mac.end()
    }

    /// The busy intervals so far, in order.
    pub fn log(&self) -> &[Busy] {
        &self.log
    }

    /// Hands over the recent samples to the next round.
    pub fn into_recent(self) -> Recent {
        self.recent
    }
}
