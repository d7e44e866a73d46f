//! Jamming: a disk in which no DER can send or receive while the jammer is on.
//!
//! `[[event]] kind = "jam"` with `center`, `radius` and optionally `until` (a constant
//! jammer); `period` and `duty` (on for `duty·period` at the start of every `period`);
//! `during = "discovery"` (on only during neighbour discovery, the first `T^d` of every
//! tertiary period); `path` and `speed` (a mobile jammer that leaves `center` at `at` and
//! drives through the waypoints at `speed`, its position updated every
//! [`MOBILE_STEP`]). Several jammers are several events.

use super::{Attack, AttackKind, Keyed, Env, instant, running};
use crate::keys::{Read, ScenarioError, choice, keys};
use crate::wireless::in_disk;
use sdmg_agent::time::{Instant, Span};

/// How often a mobile jammer's position is updated [s].
pub const MOBILE_STEP: f64 = 0.1;

/// When a jammer is on within its active span.
#[derive(Clone, Debug, PartialEq)]
pub enum Schedule {
    /// All the time.
    Always,
    /// On for `duty·period` at the start of every `period` [s], counted from `at`.
    Duty { period: f64, duty: f64 },
    /// During neighbour discovery only: `[k·T^tc, k·T^tc + T^d)`.
    Discovery,
}

/// A validated `kind = "jam"` event.
#[derive(Clone, Debug, PartialEq)]
pub struct Jam {
    /// Centre of the jammed disk [m] (a mobile jammer's start).
    pub center: [f64; 2],
    /// Radius of the jammed disk [m], > 0.
    pub radius: f64,
    /// When the jammer stops [s] (> `at`); `None`: until the end of the run.
    pub until: Option<f64>,
    /// When it is on.
    pub schedule: Schedule,
    /// Waypoints of a mobile jammer [m], driven through after `center`; empty: it stays.
    pub path: Vec<[f64; 2]>,
    /// Speed of a mobile jammer [m/s], > 0 when `path` is given.
    pub speed: f64,
}

keys! {
    /// Denial of service: a disk where no DER sends or receives; duty-cycled (period, duty),
    /// during discovery only, or mobile (path, speed).
    pub(crate) struct JamKeys for "jam" {
        /// Time the jammer starts [s].
        at;
        /// Centre [x, y] of the jammed disk [m].
        center: point = "a jam event needs the centre [x, y] in m of the jammed disk",
        /// Radius of the jammed disk [m]: every packet sent or received inside is blocked.
        radius: positive("m") = "a jam event needs the radius in m of the jammed disk",
        /// When it stops [s], later than `at`. Default the end of the run.
        until: later(at),
        /// A duty-cycled jammer's cycle [s], with `duty`.
        period: positive("s"),
        /// Share of each `period` it is on, from the period's start, in (0, 1].
        duty: fraction,
        /// "discovery": on only during neighbour discovery (the first T^d of every tertiary
        /// period); not with period/duty.
        during: choice(During),
        /// A mobile jammer's waypoints [[x, y], …] [m], driven from `center` at `speed`.
        path: points,
        /// A mobile jammer's speed [m/s]; needs `path`.
        speed: positive("m/s"),
    }
    examples [
        "center = [0.5, -1.25]\nradius = 10",
        "center = [0, 0]\nradius = 10\nuntil = 3\nperiod = 0.5\nduty = 0.25\npath = [[10, 0], [20, 5]]\nspeed = 3",
        "center = [0, 0]\nradius = 10\nduring = \"discovery\"",
    ]
}

choice!(
    /// When a jammer is on, besides always or duty-cycled (`during`).
    pub(crate) During = &["discovery"],
    Some("When a jammer is on, besides always or duty-cycled.")
);

impl Keyed for Jam {
    type Keys = JamKeys;

    fn keys(&self) -> JamKeys {
        let (period, duty, during) = match self.schedule {
            Schedule::Always => (None, None, None),
            Schedule::Duty { period, duty } => (Some(period), Some(duty), None),
            Schedule::Discovery => (None, None, Some("discovery")),
        };
        let mobile = !self.path.is_empty();
        JamKeys {
            center: self.center,
            radius: self.radius,
            until: self.until,
            period,
            duty,
            during,
            path: mobile.then(|| self.path.clone()),
            speed: mobile.then_some(self.speed),
        }
    }
}

impl AttackKind for Jam {
    type Runtime = Jammer;

