//! Dimensioning of the resilient channel: carrier sensing that works for any number of
//! voltage sources, the main contention round, the recovery rounds and the announcements.
//!
//! Symbols (docs/powertalk.md, "Resilient protocol"):
//! - `a_min = a^pt/(1.25·U)`: the weakest single transmitter expected, every one of the `U`
//!   commissioned DERs a voltage source with 25 % of margin for loads and lines; the
//!   carrier-sense threshold is `θ = a_min/2`, whatever the voltage-source set;
//! - differential carrier sensing compares the mean of `n` samples after the guard with the
//!   mean of the `n` samples before the slot, so its noise is `σ_d = σ·√(2/n)`; `n` is the
//!   smallest count with `θ/σ_d ≥ z` = [`SENSE_Z`] (an error rate of `Q(z)` ≈ 1e-9 per slot),
//!   and the slot is `σ_s' = max(σ_s, τ + n·T^pc)`;
//! - `T^dt' = b_claim·T^pt + T^s + τ + n·T^pc`: a frame, the settling `T^s` = [`SETTLE_SYMBOLS`]
//!   symbol periods and the guard, and the next slot's reference window. The bus answers a
//!   reference step in two parts: the fast droop response within τ, and a slow one with the
//!   time constant of the primary PI (`K_p/K_i` = 18 ms in Table II) that a run of equal
//!   symbols charges: after a frame with few voltage sources (0.4 V symbols in the case study)
//!   the bus undershoots by 0.15 V and recovers as `e^(−t/18 ms)`, so 4 ms after the frame the
//!   two sensing windows still differ by θ (a false busy slot, and a DER whose slot grid
//!   slips). After `T^s` = 40 ms the slope is ~1 mV per window;
//! - `T^c = U·T^dt' + B·σ_s'` with the paper's `B` for `U` and `p*_c`; each of the `R`
//!   recovery rounds lasts `T^r = K·T^dt' + B_r·σ_s'`;
//! - a request slot after each round lasts `T^q = τ + n·T^pc + T^s + τ` (raise, sense, settle);
//! - the announcement of `M` busy intervals lasts `T^a(M) = M·((9 + M)·T^pt + T^s + τ)`;
//! - `T^PTCh(M) = T^c + T^q + T^a(M)` without a collision, at most
//!   `T^c + R·(T^q + T^r) + T^a(M)` with every recovery round.

use crate::powertalk::dimensioning::{DimensionError, backoff_window, collision_free_probability};
use crate::powertalk::mac::ContentionParams;
use crate::powertalk::phy::{PhyParams, q_function};
use crate::powertalk::resilient::frames::{CLAIM_BITS, announce_bits};
use crate::time::Span;

/// Margin on `a^pt/U` for the weakest transmitter: loads and line resistances absorb part of
/// a transmitter's current step besides the `U` droop resistances.
pub const WEAKEST_MARGIN: f64 = 1.25;
/// z of the carrier-sense error target, `Q(6)` ≈ 1e-9 per slot.
pub const SENSE_Z: f64 = 6.0;
/// T^s, settling after every transmission, in symbol periods (module doc).
pub const SETTLE_SYMBOLS: f64 = 4.0;

/// Inputs of the resilient dimensioning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResilientParams {
    /// U, the commissioned DERs (every DER that may take part, online or not).
    pub ders: usize,
    /// p*_c, target probability of no collision in the main round.
    pub target_pc: f64,
    /// σ_s, the smallest CSMA slot [s]; lengthened for the sensing window if needed.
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
        target_pc: 0.8,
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
    /// a_min = a^pt/(1.25·U) [V].
    pub weakest: f64,
    /// θ = a_min/2 [V].
    pub threshold: f64,
    /// n, samples of each carrier-sense window (and of the reference before the slot).
    pub sense_samples: usize,
    /// σ_s', the slot [s].
    pub slot: f64,
    /// T^dt', one claim, T^s and τ to settle, and the next reference window [s].
    pub t_dt: f64,
    /// B, back-off window of the main round.
    pub backoff_window: u64,
    /// p_c, probability of no collision in the main round.
    pub p_c: f64,
    /// T^c, the main round [s].
    pub t_contention: f64,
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
    /// T^s, settling after every transmission [s].
    pub settle: f64,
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

/// The frame-dependent durations for claims of `claim_bits` symbols: T^dt', T^c and T^r [s].
fn claim_times(
    claim_bits: usize,
    symbol: f64,
    settle: f64,
    guard: f64,
    window_time: f64,
    (ders, window, slot): (usize, u64, f64),
    (frames, recovery_window): (usize, u64),
) -> (f64, f64, f64) {
    let t_dt = claim_bits as f64 * symbol + settle + guard + window_time;
    let t_contention = ders as f64 * t_dt + window as f64 * slot;
    let t_round = frames as f64 * t_dt + recovery_window as f64 * slot;
    (t_dt, t_contention, t_round)
}

