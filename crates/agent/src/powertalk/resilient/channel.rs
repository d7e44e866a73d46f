//! One DER's resilient power-talk channel, from the start of the main round to the end of the
//! cut-off report, and the view it leaves.
//!
//! ```text
//!  t_c0                    + T^c    + T^q      + T^r              + T^q         + T^a(U)        + T^q
//!  | main round (CSMA, B)  | request | recovery 1 (B_r, K) | request | … | announcements | repair? |
//!    every DER claims        busy?     DERs whose claim       busy?        DER of slot k   (busy: one
//!    (id, P_{u,M})           ─ yes ─►  did not get through    ─ no ─►      sends its links  slot per DER,
//!                                      claim again                         in slot k        a claim again)
//! ```
//!
//! A DER knows whether its claim got through from its own reception of it (every DER decodes
//! every frame from the bus, its own included): a collision, or a load step during the claim,
//! spoils it for the sender too. After each round, the DERs whose claim has not got through
//! raise the bus in a short request slot (`T^q`); every DER senses it, and a recovery round
//! follows only when it is busy, so a channel without collision costs one request slot. At
//! most `R` recovery rounds. The announcements have one slot per commissioned DER: a DER whose
//! claim got through sends its wireless links there, one bit per other slot, so every link is
//! reported by both its ends; its CRC covers the sender's claim and roster, so a receiver
//! accepts it only with the same roster. A DER that received a well-formed announcement from a
//! DER whose claim it missed asks for a repair, and that claim is sent once more (a round
//! each, while one fits). Last, a DER that hears no other DER on the wireless network says
//! so in the cut-off report, and every DER drops its links from the graph.
//!
//! The view ([`ChannelView`]) is **complete** when this DER is sure it knows what every other
//! complete DER knows: its own claim got through; no slot carried a well-formed message from a
//! DER whose claim it does not hold; most announcements sent were accepted. A pair of members
//! neither of whose announcements was accepted counts as not linked. Complete views are
//! identical (docs/powertalk.md).

use crate::powertalk::bits::Bits;
use crate::powertalk::phy::{Burst, Detector, PhyTiming, WindowMean};
use crate::powertalk::resilient::announce::{AnnounceSchedule, AnnounceStation, SlotRx};
use crate::powertalk::resilient::frames::{Announcement, Claim, ClaimTag, LinkCoding};
use crate::powertalk::resilient::ids::IdSet;
use crate::powertalk::resilient::layout::{ResilientLayout, ResilientTiming};
use crate::powertalk::resilient::round::{Busy, Recent, RoundStation};
use crate::powertalk::resilient::slots::ClaimSlots;
use crate::powertalk::rx::{Amplitude, FrameRx};
use crate::powertalk::station::Dropped;
use crate::time::Instant;

/// SplitMix64: turns the caller's draw into independent back-off draws for the recovery
/// rounds (a mixing function; the randomness is the caller's).
fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// A uniform draw in [0, 1) for round `r` from the caller's draw `u` (round 0 uses `u`).
pub fn round_draw(u: f64, r: usize) -> f64 {
    if r == 0 {
        return u;
    }
    let bits = splitmix64(u.to_bits() ^ (r as u64).wrapping_mul(0xa076_1d64_78bd_642f));
    (bits >> 11) as f64 / (1u64 << 53) as f64
}

#[derive(Clone, Debug)]
enum Stage {
    /// The main round: a claim slot per commissioned DER.
    Main {
        station: Box<ClaimSlots>,
    },
    /// Recovery round `r` (1 ..= R).
    Round {
        r: usize,
        station: Box<RoundStation>,
    },
    /// The request slot after round `r`.
    Request {
        r: usize,
        slot: RequestSlot,
    },
    Announce {
        station: Box<AnnounceStation>,
    },
    /// The repair after the announcements, with the announcements received.
    Repair {
        station: Box<AnnounceStation>,
        repair: Box<Repair>,
    },
    /// The report of the DERs cut off from the wireless network, the channel's last phase
    /// (docs/powertalk.md, "Cut-off report"): a [`SlotPoll`] in which a DER that has heard no
    /// other on the wireless network for the neighbour timeout raises the request and its own
    /// slot. Every DER drops the links of the DERs that reported.
    Report {
        station: Box<AnnounceStation>,
        report: Box<SlotPoll>,
    },
    Done,
}

/// A request slot, then, if it was busy, one slot per commissioned DER: the question "who
/// needs this?" that the repair and the cut-off report ask. This DER raises the request slot
/// if `ask` and slot `j` if `raise[j]`; every DER senses the same slots, so all learn the
/// same answers.
#[derive(Clone, Debug)]
struct SlotPoll {
    raise: Vec<bool>,
    slot: RequestSlot,
    /// The slots sensed busy so far; `None` during the request slot.
    busy: Option<Vec<bool>>,
}

