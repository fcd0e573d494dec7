"""The ``uvpilot`` command: sim, sitl, run, mission validate|upload|convert, params dump|load, demo,
thesis-report, campaign, plot.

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
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Sequence

from uvpilot.wording import counted
from uvpilot.errors import ConfigError, MissionError, UvpilotError
from uvpilot.vehicles.registry import KIND_NAMES
from uvpilot.shipped import config_arg, mission_arg, shipped_name

if TYPE_CHECKING:
    from uvpilot.mission import Mission

__all__ = ["main"]

EXIT_OK = 0
EXIT_MISSION_INCOMPLETE = 1
EXIT_USAGE = 2

_CONFIG_HELP = ("service config (a file, or a shipped config's name) whose vessel, default speed, guidance and "
                "control a .plan or WPL mission flies with (default usv-sitl), and whose gcs.mode_encoding says "
                "whether mission item 0 is home (ardupilot) or the first item (px4)")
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


def _cmd_sim_fleet(args: argparse.Namespace) -> int:
    """``uvpilot sim`` of a fleet file: every vehicle in one world."""
    from uvpilot.loading.fleet import load_fleet
    from uvpilot.sitl.world import run_fleet

    if args.guidance:
        raise MissionError("--guidance applies to one vehicle's mission; a fleet's missions name their own",
                           field="--guidance")
    fleet = load_fleet(args.mission)
    run = run_fleet(fleet, seed=args.seed)
    if args.log:
        for name, r in run.runs.items():
            r.trace.write_csv(Path(args.log) / f"{Path(args.mission).stem}-{name}-gnc.csv")
    if args.plot:
        from uvpilot.plotting import plot_fleet_run

        plot_fleet_run(run, fleet, args.plot)
    if args.json:
        print(json.dumps(run.as_dict()))
    else:
        for m in fleet.members:
            if m.name not in run.formation:  # a follower's line is its formation line below
                print(m.mission.kind.describe_run(f"{fleet.source}: {m.name}", run.runs[m.name].summary))
        for label, sep in (("vehicles", run.vehicles), ("obstacles", run.obstacle)):
            if sep is not None:
                print(f"{fleet.source}: closest {label}: {sep.between[0]} and {sep.between[1]}, "
                      f"{sep.distance_m:.2f} m at t = {sep.t_s:.2f} s")
        for name, rec in run.formation.items():
            print(f"{fleet.source}: {name} in formation: " + _describe_formation(rec.summary(run.formation_settle_s)))
        print(f"{fleet.source}: {run.describe_stepping()}")
        for why in run.failures:
            print(f"{fleet.source}: FAILED: {why}")
    return EXIT_OK if run.completed else EXIT_MISSION_INCOMPLETE


def _describe_formation(s: dict) -> str:
    """One line of a follower's formation summary: its status and its largest errors once formed."""
    parts = [s["status"] + (f" at {s['lost_at_s']:.1f} s" if s["lost_at_s"] is not None else "")]
    for label in ("forward_error", "lateral_error", "disagreement"):
        if f"max_{label}_m" in s:
            parts.append(f"{label.replace('_', ' ')} max {s[f'max_{label}_m']:.2f} m, "
                         f"RMS {s[f'rms_{label}_m']:.2f} m")
    return "; ".join(parts) + f" (after {s['settle_s']:.0f} s)"


def _is_fleet_file(path: str) -> bool:
    from uvpilot.loading.fleet import is_fleet_text

    p = Path(path)
    return p.suffix in (".yaml", ".yml") and p.is_file() and is_fleet_text(p.read_text(encoding="utf-8"))


def _cmd_sim(args: argparse.Namespace) -> int:
    from uvpilot.loading.missions import load_mission
    from uvpilot.sitl.inprocess import run_mission

    if _is_fleet_file(args.mission):
        return _cmd_sim_fleet(args)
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


