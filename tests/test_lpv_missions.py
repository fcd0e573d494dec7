"""Thesis 4.4.4 flown through the SITL: missions/thesis/lpv-scenario*.yaml under ``run_mission``.

The vessel thesis-4.3 has ``dynamics: lpv-178``: the SITL integrates the surge-steering
model (178)-(184) with Table 4.3's mass-dependent coefficients, the same model the
scenario runner (uvpilot/experiments/lpv_scenario.py) flies, but with the pipeline around it:
LOS guidance on a straight route at 45 deg, the vessel's actuator lags and rate limits
(rudder 0.1 s and 60 deg/s, thrust 0.2 s and 10 N/s) and float32 navigation. The
numbers asserted are compared with the runner's, which has none of those.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.mission import PayloadChange
from uvpilot.vehicles.usv.schema import SimSpec, SimStart
from uvpilot.loading.missions import load_mission
from uvpilot.models.current import CurrentParams
from uvpilot.models.faults import FaultSpec
from uvpilot.models.lpv_usv import LpvUsvModel
from uvpilot.models.signals import ActuatorCommand
from uvpilot.experiments import lpv_scenario
from uvpilot.loading.scenarios import load_scenario
from uvpilot.sitl.inprocess import run_mission
from uvpilot.vehicles.usv.plant import SimulatedUsv

#: the scenarios of 4.4.4, from their files
SCENARIOS = {"mass": load_scenario("4.4-scenario1").params, "rudder_fault": load_scenario("4.4-scenario2").params}

THESIS = Path(__file__).resolve().parents[1] / "missions" / "thesis"
#: mission -> (control law, the runner's scenario, the runner's controller)
MISSIONS = {
    "lpv-scenario1": ("lpv-ftc", "mass", "proposed"),
    "lpv-scenario1-lqr": ("lpv-lqr", "mass", "fixed_kst1"),
    "lpv-scenario2": ("lpv-ftc", "rudder_fault", "proposed"),
    "lpv-scenario2-lqr": ("lpv-lqr", "rudder_fault", "fixed_kst1"),
}
PSI_REF = math.radians(45.0)
#: the rudder reaches 30 deg at 60 deg/s in 0.5 s behind a 0.1 s lag (vessel thesis-4.3)
TURN_DELAY_S = math.radians(30.0) / math.radians(60.0) + 0.1


# the LPV design comes from the session's cache (tests/conftest.py): solved once per run of the suite


@pytest.fixture(scope="module")
def flights():
    """Every mission flown once (on the default engine, the compiled one); the LPV law's per-step diagnostics
    recorded beside the trace (each step the law ran: its keys are in the pipeline's output)."""
    out = {}
    for name in MISSIONS:
        rows: list[dict[str, float]] = []

        def observe(plant, gnc, step_out, _rows=rows):
            if "lpv_u_mps" in step_out.diag:
                _rows.append({"t_s": plant.t_s, **step_out.diag})

        mission = load_mission(THESIS / f"{name}.yaml")
        run = run_mission(mission, observe=observe)
        diag = {k: np.array([r[k] for r in rows]) for k in rows[0]}
        out[name] = (mission, run, diag)
    return out


@pytest.fixture(scope="module")
def runner():
    """The scenario runner's runs of 4.4.4 on (178), both controllers."""
    des = lpv_scenario.design(cache_dir=SynthesisCache().directory)  # the cache lpv-ftc uses
    return des, {(s, c): lpv_scenario.run(SCENARIOS[s], c, des) for s in SCENARIOS for c in lpv_scenario.CONTROLLERS}


def _runner_offset_m(r: lpv_scenario.LpvRun, dt_s: float) -> np.ndarray:
    """Distance of the runner's vessel from the 45 deg line through its start: int u sin(psi - 45 deg) dt."""
    return np.cumsum(r.x[:, 0] * np.sin(r.x[:, 1] - PSI_REF)) * dt_s


# ---------------------------------------------------------------- the files

@pytest.mark.parametrize("name", MISSIONS)
def test_missions_are_the_scenarios_of_4_4_4(name):
    law, scenario, _ = MISSIONS[name]
    m = load_mission(THESIS / f"{name}.yaml")
    scn = SCENARIOS[scenario]
    assert m.control.law == law and m.vessel == "thesis-4.3" and m.speed_mps == scn.speed_ref_mps
    assert m.sim is not None and m.sim.dynamics.kind == "lpv-178" and m.sim.dynamics.mass_kg == 23.8
    assert m.sim.start.speed_mps == scn.initial_speed_mps and m.sim.start.heading_rad == 0.0
    assert m.sim.dt_s == scn.dt_s
    ne = m.route().waypoints_ne
    assert math.degrees(math.atan2(ne[-1, 1] - ne[0, 1], ne[-1, 0] - ne[0, 0])) == pytest.approx(45.0, abs=1e-4)
    if scenario == "mass":
        assert m.sim.payload == (PayloadChange(0.0, scn.true_mass_kg),) and m.sim.faults == ()
    else:
        assert m.sim.payload == ()
        assert m.sim.faults == (FaultSpec("rudder", "loe", start_s=scn.rudder_loss_start_s, value=scn.rudder_loss),)


@pytest.mark.slow
@pytest.mark.parametrize("name", MISSIONS)
def test_missions_complete_within_the_actuator_limits(flights, name):
    _, run, diag = flights[name]
    s = run.summary
    assert s.completed and s.waypoints_reached == 2 and s.sim_time_s < 120.0
    assert np.all(np.abs(run.trace.column("thrust_n")) <= 2.0 + 1e-9)
    assert np.all(np.abs(run.trace.column("steering_cmd")) <= 1.0)
    # the law asks for more than 30 deg at the 45 deg step and the clip keeps it at 30 deg
    assert np.max(np.abs(diag["lpv_raw_theta_rad"])) > math.radians(30.0)
    assert np.max(np.abs(diag["lpv_theta_rad"])) == pytest.approx(math.radians(30.0))


# ---------------------------------------------------------------- estimates

def _settled_at_s(t: np.ndarray, v: np.ndarray, target: float, tol: float, until_s: float) -> float:
    """First time from which ``|v - target| <= tol * target`` holds up to ``until_s`` (inf if never)."""
    window = t <= until_s
    bad = np.nonzero(window & (np.abs(v - target) > tol * target))[0]
    if bad.size == 0:
        return float(t[0])
    nxt = bad[-1] + 1
    return float(t[nxt]) if nxt < t.size and window[nxt] else math.inf


@pytest.mark.slow
@pytest.mark.parametrize("name", ["lpv-scenario1", "lpv-scenario1-lqr"])
def test_mass_estimate_is_within_5_percent_of_63_8_kg_within_5_s(flights, runner, name):
    """The runner's estimate settles within 5 % after 0.93 s; here within 5 s (1.8 s), and stays there to 15 s.

    The actuator lags the estimator does not model (it is fed the command) make it
    overshoot first (75.6 kg at 0.8 s). While the thrust is at its 2 N limit (the
    vessel accelerates to 0.5 m/s for ~18 s) the estimate then holds; when the thrust
    comes off the limit the 0.2 s thrust lag biases it again (58 kg at 20 s), which is
    why the window ends at 15 s.
    """
    _, _, diag = flights[name]
    settled = _settled_at_s(diag["t_s"], diag["lpv_mass_hat_kg"], 63.8, 0.05, 15.0)
    assert 0.5 < settled <= 5.0
    _, runs = runner
    r = runs[("mass", MISSIONS[name][2])]
    assert _settled_at_s(r.t_s, r.mass_hat_kg, 63.8, 0.05, 15.0) < settled


@pytest.mark.slow
@pytest.mark.parametrize("name", ["lpv-scenario2", "lpv-scenario2-lqr"])
def test_rudder_effectiveness_estimate_converges_towards_0_5(flights, runner, name):
    """Healthy (>= 0.9) from 1 s to the 4 s fault; within 0.03 of 0.5 over the last 3 s.

    The observer is fed the commanded rudder. In the first 0.5 s the rudder swings to
    30 deg at its 60 deg/s rate limit, far behind the command, and the observer reads
    that as a loss (its estimate touches the 0.05 floor, then recovers by 0.5 s). The
    runner, with ideal actuators, ends at 0.503 (proposed) and 0.507 (K_st1); we end at
    0.514, the 0.1 s rudder lag again.
    """
    _, _, diag = flights[name]
    t, lr = diag["t_s"], diag["lpv_eff_rudder"]
    assert np.min(lr[t < 0.5]) == pytest.approx(0.05)
    assert np.all(lr[(t >= 1.0) & (t < 4.0)] >= 0.9)
    late = lr[t >= t[-1] - 3.0]
    assert np.all(np.abs(late - 0.5) <= 0.03)
    _, runs = runner
    assert abs(runs[("rudder_fault", MISSIONS[name][2])].eff_hat[-1, 1] - 0.5) <= 0.01


# ---------------------------------------------------------------- tracking

@pytest.mark.slow
@pytest.mark.parametrize("name", MISSIONS)
def test_cross_track_error_is_bounded_by_the_runners_turn(flights, runner, name):
    """max |xtrack| lies between the runner's and the runner's plus the turn the actuator delays.

    In the runner, with its 45 deg heading reference held, the vessel drifts off the
    45 deg line through its start while it turns (0.111 m from rest, 0.810 m from
    0.5 m/s). The pipeline makes the same turn with the rudder hard over (the raw
    demand is beyond 30 deg until the heading nears 45 deg), so the LOS feedback cannot
    shorten it, and the rudder's rate limit and lag delay it by at most 0.6 s, over which
    the vessel drifts off the line at most 0.5 m/s * sin(45 deg) * 0.6 s = 0.21 m.
    """
    _, run, _ = flights[name]
    _, scenario, controller = MISSIONS[name]
    _, runs = runner
    r = runs[(scenario, controller)]
    offset = float(np.max(np.abs(_runner_offset_m(r, SCENARIOS[scenario].dt_s))))
    bound = offset + 0.5 * math.sin(PSI_REF) * TURN_DELAY_S
    # the lower bound is the same hard-over turn; its last part, once the demand leaves the 30 deg
    # limit, is shaped by the LMI gain, which differs between solver builds (the runner's offset
    # was measured 0.1109 m here and 0.1155 m on another machine of the same kind): 10 % below it
    assert 0.9 * offset <= run.summary.xtrack_max_m <= bound


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["lpv-scenario1", "lpv-scenario2"])
def test_scheduled_law_does_not_beat_k_st1_here_as_in_the_runner(flights, runner, scenario):
    """Both laws saturate the rudder identically at the 45 deg step (docs/thesis-deviations.md):

    max |yaw rate| agrees to 1 % and the RMS heading error over the first 20 s to 2 %,
    as the runner's 15.53 deg/s and 12.84 deg for both controllers.
    """
    d_ftc = flights[scenario][2]
    d_lqr = flights[f"{scenario}-lqr"][2]
    r_ftc, r_lqr = (np.max(np.abs(d["lpv_r_rad_s"])) for d in (d_ftc, d_lqr))
    assert r_ftc == pytest.approx(r_lqr, rel=0.01)

    def rms_deg(d):
        err = np.degrees(d["lpv_psi_rad"][d["t_s"] < 18.0] - PSI_REF)
        return float(np.sqrt(np.mean(err ** 2)))

    assert rms_deg(d_ftc) == pytest.approx(rms_deg(d_lqr), rel=0.02)
    _, runs = runner
    name = "mass" if scenario.endswith("1") else "rudder_fault"
    a, b = runs[(name, "proposed")], runs[(name, "fixed_kst1")]
    assert np.max(np.abs(a.x[:, 2])) == pytest.approx(np.max(np.abs(b.x[:, 2])), rel=0.01)


