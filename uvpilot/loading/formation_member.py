"""A service configuration's ``formation:`` section -> :class:`uvpilot.config.FormationConfig`.

The section names a fleet file (relative to the configuration) and this vehicle's name in
it; the fleet's ``formation:`` gives the member's place, whom it follows (by system id),
the gains, the avoidance, the neighbour timeout, the hold time and the lost action, and the
fleet's obstacles are the ones it keeps clear of. The peer links are this file's own: where
the vehicle sends its state (``peers``) and where it hears the others (``listen``, and
every peer link), signed with the formation's shared key when ``signing_key_file`` names one
(relative to the configuration). Errors name the configuration's file, line and field: a member not in the
fleet, or outside its formation, a ``system_id`` that is not the fleet's for the member, a
kind other than the fleet's for it, a follower of a kind that cannot follow. A problem
inside the fleet file is reported at the fleet file's line.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import NoReturn

from uvpilot.config import (CONFIG_KEYS, FORMATION, FormationConfig, LinkConfig, ServiceConfig, check_link_url,
                            read_key_file)
from uvpilot.errors import ConfigError
from uvpilot.loading.configs import parse_config
from uvpilot.loading.files import read_text
from uvpilot.loading.fleet import load_fleet
from uvpilot.yaml_source import Section, load_yaml

__all__ = ["read_formation_member", "parse_vehicle_config", "load_vehicle_config"]

_KEYS = FORMATION.keys + ("peers",)


def _link(url: str, fail: Callable[[str], NoReturn], key_file: str | None) -> LinkConfig:
    """A peer link, signed with the formation's key when it has one (its heartbeat timeout is unused: a
    peer's silence is the formation's timeout)."""
    why = check_link_url(url)
    if why is not None:
        fail(why)
    return LinkConfig(url=url, signing_key_file=key_file)


def read_formation_member(root: Section, base: Path | None, cfg: ServiceConfig) -> ServiceConfig:
    """``cfg`` with its formation read from ``root`` (unchanged when the section is absent)."""
    sec = root.section("formation", _KEYS)
    if sec is None:
        return cfg
    values = FORMATION.read_values(sec, omit=("signing_key_file",))
    here = base if base is not None else Path.cwd()
    key_file = read_key_file(sec, here)
    path = Path(values["fleet"]).expanduser()
    path = path if path.is_absolute() else here / path
    if not path.is_file():
        sec.fail_key("fleet", f"expected a fleet file, found none at {path}")
    fleet = load_fleet(path)
    spec = fleet.formation
    if spec is None:
        sec.fail_key("fleet", f"{path} has no formation: section")
    names = [m.name for m in fleet.members]
    name = values["member"]
    if name not in names:
        sec.fail_key("member", f"expected a vehicle of {path.name} ({', '.join(names)}), got {name!r}")
    member = fleet.members[names.index(name)]
    if member.system_id != cfg.system_id:
        where, key = (root, "system_id") if root.has("system_id") else (sec, "member")
        where.fail_key(key, f"{name} is system {member.system_id} in {path.name}; this vehicle is system "
                            f"{cfg.system_id}")
    if member.mission.kind is not cfg.kind:
        sec.fail_key("member", f"{name} is a {member.mission.vehicle} in {path.name}; this vehicle is a "
                               f"{cfg.vehicle}")
    place = spec.place(name)
    if place is None and name != spec.leader:
        sec.fail_key("member", f"{name} has no place in {path.name}'s formation and does not lead it")
    if place is not None and not cfg.kind.can_follow:
        sec.fail_key("member", f"a {cfg.vehicle} cannot follow: it cannot keep {name}'s place")
    if spec.kind == "consensus":
        assert spec.reference is not None
        speed = spec.reference[0]
    elif spec.leader_motion is not None:
        speed = spec.leader_motion[0]  # the formation moves at its leader's given speed
    else:
        lead = spec.leader_of(name) or spec.leader
        speed = fleet.members[names.index(lead)].mission.speed_mps
    listen = None
    if values["listen"] is not None:
        listen = _link(values["listen"], lambda why: sec.fail_key("listen", why), key_file)
    peers: list[LinkConfig] = []
    item = sec.optional("peers")
    if item is not None:
        for it in item.items():
            url = it.value
            if not isinstance(url, str):
                it.fail(f"expected a link URL, got {url!r}")
            peers.append(_link(url, it.fail, key_file))
    if not peers and listen is None:
        sec.fail("expected peers (links to send this vehicle's state on) or listen (a link to hear the others)")
    formation = FormationConfig(fleet=str(path), member=name, spec=spec,
                                system_ids=tuple((m.name, m.system_id) for m in fleet.members),
                                reference_speed_mps=speed, obstacles=fleet.obstacles, listen=listen,
                                peers=tuple(peers), frame_wait_s=values["frame_wait_s"])
    return replace(cfg, formation=formation)


def parse_vehicle_config(text: str, source: str) -> ServiceConfig:
    """A service configuration with its formation (``source`` names it in errors)."""
    cfg = parse_config(text, source)
    root = Section.root(load_yaml(text, source, error=ConfigError), source=source, error=ConfigError,
                        allowed=CONFIG_KEYS)
    base = Path(source).parent if Path(source).is_file() else None
    return read_formation_member(root, base, cfg)


def load_vehicle_config(path: str | Path) -> ServiceConfig:
    """Read a service configuration file and the fleet its formation names; ConfigError on any problem."""
    return parse_vehicle_config(read_text(path, ConfigError), str(path))
