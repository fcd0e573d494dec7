"""Online re-synthesis in flight (issue 12.2): the 4.4 laws re-design for a settled rudder-effectiveness
estimate, in-process (uvpilot sim's loop) and in a real daemon over MAVLink in lockstep.

The mission is the 4.4.4 rudder-fault case (vessel thesis-4.3 on model (178), the rudder at 50 % from 4 s,
missions/thesis/lpv-scenario2.yaml) on a route with three gentle turns after the fault (18-27 deg), so the
heading loop still has work to do on the weakened rudder once the new gain flies. The LPV observer's
rudder estimate settles near 0.5 a few seconds after the fault; with threshold 0.7 and settle_s 2 the
re-design starts once it has held within the 0.05 band for 2 s.
"""

from __future__ import annotations

import asyncio
import dataclasses
import functools
import math
import time
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from conftest import Stack
from uvpilot.control.lpv_design import design
from uvpilot.control.params import ResynthesisParams
from uvpilot.errors import MissionError
from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.configs import parse_config
from uvpilot.loading.missions import load_mission
from uvpilot.mavlink.gcs_client import upload_mission
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.statustext import StatusTextReader
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.service.design_worker import DesignFailed, DesignWorker, PendingDesign
from uvpilot.service.ground_station import announce_and_wait, start_mission
from uvpilot.sitl.inprocess import SimRun, run_mission
from uvpilot.vehicles.resynthesis import ResynthesisRequest

FAULT_START_S = 4.0
SETTLE_S = 2.0
DELAY_S = 0.5
RESYNTHESIS = f"{{enabled: true, threshold: 0.7, settle_s: {SETTLE_S:g}, band: 0.05, delay_s: {DELAY_S:g}}}"

MISSION = f"""vehicle: usv
vessel: thesis-4.3
frame: local
speed_mps: 0.5
path: straight
guidance:
  law: los
  lookahead: 4
  switching: along_track
control:
  law: lpv-lqr
  resynthesis: {RESYNTHESIS}
waypoints:
  - [0, 0]
  - [5, 5]
  - [15, 10]
  - [25, 20]
  - [35, 25]
sim:
  start: {{north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 0.5}}
  duration_s: 150
  dt_s: 0.01
  faults:
    - {{actuator: rudder, kind: loe, value: 0.5, start_s: {FAULT_START_S:g}}}
"""


def _mission(tmp_path: Path, text: str = MISSION) -> Path:
    path = tmp_path / "rudder-fault.yaml"
    path.write_text(text)
    return path


def _fly(mission_path: Path, law: str, enabled: bool) -> SimRun:
    m = load_mission(mission_path)
    control = dataclasses.replace(m.control, law=law, resynthesis=dataclasses.replace(m.control.resynthesis,
                                                                                        enabled=enabled))
    return run_mission(dataclasses.replace(m, control=control))


def _heading_rms_deg(run: SimRun, from_s: float) -> float:
    """RMS of psi - psi_d (wrapped) from ``from_s`` on, while the guidance flies the route, deg."""
    t, psi, psi_d = (run.trace.column(c) for c in ("t_s", "psi_rad", "psi_d_rad"))
    err = np.arctan2(np.sin(psi - psi_d), np.cos(psi - psi_d))
    keep = (t >= from_s) & np.isfinite(err)
    return math.degrees(float(np.sqrt(np.mean(err[keep] ** 2))))


