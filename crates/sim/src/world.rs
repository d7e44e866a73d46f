//! The co-simulation loop: the grid in time, one sans-IO agent per DER, the wireless data
//! plane, events, and the tertiary level (capacities, selection, roles) at every `T^tc`.
//!
//! One primary period `T^pc` is one integration step `h`. At step `n` (time `t = n·h`):
//! 1. scenario events due at `t` (load steps, jammers, trips, joins);
//! 2. at a tertiary boundary: close the previous period's metrics, draw the capacities, choose
//!    the VSC set and assign every agent its role;
//! 3. every online agent samples its bus voltage and its own current and returns its command;
//!    packets it emits go through the wireless channel to its neighbours' inboxes (they are
//!    used in the next secondary period);
//! 4. a row of the time series every `record_every`;
//! 5. the grid advances by `h` with the commands held (zero-order hold).

use crate::attack::Jammer;
use crate::channel::Channel;
use crate::dvsss;
use crate::generation::capacities;
use crate::metrics::{alphas, ideal_currents, j_sc};
use crate::network;
use crate::noise::Noise;
use crate::recorder::Recorder;
use crate::rng::{Purpose, stream};
use crate::scenario::{EventKind, Mode as ScenarioMode, Policy, Scenario};
use crate::selection::problem;
use crate::summary::{Blackout, Decision, Final, OrderedMap, Period, Summary};
use rand::Rng;
use sdmg_agent::dvsss::{Dvsss, Outcome};
use sdmg_agent::secondary::SecondaryGains;
use sdmg_agent::selection::{j_cq, select};
use sdmg_agent::{Agent, AgentConfig, Mode, Packet, Role};
use sdmg_grid::{GridError, TerminalModel, Transient, dc_operating_point};
use std::io::Write;

/// Bus voltages beyond this multiple of v_ref stop a run as diverged.
pub const DIVERGED: f64 = 10.0;

/// Options of a run that are not part of the scenario.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Interval between rows of the time series [s]; rounded to a whole number of steps.
    pub record_every: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options { record_every: 1e-3 }
    }
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario cannot be simulated (detected before the first step).
    #[error("{0}")]
    Setup(String),
    /// The state became non-finite or physically implausible (beyond ±[`DIVERGED`]·v_ref);
    /// the data up to then has been written.
    #[error("numerical blow-up at t = {time} s: {detail}")]
    Diverged { time: f64, detail: String },
    /// Writing the time series failed.
    #[error("cannot write the time series: {0}")]
    Io(#[from] std::io::Error),
}

/// Progress of a run, reported about a hundred times.
pub trait Progress {
    fn update(&mut self, done_steps: u64, total_steps: u64);
}

impl<F: FnMut(u64, u64)> Progress for F {
    fn update(&mut self, done: u64, total: u64) {
        self(done, total)
    }
}

/// Where a DER stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Presence {
    Online,
    Offline,
}

struct World<'s> {
    scenario: &'s Scenario,
    grid: Transient,
    agents: Vec<Agent>,
    presence: Vec<Presence>,
    /// u_j, converter currents into the grid [A], by DER.
    injections: Vec<f64>,
    channel: Channel,
    /// Present power of each load at v_ref [W].
    load_power: Vec<f64>,
    /// Capacities P_{u,M} of the running period [W].
    capacity: Vec<f64>,
    /// Scenario events and jammer switch-offs, by time (stable).
    schedule: Vec<(f64, Action)>,
    next_action: usize,
    periods: Vec<Period>,
    outbox: Vec<(usize, Packet)>,
    /// Reused row of mode names for the recorder.
    mode_names: Vec<&'static str>,
    /// The agents select their own roles (DVSSS over power talk).
    dynamic: bool,
    /// The period whose power-talk decisions are still coming in.
    awaiting: Option<u64>,
    /// By DER: it started the awaited period's power-talk channel (it was online at the
    /// period's start) and has not tripped before deciding. The decisions awaited are theirs.
    members: Vec<bool>,
    /// Decisions taken since the last look.
    decisions: usize,
    noise: Noise,
    /// Sum and count of the currents over the averaging window before a period's end.
    current_sum: Vec<f64>,
    averaged: u64,
    /// Intervals with no DER online, the last one open while it lasts.
    blackouts: Vec<Blackout>,
    /// The running period's spare capacity Σ_{online} P_{u,M} − Σ_k P_k [W] from each time
    /// [s] on: one entry at the period's start and one after every event.
    spare: Vec<(f64, f64)>,
}

