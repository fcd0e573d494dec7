"""Online re-synthesis of the quadrotor's quad-aftc (issue 12.2): Theorem 6 re-solved for the faulty input
matrix B diag(lambda) once a motor's estimate has settled, and a bumpless hand-over.

The flights are 4.2.3's scenario 3 (missions/thesis/quad-4.2-scenario3.yaml: all four motors at 75 % from
30 s, hovering at 1 m; it needs the PWM 0.0286 / 0.75 = 0.0382 to hover, inside pwm_max 0.05) with
threshold 0.9, settle_s 3 and band 0.02: the estimates settle about 10 s after the fault.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from conftest import free_udp_ports
from uvpilot.control.params import ResynthesisParams
from uvpilot.control.quad_aftc import (QuadAdaptiveController, aftc_problem, design_quad_aftc, estimation_poles,
                                       motor_effectiveness)
from uvpilot.control.synthesis import LinearBound, synthesize_tracking
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.errors import MissionError, SynthesisError
from uvpilot.loading.catalogue import load_airframe
from uvpilot.loading.configs import parse_config
from uvpilot.loading.missions import load_mission, parse_mission
from uvpilot.mavlink.gcs_client import upload_mission
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.statustext import StatusTextReader
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.mission_formats.yaml_writer import dump_yaml
from uvpilot.service.demo import stop_process
from uvpilot.service.ground_station import announce_and_wait, start_mission
from uvpilot.sitl.inprocess import SimRun, run_mission

ROOT = Path(__file__).resolve().parents[1]
SCENARIO_3 = ROOT / "missions/thesis/quad-4.2-scenario3.yaml"
FAULT_START_S = 30.0
RS = ResynthesisParams(enabled=True, threshold=0.9, settle_s=3.0, band=0.02, delay_s=0.5)


@pytest.fixture(scope="module")
def quad():  # type: ignore[no-untyped-def]
    return load_airframe("thesis-4.1")


def _fly(rs: ResynthesisParams | None, engine: str = "compiled", faults: bool = True,
         seen: dict[str, np.ndarray] | None = None) -> SimRun:
    """Scenario 3 in process; ``seen`` gets the last step's law f_hat and the pipeline's reported loss."""
    m = load_mission(SCENARIO_3)
    sim = dataclasses.replace(m.sim, engine=engine, faults=m.sim.faults if faults else ())
    control = m.control if rs is None else dataclasses.replace(m.control, resynthesis=rs)

    def observe(plant, gnc, out) -> None:  # type: ignore[no-untyped-def]
        if seen is not None and "f_hat_front" in out.diag:
            seen["law_f_hat"] = gnc.controller.fault_estimate
            seen["reported"] = np.array([out.diag[f"f_hat_{k}"] for k in ("front", "rear", "left", "right")])

    return run_mission(dataclasses.replace(m, sim=sim, control=control), observe=observe if seen is not None else None)


def _position_error_m(run: SimRun) -> tuple[np.ndarray, np.ndarray]:
    tr = run.trace
    d = np.sqrt(sum((tr.column(f"{a}_m") - tr.column(f"{a}_ref_m")) ** 2 for a in ("north", "east", "up")))
    return tr.column("t_s"), d


# ---------------------------------------------------------------- the design


def test_the_effectiveness_is_one_less_the_lost_thrust_over_the_healthy_thrust(quad) -> None:  # type: ignore[no-untyped-def]
    """1 - l_i = 1 - K_m f_hat_i / F_i with F_i = K_m u_hover + dF_i: at hover thrust (dF = 0) a quarter of
    u_hover lost is 0.75; at half the hover thrust the same f_hat is half of it, 0.5; below a quarter of the
    hover thrust (idle, on the ground) no evidence; under a design for lambda = 0.8, a residual f' = 0 is 0.8."""
    u_h, f_h = quad.hover_pwm, quad.motor_gain_n * quad.hover_pwm
    eff = motor_effectiveness(quad, [0.25 * u_h, 0.25 * u_h, 0.0, 0.25 * u_h], [0.0, -0.5 * f_h, 0.0, -0.8 * f_h])
    np.testing.assert_allclose(eff[:3], [0.75, 0.5, 1.0], rtol=0, atol=1e-15)
    assert math.isnan(eff[3])
    np.testing.assert_allclose(motor_effectiveness(quad, np.zeros(4), np.zeros(4), np.full(4, 0.8)), 0.8, atol=1e-15)


