//! The authenticated data plane (docs/security.md): every wireless packet carries a message
//! authentication code, the sender's monotonic counter and is checked against a replay window.
//!
//! A [`SecureLink`] is one DER's end of it, sans-IO like the rest of the agent: [`SecureLink::seal`]
//! turns a [`Packet`] into a datagram at a given time, [`SecureLink::open`] checks a received
//! datagram and gives the packet back or says why it was rejected. The datagram is
//!
//! ```text
//! packet (Packet::encode, 13 or 29 bytes) ‖ counter (u64 LE) ‖ sent (u64 LE, ns) ‖ tag (16 bytes)
//! tag = HMAC-SHA256(K_from, packet ‖ counter ‖ sent), truncated to 128 bits
//! K_u = HMAC-SHA256(secret, "sdmg-der-key" ‖ u as u32 LE)
//! ```
//!
//! `K_u` is commissioned from one network secret; every DER holds the keys of the commissioned
//! DERs, so an outsider cannot forge or alter a packet. A recorded one is refused once its
//! counter has been seen (or fell behind the window), and by a DER that never heard its
//! sender once it is older than [`MAX_AGE`] (the DERs' clocks are synchronized, as the
//! secondary control's periods already require). A DER holding the keys (an insider) can
//! still send false values under its own name: that is what resilient consensus is for.
//! The MAC is RustCrypto's `hmac` over `sha2`; the tag is compared in constant time.

use crate::packet::Packet;
use crate::time::{Instant, Span};
use hmac::{Hmac, KeyInit, Mac};
use sha2::Sha256;
use std::sync::Arc;

type HmacSha256 = Hmac<Sha256>;

/// Bytes of the truncated tag.
pub const TAG_LEN: usize = 16;
/// Bytes of the counter and of the send time.
const COUNTER_LEN: usize = 8;
const TIME_LEN: usize = 8;
/// Bytes after the packet.
const TRAILER: usize = COUNTER_LEN + TIME_LEN + TAG_LEN;
/// Largest sealed datagram [bytes].
pub const SEALED_MAX: usize = Packet::MAX_WIRE_SIZE + TRAILER;
/// Oldest datagram accepted (its send time against the receiver's clock), and how far ahead
/// of it a send time may be.
pub const MAX_AGE: Span = Span::from_nanos(1_000_000_000);
/// Counters accepted behind the highest seen from a sender (RFC 4303's anti-replay window).
pub const REPLAY_WINDOW: u64 = 64;

/// A sealed datagram: the buffer and its used length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sealed {
    buf: [u8; SEALED_MAX],
    len: usize,
}

impl Sealed {
    /// The datagram's bytes.
    pub fn bytes(&self) -> &[u8] {
        &self.buf[..self.len]
    }
}

/// Why a datagram was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Reject {
    /// Too short, or the packet inside does not decode.
    #[error("malformed datagram")]
    Malformed,
    /// It claims a sender that is not commissioned.
    #[error("unknown sender {0}")]
    UnknownSender(u32),
    /// The tag does not match: forged or altered.
    #[error("bad authentication tag")]
    BadTag,
    /// Its counter was seen already or is behind the replay window: replayed.
    #[error("replayed counter {counter} from DER {from}")]
    Replayed { from: u32, counter: u64 },
    /// Sent longer than [`MAX_AGE`] ago (or that far in the future): replayed.
    #[error("stale datagram from DER {from}, sent at {sent_ns} ns")]
    Stale { from: u32, sent_ns: u64 },
}

/// Counts of what [`SecureLink::open`] refused.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Rejections {
    pub malformed: u64,
    pub unknown_sender: u64,
    pub bad_tag: u64,
    /// Replayed: a counter seen already or behind the window, or a stale send time.
    pub replayed: u64,
}

impl Rejections {
    /// Every refusal.
    pub fn total(&self) -> u64 {
        self.malformed + self.unknown_sender + self.bad_tag + self.replayed
    }

