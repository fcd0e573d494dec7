"""Scenarios of thesis 4.4.4 for the LPV fault-tolerant controller, run in process.

Two scenarios, each flown by the proposed controller (LPV gains scheduled on the
estimated mass and rudder effectiveness, smooth switch (225)) and by the fixed gain
``K_st1`` (the vertex gain at m = 23.8 kg, healthy rudder, which the thesis calls
its LQR):

- ``mass``: the vessel carries 63.8 kg while the controllers are designed around
  23.8 kg; it starts at rest, heading 0, and tracks 0.5 m/s and 45 deg.
- ``rudder_fault``: 23.8 kg, starting at 0.5 m/s and heading 0, tracking 45 deg;
  the rudder loses 50 % of its effectiveness at 4 s.

The plant is (178) with hard actuator saturation (+-2 N, +-30 deg); the raw command
of each controller is recorded so that a demand beyond the limits is visible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.lpv_ftc import (BoundingBox, LpvFtcController, LpvFtcParams, VertexDesign, VertexGains,
                                     synthesize_vertex_gains)
from uvpilot.fdd.lpv_fault_observer import LpvFaultObserver, LpvFaultObserverParams
from uvpilot.fdd.mass_estimator import MassEstimator, MassEstimatorParams
from uvpilot.models.lpv_usv import LpvUsvModel, LpvUsvParams, load_lpv_params

__all__ = ["LpvScenario", "LpvRun", "LpvDesign", "SCENARIOS", "CONTROLLERS", "design", "run", "open_loop",
           "report_rows"]

CONTROLLERS = ("proposed", "fixed_kst1")


@dataclass(frozen=True)
class LpvScenario:
    """One run of 4.4.4 (times s, speeds m/s, angles deg, masses kg)."""

    name: str
    duration_s: float
    dt_s: float = 0.01
    speed_ref_mps: float = 0.5
    heading_ref_deg: float = 45.0
    initial_speed_mps: float = 0.0
    true_mass_kg: float = 23.8
    rudder_loss: float = 0.0
    rudder_loss_start_s: float = math.inf


SCENARIOS = {
    "mass": LpvScenario("mass", duration_s=20.0, true_mass_kg=63.8),
    "rudder_fault": LpvScenario("rudder_fault", duration_s=20.0, initial_speed_mps=0.5, rudder_loss=0.5,
                                rudder_loss_start_s=4.0),
}


@dataclass(frozen=True)
class LpvDesign:
    """Everything computed at configuration time for one vessel."""

    model: LpvUsvModel
    box: BoundingBox
    gains: VertexGains
    kst1_index: int


@dataclass
class LpvRun:
    """Time histories of one run (one row per step)."""

    t_s: np.ndarray
    x: np.ndarray
    raw_cmd: np.ndarray
    cmd: np.ndarray
    mass_hat_kg: np.ndarray
    eff_hat: np.ndarray
    fallback: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)


def design(params: LpvUsvParams | None = None, cache_dir: str | Path | None = None) -> LpvDesign:
    """Vertex gains of (188)-(189) over the box of (226) for the vessel of Table 4.3.

    Bryson weights: integrals 0.5 (m/s s, rad s), surge 0.1 m/s, heading 0.2 rad,
    yaw rate 0.3 rad/s, thrust 2 N, rudder 30 deg; ``w = y_r`` enters through ``G_a``.
    """
    params = params or load_lpv_params()
    model = LpvUsvModel(params)
    box = BoundingBox(*model.scheduling_box())
    mats = [model.augmented(*model.matrices(v)) for v in box.vertices()]
    Q = np.diag([1 / 0.5 ** 2, 1 / 0.5 ** 2, 1 / 0.1 ** 2, 1 / 0.2 ** 2, 1 / 0.3 ** 2])
    R = np.diag([1 / params.thrust_limit_n ** 2, 1 / params.rudder_limit_rad ** 2])
    gains = synthesize_vertex_gains(np.array([s.A for s in mats]), np.array([s.B for s in mats]),
                                    np.array([s.G for s in mats]), VertexDesign(Q, R), cache_dir=cache_dir)
    nominal = model.scheduling(params.mass_min_kg, 1.0)
    kst1 = int(np.argmax(box.weights(nominal)))
    return LpvDesign(model, box, gains, kst1)


def run(scn: LpvScenario, controller: str, des: LpvDesign, nan_at_s: float | None = None) -> LpvRun:
    """Fly ``scn`` with ``controller`` (one of :data:`CONTROLLERS`).

    ``nan_at_s`` replaces the measurement of that one step by NaN (bad-input check).
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    model, p = des.model, des.model.params
    ctl_params = LpvFtcParams(input_limits=(p.thrust_limit_n, p.rudder_limit_rad), d11=p.d11)
    if controller == "proposed":
        ctl = LpvFtcController(ctl_params, des.gains, des.box)
    else:
        fixed = VertexGains(K=des.gains.K[des.kst1_index:des.kst1_index + 1], X=des.gains.X,
                            gamma=des.gains.gamma, solver=des.gains.solver)
        ctl = LpvFtcController(ctl_params, fixed, None)
    mass_est = MassEstimator(p, MassEstimatorParams())
    vA = np.array([model.matrices(v)[0] for v in des.box.vertices()])
    fdo = LpvFaultObserver(LpvFaultObserverParams(), model.matrices, vA, des.box.weights)
    n = int(round(scn.duration_s / scn.dt_s))
    t = np.arange(n) * scn.dt_s
    xs, raws, cmds = np.zeros((n, 3)), np.zeros((n, 2)), np.zeros((n, 2))
    mh, eh, fb = np.zeros(n), np.zeros((n, 2)), np.zeros(n, bool)
    x = np.array([scn.initial_speed_mps, 0.0, 0.0])
    y_ref = np.array([scn.speed_ref_mps, math.radians(scn.heading_ref_deg)])
    m_hat, l_hat = p.mass_min_kg, np.ones(2)
    for k in range(n):
        meas = x.copy()
        if nan_at_s is not None and abs(t[k] - nan_at_s) < scn.dt_s / 2:
            meas[:] = np.nan
        delta = model.scheduling(m_hat, float(l_hat[1]))
        cmd, diag = ctl.step(scn.dt_s, meas, y_ref, delta)
        # the estimators see the command the actuators were sent
        m_hat, _ = mass_est.step(scn.dt_s, meas, cmd, float(l_hat[1]))
        l_hat, _ = fdo.step(scn.dt_s, meas, cmd, model.scheduling(m_hat, 1.0))
        eff = np.array([1.0, 1.0 - scn.rudder_loss if t[k] >= scn.rudder_loss_start_s else 1.0])
        xs[k], raws[k], cmds[k], mh[k], eh[k], fb[k] = x, diag["raw"], cmd, m_hat, l_hat, diag["fallback"]
        x = model.step(x, cmd, scn.dt_s, scn.true_mass_kg, eff)
    return LpvRun(t, xs, raws, cmds, mh, eh, fb)


