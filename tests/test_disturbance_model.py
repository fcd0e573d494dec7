"""Time-windowed body-axis disturbances (uvpilot.models.disturbance), their YAML and the simulator."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from uvpilot.loading.catalogue import load_vessel
from uvpilot.errors import MissionError
from uvpilot.vehicles.usv.schema import SimSpec, SimStart
from uvpilot.loading.missions import parse_mission
from uvpilot.models.current import CurrentParams
from uvpilot.models.disturbance import DisturbanceSpec, total_force
from uvpilot.models.signals import ActuatorCommand
from uvpilot.vehicles.usv.plant import SimulatedUsv

V32 = load_vessel("thesis-3.2")  # m11 25.8, m22 33.8, m33 2.76, d22 17, d33 0.5


def test_constant_sway_is_m22_a_inside_its_window_only():
    d = DisturbanceSpec("sway", "constant", -0.4, start_s=60.0, end_s=140.0)
    assert d.force(59.999, V32).tolist() == [0.0, 0.0, 0.0]
    assert d.force(60.0, V32) == pytest.approx([0.0, -13.52, 0.0])  # 33.8 * -0.4
    assert d.force(139.99, V32) == pytest.approx([0.0, -13.52, 0.0])
    assert d.force(140.0, V32).tolist() == [0.0, 0.0, 0.0]  # the window is [start, end)


def test_sine_uses_the_simulation_time_not_the_time_since_onset():
    d = DisturbanceSpec("sway", "sine", 0.4, start_s=60.0, omega_rad_s=0.1)
    # 33.8 * 0.4 * sin(0.1 * 70) = 13.52 * 0.656987 = 8.88246
    assert d.force(70.0, V32)[1] == pytest.approx(13.52 * math.sin(7.0))
    assert d.force(70.0, V32)[1] == pytest.approx(8.88246, rel=1e-5)
    assert d.force(59.0, V32)[1] == 0.0
    assert d.force(1e6, V32)[1] == pytest.approx(13.52 * math.sin(1e5))  # no end


def test_surge_and_yaw_use_m11_and_m33_and_forces_add():
    specs = (DisturbanceSpec("surge", "constant", 0.2), DisturbanceSpec("yaw", "constant", 0.1),
             DisturbanceSpec("yaw", "constant", -0.05, start_s=10.0))
    assert total_force(specs, 5.0, V32) == pytest.approx([5.16, 0.0, 0.276])  # 25.8 * 0.2, 2.76 * 0.1
    assert total_force(specs, 10.0, V32) == pytest.approx([5.16, 0.0, 0.138])
    assert total_force((), 5.0, V32).tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("kw, match", [
    (dict(axis="heave"), "axis"),
    (dict(kind="ramp"), "kind"),
    (dict(amplitude=math.nan), "amplitude"),
    (dict(start_s=-1.0), "start_s"),
    (dict(start_s=5.0, end_s=5.0), "end_s"),
    (dict(end_s=math.nan), "end_s"),
    (dict(kind="sine", omega_rad_s=0.0), "omega_rad_s"),
    (dict(omega_rad_s=0.1), "omega_rad_s"),
])
def test_spec_refuses_bad_values(kw, match):
    base = dict(axis="sway", kind="constant", amplitude=0.1)
    with pytest.raises(ValueError, match=match):
        DisturbanceSpec(**{**base, **kw})


def _still_world(**kw) -> SimSpec:
    return SimSpec(start=SimStart(0.0, 0.0, 0.0, 0.0), current=CurrentParams(), waves=None, duration_s=100.0,
                   seed=0, faults=(), **kw)


def test_simulator_applies_a_sway_disturbance():
    # at rest with neutral actuators and r = 0 the sway equation is m22 v' + d22 v = m22 a
    # (no Coriolis term m11 u r, no Munk moment (m11 - m22) u v): a first-order lag from 0
    a = -0.4
    sim = SimulatedUsv(V32, _still_world(disturbances=(DisturbanceSpec("sway", "constant", a),)))
    for _ in range(100):  # 2 s
        sim.step(ActuatorCommand.neutral())
    v_hand = V32.m22 * a / V32.d22 * (1.0 - math.exp(-V32.d22 / V32.m22 * 2.0))  # -0.79529 * 0.63430
    assert v_hand == pytest.approx(-0.50445, abs=1e-5)
    assert sim.state[4] == pytest.approx(v_hand, rel=1e-7)
    assert sim.state[3] == 0.0 and sim.state[5] == 0.0


def test_simulator_adds_the_disturbance_to_the_external_force():
    # both on yaw: m33 r' + d33 r = m33 a + M, with u = v = 0 nothing couples
    a, moment = 0.01, 0.05
    sim = SimulatedUsv(V32, _still_world(disturbances=(DisturbanceSpec("yaw", "constant", a),)),
                       external_force=lambda t: np.array([0.0, 0.0, moment]))
    for _ in range(100):
        sim.step(ActuatorCommand.neutral())
    total = V32.m33 * a + moment  # 0.0276 + 0.05 = 0.0776 N m
    r_hand = total / V32.d33 * (1.0 - math.exp(-V32.d33 / V32.m33 * 2.0))  # 0.1552 * 0.30394
    assert r_hand == pytest.approx(0.047171, rel=1e-4)
    assert sim.state[5] == pytest.approx(r_hand, rel=1e-7)
    assert sim.state[3] == 0.0 and sim.state[4] == 0.0


def test_simulator_switches_the_window_at_the_substep():
    # force on [0.5, 1.0) s only: after it, v decays from its value at 1.0 s
    d = DisturbanceSpec("sway", "constant", 0.3, start_s=0.5, end_s=1.0)
    sim = SimulatedUsv(V32, _still_world(disturbances=(d,)))
    for _ in range(25):
        sim.step(ActuatorCommand.neutral())
    assert sim.state[4] == 0.0  # nothing before 0.5 s
    for _ in range(75):  # to 2.0 s
        sim.step(ActuatorCommand.neutral())
    k = V32.d22 / V32.m22
    v_hand = V32.m22 * 0.3 / V32.d22 * (1.0 - math.exp(-k * 0.5)) * math.exp(-k * 1.0)
    assert sim.state[4] == pytest.approx(v_hand, rel=1e-6)


def test_no_disturbance_keeps_the_external_force_object():
    f = lambda t: np.zeros(3)  # noqa: E731
    assert SimulatedUsv(V32, _still_world(), external_force=f).external_force is f
    assert SimulatedUsv(V32, _still_world()).external_force is None


# ---------------------------------------------------------------- YAML

MISSION = """\
vehicle: usv
vessel: thesis-3.2
speed_mps: 0.1
waypoints:
  - [20, 2]
