//! Delay: an outsider's radio captures the datagrams of the DERs in its range and delivers
//! them late, byte for byte: a selective jam of each original plus its re-injection.
//!
//! `[[event]] kind = "delay"` with `delay` [s] (how late), optionally `until` [s] (it captures
//! on `[at, until)`; what it captured is still delivered), `position` [m] (the centre of the
//! DERs by default) and `range` [m] of its radio (by default, reaching every DER), as
//! `replay`'s. A datagram that a DER in range sends while it captures reaches none of that
//! DER's neighbours in range when it is sent ([`Attack::suppresses`]); each of them receives
//! it `delay` later instead (at the first primary step from then on), with a loss draw of its
//! own. Neighbours out of the radio's range hear the original as usual; nobody hears a copy
//! who would not have heard the original.
//!
//! Stale consensus states make the secondary control regulate against the past. The
//! authenticated data plane accepts them: the tag is the sender's and, the original having
//! been suppressed, the counter is fresh. Only its freshness bound (`sdmg_agent::auth::MAX_AGE`,
//! 1 s) refuses a datagram delayed longer than that.

use std::collections::VecDeque;

use super::{Attack, AttackKind, Env, Injection, in_range, instant, radio, running};
use sdmg_agent::time::{Instant, Span};
use crate::keys::{Read, ScenarioError, keys};
use crate::wireless::unit_disk_links;

keys! {
    /// Every datagram of the DERs in range captured and delivered `delay` late.
    pub struct Delay for "delay" {
        /// Time it starts capturing [s].
        at;
        /// How late it delivers what it captured [s].
        delay: positive("s") = "a delay event needs `delay` in s, how late it delivers what it \
                                captures",
        /// When it stops capturing [s], later than `at`; what it captured is still delivered.
        /// Default the end of the run.
        until: later(at),
        /// Where the attacker's radio is [x, y] [m]. Default the DERs' centroid.
        position: point,
        /// The attacker's radio range [m]. Default to the farthest DER.
        range: positive("m"),
    }
    examples [
        "delay = 0.5",
        "delay = 2\nuntil = 30\nposition = [5, 5]\nrange = 50",
    ]
}

impl AttackKind for Delay {
    type Runtime = Delayer;

    fn parse(k: &Read<'_, Delay>) -> Result<Delay, ScenarioError> {
        Ok(Delay {
            delay: k.delay()?,
            until: k.until()?,
            position: k.position()?,
            range: k.range()?,
        })
    }

    fn build(&self, at: Instant, env: &Env<'_>) -> Delayer {
        let (position, range) = radio(env, self.position, self.range);
        let n = env.positions.len();
        let mut covers = vec![false; n];
        for u in in_range(env, position, range) {
            covers[u] = true;
        }
        // The receivers of each sender's originals that it suppresses: its neighbours (the
        // channel's unit disk of range ρ) in the radio's range.
        let mut receivers = vec![Vec::new(); n];
        for (a, b) in unit_disk_links(env.positions, env.range) {
            if covers[a] && covers[b] {
                receivers[a].push(b);
                receivers[b].push(a);
            }
        }
        for list in &mut receivers {
            list.sort_unstable();
        }
        Delayer {
            start: at,
            until: instant(self.until),
            delay: Span::from_secs(self.delay),
            covers,
            receivers,
            queue: VecDeque::new(),
            captured: None,
        }
    }
}

/// A running delayer.
#[derive(Clone, Debug)]
pub struct Delayer {
    start: Instant,
    until: Option<Instant>,
    delay: Span,
    /// Per DER: in the radio's range.
    covers: Vec<bool>,
    /// Per sender in range: its neighbours in range, ascending.
    receivers: Vec<Vec<usize>>,
    /// Captured datagrams by due time: (due, sender, datagram).
    queue: VecDeque<(Instant, usize, Vec<u8>)>,
    /// The sender of the datagram overheard last, if it was captured.
    captured: Option<usize>,
}

