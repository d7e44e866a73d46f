//! Distributed secondary control: robust broadcast gossip of `[v̄, ī/α]` and two PI loops that
//! produce the reference corrections `δx^v` and `δx^i` (eqs. v_star, correction, alpha).
//!
//! Deviations from the printed equations, explained in docs/model.md:
//! - the current consensus is over per-unit currents `ĩ_u/α_u`, and the current error is
//!   `α_u·s̄_u − ĩ_u`, which is zero at every VSC exactly under proportional sharing;
//! - the voltage error is `v_ref − v̄_u` (restoration to the reference);
//! - with no packet in a period (R = 0) the agent keeps its own previous estimate in place of
//!   the neighbours' average, instead of `[0, ĩ_u/(α_u·V)]`.

use crate::pi::Pi;

/// Gains and limits of the secondary loops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondaryGains {
    /// K^sc_{v,p} [V/V].
    pub kp_v: f64,
    /// K^sc_{v,i} [V/(V·s)].
    pub ki_v: f64,
    /// K^sc_{i,p} [V/A].
    pub kp_i: f64,
    /// K^sc_{i,i} [V/(A·s)].
    pub ki_i: f64,
    /// T^sc, secondary period [s].
    pub period: f64,
    /// Largest magnitude of each correction [V].
    pub limit: f64,
}

/// One VSC's secondary controller.
#[derive(Clone, Debug)]
pub struct Secondary {
    v_ref: f64,
    /// α_u = P_{u,M}/Σ_{v∈V} P_{v,M}, share of the VSC current (eq. alpha).
    alpha: f64,
    /// β_u = 1/V, consensus weight of the local measurement.
    beta: f64,
    /// a_u = [v̄_u, s̄_u]: estimates of the average voltage [V] and per-unit current [A].
    estimate: [f64; 2],
    pi_v: Pi,
    pi_i: Pi,
    /// Sum and count of the primary samples of the running period (the local measurement
    /// m_u is their mean, which filters the power-talk ripple and measurement noise).
    sum_v: f64,
    sum_i: f64,
    samples: u32,
    /// Sum and count R of the neighbours' states received in the running period.
    inbox: [f64; 2],
    received: u32,
    dv: f64,
    di: f64,
}

impl Secondary {
    pub fn new(v_ref: f64, gains: &SecondaryGains) -> Self {
        let l = gains.limit;
        Secondary {
            v_ref,
            alpha: 1.0,
            beta: 1.0,
            estimate: [v_ref, 0.0],
            pi_v: Pi::new(gains.kp_v, gains.ki_v, gains.period, -l, l),
            pi_i: Pi::new(gains.kp_i, gains.ki_i, gains.period, -l, l),
            sum_v: 0.0,
            sum_i: 0.0,
            samples: 0,
            inbox: [0.0; 2],
            received: 0,
            dv: 0.0,
            di: 0.0,
        }
    }

    /// Tunes the consensus to a new voltage-source set: α_u and V (β_u = 1/V).
    pub fn set_share(&mut self, alpha: f64, vsc_count: usize) {
        self.alpha = alpha;
        self.beta = 1.0 / vsc_count.max(1) as f64;
    }

    /// Starts from the given corrections and from the local measurement as the estimate, so
    /// that entering VSC mode does not move the voltage reference.
    pub fn start(&mut self, v: f64, i: f64, dv: f64, di: f64) {
        self.estimate = [v, i / self.alpha];
        self.pi_v.reset_to(dv, 0.0);
        self.pi_i.reset_to(di, 0.0);
        self.dv = dv;
        self.di = di;
        self.clear();
    }

    fn clear(&mut self) {
        self.sum_v = 0.0;
        self.sum_i = 0.0;
        self.samples = 0;
        self.inbox = [0.0; 2];
        self.received = 0;
    }

    /// Adds one primary-period measurement (v [V], i [A]) to the running period.
    #[inline]
    pub fn accumulate(&mut self, v: f64, i: f64) {
        self.sum_v += v;
        self.sum_i += i;
        self.samples += 1;
    }

    /// A neighbour's state `a_j` received in the running period.
    pub fn receive(&mut self, v_bar: f64, i_bar_pu: f64) {
        self.inbox[0] += v_bar;
        self.inbox[1] += i_bar_pu;
        self.received += 1;
    }

