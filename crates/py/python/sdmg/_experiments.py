"""The experiments of ``sdmg experiment`` from Python: ``realizations``, ``topologies``,
``attack``, ``campaign`` and ``security``, their shards and ``merge``.

Each function is the CLI's subcommand of the same name with its flags as keywords (the same
defaults) and without its files: the Rust core runs the experiment (without the GIL) and
hands back ``result.json`` (the CLI's bytes, :attr:`ExperimentResult.result_json`) and the
tables the CLI writes as ``NAME.csv`` (:attr:`ExperimentResult.tables`, ``pyarrow.Table``\\ s
made from the native buffers). ``shard=(k, n)`` computes only the k-th of n slices and
returns the text of the shard file ``sdmg experiment X --shard k/n`` writes; :func:`merge`
combines the shards of one sweep into the result of a single run, byte for byte.

Errors name the keywords where the CLI names its flags (``runs must be between 1 and …``,
where the CLI says ``--runs``). ``progress=`` takes a callable ``progress(done, total)``,
called as the sweep's records are done.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import (
    TYPE_CHECKING,
    Any,
    Callable,
    Generic,
    Iterable,
    Mapping,
    TypedDict,
    TypeVar,
    Unpack,
    overload,
)

from . import _sdmg
from ._convert import ScenarioLike, as_scenario
from ._sdmg import Scenario, SimulationError
from ._types import AttackJson, CampaignJson, RealizationsJson, SecurityJson, TopologiesJson

if TYPE_CHECKING:
    import pandas
    import pyarrow

    from . import SimulationResult
    # A table as the native side hands it over: (rows, [(name, type, validity, data,
    # offsets)]).
    from ._sdmg import _Table as _RawTable


#: A progress callback: ``progress(done, total)``.
Progress = Callable[[int, int], object]


def _mode_names() -> "pyarrow.Array":
    """The dictionary of the mode columns: ``MODE_NAMES``, the codes' order."""
    import pyarrow as pa

    return pa.array(_sdmg.MODE_NAMES, pa.string())


def _with_schema(
    arrays: list["pyarrow.Array"],
    names: list[str],
    units: list[str],
    metadata: list[tuple[str, str]],
) -> "pyarrow.Table":
    """The table of ``arrays``: each field named and carrying its unit as the field metadata
    ``sdmg.unit`` (none without a unit), the schema the key-value ``metadata``."""
    import pyarrow as pa

    fields = [
        pa.field(name, a.type, metadata={"sdmg.unit": unit} if unit else None)
        for name, a, unit in zip(names, arrays, units, strict=True)
    ]
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields, metadata=dict(metadata)))