def test_a_uniform_loss_is_the_healthy_problem_with_the_input_weight_over_c_squared(quad) -> None:  # type: ignore[no-untyped-def]
    """For lambda = c on every motor B_f = c B. With v = c du the plant is (A, B) driven by v, the cost
    du^T R du = v^T (R / c^2) v, the amplitude bound |du_i| <= d is |v_i| <= c d and the thrust-rate row
    c K_m omega du - omega dF is K_m omega v - omega dF: the faulty Theorem 6 problem is the healthy one with
    R / c^2 and the amplitude limit c d, on the same LMI variables (Y_v = c Y_f, X unchanged). So
    K_f = K_v / c and A + B_f K_f = A + B K_v, to the solver's tolerance (here the two problems differ
    only in the scaling of the amplitude rows; measured 9e-12 of |K|)."""
    c = 0.75
    faulty = aftc_problem(quad, effectiveness=[c] * 4)
    # the faulty trim u_hover / c leaves d = pwm_max - u_hover / c of headroom (129), less than the healthy one
    d = quad.pwm_max - quad.hover_pwm / c
    assert [b.limit for b in faulty.bounds if b.kind == "command"] == pytest.approx([d] * 4, abs=1e-15)
    bounds = tuple(LinearBound(b.name, b.F, b.H, c * b.limit, b.kind) if b.kind == "command"
                   else LinearBound(b.name, b.F, b.H / c, b.limit, b.kind) for b in faulty.bounds)
    healthy_v = dataclasses.replace(faulty, B=faulty.B / c, R=faulty.R / c ** 2, bounds=bounds)
    np.testing.assert_allclose(healthy_v.B, aftc_problem(quad).B, rtol=1e-15, atol=0)
    cache = SynthesisCache()
    k_f, k_v = cache.tracking(faulty).K, cache.tracking(healthy_v).K
    scale = np.abs(k_f).max()
    np.testing.assert_allclose(k_f, k_v / c, rtol=0, atol=1e-7 * scale)  # measured 9e-12
    np.testing.assert_allclose(faulty.A + faulty.B @ k_f, healthy_v.A + healthy_v.B @ k_v, rtol=0,
                               atol=1e-7 * np.abs(faulty.B @ k_f).max())


def test_the_faulty_design_keeps_the_healthy_error_dynamics_and_estimation_loop(quad) -> None:  # type: ignore[no-untyped-def]
    """Gamma' = diag(lambda)^-1 Gamma gives A + B diag(lambda) Gamma' = A + B Gamma, so P of (143) is the
    healthy design's; with k' = k / lambda^2 the loop (142) + (144) in g = lambda f' is the healthy one, so
    its 24 poles are the same (not only for a uniform loss: here the rear motor at 70 %, scenario 2)."""
    cache = SynthesisCache()
    healthy = design_quad_aftc(quad, cache=cache)
    lam = np.array([1.0, 0.7, 1.0, 1.0])
    faulty = design_quad_aftc(quad, cache=cache, effectiveness=lam)
    np.testing.assert_allclose(faulty.B, healthy.B * lam[None, :], rtol=1e-15, atol=0)
    np.testing.assert_allclose(faulty.E, healthy.E * lam[None, :], rtol=1e-15, atol=0)
    np.testing.assert_allclose(faulty.A + faulty.B @ faulty.Gamma, healthy.A + healthy.B @ healthy.Gamma,
                               rtol=0, atol=1e-12 * np.abs(healthy.B @ healthy.Gamma).max())
    np.testing.assert_allclose(faulty.error_feedback.P, healthy.error_feedback.P, rtol=1e-9,
                               atol=1e-9 * np.abs(healthy.error_feedback.P).max())
    poles_h, poles_f = np.sort_complex(estimation_poles(healthy)), np.sort_complex(estimation_poles(faulty))
    np.testing.assert_allclose(poles_f, poles_h, rtol=1e-9, atol=0)  # measured 4e-15
    assert faulty.trim_pwm[1] == pytest.approx(quad.hover_pwm / 0.7, rel=1e-15)


