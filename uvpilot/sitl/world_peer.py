"""The SITL's loop: one or many vehicles, each a :class:`SitlPeer` on its own link, on one clock.

``uvpilot sitl`` serves one vehicle and ``uvpilot sitl --world FLEET`` every vehicle of a
fleet through the same loop: each vehicle answers its own link (its own system id,
HEARTBEAT, telemetry, commands); the world advances every vehicle together.

- Lockstep: the world advances one period when at least one vehicle is armed and every
  armed vehicle's demand for the present frame has arrived; a disarmed vehicle steps
  with its idle command. Until then each link's present frame is re-sent every 0.2 s.
  With one vehicle this is the single-vehicle rule: nothing advances while it is
  disarmed, and each step waits for its demand.
- Real time (``speedup``): the world advances every dt/speedup wall seconds, each
  vehicle under its latest demand while armed and the demand is fresh (1 s wall), else
  its idle command.

Each vehicle sends its HEARTBEAT every 0.2 s until it has heard its companion on its link
(:attr:`SitlPeer.heard`), then at the usual 1 Hz: a daemon that binds (udpin) learns the
SITL's address only from what the SITL sends, so the first beats are the ones that connect
them, and a daemon that came up just after the SITL's first beat should not wait a second.

The closest approaches between vehicles and to obstacles are kept as
:class:`uvpilot.sitl.world.SeparationMonitor` does in-process. Synchronous (pymavlink
and select): asyncio lives in service/ and mavlink/.
"""

from __future__ import annotations

import select
import time
from collections.abc import Callable, Sequence

from uvpilot.loading.fleet import Obstacle
from uvpilot.sitl.mavlink_peer import SitlPeer
from uvpilot.sitl.world import SeparationMonitor

__all__ = ["WorldPeer", "heartbeat_period_s", "next_beat_s", "ANNOUNCE_PERIOD_S", "HEARTBEAT_PERIOD_S"]

_RESEND_S = 0.2
_STALE_DEMAND_S = 1.0
#: a vehicle's HEARTBEAT period until its link has heard from its companion, and after
ANNOUNCE_PERIOD_S = 0.2
HEARTBEAT_PERIOD_S = 1.0


def next_beat_s(due_s: float, now_s: float, period_s: float) -> float:
    """When the HEARTBEAT after the one due at ``due_s`` and sent at ``now_s`` is due: on a fixed schedule, as
    a flight controller's scheduler beats, so a beat sent late does not push the next one later (scheduling
    from ``now_s`` made every period a little longer than ``period_s`` on a busy host, and a companion whose
    timeout is a few periods lost the link sooner); more than a period behind (a suspended process), the
    schedule starts again from now rather than sending the missed beats in a burst."""
    due = due_s + period_s
    return due if due > now_s else now_s + period_s


def heartbeat_period_s(heard: bool) -> float:
    """The HEARTBEAT period of a vehicle whose link has (``heard``) or has not yet heard its companion."""
    return HEARTBEAT_PERIOD_S if heard else ANNOUNCE_PERIOD_S


class WorldPeer:
    """Step ``peers`` (one per vehicle, each with its own connection) together until ``should_stop()``."""

    def __init__(self, peers: Sequence[SitlPeer], names: Sequence[str] | None = None,
                 obstacles: Sequence[Obstacle] = (), *, lockstep: bool, speedup: float = 1.0,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if not peers:
            raise ValueError("a world needs at least one vehicle")
        if not speedup > 0:
            raise ValueError("speedup must be > 0")
        periods = {p.vehicle.dt_ms for p in peers}
        if len(periods) != 1:
            raise ValueError(f"every vehicle of a world steps with one period; got {sorted(periods)} ms")
        self.peers = tuple(peers)
        self.lockstep = lockstep
        self.speedup = speedup
        self.clock = clock
        self.dt_s = self.peers[0].vehicle.dt_s
        self.separations = SeparationMonitor(names or [f"vehicle {p.sysid}" for p in self.peers], obstacles)
        self._note_separations()
        self._ready = [False] * len(self.peers)

    def _note_separations(self) -> None:
        t = self.peers[0].vehicle.t_s
        self.separations.update(t, [p.vehicle.position_ned_m() for p in self.peers])

    def _advance(self, commands: Sequence[object]) -> None:
        for peer, cmd in zip(self.peers, commands):
            peer.advance(cmd)
        self._note_separations()
        for peer in self.peers:
            peer.send_frame()

    def _lockstep_due(self) -> bool:
        armed = [p.armed for p in self.peers]
        return any(armed) and all(r for r, a in zip(self._ready, armed) if a)

    def _receive(self, timeout_s: float) -> None:
        """Wait up to ``timeout_s`` for any link, then handle every message that has come."""
        fds = {p.conn.fd: i for i, p in enumerate(self.peers) if getattr(p.conn, "fd", None) is not None}
        if fds:
            try:
                ready, _, _ = select.select(list(fds), [], [], max(0.0, timeout_s))
            except (OSError, ValueError):
                ready = list(fds)
            order = [fds[fd] for fd in ready]
        else:  # a connection without a descriptor: poll it
            order = list(range(len(self.peers)))
        for i in order:
            peer = self.peers[i]
            while (msg := peer.recv(0.0)) is not None:
                if peer.handle(msg):
                    self._ready[i] = True

    def run(self, should_stop: Callable[[], bool]) -> None:
        for peer in self.peers:
            peer.start()
        next_origin = self.clock()
        next_hb = [next_origin] * len(self.peers)  # each vehicle's next HEARTBEAT
        last_frame = self.clock()
        next_step = self.clock()
        step_wall = self.dt_s / self.speedup
        while not should_stop():
            now = self.clock()
            for i, peer in enumerate(self.peers):
                if now >= next_hb[i]:
                    peer.send_heartbeat()
                    next_hb[i] = next_beat_s(next_hb[i], now, heartbeat_period_s(peer.heard))
            if now >= next_origin:
                for peer in self.peers:
                    peer.send_origin()
                next_origin = now + 5.0
            if self.lockstep:
                if now - last_frame >= _RESEND_S:
                    for peer in self.peers:
                        peer.send_frame()
                    last_frame = now
                self._receive(min(_RESEND_S, min(next_hb) - now))
                if self._lockstep_due():
                    self._advance([p.demand if p.armed else p.idle() for p in self.peers])
                    self._ready = [False] * len(self.peers)
                    last_frame = self.clock()
            else:
                self._receive(max(0.0, min(next_step, *next_hb) - now))
                now = self.clock()
                if now >= next_step:
                    self._advance([p.demand if (p.armed and now - p.demand_wall_s <= _STALE_DEMAND_S) else p.idle()
                                   for p in self.peers])
                    next_step += step_wall
                    if next_step < now - 1.0:  # fell far behind (suspended): do not sprint to catch up
                        next_step = now + step_wall

    @property
    def t_s(self) -> float:
        return float(self.peers[0].vehicle.t_s)

    def stats_dict(self) -> dict[str, object]:
        """What ``uvpilot sitl`` prints when it stops: per vehicle, and the world's closest approaches."""
        sep = self.separations
        return {
            "sim_time_s": self.t_s,
            "vehicles": [{"system_id": p.sysid, "steps": p.stats.steps, "rx_packets": p.stats.rx_packets,
                          "rx_bad": p.stats.rx_bad, "demands": p.stats.demands,
                          "stale_demands": p.stats.stale_demands} for p in self.peers],
            "min_separation": None if sep.vehicles is None else sep.vehicles.as_dict(),
            "min_obstacle_clearance": None if sep.obstacle is None else sep.obstacle.as_dict(),
        }