impl Attack for Delayer {
    fn listens(&self) -> bool {
        true
    }

    fn overhear(&mut self, now: Instant, from: usize, wire: &[u8]) {
        let capture = running(now, self.start, self.until) && self.covers[from];
        self.captured = capture.then_some(from);
        if capture && !self.receivers[from].is_empty() {
            self.queue.push_back((now + self.delay, from, wire.to_vec()));
        }
    }

    fn suppresses(&self, from: usize, to: usize) -> bool {
        self.captured == Some(from) && self.covers[to]
    }

    fn inject(&mut self, now: Instant, out: &mut Vec<Injection>) {
        while let Some((due, from, _)) = self.queue.front() {
            if *due > now {
                return;
            }
            let from = *from;
            let (_, _, wire) = self.queue.pop_front().expect("a front");
            let receivers = &self.receivers[from];
            if let Some((&last, rest)) = receivers.split_last() {
                for &to in rest {
                    out.push(Injection {
                        to,
                        wire: wire.clone(),
                    });
                }
                out.push(Injection { to: last, wire });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attack::ChannelTiming;

    /// DERs 0 and 1 in range of each other and of the radio, 2 in range of 1 but out of the
    /// radio's, 3 alone.
    const POSITIONS: [[f64; 2]; 4] = [[0.0, 0.0], [100.0, 0.0], [200.0, 0.0], [1000.0, 0.0]];

    fn env<'a>(ids: &'a [u32]) -> Env<'a> {
        Env {
            positions: &POSITIONS,
            ids,
            secondary_period: Span::from_secs(0.01),
            tertiary_period: Span::from_secs(20.0),
            discovery: Span::from_secs(10.0),
            range: 150.0,
            authenticated: false,
            symbol: Span::from_secs(0.01),
            ptch: None::<ChannelTiming>,
            seed: 1,
            index: 0,
        }
    }

    fn at(secs: f64) -> Instant {
        Instant::from_secs(secs)
    }

    fn injection(to: usize, wire: &[u8]) -> Injection {
        Injection {
            to,
            wire: wire.to_vec(),
        }
    }

    fn delayer(until: Option<f64>) -> Delayer {
        let ids = [1, 2, 3, 4];
        Delay {
            delay: 0.5,
            until,
            position: Some([50.0, 0.0]),
            range: Some(60.0),
        }
        .build(at(2.0), &env(&ids))
    }

    #[test]
    fn captures_in_range_and_delivers_late_to_the_neighbours_in_range() {
        let mut d = delayer(Some(5.0));
        let mut out = Vec::new();
        // Before `at`: nothing captured, nothing suppressed.
        d.overhear(at(1.0), 0, b"early");
        assert!(!d.suppresses(0, 1));
        d.overhear(at(2.0), 1, b"one");
        assert!(d.suppresses(1, 0), "its neighbour in range hears it late");
        assert!(!d.suppresses(1, 2), "out of the radio's range: the original");
        d.overhear(at(2.25), 2, b"out");
        assert!(!d.suppresses(2, 1), "a sender out of range is not captured");
        d.inject(at(2.4999), &mut out);
        assert!(out.is_empty());
        d.inject(at(2.5), &mut out);
        assert_eq!(out, [injection(0, b"one")]);
        out.clear();
        // Captured before `until`, delivered after it; nothing captured from `until` on.
        d.overhear(at(4.9), 0, b"last");
        d.overhear(at(5.0), 0, b"free");
        assert!(!d.suppresses(0, 1));
        d.inject(at(6.0), &mut out);
        assert_eq!(out, [injection(1, b"last")]);
    }

    #[test]
    fn by_default_it_reaches_every_der() {
        let ids = [1, 2, 3, 4];
        let d = Delay {
            delay: 1.0,
            until: None,
            position: None,
            range: None,
        }
        .build(at(0.0), &env(&ids));
        assert_eq!(d.covers, [true; 4]);
        assert_eq!(d.receivers, [vec![1], vec![0, 2], vec![1], vec![]]);
    }
}
