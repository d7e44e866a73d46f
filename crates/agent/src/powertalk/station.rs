//! Sample-driven drivers of one DER through the two phases of the PTCh: they tie the MAC,
//! the carrier sensing, the modulator and the receivers together.
//!
//! Per primary sample at time `t` (every `T^pc`), for each DER, the simulator:
//! 1. measures the bus voltage `v` at the DER (with noise);
//! 2. calls `handle_sample(t, v)` on the DER's station of the current phase;
//! 3. applies `deviation(t)` to the droop reference (VSC) — or `deviation(t)/r_u` to the
//!    injected current (CSC) — for the primary period starting at `t`.
//!
//! ```
//! use sdmg_agent::powertalk::dimensioning::{PtchParams, dimension_layout};
//! use sdmg_agent::powertalk::frame::ContentionFrame;
//! use sdmg_agent::powertalk::phy::{Detector, PhyParams};
//! use sdmg_agent::powertalk::station::{ContentionStation, TokenStation};
//! use sdmg_agent::time::{Instant, Span};
//!
//! let phy = PhyParams::PAPER.timing();
//! let layout = dimension_layout(&PtchParams { ders: 2, ..PtchParams::PAPER }).unwrap();
//! let (v0, a_eff, t0) = (380.0, 0.25, Instant::from_secs(100.0));
//! let det = Detector::for_amplitude(v0, a_eff);
//! // Two DERs (ids 3 and 8, neighbours) with back-off counters 5 and 1 drawn by the caller.
//! let mut ders: Vec<ContentionStation> = [(3u8, 5u64), (8, 1)]
//!     .into_iter()
//!     .map(|(id, c)| {
//!         let own = ContentionFrame::new(id.into(), 2000.0).unwrap();
//!         ContentionStation::new(&phy, layout.contention().timing(), det, t0, c, own)
//!     })
//!     .collect();
//! // An ideal bus: each transmitter moves the voltage by a_eff per a^pt of deviation.
//! let bus = |dev: f64| v0 + dev * a_eff / phy.amplitude;
//! // Samples every T^pc = 0.1 ms.
//! let tpc = Span::from_secs(1e-4);
//! let mut t = t0;
//! let mut dev = 0.0;
//! while t < ders[0].end() {
//!     for d in &mut ders {
//!         d.handle_sample(t, bus(dev));
//!     }
//!     dev = ders.iter().map(|d| d.deviation(t)).sum();
//!     t = t + tpc;
//! }
//! let t_cf = ders[0].end();
//! let mut tokens: Vec<TokenStation> = ders
//!     .iter()
//!     .map(|d| {
//!         let heard: Vec<_> = d.heard().collect();
//!         TokenStation::new(&phy, det, t_cf, &heard, d.own_id(), |_| true)
//!     })
//!     .collect();
//! assert_eq!(tokens[0].view().roster().len(), 2);
//! while t < tokens[0].end() + Span::from_secs(1e-3) {
//!     for d in &mut tokens {
//!         d.handle_sample(t, bus(dev));
//!     }
//!     dev = tokens.iter().map(|d| d.deviation(t)).sum();
//!     t = t + tpc;
//! }
//! for d in &tokens {
//!     assert!(d.view().is_complete());
//!     assert_eq!(d.view().edges().collect::<Vec<_>>(), [(3, 8)]);
//! }
//! assert_eq!(tokens[0].view().digest(), tokens[1].view().digest());
//! ```

use crate::powertalk::bits::Bits;
use crate::powertalk::frame::{CONTENTION_FRAME_BITS, ContentionFrame, FrameError, TokenMessage};
use crate::powertalk::mac::{Contention, ContentionTiming, Interval, Outcome};
use crate::powertalk::phy::{Burst, CarrierSense, Detector, PhyTiming};
use crate::powertalk::rx::{Amplitude, Check, FrameRx, Reception};
use crate::powertalk::schedule::TokenSchedule;
use crate::powertalk::view::{Roster, View, message_digest};
use crate::time::{Instant, Span};

