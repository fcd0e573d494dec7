"""The wheel: built from this checkout and installed into a venv outside it, uvpilot runs on its own data.

The venv sees none of the checkout. Its dependencies are the project venv's, reached through
a .pth file that names that venv's site-packages: a directory named in a .pth file is put on
sys.path but its own .pth files are not run, so the editable install's hook
(``__editable__.uvpilot-*.pth``, which installs the finder that maps ``uvpilot`` to the
checkout) never runs there, and nothing is downloaded. Every command runs from a fresh empty
directory with ``XDG_CACHE_HOME`` in a temporary directory.

That cache starts with this session's compiled kernels (warmed at collection) and nothing else:
the wheel carries the same kernel sources, and the kernels' cache does not depend on where they
are installed (:mod:`uvpilot.kernels.cache_locator`), so the installed package loads them rather
than compiling for a minute. That a cold cache is seen and said is tested in tests/test_compiled_twin.py;
a fresh clone's session compiles every kernel itself, at collection (tests/conftest.py).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import pytest
from pymavlink import mavutil

from conftest import free_udp_ports
from uvpilot.kernels.cache import kernel_cache_dir, kernel_sources_digest
from uvpilot.service.demo import stop_process

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
#: what the package must carry (paths inside the wheel)
SHIPPED = (
    "uvpilot/vehicles/usv/vessels/thesis-3.1.yaml",
    "uvpilot/vehicles/usv/vessels/thesis-4.3.yaml",
    "uvpilot/vehicles/usv/lpv/thesis-table-4.3.yaml",
    "uvpilot/vehicles/quadrotor/airframes/thesis-4.1.yaml",
    "uvpilot/shipped/config/usv-sitl.yaml",
    "uvpilot/shipped/config/examples/px4.yaml",
    "uvpilot/shipped/missions/lake-survey.yaml",
    "uvpilot/shipped/missions/thesis/alos-scenario1.yaml",
    "uvpilot/shipped/missions/thesis/quad-4.4.5.yaml",
    "uvpilot/shipped/scenarios/4.3-scenario1.yaml",
    "uvpilot/shipped/scenarios/4.4.5-takeoff.yaml",
    "uvpilot/shipped/missions/examples/lake-survey.plan",
    "uvpilot/shipped/missions/examples/lake-survey.waypoints",
    "uvpilot/shipped/missions/campaigns/usv-rudder.yaml",
    "uvpilot/shipped/campaigns/usv-rudder-faults.yaml",
    "uvpilot/shipped/campaigns/quad-motor-loss.yaml",
)
#: left out of the copy the wheel is built from: setuptools writes build/ and *.egg-info into the
#: source tree, and a stale build/lib would put files in the wheel that the checkout no longer has
_NOT_SOURCE = ("build", "logs", "state", "demo-output")


@dataclass(frozen=True)
class Installed:
    wheel: Path
    venv: Path
    env: dict[str, str]
    tmp: Path

    def bin(self, name: str) -> str:
        return str(self.venv / "bin" / name)

    def fresh_dir(self, name: str) -> Path:
        d = self.tmp / name
        d.mkdir()
        return d

    def run(self, *args: str, cwd: Path, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
        return subprocess.run(list(args), cwd=cwd, env=self.env, capture_output=True, text=True, timeout=timeout)


def _ignore(directory: str, names: list[str]) -> list[str]:
    top = Path(directory) == ROOT
    return [n for n in names if n == "__pycache__"
            or (top and (n.startswith(".") or n in _NOT_SOURCE or n.endswith(".egg-info")))]


def _check(r: subprocess.CompletedProcess[str]) -> str:
    assert r.returncode == 0, f"{r.args} exited {r.returncode}\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Installed]:
    """The wheel, built once, installed with --no-deps into a venv whose dependencies are the project's."""
    tmp = tmp_path_factory.mktemp("wheel")
    assert not tmp.resolve().is_relative_to(ROOT), "the venv must live outside the checkout"
    src = tmp / "src"
    shutil.copytree(ROOT, src, symlinks=True, ignore=_ignore)
    dist = tmp / "dist"
    _check(subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "-w", str(dist), "-q"],
                          capture_output=True, text=True, timeout=600))
    (wheel,) = dist.glob("uvpilot-*.whl")
    venv = tmp / "venv"
    _check(subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)],
                          capture_output=True, text=True, timeout=120))
    py = str(venv / "bin" / "python")
    _check(subprocess.run([sys.executable, "-m", "pip", "--python", py, "install", "--no-deps", "-q", str(wheel)],
                          capture_output=True, text=True, timeout=300))
    site = Path(_check(subprocess.run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                      capture_output=True, text=True, timeout=60)).strip())
    # the project venv's site-packages as plain sys.path entries: its dependencies, not its .pth hooks
    ours = dict.fromkeys(sysconfig.get_paths()[k] for k in ("purelib", "platlib"))
    (site / "uvpilot-test-dependencies.pth").write_text("".join(f"{p}\n" for p in ours))
    env = {k: v for k, v in os.environ.items()
           if not k.startswith("PYTHON") and k not in ("VIRTUAL_ENV", "NUMBA_CACHE_DIR")}
    env.update(XDG_CACHE_HOME=str(tmp / "xdg-cache"), PYTHONUNBUFFERED="1")
    shutil.copytree(kernel_cache_dir(), tmp / "xdg-cache" / "uvpilot" / "kernels" / kernel_sources_digest())
    yield Installed(wheel=wheel, venv=venv, env=env, tmp=tmp)