def _sitl_vehicles(args: argparse.Namespace) -> tuple[list[tuple[str, int, "Mission", Any]], Any]:
    """(name, system id, mission, plant) of each simulated vehicle, and the world's obstacles."""
    from uvpilot.loading.fleet import load_fleet
    from uvpilot.loading.missions import load_mission
    from uvpilot.vehicles.registry import vehicle_kind

    if args.world is not None:
        for flag, given in (("--mission-sim", args.mission_sim), ("--airframe", args.airframe),
                            ("--system-id", args.system_id), ("--vehicle", args.vehicle)):
            if given is not None:
                raise MissionError(f"{flag} is for one vehicle; a --world file names each vehicle's own",
                                   field=flag)
        fleet = load_fleet(args.world, need_system_ids=True)
        out = []
        for m in fleet.members:
            kind = m.mission.kind
            assert m.system_id is not None  # need_system_ids
            out.append((m.name, m.system_id, m.mission,
                        kind.plant(kind.load_params(kind.params_name(m.mission)), m.mission.sim)))
        return out, fleet.obstacles
    if args.mission_sim is None:
        raise MissionError("expected --mission-sim MISSION (one vehicle) or --world FLEET", field="--mission-sim")
    kind = vehicle_kind(args.vehicle or KIND_NAMES[0])  # argparse has checked the name
    mission = load_mission(args.mission_sim)
    if mission.sim is None:
        raise MissionError("the mission has no sim: section to build the world from", file=mission.source,
                           field="sim")
    if mission.kind is not kind:
        raise MissionError(f"--vehicle {kind.name} but the mission is for a {mission.vehicle}",
                           file=mission.source, field="vehicle")
    if args.airframe and not mission.airframe:
        raise MissionError(f"--airframe applies to a vehicle with an airframe, not a {kind.name}", field="--airframe")
    plant = kind.plant(kind.load_params(args.airframe or kind.params_name(mission)), mission.sim)
    return [(kind.name, args.system_id or 1, mission, plant)], ()


def _exit_cleanly_on_sigterm() -> None:
    """Until a service's loop installs its own stop handler, SIGTERM ends the process cleanly.

    A service stopped while it starts (loading its vehicle, its kernels, its designs) has nothing yet
    to make safe, and its supervisor asked for exactly that stop: exit 0 with the ``finally`` blocks
    run, not death by the signal (-15), which is what a stop during start-up used to give.
    """
    def _exit(_sig: int, _frm: object) -> None:
        raise SystemExit(EXIT_OK)

    signal.signal(signal.SIGTERM, _exit)


