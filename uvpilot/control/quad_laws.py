"""The quadrotor's inner-controller names, for configurations and parameters to check against.

The laws themselves (:data:`uvpilot.control.quad_tracking.QUAD_CONTROLLERS`) import their designs and the
LMI machinery; reading a configuration needs only their names, and a daemon flying another vehicle kind
never imports the laws.
"""

from __future__ import annotations

__all__ = ["QUAD_CONTROL_LAWS", "SCHEDULED_QUAD_LAWS", "QUAD_RESYNTHESIS_LAWS", "DEFAULT_QUAD_LAW"]

#: the names a quadrotor's ``control.law`` may take (the keys of quad_tracking.QUAD_CONTROLLERS, in order)
QUAD_CONTROL_LAWS: tuple[str, ...] = ("quad-baseline", "quad-fuzzy", "quad-normal", "quad-aftc", "quad-lpv", "quad-lqr")
#: the laws that read ``control.lpv`` (the others have no scheduling parameters)
SCHEDULED_QUAD_LAWS: tuple[str, ...] = ("quad-lpv",)
#: the laws that can re-design online for a settled motor-effectiveness estimate (``control.resynthesis``)
QUAD_RESYNTHESIS_LAWS: tuple[str, ...] = ("quad-aftc",)
DEFAULT_QUAD_LAW = "quad-baseline"
