"""quad-fuzzy's compiled twin (:class:`CompiledQuadFuzzy` on :mod:`uvpilot.kernels.quad_fuzzy`) against the reference
:class:`QuadFuzzy`: the fuzzy inference kernel on hand-computed points, the projection of the EKF on a hand-computed
case, the law on the three shipped 4.1 scenarios step by step (every diagnostic, the membership, the covariance and the
reference model the same), the three 4.1 missions flown in one kernel call (the rows, and the law's state left where the
reference's run leaves it), and no compile in the loop after the quadrotor's warm-up.

The kernel's products go through numba's BLAS and LAPACK calls (scipy's OpenBLAS) where the reference's go through
numpy's; with the same OpenBLAS routines they agree to the bit (they do where this was written), so the runs are
compared to 1e-12 (floats; flags exactly) as the trace twin tests are, which a different BLAS build rounding a sum
differently still passes, and the parts without a BLAS call (memberships, max-min, the projection) to the bit.

Default membership (:func:`default_membership`): input sets NL, NS, Z, PS, PL centred at -2, -1, 0, 1, 2 with
half-widths 1; output sets Z, S, M, B at 0, 1/3, 2/3, 1 with half-widths 1/3, so every output set has the area 1/3
and its centroid (109) at its modal point.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import uvpilot.shipped
from uvpilot.control.fuzzy_gain import (
    default_membership, fuzzy_output, fuzzy_output_jacobian, rule_activation, triangle_membership,
)
from uvpilot.control.quad_baseline import baseline_problem
from uvpilot.control.quad_fuzzy import QuadFuzzy
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.fdd.ekf_membership import MembershipEkfParams, project_membership
from uvpilot.kernels import quad_fuzzy as kz
from uvpilot.loading.catalogue import load_airframe
from uvpilot.loading.missions import load_mission
from uvpilot.loading.scenarios import load_scenario
from uvpilot.models.quadrotor import QuadrotorSim, SensorNoise, hover_state
from uvpilot.sitl.inprocess import run_mission
from uvpilot.sitl.trace import Trace
from uvpilot.vehicles.quadrotor.compiled_control import compiled_law_refusal, make_inner_controller
from uvpilot.vehicles.quadrotor.compiled_fuzzy import CompiledQuadFuzzy, fuzzy_params
from uvpilot.vehicles.quadrotor.compiled_pipeline import CompiledQuadGncPipeline
from uvpilot.vehicles.quadrotor.compiled_plant import CompiledQuadrotor
from uvpilot.vehicles.quadrotor.kind import QUADROTOR

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions"
FUZZY_MISSIONS = ("thesis/quad-4.1-scenario1.yaml", "thesis/quad-4.1-scenario2.yaml", "thesis/quad-4.1-scenario3.yaml")
FUZZY_SCENARIOS = ("4.1-scenario1", "4.1-scenario2", "4.1-scenario3")
P = load_airframe("thesis-4.1")
THETA0 = default_membership()
CONS = kz.rule_consequents()
THIRD = 1.0 / 3.0


@pytest.fixture(scope="module")
def gain(quad_synthesis_dir):
    return SynthesisCache(quad_synthesis_dir).tracking(baseline_problem(P))


def _winners(z_e: float, z_de: float) -> tuple[np.ndarray, np.ndarray]:
    mu_e = np.array([kz.membership(z_e, THETA0[3 * k + 2], THETA0[3 * k], THETA0[3 * k + 1]) for k in range(5)])
    mu_de = np.array([kz.membership(z_de, THETA0[15 + 3 * k + 2], THETA0[15 + 3 * k], THETA0[15 + 3 * k + 1])
                      for k in range(5)])
    return mu_e, mu_de


@pytest.mark.parametrize("z_e, z_de, mu_e, mu_de, w, t", [
    # |e| half-way between Z and PS, |de| half-way between NL and NS: the four rules (NL,Z)->Z, (NL,PS)->S,
    # (NS,Z)->S, (NS,PS)->M fire at min(0.5, 0.5) = 0.5; T = 0.5 (0 + 1/3 + 2/3) (1/3) / (0.5 * 3 * 1/3) = 1/3
    (0.5, -1.5, [0, 0, 0.5, 0.5, 0], [0.5, 0.5, 0, 0, 0], [0.5, 0.5, 0.5, 0.0], THIRD),
    # a quarter of the way from Z to PS, |de| on Z: (Z,Z)->M at min(1, 0.75) and (Z,PS)->M at 0.25; max 0.75, T = 2/3
    (0.25, 0.0, [0, 0, 0.75, 0.25, 0], [0, 0, 1, 0, 0], [0.0, 0.0, 0.75, 0.0], 2.0 * THIRD),
    # on the centres PS and PL: only (PL,PS)->B fires, T = 1; on NL and NL only (NL,NL)->Z, T = 0
    (1.0, 2.0, [0, 0, 0, 1, 0], [0, 0, 0, 0, 1], [0.0, 0.0, 0.0, 1.0], 1.0),
    (-2.0, -2.0, [1, 0, 0, 0, 0], [1, 0, 0, 0, 0], [1.0, 0.0, 0.0, 0.0], 0.0),
])
def test_the_inference_kernel_on_hand_computed_points(z_e, z_de, mu_e, mu_de, w, t) -> None:
    got_e, got_de = _winners(z_e, z_de)
    assert np.allclose(got_e, mu_e, atol=1e-15) and np.allclose(got_de, mu_de, atol=1e-15)
    assert kz.fuzzy_output(THETA0, z_e, z_de, CONS) == pytest.approx(t, abs=1e-15)
    # and the reference's own numbers to the bit: memberships (103), max-min (105), centroid (108), gradient
    ref_w, _ = rule_activation(got_e, got_de)
    assert np.allclose(ref_w, w, atol=1e-15)
    assert np.array_equal(triangle_membership(z_e, THETA0[2:15:3], THETA0[0:15:3], THETA0[1:15:3]), got_e)
    assert kz.fuzzy_output(THETA0, z_e, z_de, CONS) == pytest.approx(fuzzy_output(THETA0, z_e, z_de), abs=1e-15)
    jac = np.zeros(42)
    y = kz.fuzzy_output_jacobian(THETA0, z_e, z_de, CONS, 2.0, jac)
    y_ref, jac_ref = fuzzy_output_jacobian(THETA0, z_e, z_de)
    assert y == pytest.approx(y_ref, abs=1e-15) and np.allclose(jac, jac_ref, rtol=0.0, atol=1e-14)


def test_the_output_gradient_moves_the_output_as_predicted() -> None:
    # d T / d gamma_M at the second point above: only M is active (w = 0.75), so T = C_M = gamma_M and the gradient
    # on gamma_M is S_M w / (S_M w) = 1; on the Z centre of |e| (which wins the min): 0, T does not depend on it
    jac = np.zeros(42)
    kz.fuzzy_output_jacobian(THETA0, 0.25, 0.0, CONS, 2.0, jac)
    assert jac[30 + 3 * 2 + 2] == pytest.approx(1.0, abs=1e-15)
    assert jac[3 * 2 + 2] == 0.0


def test_no_rule_firing_gives_nan_and_the_scheduler_falls_back_to_the_baseline() -> None:
    # narrow every input set to a spike at its centre: between the centres nothing fires
    theta = THETA0.copy()
    theta[0:30:3] = theta[1:30:3] = 0.1
    assert math.isnan(kz.fuzzy_output(theta, 0.5, 0.5, CONS)) and math.isnan(fuzzy_output(theta, 0.5, 0.5))
    fp = np.zeros(kz.N_FP)
    fp[kz.F_ERROR_MAX:kz.F_ERROR_MAX + 6] = 4.0  # |e| = 2.5 -> z = -2 + 4 * 2.5 / 4 = 0.5
    fp[kz.F_GAIN_MIN:kz.F_GAIN_MIN + 3] = 1.0
    fp[kz.F_GAIN_MAX:kz.F_GAIN_MAX + 3] = 3.0
    gain, reg, fb = np.zeros(3), np.zeros(3), np.zeros(3)
    kz.scheduler_step(fp, CONS, np.tile(theta, (3, 1)), np.array([2.5, 0.0, math.nan]), np.array([2.5, 4.0, 0.0]),
                      gain, reg, fb)
    # channel 0: nothing fires; channel 1 on the centres |e| NL (z -2), |de| PL (z 2): (PL,NL)->M, T = 2/3 and the
    # factor 1 + 2/3 (3 - 1); channel 2: an input not finite
    assert fb.tolist() == [1.0, 0.0, 1.0]
    assert gain[0] == 1.0 and gain[2] == 1.0 and gain[1] == pytest.approx(1.0 + 2.0 * 2.0 / 3.0, abs=1e-15)


def test_the_projection_kernel_on_a_hand_computed_case() -> None:
    # the |e| centres -2, 1, 0, 1.5, 2 are out of order: pool-adjacent-violators pools 1 and 0 into 0.5;
    # then each half-width must reach the neighbouring centre (gaps 2.5, 0 -> 0.1, 1, 0.5) and the outer ones pass
    # the ends by 0.1: lower (1, 2.5, 1, 1, 1), upper (2.5, 1, 1, 1, 1) from half-widths all 1
    theta = THETA0.copy()
    theta[2:15:3] = [-2.0, 1.0, 0.0, 1.5, 2.0]
    ekf = MembershipEkfParams()
    fp = np.zeros(kz.N_FP)
    fp[kz.F_IN_HW_MIN], fp[kz.F_IN_HW_MAX] = ekf.input_half_width_min, ekf.input_half_width_max
    fp[kz.F_OUT_HW_MIN], fp[kz.F_OUT_HW_MAX] = ekf.output_half_width_min, ekf.output_half_width_max
    out = np.zeros(42)
    kz.project_membership(theta, fp, out)
    assert out[2:15:3].tolist() == [-2.0, 0.5, 0.5, 1.5, 2.0]
    assert out[0:15:3].tolist() == [1.0, 2.5, 1.0, 1.0, 1.0] and out[1:15:3].tolist() == [2.5, 1.0, 1.0, 1.0, 1.0]
    assert np.array_equal(out[15:], THETA0[15:])  # the rest was admissible
    assert np.array_equal(out, project_membership(theta, ekf))
    rng = np.random.default_rng(3)
    for _ in range(300):  # perturbed parameters: the reference's projection to the bit
        th = THETA0 + rng.normal(scale=0.4, size=42)
        kz.project_membership(th, fp, out)
        assert np.array_equal(out, project_membership(th, ekf))


def test_quad_fuzzy_has_its_twin(quad_synthesis_dir, caplog) -> None:
    assert compiled_law_refusal("quad-fuzzy") is None
    with caplog.at_level("WARNING"):
        ctl = make_inner_controller("quad-fuzzy", P, quad_synthesis_dir)
    assert type(ctl) is CompiledQuadFuzzy and "reference engine" not in caplog.text
    assert type(make_inner_controller("quad-fuzzy", P, quad_synthesis_dir, engine="reference")) is QuadFuzzy
    # the law's constants handed to the kernel: 0.5 m, 1 m/s (QuadFuzzyParams), K_min 1, K_max the rule's
    fp = fuzzy_params(ctl)
    assert fp[kz.F_ERROR_MAX:kz.F_ERROR_MAX + 3].tolist() == [0.5] * 3 and fp[kz.F_EKF_PERIOD] == 5.0
    assert fp[kz.F_GAIN_MAX:kz.F_GAIN_MAX + 3].tolist() == ctl.gain_max_factor.tolist()


def _close(a: np.ndarray, b: np.ndarray) -> bool:
    """Floats within 1e-12 with NaN where the other has NaN; anything else equal."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    if a.dtype.kind != "f":
        return bool(np.array_equal(a, b))
    nan = np.isnan(a)
    return bool(np.array_equal(nan, np.isnan(b)) and np.max(np.abs(a[~nan] - b[~nan]), initial=0.0) <= 1e-12)


