"""Wave disturbance (12): second-order filter K_w s / (s^2 + 2 zeta w0 s + w0^2) on white noise."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uvpilot.models.discretisation import zoh_noise

__all__ = ["WaveParams", "WaveDisturbance"]


@dataclass(frozen=True)
class WaveParams:
    """Wave-induced generalised force; the filter output is scaled per axis.

    ``gain`` is K_w, ``omega0_rad_s`` the peak frequency, ``zeta`` the damping,
    ``noise_std`` the white noise intensity. The filter output w(t) enters as
    tau_E = [surge_n, sway_n, yaw_nm] * w(t) (N, N, N m per unit of w).
    """

    gain: float = 1.0
    omega0_rad_s: float = 0.8
    zeta: float = 0.1
    noise_std: float = 1.0
    surge_n: float = 0.0
    sway_n: float = 0.0
    yaw_nm: float = 0.0

    def __post_init__(self) -> None:
        if not (self.omega0_rad_s > 0 and 0 < self.zeta and self.noise_std >= 0):
            raise ValueError("wave omega0 must be > 0, zeta > 0 and noise_std >= 0")
        if not all(math.isfinite(v) for v in (self.gain, self.surge_n, self.sway_n, self.yaw_nm)):
            raise ValueError("wave gains must be finite")


class WaveDisturbance:
    """Wave-induced force of (12), sampled exactly at each step.

    State form of (12): x1' = x2, x2' = -w0^2 x1 - 2 zeta w0 x2 + h, w = K_w x2,
    with h white noise of intensity sigma^2 (sigma = ``noise_std``). Over a step
    of dt with the noise integrated exactly (van Loan 1978),

        x_{k+1} = Ad x_k + e_k,   Ad = expm(A dt),   e_k ~ N(0, Qd),
        Qd = int_0^dt expm(A s) B sigma^2 B^T expm(A^T s) ds,

    so the samples have the statistics of the continuous process at the sample
    instants whatever dt is. The state starts in the stationary distribution
    P = diag(sigma^2 / (4 zeta w0^3), sigma^2 / (4 zeta w0)), a sea already running;
    hence var(w) = K_w^2 sigma^2 / (4 zeta w0).

    References
    ----------
    T. I. Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*,
    Wiley, 2011, ch. 8 (linear wave response approximation).
    C. F. Van Loan, "Computing integrals involving the matrix exponential",
    IEEE Trans. Automatic Control 23(3), 1978.
    """

    def __init__(self, params: WaveParams) -> None:
        self._params = params
        w0, zeta = params.omega0_rad_s, params.zeta
        self._a = np.array([[0.0, 1.0], [-w0 * w0, -2.0 * zeta * w0]])
        self._gains = np.array([params.surge_n, params.sway_n, params.yaw_nm])
        q = params.noise_std ** 2
        self._p = np.diag([q / (4.0 * zeta * w0 ** 3), q / (4.0 * zeta * w0)])
        self._cache_dt: float | None = None
        self._ad = (1.0, 0.0, 0.0, 1.0)
        self._l = (0.0, 0.0, 0.0, 0.0)
        self._rng: np.random.Generator | None = None
        self._x1 = 0.0
        self._x2 = 0.0

    @property
    def params(self) -> WaveParams:
        return self._params

    @property
    def stationary_covariance(self) -> np.ndarray:
        """P of the filter state, the solution of A P + P A^T + B sigma^2 B^T = 0."""
        return self._p.copy()

    @property
    def state(self) -> np.ndarray:
        """Filter state [x1, x2]."""
        return np.array([self._x1, self._x2])

    @property
    def w(self) -> float:
        """Filter output w = K_w x2 of (12) at the current sample."""
        return self._params.gain * self._x2

    def tau_e(self) -> np.ndarray:
        """``[surge_n, sway_n, yaw_nm] * w``: the disturbance force now (N, N, N m)."""
        return self._gains * self.w

    def discretization(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(Ad, Qd) of the exact sampled process for a step of ``dt_s`` (van Loan)."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        bqb = np.array([[0.0, 0.0], [0.0, self._params.noise_std ** 2]])
        return zoh_noise(self._a, bqb, dt_s)

    def reset(self, rng: np.random.Generator) -> None:
        """Draw the initial state from the stationary distribution with ``rng``."""
        if not isinstance(rng, np.random.Generator):
            raise ValueError("WaveDisturbance.reset needs a numpy.random.Generator")
        self._rng = rng
        n = rng.standard_normal(2)
        self._x1 = math.sqrt(self._p[0, 0]) * float(n[0])
        self._x2 = math.sqrt(self._p[1, 1]) * float(n[1])

    def step(self, dt_s: float) -> np.ndarray:
        """Advance by ``dt_s`` and return tau_E (3,) at the new sample."""
        if self._rng is None:
            raise RuntimeError("WaveDisturbance.reset(rng) must be called before step()")
        if dt_s != self._cache_dt:
            self._set_step(dt_s)
        a11, a12, a21, a22 = self._ad
        l11, l12, l21, l22 = self._l
        n = self._rng.standard_normal(2)
        n1, n2 = float(n[0]), float(n[1])
        x1, x2 = self._x1, self._x2
        self._x1 = a11 * x1 + a12 * x2 + l11 * n1 + l12 * n2
        self._x2 = a21 * x1 + a22 * x2 + l21 * n1 + l22 * n2
        return self.tau_e()

    def _set_step(self, dt_s: float) -> None:
        ad, qd = self.discretization(dt_s)
        # eigen-factor L L^T = Qd still works where Cholesky fails (noise_std = 0)
        lam, vec = np.linalg.eigh(qd)
        l = vec * np.sqrt(np.clip(lam, 0.0, None))
        self._ad = (float(ad[0, 0]), float(ad[0, 1]), float(ad[1, 0]), float(ad[1, 1]))
        self._l = (float(l[0, 0]), float(l[0, 1]), float(l[1, 0]), float(l[1, 1]))
        self._cache_dt = dt_s
