"""The thesis scenario files: every shipped one loads, holds the numbers the runners held, and a bad
one is refused at its file, line and field; a user's copy runs through ``uvpilot thesis-report``."""

from __future__ import annotations

import json
import math

import pytest

from uvpilot import shipped
from uvpilot.cli import main
from uvpilot.errors import MissionError
from uvpilot.experiments.aftc_scenario import AftcRun, YawMomentFault
from uvpilot.experiments.harness import ScenarioResult
from uvpilot.experiments.lpv_scenario import LpvRun, LpvScenario
from uvpilot.experiments.quad_aftc_scenario import QuadAftcRun, QuadAftcScenario
from uvpilot.experiments.quad_fuzzy_scenario import QuadFuzzyRun, QuadFuzzyScenario
from uvpilot.experiments.quad_lpv_scenario import QuadLpvRun, QuadLpvScenario
from uvpilot.experiments.sf_scenario import SfScenario, SfTrace
from uvpilot.experiments.thesis_report import SECTION_SCENARIOS, SECTIONS
from uvpilot.loading.scenarios import RUNNERS, load_scenario, parse_scenario
from uvpilot.models.quadrotor import ForceDisturbance

ALL4 = ("front", "rear", "left", "right")


@pytest.mark.parametrize("name", shipped.scenario_names())
def test_every_shipped_scenario_loads_and_names_its_section(name):
    f = load_scenario(name)
    assert f.name == name and name.startswith(f.section + "-")
    assert f.section in SECTIONS and RUNNERS[f.runner].section == f.section
    assert f.model in RUNNERS[f.runner].models and set(f.controllers) <= set(RUNNERS[f.runner].controllers)


def test_the_report_runs_every_shipped_scenario_once():
    listed = [n for names in SECTION_SCENARIOS.values() for n in names]
    assert sorted(listed) == sorted(shipped.scenario_names()) and len(set(listed)) == len(listed) == 32
    assert tuple(SECTION_SCENARIOS) == tuple(SECTIONS)


def test_the_row_label_says_when_the_design_model_flies():
    # 4.4.4 runs on model (178), not on the USV's plant (docs/thesis-deviations.md items 41, 47)
    assert load_scenario("4.4-scenario1").row_label == "mass 23.8 -> 63.8 kg (design model (178))"
    assert load_scenario("4.4-scenario2").model == "design"
    assert load_scenario("4.2-scenario1a").row_label == "scenario 1a: 60 % loss in all motors at 30 s"
    # 3.2 also flies the thesis's design model (40)-(41), beside the physical model (issue 13)
    assert load_scenario("3.2-scenario1-design").row_label == "scenario-1 (design model (40)-(41))"
    assert {load_scenario(n).model for n in shipped.scenario_names()
            if not n.startswith("4.4-") and not n.endswith("-design")} == {"physical"}


