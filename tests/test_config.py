"""Service configuration and vessel files (uvpilot.config)."""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
from pathlib import Path

import pytest

from uvpilot import shipped
from uvpilot.config import LinkConfig, ServiceConfig, check_link_url
from uvpilot.loading.catalogue import available_vessels, load_vessel
from uvpilot.loading.configs import load_config, parse_config
from uvpilot.control.params import ControlParams, HeadingControlParams, SpeedControlParams
from uvpilot.errors import ConfigError, MissionError
from uvpilot.guidance.params import AlosParams, GuidanceParams, IlosParams, LookaheadParams
from uvpilot.loading.missions import parse_mission
from uvpilot.models.vessel import ActuatorParams

ROOT = Path(__file__).resolve().parents[1]
SITL = ROOT / "config" / "usv-sitl.yaml"

BASE = """\
vehicle: usv
vessel: thesis-3.1
autopilot: {url: "udpin:127.0.0.1:14550"}
gcs: {url: "udpout:10.0.0.2:14550"}
speed_mps: 1.5
"""


def parse(text: str) -> ServiceConfig:
    return parse_config(text, "c.yaml")


def error_of(text: str) -> ConfigError:
    with pytest.raises(ConfigError) as ei:
        parse(text)
    return ei.value


def test_usv_sitl_config():
    c = load_config(SITL)
    assert c.source == str(SITL)
    assert (c.vehicle, c.vessel, c.system_id, c.component_id) == ("usv", "thesis-3.1", 1, 1)
    assert c.autopilot == LinkConfig("udpin:127.0.0.1:14550", 3.0)
    assert c.gcs == LinkConfig("udpin:127.0.0.1:14560", 5.0)
    assert (c.rate_hz, c.lockstep, c.default_speed_mps) == (50.0, True, 1.5)
    assert c.guidance == GuidanceParams(
        law="alos", path="straight",
        lookahead=LookaheadParams(time_varying=True, min_m=2.0, max_m=6.0, k_e1=4.0, k_e2=1.0),
        alos=AlosParams(k_o=100.0, kappa=2.1, beta_min_rad=-math.radians(20), beta_max_rad=math.radians(20)),
        ilos=IlosParams(sigma=0.2),
    )
    assert c.control == ControlParams(HeadingControlParams(1.0, 0.9, math.inf, 0.5, math.radians(45.0)),
                                     SpeedControlParams(1.0, 3.0))
    # relative directories are the user's state directory's (never the working directory's)
    home = Path(os.environ["XDG_STATE_HOME"]) / "uvpilot"
    assert (c.log_dir, c.state_dir) == (str(home / "usv-sitl" / "logs"), str(home / "usv-sitl" / "state"))


def test_state_and_log_directories_outside_the_working_directory(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "xdg"))
    c = parse(BASE + "log: {dir: runs}\nstate: {dir: /var/lib/uvpilot/state}\n")
    assert (c.log_dir, c.state_dir) == (str(tmp_path / "xdg" / "uvpilot" / "runs"), "/var/lib/uvpilot/state")
    monkeypatch.setenv("XDG_STATE_HOME", "relative/ignored")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert parse(BASE + "log: {dir: runs}\n").log_dir == str(tmp_path / "home" / ".local" / "state" / "uvpilot" / "runs")


def test_defaults():
    c = parse(BASE)
    assert (c.system_id, c.component_id, c.rate_hz, c.lockstep) == (1, 1, 50.0, False)
    assert c.autopilot.heartbeat_timeout_s == 3.0
    assert c.guidance == GuidanceParams() and c.control == ControlParams()
    assert (c.log_dir, c.state_dir) == (None, None)


@pytest.mark.parametrize("log", ["log: ~\n", "log: {dir: ~}\n", ""])
def test_no_log_dir(log):
    assert parse(BASE + log).log_dir is None


