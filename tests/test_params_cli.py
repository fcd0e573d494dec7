"""``uvpilot params dump|load`` against a running daemon, and the parameter files they read and write."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT, wait_vehicle_ready, write_global_mission
from test_params_mavlink import Gcs, _table
from uvpilot.errors import MissionError
from uvpilot.loading.param_files import mavproxy_text, parse_param_text, qgc_text


def _uvpilot(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "uvpilot.cli", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=60)


# ---------------------------------------------------------------- the files, without a vehicle

def test_both_formats_are_detected_and_read_back_exactly() -> None:
    values = {"ALOS_K_O": 100.0, "FS_ACT_MAX_FAULT": 0.8999999761581421, "GUID_LAW": 2.0}
    text = mavproxy_text(values, frozenset({"GUID_LAW"}))
    assert text.splitlines()[1] == "FS_ACT_MAX_FAULT 0.9"  # the shortest text of the float32
    assert parse_param_text(text, "a.parm") == ("mavproxy", {"ALOS_K_O": 100.0, "FS_ACT_MAX_FAULT": 0.9,
                                                             "GUID_LAW": 2.0})
    q = qgc_text(values, {"ALOS_K_O": 9, "FS_ACT_MAX_FAULT": 9, "GUID_LAW": 6}, 1, 1)
    assert "1\t1\tGUID_LAW\t2\t6" in q
    assert parse_param_text(q, "a.params") == ("qgc", {"ALOS_K_O": 100.0, "FS_ACT_MAX_FAULT": 0.9, "GUID_LAW": 2.0})
    assert parse_param_text("A 1, # c\nB,2\n", "x")[1] == {"A": 1.0, "B": 2.0}  # commas, comments


@pytest.mark.parametrize("text, where", [
    ("ALOS_K_O 1 2\n", "x.parm:1: expected NAME VALUE, got 3 fields"),
    ("ALOS_K_O fast\n", "x.parm:1: expected a number, got 'fast'"),
    ("# x\nALOS_K_O nan\n", "x.parm:2: expected a finite number, got 'nan'"),
    ("A_NAME_OF_SEVENTEEN 1\n", "x.parm:1: expected a parameter name of 1 to 16 characters"),
    ("A 1\nA 2\n", "x.parm:2: parameter A is given twice"),
    ("1\t1\tA\t1\t9\n1\t1\tB\t2\n", "x.parm:2: expected sysid, compid, name, value, type"),
])
def test_a_bad_file_names_its_line(text: str, where: str) -> None:
    with pytest.raises(MissionError) as e:
        parse_param_text(text, "x.parm")
    assert str(e.value).startswith(where)


# ---------------------------------------------------------------- against a daemon

@pytest.mark.slow
@pytest.mark.timeout(120)
def test_dump_then_load_an_edited_file_against_a_running_daemon(make_stack, tmp_path: Path) -> None:
    mission, _ = write_global_mission(tmp_path, [(30.0, 0.0)])
    stack = make_stack(mission, lockstep=False, state_dir=tmp_path / "state")
    assert wait_vehicle_ready(stack.gcs_port), stack.logs()
    table, values = _table(stack)
    parm, qgc = tmp_path / "boat.parm", tmp_path / "boat.params"
    r = _uvpilot("params", "dump", str(parm), "--connect", stack.gcs_url)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"saved {len(table)} parameters of system 1 to {parm} (mavproxy)" in r.stdout
    assert parse_param_text(parm.read_text(), str(parm))[1] == pytest.approx(values, rel=1e-6)
    r = _uvpilot("params", "dump", str(qgc), "--connect", stack.gcs_url)
    assert r.returncode == 0 and "(qgc)" in r.stdout, r.stdout + r.stderr
    assert "1\t1\tGUID_LAW\t2\t6" in qgc.read_text()

    # QGC's file, two values edited (one out of range): one changes, one is refused with its reason
    text = qgc.read_text().replace("\tALOS_K_O\t100\t", "\tALOS_K_O\t40\t").replace("\tLA_MAX_M\t6\t", "\tLA_MAX_M\t1\t")
    qgc.write_text(text)
    r = _uvpilot("params", "load", str(qgc), "--connect", stack.gcs_url)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "ALOS_K_O: 100 -> 40" in r.stdout
    assert "LA_MAX_M: refused, still 6: param: LA_MAX_M: lookahead needs 0 < min_m <= max_m: unchanged" in r.stdout
    assert f"loaded {len(table)} parameters from {qgc} (qgc): 1 changed, 1 refused or unknown" in r.stdout
    gcs = Gcs(stack.gcs_port)
    try:
        gcs.read("ALOS_K_O")
        assert gcs.value_of("ALOS_K_O").param_value == 40.0
    finally:
        gcs.close()
    # the first dump loaded back: every value as it was, nothing refused
    r = _uvpilot("params", "load", str(parm), "--connect", stack.gcs_url)
    assert r.returncode == 0 and "ALOS_K_O: 40 -> 100" in r.stdout and "1 changed, 0 refused" in r.stdout, r.stdout
    bad = tmp_path / "bad.parm"
    bad.write_text("ALOS_K_O\n")
    r = _uvpilot("params", "load", str(bad), "--connect", stack.gcs_url)
    assert r.returncode == 2 and f"{bad}:1: expected NAME VALUE, got 1 fields" in r.stderr