def _cmd_sitl(args: argparse.Namespace) -> int:
    _exit_cleanly_on_sigterm()
    os.environ.setdefault("MAVLINK20", "1")  # this process speaks MAVLink 2 only
    from pymavlink import mavutil

    from uvpilot.sitl.mavlink_peer import SitlPeer
    from uvpilot.sitl.trace import Trace
    from uvpilot.sitl.world_peer import WorldPeer

    vehicles, obstacles = _sitl_vehicles(args)
    if len(args.connect) != len(vehicles):
        raise MissionError(f"expected one --connect per vehicle ({len(vehicles)}: "
                           f"{', '.join(v[0] for v in vehicles)}), got {len(args.connect)}", field="--connect")
    mavutil.set_dialect("common")
    peers: list[SitlPeer] = []
    try:
        for (name, sysid, mission, plant), url in zip(vehicles, args.connect):
            conn = mavutil.mavlink_connection(url, source_system=sysid, source_component=1, dialect="common")
            record = Trace(columns=mission.kind.trace_columns()) if args.log else None
            peers.append(SitlPeer(conn, plant, mission.home, lockstep=args.lockstep, record=record,
                                  battery_endurance_s=args.battery_endurance_s))
        world = WorldPeer(peers, [v[0] for v in vehicles], obstacles, lockstep=args.lockstep, speedup=args.speedup)
        stopping = {"flag": False}

        def _stop(_sig: int, _frm: object) -> None:
            stopping["flag"] = True

        signal.signal(signal.SIGTERM, _stop)
        signal.signal(signal.SIGINT, _stop)
        clock = "lockstep" if args.lockstep else f"x{args.speedup:g}"
        for (name, sysid, _, _), url in zip(vehicles, args.connect):
            logging.getLogger("uvpilot.sitl").info("SITL %s (system %d) on %s (%s)", name, sysid, url, clock)
        world.run(lambda: stopping["flag"])
    finally:
        for (name, _, _, _), peer in zip(vehicles, peers):
            if peer.record is not None:
                single = len(vehicles) == 1 and args.world is None
                peer.record.write_csv(Path(args.log) / ("sitl-truth.csv" if single else f"sitl-truth-{name}.csv"))
            peer.conn.close()
    if args.world is None:
        st = peers[0].stats
        print(json.dumps({"steps": st.steps, "rx_packets": st.rx_packets, "rx_bad": st.rx_bad,
                          "demands": st.demands, "stale_demands": st.stale_demands,
                          "sim_time_s": world.t_s}), file=sys.stderr)
    else:
        print(json.dumps(world.stats_dict()), file=sys.stderr)
    return EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    """One daemon for every ``--config`` (one vehicle each); refused before anything starts if they clash."""
    _exit_cleanly_on_sigterm()
    from uvpilot.loading.configs import check_hostable
    from uvpilot.loading.formation_member import load_vehicle_config
    from uvpilot.service.daemon import Daemon, VehicleContext, install_signal_handlers

    if len(args.config) > 1 and (args.autopilot is not None or args.gcs is not None):
        raise ConfigError("overrides the link of one vehicle: give a single --config, or write each vehicle's "
                          "link in its own config", file="<command line>",
                          field="--autopilot" if args.autopilot is not None else "--gcs")
    configs = [load_vehicle_config(c).with_overrides(autopilot_url=args.autopilot, gcs_url=args.gcs,
                                                     log_dir=args.log_dir) for c in args.config]
    check_hostable(configs)
    if args.check_config:
        from uvpilot.service.config_check import check_vehicle

        for line in [check_vehicle(cfg) for cfg in configs]:  # every vehicle checked before any line
            print(line)
        return EXIT_OK
    daemon = Daemon([VehicleContext.build(cfg, cfg.kind.load_params(cfg.kind.params_name(cfg))) for cfg in configs])

    async def _main() -> int:
        install_signal_handlers(daemon)
        return await daemon.run()

    return asyncio.run(_main())


def _cmd_mission_validate(args: argparse.Namespace) -> int:
    """Every file checked, in the order given: one line each, ``FILE: ok: ...`` on stdout or
    ``uvpilot: FILE:LINE: field: what is wrong`` on stderr; exit 2 when any is wrong."""
    wrong = False
    for file in args.file:
        try:
            print(_validated(file, args.config))
        except MissionError as exc:  # includes ConfigError; a later file is still checked
            print(f"uvpilot: {exc}", file=sys.stderr)
            wrong = True
    return EXIT_USAGE if wrong else EXIT_OK


def _validated(file: str, config: str | None) -> str:
    """The one-line description of a valid mission or fleet file (raises MissionError otherwise)."""
    from uvpilot.loading.missions import load_mission

    if _is_fleet_file(file):
        from uvpilot.loading.fleet import describe_fleet, load_fleet

        return describe_fleet(load_fleet(file))
    mission = load_mission(file, config=config)
    return mission.kind.describe_mission(file, mission)


def _cmd_mission_upload(args: argparse.Namespace) -> int:
    from uvpilot.loading.missions import load_mission
    from uvpilot.mavlink.signing import SigningKeyError, load_key
    from uvpilot.mission_formats import import_defaults
    from uvpilot.service.ground_station import upload_and_start

    mission = load_mission(args.file, config=args.config)
    home_item = import_defaults(args.config).home_item  # the vehicle's mission convention (its gcs.mode_encoding)
    key = None
    if args.signing_key_file is not None:
        try:
            key = load_key(args.signing_key_file)  # before connecting: a bad file is said at once
        except SigningKeyError as exc:
            print(f"uvpilot: --signing-key-file: {exc}", file=sys.stderr)
            return EXIT_USAGE
    return asyncio.run(upload_and_start(mission, args.connect, target_system=args.target_system,
                                        start=args.start, timeout_s=args.timeout, signing_key=key,
                                        home_item=home_item))


