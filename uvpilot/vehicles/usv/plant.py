"""A simulated USV: model (1), (3) + actuators (42)-(44) + current (13) + waves (12) + faults (11)
+ the mission's time-windowed disturbances (:mod:`uvpilot.models.disturbance`).

The vessel file chooses the model (``sim.dynamics``, read from it when the mission
loads): ``3dof`` is kinematics (1) with kinetics (3); ``lpv-178`` is the surge-steering
model (178)-(184) with Table 4.3's mass-dependent coefficients, whose mass the
mission's ``sim.payload`` events change. In (178) the surge speed ``u_w`` is through
the water and there is no sway, so the position follows (1) with ``v = 0`` plus the
current, the surge and yaw parts of waves, disturbances and ``external_force`` enter
as ``tau_u / m11`` and ``tau_r / m33`` at the present mass, and their sway parts are
dropped.

Integrated with fixed-step RK4; every random stream is seeded from the mission
seed, so the same mission and seed give the same trajectory bit for bit.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Callable

import numpy as np

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.control.allocation import commanded_positions
from uvpilot.control.angles import wrap_pi
from uvpilot.vehicles.usv.schema import SimSpec
from uvpilot.models.actuator import Actuator
from uvpilot.models.current import Current
from uvpilot.models.disturbance import total_force
from uvpilot.models.faults import FaultSpec
from uvpilot.models.integrators import rk4_step
from uvpilot.models.lpv_usv import LpvUsvModel
from uvpilot.models.signals import ActuatorCommand, NavState
from uvpilot.models.usv import UsvModel, ned_to_body
from uvpilot.models.vessel import VesselParams
from uvpilot.models.waves import WaveDisturbance
from uvpilot.sitl.fault_commands import fault_from_inject_failure

__all__ = ["SimulatedUsv", "UsvPlantFace", "UsvTruth"]


@dataclass(frozen=True)
class UsvTruth:
    """The simulator's true state, for logs and tests (never fed to the GNC)."""

    t_s: float
    north_m: float
    east_m: float
    psi_rad: float
    u_mps: float
    v_mps: float
    r_rad_s: float
    rudder: float
    rudder_saturated: bool
    thrust_n: float
    current_ne: tuple[float, float]
    crab_rad: float

    def columns(self) -> dict[str, float]:
        """The truth side of a Trace row."""
        return {
            "t_s": self.t_s, "north_m": self.north_m, "east_m": self.east_m, "psi_rad": self.psi_rad,
            "u_mps": self.u_mps, "v_mps": self.v_mps, "r_rad_s": self.r_rad_s, "crab_rad": self.crab_rad,
            "rudder": self.rudder, "rudder_saturated": float(self.rudder_saturated), "thrust_n": self.thrust_n,
        }


