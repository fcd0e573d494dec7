"""What real ArduPilot Rover firmware does, flown in stepped time against the scripted Rover peer.

The supervisor with its real Rover adapter and the boat's GNC pipeline talks to
tests/peers/ardupilot_rover_peer.py through packed MAVLink (tests/peers/stepped.py): the
peer refuses GUIDED while armed until its position estimate is good (Rover/mode.cpp
``Mode::enter``), reverses on a yaw with vx < 0 (Rover/GCS_MAVLink_Rover.cpp), scales
SET_ATTITUDE_TARGET's thrust by its own WP_SPEED and answers PARAM_REQUEST_READ, and can
drop its radio for a few seconds or reboot. Minutes of firmware time run in seconds and
repeat exactly: no test here races the wall clock.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.catalogue import load_vessel

sys.path.insert(0, str(Path(__file__).resolve().parent / "peers"))
from ardupilot_rover_peer import RoverPeer, rover_args  # noqa: E402
from stepped import SteppedRun  # noqa: E402

START = mavlink2.MAV_CMD_MISSION_START
ARM = mavlink2.MAV_CMD_COMPONENT_ARM_DISARM
FAILED, ACCEPTED, IN_PROGRESS = (mavlink2.MAV_RESULT_FAILED, mavlink2.MAV_RESULT_ACCEPTED,
                                 mavlink2.MAV_RESULT_IN_PROGRESS)
ARM_T_S, START_T_S = 1.0, 2.0


def config(setpoint: str = "velocity_yaw", extra: str = "") -> str:
    return f"""
vehicle: usv
vessel: thesis-3.1
autopilot: {{url: "udpin:127.0.0.1:14550", kind: ardupilot-rover, setpoint: {setpoint}{extra}}}
gcs: {{url: "udpin:127.0.0.1:14560"}}
loop: {{rate_hz: 20}}
speed_mps: 1.5
path: straight
guidance:
  law: los
  lookahead: {{min_m: 2, max_m: 4, k_e1: 4, k_e2: 1}}
  switching: circle
"""


#: 12 m east then 12 m south then back west and north: legs at 90, 180 and 270 deg from north
SQUARE = """
vehicle: usv
vessel: thesis-3.1
frame: local
speed_mps: 1.5
path: straight
guidance:
  law: los
  lookahead: {min_m: 2, max_m: 4, k_e1: 4, k_e2: 1}
  switching: circle
waypoints:
  - [0, 12]
  - [-12, 12]
  - [-12, 0]
  - [0, 0]
