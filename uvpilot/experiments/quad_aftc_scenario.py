"""The scenarios of thesis 4.2.3: the normal and the adaptive FTTC of 4.2 on the nonlinear quadrotor.

Every run starts at rest at the origin in hover trim and tracks the set-point
``(x, y, z, psi) = (0, 0, 1 m, 0)`` from t = 0 (a 1 m climb, then a hold), on
:class:`uvpilot.models.quadrotor.QuadrotorSim` with Table 4.1's airframe and the PWM
limits of 4.2.3 ([0, 0.05], 0.05 / s), at dt = 0.01 s:

* ``all-60``: 60 % loss of effectiveness in all four motors from 30 s (4.2.3.1 scenario 1, first case);
* ``rear-left-50``: 50 % loss in the rear and left motors from 30 s (scenario 1, second case);
* ``rear-30-gust``: 30 % loss in the rear motor from 20 s, a 1 N longitudinal (+x) and 1 N
  vertical (downward) force from 40 s to 50 s, and sensor noise of variance 1e-4 held
  for 0.01 s on every state (4.2.3.1 scenario 2);
* ``all-25``: 25 % loss in all four motors from 30 s: the fault of the thesis's experiment
  (4.2.3.1 scenario 3, "25 % of overall power of all motors"), flown here in simulation;
* ``rear-left-25``: 25 % loss in the rear and left motors from 30 s: ours, scenario 1b at a
  size the vehicle can carry (the thesis's 50 % cannot be, below).

Two readings a file can ask for (docs/thesis-deviations.md 114-116):

* ``thrust_to_moment_m``: the yaw drag-torque coefficient C of (5) for this case, in place of
  the airframe's (Table 4.1's unitless "1", read as 1 m); scenario 2 flies the measured
  ``k_M / k_F = 0.0245 m`` of a real quadrotor. The design is solved for the same airframe.
* ``fault_on_trim_deviation``: a motor's loss scales only its thrust's deviation from the
  hover thrust, ``F_hover + (1 - l) (F - F_hover)`` (a loss ``l`` followed by a bias
  ``+l F_hover``, the model's own faults in order): the reading under which scenario 1's
  60 % / 50 % losses leave the vehicle able to hover.

``survival_seeds`` n > 0 flies each law with noise seeds 0..n-1 as well; a run *survives*
if it does not crash and its altitude settles within 5 % of the set-point after the last
event (:func:`survives`), and the report gives the count of survivors per law.

The cases are the scenario files ``uvpilot/shipped/scenarios/4.2-*.yaml``. The thesis's metric
is the vertical response (Fig. 4.23, 4.25): overshoot in percent of the
1 m set-point, ``100 max |z - z_ref| / z_ref`` after the first event, and the settling time,
seconds from the last event until ``|z - z_ref|`` stays within 5 % of z_ref. A crash
(:meth:`QuadrotorSim.crashed`: meeting the ground faster than 0.5 m/s; the model's ground
holds the vehicle at z >= 0) ends the run and is reported as a failure, not raised. Everything is pure: time is the simulation's.

Physics of the first two cases on our numbers: at PWM 0.05 a motor makes K_m * 0.05 = 6 N, and
the vehicle weighs m g = 13.73 N. With 60 % loss in every motor the four can give at most
4 * 0.4 * 6 = 9.6 N; with 50 % loss in the rear and left motors, hovering needs F_front =
F_rear and F_left = F_right (zero pitch and roll torque), so at most 2 * 3 + 2 * 3 = 12 N.
Both are below the weight: no controller can hold altitude, and both controllers crash.

References
----------
Thesis section 4.2.3, Figs. 4.23-4.28.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from uvpilot.control.quad_aftc import (
    QuadAdaptiveController,
    QuadAftcDesign,
    QuadAftcParams,
    QuadNormalController,
    design_quad_aftc,
)
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.experiments.harness import ScenarioResult, crashed_or_diverged, fly, result_as
from uvpilot.models.faults import FaultSpec
from uvpilot.models.quadrotor import (
    MOTOR_NAMES, ForceDisturbance, QuadrotorParams, QuadrotorSim, SensorNoise, max_level_thrust_n,
)
from uvpilot.loading.catalogue import load_airframe

if TYPE_CHECKING:  # the loader builds this module's QuadAftcScenario; importing it here would be a cycle
    from uvpilot.loading.scenarios import ScenarioFile

__all__ = [
    "AIRFRAME",
    "REFERENCE",
    "DT_S",
    "QuadAftcScenario",
    "THESIS_KEYS",
    "CLAIM_KEYS",
    "CONTROLLERS",
    "QuadAftcRun",
    "make_controller",
    "scenario_airframe",
    "run_scenario",
    "scenario_metrics",
    "survives",
    "survival",
    "max_thrust_n",
    "report_rows",
]

AIRFRAME = "thesis-4.1"
#: The set-point (x, y, z, psi) the scenarios of 4.2.3 track from t = 0.
REFERENCE = (0.0, 0.0, 1.0, 0.0)
DT_S = 0.01
#: the claims a 4.2 scenario file's ``thesis:`` states: per controller (the first three) or once
THESIS_KEYS = ("overshoot_pct", "settling_s", "crashed", "survival", "estimate", "thrust")
#: 5 % of the set-point: the settling band.
SETTLING_BAND = 0.05


@dataclass(frozen=True)
class QuadAftcScenario:
    """One 4.2.3 case: per-motor loss of effectiveness, external forces, noise, duration, set-point (x, y, z, psi)."""

    label: str
    losses: dict[str, float]
    fault_start_s: float
    disturbances: tuple[ForceDisturbance, ...] = ()
    noise_variance: float = 0.0
    duration_s: float = 70.0
    noise_seed: int = 0
    dt_s: float = DT_S
    reference: tuple[float, float, float, float] = REFERENCE
    thrust_to_moment_m: float | None = None
    fault_on_trim_deviation: bool = False
    survival_seeds: int = 0

    @property
    def first_event_s(self) -> float:
        return min([self.fault_start_s] + [d.start_s for d in self.disturbances])

    @property
    def last_event_s(self) -> float:
        return max([self.fault_start_s] + [d.end_s for d in self.disturbances])

    def motor_faults(self, hover_thrust_n: float | None = None) -> dict[str, list[FaultSpec]]:
        """Per motor, the loss of effectiveness (and, on the trim deviation, the bias that restores
        ``l F_hover``: ``hover_thrust_n`` is then needed)."""
        if self.fault_on_trim_deviation and hover_thrust_n is None:
            raise ValueError("a fault on the deviation from trim needs the hover thrust")
        out: dict[str, list[FaultSpec]] = {}
        for name, loss in self.losses.items():
            specs = [FaultSpec("thrust", "loe", start_s=self.fault_start_s, value=loss)]
            if self.fault_on_trim_deviation:
                specs.append(FaultSpec("thrust", "bias", start_s=self.fault_start_s, value=loss * hover_thrust_n))
            out[name] = specs
        return out


CONTROLLERS = ("normal", "adaptive")
#: report rows whose thesis words the runner holds, which a scenario file's ``claims:`` may name too
CLAIM_KEYS = ("pwm_max",)


@dataclass(frozen=True)
class QuadAftcRun(ScenarioResult):
    """One run on the harness, one entry per control step (cut at a crash); ``state`` is the
    true state after each step, ``input`` the PWM applied."""

    scenario: QuadAftcScenario | None = None
    controller: str = ""

    @property
    def crashed(self) -> bool:
        return self.stopped

    @property
    def crash_time_s(self) -> float:
        return self.stop_time_s

    @property
    def pwm(self) -> np.ndarray:
        return self.input

    @property
    def f_hat(self) -> np.ndarray:
        """(n, 4) fault estimate (PWM units), zeros for the normal controller."""
        return self.estimates["f_hat"]

    @property
    def fault_pwm(self) -> np.ndarray:
        """(n, 4) injected: (healthy - delivered thrust) / K_m."""
        return self.signals["fault_pwm"]

    @property
    def saturated(self) -> np.ndarray:
        """(n,) any motor at its amplitude limit."""
        return self.signals["saturated"]

    @property
    def rate_saturated(self) -> np.ndarray:
        """(n,) any motor at its rate limit."""
        return self.signals["rate_saturated"]


def make_controller(controller: str, design: QuadAftcDesign) -> QuadNormalController | QuadAdaptiveController:
    if controller == "normal":
        return QuadNormalController(design)
    if controller == "adaptive":
        return QuadAdaptiveController(design)
    raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")


def scenario_airframe(sc: QuadAftcScenario, quad: QuadrotorParams) -> QuadrotorParams:
    """``quad`` with the case's yaw drag-torque coefficient, when the case sets one."""
    if sc.thrust_to_moment_m is None:
        return quad
    return replace(quad, thrust_to_moment_m=sc.thrust_to_moment_m)


