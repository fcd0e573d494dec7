"""3.2 on the thesis's own design model (40)-(41): the model, its plant and its report rows.

Hand numbers for Table 3.2 at u0 = 0.1 m/s (b2 read per degree, docs/thesis-deviations.md 9):
a21 = (m11 - m22) u0 / m33 = (25.8 - 33.8) 0.1 / 2.76 = -0.289855 1/(m s), b2 = 0.44887 / 2.76 =
0.162634 1/s^2 per rad. A steady sway acceleration a drifts the vessel at v = m22 a / d22 (a = -0.4:
v = -13.52 / 17 = -0.795294 m/s), and with r = 0 the yaw row needs b2 theta = -a21 v:
theta = -(-0.289855)(-0.795294) / 0.162634 = -1.41743 rad = -81.21 deg.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from uvpilot.control.sf_controllers import design_sf
from uvpilot.control.sf_model import build_sf_model, discretise_sf_model
from uvpilot.experiments.sf_scenario import (holding_rudder_deg, linear_range_scale, report_rows, run_sf_scenario,
                                             scaled, sf_metrics)
from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.scenarios import load_scenario

V_SS = 33.8 * -0.4 / 17.0          # m/s, the drift of -0.4 m/s^2
THETA_SS_RAD = -(-0.8 / 2.76) * V_SS / (0.44887 / 2.76)  # the rudder that holds r = 0 against it


@pytest.fixture(scope="module")
def vessel():
    return load_vessel("thesis-3.2")


def test_the_design_model_drops_the_drift_from_the_cross_track_row_only(vessel):
    ours, thesis = build_sf_model(vessel, 0.1), build_sf_model(vessel, 0.1, sway_drift=False)
    assert ours.A[0, 3] == 1.0 and thesis.A[0, 3] == 0.0 and not thesis.sway_drift
    diff = ours.A - thesis.A
    diff[0, 3] = 0.0
    assert not diff.any() and np.array_equal(ours.B, thesis.B) and np.array_equal(ours.G, thesis.G)


def test_one_step_of_40_from_a_heading_error(vessel):
    # no rudder, no disturbance, r = v = 0: psi_e stays, e' = u0 psi_e exactly
    zoh = discretise_sf_model(build_sf_model(vessel, 0.1, sway_drift=False), 0.02)
    x1 = zoh.step(np.array([0.5, 0.2, 0.0, 0.0]), 0.0, np.zeros(2))
    assert x1 == pytest.approx([0.5 + 0.1 * 0.2 * 0.02, 0.2, 0.0, 0.0], abs=1e-15)


def test_the_steady_drift_and_its_holding_rudder_are_an_equilibrium_of_40(vessel):
    assert V_SS == pytest.approx(-0.795294, rel=1e-5) and math.degrees(THETA_SS_RAD) == pytest.approx(-81.21, abs=0.01)
    assert holding_rudder_deg(vessel, 0.1, -0.4) == pytest.approx(math.degrees(THETA_SS_RAD), rel=1e-9)
    x = np.array([0.0, 0.0, 0.0, V_SS])
    w = np.array([0.0, 33.8 * -0.4])  # the sway force m22 a
    thesis = discretise_sf_model(build_sf_model(vessel, 0.1, sway_drift=False), 0.02)
    assert thesis.step(x, THETA_SS_RAD, w) == pytest.approx(x, abs=1e-12)  # it stays on the path
    # ours keeps the drift in e': the same state leaves the path at v
    ours = discretise_sf_model(build_sf_model(vessel, 0.1), 0.02)
    assert ours.step(x, THETA_SS_RAD, w) == pytest.approx([V_SS * 0.02, 0.0, 0.0, V_SS], abs=1e-12)


def test_at_a_holdable_amplitude_the_loop_settles_on_the_hand_equilibrium(vessel):
    # x0.027 needs 2.2 deg of rudder, so controller-1's loop stays linear; held from 60 s to 600 s
    # (540 s, and the slowest pole of the loop flown is faster than -0.02 1/s: e^-10.8 of the
    # transient is left) it sits at e = psi_e = 0 (no crab angle on (40)), v = m22 a / d22 and the
    # holding rudder
    f = linear_range_scale(vessel)
    scen = replace(scaled(load_scenario("3.2-scenario1-design").params, f), end_s=math.inf, duration_s=600.0)
    design = design_sf(vessel, 0.1, sway_drift=False)
    closed = design.model.A + design.model.B @ design.K_constrained
    assert np.linalg.eigvals(closed).real.max() < -0.02
    tr = run_sf_scenario(scen, "controller-1", vessel=vessel, design=design, model="design")
    m = sf_metrics(tr, scen)
    assert abs(m.extreme_rudder_command_deg) < 35.0 and m.max_rudder_rate_deg_s < 20.0
    assert tr.t_s[-1] == pytest.approx(599.98)
    assert abs(tr.e_m[-1]) < 1e-5 and abs(tr.psi_e_rad[-1]) < 1e-5 and abs(tr.r_rad_s[-1]) < 1e-6
    assert tr.v_mps[-1] == pytest.approx(V_SS * f, rel=1e-3)
    assert math.degrees(tr.rudder_rad[-1]) == pytest.approx(math.degrees(THETA_SS_RAD) * f, rel=1e-3)


def test_at_the_thesis_amplitude_the_rudder_saturates_and_the_path_is_lost(vessel):
    # the holding rudder (81 deg) is beyond the 35 deg the actuator has: the vessel turns away
    scen = load_scenario("3.2-scenario1-design").params
    tr = run_sf_scenario(scen, "controller-3", vessel=vessel, model="design")
    m = sf_metrics(tr, scen)
    assert m.max_rudder_position_deg == pytest.approx(35.0, abs=1e-9)
    assert m.max_cross_track_m > 1.0 and m.max_heading_error_deg > 90.0


def test_an_unknown_plant_model_is_refused(vessel):
    with pytest.raises(ValueError, match="model must be one of physical, design"):
        run_sf_scenario(load_scenario("3.2-scenario1").params, "controller-1", vessel=vessel, model="linear")


def test_the_design_model_files_load_beside_the_physical_ones():
    for n in (1, 2, 3):
        phys, des = load_scenario(f"3.2-scenario{n}"), load_scenario(f"3.2-scenario{n}-design")
        assert des.model == "design" and phys.model == "physical"
        assert des.row_label == f"scenario-{n} (design model (40)-(41))" and phys.row_label == f"scenario-{n}"
        assert des.controllers == phys.controllers and des.thesis == phys.thesis
        assert des.params == phys.params.__class__(**{**phys.params.__dict__, "name": des.name})


def test_the_report_rows_of_the_design_model_are_labelled_and_explained(tmp_path):
    from uvpilot.control.synthesis_cache import SynthesisCache

    rows = report_rows([load_scenario("3.2-scenario1-design")], cache=SynthesisCache(tmp_path))
    assert len(rows) == 15 and {r["scenario"] for r in rows} == {"scenario-1 (design model (40)-(41))"}
    by = {(r["metric"], r["controller"]): r for r in rows}
    # Table 3.4's column for controller-3 beside ours
    assert by[("maximal cross-track error [m]", "controller-3")]["thesis"] == 0.03
    assert by[("maximal rudder deflection [deg]", "controller-3")]["ours"] == pytest.approx(-35.0)
    # more than 30 % off: a note with the holding rudder; within 30 % (-35 against -30.5 deg): none
    note = by[("maximal cross-track error [m]", "controller-3")]["note"]
    assert "needs 81 deg of rudder to hold the line at a steady 0.4 m/s^2" in note
    assert "note" not in by[("maximal rudder deflection [deg]", "controller-1")]
