//! Distributed secondary control: robust broadcast gossip and two PI loops that produce the
//! reference corrections `δx^v` and `δx^i` (eqs. v_star, correction, alpha).
//!
//! Two forms ([`SecondaryForm`]). The default, [`SecondaryForm::Consistent`], deviates from
//! the printed equations where they are inconsistent (docs/model.md, "Secondary control"):
//! - the current consensus is over per-unit currents `ĩ_u/α_u`, and the current error is
//!   `α_u·s̄_u − ĩ_u`, which is zero at every VSC exactly under proportional sharing;
//! - the voltage error is `v_ref − v̄_u` (restoration to the reference);
//! - with no packet in a period (R = 0) the agent keeps its own previous estimate in place of
//!   the neighbours' average, instead of `[0, ĩ_u/(α_u·V)]`.
//!
//! [`SecondaryForm::Paper`] runs the equations as printed: gossip of `[v̄_u, ī_u]` with the
//! local measurement `[ṽ_u, ĩ_u]`, errors `ĩ_u − α_u·V·ī_u` and `ṽ_u − v̄_u`, and the R = 0
//! fallback `a'_u = [0, ĩ_u/(α_u·V)]`. One adaptation to sdmg's timing: a VSC's state is
//! broadcast at the tick that ends a period and used in the next, so in the first period
//! after a start or a suspension nothing can have come in; there the agent mixes in its own
//! estimate, as the consistent form does, instead of taking that period as a silent one.

use crate::pi::Pi;

/// Which equations the secondary control runs (docs/model.md, "Secondary control").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SecondaryForm {
    /// sdmg's self-consistent form (the default): consensus on `[v̄_u, ĩ_u/α_u]`, errors
    /// `v_ref − v̄_u` and `α_u·s̄_u − ĩ_u`, own previous estimate when nothing is received.
    #[default]
    Consistent,
    /// The paper's equations exactly as printed: consensus on `[v̄_u, ī_u]` with
    /// `m_u = [ṽ_u, ĩ_u]`, PI errors `ṽ_u − v̄_u` and `ĩ_u − α_u·V·ī_u` (eq. correction),
    /// `a'_u = [0, ĩ_u/(α_u·V)]` in a period without packets.
    Paper,
}

impl SecondaryForm {
    /// The scenario's spelling (`[control] secondary_form`).
    pub fn as_str(self) -> &'static str {
        match self {
            SecondaryForm::Consistent => "consistent",
            SecondaryForm::Paper => "paper",
        }
    }
}

/// Gains and limits of the secondary loops, and the form of its equations.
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
    /// Which equations: sdmg's consistent form or the paper's as printed.
    pub form: SecondaryForm,
    /// F of the mean-subsequence-reduced update (W-MSR, docs/security.md): of the states
    /// received in a period, the F largest above this VSC's own and the F smallest below it
    /// are dropped, per component; 0 averages them all.
    pub trim: usize,
    /// A neighbour's voltage estimate v̄_j farther than this from the VSC's own measured
    /// voltage [V] is implausible: refused, and its sender flagged; 0 accepts every value.
    pub plausibility: f64,
}

/// One VSC's secondary controller.
#[derive(Clone, Debug)]
pub struct Secondary {
    v_ref: f64,
    form: SecondaryForm,
    /// α_u = P_{u,M}/Σ_{v∈V} P_{v,M}, share of the VSC current (eq. alpha).
    alpha: f64,
    /// β_u = 1/V, consensus weight of the local measurement.
    beta: f64,
    /// V, the number of VSCs of the set (at least 1).
    vsc_count: f64,
    /// a_u: estimates of the average voltage v̄_u [V] and, in the consistent form, of the
    /// per-unit current s̄_u [A]; in the paper's form of the average current ī_u [A].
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
    /// W-MSR's F, and the states received in the running period when F > 0.
    trim: usize,
    states: Vec<[f64; 2]>,
    /// The plausibility bound on v̄_j [V] (0: none).
    plausibility: f64,
    /// ṽ_u of the last completed period [V]: the states gossiped at a tick arrive before any
    /// sample of the new period.
    measured: Option<f64>,
    /// Whether the running period follows a period in which this VSC gossiped, so that its
    /// neighbours could have sent it their states (false after a start or a suspension).
    primed: bool,
    dv: f64,
    di: f64,
}

