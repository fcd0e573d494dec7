"""Ground contact of a multirotor: a unilateral constraint at z = 0 with Coulomb friction and a landed state.

The model (4) of 2.1.2 has no ground. This component adds one to the rigid-body
12-state of :mod:`uvpilot.models.quadrotor` (``[x, y, z, phi, theta, psi, x', y',
z', phi', theta', psi']``, earth frame z up): the ground is the plane z = 0 and
the vehicle stands on it on a landing gear with a flat footprint.

Modes. *Airborne*: the free dynamics. *In contact* (supported): on the ground and
the free vertical force (thrust, drag, external force, weight) does not lift it;
the ground then carries the normal force ``N = -m z''_free >= 0``, the gear holds
the attitude level and the angular rates at zero (the model has no tip-over and
no yaw slip), and the horizontal motion obeys Coulomb friction. *Landed*: in
contact and at rest (horizontal velocity zero).

One step of dt, with ``f`` the free right-hand side (4) for the step's wrench and
forces (the order of operations):

1. Airborne at the start: the free step ``x1 = RK4(f, x0, dt)``, the model's own
   integrator, bit for bit. If it ends with z1 <= 0 it is a touchdown: a perfectly
   inelastic impact (no bounce), ``z = 0``, ``z' = 0``; the impact speed is ``-z1'``
   (the speed at the end of the step, at most ``g dt`` above the speed at z = 0),
   and above ``crash_speed_mps`` the touchdown is a crash (latched until reset).
   If the free vertical force at the projected state does not lift it, the vehicle
   is in contact from here: attitude level, rates zero, its horizontal velocity
   kept (friction acts from the next step); otherwise it stays airborne at z = 0.
2. In contact at the start: the free accelerations ``a0 = f(x0)`` decide.
   ``m a0_z > lift_tolerance m g`` is a lift-off: the free step of 1 from x0 (so
   the first step accelerates at ``(T - m g) / m``). Otherwise the step is
   constrained: ``N = max(0, -m a0_z)``, the horizontal force ``F = m a0_xy``
   (thrust component, drag, external force) and, by an implicit Coulomb step,
   ``v_try = v0 + F dt / m``; with ``mu = mu_s`` at rest and ``mu_k`` sliding,
   ``|v_try| <= mu N dt / m`` sticks (``v1 = 0``), else it slides,
   ``v1 = v_try (1 - mu_k N dt / (m |v_try|))``; ``p1 = p0 + (v0 + v1) dt / 2``.

Chattering. There is no spring, so nothing bounces; the mode switches on the sign
of the free vertical force (lift-off) and, for stick-slip, on the velocity
threshold ``mu_k N dt / m`` (the friction impulse of one step): a sliding velocity
below it stops that step instead of reversing, so the friction never oscillates
about zero velocity. A vehicle whose thrust hovers about its weight on the ground
lifts off by at most ``(T - m g) dt^2 / m`` per step and settles back: that is the
physics, not a numerical artefact.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from uvpilot.models.integrators import rk4_step

__all__ = ["GroundContactParams", "GroundContact"]


@dataclass(frozen=True)
class GroundContactParams:
    """Friction and impact limits of the landing gear on the ground.

    Parameters
    ----------
    static_friction, kinetic_friction:
        Coulomb coefficients mu_s >= mu_k > 0 of the gear's feet on the ground. Defaults:
        rubber on wet concrete, mu_s = 0.7, mu_k = 0.5 (the common textbook table of
        friction coefficients, e.g. S. A. Hill, "Coefficients of Friction"; dry concrete is
        1.0 / 0.7, so the defaults err towards sliding).
    crash_speed_mps:
        A touchdown faster than this is a crash. Default 0.5 m/s: the speed of a 1.3 cm
        drop, and the speed the quadrotor's landing legs are flown at (the SITL's touchdown
        limit before the ground was part of the model).
    lift_tolerance:
        Lift-off needs the free vertical force above this fraction of the weight. Default
        1e-9: a rounding guard only (a thrust of ``4 K_m (m g / 4 K_m)`` may come out one
        unit in the last place above m g), not a hysteresis.
    """

    static_friction: float = 0.7
    kinetic_friction: float = 0.5
    crash_speed_mps: float = 0.5
    lift_tolerance: float = 1e-9

    def __post_init__(self) -> None:
        for f in ("static_friction", "kinetic_friction", "crash_speed_mps"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"ground {f} must be a finite number > 0, got {v!r}")
        if self.kinetic_friction > self.static_friction:
            raise ValueError(f"ground kinetic_friction {self.kinetic_friction!r} must not exceed "
                             f"static_friction {self.static_friction!r}")
        if not (math.isfinite(self.lift_tolerance) and 0 <= self.lift_tolerance < 1e-3):
            raise ValueError(f"ground lift_tolerance must be in [0, 1e-3), got {self.lift_tolerance!r}")


class GroundContact:
    """The ground z = 0 under the 12-state of model (4) (module docstring: modes and order of operations).

    Parameters
    ----------
    params:
        Friction and impact limits.
    gravity_mps2:
        g, for the lift-off guard (a fraction of the weight).
    """

    def __init__(self, params: GroundContactParams, gravity_mps2: float) -> None:
        self.params = params
        self._g = float(gravity_mps2)
        self.reset(np.zeros(12))

    def reset(self, state: np.ndarray) -> None:
        """Start at ``state``: in contact when z = 0 (z < 0 is refused), airborne above."""
        z = float(state[2])
        if not (math.isfinite(z) and z >= 0.0):
            raise ValueError(f"the vehicle must start at or above the ground (z >= 0), got z = {z!r}")
        self._contact = z == 0.0
        self._crashed = False
        self._impact_speed: float | None = None
        self._normal_n = 0.0
        self._landed = self._contact and float(state[6]) == 0.0 and float(state[7]) == 0.0

    @property
    def in_contact(self) -> bool:
        """Supported by the ground at the end of the last step."""
        return self._contact

    @property
    def landed(self) -> bool:
        """In contact and at rest (the landing gear holds it level)."""
        return self._landed

    @property
    def crashed(self) -> bool:
        """A touchdown since the reset came faster than ``crash_speed_mps``."""
        return self._crashed

    @property
    def impact_speed_mps(self) -> float | None:
        """The descent speed of the last touchdown; None: none since the reset."""
        return self._impact_speed

    @property
    def normal_force_n(self) -> float:
        """The ground's normal force over the last step (0 airborne), N."""
        return self._normal_n

    def step(self, f: Callable[[np.ndarray], np.ndarray], state: np.ndarray, mass_kg: float,
             dt_s: float) -> np.ndarray:
        """Advance ``state`` by ``dt_s`` under the free right-hand side ``f`` and the ground; return the new state."""
        x0 = np.asarray(state, dtype=float)
        if self._contact:
            a0 = f(x0)
            lift_n = mass_kg * float(a0[8])
            if lift_n <= self.params.lift_tolerance * mass_kg * self._g:
                return self._supported_step(x0, a0, max(0.0, -lift_n), mass_kg, dt_s)
            self._contact = self._landed = False  # lift-off: the free step from the ground
        self._normal_n = 0.0
        x1 = rk4_step(f, x0, dt_s)
        if x1[2] > 0.0:
            return x1
        return self._touchdown(f, x1, mass_kg)

    def _touchdown(self, f: Callable[[np.ndarray], np.ndarray], x1: np.ndarray, mass_kg: float) -> np.ndarray:
        speed = max(0.0, -float(x1[8]))
        self._impact_speed = speed
        if speed > self.params.crash_speed_mps:
            self._crashed = True
        x = x1.copy()
        x[2] = 0.0
        x[8] = 0.0
        if mass_kg * float(f(x)[8]) > self.params.lift_tolerance * mass_kg * self._g:
            return x  # the thrust lifts it away again: airborne at z = 0
        x[3:5] = 0.0  # the gear levels it
        x[9:12] = 0.0
        self._contact = True
        self._landed = bool(x[6] == 0.0 and x[7] == 0.0)
        return x

    def _supported_step(self, x0: np.ndarray, a0: np.ndarray, normal_n: float, mass_kg: float,
                        dt_s: float) -> np.ndarray:
        p = self.params
        self._normal_n = normal_n
        v0 = x0[6:8]
        v_try = v0 + a0[6:8] * dt_s  # a0 is the free horizontal force over m
        sliding = bool(np.any(v0 != 0.0))
        mu = p.kinetic_friction if sliding else p.static_friction
        speed = math.hypot(float(v_try[0]), float(v_try[1]))
        if speed <= mu * normal_n * dt_s / mass_kg:
            v1 = np.zeros(2)
        else:
            v1 = v_try * (1.0 - p.kinetic_friction * normal_n * dt_s / (mass_kg * speed))
        x = np.zeros(12)
        x[0:2] = x0[0:2] + 0.5 * (v0 + v1) * dt_s
        x[5] = x0[5]
        x[6:8] = v1
        self._landed = bool(v1[0] == 0.0 and v1[1] == 0.0)
        return x
