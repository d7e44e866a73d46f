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
//!
//! The pieces: [`run_partial`] is the loop; `setup` builds the world from the scenario,
//! `events` applies the scheduled events, `tertiary` keeps each period's roles, decisions
//! and record, `step` drives the agents and the wireless channel for one step, and `observe`
//! holds what the run reports (time series, period metrics, the summary).

use crate::attack;
use crate::attack::Injection;
use crate::attack::set::Attacks;
use crate::channel::Channel;
use crate::generation::capacities;
use crate::metrics::{alphas, ideal_currents, j_sc};
use crate::network;
use crate::noise::Noise;
use crate::rng::{Purpose, stream};
use crate::scenario::powertalk;
use crate::scenario::{EventKind, Mode as ScenarioMode, Policy, Scenario};
use crate::selection::problem;
use crate::series::recorder::{self, Recorder, Sink};
use crate::series::{DerMode, RowSink};
use crate::summary::{Blackout, Decision, Final, OrderedMap, Period, SecurityCounts, Summary};
use rand::Rng;
use sdmg_agent::auth::{KeyRing, SecureLink};
use sdmg_agent::dvsss::Outcome;
use sdmg_agent::secondary::SecondaryGains;
use sdmg_agent::selection::{j_cq, select};
use sdmg_agent::time::Span;
use sdmg_agent::{Agent, AgentConfig, Commissioning, Input, Instant, Mode, Output, Packet, Role};
use sdmg_grid::{GridError, TerminalModel, Transient, dc_operating_point};
use std::io::Write;
use std::sync::Arc;

mod cyber;
mod der;
mod events;
mod observe;
mod setup;
mod simulation;
mod step;
mod tertiary;
mod views;

pub use cyber::{CyberError, CyberLayer};
pub use simulation::Simulation;

use der::{Der, Presence};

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

struct World {
    scenario: Arc<Scenario>,
    grid: Transient,
    /// The DERs, in the scenario's order.
    ders: Vec<Der>,
    /// u_j, converter currents into the grid [A], by DER: one slice, as the grid takes it.
    injections: Vec<f64>,
    /// Every terminal's current into the grid [A]: the DERs' `injections`, then the
    /// attackers' devices on the bus (`Attack::bus`); empty when there are none.
    terminals: Vec<f64>,
    channel: Channel,
    /// The attacks, beside the channel and the bus that they act on.
    attacks: Attacks,
    /// Datagrams the attacks put on the air in the running step (reused).
    injections_out: Vec<Injection>,
    /// h/2, half a primary step: an event or a jammer's switch takes effect at the step
    /// nearest to it.
    half_step: Span,
    /// Attacker datagrams that reached a DER.
    injected: u64,
    /// Present power of each load at v_ref [W].
    load_power: Vec<f64>,
    /// The grid events, by time (stable); the attacks keep their own timing.
    schedule: Vec<(Instant, EventKind)>,
    next_action: usize,
    periods: Vec<Period>,
    outbox: Vec<(usize, Packet)>,
    /// Reused row of DER modes for the recorder.
    mode_row: Vec<DerMode>,
    /// The agents select their own roles (DVSSS over power talk).
    dynamic: bool,
    /// The period whose power-talk decisions are still coming in.
    awaiting: Option<u64>,
    /// Decisions taken since the last look.
    decisions: usize,
    noise: Noise,
    /// Steps in the averaging window before a period's end (each DER's `current_sum`).
    averaged: u64,
    /// Sum of the total load power [W] over the same window: J^sc compares the currents with
    /// the load they were carrying, not with one that a step at the period's boundary has
    /// just switched in.
    load_sum: f64,
    /// Intervals with no DER online, the last one open while it lasts.
    blackouts: Vec<Blackout>,
    /// The running period's spare capacity Σ_{online} P_{u,M} − Σ_k P_k [W] from each
    /// instant on: one entry at the period's start and one after every event.
    spare: Vec<(Instant, f64)>,
    /// The measured output voltage of each DER [V] when a plant outside drives the agents
    /// ([`CyberLayer`]); `None` when the agents sample the grid simulated here.
    external: Option<Vec<f64>>,
}

impl World {
    fn online(&self, u: usize) -> bool {
        self.ders[u].online()
    }

    /// The voltages the agents see: the buses' of the grid simulated here, or the DERs'
    /// measured by the plant outside.
    #[inline]
    fn voltages(&self) -> &[f64] {
        match &self.external {
            Some(v) => v,
            None => self.grid.bus_voltages(),
        }
    }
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
    run_to(scenario, options, &mut recorder::Csv::new(csv), progress)
}

/// Like [`run_partial`], with the time series going to `sink` in [`crate::table::Table`]
/// chunks (see [`crate::series::recorder`]): CSV, Parquet, or memory ([`recorder::Collect`]).
/// The sink is completed ([`Sink::finish`]) also when the run fails, so it holds the rows
/// up to then.
pub fn run_to(
    scenario: &Scenario,
    options: &Options,
    sink: &mut dyn Sink,
    progress: &mut dyn Progress,
) -> Result<Summary, Box<RunFailure>> {
    let sim = Simulation::new(scenario, options).map_err(RunFailure::before_start)?;
    let (buses, ids) = sim.columns();
    let mut recorder = Recorder::new(sink, &buses, &ids);
    sim.finish(&mut recorder, progress)
}

fn diverged(e: GridError, step_end: Instant) -> RunError {
    let time = match e {
        GridError::NonFinite { time, .. } => time,
        _ => step_end.secs(),
    };
    RunError::Diverged {
        time,
        detail: e.to_string(),
    }
}
