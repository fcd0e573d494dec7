"""The GNC pipeline's contract: what it commands before, during and after a route, and on bad data."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from uvpilot.loading.catalogue import load_vessel
from uvpilot.vehicles.usv.pipeline import GncParams, GncPipeline
from uvpilot.guidance.params import GuidanceParams
from uvpilot.guidance.route import Route
from uvpilot.models.signals import ActuatorCommand, NavState


def nav(t: float = 0.0, n: float = 0.0, e: float = 0.0, yaw: float = 0.0, vn: float = 1.5, ve: float = 0.0) -> NavState:
    return NavState(t, n, e, 0.0, vn, ve, 0.0, 0.0, 0.0, yaw, 0.0, 0.0, 0.0)


@pytest.fixture
def gnc() -> GncPipeline:
    return GncPipeline(GncParams(vessel=load_vessel("thesis-3.1"), guidance=GuidanceParams(law="los", path="straight")))


def test_neutral_before_any_route(gnc):
    out = gnc.step(nav(), 0.02)
    assert out.command == ActuatorCommand.neutral() and out.guidance is None and out.nav_valid


def test_route_to_the_east_turns_to_starboard_with_forward_thrust(gnc):
    gnc.start(Route.simple(np.array([[0.0, 100.0]]), 1.5), nav())
    out = gnc.step(nav(), 0.02)
    # heading north, path east: LOS asks for 90 deg, a positive (starboard) yaw moment
    assert out.guidance is not None and out.guidance.heading_cmd_rad == pytest.approx(math.pi / 2)
    assert out.command.steering > 0 and out.tau_r_nm > 0
    # at 1.5 m/s surge the speed loop demands the damping feed-forward d11 U = 3.654 N of 8 N
    assert out.command.throttle == pytest.approx(2.436 * 1.5 / 8.0, rel=1e-6)
    # the demand leaves at float32 precision, like the MAVLink field that carries it
    assert out.command == out.command.wire_rounded()


def test_non_finite_navigation_holds_the_last_command_and_is_flagged(gnc):
    gnc.start(Route.simple(np.array([[0.0, 100.0]]), 1.5), nav())
    good = gnc.step(nav(), 0.02)
    bad = gnc.step(dataclasses.replace(nav(0.02), north_m=math.nan), 0.02)
    assert not bad.nav_valid and bad.diag["nav_valid"] == 0.0
    assert bad.command == good.command  # hold the last safe command, do not act on NaN
    again = gnc.step(nav(0.04), 0.02)
    assert again.nav_valid


def test_finishing_the_route_stops_the_actuators(gnc):
    gnc.start(Route.simple(np.array([[10.0, 0.0]]), 1.5), nav())
    out = gnc.step(nav(n=9.5), 0.02)  # within the 2 m along-track switching distance of the only waypoint
    assert out.guidance is not None and out.guidance.finished and out.guidance.reached == (0,)
    assert out.command == ActuatorCommand.neutral()
    assert not gnc.active
    assert gnc.step(nav(n=9.6), 0.02).command == ActuatorCommand.neutral()


def test_stop_abandons_the_route(gnc):
    gnc.start(Route.simple(np.array([[0.0, 100.0]]), 1.5), nav())
    gnc.step(nav(), 0.02)
    gnc.stop()
    assert gnc.route is None and gnc.step(nav(), 0.02).command == ActuatorCommand.neutral()


@pytest.fixture
def fresh_cwd_and_cache(tmp_path, monkeypatch) -> tuple[Path, Path]:
    """An empty working directory and an empty user cache ($XDG_CACHE_HOME) of this test's own."""
    cwd, xdg = tmp_path / "cwd", tmp_path / "xdg"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    monkeypatch.setenv("XDG_CACHE_HOME", str(xdg))
    return cwd, xdg / "uvpilot" / "synthesis"


@pytest.mark.slow
def test_adaptive_ftc_is_selectable_by_name_flies_the_thesis_mission_and_caches_its_gains(fresh_cwd_and_cache):
    from uvpilot.control.synthesis_cache import SynthesisCache
    from uvpilot.loading.missions import load_mission
    from uvpilot.sitl.inprocess import run_mission

    cwd, cache_dir = fresh_cwd_and_cache
    m = load_mission(Path(__file__).resolve().parents[1] / "missions/thesis/alos-scenario1.yaml")
    m = dataclasses.replace(m, control=dataclasses.replace(m.control, law="adaptive-ftc"))
    run = run_mission(m)
    assert run.summary.completed and run.summary.waypoints_reached == 4
    steer = run.trace.column("steering_cmd")
    assert np.nanmax(np.abs(steer)) <= 1.0  # never commands beyond the steering limit
    cache = SynthesisCache()
    assert cache.directory == cache_dir  # the gain cache is the user's, in $XDG_CACHE_HOME
    entries = list(cache.directory.glob("*.json"))
    assert len(entries) == 2  # K (Theorem 5) and F, P ((165)), solved once at configuration time
    GncPipeline(GncParams(vessel=load_vessel("thesis-3.1"), control=m.control))
    assert sorted(cache.directory.glob("*.json")) == sorted(entries)  # the second start solved nothing new
    assert list(cwd.iterdir()) == []


def test_a_cached_design_writes_nothing_into_a_fresh_working_directory(fresh_cwd_and_cache, tmp_path, monkeypatch):
    from uvpilot.control.params import ControlParams

    cwd, cache_dir = fresh_cwd_and_cache
    params = GncParams(vessel=load_vessel("thesis-3.1"), control=ControlParams(law="adaptive-ftc"),
                       guidance=GuidanceParams(law="los", path="straight"))
    GncPipeline(params)  # cold: solves into the user's cache
    entries = sorted(cache_dir.iterdir())
    assert len(entries) == 4  # two designs, an .npz and a .json each
    again = tmp_path / "again"  # a second start from another fresh directory: loads, solves nothing
    again.mkdir()
    monkeypatch.chdir(again)
    gnc = GncPipeline(params)
    gnc.start(Route.simple(np.array([[0.0, 100.0]]), 1.5), nav())
    for k in range(50):
        out = gnc.step(nav(0.02 * k), 0.02)
    assert out.command.steering > 0  # it flies (starboard, towards the path in the east)
    assert sorted(cache_dir.iterdir()) == entries
    assert list(cwd.iterdir()) == [] and list(again.iterdir()) == []


def test_unknown_control_law_is_refused_with_the_known_names():
    from uvpilot.control.params import ControlParams

    with pytest.raises(ValueError, match="los-heading"):
        ControlParams(law="pid-of-the-month")
