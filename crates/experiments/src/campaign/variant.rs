//! The variants of a campaign: what run `i` changes in the scenario, drawn from its own stream
//! `stream(seed, Purpose::Campaign, i)`, so variant `i` is a function of the scenario text,
//! the seed and `i` alone.
//!
//! The draws, in this order (the order is part of the definition; a test re-derives it), with
//! `D` the duration, `P` its number of tertiary periods and `ρ` the wireless range:
//! 1. the run seed `next_u64() >> 1` (below 2⁶³, so it can be written as a scenario `seed`);
//! 2. the packet loss `random_range(0.0..=0.5)`;
//! 3. the jammer: centre `x` then `y`, each `random_range` over the bounding box of every
//!    DER's position grown by `ρ` on each side; radius `random_range(0.2ρ..=0.8ρ)`; start
//!    `random_range(0.0..=D/2)`; it never stops;
//! 4. if the scenario has loads: the number of load steps `K = random_range(P..=3P)`, then per
//!    step its time `random_range(0.0..D)`, its load `random_range(0..L)` (uniform among the
//!    `L` loads) and its power `random_range(0.75·P_l..=1.25·P_l)`, `P_l` the load's `power`
//!    in the scenario; the steps are then sorted by time (stably);
//! 5. unless trips are off: `u = random::<f64>()`; when `u < 0.3` and some DER may trip, the
//!    DER `random_range(0..n)` among the `n` that may, the time `random_range(0.0..D)`, then
//!    `random::<f64>() < 0.5` decides a rejoin at `random_range(at..D)`.
//!
//! A DER may trip if it is online at t = 0 and has no `trip` or `join` event of its own in
//! the scenario (so the added events are valid), and some other such DER has a mode other
//! than `csc` (so the trip never takes the last DER, nor the last possible voltage source,
//! off the grid).

use crate::draw::Area;
use rand::{Rng, RngCore};
use sdmg_sim::rng::{Purpose, stream};
use sdmg_sim::scenario::{Event, EventKind, Mode, Policy, Scenario};

/// Largest packet-loss probability drawn.
pub const MAX_LOSS: f64 = 0.5;
/// The jammer's radius is drawn in `[RADIUS.0·ρ, RADIUS.1·ρ]`.
pub const RADIUS: (f64, f64) = (0.2, 0.8);
/// Load steps per tertiary period: `K` is drawn in `[STEPS.0·P, STEPS.1·P]`.
pub const STEPS: (u64, u64) = (1, 3);
/// A load step goes to a power within this fraction of the load's nominal power.
pub const LOAD_SPREAD: f64 = 0.25;
/// Probability that a DER trips in a run.
pub const P_TRIP: f64 = 0.3;
/// Probability that a tripped DER rejoins.
pub const P_REJOIN: f64 = 0.5;

/// What the variants are drawn from: the scenario's geometry, loads and DERs.
#[derive(Clone, Debug)]
pub struct Space {
    /// The box the jammer's centre is drawn in [m]: the DERs' bounding box grown by ρ.
    pub area: Area,
    /// ρ [m]
    range: f64,
    /// Each load's id and nominal power P_l [W].
    loads: Vec<(String, f64)>,
    /// The DERs that may trip: (index into `scenario.ders`, id).
    trippable: Vec<(usize, u32)>,
    /// D [s]
    duration: f64,
    /// P, tertiary periods of the duration.
    periods: u64,
    /// Whether trips are drawn.
    trips: bool,
}

/// The jammer of a variant: a disk that blocks every packet from `start` to the run's end.
#[derive(Clone, Debug, PartialEq)]
pub struct Jam {
    /// Centre [m]
    pub center: [f64; 2],
    /// Radius [m]
    pub radius: f64,
    /// Start time [s]
    pub start: f64,
}

/// A step of one load's power.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadStep {
    /// Time [s]
    pub at: f64,
    /// The load's id.
    pub load: String,
    /// New power P_l at v_ref [W]
    pub power: f64,
    /// Index into `scenario.loads`.
    slot: usize,
}

/// A DER that trips, and perhaps rejoins.
#[derive(Clone, Debug, PartialEq)]
pub struct Trip {
    /// The DER's id.
    pub der: u32,
    /// Trip time [s]
    pub at: f64,
    /// Rejoin (`join` event) time [s], if it rejoins.
    pub rejoin: Option<f64>,
    /// Index into `scenario.ders`.
    slot: usize,
}

/// What run `index` changes in the scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// i, the run.
    pub index: u64,
    /// Seed of every random stream of the run (capacities, noise, losses, back-off), the same
    /// for both policies.
    pub seed: u64,
    /// Wireless packet-loss probability.
    pub loss: f64,
    /// The jammer, which replaces the scenario's own.
    pub jammer: Jam,
    /// The load steps, by time, added to the scenario's events.
    pub load_steps: Vec<LoadStep>,
    /// The trip, if any.
    pub trip: Option<Trip>,
}

