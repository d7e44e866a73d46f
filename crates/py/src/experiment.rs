//! The experiments from Python: `realizations`, `topologies`, `campaign`, `security` (whole,
//! or one `--shard K/N` slice as the shard file's text), their `merge`, and `attack`.
//!
//! Each is the CLI's `sdmg experiment X` without its files: the same [`Header`], the same
//! library types ([`Experiment`], the `*Output`s and their `tables()`, [`shard`]), so the
//! outputs are the CLI's. The Rust work runs without the GIL, under [`guard`]. An output goes
//! to Python as `(experiment, result_json, tables, runs)`: `result.json`'s text (the CLI's
//! bytes), the tables of [`crate::table::tables_out`], and the attack experiment's three runs
//! `(name, summary JSON, time series)` (empty for the others).

use crate::table::{table_out, tables_out};
use crate::{
    InternalError, Scenario, SimulationError, guard, keywords, record_interval, scenario_error,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyList, PyString};
use sdmg_experiments::attack::{self, AttackError, RUNS};
use sdmg_experiments::campaign::result::CampaignOutput;
use sdmg_experiments::campaign::{Campaign, setup};
use sdmg_experiments::realizations::{Realizations, RealizationsOutput};
use sdmg_experiments::security::SecurityMatrix;
use sdmg_experiments::security::result::SecurityOutput;
use sdmg_experiments::shard::{self, MergeError, Shard, ShardFile};
use sdmg_experiments::tables::Tables;
use sdmg_experiments::topologies::{Topologies, TopologiesOutput};
use sdmg_experiments::{
    CampaignParams, Experiment, ExperimentError, Header, Kind, compute, in_pool,
};
use serde::Serialize;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// The most worker threads `threads` starts (the CLI's `--threads` bound).
const MAX_THREADS: u64 = 256;

/// Why an experiment gave no output, found without the GIL.
enum Failure {
    Experiment(ExperimentError),
    Merge(MergeError),
    Attack(AttackError),
    /// The thread pool did not start.
    Pool(String),
    /// A bug: an output that cannot be written as JSON.
    Internal(String),
    /// The exception the progress callback raised.
    Callback(PyErr),
}

impl From<ExperimentError> for Failure {
    fn from(e: ExperimentError) -> Failure {
        Failure::Experiment(e)
    }
}

impl From<MergeError> for Failure {
    fn from(e: MergeError) -> Failure {
        Failure::Merge(e)
    }
}

/// The Python exception of a failure, with the CLI's message but for the flags it names,
/// which are the keywords ([`keywords`]: `runs must be ...`, not `--runs must be ...`):
/// `ScenarioError` for the scenario, `SimulationError` for a run that cannot start or
/// stopped, `RuntimeError` for a pool that cannot start, `ValueError` for every other bad
/// input (sizes, shards), and the progress callback's own exception.
fn py_error(py: Python<'_>, f: Failure) -> PyErr {
    match f {
        Failure::Experiment(ExperimentError::Scenario(e)) => scenario_error(py, &e),
        Failure::Experiment(e) => PyValueError::new_err(keywords(&e.to_string())),
        Failure::Merge(e) => PyValueError::new_err(keywords(&e.to_string())),
        Failure::Attack(e @ (AttackError::Setup { .. } | AttackError::Run { .. })) => {
            let err = SimulationError::new_err(e.to_string());
            let value = err.value(py);
            let none = || -> PyResult<()> {
                value.setattr("summary_json", py.None())?;
                value.setattr("columns", py.None())
            };
            match none() {
                Ok(()) => err,
                Err(other) => other,
            }
        }
        Failure::Attack(e) => PyValueError::new_err(keywords(&e.to_string())),
        Failure::Pool(message) => pyo3::exceptions::PyRuntimeError::new_err(message),
        Failure::Internal(message) => InternalError::new_err(format!("internal error: {message}")),
        Failure::Callback(e) => e,
    }
}

/// The most calls of a progress callback in one experiment (and one more at the end).
const PROGRESS_CALLS: u64 = 1000;

/// The progress callback `progress(done, total)` of an experiment, called from the worker
/// threads with the GIL, with `done` increasing and ending at `total`, at most
/// [`PROGRESS_CALLS`] times. After it raises it is not called again, and the experiment
/// raises its exception when its work is done.
struct Progress {
    callback: Option<Py<PyAny>>,
    total: u64,
    done: AtomicU64,
    /// The last `done` reported, and the callback's exception. Locked before the GIL is
    /// taken, never while holding it: a callback that waits (releasing the GIL) for another
    /// Python thread lets that thread run.
    state: Mutex<(u64, Option<PyErr>)>,
}

impl Progress {
    fn new(callback: Option<Py<PyAny>>, total: u64) -> Progress {
        Progress {
            callback,
            total,
            done: AtomicU64::new(0),
            state: Mutex::new((0, None)),
        }
    }

