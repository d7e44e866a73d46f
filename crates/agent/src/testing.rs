//! Shared test fixtures of the unit tests: those of the integration tests
//! (`tests/common/mod.rs`: seeded random streams, Gaussian noise, binomial checks, the ideal
//! bus, the case study's DERs), a microgrid of [`Dvsss`] instances on that bus, and
//! [`OneBus`]: whole agents on one ideal DC bus. Both run on the hosts' driver,
//! [`crate::host::Pair`].

use std::collections::VecDeque;

use crate::dvsss::{Dvsss, DvsssConfig, InForce, Outcome, Step};
use crate::host::{Endpoint, Pair, Plant};
use crate::time::{Instant, Span};
use crate::{Agent, Input, Output};

#[path = "../tests/common/mod.rs"]
mod common;
pub(crate) use common::{Bus, CASE_CAPACITIES, CASE_LINKS, Normal, TPC, V0, assert_binomial, rng};

/// DER `der` (index) sees a flat bus (no deviation of anyone, noise and offset kept) in
/// `[from, to)` [s].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Blind {
    pub der: usize,
    pub from: f64,
    pub to: f64,
}

/// DERs running [`Dvsss`] on the ideal [`Bus`], with wireless hellos between neighbours.
/// Period `k` starts at `k·period`; every field is public so a test states only what it
/// changes ([`Microgrid::new`] sets the rest).
#[derive(Clone, Debug)]
pub(crate) struct Microgrid {
    pub config: DvsssConfig,
    /// (id, P_{u,M} [W]), one per DER, the same every period.
    pub ders: Vec<(u32, f64)>,
    /// Wireless links (id pairs): every hello reaches the other end.
    pub links: Vec<(u32, u32)>,
    /// V at commissioning, given to [`Dvsss::new`] with U = the DERs.
    pub vscs: usize,
    /// The DERs in VSC mode in the first period (for the mode kept in doubt); `None`: every
    /// DER. Later periods take the modes the DERs decided.
    pub vsc_ids: Option<Vec<u32>>,
    /// `a_eff/a^pt` of each DER's deviation, fixed (e.g. one on its current limit sends weaker
    /// symbols); `None`: `1/V` for every DER, `V` the DERs in VSC mode when the period starts
    /// (the commissioning [`Microgrid::vscs`], then the modes the DERs took).
    pub gains: Option<Vec<f64>>,
    /// σ, rms noise of every DER's own measurement [V].
    pub sigma: f64,
    pub blind: Vec<Blind>,
    /// (at [s], level [V]): from `at` on the bus sits `level` off [`V0`] (a load step),
    /// through the bus lag; the last step reached wins.
    pub steps: Vec<(f64, f64)>,
    /// T^tc [s].
    pub period: f64,
    pub seed: u64,
    /// (DER index, its compromised firmware's claims) ([`Dvsss::compromise`]).
    pub lies: Vec<(usize, crate::dvsss::claims::Lie)>,
    /// (DER index, id): the DER has flagged that one before the first period
    /// ([`Dvsss::distrust`]).
    pub distrusts: Vec<(usize, u32)>,
}

impl Microgrid {
    /// No links, V = 1, gains `1/V`, no noise, blindness or step, seed 1.
    pub(crate) fn new(config: DvsssConfig, ders: Vec<(u32, f64)>, period: f64) -> Microgrid {
        Microgrid {
            config,
            ders,
            links: Vec::new(),
            vscs: 1,
            vsc_ids: None,
            gains: None,
            sigma: 0.0,
            blind: Vec::new(),
            steps: Vec::new(),
            period,
            seed: 1,
            lies: Vec::new(),
            distrusts: Vec::new(),
        }
    }

    /// One period with the DERs' back-off `draws`: each DER's outcome, in DER order.
    pub(crate) fn run(&self, draws: &[f64]) -> Vec<Outcome> {
        self.run_periods(&[draws.to_vec()]).remove(0)
    }

