"""``uvpilot run`` with each real-autopilot adapter against its scripted firmware peer on loopback.

Each flight starts the daemon and a peer from tests/peers as processes, uploads a
short mission from a ground-station client, arms and starts it, then stops both
and reads the peer's JSON report: what it received, at what intervals, with
which type masks, and which firmware rules were broken. The module flies its
flights once, a few at a time (the ``flown`` fixture); each test reads its own.
Marked slow: each flight takes 5-12 s of wall time.
"""

from __future__ import annotations

import asyncio
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.gcs_client import upload_mission
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.loading.missions import load_mission
from conftest import free_udp_ports
from uvpilot.service.demo import stop_process
from uvpilot.service.ground_station import MissionProgress, announce_and_wait, start_mission, watch_mission

pytestmark = [pytest.mark.slow]
ROOT = Path(__file__).resolve().parents[1]
PEERS = ROOT / "tests" / "peers"
RATE_HZ = 20.0
MISSION = """
vehicle: usv
vessel: thesis-3.1
frame: local
speed_mps: 1.5
path: straight
guidance:
  law: los
  lookahead: {min_m: 2, max_m: 4, k_e1: 4, k_e2: 1}
  switching: circle
waypoints:        # short (about 8 s at 1.5 m/s): long enough for the setpoint statistics, and these tests are many
  - [6, 0]
  - [6, 5]
"""


class PeerStack:
    """The daemon and one firmware peer, wired on free loopback ports."""

    def __init__(self, tmp: Path, kind: str, setpoint: str, peer: str, peer_args: tuple[str, ...] = ()) -> None:
        self.tmp = tmp
        self.ap_port, self.gcs_port = free_udp_ports(2)
        self.report = tmp / "peer-report.json"
        cfg = tmp / "service.yaml"
        cfg.write_text(f"""
vehicle: usv
vessel: thesis-3.1
autopilot: {{url: "udpin:127.0.0.1:{self.ap_port}", heartbeat_timeout_s: 3, kind: {kind}, setpoint: {setpoint}}}
gcs: {{url: "udpin:127.0.0.1:{self.gcs_port}", heartbeat_timeout_s: 5}}
loop: {{rate_hz: {RATE_HZ:g}}}
speed_mps: 1.5
path: straight
guidance:
  law: los
  lookahead: {{min_m: 2, max_m: 4, k_e1: 4, k_e2: 1}}
  switching: circle
log: {{dir: "{tmp / 'daemon'}"}}
""")
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.daemon = subprocess.Popen([sys.executable, "-m", "uvpilot.cli", "run", "--config", str(cfg)],
                                       stdout=(tmp / "daemon.log").open("w"), stderr=subprocess.STDOUT,
                                       cwd=ROOT, env=env)
        self.peer = subprocess.Popen([sys.executable, str(PEERS / peer), "--port", str(self.ap_port),
                                      "--report", str(self.report), *peer_args],
                                     stdout=(tmp / "peer.log").open("w"), stderr=subprocess.STDOUT, cwd=ROOT, env=env)

    def stop(self) -> dict[str, Any]:
        """Stop the daemon first (its shutdown messages reach the peer), then the peer; its report."""
        stop_process(self.daemon)
        time.sleep(0.3)
        stop_process(self.peer)
        assert self.report.exists(), self.logs()
        return json.loads(self.report.read_text())

    def kill(self) -> None:
        for p in (self.daemon, self.peer):
            if p.poll() is None:
                p.kill()
                p.wait(5)

    def logs(self) -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}" for p in sorted(self.tmp.glob("*.log")))


@dataclass(frozen=True)
class FlightSpec:
    """One flight: the adapter (``kind``, ``setpoint``), its firmware peer, and how long it may take."""

    kind: str
    setpoint: str
    peer: str
    wall_timeout_s: float
    peer_args: tuple[str, ...] = ()