def _same_diag(a: dict, b: dict, k: int) -> None:
    assert a.keys() == b.keys(), k
    for key in a:
        assert _close(a[key], b[key]), (k, key)


@pytest.mark.parametrize("name", FUZZY_SCENARIOS)
def test_the_law_on_each_shipped_scenario_step_by_step(name: str, gain) -> None:
    """The 4.1 scenario runner's world (QuadrotorSim, the file's faults and noise, the step reference), flown by the
    reference law; the compiled twin sees the same measurements: the same PWM and diagnostics at every step, and
    the same membership, EKF covariance, integrals and reference model at the end."""
    scn = load_scenario(name).params
    noise = None if scn.noise_variance is None else SensorNoise(scn.noise_variance, scn.dt_s, seed=scn.noise_seed)
    sim = QuadrotorSim(P, motor_faults=scn.faults(), noise=noise)
    start = hover_state(*scn.start_m)
    sim.reset(start)
    ref_law, com_law = QuadFuzzy(P, gain), CompiledQuadFuzzy(P, gain)
    ref_law.reset(start)
    com_law.reset(start)
    r = np.asarray(scn.reference, dtype=float)
    updates = changes = 0
    kappa = np.ones(3)
    n_steps = int(round(scn.duration_s / scn.dt_s))
    for k in range(n_steps):
        y = sim.measure()
        u_ref, d_ref = ref_law.step(scn.dt_s, y, r)
        u_com, d_com = com_law.step(scn.dt_s, y, r)
        assert _close(u_ref, u_com), k
        _same_diag(d_ref, d_com, k)
        updates += int(d_ref["ekf_updated"].any())
        changes += int(not np.array_equal(d_ref["gain_factor"], kappa))
        kappa = d_ref["gain_factor"]
        sim.step(u_ref, scn.dt_s)
        assert not sim.crashed()
    assert updates == n_steps // 5  # every fifth step (ekf_period_steps), every channel's inputs finite
    assert changes > 100  # the bumpless reset was exercised
    assert _close(ref_law.membership, com_law.membership)
    assert _close(ref_law.ekf.covariance, com_law.ekf.covariance)
    assert _close(ref_law.integral, com_law.integral)
    assert _close(ref_law._model, com_law._model) and ref_law._steps == com_law._steps
    assert not np.array_equal(ref_law.membership, np.tile(THETA0, (3, 1)))  # the EKF did retune


