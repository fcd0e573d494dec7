"""The experiments harness on a plant whose trajectory follows by hand: x+ = x + u, u = r - x."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.experiments.harness import ScenarioResult, fly, result_as


class Integrator:
    """x+ = x + u; its clock t_s accumulates dt_s."""

    def __init__(self, x0: float = 0.0) -> None:
        self.x, self.t = np.array([x0]), 0.0

    @property
    def t_s(self) -> float:
        return self.t

    @property
    def state(self) -> np.ndarray:
        return self.x.copy()

    def measure(self) -> np.ndarray:
        return self.x.copy()

    def step(self, u, dt_s):
        self.x = self.x + np.asarray(u)
        self.t += dt_s
        return self.x.copy()


class HalfWay:
    """u = (r - y) / 2, and its error as an estimate; finishes after ``finish_after`` steps."""

    def __init__(self, finish_after: int | None = None) -> None:
        self.k, self.finish_after = 0, finish_after

    def step(self, dt_s, y, r):
        if self.finish_after is not None and self.k >= self.finish_after:
            return None, {}
        self.k += 1
        e = (1.0 if r is None else r) - y
        return e / 2, {"error": e, "big": bool(abs(e[0]) > 0.3)}


def test_after_sampling_on_the_step_clock():
    # x_k = 1 - 2^-k towards r = 1: samples after each step are 1/2, 3/4, 7/8
    res = fly(Integrator(), HalfWay(), lambda t: 1.0, dt_s=0.1, n_steps=3,
              estimates=lambda d: {"error": d["error"]}, signals=lambda d, _: {"big": d["big"]})
    np.testing.assert_array_equal(res.t_s, [0.1, 0.2, 0.30000000000000004])  # (k + 1) dt
    np.testing.assert_array_equal(res.state[:, 0], [0.5, 0.75, 0.875])
    np.testing.assert_array_equal(res.input[:, 0], [0.5, 0.25, 0.125])
    np.testing.assert_array_equal(res.reference, [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(res.estimates["error"][:, 0], [1.0, 0.5, 0.25])
    assert res.signals["big"].dtype == bool and list(res.signals["big"]) == [True, True, False]
    assert not res.stopped and res.stop_time_s == math.inf


def test_before_sampling_and_the_plant_clock():
    res = fly(Integrator(), HalfWay(), lambda t: 1.0, dt_s=0.1, n_steps=3, sample="before", clock="plant")
    np.testing.assert_array_equal(res.state[:, 0], [0.0, 0.5, 0.75])  # what the controller measured
    np.testing.assert_array_equal(res.t_s, [0.0, 0.1, 0.1 + 0.1])  # the plant's accumulated clock


def test_reference_is_read_at_the_step_start():
    seen = []
    fly(Integrator(), HalfWay(), lambda t: seen.append(t) or 1.0, dt_s=0.5, n_steps=3,
        before_step=lambda t: seen.append(-t))
    assert seen == [-0.0, 0.0, -0.5, 0.5, -1.0, 1.0]


def test_stop_records_the_stopping_step():
    res = fly(Integrator(), HalfWay(), lambda t: 1.0, dt_s=1.0, n_steps=10, stop=lambda p, x: x[0] > 0.8)
    assert res.stopped and len(res.t_s) == 3 and res.stop_time_s == 3.0
    assert res.state[-1, 0] == 0.875


def test_a_finished_controller_ends_the_run_unrecorded():
    res = fly(Integrator(), HalfWay(finish_after=2), None, dt_s=1.0, n_steps=10, sample="before")
    assert res.stopped and len(res.t_s) == 2 and res.stop_time_s == 2.0
    assert res.reference.shape == (2, 0)  # the controller held its own reference
    empty = fly(Integrator(), HalfWay(finish_after=0), None, dt_s=1.0, n_steps=10)
    assert empty.stopped and empty.t_s.shape == (0,)


def test_result_as_keeps_the_columns_and_adds_fields():
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Named(ScenarioResult):
        label: str = ""

    res = fly(Integrator(), HalfWay(), lambda t: 1.0, dt_s=1.0, n_steps=2)
    named = result_as(Named, res, label="x")
    assert isinstance(named, ScenarioResult) and named.label == "x" and named.state is res.state


@pytest.mark.parametrize("kwargs", [dict(dt_s=0.0, n_steps=1), dict(dt_s=math.nan, n_steps=1),
                                    dict(dt_s=0.1, n_steps=0), dict(dt_s=0.1, n_steps=1, sample="during"),
                                    dict(dt_s=0.1, n_steps=1, clock="wall")])
def test_bad_arguments(kwargs):
    with pytest.raises(ValueError):
        fly(Integrator(), HalfWay(), lambda t: 1.0, **kwargs)