def run_scenario(sc: QuadAftcScenario, controller: str, design: QuadAftcDesign, *, seed: int | None = None,
                 duration_s: float | None = None) -> QuadAftcRun:
    """Fly one 4.2.3 case (a scenario file's parameters, ``load_scenario("4.2-scenario1a").params``, or a
    case of one's own) with one controller.

    A crash ends the run (``crashed`` True); the noise generator is seeded with ``seed``, by default
    the case's ``noise_seed``.
    """
    if not isinstance(sc, QuadAftcScenario):
        raise TypeError(f"scenario must be a QuadAftcScenario, got {sc!r}")
    quad = design.quad
    if sc.thrust_to_moment_m is not None and quad.thrust_to_moment_m != sc.thrust_to_moment_m:
        raise ValueError(f"the case flies C = {sc.thrust_to_moment_m} m but the design is for "
                         f"C = {quad.thrust_to_moment_m} m: design for scenario_airframe(case, quad)")
    seed = sc.noise_seed if seed is None else seed
    noise = SensorNoise(sc.noise_variance, sc.dt_s, seed=seed) if sc.noise_variance > 0 else None
    sim = QuadrotorSim(quad, motor_faults=sc.motor_faults(quad.hover_thrust_n), disturbances=sc.disturbances,
                       noise=noise)
    sim.reset()
    ctl = make_controller(controller, design)
    ctl.reset()
    ref = np.array(sc.reference)

    def signals(d: Mapping[str, Any], plant: QuadrotorSim) -> dict[str, Any]:
        md = plant.motors.diagnostics()
        return {"fault_pwm": (np.asarray(md["healthy_thrust_n"]) - np.asarray(md["thrust_n"])) / quad.motor_gain_n,
                "saturated": bool(np.any(d["saturated"])), "rate_saturated": bool(np.any(d["rate_saturated"]))}

    res = fly(sim, ctl, lambda _: ref, dt_s=sc.dt_s,
              n_steps=int(round((sc.duration_s if duration_s is None else duration_s) / sc.dt_s)), clock="plant",
              estimates=lambda d: {"f_hat": np.asarray(d["f_hat"], dtype=float)}, signals=signals,
              stop=crashed_or_diverged)
    return result_as(QuadAftcRun, res, scenario=sc, controller=controller)


