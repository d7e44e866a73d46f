//! `sdmg._sdmg`, the native part of the Python package `sdmg` (crates/py/python/sdmg): the
//! scenario format, the selection, the power-talk dimensioning and the co-simulation, with
//! their outputs handed over as JSON text or as one contiguous buffer per column.
//!
//! No panic crosses into Python: every entry point runs under [`guard`], which turns a
//! panic into `sdmg.InternalError` with the panic's message.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::sync::Mutex;

use pyo3::create_exception;
use pyo3::exceptions::{
    PyBaseException, PyOSError, PyRuntimeError, PyTypeError, PyUserWarning, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use sdmg_sim::scenario::{
    CASE_STUDY, ErrorKind, Protocol, ScenarioError as RustScenarioError,
    ScenarioWarning as RustScenarioWarning, Site, Validated,
};
use sdmg_sim::series::columns::Columns;
use sdmg_sim::series::{MODE_NAMES, Schema};
use sdmg_sim::{Options, RunError};

/// Adds each `#[pyfunction]` to the module `m`.
macro_rules! add_functions {
    ($m:expr, $($f:path),+ $(,)?) => {
        $($m.add_function(wrap_pyfunction!($f, $m)?)?;)+
    };
}

mod buffer;
mod experiment;
mod table;

use buffer::Buffer;

create_exception!(
    sdmg,
    ScenarioError,
    PyValueError,
    "A scenario (file, text, dict or event) that is not valid: `str(e)` is the message of the \
     CLI (`file:line:column: key: message`, then the offending line with a caret), and \
     `e.file`, `e.line`, `e.column`, `e.key`, `e.kind` (\"io\", \"syntax\", \"schema\", \
     \"invalid\"), `e.message` and `e.snippet` its parts (None when unknown)."
);
create_exception!(
    sdmg,
    ScenarioWarning,
    PyUserWarning,
    "A valid scenario that a run does not follow as written (a `[[der]] capacity` that \
     `[generation]` never draws): `str(w)` is the CLI's line after `warning: ` \
     (`file:line: key: message`), and `w.file`, `w.line`, `w.key`, `w.message` its parts."
);
create_exception!(
    sdmg,
    SimulationError,
    PyRuntimeError,
    "A run that cannot start (`e.summary` is None) or that stopped early (a numerical \
     blow-up): `e.summary` is then the summary up to that point, `e.timeseries` its rows."
);
create_exception!(
    sdmg,
    InternalError,
    PyRuntimeError,
    "A bug in sdmg (a panic in its Rust code), with the panic's message. Please report it."
);

/// Runs `f`, turning a panic into `InternalError` with the panic's message.
fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".to_owned());
            Err(InternalError::new_err(format!("internal error: {message}")))
        }
    }
}

/// The CLI's message for a scenario error (`CliError::from`): the line, then the snippet.
fn cli_message(e: &RustScenarioError) -> String {
    match e.snippet() {
        Some(snippet) => format!("{e}\n{snippet}"),
        None => e.to_string(),
    }
}

fn kind_name(kind: ErrorKind) -> &'static str {
    match kind {
        ErrorKind::Io(_) => "io",
        ErrorKind::Syntax => "syntax",
        ErrorKind::Schema => "schema",
        _ => "invalid",
    }
}

/// `sdmg.ScenarioError` with its attributes.
fn scenario_error(py: Python<'_>, e: &RustScenarioError) -> PyErr {
    let err = ScenarioError::new_err(cli_message(e));
    let value = err.value(py);
    let set = || -> PyResult<()> {
        value.setattr("file", e.origin())?;
        value.setattr("line", e.line())?;
        value.setattr("column", e.column())?;
        value.setattr("key", e.key())?;
        value.setattr("kind", kind_name(e.kind()))?;
        value.setattr("message", e.message())?;
        value.setattr("snippet", e.snippet())?;
        Ok(())
    };
    match set() {
        Ok(()) => err,
        Err(other) => other,
    }
}

/// `sdmg.ScenarioWarning` with its attributes.
fn scenario_warning<'py>(
    py: Python<'py>,
    w: &RustScenarioWarning,
) -> PyResult<Bound<'py, PyBaseException>> {
    let value = ScenarioWarning::new_err(w.to_string())
        .into_value(py)
        .into_bound(py);
    value.setattr("file", &w.origin)?;
    value.setattr("line", w.line)?;
    value.setattr("key", &w.key)?;
    value.setattr("message", &w.message)?;
    Ok(value)
}