def test_a_loss_that_leaves_less_thrust_than_the_hover_needs_has_no_design(quad) -> None:  # type: ignore[no-untyped-def]
    """Scenario 1a: every motor at 40 % needs 0.0286 / 0.4 = 0.0715 PWM to hover, above pwm_max 0.05."""
    with pytest.raises(SynthesisError, match=r"motor 0 at effectiveness 0.400 needs PWM 0.0715 to hover, "
                                             r"outside \[0, 0.05\]"):
        aftc_problem(quad, effectiveness=[0.4] * 4)
    with pytest.raises(ValueError, match=r"effectiveness needs 4 numbers in \(0, 1\]"):
        aftc_problem(quad, effectiveness=[0.8, 0.8, 0.0, 0.8])


def test_the_law_refuses_a_design_that_is_not_its_redesign_and_changes_nothing(quad) -> None:  # type: ignore[no-untyped-def]
    healthy = design_quad_aftc(quad, cache=SynthesisCache())
    law = QuadAdaptiveController(healthy)
    est, before = law.estimator, law.design
    for wrong in ("a design", healthy, dataclasses.replace(healthy, gain=dataclasses.replace(
            healthy.gain, K=healthy.K[:, :16]), effectiveness=np.full(4, 0.8))):
        with pytest.raises(ValueError):
            law.adopt_resynthesis(wrong)
        assert law.design is before and law.estimator is est


# ---------------------------------------------------------------- in flight


@pytest.mark.parametrize("engine", ["compiled", "reference"])
def test_a_settled_loss_on_all_motors_is_redesigned_once_into_the_model(engine: str) -> None:
    """Once: the four estimates settle together, and stay at their levels after the re-design. The loss is
    then in the design model: the law's own f_hat (the residual beyond lambda) is under a tenth of the loss it estimated
    before (lambda is within 0.02 of the true 0.75, so the residual is at most 0.02 F / (K_m lambda) =
    0.001 PWM against 0.25 F / K_m = 0.0095), while the pipeline still reports the whole loss (the
    thesis's f_hat units: FTC telemetry and the failsafe read it). The hover after the switch is about
    as good as without: the adaptive law makes up the loss either way; the re-design changes how the
    gain answers what is left of the transient (measured: 0.0264 m RMS against 0.0278 m from the switch on;
    with the 3.2 s delay of a cold worker 0.0222 against 0.0219, benchmarks/bench_quad_resynthesis.py)."""
    seen_on: dict[str, np.ndarray] = {}
    seen_off: dict[str, np.ndarray] = {}
    on, off = _fly(RS, engine, seen=seen_on), _fly(None, engine, seen=seen_off)
    assert on.summary.completed and off.summary.completed and off.resyntheses == []
    [event] = on.resyntheses  # once: each motor's estimate stays at its designed level after the re-design
    req = event.request
    assert (req.law, req.channel, event.error) == ("quad-aftc", "FRONT+REAR+LEFT+RIGHT", None)
    # settled within the 0.02 band of a level below 0.9; every motor's true effectiveness is 0.75
    assert abs(req.effectiveness - 0.75) <= 0.02
    lam = np.array(req.solve.keywords["effectiveness"])
    np.testing.assert_allclose(lam, 0.75, atol=0.02)
    assert req.t_s >= FAULT_START_S + RS.settle_s
    assert event.in_use_t_s is not None and 0 <= event.in_use_t_s - (req.t_s + RS.delay_s) < 0.01 + 1e-9
    t_sw = event.in_use_t_s
    n = int(np.searchsorted(on.trace.column("t_s"), t_sw))  # the rows before the switch: one run
    for c in ("t_s", "north_m", "east_m", "up_m", "cmd_front", "cmd_rear"):
        np.testing.assert_array_equal(on.trace.column(c)[:n], off.trace.column(c)[:n])
    t, err_on = _position_error_m(on)
    _, err_off = _position_error_m(off)
    after = t >= t_sw
    assert np.sqrt(np.mean(err_on[after] ** 2)) <= 1.1 * np.sqrt(np.mean(err_off[after] ** 2))
    whole = seen_off["law_f_hat"]  # the thesis's design estimates the whole loss: 0.25 F / K_m
    np.testing.assert_allclose(whole, 0.25 * load_airframe("thesis-4.1").hover_pwm / 0.75, rtol=0.05)
    assert np.abs(seen_on["law_f_hat"]).max() < 0.1 * whole.min()
    np.testing.assert_allclose(seen_on["reported"], whole, rtol=0.05)


