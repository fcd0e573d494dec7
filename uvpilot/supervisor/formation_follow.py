"""A vehicle's side of a formation: the states it heard from its peers, and its place's outer loop.

Pure, as the supervisor is. :class:`FormationFollow` keeps the newest state of every other
member, decoded with :func:`uvpilot.formation.neighbour.neighbour_from_messages` about the
vehicle's origin from the GLOBAL_POSITION_INT and ATTITUDE pairs its peer links carried
(:class:`uvpilot.mavlink.peer_state.PeerAssembler`), and the member's
:class:`~uvpilot.formation.member.FormationMember`, which turns them into the speed and
turn-rate references the pipeline's ``follow`` flies, exactly as the in-process world
(:mod:`uvpilot.sitl.formation_links`) does with the same values.

Time: in lockstep every vehicle's frames carry one world clock, so a state is as old as its
``time_boot_ms`` says and a step is at its frame's time; in real time the senders' boot
clocks are not ours, so a state is as old as its arrival on the daemon's clock, and a step
is at that clock's time.
"""

from __future__ import annotations

from uvpilot.config import FormationConfig
from uvpilot.formation.consensus import FormationReference
from uvpilot.formation.impedance import Obstacle
from uvpilot.formation.member import FOLLOWING, FormationMember, MemberOutput, VehicleLimits
from uvpilot.formation.neighbour import (NeighbourState, PositionMessages, messages_from_nav,
                                         neighbour_from_messages, own_state)
from uvpilot.models.signals import NavState

__all__ = ["FormationFollow"]


class FormationFollow:
    """Member ``cfg.member`` of ``cfg.spec`` as system ``system_id``; ``limits`` are its kind's follow limits,
    ``period_s`` the loop's step."""

    def __init__(self, cfg: FormationConfig, system_id: int, limits: VehicleLimits | None, period_s: float) -> None:
        self.cfg = cfg
        self.system_id = system_id
        self.names = {sid: name for name, sid in cfg.system_ids}
        self.member: FormationMember | None = None
        if cfg.follows:
            assert limits is not None
            self.member = FormationMember(cfg.spec, cfg.member, limits, cfg.reference_speed_mps)
            self.member.prepare(period_s)  # here, at the daemon's start: not in its loop's first FOLLOW step
        self.heard: dict[str, NeighbourState] = {}
        self.heard_rx_s: dict[str, float] = {}
        self.dropped = 0  # peer states from a system outside the fleet, or before the origin was known

    @property
    def motion(self) -> tuple[float, float] | None:
        """The leader's given (speed m/s, turn rate rad/s) when this member leads a formation that gives one."""
        spec = self.cfg.spec
        return spec.leader_motion if self.member is None and self.cfg.member == spec.leader else None

    @property
    def watched(self) -> tuple[str, ...]:
        """The members whose states this one's law needs (its leader, or its graph neighbours)."""
        return () if self.member is None else self.member.watched

    @property
    def status(self) -> str:
        return FOLLOWING if self.member is None else self.member.status

    def reset(self) -> None:
        """Follow afresh (entering FOLLOW): the law at rest; what was heard is kept."""
        if self.member is not None:
            self.member.reset()

    def retune(self, cfg: FormationConfig, ramp_s: float) -> None:
        """The configuration's numbers in force (a parameter set): a follower's new place is moved to over
        ``ramp_s`` of its steps, its law's state kept."""
        old, self.cfg = self.cfg, cfg
        if self.member is None or not cfg.follows:
            return
        place = cfg.own_place
        if place != old.own_place:
            self.member.move_place(place.forward_m, place.right_m, ramp_s)

    # ------------------------------------------------------------ what goes out, what comes in
    def own_messages(self, nav: NavState, origin_lat_deg: float, origin_lon_deg: float) -> PositionMessages:
        """This vehicle's state at ``nav`` as its peers receive it."""
        return messages_from_nav(self.system_id, nav, origin_lat_deg, origin_lon_deg)

    def note(self, pm: PositionMessages, origin: tuple[float, float] | None, now_s: float) -> bool:
        """Keep a peer's state (the newest by its time); False when it was dropped."""
        name = self.names.get(pm.system_id)
        if name is None or pm.system_id == self.system_id or origin is None:
            self.dropped += 1
            return False
        state = neighbour_from_messages(pm, *origin)
        old = self.heard.get(name)
        if old is None or state.t_s >= old.t_s:
            self.heard[name] = state
            self.heard_rx_s[name] = now_s
        return True

    # ------------------------------------------------------------ lockstep: who a frame waits for
    def needed(self, frame_t_s: float) -> tuple[str, ...]:
        """The members a step at ``frame_t_s`` waits for: those it watches, and every other one still fresh."""
        timeout = self.cfg.spec.neighbour_timeout_s
        fresh = [n for n, s in self.heard.items() if frame_t_s - s.t_s <= timeout]
        return tuple(sorted(set(self.watched) | set(fresh)))

    def ready(self, frame_ms: int) -> bool:
        """Whether every needed member's state of frame ``frame_ms`` (or later) has come."""
        for name in self.needed(frame_ms / 1000.0):
            s = self.heard.get(name)
            if s is None or round(s.t_s * 1000.0) < frame_ms:
                return False
        return True

    # ------------------------------------------------------------ the step
    def step(self, nav: NavState, dt_s: float, *, lockstep: bool, now_s: float) -> MemberOutput:
        """The references for the next ``dt_s`` (:meth:`FormationMember.step`); the member must follow."""
        assert self.member is not None
        if lockstep:
            t_s, heard = nav.t_s, self.heard
        else:
            t_s = now_s
            heard = {n: NeighbourState(s.system_id, self.heard_rx_s[n], s.state) for n, s in self.heard.items()}
        obstacles = [Obstacle(*o.position_ne_m(nav.t_s), o.radius_m) for o in self.cfg.obstacles]
        ref = None
        if self.cfg.spec.kind == "consensus":
            ref = FormationReference(*self.cfg.spec.reference_at(t_s))
        return self.member.step(t_s, dt_s, own_state(nav), heard, obstacles, ref)
