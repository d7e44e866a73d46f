//! The CSMA state machines of U DERs on an ideal shared channel: busy = some DER transmits
//! in the slot, collision = two DERs start in the same slot.

mod common;
use common::{assert_binomial, rng};
use rand::Rng;
use sdmg_agent::powertalk::dimensioning::{PtchParams, backoff_window, collision_free_probability};
use sdmg_agent::powertalk::mac::{Contention, ContentionTiming, Interval, Outcome};
use sdmg_agent::time::{Instant, Span};

/// Runs one contention phase from t = 0; returns (collision happened, transmit starts).
fn run_phase(p: ContentionTiming, counters: &[u64]) -> (bool, Vec<Instant>) {
    let mut macs: Vec<Contention> = counters
        .iter()
        .map(|&c| Contention::new(p, Instant::ZERO, c))
        .collect();
    let mut collided = false;
    // Up to the end of the earliest interval still running.
    while let Some(now) = macs
        .iter()
        .map(|m| m.current())
        .filter(|i| !matches!(i, Interval::Over { .. }))
        .map(|i| i.end())
        .min()
    {
        // Who transmits in the present slot (they started at a common boundary).
        let starts: Vec<Instant> = macs
            .iter()
            .filter_map(|m| match m.current() {
                Interval::Transmit { start, .. } => Some(start),
                _ => None,
            })
            .collect();
        collided |= starts.len() > 1;
        for m in &mut macs {
            let cur = m.current();
            if matches!(cur, Interval::Over { .. }) || cur.end() > now {
                continue;
            }
            let busy = match cur {
                Interval::Sense { start, .. } => starts.contains(&start),
                _ => false,
            };
            m.advance(busy);
        }
        // The slot grid stays common: every DER still in the phase is in an interval
        // starting at the same boundary.
        let begins: Vec<Instant> = macs
            .iter()
            .filter_map(|m| match m.current() {
                Interval::Sense { start, .. }
                | Interval::Transmit { start, .. }
                | Interval::Receive { start, .. } => Some(start),
                Interval::Over { .. } => None,
            })
            .collect();
        assert!(begins.windows(2).all(|w| w[0] == w[1]));
    }
    let sent = macs
        .iter()
        .map(|m| match m.outcome() {
            Outcome::Sent { start } => start,
            other => panic!("a DER did not transmit: {other:?}"),
        })
        .collect();
    (collided, sent)
}

#[test]
fn collision_free_fraction_matches_p_c() {
    let slot = Span::from_secs(0.003);
    let t_dt = Span::from_secs(0.2828);
    let cases = [
        (9usize, 165u64, 20_000u64),
        (3, 10, 20_000),
        (5, 20, 20_000),
    ];
    let mut r = rng(20);
    for (u, b, trials) in cases {
        // T^c = U·T^dt + B·σ_s, as dimensioned.
        let p = ContentionTiming {
            slot,
            transmission: t_dt,
            duration: t_dt.times(u) + slot * b,
        };
        let mut clean = 0u64;
        for _ in 0..trials {
            let counters: Vec<u64> = (0..u).map(|_| r.random_range(0..b)).collect();
            let (collided, sent) = run_phase(p, &counters);
            // Collision iff two counters are equal.
            let mut sorted = counters.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(collided, sorted.len() < u);
            clean += u64::from(!collided);
            for (&c, &s) in counters.iter().zip(&sent) {
                assert!(s + t_dt <= Instant::ZERO + p.duration, "ends after T^c");
                // A DER starts after its c idle slots and the frames of smaller counters.
                let before = sorted.iter().filter(|&&d| d < c).count();
                let want = Instant::ZERO + slot * c + t_dt.times(before);
                assert_eq!(s, want, "c = {c}");
            }
        }
        let p_c = collision_free_probability(b, u);
        let m = assert_binomial("collision-free phases", clean, trials, p_c);
        println!("U = {u}, B = {b}: p_c = {p_c:.4}, measured {m:.4} over {trials} phases");
    }
    // The paper's pair is what the dimensioning gives.
    assert_eq!(
        backoff_window(PtchParams::PAPER.ders, PtchParams::PAPER.target_pc),
        Ok(165)
    );
}

#[test]
fn worst_case_counters_fit_in_t_c() {
    // All U counters at the top of the window (the last ones distinct): the last frame
    // still ends before T^c = U·T^dt + B·σ_s.
    let (u, b) = (9usize, 165u64);
    let (slot, t_dt) = (Span::from_secs(0.003), Span::from_secs(0.2828));
    let p = ContentionTiming {
        slot,
        transmission: t_dt,
        duration: t_dt.times(u) + slot * b,
    };
    let counters: Vec<u64> = (0..u as u64).map(|k| b - 1 - k).collect();
    let (collided, sent) = run_phase(p, &counters);
    assert!(!collided);
    let last = sent.iter().copied().max().unwrap();
    assert!(last + t_dt <= Instant::ZERO + p.duration);
}
