"""``make demo``: the lake survey flown over MAVLink on loopback, end to end.

Starts the built-in SITL (lockstep, so faster than real time and deterministic) and
the daemon as separate processes on 127.0.0.1, uploads ``missions/lake-survey.yaml``
through the mission protocol as a ground station would, arms and starts it, prints
progress (waypoint k of n, cross-track error), then prints a summary, writes a plot,
and stops every process it started. Exit 0 only if the mission completed.

On a fresh machine the kernel cache is cold: the demo compiles what its two processes step first,
and says so (:func:`warm_demo_kernels`), so the daemon answers its first HEARTBEAT at once.
"""

from __future__ import annotations

import asyncio
import math
import socket
import subprocess
import sys
import time
from contextlib import ExitStack
from pathlib import Path
from typing import Callable

import numpy as np
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.wording import counted
from uvpilot.mavlink.gcs_client import upload_mission
from uvpilot.mavlink.mission_items import mission_to_items, waypoint_seqs
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.mission import Mission
from uvpilot.mission_formats import import_defaults
from uvpilot.loading.missions import load_mission
from uvpilot.service.ground_station import (GCS_SYSTEM_ID, MissionProgress, announce_and_wait, start_mission,
                                            watch_mission)
from uvpilot.sitl.summary import summarise
from uvpilot.sitl.trace import Trace

__all__ = ["DEMO_KERNEL_PARTS", "run_demo", "free_udp_ports", "stop_process", "warm_demo_kernels"]

#: what the demo's two processes step: the daemon its GNC kernels, the SITL its plant's
DEMO_KERNEL_PARTS = ("gnc", "plant")


def free_udp_ports(n: int) -> list[int]:
    """Ports the kernel says are free on 127.0.0.1 now (held together so they differ)."""
    socks = []
    try:
        for _ in range(n):
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.bind(("127.0.0.1", 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def stop_process(p: subprocess.Popen, timeout_s: float = 5.0) -> int | None:  # type: ignore[type-arg]
    """SIGTERM, then SIGKILL if it does not exit in time; returns the exit code."""
    if p.poll() is None:
        p.terminate()
        try:
            p.wait(timeout_s)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout_s)
    return p.returncode


def warm_demo_kernels(say: Callable[[str], None] = print) -> None:
    """Compile the daemon's and the SITL's kernels here when the cache is cold (a fresh machine), saying so.

    Otherwise the daemon compiles its own as it starts, for a minute or more on a small machine, and
    answers no HEARTBEAT meanwhile; with the cache warm, both processes load their kernels in well
    under a second (:mod:`uvpilot.kernels.warm`).
    """
    from uvpilot.kernels import warm

    cold = [part for part in DEMO_KERNEL_PARTS if not warm.part_cached(part)]
    if not cold:
        return
    say(f"demo: compiling the {' and '.join(cold)} kernels, once (a minute or two; later runs load them)")
    t0 = time.monotonic()
    for part in cold:
        warm.warm_part(part)
    say(f"demo: kernels ready in {time.monotonic() - t0:.0f} s")


def _uvpilot(*args: str) -> list[str]:
    return [sys.executable, "-m", "uvpilot.cli", *args]


async def _fly(mission: Mission, gcs_port: int, wall_timeout_s: float, home_item: bool) -> MissionProgress:
    ep = await open_endpoint(f"udpout:127.0.0.1:{gcs_port}", source_system=GCS_SYSTEM_ID,
                             source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER, name="demo-gcs")
    hb_task: asyncio.Task[None] | None = None
    try:
        if await announce_and_wait(ep, 1, timeout_s=15.0) is None:
            raise RuntimeError("the daemon sent no HEARTBEAT within 15 s")

        async def heartbeats() -> None:
            while True:
                ep.send(mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID,
                                                           0, 0, mavlink2.MAV_STATE_ACTIVE, 3))
                await asyncio.sleep(1.0)

        hb_task = asyncio.create_task(heartbeats(), name="demo-gcs-heartbeat")
        items = mission_to_items(mission, home_item=home_item)
        result = await upload_mission(ep, items, 1, 1, timeout_s=10.0)
        if result != mavlink2.MAV_MISSION_ACCEPTED:
            raise RuntimeError(f"mission upload refused: MAV_MISSION_RESULT {result}")
        wp_seqs = waypoint_seqs(mission, home_item=home_item)
        n_wp = len(wp_seqs)
        print(f"demo: uploaded {counted(len(items), 'mission item')} ({counted(n_wp, 'waypoint')}) over MAVLink")
        if not await start_mission(ep, 1):
            raise RuntimeError("the vehicle refused to arm or start")
        print("demo: armed, mission started")
        progress = MissionProgress(total_items=len(items))

        def show(p: MissionProgress) -> None:
            k = sum(1 for s in p.reached if s in wp_seqs)
            # before the first NAV_CONTROLLER_OUTPUT there is no cross-track error to show
            xtrack = f"{p.xtrack_m:+7.2f} m" if math.isfinite(p.xtrack_m) else "      - m"
            print(f"  t_sim {p.sim_time_s:7.1f} s   waypoint {min(k + 1, n_wp)} of {n_wp}   "
                  f"cross-track {xtrack}", flush=True)

        sim_limit = mission.sim.duration_s if mission.sim is not None else math.inf
        return await watch_mission(ep, progress, wall_timeout_s=wall_timeout_s, sim_timeout_s=sim_limit,
                                   on_update=show)
    finally:
        if hb_task is not None:
            hb_task.cancel()
            await asyncio.gather(hb_task, return_exceptions=True)
        ep.close()