def test_a_loss_on_one_motor_redesigns_for_that_motor_alone() -> None:
    """Scenario 2 (the rear motor at 70 % from 20 s, sensor noise, a 1 N gust at 40-50 s): the request names
    REAR, designs it at its settled level (true 0.7) and the three motors whose estimates stay above the
    threshold as healthy (1 exactly)."""
    m = load_mission(ROOT / "missions/thesis/quad-4.2-scenario2.yaml")
    run = run_mission(dataclasses.replace(m, control=dataclasses.replace(m.control, resynthesis=RS)))
    assert run.summary.completed
    [event] = run.resyntheses
    assert (event.request.channel, event.error) == ("REAR", None)
    lam = np.array(event.request.solve.keywords["effectiveness"])
    assert lam[[0, 2, 3]].tolist() == [1.0, 1.0, 1.0] and lam[1] == event.request.effectiveness
    assert abs(lam[1] - 0.7) <= 0.02


def _hover_with_faults(rs: ResynthesisParams | None, seen: dict[str, np.ndarray],
                       faults: Callable[[Any], tuple[Any, ...]]) -> SimRun:
    """Scenario 2's hover without its gust and noise, 50 s of it (13 s past a second switch near 37 s), with
    the motor faults ``faults(rear)`` makes of the scenario's rear-motor fault; ``seen`` gets the last step's
    law f_hat."""
    m = load_mission(ROOT / "missions/thesis/quad-4.2-scenario2.yaml")
    [rear] = m.sim.faults
    sim = dataclasses.replace(m.sim, faults=tuple(faults(rear)), disturbances=(), noise=None)
    control = m.control if rs is None else dataclasses.replace(m.control, resynthesis=rs)
    [hover] = m.waypoints
    waypoints = (dataclasses.replace(hover, loiter_s=50.0),)

    def observe(plant, gnc, out) -> None:  # type: ignore[no-untyped-def]
        seen["law_f_hat"] = gnc.controller.fault_estimate

    return run_mission(dataclasses.replace(m, sim=sim, control=control, waypoints=waypoints), observe=observe)


def _fault_at(fault, **spec):  # type: ignore[no-untyped-def]
    """``fault`` with its spec's fields replaced (``motor=`` replaces the motor)."""
    motor = spec.pop("motor", fault.motor)
    return dataclasses.replace(fault, motor=motor, spec=dataclasses.replace(fault.spec, **spec))


def _with_and_without(fly: Callable[[ResynthesisParams | None, dict[str, np.ndarray]], SimRun],
                      ) -> tuple[SimRun, SimRun, dict[str, np.ndarray], dict[str, np.ndarray]]:
    """``fly`` with re-synthesis (RS) and without: both runs (each completed) and what each saw."""
    seen_on: dict[str, np.ndarray] = {}
    seen_off: dict[str, np.ndarray] = {}
    on, off = fly(RS, seen_on), fly(None, seen_off)
    assert on.summary.completed and off.summary.completed
    return on, off, seen_on, seen_off


def _hovers_no_worse_after(on: SimRun, off: SimRun, t0_s: float) -> None:
    """From ``t0_s`` on, the RMS position error with re-synthesis is at most 1.1 times that without."""
    t, err_on = _position_error_m(on)
    _, err_off = _position_error_m(off)
    after = t >= t0_s
    assert np.sqrt(np.mean(err_on[after] ** 2)) <= 1.1 * np.sqrt(np.mean(err_off[after] ** 2))


