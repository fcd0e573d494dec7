"""A simulated quadrotor for ``uvpilot sim`` and the MAVLink SITL: QuadrotorSim in a mission's world.

It wraps :class:`uvpilot.models.quadrotor.QuadrotorSim` (model (4), motors (7)-(10),
faults (11), battery, payload, force disturbances, sensor noise) with the mission's
``sim:`` section, a millisecond clock, and the NED interface the GNC sees: the
NavState (float32, as on the wire) and the :class:`MotorCommand` it obeys.

The ground is the model's (:class:`uvpilot.models.ground_contact.GroundContact`, the
airframe's ``ground``): no penetration, Coulomb friction, a landed state held level, and a
touchdown faster than its ``crash_speed_mps`` (0.5 m/s) is a crash. A command of None
means no demand (disarmed, or a stale link): the motors go to pwm_min, so on the ground
the vehicle stays there and in the air it falls. After a crash the vehicle stops: later
steps only advance the clock.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.vehicles.quadrotor.schema import QuadSimSpec
from uvpilot.models.faults import FaultSpec
from uvpilot.models.quadrotor import (
    MOTOR_NAMES, PayloadChange, QuadrotorParams, QuadrotorSim, SensorNoise, hover_state, to_nav_state,
)
from uvpilot.models.signals import MotorCommand, NavState
from uvpilot.sitl.fault_commands import motor_fault_from_inject_failure

__all__ = ["QuadTruth", "SimulatedQuadrotor"]


@dataclass(frozen=True)
class QuadTruth:
    """The simulator's true state in NED with altitude up, for logs and tests (never fed to the GNC)."""

    t_s: float
    north_m: float
    east_m: float
    up_m: float
    vn_mps: float
    ve_mps: float
    vu_mps: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    pwm: tuple[float, float, float, float]
    thrust_n: tuple[float, float, float, float]
    pwm_saturated: bool
    mass_kg: float
    effectiveness: float

    def columns(self) -> dict[str, float]:
        """The truth side of a quadrotor Trace row (:data:`uvpilot.sitl.trace.QUAD_TRACE_COLUMNS`)."""
        row = {
            "t_s": self.t_s, "north_m": self.north_m, "east_m": self.east_m, "up_m": self.up_m,
            "vn_mps": self.vn_mps, "ve_mps": self.ve_mps, "vu_mps": self.vu_mps, "roll_rad": self.roll_rad,
            "pitch_rad": self.pitch_rad, "psi_rad": self.yaw_rad, "motor_saturated": float(self.pwm_saturated),
            "mass_kg": self.mass_kg, "effectiveness": self.effectiveness,
        }
        for name, p, f in zip(MOTOR_NAMES, self.pwm, self.thrust_n):
            row[f"pwm_{name}"] = p
            row[f"thrust_{name}_n"] = f
        return row


