"""The typed dicts of sdmg's JSON outputs: ``summary.json`` (:class:`Summary`),
``sdmg select --json`` (:class:`SelectOutput`), ``sdmg ptch --json``
(:class:`PtchOutput`) and each experiment's ``result.json`` (:class:`RealizationsJson`,
:class:`TopologiesJson`, :class:`AttackJson`, :class:`CampaignJson`,
:class:`SecurityJson`). Keys and meanings are those of the Rust types (crates/sim/src/
summary.rs, selection.rs, ptch.rs; crates/experiments/src), whose JSON Schemas
crates/py/tests/test_schema_types.py holds these to; units are SI (s, V, A, W). A DER id
is an ``int``, as in :attr:`sdmg.Scenario.der_ids`, also as a key of a summary (JSON
writes it as a string: the package turns such keys back into ``int``; a ``result.json`` is
given as written); a bus id is a ``str``."""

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
    j_cq_bound: float
    optimal: bool
    size_bound: int
    vsc: list[int]


class SelectOutput(TypedDict):
    """``sdmg select --json``."""

    feasible: bool
    j_cq: float
    #: a proven lower bound on J^cq of the rule's set (j_cq when optimal)
    j_cq_bound: float
    #: wireless links as [a, b] id pairs, a < b
    links: list[list[int]]
    #: whether vsc is proven to be the rule's set (beyond 64 DERs the search has a budget)
    optimal: bool
    robust: RobustOutput | None
    #: no connected set of fewer DERs reaches J^cq < p_abs
    size_bound: int
    vsc: list[int]


class PtchOutput(TypedDict):
    """``sdmg ptch --json``: the paper's dimensioning, and the resilient channel's (a dict
    of the keys in crates/sim/src/input/ptch.rs, ``Resilient``) when that is the protocol."""

    backoff_window: int
    p_c: float
    t_dt: float
    t_contention: float
    t_contention_free: float
    t_ptch: float
    resilient: NotRequired[dict[str, object]]


# The experiments' result.json (crates/experiments/src: realizations.rs, topologies.rs,
# attack.rs, campaign/result.rs, security/result.rs). Keys are as JSON writes them: a DER id
# that is a key stays a ``str`` here (``sets``, ``positions``, ``by_der``).


class Share(TypedDict):
    """A count and its fraction of a total."""

    of: int
    count: int
    #: count / of (None when of is 0)
    fraction: float | None


class BoxStats(TypedDict):
    """A sample's boxplot statistics (Tukey whiskers), extremes and mean."""

    min: float
    q1: float
    median: float
    q3: float
    max: float
    mean: float
    whisker_low: float
    whisker_high: float
    #: values beyond the whiskers
    outliers: int


class Demand(TypedDict):
    """P_d ~ N(mean, std²) [W]."""

    mean: float
    std: float


class Generation(TypedDict):
    """[min, max] [W] of the capacity draws."""

    min: float
    max: float


class Area(TypedDict):
    """A bounding box [m]: [x_min, x_max], [y_min, y_max]."""

    x: list[float]
    y: list[float]


class ResultHead(TypedDict):
    """What every ``result.json`` begins with."""

    #: the experiment's name
    experiment: str
    #: the scenario's name
    scenario: str
    seed: int


class DrawsHead(ResultHead):
    """What the draw sweeps' ``result.json`` (realizations, topologies) have in common."""

    #: N (per graph)
    realizations: int
    p_abs: float
    demand: Demand
    generation: Generation
    #: the online DERs, the problem's
    ders: list[int]


class RunsHead(ResultHead):
    """What the simulating sweeps' ``result.json`` (campaign, security) have in common."""

    #: N (per cell)
    runs: int
    periods_per_run: int
    #: [s]
    tertiary_period: float
    #: [s]
    duration: float
    static_set: list[int]


class RealizationsPolicy(TypedDict):
    #: the static set (static policy only)
    set: NotRequired[list[int]]
    below_p_abs: int
    p_below_p_abs: float
    j_cq: BoxStats


class RealizationsJson(DrawsHead):
    """``result.json`` of ``sdmg experiment realizations`` (Fig. 9)."""

    subgraphs: list[list[int]]
    dynamic: RealizationsPolicy
    static: RealizationsPolicy
    static_better: int
    distinct_sets: int
    #: DVSSS set (ids joined by ",") -> draws that selected it, most frequent first
    sets: dict[str, int]


class TopologiesPolicy(TypedDict):
    below_p_abs: int
    p_below_p_abs: float
    #: the boxplot of J^cq (per graph only)
    j_cq: NotRequired[BoxStats]


class GraphResult(TypedDict):
    """One graph of the topologies experiment."""

    graph: int
    subgraphs: int
    components: list[list[int]]
    links: int
    #: DER id -> position [m]
    positions: dict[str, list[float]]
    static_set: list[int]
    static_set_count: int
    distinct_sets: int
    dynamic: TopologiesPolicy
    static: TopologiesPolicy
    static_better: int