#[derive(Clone, Debug)]
enum Action {
    Event(EventKind),
    JamOff,
}

/// A run that stopped: why, and the summary of what was completed (none when it failed
/// before the first step).
#[derive(Debug)]
pub struct RunFailure {
    pub error: RunError,
    pub partial: Option<Summary>,
}

impl RunFailure {
    fn before_start(error: RunError) -> Box<Self> {
        Box::new(RunFailure {
            error,
            partial: None,
        })
    }
}

/// Runs `scenario`, streaming the time series to `csv`, and returns the summary. On a
/// numerical blow-up the rows up to then are flushed and the error says when and what; the
/// summary of what was completed is then available through [`run_partial`].
pub fn run<W: Write>(
    scenario: &Scenario,
    options: &Options,
    csv: W,
    progress: &mut dyn Progress,
) -> Result<Summary, RunError> {
    run_partial(scenario, options, csv, progress).map_err(|f| f.error)
}

/// Like [`run`], but a failure during the run comes with the summary up to that point.
pub fn run_partial<W: Write>(
    scenario: &Scenario,
    options: &Options,
    csv: W,
    progress: &mut dyn Progress,
) -> Result<Summary, Box<RunFailure>> {
    let mut world = World::new(scenario).map_err(RunFailure::before_start)?;
    let h = scenario.control.primary_period;
    let total = (scenario.run.duration / h).round() as u64;
    let per_tertiary = scenario.control.primary_per_tertiary().max(1);
    let per_secondary = scenario.control.primary_per_secondary().max(1);
    let record = ((options.record_every / h).round() as u64).max(1);
    let buses: Vec<String> = scenario.grid.buses.iter().map(|b| b.id.clone()).collect();
    let ids: Vec<u32> = scenario.ders.iter().map(|d| d.id).collect();
    let mut recorder =
        Recorder::new(csv, &buses, &ids).map_err(|e| RunFailure::before_start(e.into()))?;
    let report_every = (total / 100).max(1);

    let mut failure = None;
    for n in 0..total {
        let t = n as f64 * h;
        world.apply_due(t);
        if n % per_tertiary == 0 {
            world.tertiary(n / per_tertiary, t);
        }
        world.sample(t);
        // J^sc is taken from the currents of the last secondary period before each period's
        // end (and before the end of the run).
        if n % per_tertiary + per_secondary >= per_tertiary || n + per_secondary >= total {
            world.accumulate_currents();
        }
        if n % record == 0
            && let Err(e) = world.record(&mut recorder, t)
        {
            failure = Some(e.into());
            break;
        }
        if let Err(e) = world.grid.step(&world.injections) {
            failure = Some(diverged(e, t + h));
            break;
        }
        world.track_band();
        if let Some(e) = world.implausible(t + h) {
            failure = Some(e);
            break;
        }
        if n % report_every == 0 {
            progress.update(n, total);
        }
    }
    let end = world.grid.time();
    if failure.is_some() {
        // The unfinished period's V is the one the run stopped with.
        world.record_end_state();
    } else {
        if let Err(e) = world.record(&mut recorder, end) {
            failure = Some(e.into());
        }
        world.close_period();
        progress.update(total, total);
    }
    if let Err(e) = recorder.flush() {
        failure.get_or_insert(e.into());
    }
    let mut summary = world.summary(end);
    match failure {
        None => Ok(summary),
        Some(error) => {
            summary.error = Some(error.to_string());
            Err(Box::new(RunFailure {
                error,
                partial: Some(summary),
            }))
        }
    }
}

