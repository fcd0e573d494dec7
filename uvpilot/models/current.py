"""Ocean current (13): constant, or first-order Gauss-Markov speed with bounds."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["CurrentParams", "Current"]


@dataclass(frozen=True)
class CurrentParams:
    """Current of mean speed ``speed_mps`` flowing *towards* ``direction_rad`` (from north, clockwise).

    ``kind`` is ``constant`` or ``gauss_markov``: dV/dt + mu0 V = w(t), w white
    with intensity ``sigma`` (m/s per sqrt(s)), V kept in [min_mps, max_mps].
    For Gauss-Markov the process is about ``speed_mps``: V = speed_mps + x.
    """

    speed_mps: float = 0.0
    direction_rad: float = 0.0
    kind: str = "constant"
    mu0_per_s: float = 0.0
    sigma: float = 0.0
    min_mps: float = 0.0
    max_mps: float = math.inf

    def __post_init__(self) -> None:
        if self.kind not in ("constant", "gauss_markov"):
            raise ValueError(f"current kind must be 'constant' or 'gauss_markov', got {self.kind!r}")
        if not (math.isfinite(self.speed_mps) and self.speed_mps >= 0):
            raise ValueError(f"current speed must be >= 0, got {self.speed_mps!r}")
        if self.mu0_per_s < 0 or self.sigma < 0:
            raise ValueError("current mu0 and sigma must be >= 0")
        if not self.min_mps <= self.speed_mps <= self.max_mps:
            raise ValueError("current speed must lie within [min_mps, max_mps]")


class Current:
    """Ocean current of speed V(t) flowing towards a fixed direction gamma_c.

    ``constant``: V = speed_mps. ``gauss_markov``: V = speed_mps + x with
    x' = -mu0 x + w, w white of intensity sigma, sampled exactly at each step:

        x_{k+1} = exp(-mu0 dt) x_k + sqrt(sigma^2 (1 - exp(-2 mu0 dt)) / (2 mu0)) n_k,

    n_k ~ N(0, 1), which tends to x_k + sigma sqrt(dt) n_k as mu0 -> 0. V is
    clamped to [min_mps, max_mps] after each step and the clamped value is the
    state carried on (Fossen's saturating integrator).

    References
    ----------
    T. I. Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*,
    Wiley, 2011, ch. 8 (ocean current speed as a first-order Gauss-Markov process).
    """

    def __init__(self, params: CurrentParams) -> None:
        self._params = params
        self._rng: np.random.Generator | None = None
        self._speed_mps = params.speed_mps

    @property
    def params(self) -> CurrentParams:
        return self._params

    @property
    def speed_mps(self) -> float:
        """Current speed V(t) in m/s."""
        return self._speed_mps

    @property
    def direction_rad(self) -> float:
        """Direction gamma_c the water flows towards, from north clockwise."""
        return self._params.direction_rad

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Restart at the mean speed; ``rng`` drives the Gauss-Markov noise (required for it)."""
        if self._params.kind == "gauss_markov" and not isinstance(rng, np.random.Generator):
            raise ValueError("a gauss_markov current needs a numpy.random.Generator")
        self._rng = rng
        self._speed_mps = self._params.speed_mps

    def step(self, dt_s: float) -> None:
        """Advance the speed process by ``dt_s`` seconds."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        p = self._params
        if p.kind == "constant":
            return
        if self._rng is None:
            raise RuntimeError("Current.reset(rng) must be called before step()")
        x = self._speed_mps - p.speed_mps
        mu = p.mu0_per_s
        if mu > 0:
            phi = math.exp(-mu * dt_s)
            # -expm1 keeps 1 - exp(-2 mu dt) accurate when mu dt is tiny
            std = p.sigma * math.sqrt(-math.expm1(-2.0 * mu * dt_s) / (2.0 * mu))
        else:
            phi, std = 1.0, p.sigma * math.sqrt(dt_s)
        x = phi * x + std * float(self._rng.standard_normal())
        self._speed_mps = min(p.max_mps, max(p.min_mps, p.speed_mps + x))

    def velocity_ne(self) -> np.ndarray:
        """``[V cos(gamma_c), V sin(gamma_c)]``, the water velocity in NED, m/s."""
        g = self._params.direction_rad
        return np.array([self._speed_mps * math.cos(g), self._speed_mps * math.sin(g)])

    def body_components(self, psi_rad: float) -> tuple[float, float]:
        """(13): ``(u_c, v_c) = (V cos(gamma_c - psi), V sin(gamma_c - psi))`` in m/s."""
        rel = self._params.direction_rad - psi_rad
        return self._speed_mps * math.cos(rel), self._speed_mps * math.sin(rel)
