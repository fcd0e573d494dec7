"""Adaptive fault-tolerant heading tracking on the Nomoto model (157), (160)-(166), (176)-(177).

Normal law (157), written about the reference (see Notes):

    x_a = [z, psi - psi_d, r],   z = int (psi_d - psi) dt,   u_bc = K x_a.

Target model (160)-(161), (176): the fault-free closed loop the faulty plant should
follow, x_hat_a' = A_a x_hat_a + B_a r + E_0 f_hat + G_a psi_d with the target input
r = K x_hat_a - B_a^+ E_0 f_hat. With e = x_a - x_hat_a and u = r + F e (162), the
error obeys e' = (A_a + B_a F) e + E_0 f~ (163) and the fault f_hat follows (166)
(``uvpilot.fdd.adaptive_fault_estimator``). The applied input is (177)

    u = u_bc + u_ad,    u_ad = (F - K) e - B_a^+ E_0 f_hat.

Notes
-----
* (157) feeds back the absolute heading psi; we feed back psi - psi_d (wrapped).
  The two differ by the constant feed-through -K_psi psi_d, so K, the closed-loop
  poles and (158) are the same, but a reference change no longer has to be absorbed
  by the integrator first, and the wrap of psi at +-180 deg causes no jump in u.
* The plant's input is limited to |u| <= u_max while the target model is linear.
  The target model is driven with the same saturation deficit, x_hat_a' += B_a (sat(u) - u)
  (Karason & Annaswamy 1994), so saturation during a turn does not appear in e and is
  not mistaken for a fault: the error dynamics stay exactly (163).
* Both integrators stop while the input is saturated in the direction the integral
  pushes it (conditional integration), and both stop together, so e_z is unaffected.
* Non-finite inputs hold the last applied command and flag ``input_valid = 0``; the
  internal states are left untouched.

References
----------
Thesis section 4.3, equations (153)-(177), Theorems 5 and 8.
S. P. Karason and A. M. Annaswamy, "Adaptive control in the presence of input
constraints", IEEE TAC 39(11), 1994.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from uvpilot.control.angles import wrap_pi
from uvpilot.control.nomoto import NomotoModel
from uvpilot.control.synthesis import TrackingProblem, error_feedback_gain, synthesize_tracking
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.errors import SynthesisError
from uvpilot.fdd.adaptive_fault_estimator import AdaptiveFaultEstimator, AdaptiveFaultEstimatorParams

__all__ = [
    "AftcDesign",
    "design_gains",
    "AftcGains",
    "AdaptiveFtcParams",
    "NormalTrackingLaw",
    "AdaptiveFtcController",
    "error_lyapunov_matrix",
    "estimation_poles",
]


def _row(name: str, value: np.ndarray, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (n,) or not np.isfinite(arr).all():
        raise ValueError(f"{name} must be {n} finite numbers, got {value!r}")
    return arr


def error_lyapunov_matrix(a_st: np.ndarray, q: np.ndarray | None = None) -> np.ndarray:
    """P > 0 with A_st^T P + P A_st = -Q (Q = I by default): one solution of (165)'s inequality.

    The LMI (165) fixes P only up to a positive scale, and the adaptation speed of
    (166) scales with P; the Lyapunov equation with a chosen Q removes the ambiguity.
    """
    a = np.array(a_st, dtype=float, ndmin=2)
    if np.linalg.eigvals(a).real.max() >= 0:
        raise SynthesisError("A_a + B_a F is not Hurwitz: no P > 0 solves the Lyapunov equation")
    qm = np.eye(a.shape[0]) if q is None else np.array(q, dtype=float, ndmin=2)
    p = scipy.linalg.solve_continuous_lyapunov(a.T, -qm)
    return 0.5 * (p + p.T)


@dataclass(frozen=True)
class AftcGains:
    """K of (157), F of (162)/(165) and P of (166), each for x_a = [z, psi - psi_d, r].

    ``check(model)`` verifies A_a + B_a K and A_a + B_a F are Hurwitz, P > 0 and
    P (A_a + B_a F) + (A_a + B_a F)^T P < 0 (172); it raises SynthesisError otherwise.
    """

    k: tuple[float, float, float]
    f: tuple[float, float, float]
    p: tuple[tuple[float, float, float], ...]

    @classmethod
    def from_arrays(cls, k: np.ndarray, f: np.ndarray, p: np.ndarray) -> "AftcGains":
        kk, ff = _row("K", k, 3), _row("F", f, 3)
        pp = np.array(p, dtype=float)
        if pp.shape != (3, 3) or not np.isfinite(pp).all():
            raise ValueError(f"P must be a finite 3x3 matrix, got shape {pp.shape}")
        return cls(k=tuple(kk), f=tuple(ff), p=tuple(tuple(r) for r in pp))  # type: ignore[arg-type]

    @property
    def k_row(self) -> np.ndarray:
        return np.array(self.k)

    @property
    def f_row(self) -> np.ndarray:
        return np.array(self.f)

    @property
    def p_matrix(self) -> np.ndarray:
        return np.array(self.p)

    def check(self, model: NomotoModel) -> None:
        aug = model.augmented()
        for name, g in (("A_a + B_a K", self.k_row), ("A_a + B_a F", self.f_row)):
            ev = np.linalg.eigvals(aug.a + aug.b @ g[None, :])
            if ev.real.max() >= 0:
                raise SynthesisError(f"{name} is not Hurwitz: eigenvalues {ev}")
        p = self.p_matrix
        if not np.allclose(p, p.T, atol=1e-12 * max(1.0, float(np.abs(p).max()))):
            raise SynthesisError("P is not symmetric")
        if np.linalg.eigvalsh(p).min() <= 0:
            raise SynthesisError("P is not positive definite")
        a_st = aug.a + aug.b @ self.f_row[None, :]
        lyap = p @ a_st + a_st.T @ p
        if np.linalg.eigvalsh(0.5 * (lyap + lyap.T)).max() >= 0:
            raise SynthesisError("P (A_a + B_a F) + (A_a + B_a F)^T P is not negative definite (172)")


def estimation_poles(model: NomotoModel, gains: AftcGains, k_p: float, k_d: float) -> np.ndarray:
    """Eigenvalues of the linear error/estimate loop (163) + (166) for a constant fault.

    With f~ = f - f_hat and f' = 0: e' = A_st e + E_0 f~, f~' = -k_P E_0^T P (e + k_D e'),
    i.e. the 4x4 system [[A_st, E_0], [-k_P E^T P (I + k_D A_st), -k_P k_D E^T P E]].
    """
    aug = model.augmented()
    a_st = aug.a + aug.b @ gains.f_row[None, :]
    pe = (gains.p_matrix @ aug.e0).T  # 1x3, E^T P
    m = np.zeros((4, 4))
    m[:3, :3] = a_st
    m[:3, 3:] = aug.e0
    m[3:, :3] = -k_p * pe @ (np.eye(3) + k_d * a_st)
    m[3:, 3:] = -k_p * k_d * pe @ aug.e0
    return np.linalg.eigvals(m)


@dataclass(frozen=True)
class AdaptiveFtcParams:
    """Limits and adaptation of the adaptive FTC heading law.

    Attributes
    ----------
    max_moment_nm:
        |tau_r| limit of the steering, N m; the command never exceeds it.
    estimator:
        k_P, k_D and the fault interval of (166), in N m.
    integral_limit_rad_s:
        |z| bound, a second guard against windup besides conditional integration.
    """

    max_moment_nm: float
    estimator: AdaptiveFaultEstimatorParams = field(
        default_factory=lambda: AdaptiveFaultEstimatorParams(k_p=1.0, k_d=0.5, lower=-1.0, upper=1.0))
    integral_limit_rad_s: float = 10.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.max_moment_nm) and self.max_moment_nm > 0):
            raise ValueError(f"max_moment_nm must be a finite number > 0, got {self.max_moment_nm!r}")
        if not self.integral_limit_rad_s > 0:
            raise ValueError(f"integral_limit_rad_s must be > 0, got {self.integral_limit_rad_s!r}")


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def _integrate(z: float, eps: float, dt_s: float, u_unsat: float, saturated: bool, k_e: float,
               limit: float) -> float:
    """Euler step of z' = eps, skipped when saturated and the step would push u further out."""
    if saturated and k_e * eps * u_unsat > 0.0:
        return z
    return min(limit, max(-limit, z + eps * dt_s))