impl SlotPoll {
    fn new(
        phy: &PhyTiming,
        timing: &ResilientTiming,
        start: Instant,
        ask: bool,
        raise: Vec<bool>,
        recent: &Recent,
    ) -> SlotPoll {
        SlotPoll {
            slot: RequestSlot::new(phy, timing, start, ask, recent),
            raise,
            busy: None,
        }
    }

    /// One sample: `None` while the poll runs, then `Some(None)` when the request slot was
    /// idle, or `Some(Some(busy))`, which of the per-DER slots were busy.
    fn step(
        &mut self,
        phy: &PhyTiming,
        timing: &ResilientTiming,
        det: &Detector,
        recent: &Recent,
        t: Instant,
        v: f64,
    ) -> Option<Option<Vec<bool>>> {
        let sensed = self.slot.sense(det, t, v)?;
        match &mut self.busy {
            None if !sensed => return Some(None),
            None => self.busy = Some(Vec::with_capacity(self.raise.len())),
            Some(busy) => busy.push(sensed),
        }
        let j = self.busy.as_ref().map_or(0, Vec::len);
        if j >= self.raise.len() {
            return Some(self.busy.take());
        }
        self.slot = RequestSlot::new(phy, timing, self.slot.end, self.raise[j], recent);
        None
    }

    /// End of the present slot.
    fn end(&self) -> Instant {
        self.slot.end
    }

    #[inline]
    fn deviation(&self, t: Instant) -> f64 {
        self.slot.burst.map_or(0.0, |b| b.deviation(t))
    }
}

/// The repair of missed claims (docs/powertalk.md, "Repair"): a DER that received a
/// well-formed announcement in the slot of an interval whose claim it missed asks, in a
/// [`SlotPoll`], for the claims it needs, and the owner of the first one asked for sends its
/// claim again.
#[derive(Clone, Debug)]
enum Repair {
    Poll {
        poll: SlotPoll,
        need: Vec<bool>,
    },
    Resend {
        j: usize,
        need: bool,
        rx: Option<FrameRx>,
        burst: Option<Burst>,
        claim: Option<Claim>,
        end: Instant,
    },
}

impl Repair {
    /// End of the repair's present slot or claim.
    fn end(&self) -> Instant {
        match self {
            Repair::Poll { poll, .. } => poll.end(),
            Repair::Resend { end, .. } => *end,
        }
    }
}

/// The request slot after a round: DERs still without an intact claim raise the bus by `a^pt`
/// for `τ + n·T^pc`; everyone senses it like a CSMA slot (differential), then lets the bus
/// settle for `τ + T^pt`.
#[derive(Clone, Copy, Debug)]
struct RequestSlot {
    reference: Option<f64>,
    window: WindowMean,
    burst: Option<Burst>,
    end: Instant,
}

impl RequestSlot {
    fn new(
        phy: &PhyTiming,
        timing: &ResilientTiming,
        start: Instant,
        request: bool,
        recent: &Recent,
    ) -> Self {
        let raise = phy.guard + timing.window;
        let pulse = PhyTiming {
            symbol: raise,
            ..*phy
        };
        RequestSlot {
            reference: recent.mean(),
            window: WindowMean::new(start + phy.guard, start + raise),
            burst: request.then(|| Burst::new(&pulse, start, [true].into_iter().collect())),
            end: start + timing.t_request,
        }
    }

    /// One sample at `t`: `None` while the slot runs, then whether it was busy.
    fn sense(&mut self, det: &Detector, t: Instant, v: f64) -> Option<bool> {
        if t < self.end {
            self.window.push(t, v);
            return None;
        }
        Some(det.step_busy(self.window.mean(), self.reference))
    }
}

/// What this DER learned from the channel.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelView {
    /// (id, P_{u,M} [W]) of every identified DER, ascending id.
    pub roster: Vec<(u32, f64)>,
    /// Wireless links (a, b), a < b, ascending.
    pub edges: Vec<(u32, u32)>,
    /// See the module doc.
    pub complete: bool,
    /// This DER's claim got through (it owns an interval).
    pub heard: bool,
    /// M, busy intervals of all rounds.
    pub intervals: usize,
    /// Intervals that were collisions at this DER (see [`COLLISION_AMPLITUDE`]).
    pub collided: usize,
    /// Why the view is not complete, if it is not.
    pub doubt: Option<Doubt>,
    /// Pairs of members neither of whose announcements was accepted, counted as not linked.
    pub uncovered: usize,
    /// The DERs that reported themselves cut off from the wireless network at the channel's
    /// end, ascending; their links are not in `edges`.
    pub cut_off: Vec<u32>,
    /// Links announced by one end only, (claimant, other end), ascending: the other end's
    /// announcement was accepted and does not claim the link (docs/security.md,
    /// "Power-talk plausibility"). Not in `edges` when links must be mutual.
    pub one_sided: Vec<(u32, u32)>,
    /// Commissioned DERs other than this one whose announcement slot was empty: off the bus,
    /// or on it with a claim that never got through.
    pub silent: usize,
}