@pytest.mark.parametrize("law", ["lpv-lqr", "lpv-ftc"])
def test_a_settled_rudder_fault_is_redesigned_once_and_the_turns_after_it_fly_no_worse(tmp_path: Path,
                                                                                        law: str) -> None:
    path = _mission(tmp_path)
    with_rs, without = _fly(path, law, True), _fly(path, law, False)
    assert with_rs.summary.completed and without.summary.completed
    assert without.resyntheses == []
    [event] = with_rs.resyntheses  # once: the estimate stays at its level for the rest of the run
    req = event.request
    assert (req.law, req.channel, event.error) == (law, "RUD", None)
    # settled means within the 0.05 band of a level below 0.7; the true effectiveness is 0.5
    assert abs(req.effectiveness - 0.5) <= 0.05
    # it cannot settle before the fault plus settle_s; the new gain flies at the first step >= delay_s later
    assert req.t_s >= FAULT_START_S + SETTLE_S
    assert event.in_use_t_s is not None and 0 <= event.in_use_t_s - (req.t_s + DELAY_S) < 0.01 + 1e-9
    # until the switch the two runs are one; from it on the heading is tracked no worse on the weakened rudder
    n = int(np.searchsorted(with_rs.trace.column("t_s"), event.in_use_t_s))  # the rows before the switch
    for c in ("t_s", "north_m", "east_m", "psi_rad", "rudder"):
        np.testing.assert_array_equal(with_rs.trace.column(c)[:n], without.trace.column(c)[:n])
    assert _heading_rms_deg(with_rs, event.in_use_t_s) <= _heading_rms_deg(without, event.in_use_t_s)


def test_a_healthy_rudder_is_never_redesigned(tmp_path: Path) -> None:
    healthy = MISSION.replace("  faults:\n", "  faults: []\n").replace(
        f"    - {{actuator: rudder, kind: loe, value: 0.5, start_s: {FAULT_START_S:g}}}\n", "")
    assert _fly(_mission(tmp_path, healthy), "lpv-lqr", True).resyntheses == []


def test_the_switch_moves_the_rudder_command_by_the_gain_change_times_one_step_of_the_error(tmp_path: Path) -> None:
    """The new gain takes over with the law's integrals rescaled so that its command at the last state is the
    old gain's (LpvFtcController.retarget); so at the first step on it the rudder command differs from the
    run without re-synthesis by (dK_x (e_k - e_k-1))_rudder alone: dK_x the change of the gain on
    x - x_r = [u - u_r, psi - psi_r, r], e_k - e_k-1 that error's change over one 0.01 s step (a hard switch
    would move it by (dK x_a)_rudder). The error and gains are read from the law after each step."""
    path = _mission(tmp_path)
    seen: dict[bool, list[tuple[np.ndarray, np.ndarray, float, np.ndarray]]] = {True: [], False: []}  # per step

    def watcher(key: bool):  # type: ignore[no-untyped-def]
        def observe(plant, gnc, out) -> None:  # type: ignore[no-untyped-def]
            law, d, g = gnc.controller.law, out.diag, out.guidance
            if "lpv_u_mps" not in d:  # the route's end: no law step
                return
            x = np.array([d["lpv_u_mps"] - g.speed_cmd_mps,
                          math.remainder(d["lpv_psi_rad"] - g.heading_cmd_rad, 2 * math.pi), d["lpv_r_rad_s"]])
            seen[key].append((law.state().z, x, d["lpv_theta_rad"], law.gains.K[0].copy()))
        return observe

    m = load_mission(path)
    runs = {}
    for on in (True, False):
        control = dataclasses.replace(m.control, resynthesis=dataclasses.replace(m.control.resynthesis, enabled=on))
        runs[on] = run_mission(dataclasses.replace(m, control=control), observe=watcher(on))
    [event] = runs[True].resyntheses
    k = int(np.searchsorted(runs[True].trace.column("t_s"), event.in_use_t_s))  # the first step on the new gains
    z_before, e_before = seen[False][k - 1][0], seen[False][k - 1][1]
    _, e, theta_on, k_new = seen[True][k]
    _, e_off, theta_off, k_old = seen[False][k]
    np.testing.assert_array_equal(e, e_off)  # the same state at the switch step
    jump = abs(theta_on - theta_off)
    bound = abs(float((k_new - k_old)[1, 2:] @ (e - e_before)))
    hard = abs(float((k_new - k_old)[1] @ np.concatenate([z_before, e])))
    assert jump <= bound * (1 + 1e-9) + 1e-12
    assert hard > 100 * jump  # what the rescaling saved