def _arrow(raw: _RawTable, *, modes: bool = False) -> "pyarrow.Table":
    """The Arrow table of a native table: one buffer per column, no copy per value; a set
    of DER ids is a ``list<int64>``. With ``modes`` (a time series), the ``mode_<der>``
    columns are dictionary-encoded as those of :func:`sdmg.simulate`. The schema carries the
    metadata of the CLI's Parquet file, each field its unit (``sdmg.unit``)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    types = {
        "f64": pa.float64(),
        "u64": pa.uint64(),
        "i64": pa.int64(),
        "bool": pa.bool_(),
        "str": pa.string(),
        "large_str": pa.large_string(),
    }
    rows, columns, metadata = raw
    arrays = []
    for name, ty, validity, data, offsets, _ in columns:
        valid = None if validity is None else pa.py_buffer(validity)
        if ty == "list_i64":
            assert offsets is not None
            ids = pa.Array.from_buffers(pa.int64(), len(data) // 8, [None, pa.py_buffer(data)])
            arrays.append(
                pa.Array.from_buffers(
                    pa.list_(pa.int64()), rows, [valid, pa.py_buffer(offsets)], children=[ids]
                )
            )
            continue
        buffers = [valid, pa.py_buffer(data)]
        if offsets is not None:
            buffers = [valid, pa.py_buffer(offsets), pa.py_buffer(data)]
        array = pa.Array.from_buffers(types[ty], rows, buffers)
        if modes and name.startswith("mode_"):
            dictionary = _mode_names()
            codes = pc.index_in(array, value_set=dictionary).cast(pa.int8())
            array = pa.DictionaryArray.from_arrays(codes, dictionary)
        arrays.append(array)
    return _with_schema(arrays, [c[0] for c in columns], [c[5] for c in columns], metadata)


#: The typed dict of an experiment's ``result.json``.
_Json = TypeVar("_Json", bound=Mapping[str, object])


class ExperimentResult(Generic[_Json]):
    """What an experiment gives, the outputs of ``sdmg experiment X --out DIR`` but the
    plots: ``result`` (``result.json`` as a typed dict, from the library's typed result),
    ``result_json`` (its text, the CLI's bytes) and ``tables`` (name → ``pyarrow.Table``,
    the columns and values of ``DIR/NAME.csv``)."""

    __slots__ = ("experiment", "result_json", "_raw", "_tables", "_result")

    #: "realizations", "topologies", "attack", "campaign" or "security"
    experiment: str
    #: ``result.json``'s text, byte for byte the CLI's
    result_json: str

    def __init__(self, experiment: str, result_json: str, tables: list[tuple[str, _RawTable]]) -> None:
        self.experiment = experiment
        self.result_json = result_json
        self._raw = tables
        self._tables: dict[str, "pyarrow.Table"] | None = None
        self._result: _Json | None = None

    @property
    def result(self) -> _Json:
        """``result.json`` as a typed dict (``sdmg.RealizationsJson``…: the keys of the
        library's typed result of this experiment, see docs/experiments.md)."""
        if self._result is None:
            self._result = json.loads(self.result_json)
        return self._result

    @property
    def tables(self) -> dict[str, "pyarrow.Table"]:
        """Every table by name, in the CLI's file order (``histogram``, ``cdf``…): float64,
        uint64, bool and string columns, and ``list<int64>`` for a set of DER ids (the CSV's
        ``{1, 2, 4}``); a value the CSV leaves empty is a null. Each schema carries the
        metadata of the CLI's Parquet file (``sdmg.version``, ``sdmg.seed``,
        ``sdmg.scenario_sha256``)."""
        if self._tables is None:
            self._tables = {name: _arrow(raw) for name, raw in self._raw}
        return self._tables

    def to_pandas(self, name: str) -> "pandas.DataFrame":
        """The table ``name`` as a pandas DataFrame (needs pandas): pyarrow's conversion,
        so an integer column with a missing value is float64 (NaN) and a bool or string
        column with one is of object dtype (None)."""
        try:
            table = self.tables[name]
        except KeyError:
            raise KeyError(
                f"the {self.experiment} experiment has no table {name!r}; its tables are "
                f"{', '.join(self.tables)}"
            ) from None
        return table.to_pandas()

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(scenario={self.result.get('scenario')!r}, "
            f"tables={list(self.tables)})"
        )


class RealizationsResult(ExperimentResult[RealizationsJson]):
    """``sdmg experiment realizations`` (Fig. 9): tables ``histogram``, ``cdf``, ``samples``."""

    __slots__ = ()


class TopologiesResult(ExperimentResult[TopologiesJson]):
    """``sdmg experiment topologies`` (Fig. 10): tables ``boxplots``, ``outliers``,
    ``layouts``, ``samples``."""

    __slots__ = ()


class CampaignResult(ExperimentResult[CampaignJson]):
    """``sdmg experiment campaign``: tables ``periods``, ``runs``, ``load_steps``, ``cdf``,
    ``agreement``."""

    __slots__ = ()


class SecurityResult(ExperimentResult[SecurityJson]):
    """``sdmg experiment security``: tables ``security``, ``runs``, ``aim`` (the CLI's
    re-simulated worst runs under ``worst/`` are not part of it)."""

    __slots__ = ()


class AttackResult(ExperimentResult[AttackJson]):
    """``sdmg experiment attack`` (Figs. 7–8, Table III): table ``table`` (Table III, one
    row per period), and ``runs``: the three runs (``static-no-jam``, ``static-jam``,
    ``dynamic-jam``) with their summary and time series, as the CLI's subdirectories."""

    __slots__ = ("runs",)

    #: run name -> its summary and time series
    runs: dict[str, "SimulationResult"]

    def __init__(
        self,
        experiment: str,
        result_json: str,
        tables: list[tuple[str, _RawTable]],
        runs: dict[str, "SimulationResult"],
    ) -> None:
        super().__init__(experiment, result_json, tables)
        self.runs = runs


SweepResult = RealizationsResult | TopologiesResult | CampaignResult | SecurityResult

_CLASSES: dict[str, type[SweepResult]] = {
    "realizations": RealizationsResult,
    "topologies": TopologiesResult,
    "campaign": CampaignResult,
    "security": SecurityResult,
}


def _sweep(raw: Any) -> Any:
    """The result object of a native output, or the shard file's text."""
    if isinstance(raw, str):
        return raw
    experiment, result_json, tables, _ = raw
    return _CLASSES[experiment](experiment, result_json, tables)


def _scenario(scenario: ScenarioLike | None) -> Scenario:
    return Scenario.example() if scenario is None else as_scenario(scenario)


class SweepOptions(TypedDict, total=False):
    """The keywords of every sweep besides its sizes and ``shard`` (the CLI's flags of the
    same names)."""

    #: the experiment's seed (by default the scenario's)
    seed: int | None
    #: the worker count, 1..256 (by default one per core; the result does not depend on it)
    threads: int | None
    #: ``progress(done, total)``, called while the records are computed
    progress: Progress | None


def _run(
    function: str,
    sizes: tuple[Any, ...],
    scenario: ScenarioLike | None,
    shard: tuple[int, int] | None,
    options: SweepOptions,
) -> Any:
    """Sweep ``function`` (``realizations``, …) of ``scenario`` with its ``sizes`` and
    ``options`` (another keyword is a TypeError, as for any function's unknown keyword): its
    result object, or the shard file's text."""
    for key in options:
        if key not in SweepOptions.__annotations__:
            raise TypeError(f"{function}() got an unexpected keyword argument {key!r}")
    raw = getattr(_sdmg, f"{function}_raw")(
        _scenario(scenario),
        *sizes,
        options.get("seed"),
        shard,
        options.get("threads"),
        options.get("progress"),
    )
    return _sweep(raw)


@overload
def realizations(
    scenario: ScenarioLike | None = ...,
    realizations: int = ...,
    *,
    shard: None = ...,
    **options: Unpack[SweepOptions],
) -> RealizationsResult: ...
@overload
def realizations(
    scenario: ScenarioLike | None = ...,
    realizations: int = ...,
    *,
    shard: tuple[int, int],
    **options: Unpack[SweepOptions],
) -> str: ...
def realizations(
    scenario: ScenarioLike | None = None,
    realizations: int = 1000,
    *,
    shard: tuple[int, int] | None = None,
    **options: Unpack[SweepOptions],
) -> RealizationsResult | str:
    """``sdmg experiment realizations`` (Fig. 9): ``realizations`` draws of the capacities
    P_M on the scenario's wireless graph (by default the case study's), DVSSS against the
    static set. ``seed`` defaults to the scenario's; ``threads`` (1..256) is the worker
    count (by default one per core; the result does not depend on it). With
    ``shard=(k, n)``, only the k-th of n slices: the shard file's text. ``scenario`` is a
    :class:`Scenario` or a path to its TOML file. ``progress``, a callable, is called as
    ``progress(done, total)`` while the records are computed (from a worker thread, with
    ``done`` increasing to ``total``, at most about a thousand times); if it raises, it is
    not called again and its exception is raised once the work is done. Raises
    :class:`ScenarioError`, or ValueError with the CLI's message naming the keyword
    (``realizations must be between 1 and …``)."""
    out: RealizationsResult | str = _run(
        "realizations", (realizations,), scenario, shard, options
    )
    return out


@overload
def topologies(
    scenario: ScenarioLike | None = ...,
    graphs: int = ...,
    realizations: int = ...,
    *,
    shard: None = ...,
    **options: Unpack[SweepOptions],
) -> TopologiesResult: ...
@overload
def topologies(
    scenario: ScenarioLike | None = ...,
    graphs: int = ...,
    realizations: int = ...,
    *,
    shard: tuple[int, int],
    **options: Unpack[SweepOptions],
) -> str: ...
def topologies(
    scenario: ScenarioLike | None = None,
    graphs: int = 20,
    realizations: int = 1000,
    *,
    shard: tuple[int, int] | None = None,
    **options: Unpack[SweepOptions],
) -> TopologiesResult | str:
    """``sdmg experiment topologies`` (Fig. 10): ``graphs`` wireless layouts (graph 1 the
    scenario's) × ``realizations`` draws of P_M and P_d. The other keywords as for
    :func:`realizations`."""
    out: TopologiesResult | str = _run(
        "topologies", (graphs, realizations), scenario, shard, options
    )
    return out


@overload
def campaign(
    scenario: ScenarioLike | None = ...,
    *,
    runs: int,
    duration: float | None = ...,
    no_trips: bool = ...,
    shard: None = ...,
    **options: Unpack[SweepOptions],
) -> CampaignResult: ...
@overload
def campaign(
    scenario: ScenarioLike | None = ...,
    *,
    runs: int,
    duration: float | None = ...,
    no_trips: bool = ...,
    shard: tuple[int, int],
    **options: Unpack[SweepOptions],
) -> str: ...
def campaign(
    scenario: ScenarioLike | None = None,
    *,
    runs: int,
    duration: float | None = None,
    no_trips: bool = False,
    shard: tuple[int, int] | None = None,
    **options: Unpack[SweepOptions],
) -> CampaignResult | str:
    """``sdmg experiment campaign``: ``runs`` random fault variants of the scenario, each
    simulated with DVSSS and with the static set. ``duration`` [s] is every run's simulated
    time, a whole number of tertiary periods (by default the scenario's ``[run]
    duration``); ``no_trips`` draws no DER trips. The other keywords as for
    :func:`realizations`."""
    out: CampaignResult | str = _run(
        "campaign", (runs, duration, no_trips), scenario, shard, options
    )
    return out


@overload
def security(
    scenario: ScenarioLike | None = ...,
    runs: int = ...,
    *,
    shard: None = ...,
    **options: Unpack[SweepOptions],
) -> SecurityResult: ...
@overload
def security(
    scenario: ScenarioLike | None = ...,
    runs: int = ...,
    *,
    shard: tuple[int, int],
    **options: Unpack[SweepOptions],
) -> str: ...
def security(
    scenario: ScenarioLike | None = None,
    runs: int = 10,
    *,
    shard: tuple[int, int] | None = None,
    **options: Unpack[SweepOptions],
) -> SecurityResult | str:
    """``sdmg experiment security``: every attack against every defence on the scenario,
    ``runs`` runs per cell. The other keywords as for :func:`realizations`."""
    out: SecurityResult | str = _run("security", (runs,), scenario, shard, options)
    return out


def _shard_texts(shards: Iterable[str | bytes | os.PathLike[str]]) -> list[tuple[str, str]]:
    """(name, text) of each shard: a ``str`` starting with ``{`` is a shard file's text
    (``<shard k>`` in messages), ``bytes`` its UTF-8, anything else a path: a file, or a
    directory whose ``shard-K-of-N.json`` files are taken in name order."""
    out: list[tuple[str, str]] = []
    for k, s in enumerate(shards, start=1):
        if isinstance(s, bytes):
            out.append((f"<shard {k}>", s.decode("utf-8")))
        elif isinstance(s, str) and s.lstrip().startswith("{"):
            out.append((f"<shard {k}>", s))
        else:
            path = Path(s)
            files = sorted(path.glob("shard-*-of-*.json")) if path.is_dir() else [path]
            if not files:
                raise ValueError(f"{path} holds no shard-K-of-N.json file")
            for f in files:
                out.append((str(f), f.read_text(encoding="utf-8")))
    return out


def merge(shards: Iterable[str | bytes | os.PathLike[str]]) -> SweepResult:
    """``sdmg experiment merge``: the shards of one sweep (their texts, as the experiments
    return them with ``shard=(k, n)``, or shard files and directories of them) checked and
    combined into the result of a single run, ``result_json`` byte for byte. Raises
    ValueError with the CLI's message when they are not the slices of one sweep covering
    it once."""
    result: SweepResult = _sweep(_sdmg.merge_raw(_shard_texts(shards)))
    return result


def attack(
    scenario: ScenarioLike | None = None, *, record_every: float | None = None
) -> AttackResult:
    """``sdmg experiment attack`` (Figs. 7–8, Table III): the scenario (by default the case
    study) run with the static set without and with its jammer, and with DVSSS with it.
    ``record_every`` [s] is the interval of the runs' time series (by default 5 ms, or a
    primary period when a step is longer). Raises ValueError when the scenario has no
    static set or no jammer, :class:`SimulationError` when a run cannot start or stops."""
    from . import SimulationResult

    try:
        experiment, result_json, tables, runs = _sdmg.attack_raw(_scenario(scenario), record_every)
    except SimulationError as e:
        e.summary = None
        e.result = None
        raise
    return AttackResult(
        experiment,
        result_json,
        tables,
        {
            name: SimulationResult._of_table(summary, _arrow(series, modes=True))
            for name, summary, series in runs
        },
    )
