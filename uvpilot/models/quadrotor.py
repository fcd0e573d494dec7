"""Unmanned quadrotor helicopter (UQH): nonlinear model (4), mixer (5), motors (7)-(10).

Frames. The thesis writes (4) in an earth frame with z up. We read it as
north-west-up (NWU): x north, y west, z up, with the body axes forward-left-up
and ZYX Euler angles (phi, theta, psi). Then (4)'s thrust direction
``R e_z = (c psi s theta c phi + s psi s phi, s psi s theta c phi - c psi s phi, c theta c phi)``
is the standard rotation, and our NED/FRD convention is reached by the rotation
of pi about x (:func:`to_nav_state`): north = x, east = -y, down = -z,
roll = phi, pitch = -theta, yaw = -psi.

State ``[x, y, z, phi, theta, psi, x', y', z', phi', theta', psi']`` (m, rad,
m/s, rad/s). Like (4), the model treats the Euler-angle accelerations as the
torques over the inertias; near hover they equal the body rates' derivatives.

Motors are ordered front, rear, left, right (F_1..F_4 of (5), Fig. 2.2): front
on +x_B, rear on -x_B, left on +y_B, right on -y_B; front and rear spin
clockwise seen from above, left and right counter-clockwise. The wrench is
``[u_z, u_theta, u_phi, u_psi]`` in the row order of (5).

Deviation from (5): its pitch row ``u_theta = L (F_1 - F_2)`` contradicts (4)
with the front motor on +x_B: a positive theta tilts the thrust towards +x
(nose down, (4)'s x'' = sin(theta) u_z / m), and that needs the rear motor to
push harder (the vehicle "tilts towards the slowest motor", 2.1.2). The moment
of a thrust F up at r = (L, 0, 0) about y is -L F, so we use the physical row
``u_theta = L (F_2 - F_1)``. Roll and yaw rows are as in (5).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.models.actuator import Actuator
from uvpilot.models.faults import FaultSpec
from uvpilot.models.ground_contact import GroundContact, GroundContactParams
from uvpilot.models.sensor_noise import SampledGaussianNoise
from uvpilot.models.signals import NavState
from uvpilot.models.vessel import ActuatorParams

__all__ = [
    "STATE_NAMES", "MOTOR_NAMES", "WRENCH_NAMES", "TRACKED_OUTPUTS",
    "QuadrotorParams",
    "mixer_matrix", "max_level_thrust_n", "wrench_from_thrust", "thrust_from_wrench",
    "derivatives", "hover_state", "hover_linearization", "output_matrix", "disturbance_matrix",
    "actuator_augmented_model",
    "to_nav_state", "from_nav_state",
    "BatteryDrain", "PayloadChange", "ForceDisturbance", "SensorNoise", "MotorBank", "QuadrotorSim",
]

#: Order of the entries of the quadrotor state vector (thesis earth frame, z up).
STATE_NAMES = ("x_m", "y_m", "z_m", "phi_rad", "theta_rad", "psi_rad",
               "vx_mps", "vy_mps", "vz_mps", "phi_rate_rad_s", "theta_rate_rad_s", "psi_rate_rad_s")
#: F_1..F_4 of (5).
MOTOR_NAMES = ("front", "rear", "left", "right")
#: Rows of (5).
WRENCH_NAMES = ("u_z_n", "u_theta_nm", "u_phi_nm", "u_psi_nm")
#: State indices of the tracked outputs x, y, z, psi (the rows of C in our (93)).
TRACKED_OUTPUTS = (0, 1, 2, 5)


_N = 12


def _vector(value: ArrayLike, size: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {arr.shape}")
    return arr


# --------------------------------------------------------------------------- parameters


@dataclass(frozen=True)
class QuadrotorParams:
    """Airframe, motor and limit parameters of (4)-(10) (Table 4.1 and the shipped airframes).

    Parameters
    ----------
    mass_kg, gravity_mps2:
        m and g of (4).
    ix_kgm2, iy_kgm2, iz_kgm2:
        I_x, I_y, I_z of (4).
    drag_translational_ns_m, drag_rotational_nms_rad:
        (K_1, K_2, K_3) in N s/m and (K_4, K_5, K_6) in N m s/rad of (4).
    arm_m, thrust_to_moment_m:
        L and C of (5).
    motor_gain_n, motor_bandwidth_rad_s:
        K_m (N per unit PWM) and omega_m of (7).
    thrust_limit_n, thrust_rate_limit_n_s:
        Phi_d and Phi_r of (9)-(10); thrust is held in [0, Phi_d].
    pwm_min, pwm_max, pwm_rate_limit_per_s:
        The PWM amplitude range and rate limit (4.1.3, 4.2.3); the rate limit may be inf.
    name:
        The airframe's name.
    ground:
        The landing gear on the ground (:class:`GroundContactParams`; not part of (4)).
    """

    mass_kg: float
    gravity_mps2: float
    ix_kgm2: float
    iy_kgm2: float
    iz_kgm2: float
    drag_translational_ns_m: tuple[float, float, float]
    drag_rotational_nms_rad: tuple[float, float, float]
    arm_m: float
    thrust_to_moment_m: float
    motor_gain_n: float
    motor_bandwidth_rad_s: float
    thrust_limit_n: float
    thrust_rate_limit_n_s: float
    pwm_min: float = 0.0
    pwm_max: float = 0.05
    pwm_rate_limit_per_s: float = math.inf
    name: str = "quadrotor"
    ground: GroundContactParams = GroundContactParams()

    def __post_init__(self) -> None:
        for f in ("mass_kg", "gravity_mps2", "ix_kgm2", "iy_kgm2", "iz_kgm2", "arm_m", "thrust_to_moment_m",
                  "motor_gain_n", "motor_bandwidth_rad_s", "thrust_limit_n", "thrust_rate_limit_n_s"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{f} must be a finite number > 0, got {v!r}")
        for f in ("drag_translational_ns_m", "drag_rotational_nms_rad"):
            v = tuple(float(k) for k in getattr(self, f))
            if len(v) != 3 or not all(math.isfinite(k) and k >= 0 for k in v):
                raise ValueError(f"{f} must be three finite numbers >= 0, got {getattr(self, f)!r}")
            object.__setattr__(self, f, v)
        if not (math.isfinite(self.pwm_min) and math.isfinite(self.pwm_max) and 0 <= self.pwm_min < self.pwm_max):
            raise ValueError(f"need 0 <= pwm_min < pwm_max, got {self.pwm_min!r}, {self.pwm_max!r}")
        if not (self.pwm_rate_limit_per_s > 0):
            raise ValueError(f"pwm_rate_limit_per_s must be > 0 (inf for none), got {self.pwm_rate_limit_per_s!r}")
        if self.hover_pwm >= self.pwm_max:
            raise ValueError(f"the vehicle cannot hover: hover PWM {self.hover_pwm:.4g} >= pwm_max {self.pwm_max:.4g}")

    @property
    def weight_n(self) -> float:
        return self.mass_kg * self.gravity_mps2

    @property
    def hover_thrust_n(self) -> float:
        """Each motor's thrust at hover, m g / 4."""
        return self.weight_n / 4.0

    @property
    def hover_pwm(self) -> float:
        """Each motor's steady PWM at hover, m g / (4 K_m) from (7) at s = 0."""
        return self.hover_thrust_n / self.motor_gain_n

    def drag(self) -> np.ndarray:
        """(K_1, ..., K_6)."""
        return np.array(self.drag_translational_ns_m + self.drag_rotational_nms_rad)

    def inertia(self) -> np.ndarray:
        """(I_x, I_y, I_z)."""
        return np.array([self.ix_kgm2, self.iy_kgm2, self.iz_kgm2])

    def motor_actuator(self) -> ActuatorParams:
        """The lag (7)-(8) as an :class:`ActuatorParams`: a = omega_m, b = K_m omega_m, F in [0, Phi_d]."""
        return ActuatorParams(limit=self.thrust_limit_n, rate_limit=self.thrust_rate_limit_n_s,
                              a_per_s=self.motor_bandwidth_rad_s,
                              b_per_s=self.motor_gain_n * self.motor_bandwidth_rad_s,
                              unit="N", lower=0.0, upper=self.thrust_limit_n)