    /// `n` more records done.
    fn tick(&self, n: u64) {
        let Some(callback) = &self.callback else {
            return;
        };
        let done = self.done.fetch_add(n, Ordering::Relaxed) + n;
        let step = (self.total / PROGRESS_CALLS).max(1);
        if done / step == (done - n) / step && done < self.total {
            return;
        }
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let now = self.done.load(Ordering::Relaxed);
        if state.1.is_some() || now <= state.0 {
            return;
        }
        state.0 = now;
        Python::attach(|py| {
            if let Err(e) = callback.call1(py, (now, self.total)) {
                state.1 = Some(e);
            }
        });
    }

    /// The callback's exception, if it raised one.
    fn error(self) -> Option<PyErr> {
        self.state.into_inner().unwrap_or_else(|e| e.into_inner()).1
    }
}

/// `(k, n)` as a slice, with the CLI's message when it is none.
fn shard_of(shard: Option<(u64, u64)>) -> PyResult<Option<Shard>> {
    shard
        .map(|(k, n)| {
            format!("{k}/{n}")
                .parse::<Shard>()
                .map_err(|e| PyValueError::new_err(format!("shard: {e}")))
        })
        .transpose()
}

/// The thread count: 1 ..= 256, or None for rayon's global pool.
fn threads_of(threads: Option<u64>) -> PyResult<Option<usize>> {
    match threads {
        None => Ok(None),
        Some(t) if (1..=MAX_THREADS).contains(&t) => Ok(Some(t as usize)),
        Some(t) => Err(PyValueError::new_err(format!(
            "threads must be between 1 and {MAX_THREADS}, got {t} (the result does not depend \
             on it)"
        ))),
    }
}

/// `value` as the CLI writes `result.json`: pretty JSON and a final newline.
fn json_text(value: &impl Serialize) -> PyResult<String> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| InternalError::new_err(format!("internal error: JSON: {e}")))?;
    text.push('\n');
    Ok(text)
}

/// The output of a whole run or a merge (boxed: they are large).
enum Output {
    Realizations(Box<RealizationsOutput>),
    Topologies(Box<TopologiesOutput>),
    Campaign(Box<CampaignOutput>),
    /// With its matrix, which the tables need (the runs' draws).
    Security(Box<(SecurityMatrix, SecurityOutput)>),
}

/// A whole run's output, or one slice's shard file (its text, the CLI's bytes).
enum Outcome {
    Whole(Output),
    Shard(String),
}

/// Runs `experiment` whole (`wrap` makes its output an [`Output`]) or the slice `shard`,
/// calling `progress` (see [`Progress`]) as records are done.
fn sweep<E: Experiment>(
    experiment: E,
    shard: Option<Shard>,
    progress: Option<Py<PyAny>>,
    wrap: impl FnOnce(E, E::Output) -> Output,
) -> Result<Outcome, Failure> {
    let len = experiment.len();
    let range = shard.as_ref().map_or(0..len, |s| s.range(len));
    let ticks = Progress::new(progress, range.end - range.start);
    let records = compute(&experiment, range, &|n| ticks.tick(n));
    if let Some(e) = ticks.error() {
        return Err(Failure::Callback(e));
    }
    let records = records?;
    let Some(shard) = shard else {
        let output = experiment.finish(&records)?;
        return Ok(Outcome::Whole(wrap(experiment, output)));
    };
    let file = ShardFile::new(experiment.header().clone(), shard, len, records);
    let mut text =
        serde_json::to_string(&file).map_err(|e| Failure::Internal(format!("JSON: {e}")))?;
    text.push('\n');
    Ok(Outcome::Shard(text))
}

/// The key-value metadata of an experiment's tables: that of the CLI's Parquet files, the
/// provenance of the experiment of `header` (its seed, its scenario text).
fn header_metadata(header: &Header) -> Vec<(String, String)> {
    sdmg_sim::table::provenance(header.seed, header.scenario.as_bytes(), None)
}

