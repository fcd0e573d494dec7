"""The fault decisions on the quadrotor's per-motor estimates, compiled:
:class:`uvpilot.fdd.fault_decision.FaultDecider` on four channels.

Parameters ``dp`` (``D_*``, then the channels' nominal values and full scales), state ``ds``: per channel
whether a fault is detected, how long the changing condition has held, the last deviation, then the
isolated channel (-1: none). :func:`decider_arrays` packs a decider; :func:`decider_update` writes the
state back into it.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.fdd.fault_decision import DeciderState, FaultDecider
from uvpilot.kernels.jit import njit

__all__ = ["decider_arrays", "decider_update", "decide"]

D_DETECT, D_CLEAR, D_HOLD = range(3)
N_CHANNELS = 4


def decider_arrays(decider: FaultDecider) -> tuple[np.ndarray, np.ndarray]:
    """``dp`` and ``ds`` of a four-channel decider in its present state."""
    if len(decider.channels) != N_CHANNELS:
        raise ValueError(f"expected {N_CHANNELS} channels, got {len(decider.channels)}")
    p = decider.params
    dp = np.array([p.detect_fraction, p.clear_fraction, p.hold_s, *(c.nominal for c in decider.channels),
                   *(c.full_scale for c in decider.channels)])
    st = decider.state()
    ds = np.array([*(1.0 if d else 0.0 for d in st.detected), *st.held_s, *st.deviation,
                   -1.0 if st.isolated is None else float(st.isolated)])
    return dp, ds


def decider_update(decider: FaultDecider, ds: np.ndarray) -> None:
    """Put the kernel's state ``ds`` back into ``decider``."""
    n = N_CHANNELS
    iso = int(ds[3 * n])
    decider.restore(DeciderState(tuple(bool(v) for v in ds[0:n]), tuple(float(v) for v in ds[n:2 * n]),
                                 tuple(float(v) for v in ds[2 * n:3 * n]), None if iso < 0 else iso))


@njit(cache=True)
def decide(dp: np.ndarray, ds: np.ndarray, dt_s: float, estimates: np.ndarray) -> None:
    """``FaultDecider.step``: detection with hysteresis and a hold time per channel, then isolation of the
    largest detected deviation (the first of equals), kept unless another exceeds it by the clear fraction."""
    n = N_CHANNELS
    for i in range(n):
        f = estimates[i]
        if math.isnan(f):
            ds[n + i] = 0.0
            continue
        d = abs(f - dp[3 + i]) / dp[3 + n + i]
        ds[2 * n + i] = d
        detected = ds[i] != 0.0
        changing = d < dp[D_CLEAR] if detected else d > dp[D_DETECT]
        ds[n + i] = ds[n + i] + dt_s if changing else 0.0
        if changing and ds[n + i] >= dp[D_HOLD] - 1e-9:
            ds[i] = 0.0 if detected else 1.0
            ds[n + i] = 0.0
    best = -1
    for i in range(n):
        if ds[i] != 0.0 and (best < 0 or ds[2 * n + i] > ds[2 * n + best]):
            best = i
    kept = int(ds[3 * n])
    if best >= 0 and kept >= 0 and ds[kept] != 0.0 and ds[2 * n + best] - ds[2 * n + kept] <= dp[D_CLEAR]:
        best = kept
    ds[3 * n] = best
