"""LMI synthesis of integral-augmented state-feedback tracking gains.

One core routine, :func:`synthesize_tracking`, designs ``u = K x`` for
``x' = A x + B u + G w`` with an LQ cost bound (Q, R), an H-infinity bound gamma
on the map from ``w`` to ``z = [Q^1/2 x; R^1/2 u]`` and, optionally, bounds on
linear functions of the state and command that hold on an invariant ellipsoid.
It covers Theorem 5 ((98)-(99), no bounds), Theorem 2 ((54)-(57)) and
Theorem 6 ((128)-(130)). :func:`synthesize_polytopic` is the vertex version of
Theorem 9 ((188)-(189)), :func:`error_feedback_gain` the stabilising gain of
Theorem 7 (143) / Theorem 8 (165), and :func:`bounding_box_weights` the
scheduling weights of (194), (226).

How to use it (the 3.2 controller, for example)::

    Aa, Ba, Ga, Ca = augment_integral(A, B, G, C)          # (48): x_a = [int eps; x]
    Ab, Bb, Gb = augment_actuator(Aa, Ba, Ga, W1, W2)      # (49): xb = [x_a; u]
    n_b, m = Bb.shape
    first_u = Aa.shape[0]
    bounds = (actuator_amplitude_bounds(first_u, [rad(35)], n_b, m)
              + actuator_rate_bounds(first_u, W1, W2, [rad(20)], n_b)
              + (state_bound(yaw_rate_index, rad(20), n_b, m),))
    gain = synthesize_tracking(TrackingProblem(
        Ab, Bb, Gb, Q, R, gamma=None, bounds=bounds, r_max=1.0,
        initial_states=X0,                                 # rows the ellipsoid must hold
        feedback_states=tuple(range(first_u))))            # Theorem 2: actuator not fed back
    u_c = gain.K @ xb

Cache the result with :class:`uvpilot.control.synthesis_cache.SynthesisCache`
(``cache.tracking(problem)``): a cold solve takes 0.05-10 s, a cached load milliseconds.

How it is solved: in coordinates scaled by the Riccati solution's diagonal, which keeps the
solver accurate when P spans decades; every result is checked in the original coordinates.
The conic solver is CVXOPT, then Clarabel, then SCS, each tried when the one before fails
(:func:`_solve`; CVXOPT's Newton system is the size of the free variables, Clarabel's the
size of the cones, so on these dense LMIs CVXOPT is several times faster; its Newton system is
built from G's nonzeros, :mod:`uvpilot.control.sdp_kkt`, where the problem has no equality
constraints). With bounds the
final problem is solved straight away; only when it fails does a phase-1 problem (the least
common relaxation sigma of the limits) run, to rescale by its P and retry or, when
sigma > 1, to name the limits that cannot be met and the least value each could have.
:func:`count_solves` counts the solves (none when a design comes from the cache).

Sign convention: ``u = K x`` (K is negative-feedback already: for a double
integrator K has negative entries), as in (50), (95), (157).

The standard results implemented (Boyd, El Ghaoui, Feron, Balakrishnan 1994,
"Linear Matrix Inequalities in System and Control Theory", sections 7.2.3 and
7.5.1 and chapter 6), with X = P^-1 and Y = K X:

* performance, (54)/(60)/(98)/(128), written with -gamma^2 I::

      [[A X + B Y + (A X + B Y)^T, G, Y^T R^1/2, X Q^1/2],
       [*, -gamma^2 I, 0, 0], [*, *, -I, 0], [*, *, *, -I]] < 0

  equivalent to (59)/(100): (A+BK)^T P + P (A+BK) + K^T R K + Q + gamma^-2 P G G^T P < 0,
  which gives J <= x0^T P x0 + gamma^2 int w^T w, (58)/(97);
* cost bound Z >= P via [[Z, I], [I, X]] >= 0 (99), minimising trace(Z W0);
* with gamma=None the objective is trace(W0 Z) + gamma_weight gamma^2 (gamma alone
  has no attained minimum in general);
* a bound |(F + H K) x| <= phi on the ellipsoid E = {x : x^T P x <= r_max^2}:
  ``[[phi^2 / r_max^2, F X + H Y], [*, X]] >= 0`` (the standard form of (55)-(57),
  (129)-(130)). E is invariant when w = 0 (V = x^T P x decreases), so a trajectory
  that starts in E keeps every bound for all time; with a disturbance, it keeps
  them while x0^T P x0 + gamma^2 int w^T w <= r_max^2. Rows of ``initial_states``
  must lie in E (x0^T P x0 <= r_max^2); r_max is in units of sqrt(LQ cost).
* Theorem 2's structure (K zero on some states): a symmetric X = [[X11, 0], [X21, X22]]
  has X21 = 0, and a block-diagonal X cannot certify a loop whose input reaches the
  marginal modes only through the excluded states (an actuator in front of an
  integrator). Such problems are solved by a local descent on the certified cost
  (see :func:`synthesize_tracking`).
"""

from __future__ import annotations

import contextlib

import math
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, replace
from typing import Any, Literal, Mapping, Sequence

import numpy as np

from uvpilot.errors import SynthesisError

__all__ = [
    "SYNTHESIS_VERSION",
    "GAMMA_MAX",
    "augment_integral",
    "augment_actuator",
    "LinearBound",
    "state_bound",
    "command_bound",
    "actuator_amplitude_bounds",
    "actuator_rate_bounds",
    "BoundMargin",
    "TrackingProblem",
    "TrackingGain",
    "synthesize_tracking",
    "riccati_tracking",
    "ErrorFeedbackGain",
    "error_feedback_gain",
    "PolytopicProblem",
    "PolytopicGain",
    "synthesize_polytopic",
    "bounding_box_vertices",
    "bounding_box_weights",
    "schedule_gain",
    "SolveCount",
    "count_solves",
]

#: Bumped whenever a change here can change a result; part of every cache key.
SYNTHESIS_VERSION = "4"

#: A free gamma (gamma=None) is searched in (0, GAMMA_MAX]; beyond it the H-infinity part is void.
GAMMA_MAX = 1e4

# Strictness of "< 0": the LMIs are imposed as <= -_EPS I (scaled by the data).
_EPS = 1e-7
_ILL_POSED_HINT = ("check that the limits can be met and that initial_states span every state direction "
                   "(an unanchored direction lets the ellipsoid flatten without limit)")
# Relative tolerance of the post-solve checks (solver accuracy is ~1e-8).
_CHECK_RTOL = 1e-4
# Conic solvers tried in this order when a problem names none (those installed).
_SOLVER_ORDER = ("CVXOPT", "CLARABEL", "SCS")


@dataclass
class SolveCount:
    """How many solves ran inside one :func:`count_solves` block.

    ``conic``: calls of a conic (LMI) solver, one per convex problem whatever the fallbacks;
    ``riccati``: designs by the Riccati route (:func:`riccati_tracking`).
    """

    conic: int = 0
    riccati: int = 0

    @property
    def total(self) -> int:
        return self.conic + self.riccati


# the counters of the count_solves blocks entered in this context (none outside one)
_COUNTERS: ContextVar[tuple[SolveCount, ...]] = ContextVar("uvpilot_synthesis_solve_counters", default=())


@contextmanager
def count_solves() -> Iterator[SolveCount]:
    """Count the solves of every design made inside the block (in this thread or task; nested blocks
    each count). A design read from :class:`~uvpilot.control.synthesis_cache.SynthesisCache` counts none.

    Example::

        with count_solves() as n:
            SynthesisCache().tracking(problem)
        n.total   # 0 when it was cached
    """
    counter = SolveCount()
    token = _COUNTERS.set(_COUNTERS.get() + (counter,))
    try:
        yield counter
    finally:
        _COUNTERS.reset(token)


# --------------------------------------------------------------------------- helpers


