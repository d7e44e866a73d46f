//! Both phases of the PTCh for the paper's case study (U = 9, e = 9) through the stations
//! and the bus model: rosters, views and digests agree, collided DERs are left out.

mod common;
use common::{Bus, CASE_CAPACITIES, CASE_LINKS, TPC, V0, rng};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use sdmg_agent::powertalk::dimensioning::{PtchParams, dimension_layout};
use sdmg_agent::powertalk::frame::ContentionFrame;
use sdmg_agent::powertalk::phy::{Detector, PhyParams};
use sdmg_agent::powertalk::station::{ContentionStation, Dropped, Heard, TokenStation};
use sdmg_agent::powertalk::view::{Roster, View};
use sdmg_agent::time::{Instant, Span};

fn linked(a: u8, b: u8) -> bool {
    CASE_LINKS.contains(&(a.min(b), a.max(b)))
}

/// a_eff = a^pt/V with V = 4 voltage sources.
const A_EFF: f64 = 0.125;
const SIGMA: f64 = 0.01;

fn frames() -> Vec<ContentionFrame> {
    (1..=9u32)
        .zip(CASE_CAPACITIES)
        .map(|(id, w)| ContentionFrame::new(id, w).unwrap())
        .collect()
}

/// Runs a phase: feeds every station each sample until `end`, the bus carrying their
/// deviations. Returns the time of the next sample.
fn run<S>(
    stations: &mut [S],
    bus: &mut Bus,
    r: &mut ChaCha8Rng,
    mut t: Instant,
    end: Instant,
    step: impl Fn(&mut S, Instant, f64),
    deviation: impl Fn(&S, Instant) -> f64,
) -> Instant {
    let tpc = Span::from_secs(TPC);
    while t < end {
        for s in stations.iter_mut() {
            let v = bus.measure(r);
            step(s, t, v);
        }
        bus.step(stations.iter().map(|s| deviation(s, t)));
        t = t + tpc;
    }
    t
}

/// The rows a view should hold for its own roster.
fn assert_rows_true(view: &View) {
    let roster = view.roster();
    for k in 0..roster.len() {
        if let Some(row) = view.row(k) {
            let id = roster.members()[k].id;
            assert_eq!(
                *row,
                roster.row(k, |j| linked(id, j)),
                "row {k} of {roster:?}"
            );
        }
    }
}

struct Run {
    heard: Vec<Vec<Heard>>,
    tokens: Vec<TokenStation>,
}

/// One PTCh with the given counters; `tamper` may change what each DER heard.
fn ptch(counters: &[u64], seed: u64, tamper: impl Fn(usize, &mut Vec<Heard>)) -> Run {
    let phy = PhyParams::PAPER.timing();
    let layout = dimension_layout(&PtchParams::PAPER).unwrap();
    let det = Detector::for_amplitude(V0, A_EFF);
    let mut r = rng(seed);
    let mut bus = Bus::new(
        V0,
        vec![A_EFF / phy.amplitude; 9],
        PhyParams::PAPER.guard,
        SIGMA,
    );
    let t0 = Instant::from_secs(1000.0);
    let timing = layout.contention().timing();
    let mut cs: Vec<ContentionStation> = frames()
        .into_iter()
        .zip(counters)
        .map(|(f, &c)| ContentionStation::new(&phy, timing, det, t0, c, f))
        .collect();
    let t_cf = cs[0].end();
    for s in &cs {
        // Nine equal transmitters through the bus lag: â within 1 % of a_eff.
        if let Some(a) = s.weakest_amplitude() {
            assert!((a / A_EFF - 1.0).abs() < 0.01, "{a}");
        }
    }
    let t = run(
        &mut cs,
        &mut bus,
        &mut r,
        t0,
        t_cf,
        |s, t, v| s.handle_sample(t, v),
        |s, t| s.deviation(t),
    );
    let heard: Vec<Vec<Heard>> = cs
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let mut h: Vec<Heard> = s.heard().collect();
            tamper(i, &mut h);
            h
        })
        .collect();
    let mut tokens: Vec<TokenStation> = cs
        .iter()
        .zip(&heard)
        .map(|(s, h)| {
            let id = s.own_id();
            TokenStation::new(&phy, det, t_cf, h, id, |j| linked(id, j))
        })
        .collect();
    let end = tokens
        .iter()
        .map(TokenStation::end)
        .fold(t_cf, Instant::max)
        + phy.guard * 2;
    run(
        &mut tokens,
        &mut bus,
        &mut r,
        t,
        end,
        |s, t, v| s.handle_sample(t, v),
        |s, t| s.deviation(t),
    );
    Run { heard, tokens }
}

