"""Shared test helpers: start real uvpilot processes on 127.0.0.1 and always stop them."""

from __future__ import annotations

import contextlib
import fcntl
import importlib.util
import itertools
import os
import signal
import socket
import subprocess
import shutil
import sys
import tempfile
import threading
from pathlib import Path
from types import ModuleType
from typing import Iterator

import pytest

from uvpilot.service.demo import stop_process

ROOT = Path(__file__).resolve().parents[1]

#: the UDP ports a test process hands out: a block of its own per pytest-xdist worker, below the
#: kernel's ephemeral range (32768-60999 by default), so neither another worker's test nor any
#: process's unbound socket (which the kernel binds in that range) takes one between the test
#: choosing it and its daemon binding it
_PORT_BLOCK = 1500
_PORT_BASE = 20000


def _worker_index() -> int:
    """0, 1, ... for pytest-xdist's workers gw0, gw1, ...; 0 without xdist."""
    name = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    return int(name[2:]) if name.startswith("gw") and name[2:].isdigit() else 0


_next_port = itertools.count()


def free_udp_ports(n: int) -> list[int]:
    """``n`` different UDP ports free on 127.0.0.1 now, from this worker's block (held together while
    chosen, so they differ; a port something else holds is skipped)."""
    block = _worker_index() % ((32768 - _PORT_BASE) // _PORT_BLOCK)
    socks: list[socket.socket] = []
    try:
        for _ in range(_PORT_BLOCK):
            if len(socks) == n:
                return [s.getsockname()[1] for s in socks]
            port = _PORT_BASE + block * _PORT_BLOCK + next(_next_port) % _PORT_BLOCK
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                s.close()
                continue
            socks.append(s)
        raise RuntimeError(f"no {n} free UDP ports in 127.0.0.1:{_PORT_BASE + block * _PORT_BLOCK}+{_PORT_BLOCK}")
    finally:
        for s in socks:
            s.close()


def load_bench_daemon() -> ModuleType:
    """benchmarks/bench_daemon.py as the module ``bench_daemon`` (loaded once; it is not a package)."""
    if "bench_daemon" not in sys.modules:
        spec = importlib.util.spec_from_file_location(
            "bench_daemon", ROOT / "benchmarks/bench_daemon.py")
        assert spec is not None and spec.loader is not None
        sys.modules["bench_daemon"] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(sys.modules["bench_daemon"])
    return sys.modules["bench_daemon"]


def config_text(*, ap_port: int, gcs_port: int, log_dir: Path, lockstep: bool, path: str = "straight",
                heartbeat_timeout_s: float = 3.0, extra_guidance: str = "", state_dir: Path | None = None,
                mode_encoding: str | None = None) -> str:
    """A service config whose guidance and control equal a mission's defaults plus ``path``.

    ``mode_encoding`` sets ``gcs.mode_encoding``; None leaves the key out (the default).
    """
    gcs_extra = f", mode_encoding: {mode_encoding}" if mode_encoding is not None else ""
    return f"""
vehicle: usv
vessel: thesis-3.1
autopilot: {{url: "udpin:127.0.0.1:{ap_port}", heartbeat_timeout_s: {heartbeat_timeout_s}}}
gcs: {{url: "udpin:127.0.0.1:{gcs_port}", heartbeat_timeout_s: 5{gcs_extra}}}
loop: {{rate_hz: 50, lockstep: {'true' if lockstep else 'false'}}}
speed_mps: 1.5
path: {path}
guidance:
  law: alos
  lookahead: {{min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}}
  switching: along_track
  alos: {{k_o: 100, kappa: 2.1}}
{extra_guidance}
log: {{dir: "{log_dir}"}}
""" + (f'state: {{dir: "{state_dir}"}}\n' if state_dir is not None else "")


class Stack:
    """A daemon and a SITL as separate processes, wired on free loopback ports."""

    def __init__(self, tmp: Path, mission: Path, *, lockstep: bool, path: str = "straight",
                 speedup: float = 1.0, heartbeat_timeout_s: float = 3.0, state_dir: Path | None = None,
                 mode_encoding: str | None = None) -> None:
        self.tmp = tmp
        self.mission = mission
        self.ap_port, self.gcs_port = free_udp_ports(2)
        self.config = tmp / "service.yaml"
        self.config.write_text(config_text(ap_port=self.ap_port, gcs_port=self.gcs_port, log_dir=tmp / "daemon",
                                           lockstep=lockstep, path=path, heartbeat_timeout_s=heartbeat_timeout_s,
                                           state_dir=state_dir, mode_encoding=mode_encoding))
        self.lockstep = lockstep
        self.speedup = speedup
        self.daemon: subprocess.Popen | None = None  # type: ignore[type-arg]
        self.sitl: subprocess.Popen | None = None  # type: ignore[type-arg]

    @property
    def gcs_url(self) -> str:
        return f"udpout:127.0.0.1:{self.gcs_port}"

    def _popen(self, args: list[str], log: str) -> subprocess.Popen:  # type: ignore[type-arg]
        fh = (self.tmp / log).open("w")
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        return subprocess.Popen([sys.executable, "-m", "uvpilot.cli", *args], stdout=fh, stderr=subprocess.STDOUT,
                                cwd=ROOT, env=env)

    def start_daemon(self, log: str = "daemon.log") -> None:
        self.daemon = self._popen(["run", "--config", str(self.config)], log)

    def kill_daemon(self) -> None:
        """SIGKILL: no clean shutdown, as a power cut or the OOM killer would."""
        assert self.daemon is not None
        self.daemon.kill()
        self.daemon.wait(5)

    def start(self) -> "Stack":
        self.start_daemon()
        clock = ["--lockstep"] if self.lockstep else ["--speedup", str(self.speedup)]
        self.sitl = self._popen(["sitl", "--vehicle", "usv", "--mission-sim", str(self.mission),
                                 "--connect", f"udpout:127.0.0.1:{self.ap_port}", *clock,
                                 "--log", str(self.tmp / "sitl")], "sitl.log")
        return self

    def suspend_sitl(self) -> None:
        assert self.sitl is not None
        self.sitl.send_signal(signal.SIGSTOP)

    def resume_sitl(self) -> None:
        assert self.sitl is not None
        self.sitl.send_signal(signal.SIGCONT)

    def stop(self) -> tuple[int | None, int | None]:
        codes = (None, None)
        if self.sitl is not None:
            self.sitl.send_signal(signal.SIGCONT)
            codes = (stop_process(self.sitl), codes[1])
        if self.daemon is not None:
            codes = (codes[0], stop_process(self.daemon))
        return codes

    def logs(self) -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}" for p in sorted(self.tmp.glob("*.log")))


