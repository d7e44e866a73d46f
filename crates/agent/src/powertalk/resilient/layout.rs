//! Dimensioning of the resilient channel: a main round of one claim slot per commissioned
//! DER, carrier sensing dimensioned for the voltage sources in force, the recovery rounds, the
//! announcements, the repair and the cut-off report. Every phase costs at most linearly in
//! the number `U` of commissioned DERs (docs/powertalk.md, "Dimensioning").
//!
//! Symbols:
//! - `V_max = min(U, max_sources)`: the most voltage sources the channel is dimensioned for.
//!   One transmitter moves a bus held by `V` equal voltage sources by about `a^pt/V`, so
//!   `a_min = a^pt/(1.25·V_max)` is the weakest single transmitter expected, with 25 % of
//!   margin for loads and lines; the carrier-sense threshold is `θ = a_min/2`;
//! - differential carrier sensing (request slots, recovery rounds, polls) compares the mean of
//!   `n` samples after the guard with the mean of the `n` samples before the slot, so its
//!   noise is `σ_d = σ·√(2/n)`; `n` is the smallest count with `θ/σ_d ≥ z` = [`SENSE_Z`] (an
//!   error rate of `Q(z)` ≈ 1e-9 per slot), and the slot is `σ_s' = max(σ_s, τ + n·T^pc)`;
//! - `T^cl = b_slot·T^pt + T^s + τ`: one slot of the main round, a claim without its id
//!   ([`SLOT_CLAIM_BITS`]), the settling `T^s` = [`SETTLE_SYMBOLS`] symbol periods and the
//!   guard; the main round is `T^c = U·T^cl + T^w − T^s`, without contention, collision or
//!   sensing. The
//!   bus answers a reference step in two parts: the fast droop response within τ, and a slow
//!   one with the time constant of the primary PI (`K_p/K_i` = 18 ms in Table II) that a run
//!   of equal symbols charges; `T^s` lets it decay before the next frame;
//! - `T^w = max(T^s, 40 ms)` ([`QUIET_MIN`]): the quiet time before a carrier-sense window's
//!   reference. Frames that are only decoded follow each other after `T^s` (each is decided
//!   against its own preamble), but a slot sensed against the samples before it needs the
//!   PI's slow answer gone: with 2 ms symbols `T^s` = 8 ms left the two windows of the
//!   request slot after the main round 15 mV apart, above θ, and some DERs ran a recovery
//!   round the others did not. The main round and the announcements end with
//!   `T^w − T^s` more;
//! - `T^dt' = b_claim·T^pt + T^w + τ + n·T^pc`: a claim with its id in a recovery round or a
//!   repair, and the next slot's reference window; each of the `R` recovery rounds lasts
//!   `T^r = K·T^dt' + B_r·σ_s'`;
//! - a request slot after each round lasts `T^q = τ + n·T^pc + T^w + τ` (raise, sense, settle);
//! - the announcements of `M = U` slots last `T^a(M) = M·(b_a(M)·T^pt + T^s + τ) + T^w − T^s`;
//! - `T^PTCh ≤ T^c + R·(T^q + T^r) + T^a(M) + T^rep(M) + T^rp(M)` with every recovery
//!   round, one repair round and the cut-off report.

use crate::powertalk::dimensioning::DimensionError;
use crate::powertalk::mac::ContentionParams;
use crate::powertalk::phy::{PhyParams, q_function, samples_in_window};
use crate::powertalk::resilient::frames::{CLAIM_BITS, SLOT_CLAIM_BITS, announce_bits};
use crate::time::Span;

/// Margin on `a^pt/V_max` for the weakest transmitter: loads and line resistances absorb
/// part of a transmitter's current step besides the droop resistances.
pub const WEAKEST_MARGIN: f64 = 1.25;
/// z of the carrier-sense error target, `Q(6)` ≈ 1e-9 per slot.
pub const SENSE_Z: f64 = 6.0;
/// T^s, settling after every transmission, in symbol periods (module doc).
pub const SETTLE_SYMBOLS: f64 = 4.0;
/// The shortest quiet time before a carrier-sense reference window [s]: 2.2 time constants
/// `K_p/K_i` of Table II's primary PI (18 ms), after which the slow part of the bus's answer
/// to a frame moves the two windows of a slot apart by about 1 mV (module doc).
pub const QUIET_MIN: f64 = 0.04;
/// The default most voltage sources the channel is dimensioned for (`[powertalk]
/// max_sources`): 16, more than any set selected on the paper's grids.
pub const MAX_SOURCES: usize = 16;