def mixer_matrix(params: QuadrotorParams) -> np.ndarray:
    """M of (5), ``[u_z, u_theta, u_phi, u_psi] = M [F_front, F_rear, F_left, F_right]``.

    Pitch row L (F_rear - F_front): see the module docstring for why it differs from (5).
    """
    L, C = params.arm_m, params.thrust_to_moment_m
    return np.array([
        [1.0, 1.0, 1.0, 1.0],
        [-L, L, 0.0, 0.0],
        [0.0, 0.0, L, -L],
        [C, C, -C, -C],
    ])


def max_level_thrust_n(params: QuadrotorParams, effectiveness: ArrayLike) -> float:
    """The most total thrust the motors give with zero pitch and roll torque, N.

    ``effectiveness`` (4,) front, rear, left, right, each in [0, 1]: motor i makes at most
    ``effectiveness_i K_m pwm_max``. With the mixer (5), zero pitch torque needs
    F_front = F_rear and zero roll torque F_left = F_right, so each opposite pair is held to
    its weaker motor: ``2 min(front, rear) + 2 min(left, right)`` (the yaw torque of the
    pairs is then ``2 C (min_fr - min_lr)``, which the pairs' split can trim only within
    this total, so this is an upper bound for a level hover that also holds its heading).
    """
    eff = _vector(effectiveness, 4, "effectiveness")
    if np.any((eff < 0) | (eff > 1)):
        raise ValueError(f"effectiveness must be in [0, 1], got {eff}")
    cap = eff * params.motor_gain_n * params.pwm_max
    return float(2.0 * min(cap[0], cap[1]) + 2.0 * min(cap[2], cap[3]))


