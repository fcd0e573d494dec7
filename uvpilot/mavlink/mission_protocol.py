"""The MAVLink mission protocol as two sans-IO state machines.

:class:`MissionServer` is the vehicle side (it stores the mission and answers
uploads, downloads, clears and set-current); :class:`MissionClient` is the
ground-station side. Neither touches a socket or a clock: messages go in
through ``handle(msg, now_s, ...)``, timeouts are driven by ``poll(now_s)``,
and both return the messages to send.

Two mission types are served: the flight plan (MAV_MISSION_TYPE_MISSION) and the
geofence (MAV_MISSION_TYPE_FENCE, items checked by :mod:`uvpilot.mavlink.fence_items`),
stored apart, each with its own revision; rally points and any other type are answered
with MAV_MISSION_UNSUPPORTED. MISSION_CLEAR_ALL with MAV_MISSION_TYPE_ALL clears both.

The recommended protocol values are the defaults: 1500 ms for a response,
250 ms for a mission item, 5 retries.

References
----------
MAVLink mission protocol, https://mavlink.io/en/services/mission.html
(operations, "Timeouts and Retries", "Canceling Operations", "Errors/Completion").
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.fence_items import check_fence, check_fence_item
from uvpilot.mavlink.mission_item import ItemEncodingError, MissionItem, item_description
from uvpilot.mavlink.statustext import StatusTextIds, statustext_messages

__all__ = [
    "MissionProtocolParams",
    "MissionEvent",
    "MissionServer",
    "MissionClient",
]

Msg = mavlink2.MAVLink_message

_ACCEPTED = mavlink2.MAV_MISSION_ACCEPTED
_CANCELLED = mavlink2.MAV_MISSION_OPERATION_CANCELLED
_MISSION = mavlink2.MAV_MISSION_TYPE_MISSION
_FENCE = mavlink2.MAV_MISSION_TYPE_FENCE
_ALL = mavlink2.MAV_MISSION_TYPE_ALL
_SERVED = (_MISSION, _FENCE)


@dataclass(frozen=True)
class MissionProtocolParams:
    """Timing and size limits of the mission protocol.

    Parameters
    ----------
    timeout_s:
        Wait for a response (MISSION_REQUEST after MISSION_COUNT, MISSION_COUNT
        after MISSION_REQUEST_LIST, MISSION_ACK) before resending; 1.5 s recommended.
    item_timeout_s:
        Wait for a MISSION_ITEM(_INT) before re-requesting it; 0.25 s recommended.
    retries:
        Resends of one message before the operation is cancelled; 5 recommended.
    max_items:
        Largest mission the server accepts (MISSION_COUNT above it gets NO_SPACE).
    """

    timeout_s: float = 1.5
    item_timeout_s: float = 0.25
    retries: int = 5
    max_items: int = 10_000

    def __post_init__(self) -> None:
        if not (self.timeout_s > 0 and self.item_timeout_s > 0):
            raise ValueError("timeout_s and item_timeout_s must be > 0 s")
        if self.retries < 0:
            raise ValueError(f"retries must be >= 0, got {self.retries}")
        if not 0 <= self.max_items <= 0xFFFF:
            raise ValueError(f"max_items must be in [0, 65535] (MISSION_COUNT is a uint16), got {self.max_items}")


@dataclass(frozen=True)
class MissionEvent:
    """Something the daemon should know about the stored mission.

    ``kind`` is one of ``"uploaded"``, ``"cleared"``, ``"seeded"``,
    ``"current"`` (current item changed) or ``"upload_failed"`` (the previous
    mission was kept; ``result`` says why). ``mission_type`` says which store it is
    about (MISSION or FENCE); ``revision`` is that store's.
    """

    kind: str
    t_s: float
    revision: int
    result: int = _ACCEPTED
    peer: tuple[int, int] = (0, 0)
    mission_type: int = _MISSION


def _result_name(result: int) -> str:
    entry = mavlink2.enums["MAV_MISSION_RESULT"].get(result)
    return entry.name if entry is not None else str(result)


def _addressed_to(msg: Msg, system_id: int, component_id: int) -> bool:
    """True if ``msg`` targets us or broadcasts (0); messages without a target count as broadcast."""
    ts = getattr(msg, "target_system", 0)
    tc = getattr(msg, "target_component", 0)
    return ts in (0, system_id) and tc in (0, component_id)


@dataclass
class _Upload:
    peer: tuple[int, int]
    count: int
    received: list[MissionItem] = field(default_factory=list)
    deadline_s: float = 0.0
    tries: int = 0
    float_requests: bool = False  # the uploader speaks the deprecated MISSION_REQUEST/MISSION_ITEM
    mission_type: int = _MISSION

    @property
    def next_seq(self) -> int:
        return len(self.received)


@dataclass
class _Download:
    items: tuple[MissionItem, ...]
    deadline_s: float


@dataclass
class _LastAck:
    peer: tuple[int, int]
    item: MissionItem
    result: int
    expires_s: float


class MissionServer:
    """Vehicle side of the mission protocol: the flight plan and the geofence.

    Parameters
    ----------
    system_id, component_id:
        Our ids; messages addressed to other ids (not 0) are ignored.
    accept_item:
        Checks each uploaded item, returns a MAV_MISSION_RESULT; anything but
        MAV_MISSION_ACCEPTED aborts the upload with that result.
    params:
        Timeouts and limits.
    items:
        A stored mission to start with (same as :meth:`seed`).
    float_item_replies:
        Answer the deprecated MISSION_REQUEST with the deprecated float
        MISSION_ITEM (what pre-2020 autopilots did). By default it is answered
        with MISSION_ITEM_INT, as the current protocol page asks.
    home_item:
        Item 0 is ArduPilot's home (:mod:`uvpilot.mavlink.mission_items`): it is
        stored and downloaded like any item (the server never rewrites it), and
        left out of MISSION_CURRENT's ``total``, as the message's definition asks
        of an autopilot that keeps its home in the mission.

    Notes
    -----
    A new mission replaces the stored one only when its last item has been
    accepted; cancelled, timed-out or rejected uploads leave the stored mission
    untouched. ``revision`` counts accepted changes (upload, clear, seed).
    The same holds for the fence (``fence_items``, ``fence_revision``): each fence
    item is checked on arrival and the whole fence once its last item is in
    (:func:`uvpilot.mavlink.fence_items.check_fence`); one upload of either type
    runs at a time.
    """

    def __init__(
        self,
        system_id: int,
        component_id: int,
        accept_item: Callable[[MissionItem], int],
        params: MissionProtocolParams = MissionProtocolParams(),
        *,
        items: Sequence[MissionItem] = (),
        float_item_replies: bool = False,
        home_item: bool = False,
    ) -> None:
        self.system_id = system_id
        self.component_id = component_id
        self.params = params
        self._accept_item = accept_item
        self._float_item_replies = float_item_replies
        self._home_item = home_item
        self._items: tuple[MissionItem, ...] = ()
        self._current_seq = 0
        self._revision = 0
        self._fence: tuple[MissionItem, ...] = ()
        self._fence_revision = 0
        self._upload: _Upload | None = None
        self._downloads: dict[tuple[tuple[int, int], int], _Download] = {}
        self._last_ack: _LastAck | None = None
        self._events: list[MissionEvent] = []
        self._statustext_ids = StatusTextIds()  # its texts fit one message (< 50 bytes); ids only if not
        self.accepted_uploads = 0
        if items:
            self.seed(items)

    # ------------------------------------------------------------------ state
    @property
    def items(self) -> tuple[MissionItem, ...]:
        """The stored mission, as uploaded."""
        return self._items

    @property
    def current_seq(self) -> int:
        return self._current_seq

    @property
    def revision(self) -> int:
        """Increments on every accepted change of the stored mission."""
        return self._revision

    @property
    def fence_items(self) -> tuple[MissionItem, ...]:
        """The stored geofence (MAV_MISSION_TYPE_FENCE items), as uploaded."""
        return self._fence

    @property
    def fence_revision(self) -> int:
        """Increments on every accepted change of the stored fence."""
        return self._fence_revision

    @property
    def upload_in_progress(self) -> bool:
        return self._upload is not None

    def pop_events(self) -> list[MissionEvent]:
        """Events since the last call, oldest first."""
        events, self._events = self._events, []
        return events

    def seed(self, items: Sequence[MissionItem], current_seq: int = 0, now_s: float = 0.0) -> None:
        """Install a stored mission without the protocol (e.g. read back from disk).

        Raises
        ------
        ValueError
            If the items are not numbered 0..N-1, are not flight-plan items, or
            ``current_seq`` is out of range.
        """
        items = tuple(items)
        for i, item in enumerate(items):
            if item.seq != i:
                raise ValueError(f"item {i} has seq {item.seq}; a mission is numbered 0..N-1")
            if item.mission_type != _MISSION:
                raise ValueError(f"item {i} has mission_type {item.mission_type}; only flight-plan missions are stored")
        if len(items) > self.params.max_items:
            raise ValueError(f"{len(items)} items exceed max_items = {self.params.max_items}")
        if items and not 0 <= current_seq < len(items) or (not items and current_seq != 0):
            raise ValueError(f"current_seq {current_seq} out of range for {len(items)} items")
        self._install(items, current_seq, "seeded", now_s, (0, 0))

    def seed_fence(self, items: Sequence[MissionItem], now_s: float = 0.0) -> None:
        """Install a stored fence without the protocol (e.g. read back from disk).

        Raises
        ------
        ValueError
            If the items are not numbered 0..N-1, are not FENCE items, or fail the fence check.
        """
        items = tuple(items)
        for i, item in enumerate(items):
            if item.seq != i or item.mission_type != _FENCE:
                raise ValueError(f"fence item {i}: seq {item.seq}, mission_type {item.mission_type}")
        result, why = check_fence(items)
        if result != _ACCEPTED:
            raise ValueError(f"invalid fence ({result}): {why}")
        self._install(items, 0, "seeded", now_s, (0, 0), _FENCE)

    def set_current(self, seq: int, now_s: float = 0.0) -> bool:
        """Make item ``seq`` current; False (and nothing changes) if out of range."""
        if not 0 <= seq < len(self._items):
            return False
        if seq != self._current_seq:
            self._current_seq = seq
            self._events.append(MissionEvent("current", now_s, self._revision))
        return True

    def mission_current_msg(self, mission_state: int | None = None) -> mavlink2.MAVLink_mission_current_message:
        """MISSION_CURRENT for the stored mission (streamed by the daemon, sent on change)."""
        if mission_state is None:
            mission_state = (mavlink2.MISSION_STATE_NOT_STARTED if self._items
                             else mavlink2.MISSION_STATE_NO_MISSION)
        total = len(self._items) - (1 if self._home_item and self._items else 0)
        return mavlink2.MAVLink_mission_current_message(self._current_seq, total, mission_state, 0)

    # --------------------------------------------------------------- protocol
    def handle(self, msg: Msg, now_s: float, src_system: int, src_component: int) -> list[Msg]:
        """Process one received message; returns the messages to send."""
        if not _addressed_to(msg, self.system_id, self.component_id):
            return []
        peer = (src_system, src_component)
        mtype = msg.get_type()
        handler = self._HANDLERS.get(mtype)
        if handler is None:
            return []
        return handler(self, msg, now_s, peer)

    def poll(self, now_s: float) -> list[Msg]:
        """Drive timeouts: re-request a missing item, cancel after ``retries``."""
        out: list[Msg] = []
        up = self._upload
        if up is not None and now_s >= up.deadline_s:
            if up.tries > self.params.retries:
                out += self._abort_upload(_CANCELLED, now_s)
            else:
                out.append(self._request(up, now_s))
        for peer in [p for p, d in self._downloads.items() if now_s >= d.deadline_s]:
            del self._downloads[peer]  # the GCS went quiet: forget its snapshot
        if self._last_ack is not None and now_s >= self._last_ack.expires_s:
            self._last_ack = None
        return out

    # ---------------------------------------------------------------- helpers
    def _ack(self, peer: tuple[int, int], result: int, mission_type: int = _MISSION) -> Msg:
        return mavlink2.MAVLink_mission_ack_message(peer[0], peer[1], result, mission_type)

    def _stored(self, mission_type: int) -> tuple[MissionItem, ...]:
        return self._fence if mission_type == _FENCE else self._items

    def _rev(self, mission_type: int) -> int:
        return self._fence_revision if mission_type == _FENCE else self._revision

    def _install(self, items: tuple[MissionItem, ...], current_seq: int, kind: str,
                 now_s: float, peer: tuple[int, int], mission_type: int = _MISSION) -> None:
        if mission_type == _FENCE:
            self._fence = items
            self._fence_revision += 1
        else:
            self._items = items
            self._current_seq = current_seq
            self._revision += 1
        self._events.append(MissionEvent(kind, now_s, self._rev(mission_type), _ACCEPTED, peer, mission_type))

    def _request(self, up: _Upload, now_s: float) -> Msg:
        up.tries += 1
        up.deadline_s = now_s + self.params.item_timeout_s
        cls = (mavlink2.MAVLink_mission_request_message if up.float_requests
               else mavlink2.MAVLink_mission_request_int_message)
        return cls(up.peer[0], up.peer[1], up.next_seq, up.mission_type)

    def _abort_upload(self, result: int, now_s: float) -> list[Msg]:
        up = self._upload
        assert up is not None
        self._upload = None
        self._events.append(MissionEvent("upload_failed", now_s, self._rev(up.mission_type), result, up.peer,
                                         up.mission_type))
        return [self._ack(up.peer, result, up.mission_type)]

    def _refusal(self, item: MissionItem, result: int) -> list[Msg]:
        """The STATUSTEXT that names a refused item, sent before the MISSION_ACK so a ground station can show why."""
        text = f"mission item {item.seq} refused: {item_description(item)}: {_result_name(result)}"
        return statustext_messages(mavlink2.MAV_SEVERITY_WARNING, text, self._statustext_ids)

    def _unsupported_type(self, msg: Msg, peer: tuple[int, int], allowed: tuple[int, ...] = _SERVED
                          ) -> list[Msg] | None:
        mission_type = int(getattr(msg, "mission_type", _MISSION))
        if mission_type not in allowed:
            return [self._ack(peer, mavlink2.MAV_MISSION_UNSUPPORTED, mission_type)]
        return None

    def _on_count(self, msg: Msg, now_s: float, peer: tuple[int, int]) -> list[Msg]:
        if (bad := self._unsupported_type(msg, peer)) is not None:
            return bad
        mtype = int(getattr(msg, "mission_type", _MISSION))
        count = int(msg.count)
        up = self._upload
        if up is not None and up.peer != peer:
            return [self._ack(peer, mavlink2.MAV_MISSION_DENIED, mtype)]  # busy with another GCS
        if up is not None and up.count == count and up.next_seq == 0 and up.mission_type == mtype:
            return [self._request(up, now_s)]  # the GCS resent MISSION_COUNT: our request was lost
        self._upload = None
        if count > self.params.max_items:
            self._events.append(MissionEvent("upload_failed", now_s, self._rev(mtype),
                                             mavlink2.MAV_MISSION_NO_SPACE, peer, mtype))
            return [self._ack(peer, mavlink2.MAV_MISSION_NO_SPACE, mtype)]
        if count == 0:
            self._install((), 0, "cleared", now_s, peer, mtype)  # an empty upload is a clear
            return [self._ack(peer, _ACCEPTED, mtype)]
        self._last_ack = None
        self._upload = _Upload(peer=peer, count=count, mission_type=mtype)
        return [self._request(self._upload, now_s)]

    def _on_item(self, msg: Msg, now_s: float, peer: tuple[int, int]) -> list[Msg]:
        up = self._upload
        if up is None or up.peer != peer:
            last = self._last_ack
            if last is not None and last.peer == peer and int(msg.seq) == last.item.seq:
                try:
                    if MissionItem.from_msg(msg) == last.item:
                        return [self._ack(peer, last.result, last.item.mission_type)]  # our final ACK was lost
                except (ItemEncodingError, ValueError):
                    return []
            return []
        if int(getattr(msg, "mission_type", _MISSION)) != up.mission_type:
            return self._abort_upload(mavlink2.MAV_MISSION_UNSUPPORTED, now_s)
        seq = int(msg.seq)
        if seq < up.next_seq:
            return []  # duplicate: the pending request timer covers the missing one
        if seq > up.next_seq:
            return [self._request(up, now_s)]  # out of sequence: ask again for the expected one
        try:
            item = MissionItem.from_msg(msg)
        except ItemEncodingError as exc:
            return self._abort_upload(exc.result, now_s)
        except ValueError:
            return self._abort_upload(mavlink2.MAV_MISSION_INVALID, now_s)
        fence = up.mission_type == _FENCE
        result = int(check_fence_item(item) if fence else self._accept_item(item))
        if result != _ACCEPTED:
            return self._refusal(item, result) + self._abort_upload(result, now_s)
        if msg.get_type() == "MISSION_ITEM":
            up.float_requests = True
        up.received.append(item)
        up.tries = 0
        if up.next_seq < up.count:
            return [self._request(up, now_s)]
        if fence:
            result, _why = check_fence(up.received)  # polygon runs can only be judged whole
            if result != _ACCEPTED:
                return self._abort_upload(result, now_s)
        self._upload = None
        self.accepted_uploads += 1
        self._install(tuple(up.received), 0, "uploaded", now_s, peer, up.mission_type)
        self._last_ack = _LastAck(peer, item, _ACCEPTED,
                                  now_s + self.params.timeout_s * (self.params.retries + 1))
        return [self._ack(peer, _ACCEPTED, up.mission_type)]

    def _on_request_list(self, msg: Msg, now_s: float, peer: tuple[int, int]) -> list[Msg]:
        if (bad := self._unsupported_type(msg, peer)) is not None:
            return bad
        mtype = int(getattr(msg, "mission_type", _MISSION))
        items = self._stored(mtype)
        self._downloads[(peer, mtype)] = _Download(items, self._download_deadline(now_s))
        return [mavlink2.MAVLink_mission_count_message(peer[0], peer[1], len(items), mtype)]

    def _download_deadline(self, now_s: float) -> float:
        return now_s + self.params.timeout_s * (self.params.retries + 1)

    def _on_request(self, msg: Msg, now_s: float, peer: tuple[int, int]) -> list[Msg]:
        if (bad := self._unsupported_type(msg, peer)) is not None:
            return bad
        mtype = int(getattr(msg, "mission_type", _MISSION))
        session = self._downloads.get((peer, mtype))
        items = session.items if session is not None else self._stored(mtype)
        if session is not None:
            session.deadline_s = self._download_deadline(now_s)
        seq = int(msg.seq)
        if not 0 <= seq < len(items):
            return [self._ack(peer, mavlink2.MAV_MISSION_INVALID_SEQUENCE, mtype)]
        item = items[seq]
        current = 1 if seq == self._current_seq and mtype == _MISSION else 0
        item = MissionItem(item.seq, item.frame, item.command, current, item.autocontinue, item.param1,
                           item.param2, item.param3, item.param4, item.x, item.y, item.z, item.mission_type)
        if msg.get_type() == "MISSION_REQUEST" and self._float_item_replies:
            return [item.to_float_msg(peer[0], peer[1])]
        return [item.to_msg(peer[0], peer[1])]

    def _on_ack(self, msg: Msg, now_s: float, peer: tuple[int, int]) -> list[Msg]:
        mtype = int(getattr(msg, "mission_type", _MISSION))
        if mtype not in _SERVED:
            return []
        self._downloads.pop((peer, mtype), None)  # the GCS's final ACK ends its download
        up = self._upload
        if up is not None and up.peer == peer and up.mission_type == mtype:
            self._upload = None  # the uploader cancelled or failed: keep the stored mission
            self._events.append(MissionEvent("upload_failed", now_s, self._rev(mtype), int(msg.type), peer, mtype))
        return []

    def _on_clear_all(self, msg: Msg, now_s: float, peer: tuple[int, int]) -> list[Msg]:
        if (bad := self._unsupported_type(msg, peer, _SERVED + (_ALL,))) is not None:
            return bad
        mtype = int(getattr(msg, "mission_type", _MISSION))
        up = self._upload
        if up is not None and up.peer == peer and mtype in (_ALL, up.mission_type):
            self._upload = None
        for t in (_SERVED if mtype == _ALL else (mtype,)):
            self._install((), 0, "cleared", now_s, peer, t)
        return [self._ack(peer, _ACCEPTED, mtype)]

    def _on_set_current(self, msg: Msg, now_s: float, peer: tuple[int, int]) -> list[Msg]:
        seq = int(msg.seq)
        if self.set_current(seq, now_s):
            return [self.mission_current_msg()]
        text = f"set current: no mission item {seq} ({len(self._items)} items)"
        return statustext_messages(mavlink2.MAV_SEVERITY_WARNING, text, self._statustext_ids)

    _HANDLERS: dict[str, Callable[["MissionServer", Msg, float, tuple[int, int]], list[Msg]]] = {
        "MISSION_COUNT": _on_count,
        "MISSION_ITEM_INT": _on_item,
        "MISSION_ITEM": _on_item,
        "MISSION_REQUEST_LIST": _on_request_list,
        "MISSION_REQUEST_INT": _on_request,
        "MISSION_REQUEST": _on_request,
        "MISSION_ACK": _on_ack,
        "MISSION_CLEAR_ALL": _on_clear_all,
        "MISSION_SET_CURRENT": _on_set_current,
    }


class MissionClient:
    """Ground-station side: one upload, download or clear at a time.

    Start an operation with :meth:`start_upload`, :meth:`start_download` or
    :meth:`start_clear`; feed every received message to :meth:`handle` and call
    :meth:`poll` at least every ``next_deadline_s``. When ``done`` is True,
    ``result`` holds the MAV_MISSION_RESULT (MAV_MISSION_OPERATION_CANCELLED
    when the vehicle stopped answering) and, after a download, ``items`` the
    mission.

    Parameters
    ----------
    target_system, target_component:
        The vehicle; messages from other systems are ignored.
    params:
        Timeouts and retries.
    system_id, component_id:
        Our ids, to ignore messages addressed to another GCS.
    use_int:
        False speaks the deprecated MISSION_REQUEST / MISSION_ITEM (float) only.
    """

    def __init__(
        self,
        target_system: int,
        target_component: int,
        params: MissionProtocolParams = MissionProtocolParams(),
        *,
        system_id: int = 255,
        component_id: int = mavlink2.MAV_COMP_ID_MISSIONPLANNER,
        use_int: bool = True,
    ) -> None:
        self.target_system = target_system
        self.target_component = target_component
        self.params = params
        self.system_id = system_id
        self.component_id = component_id
        self.use_int = use_int
        self.operation: str | None = None
        self.done = True
        self.result: int | None = None
        self.items: tuple[MissionItem, ...] = ()
        self._upload_items: tuple[MissionItem, ...] = ()
        self._last_sent: Msg | None = None
        self._requested = False
        self._count: int | None = None
        self._received: list[MissionItem] = []
        self._deadline_s: float | None = None
        self._tries = 0
        self.mission_type = _MISSION

    @property
    def next_deadline_s(self) -> float | None:
        """When :meth:`poll` next has work to do (None when idle)."""
        return None if self.done else self._deadline_s

    # ------------------------------------------------------------- operations
    def start_upload(self, items: Sequence[MissionItem], now_s: float, mission_type: int = _MISSION) -> list[Msg]:
        """Begin uploading ``items`` (numbered 0..N-1) as ``mission_type``; returns MISSION_COUNT."""
        items = tuple(items)
        for i, item in enumerate(items):
            if item.seq != i:
                raise ValueError(f"item {i} has seq {item.seq}; a mission is numbered 0..N-1")
        self._begin("upload", mission_type)
        self._upload_items = items
        self._requested = False
        return [self._send(mavlink2.MAVLink_mission_count_message(
            self.target_system, self.target_component, len(items), mission_type), now_s, self.params.timeout_s)]

    def start_download(self, now_s: float, mission_type: int = _MISSION) -> list[Msg]:
        """Begin downloading the vehicle's mission of ``mission_type``; returns MISSION_REQUEST_LIST."""
        self._begin("download", mission_type)
        self._count = None
        self._received = []
        return [self._send(mavlink2.MAVLink_mission_request_list_message(
            self.target_system, self.target_component, mission_type), now_s, self.params.timeout_s)]

    def start_clear(self, now_s: float, mission_type: int = _MISSION) -> list[Msg]:
        """Begin clearing the vehicle's mission of ``mission_type`` (or ALL); returns MISSION_CLEAR_ALL."""
        self._begin("clear", mission_type)
        return [self._send(mavlink2.MAVLink_mission_clear_all_message(
            self.target_system, self.target_component, mission_type), now_s, self.params.timeout_s)]

    def _begin(self, operation: str, mission_type: int = _MISSION) -> None:
        if not self.done:
            raise RuntimeError(f"a mission {self.operation} is still in progress")
        self.mission_type = mission_type
        self.operation = operation
        self.done = False
        self.result = None
        self._tries = 0

    def _send(self, msg: Msg, now_s: float, timeout_s: float) -> Msg:
        self._last_sent = msg
        self._tries += 1
        self._deadline_s = now_s + timeout_s
        return msg

    def _finish(self, result: int) -> None:
        self.done = True
        self.result = result
        self._deadline_s = None

    def _ack(self, result: int) -> Msg:
        return mavlink2.MAVLink_mission_ack_message(self.target_system, self.target_component, result,
                                                    self.mission_type)

    def _request(self, seq: int, now_s: float) -> Msg:
        cls = (mavlink2.MAVLink_mission_request_int_message if self.use_int
               else mavlink2.MAVLink_mission_request_message)
        return self._send(cls(self.target_system, self.target_component, seq, self.mission_type),
                          now_s, self.params.item_timeout_s)

    # --------------------------------------------------------------- protocol
    def handle(self, msg: Msg, now_s: float, src_system: int | None = None,
               src_component: int | None = None) -> list[Msg]:
        """Process one received message; returns the messages to send."""
        if self.done:
            return []
        src_system = msg.get_srcSystem() if src_system is None else src_system
        src_component = msg.get_srcComponent() if src_component is None else src_component
        if src_system != self.target_system:
            return []
        if self.target_component != 0 and src_component != self.target_component:
            return []
        if not _addressed_to(msg, self.system_id, self.component_id):
            return []
        if int(getattr(msg, "mission_type", _MISSION)) != self.mission_type:
            return []
        mtype = msg.get_type()
        if mtype == "MISSION_ACK":
            if self.operation == "download" and int(msg.type) == _ACCEPTED:
                return []  # an ACCEPTED ack is not an answer to a download request
            self._finish(int(msg.type))
            return []
        if self.operation == "upload" and mtype in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            return self._on_upload_request(msg, now_s)
        if self.operation == "download" and mtype == "MISSION_COUNT":
            return self._on_count(msg, now_s)
        if self.operation == "download" and mtype in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            return self._on_item(msg, now_s)
        return []

    def _on_upload_request(self, msg: Msg, now_s: float) -> list[Msg]:
        seq = int(msg.seq)
        if not 0 <= seq < len(self._upload_items):
            self._finish(mavlink2.MAV_MISSION_INVALID_SEQUENCE)
            return [self._ack(mavlink2.MAV_MISSION_INVALID_SEQUENCE)]
        self._requested = True
        self._tries = 0  # progress: the vehicle is driving the transfer
        item = self._upload_items[seq]
        float_item = not self.use_int or msg.get_type() == "MISSION_REQUEST"
        out = (item.to_float_msg if float_item else item.to_msg)(self.target_system, self.target_component)
        return [self._send(out, now_s, self.params.timeout_s)]

    def _on_count(self, msg: Msg, now_s: float) -> list[Msg]:
        count = int(msg.count)
        if self._count is not None:
            return []  # a second answer to a resent MISSION_REQUEST_LIST
        self._count = count
        self._tries = 0
        if count == 0:
            self.items = ()
            self._finish(_ACCEPTED)
            return [self._ack(_ACCEPTED)]
        return [self._request(0, now_s)]

    def _on_item(self, msg: Msg, now_s: float) -> list[Msg]:
        if self._count is None:
            return []
        seq = int(msg.seq)
        expected = len(self._received)
        if seq < expected:
            return []  # duplicate
        if seq > expected:
            self._tries = 0
            return [self._request(expected, now_s)]  # out of sequence: ask for the one we need
        try:
            item = MissionItem.from_msg(msg)
        except ItemEncodingError as exc:
            self._finish(exc.result)
            return [self._ack(exc.result)]
        self._received.append(item)
        self._tries = 0
        if len(self._received) < self._count:
            return [self._request(len(self._received), now_s)]
        self.items = tuple(self._received)
        self._finish(_ACCEPTED)
        return [self._ack(_ACCEPTED)]

    def poll(self, now_s: float) -> list[Msg]:
        """Resend the last message after its timeout; cancel after ``retries`` resends."""
        if self.done or self._deadline_s is None or now_s < self._deadline_s:
            return []
        if self._tries > self.params.retries:
            self._finish(_CANCELLED)
            return [self._ack(_CANCELLED)]
        assert self._last_sent is not None
        timeout = (self.params.item_timeout_s
                   if self._last_sent.get_type() in ("MISSION_REQUEST_INT", "MISSION_REQUEST")
                   else self.params.timeout_s)
        return [self._send(self._last_sent, now_s, timeout)]