class UsvPlantFace(ABC):
    """What the SITL, a world and the trace ask of a simulated USV, the same for the reference plant and its
    compiled twin (:class:`uvpilot.vehicles.usv.compiled_plant.CompiledUsv`): the clock, the MAVLink face,
    MAV_CMD_INJECT_FAILURE and the truth row.

    A plant gives ``vessel``, ``state`` (n, e, psi, u, v, r), ``dt_ms``, ``step_index``, ``_faults``,
    :meth:`inject_fault`, :meth:`clear_faults`, :meth:`truth` and :meth:`actuator_outputs`.
    """

    mav_type = mavlink2.MAV_TYPE_SURFACE_BOAT
    vessel: VesselParams
    state: np.ndarray
    dt_ms: int
    step_index: int
    _faults: list[FaultSpec]

    def _take_world(self, vessel: VesselParams, sim: SimSpec, substeps: int) -> None:
        """The vessel, the world, and the clock: ``substeps`` physics steps per control period of ``sim.dt_s``
        (a whole number of milliseconds)."""
        if substeps < 1:
            raise ValueError("substeps must be >= 1")
        dt_ms = sim.dt_s * 1000.0
        if abs(dt_ms - round(dt_ms)) > 1e-9:
            raise ValueError(f"sim dt_s must be a whole number of milliseconds, got {sim.dt_s}")
        self.vessel = vessel
        self.sim = sim
        self.substeps = substeps
        self.dt_ms = int(round(dt_ms))
        self.dynamics = sim.dynamics

    @property
    def dt_s(self) -> float:
        return self.dt_ms / 1000.0

    @property
    def t_s(self) -> float:
        return self.step_index * self.dt_ms / 1000.0

    @property
    def faults(self) -> tuple[FaultSpec, ...]:
        return tuple(self._faults)

    @abstractmethod
    def inject_fault(self, fault: FaultSpec) -> None:
        """Add a fault at run time (MAV_CMD_INJECT_FAILURE)."""

    @abstractmethod
    def clear_faults(self, actuator: str) -> None:
        """Repair one actuator: remove its scheduled and injected faults."""

    @abstractmethod
    def truth(self) -> "UsvTruth":
        """The true state now."""

    @abstractmethod
    def actuator_outputs(self) -> tuple[float, float]:
        """The rudder's and the thruster's outputs now (their units: the vessel's actuator bounds)."""

    def idle_command(self) -> ActuatorCommand:
        """What the actuators get without a demand (disarmed, stale): neutral, the boat drifts to a stop."""
        return ActuatorCommand.neutral()

    def command_from_controls(self, controls: Sequence[float]) -> ActuatorCommand:
        """SET_ACTUATOR_CONTROL_TARGET group 0: yaw (2) steers, throttle (3) drives."""
        return ActuatorCommand(steering=float(controls[2]), throttle=float(controls[3])).clamped()

    def crashed(self) -> bool:
        return False  # a boat has nothing to crash into in this world

    @property
    def crash_t_s(self) -> float | None:
        return None

    def fault_active(self) -> bool:
        return any(f.active(self.t_s) for f in self._faults)

    def inject_failure(self, params: tuple[float, ...]) -> None:
        """Apply MAV_CMD_INJECT_FAILURE; LookupError: not simulated, ValueError: a bad instance or value."""
        target, fault = fault_from_inject_failure(params, self.t_s)
        if fault is None:
            self.clear_faults(target)
        else:
            self.inject_fault(fault)

    def servo_output_us(self) -> tuple[int, ...]:
        """SERVO_OUTPUT_RAW servo1..8: steering on 1 and throttle on 3, as Rover's defaults."""
        s_lo, s_hi = self.vessel.steering.actuator.bounds
        p_lo, p_hi = self.vessel.propulsion.actuator.bounds
        steering, thrust = self.actuator_outputs()
        return (_pwm(steering, s_lo, s_hi), 0, _pwm(thrust, p_lo, p_hi), 0, 0, 0, 0, 0)

    def record_row(self, cmd: ActuatorCommand | None) -> dict[str, float]:
        """A SITL truth row: the truth and the command in force."""
        from uvpilot.sitl.trace import decision_columns

        return {**self.truth().columns(), **decision_columns(cmd, None)}

    def position_ned_m(self) -> tuple[float, float, float]:
        """The true position (on the surface: down 0), for separations in a world of vehicles."""
        return (float(self.state[0]), float(self.state[1]), 0.0)


