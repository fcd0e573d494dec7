"""Fault telemetry without sockets: the decisions, each kind's names, the texts and the stream.

Times are counted in steps of dt = 0.1 s, so "held for 1 s" is the tenth step of a condition.
"""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from test_supervisor import BOAT, Bench, wire
from uvpilot.control.params import ControlParams
from uvpilot.errors import ConfigError
from uvpilot.fdd.fault_decision import FaultChannel, FaultDecider, FaultDecisionParams
from uvpilot.loading.catalogue import load_airframe, load_fixedwing_airframe, load_vessel
from uvpilot.loading.configs import parse_config
from uvpilot.supervisor.fault_telemetry import FaultTelemetry
from uvpilot.vehicles.fault_report import Estimate, FaultReport
from uvpilot.vehicles.fixedwing.pipeline import FixedWingGncParams, fault_report as fixedwing_report
from uvpilot.vehicles.quadrotor.pipeline import QuadGncParams, fault_report as quad_report
from uvpilot.vehicles.usv.pipeline import GncParams, fault_report as usv_report

DT = 0.1
EFF = FaultChannel("RUD", 1.0, 1.0)  # an effectiveness: 1 healthy, full scale 1


def run(decider: FaultDecider, values, steps: int):  # type: ignore[no-untyped-def]
    return [decider.step(DT, values) for _ in range(steps)]


# ------------------------------------------------------------------ the decisions
def test_a_deviation_beyond_the_threshold_is_detected_after_the_hold_time_and_cleared_below_the_lower_one():
    d = FaultDecider([EFF])  # 25 % to detect, 10 % to clear, held 1 s
    steps = run(d, [0.7], 10)  # |0.7 - 1| / 1 = 0.3 > 0.25
    assert [s.detected[0] for s in steps] == [False] * 9 + [True]  # the tenth step: 1.0 s held
    assert steps[-1].isolated == 0
    assert all(s.detected == (True,) for s in run(d, [0.85], 50))  # 0.15: inside the hysteresis band, kept
    clearing = run(d, [0.95], 10)  # 0.05 < 0.1
    assert [s.detected[0] for s in clearing] == [True] * 9 + [False] and clearing[-1].isolated is None


def test_a_deviation_that_breaks_off_before_the_hold_time_is_not_detected():
    d = FaultDecider([EFF])
    for _ in range(5):  # 0.9 s above, then one step below: the timer starts again
        run(d, [0.6], 9)
        assert d.step(DT, [0.9]).detected == (False,)


def test_isolation_names_the_largest_detected_deviation_and_a_nan_keeps_the_decision():
    chans = [FaultChannel("THR", 1.0, 1.0), FaultChannel("RUD", 1.0, 1.0), FaultChannel("YAW", 0.0, 0.4)]
    d = FaultDecider(chans)
    # deviations 0.5, 0.6 and 0.2 / 0.4 = 0.5: THR and RUD and YAW detected, RUD the largest
    last = run(d, [0.5, 0.4, -0.2], 10)[-1]
    assert last.detected == (True, True, True) and last.isolated == 1
    last = run(d, [0.5, math.nan, -0.2], 3)[-1]  # no evidence on RUD: still detected, still the largest
    assert last.detected == (True, True, True) and last.isolated == 1
    assert run(d, [0.45, 0.5, 0.2], 1)[-1].isolated == 1  # 0.55 against 0.5: within 0.1, RUD kept
    assert run(d, [0.3, 0.5, 0.2], 1)[-1].isolated == 0  # 0.7 against 0.5: THR now


def test_equal_faults_on_every_channel_keep_one_isolation():
    d = FaultDecider([FaultChannel(m, 0.0, 0.05) for m in ("FRONT", "REAR", "LEFT", "RIGHT")])
    # the 4.2 scenarios' 60 % loss on all four motors at a hover PWM near 0.03: estimates near 0.018 of 0.05,
    # equal but for the estimator's noise
    noisy = [[0.018 + 1e-4 * ((k + i) % 3 - 1) for i in range(4)] for k in range(40)]
    isolated = {d.step(DT, e).isolated for e in noisy}
    # detected at the tenth step (k = 9), when LEFT's noise is +1e-4, the others' 0 or -1e-4; kept there
    assert isolated == {None, 2}


