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
  that settles further away does;
- a *recovery*: once it has fired, a window also runs while l_hat is at or above the threshold (the
  same spread rule). When one lasts ``settle_s`` with its mean more than ``rearm_change`` above the
  level fired for, the actuator is healthy again: the detector fires 1 (the healthy design) and
  forgets the faulty level, so the same fault coming back fires again. ``rearm_change`` is the
  hysteresis: a fault just below the threshold whose estimate wanders just above it fires nothing.

A NaN estimate (the law had no valid input this step) is no evidence: the window restarts and the
fired level is kept. Pure: time comes in as ``dt_s``; no clock.

:class:`SettledEffectiveness` watches several channels of one design (a quadrotor's four motors) with
one :class:`EstimateSettle` each and keeps the effectiveness the design was last asked for (each channel's
detector judges its next firing against its designed level, :meth:`EstimateSettle.design_for`). A
channel that settles more than ``rearm_change`` away from that, or recovers, asks for a new design: the
channels kept at their designed levels, this one at its settled level (1 when it recovered), and every
other channel below the threshold at its present estimate (a loss on several channels at once settles
on them within a few steps: one design for all of them, not one per channel, each superseding the
last). A channel that then settles at about the level it was designed at asks for nothing; one that
fails later, while the others stay settled, asks again; one that recovers asks for itself at 1 (the
others as they were designed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["HEALTHY", "EstimateSettleParams", "EstimateSettle", "SettledEffectiveness"]

#: the effectiveness of a healthy actuator: what a recovery fires, and the design before any fault
HEALTHY = 1.0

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
        self._healthy = sample is not None and sample >= self.params.threshold  # the window's side
        if sample is None:
            self._n = 0
            self._elapsed_s = 0.0
            self._lo = self._hi = self._sum = 0.0
        else:
            self._n, self._elapsed_s = 1, 0.0
            self._lo = self._hi = self._sum = sample

    @property
    def fired_level(self) -> float | None:
        """The faulty level it last fired at (or was designed for, :meth:`design_for`); None before it has
        fired and after a recovery."""
        return self._fired_level

    def design_for(self, level: float) -> None:
        """The design now flies ``level`` for this channel (a request that took it along at its present
        estimate): later firings are judged against it; a level at or above the threshold is healthy."""
        self._fired_level = None if level >= self.params.threshold else float(level)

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
            healthy = estimate >= p.threshold
            if healthy and self._fired_level is None:
                self._restart()  # healthy and designed so: nothing to watch
            elif self._n == 0 or healthy != self._healthy:
                self._restart(estimate)  # the first sample, or it crossed the threshold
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
                if self._healthy:
                    if self._fired_level is not None and level - self._fired_level > p.rearm_change:
                        fired, self._fired_level = HEALTHY, None  # recovered
                elif self._fired_level is None or abs(level - self._fired_level) > p.rearm_change:
                    fired = self._fired_level = level
        last = math.nan if self._fired_level is None else self._fired_level
        return fired, {"settle_window_s": self._elapsed_s, "settle_level": last,
                       "settle_fired": float(fired is not None)}


class SettledEffectiveness:
    """The effectiveness per channel to re-design for, when a channel's estimate settles away from the
    design's (module docstring).

    Parameters
    ----------
    params:
        When one channel's estimate counts as settled (each channel has its own :class:`EstimateSettle`).
    n_channels:
        How many channels the design has (> 0).
    """

    def __init__(self, params: EstimateSettleParams, n_channels: int) -> None:
        if n_channels <= 0:
            raise ValueError(f"n_channels must be > 0, got {n_channels!r}")
        self.params = params
        self.channels = [EstimateSettle(params) for _ in range(n_channels)]
        self.reset()

    def reset(self) -> None:
        """Nothing settled; the design is the healthy one (every channel at 1)."""
        for c in self.channels:
            c.reset()
        self._designed = [HEALTHY] * len(self.channels)

    @property
    def designed(self) -> tuple[float, ...]:
        """The effectiveness per channel the design was last asked for (1 healthy)."""
        return tuple(self._designed)

    def step(self, dt_s: float,
             estimates: list[float] | tuple[float, ...]) -> tuple[tuple[float, ...], tuple[int, ...]] | None:
        """Take this step's estimate of every channel; when one settles away from the design: the
        effectiveness to design for and the channels it changes (in order), else None."""
        if len(estimates) != len(self.channels):
            raise ValueError(f"expected {len(self.channels)} estimates, got {len(estimates)}")
        p = self.params
        settled = [c.step(dt_s, float(e))[0] for c, e in zip(self.channels, estimates)]
        wanted = list(self._designed)
        changed = []
        for i, level in enumerate(settled):
            if level is None:
                continue
            # a recovery always counts (its detector judged it against this channel's designed level)
            if (wanted[i] != HEALTHY) if level == HEALTHY else abs(level - wanted[i]) > p.rearm_change:
                wanted[i] = level
                changed.append(i)
        if not changed:
            return None
        for j, e in enumerate(estimates):  # below the threshold and still settling: at the present estimate
            e = float(e)
            if j not in changed and math.isfinite(e) and e < p.threshold and abs(e - wanted[j]) > p.rearm_change:
                wanted[j] = e
                changed.append(j)
        for j in changed:
            self.channels[j].design_for(wanted[j])
        self._designed = wanted
        return tuple(wanted), tuple(sorted(changed))