# ---------------------------------------------------------------- the model

def test_lpv_178_dynamics_are_the_runners_plant():
    """SITL with dynamics lpv-178 against lpv_scenario.open_loop fed the same actuator outputs.

    One physics step per control step, so the actuator output held over each step is the
    one the truth reports; 10 s of full thrust and 20 deg of rudder, the payload 63.8 kg
    from 2 s and a 50 % rudder loss from 3 s (both in the actuator outputs and the mass
    the replay is given). Same model, same RK4: equal to 1e-9.
    """
    vessel = load_vessel("thesis-4.3")
    m = load_mission(THESIS / "lpv-scenario2.yaml")
    assert m.sim is not None
    sim_spec = SimSpec(start=SimStart(0.0, 0.0, 0.0, 0.2), current=CurrentParams(), waves=None, duration_s=20.0,
                       seed=0, faults=(FaultSpec("rudder", "loe", start_s=3.0, value=0.5),), dt_s=0.01,
                       dynamics=m.sim.dynamics, payload=(PayloadChange(2.0, 63.8),))
    sim = SimulatedUsv(vessel, sim_spec, substeps=1)
    cmd = ActuatorCommand(steering=20.0 / 30.0, throttle=1.0)
    n = 1000
    inputs, masses, states = np.empty((n, 2)), np.empty(n), np.empty((n, 3))
    for k in range(n):
        masses[k] = sim.mass_kg  # the mass over this step, as the SITL takes it at the step's start
        sim.step(cmd)
        t = sim.truth()
        inputs[k] = (t.thrust_n, t.rudder)
        states[k] = (t.u_mps, t.psi_rad, t.r_rad_s)  # psi stays below 180 deg: not wrapped
    assert masses[0] == 23.8 and masses[-1] == 63.8 and inputs[-1, 1] == pytest.approx(math.radians(10.0))
    model = LpvUsvModel(m.sim.dynamics.lpv)
    ref = lpv_scenario.open_loop(model, [0.2, 0.0, 0.0], inputs, 0.01, masses)
    np.testing.assert_allclose(states, ref, rtol=0.0, atol=1e-9)
    # 7 s (12 yaw time constants m33 / d33 = 0.57 s) after the fault: r = N_theta 0.5 theta / d33(63.8 kg)
    assert ref[-1, 2] == pytest.approx(1.6272 * 0.5 * math.radians(20.0) / (1.9 + 0.046 * 63.8), rel=1e-4)