def test_a_config_that_asks_for_resynthesis_with_a_law_that_cannot_is_refused() -> None:
    base = """vehicle: usv
vessel: thesis-4.3
autopilot: {url: "udpin:127.0.0.1:14550"}
gcs: {url: "udpin:127.0.0.1:14560"}
speed_mps: 0.5
control:
  law: los-heading
  resynthesis: {enabled: true}
"""
    with pytest.raises(MissionError) as err:
        parse_config(base, "rs.yaml")
    assert str(err.value).startswith("rs.yaml:8: control.resynthesis.enabled: online re-synthesis re-designs")
    assert "lpv-ftc, lpv-lqr" in str(err.value)
    with pytest.raises(MissionError, match=r"rs.yaml:8: control.resynthesis.threshold: expected a number > 0 "
                                           r"and <= 1, got 1.5"):
        parse_config(base.replace("law: los-heading", "law: lpv-lqr").replace("{enabled: true}",
                                                                              "{enabled: true, threshold: 1.5}"),
                     "rs.yaml")
    with pytest.raises(MissionError, match=r"rs.yaml:8: control.resynthesis.*rearm_change must be"):
        parse_config(base.replace("law: los-heading", "law: lpv-lqr").replace("{enabled: true}",
                                                                              "{enabled: true, band: 0.2}"), "rs.yaml")
    cfg = parse_config(base.replace("law: los-heading", "law: lpv-lqr"), "rs.yaml")
    assert cfg.control.resynthesis == ResynthesisParams(enabled=True)


def test_a_pipeline_flying_another_law_refuses_the_redesign_and_keeps_its_law() -> None:
    vessel = load_vessel("thesis-4.3")
    cfg = parse_config(f"""vehicle: usv
vessel: thesis-4.3
autopilot: {{url: "udpin:127.0.0.1:14550"}}
gcs: {{url: "udpin:127.0.0.1:14560"}}
speed_mps: 0.5
control: {{law: lpv-lqr, resynthesis: {RESYNTHESIS}}}
""", "rs.yaml")
    waiting = cfg.kind.pipeline_awaiting_design(vessel, cfg)
    assert waiting is not None
    gnc, fallback = waiting  # a start whose design is not solved yet flies the LOS heading cascade
    req = ResynthesisRequest("lpv-lqr", "RUD", 0.5, SETTLE_S, 10.0, 0.0,
                             functools.partial(design, vessel.lpv, rudder_effectiveness=0.5))
    before = gnc.controller
    with pytest.raises(ValueError, match="does not fly lpv-lqr"):
        gnc.adopt_resynthesis(req, req.solve())
    assert gnc.controller is before and fallback == "los-heading"


def test_an_in_process_redesign_that_fails_says_why_and_the_present_gain_flies_on(tmp_path: Path) -> None:
    """The in-process side (uvpilot.sitl.inprocess) given a request whose design refuses its level (l = 0):
    an event with the design's own error, nothing handed to the pipeline at any later step."""
    from uvpilot.sitl.inprocess import _Resynthesis

    vessel = load_vessel("thesis-4.3")
    m = load_mission(_mission(tmp_path))
    gnc = m.kind.pipeline(vessel, m)
    law, design_before = gnc.controller, gnc.controller.design
    req = ResynthesisRequest("lpv-lqr", "RUD", 0.0, SETTLE_S, 10.0, 0.0,
                             functools.partial(design, vessel.lpv, rudder_effectiveness=0.0))
    side = _Resynthesis()
    side.begin(req)
    side.before_step(gnc, 10.01)
    side.at_end()
    [event] = side.events
    assert event.in_use_t_s is None and "rudder_effectiveness must be in (0, 1]" in str(event.error)
    assert gnc.controller is law and gnc.controller.design is design_before