/// Inputs of the resilient dimensioning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResilientParams {
    /// U, the commissioned DERs (every DER that may take part, online or not).
    pub ders: usize,
    /// The most voltage sources in force the sensing is dimensioned for (`V_max = min(U,
    /// max_sources)`).
    pub max_sources: usize,
    /// σ_s, the smallest CSMA slot of the recovery rounds [s]; lengthened for the sensing
    /// window if needed.
    pub slot: f64,
    /// T^pt, a^pt, τ.
    pub phy: PhyParams,
    /// T^pc, the sampling period of the bus voltage [s].
    pub sample_period: f64,
    /// σ, rms noise of one bus-voltage sample [V].
    pub noise: f64,
    /// R, recovery rounds after the main round.
    pub rounds: usize,
    /// B_r, back-off window of a recovery round.
    pub recovery_window: u64,
    /// K, frames that fit in one recovery round.
    pub recovery_frames: usize,
}

impl ResilientParams {
    /// Table II with nine DERs and the default recovery (3 rounds of B_r = 20, K = 2).
    pub const CASE_STUDY: ResilientParams = ResilientParams {
        ders: 9,
        max_sources: MAX_SOURCES,
        slot: 0.003,
        phy: PhyParams::PAPER,
        sample_period: 1e-4,
        noise: 0.01,
        rounds: 3,
        recovery_window: 20,
        recovery_frames: 2,
    };
}

/// The dimensioned resilient channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResilientLayout {
    /// U.
    pub ders: usize,
    /// V_max = min(U, max_sources).
    pub sources: usize,
    /// a_min = a^pt/(1.25·V_max) [V].
    pub weakest: f64,
    /// θ = a_min/2 [V].
    pub threshold: f64,
    /// n, samples of each carrier-sense window (and of the reference before the slot).
    pub sense_samples: usize,
    /// N, samples averaged in each symbol (after the guard).
    pub symbol_samples: usize,
    /// σ_s', the slot of the recovery rounds [s].
    pub slot: f64,
    /// T^cl, one slot of the main round: a claim without its id, T^s and τ [s].
    pub claim_slot: f64,
    /// T^c = U·T^cl + T^w − T^s, the main round and its quiet end [s].
    pub t_main: f64,
    /// T^dt', one claim with its id, T^w and τ to settle, and the next reference window [s].
    pub t_dt: f64,
    /// R.
    pub rounds: usize,
    /// B_r.
    pub recovery_window: u64,
    /// K.
    pub recovery_frames: usize,
    /// T^r, one recovery round [s].
    pub t_round: f64,
    /// T^q, one request slot [s].
    pub t_request: f64,
    /// T^pc [s].
    pub sample_period: f64,
    /// σ, rms noise of one sample [V].
    pub noise: f64,
    /// T^s, settling after every transmission [s].
    pub settle: f64,
    /// T^w = max(T^s, [`QUIET_MIN`]), the quiet time before a carrier-sense reference [s].
    pub quiet: f64,
    /// T^pt [s].
    pub symbol: f64,
    /// τ [s].
    pub guard: f64,
    /// Carrier-sense error probability per slot (false alarm = miss of `a_min`).
    pub p_sense: f64,
    /// b, symbols of the authentication tag on every claim (0: none;
    /// [`ResilientLayout::with_tag`]).
    pub tag_bits: usize,
}

