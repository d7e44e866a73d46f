//! Monte Carlo of the resilient channel's PHY and MAC ([`ResilientChannel`]) on the ideal bus
//! with Table II's noise: σ = 0.01 V, T^pc = 1e-4 s, a^pt = 0.5 V, every DER a voltage source
//! (gain 1/U, the weakest transmitter this bus gives).

mod common;
use common::{Bus, TPC, assert_binomial, rng};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use sdmg_agent::dvsss::COLLISION_BAND;
use sdmg_agent::powertalk::phy::{Detector, PhyParams, WindowMean};
use sdmg_agent::powertalk::resilient::channel::{ChannelView, ResilientChannel};
use sdmg_agent::powertalk::resilient::frames::{Claim, ClaimTag};
use sdmg_agent::powertalk::resilient::ids::IdSet;
use sdmg_agent::powertalk::resilient::layout::{
    ResilientLayout, ResilientParams, dimension_resilient, unresolved_probability,
};

use common::V0;
use sdmg_agent::time::{Instant, Span};

const SIGMA: f64 = 0.01;
/// The channel must be over this long after its start (T^tc − T^d of the case study).
const DEADLINE: Span = Span::from_nanos(10_000_000_000);

/// The instant of sample `k`, `k·T^pc`.
fn sample(k: u64) -> Instant {
    Instant::ZERO + Span::from_secs(TPC) * k
}

/// DER `id`'s claim: capacities 1250 W, 1500 W, ….
fn claim(id: u8) -> Claim {
    Claim::new(id.into(), 1000.0 + 250.0 * f64::from(id)).unwrap()
}

/// Wireless links between consecutive ids.
fn linked(a: u8, b: u8) -> bool {
    a.abs_diff(b) == 1
}

/// One channel of `layout.ders` DERs (ids 1..=U) on the bus, each with its own noise.
struct Run {
    bus: Bus,
    claims: Vec<Claim>,
    channels: Vec<ResilientChannel>,
    start: Instant,
    k: u64,
}

impl Run {
    /// The DERs average their baseline over two symbols, then start the main round with
    /// uniform draws from `r`.
    fn new(layout: &ResilientLayout, r: &mut ChaCha8Rng) -> Run {
        let phy = PhyParams::PAPER.timing();
        let u = layout.ders;
        let mut bus = Bus::new(V0, vec![1.0 / u as f64; u], PhyParams::PAPER.guard, SIGMA);
        let start = Instant::ZERO + phy.symbol * 2;
        let mut means = vec![WindowMean::new(Instant::ZERO, start); u];
        let mut k = 0u64;
        while sample(k) < start {
            for m in &mut means {
                m.push(sample(k), bus.measure(r));
            }
            k += 1;
        }
        let claims: Vec<Claim> = (1..=u as u8).map(claim).collect();
        let channels = (1..=u as u8)
            .zip(&means)
            .map(|(id, m)| {
                let det = Detector {
                    baseline: m.mean().unwrap(),
                    threshold: layout.threshold,
                    band: COLLISION_BAND,
                    midpoint: true,
                };
                let neighbours = (1..=u as u8).filter(|&n| linked(id, n)).collect();
                let draw = r.random();
                let deadline = start + DEADLINE;
                let own = claims[usize::from(id) - 1];
                let ids = IdSet::first(u);
                ResilientChannel::new(
                    &phy,
                    det,
                    *layout,
                    start,
                    own,
                    (ClaimTag::NONE, 0),
                    neighbours,
                    ids,
                    draw,
                    deadline,
                )
            })
            .collect();
        Run {
            bus,
            claims,
            channels,
            start,
            k,
        }
    }

    /// One sample period; `true` once every DER's channel is over.
    fn step(&mut self, r: &mut ChaCha8Rng) -> bool {
        let t = sample(self.k);
        assert!(t < self.start + DEADLINE, "the channel must end");
        let mut done = true;
        for c in &mut self.channels {
            let v = self.bus.measure(r);
            done &= c.handle_sample(t, v);
        }
        self.bus.step(self.channels.iter().map(|c| c.deviation(t)));
        self.k += 1;
        done
    }

    /// Whether DER index `u` has received its own claim intact in a round completed so far.
    fn through(&self, u: usize) -> bool {
        let own = self.claims[u];
        self.channels[u]
            .intervals()
            .iter()
            .any(|b| b.own && b.result == Ok(own))
    }

    /// Runs the rounds only (the announcements cannot change whose claim got through).
    fn rounds(mut self, layout: &ResilientLayout, r: &mut ChaCha8Rng) -> Rounds {
        // The main round ends at T^c, the last recovery round at T^c + R·(T^q + T^r), each
        // closed by the first sample from then on; the rounds stop earlier once every claim is
        // through.
        let tpc = Span::from_secs(TPC);
        let main_end = self.start + Span::from_secs(layout.t_contention) + tpc;
        let rounds_end = self.start + Span::from_secs(layout.t_rounds()) + tpc;
        let mut main = None;
        loop {
            let t = sample(self.k);
            if t > main_end {
                let all = (0..layout.ders).all(|u| self.through(u));
                let main = *main.get_or_insert(all);
                if all || t > rounds_end {
                    return Rounds {
                        main,
                        unresolved: !all,
                    };
                }
            }
            self.step(r);
        }
    }

