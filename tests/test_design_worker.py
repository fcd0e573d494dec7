"""A start whose design is not cached flies the fallback law, solves in a worker process and hands over.

The designs are the USV's adaptive FTC (4.3) and the quadrotor's Theorem 9 (4.4.5) on a fresh,
empty cache: real solves in a real spawned process, small enough to finish in a second or two.
"""

from __future__ import annotations

import asyncio
import logging
from pathlib import Path

import pytest

from conftest import config_text
from uvpilot.control.quad_baseline import QuadBaseline
from uvpilot.control.quad_lpv import QuadLpvController
from uvpilot.control.synthesis import count_solves
from uvpilot.control.synthesis_cache import CACHED_ONLY_ENV
from uvpilot.control.tracking import AdaptiveFtcTracking, LosHeadingController
from uvpilot.loading.configs import load_config
from uvpilot.service.daemon import Daemon, VehicleContext
from conftest import free_udp_ports

SHIPPED = Path(__file__).resolve().parents[1] / "uvpilot" / "shipped" / "config"


def _adaptive_config(tmp_path: Path) -> Path:
    ap, gcs = free_udp_ports(2)
    path = tmp_path / "service.yaml"
    path.write_text(config_text(ap_port=ap, gcs_port=gcs, log_dir=tmp_path / "logs", lockstep=False)
                    + "control: {law: adaptive-ftc}\n")
    return path


def test_uncached_design_flies_the_fallback_then_the_designed_law(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture) -> None:
    cache = tmp_path / "xdg-cache"
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache))
    cfg = load_config(_adaptive_config(tmp_path))
    params = cfg.kind.load_params(cfg.kind.params_name(cfg))
    with count_solves() as at_build:
        ctx = VehicleContext.build(cfg, params)
    assert at_build.total == 0  # the start solved nothing itself
    assert ctx.pending is not None and ctx.pending.fallback_law == "los-heading"
    assert "is not cached in" in ctx.pending.reason
    gnc = ctx.supervisor.gnc.pipeline
    assert isinstance(gnc.controller, LosHeadingController)
    assert not (cache / "uvpilot" / "synthesis").exists()
    daemon = Daemon([ctx])

    async def run() -> int:
        ticks = 0
        done = asyncio.Event()

        async def loop_ticks() -> None:  # stands for the GNC loop: it must run while the design is solved
            nonlocal ticks
            while not done.is_set():
                ticks += 1
                await asyncio.sleep(0)

        ticker = asyncio.create_task(loop_ticks())
        with count_solves() as on_loop:
            await daemon._solve_design(ctx)
        done.set()
        await ticker
        assert on_loop.total == 0  # every solve ran in the worker process
        return ticks

    with caplog.at_level(logging.INFO, logger="uvpilot.daemon"):
        ticks = asyncio.run(run())
    assert ticks > 1
    assert ctx.pending is None and ctx.design_worker is None
    assert isinstance(gnc.controller, AdaptiveFtcTracking)
    assert len(list((cache / "uvpilot" / "synthesis").glob("*.npz"))) == 2  # Theorem 5 and (165)
    text = caplog.text
    assert "design not cached, flying los-heading until it is solved" in text
    assert "adaptive-ftc takes over" in text


def test_a_cancelled_start_ends_its_worker(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg-cache"))
    cfg = load_config(_adaptive_config(tmp_path))
    ctx = VehicleContext.build(cfg, cfg.kind.load_params(cfg.kind.params_name(cfg)))
    daemon = Daemon([ctx])

    async def run() -> None:
        task = asyncio.create_task(daemon._solve_design(ctx))
        while ctx.design_worker is None or ctx.design_worker.pid is None:
            await asyncio.sleep(0)  # until the worker process exists
        worker = ctx.design_worker
        proc = worker._proc
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task
        assert proc is not None and worker._proc is None  # stopped and joined

    asyncio.run(run())
    assert ctx.design_worker is None and ctx.pending is not None
    assert isinstance(ctx.supervisor.gnc.pipeline.controller, LosHeadingController)


def test_a_quadrotor_flies_quad_baseline_until_its_lpv_design_is_ready(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg-cache"))
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "xdg-state"))
    ap, gcs = free_udp_ports(2)
    text = (SHIPPED / "quad-sitl.yaml").read_text()
    text = text.replace("udpin:127.0.0.1:14550", f"udpin:127.0.0.1:{ap}").replace(
        "udpin:127.0.0.1:14560", f"udpin:127.0.0.1:{gcs}").replace("law: quad-baseline", "law: quad-lpv")
    path = tmp_path / "quad.yaml"
    path.write_text(text)
    cfg = load_config(path)
    with count_solves() as at_build:
        ctx = VehicleContext.build(cfg, cfg.kind.load_params(cfg.kind.params_name(cfg)))
    # the fallback's Theorem 5 design by its Riccati form, no conic solve
    assert (at_build.riccati, at_build.conic) == (1, 0)
    assert ctx.pending is not None and ctx.pending.fallback_law == "quad-baseline"
    gnc = ctx.supervisor.gnc.pipeline
    assert isinstance(gnc.controller, QuadBaseline)
    with count_solves() as on_loop:
        asyncio.run(Daemon([ctx])._solve_design(ctx))
    assert on_loop.total == 0 and ctx.pending is None
    assert isinstance(gnc.controller, QuadLpvController)


def test_a_worker_that_may_not_solve_leaves_the_fallback_flying(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture) -> None:
    """A daemon started in cached-only mode: its worker inherits it, cannot solve, and says so."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg-cache"))
    monkeypatch.setenv(CACHED_ONLY_ENV, "1")
    cfg = load_config(_adaptive_config(tmp_path))
    ctx = VehicleContext.build(cfg, cfg.kind.load_params(cfg.kind.params_name(cfg)))
    assert ctx.pending is not None
    with caplog.at_level(logging.INFO, logger="uvpilot.daemon"):
        asyncio.run(Daemon([ctx])._solve_design(ctx))
    assert ctx.pending is None and ctx.design_worker is None
    assert isinstance(ctx.supervisor.gnc.pipeline.controller, LosHeadingController)
    assert "design failed, staying on los-heading" in caplog.text
    assert "DesignNotCached: tracking design" in caplog.text
