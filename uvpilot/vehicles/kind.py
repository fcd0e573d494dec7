"""What a vehicle kind supplies: the :class:`VehicleKind` protocol every kind's folder implements.

Code outside :mod:`uvpilot.vehicles` never asks which kind a vehicle is; it asks the
kind's object (found by the mission's or configuration's ``vehicle:`` name through
:func:`uvpilot.vehicles.registry.vehicle_kind`) for what it needs: its parameters, its
GNC pipeline, its simulated plant, its mode table, its failsafe defaults, its mission
routes and how to show a run. docs/architecture.md says how a kind is added.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from uvpilot.models.signals import NavState
from uvpilot.vehicles.failsafe_actions import Action, Cause
from uvpilot.vehicles.modes import ModeTable

__all__ = ["PipelineOutput", "Pipeline", "FollowingPipeline", "Plant", "VehicleKind"]

@dataclass(frozen=True)
class PipelineOutput:
    """What one pipeline step decided, for every kind: the command to send, the guidance's
    progress (None while no route is flown), whether the navigation was usable, and the
    diagnostics (estimates, saturation flags) that logs, failsafes and tests read. Each kind's
    output adds its own fields (a boat's forces, a quadrotor's PWMs and carrot)."""

    command: Any
    guidance: Any
    nav_valid: bool
    diag: dict[str, float]


class Pipeline(Protocol):
    """One GNC pipeline: navigation in, an actuator command out, every mode of every kind alike.

    ``start(route, nav)`` begins a route from the vehicle's position, ``step(nav, dt_s)``
    returns the output for the next period (its ``command``, ``guidance`` progress,
    ``nav_valid`` and ``diag``), ``stop()`` ends the route; ``active`` says whether one is flown;
    ``fault_estimates()`` is what its law estimates, for fault telemetry.
    """

    @property
    def active(self) -> bool: ...

    @property
    def route(self) -> Any: ...

    def start(self, route: Any, nav: NavState) -> None: ...

    def step(self, nav: NavState, dt_s: float) -> PipelineOutput: ...

    def stop(self) -> None: ...

    def set_speed(self, speed_mps: float) -> None: ...

    def fault_estimates(self) -> dict[str, float]:
        """The active law's fault and disturbance estimates and the detection and isolation decisions on
        them after the last step, by telemetry name (at most 10 characters, the same names at every call,
        NaN before the first step; docs/mavlink.md "Fault telemetry"); empty where the law estimates nothing."""
        ...


class FollowingPipeline(Pipeline, Protocol):
    """The pipeline of a kind that ``can_follow``: it also flies a formation's speed and turn-rate references."""

    def start_follow(self, nav: NavState) -> None: ...

    def follow(self, nav: NavState, dt_s: float, speed_mps: float, turn_rate_rad_s: float) -> PipelineOutput: ...


class Plant(Protocol):
    """A simulated vehicle: truth, the navigation an autopilot reports, one period per step."""

    dt_s: float
    dt_ms: int
    t_s: float

    def nav(self) -> NavState: ...

    def truth(self) -> Any: ...

    def step(self, command: Any) -> Any: ...


