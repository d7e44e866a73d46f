//! One DER's resilient power-talk channel, from the start of the main round to the end of the
//! announcements, and the view it leaves.
//!
//! ```text
//!  t_c0                  t_c0 + T^c        + T^r          + T^r                 + T^a(M)
//!  | main round (CSMA, B) | recovery 1 (B_r) | recovery 2 (B_r) | announcements (M slots) |
//!    every DER claims       DERs whose claim   ... again           the owner of busy
//!    (id, P_{u,M})          was not intact                         interval j sends slot j
//!                           at themselves claim again
//! ```
//!
//! A DER knows whether its claim got through from its own reception of it (every DER decodes
//! every frame from the bus, its own included): a collision, or a load step during the claim,
//! spoils it for the sender too, and the sender claims again in the next recovery round with
//! a fresh back-off counter. The announcement of interval `j` repeats its owner's claim and
//! carries its wireless links, one bit per other interval, so that a DER that missed a claim
//! learns it there (the retransmission), and every link is reported by both its ends.
//!
//! The view ([`ChannelView`]) is **complete** when this DER is sure it knows what every other
//! complete DER knows: its own claim got through; every claimed interval is identified (by its
//! claim or its announcement); no slot carried a message it could not decode from a DER it
//! does not know; and every pair of members is covered by a full (non-partial) row of one of
//! its ends. Complete views of DERs with a common slot grid are identical (docs/powertalk.md).

use crate::powertalk::bits::Bits;
use crate::powertalk::phy::{Detector, PhyParams};
use crate::powertalk::resilient::announce::{AnnounceSchedule, AnnounceStation, SlotRx};
use crate::powertalk::resilient::frames::{Announcement, Claim};
use crate::powertalk::resilient::layout::ResilientLayout;
use crate::powertalk::resilient::round::{Busy, Recent, RoundStation};
use crate::powertalk::station::Dropped;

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
    Round {
        r: usize,
        station: Box<RoundStation>,
    },
    Announce {
        station: Box<AnnounceStation>,
    },
    Done,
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
}

/// The first reason found for a view not to be complete.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Doubt {
    /// This DER's own claim never got through.
    Unheard,
    /// A busy interval that was not a collision was never identified.
    UnknownInterval(usize),
    /// A slot carried an undecodable message from an unidentified DER.
    UnknownSender(usize),
    /// A link bit points at an interval this DER could not identify.
    UnknownLink(usize),
    /// One id was claimed with two capacities.
    Conflict(u8),
    /// No full row reports whether these two DERs are neighbours.
    Uncovered(u8, u8),
}

impl std::fmt::Display for Doubt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Doubt::Unheard => write!(f, "its own claim never got through"),
            Doubt::UnknownInterval(i) => write!(f, "busy interval {i} was never identified"),
            Doubt::UnknownSender(i) => {
                write!(
                    f,
                    "announcement slot {i} was garbled and its sender is unknown"
                )
            }
            Doubt::UnknownLink(i) => write!(f, "a link points at unidentified interval {i}"),
            Doubt::Conflict(id) => write!(f, "DER {id} was claimed with two capacities"),
            Doubt::Uncovered(a, b) => write!(f, "no full row tells whether {a} and {b} are linked"),
        }
    }
}

/// One DER's resilient channel.
#[derive(Clone, Debug)]
pub struct ResilientChannel {
    phy: PhyParams,
    det: Detector,
    layout: ResilientLayout,
    own: Claim,
    neighbours: Vec<u8>,
    draw: f64,
    deadline: f64,
    stage: Stage,
    intervals: Vec<Busy>,
    /// Interval of this DER's intact claim.
    owned: Option<usize>,
    first_sent: Option<f64>,
    finished: Option<ChannelView>,
}

