"""Flight modes the daemon reports and accepts, and their custom-mode numbers.

The HEARTBEAT's autopilot field stays honest (MAV_AUTOPILOT_GENERIC), and ground
stations then guess a numbering of their own: pymavlink/MAVProxy (and Mission Planner)
read ``custom_mode`` with ArduPilot's table for the vehicle type, Rover's for
MAV_TYPE_SURFACE_BOAT; MAVSDK reads it as PX4's packed main/sub mode. No single number
is right for both, so the encoding of the *reported* mode is a setting
(``gcs.mode_encoding``):

==========  =================  ===============================================
uvpilot     ``ardupilot``      ``px4`` (main mode << 16 | sub mode << 24)
==========  =================  ===============================================
MANUAL      0  MANUAL          1 MANUAL, sub 0          -> 0x00010000
HOLD        4  HOLD            4 AUTO, sub 3 LOITER     -> 0x03040000
AUTO        10 AUTO            4 AUTO, sub 4 MISSION    -> 0x04040000
RTL         11 RTL             4 AUTO, sub 5 RTL        -> 0x05040000
GUIDED      15 GUIDED          6 OFFBOARD, sub 0        -> 0x00060000
FOLLOW      6  FOLLOW          4 AUTO, sub 8 FOLLOW_TARGET -> 0x08040000
LAND        (quadrotor only)   4 AUTO, sub 6 LAND       -> 0x06040000
==========  =================  ===============================================

Requests are decoded in both encodings, always, by :func:`decode_set_mode`. The
encodings cannot be told apart by the numbers alone below 2**16 (Rover's 1 ACRO is
PX4's main mode 1 MANUAL, Rover's 4 HOLD is PX4's main mode 4 AUTO, Rover's 6 FOLLOW is
PX4's 6 OFFBOARD), so the rule is: a custom mode of 2**16 or more is PX4's packed form;
a non-zero sub mode (DO_SET_MODE param3) means PX4's main/sub pair; otherwise the
number is Rover's. MAVProxy sends Rover numbers with param3 = 0, MAVSDK sends PX4's AUTO
with a non-zero sub mode, so both are read as meant. The price: PX4's main-only modes
(MANUAL, OFFBOARD) sent as DO_SET_MODE(param2 = main, param3 = 0) read as Rover's ACRO
(refused) and FOLLOW (a formation follower's mode, refused by a vehicle that is not one);
as SET_MODE's packed custom_mode they are understood.

Each vehicle kind brings its :class:`ModeTable` (the modes it has and its ArduPilot numbers);
for a quadrotor (MAV_TYPE_QUADROTOR) the ``ardupilot`` encoding is ArduCopter's table,
the one pymavlink picks for that type: MANUAL 0 (STABILIZE), AUTO 3, GUIDED 4, HOLD 5
(LOITER), RTL 6, LAND 9; the same decoding rule applies (Copter's numbers arrive with
param3 = 0).

For a fixed-wing (MAV_TYPE_FIXED_WING) it is ArduPlane's: MANUAL 0, AUTO 10, RTL 11, HOLD 12
(LOITER), GUIDED 15. ArduPlane has no FOLLOW mode (Plane/mode.h), and no number of its table is
free to give one without clashing with a future release, so a fixed-wing's FOLLOW is requested
in PX4's form only (AUTO.FOLLOW_TARGET: DO_SET_MODE p2 = 4, p3 = 8, or SET_MODE's packed value)
and reported in the ``ardupilot`` encoding as 15, GUIDED, the mode the firmware is in while the
companion steers it (:attr:`ModeTable.px4_only`).

HOLD, AUTO, GUIDED and RTL are flown, and LAND by a quadrotor (descend where it is, motors
idle on the ground); MANUAL, and LAND asked of a boat, are refused with MAV_RESULT_UNSUPPORTED.
FOLLOW (Rover's 6, from ArduPilot Rover's mode.h; PX4's nearest is AUTO.FOLLOW_TARGET, main 4
sub 8) flies the vehicle's place in a formation (:mod:`uvpilot.supervisor.formation_follow`);
a vehicle whose configuration names no follower's place refuses it. Copter's table has no
FOLLOW here (a quadrotor cannot fly a formation).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import IntEnum
from types import MappingProxyType

from pymavlink.dialects.v20 import common as mavlink2

__all__ = ["Mode", "ModeTable", "FLOWN_MODES", "MODE_ENCODINGS", "ROVER_MODES", "encode_custom_mode",
           "decode_set_mode"]

#: ``gcs.mode_encoding`` values; the first is the default
MODE_ENCODINGS = ("ardupilot", "px4")


class Mode(IntEnum):
    """uvpilot's modes; the values are ArduPilot Rover's numbers (the ``ardupilot`` encoding).

    LAND is a quadrotor's only (Rover has none; its value is ArduCopter's LAND, 9, and is
    not in Rover's table, where 9 is CIRCLE).
    """

    MANUAL = 0
    HOLD = 4
    FOLLOW = 6
    LAND = 9
    AUTO = 10
    RTL = 11
    GUIDED = 15


FLOWN_MODES = frozenset({Mode.HOLD, Mode.AUTO, Mode.GUIDED, Mode.RTL, Mode.LAND, Mode.FOLLOW})


@dataclass(frozen=True)
class ModeTable:
    """The modes a vehicle kind has and their ArduPilot ``custom_mode`` numbers (its firmware's table).

    ``ardupilot`` maps every mode of the kind that its firmware has to its number;
    ``px4_only`` maps a mode the firmware lacks to the number the ``ardupilot`` encoding
    reports it as (a mode of ``ardupilot``'s, whose number keeps meaning that mode in a
    request): such a mode is requested in PX4's form only. A mode in neither is not the
    kind's (a request for it is refused, a report of it is a programming error).
    """

    ardupilot: Mapping[Mode, int]
    px4_only: Mapping[Mode, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        numbers = list(self.ardupilot.values())
        if len(set(numbers)) != len(numbers):
            raise ValueError("two modes share an ArduPilot number")
        if set(self.px4_only) & set(self.ardupilot) or not set(self.px4_only.values()) <= set(numbers):
            raise ValueError("a PX4-only mode must be outside the ArduPilot table and reported as one of its numbers")
        object.__setattr__(self, "ardupilot", MappingProxyType(dict(self.ardupilot)))
        object.__setattr__(self, "px4_only", MappingProxyType(dict(self.px4_only)))

    @property
    def modes(self) -> frozenset[Mode]:
        return frozenset(self.ardupilot) | frozenset(self.px4_only)

    def reported_ardupilot(self, mode: Mode) -> int:
        """The number the ``ardupilot`` encoding shows ``mode`` as."""
        return self.ardupilot[mode] if mode in self.ardupilot else self.px4_only[mode]

    def from_ardupilot(self, number: int) -> Mode | None:
        return next((m for m, n in self.ardupilot.items() if n == number), None)


#: ArduPilot Rover's numbers (uvpilot's own values): every mode but LAND
ROVER_MODES = ModeTable({m: int(m) for m in Mode if m != Mode.LAND})

_PX4_MAIN_SHIFT = 16
_PX4_SUB_SHIFT = 24
_PX4_MAIN_MANUAL = 1
_PX4_MAIN_AUTO = 4
_PX4_MAIN_OFFBOARD = 6
_PX4_SUB_LOITER = 3
_PX4_SUB_MISSION = 4
_PX4_SUB_RTL = 5
_PX4_SUB_LAND = 6
_PX4_SUB_FOLLOW_TARGET = 8

_TO_PX4: dict[Mode, tuple[int, int]] = {
    Mode.MANUAL: (_PX4_MAIN_MANUAL, 0),
    Mode.HOLD: (_PX4_MAIN_AUTO, _PX4_SUB_LOITER),
    Mode.AUTO: (_PX4_MAIN_AUTO, _PX4_SUB_MISSION),
    Mode.RTL: (_PX4_MAIN_AUTO, _PX4_SUB_RTL),
    Mode.GUIDED: (_PX4_MAIN_OFFBOARD, 0),
    Mode.LAND: (_PX4_MAIN_AUTO, _PX4_SUB_LAND),
    Mode.FOLLOW: (_PX4_MAIN_AUTO, _PX4_SUB_FOLLOW_TARGET),
}
_FROM_PX4 = {pair: mode for mode, pair in _TO_PX4.items()}


def encode_custom_mode(mode: Mode, encoding: str, table: ModeTable = ROVER_MODES) -> int:
    """The HEARTBEAT ``custom_mode`` that shows ``mode`` in ``encoding``'s numbering.

    Parameters
    ----------
    mode:
        The daemon's mode.
    encoding:
        ``"ardupilot"`` (the vehicle's ArduPilot number) or ``"px4"`` (main mode in bits
        16-23, sub mode in bits 24-31).
    table:
        The vehicle kind's modes (``VehicleKind.modes``): Rover's for a boat, Copter's for
        a quadrotor.

    Raises
    ------
    ValueError
        An encoding not in :data:`MODE_ENCODINGS` or a mode the vehicle does not have.
    """
    if Mode(mode) not in table.modes:
        raise ValueError(f"this vehicle has no mode {Mode(mode).name}")
    if encoding == "ardupilot":
        return table.reported_ardupilot(Mode(mode))
    if encoding == "px4":
        main, sub = _TO_PX4[Mode(mode)]
        return (main << _PX4_MAIN_SHIFT) | (sub << _PX4_SUB_SHIFT)
    raise ValueError(f"unknown mode encoding {encoding!r}; expected one of {', '.join(MODE_ENCODINGS)}")


def decode_set_mode(base_mode: int, custom_mode: int, custom_sub_mode: int = 0,
                    table: ModeTable = ROVER_MODES) -> Mode | None:
    """The mode a SET_MODE or DO_SET_MODE asks for, in either encoding; None if none of ours.

    Parameters
    ----------
    base_mode:
        SET_MODE ``base_mode`` or DO_SET_MODE param1; without
        MAV_MODE_FLAG_CUSTOM_MODE_ENABLED the request names no custom mode.
    custom_mode:
        SET_MODE ``custom_mode`` or DO_SET_MODE param2: a Rover number, PX4's main
        mode, or PX4's packed ``main << 16 | sub << 24``.
    custom_sub_mode:
        DO_SET_MODE param3 (PX4's sub mode); 0 for SET_MODE.
    table:
        The vehicle kind's modes, whose ArduPilot numbers a plain number is read with.

    Returns
    -------
    Mode or None
        None for a request without the custom-mode flag, out-of-range numbers, a
        malformed packed value, or a mode this vehicle does not have.
    """
    if not base_mode & mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return None
    if not (0 <= custom_mode < 1 << 32 and 0 <= custom_sub_mode <= 0xFF):
        return None
    if custom_mode >= 1 << _PX4_MAIN_SHIFT:
        low, main, sub = custom_mode & 0xFFFF, (custom_mode >> _PX4_MAIN_SHIFT) & 0xFF, custom_mode >> _PX4_SUB_SHIFT
        if low or (custom_sub_mode and custom_sub_mode != sub):
            return None  # not PX4's packed form, or a param3 that contradicts it
        return _ours(_FROM_PX4.get((main, sub)), table)
    if custom_sub_mode:
        return _ours(_FROM_PX4.get((custom_mode, custom_sub_mode)), table)
    return table.from_ardupilot(custom_mode)


def _ours(mode: Mode | None, table: ModeTable) -> Mode | None:
    """``mode`` if the vehicle has it (PX4's numbering names a LAND a boat does not have)."""
    return mode if mode in table.modes else None