fn json_loads<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// `json.dumps(value)`, with numpy's values taken as the Python values they hold: an object
/// that `json` cannot write but that has `tolist()` (a numpy array or scalar) or `item()` is
/// written as what that returns. numpy itself is never imported.
fn json_dumps(py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<String> {
    let kwargs = PyDict::new(py);
    kwargs.set_item("default", wrap_pyfunction!(json_default, py)?)?;
    py.import("json")?
        .call_method("dumps", (value,), Some(&kwargs))?
        .extract::<String>()
}

/// The `default=` of [`json_dumps`]: `o.tolist()` or `o.item()` (numpy arrays, numpy ints,
/// floats and bools), else json's own TypeError.
#[pyfunction]
fn json_default<'py>(o: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    for method in ["tolist", "item"] {
        if let Ok(f) = o.getattr(method)
            && f.is_callable()
        {
            let v = f.call0()?;
            // A value that converts to itself would recurse for ever.
            if !v.is(o) {
                return Ok(v);
            }
        }
    }
    Err(PyTypeError::new_err(format!(
        "Object of type {} is not JSON serializable",
        o.get_type().name()?
    )))
}

fn to_json<T: serde::Serialize>(value: &T) -> PyResult<String> {
    serde_json::to_string(value)
        .map_err(|e| InternalError::new_err(format!("internal error: JSON: {e}")))
}

/// A JSON value as a TOML value: objects are tables, `null` has no TOML form.
fn json_to_toml(v: serde_json::Value, path: &str) -> Result<toml::Value, String> {
    use serde_json::Value as J;
    Ok(match v {
        J::Null => {
            return Err(format!(
                "{path}: None has no TOML form; leave the key out instead"
            ));
        }
        J::Bool(b) => toml::Value::Boolean(b),
        J::Number(n) => match n.as_i64() {
            Some(i) => toml::Value::Integer(i),
            None => match n.as_f64() {
                Some(x) if n.is_f64() => toml::Value::Float(x),
                _ => {
                    return Err(format!(
                        "{path}: the integer {n} does not fit TOML's 64 bits"
                    ));
                }
            },
        },
        J::String(s) => toml::Value::String(s),
        J::Array(items) => toml::Value::Array(
            items
                .into_iter()
                .map(|x| json_to_toml(x, path))
                .collect::<Result<_, _>>()?,
        ),
        J::Object(map) => toml::Value::Table(json_object_to_table(map, path)?),
    })
}

fn json_object_to_table(
    map: serde_json::Map<String, serde_json::Value>,
    path: &str,
) -> Result<toml::Table, String> {
    let mut table = toml::Table::new();
    for (k, v) in map {
        let inner = if path.is_empty() {
            k.clone()
        } else {
            format!("{path}.{k}")
        };
        table.insert(k, json_to_toml(v, &inner)?);
    }
    Ok(table)
}

/// A Python dict (anything `json.dumps` takes) as a TOML table.
fn dict_to_table(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<toml::Table> {
    if !d.is_instance_of::<PyDict>() {
        return Err(PyTypeError::new_err(format!(
            "expected a dict, got {}",
            d.get_type().name()?
        )));
    }
    let text = json_dumps(py, d)?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| PyValueError::new_err(format!("not JSON-like data: {e}")))?;
    let serde_json::Value::Object(map) = value else {
        return Err(PyTypeError::new_err("expected a dict"));
    };
    json_object_to_table(map, "").map_err(PyValueError::new_err)
}

/// TOML text as JSON text (tables become objects).
fn toml_to_json(text: &str) -> PyResult<String> {
    let table: toml::Table = toml::from_str(text)
        .map_err(|e| InternalError::new_err(format!("internal error: canonical TOML: {e}")))?;
    to_json(&table)
}

