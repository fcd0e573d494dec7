"""The 4.4 LPV design of a vessel: its model (178)-(184), the scheduling box (226) and the vertex
gains of (188)-(189), with K_st1 the vertex nearest the nominal (lightest, healthy) vessel.

Done once at configuration time and cached (:mod:`uvpilot.control.synthesis_cache`); the
pipeline's ``lpv-ftc`` and ``lpv-lqr`` and the 4.4 scenario runner use the same design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uvpilot.control.lpv_ftc import BoundingBox, VertexDesign, VertexGains, synthesize_vertex_gains
from uvpilot.models.lpv_usv import LpvUsvModel, LpvUsvParams

__all__ = ["LpvDesign", "design"]


@dataclass(frozen=True)
class LpvDesign:
    """Everything computed at configuration time for one vessel."""

    model: LpvUsvModel
    box: BoundingBox
    gains: VertexGains
    kst1_index: int



def design(params: LpvUsvParams, cache_dir: str | Path | None = None, *, weight_scale: float = 1.0,
           bounded_states: tuple[np.ndarray, ...] = ()) -> LpvDesign:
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
    """
    if not (math.isfinite(weight_scale) and weight_scale > 0.0):
        raise ValueError(f"weight_scale must be a finite number > 0, got {weight_scale!r}")
    model = LpvUsvModel(params)
    box = BoundingBox(*model.scheduling_box())
    mats = [model.augmented(*model.matrices(v)) for v in box.vertices()]
    Q = weight_scale * np.diag([1 / 0.5 ** 2, 1 / 0.5 ** 2, 1 / 0.1 ** 2, 1 / 0.2 ** 2, 1 / 0.3 ** 2])
    R = weight_scale * np.diag([1 / params.thrust_limit_n ** 2, 1 / params.rudder_limit_rad ** 2])
    limits = np.array([params.thrust_limit_n, params.rudder_limit_rad]) if bounded_states else None
    spec = VertexDesign(Q, R, input_limits=limits, initial_states=tuple(bounded_states))
    gains = synthesize_vertex_gains(np.array([s.A for s in mats]), np.array([s.B for s in mats]),
                                    np.array([s.G for s in mats]), spec, cache_dir=cache_dir)
    nominal = model.scheduling(params.mass_min_kg, 1.0)
    kst1 = int(np.argmax(box.weights(nominal)))
    return LpvDesign(model, box, gains, kst1)
