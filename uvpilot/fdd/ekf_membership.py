"""Online retuning of the fuzzy membership parameters with an EKF, (110)-(112).

The state of each channel is the parameter vector (112) of its fuzzy system
(:mod:`uvpilot.control.fuzzy_gain`), with the identity as process model and the fuzzy
output as measurement model (sec. 4.1.2.3):

    theta_i = theta_{i-1} + w_{i-1},    d_i = h(theta_i; z_i) + v_i             (110)

where ``z_i`` are the universe inputs built from the tracking error and its
derivative, ``h`` is the crisp output (108) and ``d_i`` the target output supplied by
the caller (the thesis names it "the target output of the fuzzy system" but does not
say how it is formed in closed loop, so it is an argument of :meth:`MembershipEkf.step`). One step of (111) with F = I and ``H = dh/dtheta`` (analytic, from
:func:`~uvpilot.control.fuzzy_gain.fuzzy_output_jacobian`):

    s = H P H^T + r,   k = P H^T / s,   theta <- theta + k (d - h(theta)),
    P <- P - (P h^T)(P h^T)^T / s + Q

The covariance update is (111)'s ``P - k H P``, written as ``P - (P h)(P h)^T / s``:
symmetric by construction and O(n^2) (the Joseph form it equals for this gain costs two
n x n products per channel); Q on the diagonal keeps it positive definite.

After the update the estimate is projected onto the admissible set (Simon 2010, the
estimate-projection method with an identity weight):

* every half-width is clipped to ``[half_width_min, half_width_max]`` (> 0), so each
  triangle keeps ``left < centre < right`` and (103) never divides by zero;
* the centres of each input (and the output modal points) are made nondecreasing by
  isotonic regression (pool-adjacent-violators) and then clipped to the universe;
  this is the Euclidean projection onto ``lo <= c_1 <= ... <= c_n <= hi`` and keeps
  the labels NL..PL and Z..B in their order, so Table 4.2 keeps its meaning;
* every input half-width is raised, if needed, to reach the neighbouring centre
  (``b_i^+ >= c_{i+1} - c_i``, ``b_{i+1}^- >= c_{i+1} - c_i``), and the outer half-widths
  to pass the ends of the universe by ``half_width_min``
  (``b_1^- >= c_1 + 2 + b_min``, ``b_5^+ >= 2 - c_5 + b_min``). Between two centres the
  two memberships then add up to at least 1, and beyond the outer centres the outer
  membership is at least ``b_min / (4 + b_min)``, so every input in [-2, 2] has a
  positive membership in some set and, the rule table being complete, some rule fires.

The steps are applied in this order (centres, then half-widths), which gives an
admissible point; for the coupled coverage bounds it is not the exact Euclidean
projection. The covariance is not changed by the projection.

References
----------
Thesis section 4.1.2.2-4.1.2.3, equations (110)-(112).
D. Simon, "Training fuzzy systems with the extended Kalman filter", Fuzzy Sets and
Systems 132(2), 2002.
D. Simon, "Kalman filtering with state constraints: a survey of linear and nonlinear
algorithms", IET Control Theory & Applications 4(8), 2010, sec. 2.3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.fuzzy_gain import (
    N_INPUT_SETS, N_MEMBERSHIP_PARAMS, N_OUTPUT_SETS, OUTPUT_UNIVERSE, UNIVERSE,
    FuzzyGainParams, fuzzy_output_jacobian, normalise_input,
)

__all__ = ["MembershipEkfParams", "MembershipEkf", "project_membership", "isotonic"]


@dataclass(frozen=True)
class MembershipEkfParams:
    """Noise model and constraints of :class:`MembershipEkf`.

    Attributes
    ----------
    input_variance0, output_variance0:
        Initial variance of each input parameter (universe units^2, the universe being
        [-2, 2]) and each output parameter (units of T squared).
    process_variance:
        Q per step, the same for every parameter; keeps the filter able to follow
        a target that changes when a fault occurs.
    measurement_variance:
        r, variance of the target output (units of T squared).
    input_half_width_min, input_half_width_max:
        Bounds of the input half-widths ``b^-``, ``b^+``.
    output_half_width_min, output_half_width_max:
        Bounds of the output half-widths ``beta^-``, ``beta^+``; the upper bound 1 is
        the thesis's "fuzzy sets width of each output is restricted within [-1, 1]".
    """

    input_variance0: float = 0.01
    output_variance0: float = 0.01
    process_variance: float = 1e-7
    measurement_variance: float = 1e-3
    input_half_width_min: float = 0.1
    input_half_width_max: float = 5.0
    output_half_width_min: float = 0.02
    output_half_width_max: float = 1.0

    def __post_init__(self) -> None:
        for name in ("input_variance0", "output_variance0", "measurement_variance",
                     "input_half_width_min", "input_half_width_max",
                     "output_half_width_min", "output_half_width_max"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if not (math.isfinite(self.process_variance) and self.process_variance >= 0):
            raise ValueError("process_variance must be a finite number >= 0")
        if self.input_half_width_min > self.input_half_width_max:
            raise ValueError("input_half_width_min must be <= input_half_width_max")
        if self.output_half_width_min > self.output_half_width_max:
            raise ValueError("output_half_width_min must be <= output_half_width_max")
        if self.input_half_width_max < UNIVERSE[1] - UNIVERSE[0] + self.input_half_width_min:
            raise ValueError("input_half_width_max must be >= 4 + input_half_width_min (the universe "
                             "width plus the margin), so that the triangles can always cover it")


def isotonic(values: ArrayLike) -> np.ndarray:
    """Least-squares nondecreasing fit of ``values`` (pool-adjacent-violators)."""
    vals = np.asarray(values, dtype=float).ravel()
    if np.all(vals[1:] >= vals[:-1]):
        return vals.copy()  # already ordered: its own fit
    blocks: list[list[float]] = []  # [sum, count] of each pooled block
    for v in vals:
        blocks.append([float(v), 1.0])
        while len(blocks) > 1 and blocks[-2][0] / blocks[-2][1] > blocks[-1][0] / blocks[-1][1]:
            s, c = blocks.pop()
            blocks[-1][0] += s
            blocks[-1][1] += c
    return np.concatenate([np.full(int(c), s / c) for s, c in blocks])


def _project_group(sets: np.ndarray, half_width: tuple[float, float], universe: tuple[float, float],
                   cover: bool) -> np.ndarray:
    out = sets.copy()
    c = np.minimum(np.maximum(isotonic(out[:, 2]), universe[0]), universe[1])
    out[:, 2] = c
    hw_min, hw_max = half_width
    if cover:
        # each triangle reaches its neighbours' centres; the outer ones pass the ends
        gap = np.maximum(c[1:] - c[:-1], hw_min)
        lo = np.empty_like(c)
        hi = np.empty_like(c)
        lo[1:], lo[0] = gap, c[0] - universe[0] + hw_min
        hi[:-1], hi[-1] = gap, universe[1] - c[-1] + hw_min
        lo = np.minimum(lo, hw_max)
        hi = np.minimum(hi, hw_max)
    else:
        lo = hi = hw_min
    out[:, 0] = np.minimum(np.maximum(out[:, 0], lo), hw_max)
    out[:, 1] = np.minimum(np.maximum(out[:, 1], hi), hw_max)
    return out


def project_membership(theta: ArrayLike, params: MembershipEkfParams | None = None) -> np.ndarray:
    """Project a parameter vector (112) onto the admissible set (see the module text).

    Returns a new array of shape (42,); a vector already admissible is returned unchanged.
    """
    p = params or MembershipEkfParams()
    th = np.asarray(theta, dtype=float).reshape(N_MEMBERSHIP_PARAMS)
    n = 3 * N_INPUT_SETS
    in_hw = (p.input_half_width_min, p.input_half_width_max)
    parts = [
        _project_group(th[:n].reshape(N_INPUT_SETS, 3), in_hw, UNIVERSE, True),
        _project_group(th[n:2 * n].reshape(N_INPUT_SETS, 3), in_hw, UNIVERSE, True),
        _project_group(th[2 * n:].reshape(N_OUTPUT_SETS, 3),
                       (p.output_half_width_min, p.output_half_width_max), OUTPUT_UNIVERSE, False),
    ]
    return np.concatenate([q.ravel() for q in parts])


class MembershipEkf:
    """EKF (111) over the membership parameters (112) of every channel.

    Parameters
    ----------
    fuzzy:
        The scheduler's parameters: channels, input scale factors and the initial
        membership ``membership0`` (projected onto the admissible set at reset).
    params:
        Noise model and constraints.
    """

    def __init__(self, fuzzy: FuzzyGainParams | None = None, params: MembershipEkfParams | None = None
                 ) -> None:
        self.fuzzy = fuzzy or FuzzyGainParams()
        self.params = params or MembershipEkfParams()
        self._n = len(self.fuzzy.channels)
        n_in = 6 * N_INPUT_SETS
        self._p0 = np.diag(np.concatenate([np.full(n_in, self.params.input_variance0),
                                           np.full(N_MEMBERSHIP_PARAMS - n_in, self.params.output_variance0)]))
        self.reset()

    def reset(self) -> None:
        """Restore the initial parameters and covariance of every channel."""
        theta0 = project_membership(self.fuzzy.membership0, self.params)
        self._theta = np.tile(theta0, (self._n, 1))
        self._P = np.tile(self._p0, (self._n, 1, 1))

    @property
    def membership(self) -> np.ndarray:
        """Copy of the current estimate, shape (channels, 42)."""
        return self._theta.copy()

    def live_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(theta, P) themselves, not copies: a compiled twin's step advances them in place, as :meth:`step`
        does row by row; :meth:`reset` replaces them."""
        return self._theta, self._P

    @property
    def covariance(self) -> np.ndarray:
        """Copy of the current covariance, shape (channels, 42, 42)."""
        return self._P.copy()

    def step(self, error: ArrayLike, d_error: ArrayLike, target: ArrayLike
             ) -> tuple[np.ndarray, dict[str, Any]]:
        """One measurement update (111) per channel.

        Parameters
        ----------
        error, d_error:
            Per-channel tracking error (m) and its derivative (m/s), scaled to the
            universe as in :class:`~uvpilot.control.fuzzy_gain.FuzzyGainScheduler`.
        target:
            Per-channel target output ``d_i`` of the fuzzy system (a value of T).

        Returns
        -------
        membership:
            The updated parameters, shape (channels, 42).
        diagnostics:
            ``output`` (h before the update), ``innovation`` (d - h), ``innovation_variance``
            (s), ``updated`` (False where an input was not finite or no rule fired: that
            channel is left unchanged) and ``projected`` (True where the projection moved
            the estimate).
        """
        e = np.asarray(error, dtype=float).reshape(self._n)
        de = np.asarray(d_error, dtype=float).reshape(self._n)
        d = np.asarray(target, dtype=float).reshape(self._n)
        out = np.full(self._n, math.nan)
        innov = np.full(self._n, math.nan)
        s_var = np.full(self._n, math.nan)
        updated = np.zeros(self._n, dtype=bool)
        projected = np.zeros(self._n, dtype=bool)
        r, q = self.params.measurement_variance, self.params.process_variance
        diag_idx = np.diag_indices(N_MEMBERSHIP_PARAMS)
        for i in range(self._n):
            if not (math.isfinite(e[i]) and math.isfinite(de[i]) and math.isfinite(d[i])):
                continue
            z_e = normalise_input(e[i], self.fuzzy.error_max_m[i])
            z_de = normalise_input(de[i], self.fuzzy.d_error_max_mps[i])
            y, h = fuzzy_output_jacobian(self._theta[i], z_e, z_de)
            if not math.isfinite(y):
                continue
            P = self._P[i]
            ph = P @ h
            s = float(h @ ph) + r
            k = ph / s
            theta = self._theta[i] + k * (d[i] - y)
            P = P - np.outer(ph, ph) / s  # (111)'s P - k H P as a symmetric rank-one downdate
            P[diag_idx] += q
            self._P[i] = P
            proj = project_membership(theta, self.params)
            if not np.isfinite(proj).all():
                continue  # the projection bounds every half-width away from 0, so only NaN can fail
            projected[i] = not np.array_equal(proj, theta)
            self._theta[i] = proj
            out[i], innov[i], s_var[i], updated[i] = y, d[i] - y, s, True
        return self._theta.copy(), {"output": out, "innovation": innov, "innovation_variance": s_var,
                                    "updated": updated, "projected": projected}
