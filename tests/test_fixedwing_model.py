"""The fixed-wing model of thesis chapter 5 against hand-computed numbers (uvpilot.models.fixedwing)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.errors import ConfigError
from uvpilot.loading.catalogue import load_fixedwing_airframe
from uvpilot.models.fixedwing import FixedWingSim, SurfaceFault, Surfaces, planar_step

DT = 0.02


@pytest.fixture(scope="module")
def airframe():
    return load_fixedwing_airframe("thesis-5.3")


def test_the_g_over_v_entry_is_the_trim_speed(airframe) -> None:
    # the beta row's bank-angle coefficient of a level trim is g / V
    assert airframe.a_lat[0, 3] == pytest.approx(airframe.gravity_mps2 / airframe.trim_speed_mps, rel=1e-3)


def test_short_period_and_phugoid_against_their_approximations(airframe) -> None:
    a = airframe.a_long
    ev = np.linalg.eigvals(a)
    sp = ev[np.argmax(np.abs(ev))]
    ph = ev[np.argmin(np.abs(ev))]
    # short period (alpha, q alone): s^2 - (a22 + a33) s + a22 a33 - a23 a32
    w_sp = math.sqrt(a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])  # sqrt(18.33 + 137.40) = 12.48 rad/s
    z_sp = -(a[1, 1] + a[2, 2]) / (2 * w_sp)  # 8.568 / 24.96 = 0.343
    assert abs(sp) == pytest.approx(w_sp, rel=0.01)
    assert -sp.real / abs(sp) == pytest.approx(z_sp, rel=0.01)
    # phugoid (Lanchester with Z_u): w^2 = -g Z_u / V = 9.81 * 0.0016, zeta = -X_u / (2 w)
    w_ph = math.sqrt(-airframe.gravity_mps2 * a[1, 0])  # 0.1253 rad/s
    assert abs(ph) == pytest.approx(w_ph, rel=0.03)
    assert -ph.real / abs(ph) == pytest.approx(-a[0, 0] / (2 * w_ph), rel=0.05)


def test_the_printed_heading_row_gives_an_unstable_root_and_the_bank_row_does_not(airframe) -> None:
    printed = np.array(airframe.a_lat)
    printed[3] = [0.0, 0.0, 1.0, 0.0]  # the thesis's fourth row, read as psi' = r
    assert np.max(np.linalg.eigvals(printed).real) == pytest.approx(0.0712, abs=1e-3)
    ev = np.linalg.eigvals(airframe.a_lat)
    assert np.max(ev.real) < -0.05  # spiral -0.0696, roll -9.91, dutch roll -0.55 +- 9.78j
    A, _ = airframe.state_matrices()
    full = np.sort_complex(np.linalg.eigvals(A))
    assert np.sum(np.abs(full) < 1e-12) == 1  # the heading is the one free integrator


def test_a_steady_coordinated_turn_turns_at_g_tan_phi_over_v(airframe) -> None:
    # beta = p = 0 and a yaw rate r: the beta, p and r rows solve for phi, aileron and rudder
    a, b = airframe.a_lat, airframe.b_lat
    r = 0.02  # rad/s
    m = np.array([[a[0, 3], b[0, 0], b[0, 1]], [a[1, 3], b[1, 0], b[1, 1]], [a[2, 3], b[2, 0], b[2, 1]]])
    phi, _, _ = np.linalg.solve(m, -r * a[:3, 2])
    # 1.6 % off: the beta row has -0.996 r (not -r) and a rudder side force 0.244 delta_r
    assert r == pytest.approx(airframe.gravity_mps2 * math.tan(phi) / airframe.trim_speed_mps, rel=0.02)
    # and the sampled model keeps that turn: psi grows at r
    sim = FixedWingSim(airframe, DT)
    x_a = np.linalg.solve(m, -r * a[:3, 2])
    sim.x[4:8] = [0.0, 0.0, r, x_a[0]]
    for k in range(100):
        sim.step(k * DT, np.array([0.0, 0.0, x_a[1], x_a[2]]))
    assert sim.x[8] == pytest.approx(r * 100 * DT, rel=1e-6)


def test_the_kinematics_229_fly_a_circle_of_radius_v_over_omega() -> None:
    v, w = 139.0, 0.04
    radius = v / w
    n, e, chi = 0.0, 0.0, 0.0
    centre = np.array([0.0, radius])  # a right turn from north: the centre is to the east
    steps = int(round(2 * math.pi / w / DT))
    for _ in range(steps):
        n, e = planar_step(n, e, chi, v, w, DT)
        chi += w * DT
        assert math.hypot(n - centre[0], e - centre[1]) == pytest.approx(radius, abs=1e-6)
    assert chi == pytest.approx(2 * math.pi, rel=1e-3)


def test_a_rate_limit_slews_at_exactly_its_rate(airframe) -> None:
    s = Surfaces(airframe)
    rate = airframe.rate_limit_rad_s[0]  # elevator, 60 deg/s
    for k in range(1, 11):
        u = s.step(DT, k * DT, np.array([math.radians(25.0), 0.0, 0.0, 0.0]))
        assert u[0] == pytest.approx(k * rate * DT, abs=1e-12)
    for _ in range(50):
        u = s.step(DT, 1.0, np.array([1.0, 0.0, 0.0, 0.0]))
    assert u[0] == pytest.approx(math.radians(25.0), abs=1e-12)  # (238): held at the limit


def test_a_stuck_surface_holds_its_value_and_floating_outage_loe_act_as_234(airframe) -> None:
    faults = [SurfaceFault("aileron", "stuck", 0.5, value=math.radians(20.0)),
              SurfaceFault("rudder", "stuck", 0.5), SurfaceFault("elevator", "floating", 0.5),
              SurfaceFault("throttle", "loe", 0.5, value=0.25)]
    s = Surfaces(airframe, faults)
    cmd = np.full(4, math.radians(10.0))
    for k in range(25):
        s.step(DT, k * DT, cmd)  # 0.48 s: every actuator at 10 deg, healthy
    held = s.step(DT, 25 * DT, cmd)[3]  # t = 0.5 s: the first step the faults are active
    assert held == pytest.approx(math.radians(10.0), abs=1e-15)
    for k in range(26, 200):
        u = s.step(DT, k * DT, -cmd * math.sin(k))
        assert u[2] == pytest.approx(math.radians(20.0), abs=1e-15)  # stuck at its value
        assert u[3] == held  # stuck where it was
        assert u[0] == 0.0  # floating: no deflection about trim
        assert u[1] == pytest.approx(0.75 * s.position[1], abs=1e-15)
    s2 = Surfaces(airframe, [SurfaceFault("rudder", "outage", 0.0)])
    assert s2.step(DT, 0.0, cmd)[3] == 0.0
    assert not s2.powered(0.0)[3] and s2.powered(0.0)[2]


def test_a_bad_airframe_names_file_line_and_field(tmp_path) -> None:
    text = (load_fixedwing_airframe.__module__ and
            open(__import__("uvpilot.shipped", fromlist=["x"]).fixedwing_airframe_file("thesis-5.3")).read())
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("  - [ 0.0,     0.0,     1.0,    0.0]\n", "  - [ 0.0,     0.0,     1.0]\n"))
    with pytest.raises(ConfigError, match=r"bad\.yaml:\d+: a_long\[3\]: expected a row of 4 numbers, got 3"):
        load_fixedwing_airframe(str(bad))