class NormalTrackingLaw:
    """The normal heading tracking law (157), u_bc = K x_a, limited to +-max_moment_nm.

    Parameters
    ----------
    max_moment_nm:
        Steering authority, N m.
    k:
        K = [K_e, K_psi, K_r] for x_a = [z, psi - psi_d, r].
    integral_limit_rad_s:
        |z| bound.
    """

    def __init__(self, max_moment_nm: float, k: np.ndarray, integral_limit_rad_s: float = 10.0) -> None:
        if not (math.isfinite(max_moment_nm) and max_moment_nm > 0):
            raise ValueError(f"max_moment_nm must be a finite number > 0, got {max_moment_nm!r}")
        self.max_moment_nm = float(max_moment_nm)
        self.k = _row("K", k, 3)
        self.integral_limit_rad_s = float(integral_limit_rad_s)
        self.reset()

    def reset(self) -> None:
        self._z = 0.0
        self._last = 0.0

    def step(self, dt_s: float, psi_rad: float, r_rad_s: float, psi_d_rad: float) -> tuple[float, dict[str, float]]:
        """Yaw moment for this period, N m, and diagnostics."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        if not _finite(psi_d_rad, psi_rad, r_rad_s):
            return self._last, {"tau_r_nm": self._last, "input_valid": 0.0}
        eps = wrap_pi(psi_d_rad - psi_rad)
        x_a = np.array([self._z, -eps, r_rad_s])
        u = float(self.k @ x_a)
        tau = min(self.max_moment_nm, max(-self.max_moment_nm, u))
        saturated = tau != u
        self._z = _integrate(self._z, eps, dt_s, u, saturated, float(self.k[0]), self.integral_limit_rad_s)
        self._last = tau
        return tau, {"tau_r_nm": tau, "u_bc_nm": u, "heading_error_rad": eps, "saturated": float(saturated),
                     "input_valid": 1.0}


class AdaptiveFtcController:
    """Adaptive fault-tolerant heading tracking (177): normal law plus fault estimation and compensation.

    Parameters
    ----------
    params:
        Moment limit and the estimator's gains and interval.
    model:
        The Nomoto model the target model (160) runs on.
    gains:
        K, F and P; checked with ``AftcGains.check`` on construction.
    """

    def __init__(self, params: AdaptiveFtcParams, model: NomotoModel, gains: AftcGains) -> None:
        gains.check(model)
        self.params = params
        self.model = model
        self.gains = gains
        aug = model.augmented()
        self._k = gains.k_row
        self._f = gains.f_row
        # B_a^+ E_0 of (176): 1 for a yaw-moment fault (E_0 = B_a)
        self._bpe = float((np.linalg.pinv(aug.b) @ aug.e0)[0, 0])
        self.estimator = AdaptiveFaultEstimator(params.estimator, gains.p_matrix, aug.e0)
        self._dt_cached: float | None = None
        self._phi = np.eye(2)
        self._gam = np.zeros((2, 1))
        self.reset()

    def reset(self) -> None:
        """Forget the integrals, the target model and the fault estimate."""
        self._z = 0.0
        self._target: np.ndarray | None = None  # [z_hat, psi_hat, r_hat]
        self._last = 0.0
        self.estimator.reset()

    @property
    def fault_estimate_nm(self) -> float:
        return float(self.estimator.estimate[0])

    @property
    def fault_input_gain(self) -> float:
        """B_a^+ E_0 of (176): how f_hat enters the command (1 for a yaw-moment fault)."""
        return self._bpe

    def _discretize(self, dt_s: float) -> None:
        if self._dt_cached != dt_s:
            self._phi, self._gam = self.model.discretize(dt_s)
            self._dt_cached = dt_s

    def step(self, dt_s: float, psi_rad: float, r_rad_s: float, psi_d_rad: float) -> tuple[float, dict[str, float]]:
        """Yaw moment for this period, N m, and diagnostics (f_hat, u_bc, u_ad, e, flags)."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        if not _finite(psi_d_rad, psi_rad, r_rad_s):
            return self._last, {"tau_r_nm": self._last, "f_hat_nm": self.fault_estimate_nm, "input_valid": 0.0}
        self._discretize(dt_s)
        if self._target is None:
            # the target model starts where the plant is: e(0) = 0
            self._target = np.array([self._z, psi_rad, r_rad_s])
        z_hat, psi_hat, r_hat = (float(v) for v in self._target)
        e = np.array([self._z - z_hat, wrap_pi(psi_rad - psi_hat), r_rad_s - r_hat])
        f_hat_arr, ediag = self.estimator.step(dt_s, e)
        f_hat = float(f_hat_arr[0])

        eps = wrap_pi(psi_d_rad - psi_rad)
        eps_hat = wrap_pi(psi_d_rad - psi_hat)
        x_a = np.array([self._z, -eps, r_rad_s])
        x_hat_a = np.array([z_hat, -eps_hat, r_hat])
        u_bc = float(self._k @ x_a)  # (157)
        r_target = float(self._k @ x_hat_a) - self._bpe * f_hat  # r(t) of (176)
        u = r_target + float(self._f @ e)  # (162), = u_bc + u_ad of (177)
        u_max = self.params.max_moment_nm
        tau = min(u_max, max(-u_max, u))
        saturated = tau != u

        # target model (161) over one period: r + B^+E f_hat, plus the saturation deficit
        tau_hat = r_target + self._bpe * f_hat + (tau - u)
        x_next = self._phi @ np.array([psi_hat, r_hat]) + self._gam[:, 0] * tau_hat
        k_e, lim = float(self._k[0]), self.params.integral_limit_rad_s
        freeze = saturated and k_e * eps * u > 0.0
        z_new = self._z if freeze else min(lim, max(-lim, self._z + eps * dt_s))
        z_hat_new = z_hat if freeze else min(lim, max(-lim, z_hat + eps_hat * dt_s))
        self._z = z_new
        self._target = np.array([z_hat_new, wrap_pi(float(x_next[0])), float(x_next[1])])
        self._last = tau
        return tau, {
            "tau_r_nm": tau,
            "u_bc_nm": u_bc,
            "u_ad_nm": u - u_bc,
            "f_hat_nm": f_hat,
            "heading_error_rad": eps,
            "e_z": float(e[0]),
            "e_psi_rad": float(e[1]),
            "e_r_rad_s": float(e[2]),
            "saturated": float(saturated),
            "projection_active": ediag["projection_active"],
            "input_valid": 1.0,
        }