# the parameter sets the runners held as Python constants before the files (each ``name`` now the file's):
# equal parameters on the unchanged runners give the report's rows unchanged (thesis-report --json was
# diffed before and after the move: identical)
FORMER = {
    "3.2-scenario1": SfScenario("3.2-scenario1", "step", -0.4, 60.0, 140.0),
    "3.2-scenario2": SfScenario("3.2-scenario2", "sine", 0.4, 60.0, omega_rad_s=0.1),
    "3.2-scenario3": SfScenario("3.2-scenario3", "step", 0.5, 60.0, 140.0),
    "4.1-scenario1": QuadFuzzyScenario("4.1-scenario1",
                                       "scenario 1: 25 % loss in all motors at 12 s",
                                       tuple((m, 0.25) for m in ALL4)),
    "4.1-scenario2": QuadFuzzyScenario("4.1-scenario2",
                                       "scenario 2: 20 % loss in front and left motors at 12 s",
                                       (("front", 0.20), ("left", 0.20))),
    "4.1-scenario3": QuadFuzzyScenario("4.1-scenario3",
                                       "scenario 3: scenario 1 with sensor noise 1e-4",
                                       tuple((m, 0.25) for m in ALL4), noise_variance=1e-4),
    "4.2-scenario1a": QuadAftcScenario("scenario 1a: 60 % loss in all motors at 30 s", {m: 0.6 for m in ALL4}, 30.0),
    "4.2-scenario1b": QuadAftcScenario("scenario 1b: 50 % loss in rear and left motors at 30 s",
                                       {"rear": 0.5, "left": 0.5}, 30.0),
    # issue 13 (docs/thesis-deviations.md 114-115): scenario 2 flies the measured C and a 20-seed sweep;
    # the numbers the runner held are the C = 1 m file's, which adds only the sweep
    "4.2-scenario2": QuadAftcScenario(
        "scenario 2: 30 % loss in rear motor at 20 s, 1 N +x and 1 N down 40-50 s, noise 1e-4, C = 0.0245 m",
        {"rear": 0.3}, 20.0, disturbances=(ForceDisturbance(40.0, 50.0, (1.0, 0.0, -1.0)),), noise_variance=1e-4,
        thrust_to_moment_m=0.0245, survival_seeds=20),
    "4.2-scenario2-c-1m": QuadAftcScenario(
        "scenario 2 with C read as 1 m: 30 % loss in rear motor at 20 s, 1 N +x and 1 N down 40-50 s, noise 1e-4",
        {"rear": 0.3}, 20.0, disturbances=(ForceDisturbance(40.0, 50.0, (1.0, 0.0, -1.0)),), noise_variance=1e-4,
        survival_seeds=20),
    "4.2-scenario1a-trim": QuadAftcScenario(
        "scenario 1a, loss on the deviation from trim (a reading): 60 % loss in all motors at 30 s",
        {m: 0.6 for m in ALL4}, 30.0, fault_on_trim_deviation=True),
    "4.2-scenario3": QuadAftcScenario("scenario 3 (simulated): 25 % loss in all motors at 30 s",
                                      {m: 0.25 for m in ALL4}, 30.0),
    "4.2-scenario1b-feasible": QuadAftcScenario(
        "ours (scenario 1b at a feasible size): 25 % loss in rear and left motors at 30 s",
        {"rear": 0.25, "left": 0.25}, 30.0),
    "4.3-scenario1": YawMomentFault(0.2, 0.0, 0.0, 20.0, 100.0),
    "4.3-scenario2": YawMomentFault(0.1, 0.2, math.pi / 5.0, 20.0, 180.0),  # sin(pi t / 5): period 10 s
    "4.4-scenario1": LpvScenario("4.4-scenario1", duration_s=20.0, true_mass_kg=63.8),
    "4.4-scenario2": LpvScenario("4.4-scenario2", duration_s=20.0, initial_speed_mps=0.5, rudder_loss=0.5,
                                 rudder_loss_start_s=4.0),
    "4.4.5-takeoff": QuadLpvScenario(),
}


@pytest.mark.parametrize("name", sorted(FORMER))
def test_the_files_hold_the_numbers_the_runners_held(name):
    f = load_scenario(name)
    assert f.params == FORMER[name]
    assert list(getattr(f.params, "losses", {})) == list(getattr(FORMER[name], "losses", {}))  # the motors' order


def test_the_files_hold_the_thesis_tables():
    s1 = load_scenario("3.2-scenario1")  # Table 3.4, controller-1: 0.28 m, 23 deg, 7.8 deg/s, -30.5 deg, 12 deg/s
    assert [s1.claim(k, "controller-1") for k in RUNNERS["sf_scenario"].thesis_keys] == [0.28, 23, 7.8, -30.5, 12]
    assert load_scenario("3.2-scenario3").claim("max_cross_track_m", "controller-4") is None  # no number stated
    a = load_scenario("4.2-scenario1a")  # 4.2.3.2: 80 % / 30 s normal, 20 % / 10 s adaptive
    assert (a.claim("overshoot_pct", "normal"), a.claim("settling_s", "adaptive")) == (80.0, 10.0)
    assert load_scenario("4.3-scenario2").params(22.5) == pytest.approx(0.1 + 0.2 * math.sin(math.pi * 22.5 / 5))


def test_every_runner_returns_one_trace_type():
    for run_type in (SfTrace, QuadFuzzyRun, QuadAftcRun, AftcRun, LpvRun, QuadLpvRun):
        assert issubclass(run_type, ScenarioResult)


# ------------------------------------------------------------------ bad files

BASE = "4.2-scenario1a"


def _line_of(text: str, fragment: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if fragment in line)


