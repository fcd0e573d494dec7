"""Thesis 5.3.1 flown: three fixed-wing UAVs in formation (missions/thesis/formation-*.yaml), the leader on
5.3.1's v_L* and omega_L*, the moving obstacle (274), the stuck ailerons, and the sensor noise.

The fleets scale the thesis's lengths and speeds by 13.9 (its 10 m/s on a model trimmed at 139 m/s) and
keep its times and angles; the numbers below are checked against that geometry computed by hand.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from uvpilot.experiments.formation_scenario import FormationCase, fly_formation_case, ideal_closest_approach, with_law
from uvpilot.loading.catalogue import load_fixedwing_airframe
from uvpilot.loading.fleet import Fleet, load_fleet
from uvpilot.shipped import mission_file
from uvpilot.sitl.world import run_fleet
from uvpilot.vehicles.fixedwing.plant import SimulatedFixedWing
from uvpilot.vehicles.fixedwing.schema import FixedWingNoise, FixedWingSimSpec, FixedWingSimStart

SCALE = 13.9


def _fleet(name: str, duration_s: float) -> Fleet:
    """A shipped formation fleet flown for ``duration_s`` instead of its 250 s (the test's time)."""
    fleet = load_fleet(mission_file(f"thesis/{name}"))
    members = tuple(replace(m, mission=replace(m.mission, sim=replace(m.mission.sim, duration_s=duration_s)))
                    for m in fleet.members)
    return replace(fleet, members=members)


def test_the_thesis_geometry_meets_the_obstacle_at_70_6_s_not_100_s() -> None:
    # by hand, in the thesis's own units: the leader on x' = 10 cos(w t), y' = 10 sin(w t), w = 0.5 deg/s
    # from (0, 0), F1 100 m behind and 100 m to the left of it, (274) from (2070, 368) at (-20, -5) m/s
    w, r = math.radians(0.5), 10.0 / math.radians(0.5)
    t = np.arange(0.0, 200.0, 0.01)
    xl, yl = r * np.sin(w * t), r * (1 - np.cos(w * t))
    x = xl - 100 * np.cos(w * t) + 100 * np.sin(w * t)
    y = yl - 100 * np.sin(w * t) - 100 * np.cos(w * t)
    d = np.hypot(x - (2070 - 20 * t), y - (368 - 5 * t))
    k = int(np.argmin(d))
    t_ideal, d_ideal = ideal_closest_approach(load_fleet(mission_file("thesis/formation-s1")), "f1")
    assert t_ideal == pytest.approx(t[k], abs=0.02) and t_ideal == pytest.approx(70.6, abs=0.1)
    assert d_ideal / SCALE == pytest.approx(d[k], rel=1e-3) and d[k] == pytest.approx(59.6, abs=0.1)


@pytest.fixture(scope="module")
def scenario1() -> tuple:
    fleet = _fleet("formation-s1", 110.0)   # the encounter is at about 71 s
    return fleet, run_fleet(fleet), run_fleet(replace(fleet, obstacles=()))


def test_scenario1_the_formation_flies_the_leader_s_turn_at_its_altitude(scenario1) -> None:
    fleet, run, _ = scenario1
    assert run.completed and not run.failures
    lead = run.runs["leader"].trace
    chi = np.unwrap(lead.column("course_rad"))
    t = lead.column("t_s")
    late = t > 20.0
    rate = np.polyfit(t[late], chi[late], 1)[0]
    assert math.degrees(rate) == pytest.approx(0.5, rel=0.01)            # omega_L* of 5.3.1
    for name, r in run.runs.items():
        assert r.summary.altitude_error_max_m < 1.0, name                # the altitude loop holds 1000 m
        u = np.column_stack([r.trace.column(f"{s}_rad") for s in ("elevator", "aileron", "rudder")])
        assert np.max(np.abs(u)) <= math.radians(25.0) + 1e-12           # (238)
    # the outside follower (f1, left of a right turn) needs sqrt((v + w d)^2 + (w d)^2) = 1.09 v: in 110 s it
    # is within 1 % of it; the inside one needs 0.917 v, 2.5 m/s above the 125 m/s floor of the band
    f1 = run.runs["f1"].trace.column("airspeed_mps")
    v, wd = 139.0, math.radians(0.5) * 1390.0
    assert f1[-1] == pytest.approx(math.hypot(v + wd, wd), rel=0.01)


def test_scenario1_the_obstacle_pushes_f1_aside_and_passes_clear(scenario1) -> None:
    fleet, run, alone = scenario1
    o = fleet.obstacles[0]
    assert run.obstacle is not None and run.obstacle.between == ("f1", "intruder")
    t_ca = run.obstacle.t_s
    assert abs(t_ca - 70.6) < 2.0          # the geometry's encounter (f1 lags its place by ~200 m then)
    assert run.obstacle.distance_m > fleet.collision_distance_m

    def lateral(r) -> np.ndarray:
        rec = r.formation["f1"]
        return np.array(rec.t_s), np.array(rec.errors_m["e_l_m"])

    (t, e_with), (_, e_without) = lateral(run), lateral(alone)
    window = np.abs(t - t_ca) <= 30.0
    # (242)-(245): inside d_max = 1390 m the repulsion turns f1 away: its lateral error grows by more
    # than the formation's own transient gives in the same window
    assert np.max(np.abs(e_with[window])) > 2.0 * np.max(np.abs(e_without[window]))
    before = t < t_ca - 20.0   # (the obstacle is still beyond d_max: both runs are the same flight)
    assert np.allclose(e_with[before], e_without[before], atol=1e-9)
    assert o.radius_m == 10.0


@pytest.mark.parametrize("name, faulty, law", [
    ("formation-s2", "f2", "fw-mrac"), ("formation-s3", "f1", "fw-mrac"), ("formation-s3", "f1", "fw-lqr")])
def test_scenarios_2_and_3_the_stuck_aileron_departs_its_uav_and_the_others_fly_on(name: str, faulty: str,
                                                                                   law: str) -> None:
    # the roll power of 5.3's model: 328.653 /s^2 per rad of aileron, so +20 (-10) deg stuck gives
    # 115 (57) rad/s^2 of roll acceleration; the rudder (120 deg/s) cannot take the bank back before it
    # passes 90 deg, with any law (docs/thesis-deviations.md): not the thesis's result, and reported so
    run = run_fleet(with_law(_fleet(name, 75.0), law))
    s = run.runs[faulty].summary
    assert s.crashed and s.failure.startswith("departed: bank beyond 90 deg")
    assert 60.0 < float(s.failure.rsplit("t = ", 1)[1].removesuffix(" s")) < 60.5   # within half a second
    others = [n for n in run.runs if n != faulty]
    assert all(not run.runs[n].summary.crashed for n in others)
    assert run.vehicles is not None and run.vehicles.distance_m > 1500.0   # nobody came near anybody


def test_scenario3_the_noise_has_the_stated_deviations() -> None:
    # 5.3.1: variance 1e-4 sampled at 0.01 s, amplitudes 5 m/s and 5 deg: standard deviations 0.05 m/s (x13.9
    # for our speeds: 0.695) and 0.05 deg, redrawn every 0.01 s (every step at 0.01 s)
    fleet = load_fleet(mission_file("thesis/formation-s3"))
    noise = fleet.members[0].mission.sim.noise
    assert noise == FixedWingNoise(0.695, math.radians(0.05), 0.01, None)
    sim = FixedWingSimSpec(FixedWingSimStart(), duration_s=100.0, altitude_m=1000.0, dt_s=0.01, noise=noise, seed=7)
    plant = SimulatedFixedWing(load_fixedwing_airframe("thesis-5.3"), sim)
    dv, dphi = [], []
    for _ in range(4000):    # surfaces at trim: the truth stays at 139 m/s, wings level
        n = plant.nav()
        dv.append(math.sqrt(n.vn_mps ** 2 + n.ve_mps ** 2 + n.vd_mps ** 2) - plant.model.airspeed_mps)
        dphi.append(n.roll_rad - plant.model.x[7])
        plant.step(None)
    # 4000 draws: the sample deviation is within 3 % of the true one with probability > 0.99 (chi-square)
    assert np.std(dv) == pytest.approx(0.695, rel=0.03)
    assert np.degrees(np.std(dphi)) == pytest.approx(0.05, rel=0.03)
    assert abs(np.corrcoef(dv[:-1], dv[1:])[0, 1]) < 0.1   # a new draw at every 0.01 s step


def test_the_report_reduces_a_run_to_the_thesis_s_figures() -> None:
    r = fly_formation_case(mission_file("thesis/formation-s2"), "fw-lqr",
                           FormationCase(scale=SCALE, focus="f2", window_s=30.0, event_s=60.0))
    assert not r.controlled and r.failure.startswith("f2: departed")
    assert math.isnan(r.final_error_m) and math.isnan(r.closest_approach_s)
    assert r.peak_surface_deg == pytest.approx(20.0, abs=1e-6)   # the stuck aileron's