class SimulatedUsv(UsvPlantFace):
    """Parameters: the vessel, the mission's ``sim:`` world, and ``substeps`` physics steps per control period.

    ``external_force`` optionally adds a generalised force [tau_u N, tau_v N, tau_r N m] as a
    function of time at every substep (a scenario's fault moment or lateral disturbance), on
    top of the forces of ``sim.disturbances``.

    ``sim.dynamics`` selects the model integrated (see the module docstring); with
    ``lpv-178``, :attr:`mass_kg` is the mass at the present time, from ``sim.payload``.
    """

    def __init__(self, vessel: VesselParams, sim: SimSpec, substeps: int = 2,
                 external_force: Callable[[float], np.ndarray] | None = None) -> None:
        self._take_world(vessel, sim, substeps)
        self.model: UsvModel | LpvUsvModel = (LpvUsvModel(sim.dynamics.lpv) if sim.dynamics.kind == "lpv-178"
                                              else UsvModel(vessel))
        self.external_force = self._compose_forces(external_force)
        self._faults: list[FaultSpec] = list(sim.faults)
        self.reset()

    def _compose_forces(self, extra: Callable[[float], np.ndarray] | None) -> Callable[[float], np.ndarray] | None:
        """One force function of time: the mission's disturbances plus ``extra``; None when both are absent."""
        specs = self.sim.disturbances
        if not specs:
            return extra
        vessel = self.vessel
        if extra is None:
            return lambda t: total_force(specs, t, vessel)
        return lambda t: total_force(specs, t, vessel) + np.asarray(extra(t), dtype=float)

    def reset(self) -> None:
        s = self.sim
        seeds = np.random.SeedSequence(s.seed).spawn(2)
        self.current = Current(s.current)
        self.current.reset(np.random.default_rng(seeds[0]))
        self.waves = WaveDisturbance(s.waves) if s.waves is not None else None
        if self.waves is not None:
            self.waves.reset(np.random.default_rng(seeds[1]))
        self._make_actuators()
        st = s.start
        self.state = np.array([st.north_m, st.east_m, st.heading_rad, st.speed_mps, 0.0, 0.0])
        self.step_index = 0
        if self.dynamics.kind == "lpv-178":
            # (178)'s states [u_w, psi, r] and the position [n, e]; start.speed_mps is through the water
            self._z = np.array([st.speed_mps, st.heading_rad, 0.0, st.north_m, st.east_m])
            self._sync_lpv_state()

    def _make_actuators(self) -> None:
        rudder_faults = [f for f in self._faults if f.actuator == "rudder"]
        thrust_faults = [f for f in self._faults if f.actuator == "thrust"]
        self.rudder = Actuator(self.vessel.steering.actuator, rudder_faults, name="rudder")
        self.thruster = Actuator(self.vessel.propulsion.actuator, thrust_faults, name="thrust")

    def mass_at(self, t_s: float) -> float | None:
        """The vessel's mass at ``t_s``: the last ``sim.payload`` change at or before it (None for 3dof)."""
        mass = self.dynamics.mass_kg
        for change in self.sim.payload:
            if change.t_s <= t_s + 1e-9:
                mass = change.mass_kg
        return mass

    @property
    def mass_kg(self) -> float | None:
        """The mass now (lpv-178), None with dynamics 3dof (model (3) has no mass parameter)."""
        return self.mass_at(self.t_s)

    def inject_fault(self, fault: FaultSpec) -> None:
        """Add a fault at run time (MAV_CMD_INJECT_FAILURE); faults already active are kept."""
        self._faults.append(fault)
        (self.rudder if fault.actuator == "rudder" else self.thruster).add_fault(fault)

    def clear_faults(self, actuator: str) -> None:
        """Repair one actuator: remove its scheduled and injected faults."""
        self._faults = [f for f in self._faults if f.actuator != actuator]
        (self.rudder if actuator == "rudder" else self.thruster).clear_faults()

    def actuator_outputs(self) -> tuple[float, float]:
        return self.rudder.output, self.thruster.output

    def step(self, cmd: ActuatorCommand) -> None:
        """Advance one control period with ``cmd`` held (zero-order hold)."""
        steer_cmd, thrust_cmd = commanded_positions(self.vessel, cmd)
        h = self.dt_s / self.substeps
        k_per = self.vessel.steering.moment_per_unit
        for i in range(self.substeps):
            t = self.t_s + i * h
            steer = self.rudder.step(steer_cmd, t, h)
            thrust = self.thruster.step(thrust_cmd, t, h)
            self.current.step(h)
            tau_env = self.waves.step(h) if self.waves is not None else np.zeros(3)
            ext = None if self.external_force is None else self.external_force(t)
            vc = self.current.velocity_ne()
            if self.dynamics.kind == "lpv-178":
                self._lpv_substep(thrust, steer, tau_env if ext is None else tau_env + ext, t, vc, h)
            else:
                tau = np.array([thrust, 0.0, k_per * steer]) + tau_env
                if ext is not None:
                    tau = tau + ext
                self.state = rk4_step(lambda x: self.model.derivatives(x, tau, vc), self.state, h)
        if self.dynamics.kind == "lpv-178":
            self._sync_lpv_state()
        self.state[2] = wrap_pi(float(self.state[2]))
        self.step_index += 1

    def _lpv_substep(self, thrust: float, steer: float, tau_env: np.ndarray, t: float, vc: np.ndarray,
                     h: float) -> None:
        """One RK4 step of (178) at the mass of time ``t`` with the actuator positions held, plus (1).

        ``tau_env`` is the environment's and external generalised force [N, N, N m].
        """
        model = self.model
        assert isinstance(model, LpvUsvModel)
        mass = self.mass_at(t)
        assert mass is not None
        A, B = model.matrices_at(mass, 1.0)
        # B u as LpvUsvModel.step forms it (the faults (11) are already in the actuator outputs)
        bu = B @ np.array([thrust, steer])
        extra = np.asarray(tau_env, dtype=float)
        if np.any(extra != 0.0):
            p = model.params
            bu = bu + np.array([extra[0] / (mass + p.m11_offset_kg), 0.0, extra[2] / p.m33_kg])
        vn, ve = float(vc[0]), float(vc[1])

        def f(z: np.ndarray) -> np.ndarray:
            x = A @ z[:3] + bu
            return np.array([x[0], x[1], x[2], math.cos(z[1]) * z[0] + vn, math.sin(z[1]) * z[0] + ve])

        self._z = rk4_step(f, self._z, h)

    def _sync_lpv_state(self) -> None:
        """The 6-state view [n, e, psi, u, v, r] of (178)'s state: ground velocity in body axes."""
        u_w, psi, r, n, e = (float(v) for v in self._z)
        vc = self.current.velocity_ne()
        u_c, v_c = ned_to_body(psi, float(vc[0]), float(vc[1]))
        self.state = np.array([n, e, psi, u_w + u_c, v_c, r])

    def nav(self) -> NavState:
        """What the sensors report, at MAVLink float32 precision."""
        n, e, psi, u, v, r = (float(x) for x in self.state)
        c, s = math.cos(psi), math.sin(psi)
        return NavState(
            t_s=self.t_s, north_m=n, east_m=e, down_m=0.0,
            vn_mps=c * u - s * v, ve_mps=s * u + c * v, vd_mps=0.0,
            roll_rad=0.0, pitch_rad=0.0, yaw_rad=wrap_pi(psi),
            roll_rate_rad_s=0.0, pitch_rate_rad_s=0.0, yaw_rate_rad_s=r,
        ).wire_rounded()

    def truth(self) -> UsvTruth:
        n, e, psi, u, v, r = (float(x) for x in self.state)
        vc = self.current.velocity_ne()
        return UsvTruth(
            t_s=self.t_s, north_m=n, east_m=e, psi_rad=psi, u_mps=u, v_mps=v, r_rad_s=r,
            rudder=self.rudder.output, rudder_saturated=bool(self.rudder.saturated),
            thrust_n=self.thruster.output, current_ne=(float(vc[0]), float(vc[1])),
            crab_rad=math.atan2(v, u) if abs(u) + abs(v) > 1e-9 else 0.0,
        )


def _pwm(value: float, lower: float, upper: float) -> int:
    """1500 us neutral, 1000/2000 us at the lower/upper bound."""
    frac = value / upper if value >= 0 else -value / lower
    return int(round(1500 + 500 * max(-1.0, min(1.0, frac))))