impl Secondary {
    pub fn new(v_ref: f64, gains: &SecondaryGains) -> Self {
        let l = gains.limit;
        Secondary {
            v_ref,
            form: gains.form,
            alpha: 1.0,
            beta: 1.0,
            vsc_count: 1.0,
            estimate: [v_ref, 0.0],
            pi_v: Pi::new(gains.kp_v, gains.ki_v, gains.period, -l, l),
            pi_i: Pi::new(gains.kp_i, gains.ki_i, gains.period, -l, l),
            sum_v: 0.0,
            sum_i: 0.0,
            samples: 0,
            inbox: [0.0; 2],
            received: 0,
            trim: gains.trim,
            states: Vec::new(),
            plausibility: gains.plausibility,
            measured: None,
            primed: false,
            dv: 0.0,
            di: 0.0,
        }
    }

    /// Tunes the consensus to a new voltage-source set: α_u and V (β_u = 1/V).
    pub fn set_share(&mut self, alpha: f64, vsc_count: usize) {
        self.alpha = alpha;
        self.vsc_count = vsc_count.max(1) as f64;
        self.beta = 1.0 / self.vsc_count;
    }

    /// Which equations this controller runs.
    pub fn form(&self) -> SecondaryForm {
        self.form
    }

    /// Starts from the given corrections and from the local measurement as the estimate, so
    /// that entering VSC mode does not move the voltage reference: the estimate is what it
    /// would be under proportional sharing, `[v, i/α_u]` (consistent) or `[v, i/(α_u·V)]`
    /// (paper), so that both errors start at zero.
    pub fn start(&mut self, v: f64, i: f64, dv: f64, di: f64) {
        self.estimate = match self.form {
            SecondaryForm::Consistent => [v, i / self.alpha],
            SecondaryForm::Paper => [v, i / (self.alpha * self.vsc_count)],
        };
        self.pi_v.reset_to(dv, 0.0);
        self.pi_i.reset_to(di, 0.0);
        self.dv = dv;
        self.di = di;
        self.clear();
        self.primed = false;
    }

    fn clear(&mut self) {
        self.sum_v = 0.0;
        self.sum_i = 0.0;
        self.samples = 0;
        self.inbox = [0.0; 2];
        self.received = 0;
        self.states.clear();
    }

    /// Adds one primary-period measurement (v [V], i [A]) to the running period.
    #[inline]
    pub fn accumulate(&mut self, v: f64, i: f64) {
        self.sum_v += v;
        self.sum_i += i;
        self.samples += 1;
    }

    /// A neighbour's state `a_j` received in the running period; `false` when it is
    /// implausible (its v̄_j farther than the bound from this VSC's own measured voltage in
    /// the period so far) and was refused.
    pub fn receive(&mut self, v_bar: f64, i_bar_pu: f64) -> bool {
        if self.plausibility > 0.0 {
            let own = if self.samples > 0 {
                Some(self.sum_v / f64::from(self.samples))
            } else {
                self.measured
            };
            if own.is_some_and(|v| (v_bar - v).abs() > self.plausibility) {
                return false;
            }
        }
        self.inbox[0] += v_bar;
        self.inbox[1] += i_bar_pu;
        self.received += 1;
        if self.trim > 0 {
            self.states.push([v_bar, i_bar_pu]);
        }
        true
    }

