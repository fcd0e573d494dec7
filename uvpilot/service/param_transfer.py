"""``uvpilot params dump|load FILE``: a running vehicle's parameters to and from a ground station's file.

Both talk to the vehicle over MAVLink as a ground station does (:mod:`uvpilot.mavlink.param_client`),
so they work on a daemon, and on any autopilot that speaks the parameter protocol. The file is
MAVProxy's ``NAME VALUE`` or QGroundControl's table (:mod:`uvpilot.loading.param_files`); ``load``
detects which, and sends only the values that differ from the vehicle's, each checked by the
vehicle (a refusal is printed with its reason and changes nothing).
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path
from typing import TextIO

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.param_files import mavproxy_text, qgc_text, read_param_file
from uvpilot.mavlink.param_client import fetch_params, set_param
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.service.ground_station import GCS_SYSTEM_ID, announce_and_wait
from uvpilot.wording import counted

__all__ = ["dump_params", "load_params", "format_for"]


def _f32(v: float) -> float:
    return struct.unpack("<f", struct.pack("<f", v))[0]


def format_for(path: str, fmt: str | None) -> str:
    """The file format: ``fmt``, else QGC's for a ``.params`` file, else MAVProxy's."""
    if fmt is not None:
        return fmt
    return "qgc" if Path(path).suffix == ".params" else "mavproxy"


async def _connect(url: str, target_system: int, timeout_s: float, out: TextIO):  # type: ignore[no-untyped-def]
    ep = await open_endpoint(url, source_system=GCS_SYSTEM_ID, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER,
                             name="gcs-client")
    hb = await announce_and_wait(ep, target_system, timeout_s)
    if hb is None:
        print(f"no HEARTBEAT from system {target_system} on {url} within {timeout_s:g} s", file=out)
        ep.close()
        return None
    return ep


async def dump_params(url: str, path: str, fmt: str | None = None, *, target_system: int = 1,
                      timeout_s: float = 10.0, out: TextIO = sys.stdout) -> int:
    """Write every parameter of ``target_system`` to ``path``; 0 when all came."""
    ep = await _connect(url, target_system, timeout_s, out)
    if ep is None:
        return 1
    try:
        try:
            params = await fetch_params(ep, target_system, timeout_s=timeout_s)
        except TimeoutError as exc:
            print(f"parameter download failed: {exc}", file=out)
            return 1
    finally:
        ep.close()
    values = {n: p.value for n, p in params.items()}
    kind = format_for(path, fmt)
    if kind == "qgc":
        text = qgc_text(values, {n: p.param_type for n, p in params.items()}, target_system, 1)
    else:
        text = mavproxy_text(values, frozenset(n for n, p in params.items()
                                               if p.param_type == mavlink2.MAV_PARAM_TYPE_INT32))
    Path(path).write_text(text)
    print(f"saved {counted(len(values), 'parameter')} of system {target_system} to {path} ({kind})", file=out)
    return 0


async def load_params(url: str, path: str, *, target_system: int = 1, timeout_s: float = 10.0,
                      out: TextIO = sys.stdout) -> int:
    """Set the values of ``path`` that differ from the vehicle's; 0 when every one was accepted."""
    kind, wanted = read_param_file(path)  # a bad file is reported before anything is sent
    ep = await _connect(url, target_system, timeout_s, out)
    if ep is None:
        return 1
    failed = changed = 0
    try:
        try:
            params = await fetch_params(ep, target_system, timeout_s=timeout_s)
        except TimeoutError as exc:
            print(f"parameter download failed: {exc}", file=out)
            return 1
        for name, value in wanted.items():
            now = params.get(name)
            if now is None:
                print(f"{name}: system {target_system} has no such parameter", file=out)
                failed += 1
                continue
            if _f32(value) == _f32(now.value):
                continue
            result = await set_param(ep, target_system, name, value)
            if result.accepted:
                changed += 1
                print(f"{name}: {now.value:g} -> {result.value:g}", file=out)
            else:
                failed += 1
                print(f"{name}: refused, still {now.value:g}: {result.reason}", file=out)
    finally:
        ep.close()
    print(f"loaded {counted(len(wanted), 'parameter')} from {path} ({kind}): {changed} changed, "
          f"{failed} refused or unknown", file=out)
    return 0 if failed == 0 else 1