def test_the_wheel_holds_the_data_and_no_tests(installed):
    names = zipfile.ZipFile(installed.wheel).namelist()
    assert set(SHIPPED) <= set(names)
    assert not any(n.startswith(("tests/", "benchmarks/")) for n in names)
    assert not any(n.endswith(".pyc") for n in names)


def test_the_venv_imports_the_installed_package_not_the_checkout(installed):
    cwd = installed.fresh_dir("import")
    out = _check(installed.run(installed.bin("python"), "-c", "import uvpilot, pathlib; print(uvpilot.__file__)",
                               cwd=cwd))
    where = Path(out.strip()).resolve()
    assert not where.is_relative_to(ROOT) and where.is_relative_to(installed.venv.resolve()), where
    probe = ("import sys, importlib.metadata as md\n"
             "print(any('editable' in type(f).__module__ for f in sys.meta_path))\n"
             "print('\\n'.join(str(f) for f in md.files('uvpilot')))\n")
    lines = _check(installed.run(installed.bin("python"), "-c", probe, cwd=cwd)).splitlines()
    assert lines[0] == "False"  # the checkout's editable finder is not installed here
    assert set(SHIPPED) <= set(lines[1:])
    package = where.parent
    assert all((package.parent / name).is_file() for name in SHIPPED)


def test_the_installed_kernels_load_from_the_cache_the_checkout_compiled(installed):
    # the same kernel sources: the same cache directory, and numba finds every kernel's code there
    cwd = installed.fresh_dir("kernels")
    probe = ("from uvpilot.kernels.cache import kernel_cache_dir\n"
             "from uvpilot.kernels import warm\n"
             "print(kernel_cache_dir()); print(warm.kernels_cached())\n"
             "warm.warm_part('plant')\n"
             "from uvpilot.kernels import usv_plant\n"
             "stats = usv_plant.plant_step.stats\n"
             "print(sum(stats.cache_hits.values()), sum(stats.cache_misses.values()))\n")
    lines = _check(installed.run(installed.bin("python"), "-c", probe, cwd=cwd)).splitlines()
    assert lines[0] == str(installed.tmp / "xdg-cache" / "uvpilot" / "kernels" / kernel_sources_digest())
    assert lines[1] == "True"
    assert lines[2] == "1 0", lines  # loaded, not compiled
    assert list(cwd.iterdir()) == []


def test_sim_of_a_shipped_mission_by_name_writes_nothing_in_the_working_directory(installed):
    cwd = installed.fresh_dir("sim")
    s = json.loads(_check(installed.run(installed.bin("uvpilot"), "sim", "thesis/alos-scenario1", "--json", cwd=cwd)))
    for key in ("completed", "waypoints_reached", "waypoints_total", "sim_time_s", "wall_time_s", "xtrack_rms_m",
                "xtrack_max_m", "rudder_saturated_s", "sideslip_est_final_rad"):
        assert key in s
    assert s["completed"] is True and s["waypoints_reached"] == s["waypoints_total"] == 4
    assert list(cwd.iterdir()) == []
    # adaptive-ftc designs its gains by LMI at start: they go to the user's cache, not the working directory
    s = json.loads(_check(installed.run(installed.bin("uvpilot"), "sim", "thesis/aftc-scenario1.yaml", "--json",
                                        cwd=cwd)))
    assert s["completed"] is True
    assert len(list((installed.tmp / "xdg-cache" / "uvpilot" / "synthesis").glob("*.json"))) == 2
    assert list(cwd.iterdir()) == []


