"""Shared test helpers: start real uvpilot processes on 127.0.0.1 and always stop them."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Iterator

import pytest

from uvpilot.service.demo import free_udp_ports, stop_process

ROOT = Path(__file__).resolve().parents[1]


def config_text(*, ap_port: int, gcs_port: int, log_dir: Path, lockstep: bool, path: str = "straight",
                heartbeat_timeout_s: float = 3.0, extra_guidance: str = "", state_dir: Path | None = None) -> str:
    """A service config whose guidance and control equal a mission's defaults plus ``path``."""
    return f"""
vehicle: usv
vessel: thesis-3.1
autopilot: {{url: "udpin:127.0.0.1:{ap_port}", heartbeat_timeout_s: {heartbeat_timeout_s}}}
gcs: {{url: "udpin:127.0.0.1:{gcs_port}", heartbeat_timeout_s: 5}}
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
                 speedup: float = 1.0, heartbeat_timeout_s: float = 3.0, state_dir: Path | None = None) -> None:
        self.tmp = tmp
        self.mission = mission
        self.ap_port, self.gcs_port = free_udp_ports(2)
        self.config = tmp / "service.yaml"
        self.config.write_text(config_text(ap_port=self.ap_port, gcs_port=self.gcs_port, log_dir=tmp / "daemon",
                                           lockstep=lockstep, path=path, heartbeat_timeout_s=heartbeat_timeout_s,
                                           state_dir=state_dir))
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