class SimulatedQuadrotor:
    """Parameters: the airframe and the mission's quadrotor ``sim:`` world."""

    def __init__(self, airframe: QuadrotorParams, sim: QuadSimSpec) -> None:
        dt_ms = sim.dt_s * 1000.0
        if abs(dt_ms - round(dt_ms)) > 1e-9:
            raise ValueError(f"sim dt_s must be a whole number of milliseconds, got {sim.dt_s}")
        self.params = airframe
        self.sim = sim
        self.dt_ms = int(round(dt_ms))
        self._faults: list[tuple[str, FaultSpec]] = [(f.motor, f.spec) for f in sim.faults]
        self.reset()

    @property
    def dt_s(self) -> float:
        return self.dt_ms / 1000.0

    @property
    def t_s(self) -> float:
        return self.step_index * self.dt_ms / 1000.0

    @property
    def faults(self) -> tuple[tuple[str, FaultSpec], ...]:
        """(motor, fault) pairs, scheduled and injected."""
        return tuple(self._faults)

    def _payload(self) -> tuple[PayloadChange, ...]:
        """The mission's total-mass changes as the model's mass steps."""
        out = []
        mass = self.params.mass_kg
        for c in self.sim.payload:
            out.append(PayloadChange(c.t_s, c.mass_kg - mass))
            mass = c.mass_kg
        return tuple(out)

    def _build(self, state: np.ndarray | None, pwm: np.ndarray | None) -> None:
        by_motor: dict[str, list[FaultSpec]] = {}
        for motor, spec in self._faults:
            by_motor.setdefault(motor, []).append(spec)
        n = self.sim.noise
        noise = None if n is None else SensorNoise(n.variance, n.sample_s, self.sim.seed if n.seed is None else n.seed)
        self.model = QuadrotorSim(self.params, motor_faults=by_motor, battery=self.sim.battery,
                                  payload=self._payload(), disturbances=self.sim.disturbances, noise=noise)
        self.model.reset(state, t_s=self.t_s, pwm=pwm)

    def reset(self) -> None:
        """Hover at the mission's start, motors steady at the hover PWM."""
        st = self.sim.start
        self.step_index = 0
        self._crash_t_s: float | None = None
        s = hover_state(st.north_m, -st.east_m, st.up_m)
        s[5] = -st.heading_rad  # NED yaw -> the model's psi (z up)
        self._build(s, None)

    def inject_fault(self, motor: str, fault: FaultSpec) -> None:
        """Add a fault to one motor at run time (MAV_CMD_INJECT_FAILURE); active faults are kept."""
        if motor not in MOTOR_NAMES:
            raise ValueError(f"motor must be one of {MOTOR_NAMES}, got {motor!r}")
        self._faults.append((motor, fault))
        self.model.motors.add_fault(motor, fault)

    def clear_faults(self, motor: str) -> None:
        """Repair one motor: its faults are removed; the model is rebuilt at the present state and PWM.

        The rebuild restarts each motor's lag at the steady thrust of its present PWM
        and the noise generator from its seed (the model has no per-motor repair).
        """
        self._faults = [(m, f) for m, f in self._faults if m != motor]
        self._build(self.model.state, self.model.motors.pwm)

    def crashed(self) -> bool:
        """True from the step whose touchdown came faster than the ground's ``crash_speed_mps``."""
        return self._crash_t_s is not None

    @property
    def crash_t_s(self) -> float | None:
        return self._crash_t_s

    # ------------------------------------------------------------ as the SITL serves it
    mav_type = mavlink2.MAV_TYPE_QUADROTOR

    def idle_command(self) -> None:
        """No demand (disarmed, stale): None, so the ground holds it and in the air it falls."""
        return None

    def command_from_controls(self, controls: Sequence[float]) -> MotorCommand:
        """SET_ACTUATOR_CONTROL_TARGET group 0: controls 0-3 are the front, rear, left and right motors."""
        return MotorCommand(*(float(x) for x in controls[0:4])).clamped()

    def fault_active(self) -> bool:
        return any(f.active(self.t_s) for _, f in self._faults)

    def inject_failure(self, params: tuple[float, ...]) -> None:
        """Apply MAV_CMD_INJECT_FAILURE; LookupError: not simulated, ValueError: a bad instance or value."""
        motors, fault = motor_fault_from_inject_failure(params, self.t_s)
        for motor in motors:
            if fault is None:
                self.clear_faults(motor)
            else:
                self.inject_fault(motor, fault)

    def servo_output_us(self) -> tuple[int, ...]:
        """SERVO_OUTPUT_RAW servo1..8: the four motors' PWM on 1-4, 1000-2000 us over pwm_min..pwm_max."""
        p = self.params
        us = [int(round(1000 + 1000 * (x - p.pwm_min) / (p.pwm_max - p.pwm_min))) for x in self.model.motors.pwm]
        return (*us, 0, 0, 0, 0)

    def record_row(self, cmd: MotorCommand | None) -> dict[str, float]:
        """A SITL truth row: the truth and the motor command in force (NaN without one)."""
        c = cmd if cmd is not None else MotorCommand(math.nan, math.nan, math.nan, math.nan)
        return {**self.truth().columns(), "cmd_front": c.front, "cmd_rear": c.rear, "cmd_left": c.left,
                "cmd_right": c.right}

    def lost_thrust_n(self) -> np.ndarray:
        """Per motor, the thrust its faults (11) take: healthy lagged thrust less the faulty output, N."""
        return self.model.motors.lost_thrust_n

    def on_ground(self) -> bool:
        """Landed: on the ground and at rest (the model's ground contact)."""
        return self.model.landed()

    def step(self, cmd: MotorCommand | None) -> None:
        """Advance one period with ``cmd`` held (None: no demand, see the module docstring)."""
        if self._crash_t_s is not None:
            self.step_index += 1
            return
        p = self.params
        pwm = np.full(4, p.pwm_min) if cmd is None else cmd.to_pwm(p.pwm_min, p.pwm_max)
        self.model.step(pwm, self.dt_s)
        self.step_index += 1
        if self.model.crashed():
            self._crash_t_s = self.t_s

    def nav(self) -> NavState:
        """What the sensors report (noise when configured), in NED at MAVLink float32 precision."""
        return to_nav_state(self.model.measure(), self.t_s).wire_rounded()

    def position_ned_m(self) -> tuple[float, float, float]:
        """The true position in NED (the model's earth frame is NWU: east = -y, down = -z), for separations."""
        s = self.model.state
        return (float(s[0]), -float(s[1]), -float(s[2]))

    def truth(self) -> QuadTruth:
        s = self.model.state
        nav = to_nav_state(s, self.t_s)
        d = self.model.diagnostics()
        sat = np.asarray(d["pwm_saturated"], dtype=bool) | np.asarray(d["pwm_rate_saturated"], dtype=bool)
        return QuadTruth(
            t_s=self.t_s, north_m=nav.north_m, east_m=nav.east_m, up_m=-nav.down_m, vn_mps=nav.vn_mps,
            ve_mps=nav.ve_mps, vu_mps=-nav.vd_mps, roll_rad=nav.roll_rad, pitch_rad=nav.pitch_rad,
            yaw_rad=math.remainder(nav.yaw_rad, 2 * math.pi),
            pwm=tuple(float(v) for v in self.model.motors.pwm),  # type: ignore[arg-type]
            thrust_n=tuple(float(v) for v in self.model.motors.thrust_n),  # type: ignore[arg-type]
            pwm_saturated=bool(sat.any()), mass_kg=self.model.mass_kg(self.t_s),
            effectiveness=self.model.motors.effectiveness(self.t_s),
        )
