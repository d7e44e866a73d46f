//! A discrete PI controller with output limits and a clamped integrator (anti-windup).

/// `u[k] = clamp(K_p·e[k] + I[k])` with `I[k] = I[k−1] + K_i·T·e[k]`, output clamped to
/// `[lo, hi]`. Anti-windup by conditional integration: while the output is saturated, the
/// integrator does not move further into the saturation, so the loop leaves the limit as soon
/// as the error changes sign.
#[derive(Clone, Debug, PartialEq)]
pub struct Pi {
    /// K_p, proportional gain [output/error].
    pub kp: f64,
    /// K_i, integral gain [output/(error·s)].
    pub ki: f64,
    /// T, sampling period [s].
    pub period: f64,
    /// Lower output limit.
    pub lo: f64,
    /// Upper output limit.
    pub hi: f64,
    integral: f64,
}

impl Pi {
    pub fn new(kp: f64, ki: f64, period: f64, lo: f64, hi: f64) -> Self {
        Pi {
            kp,
            ki,
            period,
            lo,
            hi,
            integral: 0.0,
        }
    }

    /// One sample: the error `e` in, the limited output out.
    #[inline]
    pub fn update(&mut self, e: f64) -> f64 {
        let integral = self.integral + self.ki * self.period * e;
        let u = self.kp * e + integral;
        // Without short-circuits: the sign of `e` is a coin toss in steady state, and a
        // branch on it is mispredicted every other sample.
        let winding = (u > self.hi) & (e > 0.0) | (u < self.lo) & (e < 0.0);
        self.integral = if winding { self.integral } else { integral };
        (self.kp * e + self.integral).clamp(self.lo, self.hi)
    }

    /// One sample whose integrator may not move towards `held` (+1: up, −1: down, 0: free):
    /// the loop drives an actuator that is itself on a limit in that direction, so
    /// integrating further would only wind up (cascaded anti-windup).
    #[inline]
    pub fn update_held(&mut self, e: f64, held: i8) -> f64 {
        let before = self.integral;
        let u = self.update(e);
        let moved = self.integral - before;
        if (held > 0 && moved > 0.0) || (held < 0 && moved < 0.0) {
            self.integral = before;
            return (self.kp * e + before).clamp(self.lo, self.hi);
        }
        u
    }

    /// Whether the output for error `e` (after `update(e)`) sits on a limit.
    pub fn saturated(&self, e: f64) -> bool {
        self.saturation(e) != 0
    }

    /// +1 if the output for error `e` sits on the upper limit, −1 on the lower, else 0.
    pub fn saturation(&self, e: f64) -> i8 {
        let u = self.kp * e + self.integral;
        if u >= self.hi {
            1
        } else if u <= self.lo {
            -1
        } else {
            0
        }
    }

    /// Sets the integrator so that the next `update(e)` returns `u` (bumpless transfer).
    pub fn reset_to(&mut self, u: f64, e: f64) {
        self.integral = u - (self.kp + self.ki * self.period) * e;
    }

    /// Changes the output limits.
    pub fn set_limits(&mut self, lo: f64, hi: f64) {
        self.lo = lo;
        self.hi = hi;
    }

    pub fn integral(&self) -> f64 {
        self.integral
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_a_constant_error() {
        let mut pi = Pi::new(2.0, 10.0, 0.1, -100.0, 100.0);
        assert!((pi.update(1.0) - (2.0 + 1.0)).abs() < 1e-12);
        assert!((pi.update(1.0) - (2.0 + 2.0)).abs() < 1e-12);
        assert!((pi.integral() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn saturates_without_winding_up() {
        let mut pi = Pi::new(1.0, 100.0, 0.1, -5.0, 5.0);
        for _ in 0..1000 {
            assert!(pi.update(2.0) <= 5.0);
        }
        // The integrator stopped where the output reached the limit.
        assert!(pi.integral() <= 5.0 - 2.0 + 100.0 * 0.1 * 2.0);
        // A few samples of negative error bring the output off the limit.
        pi.update(-1.0);
        assert!(pi.update(-1.0) < 5.0);
    }

    #[test]
    fn bumpless_reset() {
        let mut pi = Pi::new(3.0, 170.0, 1e-4, -50.0, 50.0);
        pi.reset_to(12.5, 0.2);
        assert!((pi.update(0.2) - 12.5).abs() < 1e-12);
        // Far from the limits' reach of the proportional term alone, too.
        pi.reset_to(10.0, -3.05);
        assert!((pi.update(-3.05) - 10.0).abs() < 1e-12);
    }
}