"""
SHORT = SQUARE.split("waypoints:")[0] + "waypoints:\n  - [12, 0]\n  - [12, 10]\n"
NORTH = SQUARE.split("waypoints:")[0] + "waypoints:\n  - [12, 0]\n  - [24, 0]\n"


@pytest.fixture(scope="module")
def vessel():  # type: ignore[no-untyped-def]
    return load_vessel("thesis-3.1")


def flight(vessel, peer_argv: list[str], mission: str = SQUARE, setpoint: str = "velocity_yaw",  # type: ignore[no-untyped-def]
           extra: str = "", t_end_s: float = 120.0) -> SteppedRun:
    run = SteppedRun(config(setpoint, extra), vessel, RoverPeer, rover_args(peer_argv))
    run.load_mission(mission)
    run.command_at(ARM_T_S, ARM, 1.0)
    run.command_at(START_T_S, START)
    run.run_until(t_end_s)
    return run


# ---------------------------------------------------------------- GUIDED refused until the EKF uses GPS
# Without EKF_STATUS_REPORT (--no-ekf-report: a firmware that does not stream it) the adapter's fallback is to
# ask again after each refusal; with the report it waits for the estimate (the tests after these two).
def test_guided_refused_17_s_after_arming_is_asked_for_until_taken_and_the_mission_completes(vessel):
    run = flight(vessel, ["--position-ok-after", "17", "--no-ekf-report"], mission=NORTH)
    peer, seen = run.peer.report(), run.seen
    assert seen.completed_t is not None, seen.texts
    assert seen.reached == [2, 3]  # item 0 is home, item 1 the speed
    # the firmware refused each request until 17 s after the arm at 1 s; the adapter asked again a second
    # after each refusal (on the next 0.1 s monitor tick), so GUIDED came within 1.1 s of 18 s
    guided = [m for m in peer["modes"] if m["mode"] == "GUIDED"]
    assert len(guided) == 1 and ARM_T_S + 17.0 <= guided[0]["t"] <= ARM_T_S + 17.0 + 1.1 + 0.05
    refused = [c for c in peer["mode_commands"] if c["result"] == FAILED]
    # 16 s of refusals, one each 1.1 s at most: at least 14
    assert all(c["t"] < ARM_T_S + 17.0 + 0.05 for c in refused) and len(refused) >= 14
    # the ground station's MISSION_START: IN_PROGRESS (once a second meanwhile), then ACCEPTED when GUIDED held
    starts = [(t, r) for t, c, r in seen.acks if c == START]
    assert starts[0] == (pytest.approx(START_T_S), IN_PROGRESS)
    assert [r for _, r in starts[:-1]] == [IN_PROGRESS] * (len(starts) - 1) and len(starts) - 1 >= 16
    t_ok, final = starts[-1]
    assert final == ACCEPTED and guided[0]["t"] <= t_ok <= guided[0]["t"] + 1.1  # the next HEARTBEAT
    assert seen.text_matching("waiting for the autopilot to enter GUIDED")
    assert peer["violations"] == [] and peer["reverse_targets"] == 0


def test_guided_refused_past_the_mode_timeout_gives_up_saying_what_the_firmware_answered(vessel):
    run = flight(vessel, ["--position-ok-after", "40", "--no-ekf-report"], extra=", mode_timeout_s: 20",
                 t_end_s=30.0)
    seen = run.seen
    assert seen.completed_t is None
    [text] = seen.text_matching("no GUIDED")
    # the FAILED comes 10 ms after each request, the next request on the first 0.1 s monitor tick at least 1 s
    # later: at 2.0 + 1.1 k s, k = 0..18 (20.7 + 1.1 = 21.8 < 22), and at 22 s the 20 s since the start end it
    assert text == "uvpilot: no GUIDED: the autopilot answered FAILED to 19 requests in 20 s, holding"
    assert seen.results(START)[-1] == FAILED and seen.results(START)[0] == IN_PROGRESS
    assert run.sup.mode.name == "HOLD"
    mode_commands = run.peer.report()["mode_commands"]
    assert len(mode_commands) == 19 and mode_commands[-1]["t"] == pytest.approx(21.8)  # none after giving up


def test_with_the_ekf_report_guided_is_asked_for_once_the_estimate_is_good_and_the_wait_is_said(vessel):
    """EKF_STATUS_REPORT in the ardupilotmega dialect: no request is refused, none is sent while the filter is in
    constant-position mode, and GUIDED is asked for within one report (0.5 s) and a monitor tick of 18 s."""
    run = flight(vessel, ["--position-ok-after", "17"], mission=NORTH)
    peer, seen = run.peer.report(), run.seen
    assert seen.completed_t is not None, seen.texts
    assert run.sup.ap.ekf_flags is not None and run.sup.ap.ekf_flags & 16  # EKF_POS_HORIZ_ABS, read from the link
    assert [c["result"] for c in peer["mode_commands"] if c["param2"] == 15] == [ACCEPTED]  # asked once, taken
    guided = [m for m in peer["modes"] if m["mode"] == "GUIDED"]
    assert len(guided) == 1 and ARM_T_S + 17.0 <= guided[0]["t"] <= ARM_T_S + 17.0 + 0.5 + 0.1 + 0.05
    [waiting] = seen.text_matching("waiting for the autopilot's position estimate")
    assert waiting == ("uvpilot: waiting for the autopilot's position estimate before asking for GUIDED "
                       "(EKF_STATUS_REPORT 0x00a7: attitude, horizontal velocity, vertical velocity, absolute "
                       "altitude, constant-position mode)")
    assert seen.text_matching("the autopilot's position estimate is good: asking for GUIDED")
    assert peer["violations"] == []


def test_an_estimate_that_never_comes_good_gives_up_at_the_mode_timeout_naming_the_flags(vessel):
    run = flight(vessel, ["--position-ok-after", "40"], extra=", mode_timeout_s: 20", t_end_s=30.0)
    [text] = run.seen.text_matching("no GUIDED")
    assert text == ("uvpilot: no GUIDED: its position estimate was not good within 20 s (EKF_STATUS_REPORT "
                    "0x00a7: attitude, horizontal velocity, vertical velocity, absolute altitude, constant-position "
                    "mode), holding")
    assert run.peer.report()["mode_commands"] == []  # nothing was asked that the firmware would refuse
    assert run.seen.results(START)[-1] == FAILED


def _stepped(vessel, peer_argv: list[str]) -> SteppedRun:  # type: ignore[no-untyped-def]
    run = SteppedRun(config(), vessel, RoverPeer, rover_args(peer_argv))
    run.load_mission(NORTH)
    run.command_at(ARM_T_S, ARM, 1.0)
    run.command_at(START_T_S, START)
    return run


def test_a_resent_mission_start_is_told_in_progress_and_not_started_again(vessel):
    run = _stepped(vessel, ["--position-ok-after", "5"])
    run.command_at(START_T_S + 0.5, START)  # a ground station that did not hear the first answer
    run.run_until(60.0)
    assert run.seen.completed_t is not None
    assert len(run.seen.text_matching("mission started")) == 1
    starts = run.seen.results(START)
    assert starts[:2] == [IN_PROGRESS, IN_PROGRESS] and starts.count(ACCEPTED) == 1 and starts[-1] == ACCEPTED


def test_a_hold_while_waiting_for_guided_ends_the_mission_start_failed(vessel):
    run = _stepped(vessel, ["--position-ok-after", "20"])
    run.command_at(5.0, mavlink2.MAV_CMD_DO_PAUSE_CONTINUE, 0.0)  # pause: HOLD
    run.run_until(8.0, until_complete=False)
    assert run.sup.mode.name == "HOLD"
    assert run.seen.results(START)[-1] == FAILED
    assert run.seen.results(mavlink2.MAV_CMD_DO_PAUSE_CONTINUE) == [ACCEPTED]


# ---------------------------------------------------------------- the reverse rule
def test_a_square_with_south_and_west_legs_is_driven_forward_and_completes(vessel):
    run = flight(vessel, [])
    peer = run.peer.report()
    assert run.seen.completed_t is not None and run.seen.reached == [2, 3, 4, 5]  # after home and speed
    # velocity only (type_mask 3559): the heading is the velocity's, so Rover never reverses
    st = peer["setpoints"]["SET_POSITION_TARGET_LOCAL_NED"]
    assert set(st["masks"]) == {"3559"}
    assert peer["reverse_targets"] == 0 and min(run.peer.speed_targets) >= 0.0
    n, e = peer["position_ne"]
    assert abs(n) < 3.0 and abs(e) < 3.0  # back at the start, within the switching circle


# ---------------------------------------------------------------- WP_SPEED read from the firmware
def test_attitude_thrust_is_scaled_by_the_firmware_wp_speed_not_the_config(vessel):
    # the config says wp_speed_mps 2 (the fallback); the firmware's WP_SPEED is 5
    run = flight(vessel, ["--wp-speed", "5"], mission=SHORT, setpoint="attitude_yaw_rate",
                 extra=", wp_speed_mps: 2")
    peer = run.peer.report()
    assert run.seen.completed_t is not None
    assert peer["param_reads"] == ["WP_SPEED"]
    assert run.seen.text_matching("uvpilot: WP_SPEED 5 m/s read from the autopilot")
    # thrust = 1.5 / 5 = 0.3, which the firmware turns back into 0.3 * 5 = 1.5 m/s (not 0.75 * 5 = 3.75)
    asked = sorted(s for s in run.peer.speed_targets if s > 0)
    assert asked[len(asked) // 2] == pytest.approx(1.5, abs=1e-6)
    assert max(asked) <= 1.5 + 1e-6


# ---------------------------------------------------------------- a dropout is not a reboot
def test_a_3_s_radio_dropout_keeps_the_mission_running(vessel):
    run = flight(vessel, ["--dropout-after", "4", "--dropout-s", "3"])
    peer, seen = run.peer.report(), run.seen
    assert peer["dropouts"] == 1
    assert seen.completed_t is not None and seen.reached == [2, 3, 4, 5]  # after home and speed
    assert not seen.text_matching("rebooted") and not seen.text_matching("mode taken")
    # the link-loss failsafe stopped the thrust for the gap and resumed when it cleared (a data-path gap)
    assert seen.text_matching("uvpilot: autopilot link regained")
    assert len(peer["mode_commands"]) == 1  # GUIDED asked for once: the firmware stayed in it throughout


def test_a_reboot_is_told_by_the_boot_time_and_holds(vessel):
    run = flight(vessel, ["--reboot-after", "4", "--reboot-silence", "3"], t_end_s=20.0)
    seen = run.seen
    assert seen.completed_t is None
    [(t_rebooted, _)] = [(t, x) for t, x in seen.texts if x == "uvpilot: autopilot rebooted, holding"]
    # GUIDED taken at the 2 s request; silent from 4 s later for 3 s: back at 9 s, the boot time restarted at 0
    # in its first telemetry, the event told on the next 0.1 s monitor tick
    assert 9.0 <= t_rebooted <= 9.0 + 0.1 + 0.02
    assert [c["param2"] for c in run.peer.report()["mode_commands"]] == [15.0]  # not taken again


def test_before_the_autopilot_is_heard_the_daemon_says_what_it_waits_for(vessel):
    run = SteppedRun(config(), vessel, RoverPeer, rover_args([]))
    run.peer.deaf_until = 25.0  # a silent autopilot link for 25 s
    run.run_until(25.0, until_complete=False)
    said = [t for t, x in run.seen.texts
            if x == "uvpilot: waiting for autopilot HEARTBEAT on udpin:127.0.0.1:14550"]
    assert said == [pytest.approx(0.1), pytest.approx(10.1), pytest.approx(20.1)]  # at once, then every 10 s