impl ResilientChannel {
    /// The channel from `start` [s] (the main round) for the DER claiming `own`, with
    /// wireless `neighbours` (ids, from discovery), the caller's uniform draw in [0, 1), and
    /// the time by which the channel must be over [s].
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        phy: &PhyParams,
        det: Detector,
        layout: ResilientLayout,
        start: f64,
        own: Claim,
        neighbours: Vec<u8>,
        draw: f64,
        deadline: f64,
    ) -> ResilientChannel {
        let mut c = ResilientChannel {
            phy: *phy,
            det,
            layout,
            own,
            neighbours,
            draw,
            deadline,
            stage: Stage::Done,
            intervals: Vec::with_capacity(layout.ders + 4),
            owned: None,
            first_sent: None,
            finished: None,
        };
        c.stage = c.round(0, start, Recent::new(layout.sense_samples));
        c
    }

    fn round(&self, r: usize, start: f64, recent: Recent) -> Stage {
        let contend = self.owned.is_none();
        let window = self.layout.window(r);
        let counter = ((round_draw(self.draw, r) * window as f64) as u64).min(window - 1);
        let station = RoundStation::new(
            &self.phy,
            self.layout.round(r),
            self.det,
            start,
            contend.then_some((self.own, counter)),
            recent,
        );
        Stage::Round {
            r,
            station: Box::new(station),
        }
    }

    /// One bus-voltage sample `v` [V] at `t` [s]; `true` once the channel is over.
    pub fn handle_sample(&mut self, t: f64, v: f64) -> bool {
        loop {
            match &mut self.stage {
                Stage::Done => return true,
                Stage::Round { r, station } => {
                    if t < station.end() - crate::powertalk::phy::TIME_EPS {
                        station.handle_sample(t, v);
                        return false;
                    }
                    let (r, end) = (*r, station.end());
                    let Stage::Round { station, .. } =
                        std::mem::replace(&mut self.stage, Stage::Done)
                    else {
                        unreachable!()
                    };
                    self.close_round(&station);
                    self.stage = if r < self.layout.rounds {
                        self.round(r + 1, end, station.into_recent())
                    } else {
                        if std::env::var_os("SDMG_DEBUG").is_some() {
                            let l: Vec<String> = self
                                .intervals
                                .iter()
                                .map(|b| {
                                    format!(
                                        "{:.4}{}{}",
                                        b.start,
                                        if b.own { "*" } else { "" },
                                        match b.result {
                                            Ok(c) => format!("#{}", c.id),
                                            Err(e) => format!("!{e:?}"),
                                        }
                                    )
                                })
                                .collect();
                            eprintln!(
                                "DER {} owned {:?}: {}",
                                self.own.id,
                                self.owned,
                                l.join(" ")
                            );
                        }
                        let schedule = AnnounceSchedule::new(
                            &self.phy,
                            end,
                            self.intervals.len(),
                            self.deadline,
                        );
                        Stage::Announce {
                            station: Box::new(AnnounceStation::new(
                                &self.phy, self.det, schedule, self.owned,
                            )),
                        }
                    };
                }
                Stage::Announce { station } => {
                    if t < station.end() - crate::powertalk::phy::TIME_EPS {
                        let (intervals, owned, own, neighbours) =
                            (&self.intervals, self.owned, self.own, &self.neighbours);
                        station.handle_sample(t, v, |slots| {
                            compose(intervals, slots, owned, own, neighbours)
                        });
                        return false;
                    }
                    let Stage::Announce { station } =
                        std::mem::replace(&mut self.stage, Stage::Done)
                    else {
                        unreachable!()
                    };
                    self.finished = Some(view(&self.intervals, station.slots(), self.owned));
                    return true;
                }
            }
        }
    }

    fn close_round(&mut self, station: &RoundStation) {
        if self.first_sent.is_none() {
            self.first_sent = station.sent_at();
        }
        for b in station.log() {
            if b.own && self.owned.is_none() && b.result == Ok(self.own) {
                self.owned = Some(self.intervals.len());
            }
            self.intervals.push(*b);
        }
    }
}

impl ResilientChannel {
    /// Deviation of the droop reference at `t` [V] (divide by r_u for a CSC's current).
    pub fn deviation(&self, t: f64) -> f64 {
        match &self.stage {
            Stage::Round { station, .. } => station.deviation(t),
            Stage::Announce { station } => station.deviation(t),
            Stage::Done => 0.0,
        }
    }

