"""``uvpilot run --check-config``: everything a daemon start would load, loaded and checked, and nothing run.

For each vehicle it reads what :func:`uvpilot.cli` would hand the daemon (the configuration with
its vessel or airframe, signing key files and formation fleet, already read by
:func:`uvpilot.loading.formation_member.load_vehicle_config`), checks that the vehicles can
share one daemon, builds the vehicle's GNC pipeline with the synthesis cache in its
cached-only mode (:data:`uvpilot.control.synthesis_cache.CACHED_ONLY_ENV`: a design that is
not cached is named, not solved), and reads its stored mission as the daemon would restore
it. It opens no socket and writes nothing of the vehicle's: the stored mission is read from
a temporary copy of the state directory, so even a file the daemon would set aside stays
where it is.

Each vehicle gets one line (:func:`check_vehicle`); any problem is the loaders' error
(``FILE:LINE: field: what``), raised.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from uvpilot.config import ServiceConfig
from uvpilot.control.synthesis_cache import CACHED_ONLY_ENV, DesignNotCached, default_cache_dir
from uvpilot.service.mission_store import MissionStore

__all__ = ["check_vehicle", "designs_status", "stored_mission_status"]


@contextmanager
def _cached_only() -> Iterator[None]:
    """The synthesis cache answers from disk only while this holds (the command's own process)."""
    old = os.environ.get(CACHED_ONLY_ENV)
    os.environ[CACHED_ONLY_ENV] = "1"
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(CACHED_ONLY_ENV, None)
        else:
            os.environ[CACHED_ONLY_ENV] = old


def designs_status(cfg: ServiceConfig, params: object) -> str:
    """Whether a start would solve an LMI design: its pipeline built from the cache alone."""
    with _cached_only():
        try:
            cfg.kind.pipeline(params, cfg)
        except DesignNotCached as exc:
            return (f"designs: {exc}; the daemon solves it at start (a minute or more) and caches it, "
                    f"then any others the law needs")
    return f"designs: nothing to solve (every design the law needs is cached in {default_cache_dir()}, or it needs none)"


def stored_mission_status(cfg: ServiceConfig) -> str:
    """What the daemon would restore from the state directory, read from a copy of it."""
    if not cfg.state_dir:
        return "no state directory: no mission kept across restarts"
    state = Path(cfg.state_dir)
    if not state.is_dir():
        return f"state {state}: empty (created at start)"
    with tempfile.TemporaryDirectory(prefix="uvpilot-check-") as tmp:
        copy = Path(tmp) / "state"
        shutil.copytree(state, copy, symlinks=True)
        try:
            stored = MissionStore(copy).load()
        except ValueError as exc:
            return f"state {state}: stored mission would be set aside: {str(exc).replace(str(copy), str(state))}"
    if stored is None:
        return f"state {state}: no stored mission"
    fence = f", fence {len(stored.fence)} items" if stored.fence else ""
    return f"state {state}: restores {len(stored.items)} items (current {stored.current_seq}){fence}, in HOLD"


def check_vehicle(cfg: ServiceConfig) -> str:
    """One line: the vehicle, its links, loop, logs, stored mission and designs (raises on any error)."""
    params = cfg.kind.load_params(cfg.kind.params_name(cfg))
    signed = [name for name, link in (("autopilot", cfg.autopilot), ("gcs", cfg.gcs)) if link.signing_key_file]
    parts = [
        f"sys{cfg.system_id} {cfg.vehicle} ({cfg.kind.params_name(cfg)})",
        f"autopilot {cfg.adapter.kind} on {cfg.autopilot.url}",
        f"ground stations {cfg.gcs.url}",
        f"{'lockstep' if cfg.lockstep else 'real time'} at {cfg.rate_hz:g} Hz",
    ]
    if signed:
        parts.append("signed: " + ", ".join(signed))
    if cfg.formation is not None:
        parts.append(f"formation {cfg.formation.fleet} as {cfg.formation.member}")
    rot = cfg.log_rotation
    parts.append(f"logs {cfg.log_dir} (each file rotated past {rot.max_bytes} bytes, {rot.keep} parts kept)"
                 if cfg.log_dir else "no logs")
    parts.append(stored_mission_status(cfg))
    parts.append(designs_status(cfg, params))
    return f"{cfg.source}: ok: " + "; ".join(parts)