sim:
  duration_s: 200
  disturbances:
"""


def parse(items: str):
    return parse_mission(MISSION + items, "d.yaml")


def error_of(items: str) -> MissionError:
    with pytest.raises(MissionError) as ei:
        parse(items)
    return ei.value


def test_yaml_disturbances_parse_to_specs():
    m = parse("    - {axis: sway, kind: constant, accel_mps2: -0.4, start_s: 60, end_s: 140}\n"
              "    - {axis: sway, kind: sine, amplitude_mps2: 0.4, omega_rad_s: 0.1, start_s: 60}\n"
              "    - {axis: yaw, kind: constant, accel_rad_s2: 0.01}\n")
    assert m.sim is not None
    assert m.sim.disturbances == (
        DisturbanceSpec("sway", "constant", -0.4, 60.0, 140.0),
        DisturbanceSpec("sway", "sine", 0.4, 60.0, math.inf, 0.1),
        DisturbanceSpec("yaw", "constant", 0.01, 0.0, math.inf),
    )


def test_no_disturbances_is_an_empty_tuple():
    m = parse_mission(MISSION.replace("  disturbances:\n", ""), "d.yaml")
    assert m.sim is not None and m.sim.disturbances == ()
    assert next(f for f in dataclasses.fields(SimSpec) if f.name == "disturbances").default == ()


@pytest.mark.parametrize("item, field, text", [
    ("{axis: heave, kind: constant, accel_mps2: 1}", "sim.disturbances[0].axis", "surge, sway, yaw"),
    ("{axis: sway, kind: constant, accel_mps2: 1, start_s: 60, end_s: 50}", "sim.disturbances[0].end_s",
     "end_s > start_s = 60"),
    ("{axis: sway, kind: constant, accel_mps2: .nan}", "sim.disturbances[0].accel_mps2", "finite"),
    ("{axis: sway, kind: sine, amplitude_mps2: 0.4, omega_rad_s: .nan}", "sim.disturbances[0].omega_rad_s",
     "finite"),
    ("{axis: sway, kind: sine, amplitude_mps2: 0.4}", "sim.disturbances[0]", "omega_rad_s"),
    ("{axis: sway, kind: constant, accel_mps2: 1, start_s: 200}", "sim.disturbances[0].start_s",
     "before the end of the run"),
    ("{axis: yaw, kind: constant, accel_mps2: 1}", "sim.disturbances[0].accel_mps2", "takes accel_rad_s2"),
    ("{axis: sway, kind: sine, accel_mps2: 1, omega_rad_s: 1}", "sim.disturbances[0].accel_mps2",
     "takes amplitude_mps2"),
    ("{axis: sway, kind: constant, accel_mps2: 1, omega_rad_s: 1}", "sim.disturbances[0].omega_rad_s",
     "only applies to kind: sine"),
    ("{axis: sway, kind: constant, accel_mps2: 1, phase: 2}", "sim.disturbances[0].phase", "phase"),
    ("7", "sim.disturbances[0]", "expected a disturbance mapping"),
])
def test_bad_disturbance_names_file_line_and_field(item, field, text):
    e = error_of(f"    - {item}\n")
    assert e.file == "d.yaml"
    assert e.line == 9
    assert e.field == field
    assert text in e.message
    assert str(e).startswith(f"d.yaml:9: {field}: ")


def test_bad_disturbance_on_a_later_line_reports_that_line():
    e = error_of("    - {axis: sway, kind: constant, accel_mps2: 0.1}\n"
                 "    - {axis: surge, kind: constant, accel_mps2: 0.1, end_s: -1}\n")
    assert (e.line, e.field) == (10, "sim.disturbances[1].end_s")
