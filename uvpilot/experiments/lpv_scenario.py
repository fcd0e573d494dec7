"""Scenarios of thesis 4.4.4 for the LPV fault-tolerant controller, run in process.

The scenarios (``uvpilot/shipped/scenarios/4.4-scenario*.yaml``) are each flown by the proposed controller
(LPV gains scheduled on the estimated mass and rudder effectiveness, smooth switch (225)) and by the fixed
gain ``K_st1`` (the vertex gain at m = 23.8 kg, healthy rudder, which the thesis calls its LQR):

- ``4.4-scenario1``: the vessel carries 63.8 kg from the start while the controllers are designed around
  23.8 kg; it starts at rest, heading 0, and tracks 0.5 m/s and 45 deg.
- ``4.4-scenario2``: 23.8 kg, starting at 0.5 m/s and heading 0, tracking 45 deg; the rudder loses 50 % of
  its effectiveness at 4 s.
- ``4.4-scenario1-cruise`` and ``4.4-scenario2-turn`` (docs/thesis-deviations.md item 126): the mass changes
  in cruise before a speed step; the fault strikes mid-turn. ``4.4-scenario2-turn-bounded`` flies the
  latter with the input-bounded vertex design of item 127 (:func:`design_for`).

A scenario's references, true mass and fault are functions of time (:class:`LpvScenario`); the RMS
metrics are taken from its ``metrics_from_s``.

The plant is the thesis's design model (178) with hard actuator saturation (+-2 N,
+-30 deg), deliberately, not the vehicle's pipeline and SITL plant: on the 3-DOF model
the Table 4.3 vessel turns far slower than (178) predicts and the estimators misread it
(docs/thesis-deviations.md items 41 and 47). The raw command of each controller is
recorded so that a demand beyond the limits is visible. The closed loop runs on
:func:`uvpilot.experiments.harness.fly`, sampled before each step at ``k dt``.

``run(..., engine="compiled")`` flies the same controller and estimators on their compiled twin
(:func:`uvpilot.kernels.lpv_ftc.law_step`); the reference is the default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.lpv_ftc import LpvFtcController, LpvFtcParams, VertexGains
from uvpilot.experiments.harness import ScenarioResult, fly, result_as
from uvpilot.fdd.lpv_fault_observer import LpvFaultObserver, LpvFaultObserverParams
from uvpilot.fdd.mass_estimator import MassEstimator, MassEstimatorParams
from uvpilot.models.lpv_usv import LpvUsvModel, LpvUsvParams
from uvpilot.control.lpv_design import LpvDesign
from uvpilot.control.lpv_design import design as lpv_design
from uvpilot.loading.catalogue import load_lpv_params

if TYPE_CHECKING:  # the loader builds this module's LpvScenario; importing it here would be a cycle
    from uvpilot.loading.scenarios import ScenarioFile

__all__ = ["LpvScenario", "LpvRun", "LpvDesign", "METRICS", "CONTROLLERS", "design", "design_for", "run", "open_loop",
           "report_rows"]

CONTROLLERS = ("proposed", "fixed_kst1")


@dataclass(frozen=True)
class LpvScenario:
    """One run of 4.4.4 (times s, speeds m/s, angles deg, masses kg)."""

    name: str
    duration_s: float
    dt_s: float = 0.01
    speed_ref_mps: float = 0.5
    heading_ref_deg: float = 45.0
    initial_speed_mps: float = 0.0
    true_mass_kg: float = 23.8
    rudder_loss: float = 0.0
    rudder_loss_start_s: float = math.inf
    initial_heading_deg: float = 0.0
    heading_step_s: float = 0.0
    mass_change_s: float = 0.0
    speed_step_s: float = math.inf
    speed_ref_after_mps: float = math.nan
    metrics_from_s: float = 0.0
    design_weight_scale: float = 1.0
    design_bound_heading_deg: float = 0.0

    @property
    def design_key(self) -> tuple[float, float]:
        """What picks this scenario's design (:func:`design_for`): the weights' scale and the bounded step."""
        return (self.design_weight_scale, self.design_bound_heading_deg)

    def heading_ref_at_deg(self, t_s: float) -> float:
        """The heading reference: ``initial_heading_deg`` before ``heading_step_s``, ``heading_ref_deg`` from then."""
        return self.heading_ref_deg if t_s >= self.heading_step_s else self.initial_heading_deg

    def speed_ref_at_mps(self, t_s: float) -> float:
        """The surge-speed reference: ``speed_ref_mps``, then ``speed_ref_after_mps`` from ``speed_step_s``."""
        return self.speed_ref_after_mps if t_s >= self.speed_step_s else self.speed_ref_mps

    def mass_at_kg(self, t_s: float, nominal_kg: float) -> float:
        """The true mass: the design's nominal ``nominal_kg`` before ``mass_change_s``, ``true_mass_kg`` from then."""
        return self.true_mass_kg if t_s >= self.mass_change_s else nominal_kg