/// Why a received frame was dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dropped {
    /// The symbol-level collision rule fired.
    Collision,
    /// The preamble was wrong (or offset).
    Preamble,
    /// The amplitude was below the threshold θ.
    Weak,
    /// The CRC failed.
    Crc,
    /// A token message whose digest disagrees with this DER's roster.
    Digest,
}

impl Dropped {
    pub(crate) fn check(r: &Reception) -> Result<(), Dropped> {
        match r.check {
            Check::Clean => Ok(()),
            Check::Collision { .. } => Err(Dropped::Collision),
            Check::Preamble => Err(Dropped::Preamble),
            Check::Weak => Err(Dropped::Weak),
        }
    }

    pub(crate) fn frame(e: FrameError) -> Dropped {
        match e {
            FrameError::Preamble => Dropped::Preamble,
            _ => Dropped::Crc,
        }
    }
}

/// One frame received (or dropped) in the contention phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContentionRx {
    /// Start of the frame.
    pub start: Instant,
    /// â, its amplitude at this DER [V].
    pub amplitude: f64,
    pub result: Result<ContentionFrame, Dropped>,
}

/// A frame accepted in the contention phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Heard {
    pub frame: ContentionFrame,
    /// Start of the frame.
    pub start: Instant,
    /// â, its amplitude at this DER [V]; the token-phase receiver uses it.
    pub amplitude: f64,
}

/// A DER following one [`Contention`] with carrier sense and speculative reception: every
/// slot may be the start of a frame, so each interval starts a reception that an idle slot
/// abandons.
pub(crate) trait CsmaStation {
    fn mac_mut(&mut self) -> &mut Contention;
    /// The reception under way, if any.
    fn rx_mut(&mut self) -> &mut Option<FrameRx>;
    /// Carrier-sense decision at the end of the present [`Interval::Sense`] slot.
    fn slot_busy(&self) -> bool;
    /// Feeds the sample `v` [V] at `t` to carrier sense.
    fn sense(&mut self, t: Instant, v: f64);
    /// A reception of a frame that may start at `start`.
    fn reception(&self, start: Instant) -> FrameRx;
    /// Opens carrier sense on the slot starting at `start`.
    fn open_slot(&mut self, start: Instant);
    /// Starts sending this DER's frame (if it has one) at `start`.
    fn transmit(&mut self, start: Instant);

    /// Starts `interval`.
    fn begin(&mut self, interval: Interval) {
        match interval {
            // Every slot may turn out to be the start of a frame, whose first symbol window
            // [start + τ, start + T^pt) begins inside the slot: receive speculatively.
            Interval::Sense { start, .. } => {
                self.open_slot(start);
                *self.rx_mut() = Some(self.reception(start));
            }
            // The transmitter receives its own frame like everyone else: it counts only if
            // the frame survives on the bus (no collision).
            Interval::Transmit { start, .. } => {
                self.transmit(start);
                *self.rx_mut() = Some(self.reception(start));
            }
            Interval::Receive { .. } => {}
            Interval::Over { .. } => *self.rx_mut() = None,
        }
    }

    /// Closes every interval that ended by `t`, then feeds `v` [V] to the slot being sensed.
    fn follow_mac(&mut self, t: Instant, v: f64) {
        loop {
            let cur = self.mac_mut().current();
            if matches!(cur, Interval::Over { .. }) || t < cur.end() {
                break;
            }
            let sensing = matches!(cur, Interval::Sense { .. });
            let busy = sensing && self.slot_busy();
            if sensing && !busy {
                *self.rx_mut() = None;
            }
            let next = self.mac_mut().advance(busy);
            self.begin(next);
        }
        if matches!(self.mac_mut().current(), Interval::Sense { .. }) {
            self.sense(t, v);
        }
    }
}

/// One DER in the contention phase.
#[derive(Clone, Debug)]
pub struct ContentionStation {
    phy: PhyTiming,
    det: Detector,
    slot: Span,
    mac: Contention,
    own: ContentionFrame,
    sense: CarrierSense,
    rx: Option<FrameRx>,
    burst: Option<Burst>,
    log: Vec<ContentionRx>,
}

impl CsmaStation for ContentionStation {
    fn mac_mut(&mut self) -> &mut Contention {
        &mut self.mac
    }