def open_loop(model: LpvUsvModel, x0: ArrayLike, inputs: ArrayLike, dt_s: float, mass_kg: ArrayLike,
              effectiveness: ArrayLike = (1.0, 1.0)) -> np.ndarray:
    """The plant of :func:`run` driven by a given input sequence: states after each step.

    Parameters
    ----------
    model:
        The LPV model (178).
    x0:
        ``[u_u, psi, r]`` at the start.
    inputs:
        (n, 2) ``[tau_u N, theta rad]`` held over each step.
    dt_s:
        Step length.
    mass_kg:
        The true mass, one number or one per step.
    effectiveness:
        ``L_f`` of (11) applied to every input.

    Returns
    -------
    numpy.ndarray
        (n, 3) states at the end of each step.
    """
    u = np.asarray(inputs, dtype=float).reshape(-1, 2)
    masses = np.broadcast_to(np.asarray(mass_kg, dtype=float), (u.shape[0],))
    eff = np.asarray(effectiveness, dtype=float)
    out = np.empty((u.shape[0], 3))
    x = np.asarray(x0, dtype=float).reshape(3)
    for k in range(u.shape[0]):
        x = model.step(x, u[k], dt_s, float(masses[k]), eff)
        out[k] = x
    return out


def _time_within(t: np.ndarray, v: np.ndarray, target: float, tol: float) -> float:
    """First time after which ``|v - target| <= tol * target`` holds to the end (inf if never)."""
    bad = np.nonzero(np.abs(v - target) > tol * target)[0]
    if bad.size == 0:
        return float(t[0])
    if bad[-1] == t.size - 1:
        return math.inf
    return float(t[bad[-1] + 1])


def report_rows(des: LpvDesign | None = None) -> list[dict[str, Any]]:
    """Thesis-versus-ours rows for the claims of 4.4.4."""
    des = des or design()
    rows: list[dict[str, Any]] = []
    scn = SCENARIOS["mass"]
    runs = {c: run(scn, c, des) for c in CONTROLLERS}
    pr = runs["proposed"]
    rows.append(dict(section="4.4", scenario="mass 23.8 -> 63.8 kg", metric="time to mass estimate within 5 % (s)",
                     controller="proposed", thesis=3.5,
                     ours=round(_time_within(pr.t_s, pr.mass_hat_kg, scn.true_mass_kg, 0.05), 2)))
    for c, r in runs.items():
        rows.append(dict(section="4.4", scenario="mass 23.8 -> 63.8 kg", metric="RMS surge-speed error (m/s)",
                         controller=c, thesis="proposed remarkably smaller",
                         ours=round(float(np.sqrt(np.mean((r.x[:, 0] - scn.speed_ref_mps) ** 2))), 4)))
    scn = SCENARIOS["rudder_fault"]
    runs = {c: run(scn, c, des) for c in CONTROLLERS}
    thesis_rudder = {"proposed": "within +-30 (no saturation)", "fixed_kst1": "beyond +-30 between 5 s and 6 s"}
    for c, r in runs.items():
        rows.append(dict(section="4.4", scenario="50 % rudder loss at 4 s", metric="max |rudder command| (deg)",
                         controller=c, thesis=thesis_rudder[c],
                         ours=round(math.degrees(float(np.max(np.abs(r.raw_cmd[:, 1])))), 2)))
    for c, r in runs.items():
        rows.append(dict(section="4.4", scenario="50 % rudder loss at 4 s", metric="max |yaw rate| (deg/s)",
                         controller=c, thesis="proposed smaller than LQR",
                         ours=round(math.degrees(float(np.max(np.abs(r.x[:, 2])))), 2)))
    for c, r in runs.items():
        err = np.degrees(np.abs(r.x[:, 1] - math.radians(scn.heading_ref_deg)))
        rows.append(dict(section="4.4", scenario="50 % rudder loss at 4 s", metric="RMS heading error (deg)",
                         controller=c, thesis="proposed significantly smaller",
                         ours=round(float(np.sqrt(np.mean(err ** 2))), 3)))
    pr = runs["proposed"]
    late = pr.t_s >= scn.rudder_loss_start_s + 3.0
    rows.append(dict(section="4.4", scenario="50 % rudder loss at 4 s", metric="rudder effectiveness estimate at end",
                     controller="proposed", thesis="well estimated (0.5)", ours=round(float(pr.eff_hat[late][-1, 1]), 3)))
    return rows