fn mode_name(presence: Presence, mode: Mode) -> &'static str {
    match presence {
        Presence::Offline => "off",
        Presence::Online => mode.as_str(),
    }
}

fn diverged(e: GridError, step_end: f64) -> RunError {
    let time = match e {
        GridError::NonFinite { time, .. } => time,
        _ => step_end,
    };
    RunError::Diverged {
        time,
        detail: e.to_string(),
    }
}

impl<'s> World<'s> {
    fn new(scenario: &'s Scenario) -> Result<Self, RunError> {
        let setup = |e: GridError| RunError::Setup(format!("the electrical network: {e}"));
        let net = network::build(scenario).map_err(setup)?;
        let c = &scenario.control;
        let v_ref = scenario.grid.v_ref;
        let secondary = c.secondary.then_some(SecondaryGains {
            kp_v: c.kp_v,
            ki_v: c.ki_v,
            kp_i: c.kp_i,
            ki_i: c.ki_i,
            period: c.secondary_period,
            limit: 0.05 * v_ref,
        });
        let csc = |capacity| Role {
            mode: Mode::Csc,
            capacity,
            alpha: 0.0,
            vsc_count: 0,
        };
        let agents: Vec<Agent> = scenario
            .ders
            .iter()
            .map(|d| {
                let config = AgentConfig {
                    id: d.id,
                    v_ref,
                    droop: d.droop,
                    primary_period: c.primary_period,
                    kp_primary: c.kp_primary,
                    ki_primary: c.ki_primary,
                    current_filter: c.current_filter,
                    secondary,
                    fixed: match d.mode {
                        ScenarioMode::Auto => None,
                        ScenarioMode::Vsc => Some(Mode::Vsc),
                        ScenarioMode::Csc => Some(Mode::Csc),
                    },
                };
                Agent::new(config, csc(d.capacity), 0.0)
            })
            .collect();
        let mut channel = Channel::new(
            scenario.positions(),
            scenario.wireless.range,
            scenario.wireless.loss,
            scenario.seed,
        );
        let mut schedule = Vec::new();
        for e in scenario.events_by_time() {
            if let EventKind::Jam {
                center,
                radius,
                until,
            } = e.kind
            {
                let until = until.unwrap_or(f64::INFINITY);
                channel.add_jammer(Jammer {
                    center,
                    radius,
                    start: e.at,
                    until,
                });
                if until.is_finite() {
                    schedule.push((until, Action::JamOff));
                }
            }
            schedule.push((e.at, Action::Event(e.kind.clone())));
        }
        schedule.sort_by(|a, b| a.0.total_cmp(&b.0));
        channel.refresh(0.0);
        let grid = Transient::new(&net, c.primary_period).map_err(setup)?;
        let dynamic = scenario.selection.policy == Policy::Dynamic;
        if dynamic {
            // The DERs must be able to select some set, and to say so over power talk.
            let (problem, _) = crate::selection::nominal_problem(scenario);
            select(&problem)
                .map_err(|e| RunError::Setup(format!("no voltage-source set is possible: {e}")))?;
            dvsss::check(scenario).map_err(RunError::Setup)?;
        }
        let n = scenario.ders.len();
        let mut agents = agents;
        if dynamic {
            let config = dvsss::config(scenario);
            let online = scenario.ders.iter().filter(|d| d.online).count();
            let initial_vsc = match &scenario.selection.static_set {
                Some(ids) => ids.len(),
                None => scenario
                    .ders
                    .iter()
                    .filter(|d| d.mode != ScenarioMode::Csc)
                    .count(),
            };
            for (agent, d) in agents.iter_mut().zip(&scenario.ders) {
                let dvsss = Dvsss::new(config.clone(), d.id, online, initial_vsc)
                    .map_err(|e| RunError::Setup(format!("DER {}: {e}", d.id)))?;
                agent.enable_dvsss(dvsss);
            }
        }
        Ok(World {
            scenario,
            grid,
            agents,
            presence: scenario
                .ders
                .iter()
                .map(|d| {
                    if d.online {
                        Presence::Online
                    } else {
                        Presence::Offline
                    }
                })
                .collect(),
            injections: vec![0.0; n],
            channel,
            load_power: scenario.loads.iter().map(|l| l.power).collect(),
            capacity: vec![0.0; n],
            schedule,
            next_action: 0,
            periods: Vec::new(),
            outbox: Vec::with_capacity(2 * n),
            mode_names: vec!["csc"; n],
            dynamic,
            awaiting: None,
            members: vec![false; n],
            decisions: 0,
            noise: Noise::new(scenario.seed, n, scenario.powertalk.noise),
            current_sum: vec![0.0; n],
            averaged: 0,
            blackouts: Vec::new(),
            spare: Vec::new(),
        })
    }

