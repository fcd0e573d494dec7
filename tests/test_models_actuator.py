"""First-order actuator (42)-(44) with amplitude and rate limits, and faults (11) on its output."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.models.actuator import Actuator
from uvpilot.models.faults import FaultSpec
from uvpilot.models.vessel import ActuatorParams

# vessel thesis-3.1 (uvpilot/vehicles/usv/vessels/thesis-3.1.yaml): differential thrust, +-6 N, 30 N/s, 0.1 s lag
STEERING_31 = ActuatorParams(limit=6.0, rate_limit=30.0, a_per_s=10.0, b_per_s=10.0, unit="N")
# its propeller: -3 N astern .. 8 N ahead
PROPULSION_31 = ActuatorParams(
    limit=8.0, rate_limit=20.0, a_per_s=5.0, b_per_s=5.0, unit="N", lower=-3.0, upper=8.0
)
DT = 1.0 / 64.0  # binary-exact, so k*DT hits fault start and end times exactly


def _run(act: Actuator, command, t_end_s: float, dt_s: float = DT, t0_s: float = 0.0):
    """Step until t_end_s; return end times, outputs and positions."""
    n = int(round((t_end_s - t0_s) / dt_s))
    times, outputs, positions = [], [], []
    for k in range(n):
        t = t0_s + k * dt_s
        cmd = command(t) if callable(command) else command
        outputs.append(act.step(cmd, t, dt_s))
        positions.append(act.position)
        times.append(t + dt_s)
    return np.array(times), np.array(outputs), np.array(positions)


# ---------------------------------------------------------------- lag (42)


def test_step_response_reaches_63_percent_after_one_over_a():
    act = Actuator(STEERING_31)
    for k in range(10):  # 10 x 0.01 s = 1/a
        act.step(1.0, 0.01 * k, 0.01)
    assert act.position == pytest.approx(1.0 - math.exp(-1.0), rel=1e-12)
    assert act.output == act.position
    assert not act.saturated and not act.rate_saturated


def test_dc_gain_is_b_over_a_and_time_constant_one_over_a():
    params = ActuatorParams(limit=5.0, rate_limit=100.0, a_per_s=2.0, b_per_s=3.0, unit="N")
    act = Actuator(params, name="thrust")
    _, out, _ = _run(act, 1.0, 0.5)  # 1/a = 0.5 s
    assert out[-1] == pytest.approx(1.5 * (1.0 - math.exp(-1.0)), rel=1e-12)
    _, out, _ = _run(act, 1.0, 10.0, t0_s=0.5)  # 20 time constants in all
    assert out[-1] == pytest.approx(1.5, rel=1e-8)


@pytest.mark.parametrize("dt_s", [DT, 0.001, 0.1])
def test_exact_lag_does_not_depend_on_the_step_length(dt_s):
    act = Actuator(STEERING_31)
    times, out, _ = _run(act, 2.0, 0.5, dt_s=dt_s)
    assert out == pytest.approx(2.0 * (1.0 - np.exp(-10.0 * times)), rel=1e-12)


# ---------------------------------------------------------------- rate limit (44)


def _rate_limited_step(t):
    """0 -> 6 N on STEERING_31: rate b*6 = 60 > 30, ramp at 30 N/s until u = 6 - 30/10 = 3
    at t = 0.1 s, then u = 6 - 3 exp(-10 (t - 0.1))."""
    t = np.asarray(t)
    return np.where(t <= 0.1, 30.0 * t, 6.0 - 3.0 * np.exp(-10.0 * (t - 0.1)))


@pytest.mark.parametrize("dt_s", [DT, 0.001, 0.03])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_rate_limit_ramps_then_joins_the_lag(dt_s, sign):
    act = Actuator(STEERING_31)
    times, _, pos = _run(act, sign * 6.0, 0.6, dt_s=dt_s)
    assert pos == pytest.approx(sign * _rate_limited_step(times), abs=1e-12)
    slopes = np.abs(np.diff(np.concatenate(([0.0], pos)))) / dt_s
    assert slopes.max() == pytest.approx(30.0, rel=1e-9)
    assert np.all(slopes <= 30.0 * (1.0 + 1e-12))


def test_rate_saturated_flag_is_set_only_while_ramping():
    act = Actuator(STEERING_31)
    flags = []
    for k in range(20):  # 0.01 s steps; the ramp ends at 0.1 s
        act.step(6.0, 0.01 * k, 0.01)
        flags.append(act.rate_saturated)
    assert flags == [True] * 10 + [False] * 10


# ---------------------------------------------------------------- amplitude bounds


def test_command_beyond_bound_is_clipped_and_flagged():
    act = Actuator(PROPULSION_31, name="thrust")
    _, out, _ = _run(act, -10.0, 5.0)  # clipped to -3 N astern
    assert out[-1] == pytest.approx(-3.0, abs=1e-9)
    assert out.min() >= -3.0
    assert act.saturated
    _, out, _ = _run(act, 100.0, 10.0, t0_s=5.0)
    assert out.max() <= 8.0 and out[-1] == pytest.approx(8.0, abs=1e-9)
    assert act.saturated


def test_position_stops_at_bound_when_dc_gain_overshoots_it():
    # b/a = 2: command 0.8 aims at 1.6 but stops at the bound 1.0, reached when
    # 1.6 (1 - exp(-t)) = 1, t = ln(1.6/0.6) = 0.98083 s
    params = ActuatorParams(limit=1.0, rate_limit=100.0, a_per_s=1.0, b_per_s=2.0, unit="rad")
    act = Actuator(params)
    times, out, pos = _run(act, 0.8, 3.0)
    t_hit = math.log(1.6 / 0.6)
    before = times < t_hit
    assert pos[before] == pytest.approx(1.6 * (1.0 - np.exp(-times[before])), rel=1e-12)
    assert np.all(pos[~before] == 1.0)
    assert act.saturated and not act.rate_saturated


def test_pinned_at_bound_is_not_rate_saturated():
    params = ActuatorParams(limit=1.0, rate_limit=0.5, a_per_s=1.0, b_per_s=2.0, unit="rad")
    act = Actuator(params)
    act.reset(1.0)
    act.step(1.0, 0.0, 0.1)  # u_r = 2*1 - 1 = 1 > 0.5, but the stop holds u at 1
    assert act.position == 1.0 and act.saturated and not act.rate_saturated


def test_unsaturated_command_inside_bounds_is_not_flagged():
    act = Actuator(STEERING_31)
    _run(act, 5.9, 2.0)
    assert not act.saturated


def test_reset_clamps_and_bad_inputs_raise():
    act = Actuator(STEERING_31)
    act.reset(10.0)
    assert act.position == 6.0 and act.output == 6.0 and act.saturated
    with pytest.raises(ValueError, match="command"):
        act.step(math.nan, 0.0, 0.1)
    with pytest.raises(ValueError, match="dt_s"):
        act.step(1.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="name"):
        Actuator(STEERING_31, name="aileron")


# ---------------------------------------------------------------- faults (11)


def _settled(specs, command=2.0):
    """Output at 0.5 s (before), 1.5 s (during [1, 2)) and 2.5 s (after), position ~ command."""
    act = Actuator(STEERING_31, specs)
    act.reset(command)
    times, out, pos = _run(act, command, 3.0)
    idx = [int(np.argmin(np.abs(times - t))) for t in (0.5, 1.5, 2.5)]
    return out[idx], pos[idx]


@pytest.mark.parametrize(
    ("spec", "during"),
    [
        (FaultSpec("rudder", "loe", 1.0, 2.0, 0.4), lambda u: 0.6 * u),
        (FaultSpec("rudder", "bias", 1.0, 2.0, 0.5), lambda u: u + 0.5),
        (FaultSpec("rudder", "stuck", 1.0, 2.0, -0.3), lambda u: -0.3),
        (FaultSpec("rudder", "outage", 1.0, 2.0), lambda u: 0.0),
        (FaultSpec("rudder", "bias", 1.0, 2.0, 10.0), lambda u: 6.0),  # clipped to the bound
    ],
)
def test_each_fault_acts_only_inside_its_window(spec, during):
    out, pos = _settled([spec])
    assert pos == pytest.approx([2.0, 2.0, 2.0], abs=1e-9)  # healthy position unaffected
    assert out[0] == pos[0]
    assert out[1] == pytest.approx(during(pos[1]), rel=1e-15)
    assert out[2] == pos[2]


def test_stuck_holds_the_output_of_its_start_instant_while_position_moves_on():
    # command ramp u_o = t (slope 1 N/s, below the rate limit)
    act = Actuator(STEERING_31, [FaultSpec("rudder", "stuck", 1.0, 2.0)])
    times, out, pos = _run(act, lambda t: t, 3.0)
    # the lag sampled with the command held over each step: u+ = e u + (1 - e) u_o, e = exp(-a dt)
    e, u = math.exp(-10.0 * DT), 0.0
    for k in range(64):
        u = e * u + (1.0 - e) * (k * DT)
    at_start = pos[times == 1.0][0]
    assert at_start == pytest.approx(u, rel=1e-12)
    during = (times >= 1.0) & (times < 2.0)
    assert np.all(out[during] == at_start)
    assert pos[during][-1] > at_start + 0.9  # the servo kept moving underneath
    assert np.array_equal(out[times < 1.0], pos[times < 1.0])
    assert np.array_equal(out[times >= 2.0], pos[times >= 2.0])


@pytest.mark.parametrize(
    ("specs", "during"),
    [
        ([FaultSpec("rudder", "bias", 1.0, 2.0, 0.5), FaultSpec("rudder", "loe", 1.0, 2.0, 0.5)],
         lambda u: 0.5 * (u + 0.5)),
        ([FaultSpec("rudder", "loe", 1.0, 2.0, 0.5), FaultSpec("rudder", "bias", 1.0, 2.0, 0.5)],
         lambda u: 0.5 * u + 0.5),
        ([FaultSpec("rudder", "outage", 1.0, 2.0), FaultSpec("rudder", "bias", 1.0, 2.0, 0.25)],
         lambda u: 0.25),
    ],
)
def test_faults_compose_in_list_order(specs, during):
    out, pos = _settled(specs)
    assert out[1] == pytest.approx(during(pos[1]), rel=1e-15)


def test_faults_of_the_other_actuator_are_ignored():
    out, pos = _settled([FaultSpec("thrust", "outage", 1.0, 2.0)])
    assert np.array_equal(out, pos)


def test_reset_forgets_the_stuck_value():
    act = Actuator(STEERING_31, [FaultSpec("rudder", "stuck", 1.0)])
    act.reset(2.0)
    _run(act, 2.0, 1.5)
    assert act.output == 2.0
    act.reset(-1.0)
    _run(act, -1.0, 1.5)
    assert act.output == pytest.approx(-1.0, abs=1e-12)
    assert act.diagnostics()["faults_active"] == 1
