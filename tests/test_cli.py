"""The uvpilot command as a user runs it: exit codes, FILE:LINE errors, the --json figures."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from pymavlink import mavutil

from uvpilot import shipped

ROOT = Path(__file__).resolve().parents[1]


def uvpilot(*args: str, timeout: float = 120.0, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "uvpilot.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


#: every shipped mission, by its path in the checkout (the bad examples are tested below)
SHIPPED_MISSIONS = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "missions").rglob("*.yaml") if "bad" not in p.parts)
BAD = ["unknown-key", "nan-current", "negative-speed", "no-waypoints"]


def test_validate_accepts_every_shipped_mission():
    r = uvpilot("mission", "validate", *SHIPPED_MISSIONS)  # one process for all: a line each, in order
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == len(SHIPPED_MISSIONS) > 30
    for path, line in zip(SHIPPED_MISSIONS, lines):
        assert line.startswith(f"{path}: ok"), (path, line)


def test_validate_rejects_broken_files_with_file_line_and_field_and_checks_every_file():
    bad = [f"missions/examples/bad/{name}.yaml" for name in BAD]
    good = "missions/thesis/alos-scenario1.yaml"
    r = uvpilot("mission", "validate", *bad[:2], good, *bad[2:])
    assert r.returncode == 2
    assert r.stdout.startswith(f"{good}: ok") and len(r.stdout.splitlines()) == 1  # checked after two bad ones
    # "uvpilot: FILE:LINE: field: what is wrong", one line per bad file in the order given
    heads = [line for line in r.stderr.strip().splitlines() if line.startswith("uvpilot: ")]
    assert len(heads) == len(bad), r.stderr
    for path, head in zip(bad, heads):
        assert head.startswith(f"uvpilot: {path}:"), (path, head)
        assert head.split(":")[2].strip().isdigit(), head


def test_validate_of_a_missing_file_is_a_clear_error():
    r = uvpilot("mission", "validate", "missions/none.yaml")
    assert r.returncode == 2 and "missions/none.yaml" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("name", ["thesis/alos-scenario1", "thesis/alos-scenario1.yaml", "lake-survey"])
def test_a_shipped_mission_is_found_by_name_from_any_directory(tmp_path, name):
    r = uvpilot("mission", "validate", name, cwd=tmp_path)  # no missions/ here
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"{shipped.MISSIONS / (name if name.endswith('.yaml') else name + '.yaml')}: ok")


def test_a_foreign_mission_and_its_config_are_found_by_name(tmp_path):
    r = uvpilot("mission", "validate", "examples/lake-survey.plan", "--config", "usv-sitl", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert ": ok: usv thesis-3.1" in r.stdout


def test_a_file_that_exists_wins_over_the_shipped_name(tmp_path):
    mine = tmp_path / "thesis" / "alos-scenario1.yaml"
    mine.parent.mkdir()
    mine.write_text((ROOT / "missions/thesis/alos-scenario1.yaml").read_text() + "surprise: 1\n")
    r = uvpilot("mission", "validate", "thesis/alos-scenario1.yaml", cwd=tmp_path)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1].startswith("uvpilot: thesis/alos-scenario1.yaml:")


def test_an_unknown_name_is_reported_as_the_missing_file(tmp_path):
    r = uvpilot("mission", "validate", "thesis/no-such-scenario", cwd=tmp_path)
    assert r.returncode == 2 and "uvpilot: thesis/no-such-scenario: cannot read the file" in r.stderr
    r = uvpilot("run", "--config", "no-such-config", cwd=tmp_path)
    assert r.returncode == 2 and "uvpilot: no-such-config: cannot read the file" in r.stderr


def test_names_never_leave_the_shipped_directories():
    assert shipped.mission_file("../config/usv-sitl.yaml") is None
    assert shipped.config_file("/etc/passwd") is None
    assert shipped.config_file("usv-sitl") == shipped.config_file("usv-sitl.yaml") is not None


def test_sim_json_has_the_documented_fields_and_exit_0_when_completed(tmp_path):
    r = uvpilot("sim", "missions/thesis/alos-scenario1.yaml", "--json", "--plot", str(tmp_path / "p.png"),
                "--log", str(tmp_path / "log"))
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    for key in ("completed", "waypoints_reached", "waypoints_total", "sim_time_s", "wall_time_s", "xtrack_rms_m",
                "xtrack_max_m", "rudder_saturated_s", "sideslip_est_final_rad"):
        assert key in s
    assert s["completed"] is True and s["waypoints_reached"] == s["waypoints_total"] == 4
    assert 0.0 < s["xtrack_rms_m"] < s["xtrack_max_m"] < 2.0
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    conn = mavutil.mavlink_connection(str(tmp_path / "log/alos-scenario1.tlog"), dialect="common")
    assert conn.recv_match(type="NAV_CONTROLLER_OUTPUT") is not None
    assert (tmp_path / "log/alos-scenario1-gnc.csv").read_text().startswith("t_s,north_m,east_m")


def test_sim_exits_1_when_the_mission_is_not_completed_in_time(tmp_path):
    short = tmp_path / "short.yaml"
    text = (ROOT / "missions/thesis/alos-scenario1.yaml").read_text().replace("duration_s: 400", "duration_s: 30")
    short.write_text(text.replace("vessel: thesis-3.1", f"vessel: {shipped.vessel_file('thesis-3.1')}"))
    r = uvpilot("sim", str(short), "--json", "--guidance", "los")
    assert r.returncode == 1, r.stderr
    s = json.loads(r.stdout)
    assert s["completed"] is False and s["waypoints_reached"] < 4 and s["sim_time_s"] == pytest.approx(30.0, abs=0.05)


@pytest.mark.slow
def test_thesis_report_json_rows_have_the_documented_columns():
    # one shipped scenario by name (of section 4.4's five; tests/test_thesis_results.py runs them all)
    r = uvpilot("thesis-report", "--scenario", "4.4-scenario1", "--json", timeout=300)
    assert r.returncode == 0, r.stderr
    rows = [json.loads(line) for line in r.stdout.splitlines() if line.strip()]
    assert rows and all(set(row) - {"note", "claim"} == {"section", "scenario", "metric", "controller", "thesis",
                                                          "ours", "verdict", "reason"} for row in rows)
    assert {row["section"] for row in rows} == {"4.4"}
    # a claim the scenario file restates (4.4-scenario1: "proposed remarkably smaller") is printed in words
    assert {row.get("claim") for row in rows if row["metric"] == "RMS surge-speed error (m/s)"} == {
        "lower than fixed_kst1", "higher than proposed"}
    mass = [row for row in rows if "5 %" in row["metric"] or "mass" in row["metric"].lower()]
    assert mass and any(isinstance(row["ours"], (int, float)) for row in mass)


def test_sitl_battery_endurance_must_be_a_finite_positive_number(capsys):
    from uvpilot.cli import build_parser

    base = ["sitl", "--mission-sim", "m.yaml", "--connect", "udpout:127.0.0.1:14550"]
    assert build_parser().parse_args(base).battery_endurance_s == 7200.0
    assert build_parser().parse_args(base + ["--battery-endurance-s", "300"]).battery_endurance_s == 300.0
    for bad in ("0", "-5", "inf", "nan", "abc"):
        with pytest.raises(SystemExit):
            build_parser().parse_args(base + ["--battery-endurance-s", bad])
        assert "--battery-endurance-s" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["sim", "m.yaml", "--seed", "-1"], "argument --seed: expected a whole number from 0 to"),
    (["sim", "m.yaml", "--seed", "1.5"], "argument --seed: expected a whole number, got '1.5'"),
    (["sitl", "--mission-sim", "m.yaml", "--connect", "u", "--speedup", "0"], "argument --speedup: expected a finite"),
    (["sitl", "--mission-sim", "m.yaml", "--connect", "u", "--speedup", "-3"], "argument --speedup: expected a finite"),
    (["sitl", "--mission-sim", "m.yaml", "--connect", "u", "--speedup", "nan"], "argument --speedup: expected a finite"),
    (["sitl", "--mission-sim", "m.yaml", "--connect", "u", "--system-id", "0"], "argument --system-id: expected a whole"),
    (["mission", "upload", "m.yaml", "--connect", "u", "--target-system", "300"],
     "argument --target-system: expected a whole number from 1 to 255, got 300"),
    (["mission", "upload", "m.yaml", "--connect", "u", "--timeout", "-1"], "argument --timeout: expected a finite"),
    (["demo", "--timeout", "inf"], "argument --timeout: expected a finite number > 0, got 'inf'"),
])
def test_out_of_range_options_are_usage_errors_not_tracebacks(argv, message, capsys):
    from uvpilot.cli import build_parser

    with pytest.raises(SystemExit) as ei:
        build_parser().parse_args(argv)
    assert ei.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err


def test_version(capsys):
    from uvpilot import __version__
    from uvpilot.cli import build_parser

    with pytest.raises(SystemExit) as ei:
        build_parser().parse_args(["--version"])
    assert ei.value.code == 0 and capsys.readouterr().out.strip() == f"uvpilot {__version__}"


def _parsers(parser):
    """The parser and every subcommand's parser under it, depth first."""
    import argparse

    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                yield from _parsers(child)


