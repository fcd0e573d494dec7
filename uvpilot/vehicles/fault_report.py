"""A pipeline's fault telemetry: its law's estimates by telemetry name, and the decisions on them.

Each kind's pipeline holds one :class:`FaultReport` built for its law (``fault_report``
in the kind's pipeline module says which diagnostics of which law are reported). After
each step it hands the step's diagnostics to :meth:`FaultReport.step`; the pipeline's
``fault_estimates()`` is :meth:`FaultReport.values`: every reported estimate by its name,
then for each actuator channel the detection flag ``DET_<channel>`` and the isolation
flag ``ISO_<channel>`` (1 or 0) of :class:`uvpilot.fdd.fault_decision.FaultDecider`.
Names are at most 10 characters (NAMED_VALUE_FLOAT's ``name``) and the same at every call
(NaN until the first step), so a log can lay out its columns once.
docs/mavlink.md "Fault telemetry" lists them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from uvpilot.fdd.fault_decision import FaultChannel, FaultDecider, FaultDecisionParams

__all__ = ["Estimate", "FaultReport", "NAME_CHARS"]

#: the length of NAMED_VALUE_FLOAT's name
NAME_CHARS = 10


@dataclass(frozen=True)
class Estimate:
    """One reported estimate: the law's diagnostics key, its telemetry name and, for a fault estimate,
    the actuator channel whose decisions it feeds."""

    key: str
    name: str
    channel: FaultChannel | None = None

    def __post_init__(self) -> None:
        if not 0 < len(self.name) <= NAME_CHARS or not self.name.isascii():
            raise ValueError(f"telemetry name {self.name!r}: expected 1..{NAME_CHARS} ASCII characters")


class FaultReport:
    """The estimates of one law by telemetry name, with detection and isolation on its channels."""

    def __init__(self, estimates: Sequence[Estimate] = (), params: FaultDecisionParams = FaultDecisionParams()) -> None:
        self.estimates = tuple(estimates)
        self._faults = tuple(e for e in self.estimates if e.channel is not None)
        self.decider = FaultDecider([e.channel for e in self._faults if e.channel is not None], params)
        names = [e.name for e in self.estimates]
        for e in self._faults:
            assert e.channel is not None
            names += [f"DET_{e.channel.name}", f"ISO_{e.channel.name}"]
        for n in names:
            if len(n) > NAME_CHARS:
                raise ValueError(f"telemetry name {n!r} is longer than {NAME_CHARS} characters")
        if len(set(names)) != len(names):
            raise ValueError(f"telemetry names repeat: {names}")
        self.reset()

    def reset(self) -> None:
        self.decider.reset()
        self._values = {e.name: math.nan for e in self.estimates}

    def step(self, dt_s: float, diag: Mapping[str, float]) -> None:
        """Take the estimates of one step's diagnostics (a key the step did not give stays NaN) and decide."""
        self._values = {e.name: float(diag.get(e.key, math.nan)) for e in self.estimates}
        if self._faults:
            self.decider.step(dt_s, [self._values[e.name] for e in self._faults])

    def hold_estimates(self, estimates: Sequence[float]) -> None:
        """Take the last step's estimates (one per entry of ``estimates``, in order) without deciding on them: a
        compiled twin's run has already decided, and its decider's state is restored apart."""
        if len(estimates) != len(self.estimates):
            raise ValueError(f"expected {len(self.estimates)} estimates, got {len(estimates)}")
        self._values = {e.name: float(v) for e, v in zip(self.estimates, estimates)}

    def values(self) -> dict[str, float]:
        """Every estimate by name, then each channel's DET_ and ISO_ flags (empty for a law without estimates)."""
        out = dict(self._values)
        d = self.decider.decisions
        for i, e in enumerate(self._faults):
            assert e.channel is not None
            out[f"DET_{e.channel.name}"] = float(d.detected[i])
            out[f"ISO_{e.channel.name}"] = float(d.isolated == i)
        return out
