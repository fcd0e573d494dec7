"""The rudder campaign's kernels against hand-computed values and their Python references: the lpv-178
plant (178) with its actuator faults, the adaptive-ftc law (157)-(177) with its estimator (166), and the
fault report's detection.

Each kernel repeats its reference's floating-point operations in order, so the comparisons with the
reference are exact (==); the hand values check that both compute the thesis's equation.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from uvpilot.control.tracking import AdaptiveFtcTracking
from uvpilot.fdd.fault_decision import FaultChannel, FaultDecider, FaultDecisionParams
from uvpilot.kernels import adaptive_ftc as ka
from uvpilot.kernels import usv_plant as kp
from uvpilot.loading.missions import load_mission
from uvpilot.mission import PayloadChange
from uvpilot.models.faults import FaultSpec
from uvpilot.models.signals import ActuatorCommand
from uvpilot.shipped import mission_file
from uvpilot.vehicles.usv.compiled_plant import CompiledUsv
from uvpilot.vehicles.usv.plant import SimulatedUsv


@pytest.fixture(scope="module")
def rudder_mission():
    """The rudder campaign's base: vessel thesis-4.3 on dynamics lpv-178, in a 0.3 m/s current."""
    return load_mission(mission_file("campaigns/usv-rudder"))


def _vessel(mission):
    return mission.kind.load_params(mission.kind.params_name(mission))


def test_lpv_derivatives_by_hand(rudder_mission) -> None:
    """(178) at 23.8 kg: u' = -d11/m11 u + tau/m11, r' = -d33/m33 r + N_theta/m33 theta, and (1) with v = 0."""
    lp = kp.lpv_params(rudder_mission.sim.dynamics.lpv)
    payload = kp.payload_table(23.8, ())
    z = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
    # one substep from 1 m/s with no input in still water: surge decays at d11/m11 = 0.7225/25.8 per s
    x = np.zeros(6)
    vp = kp.vessel_params(_vessel(rudder_mission))
    act_p = kp.actuator_params(_vessel(rudder_mission).steering.actuator)
    thr_p = kp.actuator_params(_vessel(rudder_mission).propulsion.actuator)
    none = kp.fault_table(())
    kp.lpv_plant_step(vp, lp, payload, z, x, act_p, np.zeros(5), none, thr_p, np.zeros(5), none, np.zeros(2), 0, 20,
                      1, 0.0, 0.0, np.zeros((5, 6)))
    assert z[kp.Z_U] == pytest.approx(math.exp(-0.7225 / 25.8 * 0.02), abs=1e-10)  # RK4 of a decay: 5th order
    assert z[kp.Z_N] == pytest.approx((1 - math.exp(-0.028004 * 0.02)) / 0.028004, rel=1e-6)  # moved north
    assert z[kp.Z_E] == 0.0 and z[kp.Z_R] == 0.0 and z[kp.Z_PSI] == 0.0
    # the 6-state view: the ground velocity in body axes, the current's sway included (13)
    kp.lpv_sync(np.array([1.0, 0.5 * math.pi, 0.0, 0.0, 0.0]), np.array([0.3, 0.0]), x)
    assert x[3] == pytest.approx(1.0, abs=1e-15) and x[4] == pytest.approx(-0.3, abs=1e-15)
    # a payload change at 10 s: 40 kg from then (1e-9 s early counts, as SimulatedUsv.mass_at)
    table = kp.payload_table(23.8, (PayloadChange(10.0, 40.0),))
    assert (kp.mass_at(table, 9.99), kp.mass_at(table, 10.0 - 1e-10), kp.mass_at(table, 12.0)) == (23.8, 40.0, 40.0)


