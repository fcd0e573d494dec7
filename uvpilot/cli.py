"""The ``uvpilot`` command: sim, sitl, run, mission validate|upload|convert, demo, thesis-report, plot.

Wherever a command takes a mission or a service configuration, a file that exists is read;
otherwise a shipped one of that name is (``uvpilot sim thesis/alos-scenario1``,
``uvpilot run --config usv-sitl``; see :mod:`uvpilot.shipped`).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import logging
import os
import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

from uvpilot.errors import MissionError, UvpilotError
from uvpilot.vehicles.registry import KIND_NAMES
from uvpilot.shipped import config_arg, mission_arg, shipped_name

if TYPE_CHECKING:
    from uvpilot.mission import Mission

__all__ = ["main"]

EXIT_OK = 0
EXIT_MISSION_INCOMPLETE = 1
EXIT_USAGE = 2

_CONFIG_HELP = ("service config (a file, or a shipped config's name) whose vessel, default speed, guidance and "
                "control a .plan or WPL mission flies with (default usv-sitl); not read for YAML missions")
_MISSION_HELP = "a mission file, or a shipped mission's name (e.g. thesis/alos-scenario1)"


def _sim_world(mission: "Mission") -> "Mission":
    """``mission`` with a sim world: its own, or calm water for a .plan/WPL file (which cannot hold one)."""
    if mission.sim is not None:
        return mission
    from dataclasses import replace

    from uvpilot.mission_formats import detect_format
    from uvpilot.mission_formats.calm_world import calm_sim

    if detect_format(mission.source, Path(mission.source).read_text(encoding="utf-8")) == "yaml":
        raise MissionError("the mission has no sim: section to simulate", file=mission.source, field="sim")
    sim = calm_sim(mission)
    print(f"uvpilot: note: {mission.source} holds no sim world; flying it in calm water (no current, no waves) "
          f"from home for at most {sim.duration_s:g} s", file=sys.stderr)
    return replace(mission, sim=sim)


def _cmd_sim(args: argparse.Namespace) -> int:
    from uvpilot.mission import load_mission
    from uvpilot.sitl.inprocess import run_mission

    mission = _sim_world(load_mission(args.mission, config=args.config))
    kind = mission.kind
    run = run_mission(mission, seed=args.seed, law=args.guidance)
    s = run.summary
    if args.log:
        d = Path(args.log)
        run.trace.write_csv(d / f"{Path(args.mission).stem}-gnc.csv")
        if not kind.has_altitude:  # the tlog replays a boat's telemetry
            from uvpilot.mavlink.trace_tlog import write_trace_tlog

            write_trace_tlog(run.trace, d / f"{Path(args.mission).stem}.tlog")
    if args.plot:
        kind.plot_run(run.trace, mission, args.plot)
    if args.json:
        print(json.dumps(s.as_dict()))
    else:
        print(kind.describe_run(mission.source, s))
    return EXIT_OK if s.completed else EXIT_MISSION_INCOMPLETE


def _cmd_sitl(args: argparse.Namespace) -> int:
    os.environ.setdefault("MAVLINK20", "1")  # this process speaks MAVLink 2 only
    from pymavlink import mavutil

    from uvpilot.mission import load_mission
    from uvpilot.sitl.mavlink_peer import SitlPeer
    from uvpilot.sitl.trace import Trace
    from uvpilot.vehicles.registry import vehicle_kind

    kind = vehicle_kind(args.vehicle)  # argparse has checked the name
    mission = load_mission(args.mission_sim)
    if mission.sim is None:
        raise MissionError("the mission has no sim: section to build the world from", file=mission.source,
                           field="sim")
    if mission.kind is not kind:
        raise MissionError(f"--vehicle {args.vehicle} but the mission is for a {mission.vehicle}",
                           file=mission.source, field="vehicle")
    if args.airframe and not mission.airframe:
        raise MissionError(f"--airframe applies to a vehicle with an airframe, not a {kind.name}", field="--airframe")
    vehicle = kind.plant(kind.load_params(args.airframe or kind.params_name(mission)), mission.sim)
    record = Trace(columns=kind.trace_columns()) if args.log else None
    mavutil.set_dialect("common")
    conn = mavutil.mavlink_connection(args.connect, source_system=args.system_id, source_component=1,
                                      dialect="common")
    peer = SitlPeer(conn, vehicle, mission.home, lockstep=args.lockstep, speedup=args.speedup, record=record,
                    battery_endurance_s=args.battery_endurance_s)
    stopping = {"flag": False}

    def _stop(_sig: int, _frm: object) -> None:
        stopping["flag"] = True

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    logging.getLogger("uvpilot.sitl").info("SITL %s on %s (%s)", args.vehicle, args.connect,
                                           "lockstep" if args.lockstep else f"x{args.speedup:g}")
    try:
        peer.run(lambda: stopping["flag"])
    finally:
        if record is not None:
            record.write_csv(Path(args.log) / "sitl-truth.csv")
        conn.close()
    st = peer.stats
    print(json.dumps({"steps": st.steps, "rx_packets": st.rx_packets, "rx_bad": st.rx_bad,
                      "demands": st.demands, "stale_demands": st.stale_demands,
                      "sim_time_s": vehicle.t_s}), file=sys.stderr)
    return EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    from uvpilot.config import load_config
    from uvpilot.service.daemon import Daemon, install_signal_handlers

    cfg = load_config(args.config).with_overrides(autopilot_url=args.autopilot, gcs_url=args.gcs,
                                                   log_dir=args.log_dir)
    daemon = Daemon(cfg, cfg.kind.load_params(cfg.kind.params_name(cfg)))

    async def _main() -> int:
        install_signal_handlers(daemon)
        return await daemon.run()

    return asyncio.run(_main())


def _cmd_mission_validate(args: argparse.Namespace) -> int:
    from uvpilot.mission import load_mission

    m = load_mission(args.file, config=args.config)
    print(m.kind.describe_mission(args.file, m))
    return EXIT_OK


def _cmd_mission_upload(args: argparse.Namespace) -> int:
    from uvpilot.mission import load_mission
    from uvpilot.service.ground_station import upload_and_start

    mission = load_mission(args.file, config=args.config)
    return asyncio.run(upload_and_start(mission, args.connect, target_system=args.target_system,
                                        start=args.start, timeout_s=args.timeout))


def _cmd_mission_convert(args: argparse.Namespace) -> int:
    from uvpilot.mission import load_mission
    from uvpilot.mission_formats import detect_format, format_of_suffix, write_mission

    mission = load_mission(args.input, config=args.config)
    fmt = args.to or format_of_suffix(args.output)
    if fmt is None:
        raise MissionError("cannot tell the output format from the suffix; expected .yaml, .plan or .waypoints, "
                           "or --to yaml|plan|wpl", file=args.output, field="--to")
    in_fmt = detect_format(args.input, Path(args.input).read_text(encoding="utf-8"))
    comment = None
    if in_fmt != "yaml":
        from uvpilot.mission_formats import import_defaults

        source = import_defaults(args.config).source
        cfg = shipped_name(source) or Path(source).resolve()
        comment = (f"Converted from {args.input} by uvpilot mission convert. That file holds the route only;\n"
                   f"vessel, path, guidance and control are those of {cfg}.")
    if fmt != "yaml":
        lost = ["vessel", f"path ({mission.guidance.path})", "guidance", "control"] + (["sim"] if mission.sim else [])
        print(f"uvpilot: note: {args.output} holds the route only (home, speeds, waypoints, acceptance radii); "
              f"{', '.join(lost)} are not written", file=sys.stderr)
    write_mission(mission, args.output, fmt, comment=comment)
    print(f"{args.input} -> {args.output} ({fmt}): {len(mission.waypoints)} waypoints ({mission.frame} frame)")
    return EXIT_OK


def _cmd_demo(args: argparse.Namespace) -> int:
    from uvpilot.service.demo import run_demo

    return run_demo(mission_path=args.mission, config_path=args.config, out_dir=args.out,
                    wall_timeout_s=args.timeout)


def _cmd_thesis_report(args: argparse.Namespace) -> int:
    from uvpilot.experiments.thesis_report import SECTIONS, collect_rows, print_rows

    sections = [args.section] if args.section else list(SECTIONS)
    print_rows(collect_rows(sections), sys.stdout, as_json=args.json)
    return EXIT_OK


def _cmd_plot(args: argparse.Namespace) -> int:
    from uvpilot.plotting import plot_run
    from uvpilot.sitl.trace import Trace

    trace = Trace.read_csv(args.csv)
    if args.mission:
        from uvpilot.mission import load_mission

        from uvpilot.plotting import plot_mission_run

        plot_mission_run(trace, load_mission(args.mission), args.out)
    else:
        plot_run(trace, args.out, title=Path(args.csv).name)
    print(args.out)
    return EXIT_OK


def _positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0 and v != float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="uvpilot", description=__doc__)
    p.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("sim", help="run a mission in-process, in lockstep, as fast as possible")
    s.add_argument("mission", type=mission_arg, help=_MISSION_HELP)
    s.add_argument("--guidance", choices=("los", "ilos", "alos"), help="override the mission's guidance law")
    s.add_argument("--seed", type=int, help="override the sim seed")
    s.add_argument("--json", action="store_true", help="print one JSON object with the run's figures")
    s.add_argument("--plot", metavar="FILE.png")
    s.add_argument("--log", metavar="DIR", help="write the GNC CSV and a .tlog here")
    s.add_argument("--config", metavar="CONFIG", type=config_arg, help=_CONFIG_HELP)
    s.set_defaults(func=_cmd_sim)

    s = sub.add_parser("sitl", help="the simulated autopilot, a MAVLink 2 peer")
    s.add_argument("--vehicle", default=KIND_NAMES[0], choices=KIND_NAMES)
    s.add_argument("--airframe", metavar="NAME", help="quadrotor airframe (default: the mission's)")
    s.add_argument("--mission-sim", required=True, metavar="MISSION", type=mission_arg,
                   help="mission (a file or a shipped name) whose sim: section is the world")
    s.add_argument("--connect", required=True, metavar="URL", help="pymavlink URL, e.g. udpout:127.0.0.1:14550")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--speedup", type=float, default=1.0, help="real-time factor (default 1)")
    g.add_argument("--lockstep", action="store_true", help="advance only when the demand for a frame arrives")
    s.add_argument("--system-id", type=int, default=1)
    s.add_argument("--battery-endurance-s", type=_positive_float, default=7200.0, metavar="S",
                   help="armed time that drains the reported battery from 100 %% to 0 %% (default 7200)")
    s.add_argument("--log", metavar="DIR", help="write the true trajectory (sitl-truth.csv) here on exit")
    s.set_defaults(func=_cmd_sitl)

    s = sub.add_parser("run", help="the companion-computer daemon")
    s.add_argument("--config", required=True, type=config_arg,
                   help="service config: a file, or a shipped config's name (e.g. usv-sitl)")
    s.add_argument("--autopilot", metavar="URL", help="override the config's autopilot URL")
    s.add_argument("--gcs", metavar="URL", help="override the config's ground-station URL")
    s.add_argument("--log-dir", metavar="DIR", help="override the config's log directory")
    s.set_defaults(func=_cmd_run)

    m = sub.add_parser("mission", help="validate, upload or convert a mission file").add_subparsers(dest="mission_cmd",
                                                                                          required=True)
    s = m.add_parser("validate", help="exit 0 for a valid file, else print FILE:LINE: what is wrong")
    s.add_argument("file", type=mission_arg, help=_MISSION_HELP)
    s.add_argument("--config", metavar="CONFIG", type=config_arg, help=_CONFIG_HELP)
    s.set_defaults(func=_cmd_mission_validate)
    s = m.add_parser("upload", help="upload a mission over MAVLink (mission protocol) and optionally start it")
    s.add_argument("file", type=mission_arg, help=_MISSION_HELP)
    s.add_argument("--connect", required=True, metavar="URL", help="the daemon's ground-station URL, e.g. udpout:127.0.0.1:14560")
    s.add_argument("--target-system", type=int, default=1)
    s.add_argument("--start", action="store_true", help="arm and start the mission after the upload")
    s.add_argument("--timeout", type=float, default=10.0)
    s.add_argument("--config", metavar="CONFIG", type=config_arg, help=_CONFIG_HELP)
    s.set_defaults(func=_cmd_mission_upload)
    s = m.add_parser("convert", help="convert a mission between uvpilot YAML, QGroundControl .plan and QGC WPL 110")
    s.add_argument("input", metavar="IN", type=mission_arg,
                   help="a mission: .yaml, .plan, or a QGC WPL 110 file (or a shipped mission's name)")
    s.add_argument("output", metavar="OUT", help="the file to write (.yaml, .plan or .waypoints)")
    s.add_argument("--to", choices=("yaml", "plan", "wpl"), help="output format (default: from OUT's suffix)")
    s.add_argument("--config", metavar="CONFIG", type=config_arg, help=_CONFIG_HELP)
    s.set_defaults(func=_cmd_mission_convert)

    s = sub.add_parser("demo", help="SITL + daemon + upload of the lake survey on loopback")
    s.add_argument("--mission", default="lake-survey", type=mission_arg,
                   help=_MISSION_HELP + " (default lake-survey)")
    s.add_argument("--config", default="usv-sitl", type=config_arg, help="service config (default usv-sitl)")
    s.add_argument("--out", default="demo-output")
    s.add_argument("--timeout", type=float, default=300.0, help="wall-clock limit, s")
    s.set_defaults(func=_cmd_demo)

    s = sub.add_parser("thesis-report", help="run the thesis scenarios; print the thesis's numbers beside ours")
    from uvpilot.experiments.thesis_report import SECTIONS  # light: the scenario modules load only when a section runs

    s.add_argument("--section", choices=tuple(SECTIONS))
    s.add_argument("--json", action="store_true", help="one JSON object per row")
    s.set_defaults(func=_cmd_thesis_report)

    s = sub.add_parser("plot", help="plot a GNC CSV log")
    s.add_argument("csv")
    s.add_argument("--out", required=True, metavar="FILE.png")
    s.add_argument("--mission", type=mission_arg, help="draw this mission's path too (a file or a shipped name)")
    s.set_defaults(func=_cmd_plot)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(asctime)s %(name)s %(levelname)s %(message)s", stream=sys.stderr)
    try:
        return int(args.func(args))
    except MissionError as exc:  # includes ConfigError: FILE:LINE: field: what is wrong
        print(f"uvpilot: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except (UvpilotError, OSError) as exc:
        print(f"uvpilot: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
