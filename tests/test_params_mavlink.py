"""The parameter protocol over real loopback with a plain pymavlink ground station.

A daemon and a SITL run as processes (conftest's Stack); the ground station here is pymavlink
with nothing of ours, speaking PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET as any GCS does.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from conftest import Stack, wait_vehicle_ready, write_global_mission
from uvpilot.param_table import ParamTable
from uvpilot.loading.configs import load_config

pytestmark = [pytest.mark.slow, pytest.mark.timeout(120)]

REAL32, INT32 = mavlink2.MAV_PARAM_TYPE_REAL32, mavlink2.MAV_PARAM_TYPE_INT32
WAYPOINTS_NE = [(40.0, 0.0), (40.0, 40.0)]


class Gcs:
    """A pymavlink ground station on the daemon's ground-station port."""

    def __init__(self, port: int) -> None:
        self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=250, dialect="common")
        self.conn.mav.heartbeat_send(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def close(self) -> None:
        self.conn.close()

    def recv(self, types: list[str], timeout_s: float, where=lambda m: True):  # type: ignore[no-untyped-def]
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            m = self.conn.recv_match(type=types, blocking=True, timeout=left)
            if m is not None and m.get_srcSystem() == 1 and where(m):
                return m
        return None

    def statustext(self, prefix: str, timeout_s: float = 3.0) -> str | None:
        """The whole text of the next STATUSTEXT starting with ``prefix``, its chunks joined (MAVLink 2 ``id``)."""
        first = self.recv(["STATUSTEXT"], timeout_s, lambda s: s.text.startswith(prefix))
        if first is None:
            return None
        text, last = first.text, first
        while len(last.text) == 50 and first.id != 0:
            last = self.recv(["STATUSTEXT"], timeout_s, lambda s: s.id == first.id)
            if last is None:
                break
            text += last.text
        return text

    def set(self, name: bytes | str, value: float, ptype: int) -> None:
        pid = name.encode() if isinstance(name, str) else name
        self.conn.mav.param_set_send(1, 1, pid, value, ptype)

    def read(self, name: str, index: int = -1) -> None:
        self.conn.mav.param_request_read_send(1, 1, name.encode(), index)

    def value_of(self, name: str, timeout_s: float = 3.0):  # type: ignore[no-untyped-def]
        return self.recv(["PARAM_VALUE"], timeout_s, lambda m: m.param_id == name)

    def fetch_all(self, timeout_s: float = 10.0) -> tuple[dict[int, object], float]:
        """PARAM_REQUEST_LIST and every PARAM_VALUE until the count is reached; (by index, seconds taken)."""
        t0 = time.monotonic()
        self.conn.mav.param_request_list_send(1, 1)
        got: dict[int, object] = {}
        count = None
        while count is None or len(got) < count:
            m = self.recv(["PARAM_VALUE"], max(0.0, t0 + timeout_s - time.monotonic()))
            if m is None:
                break
            count = m.param_count
            got[m.param_index] = m
        return got, time.monotonic() - t0


@pytest.fixture
def boat(make_stack, tmp_path: Path):  # type: ignore[no-untyped-def]
    mission, _ = write_global_mission(tmp_path, WAYPOINTS_NE)
    stack = make_stack(mission, lockstep=False, speedup=1.0, state_dir=tmp_path / "state")
    assert wait_vehicle_ready(stack.gcs_port), stack.logs()
    gcs = Gcs(stack.gcs_port)
    yield stack, gcs
    gcs.close()


@pytest.fixture(scope="module")
def unchanged_boat(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    """One daemon, SITL and ground station for the tests that change no parameter (the download, the
    refused sets, the version): each meets the configuration's values and an empty store, and checks
    them, so it cannot pass on what an earlier one left. A test that sets a value has a ``boat`` of its own.
    One ground station, not one a test: the daemon answers at most 8 (UDP_MAX_PEERS) at once."""
    tmp = tmp_path_factory.mktemp("unchanged-boat")
    mission, _ = write_global_mission(tmp, WAYPOINTS_NE)
    stack = Stack(tmp, mission, lockstep=False, speedup=1.0, state_dir=tmp / "state")
    gcs = None
    try:
        stack.start()
        assert wait_vehicle_ready(stack.gcs_port), stack.logs()
        gcs = Gcs(stack.gcs_port)
        yield stack, gcs
    finally:
        if gcs is not None:
            gcs.close()
        stack.stop()


@pytest.fixture
def unchanged(unchanged_boat):  # type: ignore[no-untyped-def]
    """The shared stack and ground station, with what came before this test read and dropped; the
    store is still empty, as no test on this stack may change a value."""
    stack, gcs = unchanged_boat
    assert not (stack.tmp / "state" / "params.json").exists()
    while gcs.conn.recv_match(blocking=False) is not None:
        pass
    return stack, gcs


def _table(stack) -> tuple[ParamTable, dict[str, float]]:  # type: ignore[no-untyped-def]
    cfg = load_config(str(stack.config))
    table = ParamTable.for_vehicle(cfg.kind.param_groups, cfg.kind.can_land)
    return table, table.values(cfg)


def test_a_full_download_gives_every_parameter_once_with_its_index_and_count(unchanged) -> None:
    stack, gcs = unchanged
    table, values = _table(stack)
    got, took_s = gcs.fetch_all()
    print(f"full download of {len(got)} parameters: {took_s:.3f} s")
    assert sorted(got) == list(range(len(table))), stack.logs()
    assert took_s < 10.0
    for i, m in got.items():
        spec = table.specs[i]
        assert m.param_id == spec.name and m.param_count == len(table)
        assert m.param_type == (INT32 if spec.choices else REAL32)
        assert m.param_value == pytest.approx(values[spec.name], rel=1e-6)  # float32 on the wire
    # the config's numbers, as the table says them: the time-varying lookahead (35) 2..6 m, ALOS K_o 100
    by_name = {m.param_id: m.param_value for m in got.values()}
    assert by_name["LA_MIN_M"] == 2.0 and by_name["LA_MAX_M"] == 6.0 and by_name["ALOS_K_O"] == 100.0
    assert by_name["GUID_LAW"] == 2.0  # alos: the third of los, ilos, alos


def test_read_by_name_and_by_index_and_a_set_answers_the_value_in_force(boat) -> None:
    stack, gcs = boat
    table, _ = _table(stack)
    i = table.index("ALOS_KAPPA")
    gcs.read("", index=i)
    m = gcs.value_of("ALOS_KAPPA")
    assert m is not None and m.param_index == i and m.param_value == pytest.approx(2.1)
    gcs.read("FS_GCS_TIMEOUT")
    m = gcs.value_of("FS_GCS_TIMEOUT")
    assert m is not None and m.param_value == 5.0  # the config's gcs heartbeat_timeout_s
    gcs.set("ALOS_KAPPA", 3.5, REAL32)
    m = gcs.value_of("ALOS_KAPPA")
    assert m is not None and m.param_value == 3.5
    gcs.read("ALOS_KAPPA")
    assert gcs.value_of("ALOS_KAPPA").param_value == 3.5
    # an enum, as INT32 and as the float ArduPilot's ground stations send for every type
    gcs.set("FS_NAV_ACTION", 1.0, INT32)
    m = gcs.value_of("FS_NAV_ACTION")
    assert m is not None and m.param_value == 1.0 and m.param_type == INT32
    gcs.set("FS_GCS_ACTION", 2.0, REAL32)
    m = gcs.value_of("FS_GCS_ACTION")
    assert m is not None and m.param_value == 2.0 and m.param_type == INT32
    stored = json.loads((stack.tmp / "state" / "params.json").read_text())
    assert stored["params"] == {"ALOS_KAPPA": 3.5, "FS_NAV_ACTION": 1.0, "FS_GCS_ACTION": 2.0}
    # set back to the configuration file's value: it leaves the store
    gcs.set("ALOS_KAPPA", 2.1, REAL32)
    assert gcs.value_of("ALOS_KAPPA").param_value == pytest.approx(2.1)
    stored = json.loads((stack.tmp / "state" / "params.json").read_text())
    assert stored["params"] == {"FS_NAV_ACTION": 1.0, "FS_GCS_ACTION": 2.0}


@pytest.mark.parametrize("name, value, ptype, error, reason", [
    ("ALOS_K_O", -1.0, REAL32, mavlink2.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE, "expected > 0"),
    ("ALOS_K_O", math.nan, REAL32, mavlink2.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE, "not a number"),
    ("ALOS_K_O", math.inf, REAL32, mavlink2.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE, "not a number"),
    ("ALOS_K_O", 50.0, INT32, mavlink2.MAV_PARAM_ERROR_PERMISSION_DENIED, "is REAL32, not INT32"),
    ("LA_MIN_M", 7.0, REAL32, mavlink2.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE, "min_m <= max_m"),
    ("GUID_LAW", 0.0, INT32, mavlink2.MAV_PARAM_ERROR_READ_ONLY, "cannot change while running"),
    ("FS_NAV_ACTION", 1.5, REAL32, mavlink2.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE, "expected 0 continue, 1 return"),
    ("FS_NAV_ACTION", 1.0, mavlink2.MAV_PARAM_TYPE_UINT8, mavlink2.MAV_PARAM_ERROR_PERMISSION_DENIED,
     "is INT32, not type 1"),
    ("FS_GCS_ACTION", 3.0, INT32, mavlink2.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE, "4 stop-thrust"),  # a boat: no land
])
def test_a_refused_set_changes_nothing_and_says_why(unchanged, name: str, value: float, ptype: int, error: int,
                                                     reason: str) -> None:
    stack, gcs = unchanged
    table, values = _table(stack)
    gcs.set(name, value, ptype)
    err = gcs.recv(["PARAM_ERROR", "PARAM_VALUE"], 3.0)  # the error first, so a set ends on it
    assert err is not None and err.get_type() == "PARAM_ERROR", (err, stack.logs())
    assert err.param_id == name and err.error == error and err.param_index == table.index(name)
    m = gcs.value_of(name)
    assert m is not None and m.param_value == pytest.approx(values[name]), stack.logs()  # unchanged
    text = gcs.statustext("param:")
    assert text is not None and reason in text and text.endswith("unchanged"), text
    assert not (stack.tmp / "state" / "params.json").exists()


def test_unknown_names_bad_bytes_and_a_full_16_character_name(boat) -> None:
    stack, gcs = boat
    gcs.set(b"\xff\xfe\x80NOPE\x00\x01\x02", 1.0, REAL32)  # bytes that are no name at all
    err = gcs.recv(["PARAM_ERROR"], 3.0)
    assert err is not None and err.error == mavlink2.MAV_PARAM_ERROR_DOES_NOT_EXIST
    gcs.read("NO_SUCH_PARAM")
    err = gcs.recv(["PARAM_ERROR"], 3.0)
    assert err is not None and err.param_id == "NO_SUCH_PARAM" and err.param_index == -1
    gcs.read("", index=999)
    err = gcs.recv(["PARAM_ERROR"], 3.0)
    assert err is not None and err.param_index == 999
    gcs.set("FS_GCS_TIMEOUT\x00\x00", 7.0, REAL32)  # NUL padding to the full 16 bytes
    assert gcs.value_of("FS_GCS_TIMEOUT").param_value == 7.0
    gcs.set(b"FS_GCS_TIMEOUTXY", 8.0, REAL32)  # 16 bytes, no terminator: another name, unknown
    err = gcs.recv(["PARAM_ERROR"], 3.0)
    assert err is not None and err.param_id == "FS_GCS_TIMEOUTXY"
    # a name of exactly 16 characters travels with no NUL, both ways
    name16 = "FS_ACT_MAX_FAULT"
    assert len(name16) == 16
    gcs.set(name16, 0.8, REAL32)
    m = gcs.value_of(name16)
    assert m is not None and m.param_value == pytest.approx(0.8)
    raw = bytes(m.get_msgbuf())
    k = raw.index(name16.encode())
    assert raw[k + 16] == REAL32  # the 16 bytes of the id are followed by param_type: no NUL between
    # still serving after all that
    gcs.read("FS_GCS_TIMEOUT")
    assert gcs.value_of("FS_GCS_TIMEOUT").param_value == 7.0


def test_autopilot_version_announces_the_parameter_encoding(unchanged) -> None:
    stack, gcs = unchanged  # gcs.mode_encoding ardupilot (the default): INT32 values C-cast
    gcs.conn.mav.command_long_send(1, 1, mavlink2.MAV_CMD_REQUEST_MESSAGE, 0,
                                   mavlink2.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
    av = gcs.recv(["AUTOPILOT_VERSION"], 5.0)
    assert av is not None, stack.logs()
    assert av.capabilities & mavlink2.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    assert av.capabilities & mavlink2.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    assert not av.capabilities & mavlink2.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
