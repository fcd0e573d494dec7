"""The LPV surge-steering model (178)-(184) against Table 4.3 and the thesis's vertex matrices."""

import math

import numpy as np
import pytest

from uvpilot.errors import MissionError
from uvpilot.models.lpv_usv import LpvUsvModel
from uvpilot.loading.catalogue import load_lpv_params


@pytest.fixture(scope="module")
def model():
    return LpvUsvModel(load_lpv_params())


@pytest.mark.parametrize("mass, a_u, b_u, a_r", [
    (23.8, -0.7225 / 25.8, 1 / 25.8, -(1.9 + 0.046 * 23.8) / 2.76),   # A_a1, B_a1: -0.028, 0.03876, -1.085
    (80.0, -0.7225 / 82.0, 1 / 82.0, -(1.9 + 0.046 * 80.0) / 2.76),   # A_a2, B_a2: -0.0088, 0.012195, -2.0217
])
def test_vertex_matrices_match_thesis(model, mass, a_u, b_u, a_r):
    s = model.augmented(*model.matrices_at(mass))
    assert s.A[2, 2] == pytest.approx(a_u, rel=1e-12)
    assert s.A[4, 4] == pytest.approx(a_r, rel=1e-12)
    assert s.B[2, 0] == pytest.approx(b_u, rel=1e-12)
    # B_r = 0.01028 per degree in the thesis -> per radian times 180/pi
    assert s.B[4, 1] * math.pi / 180 == pytest.approx(0.0284 / 2.76, rel=1e-12)
    assert s.A[0, 2] == -1 and s.A[1, 3] == -1 and s.A[3, 4] == 1
    assert np.array_equal(s.G[:2], np.eye(2)) and not s.G[2:].any()


def test_thesis_rounded_numbers(model):
    A, B = model.matrices_at(23.8)
    assert round(A[0, 0], 3) == -0.028 and round(B[0, 0], 5) == 0.03876 and round(A[2, 2], 3) == -1.085
    A, B = model.matrices_at(80.0)
    assert round(A[0, 0], 4) == -0.0088 and round(B[0, 0], 6) == 0.012195 and round(A[2, 2], 4) == -2.0217


def test_bounding_box_reproduces_matrices(model):
    from uvpilot.control.lpv_ftc import BoundingBox
    box = BoundingBox(*model.scheduling_box())
    delta = model.scheduling(41.3, 0.7)
    mu = box.weights(delta)
    A_mix = sum(w * model.matrices(v)[0] for w, v in zip(mu, box.vertices()))
    B_mix = sum(w * model.matrices(v)[1] for w, v in zip(mu, box.vertices()))
    A, B = model.matrices(delta)
    np.testing.assert_allclose(A_mix, A, atol=1e-14)
    np.testing.assert_allclose(B_mix, B, atol=1e-14)


def test_surge_step_response_is_first_order(model):
    # tau = d11 gives u_ss = 1 m/s and u(t) = 1 - exp(-d11 t / m11)
    x = np.zeros(3)
    for _ in range(1000):
        x = model.step(x, [0.7225, 0.0], 0.01, 23.8)
    assert x[0] == pytest.approx(1 - math.exp(-0.7225 * 10 / 25.8), abs=1e-9)


def test_rudder_effectiveness_halves_yaw_acceleration(model):
    full = model.derivative([0.5, 0, 0], [0, 0.2], 23.8, (1, 1))
    half = model.derivative([0.5, 0, 0], [0, 0.2], 23.8, (1, 0.5))
    assert half[2] == pytest.approx(0.5 * full[2]) and full[2] == pytest.approx(0.2 * 0.0284 * 180 / math.pi / 2.76)


def test_bad_file_names_line_and_field(tmp_path):
    f = tmp_path / "v.yaml"
    f.write_text("name: x\nm11_offset_kg: 2\nm33_kg: -1\n")
    with pytest.raises(MissionError, match=r"v.yaml:3: m33_kg"):
        load_lpv_params(str(f))
    f.write_text("name: x\nmass_kg: 2\n")
    with pytest.raises(MissionError, match="unknown key 'mass_kg'"):
        load_lpv_params(str(f))
