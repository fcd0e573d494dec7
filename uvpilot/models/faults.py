"""Actuator faults (11) with start and end times."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["FaultSpec", "FAULT_KINDS", "ACTUATOR_NAMES", "FaultSet"]

#: loe: u_f = (1 - value) u, value in [0, 1] (loss of effectiveness, l_f of (11));
#: bias: u_f = u + value (actuator units); stuck: u_f frozen at the position it
#: had at start_s (or at ``value`` when given); outage: u_f = 0 (l_f = 1).
FAULT_KINDS = ("loe", "bias", "stuck", "outage")
#: ``rudder`` is the steering channel whatever its mechanism; ``thrust`` is propulsion.
ACTUATOR_NAMES = ("rudder", "thrust")


@dataclass(frozen=True)
class FaultSpec:
    actuator: str
    kind: str
    start_s: float
    end_s: float = math.inf
    value: float | None = None

    def __post_init__(self) -> None:
        if self.actuator not in ACTUATOR_NAMES:
            raise ValueError(f"fault actuator must be one of {ACTUATOR_NAMES}, got {self.actuator!r}")
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"fault kind must be one of {FAULT_KINDS}, got {self.kind!r}")
        if not (math.isfinite(self.start_s) and self.start_s >= 0 and self.end_s > self.start_s):
            raise ValueError("fault needs 0 <= start_s < end_s")
        if self.kind in ("loe", "bias") and (self.value is None or not math.isfinite(self.value)):
            raise ValueError(f"a {self.kind} fault needs a finite value")
        if self.kind == "loe" and not 0.0 <= self.value <= 1.0:  # type: ignore[operator]
            raise ValueError("a loe fault value is a fraction in [0, 1]")

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.end_s


class FaultSet:
    """The faults of one actuator, applied in list order to its healthy output (11).

    Each active fault maps the value it receives from the one before it:
    loe ``(1 - value) y``, bias ``y + value``, stuck the value it received at the
    first instant it was found active (or ``value`` when given), outage ``0``.
    The result is not clipped here; the actuator clips it to its bounds.

    Parameters
    ----------
    specs:
        Fault specifications, in the order they compose.
    actuator:
        When given, only the specs for this actuator are kept, so one scenario
        list can be handed to every actuator.
    """

    def __init__(self, specs: Sequence[FaultSpec] = (), actuator: str | None = None) -> None:
        if actuator is not None and actuator not in ACTUATOR_NAMES:
            raise ValueError(f"actuator must be one of {ACTUATOR_NAMES}, got {actuator!r}")
        kept = []
        for i, spec in enumerate(specs):
            if not isinstance(spec, FaultSpec):
                raise TypeError(f"specs[{i}] must be a FaultSpec, got {type(spec).__name__}")
            if spec.value is not None and not math.isfinite(spec.value):
                raise ValueError(f"specs[{i}]: a fault value must be finite, got {spec.value!r}")
            if actuator is None or spec.actuator == actuator:
                kept.append(spec)
        self._specs: tuple[FaultSpec, ...] = tuple(kept)
        self._stuck: list[float | None] = [None] * len(self._specs)

    @property
    def specs(self) -> tuple[FaultSpec, ...]:
        return self._specs

    def add(self, spec: FaultSpec) -> None:
        """Append a fault at run time (it composes after the existing ones)."""
        if not isinstance(spec, FaultSpec):
            raise TypeError(f"spec must be a FaultSpec, got {type(spec).__name__}")
        if spec.value is not None and not math.isfinite(spec.value):
            raise ValueError(f"a fault value must be finite, got {spec.value!r}")
        self._specs = self._specs + (spec,)
        self._stuck.append(None)

    def clear(self) -> None:
        """Remove every fault (the actuator is repaired)."""
        self._specs = ()
        self._stuck = []

    def reset(self) -> None:
        """Forget the values that stuck faults froze."""
        self._stuck = [None] * len(self._specs)

    def active(self, t_s: float) -> tuple[FaultSpec, ...]:
        """The specs active at ``t_s`` (start_s <= t_s < end_s)."""
        return tuple(spec for spec in self._specs if spec.active(t_s))

    def apply(self, t_s: float, healthy_output: float) -> float:
        """The faulty output at ``t_s`` of an actuator whose healthy output is ``healthy_output``.

        Call it with non-decreasing ``t_s``: a stuck fault freezes the value it
        receives on the first call that finds it active.
        """
        y = float(healthy_output)
        for i, spec in enumerate(self._specs):
            if not spec.active(t_s):
                continue
            if spec.kind == "loe":
                y = (1.0 - spec.value) * y  # type: ignore[operator]
            elif spec.kind == "bias":
                y = y + spec.value  # type: ignore[operator]
            elif spec.kind == "stuck":
                if spec.value is not None:
                    y = float(spec.value)
                else:
                    if self._stuck[i] is None:
                        self._stuck[i] = y
                    y = self._stuck[i]  # type: ignore[assignment]
            else:  # outage: l_f = 1 in (11)
                y = 0.0
        return y