def scenario_metrics(run: QuadAftcRun) -> dict[str, float]:
    """Overshoot (%), settling time (s), crash, and the estimate's error (adaptive) of one run."""
    sc = run.scenario
    z_ref = sc.reference[2]
    after = run.t_s >= sc.first_event_s
    dz = np.abs(run.state[:, 2] - z_ref)
    out: dict[str, float] = {
        "crashed": float(run.crashed),
        "crash_time_s": run.crash_time_s,
        "overshoot_pct": 100.0 * float(dz[after].max()) / z_ref if after.any() else math.nan,
        "min_altitude_m": float(run.state[after, 2].min()) if after.any() else math.nan,
        "settling_s": math.inf if run.crashed else _settling(run.t_s, dz, sc.last_event_s, SETTLING_BAND * z_ref),
        "pwm_max": float(run.pwm.max()),
        "pwm_min": float(run.pwm.min()),
        "pwm_rate_max_per_s": float(np.abs(np.diff(run.pwm, axis=0)).max() / sc.dt_s) if len(run.pwm) > 1 else 0.0,
    }
    late = run.t_s >= sc.fault_start_s + 10.0
    if run.controller == "adaptive" and late.any():
        out["f_hat_max_error_pwm"] = float(np.abs(run.f_hat[late] - run.fault_pwm[late]).max())
    return out


