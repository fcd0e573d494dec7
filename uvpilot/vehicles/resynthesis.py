"""Online re-synthesis of a running law from a settled fault estimate (issue 12.2, beyond the thesis).

A pipeline whose law can re-design its gains for an estimated faulty input matrix (the 4.4 laws,
:meth:`uvpilot.control.tracking.LpvFtcTracking.resynthesis_solve`) holds a :class:`ResynthesisTrigger`
when its configuration enables it (``control.resynthesis``). After each step the trigger reads the
law's estimate; when :class:`uvpilot.fdd.estimate_settle.EstimateSettle` says it has settled (at a
faulty level, or back at 1 when the actuator has recovered), the pipeline offers a
:class:`ResynthesisRequest`, taken once by whoever runs it (:func:`take_resynthesis`):

- the in-process run (``uvpilot.sitl.inprocess``) solves it at that step and hands the new design
  to the pipeline ``delay_s`` of simulated time later;
- the daemon solves it in a worker process (``uvpilot.service.design_worker``) while the present
  gain flies, then hands it over; the STATUSTEXT and the log say when and why (the texts here).

Either way the law takes the new design bumplessly (the 4.4 laws rescale their integrals so that the
command is unchanged at the switch, :meth:`uvpilot.control.lpv_ftc.LpvFtcController.retarget`).
Pure: no clock, no files; the solve is the law's callable.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from uvpilot.fdd.estimate_settle import EstimateSettle, EstimateSettleParams

__all__ = ["ResynthesisRequest", "ResynthesisTrigger", "take_resynthesis"]


@dataclass(frozen=True)
class ResynthesisRequest:
    """A settled estimate to re-design for: what, when, and the call that solves it.

    Attributes
    ----------
    law:
        The law that re-designs (its name in messages).
    channel:
        The actuator channel's short name (``RUD``).
    effectiveness:
        The settled estimate the design is for (1 healthy).
    settle_s:
        How long it had to hold, s.
    t_s:
        When it settled (the vehicle's time, s).
    delay_s:
        In-process only: the simulated time between the solve and the new gain's use, s.
    solve:
        Solves the design (into the synthesis cache) and returns it; picklable, for a worker process.
    """

    law: str
    channel: str
    effectiveness: float
    settle_s: float
    t_s: float
    delay_s: float
    solve: Callable[[], Any]

    @property
    def reason(self) -> str:
        return f"fault estimate {self.channel} {self.effectiveness:.2f} settled for {self.settle_s:g} s"

    def started_text(self) -> str:
        """The STATUSTEXT when the re-design starts."""
        return f"uvpilot: {self.reason}: re-designing {self.law}; its present gain flies until then"

    def in_use_text(self, after_s: float) -> str:
        """The STATUSTEXT when the new gain flies, ``after_s`` after the estimate settled."""
        return f"uvpilot: {self.channel} {self.effectiveness:.2f}: new {self.law} gain in use after {after_s:.1f} s"

    def failed_text(self, short: str) -> str:
        """The STATUSTEXT when the re-design could not be used (``short``: why, a few words)."""
        return f"uvpilot: {self.channel} {self.effectiveness:.2f}: {short}; the present {self.law} gain flies on"


class ResynthesisTrigger:
    """Watches one estimate of a law's diagnostics and makes a request when it settles.

    Parameters
    ----------
    params:
        When the estimate counts as settled.
    law:
        The law's name (for the request's texts).
    key, channel:
        The diagnostics key of the estimate and its channel's short name.
    delay_s:
        Copied into each request (in-process runs).
    """

    def __init__(self, params: EstimateSettleParams, law: str, key: str, channel: str, delay_s: float = 0.0) -> None:
        if not (math.isfinite(delay_s) and delay_s >= 0):
            raise ValueError(f"delay_s must be a finite number >= 0 s, got {delay_s!r}")
        self.detector = EstimateSettle(params)
        self.law, self.key, self.channel, self.delay_s = law, key, channel, float(delay_s)

    def reset(self) -> None:
        self.detector.reset()

    def step(self, dt_s: float, t_s: float, diag: Mapping[str, float],
             solve_for: Callable[[float], Callable[[], Any]]) -> ResynthesisRequest | None:
        """Take one step's diagnostics (a step without the estimate is no evidence); the request when it
        settles now, with ``solve_for(level)`` as its solve."""
        level, _ = self.detector.step(dt_s, float(diag.get(self.key, math.nan)))
        if level is None:
            return None
        return ResynthesisRequest(self.law, self.channel, level, self.detector.params.settle_s, t_s, self.delay_s,
                                  solve_for(level))


def take_resynthesis(pipeline: Any) -> ResynthesisRequest | None:
    """The request ``pipeline`` offers after its last step (once), or None; a pipeline whose kind or law
    re-designs nothing has no ``take_resynthesis`` and offers none."""
    take = getattr(pipeline, "take_resynthesis", None)
    return None if take is None else take()  # type: ignore[no-any-return]