@dataclass(frozen=True)
class LpvRun(ScenarioResult):
    """One run on the harness (one row per step: the state the controller was measured on, the
    command the actuators were sent, the estimates after the step)."""

    info: dict[str, Any] = field(default_factory=dict)

    @property
    def x(self) -> np.ndarray:
        """(n, 3) ``[u_u, psi, r]``."""
        return self.state

    @property
    def cmd(self) -> np.ndarray:
        """(n, 2) ``[tau_u N, theta rad]`` sent."""
        return self.input

    @property
    def raw_cmd(self) -> np.ndarray:
        """(n, 2) the controller's demand before saturation."""
        return self.signals["raw_cmd"]

    @property
    def fallback(self) -> np.ndarray:
        return self.signals["fallback"]

    @property
    def mass_hat_kg(self) -> np.ndarray:
        return self.estimates["mass_hat_kg"]

    @property
    def eff_hat(self) -> np.ndarray:
        """(n, 2) estimated effectiveness of thrust and rudder."""
        return self.estimates["eff_hat"]


class _DesignModelPlant:
    """Model (178) with the scenario's true mass and rudder loss, as a harness plant.

    ``measure`` is NaN at the one step of ``nan_at_s`` (bad-input check).
    """

    def __init__(self, model: LpvUsvModel, scn: LpvScenario, nan_at_s: float | None) -> None:
        self._model, self._scn, self._nan_at_s = model, scn, nan_at_s
        self._x = np.array([scn.initial_speed_mps, math.radians(scn.initial_heading_deg), 0.0])
        self._k = 0

    @property
    def t_s(self) -> float:
        return self._k * self._scn.dt_s

    @property
    def state(self) -> np.ndarray:
        return self._x.copy()

    def measure(self) -> np.ndarray:
        meas = self._x.copy()
        if self._nan_at_s is not None and abs(self.t_s - self._nan_at_s) < self._scn.dt_s / 2:
            meas[:] = np.nan
        return meas

    def step(self, u: ArrayLike, dt_s: float) -> np.ndarray:
        scn = self._scn
        eff = np.array([1.0, 1.0 - scn.rudder_loss if self.t_s >= scn.rudder_loss_start_s else 1.0])
        mass_kg = scn.mass_at_kg(self.t_s, self._model.params.mass_min_kg)
        self._x = self._model.step(self._x, u, dt_s, mass_kg, eff)
        self._k += 1
        return self._x.copy()