/// A validated scenario of sdmg (the TOML format of docs/scenario.md).
#[pyclass(module = "sdmg", frozen, eq)]
#[derive(Clone)]
pub struct Scenario {
    inner: sdmg_sim::scenario::Scenario,
    /// What its validation warned of, in file order.
    warnings: Vec<RustScenarioWarning>,
    /// The TOML text it was read from: an experiment's header carries it (shard files), as
    /// the CLI's carries the file's text.
    text: String,
    /// Names it in messages: the file, `<string>`, `<dict>`, `<embedded case study>`.
    origin: String,
    /// Where the power-talk channel's fit reports in its text (`sdmg_sim::fit`).
    site: Site,
}

/// Equal when every validated value is (the text may differ in comments and layout).
impl PartialEq for Scenario {
    fn eq(&self, other: &Scenario) -> bool {
        self.inner == other.inner
    }
}

/// Whether a `str` given where a path or TOML text is accepted is a path: one line (no
/// newline) that names an existing file, ends in `.toml`, or has no `=` (every scenario's
/// TOML text has a key). A mistyped path is then reported as a file that cannot be read,
/// naming it, rather than as TOML that does not parse.
fn looks_like_path(s: &str) -> bool {
    !s.contains('\n')
        && !s.trim().is_empty()
        && (s.ends_with(".toml") || !s.contains('=') || Path::new(s).is_file())
}

impl Scenario {
    /// The scenario of the file `p`, named by its path in messages.
    fn read(py: Python<'_>, p: &str) -> PyResult<Scenario> {
        // Parsed first, as the CLI does: it reports unreadable files with their name.
        let v = Validated::from_path(Path::new(p)).map_err(|e| scenario_error(py, &e))?;
        let text = std::fs::read_to_string(p)
            .map_err(|e| PyOSError::new_err(format!("{p}: cannot read file: {e}")))?;
        Ok(Scenario {
            inner: v.scenario,
            warnings: v.warnings,
            site: v.site,
            text,
            origin: Path::new(p).display().to_string(),
        })
    }

    /// The scenario of `text`, named `origin` in messages.
    fn parse(py: Python<'_>, text: String, origin: &str) -> PyResult<Scenario> {
        Validated::from_toml_str(&text, origin)
            .map(|v| Scenario {
                inner: v.scenario,
                warnings: v.warnings,
                site: v.site,
                text,
                origin: origin.to_owned(),
            })
            .map_err(|e| scenario_error(py, &e))
    }

    /// Raises `ScenarioError` at its text's line when its power-talk channel does not fit
    /// the tertiary period (`sdmg_sim::fit::check`): what a simulation needs.
    fn check_channel(&self, py: Python<'_>) -> PyResult<()> {
        sdmg_sim::fit::check(&self.inner, &self.site).map_err(|e| scenario_error(py, &e))
    }

    /// The scenario, after `warnings.warn` of each of its warnings: what a user's file, text
    /// or dict becomes (a copy or an unpickled one is not warned of again).
    fn warned(self, py: Python<'_>) -> PyResult<Scenario> {
        let warn = py.import("warnings")?.getattr("warn")?;
        for w in &self.warnings {
            warn.call1((scenario_warning(py, w)?,))?;
        }
        Ok(self)
    }
}

#[pymethods]
impl Scenario {
    /// The paper's case study (`sdmg example`).
    #[staticmethod]
    fn example(py: Python<'_>) -> PyResult<Scenario> {
        // The CLI's `<embedded case study>`: an experiment on it has the CLI's header.
        guard(|| Scenario::parse(py, CASE_STUDY.to_owned(), "<embedded case study>"))
    }

