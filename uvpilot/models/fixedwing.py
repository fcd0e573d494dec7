"""The fixed-wing UAV of thesis chapter 5: the linear model (232) about its trim, its surfaces and (229).

State (perturbations about a wings-level trim at ``trim_speed_mps``, stability axes, SI units,
angles in rad)::

    x = [v, alpha, q, theta | beta, p, r, phi, psi]      (longitudinal | lateral)
    u = [elevator, throttle | aileron, rudder]          (rad; the throttle too, as the thesis writes it)
    y = [v, chi]  with the course chi = psi + beta       (the output of (232), see below)

The matrices are those of section 5.3 (source [180]) with the corrections recorded in
docs/thesis-deviations.md: the fourth lateral state is the bank angle ``phi`` (its
``g/V`` entry in the beta row says so) with ``phi' = p``; the heading is a fifth lateral
state with ``psi' = r`` (level flight); the throttle column of ``B_f`` is ``[X_dt, 0, 0, 0]``.
The course is ``psi + beta`` (beta > 0 is the wind from the right: the velocity points right
of the nose), which the thesis's ``psi - beta`` writes with the opposite sign of beta.

Position follows the planar kinematics (229) with the speed ``V_trim + v`` and the course
``chi``, exactly over each step for a constant speed and turn rate (an arc); the altitude
follows the flight-path angle ``gamma = theta - alpha`` (h' = V sin gamma), which the
thesis holds constant by assumption (section 5.1.1).

The surfaces: the command is rate limited, then amplitude limited (238) to +-25 deg
(section 5.3.1), then a fault of (234) may replace it: ``stuck`` at a value (or where it
was), ``floating`` (a broken linkage: the surface trails at zero deflection about trim while
its servo still moves), ``outage`` (the actuator is dead: no deflection about trim, no servo
pulse), ``loe`` (loss of effectiveness: ``(1 - value) u``), each from ``start_s``.

References
----------
Thesis sections 5.1.1-5.1.2, equations (229), (232), (234), (238), and 5.3 for the matrices.
B. L. Stevens, F. L. Lewis, *Aircraft Control and Simulation*, 2nd ed. (the F-16 model of
L. T. Nguyen et al., NASA TP-1538, 1979: elevator +-25 deg at 60 deg/s, aileron 80 deg/s,
rudder 120 deg/s), for the rate limits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from uvpilot.models.discretisation import zoh

__all__ = ["SURFACE_NAMES", "SURFACE_FAULT_KINDS", "STATE_NAMES", "N_STATES", "N_INPUTS", "TRACKED_STATE_NAMES",
           "N_TRACKED_STATES", "N_OUTPUTS", "FixedWingParams",
           "SurfaceFault", "Surfaces", "FixedWingSim", "planar_step", "course_rad"]

#: the inputs u of (232), in order
SURFACE_NAMES = ("elevator", "throttle", "aileron", "rudder")
#: the faults of (234) a surface can have (see the module docstring)
SURFACE_FAULT_KINDS = ("stuck", "floating", "outage", "loe")
STATE_NAMES = ("v", "alpha", "q", "theta", "beta", "p", "r", "phi", "psi")
N_STATES = len(STATE_NAMES)
N_INPUTS = len(SURFACE_NAMES)
_I_V, _I_ALPHA, _I_Q, _I_THETA, _I_BETA, _I_P, _I_R, _I_PHI, _I_PSI = range(N_STATES)
#: the states the inner laws track: (232)'s nine and the altitude h (m, up) of the kinematics
TRACKED_STATE_NAMES = (*STATE_NAMES, "h")
N_TRACKED_STATES = len(TRACKED_STATE_NAMES)
#: the outputs the inner laws make follow a reference: [v, chi, h]
N_OUTPUTS = 3
_I_H = N_STATES


def _matrix(name: str, value: object, shape: tuple[int, int]) -> np.ndarray:
    a = np.array(value, dtype=float, ndmin=2)
    if a.shape != shape:
        raise ValueError(f"{name} must be {shape[0]} x {shape[1]}, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite")
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class FixedWingParams:
    """An airframe: the linear model about its trim and its surfaces.

    Parameters
    ----------
    name:
        The airframe's name.
    trim_speed_mps:
        V_trim, the airspeed the matrices are linearised about, m/s.
    gravity_mps2:
        g, m/s^2.
    a_long, b_long:
        A_f (4 x 4, states v, alpha, q, theta) and B_f (4 x 2, elevator, throttle).
    a_lat, b_lat:
        A_l (4 x 4, states beta, p, r, phi) and B_l (4 x 2, aileron, rudder).
    limit_rad:
        Amplitude limit u_max of (238) of every control surface (elevator, aileron, rudder), rad.
    throttle_limit:
        The throttle's range about trim, +-, in the unit of B_f's throttle column (None: the
        surfaces' ``limit_rad``, the thesis's reading of (238); see docs/thesis-deviations.md,
        "The throttle's range").
    rate_limit_rad_s:
        Slew limit of each input (elevator, throttle, aileron, rudder), rad/s.
    speed_min_mps, speed_max_mps:
        The airspeeds a mission may ask for: the band about V_trim where the linear model is used.
    """

    name: str
    trim_speed_mps: float
    gravity_mps2: float
    a_long: np.ndarray
    b_long: np.ndarray
    a_lat: np.ndarray
    b_lat: np.ndarray
    limit_rad: float = math.radians(25.0)
    throttle_limit: float | None = None
    rate_limit_rad_s: tuple[float, ...] = tuple(math.radians(r) for r in (60.0, 60.0, 80.0, 120.0))
    speed_min_mps: float = 0.0
    speed_max_mps: float = math.inf

    def __post_init__(self) -> None:
        for key in ("a_long", "a_lat"):
            object.__setattr__(self, key, _matrix(key, getattr(self, key), (4, 4)))
        for key in ("b_long", "b_lat"):
            object.__setattr__(self, key, _matrix(key, getattr(self, key), (4, 2)))
        rates = tuple(float(r) for r in self.rate_limit_rad_s)
        if len(rates) != N_INPUTS or not all(math.isfinite(r) and r > 0 for r in rates):
            raise ValueError(f"rate_limit_rad_s must be {N_INPUTS} finite numbers > 0, got {self.rate_limit_rad_s!r}")
        object.__setattr__(self, "rate_limit_rad_s", rates)
        if self.throttle_limit is None:
            object.__setattr__(self, "throttle_limit", self.limit_rad)
        for key in ("trim_speed_mps", "gravity_mps2", "limit_rad", "throttle_limit"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{key} must be a finite number > 0, got {v!r}")
        if not (0 <= self.speed_min_mps < self.trim_speed_mps < self.speed_max_mps):
            raise ValueError(f"expected speed_min_mps < trim_speed_mps < speed_max_mps, got {self.speed_min_mps!r}, "
                             f"{self.trim_speed_mps!r}, {self.speed_max_mps!r}")

    @property
    def input_limits(self) -> np.ndarray:
        """u_max of (238) per input [elevator, throttle, aileron, rudder]."""
        return np.array([self.limit_rad, self.throttle_limit, self.limit_rad, self.limit_rad])

    def state_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) of (232) over the nine states: blockdiag(A_f, A_l) and the heading row psi' = r."""
        A = np.zeros((N_STATES, N_STATES))
        B = np.zeros((N_STATES, N_INPUTS))
        A[0:4, 0:4] = self.a_long
        A[4:8, 4:8] = self.a_lat
        A[_I_PSI, _I_R] = 1.0  # level flight: psi' = (q sin phi + r cos phi) / cos theta ~ r
        B[0:4, 0:2] = self.b_long
        B[4:8, 2:4] = self.b_lat
        return A, B

    @staticmethod
    def output_matrix() -> np.ndarray:
        """C of (232): y = [v, chi], chi = psi + beta."""
        C = np.zeros((2, N_STATES))
        C[0, _I_V] = 1.0
        C[1, _I_PSI] = 1.0
        C[1, _I_BETA] = 1.0
        return C

    def tracking_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C) of the model the inner laws track: (232) with the altitude as a tenth state.

        Section 5.1.1 assumes the altitude constant; an aircraft holds it only if a loop does (a
        speed change is otherwise flown as a climb or a dive). The altitude row is the
        linearised kinematics h' = V sin(theta - alpha) ~ V_trim (theta - alpha), and the
        outputs are y = [v, chi, h] (docs/thesis-deviations.md, "Fixed-wing altitude loop").
        """
        A9, B9 = self.state_matrices()
        A = np.zeros((N_TRACKED_STATES, N_TRACKED_STATES))
        A[:N_STATES, :N_STATES] = A9
        A[_I_H, _I_THETA] = self.trim_speed_mps
        A[_I_H, _I_ALPHA] = -self.trim_speed_mps
        B = np.zeros((N_TRACKED_STATES, N_INPUTS))
        B[:N_STATES] = B9
        C = np.zeros((N_OUTPUTS, N_TRACKED_STATES))
        C[:2, :N_STATES] = self.output_matrix()
        C[2, _I_H] = 1.0
        return A, B, C


def course_rad(x: np.ndarray) -> float:
    """The course chi = psi + beta of a state."""
    return float(x[_I_PSI] + x[_I_BETA])


def planar_step(north_m: float, east_m: float, chi_rad: float, speed_mps: float, omega_rad_s: float,
                dt_s: float) -> tuple[float, float]:
    """(229) over ``dt_s`` for a constant speed and course rate, exactly: an arc of radius v / omega.

    ``chi_rad`` is the course at the start of the step; north is x, east is y of (229).
    """
    w_dt = omega_rad_s * dt_s
    if abs(w_dt) < 1e-9:  # the straight-line limit (the arc's chord differs by O(w_dt^2))
        c = chi_rad + 0.5 * w_dt
        return north_m + speed_mps * dt_s * math.cos(c), east_m + speed_mps * dt_s * math.sin(c)
    k = speed_mps / omega_rad_s
    return (north_m + k * (math.sin(chi_rad + w_dt) - math.sin(chi_rad)),
            east_m + k * (math.cos(chi_rad) - math.cos(chi_rad + w_dt)))


@dataclass(frozen=True)
class SurfaceFault:
    """A fault of (234) on one input from ``start_s`` (until ``end_s``).

    ``stuck``: u = value (rad; None: where the surface was when the fault began, before that
    step's motion); ``floating``
    and ``outage``: u = 0 about trim (sigma = 1, u_bar = 0); ``loe``: u = (1 - value) u_healthy.
    """

    surface: str
    kind: str
    start_s: float
    end_s: float = math.inf
    value: float | None = None

    def __post_init__(self) -> None:
        if self.surface not in SURFACE_NAMES:
            raise ValueError(f"surface must be one of {', '.join(SURFACE_NAMES)}, got {self.surface!r}")
        if self.kind not in SURFACE_FAULT_KINDS:
            raise ValueError(f"fault kind must be one of {', '.join(SURFACE_FAULT_KINDS)}, got {self.kind!r}")
        if not (math.isfinite(self.start_s) and self.start_s >= 0 and self.end_s > self.start_s):
            raise ValueError("a fault needs 0 <= start_s < end_s")
        if self.kind == "loe" and not (self.value is not None and 0.0 <= self.value <= 1.0):
            raise ValueError("a loe fault's value is a fraction in [0, 1]")
        if self.kind in ("floating", "outage") and self.value is not None:
            raise ValueError(f"a {self.kind} fault takes no value")
        if self.value is not None and not math.isfinite(self.value):
            raise ValueError("a fault value must be finite")

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.end_s


class Surfaces:
    """The four inputs: rate limit, amplitude limit (238), then the faults (234) in list order.

    ``step(dt_s, t_s, command)`` moves each healthy actuator towards its command at most
    ``rate_limit_rad_s * dt_s`` and clips it to its limit (``input_limits``); the deflection delivered is
    that position with the active faults applied (a stuck value is clipped to the limit too).
    """

    def __init__(self, params: FixedWingParams, faults: Sequence[SurfaceFault] = ()) -> None:
        self.params = params
        self._faults: list[SurfaceFault] = list(faults)
        self.reset()

    def reset(self) -> None:
        self.position = np.zeros(N_INPUTS)  # the healthy actuators' positions, rad
        self.delivered = np.zeros(N_INPUTS)
        self._stuck: dict[SurfaceFault, float] = {}

    @property
    def faults(self) -> tuple[SurfaceFault, ...]:
        return tuple(self._faults)

    def add_fault(self, fault: SurfaceFault) -> None:
        self._faults.append(fault)

    def clear_faults(self, surface: str) -> None:
        self._faults = [f for f in self._faults if f.surface != surface]
        self._stuck = {f: v for f, v in self._stuck.items() if f.surface != surface}

    def powered(self, t_s: float) -> np.ndarray:
        """Which servos still get a pulse (an outage's does not)."""
        return np.array([not any(f.active(t_s) and f.kind == "outage" and f.surface == name for f in self._faults)
                         for name in SURFACE_NAMES])

    def step(self, dt_s: float, t_s: float, command: np.ndarray) -> np.ndarray:
        p = self.params
        cmd = np.asarray(command, dtype=float)
        if cmd.shape != (N_INPUTS,) or not np.isfinite(cmd).all():
            raise ValueError(f"command must be {N_INPUTS} finite numbers, got {command!r}")
        before = self.position
        slew = np.asarray(p.rate_limit_rad_s) * dt_s
        lim = p.input_limits
        self.position = np.clip(self.position + np.clip(cmd - self.position, -slew, slew), -lim, lim)
        u = self.position.copy()
        for f in self._faults:
            if not f.active(t_s):
                continue
            j = SURFACE_NAMES.index(f.surface)
            if f.kind == "stuck":
                if f not in self._stuck:
                    self._stuck[f] = (float(before[j]) if f.value is None
                                      else float(np.clip(f.value, -lim[j], lim[j])))
                u[j] = self._stuck[f]
            elif f.kind == "loe":
                u[j] = (1.0 - f.value) * u[j]  # type: ignore[operator]
            else:  # floating, outage: sigma = 1, u_bar = 0 about trim
                u[j] = 0.0
        self.delivered = u
        return u

    def saturated(self) -> np.ndarray:
        return np.abs(self.position) >= self.params.input_limits - 1e-12


@dataclass
class FixedWingSim:
    """The linear model (232) sampled by zero-order hold, the surfaces and the kinematics (229).

    ``x`` holds the nine perturbation states; ``north_m``, ``east_m``, ``up_m`` the position.
    """

    params: FixedWingParams
    dt_s: float
    faults: Sequence[SurfaceFault] = ()
    x: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        A, B = self.params.state_matrices()
        self.Ad, self.Bd = zoh(A, B, self.dt_s)
        self.surfaces = Surfaces(self.params, self.faults)
        self.reset(0.0, 0.0, 0.0, 0.0)

    def reset(self, north_m: float, east_m: float, up_m: float, course_rad: float, dv_mps: float = 0.0) -> None:
        """Trimmed, wings level, on ``course_rad`` at ``V_trim + dv_mps``."""
        self.x = np.zeros(N_STATES)
        self.x[_I_V] = dv_mps
        self.x[_I_PSI] = course_rad
        self.north_m, self.east_m, self.up_m = float(north_m), float(east_m), float(up_m)
        self.surfaces.reset()

    @property
    def airspeed_mps(self) -> float:
        return self.params.trim_speed_mps + float(self.x[_I_V])

    @property
    def course_rad(self) -> float:
        return course_rad(self.x)

    @property
    def flight_path_rad(self) -> float:
        return float(self.x[_I_THETA] - self.x[_I_ALPHA])

    def step(self, t_s: float, command: np.ndarray) -> np.ndarray:
        """Advance ``dt_s`` from ``t_s`` with ``command`` (rad) held; returns the deflections delivered."""
        u = self.surfaces.step(self.dt_s, t_s, command)
        v0, chi0, gamma0 = self.airspeed_mps, self.course_rad, self.flight_path_rad
        self.x = self.Ad @ self.x + self.Bd @ u
        v1, chi1, gamma1 = self.airspeed_mps, self.course_rad, self.flight_path_rad
        v = 0.5 * (v0 + v1)
        # (229) with the step's mean speed and course rate; the horizontal speed is V cos gamma
        gamma = 0.5 * (gamma0 + gamma1)
        self.north_m, self.east_m = planar_step(self.north_m, self.east_m, chi0, v * math.cos(gamma),
                                                (chi1 - chi0) / self.dt_s, self.dt_s)
        self.up_m += v * math.sin(gamma) * self.dt_s
        return u