def _cmd_params_dump(args: argparse.Namespace) -> int:
    from uvpilot.service.param_transfer import dump_params

    return asyncio.run(dump_params(args.connect, args.file, args.format, target_system=args.target_system,
                                   timeout_s=args.timeout))


def _cmd_params_load(args: argparse.Namespace) -> int:
    from uvpilot.service.param_transfer import load_params

    return asyncio.run(load_params(args.connect, args.file, target_system=args.target_system,
                                   timeout_s=args.timeout))


def _cmd_mission_convert(args: argparse.Namespace) -> int:
    from uvpilot.loading.missions import load_mission
    from uvpilot.mission_formats import detect_format, format_of_suffix, write_mission

    mission = load_mission(args.input, config=args.config)
    fmt = args.to or format_of_suffix(args.output)
    if fmt is None:
        raise MissionError("cannot tell the output format from the suffix; expected .yaml, .plan or .waypoints, "
                           "or --to yaml|plan|wpl", file=args.output, field="--to")
    from uvpilot.mission_formats import import_defaults

    in_fmt = detect_format(args.input, Path(args.input).read_text(encoding="utf-8"))
    comment = None
    if in_fmt != "yaml":
        source = import_defaults(args.config).source
        cfg = shipped_name(source) or Path(source).resolve()
        comment = (f"Converted from {args.input} by uvpilot mission convert. That file holds the route only;\n"
                   f"vessel, path, guidance and control are those of {cfg}.")
    if fmt != "yaml":
        lost = ["vessel", f"path ({mission.guidance.path})", "guidance", "control"] + (["sim"] if mission.sim else [])
        print(f"uvpilot: note: {args.output} holds the route only (home, speeds, waypoints, acceptance radii); "
              f"{', '.join(lost)} are not written", file=sys.stderr)
    write_mission(mission, args.output, fmt, comment=comment, home_item=import_defaults(args.config).home_item)
    print(f"{args.input} -> {args.output} ({fmt}): {counted(len(mission.waypoints), 'waypoint')} ({mission.frame} frame)")
    return EXIT_OK


def _cmd_demo(args: argparse.Namespace) -> int:
    from uvpilot.service.demo import run_demo

    return run_demo(mission_path=args.mission, config_path=args.config, out_dir=args.out,
                    wall_timeout_s=args.timeout)


def _cmd_thesis_report(args: argparse.Namespace) -> int:
    from uvpilot.experiments.thesis_report import SECTIONS, collect_rows, print_rows, scenario_rows

    if args.markdown not in (None, "-") and not Path(args.markdown).resolve().parent.is_dir():
        print(f"uvpilot: {args.markdown}: no such directory to write the report into", file=sys.stderr)
        return EXIT_USAGE  # before the scenarios run, not after
    if args.scenario:
        from uvpilot.loading.scenarios import load_scenario

        scenarios = [load_scenario(s) for s in args.scenario]  # every file is read before any runs
        rows = scenario_rows(scenarios)
    else:
        rows = collect_rows([args.section] if args.section else list(SECTIONS))
    if args.markdown is None:
        print_rows(rows, sys.stdout, as_json=args.json)
        return EXIT_OK
    _write_report_markdown(rows, args)
    return EXIT_OK


