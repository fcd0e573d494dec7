"""A parameter that enters an LMI design (SF_DESIGN_SPD, the Serret-Frenet design speed of 3.2) set while
running: accepted, the present design flies on while a worker process solves the new one, then the law
flies it; a design that cannot be solved puts the parameter back.

The first tests are the parameter service alone (its actions); the last one is a real daemon on
127.0.0.1 with an empty synthesis cache, told over MAVLink.
"""

from __future__ import annotations

import asyncio
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.configs import parse_config
from uvpilot.mavlink.statustext import StatusTextReader
from uvpilot.mavlink.transport import open_endpoint
from conftest import free_udp_ports
from uvpilot.service.demo import stop_process
from uvpilot.service.param_service import VehicleParameters
from uvpilot.supervisor.events import Redesign, SendGcs

ROOT = Path(__file__).resolve().parents[1]
REAL32 = mavlink2.MAV_PARAM_TYPE_REAL32


def _config(law: str, ap_port: int = 14550, gcs_port: int = 14560, extra: str = ""):  # type: ignore[no-untyped-def]
    return parse_config(f"""vehicle: usv
vessel: thesis-3.2
autopilot: {{url: "udpin:127.0.0.1:{ap_port}"}}
gcs: {{url: "udpin:127.0.0.1:{gcs_port}"}}
speed_mps: 0.1
control: {{law: {law}}}
{extra}""", "sf.yaml")


def _set(value: float):  # type: ignore[no-untyped-def]
    return mavlink2.MAVLink_param_set_message(1, 1, b"SF_DESIGN_SPD", value, REAL32)


def _service(law: str):  # type: ignore[no-untyped-def]
    cfg = _config(law)
    vessel = load_vessel("thesis-3.2")
    return VehicleParameters.restore(cfg, cfg.kind.speed_band_mps(vessel, cfg))


def test_a_new_design_speed_for_a_law_that_designs_with_it_asks_for_a_redesign() -> None:
    vp, cfg = _service("sf-controller-1")
    old = cfg.control.sf.design_speed_mps
    actions = vp.handle(_set(0.15))
    [redesign] = [a for a in actions if isinstance(a, Redesign)]
    assert (redesign.name, redesign.value) == ("SF_DESIGN_SPD", pytest.approx(0.15))
    assert redesign.config.control.sf.design_speed_mps == pytest.approx(0.15)
    assert redesign.previous.control.sf.design_speed_mps == old
    values = [a.msg for a in actions if isinstance(a, SendGcs) and a.msg.get_type() == "PARAM_VALUE"]
    assert values and values[-1].param_value == pytest.approx(0.15)  # accepted at once: the design follows
    # the same value again changes nothing and designs nothing
    assert not any(isinstance(a, Redesign) for a in vp.handle(_set(0.15)))


def test_a_law_that_does_not_design_with_it_only_takes_the_number() -> None:
    vp, _ = _service("los-heading")
    actions = vp.handle(_set(0.15))
    assert not any(isinstance(a, Redesign) for a in actions)
    assert vp.server.cfg.control.sf.design_speed_mps == pytest.approx(0.15)


def test_a_design_that_could_not_be_solved_puts_the_parameter_back() -> None:
    vp, cfg = _service("sf-controller-1")
    [redesign] = [a for a in vp.handle(_set(0.15)) if isinstance(a, Redesign)]
    actions = vp.revert(redesign.previous, "SF_DESIGN_SPD")
    assert not any(isinstance(a, Redesign) for a in actions)
    [told] = [a.msg for a in actions if isinstance(a, SendGcs) and a.msg.get_type() == "PARAM_VALUE"]
    assert told.param_value == pytest.approx(cfg.control.sf.design_speed_mps)
    assert vp.server.cfg.control.sf.design_speed_mps == cfg.control.sf.design_speed_mps


@pytest.mark.asyncio
async def test_a_daemon_redesigns_off_the_loop_and_says_when_the_new_design_flies(tmp_path: Path) -> None:
    ap_port, gcs_port = free_udp_ports(2)
    config = tmp_path / "sf.yaml"
    config.write_text(f"""vehicle: usv
vessel: thesis-3.2
autopilot: {{url: "udpin:127.0.0.1:{ap_port}"}}
gcs: {{url: "udpin:127.0.0.1:{gcs_port}"}}
speed_mps: 0.1
control: {{law: sf-controller-1}}
log: {{dir: {tmp_path / 'logs'}}}
state: {{dir: {tmp_path / 'state'}}}
""")
    cache = tmp_path / "cache"
    env = dict(os.environ, PYTHONUNBUFFERED="1", XDG_CACHE_HOME=str(cache))
    daemon = subprocess.Popen([sys.executable, "-m", "uvpilot.cli", "run", "--config", str(config)], cwd=ROOT,
                              env=env, stdout=(tmp_path / "daemon.out").open("w"), stderr=subprocess.STDOUT)
    ep = None
    texts: list[str] = []
    reader = StatusTextReader()

    def log() -> str:
        files = sorted((tmp_path / "logs").glob("*-daemon.log"))
        return (files[0].read_text() if files else "") + (tmp_path / "daemon.out").read_text()

    async def until(pred, wall_s: float) -> bool:  # type: ignore[no-untyped-def]
        """Read what the daemon says (its STATUSTEXTs joined) until ``pred()``; a deadline, not a pace."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + wall_s
        next_hb = 0.0
        while loop.time() < deadline and not pred():
            if loop.time() >= next_hb:
                ep.send(mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID,
                                                           0, 0, 0, 3))
                next_hb = loop.time() + 0.5
            m = await ep.recv(0.2)
            if m is not None and m.get_type() == "STATUSTEXT" and (t := reader.feed(m)) is not None:
                texts.append(t)
        return pred()

    try:
        ep = await open_endpoint(f"udpout:127.0.0.1:{gcs_port}", source_system=255,
                                 source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
        # an empty cache: the start flies los-heading while its worker solves the first design
        assert await until(lambda: "takes over" in log(), 120.0), log()
        designs = len(list((cache / "uvpilot" / "synthesis").glob("*.npz")))
        ep.send(_set(0.15))
        assert await until(lambda: any("flies it" in t for t in texts), 120.0), (texts, log())
    finally:
        if ep is not None:
            ep.close()
        code = stop_process(daemon)
    assert code == 0, log()
    said = [t for t in texts if "SF_DESIGN_SPD" in t]
    assert said[0] == "uvpilot: SF_DESIGN_SPD 0.15: re-designing sf-controller-1; its present design flies until then"
    assert said[-1].startswith("uvpilot: SF_DESIGN_SPD 0.15: design ready after ")
    assert said[-1].endswith(" s, sf-controller-1 flies it")
    # the worker solved the design at 0.15 m/s into the cache the daemon reads: one more entry than before
    assert len(list((cache / "uvpilot" / "synthesis").glob("*.npz"))) > designs
    assert "re-design for SF_DESIGN_SPD = 0.15 solved in" in log()