    /// The commented TOML text of the case study, as `sdmg example` prints it.
    #[staticmethod]
    fn example_toml() -> &'static str {
        CASE_STUDY
    }

    /// A scenario from a file (an `os.PathLike`, or a `str` that looks like a path: see
    /// [`looks_like_path`]) or from TOML text. Raises `ScenarioError`; a path that names no
    /// readable file is one of kind "io" naming the path, never a TOML syntax error.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path_or_text: &Bound<'_, PyAny>) -> PyResult<Scenario> {
        let os = py.import("os")?;
        if path_or_text.is_instance(&os.getattr("PathLike")?)? {
            return Scenario::from_file(py, path_or_text);
        }
        let Ok(s) = path_or_text.cast::<PyString>() else {
            return Err(PyTypeError::new_err(format!(
                "from_toml takes a path or TOML text, got {}",
                path_or_text.get_type().name()?
            )));
        };
        let s = s.to_str()?.to_owned();
        if looks_like_path(&s) {
            guard(|| Scenario::read(py, &s))?.warned(py)
        } else {
            guard(|| Scenario::parse(py, s, "<string>"))?.warned(py)
        }
    }

    /// A scenario from the TOML file at `path` (a `str` or `os.PathLike`), as the CLI reads
    /// its `--scenario`: messages name the file. Raises `ScenarioError`.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: &Bound<'_, PyAny>) -> PyResult<Scenario> {
        let p = py
            .import("os")?
            .call_method1("fspath", (path,))
            .map_err(|_| {
                PyTypeError::new_err(format!(
                    "from_file takes a path (str or os.PathLike), got {}",
                    path.get_type()
                        .name()
                        .map(|n| n.to_string())
                        .unwrap_or_default()
                ))
            })?
            .extract::<String>()?;
        guard(|| Scenario::read(py, &p))?.warned(py)
    }

    /// A scenario from a dict of the TOML's tables and keys (as `to_dict` gives; tables are
    /// dicts, arrays of tables lists of dicts). It is written as TOML and parsed: a message's
    /// line counts in that text (file `<dict>`), its key names the offending entry.
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Scenario> {
        let table = dict_to_table(py, d)?;
        guard(|| {
            let text = toml::to_string(&table).map_err(|e| {
                PyValueError::new_err(format!("cannot write the dict as TOML: {e}"))
            })?;
            Scenario::parse(py, text, "<dict>")
        })?
        .warned(py)
    }

    /// The canonical TOML: every key explicit, defaults included; `from_toml` of it gives
    /// an equal scenario.
    fn to_toml(&self) -> PyResult<String> {
        guard(|| Ok(self.inner.to_toml()))
    }

    /// The canonical TOML as a dict (`from_dict` of it gives an equal scenario).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let json = guard(|| toml_to_json(&self.inner.to_toml()))?;
        json_loads(py, &json)
    }

    /// The TOML text it was read from (the file's, the case study's commented text, or the
    /// text written from a dict); the experiments' shard files carry it.
    #[getter]
    fn text(&self) -> &str {
        &self.text
    }

    /// What its validation warned of (each also raised through `warnings.warn` when it was
    /// read), as `ScenarioWarning`s in file order.
    #[getter]
    fn warnings<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyBaseException>>> {
        self.warnings
            .iter()
            .map(|w| scenario_warning(py, w))
            .collect()
    }

    /// What names it in messages: the file, `<string>`, `<dict>`, `<embedded case study>`.
    #[getter]
    fn origin(&self) -> &str {
        &self.origin
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The seed of every random stream.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    /// The length of the run [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.run.duration
    }

    /// T^pc, the integration step [s].
    #[getter]
    fn primary_period(&self) -> f64 {
        self.inner.control.primary_period
    }

    /// The DER ids, ascending.
    #[getter]
    fn der_ids(&self) -> Vec<u32> {
        self.inner.ders.iter().map(|d| d.id).collect()
    }

    /// The bus ids, in scenario order.
    #[getter]
    fn bus_ids(&self) -> Vec<String> {
        self.inner.grid.buses.iter().map(|b| b.id.clone()).collect()
    }

    /// A copy with the run's length set to `duration` [s] (> 0).
    fn with_duration(&self, py: Python<'_>, duration: f64) -> PyResult<Scenario> {
        let mut table: toml::Table = toml::from_str(&self.inner.to_toml())
            .map_err(|e| InternalError::new_err(format!("internal error: {e}")))?;
        let mut run = toml::Table::new();
        run.insert("duration".into(), toml::Value::Float(duration));
        table.insert("run".into(), toml::Value::Table(run));
        guard(|| {
            let text = toml::to_string(&table)
                .map_err(|e| InternalError::new_err(format!("internal error: {e}")))?;
            Scenario::parse(py, text, "<with_duration>")
        })
    }

    /// The scenario of `text` named `origin` (what pickling a scenario stores).
    #[staticmethod]
    fn _from_text(py: Python<'_>, text: String, origin: &str) -> PyResult<Scenario> {
        guard(|| Scenario::parse(py, text, origin))
    }

    /// Pickles as its text and origin (Dask and multiprocessing send scenarios to workers
    /// so): the copy is equal and gives the same experiment headers.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String, String))> {
        let this = slf.get();
        Ok((
            slf.get_type().getattr("_from_text")?,
            (this.text.clone(), this.origin.clone()),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, ders={}, buses={}, duration={} s)",
            self.inner.name,
            self.inner.ders.len(),
            self.inner.grid.buses.len(),
            self.inner.run.duration
        )
    }
}

