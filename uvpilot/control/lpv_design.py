"""The 4.4 LPV design of a vessel: its model (178)-(184), the scheduling box (226) and the vertex
gains of (188)-(189), with K_st1 the vertex nearest the nominal (lightest, healthy) vessel.

Done once at configuration time and cached (:mod:`uvpilot.control.synthesis_cache`); the
pipeline's ``lpv-ftc`` and ``lpv-lqr`` and the 4.4 scenario runner use the same design.

Beyond the thesis (issue 12, online re-synthesis): ``design(params, rudder_effectiveness=l)`` is
the same design for the faulty input matrix ``B diag(1, l)`` of (11) once the rudder's
effectiveness is known to be ``l`` (a settled estimate, :mod:`uvpilot.fdd.estimate_settle`): the
box keeps the mass parameters ``[1/m11, m]`` only, every vertex has the rudder column of ``B``
scaled by ``l``, and the rudder's LQ weight is put on the deflection the faulty rudder makes
effective, ``l theta``, as the healthy design weights ``theta``: ``R_theta = (l / theta_max)^2``.
With ``D = diag(1, l)``, ``B_f = B D`` and ``R_f = D R D``, the substitution ``Y_i -> D^-1 Y_i``
maps the LMIs (188)-(189) of the healthy box onto those of the faulty one term for term
(``B_f Y_f = B Y``, ``R_f^1/2 Y_f = R^1/2 Y``; X, Z and gamma unchanged), so the optimum is the
healthy design with the rudder row of every ``K_i`` divided by ``l``, and the same closed loops
``A_i + B_f K_f,i = A_i + B K_i``: the law asks the weakened rudder for the deflection that gives
back the healthy yaw moment (within the rudder's limit: the saturation is the actuator's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from uvpilot.control.lpv_ftc import BoundingBox, VertexDesign, VertexGains, synthesize_vertex_gains
from uvpilot.models.lpv_usv import LpvUsvModel, LpvUsvParams

__all__ = ["LpvDesign", "design"]


@dataclass(frozen=True)
class LpvDesign:
    """Everything computed at configuration time for one vessel.

    ``rudder_effectiveness``: None for the thesis's design (the box holds ``delta = [1/m11, m, l_r]``);
    a number ``l`` for the design at that known rudder effectiveness (the box holds ``[1/m11, m]``).
    """

    model: LpvUsvModel
    box: BoundingBox
    gains: VertexGains
    kst1_index: int
    rudder_effectiveness: float | None = None

    def scheduling(self, mass_kg: float, rudder_effectiveness: float) -> np.ndarray:
        """The point of this design's box for an estimated mass and rudder effectiveness (its weights (194))."""
        delta = self.model.scheduling(mass_kg, rudder_effectiveness)
        return delta if self.rudder_effectiveness is None else delta[:2]


def design(params: LpvUsvParams, cache_dir: str | Path | None = None, *, weight_scale: float = 1.0,
           bounded_states: tuple[np.ndarray, ...] = (), rudder_effectiveness: float | None = None) -> LpvDesign:
    """Vertex gains of (188)-(189) over the box of (226) for the LPV vessel ``params`` (Table 4.3's).

    Bryson weights: integrals 0.5 (m/s s, rad s), surge 0.1 m/s, heading 0.2 rad,
    yaw rate 0.3 rad/s, thrust 2 N, rudder 30 deg; ``w = y_r`` enters through ``G_a``.

    ``bounded_states``: augmented states ``[z_u, z_psi, u - u_r, psi - psi_r, r]`` from which the linear
    feedback must keep within the thrust and rudder limits (the input bound of
    :func:`uvpilot.control.lpv_ftc.synthesize_vertex_gains`, on an ellipsoid V <= 1 that contains them);
    none gives Theorem 9 as printed. Because the LQ block of (189) makes V an upper bound of the LQ cost,
    V(x0) <= 1 also bounds the cost from x0 by 1, so the weights must be scaled down
    (``weight_scale`` times Q and R, which leaves their ratio, the LQ trade-off, as it is) before such a
    bound can hold (docs/thesis-deviations.md item 127).

    With ``rudder_effectiveness`` (in (0, 1]) the design for that faulty rudder (module docstring):
    the mass box only, ``B diag(1, l)`` at every vertex, the rudder weight ``(l / 30 deg)^2``; K_st1
    is then its lightest vertex. (With ``bounded_states`` as well the bound stays on the commanded
    deflection, so the rudder row is then no longer exactly the healthy one divided by ``l``.)
    """
    if not (math.isfinite(weight_scale) and weight_scale > 0.0):
        raise ValueError(f"weight_scale must be a finite number > 0, got {weight_scale!r}")
    model = LpvUsvModel(params)
    Q = weight_scale * np.diag([1 / 0.5 ** 2, 1 / 0.5 ** 2, 1 / 0.1 ** 2, 1 / 0.2 ** 2, 1 / 0.3 ** 2])
    if rudder_effectiveness is None:
        box = BoundingBox(*model.scheduling_box())
        mats = [model.augmented(*model.matrices(v)) for v in box.vertices()]
        rudder_weight = 1 / params.rudder_limit_rad ** 2
    else:
        eff = float(rudder_effectiveness)
        if not (math.isfinite(eff) and 0.0 < eff <= 1.0):
            raise ValueError(f"rudder_effectiveness must be in (0, 1], got {rudder_effectiveness!r}")
        lo, hi = model.scheduling_box()
        box = BoundingBox(lo[:2], hi[:2])
        mats = [model.augmented(*model.matrices([*v, eff])) for v in box.vertices()]
        rudder_weight = (eff / params.rudder_limit_rad) ** 2  # on the effective deflection l theta
    R = weight_scale * np.diag([1 / params.thrust_limit_n ** 2, rudder_weight])
    limits = np.array([params.thrust_limit_n, params.rudder_limit_rad]) if bounded_states else None
    spec = VertexDesign(Q, R, input_limits=limits, initial_states=tuple(bounded_states))
    gains = synthesize_vertex_gains(np.array([s.A for s in mats]), np.array([s.B for s in mats]),
                                    np.array([s.G for s in mats]), spec, cache_dir=cache_dir)
    result = LpvDesign(model, box, gains, 0, None if rudder_effectiveness is None else float(rudder_effectiveness))
    kst1 = int(np.argmax(box.weights(result.scheduling(params.mass_min_kg, 1.0))))
    return replace(result, kst1_index=kst1)
