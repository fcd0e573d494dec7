"""uvpilot campaign: the spec's errors, the case order, cases equal to direct runs, error rows, resume.

The base missions are the shipped ones cut short by the spec's ``duration_s`` (a USV case of
30 s is 1,500 steps), so every case here flies in a fraction of a second.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from uvpilot.campaign.cases import expand
from uvpilot.campaign.progress import progress_line
from uvpilot.campaign.run_case import run_case
from uvpilot.campaign.summary import summarise_laws
from uvpilot.cli import main
from uvpilot.errors import MissionError
from uvpilot.loading.campaign import load_campaign
from uvpilot.loading.missions import load_mission
from uvpilot.models.faults import FaultSpec
from uvpilot.shipped import campaign_file, campaign_names, mission_file
from uvpilot.sitl.inprocess import run_mission
from uvpilot.vehicles.usv.campaign import USV_AXES

USV_SPEC = """\
mission: campaigns/usv-rudder
duration_s: 30
laws: [adaptive-ftc, los-heading]
faults:
  - kind: loe
    actuator: rudder
    value: [0.5, 0.9]
    start_s: [5, 15]
current:
  speed_mps: [0.0, 0.5]
  direction_deg: 30
"""


def _write(tmp_path: Path, text: str, name: str = "spec.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


# ------------------------------------------------------------------ spec errors

QUAD_HEAD = "mission: thesis/quad-4.2-scenario1a\nduration_s: 5\n"


@pytest.mark.parametrize("text, expected", [
    # an unknown fault kind, at its line
    ("mission: campaigns/usv-rudder\nlaws: [los-heading]\nfaults:\n  - kind: drift\n    actuator: rudder\n"
     "    start_s: 10\n",
     "spec.yaml:4: faults[0].kind: expected one of loe, bias, stuck, outage; got 'drift'"),
    # a loss of effectiveness over 100 %, at the list item's line
    ("mission: campaigns/usv-rudder\nlaws: [los-heading]\nfaults:\n  - kind: loe\n    actuator: rudder\n"
     "    value:\n      - 0.5\n      - 1.2\n    start_s: 10\n",
     "spec.yaml:8: faults[0].value[1]: expected a number >= 0 and <= 1, got 1.2"),
    # a rudder stuck beyond its +-30 deg limit (thesis-4.3: 0.523599 rad)
    ("mission: campaigns/usv-rudder\nlaws: [los-heading]\nfaults:\n  - kind: stuck\n    actuator: rudder\n"
     "    value: {from: 0, to: 0.6, count: 3}\n    start_s: 10\n",
     "spec.yaml:6: faults[0].value.to: expected a number >= -0.523599 and <= 0.523599, got 0.6"),
    # an empty grid
    ("mission: campaigns/usv-rudder\nlaws: [los-heading]\nfaults:\n  - kind: outage\n    actuator: rudder\n"
     "    start_s: []\n",
     "spec.yaml:6: faults[0].start_s: expected at least one of the start_s values, got an empty list"),
    ("mission: campaigns/usv-rudder\nlaws: []\n",
     "spec.yaml:2: laws: expected at least one of the control laws, got an empty list"),
    # a law the vehicle does not have
    ("mission: campaigns/usv-rudder\nlaws:\n  - los-heading\n  - quad-aftc\n",
     "spec.yaml:4: laws[1]: expected one of los-heading, adaptive-ftc, lpv-ftc"),
    (QUAD_HEAD + "laws: [quad-aftc, adaptive-ftc]\n",
     "spec.yaml:3: laws[1]: expected one of quad-baseline"),
    # an axis the vehicle does not have, a fault target of another kind
    (QUAD_HEAD + "laws: [quad-aftc]\ncurrent: {speed_mps: 0.2}\n",
     "spec.yaml:4: current: vehicle quadrotor has no sea current to vary"),
    (QUAD_HEAD + "laws: [quad-aftc]\nwaves: [null]\n",
     "spec.yaml:4: waves: vehicle quadrotor has no waves to vary"),
    (QUAD_HEAD + "laws: [quad-aftc]\nfaults:\n  - {kind: loe, actuator: rudder, value: 0.2, start_s: 1}\n",
     "spec.yaml:5: faults[0].actuator: unknown key 'actuator'; allowed keys: kind, motor"),
    # an onset at or after the run's end
    ("mission: campaigns/usv-rudder\nduration_s: 40\nlaws: [los-heading]\nfaults:\n"
     "  - {kind: outage, actuator: rudder, start_s: [10, 40]}\n",
     "spec.yaml:5: faults[0].start_s[1]: expected a number >= 0 and < 40, got 40"),
    # a random axis needs the spec's seed
    (QUAD_HEAD + "laws: [quad-aftc]\nfaults:\n  - {kind: outage, motor: front, start_s: {min: 1, max: 4}}\n",
     "spec.yaml:1: a random axis ({min, max}) needs sample: {count: N, seed: S}"),
    ("mission: no/such-mission\nlaws: [los-heading]\n",
     "spec.yaml:1: mission: no mission file"),
    ("mission: campaigns/usv-rudder\nlaws: [los-heading]\nfault: []\n",
     "spec.yaml:3: fault: unknown key 'fault' (did you mean 'faults'?)"),
])
def test_a_bad_spec_is_refused_at_its_line_and_nothing_runs(tmp_path, capsys, text, expected):
    spec = _write(tmp_path, text)
    with pytest.raises(MissionError) as err:
        load_campaign(spec)
    assert str(err.value).startswith(str(spec.parent / expected.split(":", 1)[0]) + ":" + expected.split(":", 1)[1])
    out = tmp_path / "out"
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1"]) == 2
    assert expected in capsys.readouterr().err
    assert not out.exists()  # nothing ran, nothing was written


def test_the_shipped_campaigns_load():
    assert set(campaign_names()) >= {"usv-rudder-faults", "quad-motor-loss"}
    usv = expand(load_campaign(campaign_file("usv-rudder-faults")))
    # (4 loss sizes x 4 onsets + 5 stuck angles x 4 onsets) x 3 currents x 2 laws
    assert len(usv) == (4 * 4 + 5 * 4) * 3 * 2
    assert {c.params["law"] for c in usv} == {"adaptive-ftc", "los-heading"}
    stuck = sorted({c.params["fault_value"] for c in usv if c.params["fault_kind"] == "stuck"})
    assert stuck == [-math.radians(20), -math.radians(10), 0.0, math.radians(10), math.radians(20)]
    quad = expand(load_campaign(campaign_file("quad-motor-loss")))
    assert len(quad) == 4 * 5 * 3 * 2  # motors x sizes x drawn onsets x laws
    # {from: 0, to: 0.4, count: 5} is spaced in decimal: 0.3 as written, not 0.4 * 3 / 4 = 0.30000000000000004
    assert sorted({c.params["fault_value"] for c in quad}) == [0.0, 0.1, 0.2, 0.3, 0.4]


# ------------------------------------------------------------------ the order of the cases

def test_the_cases_come_in_one_order_laws_innermost(tmp_path):
    spec = load_campaign(_write(tmp_path, USV_SPEC))
    cases = expand(spec)
    assert len(cases) == 2 * 2 * 2 * 2  # sizes x onsets x currents x laws
    key = [(c.params["fault_value"], c.params["fault_start_s"], c.params["current_speed_mps"], c.params["law"])
           for c in cases]
    assert key[:5] == [(0.5, 5.0, 0.0, "adaptive-ftc"), (0.5, 5.0, 0.0, "los-heading"),
                       (0.5, 5.0, 0.5, "adaptive-ftc"), (0.5, 5.0, 0.5, "los-heading"),
                       (0.5, 15.0, 0.0, "adaptive-ftc")]
    assert key[-1] == (0.9, 15.0, 0.5, "los-heading")
    assert [c.index for c in cases] == list(range(16))
    assert len({c.case_id for c in cases}) == 16
    assert [c.case_id for c in expand(load_campaign(_write(tmp_path, USV_SPEC, "again.yaml")))] == \
        [c.case_id for c in cases]  # the id is the parameters', not the file's
    assert cases[0].params["current_direction_deg"] == 30.0


def test_a_spaced_axis_in_degrees_is_spaced_in_degrees(tmp_path):
    spec = load_campaign(_write(tmp_path, "mission: campaigns/usv-rudder\nlaws: [los-heading]\n"
                                          "current: {speed_mps: 0.3, direction_deg: {from: 0, to: 90, count: 3}}\n"))
    cases = expand(spec)
    assert [c.settings.current_direction_rad for c in cases] == [0.0, math.radians(45), math.radians(90)]
    assert [c.params["current_direction_deg"] for c in cases] == [0.0, 45.0, 90.0]


def test_random_onsets_are_drawn_from_the_specs_seed_once_per_sample_for_every_law(tmp_path):
    spec = load_campaign(_write(tmp_path, QUAD_HEAD + "laws: [quad-aftc, quad-normal]\nfaults:\n"
                                "  - {kind: loe, motor: [front, rear], value: 0.25, start_s: {min: 1, max: 4}}\n"
                                "sample: {count: 2, seed: 7}\n"))
    cases = expand(spec)
    rng = np.random.default_rng(7)
    drawn = [float(rng.uniform(1.0, 4.0)) for _ in range(4)]  # front x 2 samples, rear x 2 samples
    assert [c.params["fault_start_s"] for c in cases] == [d for d in drawn for _ in range(2)]
    assert [(c.params["fault_target"], c.params["sample"]) for c in cases[::2]] == \
        [("front", 0), ("front", 1), ("rear", 0), ("rear", 1)]


# ------------------------------------------------------------------ what a case puts into the mission

def test_a_case_puts_its_fault_law_world_start_and_seed_into_the_mission_and_nothing_else(tmp_path):
    spec = load_campaign(_write(tmp_path, """\
