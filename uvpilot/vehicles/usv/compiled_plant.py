"""The compiled twin of :class:`uvpilot.vehicles.usv.plant.SimulatedUsv`: :class:`CompiledUsv`.

The same plant (actuators (42)-(44) with faults (11), a constant current (13), RK4 with substeps;
model ``3dof``: kinematics (1), kinetics (3) and the mission's disturbances, stepped by
:func:`uvpilot.kernels.usv_plant.plant_step`;
model ``lpv-178``: (178) at the payload schedule's mass, stepped by
:func:`uvpilot.kernels.usv_plant.lpv_plant_step`) with the reference's interface as the SITL and
``uvpilot sim`` use it. What it does not simulate (waves, a Gauss-Markov current, disturbances on the
``lpv-178`` model, an external force) is refused:
:func:`compiled_plant_refusal` says why and :func:`make_usv_plant` then builds the reference and
logs the reason.

The kernels it steps are those built ahead of time when they are (:func:`plant_kernels`: a SITL then
starts without numba), else numba's; both give the same trajectory to the bit. Every array it hands
them is its own, C-contiguous float64 from :mod:`uvpilot.kernels.usv_plant_layout`, as the built
kernels' signatures require.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from uvpilot.kernels import usv_plant_layout as kp
from uvpilot.models.faults import FaultSpec
from uvpilot.models.signals import ActuatorCommand, NavState
from uvpilot.models.vessel import VesselParams
from uvpilot.vehicles.kernel_warmup import built_or_jit_kernels
from uvpilot.vehicles.usv.plant import SimulatedUsv, UsvPlantFace, UsvTruth
from uvpilot.vehicles.usv.schema import SimSpec
from uvpilot.vehicles.engine import on_engine

__all__ = ["ActuatorView", "CompiledUsv", "compiled_plant_refusal", "make_usv_plant", "plant_kernels"]

log = logging.getLogger(__name__)


def compiled_plant_refusal(sim: SimSpec) -> str | None:
    """Why ``sim`` cannot be simulated by :class:`CompiledUsv`, or None when it can."""
    if sim.dynamics.kind not in ("3dof", "lpv-178"):
        return f"dynamics {sim.dynamics.kind} have no compiled twin (3dof and lpv-178 have)"
    if sim.waves is not None:
        return "waves (sim.waves) have no compiled twin"
    if sim.current.kind != "constant":
        return f"a {sim.current.kind} current has no compiled twin (only a constant one has)"
    if sim.disturbances and sim.dynamics.kind != "3dof":
        return (f"disturbances (sim.disturbances) on dynamics {sim.dynamics.kind} have no compiled twin "
                "(on 3dof they have)")
    return None


def plant_kernels() -> Any:
    """What :class:`CompiledUsv` steps: the plant's kernels built ahead of time (:mod:`uvpilot.kernels.aot`,
    part ``usv-plant``) when they are, else numba's under the same names, compiled or loaded now
    (:func:`uvpilot.vehicles.kernel_warmup.built_or_jit_kernels`)."""
    return built_or_jit_kernels("usv-plant", "plant", log)


def make_usv_plant(vessel: VesselParams, sim: SimSpec) -> SimulatedUsv | CompiledUsv:
    """:class:`CompiledUsv` when ``sim.engine`` is ``compiled`` and it supports ``sim``, else the reference
    (the log says why when compiled was asked for)."""
    return on_engine(sim.engine, lambda: compiled_plant_refusal(sim), lambda: CompiledUsv(vessel, sim),
                     lambda: SimulatedUsv(vessel, sim), log, "USV simulation", setting="sim engine")


class ActuatorView:
    """What :class:`uvpilot.models.actuator.Actuator` tells of itself, read from a compiled actuator's state
    (the campaign metrics and the fault telemetry read a plant's ``rudder`` and ``thruster``)."""

    def __init__(self, state: np.ndarray) -> None:
        self._s = state  # the plant's own array, advanced in place by the kernels

    @property
    def position(self) -> float:
        return float(self._s[kp.AS_POSITION])

    @property
    def output(self) -> float:
        return float(self._s[kp.AS_OUTPUT])

    @property
    def saturated(self) -> bool:
        return bool(self._s[kp.AS_SATURATED])

    @property
    def rate_saturated(self) -> bool:
        return bool(self._s[kp.AS_RATE_SATURATED])


class CompiledUsv(UsvPlantFace):
    """:class:`SimulatedUsv`'s interface and trajectory on compiled kernels (see the module docstring).

    Raises ValueError for a world :func:`compiled_plant_refusal` refuses.
    """

    engine = "compiled"

    def __init__(self, vessel: VesselParams, sim: SimSpec, substeps: int = 2,
                 kernels: Any = None) -> None:
        """``kernels``: what it steps (None: :func:`plant_kernels`; :mod:`uvpilot.kernels.usv_plant` and
        ``aot.jit_kernels("usv-plant")`` are numba's)."""
        reason = compiled_plant_refusal(sim)
        if reason is not None:
            raise ValueError(f"no compiled USV plant: {reason}")
        self._take_world(vessel, sim, substeps)
        self._vp = kp.vessel_params(vessel)
        self._rudder_p = kp.actuator_params(vessel.steering.actuator)
        self._thrust_p = kp.actuator_params(vessel.propulsion.actuator)
        self._faults: list[FaultSpec] = list(sim.faults)
        self._work = np.zeros((5, kp.N_STATE))
        self._nav = np.zeros(7)
        d = sim.dynamics
        self._lpv = d.kind == "lpv-178"
        if self._lpv:
            assert d.lpv is not None and d.mass_kg is not None
            self._lp = kp.lpv_params(d.lpv)
            self._payload = kp.payload_table(d.mass_kg, sim.payload)
        else:
            self._lp, self._payload = np.zeros(6), np.zeros((1, 2))
        self._k = plant_kernels() if kernels is None else kernels
        self.reset()

    def reset(self) -> None:
        st = self.sim.start
        c = self.sim.current
        # Current.velocity_ne of a constant current
        self._current_ne = np.array([c.speed_mps * math.cos(c.direction_rad), c.speed_mps * math.sin(c.direction_rad)])
        self._forces = kp.disturbance_table(self.sim.disturbances, self.vessel)
        self.state = np.array([st.north_m, st.east_m, st.heading_rad, st.speed_mps, 0.0, 0.0])
        # lpv-178: (178)'s states [u_w, psi, r] and the position [n, e]; start.speed_mps is through the water
        self._z = np.array([st.speed_mps, st.heading_rad, 0.0, st.north_m, st.east_m])
        if self._lpv:
            self._k.lpv_sync(self._z, self._current_ne, self.state)
        self._rudder_s = self._actuator_at_rest(self._rudder_p)
        self._thrust_s = self._actuator_at_rest(self._thrust_p)
        self.rudder, self.thruster = ActuatorView(self._rudder_s), ActuatorView(self._thrust_s)
        self._rudder_f = kp.fault_table([f for f in self._faults if f.actuator == "rudder"])
        self._thrust_f = kp.fault_table([f for f in self._faults if f.actuator == "thrust"])
        self.step_index = 0

    @staticmethod
    def _actuator_at_rest(p: np.ndarray) -> np.ndarray:
        """``Actuator.reset(0.0)``: the position clamped to the bounds, saturated when it sits on one."""
        lo, hi = p[kp.A_LO], p[kp.A_HI]
        pos = lo if 0.0 < lo else hi if 0.0 > hi else 0.0
        s = np.zeros(kp.N_ACTUATOR_STATE)
        s[kp.AS_POSITION] = s[kp.AS_OUTPUT] = s[kp.AS_COMMAND] = pos
        s[kp.AS_SATURATED] = 1.0 if pos in (lo, hi) else 0.0
        return s

    def mass_at(self, t_s: float) -> float | None:
        """The mass at ``t_s`` from ``sim.payload`` (lpv-178); None with 3dof (model (3) has no mass)."""
        return self._k.mass_at(self._payload, t_s) if self._lpv else None

    @property
    def mass_kg(self) -> float | None:
        return self.mass_at(self.t_s)

    def inject_fault(self, fault: FaultSpec) -> None:
        """Add a fault at run time (MAV_CMD_INJECT_FAILURE); faults already active keep what they froze."""
        self._faults.append(fault)
        row = kp.fault_table([fault])
        if fault.actuator == "rudder":
            self._rudder_f = np.concatenate([self._rudder_f, row])
        else:
            self._thrust_f = np.concatenate([self._thrust_f, row])

    def clear_faults(self, actuator: str) -> None:
        """Repair one actuator: remove its scheduled and injected faults."""
        self._faults = [f for f in self._faults if f.actuator != actuator]
        empty = np.zeros((0, kp.N_FAULT_COLUMNS))
        if actuator == "rudder":
            self._rudder_f = empty
        else:
            self._thrust_f = empty

    def actuator_outputs(self) -> tuple[float, float]:
        return float(self._rudder_s[kp.AS_OUTPUT]), float(self._thrust_s[kp.AS_OUTPUT])

    def step(self, cmd: ActuatorCommand) -> None:
        """Advance one control period with ``cmd`` held (zero-order hold)."""
        if self._lpv:
            self._k.lpv_plant_step(self._vp, self._lp, self._payload, self._z, self.state, self._rudder_p,
                                   self._rudder_s, self._rudder_f, self._thrust_p, self._thrust_s, self._thrust_f,
                                   self._current_ne, self.step_index, self.dt_ms, self.substeps,
                                   float(cmd.steering), float(cmd.throttle), self._work)
        else:
            self._k.plant_step(self._vp, self.state, self._rudder_p, self._rudder_s, self._rudder_f, self._thrust_p,
                               self._thrust_s, self._thrust_f, self._current_ne, self._forces, self.step_index,
                               self.dt_ms, self.substeps, float(cmd.steering), float(cmd.throttle), self._work)
        self.step_index += 1

    def batch_refusal(self) -> str | None:
        """Why this plant cannot step in a world's batch (:mod:`uvpilot.vehicles.usv.fleet_batch`, whose plant
        step is model (3)'s with no disturbance), or None when it can. The batch takes :meth:`kernel_state`'s
        arrays and writes them back in place."""
        if self._lpv:
            return "its plant flies the LPV model (178), which the batch's plant step does not"
        if self._forces.shape[0]:
            return "its sim world has disturbances (sim.disturbances), which the batch's plant step does not take"
        return None

    def kernel_state(self) -> tuple:
        """The arrays and numbers :func:`uvpilot.kernels.usv_loop.fly` advances in place, in its order
        (the model's code, the vessel, the LPV coefficients, the payload schedule and (178)'s state (unused
        with 3dof), the state, each actuator's parameters, state and faults, the current, the disturbance
        table, the step index, dt in ms, substeps)."""
        dynamics = kp.DYNAMICS_LPV if self._lpv else kp.DYNAMICS_3DOF
        return (dynamics, self._vp, self._lp, self._payload, self._z, self.state, self._rudder_p, self._rudder_s,
                self._rudder_f, self._thrust_p, self._thrust_s, self._thrust_f, self._current_ne, self._forces,
                self.step_index, self.dt_ms, self.substeps)

    def nav(self) -> NavState:
        """What the sensors report, at MAVLink float32 precision."""
        v = self._nav
        self._k.nav_values(self.state, self.t_s, v)
        t, n, e, vn, ve, yaw, r = v.tolist()
        return NavState(t, n, e, 0.0, vn, ve, 0.0, 0.0, 0.0, yaw, 0.0, 0.0, r)

    def truth(self) -> UsvTruth:
        n, e, psi, u, v, r = self.state.tolist()
        c = self._current_ne
        return UsvTruth(
            t_s=self.t_s, north_m=n, east_m=e, psi_rad=psi, u_mps=u, v_mps=v, r_rad_s=r,
            rudder=float(self._rudder_s[kp.AS_OUTPUT]), rudder_saturated=bool(self._rudder_s[kp.AS_SATURATED]),
            thrust_n=float(self._thrust_s[kp.AS_OUTPUT]), current_ne=(float(c[0]), float(c[1])),
            crab_rad=math.atan2(v, u) if abs(u) + abs(v) > 1e-9 else 0.0,
        )
