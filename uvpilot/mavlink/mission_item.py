"""One mission item as MISSION_ITEM_INT carries it.

A :class:`MissionItem` holds exactly what goes on the wire: ``x``/``y`` in the
integer encoding of the MAVLink mission protocol (degrees * 1e7 in global
frames, metres * 1e4 in local frames, the value as-is in MAV_FRAME_MISSION) and
``param1..param4``/``z`` rounded to float32. So an item that went through a
MAVLink round trip compares equal to the one that was sent.

References
----------
MAVLink mission protocol, "Frames & Positional Information",
https://mavlink.io/en/services/mission.html
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, fields

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.models.signals import to_f32

__all__ = [
    "item_description",
    "MissionItem",
    "ItemEncodingError",
    "GLOBAL_FRAMES_INT",
    "GLOBAL_FRAMES_FLOAT",
    "LOCAL_FRAMES",
    "int_frame_of",
    "float_frame_of",
]

#: global frames whose x/y are degrees * 1e7 in integer fields
GLOBAL_FRAMES_INT = frozenset({
    mavlink2.MAV_FRAME_GLOBAL_INT,
    mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    mavlink2.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
})
#: the float twins of the frames above (as used in the deprecated MISSION_ITEM)
GLOBAL_FRAMES_FLOAT = frozenset({
    mavlink2.MAV_FRAME_GLOBAL,
    mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink2.MAV_FRAME_GLOBAL_TERRAIN_ALT,
})
#: local frames whose x/y are metres * 1e4 in integer fields
LOCAL_FRAMES = frozenset({
    mavlink2.MAV_FRAME_LOCAL_NED,
    mavlink2.MAV_FRAME_LOCAL_ENU,
    mavlink2.MAV_FRAME_LOCAL_OFFSET_NED,
    mavlink2.MAV_FRAME_BODY_NED,
    mavlink2.MAV_FRAME_BODY_OFFSET_NED,
    mavlink2.MAV_FRAME_BODY_FRD,
    mavlink2.MAV_FRAME_LOCAL_FRD,
    mavlink2.MAV_FRAME_LOCAL_FLU,
})

_FLOAT_TO_INT_FRAME = {
    mavlink2.MAV_FRAME_GLOBAL: mavlink2.MAV_FRAME_GLOBAL_INT,
    mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT: mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    mavlink2.MAV_FRAME_GLOBAL_TERRAIN_ALT: mavlink2.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
}
_INT_TO_FLOAT_FRAME = {v: k for k, v in _FLOAT_TO_INT_FRAME.items()}

_DEG_E7 = 1e7
_M_E4 = 1e4
_INT32_MIN, _INT32_MAX = -(2**31), 2**31 - 1


def _enum_name(enum: str, value: int, prefix: str) -> str:
    entry = mavlink2.enums[enum].get(value)
    name = entry.name.removeprefix(prefix) if entry is not None else "unknown"
    return f"{name} ({value})"


def item_description(item: "MissionItem") -> str:
    """``NAV_TAKEOFF (22) in frame GLOBAL_RELATIVE_ALT_INT (6)``: an item's command and frame, for refusals."""
    return (f"{_enum_name('MAV_CMD', item.command, 'MAV_CMD_')} in frame "
            f"{_enum_name('MAV_FRAME', item.frame, 'MAV_FRAME_')}")


def int_frame_of(frame: int) -> int:
    """The frame an integer-encoded item uses for ``frame`` (GLOBAL -> GLOBAL_INT, ...)."""
    return _FLOAT_TO_INT_FRAME.get(frame, frame)


def float_frame_of(frame: int) -> int:
    """The frame a float MISSION_ITEM uses for ``frame`` (GLOBAL_INT -> GLOBAL, ...)."""
    return _INT_TO_FLOAT_FRAME.get(frame, frame)


def _scale_of(frame: int) -> float:
    """Integer-encoding scale of x/y in ``frame``: 1e7 global, 1e4 local, 1 otherwise."""
    if frame in GLOBAL_FRAMES_INT or frame in GLOBAL_FRAMES_FLOAT:
        return _DEG_E7
    if frame in LOCAL_FRAMES:
        return _M_E4
    return 1.0


class ItemEncodingError(ValueError):
    """A mission item's field cannot be represented; ``result`` is the MAV_MISSION_RESULT to report."""

    def __init__(self, message: str, result: int) -> None:
        super().__init__(message)
        self.result = result


def _same_f32(a: float, b: float) -> bool:
    # NaN is a legal "use default" value in several params, so NaN == NaN here
    return a == b or (math.isnan(a) and math.isnan(b))


def _hash_key(v: float) -> float:
    # one bit pattern per equality class: every NaN alike, -0.0 like 0.0
    if math.isnan(v):
        return math.nan
    return 0.0 if v == 0 else v