def _two_motor_losses(rs: ResynthesisParams | None, seen: dict[str, np.ndarray]) -> SimRun:
    """The rear motor at 80 % from 10 s and the left one at 80 % from 30 s."""
    return _hover_with_faults(rs, seen, lambda rear: (_fault_at(rear, start_s=10.0, value=0.2),
                                                      _fault_at(rear, motor="left", start_s=30.0, value=0.2)))


def test_a_second_motor_failing_later_is_redesigned_for_with_the_first_kept_at_its_level() -> None:
    """The rear motor, then 20 s later the left one, each at 80 %: two requests. The second names LEFT
    alone and designs it at its settled level with the rear one kept at the level the first request
    settled (not re-estimated, not healthy). Both losses are then in the design model: the law's own
    f_hat is under a tenth of what the thesis's design estimates for each (0.2 F / K_m). The hover after
    the second switch is at least as good as without re-design (measured: 0.0042 m RMS against 0.0084 m
    over 40-70 s of the 70 s hover)."""
    on, off, seen_on, seen_off = _with_and_without(_two_motor_losses)
    first, second = on.resyntheses
    assert [(e.request.channel, e.error) for e in (first, second)] == [("REAR", None), ("LEFT", None)]
    lam1 = np.array(first.request.solve.keywords["effectiveness"])
    lam2 = np.array(second.request.solve.keywords["effectiveness"])
    assert lam1[[0, 2, 3]].tolist() == [1.0, 1.0, 1.0] and abs(lam1[1] - 0.8) <= 0.02
    assert lam2[[0, 3]].tolist() == [1.0, 1.0] and lam2[1] == lam1[1] and abs(lam2[2] - 0.8) <= 0.02
    assert second.request.effectiveness == lam2[2]
    assert first.request.t_s >= 10.0 + RS.settle_s and second.request.t_s >= 30.0 + RS.settle_s
    assert second.in_use_t_s is not None
    whole = seen_off["law_f_hat"]  # the thesis's design: the whole loss of the rear and left motors
    np.testing.assert_allclose(whole[[1, 2]], 0.2 * load_airframe("thesis-4.1").hover_pwm / 0.8, rtol=0.05)
    assert np.abs(seen_on["law_f_hat"]).max() < 0.1 * whole[[1, 2]].min()
    _hovers_no_worse_after(on, off, second.in_use_t_s)


def _rear_loss_that_ends(rs: ResynthesisParams | None, seen: dict[str, np.ndarray]) -> SimRun:
    """The rear motor at 80 % over 10-30 s and healthy again after."""
    return _hover_with_faults(rs, seen, lambda rear: (_fault_at(rear, start_s=10.0, end_s=30.0, value=0.2),))


def test_a_motor_that_recovers_is_redesigned_back_to_healthy() -> None:
    """The rear motor at 80 % over 10-30 s: one request when its loss settles (REAR at 0.8), and one when it
    has been healthy again for settle_s (REAR at 1: the healthy design, every motor at 1). The law's own
    f_hat then goes back to about nothing, and the hover after the second switch is at least as good as
    without re-design (the rule of the tests above). Measured: 0.0166 m RMS over 35-60 s against 0.0226 m
    without re-design and 0.0172 m with the motor left designed at 0.8, whose law then carries the opposite
    residual in f_hat (6.9e-3 PWM against 1.3e-6): the gain is the model's consistency, not the tracking."""
    on, off, seen_on, _ = _with_and_without(_rear_loss_that_ends)
    loss, back = on.resyntheses
    assert [(e.request.channel, e.error) for e in (loss, back)] == [("REAR", None), ("REAR", None)]
    lam1 = np.array(loss.request.solve.keywords["effectiveness"])
    lam2 = np.array(back.request.solve.keywords["effectiveness"])
    assert lam1[[0, 2, 3]].tolist() == [1.0, 1.0, 1.0] and abs(lam1[1] - 0.8) <= 0.02
    assert lam2.tolist() == [1.0, 1.0, 1.0, 1.0] and back.request.effectiveness == 1.0
    assert loss.request.t_s >= 10.0 + RS.settle_s and back.request.t_s >= 30.0 + RS.settle_s
    assert back.in_use_t_s is not None
    assert np.abs(seen_on["law_f_hat"]).max() < 0.1 * 0.2 * load_airframe("thesis-4.1").hover_pwm / 0.8
    _hovers_no_worse_after(on, off, back.in_use_t_s)


