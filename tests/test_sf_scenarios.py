"""Scenarios of 3.2.5 on the nonlinear USV: the qualitative claims of 3.2.5.2-3.2.5.4.

At the thesis's amplitudes no controller holds the path (see linear_range_scale), so
the orderings are asserted on the scenarios scaled into the linear range, and the
thesis-amplitude runs are asserted to lose the path, which is what the physics says.
"""

import math

import numpy as np
import pytest

from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.sf_controllers import SF_CONTROLLERS, design_sf, make_sf_controller
from uvpilot.experiments.sf_scenario import linear_range_scale, run_sf_scenario, scaled, sf_metrics
from uvpilot.loading.scenarios import load_scenario

#: the scenarios of 3.2.5.1, from their files
SF_SCENARIOS = {f"scenario-{n}": load_scenario(f"3.2-scenario{n}").params for n in (1, 2, 3)}


def scaled_scenarios(factor):
    return {k: scaled(s, factor) for k, s in SF_SCENARIOS.items()}

slow = pytest.mark.slow


@pytest.fixture(scope="module")
def setup():
    vessel = load_vessel("thesis-3.2")
    design = design_sf(vessel, 0.1)
    scen = scaled_scenarios(linear_range_scale(vessel))
    cache: dict = {}

    def metrics(scenario, controller):
        key = (scenario, controller)
        if key not in cache:
            cache[key] = sf_metrics(run_sf_scenario(scen[scenario], controller, vessel=vessel, design=design),
                                    scen[scenario])
        return cache[key]

    return vessel, design, metrics


def test_scale_factor_from_the_crab_angle():
    v = load_vessel("thesis-3.2")
    f = linear_range_scale(v)
    # v = m22 a / d22 = u tan(15 deg) at a = 0.5 f
    assert v.m22 * 0.5 * f / v.d22 == pytest.approx(0.1 * math.tan(math.radians(15.0)))
    assert f == pytest.approx(0.026953, rel=1e-4)


@slow
@pytest.mark.parametrize("scenario", ["scenario-1", "scenario-2"])
def test_controller_3_has_the_smallest_cross_track_error(setup, scenario):
    _, _, metrics = setup
    e1 = metrics(scenario, "controller-1").max_cross_track_m
    e2 = metrics(scenario, "controller-2").max_cross_track_m
    e3 = metrics(scenario, "controller-3").max_cross_track_m
    assert e3 < e1 and e3 < e2


@slow
def test_scenario_3_controller_3_keeps_every_limit(setup):
    _, _, metrics = setup
    m3 = metrics("scenario-3", "controller-3")
    assert abs(m3.extreme_rudder_command_deg) <= 35.0 + 1e-9
    assert m3.max_rudder_rate_deg_s <= 20.0 + 1e-6
    assert m3.max_yaw_rate_deg_s <= 20.0


@slow
def test_scenario_3_unconstrained_controllers(setup):
    _, _, metrics = setup
    m4 = metrics("scenario-3", "controller-4")
    m5 = metrics("scenario-3", "controller-5")
    m3 = metrics("scenario-3", "controller-3")
    # the thesis: 4 breaks the limits (its demanded rudder rate does here too)
    assert m4.max_rudder_rate_deg_s > 20.0
    # the compensation pays off: 3 and 4 hold the path better than 5
    assert m3.max_cross_track_m < m5.max_cross_track_m
    assert m4.max_cross_track_m < m5.max_cross_track_m


@slow
@pytest.mark.xfail(strict=True, reason="not reproduced: on our plant controller-5 stays inside the rudder (35 deg) "
                                       "and rudder-rate (20 deg/s) limits in scenario 3, where the thesis says it "
                                       "breaks them (3.2.5.4; docs/thesis-results.md, section 3.2)")
def test_thesis_claim_controller_5_breaks_the_limits(setup):
    _, _, metrics = setup
    m5 = metrics("scenario-3", "controller-5")
    assert m5.max_rudder_rate_deg_s > 20.0 or abs(m5.extreme_rudder_command_deg) > 35.0


@slow
def test_thesis_amplitude_is_beyond_the_rudder():
    # -0.4 m/s^2 of sway: Munk moment 8 * 0.1 * 0.8 = 0.64 N m > 0.27 N m of rudder; the vessel spins
    vessel = load_vessel("thesis-3.2")
    scen = SF_SCENARIOS["scenario-1"]
    m = sf_metrics(run_sf_scenario(scen, "controller-1", vessel=vessel), scen)
    assert m.max_heading_error_deg > 90.0
    assert m.max_yaw_rate_deg_s > 20.0