    fn count(&mut self, r: Reject) {
        match r {
            Reject::Malformed => self.malformed += 1,
            Reject::UnknownSender(_) => self.unknown_sender += 1,
            Reject::BadTag => self.bad_tag += 1,
            Reject::Replayed { .. } | Reject::Stale { .. } => self.replayed += 1,
        }
    }
}

/// The anti-replay state of one sender: the highest counter seen and a bitmap of the
/// [`REPLAY_WINDOW`] counters below it (bit `k` set: `highest − k` seen). Nothing was seen
/// while `seen` is 0: once a counter is recorded, bit 0 (the highest itself) stays set.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Window {
    highest: u64,
    seen: u64,
}

impl Window {
    /// Whether `counter` is fresh; does not record it.
    fn fresh(&self, counter: u64) -> bool {
        if self.seen == 0 || counter > self.highest {
            return true;
        }
        let back = self.highest - counter;
        back < REPLAY_WINDOW && self.seen & (1 << back) == 0
    }

    /// Records a fresh `counter`.
    fn record(&mut self, counter: u64) {
        if self.seen == 0 {
            self.highest = counter;
            self.seen = 1;
        } else if counter <= self.highest {
            self.seen |= 1 << (self.highest - counter);
        } else {
            let shift = counter - self.highest;
            self.seen = if shift >= REPLAY_WINDOW {
                1
            } else {
                (self.seen << shift) | 1
            };
            self.highest = counter;
        }
    }
}

/// The keys `K_u` of the commissioned DERs, derived once from the network secret and shared
/// ([`Arc`]) by every end of one data plane: each end keeps only its replay windows, so a
/// network of `U` DERs holds `U` keys, not `U²`.
#[derive(Clone, Debug)]
pub struct KeyRing {
    /// Ascending.
    ids: Vec<u32>,
    /// The HMAC keyed with `K_u` of `ids[k]`, its key schedule done.
    macs: Vec<HmacSha256>,
}

impl KeyRing {
    /// The keys of the `commissioned` DERs derived from `secret`.
    pub fn new(commissioned: &[u32], secret: &[u8]) -> Arc<KeyRing> {
        let mut ids = commissioned.to_vec();
        ids.sort_unstable();
        ids.dedup();
        let macs = ids
            .iter()
            .map(|&id| {
                <HmacSha256 as KeyInit>::new_from_slice(&der_key(secret, id))
                    .expect("HMAC takes any key")
            })
            .collect();
        Arc::new(KeyRing { ids, macs })
    }

    fn index(&self, id: u32) -> Option<usize> {
        self.ids.binary_search(&id).ok()
    }

    /// The checks of a datagram that depend on its bytes and the keys alone (its length, its
    /// sender, its tag), done once for every end that receives it: give the result to
    /// [`SecureLink::open_checked`].
    pub fn check<'w>(&self, wire: &'w [u8]) -> Checked<'_, 'w> {
        Checked {
            ring: self,
            wire,
            result: self.authenticate(wire),
        }
    }

    fn authenticate(&self, wire: &[u8]) -> Result<Authentic, Reject> {
        let body_len = wire.len().checked_sub(TRAILER).ok_or(Reject::Malformed)?;
        let from = wire
            .get(1..5)
            .filter(|_| body_len >= 5)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
            .ok_or(Reject::Malformed)?;
        let (signed, tag) = wire.split_at(body_len + COUNTER_LEN + TIME_LEN);
        let sender = self.index(from).ok_or(Reject::UnknownSender(from))?;
        let mut mac = self.macs[sender].clone();
        mac.update(signed);
        mac.verify_truncated_left(tag).map_err(|_| Reject::BadTag)?;
        let word = |at: usize| u64::from_le_bytes(signed[at..at + 8].try_into().expect("8 bytes"));
        Ok(Authentic {
            from,
            sender,
            counter: word(body_len),
            sent_ns: word(body_len + COUNTER_LEN),
            packet: Packet::decode(&signed[..body_len]),
        })
    }
}

/// A datagram checked against a [`KeyRing`] ([`KeyRing::check`]).
#[derive(Clone, Copy, Debug)]
pub struct Checked<'r, 'w> {
    ring: &'r KeyRing,
    wire: &'w [u8],
    result: Result<Authentic, Reject>,
}

