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
use sdmg_experiments::pipeline::{Job, MAX_THREADS, Outcome, Output, PipelineError};
use sdmg_experiments::shard::{self, Shard};
use sdmg_experiments::{ExperimentError, Header, Request, Source, Sweep};
use serde::Serialize;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Why an experiment gave no output, found without the GIL.
enum Failure {
    Pipeline(PipelineError),
    Attack(AttackError),
    /// The exception the progress callback raised.
    Callback(PyErr),
}

impl<E: Into<PipelineError>> From<E> for Failure {
    fn from(e: E) -> Failure {
        Failure::Pipeline(e.into())
    }
}

/// The Python exception of a failure, with the CLI's message but for the flags it names,
/// which are the keywords ([`keywords`]: `runs must be ...`, not `--runs must be ...`):
/// `ScenarioError` for the scenario, `SimulationError` for a run that cannot start or
/// stopped, `RuntimeError` for a pool that cannot start, `ValueError` for every other bad
/// input (sizes, shards), and the progress callback's own exception.
fn py_error(py: Python<'_>, f: Failure) -> PyErr {
    match f {
        Failure::Pipeline(PipelineError::Experiment(ExperimentError::Scenario(e))) => {
            scenario_error(py, &e)
        }
        Failure::Pipeline(e @ (PipelineError::Experiment(_) | PipelineError::Merge(_))) => {
            PyValueError::new_err(keywords(&e.to_string()))
        }
        Failure::Pipeline(e @ PipelineError::WorstRun(_)) => {
            SimulationError::new_err(e.to_string())
        }
        Failure::Pipeline(e @ PipelineError::Pool { .. }) => {
            pyo3::exceptions::PyRuntimeError::new_err(keywords(&e.to_string()))
        }
        Failure::Pipeline(e @ PipelineError::Json(_)) => {
            InternalError::new_err(format!("internal error: {e}"))
        }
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

/// The thread count: 1 ..= 256, or None for one per core.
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

/// The key-value metadata of an experiment's tables: that of the CLI's Parquet files, the
/// provenance of the experiment of `header` (its seed, its scenario text).
fn header_metadata(header: &Header) -> Vec<(String, String)> {
    sdmg_sim::table::provenance(header.seed, header.scenario.as_bytes(), None)
}

/// The pipeline's job: `threads`, no worst runs (Python hands back no time series of the
/// matrix), `progress`.
fn job<'a>(threads: Option<usize>, progress: &'a (dyn Fn(u64) + Sync)) -> Job<'a> {
    Job {
        threads,
        worst_runs: None,
        progress,
    }
}

/// Sets up the sweep of `request` on `scenario` (with `seed`, or the scenario's) and runs it,
/// or its slice `shard = (k, n)`, without the GIL in a pool of `threads`, calling `progress`
/// (see [`Progress`]); the output, or the shard file's text.
fn execute<'py>(
    py: Python<'py>,
    request: Request,
    scenario: &Scenario,
    seed: Option<u64>,
    shard: Option<(u64, u64)>,
    threads: Option<u64>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (shard, threads, progress) = (shard_of(shard)?, threads_of(threads)?, callback(progress)?);
    let source = Source {
        text: scenario.text.clone(),
        origin: scenario.origin.clone(),
        scenario: scenario.inner.clone(),
    };
    guard(|| {
        let sweep = py
            .detach(|| Sweep::new(&request, source, seed))
            .map_err(|e| py_error(py, e.into()))?;
        let metadata = header_metadata(sweep.header());
        let range = sweep.range(shard);
        let ticks = Progress::new(progress, range.end - range.start);
        let outcome = py.detach(|| sweep.run(shard, &job(threads, &|n| ticks.tick(n))));
        if let Some(e) = ticks.error() {
            return Err(py_error(py, Failure::Callback(e)));
        }
        match outcome.map_err(|e| py_error(py, e.into()))? {
            Outcome::Slice(slice) => Ok(PyString::new(py, &slice.text).into_any()),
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

/// `(experiment, result_json, tables, [])` of `output`, the tables with `metadata`.
fn output_out<'py>(
    py: Python<'py>,
    output: &Output,
    metadata: &[(String, String)],
) -> PyResult<Bound<'py, PyAny>> {
    let kind = output.kind().name();
    let json = output
        .result_json()
        .map_err(|e| InternalError::new_err(format!("internal error: JSON: {e}")))?;
    let runs = PyList::empty(py);
    Ok((
        kind,
        json,
        tables_out(py, kind, &output.tables(), metadata)?,
        runs,
    )
        .into_pyobject(py)?
        .into_any())
}

/// Declares the function of a sweep: `scenario`, the sweep's own arguments (which make its
/// request), then `seed, shard, threads, progress = None`, which every sweep takes.
macro_rules! sweep_function {
    ($(#[doc = $doc:expr])* $name:ident($($arg:ident: $ty:ty),*) => $request:expr) => {
        $(#[doc = $doc])*
        #[pyfunction]
        #[pyo3(signature = (scenario, $($arg,)* seed, shard, threads, progress = None))]
        #[allow(clippy::too_many_arguments)]
        fn $name<'py>(
            py: Python<'py>,
            scenario: &Scenario,
            $($arg: $ty,)*
            seed: Option<u64>,
            shard: Option<(u64, u64)>,
            threads: Option<u64>,
            progress: Option<Bound<'py, PyAny>>,
        ) -> PyResult<Bound<'py, PyAny>> {
            execute(py, $request, scenario, seed, shard, threads, progress)
        }
    };
}

sweep_function! {
    /// `sdmg experiment realizations`: N draws of P_M; the output, or the shard file's text.
    realizations_raw(realizations: u64) => Request::Realizations { realizations }
}

sweep_function! {
    /// `sdmg experiment topologies`: G layouts × N draws; the output, or the shard file's
    /// text.
    topologies_raw(graphs: u64, realizations: u64) => Request::Topologies {
        graphs,
        realizations,
    }
}

sweep_function! {
    /// `sdmg experiment campaign`: N fault variants under both policies; the output, or the
    /// shard file's text.
    campaign_raw(runs: u64, duration: Option<f64>, no_trips: bool) => Request::Campaign {
        runs,
        duration,
        trips: !no_trips,
    }
}

sweep_function! {
    /// `sdmg experiment security`: the attack × defence matrix, N runs per cell; the output,
    /// or the shard file's text.
    security_raw(runs: u64) => Request::Security { runs }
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
            let sweep = Sweep::of_shards(&mut loaded)?;
            let metadata = header_metadata(sweep.header());
            Ok((sweep.merge(loaded, &job(None, &|_| {}))?, metadata))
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
    // Its DVSSS run is of any scenario, whatever the scenario's policy.
    sdmg_sim::fit::check_dvsss(s, &scenario.site).map_err(|e| scenario_error(py, &e))?;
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
    add_functions!(
        m,
        realizations_raw,
        topologies_raw,
        campaign_raw,
        security_raw,
        merge_raw,
        attack_raw,
    );
    Ok(())
}
