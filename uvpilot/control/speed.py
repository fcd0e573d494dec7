"""Surge speed controller: PI with damping feed-forward on m11 u' + d11 u = tau_u (surge of (3))."""

from __future__ import annotations

import math

from uvpilot.control.params import SpeedControlParams

__all__ = ["SpeedController"]


class SpeedController:
    """tau_u = d11 u_d + m11 w (e + (1/Ti) int e), e = u_d - u, limited to [min_n, max_n].

    With the feed-forward cancelling the steady damping, the error obeys
    m11 e' = -(d11 + m11 w) e, i.e. a bandwidth of at least w (the hull's own damping
    adds d11/m11).
    """

    def __init__(self, params: SpeedControlParams, m11: float, d11: float, min_n: float, max_n: float) -> None:
        if not min_n < max_n:
            raise ValueError("speed controller needs min_n < max_n")
        self.params = params
        self.m11, self.d11 = m11, d11
        self.min_n, self.max_n = min_n, max_n
        self.reset()

    def reset(self) -> None:
        self._integral = 0.0

    def step(self, dt_s: float, u_mps: float, u_d_mps: float) -> tuple[float, dict[str, float]]:
        """tau_u (N) and diagnostics for the measured surge speed ``u_mps`` and the commanded ``u_d_mps``."""
        if not dt_s > 0:
            raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
        p = self.params
        e = u_d_mps - u_mps
        kp = self.m11 * p.bandwidth_rad_s
        ki = kp / p.integral_time_s if math.isfinite(p.integral_time_s) else 0.0
        unsat = self.d11 * u_d_mps + kp * e + ki * self._integral
        tau = min(self.max_n, max(self.min_n, unsat))
        saturated = tau != unsat
        if ki > 0.0 and not (saturated and e * (unsat - tau) > 0.0):
            self._integral += e * dt_s
        return tau, {"speed_error_mps": e, "tau_u_n": tau, "speed_saturated": float(saturated)}
