"""sdmg from Python: scenarios, the voltage-source selection, the power-talk channel's
dimensioning, the co-simulation of DC microgrids under cyber attack, and the experiments.

The Rust core does the work (``sdmg._sdmg``); this module gives it Python types:

>>> import sdmg
>>> s = sdmg.Scenario.example()
>>> sdmg.select(s)["vsc"]
[1, 2, 4, 5]
>>> result = sdmg.simulate(s.with_duration(1.0))
>>> result.timeseries.num_rows            # a pyarrow.Table, the columns of timeseries.csv
1001
>>> r = sdmg.realizations(s, 200)          # sdmg experiment realizations --realizations 200
>>> r.to_pandas("histogram").columns.tolist()
['set', 'count', 'frequency']

See docs/python.md.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any, Literal, Mapping

from . import _sdmg
from ._sdmg import InternalError, Scenario, ScenarioError, ScenarioWarning, SimulationError
from ._convert import ScenarioLike, as_scenario, der_keys, state_keys, summary_keys
from ._experiments import (
    AttackResult,
    CampaignResult,
    ExperimentResult,
    RealizationsResult,
    SecurityResult,
    SweepResult,
    TopologiesResult,
    attack,
    campaign,
    merge,
    realizations,
    security,
    topologies,
)
from ._types import (
    AttackJson,
    CampaignJson,
    DerView,
    Final,
    Period,
    PtchOutput,
    RealizationsJson,
    SecurityJson,
    SelectOutput,
    State,
    Summary,
    TopologiesJson,
)

if TYPE_CHECKING:
    import pandas
    import pyarrow

__all__ = [
    "Scenario",
    "ScenarioLike",
    "ScenarioError",
    "ScenarioWarning",
    "SimulationError",
    "InternalError",
    "select",
    "ptch",
    "simulate",
    "Simulation",
    "SimulationResult",
    "realizations",
    "topologies",
    "attack",
    "campaign",
    "security",
    "merge",
    "ExperimentResult",
    "SweepResult",
    "RealizationsResult",
    "TopologiesResult",
    "AttackResult",
    "CampaignResult",
    "SecurityResult",
    "MODE_NAMES",
    "SelectOutput",
    "PtchOutput",
    "Summary",
    "Period",
    "Final",
    "State",
    "DerView",
    "RealizationsJson",
    "TopologiesJson",
    "AttackJson",
    "CampaignJson",
    "SecurityJson",
]

__version__: str = _sdmg.VERSION

#: The DER modes of the time series' ``mode_<id>`` columns.
MODE_NAMES: tuple[str, ...] = tuple(_sdmg.MODE_NAMES)


def select(scenario: ScenarioLike, *, exhaustive: bool = False) -> SelectOutput:
    """The voltage-source set of ``scenario`` (a :class:`Scenario`, or a path to its TOML
    file) (Alg. 1 with J^cq), as ``sdmg select --json`` prints it: ``vsc``, ``j_cq``,
    ``feasible``, ``optimal``, ``size_bound``, ``j_cq_bound``, ``links`` and ``robust`` (the
    set of DVSSS's robust rule, or None when the scenario does not use it). ``exhaustive`` runs the paper's exhaustive search instead of
    the fast exact one (same answer). Raises ValueError when no set is admissible."""
    out: SelectOutput = json.loads(_sdmg.select_json(as_scenario(scenario), exhaustive))
    return out


def ptch(
    scenario: ScenarioLike | None = None,
    *,
    protocol: Literal["resilient", "paper"] | None = None,
    ders: int | None = None,
    edges: int | None = None,
    target_pc: float | None = None,
    slot: float | None = None,
    bits: int | None = None,
    symbol: float | None = None,
    guard: float | None = None,
    recovery_rounds: int | None = None,
    recovery_window: int | None = None,
    max_sources: int | None = None,
    noise: float | None = None,
    sample_period: float | None = None,
    tertiary_period: float | None = None,
    discovery: float | None = None,
    tag_bits: int | None = None,
) -> PtchOutput:
    """The power-talk channel's dimensioning, as ``sdmg ptch --json`` prints it: the paper's
    six numbers (``backoff_window``, ``p_c``, ``t_dt``, ``t_contention``,
    ``t_contention_free``, ``t_ptch``) always, and ``resilient`` when the protocol is the
    resilient one. Each keyword is the CLI's flag of the same name (``guard`` is
    ``--guard``) and overrides the scenario's value (or the defaults: the paper's nine DERs
    in a full mesh). ``scenario`` is a :class:`Scenario` or a path to its TOML file. Raises
    ValueError with the CLI's message, naming the keyword where the CLI names its flag
    (``tag_bits``, not ``--tag-bits``)."""
    # Every keyword but the scenario goes to the native function by its name.
    flags = dict(locals())
    del flags["scenario"]
    flags["guard_time"] = flags.pop("guard")
    if scenario is not None:
        scenario = as_scenario(scenario)
    origin = f"<scenario {scenario.name!r}>" if scenario is not None else ""
    out: PtchOutput = json.loads(_sdmg.ptch_json(scenario, origin, **flags))
    return out


def _table(columns: Any) -> "pyarrow.Table":
    """The Arrow table of the native columns: each array wraps the vector the run recorded
    into (no copy). A mode column is dictionary-encoded: its indices are the run's codes
    (one byte per row, no copy either) into :data:`MODE_NAMES`, so pandas makes it a
    categorical. The schema carries the metadata of the CLI's ``timeseries.parquet``, each
    field its unit (``sdmg.unit``: ``s``, ``V``, ``A``)."""
    import pyarrow as pa

    from ._experiments import _mode_names, _with_schema

    names, units, floats, modes, n, metadata = columns
    arrays: list[pa.Array] = [
        pa.Array.from_buffers(pa.float64(), n, [None, pa.py_buffer(b)]) for b in floats
    ]
    dictionary = _mode_names()
    for b in modes:
        codes = pa.Array.from_buffers(pa.int8(), n, [None, pa.py_buffer(b)])
        arrays.append(pa.DictionaryArray.from_arrays(codes, dictionary))
    return _with_schema(arrays, names, units, metadata)


class SimulationResult:
    """The outputs of a run, those of ``sdmg simulate``: ``timeseries`` (the columns and
    values of ``timeseries.csv``, as a ``pyarrow.Table``) and ``summary`` (``summary.json``,
    a :class:`Summary`)."""

    __slots__ = ("_columns", "_table", "summary")

    summary: Summary

    def __init__(self, summary_json: str, columns: Any) -> None:
        self.summary = summary_keys(json.loads(summary_json))
        self._columns = columns
        self._table: "pyarrow.Table | None" = None

    @classmethod
    def _of_table(cls, summary_json: str, table: "pyarrow.Table") -> "SimulationResult":
        """A result whose time series is already a table (the attack experiment's runs)."""
        r = cls(summary_json, ([], [], [], [], table.num_rows, []))
        r._table = table
        return r

    @property
    def timeseries(self) -> "pyarrow.Table":
        """``time``, ``v_<bus>``…, ``i_<der>``… (float64) and ``mode_<der>``… ("vsc",
        "csc" or "off", dictionary-encoded strings: categoricals in pandas), one row every
        ``record_every``; the schema's metadata is that of the CLI's
        ``timeseries.parquet`` (``sdmg.version``, ``sdmg.seed``, ``sdmg.scenario_sha256``,
        ``sdmg.record_every``)."""
        if self._table is None:
            self._table = _table(self._columns)
        return self._table

    def to_pandas(self) -> "pandas.DataFrame":
        """The time series as a pandas DataFrame (needs pandas); the modes are categoricals
        of the categories :data:`MODE_NAMES`."""
        return self.timeseries.to_pandas()

    @property
    def periods(self) -> list[Period]:
        """One record per tertiary period (``summary["periods"]``)."""
        return self.summary["periods"]

    @property
    def final(self) -> Final:
        """The state at the end (``summary["final"]``)."""
        return self.summary["final"]

    def __repr__(self) -> str:
        rows = self._columns[4]
        return (
            f"SimulationResult(scenario={self.summary['scenario']!r}, "
            f"duration={self.summary['duration']} s, rows={rows}, "
            f"periods={len(self.summary['periods'])})"
        )


def _failed(e: SimulationError) -> SimulationError:
    """Attaches the partial result (summary and time series) of a run that stopped."""
    summary_json = getattr(e, "summary_json", None)
    columns = getattr(e, "columns", None)
    partial = SimulationResult(summary_json, columns) if summary_json else None
    e.result = partial
    e.summary = partial.summary if partial else None
    return e


def simulate(scenario: ScenarioLike, record_every: float | None = None) -> SimulationResult:
    """Simulates ``scenario`` (a :class:`Scenario`, or a path to its TOML file, read as
    :meth:`Scenario.from_toml` reads it) in time, as ``sdmg simulate`` does (same rows, same
    summary; the summary's DER ids are ``int`` keys).

    ``record_every`` [s] is the interval between rows (``--record-every``): by default 1 ms,
    or every primary period when a step is longer. Raises :class:`SimulationError` when the
    run cannot start or stops early (``e.result`` then holds what was completed)."""
    try:
        summary_json, columns = _sdmg.simulate_raw(as_scenario(scenario), record_every)
    except SimulationError as e:
        raise _failed(e) from None
    return SimulationResult(summary_json, columns)


class Simulation:
    """A run stepped from Python: ``run_until(t)``, ``state()``, ``apply(event)``, then
    ``finish()``. Stepped to the end, it gives the rows and summary of one
    :func:`simulate` call; an applied event makes it the run of the scenario with that
    event appended.

    >>> sim = sdmg.Simulation(sdmg.Scenario.example())
    >>> sim.run_until(5.0)
    >>> sim.state()["bus_voltage"]
    {'bus': 380.0...}
    >>> sim.apply({"kind": "trip", "der": 2})        # at the time reached
    >>> result = sim.finish()
    """

    __slots__ = ("_raw", "scenario")

    scenario: Scenario

    def __init__(self, scenario: ScenarioLike, record_every: float | None = None) -> None:
        self.scenario = as_scenario(scenario)
        try:
            self._raw = _sdmg.RawSimulation(self.scenario, record_every)
        except SimulationError as e:
            raise _failed(e) from None

    @property
    def time(self) -> float:
        """The time reached [s] (a whole number of primary periods)."""
        return self._raw.time

    @property
    def steps(self) -> tuple[int, int]:
        """Steps done, and steps of the whole run."""
        return self._raw.steps

    def run_until(self, t: float) -> None:
        """Runs to time ``t`` [s] (to the nearest step, at most the run's duration; a time
        already reached does nothing). Raises :class:`SimulationError` when the run stops
        early (the state stays that of the stop)."""
        failure = self._raw.run_until(t)
        if failure is not None:
            raise SimulationError(failure)

    def state(self) -> State:
        """The state now: ``time`` [s], ``bus_voltage`` (bus id → V), ``der_current`` (DER
        id → A) and ``der_mode`` (DER id → "vsc", "csc" or "off"); DER ids are ``int``, as
        in :attr:`Scenario.der_ids`."""
        state: State = state_keys(json.loads(self._raw.state_json()))
        return state

    def periods(self) -> list[Period]:
        """The tertiary periods so far, the last one running (DER ids as ``int`` keys)."""
        periods: list[Period] = [der_keys(p) for p in json.loads(self._raw.periods_json())]
        return periods

    def apply(self, event: Mapping[str, Any] | str) -> None:
        """Applies an event from its time on: a dict or the TOML text of one ``[[event]]``
        table's keys, any kind of docs/scenario.md (``load``, ``trip``, ``join``, ``jam``,
        ``forge``, ``replay``, ``insider``, ``delay``; ``interference`` only in the scenario).
        ``at`` defaults to the time reached (in a dict) and may not be earlier. It is validated
        with the scenario and the events applied before: a bad one raises
        :class:`ScenarioError` (file ``<event>``), one in the past ValueError."""
        if not isinstance(event, str):
            event = dict(event)
        self._raw.apply(event)

    def finish(self) -> SimulationResult:
        """Runs the rest of the run and returns its result (the rows from t = 0)."""
        try:
            summary_json, columns = self._raw.finish()
        except SimulationError as e:
            raise _failed(e) from None
        return SimulationResult(summary_json, columns)

    @property
    def finished(self) -> bool:
        """Whether :meth:`finish` was called (the run's state is then gone)."""
        return self._raw.finished

    def __repr__(self) -> str:
        name = self.scenario.name
        try:
            if self._raw.finished:
                return f"Simulation({name!r}, finished)"
            done, total = self._raw.steps
            failure = self._raw.failure
            stopped = "" if failure is None else f", stopped: {failure}"
            return f"Simulation({name!r}, t={self._raw.time} s, step {done}/{total}{stopped})"
        except Exception as e:  # a poisoned run (a panic inside): still a repr
            return f"Simulation({name!r}, unavailable: {e})"