class FleetWorld:
    """A fleet over MAVLink: one daemon per member, ``uvpilot sitl --world FLEET --lockstep``, and a
    ground-station endpoint per member (``eps``, in the fleet's order); every process is stopped on exit
    (their exit codes in ``codes``). ``config_for(member, ports, log_dir)`` is a member's configuration;
    ``ports`` maps each member's name to its (autopilot, ground station, peer listen) UDP ports."""

    def __init__(self, tmp: Path, fleet_path: Path, fleet, config_for) -> None:  # type: ignore[no-untyped-def]
        self.tmp, self.fleet_path, self.fleet, self.config_for = tmp, fleet_path, fleet, config_for
        flat = free_udp_ports(3 * len(fleet.members))
        self.ports = {m.name: tuple(flat[3 * i:3 * i + 3]) for i, m in enumerate(fleet.members)}
        self.procs: list[subprocess.Popen] = []  # type: ignore[type-arg]
        self.eps: list = []  # type: ignore[type-arg]
        self.codes: list[int | None] = []

    def config_path(self, name: str) -> Path:
        return self.tmp / f"{name}.yaml"

    def _popen(self, args: list[str], log: str) -> None:
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.procs.append(subprocess.Popen([sys.executable, "-m", "uvpilot.cli", *args],
                                           stdout=(self.tmp / log).open("w"), stderr=subprocess.STDOUT,
                                           cwd=self.tmp, env=env))

    def logs(self) -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}" for p in sorted(self.tmp.glob("*.log")))

    async def __aenter__(self) -> "FleetWorld":
        from pymavlink.dialects.v20 import common as mavlink2

        from uvpilot.mavlink.transport import open_endpoint
        from uvpilot.service.ground_station import announce_and_wait

        try:
            for m in self.fleet.members:
                self.config_path(m.name).write_text(self.config_for(m, self.ports, self.tmp / f"daemon-{m.name}"))
                self._popen(["run", "--config", str(self.config_path(m.name))], f"daemon-{m.name}.log")
            connects = [a for m in self.fleet.members for a in ("--connect", f"udpout:127.0.0.1:{self.ports[m.name][0]}")]
            self._popen(["sitl", "--world", str(self.fleet_path), *connects, "--lockstep",
                         "--log", str(self.tmp / "sitl")], "sitl.log")
            for m in self.fleet.members:
                ep = await open_endpoint(f"udpout:127.0.0.1:{self.ports[m.name][1]}", source_system=255,
                                         source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
                self.eps.append(ep)
                assert await announce_and_wait(ep, m.system_id, timeout_s=30.0) is not None, self.logs()
        except BaseException:
            await self.__aexit__(None, None, None)
            raise
        return self

    async def __aexit__(self, *exc: object) -> None:
        for ep in self.eps:
            ep.close()
        self.codes = [stop_process(p) for p in reversed(self.procs)]

    def truth(self, name: str):  # type: ignore[no-untyped-def]
        """The SITL's truth log of member ``name``."""
        from uvpilot.sitl.trace import Trace

        return Trace.read_csv(self.tmp / "sitl" / f"sitl-truth-{name}.csv")


#: the shipped leader-follower formation of three USVs
SHIPPED_FORMATION = ROOT / "missions" / "fleet-usv-formation.yaml"


@pytest.fixture(scope="session")
def shipped_formation_run():  # type: ignore[no-untyped-def]
    """(fleet, run): :data:`SHIPPED_FORMATION` loaded and flown in one process (``run_fleet``), once a session.

    The in-process run is deterministic and only read by the tests that use it (its own checks,
    and the reference the formation over MAVLink must equal to the bit); it takes seconds.
    """
    from uvpilot.loading.fleet import load_fleet
    from uvpilot.sitl.world import run_fleet

    fleet = load_fleet(SHIPPED_FORMATION)
    return fleet, run_fleet(fleet)


@pytest.fixture(autouse=True)
def _no_process_outlives_its_test() -> Iterator[None]:
    """Every process a test started and left running (a failure before its own stop, as an assertion
    between a Popen and its try) is stopped after it: SIGTERM, then SIGKILL after 5 s.

    Processes that were there before the test (a module's or the session's: the dask cluster, the
    quadrotor designs' warming child) are left alone, and so are multiprocessing's own helpers (its
    resource tracker and fork server serve the whole process, started by whichever test needed one first).
    """
    import psutil

    before = set(_descendant_pids())
    yield
    left = []
    for pid in _descendant_pids():
        if pid in before:
            continue
        try:
            p = psutil.Process(pid)
        except psutil.NoSuchProcess:
            continue
        if not _multiprocessing_helper(p):
            left.append(p)
    for p in left:
        try:
            p.terminate()
        except psutil.NoSuchProcess:
            pass
    _, alive = psutil.wait_procs(left, timeout=5.0)
    for p in alive:
        try:
            p.kill()
        except psutil.NoSuchProcess:
            pass


def _descendant_pids() -> list[int]:
    """The pids of this process's living descendants.

    Read from the kernel's list of each thread's children (``/proc/PID/task/TID/children``): only
    the descendants' own files, where psutil's ``children(recursive=True)`` reads every process of
    the machine, which twice for each of the suite's tests cost some 11 CPU-s a run. psutil's walk
    where the kernel keeps no such lists.
    """
    if not Path(f"/proc/{os.getpid()}/task/{threading.get_native_id()}/children").exists():
        import psutil

        return [p.pid for p in psutil.Process().children(recursive=True)]
    found: list[int] = []
    todo = [os.getpid()]
    while todo:
        pid = todo.pop()
        try:
            tasks = os.listdir(f"/proc/{pid}/task")
        except OSError:  # it ended while we walked
            continue
        for tid in tasks:
            try:
                kids = [int(k) for k in Path(f"/proc/{pid}/task/{tid}/children").read_text().split()]
            except OSError:
                continue
            found.extend(kids)
            todo.extend(kids)
    return found


def _multiprocessing_helper(p) -> bool:  # type: ignore[no-untyped-def]
    import psutil

    try:
        command = " ".join(p.cmdline())
    except psutil.Error:
        return False
    return "multiprocessing.resource_tracker" in command or "multiprocessing.forkserver" in command


@pytest.fixture
def make_stack(tmp_path: Path) -> Iterator:
    stacks: list[Stack] = []

    def make(mission: Path, **kw) -> Stack:  # type: ignore[no-untyped-def]
        s = Stack(tmp_path, mission, **kw)
        stacks.append(s)
        return s.start()

    yield make
    for s in stacks:
        s.stop()


#: home of the ground-station interop missions
INTEROP_HOME_DEG = (31.3, 121.4)


def write_global_mission(tmp: Path, waypoints_ne: list[tuple[float, float]],
                         name: str = "interop.yaml") -> tuple[Path, list[tuple[float, float]]]:
    """A global-frame mission about :data:`INTEROP_HOME_DEG` for a ground station to upload.

    Returns the YAML (the SITL's world: calm water, starting at home heading north) and
    the waypoints' latitude/longitude in degrees, rounded to the 1e-7 deg of MISSION_ITEM_INT.
    """
    from uvpilot.geo import geodetic_from_ned

    lat0, lon0 = INTEROP_HOME_DEG
    wps = [tuple(round(float(v), 7) for v in geodetic_from_ned(n, e, lat0, lon0)) for n, e in waypoints_ne]
    lines = "\n".join(f"  - [{lat:.7f}, {lon:.7f}]" for lat, lon in wps)
    path = tmp / name
    path.write_text(f"""vehicle: usv
vessel: thesis-3.1
frame: global
home: {{lat_deg: {lat0}, lon_deg: {lon0}, alt_m: 0}}
speed_mps: 1.5
path: straight
waypoints:
{lines}
sim:
  start: {{north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 0}}
  duration_s: 300
  seed: 3
""")
    return path, wps  # type: ignore[return-value]


def wait_vehicle_ready(gcs_port: int, timeout_s: float = 30.0) -> bool:
    """True once the daemon on ``gcs_port`` has its autopilot (MAV_STATE_STANDBY) and a global position.

    Until then an arm is TEMPORARILY_REJECTED and a global mission cannot start, which a
    ground-station test would otherwise meet as a race with the SITL's start-up.
    """
    import time

    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{gcs_port}", source_system=253, dialect="common")
    try:
        deadline = time.monotonic() + timeout_s
        standby = positioned = False
        next_hb = 0.0
        while time.monotonic() < deadline and not (standby and positioned):
            if time.monotonic() >= next_hb:  # udpin: the daemon answers only peers that have spoken
                conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                next_hb = time.monotonic() + 0.5
            m = conn.recv_match(type=["HEARTBEAT", "GLOBAL_POSITION_INT"], blocking=True, timeout=0.2)
            if m is None or m.get_srcSystem() != 1:
                continue
            if m.get_type() == "HEARTBEAT":
                standby = m.system_status == mavutil.mavlink.MAV_STATE_STANDBY
            else:
                positioned = True
        return standby and positioned
    finally:
        conn.close()


_WARMER = pytest.StashKey[subprocess.Popen]()
_USER_ENV = pytest.StashKey["dict[str, str | None]"]()
_STATE_HOME = pytest.StashKey[Path]()


def _xdg_cache_home(config: pytest.Config) -> Path:
    """The session's XDG_CACHE_HOME, in pytest's cache directory (so the designs outlive a run)."""
    return config.cache.mkdir("uvpilot-xdg-cache")


def _set_env(config: pytest.Config, var: str, value: str | None) -> None:
    """Set (None: remove) ``var`` for the session and every process it starts; pytest_unconfigure puts the
    user's value back."""
    config.stash.setdefault(_USER_ENV, {}).setdefault(var, os.environ.get(var))
    if value is None:
        os.environ.pop(var, None)
    else:
        os.environ[var] = value


def pytest_configure(config: pytest.Config) -> None:
    """Point every default synthesis cache of the session at pytest's cache directory, and cache bytecode.

    uvpilot caches LMI designs under ``$XDG_CACHE_HOME/uvpilot/synthesis``. Set here, the
    variable reaches this process and every ``uvpilot`` child the tests start (they inherit
    the environment; pytest-xdist starts its workers after this hook), so no test writes the
    user's ~/.cache or the working directory. Tests that count cache entries point
    XDG_CACHE_HOME at their own temporary directory; NUMBA_CACHE_DIR keeps the kernels the session's.

    Bytecode: the suite starts hundreds of ``uvpilot`` processes (daemons, SITLs, the CLI).
    Where the environment says PYTHONDONTWRITEBYTECODE, as some CI images do, each of them
    compiled every uvpilot module from source again (about 0.3-0.7 s of a core per start) and
    every worker rewrote every test module's asserts; so the session caches bytecode under
    PYTHONPYCACHEPREFIX (the user's if set, else in pytest's cache directory: the checkout gets
    no __pycache__ from a test run).
    """
    _set_env(config, "XDG_CACHE_HOME", str(_xdg_cache_home(config)))
    # the compiled kernels' base (uvpilot.kernels.cache.kernel_cache_dir): the session's cache (the user's
    # NUMBA_CACHE_DIR if set), so a child a test gives its own XDG_CACHE_HOME, to count or start without
    # its designs, still loads the kernels the session compiled rather than compiling them for a minute
    _set_env(config, "NUMBA_CACHE_DIR", os.environ.get("NUMBA_CACHE_DIR") or str(_xdg_cache_home(config)))
    # a relative log or state directory of a config goes under $XDG_STATE_HOME/uvpilot: a fresh one
    # per session, so no test reads a mission another run stored, and none writes the user's ~/.local
    config.stash[_STATE_HOME] = Path(tempfile.mkdtemp(prefix="uvpilot-xdg-state-"))
    _set_env(config, "XDG_STATE_HOME", str(config.stash[_STATE_HOME]))
    prefix = os.environ.get("PYTHONPYCACHEPREFIX") or str(config.cache.mkdir("pycache"))  # the user's, if set
    _set_env(config, "PYTHONDONTWRITEBYTECODE", None)
    _set_env(config, "PYTHONPYCACHEPREFIX", prefix)
    sys.dont_write_bytecode = False
    sys.pycache_prefix = prefix


def pytest_unconfigure(config: pytest.Config) -> None:
    for var, old in config.stash.get(_USER_ENV, {}).items():
        if old is None:
            os.environ.pop(var, None)
        else:
            os.environ[var] = old
    home = config.stash.get(_STATE_HOME, None)
    if home is not None:
        shutil.rmtree(home, ignore_errors=True)


@contextlib.contextmanager
def _session_lock(config: pytest.Config, name: str) -> Iterator[None]:
    """An exclusive lock shared by every process of the session (pytest-xdist's workers too): a file
    in pytest's cache directory, held with flock for the body."""
    with (_xdg_cache_home(config) / f"{name}.lock").open("w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _quad_cache_dir(config: pytest.Config) -> Path:
    """The session's default synthesis cache: where ``uvpilot`` run by a test looks, too."""
    d = _xdg_cache_home(config) / "uvpilot" / "synthesis"
    d.mkdir(parents=True, exist_ok=True)
    return d


def pytest_collection_modifyitems(session: pytest.Session, config: pytest.Config, items: list[pytest.Item]) -> None:
    """The modules that use ``quad_synthesis_dir`` run after all the others, each whole and in its order.

    On a fresh clone the shared quadrotor designs are solved cold by the child that
    :func:`pytest_collection_finish` starts (about 7 s of one core now; a minute or more before the
    designs' fast paths), and the first test that needs them waits for it. In file order that is
    tests/test_check_config.py, tenth of the suite, so the suite stood still until the child was done;
    run last, those modules find the designs ready and the solves overlap the rest of the suite. Every
    test still runs, in its module's order.
    """
    late = {item.path for item in items if "quad_synthesis_dir" in getattr(item, "fixturenames", ())}
    if late:
        items[:] = [i for i in items if i.path not in late] + [i for i in items if i.path in late]


def pytest_collection_finish(session: pytest.Session) -> None:
    """Start solving the shared quadrotor designs in a child process if any selected test needs them, and
    compile the kernels once if the session's cache has none (before any test starts a child that would
    compile them again)."""
    if any("quad_synthesis_dir" in getattr(item, "fixturenames", ()) for item in session.items):
        _start_quad_warmer(session)  # first: its solves overlap the kernels' compile
    _warm_kernels(session.config)


def _warm_kernels(config: pytest.Config) -> None:
    """A fresh clone or edited kernels: compile them once, then every process loads them.

    Each part of :data:`uvpilot.kernels.warm.PART_NAMES` not yet in the cache is warmed under its own
    session lock, the even pytest-xdist workers in the table's order and the odd ones in the reverse: two
    workers compile different parts at once, and skip a part the other one warmed.
    """
    from uvpilot.kernels import warm

    parts = list(warm.PART_NAMES)
    if _worker_index() % 2:
        parts.reverse()
    for part in parts:
        with _session_lock(config, f"kernels-{part}"):
            if not warm.part_cached(part):
                warm.warm_part(part)


def _warm_log(config: pytest.Config) -> Path:
    """The quadrotor designs' warming child's output: one file per pytest-xdist worker."""
    return _xdg_cache_home(config) / f"warm-{os.environ.get('PYTEST_XDIST_WORKER', 'main')}.log"


def _start_quad_warmer(session: pytest.Session) -> None:
    """The child that solves the shared quadrotor designs (tests/warm_quad_cache.py); the fixture
    :func:`quad_synthesis_dir` waits for it."""
    d = _quad_cache_dir(session.config)
    # tests/test_quad_aftc.py's measured-C design, when its tests are in the session (see warm_quad_cache.py)
    measured_c = ["--measured-c"] if any("measured_yaw" in getattr(item, "fixturenames", ())
                                         for item in session.items) else []
    log = _warm_log(session.config).open("w")  # noqa: SIM115 (the child keeps its own descriptor)
    session.config.stash[_WARMER] = subprocess.Popen(
        [sys.executable, str(Path(__file__).with_name("warm_quad_cache.py")), str(d), *measured_c],
        stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    log.close()  # the child has its own descriptor


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """The warming child never outlives the session."""
    proc = session.config.stash.get(_WARMER, None)
    if proc is not None and proc.poll() is None:
        proc.kill()
        proc.wait()


@pytest.fixture(scope="session")
def quad_synthesis_dir(request: pytest.FixtureRequest) -> Path:
    """The one LMI cache of every quadrotor test: the session's default cache (see pytest_configure).

    A cold 4.2 or 4.4.5 design takes a few seconds; sharing one directory solves each
    design once per run of the suite (and not again on the next run). It is the default
    cache, ``$XDG_CACHE_HOME/uvpilot/synthesis``, so tests running ``uvpilot`` or a daemon
    (which inherit XDG_CACHE_HOME) find the same entries from any working directory.
    The designs are solved by a child process started after collection
    (tests/warm_quad_cache.py); this waits for it, so no test writes the cache while
    the child does.
    """
    d = _quad_cache_dir(request.config)
    proc = request.config.stash.get(_WARMER, None)
    if proc is not None and proc.wait() != 0:
        import warnings

        warnings.warn(f"warming the quadrotor designs failed (exit {proc.returncode}); "
                      f"see {_warm_log(request.config)}")
    return d