/// What a datagram with a valid tag says.
#[derive(Clone, Copy, Debug)]
struct Authentic {
    from: u32,
    /// The sender's index in the ring.
    sender: usize,
    counter: u64,
    sent_ns: u64,
    /// `None`: the signed packet does not decode.
    packet: Option<Packet>,
}

/// One DER's end of the authenticated data plane.
#[derive(Clone, Debug)]
pub struct SecureLink {
    id: u32,
    /// This DER's index in `keys`.
    own: u32,
    keys: Arc<KeyRing>,
    /// The replay state of each sender in `keys`, by index (a boxed slice: the link stays as
    /// small as one that held its own key table, and so does the DER a host keeps it in).
    windows: Box<[Window]>,
    counter: u64,
    rejected: Rejections,
    accepted: u64,
}

/// `K_u`, DER `id`'s key, from the network `secret`.
fn der_key(secret: &[u8], id: u32) -> [u8; 32] {
    let mut m = <HmacSha256 as KeyInit>::new_from_slice(secret).expect("HMAC takes any key");
    m.update(b"sdmg-der-key");
    m.update(&id.to_le_bytes());
    m.finalize().into_bytes().into()
}

impl SecureLink {
    /// DER `id`'s end, holding the keys of the `commissioned` DERs derived from `secret`.
    pub fn new(id: u32, commissioned: &[u32], secret: &[u8]) -> SecureLink {
        let mut ids = commissioned.to_vec();
        ids.push(id);
        SecureLink::with_keys(id, KeyRing::new(&ids, secret)).expect("its own key is in the ring")
    }

    /// DER `id`'s end over the shared `keys`; `None` if `id` has no key there.
    pub fn with_keys(id: u32, keys: Arc<KeyRing>) -> Option<SecureLink> {
        let own = u32::try_from(keys.index(id)?).ok()?;
        Some(SecureLink {
            id,
            windows: vec![Window::default(); keys.ids.len()].into_boxed_slice(),
            keys,
            own,
            counter: 0,
            rejected: Rejections::default(),
            accepted: 0,
        })
    }

    /// The keys this end holds.
    pub fn keys(&self) -> &Arc<KeyRing> {
        &self.keys
    }

    /// Seals `packet`, sent by this DER at `now`, under the next counter.
    pub fn seal(&mut self, packet: &Packet, now: Instant) -> Sealed {
        debug_assert_eq!(packet.from(), self.id, "a DER seals its own packets");
        self.counter += 1;
        let counter = self.counter;
        let (body, n) = packet.encode();
        let mut buf = [0u8; SEALED_MAX];
        buf[..n].copy_from_slice(&body[..n]);
        buf[n..n + COUNTER_LEN].copy_from_slice(&counter.to_le_bytes());
        let signed = n + COUNTER_LEN + TIME_LEN;
        buf[n + COUNTER_LEN..signed].copy_from_slice(&now.nanos().to_le_bytes());
        let mut mac = self.keys.macs[self.own as usize].clone();
        mac.update(&buf[..signed]);
        let tag = mac.finalize().into_bytes();
        buf[signed..signed + TAG_LEN].copy_from_slice(&tag[..TAG_LEN]);
        Sealed {
            buf,
            len: signed + TAG_LEN,
        }
    }

    /// Checks a datagram received at `now`: the packet, or why it was refused (also counted).
    pub fn open(&mut self, wire: &[u8], now: Instant) -> Result<Packet, Reject> {
        let checked = self.keys.authenticate(wire);
        self.accept(checked, now)
    }

    /// [`SecureLink::open`] of a datagram already checked against a ring
    /// ([`KeyRing::check`]): the same result, without checking its tag again when the ring is
    /// this end's own.
    pub fn open_checked(
        &mut self,
        checked: &Checked<'_, '_>,
        now: Instant,
    ) -> Result<Packet, Reject> {
        if std::ptr::eq(checked.ring, &*self.keys) {
            self.accept(checked.result, now)
        } else {
            self.open(checked.wire, now)
        }
    }