@pytest.mark.parametrize("old, new, field, message", [
    ("fault_start_s: 30.0", "fault_start_s: soon", "params.fault_start_s", "expected a number >= 0, got 'soon'"),
    ("rear: 0.6,", "rear: 1.2,", "params.losses.rear", "expected a number >= 0 and < 1, got 1.2"),
    ("fault_start_s: 30.0", "fault_strat_s: 30.0", "params.fault_strat_s",
     "unknown key 'fault_strat_s' (did you mean 'fault_start_s'?)"),
    ("label:", "lable:", "lable", "unknown key 'lable' (did you mean 'label'?)"),
    ("runner: quad_aftc_scenario", "runner: quad_aftc", "runner", "expected one of sf_scenario,"),
    ("model: physical", "model: design", "model", "runner quad_aftc_scenario flies only the physical model"),
    ("controllers: [normal, adaptive]", "controllers: [normal, lqr]", "controllers[1]",
     "expected one of normal, adaptive; got 'lqr'"),
    ("overshoot_pct: {normal: 80.0, adaptive: 20.0}", "overshoot_pct: {normal: 80.0, proposed: 20.0}",
     "thesis.overshoot_pct.proposed", "unknown key 'proposed'"),
    ("overshoot_pct: {normal: 80.0, adaptive: 20.0}", "overshoot_pct: [80.0, 20.0]",
     "thesis.overshoot_pct", "expected a number, words or null (the thesis's claim), got a list"),
    ("duration_s: 70.0", "duration_s: -70.0", "params.duration_s", "expected a number > 0, got -70"),
    ("duration_s: 70.0", "duration_s: 70.0\n  thrust_to_moment_m: 0", "params.thrust_to_moment_m", "expected a number > 0, got 0"),
    ("duration_s: 70.0", "duration_s: 70.0\n  fault_on_trim_deviation: maybe", "params.fault_on_trim_deviation", "maybe"),
    ("duration_s: 70.0", "duration_s: 70.0\n  survival_seeds: -3", "params.survival_seeds", "-3"),
])
def test_a_bad_file_is_refused_at_its_file_line_and_field(tmp_path, old, new, field, message):
    text = shipped.scenario_file(BASE).read_text(encoding="utf-8")
    assert old in text
    bad = text.replace(old, new, 1)
    path = tmp_path / "bad.yaml"
    path.write_text(bad, encoding="utf-8")
    with pytest.raises(MissionError) as err:
        load_scenario(str(path))
    assert str(err.value).startswith(f"{path}:{_line_of(bad, new.splitlines()[-1])}: {field}: "), str(err.value)
    assert message in str(err.value)


@pytest.mark.parametrize("new, field, message", [
    ('crashed: {equals: no}', "claims.crashed.equals", "expected words in quotes, got false"),
    ('crashed: {faster: "no"}', "claims.crashed.faster", "unknown key 'faster'"),
    ('crashed: {lower_than: normal}', "claims.crashed", "lower_than names a controller: give the claim per controller"),
    ('crashed: {adaptive: {lower_than: adaptive}}', "claims.crashed.adaptive",
     "lower_than must name another controller of this file (normal); got 'adaptive'"),
    ('crashed: {adaptive: {lower_than: lqr}}', "claims.crashed.adaptive", "got 'lqr'"),
    ('overshoot_pct: {adaptive: {below: 30}}', "claims.overshoot_pct.adaptive",
     "the thesis gives a number here (20), which is judged as a number"),
    ('crashed: {adaptive: {within: [0.05, 0]}}', "claims.crashed.adaptive.within", "lo <= hi"),
    ('crashed: {adaptive: {within: [0, 0.05, 1]}}', "claims.crashed.adaptive.within", "two numbers; got 3"),
    ('crashed: {adaptive: {below: 1, above: 0}}', "claims.crashed.adaptive", "expected one claim"),
    ('speed: {equals: "no"}', "claims.speed", "unknown key 'speed'"),
])
def test_a_bad_claim_is_refused_at_its_file_line_and_field(tmp_path, new, field, message):
    text = shipped.scenario_file(BASE).read_text(encoding="utf-8")
    old = 'crashed: {equals: "no"}'
    assert text.count(old) == 1 and text.index("claims:") < text.index(old)
    bad = text.replace(old, new)
    path = tmp_path / "bad.yaml"
    path.write_text(bad, encoding="utf-8")
    with pytest.raises(MissionError) as err:
        load_scenario(str(path))
    assert str(err.value).startswith(f"{path}:{_line_of(bad, new)}: {field}: "), str(err.value)
    assert message in str(err.value)


def test_a_claim_for_every_controller_reaches_every_row_and_a_per_controller_one_only_its_own():
    f = load_scenario("4.2-scenario2")
    assert str(f.checkable("crashed", "normal")) == "equals 'yes'" and str(f.checkable("crashed", "adaptive")) == \
        "equals 'no'"
    assert f.checkable("survival", "adaptive").against == "normal"
    assert f.checkable("settling_s", "adaptive") is None  # no claim: the row stays judged by the old rule
    every = load_scenario("4.2-scenario1a")
    assert {c: str(every.checkable("crashed", c)) for c in every.controllers} == {
        "normal": "equals 'no'", "adaptive": "equals 'no'"}


