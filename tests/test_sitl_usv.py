"""The simulated USV: determinism, wire rounding, faults at run time, physics it must show."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from uvpilot.loading.catalogue import load_vessel, load_vessel_dynamics
from uvpilot.mission import PayloadChange
from uvpilot.vehicles.usv.schema import SimSpec, SimStart
from uvpilot.models.current import CurrentParams
from uvpilot.models.faults import FaultSpec
from uvpilot.models.lpv_usv import LpvUsvModel
from uvpilot.models.signals import ActuatorCommand, to_f32
from uvpilot.models.waves import WaveParams
from uvpilot.vehicles.usv.plant import SimulatedUsv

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


# ---------------------------------------------------------------- dynamics: lpv-178 (thesis 4.4, Table 4.3)

V43 = load_vessel("thesis-4.3")
DYN43 = load_vessel_dynamics("thesis-4.3")
N_THETA = 0.0284 * 180.0 / math.pi  # Table 4.3: N m per rad of rudder


def spec43(**kw) -> SimSpec:
    return spec(dynamics=DYN43, **kw)


def test_thesis_43_vessel_flies_the_lpv_model_at_23_8_kg():
    assert DYN43.kind == "lpv-178" and DYN43.mass_kg == 23.8 and DYN43.mass_dependent
    sim = SimulatedUsv(V43, spec43())
    assert isinstance(sim.model, LpvUsvModel) and sim.mass_kg == 23.8
    assert SimulatedUsv(VESSEL, spec()).mass_kg is None


def test_yaw_rate_settles_at_n_theta_theta_over_d33_of_the_present_mass():
    """(178): r' = -d33(m)/m33 r + N_theta theta / m33, so r_ss = N_theta l theta / (1.9 + 0.046 m).

    Half rudder is 15 deg = 0.26180 rad: 23.8 kg r_ss = 1.62720 * 0.26180 / 2.9948 = 0.14225 rad/s;
    from 10 s 63.8 kg, d33 = 4.8348, r_ss = 0.08811 rad/s; from 20.5 s half the rudder is lost,
    0.04406 rad/s. The yaw time constant m33 / d33 <= 0.92 s, so 9.5 s settles it to 1e-4.
    (The fault starts after the 20 s sample: an actuator step returns, and the physics
    holds, the output at the end of the step, so a fault at 20 s would act from 19.99 s.)
    """
    faults = (FaultSpec("rudder", "loe", start_s=20.5, value=0.5),)
    sim = SimulatedUsv(V43, spec43(faults=faults, payload=(PayloadChange(10.0, 63.8),)))
    theta = math.radians(15.0)
    cmd = ActuatorCommand(0.5, 0.0)
    for t_end, mass, loss in ((10.0, 23.8, 1.0), (20.0, 63.8, 1.0), (30.0, 63.8, 0.5)):
        fly(sim, 500, cmd)
        assert sim.t_s == pytest.approx(t_end)
        r_ss = N_THETA * loss * theta / (1.9 + 0.046 * mass)
        assert sim.truth().r_rad_s == pytest.approx(r_ss, rel=1e-4)
        assert sim.truth().v_mps == 0.0  # (178) has no sway
    assert sim.mass_kg == 63.8 and sim.mass_at(9.99) == 23.8


def test_a_yaw_moment_turns_it_and_a_sway_force_does_nothing():
    """External yaw moment 0.1 N m: r_ss = 0.1 / d33 = 0.1 / 2.9948 = 0.033391 rad/s; sway is not modelled."""
    yaw = SimulatedUsv(V43, spec43(), external_force=lambda t: np.array([0.0, 0.0, 0.1]))
    fly(yaw, 500, ActuatorCommand())
    assert yaw.truth().r_rad_s == pytest.approx(0.1 / 2.9948, rel=1e-4)
    sway = SimulatedUsv(V43, spec43(), external_force=lambda t: np.array([0.0, 5.0, 0.0]))
    assert np.array_equal(fly(sway, 100, ActuatorCommand())[-1], np.zeros(6))


def test_position_follows_kinematics_1_with_the_current():
    """At rest, no thrust, 0.3 m/s current towards east: the hull drifts east at 0.3 m/s (0 through the water)."""
    sim = SimulatedUsv(V43, spec43(current=CurrentParams(speed_mps=0.3, direction_rad=math.pi / 2)))
    fly(sim, 1000, ActuatorCommand())  # 20 s
    t = sim.truth()
    assert (t.north_m, t.east_m) == pytest.approx((0.0, 6.0), abs=1e-9)
    assert (t.u_mps, t.v_mps) == pytest.approx((0.0, 0.3), abs=1e-12)  # heading 0: the current is body sway
    # heading 45 deg, 0.5 m/s through still water, no rudder: straight along the 45 deg line
    run = SimulatedUsv(V43, spec43(start=SimStart(0.0, 0.0, math.pi / 4, 0.5)))
    fly(run, 500, ActuatorCommand(0.0, 0.0))
    t = run.truth()
    assert t.north_m == pytest.approx(t.east_m, rel=1e-12) and t.psi_rad == pytest.approx(math.pi / 4, abs=1e-15)
    # no thrust: u = 0.5 exp(-d11 t / m11), distance = 0.5 m11 / d11 (1 - exp(-d11 t / m11)) over 10 s
    dist = 0.5 * 25.8 / 0.7225 * (1.0 - math.exp(-0.7225 * 10.0 / 25.8))
    assert math.hypot(t.north_m, t.east_m) == pytest.approx(dist, rel=1e-9)
