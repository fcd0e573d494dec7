"""The 4.4 law's state in public: what :class:`~uvpilot.control.tracking.LpvFtcTracking`'s law, mass estimator,
fault observer and step memory carry from step to step (``state()`` / ``restore()``, ``memory()`` /
``restore_memory()``), which the compiled pipeline writes its kernel's state through.

A tracking restored from another's state after 300 steps must then step exactly as that one does: every
command and diagnostic bit-equal for 300 more steps. A field the state left out would show as a difference,
and the control (a fresh tracking left at its reset) shows that the 300 steps did leave a state to carry.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import uvpilot.shipped
from uvpilot.control.tracking import TrackingReference
from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.missions import load_mission
from uvpilot.models.signals import NavState
from uvpilot.vehicles.usv.pipeline import GncParams, GncPipeline

MISSION = Path(uvpilot.shipped.__file__).parent / "missions" / "thesis" / "lpv-scenario1.yaml"
DT_S = 0.02


def _tracking():  # type: ignore[no-untyped-def]
    mission = load_mission(MISSION)
    vessel = load_vessel(mission.vessel)
    return GncPipeline(GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control)).controller


def _inputs(k: int) -> tuple[NavState, TrackingReference]:
    """A boat turning through several turns at about 0.5 m/s (the heading unwraps), with a speed step at k = 250."""
    yaw = math.remainder(0.004 * k * k / 50.0, 2 * math.pi)
    u = 0.45 + 0.05 * math.sin(0.03 * k)
    nav = NavState(t_s=k * DT_S, north_m=0.0, east_m=0.0, down_m=0.0, vn_mps=u * math.cos(yaw),
                   ve_mps=u * math.sin(yaw), vd_mps=0.0, roll_rad=0.0, pitch_rad=0.0, yaw_rad=yaw,
                   roll_rate_rad_s=0.0, pitch_rate_rad_s=0.0, yaw_rate_rad_s=0.008 * k / 50.0 * 2.0)
    ref = TrackingReference(heading_cmd_rad=math.remainder(yaw + 0.2 * math.sin(0.01 * k), 2 * math.pi),
                            speed_cmd_mps=0.5 if k < 250 else 0.6, xtrack_m=0.0, path_angle_rad=0.0,
                            curvature_per_m=0.0)
    return nav, ref


def _same(a: tuple, b: tuple) -> bool:  # type: ignore[type-arg]
    (tu_a, tr_a, da), (tu_b, tr_b, db) = a, b
    keys = sorted(da)
    return (tu_a, tr_a) == (tu_b, tr_b) and keys == sorted(db) and np.array_equal(
        [da[k] for k in keys], [db[k] for k in keys], equal_nan=True)


def test_a_tracking_restored_from_anothers_state_steps_as_that_one_to_the_bit() -> None:
    a, b, control = _tracking(), _tracking(), _tracking()
    for k in range(300):
        a.step(DT_S, *_inputs(k))
    b.law.restore(a.law.state())
    b.mass_estimator.restore(a.mass_estimator.state())
    b.observer.restore(a.observer.state())
    b.restore_memory(a.memory())
    assert a.law.state().gain is not None and a.memory().psi_rad is not None
    differed = 0
    for k in range(300, 600):
        inputs = _inputs(k)
        out_a = a.step(DT_S, *inputs)
        assert _same(out_a, b.step(DT_S, *inputs)), k
        differed += not _same(out_a, control.step(DT_S, *inputs))
    assert differed > 250


def test_a_state_is_a_copy() -> None:
    """Changing a state taken from a law, estimator or observer changes nothing in it."""
    t = _tracking()
    for k in range(20):
        t.step(DT_S, *_inputs(k))
    law, est, obs = t.law.state(), t.mass_estimator.state(), t.observer.state()
    before = (t.law.state().z.tolist(), t.mass_estimator.state().regressor_filters.tolist(),
              t.observer.state().M.tolist())
    law.z[:] = 9.0
    est.regressor_filters[:] = 9.0
    obs.M[:] = 9.0
    assert (t.law.state().z.tolist(), t.mass_estimator.state().regressor_filters.tolist(),
            t.observer.state().M.tolist()) == before