    /// The mean of the states received, per component without the F_u largest above `own`
    /// and the F_u smallest below it (W-MSR). F_u is `trim`, but
    /// at most ⌊(R − 1)/2⌋ of the R states received: a VSC that heard fewer than 2F + 1
    /// neighbours would otherwise drop every state unlike its own and stop converging
    /// (docs/security.md). At least one state is always kept.
    fn reduced_mean(&mut self, own: [f64; 2]) -> [f64; 2] {
        let f = self.trim.min(self.states.len().saturating_sub(1) / 2);
        let mut out = own;
        for (c, o) in out.iter_mut().enumerate() {
            let mut x: Vec<f64> = self.states.iter().map(|s| s[c]).collect();
            x.sort_by(f64::total_cmp);
            let above = x.iter().filter(|&&v| v > *o).count().min(f);
            let below = x.iter().filter(|&&v| v < *o).count().min(f);
            let kept = &x[below..x.len() - above];
            if !kept.is_empty() {
                *o = kept.iter().sum::<f64>() / kept.len() as f64;
            }
        }
        out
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
        self.measured = Some(v);
        let (alpha, count) = (self.alpha, self.vsc_count);
        // m_u(k), and a'_u(k) for a period without packets (R = 0).
        let (m, fallback) = match self.form {
            SecondaryForm::Consistent => ([v, i / alpha], self.estimate),
            SecondaryForm::Paper => ([v, i], [0.0, i / (alpha * count)]),
        };
        let others = if self.received > 0 && self.trim > 0 {
            let own = self.estimate;
            self.reduced_mean(own)
        } else if self.received > 0 {
            let r = f64::from(self.received);
            [self.inbox[0] / r, self.inbox[1] / r]
        } else if self.primed {
            fallback
        } else {
            // The first period after a start or a suspension: the neighbours broadcast at
            // the tick that ends it, so nothing can have come in yet (docs/model.md).
            self.estimate
        };
        self.primed = true;
        let b = self.beta;
        self.estimate = [
            b * m[0] + (1.0 - b) * others[0],
            b * m[1] + (1.0 - b) * others[1],
        ];
        let (error_v, error_i) = match self.form {
            SecondaryForm::Consistent => {
                (self.v_ref - self.estimate[0], alpha * self.estimate[1] - i)
            }
            // Eq. (correction) as printed.
            SecondaryForm::Paper => (v - self.estimate[0], i - alpha * count * self.estimate[1]),
        };
        self.dv = self.pi_v.update_held(error_v, held);
        self.di = self.pi_i.update_held(error_i, held);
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

    /// a_u = [v̄_u, s̄_u] (consistent form) or [v̄_u, ī_u] (paper's form).
    pub fn estimate(&self) -> [f64; 2] {
        self.estimate
    }

    /// The estimate of the whole set's current [A] that `a` (a state this controller
    /// returned) holds: the per-unit current s̄_u in the consistent form (under proportional
    /// sharing `ĩ_u/α_u` is the set's current), `V·ī_u` in the paper's form.
    pub fn set_current(&self, a: [f64; 2]) -> f64 {
        match self.form {
            SecondaryForm::Consistent => a[1],
            SecondaryForm::Paper => self.vsc_count * a[1],
        }
    }

    /// Drops the samples and packets of the running period (after a suspension).
    pub fn discard_period(&mut self) {
        self.clear();
        self.primed = false;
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
            form: SecondaryForm::Consistent,
            trim: 0,
            plausibility: 0.0,
        }
    }

    /// The paper's form, with limits wide enough that the hand-computed values below are
    /// not clamped. With these gains one step of a PI from rest outputs
    /// `K_p·e + K_i·T·e = (0.1 + 20·0.01)·e = 0.3·e`.
    fn paper(limit: f64) -> SecondaryGains {
        SecondaryGains {
            limit,
            form: SecondaryForm::Paper,
            trim: 0,
            plausibility: 0.0,
            ..gains()
        }
    }