def test_guidance_section_is_read_like_a_missions():
    section = "guidance:\n  law: ilos\n  lookahead: {delta_m: 3}\n  switching: circle\n  ilos: {sigma: 0.4}\n"
    c = parse(BASE + "path: straight\n" + section)
    m = parse_mission("vehicle: usv\nvessel: thesis-3.1\nspeed_mps: 1\npath: straight\nwaypoints: [[1, 2]]\n"
                      + section, "m.yaml")
    assert c.guidance == m.guidance
    assert c.guidance.lookahead == LookaheadParams(time_varying=False, delta_m=3.0)


def test_with_overrides():
    c = load_config(SITL)
    d = c.with_overrides(autopilot_url="tcp:192.168.1.5:5760", log_dir="/tmp/run1")
    assert d.autopilot == LinkConfig("tcp:192.168.1.5:5760", 3.0)
    assert d.gcs == c.gcs and d.log_dir == "/tmp/run1"
    assert dataclasses.replace(d, autopilot=c.autopilot, log_dir=c.log_dir) == c
    assert c.with_overrides() == c
    with pytest.raises(ConfigError) as ei:
        c.with_overrides(gcs_url="http://x")
    assert ei.value.field == "gcs.url" and ei.value.file == "<command line>"


@pytest.mark.parametrize(
    "url",
    ["udpin:127.0.0.1:14550", "udpin:0.0.0.0:14550", "udpout:10.1.2.3:14550", "udp:localhost:1",
     "tcp:127.0.0.1:5760", "tcpin:0.0.0.0:65535", "/dev/ttyUSB0", "/dev/ttyACM0,921600",
     "/dev/serial/by-id/usb-ArduPilot_fmuv3-if00,57600", "COM4,115200"],
)
def test_good_urls(url):
    assert check_link_url(url) is None
    assert parse(BASE.replace("udpin:127.0.0.1:14550", url)).autopilot.url == url


@pytest.mark.parametrize(
    "url, why",
    [
        ("http://127.0.0.1:80", "expected a link URL starting with udpin:, udpout:, udp:, tcp:, tcpin:"),
        ("udpin:127.0.0.1", "expected udpin:HOST:PORT"),
        ("udpin:14550", "expected udpin:HOST:PORT"),
        ("udp:host:0", "expected a port number 1..65535"),
        ("tcp:host:70000", "expected a port number 1..65535"),
        ("/dev/ttyUSB0,fast", "positive integer baud"),
        ("/dev/ttyUSB0,0", "positive integer baud"),
        ("ttyUSB0", "serial device path"),
        ("", "expected a link URL"),
    ],
)
def test_bad_urls(url, why):
    assert why in check_link_url(url)


@pytest.mark.parametrize(
    "text, line, field, message",
    [
        (BASE + "system_id: 0\n", 6, "system_id", "expected an integer >= 1 and <= 255, got 0"),
        (BASE + "system_id: 256\n", 6, "system_id", "got 256"),
        (BASE + "component_id: 1.0\n", 6, "component_id", "expected an integer"),
        (BASE + "loop: {rate_hz: 0.5}\n", 6, "loop.rate_hz", "expected a number >= 1 and <= 1000, got 0.5"),
        (BASE + "loop: {rate_hz: 1001}\n", 6, "loop.rate_hz", "got 1001"),
        (BASE + "loop: {lockstep: 'true'}\n", 6, "loop.lockstep", "expected true or false, got 'true'"),
        (BASE + "loop: {rate: 50}\n", 6, "loop.rate", "unknown key 'rate' (did you mean 'rate_hz'?)"),
        (BASE + "logs: {dir: x}\n", 6, "logs", "unknown key 'logs' (did you mean 'log'?)"),
        (BASE.replace("udpin:127.0.0.1:14550", "udpin:127.0.0.1:x"), 3, "autopilot.url", "expected a port number"),
        (BASE.replace('{url: "udpout:10.0.0.2:14550"}', '{url: "udpout:10.0.0.2:14550", heartbeat_timeout_s: 0}'),
         4, "gcs.heartbeat_timeout_s", "expected a number > 0, got 0"),
        (BASE.replace('gcs: {url: "udpout:10.0.0.2:14550"}\n', ""), 1, None, "missing required key 'gcs'"),
        (BASE.replace("speed_mps: 1.5", "speed_mps: -1"), 5, "speed_mps", "expected a number > 0"),
        (BASE.replace("thesis-3.1", "ghost"), 2, "vessel", "unknown vessel 'ghost'; available vessels: thesis-3.1"),
        (BASE.replace("vehicle: usv", "vehicle: quadrotor"), 2, "vessel", "a quadrotor configuration has no vessel"),
        (BASE + "guidance: {law: lqr}\n", 6, "guidance.law", "expected one of los, ilos, alos"),
        (BASE + "log: {dir: 3}\n", 6, "log.dir", "expected a non-empty string, got 3"),
        (BASE + "state: logs\n", 6, "state", "expected a mapping, got 'logs'"),
    ],
)
def test_config_errors(text, line, field, message):
    e = error_of(text)
    assert isinstance(e, MissionError)  # ConfigError is a MissionError
    assert (e.file, e.line, e.field or None) == ("c.yaml", line, field), str(e)
    assert message in e.message, str(e)