@slow
def test_nan_measurement_holds_the_last_command_and_flags_it(setup):
    vessel, design, _ = setup
    scen = scaled_scenarios(linear_range_scale(vessel))["scenario-1"]
    short = type(scen)(**{**scen.__dict__, "duration_s": 70.0})
    bad = [3100, 3101, 3102]
    tr = run_sf_scenario(short, "controller-3", vessel=vessel, design=design, measurement_nan_steps=bad)
    assert tr.fallback[bad].all() and tr.fallback.sum() == 3
    assert np.all(tr.command_rad[bad] == tr.command_rad[bad[0] - 1])
    assert np.all(np.isfinite(tr.command_rad))
    clean = run_sf_scenario(short, "controller-3", vessel=vessel, design=design)
    # three held samples (60 ms) barely move the run
    assert abs(tr.e_m[-1] - clean.e_m[-1]) < 1e-3


def test_registry_has_the_five_controllers_of_table_3_3(setup):
    _, design, _ = setup
    assert list(SF_CONTROLLERS) == [f"controller-{i}" for i in range(1, 6)]
    specs = [(SF_CONTROLLERS[n].constrained, SF_CONTROLLERS[n].estimator) for n in SF_CONTROLLERS]
    assert specs == [(True, None), (True, "time_invariant"), (True, "time_varying"), (False, "time_varying"),
                     (False, None)]
    with pytest.raises(KeyError, match="controller-1"):
        make_sf_controller("controller-6", design)


def test_theorem_2_gain_ignores_the_rudder_and_meets_its_bounds(setup):
    _, design, _ = setup
    assert design.K_constrained[0, 5] == 0.0  # the actuator position is not fed back
    assert design.lmi.max_real_eigenvalue < 0
    for m in design.lmi.margins:  # (55)-(57) on the ellipsoid
        assert m.worst_case <= m.limit * (1 + 1e-4)
    # the unconstrained LQ gain is the more aggressive one
    assert np.abs(design.K_unconstrained[0, :5]).sum() > np.abs(design.K_constrained[0, :5]).sum()


@pytest.mark.parametrize("sway_drift", [True, False])
def test_the_loop_flown_is_the_loop_theorem_2_certified(setup, sway_drift):
    # the LMIs are solved on a scaled model; unscaled, K_constrained must close the same loop
    # (the same eigenvalues) on the unscaled model, or the bounds (55)-(57) hold for another
    # loop (docs/thesis-deviations.md 122: it was flown at 1 / 4.19 of the certified gain)
    vessel, design, _ = setup
    d = design if sway_drift else design_sf(vessel, 0.1, sway_drift=False)
    flown = np.sort_complex(np.linalg.eigvals(d.model.A + d.model.B @ d.K_constrained))
    assert flown == pytest.approx(np.sort_complex(d.lmi.eigenvalues), rel=1e-6, abs=1e-9)


def test_constrained_commands_stay_in_the_box_and_rate_window(setup):
    _, design, _ = setup
    ctrl = make_sf_controller("controller-3", design)
    rng = np.random.default_rng(3)
    theta = 0.0
    for _ in range(300):
        meas = [rng.normal(0, 0.5), rng.normal(0, 0.5), rng.normal(0, 0.2), rng.normal(0, 0.1), theta]
        u = ctrl.step(0.02, meas)
        assert abs(u) <= math.radians(35) + 1e-12
        assert abs(u - theta) <= math.radians(20) + 1e-9  # |b u - a theta| with a = b = 1
        theta = float(np.clip(theta + 0.02 * (u - theta), -math.radians(35), math.radians(35)))


def test_nan_step_directly(setup):
    _, design, _ = setup
    ctrl = make_sf_controller("controller-2", design)
    u0 = ctrl.step(0.02, [0.1, 0.05, 0.0, 0.0, 0.0])
    u1 = ctrl.step(0.02, [math.nan, 0.05, 0.0, 0.0, 0.0])
    assert u1 == u0 and ctrl.diagnostics()["fallback"] is True
    ctrl.step(0.02, [0.1, 0.05, 0.0, 0.0, 0.0])
    assert ctrl.diagnostics()["fallback"] is False
    with pytest.raises(ValueError, match="measurement"):
        ctrl.step(0.02, [0.0, 0.0])
