"""Ocean current (13) with Gauss-Markov speed, and the wave disturbance filter (12)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import welch

from uvpilot.models.current import Current, CurrentParams
from uvpilot.models.usv import ned_to_body
from uvpilot.models.waves import WaveDisturbance, WaveParams

# ---------------------------------------------------------------- current

SCENARIO_1 = CurrentParams(speed_mps=0.3, direction_rad=math.radians(30.0))  # thesis 3.1.4


def _speeds(params: CurrentParams, seed: int, dt_s: float, n: int) -> np.ndarray:
    current = Current(params)
    current.reset(np.random.default_rng(seed))
    out = np.empty(n)
    for k in range(n):
        current.step(dt_s)
        out[k] = current.speed_mps
    return out


def test_constant_current_stays_constant():
    current = Current(SCENARIO_1)
    current.reset(np.random.default_rng(0))
    for _ in range(100):
        current.step(0.1)
    assert current.speed_mps == 0.3
    assert current.velocity_ne() == pytest.approx([0.3 * math.sqrt(3) / 2, 0.15], abs=1e-15)


@pytest.mark.parametrize(
    ("psi_deg", "u_c", "v_c"),
    [
        (0.0, 0.3 * math.sqrt(3) / 2, 0.15),     # cos 30, sin 30
        (90.0, 0.15, -0.3 * math.sqrt(3) / 2),   # cos(-60), sin(-60)
        (30.0, 0.3, 0.0),                        # heading with the current
        (120.0, 0.0, -0.3),                      # current from starboard to port
        (-150.0, -0.3, 0.0),                     # heading against it
    ],
)
def test_body_components_13_match_hand_values(psi_deg, u_c, v_c):
    current = Current(SCENARIO_1)
    current.reset()
    psi = math.radians(psi_deg)
    assert current.body_components(psi) == pytest.approx((u_c, v_c), abs=1e-15)
    # (13) is the NED velocity seen in body axes
    assert ned_to_body(psi, *current.velocity_ne()) == pytest.approx((u_c, v_c), abs=1e-15)


def test_gauss_markov_is_stationary_with_variance_sigma2_over_2mu0_and_exact_correlation():
    mu0, sigma, dt, n, burn = 0.1, 0.02, 5.0, 50_000, 100
    params = CurrentParams(speed_mps=0.5, kind="gauss_markov", mu0_per_s=mu0, sigma=sigma)
    v = _speeds(params, seed=11, dt_s=dt, n=n + burn)[burn:]
    x = v - 0.5
    var_expected = sigma**2 / (2.0 * mu0)  # 0.002 (m/s)^2
    phi = math.exp(-mu0 * dt)  # exact one-step correlation, 0.6065 (Euler would give 0.5)
    # sample statistics of an AR(1) sequence of n terms
    rel_std_var = math.sqrt(2.0 / n * (1.0 + phi**2) / (1.0 - phi**2))
    std_mean = math.sqrt(var_expected / n * (1.0 + phi) / (1.0 - phi))
    std_rho = math.sqrt((1.0 - phi**2) / n)
    assert abs(x.mean()) < 4.0 * std_mean
    assert x.var() == pytest.approx(var_expected, rel=4.0 * rel_std_var)
    rho = np.dot(x[1:] - x.mean(), x[:-1] - x.mean()) / (n * x.var())
    assert rho == pytest.approx(phi, abs=4.0 * std_rho)
    assert v.min() > 0.0  # 11 standard deviations above the lower bound: never clamped


def test_gauss_markov_with_mu0_zero_is_a_random_walk_with_increment_variance_sigma2_dt():
    sigma, dt, n = 0.01, 2.0, 20_000
    params = CurrentParams(
        speed_mps=0.0, kind="gauss_markov", mu0_per_s=0.0, sigma=sigma, min_mps=-math.inf
    )
    v = _speeds(params, seed=5, dt_s=dt, n=n)
    increments = np.diff(np.concatenate(([0.0], v)))
    assert increments.var() == pytest.approx(sigma**2 * dt, rel=4.0 * math.sqrt(2.0 / n))


def test_gauss_markov_speed_stays_within_bounds_and_reaches_both():
    params = CurrentParams(
        speed_mps=0.3, kind="gauss_markov", mu0_per_s=0.01, sigma=0.05, min_mps=0.2, max_mps=0.4
    )
    v = _speeds(params, seed=3, dt_s=1.0, n=20_000)
    assert v.min() == 0.2 and v.max() == 0.4
    assert np.count_nonzero((v > 0.2) & (v < 0.4)) > 1000  # and it leaves them again


def test_current_same_seed_same_sequence_bit_for_bit():
    params = CurrentParams(speed_mps=0.3, kind="gauss_markov", mu0_per_s=0.05, sigma=0.02)
    a = _speeds(params, seed=42, dt_s=0.1, n=500)
    b = _speeds(params, seed=42, dt_s=0.1, n=500)
    c = _speeds(params, seed=43, dt_s=0.1, n=500)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_current_misuse_raises():
    params = CurrentParams(speed_mps=0.3, kind="gauss_markov", mu0_per_s=0.05, sigma=0.02)
    with pytest.raises(ValueError, match="Generator"):
        Current(params).reset(None)
    with pytest.raises(RuntimeError, match="reset"):
        Current(params).step(0.1)
    with pytest.raises(ValueError, match="dt_s"):
        Current(SCENARIO_1).step(-1.0)


# ---------------------------------------------------------------- waves (12)

WAVES = WaveParams(gain=1.5, omega0_rad_s=0.8, zeta=0.1, noise_std=0.5,
                   surge_n=2.0, sway_n=-1.0, yaw_nm=0.5)
# var(w) = K^2 sigma^2 / (4 zeta w0) = 2.25 * 0.25 / 0.32
VAR_W = 1.7578125
WAVE_DT, WAVE_N = 0.25, 2**18


def _wave_run(params: WaveParams, seed: int, dt_s: float, n: int) -> np.ndarray:
    wave = WaveDisturbance(params)
    wave.reset(np.random.default_rng(seed))
    out = np.empty(n)
    for k in range(n):
        wave.step(dt_s)
        out[k] = wave.w
    return out


@pytest.fixture(scope="module")
def long_wave_run() -> np.ndarray:
    return _wave_run(WAVES, seed=2024, dt_s=WAVE_DT, n=WAVE_N)


def test_wave_discretization_matches_closed_form_and_keeps_the_stationary_covariance():
    w0, zeta, sigma, dt = 0.8, 0.1, 0.5, 0.3
    wave = WaveDisturbance(WAVES)
    ad, qd = wave.discretization(dt)
    # damped oscillator: expm(A t) = e^{-zeta w0 t} [cos(wd t) I + sin(wd t)/wd (A + zeta w0 I)]
    a = np.array([[0.0, 1.0], [-w0**2, -2 * zeta * w0]])
    wd = w0 * math.sqrt(1 - zeta**2)
    closed = math.exp(-zeta * w0 * dt) * (
        math.cos(wd * dt) * np.eye(2) + math.sin(wd * dt) / wd * (a + zeta * w0 * np.eye(2))
    )
    assert ad == pytest.approx(closed, abs=1e-14)
    # Lyapunov by hand: P12 = 0, P22 = w0^2 P11, P22 = sigma^2 / (4 zeta w0)
    p = np.diag([sigma**2 / (4 * zeta * w0**3), sigma**2 / (4 * zeta * w0)])
    assert wave.stationary_covariance == pytest.approx(p, rel=1e-15)
    assert ad @ p @ ad.T + qd == pytest.approx(p, abs=1e-14)
    # short steps: Qd -> B sigma^2 B^T dt
    _, qd_small = wave.discretization(1e-4)
    assert qd_small[1, 1] == pytest.approx(sigma**2 * 1e-4, rel=1e-3)
    # two steps of dt are one of 2 dt (semigroup), noise included
    ad2, qd2 = wave.discretization(2 * dt)
    assert ad2 == pytest.approx(ad @ ad, abs=1e-14)
    assert qd2 == pytest.approx(ad @ qd @ ad.T + qd, abs=1e-14)


def test_wave_variance_matches_the_filter_output_variance(long_wave_run):
    w = long_wave_run
    # tolerance: variance of mean(w^2) for a Gaussian sequence, (2/N) sum_k c(k)^2,
    # with c(k) = K^2 (Ad^k P)[1, 1] the exact autocovariance of the sampled process
    wave = WaveDisturbance(WAVES)
    ad, _ = wave.discretization(WAVE_DT)
    m = wave.stationary_covariance
    c = []
    for _ in range(4000):  # e^{-zeta w0 k dt} < 1e-34 by the end
        c.append(WAVES.gain**2 * m[1, 1])
        m = ad @ m
    c = np.array(c)
    std = math.sqrt(2.0 / WAVE_N * (c[0] ** 2 + 2.0 * np.sum(c[1:] ** 2)))
    assert c[0] == pytest.approx(VAR_W, rel=1e-15)
    assert abs(np.mean(w**2) - VAR_W) < 4.0 * std
    assert abs(np.mean(w)) < 0.05  # zero-mean; std of the mean is about 0.002


def test_wave_spectrum_peaks_at_omega0_with_the_analytic_height(long_wave_run):
    fs = 1.0 / WAVE_DT
    f, s = welch(long_wave_run, fs=fs, nperseg=4096)
    omega = 2 * math.pi * f
    peak = omega[np.argmax(s)]
    assert peak == pytest.approx(0.8, rel=0.10)
    # one-sided PSD per Hz of white noise with intensity sigma^2 is 2 sigma^2; through (12)
    # it is 2 K^2 sigma^2 w^2 / ((w0^2 - w^2)^2 + (2 zeta w0 w)^2), 2*2.25*0.25/0.0256 at w0
    near = np.abs(omega - 0.8) < 0.02
    w = omega[near]
    analytic = 2 * 2.25 * 0.25 * w**2 / ((0.64 - w**2) ** 2 + (0.16 * w) ** 2)
    assert analytic.max() == pytest.approx(43.9453125, rel=0.01)
    assert s[near].mean() == pytest.approx(analytic.mean(), rel=0.15)


def test_wave_force_is_w_times_the_axis_gains():
    wave = WaveDisturbance(WAVES)
    wave.reset(np.random.default_rng(1))
    for _ in range(20):
        tau = wave.step(0.1)
        assert tau == pytest.approx(wave.w * np.array([2.0, -1.0, 0.5]), rel=1e-15)
        assert wave.w == 1.5 * wave.state[1]


def test_wave_same_seed_same_sequence_bit_for_bit():
    a = _wave_run(WAVES, seed=7, dt_s=0.1, n=1000)
    b = _wave_run(WAVES, seed=7, dt_s=0.1, n=1000)
    c = _wave_run(WAVES, seed=8, dt_s=0.1, n=1000)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_calm_sea_gives_no_force_and_misuse_raises():
    calm = WaveParams(noise_std=0.0, surge_n=1.0)
    assert np.all(_wave_run(calm, seed=1, dt_s=0.1, n=50) == 0.0)
    with pytest.raises(RuntimeError, match="reset"):
        WaveDisturbance(WAVES).step(0.1)
    with pytest.raises(ValueError, match="dt_s"):
        WaveDisturbance(WAVES).discretization(0.0)
