"""The compiled twin of the 3.2 laws (sf-controller-1..5; uvpilot/kernels/sf_control.py) against the reference
(:class:`uvpilot.control.tracking.SfTracking` in :class:`uvpilot.vehicles.usv.pipeline.GncPipeline`).

Every shipped Serret-Frenet mission with each of the five laws of Table 3.3, on both engines: the whole run's
trace (every column within 1e-12; each engine's own plant, with the missions' sway disturbance) and, step for
step in the same two runs (their observer), the command to the bit, every diagnostic and the disturbance
telemetry within 1e-12; and each mission in one call of the whole-run kernel. The kernel's observer products
go through the same BLAS calls as numpy's and its QP is the closed form line by line, so in practice every number
is bit-equal; 1e-12 is above the last place of any of them (rad, m, N m) and far below any physical meaning. Then the fallbacks: a NaN navigation state in
the middle of a run (both hold the last command and leave the law alone), and a NaN measurement reaching the
law itself (the law's own fallback: the last command held, the integral, observer and QP untouched).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import uvpilot.shipped
from uvpilot.control.params import SF_CONTROL_LAWS
from uvpilot.control.tracking import SfTracking, TrackingReference
from uvpilot.kernels import sf_control as ksf
from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.missions import load_mission
from uvpilot.models.signals import NavState
from uvpilot.sitl.inprocess import run_mission
from uvpilot.sitl.trace import Trace
from uvpilot.vehicles.usv.compiled_pipeline import CompiledGncPipeline, compiled_pipeline_refusal
from uvpilot.vehicles.usv.kind import USV
from uvpilot.vehicles.usv.pipeline import GncParams, GncPipeline
from uvpilot.vehicles.usv.plant import SimulatedUsv

MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions"
SF_MISSIONS = ["thesis/sf-scenario1.yaml", "thesis/sf-scenario2.yaml", "thesis/sf-scenario3.yaml"]
TOL = 1e-12


def _shipped_sf_missions() -> list[str]:
    """Every shipped mission whose law is a 3.2 one (by its file's text: fleets and other kinds included)."""
    return sorted(p.relative_to(MISSIONS).as_posix() for p in MISSIONS.rglob("*.yaml")
                  if "sf-controller" in p.read_text(encoding="utf-8"))


def _mission(name: str, law: str, engine: str | None = None):  # type: ignore[no-untyped-def]
    m = load_mission(MISSIONS / name)
    m = dataclasses.replace(m, control=dataclasses.replace(m.control, law=law))
    return m if engine is None else dataclasses.replace(m, sim=dataclasses.replace(m.sim, engine=engine))


def _same_trace(ref: Trace, com: Trace) -> None:
    """Every column of ``com`` within TOL of ``ref``'s, NaN where it is NaN."""
    for column in ref.names:
        a, b = ref.column(column), com.column(column)
        assert np.array_equal(np.isnan(a), np.isnan(b)), column
        both = ~np.isnan(a)
        assert np.max(np.abs(a[both] - b[both]), initial=0.0) <= TOL, column


def _close(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= TOL


def test_the_list_is_every_shipped_sf_mission() -> None:
    assert _shipped_sf_missions() == SF_MISSIONS


def _pipelines(name: str, law: str):  # type: ignore[no-untyped-def]
    mission = _mission(name, law)
    vessel = load_vessel(mission.vessel)
    gnc = GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control)
    assert compiled_pipeline_refusal(gnc) is None
    ref_p, com_p = GncPipeline(gnc), CompiledGncPipeline(gnc)
    ref_v, com_v = SimulatedUsv(vessel, mission.sim), SimulatedUsv(vessel, mission.sim)
    route = USV.mission_route(mission)
    ref_p.start(route, ref_v.nav())
    com_p.start(route, com_v.nav())
    return mission, ref_p, com_p, ref_v, com_v


def _same_outputs(k: int, a, b, fa: dict, fb: dict) -> None:  # type: ignore[no-untyped-def,type-arg]
    assert a.command == b.command, k
    assert a.nav_valid == b.nav_valid, k
    assert _close(a.tau_u_n, b.tau_u_n) and _close(a.tau_r_nm, b.tau_r_nm), k
    assert a.diag.keys() == b.diag.keys(), k
    assert all(_close(a.diag[key], b.diag[key]) for key in a.diag), (k, a.diag, b.diag)
    assert fa.keys() == fb.keys() == {"DST_YAW", "DST_SWAY"} and all(_close(fa[key], fb[key]) for key in fa), k


def _same_step(k: int, a, b, ref_p, com_p) -> None:  # type: ignore[no-untyped-def]
    _same_outputs(k, a, b, ref_p.fault_estimates(), com_p.fault_estimates())


#: the mission the whole-run kernel test flies with each law
WHOLE_RUN_MISSION = "thesis/sf-scenario1.yaml"


@pytest.fixture(scope="module")
def reference_runs() -> dict:  # type: ignore[type-arg]
    """The reference engine's runs of WHOLE_RUN_MISSION by law, flown by the step-by-step test and read
    again by the whole-run one (the observer only reads, so the run is the one an unobserved run flies)."""
    return {}


@pytest.mark.parametrize("law", SF_CONTROL_LAWS)
@pytest.mark.parametrize("name", SF_MISSIONS)
def test_a_3_2_mission_flies_as_the_reference_step_by_step_with_its_diagnostics(name: str, law: str,
                                                                                 reference_runs) -> None:
    """One run on each engine: each step's command to the bit, every diagnostic and the disturbance telemetry
    within 1e-12 (seen by the run's observer), then the whole trace and the waypoint times."""
    def recorder(steps: list) -> object:  # type: ignore[type-arg]
        def observe(plant, pipeline, out) -> None:  # type: ignore[no-untyped-def]
            steps.append((out, pipeline.fault_estimates()))
        return observe

    ref_steps: list = []  # type: ignore[type-arg]
    com_steps: list = []  # type: ignore[type-arg]
    ref = run_mission(_mission(name, law, "reference"), observe=recorder(ref_steps))
    com = run_mission(_mission(name, law, "compiled"), observe=recorder(com_steps))
    if name == WHOLE_RUN_MISSION:
        reference_runs[law] = ref
    assert len(ref_steps) == len(com_steps) > 5000
    u_ad = saturated = 0
    for k, ((a, fa), (b, fb)) in enumerate(zip(ref_steps, com_steps)):
        _same_outputs(k, a, b, fa, fb)
        if "sf_u_ad_rad" in b.diag:
            u_ad += b.diag["sf_u_ad_rad"] != 0.0
            saturated += b.diag["sf_saturated"] != 0.0
    # the compensating input is in use exactly for the laws with an estimator (2, 3, 4), the holds only bite
    # for the constrained ones (1, 2, 3; 4 and 5 have none)
    assert (u_ad > 0) == (law in ("sf-controller-2", "sf-controller-3", "sf-controller-4"))
    if law in ("sf-controller-4", "sf-controller-5"):
        assert saturated == 0
    assert ref.trace.names == com.trace.names and len(ref.trace) == len(com.trace) > 5000
    _same_trace(ref.trace, com.trace)
    assert ref.reached_at_s == com.reached_at_s


def test_nothing_is_estimated_before_the_first_step() -> None:
    _, _, com_p, _, _ = _pipelines("thesis/sf-scenario1.yaml", "sf-controller-3")
    assert all(math.isnan(v) for v in com_p.fault_estimates().values())


def test_a_nan_navigation_state_holds_the_command_on_both_engines() -> None:
    """At step 3000 (60 s, as the disturbance starts) the navigation is NaN: both pipelines hold the last command
    (nav_valid 0) and do not step the law, and the run goes on the same on both."""
    mission, ref_p, com_p, ref_v, com_v = _pipelines("thesis/sf-scenario1.yaml", "sf-controller-3")
    held = None
    for k in range(4000):
        nav_r, nav_c = ref_v.nav(), com_v.nav()
        if k == 3000:
            nav_r = dataclasses.replace(nav_r, yaw_rad=math.nan)
            nav_c = dataclasses.replace(nav_c, yaw_rad=math.nan)
        a, b = ref_p.step(nav_r, ref_v.dt_s), com_p.step(nav_c, com_v.dt_s)
        assert a.command == b.command and a.nav_valid == b.nav_valid == (k != 3000), k
        if k == 2999:
            held = b.command
        if k == 3000:
            assert b.command == held and b.diag == {"nav_valid": 0.0}
        else:
            _same_step(k, a, b, ref_p, com_p)
        ref_v.step(a.command)
        com_v.step(b.command)


def test_a_nan_measurement_makes_the_law_hold_its_command_as_the_reference() -> None:
    """The law's own fallback (SfController.step on a non-finite measurement), kernel against reference: a NaN
    cross-track error at one step returns the last command, flags ``sf_fallback``, keeps the last step's normal
    and added input and estimate in the diagnostics, and leaves the integral, observer and QP as they were (the
    steps after it agree with the reference's)."""
    mission = load_mission(MISSIONS / "thesis/sf-scenario1.yaml")
    vessel = load_vessel(mission.vessel)
    tracking = SfTracking(vessel, mission.control, "controller-3")
    dt_s = 0.02
    p = ksf.sf_params(tracking, dt_s)
    s = ksf.sf_state()
    ksf.sf_reset(p, s)
    d = np.zeros(ksf.N_DIAG)
    rng = np.random.default_rng(3)
    for k in range(60):
        xtrack = math.nan if k == 40 else 0.3 * math.sin(0.1 * k) + 0.02 * rng.standard_normal()
        yaw = 0.2 * math.cos(0.05 * k)
        nav = NavState(t_s=k * dt_s, north_m=0.0, east_m=0.0, down_m=0.0, vn_mps=0.1 * math.cos(yaw),
                       ve_mps=0.1 * math.sin(yaw) + 0.01, vd_mps=0.0, roll_rad=0.0, pitch_rad=0.0, yaw_rad=yaw,
                       roll_rate_rad_s=0.0, pitch_rate_rad_s=0.0, yaw_rate_rad_s=0.01 * math.sin(0.3 * k))
        ref = TrackingReference(heading_cmd_rad=0.0, speed_cmd_mps=0.1, xtrack_m=xtrack, path_angle_rad=0.05,
                                curvature_per_m=0.0)
        before = s.copy()
        _, tau_r, diag = tracking.step(dt_s, nav, ref)
        tau_r_k = ksf.sf_step(p, s, dt_s, xtrack, 0.05, nav.yaw_rad, nav.yaw_rate_rad_s, nav.vn_mps, nav.ve_mps, d)
        assert d[ksf.D_DIVERGED] == 0.0
        assert _close(tau_r, tau_r_k), k
        for i, key in enumerate(ksf.DIAG_KEYS):
            assert _close(diag[key], float(d[i])), (k, key, diag[key], d[i])
        if k == 40:
            assert diag["sf_fallback"] == 1.0 and d[ksf.D_FALLBACK] == 1.0
            assert diag["sf_u_c_rad"] == tracking.law._u_prev  # the held command
            law_part = [i for i in range(ksf.N_STATE) if not ksf.SS_RUD_POS <= i <= ksf.SS_RUD_T]
            np.testing.assert_array_equal(s[law_part], before[law_part])  # integral, observer, QP untouched
        else:
            assert d[ksf.D_FALLBACK] == 0.0
    assert tracking.law.diagnostics()["w_hat"].tolist() == s[ksf.SS_WC:ksf.SS_WC + 2].tolist()


@pytest.mark.parametrize("law", SF_CONTROL_LAWS)
def test_the_whole_run_kernel_flies_a_3_2_law_as_the_reference(law: str, reference_runs) -> None:
    """sf-scenario1 with its sway disturbance: the compiled plant takes the run, so ``uvpilot sim``'s compiled
    engine flies it in one call of the whole-run kernel (uvpilot/kernels/usv_loop.py); every trace column agrees
    with the reference's within 1e-12, and the disturbance telemetry after the run with the last step's
    estimate."""
    from uvpilot.vehicles.usv.compiled_plant import CompiledUsv, compiled_plant_refusal

    mission = _mission(WHOLE_RUN_MISSION, law)  # its disturbance included
    assert mission.sim.disturbances and compiled_plant_refusal(mission.sim) is None
    ref = reference_runs.get(law) or run_mission(_mission(WHOLE_RUN_MISSION, law, "reference"))
    com = run_mission(dataclasses.replace(mission, sim=dataclasses.replace(mission.sim, engine="compiled")))
    assert ref.trace.names == com.trace.names and len(ref.trace) == len(com.trace) > 5000
    _same_trace(ref.trace, com.trace)
    assert ref.reached_at_s == com.reached_at_s
    # the whole run in one call: the pipeline's fly() takes a compiled plant and these columns
    vessel = load_vessel(mission.vessel)
    pipeline = CompiledGncPipeline(GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control))
    plant = CompiledUsv(vessel, mission.sim)

    trace = Trace(len(ref.trace) + 1, USV.trace_columns())
    flown = pipeline.fly(plant, USV.mission_route(mission), trace, len(ref.trace))
    assert flown is not None and len(trace) == len(ref.trace)
    _same_trace(ref.trace, trace)
    w = pipeline.fault_estimates()
    assert w.keys() == {"DST_YAW", "DST_SWAY"}
    if law in ("sf-controller-1", "sf-controller-5"):
        assert w == {"DST_YAW": 0.0, "DST_SWAY": 0.0}  # no estimator: the law reports zeros
    else:
        assert all(math.isfinite(v) for v in w.values())


