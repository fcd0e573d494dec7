"""Heading autopilot: PID on the first-order Nomoto model, with filtered yaw-rate feed-forward.

The yaw dynamics of (3) with the sway coupling neglected are m33 r' + d33 r = tau_r
(Nomoto's first-order model, Fossen 2011 sec. 7.2). A PD law with the heading error
e = psi_d - psi and the rate error r_d - r,

    tau_r = Kp e + Kd (r_d - r) + d33 r_d + (Kp / Ti) int e,

gives the closed loop m33 e'' + (d33 + Kd) e' + Kp e = 0, so Kp = m33 wn^2 and
Kd = 2 zeta wn m33 - d33 place it at (wn, zeta). The desired yaw rate r_d is the
derivative of psi_d passed through a first-order filter: the thesis (3.1.4) filters
the yaw-rate command because the Hermite path is not C2, and a waypoint switch makes
psi_d jump: the derivative is limited to the yaw-rate limit before the filter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uvpilot.control.angles import wrap_pi
from uvpilot.control.params import HeadingControlParams

__all__ = ["HeadingController", "HeadingGains", "heading_gains"]


@dataclass(frozen=True)
class HeadingGains:
    kp: float
    kd: float
    ki: float
    feedforward_d33: float
    inertia_m33: float


def heading_gains(params: HeadingControlParams, m33: float, d33: float) -> HeadingGains:
    """Pole placement on m33 e'' + (d33 + Kd) e' + Kp e = 0 (module docstring)."""
    wn, zeta = params.omega_n_rad_s, params.zeta
    kp = m33 * wn * wn
    kd = max(0.0, 2.0 * zeta * wn * m33 - d33)  # the hull's own damping may already suffice
    ki = kp / params.integral_time_s if math.isfinite(params.integral_time_s) else 0.0
    return HeadingGains(kp=kp, kd=kd, ki=ki, feedforward_d33=d33, inertia_m33=m33)


class HeadingController:
    """Track psi_d; output the yaw moment tau_r in N m, limited to +-max_moment_nm.

    Parameters
    ----------
    params:
        Gains design and yaw-rate filter.
    m33, d33:
        Yaw inertia and damping of the vessel.
    max_moment_nm:
        The steering authority; the integral stops when the output saturates in the
        direction it would grow (conditional anti-windup).
    """

    def __init__(self, params: HeadingControlParams, m33: float, d33: float, max_moment_nm: float) -> None:
        if not max_moment_nm > 0:
            raise ValueError(f"max_moment_nm must be > 0, got {max_moment_nm!r}")
        self.params = params
        self.gains = heading_gains(params, m33, d33)
        self.max_moment_nm = max_moment_nm
        self.reset()

    def reset(self, psi_d_rad: float | None = None) -> None:
        """Forget the filter and integral; the next step does not differentiate a jump."""
        self._psi_d_prev = psi_d_rad
        self._r_d = 0.0
        self._integral = 0.0

    def step(self, dt_s: float, psi_d_rad: float, psi_rad: float, r_rad_s: float) -> tuple[float, dict[str, float]]:
        if not dt_s > 0:
            raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
        g = self.gains
        # desired yaw rate: d/dt psi_d, first-order filtered (exact discretisation)
        raw = 0.0 if self._psi_d_prev is None else wrap_pi(psi_d_rad - self._psi_d_prev) / dt_s
        lim = self.params.max_yaw_rate_rad_s
        raw = min(lim, max(-lim, raw))
        self._psi_d_prev = psi_d_rad
        alpha = 1.0 - math.exp(-dt_s / self.params.yaw_rate_filter_s)
        self._r_d += alpha * (raw - self._r_d)

        e = wrap_pi(psi_d_rad - psi_rad)
        unsat = g.kp * e + g.kd * (self._r_d - r_rad_s) + g.feedforward_d33 * self._r_d + g.ki * self._integral
        tau = min(self.max_moment_nm, max(-self.max_moment_nm, unsat))
        saturated = tau != unsat
        if g.ki > 0.0 and not (saturated and e * unsat > 0.0):
            self._integral += e * dt_s
        return tau, {
            "heading_error_rad": e,
            "yaw_rate_cmd_rad_s": self._r_d,
            "tau_r_nm": tau,
            "heading_saturated": float(saturated),
        }