def survives(metrics: Mapping[str, float]) -> bool:
    """The survival rule of docs/thesis-deviations.md 115: no crash, and a finite settling time
    (the altitude within 5 % of the set-point from some time after the last event to the end)."""
    return not metrics["crashed"] and math.isfinite(metrics["settling_s"])


def survival(sc: QuadAftcScenario, controller: str, design: QuadAftcDesign, seeds: Sequence[int]
             ) -> list[dict[str, float]]:
    """:func:`scenario_metrics` of one law flown with each noise seed in ``seeds``."""
    return [scenario_metrics(run_scenario(sc, controller, design, seed=s)) for s in seeds]


def _settling(t: np.ndarray, dz: np.ndarray, t0: float, band: float) -> float:
    """Seconds from t0 until dz stays within band to the end of the run (inf if it never does)."""
    outside = np.nonzero((dz > band) & (t >= t0))[0]
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last == len(t) - 1:
        return math.inf
    return float(t[last + 1] - t0)


def max_thrust_n(quad: QuadrotorParams, losses: dict[str, float], on_trim_deviation: bool = False) -> float:
    """The most level thrust under ``losses`` ({motor: fraction lost}): :func:`max_level_thrust_n`.

    With ``on_trim_deviation`` a motor at full PWM gives ``F_hover + (1 - l) (Phi - F_hover)``
    (``Phi = K_m pwm_max``), i.e. an effectiveness ``1 - l (1 - F_hover / Phi)``.
    """
    lost = np.array([losses.get(m, 0.0) for m in MOTOR_NAMES])
    if on_trim_deviation:
        lost = lost * (1.0 - quad.hover_thrust_n / (quad.motor_gain_n * quad.pwm_max))
    return max_level_thrust_n(quad, 1.0 - lost)


def _survival_rows(f: ScenarioFile, sc: QuadAftcScenario, design: QuadAftcDesign) -> list[dict]:
    n = sc.survival_seeds
    seeds = range(n)
    rows: list[dict] = []
    for c in f.controllers:
        mets = survival(sc, c, design, seeds)
        alive = [m for m in mets if survives(m)]
        crashes = [m["crash_time_s"] for m in mets if m["crashed"]]
        rows.append({"section": "4.2", "scenario": f.row_label,
                     "metric": f"survives (no crash, settles within 5 %), noise seeds 0-{n - 1}", "controller": c,
                     "thesis": f.claim("survival", c), "ours": f"{len(alive)} of {n}",
                     "claim": f.checkable("survival", c)})
        over = sorted(m["overshoot_pct"] for m in alive)
        rows.append({"section": "4.2", "scenario": f.row_label,
                     "metric": f"altitude overshoot of the survivors, % (median, range), seeds 0-{n - 1}",
                     "controller": c, "thesis": f.claim("overshoot_pct", c),
                     "ours": (f"{float(np.median(over)):.1f} ({over[0]:.1f}-{over[-1]:.1f})" if over else "none survive")})
        if crashes:
            rows.append({"section": "4.2", "scenario": f.row_label,
                         "metric": f"crash times of the others, s (range), seeds 0-{n - 1}", "controller": c,
                         "thesis": f.claim("crashed", c), "ours": f"{min(crashes):.2f}-{max(crashes):.2f}"})
    return rows


