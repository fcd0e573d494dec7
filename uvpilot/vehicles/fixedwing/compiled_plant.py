"""The compiled twin of :class:`uvpilot.vehicles.fixedwing.plant.SimulatedFixedWing`: :class:`CompiledFixedWing`.

The same aircraft (the surfaces with their faults (234)/(238), the sampled model (232), the
kinematics (229), the envelope) stepped by :func:`uvpilot.kernels.fw_plant.plant_step`, with the
reference's interface as the SITL and ``uvpilot sim`` use it: its model is a
:class:`CompiledFixedWingModel` (the state in flat arrays, read as a
:class:`uvpilot.models.fixedwing.FixedWingSim` is), so the reference's fault injection, servo
outputs and truth work on it unchanged. Sensor noise (``sim.noise``) is refused
(:func:`compiled_plant_refusal`); :func:`make_fixedwing_plant` then builds the reference and logs why.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from uvpilot.kernels import fw_plant_layout as kp
from uvpilot.models.fixedwing import N_INPUTS, SURFACE_NAMES, FixedWingParams, FixedWingSim, SurfaceFault
from uvpilot.models.signals import NavState
from uvpilot.vehicles.fixedwing.command import SurfaceCommand
from uvpilot.vehicles.fixedwing.plant import ENVELOPE, SimulatedFixedWing
from uvpilot.vehicles.fixedwing.schema import FixedWingSimSpec
from uvpilot.vehicles.fixedwing.compiled_kernels import fixedwing_kernels
from uvpilot.vehicles.engine import on_engine

__all__ = ["CompiledFixedWing", "CompiledFixedWingModel", "CompiledSurfaces", "compiled_plant_refusal",
           "make_fixedwing_plant"]

log = logging.getLogger(__name__)

_ENVELOPE_INDEX = np.array([float(i) for i, _, _ in ENVELOPE])
_ENVELOPE_LIMIT = np.array([limit for _, limit, _ in ENVELOPE])


def compiled_plant_refusal(sim: FixedWingSimSpec) -> str | None:
    """Why ``sim`` cannot be simulated by :class:`CompiledFixedWing`, or None when it can."""
    if sim.noise is not None:
        return "sensor noise (sim.noise) has no compiled twin"
    return None


def make_fixedwing_plant(airframe: FixedWingParams, sim: FixedWingSimSpec) -> SimulatedFixedWing:
    """:class:`CompiledFixedWing` when ``sim.engine`` is ``compiled`` and it supports ``sim``, else the
    reference (the log says why when compiled was asked for)."""
    return on_engine(sim.engine, lambda: compiled_plant_refusal(sim), lambda: CompiledFixedWing(airframe, sim),
                     lambda: SimulatedFixedWing(airframe, sim), log, "fixed-wing simulation", setting="sim engine")


class CompiledSurfaces:
    """:class:`uvpilot.models.fixedwing.Surfaces` read from the compiled state: positions, deliveries, faults."""

    def __init__(self, params: FixedWingParams, faults: tuple[SurfaceFault, ...] | list[SurfaceFault],
                 kernels: Any = None) -> None:
        """``kernels``: what it steps (None: :func:`~uvpilot.vehicles.fixedwing.compiled_kernels.fixedwing_kernels`)."""
        self._k = fixedwing_kernels() if kernels is None else kernels
        self.params = params
        self._faults: list[SurfaceFault] = list(faults)
        self.rate_rad_s = np.array(params.rate_limit_rad_s, dtype=np.float64)
        self.limits = np.array(params.input_limits, dtype=np.float64)
        self.reset()

    def reset(self) -> None:
        self.position = np.zeros(N_INPUTS)
        self.delivered = np.zeros(N_INPUTS)
        self.table = kp.fault_table(self._faults)  # frozen stuck values start unset, as the reference's

    @property
    def faults(self) -> tuple[SurfaceFault, ...]:
        return tuple(self._faults)

    def add_fault(self, fault: SurfaceFault) -> None:
        self._faults.append(fault)
        self.table = np.concatenate([self.table, kp.fault_table([fault])])

    def clear_faults(self, surface: str) -> None:
        keep = [i for i, f in enumerate(self._faults) if f.surface != surface]
        self._faults = [self._faults[i] for i in keep]
        self.table = np.ascontiguousarray(self.table[keep]).reshape(len(keep), kp.N_FAULT_COLUMNS)

    def step(self, dt_s: float, t_s: float, command: np.ndarray) -> np.ndarray:
        """:meth:`Surfaces.step` on the kernel: the positions advanced, the deflections delivered returned."""
        cmd = np.ascontiguousarray(command, dtype=np.float64)
        if cmd.shape != (N_INPUTS,) or not self._k.surfaces_step(self.rate_rad_s, self.limits, self.position,
                                                                  self.delivered, self.table, float(dt_s),
                                                                  float(t_s), cmd):
            raise ValueError(f"command must be {N_INPUTS} finite numbers, got {command!r}")
        return self.delivered.copy()

    def powered(self, t_s: float) -> np.ndarray:
        return np.array([not any(f.active(t_s) and f.kind == "outage" and f.surface == name for f in self._faults)
                         for name in SURFACE_NAMES])

    def saturated(self) -> np.ndarray:
        return np.abs(self.position) >= self.params.input_limits - 1e-12


class CompiledFixedWingModel:
    """:class:`FixedWingSim`'s state and reads over flat arrays: ``x`` (nine states), ``pos`` (north, east, up)."""

    def __init__(self, reference: FixedWingSim, kernels: Any = None) -> None:
        self.params = reference.params
        self.dt_s = reference.dt_s
        self.Ad = np.ascontiguousarray(reference.Ad, dtype=np.float64)
        self.Bd = np.ascontiguousarray(reference.Bd, dtype=np.float64)
        self.surfaces = CompiledSurfaces(self.params, list(reference.faults), kernels)
        self.x = np.zeros(9)
        self.pos = np.zeros(3)

    def reset(self, north_m: float, east_m: float, up_m: float, course_rad: float, dv_mps: float = 0.0) -> None:
        """:meth:`FixedWingSim.reset`: trimmed, wings level, on ``course_rad`` at ``V_trim + dv_mps``."""
        self.x[:] = 0.0
        self.x[0] = dv_mps
        self.x[8] = course_rad
        self.pos[:] = (float(north_m), float(east_m), float(up_m))
        self.surfaces.reset()

    @property
    def north_m(self) -> float:
        return float(self.pos[kp.POS_N])

    @property
    def east_m(self) -> float:
        return float(self.pos[kp.POS_E])

    @property
    def up_m(self) -> float:
        return float(self.pos[kp.POS_UP])

    @property
    def airspeed_mps(self) -> float:
        return self.params.trim_speed_mps + float(self.x[0])

    @property
    def course_rad(self) -> float:
        return float(self.x[8] + self.x[4])

    @property
    def flight_path_rad(self) -> float:
        return float(self.x[3] - self.x[1])