impl Space {
    /// The space of the variants of `scenario` over `periods` tertiary periods.
    pub fn new(scenario: &Scenario, periods: u64, trips: bool) -> Space {
        let range = scenario.wireless.range;
        let box_ = Area::around(&scenario.positions());
        let area = Area {
            x: [box_.x[0] - range, box_.x[1] + range],
            y: [box_.y[0] - range, box_.y[1] + range],
        };
        let has_own_events = |u: usize| {
            scenario.events.iter().any(|e| match e.kind {
                EventKind::Trip { der } | EventKind::Join { der } => der == u,
                _ => false,
            })
        };
        let steady: Vec<usize> = (0..scenario.ders.len())
            .filter(|&u| scenario.ders[u].online && !has_own_events(u))
            .collect();
        let trippable = steady
            .iter()
            .filter(|&&u| {
                steady
                    .iter()
                    .any(|&v| v != u && scenario.ders[v].mode != Mode::Csc)
            })
            .map(|&u| (u, scenario.ders[u].id))
            .collect();
        Space {
            area,
            range,
            loads: scenario
                .loads
                .iter()
                .map(|l| (l.id.clone(), l.power))
                .collect(),
            trippable,
            duration: periods as f64 * scenario.control.tertiary_period,
            periods,
            trips,
        }
    }

    /// The DER ids that may trip, ascending.
    pub fn trippable(&self) -> Vec<u32> {
        self.trippable.iter().map(|&(_, id)| id).collect()
    }

    /// Variant `index` under `seed`.
    pub fn draw(&self, seed: u64, index: u64) -> Variant {
        let mut rng = stream(seed, Purpose::Campaign, index);
        let d = self.duration;
        let run_seed = rng.next_u64() >> 1;
        let loss = rng.random_range(0.0..=MAX_LOSS);
        let x = rng.random_range(self.area.x[0]..=self.area.x[1]);
        let y = rng.random_range(self.area.y[0]..=self.area.y[1]);
        let radius = rng.random_range(RADIUS.0 * self.range..=RADIUS.1 * self.range);
        let start = rng.random_range(0.0..=d / 2.0);
        let mut load_steps = Vec::new();
        if !self.loads.is_empty() {
            let k = rng.random_range(STEPS.0 * self.periods..=STEPS.1 * self.periods);
            for _ in 0..k {
                let at = rng.random_range(0.0..d);
                let slot = rng.random_range(0..self.loads.len());
                let (id, nominal) = &self.loads[slot];
                let power =
                    rng.random_range((1.0 - LOAD_SPREAD) * nominal..=(1.0 + LOAD_SPREAD) * nominal);
                load_steps.push(LoadStep {
                    at,
                    load: id.clone(),
                    power,
                    slot,
                });
            }
            load_steps.sort_by(|a, b| a.at.total_cmp(&b.at));
        }
        let mut trip = None;
        if self.trips && rng.random::<f64>() < P_TRIP && !self.trippable.is_empty() {
            let (slot, der) = self.trippable[rng.random_range(0..self.trippable.len())];
            let at = rng.random_range(0.0..d);
            let rejoin = (rng.random::<f64>() < P_REJOIN).then(|| rng.random_range(at..d));
            trip = Some(Trip {
                der,
                at,
                rejoin,
                slot,
            });
        }
        Variant {
            index,
            seed: run_seed,
            loss,
            jammer: Jam {
                center: [x, y],
                radius,
                start,
            },
            load_steps,
            trip,
        }
    }
}

impl Variant {
    /// The scenario of this variant (of `base`, which it was drawn for) under `policy`:
    /// the run seed, the loss, the duration, the jammer instead of the scenario's own, and the
    /// load steps and trip added to the scenario's other events.
    pub fn scenario(&self, base: &Scenario, policy: Policy, duration: f64) -> Scenario {
        let mut s = base.clone();
        s.seed = self.seed;
        s.wireless.loss = self.loss;
        s.run.duration = duration;
        s.selection.policy = policy;
        s.events.retain(|e| !e.kind.is_jam());
        s.events.push(Event {
            at: self.jammer.start,
            kind: EventKind::jam(self.jammer.center, self.jammer.radius, None),
        });
        for step in &self.load_steps {
            s.events.push(Event {
                at: step.at,
                kind: EventKind::Load {
                    load: step.slot,
                    power: step.power,
                },
            });
        }
        if let Some(t) = &self.trip {
            s.events.push(Event {
                at: t.at,
                kind: EventKind::Trip { der: t.slot },
            });
            if let Some(at) = t.rejoin {
                s.events.push(Event {
                    at,
                    kind: EventKind::Join { der: t.slot },
                });
            }
        }
        s
    }
}
