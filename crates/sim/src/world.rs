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
use crate::generation::capacities;
use crate::metrics::{alphas, ideal_currents, j_sc};
use crate::network;
use crate::recorder::Recorder;
use crate::scenario::{EventKind, Policy, Scenario};
use crate::selection::problem;
use crate::summary::{Final, OrderedMap, Period, Summary};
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
    /// Members of the running period's VSC set (scenario indices).
    vsc: Vec<usize>,
    outbox: Vec<(usize, Packet)>,
    /// Reused row of mode names for the recorder.
    mode_names: Vec<&'static str>,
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
        if let Some(e) = world.implausible(t + h) {
            failure = Some(e);
            break;
        }
        if n % report_every == 0 {
            progress.update(n, total);
        }
    }
    let end = world.grid.time();
    if failure.is_none() {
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
        let agents = scenario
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
        if scenario.selection.policy == Policy::Dynamic {
            // The first period needs a voltage-source set; later failures keep the last one.
            let (problem, _) = crate::selection::nominal_problem(scenario);
            select(&problem)
                .map_err(|e| RunError::Setup(format!("no voltage-source set is possible: {e}")))?;
        }
        let n = scenario.ders.len();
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
            vsc: Vec::new(),
            outbox: Vec::with_capacity(n),
            mode_names: vec!["csc"; n],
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
                    self.vsc.retain(|&u| u != der);
                }
                Action::Event(EventKind::Join { der }) => {
                    self.presence[der] = Presence::Online;
                    // A joiner is a current source until the next selection.
                    let role = Role {
                        mode: Mode::Csc,
                        capacity: self.capacity[der],
                        alpha: 0.0,
                        vsc_count: 0,
                    };
                    self.agents[der].set_role(t, role);
                }
            }
        }
    }

    /// The tertiary level at the start of period `k`: metrics of the closing period,
    /// capacities, the VSC set and the roles.
    fn tertiary(&mut self, k: u64, t: f64) {
        if k > 0 {
            self.close_period();
        }
        self.capacity = capacities(self.scenario, k);
        let present: Vec<bool> = (0..self.agents.len()).map(|u| self.online(u)).collect();
        let (problem, members) = problem(self.scenario, &self.capacity, &present);
        let chosen: Vec<usize> = match self.scenario.selection.policy {
            Policy::Static => {
                let fixed = self.scenario.selection.fixed_set().unwrap_or(&[]);
                members
                    .iter()
                    .copied()
                    .filter(|&u| fixed.contains(&self.scenario.ders[u].id))
                    .collect()
            }
            // Until power talk carries the views (the next stage), the dynamic policy selects
            // on the true capacities and on the wireless graph as the jammer leaves it.
            Policy::Dynamic => {
                let mut p = problem.clone();
                p.links.retain(|&(a, b)| {
                    !self.channel.is_jammed(members[a]) && !self.channel.is_jammed(members[b])
                });
                match select(&p) {
                    Ok(s) => members
                        .iter()
                        .copied()
                        .filter(|&u| s.vsc.contains(&self.scenario.ders[u].id))
                        .collect(),
                    Err(_) => self.vsc.clone(),
                }
            }
        };
        // An empty set (every static DER offline) keeps the previous one: the grid is never
        // left without a voltage source by the tertiary level.
        if !chosen.is_empty() {
            self.vsc = chosen;
        }
        let in_set: Vec<bool> = members.iter().map(|u| self.vsc.contains(u)).collect();
        let jcq = j_cq(&problem, |i| in_set[i]);
        let vsc_capacity: Vec<f64> = self.vsc.iter().map(|&u| self.capacity[u]).collect();
        let alpha = alphas(&vsc_capacity);
        for u in 0..self.agents.len() {
            let role = match self.vsc.iter().position(|&v| v == u) {
                Some(pos) => Role {
                    mode: Mode::Vsc,
                    capacity: self.capacity[u],
                    alpha: alpha[pos],
                    vsc_count: self.vsc.len(),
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
        if k == 0 {
            self.start_steady();
        }
        let mut ids: Vec<u32> = self.vsc.iter().map(|&u| self.scenario.ders[u].id).collect();
        ids.sort_unstable();
        self.periods.push(Period {
            index: k,
            start: t,
            vsc: ids,
            j_cq: jcq,
            feasible: jcq < self.scenario.selection.p_abs,
            j_sc: None,
            capacity: OrderedMap(
                self.scenario
                    .ders
                    .iter()
                    .zip(&self.capacity)
                    .map(|(d, &p)| (d.id.to_string(), p))
                    .collect(),
            ),
        });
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

    /// J^sc of the running period, from the currents now flowing.
    fn close_period(&mut self) {
        let Some(period) = self.periods.last_mut() else {
            return;
        };
        let v_ref = self.scenario.grid.v_ref;
        let online_vsc: Vec<usize> = self
            .vsc
            .iter()
            .copied()
            .filter(|&u| self.presence[u] == Presence::Online)
            .collect();
        let caps: Vec<f64> = online_vsc.iter().map(|&u| self.capacity[u]).collect();
        let csc_power: f64 = (0..self.agents.len())
            .filter(|&u| self.presence[u] == Presence::Online && !online_vsc.contains(&u))
            .map(|u| self.capacity[u])
            .sum();
        let load: f64 = self.load_power.iter().sum();
        let ideal = ideal_currents(&alphas(&caps), load, csc_power, v_ref);
        let actual: Vec<f64> = online_vsc.iter().map(|&u| self.injections[u]).collect();
        period.j_sc = Some(j_sc(&actual, &ideal));
    }

    /// Every online agent samples and commands; packets cross the wireless channel.
    #[inline]
    fn sample(&mut self, t: f64) {
        let v = self.grid.bus_voltages();
        for (u, agent) in self.agents.iter_mut().enumerate() {
            if self.presence[u] != Presence::Online {
                continue;
            }
            agent.handle_sample(t, v[self.scenario.ders[u].bus], self.injections[u]);
            if let Some(i) = agent.poll_command() {
                self.injections[u] = i;
            }
            if let Some(p) = agent.poll_transmit() {
                self.outbox.push((u, p));
            }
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
            error: None,
        }
    }
}
