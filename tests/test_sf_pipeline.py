"""The Serret-Frenet controllers of Table 3.3 as control laws of the GNC pipeline (3.2, issue 3).

The whole-mission runs fly missions/thesis/sf-scenario1.yaml with its disturbance scaled
into the linear range by sf_scenario.linear_range_scale (at the thesis's amplitude the
vessel cannot hold the path; docs/thesis-deviations.md item 35).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.params import CONTROL_LAWS, ControlParams, SfControlParams
from uvpilot.control.sf_controllers import SfControllerParams, design_sf, make_sf_controller
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.control.tracking import CONTROLLERS, SfTracking, TrackingReference, make_controller
from uvpilot.errors import MissionError
from uvpilot.guidance.follower import PathFollower
from uvpilot.guidance.params import GuidanceParams
from uvpilot.guidance.route import Route
from uvpilot.loading.missions import load_mission, parse_mission
from uvpilot.models.actuator import Actuator
from uvpilot.models.signals import NavState
from uvpilot.models.usv import UsvModel
from uvpilot.sitl.inprocess import run_mission
from uvpilot.experiments.sf_scenario import linear_range_scale

V32 = load_vessel("thesis-3.2")
SCENARIO1 = Path(__file__).resolve().parents[1] / "missions" / "thesis" / "sf-scenario1.yaml"
SF_LAWS = [f"sf-controller-{i}" for i in range(1, 6)]


# designs come from the session's cache (tests/conftest.py): solved once per run of the suite, not once
# per module; the cold solve and the cache hit are test_second_construction_reads_the_design_from_the_cache's


@pytest.fixture(scope="module")
def sf3() -> SfTracking:
    ctrl = make_controller(V32, ControlParams(law="sf-controller-3"))
    assert isinstance(ctrl, SfTracking)
    return ctrl


def nav_of(state: np.ndarray, t_s: float = 0.0) -> NavState:
    """NavState of a body-axis state [n, e, psi, u, v, r] (ground velocity rotated by (1))."""
    n, e, psi, u, v, r = (float(x) for x in state)
    c, s = math.cos(psi), math.sin(psi)
    return NavState(t_s=t_s, north_m=n, east_m=e, down_m=0.0, vn_mps=c * u - s * v, ve_mps=s * u + c * v,
                    vd_mps=0.0, roll_rad=0.0, pitch_rad=0.0, yaw_rad=psi, roll_rate_rad_s=0.0,
                    pitch_rate_rad_s=0.0, yaw_rate_rad_s=r)


def test_the_five_laws_are_registered_by_name():
    assert set(SF_LAWS) <= set(CONTROL_LAWS) and set(SF_LAWS) <= set(CONTROLLERS)
    assert ControlParams().sf == SfControlParams(design_speed_mps=0.1)


def test_design_uses_the_vessel_rudder_limits_the_scenario_runner_uses(sf3):
    # thesis-3.2: +-35 deg, +-20 deg/s, the defaults design_sf uses in sf_scenario.py
    assert sf3.design.params == SfControllerParams()
    assert sf3.design.model.actuator_a_per_s == 1.0 and sf3.design.model.actuator_b_per_s == 1.0


def test_measurement_signs_on_a_north_and_an_east_going_path(sf3):
    sf3.reset()
    # north-going line east = 2 of the mission: east of it is right of it, e > 0
    m = load_mission(SCENARIO1)
    f = PathFollower(m.guidance)
    f.reset(m.route(), np.array([1.6, 1.0]))
    first = f.step(0.0, 0.02, np.array([1.6, 1.0]), np.array([0.0, 0.1]), math.pi / 2)
    # the start is within WP1's switching distance: the first step is already on [0, 2] -> [20, 2]
    assert first.reached == (0,) and first.xtrack_m == pytest.approx(-1.0)
    g = f.step(0.02, 0.02, np.array([5.0, 2.5]), np.array([0.1, 0.0]), 0.2)
    assert g.xtrack_m == pytest.approx(0.5) and g.path_angle_rad == pytest.approx(0.0)
    ref = TrackingReference(g.heading_cmd_rad, 0.1, g.xtrack_m, g.path_angle_rad, 0.0)
    meas = sf3.measurement(nav_of(np.array([5.0, 2.5, 0.2, 0.1, 0.03, -0.01])), ref)
    # the scenario runner's e = east - 2 = 0.5 and psi_e = psi = 0.2
    assert meas == pytest.approx([0.5, 0.2, -0.01, 0.03, 0.0])
    # east-going line north = 0: south of it is right of it; heading 100 deg is psi_e = +10 deg
    f2 = PathFollower(GuidanceParams(path="straight", law="los"))
    f2.reset(Route(np.array([[0.0, 0.0], [0.0, 20.0]]), (0.1, 0.1), (None, None), (0, 1)), np.array([0.0, 0.0]))
    g2 = f2.step(0.0, 0.02, np.array([-0.3, 5.0]), np.array([0.0, 0.1]), math.radians(100.0))
    assert g2.xtrack_m == pytest.approx(0.3) and g2.path_angle_rad == pytest.approx(math.pi / 2)
    ref2 = TrackingReference(0.0, 0.1, g2.xtrack_m, g2.path_angle_rad, 0.0)
    meas2 = sf3.measurement(nav_of(np.array([-0.3, 5.0, math.radians(100.0), 0.1, 0.0, 0.0])), ref2)
    assert meas2[0] == pytest.approx(0.3) and meas2[1] == pytest.approx(math.radians(10.0))
    # across -180 deg: a path heading 170 deg and a vessel at -170 deg is psi_e = +20 deg
    ref3 = TrackingReference(0.0, 0.1, 0.0, math.radians(170.0), 0.0)
    meas3 = sf3.measurement(nav_of(np.array([0.0, 0.0, math.radians(-170.0), 0.1, 0.0, 0.0])), ref3)
    assert meas3[1] == pytest.approx(math.radians(20.0))


def test_rudder_estimate_is_the_first_order_actuator_on_the_own_commands():
    ctrl = make_controller(V32, ControlParams(law="sf-controller-5"))
    assert isinstance(ctrl, SfTracking)
    ref = TrackingReference(0.0, 0.1, 0.01, 0.0, 0.0)
    nav = nav_of(np.array([0.0, 0.01, 0.0, 0.1, 0.0, 0.0]))
    _, tau_r, d = ctrl.step(0.02, nav, ref)
    u_c = d["sf_u_c_rad"]
    assert tau_r == pytest.approx(0.44887 * u_c)  # tau_r = moment_per_unit u_c
    assert d["sf_rudder_est_rad"] == 0.0  # the first step sees the rudder at rest
    # (42) with a = b = 1/s over 20 ms: theta = u_c (1 - exp(-0.02)) while |u_c| < 20 deg/s / b
    assert abs(u_c) < math.radians(20.0)
    assert ctrl.measurement(nav, ref)[4] == pytest.approx(u_c * (1.0 - math.exp(-0.02)), rel=1e-12)
    # a large error: the unconstrained law asks far beyond the rate, the estimate ramps at 20 deg/s
    ctrl.reset()
    big = TrackingReference(0.0, 0.1, 3.0, 0.0, 0.0)
    _, _, d = ctrl.step(0.02, nav, big)
    assert abs(d["sf_u_c_rad"]) > math.radians(20.0)
    assert abs(ctrl.measurement(nav, big)[4]) == pytest.approx(math.radians(20.0) * 0.02, rel=1e-12)


def test_pipeline_controller_commands_what_the_scenario_runner_controller_commands(sf3):
    """Closed loop on the plant of sf_scenario.py: the runner's controller flies, the pipeline's listens.

    Both get the same state each step, the runner's as [east - 2, psi, r, v, theta] with
    theta the plant's rudder, the pipeline's through the guidance and its rudder estimate.
    """
    sf3.reset()
    runner = make_sf_controller("controller-3", sf3.design)
    m = load_mission(SCENARIO1)
    follower = PathFollower(m.guidance)
    follower.reset(m.route(), np.array([1.6, 1.0]))
    usv = UsvModel(V32)
    act = Actuator(V32.steering.actuator, name="rudder")
    state = np.array([1.6, 1.0, math.pi / 2, 0.1, 0.0, 0.0])
    dt, a_sway = 0.02, -0.4 * linear_range_scale(V32)
    worst = 0.0
    signs = set()
    for i in range(1500):  # 30 s, the disturbance from 10 s
        t = i * dt
        nav = nav_of(state, t)
        theta = act.output
        u_runner = runner.step(dt, [state[1] - 2.0, (state[2] + math.pi) % (2 * math.pi) - math.pi, state[5],
                                    state[4], theta])
        g = follower.step(t, dt, np.array([nav.north_m, nav.east_m]), np.array([nav.vn_mps, nav.ve_mps]),
                          nav.yaw_rad)
        _, tau_r, d = sf3.step(dt, nav, TrackingReference(g.heading_cmd_rad, 0.1, g.xtrack_m,
                                                          g.path_angle_rad, 0.0))
        worst = max(worst, abs(tau_r / V32.steering.moment_per_unit - u_runner))
        assert d["sf_rudder_est_rad"] == pytest.approx(theta, abs=1e-12)
        signs.add(np.sign(u_runner))
        rudder = act.step(u_runner, t, dt)
        tau = [V32.d11 * 0.1 + V32.m11 * 2.0 * (0.1 - state[3]) - V32.m22 * state[4] * state[5],
               V32.m22 * (a_sway if t >= 10.0 else 0.0), V32.steering.moment_per_unit * rudder]
        state = usv.step(state, tau, None, dt)
    assert worst < 1e-9
    assert signs == {-1.0, 1.0}  # the comparison saw both rudder directions


def test_second_construction_reads_the_design_from_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    first = make_controller(V32, ControlParams(law="sf-controller-1"))
    assert isinstance(first, SfTracking)
    assert (first.cache.solves, first.cache.hits) == (1, 0)
    assert first.cache.directory == tmp_path / "uvpilot" / "synthesis"
    assert len(list(first.cache.directory.glob("*.npz"))) == 1
    second = make_controller(V32, ControlParams(law="sf-controller-2"))
    assert isinstance(second, SfTracking)
    assert (second.cache.solves, second.cache.hits) == (0, 1)
    np.testing.assert_array_equal(first.design.K_constrained, second.design.K_constrained)


def test_design_speed_comes_from_the_control_params():
    a = make_controller(V32, ControlParams(law="sf-controller-5", sf=SfControlParams(design_speed_mps=0.2)))
    assert isinstance(a, SfTracking)
    A = a.design.model.A  # state order [int e, e, psi_e, r, v, theta]
    # (40) linearised at u = 0.2: e' = u psi_e + v, and the Munk term (m11 - m22) u / m33 in r'
    assert A[1, 2] == pytest.approx(0.2)
    assert A[3, 4] == pytest.approx((25.8 - 33.8) * 0.2 / 2.76)  # -0.57971


def test_a_vessel_without_a_rudder_is_refused():
    v31 = load_vessel("thesis-3.1")  # differential thrust
    with pytest.raises(ValueError, match="steers with a rudder.*differential_thrust"):
        make_controller(v31, ControlParams(law="sf-controller-3"))


MISSION = """\
vehicle: usv
vessel: {vessel}
speed_mps: 0.1
control:
  law: sf-controller-2
  sf: {sf}
