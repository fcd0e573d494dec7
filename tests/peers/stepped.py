"""A scripted firmware peer and uvpilot's supervisor in one process, on one stepped clock.

The daemon's part is done here as the daemon does it (uvpilot/service/daemon.py): the
supervisor's actions are carried out in order, what it sends the autopilot is packed as
the companion (its system id, component 191) and handed to the peer, what the peer sends
is decoded and handed back as ``FromAutopilot``; the control tick comes every GNC period,
the monitor tick every 0.1 s, a ground station's HEARTBEAT every second. An arm waits for
the autopilot's COMMAND_ACK (``AwaitAutopilotAck``) as the daemon's ``_wait_autopilot``
does. Only the clock differs: ``t`` advances by ``dt_s`` per step, so a run of minutes of
firmware time takes seconds and repeats exactly, and no test races a sleep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.configs import parse_config
from uvpilot.loading.missions import parse_mission
from uvpilot.mavlink.autopilots import build_autopilot
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.transport import dialect_module
from uvpilot.supervisor.events import (AnswerGcs, AutopilotAnswered, AutopilotSilent, AwaitAutopilotAck,
                                       ControlTick, FromAutopilot, FromGcs, MissionLoaded, MonitorTick,
                                       SendAutopilot, SendGcs, StatusText)
from uvpilot.supervisor.supervisor import Supervisor

_MONITOR_PERIOD_S = 0.1
_GCS_HEARTBEAT_PERIOD_S = 1.0


class _Outbox:
    """The peer's link: what it sends is packed into ``buf``."""

    def __init__(self) -> None:
        self.buf = bytearray()
        self.mav = mavlink2.MAVLink(self, srcSystem=1, srcComponent=1)

    def write(self, data: bytes) -> None:
        self.buf += data


@dataclass
class Seen:
    """What the ground station saw: STATUSTEXTs, COMMAND_ACKs (t, command, result), the mission's end."""

    texts: list[tuple[float, str]] = field(default_factory=list)
    acks: list[tuple[float, int, int]] = field(default_factory=list)
    reached: list[int] = field(default_factory=list)
    completed_t: float | None = None

    def results(self, command: int) -> list[int]:
        return [r for _, c, r in self.acks if c == command]

    def text_matching(self, part: str) -> list[str]:
        return [x for _, x in self.texts if part in x]