    /// A bus voltage beyond ±[`DIVERGED`]·v_ref: the controllers have lost the grid (bad
    /// gains), and what follows would be numbers without physical meaning.
    #[inline]
    fn implausible(&self, t: f64) -> Option<RunError> {
        let limit = DIVERGED * self.scenario.grid.v_ref;
        let v = self.grid.bus_voltages();
        let b = v.iter().position(|x| x.abs() > limit)?;
        Some(RunError::Diverged {
            time: t,
            detail: format!(
                "the voltage of bus \"{}\" reached {} V, beyond ±{DIVERGED} × v_ref",
                self.scenario.grid.buses[b].id, v[b]
            ),
        })
    }

    fn online(&self, u: usize) -> bool {
        self.presence[u] == Presence::Online
    }

    /// Applies every scheduled action due at `t` (within half a step).
    fn apply_due(&mut self, t: f64) {
        let half = 0.5 * self.scenario.control.primary_period;
        while let Some((at, action)) = self.schedule.get(self.next_action) {
            if *at > t + half {
                break;
            }
            let action = action.clone();
            self.next_action += 1;
            let changes_spare = matches!(
                action,
                Action::Event(
                    EventKind::Load { .. } | EventKind::Trip { .. } | EventKind::Join { .. }
                )
            );
            self.apply(t, action);
            if changes_spare {
                self.spare.push((t, self.spare_now()));
            }
        }
    }

    /// The spare capacity [W] in the direction that has less: the VSCs must supply
    /// `L − Σ_{CSC} P_{u,M}` (online DERs, loads at v_ref) within `±Σ_{VSC} P_{u,M}`, so
    /// upwards `Σ_{online} P_{u,M} − L` is left, downwards `L − Σ_{CSC} P_{u,M} + Σ_{VSC}
    /// P_{u,M}` (the CSCs alone exceeding the load leave the VSCs absorbing on their limits).
    fn spare_now(&self) -> f64 {
        let (mut vsc, mut csc) = (0.0, 0.0);
        for u in (0..self.agents.len()).filter(|&u| self.online(u)) {
            match self.agents[u].mode() {
                Mode::Vsc => vsc += self.capacity[u],
                Mode::Csc => csc += self.capacity[u],
            }
        }
        let load: f64 = self.load_power.iter().sum();
        (vsc + csc - load).min(load - csc + vsc)
    }

    /// The least spare capacity [W] over `[start, end]`, from the running period's log.
    fn least_spare(&self, start: f64, end: f64) -> Option<f64> {
        let ends = self
            .spare
            .iter()
            .skip(1)
            .map(|e| e.0)
            .chain([f64::INFINITY]);
        self.spare
            .iter()
            .zip(ends)
            .filter(|&(&(from, _), until)| from <= end && until > start)
            .map(|(&(_, spare), _)| spare)
            .reduce(f64::min)
    }