def test_unreadable_config():
    with pytest.raises(ConfigError, match="cannot read the file"):
        load_config(ROOT / "config" / "nope.yaml")


# ---------------------------------------------------------------- vessels

def test_available_vessels():
    assert {"thesis-3.1", "thesis-3.2"} <= set(available_vessels())


def test_names_resolve_to_the_packages_own_files():
    import uvpilot
    from uvpilot.loading.catalogue import resolve_vessel
    from uvpilot.loading.catalogue import load_airframe

    pkg = Path(uvpilot.__file__).resolve().parent
    assert resolve_vessel("thesis-3.1") == pkg / "vehicles" / "usv" / "vessels" / "thesis-3.1.yaml"
    assert shipped.lpv_table_file("thesis-table-4.3") == pkg / "vehicles" / "usv" / "lpv" / "thesis-table-4.3.yaml"
    assert shipped.airframe_file("thesis-4.1") == pkg / "vehicles" / "quadrotor" / "airframes" / "thesis-4.1.yaml"
    assert load_airframe("thesis-4.1").name and load_vessel("thesis-4.3").name
    # the checkout's top-level config/ and missions/ are the same files
    root = Path(__file__).resolve().parents[1]
    assert (root / "config" / "usv-sitl.yaml").resolve() == pkg / "shipped" / "config" / "usv-sitl.yaml"
    assert (root / "missions" / "thesis").resolve() == pkg / "shipped" / "missions" / "thesis"


def test_thesis_3_1_vessel_differential_thrust():
    v = load_vessel("thesis-3.1")
    assert v.name == "thesis-3.1" and v.length_m == 1.0
    assert (v.m11, v.m22, v.m33, v.d11, v.d22, v.d33) == (1.956, 2.405, 0.403, 2.436, 12.992, 0.0564)
    assert v.steering.kind == "differential_thrust" and v.steering.moment_per_unit == 0.07
    assert v.steering.actuator == ActuatorParams(limit=6.0, rate_limit=30.0, a_per_s=10.0, b_per_s=10.0, unit="N")
    # 6 N of thrust difference on a 0.07 m arm
    assert v.max_yaw_moment_nm == pytest.approx(0.42, abs=1e-12)
    p = v.propulsion.actuator
    assert (p.bounds, p.limit, p.rate_limit, p.a_per_s, p.b_per_s, p.unit) == ((-3.0, 8.0), 8.0, 20.0, 5.0, 5.0, "N")


def test_thesis_3_2_vessel_rudder_in_radians():
    v = load_vessel("thesis-3.2")
    a = v.steering.actuator
    assert v.steering.kind == "rudder" and a.unit == "rad"
    assert a.limit == math.radians(35.0) and a.rate_limit == math.radians(20.0)
    assert (a.a_per_s, a.b_per_s) == (1.0, 1.0)
    # 0.44887 N m/rad * 0.61087 rad = 0.27420 N m
    assert v.max_yaw_moment_nm == pytest.approx(0.27420, abs=1e-5)
    assert v.propulsion.actuator.bounds == (-5.0, 10.0)


