"""Thesis 5.3.1: three fixed-wing UAVs in a leader-follower formation, flown with each inner law.

A scenario file names a shipped fleet (``thesis/formation-s1`` ...): the leader flies 5.3.1's
v_L* and omega_L* (``leader_motion``), Follower-1 and Follower-2 keep their places behind it
with the PI law (240') and the impedance avoidance (242)-(245), and the fleet's world holds
the moving obstacle (274) or the faults and noise of scenarios 2 and 3. Every member's inner
law is replaced by each controller in turn (``fw-mrac``, ``fw-mrac-classic``, ``fw-lqr``) and
the run (:func:`uvpilot.sitl.world.run_fleet`) is reduced to what the thesis reads Figs.
5.5-5.12 for: whether every UAV stays controlled, the closest approach of the scenario's
``focus`` follower to the obstacle and when, its forward and lateral formation errors around
that encounter and at the end, the smallest separation between UAVs and the peak surface
deflection. With an obstacle the same fleet is flown again without it, and the errors in the
same window are reported beside: what the formation's own motion gives there (the followers
start at their places at the leader's speed while the leader is already turning, and need 9 %
more and 8 % less speed than it), so that the avoidance's part can be read.

Geometry (docs/thesis-deviations.md, "Formation of fixed-wing UAVs"): the thesis flies
10 m/s with 100 m spacings on a model trimmed at 139 m/s, so the fleets scale every length
and speed by ``scale`` = 13.9 and keep every time and angle: the leader flies 139 m/s and
0.5 deg/s, the places are 1390 m, the obstacle (274) starts at (28773, 5115) m and moves at
(-278, -69.5) m/s. Distances are reported in the thesis's metres (ours / scale) beside ours.
:func:`ideal_closest_approach` gives the encounter the thesis's geometry implies when every
follower holds its place exactly (no avoidance): the time the thesis's "about 100 s" is set
beside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from uvpilot.loading.fleet import Fleet, Obstacle, load_fleet
from uvpilot.sitl.world import FleetRun, run_fleet

if TYPE_CHECKING:
    from uvpilot.loading.scenarios import ScenarioFile

__all__ = ["CONTROLLERS", "THESIS_KEYS", "FormationCase", "FormationResult", "ideal_closest_approach",
           "with_law", "fly_formation_case", "report_rows"]

CONTROLLERS = ("fw-mrac", "fw-mrac-classic", "fw-lqr")
THESIS_KEYS = ("controlled", "closest_approach_s", "obstacle_clearance_m", "max_forward_error_m",
               "max_lateral_error_m", "final_error_m", "uav_separation_m", "peak_surface_deg")
_SURFACES = ("elevator", "aileron", "rudder")


@dataclass(frozen=True)
class FormationCase:
    """A scenario file's params: the fleet's length scale against the thesis's, the follower it is about,
    and the window the errors of the event are read in: ``window_s`` either side of ``event_s`` (None:
    of the focus's closest approach to the obstacle)."""

    scale: float = 13.9
    focus: str = "f1"
    window_s: float = 30.0
    event_s: float | None = None


@dataclass(frozen=True)
class FormationResult:
    """One law's run, in our metres (divide by the case's scale for the thesis's)."""

    law: str
    controlled: bool
    failure: str
    closest_approach_s: float
    obstacle_clearance_m: float
    encounter_forward_error_m: float
    encounter_lateral_error_m: float
    final_error_m: float
    uav_separation_m: float
    peak_surface_deg: float


def ideal_closest_approach(fleet: Fleet, member: str, dt_s: float = 0.01) -> tuple[float, float]:
    """(time s, centre distance m) of ``member``'s closest approach to the fleet's first obstacle if the
    leader flew its ``leader_motion`` from its start and ``member`` sat exactly at its place (231')."""
    spec = fleet.formation
    if spec is None or spec.leader_motion is None or not fleet.obstacles:
        raise ValueError("needs a leader-follower formation with leader_motion and an obstacle")
    place = spec.place(member)
    if place is None:
        raise ValueError(f"{member!r} has no place in the formation")
    lead = next(m for m in fleet.members if m.name == spec.leader).mission
    assert lead.sim is not None
    x0, y0, psi0 = lead.sim.start.north_m, lead.sim.start.east_m, lead.sim.start.heading_rad
    v, w = spec.leader_motion
    t = np.arange(0.0, fleet.duration_s + dt_s / 2, dt_s)
    psi = psi0 + w * t
    if abs(w) > 1e-12:  # the leader's arc (229), then the place forward and right of it
        xl = x0 + v / w * (np.sin(psi) - math.sin(psi0))
        yl = y0 + v / w * (math.cos(psi0) - np.cos(psi))
    else:
        xl, yl = x0 + v * t * math.cos(psi0), y0 + v * t * math.sin(psi0)
    x = xl + place.forward_m * np.cos(psi) - place.right_m * np.sin(psi)
    y = yl + place.forward_m * np.sin(psi) + place.right_m * np.cos(psi)
    o = fleet.obstacles[0]
    d = np.hypot(x - (o.north_m + o.north_mps * t), y - (o.east_m + o.east_mps * t))
    k = int(np.argmin(d))
    return float(t[k]), float(d[k])


def with_law(fleet: Fleet, law: str) -> Fleet:
    """``fleet`` with every member's inner law replaced by ``law``."""
    members = tuple(replace(m, mission=replace(m.mission, kind_settings=replace(m.mission.kind_settings, law=law)))
                    for m in fleet.members)
    return replace(fleet, members=members)


def _closest(trace: Any, obstacle: Obstacle) -> tuple[float, float]:
    """(time s, clearance m) of a trace's closest approach to ``obstacle`` (centre distance less its radius)."""
    t = trace.column("t_s")
    d = np.hypot(trace.column("north_m") - (obstacle.north_m + obstacle.north_mps * t),
                 trace.column("east_m") - (obstacle.east_m + obstacle.east_mps * t)) - obstacle.radius_m
    k = int(np.argmin(d))
    return float(t[k]), float(d[k])


def _reduce(run: FleetRun, fleet: Fleet, case: FormationCase, law: str,
            centre_s: float | None = None) -> FormationResult:
    """The figures of one run; errors within ``window_s`` of ``centre_s`` (None: the case's event, or the
    focus's closest approach to the obstacle)."""
    crashed = [(n, r.summary) for n, r in run.runs.items() if r.summary.crashed]
    failure = "; ".join(f"{n}: {s.failure}" for n, s in crashed)
    t_ca, clearance = _closest(run.runs[case.focus].trace, fleet.obstacles[0]) if fleet.obstacles else (math.nan,
                                                                                                        math.nan)
    rec = run.formation[case.focus]
    te = np.array(rec.t_s)
    ef, el = np.array(rec.errors_m["e_f_m"]), np.array(rec.errors_m["e_l_m"])
    if centre_s is None:
        centre_s = t_ca if case.event_s is None else case.event_s
    window = (np.abs(te - centre_s) <= case.window_s) & np.isfinite(ef)

    def peak(x: np.ndarray) -> float:
        return float(np.max(np.abs(x[window]))) if window.any() else math.nan

    ok = np.isfinite(ef) & np.isfinite(el)
    final = float(math.hypot(ef[ok][-1], el[ok][-1])) if ok.any() and not rec.status[-1] == "lost" else math.nan
    if run.runs[case.focus].summary.crashed:
        final = math.nan
    surfaces = [np.max(np.abs(np.degrees(r.trace.column(f"{s}_rad")))) for r in run.runs.values() for s in _SURFACES]
    return FormationResult(law=law, controlled=not crashed, failure=failure, closest_approach_s=t_ca,
                           obstacle_clearance_m=clearance, encounter_forward_error_m=peak(ef),
                           encounter_lateral_error_m=peak(el), final_error_m=final,
                           uav_separation_m=run.vehicles.distance_m if run.vehicles is not None else math.nan,
                           peak_surface_deg=float(max(surfaces)))


def fly_formation_case(fleet_path: str | Path, law: str, case: FormationCase = FormationCase()) -> FormationResult:
    """Fly the fleet at ``fleet_path`` with every inner law ``law`` and reduce the run (module docstring)."""
    fleet = load_fleet(fleet_path)
    return _reduce(run_fleet(with_law(fleet, law)), fleet, case, law)


def report_rows(scenarios: Sequence[ScenarioFile]) -> list[dict[str, Any]]:
    """One row per figure and law: {section, scenario, metric, controller, thesis, ours[, note]}."""
    rows: list[dict[str, Any]] = []
    for f in scenarios:
        case: FormationCase = f.params
        assert f.mission is not None
        fleet = load_fleet(f.mission)
        k = case.scale

        def claim(metric: str, law: str) -> Any:
            c = f.thesis.get(metric, "not stated")
            return c.get(law, "not stated") if isinstance(c, dict) else c

        for law in f.controllers:
            r = _reduce(run_fleet(with_law(fleet, law)), fleet, case, law)
            clear = None
            if fleet.obstacles:  # the same window of the same fleet without the obstacle
                alone = replace(fleet, obstacles=())
                alone_run = run_fleet(with_law(alone, law))
                clear = _reduce(alone_run, alone, case, law, centre_s=r.closest_approach_s)
                _, passing_m = _closest(alone_run.runs[case.focus].trace, fleet.obstacles[0])

            def row(metric: str, key: str, ours: object, note: str = "") -> None:
                rows.append({"section": "5.3", "scenario": f.row_label, "metric": metric, "controller": law,
                             "thesis": claim(key, law),
                             "ours": round(ours, 3) if isinstance(ours, float) else ours,
                             "claim": f.checkable(key, law), **({"note": note} if note else {})})

            row("every UAV stays controlled", "controlled", "yes" if r.controlled else "no",
                "" if r.controlled else f"{r.failure} (docs/thesis-deviations.md, items 98 and 103)")
            if fleet.obstacles:
                t_ideal, d_ideal = ideal_closest_approach(fleet, case.focus)
                row(f"closest approach of {case.focus} to the obstacle, s", "closest_approach_s", r.closest_approach_s,
                    f"the thesis's geometry with {case.focus} held at its place meets the obstacle at "
                    f"{t_ideal:.1f} s, {d_ideal / k:.1f} m (thesis metres) from its centre")
                row(f"clearance of {case.focus} from the obstacle, thesis m (ours / {k:g})", "obstacle_clearance_m",
                    r.obstacle_clearance_m / k, f"{passing_m / k:.3f} thesis m flown without avoidance (the "
                                                "obstacle removed from the world, its path measured against)")
            where = "the encounter" if case.event_s is None else f"{case.event_s:g} s"
            for axis, key, ours, base in (
                    ("forward", "max_forward_error_m", r.encounter_forward_error_m,
                     None if clear is None else clear.encounter_forward_error_m),
                    ("lateral", "max_lateral_error_m", r.encounter_lateral_error_m,
                     None if clear is None else clear.encounter_lateral_error_m)):
                row(f"max {axis} error of {case.focus}, thesis m, within {case.window_s:g} s of {where}", key,
                    ours / k, "" if base is None else f"{base / k:.3f} thesis m in the same window without the "
                                                       "obstacle (the formation's own transient)")
            row(f"formation error of {case.focus} at the end, thesis m", "final_error_m",
                r.final_error_m / k if math.isfinite(r.final_error_m) else "lost")
            row("smallest separation between UAVs, thesis m", "uav_separation_m", r.uav_separation_m / k)
            row("peak surface deflection of any UAV, deg", "peak_surface_deg", r.peak_surface_deg)
    return rows
