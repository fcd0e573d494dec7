"""The semi-rigid formation (241): the PI formation law plus the impedance corrections.

    v_i = v_i* + v_vi,   w_i = w_i* + w_vi                                          (241)

``v*, w*`` from :class:`.leader_follower.FormationPiLaw` (240'), ``v_v, w_v`` from
:class:`.impedance.CollisionAvoidance` (245) against the obstacles and the other members
of the formation. The sum is limited to the vehicle's speed band and turn rate, and the
PI integrators stop whenever the sum is limited (as in (240')), so an avoidance
manoeuvre does not wind them up.
"""

from __future__ import annotations

from collections.abc import Sequence

from uvpilot.formation.impedance import CollisionAvoidance, ImpedanceParams, Obstacle
from uvpilot.formation.leader_follower import FormationCommand, FormationPiLaw, FormationPiParams
from uvpilot.formation.leader_frame import UnicycleState

__all__ = ["SemiRigidFormation"]


class SemiRigidFormation:
    """(241): leader, self and obstacles -> the speed and turn-rate references of one follower."""

    def __init__(self, pi: FormationPiParams, impedance: ImpedanceParams | None = None) -> None:
        self.pi = FormationPiLaw(pi)
        self.avoidance = CollisionAvoidance(impedance)

    def reset(self) -> None:
        """Integrators and impedance filters to rest."""
        self.pi.reset()
        self.avoidance.reset()

    def prepare(self, dt_s: float) -> None:
        """Ready for steps of ``dt_s`` (the avoidance's filters sampled)."""
        self.avoidance.prepare(dt_s)

    def step(self, dt_s: float, own: UnicycleState, leader: UnicycleState, obstacles: Sequence[Obstacle]
             ) -> tuple[FormationCommand, dict[str, float]]:
        """The command for the next ``dt_s``; obstacles include the formation's other members."""
        p = self.pi.params
        v_v, w_v, diag = self.avoidance.step(dt_s, own, obstacles)
        v_star, w_star = self.pi.unlimited(own, leader)
        v, w = v_star + v_v, w_star + w_v
        v_cmd = min(max(v, p.min_speed_mps), p.max_speed_mps)
        w_cmd = min(max(w, -p.max_turn_rate_rad_s), p.max_turn_rate_rad_s)
        limited = v_cmd != v or w_cmd != w
        e_f, e_l = self.pi.errors(own, leader)
        if not limited:
            self.pi.integrate(dt_s, e_f, e_l)
        diag.update({"e_f_m": e_f, "e_l_m": e_l, "v_star_mps": v_star, "w_star_rad_s": w_star,
                     "limited": float(limited)})
        return FormationCommand(v_cmd, w_cmd), diag