/// The channel's miss probability ([`ResilientLayout::miss`]), for independent Gaussian
/// noise of σ per sample and every transmitter at `a_min`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Miss {
    /// p_f, a claim of the main round lost at one receiver: a symbol out of the collision
    /// band or of the wrong sign, or a preamble below θ ([`frame_loss`]).
    pub p_frame: f64,
    /// P(some DER misses some claim of the main round) = `1 − (1 − p_f)^(U²)`: what the
    /// recovery rounds (a DER that missed its own claim) and the repair (one that missed
    /// another's) bring back.
    pub p_main: f64,
    /// Slots a DER senses at worst: per recovery round its `B_r` and its request slot, and
    /// the two polls of `U + 1` slots (repair, report).
    pub sensed_slots: f64,
    /// The carrier-sense part, `U · sensed_slots · p_sense`.
    pub p_sense_total: f64,
    /// P(some online DER missing from some DER's roster within the worst case's one repair
    /// round): the misses of the main round concern two claims or more (one repair round
    /// brings one claim back to every DER that needs it), `1 − q^(U²) − U·(1 − q^U)·q^(U(U−1))`
    /// with `q = 1 − p_f`, plus the carrier-sense part (at most 1).
    pub p_miss: f64,
}

/// The durations a running resilient channel keeps, from its [`ResilientLayout`]
/// ([`ResilientLayout::timing`]): each dimensioned duration to the nearest nanosecond, and
/// the ones built from them exact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResilientTiming {
    /// σ_s', the slot of the recovery rounds.
    pub slot: Span,
    /// T^cl, one slot of the main round.
    pub claim_slot: Span,
    /// T^dt', one claim with its id, T^s and τ to settle, and the next reference window.
    pub t_dt: Span,
    /// T^q, one request slot.
    pub t_request: Span,
    /// `n·T^pc`, one carrier-sense window (and the reference before a slot).
    pub window: Span,
    /// T^s, settling after every transmission.
    pub settle: Span,
    /// T^w − T^s, the quiet end of the main round and of the announcements.
    pub quiet_tail: Span,
}

impl ResilientTiming {
    /// T^rep(M), one repair round after `m` announcements ([`ResilientLayout::t_repair`]).
    pub fn t_repair(&self, m: usize) -> Span {
        self.t_request.times(m + 1) + self.t_dt
    }

    /// T^rp(M), the cut-off report ([`ResilientLayout::t_report`]).
    pub fn t_report(&self, m: usize) -> Span {
        self.t_request.times(m + 1)
    }
}

impl ResilientLayout {
    /// The durations the channel runs on, converted once where it is built.
    pub fn timing(&self) -> ResilientTiming {
        ResilientTiming {
            slot: Span::from_secs(self.slot),
            claim_slot: Span::from_secs(self.claim_slot),
            t_dt: Span::from_secs(self.t_dt),
            t_request: Span::from_secs(self.t_request),
            window: Span::period(self.sample_period).times(self.sense_samples),
            settle: Span::from_secs(self.settle),
            quiet_tail: Span::from_secs(self.quiet - self.settle),
        }
    }

    /// The timing of a recovery round.
    pub fn recovery(&self) -> ContentionParams {
        ContentionParams {
            slot: self.slot,
            transmission: self.t_dt,
            duration: self.t_round,
        }
    }

    /// The main round and every recovery round with its request slot: the longest the
    /// rounds can take [s].
    pub fn t_rounds(&self) -> f64 {
        self.t_main + self.rounds as f64 * (self.t_request + self.t_round)
    }

    /// One announcement slot among `m` (one per commissioned DER), settling and guard
    /// included [s].
    pub fn announce_slot(&self, m: usize) -> f64 {
        announce_bits(m) as f64 * self.symbol + self.settle + self.guard
    }

    /// T^w − T^s, the quiet end of the main round and of the announcements [s].
    pub fn quiet_tail(&self) -> f64 {
        self.quiet - self.settle
    }

    /// The same channel with a tag of `bits` symbols on every claim (docs/security.md, "A tag
    /// on power-talk claims"; [`crate::powertalk::resilient::frames::ClaimTag`]): T^cl and
    /// T^dt' grow by `bits·T^pt`, and with them T^c (U claims), T^r (K claims) and T^rep (one
    /// claim). The announcements, slots, windows and polls are unchanged.
    pub fn with_tag(&self, bits: usize) -> ResilientLayout {
        let extra = (bits as f64 - self.tag_bits as f64) * self.symbol;
        let claim_slot = self.claim_slot + extra;
        let t_dt = self.t_dt + extra;
        ResilientLayout {
            claim_slot,
            t_main: self.ders as f64 * claim_slot + self.quiet_tail(),
            t_dt,
            t_round: self.recovery_frames as f64 * t_dt + self.recovery_window as f64 * self.slot,
            tag_bits: bits,
            ..*self
        }
    }

