"""Heading autopilot: a heading loop giving a limited yaw-rate reference, around a yaw-rate loop.

The yaw dynamics of (3) with the sway coupling neglected are m33 r' + d33 r = tau_r
(Nomoto's first-order model, Fossen 2011 sec. 7.2). The controller is a cascade:

    r_ref = sat(K_psi e + r_d, +-r_max),      e = psi_d - psi
    tau_r = d33 r_ref + m33 w_r (r_ref - r) + K_i int e

The inner loop gives r' = (w_r + d33/m33)(r_ref - r); with w_r = 2 zeta wn - d33/m33
and K_psi = wn / (2 zeta) the unsaturated heading loop is exactly
psi'' + 2 zeta wn psi' + wn^2 psi = wn^2 psi_d: the same poles, and the same moment,
as a PD law with Kp = m33 wn^2 and Kd = 2 zeta wn m33 - d33. Unlike that PD law, the
yaw rate stays within r_max (45 deg/s by default, above the U / Delta_min = 43 deg/s the LOS laws of 3.1.4 ask for; 3.2.2.3 uses 20 deg/s for its slower vessel), so after a
large heading change the hull can brake in time: with the small yaw damping of
Table 3.1 (d33/m33 = 0.14/s) a saturated PD overshoots past +-pi and loops.

r_d, the desired yaw rate, is the derivative of psi_d limited to r_max and passed
through a first-order filter: the thesis (3.1.4) filters the yaw-rate command because
the Hermite path is not C2, and a waypoint switch makes psi_d jump.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uvpilot.control.angles import wrap_pi
from uvpilot.control.params import HeadingControlParams

__all__ = ["HeadingController", "HeadingGains", "heading_gains"]


@dataclass(frozen=True)
class HeadingGains:
    k_psi_per_s: float  # heading error -> yaw-rate reference
    omega_r_rad_s: float  # yaw-rate loop gain (on top of the hull's own d33/m33)
    ki: float  # N m per rad s of integrated heading error
    m33: float
    d33: float


def heading_gains(params: HeadingControlParams, m33: float, d33: float) -> HeadingGains:
    """Gains that place the unsaturated loop at (wn, zeta) (module docstring)."""
    wn, zeta = params.omega_n_rad_s, params.zeta
    omega_r = max(0.0, 2.0 * zeta * wn - d33 / m33)  # the hull's own damping may already suffice
    inner = omega_r + d33 / m33
    k_psi = wn * wn / inner
    ki = m33 * wn * wn / params.integral_time_s if math.isfinite(params.integral_time_s) else 0.0
    return HeadingGains(k_psi_per_s=k_psi, omega_r_rad_s=omega_r, ki=ki, m33=m33, d33=d33)


class HeadingController:
    """Track psi_d; output the yaw moment tau_r in N m, limited to +-max_moment_nm.

    Parameters
    ----------
    params:
        Closed-loop design (wn, zeta), integral time, yaw-rate filter and limit.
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

    def retune(self, params: HeadingControlParams) -> None:
        """New design numbers between two steps; the filter and integral states are kept."""
        self.params = params
        self.gains = heading_gains(params, self.gains.m33, self.gains.d33)

    def reset(self, psi_d_rad: float | None = None) -> None:
        """Forget the filter and integral; the next step does not differentiate a jump."""
        self._psi_d_prev = psi_d_rad
        self._r_d = 0.0
        self._integral = 0.0

    def step(self, dt_s: float, psi_rad: float, r_rad_s: float, psi_d_rad: float) -> tuple[float, dict[str, float]]:
        """tau_r (N m) and diagnostics for the measured heading and yaw rate and the commanded heading."""
        if not dt_s > 0:
            raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
        g = self.gains
        r_max = self.params.max_yaw_rate_rad_s
        # desired yaw rate: d/dt psi_d, limited, then first-order filtered (exact discretisation)
        raw = 0.0 if self._psi_d_prev is None else wrap_pi(psi_d_rad - self._psi_d_prev) / dt_s
        self._psi_d_prev = psi_d_rad
        raw = min(r_max, max(-r_max, raw))
        alpha = 1.0 - math.exp(-dt_s / self.params.yaw_rate_filter_s)
        self._r_d += alpha * (raw - self._r_d)

        e = wrap_pi(psi_d_rad - psi_rad)
        r_ref = min(r_max, max(-r_max, g.k_psi_per_s * e + self._r_d))
        unsat = g.d33 * r_ref + g.m33 * g.omega_r_rad_s * (r_ref - r_rad_s) + g.ki * self._integral
        tau = min(self.max_moment_nm, max(-self.max_moment_nm, unsat))
        saturated = tau != unsat
        if g.ki > 0.0 and not (saturated and e * unsat > 0.0):
            self._integral += e * dt_s
        return tau, {
            "heading_error_rad": e,
            "yaw_rate_cmd_rad_s": self._r_d,
            "yaw_rate_ref_rad_s": r_ref,
            "tau_r_nm": tau,
            "heading_saturated": float(saturated),
        }
