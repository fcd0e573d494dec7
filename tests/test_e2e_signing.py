"""MAVLink 2 signing end to end: `uvpilot run` + `uvpilot sitl` over loopback, pymavlink ground stations.

The ground-station link is signed with a key file; the autopilot link is not.
A pymavlink peer with the same key arms the vehicle and uploads a mission; an
unsigned peer, a peer with another key and a replayed packet get no answer and
are counted, in a STATUSTEXT and in the daemon's shutdown log line.
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path
from typing import Any, Callable

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from conftest import Stack
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.loading.missions import load_mission

pytestmark = [pytest.mark.slow, pytest.mark.timeout(60)]
ROOT = Path(__file__).resolve().parents[1]
KEY = bytes(range(7, 39))
OTHER_KEY = bytes(range(8, 40))
#: how long a peer waits for an answer that must not come
SILENCE_S = 1.5


def _peer(port: int, sysid: int, key: bytes | None) -> Any:
    conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=sysid, source_component=190)
    if key is not None:
        conn.setup_signing(key, sign_outgoing=True)
    return conn


def _collect(conn: Any, timeout_s: float, stop: Callable[[Any], bool] = lambda m: False) -> list[Any]:
    """Messages received for ``timeout_s`` or up to the first one ``stop`` accepts (included)."""
    out: list[Any] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = conn.recv_match(blocking=True, timeout=max(0.01, deadline - time.monotonic()))
        if m is None or m.get_type() == "BAD_DATA":
            continue
        out.append(m)
        if stop(m):
            break
    return out


def _heartbeat(conn: Any) -> None:
    conn.mav.heartbeat_send(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def _ack_to(sysid: int, command: int) -> Callable[[Any], bool]:
    return lambda m: m.get_type() == "COMMAND_ACK" and m.command == command and m.target_system == sysid


def _command(conn: Any, command: int, *params: float, target: tuple[int, int] = (1, 1)) -> None:
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(target[0], target[1], command, 0, *p)


def _upload(conn: Any, items: list[Any]) -> int:
    """The mission protocol by hand with pymavlink; returns the MISSION_ACK result."""
    conn.mav.mission_count_send(1, 1, len(items), mavlink2.MAV_MISSION_TYPE_MISSION)
    deadline = time.monotonic() + 15.0
    while time.monotonic() < deadline:
        m = conn.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], blocking=True,
                            timeout=1.0)
        if m is None or m.target_system != conn.mav.srcSystem:
            continue
        if m.get_type() == "MISSION_ACK":
            return int(m.type)
        conn.mav.send(items[m.seq].to_msg(1, 1))
    raise AssertionError("no MISSION_ACK")


@pytest.fixture
def signed_stack(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    monkeypatch.setenv("MAVLINK20", "1")
    mavutil.set_dialect("common")  # MAVLink 2 framing, which signing needs
    key_file = tmp_path / "gcs.key"
    key_file.write_bytes(KEY)
    os.chmod(key_file, 0o600)
    stack = Stack(tmp_path, ROOT / "missions/lake-survey.yaml", lockstep=False, speedup=1.0)
    text = stack.config.read_text()
    gcs_line = f'gcs: {{url: "udpin:127.0.0.1:{stack.gcs_port}", heartbeat_timeout_s: 5}}'
    assert gcs_line in text
    stack.config.write_text(text.replace(
        gcs_line, f'gcs: {{url: "udpin:127.0.0.1:{stack.gcs_port}", heartbeat_timeout_s: 5, '
                  f'signing_key_file: gcs.key}}'))  # relative to the config file's directory
    stack.start()
    try:
        yield stack
    finally:
        stack.stop()


def test_mission_upload_signs_with_the_key_file(signed_stack: Stack, capsys: pytest.CaptureFixture[str]) -> None:
    from uvpilot.cli import main
    key_file = signed_stack.tmp / "gcs.key"
    mission = ROOT / "missions/lake-survey.yaml"
    n = len(mission_to_items(load_mission(mission)))
    assert main(["mission", "upload", str(mission), "--connect", signed_stack.gcs_url, "--timeout", "10",
                 "--signing-key-file", str(key_file)]) == 0
    assert f"uploaded {n} items to system 1" in capsys.readouterr().out


def test_mission_upload_refuses_a_key_file_others_can_read(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from uvpilot.cli import main
    key_file = tmp_path / "gcs.key"
    key_file.write_bytes(KEY)
    os.chmod(key_file, 0o644)
    assert main(["mission", "upload", str(ROOT / "missions/lake-survey.yaml"), "--connect", "udpout:127.0.0.1:9",
                 "--signing-key-file", str(key_file)]) == 2  # said before any connection is tried
    err = capsys.readouterr().err
    assert err.startswith("uvpilot: --signing-key-file: ") and str(key_file) in err


def test_signed_peer_commands_and_unsigned_forged_and_replayed_packets_are_ignored(signed_stack: Stack) -> None:
    stack = signed_stack
    good = _peer(stack.gcs_port, 255, KEY)
    plain = _peer(stack.gcs_port, 254, None)
    forger = _peer(stack.gcs_port, 253, OTHER_KEY)
    try:
        # the daemon answers a signed peer with signed packets (pymavlink checked the signature)
        hb = None
        for _ in range(40):
            _heartbeat(good)
            got = _collect(good, 0.5, lambda m: m.get_type() == "HEARTBEAT")
            if got and got[-1].get_type() == "HEARTBEAT":
                hb = got[-1]
                break
        assert hb is not None and hb.get_signed(), stack.logs()
        assert good.mav.signing.goodsig_count > 0 and good.mav.signing.badsig_count == 0

        # arm: the daemon forwards it to the SITL once it knows the autopilot. The SITL's HEARTBEAT
        # comes at 1 Hz and its first may precede the daemon's socket; an arm asked before the next
        # one is refused at once ("autopilot not connected"), so each retry waits for the daemon's
        # next HEARTBEAT (about 1 s) rather than following the refusal within milliseconds
        result = None
        for _ in range(20):
            _command(good, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
            is_ack = _ack_to(255, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM)
            acks = [m for m in _collect(good, 1.0, is_ack) if is_ack(m)]
            result = acks[-1].result if acks else None
            if result == mavlink2.MAV_RESULT_ACCEPTED:
                break
            _collect(good, 2.0, lambda m: m.get_type() == "HEARTBEAT")
        assert result == mavlink2.MAV_RESULT_ACCEPTED, stack.logs()

        items = mission_to_items(load_mission(stack.mission))
        assert _upload(good, items) == mavlink2.MAV_MISSION_ACCEPTED

        # a signed command, then the very same bytes again
        msg = good.mav.command_long_encode(1, 1, mavlink2.MAV_CMD_REQUEST_MESSAGE, 0,
                                           mavlink2.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        replay = msg.pack(good.mav)
        good.mav.seq = (good.mav.seq + 1) % 256
        good.write(replay)
        assert _collect(good, 2.0, _ack_to(255, mavlink2.MAV_CMD_REQUEST_MESSAGE))[-1].result == \
            mavlink2.MAV_RESULT_ACCEPTED

        # now everything that must go unanswered, then one window of silence
        for _ in range(3):
            _heartbeat(plain)  # passes unsigned
        _command(plain, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0.0)  # an unsigned disarm
        plain.mav.mission_count_send(1, 1, 1, mavlink2.MAV_MISSION_TYPE_MISSION)  # an unsigned upload
        _command(forger, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0.0)  # signed with another key
        good.write(replay)  # replayed
        # signed but addressed elsewhere: ignored by the addressing checks, not by signing
        _command(good, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, target=(2, 1))
        _command(good, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, target=(1, 5))
        good.mav.mission_count_send(1, 5, 1, mavlink2.MAV_MISSION_TYPE_MISSION)
        seen = _collect(good, SILENCE_S) + _collect(plain, 0.1)
        answers = [m for m in seen if m.get_type() in ("COMMAND_ACK", "MISSION_REQUEST_INT", "MISSION_REQUEST",
                                                       "MISSION_ACK")]
        assert answers == [], answers
        heartbeats = [m for m in seen if m.get_type() == "HEARTBEAT"]
        assert heartbeats and all(m.base_mode & mavlink2.MAV_MODE_FLAG_SAFETY_ARMED for m in heartbeats)
        # the daemon tells the ground stations (rate-limited to one STATUSTEXT per 5 s per link)
        final = "gcs rejected 2 unsigned 1 badsig 1 replay"
        texts = [m.text for m in seen if m.get_type() == "STATUSTEXT" and m.text.startswith("gcs rejected")]
        if final not in texts:  # the first report may have caught only some of the rejections
            texts += [m.text for m in _collect(good, 6.0, lambda m: m.get_type() == "STATUSTEXT" and m.text == final)
                      if m.get_type() == "STATUSTEXT"]
        assert final in texts, texts
    finally:
        for c in (good, plain, forger):
            c.close()
    assert stack.stop() == (0, 0), stack.logs()
    log = (stack.tmp / "daemon.log").read_text()
    assert "gcs link: MAVLink 2 signing on" in log
    line = re.search(r"gcs link signing: signed (\d+), rejected unsigned (\d+) badsig (\d+) replay (\d+), "
                     r"unsigned ok (\d+)", log)
    assert line is not None, log[-3000:]
    signed, unsigned, badsig, replayed, unsigned_ok = (int(x) for x in line.groups())
    assert (unsigned, badsig, replayed, unsigned_ok) == (2, 1, 1, 3)
    assert signed >= 1 + len(items) + 4  # at least: heartbeat, items + count, arm, request, 3 misaddressed
    assert KEY.hex() not in log and repr(KEY) not in log


@pytest.mark.parametrize("target, ours", [
    ((1, mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER), True),  # the daemon's id on the autopilot link
    ((0, 0), True),  # MAVLink 1 senders and broadcasts leave the target at 0
    ((1, 0), True),
    ((2, mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER), False),  # another system's companion
    ((1, mavlink2.MAV_COMP_ID_MISSIONPLANNER), False),  # a ground station on the autopilot's link
])
def test_autopilot_acks_for_someone_else_are_ignored(target: tuple[int, int], ours: bool) -> None:
    from uvpilot.loading.catalogue import load_vessel
    from uvpilot.loading.configs import load_config
    from uvpilot.service.daemon import VehicleContext

    cfg = load_config(ROOT / "config/usv-sitl.yaml")
    vehicle = VehicleContext.build(cfg, load_vessel(cfg.vessel))
    ack = mavlink2.MAVLink_command_ack_message(mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, *target)
    assert vehicle.supervisor.ack_for_us(ack) is ours
