"""``uvpilot run --check-config``: everything a daemon start would load, loaded and checked, and nothing run.

For each vehicle it reads what :func:`uvpilot.cli` would hand the daemon (the configuration with
its vessel or airframe, signing key files and formation fleet, already read by
:func:`uvpilot.loading.formation_member.load_vehicle_config`), checks that the vehicles can
share one daemon, builds the vehicle's GNC pipeline with the synthesis cache in its
cached-only mode (:data:`uvpilot.control.synthesis_cache.CACHED_ONLY_ENV`: a design that is
not cached is named, not solved) with the parameters a ground station set and the daemon
would restore, and reads its stored mission as the daemon would restore it. It opens no
socket and writes nothing of the vehicle's: the stored parameters and mission are read from a
temporary copy of the state directory, so even a file the daemon would set aside stays where
it is.

Each vehicle gets one line (:func:`check_vehicle`); any problem is the loaders' error
(``FILE:LINE: field: what``), raised.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

from uvpilot.config import ServiceConfig
from uvpilot.control.synthesis_cache import DesignNotCached, default_cache_dir
from uvpilot.service.design_worker import cached_only
from uvpilot.service.mission_store import MissionStore
from uvpilot.service.param_service import VehicleParameters

__all__ = ["check_vehicle", "designs_status", "stored_mission_status", "stored_params_status"]


def designs_status(cfg: ServiceConfig, params: object) -> str:
    """Whether a start would solve an LMI design: its pipeline built from the cache alone."""
    with cached_only():
        try:
            cfg.kind.pipeline(params, cfg)
        except DesignNotCached as exc:
            return (f"designs: {exc}; the daemon solves it at start (in a worker process, flying the kind's "
                    f"fallback law meanwhile where it has one) and caches it, then any others the law needs")
    return f"designs: nothing to solve (every design the law needs is cached in {default_cache_dir()}, or it needs none)"


@contextmanager
def _state_copy(cfg: ServiceConfig) -> Iterator[Path | None]:
    """A temporary copy of the vehicle's state directory (None when it has none, or it does not exist yet)."""
    if not cfg.state_dir or not Path(cfg.state_dir).is_dir():
        yield None
        return
    with tempfile.TemporaryDirectory(prefix="uvpilot-check-") as tmp:
        copy = Path(tmp) / "state"
        shutil.copytree(cfg.state_dir, copy, symlinks=True)
        yield copy


def _real(text: str, copy: Path, cfg: ServiceConfig) -> str:
    """``text`` with the copy's path put back to the state directory's."""
    return text.replace(str(copy), str(cfg.state_dir))


def stored_mission_status(cfg: ServiceConfig, copy: Path | None) -> str:
    """What the daemon would restore from the state directory, read from ``copy`` of it."""
    if not cfg.state_dir:
        return "no state directory: no mission kept across restarts"
    state = Path(cfg.state_dir)
    if copy is None:
        return f"state {state}: empty (created at start)"
    try:
        stored = MissionStore.for_config(replace(cfg, state_dir=str(copy))).load()
    except ValueError as exc:  # unreadable, or not this vehicle's: the daemon would set it aside
        return f"state {state}: stored mission would be set aside: {_real(str(exc), copy, cfg)}"
    if stored is None:
        return f"state {state}: no stored mission"
    fence = f", fence {len(stored.fence)} items" if stored.fence else ""
    return (f"state {state}: restores the {stored.describe()} (current {stored.current_seq}){fence}, "
            f"in HOLD")


def stored_params_status(cfg: ServiceConfig, copy: Path | None, params: object) -> tuple[ServiceConfig, str]:
    """The configuration with the parameters the daemon would restore (read from ``copy``), and what it says."""
    if copy is None:
        return cfg, "no stored parameters"
    vparams, restored = VehicleParameters.restore(replace(cfg, state_dir=str(copy)),
                                                  cfg.kind.speed_band_mps(params, cfg))
    told = "; ".join(_real(text, copy, cfg) for _, text in vparams.report) or "no stored parameters"
    return replace(restored, state_dir=cfg.state_dir), told


def check_vehicle(cfg: ServiceConfig) -> str:
    """One line: the vehicle, its links, loop, logs, stored mission and parameters, designs (raises on error)."""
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
    with _state_copy(cfg) as copy:
        parts.append(stored_mission_status(cfg, copy))
        tuned, told = stored_params_status(cfg, copy, params)
        parts.append(told)
    parts.append(designs_status(tuned, params))
    return f"{cfg.source}: ok: " + "; ".join(parts)
