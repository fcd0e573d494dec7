"""Exact solution of the two-variable QP of (80)-(82): one input in a box, one soft bound.

The compensating QP of :mod:`uvpilot.control.disturbance_qp` is

    min_{u, s}  a u^2 + l u + mu s^2 + nu s
    s.t.        lo <= u <= hi,   s >= 0,   |c0 + c1 u| - F <= s

with a > 0, mu >= 0, nu >= 0 and F > 0. For a fixed u the best slack is
s(u) = max(0, |c0 + c1 u| - F), so the problem is the 1-D convex, piecewise-quadratic
f(u) = a u^2 + l u + mu s(u)^2 + nu s(u) on [lo, hi]. With k = |c1| and the breakpoints
p1 < p2 where |c0 + c1 u| = F, s(u) = k max(0, p1 - u, u - p2): f is a u^2 + l u on
[p1, p2] and adds mu k^2 (u - p)^2 + nu k |u - p| beyond either breakpoint p. Its
minimiser over the real line is the stationary point of the piece it falls in, or the
breakpoint between two pieces whose one-sided slopes change sign; because f is convex
in one variable, the minimiser over [lo, hi] is that point clipped to the box.

This replaces an iterative solver (OSQP, good to about 1e-8): the answer here is the
KKT point in closed form, reproducible to the last bit by a compiled twin that does the
same arithmetic in the same order. The solver choice is ours, not the thesis's (which
names none).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["SlackQpSolution", "solve_slack_qp", "BOX_STATES", "YAW_STATES"]

#: where u sits in its box, by code: free, on the lower or upper bound, or lo == hi
BOX_STATES = ("free", "at lower bound", "at upper bound", "fixed")
#: where |c0 + c1 u| sits against F, by code: inside, on it (s = 0, the bound active), beyond it (s > 0)
YAW_STATES = ("inside", "on bound", "slack")


@dataclass(frozen=True)
class SlackQpSolution:
    """The minimiser (u, s) and its active set as codes into :data:`BOX_STATES` and :data:`YAW_STATES`."""

    u: float
    slack: float
    box_code: int
    yaw_code: int

    @property
    def status(self) -> str:
        """The active set in words, e.g. ``"at upper bound, yaw rate slack"``."""
        return f"{BOX_STATES[self.box_code]}, yaw rate {YAW_STATES[self.yaw_code]}"


def solve_slack_qp(a: float, l: float, mu: float, nu: float, c0: float, c1: float, F: float, lo: float,
                   hi: float) -> SlackQpSolution:
    """The exact minimiser of the QP in the module notes.

    Parameters
    ----------
    a, l:
        Quadratic (> 0) and linear coefficients of the input's cost.
    mu, nu:
        Quadratic and linear weights of the slack (>= 0).
    c0, c1:
        The bounded quantity c0 + c1 u (the yaw rate predicted h ahead, rad/s).
    F:
        Its bound, > 0.
    lo, hi:
        The box on u, lo <= hi (the caller resolves an empty box).

    Returns
    -------
    SlackQpSolution
        u in [lo, hi] and s = max(0, |c0 + c1 u| - F) (0 when u sits on a breakpoint).

    Raises
    ------
    ValueError
        a not > 0, F not > 0, a negative weight, lo > hi, or a non-finite argument.
    """
    args = (a, l, mu, nu, c0, c1, F, lo, hi)
    if not all(math.isfinite(v) for v in args):
        raise ValueError(f"slack QP needs finite coefficients, got {args!r}")
    if not (a > 0.0 and F > 0.0 and mu >= 0.0 and nu >= 0.0):
        raise ValueError(f"slack QP needs a > 0, F > 0, mu >= 0, nu >= 0, got a={a!r}, F={F!r}, mu={mu!r}, "
                         f"nu={nu!r}")
    if lo > hi:
        raise ValueError(f"slack QP needs lo <= hi, got [{lo!r}, {hi!r}]")
    u_star = -l / (2.0 * a)  # stationary point of the middle piece (no slack)
    on_kink = False
    if c1 != 0.0:
        k = abs(c1)
        pa = (F - c0) / c1
        pb = (-F - c0) / c1
        p1 = pa if pa < pb else pb
        p2 = pb if pa < pb else pa
        w = mu * k * k
        if u_star > p2:  # slope of the middle piece < 0 at p2: the minimiser lies right of it
            u_r = (2.0 * w * p2 - l - nu * k) / (2.0 * (a + w))
            if u_r > p2:
                u_star = u_r
            else:
                u_star = p2
                on_kink = True
        elif u_star < p1:
            u_l = (2.0 * w * p1 - l + nu * k) / (2.0 * (a + w))
            if u_l < p1:
                u_star = u_l
            else:
                u_star = p1
                on_kink = True
    if lo == hi:
        u, box = lo, 3
    elif u_star <= lo:
        u, box = lo, 1
    elif u_star >= hi:
        u, box = hi, 2
    else:
        u, box = u_star, 0
    if on_kink and box == 0:
        return SlackQpSolution(u, 0.0, 0, 1)
    s = abs(c0 + c1 * u) - F
    if s > 0.0:
        return SlackQpSolution(u, s, box, 2)
    return SlackQpSolution(u, 0.0, box, 0)
