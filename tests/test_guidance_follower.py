"""PathFollower: path + LOS law + lookahead + switching, flown by a kinematic unicycle.

The unicycle follows the heading command exactly and moves at a constant speed
through the water, plus an optional constant current; with the heading held over
a step its position advances exactly: p += dt (U (cos psi, sin psi) + v_c).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from uvpilot.guidance.follower import GuidanceOutput, PathFollower
from uvpilot.guidance.los import Alos
from uvpilot.guidance.params import GuidanceParams, LookaheadParams, SwitchingParams
from uvpilot.guidance.path import HermitePath, StraightPath
from uvpilot.guidance.route import Route

# thesis 3.1.4: WP1..WP4, start at (0, 0), 1.5 m/s, current 0.3 m/s towards 30 deg
THESIS_WP = np.array([(40.0, 24.0), (30.0, 90.0), (80.0, 100.0), (80.0, 170.0)])
U_MPS = 1.5
CURRENT_MPS, CURRENT_DIR_DEG = 0.3, 30.0


def fly(params: GuidanceParams, dt_s: float, current_mps: float = 0.0, t_max_s: float = 400.0):
    follower = PathFollower(params)
    follower.reset(Route.simple(THESIS_WP, U_MPS), np.zeros(2))
    d = math.radians(CURRENT_DIR_DEG)
    v_c = current_mps * np.array([math.cos(d), math.sin(d)])
    pos, psi = np.zeros(2), 0.0
    vel = U_MPS * np.array([math.cos(psi), math.sin(psi)]) + v_c
    outputs: list[GuidanceOutput] = []
    t = 0.0
    while t < t_max_s:
        out = follower.step(t, dt_s, pos, vel, psi)
        outputs.append(out)
        if out.finished:
            break
        psi = out.heading_cmd_rad
        vel = U_MPS * np.array([math.cos(psi), math.sin(psi)]) + v_c
        pos = pos + dt_s * vel
        t += dt_s
    return follower, outputs


@pytest.mark.parametrize("law", ["los", "ilos", "alos"])
@pytest.mark.parametrize("path", ["straight", "hermite"])
def test_the_thesis_route_is_flown_in_order(path: str, law: str) -> None:
    params = GuidanceParams(law=law, path=path)
    follower, outs = fly(params, dt_s=0.05, current_mps=CURRENT_MPS)
    reached = [i for o in outs for i in o.reached]
    assert reached == [0, 1, 2, 3]
    assert outs[-1].finished
    # ~234 m of path at 1.5 m/s through the water (+/- the 0.3 m/s current): 120 s .. 200 s
    assert 120.0 < 0.05 * len(outs) < 200.0
    targets = [o.target_index for o in outs]
    assert targets == sorted(targets)
    for before, now in zip(outs, outs[1:]):
        if now.reached and not now.finished:
            # a switch happens on the first step (37) holds, not later
            assert before.along_track_remaining_m > params.switching.switch_distance_m
            assert now.target_index == before.target_index + 1
    # 1.5 m/s with a 0.3 m/s current never leaves the path by more than a few lookaheads
    assert max(abs(o.xtrack_m) for o in outs) < 10.0


def final_leg_xtrack(law: str) -> tuple[np.ndarray, np.ndarray]:
    params = GuidanceParams(law=law, path="straight", lookahead=LookaheadParams(delta_m=4.0))
    _, outs = fly(params, dt_s=0.02, current_mps=CURRENT_MPS)
    last_leg = [o for o in outs if o.target_index == 3 and not o.finished]
    tail = last_leg[-500:]  # the last 10 s before the switch at WP4
    return np.array([o.xtrack_m for o in tail]), np.array([o.sideslip_est_rad for o in tail])


def test_alos_removes_the_steady_offset_that_los_keeps_under_a_current() -> None:
    # Final leg (80, 100) -> (80, 170): gamma = 90 deg, right normal (-sin, cos)(gamma) = (-1, 0).
    # The current's component along it: c_n = 0.3 sin(30 - 90 deg) = -0.259808 m/s (to port).
    # Los at rest: U sin(atan(-eps / Delta)) + c_n = 0, i.e. eps / sqrt(Delta^2 + eps^2) = c_n / U
    # = -0.173205, eps_ss = Delta s / sqrt(1 - s^2) = 4 (-0.173205) / 0.984886 = -0.703452 m.
    # The discrete loop has the same fixed point (the step's rate is zero there); its
    # transient decays at ~U / Delta = 0.37 1/s, and the leg lasts ~40 s: 1e-4 m is ample.
    s = CURRENT_MPS * math.sin(math.radians(CURRENT_DIR_DEG - 90.0)) / U_MPS
    eps_ss = 4.0 * s / math.sqrt(1.0 - s * s)
    assert eps_ss == pytest.approx(-0.703452, abs=1e-6)
    eps_los, _ = final_leg_xtrack("los")
    assert np.max(np.abs(eps_los - eps_ss)) < 1e-4
    # Alos: beta_hat -> tan(asin(s)) = -0.175863 (then (34) cancels the crab angle) with a
    # slow mode kappa U^2 / (K_o + U / Delta) = 0.047 1/s (21 s); entering the leg from the
    # previous one's beta ~ +0.06 rad the error after ~30 s is a quarter of its start at most
    eps_alos, beta_alos = final_leg_xtrack("alos")
    assert np.max(np.abs(eps_alos)) < 0.25 * abs(eps_ss)
    # at rest psi - gamma = asin(-s) = atan(-beta_hat): beta_hat = tan(asin(s))
    beta_star = math.tan(math.asin(s))
    assert beta_star == pytest.approx(-0.175863, abs=1e-6)
    assert np.all(np.abs(beta_alos - beta_star) < 0.05)


def test_first_step_by_hand() -> None:
    # start (0, 0); 3 m east of it, moving (1.0, 0.5) m/s. First leg (0, 0) -> (40, 24):
    # |R_B| = sqrt(2176) = 46.647615, gamma = atan2(24, 40) = 30.963757 deg,
    # eps (15) = 3 cos(gamma) = 3 * 40 / 46.647615 = 2.572479 m,
    # eps_dot (19) = -1.0 sin(gamma) + 0.5 cos(gamma) = (-24 + 20) / 46.647615 = -0.085749 m/s,
    # R_k = (0, 3) . (40, 24) / 46.647615 = 1.543487, remaining = 45.104128 m
    route = Route(THESIS_WP, (1.1, 1.2, 1.3, 1.4), (None,) * 4, (0, 1, 2, 3))
    follower = PathFollower(GuidanceParams(law="los", path="straight"))
    follower.reset(route, np.zeros(2))
    out = follower.step(0.0, 0.02, np.array([0.0, 3.0]), np.array([1.0, 0.5]), 0.2)
    l1 = math.sqrt(2176.0)
    gamma = math.atan2(24.0, 40.0)
    eps = 3.0 * 40.0 / l1
    assert out.path_angle_rad == pytest.approx(gamma, abs=1e-14)
    assert out.xtrack_m == pytest.approx(eps, abs=1e-12)
    assert out.heading_cmd_rad == pytest.approx(gamma + math.atan(-eps / 4.0), abs=1e-12)
    assert out.lookahead_m == 4.0
    assert out.diag["eps_dot_mps"] == pytest.approx(-4.0 / l1, abs=1e-14)
    assert out.diag["speed_used_mps"] == pytest.approx(math.hypot(1.0, 0.5), abs=1e-15)
    assert out.diag["heading_error_rad"] == pytest.approx(out.heading_cmd_rad - 0.2, abs=1e-14)
    assert out.along_track_remaining_m == pytest.approx(l1 - 72.0 / l1, abs=1e-12)
    assert out.wp_dist_m == pytest.approx(math.hypot(40.0, 21.0), abs=1e-12)
    assert (out.target_index, out.reached, out.finished) == (0, (), False)
    assert out.speed_cmd_mps == 1.1
    assert out.curvature_per_m == 0.0 and out.sideslip_est_rad == 0.0


def test_time_varying_lookahead_is_fed_eps_and_its_rate() -> None:
    params = GuidanceParams(law="los", path="straight", lookahead=LookaheadParams(time_varying=True))
    follower = PathFollower(params)
    follower.reset(Route.simple(THESIS_WP, U_MPS), np.zeros(2))
    out = follower.step(0.0, 0.02, np.array([0.0, 0.3]), np.array([1.0, 0.5]), 0.0)
    eps, eps_dot = out.xtrack_m, out.diag["eps_dot_mps"]
    expected = 4.0 * math.exp(-(4.0 * eps**2 + 1.0 * eps_dot**2)) + 2.0  # (35), defaults
    assert out.lookahead_m == pytest.approx(expected, abs=1e-14)
    assert 2.0 < out.lookahead_m < 6.0


def test_speed_is_floored_at_min_speed() -> None:
    params = GuidanceParams(law="alos", path="straight", min_speed_mps=0.2)
    follower = PathFollower(params)
    follower.reset(Route.simple(THESIS_WP, U_MPS), np.zeros(2))
    out = follower.step(0.0, 0.02, np.zeros(2), np.zeros(2), 0.0)
    assert out.diag["speed_used_mps"] == 0.2


def test_start_on_the_first_waypoint_is_not_duplicated() -> None:
    follower = PathFollower(GuidanceParams(law="los", path="hermite"))
    follower.reset(Route.simple(THESIS_WP, U_MPS), THESIS_WP[0] + 1e-7)
    assert follower.path is not None and follower.path.points_ne.shape == (4, 2)
    np.testing.assert_array_equal(follower.path.points_ne, THESIS_WP)  # the route's point is kept
    out = follower.step(0.0, 0.02, THESIS_WP[0], np.array([1.0, 0.0]), 0.0)
    assert out.reached == (0,)
    assert out.target_index == 1
    # on WP1 the Hermite tangent is one-sided: (30, 90) - (40, 24) = (-10, 66)
    assert out.path_angle_rad == pytest.approx(math.atan2(66.0, -10.0), abs=1e-12)
    assert follower.step(0.02, 0.02, THESIS_WP[0], np.array([1.0, 0.0]), 0.0).reached == ()


def test_start_elsewhere_adds_a_first_leg() -> None:
    follower = PathFollower(GuidanceParams(path="straight"))
    follower.reset(Route.simple(THESIS_WP, U_MPS), np.array([-5.0, 2.0]))
    assert isinstance(follower.path, StraightPath)
    np.testing.assert_array_equal(follower.path.points_ne[0], [-5.0, 2.0])
    np.testing.assert_array_equal(follower.path.points_ne[1:], THESIS_WP)


def test_several_switches_in_one_step() -> None:
    # legs (0,0)->(10,0), ->(10.5,0), ->(11,0), ->(30,0); R_s = 2. At (9, 0):
    # leg 0: 10 - 9 = 1 <= 2; leg 1: 0.5 - (-1) = 1.5 <= 2; leg 2: 0.5 - (-1.5) = 2 <= 2;
    # leg 3: 19 - (-2) = 21 > 2. So waypoints 0, 1, 2 are reached together and 3 is the target.
    wps = np.array([(10.0, 0.0), (10.5, 0.0), (11.0, 0.0), (30.0, 0.0)])
    follower = PathFollower(GuidanceParams(law="los", path="straight"))
    follower.reset(Route.simple(wps, 1.0), np.zeros(2))
    assert follower.step(0.0, 0.1, np.array([7.9, 0.0]), np.array([1.0, 0.0]), 0.0).reached == ()
    out = follower.step(0.1, 0.1, np.array([9.0, 0.0]), np.array([1.0, 0.0]), 0.0)
    assert out.reached == (0, 1, 2)
    assert out.target_index == 3
    assert out.along_track_remaining_m == pytest.approx(21.0, abs=1e-12)
    assert out.wp_dist_m == pytest.approx(21.0, abs=1e-12)


def test_coincident_waypoints_are_reached_together() -> None:
    wps = np.array([(10.0, 0.0), (10.0, 0.0), (20.0, 0.0)])
    follower = PathFollower(GuidanceParams(law="los", path="hermite"))
    follower.reset(Route.simple(wps, 1.0), np.zeros(2))
    assert follower.path is not None and follower.path.points_ne.shape == (3, 2)
    out = follower.step(0.0, 0.1, np.array([8.5, 0.0]), np.array([1.0, 0.0]), 0.0)
    assert out.reached == (0, 1)
    assert out.target_index == 2


def test_finishing_holds_the_last_path_angle() -> None:
    follower, outs = fly(GuidanceParams(law="alos", path="hermite"), dt_s=0.05)
    last = outs[-1]
    assert last.finished and last.reached == (3,)
    # Hermite end tangent is one-sided: (80, 170) - (80, 100) = (0, 70): 90 deg
    assert last.heading_cmd_rad == pytest.approx(math.pi / 2, abs=1e-12)
    assert last.target_index == 3
    later = follower.step(500.0, 0.05, np.array([85.0, 180.0]), np.array([0.0, 1.5]), 1.0)
    assert later.finished and later.reached == ()
    assert later.heading_cmd_rad == pytest.approx(math.pi / 2, abs=1e-12)
    assert later.path_angle_rad == pytest.approx(math.pi / 2, abs=1e-12)
    # past WP4: R_B - R_k = 70 - 80 = -10; beside it by -(85 - 80) = -5 m (port)
    assert later.along_track_remaining_m == pytest.approx(-10.0, abs=1e-9)
    assert later.xtrack_m == pytest.approx(-5.0, abs=1e-9)


def test_waypoint_acceptance_radius_overrides_the_default() -> None:
    route = Route(np.array([(20.0, 0.0), (40.0, 0.0)]), (1.0, 1.0), (6.0, None), (0, 1))
    params = GuidanceParams(law="los", path="straight", switching=SwitchingParams(kind="circle"))
    follower = PathFollower(params)
    follower.reset(route, np.zeros(2))
    assert follower.step(0.0, 0.1, np.array([13.9, 0.0]), np.array([1.0, 0.0]), 0.0).reached == ()
    assert follower.step(0.1, 0.1, np.array([14.1, 0.0]), np.array([1.0, 0.0]), 0.0).reached == (0,)
    # WP1 has no override: the default 3 m circle
    assert follower.step(0.2, 0.1, np.array([36.9, 0.0]), np.array([1.0, 0.0]), 0.0).reached == ()
    assert follower.step(0.3, 0.1, np.array([37.1, 0.0]), np.array([1.0, 0.0]), 0.0).reached == (1,)


def test_hermite_switch_restarts_the_projection_at_the_next_piece() -> None:
    follower = PathFollower(GuidanceParams(law="los", path="hermite"))
    follower.reset(Route.simple(THESIS_WP, U_MPS), np.zeros(2))
    path = follower.path
    assert isinstance(path, HermitePath)
    follower.step(0.0, 0.1, np.array([30.0, 18.0]), np.array([1.0, 0.5]), 0.5)
    pos = np.array([39.0, 25.5])  # within R_s = 2 m along-track of WP1
    out = follower.step(0.1, 0.1, pos, np.array([1.0, 0.5]), 0.5)
    assert out.reached == (0,) and out.diag["piece"] == 1.0
    assert out.diag["rho"] == pytest.approx(path.project(1, pos, 0.0), abs=1e-15)
    assert out.xtrack_m == pytest.approx(path.cross_track(1, pos, out.diag["rho"]), abs=1e-15)


def test_alos_estimate_is_carried_across_a_switch() -> None:
    # a right-angle corner: 1 m left of leg 0 becomes ~1 m behind leg 1, eps jumps by ~1 m;
    # shifting eps_hat with it leaves the observer error unchanged by the switch
    wps = np.array([(20.0, 0.0), (20.0, 20.0)])
    follower = PathFollower(GuidanceParams(law="alos", path="straight"))
    follower.reset(Route.simple(wps, 1.0), np.zeros(2))
    vel = np.array([1.0, 0.0])
    for i in range(200):
        out = follower.step(0.02 * i, 0.02, np.array([14.0 + 0.02 * i, -1.0]), vel, 0.0)
    assert out.target_index == 0 and out.xtrack_m == pytest.approx(-1.0, abs=1e-12)
    tilde_before = out.diag["eps_tilde_m"]
    out = follower.step(4.0, 0.02, np.array([18.1, -1.0]), vel, 0.0)
    assert out.reached == (0,)
    # on leg (20, 0) -> (20, 20), gamma = 90 deg: eps = -(18.1 - 20) = 1.9 m, a jump of 2.9 m
    assert out.xtrack_m == pytest.approx(1.9, abs=1e-12)
    assert abs(out.diag["eps_tilde_m"] - tilde_before) < 0.05
    assert isinstance(follower.law, Alos)
    assert out.sideslip_est_rad == out.diag["beta_hat_rad"]


def test_a_route_on_the_start_is_done_at_once() -> None:
    follower = PathFollower(GuidanceParams())
    follower.reset(Route.simple(np.array([(5.0, 5.0)]), 1.0), np.array([5.0, 5.0]))
    assert follower.path is None
    out = follower.step(0.0, 0.02, np.array([5.0, 5.0]), np.zeros(2), 0.7)
    assert out.finished and out.reached == (0,)
    assert out.heading_cmd_rad == pytest.approx(0.7, abs=1e-15)


def test_misuse_is_refused() -> None:
    follower = PathFollower(GuidanceParams())
    with pytest.raises(RuntimeError, match="reset"):
        follower.step(0.0, 0.02, np.zeros(2), np.zeros(2), 0.0)
    bad = Route(THESIS_WP, (1.0,) * 4, (None, -1.0, None, None), (0, 1, 2, 3))
    with pytest.raises(ValueError, match="acceptance_radii_m"):
        follower.reset(bad, np.zeros(2))
    follower.reset(Route.simple(THESIS_WP, 1.0), np.zeros(2))
    with pytest.raises(ValueError, match="pos_ne"):
        follower.step(0.0, 0.02, np.array([np.nan, 0.0]), np.zeros(2), 0.0)
    with pytest.raises(ValueError, match="dt_s"):
        follower.step(0.0, -0.02, np.zeros(2), np.zeros(2), 0.0)


def test_output_is_frozen() -> None:
    follower = PathFollower(GuidanceParams())
    follower.reset(Route.simple(THESIS_WP, 1.0), np.zeros(2))
    out = follower.step(0.0, 0.02, np.zeros(2), np.array([1.0, 0.0]), 0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        out.heading_cmd_rad = 0.0  # type: ignore[misc]


# ----------------------------------------------------------------- loiter, hold at the end (RTL)
from uvpilot.guidance.follower import StationParams  # noqa: E402


def fly_station(route: Route, t_max_s: float, dt_s: float = 0.05, current_ne: tuple[float, float] = (0.0, 0.0)):
    """A unicycle at the commanded speed (0 with thrust off) plus a current; returns times, positions, outputs."""
    follower = PathFollower(GuidanceParams(path="straight"), StationParams())
    follower.reset(route, np.zeros(2))
    pos, psi, t = np.zeros(2), 0.0, 0.0
    v_c = np.array(current_ne)
    log = []
    while t < t_max_s:
        out = follower.step(t, dt_s, pos, np.zeros(2), psi)
        log.append((t, pos.copy(), out))
        speed = 0.0 if out.thrust_off else out.speed_cmd_mps
        psi = out.heading_cmd_rad
        pos = pos + dt_s * (speed * np.array([math.cos(psi), math.sin(psi)]) + v_c)
        t += dt_s
    return log


def test_loiter_then_leg_then_hold_at_the_end() -> None:
    route = Route(np.array([(30.0, 0.0), (30.0, 30.0)]), (1.5, 1.5), (3.0, None), (1, 2), (10.0, 0.0), True)
    log = fly_station(route, 80.0)
    reached = [(t, i) for t, _, o in log for i in o.reached]
    # reached inside R = 3 m: after 27 m at 1.5 m/s = 18 s (+ one 0.05 s step)
    assert [i for _, i in reached] == [0, 1]
    assert reached[0][0] == pytest.approx(18.0, abs=0.06)
    in_loiter = [(t, p) for t, p, o in log if o.keeping_station and o.target_index == 0]
    # 10 s of loiter, standing still where it arrived (the unicycle stops with the thrust)
    assert in_loiter[-1][0] - in_loiter[0][0] == pytest.approx(10.0, abs=0.06)
    assert all(np.allclose(p, in_loiter[0][1]) for _, p in in_loiter)
    # then the leg to (30, 30) from (27, 0), 3 m off its line, reached 3 m short (default radius):
    # at least the 27.2 m straight distance to that circle, at most 27 m + the 3 m offset, at 1.5 m/s
    assert 28.0 + 27.2 / 1.5 - 0.06 <= reached[1][0] <= 28.0 + 30.0 / 1.5
    tail = [o for t, _, o in log if t > reached[1][0] + 0.01]
    assert tail and all(o.finished and o.keeping_station and o.thrust_off for o in tail)


def test_station_keeping_against_a_current_is_a_hysteresis_cycle() -> None:
    # hold at the start point; a 0.2 m/s current pushes the vessel out. It coasts to R = 3 m
    # (first exit 3 / 0.2 = 15 s), then approaches at 0.5 m/s (net 0.3 m/s) to 0.5 R = 1.5 m (5 s),
    # then drifts 1.5 m again (7.5 s): approaches start at 15 + 12.5 k s, so 15 of them in 200 s.
    route = Route(np.array([(0.0, 0.0)]), (1.5,), (None,), (0,), (), True)
    log = fly_station(route, 200.0, current_ne=(0.0, 0.2))
    dist = np.array([math.hypot(*p) for _, p, _ in log])
    off = np.array([o.thrust_off for _, _, o in log])
    starts = np.flatnonzero(off[:-1] & ~off[1:]) + 1
    assert len(starts) == 15
    assert log[starts[0]][0] == pytest.approx(15.0, abs=0.06)
    assert dist.max() <= 3.0 + 0.2 * 0.05 + 1e-9  # one step of drift past R at most
    assert all(o.finished for _, _, o in log)  # the hold point is reached on the first step


def test_loiter_and_return_to_launch_in_the_simulator() -> None:
    from uvpilot.loading.missions import parse_mission
    from uvpilot.sitl.inprocess import run_mission
    text = """
