"""Scenarios of 4.4.4 on our numbers: mass estimate, limits, fault estimate, NaN fallback."""

import math
import warnings

import numpy as np
import pytest

from uvpilot.experiments.lpv_scenario import CONTROLLERS, design, report_rows, run
from uvpilot.loading.scenarios import load_scenario

#: the scenarios of 4.4.4, from their files
FILES = {"mass": "4.4-scenario1", "rudder_fault": "4.4-scenario2"}
SCENARIOS = {k: load_scenario(n).params for k, n in FILES.items()}

warnings.filterwarnings("ignore", message="Solution may be inaccurate")
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def des(tmp_path_factory):
    return design(cache_dir=tmp_path_factory.mktemp("lpv-cache"))


@pytest.fixture(scope="module")
def runs(des):
    return {(n, c): run(SCENARIOS[n], c, des) for n in SCENARIOS for c in CONTROLLERS}


def test_mass_estimate_within_5_percent_within_5_s(runs):
    r = runs["mass", "proposed"]
    assert np.all(np.abs(r.mass_hat_kg[r.t_s >= 5.0] - 63.8) <= 0.05 * 63.8)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_commands_never_beyond_limits(runs, name, controller):
    r = runs[name, controller]
    assert np.all(np.abs(r.cmd[:, 0]) <= 2.0) and np.all(np.abs(r.cmd[:, 1]) <= math.radians(30) + 1e-12)


def test_rudder_fault_estimated_and_heading_held(runs):
    r = runs["rudder_fault", "proposed"]
    assert abs(r.eff_hat[r.t_s >= 7.0, 1] - 0.5).max() < 0.05
    assert abs(math.degrees(r.x[-1, 1]) - 45.0) < 1.0


def test_nan_measurement_holds_last_command(des):
    r = run(SCENARIOS["rudder_fault"], "proposed", des, nan_at_s=5.0)
    k = int(round(5.0 / 0.01))
    assert r.fallback[k] and r.fallback.sum() == 1
    np.testing.assert_array_equal(r.cmd[k], r.cmd[k - 1])


@pytest.mark.xfail(strict=True, reason="not reproduced: both controllers demand far beyond 30 deg at the 45 deg step")
def test_thesis_claim_rudder_within_limits_where_lqr_violates(runs):
    r = runs["rudder_fault", "proposed"]
    assert np.max(np.abs(r.raw_cmd[:, 1])) <= math.radians(30)


@pytest.mark.xfail(strict=True, reason="not reproduced: yaw rates agree within 0.1 deg/s (both saturate)")
def test_thesis_claim_smaller_yaw_rate(runs):
    p, f = runs["rudder_fault", "proposed"], runs["rudder_fault", "fixed_kst1"]
    assert np.max(np.abs(p.x[:, 2])) < np.max(np.abs(f.x[:, 2])) - math.radians(0.1)


def test_report_rows_shape(des):
    rows = report_rows([load_scenario(n) for n in FILES.values()], des)
    assert all(set(r) == {"section", "scenario", "metric", "controller", "thesis", "ours", "claim"} for r in rows)
    mass_row = rows[0]
    assert mass_row["thesis"] == 3.5 and mass_row["ours"] <= 5.0 and mass_row["claim"] is None
    # the files' claims: reach the rows whose thesis is words (the words stay in the thesis cell)
    assert rows[1]["thesis"] == "proposed remarkably smaller" and str(rows[1]["claim"]) == "lower than fixed_kst1"
    assert [str(r["claim"]) for r in rows[3:5]] == ["below 30", "above 30"]
    # the files' thesis: keys pick the rows, in the order the runner printed them before the files
    mass, rudder = "mass 23.8 -> 63.8 kg (design model (178))", "50 % rudder loss at 4 s (design model (178))"
    assert [(r["scenario"], r["metric"], r["controller"]) for r in rows] == [
        (mass, "time to mass estimate within 5 % (s)", "proposed"),
        (mass, "RMS surge-speed error (m/s)", "proposed"), (mass, "RMS surge-speed error (m/s)", "fixed_kst1"),
        (rudder, "max |rudder command| (deg)", "proposed"), (rudder, "max |rudder command| (deg)", "fixed_kst1"),
        (rudder, "max |yaw rate| (deg/s)", "proposed"), (rudder, "max |yaw rate| (deg/s)", "fixed_kst1"),
        (rudder, "RMS heading error (deg)", "proposed"), (rudder, "RMS heading error (deg)", "fixed_kst1"),
        (rudder, "rudder effectiveness estimate at end", "proposed")]