    /// When this DER first sent its claim [s].
    pub fn sent_at(&self) -> Option<f64> {
        self.first_sent.or(match &self.stage {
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

/// The identity of interval `i` as known from its claim or from its announcement.
fn identity(intervals: &[Busy], slots: &[SlotRx], i: usize) -> Option<Claim> {
    if let Ok(c) = intervals[i].result {
        return Some(c);
    }
    match slots.get(i) {
        Some(SlotRx::Decoded(a) | SlotRx::Own(a)) => Some(a.claim),
        _ => None,
    }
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

/// This DER's announcement for its slot `owned`, from what it decoded so far.
fn compose(
    intervals: &[Busy],
    slots: &[SlotRx],
    owned: Option<usize>,
    own: Claim,
    neighbours: &[u8],
) -> Announcement {
    let j = owned.expect("only the owner of a slot sends");
    let mut links = Bits::new();
    let mut partial = false;
    let collided = collisions(intervals);
    for l in 0..intervals.len().saturating_sub(1) {
        let i = link_interval(j, l);
        let id = identity(intervals, slots, i);
        links.push(id.is_some_and(|c| c.id != own.id && neighbours.contains(&c.id)));
        let empty = matches!(slots.get(i), Some(SlotRx::Empty));
        if id.is_none() && !collided[i] && !empty {
            partial = true;
        }
    }
    Announcement {
        claim: own,
        partial,
        links,
    }
}

/// The view left by the rounds' `intervals` and the announcement `slots`.
fn view(intervals: &[Busy], slots: &[SlotRx], owned: Option<usize>) -> ChannelView {
    let m = intervals.len();
    let ids: Vec<Option<Claim>> = (0..m).map(|i| identity(intervals, slots, i)).collect();
    let collided = collisions(intervals);
    let mut doubt = owned.is_none().then_some(Doubt::Unheard);
    let mut note = |d: Doubt| {
        doubt.get_or_insert(d);
    };
    let mut claims: Vec<Claim> = ids.iter().flatten().copied().collect();
    claims.extend(slots.iter().filter_map(|s| match s {
        SlotRx::Decoded(a) | SlotRx::Own(a) => Some(a.claim),
        _ => None,
    }));
    claims.sort();
    claims.dedup();
    for w in claims.windows(2) {
        if w[0].id == w[1].id {
            note(Doubt::Conflict(w[0].id));
        }
    }
    claims.dedup_by_key(|c| c.id);
    for (i, id) in ids.iter().enumerate() {
        if id.is_some() {
            continue;
        }
        match slots.get(i) {
            Some(SlotRx::Empty) => {}
            Some(_) => note(Doubt::UnknownSender(i)),
            // Beyond the deadline: only a collision is known to have no owner.
            None if collided[i] => {}
            None => note(Doubt::UnknownInterval(i)),
        }
    }
    let mut edges = Vec::new();
    let mut full_rows: Vec<u8> = Vec::new();
    for (j, slot) in slots.iter().enumerate() {
        let (SlotRx::Decoded(a) | SlotRx::Own(a)) = slot else {
            continue;
        };
        let from = a.claim.id;
        if !a.partial {
            full_rows.push(from);
        }
        for (l, bit) in a.links.iter().enumerate() {
            if !bit {
                continue;
            }
            let i = link_interval(j, l);
            match ids.get(i).copied().flatten() {
                Some(c) if c.id != from => {
                    edges.push((u32::from(from.min(c.id)), u32::from(from.max(c.id))));
                }
                Some(_) => {}
                None => note(Doubt::UnknownLink(i)),
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    for (k, a) in claims.iter().enumerate() {
        for b in &claims[k + 1..] {
            if !full_rows.contains(&a.id) && !full_rows.contains(&b.id) {
                note(Doubt::Uncovered(a.id, b.id));
            }
        }
    }
    ChannelView {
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