def test_the_kernels_qp_is_the_closed_form_to_the_bit() -> None:
    """:func:`uvpilot.kernels.sf_control.slack_qp` against :func:`uvpilot.control.exact_qp.solve_slack_qp` on random
    instances of every active set (a box of width 0 among them, and c1 = 0): the same u, slack and codes."""
    from uvpilot.control.exact_qp import solve_slack_qp

    rng = np.random.default_rng(12)
    seen = set()
    for _ in range(2000):
        a = 10.0 ** rng.uniform(-2.0, 1.0)
        args = (a, rng.uniform(-2.0, 2.0) * a, 10.0 ** rng.uniform(0.0, 4.0), 10.0 ** rng.uniform(-2.0, 4.0),
                rng.uniform(-0.6, 0.6), 0.0 if rng.random() < 0.05 else rng.uniform(-1.0, 1.0),
                rng.uniform(0.05, 0.4))
        lo = rng.uniform(-1.5, 0.5)
        hi = lo if rng.random() < 0.05 else lo + rng.uniform(0.0, 2.0)
        ref = solve_slack_qp(*args, lo, hi)
        assert ksf.slack_qp(*args, lo, hi) == (ref.u, ref.slack, ref.box_code, ref.yaw_code)
        seen.add((ref.box_code, ref.yaw_code))
    assert {b for b, _ in seen} == {0, 1, 2, 3} and {y for _, y in seen} == {0, 1, 2}
