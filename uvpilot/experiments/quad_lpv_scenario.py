"""The 4.4.5 experiment in simulation: take-off with a 0.2 kg payload on a drained battery.

Setting (4.4.5, ``uvpilot/shipped/scenarios/4.4.5-takeoff.yaml``): a 0.2 kg payload hangs under the vehicle and the battery sits at
11.7 V instead of 12.5 V (effectiveness 80 % instead of 100 %), both from the
start. The state is partly measured (the pose, with the sensor noise of 4.1.3:
variance 1e-4, sampled every 0.01 s), filtered by (228) and observed by a
Luenberger observer. The thesis shows a take-off followed by trajectory tracking
(Figs. 4.50-4.52) without the trajectory's numbers; we fly the take-off: the
height reference climbs at 0.2 m/s from 0 to 1 m and then holds, x = y = 0,
psi = 0, for 30 s.

The vehicle starts landed on the ground (z = 0, at rest; the model's ground contact,
:class:`uvpilot.models.ground_contact.GroundContact`) with its motors at the trim of
the unloaded, fully charged airframe (the instant of lift-off of the nominal
vehicle). Loaded and drained, that thrust (0.8 x 1.4 g) is below the weight
(1.6 g), so the vehicle leaves the ground only when its controller raises the PWM
above the loaded, drained hover 0.040875.

Controllers (:data:`CONTROLLERS`):

- ``lpv``: gains (194) on the bounding box (227), trim and observer model scheduled
  on delta = (mass, effectiveness), read from the sim (the thesis treats delta as
  known; see :mod:`uvpilot.control.quad_lpv`);
- ``lpv_gain_only``: the same with the nominal trim, to separate the two effects;
- ``k_lqr``: the vertex gain at (1.4 kg, 100 %), nominal trim and model.

Metrics: the largest lateral deviation |y| (thesis: about 0.6 m for K_lqr during
take-off), the height residual z_ref - z averaged over the last 5 s (thesis: about
0.1 m for K_lqr), the largest height error after the climb, the minimum height (0: the
ground) and the lift-off time (the first sample above the ground; the take-off the
thesis says K_lqr flies poorly for lack of a mass compensation).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from uvpilot.control.quad_lpv import NOMINAL_VERTEX, QuadLpvController, QuadLpvParams, design_lpv
from uvpilot.control.synthesis import PolytopicGain
from uvpilot.control.synthesis_cache import default_cache_dir
from uvpilot.experiments.harness import ScenarioResult, fly, result_as
from uvpilot.models.quadrotor import (
    BatteryDrain, PayloadChange, QuadrotorParams, QuadrotorSim, SensorNoise, hover_state,
)
from uvpilot.loading.catalogue import load_airframe

if TYPE_CHECKING:  # the loader builds this module's QuadLpvScenario; importing it here would be a cycle
    from uvpilot.loading.scenarios import ScenarioFile

__all__ = ["CONTROLLERS", "METRIC_KEYS", "QuadLpvScenario", "QuadLpvRun", "design", "run", "metrics",
           "report_rows"]

CONTROLLERS = ("lpv", "lpv_gain_only", "k_lqr")


@dataclass(frozen=True)
class QuadLpvScenario:
    """One 4.4.5 run (s, m, kg, V)."""

    duration_s: float = 30.0
    dt_s: float = 0.01
    payload_kg: float = 0.2
    battery_start_v: float = 11.7
    climb_rate_mps: float = 0.2
    target_height_m: float = 1.0
    noise_variance: float = 1e-4
    noise_period_s: float = 0.01
    noise_seed: int = 0
    residual_window_s: float = 5.0

    def reference(self, t_s: float) -> np.ndarray:
        """[x, y, z, psi] at ``t_s``: the climb, then the hold."""
        return np.array([0.0, 0.0, min(self.target_height_m, self.climb_rate_mps * t_s), 0.0])

    @property
    def climb_end_s(self) -> float:
        return self.target_height_m / self.climb_rate_mps


#: the keys of :func:`metrics`; a 4.4.5 scenario file's ``thesis:`` names the ones reported, in order
METRIC_KEYS = ("max_lateral_deviation_m", "max_horizontal_deviation_m", "height_residual_m",
               "max_height_error_after_climb_m", "rms_height_error_m", "min_height_m", "liftoff_s", "max_pwm",
               "saturated_steps")


@dataclass(frozen=True)
class QuadLpvRun(ScenarioResult):
    """One run on the harness (one row per step, the state after the step; the input is the PWM)."""

    controller: str = ""
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def pwm(self) -> np.ndarray:
        return self.input

    @property
    def saturated(self) -> np.ndarray:
        """Any motor at a limit, per step."""
        return self.signals["saturated"]

    @property
    def estimate(self) -> np.ndarray:
        """The Luenberger observer's state estimate, per step."""
        return self.estimates["estimate"]


