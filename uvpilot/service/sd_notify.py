"""The daemon's side of systemd's service notification protocol, without libsystemd.

A service started by systemd with ``Type=notify`` finds the manager's socket in
``$NOTIFY_SOCKET``: an AF_UNIX datagram socket, in the Linux abstract namespace when the
name starts with ``@`` (sd_notify(3)). Each notification is one datagram of newline-separated
``NAME=value`` assignments. uvpilot sends

- ``READY=1`` once every vehicle's links are open and its designs are loaded,
- ``STATUS=...`` (one line that ``systemctl status`` shows) when what it would say changes,
- ``WATCHDOG=1`` when :class:`WatchdogKicks` says so: from the GNC loops' progress, never from a
  timer of its own, so a stalled loop stops the kicks and systemd restarts the service
  (``WatchdogSec=`` in deploy/uvpilot.service). A pass of a vehicle's GNC loop is one control
  tick in real time; in lockstep, where the loop runs on what the SITL sends, one message from
  the autopilot handled (a stopped SITL is a stalled loop, and a disarmed vehicle's loop still
  runs on the frames the SITL re-sends),
- ``STOPPING=1`` when it begins to shut down.

Every datagram also carries two of our own variables (sd_notify(3) lets a service send any
assignment; the manager ignores those it does not know): ``X_UVPILOT_MONOTONIC_S``, the
daemon's monotonic clock when it was sent, and ``X_UVPILOT_LOOP_PASSES``, each vehicle's count
of GNC loop passes so far (``sys1:812,sys2:790``). A test serving the socket itself reads the rule's
inputs from them instead of timing the datagrams' arrival.

Without ``$NOTIFY_SOCKET`` (a shell start) every call does nothing. ``$WATCHDOG_USEC`` is
honoured only when ``$WATCHDOG_PID`` is unset or names this process, as libsystemd's
``sd_watchdog_enabled`` does.
"""

from __future__ import annotations

import logging
import math
import socket
from collections.abc import Mapping, Sequence

__all__ = ["WatchdogKicks", "ServiceNotifier", "DaemonNotifications", "watchdog_interval_s", "clock_assignments"]

_log = logging.getLogger("uvpilot.daemon.notify")


def watchdog_interval_s(environ: Mapping[str, str], pid: int) -> float | None:
    """systemd's watchdog timeout from ``WATCHDOG_USEC``, s; None when there is none for process ``pid``.

    A value that is not a positive integer is treated as no watchdog (and logged), as is a
    ``WATCHDOG_PID`` that names another process (the variable was inherited, not meant for us).
    """
    raw = environ.get("WATCHDOG_USEC", "")
    if not raw:
        return None
    owner = environ.get("WATCHDOG_PID", "")
    if owner and owner != str(pid):
        return None
    try:
        usec = int(raw)
    except ValueError:
        usec = 0
    if usec <= 0:
        _log.warning("WATCHDOG_USEC=%r is not a positive number of microseconds: no watchdog", raw)
        return None
    return usec / 1e6