class VehicleKind(Protocol):
    """One kind of vehicle (usv, quadrotor, ...), as the rest of uvpilot sees it.

    Attributes
    ----------
    name:
        The ``vehicle:`` value of missions and configurations.
    mav_type:
        The HEARTBEAT's MAV_TYPE for this vehicle.
    modes:
        Its modes and their ArduPilot numbers (its firmware's table).
    failsafe_defaults:
        The action for each cause when the configuration names none.
    can_land:
        Whether LAND is an action and a mode of this vehicle.
    hovers_in_hold:
        Whether HOLD is flown (a hover) rather than thrust off (a boat drifts to a stop).
    has_altitude:
        Whether its waypoints carry an altitude (MAVLink items in altitude frames).
    default_rate_hz:
        The GNC loop rate a configuration gets when it names none.
    can_follow:
        Whether it can fly a formation: its pipeline then has ``start_follow(nav)`` and
        ``follow(nav, dt_s, speed_mps, turn_rate_rad_s)`` and the kind ``follow_limits``.
    param_groups:
        The groups of :data:`uvpilot.param_table.GROUPS` its running vehicle's MAVLink
        parameters come from (beside WP_SPEED and the failsafes every kind has); ``retune``
        hands their new values to its pipeline.
    """

    name: str
    mav_type: int
    modes: ModeTable
    failsafe_defaults: Mapping[Cause, Action]
    can_land: bool
    hovers_in_hold: bool
    has_altitude: bool
    default_rate_hz: float
    can_follow: bool
    param_groups: tuple[str, ...]  # the groups of uvpilot.param_table.GROUPS its running vehicle has

    def failsafe_action(self, action: Action, on_ground: bool) -> Action:
        """What the vehicle does for the selected ``action`` where it is (in the air or on the ground)."""
        ...

    def read_mission(self, root: Any, source: str, base_dir: Path | None) -> Any:
        """The kind's part of a mission file: ``root`` is the mission's YAML section (keys checked)."""
        ...

    def read_config(self, root: Any, source: str, base: Path | None) -> Any:
        """The kind's part of a service configuration (its parameters, guidance and control)."""
        ...

    def load_params(self, name_or_path: str) -> Any:
        """The vehicle's physical parameters (vessel file, airframe file) by catalogue name or path."""
        ...

    def params_name(self, settings: Any) -> str:
        """Which parameter file a mission or a configuration names (its ``vessel`` or ``airframe``)."""
        ...

    def pipeline(self, params: Any, settings: Any, cache_dir: str | Path | None = None) -> Pipeline:
        """The GNC pipeline for ``params`` flown as ``settings`` (a mission or a configuration) say."""
        ...

    def pipeline_awaiting_design(self, params: Any, settings: Any) -> tuple[Pipeline, str] | None:
        """For a start whose design is not cached: ``settings``' pipeline flying the kind's simple law
        (which designs nothing) until :meth:`adopt_design`, and that law's name. None: the kind has no
        such law for ``settings`` (the start then solves the design before it flies)."""
        ...

    def adopt_design(self, pipeline: Any, params: Any, settings: Any) -> str:
        """Hand a pipeline of :meth:`pipeline_awaiting_design` to the designed law (its design now
        cached) from the next step, starting it at the present state; the law's name."""
        ...

    def plant(self, params: Any, sim: Any) -> Plant:
        """The simulated vehicle of a mission's ``sim:`` world."""
        ...

    def with_guidance(self, mission: Any, guidance: Any | None, law: str | None) -> Any:
        """``mission`` with its guidance (or only its guidance law) replaced; an error where it has none."""
        ...

    def mission_route(self, mission: Any) -> Any:
        """The route a mission flies (what :meth:`Pipeline.start` takes)."""
        ...

    def items_route(self, items: Sequence[Any], origin_lat_deg: float, origin_lon_deg: float,
                    default_speed_mps: float, *, home_ne: tuple[float, float], first_seq: int,
                    home_item: bool) -> Any:
        """The route of uploaded MAVLink mission items, flown from ``first_seq`` (item 0 home if ``home_item``)."""
        ...

    def accept_item(self) -> Callable[[Any], int] | None:
        """The per-item check of a mission upload (None: the boat's default check)."""
        ...

    def max_speed_mps(self, params: Any, settings: Any) -> float:
        """The fastest speed a guided target may ask for."""
        ...

    def speed_band_mps(self, params: Any, settings: Any) -> tuple[float, float]:
        """The speeds a route may be flown at, (slowest, fastest), m/s: what WP_SPEED accepts
        (a boat's and a quadrotor's slowest is 0, exclusive; a fixed-wing's its stall margin, inclusive)."""
        ...

    def retune(self, pipeline: Pipeline, settings: Any) -> None:
        """Hand the running ``pipeline`` the numbers of ``settings`` (its laws keep their states)."""
        ...

    def follow_limits(self, params: Any, settings: Any) -> Any:
        """A formation's limits for this vehicle (:class:`uvpilot.formation.member.VehicleLimits`);
        only for a kind that ``can_follow``."""
        ...

    def actuator_failed(self, params: Any, out: Any, failsafe: Any) -> bool:
        """Whether the last pipeline output's own fault estimates say an actuator is beyond compensation."""
        ...

    def trace_columns(self) -> tuple[tuple[str, str], ...]:
        """The columns of this vehicle's GNC trace (CSV log)."""
        ...

    def trace_row(self, plant: Plant, out: Any) -> dict[str, float]:
        """One trace row from the plant's truth and the pipeline's decision for that step."""
        ...

    def crashed(self, plant: Plant) -> bool:
        """Whether the simulated vehicle has crashed (a boat never does)."""
        ...

    def summarise(self, trace: Any, plant: Plant, *, completed: bool, reached: int, total: int,
                  wall_time_s: float) -> Any:
        """The run's figures (the ``--json`` fields)."""
        ...

    def describe_run(self, source: str, summary: Any) -> str:
        """The one line ``uvpilot sim`` prints for a run."""
        ...

    def describe_mission(self, source: str, mission: Any) -> str:
        """The line ``uvpilot mission validate`` prints for a valid mission."""
        ...

    def plot_run(self, trace: Any, mission: Any, out_png: str | Path) -> Path:
        """Plot a run of ``mission``: track, errors, commands."""
        ...