class Overall(TypedDict):
    dynamic: TopologiesPolicy
    static: TopologiesPolicy
    static_better: int


class TopologiesJson(DrawsHead):
    """``result.json`` of ``sdmg experiment topologies`` (Fig. 10)."""

    graphs: int
    #: ρ [m]
    range: float
    area: Area
    per_graph: list[GraphResult]
    overall: Overall


class AttackRun(TypedDict):
    jammer: bool
    name: str
    policy: str
    title: str


class StaticPeriod(TypedDict):
    j_cq: float
    #: [A]
    j_sc: float | None
    vsc: list[int]


class DynamicPeriod(TypedDict):
    agreed: bool | None
    j_cq: float
    #: [A]
    j_sc: float | None
    ptch: PtchWindow | None
    vsc: list[int]


class AttackPeriod(TypedDict):
    dynamic: DynamicPeriod
    period: int
    #: [s]
    start: float
    static_jam: StaticPeriod
    static_no_jam: StaticPeriod


class AttackJson(ResultHead):
    """``result.json`` of ``sdmg experiment attack`` (Table III)."""

    #: [s]
    duration: float
    periods: list[AttackPeriod]
    runs: list[AttackRun]
    static_set: list[int]


class CampaignThresholds(TypedDict):
    #: [A]
    j_sc: float
    #: [A]
    gap: float
    #: [W]
    symbol_power: float


class PeriodAgreement(Share):
    period: int


class Agreement(TypedDict):
    periods: Share
    undecided: int
    after_failure: Share
    runs: Share
    by_period: list[PeriodAgreement]
    with_headroom: Share
    all_vsc_with_headroom: int
    no_headroom: int


class PolicyStats(TypedDict):
    failed_runs: list[int]
    periods: int
    carriable_j_sc_ok: Share
    not_carriable: int
    all_vsc: int
    #: [A]
    j_sc: BoxStats | None
    #: [V]
    v_band: list[float] | None


class Gap(TypedDict):
    run: int
    period: int
    #: [A]
    gap: float
    dynamic: float
    static: float


class Comparison(TypedDict):
    dynamic_worse: Share
    static_worse: Share
    largest_gap: Gap | None


class Collisions(TypedDict):
    total: int
    periods: int
    max: int


class Missing(TypedDict):
    periods: int
    der_periods: int
    #: DER id -> periods it was missing in
    by_der: dict[str, int]


class CampaignJson(RunsHead):
    """``result.json`` of ``sdmg experiment campaign``."""

    trips: bool
    jammer_area: Area
    #: ρ [m]
    range: float
    thresholds: CampaignThresholds
    agreement: Agreement
    dynamic: PolicyStats
    static: PolicyStats
    comparison: Comparison
    collisions: Collisions
    missing: Missing
    flagged_periods: NotRequired[int]
    excluded_periods: NotRequired[int]


class Spread(TypedDict):
    """The mean and the largest of a figure over the runs that have it."""

    runs: int
    mean: float
    max: float


class PeriodJsc(TypedDict):
    period: int
    #: [A]
    j_sc: Spread | None


class Flags(TypedDict):
    der: int
    runs: int


class Rejected(TypedDict):
    injected: int
    bad_tag: int
    replayed: int
    malformed: int
    unknown_sender: int


class CellResult(TypedDict):
    """One cell of the security matrix: an attack against a defence."""

    attack: str
    defence: str
    failed_runs: list[int]
    #: [V]
    max_deviation: Spread | None
    #: [V]
    end_deviation: Spread | None
    j_sc: list[PeriodJsc]
    aim: Share | None
    voltage_moved: Share
    sharing_broken: Share
    rejected: Rejected
    flagged_runs: int
    flagged_periods: int
    target_flagged: int | None
    flagged: list[Flags]
    worst_run: int | None


class SecurityAttack(TypedDict):
    name: str
    what: str
    aim: str
    #: its [[event]] tables in run 0 (TOML)
    events: str


class SecurityDefence(TypedDict):
    name: str
    #: its [security] keys
    keys: str


class SecurityDraw(TypedDict):
    run: int
    seed: int
    target: int
    #: [s]
    start: float


class FalseAlarms(TypedDict):
    defence: str
    runs: Share
    periods: Share


class SecurityThresholds(TypedDict):
    #: [V]
    voltage: float
    #: [A]
    j_sc: float


class SecurityJson(RunsHead):
    """``result.json`` of ``sdmg experiment security``."""

    policy: str
    #: [V]
    v_ref: float
    thresholds: SecurityThresholds
    #: [s]
    window: list[float]
    attacks: list[SecurityAttack]
    defences: list[SecurityDefence]
    draws: list[SecurityDraw]
    cells: list[CellResult]
    false_alarms: list[FalseAlarms]
