"""A simulated fixed-wing UAV for ``uvpilot sim`` and the MAVLink SITL: :class:`FixedWingSim` in a mission's world.

It wraps the linear model (232), the surfaces (238)/(234) and the kinematics (229) of
:mod:`uvpilot.models.fixedwing` with a millisecond clock and the NED interface the GNC sees.
The navigation it reports is what an ArduPlane reports for that state (float32 as on the
wire), with the mission's sensor noise on the airspeed and the bank if it gives one: position and ground velocity (GLOBAL_POSITION_INT / LOCAL_POSITION_NED; no wind, so
the ground velocity is the air velocity, along the course chi = psi + beta, climbing at
gamma = theta - alpha), ATTITUDE roll = phi, pitch = theta (the trim's pitch is 0: stability
axes), yaw = psi and the body rates p, q, r. An aircraft has no idle: no demand (disarmed,
a stale link) holds every surface at trim.

A linear model about a wings-level trim is not the aircraft far from that trim, so the
run ends as a crash when the state leaves the envelope :data:`ENVELOPE` (bank beyond
90 deg, sideslip beyond 30 deg, angle of attack beyond 20 deg about trim: a departure
from controlled flight) or the altitude goes below 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.control.angles import wrap_pi
from uvpilot.models.fixedwing import SURFACE_NAMES, FixedWingParams, FixedWingSim, SurfaceFault
from uvpilot.models.sensor_noise import SampledGaussianNoise
from uvpilot.models.signals import NavState
from uvpilot.vehicles.fixedwing.command import SurfaceCommand
from uvpilot.vehicles.fixedwing.schema import FixedWingSimSpec

__all__ = ["FixedWingTruth", "SimulatedFixedWing", "ENVELOPE"]

#: |state| beyond which the linear model no longer describes the aircraft: (index in x, limit, what)
ENVELOPE = ((7, math.radians(90.0), "bank"), (4, math.radians(30.0), "sideslip"),
            (1, math.radians(20.0), "angle of attack"))

#: MAV_CMD_INJECT_FAILURE: servo unit instances 1-3, motor unit instance 1
_SERVO_INSTANCES = ("aileron", "elevator", "rudder")
_TYPE_KIND = {mavlink2.FAILURE_TYPE_OFF: "outage", mavlink2.FAILURE_TYPE_STUCK: "stuck"}


@dataclass(frozen=True)
class FixedWingTruth:
    """The simulator's truth, for logs and tests (never fed to the GNC)."""

    t_s: float
    north_m: float
    east_m: float
    up_m: float
    airspeed_mps: float
    course_rad: float
    x: tuple[float, ...]
    deflection_rad: tuple[float, ...]
    saturated: bool

    def columns(self) -> dict[str, float]:
        v, alpha, q, theta, beta, p, r, phi, psi = self.x
        row = {"t_s": self.t_s, "north_m": self.north_m, "east_m": self.east_m, "up_m": self.up_m,
               "airspeed_mps": self.airspeed_mps, "course_rad": self.course_rad, "alpha_rad": alpha,
               "q_rad_s": q, "theta_rad": theta, "beta_rad": beta, "p_rad_s": p, "r_rad_s": r, "phi_rad": phi,
               "psi_rad": wrap_pi(psi), "surface_saturated": float(self.saturated)}
        row.update({f"{n}_rad": d for n, d in zip(SURFACE_NAMES, self.deflection_rad)})
        return row


