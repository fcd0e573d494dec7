"""Signed formation peer links end to end: `uvpilot run` (a formation member) + `uvpilot sitl`, pymavlink peers.

The member (alpha of missions/fleet-usv-formation.yaml) signs its peer links with the formation's key
(``formation.signing_key_file``): what it sends its peers is signed, and on its listening link an
unsigned or forged state is dropped and counted in a STATUSTEXT, while a signed one is not.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any, Callable

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from conftest import Stack
from conftest import free_udp_ports

pytestmark = [pytest.mark.slow, pytest.mark.timeout(90)]
ROOT = Path(__file__).resolve().parents[1]
KEY = bytes(range(40, 72))
OTHER_KEY = bytes(range(41, 73))


def _conn(url: str, sysid: int, key: bytes | None) -> Any:
    c = mavutil.mavlink_connection(url, source_system=sysid, source_component=1)
    if key is not None:
        c.setup_signing(key, sign_outgoing=True)
    return c


def _first(conn: Any, timeout_s: float, want: Callable[[Any], bool]) -> Any | None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = conn.recv_match(blocking=True, timeout=max(0.01, deadline - time.monotonic()))
        if m is not None and m.get_type() != "BAD_DATA" and want(m):
            return m
    return None


def _attitude(conn: Any, t_ms: int) -> None:
    conn.mav.attitude_send(t_ms, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0)


@pytest.fixture
def member(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    monkeypatch.setenv("MAVLINK20", "1")
    mavutil.set_dialect("common")  # MAVLink 2 framing, which signing needs
    key = tmp_path / "formation.key"
    key.write_bytes(KEY)
    os.chmod(key, 0o600)
    listen, peer = free_udp_ports(2)
    stack = Stack(tmp_path, ROOT / "missions/lake-survey.yaml", lockstep=False, speedup=1.0)
    stack.config.write_text(stack.config.read_text() + (
        f'formation: {{fleet: "{ROOT / "missions/fleet-usv-formation.yaml"}", member: alpha, '
        f'listen: "udpin:127.0.0.1:{listen}", peers: ["udpout:127.0.0.1:{peer}"], '
        f"signing_key_file: formation.key}}\n"))
    stack.start()
    try:
        yield stack, listen, peer
    finally:
        stack.stop()


def test_a_member_signs_what_it_sends_its_peers_and_drops_unsigned_and_forged_states(member) -> None:
    stack, listen, peer = member
    hears = _conn(f"udpin:127.0.0.1:{peer}", 2, KEY)            # bravo, where alpha sends its state
    gcs = _conn(stack.gcs_url, 255, None)                          # the ground station (unsigned link)
    bravo = _conn(f"udpout:127.0.0.1:{listen}", 2, KEY)          # bravo's state, signed with the key
    plain = _conn(f"udpout:127.0.0.1:{listen}", 3, None)         # charlie, unsigned
    forger = _conn(f"udpout:127.0.0.1:{listen}", 3, OTHER_KEY)   # charlie, with another key
    try:
        # alpha's state reaches its peer signed, once the autopilot's origin is known
        gpi = _first(hears, 30.0, lambda m: m.get_type() == "GLOBAL_POSITION_INT" and m.get_srcSystem() == 1)
        assert gpi is not None and gpi.get_signed(), stack.logs()
        assert hears.mav.signing.badsig_count == 0

        gcs.mav.heartbeat_send(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        _attitude(plain, 1000)
        first = _first(gcs, 10.0, lambda m: m.get_type() == "STATUSTEXT" and m.text.startswith("peers-in rejected"))
        assert first is not None and first.text == "peers-in rejected 1 unsigned 0 badsig 0 replay", stack.logs()
        # a signed state is taken, a forged one is not: the next report (5 s on) counts only the forgery
        for k in range(3):
            _attitude(bravo, 2000 + 20 * k)
        _attitude(forger, 2100)
        final = "peers-in rejected 1 unsigned 1 badsig 0 replay"
        nxt = _first(gcs, 12.0, lambda m: m.get_type() == "STATUSTEXT" and m.text.startswith("peers-in rejected"))
        assert nxt is not None and nxt.text == final, stack.logs()
    finally:
        for c in (hears, gcs, bravo, plain, forger):
            c.close()
    assert stack.stop() == (0, 0), stack.logs()
    log = (stack.tmp / "daemon.log").read_text()
    assert "formation link: MAVLink 2 signing on" in log and KEY.hex() not in log
