"""A quadrotor's failsafe landings: the routes flown, and a blind descent while navigation is gone.

Controlled landings reuse the quadrotor pipeline's ``land`` legs
(:mod:`uvpilot.guidance.quad_reference`): :func:`land_here_route` descends where the
vehicle is (the failsafe LAND), :func:`return_and_land_route` flies to home at the present
altitude and lands there (a quadrotor's RETURN, as ArduCopter's RTL lands at home).

Without a navigation solution nothing can be flown closed loop, and idle motors are a
fall. :class:`BlindDescent` then commands a thrust that makes the vehicle sink at
``sink_mps``, from the vertical axis of (4)::

    m dv/dt = m g - T cos(phi) cos(theta) - K_3 v          (v down, T the total thrust)

To go from the last known vertical speed ``v0`` to ``sink_mps`` it commands a down
acceleration ``a = +-accel_mps2`` until the dead-reckoned ``v`` reaches the sink rate,
then ``a = 0``; level, the thrust for that is ``T = m (g - a) - K_3 v``, i.e. per motor

    u_pwm = u_trim (g - a - K_3 v / m) / g,    u_trim = m g / (4 K_m)  ((7) at steady state)

For the thesis-4.1 airframe (m = 1.4 kg, g = 9.81 m/s^2, K_m = 120 N, K_3 = 0.01 N s/m)
u_trim = 13.734 / 480 = 0.0286125; accelerating from hover at 0.5 m/s^2 it is
0.0286125 x 9.31 / 9.81 = 0.0271542 for 0.8 s, then 0.0286125 x (1 - 0.004 / 13.734)
= 0.0286042 at 0.4 m/s. The drag is so small (time constant m / K_3 = 140 s) that a
steady thrust deficit alone would take minutes to reach the sink rate: hence the
acceleration phase. ``u_trim`` is the mean of the last PWMs the controller gave while
flying when that is within ``trim_band`` of the model's (its integral action has
absorbed a mass or motor error), else the model's.

Four equal PWMs make no moment ((5)), but they do not level a vehicle that was turning:
the angular rate at the moment navigation is lost persists (rotational drag K_5 / I_y =
0.4 /s), and a pitch rate of 0.07 rad/s becomes a 10 degree tilt, metres per second of
horizontal speed and a faster sink within a few seconds. So the attitude is dead
reckoned: model (4) with the motors (7)-(10) (:class:`QuadrotorSim`) is started from the
last navigation frame, brought up to now with the PWMs sent since (the vehicle flew on
them for the ``nav_stale_s`` it took to notice), stepped with the PWMs sent, and a PD law on its
roll and pitch (and a damping of its yaw rate) at ``level_bandwidth_rad_s``, critically
damped, ``u_phi = I_x (-w^2 phi - 2 w phi')``, gives the moments; the thrust is divided by
the predicted ``cos(phi) cos(theta)``. The motor thrusts come from the allocation (the
inverse of (5)).

Not handled (an open loop cannot): a model error in the attitude (the prediction then
drifts from the truth), wind, the horizontal speed the vehicle had (nothing brakes it), a
trim error (1 % of trim is a 0.1 m/s^2 acceleration error, 0.1 m/s per second of blind
descent), and touchdown (without navigation the vehicle cannot know it has landed: the
motors stay at the sink thrust, just under the weight, until navigation returns and shows
it on the ground).
Pure: time comes in as ``dt_s``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvpilot.guidance.quad_reference import QuadRoute
from uvpilot.models.quadrotor import QuadrotorParams, QuadrotorSim, from_nav_state, hover_state, thrust_from_wrench
from uvpilot.models.signals import NavState

__all__ = ["BlindDescentParams", "BlindDescent", "land_here_route", "return_and_land_route", "nav_on_ground",
           "ON_GROUND_SPEED_MPS"]

#: a vehicle on the pad is at rest (the SITL's contact holds it at 0); 0.1 m/s is a quarter of the blind sink rate
ON_GROUND_SPEED_MPS = 0.1


@dataclass(frozen=True)
class BlindDescentParams:
    """The blind descent's sink rate, how it gets there, and the levelling of the predicted attitude.

    Parameters
    ----------
    sink_mps:
        Steady descent speed, m/s. 0.4 rather than 0.5: the SITL (and a real airframe's
        legs) take 0.5 m/s at touchdown, and an open loop needs a margin for its error.
    accel_mps2:
        Down (or up) acceleration used to reach ``sink_mps`` from the last known speed, m/s^2.
    trim_band:
        The controller's last PWM is used as the trim when within this fraction of the model's.
    level_bandwidth_rad_s:
        Natural frequency of the (critically damped) levelling of the predicted roll and
        pitch, rad/s; well below the motors' omega_m (15 rad/s for thesis-4.1).
    """

    sink_mps: float = 0.4
    accel_mps2: float = 0.5
    trim_band: float = 0.1
    level_bandwidth_rad_s: float = 2.0

    def __post_init__(self) -> None:
        for name in ("sink_mps", "accel_mps2", "level_bandwidth_rad_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if not (math.isfinite(self.trim_band) and 0 <= self.trim_band < 1):
            raise ValueError(f"trim_band must be in [0, 1), got {self.trim_band!r}")


class BlindDescent:
    """A dead-reckoned, levelled descent at ``sink_mps`` (module docstring); ``reset`` then ``step``."""

    def __init__(self, airframe: QuadrotorParams, params: BlindDescentParams = BlindDescentParams()) -> None:
        self.airframe = airframe
        self.params = params
        self.predictor = QuadrotorSim(airframe)
        self.reset()

    def reset(self, nav: NavState | None = None, pwm_at_nav: np.ndarray | None = None,
              sent_since: Sequence[np.ndarray] = (), dt_s: float = 0.01) -> None:
        """Start the prediction at the last navigation frame and bring it up to now.

        Parameters
        ----------
        nav:
            The last navigation frame (None: level, at rest).
        pwm_at_nav:
            The PWMs in force at that frame (None: the model's trim); the motors are taken steady there.
        sent_since:
            The PWMs sent after that frame, one per ``dt_s``, oldest first: replayed through the model,
            since the vehicle flew on them before the loss was detected.
        """
        q = self.airframe
        last = sent_since[-1] if len(sent_since) else pwm_at_nav
        trim = q.hover_pwm
        if last is not None:
            mean = float(np.mean(np.asarray(last, dtype=float)))
            if math.isfinite(mean) and abs(mean - q.hover_pwm) <= self.params.trim_band * q.hover_pwm:
                trim = mean
        self.trim_pwm = trim
        pwm0 = trim if pwm_at_nav is None or not np.isfinite(pwm_at_nav).all() else np.asarray(pwm_at_nav)
        state = from_nav_state(nav) if nav is not None and nav.is_finite() else hover_state()
        self.predictor.reset(state, 0.0, pwm0)
        for u in sent_since:
            self.predictor.step(np.asarray(u, dtype=float), dt_s)
        self.v_mps = -float(self.predictor.state[8])  # down speed now, as predicted
        self.elapsed_s = 0.0
        self.descended_m = 0.0  # dead-reckoned

    @property
    def predicted_attitude_rad(self) -> tuple[float, float]:
        """The predicted roll and pitch (NED: roll = phi, pitch = -theta), rad."""
        s = self.predictor.state
        return float(s[3]), float(-s[4])

    def level_pwm(self, accel_down_mps2: float, down_speed_mps: float) -> float:
        """Each motor's PWM, level: u_trim (g - a - K_3 v / m) / g."""
        q = self.airframe
        g = q.gravity_mps2
        k3 = q.drag_translational_ns_m[2]
        return self.trim_pwm * (g - accel_down_mps2 - k3 * down_speed_mps / q.mass_kg) / g

    def step(self, dt_s: float) -> np.ndarray:
        """The four PWMs (front, rear, left, right) to hold for the next ``dt_s``."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        p, q = self.params, self.airframe
        gap = p.sink_mps - self.v_mps
        # the acceleration that reaches the sink rate within this step, at most accel_mps2
        a = 0.0 if abs(gap) < 1e-12 else math.copysign(min(p.accel_mps2, abs(gap) / dt_s), gap)
        s = self.predictor.state
        phi, theta, phi_r, theta_r, psi_r = s[3], s[4], s[9], s[10], s[11]
        tilt = max(0.5, math.cos(phi) * math.cos(theta))  # beyond 60 degrees do not add thrust for it
        scale = self.trim_pwm / q.hover_pwm  # the trim's correction of the model's K_m / (m g)
        w = p.level_bandwidth_rad_s
        u_z = 4.0 * q.motor_gain_n * self.level_pwm(a, self.v_mps) / scale / tilt
        wrench = np.array([u_z, q.iy_kgm2 * (-w * w * theta - 2 * w * theta_r),
                           q.ix_kgm2 * (-w * w * phi - 2 * w * phi_r), q.iz_kgm2 * (-2 * w * psi_r)])
        pwm = np.clip(thrust_from_wrench(q, wrench) / q.motor_gain_n * scale, q.pwm_min, q.pwm_max)
        self.predictor.step(pwm, dt_s)
        v_next = self.v_mps + a * dt_s
        self.descended_m += 0.5 * (self.v_mps + v_next) * dt_s
        self.v_mps = v_next
        self.elapsed_s += dt_s
        return pwm


def land_here_route(vertical_speed_mps: float = 1.0) -> QuadRoute:
    """One ``land`` point: descend where the vehicle is when the route starts.

    The descent speed is the reference's ``vertical_speed_mps`` (a land leg ignores the
    route's speed); ``vertical_speed_mps`` only fills the route's speed field.
    """
    return QuadRoute(np.full((1, 3), math.nan), ("land",), (float(vertical_speed_mps),), (None,), (0,))


def return_and_land_route(home_ne: tuple[float, float], up_m: float, speed_mps: float) -> QuadRoute:
    """Fly to ``home_ne`` at ``up_m`` (the present altitude) at ``speed_mps``, then land there."""
    pts = np.array([[float(home_ne[0]), float(home_ne[1]), float(up_m)], [math.nan, math.nan, math.nan]])
    return QuadRoute(pts, ("waypoint", "land"), (float(speed_mps), float(speed_mps)), (None, None), (0, 0))


def nav_on_ground(nav: NavState, landed_altitude_m: float) -> bool:
    """At most ``landed_altitude_m`` high and at rest vertically (below :data:`ON_GROUND_SPEED_MPS`)."""
    return -nav.down_m <= landed_altitude_m and abs(nav.vd_mps) <= ON_GROUND_SPEED_MPS
