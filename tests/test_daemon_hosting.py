"""One daemon hosting two vehicles on real 127.0.0.1 sockets: a task that fails stops its own vehicle
safely (neutral demand to its autopilot, told to its ground station) and the other vehicle flies on."""

from __future__ import annotations

import asyncio
import logging

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.configs import parse_config
from uvpilot.mavlink.gcs_client import command_long
from uvpilot.mavlink.transport import MavlinkEndpoint, open_endpoint
from uvpilot.service.daemon import Daemon, VehicleContext
from conftest import free_udp_ports
from uvpilot.service.ground_station import announce_and_wait
from uvpilot.supervisor.events import FromGcs

from conftest import config_text

#: without navigation or an autopilot heartbeat for a while nothing else sends a demand: any demand is the stop's
QUIET = "failsafe: {actions: {nav_stale: continue}}\n"


async def _first(ep: MavlinkEndpoint, mtype: str, timeout_s: float = 30.0, **fields: object):  # type: ignore[no-untyped-def]
    """The first ``mtype`` message whose ``fields`` equal those given (AssertionError after ``timeout_s``)."""
    async def find():  # type: ignore[no-untyped-def]
        while True:
            m = await ep.recv()
            if m is not None and m.get_type() == mtype and all(getattr(m, k) == v for k, v in fields.items()):
                return m
    try:
        return await asyncio.wait_for(find(), timeout_s)
    except asyncio.TimeoutError:
        raise AssertionError(f"no {mtype} {fields} within {timeout_s} s") from None


@pytest.mark.asyncio
async def test_a_failing_vehicle_is_made_safe_and_the_other_flies_on(tmp_path, caplog):
    caplog.set_level(logging.INFO, logger="uvpilot.daemon")
    ports = free_udp_ports(4)
    vehicles = []
    for sysid, ap_port, gcs_port in ((1, ports[0], ports[1]), (2, ports[2], ports[3])):
        text = f"system_id: {sysid}\n" + config_text(ap_port=ap_port, gcs_port=gcs_port, log_dir=tmp_path / "logs",
                                                     lockstep=True, heartbeat_timeout_s=600.0) + QUIET
        cfg = parse_config(text, f"v{sysid}.yaml")
        vehicles.append(VehicleContext.build(cfg, load_vessel(cfg.vessel)))
    a, b = vehicles
    handle = a.supervisor.handle

    def faulty(event, now_s):  # type: ignore[no-untyped-def]
        """Vehicle 1's supervisor, with a bug that a LOG_REQUEST_LIST from its ground station sets off
        (a message the supervisor is handed and has no use for; PARAM_* are the parameter server's)."""
        if isinstance(event, FromGcs) and event.msg.get_type() == "LOG_REQUEST_LIST":
            raise RuntimeError("injected fault")
        return handle(event, now_s)

    a.supervisor.handle = faulty  # type: ignore[method-assign]
    daemon = Daemon(vehicles)
    run = asyncio.create_task(daemon.run())
    eps = []
    try:
        autopilot_a, gcs_a, gcs_b = [await open_endpoint(f"udpout:127.0.0.1:{p}", source_system=s, source_component=c)
                                     for p, s, c in ((ports[0], 1, 1), (ports[1], 255, 190), (ports[3], 255, 190))]
        eps = [autopilot_a, gcs_a, gcs_b]
        # vehicle 1's autopilot introduces itself: the vehicle asks it for its origin once it knows it
        for _ in range(60):
            autopilot_a.send(mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_SURFACE_BOAT,
                                                                mavlink2.MAV_AUTOPILOT_GENERIC, 0, 0,
                                                                mavlink2.MAV_STATE_ACTIVE, 3))
            try:
                await _first(autopilot_a, "COMMAND_LONG", timeout_s=0.5, command=mavlink2.MAV_CMD_REQUEST_MESSAGE)
                break
            except AssertionError:
                continue
        assert await announce_and_wait(gcs_a, 1, timeout_s=30.0) is not None
        assert await announce_and_wait(gcs_b, 2, timeout_s=30.0) is not None

        gcs_a.send(mavlink2.MAVLink_log_request_list_message(1, 1, 0, 0xFFFF))
        # vehicle 1: its thrust stopped (a neutral demand to its autopilot), then the ground station told
        demand = await _first(autopilot_a, "SET_ACTUATOR_CONTROL_TARGET")
        assert list(demand.controls) == [0.0] * 8
        await _first(gcs_a, "STATUSTEXT", text="uvpilot: shutting down, thrust stopped")
        await _first(gcs_a, "STATUSTEXT", text="uvpilot: internal error, vehicle stopped")
        await asyncio.gather(*a.tasks, return_exceptions=True)
        assert a.failed and all(t.done() for t in a.tasks)
        # vehicle 2 is served as before: it answers a command, its tasks run, the daemon goes on
        r = await command_long(gcs_b, 2, 1, mavlink2.MAV_CMD_REQUEST_MESSAGE,
                               (float(mavlink2.MAVLINK_MSG_ID_HEARTBEAT), 0, 0, 0, 0, 0, 0), timeout_s=2.0, retries=5)
        assert r == mavlink2.MAV_RESULT_ACCEPTED
        assert not b.failed and not any(t.done() for t in b.tasks) and not run.done()
    finally:
        daemon.request_stop()
        rc = await asyncio.wait_for(run, 30.0)
        for ep in eps:
            ep.close()
    assert rc == 1  # a vehicle failed: the daemon says so when it stops
    assert "task sys1/gcs-rx failed: RuntimeError('injected fault')" in caplog.text
    assert "sys1 stopped; still serving sys2" in caplog.text
    # each vehicle kept its own logs in the shared directory
    assert {p.name.split("-", 2)[2] for p in (tmp_path / "logs").iterdir()} == {
        f"sys{i}-{what}" for i in (1, 2) for what in ("autopilot.tlog", "gcs.tlog", "gnc.csv", "stats.json",
                                                      "daemon.log")}
    # and its own text log: the failure is in the failed vehicle's, not in the other's
    logs = {i: next((tmp_path / "logs").glob(f"*-sys{i}-daemon.log")).read_text() for i in (1, 2)}
    assert "task sys1/gcs-rx failed" in logs[1] and "task sys1/gcs-rx failed" not in logs[2]