def wrench_from_thrust(params: QuadrotorParams, thrust_n: ArrayLike) -> np.ndarray:
    """(5): the lift and torques of the four motor thrusts."""
    return mixer_matrix(params) @ _vector(thrust_n, 4, "thrust_n")


def thrust_from_wrench(params: QuadrotorParams, wrench: ArrayLike) -> np.ndarray:
    """The inverse of (5) (allocation): the motor thrusts that make ``wrench``.

    With a = u_z / 4, b = u_theta / (2 L), c = u_phi / (2 L), d = u_psi / (4 C):
    F_front = a - b + d, F_rear = a + b + d, F_left = a + c - d, F_right = a - c - d.
    """
    u_z, u_th, u_ph, u_ps = _vector(wrench, 4, "wrench")
    L, C = params.arm_m, params.thrust_to_moment_m
    a, b, c, d = u_z / 4.0, u_th / (2.0 * L), u_ph / (2.0 * L), u_ps / (4.0 * C)
    return np.array([a - b + d, a + b + d, a + c - d, a - c - d])


# --------------------------------------------------------------------------- model (4)


def derivatives(
    params: QuadrotorParams,
    state: ArrayLike,
    wrench: ArrayLike,
    mass_kg: float | None = None,
    force_n: ArrayLike | None = None,
) -> np.ndarray:
    """The right-hand side of (4) with drag.

    Parameters
    ----------
    state:
        The 12-state (see :data:`STATE_NAMES`).
    wrench:
        ``[u_z, u_theta, u_phi, u_psi]`` (N, N m, N m, N m).
    mass_kg:
        The current mass (payload included); None: ``params.mass_kg``.
    force_n:
        An external force (3,) in the earth frame (N), e.g. a gust; None: zero.
    """
    s = _vector(state, _N, "state")
    u_z, u_th, u_ph, u_ps = _vector(wrench, 4, "wrench")
    m = params.mass_kg if mass_kg is None else float(mass_kg)
    k1, k2, k3 = params.drag_translational_ns_m
    k4, k5, k6 = params.drag_rotational_nms_rad
    phi, theta, psi = s[3], s[4], s[5]
    vx, vy, vz, p, q, r = s[6:12]
    fx, fy, fz = (0.0, 0.0, 0.0) if force_n is None else _vector(force_n, 3, "force_n")
    sph, cph = math.sin(phi), math.cos(phi)
    sth, cth = math.sin(theta), math.cos(theta)
    sps, cps = math.sin(psi), math.cos(psi)
    out = np.empty(_N)
    out[0:6] = s[6:12]
    out[6] = ((sps * sph + cps * sth * cph) * u_z - k1 * vx + fx) / m
    out[7] = ((sps * sth * cph - cps * sph) * u_z - k2 * vy + fy) / m
    out[8] = (cth * cph * u_z - k3 * vz + fz) / m - params.gravity_mps2
    out[9] = (u_ph - k4 * p) / params.ix_kgm2
    out[10] = (u_th - k5 * q) / params.iy_kgm2
    out[11] = (u_ps - k6 * r) / params.iz_kgm2
    return out