class WatchdogKicks:
    """When to send ``WATCHDOG=1``: the rule, pure (time and progress come in as arguments).

    A kick is due at a pass of some vehicle's GNC loop when

    - at least half the watchdog timeout has passed since the previous kick (or since
      :meth:`reset`), and
    - every vehicle that is still served has made at least one pass since the previous kick.

    So while the loops run, kicks come every ``timeout_s / 2`` plus at most the longest gap
    between passes (a loop period; in lockstep the SITL's 0.2 s re-send of an unanswered frame)
    and systemd, which waits ``timeout_s``, never fires; when one loop stops, its passes stop,
    the kicks stop, and systemd restarts the service at most ``timeout_s`` after the stall
    began. A vehicle that failed (made safe, no longer served) no longer holds the kicks back;
    the others keep the service alive.
    """

    def __init__(self, timeout_s: float, vehicles: Sequence[str]) -> None:
        if not timeout_s > 0:
            raise ValueError(f"the watchdog timeout must be > 0 s, got {timeout_s}")
        if not vehicles:
            raise ValueError("a watchdog watches at least one vehicle")
        self.timeout_s = float(timeout_s)
        self.vehicles = tuple(vehicles)
        self.passes: dict[str, int] = {}
        self._at_kick: dict[str, int] = {}
        self._served: set[str] = set()
        self.last_kick_s = -math.inf
        self.reset(-math.inf)

    @property
    def half_s(self) -> float:
        """The kick interval, s: half the timeout, as sd_watchdog_enabled(3) advises."""
        return self.timeout_s / 2.0

    def reset(self, now_s: float) -> None:
        """Start counting at ``now_s``: nothing run yet, the first kick due half a timeout after it."""
        self.passes = {v: 0 for v in self.vehicles}
        self._at_kick = dict(self.passes)
        self._served = set(self.vehicles)
        self.last_kick_s = now_s

    def drop(self, vehicle: str) -> None:
        """``vehicle`` is no longer served (its task failed): its loop no longer holds the kicks back."""
        self._served.discard(vehicle)

    def loop_ran(self, vehicle: str, now_s: float) -> bool:
        """``vehicle``'s GNC loop made one pass at ``now_s``; True when a kick is due now (and taken)."""
        self.passes[vehicle] += 1
        if now_s - self.last_kick_s < self.half_s or not self._served:
            return False
        if any(self.passes[v] == self._at_kick[v] for v in self._served):
            return False  # some loop has not run since the last kick
        self.last_kick_s = now_s
        self._at_kick = dict(self.passes)
        return True


class ServiceNotifier:
    """Sends notifications to ``$NOTIFY_SOCKET``; does nothing when there is no socket.

    Delivery never blocks and never raises: a manager that went away, or a full socket buffer,
    costs one logged warning (and the notification), never the control loop.
    """

    def __init__(self, address: str | None) -> None:
        self.address = address
        self._sock: socket.socket | None = None
        self._warned = False
        self.last_status = ""
        if not address:
            self.address = None
            return
        if address.startswith("@"):
            self._target: str | bytes = b"\0" + address[1:].encode()
        elif address.startswith("/"):
            self._target = address
        else:
            _log.warning("NOTIFY_SOCKET=%r is neither a path nor an abstract name (@...): not notifying", address)
            self.address = None
            return
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
        self._sock.setblocking(False)

    @classmethod
    def from_environ(cls, environ: Mapping[str, str]) -> "ServiceNotifier":
        return cls(environ.get("NOTIFY_SOCKET") or None)

    @property
    def enabled(self) -> bool:
        return self._sock is not None

    def send(self, *assignments: str) -> bool:
        """One datagram of ``assignments`` (``NAME=value``, one line each); True when it left."""
        if self._sock is None:
            return False
        for a in assignments:
            if "\n" in a or "=" not in a:
                raise ValueError(f"a notification assignment is one NAME=value line, got {a!r}")
        try:
            self._sock.sendto("\n".join(assignments).encode() + b"\n", self._target)
        except OSError as exc:
            if not self._warned:
                _log.warning("no service manager took a notification at %s: %s (told once; in the "
                             "image a health check listens there only while it runs)", self.address, exc)
                self._warned = True
            return False
        return True

    def status(self, text: str, *extra: str) -> bool:
        """``STATUS=text`` (one line: newlines become '; '), with ``extra`` assignments."""
        line = "; ".join(part for part in text.splitlines() if part)
        self.last_status = line
        return self.send(f"STATUS={line}", *extra)

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None


def clock_assignments(now_s: float, passes: Mapping[str, int]) -> tuple[str, str]:
    """Our own two variables: the daemon's monotonic time and each vehicle's GNC loop passes so far."""
    counts = ",".join(f"{name}:{n}" for name, n in passes.items())
    return f"X_UVPILOT_MONOTONIC_S={now_s:.6f}", f"X_UVPILOT_LOOP_PASSES={counts}"