    /// T^a(M), the announcements in `m` slots [s].
    pub fn t_announce(&self, m: usize) -> f64 {
        m as f64 * self.announce_slot(m) + self.quiet_tail()
    }

    /// The miss probability of this channel.
    pub fn miss(&self) -> Miss {
        let u = self.ders as f64;
        let sensed_slots =
            self.rounds as f64 * (self.recovery_window as f64 + 1.0) + 2.0 * (u + 1.0);
        let payload = SLOT_CLAIM_BITS - 2 + self.tag_bits;
        let sigma_n = self.noise / (self.symbol_samples as f64).sqrt();
        let p_frame = frame_loss(
            FrameNoise {
                amplitude: self.weakest,
                sigma: sigma_n,
                threshold: self.threshold,
                band: crate::dvsss::COLLISION_BAND,
                ceiling: crate::powertalk::rx::MIDPOINT_CEILING,
            },
            payload / 2,
            payload - payload / 2,
        );
        // In logs: (1 − p_f)^(U²) underflows to nothing only when p_main is 1 anyway.
        let ln_q = (-p_frame).ln_1p();
        let all = (u * u * ln_q).exp();
        let p_main = -(u * u * ln_q).exp_m1();
        let one_claim = u * -(u * ln_q).exp_m1() * (u * (u - 1.0) * ln_q).exp();
        let p_two = (1.0 - all - one_claim).max(0.0);
        let p_sense_total = u * sensed_slots * self.p_sense;
        Miss {
            p_frame,
            p_main,
            sensed_slots,
            p_sense_total,
            p_miss: (p_two + p_sense_total).min(1.0),
        }
    }

    /// T^rep(M), one repair round after `m` announcements: its request slot, one slot per
    /// commissioned DER and one claim sent again [s]. Rounds repeat while a whole one fits
    /// before the channel's deadline.
    pub fn t_repair(&self, m: usize) -> f64 {
        (m + 1) as f64 * self.t_request + self.t_dt
    }

    /// T^rp(M), the report of the DERs cut off from the wireless network at the channel's
    /// end: its request slot and one slot per commissioned DER [s].
    pub fn t_report(&self, m: usize) -> f64 {
        (m + 1) as f64 * self.t_request
    }

    /// T^PTCh(M) at most: every recovery round, `m` announcements, one repair round and the
    /// report [s] (further repair rounds run only in what is left before the deadline).
    pub fn t_channel(&self, m: usize) -> f64 {
        self.t_rounds() + self.t_announce(m) + self.t_repair(m) + self.t_report(m)
    }

    /// T^PTCh(M) without a lost claim and with every DER on the wireless network: the main
    /// round, one idle request slot, `m` announcements, the idle repair request slot and the
    /// idle report request slot [s].
    pub fn t_channel_quiet(&self, m: usize) -> f64 {
        self.t_main + 3.0 * self.t_request + self.t_announce(m)
    }
}

