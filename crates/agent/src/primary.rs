//! Primary control of a voltage-source converter: droop plus a PI voltage loop.

use crate::pi::Pi;

/// `v*_u = v_ref + δx^v + δx^i − r_u·i_f` (eq. v_star), tracked by a PI loop at `T^pc` whose
/// output is the converter's current command, limited to its rating.
///
/// `i_f` is the output current through a first-order low-pass filter of time constant τ_f.
/// With an ideal converter the measured current is the previous command, and the droop term
/// closes an algebraic loop of gain `K^pc_p·r_u` (1.155 with Table II's values) that alone
/// would oscillate at the sampling frequency; the filter removes that loop at high frequency
/// and leaves the steady state `v = v_ref + δx − r_u·i` unchanged (docs/model.md).
#[derive(Clone, Debug)]
pub struct Primary {
    /// v_ref, reference voltage [V].
    pub v_ref: f64,
    /// r_u, virtual (droop) resistance [Ω].
    pub droop: f64,
    /// The voltage loop, K^pc_p [A/V] and K^pc_i [A/(V·s)] at T^pc.
    pi: Pi,
    /// T^pc/(τ_f + T^pc), the filter's weight of a new sample.
    filter_weight: f64,
    /// i_f, the filtered output current [A].
    i_filtered: f64,
    /// The error of the last command [V].
    last_error: f64,
    /// v*_u of the last command [V].
    last_reference: f64,
}

/// Gains and period of the primary loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimaryGains {
    /// T^pc, primary period [s].
    pub period: f64,
    /// K^pc_p [A/V].
    pub kp: f64,
    /// K^pc_i [A/(V·s)].
    pub ki: f64,
    /// τ_f, time constant of the filter on the current in the droop term [s] (0: no filter).
    pub current_filter: f64,
}

impl PrimaryGains {
    /// Table II's K^pc_p = 3 A/V and K^pc_i = 170 A/(V·s) at T^pc = 0.1 ms, with sdmg's
    /// τ_f = 1 ms (docs/model.md).
    pub const TABLE_II: PrimaryGains = PrimaryGains {
        period: 1e-4,
        kp: 3.0,
        ki: 170.0,
        current_filter: 1e-3,
    };
}

impl Primary {
    /// `limit` is the converter's current rating [A]: the command stays in `[−limit, limit]`.
    pub fn new(v_ref: f64, droop: f64, gains: &PrimaryGains, limit: f64) -> Self {
        let PrimaryGains {
            period,
            kp,
            ki,
            current_filter,
        } = *gains;
        Primary {
            v_ref,
            droop,
            pi: Pi::new(kp, ki, period, -limit, limit),
            filter_weight: period / (current_filter + period),
            i_filtered: 0.0,
            last_error: 0.0,
            last_reference: v_ref,
        }
    }

    /// v*_u for the filtered current `i_f` [A] and correction `correction` = δx^v + δx^i [V].
    #[inline]
    pub fn reference(&self, i_f: f64, correction: f64) -> f64 {
        self.v_ref + correction - self.droop * i_f
    }

    /// One primary period: measured output voltage `v` [V] and current `i` [A] in, current
    /// command [A] out.
    #[inline]
    pub fn command(&mut self, v: f64, i: f64, correction: f64) -> f64 {
        self.i_filtered += self.filter_weight * (i - self.i_filtered);
        let reference = self.reference(self.i_filtered, correction);
        let e = reference - v;
        self.last_reference = reference;
        self.last_error = e;
        self.pi.update(e)
    }

    /// v*_u [V] that the last command tracked.
    pub fn last_reference(&self) -> f64 {
        self.last_reference
    }

    /// Whether the last command sat on the current limit: the voltage loop then no longer
    /// follows its reference.
    pub fn saturated(&self) -> bool {
        self.pi.saturated(self.last_error)
    }

    /// +1 if the last command sat on the upper current limit, −1 on the lower, else 0.
    pub fn saturation(&self) -> i8 {
        self.pi.saturation(self.last_error)
    }

    /// Starts the loop in steady state at current `i`, so that its next output, for the same
    /// measurements, is `i_cmd`.
    pub fn reset_to(&mut self, i_cmd: f64, v: f64, i: f64, correction: f64) {
        self.i_filtered = i;
        self.last_reference = self.reference(i, correction);
        let e = self.last_reference - v;
        self.pi.reset_to(i_cmd, e);
    }

    pub fn set_limit(&mut self, limit: f64) {
        self.pi.set_limits(-limit, limit);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table II's gains at period `h` with filter τ_f.
    fn gains(h: f64, current_filter: f64) -> PrimaryGains {
        PrimaryGains {
            period: h,
            current_filter,
            ..PrimaryGains::TABLE_II
        }
    }

    /// A VSC feeding a resistive load through the bus capacitance: in steady state the loop
    /// holds v = v_ref − r·i exactly (the integrator removes the error).
    #[test]
    fn settles_on_the_droop_line() {
        let (c, r_load, h) = (2.2e-3, 20.0, 1e-4);
        let mut p = Primary::new(380.0, 0.385, &gains(h, 1e-3), 100.0);
        let mut v = 380.0;
        let mut i = 0.0;
        for _ in 0..50_000 {
            i = p.command(v, i, 0.0);
            v += h / c * (i - v / r_load);
        }
        let want_i = 380.0 / (r_load + 0.385);
        assert!((i - want_i).abs() < 1e-6, "i = {i}, want {want_i}");
        assert!((v - (380.0 - 0.385 * i)).abs() < 1e-6);
    }

    #[test]
    fn respects_the_rating() {
        let mut p = Primary::new(380.0, 0.385, &PrimaryGains::TABLE_II, 5.0);
        for _ in 0..100 {
            let i = p.command(300.0, 0.0, 0.0);
            assert!(i <= 5.0);
        }
    }

    #[test]
    fn bumpless_start() {
        let mut p = Primary::new(380.0, 0.385, &PrimaryGains::TABLE_II, 50.0);
        p.reset_to(7.5, 379.0, 7.5, 1.5);
        assert!((p.command(379.0, 7.5, 1.5) - 7.5).abs() < 1e-12);
    }

    /// Without the filter, the droop's algebraic loop (gain K_p·r = 1.155 > 1) oscillates at
    /// the sampling frequency: the reason the filter exists.
    #[test]
    fn unfiltered_droop_loop_oscillates() {
        let (c, r_load, h) = (2.2e-3, 20.0, 1e-4);
        let mut p = Primary::new(380.0, 0.385, &gains(h, 0.0), 100.0);
        let (mut v, mut i) = (380.0, 0.0);
        let mut swing: f64 = 0.0;
        for k in 0..5_000 {
            let next = p.command(v, i, 0.0);
            if k > 4_000 {
                swing = swing.max((next - i).abs());
            }
            i = next;
            v += h / c * (i - v / r_load);
        }
        assert!(swing > 10.0, "swing {swing}");
    }
}
