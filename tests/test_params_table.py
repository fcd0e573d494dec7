"""The parameter table (names declared once, from the schema), the ramp into the pipeline, the pure server."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.guidance.route import Route
from uvpilot.loading.configs import parse_config
from uvpilot.loading.catalogue import load_vessel
from uvpilot.mavlink.param_protocol import ParamServer
from uvpilot.models.signals import NavState
from uvpilot.param_table import (
    ACTION_OF_CAUSE, NAME_MAX, PARAM_NAMES, TUNABLE_FIELDS, TUNABLE_RECORDS, ParamRefused, ParamTable,
)
from uvpilot.supervisor.param_ramp import PARAM_RAMP_S, RampedPipeline
from uvpilot.vehicles.failsafe_actions import Cause
from uvpilot.vehicles.registry import KINDS

BOAT = """
vehicle: usv
vessel: thesis-3.1
autopilot: {url: "udpin:127.0.0.1:14551"}
gcs: {url: "udpin:127.0.0.1:14550"}
speed_mps: 1.5
guidance: {law: alos, lookahead: 4}
control: {heading: {integral_time_s: .inf}}
"""


def _boat(text: str = BOAT):  # type: ignore[no-untyped-def]
    cfg = parse_config(text, "boat.yaml")
    return cfg, ParamTable.for_vehicle(cfg.kind.param_groups, cfg.kind.can_land, (0.0, 3.0))


# ---------------------------------------------------------------- the names

def test_every_tunable_field_has_one_name_of_at_most_16_characters() -> None:
    declared = {(r.name, f.key) for r in TUNABLE_RECORDS for f in r.fields}
    declared |= {(rec, f.key) for rec, f in TUNABLE_FIELDS}
    assert declared == set(PARAM_NAMES), "PARAM_NAMES must name every tunable field and nothing else"
    names = list(PARAM_NAMES.values()) + list(ACTION_OF_CAUSE.values())
    assert len(names) == len(set(names)), "a parameter name is used twice"
    assert max(len(n) for n in names) <= NAME_MAX
    assert all(n == n.upper() and n.replace("_", "").isalnum() for n in names)  # ArduPilot's style
    assert set(ACTION_OF_CAUSE) == set(Cause)


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_each_kind_has_a_table_of_unique_names(kind: str) -> None:
    k = KINDS[kind]
    t = ParamTable.for_vehicle(k.param_groups, k.can_land)
    names = [s.name for s in t.specs]
    assert len(names) == len(set(names)) and all(len(n) <= NAME_MAX for n in names)
    assert "WP_SPEED" in names and "FS_GCS_TIMEOUT" in names and "FENCE_MARGIN" in names


def test_values_are_in_yaml_units_and_enums_are_documented() -> None:
    cfg, t = _boat()
    v = t.values(cfg)
    assert v["ALOS_BETA_MAX"] == 20.0  # degrees, as the YAML has it (radians inside)
    assert v["HDG_MAX_YR"] == 45.0
    assert v["HDG_TI_S"] == 0.0  # .inf: no integral action
    assert v["LA_DELTA_M"] == 4.0 and v["GUID_LAW"] == 2.0
    assert t.spec("GUID_LAW").enum_text() == "0 los, 1 ilos, 2 alos"
    # a boat cannot land: the action enum skips 3
    assert t.spec("FS_GCS_ACTION").enum_text() == "0 continue, 1 return, 2 hold, 4 stop-thrust"
    quad = KINDS["quadrotor"]
    tq = ParamTable.for_vehicle(quad.param_groups, quad.can_land)
    assert "3 land" in tq.spec("FS_GCS_ACTION").enum_text()


def test_a_set_builds_a_new_checked_configuration_and_a_refusal_leaves_it() -> None:
    cfg, t = _boat()
    new = t.with_value(cfg, "ALOS_BETA_MAX", 30.0)
    assert new.guidance.alos.beta_max_rad == math.radians(30.0)
    assert cfg.guidance.alos.beta_max_rad == math.radians(20.0)  # the old one is untouched
    assert t.with_value(cfg, "HDG_TI_S", 10.0).control.heading.integral_time_s == 10.0
    assert t.with_value(cfg, "FS_NAV_ACTION", 1.0).failsafe.actions[Cause.NAV_STALE].name == "RETURN"
    with pytest.raises(ParamRefused, match="expected > -90 and < 90, got 95"):
        t.with_value(cfg, "ALOS_BETA_MAX", 95.0)
    with pytest.raises(ParamRefused, match="beta_min_rad < beta_max_rad"):
        t.with_value(cfg, "ALOS_BETA_MAX", -25.0)  # below beta_min -20
    with pytest.raises(ParamRefused, match="<= 3, got 3.5"):
        t.with_value(cfg, "WP_SPEED", 3.5)  # the vehicle's top speed bounds it
    # an LMI design's number is taken while running (the daemon re-designs off the loop: tests/test_param_redesign.py)
    assert t.with_value(cfg, "SF_DESIGN_SPD", 0.2).control.sf.design_speed_mps == 0.2
    assert t.spec("SF_DESIGN_SPD").redesign == tuple(f"sf-controller-{i}" for i in range(1, 6))



def test_a_fixed_wing_wp_speed_is_bounded_by_its_airframe_band() -> None:
    """WP_SPEED of a fixed-wing: the airframe's band [125, 153] m/s (thesis-5.3), where its linear model holds;
    a boat's is (0, top speed] as before."""
    from uvpilot.loading.configs import load_config
    from uvpilot.shipped import config_arg

    cfg = load_config(config_arg("fixedwing-sitl"))
    band = cfg.kind.speed_band_mps(cfg.kind.load_params(cfg.kind.params_name(cfg)), cfg)
    assert band == (125.0, 153.0)
    t = ParamTable.for_vehicle(cfg.kind.param_groups, cfg.kind.can_land, band)
    assert t.spec("WP_SPEED").range_text() == ">= 125 and <= 153"
    assert t.with_value(cfg, "WP_SPEED", 125.0).default_speed_mps == 125.0
    for bad in (124.9, 153.5, 20.0):
        with pytest.raises(ParamRefused, match=f"expected >= 125 and <= 153, got {bad:g}"):
            t.with_value(cfg, "WP_SPEED", bad)
    boat, tb = _boat()
    assert tb.spec("WP_SPEED").range_text() == "> 0 and <= 3"


