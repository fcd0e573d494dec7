"""Actuator saturation is the demand at its limit, which a lagged actuator only approaches.

A first-order lag u' = a (u_o - u) (the rudder of (42), a = b) driven at its limit reaches
it only as t -> inf: a saturation flag on the position alone is never set while the demand
sits at the limit (the lake survey reported 0.0 s saturated with its steering pinned 58 s).
"""

from __future__ import annotations

import math

import pytest

from uvpilot.loading.missions import load_mission
from uvpilot.models.actuator import Actuator
from uvpilot.models.vessel import ActuatorParams
from uvpilot.sitl.inprocess import run_mission

from conftest import ROOT


def test_a_demand_at_the_limit_is_saturation_though_the_lag_never_gets_there() -> None:
    act = Actuator(ActuatorParams(limit=1.0, rate_limit=100.0, a_per_s=1.0, b_per_s=1.0, unit="rad"))
    for _ in range(50):
        out = act.step(1.0, 0.0, 0.1)
    assert out == pytest.approx(1.0 - math.exp(-5.0), rel=1e-12)   # the lag: 1 - e^{-a t} at t = 5 s
    assert out < 1.0 and act.saturated
    act.step(0.999, 5.0, 0.1)
    assert not act.saturated          # a demand inside the limit is not saturation
    act.step(3.0, 5.1, 0.1)
    assert act.saturated              # beyond it (clipped to it) is


@pytest.mark.slow
def test_the_lake_survey_reports_the_time_its_steering_sits_at_its_limit() -> None:
    run = run_mission(load_mission(ROOT / "missions" / "lake-survey.yaml"))
    steering = run.trace.column("steering_cmd")
    sat = run.trace.column("rudder_saturated")
    dt = 0.02
    at_limit_s = float((abs(steering) >= 1.0).sum()) * dt
    assert at_limit_s > 10.0                            # the survey's turns do pin the steering
    assert run.summary.rudder_saturated_s == pytest.approx(float(sat.sum()) * dt)
    assert run.summary.rudder_saturated_s >= at_limit_s - dt
