"""Deploying: the systemd unit, the companion-board config, the Docker image's layout and its health check."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import Stack
from uvpilot.cli import main
from uvpilot.service.healthcheck import main as healthcheck_main

ROOT = Path(__file__).resolve().parents[1]
UNIT = ROOT / "deploy/uvpilot.service"
COMPANION = ROOT / "config/examples/companion-board.yaml"


def _unit_entries() -> dict[str, list[str]]:
    """``Key -> [values]`` of the unit (a key may repeat: DeviceAllow)."""
    out: dict[str, list[str]] = {}
    for line in UNIT.read_text().splitlines():
        if line and not line.startswith(("#", "[")):
            key, _, value = line.partition("=")
            out.setdefault(key, []).append(value)
    return out


def test_the_unit_is_a_notify_service_with_a_watchdog_its_directories_and_its_own_user() -> None:
    e = _unit_entries()
    one = {k: v[-1] for k, v in e.items()}
    assert one["Type"] == "notify" and one["NotifyAccess"] == "main"
    assert one["Restart"] == "on-failure"
    # the daemon kicks every WatchdogSec/2 plus a loop period (uvpilot.service.sd_notify): 2.5 s + 50 ms < 5 s
    assert float(one["WatchdogSec"]) == 5
    assert (one["StateDirectory"], one["CacheDirectory"], one["LogsDirectory"]) == ("uvpilot",) * 3
    assert one["User"] == "uvpilot" and one["NoNewPrivileges"] == "yes" and one["ProtectSystem"] == "strict"
    assert one["CapabilityBoundingSet"] == ""
    # relative log / state dirs and the design cache land in the unit's directories
    assert set(one["Environment"].split()) >= {"XDG_STATE_HOME=/var/lib", "XDG_CACHE_HOME=/var/cache"}
    start, pre = one["ExecStart"].split(), one["ExecStartPre"].split()
    assert start[1:] == ["run", "--config", "/etc/uvpilot/companion-board.yaml"]
    assert pre == start + ["--check-config"]
    assert e["DeviceAllow"] == ["char-ttyS rw", "char-ttyAMA rw", "char-ttyUSB rw", "char-ttyACM rw"]


def test_systemd_accepts_the_unit(tmp_path: Path) -> None:
    tool = shutil.which("systemd-analyze")
    if tool is None:
        pytest.skip("systemd-analyze is not installed here: the unit's syntax is not checked by systemd")
    # as installed by this environment's uvpilot: systemd checks that the Exec paths are executables
    uvpilot = Path(sys.executable).with_name("uvpilot")
    assert uvpilot.exists()
    unit = tmp_path / "uvpilot.service"
    unit.write_text(UNIT.read_text().replace("/usr/local/bin/uvpilot", str(uvpilot)))
    res = subprocess.run([tool, "verify", str(unit)], capture_output=True, text=True, timeout=60)
    ours = [ln for ln in (res.stdout + res.stderr).splitlines() if "uvpilot" in ln]
    assert res.returncode == 0 and not ours, res.stdout + res.stderr  # an unknown key is only a warning: none


def test_the_companion_board_config_checks(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "--config", str(COMPANION), "--check-config"]) == 0
    line = capsys.readouterr().out
    assert "autopilot ardupilot-rover on /dev/ttyAMA0,921600" in line
    assert "ground stations udpout:192.168.1.10:14550" in line and "real time at 20 Hz" in line
    assert "logs /var/log/uvpilot (each file rotated past 50000000 bytes, 4 parts kept)" in line


def test_the_image_runs_as_its_user_with_every_written_directory_its_own() -> None:
    text = (ROOT / "Dockerfile").read_text()
    final = text[text.rindex("\nFROM "):]
    assert re.search(r"^USER uvpilot$", final, re.M)
    owned = re.search(r"chown uvpilot:uvpilot ([^\n]+)", final)
    assert owned is not None
    env = dict(kv.split("=", 1) for line in re.findall(r"^ENV (.+)$", final, re.M) for kv in line.split())
    # uvpilot.loading.dirs: $XDG_STATE_HOME/uvpilot; synthesis_cache: $XDG_CACHE_HOME/uvpilot/synthesis
    writes = {f"{env['XDG_STATE_HOME']}/uvpilot", f"{env['XDG_CACHE_HOME']}/uvpilot", env["HOME"]}
    assert writes <= set(owned.group(1).split()), (writes, owned.group(1))
    assert re.search(r"^HEALTHCHECK .*\n\s+CMD \[\"python\", \"-m\", \"uvpilot.service.healthcheck\"\]", final, re.M)
    # the check hears the daemon's kicks: it notifies, with a watchdog, at a path the check can bind
    assert env["NOTIFY_SOCKET"].startswith("/tmp/") and int(env["WATCHDOG_USEC"]) > 0


def test_no_kick_is_unhealthy_and_says_why(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sock = tmp_path / "notify.sock"
    assert healthcheck_main(["--socket", str(sock), "--timeout-s", "0.3"]) == 1
    assert capsys.readouterr().out.startswith("unhealthy: no watchdog kick in 0.3 s")
    assert not sock.exists()  # the check's socket leaves with it
    assert healthcheck_main([], environ={}) == 1
    assert "give the daemon's NOTIFY_SOCKET" in capsys.readouterr().out


@pytest.mark.slow
def test_the_health_check_hears_a_running_loop_and_not_a_stalled_one(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    sock = tmp_path / "notify.sock"
    env = {"NOTIFY_SOCKET": str(sock), "WATCHDOG_USEC": "2000000"}  # as the image sets them, shorter
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    monkeypatch.delenv("WATCHDOG_PID", raising=False)
    stack = Stack(tmp_path, ROOT / "missions/lake-survey.yaml", lockstep=True)
    try:
        stack.start()
        rc = 1
        deadline = time.monotonic() + 60.0  # a bound for a daemon that never comes up; each check ends by itself
        while rc != 0 and time.monotonic() < deadline:  # until the daemon runs and the SITL talks
            rc = healthcheck_main([], environ=env)
        out = capsys.readouterr().out
        assert rc == 0 and out.splitlines()[-1].startswith("healthy: GNC loops running (sys1:"), out + stack.logs()
        stack.suspend_sitl()  # in lockstep the loop runs on the SITL's messages: a stalled loop
        # a kick from passes made just before the stop may still come once; after it, none
        rcs = [healthcheck_main([], environ=env) for _ in range(2)]
        assert rcs[-1] == 1, capsys.readouterr().out + stack.logs()
        assert "unhealthy: no watchdog kick in 2 s" in capsys.readouterr().out
    finally:
        stack.stop()