    fn rx_mut(&mut self) -> &mut Option<FrameRx> {
        &mut self.rx
    }

    fn slot_busy(&self) -> bool {
        self.sense.busy(&self.det)
    }

    fn sense(&mut self, t: Instant, v: f64) {
        self.sense.push(t, v);
    }

    fn reception(&self, start: Instant) -> FrameRx {
        FrameRx::new(
            &self.phy,
            &self.det,
            start,
            CONTENTION_FRAME_BITS,
            Amplitude::Preamble,
        )
    }

    fn open_slot(&mut self, start: Instant) {
        self.sense = CarrierSense::new(start, self.slot, self.phy.guard);
    }

    fn transmit(&mut self, start: Instant) {
        self.burst = Some(Burst::new(&self.phy, start, self.own.encode()));
    }
}

impl ContentionStation {
    /// The DER sending `own`, with back-off `counter` (uniform in `[0, B − 1]`, drawn by
    /// the caller), in the contention phase starting at `start`.
    pub fn new(
        phy: &PhyTiming,
        params: ContentionTiming,
        det: Detector,
        start: Instant,
        counter: u64,
        own: ContentionFrame,
    ) -> ContentionStation {
        let mut s = ContentionStation {
            phy: *phy,
            det,
            slot: params.slot,
            mac: Contention::new(params, start, counter),
            own,
            sense: CarrierSense::new(start, params.slot, phy.guard),
            rx: None,
            burst: None,
            log: Vec::with_capacity(16),
        };
        s.begin(s.mac.current());
        s
    }

    /// One bus-voltage sample `v` [V] at `t`.
    pub fn handle_sample(&mut self, t: Instant, v: f64) {
        self.follow_mac(t, v);
        if let Some(rx) = &mut self.rx
            && let Some(r) = rx.push(t, v)
        {
            let result = Dropped::check(&r)
                .and_then(|()| ContentionFrame::decode(&r.bits).map_err(Dropped::frame));
            self.log.push(ContentionRx {
                start: rx.start(),
                amplitude: r.amplitude,
                result,
            });
            self.rx = None;
        }
    }

    /// Deviation of the droop reference at `t` [V] (divide by r_u for a CSC's current).
    #[inline]
    pub fn deviation(&self, t: Instant) -> f64 {
        self.burst.map_or(0.0, |b| b.deviation(t))
    }

    pub fn mac(&self) -> &Contention {
        &self.mac
    }

    pub fn outcome(&self) -> Outcome {
        self.mac.outcome()
    }

    pub fn own_id(&self) -> u8 {
        self.own.id
    }

    /// End of the contention phase, `start + T^c`: the token phase starts here.
    pub fn end(&self) -> Instant {
        self.mac.end()
    }

    /// Every frame received or dropped, in order of appearance.
    pub fn log(&self) -> &[ContentionRx] {
        &self.log
    }

    /// The frames accepted, in order of appearance.
    pub fn heard(&self) -> impl Iterator<Item = Heard> + '_ {
        self.log.iter().filter_map(|r| {
            r.result.ok().map(|frame| Heard {
                frame,
                start: r.start,
                amplitude: r.amplitude,
            })
        })
    }

    /// The smallest amplitude â among the frames accepted [V]: the weakest transmitter at
    /// this DER, from which the next PTCh's threshold θ = â/2 can be set
    /// ([`Detector::for_amplitude`]).
    pub fn weakest_amplitude(&self) -> Option<f64> {
        self.heard().map(|h| h.amplitude).reduce(f64::min)
    }

    /// The roster (token order) from the frames accepted.
    pub fn roster(&self) -> Roster {
        Roster::new(self.heard().map(|h| h.frame))
    }
}

/// One token message received (or dropped).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TokenRx {
    /// Roster position of the sender.
    pub position: usize,
    pub result: Result<(), Dropped>,
}

/// One DER in the token (contention-free) phase.
#[derive(Clone, Debug)]
pub struct TokenStation {
    phy: PhyTiming,
    det: Detector,
    schedule: TokenSchedule,
    view: View,
    amplitudes: Vec<f64>,
    own: Option<usize>,
    burst: Option<Burst>,
    next: usize,
    rx: Option<FrameRx>,
    log: Vec<TokenRx>,
}

