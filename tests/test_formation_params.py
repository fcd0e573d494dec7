"""A follower's place as MAVLink parameters (FORM_FWD_M, FORM_RIGHT_M): read from the fleet, set while
flying, moved to along a line over the parameter ramp, refused where it cannot be, and persisted.

The fleet is missions/fleet-usv-formation.yaml: bravo follows alpha 15 m behind and 12 m to its left,
with the avoidance's d_min 5 m.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.formation.leader_frame import UnicycleState
from uvpilot.formation.member import FormationMember, VehicleLimits
from uvpilot.formation.neighbour import NeighbourState
from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.formation_member import parse_vehicle_config
from uvpilot.param_table import ParamRefused
from uvpilot.service.param_service import VehicleParameters
from uvpilot.supervisor.param_ramp import PARAM_RAMP_S

ROOT = Path(__file__).resolve().parents[1]
FLEET = ROOT / "missions/fleet-usv-formation.yaml"
LIMITS = VehicleLimits(0.3, 2.5, math.radians(20.0), 1.0)


def _member(name: str, system_id: int, tmp_path: Path | None = None, fleet: Path = FLEET):  # type: ignore[no-untyped-def]
    state = f"state: {{dir: {tmp_path / name}}}\n" if tmp_path is not None else ""
    text = ("vehicle: usv\nvessel: thesis-3.1\n" f"system_id: {system_id}\nspeed_mps: 1.5\n"
            'autopilot: {url: "udpin:127.0.0.1:14550"}\ngcs: {url: "udpin:127.0.0.1:14560"}\n' + state +
            f"formation:\n  fleet: {fleet}\n  member: {name}\n"
            '  listen: "udpin:127.0.0.1:14601"\n  peers: ["udpout:127.0.0.1:14600"]\n')
    return parse_vehicle_config(text, f"{name}.yaml")


def _params(cfg):  # type: ignore[no-untyped-def]
    vessel = load_vessel("thesis-3.1")
    return VehicleParameters.restore(cfg, cfg.kind.speed_band_mps(vessel, cfg))


def test_a_follower_has_its_place_as_two_parameters_and_a_leader_has_none() -> None:
    vp, cfg = _params(_member("bravo", 2))
    v = vp.table.values(cfg)
    assert (v["FORM_FWD_M"], v["FORM_RIGHT_M"]) == (-15.0, -12.0)
    lead, lead_cfg = _params(_member("alpha", 1))
    assert lead.table.index("FORM_FWD_M") is None and lead.table.index("FORM_RIGHT_M") is None


def test_a_place_is_set_one_offset_at_a_time_and_refused_inside_d_min_or_far_away() -> None:
    vp, cfg = _params(_member("bravo", 2))
    t = vp.table
    moved = t.with_value(cfg, "FORM_RIGHT_M", -2.0)
    assert moved.formation.own_place.right_m == -2.0 and moved.formation.own_place.forward_m == -15.0
    assert cfg.formation.own_place.right_m == -12.0  # the old configuration is untouched
    # (-3, -2) is 3.6 m from the leader, inside the 5 m at which the avoidance pushes it away
    with pytest.raises(ParamRefused, match=r"closer to the leader than the avoidance's d_min 5 m"):
        t.with_value(moved, "FORM_FWD_M", -3.0)
    with pytest.raises(ParamRefused, match="FORM_FWD_M: expected > -100000 and < 100000, got -200000"):
        t.with_value(cfg, "FORM_FWD_M", -200_000.0)
    with pytest.raises(ParamRefused, match="not a number"):
        t.with_value(cfg, "FORM_FWD_M", math.nan)


def test_the_place_moves_along_a_line_over_the_ramp_and_the_law_follows_it() -> None:
    cfg = _member("bravo", 2)
    spec = cfg.formation.spec
    m = FormationMember(spec, "bravo", LIMITS, 1.5)
    leader = UnicycleState(0.0, 0.0, 0.0, 1.5)
    own = UnicycleState(-15.0, -12.0, 0.0, 1.5)  # at its place, heading north with the leader
    dt = 0.02
    m.move_place(-15.0, -2.0, PARAM_RAMP_S)
    assert m.moving_to is not None and (m.moving_to.forward_m, m.moving_to.right_m) == (-15.0, -2.0)
    rights = []
    for k in range(1, int(PARAM_RAMP_S / dt) + 3):
        m.step(k * dt, dt, own, {"alpha": NeighbourState(1, k * dt, leader)}, ())
        rights.append(m.place.right_m)
        law = m._semi_rigid.pi.params  # the offset the (240') law steers to is the ramped place
        assert (law.forward_offset_m, law.lateral_offset_m) == (m.place.forward_m, m.place.right_m)
    # 10 m over 2 s of 0.02 s steps: 0.1 m a step, a straight line, then the target exactly
    steps = [b - a for a, b in zip([-12.0] + rights, rights)]
    assert all(s == pytest.approx(0.1, abs=1e-9) for s in steps[:100]) and rights[99] == -2.0
    assert rights[100:] == [-2.0, -2.0] and m.moving_to is None


def test_a_consensus_members_place_is_refused_as_it_is_its_neighbours_too() -> None:
    cfg = _member("bravo", 2, fleet=ROOT / "missions/fleet-usv-consensus.yaml")
    vp, cfg = _params(cfg)
    assert vp.table.index("FORM_FWD_M") is None
    m = FormationMember(cfg.formation.spec, "bravo", LIMITS, 1.5)
    with pytest.raises(ValueError, match="every neighbour's too"):
        m.move_place(0.0, 10.0, 2.0)


def test_a_place_set_over_mavlink_moves_the_running_follower_and_persists(tmp_path: Path) -> None:
    """PARAM_SET through the vehicle's parameter service: the supervisor's member moves there over the ramp,
    the value is stored, and a restart restores it."""
    from uvpilot.mavlink.autopilots import build_autopilot
    from uvpilot.supervisor.supervisor import Supervisor

    cfg0 = _member("bravo", 2, tmp_path)
    vessel = load_vessel("thesis-3.1")
    vp, cfg = _params(cfg0)
    sup = Supervisor(cfg, vessel, build_autopilot(cfg.adapter, cfg.rate_hz), cfg.kind.pipeline(vessel, cfg))
    vp.attach(sup, None)  # type: ignore[arg-type]
    assert sup.formation is not None and sup.formation.member is not None
    msg = mavlink2.MAVLink_param_set_message(2, 1, b"FORM_RIGHT_M", -4.0, mavlink2.MAV_PARAM_TYPE_REAL32)
    actions = vp.handle(msg)
    sent = [a.msg for a in actions if hasattr(a, "msg")]
    assert any(m.get_type() == "PARAM_VALUE" and m.param_value == -4.0 for m in sent)
    target = sup.formation.member.moving_to
    assert target is not None and (target.forward_m, target.right_m) == (-15.0, -4.0)
    assert sup.cfg.formation.own_place.right_m == -4.0
    again, restored = _params(cfg0)
    assert restored.formation.own_place.right_m == -4.0 and "FORM_RIGHT_M" in again.report[0][1]
