"""Fault telemetry over MAVLink: the 4.3.3 fault mission flown in lockstep, heard by a ground station.

The daemon (adaptive FTC, as missions/thesis/aftc-scenario1.yaml) and the SITL run as
processes on loopback; a pymavlink-based ground station uploads and starts the mission and
keeps every NAMED_VALUE_FLOAT and STATUSTEXT. The lockstep run is the in-process run to the
bit (tests/test_e2e_mavlink.py), so each value heard, stamped with its navigation frame's
time, is the in-process estimate of that step as float32 (NAMED_VALUE_FLOAT's value), and the
daemon's GNC CSV holds the same estimates in full precision. The 0.2 N m yaw-moment fault
starts at 20 s: 48 % of the steering's 0.42 N m authority, detected once the estimate has
stayed above 25 % of it for 1 s (21.10 s in the in-process run), cleared after it ends.
"""

from __future__ import annotations

import asyncio
import csv
import math
import time
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from conftest import ROOT, Stack
from uvpilot.loading.missions import load_mission
from uvpilot.mavlink.gcs_client import command_long, upload_mission
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.service.ground_station import announce_and_wait, start_mission
from uvpilot.sitl.inprocess import _lockstep
from uvpilot.sitl.trace import Trace

pytestmark = [pytest.mark.slow, pytest.mark.asyncio, pytest.mark.timeout(180)]
MISSION = ROOT / "missions/thesis/aftc-scenario1.yaml"
NAMES = ("FTC_F_YAW", "DET_RUD", "ISO_RUD")


def _in_process_estimates() -> tuple[float, list[dict[str, float]]]:
    """The pipeline's fault_estimates() after each step of the in-process run (``uvpilot sim``'s loop)."""
    mission = load_mission(MISSION)
    kind = mission.kind
    params = kind.load_params(kind.params_name(mission))
    plant, gnc = kind.plant(params, mission.sim), kind.pipeline(params, mission)
    n = int(math.floor(mission.sim.duration_s * 1000.0 / plant.dt_ms + 1e-9))
    estimates: list[dict[str, float]] = []

    def row(out) -> dict[str, float]:  # type: ignore[no-untyped-def]
        estimates.append(gnc.fault_estimates())
        return {"t_s": plant.t_s}

    completed, _, _ = _lockstep(plant, gnc, kind.mission_route(mission), Trace(n + 1, (("t_s", "s"),)), n, row,
                                crashed=lambda: False)
    assert completed
    return plant.dt_s, estimates


async def _fly_and_listen(stack: Stack) -> tuple[list[tuple[int, str, float]], list[str], list[tuple]]:
    """What the ground station heard: the NAMED_VALUE_FLOATs, the STATUSTEXTs, and both those and the
    SYS_STATUS health masks in the order they came."""
    ep = await open_endpoint(stack.gcs_url, source_system=255, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
    named: list[tuple[int, str, float]] = []
    texts: list[str] = []
    order: list[tuple] = []
    try:
        assert await announce_and_wait(ep, 1, timeout_s=30.0) is not None, stack.logs()
        # SYS_STATUS at the 50 Hz most (its default 1 Hz is wall-clock time, and in lockstep the 21 s before the
        # detection can pass in under half a second of it): the health check below needs some in each state
        assert await command_long(ep, 1, 1, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL,
                                  (mavlink2.MAVLINK_MSG_ID_SYS_STATUS, 20_000)) == mavlink2.MAV_RESULT_ACCEPTED
        items = mission_to_items(load_mission(MISSION))
        assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert await start_mission(ep, 1), stack.logs()
        deadline = time.monotonic() + 150.0
        while time.monotonic() < deadline and not any("mission complete" in t for t in texts):
            msg = await ep.recv(timeout_s=0.5)
            if msg is None:
                continue
            if msg.get_type() == "NAMED_VALUE_FLOAT":
                name = msg.name if isinstance(msg.name, str) else msg.name.decode("ascii")
                named.append((msg.time_boot_ms, name.rstrip("\x00"), msg.value))
                order.append(("named", *named[-1]))
            elif msg.get_type() == "SYS_STATUS":
                order.append(("health", msg.onboard_control_sensors_health))
            elif msg.get_type() == "STATUSTEXT":
                texts.append(msg.text if isinstance(msg.text, str) else msg.text.decode("utf-8", "replace"))
            elif msg.get_type() == "HEARTBEAT":
                ep.send(mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID,
                                                           0, 0, 0, 3))
    finally:
        ep.close()
    return named, texts, order


