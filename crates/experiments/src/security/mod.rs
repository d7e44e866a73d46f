//! The attack × defence matrix: every attack of [`matrix::ATTACKS`] against every
//! defence of [`matrix::DEFENCES`] on the scenario, N runs per cell.
//!
//! Cell (a, d) of run r is the scenario without its own attack events (its grid events, such
//! as load steps, kept), with the run's seed, attack a's `[[event]]` tables (TOML, parsed and
//! validated like any scenario's) and defence d's `[security]` keys, under the scenario's own
//! policy; it is simulated with the co-simulation loop ([`sdmg_sim::run`], the time series
//! discarded) and reduced to a [`measure::CellRun`]. [`result`] reduces all of them per cell.
//!
//! Index `i` of the experiment is the cell run `((a·D) + d)·N + r` (D defences, N runs); a
//! record is a function of the header (scenario text, seed, N) and `i`, so the matrix shards
//! and parallelizes like the other experiments without changing a byte.

pub mod matrix;
pub mod measure;
pub mod result;
pub mod worst;

use super::header::size;
use super::sweep::check_complete;
use super::{Experiment, ExperimentError, Header};
use matrix::{ATTACKS, CELLS, DEFENCES, Draw, Setting};
use measure::{CellRun, PeriodFigures};
use result::SecurityOutput;
use sdmg_sim::scenario::{EventKind, Scenario};
use sdmg_sim::{Options, RunError, run_partial};
use serde::{Deserialize, Serialize};

/// The fewest tertiary periods a scenario needs: the attacks start in the second.
pub const MIN_PERIODS: u64 = 2;

/// The matrix, validated and ready to run.
#[derive(Debug)]
pub struct SecurityMatrix {
    header: Header,
    origin: String,
    /// The scenario as parsed, its own attacks included.
    parsed: Scenario,
    /// The scenario without its attack events: the `none` row before any defence.
    base: Scenario,
    /// The static set, which the targets are drawn from (ascending ids).
    static_set: Vec<u32>,
    /// Tertiary periods of a run.
    periods: u64,
}

/// Which cell run an index is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cell {
    /// a, into [`ATTACKS`].
    pub attack: usize,
    /// d, into [`DEFENCES`].
    pub defence: usize,
    /// r, the run.
    pub run: u64,
}

/// What index `i` gives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRecord {
    /// i
    pub index: u64,
    /// The attack's name (row).
    pub attack: String,
    /// The defence's name (column).
    pub defence: String,
    /// r, the run of the cell.
    pub run: u64,
    /// What the simulation gave.
    pub figures: CellRun,
}

impl SecurityMatrix {
    /// Validates the header: the scenario parses, its power-talk channel fits (under DVSSS), it has a static set and at least
    /// [`MIN_PERIODS`] whole tertiary periods, every row's events parse; `1 <= N <= 2^32`.
    /// `origin` names the scenario in messages.
    pub fn new(header: Header, origin: &str) -> Result<SecurityMatrix, ExperimentError> {
        let parsed = header.fitted_scenario(origin, sdmg_sim::fit::check)?;
        size("--runs", header.realizations)?;
        let static_set =
            parsed
                .selection
                .static_set
                .clone()
                .ok_or_else(|| ExperimentError::NoStaticSet {
                    origin: origin.to_string(),
                    experiment: "security",
                })?;
        if static_set.is_empty() {
            return Err(ExperimentError::StaticSet {
                origin: origin.to_string(),
                message: "it is empty, so the security matrix has no DER to target".to_string(),
            });
        }
        let periods = periods(&parsed, origin)?;
        let mut base = parsed.clone();
        base.events
            .retain(|e| !matches!(e.kind, EventKind::Attack(_)));
        let m = SecurityMatrix {
            header,
            origin: origin.to_string(),
            parsed,
            base,
            static_set,
            periods,
        };
        // Every row's events, as run 0 draws them: a scenario they do not fit fails here.
        for a in 0..ATTACKS.len() {
            m.scenario_of(Cell {
                attack: a,
                defence: 0,
                run: 0,
            })?;
        }
        Ok(m)
    }

    /// The scenario without its attack events.
    pub fn base(&self) -> &Scenario {
        &self.base
    }

    /// N, runs per cell.
    pub fn runs(&self) -> u64 {
        self.header.realizations
    }

    /// Tertiary periods per run.
    pub fn periods(&self) -> u64 {
        self.periods
    }

    /// The static set the targets are drawn from.
    pub fn static_set(&self) -> &[u32] {
        &self.static_set
    }

    /// The cell run of index `i` (`i < len()`).
    pub fn cell(&self, i: u64) -> Cell {
        let n = self.runs();
        let d = DEFENCES.len() as u64;
        Cell {
            attack: (i / n / d) as usize,
            defence: (i / n % d) as usize,
            run: i % n,
        }
    }

    /// The index of `cell`.
    pub fn index(&self, cell: Cell) -> u64 {
        (cell.attack as u64 * DEFENCES.len() as u64 + cell.defence as u64) * self.runs() + cell.run
    }

    /// Run `r`'s draw.
    pub fn draw(&self, r: u64) -> Draw {
        matrix::draw(
            self.header.seed,
            r,
            &self.static_set,
            self.base.control.tertiary_period,
        )
    }

    /// What the events of run `r` are made of.
    pub fn setting(&self, r: u64) -> Setting {
        let d = self.draw(r);
        let u = self
            .base
            .ders
            .iter()
            .position(|x| x.id == d.target)
            .expect("the static set holds DER ids of the scenario");
        let positions = self.base.positions();
        Setting {
            target: d.target,
            bus: self.base.grid.buses[self.base.ders[u].bus].id.clone(),
            position: positions[u],
            jam_radius: matrix::jam_radius(&positions, u, self.base.wireless.range),
            start: d.start,
            tertiary_period: self.base.control.tertiary_period,
        }
    }