    /// Ends a secondary period: gossip update, then both PI loops. Returns the new state
    /// `a_u(k+1)` to broadcast. Without samples in the period nothing changes. `held` is the
    /// primary loop's saturation (+1 on its upper current limit, −1 on its lower, 0 free):
    /// the corrections' integrators do not move further that way, since a larger (smaller)
    /// reference cannot raise (lower) the current of a converter on its limit. Without this a
    /// VSC set that must absorb more than it can winds its corrections up by tens of volts,
    /// and they then hold it on the limit after the load has come back (docs/model.md).
    pub fn step(&mut self, held: i8) -> [f64; 2] {
        if self.samples == 0 {
            self.received = 0;
            self.inbox = [0.0; 2];
            return self.estimate;
        }
        let n = f64::from(self.samples);
        let (v, i) = (self.sum_v / n, self.sum_i / n);
        let m = [v, i / self.alpha];
        let others = if self.received > 0 {
            let r = f64::from(self.received);
            [self.inbox[0] / r, self.inbox[1] / r]
        } else {
            self.estimate
        };
        let b = self.beta;
        self.estimate = [
            b * m[0] + (1.0 - b) * others[0],
            b * m[1] + (1.0 - b) * others[1],
        ];
        self.dv = self.pi_v.update_held(self.v_ref - self.estimate[0], held);
        self.di = self
            .pi_i
            .update_held(self.alpha * self.estimate[1] - i, held);
        self.clear();
        self.estimate
    }

    /// Whether a neighbour's state came in during the running period.
    pub fn heard(&self) -> bool {
        self.received > 0
    }

    /// δx^v + δx^i [V], the correction added to the droop reference.
    #[inline]
    pub fn correction(&self) -> f64 {
        self.dv + self.di
    }

    /// (δx^v, δx^i) [V].
    pub fn corrections(&self) -> (f64, f64) {
        (self.dv, self.di)
    }

    /// a_u = [v̄_u, s̄_u].
    pub fn estimate(&self) -> [f64; 2] {
        self.estimate
    }

    /// Drops the samples and packets of the running period (after a suspension).
    pub fn discard_period(&mut self) {
        self.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> SecondaryGains {
        SecondaryGains {
            kp_v: 0.1,
            ki_v: 20.0,
            kp_i: 0.1,
            ki_i: 20.0,
            period: 0.01,
            limit: 20.0,
        }
    }

    #[test]
    fn raises_the_reference_when_the_voltage_is_low() {
        let mut s = Secondary::new(380.0, &gains());
        s.set_share(1.0, 1);
        s.start(378.0, 10.0, 0.0, 0.0);
        s.accumulate(378.0, 10.0);
        s.step(0);
        let (dv, di) = s.corrections();
        assert!(dv > 0.0, "dv = {dv}");
        assert!(
            di.abs() < 1e-12,
            "alone, a VSC has nothing to share: di = {di}"
        );
    }

    #[test]
    fn lowers_the_reference_of_a_vsc_above_its_share() {
        // Two VSCs with α = 1/2 each; this one carries 12 A, the neighbour reports a per-unit
        // current of 16 A (8 A actual): the average per-unit current is below this one's.
        let mut s = Secondary::new(380.0, &gains());
        s.set_share(0.5, 2);
        s.start(380.0, 12.0, 0.0, 0.0);
        s.accumulate(380.0, 12.0);
        s.receive(380.0, 16.0);
        s.step(0);
        assert!(s.corrections().1 < 0.0);
    }

    #[test]
    fn keeps_its_estimate_without_packets() {
        let mut s = Secondary::new(380.0, &gains());
        s.set_share(0.25, 4);
        s.start(379.0, 5.0, 0.0, 0.0);
        let before = s.estimate();
        s.accumulate(379.0, 5.0);
        let after = s.step(0);
        // m = [379, 20] equals the previous estimate, so R = 0 changes nothing.
        assert_eq!(before, after);
    }

    /// A VSC on its lower current limit under a bus held 22 V high (the CSCs inject more
    /// than the load takes): free, its voltage correction winds down to its −20 V limit within a second; held
    /// (−1), the integrators stay put and the correction keeps only its proportional part,
    /// so it is ready the moment the load comes back. Held the other way (+1), the same
    /// error still winds down.
    #[test]
    fn corrections_do_not_wind_up_against_a_saturated_converter() {
        let run = |held: i8| {
            let mut s = Secondary::new(380.0, &gains());
            s.set_share(1.0, 1);
            s.start(402.0, -3.0, 0.0, 0.0);
            for _ in 0..100 {
                s.accumulate(402.0, -3.0);
                s.step(held);
            }
            s.corrections().0
        };
        let (free, held, other) = (run(0), run(-1), run(1));
        assert!(free < -19.0, "free: {free}");
        assert!((held - 0.1 * (380.0 - 402.0)).abs() < 1e-9, "held: {held}");
        assert_eq!(other, free);
    }
}
