"""systemd notification: the watchdog rule stepped by hand, the socket for real, and a daemon watched by a test.

The test plays systemd's part: it binds its own AF_UNIX datagram socket, starts a real daemon
(and SITL) with ``NOTIFY_SOCKET`` and ``WATCHDOG_USEC`` pointing at it, and reads what the
daemon says. Times come from the daemon's own ``X_UVPILOT_MONOTONIC_S`` in each datagram,
never from when the test happened to read it.
"""

from __future__ import annotations

import os
import signal
import socket
import time
from pathlib import Path

import pytest

from conftest import Stack
from uvpilot.service.demo import stop_process
from uvpilot.service.sd_notify import DaemonNotifications, ServiceNotifier, WatchdogKicks, watchdog_interval_s

ROOT = Path(__file__).resolve().parents[1]


def _bind(tmp_path: Path, abstract: bool = False) -> tuple[socket.socket, str]:
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    if abstract:
        name = f"uvpilot-test-{os.getpid()}-{time.monotonic_ns()}"
        sock.bind(b"\0" + name.encode())
        return sock, "@" + name
    path = tmp_path / "notify.sock"
    assert len(str(path)) < 100, "AF_UNIX paths are limited to 108 bytes"
    sock.bind(str(path))
    return sock, str(path)


def _parse(datagram: bytes) -> dict[str, str]:
    return dict(line.split("=", 1) for line in datagram.decode().splitlines() if line)


# ------------------------------------------------------------------ the rule, time stepped by hand
def test_kicks_come_every_half_timeout_while_every_loop_runs() -> None:
    rule = WatchdogKicks(2.0, ["sys1", "sys2"])
    rule.reset(0.0)
    kicks = []
    for k in range(1, 301):  # both loops at 50 Hz for 6 s
        t = k * 0.02
        for v in ("sys1", "sys2"):
            if rule.loop_ran(v, t):
                kicks.append(round(t, 9))
    # the first pass at or after each 1.0 s (half of 2 s) since the previous kick
    assert kicks == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]


def test_one_stalled_loop_stops_the_kicks_until_it_is_dropped() -> None:
    rule = WatchdogKicks(2.0, ["sys1", "sys2"])
    rule.reset(0.0)
    assert rule.loop_ran("sys2", 0.5) is False  # sys2 makes one pass, then stands still
    kicks = [t for t in (k * 0.1 for k in range(1, 51)) if rule.loop_ran("sys1", t)]
    assert [round(t, 9) for t in kicks] == [1.0]  # the pass of sys2 at 0.5 s allowed one kick, then none
    rule.drop("sys2")  # made safe after a failure: it no longer holds the others back
    assert rule.loop_ran("sys1", 5.1) is True


def test_kick_needs_progress_even_when_time_passes() -> None:
    rule = WatchdogKicks(1.0, ["sys1"])
    rule.reset(10.0)
    assert rule.loop_ran("sys1", 10.4) is False  # before half the timeout
    assert rule.loop_ran("sys1", 10.5) is True
    assert rule.loop_ran("sys1", 10.9) is False
    assert rule.loop_ran("sys1", 11.0) is True


@pytest.mark.parametrize("env,expected", [
    ({}, None),
    ({"WATCHDOG_USEC": "3000000"}, 3.0),
    ({"WATCHDOG_USEC": "3000000", "WATCHDOG_PID": "4242"}, 3.0),
    ({"WATCHDOG_USEC": "3000000", "WATCHDOG_PID": "4243"}, None),  # inherited, meant for another process
    ({"WATCHDOG_USEC": "0"}, None),
    ({"WATCHDOG_USEC": "soon"}, None),
])
def test_watchdog_interval_from_the_environment(env: dict[str, str], expected: float | None) -> None:
    assert watchdog_interval_s(env, 4242) == expected


def test_watchdog_timeout_must_be_positive() -> None:
    with pytest.raises(ValueError, match="> 0 s"):
        WatchdogKicks(0.0, ["sys1"])


# ------------------------------------------------------------------ the socket, for real
@pytest.mark.parametrize("abstract", [False, True], ids=["path", "abstract"])
def test_notifications_reach_a_path_or_abstract_socket(tmp_path: Path, abstract: bool) -> None:
    sock, address = _bind(tmp_path, abstract)
    sock.settimeout(5.0)
    notify = DaemonNotifications.from_environ({"NOTIFY_SOCKET": address, "WATCHDOG_USEC": "1000000"}, 1, ["sys1"])
    try:
        notify.ready(100.0, "sys1: HOLD, autopilot up\nmission 0 items")
        ready = _parse(sock.recv(4096))
        assert ready["READY"] == "1" and ready["STATUS"] == "sys1: HOLD, autopilot up; mission 0 items"
        assert float(ready["X_UVPILOT_MONOTONIC_S"]) == 100.0
        for k in range(1, 51):
            notify.loop_ran("sys1", 100.0 + 0.01 * k)
        kick = _parse(sock.recv(4096))
        assert kick["WATCHDOG"] == "1"
        assert kick["X_UVPILOT_LOOP_PASSES"] == "sys1:50"  # the 50th pass is at 100.5 s, half of 1 s later
        notify.tick(100.9, ["sys1: HOLD, autopilot up"])  # 0.4 s without a pass: below half the timeout
        assert _parse(sock.recv(4096))["STATUS"] == "sys1: HOLD, autopilot up"
        notify.tick(100.95, ["sys1: HOLD, autopilot up"])  # unchanged: nothing sent
        notify.tick(101.7, ["sys1: HOLD, autopilot up"])  # 1.2 s without a pass, told in steps of 0.5 s
        assert _parse(sock.recv(4096))["STATUS"] == "sys1: HOLD, autopilot up; sys1: GNC loop idle for 1.0 s"
        notify.stopping(103.0)
        assert _parse(sock.recv(4096))["STOPPING"] == "1"
    finally:
        notify.close()
        sock.close()


