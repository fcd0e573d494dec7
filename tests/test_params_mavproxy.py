"""MAVProxy (the real mavproxy.py) fetches, shows, sets, saves and loads back the daemon's parameters.

MAVProxy is driven on its stdin as a person types at its prompt (tests/test_interop_mavproxy.py);
what it did is checked again with a plain pymavlink read. MAVProxy first tries MAVLink FTP for the
parameter download (``param_ftp``); the daemon serves no files and NAKs the request at once
(uvpilot/mavlink/ftp_refusal.py), so MAVProxy falls back to PARAM_REQUEST_LIST, as it does with a
firmware without FTP, without waiting out its ten FTP retries.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from conftest import wait_vehicle_ready, write_global_mission
from test_interop_mavproxy import MAVPROXY, _MavProxy
from test_params_mavlink import Gcs, _table

pytestmark = [pytest.mark.slow, pytest.mark.timeout(150),
              pytest.mark.skipif(not MAVPROXY.exists(), reason="MAVProxy is not installed")]


def _value(port: int, name: str) -> float:
    gcs = Gcs(port)
    try:
        for _ in range(3):
            gcs.read(name)
            m = gcs.value_of(name, 2.0)
            if m is not None:
                return float(m.param_value)
    finally:
        gcs.close()
    raise AssertionError(f"no PARAM_VALUE for {name}")


def test_mavproxy_param_fetch_show_set_save_and_load(make_stack, tmp_path: Path) -> None:
    mission, _ = write_global_mission(tmp_path, [(30.0, 0.0)])
    stack = make_stack(mission, lockstep=False, state_dir=tmp_path / "state")
    assert wait_vehicle_ready(stack.gcs_port), stack.logs()
    table, values = _table(stack)
    mp = _MavProxy(f"udpout:127.0.0.1:{stack.gcs_port}", tmp_path)
    try:
        assert mp.expect(r"online system 1", 20.0), mp.output() + stack.logs()
        mp.send("param fetch")
        got = mp.expect(r"Received (\d+) parameters", 40.0)
        assert got is not None and int(got.group(1)) == len(table), mp.output()
        mp.send("param show ALOS_K_O")
        assert mp.expect(r"ALOS_K_O\s+100\.0", 5.0), mp.output()
        mp.send("param show FS_ACT_MAX_FAULT")  # the 16-character name
        assert mp.expect(r"FS_ACT_MAX_FAULT\s+0\.899999976", 5.0), mp.output()  # 0.9 as float32

        mp.send("param set ALOS_K_O 50")
        mp.send("param set FS_NAV_ACTION 1")  # an INT32 enum: MAVProxy sends it as a float
        mp.send("param set LA_MIN_M 9")  # above max_m 6: refused, unchanged
        assert mp.expect(r"param: LA_MIN_M: lookahead needs 0 < min_m <= max_", 5.0), mp.output()
        mp.send("param show ALOS_K_O")
        assert mp.expect(r"ALOS_K_O\s+50\.0", 5.0), mp.output()
        assert _value(stack.gcs_port, "ALOS_K_O") == 50.0
        assert _value(stack.gcs_port, "FS_NAV_ACTION") == 1.0
        assert _value(stack.gcs_port, "LA_MIN_M") == 2.0

        saved = tmp_path / "uvpilot.parm"
        mp.send(f"param save {saved}")
        n = mp.expect(r"Saved (\d+) parameters to", 5.0)
        assert n is not None and int(n.group(1)) == len(table), mp.output()
        lines = dict(line.split() for line in saved.read_text().splitlines())
        assert float(lines["ALOS_K_O"]) == 50.0 and float(lines["FS_NAV_ACTION"]) == 1.0
        assert set(lines) == set(values)

        # the saved file, edited and loaded back: only what differs is sent
        edited = tmp_path / "edited.parm"
        text = saved.read_text()
        text = re.sub(r"^ALOS_KAPPA\s+\S+", "ALOS_KAPPA       3.000000", text, flags=re.M)
        text = re.sub(r"^FS_NAV_ACTION\s+\S+", "FS_NAV_ACTION    2.000000", text, flags=re.M)
        edited.write_text(text)
        mp.send(f"param load {edited}")
        loaded = mp.expect(r"Loaded (\d+) parameters from .*\(changed (\d+)\)", 15.0)
        assert loaded is not None and int(loaded.group(1)) == len(table) and int(loaded.group(2)) == 2, mp.output()
        assert _value(stack.gcs_port, "ALOS_KAPPA") == 3.0
        assert _value(stack.gcs_port, "FS_NAV_ACTION") == 2.0
        assert _value(stack.gcs_port, "ALOS_K_O") == 50.0
        # and the unchanged file loads back as a no-op: every value already holds, fixed ones included
        mp.send(f"param load {edited}")
        again = mp.expect(r"Loaded (\d+) parameters from .*\(changed (\d+)\)", 15.0)
        assert again is not None and int(again.group(2)) == 0, mp.output()
    finally:
        mp.stop()
    # nothing but the LA_MIN_M 9 was refused (MAVProxy may send that set again, up to its retries, while the
    # loads run): the loads refused nothing, fixed parameters included
    refusals = [ln for ln in (tmp_path / "daemon.log").read_text().splitlines() if "param:" in ln]
    assert refusals and all("param: LA_MIN_M: lookahead needs 0 < min_m <= max_m" in ln for ln in refusals), \
        stack.logs()
