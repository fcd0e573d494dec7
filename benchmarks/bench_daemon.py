"""Daemon under hostile and heavy ground-station traffic: throughput and GNC loop jitter.

Each run starts a real-time SITL (x1) and the daemon at 50 Hz (tests/conftest.py's
Stack), uploads and starts a short mission from a ground-station endpoint, then
opens a measurement window bracketed by two SIGUSR1 run summaries
(uvpilot/service/run_stats.py), whose loop-period histograms subtract to the
periods inside the window:

- ``quiet``: no extra traffic for 10 s (the baseline);
- ``flood``: a second process sends 10 000 telemetry-like MAVLink 2 packets/s
  (uvpilot.mavlink.fuzz.flood_packets) at the daemon's ground-station port for 10 s;
- ``fuzz``: a second process sends the fuzz stream (uvpilot.mavlink.fuzz.FuzzGenerator)
  at 2 000 packets/s until the mission completes.

Prints, medians over ``--reps`` runs: achieved send rate, messages/s the daemon
handled, GNC loop period p50/p99 in the window, the flood/quiet ratio; then the fuzz
run's packets sent per kind, rejected (link and daemon counters) and deadline misses.

``python benchmarks/bench_daemon.py --send PORT MODE RATE SECONDS SEED OUT.json`` is
the traffic sender the runs (and tests/test_flood.py, tests/test_fuzz_gcs.py) start.
"""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from statistics import median
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve()

SHORT_MISSION = """\
# Two legs, about 32 m at 1.5 m/s: some 20 s of real-time flight.
vehicle: usv
vessel: thesis-3.1
frame: local
speed_mps: 1.5
path: straight
guidance:
  law: alos
  lookahead: {min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}
  switching: along_track
waypoints:
  - [15, 0]
  - [30, 8]
sim:
  start: {north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 0}
  duration_s: 120
  seed: 3
"""


# ----------------------------------------------------------------- the sender (its own process)
def send_main(argv: list[str]) -> int:
    """Send ``MODE`` traffic (fuzz or flood) at ``RATE`` packets/s for ``SECONDS`` or until SIGTERM."""
    from uvpilot.mavlink.fuzz import FuzzGenerator, flood_packets

    port, mode, rate, seconds, seed, out = int(argv[0]), argv[1], float(argv[2]), float(argv[3]), int(argv[4]), argv[5]
    pool_n = 20_000  # cycled: generating packets must not be what limits the send rate
    if mode == "fuzz":
        gen = FuzzGenerator(seed)
        pool = [gen.packet() for _ in range(pool_n)]
    elif mode == "flood":
        pool = flood_packets(seed, pool_n)
    else:
        raise SystemExit(f"unknown mode {mode!r}")
    stop = False

    def on_term(signum: int, frame: object) -> None:
        nonlocal stop
        stop = True

    signal.signal(signal.SIGTERM, on_term)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.connect(("127.0.0.1", port))
    sent: Counter[str] = Counter()
    variants: Counter[str] = Counter()
    errors = 0
    n = 0
    t0 = time.monotonic()
    elapsed = 0.0
    Path(out + ".ready").write_text("")  # the runner opens its measurement window now
    while not stop and elapsed < seconds:
        due = int(elapsed * rate) + 1
        while n < due:
            p = pool[n % pool_n]
            try:
                sock.send(p.data)
                sent[p.kind.split(".", 1)[0] if mode == "fuzz" else p.kind] += 1
                variants[p.kind] += 1
            except OSError:  # ICMP refusals or a full buffer: counted, never fatal
                errors += 1
            n += 1
        time.sleep(0.0005)
        elapsed = time.monotonic() - t0
    elapsed = time.monotonic() - t0
    sock.close()
    Path(out).write_text(json.dumps({"mode": mode, "rate_wanted": rate, "elapsed_s": elapsed,
                                     "sent": sum(sent.values()), "errors": errors, "per_kind": dict(sent),
                                     "per_variant": dict(variants)}))
    return 0


