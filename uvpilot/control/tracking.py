"""Tracking controllers for a USV, chosen by name (``control: {law: ...}`` in YAML).

Every controller takes the navigation state and the guidance's reference for this step
and returns the surge force and yaw moment it wants; ``uvpilot.vehicles.usv.pipeline`` allocates them to
the actuators. New controllers (the fault-tolerant laws of chapter 4, the Serret-Frenet
controllers of 3.2) register here, so the vehicle swaps laws without other changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Callable, Mapping, Protocol

from uvpilot.control.angles import wrap_pi
from uvpilot.control.heading import HeadingController
from uvpilot.control.params import SF_CONTROL_LAWS, ControlParams
from uvpilot.control.speed import SpeedController
from uvpilot.models.signals import NavState
from uvpilot.models.vessel import VesselParams

if TYPE_CHECKING:
    import numpy as np

    from uvpilot.control.lpv_design import LpvDesign
    from uvpilot.control.lpv_ftc import BoundingBox, VertexGains

__all__ = ["TrackingReference", "TrackingController", "LosHeadingController", "AdaptiveFtcTracking",
           "SfTracking", "LpvFtcTracking", "LpvTrackingMemory", "LpvLqrTracking", "CONTROLLERS", "make_controller"]


@dataclass(frozen=True)
class TrackingReference:
    """What the guidance asks of the controller at one step."""

    heading_cmd_rad: float
    speed_cmd_mps: float
    xtrack_m: float
    path_angle_rad: float
    curvature_per_m: float


class TrackingController(Protocol):
    def reset(self) -> None: ...

    def step(self, dt_s: float, nav: NavState, ref: TrackingReference) -> tuple[float, float, dict[str, float]]:
        """Returns (tau_u in N, tau_r in N m, diagnostics)."""
        ...


class HeadingLaw(Protocol):
    def reset(self) -> None: ...

    def step(self, dt_s: float, psi_rad: float, r_rad_s: float, psi_d_rad: float) -> tuple[float, Mapping]: ...


class _HeadingWithSpeed:
    """A heading law for tau_r composed with the surge PI of ``uvpilot.control.speed`` for tau_u."""

    def __init__(self, heading: HeadingLaw, vessel: VesselParams, control: ControlParams) -> None:
        self.heading = heading
        lo, hi = vessel.propulsion.actuator.bounds
        self.speed = SpeedController(control.speed, vessel.m11, vessel.d11, lo, hi)

    def reset(self) -> None:
        self.heading.reset()
        self.speed.reset()

    def step(self, dt_s: float, nav: NavState, ref: TrackingReference) -> tuple[float, float, dict[str, float]]:
        tau_r, hdiag = self.heading.step(dt_s, nav.yaw_rad, nav.yaw_rate_rad_s, ref.heading_cmd_rad)
        tau_u, sdiag = self.speed.step(dt_s, nav.surge_mps, ref.speed_cmd_mps)
        return tau_u, tau_r, {**{k: float(v) for k, v in hdiag.items()}, **sdiag}


class LosHeadingController(_HeadingWithSpeed):
    """The default: the heading cascade of ``uvpilot.control.heading`` and the surge PI."""

    def __init__(self, vessel: VesselParams, control: ControlParams) -> None:
        super().__init__(HeadingController(control.heading, vessel.m33, vessel.d33, vessel.max_yaw_moment_nm),
                         vessel, control)


class AdaptiveFtcTracking(_HeadingWithSpeed):
    """Thesis 4.3: the adaptive fault-tolerant heading law (157)-(177) with the surge PI.

    Gains come from LMI synthesis at construction (configuration) time, cached on disk
    in the user's cache directory (:func:`uvpilot.control.synthesis_cache.default_cache_dir`)
    keyed by the model and weights, so a second start does not solve again.
    """

    def __init__(self, vessel: VesselParams, control: ControlParams) -> None:
        from uvpilot.control.adaptive_ftc import (AdaptiveFtcController, AdaptiveFtcParams, AftcDesign,
                                                  design_gains)
        from uvpilot.control.nomoto import NomotoModel
        from uvpilot.control.synthesis_cache import SynthesisCache
        from uvpilot.fdd.adaptive_fault_estimator import AdaptiveFaultEstimatorParams

        model = NomotoModel.from_vessel(vessel)
        u_max = vessel.max_yaw_moment_nm
        design = AftcDesign()
        gains = design_gains(model, u_max, design, cache=SynthesisCache())
        est = AdaptiveFaultEstimatorParams(k_p=design.k_p, k_d=design.k_d, lower=-u_max, upper=u_max)
        super().__init__(AdaptiveFtcController(AdaptiveFtcParams(max_moment_nm=u_max, estimator=est), model, gains),
                         vessel, control)


class SfTracking:
    """Thesis 3.2: one of the five Serret-Frenet controllers of Table 3.3, with the surge PI.

    Each step builds the measurement [e, psi_e, r, v, theta] of (40)-(41) from the
    guidance and the navigation state: e is the cross-track error (15) (positive right of
    the path), psi_e = wrap(psi - gamma), r the yaw rate, v the sway speed over ground.
    The rudder position theta is not reported over the navigation messages, so it is
    estimated by running the vessel's own actuator (42)-(44), with its lag and limits, on
    this controller's commands, as the rudder does. The rudder command u_c becomes
    tau_r = moment_per_unit u_c.

    The design (Theorem 2's gain, the LQ gain, the observer gains) is made at
    construction for ``control.sf.design_speed_mps`` with the vessel's rudder limit and
    rate limit, and cached on disk in the user's cache directory (``cache``).

    Parameters
    ----------
    vessel, control:
        The vessel (its steering must be a rudder) and the control parameters.
    table_name:
        ``controller-1`` .. ``controller-5`` of Table 3.3.

    Raises
    ------
    ValueError
        The vessel does not steer with a rudder, or its rudder limit is not above the
        7 deg safety margin of 3.2.2.2.
    """

    def __init__(self, vessel: VesselParams, control: ControlParams, table_name: str) -> None:
        from uvpilot.control.sf_controllers import SfControllerParams, design_sf, make_sf_controller
        from uvpilot.control.synthesis_cache import SynthesisCache
        from uvpilot.models.actuator import Actuator

        if vessel.steering.kind != "rudder":
            raise ValueError(f"the Serret-Frenet controller {table_name} steers with a rudder (model (40)-(43)); "
                             f"vessel {vessel.name!r} steers with {vessel.steering.kind}")
        act = vessel.steering.actuator
        params = SfControllerParams(rudder_limit_deg=math.degrees(act.limit),
                                    rudder_rate_limit_deg_s=math.degrees(act.rate_limit))
        self.cache = SynthesisCache()
        self.design = design_sf(vessel, control.sf.design_speed_mps, params, cache=self.cache)
        self.law = make_sf_controller(table_name, self.design)
        self.rudder = Actuator(act, name="rudder")
        self.steering_moment_per_unit = vessel.steering.moment_per_unit  # yaw moment per unit of steering, N m
        lo, hi = vessel.propulsion.actuator.bounds
        self.speed = SpeedController(control.speed, vessel.m11, vessel.d11, lo, hi)
        self._t_s = 0.0

    def reset(self) -> None:
        # after a gap the true rudder is unknown; the estimate restarts at rest like the law's memory
        self.law.reset()
        self.rudder.reset()
        self.speed.reset()
        self._t_s = 0.0

    def measurement(self, nav: NavState, ref: TrackingReference) -> list[float]:
        """[e, psi_e, r, v, theta] of this step (theta: the rudder estimate before this step's command)."""
        psi_e = wrap_pi(nav.yaw_rad - ref.path_angle_rad)
        return [ref.xtrack_m, psi_e, nav.yaw_rate_rad_s, nav.sway_mps, self.rudder.output]

    def step(self, dt_s: float, nav: NavState, ref: TrackingReference) -> tuple[float, float, dict[str, float]]:
        meas = self.measurement(nav, ref)
        u_c = self.law.step(dt_s, meas)
        self.rudder.step(u_c, self._t_s, dt_s)
        self._t_s += dt_s
        tau_u, sdiag = self.speed.step(dt_s, nav.surge_mps, ref.speed_cmd_mps)
        d = self.law.diagnostics()
        w_hat = [float(x) for x in d["w_hat"]]  # type: ignore[union-attr]
        diag = {
            "sf_e_m": meas[0], "sf_psi_e_rad": meas[1], "sf_rudder_est_rad": meas[4], "sf_u_c_rad": u_c,
            "sf_u_normal_rad": float(d["u_normal"]), "sf_u_ad_rad": float(d["u_ad"]),  # type: ignore[arg-type]
            "sf_w_hat_yaw": w_hat[0], "sf_w_hat_sway": w_hat[1],
            "sf_fallback": float(bool(d["fallback"])), "sf_saturated": float(bool(d["saturated"])),
        }
        return tau_u, self.steering_moment_per_unit * u_c, {**diag, **sdiag}


@dataclass(frozen=True)
class LpvTrackingMemory:
    """What an :class:`LpvFtcTracking` step carries besides its law's and estimators' states: the mass and the
    effectiveness estimates the next step schedules on, and the continuous heading (None before the first
    step) with the last measured yaw it is unwrapped from."""

    mass_kg: float
    effectiveness: np.ndarray
    psi_rad: float | None
    yaw_rad: float


class LpvFtcTracking:
    """Thesis 4.4: the LPV fault-tolerant surge-steering law (185), (194), (225) with its estimators.

    Each step builds the state ``x = [u_u, psi, r]`` of (178) and the reference
    ``y_r = [u_r, psi_r]`` of (182) from the navigation state and the guidance: u_u is
    the surge speed over ground, psi the heading made continuous across +-180 deg (the
    scenario runner integrates psi, so its psi never jumps; the controller forms the
    wrapped error psi - psi_r itself), r the yaw rate, u_r the commanded speed and
    psi_r the LOS heading. As in the 4.4 scenario runner, the scheduling
    vector ``delta = [1/m11, m_hat, l_r_hat]`` comes from the mass estimator (217)-(220)
    and the LPV fault observer (197)-(206), both fed with the command sent to the
    actuators; the law returns ``[tau_u, theta]`` and ``tau_r = moment_per_unit theta``.

    The vertex gains of (188)-(189) are designed at construction by
    :func:`uvpilot.control.lpv_design.design` for the vessel's own LPV model
    (``vessel.lpv``: its file's ``lpv:`` table, Table 4.3 for thesis-4.3), cached on disk
    in the user's cache directory. Commands are clipped to the smaller of the LPV
    model's limits and the vessel's own.

    Parameters
    ----------
    vessel, control:
        The vessel (its steering must be a rudder) and the control parameters.

    Raises
    ------
    ValueError
        The vessel does not steer with a rudder, or has no LPV model.
    """

    #: the law's name in messages
    law_name = "lpv-ftc"
    #: what its online re-design is made from (ResynthesisParams): the diagnostics key of the estimate and
    #: its actuator channel's short name
    resynthesis_estimate = ("lpv_eff_rudder", "RUD")

    def __init__(self, vessel: VesselParams, control: ControlParams) -> None:
        import numpy as np

        from uvpilot.control.lpv_ftc import LpvFtcController, LpvFtcParams
        from uvpilot.control.synthesis_cache import SynthesisCache
        from uvpilot.fdd.lpv_fault_observer import LpvFaultObserver, LpvFaultObserverParams
        from uvpilot.fdd.mass_estimator import MassEstimator, MassEstimatorParams
        from uvpilot.control.lpv_design import design

        if vessel.steering.kind != "rudder":
            raise ValueError(f"the LPV controller {self.law_name} steers with a rudder (model (178)); "
                             f"vessel {vessel.name!r} steers with {vessel.steering.kind}")
        if vessel.lpv is None:
            raise ValueError(f"the LPV controller {self.law_name} is designed on the vessel's LPV model (178); "
                             f"vessel {vessel.name!r} has none (dynamics: lpv-178 with an lpv: table in its file)")
        self._np = np
        self._lpv_params = vessel.lpv
        self.cache_dir = SynthesisCache().directory
        self.design = design(vessel.lpv, cache_dir=self.cache_dir)
        model, p = self.design.model, self.design.model.params
        s_lo, s_hi = vessel.steering.actuator.bounds
        t_lo, t_hi = vessel.propulsion.actuator.bounds
        limits = (min(p.thrust_limit_n, -t_lo, t_hi), min(p.rudder_limit_rad, -s_lo, s_hi))
        gains, box = self.gains_and_box()
        self.law = LpvFtcController(LpvFtcParams(input_limits=limits, d11=p.d11), gains, box)
        self.mass_estimator = MassEstimator(p, MassEstimatorParams())
        vertex_A = np.array([model.matrices(v)[0] for v in self.design.box.vertices()])
        self.observer = LpvFaultObserver(LpvFaultObserverParams(), model.matrices, vertex_A, self.design.box.weights)
        self.steering_moment_per_unit = vessel.steering.moment_per_unit  # yaw moment per unit of steering, N m
        self.reset()

    def gains_and_box(self) -> tuple[VertexGains, BoundingBox | None]:
        """The vertex gains and box the law schedules with: all vertices, scheduled by (194)."""
        return self.gains_and_box_of(self.design)

    def gains_and_box_of(self, d: LpvDesign) -> tuple[VertexGains, BoundingBox | None]:
        """What the law schedules with from design ``d``."""
        return d.gains, d.box

    def resynthesis_solve(self, rudder_effectiveness: float) -> Callable[[], object]:
        """The re-design for a rudder of ``rudder_effectiveness`` (:func:`uvpilot.control.lpv_design.design`
        with it), as a call that solves it into this law's synthesis cache and returns it: picklable, so a
        worker process can run it."""
        from functools import partial

        from uvpilot.control.lpv_design import design

        return partial(design, self._lpv_params, self.cache_dir, rudder_effectiveness=float(rudder_effectiveness))

    def adopt_resynthesis(self, new_design: object) -> None:
        """Fly ``new_design`` (a :class:`~uvpilot.control.lpv_design.LpvDesign`) from the next step.

        The law takes the new gain scheduled at the present estimates with its integrals rescaled so that
        the command is unchanged at the switch (:meth:`LpvFtcController.retarget`): no bump. The estimators
        keep running on the vessel's model as they were.
        """
        from uvpilot.control.lpv_design import LpvDesign

        if not isinstance(new_design, LpvDesign):
            raise TypeError(f"expected an LpvDesign, got {type(new_design).__name__}")
        gains, box = self.gains_and_box_of(new_design)
        self.law.retarget(gains, box, new_design.scheduling(self._mass_kg, float(self._eff[1])))
        self.design = new_design

    def reset(self) -> None:
        # the estimates restart at the design point (nominal mass, healthy actuators) like the runner
        self.law.reset()
        self.mass_estimator.reset()
        self.observer.reset()
        self._mass_kg = self.mass_estimator.mass_kg
        self._eff = self._np.ones(2)
        self._psi_rad: float | None = None
        self._yaw_rad = 0.0

    def memory(self) -> LpvTrackingMemory:
        """What the step carries besides its law and estimators' states (copies)."""
        return LpvTrackingMemory(mass_kg=self._mass_kg, effectiveness=self._eff.copy(), psi_rad=self._psi_rad,
                                 yaw_rad=self._yaw_rad)

    def restore_memory(self, memory: LpvTrackingMemory) -> None:
        """Carry on from ``memory`` (a compiled twin's, or one :meth:`memory` returned)."""
        self._mass_kg = float(memory.mass_kg)
        self._eff = self._np.array(memory.effectiveness, dtype=float)
        self._psi_rad = None if memory.psi_rad is None else float(memory.psi_rad)
        self._yaw_rad = float(memory.yaw_rad)

    def state(self, nav: NavState) -> list[float]:
        """``[u_u, psi, r]`` of (178) for this step (psi continuous from the previous step)."""
        if math.isfinite(nav.yaw_rad):
            if self._psi_rad is None or not math.isfinite(self._psi_rad):
                self._psi_rad = nav.yaw_rad
            else:
                self._psi_rad += wrap_pi(nav.yaw_rad - self._yaw_rad)
            self._yaw_rad = nav.yaw_rad
        psi = math.nan if self._psi_rad is None or not math.isfinite(nav.yaw_rad) else self._psi_rad
        return [nav.surge_mps, psi, nav.yaw_rate_rad_s]

    def step(self, dt_s: float, nav: NavState, ref: TrackingReference) -> tuple[float, float, dict[str, float]]:
        model = self.design.model
        x = self._np.array(self.state(nav))
        y_ref = self._np.array([ref.speed_cmd_mps, ref.heading_cmd_rad])
        delta = self.design.scheduling(self._mass_kg, float(self._eff[1]))
        cmd, d = self.law.step(dt_s, x, y_ref, delta)
        # the estimators see the command the actuators are sent, as in the scenario runner
        self._mass_kg, mdiag = self.mass_estimator.step(dt_s, x, cmd, float(self._eff[1]))
        self._eff, odiag = self.observer.step(dt_s, x, cmd, model.scheduling(self._mass_kg, 1.0))
        tau_u, theta = float(cmd[0]), float(cmd[1])
        raw = [float(v) for v in d["raw"]]
        sat = [bool(v) for v in d["saturated"]]
        diag = {
            "lpv_u_mps": float(x[0]), "lpv_psi_rad": float(x[1]), "lpv_r_rad_s": float(x[2]),
            "lpv_tau_n": tau_u, "lpv_theta_rad": theta, "lpv_raw_tau_n": raw[0], "lpv_raw_theta_rad": raw[1],
            "lpv_saturated_thrust": float(sat[0]), "lpv_saturated_rudder": float(sat[1]),
            "lpv_mass_hat_kg": float(self._mass_kg), "lpv_eff_thrust": float(self._eff[0]),
            "lpv_eff_rudder": float(self._eff[1]),
            "lpv_fallback": float(bool(d["fallback"]) or bool(mdiag["fallback"]) or bool(odiag["fallback"])),
        }
        return tau_u, self.steering_moment_per_unit * theta, diag


class LpvLqrTracking(LpvFtcTracking):
    """Thesis 4.4.4's comparison law: the fixed vertex gain ``K_st1`` (23.8 kg, healthy rudder).

    Everything else is :class:`LpvFtcTracking`'s (the same feedforward, integrators,
    saturation and, for the diagnostics, the same estimators), as the scenario runner's
    ``fixed_kst1``; only the gain is not scheduled on the estimates.
    """

    law_name = "lpv-lqr"

    def gains_and_box_of(self, d: LpvDesign) -> tuple[VertexGains, BoundingBox | None]:
        """``K_st1`` alone, no box: the law ignores the scheduling vector."""
        from uvpilot.control.lpv_ftc import VertexGains

        g, i = d.gains, d.kst1_index
        return VertexGains(K=g.K[i:i + 1], X=g.X, gamma=g.gamma, solver=g.solver), None


ControllerFactory = Callable[[VesselParams, ControlParams], TrackingController]


def _sf_factory(law: str) -> ControllerFactory:
    table_name = law.removeprefix("sf-")

    def factory(vessel: VesselParams, control: ControlParams) -> TrackingController:
        return SfTracking(vessel, control, table_name)

    factory.__name__ = f"SfTracking[{table_name}]"
    return factory


CONTROLLERS: Mapping[str, ControllerFactory] = MappingProxyType({
    "los-heading": LosHeadingController,
    "adaptive-ftc": AdaptiveFtcTracking,
    "lpv-ftc": LpvFtcTracking,
    "lpv-lqr": LpvLqrTracking,
    **{law: _sf_factory(law) for law in SF_CONTROL_LAWS},
})


def make_controller(vessel: VesselParams, control: ControlParams) -> TrackingController:
    try:
        factory = CONTROLLERS[control.law]
    except KeyError:
        raise ValueError(f"unknown controller {control.law!r}; known: {', '.join(sorted(CONTROLLERS))}") from None
    return factory(vessel, control)
