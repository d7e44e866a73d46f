//! Measured bit error rate and carrier-sense error rates against the analytical ones.

mod common;
use common::{Normal, TPC, assert_binomial, rng};
use rand::Rng;
use sdmg_agent::powertalk::phy::{
    CarrierSense, Demodulator, Detector, PhyParams, bit_error_rate, level, samples_in_window,
    sense_error_rates,
};
use sdmg_agent::time::{Instant, Span};

/// Q^{-1} of 1e-1, 1e-2, 1e-3.
const TARGETS: [(f64, f64); 3] = [
    (1e-1, 1.281_551_6),
    (1e-2, 2.326_347_9),
    (1e-3, 3.090_232_3),
];

#[test]
fn measured_ber_matches_q_of_a_sqrt_n_over_sigma() {
    let phy = PhyParams::PAPER.timing();
    let tpc = Span::from_secs(TPC);
    let (v0, a_eff) = (380.0, 0.125);
    let n = phy.samples_per_symbol(tpc);
    assert_eq!(n, 72);
    let per_symbol = phy.symbol.whole(tpc) as usize;
    let guard = phy.guard.whole(tpc) as usize;
    let mut r = rng(10);
    let mut normal = Normal::new();
    for (seed, (target, z)) in TARGETS.into_iter().enumerate() {
        let sigma = a_eff * (n as f64).sqrt() / z;
        let p = bit_error_rate(a_eff, sigma, n);
        assert!((p / target - 1.0).abs() < 1e-6, "{p} vs {target}");
        // At least 400 expected errors (relative 5-sd tolerance ≤ 25 %) and 40 000 symbols.
        let symbols = ((400.0 / p).ceil() as usize).max(40_000);
        let t0 = Instant::from_secs(seed as f64);
        let mut demod = Demodulator::new(&phy, t0, v0);
        let (mut errors, mut prev) = (0u64, true);
        let (mut sum1, mut sq1, mut n1) = (0.0, 0.0, 0u64);
        let mut bits = Vec::with_capacity(symbols);
        for s in 0..symbols {
            let bit: bool = r.random();
            bits.push(bit);
            for j in 0..per_symbol {
                let t = t0 + tpc.times(s * per_symbol + j);
                // During the guard the bus still sits at the previous symbol's level; no
                // noise needed there, the demodulator must ignore it anyway.
                let v = if j < guard {
                    v0 + level(prev) * a_eff
                } else {
                    v0 + level(bit) * a_eff + sigma * normal.sample(&mut r)
                };
                if let Some(sym) = demod.push(t, v) {
                    assert_eq!(sym.samples as usize, n);
                    let sent = bits[sym.index];
                    errors += u64::from(sym.bit() != sent);
                    if sent {
                        sum1 += sym.soft;
                        sq1 += sym.soft * sym.soft;
                        n1 += 1;
                    }
                }
            }
            prev = bit;
        }
        let decided = symbols as u64 - 1; // the last symbol is still open
        let measured = assert_binomial("BER", errors, decided, p);
        // Soft values: mean a_eff, standard deviation σ/√N.
        let mean = sum1 / n1 as f64;
        let sd = (sq1 / n1 as f64 - mean * mean).sqrt();
        let sd_want = sigma / (n as f64).sqrt();
        assert!((mean - a_eff).abs() < 5.0 * sd_want / (n1 as f64).sqrt());
        assert!((sd / sd_want - 1.0).abs() < 5.0 / (2.0 * n1 as f64).sqrt());
        println!(
            "BER target {target:.0e}: sigma = {sigma:.4} V, predicted {p:.4e}, measured \
             {measured:.4e} ({errors}/{decided})"
        );
    }
}

#[test]
fn carrier_sense_error_rates_match_the_analysis() {
    let phy = PhyParams::PAPER.timing();
    let (slot, tpc) = (Span::from_secs(0.003), Span::from_secs(TPC));
    let (v0, a_eff) = (380.0, 0.125);
    let det = Detector::for_amplitude(v0, a_eff);
    let ns = samples_in_window(phy.guard, slot, tpc);
    assert_eq!(ns, 2);
    // Noise giving false-alarm and miss rates of 1e-2 each (z = 2.326).
    let sigma = det.threshold * (ns as f64).sqrt() / 2.326_347_9;
    let (fa, miss) = sense_error_rates(a_eff, det.threshold, sigma, ns);
    let mut r = rng(11);
    let mut normal = Normal::new();
    let trials = 100_000u64;
    let (mut false_alarms, mut misses) = (0u64, 0u64);
    for k in 0..trials {
        let start = Instant::ZERO + slot * k;
        for busy in [false, true] {
            let mut cs = CarrierSense::new(start, slot, phy.guard);
            for j in 0..30 {
                let level = if busy { a_eff } else { 0.0 };
                cs.push(start + tpc * j, v0 + level + sigma * normal.sample(&mut r));
            }
            assert_eq!(cs.samples() as usize, ns);
            match (busy, cs.busy(&det)) {
                (false, true) => false_alarms += 1,
                (true, false) => misses += 1,
                _ => {}
            }
        }
    }
    let m_fa = assert_binomial("false alarm", false_alarms, trials, fa);
    let m_miss = assert_binomial("miss", misses, trials, miss);
    println!(
        "carrier sense at sigma = {sigma:.4} V: false alarm {m_fa:.4e} (predicted {fa:.4e}), \
         miss {m_miss:.4e} (predicted {miss:.4e})"
    );
}