ROVER, COPTER, PX4 = "ardupilot_rover_peer.py", "ardupilot_copter_peer.py", "px4_peer.py"
#: every flight of this module, by the key its test is parametrized with
FLIGHTS: dict[str, FlightSpec] = {
    "rover-velocity_yaw": FlightSpec("ardupilot-rover", "velocity_yaw", ROVER, 60.0),
    "rover-velocity_yaw_rate": FlightSpec("ardupilot-rover", "velocity_yaw_rate", ROVER, 60.0),
    "rover-attitude_yaw_rate": FlightSpec("ardupilot-rover", "attitude_yaw_rate", ROVER, 60.0),
    "rover-ekf-late": FlightSpec("ardupilot-rover", "velocity_yaw", ROVER, 60.0, ("--position-ok-after", "3")),
    "rover-rc_override": FlightSpec("ardupilot-rover", "rc_override", ROVER, 40.0),
    "copter-velocity_yaw": FlightSpec("ardupilot-copter", "velocity_yaw", COPTER, 60.0),
    "copter-position": FlightSpec("ardupilot-copter", "position", COPTER, 60.0),
    "px4-velocity_yaw": FlightSpec("px4", "velocity_yaw", PX4, 60.0),
    "px4-position": FlightSpec("px4", "position", PX4, 60.0),
    "rover-reboot": FlightSpec("ardupilot-rover", "velocity_yaw", ROVER, 8.0,
                               ("--reboot-after", "2", "--reboot-silence", "3")),
    "px4-taken": FlightSpec("px4", "velocity_yaw", PX4, 5.0, ("--take-control-after", "2")),
    "rover-taken": FlightSpec("ardupilot-rover", "velocity_yaw", ROVER, 5.0, ("--take-control-after", "2")),
}
#: flights in the air at once. They fly in real time, which is what they test (the peers judge the setpoint
#: intervals), and each is a daemon and a peer using about a sixth of a core: one after another, the module
#: spent 110 s of wall on 18 CPU-s. Four at once keep them a small load beside the other xdist worker.
CONCURRENT_FLIGHTS = 4


@dataclass
class Flown:
    """What one flight left: its directory, its stack (for the logs), progress and the peer's report."""

    tmp: Path
    stack: PeerStack | None = None
    progress: MissionProgress | None = None
    report: dict[str, Any] | None = None
    error: BaseException | None = None

    def result(self) -> tuple[PeerStack, MissionProgress, dict[str, Any]]:
        """The flight's stack, progress and report; its failure, raised in the test that reads it."""
        if self.error is not None:
            raise self.error
        assert self.stack is not None and self.progress is not None and self.report is not None
        return self.stack, self.progress, self.report