/// The first reason found for a view not to be complete.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Doubt {
    /// This DER's own claim never got through.
    Unheard,
    /// A busy interval that was not a collision was never identified.
    UnknownInterval(usize),
    /// The slot of this DER id carried a well-formed message, but this DER missed its claim.
    UnknownSender(u8),
    /// A link bit points at a slot whose DER this DER has no claim of.
    UnknownLink(usize),
    /// One id was claimed with two capacities.
    Conflict(u8),
    /// Fewer than half of the announcements sent were accepted: this DER's slot grid is not
    /// the others' (it counted the busy intervals otherwise).
    LostGrid,
    /// At least half of the commissioned DERs' announcement slots were silent: their claims
    /// failed, as when every converter sits on its current limit and nobody answers a symbol.
    MostSilent,
}

impl std::fmt::Display for Doubt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Doubt::Unheard => write!(f, "its own claim never got through"),
            Doubt::UnknownInterval(i) => write!(f, "busy interval {i} was never identified"),
            Doubt::UnknownSender(id) => {
                write!(f, "DER {id} announced itself but its claim was missed")
            }
            Doubt::UnknownLink(i) => write!(f, "a link points at slot {i}, of a DER not heard"),
            Doubt::Conflict(id) => write!(f, "DER {id} was claimed with two capacities"),
            Doubt::LostGrid => write!(f, "most announcements were not accepted: slot grid lost"),
            Doubt::MostSilent => write!(
                f,
                "half or more of the DERs' claims failed: the bus did not answer"
            ),
        }
    }
}

/// One DER's resilient channel.
#[derive(Clone, Debug)]
pub struct ResilientChannel {
    phy: PhyTiming,
    det: Detector,
    layout: ResilientLayout,
    /// The layout's durations in nanoseconds.
    timing: ResilientTiming,
    own: Claim,
    /// The claims' tag and the tertiary period it covers ([`ClaimTag::NONE`]: plain claims).
    tag: ClaimTag,
    period: u64,
    neighbours: Vec<u8>,
    /// The commissioned ids: announcement slot `k` is the `k`-th one's.
    commissioned: IdSet,
    draw: f64,
    deadline: Instant,
    stage: Stage,
    /// The claims received in the repair rounds that this DER had missed.
    repaired: Vec<Claim>,
    /// This DER hears no other DER on the wireless network (the caller's, see
    /// [`ResilientChannel::set_cut_off`]).
    cut_off: bool,
    /// The DERs that reported themselves cut off, by announcement slot.
    reported: Vec<bool>,
    /// The announcement slots whose claim a repair round sent again, in order (the same at
    /// every DER that sensed the same slots).
    resent: Vec<usize>,
    /// The last samples, the reference of the request slots.
    recent: Recent,
    /// Recovery rounds that took place.
    recoveries: usize,
    intervals: Vec<Busy>,
    /// Interval of this DER's intact claim.
    owned: Option<usize>,
    first_sent: Option<Instant>,
    finished: Option<ChannelView>,
    /// A link counts only when both ends announce it ([`ResilientChannel::set_mutual_links`]).
    mutual_links: bool,
}