def test_thesis_4_3_vessel_at_nominal_mass():
    v = load_vessel("thesis-4.3")
    # Table 4.3 at m = 23.8 kg: m11 = m + 2, m22 = m - 10, d33 = 1.9 + 0.046 m
    assert (v.m11, v.m22, v.m33, v.d11, v.d22) == (25.8, 13.8, 2.76, 0.7225, 0.8897)
    assert v.d33 == pytest.approx(1.9 + 0.046 * 23.8, abs=1e-12)
    a = v.steering.actuator
    assert v.steering.kind == "rudder" and a.unit == "rad" and a.limit == math.radians(30.0)
    # N_theta = 0.0284 N m/deg in N m/rad; the thesis's B_r = N_theta / m33 = 0.01028 per degree
    assert v.steering.moment_per_unit == pytest.approx(0.0284 * 180.0 / math.pi, abs=1e-5)
    assert v.steering.moment_per_unit * math.pi / 180.0 / v.m33 == pytest.approx(0.01028, abs=1e-5)
    assert v.propulsion.actuator.bounds == (-2.0, 2.0)


def vessel_error(tmp_path, old: str, new: str, name: str = "thesis-3.1") -> ConfigError:
    f = tmp_path / "v.yaml"
    text = shipped.vessel_file(name).read_text()
    assert old in text
    f.write_text(text.replace(old, new))
    with pytest.raises(ConfigError) as ei:
        load_vessel(str(f))
    assert ei.value.file == str(f.resolve())
    return ei.value


@pytest.mark.parametrize(
    "old, new, field, message",
    [
        ("  arm_m: 0.07", "  limit_deg: 30", "steering.limit_deg",
         "unknown key 'limit_deg' (did you mean 'limit_n'?); "
         "allowed keys: kind, arm_m, limit_n, rate_limit_n_s, a_per_s, b_per_s"),
        ("kind: differential_thrust", "kind: jet", "steering.kind", "expected one of rudder, differential_thrust"),
        ("  min_n: -3.0", "  min_n: 1.0", "propulsion.min_n", "expected a number <= 0, got 1"),
        ("m11: 1.956\n", "", None, "missing required key 'm11'"),
        ("d33: 0.0564", "d33: 0", "d33", "expected a number > 0, got 0"),
        ("  limit_n: 6.0", "  limit_n: .nan", "steering.limit_n", "got .nan"),
    ],
)
def test_vessel_errors(tmp_path, old, new, field, message):
    e = vessel_error(tmp_path, old, new)
    assert (e.field or None) == field and message in e.message, str(e)


def test_rudder_limit_beyond_90_deg(tmp_path):
    e = vessel_error(tmp_path, "limit_deg: 35.0", "limit_deg: 120", name="thesis-3.2")
    assert e.field == "steering.limit_deg" and e.line == 17


def test_unknown_vessel_names_the_referring_file():
    with pytest.raises(ConfigError) as ei:
        load_vessel("ghost", source="missions/x.yaml")
    assert ei.value.file == "missions/x.yaml" and ei.value.field == "vessel"
    assert "available vessels: thesis-3.1, thesis-3.2" in ei.value.message


def test_vessel_path_relative_to_the_referring_file(tmp_path):
    shutil.copy(shipped.vessel_file("thesis-3.2"), tmp_path / "b.yaml")
    assert load_vessel("b.yaml", source=str(tmp_path / "cfg.yaml")) == load_vessel("thesis-3.2")


def test_control_sf_section_selects_a_serret_frenet_law():
    c = parse(BASE.replace("thesis-3.1", "thesis-3.2")
              + "control:\n  law: sf-controller-3\n  sf: {design_speed_mps: 0.2}\n")
    assert c.control.law == "sf-controller-3" and c.control.sf.design_speed_mps == 0.2
    assert c.control.heading == HeadingControlParams() and c.control.speed == SpeedControlParams()
    e = error_of(BASE + "control:\n  sf: {design_speed_mps: -1}\n")
    assert (e.line, e.field) == (7, "control.sf.design_speed_mps")
    assert "> 0" in e.message


