"""The compiled twin of the 4.4 laws (lpv-ftc, lpv-lqr; uvpilot/kernels/lpv_ftc.py) against the reference
(:class:`uvpilot.control.tracking.LpvFtcTracking` in :class:`uvpilot.vehicles.usv.pipeline.GncPipeline`).

Every shipped 4.4 mission flies the same trace on both engines (tests/test_compiled_twin.py, whole runs); here
the same missions step for step: the command to the bit, and every diagnostic of the law and the fault
telemetry (the two effectiveness estimates, the mass estimate, detection and isolation) within 1e-12. The
kernel sums the law's and the observer's small matrix products left to right where numpy's BLAS may group
them otherwise, so those agree to a few units in the last place (1e-12 is well above that, and well below any
physical meaning: 1e-12 kg, 1e-12 of full effectiveness), and the flags exactly. Then online re-synthesis on
both engines: the same settle time, the same new gain and integrals at the switch, the same trace after.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path

import numpy as np
import pytest

import uvpilot.shipped
from test_resynthesis_mission import DELAY_S, FAULT_START_S, MISSION
from uvpilot.control.lpv_design import design
from uvpilot.kernels.lpv_ftc import py_remainder
from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.missions import load_mission
from uvpilot.sitl.inprocess import run_mission
from uvpilot.vehicles.resynthesis import ResynthesisRequest
from uvpilot.vehicles.usv.compiled_pipeline import CompiledGncPipeline, compiled_pipeline_refusal
from uvpilot.vehicles.usv.compiled_plant import CompiledUsv
from uvpilot.vehicles.usv.kind import USV
from uvpilot.vehicles.usv.pipeline import GncParams, GncPipeline

MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions" / "thesis"
LPV_MISSIONS = ["lpv-scenario1.yaml", "lpv-scenario1-lqr.yaml", "lpv-scenario2.yaml", "lpv-scenario2-lqr.yaml"]
TOL = 1e-12


def _close(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= TOL


def test_the_kernels_remainder_is_pythons() -> None:
    """The heading error is ``math.remainder(psi - psi_r, 2 pi)`` (exact, ties to the even multiple): 3 = 2 * 2 - 1
    and 5 = 2 * 2 + 1 are the two ties of y = 2, and angles of several turns either side."""
    assert (py_remainder(3.0, 2.0), py_remainder(5.0, 2.0), py_remainder(-3.0, 2.0)) == (-1.0, 1.0, 1.0)
    for x in np.linspace(-20.0, 20.0, 4001):
        assert py_remainder(float(x), 2 * math.pi) == math.remainder(float(x), 2 * math.pi), x


def test_the_kernels_numbers_refuse_an_observer_scheduled_on_another_box() -> None:
    """The kernel schedules the fault observer's gains on the design's box: an observer built with the weights of
    another box (the same corners, another object, so no guarantee they stay the same) is refused, not packed."""
    from uvpilot.control.lpv_ftc import BoundingBox
    from uvpilot.fdd.lpv_fault_observer import LpvFaultObserver
    from uvpilot.kernels.lpv_ftc import lpv_params, lpv_params_of

    mission = load_mission(MISSIONS / LPV_MISSIONS[0])
    vessel = load_vessel(mission.vessel)
    tracking = GncPipeline(GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control)).controller
    box = tracking.design.box
    assert np.isfinite(lpv_params(tracking, vessel)).all()  # on its own box: packed
    own = tracking.observer
    other = LpvFaultObserver(own.params, tracking.design.model.matrices,
                             np.array([tracking.design.model.matrices(v)[0] for v in box.vertices()]),
                             BoundingBox(box.lower, box.upper).weights)
    with pytest.raises(ValueError, match="three-parameter box"):
        lpv_params_of(tracking.law, tracking.mass_estimator, other, box, vessel.steering.moment_per_unit)


@pytest.mark.parametrize("name", LPV_MISSIONS)
def test_a_4_4_mission_steps_as_the_reference_with_its_diagnostics_and_fault_telemetry(name: str) -> None:
    mission = load_mission(MISSIONS / name)
    vessel = load_vessel(mission.vessel)
    gnc = GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control)
    assert compiled_pipeline_refusal(gnc) is None
    ref_p, com_p = GncPipeline(gnc), CompiledGncPipeline(gnc)
    ref_v, com_v = CompiledUsv(vessel, mission.sim), CompiledUsv(vessel, mission.sim)
    route = USV.mission_route(mission)
    assert com_p.fault_estimates().keys() == ref_p.fault_estimates().keys()
    ref_p.start(route, ref_v.nav())
    com_p.start(route, com_v.nav())
    telemetry = []
    for k in range(int(mission.sim.duration_s / mission.sim.dt_s)):
        a, b = ref_p.step(ref_v.nav(), ref_v.dt_s), com_p.step(com_v.nav(), com_v.dt_s)
        assert a.command == b.command, k
        assert _close(a.tau_u_n, b.tau_u_n) and _close(a.tau_r_nm, b.tau_r_nm), k
        assert a.diag.keys() == b.diag.keys(), k
        assert all(_close(a.diag[key], b.diag[key]) for key in a.diag), (k, a.diag, b.diag)
        fa, fb = ref_p.fault_estimates(), com_p.fault_estimates()
        assert fa.keys() == fb.keys() and all(_close(fa[key], fb[key]) for key in fa), (k, fa, fb)
        assert {key: v for key, v in fa.items() if key[:4] in ("DET_", "ISO_")} == \
            {key: v for key, v in fb.items() if key[:4] in ("DET_", "ISO_")}, k
        telemetry.append(fb)
        if not ref_p.active:
            break
        ref_v.step(a.command)
        com_v.step(b.command)
    assert not com_p.active and len(telemetry) > 1500  # both flew the whole route (18.7 s or more at 100 Hz)
    dt_s = mission.sim.dt_s
    if "scenario2" in name:
        # the rudder at 50 % from 4 s: its estimate leaves the 0.25 detect band within a second and detection
        # holds it for hold_s = 1 s more, so DET_RUD (and ISO_RUD, the only channel detected) comes on in (5, 6) s;
        # the estimate ends within 0.05 of the true 0.5; the thrust channel is never detected
        on = next(k for k, f in enumerate(telemetry) if f["DET_RUD"] == 1.0) * dt_s
        assert 5.0 < on < 6.0
        assert all(f["ISO_RUD"] == f["DET_RUD"] and f["DET_THR"] == 0.0 for f in telemetry)
        assert abs(telemetry[-1]["FTC_E_RUD"] - 0.5) <= 0.05
    else:
        # 63.8 kg on board from the start, the design at 23.8 kg: the mass estimate moves most of the way there
        # (at steady speed (178) holds no more information about m), and nothing is detected
        assert 55.0 < telemetry[-1]["FTC_MASS"] <= 80.0
        assert all(f["DET_RUD"] == 0.0 and f["DET_THR"] == 0.0 for f in telemetry)


SCENARIO_FILES = sorted(p.stem for p in (Path(uvpilot.shipped.__file__).parent / "scenarios").glob("4.4-*.yaml"))


@pytest.mark.parametrize("name", SCENARIO_FILES)
def test_a_4_4_scenario_flies_the_same_on_both_engines(name: str) -> None:
    """Every shipped 4.4.4 scenario (the thesis's design model (178), uvpilot/experiments/lpv_scenario.py) with both
    of its controllers, the proposed scheduled law and the fixed K_st1, on the reference and on the kernels: the
    state, the command sent, the raw demand, the mass and effectiveness estimates within 1e-12 at every step,
    the fallback flags equal. The rudder-fault scenario also with a NaN measurement at 5 s, where both hold the
    last command and leave the estimates for that step."""
    from uvpilot.control.synthesis_cache import SynthesisCache
    from uvpilot.experiments.lpv_scenario import CONTROLLERS, design_for, run
    from uvpilot.loading.scenarios import load_scenario

    assert len(SCENARIO_FILES) == 5 and "4.4-scenario2" in SCENARIO_FILES
    scn = load_scenario(name).params
    des = design_for(scn, SynthesisCache().directory)
    for controller in CONTROLLERS:
        for nan_at_s in ((None, 5.0) if name == "4.4-scenario2" else (None,)):
            ref = run(scn, controller, des, nan_at_s=nan_at_s)
            com = run(scn, controller, des, nan_at_s=nan_at_s, engine="compiled")
            assert len(ref.x) == len(com.x) == round(scn.duration_s / scn.dt_s)
            for what in ("x", "cmd", "raw_cmd", "mass_hat_kg", "eff_hat"):
                a, b = np.asarray(getattr(ref, what), float), np.asarray(getattr(com, what), float)
                assert np.array_equal(np.isnan(a), np.isnan(b)), (controller, what)
                keep = ~np.isnan(a)
                assert np.max(np.abs(a[keep] - b[keep]), initial=0.0) <= TOL, (controller, nan_at_s, what)
            np.testing.assert_array_equal(np.asarray(ref.fallback), np.asarray(com.fallback))
            assert np.count_nonzero(np.asarray(com.fallback)) == (0 if nan_at_s is None else 1)


def _resynthesis_mission(tmp_path: Path, law: str, engine: str):  # type: ignore[no-untyped-def]
    path = tmp_path / "rudder-fault.yaml"
    path.write_text(MISSION)
    m = load_mission(path)
    return dataclasses.replace(m, control=dataclasses.replace(m.control, law=law),
                               sim=dataclasses.replace(m.sim, engine=engine))


@pytest.mark.parametrize("law", ["lpv-lqr", "lpv-ftc"])
def test_a_redesign_settles_and_switches_at_the_same_step_on_both_engines(tmp_path: Path, law: str) -> None:
    """The re-synthesis mission of tests/test_resynthesis_mission.py in process on each engine: the estimate settles
    at the same step, at the same level (to rounding), and the new gain flies from the same step; until then every
    trace column agrees within 1e-12. Each run solves its own design for its own level, and an LMI solve returns
    its gain to about 1e-9 (solver noise, not rounding: a level one unit in the last place away is another
    problem for the solver), and the closed loop carries that through the turns after it (a rudder command is
    rounded to float32 on the wire, so a difference of 1e-9 there is one of 3e-8 or none): after the switch every
    column agrees to 1e-4 (m, rad, m/s, normalised commands; measured: 3e-6 at most, on the steering command),
    not 1e-12. The next test hands both engines the same design."""
    ref = run_mission(_resynthesis_mission(tmp_path, law, "reference"))
    com = run_mission(_resynthesis_mission(tmp_path, law, "compiled"))
    [a], [b] = ref.resyntheses, com.resyntheses
    assert (a.request.law, a.request.t_s, a.in_use_t_s, a.error) == (b.request.law, b.request.t_s, b.in_use_t_s, None)
    assert abs(a.request.effectiveness - b.request.effectiveness) <= TOL
    assert b.request.t_s >= FAULT_START_S and 0 <= b.in_use_t_s - (b.request.t_s + DELAY_S) < 0.01 + 1e-9
    assert ref.trace.names == com.trace.names and len(ref.trace) == len(com.trace)
    switch = int(np.searchsorted(com.trace.column("t_s"), b.in_use_t_s))
    for column in ref.trace.names:
        x, y = ref.trace.column(column), com.trace.column(column)
        assert np.array_equal(np.isnan(x), np.isnan(y)), column
        before = ~np.isnan(x) & (np.arange(len(x)) < switch)
        after = ~np.isnan(x) & (np.arange(len(x)) >= switch)
        assert np.max(np.abs(x[before] - y[before]), initial=0.0) <= TOL, column
        assert np.max(np.abs(x[after] - y[after]), initial=0.0) <= 1e-4, column
    assert ref.summary.completed and com.summary.completed


@pytest.mark.parametrize("law", ["lpv-lqr", "lpv-ftc"])
def test_the_same_redesign_flies_the_same_on_both_engines(tmp_path: Path, law: str) -> None:
    """Both engines' pipelines side by side on one plant trajectory each; both offer the re-design at the same step,
    both are handed the one design solved for the reference's request half a second later (as the in-process run
    does): at the switch and after it the command is the same to the bit, the gain in use and the rescaled
    integrals within 1e-12, every diagnostic within 1e-12 (that the switch is bumpless is
    tests/test_resynthesis_mission.py's, which flies the default engine, the compiled one)."""
    mission = _resynthesis_mission(tmp_path, law, "compiled")
    vessel = load_vessel(mission.vessel)
    gnc = GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control)
    ref_p, com_p = GncPipeline(gnc), CompiledGncPipeline(gnc)
    ref_v, com_v = CompiledUsv(vessel, mission.sim), CompiledUsv(vessel, mission.sim)
    route = USV.mission_route(mission)
    ref_p.start(route, ref_v.nav())
    com_p.start(route, com_v.nav())
    due: tuple[float, object, object] | None = None
    switched_at = None
    for k in range(int(mission.sim.duration_s / mission.sim.dt_s)):
        nav_r, nav_c = ref_v.nav(), com_v.nav()
        if due is not None and nav_r.t_s >= due[0]:
            _, req, new_design = due
            ref_p.adopt_resynthesis(req, new_design)
            com_p.adopt_resynthesis(req, new_design)
            due, switched_at = None, k
        a, b = ref_p.step(nav_r, ref_v.dt_s), com_p.step(nav_c, com_v.dt_s)
        assert a.command == b.command, k
        assert all(_close(a.diag[key], b.diag[key]) for key in a.diag) and a.diag.keys() == b.diag.keys(), k
        law_r, law_c = ref_p.controller.law.state(), com_p.controller.law.state()
        assert (law_r.gain is None) == (law_c.gain is None), k
        if law_r.gain is not None:
            np.testing.assert_allclose(law_c.gain, law_r.gain, rtol=0, atol=TOL, err_msg=str(k))
        np.testing.assert_allclose(law_c.z, law_r.z, rtol=0, atol=TOL, err_msg=str(k))
        req_r, req_c = ref_p.take_resynthesis(), com_p.take_resynthesis()
        assert (req_r is None) == (req_c is None), k
        if req_r is not None:
            assert (req_r.t_s, req_r.law) == (req_c.t_s, req_c.law)
            assert abs(req_r.effectiveness - req_c.effectiveness) <= TOL
            due = (req_r.t_s + req_r.delay_s, req_r, req_r.solve())
        if not ref_p.active:
            break
        ref_v.step(a.command)
        com_v.step(b.command)
    assert switched_at is not None and not com_p.active
    np.testing.assert_array_equal(com_p._lpv_kv, ref_p.controller.law.gains.K)  # the new design's gains fly


