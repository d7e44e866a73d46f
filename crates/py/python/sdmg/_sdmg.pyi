"""Stubs of the native module ``sdmg._sdmg`` (crates/py/src/lib.rs)."""

import os
from typing import Any, Callable, Final as _Final, final

__all__ = [
    "ScenarioError",
    "ScenarioWarning",
    "SimulationError",
    "InternalError",
    "MODE_NAMES",
    "VERSION",
    "Scenario",
    "RawSimulation",
    "Buffer",
    "select_json",
    "summary_schema_json",
    "result_schema_json",
    "table_schemas_json",
    "ptch_json",
    "simulate_raw",
    "mode_strings_raw",
    "_panic_for_test",
    "realizations_raw",
    "topologies_raw",
    "campaign_raw",
    "security_raw",
    "merge_raw",
    "attack_raw",
]

VERSION: _Final[str]
MODE_NAMES: _Final[list[str]]

class ScenarioError(ValueError):
    """A scenario (file, text, dict or event) that is not valid. ``str(e)`` is the CLI's
    message: ``file:line:column: key: message`` and the offending line with a caret."""

    #: the file name, "<string>" (text), "<dict>" or "<event>"
    file: str
    #: 1-based line and column of the offending text, when known
    line: int | None
    column: int | None
    #: the dotted key (``der.capacity``, ``event.der``), when known
    key: str | None
    #: "io", "syntax", "schema" or "invalid"
    kind: str
    #: the message without the file, position and key
    message: str
    #: the offending line with a caret under the column, when known
    snippet: str | None

class ScenarioWarning(UserWarning):
    """A valid scenario that a run does not follow as written (a ``[[der]] capacity`` that
    ``[generation]`` never draws), raised through ``warnings.warn`` when a scenario is read.
    ``str(w)`` is the CLI's line after ``warning:``: ``file:line: key: message``."""

    #: the file name, "<string>" (text) or "<dict>"
    file: str
    #: 1-based line of the value
    line: int
    #: the dotted key (``der.capacity``)
    key: str
    #: the message without the file, line and key
    message: str

class SimulationError(RuntimeError):
    """A run that cannot start or that stopped early."""

    #: the summary of what was completed (None when the run did not start)
    summary: Any
    #: the partial result (``sdmg.SimulationResult``), or None
    result: Any

class InternalError(RuntimeError):
    """A panic in sdmg's Rust code, with its message: a bug."""

@final
class Scenario:
    """A validated scenario (docs/scenario.md); compare with ``==``."""

    @staticmethod
    def example() -> Scenario:
        """The paper's case study (``sdmg example``)."""
    @staticmethod
    def example_toml() -> str:
        """The commented TOML of the case study."""
    @staticmethod
    def from_toml(path_or_text: str | os.PathLike[str]) -> Scenario:
        """From a file (an ``os.PathLike``, or a ``str`` that looks like a path: one line
        naming an existing file, ending in ``.toml`` or without ``=``) or from TOML text.
        Raises ScenarioError (kind "io", naming the path, for a file that cannot be read)."""
    @staticmethod
    def from_file(path: str | os.PathLike[str]) -> Scenario:
        """From the TOML file at ``path``, as the CLI reads ``--scenario``. Raises
        ScenarioError."""
    @staticmethod
    def from_dict(d: dict[str, Any]) -> Scenario:
        """From a dict of the TOML's tables and keys (as ``to_dict`` gives). Raises
        ScenarioError (file ``<dict>``)."""
    def to_toml(self) -> str:
        """The canonical TOML, every key explicit; ``from_toml`` of it is equal."""
    def to_dict(self) -> dict[str, Any]:
        """The canonical TOML as a dict; ``from_dict`` of it is equal."""
    def with_duration(self, duration: float) -> Scenario:
        """A copy whose run lasts ``duration`` [s]."""
    @property
    def text(self) -> str:
        """The TOML text it was read from; the experiments' shard files carry it."""
    @property
    def warnings(self) -> list[ScenarioWarning]:
        """What its validation warned of, in file order (each also given to
        ``warnings.warn`` when it was read)."""
    @property
    def origin(self) -> str:
        """What names it in messages: the file, "<string>", "<dict>", "<embedded case study>"."""
    @property
    def name(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def duration(self) -> float:
        """The run's length [s]."""
    @property
    def primary_period(self) -> float:
        """T^pc, the integration step [s]."""
    @property
    def der_ids(self) -> list[int]: ...
    @property
    def bus_ids(self) -> list[str]: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, tuple[str, str]]:
        """Pickles as its text and origin."""
    @staticmethod
    def _from_text(text: str, origin: str) -> Scenario: ...

