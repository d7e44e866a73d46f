//! The agent's clock: integer nanoseconds, so that deadlines on the primary-period grid compare
//! exactly (no epsilon) and no rounding piles up over a long run.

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
        self.0 as f64 * 1e-9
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
}
