"""Python's typed dicts against the Rust types: ``sdmg._types.Summary``, each experiment's
``result.json`` dict (``sdmg.RealizationsJson``…) and every dict under them must have the
keys, the optionality and the JSON types of the JSON Schema that the Rust types derive
(``sdmg._sdmg.summary_schema_json``, ``sdmg._sdmg.result_schema_json``). A field added,
removed, renamed or retyped on one side and not the other fails here."""

from __future__ import annotations

import json
import types
import typing
from typing import Any, NotRequired, Union, get_args, get_origin, get_type_hints

import pytest

import sdmg
from sdmg import _sdmg, _types

JSON_TYPE = {float: {"number"}, int: {"integer"}, str: {"string"}, bool: {"boolean"}}


def resolve(schema: dict[str, Any], root: dict[str, Any]) -> dict[str, Any]:
    """`schema` with a `$ref` into `root`'s `$defs` followed."""
    while "$ref" in schema:
        name = schema["$ref"].rsplit("/", 1)[-1]
        schema = root["$defs"][name]
    return schema


def alternatives(schema: dict[str, Any], root: dict[str, Any]) -> list[dict[str, Any]]:
    """The schemas a value may match: `anyOf`/`oneOf` branches, or a `type` list split."""
    schema = resolve(schema, root)
    for key in ("anyOf", "oneOf"):
        if key in schema:
            return [b for s in schema[key] for b in alternatives(s, root)]
    kinds = schema.get("type")
    if isinstance(kinds, list):
        return [{**schema, "type": k} for k in kinds]
    return [schema]


def json_kinds(schema: dict[str, Any], root: dict[str, Any]) -> set[str]:
    return {a.get("type", "object") for a in alternatives(schema, root)}


def is_optional(hint: Any) -> bool:
    """Whether `hint` is `T | None`."""
    return get_origin(hint) in (Union, types.UnionType) and type(None) in get_args(hint)


def check(hint: Any, schema: dict[str, Any], root: dict[str, Any], where: str) -> None:
    """Asserts that values of the Python type `hint` are those of the JSON `schema`."""
    origin, args = get_origin(hint), get_args(hint)
    if origin in (Union, types.UnionType):
        if type(None) in args:
            kinds = json_kinds(schema, root)
            assert "null" in kinds, f"{where}: Python allows None, Rust does not ({kinds})"
            rest = [a for a in args if a is not type(None)]
            (inner,) = rest
            non_null = [a for a in alternatives(schema, root) if a.get("type") != "null"]
            assert len(non_null) == 1, f"{where}: {non_null}"
            check(inner, non_null[0], root, where)
            return
        raise AssertionError(f"{where}: a union other than Optional: {hint}")
    branches = alternatives(schema, root)
    assert len(branches) == 1, f"{where}: Python {hint}, Rust one of {branches}"
    (schema,) = branches
    kind = schema.get("type", "object")
    assert kind != "null", f"{where}: Rust allows only null, Python has {hint}"
    if hint in JSON_TYPE:
        allowed = JSON_TYPE[hint] | ({"integer"} if hint is float else set())
        assert kind in allowed, f"{where}: Python {hint.__name__}, Rust {kind}"
        return
    if origin is list:
        assert kind == "array", f"{where}: Python list, Rust {kind}"
        items = schema.get("items") or {}
        if "prefixItems" in schema:  # a fixed-size array ([u32; 2])
            for i, item in enumerate(schema["prefixItems"]):
                check(args[0], item, root, f"{where}[{i}]")
            return
        check(args[0], items, root, f"{where}[]")
        return
    if origin is dict:
        assert kind == "object", f"{where}: Python dict, Rust {kind}"
        values = schema.get("additionalProperties")
        assert isinstance(values, dict), f"{where}: Rust has no map of values: {schema}"
        check(args[1], values, root, f"{where}{{}}")
        return
    if typing.is_typeddict(hint):
        check_typed_dict(hint, schema, root, where)
        return
    raise AssertionError(f"{where}: no rule for {hint}")


