"""Python's typed dicts against the Rust types: ``sdmg._types.Summary`` and every dict under
it must have the keys, the optionality and the JSON types of the JSON Schema that the Rust
types of ``summary.json`` derive (``sdmg._sdmg.summary_schema_json``). A field added,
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
