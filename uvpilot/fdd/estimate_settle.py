"""When an actuator's estimated effectiveness has settled at a faulty level: the trigger of online re-synthesis.

The 4.4 LPV fault observer (197)-(206) estimates each actuator's effectiveness (1 healthy, 0 an
outage, the L_f of (11)). A re-design for the faulty input matrix B diag(effectiveness) is worth
solving once the estimate has stopped moving at a level that is clearly faulty; solving on a
transient would design for a fault that is not there. :class:`EstimateSettle` says when, on one
channel's estimate l_hat sampled every ``dt_s``:

- a *window* runs while l_hat < ``threshold`` and its spread (largest minus smallest sample since
  the window began) stays within ``band``; a sample at or above the threshold ends it, a sample that
  widens the spread beyond ``band`` starts a new one at that sample;
- once a window has lasted ``settle_s``, the estimate has *settled* at the window's mean; the
  detector fires with that level unless it fired before at a level within ``rearm_change`` of it:
  once per settled level. A transient (a turn that disturbs the estimate for a while) starts new
  windows, but one that settles back at the level already fired for fires nothing; a worse fault
  that settles further away does.

A NaN estimate (the law had no valid input this step) is no evidence: the window restarts and the
fired level is kept. Pure: time comes in as ``dt_s``; no clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["EstimateSettleParams", "EstimateSettle"]

#: slack on the window's length against settle_s: a sum of dt_s steps that should reach it exactly
_TIME_SLACK_S = 1e-9


@dataclass(frozen=True)
class EstimateSettleParams:
    """What counts as a settled faulty estimate (effectiveness: 1 healthy, 0 an outage; unitless).

    Attributes
    ----------
    threshold:
        The estimate must stay below this, in (0, 1].
    settle_s:
        For this long, s (> 0).
    band:
        While its spread stays within this (>= 0): the estimate has stopped moving.
    rearm_change:
        How far a newly settled level must lie from the last one fired for it to fire again (> band, so
        the noise inside one settled window never makes another level).
    """

    threshold: float = 0.7
    settle_s: float = 5.0
    band: float = 0.05
    rearm_change: float = 0.1

    def __post_init__(self) -> None:
        if not (math.isfinite(self.threshold) and 0 < self.threshold <= 1):
            raise ValueError(f"threshold must be in (0, 1], got {self.threshold!r}")
        if not (math.isfinite(self.settle_s) and self.settle_s > 0):
            raise ValueError(f"settle_s must be a finite number > 0 s, got {self.settle_s!r}")
        if not (math.isfinite(self.band) and self.band >= 0):
            raise ValueError(f"band must be a finite number >= 0, got {self.band!r}")
        if not (math.isfinite(self.rearm_change) and self.rearm_change > self.band):
            raise ValueError(f"rearm_change must be finite and > band ({self.band!r}), got {self.rearm_change!r}")


class EstimateSettle:
    """Fires once when one channel's effectiveness estimate has settled below the threshold (module docstring)."""

    def __init__(self, params: EstimateSettleParams) -> None:
        self.params = params
        self.reset()

    def reset(self) -> None:
        """No window, nothing fired."""
        self._restart()
        self._fired_level: float | None = None

    def _restart(self, sample: float | None = None) -> None:
        """A new window holding ``sample`` (None: no window)."""
        self._judged = False  # whether this window has settled (and fired or not) already
        if sample is None:
            self._n = 0
            self._elapsed_s = 0.0
            self._lo = self._hi = self._sum = 0.0
        else:
            self._n, self._elapsed_s = 1, 0.0
            self._lo = self._hi = self._sum = sample

    @property
    def fired_level(self) -> float | None:
        """The level it last fired at; None before it has fired."""
        return self._fired_level

    @property
    def window_s(self) -> float:
        """How long the present window has lasted, s (0 without one)."""
        return self._elapsed_s

    def step(self, dt_s: float, estimate: float) -> tuple[float | None, dict[str, float]]:
        """Take this step's estimate; the settled level when it fires at this step (else None), and diagnostics."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        p = self.params
        fired: float | None = None
        if not math.isfinite(estimate):
            self._restart()
        else:
            if estimate >= p.threshold:
                self._restart()
            elif self._n == 0:
                self._restart(estimate)
            elif max(self._hi, estimate) - min(self._lo, estimate) > p.band:
                self._restart(estimate)  # still moving: the window begins again here
            else:
                self._n += 1
                self._elapsed_s += dt_s
                self._lo, self._hi = min(self._lo, estimate), max(self._hi, estimate)
                self._sum += estimate
            if not self._judged and self._n > 0 and self._elapsed_s + _TIME_SLACK_S >= p.settle_s:
                self._judged = True
                level = self._sum / self._n
                if self._fired_level is None or abs(level - self._fired_level) > p.rearm_change:
                    fired = self._fired_level = level
        last = math.nan if self._fired_level is None else self._fired_level
        return fired, {"settle_window_s": self._elapsed_s, "settle_level": last,
                       "settle_fired": float(fired is not None)}
