"""The plot of a fixed-wing run: the track over the waypoints, the course, the bank and the surfaces."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from uvpilot.models.fixedwing import SURFACE_NAMES

__all__ = ["plot_fixedwing_run"]


def plot_fixedwing_run(trace: Any, out_png: str | Path, *, waypoints_ne: np.ndarray | None = None,
                       title: str = "") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = trace.column("t_s")
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    ax = axes[0][0]
    ax.plot(trace.column("east_m") / 1000.0, trace.column("north_m") / 1000.0, "b", lw=1, label="track")
    if waypoints_ne is not None:
        ax.plot(waypoints_ne[:, 1] / 1000.0, waypoints_ne[:, 0] / 1000.0, "ko--", lw=0.8, label="waypoints")
    ax.set(xlabel="east, km", ylabel="north, km", aspect="equal", title=title)
    ax.legend()
    ax = axes[0][1]
    ax.plot(t, np.degrees(np.unwrap(trace.column("course_rad"))), "b", lw=1, label="course")
    ax.plot(t, np.degrees(np.unwrap(trace.column("course_cmd_rad"))), "r--", lw=1, label="command")
    ax.set(xlabel="t, s", ylabel="deg")
    ax.legend()
    ax = axes[1][0]
    ax.plot(t, np.degrees(trace.column("phi_rad")), "b", lw=1, label="bank")
    ax.plot(t, np.degrees(trace.column("beta_rad")), "g", lw=1, label="sideslip")
    ax.set(xlabel="t, s", ylabel="deg")
    ax.legend()
    ax = axes[1][1]
    for n in SURFACE_NAMES:
        ax.plot(t, np.degrees(trace.column(f"{n}_rad")), lw=1, label=n)
    ax.set(xlabel="t, s", ylabel="deflection about trim, deg")
    ax.legend()
    fig.tight_layout()
    out = Path(out_png)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
