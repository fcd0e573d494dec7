"""The quadrotor thesis missions (missions/thesis/quad-*.yaml) against the scenario runners.

Each mission mirrors one runner case (uvpilot/experiments/quad_fuzzy_scenario.py, quad_aftc_scenario.py,
quad_lpv_scenario.py) as a waypoint mission flown through the pipeline (carrot reference, the
inner controller chosen by ``control.law``, SimulatedQuadrotor). The designs come from one
session-wide synthesis cache in pytest's cache directory (the session's XDG_CACHE_HOME).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from uvpilot.cli import main
from uvpilot.loading.scenarios import load_scenario
from uvpilot.control.quad_aftc import design_quad_aftc
from uvpilot.control.quad_baseline import baseline_problem
from uvpilot.control.quad_tracking import QUAD_CONTROLLERS, make_quad_controller
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.errors import MissionError
from uvpilot.loading.missions import load_mission, parse_mission
from uvpilot.loading.catalogue import load_airframe
from uvpilot.vehicles.quadrotor.pipeline import QuadGncParams, QuadGncPipeline
from uvpilot.experiments import quad_aftc_scenario as aftc_runner
from uvpilot.experiments import quad_fuzzy_scenario as fuzzy_runner
from uvpilot.experiments import quad_lpv_scenario as lpv_runner
from uvpilot.sitl.inprocess import run_mission

ROOT = Path(__file__).resolve().parents[1]
THESIS = ROOT / "missions" / "thesis"
P = load_airframe("thesis-4.1")
HOVER_PWM = 1.4 * 9.81 / (4 * 120.0)  # m g / (4 K_m) = 0.0286125
ALL = ("front", "rear", "left", "right")

#: file -> (law, {motor: (loss, start_s)}, noise variance or None)
EXPECTED = {
    **{f"quad-4.1-scenario{n}{twin}.yaml": (law, faults, noise)
       for n, faults, noise in ((1, {m: (0.25, 12.0) for m in ALL}, None),
                                (2, {"front": (0.2, 12.0), "left": (0.2, 12.0)}, None),
                                (3, {m: (0.25, 12.0) for m in ALL}, 1e-4))
       for twin, law in (("", "quad-fuzzy"), ("-baseline", "quad-baseline"))},
    **{f"quad-4.2-scenario{n}{twin}.yaml": (law, faults, noise)
       for n, faults, noise in (("1a", {m: (0.6, 30.0) for m in ALL}, None),
                                ("1b", {"rear": (0.5, 30.0), "left": (0.5, 30.0)}, None),
                                ("2", {"rear": (0.3, 20.0)}, 1e-4),
                                ("3", {m: (0.25, 30.0) for m in ALL}, None))
       for twin, law in (("", "quad-aftc"), ("-normal", "quad-normal"))},
    "quad-4.4.5.yaml": ("quad-lpv", {}, 1e-4),
    "quad-4.4.5-lqr.yaml": ("quad-lqr", {}, 1e-4),
}

#: the 4.2.3 cases the missions mirror, from their scenario files
AFTC_CASES = {"all-60": load_scenario("4.2-scenario1a").params, "all-25": load_scenario("4.2-scenario3").params,
              "rear-30-gust": load_scenario("4.2-scenario2-c-1m").params}  # the mission's airframe: C = 1 m


@pytest.fixture(scope="session")
def cache_dir(quad_synthesis_dir):
    return quad_synthesis_dir


@pytest.fixture(scope="session")
def designs(cache_dir):
    """Solve (or load) every design once: Theorem 5, Theorem 6 + (143), Theorem 9."""
    cache = SynthesisCache(cache_dir)
    return {"baseline": cache.tracking(baseline_problem(P)), "aftc": design_quad_aftc(P, cache=cache),
            "lpv": lpv_runner.design(P, cache_dir=cache_dir)}


def fly(name: str, cache_dir: Path):
    r = run_mission(load_mission(THESIS / name), cache_dir=cache_dir)
    tr = r.trace
    cols = {c: np.asarray(tr.column(c)) for c in ("t_s", "north_m", "east_m", "up_m")}
    cols["pwm"] = np.column_stack([tr.column(f"pwm_{m}") for m in ALL])
    return r.summary, cols


# ---------------------------------------------------------------- every file


def test_the_shipped_quadrotor_thesis_missions_are_these():
    assert sorted(p.name for p in THESIS.glob("quad-*.yaml")) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_each_mission_loads_with_its_law_and_the_runners_world(name):
    law, faults, noise = EXPECTED[name]
    m = load_mission(THESIS / name)
    assert m.kind.name == "quadrotor" and m.airframe == "thesis-4.1" and m.quad_law == law
    got = {f.motor: (f.spec.value, f.spec.start_s) for f in m.sim.faults}
    assert got == faults and all(f.spec.kind == "loe" and f.spec.end_s == math.inf for f in m.sim.faults)
    assert (m.sim.noise.variance if m.sim.noise else None) == noise
    assert m.sim.dt_s == 0.01 and m.sim.seed == 0
    if name.startswith("quad-4.4.5"):
        # 4.4.5: 1.4 + 0.2 kg and 11.7 V (80 %) from the start; only the LPV law is told delta
        assert [(c.t_s, c.mass_kg) for c in m.sim.payload] == [(0.0, 1.6)]
        assert (m.sim.battery.start_v, m.sim.battery.end_v, m.sim.battery.effectiveness(0.0)) == (11.7, 11.7, 0.8)
        assert m.quad_schedule == ((1.6, 0.8) if law == "quad-lpv" else None)
        assert m.takeoff_alt_m == 1.0 and m.reference.vertical_speed_mps == pytest.approx(0.2)
    elif name.startswith("quad-4.2-scenario2"):
        # 1 N north (+x) and 1 N down from 40 s to 50 s, in the model's north-west-up frame
        assert sorted(d.force_n for d in m.sim.disturbances) == [(0.0, 0.0, -1.0), (1.0, 0.0, 0.0)]
        assert all((d.start_s, d.end_s) == (40.0, 50.0) for d in m.sim.disturbances)


def test_control_lpv_is_only_for_the_scheduled_law_and_in_range():
    base = "vehicle: quadrotor\nairframe: thesis-4.1\nspeed_mps: 1\nwaypoints: [[0, 0, 1]]\ncontrol: "
    with pytest.raises(MissionError, match="law quad-baseline is not scheduled"):
        parse_mission(base + "{law: quad-baseline, lpv: {mass_kg: 1.5, effectiveness: 0.9}}", "m.yaml")
    with pytest.raises(MissionError, match="effectiveness"):
        parse_mission(base + "{law: quad-lpv, lpv: {mass_kg: 1.5, effectiveness: 1.2}}", "m.yaml")
    with pytest.raises(MissionError, match="mass_kg"):
        parse_mission(base + "{law: quad-lpv, lpv: {effectiveness: 0.9}}", "m.yaml")
    assert parse_mission(base + "{law: quad-lpv}", "m.yaml").quad_schedule is None


@pytest.mark.parametrize("law", sorted(QUAD_CONTROLLERS))
def test_every_law_asks_for_its_trim_in_hover_at_the_origin(law, designs, cache_dir):
    # at the hover equilibrium (state 0, reference 0, default reset) every law's feedback term is 0,
    # so the PWM is the trim m g / (4 eta K_m): 0.0286125 on every motor at the nominal 1.4 kg, eta 1
    ctl = make_quad_controller(law, P, cache_dir)
    ctl.reset()
    pwm, diag = ctl.step(0.01, np.zeros(12), np.zeros(4))
    np.testing.assert_allclose(pwm, HOVER_PWM, rtol=0, atol=1e-12)
    assert not np.any(diag["saturated"]) and not np.any(diag["rate_saturated"])


def test_the_pipeline_schedules_quad_lpv_at_the_missions_delta(designs, cache_dir):
    m = load_mission(THESIS / "quad-4.4.5.yaml")
    gnc = QuadGncPipeline(QuadGncParams(P, m.quad_law, m.reference, cache_dir, m.quad_schedule))
    # (194) at delta = (1.6 kg, 0.8): the trim is 1.6 * 9.81 / (4 * 0.8 * 120) = 0.0408750
    assert gnc.controller.trim_pwm() == pytest.approx(1.6 * 9.81 / (4 * 0.8 * 120.0), rel=1e-12)
    # mass at its upper face, eta a third of the way up [0.7, 1.0]: mu = (0, 2/3, 0, 1/3) (bit 0 mass, bit 1 eta)
    np.testing.assert_allclose(gnc.controller.weights(), [0.0, 2 / 3, 0.0, 1 / 3], atol=1e-12)
    lqr = QuadGncPipeline(QuadGncParams(P, "quad-lqr", m.reference, cache_dir, m.quad_schedule))
    assert lqr.controller.trim_pwm() == pytest.approx(HOVER_PWM, rel=1e-12)  # K_lqr: nominal trim, delta ignored


# ---------------------------------------------------------------- 4.1


def deviation_z(cols, t0=12.0, t1=30.0, z_ref=2.0):
    after = (cols["t_s"] > t0) & (cols["t_s"] <= t1)
    return float(np.abs(cols["up_m"][after] - z_ref).max())


@pytest.mark.slow
def test_41_scenario1_mission_matches_the_runner(designs, cache_dir):
    scn = load_scenario("4.1-scenario1").params
    ours = {}
    for law, name, ctl in (("quad-fuzzy", "quad-4.1-scenario1.yaml", "proposed"),
                           ("quad-baseline", "quad-4.1-scenario1-baseline.yaml", "baseline")):
        s, cols = fly(name, cache_dir)
        assert s.completed and not s.crashed and cols["t_s"][-1] > 30.0  # the hover outlasts the runner's 30 s
        runner = fuzzy_runner.scenario_metrics(fuzzy_runner.run(scn, ctl, designs["baseline"]))
        ours[ctl] = deviation_z(cols)
        # The mission differs from the runner only by the float32 NavState (<= 2.4e-7 m on 2 m) and a
        # step 0.02 s later that has settled by the fault at 12 s: the post-fault altitude peak agrees
        # to 5 mm (under 1.5 % of either controller's peak, 0.41 and 0.63 m).
        assert ours[ctl] == pytest.approx(runner["deviation_z_m"], abs=5e-3)
        # the horizontal axes see the fault only through the float32 rounding: the runner's < 1 mm
        for axis, ref in (("north_m", 1.0), ("east_m", -1.0)):
            after = cols["t_s"] > 12.0
            assert np.abs(cols[axis][after] - ref).max() < 1e-3
        assert cols["pwm"].min() >= 0.0 and cols["pwm"].max() <= 0.05
    assert ours["proposed"] < 0.7 * ours["baseline"]  # 4.1.3: the proposed law overshoots less


@pytest.mark.slow
@pytest.mark.parametrize("n", [2, 3])
def test_41_scenarios_2_and_3_keep_the_runners_ordering(n, designs, cache_dir):
    # runner: scenario 2 0.217 (proposed) vs 0.233 m (baseline), scenario 3 0.362 vs 0.636 m
    dz = {}
    for ctl, name in (("proposed", f"quad-4.1-scenario{n}.yaml"), ("baseline", f"quad-4.1-scenario{n}-baseline.yaml")):
        s, cols = fly(name, cache_dir)
        assert s.completed and not s.crashed
        dz[ctl] = deviation_z(cols)
        assert cols["pwm"].min() >= 0.0 and cols["pwm"].max() <= 0.05
    assert dz["proposed"] < dz["baseline"]


# ---------------------------------------------------------------- 4.2

# Free fall from the 1 m set-point takes sqrt(2 * 1 / 9.81) = 0.45 s: no crash can come sooner after
# the fault (the vehicle is at rest there). Both laws lose the vehicle within 3 s on our numbers
# (scenario 1a: 9.6 N of thrust left against a 13.73 N weight, see the runner).
FREE_FALL_S = math.sqrt(2.0 / 9.81)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["quad-4.2-scenario1a.yaml", "quad-4.2-scenario1a-normal.yaml",
                                  "quad-4.2-scenario1b.yaml", "quad-4.2-scenario1b-normal.yaml",
                                  "quad-4.2-scenario2-normal.yaml", "quad-4.2-scenario3-normal.yaml"])
def test_42_missions_report_the_crash_after_the_fault(name, designs, cache_dir):
    _, faults, _ = EXPECTED[name]
    fault_s = min(t for _, t in faults.values())
    s, cols = fly(name, cache_dir)
    assert s.crashed and not s.completed and s.failure.startswith("crashed at t = ")
    assert fault_s + FREE_FALL_S < s.crash_t_s < fault_s + 4.0  # measured: scenario 2 adaptive 3.4 s after the onset
    assert cols["pwm"].min() >= 0.0 and cols["pwm"].max() <= 0.05
    if name.startswith("quad-4.2-scenario1a"):
        # the runner crashes too; in both a crash is meeting the model's ground faster than 0.5 m/s: at the
        # 2-3 m/s of these falls both fire within 2 steps
        ctl = "adaptive" if name == "quad-4.2-scenario1a.yaml" else "normal"
        runner = aftc_runner.run_scenario(AFTC_CASES["all-60"], ctl, designs["aftc"])
        assert runner.crashed and s.crash_t_s == pytest.approx(runner.crash_time_s, abs=0.02)


@pytest.mark.slow
def test_42_adaptive_mission_recovers_like_the_runner(designs, cache_dir):
    # scenario 3 (25 % in all motors at 30 s, no noise): nothing here depends on a seed
    s, cols = fly("quad-4.2-scenario3.yaml", cache_dir)
    assert s.completed and not s.crashed
    runner = aftc_runner.scenario_metrics(aftc_runner.run_scenario(AFTC_CASES["all-25"], "adaptive", designs["aftc"]))
    # the largest altitude error after the onset: runner 0.783 m, mission 0.755 m (the mission's climb starts
    # from the ground and its state is float32 on the wire)
    after = cols["t_s"] >= 30.0
    dip = float(np.abs(cols["up_m"][after] - 1.0).max())
    assert dip == pytest.approx(runner["overshoot_pct"] / 100.0, abs=0.06)
    assert cols["pwm"].min() >= 0.0 and cols["pwm"].max() <= 0.05


@pytest.mark.slow
def test_42_scenario_2_mission_has_the_runners_outcome_with_its_noise_seed(designs, cache_dir):
    # scenario 2 on the mission's airframe (C = 1 m) is on the edge: the runner's adaptive law holds on 3 of
    # 20 noise seeds (the report's row; the claim over seeds is tests/test_quad_aftc.py's strict xfail). What
    # the mission must show is the runner's outcome on the same seed, whichever it is: both hold with the same
    # dip (measured: seed 0, runner 0.663 m, mission 0.68 m), or both crash at the same time (the mission's
    # ground meets the fall a few centimetres later than the runner's z = 0)
    s, cols = fly("quad-4.2-scenario2.yaml", cache_dir)
    seed = load_mission(THESIS / "quad-4.2-scenario2.yaml").sim.noise.seed  # the runner seeds its noise alike
    runner = aftc_runner.scenario_metrics(aftc_runner.run_scenario(AFTC_CASES["rear-30-gust"], "adaptive",
                                                                   designs["aftc"], seed=seed))
    assert s.crashed == bool(runner["crashed"])
    if s.crashed:
        assert s.crash_t_s == pytest.approx(runner["crash_time_s"], abs=0.1)
    else:
        assert s.completed
        dip = float(np.abs(cols["up_m"][cols["t_s"] >= 20.0] - 1.0).max())
        assert dip == pytest.approx(runner["overshoot_pct"] / 100.0, abs=0.06)
    assert cols["pwm"].min() >= 0.0 and cols["pwm"].max() <= 0.05


def test_42_crash_is_a_failed_sim_exit_1(designs, cache_dir, monkeypatch, capsys):
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache_dir.parents[1]))  # the CLI's default cache: the shared one
    code = main(["sim", str(THESIS / "quad-4.2-scenario2-normal.yaml"), "--json"])
    s = json.loads(capsys.readouterr().out)
    assert code == 1 and s["crashed"] and not s["completed"]
    assert 20.0 + FREE_FALL_S < s["crash_t_s"] < 23.0  # the rear motor's 30 % loss at 20 s; the gust at 40 s is never reached


# ---------------------------------------------------------------- 4.4.5


@pytest.mark.slow
def test_445_height_residual_ordering_as_the_runner(designs, cache_dir):
    res, lat = {}, {}
    for ctl, name in (("lpv", "quad-4.4.5.yaml"), ("k_lqr", "quad-4.4.5-lqr.yaml")):
        s, cols = fly(name, cache_dir)
        assert s.completed and not s.crashed
        late = cols["t_s"] > 25.0  # the runner's window: the last 5 s of its 30 s
        res[ctl] = float(np.mean(1.0 - cols["up_m"][late]))
        lat[ctl] = float(np.abs(cols["east_m"]).max())
        assert cols["pwm"].min() >= 0.0 and cols["pwm"].max() <= 0.05
    run = {c: lpv_runner.metrics(lpv_runner.run(c, designs["lpv"])) for c in ("lpv", "k_lqr")}
    # ours and the runner's: K_lqr leaves a height residual (trimmed for 1.4 kg at 100 %, it leans on the
    # integral for the missing 4.1 N, which the slow integral mode has not yet delivered at 25-30 s); the
    # scheduled trim of quad-lpv supplies it from the start: we ask for at least a factor 4 between them
    assert res["lpv"] < 0.25 * res["k_lqr"] and run["lpv"]["height_residual_m"] < 0.25 * run["k_lqr"]["height_residual_m"]
    # nothing pushes the vehicle sideways but the 0.01 m (1 sigma) pose noise: the thesis's 0.6 m lateral
    # deviation of K_lqr is not reproduced, in the mission as in the runner (10 sigma bound)
    assert max(lat.values()) < 0.1 and run["k_lqr"]["max_lateral_deviation_m"] < 0.1


def test_thesis_report_offers_every_section_of_the_report():
    from uvpilot.cli import build_parser
    from uvpilot.experiments.thesis_report import SECTIONS

    assert {"4.1", "4.2", "4.4.5"} <= set(SECTIONS)
    for sec in SECTIONS:
        assert build_parser().parse_args(["thesis-report", "--section", sec]).section == sec