/// A message of the library, which names the CLI's flags (`--runs must be ...`), as Python
/// says it: each flag as the keyword argument of the same name (`runs must be ...`,
/// `--tag-bits` as `tag_bits`, `--protocol paper` as `protocol="paper"`, `--shard K/N` as
/// `shard=(k, n)`). The CLI keeps its flags; only what Python raises is rewritten.
pub(crate) fn keywords(message: &str) -> String {
    let mut out = message
        .replace("--protocol paper", "protocol=\"paper\"")
        .replace("--protocol resilient", "protocol=\"resilient\"")
        .replace("--shard K/N", "shard=(k, n)")
        .replace(
            "pass --duration to override it",
            "pass duration= to override it",
        );
    // Longest first: `--recovery-rounds` before a shorter flag it starts with.
    let mut flags = [
        "realizations",
        "graphs",
        "runs",
        "duration",
        "no-trips",
        "seed",
        "shard",
        "threads",
        "record-every",
        "protocol",
        "ders",
        "edges",
        "target-pc",
        "slot",
        "bits",
        "symbol",
        "guard",
        "recovery-rounds",
        "recovery-window",
        "noise",
        "sample-period",
        "tertiary-period",
        "discovery",
        "tag-bits",
    ];
    flags.sort_by_key(|f| std::cmp::Reverse(f.len()));
    for flag in flags {
        out = replace_flag(&out, flag);
    }
    out
}

/// `--flag` replaced by its keyword wherever it stands as a whole flag (not followed by
/// another letter, digit or `-`).
fn replace_flag(text: &str, flag: &str) -> String {
    let pattern = format!("--{flag}");
    let keyword = flag.replace('-', "_");
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(&pattern) {
        let after = &rest[at + pattern.len()..];
        let whole = !after
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        out.push_str(&rest[..at]);
        out.push_str(if whole { &keyword } else { &pattern });
        rest = after;
    }
    out.push_str(rest);
    out
}

/// `sdmg select --json` as JSON text.
/// The JSON Schema of `summary.json`, derived from the Rust types that write it.
#[pyfunction]
fn summary_schema_json() -> String {
    sdmg_sim::summary::json_schema().to_string()
}

/// The JSON Schema of `experiment`'s `result.json` (derived from its Rust type) as JSON text.
#[pyfunction]
fn result_schema_json(experiment: &str) -> PyResult<String> {
    sdmg_experiments::schema::result_schema(experiment)
        .map(|s| s.to_string())
        .ok_or_else(|| no_experiment(experiment))
}

/// The schemas of `experiment`'s tables, in file order, as JSON text: a list of
/// `{experiment, name, about, columns: [{name, type, unit, meaning}]}`.
#[pyfunction]
fn table_schemas_json(experiment: &str) -> PyResult<String> {
    let tables: Vec<_> = sdmg_experiments::schema::tables_of(experiment).collect();
    if tables.is_empty() {
        return Err(no_experiment(experiment));
    }
    to_json(&tables)
}

fn no_experiment(name: &str) -> PyErr {
    PyValueError::new_err(format!(
        "no experiment {name:?}: the experiments are {}",
        sdmg_experiments::schema::EXPERIMENTS.join(", ")
    ))
}

#[pyfunction]
#[pyo3(signature = (scenario, exhaustive = false))]
fn select_json(py: Python<'_>, scenario: &Scenario, exhaustive: bool) -> PyResult<String> {
    guard(|| {
        let s = &scenario.inner;
        // Selection runs no power-talk channel: one that would not fit is only a warning.
        if let Some(w) = sdmg_sim::fit::warning(s, &scenario.site) {
            let warn = py.import("warnings")?.getattr("warn")?;
            warn.call1((scenario_warning(py, &w)?,))?;
        }
        let (problem, chosen) = sdmg_sim::selection::select_nominal(s, exhaustive)
            .map_err(|e| PyValueError::new_err(format!("{}: {e}", s.name)))?;
        to_json(&sdmg_sim::selection::SelectOutput::new(
            s, &problem, &chosen,
        ))
    })
}