@final
class Buffer:
    """One column of a time series, read-only through the buffer protocol (the vector the
    run recorded into, not a copy): ``float64`` or, for the modes, ``uint8`` codes into
    ``MODE_NAMES``. Pickles as ``bytes``."""

    def __len__(self) -> int:
        """The length in bytes."""
    def __reduce__(self) -> tuple[type[bytes], tuple[bytes]]: ...

#: (names, units ("s", "V", "A", "" for a mode), float64 columns, mode-code columns, rows,
#: the Parquet file's key-value metadata); a column is a ``Buffer``, or the ``bytes`` it
#: unpickles as
_Columns = tuple[
    list[str],
    list[str],
    list[Buffer | bytes],
    list[Buffer | bytes],
    int,
    list[tuple[str, str]],
]

def select_json(scenario: Scenario, exhaustive: bool = False) -> str: ...
def summary_schema_json() -> str:
    """The JSON Schema of ``summary.json``, derived from the Rust types that write it."""
def result_schema_json(experiment: str) -> str:
    """The JSON Schema of the experiment's ``result.json``, derived from its Rust type.
    Raises ValueError for a name that is no experiment's."""
def table_schemas_json(experiment: str) -> str:
    """The schemas of the experiment's tables, in file order: a JSON list of ``{experiment,
    name, about, columns: [{name, type, unit, meaning}]}`` (crates/experiments/src/
    tables.toml). Raises ValueError for a name that is no experiment's."""
def ptch_json(
    scenario: Scenario | None,
    scenario_origin: str,
    *,
    protocol: str | None,
    ders: int | None,
    edges: int | None,
    target_pc: float | None,
    slot: float | None,
    bits: int | None,
    symbol: float | None,
    guard_time: float | None,
    recovery_rounds: int | None,
    recovery_window: int | None,
    max_sources: int | None,
    noise: float | None,
    sample_period: float | None,
    tertiary_period: float | None,
    discovery: float | None,
    tag_bits: int | None,
) -> str: ...
def simulate_raw(scenario: Scenario, record_every: float | None = None) -> tuple[str, _Columns]: ...
def mode_strings_raw(codes: Buffer | bytes) -> tuple[Buffer, Buffer, bool]:
    """The names of mode codes in Arrow's string layout: (offsets, data, large)."""

@final
class RawSimulation:
    def __new__(cls, scenario: Scenario, record_every: float | None = None) -> RawSimulation: ...
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> tuple[int, int]: ...
    @property
    def finished(self) -> bool: ...
    @property
    def failure(self) -> str | None: ...
    def run_until(self, t: float) -> str | None: ...
    def state_json(self) -> str: ...
    def periods_json(self) -> str: ...
    def apply(self, event: dict[str, Any] | str) -> None: ...
    def finish(self) -> tuple[str, _Columns]: ...

#: (name, type, validity, data, offsets, unit): type is "f64", "u64", "i64", "bool", "str",
#: "large_str" or "list_i64" (a set of DER ids: data the ids, offsets where each set starts);
#: validity None without a missing value; offsets None but for strings and lists; unit the
#: values' SI unit, "" without one
_TableColumn = tuple[str, str, bytes | None, bytes, bytes | None, str]
#: (rows, columns, the Parquet file's key-value metadata)
_Table = tuple[int, list[_TableColumn], list[tuple[str, str]]]
#: ``progress(done, total)``
_Progress = Callable[[int, int], object]
#: (experiment, result.json text, [(table name, table)], [(run, summary JSON, time series)])
_Output = tuple[str, str, list[tuple[str, _Table]], list[tuple[str, str, _Table]]]

def realizations_raw(
    scenario: Scenario,
    realizations: int,
    seed: int | None,
    shard: tuple[int, int] | None,
    threads: int | None,
    progress: _Progress | None = None,
) -> _Output | str:
    """The output, or with ``shard`` the shard file's text."""
def topologies_raw(
    scenario: Scenario,
    graphs: int,
    realizations: int,
    seed: int | None,
    shard: tuple[int, int] | None,
    threads: int | None,
    progress: _Progress | None = None,
) -> _Output | str: ...
def campaign_raw(
    scenario: Scenario,
    runs: int,
    duration: float | None,
    no_trips: bool,
    seed: int | None,
    shard: tuple[int, int] | None,
    threads: int | None,
    progress: _Progress | None = None,
) -> _Output | str: ...
def security_raw(
    scenario: Scenario,
    runs: int,
    seed: int | None,
    shard: tuple[int, int] | None,
    threads: int | None,
    progress: _Progress | None = None,
) -> _Output | str: ...
def merge_raw(shards: list[tuple[str, str]]) -> _Output:
    """The shards (name, text) of one sweep merged."""
def attack_raw(scenario: Scenario, record_every: float | None) -> _Output: ...
def _panic_for_test(message: str) -> None:
    """Panics in Rust under the guard every entry point runs in: raises InternalError."""
