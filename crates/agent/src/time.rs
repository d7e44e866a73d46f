//! The agent's clock: integer nanoseconds, so that deadlines on the primary-period grid compare
//! exactly (no epsilon) and no rounding piles up over a long run.
//!
//! [`Instant`] is a point, [`Span`] a length of time between two points; power talk keeps its
//! whole timeline (symbols, slots, phases, deadlines) in them. A configured or dimensioned
//! duration in seconds becomes a [`Span`] once, rounded to the nearest nanosecond
//! ([`Span::from_secs`]), where the runtime is built.

use std::time::Duration;

/// A point in time: nanoseconds since the caller's origin (the run's start in the simulator).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Instant(u64);

impl Instant {
    /// The origin.
    pub const ZERO: Instant = Instant(0);

    pub const fn from_nanos(nanos: u64) -> Instant {
        Instant(nanos)
    }

    /// The instant nearest to `secs` [s], for callers that keep their time in seconds;
    /// negative or NaN times are the origin, times beyond 584 years saturate.
    pub fn from_secs(secs: f64) -> Instant {
        Instant((secs * 1e9).round() as u64)
    }

    pub const fn nanos(self) -> u64 {
        self.0
    }

    /// [s], for the physical models.
    pub fn secs(self) -> f64 {
        self.0 as f64 / 1e9
    }

    /// The span since `earlier` (zero if it is later).
    pub fn since(self, earlier: Instant) -> Duration {
        Duration::from_nanos(self.0.saturating_sub(earlier.0))
    }
}

impl std::ops::Add<Duration> for Instant {
    type Output = Instant;

    fn add(self, d: Duration) -> Instant {
        let nanos = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
        Instant(self.0.saturating_add(nanos))
    }
}

/// `impl $op<Span> for $t`: the nanoseconds' saturating `$f` (no wrap at either end of time).
macro_rules! saturating {
    ($($(#[doc = $doc:literal])* $t:ident $op:ident::$f:ident = $sat:ident;)*) => {$(
        impl std::ops::$op<Span> for $t {
            type Output = $t;

            $(#[doc = $doc])*
            #[inline]
            fn $f(self, d: Span) -> $t {
                $t(self.0.$sat(d.0))
            }
        }
    )*};
}

saturating! {
    /// `self + d`, saturating at the end of time.
    Instant Add::add = saturating_add;
    /// `self − d`, the origin if `d` reaches back before it.
    Instant Sub::sub = saturating_sub;
    /// `self + d`, saturating at the end of time.
    Span Add::add = saturating_add;
    /// `self − d`, zero if `d` is longer.
    Span Sub::sub = saturating_sub;
}

impl Instant {
    /// The span since `earlier` (zero if it is later), as a [`Span`].
    #[inline]
    pub const fn span_since(self, earlier: Instant) -> Span {
        Span(self.0.saturating_sub(earlier.0))
    }
}

/// A length of time: integer nanoseconds. Sums and multiples are exact (saturating at the end
/// of time), so interval boundaries built from them compare exactly with sample instants.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Span(u64);

impl Span {
    pub const ZERO: Span = Span(0);

    pub const fn from_nanos(nanos: u64) -> Span {
        Span(nanos)
    }

    /// The span nearest to `secs` [s] (a duration of the configuration or of the
    /// dimensioning); negative or NaN durations are zero, durations beyond 584 years saturate.
    pub fn from_secs(secs: f64) -> Span {
        Span((secs * 1e9).round() as u64)
    }

    /// Like [`Span::from_secs`], but at least one nanosecond: a period that divides.
    pub fn period(secs: f64) -> Span {
        Span(((secs * 1e9).round() as u64).max(1))
    }

    pub const fn nanos(self) -> u64 {
        self.0
    }

    /// [s], for the physical models and reports.
    pub fn secs(self) -> f64 {
        self.0 as f64 / 1e9
    }

    /// `n` times this span.
    #[inline]
    pub const fn times(self, n: usize) -> Span {
        Span(self.0.saturating_mul(n as u64))
    }

    /// How many whole `unit`s fit in this span (`unit` > 0).
    #[inline]
    pub const fn whole(self, unit: Span) -> u64 {
        self.0 / unit.0
    }
}

impl std::ops::Mul<u64> for Span {
    type Output = Span;

    #[inline]
    fn mul(self, n: u64) -> Span {
        Span(self.0.saturating_mul(n))
    }
}

impl From<Span> for Duration {
    fn from(s: Span) -> Duration {
        Duration::from_nanos(s.0)
    }
}

/// A period [s] of the configuration as a whole number of nanoseconds (at least one).
pub fn period(secs: f64) -> Duration {
    Duration::from_nanos(((secs * 1e9).round() as u64).max(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_primary_grid_is_exact() {
        let tpc = period(1e-4);
        assert_eq!(tpc, Duration::from_nanos(100_000));
        // 36 million steps of an hour land on the hour exactly.
        let mut t = Instant::ZERO;
        for _ in 0..1000 {
            t = t + tpc;
        }
        assert_eq!(t, Instant::from_secs(0.1));
        assert_eq!(
            Instant::from_nanos(36_000_000 * 100_000),
            Instant::from_secs(3600.0)
        );
        assert_eq!(Instant::from_secs(-1.0), Instant::ZERO);
        assert_eq!(
            Instant::from_secs(2.5).since(Instant::from_secs(3.0)),
            Duration::ZERO
        );
    }

    #[test]
    fn spans_are_exact_and_saturate() {
        let symbol = Span::from_secs(0.01);
        assert_eq!(symbol, Span::from_nanos(10_000_000));
        assert_eq!(Span::from_secs(0.0028), Span::from_nanos(2_800_000));
        assert_eq!(Span::from_secs(0.0), Span::ZERO);
        assert_eq!(Span::from_secs(-1.0), Span::ZERO);
        assert_eq!(Span::period(0.0), Span::from_nanos(1));
        // 28 symbols and a guard: 0.2828 s to the nanosecond.
        let t_dt = symbol.times(28) + Span::from_secs(0.0028);
        assert_eq!(t_dt, Span::from_nanos(282_800_000));
        assert_eq!(t_dt * 3, t_dt + t_dt + t_dt);
        let t = Instant::from_secs(10.0) + t_dt;
        assert_eq!(t, Instant::from_nanos(10_282_800_000));
        assert_eq!(t - t_dt, Instant::from_secs(10.0));
        assert_eq!(t.span_since(Instant::from_secs(10.0)), t_dt);
        assert_eq!(Instant::ZERO.span_since(t), Span::ZERO);
        assert_eq!(Instant::ZERO - t_dt, Instant::ZERO);
        assert_eq!(t_dt.whole(symbol), 28);
        assert_eq!(symbol - t_dt, Span::ZERO);
        assert_eq!(
            Instant::from_nanos(u64::MAX) + symbol,
            Instant::from_nanos(u64::MAX)
        );
        assert_eq!(Duration::from(t_dt), Duration::from_nanos(282_800_000));
        assert!((t_dt.secs() - 0.2828).abs() < 1e-15);
    }
}