    /// Period `k` with the draws `draws[k]`: each period's outcomes, in DER order.
    pub(crate) fn run_periods(&self, draws: &[Vec<f64>]) -> Vec<Vec<Outcome>> {
        let n = self.ders.len();
        let mut ders: Vec<Der> = self
            .ders
            .iter()
            .map(|&(id, _)| Der {
                id,
                dvsss: Dvsss::new(self.config.clone(), id, n, self.vscs).unwrap(),
                queue: VecDeque::new(),
            })
            .collect();
        for (u, lie) in &self.lies {
            ders[*u].dvsss.compromise(Some(lie.clone()));
        }
        for &(u, id) in &self.distrusts {
            ders[u].dvsss.distrust(id);
        }
        let guard = self.config.phy.guard;
        let plant = Ideal {
            grid: self,
            // One input more than the DERs: the bus offset of the load steps, gain 1.
            bus: Bus::new(V0, vec![1.0; n + 1], guard, self.sigma),
            rng: rng(self.seed),
            done: vec![false; n],
        };
        let mut pair = Pair::new(ders, plant, Span::period(TPC));
        let mut vscs = self.vscs;
        let mut periods: Vec<Vec<Outcome>> = Vec::with_capacity(draws.len());
        for (k, draws) in draws.iter().enumerate() {
            assert_eq!(draws.len(), n, "one draw per DER");
            let mut gains = match &self.gains {
                Some(g) => g.clone(),
                None => vec![1.0 / vscs.max(1) as f64; n],
            };
            gains.push(1.0);
            pair.plant.bus.set_gains(gains);
            let start = Instant::from_secs(k as f64 * self.period);
            for (u, (d, (&(id, capacity), &draw))) in pair
                .endpoints
                .iter_mut()
                .zip(self.ders.iter().zip(draws))
                .enumerate()
            {
                d.dvsss.start_period(start, k as u64, capacity, draw);
                let vsc = |alpha, vsc_count| InForce::Vsc { alpha, vsc_count };
                d.dvsss
                    .set_role_in_force(Some(match (periods.last(), &self.vsc_ids) {
                        (Some(last), _) if last[u].vsc => vsc(last[u].alpha, last[u].vsc_count),
                        (Some(_), _) => InForce::Csc,
                        (None, Some(v)) if !v.contains(&id) => InForce::Csc,
                        (None, Some(v)) => vsc(1.0 / v.len() as f64, v.len()),
                        (None, None) => vsc(1.0 / n as f64, n),
                    }));
            }
            pair.plant.done = vec![false; n];
            pair.now = start;
            let end = start + Span::from_secs(self.period);
            while pair.plant.done.iter().any(|d| !d) {
                assert!(
                    pair.now < end,
                    "period {k}: the channel did not end within the period"
                );
                pair.step();
            }
            let outcomes: Vec<Outcome> = pair
                .endpoints
                .iter()
                .map(|d| d.dvsss.outcome().expect("every DER decided").clone())
                .collect();
            vscs = outcomes.iter().filter(|o| o.vsc).count();
            periods.push(outcomes);
        }
        periods
    }
}

/// One DER of a [`Microgrid`] as an [`Endpoint`]: its input is its measured voltage [V], its
/// packets are its hello beacons (the sender's id).
struct Der {
    id: u32,
    dvsss: Dvsss,
    queue: VecDeque<DerOutput>,
}

#[derive(Debug)]
enum DerOutput {
    Hello(u32),
    /// The power-talk channel ended with a decision.
    Done,
}

impl Der {
    /// Queues what the timeline's step at `now` gives: the decision, then a hello if due.
    fn after(&mut self, now: Instant, step: Step) {
        if step == Step::Done {
            self.queue.push_back(DerOutput::Done);
        }
        if self.dvsss.poll_hello(now) {
            self.queue.push_back(DerOutput::Hello(self.id));
        }
    }
}

impl Endpoint for Der {
    type Input<'a> = f64;
    type Output = DerOutput;
    type Packet = u32;

    fn handle(&mut self, now: Instant, v: f64) {
        let step = self.dvsss.handle_sample(now, v);
        self.after(now, step);
    }

    fn poll_timeout(&self) -> Option<Instant> {
        self.dvsss.deadline()
    }

    fn handle_timeout(&mut self, now: Instant) {
        let step = self.dvsss.handle_timeout(now);
        self.after(now, step);
    }

    fn poll(&mut self) -> Option<DerOutput> {
        self.queue.pop_front()
    }

    fn transmit(out: DerOutput) -> Result<u32, DerOutput> {
        match out {
            DerOutput::Hello(id) => Ok(id),
            other => Err(other),
        }
    }

    fn receive(&mut self, now: Instant, from: &u32) {
        self.dvsss.handle_hello(now, *from);
    }
}

/// The ideal bus of a [`Microgrid`] as its DERs' [`Plant`]: each DER measures it with its
/// noise (or a flat bus while blind), hellos cross the microgrid's links, and the bus follows
/// the DERs' deviations and the load steps through its lag.
struct Ideal<'a> {
    grid: &'a Microgrid,
    bus: Bus,
    rng: rand_chacha::ChaCha8Rng,
    /// Which DERs decided in the running period.
    done: Vec<bool>,
}

