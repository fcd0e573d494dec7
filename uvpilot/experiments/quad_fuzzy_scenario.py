"""Scenarios of thesis 4.1.3 for the learning-based FTTC, run in process on QuadrotorSim.

The Table 4.1 quadrotor starts at rest in hover trim at (0, 0, 1) m and tracks, from
t = 0, the simultaneous vertical, longitudinal and lateral references x = y = 1 m,
z = 2 m (psi = 0): 4.1.3 flies the three directions at once and gives no numbers, so a
unit step in each is our choice (airborne at the start, so that sensor noise at the
start cannot put it below ground). At 12 s, settled by then, a motor fault occurs
(the scenario files ``uvpilot/shipped/scenarios/4.1-scenario*.yaml``):

1. ``all_motors``: 25 % loss of effectiveness in all four motors;
2. ``two_motors``: 20 % loss in two neighbouring motors (front and left);
3. ``all_motors_noise``: scenario 1 with Gaussian noise of variance 1e-4 on every
   measured state, redrawn every 0.01 s (:class:`~uvpilot.models.quadrotor.SensorNoise`).

Each is flown by the Theorem 5 baseline and by the proposed controller with the same
initial gain, PWM in [0, 0.05] with the airframe's rate limit. Metrics, from the fault
on: the largest deviation from the reference per axis (the thesis's "overshoot"), the
time until every later error stays within ``settle_band_m``, and the PWM range and rate.
A crash (meeting the ground faster than 0.5 m/s, :meth:`QuadrotorSim.crashed`) ends the run and is reported,
not raised.

References
----------
Thesis section 4.1.3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from uvpilot.control.fuzzy_gain import check_membership, split_membership
from uvpilot.control.quad_baseline import QuadBaseline, baseline_problem
from uvpilot.control.quad_fuzzy import QuadFuzzy, QuadFuzzyParams
from uvpilot.control.synthesis import TrackingGain
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.experiments.harness import ScenarioResult, crashed_or_diverged, fly, result_as
from uvpilot.models.faults import FaultSpec
from uvpilot.models.quadrotor import QuadrotorParams, QuadrotorSim, SensorNoise, hover_state
from uvpilot.loading.catalogue import load_airframe

if TYPE_CHECKING:  # the loader builds this module's QuadFuzzyScenario; importing it here would be a cycle
    from uvpilot.loading.scenarios import ScenarioFile

__all__ = ["QuadFuzzyScenario", "QuadFuzzyRun", "THESIS_KEYS", "CLAIM_KEYS", "CONTROLLERS", "AXES", "design", "run",
           "scenario_metrics", "membership_admissible", "report_rows"]

CONTROLLERS = ("baseline", "proposed")
#: report rows whose thesis words the runner holds, which a scenario file's ``claims:`` may name too
CLAIM_KEYS = ("settling_z_s", "pwm_range", "crashed")
#: Metric axes and their state indices.
AXES = {"x": 0, "y": 1, "z": 2}
#: the claims a 4.1 scenario file's ``thesis:`` states: the largest error per axis after the fault
THESIS_KEYS = tuple(f"max_{axis}_error_m" for axis in AXES)


@dataclass(frozen=True)
class QuadFuzzyScenario:
    """One run of 4.1.3 (times s, positions m)."""

    name: str
    label: str
    motor_losses: tuple[tuple[str, float], ...]
    fault_start_s: float = 12.0
    noise_variance: float | None = None
    noise_seed: int = 0
    duration_s: float = 30.0
    dt_s: float = 0.01
    start_m: tuple[float, float, float] = (0.0, 0.0, 1.0)
    reference: tuple[float, float, float, float] = (1.0, 1.0, 2.0, 0.0)
    settle_band_m: float = 0.05

    def faults(self) -> dict[str, list[FaultSpec]]:
        return {m: [FaultSpec("thrust", "loe", start_s=self.fault_start_s, value=v)] for m, v in self.motor_losses}


@dataclass(frozen=True)
class QuadFuzzyRun(ScenarioResult):
    """One run on the harness (one row per step, the state after it; ``membership`` at each EKF update)."""

    scenario: QuadFuzzyScenario | None = None
    controller: str = ""
    membership: np.ndarray = field(default_factory=lambda: np.empty((0, 3, 42)))
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def pwm(self) -> np.ndarray:
        return self.input

    @property
    def gain_factor(self) -> np.ndarray:
        """kappa of each channel, per step (ones for the baseline)."""
        return self.estimates["gain_factor"]

    @property
    def ekf_updated(self) -> np.ndarray:
        """Which channels' membership the EKF updated, per step."""
        return self.estimates["ekf_updated"]

    @property
    def crashed(self) -> bool:
        return self.stopped