def test_the_compiled_pipeline_refuses_a_redesign_for_another_law_and_keeps_its_gains() -> None:
    mission = load_mission(MISSIONS / "lpv-scenario2-lqr.yaml")
    vessel = load_vessel(mission.vessel)
    gnc = CompiledGncPipeline(GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control))
    plant = CompiledUsv(vessel, mission.sim)
    gnc.start(USV.mission_route(mission), plant.nav())
    for _ in range(50):
        plant.step(gnc.step(plant.nav(), plant.dt_s).command)
    kv, state = gnc._lpv_kv.copy(), gnc._lpv_s.copy()
    req = ResynthesisRequest("lpv-ftc", "RUD", 0.5, 2.0, 0.5, 0.0,
                             functools.partial(design, vessel.lpv, rudder_effectiveness=0.5))
    with pytest.raises(ValueError, match="does not fly lpv-ftc"):
        gnc.adopt_resynthesis(req, req.solve())
    np.testing.assert_array_equal(gnc._lpv_kv, kv)
    np.testing.assert_array_equal(gnc._lpv_s, state)


def test_uvpilot_sim_flies_a_4_4_mission_in_one_kernel_call_unless_it_redesigns(tmp_path: Path) -> None:
    """The whole-run kernel (``CompiledGncPipeline.fly``, :func:`uvpilot.kernels.usv_loop.fly`) takes the 4.4 laws:
    the rudder-fault mission is flown to its end in one call (its trace rows are the per-step twin's: the mission
    tests above and tests/test_compiled_twin.py compare them with the reference's). A run that re-designs goes
    step by step (the design is solved between two steps), so the call declines it and flies nothing."""
    from uvpilot.sitl.trace import Trace

    for mission, flies in ((load_mission(MISSIONS / "lpv-scenario2.yaml"), True),
                           (_resynthesis_mission(tmp_path, "lpv-ftc", "compiled"), False)):
        vessel = load_vessel(mission.vessel)
        gnc = CompiledGncPipeline(GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control))
        plant = CompiledUsv(vessel, mission.sim)
        n_steps = int(mission.sim.duration_s / mission.sim.dt_s)
        trace = Trace(n_steps + 1, USV.trace_columns())
        flown = gnc.fly(plant, USV.mission_route(mission), trace, n_steps)
        assert (flown is not None) == flies
        if flies:
            completed, reached = flown
            assert completed and [i for i, _ in reached] == [0, 1] and not gnc.active
            assert len(trace) > 1500 and gnc.fault_estimates()["DET_RUD"] == 1.0  # the 50 % rudder, detected
        else:
            assert len(trace) == 0
