"""The supervisor on its own: events and time in, actions out, no socket and no clock.

Results and texts are those the daemon gave before the supervisor was split out of it
(the end-to-end tests over real sockets are the oracle; docs/mavlink.md "Commands").
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.configs import parse_config
from uvpilot.mavlink.autopilots import build_autopilot
from uvpilot.mavlink.mission_item import MissionItem
from uvpilot.mavlink.mission_items import home_position_item
from uvpilot.models.quadrotor import hover_state, to_nav_state
from uvpilot.loading.catalogue import load_airframe
from uvpilot.supervisor.events import (AnswerGcs, AutopilotAnswered, AutopilotSilent, AwaitAutopilotAck,
                                       ControlTick, FailsafeDecided, FromAutopilot, FromGcs, MissionLoaded,
                                       MonitorTick, PersistMission, SendAutopilot, SendGcs, ShuttingDown,
                                       StatusText, TelemetryTick)
from uvpilot.supervisor.failsafe import Action, Cause, FailsafeDecision
from uvpilot.supervisor.supervisor import AP_ACK_WAIT_S, Supervisor
from uvpilot.vehicles.modes import Mode

OK, DENIED, TEMP, UNSUP, FAILED = (mavlink2.MAV_RESULT_ACCEPTED, mavlink2.MAV_RESULT_DENIED,
                                   mavlink2.MAV_RESULT_TEMPORARILY_REJECTED, mavlink2.MAV_RESULT_UNSUPPORTED,
                                   mavlink2.MAV_RESULT_FAILED)
ARM = mavlink2.MAV_CMD_COMPONENT_ARM_DISARM
LINKS = 'autopilot: {url: "udpin:127.0.0.1:14550"}\ngcs: {url: "udpin:127.0.0.1:14560"}\n'
BOAT = "vehicle: usv\nvessel: thesis-3.1\nspeed_mps: 1.5\n" + LINKS
QUAD = "vehicle: quadrotor\nairframe: thesis-4.1\nspeed_mps: 0.8\n" + LINKS
_PACKERS: dict[tuple[int, int], mavlink2.MAVLink] = {}


def wire(msg, sysid=1, compid=1):  # type: ignore[no-untyped-def]
    """The message as received: packed and decoded, so it carries its source ids."""
    mav = _PACKERS.setdefault((sysid, compid), mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid))
    return mav.decode(bytearray(msg.pack(mav)))


def gcs(msg):  # type: ignore[no-untyped-def]
    return FromGcs(wire(msg, 255, 190))


def command(cmd: int, *params: float):  # type: ignore[no-untyped-def]
    p = (list(params) + [0.0] * 7)[:7]
    return gcs(mavlink2.MAVLink_command_long_message(1, 1, cmd, 0, *p))


class Bench:
    """A supervisor and a make-believe autopilot and ground station around it; ``t`` is the time, s."""

    def __init__(self, yaml: str, vessel) -> None:  # type: ignore[no-untyped-def]
        cfg = parse_config(yaml, "c.yaml")
        self.cfg = cfg
        self.sup = Supervisor(cfg, vessel, build_autopilot(cfg.adapter, cfg.rate_hz), cfg.kind.pipeline(vessel, cfg))
        self.t = 0.0
        self.boot_ms = 1000

    def do(self, event):  # type: ignore[no-untyped-def]
        return self.sup.handle(event, self.t)

    def autopilot(self, msg):  # type: ignore[no-untyped-def]
        return self.do(FromAutopilot(wire(msg, 1, 1)))

    def heartbeats(self, armed: bool = False) -> None:
        base = mavlink2.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0
        self.autopilot(mavlink2.MAVLink_heartbeat_message(self.cfg.kind.mav_type, mavlink2.MAV_AUTOPILOT_GENERIC,
                                                          base, 0, mavlink2.MAV_STATE_ACTIVE, 3))
        self.do(gcs(mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID,
                                                       0, 0, 0, 3)))

    def frame(self, north_m: float, east_m: float, down_m: float = 0.0, yaw_rad: float = 0.0):  # type: ignore[no-untyped-def]
        self.boot_ms += 100
        self.autopilot(mavlink2.MAVLink_local_position_ned_message(self.boot_ms, north_m, east_m, down_m, 0, 0, 0))
        return self.autopilot(mavlink2.MAVLink_attitude_message(self.boot_ms, 0, 0, yaw_rad, 0, 0, 0))

    def up(self, armed: bool = True, at=(10.0, 20.0), down_m: float = 0.0) -> None:  # type: ignore[no-untyped-def]
        """The autopilot heard, navigation flowing, the failsafes healthy; armed at ``at`` (home)."""
        self.heartbeats(armed)
        self.frame(*at, down_m)
        self.autopilot(mavlink2.MAVLink_gps_global_origin_message(473_977_000, 85_456_000, 0))
        self.do(MonitorTick())
        self.sup.home_ne = at

    def command(self, cmd: int, *params: float) -> int:
        [ack] = [a for a in self.do(command(cmd, *params)) if isinstance(a, AnswerGcs)]
        return ack.result


def texts(actions) -> list[str]:  # type: ignore[no-untyped-def]
    return [a.text for a in actions if isinstance(a, StatusText)]


def to_gcs(actions, mtype: str) -> list:  # type: ignore[no-untyped-def]
    return [a.msg for a in actions if isinstance(a, SendGcs) and a.msg.get_type() == mtype]


def to_ap(actions, mtype: str) -> list:  # type: ignore[no-untyped-def]
    return [m for a in actions if isinstance(a, SendAutopilot) for m in a.msgs if m.get_type() == mtype]


def waypoints(*points_ne: tuple[float, float], home: bool = True) -> list[MissionItem]:
    """Item 0 the home (the default gcs.mode_encoding, ardupilot, keeps ArduPilot's home item), then the waypoints.

    ``home`` False: PX4's convention, the waypoints from item 0.
    """
    return [home_position_item(0.0, 0.0, 0.0)] * home + [
        MissionItem(i, mavlink2.MAV_FRAME_LOCAL_NED, mavlink2.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 0.0, 0.0,
                    math.nan, int(n * 1e4), int(e * 1e4), 0.0) for i, (n, e) in enumerate(points_ne, start=home)]


@pytest.fixture
def boat() -> Bench:
    return Bench(BOAT, load_vessel("thesis-3.1"))


@pytest.fixture(scope="module")
def airframe():  # type: ignore[no-untyped-def]
    return load_airframe("thesis-4.1")


# ------------------------------------------------------------------ links
def test_companion_heartbeat_on_the_autopilot_link_from_the_start_once_a_second(boat):
    first = boat.do(MonitorTick())  # nothing heard yet: a listening autopilot learns where we are
    [hb] = to_ap(first, "HEARTBEAT")
    assert (hb.type, hb.autopilot) == (mavlink2.MAV_TYPE_ONBOARD_CONTROLLER, mavlink2.MAV_AUTOPILOT_INVALID)
    boat.t = 0.5
    assert to_ap(boat.do(MonitorTick()), "HEARTBEAT") == []
    boat.t = 1.0
    assert len(to_ap(boat.do(MonitorTick()), "HEARTBEAT")) == 1


def _gcs_beat(sysid: int = 255, compid: int = 190):  # type: ignore[no-untyped-def]
    return FromGcs(wire(mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID,
                                                           0, 0, mavlink2.MAV_STATE_ACTIVE, 3), sysid, compid))


def test_a_ground_station_heard_first_gets_the_vehicle_heartbeat_in_the_same_step(boat):
    # its first HEARTBEAT is answered with ours among the actions of that one event: no wait for the 1 Hz beat
    [hb] = to_gcs(boat.do(_gcs_beat()), "HEARTBEAT")
    assert (hb.type, hb.autopilot) == (mavlink2.MAV_TYPE_SURFACE_BOAT, mavlink2.MAV_AUTOPILOT_GENERIC)
    assert hb.system_status == mavlink2.MAV_STATE_BOOT  # the same HEARTBEAT the stream sends: no autopilot yet
    # the same ground station beating on (1 Hz) is not answered beat for beat
    for t in (1.0, 2.0, 3.0):
        boat.t = t
        assert to_gcs(boat.do(_gcs_beat()), "HEARTBEAT") == []
    # another ground station is answered at once too; the first, silent past gcs_timeout_s (5 s), again
    assert len(to_gcs(boat.do(_gcs_beat(254, 190)), "HEARTBEAT")) == 1
    boat.t = 3.0 + 5.0
    assert to_gcs(boat.do(_gcs_beat()), "HEARTBEAT") == []  # 5 s of silence is not more than the timeout
    boat.t = 8.0 + 5.01
    assert len(to_gcs(boat.do(_gcs_beat()), "HEARTBEAT")) == 1


def test_the_heartbeat_stream_keeps_its_1_hz_when_a_ground_station_is_answered(boat):
    beats = []
    for k in range(41):  # 4 s of 0.1 s telemetry ticks; a ground station announces itself at 0.55 s
        boat.t = 0.1 * k
        beats += [boat.t] * len(to_gcs(boat.do(TelemetryTick()), "HEARTBEAT"))
        if k == 5:
            boat.t = 0.55
            beats += [boat.t] * len(to_gcs(boat.do(_gcs_beat()), "HEARTBEAT"))
    assert beats == pytest.approx([0.0, 0.55, 1.0, 2.0, 3.0, 4.0])


def test_the_first_autopilot_heartbeat_asks_for_the_origin_and_ends_boot(boat):
    assert boat.sup.system_status() == mavlink2.MAV_STATE_BOOT
    boat.heartbeats()
    assert boat.sup.ap_seen
    boat.do(MonitorTick())
    assert not boat.sup.ap_lost and boat.sup.system_status() == mavlink2.MAV_STATE_STANDBY


# ------------------------------------------------------------------ arming
def test_arm_waits_for_the_autopilot_then_answers_and_sets_home(boat):
    boat.up(armed=False, at=(3.0, 4.0))
    first = boat.do(command(ARM, 1.0))
    [arm] = to_ap(first, "COMMAND_LONG")
    assert arm.command == ARM and arm.param1 == 1.0
    assert first[-1] == AwaitAutopilotAck(ARM, AP_ACK_WAIT_S)
    assert not any(isinstance(a, AnswerGcs) for a in first)  # the answer waits on the autopilot's
    boat.autopilot(mavlink2.MAVLink_command_ack_message(ARM, OK, 0, 0, 1, mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER))
    done = boat.do(AutopilotAnswered(ARM))
    assert texts(done) == ["uvpilot: armed"]
    assert done[-1] == AnswerGcs(ARM, OK, 255, 190)
    [home] = to_gcs(done, "HOME_POSITION")
    assert (home.x, home.y) == (3.0, 4.0) and boat.sup.home_ne == (3.0, 4.0) and boat.sup.ap.armed


@pytest.mark.parametrize("answer, text, result", [
    ("ack", "uvpilot: arm refused by autopilot (result 4)", FAILED),
    ("silent", "uvpilot: arm refused: no answer from autopilot", TEMP),
])
def test_an_arm_refused_or_unanswered_says_why(boat, answer, text, result):
    boat.up(armed=False)
    boat.do(command(ARM, 1.0))
    if answer == "ack":
        boat.autopilot(mavlink2.MAVLink_command_ack_message(ARM, FAILED, 0, 0, 1, 0))
        done = boat.do(AutopilotAnswered(ARM))
    else:
        done = boat.do(AutopilotSilent(ARM))
    assert texts(done) == [text] and len(text) < 50
    assert done[-1] == AnswerGcs(ARM, result, 255, 190) and not boat.sup.ap.armed


def test_arm_without_an_autopilot_is_refused_at_once(boat):
    actions = boat.do(command(ARM, 1.0))
    assert texts(actions) == ["uvpilot: arm refused: autopilot not connected"]
    assert actions[-1] == AnswerGcs(ARM, TEMP, 255, 190) and to_ap(actions, "COMMAND_LONG") == []


def test_disarm_holds_and_pauses_the_mission_before_asking(boat):
    boat.up()
    boat.sup.missions.seed(waypoints((60.0, 20.0)))
    assert boat.command(mavlink2.MAV_CMD_MISSION_START) == OK
    boat.do(command(ARM, 0.0))
    assert boat.sup.mode == Mode.HOLD and boat.sup.mission_state == mavlink2.MISSION_STATE_PAUSED
    assert not boat.sup.gnc.active


# ------------------------------------------------------------------ modes
def test_modes_and_their_refusals(boat):
    sup = boat.sup
    assert sup.set_mode(Mode.HOLD) == OK  # always
    assert sup.set_mode(Mode.GUIDED) == DENIED  # no autopilot, no navigation
    assert sup.set_mode(Mode.LAND) == UNSUP  # a boat cannot land
    boat.up(armed=False)
    assert sup.set_mode(Mode.GUIDED) == DENIED and sup.set_mode(Mode.RTL) == DENIED  # disarmed
    assert sup.set_mode(Mode.AUTO) == DENIED  # no mission
    sup.ap.armed = True
    actions = boat.do(command(mavlink2.MAV_CMD_DO_SET_MODE, 1, 15))  # ArduRover GUIDED
    assert actions[-1].result == OK and sup.mode == Mode.GUIDED
    [hb] = to_gcs(actions, "HEARTBEAT")  # told at once
    assert hb.custom_mode == 15
    assert sup.gnc.route.waypoints_ne.tolist() == [[10.0, 20.0]]  # station where it is
    assert boat.command(mavlink2.MAV_CMD_DO_SET_MODE, 1, 4) == OK and sup.mode == Mode.HOLD
    assert not sup.gnc.active


def test_set_mode_message_changes_mode_without_an_ack(boat):
    boat.up()
    actions = boat.do(gcs(mavlink2.MAVLink_set_mode_message(1, mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 11)))
    assert boat.sup.mode == Mode.RTL and not any(isinstance(a, AnswerGcs) for a in actions)
    assert texts(actions) == ["uvpilot: returning to launch (mode change)"]


# ------------------------------------------------------------------ the MAV_CMD table
@pytest.mark.parametrize("cmd, params, result", [
    (ARM, (0.5,), DENIED),
    (mavlink2.MAV_CMD_MISSION_START, (), DENIED),  # no mission
    (mavlink2.MAV_CMD_DO_SET_MODE, (1, 15, math.nan), OK),  # an unused param3 as NaN
    (mavlink2.MAV_CMD_DO_SET_MODE, (1.5, 15), DENIED),
    (mavlink2.MAV_CMD_DO_SET_MODE, (1, 99), UNSUP),
    (mavlink2.MAV_CMD_DO_PAUSE_CONTINUE, (0,), OK),
    (mavlink2.MAV_CMD_DO_PAUSE_CONTINUE, (2,), DENIED),
    (mavlink2.MAV_CMD_DO_PAUSE_CONTINUE, (1,), DENIED),  # continue: no mission to continue
    (mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH, (), OK),
    (mavlink2.MAV_CMD_NAV_LAND, (), UNSUP),  # a boat
    (mavlink2.MAV_CMD_DO_SET_MISSION_CURRENT, (0,), FAILED),  # no mission
    (mavlink2.MAV_CMD_DO_CHANGE_SPEED, (1, -1.0), OK),  # "no change"
    (mavlink2.MAV_CMD_DO_CHANGE_SPEED, (1, 1.0), DENIED),  # nothing flown
    (mavlink2.MAV_CMD_DO_CHANGE_SPEED, (1, 0.0), DENIED),
    (mavlink2.MAV_CMD_DO_REPOSITION, (-1, 0, 0, 0, 47.3978, 8.5457), DENIED),  # not GUIDED, no change-mode flag
    (mavlink2.MAV_CMD_DO_REPOSITION, (-1, 1, 0, 0, 47.3978, 8.5457), OK),
    (mavlink2.MAV_CMD_DO_REPOSITION, (-1, 1, 0, 0, 91.0, 8.5), DENIED),
    (mavlink2.MAV_CMD_DO_REPOSITION, (-1, 1, 0, 0, 48.5, 8.5), DENIED),  # 123 km away: beyond the local map
    (mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, (mavlink2.MAVLINK_MSG_ID_ATTITUDE, 100_000), OK),
    (mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, (math.nan, 100_000), DENIED),
    (mavlink2.MAV_CMD_REQUEST_MESSAGE, (mavlink2.MAVLINK_MSG_ID_AUTOPILOT_VERSION,), OK),
    (mavlink2.MAV_CMD_REQUEST_MESSAGE, (mavlink2.MAVLINK_MSG_ID_BATTERY_STATUS,), UNSUP),
    (mavlink2.MAV_CMD_REQUEST_MESSAGE, (math.nan,), DENIED),
    (mavlink2.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, (1,), OK),
    (mavlink2.MAV_CMD_DO_SET_HOME, (1,), UNSUP),  # not in the table
])
def test_every_command_an_armed_boat_handles(boat, cmd, params, result):
    boat.up()
    assert boat.command(cmd, *params) == result


def test_commands_are_a_table_and_land_is_in_it_only_for_a_vehicle_that_lands(boat, airframe):
    assert mavlink2.MAV_CMD_NAV_LAND not in boat.sup.commands
    assert mavlink2.MAV_CMD_NAV_LAND in Bench(QUAD, airframe).sup.commands
    assert {ARM, mavlink2.MAV_CMD_MISSION_START, mavlink2.MAV_CMD_DO_REPOSITION} <= boat.sup.commands


def test_requested_messages_follow_the_ack(boat):
    boat.up()
    actions = boat.do(command(mavlink2.MAV_CMD_REQUEST_MESSAGE, mavlink2.MAVLINK_MSG_ID_AUTOPILOT_VERSION))
    kinds = [a.msg.get_type() if isinstance(a, SendGcs) else type(a).__name__ for a in actions]
    assert kinds == ["AnswerGcs", "AUTOPILOT_VERSION"]


def test_commands_for_another_system_are_not_answered(boat):
    boat.up()
    other = gcs(mavlink2.MAVLink_command_long_message(7, 1, mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, *[0.0] * 7))
    assert boat.do(other) == [] and boat.sup.mode == Mode.HOLD


def test_reposition_flies_to_the_target_in_guided(boat):
    boat.up()
    assert boat.command(mavlink2.MAV_CMD_DO_REPOSITION, 1.2, 1, 0, 0, 47.3978, 8.5456) == OK
    [[n, e]] = boat.sup.gnc.route.waypoints_ne.tolist()
    assert boat.sup.mode == Mode.GUIDED and n == pytest.approx(11.1, abs=0.1) and abs(e) < 0.1
    assert boat.command(mavlink2.MAV_CMD_DO_CHANGE_SPEED, 1, 1.0) == OK and boat.sup.guided_speed_mps == 1.0


# ------------------------------------------------------------------ mission execution
def test_mission_start_reached_current_and_complete(boat):
    boat.up(at=(0.0, 0.0))
    boat.sup.missions.seed(waypoints((30.0, 0.0), (60.0, 0.0)))
    start = boat.do(command(mavlink2.MAV_CMD_MISSION_START))
    assert start[-1].result == OK and boat.sup.mode == Mode.AUTO
    assert texts(start) == ["uvpilot: mission started, 2 waypoints"]
    # item 0 is home (ArduPilot's convention): the mission starts at item 1, and the home is not in the total
    assert [(m.seq, m.total, m.mission_state) for m in to_gcs(start, "MISSION_CURRENT")] == \
        [(1, 2, mavlink2.MISSION_STATE_ACTIVE)]
    seen: list = []
    for north in np.arange(0.0, 62.0, 0.5):  # the boat where the line goes, heading north
        boat.t += 0.1
        boat.frame(float(north), 0.0)
        seen += boat.do(ControlTick(0.1))
    assert [m.seq for m in to_gcs(seen, "MISSION_ITEM_REACHED")] == [1, 2]
    assert [m.seq for m in to_gcs(seen, "MISSION_CURRENT")] == [2, 2]  # the next item, then the last reached
    assert to_gcs(seen, "MISSION_CURRENT")[-1].mission_state == mavlink2.MISSION_STATE_COMPLETE
    assert texts(seen) == ["uvpilot: mission complete"]
    assert boat.sup.mode == Mode.HOLD and boat.sup.missions.current_seq == 0  # a new start flies it again


def test_with_px4_encoding_item_0_is_the_first_waypoint_and_flown():
    boat = Bench(BOAT.replace('14560"}', '14560", mode_encoding: px4}'), load_vessel("thesis-3.1"))
    boat.up(at=(0.0, 0.0))
    boat.sup.missions.seed(waypoints((30.0, 0.0), (60.0, 0.0), home=False))  # PX4's convention: no home item
    assert boat.sup.missions.items[0].seq == 0 and boat.sup.missions.items[0].x == 30 * 10_000
    start = boat.do(command(mavlink2.MAV_CMD_MISSION_START))
    assert texts(start) == ["uvpilot: mission started, 2 waypoints"]
    assert [(m.seq, m.total) for m in to_gcs(start, "MISSION_CURRENT")] == [(0, 2)]
    seen: list = []
    for north in np.arange(0.0, 62.0, 0.5):
        boat.t += 0.1
        boat.frame(float(north), 0.0)
        seen += boat.do(ControlTick(0.1))
    assert [m.seq for m in to_gcs(seen, "MISSION_ITEM_REACHED")] == [0, 1]


def test_with_ardupilot_encoding_an_upload_whose_item_0_is_not_a_home_position_is_refused(boat):
    # a PX4-convention mission (item 0 its first real item) would otherwise lose that item unflown
    px4_style = waypoints((30.0, 0.0), (60.0, 0.0), home=False)
    assert boat.sup.upload_check(px4_style[0]) == mavlink2.MAV_MISSION_UNSUPPORTED_FRAME  # a local waypoint
    speed = MissionItem(0, mavlink2.MAV_FRAME_MISSION, mavlink2.MAV_CMD_DO_CHANGE_SPEED, 0, 1, 1.0, 1.5, -1.0, 0.0,
                        0, 0, 0.0)
    assert boat.sup.upload_check(speed) == mavlink2.MAV_MISSION_UNSUPPORTED
    assert boat.sup.upload_check(home_position_item(31.3, 121.4, 12.0)) == mavlink2.MAV_MISSION_ACCEPTED


def test_set_mission_current_outside_auto_only_points(boat):
    boat.up()
    boat.sup.missions.seed(waypoints((30.0, 0.0), (60.0, 0.0)))
    actions = boat.do(command(mavlink2.MAV_CMD_DO_SET_MISSION_CURRENT, 1))
    assert actions[-1].result == OK and boat.sup.mode == Mode.HOLD and boat.sup.missions.current_seq == 1
    assert boat.command(mavlink2.MAV_CMD_DO_SET_MISSION_CURRENT, 3) == FAILED  # home and 2 waypoints: 0..2


def test_a_restored_mission_waits_paused_for_a_start(boat):
    actions = boat.do(MissionLoaded(tuple(waypoints((30.0, 0.0), (60.0, 0.0))), 1))
    assert texts(actions) == ["uvpilot: restored mission, 3 items, current 1"]
    assert boat.sup.mission_state == mavlink2.MISSION_STATE_PAUSED and boat.sup.mode == Mode.HOLD
    assert texts(boat.do(MissionLoaded(error=True))) == ["uvpilot: stored mission unreadable, none loaded"]


def test_a_restore_says_what_was_restored_and_a_set_aside_mission_says_where_it_went(boat):
    report = "3-item mission saved 2026-12-24T01:02:03Z for usv sysid 1"
    actions = boat.do(MissionLoaded(tuple(waypoints((30.0, 0.0), (60.0, 0.0))), 2, report=report))
    assert texts(actions) == [f"uvpilot: restored {report}, current 2"]
    aside = ("stored 3-item mission saved 2026-12-24T01:02:03Z for usv sysid 1 not restored into quadrotor sysid 1: "
             "it was saved for usv sysid 1; set aside as mission-quadrotor-sys1.json.misfit")
    assert texts(boat.do(MissionLoaded(error=True, report=aside))) == [f"uvpilot: {aside}; none loaded"]


def test_lockstep_answers_each_frame_and_the_start_answers_the_frame_waited_on():
    boat = Bench(BOAT + "loop: {rate_hz: 50, lockstep: true}\n", load_vessel("thesis-3.1"))
    boat.up(at=(0.0, 0.0))
    boat.sup.missions.seed(waypoints((30.0, 0.0)))
    start = boat.do(command(mavlink2.MAV_CMD_MISSION_START))
    [demand] = to_ap(start, "SET_ACTUATOR_CONTROL_TARGET")
    assert demand.time_usec == boat.boot_ms * 1000  # the frame the SITL is waiting on
    [demand] = to_ap(boat.frame(0.1, 0.0), "SET_ACTUATOR_CONTROL_TARGET")  # a new frame: its answer at once
    assert demand.time_usec == boat.boot_ms * 1000 and demand.controls[3] > 0.0


@pytest.mark.parametrize("lockstep", [True, False])
def test_in_lockstep_a_long_step_of_its_own_is_not_a_silent_autopilot(lockstep: bool):
    # nav_stale_s 0.5 s: in lockstep the next frame comes only once the world has this step's demand, so the
    # wait for it starts when the daemon has handled the frame (here 0.6 s after it came); in real time frames
    # come on the autopilot's clock, and the wait counts from the frame's arrival
    boat = Bench(BOAT + f"loop: {{rate_hz: 50, lockstep: {str(lockstep).lower()}}}\n", load_vessel("thesis-3.1"))
    boat.up(at=(0.0, 0.0))
    assert boat.sup.fs_active == frozenset()
    boat.frame(0.0, 0.0)
    boat.sup.handled(0.6)
    boat.t = 0.65
    boat.do(MonitorTick())
    assert (Cause.NAV_STALE in boat.sup.fs_active) == (not lockstep)
    boat.heartbeats()  # the link itself is up: only the frames stop
    boat.t = 1.15  # 0.55 s after the step ended, no frame: stale either way
    boat.do(MonitorTick())
    assert Cause.NAV_STALE in boat.sup.fs_active


def test_in_lockstep_only_a_frame_restarts_the_wait_for_the_next():
    # a HEARTBEAT handled late says nothing about the frames: the wait still counts from the last frame's step
    boat = Bench(BOAT + "loop: {rate_hz: 50, lockstep: true}\n", load_vessel("thesis-3.1"))
    boat.up(at=(0.0, 0.0))
    boat.frame(0.0, 0.0)
    boat.sup.handled(0.1)
    boat.t = 0.55
    boat.heartbeats()
    boat.sup.handled(0.55)
    boat.t = 0.65
    boat.do(MonitorTick())
    assert Cause.NAV_STALE in boat.sup.fs_active


def test_a_mission_cleared_in_flight_holds_and_is_stored(boat):
    sup = _boat_in_auto(boat).sup
    actions = boat.do(gcs(mavlink2.MAVLink_mission_clear_all_message(1, 1, 0)))
    assert "uvpilot: mission changed, holding" in texts(actions)
    assert sup.mode == Mode.HOLD and not sup.gnc.active and PersistMission() in actions
    assert to_gcs(actions, "MISSION_CURRENT")[-1].mission_state == mavlink2.MISSION_STATE_NO_MISSION


# ------------------------------------------------------------------ failsafe reactions, a boat
def _decide(action: Action, *causes: Cause) -> FailsafeDecided:
    return FailsafeDecided(FailsafeDecision(action, frozenset(causes), ()))


def _boat_in_auto(boat: Bench) -> Bench:
    boat.up(at=(1.0, 2.0))
    boat.sup.missions.seed(waypoints((100.0, 100.0)))
    assert boat.command(mavlink2.MAV_CMD_MISSION_START) == OK
    return boat


def test_a_mission_start_before_the_first_navigation_is_not_yet_then_flies(boat):
    # armed as soon as the autopilot answers, but no position from it yet: "not yet" (a ground station
    # retries), never DENIED; with the first frame the same request is accepted
    boat.heartbeats(armed=True)
    boat.do(MonitorTick())
    boat.sup.missions.seed(waypoints((100.0, 100.0)))
    assert boat.sup.ap.armed and not boat.sup.ap_lost and boat.sup.ap.nav is None
    assert boat.command(mavlink2.MAV_CMD_MISSION_START) == TEMP
    assert boat.sup.mode != Mode.AUTO
    boat.frame(1.0, 2.0)
    assert boat.command(mavlink2.MAV_CMD_MISSION_START) == OK and boat.sup.mode == Mode.AUTO


def test_boat_stop_thrust_after_a_data_path_gap_resumes(boat):
    sup = _boat_in_auto(boat).sup
    boat.do(_decide(Action.STOP_THRUST, Cause.AUTOPILOT_LOST, Cause.NAV_STALE))
    assert sup.ap_lost and not sup.flying()
    boat.do(_decide(Action.CONTINUE))
    assert sup.mode == Mode.AUTO and sup.flying()


def test_boat_stop_thrust_for_a_fence_ends_in_hold():
    boat = Bench(BOAT + "failsafe: {actions: {geofence: stop-thrust}}\n", load_vessel("thesis-3.1"))
    sup = _boat_in_auto(boat).sup
    boat.do(_decide(Action.STOP_THRUST, Cause.GEOFENCE))
    assert boat.command(mavlink2.MAV_CMD_MISSION_START) == TEMP  # no thrust may be given now
    actions = boat.do(_decide(Action.CONTINUE))
    assert texts(actions) == ["uvpilot: holding: geofence breach"]
    assert sup.mode == Mode.HOLD and sup.mission_state == mavlink2.MISSION_STATE_PAUSED


def test_boat_return_then_hold(boat):
    sup = _boat_in_auto(boat).sup
    actions = boat.do(_decide(Action.RETURN, Cause.BATTERY_LOW))
    assert texts(actions) == ["uvpilot: returning to launch (battery low)"]
    assert sup.mode == Mode.RTL and sup.gnc.route.waypoints_ne.tolist() == [[1.0, 2.0]]
    boat.do(_decide(Action.HOLD, Cause.BATTERY_LOW, Cause.GEOFENCE))
    assert sup.mode == Mode.HOLD and not sup.gnc.active


def test_boat_monitor_raises_gcs_loss_from_stepped_time(boat):
    boat.up()
    boat.t = 30.0  # no ground-station HEARTBEAT for 30 s (the autopilot's goes on)
    boat.autopilot(mavlink2.MAVLink_heartbeat_message(boat.cfg.kind.mav_type, mavlink2.MAV_AUTOPILOT_GENERIC,
                                                      mavlink2.MAV_MODE_FLAG_SAFETY_ARMED, 0, 0, 3))
    boat.frame(10.0, 20.0)
    actions = boat.do(MonitorTick())
    [warning] = [a for a in actions if isinstance(a, StatusText)]
    assert warning.severity == mavlink2.MAV_SEVERITY_WARNING  # a boat's default for it: continue, told
    assert boat.sup.failsafe_action == Action.CONTINUE and Cause.GCS_LOST in boat.sup.fs_active


def test_shutting_down_stops_the_thrust(boat):
    boat.up()
    actions = boat.do(ShuttingDown())
    assert texts(actions) == ["uvpilot: shutting down, thrust stopped"]
    [demand] = to_ap(actions, "SET_ACTUATOR_CONTROL_TARGET")
    assert list(demand.controls[2:4]) == [0.0, 0.0]


# ------------------------------------------------------------------ failsafe reactions, a quadrotor
def _quad(airframe, up_m: float = 5.0) -> Bench:  # type: ignore[no-untyped-def]
    q = Bench(QUAD, airframe)
    q.up(at=(1.0, 2.0), down_m=-up_m)
    q.frame(10.0, 30.0, -up_m)
    assert q.sup.set_mode(Mode.GUIDED) == OK
    q.sup.last_flown_nav = q.sup.ap.nav
    return q


def test_quad_stop_thrust_in_the_air_lands(airframe):
    q = _quad(airframe)
    actions = q.do(_decide(Action.STOP_THRUST, Cause.NAV_STALE))
    assert "uvpilot: no stop thrust in the air: landing" in texts(actions)
    assert q.sup.failsafe_action == Action.LAND and not q.sup.fs_stop
    assert q.sup.mode == Mode.LAND and q.sup.gnc.route.kinds == ("land",)


def test_quad_stop_thrust_on_the_ground_stops(airframe):
    q = _quad(airframe)
    q.sup.ap.armed = False  # on the ground: disarmed
    q.do(_decide(Action.STOP_THRUST, Cause.GEOFENCE))
    assert q.sup.failsafe_action == Action.STOP_THRUST and q.sup.fs_stop


def test_quad_return_flies_home_then_lands(airframe):
    q = _quad(airframe)
    q.do(_decide(Action.RETURN, Cause.BATTERY_LOW))
    assert q.sup.mode == Mode.RTL and q.sup.gnc.route.kinds == ("waypoint", "land")
    np.testing.assert_allclose(q.sup.gnc.reference.points_neu, [[1.0, 2.0, 5.0], [1.0, 2.0, -0.1]], atol=1e-12)


def test_quad_a_failsafe_landing_goes_on_when_milder_causes_come(airframe):
    q = _quad(airframe)
    q.do(_decide(Action.LAND, Cause.BATTERY_LOW))
    route = q.sup.gnc.route
    q.do(_decide(Action.HOLD, Cause.GEOFENCE))
    q.do(_decide(Action.CONTINUE))
    assert q.sup.gnc.route is route and q.sup.landing_in_progress()


def test_quad_blind_descent_while_navigation_is_stale_then_landing_closed_loop(airframe):
    q = _quad(airframe)
    q.t = 5.0  # frames stopped at t = 0: stale after nav_stale_s
    actions = q.do(ControlTick(0.01))
    assert "uvpilot: no navigation: blind descent" in texts(actions) and q.sup.blind_active
    [demand] = to_ap(actions, "SET_ACTUATOR_CONTROL_TARGET")
    assert all(0.0 <= c <= 1.0 for c in demand.controls[:4])
    q.frame(10.5, 30.0, -4.0)  # fresh frames, still in the air
    back = q.do(ControlTick(0.01))
    assert "uvpilot: navigation back: landing" in texts(back)
    assert q.sup.mode == Mode.LAND and q.sup.gnc.route is q.sup.fs_land_route and not q.sup.blind_active


def test_quad_land_command_then_hold_once_landed(airframe):
    q = _quad(airframe, up_m=0.3)
    assert q.command(mavlink2.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 47.1, 8.5) == UNSUP  # elsewhere: a mission's job
    assert q.command(mavlink2.MAV_CMD_NAV_LAND) == OK and q.sup.mode == Mode.LAND
    landed = []
    for _ in range(400):  # on the pad, at rest: the pipeline's land leg ends
        q.t += 0.01
        q.frame(10.0, 30.0, 0.0)
        landed += q.do(ControlTick(0.01))
        if q.sup.mode == Mode.HOLD:
            break
    assert "uvpilot: landed, motors idle" in texts(landed) and q.sup.mode == Mode.HOLD


# ------------------------------------------------------------------ purity
def test_the_supervisor_package_imports_no_io():
    import ast
    from pathlib import Path

    import uvpilot.supervisor

    banned = {"asyncio", "socket", "time", "threading", "subprocess", "uvpilot.service"}
    for path in Path(uvpilot.supervisor.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            for name in names:
                assert not any(name == b or name.startswith(b + ".") for b in banned), (path.name, name)
