"""The three path-following scenarios of thesis section 3.2.5, as a pure runner.

The plant is the nonlinear USV of :mod:`uvpilot.models.usv` with the ``thesis-3.2``
vessel (Table 3.2) and its rudder actuator (42)-(44), a = b = 1/s, +-35 deg,
+-20 deg/s. The path is the straight line east = 2 m heading north (the thesis's
y = 2 m, x from 0 to 20 m); the vessel starts at north 1.6 m, east 1 m, heading
90 deg, at the surge speed of 0.1 m/s, which a feedback-linearising surge loop holds.
The lateral disturbance is a sway acceleration a(t): it enters as the sway force
tau_vE = m22 a(t) (body axes).

The scenarios are frozen dataclasses here rather than mission files: the mission
schema has no time-windowed sway disturbance and no controller choice.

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

import numpy as np

from uvpilot.config import load_vessel
from uvpilot.control.sf_model import linear_range_disturbance_mps2
from uvpilot.control.sf_controllers import SF_CONTROLLERS, SfControllerParams, SfDesign, design_sf, make_sf_controller
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.models.actuator import Actuator
from uvpilot.models.usv import UsvModel
from uvpilot.models.vessel import VesselParams

__all__ = [
    "SfScenario",
    "SF_SCENARIOS",
    "linear_range_scale",
    "scaled_scenarios",
    "SfTrace",
    "SfMetrics",
    "run_sf_scenario",
    "sf_metrics",
    "report_rows",
    "THESIS_TABLES",
]


@dataclass(frozen=True)
class SfScenario:
    """One scenario of 3.2.5.1.

    Attributes
    ----------
    name:
        ``scenario-1`` .. ``scenario-3``.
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


#: 3.2.5.1: -0.4 m/s^2 over 60-140 s; 0.4 sin(0.1 t) from 60 s; 0.5 m/s^2 over 60-140 s.
SF_SCENARIOS: Mapping[str, SfScenario] = {
    "scenario-1": SfScenario("scenario-1", "step", -0.4, 60.0, 140.0),
    "scenario-2": SfScenario("scenario-2", "sine", 0.4, 60.0, omega_rad_s=0.1),
    "scenario-3": SfScenario("scenario-3", "step", 0.5, 60.0, 140.0),
}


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


def scaled_scenarios(factor: float) -> dict[str, SfScenario]:
    """The scenarios of 3.2.5.1 with every disturbance amplitude multiplied by ``factor``."""
    if not (math.isfinite(factor) and factor > 0):
        raise ValueError(f"factor must be a finite number > 0, got {factor!r}")
    return {k: replace(s, amplitude_mps2=s.amplitude_mps2 * factor) for k, s in SF_SCENARIOS.items()}