def test_a_healthy_flight_never_redesigns_and_flies_as_without() -> None:
    on, off = _fly(RS, faults=False), _fly(None, faults=False)
    assert on.resyntheses == [] and on.summary.completed
    for c in ("t_s", "north_m", "east_m", "up_m", "cmd_front", "cmd_left"):
        np.testing.assert_array_equal(on.trace.column(c), off.trace.column(c))


def test_the_switch_keeps_the_command_and_moves_it_by_one_steps_change_of_the_mismatch_only() -> None:
    """At the switch the new law's command at the last step's error and reference (command_at) is the old
    law's, to rounding: the hand-over offset du = u_o - u_n makes it so. At the first step on the new design
    the unclipped PWM then differs from the old law's by the change over that one step of the mismatch a
    hard switch would make (du at k+1 less du at k), which is small against du itself: the mismatch is the
    gain change acting on the target model's transient, which moves on the scale of seconds, not of one
    0.01 s step (measured: 1.6e-6 PWM against a hard switch's 2.1e-4). A second re-design from the first
    keeps the command too, and moves f_hat as the re-basing says."""
    m = load_mission(SCENARIO_3)
    m = dataclasses.replace(m, control=dataclasses.replace(m.control, resynthesis=RS))
    kind = m.kind
    params = kind.load_params(kind.params_name(m))
    plant, gnc = kind.plant(params, m.sim), kind.pipeline(params, m)
    nav = plant.nav()
    gnc.start(kind.mission_route(m), nav)
    req = None
    while req is None:
        out = gnc.step(nav, plant.dt_s)
        req = gnc.take_resynthesis()
        plant.step(out.command)
        nav = plant.nav()
        assert nav.t_s < 60.0, "no re-design by 60 s"
    design = req.solve()
    old, hard = copy.deepcopy(gnc), copy.deepcopy(gnc)
    r = old.controller._last_reference
    u_before = old.controller.command_at(old.controller.last_error, r)
    gnc.adopt_resynthesis(req, design)
    hard.adopt_resynthesis(req, design)
    offset = hard.controller._handover_pwm.copy()  # u_o - u_n at the switch
    hard.controller._handover_pwm = None  # a hard switch: no hand-over offset
    new = gnc.controller
    np.testing.assert_allclose(new.command_at(new.last_error, r), u_before, rtol=0, atol=1e-15)
    pwm = {}
    for name, p in (("new", gnc), ("old", old), ("hard", hard)):
        p.step(nav, plant.dt_s)
        pwm[name] = np.asarray(p.controller.diagnostics()["pwm_unclipped"])
    jump, hard_jump = np.abs(pwm["new"] - pwm["old"]), np.abs(pwm["hard"] - pwm["old"])
    np.testing.assert_allclose(pwm["new"] - pwm["hard"], offset, rtol=0, atol=1e-15)
    assert np.abs(offset).max() > 1e-5  # the switch has something to hide: 2e-4 PWM, 0.5 % of the hover PWM
    assert jump.max() <= 0.1 * hard_jump.max()
    # a second re-design from the first (lambda_o != 1: the re-basing goes through the healthy thrust)
    for _ in range(50):
        out = gnc.step(nav, plant.dt_s)
        plant.step(out.command)
        nav = plant.nav()
    second = req.solve.func(*req.solve.args, effectiveness=(0.7, 0.7, 0.7, 0.7))
    law = gnc.controller
    r, u_before = law._last_reference, law.command_at(law.last_error, law._last_reference)
    f_before, lam_o, q = law.fault_estimate, law.design.effectiveness, law.design.quad
    healthy_pwm = (law._target[16:] + q.motor_gain_n * q.hover_pwm) / lam_o / q.motor_gain_n  # F^ / K_m
    gnc.adopt_resynthesis(req, second)
    np.testing.assert_allclose(law.command_at(law.last_error, r), u_before, rtol=0, atol=1e-15)
    # the delivered thrust is kept: lambda_n F^ - K_m lambda_n f_n = lambda_o F^ - K_m lambda_o f_o, so f moves by
    # (lambda_n - lambda_o) (F^ / K_m - f_o) / lambda_n: about -0.058 * (0.038 - 0.0004) / 0.7 = -0.0031 PWM
    expected = (0.7 - lam_o) * (healthy_pwm - f_before) / 0.7
    np.testing.assert_allclose(law.fault_estimate - f_before, expected, rtol=1e-9, atol=1e-15)
    assert np.all((expected > -0.0035) & (expected < -0.0025))