def test_a_scenario_that_names_no_mission_file_is_refused(tmp_path):
    text = shipped.scenario_file("4.3-scenario1").read_text(encoding="utf-8").replace(
        "mission: thesis/alos-scenario1", "mission: thesis/no-such-mission")
    line = _line_of(text, "mission: thesis/no-such-mission")
    with pytest.raises(MissionError, match=rf"^x\.yaml:{line}: mission: no mission file or shipped mission "
                                           r"'thesis/no-such-mission'"):
        parse_scenario(text, "x.yaml", base_dir=tmp_path)


def test_an_unknown_scenario_name_lists_the_shipped_ones(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(MissionError, match=r"^4\.2-scenario9: no such file, and no shipped scenario of that "
                                           r"name; shipped: 3\.1\.4-scenario1, "):
        load_scenario("4.2-scenario9")


def test_the_cli_reports_a_bad_file_and_runs_nothing(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(shipped.scenario_file(BASE).read_text(encoding="utf-8") + "surprise: 1\n", encoding="utf-8")
    assert main(["thesis-report", "--scenario", BASE, "--scenario", str(path)]) == 2
    out, errs = capsys.readouterr()
    assert out == "" and f"uvpilot: {path}:" in errs and "surprise: unknown key 'surprise'" in errs


# ------------------------------------------------------------------ a user's variant

@pytest.mark.slow
def test_a_users_copy_with_a_later_fault_runs_through_the_report(tmp_path, capsys):
    # 4.2 scenario 1a, the fault at 40 s instead of 30 s. The climb to 1 m has settled long before 30 s
    # (the fault-free case settles to 0.11 % by then, test_quad_aftc.py), so the same fall starts 10 s
    # later from the same hover: the crash comes 10 s later (to the printed 0.01 s and one 0.01 s step).
    # The most level thrust depends on the losses alone: 4 * 0.4 * 6 N = 9.6 N either way.
    text = shipped.scenario_file(BASE).read_text(encoding="utf-8")
    assert "fault_start_s: 30.0" in text
    mine = tmp_path / "late-fault.yaml"
    mine.write_text(text.replace("fault_start_s: 30.0", "fault_start_s: 40.0")
                    .replace("at 30 s", "at 40 s"), encoding="utf-8")
    assert main(["thesis-report", "--scenario", str(mine), "--scenario", BASE, "--json"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    late = [r for r in rows if r["scenario"].endswith("at 40 s")]
    ship = [r for r in rows if r["scenario"].endswith("at 30 s")]
    assert len(late) == len(ship) == 9 and len(rows) == 18

    def crash_s(rs, c):
        (ours,) = [r["ours"] for r in rs if r["metric"] == "crash" and r["controller"] == c]
        assert ours == "yes"  # 9.6 N < 13.73 N of weight: no law holds it, at 30 s or at 40 s
        (text,) = [r["ours"] for r in rs if r["metric"].startswith("altitude overshoot") and r["controller"] == c]
        return float(text.removeprefix("crashed at ").removesuffix(" s"))

    for c in ("normal", "adaptive"):
        assert 30.0 < crash_s(ship, c) < 32.0
        assert crash_s(late, c) - crash_s(ship, c) == pytest.approx(10.0, abs=0.015)
    thrust = {r["ours"] for r in rows if r["metric"].startswith("most level thrust")}
    assert thrust == {"9.60 (weight 13.73)"}


@pytest.mark.parametrize("old, new, field, message", [
    ("  speed_ref_after_mps: 0.53", "", "params.speed_step_s",
     "a speed step needs both speed_step_s and speed_ref_after_mps; speed_ref_after_mps is missing"),
    ("  speed_step_s: 10.0", "", "params.speed_ref_after_mps",
     "a speed step needs both speed_step_s and speed_ref_after_mps; speed_step_s is missing"),
    ("mass_change_s: 5.0", "mass_change_s: -5.0", "params.mass_change_s", "expected a number >= 0, got -5"),
    ("metrics_from_s: 10.0", "metrics_from_s: later", "params.metrics_from_s", "expected a number >= 0"),
])
def test_a_bad_lpv_staging_is_refused_at_its_field(tmp_path, old, new, field, message):
    text = shipped.scenario_file("4.4-scenario1-cruise").read_text(encoding="utf-8")
    line = next(ln for ln in text.splitlines() if ln.lstrip().startswith(old.strip()))
    bad = text.replace(line, line.replace(old, new) if new else "", 1)
    path = tmp_path / "bad.yaml"
    path.write_text(bad, encoding="utf-8")
    with pytest.raises(MissionError) as err:
        load_scenario(str(path))
    assert f"{path}:" in str(err.value) and f": {field}: " in str(err.value), str(err.value)
    assert message in str(err.value)
