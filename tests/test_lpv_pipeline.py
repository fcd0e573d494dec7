"""The 4.4 LPV fault-tolerant controller as control law ``lpv-ftc`` of the GNC pipeline (issue 3).

The whole-mission runs here fly the Table 4.3 vessel (vessel thesis-4.3) in
our 3-DOF model (3), chosen explicitly with ``sim.dynamics = VesselDynamics()`` (the
vessel file itself selects ``dynamics: lpv-178``; tests/test_lpv_missions.py flies that). There the Coriolis/added-mass yaw moment (m11 - m22) u v, with
Table 4.3's small sway damping d22 = 0.8897 kg/s, adds a yaw damping of
(m11 - m22) m11 u^2 / d22 = 12 * 25.8 * 0.25 / 0.8897 = 87.0 kg m^2/s at 0.5 m/s to
d33 = 2.9948, so the vessel turns about 30 times slower than the model (178) the
controller and its estimators are built on. The tests assert what follows from that.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from uvpilot.models.vessel import VesselDynamics
from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.lpv_ftc import LpvFtcController, LpvFtcParams
from uvpilot.control.params import CONTROL_LAWS, ControlParams
from uvpilot.control.tracking import CONTROLLERS, LpvFtcTracking, TrackingReference, make_controller
from uvpilot.fdd.lpv_fault_observer import LpvFaultObserver, LpvFaultObserverParams
from uvpilot.fdd.mass_estimator import MassEstimator, MassEstimatorParams
from uvpilot.mission import Waypoint
from uvpilot.vehicles.usv.schema import SimStart
from uvpilot.loading.missions import load_mission
from uvpilot.models.current import CurrentParams
from uvpilot.models.faults import FaultSpec
from uvpilot.models.signals import NavState
from uvpilot.sitl.inprocess import run_mission

V43 = load_vessel("thesis-4.3")
ROOT = Path(__file__).resolve().parents[1]
LPV = ControlParams(law="lpv-ftc")


# designs come from the session's cache (tests/conftest.py): solved once per run of the suite, not once
# per module; the cold solve and the cache hit are test_second_construction_reads_the_design_from_the_cache's


@pytest.fixture(scope="module")
def ctrl() -> LpvFtcTracking:
    c = make_controller(V43, LPV)
    assert isinstance(c, LpvFtcTracking)
    return c


def nav_of(u: float, psi: float, r: float, t_s: float = 0.0) -> NavState:
    """NavState of a vessel at the origin with surge u, no sway, heading psi and yaw rate r."""
    return NavState(t_s=t_s, north_m=0.0, east_m=0.0, down_m=0.0, vn_mps=math.cos(psi) * u,
                    ve_mps=math.sin(psi) * u, vd_mps=0.0, roll_rad=0.0, pitch_rad=0.0, yaw_rad=psi,
                    roll_rate_rad_s=0.0, pitch_rate_rad_s=0.0, yaw_rate_rad_s=r)


def ref_of(speed_mps: float, heading_rad: float) -> TrackingReference:
    return TrackingReference(heading_rad, speed_mps, 0.0, heading_rad, 0.0)


def test_registered_by_name():
    assert "lpv-ftc" in CONTROL_LAWS and CONTROLLERS["lpv-ftc"] is LpvFtcTracking


def test_a_vessel_without_a_rudder_is_refused():
    with pytest.raises(ValueError, match="steers with a rudder.*'thesis-3.1' steers with differential_thrust"):
        make_controller(load_vessel("thesis-3.1"), LPV)


def test_steps_are_the_scenario_runners_controller_and_estimators(ctrl):
    """Five steps against LpvFtcController + MassEstimator + LpvFaultObserver wired as lpv_scenario.run."""
    des = ctrl.design
    model, p = des.model, des.model.params
    law = LpvFtcController(LpvFtcParams(input_limits=(p.thrust_limit_n, p.rudder_limit_rad), d11=p.d11),
                           des.gains, des.box)
    mass_est = MassEstimator(p, MassEstimatorParams())
    vA = np.array([model.matrices(v)[0] for v in des.box.vertices()])
    fdo = LpvFaultObserver(LpvFaultObserverParams(), model.matrices, vA, des.box.weights)
    m_hat, l_hat = p.mass_min_kg, np.ones(2)
    ctrl.reset()
    y_ref = np.array([0.5, math.radians(45.0)])
    for k in range(5):
        x = np.array([0.3 + 0.01 * k, 0.1 + 0.002 * k, 0.02 - 0.001 * k])
        cmd, _ = law.step(0.05, x, y_ref, model.scheduling(m_hat, float(l_hat[1])))
        m_hat, _ = mass_est.step(0.05, x, cmd, float(l_hat[1]))
        l_hat, _ = fdo.step(0.05, x, cmd, model.scheduling(m_hat, 1.0))
        tau_u, tau_r, d = ctrl.step(0.05, nav_of(*x, t_s=0.05 * k), ref_of(*y_ref))
        assert tau_u == pytest.approx(cmd[0], rel=1e-9, abs=1e-12)
        # tau_r = N_theta theta with N_theta = 0.0284 N m/deg = 1.62720 N m/rad (Table 4.3)
        assert tau_r == pytest.approx(1.62720 * cmd[1], rel=1e-9, abs=1e-12)
        assert d["lpv_theta_rad"] == pytest.approx(cmd[1], rel=1e-9, abs=1e-12)
        assert d["lpv_mass_hat_kg"] == pytest.approx(m_hat, rel=1e-9)
        assert d["lpv_eff_rudder"] == pytest.approx(l_hat[1], rel=1e-9)
        assert [d["lpv_u_mps"], d["lpv_psi_rad"], d["lpv_r_rad_s"]] == pytest.approx(list(x), rel=1e-9)
    # a 45 deg heading error turns the rudder to starboard, within +-30 deg
    assert 0.0 < d["lpv_theta_rad"] <= math.radians(30.0)


def test_heading_is_continuous_across_180_deg(ctrl):
    ctrl.reset()
    ctrl.step(0.05, nav_of(0.5, math.radians(179.0), 0.0), ref_of(0.5, math.radians(179.0)))
    _, _, d = ctrl.step(0.05, nav_of(0.5, math.radians(-179.0), 0.0, 0.05), ref_of(0.5, math.radians(179.0)))
    # 179 deg then -179 deg is a 2 deg turn to starboard: psi = 181 deg, not a 358 deg jump
    assert math.degrees(d["lpv_psi_rad"]) == pytest.approx(181.0, abs=1e-9)
    # the vessel is 2 deg to starboard of its 179 deg reference: the rudder turns it back to port
    assert d["lpv_theta_rad"] < 0.0


def test_nan_measurement_holds_the_last_command(ctrl):
    ctrl.reset()
    ref = ref_of(0.5, math.radians(45.0))
    tau_u, tau_r, d = ctrl.step(0.05, nav_of(0.3, 0.0, 0.0), ref)
    assert d["lpv_fallback"] == 0.0
    bad = dataclasses.replace(nav_of(0.3, 0.0, 0.0, 0.05), yaw_rate_rad_s=math.nan)
    tau_u2, tau_r2, d2 = ctrl.step(0.05, bad, ref)
    assert (tau_u2, tau_r2) == (tau_u, tau_r) and d2["lpv_fallback"] == 1.0
    assert d2["lpv_mass_hat_kg"] == d["lpv_mass_hat_kg"] and d2["lpv_eff_rudder"] == d["lpv_eff_rudder"]


def test_second_construction_reads_the_design_from_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    cache_dir = tmp_path / "uvpilot" / "synthesis"
    first = LpvFtcTracking(V43, LPV)
    files = sorted(cache_dir.iterdir())
    assert first.cache_dir == cache_dir and len(files) >= 1
    assert not first.design.gains.cached
    second = LpvFtcTracking(V43, LPV)
    assert second.design.gains.cached
    assert sorted(cache_dir.iterdir()) == files
    np.testing.assert_array_equal(second.design.gains.K, first.design.gains.K)


# ---------------------------------------------------------------- whole missions

def mission_43(faults: tuple[FaultSpec, ...] = ()):
    """4.4.4's rudder scenario as a mission on model (3): from 0.5 m/s heading 0, a straight path at 45 deg."""
    m = load_mission(ROOT / "missions" / "thesis" / "alos-scenario1.yaml")
    return dataclasses.replace(
        m, vessel="thesis-4.3", speed_mps=0.5,
        waypoints=(Waypoint(0.0, 0.0), Waypoint(21.2, 21.2), Waypoint(42.4, 42.4)),  # two 30 m legs
        guidance=dataclasses.replace(m.guidance, path="straight"),
        control=dataclasses.replace(m.control, law="lpv-ftc"),
        sim=dataclasses.replace(m.sim, current=CurrentParams(), faults=faults, duration_s=200.0,
                                start=SimStart(0.0, 0.0, 0.0, 0.5), dynamics=VesselDynamics()))


