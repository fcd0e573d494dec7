"""``uvpilot run --check-config``: what a start would load, checked and reported; no socket, no file written."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest

from conftest import config_text
from uvpilot.cli import main
from uvpilot.loading.formation_member import load_vehicle_config
from uvpilot.loading.missions import load_mission
from uvpilot.mavlink.mission_items import mission_to_items
from conftest import free_udp_ports
from uvpilot.service.mission_store import MissionStore
from uvpilot.service.param_store import ParamStore

ROOT = Path(__file__).resolve().parents[1]


def _snapshot(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def _config(tmp_path: Path, name: str = "service.yaml", state: str = "state", system_id: int = 1) -> tuple[Path, int]:
    ap, gcs = free_udp_ports(2)
    path = tmp_path / name
    path.write_text(config_text(ap_port=ap, gcs_port=gcs, log_dir=tmp_path / "logs", lockstep=False,
                                state_dir=tmp_path / state) + f"system_id: {system_id}\n")
    return path, ap


def test_reports_the_stored_mission_and_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg, ap_port = _config(tmp_path)
    items = mission_to_items(load_mission(ROOT / "missions/lake-survey.yaml"))  # item 0 home: ArduPilot's way
    MissionStore.for_config(load_vehicle_config(cfg)).save(tuple(items), 3)
    before = _snapshot(tmp_path)
    # the autopilot's port is taken: a check that bound it would fail
    taken = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    taken.bind(("127.0.0.1", ap_port))
    try:
        assert main(["run", "--config", str(cfg), "--check-config"]) == 0
    finally:
        taken.close()
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 1, out
    line = out[0]
    assert line.startswith(f"{cfg}: ok: sys1 usv (thesis-3.1)")
    assert f"autopilot sitl on udpin:127.0.0.1:{ap_port}" in line and "real time at 50 Hz" in line
    assert f"restores the {len(items)}-item mission saved " in line and " for usv sysid 1 (current 3), in HOLD" in line
    assert "designs: nothing to solve" in line  # ALOS with the heading loop: no LMI design
    assert _snapshot(tmp_path) == before  # no log directory, no moved store, nothing new
    assert not (tmp_path / "logs").exists()


def test_a_stored_mission_the_daemon_would_set_aside_is_reported_and_left_in_place(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg, _ = _config(tmp_path)
    store = MissionStore.for_config(load_vehicle_config(cfg))
    store.directory.mkdir(parents=True)
    store.path.write_text('{"version": 2, "items": [')  # cut short, as by a disk fault
    assert main(["run", "--config", str(cfg), "--check-config"]) == 0
    line = capsys.readouterr().out
    assert f"state {tmp_path / 'state'}: stored mission would be set aside: {store.path}: unreadable" in line
    assert store.path.read_text() == '{"version": 2, "items": ['
    assert sorted(p.name for p in store.directory.iterdir()) == [store.path.name]


def test_one_line_per_vehicle_and_clashes_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a, _ = _config(tmp_path, "a.yaml")
    b, _ = _config(tmp_path, "b.yaml", state="state-b", system_id=2)
    assert main(["run", "--config", str(a), "--config", str(b), "--check-config"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split(": ok: ")[0] for ln in lines] == [str(a), str(b)]
    assert lines[1].split(": ok: ")[1].startswith("sys2 usv")
    # the same file twice: one system id, one port, one state directory for two vehicles
    assert main(["run", "--config", str(a), "--config", str(a), "--check-config"]) == 2
    assert "system" in capsys.readouterr().err


@pytest.mark.parametrize("edit,expected", [
    (("vessel: thesis-3.1", "vessel: thesis-9.9"), ":3: vessel:"),
    (("speed_mps: 1.5", "speed_mps: fast"), ":7: speed_mps: expected a number"),
    (('heartbeat_timeout_s: 5}', 'heartbeat_timeout_s: 5, signing_key_file: nokey.bin}'),
     ":5: gcs.signing_key_file:"),
])
def test_errors_name_file_and_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                              edit: tuple[str, str], expected: str) -> None:
    cfg, _ = _config(tmp_path)
    text = cfg.read_text()
    assert edit[0] in text
    cfg.write_text(text.replace(edit[0], edit[1]))
    assert main(["run", "--config", str(cfg), "--check-config"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert f"{cfg}{expected}" in captured.err, captured.err


def test_an_lmi_design_not_cached_is_named_not_solved(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    cache = tmp_path / "xdg-cache"
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache))
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "xdg-state"))
    assert main(["run", "--config", "quad-sitl", "--check-config"]) == 0
    line = capsys.readouterr().out
    assert "designs: tracking design " in line and f" is not cached in {cache / 'uvpilot' / 'synthesis'}" in line
    assert not cache.exists() and not (tmp_path / "xdg-state").exists()


def test_a_cached_design_is_reported_as_nothing_to_solve(quad_synthesis_dir: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    # the session's cache, where tests/warm_quad_cache.py solved the shipped quadrotor's designs
    assert main(["run", "--config", "quad-sitl", "--check-config"]) == 0
    line = capsys.readouterr().out
    assert f"designs: nothing to solve (every design the law needs is cached in {quad_synthesis_dir}" in line


def test_stored_parameters_are_restored_as_a_start_would_and_left_in_place(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg, _ = _config(tmp_path)
    ParamStore(tmp_path / "state").save({"ALOS_K_O": 50.0})  # a ground station's PARAM_SET, kept
    before = _snapshot(tmp_path)
    assert main(["run", "--config", str(cfg), "--check-config"]) == 0
    line = capsys.readouterr().out
    assert f"restored 1 parameter from {tmp_path / 'state' / 'params.json'}: ALOS_K_O=50" in line
    assert _snapshot(tmp_path) == before