impl Plant<Der> for Ideal<'_> {
    fn sample(&mut self, u: usize, now: Instant) -> f64 {
        let blind = self.grid.blind.iter().any(|b| {
            b.der == u && Instant::from_secs(b.from) <= now && now < Instant::from_secs(b.to)
        });
        let v = if blind {
            V0 + self.bus.y[self.grid.ders.len()]
        } else {
            self.bus.clean()
        };
        v + self.bus.noise(&mut self.rng)
    }

    fn output(&mut self, u: usize, _: Instant, out: DerOutput) {
        if let DerOutput::Done = out {
            self.done[u] = true;
        }
    }

    fn reaches(&self, from: usize, to: usize) -> bool {
        let (a, b) = (self.grid.ders[from].0, self.grid.ders[to].0);
        self.grid.links.contains(&(a.min(b), a.max(b)))
    }

    fn advance(&mut self, ders: &[Der], now: Instant, _: Span) {
        let offset = self
            .grid
            .steps
            .iter()
            .filter(|(at, _)| Instant::from_secs(*at) <= now)
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .map_or(0.0, |s| s.1);
        let deviations = ders.iter().map(|d| d.dvsss.deviation(now));
        self.bus.step(deviations.chain([offset]));
    }
}

#[test]
fn normal_sampler_moments() {
    let mut r = rng(99);
    let mut n = Normal::new();
    let m = 200_000;
    let xs: Vec<f64> = (0..m).map(|_| n.sample(&mut r)).collect();
    let mean = xs.iter().sum::<f64>() / m as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / m as f64;
    // sd of the mean 1/√m; of the variance √(2/m).
    assert!(mean.abs() < 5.0 / (m as f64).sqrt(), "{mean}");
    assert!((var - 1.0).abs() < 5.0 * (2.0 / m as f64).sqrt(), "{var}");
    let tail = xs.iter().filter(|&&x| x > 2.0).count() as u64;
    assert_binomial(
        "P(Z > 2)",
        tail,
        m as u64,
        crate::powertalk::phy::q_function(2.0),
    );
}

/// One ideal DC bus under agents, the [`Plant`] of a [`Pair`] ([`one_bus`]): each converter
/// injects exactly its command, the bus is `C·dv/dt = Σ i_u − v/R` (advanced exactly, an RC
/// relaxation under the held currents), and every packet reaches every other agent at the
/// sample it is sent (no loss, no range).
pub(crate) struct OneBus {
    /// v [V], the bus voltage.
    pub(crate) v: f64,
    /// u_j [A], each converter's current (its last command).
    pub(crate) currents: Vec<f64>,
    /// C [F] of the bus.
    capacitance: f64,
    /// R [Ω] of the load.
    pub(crate) resistance: f64,
    /// Every output but the commands and packets, with its instant and the agent's index.
    pub(crate) events: Vec<(Instant, usize, Output)>,
}

impl Plant<Agent> for OneBus {
    fn sample(&mut self, u: usize, _: Instant) -> Input<'static> {
        Input::Sample {
            v: self.v,
            i: self.currents[u],
        }
    }

    fn output(&mut self, u: usize, at: Instant, out: Output) {
        match out {
            Output::Command(i) => self.currents[u] = i,
            other => self.events.push((at, u, other)),
        }
    }

    fn advance(&mut self, _: &[Agent], _: Instant, h: Span) {
        let target = self.currents.iter().sum::<f64>() * self.resistance;
        let decay = (-h.secs() / (self.resistance * self.capacitance)).exp();
        self.v = target + (self.v - target) * decay;
    }
}

/// `agents` on a [`OneBus`] of `capacitance` [F] and a load of `resistance` [Ω], at `v` [V]
/// with no current, sampled every `primary_period` [s].
pub(crate) fn one_bus(
    agents: Vec<Agent>,
    capacitance: f64,
    resistance: f64,
    v: f64,
    primary_period: f64,
) -> Pair<Agent, OneBus> {
    let bus = OneBus {
        v,
        currents: vec![0.0; agents.len()],
        capacitance,
        resistance,
        events: Vec::new(),
    };
    Pair::new(agents, bus, Span::period(primary_period))
}

/// The controller parameters of Table II for DER `id` (T^pc = 1e-4 s, T^sc = 1e-2 s), with or
/// without the secondary control.
pub(crate) fn agent_config(id: u32, secondary: bool) -> crate::AgentConfig {
    crate::AgentConfig {
        id,
        v_ref: 380.0,
        droop: 0.385,
        primary: crate::primary::PrimaryGains {
            period: TPC,
            ..crate::primary::PrimaryGains::TABLE_II
        },
        secondary: secondary.then_some(crate::secondary::SecondaryGains {
            kp_v: 0.1,
            ki_v: 20.0,
            kp_i: 0.1,
            ki_i: 20.0,
            period: 1e-2,
            limit: 20.0,
            form: crate::secondary::SecondaryForm::Consistent,
            trim: 0,
            plausibility: 0.0,
        }),
        fixed: None,
        dvsss: None,
    }
}