class DaemonNotifications:
    """What the daemon tells systemd, from the hooks it calls: ready, each GNC loop pass, each monitor tick, stop.

    Holds the socket (:class:`ServiceNotifier`) and, when systemd asked for a watchdog, the kick
    rule (:class:`WatchdogKicks`). The status line is the vehicles' own lines (the daemon
    composes them) joined by ``; ``, plus ``<name>: GNC loop idle for N s`` for a vehicle whose
    loop has not run for half the watchdog timeout or more (in steps of 0.5 s, so a stall changes
    the line twice a second). A status is sent when its text changes.
    """

    def __init__(self, notifier: ServiceNotifier, vehicles: Sequence[str], watchdog_s: float | None) -> None:
        self.notifier = notifier
        self.vehicles = tuple(vehicles)
        self.kicks = WatchdogKicks(watchdog_s, self.vehicles) if watchdog_s is not None and notifier.enabled else None
        self._last_pass_s = {v: -math.inf for v in self.vehicles}
        self._passes = {v: 0 for v in self.vehicles}
        self._failed: set[str] = set()
        self.ready_sent = False

    @classmethod
    def from_environ(cls, environ: Mapping[str, str], pid: int, vehicles: Sequence[str]) -> "DaemonNotifications":
        return cls(ServiceNotifier.from_environ(environ), vehicles, watchdog_interval_s(environ, pid))

    @property
    def enabled(self) -> bool:
        return self.notifier.enabled

    def _clock(self, now_s: float) -> tuple[str, str]:
        return clock_assignments(now_s, self._passes)

    def ready(self, now_s: float, status: str) -> None:
        """``READY=1`` with the first status; the watchdog's first kick is due half a timeout from now."""
        for v in self.vehicles:
            self._last_pass_s[v] = now_s
        if self.kicks is not None:
            self.kicks.reset(now_s)
        self.ready_sent = True
        self.notifier.last_status = status = "; ".join(part for part in status.splitlines() if part)
        self.notifier.send("READY=1", f"STATUS={status}", *self._clock(now_s))

    def loop_ran(self, vehicle: str, now_s: float) -> None:
        """``vehicle``'s GNC loop made one pass: maybe the watchdog's kick."""
        self._passes[vehicle] += 1
        self._last_pass_s[vehicle] = now_s
        if self.kicks is not None and self.kicks.loop_ran(vehicle, now_s):
            self.notifier.send("WATCHDOG=1", *self._clock(now_s))

    def failed(self, vehicle: str) -> None:
        """``vehicle`` is no longer served: it no longer holds the watchdog back."""
        self._failed.add(vehicle)
        if self.kicks is not None:
            self.kicks.drop(vehicle)

    def stalls(self, now_s: float) -> list[str]:
        """The ``GNC loop idle for N s`` notes of the served vehicles whose loops stand still."""
        if self.kicks is None or not self.ready_sent:
            return []
        notes = []
        for v in self.vehicles:
            idle_s = now_s - self._last_pass_s[v]
            if v not in self._failed and idle_s >= self.kicks.half_s:
                notes.append(f"{v}: GNC loop idle for {math.floor(idle_s * 2.0) / 2.0:.1f} s")
        return notes

    def tick(self, now_s: float, lines: Sequence[str]) -> None:
        """The monitor's tick: the status now (``lines`` from the daemon, then the stalls), sent when it changed."""
        if not self.ready_sent or not self.notifier.enabled:
            return
        text = "; ".join([*lines, *self.stalls(now_s)])
        if text != self.notifier.last_status:
            self.notifier.status(text, *self._clock(now_s))

    def stopping(self, now_s: float) -> None:
        """``STOPPING=1``: the manager then waits for the exit instead of a watchdog kick."""
        self.notifier.send("STOPPING=1", "STATUS=stopping: thrust stopped, closing logs", *self._clock(now_s))

    def close(self) -> None:
        self.notifier.close()