vehicle: usv
vessel: thesis-3.1
speed_mps: 1.5
path: straight
return_to_launch: true
waypoints:
  - {north_m: 30, east_m: 0, loiter_s: 15, acceptance_radius_m: 3}
  - [30, 30]
sim: {duration_s: 200, start: {north_m: 0, east_m: 0}}
"""
    run = run_mission(parse_mission(text, "loiter.yaml"))
    tr = run.trace
    t, n, e = tr.column("t_s"), tr.column("north_m"), tr.column("east_m")
    dt = float(t[1] - t[0])
    inside = np.hypot(n - 30.0, e) <= 3.0
    # >= 15 s: the loiter clock runs from the first entry and the vessel coasts ~ u m11/d11 = 1.2 m
    # inside; < 15 + 10 s: leaving from rest needs a turn (<= ~3.5 s at 0.42 N m on 0.403 kg m^2)
    # and at most 2 R = 6 m at up to 1.5 m/s (4 s) plus the 0.8 s surge time constant.
    time_inside = float(np.count_nonzero(inside)) * dt
    assert 15.0 <= time_inside < 25.0
    assert [i for i, _ in run.reached_at_s] == [0, 1, 2]
    assert math.hypot(n[-1], e[-1]) <= 3.0  # ended within the default radius of the launch point