@pytest.mark.parametrize("name", FUZZY_MISSIONS)
def test_a_whole_mission_in_one_kernel_call_leaves_the_law_as_the_reference(name: str, quad_synthesis_dir) -> None:
    """The 4.1 mission flown by :meth:`CompiledQuadGncPipeline.fly` on the compiled plant (as ``uvpilot sim`` flies
    it) against the reference pipeline and plant step by step: the same rows, and the law's learned state (the
    membership, the covariance, the integrals, the reference model, the step count and gain factors) the same."""
    mission = load_mission(MISSIONS / name)
    params = QUADROTOR.load_params(QUADROTOR.params_name(mission))
    com_gnc = QUADROTOR.pipeline(params, mission, quad_synthesis_dir)
    com_plant = QUADROTOR.plant(params, mission.sim)
    assert type(com_gnc) is CompiledQuadGncPipeline and type(com_plant) is CompiledQuadrotor
    assert type(com_gnc.controller) is CompiledQuadFuzzy
    n_steps = int(math.floor(mission.sim.duration_s * 1000.0 / com_plant.dt_ms + 1e-9))
    trace = Trace(n_steps + 1, QUADROTOR.trace_columns())
    completed, reached = com_gnc.fly(com_plant, QUADROTOR.mission_route(mission), trace, n_steps)
    seen: list = []
    ref = run_mission(replace(mission, sim=replace(mission.sim, engine="reference")), cache_dir=quad_synthesis_dir,
                      observe=lambda plant, gnc, out: seen.append(gnc) if not seen else None)
    assert completed and ref.summary.completed and [p for p, _ in reached] == [0]
    assert len(trace) == len(ref.trace) > 3000
    for column in trace.names:
        assert _close(trace.column(column), ref.trace.column(column)), column
    a, b = seen[0].controller, com_gnc.controller
    assert type(a) is QuadFuzzy
    assert _close(a.membership, b.membership) and _close(a.ekf.covariance, b.ekf.covariance)
    assert _close(a.integral, b.integral) and _close(a._model, b._model)
    assert a._steps == b._steps > 3000 and _close(a._kappa, b._kappa)