    fn apply(&mut self, t: f64, action: Action) {
        match action {
            Action::JamOff | Action::Event(EventKind::Jam { .. }) => self.channel.refresh(t),
            Action::Event(EventKind::Load { load, power }) => {
                self.load_power[load] = power;
                let r = network::load_resistance(self.scenario, power);
                // The resistance was validated with the scenario; a failure here would be
                // a bug in the conversion, not bad input.
                self.grid
                    .set_load_resistance(load, r)
                    .expect("validated load resistance");
            }
            Action::Event(EventKind::Trip { der }) => {
                self.presence[der] = Presence::Offline;
                self.injections[der] = 0.0;
                if !self.presence.contains(&Presence::Online) {
                    self.blackouts.push(Blackout {
                        start: t,
                        end: None,
                    });
                }
                // A DER that trips before deciding is no longer awaited; the others may
                // all have decided already.
                if let Some(k) = self.awaiting
                    && self.members[der]
                    && self.agents[der].outcome().is_none_or(|o| o.period != k)
                {
                    self.members[der] = false;
                    self.collect_decisions();
                }
            }
            Action::Event(EventKind::Join { der }) => {
                self.presence[der] = Presence::Online;
                if let Some(b) = self.blackouts.last_mut().filter(|b| b.end.is_none()) {
                    b.end = Some(t);
                }
                // A joiner is a current source until the next selection.
                let role = Role {
                    mode: Mode::Csc,
                    capacity: self.capacity[der],
                    alpha: 0.0,
                    vsc_count: 0,
                };
                self.agents[der].join(t, role);
            }
        }
    }

    /// The tertiary level at the start of period `k`: metrics of the closing period, the
    /// capacities, and the roles: assigned here under the static policy (and for the first
    /// period under the dynamic one), chosen by the agents themselves at the end of the
    /// power-talk channel under the dynamic policy.
    fn tertiary(&mut self, k: u64, t: f64) {
        if k > 0 {
            self.close_period();
        }
        self.capacity = capacities(self.scenario, k);
        if !self.dynamic || k == 0 {
            self.assign_roles(t);
        }
        // Under the static policy the assigned roles are the period's decision.
        let decision = (!self.dynamic).then(|| {
            let vsc = self.vsc_ids();
            Decision {
                j_cq: self.j_cq_of(&vsc),
                vsc,
            }
        });
        if k == 0 {
            self.start_steady();
        }
        if self.dynamic {
            let mut rng = stream(self.scenario.seed, Purpose::Backoff, k);
            for (u, agent) in self.agents.iter_mut().enumerate() {
                // One draw per DER, offline or not, so a trip never shifts the others' draws.
                let draw: f64 = rng.random();
                self.members[u] = self.presence[u] == Presence::Online;
                if self.members[u] {
                    agent.start_period(t, k, self.capacity[u], draw);
                }
            }
            self.awaiting = Some(k);
        } else {
            for (u, agent) in self.agents.iter_mut().enumerate() {
                agent.start_period(t, k, self.capacity[u], 0.0);
            }
        }
        // The spare capacity with the roles in force as the period starts (the power-talk
        // channel runs with them).
        self.spare.clear();
        self.spare.push((t, self.spare_now()));
        // V, J^cq and feasibility as the period starts, until its end says otherwise.
        let vsc = self.vsc_ids();
        let j = self.j_cq_of(&vsc);
        let v = self.grid.bus_voltages();
        let v_band = [
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ];
        self.periods.push(Period {
            index: k,
            start: t,
            j_cq: j,
            feasible: j < self.scenario.selection.p_abs,
            vsc,
            decision,
            takeovers: Vec::new(),
            stepped_down: Vec::new(),
            j_sc: None,
            capacity: OrderedMap(
                self.scenario
                    .ders
                    .iter()
                    .zip(&self.capacity)
                    .map(|(d, &p)| (d.id.to_string(), p))
                    .collect(),
            ),
            v_band,
            load: None,
            online: None,
            ptch: None,
            headroom: None,
            collisions: None,
            agreed: None,
            missing: None,
            views: None,
        });
    }

