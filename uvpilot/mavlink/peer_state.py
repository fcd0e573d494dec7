"""A vehicle's state on a peer link: GLOBAL_POSITION_INT and ATTITUDE, sent and paired again.

A formation member tells the others where it is with the two messages ArduPilot's Follow
mode reads from the vehicle it follows (FOLL_SYSID): GLOBAL_POSITION_INT (lat/lon degE7,
ground velocity cm/s) and ATTITUDE (yaw, yaw rate). :func:`peer_messages` packs the values
of :func:`uvpilot.formation.neighbour.messages_from_nav`, and :class:`PeerAssembler` pairs
what arrives again, by sender and ``time_boot_ms``, into the same
:class:`~uvpilot.formation.neighbour.PositionMessages`: the in-process world and a daemon
hand the decoder identical values.
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.formation.neighbour import PositionMessages

__all__ = ["peer_messages", "PeerAssembler"]


def peer_messages(pm: PositionMessages) -> tuple[Any, Any]:
    """ATTITUDE then GLOBAL_POSITION_INT carrying ``pm`` (roll, pitch, altitudes: 0, planar state only)."""
    hdg_cdeg = int(round(math.degrees(pm.yaw_rad) % 360.0 * 100)) % 36000
    att = mavlink2.MAVLink_attitude_message(pm.time_boot_ms, 0.0, 0.0, pm.yaw_rad, 0.0, 0.0, pm.yawspeed_rad_s)
    gpi = mavlink2.MAVLink_global_position_int_message(pm.time_boot_ms, pm.lat_e7, pm.lon_e7, 0, 0,
                                                       pm.vx_cm_s, pm.vy_cm_s, 0, hdg_cdeg)
    return att, gpi


class PeerAssembler:
    """Pairs each sender's ATTITUDE and GLOBAL_POSITION_INT of one ``time_boot_ms`` into PositionMessages."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self._att: dict[int, Any] = {}
        self._gpi: dict[int, Any] = {}

    def add(self, msg: Any) -> PositionMessages | None:
        """The pair this message completes, or None (another type, or its other half not here yet)."""
        mtype = msg.get_type()
        if mtype not in ("ATTITUDE", "GLOBAL_POSITION_INT"):
            return None
        sid = int(msg.get_srcSystem())
        (self._att if mtype == "ATTITUDE" else self._gpi)[sid] = msg
        att, gpi = self._att.get(sid), self._gpi.get(sid)
        if att is None or gpi is None or att.time_boot_ms != gpi.time_boot_ms:
            return None
        del self._att[sid], self._gpi[sid]
        if not (math.isfinite(att.yaw) and math.isfinite(att.yawspeed)):
            return None
        return PositionMessages(sid, int(gpi.time_boot_ms), int(gpi.lat), int(gpi.lon), int(gpi.vx), int(gpi.vy),
                                float(att.yaw), float(att.yawspeed))