@dataclass(frozen=True)
class AftcDesign:
    """Our design choices for the 4.3 gains (the thesis gives none).

    K by Theorem 5 ((98)-(99), ``synthesize_tracking``) with Bryson's rule
    Q = diag(1/z_max^2, 1/psi_max^2, 1/r_max^2), R = 1/u_max^2 and gamma minimised
    (reference channel G_a). F and P = X_a^{-1} by (165) (``error_feedback_gain``) with
    every pole of A_a + B_a F at Re <= -``f_decay_per_s``. k_P, k_D of (166) put the
    slowest pole of the linear error/estimate loop (``estimation_poles``) near -0.9 1/s,
    so a step fault is estimated to 10 % in about 2.3 / 0.9 = 2.6 s; the fault
    interval of the projection is +-u_max (a larger fault cannot be compensated).
    """

    z_max_rad_s: float = 1.0
    psi_max_rad: float = math.radians(30.0)
    r_max_rad_s: float = math.radians(20.0)
    f_decay_per_s: float = 1.0
    k_p: float = 30.0
    k_d: float = 0.3


def design_gains(model: NomotoModel, u_max_nm: float, design: AftcDesign = AftcDesign(),
                 cache: SynthesisCache | None = None) -> AftcGains:
    """K (Theorem 5), F and P ((165)) for the augmented Nomoto model; SynthesisError when a design fails.

    With ``cache`` the LMI solutions are read from / stored on disk, keyed by their inputs.
    """
    aug = model.augmented()
    q = np.diag([1.0 / design.z_max_rad_s**2, 1.0 / design.psi_max_rad**2, 1.0 / design.r_max_rad_s**2])
    r = np.array([[1.0 / u_max_nm**2]])
    problem = TrackingProblem(aug.a, aug.b, aug.g, q, r, gamma=None)
    if cache is None:
        k = synthesize_tracking(problem).K
        ef = error_feedback_gain(aug.a, aug.b, decay_rate_per_s=design.f_decay_per_s)
    else:
        k = cache.tracking(problem).K
        ef = cache.error_feedback(aug.a, aug.b, decay_rate_per_s=design.f_decay_per_s)
    gains = AftcGains.from_arrays(k, ef.F, ef.P)
    gains.check(model)
    return gains
