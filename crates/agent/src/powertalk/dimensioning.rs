//! Dimensioning of the power-talk channel (PTCh): the back-off window of the CSMA contention
//! phase and the durations of both phases, eqs. (pc) and (cf) of the paper.
//!
//! The contention phase must let all `U` DERs send one `b`-bit frame (their id and `P_{u,M}`)
//! with probability `p_c > p*_c` of no collision, and must be long enough for every back-off
//! counter to reach zero. The contention-free (token) phase carries the neighbour lists, one
//! `b`-bit word per edge of the wireless graph.
//!
//! [`dimension`] is the paper's formula with `b` bits per frame and per edge.
//! [`dimension_layout`] prices this crate's actual frames (preamble, CRC, digest; see
//! [`crate::powertalk::frame`]): the cost of the integrity checks next to the paper's numbers.

use crate::powertalk::crc::CRC_BITS;
use crate::powertalk::frame::{
    CONTENTION_FRAME_BITS, ID_BITS, PREAMBLE, TOKEN_OVERHEAD_BITS, token_phase_bits,
};
use crate::powertalk::mac::ContentionParams;

/// Inputs of the dimensioning, in the paper's symbols.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PtchParams {
    /// U, number of DERs that contend (taken from the previous period).
    pub ders: usize,
    /// e, number of edges of the wireless network graph.
    pub edges: usize,
    /// p*_c, target probability that the contention phase has no collision, in (0, 1).
    pub target_pc: f64,
    /// σ_s, CSMA virtual slot (carrier-sensing duration) [s].
    pub slot: f64,
    /// b, bits per power-talk frame.
    pub bits: u32,
    /// T^pt, power-talk symbol period [s].
    pub symbol: f64,
    /// τ, guard time for the bus to settle after a reference deviation [s].
    pub guard: f64,
}

impl PtchParams {
    /// The paper's Table II values for a full mesh of nine DERs (U = 9, e = 36).
    pub const PAPER: PtchParams = PtchParams {
        ders: 9,
        edges: 36,
        target_pc: 0.8,
        slot: 0.003,
        bits: 8,
        symbol: 0.01,
        guard: 0.0028,
    };
}

/// The dimensioned channel.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Ptch {
    /// B, back-off window: counters are drawn uniformly in [0, B − 1].
    pub backoff_window: u64,
    /// p_c = B!/(B−U)!/B^U, probability of a contention phase without collision.
    pub p_c: f64,
    /// T^dt = b·T^pt + τ, duration of one DER's transmission [s].
    pub t_dt: f64,
    /// T^c = U·T^dt + B·σ_s, contention phase [s]: all B slots fit after the U frames.
    pub t_contention: f64,
    /// T^cf = b·T^pt·e + U·τ, contention-free (token) phase [s], eq. (cf).
    pub t_contention_free: f64,
    /// T^PTCh = T^c + T^cf [s].
    pub t_ptch: f64,
}

/// Why a parameter set cannot be dimensioned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DimensionError {
    #[error("the number of DERs U must be at least 1")]
    NoDers,
    #[error("target_pc (p*_c) must be in (0, 1), got {0}")]
    TargetPc(f64),
    #[error("{name} must be a finite number > 0 s, got {value}")]
    Duration { name: &'static str, value: f64 },
    #[error("guard (τ) must be a finite number >= 0 s, got {0}")]
    Guard(f64),
    #[error(
        "guard (τ) = {guard} s is not shorter than the symbol (T^pt) = {symbol} s: the samples \
         after the guard carry the bit"
    )]
    GuardNotShorter { guard: f64, symbol: f64 },
    #[error(
        "the channel's {what} is not a finite number of seconds: the durations (σ_s, T^pt, τ) \
         are too long"
    )]
    Overflow { what: &'static str },
    #[error("bits (b) must be at least 1")]
    NoBits,
    #[error("no back-off window up to 2^62 reaches p_c > {target} for U = {ders}")]
    WindowTooLarge { ders: usize, target: f64 },
    #[error("U = {0} DERs: the frames carry {ID_BITS}-bit DER ids, so at most {MAX_DERS} DERs")]
    TooManyDers(usize),
}

/// τ must be shorter than T^pt: a symbol is read from the samples after the guard.
pub(crate) fn check_guard(guard: f64, symbol: f64) -> Result<(), DimensionError> {
    if !(guard.is_finite() && guard >= 0.0) {
        return Err(DimensionError::Guard(guard));
    }
    if guard >= symbol {
        return Err(DimensionError::GuardNotShorter { guard, symbol });
    }
    Ok(())
}

