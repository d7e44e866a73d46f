//! Monte Carlo of the resilient channel's PHY and MAC ([`ResilientChannel`]) on the ideal bus:
//! T^pc = 1e-4 s, a^pt = 0.5 V, every transmitter at the weakest amplitude the channel is
//! dimensioned for.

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
    FrameNoise, ResilientLayout, ResilientParams, dimension_resilient, frame_loss,
};
use sdmg_agent::powertalk::rx::MIDPOINT_CEILING;

use common::V0;
use sdmg_agent::time::{Instant, Span};

/// The channel must be over this long after its start (T^tc − T^d of the case study).
const DEADLINE: Span = Span::from_nanos(10_000_000_000);

/// The instant of sample `k`, `k·T^pc`.
fn sample(k: u64) -> Instant {
    Instant::ZERO + Span::from_secs(TPC) * k
}

/// DER `id`'s claim: capacities 1250 W, 1500 W, …, 17 kW.
fn claim(id: u8) -> Claim {
    Claim::new(id.into(), 1000.0 + 250.0 * f64::from(id)).unwrap()
}

/// Wireless links between consecutive ids.
fn linked(a: u8, b: u8) -> bool {
    a.abs_diff(b) == 1
}

/// One channel of `layout.ders` DERs (ids 1..=U) on the bus, each with its own noise of
/// `sigma`, every transmitter at `a_min` (gain `a_min/a^pt`).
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
    fn new(layout: &ResilientLayout, phy: PhyParams, sigma: f64, r: &mut ChaCha8Rng) -> Run {
        let u = layout.ders;
        let gain = layout.weakest / phy.amplitude;
        let mut bus = Bus::new(V0, vec![gain; u], phy.guard, sigma);
        let phy = phy.timing();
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

    /// Runs the main round: for every DER, the claims it missed.
    fn main_round(mut self, layout: &ResilientLayout, r: &mut ChaCha8Rng) -> Vec<usize> {
        // The main round ends at T^c, closed by the first sample from then on.
        let end = self.start + Span::from_secs(layout.t_main) + Span::from_secs(TPC);
        while sample(self.k) <= end {
            self.step(r);
        }
        self.channels
            .iter()
            .map(|c| {
                let got = c.intervals().iter().filter_map(|b| b.result.ok());
                self.claims.len() - got.filter(|g| self.claims.contains(g)).count()
            })
            .collect()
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

/// (a) The PHY and MAC against the model of [`ResilientLayout::miss`] at U = 64: the main
/// round's slots (no contention), 2 ms symbols, V_max = 16 (a_min = 25 mV), and σ = 16.5 mV
/// so that losses are frequent enough to count (p_f ≈ 1.9e-4 per claim and receiver; about
/// 54 % of the channels have one). The measured rate of lost (receiver, claim) pairs must
/// match `p_frame` and that of channels with a loss `p_main` (binomial, 5 sd).
#[test]
fn main_round_losses_match_the_frame_model_at_64_ders() {
    let phy = PhyParams {
        symbol: 0.002,
        guard: 0.0005,
        ..PhyParams::PAPER
    };
    let sigma = 0.0165;
    let layout = dimension_resilient(&ResilientParams {
        ders: 64,
        phy,
        noise: sigma,
        ..ResilientParams::CASE_STUDY
    })
    .unwrap();
    assert_eq!((layout.sources, layout.symbol_samples), (16, 15));
    let miss = layout.miss();
    // The model with the claims' own symbols: each claim's payload has its own count of 1s.
    let p_frame = (1..=64u8)
        .map(|id| {
            let ones = claim(id)
                .encode_in_slot()
                .iter()
                .skip(2)
                .filter(|&b| b)
                .count();
            let noise = FrameNoise {
                amplitude: layout.weakest,
                sigma: sigma / (layout.symbol_samples as f64).sqrt(),
                threshold: layout.threshold,
                band: COLLISION_BAND,
                ceiling: MIDPOINT_CEILING,
            };
            frame_loss(noise, ones, 20 - ones)
        })
        .sum::<f64>()
        / 64.0;
    assert!(
        (p_frame / miss.p_frame - 1.0).abs() < 0.5,
        "{p_frame} {miss:?}"
    );
    let p_main = 1.0 - (1.0 - p_frame).powi(64 * 64);
    let n = 100;
    let runs = channels(n, 61, |r| {
        Run::new(&layout, phy, sigma, r).main_round(&layout, r)
    });
    let lost: u64 = runs.iter().flatten().map(|&m| m as u64).sum();
    let pairs = assert_binomial("lost (receiver, claim) pairs", lost, n * 64 * 64, p_frame);
    let some = runs.iter().filter(|m| m.iter().any(|&k| k > 0)).count() as u64;
    let channels_with_a_loss = assert_binomial("channels with a loss", some, n, p_main);
    eprintln!(
        "{n} channels of 64 DERs: lost pairs {pairs:.2e} (model {p_frame:.2e}), channels with \
         a loss {channels_with_a_loss:.3} (model {p_main:.3})"
    );
}

/// (b) The case-study dimensioning (U = 9 claim slots, R = 3 rounds of B_r = 20, K = 2) with
/// Table II's noise, σ = 0.01 V: `p_miss` < 1e-3, and in every channel every DER's claim gets
/// through and every DER ends with the same complete view (all nine claims, the links).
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
    let runs = channels(n, 62, |r| {
        Run::new(&layout, PhyParams::PAPER, 0.01, r).views(r)
    });
    for (i, views) in runs.iter().enumerate() {
        for v in views {
            assert!(v.heard && v.complete, "channel {i}: {v:?}");
            assert_eq!((&v.roster, &v.edges), (&roster, &edges), "channel {i}");
            assert_eq!(v, &views[0], "channel {i}");
        }
    }
    eprintln!("{n} channels: no miss (p_miss {p_miss:.2e})");
}
