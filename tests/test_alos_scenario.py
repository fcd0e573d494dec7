"""The 3.1.4 runner: it flies the shipped mission with the law each report column names."""

from __future__ import annotations

import numpy as np
import pytest

from uvpilot.errors import MissionError
from uvpilot.experiments.alos_scenario import AlosScenario, fly
from uvpilot.loading.missions import load_mission
from uvpilot.loading.scenarios import load_scenario, parse_scenario

pytestmark = pytest.mark.slow


def test_the_files_say_how_each_scenario_flies():
    assert load_scenario("3.1.4-scenario1").params == AlosScenario()
    assert load_scenario("3.1.4-scenario2").params == AlosScenario(constant_lookahead_m=4.0)
    assert load_scenario("3.1.4-scenario1-long-legs").params == AlosScenario(route_scale=4.0, straight_legs=True)
    assert load_scenario("3.1.4-scenario1").controllers == ("los", "ilos", "alos")


def test_a_bad_parameter_names_its_line_and_field():
    text = ("runner: alos_scenario\nmodel: physical\nlabel: x\ncontrollers: [alos]\n"
            "mission: thesis/alos-scenario1\nparams:\n  route_scale: 0\n")
    with pytest.raises(MissionError, match=r"my\.yaml:7.*params\.route_scale"):
        parse_scenario(text, "my.yaml")


def test_the_constant_lookahead_run_differs_from_the_time_varying_one_only_in_the_lookahead():
    f = load_scenario("3.1.4-scenario2")
    m = load_mission(f.mission)
    const = fly(m, f.params, "alos-constant-lookahead").trace.column("lookahead_m")
    tv = fly(m, f.params, "alos").trace.column("lookahead_m")
    const, tv = const[np.isfinite(const)], tv[np.isfinite(tv)]
    assert np.all(const == 4.0)  # 3.1.4.1: Delta = 4 m
    assert tv.min() < 3.0 and tv.max() > 5.9  # (35) between Delta_min = 2 m and Delta_max = 6 m