    fn parse(k: &Read<'_, JamKeys>) -> Result<Jam, ScenarioError> {
        let center = k.center()?;
        let radius = k.radius()?;
        let until = k.until()?;
        let period = k.period()?;
        let duty = k.duty()?;
        let during = k.during()?;
        let schedule = match (period, duty, during) {
            (None, None, None) => Schedule::Always,
            (Some(period), Some(duty), None) => Schedule::Duty { period, duty },
            (None, None, Some(_)) => Schedule::Discovery,
            (Some(_), None, None) => {
                return Err(k.missing(
                    "duty",
                    "a duty-cycled jammer needs `duty`, the share of each `period` it is on",
                ));
            }
            (None, Some(_), None) => {
                return Err(k.missing("period", "a duty-cycled jammer needs `period` in s"));
            }
            (_, _, Some(_)) => {
                return Err(k.err(
                    "during",
                    "`during` and `period`/`duty` cannot be combined".to_owned(),
                ));
            }
        };
        let path = k.path()?.unwrap_or_default();
        let speed = k.speed()?;
        let speed = match (path.is_empty(), speed) {
            (true, None) => 0.0,
            (false, Some(s)) => s,
            (false, None) => {
                return Err(k.missing("speed", "a mobile jammer (`path`) needs its `speed` in m/s"));
            }
            (true, Some(_)) => {
                return Err(k.err("speed", "`speed` needs a `path` of waypoints".to_owned()));
            }
        };
        Ok(Jam {
            center,
            radius,
            until,
            schedule,
            path,
            speed,
        })
    }

    fn build(&self, at: Instant, env: &Env<'_>) -> Jammer {
        Jammer {
            center: self.center,
            radius: self.radius,
            start: at,
            until: instant(self.until),
            timing: match self.schedule {
                Schedule::Always => Timing::Always,
                Schedule::Duty { period, duty } => Timing::Duty {
                    period: Span::period(period),
                    on: Span::from_secs(duty * period),
                },
                Schedule::Discovery => Timing::Discovery {
                    tertiary_period: env.tertiary_period,
                    discovery: env.discovery,
                },
            },
            path: self.path.clone(),
            speed: self.speed,
        }
    }
}

impl Jam {
    /// A constant jammer.
    pub fn constant(center: [f64; 2], radius: f64, until: Option<f64>) -> Jam {
        Jam {
            center,
            radius,
            until,
            schedule: Schedule::Always,
            path: Vec::new(),
            speed: 0.0,
        }
    }
}

/// When a running jammer is on within `[start, until)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Timing {
    /// All the time.
    Always,
    /// For `on` at the start of every `period` from its start.
    Duty { period: Span, on: Span },
    /// During every period's neighbour discovery: T^d from each multiple of T^tc.
    Discovery {
        tertiary_period: Span,
        discovery: Span,
    },
}

/// A running jammer, active on `[start, until)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Jammer {
    /// Centre of the jammed disk [m] (a mobile jammer's start).
    pub center: [f64; 2],
    /// Radius of the jammed disk [m].
    pub radius: f64,
    /// Switch-on.
    pub start: Instant,
    /// Switch-off; `None`: never.
    pub until: Option<Instant>,
    pub timing: Timing,
    pub path: Vec<[f64; 2]>,
    /// [m/s]
    pub speed: f64,
}

impl Jammer {
    /// A constant jammer on `[start, until)`.
    pub fn constant(
        center: [f64; 2],
        radius: f64,
        start: Instant,
        until: Option<Instant>,
    ) -> Jammer {
        Jammer {
            center,
            radius,
            start,
            until,
            timing: Timing::Always,
            path: Vec::new(),
            speed: 0.0,
        }
    }

    /// Whether it is on at `now`.
    pub fn active(&self, now: Instant) -> bool {
        if !running(now, self.start, self.until) {
            return false;
        }
        match self.timing {
            Timing::Always => true,
            Timing::Duty { period, on } => {
                now.span_since(self.start).nanos() % period.nanos() < on.nanos()
            }
            Timing::Discovery {
                tertiary_period,
                discovery,
            } => now.nanos() % tertiary_period.nanos() < discovery.nanos(),
        }
    }

    /// Centre of the disk at `now` [m]: a mobile jammer's position at the last update.
    pub fn center_at(&self, now: Instant) -> [f64; 2] {
        if self.path.is_empty() || now <= self.start {
            return self.center;
        }
        let updates = steps(now.span_since(self.start)) as f64;
        let mut left = updates * MOBILE_STEP * self.speed;
        let mut at = self.center;
        for &next in &self.path {
            let leg = ((next[0] - at[0]).powi(2) + (next[1] - at[1]).powi(2)).sqrt();
            if left <= leg {
                let s = if leg > 0.0 { left / leg } else { 1.0 };
                return [at[0] + s * (next[0] - at[0]), at[1] + s * (next[1] - at[1])];
            }
            left -= leg;
            at = next;
        }
        at
    }

    /// Is a DER at `position` [m] silenced at `now`?
    pub fn blocks(&self, now: Instant, position: [f64; 2]) -> bool {
        self.active(now) && in_disk(self.center_at(now), self.radius, position)
    }
}