@pytest.mark.asyncio
async def test_a_design_worker_reports_a_failed_resynthesis(tmp_path: Path) -> None:
    """A re-design that cannot be solved comes back as DesignFailed with its reason (the daemon then says
    so and the present gain flies on): here the design's own check of the effectiveness."""
    vessel = load_vessel("thesis-4.3")
    cfg = parse_config("""vehicle: usv
vessel: thesis-4.3
autopilot: {url: "udpin:127.0.0.1:14550"}
gcs: {url: "udpin:127.0.0.1:14560"}
speed_mps: 0.5
control: {law: lpv-lqr}
""", "rs.yaml")
    job = functools.partial(design, vessel.lpv, tmp_path, rudder_effectiveness=0.0)
    worker = DesignWorker(PendingDesign(cfg, vessel, "fault estimate RUD 0.00", "lpv-lqr", job=job))
    try:
        worker.start()
        with pytest.raises(DesignFailed, match=r"ValueError: rudder_effectiveness must be in \(0, 1\], got 0.0"):
            await asyncio.wait_for(worker.wait(), 60.0)
    finally:
        worker.stop()
    assert worker.pid is None


# ---------------------------------------------------------------- a real daemon, lockstep SITL, over MAVLink

def _service_config(stack: Stack) -> str:
    """The mission's law and re-synthesis as a service configuration. The actuator-fault failsafe continues:
    the LPV observer's estimate dips to 0.05 for a moment at the start (t = 0.05 s, before any fault), below
    its 0.1 outage threshold, and whether the monitor's tick sees that instant depends on the wall clock;
    re-designing is this vehicle's answer to the fault, not holding."""
    return f"""vehicle: usv
vessel: thesis-4.3
autopilot: {{url: "udpin:127.0.0.1:{stack.ap_port}", heartbeat_timeout_s: 3}}
gcs: {{url: "udpin:127.0.0.1:{stack.gcs_port}", heartbeat_timeout_s: 5}}
loop: {{rate_hz: 100, lockstep: true}}
speed_mps: 0.5
path: straight
guidance:
  law: los
  lookahead: 4
  switching: along_track
control:
  law: lpv-lqr
  resynthesis: {RESYNTHESIS}
failsafe: {{actions: {{actuator_fault: continue}}}}
log: {{dir: "{stack.tmp / 'daemon'}"}}
"""


@pytest.mark.slow
@pytest.mark.asyncio
@pytest.mark.timeout(240)
async def test_a_daemon_redesigns_in_a_worker_and_says_when_and_why_over_mavlink(tmp_path: Path) -> None:
    path = _mission(tmp_path)
    local = _fly(path, "lpv-lqr", True)
    [event] = local.resyntheses
    level = f"{event.request.effectiveness:.2f}"
    stack = Stack(tmp_path, path, lockstep=True)
    stack.config.write_text(_service_config(stack))
    texts: list[str] = []
    reader = StatusTextReader()
    stack.start()
    ep = None
    try:
        ep = await open_endpoint(stack.gcs_url, source_system=255, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
        assert await announce_and_wait(ep, 1, timeout_s=60.0) is not None, stack.logs()
        items = mission_to_items(load_mission(path))
        assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert await start_mission(ep, 1), stack.logs()
        deadline = time.monotonic() + 180.0  # a deadline, not a pace: the loop ends when the text comes
        while time.monotonic() < deadline and not any("gain in use" in t for t in texts):
            msg = await ep.recv(timeout_s=0.5)
            if msg is not None and msg.get_type() == "STATUSTEXT" and (t := reader.feed(msg)) is not None:
                texts.append(t)
    finally:
        if ep is not None:
            ep.close()
        codes = stack.stop()
    assert codes == (0, 0), stack.logs()
    said = [t for t in texts if "settled for" in t or "gain in use" in t]
    assert len(said) == 2, (texts, stack.logs())
    # the lockstep run is the in-process run until the switch: the same level settles at the same step
    assert said[0] == (f"uvpilot: fault estimate RUD {level} settled for 2 s: re-designing lpv-lqr; "
                       f"its present gain flies until then"), (texts, stack.logs())
    assert len(said) == 2 and said[1].startswith(f"uvpilot: RUD {level}: new lpv-lqr gain in use after ")
    assert said[1].endswith(" s"), texts
    log = next((tmp_path / "daemon").glob("*-daemon.log")).read_text()
    assert f"fault estimate RUD {level} settled for 2 s at t = {event.request.t_s:.2f} s: re-designing" in log
    assert "re-design for fault estimate RUD" in log and "the new lpv-lqr gain flies from the next step" in log
