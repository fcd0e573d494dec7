"""Sensor noise as the thesis's scenarios give it: Gaussian, of a variance, sampled at a period (4.1.3, 5.3.1)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["SampledGaussianNoise"]


def _vector(value: ArrayLike, size: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {arr.shape}")
    return arr


class SampledGaussianNoise:
    """Zero-mean Gaussian noise on ``size`` measured values, redrawn every ``sample_period_s``.

    Between sample instants the last draw is held (zero-order hold), as a sensor
    sampled at that period would. Seeded: the same seed gives the same sequence.
    """

    def __init__(self, variance: float = 1e-4, sample_period_s: float = 0.01, seed: int = 0,
                 size: int = 1) -> None:
        if not (math.isfinite(variance) and variance >= 0):
            raise ValueError(f"noise variance must be finite and >= 0, got {variance!r}")
        if not (math.isfinite(sample_period_s) and sample_period_s > 0):
            raise ValueError(f"sample_period_s must be finite and > 0, got {sample_period_s!r}")
        self._std = math.sqrt(variance)
        self._period = float(sample_period_s)
        self._seed = int(seed)
        self._size = int(size)
        self.reset()

    @property
    def variance(self) -> float:
        return self._std ** 2

    @property
    def sample_period_s(self) -> float:
        return self._period

    @property
    def period_index(self) -> int:
        """The sample period whose draw is in force (-1: none drawn since the reset)."""
        return self._index

    def upcoming(self, n_draws: int) -> np.ndarray:
        """The draw in force, then the next ``n_draws`` draws :meth:`sample` would make, one per row; the generator
        is left where it was (a compiled twin takes the rows it needs, then :meth:`skip` moves past them)."""
        saved = self._rng.bit_generator.state
        rows = np.empty((n_draws + 1, self._size))
        rows[0] = self._sample
        rows[1:] = self._std * self._rng.standard_normal((n_draws, self._size))  # one draw at a time's stream
        self._rng.bit_generator.state = saved
        return rows

    def skip(self, n_draws: int, period_index: int, held: ArrayLike) -> None:
        """Move the generator past ``n_draws`` draws (of those :meth:`upcoming` gave), with ``held``, the draw of
        sample period ``period_index``, in force."""
        if n_draws:
            self._rng.standard_normal((int(n_draws), self._size))
        self._index = int(period_index)
        self._sample = _vector(held, self._size, "held").copy()

    def reset(self) -> None:
        """Restart the generator from the seed."""
        self._rng = np.random.default_rng(self._seed)
        self._index = -1
        self._sample = np.zeros(self._size)

    def sample(self, t_s: float) -> np.ndarray:
        """The noise at ``t_s`` (non-decreasing times): a new draw per sample period."""
        k = int(math.floor(t_s / self._period + 1e-9))  # 1e-9: t = k * period lands in period k
        if k != self._index:
            self._sample = self._std * self._rng.standard_normal(self._size)
            self._index = k
        return self._sample.copy()

    def measure(self, value: ArrayLike, t_s: float) -> np.ndarray:
        """``value`` plus the noise at ``t_s``."""
        return _vector(value, self._size, "value") + self.sample(t_s)
