//! Forced collisions with superposed waveforms, noise included: a collided frame must be
//! dropped (by the symbol rule or the CRC), never accepted as a frame nobody sent.

mod common;
use common::{Bus, TPC, assert_binomial, rng};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use sdmg_agent::powertalk::frame::{CONTENTION_FRAME_BITS, Capacity, ContentionFrame};
use sdmg_agent::powertalk::mac::{Interval, Outcome};
use sdmg_agent::powertalk::phy::{Burst, Detector, PhyParams};
use sdmg_agent::powertalk::rx::{Amplitude, Check, FrameRx};
use sdmg_agent::powertalk::station::{ContentionStation, Dropped};
use sdmg_agent::time::{Instant, Span};

fn random_frame(r: &mut ChaCha8Rng) -> ContentionFrame {
    ContentionFrame {
        id: r.random(),
        capacity: Capacity::from_code(r.random_range(0..=Capacity::MAX_CODE)).unwrap(),
    }
}

#[derive(Default, Debug)]
struct Tally {
    collision_rule: u64,
    crc: u64,
    preamble: u64,
    weak: u64,
    captured: u64,
    misread: u64,
}

/// `trials` pairs of distinct frames sent at the same instant with amplitudes
/// `a_eff` and `ratio·a_eff`, received through the bus lag and noise `sigma`.
/// `band` is the collision rule's band (infinite: CRC only).
fn superpose(trials: u64, sigma: f64, ratio: f64, band: f64, seed: u64) -> Tally {
    let phy = PhyParams::PAPER.timing();
    let tpc = Span::from_secs(TPC);
    let (v0, a_eff) = (380.0, 0.125);
    let det = Detector {
        band,
        ..Detector::for_amplitude(v0, a_eff)
    };
    let mut r = rng(seed);
    let mut tally = Tally::default();
    let gain = a_eff / phy.amplitude;
    for trial in 0..trials {
        let f1 = random_frame(&mut r);
        let mut f2 = random_frame(&mut r);
        while f2.id == f1.id {
            f2.id = r.random();
        }
        let t0 = Instant::from_secs(trial as f64);
        let bursts = [f1, f2].map(|f| Burst::new(&phy, t0, f.encode()));
        let mut bus = Bus::new(v0, vec![gain, ratio * gain], PhyParams::PAPER.guard, sigma);
        let mut rx = FrameRx::new(&phy, &det, t0, CONTENTION_FRAME_BITS, Amplitude::Preamble);
        let mut k = 0;
        let reception = loop {
            let t = t0 + tpc * k;
            if let Some(rec) = rx.push(t, bus.measure(&mut r)) {
                break rec;
            }
            bus.step(bursts.iter().map(|b| b.deviation(t)));
            k += 1;
        };
        match reception.check {
            Check::Collision { .. } => tally.collision_rule += 1,
            Check::Preamble => tally.preamble += 1,
            Check::Weak => tally.weak += 1,
            Check::Clean => match ContentionFrame::decode(&reception.bits) {
                Err(_) => tally.crc += 1,
                Ok(f) if f == f1 || f == f2 => tally.captured += 1,
                Ok(_) => tally.misread += 1,
            },
        }
    }
    tally
}

#[test]
fn superposed_frames_are_never_misread() {
    let band = Detector::BAND;
    for (sigma, ratio, trials) in [(0.01, 1.0, 4_000), (0.05, 1.0, 4_000), (0.01, 0.6, 3_000)] {
        let t = superpose(trials, sigma, ratio, band, 30);
        println!("two frames, sigma = {sigma} V, second at {ratio}·a_eff, {trials} trials: {t:?}");
        assert_eq!(t.misread, 0, "{t:?}");
        // Equal colliders cannot be captured; the symbol rule is the first line.
        assert_eq!(t.captured, 0, "{t:?}");
        assert!(t.collision_rule >= trials * 99 / 100, "{t:?}");
    }
}