def _write_report_markdown(rows: list[dict[str, Any]], args: argparse.Namespace) -> None:
    """``rows`` as Markdown to stdout (``--markdown -``) or to the file, replaced whole once written."""
    import io

    from uvpilot.experiments.report_markdown import installed_versions, write_markdown

    which = "".join(f" --scenario {s}" for s in args.scenario or ()) + (f" --section {args.section}" if args.section else "")
    text = io.StringIO()
    write_markdown(rows, text, command=f"uvpilot thesis-report{which} --markdown {args.markdown}",
                   versions=installed_versions())
    if args.markdown == "-":
        sys.stdout.write(text.getvalue())
        return
    out = Path(args.markdown)
    tmp = out.with_name(out.name + ".tmp")
    try:
        tmp.write_text(text.getvalue(), encoding="utf-8")
        os.replace(tmp, out)
    except OSError:
        tmp.unlink(missing_ok=True)  # nothing half-written is left; main() reports the error
        raise
    print(f"{out}: {len(rows)} rows")


def _cmd_campaign(args: argparse.Namespace) -> int:
    """``uvpilot campaign SPEC``: every case (or the first --cases), resumable in --out, then the tables and plots."""
    import time

    from uvpilot.campaign.cases import PARAM_COLUMNS, expand
    from uvpilot.campaign.execute import JOURNAL, MARKER, Journal, default_workers, prepare_directory, run_cases
    from uvpilot.campaign.held_interrupt import held_interrupt
    from uvpilot.campaign.metrics import METRIC_COLUMNS
    from uvpilot.campaign.plots import plot_survival, plot_xtrack
    from uvpilot.campaign.progress import Progress
    from uvpilot.campaign.summary import SUMMARY_COLUMNS, format_summary, summarise_laws
    from uvpilot.campaign.tables import write_rows
    from uvpilot.loading.campaign import campaign_path, load_campaign, read_journal, read_marker

    spec = load_campaign(campaign_path(args.spec))
    cases = expand(spec)
    if args.cases is not None:
        cases = cases[:args.cases]
    out = Path(args.out or f"campaign-{spec.name}")
    prepare_directory(out, spec, read_marker(out / MARKER))
    done = read_journal(out / JOURNAL)
    todo = [c for c in cases if c.case_id not in done]
    workers = args.workers or default_workers()
    where = f"on the Dask cluster at {args.dask}" if args.dask else f"on {counted(workers, 'local worker')}"
    print(f"{spec.source}: {counted(len(cases), 'case')} ({len(cases) - len(todo)} done before), "
          f"{len(todo)} to run {where}; results in {out}", file=sys.stderr)
    progress = Progress(len(cases), sys.stderr, time.monotonic, skipped=len(cases) - len(todo))
    journal = Journal(out)

    def finished(row: dict[str, Any]) -> None:
        # Ctrl-C is held off while a row is journalled and counted, so the count said at an interrupt is the
        # journal's (an interrupt between the two lines left a journalled case uncounted)
        with held_interrupt():
            journal.append(row)
            done[row["case_id"]] = row
            progress.advance()

    try:
        run_cases(spec.mission, todo, finished, workers=workers, dask_address=args.dask)
    except KeyboardInterrupt:
        progress.close()
        print(f"uvpilot: interrupted with {progress.done} of {counted(len(cases), 'case')} done; the same "
              f"command with --out {out} goes on from there", file=sys.stderr)
        raise
    finally:
        journal.close()
    progress.close()
    rows = [done[c.case_id] for c in cases]
    columns = (*PARAM_COLUMNS, *METRIC_COLUMNS)
    results = write_rows(rows, columns, out / "cases", as_csv=args.csv)
    table = summarise_laws(rows)
    summary = write_rows(table, SUMMARY_COLUMNS, out / "summary", as_csv=True)
    title = f"{spec.name}: {counted(len(rows), 'case')}"
    plot_survival(rows, spec.laws, out / "survival.png", title)
    plot_xtrack(rows, spec.laws, out / "xtrack.png", title)
    print(format_summary(table))
    errors = sum(1 for r in rows if r["error"])
    print(f"{results}, {summary}, {out / 'survival.png'}, {out / 'xtrack.png'}"
          + (f"; {counted(errors, 'case')} raised (see the error column)" if errors else ""))
    return EXIT_OK