impl ResilientChannel {
    /// The channel from `start` (the main round) for the DER claiming `own`, with
    /// wireless `neighbours` (ids, from discovery), the `commissioned` DERs' ids (which key
    /// the announcement slots), the caller's uniform draw in [0, 1), and the time by which the
    /// channel must be over. The layout's durations are converted to nanoseconds here, once
    /// ([`ResilientLayout::timing`]). Claims carry `tag` for the tertiary period given with it
    /// (the layout must be dimensioned for it: [`ResilientLayout::with_tag`]).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        phy: &PhyTiming,
        det: Detector,
        layout: ResilientLayout,
        start: Instant,
        own: Claim,
        (tag, period): (ClaimTag, u64),
        neighbours: Vec<u8>,
        commissioned: IdSet,
        draw: f64,
        deadline: Instant,
    ) -> ResilientChannel {
        let mut c = ResilientChannel {
            phy: *phy,
            det,
            layout,
            timing: layout.timing(),
            own,
            tag,
            period,
            neighbours,
            commissioned,
            draw,
            deadline,
            stage: Stage::Done,
            repaired: Vec::new(),
            resent: Vec::new(),
            cut_off: false,
            reported: Vec::new(),
            recent: Recent::new(layout.sense_samples),
            recoveries: 0,
            intervals: Vec::with_capacity(layout.ders + 4),
            owned: None,
            first_sent: None,
            finished: None,
            mutual_links: false,
        };
        c.stage = Stage::Main {
            station: Box::new(ClaimSlots::new(
                &c.phy,
                det,
                start,
                (c.timing.claim_slot, c.timing.quiet_tail),
                commissioned,
                Some(own),
                (tag, period),
            )),
        };
        c
    }

    /// Recovery round `r` (1 ..= R) from `start`.
    fn round(&self, r: usize, start: Instant, recent: Recent) -> Stage {
        let contend = self.owned.is_none();
        let window = self.layout.recovery_window.max(1);
        let counter = ((round_draw(self.draw, r) * window as f64) as u64).min(window - 1);
        let station = RoundStation::new(
            &self.phy,
            self.layout.recovery().timing(),
            self.det,
            start,
            contend.then_some((self.own, counter)),
            recent,
            (self.tag, self.period),
        );
        Stage::Round {
            r,
            station: Box::new(station),
        }
    }

    /// One bus-voltage sample `v` [V] at `t`; `true` once the channel is over.
    pub fn handle_sample(&mut self, t: Instant, v: f64) -> bool {
        let done = self.step(t, v);
        self.recent.push(v);
        done
    }

    fn step(&mut self, t: Instant, v: f64) -> bool {
        loop {
            match &mut self.stage {
                Stage::Done => return true,
                Stage::Main { station } => {
                    if t < station.end() {
                        station.handle_sample(t, v);
                        return false;
                    }
                    let end = station.end();
                    let Stage::Main { station } = std::mem::replace(&mut self.stage, Stage::Done)
                    else {
                        unreachable!()
                    };
                    self.close(station.sent_at(), station.log());
                    self.stage = self.after_round(0, end);
                }
                Stage::Round { r, station } => {
                    if t < station.end() {
                        station.handle_sample(t, v);
                        return false;
                    }
                    let (r, end) = (*r, station.end());
                    let Stage::Round { station, .. } =
                        std::mem::replace(&mut self.stage, Stage::Done)
                    else {
                        unreachable!()
                    };
                    self.close(station.sent_at(), station.log());
                    self.stage = self.after_round(r, end);
                }
                Stage::Request { r, slot } => {
                    let Some(busy) = slot.sense(&self.det, t, v) else {
                        return false;
                    };
                    let (r, end) = (*r, slot.end);
                    self.stage = if busy {
                        self.recoveries += 1;
                        self.round(r + 1, end, self.recent.clone())
                    } else {
                        self.announcements(end)
                    };
                }
                Stage::Announce { station } => {
                    if t < station.end() {
                        station.handle_sample(t, v);
                        return false;
                    }
                    let Stage::Announce { station } =
                        std::mem::replace(&mut self.stage, Stage::Done)
                    else {
                        unreachable!()
                    };
                    let mut station = station;
                    if self.owned.is_none() {
                        // Rows bound to rosters with or without this DER's claim, which some
                        // DERs may hold and others not.
                        station.recheck(self.roster_slots(), &self.uncertain());
                    }
                    let start = station.end();
                    if !self.repair_round(station, start) {
                        return true;
                    }
                }
                Stage::Repair { .. } => {
                    if !self.repair_step(t, v) {
                        return false;
                    }
                    let Stage::Repair {
                        mut station,
                        repair,
                    } = std::mem::replace(&mut self.stage, Stage::Done)
                    else {
                        unreachable!()
                    };
                    let Repair::Resend {
                        j,
                        need,
                        claim,
                        end,
                        ..
                    } = *repair
                    else {
                        // Nobody asked, or nobody said for which claim: the repair is over.
                        if !self.report(station, repair.end()) {
                            return true;
                        }
                        continue;
                    };
                    if let Some(c) = claim.filter(|c| self.commissioned.rank(c.id) == Some(j)) {
                        // The DERs that needed the claim sent their rows without it: every
                        // DER accepts a row bound to its roster with or without each claim
                        // sent again.
                        if need && !self.repaired.contains(&c) {
                            self.repaired.push(c);
                        }
                        if !self.resent.contains(&j) {
                            self.resent.push(j);
                        }
                        station.recheck(self.roster_slots(), &self.uncertain());
                    }
                    // A DER may have missed more than one claim, or the claim sent again:
                    // another round while one fits (every DER asks the same question at the
                    // same time, so the schedule stays common).
                    if !self.repair_round(station, end) {
                        return true;
                    }
                }
                Stage::Report { .. } => {
                    if !self.report_step(t, v) {
                        return false;
                    }
                    let Stage::Report { station, report } =
                        std::mem::replace(&mut self.stage, Stage::Done)
                    else {
                        unreachable!()
                    };
                    if let Some(busy) = report.busy {
                        self.reported = busy;
                    }
                    return self.finish(&station);
                }
            }
        }
    }

    /// Whether a link counts only when both its ends announce it (`[security] claims`):
    /// every DER of the channel must be told the same, before the announcements end.
    pub fn set_mutual_links(&mut self, mutual: bool) {
        self.mutual_links = mutual;
    }

    /// Whether this DER hears no other DER on the wireless network now; the caller sets it
    /// before every sample (it is read when the report starts).
    pub fn set_cut_off(&mut self, cut_off: bool) {
        self.cut_off = cut_off;
    }

    /// Starts the report at `start` if it fits before the deadline; returns `false` when
    /// it does not and the channel is over.
    fn report(&mut self, station: Box<AnnounceStation>, start: Instant) -> bool {
        if start + self.timing.t_report(self.commissioned.len()) > self.deadline {
            self.finish(&station);
            return false;
        }
        let own = self.commissioned.rank(self.own.id);
        let raise = (0..self.commissioned.len())
            .map(|j| self.cut_off && own == Some(j))
            .collect();
        let poll = SlotPoll::new(
            &self.phy,
            &self.timing,
            start,
            self.cut_off,
            raise,
            &self.recent,
        );
        self.stage = Stage::Report {
            station,
            report: Box::new(poll),
        };
        true
    }

    /// One sample of the report; `true` once it is over (its answers are then in the poll).
    fn report_step(&mut self, t: Instant, v: f64) -> bool {
        let Stage::Report { report, .. } = &mut self.stage else {
            return true;
        };
        match report.step(&self.phy, &self.timing, &self.det, &self.recent, t, v) {
            None => false,
            Some(busy) => {
                report.busy = busy;
                true
            }
        }
    }

    /// Starts a repair round at `start` (docs/powertalk.md, "Repair") if a whole one and
    /// the report fit before the deadline, with this DER asking when it still misses a claim
    /// whose sender's announcement it received; else the report. Returns `false` when the
    /// channel is over.
    fn repair_round(&mut self, station: Box<AnnounceStation>, start: Instant) -> bool {
        let m = self.commissioned.len();
        if start + self.timing.t_repair(m) + self.timing.t_report(m) > self.deadline {
            return self.report(station, start);
        }
        let need = missed_claims(&self.roster_slots(), station.slots());
        let ask = need.iter().any(|&n| n);
        let poll = SlotPoll::new(
            &self.phy,
            &self.timing,
            start,
            ask,
            need.clone(),
            &self.recent,
        );
        self.stage = Stage::Repair {
            station,
            repair: Box::new(Repair::Poll { poll, need }),
        };
        true
    }

    fn finish(&mut self, station: &AnnounceStation) -> bool {
        let mut view = view(
            &self.intervals,
            &self.roster_slots(),
            &self.commissioned,
            station.slots(),
            self.owned,
            self.commissioned.rank(self.own.id),
            Links {
                mutual: self.mutual_links,
                resent: &self.resent,
            },
        );
        let cut_off: Vec<u32> = self
            .reported
            .iter()
            .enumerate()
            .filter(|&(_, &b)| b)
            .filter_map(|(k, _)| self.commissioned.id(k))
            .map(u32::from)
            .collect();
        view.edges
            .retain(|(a, b)| !cut_off.contains(a) && !cut_off.contains(b));
        view.one_sided
            .retain(|(a, b)| !cut_off.contains(a) && !cut_off.contains(b));
        view.cut_off = cut_off;
        self.finished = Some(view);
        self.stage = Stage::Done;
        true
    }

    /// This DER's roster by announcement slot: the claim it holds for each commissioned id
    /// (the first intact one of the rounds, or the repaired one). Claims of ids outside the
    /// commissioned set have no slot and are left out by every DER alike.
    fn by_slot(&self) -> Vec<Option<Claim>> {
        let mut slots = vec![None; self.commissioned.len()];
        let claims = self.intervals.iter().filter_map(|b| b.result.ok());
        for c in claims.chain(self.repaired.iter().copied()) {
            if let Some(k) = self.commissioned.rank(c.id) {
                slots[k].get_or_insert(c);
            }
        }
        slots
    }

    /// The roster this DER checks rows against: [`ResilientChannel::by_slot`], with its own
    /// claim in its slot when the claim never got through (it knows its own claim; DERs that
    /// decoded it hold it too).
    fn roster_slots(&self) -> Vec<Option<Claim>> {
        let mut slots = self.by_slot();
        if self.owned.is_none()
            && let Some(k) = self.commissioned.rank(self.own.id)
        {
            slots[k].get_or_insert(self.own);
        }
        slots
    }

    /// The slots whose claims some DERs may hold and others not: those sent again, and this
    /// DER's own when it never got through.
    fn uncertain(&self) -> Vec<usize> {
        let mut slots = self.resent.clone();
        if self.owned.is_none()
            && let Some(k) = self.commissioned.rank(self.own.id)
            && !slots.contains(&k)
        {
            slots.push(k);
        }
        slots
    }

    /// One sample of the repair; `true` once it is over (the stage then holds its last
    /// state).
    fn repair_step(&mut self, t: Instant, v: f64) -> bool {
        let Stage::Repair { repair, .. } = &mut self.stage else {
            return true;
        };
        loop {
            match &mut **repair {
                Repair::Poll { poll, need } => {
                    let step = poll.step(&self.phy, &self.timing, &self.det, &self.recent, t, v);
                    let Some(answer) = step else {
                        return false;
                    };
                    // Nobody asked, or nobody said for which claim: the repair is over.
                    let Some(k) = answer.and_then(|asked| asked.iter().position(|&a| a)) else {
                        return true;
                    };
                    let end = poll.end();
                    let mine =
                        self.owned.is_some() && self.commissioned.rank(self.own.id) == Some(k);
                    let bits = self.tag.encode(&self.own, self.period);
                    let burst = mine.then(|| Burst::new(&self.phy, end, bits));
                    let rx = FrameRx::new(
                        &self.phy,
                        &self.det,
                        end,
                        self.tag.claim_bits(),
                        Amplitude::Preamble,
                    );
                    **repair = Repair::Resend {
                        j: k,
                        need: need[k],
                        rx: Some(rx),
                        burst,
                        claim: None,
                        end: end + self.timing.t_dt,
                    };
                }
                Repair::Resend { rx, claim, end, .. } => {
                    if let Some(r) = rx.as_mut().and_then(|rx| rx.push(t, v)) {
                        *claim = self.tag.receive(&r, self.period).ok();
                        *rx = None;
                    }
                    return t >= *end;
                }
            }
        }
    }

    fn announcements(&self, start: Instant) -> Stage {
        let schedule = AnnounceSchedule::new(
            &self.phy,
            start,
            self.commissioned.len(),
            (self.timing.settle, self.timing.quiet_tail),
            self.deadline,
        );
        let claims = self.roster_slots();
        let own = self
            .owned
            .and(self.commissioned.rank(self.own.id))
            .map(|j| (j, compose(&claims, j, self.own, &self.neighbours)));
        Stage::Announce {
            station: Box::new(AnnounceStation::new(
                &self.phy, self.det, schedule, claims, own,
            )),
        }
    }

    /// What follows round `r` (0: the main round), which ended at `end`: the request slot
    /// before the next recovery round, or, after the last, the announcements.
    fn after_round(&self, r: usize, end: Instant) -> Stage {
        if r < self.layout.rounds {
            let request = self.owned.is_none();
            Stage::Request {
                r,
                slot: RequestSlot::new(&self.phy, &self.timing, end, request, &self.recent),
            }
        } else {
            self.announcements(end)
        }
    }

    /// Takes in a round's busy intervals and when this DER sent in it.
    fn close(&mut self, sent_at: Option<Instant>, log: &[Busy]) {
        if self.first_sent.is_none() {
            self.first_sent = sent_at;
        }
        for b in log {
            if b.own && self.owned.is_none() && b.result == Ok(self.own) {
                self.owned = Some(self.intervals.len());
            }
            self.intervals.push(*b);
        }
    }
}

