"""Size-based rotation of the daemon's tlogs, GNC CSV and text log (log.max_bytes, log.keep)."""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from conftest import Stack
from uvpilot.config import LogRotation
from uvpilot.errors import ConfigError
from uvpilot.loading.formation_member import load_vehicle_config
from uvpilot.service.gnc_log import GncCsvLog
from uvpilot.service.log_rotation import RotatingTlogWriter, part_path, rotating_text_handler, shift_parts
from uvpilot.sitl.trace import TRACE_COLUMNS

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def make_stack_config(tmp_path: Path) -> Iterator[Callable[[Path, Callable[[str], str]], Stack]]:
    """A lockstep daemon + SITL whose service config is edited by ``edit`` before they start."""
    stacks: list[Stack] = []

    def make(mission: Path, edit: Callable[[str], str]) -> Stack:
        s = Stack(tmp_path, mission, lockstep=True, path="hermite")  # the guidance alos-scenario1 flies
        s.config.write_text(edit(s.config.read_text()))
        stacks.append(s)
        return s.start()

    yield make
    for s in stacks:
        s.stop()


def _heartbeat() -> bytes:
    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    msg = mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_SURFACE_BOAT, mavlink2.MAV_AUTOPILOT_GENERIC, 0, 0, 0, 3)
    return bytes(msg.pack(mav))


def test_parts_are_named_before_the_suffix_and_the_oldest_beyond_keep_goes(tmp_path: Path) -> None:
    live = tmp_path / "run-gcs.tlog"
    assert part_path(live, 2) == tmp_path / "run-gcs.2.tlog"
    for k in range(5):  # five rotations of a file holding its generation number
        live.write_text(str(k))
        shift_parts(live, keep=3)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run-gcs.1.tlog", "run-gcs.2.tlog", "run-gcs.3.tlog"]
    assert [part_path(live, i).read_text() for i in (1, 2, 3)] == ["4", "3", "2"]


def test_a_tlog_rotates_between_whole_records_and_every_part_reads(tmp_path: Path) -> None:
    packet = _heartbeat()
    assert len(packet) == 21  # MAVLink 2: 10 header + 9 payload + 2 checksum bytes
    record = 8 + len(packet)  # each tlog record: 8-byte time stamp, then the packet
    rot = LogRotation(max_bytes=1000, keep=2)
    per_part = rot.max_bytes // record  # 34 records (986 bytes); a 35th would make 1015 > 1000
    assert per_part == 34
    live = tmp_path / "x-autopilot.tlog"
    w = RotatingTlogWriter(live, rot)
    for k in range(150):
        w.write(packet, t_usec=1_000_000 + k)
    w.close()
    # 150 = 4 * 34 + 14: four rotations; keep 2 holds the last two full parts and the live file
    assert w.rotations == 4
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x-autopilot.1.tlog", "x-autopilot.2.tlog",
                                                          "x-autopilot.tlog"]
    sizes = [part_path(live, 2).stat().st_size, part_path(live, 1).stat().st_size, live.stat().st_size]
    assert sizes == [per_part * record, per_part * record, 14 * record]
    stamps: list[int] = []
    for f in (part_path(live, 2), part_path(live, 1), live):
        log = mavutil.mavlink_connection(str(f), dialect="common")
        while (m := log.recv_match(type="HEARTBEAT")) is not None:
            stamps.append(round(m._timestamp * 1e6))
        log.close()
    assert stamps == [1_000_000 + k for k in range(150 - 14 - 2 * per_part, 150)]  # records 82..149, in order


def test_a_csv_rotates_between_rows_and_each_part_has_the_header(tmp_path: Path) -> None:
    names = [n for n, _ in TRACE_COLUMNS]
    header_bytes = len(",".join(names)) + 2  # csv ends each line with CR LF
    row_bytes = len("100.0") + len("2.5") + (len(names) - 1) + 2  # t_s 100.0..399.0, north_m 2.5, the rest empty
    rot = LogRotation(max_bytes=header_bytes + 50 * row_bytes + row_bytes // 2, keep=3)  # 50 rows fit, not 51
    live = tmp_path / "x-gnc.csv"
    log = GncCsvLog(live, rotation=rot)
    for k in range(100, 400):
        log.write({"t_s": float(k), "north_m": 2.5}, now_s=float(k))
    log.close()
    assert log.rotations == 5  # 300 rows: six parts of 50
    parts = [part_path(live, i) for i in (3, 2, 1)] + [live]
    assert all(p.exists() for p in parts) and not part_path(live, 4).exists()  # keep 3: two parts deleted
    assert [p.stat().st_size for p in parts] == [header_bytes + 50 * row_bytes] * 4
    rows: list[float] = []
    for p in parts:
        lines = p.read_text().splitlines()
        assert lines[0] == ",".join(names)  # every part reads on its own
        rows += [float(ln.split(",")[0]) for ln in lines[1:]]
    assert rows == [float(k) for k in range(200, 400)]  # in order, none lost between the parts kept


def test_the_text_log_rotates_into_the_same_part_names(tmp_path: Path) -> None:
    logger = logging.getLogger("uvpilot.test.rotation")
    logger.setLevel(logging.INFO)
    logger.propagate = False
    handler = rotating_text_handler(tmp_path / "x-daemon.log", LogRotation(max_bytes=2000, keep=2))
    logger.addHandler(handler)
    try:
        for k in range(200):
            logger.info("line %03d of the daemon's text log", k)
    finally:
        logger.removeHandler(handler)
        handler.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x-daemon.1.log", "x-daemon.2.log", "x-daemon.log"]
    assert all((tmp_path / n).stat().st_size <= 2000 for n in ("x-daemon.1.log", "x-daemon.2.log", "x-daemon.log"))
    assert (tmp_path / "x-daemon.log").read_text().rstrip().endswith("line 199 of the daemon's text log")


def _service(tmp_path: Path, log: str) -> Path:
    text = (ROOT / "config/usv-sitl.yaml").read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith("log:")]
    path = tmp_path / "svc.yaml"
    path.write_text("\n".join(lines) + f"\n{log}\n")
    return path