def _cmd_plot(args: argparse.Namespace) -> int:
    from uvpilot.plotting import plot_run
    from uvpilot.sitl.trace import Trace

    trace = Trace.read_csv(args.csv)
    if args.mission:
        from uvpilot.loading.missions import load_mission

        from uvpilot.plotting import plot_mission_run

        plot_mission_run(trace, load_mission(args.mission), args.out)
    else:
        plot_run(trace, args.out, title=Path(args.csv).name)
    print(args.out)
    return EXIT_OK


#: the figure formats a plot is written in (matplotlib's Agg, PDF and SVG backends)
_FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def _figure_path(text: str) -> str:
    """An argparse type: a figure file name whose suffix says a format we write (checked before any run)."""
    if Path(text).suffix.lower() not in _FIGURE_SUFFIXES:
        raise argparse.ArgumentTypeError(f"expected a file ending in {', '.join(_FIGURE_SUFFIXES)}, got {text!r}")
    return text


def _positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0 and v != float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return v


def _int_in(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: a whole number in [lo, hi]."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"expected a whole number from {lo} to {hi}, got {v}")
        return v
    return parse


#: a MAVLink system id; a simulation seed (numpy's generators take any non-negative 64-bit integer)
#: What ``uvpilot --help`` says: plain text (the module docstring is for the source's reader, in reST).
_DESCRIPTION = "uvpilot: the companion-computer autopilot (guidance, fault-tolerant control, formation over MAVLink)."
_EPILOG = """\
Wherever a command takes a mission or a service configuration, a file that exists is read;
otherwise a shipped one of that name is, for example:

  uvpilot sim thesis/alos-scenario1
  uvpilot run --config usv-sitl

'uvpilot COMMAND --help' describes one command."""

_system_id = _int_in(1, 255)
_seed = _int_in(0, 2 ** 63 - 1)


def build_parser() -> argparse.ArgumentParser:
    from uvpilot import __version__

    p = argparse.ArgumentParser(prog="uvpilot", description=_DESCRIPTION, epilog=_EPILOG,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"uvpilot {__version__}")
    p.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("sim", help="run a mission in-process, in lockstep, as fast as possible")
    s.add_argument("mission", type=mission_arg, help=_MISSION_HELP)
    s.add_argument("--guidance", choices=("los", "ilos", "alos"), help="override the mission's guidance law")
    s.add_argument("--seed", type=_seed, help="override the sim seed (a whole number >= 0)")
    s.add_argument("--json", action="store_true", help="print one JSON object with the run's figures")
    s.add_argument("--plot", metavar="FILE.png", type=_figure_path,
                   help="draw the run into FILE (.png, .pdf or .svg)")
    s.add_argument("--log", metavar="DIR", help="write the GNC CSV and a .tlog here")
    s.add_argument("--config", metavar="CONFIG", type=config_arg, help=_CONFIG_HELP)
    s.set_defaults(func=_cmd_sim)

    s = sub.add_parser("sitl", help="the simulated autopilot, a MAVLink 2 peer")
    s.add_argument("--vehicle", choices=KIND_NAMES, help=f"the vehicle's kind (default {KIND_NAMES[0]})")
    s.add_argument("--airframe", metavar="NAME", help="quadrotor airframe (default: the mission's)")
    s.add_argument("--mission-sim", metavar="MISSION", type=mission_arg,
                   help="mission (a file or a shipped name) whose sim: section is the world of one vehicle")
    s.add_argument("--world", metavar="FLEET", type=mission_arg,
                   help="fleet file (or a shipped name): every vehicle of it, each on its own --connect link")
    s.add_argument("--connect", required=True, action="append", metavar="URL",
                   help="pymavlink URL, e.g. udpout:127.0.0.1:14550; once per vehicle, in the fleet's order")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--speedup", type=_positive_float, default=1.0, help="real-time factor, > 0 (default 1)")
    g.add_argument("--lockstep", action="store_true", help="advance only when the demand for a frame arrives")
    s.add_argument("--system-id", type=_system_id, help="the vehicle's MAVLink system id, 1-255 (default 1)")
    s.add_argument("--battery-endurance-s", type=_positive_float, default=7200.0, metavar="S",
                   help="armed time that drains the reported battery from 100 %% to 0 %% (default 7200)")
    s.add_argument("--log", metavar="DIR", help="write the true trajectory (sitl-truth.csv) here on exit")
    s.set_defaults(func=_cmd_sitl)

    s = sub.add_parser("run", help="the companion-computer daemon")
    s.add_argument("--config", required=True, action="append", type=config_arg,
                   help="service config: a file, or a shipped config's name (e.g. usv-sitl); once per vehicle "
                        "the daemon hosts (each its own system id, ports and state directory)")
    s.add_argument("--autopilot", metavar="URL", help="override the config's autopilot URL (one --config only)")
    s.add_argument("--gcs", metavar="URL", help="override the config's ground-station URL (one --config only)")
    s.add_argument("--log-dir", metavar="DIR", help="override the config's log directory")
    s.add_argument("--check-config", action="store_true",
                   help="load and check everything a start would (configs, vessels or airframes, key files, "
                        "fleets, stored missions, cached designs), print one line per vehicle and exit: 0 when "
                        "all is well, 2 with FILE:LINE: what is wrong; opens no socket, writes nothing")
    s.set_defaults(func=_cmd_run)

    m = sub.add_parser("mission", help="validate, upload or convert a mission file").add_subparsers(
        dest="mission_cmd", required=True, metavar="{validate,upload,convert}")
    s = m.add_parser("validate", help="check each file: exit 0 when all are valid, else print FILE:LINE: what is "
                                      "wrong for each that is not and exit 2")
    s.add_argument("file", nargs="+", type=mission_arg, help=_MISSION_HELP + "; several may be given")
    s.add_argument("--config", metavar="CONFIG", type=config_arg, help=_CONFIG_HELP)
    s.set_defaults(func=_cmd_mission_validate)
    s = m.add_parser("upload", help="upload a mission over MAVLink (mission protocol) and optionally start it")
    s.add_argument("file", type=mission_arg, help=_MISSION_HELP)
    s.add_argument("--connect", required=True, metavar="URL", help="the daemon's ground-station URL, e.g. udpout:127.0.0.1:14560")
    s.add_argument("--target-system", type=_system_id, default=1, help="the vehicle's system id, 1-255 (default 1)")
    s.add_argument("--start", action="store_true", help="arm and start the mission after the upload")
    s.add_argument("--timeout", type=_positive_float, default=10.0, help="seconds per protocol step (default 10)")
    s.add_argument("--config", metavar="CONFIG", type=config_arg, help=_CONFIG_HELP)
    s.add_argument("--signing-key-file", metavar="FILE",
                   help="sign with this 32-byte MAVLink 2 key (chmod 600): the daemon's gcs.signing_key_file")
    s.set_defaults(func=_cmd_mission_upload)
    s = m.add_parser("convert", help="convert a mission between uvpilot YAML, QGroundControl .plan and QGC WPL 110")
    s.add_argument("input", metavar="IN", type=mission_arg,
                   help="a mission: .yaml, .plan, or a QGC WPL 110 file (or a shipped mission's name)")
    s.add_argument("output", metavar="OUT", help="the file to write (.yaml, .plan or .waypoints)")
    s.add_argument("--to", choices=("yaml", "plan", "wpl"), help="output format (default: from OUT's suffix)")
    s.add_argument("--config", metavar="CONFIG", type=config_arg, help=_CONFIG_HELP)
    s.set_defaults(func=_cmd_mission_convert)

    m = sub.add_parser("params", help="a running vehicle's MAVLink parameters to or from a file").add_subparsers(
        dest="params_cmd", required=True, metavar="{dump,load}")
    s = m.add_parser("dump", help="download every parameter into FILE (MAVProxy's NAME VALUE, or QGC's table)")
    s.add_argument("file", metavar="FILE", help="the file to write (a .params file is written in QGC's format)")
    s.add_argument("--format", choices=("mavproxy", "qgc"), help="file format (default: qgc for .params, "
                                                                 "else mavproxy)")
    _params_link_args(s)
    s.set_defaults(func=_cmd_params_dump)
    s = m.add_parser("load", help="set the values of FILE that differ from the vehicle's (format detected)")
    s.add_argument("file", metavar="FILE", help="a MAVProxy (NAME VALUE) or QGC (tab-separated) parameter file")
    _params_link_args(s)
    s.set_defaults(func=_cmd_params_load)

    s = sub.add_parser("demo", help="SITL + daemon + upload of the lake survey on loopback")
    s.add_argument("--mission", default="lake-survey", type=mission_arg,
                   help=_MISSION_HELP + " (default lake-survey)")
    s.add_argument("--config", default="usv-sitl", type=config_arg, help="service config (default usv-sitl)")
    s.add_argument("--out", default="demo-output", metavar="DIR",
                   help="where the demo's logs, tlogs and plot go (default demo-output)")
    s.add_argument("--timeout", type=_positive_float, default=300.0, help="wall-clock limit, s")
    s.set_defaults(func=_cmd_demo)

    s = sub.add_parser("thesis-report", help="run the thesis scenarios; print the thesis's numbers beside ours")
    from uvpilot.experiments.thesis_report import SECTIONS  # light: the scenario modules load only when a section runs

    which = s.add_mutually_exclusive_group()
    which.add_argument("--section", choices=tuple(SECTIONS), help="run only this thesis section's scenarios")
    which.add_argument("--scenario", action="append", metavar="FILE",
                       help="run this scenario file (or shipped scenario, e.g. 4.2-scenario1a) instead; repeatable")
    fmt = s.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="one JSON object per row")
    fmt.add_argument("--markdown", nargs="?", const="-", metavar="FILE",
                     help="Markdown tables with the library versions, to FILE (docs/thesis-results.md) or stdout")
    s.set_defaults(func=_cmd_thesis_report)

    s = sub.add_parser("campaign", help="a Monte-Carlo fault campaign: many cases of one mission, per law")
    s.add_argument("spec", metavar="SPEC", help="a campaign spec file, or a shipped campaign's name "
                                               "(e.g. usv-rudder-faults)")
    s.add_argument("--out", metavar="DIR", help="results directory (default campaign-<spec name>); a rerun with "
                                                "the same DIR skips the cases it finished")
    s.add_argument("--cases", type=_int_in(1, 2 ** 31 - 1), metavar="N", help="run only the first N cases")
    s.add_argument("--csv", action="store_true", help="write the cases as CSV instead of Parquet")
    where = s.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_int_in(1, 4096), metavar="K",
                       help="local worker processes (default: every core; 1 runs in this process)")
    where.add_argument("--dask", metavar="tcp://HOST:PORT", help="run on this dask.distributed scheduler instead")
    s.set_defaults(func=_cmd_campaign)

    s = sub.add_parser("plot", help="plot a GNC CSV log")
    s.add_argument("csv")
    s.add_argument("--out", required=True, metavar="FILE.png", type=_figure_path,
                   help="the figure to write (.png, .pdf or .svg)")
    s.add_argument("--mission", type=mission_arg, help="draw this mission's path too (a file or a shipped name)")
    s.set_defaults(func=_cmd_plot)
    return p


def _params_link_args(s: argparse.ArgumentParser) -> None:
    s.add_argument("--connect", required=True, metavar="URL",
                   help="the vehicle's ground-station URL, e.g. udpout:127.0.0.1:14550")
    s.add_argument("--target-system", type=_system_id, default=1, help="the vehicle's system id, 1-255 (default 1)")
    s.add_argument("--timeout", type=_positive_float, default=10.0, help="seconds to wait for the vehicle (default 10)")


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