/// `sdmg ptch --json` as JSON text; `scenario_origin` names the scenario in messages, and
/// each keyword is the flag of its name (`guard_time` is `--guard`).
#[pyfunction]
#[pyo3(signature = (scenario, scenario_origin, *, protocol, ders, edges, target_pc, slot, bits, symbol, guard_time, recovery_rounds, recovery_window, max_sources, noise, sample_period, tertiary_period, discovery, tag_bits))]
#[allow(clippy::too_many_arguments)]
fn ptch_json(
    scenario: Option<&Scenario>,
    scenario_origin: &str,
    protocol: Option<&str>,
    ders: Option<usize>,
    edges: Option<usize>,
    target_pc: Option<f64>,
    slot: Option<f64>,
    bits: Option<u32>,
    symbol: Option<f64>,
    guard_time: Option<f64>,
    recovery_rounds: Option<u32>,
    recovery_window: Option<u32>,
    max_sources: Option<u32>,
    noise: Option<f64>,
    sample_period: Option<f64>,
    tertiary_period: Option<f64>,
    discovery: Option<f64>,
    tag_bits: Option<u32>,
) -> PyResult<String> {
    let protocol = match protocol {
        None => None,
        Some("resilient") => Some(Protocol::Resilient),
        Some("paper") => Some(Protocol::Paper),
        Some(other) => {
            return Err(PyValueError::new_err(format!(
                "protocol: expected \"resilient\" or \"paper\", got {other:?}"
            )));
        }
    };
    let req = sdmg_sim::ptch::Request {
        protocol,
        ders,
        edges,
        target_pc,
        slot,
        bits,
        symbol,
        guard: guard_time,
        recovery_rounds,
        recovery_window,
        max_sources,
        noise,
        sample_period,
        tertiary_period,
        discovery,
        tag_bits,
    };
    guard(|| {
        let with = scenario.map(|s| (&s.inner, scenario_origin));
        let (_, _, out) = sdmg_sim::ptch::dimension_request(&req, with)
            .map_err(|e| PyValueError::new_err(keywords(&e)))?;
        to_json(&out)
    })
}

/// The interval between rows: as the CLI's `--record-every` (`default` [s], or every
/// primary period when a step is longer).
fn record_interval(given: Option<f64>, default: f64, h: f64) -> PyResult<f64> {
    match given {
        Some(x) if x.is_finite() && x >= h => Ok(x),
        Some(x) => Err(PyValueError::new_err(format!(
            "record_every must be a duration of at least one primary period ({h} s), got {x}"
        ))),
        None => Ok(if default >= h { default } else { h }),
    }
}

/// The key-value metadata of a time series of `scenario` recorded every `record_every` [s]:
/// that of the CLI's `timeseries.parquet` ([`sdmg_sim::table::provenance`] of the seed and
/// of the scenario's text, the file's for a scenario read from one).
fn series_metadata(scenario: &Scenario, record_every: f64) -> Vec<(String, String)> {
    sdmg_sim::table::provenance(
        scenario.inner.seed,
        scenario.text.as_bytes(),
        Some(record_every),
    )
}

/// The columns as Python objects: (names, units (`s`, `V`, `A`, empty for a mode), f64
/// columns, mode columns as codes into MODE_NAMES, rows, metadata). Each column is a
/// [`buffer::Buffer`] that owns the recorded vector: no copy at all.
fn columns_out<'py>(
    py: Python<'py>,
    buses: &[String],
    ids: &[u32],
    mut cols: Columns,
    metadata: &[(String, String)],
) -> PyResult<Bound<'py, PyAny>> {
    cols.unstage();
    let rows = cols.len();
    let (names, units): (Vec<String>, Vec<&str>) = Schema { buses, ders: ids }
        .columns()
        .into_iter()
        .map(|(name, q)| (name, q.unit()))
        .unzip();
    let floats = PyList::empty(py);
    for c in std::iter::once(cols.time)
        .chain(cols.voltage)
        .chain(cols.current)
    {
        floats.append(Buffer::f64(c))?;
    }
    let modes = PyList::empty(py);
    for c in cols.modes {
        modes.append(Buffer::u8(c))?;
    }
    Ok((names, units, floats, modes, rows, metadata.to_vec())
        .into_pyobject(py)?
        .into_any())
}