#[test]
fn case_study_ptch_agrees_everywhere() {
    let layout = dimension_layout(&PtchParams::PAPER).unwrap();
    let mut r = rng(40);
    let runs = 12;
    let mut with_collision = 0;
    for run_index in 0..runs {
        let mut counters: Vec<u64> = (0..9)
            .map(|_| r.random_range(0..layout.backoff_window))
            .collect();
        if run_index == 0 {
            // Make sure at least one run has a collision (DERs 2 and 5).
            counters[4] = counters[1];
        }
        let unique: Vec<u8> = (0..9)
            .filter(|&i| counters.iter().filter(|&&c| c == counters[i]).count() == 1)
            .map(|i| i as u8 + 1)
            .collect();
        with_collision += usize::from(unique.len() < 9);
        let out = ptch(&counters, 41 + run_index, |_, _| {});
        let want = Roster::new(frames().into_iter().filter(|f| unique.contains(&f.id)));
        let digest = out.tokens[0].view().digest();
        for (i, t) in out.tokens.iter().enumerate() {
            assert_eq!(*t.view().roster(), want, "DER {}", i + 1);
            assert!(t.view().is_complete(), "DER {}: {:?}", i + 1, t.log());
            assert_rows_true(t.view());
            assert_eq!(t.view().digest(), digest);
            assert!(t.log().iter().all(|l| l.result.is_ok()));
            // A collided DER stays silent in the token phase.
            assert_eq!(t.own_position().is_some(), unique.contains(&(i as u8 + 1)));
        }
        let edges: Vec<(u8, u8)> = out.tokens[0].view().edges().collect();
        let truth: Vec<(u8, u8)> = CASE_LINKS
            .iter()
            .copied()
            .filter(|(a, b)| unique.contains(a) && unique.contains(b))
            .collect();
        assert_eq!(edges, truth);
    }
    assert!(with_collision >= 1);
    println!("case study: {runs} PTChs, {with_collision} with a collision, all views agree");
}

#[test]
fn a_der_that_missed_a_frame_never_accepts_a_wrong_row() {
    // Distinct counters: every DER heard all 9 frames; then DER 4 "misses" DER 2's frame,
    // so its roster, token order and schedule differ from everyone else's.
    let counters: Vec<u64> = (0..9).map(|i| 7 + 13 * i).collect();
    let out = ptch(&counters, 50, |i, h| {
        if i == 3 {
            h.retain(|x| x.frame.id != 2);
        }
    });
    assert!(
        out.heard
            .iter()
            .enumerate()
            .all(|(i, h)| h.len() == if i == 3 { 8 } else { 9 })
    );
    let mut drops = std::collections::HashMap::<Dropped, u64>::new();
    for t in &out.tokens {
        assert_rows_true(t.view());
        for l in t.log() {
            if let Err(e) = l.result {
                *drops.entry(e).or_default() += 1;
            }
        }
    }
    let odd = &out.tokens[3];
    assert!(!odd.view().is_complete(), "{:?}", odd.log());
    // Everyone else notices too: DER 4 sends in the wrong slot over someone else.
    let others_incomplete = out
        .tokens
        .iter()
        .enumerate()
        .filter(|(i, t)| *i != 3 && !t.view().is_complete())
        .count();
    assert!(others_incomplete >= 1);
    println!(
        "DER 4 with a wrong roster: drops {drops:?}, {others_incomplete} other DERs \
         with incomplete views, DER 4 kept {} of 9 rows",
        9 - odd.view().missing().count()
    );
}
