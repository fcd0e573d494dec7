"""Bumpless transfer from one tracking controller to another: a linear fade over a set time.

When a designed law becomes ready while the vehicle flies (its LMI design was solved in a
worker process, the fallback law flew meanwhile), switching outright would step the surge
force and yaw moment from the old law's demand to the new law's, whose integrators start at
zero. Here both laws run on every step during the transfer and the demand is

    tau = (1 - w) tau_old + w tau_new,   w = min(1, t / transfer_s)

so at the switch (t = 0) the demand is exactly the old law's, and after ``transfer_s`` the
new law's alone (the old one is then dropped). The new law is reset at the switch, so it
starts from the current state, as after any start.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["FadeTransfer"]


class FadeTransfer:
    """A :class:`uvpilot.control.tracking.TrackingController` fading from ``old`` to ``new``.

    Parameters
    ----------
    old, new:
        Tracking controllers (``reset()``, ``step(dt_s, nav, ref) -> (tau_u, tau_r, diag)``);
        ``old`` is the one flying now, ``new`` is reset here.
    transfer_s:
        Fade time, > 0.

    The diagnostics are the new law's (the old law's keys dropped, so the new law's estimates
    are what the fault telemetry reads from the switch on) plus ``law_fade``, w above.
    """

    def __init__(self, old: Any, new: Any, transfer_s: float) -> None:
        if not (math.isfinite(transfer_s) and transfer_s > 0):
            raise ValueError(f"transfer_s must be a finite number > 0, got {transfer_s!r}")
        self._old: Any | None = old
        self.new = new
        self.transfer_s = float(transfer_s)
        self._elapsed_s = 0.0
        new.reset()

    @property
    def weight(self) -> float:
        """w: the new law's share of the demand now, 0 at the switch, 1 after ``transfer_s``."""
        return min(1.0, self._elapsed_s / self.transfer_s)

    @property
    def done(self) -> bool:
        return self._old is None

    def __getattr__(self, name: str) -> Any:
        # the pipeline retunes the laws it finds (heading, speed): the new law's
        return getattr(self.__dict__["new"], name)

    def reset(self) -> None:
        """A fresh start (after a gap or a coast): nothing to fade from, the new law alone."""
        self._old = None
        self.new.reset()

    def step(self, dt_s: float, nav: Any, ref: Any) -> tuple[float, float, dict[str, float]]:
        tau_u_new, tau_r_new, diag = self.new.step(dt_s, nav, ref)
        if self._old is None:
            return tau_u_new, tau_r_new, {**diag, "law_fade": 1.0}
        w = self.weight
        tau_u_old, tau_r_old, _ = self._old.step(dt_s, nav, ref)
        self._elapsed_s += dt_s
        if self._elapsed_s >= self.transfer_s:
            self._old = None  # this step still blends at w; from the next, the new law alone
        return ((1.0 - w) * tau_u_old + w * tau_u_new, (1.0 - w) * tau_r_old + w * tau_r_new,
                {**diag, "law_fade": w})