    /// Roles from the static set (or, before the first power-talk channel of a dynamic run,
    /// from `[selection] static` if given, else every DER not fixed to CSC: commissioning).
    fn assign_roles(&mut self, t: f64) {
        let s = self.scenario;
        let listed = s.selection.static_set.as_deref();
        let chosen: Vec<usize> = (0..self.agents.len())
            .filter(|&u| self.online(u))
            .filter(|&u| match listed {
                Some(ids) => ids.contains(&s.ders[u].id),
                None => s.ders[u].mode != ScenarioMode::Csc,
            })
            .collect();
        // An empty set (every static DER offline) keeps the previous roles: the tertiary
        // level never leaves the grid without a voltage source.
        if chosen.is_empty() {
            return;
        }
        let alpha = alphas(&chosen.iter().map(|&u| self.capacity[u]).collect::<Vec<_>>());
        for u in 0..self.agents.len() {
            let role = match chosen.iter().position(|&v| v == u) {
                Some(pos) => Role {
                    mode: Mode::Vsc,
                    capacity: self.capacity[u],
                    alpha: alpha[pos],
                    vsc_count: chosen.len(),
                },
                None => Role {
                    mode: Mode::Csc,
                    capacity: self.capacity[u],
                    alpha: 0.0,
                    vsc_count: 0,
                },
            };
            self.agents[u].set_role(t, role);
        }
    }

    /// Sorted ids of the online DERs now in VSC mode.
    fn vsc_ids(&self) -> Vec<u32> {
        (0..self.agents.len())
            .filter(|&u| self.online(u) && self.agents[u].mode() == Mode::Vsc)
            .map(|u| self.scenario.ders[u].id)
            .collect()
    }

    /// J^cq of a VSC set with the period's true capacities over the online DERs.
    fn j_cq_of(&self, vsc: &[u32]) -> f64 {
        let present: Vec<bool> = (0..self.agents.len()).map(|u| self.online(u)).collect();
        let (problem, _) = problem(self.scenario, &self.capacity, &present);
        j_cq(&problem, |i| vsc.contains(&problem.ids[i]))
    }

    /// V, its J^cq and feasibility from the agents' modes now: the running period's end
    /// state (also when the run stops within it).
    fn record_end_state(&mut self) {
        let vsc = self.vsc_ids();
        let j = self.j_cq_of(&vsc);
        if let Some(p) = self.periods.last_mut() {
            p.feasible = j < self.scenario.selection.p_abs;
            p.j_cq = j;
            p.vsc = vsc;
        }
    }

    /// Once every agent that started the running period's power-talk channel (and has not
    /// tripped before deciding) has decided: the period's record of the channel, the views and
    /// the decision. A DER that joined during the channel is not waited for: it never heard
    /// the channel's start and takes part from the next period.
    fn collect_decisions(&mut self) {
        let Some(k) = self.awaiting else {
            return;
        };
        self.decisions = 0;
        let mut outcomes = Vec::with_capacity(self.agents.len());
        for (u, agent) in self.agents.iter().enumerate() {
            if !self.members[u] {
                continue;
            }
            match agent.outcome() {
                Some(o) if o.period == k => outcomes.push((u, o)),
                _ => return,
            }
        }
        self.awaiting = None;
        if outcomes.is_empty() {
            // Every DER of the channel tripped before deciding: no decision in this period.
            return;
        }
        let all: Vec<&Outcome> = outcomes.iter().map(|(_, o)| *o).collect();
        let views = OrderedMap(
            outcomes
                .iter()
                .map(|(u, o)| (self.scenario.ders[*u].id.to_string(), dvsss::der_view(o)))
                .collect(),
        );
        let (window, collisions, agreed) = (
            dvsss::window(&all),
            dvsss::collisions(&all),
            dvsss::agreed(&all),
        );
        // The DERs that decided and that some of them did not decode into its roster.
        let missing = outcomes
            .iter()
            .map(|(u, _)| self.scenario.ders[*u].id)
            .filter(|id| all.iter().any(|o| !o.roster.iter().any(|(r, _)| r == id)))
            .collect();
        let mut vsc: Vec<u32> = outcomes
            .iter()
            .filter(|(_, o)| o.vsc)
            .map(|(u, _)| self.scenario.ders[*u].id)
            .collect();
        vsc.sort_unstable();
        let decision = Decision {
            j_cq: self.j_cq_of(&vsc),
            vsc,
        };
        let headroom = window.and_then(|w| self.least_spare(w.start, w.start + w.duration));
        if let Some(p) = self.periods.last_mut() {
            p.ptch = window;
            p.headroom = headroom;
            p.collisions = Some(collisions);
            p.agreed = Some(agreed);
            p.missing = Some(missing);
            p.views = Some(views);
            p.decision = Some(decision);
        }
    }