def run_demo(*, mission_path: str, config_path: str, out_dir: str, wall_timeout_s: float) -> int:
    mission = load_mission(mission_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ap_port, gcs_port = free_udp_ports(2)
    print(f"demo: {mission_path} on 127.0.0.1 (autopilot link :{ap_port}, ground station :{gcs_port})")
    if mission.sim is not None:
        cur = mission.sim.current
        print(f"demo: current {cur.speed_mps:g} m/s towards {math.degrees(cur.direction_rad):g} deg; faults: "
              + ", ".join(f"{f.actuator} {f.kind} {f.value if f.value is not None else ''} "
                          f"{f.start_s:g}-{f.end_s:g} s" for f in mission.sim.faults))
    warm_demo_kernels()
    t0 = time.monotonic()
    with ExitStack() as stack:
        daemon_log = stack.enter_context((out / "daemon.stderr").open("w"))
        sitl_log = stack.enter_context((out / "sitl.stderr").open("w"))
        daemon = subprocess.Popen(_uvpilot("run", "--config", config_path,
                                           "--autopilot", f"udpin:127.0.0.1:{ap_port}",
                                           "--gcs", f"udpin:127.0.0.1:{gcs_port}",
                                           "--log-dir", str(out / "daemon")),
                                  stdout=daemon_log, stderr=subprocess.STDOUT)
        stack.callback(stop_process, daemon)
        sitl = subprocess.Popen(_uvpilot("sitl", "--vehicle", "usv", "--mission-sim", mission_path,
                                         "--connect", f"udpout:127.0.0.1:{ap_port}", "--lockstep",
                                         "--log", str(out / "sitl")),
                                stdout=sitl_log, stderr=subprocess.STDOUT)
        stack.callback(stop_process, sitl)
        try:
            progress = asyncio.run(_fly(mission, gcs_port, wall_timeout_s, import_defaults(config_path).home_item))
        except (RuntimeError, OSError) as exc:
            print(f"demo: failed: {exc} (see {out}/daemon.stderr and sitl.stderr)")
            return 1
    wall = time.monotonic() - t0
    return _report(mission, out, progress, wall)


def _report(mission: Mission, out: Path, progress: MissionProgress, wall_s: float) -> int:
    from uvpilot.plotting import plot_mission_run

    csvs = sorted((out / "daemon").glob("*-gnc.csv"))
    n_wp = len(mission.waypoints)
    status = "COMPLETED" if progress.completed else f"NOT completed ({progress.stopped})"
    print(f"demo: {status}: "
          f"{len(progress.reached)} mission items reached, {progress.sim_time_s:.1f} s simulated in {wall_s:.1f} s "
          f"wall (x{progress.sim_time_s / max(wall_s, 1e-9):.1f} real time)")
    if csvs:
        tr = Trace.read_csv(csvs[-1])
        t = tr.column("t_s")
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
        s = summarise(tr, completed=progress.completed, reached=len(progress.reached), total=n_wp, dt_s=dt,
                      wall_time_s=wall_s)
        if math.isfinite(s.xtrack_rms_m):
            print(f"demo: {counted(n_wp, 'waypoint')}; cross-track RMS {s.xtrack_rms_m:.3f} m, max {s.xtrack_max_m:.3f} m; "
                  f"steering demand at its limit {s.rudder_saturated_s:.1f} s; "
                  f"final sideslip estimate {math.degrees(s.sideslip_est_final_rad):.2f} deg")
        png = out / "lake-survey.png"
        plot_mission_run(tr, mission, png)
        print(f"demo: plot {png}; logs in {out}/daemon (.tlog, GNC CSV) and {out}/sitl")
    for line in progress.statustext[-5:]:
        print(f"demo: vehicle said: {line}")
    return 0 if progress.completed else 1