# ---------------------------------------------------------------- the ramp

def _nav(t_s: float, north_m: float, east_m: float) -> NavState:
    """Heading north at 1.5 m/s (the velocity over ground the LOS laws read)."""
    return NavState(t_s, north_m, east_m, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


_ROUTE = Route(waypoints_ne=np.array([[500.0, 0.0]]), speeds_mps=(1.5,), acceptance_radii_m=(None,),
               mission_seq=(0,))


def _fly(text: str, change: tuple[str, float] | None, at_step: int = 100, steps: int = 300):  # type: ignore[no-untyped-def]
    """A boat 2 m starboard of a north-going straight leg; ``change`` set at ``at_step``."""
    cfg, t = _boat(text)
    ramp = RampedPipeline(cfg.kind.pipeline(load_vessel("thesis-3.1"), cfg), cfg.kind, cfg, t)
    ramp.start(_ROUTE, _nav(0.0, 0.0, 0.0))
    outs = []
    for k in range(steps):
        if change is not None and k == at_step:
            ramp.retune(t.with_value(cfg, *change))
        outs.append(ramp.step(_nav(k * 0.02, 1.5 * k * 0.02, 2.0), 0.02).guidance)
    return ramp, outs


def test_a_lookahead_change_reaches_the_heading_command_ramped() -> None:
    """Delta 4 -> 8 m with the boat eps = 2 m off the path, LOS (25): psi_d = atan(-eps / Delta).

    At once the command would step by atan(2/4) - atan(2/8) = 0.2187 rad. Ramped over 2 s at 50 Hz,
    Delta moves 4/100 = 0.04 m a step and psi_d at most eps/(Delta^2 + eps^2) * 0.04 <= 2/20 * 0.04
    = 0.004 rad a step.
    """
    _, outs = _fly(BOAT.replace("law: alos", "law: los"), ("LA_DELTA_M", 8.0))
    psi = np.array([g.heading_cmd_rad for g in outs])
    delta = np.array([g.lookahead_m for g in outs])
    steps = int(round(PARAM_RAMP_S / 0.02))
    assert steps == 100
    assert delta[99] == 4.0 and delta[100] == pytest.approx(4.04)
    assert delta[199] == 8.0 and delta[-1] == 8.0
    assert np.max(np.diff(delta)) <= 0.04 + 1e-12
    assert psi[99] == pytest.approx(math.atan(-2 / 4)) and psi[-1] == pytest.approx(math.atan(-2 / 8))
    assert psi[-1] - psi[99] == pytest.approx(0.2187, abs=1e-4)  # what one step would have jumped
    assert np.max(np.abs(np.diff(psi))) <= 0.004


def test_a_gain_change_keeps_the_alos_estimate() -> None:
    """K_o 100 -> 10 at step 100: beta_hat carries on from its value (no reset to 0)."""
    ramp, outs = _fly(BOAT, ("ALOS_K_O", 10.0))
    beta = np.array([g.sideslip_est_rad for g in outs])
    assert abs(beta[99]) > 0.01  # it has adapted to the 2 m offset by then
    assert abs(beta[100] - beta[99]) < 0.1 * abs(beta[99])
    assert ramp.pipeline.follower.law.params.k_o == 10.0 and not ramp.ramping


def test_a_change_while_nothing_is_flown_is_in_force_at_once() -> None:
    cfg, t = _boat()
    ramp = RampedPipeline(cfg.kind.pipeline(load_vessel("thesis-3.1"), cfg), cfg.kind, cfg, t)
    ramp.retune(t.with_value(cfg, "ALOS_K_O", 50.0))
    assert not ramp.ramping and ramp.pipeline.follower.law.params.k_o == 50.0


def test_an_integral_time_is_ramped_in_its_gain() -> None:
    """Ti .inf -> 5 s: the gain 1/Ti goes 0 -> 0.2 /s linearly, so half-way Ti is 10 s, never below 5 s."""
    cfg, t = _boat()
    ramp = RampedPipeline(cfg.kind.pipeline(load_vessel("thesis-3.1"), cfg), cfg.kind, cfg, t)
    ramp.start(_ROUTE, _nav(0.0, 0.0, 0.0))
    ramp.retune(t.with_value(cfg, "HDG_TI_S", 5.0))
    seen = []
    for k in range(110):
        ramp.step(_nav(k * 0.02, 0.03 * k, 0.0), 0.02)
        seen.append(ramp.pipeline.controller.heading.params.integral_time_s)
    assert seen[49] == pytest.approx(10.0)  # 50 of 100 steps: gain 0.1 /s
    assert min(seen) == 5.0 and seen[-1] == 5.0


# ---------------------------------------------------------------- the server, without sockets

def _set(name: str, value: float, ptype: int):  # type: ignore[no-untyped-def]
    return mavlink2.MAVLink_param_set_message(1, 1, name.encode(), value, ptype)


def test_the_server_streams_the_list_and_refuses_without_changing() -> None:
    cfg, t = _boat()
    s = ParamServer(t, cfg, 1, 1)
    s.handle(mavlink2.MAVLink_param_request_list_message(1, 1))
    got = []
    while (m := s.next_streamed()) is not None:
        got.append(m)
    assert [m.param_index for m in got] == list(range(len(t)))
    assert {m.param_count for m in got} == {len(t)}
    r = s.handle(_set("ALOS_K_O", 0.0, mavlink2.MAV_PARAM_TYPE_REAL32))
    assert r.changed is None and [m.get_type() for m in r.messages] == ["PARAM_ERROR", "PARAM_VALUE"]
    assert r.messages[1].param_value == 100.0 and "expected > 0, got 0" in r.refusals[0]
    r = s.handle(_set("ALOS_K_O", 50.0, mavlink2.MAV_PARAM_TYPE_REAL32))
    assert r.changed is not None and r.changed.guidance.alos.k_o == 50.0 and s.cfg is cfg  # until accepted
    assert s.accept(r.changed, "ALOS_K_O")[0].param_value == 50.0
    assert not s.for_us(mavlink2.MAVLink_param_request_list_message(2, 1))  # another system's


def test_the_fixedwing_and_the_quadrotor_take_their_numbers_while_running() -> None:
    """Each kind's ``retune``: the aircraft's path follower, the quadrotor's carrot reference."""
    from uvpilot.loading.configs import load_config
    from uvpilot.shipped import config_arg

    for name in ("fixedwing-sitl", "quad-sitl"):
        cfg = load_config(config_arg(name))
        t = ParamTable.for_vehicle(cfg.kind.param_groups, cfg.kind.can_land)
        pipeline = cfg.kind.pipeline(cfg.kind.load_params(cfg.kind.params_name(cfg)), cfg)
        ramp = RampedPipeline(pipeline, cfg.kind, cfg, t)
        if t.index("LA_DELTA_M") is not None:
            ramp.retune(t.with_value(cfg, "LA_DELTA_M", 2500.0))
            assert pipeline.follower.params.lookahead.delta_m == 2500.0
            assert pipeline.follower.lookahead.params.delta_m == 2500.0
        else:
            ramp.retune(t.with_value(cfg, "Q_MAX_SPD", 2.0))
            assert pipeline.reference.params.max_speed_mps == 2.0