def test_thesis_report_4_3_prints_its_rows(installed):
    cwd = installed.fresh_dir("report")
    out = _check(installed.run(installed.bin("uvpilot"), "thesis-report", "--section", "4.3", cwd=cwd))
    lines = out.splitlines()
    assert lines[0].split()[:2] == ["section", "scenario"]
    rows = [line for line in lines[2:] if line.startswith("4.3 ")]
    # the table, then a blank line and the verdicts per section: one line for 4.3
    assert len(rows) >= 4 and len(rows) == len(lines) - 2 - 3
    assert lines[-2] == "verdicts per section:" and lines[-1].startswith("  4.3: ")
    assert list(cwd.iterdir()) == []


def test_a_shipped_campaign_runs_by_name_into_its_out_directory_only(installed):
    cwd = installed.fresh_dir("campaign")
    out = cwd.parent / "campaign-out"
    _check(installed.run(installed.bin("uvpilot"), "campaign", "usv-rudder-faults", "--cases", "2", "--workers", "1",
                         "--csv", "--out", str(out), cwd=cwd))
    rows = (out / "cases.csv").read_text().splitlines()
    assert len(rows) == 3 and rows[1].split(",")[2:4] == ["adaptive-ftc", "loe"]
    assert {p.name for p in out.iterdir()} == {"campaign.json", "journal.jsonl", "cases.csv", "summary.csv",
                                               "survival.png", "xtrack.png"}
    assert list(cwd.iterdir()) == []


def test_mission_validate_of_a_shipped_mission_by_name(installed):
    cwd = installed.fresh_dir("validate")
    out = _check(installed.run(installed.bin("uvpilot"), "mission", "validate", "thesis/aftc-scenario1", cwd=cwd))
    assert ": ok: usv thesis-3.1, " in out
    out = _check(installed.run(installed.bin("uvpilot"), "mission", "validate", "examples/lake-survey.plan",
                               "--config", "usv-sitl", cwd=cwd))
    assert ": ok: usv thesis-3.1, " in out


def test_the_daemon_starts_from_the_shipped_config_by_name(installed):
    cwd = installed.fresh_dir("run")
    ap_port, gcs_port = free_udp_ports(2)
    log = (cwd.parent / "run.log").open("w")
    daemon = subprocess.Popen([installed.bin("uvpilot"), "run", "--config", "usv-sitl",
                               "--autopilot", f"udpin:127.0.0.1:{ap_port}", "--gcs", f"udpin:127.0.0.1:{gcs_port}",
                               "--log-dir", str(cwd.parent / "run-logs")],
                              cwd=cwd, env=installed.env, stdout=log, stderr=subprocess.STDOUT)
    conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{gcs_port}", source_system=253, dialect="common")
    try:
        # started = it answers a ground station's HEARTBEAT with its own (udpin answers peers that spoke)
        heartbeat = None
        deadline = time.monotonic() + 120.0
        next_hb = 0.0
        while heartbeat is None and daemon.poll() is None and time.monotonic() < deadline:
            if time.monotonic() >= next_hb:
                conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                next_hb = time.monotonic() + 0.5
            m = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2)
            if m is not None and m.get_srcSystem() == 1:
                heartbeat = m
    finally:
        conn.close()
        code = stop_process(daemon)
        log.close()
    text = (cwd.parent / "run.log").read_text()
    assert heartbeat is not None, text[-3000:]
    assert heartbeat.type == mavutil.mavlink.MAV_TYPE_SURFACE_BOAT, text[-3000:]
    assert code == 0, text[-3000:]
    assert "uvpilot daemon: autopilot udpin:127.0.0.1" in text
    assert {p.name for p in cwd.iterdir()} <= {"state"}  # only the config's own (relative) state directory
