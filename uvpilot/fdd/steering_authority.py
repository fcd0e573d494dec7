"""What a boat's fault estimates say about its actuators: can it still steer and drive?

Two estimates exist in the USV pipeline: the LPV fault observer's actuator effectiveness
(``lpv_eff_thrust``, ``lpv_eff_rudder``: 1 healthy, 0 outage; 4.4) and the adaptive FTC's
additive yaw-moment fault ``f_hat_nm`` (4.3). Pure; the daemon's failsafe asks it through
the vehicle kind (:meth:`uvpilot.vehicles.kind.VehicleKind.actuator_failed`).
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = ["steering_authority_lost"]


def steering_authority_lost(diag: Mapping[str, float], yaw_authority_nm: float, min_effectiveness: float,
                            max_fault_fraction: float) -> bool:
    """True when the active controller's own fault estimate says it cannot compensate.

    A channel whose effectiveness is below ``min_effectiveness`` is an outage in all but
    name; a fault moment above ``max_fault_fraction`` of the steering's moment authority
    leaves too little to steer with. Controllers with neither estimate never report one.
    A NaN estimate is not evidence of a fault.

    Parameters
    ----------
    diag:
        The last GNC step's diagnostics (``GncOutput.diag``).
    yaw_authority_nm:
        Largest yaw moment the steering can give (moment per unit times limit), N m.
    min_effectiveness, max_fault_fraction:
        The thresholds (``failsafe.actuator_min_effectiveness`` and ``actuator_max_fault_fraction``).
    """
    for key in ("lpv_eff_thrust", "lpv_eff_rudder"):
        eff = diag.get(key)
        if eff is not None and eff < min_effectiveness:
            return True
    f_hat = diag.get("f_hat_nm")
    return f_hat is not None and abs(f_hat) > max_fault_fraction * yaw_authority_nm