def design(quad: QuadrotorParams | None = None, cache_dir: str | Path | None = None) -> TrackingGain:
    """The Theorem 5 gain of the Table 4.1 airframe, through the synthesis cache."""
    quad = quad or load_airframe("thesis-4.1")
    return SynthesisCache(cache_dir).tracking(baseline_problem(quad))


def run(scn: QuadFuzzyScenario, controller: str, gain: TrackingGain, quad: QuadrotorParams | None = None,
        params: QuadFuzzyParams | None = None) -> QuadFuzzyRun:
    """Fly ``scn`` with ``controller`` (one of :data:`CONTROLLERS`) on the vehicle's plant, QuadrotorSim.

    A crash (a touchdown faster than 0.5 m/s) or a non-finite state ends the run (``crashed``).
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    quad = quad or load_airframe("thesis-4.1")
    noise = None if scn.noise_variance is None else SensorNoise(scn.noise_variance, scn.dt_s, seed=scn.noise_seed)
    sim = QuadrotorSim(quad, motor_faults=scn.faults(), noise=noise)
    start = hover_state(*scn.start_m)
    sim.reset(start)
    ctl = QuadBaseline(quad, gain) if controller == "baseline" else QuadFuzzy(quad, gain, params)
    ctl.reset(start)
    ref = np.asarray(scn.reference, dtype=float)
    if isinstance(ctl, QuadFuzzy):
        fuzzy = ctl

        def estimates(d: Mapping[str, Any]) -> dict[str, np.ndarray]:
            return {"gain_factor": np.asarray(d["gain_factor"], dtype=float),
                    "ekf_updated": np.asarray(d["ekf_updated"], dtype=bool), "membership": fuzzy.membership}
    else:
        def estimates(d: Mapping[str, Any]) -> dict[str, np.ndarray]:
            return {"gain_factor": np.ones(3), "ekf_updated": np.zeros(3, dtype=bool)}

    res = fly(sim, ctl, lambda _: ref, dt_s=scn.dt_s, n_steps=int(round(scn.duration_s / scn.dt_s)),
              clock="plant", estimates=estimates, stop=crashed_or_diverged)
    info: dict[str, Any] = {}
    members = np.empty((0, 3, 42))
    if isinstance(ctl, QuadFuzzy):
        info["gain_max_factor"] = ctl.gain_max_factor
        est = dict(res.estimates)
        at_update = est["ekf_updated"].any(axis=1)
        if at_update.any():
            members = est["membership"][at_update]
        del est["membership"]  # kept only at the updates, as ``membership``
        res = replace(res, estimates=est)
    return result_as(QuadFuzzyRun, res, scenario=scn, controller=controller, membership=members, info=info)


def _settling_s(t: np.ndarray, err: np.ndarray, band: float, t0: float) -> float:
    """Time after ``t0`` from which ``|err|`` stays within ``band`` (NaN if it ends outside)."""
    outside = np.flatnonzero(np.abs(err) > band)
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last == len(t) - 1:
        return math.nan
    return max(0.0, float(t[last + 1] - t0))


def scenario_metrics(r: QuadFuzzyRun) -> dict[str, float]:
    """Post-fault deviation and settling per axis, PWM range and rate, gain factors."""
    scn = r.scenario
    after = r.t_s > scn.fault_start_s
    out: dict[str, float] = {"crashed": float(r.crashed)}
    for axis, i in AXES.items():
        err = r.state[:, i] - scn.reference[i]
        out[f"deviation_{axis}_m"] = float(np.abs(err[after]).max()) if after.any() else math.nan
        out[f"settling_{axis}_s"] = _settling_s(r.t_s[after], err[after], scn.settle_band_m, scn.fault_start_s)
    out["pwm_min"] = float(r.pwm.min())
    out["pwm_max"] = float(r.pwm.max())
    out["pwm_rate_max_per_s"] = float(np.abs(np.diff(r.pwm, axis=0)).max() / scn.dt_s) if len(r.pwm) > 1 else 0.0
    out["gain_factor_max"] = float(r.gain_factor.max())
    out["ekf_updates"] = float(r.ekf_updated.any(axis=1).sum())
    return out


def membership_admissible(theta: np.ndarray) -> bool:
    """True if every channel's parameters (112) are valid, ordered and cover the universe."""
    for row in np.asarray(theta, dtype=float).reshape(-1, 42):
        try:
            check_membership(row)
        except ValueError:
            return False
        for k, part in enumerate(split_membership(row)):
            lo, hi, c = part[:, 0], part[:, 1], part[:, 2]
            if np.any(np.diff(c) < 0):
                return False
            if k < 2 and not (c[0] - lo[0] < -2.0 and c[-1] + hi[-1] > 2.0
                              and np.all(c[:-1] + hi[:-1] >= c[1:] - 1e-12)):
                return False
    return True