async def _fly(stack: PeerStack, tmp: Path, wall_timeout_s: float) -> MissionProgress:
    mpath = tmp / "mission.yaml"
    mpath.write_text(MISSION)
    items = mission_to_items(load_mission(mpath))
    ep = await open_endpoint(f"udpout:127.0.0.1:{stack.gcs_port}", source_system=255,
                             source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
    try:
        assert await announce_and_wait(ep, 1, timeout_s=20.0) is not None, stack.logs()
        assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert await start_mission(ep, 1), stack.logs()
        return await watch_mission(ep, MissionProgress(len(items)), wall_timeout_s=wall_timeout_s)
    finally:
        ep.close()


async def _flight(key: str, spec: FlightSpec, tmp: Path, gate: asyncio.Semaphore) -> tuple[str, Flown]:
    """Start the daemon and the peer, fly the mission for at most ``spec.wall_timeout_s``, stop both."""
    flown = Flown(tmp)
    async with gate:
        try:
            flown.stack = PeerStack(tmp, spec.kind, spec.setpoint, spec.peer, spec.peer_args)
            flown.progress = await _fly(flown.stack, tmp, spec.wall_timeout_s)
            flown.report = await asyncio.to_thread(flown.stack.stop)  # its waits must not stall the others
        except Exception as e:  # kept for the one test that reads this flight
            flown.error = e
        finally:
            if flown.stack is not None:
                flown.stack.kill()
    return key, flown


@pytest.fixture(scope="module")
def flown(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Flown]:
    """Every flight the selected tests of this module read, flown concurrently once; each process stopped."""
    keys = sorted({item.callspec.params["key"] for item in request.session.items
                   if item.module is request.module and hasattr(item, "callspec")})

    async def fly_all() -> dict[str, Flown]:
        gate = asyncio.Semaphore(CONCURRENT_FLIGHTS)
        return dict(await asyncio.gather(*(_flight(k, FLIGHTS[k], tmp_path_factory.mktemp(k), gate)
                                           for k in keys)))

    return asyncio.run(fly_all())


def _setpoint_stats(report: dict[str, Any], mtype: str) -> dict[str, Any]:
    assert mtype in report["setpoints"], report["counts"]
    return report["setpoints"][mtype]


def _assert_rate(stats: dict[str, Any]) -> None:
    # one setpoint per GNC period: the median interval is 1 / rate_hz = 50 ms (+-20 % for a loaded machine)
    med = stats["interval_s"]["median"]
    assert abs(med - 1.0 / RATE_HZ) <= 0.2 / RATE_HZ, stats["interval_s"]


@pytest.mark.parametrize("key, mtype, masks", [
    ("rover-velocity_yaw", "SET_POSITION_TARGET_LOCAL_NED", {2535, 3559}),
    ("rover-velocity_yaw_rate", "SET_POSITION_TARGET_LOCAL_NED", {1511}),
    ("rover-attitude_yaw_rate", "SET_ATTITUDE_TARGET", {131}),
])
def test_rover_guided_mission_completes(flown, key, mtype, masks):
    s, progress, report = flown[key].result()
    assert progress.completed, s.logs()
    assert report["violations"] == [], report["violations"]
    st = _setpoint_stats(report, mtype)
    assert set(map(int, st["masks"])) <= masks and set(map(int, st["masks"])) & masks
    _assert_rate(st)
    # engaged with DO_SET_MODE GUIDED (15), handed back with HOLD (4) on shutdown
    assert [c["param2"] for c in report["mode_commands"]] == [15.0, 4.0], report["mode_commands"]
    assert report["final_mode"] == "HOLD"
    assert report["guided_timeouts"] == 0
    assert abs(report["position_ne"][0] - 6.0) < 3.0 and abs(report["position_ne"][1] - 5.0) < 3.0


def _gcs_acks(tmp: Path, command: int) -> list[int]:
    """The COMMAND_ACK results for ``command`` the daemon sent its ground stations, from its gcs tlog."""
    from pymavlink import mavutil
    [tlog] = sorted((tmp / "daemon").glob("*-gcs.tlog"))
    conn = mavutil.mavlink_connection(str(tlog), dialect="common")
    results = []
    while (m := conn.recv_match(type="COMMAND_ACK")) is not None:
        if m.command == command and m.get_srcSystem() == 1:
            results.append(int(m.result))
    return results


def _gcs_texts(tmp: Path) -> list[str]:
    """The STATUSTEXTs the daemon sent its ground stations, from its gcs tlog."""
    from pymavlink import mavutil
    [tlog] = sorted((tmp / "daemon").glob("*-gcs.tlog"))
    conn = mavutil.mavlink_connection(str(tlog), dialect="common")
    texts = []
    while (m := conn.recv_match(type="STATUSTEXT")) is not None:
        texts.append(m.text if isinstance(m.text, str) else m.text.decode(errors="replace"))
    return texts


@pytest.mark.parametrize("key", ["rover-ekf-late"])
def test_rover_guided_refused_until_the_ekf_is_ready_then_the_mission_completes(flown, key):
    # the peer refuses GUIDED for 3 s after arming (its position estimate), far inside mode_timeout_s 30, and
    # says so in EKF_STATUS_REPORT (ardupilotmega, over the real link): the adapter waits on the report
    s, progress, report = flown[key].result()
    tmp_path = flown[key].tmp
    assert progress.completed, s.logs()
    assert report["violations"] == [], report["violations"]
    results = [c["result"] for c in report["mode_commands"]]
    # at most the one request sent before the first report arrives is refused; after it every request is
    # accepted (one more may go out when the 1 Hz HEARTBEAT has not shown GUIDED 1.5 s after the first)
    rest = results[report["mode_refusals"]:]
    assert report["mode_refusals"] <= 1 and rest and set(rest) == {mavlink2.MAV_RESULT_ACCEPTED}, results
    texts = "".join(_gcs_texts(tmp_path))  # chunked texts in order, joined as a ground station does
    assert "waiting for the autopilot's position estimate" in texts, texts
    # MISSION_START, over the wire: TEMPORARILY_REJECTED while no navigation has come from the autopilot yet
    # (the ground station's retry may come that soon after the arm), IN_PROGRESS while the firmware refused
    # GUIDED (once a second), then ACCEPTED
    acks = _gcs_acks(tmp_path, mavlink2.MAV_CMD_MISSION_START)
    assert acks[-1] == mavlink2.MAV_RESULT_ACCEPTED
    waiting = acks[:-1]
    not_yet = waiting.count(mavlink2.MAV_RESULT_TEMPORARILY_REJECTED)
    assert waiting[:not_yet] == [mavlink2.MAV_RESULT_TEMPORARILY_REJECTED] * not_yet, acks
    assert len(waiting) - not_yet >= 2 and set(waiting[not_yet:]) == {mavlink2.MAV_RESULT_IN_PROGRESS}, acks


@pytest.mark.parametrize("key", ["rover-rc_override"])
def test_rover_manual_rc_override_streams_within_rc_override_time(flown, key):
    s, progress, report = flown[key].result()
    assert progress.completed, s.logs()  # uvpilot's own controllers steer the peer's actuators to the end
    assert report["violations"] == [], report["violations"]
    st = _setpoint_stats(report, "RC_CHANNELS_OVERRIDE")
    _assert_rate(st)
    assert st["interval_s"]["max"] < 3.0  # RC_OVERRIDE_TIME
    assert report["mode_commands"][0]["param2"] == 0.0  # MANUAL
    assert report["entered_control_t"] is not None
    # steering on channel 1 and throttle on channel 3 stay inside the documented 1100..1900 mapping
    for ch in ("1", "3"):
        assert 1100 <= report["rc_pwm"][ch]["min"] <= report["rc_pwm"][ch]["max"] <= 1900
    assert report["rc_pwm"]["3"]["max"] > 1500  # driven forward


@pytest.mark.parametrize("key, masks", [("copter-velocity_yaw", {2503, 3527}), ("copter-position", {2552, 3527})])
def test_copter_guided_targets_are_accepted_and_followed(flown, key, masks):
    s, progress, report = flown[key].result()
    assert progress.completed, s.logs()
    assert report["violations"] == [], report["violations"]
    st = _setpoint_stats(report, "SET_POSITION_TARGET_LOCAL_NED")
    assert set(map(int, st["masks"])) <= masks
    assert st["frames"] == {"1": st["count"]}
    _assert_rate(st)
    assert [c["param2"] for c in report["mode_commands"]] == [4.0, 5.0]  # GUIDED, then LOITER
    assert abs(report["down_m"] + 10.0) < 0.5  # the altitude found at engage is held


@pytest.mark.parametrize("key", ["px4-velocity_yaw", "px4-position"])
def test_px4_streams_before_offboard_and_completes(flown, key):
    s, progress, report = flown[key].result()
    assert progress.completed, s.logs()
    assert report["violations"] == [], report["violations"]
    assert report["offboard_refusals"] == 0
    first_mode = report["mode_commands"][0]
    assert (first_mode["param2"], first_mode["param3"]) == (6.0, 0.0)  # OFFBOARD
    # the stream ran > 1 s before the switch (PX4's rule); the adapter waits 1.2 s
    assert first_mode["t"] - report["first_setpoint_t"] >= 1.2 - 0.05
    _assert_rate(_setpoint_stats(report, "SET_POSITION_TARGET_LOCAL_NED"))


@pytest.mark.parametrize("key", ["rover-reboot"])
def test_rover_reboot_makes_the_daemon_hold_and_not_reengage(flown, key):
    s, progress, report = flown[key].result()
    assert not progress.completed
    assert any("autopilot rebooted, holding" in t for t in progress.statustext), progress.statustext
    assert report["reboots"] == 1
    # one GUIDED request before the reboot, none after it (HOLD on shutdown is not sent: not in GUIDED)
    assert [c["param2"] for c in report["mode_commands"]] == [15.0]
    assert report["final_mode"] == "HOLD"
    assert report["violations"] == [], report["violations"]
    # the first telemetry after the 3 s silence carries a boot time near 0: the daemon stops at once
    booted = next(m["t"] for m in report["modes"] if m["by"] == "reboot")
    assert report["last_rx_t"]["SET_POSITION_TARGET_LOCAL_NED"] < booted + 0.5


@pytest.mark.parametrize("key, taken_to", [("px4-taken", "POSCTL"), ("rover-taken", "HOLD")])
def test_mode_taken_by_another_client_stops_the_setpoints(flown, key, taken_to):
    s, progress, report = flown[key].result()
    assert not progress.completed
    assert any(f"mode taken: {taken_to}, holding" in t for t in progress.statustext), progress.statustext
    taken = next(m["t"] for m in report["modes"] if m["by"] == "other client")
    # the daemon sees the next HEARTBEAT (<= 1 s later) and stops: nothing arrives 1.2 s after the take-over
    assert report["last_rx_t"]["SET_POSITION_TARGET_LOCAL_NED"] < taken + 1.2
    assert len(report["mode_commands"]) == 1  # the mode was asked for once, never again
    assert report["final_mode"] == taken_to
    assert report["violations"] == [], report["violations"]
