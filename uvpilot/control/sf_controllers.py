"""The five path-following controllers of Table 3.3, chosen by name from a registry.

Every controller commands the rudder from the Serret-Frenet measurement
``[e, psi_e, r, v, theta]`` (:data:`uvpilot.control.sf_model.SF_STATE_NAMES` plus the
rudder position) and keeps the integral of the cross-track error (48) itself:

============  ===============================  ===========================  ============
name          normal input (50)                disturbance estimate         compensation
============  ===============================  ===========================  ============
controller-1  K x, held to the limits          none                         none
controller-2  K x, held to T - Delta T         (63), (67) (time-invariant)  QP (80)-(82)
controller-3  K x, held to T - Delta T         (63), (67), (75), (79)       QP (80)-(82)
controller-4  K x, no limits                   (63), (67), (75), (79)       least squares
controller-5  K x, no limits                   none                         none
============  ===============================  ===========================  ============

"Held to the limits" means the command is kept inside the rudder amplitude box and
the rate window of (43)-(45), |b u_c - a theta| <= phi_r; the normal part of 2 and 3
is held to T - Delta T, the safety margin of 3.2.2.2 that keeps the added input
available. Controllers 1-3 use Theorem 2's gain (LMIs (54)-(57), rudder position not
fed back); 4-5 the LQ gain with no limits (the gamma -> inf limit of Theorem 5, every
state fed back). With a disturbance estimate the normal input regulates about the
equilibrium x_eq the disturbance forces (crab angle, drift), and the QP supplies the
input that holds it.

A non-finite measurement never reaches the laws: the controller holds its last
command, flags ``fallback`` in its diagnostics, and leaves its integral, observer and
QP untouched.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from uvpilot.control.disturbance_qp import DisturbanceQp, DisturbanceQpParams
from uvpilot.control.sf_model import (
    AugmentedSfModel,
    augment_sf_model,
    build_sf_model,
    design_sf_gain,
    linear_range_disturbance_mps2,
)
from uvpilot.control.synthesis import LinearBound, TrackingGain, TrackingProblem, synthesize_tracking
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.fdd.disturbance_observer import DisturbanceObserver, DisturbanceObserverParams
from uvpilot.models.vessel import VesselParams

__all__ = [
    "SfControllerParams",
    "SfDesign",
    "SfControllerSpec",
    "SfController",
    "SfLimits",
    "SF_CONTROLLERS",
    "design_sf",
    "make_sf_controller",
]


@dataclass(frozen=True)
class SfControllerParams:
    """Limits, LQ weights and estimator gains shared by the five controllers.

    Attributes
    ----------
    rudder_limit_deg, rudder_rate_limit_deg_s, yaw_rate_limit_deg_s, safety_margin_deg:
        T, phi_r, F and Delta T of (91) and 3.2.5.
    e_scale_m, psi_scale_deg, r_scale_deg_s, v_scale_mps, int_scale_m_s, rudder_scale_deg:
        Bryson scales: the LQ weights (53) Q = diag(1/scale^2), R = 1/rudder_scale^2,
        and the state scaling of the LMIs (their ellipsoid of radius 1 reaches every
        state's scale).
    observer_rate_per_s:
        lambda of the observer (A_L = -lambda I).
    adaptation_time_s:
        Time constant of the time-invariant estimate; Gamma is set from it (see
        :func:`design_sf`), the same for both estimators as in the thesis.
    disturbance_bound_mps2:
        Projection box of (67) as an acceleration (m/s^2 sway, rad/s^2 yaw), 0.5 as
        the thesis's H_w.
    qp_horizon_s:
        Prediction horizon of the yaw-rate constraint (81).
    """

    rudder_limit_deg: float = 35.0
    rudder_rate_limit_deg_s: float = 20.0
    yaw_rate_limit_deg_s: float = 20.0
    safety_margin_deg: float = 7.0
    e_scale_m: float = 0.1
    psi_scale_deg: float = 10.0
    r_scale_deg_s: float = 20.0
    v_scale_mps: float = 0.1
    int_scale_m_s: float = 1.0
    rudder_scale_deg: float = 28.0
    observer_rate_per_s: float = 2.0
    adaptation_time_s: float = 5.0
    disturbance_bound_mps2: float = 0.5
    qp_horizon_s: float = 1.0

    def __post_init__(self) -> None:
        for name, v in self.__dict__.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if self.safety_margin_deg >= self.rudder_limit_deg:
            raise ValueError("safety_margin_deg must be below rudder_limit_deg")
        if self.adaptation_time_s < 4.0 / self.observer_rate_per_s:
            # below this the Riccati equation (75) has no real equilibrium
            raise ValueError(f"adaptation_time_s must be >= 4 / observer_rate_per_s = "
                             f"{4.0 / self.observer_rate_per_s:.3g} s")


@dataclass(frozen=True)
class SfDesign:
    """Everything designed once at configuration time for a vessel and a surge speed.

    ``K_constrained`` is Theorem 2's gain (controllers 1-3), ``K_unconstrained`` the LQ
    gain without limits (controllers 4-5); ``lmi`` the synthesis result behind the first.
    """

    model: AugmentedSfModel
    K_constrained: np.ndarray
    K_unconstrained: np.ndarray
    lmi: TrackingGain
    params: SfControllerParams
    observer_params: DisturbanceObserverParams
    vessel_name: str


@dataclass(frozen=True)
class SfControllerSpec:
    """What a Table 3.3 controller has: constraint handling and which estimator."""

    constrained: bool
    estimator: str | None  # None, "time_invariant" or "time_varying"
    description: str


#: Table 3.3, by name.
SF_CONTROLLERS: Mapping[str, SfControllerSpec] = {
    "controller-1": SfControllerSpec(True, None, "normal controller with actuator and state constraints"),
    "controller-2": SfControllerSpec(True, "time_invariant", "TI-ADCTC with actuator and state constraints"),
    "controller-3": SfControllerSpec(True, "time_varying", "TV-ADCTC with actuator and state constraints"),
    "controller-4": SfControllerSpec(False, "time_varying", "TV-ADCTC without constraints"),
    "controller-5": SfControllerSpec(False, None, "normal controller without constraints"),
}


def design_sf(vessel: VesselParams, surge_mps: float, params: SfControllerParams | None = None,
              cache: SynthesisCache | None = None, *, sway_drift: bool = True) -> SfDesign:
    """Build (41), (49), both normal gains and the estimator gains for ``vessel`` at ``surge_mps``.

    ``sway_drift=False`` designs on (40) as printed (``e' = u0 psi_e``, the thesis's design
    model, :func:`uvpilot.control.sf_model.build_sf_model`) instead of ours.

    The constrained gain solves Theorem 2 with :func:`uvpilot.control.synthesis.synthesize_tracking`
    on the model scaled by the Bryson scales (x_s = x / scale, u_s = u / rudder scale;
    unscaled, the LMIs are too badly conditioned for Clarabel): LQ weights Q = I, R = 1,
    gamma minimised, the rudder (T - Delta T), its rate and the yaw rate bounded on the
    ellipsoid of radius r_max = 1 in scaled coordinates (every state at its scale), and
    the rudder position not fed back. The disturbance input is scaled by
    :func:`uvpilot.control.sf_model.linear_range_disturbance_mps2`, so gamma is the
    attenuation of the largest disturbance the linear model describes.
    ``cache`` (optional) stores that result on disk.

    The adaptation gain of channel i is Gamma_i = 2 lambda^2 / (g_i^2 tau_a): with
    P = I / (2 lambda) (the solution of (66) for Q = I) and the quasi-static error
    e = G (wh - w) / lambda, (67) then makes wh approach w with time constant tau_a.

    Raises
    ------
    uvpilot.errors.SynthesisError
        The model is singular or the LQ problem has no stabilising solution.
    """
    p = params or SfControllerParams()
    act = vessel.steering.actuator
    model = augment_sf_model(build_sf_model(vessel, surge_mps, sway_drift=sway_drift), act.a_per_s, act.b_per_s)
    d = math.radians
    scales = np.array([p.int_scale_m_s, p.e_scale_m, d(p.psi_scale_deg), d(p.r_scale_deg_s), p.v_scale_mps,
                       d(p.rudder_scale_deg)])
    Q = np.diag(1.0 / scales ** 2)
    lq = design_sf_gain(model, Q, 1.0 / d(p.rudder_scale_deg) ** 2, np.zeros((1, 6)), None)
    u_scale = d(p.rudder_scale_deg)
    Dm = np.diag(1.0 / scales)
    Dinv = np.diag(scales)
    # the H-infinity channel is scaled by the largest disturbance the linear model holds
    a_design = linear_range_disturbance_mps2(vessel, surge_mps)
    w_scale = np.diag([a_design * vessel.m33, a_design * vessel.m22])
    iu, ir = model.rudder_index, model.yaw_rate_index
    e6 = np.eye(6)
    bounds = (
        LinearBound("rudder", e6[iu] * scales[iu], np.zeros(1), d(p.rudder_limit_deg - p.safety_margin_deg),
                    "amplitude"),  # (55) on the normal input's share
        LinearBound("rudder rate", -model.actuator_a_per_s * e6[iu] * scales[iu],
                    np.array([model.actuator_b_per_s * u_scale]), d(p.rudder_rate_limit_deg_s), "rate"),  # (56)
        LinearBound("yaw rate", e6[ir] * scales[ir], np.zeros(1), d(p.yaw_rate_limit_deg_s), "state"),  # (57)
    )
    # u = u_scale u_s, so the scaled input matrix is D^-1 B u_scale (docs/thesis-deviations.md 122)
    problem = TrackingProblem(Dm @ model.A @ Dinv, Dm @ model.B * u_scale, Dm @ model.G @ w_scale,
                              np.eye(6), np.eye(1), gamma=None, bounds=bounds, r_max=1.0,
                              feedback_states=model.feedback_states)
    lmi = cache.tracking(problem) if cache is not None else synthesize_tracking(problem)
    K_con = u_scale * np.asarray(lmi.K) @ Dm
    g = np.array([model.G[model.yaw_rate_index, 0], model.G[4, 1]])
    lam = p.observer_rate_per_s
    gamma = tuple(float(2.0 * lam ** 2 / (gi ** 2 * p.adaptation_time_s)) for gi in g)
    bound = (p.disturbance_bound_mps2 * vessel.m33, p.disturbance_bound_mps2 * vessel.m22)
    obs = DisturbanceObserverParams(observer_rate_per_s=lam, adaptation_gain=gamma,
                                    lower=tuple(-b for b in bound), upper=bound, time_varying=True)
    return SfDesign(model=model, K_constrained=K_con, K_unconstrained=np.asarray(lq.K), lmi=lmi, params=p,
                    observer_params=obs, vessel_name=vessel.name)


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


@dataclass(frozen=True)
class SfLimits:
    """The limits of one Table 3.3 controller, in radians: the rudder's T of (82) and phi_r of (45), the safety
    margin Delta T of 3.2.2.2 kept for the added input, and a, b of the rudder model (43)."""

    rudder_rad: float
    rudder_rate_rad_s: float
    safety_margin_rad: float
    actuator_a_per_s: float
    actuator_b_per_s: float


class SfController:
    """One Table 3.3 controller: ``reset()`` then ``step(dt_s, measurement)`` each sample.

    Parameters
    ----------
    design:
        From :func:`design_sf`.
    spec:
        Which controller (an entry of :data:`SF_CONTROLLERS`).
    name:
        Its registry name, for diagnostics.
    """

    def __init__(self, design: SfDesign, spec: SfControllerSpec, name: str = "") -> None:
        self._design = design
        self._spec = spec
        self._name = name
        p = design.params
        m = design.model
        self._T = math.radians(p.rudder_limit_deg)
        self._rate = math.radians(p.rudder_rate_limit_deg_s)
        self._margin = math.radians(p.safety_margin_deg)
        self._a, self._b = m.actuator_a_per_s, m.actuator_b_per_s
        K = design.K_constrained if spec.constrained else design.K_unconstrained
        self._K = np.asarray(K, dtype=float).reshape(-1)
        self._observer: DisturbanceObserver | None = None
        self._qp: DisturbanceQp | None = None
        if spec.estimator is not None:
            op = design.observer_params
            if spec.estimator == "time_invariant":
                op = DisturbanceObserverParams(op.observer_rate_per_s, op.adaptation_gain, op.lower, op.upper,
                                               time_varying=False)
            self._observer = DisturbanceObserver(m.A, m.B, m.G, op, E_ref=m.E_ref)
            S = np.zeros(m.A.shape[0])
            S[m.yaw_rate_index] = 1.0
            qp_params = DisturbanceQpParams(rudder_limit_rad=self._T, rate_limit_rad_s=self._rate,
                                            state_limit=math.radians(p.yaw_rate_limit_deg_s),
                                            horizon_s=p.qp_horizon_s, constrained=spec.constrained)
            self._qp = DisturbanceQp(m.A, m.B, m.G, (0, 1), S, m.rudder_index, self._a, self._b, qp_params)
        self.reset()

    @property
    def name(self) -> str:
        return self._name

    @property
    def spec(self) -> SfControllerSpec:
        return self._spec

    @property
    def limits(self) -> SfLimits:
        """The rudder limits and model the law holds its command to."""
        return SfLimits(rudder_rad=self._T, rudder_rate_rad_s=self._rate, safety_margin_rad=self._margin,
                        actuator_a_per_s=self._a, actuator_b_per_s=self._b)

    @property
    def gain(self) -> np.ndarray:
        """K of (50) (the constrained or the unconstrained design's, as the spec says), a copy."""
        return self._K.copy()

    @property
    def observer(self) -> DisturbanceObserver | None:
        """The disturbance observer (63)-(79), or None for controllers without an estimator."""
        return self._observer

    @property
    def compensator(self) -> DisturbanceQp | None:
        """The QP (80)-(82), or None for controllers without compensation."""
        return self._qp

    def reset(self) -> None:
        """Zero the integral, the last command and the estimator; clear the fallback flag."""
        self._z = 0.0
        self._u_prev = 0.0
        self._diag: dict[str, object] = {"u_normal": 0.0, "u_ad": 0.0, "w_hat": np.zeros(2),
                                         "fallback": False, "saturated": False}
        if self._observer is not None:
            self._observer.reset()
        if self._qp is not None:
            self._qp.reset()

    def step(self, dt_s: float, measurement: Sequence[float] | np.ndarray) -> float:
        """Rudder command u_c (rad) for ``[e, psi_e, r, v, theta]`` held over the next ``dt_s``.

        Raises
        ------
        ValueError
            ``dt_s`` not a finite number > 0 or a measurement of the wrong length.
            Non-finite measurement values do not raise: see the module notes.
        """
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        meas = np.asarray(measurement, dtype=float).reshape(-1)
        if meas.shape != (5,):
            raise ValueError(f"measurement must be [e, psi_e, r, v, theta], got {meas.size} values")
        if not np.isfinite(meas).all():
            self._diag = dict(self._diag, fallback=True)
            return self._u_prev
        x = np.concatenate([[self._z], meas])
        theta = float(meas[4])
        u_ad = 0.0
        w_hat = np.zeros(2)
        x_eq = np.zeros_like(x)
        if self._observer is not None and self._qp is not None:
            w_hat = self._observer.step(dt_s, x, self._u_prev)
            x_eq = self._qp.equilibrium(w_hat)
        u_n = float(self._K @ (x - x_eq))  # (50), about the equilibrium the disturbance forces
        if self._spec.constrained:
            normal_limit = self._T - self._margin if self._qp is not None else self._T
            u_n = _clip(u_n, -normal_limit, normal_limit)
        if self._qp is not None:
            u_ad = self._qp.solve(x, u_n, w_hat).u_ad  # (80)-(82)
        u_c = u_n + u_ad  # (62), (83)
        saturated = False
        if self._spec.constrained:
            lo = max(-self._T, (self._a * theta - self._rate) / self._b)
            hi = min(self._T, (self._a * theta + self._rate) / self._b)
            clipped = _clip(u_c, lo, hi) if lo <= hi else 0.5 * (lo + hi)
            saturated = clipped != u_c
            u_c = clipped
        self._z += dt_s * (0.0 - float(meas[0]))  # (48): eps = e_ref - e, e_ref = 0
        self._u_prev = u_c
        self._diag = {"u_normal": u_n, "u_ad": u_ad, "w_hat": w_hat, "fallback": False, "saturated": saturated}
        return u_c

    def diagnostics(self) -> Mapping[str, object]:
        """Normal and added input, disturbance estimate, fallback and saturation flags."""
        return dict(self._diag)


def make_sf_controller(name: str, design: SfDesign) -> SfController:
    """The Table 3.3 controller called ``name`` ("controller-1" .. "controller-5").

    Raises
    ------
    KeyError
        Unknown name; the message lists the known ones.
    """
    try:
        spec = SF_CONTROLLERS[name]
    except KeyError:
        raise KeyError(f"unknown Serret-Frenet controller {name!r}; known: {', '.join(SF_CONTROLLERS)}") from None
    return SfController(design, spec, name)