@pytest.mark.parametrize("kw", [{"detect_fraction": 0.1, "clear_fraction": 0.2}, {"detect_fraction": 1.0},
                                {"clear_fraction": 0.0}, {"hold_s": -1.0}, {"hold_s": math.inf}])
def test_bad_decision_parameters_are_refused(kw):
    with pytest.raises(ValueError):
        FaultDecisionParams(**kw)


def test_bad_channels_and_estimate_counts_are_refused():
    with pytest.raises(ValueError, match="full_scale"):
        FaultChannel("RUD", 0.0, 0.0)
    with pytest.raises(ValueError, match="expected 1 estimates, got 2"):
        FaultDecider([EFF]).step(DT, [1.0, 1.0])


# ------------------------------------------------------------------ the report and each kind's names
def test_a_report_has_its_names_before_the_first_step_and_refuses_names_a_ground_station_would_cut():
    r = FaultReport([Estimate("eff", "FTC_E_RUD", EFF), Estimate("mass", "FTC_MASS")])
    before = r.values()
    assert list(before) == ["FTC_E_RUD", "FTC_MASS", "DET_RUD", "ISO_RUD"]
    assert math.isnan(before["FTC_E_RUD"]) and before["DET_RUD"] == 0.0
    for _ in range(10):
        r.step(DT, {"eff": 0.5})
    assert r.values() == {"FTC_E_RUD": 0.5, "FTC_MASS": r.values()["FTC_MASS"], "DET_RUD": 1.0, "ISO_RUD": 1.0}
    assert math.isnan(r.values()["FTC_MASS"])  # the step did not give it
    with pytest.raises(ValueError, match="1..10 ASCII"):
        Estimate("x", "FTC_TOO_LONG")
    with pytest.raises(ValueError, match="longer than 10"):
        FaultReport([Estimate("x", "X", FaultChannel("RUDDER1", 0.0, 1.0))])  # DET_RUDDER1: 11 characters
    with pytest.raises(ValueError, match="repeat"):
        FaultReport([Estimate("a", "A"), Estimate("b", "A")])


@pytest.fixture(scope="module")
def vessel():  # type: ignore[no-untyped-def]
    return load_vessel("thesis-3.1")


@pytest.mark.parametrize("law, names", [
    ("los-heading", []),
    ("adaptive-ftc", ["FTC_F_YAW", "DET_RUD", "ISO_RUD"]),
    ("lpv-ftc", ["FTC_E_THR", "FTC_E_RUD", "FTC_MASS", "DET_THR", "ISO_THR", "DET_RUD", "ISO_RUD"]),
    ("lpv-lqr", ["FTC_E_THR", "FTC_E_RUD", "FTC_MASS", "DET_THR", "ISO_THR", "DET_RUD", "ISO_RUD"]),
    ("sf-controller-3", ["DST_YAW", "DST_SWAY"]),
])
def test_the_boat_reports_what_its_law_estimates(vessel, law, names):
    r = usv_report(GncParams(vessel=vessel, control=ControlParams(law=law)))
    assert list(r.values()) == names


def test_the_adaptive_ftc_channel_is_scaled_by_the_steering_authority(vessel):
    [est] = usv_report(GncParams(vessel=vessel, control=ControlParams(law="adaptive-ftc"))).estimates
    st = vessel.steering
    assert est.channel == FaultChannel("RUD", 0.0, st.moment_per_unit * st.actuator.limit)
    assert est.channel is not None and est.channel.full_scale == pytest.approx(0.42)  # thesis-3.1: 0.42 N m