/// Checks that the durations `(name, value)` computed from finite parameters are finite:
/// parameters near f64::MAX overflow to infinity, which JSON prints as `null`.
pub(crate) fn check_finite(durations: &[(&'static str, f64)]) -> Result<(), DimensionError> {
    match durations.iter().find(|(_, t)| !t.is_finite()) {
        Some(&(what, _)) => Err(DimensionError::Overflow { what }),
        None => Ok(()),
    }
}

/// The most DERs a power-talk frame can name: ids 0 ..= 255.
pub const MAX_DERS: usize = 1 << ID_BITS;

/// p_c = B!/(B−U)!/B^U = Π_{k<U} (1 − k/B), the probability that `ders` counters drawn
/// uniformly from `window` values are all distinct (eq. pc). Zero when `ders > window`.
pub fn collision_free_probability(window: u64, ders: usize) -> f64 {
    if ders as u64 > window {
        return 0.0;
    }
    let b = window as f64;
    (0..ders).map(|k| 1.0 - k as f64 / b).product()
}

/// B, the smallest window with `p_c > target` (eq. pc). p_c grows with B, so a doubling
/// search followed by bisection finds it in O(U log B) even for large U.
pub fn backoff_window(ders: usize, target: f64) -> Result<u64, DimensionError> {
    if ders == 0 {
        return Err(DimensionError::NoDers);
    }
    if !(target > 0.0 && target < 1.0) {
        return Err(DimensionError::TargetPc(target));
    }
    let ok = |b: u64| collision_free_probability(b, ders) > target;
    let mut lo = (ders as u64).max(1) - 1; // p_c(lo) <= target or lo below U
    let mut hi = (ders as u64).max(1);
    while !ok(hi) {
        lo = hi;
        hi = hi
            .checked_mul(2)
            .filter(|&h| h <= 1 << 62)
            .ok_or(DimensionError::WindowTooLarge { ders, target })?;
    }
    // Invariant: !ok(lo) (or lo < U, where p_c = 0), ok(hi).
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if ok(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(hi)
}

/// Dimensions the PTCh for `p`.
pub fn dimension(p: &PtchParams) -> Result<Ptch, DimensionError> {
    for (name, value) in [("slot (σ_s)", p.slot), ("symbol (T^pt)", p.symbol)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(DimensionError::Duration { name, value });
        }
    }
    check_guard(p.guard, p.symbol)?;
    if p.bits == 0 {
        return Err(DimensionError::NoBits);
    }
    // Before the search for B, whose cost grows with U.
    if p.ders > MAX_DERS {
        return Err(DimensionError::TooManyDers(p.ders));
    }
    let window = backoff_window(p.ders, p.target_pc)?;
    let frame = f64::from(p.bits) * p.symbol;
    let (t_dt, t_contention, t_contention_free) = phases(p, window, frame, frame * p.edges as f64)?;
    Ok(Ptch {
        backoff_window: window,
        p_c: collision_free_probability(window, p.ders),
        t_dt,
        t_contention,
        t_contention_free,
        t_ptch: t_contention + t_contention_free,
    })
}

/// (T^dt, T^c, T^cf) [s] of U = `p.ders` DERs and back-off window `window` from the airtime
/// of one contention frame and of the whole token phase [s]: T^dt = frame + τ,
/// T^c = U·T^dt + B·σ_s, T^cf = token + U·τ; each, and T^PTCh, finite.
fn phases(
    p: &PtchParams,
    window: u64,
    frame: f64,
    token: f64,
) -> Result<(f64, f64, f64), DimensionError> {
    let u = p.ders as f64;
    let t_dt = frame + p.guard;
    let t_contention = u * t_dt + window as f64 * p.slot;
    let t_contention_free = token + u * p.guard;
    check_finite(&[
        ("T^dt", t_dt),
        ("T^c", t_contention),
        ("T^cf", t_contention_free),
        ("T^PTCh", t_contention + t_contention_free),
    ])?;
    Ok((t_dt, t_contention, t_contention_free))
}

/// The PTCh with this crate's frame layout ([`crate::powertalk::frame`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayoutPtch {
    /// B, back-off window (eq. pc, as in the paper).
    pub backoff_window: u64,
    /// p_c for U and B.
    pub p_c: f64,
    /// σ_s, CSMA virtual slot [s].
    pub slot: f64,
    /// b_c, symbols of one contention frame (preamble + id + capacity + CRC).
    pub frame_bits: usize,
    /// Symbols of all U token messages (links + digest + CRC each).
    pub token_bits: usize,
    /// T^dt = b_c·T^pt + τ [s].
    pub t_dt: f64,
    /// T^c = U·T^dt + B·σ_s [s].
    pub t_contention: f64,
    /// T^cf = token_bits·T^pt + U·τ [s]; independent of e (one link bit per DER pair).
    pub t_contention_free: f64,
    /// T^PTCh = T^c + T^cf [s].
    pub t_ptch: f64,
    /// Part of T^PTCh spent on the integrity checks [s]: preamble and CRC of the U
    /// contention frames, digest and CRC of the U token messages.
    pub t_integrity: f64,
}

impl LayoutPtch {
    /// The timing the CSMA state machine needs.
    pub fn contention(&self) -> ContentionParams {
        ContentionParams {
            slot: self.slot,
            transmission: self.t_dt,
            duration: self.t_contention,
        }
    }
}

/// Dimensions the PTCh for this crate's frames. `p.bits` (the paper's b) and `p.edges` are
/// not used: the frame lengths come from the layout, and the token phase sends one link bit
/// per pair of DERs whatever the number of edges.
pub fn dimension_layout(p: &PtchParams) -> Result<LayoutPtch, DimensionError> {
    // Validates the parameters and finds B exactly as the paper does.
    let paper = dimension(&PtchParams { bits: 1, ..*p })?;
    let u = p.ders;
    let frame_bits = CONTENTION_FRAME_BITS;
    let token_bits = token_phase_bits(u);
    let (frame, token) = (frame_bits as f64 * p.symbol, token_bits as f64 * p.symbol);
    let (t_dt, t_contention, t_contention_free) = phases(p, paper.backoff_window, frame, token)?;
    Ok(LayoutPtch {
        backoff_window: paper.backoff_window,
        p_c: paper.p_c,
        slot: p.slot,
        frame_bits,
        token_bits,
        t_dt,
        t_contention,
        t_contention_free,
        t_ptch: t_contention + t_contention_free,
        t_integrity: (u * (PREAMBLE.len() + CRC_BITS + TOKEN_OVERHEAD_BITS)) as f64 * p.symbol,
    })
}

#[cfg(test)]
mod tests {

    #[test]
    fn too_many_ders_are_refused_before_the_search() {
        let p = PtchParams {
            ders: 1 << 32,
            ..PtchParams::PAPER
        };
        assert!(matches!(dimension(&p), Err(DimensionError::TooManyDers(n)) if n == 1 << 32));
        let at_most = PtchParams {
            ders: MAX_DERS,
            ..PtchParams::PAPER
        };
        assert!(dimension(&at_most).is_ok());
    }

    use super::*;

    /// p_c through log-gamma, a computation independent of the product form.
    fn p_c_lgamma(window: u64, ders: usize) -> f64 {
        let (b, u) = (window as f64, ders as f64);
        (libm::lgamma(b + 1.0) - libm::lgamma(b - u + 1.0) - u * b.ln()).exp()
    }

    /// The smallest window by linear scan over the definition in exact integer arithmetic:
    /// p_c > num/den  ⟺  den·B!/(B−U)! > num·B^U.
    fn window_exact(ders: u32, num: u128, den: u128) -> u64 {
        (u64::from(ders)..)
            .find(|&b| {
                let falling: u128 = (0..u128::from(ders)).map(|k| u128::from(b) - k).product();
                den * falling > num * u128::from(b).pow(ders)
            })
            .unwrap()
    }

    #[test]
    fn reproduces_the_paper() {
        let d = dimension(&PtchParams::PAPER).unwrap();
        assert_eq!(d.backoff_window, 165);
        assert!(d.p_c > 0.8);
        assert!(collision_free_probability(164, 9) <= 0.8);
        assert!((d.t_dt - 0.0828).abs() < 1e-12);
        assert!((d.t_contention - 1.2402).abs() < 1e-12);
        assert!((d.t_contention_free - 2.9052).abs() < 1e-12);
        assert!((d.t_ptch - 4.1454).abs() < 1e-12);
    }

    #[test]
    fn layout_for_the_paper_and_the_case_study() {
        let d = dimension_layout(&PtchParams::PAPER).unwrap();
        assert_eq!(d.backoff_window, 165);
        assert_eq!(d.frame_bits, 28);
        assert_eq!(d.token_bits, 180);
        assert!((d.t_dt - 0.2828).abs() < 1e-12);
        assert!((d.t_contention - 3.0402).abs() < 1e-12);
        assert!((d.t_contention_free - 1.8252).abs() < 1e-12);
        assert!((d.t_ptch - 4.8654).abs() < 1e-12);
        // 26 check symbols per DER: preamble 2 + CRC 8, digest 8 + CRC 8.
        assert!((d.t_integrity - 2.34).abs() < 1e-12);
        // The case-study graph (e = 9) costs the same: the links are a bitmap.
        let e9 = dimension_layout(&PtchParams {
            edges: 9,
            ..PtchParams::PAPER
        })
        .unwrap();
        assert_eq!(e9, d);
        // The paper's formula for e = 9, for comparison.
        let paper9 = dimension(&PtchParams {
            edges: 9,
            ..PtchParams::PAPER
        })
        .unwrap();
        assert!((paper9.t_ptch - 1.9854).abs() < 1e-12);
        let c = d.contention();
        assert_eq!(
            (c.slot, c.transmission, c.duration),
            (0.003, d.t_dt, d.t_contention)
        );
        assert_eq!(
            dimension_layout(&PtchParams {
                ders: 0,
                ..PtchParams::PAPER
            }),
            Err(DimensionError::NoDers)
        );
    }

    #[test]
    fn all_backoff_slots_fit_in_the_contention_phase() {
        // Eq. (pc), second condition: N_b = ceil((T^c − U·T^dt)/σ_s) >= B.
        let p = PtchParams::PAPER;
        let d = dimension(&p).unwrap();
        let n_b = ((d.t_contention - p.ders as f64 * d.t_dt) / p.slot - 1e-9).ceil() as u64;
        assert!(n_b >= d.backoff_window);
    }

    #[test]
    fn product_matches_log_gamma() {
        for &(b, u) in &[(165u64, 9usize), (10, 10), (1000, 30), (7, 1), (50, 2)] {
            let a = collision_free_probability(b, u);
            let g = p_c_lgamma(b, u);
            // log-gamma's result carries a few ulps of the magnitude of its terms, which
            // cancel: that, not the product, bounds the agreement.
            let (bf, uf) = (b as f64, u as f64);
            let terms = libm::lgamma(bf + 1.0) + libm::lgamma(bf - uf + 1.0) + uf * bf.ln();
            let tol = 8.0 * f64::EPSILON * terms * g + 1e-15;
            assert!((a - g).abs() <= tol, "B={b} U={u}: {a} vs {g}");
        }
        assert_eq!(collision_free_probability(3, 4), 0.0);
    }

    #[test]
    fn window_matches_exact_linear_scan() {
        // Targets as exact fractions; U ≤ 10 keeps den·B^U inside u128.
        for ders in 1..=10u32 {
            for (num, den) in [(1u128, 10u128), (1, 2), (4, 5), (9, 10), (19, 20)] {
                let target = num as f64 / den as f64;
                assert_eq!(
                    backoff_window(ders as usize, target).unwrap(),
                    window_exact(ders, num, den),
                    "U={ders} p*={num}/{den}"
                );
            }
        }
    }

    #[test]
    fn one_der_needs_one_slot() {
        assert_eq!(backoff_window(1, 0.99).unwrap(), 1);
    }

    #[test]
    fn large_u_is_fast_and_tight() {
        let b = backoff_window(500, 0.99).unwrap();
        assert!(collision_free_probability(b, 500) > 0.99);
        assert!(collision_free_probability(b - 1, 500) <= 0.99);
    }

    #[test]
    fn rejects_bad_parameters() {
        let p = PtchParams::PAPER;
        assert_eq!(
            dimension(&PtchParams { ders: 0, ..p }),
            Err(DimensionError::NoDers)
        );
        assert_eq!(
            dimension(&PtchParams {
                target_pc: 1.0,
                ..p
            }),
            Err(DimensionError::TargetPc(1.0))
        );
        assert!(matches!(
            dimension(&PtchParams { slot: -1.0, ..p }),
            Err(DimensionError::Duration { .. })
        ));
        assert!(matches!(
            dimension(&PtchParams {
                symbol: f64::NAN,
                ..p
            }),
            Err(DimensionError::Duration { .. })
        ));
        assert_eq!(
            dimension(&PtchParams { guard: -0.1, ..p }),
            Err(DimensionError::Guard(-0.1))
        );
        assert_eq!(
            dimension(&PtchParams { bits: 0, ..p }),
            Err(DimensionError::NoBits)
        );
    }

    /// `sdmg ptch --json --guard 1e308` printed `null` durations: a guard not shorter than
    /// the symbol, or durations that overflow, are refused.
    #[test]
    fn meaningless_durations_are_refused() {
        let p = PtchParams::PAPER;
        for guard in [0.01, 1e308] {
            assert_eq!(
                dimension(&PtchParams { guard, ..p }),
                Err(DimensionError::GuardNotShorter {
                    guard,
                    symbol: 0.01
                })
            );
            assert!(dimension_layout(&PtchParams { guard, ..p }).is_err());
        }
        let huge = PtchParams {
            symbol: 1e308,
            guard: 1e307,
            ..p
        };
        assert_eq!(
            dimension(&huge),
            Err(DimensionError::Overflow { what: "T^dt" })
        );
        assert_eq!(
            dimension(&PtchParams { slot: 1e308, ..p }),
            Err(DimensionError::Overflow { what: "T^c" })
        );
        assert!(dimension(&PtchParams { guard: 0.0099, ..p }).is_ok());
    }
}
