"""Fault detection and isolation decisions on a law's per-actuator fault estimates.

The fault-tolerant laws of chapter 4 estimate a fault on each actuator channel they
compensate: an effectiveness (1 healthy, 0 an outage: the LPV fault observer (197)-(206)
of 4.4) or an additive fault (the yaw moment f of (159) in 4.3, a motor's PWM loss in the
adaptive estimator (144) of 4.2). The laws use the estimates directly and decide nothing;
an operator needs the decisions. :class:`FaultDecider` makes them, the same way for every
channel, on the deviation normalised by the channel's full scale,

    d_i = |f_hat_i - nominal_i| / full_scale_i,

- detection of channel i: d_i > ``detect_fraction`` without a break for ``hold_s``; a
  detected channel is cleared once d_i < ``clear_fraction`` has held for ``hold_s``
  (the gap between the two fractions is the hysteresis that keeps a noisy estimate near
  the threshold from chattering);
- isolation: among the detected channels, the one with the largest d_i (the first of
  equals); none while no channel is detected. It moves from a channel still detected to
  another only when the other's d exceeds it by more than ``clear_fraction``, so equal
  faults on several channels (the 4.2 scenarios lose 60 % on all four motors) do not make
  the isolation hop between them with the estimates' noise.

A NaN estimate (the law had no valid input this step) is no evidence either way: the
channel keeps its decision and its timers restart. Pure: time comes in as ``dt_s``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["FaultChannel", "FaultDecisionParams", "FaultDecisions", "FaultDecider", "DeciderState"]


@dataclass(frozen=True)
class FaultChannel:
    """One actuator channel: its short name, the estimate's healthy value and its full scale (same unit)."""

    name: str
    nominal: float
    full_scale: float

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("a fault channel needs a name")
        if not (math.isfinite(self.nominal) and math.isfinite(self.full_scale) and self.full_scale > 0):
            raise ValueError(f"channel {self.name}: nominal must be finite and full_scale finite and > 0, "
                             f"got {self.nominal!r}, {self.full_scale!r}")


@dataclass(frozen=True)
class FaultDecisionParams:
    """Thresholds as fractions of a channel's full scale, and how long a condition must hold, s.

    The defaults are ours: on the 4.3.3 mission (aftc-scenario1) the adaptive estimator's
    transients at the start and the turns reach 40 % of the steering's authority but stay
    above 15 % for at most 0.52 s, while the 0.2 N m fault (48 %) keeps it above 21 % until
    the fault ends; 25 % held for 1 s detects the fault and none of the transients, and 10 %
    clears it after the fault.
    """

    detect_fraction: float = 0.25
    clear_fraction: float = 0.1
    hold_s: float = 1.0

    def __post_init__(self) -> None:
        if not 0 < self.clear_fraction <= self.detect_fraction < 1:
            raise ValueError(f"expected 0 < clear_fraction <= detect_fraction < 1, got "
                             f"{self.clear_fraction!r}, {self.detect_fraction!r}")
        if not (math.isfinite(self.hold_s) and self.hold_s >= 0):
            raise ValueError(f"hold_s must be finite and >= 0, got {self.hold_s!r}")


@dataclass(frozen=True)
class FaultDecisions:
    """Per channel whether a fault is detected, and the index of the isolated channel (None: none)."""

    detected: tuple[bool, ...]
    isolated: int | None


@dataclass(frozen=True)
class DeciderState:
    """What a :class:`FaultDecider` carries from step to step: per channel the decision, how long the condition
    that would change it has held (s) and the last normalised deviation, and the channel isolated (None: none)."""

    detected: tuple[bool, ...]
    held_s: tuple[float, ...]
    deviation: tuple[float, ...]
    isolated: int | None


class FaultDecider:
    """Detection per channel with hysteresis and a hold time, isolation of the largest detected deviation."""

    def __init__(self, channels: Sequence[FaultChannel], params: FaultDecisionParams = FaultDecisionParams()) -> None:
        self.channels = tuple(channels)
        self.params = params
        self.reset()

    def reset(self) -> None:
        n = len(self.channels)
        self._detected = [False] * n
        self._held_s = [0.0] * n  # how long the condition that would change the decision has held
        self._deviation = [0.0] * n
        self.decisions = FaultDecisions((False,) * n, None)

    def state(self) -> DeciderState:
        return DeciderState(tuple(self._detected), tuple(self._held_s), tuple(self._deviation),
                            self.decisions.isolated)

    def restore(self, state: DeciderState) -> None:
        """Carry on from ``state`` (a compiled twin's, or one :meth:`state` returned)."""
        n = len(self.channels)
        if not len(state.detected) == len(state.held_s) == len(state.deviation) == n:
            raise ValueError(f"a decider state of {len(state.detected)} channels for a decider of {n}")
        if state.isolated is not None and not 0 <= state.isolated < n:
            raise ValueError(f"no channel {state.isolated} to isolate")
        self._detected = [bool(v) for v in state.detected]
        self._held_s = [float(v) for v in state.held_s]
        self._deviation = [float(v) for v in state.deviation]
        self.decisions = FaultDecisions(tuple(self._detected), state.isolated)

    def step(self, dt_s: float, estimates: Sequence[float]) -> FaultDecisions:
        """The decisions after one period of ``dt_s`` s with these estimates (one per channel, in order)."""
        if len(estimates) != len(self.channels):
            raise ValueError(f"expected {len(self.channels)} estimates, got {len(estimates)}")
        p = self.params
        for i, (ch, f_hat) in enumerate(zip(self.channels, estimates)):
            f = float(f_hat)
            if math.isnan(f):
                self._held_s[i] = 0.0
                continue
            d = abs(f - ch.nominal) / ch.full_scale
            self._deviation[i] = d
            changing = d < p.clear_fraction if self._detected[i] else d > p.detect_fraction
            self._held_s[i] = self._held_s[i] + dt_s if changing else 0.0
            if changing and self._held_s[i] >= p.hold_s - 1e-9:
                self._detected[i] = not self._detected[i]
                self._held_s[i] = 0.0
        candidates = [i for i, on in enumerate(self._detected) if on]
        isolated = max(candidates, key=lambda i: (self._deviation[i], -i)) if candidates else None
        kept = self.decisions.isolated
        if isolated is not None and kept in candidates and \
                self._deviation[isolated] - self._deviation[kept] <= p.clear_fraction:
            isolated = kept
        self.decisions = FaultDecisions(tuple(self._detected), isolated)
        return self.decisions