class CompiledFixedWing(SimulatedFixedWing):
    """:class:`SimulatedFixedWing`'s interface and trajectory on compiled kernels (see the module docstring).

    Raises ValueError for a world :func:`compiled_plant_refusal` refuses.
    """

    engine = "compiled"

    def __init__(self, airframe: FixedWingParams, sim: FixedWingSimSpec, kernels: Any = None) -> None:
        """``kernels``: what it steps (None: :func:`~uvpilot.vehicles.fixedwing.compiled_kernels.fixedwing_kernels`;
        ``aot.jit_kernels("fixedwing")`` is numba's)."""
        reason = compiled_plant_refusal(sim)
        if reason is not None:
            raise ValueError(f"no compiled fixed-wing plant: {reason}")
        super().__init__(airframe, sim)  # checks the step and designs the reference's zero-order hold
        self._k = fixedwing_kernels() if kernels is None else kernels
        self.model: CompiledFixedWingModel = CompiledFixedWingModel(self.model, self._k)  # type: ignore[assignment]
        self._limits = self.model.surfaces.limits
        self._command = np.zeros(N_INPUTS)
        self._nav = np.zeros(13)
        self._trim_mps = float(airframe.trim_speed_mps)
        self.reset()

    def step(self, cmd: SurfaceCommand | None) -> None:
        """Advance one period with ``cmd`` held (None: surfaces at trim)."""
        c = cmd if cmd is not None else self.idle_command()
        if self._crash_t_s is not None:
            self.step_index += 1  # after a crash only the clock runs
            return
        lim = self._limits
        u = self._command
        u[0], u[1], u[2], u[3] = c.elevator * lim[0], c.throttle * lim[1], c.aileron * lim[2], c.rudder * lim[3]
        m = self.model
        s = m.surfaces
        code = self._k.plant_step(m.Ad, m.Bd, self._trim_mps, s.rate_rad_s, lim, m.x, m.pos, s.position,
                                  s.delivered, s.table, _ENVELOPE_INDEX, _ENVELOPE_LIMIT, m.dt_s, self.t_s, u)
        if code == -2:
            raise ValueError(f"command must be {N_INPUTS} finite numbers, got {u!r}")
        self.step_index += 1
        self.record_crash(code)

    def record_crash(self, code: int) -> None:
        """A step's :func:`uvpilot.kernels.fw_plant.crash_code` taken at the present time (nothing for
        :data:`~uvpilot.kernels.fw_plant.NO_CRASH`): the crash time and the reason, as the reference's step."""
        if code == kp.BELOW_GROUND:
            self._crash_t_s, self.failure = self.t_s, "below the ground"
        elif code > 0:
            _, limit, what = ENVELOPE[code - 1]
            self._crash_t_s, self.failure = self.t_s, f"departed: {what} beyond {math.degrees(limit):g} deg"

    def kernel_state(self) -> tuple:
        """The arguments of :func:`uvpilot.kernels.fw_plant.plant_step` before the period, the time and the command (the
        states advanced in place), then the step index and the period in ms: what a whole-run kernel steps."""
        m = self.model
        s = m.surfaces
        return (m.Ad, m.Bd, self._trim_mps, s.rate_rad_s, self._limits, m.x, m.pos, s.position, s.delivered, s.table,
                _ENVELOPE_INDEX, _ENVELOPE_LIMIT, self.step_index, self.dt_ms)

    def nav(self) -> NavState:
        """What the autopilot reports (float32 as on the wire); noise is refused, so none is added."""
        m = self.model
        self._k.nav_values(m.x, m.pos, self._trim_mps, self.t_s, self._nav)
        return NavState(*self._nav.tolist())