impl ResilientChannel {
    /// Deviation of the droop reference at `t` [V] (divide by r_u for a CSC's current).
    #[inline]
    pub fn deviation(&self, t: Instant) -> f64 {
        match &self.stage {
            Stage::Main { station } => station.deviation(t),
            Stage::Round { station, .. } => station.deviation(t),
            Stage::Request { slot, .. } => slot.burst.map_or(0.0, |b| b.deviation(t)),
            Stage::Announce { station } => station.deviation(t),
            Stage::Repair { repair, .. } => match &**repair {
                Repair::Poll { poll, .. } => poll.deviation(t),
                Repair::Resend { burst, .. } => burst.map_or(0.0, |b| b.deviation(t)),
            },
            Stage::Report { report, .. } => report.deviation(t),
            Stage::Done => 0.0,
        }
    }

    /// Recovery rounds that took place so far.
    pub fn recoveries(&self) -> usize {
        self.recoveries
    }

    /// When this DER first sent its claim.
    pub fn sent_at(&self) -> Option<Instant> {
        self.first_sent.or(match &self.stage {
            Stage::Main { station } => station.sent_at(),
            Stage::Round { station, .. } => station.sent_at(),
            _ => None,
        })
    }

    /// The busy intervals of the rounds completed so far, in order.
    pub fn intervals(&self) -> &[Busy] {
        &self.intervals
    }