/// The channel's miss probability ([`ResilientLayout::miss`]): computed on demand, since the
/// exact MAC model costs O(B·U³) and the DERs do not need it to run the channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Miss {
    /// P(some DER's claim never gets through) by the MAC alone ([`unresolved_probability`]).
    pub p_unresolved: f64,
    /// Slots sensed by each DER in the worst case: the main round's `B`, and per recovery
    /// round its `B_r` and its request slot.
    pub sensed_slots: f64,
    /// The carrier-sense part, `U · sensed_slots · p_sense`.
    pub p_sense_total: f64,
    /// P(some online DER is missing from the roster): `p_unresolved` plus the carrier-sense
    /// part (at most 1).
    pub p_miss: f64,
}

/// The durations a running resilient channel keeps, from its [`ResilientLayout`]
/// ([`ResilientLayout::timing`]): each dimensioned duration to the nearest nanosecond, and
/// the ones built from them exact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResilientTiming {
    /// σ_s', the slot.
    pub slot: Span,
    /// T^dt', one claim, T^s and τ to settle, and the next reference window.
    pub t_dt: Span,
    /// T^q, one request slot.
    pub t_request: Span,
    /// `n·T^pc`, one carrier-sense window (and the reference before a slot).
    pub window: Span,
    /// T^s, settling after every transmission.
    pub settle: Span,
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
            t_dt: Span::from_secs(self.t_dt),
            t_request: Span::from_secs(self.t_request),
            window: Span::period(self.sample_period).times(self.sense_samples),
            settle: Span::from_secs(self.settle),
        }
    }

    /// The timing of round `r` (0 = main round, 1 ..= R recovery rounds).
    pub fn round(&self, r: usize) -> ContentionParams {
        ContentionParams {
            slot: self.slot,
            transmission: self.t_dt,
            duration: if r == 0 {
                self.t_contention
            } else {
                self.t_round
            },
        }
    }

    /// Back-off window of round `r`.
    pub fn window(&self, r: usize) -> u64 {
        if r == 0 {
            self.backoff_window
        } else {
            self.recovery_window
        }
    }

    /// The main round and every recovery round with its request slot: the longest the
    /// rounds can take [s].
    pub fn t_rounds(&self) -> f64 {
        self.t_contention + self.rounds as f64 * (self.t_request + self.t_round)
    }

    /// One announcement slot among `m` (one per commissioned DER), settling and guard
    /// included [s].
    pub fn announce_slot(&self, m: usize) -> f64 {
        announce_bits(m) as f64 * self.symbol + self.settle + self.guard
    }

    /// The same channel with a tag of `bits` symbols on every claim (docs/security.md, "A tag
    /// on power-talk claims"; [`crate::powertalk::resilient::frames::ClaimTag`]): T^dt' grows
    /// by `bits·T^pt`, and with it T^c (U claims), T^r (K claims) and T^rep (one claim). The
    /// announcements, slots, windows and the MAC are unchanged.
    pub fn with_tag(&self, bits: usize) -> ResilientLayout {
        let (t_dt, t_contention, t_round) = claim_times(
            CLAIM_BITS + bits,
            self.symbol,
            self.settle,
            self.guard,
            self.sense_samples as f64 * self.sample_period,
            (self.ders, self.backoff_window, self.slot),
            (self.recovery_frames, self.recovery_window),
        );
        ResilientLayout {
            t_dt,
            t_contention,
            t_round,
            tag_bits: bits,
            ..*self
        }
    }

    /// T^a(M), the announcements in `m` slots [s].
    pub fn t_announce(&self, m: usize) -> f64 {
        m as f64 * self.announce_slot(m)
    }

    /// The miss probability of this channel.
    pub fn miss(&self) -> Miss {
        let sensed_slots =
            self.backoff_window as f64 + self.rounds as f64 * (self.recovery_window as f64 + 1.0);
        // Only K claims fit in a recovery round when T^dt' > B_r·σ_s', the exact model's
        // premise; otherwise more fit and the model is an upper bound.
        let p_unresolved = unresolved_probability(
            self.ders,
            self.backoff_window,
            self.rounds,
            self.recovery_window,
            self.recovery_frames,
        );
        let p_sense_total = self.ders as f64 * sensed_slots * self.p_sense;
        Miss {
            p_unresolved,
            sensed_slots,
            p_sense_total,
            p_miss: (p_unresolved + p_sense_total).min(1.0),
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

    /// T^PTCh(M) without a collision and with every DER on the wireless network: the main
    /// round, one idle request slot, `m` announcements, the idle repair request slot and the
    /// idle report request slot [s].
    pub fn t_channel_quiet(&self, m: usize) -> f64 {
        self.t_contention + 3.0 * self.t_request + self.t_announce(m)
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
    let window = backoff_window(p.ders, p.target_pc)?;
    let weakest = p.phy.amplitude / (WEAKEST_MARGIN * p.ders as f64);
    let threshold = 0.5 * weakest;
    let noise = p.noise.max(0.0);
    // θ/(σ·√(2/n)) ≥ z  ⟺  n ≥ 2·(z·σ/θ)².
    let needed = (2.0 * (SENSE_Z * noise / threshold).powi(2)).ceil();
    let sense_samples = (needed as usize).max(2);
    let tpc = p.sample_period;
    let window_time = sense_samples as f64 * tpc;
    let slot = p.slot.max(p.phy.guard + window_time);
    let settle = SETTLE_SYMBOLS * p.phy.symbol;
    let (t_dt, t_contention, t_round) = claim_times(
        CLAIM_BITS,
        p.phy.symbol,
        settle,
        p.phy.guard,
        window_time,
        (p.ders, window, slot),
        (p.recovery_frames, p.recovery_window),
    );
    let t_request = 2.0 * p.phy.guard + window_time + settle;
    let p_c = collision_free_probability(window, p.ders);
    let p_sense = if noise == 0.0 {
        0.0
    } else {
        q_function(threshold / (noise * (2.0 / sense_samples as f64).sqrt()))
    };
    crate::powertalk::dimensioning::check_finite(&[
        ("slot", slot),
        ("T^dt", t_dt),
        ("T^c", t_contention),
        ("recovery round", t_round),
        ("request", t_request),
    ])?;
    let layout = ResilientLayout {
        ders: p.ders,
        weakest,
        threshold,
        sense_samples,
        slot,
        t_dt,
        backoff_window: window,
        p_c,
        t_contention,
        rounds: p.rounds,
        recovery_window: p.recovery_window,
        recovery_frames: p.recovery_frames,
        t_round,
        t_request,
        sample_period: tpc,
        settle,
        symbol: p.phy.symbol,
        guard: p.phy.guard,
        p_sense,
        tag_bits: 0,
    };
    // Every phase ends within the whole channel.
    crate::powertalk::dimensioning::check_finite(&[("whole channel", layout.t_channel(p.ders))])?;
    Ok(layout)
}

/// The probability that some of `ders` (U) DERs has not got its claim through after the main
/// round (window `window`, B) and `rounds` (R) recovery rounds (window `recovery_window`, B_r,
/// room for `frames`, K, claims each), counting collisions only (an ideal PHY).
///
/// Main round: every counter distinct from the others gets through; the DERs that share a
/// counter collide. The distribution of the number `n` of colliding DERs is computed exactly
/// by dynamic programming over the `B` counter values (each value takes `k` of the remaining
/// DERs in `C(U − u, k)` ways, out of `B^U` equally likely assignments). A recovery round of
/// `n` contenders: each draws a counter in `[0, B_r)`; the `K` smallest distinct values are
/// sent (the later ones do not fit), a value drawn once gets through, a value drawn by several
/// collides again; computed the same way. The rounds chain as a Markov chain on `n`.
pub fn unresolved_probability(
    ders: usize,
    window: u64,
    rounds: usize,
    recovery_window: u64,
    frames: usize,
) -> f64 {
    // Pascal's triangle up to U, once.
    let mut pascal = vec![vec![1.0f64; 1]; ders + 1];
    for n in 1..=ders {
        let prev = &pascal[n - 1];
        let row: Vec<f64> = (0..=n)
            .map(|k| {
                if k == 0 || k == n {
                    1.0
                } else {
                    prev[k - 1] + prev[k]
                }
            })
            .collect();
        pascal[n] = row;
    }
    let binom = |n: usize, k: usize| pascal[n][k];
    // Main round: dp[u][c] = P-weight of u DERs placed with c of them in shared counters.
    let u_max = ders;
    let mut dp = vec![vec![0.0; u_max + 1]; u_max + 1];
    dp[0][0] = 1.0;
    let scale = 1.0 / window as f64;
    for _ in 0..window {
        let mut next = vec![vec![0.0; u_max + 1]; u_max + 1];
        for u in 0..=u_max {
            for c in 0..=u {
                let w = dp[u][c];
                if w == 0.0 {
                    continue;
                }
                for k in 0..=u_max - u {
                    let shared = if k >= 2 { k } else { 0 };
                    next[u + k][c + shared] += w * binom(u_max - u, k);
                }
            }
        }
        dp = next;
        // Each value is drawn with probability 1/B per DER: scale once per DER placed, i.e.
        // B^-U in all; spread it over the rounds of the loop to stay in range.
        for row in dp.iter_mut() {
            for x in row.iter_mut() {
                *x *= scale.powf(ders as f64 / window as f64);
            }
        }
    }
    let mut pending: Vec<f64> = dp[u_max].clone();
    let total: f64 = pending.iter().sum();
    for x in pending.iter_mut() {
        *x /= total;
    }
    for _ in 0..rounds {
        let mut after = vec![0.0; u_max + 1];
        after[0] += pending[0];
        for (n, &pn) in pending.iter().enumerate().skip(1) {
            if pn == 0.0 {
                continue;
            }
            // dp over counter values: state (placed, sent, resolved).
            let mut st = vec![vec![vec![0.0; n + 1]; frames + 1]; n + 1];
            st[0][0][0] = 1.0;
            for _ in 0..recovery_window {
                let mut nx = vec![vec![vec![0.0; n + 1]; frames + 1]; n + 1];
                for u in 0..=n {
                    for s in 0..=frames {
                        for r in 0..=n {
                            let w = st[u][s][r];
                            if w == 0.0 {
                                continue;
                            }
                            for k in 0..=n - u {
                                let ways = w * binom(n - u, k);
                                if k == 0 || s == frames {
                                    nx[u + k][s][r] += ways;
                                } else {
                                    nx[u + k][s + 1][r + usize::from(k == 1)] += ways;
                                }
                            }
                        }
                    }
                }
                st = nx;
            }
            let norm: f64 = st[n].iter().flatten().sum();
            for by_sent in &st[n] {
                for (r, &w) in by_sent.iter().enumerate() {
                    after[n - r] += pn * w / norm;
                }
            }
        }
        pending = after;
    }
    1.0 - pending[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A b-symbol tag costs b·T^pt on each of the U claims of the main round, the R·K of the
    /// recovery rounds and the repair's claim: 16·b·10 ms at the case study, 2.56 s for
    /// b = 16 (the worst case, 9.56 s untagged, becomes 12.12 s).
    #[test]
    fn a_tag_lengthens_every_claim() {
        let l = dimension_resilient(&ResilientParams::CASE_STUDY).unwrap();
        assert_eq!(l.with_tag(0), l);
        let t = l.with_tag(16);
        assert_eq!(t.tag_bits, 16);
        assert!((t.t_dt - l.t_dt - 0.16).abs() < 1e-12);
        assert_eq!(t.announce_slot(9), l.announce_slot(9));
        let claims = 9 + 3 * 2 + 1;
        assert!((t.t_channel(9) - l.t_channel(9) - claims as f64 * 0.16).abs() < 1e-9);
        assert!(
            (t.t_channel(9) - 12.1248).abs() < 1e-4,
            "{}",
            t.t_channel(9)
        );
        // Slots, windows and the back-off are those of the untagged channel.
        assert_eq!(
            (t.slot, t.backoff_window, t.t_request),
            (l.slot, l.backoff_window, l.t_request)
        );
        assert_eq!(t.with_tag(0), l);
    }

    #[test]
    fn case_study_numbers() {
        let l = dimension_resilient(&ResilientParams::CASE_STUDY).unwrap();
        // a_min = 0.5/11.25 = 0.0444 V, θ = 0.0222 V; n ≥ 2·(6·0.01/0.0222)² = 14.6.
        assert!((l.weakest - 0.5 / 11.25).abs() < 1e-12);
        assert_eq!(l.sense_samples, 15);
        assert!((l.slot - 0.0043).abs() < 1e-12);
        assert!((l.t_dt - (0.30 + 0.04 + 0.0028 + 0.0015)).abs() < 1e-12);
        assert_eq!(l.backoff_window, 165);
        assert!(l.p_sense < 1.5e-9 && l.p_sense > 0.5e-9, "{}", l.p_sense);
        let m = l.miss();
        assert!(m.p_miss < 1e-3, "{}", m.p_miss);
        assert!(m.p_miss - m.p_unresolved < 1e-5);
        // Main round 9·0.3443 + 165·0.0043 = 3.8082 s; each recovery round 2·0.3443 + 20·0.0043.
        assert!((l.t_contention - 3.8082).abs() < 1e-9);
        assert!((l.t_round - 0.7746).abs() < 1e-9);
        // Request slots of 2τ + n·T^pc + T^s = 47.1 ms; nine announcements of 18 symbols, T^s
        // and τ.
        assert!((l.t_request - 0.0471).abs() < 1e-12);
        assert!((l.t_announce(9) - 9.0 * 0.2228).abs() < 1e-9);
        // Without a collision 3.8082 + 0.0471 + 2.0052 + 0.0471 + 0.0471 s (the idle repair
        // and report requests); with every recovery round, a repair (10 slots of 47.1 ms and
        // one claim) and a report (10 slots) 6.2733 + 2.0052 + 0.8153 + 0.4710 s, which with
        // the 0.12 s of settling and baseline fits in T^tc − T^d = 10 s. The announcements
        // have one slot per commissioned DER (M = U).
        assert!((l.t_channel_quiet(9) - 5.9547).abs() < 1e-9);
        assert!((l.t_repair(9) - 0.8153).abs() < 1e-9);
        assert!((l.t_report(9) - 0.4710).abs() < 1e-9);
        assert!((l.t_channel(9) - 9.5648).abs() < 1e-9, "{}", l.t_channel(9));
        assert!(l.t_channel(9) + 0.12 < 10.0);
        // The same in nanoseconds, as the channel runs.
        let t = l.timing();
        let ns = Span::from_nanos;
        assert_eq!(
            (t.slot, t.t_dt, t.t_request, t.window, t.settle),
            (
                ns(4_300_000),
                ns(344_300_000),
                ns(47_100_000),
                ns(1_500_000),
                ns(40_000_000)
            )
        );
        // The rounds, as the channel builds them from the layout.
        assert_eq!(
            (l.round(0).timing().duration, l.round(2).timing().duration),
            (ns(3_808_200_000), ns(774_600_000))
        );
        assert_eq!(
            (l.round(2).timing().slot, l.round(2).timing().transmission),
            (t.slot, t.t_dt)
        );
        assert_eq!(t.t_repair(9), ns(815_300_000));
        assert_eq!(t.t_report(9), ns(471_000_000));
    }

    /// The exact model against a direct simulation of the counters (the model's premises:
    /// distinct counters get through, K claims a recovery round).
    #[test]
    fn unresolved_probability_matches_a_counter_simulation() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for (u, b, r, w, k) in [
            (9, 165, 3, 20, 2),
            (9, 165, 2, 20, 2),
            (6, 20, 1, 8, 2),
            (4, 12, 2, 6, 3),
        ] {
            let p = unresolved_probability(u, b, r, w, k);
            let n = 200_000;
            let mut bad = 0u64;
            for _ in 0..n {
                let c: Vec<u64> = (0..u).map(|_| rng.random_range(0..b)).collect();
                let mut pending: Vec<usize> = (0..u)
                    .filter(|&i| c.iter().filter(|&&x| x == c[i]).count() > 1)
                    .collect();
                for _ in 0..r {
                    let d: Vec<u64> = pending.iter().map(|_| rng.random_range(0..w)).collect();
                    let mut values = d.clone();
                    values.sort_unstable();
                    values.dedup();
                    values.truncate(k);
                    pending = pending
                        .iter()
                        .zip(&d)
                        .filter(|&(_, x)| {
                            !(values.contains(x) && d.iter().filter(|&y| y == x).count() == 1)
                        })
                        .map(|(&i, _)| i)
                        .collect();
                }
                bad += u64::from(!pending.is_empty());
            }
            let measured = bad as f64 / n as f64;
            let sd = (p * (1.0 - p) / n as f64).sqrt();
            assert!(
                (measured - p).abs() <= 5.0 * sd + 1e-9,
                "{u} {b} {r} {w} {k}: {measured} vs {p}"
            );
        }
    }

    #[test]
    fn the_threshold_does_not_depend_on_the_voltage_sources_and_noise_lengthens_sensing() {
        let quiet = dimension_resilient(&ResilientParams {
            noise: 0.0,
            ..ResilientParams::CASE_STUDY
        })
        .unwrap();
        assert_eq!(quiet.sense_samples, 2);
        assert!(
            (quiet.slot - 0.003).abs() < 1e-15,
            "σ_s kept when long enough"
        );
        let noisy = dimension_resilient(&ResilientParams {
            noise: 0.03,
            ..ResilientParams::CASE_STUDY
        })
        .unwrap();
        assert!(noisy.sense_samples > 9 * 14);
        assert!((noisy.threshold - quiet.threshold).abs() < 1e-15);
        assert!(
            dimension_resilient(&ResilientParams {
                ders: 0,
                ..ResilientParams::CASE_STUDY
            })
            .is_err()
        );
    }
}