/// `config` with the DVSSS of [`dvsss_config`], commissioned with U = 4 and V = 2.
pub(crate) fn with_dvsss(config: crate::AgentConfig) -> crate::AgentConfig {
    crate::AgentConfig {
        dvsss: Some(crate::Commissioning {
            config: std::sync::Arc::new(dvsss_config()),
            ders: 4,
            vsc_count: 2,
        }),
        ..config
    }
}

/// A voltage source of `capacity` [W] with share α = `alpha` among `n`.
pub(crate) fn vsc_role(capacity: f64, alpha: f64, n: usize) -> crate::Role {
    crate::Role {
        mode: crate::Mode::Vsc,
        capacity,
        alpha,
        vsc_count: n,
    }
}

/// A current source of `capacity` [W].
pub(crate) fn csc_role(capacity: f64) -> crate::Role {
    crate::Role {
        mode: crate::Mode::Csc,
        capacity,
        alpha: 0.0,
        vsc_count: 0,
    }
}

/// One agent sampled every T^pc at the measurements a test chooses, through its contract
/// ([`crate::host::drive`]): sample `n` at `n·T^pc`, every output collected.
pub(crate) struct Probe {
    pub(crate) agent: crate::Agent,
    /// The next sample's index.
    pub(crate) n: u64,
    period: u64,
}

impl Probe {
    /// `config` starting at t = 0 in `role`.
    pub(crate) fn new(config: crate::AgentConfig, role: crate::Role) -> Probe {
        let period = crate::time::period(config.primary.period).as_nanos() as u64;
        Probe {
            agent: crate::Agent::new(config, role, Instant::ZERO).expect("a valid test agent"),
            n: 0,
            period,
        }
    }

    /// The time of the next sample.
    pub(crate) fn now(&self) -> Instant {
        Instant::from_nanos(self.n * self.period)
    }

    /// The next sample at output voltage `v` [V] and current `i` [A]: every output it gave,
    /// in order.
    pub(crate) fn sample(&mut self, v: f64, i: f64) -> Vec<crate::Output> {
        let mut outputs = Vec::new();
        let (now, sample) = (self.now(), Input::Sample { v, i });
        crate::host::drive(&mut self.agent, now, sample, |_, out| outputs.push(out));
        self.n += 1;
        outputs
    }

    /// Another input, at the time of the next sample.
    pub(crate) fn input(&mut self, input: crate::Input<'_>) {
        self.agent.handle(self.now(), input);
    }
}

impl std::ops::Deref for Probe {
    type Target = crate::Agent;

    fn deref(&self) -> &crate::Agent {
        &self.agent
    }
}

/// The one command among a sample's outputs.
pub(crate) fn command(outputs: &[crate::Output]) -> f64 {
    let commands: Vec<f64> = outputs
        .iter()
        .filter_map(|o| match o {
            crate::Output::Command(i) => Some(*i),
            _ => None,
        })
        .collect();
    assert_eq!(commands.len(), 1, "one command per sample: {outputs:?}");
    commands[0]
}

/// The packets among a sample's outputs.
pub(crate) fn transmits(outputs: &[crate::Output]) -> Vec<&crate::Packet> {
    outputs
        .iter()
        .filter_map(|o| match o {
            crate::Output::Transmit(p) => Some(p),
            _ => None,
        })
        .collect()
}

/// DVSSS on a fast timeline for tests: discovery 50 ms with hellos every 10 ms and a 50 ms
/// neighbour timeout, Table II's power talk, a 5 ± 0.5 kW demand, the paper's protocol.
pub(crate) fn dvsss_config() -> DvsssConfig {
    DvsssConfig {
        discovery: 0.05,
        hello_period: 0.01,
        neighbour_timeout: 0.05,
        phy: crate::powertalk::phy::PhyParams::PAPER,
        slot: 0.003,
        target_pc: 0.8,
        settle: 0.01,
        baseline: 0.02,
        demand: crate::selection::Demand {
            mean: 5000.0,
            std: 500.0,
        },
        p_abs: 0.01,
        fixed: Vec::new(),
        protocol: crate::dvsss::Protocol::Paper,
        robust: false,
        claims: Default::default(),
    }
}
