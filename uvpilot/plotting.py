"""Plots of a run like the thesis's figures 3.5-3.8: track vs path, cross-track error,
heading and steering, sideslip estimate. Uses matplotlib's Agg backend (no display)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from uvpilot.sitl.trace import Trace

if TYPE_CHECKING:
    from uvpilot.mission import Mission

__all__ = ["plot_run", "plot_mission_run", "plot_quad_run", "sample_path"]


def _plot_track(ax: Any, trace: Trace, title: str) -> None:
    """The run's track on ``ax`` over what is drawn already, east right and north up at equal scale."""
    ax.plot(trace.column("east_m"), trace.column("north_m"), "b", lw=1.2, label="track")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title)


def _save_figure(fig: Any, out_png: str | Path, title: str) -> Path:
    """Title, lay out and write ``fig`` to ``out_png`` (its folder made if missing), then close it."""
    import matplotlib.pyplot as plt

    if title:
        fig.suptitle(title)
    fig.tight_layout()
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_run(trace: Trace, out_png: str | Path, *, path_ne: np.ndarray | None = None,
             waypoints_ne: np.ndarray | None = None, title: str = "") -> Path:
    if "course_cmd_rad" in trace.names:  # a fixed-wing's table
        from uvpilot.vehicles.fixedwing.plot import plot_fixedwing_run

        return plot_fixedwing_run(trace, out_png, waypoints_ne=waypoints_ne, title=title)
    if trace.has_altitude:
        return plot_quad_run(trace, out_png, title=title)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = trace.column("t_s")
    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5))
    ax = axes[0, 0]
    if path_ne is not None:
        ax.plot(path_ne[:, 1], path_ne[:, 0], "k--", lw=1, label="desired path")
    if waypoints_ne is not None:
        ax.plot(waypoints_ne[:, 1], waypoints_ne[:, 0], "ko", ms=4, label="waypoints")
    _plot_track(ax, trace, "path following (cf. Fig. 3.5)")

    ax = axes[0, 1]
    ax.plot(t, trace.column("xtrack_m"), "b", lw=1)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("cross-track error [m]")
    ax.set_title("cross-track error (15) (cf. Fig. 3.6)")

    ax = axes[1, 0]
    ax.plot(t, np.degrees(np.unwrap(trace.column("psi_rad"))), "b", lw=1, label="heading")
    psi_d = trace.column("psi_d_rad")
    ok = np.isfinite(psi_d)
    if ok.any():
        ax.plot(t[ok], np.degrees(np.unwrap(psi_d[ok])), "r--", lw=1, label="heading command")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("heading [deg]")
    ax2 = ax.twinx()
    ax2.plot(t, trace.column("steering_cmd"), "g", lw=0.6, alpha=0.6, label="steering demand")
    ax2.set_ylabel("steering demand [-1, 1]")
    ax2.set_ylim(-1.1, 1.1)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("heading and steering (cf. Fig. 3.7)")

    ax = axes[1, 1]
    ax.plot(t, np.degrees(trace.column("beta_hat_rad")), "r", lw=1, label="sideslip estimate")
    crab = trace.column("crab_rad")
    if np.isfinite(crab).any():
        ax.plot(t, np.degrees(crab), "b", lw=0.6, alpha=0.7, label="true crab angle")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("angle [deg]")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("sideslip estimate (cf. Fig. 3.8)")

    return _save_figure(fig, out_png, title)


def sample_path(kind: str, waypoints_ne: np.ndarray, start_ne: tuple[float, float] | None,
                per_piece: int = 40) -> np.ndarray:
    """Points along the path the follower flies: start -> waypoints, as ``PathFollower.reset`` builds it."""
    from uvpilot.guidance.path import make_path

    pts = np.asarray(waypoints_ne, dtype=float).reshape(-1, 2)
    if start_ne is not None and np.linalg.norm(pts[0] - np.asarray(start_ne)) > 1e-6:
        pts = np.vstack([np.asarray(start_ne, dtype=float), pts])  # once, at set-up
    if len(pts) < 2:
        return pts
    path = make_path(kind, pts)
    rhos = np.linspace(0.0, 1.0, per_piece)
    return np.array([path.point(k, r) for k in range(path.n_pieces) for r in rhos])


