"""The scenarios of thesis 4.3.3: adaptive FTC heading tracking on the ALOS mission of 3.1.

The USV of ``missions/thesis/alos-scenario1.yaml`` (Table 3.1 vessel, Hermite path
through WP1-WP4 at 1.5 m/s, current 0.3 m/s at 30 deg) is flown by the mission's
guidance (PathFollower, ALOS, lookahead (35)) and speed controller; its heading is
controlled either by the normal law (157) or by the adaptive FTC law (177). The rudder
fault is an additive yaw moment on top of the steering's moment:

* 0.2 N m from 20 s to 100 s (4.3.3.1, scenario 1, ``uvpilot/shipped/scenarios/4.3-scenario1.yaml``);
* 0.1 + 0.2 sin(pi t / 5) N m from 20 s to 180 s (scenario 2, ``4.3-scenario2.yaml``).

The steering authority is |tau_r| <= 0.42 N m (two thrusters, lever 0.07 m, +-6 N of
difference), so the step fault takes about half of it and the sine fault peaks at
0.3 N m. Everything here is pure: time is the simulation's.

References
----------
Thesis section 4.3.3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Sequence

import numpy as np

from uvpilot import shipped
from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.adaptive_ftc import (
    AftcDesign,
    design_gains,
    AdaptiveFtcController,
    AdaptiveFtcParams,
    AftcGains,
    NormalTrackingLaw,
)
from uvpilot.control.allocation import allocate
from uvpilot.control.angles import wrap_pi
from uvpilot.control.nomoto import NomotoModel
from uvpilot.control.speed import SpeedController
from uvpilot.experiments.harness import ScenarioResult, fly, result_as
from uvpilot.fdd.adaptive_fault_estimator import AdaptiveFaultEstimatorParams
from uvpilot.guidance.follower import PathFollower
from uvpilot.mission import Mission
from uvpilot.loading.missions import load_mission
from uvpilot.models.signals import ActuatorCommand, NavState
from uvpilot.models.vessel import VesselParams
from uvpilot.vehicles.usv.plant import SimulatedUsv

if TYPE_CHECKING:  # the loader builds this module's YawMomentFault; importing it here would be a cycle
    from uvpilot.loading.scenarios import ScenarioFile

__all__ = [
    "YawMomentFault",
    "CONTROLLERS",
    "CLAIM_KEYS",
    "AftcDesign",
    "design_gains",
    "fault_moment_usv",
    "AftcRun",
    "run_scenario",
    "scenario_metrics",
    "fault_deviation",
    "report_rows",
]

MISSION_PATH = shipped.resource_path(shipped.MISSIONS / "thesis" / "alos-scenario1.yaml")


@dataclass(frozen=True)
class YawMomentFault:
    """f(t) = offset_nm + amplitude_nm sin(omega_rad_s t) for start_s <= t < end_s, else 0 (N m)."""

    offset_nm: float
    amplitude_nm: float
    omega_rad_s: float
    start_s: float
    end_s: float

    def __call__(self, t_s: float) -> float:
        if not self.start_s <= t_s < self.end_s:
            return 0.0
        return self.offset_nm + self.amplitude_nm * math.sin(self.omega_rad_s * t_s)


CONTROLLERS = ("normal", "adaptive")
#: the metrics of the report rows, which a scenario file's ``claims:`` may name (the thesis's words are here)
CLAIM_KEYS = ("xtrack_max_m", "xtrack_deviation_max_m", "heading_deviation_max_deg", "heading_error_rms_deg",
              "lookahead_std_m", "tau_cmd_max_nm", "f_hat_settle_s", "f_hat_within_10pct_fraction",
              "f_hat_rms_error_nm")


def fault_moment_usv(*args, fault: YawMomentFault | None = None, **kwargs) -> SimulatedUsv:  # type: ignore[no-untyped-def]
    """``SimulatedUsv`` with the fault's yaw moment f(t) added to the steering's moment at every substep."""
    if fault is None:
        return SimulatedUsv(*args, **kwargs)
    return SimulatedUsv(*args, external_force=lambda t: np.array([0.0, 0.0, fault(t)]), **kwargs)


@dataclass(frozen=True)
class AftcRun(ScenarioResult):
    """One run on the harness, one entry per control period, sampled at its start (the SITL
    vessel's clock as its telemetry reports it). ``state`` is the true ``[n, e, psi, u, v, r]``,
    ``input`` the ``[steering, throttle]`` sent; the run stops when the mission completes."""

    scenario: str = ""
    controller: str = ""
    fault: YawMomentFault | None = None

    @property
    def completed(self) -> bool:
        return self.stopped

    @property
    def north_m(self) -> np.ndarray:
        return self.state[:, 0]

    @property
    def east_m(self) -> np.ndarray:
        return self.state[:, 1]

    @property
    def psi_rad(self) -> np.ndarray:
        return self.state[:, 2]

    @property
    def r_rad_s(self) -> np.ndarray:
        return self.state[:, 5]

    @property
    def psi_d_rad(self) -> np.ndarray:
        return self.signals["psi_d_rad"]

    @property
    def xtrack_m(self) -> np.ndarray:
        return self.signals["xtrack_m"]

    @property
    def lookahead_m(self) -> np.ndarray:
        return self.signals["lookahead_m"]

    @property
    def tau_cmd_nm(self) -> np.ndarray:
        return self.signals["tau_cmd_nm"]

    @property
    def tau_applied_nm(self) -> np.ndarray:
        """The steering's moment: moment_per_unit times the rudder's output."""
        return self.signals["tau_applied_nm"]

    @property
    def fault_nm(self) -> np.ndarray:
        return self.signals["fault_nm"]

    @property
    def f_hat_nm(self) -> np.ndarray:
        """The adaptive law's fault estimate (NaN for the normal law)."""
        return self.estimates["f_hat_nm"]

    @property
    def heading_error_rad(self) -> np.ndarray:
        return np.array([wrap_pi(float(a - b)) for a, b in zip(self.psi_d_rad, self.psi_rad)])


class _SitlVessel:
    """The SITL vessel as a harness plant: telemetry in, ``[steering, throttle]`` out.

    ``sampled`` keeps, at each measurement, the steering's actual moment and the injected fault.
    """

    def __init__(self, usv: SimulatedUsv, fault: YawMomentFault | None) -> None:
        self._usv, self._fault = usv, fault
        self._k_per = usv.vessel.steering.moment_per_unit
        self.sampled: dict[str, float] = {}

    @property
    def t_s(self) -> float:
        return self._usv.nav().t_s  # the telemetry's clock (whole milliseconds)

    @property
    def state(self) -> np.ndarray:
        return self._usv.state.copy()

    def measure(self) -> NavState:
        nav = self._usv.nav()
        self.sampled = {"tau_applied_nm": self._k_per * self._usv.truth().rudder,
                        "fault_nm": self._fault(nav.t_s) if self._fault is not None else 0.0}
        return nav

    def step(self, u: np.ndarray, dt_s: float) -> np.ndarray:
        self._usv.step(ActuatorCommand(float(u[0]), float(u[1])))
        return self._usv.state.copy()


class _GuidedHeadingLoop:
    """The mission's guidance and speed controller around the heading law under test, allocated to
    the actuators; it holds its own reference, the mission's route, and finishes with it."""

    def __init__(self, vessel: VesselParams, follower: PathFollower, law: object, speed: SpeedController) -> None:
        self._vessel, self._follower, self._law, self._speed = vessel, follower, law, speed

    def step(self, dt_s: float, nav: NavState, _: None) -> tuple[np.ndarray | None, dict[str, float]]:
        go = self._follower.step(nav.t_s, dt_s, np.array([nav.north_m, nav.east_m]),
                                 np.array([nav.vn_mps, nav.ve_mps]), nav.yaw_rad)
        if go.finished:
            return None, {}
        tau_r, hdiag = self._law.step(dt_s, nav.yaw_rad, nav.yaw_rate_rad_s, go.heading_cmd_rad)  # type: ignore[attr-defined]
        tau_u, _ = self._speed.step(dt_s, nav.surge_mps, go.speed_cmd_mps)
        cmd = allocate(self._vessel, tau_u, tau_r).wire_rounded()
        return np.array([cmd.steering, cmd.throttle]), {
            "psi_d_rad": go.heading_cmd_rad, "xtrack_m": go.xtrack_m, "lookahead_m": go.lookahead_m,
            "tau_cmd_nm": tau_r, "f_hat_nm": hdiag.get("f_hat_nm", math.nan)}


def _heading_law(controller: str, model: NomotoModel, gains: AftcGains, u_max: float, design: AftcDesign):  # type: ignore[no-untyped-def]
    if controller == "normal":
        return NormalTrackingLaw(u_max, gains.k_row)
    if controller == "adaptive":
        est = AdaptiveFaultEstimatorParams(k_p=design.k_p, k_d=design.k_d, lower=-u_max, upper=u_max)
        return AdaptiveFtcController(AdaptiveFtcParams(max_moment_nm=u_max, estimator=est), model, gains)
    raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")


def run_scenario(
    fault: YawMomentFault | None,
    controller: str,
    *,
    name: str = "",
    mission: Mission | None = None,
    design: AftcDesign = AftcDesign(),
    gains: AftcGains | None = None,
    duration_s: float | None = None,
) -> AftcRun:
    """Fly the ALOS mission of 3.1 under ``fault`` (None: the fault-free run).

    Parameters
    ----------
    fault:
        A scenario file's fault (``load_scenario("4.3-scenario1").params``), or None.
    name:
        The run's ``scenario`` (default: ``none`` without a fault, else ``fault``).
    controller:
        ``normal`` (157) or ``adaptive`` (177).
    mission:
        Defaults to the shipped ``missions/thesis/alos-scenario1.yaml``.
    duration_s:
        Stop earlier than the mission's ``sim.duration_s``.
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    m = mission if mission is not None else load_mission(MISSION_PATH)
    if m.sim is None:
        raise ValueError(f"{m.source}: the mission has no sim: section")
    sim = m.sim if duration_s is None else replace(m.sim, duration_s=duration_s)
    vessel = load_vessel(m.vessel)
    usv = fault_moment_usv(vessel, sim, fault=fault)
    model = NomotoModel.from_vessel(vessel)
    u_max = vessel.max_yaw_moment_nm
    g = gains if gains is not None else design_gains(model, u_max, design)
    law = _heading_law(controller, model, g, u_max, design)
    p_lo, p_hi = vessel.propulsion.actuator.bounds
    speed = SpeedController(m.control.speed, vessel.m11, vessel.d11, p_lo, p_hi)
    follower = PathFollower(m.guidance)
    follower.reset(m.route(), np.array([usv.nav().north_m, usv.nav().east_m]))
    plant = _SitlVessel(usv, fault)
    res = fly(plant, _GuidedHeadingLoop(vessel, follower, law, speed), None, dt_s=usv.dt_s,
              n_steps=int(math.floor(sim.duration_s / usv.dt_s + 1e-9)), sample="before", clock="plant",
              estimates=lambda d: {"f_hat_nm": d["f_hat_nm"]},
              signals=lambda d, pl: {**pl.sampled, "psi_d_rad": d["psi_d_rad"], "xtrack_m": d["xtrack_m"],
                                     "lookahead_m": d["lookahead_m"], "tau_cmd_nm": d["tau_cmd_nm"]})
    return result_as(AftcRun, res, scenario=name or ("none" if fault is None else "fault"), controller=controller,
                     fault=fault)


def _window(run: AftcRun, t0: float, t1: float) -> np.ndarray:
    return (run.t_s >= t0) & (run.t_s < t1)


def scenario_metrics(run: AftcRun, window: YawMomentFault | None = None) -> dict[str, float]:
    """Figures of merit of one run over the fault window (onset to end + 20 s, or the run's end).

    ``window``: the fault whose window to take, by default the run's own (a fault-free run needs one).
    """
    fault = window if window is not None else run.fault
    if fault is None:
        raise ValueError("a fault-free run has no fault window: pass the fault whose window to measure over")
    w = _window(run, fault.start_s, fault.end_s + 20.0)
    he = run.heading_error_rad[w]
    out = {
        "xtrack_max_m": float(np.max(np.abs(run.xtrack_m[w]))),
        "xtrack_rms_m": float(np.sqrt(np.mean(run.xtrack_m[w] ** 2))),
        "heading_error_rms_deg": math.degrees(float(np.sqrt(np.mean(he**2)))),
        "lookahead_std_m": float(np.std(run.lookahead_m[w])),
        "tau_cmd_max_nm": float(np.max(np.abs(run.tau_cmd_nm))),
    }
    if run.controller == "adaptive":
        wf = _window(run, fault.start_s + 10.0, fault.end_s)
        err = run.f_hat_nm[wf] - run.fault_nm[wf]
        out["f_hat_rms_error_nm"] = float(np.sqrt(np.mean(err**2)))
        out["f_hat_max_error_after_10s_nm"] = float(np.max(np.abs(err)))
        out["f_hat_settle_s"] = _settle_time(run, fault)
        peak = abs(fault.offset_nm) + abs(fault.amplitude_nm)
        out["f_hat_within_10pct_fraction"] = float(np.mean(np.abs(err) <= 0.1 * peak))
    return out


def _settle_time(run: AftcRun, fault: YawMomentFault, tol: float = 0.1, hold_s: float = 5.0) -> float:
    """Seconds after onset until |f_hat - f| <= tol * peak |f| holds for ``hold_s`` on end (inf if never).

    Not "for ever after": on the turns the estimate also takes in moments the
    Nomoto model leaves out (sway-yaw coupling, actuator lag), see the README.
    """
    w = _window(run, fault.start_s, fault.end_s)
    t = run.t_s[w]
    peak = abs(fault.offset_nm) + abs(fault.amplitude_nm)
    good = np.abs(run.f_hat_nm[w] - run.fault_nm[w]) <= tol * peak
    need = max(1, int(round(hold_s / float(t[1] - t[0])))) if t.size > 1 else 1
    run_len = 0
    for i, ok in enumerate(good):
        run_len = run_len + 1 if ok else 0
        if run_len >= need:
            return float(t[i - need + 1] - fault.start_s)
    return math.inf


def fault_deviation(run: AftcRun, baseline: AftcRun) -> dict[str, float]:
    """How far the fault pushed ``run`` from the same controller's fault-free ``baseline``.

    Over the fault window (onset to end + 20 s): max |xtrack - xtrack_0| and max
    |psi - psi_0|, sample by sample (both runs share the step and the start).
    """
    fault = run.fault
    if fault is None:
        raise ValueError("fault_deviation needs a run with a fault")
    n = min(len(run.t_s), len(baseline.t_s))
    w = _window(run, fault.start_s, fault.end_s + 20.0)[:n]
    dx = np.abs(run.xtrack_m[:n] - baseline.xtrack_m[:n])[w]
    dpsi = np.abs([wrap_pi(float(a - b)) for a, b in zip(run.psi_rad[:n][w], baseline.psi_rad[:n][w])])
    return {"xtrack_deviation_max_m": float(np.max(dx)), "heading_deviation_max_deg": math.degrees(float(np.max(dpsi)))}


def report_rows(scenarios: Sequence[ScenarioFile], design: AftcDesign = AftcDesign(),
                gains: AftcGains | None = None) -> list[dict]:
    """One row per claim of 4.3.3: {section, scenario, metric, controller, thesis, ours}.

    Each scenario's fault-free twin (same mission, same controller) is flown once per mission.
    """
    rows: list[dict] = []
    base: dict[tuple[object, str], AftcRun] = {}
    for f in scenarios:
        mission = load_mission(f.mission if f.mission is not None else MISSION_PATH)
        g = gains
        if g is None:
            vessel = load_vessel(mission.vessel)
            g = design_gains(NomotoModel.from_vessel(vessel), vessel.max_yaw_moment_nm, design)
        mets = {}
        for c in f.controllers:
            key = (f.mission, c)
            if key not in base:
                base[key] = run_scenario(None, c, mission=mission, design=design, gains=g)
            run = run_scenario(f.params, c, name=f.name, mission=mission, design=design, gains=g)
            mets[c] = {**scenario_metrics(run), **fault_deviation(run, base[key])}

        def row(metric: str, key: str, controller: str, thesis: str) -> None:
            rows.append({"section": "4.3", "scenario": f.row_label, "metric": metric, "controller": controller,
                         "thesis": thesis, "ours": round(mets[controller][key], 4),
                         "claim": f.checkable(key, controller)})

        for c in f.controllers:
            row("max |cross-track error| in fault window, m", "xtrack_max_m", c,
                "smaller with adaptive (Fig. 4.35/4.38, no number)")
            row("max cross-track deviation from the fault-free run, m", "xtrack_deviation_max_m", c,
                "smaller with adaptive (Fig. 4.35/4.38, no number)")
            row("max heading deviation from the fault-free run, deg", "heading_deviation_max_deg", c,
                "smaller with adaptive (Fig. 4.36/4.39, no number)")
            row("RMS heading error in fault window, deg", "heading_error_rms_deg", c,
                "smaller with adaptive (Fig. 4.36/4.39, no number)")
            row("std of lookahead distance in fault window, m", "lookahead_std_m", c,
                "less and smoother with adaptive (Fig. 4.36/4.39)")
            row("max |commanded yaw moment|, N m (limit 0.42)", "tau_cmd_max_nm", c, "not stated")
        if "adaptive" in mets:
            row("fault estimate within 10 % of peak, s after onset", "f_hat_settle_s", "adaptive",
                "'well and rapidly estimated' (Fig. 4.37/4.40)")
            row("fraction of time from onset + 10 s with the estimate within 10 %", "f_hat_within_10pct_fraction",
                "adaptive", "'well and rapidly estimated' (Fig. 4.37/4.40)")
            row("RMS fault estimation error from onset + 10 s, N m", "f_hat_rms_error_nm", "adaptive",
                "'consistently estimated' (Fig. 4.37/4.40)")
    return rows