    /// Starts the grid and the agents at the droop-only DC operating point of the first
    /// period, so a run does not begin with an artificial start-up transient.
    fn start_steady(&mut self) {
        let v_ref = self.scenario.grid.v_ref;
        let models: Vec<TerminalModel> = (0..self.agents.len())
            .map(|u| match (self.online(u), self.agents[u].mode()) {
                (false, _) => TerminalModel::Current(0.0),
                (true, Mode::Csc) => TerminalModel::Current(self.capacity[u] / v_ref),
                (true, Mode::Vsc) => TerminalModel::Thevenin {
                    emf: v_ref,
                    resistance: self.scenario.ders[u].droop,
                },
            })
            .collect();
        let loads = self.grid.load_resistances().to_vec();
        let Ok(dc) = dc_operating_point(self.grid.network(), &models, &loads) else {
            // No DC point (e.g. a part of the grid without load or VSC): start flat.
            let _ = self.grid.set_uniform_voltage(v_ref);
            return;
        };
        if self.grid.set_state_from_dc(&dc).is_err() {
            let _ = self.grid.set_uniform_voltage(v_ref);
            return;
        }
        for (u, agent) in self.agents.iter_mut().enumerate() {
            let v = dc.bus_voltages[self.scenario.ders[u].bus];
            let i = dc.terminal_currents[u];
            agent.prime(v, i);
            self.injections[u] = i;
        }
        let _ = self.grid.set_held_injections(&self.injections);
    }

    /// The running period's end: V, J^cq and feasibility from the agents' modes, J^sc from
    /// the currents now flowing, the load and the online DERs.
    fn close_period(&mut self) {
        self.record_end_state();
        let v_ref = self.scenario.grid.v_ref;
        let online_vsc: Vec<usize> = (0..self.agents.len())
            .filter(|&u| self.online(u) && self.agents[u].mode() == Mode::Vsc)
            .collect();
        // The currents averaged over the last secondary period: the steady value, without the
        // sample-to-sample measurement noise.
        let current = |u: usize| match self.averaged {
            0 => self.injections[u],
            n => self.current_sum[u] / n as f64,
        };
        let caps: Vec<f64> = online_vsc.iter().map(|&u| self.capacity[u]).collect();
        let csc_power: f64 = (0..self.agents.len())
            .filter(|&u| self.presence[u] == Presence::Online && !online_vsc.contains(&u))
            .map(|u| self.capacity[u])
            .sum();
        let load: f64 = self.load_power.iter().sum();
        let ideal = ideal_currents(&alphas(&caps), load, csc_power, v_ref);
        let actual: Vec<f64> = online_vsc.iter().map(|&u| current(u)).collect();
        let j = j_sc(&actual, &ideal);
        let online = (0..self.agents.len())
            .filter(|&u| self.online(u))
            .map(|u| self.scenario.ders[u].id)
            .collect();
        if let Some(period) = self.periods.last_mut() {
            period.j_sc = Some(j);
            period.load = Some(load);
            period.online = Some(online);
        }
        self.current_sum.fill(0.0);
        self.averaged = 0;
    }

    /// Adds the currents of this step to the average that J^sc is taken from.
    #[inline]
    fn accumulate_currents(&mut self) {
        for (sum, i) in self.current_sum.iter_mut().zip(&self.injections) {
            *sum += i;
        }
        self.averaged += 1;
    }