/// A run: the summary as JSON text, the columns, and the failure's message (None when the
/// run completed).
fn run_error(py: Python<'_>, e: &RunError, partial: Option<(String, Bound<'_, PyAny>)>) -> PyErr {
    let err = SimulationError::new_err(e.to_string());
    let value = err.value(py);
    let (summary, columns) = match partial {
        Some((s, c)) => (Some(s), Some(c)),
        None => (None, None),
    };
    let set = || -> PyResult<()> {
        value.setattr("summary_json", summary)?;
        value.setattr("columns", columns)?;
        Ok(())
    };
    match set() {
        Ok(()) => err,
        Err(other) => other,
    }
}

/// Simulates `scenario`: (summary JSON, columns). Raises SimulationError.
#[pyfunction]
#[pyo3(signature = (scenario, record_every = None))]
fn simulate_raw<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    record_every: Option<f64>,
) -> PyResult<(String, Bound<'py, PyAny>)> {
    let s = &scenario.inner;
    scenario.check_channel(py)?;
    let record_every = record_interval(record_every, 1e-3, s.control.primary_period)?;
    let metadata = series_metadata(scenario, record_every);
    let outcome = guard(|| {
        py.detach(|| {
            let sim = sdmg_sim::Simulation::new(s, &Options { record_every });
            Ok(sim.map(|sim| {
                let (buses, ids) = sim.columns();
                let mut cols = Columns::new(buses.len(), ids.len());
                cols.reserve(sim.rows_left());
                let r = sim.finish(&mut cols, &mut |_: u64, _: u64| {});
                (buses, ids, cols, r)
            }))
        })
    })?;
    match outcome {
        Err(e) => Err(run_error(py, &e, None)),
        Ok((buses, ids, cols, Ok(summary))) => Ok((
            to_json(&summary)?,
            columns_out(py, &buses, &ids, cols, &metadata)?,
        )),
        Ok((buses, ids, cols, Err(failure))) => {
            let partial = match &failure.partial {
                Some(summary) => Some((
                    to_json(summary)?,
                    columns_out(py, &buses, &ids, cols, &metadata)?,
                )),
                None => None,
            };
            Err(run_error(py, &failure.error, partial))
        }
    }
}

/// A run in progress (`sdmg.Simulation` wraps it).
#[pyclass(module = "sdmg._sdmg")]
pub struct RawSimulation {
    inner: Mutex<Stepping>,
}

struct Stepping {
    /// `None` once finished.
    sim: Option<sdmg_sim::Simulation>,
    cols: Columns,
    buses: Vec<String>,
    ids: Vec<u32>,
    /// The time series' metadata ([`series_metadata`]).
    metadata: Vec<(String, String)>,
}

fn finished() -> PyErr {
    PyRuntimeError::new_err("the simulation is finished (finish() was called)")
}

impl RawSimulation {
    /// Runs `f` on the state, the lock held (a panic inside only poisons this simulation).
    fn with<T>(&self, f: impl FnOnce(&mut Stepping) -> PyResult<T>) -> PyResult<T> {
        let mut guard_ = self
            .inner
            .lock()
            .map_err(|_| InternalError::new_err("internal error: an earlier call panicked"))?;
        guard(|| f(&mut guard_))
    }
}

#[pymethods]
impl RawSimulation {
    #[new]
    #[pyo3(signature = (scenario, record_every = None))]
    fn new(py: Python<'_>, scenario: &Scenario, record_every: Option<f64>) -> PyResult<Self> {
        let s = &scenario.inner;
        scenario.check_channel(py)?;
        let record_every = record_interval(record_every, 1e-3, s.control.primary_period)?;
        let sim = guard(|| Ok(sdmg_sim::Simulation::new(s, &Options { record_every })))?
            .map_err(|e| run_error(py, &e, None))?;
        let (buses, ids) = sim.columns();
        let mut cols = Columns::new(buses.len(), ids.len());
        cols.reserve(sim.rows_left());
        Ok(RawSimulation {
            inner: Mutex::new(Stepping {
                cols,
                sim: Some(sim),
                buses,
                ids,
                metadata: series_metadata(scenario, record_every),
            }),
        })
    }

