"""What the daemon tells a :class:`~uvpilot.supervisor.supervisor.Supervisor`, and what it is told to do.

Events are what happened (a message arrived, a period elapsed, an answer came or did not);
actions are what the daemon must do with its links, clock and logs. Both are small frozen
values, so a test can step a supervisor through a flight with no socket and no clock.
MAVLink messages travel inside them as pymavlink message objects, as they do through the
mission server and the autopilot adapters.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Union

from uvpilot.supervisor.failsafe import FailsafeDecision

__all__ = [
    "FromGcs", "FromAutopilot", "ControlTick", "MonitorTick", "TelemetryTick", "FailsafeDecided",
    "AutopilotAnswered", "AutopilotSilent", "MissionLoaded", "ShuttingDown", "FromPeer", "NeighboursWaited",
    "Event", "SendGcs", "SendAutopilot", "AnswerGcs", "AwaitAutopilotAck", "StatusText", "PersistMission",
    "RecordGncRow", "LogLine", "Counted", "SendPeers", "AwaitNeighbours", "Resynthesize", "Action",
]


# ------------------------------------------------------------------ events
@dataclass(frozen=True)
class FromGcs:
    """A decoded message from a ground station (HEARTBEAT, MISSION_*, COMMAND_*, SET_MODE, ...)."""

    msg: Any


@dataclass(frozen=True)
class FromAutopilot:
    """A decoded message from the autopilot link (in lockstep a new navigation frame is stepped at once)."""

    msg: Any


@dataclass(frozen=True)
class ControlTick:
    """One period of the real-time GNC loop elapsed (not sent in lockstep)."""

    dt_s: float


@dataclass(frozen=True)
class MonitorTick:
    """The 0.1 s supervision period: failsafes, adapter housekeeping, mission timeouts, the companion HEARTBEAT."""


@dataclass(frozen=True)
class TelemetryTick:
    """Time to send the telemetry streams that are due."""


@dataclass(frozen=True)
class FailsafeDecided:
    """A failsafe decision to act on (the monitor's own, stepped on :class:`MonitorTick`, arrives the same way)."""

    decision: FailsafeDecision


@dataclass(frozen=True)
class AutopilotAnswered:
    """The autopilot's COMMAND_ACK for ``command`` arrived while :class:`AwaitAutopilotAck` waited on it."""

    command: int


@dataclass(frozen=True)
class AutopilotSilent:
    """No COMMAND_ACK for ``command`` within the :class:`AwaitAutopilotAck` timeout."""

    command: int


@dataclass(frozen=True)
class MissionLoaded:
    """The mission store's content at start-up (``error``: it was not restored).

    ``report`` says what was restored (``12-item mission saved ... for usv sysid 1``) or, with
    ``error``, what became of the file.
    """

    items: tuple[Any, ...] = ()
    current_seq: int = 0
    fence: tuple[Any, ...] = ()
    error: bool = False
    report: str = ""


@dataclass(frozen=True)
class ShuttingDown:
    """The daemon is stopping: make the vehicle safe and say so."""


@dataclass(frozen=True)
class FromPeer:
    """A decoded message from a formation peer link (another member's GLOBAL_POSITION_INT, ATTITUDE, ...)."""

    msg: Any


@dataclass(frozen=True)
class NeighboursWaited:
    """The :class:`AwaitNeighbours` of frame ``frame_ms`` is over: the neighbours' states came, or its bound passed."""

    frame_ms: int


Event = Union[FromGcs, FromAutopilot, ControlTick, MonitorTick, TelemetryTick, FailsafeDecided,
              AutopilotAnswered, AutopilotSilent, MissionLoaded, ShuttingDown, FromPeer, NeighboursWaited]


# ------------------------------------------------------------------ actions
@dataclass(frozen=True)
class SendGcs:
    """Send ``msg`` on the ground-station link."""

    msg: Any


@dataclass(frozen=True)
class SendAutopilot:
    """Send ``msgs`` on the autopilot link, in order."""

    msgs: tuple[Any, ...]


@dataclass(frozen=True)
class AnswerGcs:
    """The COMMAND_ACK of one ground-station command (counted by the daemon: refused unless ACCEPTED)."""

    command: int
    result: int
    target_system: int
    target_component: int


@dataclass(frozen=True)
class AwaitAutopilotAck:
    """Wait up to ``timeout_s`` for the autopilot's COMMAND_ACK of ``command``, then report it.

    The daemon answers with :class:`AutopilotAnswered` or :class:`AutopilotSilent`; the
    ground-station command waiting on it is answered then, and no other ground-station
    message is handled meanwhile (as a firmware answers one command at a time).
    """

    command: int
    timeout_s: float


@dataclass(frozen=True)
class StatusText:
    """A STATUSTEXT to the ground stations, logged too; longer than 50 bytes it goes out in chunks
    (:func:`uvpilot.mavlink.statustext.statustext_messages`)."""

    severity: int
    text: str


@dataclass(frozen=True)
class PersistMission:
    """The mission, its current item or the fence changed: store them (off the control loop)."""


@dataclass(frozen=True)
class RecordGncRow:
    """One row of the GNC signal table (CSV), stamped by the daemon's clock."""

    row: dict[str, float]


@dataclass(frozen=True)
class LogLine:
    """A line for the service log (``level`` as :mod:`logging`'s)."""

    level: int
    text: str


@dataclass(frozen=True)
class Counted:
    """One more of the daemon's counter ``name`` (``gnc_steps``, ``autopilot_losses``)."""

    name: str


@dataclass(frozen=True)
class SendPeers:
    """Send ``msgs`` (this vehicle's state) on every formation peer link, in order."""

    msgs: tuple[Any, ...]


@dataclass(frozen=True)
class AwaitNeighbours:
    """Lockstep FOLLOW: the step of frame ``frame_ms`` waits for the neighbours' states of that frame.

    The daemon delivers :class:`NeighboursWaited` as soon as
    :meth:`~uvpilot.supervisor.supervisor.Supervisor.neighbours_ready` says they are all in,
    or after ``timeout_s`` (those still missing are then simply not fresh).
    """

    frame_ms: int
    timeout_s: float


@dataclass(frozen=True)
class Redesign:
    """A parameter set that needs a new LMI design: solve ``config``'s off the loop while the present design
    flies, then hand over (``previous``: the configuration to fall back to if it cannot be solved)."""

    name: str
    value: float
    config: Any
    previous: Any


@dataclass(frozen=True)
class Resynthesize:
    """A fault estimate has settled: solve the law's re-design for it off the loop while the present gain
    flies, then hand it to the pipeline (``request``: a :class:`uvpilot.vehicles.resynthesis.ResynthesisRequest`)."""

    request: Any


Action = Union[SendGcs, SendAutopilot, AnswerGcs, AwaitAutopilotAck, StatusText, PersistMission, RecordGncRow,
               LogLine, Counted, SendPeers, AwaitNeighbours, Redesign, Resynthesize]