def _overshoot_note(sc: QuadAftcScenario, m: Mapping[str, float]) -> str:
    """Why a run's overshoot row reads as it does, where the case itself explains it (deviations 118)."""
    if sc.fault_on_trim_deviation and not m["crashed"] and m["overshoot_pct"] < 5.0:
        return "the loss scales only the deviation from trim, which is about 0 at a settled hover (deviations 118)"
    if m["crashed"] and sc.disturbances and m["crash_time_s"] < min(d.start_s for d in sc.disturbances):
        return "crashes from the fault alone, before the disturbance"
    return ""


def report_rows(scenarios: Sequence[ScenarioFile], design: QuadAftcDesign | None = None,
                cache: SynthesisCache | None = None) -> list[dict]:
    """One row per claim of 4.2.3: {section, scenario, metric, controller, thesis, ours}.

    ``design`` is for the airframe (a case with its own ``thrust_to_moment_m`` gets a design of
    its own, through ``cache``).
    """
    cache = cache or SynthesisCache()
    if design is None:
        design = design_quad_aftc(load_airframe(AIRFRAME), QuadAftcParams(), cache=cache)
    designs = {design.quad.thrust_to_moment_m: design}
    rows: list[dict] = []
    for f in scenarios:
        sc: QuadAftcScenario = f.params
        quad = scenario_airframe(sc, design.quad)
        if quad.thrust_to_moment_m not in designs:
            designs[quad.thrust_to_moment_m] = design_quad_aftc(quad, design.params, cache=cache)
        d = designs[quad.thrust_to_moment_m]
        label = f.row_label
        mets = {c: scenario_metrics(run_scenario(sc, c, d)) for c in f.controllers}
        for c in f.controllers:
            m = mets[c]
            note = _overshoot_note(sc, m)
            for metric, name in (("overshoot_pct", "altitude overshoot, % of the 1 m set-point"),
                                 ("settling_s", "settling time to 5 % after the last event, s")):
                rows.append({"section": "4.2", "scenario": label, "metric": name, "controller": c,
                             "thesis": f.claim(metric, c),
                             "ours": f"crashed at {m['crash_time_s']:.2f} s" if m["crashed"] else round(m[metric], 3),
                             "note": note if metric == "overshoot_pct" else "", "claim": f.checkable(metric, c)})
            rows.append({"section": "4.2", "scenario": label, "metric": "crash", "controller": c,
                         "thesis": f.claim("crashed", c), "ours": "yes" if m["crashed"] else "no",
                         "claim": f.checkable("crashed", c)})
            rows.append({"section": "4.2", "scenario": label, "metric": "max PWM (limit 0.05)",
                         "controller": c, "thesis": "within [0, 0.05]", "ours": round(m["pwm_max"], 5),
                         "claim": f.checkable("pwm_max", c)})
            if "f_hat_max_error_pwm" in m:
                rows.append({"section": "4.2", "scenario": label,
                             "metric": "max |f_hat - f| from onset + 10 s, PWM", "controller": c,
                             "thesis": f.thesis.get("estimate", "estimated (Fig. 4.23(b))"),
                             "ours": round(m["f_hat_max_error_pwm"], 5)})
        if sc.survival_seeds > 0:
            rows.extend(_survival_rows(f, sc, d))
        rows.append({"section": "4.2", "scenario": label, "metric": "most level thrust with the fault, N",
                     "controller": "-", "thesis": f.thesis.get("thrust", "enough to return to the set-point"),
                     "ours": f"{max_thrust_n(quad, sc.losses, sc.fault_on_trim_deviation):.2f} "
                             f"(weight {quad.weight_n:.2f})"})
    return rows