#[test]
fn without_the_symbol_rule_the_crc_alone_passes_one_in_256() {
    // Where two colliding frames disagree the bus sits at the baseline and the decisions
    // are coin flips: the received word is a random mix of the two codewords, which the
    // CRC-8 accepts with probability about 2^-8 unless it is one of them. This is why the
    // symbol rule comes first.
    let trials = 10_000;
    let t = superpose(trials, 0.01, 1.0, f64::INFINITY, 32);
    println!("CRC alone, {trials} collisions: {t:?}");
    assert_eq!(t.collision_rule + t.preamble + t.weak, 0);
    let mixes = trials - t.captured;
    assert_binomial(
        "collided words passing the CRC",
        t.misread,
        mixes,
        1.0 / 256.0,
    );
}

/// Forced collisions through the full contention stations: U = 4 DERs, two of them with
/// the same counter. Every DER must drop the collided frame and accept the others intact.
#[test]
fn forced_collisions_through_the_stations() {
    let phy = PhyParams::PAPER.timing();
    let tpc = Span::from_secs(TPC);
    let (v0, a_eff, sigma) = (380.0, 0.125, 0.01);
    let det = Detector::for_amplitude(v0, a_eff);
    let (u, b) = (4usize, 12u64);
    let t_dt = phy.symbol.times(CONTENTION_FRAME_BITS) + phy.guard;
    let slot = Span::from_secs(0.003);
    let params = sdmg_agent::powertalk::mac::ContentionTiming {
        slot,
        transmission: t_dt,
        duration: t_dt.times(u) + slot * b,
    };
    let mut r = rng(31);
    let trials = 150;
    let mut dropped = std::collections::HashMap::<Dropped, u64>::new();
    for trial in 0..trials {
        let mut frames: Vec<ContentionFrame> = Vec::new();
        while frames.len() < u {
            let f = random_frame(&mut r);
            if frames.iter().all(|g| g.id != f.id) {
                frames.push(f);
            }
        }
        // DERs 0 and 1 collide; 2 and 3 have other, distinct counters.
        let c = r.random_range(0..b);
        let mut counters = vec![c, c];
        while counters.len() < u {
            let d = r.random_range(0..b);
            if !counters.contains(&d) {
                counters.push(d);
            }
        }
        let t0 = Instant::from_secs(10.0 * trial as f64);
        let mut st: Vec<ContentionStation> = frames
            .iter()
            .zip(&counters)
            .map(|(f, &c)| ContentionStation::new(&phy, params, det, t0, c, *f))
            .collect();
        let mut bus = Bus::new(
            v0,
            vec![a_eff / phy.amplitude; u],
            PhyParams::PAPER.guard,
            sigma,
        );
        let mut k = 0u64;
        loop {
            let t = t0 + tpc * k;
            if t >= st[0].end() {
                break;
            }
            for s in &mut st {
                s.handle_sample(t, bus.measure(&mut r));
            }
            bus.step(st.iter().map(|s| s.deviation(t)));
            k += 1;
        }
        for s in &st {
            assert!(matches!(s.outcome(), Outcome::Sent { .. }));
            assert!(matches!(s.mac().current(), Interval::Over { .. }));
            // Three frames on the bus: the collided pair and two clean ones.
            assert_eq!(s.log().len(), 3, "{:?}", s.log());
            for rx in s.log() {
                match rx.result {
                    Ok(f) => assert!(f == frames[2] || f == frames[3], "misread {f:?}"),
                    Err(e) => *dropped.entry(e).or_default() += 1,
                }
            }
            let heard: Vec<_> = s.heard().map(|h| h.frame).collect();
            assert_eq!(heard.len(), 2);
            assert_eq!(s.roster().len(), 2);
        }
    }
    println!("{trials} forced collisions seen by {u} DERs each: dropped {dropped:?}");
    assert_eq!(dropped.values().sum::<u64>(), trials * u as u64);
}
