"""The compiled twin of :class:`uvpilot.vehicles.quadrotor.plant.SimulatedQuadrotor`: :class:`CompiledQuadrotor`.

The same world (the motor bank with faults (11) and the battery, payload, external forces, model (4),
RK4 and the ground contact) stepped by :func:`uvpilot.kernels.quad_plant.plant_step`, with the
reference's interface as the SITL, ``uvpilot sim`` and the campaigns use it. Sensor noise is the
reference's own generator applied to the compiled state (a numpy draw per sample period).
:func:`compiled_plant_refusal` names what it does not simulate; :func:`make_quad_plant` then builds
the reference and logs the reason.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from uvpilot.kernels import quad_plant_layout as kq
from uvpilot.kernels import usv_plant_layout as kp
from uvpilot.models.faults import FaultSpec
from uvpilot.models.quadrotor import MOTOR_NAMES, QuadrotorParams, SensorNoise, to_nav_state
from uvpilot.models.signals import MotorCommand, NavState
from uvpilot.vehicles.quadrotor.compiled_kernels import quad_kernels
from uvpilot.vehicles.quadrotor.plant import QuadTruth, SimulatedQuadrotor
from uvpilot.vehicles.quadrotor.schema import QuadSimSpec
from uvpilot.vehicles.engine import on_engine

__all__ = ["CompiledQuadrotor", "compiled_plant_refusal", "make_quad_plant"]

log = logging.getLogger(__name__)


def compiled_plant_refusal(airframe: QuadrotorParams, sim: QuadSimSpec) -> str | None:
    """Why ``sim`` cannot be simulated by :class:`CompiledQuadrotor`, or None when it can.

    None for every world a quadrotor mission can describe (motor faults of each kind, a battery, payload
    changes, force disturbances, sensor noise, the ground); kept so the engine choice reads as the USV's.
    """
    return None


def make_quad_plant(airframe: QuadrotorParams, sim: QuadSimSpec) -> SimulatedQuadrotor:
    """:class:`CompiledQuadrotor` when ``sim.engine`` is ``compiled`` and it supports ``sim``, else the
    reference (the log says why when compiled was asked for)."""
    return on_engine(sim.engine, lambda: compiled_plant_refusal(airframe, sim),
                     lambda: CompiledQuadrotor(airframe, sim), lambda: SimulatedQuadrotor(airframe, sim), log,
                     "quadrotor simulation", setting="sim engine")


class CompiledQuadrotor(SimulatedQuadrotor):
    """:class:`SimulatedQuadrotor`'s interface and trajectory on compiled kernels (module docstring).

    Raises ValueError for a world :func:`compiled_plant_refusal` refuses.
    """

    engine = "compiled"

    def __init__(self, airframe: QuadrotorParams, sim: QuadSimSpec, kernels: Any = None) -> None:
        """``kernels``: what it steps (None: :func:`~uvpilot.vehicles.quadrotor.compiled_kernels.quad_kernels`;
        ``aot.jit_kernels("quadrotor")`` is numba's)."""
        reason = compiled_plant_refusal(airframe, sim)
        if reason is not None:
            raise ValueError(f"no compiled quadrotor plant: {reason}")
        self._k = quad_kernels() if kernels is None else kernels
        self._qp, self._mixer = kq.airframe_params(airframe)
        self._motor_p = kp.actuator_params(airframe.motor_actuator())
        self._battery = kq.battery_params(sim.battery)
        self._work = np.zeros((kq.N_WORK, 12))
        super().__init__(airframe, sim)

    def _build(self, state: np.ndarray | None, pwm: np.ndarray | None) -> None:
        """``QuadrotorSim(...)`` then ``reset(state, t_s, pwm)``: motors steady at ``pwm``, faults unfrozen."""
        p = self.params
        tables = [kp.fault_table([f for m, f in self._faults if m == name]) for name in MOTOR_NAMES]
        self._fault_rows = np.cumsum([0] + [len(t) for t in tables]).astype(np.float64)
        self._fault_table = np.ascontiguousarray(np.concatenate(tables))
        rows = sorted(((c.t_s, c.mass_kg) for c in self._payload()), key=lambda r: r[0])  # QuadrotorSim's order
        self._payload_t = np.array(rows, dtype=np.float64).reshape(-1, 2)
        self._forces = np.array([(d.start_s, d.end_s, *d.force_n) for d in self.sim.disturbances],
                                dtype=np.float64).reshape(-1, 5)
        n = self.sim.noise
        self._noise = None if n is None else SensorNoise(n.variance, n.sample_s,
                                                         self.sim.seed if n.seed is None else n.seed)
        x = np.array(state, dtype=float)
        z = float(x[2])
        if not (math.isfinite(z) and z >= 0.0):
            raise ValueError(f"the vehicle must start at or above the ground (z >= 0), got z = {z!r}")
        ps = kq.plant_state()
        ps[kq.P_X:kq.P_X + 12] = x
        ps[kq.P_CONTACT] = 1.0 if z == 0.0 else 0.0
        ps[kq.P_LANDED] = 1.0 if (z == 0.0 and x[6] == 0.0 and x[7] == 0.0) else 0.0
        t_s = self.t_s
        ps[kq.P_T] = t_s
        # MotorBank.reset: PWM clipped, each motor at rest at K_m u (clipped to its bounds), thrust times the battery's
        u = np.full(4, p.hover_pwm) if pwm is None else np.broadcast_to(np.asarray(pwm, dtype=float), (4,)).copy()
        u = np.clip(u, p.pwm_min, p.pwm_max)
        ps[kq.P_PWM:kq.P_PWM + 4] = u
        lo, hi = self._motor_p[kp.A_LO], self._motor_p[kp.A_HI]
        self._motor_s = np.zeros((4, kp.N_ACTUATOR_STATE))
        eff = self._k.effectiveness(self._battery, t_s)
        for i in range(4):
            f = p.motor_gain_n * float(u[i])
            pos = lo if f < lo else hi if f > hi else f
            s = self._motor_s[i]
            s[kp.AS_POSITION] = s[kp.AS_OUTPUT] = s[kp.AS_COMMAND] = pos
            s[kp.AS_SATURATED] = 1.0 if pos in (lo, hi) else 0.0
            ps[kq.P_THRUST + i] = pos * eff
        self._ps = ps

    def inject_fault(self, motor: str, fault: FaultSpec) -> None:
        """Add a fault to one motor at run time (MAV_CMD_INJECT_FAILURE); active faults keep what they froze."""
        if motor not in MOTOR_NAMES:
            raise ValueError(f"motor must be one of {MOTOR_NAMES}, got {motor!r}")
        if not isinstance(fault, FaultSpec) or fault.actuator != "thrust":
            raise ValueError(f"a motor fault must be a FaultSpec with actuator='thrust', got {fault!r}")
        self._faults.append((motor, fault))
        k = MOTOR_NAMES.index(motor)
        end = int(self._fault_rows[k + 1])
        self._fault_table = np.ascontiguousarray(np.concatenate(
            [self._fault_table[:end], kp.fault_table([fault]), self._fault_table[end:]]))
        self._fault_rows[k + 1:] += 1.0

    def clear_faults(self, motor: str) -> None:
        """Repair one motor: as the reference, the world is rebuilt at the present state and PWM."""
        self._faults = [(m, f) for m, f in self._faults if m != motor]
        self._build(self._ps[kq.P_X:kq.P_X + 12].copy(), self._ps[kq.P_PWM:kq.P_PWM + 4].copy())

    def servo_output_us(self) -> tuple[int, ...]:
        p = self.params
        pwm = self._ps[kq.P_PWM:kq.P_PWM + 4].tolist()
        us = [int(round(1000 + 1000 * (x - p.pwm_min) / (p.pwm_max - p.pwm_min))) for x in pwm]
        return (*us, 0, 0, 0, 0)

    def on_ground(self) -> bool:
        return bool(self._ps[kq.P_LANDED])

    def lost_thrust_n(self) -> np.ndarray:
        """Per motor, the thrust its faults take: healthy lagged thrust less the faulty output, N."""
        s = self._motor_s
        return s[:, kp.AS_POSITION] - s[:, kp.AS_OUTPUT]

    def crashed_now(self) -> None:
        """The whole-run kernel (:mod:`uvpilot.kernels.quad_loop`) ended on a crash at the present step: recorded
        as :meth:`step` records one."""
        self._crash_t_s = self.t_s

    def step(self, cmd: MotorCommand | None) -> None:
        if self._crash_t_s is not None:
            self.step_index += 1
            return
        p = self.params
        if cmd is None:
            u0 = u1 = u2 = u3 = p.pwm_min
        else:
            u0, u1, u2, u3 = cmd.to_pwm(p.pwm_min, p.pwm_max).tolist()
        self._k.plant_step(self._qp, self._mixer, self._motor_p, self._motor_s, self._fault_table, self._fault_rows,
                           self._battery, self._payload_t, self._forces, self._ps, u0, u1, u2, u3, self.dt_s,
                           self._work)
        self.step_index += 1
        if self._ps[kq.P_CRASHED] != 0.0:
            self._crash_t_s = self.t_s

    @property
    def state(self) -> np.ndarray:
        """The true 12-state (thesis earth frame, z up)."""
        return self._ps[kq.P_X:kq.P_X + 12].copy()

    def nav(self) -> NavState:
        x = self.state
        if self._noise is not None:
            x = self._noise.measure(x, float(self._ps[kq.P_T]))
        return to_nav_state(x, self.t_s).wire_rounded()

    def position_ned_m(self) -> tuple[float, float, float]:
        s = self._ps
        return (float(s[0]), -float(s[1]), -float(s[2]))

    def truth(self) -> QuadTruth:
        ps = self._ps
        nav = to_nav_state(ps[kq.P_X:kq.P_X + 12], self.t_s)
        sat = bool(np.any(ps[kq.P_PWM_SAT:kq.P_PWM_SAT + 4] != 0.0)
                   or np.any(ps[kq.P_RATE_SAT:kq.P_RATE_SAT + 4] != 0.0))
        t_s = self.t_s
        return QuadTruth(
            t_s=t_s, north_m=nav.north_m, east_m=nav.east_m, up_m=-nav.down_m, vn_mps=nav.vn_mps,
            ve_mps=nav.ve_mps, vu_mps=-nav.vd_mps, roll_rad=nav.roll_rad, pitch_rad=nav.pitch_rad,
            yaw_rad=math.remainder(nav.yaw_rad, 2 * math.pi),
            pwm=tuple(ps[kq.P_PWM:kq.P_PWM + 4].tolist()),  # type: ignore[arg-type]
            thrust_n=tuple(ps[kq.P_THRUST:kq.P_THRUST + 4].tolist()),  # type: ignore[arg-type]
            pwm_saturated=sat, mass_kg=self._k.mass_kg(self._qp, self._payload_t, t_s),
            effectiveness=self._k.effectiveness(self._battery, t_s),
        )

    # ------------------------------------------------------------ a whole run in one kernel call
    def kernel_state(self) -> tuple:
        """The arrays and numbers :func:`uvpilot.kernels.quad_loop.fly` advances in place, in its order."""
        return (self._qp, self._mixer, self._motor_p, self._motor_s, self._fault_table, self._fault_rows,
                self._battery, self._payload_t, self._forces, self._ps, self.step_index, self.dt_ms)

    def noise_ahead(self, n_draws: int) -> tuple[np.ndarray, float, np.ndarray]:
        """The noise for a kernel run: (the sample in force, then the next ``n_draws`` draws of the generator
        (as :meth:`SampledGaussianNoise.sample` would make them), the sample period (0: no noise), [the
        sample period's index, 0]); :meth:`noise_taken` then moves the generator past the draws used."""
        nz = self._noise
        if nz is None:
            return np.zeros((1, 12)), 0.0, np.array([-1.0, 0.0])
        return nz.upcoming(n_draws), nz.sample_period_s, np.array([float(nz.period_index), 0.0])

    def noise_taken(self, block: np.ndarray, index: np.ndarray) -> None:
        """After a kernel run: the generator past the ``index[1]`` draws used, the sample in force held."""
        nz = self._noise
        if nz is None:
            return
        used = int(index[1])
        nz.skip(used, int(index[0]), block[used])