@pytest.fixture(scope="module")
def runs():
    spy: dict[str, list[dict[str, float]]] = {}
    out = {}
    for name, faults in (("healthy", ()), ("loe", (FaultSpec("rudder", "loe", 4.0, value=0.5),))):
        diags: list[dict[str, float]] = []

        def observe(plant, gnc, step_out, _d=diags):  # each step the law ran (on the default, compiled engine)
            if "lpv_u_mps" in step_out.diag:
                _d.append({"t_s": plant.t_s, **step_out.diag})

        out[name] = run_mission(mission_43(faults), observe=observe)
        spy[name] = diags
    return out, spy


@pytest.mark.slow
@pytest.mark.parametrize("name", ["healthy", "loe"])
def test_mission_completes_within_the_actuator_limits(runs, name):
    out, _ = runs
    r = out[name]
    assert r.summary.completed and r.summary.waypoints_reached == 3
    steer = np.asarray(r.trace.column("steering_cmd"))
    thrust = np.asarray(r.trace.column("thrust_n"))
    assert np.all(np.abs(steer) <= 1.0) and np.all(np.abs(thrust) <= 2.0 + 1e-9)
    assert steer.max() == pytest.approx(1.0)  # the turn to 45 deg is made with the rudder hard over


@pytest.mark.slow
@pytest.mark.parametrize("name, loss", [("healthy", 0.0), ("loe", 0.5)])
def test_hard_over_yaw_rate_is_the_munk_moment_limited_one(runs, name, loss):
    """Linearised (3) at u = 0.5 m/s: r = N_theta theta / (d33 + (m11 - m22) m11 u^2 / d22).

    1.6272 * 0.5236 / (2.9948 + 86.997) = 0.009468 rad/s healthy, half of it with 50 % loss;
    (178) alone would give N_theta theta / d33 = 0.2845 rad/s.
    """
    _, spy = runs
    d = spy[name][-1]
    assert d["lpv_theta_rad"] == pytest.approx(math.radians(30.0))
    assert d["lpv_u_mps"] == pytest.approx(0.5, abs=0.002)
    r_ss = (1.0 - loss) * 1.6272 * math.radians(30.0) / (2.9948 + 12.0 * 25.8 * 0.25 / 0.8897)
    assert d["lpv_r_rad_s"] == pytest.approx(r_ss, rel=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["healthy", "loe"])
def test_rudder_estimate_reads_the_weak_yaw_response_as_a_loss(runs, name):
    """Not the thesis's claim: the estimate does not settle at 0.5 but at the projection bound 0.05.

    The observer explains the 30 times weaker yaw response of the plant by the rudder, in
    the healthy run as well, before the fault starts at 4 s; see the module docstring.
    """
    _, spy = runs
    t = np.array([d["t_s"] for d in spy[name]])
    eff = np.array([d["lpv_eff_rudder"] for d in spy[name]])
    # pinned at the floor from 20 s on: within 0.01 of it (45 times closer to it than to 0.5). The
    # projection holds it there to within 2e-7 here; how far it lifts off between steps depends
    # on the LMI gain's solver noise, so the check is not to the last bit
    floor = LpvFaultObserverParams().bounds[0]
    assert np.all(np.abs(eff[t >= 20.0] - floor) <= 0.01)
    assert eff[t < 4.0].min() < 0.5  # already below the true 1.0 before the fault