def test_without_notify_socket_nothing_is_sent() -> None:
    notify = DaemonNotifications.from_environ({"WATCHDOG_USEC": "1000000"}, 1, ["sys1"])
    assert not notify.enabled and notify.kicks is None
    notify.ready(0.0, "x")
    notify.loop_ran("sys1", 1.0)
    notify.stopping(2.0)
    assert ServiceNotifier(None).send("READY=1") is False


def test_a_vanished_manager_costs_a_notification_not_the_loop(tmp_path: Path) -> None:
    sock, address = _bind(tmp_path)
    notifier = ServiceNotifier(address)
    sock.close()
    Path(address).unlink()
    try:
        assert notifier.send("WATCHDOG=1") is False
    finally:
        notifier.close()


# ------------------------------------------------------------------ a real daemon, watched
@pytest.mark.slow
def test_daemon_is_ready_kicks_from_its_loop_and_a_stalled_loop_stops_the_kicks(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    timeout_s = 2.0
    sock, address = _bind(tmp_path)
    monkeypatch.setenv("NOTIFY_SOCKET", address)
    monkeypatch.setenv("WATCHDOG_USEC", str(int(timeout_s * 1e6)))
    monkeypatch.delenv("WATCHDOG_PID", raising=False)  # the daemon is a child: a PID would not be its own
    stack = Stack(tmp_path, ROOT / "missions/lake-survey.yaml", lockstep=True)
    sock.settimeout(1.0)
    messages: list[dict[str, str]] = []
    deadline = time.monotonic() + 90.0  # a bound for a broken daemon only: every wait below ends on a message

    def next_message() -> dict[str, str]:
        while time.monotonic() < deadline:
            try:
                m = _parse(sock.recv(65536))
            except socket.timeout:
                continue
            messages.append(m)
            return m
        raise AssertionError(f"no notification before the test's bound; got {messages}\n{stack.logs()}")

    def t_of(m: dict[str, str]) -> float:
        return float(m["X_UVPILOT_MONOTONIC_S"])

    def passes(m: dict[str, str]) -> int:
        name, n = m["X_UVPILOT_LOOP_PASSES"].split(":")
        assert name == "sys1"
        return int(n)

    try:
        stack.start()
        ready = next_message()
        assert ready.get("READY") == "1", ready
        assert ready["STATUS"].startswith("sys1: ")

        kicks: list[dict[str, str]] = []
        while len(kicks) < 4:
            m = next_message()
            if m.get("WATCHDOG") == "1":
                kicks.append(m)
        # the daemon's rule: a kick at least half the timeout after the previous one (or READY), and only
        # after the loop made passes since; kicks while the loop runs come well within the timeout
        times = [t_of(ready)] + [t_of(k) for k in kicks]
        gaps = [b - a for a, b in zip(times, times[1:])]
        assert all(g >= timeout_s / 2 for g in gaps), gaps
        assert all(g < timeout_s for g in gaps[1:]), gaps  # the first waits for the SITL to start
        counts = [passes(k) for k in kicks]
        assert all(b > a for a, b in zip(counts, counts[1:])), counts

        stack.suspend_sitl()  # in lockstep the loop runs on the SITL's messages: this stalls it
        last_kick = kicks[-1]
        while True:  # act as systemd does: fire when a timeout has passed since the last kick
            m = next_message()
            if m.get("WATCHDOG") == "1":
                last_kick = m  # a kick from passes made before the SITL stopped
                continue
            if t_of(m) - t_of(last_kick) > timeout_s:
                break
        stalled = [m for m in messages if t_of(m) > t_of(last_kick)]
        assert stalled and all("GNC loop idle for" in m.get("STATUS", "") for m in stalled), stalled
        frozen = {passes(m) for m in stalled}
        assert len(frozen) == 1, frozen  # the loop made no pass while the watchdog ran out

        stack.resume_sitl()  # the loop runs again: so do the kicks, counting from where it stopped
        while True:
            m = next_message()
            if m.get("WATCHDOG") == "1":
                assert passes(m) > frozen.pop()
                break

        assert stack.daemon is not None
        stack.daemon.send_signal(signal.SIGTERM)
        while next_message().get("STOPPING") != "1":
            pass
        assert stop_process(stack.daemon) == 0
    finally:
        stack.stop()
        sock.close()