/// A mobile jammer's position updates, every [`MOBILE_STEP`].
fn mobile_step() -> Span {
    Span::from_secs(MOBILE_STEP)
}

/// Whole position updates of a mobile jammer in `elapsed`.
fn steps(elapsed: Span) -> u64 {
    elapsed.whole(mobile_step())
}

impl Attack for Jammer {
    fn jams(&self, now: Instant, position: [f64; 2]) -> bool {
        self.blocks(now, position)
    }

    fn next_change(&self, now: Instant) -> Option<Instant> {
        if now < self.start {
            return Some(self.start);
        }
        if self.until.is_some_and(|u| now >= u) {
            return None;
        }
        let edge = match self.timing {
            Timing::Always => None,
            Timing::Duty { period, on } => {
                let k = now.span_since(self.start).whole(period);
                let on_end = self.start + period * k + on;
                Some(if now < on_end {
                    on_end
                } else {
                    self.start + period * (k + 1)
                })
            }
            Timing::Discovery {
                tertiary_period,
                discovery,
            } => {
                let k = now.nanos() / tertiary_period.nanos();
                let off = Instant::ZERO + tertiary_period * k + discovery;
                Some(if now < off {
                    off
                } else {
                    Instant::ZERO + tertiary_period * (k + 1)
                })
            }
        };
        let moved = (!self.path.is_empty())
            .then(|| self.start + mobile_step() * (steps(now.span_since(self.start)) + 1));
        [self.until, edge, moved].into_iter().flatten().min()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(secs: f64) -> Instant {
        Instant::from_secs(secs)
    }

    #[test]
    fn blocks_inside_while_active() {
        let j = Jammer::constant([170.0, -40.0], 60.0, at(5.0), Some(at(45.0)));
        assert!(!j.blocks(at(4.9), [150.0, 0.0]));
        assert!(j.blocks(at(5.0), [150.0, 0.0]));
        assert!(!j.blocks(at(5.0), [0.0, 0.0]));
        assert!(!j.blocks(at(45.0), [150.0, 0.0]));
        assert_eq!(j.next_change(at(0.0)), Some(at(5.0)));
        assert_eq!(j.next_change(at(5.0)), Some(at(45.0)));
        assert_eq!(j.next_change(at(45.0)), None);
    }

    /// A duty-cycled jammer is on at the start of each period, a discovery jammer during
    /// discovery only; each says when it switches next.
    #[test]
    fn a_timed_jammer_is_on_in_its_windows_only() {
        let s = Span::from_secs;
        let cases = [
            (
                2.0,
                Timing::Duty {
                    period: s(4.0),
                    on: s(1.0),
                },
                &[
                    (2.0, true),
                    (2.9, true),
                    (3.0, false),
                    (5.9, false),
                    (6.0, true),
                    (6.5, true),
                    (7.0, false),
                ][..],
                [(2.5, 3.0), (3.5, 6.0)],
            ),
            (
                0.0,
                Timing::Discovery {
                    tertiary_period: s(20.0),
                    discovery: s(10.0),
                },
                &[
                    (0.0, true),
                    (9.9, true),
                    (10.0, false),
                    (19.9, false),
                    (20.0, true),
                    (30.5, false),
                ][..],
                [(3.0, 10.0), (12.0, 20.0)],
            ),
        ];
        for (start, timing, on, switches) in cases {
            let mut j = Jammer::constant([0.0, 0.0], 10.0, at(start), None);
            j.timing = timing;
            for &(t, active) in on {
                assert_eq!(j.active(at(t)), active, "{timing:?} at {t} s");
            }
            for (t, change) in switches {
                assert_eq!(j.next_change(at(t)), Some(at(change)), "{timing:?} after {t} s");
            }
        }
    }

    #[test]
    fn a_mobile_jammer_drives_its_path_in_steps() {
        let mut j = Jammer::constant([0.0, 0.0], 10.0, at(1.0), None);
        j.path = vec![[100.0, 0.0], [100.0, 100.0]];
        j.speed = 10.0;
        assert_eq!(j.center_at(at(1.0)), [0.0, 0.0]);
        assert_eq!(j.center_at(at(1.05)), [0.0, 0.0]);
        assert_eq!(j.center_at(at(6.0)), [50.0, 0.0]);
        assert_eq!(j.center_at(at(16.0)), [100.0, 50.0]);
        assert_eq!(j.center_at(at(100.0)), [100.0, 100.0]);
        assert!(!j.blocks(at(1.0), [60.0, 0.0]) && j.blocks(at(7.0), [60.0, 0.0]));
        assert_eq!(j.next_change(at(1.0)), Some(at(1.1)));
    }
}
