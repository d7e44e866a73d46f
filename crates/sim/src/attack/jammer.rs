//! A jammer: a disk in which no DER can send or receive while the jammer is on.

use crate::wireless::in_disk;

/// A denial-of-service jammer, active on `[start, until)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jammer {
    /// Centre of the jammed disk [m].
    pub center: [f64; 2],
    /// Radius of the jammed disk [m].
    pub radius: f64,
    /// Switch-on time [s].
    pub start: f64,
    /// Switch-off time [s], `f64::INFINITY` for never.
    pub until: f64,
}

impl Jammer {
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.until
    }

    /// Is a DER at `position` [m] silenced at time `t` [s]?
    pub fn blocks(&self, t: f64, position: [f64; 2]) -> bool {
        self.active(t) && in_disk(self.center, self.radius, position)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_inside_while_active() {
        let j = Jammer {
            center: [170.0, -40.0],
            radius: 60.0,
            start: 5.0,
            until: 45.0,
        };
        assert!(!j.blocks(4.9, [150.0, 0.0]));
        assert!(j.blocks(5.0, [150.0, 0.0]));
        assert!(!j.blocks(5.0, [0.0, 0.0]));
        assert!(!j.blocks(45.0, [150.0, 0.0]));
    }
}