def design(quad: QuadrotorParams | None = None, params: QuadLpvParams = QuadLpvParams(),
           cache_dir: str | Path | None = None) -> PolytopicGain:
    """The vertex gains for the scenario (cold solve: a minute or two; cached under ``cache_dir``)."""
    return design_lpv(quad or load_airframe("thesis-4.1"), params, cache_dir)


def run(controller: str, gain: PolytopicGain, scn: QuadLpvScenario = QuadLpvScenario(),
        quad: QuadrotorParams | None = None, params: QuadLpvParams = QuadLpvParams()) -> QuadLpvRun:
    """Fly the scenario with one of :data:`CONTROLLERS` on the nonlinear model (the vehicle's plant, QuadrotorSim)."""
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    quad = quad or load_airframe("thesis-4.1")
    battery = BatteryDrain(start_v=scn.battery_start_v, end_v=scn.battery_start_v)  # at the start, as in 4.4.5
    sim = QuadrotorSim(quad, battery=battery, payload=[PayloadChange(0.0, scn.payload_kg)],
                       noise=SensorNoise(scn.noise_variance, scn.noise_period_s, scn.noise_seed))
    sim.reset(hover_state(0.0, 0.0, 0.0))  # landed: on the ground, at rest, motors at the nominal trim
    if controller == "k_lqr":
        ctl = QuadLpvController(quad, gain, params, fixed_vertex=NOMINAL_VERTEX)
    else:
        ctl = QuadLpvController(quad, gain, params if controller == "lpv" else replace(params, scheduled_trim=False))
    ctl.reset(pwm=quad.hover_pwm)  # the motors start at the nominal trim, as the sim's

    def schedule(t0: float) -> None:
        # delta is taken as known (4.4.5 gives no estimator): the mass the sim carries and the battery's effectiveness
        ctl.schedule(sim.mass_kg(t0), sim.motors.effectiveness(t0))

    res = fly(sim, ctl, scn.reference, dt_s=scn.dt_s, n_steps=int(round(scn.duration_s / scn.dt_s)),
              before_step=schedule, estimates=lambda d: {"estimate": d["estimate"]},
              signals=lambda d, _: {"saturated": bool(np.any(d["saturated"]))})
    return result_as(QuadLpvRun, res, controller=controller)


def metrics(r: QuadLpvRun, scn: QuadLpvScenario = QuadLpvScenario()) -> dict[str, float]:
    """Lateral deviation, height residual and the rest (see the module docstring)."""
    err_z = r.reference[:, 2] - r.state[:, 2]
    late = r.t_s > scn.duration_s - scn.residual_window_s
    after = r.t_s >= scn.climb_end_s
    airborne = np.nonzero(r.state[:, 2] > 0.0)[0]
    return {
        "max_lateral_deviation_m": float(np.max(np.abs(r.state[:, 1]))),
        "max_horizontal_deviation_m": float(np.max(np.hypot(r.state[:, 0], r.state[:, 1]))),
        "height_residual_m": float(np.mean(err_z[late])),
        "max_height_error_after_climb_m": float(np.max(np.abs(err_z[after]))),
        "rms_height_error_m": float(np.sqrt(np.mean(err_z ** 2))),
        "min_height_m": float(np.min(r.state[:, 2])),
        "liftoff_s": float(r.t_s[airborne[0]]) if airborne.size else float("inf"),
        "max_pwm": float(np.max(r.pwm)),
        "saturated_steps": float(np.count_nonzero(r.saturated)),
    }


def report_rows(scenarios: Sequence[ScenarioFile], gain: PolytopicGain | None = None,
                cache_dir: str | Path | None = None) -> list[dict[str, Any]]:
    """Thesis-versus-ours rows for the claims of 4.4.5: per scenario, one row per metric its file's
    ``thesis:`` names (in that order) and controller.

    ``gain`` None: designed (and cached under ``cache_dir``, default the user's cache,
    :func:`uvpilot.control.synthesis_cache.default_cache_dir`).
    """
    if gain is None:
        gain = design(cache_dir=default_cache_dir() if cache_dir is None else cache_dir)
    rows: list[dict[str, Any]] = []
    for f in scenarios:
        scn: QuadLpvScenario = f.params
        res = {c: metrics(run(c, gain, scn), scn) for c in f.controllers}
        for metric in f.thesis:
            for c in f.controllers:
                rows.append(dict(section="4.4.5", scenario=f.row_label, metric=metric, controller=c,
                                 thesis=f.claim(metric, c), ours=round(res[c][metric], 4),
                                 claim=f.checkable(metric, c)))
    return rows
