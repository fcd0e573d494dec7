"""Fuzzy regulation of the tracking gains of the learning-based FTTC, (103)-(109) and (113).

One two-input, one-output fuzzy system per channel (vertical, longitudinal, lateral)
maps the magnitudes of the tracking error and of its derivative to a regulating
parameter ``T`` in [0, 1], which places the gain between its bounds (113):

1. Fuzzification. ``|e|`` in [0, error_max] and ``|de|`` in [0, d_error_max] are mapped
   affinely onto the universe [-2, 2] of sec. 4.1.3 (``z = -2 + 4 min(|x| / x_max, 1)``),
   where five triangles (103) NL, NS, Z, PS, PL read as "smallest" to "largest".
2. Inference. Rule r of Table 4.2 ("if |e| is A and |de| is B then T is C") fires with
   ``min`` of its two memberships (105); the rules that share a consequent are combined
   with ``max``, giving one activation ``w_j`` per output set Z, S, M, B. Table 4.2 is
   nondecreasing along rows and columns, and T is nondecreasing wherever one input sits
   on a set centre; elsewhere max-min over repeated consequents can make T fall a little
   as an input grows (at most ``(3 - 2 sqrt 2)/6 = 0.029`` for the default sets).
3. Defuzzification. The output sets (104) scaled by their activations (106) are summed
   (107); the centroid of that sum is (108)
   ``T = sum_j w_j C_j S_j / sum_j w_j S_j`` with the area ``S_j = (beta_j^- + beta_j^+)/2``
   and centroid (109) ``C_j = gamma_j + (beta_j^+ - beta_j^-)/3`` of each triangle,
   both exact: the centroid of a triangle is the mean of its three vertices.
4. Gain regulation (113): ``K_bar = K_min + T (K_max - K_min)``.

The membership parameters of one channel are the vector (112): for each input and each
of its five sets ``[b^-, b^+, c]``, then for each output set ``[beta^-, beta^+, gamma]``
(42 numbers); :mod:`uvpilot.fdd.ekf_membership` retunes them online.

References
----------
Thesis section 4.1.2.1, equations (103)-(109); 4.1.2.3, (112)-(113); Table 4.2; 4.1.3.
Z.-Y. Zhao, M. Tomizuka, S. Isaka, "Fuzzy gain scheduling of PID controllers",
IEEE Trans. SMC 23(5), 1993 (the form ``K = K_min + (K_max - K_min) T`` of (113)).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "INPUT_LABELS", "OUTPUT_LABELS", "RULE_TABLE", "UNIVERSE", "OUTPUT_UNIVERSE",
    "N_INPUT_SETS", "N_OUTPUT_SETS", "N_MEMBERSHIP_PARAMS", "CHANNELS",
    "triangle_membership", "triangle_area", "triangle_centroid", "default_membership",
    "split_membership", "check_membership", "normalise_input", "rule_activation", "defuzzify",
    "fuzzy_output", "fuzzy_output_jacobian", "regulated_gain",
    "FuzzyGainParams", "FuzzyGainScheduler",
]

INPUT_LABELS: tuple[str, ...] = ("NL", "NS", "Z", "PS", "PL")
OUTPUT_LABELS: tuple[str, ...] = ("Z", "S", "M", "B")
N_INPUT_SETS = len(INPUT_LABELS)
N_OUTPUT_SETS = len(OUTPUT_LABELS)
N_MEMBERSHIP_PARAMS = 3 * (2 * N_INPUT_SETS + N_OUTPUT_SETS)
UNIVERSE: tuple[float, float] = (-2.0, 2.0)  # both inputs, sec. 4.1.3
OUTPUT_UNIVERSE: tuple[float, float] = (0.0, 1.0)  # T_i in [0, 1] of (113)
CHANNELS: tuple[str, ...] = ("vertical", "longitudinal", "lateral")

# Table 4.2: row = |de(t)| set, column = |e(t)| set, entry = output set.
RULE_TABLE: tuple[tuple[str, ...], ...] = (
    # |e|: NL   NS   Z    PS   PL
    ("Z", "Z", "Z", "S", "M"),  # |de| NL
    ("Z", "Z", "S", "M", "M"),  # |de| NS
    ("Z", "S", "M", "M", "M"),  # |de| Z
    ("S", "S", "M", "B", "B"),  # |de| PS
    ("M", "M", "M", "B", "B"),  # |de| PL
)

_CONSEQUENT = np.array([[OUTPUT_LABELS.index(c) for c in row] for row in RULE_TABLE]).ravel()
_CONSEQUENT.setflags(write=False)
# flat rule indices (row * 5 + column) of the rules behind each output set
_RULES_OF: tuple[tuple[int, ...], ...] = tuple(tuple(int(r) for r in np.flatnonzero(_CONSEQUENT == j))
                                               for j in range(N_OUTPUT_SETS))
_RULES_PAD = np.array([list(r) + [r[0]] * (max(map(len, _RULES_OF)) - len(r)) for r in _RULES_OF])
_RULES_MASK = np.array([[k < len(r) for k in range(_RULES_PAD.shape[1])] for r in _RULES_OF])
_RULES_PAD.setflags(write=False)
_RULES_MASK.setflags(write=False)
_OUT0 = 6 * N_INPUT_SETS  # index of the first output parameter in (112)
_EPS_AREA = 1e-12  # activation-weighted area below which no rule is taken to fire


def triangle_membership(z: ArrayLike, centre: ArrayLike, lower_half_width: ArrayLike,
                        upper_half_width: ArrayLike) -> np.ndarray:
    """Triangle membership (103) / (104), broadcast over all arguments.

    ``1 + (z - c)/b^-`` on ``[c - b^-, c]``, ``1 - (z - c)/b^+`` on ``[c, c + b^+]``,
    0 elsewhere. Half-widths must be > 0.
    """
    d = np.asarray(z, dtype=float) - np.asarray(centre, dtype=float)
    lo = np.asarray(lower_half_width, dtype=float)
    hi = np.asarray(upper_half_width, dtype=float)
    return np.where(d <= 0.0, np.maximum(0.0, 1.0 + d / lo), np.maximum(0.0, 1.0 - d / hi))


def triangle_area(lower_half_width: ArrayLike, upper_half_width: ArrayLike) -> np.ndarray:
    """Area ``S_j`` of a unit-height triangle: ``(beta^- + beta^+) / 2``."""
    return 0.5 * (np.asarray(lower_half_width, dtype=float) + np.asarray(upper_half_width, dtype=float))


def triangle_centroid(modal: ArrayLike, lower_half_width: ArrayLike, upper_half_width: ArrayLike
                      ) -> np.ndarray:
    """Centroid (109) of a triangle: the mean of its vertices, ``gamma + (beta^+ - beta^-)/3``."""
    return np.asarray(modal, dtype=float) + (np.asarray(upper_half_width, dtype=float)
                                             - np.asarray(lower_half_width, dtype=float)) / 3.0


def default_membership() -> np.ndarray:
    """The initial parameters (112) of one channel (our reading of Fig. 4.2).

    Inputs: centres -2, -1, 0, 1, 2 with half-widths 1 (a partition of unity on
    [-2, 2]). Output: Z, S, M, B at 0, 1/3, 2/3, 1 with half-widths 1/3.
    """
    centres = np.linspace(UNIVERSE[0], UNIVERSE[1], N_INPUT_SETS)
    step = centres[1] - centres[0]
    inp = np.column_stack([np.full(N_INPUT_SETS, step), np.full(N_INPUT_SETS, step), centres])
    modal = np.linspace(OUTPUT_UNIVERSE[0], OUTPUT_UNIVERSE[1], N_OUTPUT_SETS)
    ostep = modal[1] - modal[0]
    out = np.column_stack([np.full(N_OUTPUT_SETS, ostep), np.full(N_OUTPUT_SETS, ostep), modal])
    return np.concatenate([inp.ravel(), inp.ravel(), out.ravel()])


def split_membership(theta: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Views of (112) as rows ``[b^-, b^+, c]``: error (5, 3), d_error (5, 3), output (4, 3)."""
    th = np.asarray(theta, dtype=float).reshape(N_MEMBERSHIP_PARAMS)
    n = 3 * N_INPUT_SETS
    return (th[:n].reshape(N_INPUT_SETS, 3), th[n:2 * n].reshape(N_INPUT_SETS, 3),
            th[2 * n:].reshape(N_OUTPUT_SETS, 3))


