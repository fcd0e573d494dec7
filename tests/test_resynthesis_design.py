"""The 4.4 design for an estimated faulty rudder (uvpilot.control.lpv_design, rudder_effectiveness=l), and the
law taking it while it flies (LpvFtcController.retarget, LpvFtcTracking.adopt_resynthesis).

Theory (lpv_design's docstring): with D = diag(1, l), B_f = B D and the rudder weight put on the effective
deflection, R_f = D R D, the substitution Y_i -> D^-1 Y_i maps the LMIs (188)-(189) of the healthy box onto
the faulty one's term for term with X, Z and gamma unchanged. So the faulty design's vertex gains are the
healthy one's with the rudder row divided by l (0.5: doubled; 0.42: x 2.381), the thrust row the same, and
every vertex loop A_i + B_f K_f,i equals the healthy A_i + B K_i. Tolerances: relative 1e-6, far above the
interior-point solver's 1e-8 gap and far below any design difference of note.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from uvpilot.control.lpv_design import LpvDesign, design
from uvpilot.control.lpv_ftc import LpvFtcController, LpvFtcParams
from uvpilot.control.params import ControlParams
from uvpilot.control.tracking import LpvFtcTracking, make_controller
from uvpilot.loading.catalogue import load_vessel

V43 = load_vessel("thesis-4.3")
assert V43.lpv is not None
LPV = V43.lpv


@pytest.fixture(scope="module")
def healthy() -> LpvDesign:
    return design(LPV, rudder_effectiveness=1.0)  # the session's cache (tests/conftest.py)


@pytest.mark.parametrize("eff", [0.5, 0.42])
def test_the_faulty_design_asks_the_rudder_for_one_over_its_effectiveness(healthy: LpvDesign, eff: float) -> None:
    faulty = design(LPV, rudder_effectiveness=eff)
    assert faulty.box.n_params == 2 and faulty.box.n_vertices == 4  # the mass box only: l is known
    k0, kf = healthy.gains.K, faulty.gains.K
    np.testing.assert_allclose(kf[:, 0, :], k0[:, 0, :], rtol=1e-6, atol=1e-6 * np.abs(k0[:, 0, :]).max())
    np.testing.assert_allclose(kf[:, 1, :], k0[:, 1, :] / eff, rtol=1e-6, atol=1e-6 * np.abs(k0[:, 1, :]).max())
    assert faulty.gains.gamma == pytest.approx(healthy.gains.gamma, rel=1e-6)
    for i, v in enumerate(faulty.box.vertices()):
        a0 = healthy.model.augmented(*healthy.model.matrices([*v, 1.0]))
        af = faulty.model.augmented(*faulty.model.matrices([*v, eff]))
        closed0, closedf = a0.A + a0.B @ k0[i], af.A + af.B @ kf[i]
        np.testing.assert_allclose(closedf, closed0, atol=1e-6 * np.abs(closed0).max())
        assert np.linalg.eigvals(closedf).real.max() < 0
    # K_st1 is the lightest vertex, as in the thesis's design
    assert faulty.box.vertices()[faulty.kst1_index][1] == pytest.approx(LPV.mass_min_kg)


def test_the_thesis_design_is_unchanged_and_the_faulty_one_schedules_on_the_mass_only(healthy: LpvDesign) -> None:
    thesis = design(LPV)
    assert thesis.rudder_effectiveness is None and thesis.box.n_vertices == 8
    np.testing.assert_array_equal(thesis.scheduling(40.0, 0.6), thesis.model.scheduling(40.0, 0.6))
    np.testing.assert_array_equal(healthy.scheduling(40.0, 0.6), thesis.model.scheduling(40.0, 0.6)[:2])


@pytest.mark.parametrize("eff", [0.0, -0.2, 1.5, math.nan])
def test_an_effectiveness_outside_0_1_is_refused(eff: float) -> None:
    with pytest.raises(ValueError, match="rudder_effectiveness"):
        design(LPV, rudder_effectiveness=eff)


def _kst1(d: LpvDesign):  # type: ignore[no-untyped-def]
    return type(d.gains)(K=d.gains.K[d.kst1_index:d.kst1_index + 1], X=d.gains.X, gamma=d.gains.gamma,
                         solver=d.gains.solver)


def _err(x: np.ndarray, y_ref: np.ndarray) -> np.ndarray:
    return np.array([x[0] - y_ref[0], math.remainder(x[1] - y_ref[1], 2 * math.pi), x[2]])


def test_a_retarget_rescales_the_integrals_so_the_command_does_not_move() -> None:
    """Retargeted between two steps at the same state, the new gain with the rescaled integrals gives the old
    command (K_n,z z' + K_n,x e = K_o,z z + K_o,x e), so the next step's command is the old gain's to rounding,
    where a hard switch (the integrals kept) would move it by (K_n - K_o) x_a."""
    healthy, faulty = design(LPV), design(LPV, rudder_effectiveness=0.5)
    old, new = _kst1(healthy), _kst1(faulty)
    params = LpvFtcParams(input_limits=(1e3, 1e3), d11=LPV.d11)  # no clipping: the linear law alone
    a, b = LpvFtcController(params, old), LpvFtcController(params, old)
    dt_s, y_ref, x = 0.01, np.array([0.5, math.radians(45.0)]), np.array([0.45, 0.3, 0.05])
    for _ in range(200):  # both build the same integrals
        a.step(dt_s, x, y_ref)
        b.step(dt_s, x, y_ref)
    z = b.state().z
    b.retarget(new)
    e = _err(x, y_ref)
    k_old, k_new = old.K[0], new.K[0]
    np.testing.assert_allclose(k_new @ np.concatenate([b.state().z, e]), k_old @ np.concatenate([z, e]), rtol=1e-12,
                               atol=1e-12)
    hard = np.abs((k_new - k_old) @ np.concatenate([z, e]))
    ua, _ = a.step(dt_s, x, y_ref)
    ub, db = b.step(dt_s, x, y_ref)
    np.testing.assert_array_equal(db["K"], k_new)  # the new gain at once
    assert hard[1] > 1e-3  # a hard switch would move the rudder
    np.testing.assert_allclose(ub, ua, rtol=0, atol=1e-9 * float(np.abs(ua).max()))


def test_after_a_retarget_the_command_moves_by_the_gain_change_times_the_error_step() -> None:
    """The next step's command differs from the old gain's by (K_n,x - K_o,x) (e_next - e) exactly (no clip)."""
    healthy, faulty = design(LPV), design(LPV, rudder_effectiveness=0.42)
    old, new = _kst1(healthy), _kst1(faulty)
    params = LpvFtcParams(input_limits=(1e3, 1e3), d11=LPV.d11)
    a, b = LpvFtcController(params, old), LpvFtcController(params, old)
    dt_s, y_ref = 0.01, np.array([0.5, math.radians(45.0)])
    x1, x2 = np.array([0.45, 0.3, 0.05]), np.array([0.46, 0.31, 0.04])
    for ctrl in (a, b):
        for _ in range(50):
            ctrl.step(dt_s, x1, y_ref)
    b.retarget(new)
    ua, _ = a.step(dt_s, x2, y_ref)
    ub, _ = b.step(dt_s, x2, y_ref)
    want = (new.K[0][:, 2:] - old.K[0][:, 2:]) @ (_err(x2, y_ref) - _err(x1, y_ref))
    np.testing.assert_allclose(ub - ua, want, rtol=1e-9, atol=1e-12)


def test_a_scheduled_retarget_needs_the_scheduling_estimate() -> None:
    faulty = design(LPV, rudder_effectiveness=0.5)
    law = LpvFtcController(LpvFtcParams(input_limits=(2.0, 0.5), d11=LPV.d11), faulty.gains, faulty.box)
    with pytest.raises(ValueError, match="delta"):
        law.retarget(faulty.gains, faulty.box)
    assert law.gains is faulty.gains


@pytest.mark.parametrize("law", ["lpv-ftc", "lpv-lqr"])
def test_the_tracking_law_adopts_a_resynthesis_from_its_own_picklable_solve(law: str) -> None:
    ctrl = make_controller(V43, ControlParams(law=law))
    assert isinstance(ctrl, LpvFtcTracking)
    solve = ctrl.resynthesis_solve(0.5)
    solve = pickle.loads(pickle.dumps(solve))  # what a worker process receives
    new = solve()
    assert isinstance(new, LpvDesign) and new.rudder_effectiveness == 0.5
    ctrl.adopt_resynthesis(new)
    assert ctrl.design is new
    want = new.gains.K if law == "lpv-ftc" else new.gains.K[new.kst1_index:new.kst1_index + 1]
    np.testing.assert_array_equal(ctrl.law.gains.K, want)
    with pytest.raises(TypeError):
        ctrl.adopt_resynthesis("not a design")


def test_a_retarget_with_mismatched_gains_is_refused(healthy: LpvDesign) -> None:
    params = LpvFtcParams(input_limits=(2.0, 0.5), d11=LPV.d11)
    law = LpvFtcController(params, healthy.gains, healthy.box)
    with pytest.raises(ValueError, match="vertices"):
        law.retarget(healthy.gains, design(LPV).box, np.zeros(3))
    with pytest.raises(ValueError, match="exactly one gain"):
        law.retarget(healthy.gains, None)
    assert law.box is healthy.box  # nothing half-applied