def conforms(value: Any, schema: dict[str, Any], root: dict[str, Any], where: str) -> None:
    """Asserts that the JSON `value` is one the `schema` allows (the keywords schemars
    writes: types, properties and required keys, items, enums, alternatives)."""
    errors = []
    for branch in alternatives(schema, root):
        try:
            conforms_to_one(value, branch, root, where)
            return
        except AssertionError as e:
            errors.append(str(e))
    raise AssertionError(f"{where}: {value!r:.80} matches no alternative: {errors}")


def conforms_to_one(value: Any, schema: dict[str, Any], root: dict[str, Any], where: str) -> None:
    kind = schema.get("type", "object")
    python = {"null": type(None), "boolean": bool, "string": str, "array": list, "object": dict}
    if kind in ("integer", "number"):
        assert isinstance(value, int if kind == "integer" else (int, float)), where
        assert not isinstance(value, bool), where
    else:
        assert isinstance(value, python[kind]), f"{where}: {kind}, got {value!r:.80}"
    if "enum" in schema:
        assert value in schema["enum"], f"{where}: {value!r} not in {schema['enum']}"
    if kind == "array":
        prefix = schema.get("prefixItems")
        if prefix is not None:
            assert len(value) == len(prefix), where
        for i, v in enumerate(value):
            item = prefix[i] if prefix is not None else schema.get("items", {})
            conforms(v, item, root, f"{where}[{i}]")
    if kind == "object":
        properties = schema.get("properties", {})
        missing = set(schema.get("required", [])) - set(value)
        assert not missing, f"{where}: lacks {sorted(missing)}"
        for k, v in value.items():
            sub = properties.get(k, schema.get("additionalProperties"))
            assert isinstance(sub, dict), f"{where}: key {k!r} is not in the schema"
            conforms(v, sub, root, f"{where}.{k}")


def check_typed_dict(td: Any, schema: dict[str, Any], root: dict[str, Any], where: str) -> None:
    schema = resolve(schema, root)
    assert schema.get("type") == "object", f"{where}: Rust {schema.get('type')}"
    properties = schema["properties"]
    required = set(schema.get("required", []))
    hints = get_type_hints(td, include_extras=True)
    assert set(hints) == set(properties), (
        f"{where} ({td.__name__}): only in Python {sorted(set(hints) - set(properties))}, "
        f"only in Rust {sorted(set(properties) - set(hints))}"
    )
    for key, hint in hints.items():
        optional = get_origin(hint) is NotRequired
        if optional:
            (hint,) = get_args(hint)
        assert optional == (key not in required), (
            f"{where}.{key}: {'NotRequired' if optional else 'required'} in Python, "
            f"{'required' if key in required else 'left out when empty'} in Rust"
        )
        prop = properties[key]
        if optional and not is_optional(hint):
            # An `Option` that serde leaves out when `None` (`skip_serializing_if`): the key
            # is absent, never null, which is what `NotRequired[T]` says.
            branches = [b for b in alternatives(prop, root) if b.get("type") != "null"]
            assert len(branches) == 1, f"{where}.{key}: {branches}"
            prop = branches[0]
        check(hint, prop, root, f"{where}.{key}")


@pytest.fixture(scope="module")
def schema() -> dict[str, Any]:
    return json.loads(_sdmg.summary_schema_json())


def test_the_summary_typed_dicts_are_the_rust_types(schema):
    check_typed_dict(_types.Summary, schema, schema, "summary")


def test_a_disagreement_is_caught(schema):
    """The check is not vacuous: a typed dict with one key too many, one of the wrong type,
    or a wrong optionality fails it."""

    class Extra(_types.Blackout):
        duration: float

    class WrongType(typing.TypedDict):
        start: str
        end: float | None

    class WrongOptional(typing.TypedDict):
        start: NotRequired[float]
        end: float | None

    blackout = schema["$defs"]["Blackout"]
    for td in (Extra, WrongType, WrongOptional):
        with pytest.raises(AssertionError):
            check_typed_dict(td, blackout, schema, td.__name__)
    check_typed_dict(_types.Blackout, blackout, schema, "Blackout")


def test_a_real_summary_has_the_schema_s_required_keys(schema):
    """The schema describes what a run writes: every required key of a summary and of its
    periods is there, and no key beyond the schema's."""
    s = sdmg.Scenario.example().with_duration(1.0)
    summary = sdmg.simulate(s).summary
    assert set(schema["required"]) <= set(summary) <= set(schema["properties"])
    period = schema["$defs"]["Period"]
    for p in summary["periods"]:
        assert set(period["required"]) <= set(p)
        assert set(p) <= set(period["properties"])