mission: campaigns/usv-rudder
duration_s: 60
laws: [los-heading]
seeds: [3, 4]
base_disturbances: drop
faults:
  - {kind: bias, actuator: thrust, value: -1.5, start_s: 10, end_s: 30}
current: {speed_mps: 0.2, direction_deg: 90}
waves:
  - null
  - {gain: 1.0, omega0_rad_s: 0.8, zeta: 0.1, noise_std: 0.5, surge_n: 0.0, sway_n: 0.3, yaw_nm: 0.05}
start:
  - {north_m: 5, east_m: -2, heading_deg: 45, speed_mps: 0.5}
"""))
    cases = expand(spec)
    assert [(c.params["waves"], c.params["seed"]) for c in cases] == [(0, 3), (0, 4), (1, 3), (1, 4)]
    axes = USV_AXES
    calm, wavy = axes.apply(spec.mission, cases[0].settings), axes.apply(spec.mission, cases[3].settings)
    base = spec.mission
    for m in (calm, wavy):
        assert m.sim.faults == (FaultSpec("thrust", "bias", 10.0, 30.0, -1.5),)
        assert m.sim.duration_s == 60.0 and m.sim.disturbances == ()
        assert (m.sim.current.speed_mps, m.sim.current.direction_rad) == (0.2, math.radians(90))
        assert m.sim.current.kind == base.sim.current.kind
        assert (m.sim.start.north_m, m.sim.start.east_m, m.sim.start.heading_rad, m.sim.start.speed_mps) == \
            (5.0, -2.0, math.radians(45), 0.5)
        assert m.control.law == "los-heading" and m.waypoints == base.waypoints and m.guidance == base.guidance
    assert calm.sim.waves is None and calm.sim.seed == 3
    assert (wavy.sim.waves.noise_std, wavy.sim.waves.yaw_nm, wavy.sim.seed) == (0.5, 0.05, 4)
    assert base.sim.faults == () and base.sim.duration_s == 400.0  # the base is untouched


# ------------------------------------------------------------------ a case is the run it names

def test_a_case_is_the_direct_run_of_the_same_mission(tmp_path):
    spec = load_campaign(_write(tmp_path, USV_SPEC))
    cases = expand(spec)
    base = load_mission(mission_file("campaigns/usv-rudder"))
    for case in (cases[2], cases[3]):  # 50 % rudder loss at 5 s in a 0.5 m/s current, both laws
        row = run_case(spec.mission, case)
        sim = base.sim
        direct = replace(base, control=replace(base.control, law=case.params["law"]), sim=replace(
            sim, duration_s=30.0, current=replace(sim.current, speed_mps=0.5),
            faults=(FaultSpec("rudder", "loe", 5.0, value=0.5),)))
        s = run_mission(direct).summary
        assert row["error"] == ""
        assert (row["survived"], row["completed"]) == (True, s.completed)
        assert row["xtrack_rms_m"] == s.xtrack_rms_m and row["xtrack_max_m"] == s.xtrack_max_m
        assert row["saturated_s"] == s.rudder_saturated_s
        assert row["sim_time_s"] == s.sim_time_s == 29.98  # the last of 1,500 steps of 0.02 s starts then
    assert math.isfinite(run_case(spec.mission, cases[2])["fault_estimate_rms"])  # adaptive-ftc estimates f
    assert math.isnan(run_case(spec.mission, cases[3])["fault_estimate_rms"])  # los-heading estimates nothing


def test_the_rudder_fault_in_the_laws_units_is_the_moment_the_fault_takes():
    """(11) loe 0.5: the output is half the healthy position, so the additive yaw-moment fault of (159)
    is moment_per_unit * (0.5 u - u) = -0.5 * 1.62720 N m/rad * u."""
    mission = load_mission(mission_file("campaigns/usv-rudder"))
    sim = replace(mission.sim, faults=(FaultSpec("rudder", "loe", 0.0, value=0.5),))
    plant = mission.kind.plant(mission.kind.load_params(mission.vessel), sim)
    from uvpilot.models.signals import ActuatorCommand

    for _ in range(20):
        plant.step(ActuatorCommand(steering=0.8, throttle=0.3))
    u = plant.rudder.position
    assert u > 0.1
    assert USV_AXES.true_fault(plant, "rudder") == pytest.approx(-0.5 * 1.62720 * u, rel=1e-12)


@pytest.mark.filterwarnings("ignore:overflow encountered in cast:RuntimeWarning")  # the float32 of the case
def test_a_case_that_raises_is_an_error_row_and_the_others_fly(tmp_path):
    """A start 1e39 m up overflows the float32 altitude the autopilot reports (max 3.4e38): the
    pipeline refuses the non-finite position; that case is a row with the message."""
    spec = load_campaign(_write(tmp_path, QUAD_HEAD + "laws: [quad-baseline]\n"
                                "start:\n  - {up_m: 0}\n  - {up_m: 1.0e39}\n"))
    rows = [run_case(spec.mission, c) for c in expand(spec)]
    assert [r["start"] for r in rows] == [0, 1]
    assert rows[0]["error"] == "" and rows[0]["survived"]
    assert rows[1]["error"].startswith("ValueError: position_neu must be a finite (3,) vector")
    assert not rows[1]["survived"] and math.isnan(rows[1]["xtrack_rms_m"])


def test_a_quadrotor_case_crashing_is_not_survived(tmp_path):
    """Thesis 4.2.3 on our numbers: quad-normal loses the front motor entirely (outage at 1 s) and falls."""
    spec = load_campaign(_write(tmp_path, "mission: thesis/quad-4.2-scenario1a\nduration_s: 20\n"
                                "laws: [quad-normal]\nfaults:\n  - {kind: outage, motor: front, start_s: 2}\n"))
    (row,) = [run_case(spec.mission, c) for c in expand(spec)]
    assert row["error"] == ""
    assert row["survived"] is False and row["completed"] is False
    assert row["sim_time_s"] < 20.0  # the crash ended the run


# ------------------------------------------------------------------ resume, and another spec refused

def _journal(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "journal.jsonl").read_text().splitlines()]


def test_an_interrupted_campaign_resumes_with_the_rest_and_equals_a_fresh_run(tmp_path, capsys):
    spec = _write(tmp_path, USV_SPEC.replace("value: [0.5, 0.9]", "value: [0.5]").replace("[0.0, 0.5]", "[0.0]"))
    out, fresh = tmp_path / "out", tmp_path / "fresh"
    assert main(["campaign", str(spec), "--out", str(out), "--cases", "3", "--csv", "--workers", "1"]) == 0
    first = _journal(out)
    assert [r["case_index"] for r in first] == [0, 1, 2]
    capsys.readouterr()
    assert main(["campaign", str(spec), "--out", str(out), "--csv", "--workers", "2"]) == 0
    assert "4 cases (3 done before), 1 to run" in capsys.readouterr().err
    after = _journal(out)
    assert len(after) == 4 and after[:3] == first  # only the last case ran
    assert main(["campaign", str(spec), "--out", str(fresh), "--csv", "--workers", "1"]) == 0
    assert (out / "cases.csv").read_text() == (fresh / "cases.csv").read_text()
    assert (out / "summary.csv").read_text() == (fresh / "summary.csv").read_text()
    for png in ("survival.png", "xtrack.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    other = _write(tmp_path, USV_SPEC, "other.yaml")
    capsys.readouterr()
    assert main(["campaign", str(other), "--out", str(out), "--workers", "1"]) == 2
    assert "holds the results of another campaign" in capsys.readouterr().err
    assert len(_journal(out)) == 4


def test_ctrl_c_keeps_the_finished_cases_and_the_rerun_goes_on_to_a_fresh_runs_table(tmp_path):
    """A real SIGINT to the command's process group (what a terminal's Ctrl-C sends), once two cases are
    journalled: no new case starts, the ones in flight are kept, exit 130; the rerun runs only the rest."""
    import os
    import signal
    import subprocess
    import sys
    import time

    # on the reference engine: a compiled case takes some 20 ms, so all 16 could be done before the signal
    base = mission_file("campaigns/usv-rudder").read_text(encoding="utf-8")
    _write(tmp_path, base.rstrip("\n") + "\n  engine: reference\n", "base.yaml")
    spec = _write(tmp_path, USV_SPEC.replace("campaigns/usv-rudder", "base.yaml"))  # 16 cases
    out, fresh = tmp_path / "out", tmp_path / "fresh"
    journal = out / "journal.jsonl"
    # SIGINT back to its default in the child (a shell's background job would ignore it)
    launcher = "import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); os.execv(sys.argv[1], sys.argv[1:])"
    proc = subprocess.Popen([sys.executable, "-c", launcher, sys.executable, "-m", "uvpilot.cli", "campaign",
                             str(spec), "--out", str(out), "--workers", "2", "--csv"], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 240.0
        while not (journal.exists() and len(journal.read_text().splitlines()) >= 2):
            assert proc.poll() is None and time.monotonic() < deadline, "the campaign journalled no two cases"
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err
    kept = _journal(out)
    assert 2 <= len(kept) < 16 and f"interrupted with {len(kept)} of 16 cases done" in err
    assert main(["campaign", str(spec), "--out", str(out), "--csv", "--workers", "2"]) == 0
    assert len(_journal(out)) == 16 and _journal(out)[:len(kept)] == kept
    assert main(["campaign", str(spec), "--out", str(fresh), "--csv", "--workers", "2"]) == 0
    assert (out / "cases.csv").read_text() == (fresh / "cases.csv").read_text()


def test_a_journal_line_cut_short_by_a_stop_is_run_again_and_a_broken_one_inside_is_an_error(tmp_path):
    from uvpilot.loading.campaign import read_journal

    p = tmp_path / "journal.jsonl"
    p.write_text('{"case_id": "a", "x": 1}\n{"case_id": "b", "x": NaN}\n{"case_id": "c", "x', encoding="utf-8")
    rows = read_journal(p)
    assert list(rows) == ["a", "b"] and math.isnan(rows["b"]["x"])
    p.write_text('{"case_id": "a"}\n{"case_id": \n{"case_id": "c"}\n', encoding="utf-8")
    with pytest.raises(MissionError, match=r"journal.jsonl:2: a journal row is not JSON"):
        read_journal(p)


def test_the_cases_table_is_parquet_by_default(tmp_path):
    import pyarrow.parquet as pq

    spec = _write(tmp_path, USV_SPEC)
    out = tmp_path / "out"
    assert main(["campaign", str(spec), "--out", str(out), "--cases", "2", "--workers", "1"]) == 0
    table = pq.read_table(out / "cases.parquet").to_pylist()
    assert [r["law"] for r in table] == ["adaptive-ftc", "los-heading"]
    assert json.dumps(table) == json.dumps([{k: r[k] for k in table[0]} for r in _journal(out)])  # NaN too


# ------------------------------------------------------------------ progress and summary arithmetic

def test_the_progress_line_says_the_rate_of_the_cases_run_now_and_the_time_left():
    # 10 of 40 done, 4 of them by an earlier run: 6 in 3 s is 2 cases/s, 30 left is 15 s
    line = progress_line(10, 40, 3.0, skipped=4)
    assert line == "[" + "#" * 7 + "." * 23 + "] 10/40 cases, 2.00 cases/s, 0:15 left"
    assert progress_line(0, 5, 0.0).endswith("0/5 cases, ? cases/s, ? left")


def test_the_summary_counts_per_law_and_leaves_error_rows_out_of_the_fractions():
    def row(law, survived, completed, x, error=""):
        return {"law": law, "error": error, "fault_kind": "loe", "survived": survived, "completed": completed,
                "xtrack_rms_m": x, "xtrack_max_m": 2 * x, "saturated_s": 1.0, "rate_limited_s": math.nan,
                "fault_estimate_rms": math.nan, "detects": False, "detected": False, "false_alarm": False,
                "time_to_detect_s": math.nan}

    rows = [row("a", True, True, 1.0), row("a", True, False, 3.0), row("a", False, False, math.nan, "boom"),
            row("b", False, False, 5.0)]
    a, b = summarise_laws(rows)
    assert (a["law"], a["cases"], a["errors"], a["survived"], a["completed"]) == ("a", 3, 1, 1.0, 0.5)
    assert a["xtrack_rms_median_m"] == 2.0 and a["xtrack_max_m"] == 6.0
    assert math.isnan(a["detected"])  # a law without detection flags
    assert (b["survived"], b["completed"], b["cases"]) == (0.0, 0.0, 1)


def test_the_motor_bank_says_the_thrust_a_loss_takes():
    """loe 0.25 from 0 s on the front motor: its output is 0.75 of its healthy (lagged) thrust, so the
    lost thrust is a quarter of the healthy thrust and 0 on the other motors."""
    from uvpilot.models.quadrotor import MotorBank

    mission = load_mission(mission_file("thesis/quad-4.2-scenario1a"))
    q = mission.kind.load_params(mission.airframe)
    bank = MotorBank(q, {"front": [FaultSpec("thrust", "loe", 0.0, value=0.25)]})
    healthy = MotorBank(q)
    for k in range(5):
        bank.step(np.full(4, q.hover_pwm), k * 0.01, 0.01)
        healthy.step(np.full(4, q.hover_pwm), k * 0.01, 0.01)
    lost = bank.lost_thrust_n
    assert lost[0] == pytest.approx(0.25 * healthy.thrust_n[0], rel=1e-12)
    assert list(lost[1:]) == [0.0, 0.0, 0.0]


ENGINES_SPEC = """\
mission: campaigns/usv-rudder
duration_s: 60
laws: [adaptive-ftc, los-heading]
faults:
  - kind: loe
    actuator: rudder
    value: [0.9]
    start_s: [10]
  - kind: stuck
    actuator: rudder
    value: [0.3490658503988659]
    start_s: [10]
