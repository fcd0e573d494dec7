"""The three path-following scenarios of thesis section 3.2.5, as a pure runner.

The plant is the nonlinear USV of :mod:`uvpilot.models.usv` with the ``thesis-3.2``
vessel (Table 3.2) and its rudder actuator (42)-(44), a = b = 1/s, +-35 deg,
+-20 deg/s. The path is the straight line east = 2 m heading north (the thesis's
y = 2 m, x from 0 to 20 m); the vessel starts at north 1.6 m, east 1 m, heading
90 deg, at the surge speed of 0.1 m/s, which a feedback-linearising surge loop holds.
The lateral disturbance is a sway acceleration a(t): it enters as the sway force
tau_vE = m22 a(t) (body axes).

A scenario file with ``model: design`` flies the thesis's own design model instead: (40)-(41)
as printed in its cross-track row, ``e' = u0 psi_e`` (the sway drift dropped), linear, at the
constant surge speed u0, with the same rudder actuator and the same sway disturbance (the
force m22 a(t)); the five controllers are then designed on that model too, as in the thesis.
This is the only plant on which Tables 3.4/3.5 can be checked at the thesis's amplitudes.

The scenarios are :class:`SfScenario` parameter sets read from the scenario files
``uvpilot/shipped/scenarios/3.2-scenario*.yaml`` (:mod:`uvpilot.loading.scenarios`), not
mission files: the mission schema has no time-windowed sway disturbance and no controller choice.

Metrics follow Tables 3.4/3.5 and are taken while the disturbance acts (from its
onset to its end or to the end of the run), because before it the start's 1 m offset
and 90 deg heading error would dominate every maximum:

- max |e| (m), max |psi_e| (deg), max |r| (deg/s);
- the extreme rudder command u_c (deg, signed, as the thesis prints -30.5 deg) and
  max |b u_c - a theta| (deg/s), the rudder rate the command demands by (43): the
  actuator itself cannot exceed its limits, the command can.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.sf_model import build_sf_model, discretise_sf_model, linear_range_disturbance_mps2
from uvpilot.control.sf_controllers import SF_CONTROLLERS, SfControllerParams, SfDesign, design_sf, make_sf_controller
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.experiments.harness import ScenarioResult, fly, result_as
from uvpilot.models.actuator import Actuator
from uvpilot.models.usv import UsvModel
from uvpilot.models.vessel import VesselParams

if TYPE_CHECKING:  # the loader builds this module's SfScenario; importing it here would be a cycle
    from uvpilot.loading.scenarios import ScenarioFile

__all__ = [
    "SfScenario",
    "THESIS_KEYS",
    "PLANT_MODELS",
    "holding_rudder_deg",
    "linear_range_scale",
    "scaled",
    "SfTrace",
    "SfMetrics",
    "run_sf_scenario",
    "sf_metrics",
    "report_rows",
]


@dataclass(frozen=True)
class SfScenario:
    """One scenario of 3.2.5.1.

    Attributes
    ----------
    name:
        The scenario file's name (``3.2-scenario1`` .. ``3.2-scenario3``).
    kind:
        ``step`` (a constant ``amplitude_mps2`` on [start_s, end_s)) or ``sine``
        (``amplitude_mps2 sin(omega t)`` from start_s on).
    """

    name: str
    kind: str
    amplitude_mps2: float
    start_s: float
    end_s: float = math.inf
    omega_rad_s: float = 0.0
    duration_s: float = 200.0
    dt_s: float = 0.02
    surge_mps: float = 0.1
    path_east_m: float = 2.0
    start_north_m: float = 1.6
    start_east_m: float = 1.0
    start_heading_deg: float = 90.0

    def __post_init__(self) -> None:
        if self.kind not in ("step", "sine"):
            raise ValueError(f"scenario kind must be 'step' or 'sine', got {self.kind!r}")
        if not (self.duration_s > 0 and 0 < self.dt_s <= 0.1 and self.surge_mps > 0 and self.end_s > self.start_s):
            raise ValueError("scenario needs duration_s > 0, 0 < dt_s <= 0.1, surge_mps > 0, end_s > start_s")

    def acceleration_mps2(self, t_s: float) -> float:
        """Sway acceleration a(t) of the disturbance."""
        if not self.start_s <= t_s < self.end_s:
            return 0.0
        if self.kind == "step":
            return self.amplitude_mps2
        return self.amplitude_mps2 * math.sin(self.omega_rad_s * t_s)


#: the plants a scenario flies: the nonlinear USV, or the thesis's design model (40)-(41)
PLANT_MODELS = ("physical", "design")


def holding_rudder_deg(vessel: VesselParams, surge_mps: float, acceleration_mps2: float) -> float:
    """Rudder angle that holds the path against a steady sway acceleration on (40) (deg).

    With r = 0 the sway row of (40) gives the drift v = m22 a / d22, and the yaw row then
    needs b2 theta = -a21 v: the rudder must carry the Munk moment (m11 - m22) u0 v.
    The cross-track row plays no part, so this holds with or without the drift in e'.
    For Table 3.2 at 0.1 m/s and a = -0.4 m/s^2 it is -81.2 deg, beyond the 35 deg rudder.
    """
    model = build_sf_model(vessel, surge_mps)
    a21, b2 = model.A[2, 3], model.B[2, 0]
    drift_mps = vessel.m22 * acceleration_mps2 / vessel.d22
    return math.degrees(-a21 * drift_mps / b2)


def linear_range_scale(vessel: VesselParams, surge_mps: float = 0.1, crab_deg: float = 15.0,
                       largest_mps2: float = 0.5) -> float:
    """Factor that brings the largest thesis disturbance into the linear range of (40).

    A steady sway acceleration a drifts the vessel at v = m22 a / d22 in body axes, and
    holding the path needs the crab angle psi_e = -atan(v / u). At the thesis's 0.5
    m/s^2 and u = 0.1 m/s that is atan(9.9) = 84 deg (and the Munk moment
    (m11 - m22) u v is 2.9 times the rudder's largest moment): no rudder keeps the
    path. The factor returned makes the crab angle of ``largest_mps2`` equal
    ``crab_deg``, where sin(psi) and psi differ by 1.2 % and the linear design model
    holds.
    """
    return linear_range_disturbance_mps2(vessel, surge_mps, crab_deg) / largest_mps2


def scaled(scenario: SfScenario, factor: float) -> SfScenario:
    """``scenario`` with its disturbance amplitude multiplied by ``factor``."""
    if not (math.isfinite(factor) and factor > 0):
        raise ValueError(f"factor must be a finite number > 0, got {factor!r}")
    return replace(scenario, amplitude_mps2=scenario.amplitude_mps2 * factor)


@dataclass(frozen=True)
class SfTrace(ScenarioResult):
    """One run on the harness, one entry per control step, sampled at the step's start
    (``k dt``): ``state`` is ``[north, east, psi, u, v, r]``, ``input`` the rudder command."""

    @property
    def e_m(self) -> np.ndarray:
        """Cross-track error east - path_east_m."""
        return self.signals["e_m"]

    @property
    def psi_e_rad(self) -> np.ndarray:
        return self.signals["psi_e_rad"]

    @property
    def r_rad_s(self) -> np.ndarray:
        return self.signals["r_rad_s"]

    @property
    def v_mps(self) -> np.ndarray:
        return self.signals["v_mps"]

    @property
    def rudder_rad(self) -> np.ndarray:
        """The rudder's actual position theta."""
        return self.signals["rudder_rad"]

    @property
    def command_rad(self) -> np.ndarray:
        return self.input

    @property
    def command_rate_rad_s(self) -> np.ndarray:
        """b u_c - a theta of (43)."""
        return self.signals["command_rate_rad_s"]

    @property
    def u_ad_rad(self) -> np.ndarray:
        return self.signals["u_ad_rad"]

    @property
    def w_hat(self) -> np.ndarray:
        return self.estimates["w_hat"]

    @property
    def disturbance_mps2(self) -> np.ndarray:
        return self.signals["disturbance_mps2"]

    @property
    def fallback(self) -> np.ndarray:
        return self.signals["fallback"]


@dataclass(frozen=True)
class SfMetrics:
    """The Table 3.4/3.5 indices over the disturbance window."""

    max_cross_track_m: float
    max_heading_error_deg: float
    max_yaw_rate_deg_s: float
    extreme_rudder_command_deg: float
    max_rudder_rate_deg_s: float
    max_rudder_position_deg: float = field(default=0.0)

    def as_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def run_sf_scenario(
    scenario: SfScenario,
    controller_name: str,
    *,
    vessel: VesselParams | None = None,
    design: SfDesign | None = None,
    params: SfControllerParams | None = None,
    measurement_nan_steps: Sequence[int] = (),
    model: str = "physical",
) -> SfTrace:
    """Simulate ``controller_name`` on ``scenario`` (on :func:`uvpilot.experiments.harness.fly`).

    Parameters
    ----------
    scenario:
        A scenario file's parameters (``load_scenario("3.2-scenario1").params``) or a variant.
    controller_name:
        A key of :data:`uvpilot.control.sf_controllers.SF_CONTROLLERS`.
    vessel, design, params:
        The vessel (``thesis-3.2`` by default) and the controller design (built from
        ``params`` when not given, on the model flown; pass one design to several runs to
        design once).
    measurement_nan_steps:
        Step indices at which the controller receives a NaN measurement (tests the
        fallback).
    model:
        ``physical`` (the nonlinear USV) or ``design`` (the thesis's design model (40)-(41),
        :class:`_SfDesignPlant`).
    """
    if controller_name not in SF_CONTROLLERS:
        raise KeyError(f"unknown controller {controller_name!r}; known: {', '.join(SF_CONTROLLERS)}")
    if model not in PLANT_MODELS:
        raise ValueError(f"model must be one of {', '.join(PLANT_MODELS)}, got {model!r}")
    vp = vessel or load_vessel("thesis-3.2")
    des = design or design_sf(vp, scenario.surge_mps, params, sway_drift=model == "physical")
    plant: _SfPlant | _SfDesignPlant
    if model == "design":
        plant = _SfDesignPlant(vp, scenario, measurement_nan_steps)
    else:
        plant = _SfPlant(vp, scenario, measurement_nan_steps)
    a, b = vp.steering.actuator.a_per_s, vp.steering.actuator.b_per_s

    def signals(d: Mapping[str, object], pl: _SfPlant | _SfDesignPlant) -> dict[str, object]:
        theta = pl.sampled["rudder_rad"]
        return {**pl.sampled, "command_rate_rad_s": b * d["command"] - a * theta,  # (43)
                "u_ad_rad": float(d["u_ad"]), "fallback": bool(d["fallback"])}  # type: ignore[arg-type]

    res = fly(plant, _SfLoop(make_sf_controller(controller_name, des)), lambda _: scenario.path_east_m,
              dt_s=scenario.dt_s, n_steps=int(round(scenario.duration_s / scenario.dt_s)), sample="before",
              estimates=lambda d: {"w_hat": np.asarray(d["w_hat"], dtype=float)}, signals=signals)
    return result_as(SfTrace, res)


class _SfHarnessPlant:
    """What both 3.2 plants share: the rudder actuator, the step count and clock, and the measurement
    ``[e, psi_e, r, v, theta]`` with NaN in psi_e at the steps in ``nan_steps`` and the true values of
    that instant kept in ``sampled``."""

    def __init__(self, vp: VesselParams, scenario: SfScenario, nan_steps: Sequence[int]) -> None:
        self._vp, self._scn = vp, scenario
        self._act = Actuator(vp.steering.actuator, name="rudder")
        self._nan_steps = set(int(i) for i in nan_steps)
        self._k = 0
        self.sampled: dict[str, float] = {}

    @property
    def t_s(self) -> float:
        return self._k * self._scn.dt_s

    def _measured(self, e: float, psi_e: float, r: float, v: float) -> list[float]:
        theta = self._act.output
        self.sampled = {"e_m": e, "psi_e_rad": psi_e, "r_rad_s": r, "v_mps": v, "rudder_rad": theta,
                        "disturbance_mps2": self._scn.acceleration_mps2(self.t_s)}
        return [e, math.nan if self._k in self._nan_steps else psi_e, r, v, theta]


class _SfPlant(_SfHarnessPlant):
    """The nonlinear USV with its rudder actuator, the surge loop and the sway disturbance, as a harness plant.

    ``measure`` forms the controller's measurement ``[e, psi_e, r, v, theta]`` of the path
    east = path_east_m heading north (alpha = 0), NaN in psi_e at the steps in ``nan_steps``,
    and keeps the true values of that instant in ``sampled``.
    """

    _K_SURGE = 2.0  # 1/s, bandwidth of the surge loop that holds u

    def __init__(self, vp: VesselParams, scenario: SfScenario, nan_steps: Sequence[int]) -> None:
        super().__init__(vp, scenario, nan_steps)
        self._usv = UsvModel(vp)
        self._x = np.array([scenario.start_north_m, scenario.start_east_m, math.radians(scenario.start_heading_deg),
                            scenario.surge_mps, 0.0, 0.0])

    @property
    def state(self) -> np.ndarray:
        return self._x.copy()

    def measure(self) -> list[float]:
        x = self._x
        # the path heads north, alpha = 0
        return self._measured(x[1] - self._scn.path_east_m, _wrap(x[2]), x[5], x[4])

    def step(self, cmd: float, dt_s: float) -> np.ndarray:
        vp, scn, t = self._vp, self._scn, self.t_s
        u, v, r = self._x[3], self._x[4], self._x[5]
        # the plant's actuator is limited whatever the command; a wild command is clipped there
        rudder = self._act.step(max(-1e3, min(1e3, cmd)), t, dt_s)
        tau_u = vp.d11 * scn.surge_mps - vp.m22 * v * r + vp.m11 * self._K_SURGE * (scn.surge_mps - u)
        tau = [tau_u, vp.m22 * scn.acceleration_mps2(t), vp.steering.moment_per_unit * rudder]
        self._x = self._usv.step(self._x, tau, None, dt_s)
        self._k += 1
        return self._x.copy()


class _SfDesignPlant(_SfHarnessPlant):
    """The thesis's design model (40)-(41) with the rudder actuator and the sway disturbance, as a harness plant.

    (40) as printed in its cross-track row, ``e' = u0 psi_e``, linear, at the scenario's surge
    speed u0 (Assumption 3). The state ``[e, psi_e, r, v]`` advances exactly over each step
    (:func:`uvpilot.control.sf_model.discretise_sf_model`) with the rudder angle the actuator
    reaches at the step's end and the disturbance at its start held over it, the order of
    :class:`_SfPlant`; the actuator (42)-(44) is the physical plant's, limits included (item 6
    of docs/thesis-deviations.md). psi_e is the linear state and is never wrapped. ``state``
    is given in the physical plant's layout ``[north, east, psi, u, v, r]``, north being the
    distance run along the path, start_north + u0 t.
    """

    def __init__(self, vp: VesselParams, scenario: SfScenario, nan_steps: Sequence[int]) -> None:
        super().__init__(vp, scenario, nan_steps)
        self._zoh = discretise_sf_model(build_sf_model(vp, scenario.surge_mps, sway_drift=False), scenario.dt_s)
        self._x = np.array([scenario.start_east_m - scenario.path_east_m, math.radians(scenario.start_heading_deg),
                            0.0, 0.0])

    @property
    def state(self) -> np.ndarray:
        e, psi_e, r, v = self._x
        scn = self._scn
        return np.array([scn.start_north_m + scn.surge_mps * self.t_s, scn.path_east_m + e, psi_e, scn.surge_mps,
                         v, r])

    def measure(self) -> list[float]:
        e, psi_e, r, v = (float(x) for x in self._x)
        return self._measured(e, psi_e, r, v)

    def step(self, cmd: float, dt_s: float) -> np.ndarray:
        if not math.isclose(dt_s, self._zoh.dt_s, rel_tol=1e-12):
            raise ValueError(f"the design model was sampled at {self._zoh.dt_s} s, stepped with {dt_s} s")
        t = self.t_s
        rudder = self._act.step(max(-1e3, min(1e3, cmd)), t, dt_s)
        w = np.array([0.0, self._vp.m22 * self._scn.acceleration_mps2(t)])  # [tau_rE, tau_vE]
        self._x = self._zoh.step(self._x, rudder, w)
        self._k += 1
        return self.state


class _SfLoop:
    """A 3.2 controller behind the harness's ``step(dt, measurement, reference)``; the reference (the
    path's east) is already in the measurement's cross-track error."""

    def __init__(self, ctrl: object) -> None:
        self._ctrl = ctrl

    def step(self, dt_s: float, meas: list[float], _path_east_m: float) -> tuple[float, dict[str, object]]:
        cmd = self._ctrl.step(dt_s, meas)  # type: ignore[attr-defined]
        return cmd, {**self._ctrl.diagnostics(), "command": cmd}  # type: ignore[attr-defined]


def sf_metrics(trace: SfTrace, scenario: SfScenario) -> SfMetrics:
    """Table 3.4/3.5 indices of ``trace`` over [start_s, end_s) of the disturbance."""
    win = (trace.t_s >= scenario.start_s) & (trace.t_s < min(scenario.end_s, trace.t_s[-1] + 1.0))
    if not np.any(win):
        raise ValueError("the run ends before the disturbance starts")
    cmd = trace.command_rad[win]
    k = int(np.argmax(np.abs(cmd)))
    return SfMetrics(
        max_cross_track_m=float(np.max(np.abs(trace.e_m[win]))),
        max_heading_error_deg=float(np.degrees(np.max(np.abs(trace.psi_e_rad[win])))),
        max_yaw_rate_deg_s=float(np.degrees(np.max(np.abs(trace.r_rad_s[win])))),
        extreme_rudder_command_deg=float(np.degrees(cmd[k])),
        max_rudder_rate_deg_s=float(np.degrees(np.max(np.abs(trace.command_rate_rad_s[win])))),
        max_rudder_position_deg=float(np.degrees(np.max(np.abs(trace.rudder_rad[win])))),
    )


_METRICS = (
    ("maximal cross-track error [m]", "max_cross_track_m"),
    ("maximal heading error [deg]", "max_heading_error_deg"),
    ("maximal yaw rate [deg/s]", "max_yaw_rate_deg_s"),
    ("maximal rudder deflection [deg]", "extreme_rudder_command_deg"),
    ("maximal rudder rate [deg/s]", "max_rudder_rate_deg_s"),
)

#: the metrics a 3.2 scenario file's ``thesis:`` states (Tables 3.4/3.5 and 3.2.5.4)
THESIS_KEYS = tuple(key for _, key in _METRICS)


def _design_note(vessel: VesselParams, scen: SfScenario, thesis: object, ours: float, rudder_max_deg: float) -> str:
    """Why a design-model row differs from the thesis's number by more than 30 %: the holding rudder of
    (40) is beyond the actuator and the run's rudder reached its stop; "" where the row is within 30 %
    or that is not what happened."""
    if not isinstance(thesis, (int, float)) or abs(ours - thesis) <= 0.3 * abs(thesis):
        return ""
    limit_deg = math.degrees(vessel.steering.actuator.limit)
    amp = abs(scen.amplitude_mps2)
    hold = abs(holding_rudder_deg(vessel, scen.surge_mps, amp))
    if hold <= limit_deg or rudder_max_deg < limit_deg * (1.0 - 1e-9):
        return ""
    at = f"a steady {amp:g} m/s^2" if scen.kind == "step" else f"the peak of {amp:g} sin({scen.omega_rad_s:g} t) m/s^2"
    return (f"on (40) too the drift's Munk moment needs {hold:.0f} deg of rudder to hold the line at {at} "
            f"({limit_deg:g} deg available): the rudder saturates and the vessel turns away (psi_e is the linear "
            "state, unwrapped)")


def report_rows(scenarios: Sequence[ScenarioFile], params: SfControllerParams | None = None,
                cache: SynthesisCache | None = None) -> list[dict[str, object]]:
    """One row per (scenario, controller, metric) of Tables 3.4/3.5 and of 3.2.5.4.

    Each row is ``{section: "3.2", scenario, metric, controller, thesis, ours}`` (and
    ``note``, why ours differ, on the design-model rows); ``thesis`` is None where the
    thesis states no number. A ``model: physical`` scenario is run twice: at the file's
    amplitude (scenario name as in the thesis) and scaled into the linear range by
    :func:`linear_range_scale` (name suffixed with the factor); a ``model: design`` one
    once, at the file's amplitude, on (40)-(41) with the controllers designed on it (its
    row label names the model). Physical rows come first, then the scaled ones, then
    the design model's. The LMI designs are cached on disk (``cache``, default the
    user's cache directory).
    """
    vessel = load_vessel("thesis-3.2")
    rows: list[dict[str, object]] = []
    cache = cache if cache is not None else SynthesisCache()
    designs: dict[tuple[float, str], SfDesign] = {}
    physical = [f for f in scenarios if f.model == "physical"]
    runs = ([(f, False) for f in physical] + [(f, True) for f in physical]
            + [(f, False) for f in scenarios if f.model == "design"])
    for f, scale in runs:
        scen: SfScenario = f.params
        key_d = (scen.surge_mps, f.model)
        if key_d not in designs:
            designs[key_d] = design_sf(vessel, scen.surge_mps, params, cache=cache, sway_drift=f.model == "physical")
        suffix = ""
        if scale:
            factor = linear_range_scale(vessel, scen.surge_mps)
            scen, suffix = scaled(scen, factor), f" (amplitude x{factor:.4f})"
        for ctrl_name in f.controllers:
            m = sf_metrics(run_sf_scenario(scen, ctrl_name, vessel=vessel, design=designs[key_d], model=f.model),
                           scen).as_dict()
            for label, key in _METRICS:
                row: dict[str, object] = {"section": "3.2", "scenario": f.row_label + suffix, "metric": label,
                                          "controller": ctrl_name, "thesis": f.claim(key, ctrl_name),
                                          "ours": round(m[key], 4)}
                if f.model == "design":
                    note = _design_note(vessel, scen, row["thesis"], m[key], m["max_rudder_position_deg"])
                    if note:
                        row["note"] = note
                rows.append(row)
    return rows