# ---------------------------------------------------------------- signing key files
SIGNED = """\
vehicle: usv
vessel: thesis-3.1
autopilot: {url: "udpin:127.0.0.1:14550"}
gcs:
  url: "udpin:127.0.0.1:14560"
  signing_key_file: KEYFILE
speed_mps: 1.5
"""


def _signed_config(tmp_path, key_file: str, data: bytes = bytes(32), mode: int = 0o600, write: bool = True):
    if write:
        key = tmp_path / "keys" / "gcs.key"
        key.parent.mkdir(exist_ok=True)
        key.write_bytes(data)
        os.chmod(key, mode)
    cfg = tmp_path / "service.yaml"
    cfg.write_text(SIGNED.replace("KEYFILE", key_file))
    return cfg


def test_signing_key_file_is_taken_from_the_config_directory(tmp_path, monkeypatch):
    monkeypatch.chdir("/")  # the working directory must not matter
    c = load_config(_signed_config(tmp_path, "keys/gcs.key"))
    assert c.gcs.signing_key_file == str((tmp_path / "keys/gcs.key").resolve())
    assert c.autopilot.signing_key_file is None
    assert c.with_overrides(gcs_url="udpin:127.0.0.1:9999").gcs.signing_key_file == c.gcs.signing_key_file
    absolute = load_config(_signed_config(tmp_path, str(tmp_path / "keys/gcs.key")))
    assert absolute.gcs.signing_key_file == c.gcs.signing_key_file


@pytest.mark.parametrize("key_file, data, mode, write, message", [
    ("keys/missing.key", bytes(32), 0o600, True, "does not exist"),
    ("keys/gcs.key", bytes(32), 0o644, True, "permissions 0644"),
    ("keys/gcs.key", bytes(32), 0o640, True, "chmod 600"),
    ("keys/gcs.key", bytes(31), 0o600, True, "exactly 32 raw bytes"),
])
def test_signing_key_file_errors_name_file_line_and_field(tmp_path, key_file, data, mode, write, message):
    cfg = _signed_config(tmp_path, key_file, data, mode, write)
    with pytest.raises(ConfigError) as ei:
        load_config(cfg)
    e = ei.value
    assert (e.file, e.line, e.field) == (str(cfg), 6, "gcs.signing_key_file"), str(e)
    assert message in e.message, str(e)
    assert str(e).startswith(f"{cfg}:6: gcs.signing_key_file: "), str(e)
# ---------------------------------------------------------------- failsafe section

def test_failsafe_defaults_follow_the_link_timeouts():
    from uvpilot.supervisor.failsafe import FailsafeParams

    c = parse(BASE)
    assert c.failsafe == FailsafeParams(autopilot_timeout_s=3.0, gcs_timeout_s=5.0) and c.fence_items == ()
    c = parse(BASE.replace('"udpin:127.0.0.1:14550"}', '"udpin:127.0.0.1:14550", heartbeat_timeout_s: 1.5}')
              .replace('"udpout:10.0.0.2:14550"}', '"udpout:10.0.0.2:14550", heartbeat_timeout_s: 8}'))
    assert (c.failsafe.autopilot_timeout_s, c.failsafe.gcs_timeout_s) == (1.5, 8.0)


