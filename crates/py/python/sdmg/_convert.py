"""What the package does to its inputs and to the JSON of the native module: a scenario
given as a path, and DER ids as ``int`` keys."""

from __future__ import annotations

import os
from typing import Any, Union

from ._sdmg import Scenario

#: What every function that takes a scenario accepts: a :class:`Scenario`, or a path to its
#: TOML file (``str`` or ``os.PathLike``), read as :meth:`Scenario.from_toml` reads it (a
#: ``str`` that looks like a path is one, and a missing file raises a ScenarioError naming it;
#: other text is TOML).
ScenarioLike = Union[Scenario, str, "os.PathLike[str]"]


def as_scenario(scenario: ScenarioLike) -> Scenario:
    """``scenario`` as a :class:`Scenario`: itself, or the scenario of the path (or text)."""
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, (str, os.PathLike)):
        return Scenario.from_toml(scenario)
    raise TypeError(
        f"expected a Scenario or a path to a scenario file (str or os.PathLike), got "
        f"{type(scenario).__name__}"
    )


def _int_keys(d: dict[str, Any]) -> dict[int, Any]:
    """A JSON object keyed by DER ids (strings in JSON) keyed by the ids."""
    return {int(k): v for k, v in d.items()}


def state_keys(state: dict[str, Any]) -> Any:
    """A state (``final``, ``Simulation.state()``) with its DER ids as ``int`` keys (bus ids
    stay strings)."""
    state["der_current"] = _int_keys(state["der_current"])
    state["der_mode"] = _int_keys(state["der_mode"])
    return state


def der_keys(period: dict[str, Any]) -> Any:
    """A tertiary period with its DER ids as ``int`` keys: ``capacity``, ``views`` and each
    view's ``roster``."""
    period["capacity"] = _int_keys(period["capacity"])
    views = period.get("views")
    if views is not None:
        period["views"] = {
            int(k): {**view, "roster": _int_keys(view["roster"])} for k, view in views.items()
        }
    return period


def summary_keys(summary: dict[str, Any]) -> Any:
    """``summary.json``'s value with its DER ids as ``int`` keys (``final`` and every
    period); JSON can only write them as strings."""
    state_keys(summary["final"])
    for period in summary["periods"]:
        der_keys(period)
    return summary
