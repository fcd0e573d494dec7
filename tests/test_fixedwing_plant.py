"""The simulated fixed-wing as the SITL serves it: what it reports, how it reads demands and failures."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.catalogue import load_fixedwing_airframe
from uvpilot.vehicles.fixedwing.command import SurfaceCommand
from uvpilot.vehicles.fixedwing.schema import FixedWingSimSpec, FixedWingSimStart
from uvpilot.vehicles.fixedwing.pipeline import state_from_nav
from uvpilot.vehicles.fixedwing.plant import SimulatedFixedWing


@pytest.fixture()
def plant() -> SimulatedFixedWing:
    sim = FixedWingSimSpec(FixedWingSimStart(100.0, -50.0, math.radians(30.0)), duration_s=60.0, altitude_m=300.0)
    return SimulatedFixedWing(load_fixedwing_airframe("thesis-5.3"), sim)


def test_it_reports_what_an_arduplane_reports(plant) -> None:
    nav = plant.nav()
    assert (nav.north_m, nav.east_m, nav.down_m) == (100.0, -50.0, -300.0)
    assert math.hypot(nav.vn_mps, nav.ve_mps) == pytest.approx(139.0, rel=1e-6)
    assert math.atan2(nav.ve_mps, nav.vn_mps) == pytest.approx(math.radians(30.0), abs=1e-6)
    cmd = SurfaceCommand(0.1, 0.2, 0.3, -0.2)
    for _ in range(100):
        plant.step(cmd)
    nav = plant.nav()
    x = plant.model.x
    assert nav.roll_rad == pytest.approx(x[7], rel=1e-6) and nav.pitch_rad == pytest.approx(x[3], rel=1e-6)
    assert (nav.roll_rate_rad_s, nav.pitch_rate_rad_s, nav.yaw_rate_rad_s) == pytest.approx(
        (x[5], x[2], x[6]), rel=1e-6)
    # the pipeline reads the nine states and the altitude back from it (float32 on the wire: ~1e-7 relative)
    x10 = state_from_nav(nav, 139.0)
    assert x10[:9] == pytest.approx(x, rel=1e-4, abs=1e-5)
    assert x10[9] == pytest.approx(plant.model.up_m, rel=1e-6)


def test_actuator_controls_and_servo_outputs(plant) -> None:
    cmd = SurfaceCommand(0.5, -0.25, 1.0, -1.0)
    assert SurfaceCommand.from_controls(cmd.controls()) == cmd
    assert plant.command_from_controls([2.0, 0.0, 0.0, 0.0, 0, 0, 0, 0]).aileron == 1.0  # clamped
    assert plant.servo_output_us()[:4] == (1500, 1500, 1500, 1500)
    surfaces = plant.model.surfaces  # moved alone: this much aileron would roll the aircraft over
    for k in range(50):  # 1 s: every surface reaches its demand at 60-120 deg/s
        surfaces.step(plant.dt_s, k * plant.dt_s, cmd.to_rad(surfaces.params.input_limits))
    # ArduPlane's servos: 1 aileron, 2 elevator, 3 throttle, 4 rudder; 500 us per 25 deg; the throttle
    # (asked for -0.25 of its 9.463 range) has moved 1.047 units in the second: 1500 - 500 * 1.047 / 9.463
    assert plant.servo_output_us()[:4] == (2000, 1750, 1445, 1000)


def test_inject_failure_sticks_cuts_and_clears_a_surface(plant) -> None:
    for _ in range(5):
        plant.step(SurfaceCommand(0.0, 0.0, 0.02, 0.0))
    servo, motor = mavlink2.FAILURE_UNIT_SYSTEM_SERVO, mavlink2.FAILURE_UNIT_SYSTEM_MOTOR
    plant.inject_failure((servo, mavlink2.FAILURE_TYPE_STUCK, 1))  # aileron stuck where it is
    held = plant.model.surfaces.position[2]
    for _ in range(5):
        plant.step(SurfaceCommand(0.0, 0.0, -0.02, 0.0))
    assert plant.model.surfaces.delivered[2] == held == pytest.approx(math.radians(0.5)) and plant.fault_active()
    plant.inject_failure((servo, mavlink2.FAILURE_TYPE_OK, 1))
    plant.step(SurfaceCommand(0.0, 0.0, -0.02, 0.0))
    assert plant.model.surfaces.delivered[2] == plant.model.surfaces.position[2]
    plant.inject_failure((motor, mavlink2.FAILURE_TYPE_OFF, 1))  # the throttle: an outage
    plant.step(SurfaceCommand(0.0, 1.0, 0.0, 0.0))
    assert plant.model.surfaces.delivered[1] == 0.0 and plant.servo_output_us()[2] == 0
    with pytest.raises(LookupError):
        plant.inject_failure((mavlink2.FAILURE_UNIT_SENSOR_GPS, mavlink2.FAILURE_TYPE_OFF, 1))
    with pytest.raises(ValueError, match="instance 4 does not exist"):
        plant.inject_failure((servo, mavlink2.FAILURE_TYPE_OFF, 4))
    assert not plant.crashed()