start:
  - {north_m: 0}
  - {north_m: 1.0e39}
"""


@pytest.mark.filterwarnings("ignore:overflow encountered in cast:RuntimeWarning")  # the float32 of the far start
def test_both_engines_give_the_same_rows_and_the_compiled_one_reads_no_step(tmp_path, monkeypatch):
    """The rudder campaign on the compiled engine (the lpv-178 plant and both laws as kernels, one call per
    case, the probe's readings as columns) gives the reference engine's rows (1e-9), error rows included:
    a start 1e39 m north is no finite float32 position, which the follower refuses on both. A rudder stuck
    at 20 deg is 0.57 N m of yaw moment, 67 % of the 0.85 N m authority: adaptive-ftc detects it, after the
    onset."""
    from uvpilot.campaign.metrics import CaseProbe

    spec = load_campaign(_write(tmp_path, ENGINES_SPEC))
    cases = expand(spec)
    reference = replace(spec.mission, sim=replace(spec.mission.sim, engine="reference"))
    ref_rows = [run_case(reference, c) for c in cases]

    def no_step(*args):
        raise AssertionError("the compiled engine called the per-step observer")

    monkeypatch.setattr(CaseProbe, "__call__", no_step)
    com_rows = [run_case(spec.mission, c) for c in cases]
    assert len(ref_rows) == len(com_rows) == 8
    for a, b in zip(ref_rows, com_rows):
        assert list(a) == list(b)
        for key, value in a.items():
            if isinstance(value, float) and math.isnan(value):
                assert math.isnan(b[key]), key
            elif isinstance(value, float):
                assert b[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
            else:
                assert b[key] == value, key
    errors = [r for r in com_rows if r["error"]]
    assert len(errors) == 4 and all("start_ne must be a finite" in r["error"] for r in errors)
    stuck_aftc = next(r for r in com_rows if r["fault_kind"] == "stuck" and r["law"] == "adaptive-ftc"
                      and not r["error"])
    assert stuck_aftc["detects"] and stuck_aftc["detected"] and not stuck_aftc["false_alarm"]
    assert 10.0 < stuck_aftc["detect_t_s"] < 15.0 and stuck_aftc["time_to_detect_s"] > 1.0  # held 1 s at least
    assert all(r["rate_limited_s"] > 0 for r in com_rows if not r["error"])  # the rate limit was met
