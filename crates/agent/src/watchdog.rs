//! The CSC watchdog (not in the paper; docs/model.md, "The CSC watchdog"): how a current
//! source tells, from its own bus voltage alone, that no voltage source is left.

// With no VSC left the bus is held by
// nothing but C_DC and the loads and relaxes towards P·R/v with τ = R·C_DC (tens of ms), while
// a VSC answers a disturbance within ~1 ms and a droop-only grid sits at a steady offset.

/// b^wd: outside ±3 % of v_ref a CSC checks whether the bus runs away (above the +2.2 %
/// transient after a set switch, below the 5 % a bus should keep).
pub const WATCHDOG_BAND: f64 = 0.03;
/// [s]: the run-away is judged over the last [`WATCHDOG_STEPS`] steps of 0.4 ms ...
pub const WATCHDOG_STEP: f64 = 4e-4;
/// ... in every one of which the deviation from v_ref must grow ...
pub const WATCHDOG_STEPS: usize = 3;
/// ... by at least ρ^wd·v_ref·[`WATCHDOG_STEP`], ρ^wd = 2/s (0.3 V a step at 380 V, an
/// imbalance of 1.7 A on C_DC = 2.2 mF; 3.5 σ of the difference of two samples at 60 mV of
/// noise) ...
pub const WATCHDOG_DRIFT: f64 = 2.0;
/// ... towards a deviation beyond ±10 % of v_ref, extrapolated from the last two steps as an
/// exponential: an R·C_DC relaxation towards P·R/v is bound tens of % off, a controlled bus
/// (droop only included) settles within a few %. Beyond ±10 % for [`WATCHDOG_TIME`], a CSC
/// takes over whatever the trend (a slow drift that ended far off, a dead bus to start).
pub const WATCHDOG_FAR: f64 = 0.10;
/// T^wd [s], the watchdog's persistence: 1.2 ms.
pub const WATCHDOG_TIME: f64 = WATCHDOG_STEPS as f64 * WATCHDOG_STEP;

/// The voltage samples a CSC judges the bus by.
#[derive(Clone, Debug)]
pub(crate) struct Watchdog {
    /// The CSC voltage samples [V] of the last T^wd (3·n^wd + 1 of them, n^wd samples a
    /// step), a ring whose oldest entry is at `head`, and how many are valid (since the role
    /// began: the watchdog judges only the samples of the present role).
    history: Vec<f64>,
    head: usize,
    filled: usize,
    /// Consecutive samples beyond [`WATCHDOG_FAR`].
    far: usize,
}

impl Watchdog {
    /// A watchdog for samples of `primary_period` [s].
    pub(crate) fn new(primary_period: f64) -> Watchdog {
        // n^wd, the samples in a step (at least one).
        let step = ((WATCHDOG_STEP / primary_period).round() as usize).max(1);
        Watchdog {
            history: vec![0.0; WATCHDOG_STEPS * step + 1],
            head: 0,
            filled: 0,
            far: 0,
        }
    }

    /// One sample `v` [V] of a bus held at `v_ref` [V]: whether the bus runs away. Outside
    /// [`WATCHDOG_BAND`] with a deviation that grew in every step of [`WATCHDOG_TIME`] by
    /// [`WATCHDOG_DRIFT`] towards beyond [`WATCHDOG_FAR`], or beyond [`WATCHDOG_FAR`] for
    /// [`WATCHDOG_TIME`].
    #[inline]
    pub(crate) fn runs_away(&mut self, v: f64, v_ref: f64) -> bool {
        let len = self.history.len();
        self.history[self.head] = v;
        self.head = (self.head + 1) % len;
        self.filled = (self.filled + 1).min(len);
        let deviation = v - v_ref;
        self.far = if deviation.abs() > WATCHDOG_FAR * v_ref {
            self.far + 1
        } else {
            0
        };
        let far = self.far >= len;
        if !far && (deviation.abs() <= WATCHDOG_BAND * v_ref || self.filled < len) {
            return false;
        }
        if !far {
            // Deviations away from v_ref at the step boundaries, oldest first; the newest
            // entry (this sample) is the last boundary. The first step must grow too, so the
            // run-away began before the last two, which show its relaxation alone.
            let away = |x: f64| (x - v_ref) * deviation.signum();
            let step = (len - 1) / WATCHDOG_STEPS;
            let least = WATCHDOG_DRIFT * v_ref * WATCHDOG_STEP;
            let mut before = away(self.history[self.head]);
            let (mut a, mut b) = (0.0, 0.0);
            for j in 1..=WATCHDOG_STEPS {
                let d = away(self.history[(self.head + j * step) % len]);
                (a, b) = (b, d - before);
                if b < least {
                    return false;
                }
                before = d;
            }
            // x(t) = x_∞ + A·e^{-t/τ} grows by b·q/(1 − q) more, q = b/a: the bus is bound
            // beyond WATCHDOG_FAR when b² ≥ (a − b)·(FAR·v_ref − |deviation|).
            if b * b < (a - b) * (WATCHDOG_FAR * v_ref - deviation.abs()) {
                return false;
            }
        }
        true
    }
}