    /// A VSC at v_ref = 380 V with share α = `alpha` among `n`, started at `v` [V] and `i` [A]
    /// with no correction.
    fn started(alpha: f64, n: usize, v: f64, i: f64) -> Secondary {
        let mut s = Secondary::new(380.0, &gains());
        s.set_share(alpha, n);
        s.start(v, i, 0.0, 0.0);
        s
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn raises_the_reference_when_the_voltage_is_low() {
        let mut s = started(1.0, 1, 378.0, 10.0);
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
        let mut s = started(0.5, 2, 380.0, 12.0);
        s.accumulate(380.0, 12.0);
        s.receive(380.0, 16.0);
        s.step(0);
        assert!(s.corrections().1 < 0.0);
    }

    #[test]
    fn keeps_its_estimate_without_packets() {
        let mut s = started(0.25, 4, 379.0, 5.0);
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
            let mut s = started(1.0, 1, 402.0, -3.0);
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

    /// Eq. (correction) and the gossip with R > 0, as printed. V = 2, α_u = 1/4, β = 1/2;
    /// two primary samples (381 V, 10 A) and (379 V, 14 A): m_u = [380, 12]; one packet
    /// a_j = [384, 8]. Then a_u(k+1) = ½·[380, 12] + ½·[384, 8] = [382, 10];
    /// δx^v = 0.3·(ṽ − v̄) = 0.3·(380 − 382) = −0.6 V;
    /// δx^i = 0.3·(ĩ − α·V·ī) = 0.3·(12 − ¼·2·10) = 0.3·7 = 2.1 V.
    #[test]
    fn paper_form_update_with_packets() {
        let mut s = Secondary::new(380.0, &paper(1000.0));
        assert_eq!(s.form(), SecondaryForm::Paper);
        s.set_share(0.25, 2);
        s.start(380.0, 10.0, 0.0, 0.0);
        // The start is bumpless: ī_u = ĩ_u/(α_u·V) = 10/(¼·2) = 20 A.
        assert_eq!(s.estimate(), [380.0, 20.0]);
        s.accumulate(381.0, 10.0);
        s.accumulate(379.0, 14.0);
        s.receive(384.0, 8.0);
        let a = s.step(0);
        assert!(close(a[0], 382.0) && close(a[1], 10.0), "a = {a:?}");
        let (dv, di) = s.corrections();
        assert!(close(dv, -0.6), "dv = {dv}");
        assert!(close(di, 2.1), "di = {di}");
        // V·ī_u is the set's current.
        assert!(close(s.set_current(a), 20.0));
        // The printed voltage error is ṽ − v̄, not v_ref − v̄: the consistent form sees a
        // voltage error of 380 − 382 as well here, but a per-unit current consensus
        // ½·[380, 48] + ½·[384, 8] = [382, 28] and the error α·s̄ − ĩ = 7 − 12 = −5.
        let mut c = started(0.25, 2, 380.0, 10.0);
        c.accumulate(381.0, 10.0);
        c.accumulate(379.0, 14.0);
        c.receive(384.0, 8.0);
        let a = c.step(0);
        assert!(close(a[0], 382.0) && close(a[1], 28.0), "a = {a:?}");
        assert!(close(c.corrections().1, -1.5), "di = {}", c.corrections().1);
    }

    /// The R = 0 fallback as printed, a'_u = [0, ĩ_u/(α_u·V)]. V = 4 (β = ¼), α_u = ½,
    /// ĩ_u = 6 A. A first period with a packet a_j = [380, 2] leaves both errors at zero:
    /// ī = ¼·6 + ¾·2 = 3 = ĩ/(α·V). In the next period no packet comes in (R = 0), m_u =
    /// [380, 6]: a'_u = [0, 6/(½·4)] = [0, 3], a_u(k+1) = ¼·[380, 6] + ¾·[0, 3] = [95, 3.75];
    /// δx^v = 0.3·(380 − 95) = 85.5 V; δx^i = 0.3·(6 − ½·4·3.75) = −0.45 V. Within the
    /// ±20 V limit δx^v sits on +20 V after the first such period.
    #[test]
    fn paper_form_update_without_packets() {
        let run = |limit: f64| {
            let mut s = Secondary::new(380.0, &paper(limit));
            s.set_share(0.5, 4);
            s.start(380.0, 6.0, 0.0, 0.0);
            s.accumulate(380.0, 6.0);
            s.receive(380.0, 2.0);
            let a = s.step(0);
            assert!(close(a[0], 380.0) && close(a[1], 3.0), "a = {a:?}");
            assert_eq!(s.corrections(), (0.0, 0.0));
            s.accumulate(380.0, 6.0);
            assert!(!s.heard());
            let a = s.step(0);
            assert!(close(a[0], 95.0) && close(a[1], 3.75), "a = {a:?}");
            s.corrections()
        };
        let (dv, di) = run(1000.0);
        assert!(close(dv, 85.5), "dv = {dv}");
        assert!(close(di, -0.45), "di = {di}");
        let (dv, di) = run(20.0);
        assert_eq!(dv, 20.0);
        assert!(close(di, -0.45), "di = {di}");
    }

    /// In the first period after a start or a suspension nothing can have come in (the
    /// neighbours broadcast at the tick that ends it), so the paper's form mixes in its own
    /// estimate there instead of a'_u: ¼·[380, 6] + ¾·[380, 3] = [380, 3.75], no voltage
    /// error. A second silent period is a real R = 0 and takes the fallback.
    #[test]
    fn paper_form_first_period_is_not_a_silent_one() {
        let mut s = Secondary::new(380.0, &paper(1000.0));
        s.set_share(0.5, 4);
        for restart in [false, true] {
            s.start(380.0, 6.0, 0.0, 0.0);
            if restart {
                // A suspension in the middle of the period drops it.
                s.accumulate(375.0, 1.0);
                s.discard_period();
            }
            s.accumulate(380.0, 6.0);
            let a = s.step(0);
            assert!(close(a[0], 380.0) && close(a[1], 3.75), "a = {a:?}");
            assert!(close(s.corrections().0, 0.0));
            if !restart {
                s.accumulate(380.0, 6.0);
                let a = s.step(0);
                // ¼·380 + ¾·0 = 95.
                assert!(close(a[0], 95.0), "a = {a:?}");
            }
        }
    }

    /// Alone (V = 1, α = 1, β = 1) the gossip is the measurement in both forms, so the paper's
    /// errors are zero whatever the voltage: the printed form does not restore v_ref, where
    /// the consistent form does.
    #[test]
    fn w_msr_drops_the_extremes_beyond_the_own_value_per_component() {
        let g = SecondaryGains { trim: 1, ..gains() };
        let mut s = Secondary::new(380.0, &g);
        for (v, i) in [(380.0, 10.0), (381.0, 11.0), (405.0, 9.0), (379.0, 50.0)] {
            assert!(s.receive(v, i));
        }
        // Own [380, 10]: voltages 379 | 380, 381, 405 → drop 405 above and 379 below;
        // currents 9 | 10, 11, 50 → drop 50 above and 9 below.
        assert_eq!(s.reduced_mean([380.0, 10.0]), [380.5, 10.5]);
        // Every value on one side of the own one: only the F most extreme go.
        assert_eq!(
            s.reduced_mean([300.0, 100.0]),
            [(379.0 + 380.0 + 381.0) / 3.0, (10.0 + 11.0 + 50.0) / 3.0]
        );
    }

    /// Fewer than 2F + 1 states (R = 1 or 2 with F = 1): F_u = ⌊(R − 1)/2⌋ = 0, so the mean
    /// of them all, as without trimming; a third state makes F_u = 1 again.
    #[test]
    fn w_msr_trims_only_what_the_states_received_can_spare() {
        let g = SecondaryGains { trim: 1, ..gains() };
        let mut s = Secondary::new(380.0, &g);
        assert!(s.receive(400.0, 1.0));
        assert_eq!(s.reduced_mean([380.0, 2.0]), [400.0, 1.0]);
        assert!(s.receive(390.0, 3.0));
        assert_eq!(s.reduced_mean([380.0, 2.0]), [395.0, 2.0]);
        assert!(s.receive(370.0, 2.0));
        // 370 | 390, 400 → drop 400 and 370; currents 1 | 2, 3 → drop 3 and 1.
        assert_eq!(s.reduced_mean([380.0, 2.0]), [390.0, 2.0]);
    }

    #[test]
    fn implausible_voltage_estimates_are_refused() {
        let g = SecondaryGains {
            plausibility: 19.0,
            ..gains()
        };
        let mut s = Secondary::new(380.0, &g);
        // No own measurement yet: nothing to judge by.
        assert!(s.receive(500.0, 0.0));
        s.accumulate(380.0, 5.0);
        assert!(s.receive(398.0, 0.0));
        assert!(!s.receive(400.0, 0.0));
        assert_eq!(s.received, 2);
        // At the tick the period's mean stays the reference until the next samples.
        s.step(0);
        assert!(!s.receive(360.5, 0.0) && s.receive(361.5, 0.0));
    }

    #[test]
    fn paper_form_does_not_restore_a_single_vsc() {
        let mut s = Secondary::new(380.0, &paper(20.0));
        s.set_share(1.0, 1);
        s.start(370.0, 10.0, 0.0, 0.0);
        s.accumulate(370.0, 10.0);
        s.step(0);
        assert_eq!(s.corrections(), (0.0, 0.0));
    }
}