def test_failsafe_section_maps_to_failsafe_params_and_fence_items():
    from pymavlink.dialects.v20 import common as mavlink2

    from uvpilot.supervisor.failsafe import Action, Cause

    c = parse(BASE + """\
failsafe:
  gcs_timeout_s: 1
  autopilot_timeout_s: 2
  nav_stale_s: 0.3
  clear_after_s: 4
  battery_low_fraction: 0.15
  battery_clear_fraction: 0.3
  actions: {gcs_lost: return, geofence: stop-thrust}
  fence:
    margin_m: 3
    clear_m: 0.5
    zones:
      - {type: inclusion, frame: global, group: 2, polygon: [[31.3, 121.4], [31.301, 121.4], [31.301, 121.401]]}
      - {type: exclusion, frame: local, center: [40, -25.5], radius_m: 8}
""")
    f = c.failsafe
    assert (f.gcs_timeout_s, f.autopilot_timeout_s, f.nav_stale_s, f.clear_after_s) == (1.0, 2.0, 0.3, 4.0)
    assert (f.battery_low_fraction, f.battery_clear_fraction) == (0.15, 0.3)
    assert (f.fence_margin_m, f.fence_clear_m) == (3.0, 0.5)
    assert f.actions[Cause.GCS_LOST] == Action.RETURN and f.actions[Cause.GEOFENCE] == Action.STOP_THRUST
    assert f.actions[Cause.BATTERY_LOW] == Action.RETURN  # unchanged default
    items = c.fence_items
    assert [it.command for it in items] == [mavlink2.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION] * 3 + \
        [mavlink2.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION]
    assert [it.seq for it in items] == [0, 1, 2, 3]
    assert {it.mission_type for it in items} == {mavlink2.MAV_MISSION_TYPE_FENCE}
    assert (items[1].x, items[1].y, items[1].param1, items[1].param2) == (313010000, 1214000000, 3.0, 2.0)
    assert (items[3].frame, items[3].x, items[3].y, items[3].param1) == (mavlink2.MAV_FRAME_LOCAL_NED, 400000,
                                                                          -255000, 8.0)


FS = BASE + "failsafe:\n"


@pytest.mark.parametrize("text, line, field, message", [
    (FS + "  actions: {geofence: rtl}\n", 7, "failsafe.actions.geofence",
     "expected one of continue, return, hold, stop-thrust; got 'rtl'"),
    (FS + "  actions: {fence: hold}\n", 7, "failsafe.actions.fence", "unknown key 'fence'"),
    (FS + "  gcs_timeout_s: 0\n", 7, "failsafe.gcs_timeout_s", "expected a number > 0, got 0"),
    (FS + "  battery_low_fraction: 0.3\n", 6, "failsafe", "battery thresholds need 0 <= low < clear <= 1"),
    (FS + "  fence:\n    zones:\n      - {type: inclusion, frame: local, polygon: [[0, 0], [0, 5]]}\n", 9,
     "failsafe.fence.zones[0].polygon", "at least 3 points, got 2"),
    (FS + "  fence:\n    zones:\n      - {type: inclusion, frame: global, center: [91, 0], radius_m: 5}\n", 9,
     "failsafe.fence.zones[0].center[0]", "expected a number >= -90 and <= 90, got 91"),
    (FS + "  fence:\n    zones:\n      - {type: inclusion, frame: local, center: [0, 0], radius_m: 0}\n", 9,
     "failsafe.fence.zones[0].radius_m", "expected a number > 0, got 0"),
    (FS + "  fence:\n    zones:\n      - {type: exclusion, frame: local, group: 1, center: [0, 0], radius_m: 3}\n",
     9, "failsafe.fence.zones[0].group", "only an inclusion zone has a group"),
    (FS + "  fence:\n    zones:\n      - {type: inclusion, frame: local}\n", 9, "failsafe.fence.zones[0]",
     "expected exactly one of 'polygon'"),
    (FS + "  fence:\n    zones:\n      - {type: inside, frame: local, center: [0, 0], radius_m: 3}\n", 9,
     "failsafe.fence.zones[0].type", "expected one of inclusion, exclusion"),
    (FS + "  fence:\n    zones:\n      - {type: inclusion, frame: local, center: [0, 0, 1], radius_m: 3}\n", 9,
     "failsafe.fence.zones[0].center", "expected a pair [north_m, east_m], got 3 values"),
    (FS + "  fence: {margin: 2}\n", 7, "failsafe.fence.margin", "unknown key 'margin' (did you mean 'margin_m'?)"),
])
def test_failsafe_config_errors(text, line, field, message):
    e = error_of(text)
    assert (e.file, e.line, e.field or None) == ("c.yaml", line, field), str(e)
    assert message in e.message, str(e)


def test_example_config_failsafe_section():
    from uvpilot.supervisor.failsafe import Action, Cause

    c = load_config(SITL)
    assert c.failsafe.gcs_timeout_s == 5.0 and c.failsafe.actions[Cause.GCS_LOST] == Action.CONTINUE
    assert c.fence_items == ()