async def test_the_fault_mission_tells_its_estimates_and_the_detection_as_the_in_process_run(tmp_path: Path):
    stack = Stack(tmp_path, MISSION, lockstep=True, path="hermite")
    with stack.config.open("a") as fh:
        fh.write("control: {law: adaptive-ftc}\ntelemetry: {fault_rate_hz: 10}\n")
    try:
        stack.start()
        named, texts, order = await _fly_and_listen(stack)
    finally:
        codes = stack.stop()
    assert codes == (0, 0), stack.logs()
    assert any("mission complete" in t for t in texts), (texts, stack.logs())
    dt_s, local = await asyncio.to_thread(_in_process_estimates)

    # every value heard is the in-process estimate of its step, as NAMED_VALUE_FLOAT's float32
    assert {n for _, n, _ in named} == set(NAMES)
    assert all(sum(n == name for _, n, _ in named) >= 10 for name in NAMES)  # a flight of seconds at 10 Hz
    for t_ms, name, value in named:
        k = round(t_ms / (dt_s * 1000.0))
        assert abs(k * dt_s * 1000.0 - t_ms) < 1e-6
        assert value == np.float32(local[k][name]), (t_ms, name, value, local[k][name])

    # the decision: not before the in-process detection time, and said in a STATUSTEXT with the estimate
    det = [(t, v) for t, n, v in named if n == "DET_RUD"]
    k_det = next(k for k, v in enumerate(local) if v["DET_RUD"] == 1.0)
    assert abs(k_det * dt_s - 21.10) < 1e-9
    assert all(v == 0.0 for t, v in det if t < 20_000) and any(v == 1.0 for t, v in det if 21_100 <= t < 100_000)
    detected = [t for t in texts if t.startswith("uvpilot: fault detected: RUD (FTC_F_YAW ")]
    isolated = [t for t in texts if t == "uvpilot: fault isolated: RUD"]
    cleared = [t for t in texts if t.startswith("uvpilot: fault cleared: RUD")]
    assert len(detected) == len(isolated) == len(cleared) == 1, texts
    assert detected[0] == f"uvpilot: fault detected: RUD (FTC_F_YAW {local[k_det]['FTC_F_YAW']:.3g})"

    # SYS_STATUS between two DET_RUD samples that agree: MOTOR_OUTPUTS unhealthy while detected, else healthy
    motors = mavlink2.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    det_at = [i for i, e in enumerate(order) if e[0] == "named" and e[2] == "DET_RUD"]
    checked = {0.0: 0, 1.0: 0}
    for a, b in zip(det_at, det_at[1:]):
        if order[a][3] != order[b][3]:
            continue  # the decision changed somewhere between: either is right
        for e in order[a:b]:
            if e[0] == "health":
                assert bool(e[1] & motors) == (order[a][3] == 0.0), (order[a], e)
                checked[order[a][3]] += 1
    assert checked[0.0] > 0 and checked[1.0] > 0, checked

    # the GNC CSV of the daemon: the same estimates, row by row, in full precision
    [gnc_csv] = (tmp_path / "daemon").glob("*-gnc.csv")
    with gnc_csv.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) > 5000
    for r in rows:
        k = round(float(r["t_s"]) / dt_s)
        assert all(float(r[n]) == local[k][n] for n in NAMES), r

    # the ground-station .tlog holds the NAMED_VALUE_FLOATs too, and MAVProxy's graph and mavgraph.py pick one
    # name out of them with the expression they evaluate on each message
    [tlog] = (tmp_path / "daemon").glob("*-gcs.tlog")
    log = mavutil.mavlink_connection(str(tlog), dialect="common")
    expression = 'NAMED_VALUE_FLOAT.value{NAMED_VALUE_FLOAT.name=="FTC_F_YAW"}'
    in_log, graphed = 0, []
    while (m := log.recv_match(type="NAMED_VALUE_FLOAT")) is not None:
        in_log += 1
        if (v := mavutil.evaluate_expression(expression, log.messages)) is not None:
            graphed.append((m.time_boot_ms, v))
    log.close()
    assert in_log >= len(named) and len(graphed) * len(NAMES) == in_log
    assert {(t, v) for t, n, v in named if n == "FTC_F_YAW"} <= set(graphed)