def test_the_log_section_reads_size_and_count_with_defaults(tmp_path: Path) -> None:
    cfg = load_vehicle_config(_service(tmp_path, f'log: {{dir: "{tmp_path}/logs", max_bytes: 1048576, keep: 3}}'))
    assert cfg.log_rotation == LogRotation(max_bytes=1048576, keep=3) and cfg.log_dir == f"{tmp_path}/logs"
    cfg = load_vehicle_config(_service(tmp_path, f'log: {{dir: "{tmp_path}/logs"}}'))
    assert cfg.log_rotation == LogRotation(max_bytes=100_000_000, keep=5)


def test_a_log_size_below_its_floor_names_the_line_and_field(tmp_path: Path) -> None:
    path = _service(tmp_path, f'log: {{dir: "{tmp_path}/logs", max_bytes: 1000}}')
    line = len(path.read_text().splitlines())
    with pytest.raises(ConfigError, match=rf"{path}:{line}: log.max_bytes: expected an integer >= 65536"):
        load_vehicle_config(path)


@pytest.mark.slow
@pytest.mark.asyncio
async def test_a_daemon_flying_a_mission_rotates_its_logs_in_whole_parts(make_stack_config, tmp_path: Path) -> None:
    """A lockstep mission over MAVLink with 64 KiB log files: every part whole, nothing lost, the run unchanged."""
    from uvpilot.loading.missions import load_mission
    from uvpilot.mavlink.gcs_client import upload_mission
    from uvpilot.mavlink.mission_items import mission_to_items
    from uvpilot.mavlink.transport import open_endpoint
    from uvpilot.service.ground_station import MissionProgress, announce_and_wait, start_mission, watch_mission

    mpath = ROOT / "missions/thesis/alos-scenario1.yaml"
    stack = make_stack_config(mpath, lambda text: text.replace('log: {dir: "', "log: {max_bytes: 65536, keep: 1000, dir: \""))
    ep = await open_endpoint(stack.gcs_url, source_system=255, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
    try:
        assert await announce_and_wait(ep, 1, timeout_s=20.0) is not None, stack.logs()
        items = mission_to_items(load_mission(mpath))
        assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert await start_mission(ep, 1)
        progress = await watch_mission(ep, MissionProgress(len(items)), wall_timeout_s=120.0)
    finally:
        ep.close()
    assert progress.completed, stack.logs()
    assert stack.stop() == (0, 0), stack.logs()
    logs = tmp_path / "daemon"
    live = next(logs.glob("*-autopilot.tlog"))
    parts = sorted(logs.glob(live.name.replace(".tlog", ".*.tlog")), key=lambda p: -int(p.suffixes[-2][1:]))
    assert len(parts) >= 3, sorted(p.name for p in logs.iterdir())  # the run's frames fill several 64 KiB parts
    stamps: list[float] = []
    for f in [*parts, live]:
        assert f.stat().st_size <= 65536
        log = mavutil.mavlink_connection(str(f), dialect="common")
        n = 0
        while (m := log.recv_match()) is not None:
            assert m.get_type() != "BAD_DATA", f  # every part starts and ends on a record
            stamps.append(m._timestamp)
            n += 1
        log.close()
        assert n > 0
    assert stamps == sorted(stamps)  # in order across the parts: none lost, none twice
    csv_live = next(logs.glob("*-gnc.csv"))
    csv_parts = sorted(logs.glob(csv_live.name.replace(".csv", ".*.csv")), key=lambda p: -int(p.suffixes[-2][1:]))
    times = []
    for f in [*csv_parts, csv_live]:
        lines = f.read_text().splitlines()
        assert lines[0].startswith("t_s,")
        times += [float(ln.split(",")[0]) for ln in lines[1:]]
    assert csv_parts and times == sorted(times) and len(set(times)) == len(times)
    # rotating costs the loop nothing it could feel: the lockstep run is still the in-process run, to the bit
    from test_e2e_mavlink import _compare_with_in_process

    assert _compare_with_in_process(mpath, tmp_path / "sitl/sitl-truth.csv") == 0.0
