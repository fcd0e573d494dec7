"""Write an in-process run as a .tlog, as if the SITL and daemon had streamed it.

Each step becomes LOCAL_POSITION_NED and ATTITUDE (the vehicle), plus
NAV_CONTROLLER_OUTPUT and SERVO_OUTPUT_RAW (the GNC's decision), stamped with the
simulated time from a fixed epoch, so ``mavlogdump.py`` and MAVExplorer read a
``uvpilot sim`` run like a flight log.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink import telemetry
from uvpilot.mavlink.tlog import TlogWriter
from uvpilot.models.signals import NavState
from uvpilot.sitl.trace import Trace

__all__ = ["write_trace_tlog", "SIM_EPOCH_USEC"]

#: simulated time 0 is 2000-01-01T00:00:00Z in the log
SIM_EPOCH_USEC = 946_684_800 * 1_000_000


def _f(x: float) -> float:
    return 0.0 if not math.isfinite(x) else float(x)


def write_trace_tlog(trace: Trace, path: str | Path, *, system_id: int = 1) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    mav = mavlink2.MAVLink(None, srcSystem=system_id, srcComponent=1)
    cols = {n: trace.column(n) for n in trace.names}
    with TlogWriter(p) as tl:
        for i in range(len(trace)):
            t = float(cols["t_s"][i])
            t_ms = int(round(t * 1000))
            stamp = SIM_EPOCH_USEC + int(round(t * 1e6))
            nav = NavState(t, _f(cols["north_m"][i]), _f(cols["east_m"][i]), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                           _f(cols["psi_rad"][i]), 0.0, 0.0, _f(cols["r_rad_s"][i]))
            c, s = math.cos(nav.yaw_rad), math.sin(nav.yaw_rad)
            u, v = _f(cols["u_mps"][i]), _f(cols["v_mps"][i])
            nav = dataclasses.replace(nav, vn_mps=c * u - s * v, ve_mps=s * u + c * v)
            msgs = [
                telemetry.local_position_ned(nav),
                telemetry.attitude(nav),
                mavlink2.MAVLink_servo_output_raw_message(
                    (t_ms * 1000) & 0xFFFFFFFF, 0,
                    int(round(1500 + 500 * _f(cols["steering_cmd"][i]))), 0,
                    int(round(1500 + 500 * _f(cols["throttle_cmd"][i]))), 0, 0, 0, 0, 0),
            ]
            if math.isfinite(cols["xtrack_m"][i]):
                msgs.append(telemetry.nav_controller_output(_f(cols["psi_d_rad"][i]), 0.0, 0.0,
                                                            _f(cols["xtrack_m"][i])))
            for m in msgs:
                tl.write(m.pack(mav), stamp)
    return p