    /// Runs the whole channel: every DER's view.
    fn views(mut self, r: &mut ChaCha8Rng) -> Vec<ChannelView> {
        while !self.step(r) {}
        self.channels
            .iter()
            .map(|c| c.view().unwrap().clone())
            .collect()
    }
}

/// What the rounds of one channel left.
#[derive(Clone, Copy, Debug)]
struct Rounds {
    /// Every claim got through in the main round.
    main: bool,
    /// Some DER's claim never got through.
    unresolved: bool,
}

/// `f(rng)` for channels `0..n`, each with its own seeded stream, on two threads: the
/// results do not depend on the threads.
fn channels<T: Send>(n: u64, seed: u64, f: impl Fn(&mut ChaCha8Rng) -> T + Sync) -> Vec<T> {
    let f = &f;
    std::thread::scope(|s| {
        let workers: Vec<_> = (0..2u64)
            .map(|w| {
                s.spawn(move || {
                    (w..n)
                        .step_by(2)
                        .map(|i| (i, f(&mut rng(seed.wrapping_mul(1_000_003) + i))))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut all: Vec<(u64, T)> = workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect();
        all.sort_by_key(|(i, _)| *i);
        all.into_iter().map(|(_, x)| x).collect()
    })
}

/// (a) The PHY and MAC against the exact MAC model ([`unresolved_probability`]): U = 6 in a
/// main round of B = 12 (p*_c = 0.2: collisions in 78 % of the channels), one recovery round
/// of B_r = 20 for K = 2 claims. The measured rates of a collision-free main round and of a
/// claim that never got through must match `p_c` and `p_unresolved` (binomial, 5 sd); without
/// the recovery round the latter would be 1 − p_c = 0.78, with two rounds 0.08.
#[test]
fn unresolved_claims_match_the_exact_mac_model() {
    let layout = dimension_resilient(&ResilientParams {
        ders: 6,
        target_pc: 0.2,
        rounds: 1,
        ..ResilientParams::CASE_STUDY
    })
    .unwrap();
    assert_eq!(layout.backoff_window, 12);
    let miss = layout.miss();
    assert_eq!(miss.p_unresolved, unresolved_probability(6, 12, 1, 20, 2));
    let n = 160;
    let runs = channels(n, 61, |r| Run::new(&layout, r).rounds(&layout, r));
    let count = |f: fn(&Rounds) -> bool| runs.iter().filter(|x| f(x)).count() as u64;
    let clean = assert_binomial(
        "collision-free main rounds",
        count(|x| x.main),
        n,
        layout.p_c,
    );
    let unresolved = assert_binomial(
        "channels with a claim that never got through",
        count(|x| x.unresolved),
        n,
        miss.p_unresolved,
    );
    eprintln!(
        "{n} channels: collision-free main round {clean:.4} (p_c {:.4}), unresolved \
         {unresolved:.4} (model {:.4})",
        layout.p_c, miss.p_unresolved
    );
}

/// (b) The case-study dimensioning (U = 9, B = 165, R = 3 rounds of B_r = 20, K = 2):
/// `p_miss` < 1e-3, and in every channel every DER's claim gets through and every DER ends
/// with the same complete view (all nine claims, the links), collisions included.
#[test]
fn the_case_study_channel_misses_nobody() {
    let layout = dimension_resilient(&ResilientParams::CASE_STUDY).unwrap();
    let p_miss = layout.miss().p_miss;
    assert!(p_miss < 1e-3, "{p_miss}");
    let roster: Vec<(u32, f64)> = (1..=9u8)
        .map(|id| (id.into(), claim(id).capacity.watts()))
        .collect();
    let edges: Vec<(u32, u32)> = (1..9).map(|a| (a, a + 1)).collect();
    let n = 24;
    let runs = channels(n, 62, |r| Run::new(&layout, r).views(r));
    for (i, views) in runs.iter().enumerate() {
        for v in views {
            assert!(v.heard && v.complete, "channel {i}: {v:?}");
            assert_eq!((&v.roster, &v.edges), (&roster, &edges), "channel {i}");
            assert_eq!(v, &views[0], "channel {i}");
        }
    }
    // Some channels collided in the main round and went through a recovery round.
    let collided = runs.iter().filter(|v| v[0].collided > 0).count();
    assert!(collided > 0);
    eprintln!("{n} channels, {collided} with a collision: no miss (p_miss {p_miss:.2e})");
}