    /// The `[[event]]` tables (TOML) of attack `a` in run `r`.
    pub fn events(&self, a: usize, r: u64) -> String {
        (ATTACKS[a].events)(&self.setting(r))
    }

    /// The scenario of a cell run: the base, the run's seed, the attack's events and the
    /// defence's keys.
    pub fn scenario_of(&self, cell: Cell) -> Result<Scenario, ExperimentError> {
        let mut s = self.base.clone();
        s.seed = self.draw(cell.run).seed;
        let events = self.events(cell.attack, cell.run);
        if !events.is_empty() {
            // Parsed after the scenario's own text, so that they are checked against its
            // DERs and periods like any event; they are the events beyond its own.
            let text = format!("{}\n{events}", self.header.scenario);
            let with = Scenario::from_toml_str(&text, &self.origin).map_err(|e| {
                ExperimentError::Header {
                    origin: self.origin.clone(),
                    detail: format!(
                        "the security matrix's `{}` events do not fit the scenario: {e}\n{events}",
                        ATTACKS[cell.attack].name
                    ),
                }
            })?;
            s.events
                .extend(with.events[self.parsed.events.len()..].iter().cloned());
        }
        DEFENCES[cell.defence].apply(&mut s.security);
        Ok(s)
    }

    /// Simulates a cell run. A numerical blow-up ends the run early and is recorded in it; a
    /// scenario the simulator refuses is an error.
    pub fn simulate(&self, cell: Cell) -> Result<CellRun, ExperimentError> {
        let s = self.scenario_of(cell)?;
        let v_ref = s.grid.v_ref;
        // One row at the start and one at the end, into nothing: the summary is what counts.
        let options = Options {
            record_every: s.run.duration,
        };
        match run_partial(&s, &options, std::io::sink(), &mut |_, _| {}) {
            Ok(summary) => Ok(CellRun::of(&summary, v_ref)),
            Err(failure) => match (failure.error, failure.partial) {
                (RunError::Setup(message), _) => Err(ExperimentError::Setup {
                    origin: self.origin.clone(),
                    policy: ATTACKS[cell.attack].name,
                    message,
                }),
                (_, Some(summary)) => Ok(CellRun::of(&summary, v_ref)),
                (error, None) => Ok(CellRun {
                    periods: Vec::new(),
                    end_deviation: None,
                    rejected: Default::default(),
                    error: Some(error.to_string()),
                }),
            },
        }
    }
}

/// The tertiary periods of the scenario's `[run] duration`: a whole number, at least
/// [`MIN_PERIODS`].
fn periods(s: &Scenario, origin: &str) -> Result<u64, ExperimentError> {
    let (d, t) = (s.run.duration, s.control.tertiary_period);
    let ratio = d / t;
    let n = ratio.round();
    if d.is_finite()
        && n >= MIN_PERIODS as f64
        && n <= super::MAX_INDEX as f64
        && (ratio - n).abs() <= 1e-9 * n
    {
        return Ok(n as u64);
    }
    Err(ExperimentError::Duration {
        what: format!("{origin}: run.duration"),
        message: format!(
            "at least {MIN_PERIODS} for the security matrix (its attacks start in the second); \
             got {d} s = {} × T^tc (control.tertiary_period T^tc = {t} s)",
            (ratio * 1e6).round() / 1e6
        ),
    })
}

impl Experiment for SecurityMatrix {
    type Record = RunRecord;
    type Output = SecurityOutput;

    /// A run takes a tenth of a second or more: one at a time.
    const BATCH: usize = 1;

    fn header(&self) -> &Header {
        &self.header
    }

    fn len(&self) -> u64 {
        CELLS * self.runs()
    }

    fn record(&self, i: u64) -> Result<RunRecord, ExperimentError> {
        let cell = self.cell(i);
        Ok(RunRecord {
            index: i,
            attack: ATTACKS[cell.attack].name.to_string(),
            defence: DEFENCES[cell.defence].name.to_string(),
            run: cell.run,
            figures: self.simulate(cell)?,
        })
    }

    fn index_of(record: &RunRecord) -> u64 {
        record.index
    }

    fn check(&self, record: &RunRecord) -> Result<(), String> {
        let cell = self.cell(record.index);
        let (a, d) = (ATTACKS[cell.attack].name, DEFENCES[cell.defence].name);
        if record.attack != a || record.defence != d || record.run != cell.run {
            return Err(format!(
                "it is attack `{}`, defence `{}`, run {}, but index {} is attack `{a}`, \
                 defence `{d}`, run {}",
                record.attack, record.defence, record.run, record.index, cell.run
            ));
        }
        let f = &record.figures;
        let ids: Vec<u32> = self.base.ders.iter().map(|d| d.id).collect();
        let of = super::RunOf {
            run: "it",
            runs: "its",
            most: ("the scenario's", self.periods),
        };
        let core: fn(&PeriodFigures) -> super::PeriodCore<'_> =
            |p| (p.index, &p.vsc[..], p.v_band, vec![("`j_sc`", p.j_sc)]);
        super::check_periods(&of, &f.periods, &ids, core, |p, at| {
            super::check_ids(&at("`flagged`"), &p.flagged, &ids)
        })?;
        if let Some(x) = f.end_deviation.filter(|x| x.is_nan() || *x < 0.0) {
            return Err(format!("its `end_deviation` = {x:e} is not a number >= 0"));
        }
        Ok(())
    }

    fn finish(&self, records: &[RunRecord]) -> Result<SecurityOutput, ExperimentError> {
        check_complete::<Self>(records, self.len())?;
        Ok(result::reduce(self, records))
    }
}