def _link_config(sysid: int, autopilot: str, gcs: str):  # type: ignore[no-untyped-def]
    return parse_config(f'system_id: {sysid}\nvehicle: usv\nvessel: thesis-3.1\nspeed_mps: 1.5\n'
                        f'autopilot: {{url: "{autopilot}"}}\ngcs: {{url: "{gcs}"}}\n', f"v{sysid}.yaml")


@pytest.mark.parametrize("a_link, b_link, clash", [
    ("udpin:127.0.0.1:14550", "udpin:0.0.0.0:14550", "udp port 14550"),  # all addresses include loopback's
    ("tcpin:127.0.0.1:5760", "tcpin:127.0.0.1:5760", "tcp port 5760"),
    ("/dev/ttyUSB0,57600", "/dev/ttyUSB0,921600", "serial device /dev/ttyUSB0"),
    ("udpin:127.0.0.1:14550", "tcpin:127.0.0.1:14550", None),  # UDP and TCP ports are apart
    ("udpout:127.0.0.1:14550", "udpout:127.0.0.1:14550", None),  # two senders to one ground station
])
def test_which_links_two_vehicles_of_one_daemon_may_share(a_link, b_link, clash):
    from uvpilot.errors import ConfigError
    from uvpilot.loading.configs import check_hostable

    a = _link_config(1, "udpin:127.0.0.1:15001", a_link)
    b = _link_config(2, "udpin:127.0.0.1:15002", b_link)
    if clash is None:
        check_hostable([a, b])
        return
    with pytest.raises(ConfigError) as ei:
        check_hostable([a, b])
    assert str(ei.value) == f"v2.yaml: gcs.url: {clash} is also v1.yaml's; each vehicle of one daemon needs its own"