    /// The announcement slots so far (empty before the announcement phase).
    pub fn slots(&self) -> &[SlotRx] {
        match &self.stage {
            Stage::Announce { station } => station.slots(),
            _ => &[],
        }
    }

    /// The view, once the channel is over.
    pub fn view(&self) -> Option<&ChannelView> {
        self.finished.as_ref()
    }
}

/// The slots whose claim this DER needs: a commissioned DER it has no claim of sent a
/// well-formed announcement (its claim got through at itself).
fn missed_claims(by_slot: &[Option<Claim>], slots: &[SlotRx]) -> Vec<bool> {
    by_slot
        .iter()
        .enumerate()
        .map(|(k, c)| c.is_none() && matches!(slots.get(k), Some(SlotRx::Unverifiable)))
        .collect()
}

/// Intervals that were collisions at this DER: dropped by the symbol-level rule, or dropped
/// otherwise with an amplitude of at least [`COLLISION_AMPLITUDE`] times the median amplitude
/// of the claims received intact in this channel (colliding preambles add up; a weaker
/// collider escapes the symbol rule but not this one).
fn collisions(intervals: &[Busy]) -> Vec<bool> {
    let mut clean: Vec<f64> = intervals
        .iter()
        .filter(|b| b.result.is_ok())
        .map(|b| b.amplitude)
        .collect();
    clean.sort_by(f64::total_cmp);
    let median = clean.get(clean.len() / 2).copied();
    intervals
        .iter()
        .map(|b| match b.result {
            Err(Dropped::Collision) => true,
            Err(_) => median.is_some_and(|m| b.amplitude >= COLLISION_AMPLITUDE * m),
            Ok(_) => false,
        })
        .collect()
}