def _encode_xy(value: float, scale: float, name: str, result: int) -> int:
    if not math.isfinite(value):
        raise ItemEncodingError(f"{name} must be finite, got {value!r}", result)
    encoded = round(value * scale)
    if not _INT32_MIN <= encoded <= _INT32_MAX:
        raise ItemEncodingError(f"{name} = {value!r} does not fit the int32 encoding", result)
    return int(encoded)


@dataclass(frozen=True, eq=False)
class MissionItem:
    """A MISSION_ITEM_INT without its addressing (target system/component).

    ``param1..param4`` and ``z`` are rounded to float32 on construction; ``x``
    and ``y`` must be int32 and ``seq`` a uint16. Two items are equal when every
    field is equal, NaN params counting as equal to NaN.
    """

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int = mavlink2.MAV_MISSION_TYPE_MISSION

    def __post_init__(self) -> None:
        for name, hi in (("seq", 0xFFFF), ("command", 0xFFFF), ("frame", 0xFF), ("current", 0xFF),
                         ("autocontinue", 0xFF), ("mission_type", 0xFF)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= hi:
                raise ValueError(f"MissionItem.{name} must be an integer in [0, {hi}], got {v!r}")
        for name in ("x", "y"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not _INT32_MIN <= v <= _INT32_MAX:
                raise ValueError(f"MissionItem.{name} must be an int32 (the integer encoding), got {v!r}")
        for name in ("param1", "param2", "param3", "param4", "z"):
            object.__setattr__(self, name, to_f32(float(getattr(self, name))))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MissionItem):
            return NotImplemented
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, float):
                if not _same_f32(a, b):
                    return False
            elif a != b:
                return False
        return True

    def __hash__(self) -> int:
        # hash the float32 bit patterns so equal items (NaN included) hash alike
        floats = b"".join(struct.pack("<f", _hash_key(v))
                          for v in (self.param1, self.param2, self.param3, self.param4, self.z))
        return hash((self.seq, self.frame, self.command, self.current, self.autocontinue,
                     self.x, self.y, self.mission_type, floats))

    @property
    def position_scale(self) -> float:
        """What x/y were multiplied by: 1e7 (global), 1e4 (local) or 1 (frame-less)."""
        return _scale_of(self.frame)

    @staticmethod
    def from_msg(msg: mavlink2.MAVLink_message) -> "MissionItem":
        """Build from MISSION_ITEM_INT, or from the deprecated float MISSION_ITEM.

        A float item's x/y are encoded by its frame (degrees * 1e7 global,
        metres * 1e4 local, rounded to nearest). In both messages a global frame
        is stored as its ``_INT`` twin: MISSION_ITEM_INT may carry the plain
        global frames (the current spec deprecates the ``_INT`` ones, and
        MAVProxy sends Mission Planner's frame 3 as is), while its x/y are
        degrees * 1e7 either way.

        Raises
        ------
        ItemEncodingError
            For a float item whose x/y is NaN, infinite or outside int32 after
            scaling (``result`` is MAV_MISSION_INVALID_PARAM5_X / PARAM6_Y).
        TypeError
            For any other message type.
        """
        mtype = msg.get_type()
        mission_type = int(getattr(msg, "mission_type", 0))
        if mtype == "MISSION_ITEM_INT":
            x, y, frame = int(msg.x), int(msg.y), int_frame_of(int(msg.frame))
        elif mtype == "MISSION_ITEM":
            scale = _scale_of(int(msg.frame))
            x = _encode_xy(float(msg.x), scale, "x", mavlink2.MAV_MISSION_INVALID_PARAM5_X)
            y = _encode_xy(float(msg.y), scale, "y", mavlink2.MAV_MISSION_INVALID_PARAM6_Y)
            frame = int_frame_of(int(msg.frame))
        else:
            raise TypeError(f"expected MISSION_ITEM_INT or MISSION_ITEM, got {mtype}")
        return MissionItem(
            seq=int(msg.seq), frame=frame, command=int(msg.command), current=int(msg.current),
            autocontinue=int(msg.autocontinue), param1=float(msg.param1), param2=float(msg.param2),
            param3=float(msg.param3), param4=float(msg.param4), x=x, y=y, z=float(msg.z),
            mission_type=mission_type,
        )

    def to_msg(self, target_system: int, target_component: int) -> mavlink2.MAVLink_mission_item_int_message:
        """The MISSION_ITEM_INT that carries this item to a target."""
        return mavlink2.MAVLink_mission_item_int_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4,
            self.x, self.y, self.z, self.mission_type,
        )

    def to_float_msg(self, target_system: int, target_component: int) -> mavlink2.MAVLink_mission_item_message:
        """The deprecated float MISSION_ITEM for this item (x/y decoded, frame made non-INT).

        Float32 x/y lose resolution: about 0.5 m in latitude/longitude at 45 deg.
        """
        scale = self.position_scale
        return mavlink2.MAVLink_mission_item_message(
            target_system, target_component, self.seq, float_frame_of(self.frame), self.command,
            self.current, self.autocontinue, self.param1, self.param2, self.param3, self.param4,
            self.x / scale, self.y / scale, self.z, self.mission_type,
        )