impl TokenStation {
    /// The token phase starting at `start` for DER `own_id`, from the frames it
    /// `heard` in the contention phase; `is_neighbour(id)` tells its wireless neighbours
    /// (from the discovery phase). The DER sends only if it is in its own roster.
    pub fn new(
        phy: &PhyTiming,
        det: Detector,
        start: Instant,
        heard: &[Heard],
        own_id: u8,
        is_neighbour: impl Fn(u8) -> bool,
    ) -> TokenStation {
        let roster = Roster::new(heard.iter().map(|h| h.frame));
        let amplitudes = roster
            .members()
            .iter()
            .map(|f| {
                heard
                    .iter()
                    .find(|h| h.frame == *f)
                    .map_or(f64::NAN, |h| h.amplitude)
            })
            .collect();
        let schedule = TokenSchedule::new(phy, start, roster.len());
        let own = roster.position(own_id);
        let mut view = View::new(roster);
        let mut burst = None;
        if let Some(k) = own {
            let links = view.roster().row(k, is_neighbour);
            let msg = TokenMessage {
                links,
                digest: message_digest(view.roster(), k, &links),
            };
            let slot = schedule.slot(k).expect("own position in the roster");
            burst = Some(Burst::new(phy, slot.start, msg.encode(own_id)));
            view.set_row(k, links);
        }
        TokenStation {
            phy: *phy,
            det,
            schedule,
            view,
            amplitudes,
            own,
            burst,
            next: 0,
            rx: None,
            log: Vec::with_capacity(16),
        }
    }

    /// One bus-voltage sample `v` [V] at `t`.
    pub fn handle_sample(&mut self, t: Instant, v: f64) {
        while self.rx.is_none() {
            let Some(slot) = self.schedule.slot(self.next) else {
                return;
            };
            if t < slot.start {
                return;
            }
            if Some(self.next) == self.own {
                self.next += 1;
                continue;
            }
            self.rx = Some(FrameRx::new(
                &self.phy,
                &self.det,
                slot.start,
                slot.bits,
                Amplitude::Known(self.amplitudes[self.next]),
            ));
        }
        let Some(rx) = &mut self.rx else { return };
        let Some(r) = rx.push(t, v) else { return };
        let k = self.next;
        let result = self.accept(k, &r);
        self.log.push(TokenRx {
            position: k,
            result,
        });
        self.rx = None;
        self.next += 1;
    }

    fn accept(&mut self, k: usize, r: &Reception) -> Result<(), Dropped> {
        Dropped::check(r)?;
        let sender = self.view.roster().members()[k].id;
        let row_bits = self.schedule.slot(k).expect("in roster").row_bits;
        let m = TokenMessage::decode(&r.bits, sender, row_bits).map_err(Dropped::frame)?;
        if message_digest(self.view.roster(), k, &m.links) != m.digest {
            return Err(Dropped::Digest);
        }
        self.view.set_row(k, m.links);
        Ok(())
    }

    /// Deviation of the droop reference at `t` [V] (divide by r_u for a CSC's current).
    #[inline]
    pub fn deviation(&self, t: Instant) -> f64 {
        self.burst.map_or(0.0, |b| b.deviation(t))
    }

    /// The view so far; complete when every message was accepted.
    pub fn view(&self) -> &View {
        &self.view
    }

    pub fn schedule(&self) -> &TokenSchedule {
        &self.schedule
    }

    /// Own roster position, `None` when this DER was not heard (it then stays silent).
    pub fn own_position(&self) -> Option<usize> {
        self.own
    }

    /// The messages of the others, received or dropped, in schedule order.
    pub fn log(&self) -> &[TokenRx] {
        &self.log
    }

    /// End of the token phase and of the PTCh.
    pub fn end(&self) -> Instant {
        self.schedule.end()
    }

    /// The symbols this DER sends, if any.
    pub fn message(&self) -> Option<&Bits> {
        self.burst.as_ref().map(Burst::bits)
    }
}