def plot_quad_run(trace: Trace, out_png: str | Path, *, points_neu: np.ndarray | None = None,
                  title: str = "") -> Path:
    """A quadrotor run: track (north/east), altitude and its reference, track errors, motor PWM."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = trace.column("t_s")
    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5))
    ax = axes[0, 0]
    ax.plot(trace.column("east_ref_m"), trace.column("north_ref_m"), "k--", lw=1, label="reference (carrot)")
    if points_neu is not None:
        ax.plot(points_neu[:, 1], points_neu[:, 0], "ko", ms=4, label="points")
    _plot_track(ax, trace, "track")

    ax = axes[0, 1]
    ax.plot(t, trace.column("up_m"), "b", lw=1.2, label="altitude")
    ax.plot(t, trace.column("up_ref_m"), "r--", lw=1, label="reference")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("altitude [m]")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("altitude")

    ax = axes[1, 0]
    ax.plot(t, trace.column("xtrack_m"), "b", lw=1, label="cross-track")
    ax.plot(t, trace.column("alt_error_m"), "r", lw=1, label="altitude error")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("error [m]")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("track errors")

    ax = axes[1, 1]
    for name in ("front", "rear", "left", "right"):
        ax.plot(t, trace.column(f"pwm_{name}"), lw=0.8, label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("PWM")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("motor PWM")

    return _save_figure(fig, out_png, title)


def plot_mission_run(trace: Trace, mission: Mission, out_png: str | Path) -> Path:
    """Plot a run of ``mission`` with its planned path drawn under the track (as its vehicle kind draws it)."""
    return mission.kind.plot_run(trace, mission, out_png)


def plot_fleet_run(run: Any, fleet: Any, out_png: str | Path) -> Path:
    """Left: every vehicle's track with its waypoints, the obstacles' paths, and the closest approaches
    marked where they happened. Right: the separations over time (every pair of vehicles, or the
    smallest for more than six, and each vehicle's clearance from the nearest obstacle); cf. Figs. 5.5-5.6."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax_d) = plt.subplots(1, 2, figsize=(15, 7), gridspec_kw={"width_ratios": [1.15, 1]})
    colours = {}
    for m in fleet.members:
        tr = run.runs[m.name].trace
        label = m.name if m.system_id is None else f"{m.name} (system {m.system_id})"
        line, = ax.plot(tr.column("east_m"), tr.column("north_m"), lw=1.2, label=label)
        colours[m.name] = line.get_color()
        if fleet.formation is not None and fleet.formation.place(m.name) is not None:
            continue  # a formation member flies its place, not its waypoints
        if fleet.formation is not None and fleet.formation.leader_motion is not None and m.name == fleet.formation.leader:
            continue  # a leader given a motion flies it, not its waypoints
        wps = m.mission.waypoints_ne()
        ax.plot(wps[:, 1], wps[:, 0], "o", ms=3, color=line.get_color())
    t_end = run.sim_time_s
    for o in fleet.obstacles:
        (n0, e0), (n1, e1) = o.position_ne_m(0.0), o.position_ne_m(t_end)
        ax.add_patch(plt.Circle((e1, n1), o.radius_m, color="0.4", alpha=0.5))
        if (n0, e0) != (n1, e1):
            ax.plot([e0, e1], [n0, n1], ":", color="0.4", lw=1)
        ax.annotate(o.name, (e1, n1), fontsize=8, ha="center", va="bottom")
    notes = []
    if run.vehicles is not None:
        s = run.vehicles
        notes.append(f"closest vehicles: {s.between[0]}-{s.between[1]} {s.distance_m:.1f} m at {s.t_s:.0f} s")
    if run.obstacle is not None:
        s = run.obstacle
        notes.append(f"closest obstacle: {s.between[0]}-{s.between[1]} {s.distance_m:.1f} m at {s.t_s:.0f} s")
        who, what = s.between
        o = next(x for x in fleet.obstacles if x.name == what)
        tr = run.runs[who].trace
        k = int(np.argmin(np.abs(tr.column("t_s") - s.t_s)))
        n_o, e_o = o.position_ne_m(s.t_s)
        ax.plot([tr.column("east_m")[k], e_o], [tr.column("north_m")[k], n_o], "-", color="k", lw=0.8)
        ax.plot([e_o], [n_o], "x", color="k", ms=7)
        ax.annotate(f"{what} at {s.t_s:.0f} s", (e_o, n_o), fontsize=8, ha="left", va="top")
    # the view is the vehicles' (an obstacle's path may run far beyond it)
    e_all = np.concatenate([run.runs[m.name].trace.column("east_m") for m in fleet.members])
    n_all = np.concatenate([run.runs[m.name].trace.column("north_m") for m in fleet.members])
    pad = 0.1 * max(np.ptp(e_all), np.ptp(n_all), 1.0)
    ax.set_xlim(e_all.min() - pad, e_all.max() + pad)
    ax.set_ylim(n_all.min() - pad, n_all.max() + pad)
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("; ".join(notes), fontsize=9)
    _plot_separations(ax_d, run, fleet, colours)
    return _save_figure(fig, out_png, f"{Path(fleet.source).name}: {fleet.name}")


def _plot_separations(ax: Any, run: Any, fleet: Any, colours: dict[str, str]) -> None:
    """Separations over time: vehicle pairs (the smallest only for more than six vehicles), obstacle clearances."""
    names = [m.name for m in fleet.members]
    t = run.runs[names[0]].trace.column("t_s")
    n = min(len(run.runs[x].trace.column("t_s")) for x in names)  # a crashed vehicle's trace may end early
    t = t[:n]
    ne = {x: np.column_stack([run.runs[x].trace.column("north_m")[:n], run.runs[x].trace.column("east_m")[:n]])
          for x in names}
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
    if pairs and len(names) <= 6:  # pairs in colours of their own (the vehicles' mark their obstacle clearances)
        palette = ("tab:purple", "tab:brown", "tab:pink", "tab:gray", "tab:olive", "tab:cyan", "k", "0.6")
        for k, (a, b) in enumerate(pairs):
            ax.plot(t, np.hypot(*(ne[a] - ne[b]).T), lw=1.1, color=palette[k % len(palette)], label=f"{a}-{b}")
    elif pairs:
        d = np.min([np.hypot(*(ne[a] - ne[b]).T) for a, b in pairs], axis=0)
        ax.plot(t, d, lw=1.1, label="closest pair of vehicles")
    for x in names if fleet.obstacles else ():
        c = np.min([np.hypot(ne[x][:, 0] - (o.north_m + o.north_mps * t), ne[x][:, 1] - (o.east_m + o.east_mps * t))
                    - o.radius_m for o in fleet.obstacles], axis=0)
        ax.plot(t, c, "--", lw=1.0, color=colours.get(x), label=f"{x} to the nearest obstacle")
    if fleet.collision_distance_m is not None:
        ax.axhline(fleet.collision_distance_m, color="r", lw=0.8, ls=":", label="collision distance")
    ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("separation [m]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=8)
