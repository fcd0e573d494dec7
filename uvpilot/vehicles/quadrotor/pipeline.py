"""One GNC step for a quadrotor: navigation -> carrot reference (outer loop) -> inner controller.

``QuadGncPipeline`` has :class:`uvpilot.vehicles.usv.pipeline.GncPipeline`'s API (``start``, ``step``,
``stop``, ``resume_controllers``, ``set_speed``, ``active``, ``route``) so the
daemon and ``uvpilot sim`` drive either vehicle the same way. Differences that
follow from the vehicle: a quadrotor cannot stop its thrust in the air, so
``stop()`` and the end of a route hover where the vehicle is (the pipeline stays
active) unless the route ends with a landing (then the motors go idle once
landed), and the command is a :class:`MotorCommand` (four PWM demands) rather
than steering and throttle.

Online re-synthesis (``control.resynthesis`` with ``quad-aftc``; beyond the thesis): each step feeds
every motor's effectiveness estimate (the law's
:meth:`~uvpilot.control.quad_aftc.QuadAdaptiveController.motor_effectiveness`) to a
:class:`~uvpilot.fdd.estimate_settle.SettledEffectiveness`, which keeps the effectiveness the law's
design was last asked for. When a motor's estimate settles more than ``rearm_change`` away from it, the
request designs for that motor at its settled level, every other motor below the threshold at its
present estimate, and the rest as they were designed (healthy at first). A loss on all four motors
(4.2.3's scenarios 1a and 3) settles on them within a few steps: one request for the four, not four
requests each superseding the last. A second motor that fails later, while the first stays settled at
its designed level, asks again, with the first kept at its level. A motor that recovers (its estimate
settled at or above the threshold, more than ``rearm_change`` above its designed level) asks for itself
at 1, the others kept. The request's channel names the motors it changes (``REAR``,
``FRONT+REAR+LEFT+RIGHT``) and its effectiveness is the least of theirs.

Frames: the NavState is NED; the inner controllers work in the thesis earth
frame (NWU, z up), reached by :func:`uvpilot.models.quadrotor.from_nav_state`;
the reference ``[x, y, z, psi]`` is ``[north, -east, up, -yaw]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from uvpilot.control.angles import wrap_pi
from uvpilot.control.params import ResynthesisParams
from uvpilot.control.quad_tracking import (DEFAULT_QUAD_LAW, QUAD_RESYNTHESIS_LAWS, QuadInnerController,
                                           make_quad_controller)
from uvpilot.fdd.estimate_settle import SettledEffectiveness
from uvpilot.fdd.fault_decision import FaultChannel
from uvpilot.guidance.quad_reference import QuadReference, QuadReferenceParams, QuadRoute
from uvpilot.guidance.route import Route
from uvpilot.models.quadrotor import MOTOR_NAMES, QuadrotorParams, from_nav_state
from uvpilot.models.signals import MotorCommand, NavState
from uvpilot.vehicles.fault_report import Estimate, FaultReport
from uvpilot.vehicles.kind import PipelineOutput
from uvpilot.vehicles.resynthesis import ResynthesisRequest

__all__ = ["QuadGncParams", "QuadGncOutput", "QuadGncPipeline", "fault_report"]


@dataclass(frozen=True)
class QuadGncParams:
    """The airframe, the inner controller's name, the outer loop, and where LMI results are cached.

    ``schedule`` is delta = (mass_kg, effectiveness) of a scheduled law (``quad-lpv``),
    known as 4.4.5 assumes: ``control.lpv`` of the mission or config; None: the
    airframe's mass and a full battery. The inner controller gets the state built from
    the NavState, which is the measurement (noisy when the world has noise). ``resynthesis``:
    ``control.resynthesis`` (online re-design of quad-aftc, the module docstring).
    """

    airframe: QuadrotorParams
    law: str = DEFAULT_QUAD_LAW
    reference: QuadReferenceParams = field(default_factory=QuadReferenceParams)
    cache_dir: str | Path | None = None
    schedule: tuple[float, float] | None = None
    resynthesis: ResynthesisParams = field(default_factory=ResynthesisParams)

    def __post_init__(self) -> None:
        if self.resynthesis.enabled and self.law not in QUAD_RESYNTHESIS_LAWS:
            raise ValueError(f"online re-synthesis re-designs {', '.join(QUAD_RESYNTHESIS_LAWS)}; "
                             f"control law {self.law} has no re-design")


@dataclass(frozen=True)
class QuadGncOutput(PipelineOutput):
    """What one step decided (:class:`PipelineOutput`: ``command`` a :class:`MotorCommand`, ``guidance``
    None before the first start), with the carrot, the PWMs and the vertical error.

    ``reference_neu`` is the carrot (north, east, up), ``pwm`` the inner
    controller's PWM (front, rear, left, right) and ``command`` the same as sent
    on the wire. ``tau_u_n`` and ``tau_r_nm`` are NaN (a USV's surge force and yaw
    moment, kept so logs and the daemon read either output).
    """

    reference_neu: np.ndarray
    pwm: np.ndarray
    vertical_error_m: float
    tau_u_n: float = math.nan
    tau_r_nm: float = math.nan


def fault_report(params: QuadGncParams) -> FaultReport:
    """quad-aftc's per-motor fault estimate of (144), PWM units, each motor a channel whose full scale
    is the PWM range (docs/mavlink.md "Fault telemetry"); the other laws estimate no fault (quad-normal,
    the 4.2 comparison law, carries zeros in the same place and is not reported)."""
    if params.law != "quad-aftc":
        return FaultReport()
    q = params.airframe
    span = q.pwm_max - q.pwm_min
    return FaultReport([Estimate(f"f_hat_{m}", f"FTC_{m.upper()}", FaultChannel(m.upper(), 0.0, span))
                        for m in MOTOR_NAMES])


def _neu(nav: NavState) -> np.ndarray:
    return np.array([nav.north_m, nav.east_m, -nav.down_m])


class QuadGncPipeline:
    """The carrot reference of :mod:`uvpilot.guidance.quad_reference` and an inner controller by name."""

    def __init__(self, params: QuadGncParams, controller: QuadInnerController | None = None) -> None:
        self.params = params
        self.reference = QuadReference(params.reference)
        # a controller given here flies in place of params.law's until swap_controller (a start whose
        # design is not cached yet: uvpilot.service.design_worker)
        self.controller = controller if controller is not None else make_quad_controller(
            params.law, params.airframe, params.cache_dir, params.schedule)
        self.faults = fault_report(params)
        self._route: QuadRoute | None = None
        self._engaged = False  # the inner controller has been reset at the vehicle's state
        self._reengage = False
        self._hold_pending = False
        self._started = False
        q = params.airframe
        self._last = MotorCommand.idle()
        self._last_pwm = np.full(4, q.pwm_min)
        rs = params.resynthesis
        # not reset by a new start or a landing: the fault is the vehicle's, not the route's
        self.resynthesis = SettledEffectiveness(rs.settle_params(), len(MOTOR_NAMES)) if rs.enabled else None
        self._resynthesis_request: ResynthesisRequest | None = None

    def take_resynthesis(self) -> ResynthesisRequest | None:
        """The re-design request of the last step (once), or None."""
        req, self._resynthesis_request = self._resynthesis_request, None
        return req

    def adopt_resynthesis(self, request: ResynthesisRequest, design: object) -> None:
        """The law flies ``design``, solved for ``request``, from the next step (bumplessly: the law's own
        :meth:`~uvpilot.control.quad_aftc.QuadAdaptiveController.adopt_resynthesis`).

        A pipeline flying another law meanwhile (a start's fallback while its first design is solved)
        refuses: ValueError, and nothing changes.
        """
        adopt = getattr(self.controller, "adopt_resynthesis", None)
        if adopt is None or getattr(self.controller, "law_name", None) != request.law:
            raise ValueError(f"the pipeline does not fly {request.law} now: its re-design is not used")
        adopt(design)

    def _note_resynthesis(self, dt_s: float, t_s: float) -> None:
        """Feed every motor's effectiveness to the settle watch; keep the request it makes, if any."""
        settle = self.resynthesis
        if settle is None:
            return
        solve_for = getattr(self.controller, "resynthesis_solve", None)
        effectiveness = getattr(self.controller, "motor_effectiveness", None)
        if solve_for is None or effectiveness is None:
            return  # a fallback law flies: it has no estimate to re-design from
        wanted = settle.step(dt_s, effectiveness().tolist())
        if wanted is None:
            return
        lam, changed = wanted
        rs = self.params.resynthesis
        self._resynthesis_request = ResynthesisRequest(
            self.params.law, "+".join(MOTOR_NAMES[i].upper() for i in changed), min(lam[i] for i in changed),
            rs.settle_s, t_s, rs.delay_s, solve_for(np.array(lam)))

    @property
    def active(self) -> bool:
        """True once started: the vehicle is flown (a route, or hovering where it was left)."""
        return self._started

    @property
    def route(self) -> QuadRoute | None:
        return self._route

    def start(self, route: QuadRoute | Route, nav: NavState) -> None:
        """Fly ``route`` from where the vehicle is; a 2-D :class:`Route` is flown at the present altitude."""
        pos = _neu(nav)
        if isinstance(route, Route):
            route = QuadRoute.from_route(route, float(pos[2]))
        self._route = route
        self.reference.set_speed(None)
        self.reference.reset(route, pos, nav.yaw_rad)
        self._hold_pending = False
        self._started = True
        if not self._engaged:
            self._reengage = True

    def stop(self) -> None:
        """Leave the route and hover where the vehicle is at the next step."""
        self._route = None
        if self._started:
            self._hold_pending = True

    def disengage(self) -> None:
        """Stop flying altogether (disarmed on the ground): idle motors, controller reset at the next start."""
        self._route = None
        self._started = self._engaged = self._reengage = self._hold_pending = False
        self._last = MotorCommand.idle()

    def swap_controller(self, controller: QuadInnerController) -> None:
        """Fly ``controller`` from the next step; when flying, it starts at the vehicle's state and the last
        PWM, as after a gap in the loop (bumpless), and the law's fault estimates start again."""
        self.controller = controller
        if self._engaged:
            self._reengage = True

    def resume_controllers(self) -> None:
        """After a gap in the loop, restart the inner controller at the vehicle's state (bumpless)."""
        if self._engaged:
            self._reengage = True

    def set_speed(self, speed_mps: float | None) -> None:
        """Fly the route's legs at ``speed_mps`` from now (None: the programmed speeds)."""
        if speed_mps is not None and not (math.isfinite(speed_mps) and speed_mps > 0):
            raise ValueError(f"speed_mps must be a finite number > 0 m/s or None, got {speed_mps!r}")
        self.reference.set_speed(speed_mps)

    @property
    def speed_cmd_mps(self) -> float | None:
        return self.reference.speed_override_mps

    def fault_estimates(self) -> dict[str, float]:
        """The law's estimates and decisions after the last step, by telemetry name (:func:`fault_report`)."""
        return self.faults.values()

    def step(self, nav: NavState, dt_s: float) -> QuadGncOutput:
        q = self.params.airframe
        if not nav.is_finite():
            return QuadGncOutput(self._last, None, False, {"nav_valid": 0.0}, reference_neu=np.full(3, math.nan),
                                 pwm=self._last_pwm.copy(), vertical_error_m=math.nan)
        if not self._started:
            self._last = MotorCommand.idle()
            return QuadGncOutput(self._last, None, True, {"nav_valid": 1.0}, reference_neu=np.full(3, math.nan),
                                 pwm=np.full(4, q.pwm_min), vertical_error_m=math.nan)
        pos = _neu(nav)
        state = from_nav_state(nav)
        if self._hold_pending:
            self.reference.reset(QuadRoute.hold(pos), pos, nav.yaw_rad)
            self._hold_pending = False
        if self._reengage:
            self.controller.reset(state, self._last_pwm if self._engaged else None)
            self.faults.reset()  # its estimator starts again too
            self._engaged, self._reengage = True, False
        qg = self.reference.step(dt_s, pos)
        if qg.guidance.finished and self._route is not None and self._route.lands:
            # landed: motors idle; a later start restarts the inner controller at the state it finds
            self._engaged, self._reengage = False, True
            self._last, self._last_pwm = MotorCommand.idle(), np.full(4, q.pwm_min)
            return QuadGncOutput(self._last, qg.guidance, True, {"nav_valid": 1.0, "landed": 1.0},
                                 reference_neu=qg.reference_neu, pwm=self._last_pwm.copy(),
                                 vertical_error_m=qg.vertical_error_m)
        psi_ref = float(state[5]) + wrap_pi(-qg.yaw_rad - float(state[5]))  # the same turn, unwrapped
        ref = np.array([qg.reference_neu[0], -qg.reference_neu[1], qg.reference_neu[2], psi_ref])
        pwm, cdiag = self.controller.step(dt_s, state, ref)
        self._last_pwm = np.asarray(pwm, dtype=float).copy()
        cmd = MotorCommand.from_pwm(pwm, q.pwm_min, q.pwm_max).clamped().wire_rounded()
        self._last = cmd
        sat = np.asarray(cdiag.get("saturated", np.zeros(4)), dtype=bool)
        rate = np.asarray(cdiag.get("rate_saturated", np.zeros(4)), dtype=bool)
        diag = {"nav_valid": 1.0, "saturated": float(sat.any()), "rate_saturated": float(rate.any()),
                "lead_m": qg.guidance.lookahead_m}
        if "f_hat" in cdiag:  # the 4.2 laws' per-motor fault estimate, PWM units (zeros for quad-normal);
            # after an online re-design, the whole loss (the design's and the law's residual estimate)
            lost = cdiag.get("lost_thrust_pwm", cdiag["f_hat"])
            diag.update({f"f_hat_{m}": float(v) for m, v in zip(MOTOR_NAMES, np.asarray(lost))})
        self.faults.step(dt_s, diag)
        self._note_resynthesis(dt_s, nav.t_s)
        return QuadGncOutput(cmd, qg.guidance, True, diag, reference_neu=qg.reference_neu, pwm=self._last_pwm.copy(),
                             vertical_error_m=qg.vertical_error_m)
