//! Replay: an outsider's radio records every datagram it hears in a window and sends them
//! again later, byte for byte, with the spacing they were recorded with, over and over.
//!
//! `[[event]] kind = "replay"` with `record_until` [s] (it records on `[at, record_until)`),
//! `replay_at` [s] (>= `record_until`), optionally `until` [s], `position` [m] (the centre of
//! the DERs by default) and `range` [m] of its radio (by default, reaching every DER). Stale
//! consensus states of another load make the secondary control regulate against the past; on
//! an authenticated data plane the counters were seen already, so every DER refuses them.

use super::{Attack, AttackKind, Env, Injection, in_range, instant, radio, running};
use crate::keys::{Read, ScenarioError, keys};
use sdmg_agent::time::{Instant, Span};

keys! {
    /// Recorded packets sent again later, with their spacing, over and over.
    pub struct Replay for "replay" {
        /// Time the recording starts [s].
        at;
        /// It records every datagram it hears on [at, record_until) [s]; later than `at`.
        record_until: later(at) =
            "a replay event needs `record_until` in s, the end of its recording",
        /// It sends the recording again from then on [s]; >= record_until.
        replay_at: finite("s") = "a replay event needs `replay_at` in s, when it starts sending",
        /// When it stops [s], later than `replay_at`. Default the end of the run.
        until: later(replay_at),
        /// Where the attacker's radio is [x, y] [m]. Default the DERs' centroid.
        position: point,
        /// The attacker's radio range [m]. Default to the farthest DER.
        range: positive("m"),
    }
    examples [
        "record_until = 2\nreplay_at = 3",
        "record_until = 2\nreplay_at = 3\nuntil = 8\nposition = [1, 2]\nrange = 300",
    ]
}

impl AttackKind for Replay {
    type Runtime = Replayer;

    fn parse(k: &Read<'_, Replay>) -> Result<Replay, ScenarioError> {
        let record_until = k.record_until()?;
        let replay_at = k.replay_at()?;
        if replay_at < record_until {
            return Err(k.err(
                "replay_at",
                format!("must be >= record_until = {record_until} s, got {replay_at}"),
            ));
        }
        Ok(Replay {
            record_until,
            replay_at,
            until: k.until(replay_at)?,
            position: k.position()?,
            range: k.range()?,
        })
    }

    fn build(&self, at: Instant, env: &Env<'_>) -> Replayer {
        let (position, range) = radio(env, self.position, self.range);
        Replayer {
            start: at,
            // A pass lasts at least a secondary period, so that a recording shorter than a
            // step is not replayed many times a step.
            length: Instant::from_secs(self.record_until)
                .span_since(at)
                .max(env.secondary_period),
            record_until: Instant::from_secs(self.record_until),
            replay_at: Instant::from_secs(self.replay_at),
            until: instant(self.until),
            targets: in_range(env, position, range),
            tape: Vec::new(),
            next: 0,
        }
    }
}

/// A running replayer.
#[derive(Clone, Debug)]
pub struct Replayer {
    start: Instant,
    /// Time between the starts of two passes over the tape.
    length: Span,
    record_until: Instant,
    replay_at: Instant,
    until: Option<Instant>,
    /// DERs in range, by index: it hears them and they hear it.
    targets: Vec<usize>,
    /// (offset from the recording's start, sender index, datagram).
    tape: Vec<(Span, usize, Vec<u8>)>,
    /// Next datagram of the tape, counted over every pass.
    next: usize,
}

impl Attack for Replayer {
    fn listens(&self) -> bool {
        true
    }

    fn overhear(&mut self, now: Instant, from: usize, wire: &[u8]) {
        if running(now, self.start, Some(self.record_until)) && self.targets.contains(&from) {
            self.tape
                .push((now.span_since(self.start), from, wire.to_vec()));
        }
    }

    fn inject(&mut self, now: Instant, out: &mut Vec<Injection>) {
        if !running(now, self.replay_at, self.until) || self.tape.is_empty() {
            return;
        }
        let length = self.length;
        loop {
            let (pass, k) = (self.next / self.tape.len(), self.next % self.tape.len());
            let (offset, from, wire) = &self.tape[k];
            let due = self.replay_at + length * pass as u64 + *offset;
            if due > now {
                return;
            }
            for &to in self.targets.iter().filter(|&&to| to != *from) {
                out.push(Injection {
                    to,
                    wire: wire.clone(),
                });
            }
            self.next += 1;
        }
    }
}