@pytest.mark.parametrize("faults", [
    (FaultSpec("rudder", "loe", 20.0, value=0.6),),
    (FaultSpec("rudder", "stuck", 20.0, value=-0.2), FaultSpec("thrust", "loe", 10.0, 30.0, 0.3)),
    (FaultSpec("rudder", "stuck", 15.0),),  # stuck where it is at 15 s
])
def test_the_compiled_lpv_plant_steps_as_the_reference(rudder_mission, faults) -> None:
    """Step for step under a demand that turns both ways hard, through faults and a payload change: the state,
    the actuators (position, output, saturation, rate limit) and the mass are the reference's, to the bit."""
    sim = replace(rudder_mission.sim, faults=faults, payload=(PayloadChange(25.0, 40.0),))
    vessel = _vessel(rudder_mission)
    ref, com = SimulatedUsv(vessel, sim), CompiledUsv(vessel, sim)
    assert np.array_equal(ref.state, com.state)
    seen_fault = False
    for k in range(2000):  # 40 s
        cmd = ActuatorCommand(steering=1.0 if (k // 150) % 2 else -0.7, throttle=0.8 + 0.2 * math.sin(0.01 * k))
        ref.step(cmd)
        com.step(cmd)
        assert np.array_equal(ref.state, com.state), k
        for a, b in ((ref.rudder, com.rudder), (ref.thruster, com.thruster)):
            assert (a.position, a.output, a.saturated, a.rate_saturated) == \
                (b.position, b.output, b.saturated, b.rate_saturated), k
        assert ref.mass_kg == com.mass_kg
        seen_fault |= com.rudder.output != com.rudder.position
    assert seen_fault and com.mass_kg == 40.0
    assert ref.nav() == com.nav() and ref.truth() == com.truth()


@pytest.fixture(scope="module")
def aftc(rudder_mission):
    """The campaign vessel's adaptive-ftc heading law (its design cached by the synthesis cache)."""
    from uvpilot.control.params import ControlParams

    return AdaptiveFtcTracking(_vessel(rudder_mission), ControlParams(law="adaptive-ftc")).heading


def test_aftc_first_step_by_hand(aftc) -> None:
    """On the first step e = 0 and f_hat = 0, so u = u_bc = K x_a (157) with x_a = [0, -(psi_d - psi), r]."""
    p, s, d = ka.aftc_params(aftc, 0.02), ka.aftc_state(), np.zeros(ka.N_DIAG)
    ka.aftc_reset(p, s)
    k = aftc.gains.k_row
    tau = ka.aftc_step(p, s, 0.02, 0.0, 0.01, 0.05, d)
    u = k[1] * -0.05 + k[2] * 0.01
    assert d[ka.D_U_BC] == pytest.approx(u, abs=1e-15) and d[ka.D_F_HAT] == 0.0 and d[ka.D_U_AD] == 0.0
    u_max = aftc.params.max_moment_nm
    assert tau == pytest.approx(max(-u_max, min(u_max, u)), abs=1e-15)
    # z' = psi_d - psi, Euler (not saturated); the wrap to [-pi, pi) costs the last bits of 0.05
    assert s[ka.S_Z] == pytest.approx(0.05 * 0.02, abs=1e-17)


def test_aftc_law_equals_the_reference(aftc) -> None:
    """Random headings, rates and references (saturating, turning across +-180 deg, one non-finite input):
    the moment, every diagnostic and the estimate equal AdaptiveFtcController's, step for step."""
    aftc.reset()
    p, s, d = ka.aftc_params(aftc, 0.02), ka.aftc_state(), np.zeros(ka.N_DIAG)
    ka.aftc_reset(p, s)
    rng = np.random.default_rng(23)
    psi, r = 3.0, 0.0
    saturated = projected = 0
    for i in range(3000):
        psi_d = float(rng.uniform(-math.pi, math.pi)) if i % 200 == 0 else psi_d  # noqa: F821 - set at i = 0
        psi = float(((psi + r * 0.02 + math.pi) % (2 * math.pi)) - math.pi)
        r = float(np.clip(r + rng.normal(0.0, 0.05), -0.6, 0.6))
        meas = (psi, r) if i != 1234 else (math.nan, r)
        tau_ref, diag = aftc.step(0.02, meas[0], meas[1], psi_d)
        tau = ka.aftc_step(p, s, 0.02, meas[0], meas[1], psi_d, d)
        assert tau == tau_ref, i
        for j, key in enumerate(ka.DIAG_KEYS):
            if key in diag:
                assert d[j] == diag[key], (i, key)
        assert s[ka.S_F_HAT] == aftc.fault_estimate_nm, i
        saturated += int(diag.get("saturated", 0.0))
        projected += int(diag.get("projection_active", 0.0))
    assert saturated > 100 and projected > 0  # the comparison met the limit and the projection


def test_the_decider_equals_the_reference_and_detects_after_its_hold_time() -> None:
    """25 % of full scale held for 1 s detects (at the 50th step of 0.02 s), 10 % for 1 s clears; NaN restarts
    the timer; the kernel's decisions are FaultDecider's at every step."""
    channel, params = FaultChannel("RUD", 0.0, 0.8), FaultDecisionParams()
    ref = FaultDecider([channel], params)
    dp, ds = ka.decider_params(channel, params), ka.decider_state()
    values = [0.3] * 49 + [math.nan] + [0.3] * 60 + [0.05] * 60 + [0.5] * 10
    flags = []
    for v in values:
        ref.step(0.02, [v])
        flags.append(ka.decider_step(dp, ds, 0.02, v))
        assert flags[-1] == ref.decisions.detected[0]
    # 0.3 / 0.8 = 37.5 % > 25 %: the NaN at step 50 restarts the hold, detected 50 steps after it
    assert flags.index(True) == 50 + 49 and not any(flags[:99])
    assert flags[110 + 48] and not flags[110 + 49]  # 0.05 / 0.8 = 6.25 % < 10 % for 1 s clears
    assert math.isclose(ds[ka.DS_ESTIMATE], 0.5)