_WARM_THEN_FLY = textwrap.dedent("""
    import importlib, json, pkgutil, sys
    from pathlib import Path
    from numba.core.registry import CPUDispatcher
    import uvpilot.kernels as pkg
    from uvpilot.kernels.warm import warm_quad_kernels
    from uvpilot.loading.missions import load_mission
    from uvpilot.sitl.inprocess import run_mission

    warm_quad_kernels()
    mods = [importlib.import_module("uvpilot.kernels." + m.name) for m in pkgutil.iter_modules(pkg.__path__)]
    kernels = {f"{m.__name__}.{k}": v for m in mods for k, v in vars(m).items() if isinstance(v, CPUDispatcher)}
    before = {k: len(v.signatures) for k, v in kernels.items()}
    mission = load_mission(Path(sys.argv[1]))
    run_mission(mission, cache_dir=sys.argv[2])  # the whole run in one kernel call
    seen = []
    run_mission(mission, cache_dir=sys.argv[2], observe=lambda p, g, o: seen.append(type(g.controller).__name__))
    gained = {k: len(v.signatures) - before[k] for k, v in kernels.items() if len(v.signatures) != before[k]}
    print(json.dumps({"gained": gained, "law": seen[0]}))
""")


def test_after_the_warm_up_a_quad_fuzzy_run_compiles_nothing(quad_synthesis_dir) -> None:
    # in a fresh process: warm the quadrotor's kernels, then fly a 4.1 mission whole and step by step; no kernel may
    # gain a signature (the exact call types were warmed)
    r = subprocess.run([sys.executable, "-c", _WARM_THEN_FLY, str(MISSIONS / FUZZY_MISSIONS[2]),
                        str(quad_synthesis_dir)], capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout.splitlines()[-1]) == {"gained": {}, "law": "CompiledQuadFuzzy"}