class _EstimatingController:
    """The LPV controller scheduled on the mass estimator (217)-(220) and the fault observer (197)-(206)."""

    def __init__(self, ctl: LpvFtcController, des: LpvDesign) -> None:
        model, p = des.model, des.model.params
        self._ctl, self._model = ctl, model
        self._mass_est = MassEstimator(p, MassEstimatorParams())
        vA = np.array([model.matrices(v)[0] for v in des.box.vertices()])
        self._fdo = LpvFaultObserver(LpvFaultObserverParams(), model.matrices, vA, des.box.weights)
        self._m_hat, self._l_hat = p.mass_min_kg, np.ones(2)

    def step(self, dt_s: float, meas: np.ndarray, y_ref: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        model = self._model
        delta = model.scheduling(self._m_hat, float(self._l_hat[1]))
        cmd, diag = self._ctl.step(dt_s, meas, y_ref, delta)
        # the estimators see the command the actuators were sent
        self._m_hat, _ = self._mass_est.step(dt_s, meas, cmd, float(self._l_hat[1]))
        self._l_hat, _ = self._fdo.step(dt_s, meas, cmd, model.scheduling(self._m_hat, 1.0))
        return cmd, {**diag, "mass_hat_kg": self._m_hat, "eff_hat": self._l_hat}


class _CompiledEstimatingController:
    """:class:`_EstimatingController` on the kernels (:func:`uvpilot.kernels.lpv_ftc.law_step`): the same law,
    estimators and observer gains, packed once; its ``fallback`` is the kernel's (the law's or an estimator's,
    which a NaN measurement makes all three)."""

    def __init__(self, ctl: LpvFtcController, des: LpvDesign) -> None:
        from uvpilot.kernels import lpv_ftc as kl

        ref = _EstimatingController(ctl, des)  # the reference's estimators: their tuning and the observer's gains
        self._kl = kl
        self._p = kl.lpv_params_of(ctl, ref._mass_est, ref._fdo, des.box, 1.0)
        self._kv, self._box = kl.law_gains(ctl)
        self._ko = np.ascontiguousarray(ref._fdo.K_o, dtype=np.float64)
        self._s = kl.lpv_state()
        kl.lpv_reset(self._p, self._s)
        self._d = np.zeros(kl.N_DIAG)

    def step(self, dt_s: float, meas: np.ndarray, y_ref: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        kl, d = self._kl, self._d
        cmd = kl.law_step(self._p, self._kv, self._box, self._ko, self._s, dt_s, np.ascontiguousarray(meas, float),
                          float(y_ref[0]), float(y_ref[1]), d)
        return cmd, {"raw": d[kl.D_RAW_TAU:kl.D_RAW_THETA + 1].copy(), "fallback": bool(d[kl.D_FALLBACK]),
                     "mass_hat_kg": float(d[kl.D_MASS]), "eff_hat": d[kl.D_EFF_THRUST:kl.D_EFF_RUDDER + 1].copy()}


def design(params: LpvUsvParams | None = None, cache_dir: str | Path | None = None) -> LpvDesign:
    """The 4.4 design (:func:`uvpilot.control.lpv_design.design`) for Table 4.3's vessel, or ``params``'."""
    return lpv_design(params or load_lpv_params(), cache_dir)


def design_for(scn: LpvScenario, cache_dir: str | Path | None = None) -> LpvDesign:
    """The design ``scn`` flies: :func:`design`, or with its weights scaled by ``design_weight_scale`` and, for a
    ``design_bound_heading_deg`` other than 0, the thrust and rudder bounds held from that heading step
    (docs/thesis-deviations.md item 127)."""
    if scn.design_key == (1.0, 0.0):
        return design(cache_dir=cache_dir)
    bounded = ()
    if scn.design_bound_heading_deg != 0.0:
        bounded = (np.array([0.0, 0.0, 0.0, math.radians(scn.design_bound_heading_deg), 0.0]),)
    return lpv_design(load_lpv_params(), cache_dir, weight_scale=scn.design_weight_scale, bounded_states=bounded)


def run(scn: LpvScenario, controller: str, des: LpvDesign, nan_at_s: float | None = None,
        engine: str = "reference") -> LpvRun:
    """Fly ``scn`` with ``controller`` (one of :data:`CONTROLLERS`) on the design model (178).

    ``nan_at_s`` replaces the measurement of that one step by NaN (bad-input check). ``engine`` ``compiled``
    flies the controller and its estimators on the kernels (the plant stays the reference model).
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    if engine not in ("reference", "compiled"):
        raise ValueError(f"engine must be reference or compiled, got {engine!r}")
    model, p = des.model, des.model.params
    ctl_params = LpvFtcParams(input_limits=(p.thrust_limit_n, p.rudder_limit_rad), d11=p.d11)
    if controller == "proposed":
        ctl = LpvFtcController(ctl_params, des.gains, des.box)
    else:
        fixed = VertexGains(K=des.gains.K[des.kst1_index:des.kst1_index + 1], X=des.gains.X,
                            gamma=des.gains.gamma, solver=des.gains.solver)
        ctl = LpvFtcController(ctl_params, fixed, None)

    def y_ref(t_s: float) -> np.ndarray:
        return np.array([scn.speed_ref_at_mps(t_s), math.radians(scn.heading_ref_at_deg(t_s))])

    composed = (_EstimatingController if engine == "reference" else _CompiledEstimatingController)(ctl, des)
    res = fly(_DesignModelPlant(model, scn, nan_at_s), composed, y_ref,
              dt_s=scn.dt_s, n_steps=int(round(scn.duration_s / scn.dt_s)), sample="before",
              estimates=lambda d: {"mass_hat_kg": d["mass_hat_kg"], "eff_hat": d["eff_hat"]},
              signals=lambda d, _: {"raw_cmd": d["raw"], "fallback": bool(d["fallback"])})
    return result_as(LpvRun, res)


def open_loop(model: LpvUsvModel, x0: ArrayLike, inputs: ArrayLike, dt_s: float, mass_kg: ArrayLike,
              effectiveness: ArrayLike = (1.0, 1.0)) -> np.ndarray:
    """The plant of :func:`run` driven by a given input sequence: states after each step.

    Parameters
    ----------
    model:
        The LPV model (178).
    x0:
        ``[u_u, psi, r]`` at the start.
    inputs:
        (n, 2) ``[tau_u N, theta rad]`` held over each step.
    dt_s:
        Step length.
    mass_kg:
        The true mass, one number or one per step.
    effectiveness:
        ``L_f`` of (11) applied to every input.

    Returns
    -------
    numpy.ndarray
        (n, 3) states at the end of each step.
    """
    u = np.asarray(inputs, dtype=float).reshape(-1, 2)
    masses = np.broadcast_to(np.asarray(mass_kg, dtype=float), (u.shape[0],))
    eff = np.asarray(effectiveness, dtype=float)
    out = np.empty((u.shape[0], 3))
    x = np.asarray(x0, dtype=float).reshape(3)
    for k in range(u.shape[0]):
        x = model.step(x, u[k], dt_s, float(masses[k]), eff)
        out[k] = x
    return out


def _time_within(t: np.ndarray, v: np.ndarray, target: float, tol: float) -> float:
    """First time after which ``|v - target| <= tol * target`` holds to the end (inf if never)."""
    bad = np.nonzero(np.abs(v - target) > tol * target)[0]
    if bad.size == 0:
        return float(t[0])
    if bad[-1] == t.size - 1:
        return math.inf
    return float(t[bad[-1] + 1])


def _window(r: LpvRun, scn: LpvScenario) -> np.ndarray:
    """The samples the RMS metrics are taken over: from ``metrics_from_s`` to the end."""
    return r.t_s >= scn.metrics_from_s - 1e-9


def _rms_speed_error(r: LpvRun, scn: LpvScenario) -> float:
    w = _window(r, scn)
    ref = np.array([scn.speed_ref_at_mps(t) for t in r.t_s[w]])
    return round(float(np.sqrt(np.mean((r.x[w, 0] - ref) ** 2))), 4)


def _max_rudder_command(r: LpvRun, scn: LpvScenario) -> float:
    return round(math.degrees(float(np.max(np.abs(r.raw_cmd[:, 1])))), 2)


def _max_yaw_rate(r: LpvRun, scn: LpvScenario) -> float:
    return round(math.degrees(float(np.max(np.abs(r.x[:, 2])))), 2)


def _rms_heading_error(r: LpvRun, scn: LpvScenario) -> float:
    w = _window(r, scn)
    ref = np.radians([scn.heading_ref_at_deg(t) for t in r.t_s[w]])
    err = np.degrees(np.abs(r.x[w, 1] - ref))
    return round(float(np.sqrt(np.mean(err ** 2))), 3)


def _mass_settle(r: LpvRun, scn: LpvScenario) -> float:
    """From the first moment the true mass can be read off the motion: the mass change, or the first
    speed change after it when the mass changes in steady cruise (at a steady speed (178) does not
    depend on the mass, docs/thesis-deviations.md item 49)."""
    seen_from = scn.mass_change_s if math.isinf(scn.speed_step_s) else max(scn.mass_change_s, scn.speed_step_s)
    after = r.t_s >= seen_from - 1e-9
    return round(_time_within(r.t_s[after], r.mass_hat_kg[after], scn.true_mass_kg, 0.05) - seen_from, 2)


def _rudder_effectiveness_end(r: LpvRun, scn: LpvScenario) -> float:
    late = r.t_s >= scn.rudder_loss_start_s + 3.0
    return round(float(r.eff_hat[late][-1, 1]), 3)


#: metric (a key of a 4.4 scenario file's ``thesis:``, which picks the rows) -> (row label, function, controllers
#: it is reported for: the estimates schedule only the proposed controller)
METRICS = {
    "mass_estimate_settle_s": ("time to mass estimate within 5 % (s)", _mass_settle, ("proposed",)),
    "rms_speed_error_mps": ("RMS surge-speed error (m/s)", _rms_speed_error, CONTROLLERS),
    "max_rudder_command_deg": ("max |rudder command| (deg)", _max_rudder_command, CONTROLLERS),
    "max_yaw_rate_deg_s": ("max |yaw rate| (deg/s)", _max_yaw_rate, CONTROLLERS),
    "rms_heading_error_deg": ("RMS heading error (deg)", _rms_heading_error, CONTROLLERS),
    "rudder_effectiveness_end": ("rudder effectiveness estimate at end", _rudder_effectiveness_end, ("proposed",)),
}


def report_rows(scenarios: Sequence[ScenarioFile], des: LpvDesign | None = None) -> list[dict[str, Any]]:
    """Thesis-versus-ours rows for the claims of 4.4.4: per scenario, one row per metric its file's
    ``thesis:`` names (in that order) and controller."""
    designs: dict[tuple[float, float], LpvDesign] = {} if des is None else {(1.0, 0.0): des}
    rows: list[dict[str, Any]] = []
    for f in scenarios:
        scn: LpvScenario = f.params
        if scn.design_key not in designs:
            designs[scn.design_key] = design_for(scn)
        runs = {c: run(scn, c, designs[scn.design_key]) for c in f.controllers}
        for metric in f.thesis:
            label, value, applies = METRICS[metric]
            for c in f.controllers:
                if c in applies:
                    rows.append(dict(section="4.4", scenario=f.row_label, metric=label, controller=c,
                                     thesis=f.claim(metric, c), ours=value(runs[c], scn),
                                     claim=f.checkable(metric, c)))
    return rows