def test_help_is_plain_text_with_every_option_described():
    """`--help` of the command and of every subcommand shows no reST markup, and no option lacks its text."""
    import re

    from uvpilot.cli import build_parser

    parsers = list(_parsers(build_parser()))
    assert len(parsers) > 10  # the subcommands were walked
    markup = re.compile(r"``|:(mod|func|class|meth|attr):`")
    for parser in parsers:
        text = parser.format_help()
        assert not markup.search(text), f"{parser.prog}: {markup.search(text).group(0)!r} in\n{text}"
        for action in parser._actions:
            if action.option_strings and action.help is None:
                raise AssertionError(f"{parser.prog}: {'/'.join(action.option_strings)} has no help text")


def test_a_demo_stopped_by_its_wall_clock_limit_says_so(tmp_path, capsys):
    """`uvpilot demo --timeout 1`: the lake survey cannot finish in 1 s of wall time; the summary names the
    limit as the reason it did not complete (it said only "NOT completed")."""
    from uvpilot.cli import main

    code = main(["demo", "--timeout", "1", "--out", str(tmp_path / "demo")])
    out = capsys.readouterr().out
    assert code == 1, out
    assert "demo: NOT completed (the wall-clock limit of 1 s passed): " in out, out


def test_a_demo_on_a_cold_kernel_cache_compiles_its_processes_parts_first_and_says_so(monkeypatch):
    # a fresh machine: the daemon would compile its GNC kernels as it starts, for a minute, and answer no
    # HEARTBEAT to the demo meanwhile; the demo warms what its daemon and SITL step before starting them
    import uvpilot.kernels.warm as warm
    from uvpilot.service.demo import DEMO_KERNEL_PARTS, warm_demo_kernels

    assert DEMO_KERNEL_PARTS == ("gnc", "plant")  # a USV daemon's pipeline and its SITL's plant
    cached = {"plant"}
    warmed: list[str] = []
    monkeypatch.setattr(warm, "part_cached", lambda part: part in cached)
    monkeypatch.setattr(warm, "warm_part", lambda part: (warmed.append(part), cached.add(part)))
    said: list[str] = []
    warm_demo_kernels(said.append)
    assert warmed == ["gnc"] and len(said) == 2, said
    assert said[0] == "demo: compiling the gnc kernels, once (a minute or two; later runs load them)"
    assert said[1].startswith("demo: kernels ready in ")
    said.clear()
    warm_demo_kernels(said.append)  # warm now: nothing to do or say
    assert said == [] and warmed == ["gnc"]


def test_a_sigterm_while_a_service_starts_is_a_clean_exit_0() -> None:
    # what `uvpilot run` and `uvpilot sitl` install first: a stop asked for while they load their vehicle,
    # kernels or designs unwinds (finally blocks run) and exits 0, not -15; their loops then install their own
    import signal

    from uvpilot.cli import _exit_cleanly_on_sigterm

    before = signal.getsignal(signal.SIGTERM)
    unwound = []
    try:
        _exit_cleanly_on_sigterm()
        with pytest.raises(SystemExit) as stopped:
            try:
                signal.raise_signal(signal.SIGTERM)  # to this thread; its handler runs before this returns
                raise AssertionError("SIGTERM did not stop the start-up")
            finally:
                unwound.append(True)
        assert stopped.value.code == 0 and unwound == [True]
    finally:
        signal.signal(signal.SIGTERM, before)