def check_membership(theta: ArrayLike, name: str = "membership") -> np.ndarray:
    """Validate a parameter vector (112) and return it as a float array of shape (42,).

    Raises ValueError if it has the wrong size, a non-finite entry or a half-width
    <= 0 (a triangle whose left vertex is right of its centre, or vice versa).
    """
    th = np.asarray(theta, dtype=float)
    if th.size != N_MEMBERSHIP_PARAMS:
        raise ValueError(f"{name} must have {N_MEMBERSHIP_PARAMS} entries (112), got {th.size}")
    th = th.reshape(N_MEMBERSHIP_PARAMS).copy()
    if not np.isfinite(th).all():
        raise ValueError(f"{name} must be finite")
    for part in split_membership(th):
        if np.any(part[:, :2] <= 0.0):
            raise ValueError(f"{name}: every half-width must be > 0")
    return th


def normalise_input(value: float, value_max: float) -> float:
    """Map ``|value|`` in [0, value_max] affinely onto the universe [-2, 2], saturating."""
    frac = min(abs(float(value)) / value_max, 1.0)
    return UNIVERSE[0] + (UNIVERSE[1] - UNIVERSE[0]) * frac


def _memberships(theta: np.ndarray, z_error: float, z_d_error: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    e_sets, de_sets, out = split_membership(theta)
    mu_e = triangle_membership(z_error, e_sets[:, 2], e_sets[:, 0], e_sets[:, 1])
    mu_de = triangle_membership(z_d_error, de_sets[:, 2], de_sets[:, 0], de_sets[:, 1])
    return mu_e, mu_de, out


def rule_activation(mu_error: ArrayLike, mu_d_error: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Max-min inference over Table 4.2: the activation of each output set Z, S, M, B.

    Returns ``w`` (4,), ``w_j = max over rules with consequent j of min(mu_e, mu_de)``
    (105), and the flat index ``row * 5 + column`` of the rule that gives each ``w_j``
    (the first on ties).
    """
    mu_e = np.asarray(mu_error, dtype=float).reshape(N_INPUT_SETS)
    mu_de = np.asarray(mu_d_error, dtype=float).reshape(N_INPUT_SETS)
    strength = np.minimum(mu_de[:, None], mu_e[None, :]).ravel()  # (105), rows = |de|
    cand = np.where(_RULES_MASK, strength[_RULES_PAD], -1.0)  # rules of each output set, padded
    winner = _RULES_PAD[np.arange(N_OUTPUT_SETS), np.argmax(cand, axis=1)]  # first on ties
    return strength[winner], winner


def defuzzify(activation: ArrayLike, modal: ArrayLike, lower_half_width: ArrayLike,
              upper_half_width: ArrayLike) -> float:
    """Centroid (108) of the sum (107) of the output triangles scaled by ``activation`` (106).

    Returns NaN when no output set is active.
    """
    w = np.asarray(activation, dtype=float)
    area = triangle_area(lower_half_width, upper_half_width)
    den = float(w @ area)
    if den <= _EPS_AREA:
        return math.nan
    return float(w @ (triangle_centroid(modal, lower_half_width, upper_half_width) * area)) / den


def fuzzy_output(theta: ArrayLike, z_error: float, z_d_error: float) -> float:
    """Crisp output (108) of one channel at universe inputs ``z_error``, ``z_d_error``.

    NaN when no rule fires (possible only after the sets were moved apart).
    """
    mu_e, mu_de, out = _memberships(np.asarray(theta, dtype=float), z_error, z_d_error)
    w, _ = rule_activation(mu_e, mu_de)
    return defuzzify(w, out[:, 2], out[:, 0], out[:, 1])


def _triangle_gradient(z: float, lo: float, hi: float, c: float) -> np.ndarray:
    """d mu / d [b^-, b^+, c] of (103) at ``z`` (one-sided at the kinks)."""
    d = z - c
    if -lo <= d <= 0.0:
        return np.array([-d / lo ** 2, 0.0, -1.0 / lo])
    if 0.0 < d <= hi:
        return np.array([0.0, d / hi ** 2, 1.0 / hi])
    return np.zeros(3)


def fuzzy_output_jacobian(theta: ArrayLike, z_error: float, z_d_error: float
                          ) -> tuple[float, np.ndarray]:
    """Output (108) and its gradient with respect to the 42 parameters (112).

    Analytic: with ``N = sum w_j C_j S_j`` and ``D = sum w_j S_j``,
    ``dT/dw_j = S_j (C_j - T) / D``, ``dw_j`` is the derivative of the single membership
    that wins the max-min of (105), and ``C_j S_j = gamma_j S_j + (beta_j^+2 - beta_j^-2)/6``.
    Exact wherever no two memberships tie and no input sits on a vertex. Returns
    ``(nan, zeros)`` when no rule fires.
    """
    th = np.asarray(theta, dtype=float).reshape(N_MEMBERSHIP_PARAMS)
    mu_e, mu_de, out = _memberships(th, z_error, z_d_error)
    w, winner = rule_activation(mu_e, mu_de)
    lo, hi, gamma = out[:, 0], out[:, 1], out[:, 2]
    area = triangle_area(lo, hi)
    centroid = triangle_centroid(gamma, lo, hi)
    jac = np.zeros(N_MEMBERSHIP_PARAMS)
    den = float(w @ area)
    if den <= _EPS_AREA:
        return math.nan, jac
    y = float(w @ (centroid * area)) / den
    e_sets, de_sets, _ = split_membership(th)
    for j in range(N_OUTPUT_SETS):
        base = _OUT0 + 3 * j
        # d(C S)/d[beta^-, beta^+, gamma] and dS/d[...]
        d_cs = np.array([gamma[j] / 2.0 - lo[j] / 3.0, gamma[j] / 2.0 + hi[j] / 3.0, area[j]])
        jac[base:base + 3] = w[j] * (d_cs - y * np.array([0.5, 0.5, 0.0])) / den
        if w[j] <= 0.0:
            continue
        row, col = divmod(int(winner[j]), N_INPUT_SETS)
        dy_dw = area[j] * (centroid[j] - y) / den
        if mu_e[col] <= mu_de[row]:  # the error membership is the min of (105)
            s, z, base = e_sets[col], z_error, 3 * col
        else:
            s, z, base = de_sets[row], z_d_error, 3 * (N_INPUT_SETS + row)
        jac[base:base + 3] += dy_dw * _triangle_gradient(z, s[0], s[1], s[2])
    return y, jac


def regulated_gain(regulation: ArrayLike, gain_min: ArrayLike, gain_max: ArrayLike) -> np.ndarray:
    """Gain regulation (113): ``K_bar = K_min + T (K_max - K_min)``, T clipped to [0, 1].

    Broadcast elementwise, so a per-channel ``T`` can scale scalar factors or gain
    matrices; the result lies between ``gain_min`` and ``gain_max`` entry by entry.
    """
    t = np.clip(np.asarray(regulation, dtype=float), 0.0, 1.0)
    k_min = np.asarray(gain_min, dtype=float)
    return k_min + t * (np.asarray(gain_max, dtype=float) - k_min)


def _per_channel(name: str, value: float | Sequence[float], n: int) -> tuple[float, ...]:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,):
        raise ValueError(f"{name} must be a number or {n} numbers, got shape {arr.shape}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class FuzzyGainParams:
    """Scaling, gain bounds and initial membership of :class:`FuzzyGainScheduler`.

    Attributes
    ----------
    channels:
        Names of the channels, one fuzzy system each (same rule base, sec. 4.1.3).
    error_max_m, d_error_max_mps:
        Scale factors: the error magnitude (m) and its rate (m/s) that map to the top
        of the universe; larger magnitudes saturate. One number or one per channel.
    gain_min, gain_max:
        Gain factor for T = 0 and T = 1 in (113); 1 is the baseline gain of Theorem 5,
        so the default lets the fuzzy loop at most double it. One or one per channel.
    membership0:
        Initial parameters (112) of every channel (42 numbers).
    """

    channels: tuple[str, ...] = CHANNELS
    error_max_m: float | tuple[float, ...] = 2.0
    d_error_max_mps: float | tuple[float, ...] = 2.0
    gain_min: float | tuple[float, ...] = 1.0
    gain_max: float | tuple[float, ...] = 2.0
    membership0: tuple[float, ...] = field(default_factory=lambda: tuple(default_membership()))

    def __post_init__(self) -> None:
        n = len(self.channels)
        if n == 0:
            raise ValueError("channels must name at least one channel")
        for name in ("error_max_m", "d_error_max_mps", "gain_min", "gain_max"):
            vals = _per_channel(name, getattr(self, name), n)
            if not all(math.isfinite(v) for v in vals):
                raise ValueError(f"{name} must be finite")
            object.__setattr__(self, name, vals)
        if any(v <= 0 for v in self.error_max_m + self.d_error_max_mps):
            raise ValueError("error_max_m and d_error_max_mps must be > 0")
        if any(lo > hi for lo, hi in zip(self.gain_min, self.gain_max)):
            raise ValueError("gain_min must be <= gain_max in every channel")
        object.__setattr__(self, "membership0", tuple(check_membership(self.membership0, "membership0")))


class FuzzyGainScheduler:
    """Per-channel fuzzy regulating parameter T and gain factor (113).

    Parameters
    ----------
    params:
        Scaling, bounds and initial membership; defaults to :class:`FuzzyGainParams`.
    """

    def __init__(self, params: FuzzyGainParams | None = None) -> None:
        self.params = params or FuzzyGainParams()
        self._n = len(self.params.channels)
        self.reset()

    def reset(self) -> None:
        """Restore every channel's membership to ``membership0``."""
        self._theta = np.tile(np.asarray(self.params.membership0), (self._n, 1))

    @property
    def membership(self) -> np.ndarray:
        """Copy of the current parameters (112), shape (channels, 42)."""
        return self._theta.copy()

    def live_membership(self) -> np.ndarray:
        """theta itself, not a copy: a compiled twin's step advances it in place. :meth:`reset` and
        :meth:`set_membership` replace it, so take it again after either."""
        return self._theta

    def set_membership(self, theta: ArrayLike) -> None:
        """Replace the parameters of all channels, shape (channels, 42) (e.g. from the EKF)."""
        th = np.asarray(theta, dtype=float)
        if th.shape != (self._n, N_MEMBERSHIP_PARAMS):
            raise ValueError(f"theta must have shape ({self._n}, {N_MEMBERSHIP_PARAMS}), got {th.shape}")
        self._theta = np.array([check_membership(row, f"theta[{i}]") for i, row in enumerate(th)])

    def inputs(self, error: ArrayLike, d_error: ArrayLike) -> np.ndarray:
        """Universe coordinates ``[z_e, z_de]`` of each channel, shape (channels, 2)."""
        e = np.asarray(error, dtype=float).reshape(self._n)
        de = np.asarray(d_error, dtype=float).reshape(self._n)
        p = self.params
        return np.array([[normalise_input(e[i], p.error_max_m[i]), normalise_input(de[i], p.d_error_max_mps[i])]
                         for i in range(self._n)])

    def step(self, error: ArrayLike, d_error: ArrayLike) -> tuple[np.ndarray, dict[str, Any]]:
        """Gain factor of each channel for the tracking error and its derivative.

        Parameters
        ----------
        error, d_error:
            Per-channel tracking error (m) and its time derivative (m/s).

        Returns
        -------
        gain:
            (113) per channel, within ``[gain_min, gain_max]``.
        diagnostics:
            ``regulation`` (T per channel), ``z`` (universe inputs), ``fallback``
            (True where an input was not finite or no rule fired; T = 0 there, the
            baseline gain).
        """
        e = np.asarray(error, dtype=float).reshape(self._n)
        de = np.asarray(d_error, dtype=float).reshape(self._n)
        ok = np.isfinite(e) & np.isfinite(de)
        z = self.inputs(np.where(ok, e, 0.0), np.where(ok, de, 0.0))
        t = np.array([fuzzy_output(self._theta[i], z[i, 0], z[i, 1]) if ok[i] else math.nan
                      for i in range(self._n)])
        fallback = ~np.isfinite(t)
        t = np.where(fallback, 0.0, t)
        gain = regulated_gain(t, self.params.gain_min, self.params.gain_max)
        return gain, {"regulation": np.clip(t, 0.0, 1.0), "z": z, "fallback": fallback}
