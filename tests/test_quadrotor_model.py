"""Quadrotor model (4)-(10): numbers by hand from Table 4.1 (m 1.4 kg, K_m 120 N, omega_m 15 rad/s,
L 0.25 m, C 1, I 0.03/0.03/0.04) and g = 9.81."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from uvpilot.control.synthesis import augment_actuator, augment_integral
from uvpilot.errors import ConfigError
from uvpilot.models.faults import FaultSpec
from uvpilot.shipped import AIRFRAMES
from uvpilot.models.quadrotor import (
    MOTOR_NAMES, BatteryDrain, ForceDisturbance, MotorBank, PayloadChange, QuadrotorSim, SensorNoise,
    actuator_augmented_model, derivatives, disturbance_matrix, from_nav_state, hover_linearization, hover_state,
    mixer_matrix, output_matrix, thrust_from_wrench, to_nav_state, wrench_from_thrust,
)
from uvpilot.loading.catalogue import load_airframe

P = load_airframe("thesis-4.1")
G = 9.81
HOVER_F = 1.4 * 9.81 / 4  # 3.4335 N
HOVER_PWM = HOVER_F / 120.0  # 0.0286125


def no_pwm_rate_limit(p=P):
    return replace(p, pwm_rate_limit_per_s=math.inf)


def jacobian(f, x0, h=1e-6):
    x0 = np.asarray(x0, dtype=float)
    cols = []
    for i in range(x0.size):
        e = np.zeros_like(x0)
        e[i] = h
        cols.append((f(x0 + e) - f(x0 - e)) / (2 * h))
    return np.array(cols).T


# --------------------------------------------------------------------------- parameters


def test_airframe_has_table_4_1_numbers():
    assert (P.mass_kg, P.ix_kgm2, P.iy_kgm2, P.iz_kgm2) == (1.4, 0.03, 0.03, 0.04)
    assert (P.arm_m, P.thrust_to_moment_m, P.motor_gain_n, P.motor_bandwidth_rad_s) == (0.25, 1.0, 120.0, 15.0)
    assert (P.pwm_min, P.pwm_max, P.pwm_rate_limit_per_s) == (0.0, 0.05, 0.05)
    # Phi_d = K_m * pwm_max, Phi_r = K_m * PWM rate limit
    assert P.thrust_limit_n == pytest.approx(120 * 0.05)
    assert P.thrust_rate_limit_n_s == pytest.approx(120 * 0.05)


def test_airframe_errors_name_file_line_and_field(tmp_path):
    text = (AIRFRAMES / "thesis-4.1.yaml").read_text(encoding="utf-8")
    mass_line = 1 + text.splitlines().index(next(ln for ln in text.splitlines() if ln.startswith("mass_kg:")))
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("mass_kg: 1.4 ", "mass_kg: -1.4"), encoding="utf-8")
    with pytest.raises(ConfigError) as exc:
        load_airframe(str(bad))
    assert exc.value.field == "mass_kg" and exc.value.line == mass_line
    bad.write_text(text + "wingspan_m: 2\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="unknown key 'wingspan_m'"):
        load_airframe(str(bad))
    with pytest.raises(ConfigError, match="not found"):
        load_airframe("no-such-airframe")


def test_airframe_ground_section_is_read_and_checked(tmp_path):
    assert (P.ground.static_friction, P.ground.kinetic_friction, P.ground.crash_speed_mps) == (0.7, 0.5, 0.5)
    text = (AIRFRAMES / "thesis-4.1.yaml").read_text(encoding="utf-8")
    lines = text.splitlines()
    ground_line = 1 + lines.index("ground:")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("  kinetic_friction: 0.5", "  kinetic_friction: 0.9"), encoding="utf-8")
    with pytest.raises(ConfigError, match="must not exceed static_friction") as exc:
        load_airframe(str(bad))
    assert exc.value.field == "ground" and exc.value.line == ground_line
    bad.write_text(text.replace("  crash_speed_mps: 0.5", "  crash_speed_mps: -1"), encoding="utf-8")
    with pytest.raises(ConfigError) as exc:
        load_airframe(str(bad))
    assert exc.value.field == "ground.crash_speed_mps" and exc.value.line == ground_line + 3
    bad.write_text(text.replace("  crash_speed_mps: 0.5", "  restitution: 0.5"), encoding="utf-8")
    with pytest.raises(ConfigError, match="unknown key 'restitution'"):
        load_airframe(str(bad))


def test_airframe_that_cannot_hover_is_refused():
    with pytest.raises(ValueError, match="cannot hover"):
        replace(P, mass_kg=2.5)  # 2.5 g / 480 = 0.0511 > 0.05


# --------------------------------------------------------------------------- hover and free fall


def test_hover_equilibrium():
    assert P.hover_thrust_n == pytest.approx(3.4335, abs=1e-12)
    assert P.hover_pwm == pytest.approx(0.0286125, abs=1e-12)
    wrench = wrench_from_thrust(P, np.full(4, HOVER_F))
    np.testing.assert_allclose(wrench, [1.4 * 9.81, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(derivatives(P, hover_state(1.0, -2.0, 5.0), wrench), np.zeros(12), atol=1e-12)
    sim = QuadrotorSim(P)
    sim.reset(hover_state(0, 0, 3.0))
    for _ in range(500):
        sim.step(np.full(4, P.hover_pwm), 0.01)
    np.testing.assert_allclose(sim.motors.thrust_n, np.full(4, HOVER_F), atol=1e-12)
    np.testing.assert_allclose(sim.state, hover_state(0, 0, 3.0), atol=1e-12)


def test_free_fall_starts_at_minus_g():
    acc = derivatives(P, hover_state(0, 0, 10), np.zeros(4))
    assert acc[8] == pytest.approx(-9.81, abs=1e-12)
    np.testing.assert_allclose(np.delete(acc, 8), 0.0, atol=1e-15)


@pytest.mark.parametrize("k3", [0.01, 1.4])
def test_free_fall_approaches_terminal_velocity(k3):
    # m z'' = -K_3 z' - m g: z'(t) = -v_t (1 - exp(-K_3 t / m)), v_t = m g / K_3
    p = replace(P, drag_translational_ns_m=(0.01, 0.01, k3))
    sim = QuadrotorSim(p)
    sim.reset(hover_state(0, 0, 1e4), pwm=0.0)
    v_t = 1.4 * 9.81 / k3
    for n in range(1, 6):
        for _ in range(100):
            sim.step(np.zeros(4), 0.01)
        assert sim.state[8] == pytest.approx(-v_t * (1 - math.exp(-k3 * n / 1.4)), rel=1e-9)
    if k3 == 1.4:  # tau = m / K_3 = 1 s: after 30 s the speed is v_t = 9.81 m/s within e^-30
        for _ in range(2500):
            sim.step(np.zeros(4), 0.01)
        assert sim.state[8] == pytest.approx(-9.81, abs=1e-9)
    else:
        assert v_t == pytest.approx(1373.4)


def test_crash_is_detected_at_a_touchdown_faster_than_the_crash_speed():
    sim = QuadrotorSim(P)
    sim.reset(hover_state(0, 0, 1.0), pwm=0.0)
    t = 0.0
    while not sim.crashed():
        sim.step(np.zeros(4), 0.001)
        t += 0.001
    assert t == pytest.approx(math.sqrt(2 / 9.81), abs=2e-3)  # z = 1 - g t^2 / 2 = 0 at 0.4515 s
    # it lies on the ground; the impact speed is g t less the drag's share, g t (1 - K_3 t / (2 m)) = 4.427 m/s
    assert sim.state[2] == 0.0 and sim.ground.impact_speed_mps == pytest.approx(9.81 * t * (1 - 0.01 * t / 2.8), rel=1e-4)


# --------------------------------------------------------------------------- mixer (5)


def test_mixer_and_inverse_are_inverses():
    M = mixer_matrix(P)
    rng = np.random.default_rng(3)
    for _ in range(5):
        F = rng.uniform(0, 6, 4)
        w = rng.normal(size=4)
        np.testing.assert_allclose(thrust_from_wrench(P, wrench_from_thrust(P, F)), F, atol=1e-12)
        np.testing.assert_allclose(M @ thrust_from_wrench(P, w), w, atol=1e-12)
    np.testing.assert_allclose(np.linalg.inv(M) @ M, np.eye(4), atol=1e-12)


def test_mixer_torques_match_the_motor_layout_of_fig_2_2():
    # body axes forward-left-up: front +x, rear -x, left +y, right -y, thrust along +z_B
    L, C = 0.25, 1.0
    r = {"front": (L, 0, 0), "rear": (-L, 0, 0), "left": (0, L, 0), "right": (0, -L, 0)}
    # a propeller spinning clockwise seen from above pushes the frame counter-clockwise (+z)
    spin_reaction = {"front": +1, "rear": +1, "left": -1, "right": -1}
    M = mixer_matrix(P)
    for j, name in enumerate(MOTOR_NAMES):
        tau = np.cross(r[name], (0.0, 0.0, 1.0))
        assert M[0, j] == 1.0
        assert M[1, j] == pytest.approx(tau[1])  # u_theta: about y
        assert M[2, j] == pytest.approx(tau[0])  # u_phi: about x
        assert M[3, j] == pytest.approx(spin_reaction[name] * C)


@pytest.mark.parametrize("strong, axis_ned, sign", [("front", "vn_mps", -1), ("rear", "vn_mps", +1),
                                                    ("left", "ve_mps", +1), ("right", "ve_mps", -1)])
def test_vehicle_tilts_towards_the_slowest_motor(strong, axis_ned, sign):
    # 2.1.2: more thrust on one motor tilts the vehicle away from it and it moves that way
    sim = QuadrotorSim(no_pwm_rate_limit())
    sim.reset(hover_state(0, 0, 10))
    pwm = np.full(4, P.hover_pwm)
    pwm[MOTOR_NAMES.index(strong)] += 0.001
    for _ in range(50):
        sim.step(pwm, 0.01)
    nav = to_nav_state(sim.state, sim.t_s)
    assert sign * getattr(nav, axis_ned) > 1e-3


def test_front_rear_excess_turns_the_nose_left():
    # +C (F_f + F_r - F_l - F_r): psi grows (counter-clockwise from above), NED yaw decreases
    w = wrench_from_thrust(P, [HOVER_F + 0.1, HOVER_F + 0.1, HOVER_F - 0.1, HOVER_F - 0.1])
    np.testing.assert_allclose(w, [1.4 * 9.81, 0, 0, 0.4], atol=1e-12)
    acc = derivatives(P, hover_state(), w)
    assert acc[11] == pytest.approx(0.4 / 0.04)


# --------------------------------------------------------------------------- motors (7)-(10)


def test_motor_step_reaches_63_percent_after_one_time_constant():
    bank = MotorBank(no_pwm_rate_limit())
    bank.reset(pwm=0.0)
    pwm = 0.003  # initial rate K_m omega_m pwm = 5.4 N/s, below Phi_r = 6 N/s
    for k in range(10):
        bank.step(np.full(4, pwm), k / 150, 1 / 150)
    np.testing.assert_allclose(bank.thrust_n, 120 * pwm * (1 - math.exp(-1)), rtol=1e-12)
    assert 120 * pwm * (1 - math.exp(-1)) == pytest.approx(0.227563, abs=1e-6)
    assert not bank.diagnostics()["thrust_rate_saturated"].any()


def test_thrust_rate_limit_binds_for_a_large_step():
    # step 0 -> 0.05: the lag would start at 120*15*0.05 = 90 N/s; Phi_r = 6 N/s holds it to a ramp
    # until omega_m (6 - F) = 6, i.e. F = 5.6 N at t = 14/15 s, then follows the lag to 6 N
    bank = MotorBank(no_pwm_rate_limit())
    bank.reset(pwm=0.0)
    t = 0.0
    for _ in range(50):
        bank.step(np.full(4, 0.05), t, 0.01)
        t += 0.01
    np.testing.assert_allclose(bank.thrust_n, 3.0, rtol=1e-12)
    assert bank.diagnostics()["thrust_rate_saturated"].all()
    for _ in range(100):
        bank.step(np.full(4, 0.05), t, 0.01)
        t += 0.01
    np.testing.assert_allclose(bank.thrust_n, 6 - 0.4 * math.exp(-15 * (1.5 - 14 / 15)), rtol=1e-9)
    assert not bank.diagnostics()["thrust_rate_saturated"].any()


def test_pwm_amplitude_and_rate_limits():
    bank = MotorBank(P)  # PWM rate 0.05 /s
    bank.reset(pwm=0.0)
    bank.step([0.2, -0.1, 0.05, 0.0], 0.0, 0.01)
    np.testing.assert_allclose(bank.pwm, [0.0005, 0.0, 0.0005, 0.0], atol=1e-15)
    d = bank.diagnostics()
    assert list(d["pwm_saturated"]) == [True, True, False, False]
    assert list(d["pwm_rate_saturated"]) == [True, False, True, False]
    for k in range(1, 100):
        bank.step([0.2, 0.0, 0.05, 0.0], k * 0.01, 0.01)
    np.testing.assert_allclose(bank.pwm, [0.05, 0.0, 0.05, 0.0], atol=1e-12)  # 0.05 /s for 1 s


# --------------------------------------------------------------------------- faults, battery, payload


def test_25_percent_loss_in_all_motors_removes_exactly_25_percent_of_thrust():
    loe = {name: [FaultSpec("thrust", "loe", start_s=1.0, value=0.25)] for name in MOTOR_NAMES}
    bank = MotorBank(P, loe)
    bank.reset()
    thrust = []
    for k in range(200):
        thrust.append(bank.step(np.full(4, P.hover_pwm), k * 0.01, 0.01))
    np.testing.assert_allclose(thrust[98], np.full(4, HOVER_F), rtol=1e-12)  # t = 0.99 s
    np.testing.assert_allclose(thrust[99], np.full(4, 0.75 * HOVER_F), rtol=1e-12)  # t = 1.00 s
    np.testing.assert_allclose(thrust[-1], np.full(4, 2.575125), rtol=1e-12)
    np.testing.assert_allclose(bank.diagnostics()["healthy_thrust_n"], HOVER_F, rtol=1e-12)


def test_outage_and_stuck_motor():
    faults = {"rear": [FaultSpec("thrust", "outage", start_s=0.5)],
              "left": [FaultSpec("thrust", "stuck", start_s=0.5)]}
    bank = MotorBank(no_pwm_rate_limit(), faults)
    bank.reset()
    bank.step(np.full(4, P.hover_pwm), 0.0, 0.49)  # healthy to 0.49 s
    bank.step(np.full(4, 0.01), 0.49, 0.01)        # t = 0.5: left freezes at the thrust it has then
    frozen = bank.thrust_n[2]
    for k in range(100):
        bank.step(np.full(4, 0.01), 0.5 + k * 0.01, 0.01)
    f = bank.thrust_n
    assert f[1] == 0.0
    assert f[2] == frozen
    np.testing.assert_allclose([f[0], f[3]], 1.2, rtol=1e-5)  # 120 * 0.01 after 1 s = 15 time constants
    with pytest.raises(ValueError, match="actuator='thrust'"):
        MotorBank(P, {"front": [FaultSpec("rudder", "outage", start_s=0.0)]})
    with pytest.raises(ValueError, match="motor name"):
        MotorBank(P, {"top": []})


def test_battery_drain_effectiveness():
    b = BatteryDrain(start_s=10.0, end_s=30.0)
    assert b.effectiveness(0.0) == 1.0
    assert b.voltage_v(20.0) == pytest.approx(12.1)
    assert b.effectiveness(20.0) == pytest.approx(0.9)
    assert b.effectiveness(40.0) == pytest.approx(0.8)  # 11.7 V
    bank = MotorBank(P, battery=BatteryDrain())  # 12.5 -> 11.7 V at the start, as in 4.4.5
    bank.reset()
    bank.step(np.full(4, P.hover_pwm), 0.0, 0.01)
    np.testing.assert_allclose(bank.thrust_n, 0.8 * HOVER_F, rtol=1e-12)  # 2.7468 N


def test_payload_changes_the_vertical_acceleration():
    sim = QuadrotorSim(P, payload=[PayloadChange(0.0, 0.2)])
    assert sim.mass_kg(0.0) == pytest.approx(1.6)
    w = wrench_from_thrust(P, np.full(4, HOVER_F))
    # 1.4 g / 1.6 - g = -1.22625 m/s^2 at the 1.4 kg hover thrust
    assert derivatives(P, hover_state(), w, mass_kg=1.6)[8] == pytest.approx(-1.22625, abs=1e-12)
    sim.reset(hover_state(0, 0, 10))
    for _ in range(10):
        sim.step(np.full(4, P.hover_pwm), 0.01)
    # with drag: 1.6 v' = 1.6 a - 0.01 v, v(t) = a tau (1 - exp(-t / tau)), tau = 1.6 / 0.01 s
    tau = 1.6 / 0.01
    assert sim.state[8] == pytest.approx(-1.22625 * tau * (1 - math.exp(-0.1 / tau)), rel=1e-9)
    with pytest.raises(ValueError, match="mass"):
        QuadrotorSim(P, payload=[PayloadChange(1.0, -1.5)]).mass_kg(2.0)


def test_external_force_accelerates_by_f_over_m():
    sim = QuadrotorSim(P, disturbances=[ForceDisturbance(0.0, 1.0, (1.4, 0.0, 0.0))])
    sim.reset(hover_state(0, 0, 10))
    for _ in range(10):
        sim.step(np.full(4, P.hover_pwm), 0.01)
    tau = 1.4 / 0.01  # 1 m/s^2 for 0.1 s through the drag lag
    assert sim.state[6] == pytest.approx(1.0 * tau * (1 - math.exp(-0.1 / tau)), rel=1e-9)


def test_sensor_noise_variance_hold_and_seed():
    noise = SensorNoise(variance=1e-4, sample_period_s=0.01, seed=7)
    draws = np.array([noise.sample(k * 0.01) for k in range(2000)])  # 24000 numbers
    assert abs(draws.mean()) < 4 * 0.01 / math.sqrt(draws.size)
    assert draws.var() == pytest.approx(1e-4, rel=0.05)  # sd of a sample variance: sqrt(2/N) = 0.9 %
    a = noise.sample(20.0)
    np.testing.assert_array_equal(noise.sample(20.005), a)  # held within the period
    assert not np.array_equal(noise.sample(20.01), a)
    noise.reset()
    first = noise.sample(0.0)
    np.testing.assert_array_equal(first, draws[0])
    assert not np.array_equal(SensorNoise(seed=8).sample(0.0), first)
    sim = QuadrotorSim(P, noise=SensorNoise(seed=1))
    np.testing.assert_allclose(sim.measure(), SensorNoise(seed=1).sample(0.0), atol=1e-15)


# --------------------------------------------------------------------------- linearisation (6)


def _f(p, x, wrench):
    return derivatives(p, x, wrench)


@pytest.mark.parametrize("kind", ["wrench", "thrust", "pwm"])
def test_linearization_equals_the_jacobian_at_hover_without_drag(kind):
    p = replace(P, drag_translational_ns_m=(0, 0, 0), drag_rotational_nms_rad=(0, 0, 0))
    A, B = hover_linearization(p, kind)
    x0 = hover_state(1.0, 2.0, 3.0)
    M = mixer_matrix(p)
    to_wrench = {"wrench": lambda u: u, "thrust": lambda u: M @ u, "pwm": lambda u: 120.0 * (M @ u)}[kind]
    u0 = {"wrench": np.array([1.4 * 9.81, 0, 0, 0]), "thrust": np.full(4, HOVER_F),
          "pwm": np.full(4, HOVER_PWM)}[kind]
    JA = jacobian(lambda x: derivatives(p, x, to_wrench(u0)), x0)
    JB = jacobian(lambda u: derivatives(p, x0, to_wrench(u)), u0, h=1e-7 if kind == "pwm" else 1e-6)
    np.testing.assert_allclose(JA, A, atol=1e-6)
    np.testing.assert_allclose(JB, B, atol=1e-6)
    assert A[6, 4] == 9.81 and A[7, 3] == -9.81


def test_drag_is_all_that_the_linearization_drops_at_psi_zero():
    x0 = hover_state()
    w0 = np.array([1.4 * 9.81, 0, 0, 0])
    JA = jacobian(lambda x: derivatives(P, x, w0), x0)
    A6, _ = hover_linearization(P)
    diff = JA - A6
    expected = np.zeros((12, 12))
    expected[6:9, 6:9] = -np.eye(3) * 0.01 / 1.4
    expected[9:12, 9:12] = -np.diag([0.012 / 0.03, 0.012 / 0.03, 0.012 / 0.04])
    np.testing.assert_allclose(diff, expected, atol=1e-6)
    np.testing.assert_allclose(hover_linearization(P, include_drag=True)[0], JA, atol=1e-6)


def test_linearization_assumes_psi_zero():
    # at heading psi the tilt couples through the rotation: x'' = g (cos psi theta + sin psi phi)
    psi = 0.3
    x0 = hover_state()
    x0[5] = psi
    p = replace(P, drag_translational_ns_m=(0, 0, 0), drag_rotational_nms_rad=(0, 0, 0))
    JA = jacobian(lambda x: derivatives(p, x, [1.4 * 9.81, 0, 0, 0]), x0)
    assert JA[6, 4] == pytest.approx(9.81 * math.cos(psi), abs=1e-6)
    assert JA[6, 3] == pytest.approx(9.81 * math.sin(psi), abs=1e-6)
    assert JA[7, 3] == pytest.approx(-9.81 * math.cos(psi), abs=1e-6)
    assert JA[7, 4] == pytest.approx(9.81 * math.sin(psi), abs=1e-6)


def test_actuator_augmented_model_matches_the_shared_augmentation():
    Ab, Bb, Gb, Cb = actuator_augmented_model(P)
    A, BF = hover_linearization(P, "thrust")
    Aa, Ba, Ga, _ = augment_integral(A, BF, disturbance_matrix(P), output_matrix())
    Ab2, Bb2, Gb2 = augment_actuator(Aa, Ba, Ga, 15.0 * np.eye(4), 1800.0 * np.eye(4))
    np.testing.assert_array_equal(Ab, Ab2)
    np.testing.assert_array_equal(Bb, Bb2)
    np.testing.assert_array_equal(Gb, Gb2)
    assert Ab.shape == (20, 20) and Cb.shape == (4, 20)
    # the thrust rows are (8): F' = -omega_m F + K_m omega_m u_pwm; DC gain K_m = 120 N
    np.testing.assert_allclose(-Ab[16:, 16:], 15.0 * np.eye(4))
    np.testing.assert_allclose(np.linalg.solve(-Ab[16:, 16:], Bb[16:]), 120.0 * np.eye(4))


# --------------------------------------------------------------------------- frames


def test_nav_state_conversion_nwu_to_ned():
    s = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.5, 0.4, -0.3, 0.2, 0.01, 0.02, 0.03])
    nav = to_nav_state(s, 4.0)
    assert (nav.north_m, nav.east_m, nav.down_m) == (1.0, -2.0, -3.0)
    assert (nav.vn_mps, nav.ve_mps, nav.vd_mps) == (0.4, 0.3, -0.2)
    assert (nav.roll_rad, nav.pitch_rad, nav.yaw_rad) == (0.1, -0.2, -0.5)
    assert (nav.roll_rate_rad_s, nav.pitch_rate_rad_s, nav.yaw_rate_rad_s) == (0.01, -0.02, -0.03)
    np.testing.assert_array_equal(from_nav_state(nav), s)
    # flying forward along heading psi (NWU velocity (cos psi, sin psi)) is surge in NED
    fwd = hover_state()
    fwd[5] = 0.5
    fwd[6:8] = (2 * math.cos(0.5), 2 * math.sin(0.5))
    nav = to_nav_state(fwd, 0.0)
    assert nav.surge_mps == pytest.approx(2.0) and nav.sway_mps == pytest.approx(0.0, abs=1e-15)