/// Dimensions the resilient channel.
pub fn dimension_resilient(p: &ResilientParams) -> Result<ResilientLayout, DimensionError> {
    for (name, value) in [
        ("slot (σ_s)", p.slot),
        ("symbol (T^pt)", p.phy.symbol),
        ("sample period (T^pc)", p.sample_period),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(DimensionError::Duration { name, value });
        }
    }
    crate::powertalk::dimensioning::check_guard(p.phy.guard, p.phy.symbol)?;
    if p.ders == 0 {
        return Err(DimensionError::NoDers);
    }
    if p.ders > crate::powertalk::dimensioning::MAX_DERS {
        return Err(DimensionError::TooManyDers(p.ders));
    }
    let sources = p.ders.min(p.max_sources.max(1));
    let weakest = p.phy.amplitude / (WEAKEST_MARGIN * sources as f64);
    let threshold = 0.5 * weakest;
    let noise = p.noise.max(0.0);
    // θ/(σ·√(2/n)) ≥ z  ⟺  n ≥ 2·(z·σ/θ)².
    let needed = (2.0 * (SENSE_Z * noise / threshold).powi(2)).ceil();
    let sense_samples = (needed as usize).max(2);
    let tpc = p.sample_period;
    let window_time = sense_samples as f64 * tpc;
    let slot = p.slot.max(p.phy.guard + window_time);
    let settle = SETTLE_SYMBOLS * p.phy.symbol;
    let quiet = settle.max(QUIET_MIN);
    let claim_slot = SLOT_CLAIM_BITS as f64 * p.phy.symbol + settle + p.phy.guard;
    let t_main = p.ders as f64 * claim_slot + (quiet - settle);
    let t_dt = CLAIM_BITS as f64 * p.phy.symbol + quiet + p.phy.guard + window_time;
    let t_round = p.recovery_frames as f64 * t_dt + p.recovery_window as f64 * slot;
    let t_request = 2.0 * p.phy.guard + window_time + quiet;
    let p_sense = if noise == 0.0 {
        0.0
    } else {
        q_function(threshold / (noise * (2.0 / sense_samples as f64).sqrt()))
    };
    let timing = p.phy.timing();
    let symbol_samples = samples_in_window(timing.guard, timing.symbol, Span::period(tpc));
    crate::powertalk::dimensioning::check_finite(&[
        ("slot", slot),
        ("T^cl", claim_slot),
        ("T^dt", t_dt),
        ("recovery round", t_round),
        ("request", t_request),
    ])?;
    let layout = ResilientLayout {
        ders: p.ders,
        sources,
        weakest,
        threshold,
        sense_samples,
        symbol_samples,
        slot,
        claim_slot,
        t_main,
        t_dt,
        rounds: p.rounds,
        recovery_window: p.recovery_window,
        recovery_frames: p.recovery_frames,
        t_round,
        t_request,
        sample_period: tpc,
        noise,
        settle,
        quiet,
        symbol: p.phy.symbol,
        guard: p.phy.guard,
        p_sense,
        tag_bits: 0,
    };
    // Every phase ends within the whole channel.
    crate::powertalk::dimensioning::check_finite(&[("whole channel", layout.t_channel(p.ders))])?;
    Ok(layout)
}

/// The noise a frame is received with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameNoise {
    /// a, the frame's amplitude at the receiver [V].
    pub amplitude: f64,
    /// σ_N = σ/√N, the noise of one symbol's mean [V].
    pub sigma: f64,
    /// θ [V]: a preamble below it is noise.
    pub threshold: f64,
    /// The collision rule's relative band: a symbol is kept from `(1 − band)·â` on.
    pub band: f64,
    /// The largest symbol kept, in units of `â` ([`crate::powertalk::rx::MIDPOINT_CEILING`]).
    pub ceiling: f64,
}

