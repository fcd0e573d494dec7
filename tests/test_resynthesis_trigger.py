"""The boat's re-synthesis trigger (uvpilot.vehicles.resynthesis.ResynthesisTrigger) on a hand-built estimate:
a rudder that fails and then recovers, sampled at dt = 0.02 s (the 50 Hz loop) with settle_s = 2 s."""

from __future__ import annotations

import math

import pytest

from uvpilot.fdd.estimate_settle import EstimateSettleParams
from uvpilot.vehicles.resynthesis import ResynthesisTrigger

DT_S = 0.02
PARAMS = EstimateSettleParams(threshold=0.7, settle_s=2.0, band=0.05, rearm_change=0.1)


def test_a_rudder_that_fails_then_recovers_asks_for_its_level_then_for_1() -> None:
    trigger = ResynthesisTrigger(PARAMS, "lpv-ftc", "lpv_eff_rudder", "RUD", delay_s=0.5)
    asked: list[float] = []

    def solve_for(level: float):  # type: ignore[no-untyped-def]
        asked.append(level)
        return lambda: level

    requests = []
    # healthy for 4 s, the rudder at 0.5 for 6 s, healthy again for 6 s; a step without the estimate at 12 s
    for k in range(800):
        t_s = k * DT_S
        estimate = 1.0 if t_s < 4.0 or t_s >= 10.0 else 0.5
        diag = {} if k == 600 else {"lpv_eff_rudder": estimate}
        req = trigger.step(DT_S, t_s, diag, solve_for)
        if req is not None:
            requests.append(req)
    fault, back = requests
    # the fault's window starts at sample 200 and lasts 2 s at sample 300; the recovery's starts at 500,
    # restarts after the missing estimate at 600 (sample 601) and lasts 2 s at sample 701
    assert (fault.t_s, fault.effectiveness) == (pytest.approx(300 * DT_S), pytest.approx(0.5, abs=1e-12))
    assert (back.t_s, back.effectiveness) == (pytest.approx(701 * DT_S), 1.0)
    assert asked == [pytest.approx(0.5, abs=1e-12), 1.0] and back.solve() == 1.0
    assert back.started_text() == "uvpilot: fault estimate RUD 1.00 settled for 2 s: re-designing lpv-ftc; " \
                                  "its present gain flies until then"
    assert back.delay_s == 0.5 and math.isclose(back.settle_s, 2.0)