/// Sets up the experiment of `header` and runs it (or its slice) without the GIL, in a pool
/// of `threads`, calling `progress`; the scenario's `origin` names it in messages.
fn execute<'py>(
    py: Python<'py>,
    header: Header,
    origin: &str,
    shard: Option<Shard>,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let metadata = header_metadata(&header);
    guard(|| {
        let outcome = py.detach(|| {
            in_pool(threads, || -> Result<Outcome, Failure> {
                match header.experiment {
                    Kind::Realizations => sweep(
                        Realizations::new(header, origin)?,
                        shard,
                        progress,
                        |_, o| Output::Realizations(Box::new(o)),
                    ),
                    Kind::Topologies => {
                        sweep(Topologies::new(header, origin)?, shard, progress, |_, o| {
                            Output::Topologies(Box::new(o))
                        })
                    }
                    Kind::Campaign => {
                        sweep(Campaign::new(header, origin)?, shard, progress, |_, o| {
                            Output::Campaign(Box::new(o))
                        })
                    }
                    Kind::Security => sweep(
                        SecurityMatrix::new(header, origin)?,
                        shard,
                        progress,
                        |m, o| Output::Security(Box::new((m, o))),
                    ),
                }
            })
            .map_err(|e| Failure::Pool(cannot_start(threads, &e.to_string())))?
        });
        match outcome.map_err(|f| py_error(py, f))? {
            Outcome::Shard(text) => Ok(PyString::new(py, &text).into_any()),
            Outcome::Whole(output) => output_out(py, &output, &metadata),
        }
    })
}

/// `progress` if it is None or callable, else the TypeError.
fn callback(progress: Option<Bound<'_, PyAny>>) -> PyResult<Option<Py<PyAny>>> {
    match progress {
        None => Ok(None),
        Some(f) if f.is_callable() => Ok(Some(f.unbind())),
        Some(f) => Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "progress must be a callable progress(done, total) or None, got {}",
            f.get_type().name()?
        ))),
    }
}

fn cannot_start(threads: Option<usize>, why: &str) -> String {
    format!(
        "cannot start {} worker threads: {why}; lower threads (the result does not depend on it)",
        threads.unwrap_or(0)
    )
}

/// `(experiment, result_json, tables, [])` of `output`, the tables with `metadata`.
fn output_out<'py>(
    py: Python<'py>,
    output: &Output,
    metadata: &[(String, String)],
) -> PyResult<Bound<'py, PyAny>> {
    let (kind, json, tables): (Kind, String, Tables) = match output {
        Output::Realizations(o) => (Kind::Realizations, json_text(&o.result)?, o.tables()),
        Output::Topologies(o) => (Kind::Topologies, json_text(&o.result)?, o.tables()),
        Output::Campaign(o) => (Kind::Campaign, json_text(&o.result)?, o.tables()),
        Output::Security(b) => {
            let (m, o) = &**b;
            (Kind::Security, json_text(&o.result)?, o.tables(m))
        }
    };
    let runs = PyList::empty(py);
    Ok((
        kind.name(),
        json,
        tables_out(py, kind.name(), &tables, metadata)?,
        runs,
    )
        .into_pyobject(py)?
        .into_any())
}

/// `sdmg experiment realizations`: N draws of P_M; the output, or the shard file's text.
#[pyfunction]
#[pyo3(signature = (scenario, realizations, seed, shard, threads, progress = None))]
fn realizations_raw<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    realizations: u64,
    seed: Option<u64>,
    shard: Option<(u64, u64)>,
    threads: Option<u64>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (shard, threads, progress) = (shard_of(shard)?, threads_of(threads)?, callback(progress)?);
    let seed = seed.unwrap_or(scenario.inner.seed);
    let header = Header::new(
        Kind::Realizations,
        scenario.text.clone(),
        seed,
        realizations,
        None,
    );
    execute(py, header, &scenario.origin, shard, threads, progress)
}

/// `sdmg experiment topologies`: G layouts × N draws; the output, or the shard file's text.
#[pyfunction]
#[pyo3(signature = (scenario, graphs, realizations, seed, shard, threads, progress = None))]
#[allow(clippy::too_many_arguments)]
fn topologies_raw<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    graphs: u64,
    realizations: u64,
    seed: Option<u64>,
    shard: Option<(u64, u64)>,
    threads: Option<u64>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (shard, threads, progress) = (shard_of(shard)?, threads_of(threads)?, callback(progress)?);
    let seed = seed.unwrap_or(scenario.inner.seed);
    let header = Header::new(
        Kind::Topologies,
        scenario.text.clone(),
        seed,
        realizations,
        Some(graphs),
    );
    execute(py, header, &scenario.origin, shard, threads, progress)
}

/// `sdmg experiment campaign`: N fault variants under both policies; the output, or the
/// shard file's text.
#[pyfunction]
#[pyo3(signature = (scenario, runs, duration, no_trips, seed, shard, threads, progress = None))]
#[allow(clippy::too_many_arguments)]
fn campaign_raw<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    runs: u64,
    duration: Option<f64>,
    no_trips: bool,
    seed: Option<u64>,
    shard: Option<(u64, u64)>,
    threads: Option<u64>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (shard, threads, progress) = (shard_of(shard)?, threads_of(threads)?, callback(progress)?);
    let seed = seed.unwrap_or(scenario.inner.seed);
    let periods = guard(|| {
        setup::periods(&scenario.inner, &scenario.origin, duration)
            .map_err(|e| py_error(py, e.into()))
    })?;
    let params = CampaignParams {
        periods,
        trips: !no_trips,
    };
    let header = Header::campaign(scenario.text.clone(), seed, runs, params);
    execute(py, header, &scenario.origin, shard, threads, progress)
}

