"""The simulated USV: determinism, wire rounding, faults at run time, physics it must show."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from uvpilot.config import load_vessel
from uvpilot.mission import SimSpec, SimStart
from uvpilot.models.current import CurrentParams
from uvpilot.models.faults import FaultSpec
from uvpilot.models.signals import ActuatorCommand, to_f32
from uvpilot.models.waves import WaveParams
from uvpilot.sitl.usv import SimulatedUsv

VESSEL = load_vessel("thesis-3.1")


def spec(**kw) -> SimSpec:
    base = dict(start=SimStart(0.0, 0.0, 0.0, 0.0), current=CurrentParams(), waves=None, duration_s=100.0,
                seed=3, faults=())
    base.update(kw)
    return SimSpec(**base)


def fly(sim: SimulatedUsv, steps: int, cmd: ActuatorCommand) -> np.ndarray:
    out = np.empty((steps, 6))
    for k in range(steps):
        sim.step(cmd)
        out[k] = sim.state
    return out


def test_same_seed_same_trajectory_bit_for_bit_and_another_seed_differs():
    world = dict(current=CurrentParams(speed_mps=0.3, direction_rad=0.5, kind="gauss_markov", mu0_per_s=0.05,
                                       sigma=0.02, min_mps=0.1, max_mps=0.5),
                 waves=WaveParams(sway_n=0.3, yaw_nm=0.02))
    cmd = ActuatorCommand(0.2, 0.5)
    a = fly(SimulatedUsv(VESSEL, spec(**world)), 500, cmd)
    b = fly(SimulatedUsv(VESSEL, spec(**world)), 500, cmd)
    c = fly(SimulatedUsv(VESSEL, spec(seed=4, **world)), 500, cmd)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_nav_is_float32_and_time_is_whole_milliseconds():
    sim = SimulatedUsv(VESSEL, spec(start=SimStart(1.0 / 3.0, 0.1, 0.3, 1.0)))
    n0 = sim.nav()
    assert n0.north_m == to_f32(1.0 / 3.0) and n0.north_m != 1.0 / 3.0  # float32 LOCAL_POSITION_NED.x
    assert n0.vn_mps == to_f32(math.cos(0.3)) and n0.yaw_rad == to_f32(0.3)
    sim.step(ActuatorCommand(0.1, 0.4))
    n = sim.nav()
    assert n.t_s == 0.02
    assert n.north_m == to_f32(n.north_m) and n.yaw_rad == to_f32(n.yaw_rad)
    with pytest.raises(ValueError, match="whole number of milliseconds"):
        SimulatedUsv(VESSEL, dataclasses.replace(spec(), dt_s=0.0125))


def test_drift_in_a_current_with_no_thrust_matches_the_current():
    # towards 30 deg at 0.3 m/s: after ~20 sway/surge time constants the hull moves with the water
    sim = SimulatedUsv(VESSEL, spec(current=CurrentParams(speed_mps=0.3, direction_rad=math.radians(30))))
    fly(sim, 2500, ActuatorCommand.neutral())
    n = sim.nav()
    assert n.vn_mps == pytest.approx(0.3 * math.cos(math.radians(30)), abs=1e-4)
    assert n.ve_mps == pytest.approx(0.3 * math.sin(math.radians(30)), abs=1e-4)


def test_full_throttle_gives_the_top_speed_max_thrust_over_d11():
    sim = SimulatedUsv(VESSEL, spec())
    fly(sim, 3000, ActuatorCommand(0.0, 1.0))  # 60 s, ~75 surge time constants m11/d11 = 0.8 s
    assert sim.truth().u_mps == pytest.approx(8.0 / 2.436, rel=1e-6)


def test_injected_outage_removes_steering_and_clearing_restores_it():
    sim = SimulatedUsv(VESSEL, spec(start=SimStart(0.0, 0.0, 0.0, 1.5)))
    fly(sim, 50, ActuatorCommand(1.0, 0.5))
    assert sim.truth().rudder == pytest.approx(6.0, rel=1e-3)
    sim.inject_fault(FaultSpec("rudder", "outage", start_s=sim.t_s))
    fly(sim, 5, ActuatorCommand(1.0, 0.5))
    assert sim.truth().rudder == 0.0
    sim.clear_faults("rudder")
    fly(sim, 1, ActuatorCommand(1.0, 0.5))
    assert sim.truth().rudder == pytest.approx(6.0, rel=1e-3)
    assert sim.faults == ()


def test_scheduled_loss_of_effectiveness_scales_the_steering_output():
    sim = SimulatedUsv(VESSEL, spec(faults=(FaultSpec("rudder", "loe", start_s=1.0, end_s=2.0, value=0.4),)))
    fly(sim, 40, ActuatorCommand(0.5, 0.0))  # 0.8 s: healthy, lag settled to 3 N
    assert sim.truth().rudder == pytest.approx(3.0, rel=1e-3)
    fly(sim, 25, ActuatorCommand(0.5, 0.0))  # 1.3 s: 60 % of 3 N
    assert sim.truth().rudder == pytest.approx(1.8, rel=1e-3)
    fly(sim, 50, ActuatorCommand(0.5, 0.0))  # 2.3 s: over
    assert sim.truth().rudder == pytest.approx(3.0, rel=1e-3)