# ----------------------------------------------------------------- one flight
@dataclasses.dataclass
class Flight:
    """What one run measured."""

    traffic: str
    completed: bool
    daemon_alive: bool
    exit_codes: tuple[int | None, int | None]
    uploaded: list[Any]
    downloaded: list[Any] | None
    final: dict[str, Any]
    window: dict[str, Any]
    sender: dict[str, Any] | None
    statustext: list[str]
    logs: str

    @property
    def send_rate(self) -> float:
        return self.sender["sent"] / self.sender["elapsed_s"] if self.sender else 0.0


def _load_stack_class():  # type: ignore[no-untyped-def]
    sys.path.insert(0, str(ROOT / "tests"))
    from conftest import Stack

    return Stack


def _cpu_s(pid: int) -> float:
    """User + system CPU time of a process so far (Linux /proc), s; NaN elsewhere."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return float("nan")
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


async def _snapshot(stack: Any, log_dir: Path) -> tuple[dict[str, Any], float]:
    """SIGUSR1 the daemon and read the summary it writes; returns it and when it was asked for."""
    from uvpilot.service.run_stats import read_run_summary

    for old in log_dir.glob("*-stats.json"):
        old.unlink()
    t = time.monotonic()
    stack.daemon.send_signal(signal.SIGUSR1)
    for _ in range(300):
        found = list(log_dir.glob("*-stats.json"))
        if found:
            summary = read_run_summary(found[0])
            summary["daemon_cpu_s"] = _cpu_s(stack.daemon.pid)
            return summary, t
        await asyncio.sleep(0.01)
    raise RuntimeError("the daemon wrote no run summary on SIGUSR1")


def _window(a: dict[str, Any], b: dict[str, Any], t_a: float, t_b: float) -> dict[str, Any]:
    from uvpilot.service.run_stats import histogram_difference, histogram_percentiles

    hist = histogram_difference(b["gnc"]["period_histogram"], a["gnc"]["period_histogram"])
    p50, p99, pmax = histogram_percentiles(hist, [50, 99, 100])
    la, lb = a["links"]["gcs"], b["links"]["gcs"]
    return {
        "window_s": t_b - t_a,
        "ticks": sum(hist["counts"].values()),
        "steps": b["gnc"]["steps"] - a["gnc"]["steps"],
        "deadline_misses": b["gnc"]["deadline_misses"] - a["gnc"]["deadline_misses"],
        "p50_s": p50, "p99_s": p99, "max_s": pmax,
        "gcs_messages": b["gcs"]["messages"] - a["gcs"]["messages"],
        "rx_packets": lb["rx_packets"] - la["rx_packets"],
        "rx_bad": lb["rx_bad"] - la["rx_bad"],
        "rx_overflow": lb["rx_overflow"] - la["rx_overflow"],
        "daemon_cpu_s": b["daemon_cpu_s"] - a["daemon_cpu_s"],
    }


async def fly(tmp: Path, traffic: str, *, rate_hz: float = 0.0, traffic_s: float = 10.0, seed: int = 1,
              wall_timeout_s: float = 60.0, mission_yaml: str = SHORT_MISSION) -> Flight:
    """Fly ``mission_yaml`` (the short mission) with ``traffic`` (quiet, flood or fuzz) at the ground-station port.

    ``traffic_s`` is the window for quiet and flood, and the mission has to outlast it (the window counts
    GNC steps of a flying vehicle); fuzz traffic lasts until the mission completes.
    """
    from pymavlink.dialects.v20 import common as mavlink2

    from uvpilot.mavlink.gcs_client import download_mission, upload_mission
    from uvpilot.mavlink.mission_items import mission_to_items
    from uvpilot.mavlink.transport import open_endpoint
    from uvpilot.loading.missions import load_mission
    from uvpilot.service.ground_station import MissionProgress, announce_and_wait, start_mission, watch_mission
    from uvpilot.service.run_stats import read_run_summary

    mpath = tmp / "short.yaml"
    mpath.write_text(mission_yaml)
    items = mission_to_items(load_mission(mpath))
    stack = _load_stack_class()(tmp, mpath, lockstep=False, speedup=1.0).start()
    log_dir = tmp / "daemon"
    sender = None
    sender_out = tmp / f"sender-{traffic}.json"
    ep = None
    downloaded = None
    window: dict[str, Any] = {}
    alive = False
    progress = MissionProgress(len(items))
    try:
        ep = await open_endpoint(stack.gcs_url, source_system=255, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
        if await announce_and_wait(ep, 1, timeout_s=20.0) is None:
            raise RuntimeError("no HEARTBEAT from the daemon\n" + stack.logs())
        if await upload_mission(ep, items, 1, 1, timeout_s=10.0) != mavlink2.MAV_MISSION_ACCEPTED:
            raise RuntimeError("upload refused\n" + stack.logs())
        if not await start_mission(ep, 1):
            raise RuntimeError("start refused\n" + stack.logs())
        watcher = asyncio.create_task(watch_mission(ep, progress, wall_timeout_s=wall_timeout_s))
        if traffic != "quiet":
            seconds = traffic_s if traffic == "flood" else wall_timeout_s
            sender = subprocess.Popen([sys.executable, str(HERE), "--send", str(stack.gcs_port), traffic,
                                       str(rate_hz), str(seconds), str(seed), str(sender_out)], cwd=ROOT)
            ready = Path(str(sender_out) + ".ready")
            for _ in range(2000):
                if ready.exists() or sender.poll() is not None:
                    break
                await asyncio.sleep(0.01)
        snap_a, t_a = await _snapshot(stack, log_dir)
        if traffic == "fuzz":
            await watcher
        elif traffic == "quiet":
            await asyncio.sleep(traffic_s)
        if sender is not None:
            if traffic == "fuzz":
                sender.terminate()
            await asyncio.to_thread(sender.wait, traffic_s + 30)
        alive = stack.daemon.poll() is None
        snap_b, t_b = await _snapshot(stack, log_dir)
        window = _window(snap_a, snap_b, t_a, t_b)
        await watcher
        alive = alive and stack.daemon.poll() is None
        if alive:
            await asyncio.sleep(0.5)  # let a fuzzer's half-open upload time out of the way of nothing
            downloaded = await download_mission(ep, 1, 1, timeout_s=10.0)
    finally:
        if sender is not None and sender.poll() is None:
            sender.kill()
            sender.wait(5)
        if ep is not None:
            ep.close()
        codes = stack.stop()
    summaries = list(log_dir.glob("*-stats.json"))
    final = read_run_summary(summaries[0]) if summaries else {}
    sent = json.loads(sender_out.read_text()) if sender_out.exists() else None
    return Flight(traffic, progress.completed, alive, codes, items, downloaded, final, window, sent,
                  progress.statustext, stack.logs())


def same_mission(a: list[Any], b: list[Any] | None) -> bool:
    """Equal item by item, ignoring the ``current`` flag (it follows the vehicle's progress)."""
    if b is None or len(a) != len(b):
        return False
    return all(dataclasses.replace(x, current=0) == dataclasses.replace(y, current=0) for x, y in zip(a, b))


def fuzz_report(f: Flight) -> str:
    """One line: sent per kind, what the daemon rejected, deadline misses."""
    s = f.sender or {"sent": 0, "per_kind": {}}
    link = f.final.get("links", {}).get("gcs", {})
    gcs = f.final.get("gcs", {})
    g = f.final.get("gnc", {})
    kinds = " ".join(f"{k}={v}" for k, v in sorted(s["per_kind"].items()))
    return (f"fuzz: sent {s['sent']} ({kinds}); daemon: link rx_packets={link.get('rx_packets')} "
            f"rx_bad={link.get('rx_bad')} rx_unknown={link.get('rx_unknown')} rx_overflow={link.get('rx_overflow')}, "
            f"handled {gcs.get('messages')} msgs, {gcs.get('refused')} commands refused, "
            f"{gcs.get('rejected')} dropped by the handler; gnc {g.get('steps')} steps, "
            f"{g.get('deadline_misses')} deadline misses of {g.get('ticks')} ticks; "
            f"mission {'completed' if f.completed else 'NOT completed'}, "
            f"download {'equal' if same_mission(f.uploaded, f.downloaded) else 'DIFFERENT'}")


# ----------------------------------------------------------------- benchmark
def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--rate", type=float, default=10_000.0, help="flood packets/s (default 10 000)")
    ap.add_argument("--fuzz-rate", type=float, default=2_000.0, help="fuzz packets/s (default 2 000)")
    args = ap.parse_args(argv)

    runs: dict[str, list[Flight]] = {"quiet": [], "flood": []}
    for rep in range(args.reps):
        for traffic in ("quiet", "flood"):
            with tempfile.TemporaryDirectory() as d:
                f = asyncio.run(fly(Path(d), traffic, rate_hz=args.rate, seed=rep + 1))
            if not f.window:
                print(f"{traffic} run {rep}: no window measured\n{f.logs}", file=sys.stderr)
                return 1
            runs[traffic].append(f)
    with tempfile.TemporaryDirectory() as d:
        fuzz = asyncio.run(fly(Path(d), "fuzz", rate_hz=args.fuzz_rate, seed=7))

    def med(traffic: str, key: str) -> float:
        return median(f.window[key] for f in runs[traffic])

    print(f"daemon at 50 Hz, real time, {os.cpu_count()} CPUs; medians of {args.reps} runs, 10 s windows")
    print(f"{'':22s}{'quiet':>12s}{'flood':>12s}{'flood/quiet':>13s}")
    rows = [
        ("send rate [pkt/s]", [0.0, median(f.send_rate for f in runs["flood"])]),
        ("handled [msg/s]", [med(t, "gcs_messages") / med(t, "window_s") for t in ("quiet", "flood")]),
        ("queue drops", [med(t, "rx_overflow") for t in ("quiet", "flood")]),
        ("daemon CPU [%]", [100 * med(t, "daemon_cpu_s") / med(t, "window_s") for t in ("quiet", "flood")]),
        ("loop p50 [ms]", [1e3 * med(t, "p50_s") for t in ("quiet", "flood")]),
        ("loop p99 [ms]", [1e3 * med(t, "p99_s") for t in ("quiet", "flood")]),
        ("loop max [ms]", [1e3 * med(t, "max_s") for t in ("quiet", "flood")]),
        ("ticks / (50 Hz x T)", [med(t, "ticks") / (50.0 * med(t, "window_s")) for t in ("quiet", "flood")]),
        ("deadline misses", [med(t, "deadline_misses") for t in ("quiet", "flood")]),
    ]
    for name, (q, fl) in rows:
        ratio = f"{fl / q:13.2f}" if q else f"{'-':>13s}"
        print(f"{name:22s}{q:12.2f}{fl:12.2f}{ratio}")
    w = fuzz.window
    print(fuzz_report(fuzz))
    print(f"fuzz window: {w['window_s']:.1f} s, daemon CPU {100 * w['daemon_cpu_s'] / w['window_s']:.0f} %, "
          f"{1e6 * w['daemon_cpu_s'] / max(1, w['gcs_messages'] + w['rx_bad']):.0f} us per datagram, "
          f"loop p50 {1e3 * w['p50_s']:.2f} ms p99 {1e3 * w['p99_s']:.2f} ms max {1e3 * w['max_s']:.2f} ms")
    ok = all(f.completed for fs in runs.values() for f in fs) and fuzz.completed
    return 0 if ok else 1


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--send":
        sys.exit(send_main(sys.argv[2:]))
    sys.exit(main(sys.argv[1:]))