    /// Whether `finish()` was called (the run is then gone).
    #[getter]
    fn finished(&self) -> PyResult<bool> {
        self.with(|s| Ok(s.sim.is_none()))
    }

    /// Why the run stopped early (a numerical blow-up), None while it goes on or once
    /// finished.
    #[getter]
    fn failure(&self) -> PyResult<Option<String>> {
        self.with(|s| {
            Ok(s.sim
                .as_ref()
                .and_then(|sim| sim.failure().map(|e| e.to_string())))
        })
    }

    /// The time reached [s].
    #[getter]
    fn time(&self) -> PyResult<f64> {
        self.with(|s| Ok(s.sim.as_ref().ok_or_else(finished)?.time()))
    }

    /// Steps done, and of the whole run.
    #[getter]
    fn steps(&self) -> PyResult<(u64, u64)> {
        self.with(|s| {
            let sim = s.sim.as_ref().ok_or_else(finished)?;
            Ok((sim.steps(), sim.total_steps()))
        })
    }

    /// Runs to `t` [s]; the failure's message if the run stopped early.
    fn run_until(&self, py: Python<'_>, t: f64) -> PyResult<Option<String>> {
        self.with(|s| {
            let sim = s.sim.as_mut().ok_or_else(finished)?;
            let cols = &mut s.cols;
            py.detach(|| sim.run_until(t, cols));
            Ok(sim.failure().map(|e| e.to_string()))
        })
    }

    /// The state now as JSON text.
    fn state_json(&self) -> PyResult<String> {
        self.with(|s| to_json(&s.sim.as_ref().ok_or_else(finished)?.state()))
    }

    /// The periods so far as JSON text.
    fn periods_json(&self) -> PyResult<String> {
        self.with(|s| to_json(&s.sim.as_ref().ok_or_else(finished)?.periods()))
    }

    /// Applies an event given as a dict or as TOML text of one `[[event]]` table.
    fn apply(&self, py: Python<'_>, event: &Bound<'_, PyAny>) -> PyResult<()> {
        let table = if let Ok(text) = event.cast::<PyString>() {
            Err(text.to_str()?.to_owned())
        } else {
            Ok(dict_to_table(py, event)?)
        };
        self.with(|s| {
            let sim = s.sim.as_mut().ok_or_else(finished)?;
            let parsed = match table {
                Ok(table) => sim.event_from_table(table),
                Err(text) => sim.event_from_toml(&text),
            };
            let e = parsed.map_err(|e| scenario_error(py, &e))?;
            sim.apply(e).map_err(PyValueError::new_err)
        })
    }

    /// Runs the rest and returns (summary JSON, columns); raises SimulationError.
    fn finish<'py>(&self, py: Python<'py>) -> PyResult<(String, Bound<'py, PyAny>)> {
        self.with(|s| {
            let sim = s.sim.take().ok_or_else(finished)?;
            let cols = &mut s.cols;
            let r = py.detach(|| sim.finish(cols, &mut |_: u64, _: u64| {}));
            let out = columns_out(py, &s.buses, &s.ids, s.cols.take(), &s.metadata)?;
            match r {
                Ok(summary) => Ok((to_json(&summary)?, out)),
                Err(failure) => {
                    let partial = match &failure.partial {
                        Some(p) => Some((to_json(p)?, out)),
                        None => None,
                    };
                    Err(run_error(py, &failure.error, partial))
                }
            }
        })
    }
}

/// Panics with `message` under [`guard`], as a bug in the Rust code would: for the test that
/// no panic crosses into Python.
#[pyfunction]
fn _panic_for_test(message: &str) -> PyResult<()> {
    guard(|| panic!("{message}"))
}

#[pymodule]
fn _sdmg(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ScenarioWarning", py.get_type::<ScenarioWarning>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add("MODE_NAMES", MODE_NAMES.to_vec())?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Scenario>()?;
    m.add_class::<RawSimulation>()?;
    m.add_class::<Buffer>()?;
    add_functions!(
        m,
        select_json,
        summary_schema_json,
        result_schema_json,
        table_schemas_json,
        ptch_json,
        simulate_raw,
        buffer::mode_strings_raw,
        _panic_for_test,
    );
    experiment::register(m)?;
    Ok(())
}