def _notes(mets: Mapping[str, Mapping[str, float]], f: ScenarioFile) -> dict[str, str]:
    """Why a proposed-law row does not show the thesis's claim, where the comparison says so
    (metric key -> note); the reasons are docs/thesis-deviations.md 117."""
    if not {"baseline", "proposed"} <= set(mets):
        return {}
    b, p = mets["baseline"], mets["proposed"]
    out: dict[str, str] = {}
    thesis_z = f.claim("max_z_error_m", "proposed")
    if isinstance(thesis_z, (int, float)) and p["deviation_z_m"] < b["deviation_z_m"] \
            and not 0.7 * thesis_z <= p["deviation_z_m"] <= 1.3 * thesis_z:
        out["z"] = "smaller than the baseline's, as claimed; not the size (docs/thesis-deviations.md 117)"
    for axis in ("x", "y"):
        if "smaller" in str(f.claim(f"max_{axis}_error_m", "proposed")) and \
                not p[f"deviation_{axis}_m"] < b[f"deviation_{axis}_m"]:
            out[axis] = "not smaller than the baseline's (docs/thesis-deviations.md 117)"
    if not p["settling_z_s"] < b["settling_z_s"]:  # NaN (never settles) compares False
        out["settling"] = "not faster than the baseline (docs/thesis-deviations.md 117)"
    return out


def report_rows(scenarios: Sequence[ScenarioFile], gain: TrackingGain | None = None,
                cache_dir: str | Path | None = None) -> list[dict]:
    """One row per claim of 4.1.3: {section, scenario, metric, controller, thesis, ours} (and a note
    on the proposed law's rows where it does not do what the thesis says)."""
    gain = gain or design(cache_dir=cache_dir)
    rows: list[dict] = []
    for f in scenarios:
        scn: QuadFuzzyScenario = f.params
        mets = {c: scenario_metrics(run(scn, c, gain)) for c in f.controllers}
        notes = _notes(mets, f)
        for c in f.controllers:
            m = mets[c]
            for axis in AXES:
                rows.append({"section": "4.1", "scenario": f.row_label, "metric": f"max |{axis} error| after fault, m",
                             "controller": c, "thesis": f.claim(f"max_{axis}_error_m", c),
                             "ours": round(m[f"deviation_{axis}_m"], 4),
                             "note": notes.get(axis, "") if c == "proposed" else "",
                             "claim": f.checkable(f"max_{axis}_error_m", c)})
            rows.append({"section": "4.1", "scenario": f.row_label,
                         "metric": f"settling of z to {scn.settle_band_m} m after fault, s", "controller": c,
                         "thesis": "faster with the proposed controller (Fig. 4.3/4.8)",
                         "ours": (round(m["settling_z_s"], 2) if math.isfinite(m["settling_z_s"])
                                  else f"not within {scn.settle_band_m} m at the end ({scn.duration_s:g} s)"),
                         "note": notes.get("settling", "") if c == "proposed" else "",
                         "claim": f.checkable("settling_z_s", c)})
            rows.append({"section": "4.1", "scenario": f.row_label, "metric": "PWM range (limits [0, 0.05])",
                         "controller": c, "thesis": "within [0, 0.05] (Fig. 4.6/4.11)",
                         "ours": f"[{m['pwm_min']:.4f}, {m['pwm_max']:.4f}]", "claim": f.checkable("pwm_range", c)})
            rows.append({"section": "4.1", "scenario": f.row_label, "metric": "crashed", "controller": c,
                         "thesis": "no", "ours": "yes" if m["crashed"] else "no", "claim": f.checkable("crashed", c)})
        if "proposed" in mets:
            rows.append({"section": "4.1", "scenario": f.row_label, "metric": "largest gain factor K_bar / K",
                         "controller": "proposed", "thesis": None, "ours": round(mets["proposed"]["gain_factor_max"], 3)})
    return rows