    /// Widens the running period's bus-voltage band by the voltages now on the buses.
    #[inline]
    fn track_band(&mut self) {
        let Some(p) = self.periods.last_mut() else {
            return;
        };
        for &v in self.grid.bus_voltages() {
            p.v_band = [p.v_band[0].min(v), p.v_band[1].max(v)];
        }
    }

    /// Every online agent samples and commands; packets cross the wireless channel.
    #[inline]
    fn sample(&mut self, t: f64) {
        let v = self.grid.bus_voltages();
        for (u, agent) in self.agents.iter_mut().enumerate() {
            if self.presence[u] != Presence::Online {
                continue;
            }
            // Sensor noise matters where bits are decoded; in the control loops 10 mV on 380 V
            // is immaterial, and drawing it there would cost more than the rest of the step.
            let noise = if agent.in_ptch() {
                self.noise.sample(u)
            } else {
                0.0
            };
            let measured = v[self.scenario.ders[u].bus] + noise;
            let was = (agent.is_emergency(), agent.is_stepped_down());
            agent.handle_sample(t, measured, self.injections[u]);
            if let Some(p) = self.periods.last_mut() {
                let id = self.scenario.ders[u].id;
                if !was.0 && agent.is_emergency() {
                    insert_sorted(&mut p.takeovers, id);
                }
                if !was.1 && agent.is_stepped_down() {
                    insert_sorted(&mut p.stepped_down, id);
                }
            }
            if let Some(i) = agent.poll_command() {
                self.injections[u] = i;
            }
            while let Some(p) = agent.poll_transmit() {
                self.outbox.push((u, p));
            }
            if agent.take_decision() {
                self.decisions += 1;
            }
        }
        if self.decisions > 0 && self.awaiting.is_some() {
            self.collect_decisions();
        }
        if self.outbox.is_empty() {
            return;
        }
        let mut outbox = std::mem::take(&mut self.outbox);
        for (from, packet) in outbox.drain(..) {
            let (agents, presence) = (&mut self.agents, &self.presence);
            self.channel.broadcast(from, |to| {
                if presence[to] == Presence::Online {
                    agents[to].handle_packet(t, &packet);
                }
            });
        }
        self.outbox = outbox;
    }

    fn record<W: Write>(&mut self, recorder: &mut Recorder<W>, t: f64) -> std::io::Result<()> {
        for (u, slot) in self.mode_names.iter_mut().enumerate() {
            *slot = mode_name(self.presence[u], self.agents[u].mode());
        }
        recorder.row(
            t,
            self.grid.bus_voltages(),
            &self.injections,
            &self.mode_names,
        )
    }

    fn modes(&self) -> Vec<&'static str> {
        (0..self.agents.len())
            .map(|u| mode_name(self.presence[u], self.agents[u].mode()))
            .collect()
    }

    fn summary(&self, end: f64) -> Summary {
        let s = self.scenario;
        let modes = self.modes();
        Summary {
            scenario: s.name.clone(),
            seed: s.seed,
            duration: end,
            primary_period: s.control.primary_period,
            final_state: Final {
                time: end,
                bus_voltage: OrderedMap(
                    s.grid
                        .buses
                        .iter()
                        .zip(self.grid.bus_voltages())
                        .map(|(b, &v)| (b.id.clone(), v))
                        .collect(),
                ),
                der_current: OrderedMap(
                    s.ders
                        .iter()
                        .zip(&self.injections)
                        .map(|(d, &i)| (d.id.to_string(), i))
                        .collect(),
                ),
                der_mode: OrderedMap(
                    s.ders
                        .iter()
                        .zip(&modes)
                        .map(|(d, m)| (d.id.to_string(), m.to_string()))
                        .collect(),
                ),
            },
            periods: self.periods.clone(),
            blackouts: self.blackouts.clone(),
            error: None,
        }
    }
}

/// Adds `id` to the sorted set `ids`.
fn insert_sorted(ids: &mut Vec<u32>, id: u32) {
    if let Err(at) = ids.binary_search(&id) {
        ids.insert(at, id);
    }
}