def hover_state(x_m: float = 0.0, y_m: float = 0.0, z_m: float = 0.0) -> np.ndarray:
    """The hover equilibrium at a position: level, heading 0, at rest."""
    s = np.zeros(_N)
    s[0:3] = (x_m, y_m, z_m)
    return s


def hover_linearization(
    params: QuadrotorParams,
    input_kind: Literal["wrench", "thrust", "pwm"] = "wrench",
    include_drag: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """(6) at hover (u_z = m g, psi = 0) as (A, B) on our 12-state ordering.

    x'' = g theta, y'' = -g phi, z'' = du_z / m, phi'' = u_phi / I_x,
    theta'' = u_theta / I_y, psi'' = u_psi / I_z.

    Parameters
    ----------
    input_kind:
        "wrench": deviations of [u_z, u_theta, u_phi, u_psi] from [m g, 0, 0, 0];
        "thrust": motor thrust deviations (B M, as (119)); "pwm": PWM deviations with
        the static motor F = K_m u_pwm (B M K_m, as (93)).
    include_drag:
        Add the drag terms -K_i/m, -K_i/I that (6) drops (they are the only
        difference between (6) and the Jacobian of (4) at hover with psi = 0).
    """
    g, m = params.gravity_mps2, params.mass_kg
    ix, iy, iz = params.inertia()
    A = np.zeros((_N, _N))
    A[0:6, 6:12] = np.eye(6)
    A[6, 4] = g
    A[7, 3] = -g
    Bw = np.zeros((_N, 4))
    Bw[8, 0] = 1.0 / m
    Bw[10, 1] = 1.0 / iy
    Bw[9, 2] = 1.0 / ix
    Bw[11, 3] = 1.0 / iz
    if include_drag:
        K = params.drag()
        A[6:9, 6:9] -= np.diag(K[0:3] / m)
        A[9:12, 9:12] -= np.diag(K[3:6] / params.inertia())
    if input_kind == "wrench":
        return A, Bw
    if input_kind == "thrust":
        return A, Bw @ mixer_matrix(params)
    if input_kind == "pwm":
        return A, params.motor_gain_n * (Bw @ mixer_matrix(params))
    raise ValueError(f"input_kind must be 'wrench', 'thrust' or 'pwm', got {input_kind!r}")


def output_matrix(outputs: Sequence[int] = TRACKED_OUTPUTS) -> np.ndarray:
    """C of (93): rows selecting the tracked states (default x, y, z, psi)."""
    C = np.zeros((len(outputs), _N))
    for row, i in enumerate(outputs):
        if not 0 <= int(i) < _N:
            raise ValueError(f"output index must be in [0, {_N}), got {i!r}")
        C[row, int(i)] = 1.0
    return C


def disturbance_matrix(params: QuadrotorParams) -> np.ndarray:
    """G (12, 3): an earth-frame external force (N) enters the velocity rows as 1/m."""
    G = np.zeros((_N, 3))
    G[6:9, :] = np.eye(3) / params.mass_kg
    return G


def actuator_augmented_model(
    params: QuadrotorParams,
    outputs: Sequence[int] = TRACKED_OUTPUTS,
    include_drag: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The integral- and actuator-augmented hover model (125)-(126), input PWM.

    ``xb = [int eps (l), x (12), F (4)]`` with eps = y_ref - C x::

        xb' = Ab xb + Bb u_pwm + Gb [f_ext (3); y_ref (l)]
        Ab = [[0, -C, 0], [0, A, B_F], [0, 0, -omega_m I]],  Bb = [0; 0; K_m omega_m I]
        Gb = [[0, I], [G, 0], [0, 0]],  Cb = [I 0 0]

    B_F is (6)'s input matrix for motor thrusts and the last rows are (8). The fault
    model (126) is Eb = -[0; B_F; 0] L_f acting on the thrusts (f = L_f F, E = -B of (120)).

    Deviation: (125) states ``[x_a, u_pwm]`` of size l + n + 2m with blocks
    ``[[A_a, 0], [0, K_m omega_m]]`` and ``[B_a; -omega_m]``, which do not make a
    realisation of (8). The realisation of (8) with PWM as the input has the m
    thrusts as the extra states, so the size is l + n + m.

    Returns
    -------
    Ab (l+16, l+16), Bb (l+16, 4), Gb (l+16, 3+l), Cb (l, l+16): Cb picks the integrals
    (the output fed back by (127) is the full state here, by Assumption 6).
    """
    A, BF = hover_linearization(params, "thrust", include_drag)
    C = output_matrix(outputs)
    G = disturbance_matrix(params)
    l, n, m = C.shape[0], _N, 4
    wm, km = params.motor_bandwidth_rad_s, params.motor_gain_n
    N = l + n + m
    Ab = np.zeros((N, N))
    Ab[0:l, l:l + n] = -C
    Ab[l:l + n, l:l + n] = A
    Ab[l:l + n, l + n:] = BF
    Ab[l + n:, l + n:] = -wm * np.eye(m)
    Bb = np.zeros((N, m))
    Bb[l + n:, :] = km * wm * np.eye(m)
    Gb = np.zeros((N, 3 + l))
    Gb[0:l, 3:] = np.eye(l)
    Gb[l:l + n, 0:3] = G
    Cb = np.zeros((l, N))
    Cb[:, 0:l] = np.eye(l)
    return Ab, Bb, Gb, Cb


# --------------------------------------------------------------------------- frames


def to_nav_state(state: ArrayLike, t_s: float) -> NavState:
    """Our 12-state (NWU earth, FLU body) as a :class:`NavState` (NED earth, FRD body).

    The rotation of pi about x maps NWU to NED and FLU to FRD, and the ZYX Euler
    angles (phi, theta, psi) to (phi, -theta, -psi). Angle rates are (4)'s
    Euler-angle rates, which equal the body rates at hover.
    """
    s = _vector(state, _N, "state")
    return NavState(
        float(t_s), float(s[0]), float(-s[1]), float(-s[2]), float(s[6]), float(-s[7]), float(-s[8]),
        float(s[3]), float(-s[4]), float(-s[5]), float(s[9]), float(-s[10]), float(-s[11]),
    )


def from_nav_state(nav: NavState) -> np.ndarray:
    """The inverse of :func:`to_nav_state`."""
    return np.array([
        nav.north_m, -nav.east_m, -nav.down_m, nav.roll_rad, -nav.pitch_rad, -nav.yaw_rad,
        nav.vn_mps, -nav.ve_mps, -nav.vd_mps, nav.roll_rate_rad_s, -nav.pitch_rate_rad_s, -nav.yaw_rate_rad_s,
    ], dtype=float)


# --------------------------------------------------------------------------- environment and faults


@dataclass(frozen=True)
class BatteryDrain:
    """Battery voltage falling linearly in time, seen as a loss of thrust effectiveness (4.4.5).

    The voltage goes from ``start_v`` at ``start_s`` to ``end_v`` at ``end_s`` (a step
    when they are equal) and stays there. Effectiveness is linear in the voltage
    through (``full_v``, 1) and (``reference_v``, ``reference_effectiveness``):
    12.5 V -> 100 %, 11.7 V -> 80 % as in 4.4.5.
    """

    start_s: float = 0.0
    end_s: float = 0.0
    start_v: float = 12.5
    end_v: float = 11.7
    full_v: float = 12.5
    reference_v: float = 11.7
    reference_effectiveness: float = 0.8

    def __post_init__(self) -> None:
        vals = (self.start_s, self.end_s, self.start_v, self.end_v, self.full_v, self.reference_v,
                self.reference_effectiveness)
        if not all(math.isfinite(v) for v in vals):
            raise ValueError("battery drain numbers must be finite")
        if not 0 <= self.start_s <= self.end_s:
            raise ValueError("battery drain needs 0 <= start_s <= end_s")
        if not self.reference_v < self.full_v:
            raise ValueError("battery reference_v must be below full_v")
        if not 0 < self.reference_effectiveness < 1:
            raise ValueError("battery reference_effectiveness must be in (0, 1)")

    def voltage_v(self, t_s: float) -> float:
        if t_s < self.start_s:
            return self.start_v
        if t_s >= self.end_s:
            return self.end_v
        frac = (t_s - self.start_s) / (self.end_s - self.start_s)
        return self.start_v + frac * (self.end_v - self.start_v)

    def effectiveness(self, t_s: float) -> float:
        """Thrust at a given PWM relative to a full battery, clipped to [0, 1]."""
        slope = (1.0 - self.reference_effectiveness) / (self.full_v - self.reference_v)
        return min(1.0, max(0.0, 1.0 - slope * (self.full_v - self.voltage_v(t_s))))


@dataclass(frozen=True)
class PayloadChange:
    """A payload of ``mass_kg`` attached (> 0) or dropped (< 0) at ``t_s``, at the centre of mass."""

    t_s: float
    mass_kg: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t_s) and self.t_s >= 0 and math.isfinite(self.mass_kg)):
            raise ValueError("a payload change needs a finite t_s >= 0 and a finite mass_kg")


@dataclass(frozen=True)
class ForceDisturbance:
    """An external force ``force_n`` (3,) in the earth frame (z up) during [start_s, end_s)."""

    start_s: float
    end_s: float
    force_n: tuple[float, float, float]

    def __post_init__(self) -> None:
        f = tuple(float(v) for v in self.force_n)
        if len(f) != 3 or not all(math.isfinite(v) for v in f):
            raise ValueError("force_n must be three finite numbers")
        if not (math.isfinite(self.start_s) and 0 <= self.start_s < self.end_s):
            raise ValueError("a force disturbance needs 0 <= start_s < end_s")
        object.__setattr__(self, "force_n", f)

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.end_s


class SensorNoise(SampledGaussianNoise):
    """:class:`uvpilot.models.sensor_noise.SampledGaussianNoise` on the twelve states (4.1.3: 0.0001, 0.01 s)."""

    def __init__(self, variance: float = 1e-4, sample_period_s: float = 0.01, seed: int = 0,
                 size: int = _N) -> None:
        super().__init__(variance, sample_period_s, seed, size)


class MotorBank:
    """The four motors: PWM limits, lag (7)-(8), thrust limits (9)-(10), faults (11), battery.

    Per step the PWM command is clipped to [pwm_min, pwm_max] and moved at most
    ``pwm_rate_limit_per_s * dt`` from the last applied PWM; each motor's healthy
    thrust then follows (8) exactly over the step with its rate held within
    Phi_r and its value within [0, Phi_d] (the shared :class:`Actuator`); faults
    act on the thrust it delivers, then the battery effectiveness scales it.

    Parameters
    ----------
    params:
        The airframe.
    faults:
        Per motor name (``front`` ...), fault specs with ``actuator="thrust"``.
    battery:
        Voltage drain as a time-varying loss; None: a full battery.
    """

    def __init__(self, params: QuadrotorParams, faults: Mapping[str, Sequence[FaultSpec]] | None = None,
                 battery: BatteryDrain | None = None) -> None:
        self._params = params
        self._battery = battery
        faults = dict(faults or {})
        for name in faults:
            if name not in MOTOR_NAMES:
                raise ValueError(f"motor name must be one of {MOTOR_NAMES}, got {name!r}")
        act = params.motor_actuator()
        self._motors = []
        for name in MOTOR_NAMES:
            specs = tuple(faults.get(name, ()))
            for spec in specs:
                self._check_spec(spec)
            self._motors.append(Actuator(act, specs, name="thrust"))
        self.reset()

    @staticmethod
    def _check_spec(spec: FaultSpec) -> None:
        if not isinstance(spec, FaultSpec) or spec.actuator != "thrust":
            raise ValueError(f"a motor fault must be a FaultSpec with actuator='thrust', got {spec!r}")

    @property
    def pwm(self) -> np.ndarray:
        """The PWM applied in the last step (after amplitude and rate limits)."""
        return self._pwm.copy()

    @property
    def thrust_n(self) -> np.ndarray:
        """Delivered thrusts (after faults and battery), N."""
        return self._thrust.copy()

    @property
    def lost_thrust_n(self) -> np.ndarray:
        """Thrust each motor's faults (11) take from it, N: its healthy lagged thrust less its faulty
        output (before the battery's effectiveness); 0 for a healthy motor."""
        return np.array([m.position - m.output for m in self._motors])

    def add_fault(self, motor: str, spec: FaultSpec) -> None:
        """Inject a fault into one motor at run time."""
        if motor not in MOTOR_NAMES:
            raise ValueError(f"motor name must be one of {MOTOR_NAMES}, got {motor!r}")
        self._check_spec(spec)
        self._motors[MOTOR_NAMES.index(motor)].add_fault(spec)

    def effectiveness(self, t_s: float) -> float:
        return 1.0 if self._battery is None else self._battery.effectiveness(t_s)

    def reset(self, pwm: ArrayLike | float | None = None, t_s: float = 0.0) -> None:
        """Motors at rest at the steady thrust K_m u_pwm of ``pwm`` (default hover PWM)."""
        p = self._params
        u = np.full(4, p.hover_pwm) if pwm is None else np.broadcast_to(np.asarray(pwm, dtype=float), (4,)).copy()
        u = np.clip(u, p.pwm_min, p.pwm_max)
        self._pwm = u
        for mot, ui in zip(self._motors, u):
            mot.reset(p.motor_gain_n * ui)
        eff = self.effectiveness(t_s)
        self._thrust = np.array([mot.output for mot in self._motors]) * eff
        self._pwm_saturated = np.zeros(4, dtype=bool)
        self._pwm_rate_saturated = np.zeros(4, dtype=bool)

    def step(self, pwm: ArrayLike, t_s: float, dt_s: float) -> np.ndarray:
        """Apply ``pwm`` (4,) over [t_s, t_s + dt_s]; return the thrusts at the end."""
        p = self._params
        cmd = _vector(pwm, 4, "pwm")
        if not np.isfinite(cmd).all():
            raise ValueError(f"pwm must be finite, got {cmd!r}")
        clipped = np.clip(cmd, p.pwm_min, p.pwm_max)
        self._pwm_saturated = clipped != cmd
        step_max = p.pwm_rate_limit_per_s * dt_s
        moved = np.clip(clipped, self._pwm - step_max, self._pwm + step_max)
        self._pwm_rate_saturated = moved != clipped
        self._pwm = moved
        eff = self.effectiveness(t_s + dt_s)
        self._thrust = np.array([mot.step(u, t_s, dt_s) for mot, u in zip(self._motors, moved)]) * eff
        return self._thrust.copy()

    def diagnostics(self) -> dict[str, object]:
        return {
            "pwm": self._pwm.copy(),
            "thrust_n": self._thrust.copy(),
            "healthy_thrust_n": np.array([mot.position for mot in self._motors]),
            "pwm_saturated": self._pwm_saturated.copy(),
            "pwm_rate_saturated": self._pwm_rate_saturated.copy(),
            "thrust_rate_saturated": np.array([mot.rate_saturated for mot in self._motors]),
        }


class QuadrotorSim:
    """Model (4) driven through :class:`MotorBank`, with payload, external forces and sensor noise.

    Each step advances the motors exactly over [t, t + dt], then integrates (4)
    by RK4 with the mean of the start and end thrusts held (second order in the
    thrust's variation over the step), under the ground z = 0
    (:class:`uvpilot.models.ground_contact.GroundContact`, ``params.ground``): in
    the air the step is the RK4 step itself; on the ground the contact decides
    from the free accelerations at the step's start whether it lifts off or is
    held (normal force, friction, the landed state). A payload change or a force
    disturbance takes effect at the first step starting at or after its time.
    A state at z = 0 starts on the ground; a state below it is refused.

    Parameters
    ----------
    params:
        The airframe.
    motor_faults, battery:
        See :class:`MotorBank`.
    payload:
        Mass changes (inertia is kept: the payload sits at the centre of mass).
    disturbances:
        External earth-frame forces.
    noise:
        Sensor noise for :meth:`measure`; None: exact measurements.
    """

    def __init__(
        self,
        params: QuadrotorParams,
        motor_faults: Mapping[str, Sequence[FaultSpec]] | None = None,
        battery: BatteryDrain | None = None,
        payload: Sequence[PayloadChange] = (),
        disturbances: Sequence[ForceDisturbance] = (),
        noise: SensorNoise | None = None,
    ) -> None:
        self._params = params
        self.motors = MotorBank(params, motor_faults, battery)
        self._payload = tuple(sorted(payload, key=lambda c: c.t_s))
        self._disturbances = tuple(disturbances)
        self._noise = noise
        self.ground = GroundContact(params.ground, params.gravity_mps2)
        self.reset()

    @property
    def params(self) -> QuadrotorParams:
        return self._params

    @property
    def state(self) -> np.ndarray:
        return self._state.copy()

    @property
    def t_s(self) -> float:
        return self._t

    def mass_kg(self, t_s: float) -> float:
        """Airframe mass plus the payload changes made at or before ``t_s``."""
        m = self._params.mass_kg + sum(c.mass_kg for c in self._payload if c.t_s <= t_s)
        if m <= 0:
            raise ValueError(f"payload changes leave a mass of {m:.4g} kg at t = {t_s:.4g} s")
        return m

    def force_n(self, t_s: float) -> np.ndarray:
        f = np.zeros(3)
        for d in self._disturbances:
            if d.active(t_s):
                f += d.force_n
        return f

    def reset(self, state: ArrayLike | None = None, t_s: float = 0.0, pwm: ArrayLike | float | None = None) -> None:
        """Put the vehicle at ``state`` (default hover at the origin) with the motors steady at ``pwm``."""
        self._state = hover_state() if state is None else _vector(state, _N, "state").copy()
        self.ground.reset(self._state)
        self._t = float(t_s)
        self.motors.reset(pwm, t_s)
        if self._noise is not None:
            self._noise.reset()

    def step(self, pwm: ArrayLike, dt_s: float) -> np.ndarray:
        """Apply the motor PWM ``pwm`` (4,) for ``dt_s``; return the true state afterwards."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        t0 = self._t
        f0 = self.motors.thrust_n
        f1 = self.motors.step(pwm, t0, dt_s)
        wrench = wrench_from_thrust(self._params, 0.5 * (f0 + f1))
        mass = self.mass_kg(t0)
        force = self.force_n(t0)
        p = self._params
        self._state = self.ground.step(lambda x: derivatives(p, x, wrench, mass, force), self._state, mass, dt_s)
        self._t = t0 + dt_s
        return self._state.copy()

    def measure(self) -> np.ndarray:
        """The state as the sensors report it now (with noise when configured)."""
        if self._noise is None:
            return self._state.copy()
        return self._noise.measure(self._state, self._t)

    def nav_state(self) -> NavState:
        """The measured state in NED (see :func:`to_nav_state`)."""
        return to_nav_state(self.measure(), self._t)

    def crashed(self) -> bool:
        """A touchdown since the reset came faster than ``params.ground.crash_speed_mps``."""
        return self.ground.crashed

    def landed(self) -> bool:
        """On the ground and at rest (see :class:`GroundContact`)."""
        return self.ground.landed

    def diagnostics(self) -> dict[str, object]:
        d = self.motors.diagnostics()
        d.update({"t_s": self._t, "mass_kg": self.mass_kg(self._t), "effectiveness": self.motors.effectiveness(self._t),
                  "force_n": self.force_n(self._t), "in_contact": self.ground.in_contact,
                  "landed": self.ground.landed, "normal_force_n": self.ground.normal_force_n})
        return d