    /// The checks of this end (the send time, the replay window) after the ring's, counted.
    fn accept(
        &mut self,
        checked: Result<Authentic, Reject>,
        now: Instant,
    ) -> Result<Packet, Reject> {
        let result = checked.and_then(|a| {
            if now.nanos().abs_diff(a.sent_ns) > MAX_AGE.nanos() {
                return Err(Reject::Stale {
                    from: a.from,
                    sent_ns: a.sent_ns,
                });
            }
            let window = &mut self.windows[a.sender];
            if !window.fresh(a.counter) {
                return Err(Reject::Replayed {
                    from: a.from,
                    counter: a.counter,
                });
            }
            let packet = a.packet.ok_or(Reject::Malformed)?;
            window.record(a.counter);
            Ok(packet)
        });
        match result {
            Ok(_) => self.accepted += 1,
            Err(r) => self.rejected.count(r),
        }
        result
    }

    /// What [`SecureLink::open`] refused so far.
    pub fn rejected(&self) -> Rejections {
        self.rejected
    }

    /// Datagrams [`SecureLink::open`] accepted so far.
    pub fn accepted(&self) -> u64 {
        self.accepted
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::packet::{Gossip, Hello};

    const IDS: [u32; 3] = [1, 2, 3];
    const T0: Instant = Instant::from_nanos(5_000_000_000);

    fn gossip(from: u32, v_bar: f64) -> Packet {
        Packet::Gossip(Gossip {
            from,
            period: 4,
            v_bar,
            i_bar_pu: 2.5,
        })
    }

    /// The ends of DERs `ids` of one data plane keyed from `secret`.
    fn links<const N: usize>(ids: [u32; N], secret: &[u8]) -> [SecureLink; N] {
        ids.map(|id| SecureLink::new(id, &IDS, secret))
    }

    #[test]
    fn a_sealed_packet_opens_once() {
        let [mut a, mut b] = links([1, 2], b"secret");
        let p = gossip(1, 379.5);
        let s = a.seal(&p, T0);
        assert_eq!(s.bytes().len(), 29 + 8 + 8 + 16);
        assert_eq!(b.open(s.bytes(), T0), Ok(p));
        // The same datagram again is a replay.
        assert_eq!(
            b.open(s.bytes(), T0),
            Err(Reject::Replayed {
                from: 1,
                counter: 1
            })
        );
        let h = Packet::Hello(Hello { from: 1, period: 0 });
        assert_eq!(b.open(a.seal(&h, T0).bytes(), T0), Ok(h));
        assert_eq!(b.accepted(), 2);
        assert_eq!(b.rejected().replayed, 1);
    }

    #[test]
    fn altered_forged_and_foreign_datagrams_are_refused() {
        let [mut a, mut b] = links([1, 2], b"secret");
        let s = a.seal(&gossip(1, 380.0), T0);
        // Every single bit flipped in the signed part or the tag is caught.
        for byte in 5..s.bytes().len() {
            for bit in 0..8 {
                let mut w = s.bytes().to_vec();
                w[byte] ^= 1 << bit;
                assert!(b.open(&w, T0).is_err(), "byte {byte} bit {bit}");
            }
        }
        // Flips of the sender id name another (or no) DER: the tag fails under its key.
        let mut w = s.bytes().to_vec();
        w[1] = 3;
        assert_eq!(b.open(&w, T0), Err(Reject::BadTag));
        w[1] = 9;
        assert_eq!(b.open(&w, T0), Err(Reject::UnknownSender(9)));
        // A key from another secret forges nothing.
        let mut outsider = SecureLink::new(1, &IDS, b"guess");
        assert_eq!(
            b.open(outsider.seal(&gossip(1, 400.0), T0).bytes(), T0),
            Err(Reject::BadTag)
        );
        assert_eq!(b.open(&[], T0), Err(Reject::Malformed));
        assert_eq!(b.open(&[1; 20], T0), Err(Reject::Malformed));
        // The genuine one still opens after all that.
        assert!(b.open(s.bytes(), T0).is_ok());
        assert_eq!(b.accepted(), 1);
    }

    #[test]
    fn the_replay_window_accepts_late_fresh_counters_only() {
        let [mut a, mut b] = links([1, 2], b"k");
        let sealed: Vec<Sealed> = (0..100).map(|k| a.seal(&gossip(1, k as f64), T0)).collect();
        // Out of order within the window: accepted once each.
        assert!(b.open(sealed[50].bytes(), T0).is_ok());
        assert!(b.open(sealed[49].bytes(), T0).is_ok());
        assert!(b.open(sealed[49].bytes(), T0).is_err());
        assert!(b.open(sealed[99].bytes(), T0).is_ok());
        // 99 − 35 = 64: just behind the window now.
        assert!(b.open(sealed[35].bytes(), T0).is_err());
        assert!(b.open(sealed[36].bytes(), T0).is_ok());
        assert_eq!(b.rejected().replayed, 2);
    }

    #[test]
    fn a_datagram_older_than_max_age_is_stale_even_for_a_der_that_never_heard_its_sender() {
        let [mut a, mut c] = links([1, 3], b"k");
        let s = a.seal(&gossip(1, 380.0), T0);
        let late = Instant::from_nanos(T0.nanos() + MAX_AGE.nanos() + 1);
        assert_eq!(
            c.open(s.bytes(), late),
            Err(Reject::Stale {
                from: 1,
                sent_ns: T0.nanos()
            })
        );
        let early = Instant::from_nanos(T0.nanos() - MAX_AGE.nanos() - 1);
        assert!(c.open(s.bytes(), early).is_err());
        let in_time = Instant::from_nanos(T0.nanos() + MAX_AGE.nanos());
        assert!(c.open(s.bytes(), in_time).is_ok());
        assert_eq!(c.rejected().replayed, 2);
    }

    #[test]
    fn a_datagram_checked_once_opens_as_each_end_would_open_it() {
        let keys = KeyRing::new(&IDS, b"k");
        let end = |id| SecureLink::with_keys(id, Arc::clone(&keys)).unwrap();
        let (mut a, mut b, mut c) = (end(1), end(2), end(3));
        let (mut b2, mut c2) = (b.clone(), c.clone());
        let s = a.seal(&gossip(1, 380.0), T0);
        let mut forged = s.bytes().to_vec();
        forged[10] ^= 1;
        let late = Instant::from_nanos(T0.nanos() + MAX_AGE.nanos() + 1);
        for (wire, now) in [
            (s.bytes(), T0),
            (s.bytes(), T0),
            (&forged[..], T0),
            (s.bytes(), late),
            (&[][..], T0),
        ] {
            let checked = keys.check(wire);
            assert_eq!(b.open_checked(&checked, now), b2.open(wire, now));
            assert_eq!(c.open_checked(&checked, now), c2.open(wire, now));
        }
        assert_eq!((b.accepted(), b.rejected()), (b2.accepted(), b2.rejected()));
        assert_eq!((b.accepted(), b.rejected().total()), (1, 4));
        // Checked against another ring, a datagram is checked again under this end's keys.
        let other = KeyRing::new(&IDS, b"guess");
        let s = a.seal(&gossip(1, 381.0), T0);
        assert!(b.open_checked(&other.check(s.bytes()), T0).is_ok());
        assert!(SecureLink::with_keys(9, keys).is_none());
        // As small as a link with its own table was (id, table, counter, counts: 80 bytes).
        assert_eq!(std::mem::size_of::<SecureLink>(), 80);
    }

    #[test]
    fn window_bookkeeping() {
        let mut w = Window::default();
        assert!(w.fresh(0));
        w.record(5);
        assert!(!w.fresh(5) && w.fresh(4) && w.fresh(6));
        w.record(3);
        assert!(!w.fresh(3));
        w.record(5 + REPLAY_WINDOW + 10);
        assert!(!w.fresh(5 + 10) && w.fresh(5 + 11));
    }
}