class SteppedRun:
    """The supervisor of ``config_yaml`` flying against ``peer`` (a FirmwarePeer class) in stepped time."""

    def __init__(self, config_yaml: str, vessel: Any, peer_cls: Any, peer_args: Any, dt_s: float = 0.01) -> None:
        self.cfg = parse_config(config_yaml, "stepped.yaml")
        self.sup = Supervisor(self.cfg, vessel, build_autopilot(self.cfg.adapter, self.cfg.rate_hz),
                              self.cfg.kind.pipeline(vessel, self.cfg))
        self.dt_s = dt_s
        self.k = 0
        self.outbox = _Outbox()
        self.peer = peer_cls(peer_args, link=self.outbox, clock=lambda: self.t)
        self._from_peer = dialect_module(self.sup.ap.dialect).MAVLink(None)  # as the daemon's autopilot link decodes
        self._companion = mavlink2.MAVLink(None, srcSystem=self.cfg.system_id,
                                           srcComponent=mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER)
        self._gcs = mavlink2.MAVLink(None, srcSystem=255, srcComponent=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
        self._to_peer = mavlink2.MAVLink(None)
        self._waits: dict[int, float] = {}  # command -> deadline of an AwaitAutopilotAck
        self._next_control_k = 0
        self._control_every = max(1, int(round(1.0 / (self.cfg.rate_hz * dt_s))))
        self._monitor_every = int(round(_MONITOR_PERIOD_S / dt_s))
        self._gcs_hb_every = int(round(_GCS_HEARTBEAT_PERIOD_S / dt_s))
        self._scheduled: list[tuple[float, Any]] = []
        self.seen = Seen()

    @property
    def t(self) -> float:
        return self.k * self.dt_s

    # ------------------------------------------------------------ the ground station's side
    def load_mission(self, mission_yaml: str) -> int:
        """The mission's items in the supervisor's store, as a restored mission (the upload protocol is tested
        elsewhere); the number of items."""
        items = mission_to_items(parse_mission(mission_yaml, "stepped-mission.yaml"))
        self._do(MissionLoaded(tuple(items), 0))
        return len(items)

    def command_at(self, t_s: float, command: int, *params: float) -> None:
        p = (list(params) + [0.0] * 7)[:7]
        self._scheduled.append((t_s, mavlink2.MAVLink_command_long_message(self.cfg.system_id, 1, command, 0, *p)))

    def _gcs_message(self, msg: Any) -> Any:
        return self._gcs.decode(bytearray(msg.pack(self._gcs)))

    # ------------------------------------------------------------ the daemon's part
    def _do(self, event: Any) -> None:
        self._execute(self.sup.handle(event, self.t))

    def _execute(self, actions: list[Any]) -> None:
        for a in actions:
            if isinstance(a, SendAutopilot):
                for m in a.msgs:
                    self.peer.receive(self._to_peer.decode(bytearray(m.pack(self._companion))))
            elif isinstance(a, SendGcs):
                self._seen_by_gcs(a.msg)
            elif isinstance(a, AnswerGcs):
                self.seen.acks.append((self.t, a.command, a.result))
            elif isinstance(a, StatusText):
                self.seen.texts.append((self.t, a.text))
            elif isinstance(a, AwaitAutopilotAck):
                self._waits[a.command] = self.t + a.timeout_s

    def _seen_by_gcs(self, msg: Any) -> None:
        mtype = msg.get_type()
        if mtype == "COMMAND_ACK":
            self.seen.acks.append((self.t, msg.command, msg.result))
        elif mtype == "MISSION_ITEM_REACHED" and msg.seq not in self.seen.reached:
            self.seen.reached.append(msg.seq)
        elif mtype == "MISSION_CURRENT" and msg.mission_state == mavlink2.MISSION_STATE_COMPLETE:
            if self.seen.completed_t is None:
                self.seen.completed_t = self.t

    def step(self) -> None:
        """One dt_s: the peer runs, its messages reach the supervisor, then the due ticks and commands."""
        self.k += 1
        self.peer.step()
        data, self.outbox.buf = bytes(self.outbox.buf), bytearray()
        for m in self._from_peer.parse_buffer(data) or []:
            self._do(FromAutopilot(m))
            if m.get_type() == "COMMAND_ACK" and m.command in self._waits and self.sup.ack_for_us(m):
                del self._waits[m.command]
                self._do(AutopilotAnswered(m.command))
        for command, deadline in list(self._waits.items()):
            if self.t > deadline:
                del self._waits[command]
                self._do(AutopilotSilent(command))
        if self.k % self._gcs_hb_every == 0:
            self._do(FromGcs(self._gcs_message(mavlink2.MAVLink_heartbeat_message(
                mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, mavlink2.MAV_STATE_ACTIVE, 3))))
        due = [m for t_s, m in self._scheduled if t_s <= self.t + 1e-9]
        self._scheduled = [(t_s, m) for t_s, m in self._scheduled if t_s > self.t + 1e-9]
        for m in due:
            self._do(FromGcs(self._gcs_message(m)))
        if self.k % self._control_every == 0:
            self._do(ControlTick(self._control_every * self.dt_s))
        if self.k % self._monitor_every == 0:
            self._do(MonitorTick())

    def run_until(self, t_end_s: float, *, until_complete: bool = True) -> None:
        while self.t < t_end_s - 1e-9 and not (until_complete and self.seen.completed_t is not None):
            self.step()


def speed_of(peer: Any) -> float:
    """The peer vehicle's speed over ground (m/s)."""
    return math.hypot(peer.vehicle.vn, peer.vehicle.ve)