def test_control_resynthesis_in_a_quadrotor_mission_and_config() -> None:
    text = SCENARIO_3.read_text().replace("control: {law: quad-aftc}", "control: {law: quad-aftc, resynthesis: "
                                          "{enabled: true, threshold: 0.9, settle_s: 3, band: 0.02}}")
    m = parse_mission(text, "q.yaml")
    assert m.control.resynthesis == ResynthesisParams(enabled=True, threshold=0.9, settle_s=3.0, band=0.02)
    assert parse_mission(dump_yaml(m), "again.yaml").control.resynthesis == m.control.resynthesis
    line = next(i for i, s in enumerate(text.splitlines(), 1) if s.startswith("control:"))
    with pytest.raises(MissionError) as err:
        parse_mission(text.replace("law: quad-aftc", "law: quad-baseline"), "q.yaml")
    assert str(err.value).startswith(f"q.yaml:{line}: control.resynthesis.enabled: online re-synthesis re-designs "
                                     f"a law whose design takes the estimated motor effectiveness (quad-aftc); "
                                     f"control law quad-baseline has none"), str(err.value)
    config = """vehicle: quadrotor
airframe: thesis-4.1
autopilot: {url: "udpin:127.0.0.1:14550"}
gcs: {url: "udpin:127.0.0.1:14560"}
speed_mps: 0.8
control: {law: quad-normal, resynthesis: {enabled: true}}
"""
    with pytest.raises(MissionError, match=r"c.yaml:6: control.resynthesis.enabled: .*control law quad-normal"):
        parse_config(config, "c.yaml")
    cfg = parse_config(config.replace("quad-normal", "quad-aftc"), "c.yaml")
    assert cfg.control.resynthesis == ResynthesisParams(enabled=True)


# ---------------------------------------------------------------- a real daemon, lockstep SITL, over MAVLink

DAEMON_FAULT_S = 10.0
DAEMON_MISSION = f"""vehicle: quadrotor
airframe: thesis-4.1
frame: local
speed_mps: 100
guidance: {{lookahead_m: 2, acceptance_radius_m: 0.5}}
control: {{law: quad-aftc}}
waypoints:
  - {{north_m: 0, east_m: 0, up_m: 1, loiter_s: 40}}
sim:
  start: {{north_m: 0, east_m: 0, up_m: 0, heading_deg: 0}}
  duration_s: 45
  seed: 0
  dt_s: 0.01
  faults:
    - {{motor: front, kind: loe, value: 0.25, start_s: {DAEMON_FAULT_S:g}}}
    - {{motor: rear, kind: loe, value: 0.25, start_s: {DAEMON_FAULT_S:g}}}
    - {{motor: left, kind: loe, value: 0.25, start_s: {DAEMON_FAULT_S:g}}}
    - {{motor: right, kind: loe, value: 0.25, start_s: {DAEMON_FAULT_S:g}}}
"""


def _daemon_config(ap_port: int, gcs_port: int, log_dir: Path) -> str:
    """quad-aftc with re-synthesis; the actuator-fault failsafe continues: re-designing is this vehicle's
    answer to a 25 % loss it can still hover with, not landing."""
    return f"""vehicle: quadrotor
airframe: thesis-4.1
autopilot: {{url: "udpin:127.0.0.1:{ap_port}", heartbeat_timeout_s: 3}}
gcs: {{url: "udpin:127.0.0.1:{gcs_port}", heartbeat_timeout_s: 5}}
loop: {{rate_hz: 100, lockstep: true}}
speed_mps: 100
guidance: {{lookahead_m: 2, acceptance_radius_m: 0.5}}
control: {{law: quad-aftc, resynthesis: {{enabled: true, threshold: 0.9, settle_s: 3, band: 0.02}}}}
failsafe: {{actions: {{actuator_fault: continue}}}}
log: {{dir: "{log_dir}"}}
"""