def test_the_quadrotor_reports_quad_aftc_motor_estimates_only():
    q = load_airframe("thesis-4.1")
    names = list(quad_report(QuadGncParams(airframe=q, law="quad-aftc")).values())
    assert names == ["FTC_FRONT", "FTC_REAR", "FTC_LEFT", "FTC_RIGHT", "DET_FRONT", "ISO_FRONT", "DET_REAR",
                     "ISO_REAR", "DET_LEFT", "ISO_LEFT", "DET_RIGHT", "ISO_RIGHT"]
    spans = {e.channel.full_scale for e in quad_report(QuadGncParams(airframe=q, law="quad-aftc")).estimates
             if e.channel is not None}
    assert spans == {q.pwm_max - q.pwm_min}
    for law in ("quad-baseline", "quad-normal", "quad-lpv"):
        assert quad_report(QuadGncParams(airframe=q, law=law)).values() == {}


def test_the_fixed_wing_reports_the_adaptive_laws_input_deficiency():
    a = load_fixedwing_airframe("thesis-5.3")
    assert list(fixedwing_report(FixedWingGncParams(airframe=a, law="fw-mrac")).values()) == [
        "FW_DU_ELE", "FW_DU_THR", "FW_DU_AIL", "FW_DU_RUD"]
    assert fixedwing_report(FixedWingGncParams(airframe=a, law="fw-lqr")).values() == {}


# ------------------------------------------------------------------ texts and the stream
def test_each_new_decision_is_said_once_with_its_severity():
    ft = FaultTelemetry()
    healthy = {"FTC_F_YAW": 0.01, "DET_RUD": 0.0, "ISO_RUD": 0.0}
    assert ft.note(healthy, 1.0) == []
    faulty = {"FTC_F_YAW": 0.1612, "DET_RUD": 1.0, "ISO_RUD": 1.0}
    assert ft.note(faulty, 21.1) == [(mavlink2.MAV_SEVERITY_WARNING, "uvpilot: fault detected: RUD (FTC_F_YAW 0.161)"),
                                     (mavlink2.MAV_SEVERITY_ERROR, "uvpilot: fault isolated: RUD")]
    assert ft.note(faulty, 21.2) == []  # told once
    [m_est, m_det, m_iso] = [wire(m) for m in ft.messages()]  # as a ground station decodes them
    assert (m_est.time_boot_ms, m_est.name, m_det.name, m_det.value, m_iso.value) == \
        (21200, "FTC_F_YAW", "DET_RUD", 1.0, 1.0)
    assert m_est.value == pytest.approx(0.1612, rel=1e-7)  # float32 on the wire
    assert ft.note(healthy, 102.1) == [(mavlink2.MAV_SEVERITY_NOTICE, "uvpilot: fault cleared: RUD (FTC_F_YAW 0.01)")]


def test_the_fault_rate_is_a_configuration_field_and_the_stream_follows_it():
    nvf = mavlink2.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT
    cfg = parse_config(BOAT + "telemetry: {fault_rate_hz: 5}\n", "c.yaml")
    assert cfg.telemetry.fault_rate_hz == 5.0
    b = Bench(BOAT + "telemetry: {fault_rate_hz: 5}\n", load_vessel("thesis-3.1"))
    assert b.sup.streams.interval_us(nvf) == 200_000
    assert Bench(BOAT, load_vessel("thesis-3.1")).sup.streams.interval_us(nvf) == 500_000  # default 2 Hz
    off = Bench(BOAT + "telemetry: {fault_rate_hz: 0}\n", load_vessel("thesis-3.1")).sup.streams
    assert off.interval_us(nvf) == -1 and off.set_interval(nvf, 100_000) == mavlink2.MAV_RESULT_ACCEPTED
    with pytest.raises(ConfigError, match=r"c.yaml:\d+: telemetry.fault_rate_hz: expected a number >= 0 and <= 50"):
        parse_config(BOAT + "telemetry: {fault_rate_hz: 60}\n", "c.yaml")
