"""The fixed-wing inner loop as the direct adaptive FTC of section 5.2.2 (``fw-mrac``, ``fw-mrac-classic``).

:class:`FwMracServo` flies the law of :mod:`uvpilot.control.mrac_ftc` ((233), (246)-(255),
Theorem 12) on the fixed-wing model (232): the baseline gain K_s0 is the ``fw-lqr`` gain
(Remark 15) with its sign turned to this law's ``u = K x_a`` (fw-lqr writes ``u = -K x_a``),
the state is the one fw-lqr sees (heading and altitude measured from their commands, the
errors clipped, the integrals held while one is clipped: :mod:`uvpilot.control.fixedwing_tracking`),
so with no fault and no saturation the first command is fw-lqr's. ``mu_modification=False`` is the classic direct adaptive FTC
the thesis compares against (no virtual bound, no modified reference model).

Design rule (written down before any fault case was flown; docs/thesis-deviations.md,
"Fixed-wing inner loop"): the thesis gives no numbers, so

* P solves (255) with Q = the fw-lqr Bryson weight of the augmented state (so e^T P e is in
  the same normalised units as the LQR's cost);
* every adaptation rate is set so that the adaptive loop's time constant is
  ``T_ad = 2 tau_slow``, twice the slowest time constant of the reference model A_m (the
  estimates move on a time scale where the reference model has settled). For a gain error
  dK acting on a regressor w of size |w|, e ~ -A_m^-1 B_a dK w and dK' ~ gamma M dK |w|^2 with
  M = sym(-B_a^T P A_m^-1 B_a); so ``gamma = 1 / (T_ad lambda_max(M) |w_max|^2)`` with
  |w_max| the Bryson excursion of the regressor: the augmented state for Gamma_s = gamma_s I,
  the reference [speed excursion, course-error clip, altitude-error clip] for gamma_1, 1 for
  gamma_2 and the input limit vector for gamma_3;
* dv = 0.1 u_max on every input (v_max = 22.5 deg for the +-25 deg surfaces, 0.9 of its range for
  the throttle);
* mu from the loop's need for gain: beyond v_max, (248) passes only the fraction
  g = 1 / (1 + mu) of a growing demand, so an input held there is a loop gain reduced to g.
  g_c is the smallest such gain on any one input for which A_a + B_a D K_s0 (D = I with g on
  that input) stays Hurwitz (the worst input: the aileron, for thesis-5.3 at fw-lqr's weights;
  :func:`critical_gain`); g is midway between g_c and 1 (no modification), mu = 1 / g - 1.
  Lavretsky and Hovakimyan (2007): a larger mu keeps the command nearer the virtual bound;
  a first rule, mu = u_max / dv = 10 (the real limit reached only at a demand of twice it),
  lost the aircraft on a 20 deg course step with no fault (g = 1/11: the roll loop of
  A_a + B_a D K_s0 has a pole at +5.4 /s), which is why the rule was changed, before any
  fault case was flown;
* projection (Remark 16): each estimate stays within ``|K_s0|_F`` (Frobenius) of its start.

References
----------
Thesis 5.1.2, 5.2.2, Remark 15, Theorem 12. E. Lavretsky, N. Hovakimyan, "Stable adaptation in
the presence of input constraints", Systems & Control Letters 56 (2007).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uvpilot.control.angles import wrap_pi
from uvpilot.control.fixedwing_tracking import TrackingClip
from uvpilot.control.mrac_ftc import DirectAdaptiveFtc, MracDesign, MracParams
from uvpilot.models.fixedwing import N_INPUTS, N_OUTPUTS, FixedWingParams

__all__ = ["FwMracRule", "FwMracServo", "critical_gain", "design_rule"]

_I_PSI, _I_H = 8, 9
_N_INTEGRALS = N_OUTPUTS


@dataclass(frozen=True)
class FwMracRule:
    """The stated rule's three numbers (module docstring)."""

    adaptation_time_multiple: float = 2.0   # T_ad / tau_slow
    margin_fraction: float = 0.1            # dv / u_max
    bound_multiple: float = 1.0             # projection bound / |K_s0|_F

    def __post_init__(self) -> None:
        for name in ("adaptation_time_multiple", "margin_fraction", "bound_multiple"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if self.margin_fraction >= 1.0:
            raise ValueError(f"margin_fraction must be < 1, got {self.margin_fraction!r}")


def critical_gain(design: MracDesign) -> float:
    """The smallest loop gain g on any one input for which A_a + B_a D K_s0 stays Hurwitz (worst input)."""
    m = design.n_inputs

    def stable(j: int, g: float) -> bool:
        D = np.eye(m)
        D[j, j] = g
        return bool(np.linalg.eigvals(design.A_a + design.B_a @ D @ design.K_s0).real.max() < 0)

    worst = 0.0
    for j in range(m):
        if stable(j, 0.0):
            continue
        lo, hi = 0.0, 1.0
        for _ in range(40):  # bisection to 1e-12
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if stable(j, mid) else (mid, hi)
        worst = max(worst, hi)
    return worst


def design_rule(design: MracDesign, u_max: np.ndarray, excursions: np.ndarray, reference_max: np.ndarray,
                mu_modification: bool, rule: FwMracRule = FwMracRule()) -> MracParams:
    """The adaptation rates, dv, mu and projection bound of the module docstring's rule."""
    slowest = float(-np.linalg.eigvals(design.A_m).real.max())
    t_ad = rule.adaptation_time_multiple / slowest
    M = -design.B_a.T @ design.P @ np.linalg.solve(design.A_m, design.B_a)
    lam = float(np.linalg.eigvalsh(0.5 * (M + M.T)).max())
    u_max = np.asarray(u_max, dtype=float).reshape(N_INPUTS)

    def rate(w_max_sq: float) -> float:
        return 1.0 / (t_ad * lam * w_max_sq)

    dv = rule.margin_fraction * u_max
    g = 0.5 * (1.0 + critical_gain(design))
    return MracParams(u_max=tuple(float(v) for v in u_max), delta_v=tuple(float(v) for v in dv),
                      gamma_s=rate(float(np.sum(np.square(excursions)))),
                      gamma_1=rate(float(np.sum(np.square(reference_max)))),
                      gamma_2=rate(1.0), gamma_3=rate(float(np.sum(np.square(u_max)))),
                      mu=1.0 / g - 1.0, mu_modification=mu_modification,
                      gain_bound=rule.bound_multiple * float(np.linalg.norm(design.K_s0)))


class FwMracServo:
    """(246)-(255) on the tracking model about fw-lqr's gain: the ten states and [dv_d, chi_d, h_d] -> surfaces (rad).

    Parameters
    ----------
    airframe:
        The aircraft.
    dt_s:
        The period it was designed for (that of fw-lqr's gain).
    K_lqr, Q_lqr:
        fw-lqr's gain (``u = -K_lqr x_a``) and its Bryson weight of the augmented state.
    excursions, clip:
        fw-lqr's allowed excursions of the augmented state [z_v, z_chi, z_h, x, h] and its error clips.
    mu_modification:
        True for ``fw-mrac``, False for the classic law ``fw-mrac-classic``.
    """

    def __init__(self, airframe: FixedWingParams, dt_s: float, K_lqr: np.ndarray, Q_lqr: np.ndarray,
                 excursions: np.ndarray, clip: TrackingClip, mu_modification: bool,
                 rule: FwMracRule = FwMracRule()) -> None:
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        self.airframe = airframe
        self.dt_s = float(dt_s)
        self.clip = clip
        A, B, C = airframe.tracking_matrices()
        self.design = MracDesign.with_gain(A, B, C, -np.asarray(K_lqr), Q_lqr)
        excursions = np.asarray(excursions, dtype=float)
        reference_max = np.array([excursions[_N_INTEGRALS], clip.course_error_limit_rad, clip.altitude_error_limit_m])
        self.params = design_rule(self.design, airframe.input_limits, excursions, reference_max, mu_modification, rule)
        self.law = DirectAdaptiveFtc(self.design, self.params)
        self.reset()

    def reset(self) -> None:
        self.law.reset()
        self._offset: tuple[float, float] | None = None  # psi and h of the state less those the law sees

    def step(self, dt_s: float, x: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
        """One period: ``x`` the ten states (v as V - V_trim, psi absolute, h in m up), ``reference``
        [v_d - V_trim, chi_d, h_d]."""
        if abs(dt_s - self.dt_s) > 1e-9:
            raise ValueError(f"this law was designed for dt_s = {self.dt_s:g}, got {dt_s!r}")
        c = self.clip.apply(x, reference)
        xt = c.x
        offset = (float(x[_I_PSI]) - float(xt[_I_PSI]), float(x[_I_H]) - float(xt[_I_H]))
        if self._offset is not None and offset != self._offset:
            shift = np.zeros(_N_INTEGRALS + len(xt))  # the origins of psi and h moved: so do the reference model's
            shift[_N_INTEGRALS + _I_PSI] = -wrap_pi(offset[0] - self._offset[0])
            shift[_N_INTEGRALS + _I_H] = -(offset[1] - self._offset[1])
            self.law.shift_reference(shift)
        self._offset = offset
        u, diag = self.law.step(dt_s, xt, np.array([c.speed_reference, 0.0, 0.0]), hold_integrals=c.clipped)
        z = self.law.augmented_state(xt)[:_N_INTEGRALS]
        out = {"z_v_m": float(z[0]), "z_chi_rad_s": float(z[1]), "z_h_m_s": float(z[2]),
               "course_error_rad": c.course_error_rad, "altitude_error_m": c.altitude_error_m,
               "course_clipped": float(c.course_clipped), "altitude_clipped": float(c.altitude_clipped), **diag}
        return u, out