/// See [`collisions`]: two equal colliders give 2, a saturated one about 1.5.
pub const COLLISION_AMPLITUDE: f64 = 1.4;

/// Interval index of link bit `l` in the row of slot `j` (the sender's own interval skipped).
fn link_interval(j: usize, l: usize) -> usize {
    if l < j { l } else { l + 1 }
}

/// This DER's announcement for its slot `j`, from its roster by slot: its links to the
/// DERs of the roster it hears, at most as many as the link field carries (those of the
/// largest claims, then the lower slots: [`LinkCoding`]).
fn compose(by_slot: &[Option<Claim>], j: usize, own: Claim, neighbours: &[u8]) -> Announcement {
    let others = by_slot.len().saturating_sub(1);
    let mut linked: Vec<(usize, Claim)> = (0..others)
        .filter_map(|l| by_slot[link_interval(j, l)].map(|c| (l, c)))
        .filter(|(_, c)| c.id != own.id && neighbours.contains(&c.id))
        .collect();
    linked.sort_by(|a, b| b.1.capacity.cmp(&a.1.capacity).then(a.0.cmp(&b.0)));
    linked.truncate(LinkCoding::for_slots(by_slot.len()).capacity());
    let mut links: Bits = std::iter::repeat_n(false, others).collect();
    for (l, _) in linked {
        links.flip(l);
    }
    Announcement { claim: own, links }
}

/// How [`view`] counts the links announced.
#[derive(Clone, Copy, Debug)]
struct Links<'a> {
    /// A link counts only when no end denies it (see [`view`]).
    mutual: bool,
    /// The slots whose claims a repair round sent again (the same at every DER).
    resent: &'a [usize],
}