waypoints:
  - [20, 2]
"""


def test_mission_control_sf_section():
    m = parse_mission(MISSION.format(vessel="thesis-3.2", sf="{design_speed_mps: 0.25}"), "s.yaml")
    assert m.control.law == "sf-controller-2" and m.control.sf.design_speed_mps == 0.25
    m0 = parse_mission(MISSION.format(vessel="thesis-3.2", sf="null"), "s.yaml")
    assert m0.control.sf == SfControlParams()


@pytest.mark.parametrize("vessel, sf, line, field, text", [
    ("thesis-3.2", "{design_speed_mps: 0}", 6, "control.sf.design_speed_mps", "> 0"),
    ("thesis-3.2", "{design_speed_mps: .nan}", 6, "control.sf.design_speed_mps", "finite"),
    ("thesis-3.2", "{speed: 1}", 6, "control.sf.speed", "design_speed_mps"),
    ("thesis-3.1", "null", 5, "control.law", "differential_thrust"),
])
def test_mission_sf_errors_name_file_line_and_field(vessel, sf, line, field, text):
    with pytest.raises(MissionError) as ei:
        parse_mission(MISSION.format(vessel=vessel, sf=sf), "s.yaml")
    e = ei.value
    assert (e.file, e.line, e.field) == ("s.yaml", line, field)
    assert text in e.message


# ---------------------------------------------------------------- whole missions


@pytest.fixture(scope="module")
def scaled_runs():
    """Scenario 1 scaled into the linear range, flown by the pipeline with controllers 1 and 3."""
    m = load_mission(SCENARIO1)
    assert m.sim is not None
    f = linear_range_scale(V32)
    dist = tuple(dataclasses.replace(d, amplitude=d.amplitude * f) for d in m.sim.disturbances)
    assert dist[0].amplitude == pytest.approx(-0.4 * 0.026953, rel=1e-4)
    runs = {}
    for law in ("sf-controller-1", "sf-controller-3"):
        mm = dataclasses.replace(m, sim=dataclasses.replace(m.sim, disturbances=dist),
                                 control=dataclasses.replace(m.control, law=law))
        runs[law] = run_mission(mm)
    return runs


def _max_xtrack_in_window(run, start_s=60.0, end_s=140.0) -> float:
    t = run.trace.column("t_s")
    x = run.trace.column("xtrack_m")
    w = (t >= start_s) & (t < end_s)
    return float(np.max(np.abs(x[w])))


@pytest.mark.slow
def test_controller_3_holds_the_path_better_than_controller_1_in_the_pipeline(scaled_runs):
    e1 = _max_xtrack_in_window(scaled_runs["sf-controller-1"])
    e3 = _max_xtrack_in_window(scaled_runs["sf-controller-3"])
    # the scenario runner gives 0.1226 m and 0.0901 m on the same scaled scenario
    assert e3 < e1
    # both reach the end of the line: the disturbance is inside the linear range
    assert all(r.summary.completed for r in scaled_runs.values())


@pytest.mark.slow
def test_steering_stays_in_range_and_controller_3_within_its_rudder_limit(scaled_runs):
    for run in scaled_runs.values():
        s = run.trace.column("steering_cmd")
        assert np.all(np.abs(s) <= 1.0)
    # the constrained law's own command (tau_r / moment_per_unit) never asks beyond 35 deg
    u_c = scaled_runs["sf-controller-3"].trace.column("tau_r_nm") / V32.steering.moment_per_unit
    assert np.max(np.abs(u_c)) <= math.radians(35.0) + 1e-12
    assert np.max(np.abs(u_c)) > math.radians(5.0)  # and steers: the start is 90 deg off the path