/// `sdmg experiment security`: the attack × defence matrix, N runs per cell; the output, or
/// the shard file's text.
#[pyfunction]
#[pyo3(signature = (scenario, runs, seed, shard, threads, progress = None))]
fn security_raw<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    runs: u64,
    seed: Option<u64>,
    shard: Option<(u64, u64)>,
    threads: Option<u64>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (shard, threads, progress) = (shard_of(shard)?, threads_of(threads)?, callback(progress)?);
    let seed = seed.unwrap_or(scenario.inner.seed);
    let header = Header::new(Kind::Security, scenario.text.clone(), seed, runs, None);
    execute(py, header, &scenario.origin, shard, threads, progress)
}

/// `sdmg experiment merge`: the shards `(name, text)` of one sweep, checked and combined,
/// give the output of a single run. `name` (a path) names a shard in messages.
#[pyfunction]
fn merge_raw<'py>(py: Python<'py>, shards: Vec<(String, String)>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let output = py.detach(|| -> Result<(Output, Vec<(String, String)>), Failure> {
            let mut loaded = shards
                .iter()
                .map(|(name, text)| shard::parse(name, text))
                .collect::<Result<Vec<_>, _>>()?;
            let header = shard::same_experiment(&loaded)?.clone();
            let metadata = header_metadata(&header);
            // Before the experiment is set up: its size is then bounded by the records read.
            shard::check_cover(&mut loaded, shard::total(&header))?;
            let origin = format!("{} (its scenario)", loaded[0].name);
            fn combine<E: Experiment>(
                e: &E,
                loaded: Vec<shard::Loaded>,
            ) -> Result<E::Output, Failure> {
                let records = shard::merge(e, loaded)?;
                Ok(e.finish(&records)?)
            }
            let output = match header.experiment {
                Kind::Realizations => {
                    let e = Realizations::new(header, &origin)?;
                    Output::Realizations(Box::new(combine(&e, loaded)?))
                }
                Kind::Topologies => {
                    let e = Topologies::new(header, &origin)?;
                    Output::Topologies(Box::new(combine(&e, loaded)?))
                }
                Kind::Campaign => {
                    Output::Campaign(Box::new(combine(&Campaign::new(header, &origin)?, loaded)?))
                }
                Kind::Security => {
                    let m = SecurityMatrix::new(header, &origin)?;
                    let o = combine(&m, loaded)?;
                    Output::Security(Box::new((m, o)))
                }
            };
            Ok((output, metadata))
        });
        let (output, metadata) = output.map_err(|f| py_error(py, f))?;
        output_out(py, &output, &metadata)
    })
}

/// `sdmg experiment attack`: the three runs, each recorded every `record_every` [s] (5 ms by
/// default); `(experiment, result_json, tables, runs)` with the runs' `(name, summary
/// JSON, time series)`.
#[pyfunction]
#[pyo3(signature = (scenario, record_every))]
fn attack_raw<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    record_every: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = &scenario.inner;
    let record_every = record_interval(record_every, 5e-3, s.control.primary_period)?;
    // The CLI's: the scenario's seed and text, and the runs' interval for their time series.
    let metadata = sdmg_sim::table::provenance(s.seed, scenario.text.as_bytes(), None);
    let series = sdmg_sim::table::provenance(s.seed, scenario.text.as_bytes(), Some(record_every));
    guard(|| {
        let out = py
            .detach(|| attack::run(s, &scenario.origin, record_every))
            .map_err(|e| py_error(py, Failure::Attack(e)))?;
        let runs = PyList::empty(py);
        for (spec, r) in RUNS.iter().zip(&out.runs) {
            let summary = serde_json::to_string(&r.summary)
                .map_err(|e| InternalError::new_err(format!("internal error: JSON: {e}")))?;
            runs.append((spec.name, summary, table_out(py, &r.timeseries, &series)?))?;
        }
        Ok((
            "attack",
            json_text(&out.result)?,
            tables_out(py, "attack", &out.tables(), &metadata)?,
            runs,
        )
            .into_pyobject(py)?
            .into_any())
    })
}

/// Adds the experiments' functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(realizations_raw, m)?)?;
    m.add_function(wrap_pyfunction!(topologies_raw, m)?)?;
    m.add_function(wrap_pyfunction!(campaign_raw, m)?)?;
    m.add_function(wrap_pyfunction!(security_raw, m)?)?;
    m.add_function(wrap_pyfunction!(merge_raw, m)?)?;
    m.add_function(wrap_pyfunction!(attack_raw, m)?)?;
    Ok(())
}
