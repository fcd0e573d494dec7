"""The state a fixed-wing inner law sees: heading and altitude measured from their commands, errors clipped.

The tracking model (:meth:`uvpilot.models.fixedwing.FixedWingParams.tracking_matrices`) is the
same at every heading and altitude, so one gain flies any course at any altitude if psi enters
as psi - chi_d and h as h - h_d. The errors are clipped first, each to the excursion Bryson's
rule allowed it (:class:`uvpilot.control.fixedwing_lqr.FwLqrParams`): a large turn or climb is
flown at the bank or flight-path angle the clipped error asks for, not at one the linear model
would allow but no aircraft flies (the laws stop integrating while the course or altitude
error is clipped), and a large speed change at the rate a clipped speed error builds the
speed integral (the speed enters the laws only through its integral and the reference, so that
integral keeps running: it is what carries the aircraft to the new speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uvpilot.control.angles import wrap_pi

__all__ = ["TrackingClip", "ClippedState"]

_I_V, _I_BETA, _I_PSI, _I_H = 0, 4, 8, 9


@dataclass(frozen=True)
class ClippedState:
    """What :meth:`TrackingClip.apply` gives: the state for the gain, the tracking errors and the raw errors."""

    x: np.ndarray                 # the ten states with psi - chi_d and h - h_d (clipped)
    error: np.ndarray             # [v_d - v, chi_d - chi, h_d - h], each clipped: what the integrals add up
    speed_reference: float        # v + the clipped speed error: the speed reference the law is given (m/s about trim)
    course_error_rad: float       # chi_d - chi before clipping, wrapped to (-pi, pi]
    altitude_error_m: float       # h_d - h before clipping
    course_clipped: bool
    altitude_clipped: bool

    @property
    def clipped(self) -> bool:
        return self.course_clipped or self.altitude_clipped


@dataclass(frozen=True)
class TrackingClip:
    """The limits of the course error (rad), the altitude error (m) and the speed error (m/s) a law is fed."""

    course_error_limit_rad: float
    altitude_error_limit_m: float
    speed_error_limit_mps: float = math.inf

    def __post_init__(self) -> None:
        if not self.speed_error_limit_mps > 0:
            raise ValueError(f"speed_error_limit_mps must be > 0, got {self.speed_error_limit_mps!r}")
        if not (0 < self.course_error_limit_rad <= math.pi):
            raise ValueError(f"course_error_limit_rad must be in (0, pi], got {self.course_error_limit_rad!r}")
        if not (math.isfinite(self.altitude_error_limit_m) and self.altitude_error_limit_m > 0):
            raise ValueError(f"altitude_error_limit_m must be a finite number > 0, got {self.altitude_error_limit_m!r}")

    def apply(self, x: np.ndarray, reference: np.ndarray) -> ClippedState:
        """``x`` the ten states (psi absolute, h in m up), ``reference`` [v_d - V_trim, chi_d, h_d]."""
        e_chi_raw = wrap_pi(float(reference[1]) - float(x[_I_PSI] + x[_I_BETA]))
        e_h_raw = float(reference[2]) - float(x[_I_H])
        lim_chi, lim_h = self.course_error_limit_rad, self.altitude_error_limit_m
        e_chi = min(max(e_chi_raw, -lim_chi), lim_chi)
        e_h = min(max(e_h_raw, -lim_h), lim_h)
        lim_v = self.speed_error_limit_mps
        e_v = min(max(float(reference[0]) - float(x[_I_V]), -lim_v), lim_v)
        xt = np.asarray(x, dtype=float).copy()
        xt[_I_PSI] = -e_chi - xt[_I_BETA]
        xt[_I_H] = -e_h
        error = np.array([e_v, e_chi, e_h])
        return ClippedState(xt, error, float(x[_I_V]) + e_v, e_chi_raw, e_h_raw, abs(e_chi_raw) > lim_chi,
                            abs(e_h_raw) > lim_h)