def _matrix(name: str, value: Any, rows: int | None = None, cols: int | None = None) -> np.ndarray:
    """A finite float 2-D array, or SynthesisError/ValueError naming ``name``."""
    arr = np.array(value, dtype=float, ndmin=2)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D matrix, got shape {arr.shape}")
    if rows is not None and arr.shape[0] != rows:
        raise ValueError(f"{name} must have {rows} rows, got shape {arr.shape}")
    if cols is not None and arr.shape[1] != cols:
        raise ValueError(f"{name} must have {cols} columns, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise SynthesisError(f"{name} has non-finite entries (NaN or inf)")
    arr.setflags(write=False)
    return arr


def _frozen(arr: np.ndarray) -> np.ndarray:
    """A read-only C-ordered float copy. C order whatever the solve left (``solve(X.T, Y.T).T`` is
    Fortran-ordered): a design read back from the cache is C-ordered, so a solved one must be too, or the
    products a law forms with it (BLAS, which sums in memory order) would differ by an ulp between a cold
    and a cached start, and the compiled kernels would need a second signature for it."""
    arr = np.array(arr, dtype=float, order="C")
    arr.setflags(write=False)
    return arr


def augment_integral(
    A: Any, B: Any, G: Any | None, C: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Integral augmentation (48)/(94)/(122)/(156)/(182).

    With the tracking error ``eps = y_ref - C x`` and ``x_a = [int eps; x]``::

        x_a' = Aa x_a + Ba u + Ga w_a,  w_a = [w; y_ref],  y_a = Ca x_a
        Aa = [[0, -C], [0, A]],  Ba = [[0], [B]],  Ga = [[0, I], [G, 0]],  Ca = [[I, 0], [0, C]]

    Parameters
    ----------
    A, B:
        Plant matrices, (n, n) and (n, m).
    G:
        Disturbance input (n, r), or None for no disturbance (r = 0).
    C:
        Tracked outputs (l, n); a selector such as S_x of (122)/(156) is folded in here.

    Returns
    -------
    Aa (l+n, l+n), Ba (l+n, m), Ga (l+n, r+l), Ca (2l, l+n). State ordering:
    the l integrals first (in the row order of C), then x.
    """
    A = _matrix("A", A)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    B = _matrix("B", B, rows=n)
    G = np.zeros((n, 0)) if G is None else _matrix("G", G, rows=n)
    C = _matrix("C", C, cols=n)
    l, m, r = C.shape[0], B.shape[1], G.shape[1]
    Aa = np.block([[np.zeros((l, l)), -C], [np.zeros((n, l)), A]])
    Ba = np.vstack([np.zeros((l, m)), B])
    Ga = np.block([[np.zeros((l, r)), np.eye(l)], [G, np.zeros((n, l))]])
    Ca = np.block([[np.eye(l), np.zeros((l, n))], [np.zeros((l, l)), C]])
    return _frozen(Aa), _frozen(Ba), _frozen(Ga), _frozen(Ca)


def augment_actuator(
    Aa: Any, Ba: Any, Ga: Any, W1: Any, W2: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Actuator-extended system (49): the actuator position u becomes a state.

    The actuator of (42)-(43) is ``u' = -W1 u + W2 u_c`` (W1 = diag(a_i),
    W2 = diag(b_i)); the plant sees its position u, the controller commands u_c::

        xb = [x_a; u],  xb' = Ab xb + Bb u_c + Gb w_a
        Ab = [[Aa, Ba], [0, -W1]],  Bb = [[0], [W2]],  Gb = [[Ga], [0]]

    Returns
    -------
    Ab (N+m, N+m), Bb (N+m, m), Gb (N+m, r'), with N = Aa's size. The actuator
    states are the last m, in input order; the first is at index N.
    """
    Aa = _matrix("Aa", Aa)
    N = Aa.shape[0]
    Ba = _matrix("Ba", Ba, rows=N)
    Ga = _matrix("Ga", Ga, rows=N)
    m = Ba.shape[1]
    W1 = _matrix("W1", W1, rows=m, cols=m)
    W2 = _matrix("W2", W2, rows=m, cols=m)
    Ab = np.block([[Aa, Ba], [np.zeros((m, N)), -W1]])
    Bb = np.vstack([np.zeros((N, m)), W2])
    Gb = np.vstack([Ga, np.zeros((m, Ga.shape[1]))])
    return _frozen(Ab), _frozen(Bb), _frozen(Gb)


# --------------------------------------------------------------------------- bounds


@dataclass(frozen=True, eq=False)
class LinearBound:
    """The bound ``|(F + H K) x| <= limit`` for every x in the invariant ellipsoid.

    ``F`` (n,) and ``H`` (m,) are rows: a state bound has H = 0, a command bound
    F = 0, an actuator rate bound F = -a_i e_u_i and H = b_i e_i ((43), (56)).
    ``kind`` ("state", "command", "rate", "amplitude" or any word) and ``name``
    only make error messages and margins readable.
    """

    name: str
    F: np.ndarray
    H: np.ndarray
    limit: float
    kind: str = "state"

    def __post_init__(self) -> None:
        object.__setattr__(self, "F", _frozen(np.ravel(np.asarray(self.F, dtype=float))))
        object.__setattr__(self, "H", _frozen(np.ravel(np.asarray(self.H, dtype=float))))
        if not (math.isfinite(self.limit) and self.limit > 0):
            raise SynthesisError(f"bound {self.name!r}: limit must be finite and > 0, got {self.limit}")
        if not (np.isfinite(self.F).all() and np.isfinite(self.H).all()):
            raise SynthesisError(f"bound {self.name!r} has non-finite coefficients")

    def row(self, K: np.ndarray) -> np.ndarray:
        """The row ``F + H K`` whose product with x is bounded."""
        return self.F + self.H @ K


def state_bound(index: int, limit: float, n_states: int, n_inputs: int, name: str | None = None) -> LinearBound:
    """``|x_index| <= limit`` ((46)-(47), (57)); e.g. the yaw rate."""
    F = np.zeros(n_states)
    F[index] = 1.0
    return LinearBound(name or f"state {index}", F, np.zeros(n_inputs), float(limit), "state")


def command_bound(index: int, limit: float, n_states: int, n_inputs: int, name: str | None = None) -> LinearBound:
    """``|u_c,index| = |K_index x| <= limit``: the commanded input itself (no actuator state)."""
    H = np.zeros(n_inputs)
    H[index] = 1.0
    return LinearBound(name or f"command {index}", np.zeros(n_states), H, float(limit), "command")


def actuator_amplitude_bounds(
    first_actuator_state: int, limits: Sequence[float], n_states: int, n_inputs: int
) -> tuple[LinearBound, ...]:
    """``|u_i| <= phi_d,i`` on the actuator states of (49) ((45), (55)/(129))."""
    return tuple(
        LinearBound(f"actuator {i} amplitude", _unit(n_states, first_actuator_state + i), np.zeros(n_inputs),
                    float(lim), "amplitude")
        for i, lim in enumerate(limits)
    )


def actuator_rate_bounds(
    first_actuator_state: int, W1: Any, W2: Any, limits: Sequence[float], n_states: int
) -> tuple[LinearBound, ...]:
    """``|u_r,i| = |b_i u_c,i - a_i u_i| <= phi_r,i`` ((43)-(45), (56)/(130)), u_c = K xb."""
    W1 = np.asarray(W1, dtype=float)
    W2 = np.asarray(W2, dtype=float)
    m = W1.shape[0]
    out = []
    for i, lim in enumerate(limits):
        F = np.zeros(n_states)
        F[first_actuator_state:first_actuator_state + m] = -W1[i, :]
        out.append(LinearBound(f"actuator {i} rate", F, W2[i, :].copy(), float(lim), "rate"))
    return tuple(out)


def _unit(n: int, i: int) -> np.ndarray:
    e = np.zeros(n)
    e[i] = 1.0
    return e


@dataclass(frozen=True)
class BoundMargin:
    """How a bound fares on the ellipsoid: ``worst_case = r_max sqrt(c X c^T)``, c = F + H K."""

    name: str
    kind: str
    limit: float
    worst_case: float

    @property
    def margin(self) -> float:
        """``limit - worst_case`` (>= 0 when the bound is guaranteed)."""
        return self.limit - self.worst_case


# --------------------------------------------------------------------------- problems and results


@dataclass(frozen=True, eq=False)
class TrackingProblem:
    """A state-feedback design ``u = K x`` for ``x' = A x + B u + G w``.

    Parameters
    ----------
    A, B, G:
        (n, n), (n, m), (n, r); usually the outputs of :func:`augment_integral`
        (and :func:`augment_actuator`). G None: no H-infinity channel (Theorem 5
        with gamma -> inf, pure LQ).
    Q, R:
        LQ weights (53)/(92), Q (n, n) >= 0, R (m, m) > 0.
    gamma:
        H-infinity bound on ``w -> z = [Q^1/2 x; R^1/2 u]``. None: free, and the
        objective becomes trace(W0 Z) + gamma_weight gamma^2 (minimising gamma alone
        is ill-posed: the H-infinity infimum is often reached only as the gain grows
        without bound). A free gamma is searched in (0, GAMMA_MAX].
    bounds:
        Amplitude, rate and state bounds (:class:`LinearBound`) on the ellipsoid
        ``x^T P x <= r_max^2``.
    r_max:
        The "radius" of that ellipsoid (Theorem 2's r_max), > 0. It is in units of
        sqrt(cost): x^T P x is the certified LQ cost-to-go, so E holds the states
        whose cost bound is below r_max^2. Scaling Q and R by 1/rho leaves the LQ
        gain unchanged and lets E grow by sqrt(rho).
    initial_states:
        (k, n) states that must lie in the ellipsoid (Boyd 7.2.3: x0^T P x0 <= r_max^2),
        e.g. the worst initial errors and reference steps. Without them nothing
        anchors the ellipsoid's size and it may shrink until any limit holds, so
        the bounds are then guaranteed only inside a possibly small set (check
        :meth:`TrackingGain.in_ellipsoid`); with them a limit can be infeasible.
        Let them span every direction (include each axis at its expected size):
        along a direction no initial state anchors, the ellipsoid can flatten
        without limit, the optimum is not attained and the solver fails.
    feedback_states:
        Indices of the states K may use (Theorem 2's X = [[X11, 0], [0, X22]],
        Y = [Y1, 0]); None: all.
    cost_weight:
        W0 (n, n) >= 0 of the objective trace(W0 Z), Z >= P. None: with initial
        states, their mean x0 x0^T plus 1e-3 of its mean diagonal times I (the cost
        bound averaged over the initial states, well scaled whatever the units);
        without, the identity (Remark 1/6's min trace(Z)).
    solver:
        "CVXOPT", "CLARABEL" or "SCS"; None: those installed, in that order, the next when one fails.
    method:
        "auto": the Riccati route (:func:`riccati_tracking`) where the problem has a Riccati
        form (no bounds, no initial states, every state fed back), else the LMIs; "lmi": the LMIs always (the
        check of the Riccati route); "riccati": the Riccati route or an error.
    """

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray | None
    Q: np.ndarray
    R: np.ndarray
    gamma: float | None = None
    bounds: tuple[LinearBound, ...] = ()
    r_max: float = 1.0
    initial_states: np.ndarray | None = None
    feedback_states: tuple[int, ...] | None = None
    cost_weight: np.ndarray | None = None
    gamma_weight: float = 1.0
    solver: str | None = None
    method: str = "auto"

    def __post_init__(self) -> None:
        A = _matrix("A", self.A)
        n = A.shape[0]
        if A.shape != (n, n):
            raise ValueError(f"A must be square, got shape {A.shape}")
        B = _matrix("B", self.B, rows=n)
        m = B.shape[1]
        G = None if self.G is None else _matrix("G", self.G, rows=n)
        if G is not None and G.shape[1] == 0:
            G = None
        Q = _matrix("Q", self.Q, rows=n, cols=n)
        R = _matrix("R", self.R, rows=m, cols=m)
        _check_weights(Q, R)
        W0 = None if self.cost_weight is None else _matrix("cost_weight", self.cost_weight, rows=n, cols=n)
        for name, value in (("A", A), ("B", B), ("G", G), ("Q", Q), ("R", R), ("cost_weight", W0)):
            object.__setattr__(self, name if name != "cost_weight" else "cost_weight", value)
        if self.gamma is not None and not (math.isfinite(self.gamma) and self.gamma > 0):
            raise SynthesisError(f"gamma must be finite and > 0 (or None to minimise it), got {self.gamma}")
        if not (math.isfinite(self.r_max) and self.r_max > 0):
            raise SynthesisError(f"r_max must be finite and > 0, got {self.r_max}")
        if not (math.isfinite(self.gamma_weight) and self.gamma_weight > 0):
            raise ValueError(f"gamma_weight must be finite and > 0, got {self.gamma_weight}")
        bounds = tuple(self.bounds)
        for b in bounds:
            if b.F.shape != (n,) or b.H.shape != (m,):
                raise ValueError(f"bound {b.name!r}: F must have {n} and H {m} entries, got {b.F.shape}, {b.H.shape}")
        object.__setattr__(self, "bounds", bounds)
        if self.initial_states is not None:
            x0 = _matrix("initial_states", self.initial_states, cols=n)
            object.__setattr__(self, "initial_states", x0)
            if self.cost_weight is None:
                W = x0.T @ x0 / x0.shape[0]
                W = W + 1e-3 * max(float(np.trace(W)) / n, 1e-12) * np.eye(n)
                object.__setattr__(self, "cost_weight", _frozen(W))
        if self.feedback_states is not None:
            fs = tuple(sorted({int(i) for i in self.feedback_states}))
            if not fs or fs[0] < 0 or fs[-1] >= n:
                raise ValueError(f"feedback_states must be indices in [0, {n}), got {self.feedback_states}")
            object.__setattr__(self, "feedback_states", fs)
        if self.solver not in (None, *_SOLVER_ORDER):
            raise ValueError(f"solver must be one of {', '.join(_SOLVER_ORDER)} or None, got {self.solver!r}")
        if self.method not in ("auto", "lmi", "riccati"):
            raise ValueError(f"method must be 'auto', 'lmi' or 'riccati', got {self.method!r}")

    @property
    def has_riccati_form(self) -> bool:
        """No bounds, no initial states to hold and every state fed back: Theorem 5 / the LQ problem,
        whose optimum is an ARE's solution (initial states add x0^T P x0 <= r_max^2, which may bind)."""
        full = self.feedback_states is None or len(self.feedback_states) == self.n_states
        return not self.bounds and self.initial_states is None and full

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.B.shape[1]

    def cache_payload(self) -> dict[str, Any]:
        """Everything the result depends on, for :mod:`uvpilot.control.synthesis_cache`."""
        return {
            "kind": "tracking",
            "A": self.A, "B": self.B, "G": self.G, "Q": self.Q, "R": self.R,
            "gamma": self.gamma, "r_max": self.r_max, "gamma_weight": self.gamma_weight,
            "initial_states": self.initial_states, "feedback_states": self.feedback_states, "cost_weight": self.cost_weight,
            "solver": self.solver, "method": self.method,
            "bounds": [{"name": b.name, "kind": b.kind, "F": b.F, "H": b.H, "limit": b.limit} for b in self.bounds],
        }


@dataclass(frozen=True, eq=False)
class TrackingGain:
    """Result of :func:`synthesize_tracking`.

    ``K`` (m, n) with u = K x; ``P = X^-1`` the Lyapunov/cost matrix; ``Z >= P`` the
    cost-bound matrix of (99); ``gamma`` the certified H-infinity bound (None when
    the problem has no G); ``eigenvalues`` of A + B K; ``solver`` the one that
    produced it; ``margins`` one :class:`BoundMargin` per bound; ``lmi_residual``
    the largest eigenvalue of the Riccati form (59), relative to ||Q|| + ||K^T R K|| + 1
    (negative when the LMI holds).
    """

    K: np.ndarray
    P: np.ndarray
    X: np.ndarray
    Z: np.ndarray
    gamma: float | None
    r_max: float
    eigenvalues: np.ndarray
    solver: str
    margins: tuple[BoundMargin, ...]
    lmi_residual: float

    def cost_bound(self, x0: Any, w_energy: float = 0.0) -> float:
        """Upper bound (58)/(97) of J: ``x0^T P x0 + gamma^2 int w^T w``."""
        x0 = np.asarray(x0, dtype=float).ravel()
        g2 = 0.0 if self.gamma is None else self.gamma ** 2
        return float(x0 @ self.P @ x0 + g2 * float(w_energy))

    def in_ellipsoid(self, x: Any) -> bool:
        """Whether ``x^T P x <= r_max^2``: inside, every bound is guaranteed."""
        x = np.asarray(x, dtype=float).ravel()
        return bool(x @ self.P @ x <= self.r_max ** 2 * (1 + 1e-9))

    @property
    def max_real_eigenvalue(self) -> float:
        return float(np.max(self.eigenvalues.real))

    def as_arrays(self) -> dict[str, np.ndarray]:
        return {"K": self.K, "P": self.P, "X": self.X, "Z": self.Z, "eigenvalues": self.eigenvalues}

    def metadata(self) -> dict[str, Any]:
        return {
            "type": "TrackingGain", "gamma": self.gamma, "r_max": self.r_max, "solver": self.solver,
            "lmi_residual": self.lmi_residual,
            "margins": [[b.name, b.kind, b.limit, b.worst_case] for b in self.margins],
        }

    @classmethod
    def from_stored(cls, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> "TrackingGain":
        return cls(
            K=_frozen(arrays["K"]), P=_frozen(arrays["P"]), X=_frozen(arrays["X"]), Z=_frozen(arrays["Z"]),
            gamma=meta["gamma"], r_max=float(meta["r_max"]),
            eigenvalues=np.array(arrays["eigenvalues"], dtype=complex), solver=str(meta["solver"]),
            margins=tuple(BoundMargin(str(a), str(b), float(c), float(d)) for a, b, c, d in meta["margins"]),
            lmi_residual=float(meta["lmi_residual"]),
        )


def _check_weights(Q: np.ndarray, R: np.ndarray) -> None:
    if not np.allclose(Q, Q.T, atol=1e-12 * (1 + np.abs(Q).max())):
        raise SynthesisError("Q must be symmetric")
    if not np.allclose(R, R.T, atol=1e-12 * (1 + np.abs(R).max())):
        raise SynthesisError("R must be symmetric")
    if np.linalg.eigvalsh(Q).min() < -1e-10 * (1 + np.abs(Q).max()):
        raise SynthesisError("Q must be positive semidefinite")
    if np.linalg.eigvalsh(R).min() <= 0:
        raise SynthesisError("R must be positive definite")


def _psd_sqrt(M: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(0.5 * (M + M.T))
    return (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T


def _check_stabilisable(A: np.ndarray, B: np.ndarray, what: str) -> None:
    """PBH test: every eigenvalue with Re >= 0 must be controllable."""
    n = A.shape[0]
    scale = 1.0 + np.abs(A).max() + np.abs(B).max()
    for lam in np.linalg.eigvals(A):
        if lam.real >= -1e-9 * scale:
            M = np.hstack([A - lam * np.eye(n), B])
            s = np.linalg.svd(M, compute_uv=False)
            if s[-1] <= 1e-9 * scale:
                raise SynthesisError(
                    f"{what}: the model is not stabilisable: the mode at eigenvalue {lam:.4g} "
                    "cannot be moved by the inputs (B is singular on it); no gain can stabilise it"
                )


# --------------------------------------------------------------------------- cvxpy core


def _solve(problem: Any, solver: str | None) -> str:
    """Solve with CVXOPT (when installed), then Clarabel, then SCS; return the solver that produced an optimum.

    CVXOPT first: on these dense LMIs its Schur-complement Newton system (one matrix the size of
    the free variables) is 2-4 times cheaper per iteration than Clarabel's KKT system, whose
    dense blocks are the size of the cones (benchmarks/bench_designs.py). Every call is counted
    (:func:`count_solves`).
    """
    import cvxpy as cp

    order = [solver] if solver else [name for name in _SOLVER_ORDER if name in _installed_solvers()]
    last = "not solved"
    for counter in _COUNTERS.get():
        counter.conic += 1
    for name in order:
        try:
            with warnings.catch_warnings():
                # "may be inaccurate": every solution is checked afterwards, so the warning adds nothing
                warnings.filterwarnings("ignore", message="Solution may be inaccurate", category=UserWarning)
                _solve_with(cp, problem, name)
        except (cp.error.SolverError, ArithmeticError, ValueError) as exc:
            last = f"{name}: {exc}"  # CVXOPT raises ArithmeticError/ValueError on a singular KKT system
            continue
        if problem.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and problem.value is not None:
            return name
        last = f"{name}: {problem.status}"
        if problem.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
            return "infeasible"
    return "failed: " + last


def _installed_solvers() -> tuple[str, ...]:
    """The solvers cvxpy found when it was imported (its own list, made once; ``cp.installed_solvers()``
    asks every solver's package again, 1.3 ms on each of the calls, one a solve)."""
    from cvxpy.reductions.solvers.defines import INSTALLED_SOLVERS

    return tuple(INSTALLED_SOLVERS)


def _solve_with(cp: Any, problem: Any, name: str) -> None:
    if name == "SCS":
        problem.solve(solver=cp.SCS, eps=1e-7, max_iters=5000)
    elif name == "CVXOPT":
        # defaults: abstol 1e-7, reltol 1e-6, feastol 1e-7; the Newton system from G's nonzeros (sdp_kkt) where
        # the problem has no equality constraints (cvxpy removes redundant ones only for its own solver)
        from uvpilot.control.sdp_kkt import sparse_lmi_kktsolver  # with cvxpy (scipy.sparse), at the first solve

        opts = {} if _has_equalities(cp, problem) else {"kktsolver": sparse_lmi_kktsolver}
        problem.solve(solver=cp.CVXOPT, **opts)
    else:
        problem.solve(solver=cp.CLARABEL, chordal_decomposition_enable=False)  # decomposition stalled near optima


def _has_equalities(cp: Any, problem: Any) -> bool:
    return any(isinstance(c, (cp.constraints.Equality, cp.constraints.Zero)) for c in problem.constraints)


def _sym(M: Any) -> Any:
    return 0.5 * (M + M.T)


def _bound_lmi(cp: Any, b: LinearBound, X, Y, r_max: float, sigma: Any = 1.0):  # noqa: ANN001, ANN202
    """``[[sigma, (r/phi)(F X + H Y)], [*, X]] >= 0``; sigma = 1 is [[phi^2/r^2, F X + H Y], [*, X]] >= 0:
    the max of |c x| on E is below phi sqrt(sigma) (Boyd 7.2.3). Scaled to a unit corner for conditioning."""
    row = (r_max / b.limit) * (b.F[None, :] @ X + b.H[None, :] @ Y)
    corner = np.full((1, 1), sigma) if isinstance(sigma, float) else cp.reshape(sigma, (1, 1), order="F")
    M = cp.bmat([[corner, row], [row.T, X]])
    return _sym(M) >> 0


def _bounds_lmi(cp: Any, bounds: Sequence[LinearBound], X, Y, r_max: float, sigma: Any = 1.0) -> list:  # noqa: ANN001
    """Every bound of ``bounds`` on the ellipsoid in one LMI (Boyd 7.2.3, the form for several outputs):
    ``[[W, R], [R^T, X]] >= 0`` and ``W_jj <= sigma``, R's row j ``(r/phi_j)(F_j X + H_j Y)``.

    The same set as one :func:`_bound_lmi` per bound: by the Schur complement the LMI is
    ``W >= R X^-1 R^T``, so ``(R X^-1 R^T)_jj <= W_jj <= sigma`` is each bound's; conversely
    ``W = R X^-1 R^T`` meets it whenever each bound holds. One cone of size k + n instead of k of size
    n + 1: for the 8 bounds of Theorem 6 on 20 states a 28 x 28 block against eight 21 x 21, a sixth of
    the conic rows, and the solve is that much cheaper (benchmarks/bench_designs.py)."""
    if len(bounds) <= 1:
        return [_bound_lmi(cp, b, X, Y, r_max, sigma) for b in bounds]
    R = cp.vstack([(r_max / b.limit) * (b.F[None, :] @ X + b.H[None, :] @ Y) for b in bounds])
    W = cp.Variable((len(bounds), len(bounds)), symmetric=True)
    return [_sym(cp.bmat([[W, R], [R.T, X]])) >> 0, cp.diag(W) <= sigma]


def _structured_vars(cp: Any, n: int, m: int, feedback_states: tuple[int, ...] | None):  # noqa: ANN202
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    cons: list[Any] = []
    if feedback_states is not None:
        excluded = [i for i in range(n) if i not in feedback_states]
        if excluded:
            mask = np.zeros((n, n))
            for i in feedback_states:
                for j in excluded:
                    mask[i, j] = mask[j, i] = 1.0
            cons.append(cp.multiply(mask, X) == 0)
            ymask = np.zeros((m, n))
            ymask[:, excluded] = 1.0
            cons.append(cp.multiply(ymask, Y) == 0)
    return X, Y, cons


def _build_tracking(cp: Any, p: TrackingProblem, bounds: Sequence[LinearBound], gamma_sq: float | None,
                    objective: str):  # noqa: ANN202
    """The convex problem; ``objective`` is "trace" (Remark 1/6; + gamma_weight gamma^2 when
    gamma_sq is None), "gamma" (least gamma^2, gamma_sq ignored) or "sigma" (least common
    scaling sigma of the bounds' limits: phase 1)."""
    n, m = p.n_states, p.n_inputs
    X, Y, cons = _structured_vars(cp, n, m, p.feedback_states)
    Z = cp.Variable((n, n), symmetric=True)
    scale = 1.0 + float(np.abs(p.A).max())
    g2: Any = gamma_sq
    if p.G is not None and (objective == "gamma" or gamma_sq is None):
        g2 = cp.Variable(nonneg=True)
        cons.append(g2 <= GAMMA_MAX ** 2)  # a free gamma is searched in (0, GAMMA_MAX]
    sigma: Any = cp.Variable(nonneg=True) if objective in ("sigma", "radius") else 1.0
    if objective != "trace":
        # with the trace objective [[Z, I], [I, X]] >= 0 already forces X > 0 (X >= Z^-1) and keeps it
        # away from singular; the extra cone only slows the solve and makes CVXOPT's KKT system singular
        cons.append(X >> _EPS * np.eye(n))
    M, size = _xi(cp, p.A, p.B, p.G, _psd_sqrt(p.Q), _psd_sqrt(p.R), X, Y, g2)
    cons.append(_sym(M) << -_EPS * scale * np.eye(size))  # (54)/(98)/(128)
    cons.append(_sym(cp.bmat([[Z, np.eye(n)], [np.eye(n), X]])) >> 0)  # (99): Z >= X^-1
    cons.extend(_bounds_lmi(cp, bounds, X, Y, p.r_max, sigma if objective == "sigma" else 1.0))
    if p.initial_states is not None:
        r2 = cp.reshape(sigma, (1, 1), order="F") if objective == "radius" else np.array([[p.r_max ** 2]])
        for x0 in p.initial_states:  # x0^T X^-1 x0 <= r^2 by Schur complement
            cons.append(_sym(cp.bmat([[r2, x0[None, :]], [x0[:, None], X]])) >> 0)
    W0 = np.eye(n) if p.cost_weight is None else p.cost_weight
    trace = cp.trace(W0 @ Z)
    if objective == "trace" and isinstance(g2, cp.Variable):
        trace = trace + p.gamma_weight * g2  # free gamma: LQ bound plus attenuation
    goal = {"trace": trace, "gamma": g2, "sigma": sigma, "radius": sigma}[objective]
    return cp.Problem(cp.Minimize(goal), cons), X, Y, Z, g2, sigma


def _describe(b: LinearBound, p: TrackingProblem, least: float) -> str:
    x0 = "" if p.initial_states is None else f" with the {len(p.initial_states)} initial states inside"
    return (f"{b.kind} limit {b.limit:.4g} ({b.name}) cannot be met for r_max = {p.r_max:.4g}{x0}: "
            f"the least achievable is {least:.4g}")


def _least(cp: Any, p: TrackingProblem, bounds: Sequence[LinearBound], gamma_sq: float | None,
           objective: str) -> float | None:
    """Phase-1 values: least sigma (bounds relaxed to phi sqrt(sigma)), gamma^2 or r^2; None if unsolved."""
    prob, _, _, _, g2, var = _build_tracking(cp, p, bounds, gamma_sq, objective)
    status = _solve(prob, p.solver)
    if status == "infeasible" or status.startswith("failed"):
        return None
    return float((g2 if objective == "gamma" else var).value)


def _explain_failure(cp: Any, p: TrackingProblem, gamma_sq: float | None, what: str, status: str) -> SynthesisError:
    """A SynthesisError naming what is infeasible: gamma, r_max, one limit, or the limits together."""
    if p.G is None:
        gtxt = ""
    elif gamma_sq is None:
        gtxt = f" with any gamma <= {GAMMA_MAX:.0e}"
    else:
        gtxt = f" with gamma = {math.sqrt(gamma_sq):.4g}"
    if p.G is not None and gamma_sq is not None:
        g2_min = _least(cp, replace(p, initial_states=None), (), None, "gamma")
        if g2_min is not None and gamma_sq < g2_min * (1 - 1e-6):
            return SynthesisError(
                f"{what}: the H-infinity/LQ performance LMI (54)/(98) is infeasible with gamma = "
                f"{math.sqrt(gamma_sq):.4g} (the least achievable is {math.sqrt(g2_min):.4g}); "
                "raise gamma or pass gamma=None")
    if p.initial_states is not None:
        r2_min = _least(cp, p, (), gamma_sq, "radius")
        if r2_min is not None and r2_min > p.r_max ** 2 * (1 + 1e-6):
            return SynthesisError(
                f"{what}: the certified LQ cost from the initial states needs r_max >= {math.sqrt(r2_min):.4g} "
                f"(given {p.r_max:.4g}){gtxt}: raise r_max or scale Q and R down")
    if p.bounds:
        sig = _least(cp, p, p.bounds, gamma_sq, "sigma")
        if sig is not None and sig > 1.0 + 1e-6:
            culprits = []
            for b in p.bounds:
                sb = _least(cp, p, (b,), gamma_sq, "sigma")
                if sb is not None and sb > 1.0 + 1e-6:
                    culprits.append(_describe(b, p, b.limit * math.sqrt(sb)))
            if culprits:
                return SynthesisError(f"{what}: infeasible LMIs{gtxt}: " + "; ".join(culprits))
            names = ", ".join(f"{b.kind} {b.name} <= {b.limit:.4g}" for b in p.bounds)
            return SynthesisError(f"{what}: the limits [{names}] are each feasible but not together for "
                                  f"r_max = {p.r_max:.4g}{gtxt} (together they need {math.sqrt(sig):.4g} "
                                  "times the limits); relax a limit or reduce r_max")
    return SynthesisError(f"{what}: the solver did not converge ({status}); {_ILL_POSED_HINT}")


def synthesize_tracking(problem: TrackingProblem) -> TrackingGain:
    """Design ``u = K x`` by Theorems 2/5/6: LQ bound, H-infinity gamma and ellipsoid bounds.

    Minimises trace(W0 Z) with Z >= P = X^-1 (Remark 1/6) subject to the performance
    LMI (54)/(98)/(128) and the bounds ((55)-(57), (129)-(130) in their standard
    form, all in one LMI: :func:`_bounds_lmi`). With ``gamma=None`` gamma is minimised first.

    With ``feedback_states`` (Theorem 2's structure) the convex form needs a
    block-diagonal X (a symmetric X with X12 = 0 has X21 = 0), which cannot work
    when the excluded states carry the input to a marginal mode (an actuator in
    front of an integrator). Then the structured gain is found by the standard
    alternating LMI ("P-K") iteration on the primal form (59): seeded by the
    full-state gain with the excluded columns removed, each P-step minimises
    trace(W0 P) for the fixed K and each K-step maximises the LMI slack for the
    fixed P; trace(W0 P) never increases. It is a local method: it may fail on a
    problem that has a structured solution, and says so.

    Returns
    -------
    TrackingGain, checked: A + B K Hurwitz, the Riccati form (59) negative within
    tolerance, every bound's worst case on the ellipsoid within its limit.

    Raises
    ------
    SynthesisError
        Non-finite or unstabilisable model, infeasible LMIs (the message names the
        constraint set responsible, e.g. "rate limit 0.1 (actuator 0 rate) cannot be
        met for r_max = 5"), or a solution that fails the checks.
    """
    what = "tracking synthesis"
    _check_stabilisable(problem.A, problem.B, what)
    if problem.method == "riccati" and not problem.has_riccati_form:
        raise SynthesisError(f"{what}: method 'riccati' needs a problem without bounds or initial states "
                             "that feeds back every state")
    if problem.method != "lmi" and problem.has_riccati_form:
        gain = riccati_tracking(problem)
        if gain is not None or problem.method == "riccati":
            if gain is None:
                raise SynthesisError(f"{what}: the Riccati route found no positive definite stabilising solution")
            return gain
    import cvxpy as cp

    # solve in diagonally scaled coordinates (exact congruence), check in the original ones
    t, sc = _diagonal_scaling([problem.A], [problem.B], problem.Q, problem.R)
    p = _scaled_problem(problem, t, sc)
    structured = p.feedback_states is not None and len(p.feedback_states) < p.n_states
    gamma_sq = None if p.gamma is None else float(p.gamma) ** 2
    if structured:
        used = list(p.feedback_states or ())
        try:
            # block-diagonal X needs (A11, B1) stabilisable on the used states alone
            _check_stabilisable(p.A[np.ix_(used, used)], p.B[used, :], what)
            scaled = _convex_tracking(cp, p, gamma_sq, what)
        except SynthesisError:
            scaled = _structured_tracking(cp, p, gamma_sq, what)
    else:
        scaled = _convex_tracking(cp, p, gamma_sq, what)
    K = (sc[:, None] * scaled.K) / t[None, :]
    P = scaled.P / np.outer(t, t)
    X = scaled.X * np.outer(t, t)
    Z = scaled.Z / np.outer(t, t)
    return _checked_gain(problem, K, P, X, Z, scaled.gamma, scaled.solver, what)


def _hinf_are(p: TrackingProblem, gamma: float | None) -> np.ndarray | None:
    """The stabilising solution P > 0 of the H-infinity ARE at ``gamma`` (None: the LQ ARE), or None.

    ``A^T P + P A - P (B R^-1 B^T - gamma^-2 G G^T) P + Q = 0`` (the state-feedback H-infinity
    Riccati equation: Zhou, Doyle and Glover, *Robust and Optimal Control*, 1996, chapter 16; Boyd
    et al. 1994, section 7.5.1), from the ordered real Schur form of its Hamiltonian (Laub 1979):
    the stable invariant subspace is span [Z11; Z21] and P = Z21 Z11^-1. It is the least P that satisfies (59) at this gamma (any other P of
    the Riccati inequality is larger), so it is the optimum the LMI (98)-(99) approaches.
    """
    import scipy.linalg as sla

    A, B, Q, R = p.A, p.B, p.Q, p.R
    n = A.shape[0]
    S = B @ np.linalg.solve(R, B.T)
    if gamma is not None and p.G is not None:
        S = S - (p.G @ p.G.T) / gamma ** 2
    # the stable invariant subspace of the Hamiltonian [[A, -S], [-Q, -A^T]] is span [I; P]
    H = np.block([[A, -S], [-Q, -A.T]])
    if not np.isfinite(H).all():
        return None
    try:
        _, Z, sdim = sla.schur(H, output="real", sort="lhp")
    except np.linalg.LinAlgError:
        return None  # eigenvalues too close to the imaginary axis to be ordered: none at this gamma
    if sdim != n:
        return None  # eigenvalues on the imaginary axis: no stabilising solution at this gamma
    Z11, Z21 = Z[:n, :n], Z[n:, :n]
    if np.linalg.cond(Z11) > 1e12:
        return None
    P = np.linalg.solve(Z11.T, Z21.T).T
    if not np.isfinite(P).all():
        return None
    P = 0.5 * (P + P.T)
    if np.linalg.eigvalsh(P).min() <= 0:
        return None
    if np.linalg.eigvals(A - S @ P).real.max() >= 0:
        return None  # not the stabilising solution
    return P


def _gamma_infimum(p: TrackingProblem) -> float:
    """A gamma within 0.1 % above the least at which the H-infinity ARE has its stabilising P > 0
    (bisection in log gamma)."""
    lo, hi = 1e-8, GAMMA_MAX
    if _hinf_are(p, hi) is None:
        raise SynthesisError(f"tracking synthesis: no H-infinity bound below {GAMMA_MAX:g} (the LQ problem "
                             "has no positive definite stabilising Riccati solution)")
    if _hinf_are(p, lo) is not None:
        return lo
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if _hinf_are(p, mid) is None:
            lo = mid
        else:
            hi = mid
        if hi / lo < 1 + 1e-3:
            break
    return hi  # feasible, within 0.1 % of the infimum: the cost's minimum lies well above it


def riccati_tracking(problem: TrackingProblem) -> TrackingGain | None:
    """Theorem 5 by its Riccati form: the same gain as the LMIs (98)-(99), without a conic solver.

    For a fixed gamma the least cost bound of (98)-(99) is the stabilising solution of the
    H-infinity ARE (:func:`_hinf_are`), with ``K = -R^-1 B^T P`` and Z = P. With a free gamma
    the LMI minimises ``trace(W0 Z) + gamma_weight gamma^2``; here that is a 1-D minimisation
    over log gamma between the H-infinity infimum and GAMMA_MAX by Brent's bounded method (the
    cost grows without bound at both ends: P at the infimum, gamma^2 at the top). None when the ARE has no positive definite stabilising solution
    (a Q that leaves a mode unweighted): the caller then solves the LMIs.
    """
    p = problem
    for counter in _COUNTERS.get():
        counter.riccati += 1
    W0 = np.eye(p.n_states) if p.cost_weight is None else p.cost_weight
    if p.G is None or p.gamma is not None:
        P = _hinf_are(p, None if p.G is None else float(p.gamma))  # type: ignore[arg-type]
        gamma = None if p.G is None else float(p.gamma)  # type: ignore[arg-type]
        if P is None:
            return None
    else:
        from scipy.optimize import minimize_scalar

        g_inf = _gamma_infimum(p)
        lo, hi = math.log(g_inf), math.log(GAMMA_MAX)

        def cost(log_g: float) -> float:
            Pg = _hinf_are(p, math.exp(log_g))
            return math.inf if Pg is None else float(np.trace(W0 @ Pg)) + p.gamma_weight * math.exp(2 * log_g)

        res = minimize_scalar(cost, bounds=(lo, hi), method="bounded", options={"xatol": 1e-9})
        log_g = float(res.x)
        gamma = math.exp(log_g)
        P = _hinf_are(p, gamma)
        if P is None:
            return None
    K = -np.linalg.solve(p.R, p.B.T @ P)
    X = np.linalg.inv(P)
    return _checked_gain(p, K, P, 0.5 * (X + X.T), P, gamma, "RICCATI", "tracking synthesis (Riccati)")


def _diagonal_scaling(As: Sequence[np.ndarray], Bs: Sequence[np.ndarray], Q: np.ndarray,
                      R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """State and input scales t, s (x = diag(t) x~, u = diag(s) u~) giving the Riccati
    matrix of every vertex a diagonal <= 1 and R a unit diagonal: interior-point
    solvers lose accuracy when P spans many decades (the 4.4 model spans ~1e4)."""
    import scipy.linalg as sla

    n = Q.shape[0]
    s = 1.0 / np.sqrt(np.diag(R))
    d = np.zeros(n)
    Qr = Q + 1e-6 * (1.0 + np.abs(Q).max()) * np.eye(n)
    for A, B in zip(As, Bs):
        try:
            P0 = sla.solve_continuous_are(A, B, Qr, R)
        except (np.linalg.LinAlgError, ValueError):
            return np.ones(n), s  # no Riccati solution to scale by: solve unscaled
        if not np.isfinite(P0).all():
            return np.ones(n), s
        d = np.maximum(d, np.abs(np.diag(P0)))
    if np.any(d <= 0):
        return np.ones(n), s
    return 1.0 / np.sqrt(d), s


def _scaled_problem(p: TrackingProblem, t: np.ndarray, s: np.ndarray) -> TrackingProblem:
    """The same design in x~ = x / t, u~ = u / s (costs, gamma and the ellipsoid are unchanged)."""

    W0 = np.eye(p.n_states) if p.cost_weight is None else p.cost_weight
    bounds = tuple(LinearBound(b.name, b.F * t, b.H * s, b.limit, b.kind) for b in p.bounds)
    return replace(
        p,
        A=p.A * t[None, :] / t[:, None], B=p.B * s[None, :] / t[:, None],
        G=None if p.G is None else p.G / t[:, None],
        Q=p.Q * np.outer(t, t), R=p.R * np.outer(s, s), bounds=bounds,
        initial_states=None if p.initial_states is None else p.initial_states / t[None, :],
        cost_weight=W0 / np.outer(t, t),
    )


def _convex_tracking(cp: Any, p: TrackingProblem, gamma_sq: float | None, what: str) -> TrackingGain:
    if not p.bounds:
        return _convex_solve(cp, p, gamma_sq, what)
    # the final problem straight away, in the Riccati-scaled coordinates it is given in: when the
    # limits can be met this is the only solve (the phase-1 solve below doubled the time); infeasible,
    # or too badly conditioned here, it goes on to phase 1, which names the limit or rescales
    with contextlib.suppress(SynthesisError):
        return _convex_solve(cp, p, gamma_sq, what)
    # Phase 1 (least sigma): it names an infeasible limit, and its P rescales the
    # states so that the final problem is well conditioned (bounds can make P span decades)
    prob, X, _, _, _, sigma = _build_tracking(cp, p, p.bounds, gamma_sq, "sigma")
    status = _solve(prob, p.solver)
    if status == "infeasible" or status.startswith("failed") or float(sigma.value) > 1.0 + 1e-6:
        raise _explain_failure(cp, p, gamma_sq, what, status)
    P1 = np.linalg.inv(0.5 * (X.value + X.value.T))
    d = np.diag(P1)
    if not (np.isfinite(d).all() and np.all(d > 0)):
        return _convex_solve(cp, p, gamma_sq, what)
    t = 1.0 / np.sqrt(d)
    inner = _convex_solve(cp, _scaled_problem(p, t, np.ones(p.n_inputs)), gamma_sq, what)
    tt = np.outer(t, t)
    return _checked_gain(p, inner.K / t[None, :], inner.P / tt, inner.X * tt, inner.Z / tt, inner.gamma,
                         inner.solver, what)


def _convex_solve(cp: Any, p: TrackingProblem, gamma_sq: float | None, what: str) -> TrackingGain:
    prob, X, Y, Z, g2, _ = _build_tracking(cp, p, p.bounds, gamma_sq, "trace")
    status = _solve(prob, p.solver)
    if status == "infeasible" or status.startswith("failed"):
        raise _explain_failure(cp, p, gamma_sq, what, status)
    if p.G is not None and gamma_sq is None:
        gamma_sq = float(g2.value)
    Xv = 0.5 * (X.value + X.value.T)
    K = _gain_from(Xv, np.array(Y.value), p.feedback_states)
    P = np.linalg.inv(Xv)
    P = 0.5 * (P + P.T)
    gamma = None if p.G is None else math.sqrt(gamma_sq)  # type: ignore[arg-type]
    try:
        return _checked_gain(p, K, P, Xv, 0.5 * (Z.value + Z.value.T), gamma, status, what)
    except SynthesisError as exc:
        if status != "SCS" or p.solver == "SCS":
            raise
        # Clarabel failed and SCS's low-accuracy answer fails the checks: find out why
        raise _explain_failure(cp, p, None if p.gamma is None else gamma_sq, what,
                               f"Clarabel failed and the SCS fallback's answer fails the checks: {exc}") from None


def _primal_lmi(cp: Any, p: TrackingProblem, P: Any, K: Any, g2: Any, numeric: bool = False) -> tuple[Any, int]:
    """(59) by Schur complement: [[Acl^T P + P Acl + Q, K^T R^1/2, P G], [*, -I, 0], [*, *, -g2 I]]."""
    n, m = p.n_states, p.n_inputs
    Acl = p.A + p.B @ K
    Rh = _psd_sqrt(p.R)
    rows = [[Acl.T @ P + P @ Acl + p.Q, K.T @ Rh], [Rh @ K, -np.eye(m)]]
    size = n + m
    if p.G is not None:
        r = p.G.shape[1]
        rows[0].append(P @ p.G)
        rows[1].append(np.zeros((m, r)))
        rows.append([p.G.T @ P, np.zeros((r, m)), -g2 * np.eye(r)])
        size += r
    return (np.block(rows) if numeric else cp.bmat(rows)), size


def _primal_bound_matrix(b: LinearBound, P: Any, K: Any, r_max: float, cp: Any = None) -> Any:
    row = (r_max / b.limit) * (b.F[None, :] + b.H[None, :] @ K)
    blocks = [[np.ones((1, 1)), row], [row.T, P]]
    return np.block(blocks) if cp is None else cp.bmat(blocks)


def _p_step(cp: Any, p: TrackingProblem, K: np.ndarray, gamma_sq: float | None, minimise_gamma: bool):  # noqa: ANN202
    """Analysis LMI for a fixed K: the least trace(W0 P) (+ gamma_weight gamma^2 when gamma is
    free), its P, gamma^2 and the LMIs' duals."""
    n = p.n_states
    P = cp.Variable((n, n), symmetric=True)
    g2: Any = gamma_sq if gamma_sq is not None else 0.0
    if p.G is not None and minimise_gamma:
        g2 = cp.Variable(nonneg=True)
    scale = 1.0 + float(np.abs(p.A).max())
    M, size = _primal_lmi(cp, p, P, K, g2)
    gamma_cap = [g2 <= GAMMA_MAX ** 2] if isinstance(g2, cp.Variable) else []
    perf = _sym(M) << -_EPS * scale * np.eye(size)
    # limits tightened by 1e-4 so that the numerical check below passes at the nominal limit
    tight = [LinearBound(b.name, b.F, b.H, b.limit * (1 - 1e-4), b.kind) for b in p.bounds]
    bnds = [_sym(_primal_bound_matrix(b, P, K, p.r_max, cp)) >> 0 for b in tight]
    if p.initial_states is not None:
        bnds_x0 = [x0 @ P @ x0 <= p.r_max ** 2 for x0 in p.initial_states]
    else:
        bnds_x0 = []
    W0 = np.eye(n) if p.cost_weight is None else p.cost_weight
    cost = cp.trace(W0 @ P)
    obj = cp.Minimize(cost + p.gamma_weight * g2 if isinstance(g2, cp.Variable) else cost)
    prob = cp.Problem(obj, [P >> _EPS * np.eye(n), perf, *bnds, *bnds_x0, *gamma_cap])
    status = _solve(prob, p.solver)
    if status == "infeasible" or status.startswith("failed"):
        return None
    Pv = 0.5 * (P.value + P.value.T)
    g2v = float(g2.value) if (minimise_gamma and p.G is not None) else gamma_sq
    # accept only what holds numerically: an inaccurate optimum must not steer the descent
    if np.linalg.eigvals(p.A + p.B @ K).real.max() >= 0 or np.linalg.eigvalsh(Pv).min() <= 0:
        return None
    if _riccati_residual(p.A, p.B, p.G, p.Q, p.R, K, Pv, None if g2v is None else math.sqrt(g2v)) > _CHECK_RTOL:
        return None
    for b in p.bounds:
        c = b.row(K)
        if p.r_max * math.sqrt(max(c @ np.linalg.solve(Pv, c), 0.0)) > b.limit:
            return None
    duals = (perf.dual_value, [c.dual_value for c in bnds])
    return Pv, g2v, float(np.trace(W0 @ Pv)), duals


def _cost_gradient(p: TrackingProblem, P: np.ndarray, K: np.ndarray, g2: float | None, duals: Any) -> np.ndarray:
    """d(min trace W0 P)/dK by the envelope theorem: the Lagrangian's K-derivative at the optimum.

    Every LMI is affine in K for fixed P, so each entry of the gradient is the
    change of <dual, LMI> along a unit change of that entry of K.
    """
    S_perf, S_bnds = duals
    m, n = K.shape
    g2v = 0.0 if g2 is None else g2
    base, _ = _primal_lmi(None, p, P, np.zeros_like(K), g2v, numeric=True)
    bases = [_primal_bound_matrix(b, P, np.zeros_like(K), p.r_max) for b in p.bounds]
    grad = np.zeros_like(K)
    for i in range(m):
        for j in range(n):
            E = np.zeros_like(K)
            E[i, j] = 1.0
            dM, _ = _primal_lmi(None, p, P, E, g2v, numeric=True)
            g = float(np.sum(S_perf * 0.5 * ((dM - base) + (dM - base).T)))
            for b, Sb, b0 in zip(p.bounds, S_bnds, bases):
                dB = _primal_bound_matrix(b, P, E, p.r_max) - b0
                g -= float(np.sum(Sb * 0.5 * (dB + dB.T)))
            grad[i, j] = g
    return grad


def _structured_tracking(cp: Any, p: TrackingProblem, gamma_sq: float | None, what: str,
                         max_iterations: int = 15, rtol: float = 1e-3) -> TrackingGain:
    """Theorem 2's structured gain by local descent on the certified cost (see :func:`synthesize_tracking`)."""

    excluded = [i for i in range(p.n_states) if i not in (p.feedback_states or ())]
    full = replace(p, feedback_states=None)
    try:
        K = _convex_tracking(cp, full, gamma_sq, what).K.copy()
    except SynthesisError as exc:
        raise SynthesisError(f"{what}: even with every state fed back: {exc}") from None
    K[:, excluded] = 0.0
    used = list(p.feedback_states or ())
    # seeds: the truncated full-state gain, then ever smaller multiples of it (low gain
    # keeps rates small and, for a stable plant with integral action, stability)
    step = None
    for factor in (1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125):
        seed = factor * K
        if np.linalg.eigvals(p.A + p.B @ seed).real.max() >= 0:
            continue
        g2_try = gamma_sq
        if p.G is not None and gamma_sq is None:
            found = _p_step(cp, p, seed, None, True)
            if found is None:
                continue
            g2_try = found[1] * 1.1  # a little room: the free optimum sits on the LMI boundary
        step = _p_step(cp, p, seed, g2_try, False)
        if step is not None:
            K, gamma_sq = seed, g2_try
            break
    if step is None:
        names = ", ".join(f"{b.kind} {b.name} <= {b.limit:.4g}" for b in p.bounds) or "none"
        raise SynthesisError(
            f"{what}: no gain found that uses only states {used} and meets the performance LMI and the "
            f"limits [{names}] for r_max = {p.r_max:.4g} (the structured problem is not convex and was "
            f"searched locally from the full-state gain without states {excluded}; feed those states "
            "back, estimate them, or relax the limits)")
    # rescale by the seed's P (bounds can make it span decades) and continue there
    d = np.diag(step[0])
    ts = 1.0 / np.sqrt(d) if np.isfinite(d).all() and np.all(d > 0) else np.ones(p.n_states)
    original, p = p, _scaled_problem(p, ts, np.ones(p.n_inputs))
    K = K * ts[None, :]
    step = _p_step(cp, p, K, gamma_sq, False)
    if step is None:
        raise SynthesisError(f"{what}: the structured seed gain lost feasibility on rescaling; {_ILL_POSED_HINT}")
    P, _, cost, duals = step
    solves = 0
    for _ in range(max_iterations):
        if solves >= 4 * max_iterations:
            break  # a bounded amount of work: the result is checked, not claimed optimal
        grad = _cost_gradient(p, P, K, gamma_sq, duals)
        grad[:, excluded] = 0.0
        gnorm = float(np.linalg.norm(grad))
        if gnorm == 0.0:
            break
        t = 0.2 * (1.0 + float(np.linalg.norm(K))) / gnorm
        accepted = None
        for _ in range(12):  # Armijo backtracking: accept a step that lowers the certified cost
            trial = _p_step(cp, p, K - t * grad, gamma_sq, False)
            solves += 1
            if trial is not None and trial[2] <= cost - 1e-4 * t * gnorm ** 2:
                accepted = trial
                break
            t *= 0.5
        if accepted is None:
            break
        K = K - t * grad
        improvement = cost - accepted[2]
        P, _, cost, duals = accepted
        if improvement <= rtol * abs(cost):
            break
    tt = np.outer(ts, ts)
    K, P = K / ts[None, :], P / tt
    X = np.linalg.inv(P)
    gamma = None if p.G is None else math.sqrt(gamma_sq)  # type: ignore[arg-type]
    return _checked_gain(original, K, P, 0.5 * (X + X.T), P, gamma,
                         "CLARABEL" if p.solver is None else p.solver, what)


def _gain_from(X: np.ndarray, Y: np.ndarray, feedback_states: tuple[int, ...] | None) -> np.ndarray:
    try:
        K = np.linalg.solve(X.T, Y.T).T  # K = Y X^-1
    except np.linalg.LinAlgError as exc:
        raise SynthesisError(f"the LMI solution X is singular: {exc}") from None
    if feedback_states is not None:
        excluded = [i for i in range(X.shape[0]) if i not in feedback_states]
        K[:, excluded] = 0.0  # exactly zero by structure; remove solver round-off
    return K


def _riccati_residual(A, B, G, Q, R, K, P, gamma):  # noqa: ANN001, ANN202
    Acl = A + B @ K
    M = Acl.T @ P + P @ Acl + K.T @ R @ K + Q
    if G is not None and gamma is not None:
        M = M + (P @ G @ G.T @ P) / gamma ** 2
    scale = 1.0 + np.linalg.norm(Q, 2) + np.linalg.norm(K.T @ R @ K, 2) + np.linalg.norm(P, 2) * (
        1.0 + np.linalg.norm(Acl, 2))
    return float(np.linalg.eigvalsh(0.5 * (M + M.T)).max() / scale)


def _margins(bounds: Sequence[LinearBound], K: np.ndarray, X: np.ndarray, r_max: float) -> tuple[BoundMargin, ...]:
    out = []
    for b in bounds:
        c = b.row(K)
        out.append(BoundMargin(b.name, b.kind, b.limit, float(r_max * math.sqrt(max(c @ X @ c, 0.0)))))
    return tuple(out)


def _checked_gain(p: TrackingProblem, K, P, X, Z, gamma, solver, what) -> TrackingGain:  # noqa: ANN001
    eig = np.linalg.eigvals(p.A + p.B @ K)
    if not np.isfinite(K).all() or eig.real.max() >= 0:
        raise SynthesisError(f"{what}: the solution does not stabilise the closed loop "
                             f"(max Re(eig) = {eig.real.max():.3g}); solver {solver}")
    resid = _riccati_residual(p.A, p.B, p.G, p.Q, p.R, K, P, gamma)
    if resid > _CHECK_RTOL:
        raise SynthesisError(f"{what}: the LMI (59) does not hold within tolerance "
                             f"(relative residual {resid:.2e}); solver {solver}")
    margins = _margins(p.bounds, K, X, p.r_max)
    for mg in margins:
        if mg.worst_case > mg.limit * (1 + 1e-4):
            raise SynthesisError(f"{what}: bound {mg.name!r} is not kept on the ellipsoid "
                                 f"(worst case {mg.worst_case:.4g} > {mg.limit:.4g}); solver {solver}")
    return TrackingGain(K=_frozen(K), P=_frozen(P), X=_frozen(X), Z=_frozen(Z), gamma=gamma, r_max=p.r_max,
                        eigenvalues=eig, solver=solver, margins=margins, lmi_residual=resid)


# --------------------------------------------------------------------------- error feedback (143)/(165)


@dataclass(frozen=True, eq=False)
class ErrorFeedbackGain:
    """Result of :func:`error_feedback_gain`: F with A + B F Hurwitz, P = X^-1 of (149).

    ``decay_rate_per_s`` is the certified alpha: (A + B F)^T P + P (A + B F) <= -2 alpha P,
    so ||e(t)|| decays at least like exp(-alpha t) (times sqrt(cond P)).
    """

    F: np.ndarray
    P: np.ndarray
    eigenvalues: np.ndarray
    decay_rate_per_s: float
    solver: str

    def as_arrays(self) -> dict[str, np.ndarray]:
        return {"F": self.F, "P": self.P, "eigenvalues": self.eigenvalues}

    def metadata(self) -> dict[str, Any]:
        return {"type": "ErrorFeedbackGain", "decay_rate_per_s": self.decay_rate_per_s, "solver": self.solver}

    @classmethod
    def from_stored(cls, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> "ErrorFeedbackGain":
        return cls(F=_frozen(arrays["F"]), P=_frozen(arrays["P"]),
                   eigenvalues=np.array(arrays["eigenvalues"], dtype=complex),
                   decay_rate_per_s=float(meta["decay_rate_per_s"]), solver=str(meta["solver"]))


def error_feedback_gain(A: Any, B: Any, *, decay_rate_per_s: float = 0.1,
                        solver: str | None = None) -> ErrorFeedbackGain:
    """The error-feedback gain of Theorem 7 (143) / Theorem 8 (165).

    (143) alone, ``A X + B Y + (A X + B Y)^T < 0``, is homogeneous in (X, Y) and
    leaves the gain's size free; we make it well posed with a decay rate and the
    smallest gain: minimise s subject to ``A X + B Y + (.)^T + 2 alpha X <= 0``,
    ``X >= I``, ``||Y|| <= s``; then F = Y X^-1 (Remark 9), ||F|| <= s, P = X^-1.

    Parameters
    ----------
    A, B:
        The augmented error system (142)/(162), e.g. from :func:`augment_integral`.
    decay_rate_per_s:
        alpha >= 0; every closed-loop eigenvalue has Re <= -alpha.

    Raises
    ------
    SynthesisError
        Non-finite or unstabilisable (A, B), or no gain reaches the decay rate.
    """
    import cvxpy as cp

    A = _matrix("A", A)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    B = _matrix("B", B, rows=n)
    m = B.shape[1]
    if not (math.isfinite(decay_rate_per_s) and decay_rate_per_s >= 0):
        raise SynthesisError(f"decay_rate_per_s must be finite and >= 0, got {decay_rate_per_s}")
    what = "error feedback gain (143)/(165)"
    _check_stabilisable(A + decay_rate_per_s * np.eye(n), B, what)
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    s = cp.Variable(nonneg=True)
    AXBY = A @ X + B @ Y
    scale = 1.0 + float(np.abs(A).max())
    cons = [
        X >> np.eye(n),
        _sym(AXBY + AXBY.T + 2 * decay_rate_per_s * X) << -_EPS * scale * np.eye(n),
        _sym(cp.bmat([[s * np.eye(m), Y], [Y.T, s * np.eye(n)]])) >> 0,
    ]
    prob = cp.Problem(cp.Minimize(s), cons)
    status = _solve(prob, solver)
    if status == "infeasible" or status.startswith("failed"):
        raise SynthesisError(f"{what}: no gain gives decay rate {decay_rate_per_s:.4g} 1/s ({status})")
    Xv = 0.5 * (X.value + X.value.T)
    F = _gain_from(Xv, np.array(Y.value), None)
    eig = np.linalg.eigvals(A + B @ F)
    if eig.real.max() >= -decay_rate_per_s + 1e-6 * scale and eig.real.max() >= 0:
        raise SynthesisError(f"{what}: the gain does not stabilise (max Re(eig) = {eig.real.max():.3g})")
    P = np.linalg.inv(Xv)
    return ErrorFeedbackGain(F=_frozen(F), P=_frozen(0.5 * (P + P.T)), eigenvalues=eig,
                             decay_rate_per_s=float(decay_rate_per_s), solver=status)


# --------------------------------------------------------------------------- polytopic (Theorem 9)


@dataclass(frozen=True, eq=False)
class PolytopicProblem:
    """Vertex synthesis of Theorem 9 ((188)-(189)) for the LPV model (180)/(184).

    Parameters
    ----------
    A_vertices, B_vertices:
        Sequences of N vertex matrices (n, n) and (n, m) (already augmented).
    G_vertices:
        N matrices (n, r), or None (pure LQ).
    Q, R, gamma:
        As in :class:`TrackingProblem`; gamma None: the objective is
        sum trace(W0 Z_i) + gamma_weight gamma^2 (W0 of ``cost_weight``), with one Z_i
        per distinct X_i (one in all for ``lyapunov="common"``).
    lyapunov:
        "common" (default): one X for all vertices and one Y_i per vertex, with
        Xi_ii < 0 and Xi_ij + Xi_ji < 0 (188). Then K(mu) = sum mu_i K_i (194) is
        quadratically stable for any, even fast, variation of mu (V = x^T X^-1 x).
        "vertex": one X_i per vertex, each vertex designed alone (Xi_ii < 0): each
        frozen vertex is stable, nothing is guaranteed while mu varies.
    bounds, r_max:
        Bounds imposed at every vertex, as in :class:`TrackingProblem`.
    initial_states:
        (k, n) states every vertex ellipsoid ``x^T X_i^-1 x <= r_max^2`` must hold
        (Boyd 7.2.3), as in :class:`TrackingProblem`; None: none.
    cost_weight:
        W0 (n, n) >= 0 of the objective's LQ part sum trace(W0 Z_i), Z_i >= X_i^-1, in
        the model's own coordinates. None: the identity, Remark 1's min trace(Z) taken
        by Theorem 9 (Z(delta) = sum mu_i Z_i), as :class:`TrackingProblem` does. The
        solver's internal rescaling (x = diag(t) x~, see :func:`synthesize_polytopic`)
        does not change this objective.
    """

    A_vertices: tuple[np.ndarray, ...]
    B_vertices: tuple[np.ndarray, ...]
    G_vertices: tuple[np.ndarray, ...] | None
    Q: np.ndarray
    R: np.ndarray
    gamma: float | None = None
    lyapunov: Literal["common", "vertex"] = "common"
    bounds: tuple[LinearBound, ...] = ()
    r_max: float = 1.0
    gamma_weight: float = 1.0
    solver: str | None = None
    initial_states: np.ndarray | None = None
    cost_weight: np.ndarray | None = None

    def __post_init__(self) -> None:
        As = tuple(_matrix(f"A_vertices[{i}]", a) for i, a in enumerate(self.A_vertices))
        if len(As) < 1:
            raise ValueError("A_vertices must hold at least one vertex")
        n = As[0].shape[0]
        for i, a in enumerate(As):
            if a.shape != (n, n):
                raise ValueError(f"A_vertices[{i}] must be ({n}, {n}), got {a.shape}")
        Bs = tuple(_matrix(f"B_vertices[{i}]", b, rows=n) for i, b in enumerate(self.B_vertices))
        if len(Bs) != len(As):
            raise ValueError(f"B_vertices has {len(Bs)} vertices, A_vertices {len(As)}")
        m = Bs[0].shape[1]
        for i, b in enumerate(Bs):
            if b.shape != (n, m):
                raise ValueError(f"B_vertices[{i}] must be ({n}, {m}), got {b.shape}")
        Gs = None
        if self.G_vertices is not None:
            Gs = tuple(_matrix(f"G_vertices[{i}]", g, rows=n) for i, g in enumerate(self.G_vertices))
            if len(Gs) != len(As):
                raise ValueError(f"G_vertices has {len(Gs)} vertices, A_vertices {len(As)}")
            if Gs[0].shape[1] == 0:
                Gs = None
        Q = _matrix("Q", self.Q, rows=n, cols=n)
        R = _matrix("R", self.R, rows=m, cols=m)
        _check_weights(Q, R)
        object.__setattr__(self, "A_vertices", As)
        object.__setattr__(self, "B_vertices", Bs)
        object.__setattr__(self, "G_vertices", Gs)
        object.__setattr__(self, "Q", Q)
        object.__setattr__(self, "R", R)
        object.__setattr__(self, "bounds", tuple(self.bounds))
        if self.lyapunov not in ("common", "vertex"):
            raise ValueError(f"lyapunov must be 'common' or 'vertex', got {self.lyapunov!r}")
        if self.gamma is not None and not (math.isfinite(self.gamma) and self.gamma > 0):
            raise SynthesisError(f"gamma must be finite and > 0 (or None), got {self.gamma}")
        if not (math.isfinite(self.r_max) and self.r_max > 0):
            raise SynthesisError(f"r_max must be finite and > 0, got {self.r_max}")
        for b in self.bounds:
            if b.F.shape != (n,) or b.H.shape != (m,):
                raise ValueError(f"bound {b.name!r}: F must have {n} and H {m} entries")
        if self.solver not in (None, *_SOLVER_ORDER):
            raise ValueError(f"solver must be one of {', '.join(_SOLVER_ORDER)} or None, got {self.solver!r}")
        if self.initial_states is not None:
            object.__setattr__(self, "initial_states", _matrix("initial_states", self.initial_states, cols=n))
        if self.cost_weight is not None:
            W0 = _matrix("cost_weight", self.cost_weight, rows=n, cols=n)
            if not np.allclose(W0, W0.T, atol=1e-12 * (1 + np.abs(W0).max())) or \
                    np.linalg.eigvalsh(W0).min() < -1e-10 * (1 + np.abs(W0).max()):
                raise SynthesisError("cost_weight must be symmetric positive semidefinite")
            object.__setattr__(self, "cost_weight", W0)

    @property
    def n_vertices(self) -> int:
        return len(self.A_vertices)

    def cache_payload(self) -> dict[str, Any]:
        payload: dict[str, Any] = {
            "kind": "polytopic", "A": list(self.A_vertices), "B": list(self.B_vertices),
            "G": None if self.G_vertices is None else list(self.G_vertices), "Q": self.Q, "R": self.R,
            "gamma": self.gamma, "lyapunov": self.lyapunov, "r_max": self.r_max,
            "gamma_weight": self.gamma_weight, "solver": self.solver,
            "bounds": [{"name": b.name, "kind": b.kind, "F": b.F, "H": b.H, "limit": b.limit} for b in self.bounds],
        }
        # added only when set, so that the keys of entries stored before these options existed still match
        for name in ("initial_states", "cost_weight"):
            if getattr(self, name) is not None:
                payload[name] = getattr(self, name)
        return payload


@dataclass(frozen=True, eq=False)
class PolytopicGain:
    """Result of :func:`synthesize_polytopic`: vertex gains ``K[i]`` (N, m, n) and X's.

    ``X`` is (N, n, n): all equal for lyapunov="common". ``eigenvalues[i, j]`` are
    those of A_j + B_j K_i; the vertex loops A_i + B_i K_i are on the diagonal.
    Schedule online with :func:`schedule_gain` and :func:`bounding_box_weights`.
    """

    K: np.ndarray
    X: np.ndarray
    gamma: float | None
    lyapunov: str
    eigenvalues: np.ndarray
    solver: str
    margins: tuple[BoundMargin, ...]

    def gain(self, weights: Sequence[float]) -> np.ndarray:
        """K(mu) = sum mu_i K_i (194)."""
        return schedule_gain(self.K, weights)

    def as_arrays(self) -> dict[str, np.ndarray]:
        return {"K": self.K, "X": self.X, "eigenvalues": self.eigenvalues}

    def metadata(self) -> dict[str, Any]:
        return {"type": "PolytopicGain", "gamma": self.gamma, "lyapunov": self.lyapunov, "solver": self.solver,
                "margins": [[b.name, b.kind, b.limit, b.worst_case] for b in self.margins]}

    @classmethod
    def from_stored(cls, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> "PolytopicGain":
        return cls(K=_frozen(arrays["K"]), X=_frozen(arrays["X"]), gamma=meta["gamma"],
                   lyapunov=str(meta["lyapunov"]), eigenvalues=np.array(arrays["eigenvalues"], dtype=complex),
                   solver=str(meta["solver"]),
                   margins=tuple(BoundMargin(str(a), str(b), float(c), float(d)) for a, b, c, d in meta["margins"]))


def _xi(cp: Any, A, B, G, Qh, Rh, X, Y, g2):  # noqa: ANN001, ANN202
    """The block matrix of (54)/(98)/(128), and Xi_ij of (189) with A = A_j, B = B_j, G = G_j, X = X_i, Y = Y_i."""
    n, m = B.shape
    AXBY = A @ X + B @ Y
    cols = []
    if G is not None:
        cols.append((G, -g2 * np.eye(G.shape[1])))
    cols.append((Y.T @ Rh, -np.eye(m)))
    cols.append((X @ Qh, -np.eye(n)))
    sizes = [n] + [d.shape[0] for _, d in cols]
    rows = [[AXBY + AXBY.T] + [off for off, _ in cols]]
    for k, (off, diag) in enumerate(cols):
        rows.append([off.T] + [diag if j == k else np.zeros((sizes[k + 1], sizes[j + 1])) for j in range(len(cols))])
    return cp.bmat(rows), sum(sizes)


def _polytopic_part(cp: Any, p: PolytopicProblem, g2: Any, scale: float):  # noqa: ANN202
    """The LMIs (188)-(189), bounds, initial states and cost bound of ``p`` for a given gamma^2 ``g2``
    (a number or a shared variable); ``scale`` sets the strictness margin. Returns (constraints, X_i, Y_i, cost)."""
    N = p.n_vertices
    n, m = p.B_vertices[0].shape
    Qh, Rh = _psd_sqrt(p.Q), _psd_sqrt(p.R)
    if p.lyapunov == "common":
        Xc = cp.Variable((n, n), symmetric=True)
        Xs = [Xc] * N
    else:
        Xs = [cp.Variable((n, n), symmetric=True) for _ in range(N)]
    Ys = [cp.Variable((m, n)) for _ in range(N)]
    cons: list[Any] = []
    # no X >> 0: [[Z_i, I], [I, X_i]] >= 0 below forces X_i >= Z_i^-1 > 0 (see _build_tracking)
    Gv = p.G_vertices
    for i in range(N):
        for j in range(i, N):
            if p.lyapunov == "vertex" and i != j:
                continue
            Mij, size = _xi(cp, p.A_vertices[j], p.B_vertices[j], None if Gv is None else Gv[j], Qh, Rh,
                            Xs[i], Ys[i], g2)
            if i == j:
                M = Mij
            else:
                Mji, _ = _xi(cp, p.A_vertices[i], p.B_vertices[i], None if Gv is None else Gv[i], Qh, Rh,
                             Xs[j], Ys[j], g2)
                M = Mij + Mji
            cons.append(_sym(M) << -_EPS * scale * np.eye(size))
    for i in range(N):
        cons.extend(_bound_lmi(cp, b, Xs[i], Ys[i], p.r_max) for b in p.bounds)
    if p.initial_states is not None:
        r2 = np.array([[p.r_max ** 2]])
        for X in ({id(x): x for x in Xs}).values():
            for x0 in p.initial_states:  # x0^T X^-1 x0 <= r_max^2 by Schur complement
                cons.append(_sym(cp.bmat([[r2, x0[None, :]], [x0[:, None], X]])) >> 0)
    Zs = []
    for X in ({id(x): x for x in Xs}).values():
        Z = cp.Variable((n, n), symmetric=True)
        cons.append(_sym(cp.bmat([[Z, np.eye(n)], [np.eye(n), X]])) >> 0)
        Zs.append(Z)
    W0 = np.eye(n) if p.cost_weight is None else p.cost_weight
    return cons, Xs, Ys, sum(cp.trace(W0 @ Z) for Z in Zs)


@dataclass(frozen=True)
class _Parts:
    """A polytopic problem that falls apart: with the inputs in the coordinates v = T u, every vertex's
    data is block diagonal over ``parts`` (state, input and disturbance indices of each)."""

    T: np.ndarray
    parts: tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]


def _independent_parts(p: PolytopicProblem) -> _Parts | None:
    """The independent subsystems of ``p``, or None when it has one (or none can be found).

    v = T u with T = m independent rows of B_0 (QR with column pivoting), so that B_i T^-1 is sparse
    when each input acts on the plant through one row (a mixer, an allocation). Parts are the
    connected components of the graph whose edges are the nonzero entries of A_i, B_i T^-1, G_i, Q,
    T^-T R T^-1 and the cost weight, each bound (F, H T^-1) and each initial state.

    Why it is exact: with data block diagonal over the parts, flipping the sign of one part's states,
    inputs and disturbances maps every feasible (X, Y_i, Z, gamma) to a feasible point of equal cost;
    the average over all flips is feasible (the LMIs are convex) and block diagonal. So the least cost
    is reached with X, Y_i and Z block diagonal, and then each LMI is the direct sum of its parts' LMIs.
    """
    import scipy.linalg as sla

    n, m = p.B_vertices[0].shape
    if m == 0 or n < 2:
        return None
    _, _, piv = sla.qr(p.B_vertices[0].T, pivoting=True)
    T = p.B_vertices[0][np.sort(piv[:m]), :]
    if np.linalg.cond(T) > 1e8:
        return None
    Ti = np.linalg.inv(T)
    r = 0 if p.G_vertices is None else p.G_vertices[0].shape[1]
    size = n + m + r
    edges = np.zeros((size, size), dtype=bool)

    def nonzero(M: np.ndarray) -> np.ndarray:
        return np.abs(M) > 1e-12 * max(float(np.abs(M).max()), 1e-300)

    S, U, W = slice(0, n), slice(n, n + m), slice(n + m, size)
    for i in range(p.n_vertices):
        edges[S, S] |= nonzero(p.A_vertices[i])
        edges[S, U] |= nonzero(p.B_vertices[i] @ Ti)
        if p.G_vertices is not None:
            edges[S, W] |= nonzero(p.G_vertices[i])
    edges[S, S] |= nonzero(p.Q)
    edges[U, U] |= nonzero(Ti.T @ p.R @ Ti)
    if p.cost_weight is not None:
        edges[S, S] |= nonzero(p.cost_weight)
    rows = [np.concatenate([b.F, b.H @ Ti, np.zeros(r)]) for b in p.bounds]
    if p.initial_states is not None:
        rows += [np.concatenate([x0, np.zeros(m + r)]) for x0 in p.initial_states]
    for row in rows:
        idx = np.flatnonzero(nonzero(row))
        edges[np.ix_(idx, idx)] = True
    edges |= edges.T
    label = -np.ones(size, dtype=int)
    count = 0
    for start in range(size):
        if label[start] >= 0:
            continue
        label[start], stack = count, [start]
        while stack:
            k = stack.pop()
            for j in np.flatnonzero(edges[k]):
                if label[j] < 0:
                    label[j] = count
                    stack.append(j)
        count += 1
    if count < 2:
        return None
    parts = []
    for c in range(count):
        members = np.flatnonzero(label == c)
        states, inputs, dist = members[members < n], members[(members >= n) & (members < n + m)] - n, \
            members[members >= n + m] - n - m
        if states.size == 0:
            return None  # an input or a disturbance that reaches no state: leave such a problem whole
        parts.append((states, inputs, dist))
    return _Parts(T, tuple(parts))


def _part_problem(p: PolytopicProblem, parts: _Parts, k: int) -> PolytopicProblem:
    """Part ``k`` of ``p`` (inputs in v coordinates; the entries below 1e-12 of the largest dropped)."""
    s, u, w = parts.parts[k]
    Ti = np.linalg.inv(parts.T)

    def clean(M: np.ndarray) -> np.ndarray:
        return np.where(np.abs(M) > 1e-12 * max(float(np.abs(M).max()), 1e-300), M, 0.0)

    keep = [b for b in p.bounds if np.any(np.abs(b.F[s]) > 0) or np.any(np.abs((b.H @ Ti)[u]) > 0)]
    x0 = None
    if p.initial_states is not None:
        mine = [x[s] for x in p.initial_states if np.any(x[s] != 0)]
        x0 = np.array(mine) if mine else None
    Rv = Ti.T @ p.R @ Ti
    return replace(
        p,
        A_vertices=tuple(A[np.ix_(s, s)] for A in p.A_vertices),
        B_vertices=tuple(clean(B @ Ti)[np.ix_(s, u)] for B in p.B_vertices),
        G_vertices=None if p.G_vertices is None or w.size == 0 else tuple(G[np.ix_(s, w)] for G in p.G_vertices),
        Q=p.Q[np.ix_(s, s)], R=clean(0.5 * (Rv + Rv.T))[np.ix_(u, u)],
        bounds=tuple(LinearBound(b.name, b.F[s], (b.H @ Ti)[u], b.limit, b.kind) for b in keep),
        initial_states=x0,
        cost_weight=None if p.cost_weight is None else p.cost_weight[np.ix_(s, s)],
    )


def _build_polytopic(cp: Any, p: PolytopicProblem, gamma_sq: float | None, minimise_gamma: bool):  # noqa: ANN202
    """The convex problem of Theorem 9, split into :func:`_independent_parts` where ``p`` has them.

    Returns (problem, g2, values) with ``values()`` the solution's X_i (N, n, n) and Y_i (N, m, n)
    in ``p``'s coordinates."""
    N = p.n_vertices
    n, m = p.B_vertices[0].shape
    g2: Any = gamma_sq
    cons: list[Any] = []
    if p.G_vertices is not None and minimise_gamma:
        g2 = cp.Variable(nonneg=True)
        cons.append(g2 <= GAMMA_MAX ** 2)
    scale = 1.0 + max(float(np.abs(a).max()) for a in p.A_vertices)
    split = _independent_parts(p)
    pieces = [(p, None)] if split is None else [(_part_problem(p, split, k), split.parts[k])
                                                 for k in range(len(split.parts))]
    built = []
    cost: Any = 0.0
    for sub, _ in pieces:
        c, Xs, Ys, part_cost = _polytopic_part(cp, sub, g2, scale)
        cons.extend(c)
        built.append((Xs, Ys))
        cost = cost + part_cost
    if p.G_vertices is not None and minimise_gamma:
        objective = cp.Minimize(cost + p.gamma_weight * g2)
    else:
        objective = cp.Minimize(cost)

    def values() -> tuple[np.ndarray, np.ndarray]:
        X = np.zeros((N, n, n))
        Yv = np.zeros((N, m, n))
        for (sub, idx), (Xs, Ys) in zip(pieces, built):
            s, u = (np.arange(n), np.arange(m)) if idx is None else (idx[0], idx[1])
            for i in range(N):
                X[i][np.ix_(s, s)] = 0.5 * (Xs[i].value + Xs[i].value.T)
                Yv[i][np.ix_(u, s)] = np.asarray(Ys[i].value).reshape(u.size, s.size)
        Y = Yv if split is None else np.einsum("ab,ibc->iac", np.linalg.inv(split.T), Yv)  # u = T^-1 v
        return X, Y

    return cp.Problem(objective, cons), g2, values


def synthesize_polytopic(problem: PolytopicProblem) -> PolytopicGain:
    """Vertex gains K_i = Y_i X^-1 of Theorem 9 ((188)-(189)), checked at every vertex.

    Raises
    ------
    SynthesisError
        Non-finite model, infeasible LMIs (names the vertex pair or bound), or a
        vertex loop A_i + B_i K_i that is not Hurwitz.
    """
    import cvxpy as cp

    what = "polytopic synthesis (188)-(189)"
    for i, (A, B) in enumerate(zip(problem.A_vertices, problem.B_vertices)):
        _check_stabilisable(A, B, f"{what}, vertex {i}")
    t, sc = _diagonal_scaling(problem.A_vertices, problem.B_vertices, problem.Q, problem.R)
    p = _scaled_polytopic(problem, t, sc)
    gamma_sq = None if p.gamma is None else float(p.gamma) ** 2
    prob, g2, values = _build_polytopic(cp, p, gamma_sq, gamma_sq is None)
    status = _solve(prob, p.solver)
    if status == "infeasible" or status.startswith("failed"):
        gtxt = "" if gamma_sq is None or p.G_vertices is None else f" with gamma = {math.sqrt(gamma_sq):.4g}"
        why = ("no common Lyapunov matrix stabilises all vertex pairs (188)" if p.lyapunov == "common"
               else "a vertex LMI (189) is infeasible")
        bounds = f" under bounds {[f'{b.kind} {b.name} <= {b.limit:.4g}' for b in p.bounds]}" if p.bounds else ""
        raise SynthesisError(f"{what}: {why}{gtxt}{bounds} for r_max = {p.r_max:.4g} ({status})")
    if p.G_vertices is not None and gamma_sq is None:
        gamma_sq = float(g2.value)
    N = p.n_vertices
    X_s, Y_s = values()
    Xv = [X_s[i] * np.outer(t, t) for i in range(N)]  # back to the original coordinates
    K = np.stack([(sc[:, None] * _gain_from(X_s[i], Y_s[i], None)) / t[None, :] for i in range(N)])
    p = problem
    eig = np.array([[np.linalg.eigvals(p.A_vertices[j] + p.B_vertices[j] @ K[i]) for j in range(N)]
                    for i in range(N)])
    for i in range(N):
        if eig[i, i].real.max() >= 0:
            raise SynthesisError(f"{what}: vertex {i} closed loop is not Hurwitz "
                                 f"(max Re(eig) = {eig[i, i].real.max():.3g})")
    margins = []
    for i in range(N):
        for mg in _margins(p.bounds, K[i], Xv[i], p.r_max):
            if mg.worst_case > mg.limit * (1 + 1e-4):
                raise SynthesisError(f"{what}: bound {mg.name!r} not kept at vertex {i} "
                                     f"({mg.worst_case:.4g} > {mg.limit:.4g})")
            margins.append(BoundMargin(f"{mg.name} @ vertex {i}", mg.kind, mg.limit, mg.worst_case))
        if p.initial_states is not None:
            worst = max(float(x0 @ np.linalg.solve(Xv[i], x0)) for x0 in p.initial_states)
            if worst > p.r_max ** 2 * (1 + 1e-4):
                raise SynthesisError(f"{what}: an initial state lies outside the ellipsoid of vertex {i} "
                                     f"(x0^T P x0 = {worst:.4g} > r_max^2 = {p.r_max ** 2:.4g})")
    gamma = None if p.G_vertices is None else math.sqrt(gamma_sq)  # type: ignore[arg-type]
    return PolytopicGain(K=_frozen(K), X=_frozen(np.stack(Xv)), gamma=gamma, lyapunov=p.lyapunov,
                         eigenvalues=eig, solver=status, margins=tuple(margins))


def _scaled_polytopic(p: PolytopicProblem, t: np.ndarray, s: np.ndarray) -> PolytopicProblem:
    """:func:`_scaled_problem` for every vertex."""

    bounds = tuple(LinearBound(b.name, b.F * t, b.H * s, b.limit, b.kind) for b in p.bounds)
    return replace(
        p,
        A_vertices=tuple(A * t[None, :] / t[:, None] for A in p.A_vertices),
        B_vertices=tuple(B * s[None, :] / t[:, None] for B in p.B_vertices),
        G_vertices=None if p.G_vertices is None else tuple(G / t[:, None] for G in p.G_vertices),
        Q=p.Q * np.outer(t, t), R=p.R * np.outer(s, s), bounds=bounds,
        initial_states=None if p.initial_states is None else p.initial_states / t[None, :],
        # the objective stays trace(W0 Z) in the original coordinates, W0 = I by default
        cost_weight=(np.eye(t.size) if p.cost_weight is None else p.cost_weight) / np.outer(t, t),
    )


# --------------------------------------------------------------------------- scheduling (194), (226)


def bounding_box_vertices(lower: Sequence[float], upper: Sequence[float]) -> np.ndarray:
    """The 2^k corners of the box [lower, upper], shape (2^k, k).

    Vertex v takes parameter j at its upper bound when bit j of v is 1 (bit 0 is
    parameter 0): for one parameter, vertex 0 is the lower bound, vertex 1 the upper.
    """
    lo, hi = _box(lower, upper)
    k = lo.size
    v = np.arange(2 ** k)[:, None]
    bits = (v >> np.arange(k)[None, :]) & 1
    return np.where(bits == 1, hi[None, :], lo[None, :])


def bounding_box_weights(theta: Sequence[float], lower: Sequence[float], upper: Sequence[float]) -> np.ndarray:
    """Convex weights mu_v of the box corners (bounding-box method of (194), (226)).

    mu_v = prod_j (s_j if bit j of v else 1 - s_j), s_j = (theta_j - lower_j) / (upper_j - lower_j)
    clipped to [0, 1]; so mu >= 0, sum mu = 1 and sum mu_v vertex_v = theta inside
    the box (multilinear interpolation). Vertex order as :func:`bounding_box_vertices`.
    """
    lo, hi = _box(lower, upper)
    th = np.asarray(theta, dtype=float).ravel()
    if th.shape != lo.shape:
        raise ValueError(f"theta must have {lo.size} entries, got {th.size}")
    if not np.isfinite(th).all():
        raise ValueError("theta has non-finite entries")
    s = np.clip((th - lo) / (hi - lo), 0.0, 1.0)
    k = lo.size
    v = np.arange(2 ** k)[:, None]
    bits = (v >> np.arange(k)[None, :]) & 1
    return np.prod(np.where(bits == 1, s[None, :], 1.0 - s[None, :]), axis=1)


def _box(lower: Sequence[float], upper: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    lo = np.asarray(lower, dtype=float).ravel()
    hi = np.asarray(upper, dtype=float).ravel()
    if lo.shape != hi.shape or lo.size == 0:
        raise ValueError(f"lower and upper must be non-empty and of equal length, got {lo.size} and {hi.size}")
    if not (np.isfinite(lo).all() and np.isfinite(hi).all() and np.all(hi > lo)):
        raise ValueError("bounds must be finite with upper > lower")
    return lo, hi


def schedule_gain(gains: Any, weights: Sequence[float]) -> np.ndarray:
    """K(mu) = sum_i mu_i K_i (194) for vertex gains (N, m, n) and weights (N,)."""
    K = np.asarray(gains, dtype=float)
    w = np.asarray(weights, dtype=float).ravel()
    if K.ndim != 3 or K.shape[0] != w.size:
        raise ValueError(f"gains must be (N, m, n) with N = {w.size}, got shape {K.shape}")
    return np.tensordot(w, K, axes=1)