#: Each experiment's typed dict of its result.json.
RESULTS = {
    "realizations": _types.RealizationsJson,
    "topologies": _types.TopologiesJson,
    "attack": _types.AttackJson,
    "campaign": _types.CampaignJson,
    "security": _types.SecurityJson,
}


def result_schema(experiment: str) -> dict[str, Any]:
    schema: dict[str, Any] = json.loads(_sdmg.result_schema_json(experiment))
    return schema


@pytest.mark.parametrize("experiment", list(RESULTS))
def test_each_result_typed_dict_is_the_rust_type(experiment):
    schema = result_schema(experiment)
    check_typed_dict(RESULTS[experiment], schema, schema, experiment)


def test_every_experiment_has_a_result_typed_dict_that_its_result_object_returns():
    """The result objects' `result` is typed by these dicts, and every experiment of the
    library has one (an experiment without a typed dict is no name `result_schema_json`
    knows)."""
    classes = {
        "realizations": sdmg.RealizationsResult,
        "topologies": sdmg.TopologiesResult,
        "attack": sdmg.AttackResult,
        "campaign": sdmg.CampaignResult,
        "security": sdmg.SecurityResult,
    }
    assert set(classes) == set(RESULTS)
    for experiment, cls in classes.items():
        (base,) = cls.__orig_bases__  # type: ignore[attr-defined]
        assert get_args(base) == (RESULTS[experiment],), experiment
    with pytest.raises(ValueError, match="no experiment \"summary\": the experiments are "
                       "realizations, topologies, attack, campaign, security"):
        _sdmg.result_schema_json("summary")


def test_a_result_disagreement_is_caught():
    """A result's typed dict with a key missing, a key too many, a wrong JSON type or a
    wrong optionality fails the check."""
    campaign = result_schema("campaign")
    topologies = result_schema("topologies")

    class ShareNotNull(typing.TypedDict):
        of: int
        count: int
        fraction: float

    class OverallWithoutCount(typing.TypedDict):
        dynamic: _types.TopologiesPolicy
        static: _types.TopologiesPolicy

    class CollisionsMaxOptional(typing.TypedDict):
        total: int
        periods: int
        max: NotRequired[int]

    class BoxStatsCounted(_types.BoxStats):
        outliers_above: int

    class AreaOfText(typing.TypedDict):
        x: list[str]
        y: list[float]

    cases = [
        (ShareNotNull, campaign, "Share", "fraction"),
        (OverallWithoutCount, topologies, "Overall", "only in Rust"),
        (CollisionsMaxOptional, campaign, "Collisions", "max"),
        (BoxStatsCounted, campaign, "BoxStats", "only in Python"),
        (AreaOfText, topologies, "Area", "str"),
    ]
    for td, root, name, match in cases:
        with pytest.raises(AssertionError, match=match):
            check_typed_dict(td, root["$defs"][name], root, name)
        check_typed_dict(getattr(_types, name), root["$defs"][name], root, name)


@pytest.fixture(scope="module")
def results(root) -> list[sdmg.ExperimentResult[Any]]:
    short = sdmg.Scenario.from_toml(root / "crates/py/tests/small.toml")
    return [
        sdmg.realizations(realizations=30),
        sdmg.topologies(graphs=2, realizations=10),
        sdmg.attack(),
        sdmg.campaign(short, runs=2),
        sdmg.security(short, 1),
    ]


def test_each_result_json_is_what_its_schema_allows(results):
    """The schema describes what the experiments write: every result.json conforms to it,
    and the check refuses a value that does not."""
    for r in results:
        schema = result_schema(r.experiment)
        conforms(r.result, schema, schema, r.experiment)
    realizations = results[0]
    schema = result_schema("realizations")
    for bad in (
        dict(realizations.result, realizations="300"),
        dict(realizations.result, extra=1),
        {k: v for k, v in realizations.result.items() if k != "seed"},
        dict(realizations.result, experiment="summary"),
    ):
        with pytest.raises(AssertionError):
            conforms(bad, schema, schema, "realizations")