def _popen(cwd: Path, log: str, *args: str) -> subprocess.Popen:  # type: ignore[type-arg]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "uvpilot.cli", *args], stdout=(cwd / log).open("w"),
                            stderr=subprocess.STDOUT, cwd=ROOT, env=env)


def _logs(tmp: Path) -> str:
    return "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}" for p in sorted(tmp.glob("*.log")))


@pytest.mark.slow
@pytest.mark.asyncio
@pytest.mark.timeout(300)
async def test_a_daemon_redesigns_quad_aftc_in_a_worker_and_says_when_and_why(tmp_path: Path,
                                                                               quad_synthesis_dir: Path,
                                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """A real daemon and a lockstep SITL quadrotor over 127.0.0.1: the estimate settles at the step the
    in-process run's does (the lockstep run is that run until the switch), the worker solves the re-design
    while the present gain flies, and the STATUSTEXT and the log say when and why."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(quad_synthesis_dir.parents[1]))  # the daemon's children inherit it
    path = tmp_path / "quad-loss.yaml"
    path.write_text(DAEMON_MISSION)
    mission = load_mission(path)
    local = run_mission(dataclasses.replace(mission, control=dataclasses.replace(
        mission.control, resynthesis=ResynthesisParams(enabled=True, threshold=0.9, settle_s=3.0, band=0.02))))
    [event] = local.resyntheses
    level = f"{event.request.effectiveness:.2f}"
    ap_port, gcs_port = free_udp_ports(2)
    config = tmp_path / "service.yaml"
    config.write_text(_daemon_config(ap_port, gcs_port, tmp_path / "daemon"))
    texts: list[str] = []
    reader = StatusTextReader()
    procs = [_popen(tmp_path, "daemon.log", "run", "--config", str(config))]
    try:
        procs.append(_popen(tmp_path, "sitl.log", "sitl", "--vehicle", "quadrotor", "--airframe", "thesis-4.1",
                            "--mission-sim", str(path), "--connect", f"udpout:127.0.0.1:{ap_port}", "--lockstep",
                            "--log", str(tmp_path / "sitl")))
        ep = await open_endpoint(f"udpout:127.0.0.1:{gcs_port}", source_system=255,
                                 source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
        try:
            assert await announce_and_wait(ep, 1, timeout_s=60.0) is not None, _logs(tmp_path)
            items = mission_to_items(mission)
            assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
            assert await start_mission(ep, 1), _logs(tmp_path)
            deadline = time.monotonic() + 200.0  # a deadline, not a pace: the loop ends when the text comes
            while time.monotonic() < deadline and not any("gain in use" in t or "flies on" in t for t in texts):
                msg = await ep.recv(timeout_s=0.5)
                if msg is not None and msg.get_type() == "STATUSTEXT" and (t := reader.feed(msg)) is not None:
                    texts.append(t)
        finally:
            ep.close()
    finally:
        codes = [stop_process(p) for p in procs]
    assert codes == [0, 0], _logs(tmp_path)
    said = [t for t in texts if "settled for" in t or "gain in use" in t]
    assert said and said[0] == (f"uvpilot: fault estimate FRONT+REAR+LEFT+RIGHT {level} settled for 3 s: "
                                f"re-designing quad-aftc; its present gain flies until then"), (texts, _logs(tmp_path))
    assert len(said) == 2 and said[1].startswith(f"uvpilot: FRONT+REAR+LEFT+RIGHT {level}: new quad-aftc gain in "
                                                 f"use after "), (texts, _logs(tmp_path))
    log = next((tmp_path / "daemon").glob("*-daemon.log")).read_text()
    assert (f"fault estimate FRONT+REAR+LEFT+RIGHT {level} settled for 3 s at t = {event.request.t_s:.2f} s: "
            f"re-designing") in log
    assert "the new quad-aftc gain flies from the next step" in log