/// The view left by the rounds' `intervals`, the roster `by_slot` (a claim per commissioned
/// id, repairs included) and the announcement `slots` (one per commissioned id; this DER's
/// is `own_slot`). An end *denies* a link claimed by the other when its announcement was
/// accepted, was composed holding the other's claim (a claim sent again in a repair may have
/// been missing then: its sender's row has no link to it that means no), and has no link to
/// it; with `links.mutual` a denied link does not count.
fn view(
    intervals: &[Busy],
    by_slot: &[Option<Claim>],
    commissioned: &IdSet,
    slots: &[SlotRx],
    owned: Option<usize>,
    own_slot: Option<usize>,
    links: Links<'_>,
) -> ChannelView {
    let m = intervals.len();
    let collided = collisions(intervals);
    // A DER silent in its slot has left during the channel (a trip): no energy in a slot is
    // seen alike by every DER, so all drop it. (A DER that lost the slot grid is silent too:
    // it holds the voltage by its own doubt.)
    let mut claims: Vec<Claim> = by_slot
        .iter()
        .enumerate()
        .filter(|(k, _)| !matches!(slots.get(*k), Some(SlotRx::Empty)))
        .filter_map(|(_, c)| *c)
        .collect();
    claims.sort();
    // A DER whose claim never got through does not announce: its slot is empty, at every DER
    // alike, and every DER drops it from the roster, also a DER that decoded its claim.
    // Finding its own slot empty, it knows that view and takes it as a non-member (a current
    // source). A disturbance in its slot may have let a DER keep its claim, and a roster
    // without anyone is no view to decide on: then it is in doubt.
    let silent = own_slot.is_some_and(|k| matches!(slots.get(k), Some(SlotRx::Empty)));
    let common_view = silent && !claims.is_empty();
    let mut doubt = (owned.is_none() && !common_view).then_some(Doubt::Unheard);
    let mut note = |d: Doubt| {
        doubt.get_or_insert(d);
    };
    let mut decoded: Vec<Claim> = intervals.iter().filter_map(|b| b.result.ok()).collect();
    decoded.sort();
    decoded.dedup();
    for w in decoded.windows(2) {
        if w[0].id == w[1].id {
            note(Doubt::Conflict(w[0].id));
        }
    }
    for (k, c) in by_slot.iter().enumerate() {
        if c.is_some() {
            continue;
        }
        // A claim this DER missed: harmless only if that DER did not get through either.
        match slots.get(k) {
            Some(SlotRx::Empty | SlotRx::Disturbed) => {}
            Some(_) => note(Doubt::UnknownSender(
                commissioned.iter().nth(k).unwrap_or_default(),
            )),
            None => {}
        }
    }
    // Slots cut by the deadline hide a missed claim: an interval this DER could not identify
    // that was not a collision then leaves it in doubt.
    if slots.len() < by_slot.len() {
        if let Some(i) = (0..m).find(|&i| intervals[i].result.is_err() && !collided[i]) {
            note(Doubt::UnknownInterval(i));
        }
    }
    let sent = slots
        .iter()
        .filter(|s| {
            !matches!(
                s,
                SlotRx::Empty | SlotRx::Disturbed | SlotRx::Own(_) | SlotRx::OwnLost
            )
        })
        .count();
    let accepted = slots
        .iter()
        .filter(|s| matches!(s, SlotRx::Decoded(_)))
        .count();
    if sent >= 2 && 2 * accepted < sent {
        note(Doubt::LostGrid);
    }
    // A view of no majority is no view to decide on: had the few whose claims got through
    // selected among themselves, the many left out beside them as current sources would
    // inject power the set was never sized for.
    let empty = slots.iter().filter(|s| matches!(s, SlotRx::Empty)).count();
    if 2 * empty >= by_slot.len() {
        note(Doubt::MostSilent);
    }
    let mut edges = Vec::new();
    // Each link as announced, (from, to).
    let mut announced: Vec<(u32, u32)> = Vec::new();
    let mut rows: Vec<u8> = Vec::new();
    for (j, slot) in slots.iter().enumerate() {
        let (SlotRx::Decoded(a) | SlotRx::Own(a)) = slot else {
            continue;
        };
        let from = a.claim.id;
        rows.push(from);
        for (l, bit) in a.links.iter().enumerate() {
            if !bit {
                continue;
            }
            let i = link_interval(j, l);
            match by_slot.get(i).copied().flatten() {
                Some(c) if c.id != from => {
                    edges.push((u32::from(from.min(c.id)), u32::from(from.max(c.id))));
                    announced.push((u32::from(from), u32::from(c.id)));
                }
                Some(_) => {}
                // A link to a DER silent in its slot is dropped with it by every DER.
                None if matches!(slots.get(i), Some(SlotRx::Empty)) => {}
                None => note(Doubt::UnknownLink(i)),
            }
        }
    }
    let member = |id: u32| claims.iter().any(|c| u32::from(c.id) == id);
    edges.retain(|&(a, b)| member(a) && member(b));
    edges.sort_unstable();
    edges.dedup();
    // A link one end claims and the other end denies is dropped with `mutual`; one whose
    // other end's announcement was lost (to a disturbance of the bus, seen alike by every
    // DER) or could not know the claimant still counts. Every DER holds the same rows and
    // the same repairs in a complete view, so every DER keeps the same links.
    announced.sort_unstable();
    let claims_link = |a: u32, b: u32| announced.binary_search(&(a, b)).is_ok();
    let row_of = |id: u32| rows.iter().any(|&r| u32::from(r) == id);
    let sure_of = |id: u32| {
        u8::try_from(id)
            .ok()
            .and_then(|id| commissioned.rank(id))
            .is_some_and(|k| !links.resent.contains(&k))
    };
    // `b` denies the link `a` claims.
    let denies = |b: u32, a: u32| row_of(b) && sure_of(a) && !claims_link(b, a);
    if links.mutual {
        edges.retain(|&(a, b)| !denies(a, b) && !denies(b, a));
    }
    let one_sided: Vec<(u32, u32)> = announced
        .iter()
        .copied()
        .filter(|&(a, b)| member(a) && member(b) && denies(b, a))
        .collect();
    // A pair neither of whose rows was accepted counts as not linked. Rows are lost by
    // disturbances of the bus (a load step, a trip or a join during the announcements), which
    // every DER sees alike, not by noise (a symbol error at Table II's noise is Q(37)): all
    // DERs then miss the same rows and keep the same, smaller, graph, and a set connected in
    // it is connected in the true one.
    let uncovered = claims
        .iter()
        .enumerate()
        .flat_map(|(k, a)| claims[k + 1..].iter().map(move |b| (a.id, b.id)))
        .filter(|(a, b)| !rows.contains(a) && !rows.contains(b))
        .count();
    let silent_others = slots
        .iter()
        .enumerate()
        .filter(|&(k, s)| Some(k) != own_slot && matches!(s, SlotRx::Empty))
        .count();
    ChannelView {
        uncovered,
        cut_off: Vec::new(),
        one_sided,
        silent: silent_others,
        roster: claims
            .iter()
            .map(|c| (u32::from(c.id), c.capacity.watts()))
            .collect(),
        edges,
        complete: doubt.is_none(),
        heard: owned.is_some(),
        intervals: m,
        collided: collided.iter().filter(|&&c| c).count(),
        doubt,
    }
}
