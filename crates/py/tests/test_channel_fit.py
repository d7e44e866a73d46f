"""A power-talk channel that does not fit the tertiary period: a valid scenario, a warning
for `select`, the CLI's ScenarioError where DVSSS is simulated."""

from __future__ import annotations

import warnings

import pytest

import sdmg

# Fourteen DERs under the default periods: the resilient channel needs more than 10 s.
MISFIT = "".join(
    f"[[der]]\nid = {i}\nposition = [{i}, 0]\ncapacity = 1000\n" for i in range(1, 15)
)
# Where the message points: the last [[der]] (the file sets no tertiary period).
LINE = 53


def test_a_misfit_is_valid_and_select_warns_of_it() -> None:
    s = sdmg.Scenario.from_toml(MISFIT)
    assert sdmg.ptch(s)["resilient"]["fit"]["fits"] is False
    with pytest.warns(sdmg.ScenarioWarning) as record:
        out = sdmg.select(s)
    assert out["vsc"]
    (w,) = [r.message for r in record]
    assert isinstance(w, sdmg.ScenarioWarning)
    assert (w.file, w.line, w.key) == ("<string>", LINE, "control.tertiary_period")
    assert "the resilient power-talk channel of 14 DERs lasts" in w.message


@pytest.mark.parametrize(
    "run",
    [
        lambda s: sdmg.simulate(s),
        lambda s: sdmg.Simulation(s),
        lambda s: sdmg.campaign(s, runs=2),
        lambda s: sdmg.security(s, runs=1),
        lambda s: sdmg.attack(s),
    ],
)
def test_what_simulates_dvsss_refuses_a_misfit(run) -> None:
    s = sdmg.Scenario.from_toml(MISFIT)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(sdmg.ScenarioError) as e:
            run(s)
    assert (e.value.line, e.value.column, e.value.key) == (LINE, 1, "control.tertiary_period")
    assert "more than control.tertiary_period − powertalk.discovery = 10.000 s" in str(e.value)
