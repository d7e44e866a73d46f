"""The typed dicts of sdmg's JSON outputs: ``summary.json`` (:class:`Summary`),
``sdmg select --json`` (:class:`SelectOutput`) and ``sdmg ptch --json``
(:class:`PtchOutput`). Keys and meanings are those of the Rust types (crates/sim/src/
summary.rs, selection.rs, ptch.rs); units are SI (s, V, A, W). A DER id is an ``int``,
as in :attr:`sdmg.Scenario.der_ids`, also as a key (JSON writes it as a string: the package
turns such keys back into ``int``); a bus id is a ``str``."""

from __future__ import annotations

from typing import NotRequired, TypedDict


class Final(TypedDict):
    """The state at the end of a run (``summary["final"]``)."""

    time: float
    #: bus id -> voltage [V]
    bus_voltage: dict[str, float]
    #: DER id -> output current [A], positive when injecting
    der_current: dict[int, float]
    #: DER id -> "vsc", "csc" or "off"
    der_mode: dict[int, str]


#: The state of a :class:`sdmg.Simulation` now: the same keys as :class:`Final`.
State = Final


class Decision(TypedDict):
    vsc: list[int]
    j_cq: float


class PtchWindow(TypedDict):
    start: float
    duration: float


class DerView(TypedDict):
    """What one DER decoded in a power-talk channel, and what it decided."""

    #: DER id -> the capacity P_{u,M} [W] its claim carried
    roster: dict[int, float]
    edges: list[list[int]]
    neighbours: list[int]
    complete: bool
    doubt: NotRequired[str]
    cut_off: NotRequired[list[int]]
    excluded: NotRequired[list[int]]
    digest: int
    selected: list[int] | None
    mode: str


class Period(TypedDict):
    """One tertiary period of a run (``summary["periods"][k]``)."""

    index: int
    start: float
    #: V at the period's end (sorted DER ids)
    vsc: list[int]
    j_cq: float
    feasible: bool
    decision: Decision | None
    takeovers: NotRequired[list[int]]
    stepped_down: NotRequired[list[int]]
    flagged: NotRequired[list[int]]
    excluded: NotRequired[list[int]]
    #: J^sc [A] at the period's end (None if the run stopped before)
    j_sc: float | None
    #: DER id -> P_{u,M} [W]
    capacity: dict[int, float]
    #: [min, max] bus voltage over the period [V]
    v_band: list[float]
    load: float | None
    online: list[int] | None
    ptch: NotRequired[PtchWindow]
    headroom: NotRequired[float]
    collisions: NotRequired[int]
    agreed: NotRequired[bool]
    missing: NotRequired[list[int]]
    #: DER id -> its view (dynamic policy)
    views: NotRequired[dict[int, DerView]]


class Blackout(TypedDict):
    start: float
    end: float | None


class SecurityCounts(TypedDict):
    injected: int
    accepted: int
    malformed: int
    unknown_sender: int
    bad_tag: int
    replayed: int


class Summary(TypedDict):
    """``summary.json`` of a run."""

    scenario: str
    seed: int
    duration: float
    primary_period: float
    final: Final
    periods: list[Period]
    blackouts: NotRequired[list[Blackout]]
    security: NotRequired[SecurityCounts]
    error: NotRequired[str]


class RobustOutput(TypedDict):
    feasible: bool
    j_cq: float
    vsc: list[int]


class SelectOutput(TypedDict):
    """``sdmg select --json``."""

    feasible: bool
    j_cq: float
    #: wireless links as [a, b] id pairs, a < b
    links: list[list[int]]
    robust: RobustOutput | None
    vsc: list[int]


class PtchOutput(TypedDict):
    """``sdmg ptch --json``: the paper's dimensioning, and the resilient channel's (a dict
    of the keys in crates/sim/src/ptch.rs, ``Resilient``) when that is the protocol."""

    backoff_window: int
    p_c: float
    t_dt: float
    t_contention: float
    t_contention_free: float
    t_ptch: float
    resilient: NotRequired[dict[str, object]]