@dataclass
class SfTrace:
    """Sampled signals of one run, one entry per control step."""

    t_s: np.ndarray
    e_m: np.ndarray
    psi_e_rad: np.ndarray
    r_rad_s: np.ndarray
    v_mps: np.ndarray
    rudder_rad: np.ndarray
    command_rad: np.ndarray
    command_rate_rad_s: np.ndarray
    u_ad_rad: np.ndarray
    w_hat: np.ndarray
    disturbance_mps2: np.ndarray
    fallback: np.ndarray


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
) -> SfTrace:
    """Simulate ``controller_name`` on ``scenario``.

    Parameters
    ----------
    scenario:
        One of :data:`SF_SCENARIOS` or a variant.
    controller_name:
        A key of :data:`uvpilot.control.sf_controllers.SF_CONTROLLERS`.
    vessel, design, params:
        The vessel (``thesis-3.2`` by default) and the controller design (built from
        ``params`` when not given; pass one design to several runs to design once).
    measurement_nan_steps:
        Step indices at which the controller receives a NaN measurement (tests the
        fallback).
    """
    if controller_name not in SF_CONTROLLERS:
        raise KeyError(f"unknown controller {controller_name!r}; known: {', '.join(SF_CONTROLLERS)}")
    vp = vessel or load_vessel("thesis-3.2")
    des = design or design_sf(vp, scenario.surge_mps, params)
    ctrl = make_sf_controller(controller_name, des)
    usv = UsvModel(vp)
    act = Actuator(vp.steering.actuator, name="rudder")
    a, b = vp.steering.actuator.a_per_s, vp.steering.actuator.b_per_s
    dt = scenario.dt_s
    steps = int(round(scenario.duration_s / dt))
    state = np.array([scenario.start_north_m, scenario.start_east_m, math.radians(scenario.start_heading_deg),
                      scenario.surge_mps, 0.0, 0.0])
    nan_steps = set(int(i) for i in measurement_nan_steps)
    out = {k: np.zeros(steps) for k in ("t", "e", "psi", "r", "v", "rud", "cmd", "rate", "uad", "dist")}
    w_hat = np.zeros((steps, 2))
    fallback = np.zeros(steps, dtype=bool)
    k_surge = 2.0  # 1/s, bandwidth of the surge loop that holds u
    for i in range(steps):
        t = i * dt
        e = state[1] - scenario.path_east_m
        psi_e = _wrap(state[2])  # the path heads north, alpha = 0
        u, v, r = state[3], state[4], state[5]
        theta = act.output
        meas = [e, psi_e, r, v, theta]
        if i in nan_steps:
            meas = [e, math.nan, r, v, theta]
        cmd = ctrl.step(dt, meas)
        diag = ctrl.diagnostics()
        acc = scenario.acceleration_mps2(t)
        out["t"][i], out["e"][i], out["psi"][i], out["r"][i], out["v"][i] = t, e, psi_e, r, v
        out["rud"][i], out["cmd"][i], out["rate"][i] = theta, cmd, b * cmd - a * theta  # (43)
        out["uad"][i], out["dist"][i] = float(diag["u_ad"]), acc  # type: ignore[arg-type]
        w_hat[i] = np.asarray(diag["w_hat"], dtype=float)
        fallback[i] = bool(diag["fallback"])
        # the plant's actuator is limited whatever the command; a wild command is clipped there
        rudder = act.step(max(-1e3, min(1e3, cmd)), t, dt)
        tau_u = vp.d11 * scenario.surge_mps - vp.m22 * v * r + vp.m11 * k_surge * (scenario.surge_mps - u)
        tau = [tau_u, vp.m22 * acc, vp.steering.moment_per_unit * rudder]
        state = usv.step(state, tau, None, dt)
    return SfTrace(t_s=out["t"], e_m=out["e"], psi_e_rad=out["psi"], r_rad_s=out["r"], v_mps=out["v"],
                   rudder_rad=out["rud"], command_rad=out["cmd"], command_rate_rad_s=out["rate"],
                   u_ad_rad=out["uad"], w_hat=w_hat, disturbance_mps2=out["dist"], fallback=fallback)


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

#: Tables 3.4 (scenario 1) and 3.5 (scenario 2), and the numbers 3.2.5.4 gives for scenario 3
#: (None: the thesis gives no number, only that the controller loses the path or the limits).
THESIS_TABLES: Mapping[str, Mapping[str, tuple[float | None, ...]]] = {
    "scenario-1": {"controller-1": (0.28, 23, 7.8, -30.5, 12), "controller-2": (0.065, 10, 5.2, -30, 15),
                   "controller-3": (0.03, 7, 4, -29.5, 20)},
    "scenario-2": {"controller-1": (0.3, 35, 6.5, 24, 4.8), "controller-2": (0.12, 15, 3.5, 22, 6.7),
                   "controller-3": (0.05, 6, 2.5, 21, 9.9)},
    "scenario-3": {"controller-3": (0.04, 8, None, None, None), "controller-4": (None,) * 5,
                   "controller-5": (None,) * 5},
}


def report_rows(params: SfControllerParams | None = None,
                cache: SynthesisCache | None = None) -> list[dict[str, object]]:
    """One row per (scenario, controller, metric) of Tables 3.4/3.5 and of 3.2.5.4.

    Each row is ``{section: "3.2", scenario, metric, controller, thesis, ours}``;
    ``thesis`` is None where the thesis states no number. Every scenario is run twice:
    at the thesis's amplitude (scenario name as in the thesis) and scaled into the
    linear range by :func:`linear_range_scale` (name suffixed with the factor).
    The LMI design is cached on disk (``cache``, default the user's cache directory).
    """
    vessel = load_vessel("thesis-3.2")
    rows: list[dict[str, object]] = []
    des = design_sf(vessel, SF_SCENARIOS["scenario-1"].surge_mps, params,
                    cache=cache if cache is not None else SynthesisCache())
    factor = linear_range_scale(vessel, SF_SCENARIOS["scenario-1"].surge_mps)
    variants = ((SF_SCENARIOS, ""), (scaled_scenarios(factor), f" (amplitude x{factor:.4f})"))
    for scenarios, suffix in variants:
        for scen_name, table in THESIS_TABLES.items():
            scen = scenarios[scen_name]
            for ctrl_name, thesis in table.items():
                m = sf_metrics(run_sf_scenario(scen, ctrl_name, vessel=vessel, design=des), scen).as_dict()
                for (label, key), tv in zip(_METRICS, thesis):
                    rows.append({"section": "3.2", "scenario": scen_name + suffix, "metric": label,
                                 "controller": ctrl_name, "thesis": tv, "ours": round(m[key], 4)})
    return rows