class SimulatedFixedWing:
    """Parameters: the airframe and the mission's fixed-wing ``sim:`` world."""

    mav_type = mavlink2.MAV_TYPE_FIXED_WING

    def __init__(self, airframe: FixedWingParams, sim: FixedWingSimSpec) -> None:
        dt_ms = sim.dt_s * 1000.0
        if abs(dt_ms - round(dt_ms)) > 1e-9:
            raise ValueError(f"sim dt_s must be a whole number of milliseconds, got {sim.dt_s}")
        self.params = airframe
        self.sim = sim
        self.dt_ms = int(round(dt_ms))
        self.model = FixedWingSim(airframe, self.dt_s, sim.faults)
        n = sim.noise
        self._noise = None if n is None else SampledGaussianNoise(1.0, n.sample_s, sim.seed if n.seed is None
                                                                   else n.seed, size=2)
        self.reset()

    @property
    def dt_s(self) -> float:
        return self.dt_ms / 1000.0

    @property
    def t_s(self) -> float:
        return self.step_index * self.dt_ms / 1000.0

    def reset(self) -> None:
        """Trimmed and wings level at the sim start, on its heading, at the mission altitude."""
        st = self.sim.start
        self.step_index = 0
        self._crash_t_s: float | None = None
        self.failure = ""
        self.model.reset(st.north_m, st.east_m, self.sim.altitude_m, st.heading_rad)
        if self._noise is not None:
            self._noise.reset()

    # ------------------------------------------------------------ as the SITL serves it
    def idle_command(self) -> SurfaceCommand:
        """No demand: every surface at trim (an aircraft cannot stop its engine in the air)."""
        return SurfaceCommand.neutral()

    def command_from_controls(self, controls: Sequence[float]) -> SurfaceCommand:
        """SET_ACTUATOR_CONTROL_TARGET group 0: aileron 0, elevator 1, rudder 2, throttle 3 (PX4's order)."""
        return SurfaceCommand.from_controls(tuple(controls))

    def fault_active(self) -> bool:
        return any(f.active(self.t_s) for f in self.model.surfaces.faults)

    def inject_failure(self, params: tuple[float, ...]) -> None:
        """MAV_CMD_INJECT_FAILURE: unit 102 (servo) instance 1-3 aileron, elevator, rudder; unit 101 (motor)
        instance 1 the throttle; type 0 clears, 1 (off) is an outage, 2 a surface stuck where it is.

        Raises LookupError (unsupported) or ValueError (a bad instance).
        """
        unit, ftype, instance = (tuple(params) + (math.nan,) * 3)[:3]
        if not all(math.isfinite(x) for x in (unit, ftype, instance)):
            raise ValueError("failure unit, type and instance must be finite")
        if int(unit) == mavlink2.FAILURE_UNIT_SYSTEM_SERVO:
            names = _SERVO_INSTANCES
        elif int(unit) == mavlink2.FAILURE_UNIT_SYSTEM_MOTOR:
            names = ("throttle",)
        else:
            raise LookupError(f"failure unit {int(unit)} is not simulated on a fixed-wing (101 motor, 102 servo are)")
        k = int(instance)
        if k != instance or not 1 <= k <= len(names):
            raise ValueError(f"instance {instance:g} does not exist (1..{len(names)}: {', '.join(names)})")
        surface = names[k - 1]
        if int(ftype) == mavlink2.FAILURE_TYPE_OK:
            self.model.surfaces.clear_faults(surface)
            return
        kind = _TYPE_KIND.get(int(ftype))
        if kind is None:
            raise LookupError(f"failure type {int(ftype)} is not simulated (0, 1, 2 are)")
        self.model.surfaces.add_fault(SurfaceFault(surface, kind, self.t_s))

    def servo_output_us(self) -> tuple[int, ...]:
        """SERVO_OUTPUT_RAW servo1..8 as ArduPlane numbers them: 1 aileron, 2 elevator, 3 throttle, 4 rudder;
        1500 +- 500 us over +-25 deg (throttle: 1000-2000 over its perturbation range); 0: no pulse (outage)."""
        s = self.model.surfaces
        powered = s.powered(self.t_s)
        us = {n: (int(round(1500 + 500 * pos / lim)) if on else 0)
              for n, pos, lim, on in zip(SURFACE_NAMES, s.position, self.params.input_limits, powered)}
        return (us["aileron"], us["elevator"], us["throttle"], us["rudder"], 0, 0, 0, 0)

    def record_row(self, cmd: SurfaceCommand | None) -> dict[str, float]:
        c = cmd if cmd is not None else SurfaceCommand(math.nan, math.nan, math.nan, math.nan)
        return {**self.truth().columns(), "cmd_elevator": c.elevator, "cmd_throttle": c.throttle,
                "cmd_aileron": c.aileron, "cmd_rudder": c.rudder}

    @property
    def crash_t_s(self) -> float | None:
        return self._crash_t_s

    def crashed(self) -> bool:
        """From the step that left the envelope or put it below the ground (see the module docstring)."""
        return self._crash_t_s is not None

    def position_ned_m(self) -> tuple[float, float, float]:
        m = self.model
        return (m.north_m, m.east_m, -m.up_m)

    def step(self, cmd: SurfaceCommand | None) -> None:
        """Advance one period with ``cmd`` held (None: surfaces at trim)."""
        c = cmd if cmd is not None else self.idle_command()
        if self._crash_t_s is not None:
            self.step_index += 1  # after a crash only the clock runs
            return
        self.model.step(self.t_s, c.to_rad(self.params.input_limits))
        self.step_index += 1
        if self.model.up_m < 0.0:
            self._crash_t_s, self.failure = self.t_s, "below the ground"
        for i, limit, what in ENVELOPE:
            if self._crash_t_s is None and abs(self.model.x[i]) > limit:
                self._crash_t_s, self.failure = self.t_s, f"departed: {what} beyond {math.degrees(limit):g} deg"


    def nav(self) -> NavState:
        m = self.model
        x = m.x
        v, gamma, chi = m.airspeed_mps, m.flight_path_rad, m.course_rad
        phi = float(x[7])
        if self._noise is not None:  # unit draws scaled by each channel's standard deviation
            n = self._noise.sample(self.t_s)
            v += self.sim.noise.speed_std_mps * float(n[0])  # type: ignore[union-attr]
            phi += self.sim.noise.bank_std_rad * float(n[1])  # type: ignore[union-attr]
        vh = v * math.cos(gamma)
        return NavState(self.t_s, m.north_m, m.east_m, -m.up_m, vh * math.cos(chi), vh * math.sin(chi),
                        -v * math.sin(gamma), phi, float(x[3]), wrap_pi(float(x[8])), float(x[5]),
                        float(x[2]), float(x[6])).wire_rounded()

    def truth(self) -> FixedWingTruth:
        m = self.model
        return FixedWingTruth(self.t_s, m.north_m, m.east_m, m.up_m, m.airspeed_mps, wrap_pi(m.course_rad),
                              tuple(float(v) for v in m.x), tuple(float(v) for v in m.surfaces.delivered),
                              bool(m.surfaces.saturated().any()))