/// The probability that a frame with `ones` payload symbols 1 and `zeros` payload symbols 0
/// after its preamble `1 0` is lost at a receiver deciding against the preamble's midpoint
/// ([`crate::powertalk::rx::FrameRx`] with `midpoint`), on an ideal bus with independent
/// Gaussian noise of `sigma` on every symbol's mean.
///
/// With the preamble's noises `e_0`, `e_1`, the learned amplitude is `â = a + D` and the
/// midpoint `o = S`, `D = (e_0 − e_1)/2` and `S = (e_0 + e_1)/2` independent, each of
/// variance `σ_N²/2`. A payload symbol is kept when its soft value `±a + e − o` lies within
/// `[â(1 − b), â·c]` in magnitude on its own side (`c` the ceiling): for a 1,
/// `e ∈ [S − a·b + D(1 − b), S + a(c − 1) + D·c]`, for a 0 the mirror image with `−S`. Given `D` and `S` the symbols are
/// independent, so the frame survives with `E[1{a + D ≥ θ}·p₁(D, S)^ones·p₀(D, S)^zeros]`,
/// integrated on a grid of ±8 standard deviations in `D` and `S`.
pub fn frame_loss(n: FrameNoise, ones: usize, zeros: usize) -> f64 {
    if n.sigma == 0.0 {
        return if n.amplitude >= n.threshold { 0.0 } else { 1.0 };
    }
    let sd = n.sigma / std::f64::consts::SQRT_2;
    let phi = |x: f64| 0.5 * libm::erfc(-x / std::f64::consts::SQRT_2);
    let density = |z: f64| (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
    // P(e ∉ [lo, hi]) for e ~ N(0, σ_N²), from both tails: exact where it is tiny.
    let outside = |lo: f64, hi: f64| (phi(lo / n.sigma) + phi(-hi / n.sigma)).min(1.0);
    let (a, b, c) = (n.amplitude, n.band, n.ceiling);
    const STEPS: usize = 160;
    const REACH: f64 = 8.0;
    // A preamble below θ is lost whatever the rest: a + D < θ, exactly.
    let weak = phi((n.threshold - a) / sd);
    // The rest over D from θ − a (or −8 sd) to 8 sd and S over ±8 sd, trapezoids; a frame
    // is lost with 1 − Π p_i, from the symbols' tails so that tiny losses keep their digits.
    let from = ((n.threshold - a) / sd).max(-REACH);
    if from >= REACH {
        return weak.min(1.0);
    }
    let hd = (REACH - from) / STEPS as f64;
    let hs = 2.0 * REACH / STEPS as f64;
    let trapezoid = |k: usize| if k == 0 || k == STEPS { 0.5 } else { 1.0 };
    let mut lost = 0.0;
    for i in 0..=STEPS {
        let zd = from + hd * i as f64;
        let d = zd * sd;
        let wd = trapezoid(i) * hd * density(zd);
        for j in 0..=STEPS {
            let zs = -REACH + hs * j as f64;
            let s = zs * sd;
            let ws = trapezoid(j) * hs * density(zs);
            let one = outside(s - a * b + d * (1.0 - b), s + a * (c - 1.0) + d * c);
            let zero = outside(-s - a * b + d * (1.0 - b), -s + a * (c - 1.0) + d * c);
            let kept_ln = ones as f64 * (-one).ln_1p() + zeros as f64 * (-zero).ln_1p();
            lost += wd * ws * -kept_ln.exp_m1();
        }
    }
    (weak + lost).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A b-symbol tag costs b·T^pt on each of the U claims of the main round, the R·K of the
    /// recovery rounds and the repair's claim: 16·b·10 ms at the case study, 2.56 s for
    /// b = 16 (the worst case, 8.1218 s untagged, becomes 10.6818 s).
    #[test]
    fn a_tag_lengthens_every_claim() {
        let l = dimension_resilient(&ResilientParams::CASE_STUDY).unwrap();
        assert_eq!(l.with_tag(0), l);
        let t = l.with_tag(16);
        assert_eq!(t.tag_bits, 16);
        assert!((t.t_dt - l.t_dt - 0.16).abs() < 1e-12);
        assert!((t.claim_slot - l.claim_slot - 0.16).abs() < 1e-12);
        assert_eq!(t.announce_slot(9), l.announce_slot(9));
        let claims = 9 + 3 * 2 + 1;
        assert!((t.t_channel(9) - l.t_channel(9) - claims as f64 * 0.16).abs() < 1e-9);
        assert!(
            (t.t_channel(9) - 10.6818).abs() < 1e-4,
            "{}",
            t.t_channel(9)
        );
        // Slots, windows and polls are those of the untagged channel.
        assert_eq!((t.slot, t.t_request), (l.slot, l.t_request));
        let back = t.with_tag(0);
        assert!((back.t_channel(9) - l.t_channel(9)).abs() < 1e-12);
        assert_eq!(back.tag_bits, 0);
    }

    #[test]
    fn case_study_numbers() {
        let l = dimension_resilient(&ResilientParams::CASE_STUDY).unwrap();
        // V_max = min(9, 16) = 9: a_min = 0.5/11.25 = 0.0444 V, θ = 0.0222 V;
        // n ≥ 2·(6·0.01/0.0222)² = 14.6.
        assert_eq!(l.sources, 9);
        assert!((l.weakest - 0.5 / 11.25).abs() < 1e-12);
        assert_eq!((l.sense_samples, l.symbol_samples), (15, 72));
        assert!((l.slot - 0.0043).abs() < 1e-12);
        // A slot of the main round: 22 symbols, T^s and τ; a claim with its id in the
        // recovery rounds and the repair: 30 symbols, T^s, τ and the reference window.
        assert!((l.claim_slot - (0.22 + 0.04 + 0.0028)).abs() < 1e-12);
        assert!((l.t_dt - (0.30 + 0.04 + 0.0028 + 0.0015)).abs() < 1e-12);
        assert!(l.p_sense < 1.5e-9 && l.p_sense > 0.5e-9, "{}", l.p_sense);
        let m = l.miss();
        assert!(m.p_miss < 1e-6, "{m:?}");
        // Main round 9·0.2628 s; each recovery round 2·0.3443 + 20·0.0043.
        assert!((l.t_main - 2.3652).abs() < 1e-9);
        assert!((l.t_round - 0.7746).abs() < 1e-9);
        // Request slots of 2τ + n·T^pc + T^s = 47.1 ms; nine announcements of 18 symbols, T^s
        // and τ.
        assert!((l.t_request - 0.0471).abs() < 1e-12);
        assert!((l.t_announce(9) - 9.0 * 0.2228).abs() < 1e-9);
        // Without a lost claim 2.3652 + 0.0471 + 2.0052 + 0.0471 + 0.0471 s (the idle repair
        // and report requests); with every recovery round, a repair (10 slots of 47.1 ms and
        // one claim) and a report (10 slots) 4.8303 + 2.0052 + 0.8153 + 0.4710 s.
        assert!((l.t_channel_quiet(9) - 4.5117).abs() < 1e-9);
        assert!((l.t_repair(9) - 0.8153).abs() < 1e-9);
        assert!((l.t_report(9) - 0.4710).abs() < 1e-9);
        assert!((l.t_channel(9) - 8.1218).abs() < 1e-9, "{}", l.t_channel(9));
        // The same in nanoseconds, as the channel runs.
        let t = l.timing();
        let ns = Span::from_nanos;
        assert_eq!(
            (
                t.slot,
                t.claim_slot,
                t.t_dt,
                t.t_request,
                t.window,
                t.settle
            ),
            (
                ns(4_300_000),
                ns(262_800_000),
                ns(344_300_000),
                ns(47_100_000),
                ns(1_500_000),
                ns(40_000_000)
            )
        );
        let r = l.recovery().timing();
        assert_eq!(
            (r.duration, r.slot, r.transmission),
            (ns(774_600_000), t.slot, t.t_dt)
        );
        assert_eq!(t.t_repair(9), ns(815_300_000));
        assert_eq!(t.t_report(9), ns(471_000_000));
    }

    /// `frame_loss` against a direct simulation of the decision rule: Gaussian symbol means,
    /// the preamble's amplitude and midpoint, the band, 200 000 frames at a noise that loses
    /// about 3 % of them.
    #[test]
    fn frame_loss_matches_a_simulation_of_the_decisions() {
        use crate::testing::{Normal, assert_binomial, rng};
        let n = FrameNoise {
            amplitude: 0.04,
            sigma: 0.01,
            threshold: 0.02,
            band: 0.9,
            ceiling: 3.0,
        };
        let (ones, zeros) = (9, 11);
        let p = frame_loss(n, ones, zeros);
        let mut r = rng(5);
        let mut normal = Normal::new();
        let mut e = || n.sigma * normal.sample(&mut r);
        let frames = 200_000;
        let mut lost = 0u64;
        for _ in 0..frames {
            let (s0, s1) = (n.amplitude + e(), -n.amplitude + e());
            let (learned, offset) = (0.5 * (s0 - s1), 0.5 * (s0 + s1));
            let mut ok = learned >= n.threshold;
            for k in 0..ones + zeros {
                let sign = if k < ones { 1.0 } else { -1.0 };
                let soft = sign * n.amplitude + e() - offset;
                let m = soft.abs();
                ok &=
                    soft * sign > 0.0 && m >= (1.0 - n.band) * learned && m <= n.ceiling * learned;
            }
            lost += u64::from(!ok);
        }
        assert!(p > 0.01 && p < 0.1, "{p}");
        assert_binomial("frames lost", lost, frames, p);
        // Noiseless: nothing lost above θ, everything below.
        let quiet = FrameNoise { sigma: 0.0, ..n };
        assert_eq!(frame_loss(quiet, 10, 10), 0.0);
        assert_eq!(
            frame_loss(
                FrameNoise {
                    amplitude: 0.01,
                    ..quiet
                },
                10,
                10
            ),
            1.0
        );
    }

    /// θ follows V_max = min(U, max_sources), not U; noise lengthens the sensing window.
    #[test]
    fn the_threshold_follows_the_sources_dimensioned_and_noise_lengthens_sensing() {
        let at = |ders, max_sources, noise| {
            dimension_resilient(&ResilientParams {
                ders,
                max_sources,
                noise,
                ..ResilientParams::CASE_STUDY
            })
            .unwrap()
        };
        let quiet = at(9, 16, 0.0);
        assert_eq!(quiet.sense_samples, 2);
        assert!(
            (quiet.slot - 0.003).abs() < 1e-15,
            "σ_s kept when long enough"
        );
        let noisy = at(9, 16, 0.03);
        assert!(noisy.sense_samples > 9 * 14);
        assert!((noisy.threshold - quiet.threshold).abs() < 1e-15);
        // Beyond max_sources the window stays that of max_sources.
        let (big, capped) = (at(255, 16, 0.01), at(16, 16, 0.01));
        assert_eq!((big.sources, big.sense_samples), (16, capped.sense_samples));
        assert!((big.threshold - capped.threshold).abs() < 1e-15);
        assert_eq!(at(255, 300, 0.01).sources, 255);
        for ders in [0, 257] {
            assert!(
                dimension_resilient(&ResilientParams {
                    ders,
                    ..ResilientParams::CASE_STUDY
                })
                .is_err()
            );
        }
    }
    /// Sensing waits T^w = max(T^s, 40 ms) after frames: with Table II's 10 ms symbols T^s is
    /// 40 ms already and nothing moves; with 2 ms symbols T^s is 8 ms and the request slots,
    /// the claims followed by sensing, the main round and the announcements end 32 ms later.
    #[test]
    fn sensing_waits_for_the_primary_loop_after_frames() {
        let paper = dimension_resilient(&ResilientParams::CASE_STUDY).unwrap();
        assert_eq!((paper.settle, paper.quiet), (0.04, 0.04));
        assert_eq!(paper.quiet_tail(), 0.0);
        let short = dimension_resilient(&ResilientParams {
            ders: 32,
            phy: PhyParams {
                symbol: 0.002,
                guard: 0.0008,
                ..PhyParams::PAPER
            },
            ..ResilientParams::CASE_STUDY
        })
        .unwrap();
        assert!((short.settle - 0.008).abs() < 1e-15);
        assert_eq!(short.quiet, QUIET_MIN);
        let window = short.sense_samples as f64 * 1e-4;
        assert!((short.t_request - (2.0 * 0.0008 + window + 0.04)).abs() < 1e-12);
        assert!((short.t_dt - (30.0 * 0.002 + 0.04 + 0.0008 + window)).abs() < 1e-12);
        assert!((short.t_main - (32.0 * short.claim_slot + 0.032)).abs() < 1e-12);
        assert!((short.t_announce(32) - (32.0 * short.announce_slot(32) + 0.032)).abs() < 1e-12);
        // The slots of the main round and of the announcements keep T^s: they are decoded,
        // each against its own preamble, not sensed.
        assert!((short.claim_slot - (22.0 * 0.002 + 0.008 + 0.0008)).abs() < 1e-12);
        let t = short.timing();
        assert_eq!(t.quiet_tail, Span::from_nanos(32_000_000));
        assert_eq!(paper.timing().quiet_tail, Span::ZERO);
    }
}
