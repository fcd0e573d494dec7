"""The world's batched stepping (uvpilot.vehicles.usv.fleet_batch, uvpilot.kernels.fleet_*): the compiled
route-flying boats of a world advanced by one compiled call per period, the separations by compiled
kernels, must give what the per-vehicle path gives, to the bit; the vehicles the batch cannot take
keep the per-vehicle path in the same world, and the run says which and why."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.fleet import Obstacle, load_fleet, parse_fleet
from uvpilot.loading.missions import load_mission, parse_mission
from uvpilot.models.signals import ActuatorCommand
from uvpilot.sitl.trace import Trace
from uvpilot.sitl import world
from uvpilot.sitl.world import CompiledSeparationMonitor, SeparationMonitor, run_fleet
from uvpilot.vehicles.usv.fleet_batch import UsvFleetBatch, batch_refusal

from conftest import ROOT

HOME = "home: {lat_deg: 31.3, lon_deg: 121.4}"

# a: straight ALOS lanes with a loiter on the second waypoint and a return to launch (a held end);
# b: a Hermite ILOS route with a rudder stuck where it is from 20 s (its frozen value is state the
#    batch carries) and a thrust loss from 30 s, in a current; it passes between a buoy and a ferry;
# c: the same boat on the reference engine; d: its only waypoint on its start (no leg: the reference
#    follower flies it); e: a fixed-wing UAV (another kind) high above.
MIXED = f"""
name: mixed
collision_distance_m: 2.0
vehicles:
  - name: a
    system_id: 1
    mission:
      vehicle: usv
      vessel: thesis-3.1
      {HOME}
      speed_mps: 1.5
      path: straight
      guidance: {{law: alos, lookahead: {{min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}}, switching: along_track}}
      waypoints: [[30, 0], {{north_m: 30, east_m: 20, loiter_s: 6}}, [0, 20]]
      return_to_launch: true
      sim: {{start: {{north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 1.0}}, duration_s: 110,
             current: {{speed_mps: 0.2, direction_deg: 60}}}}
  - name: b
    system_id: 2
    mission:
      vehicle: usv
      vessel: thesis-3.1
      {HOME}
      speed_mps: 1.5
      path: hermite
      guidance: {{law: ilos}}
      waypoints: [[40, 60], [80, 40], [120, 80]]
      sim:
        start: {{north_m: 0, east_m: 50, heading_deg: 10, speed_mps: 1.5}}
        duration_s: 110
        current: {{speed_mps: 0.3, direction_deg: 200}}
        faults:
          - {{actuator: rudder, kind: stuck, start_s: 20, end_s: 26}}
          - {{actuator: thrust, kind: loe, value: 0.3, start_s: 30}}
  - name: c
    system_id: 3
    mission:
      vehicle: usv
      vessel: thesis-3.1
      {HOME}
      speed_mps: 1.5
      waypoints: [[-40, 0], [-40, 40]]
      sim: {{start: {{north_m: 0, east_m: -10, heading_deg: 180, speed_mps: 1.5}}, duration_s: 60,
             engine: reference}}
  - name: d
    system_id: 4
    mission:
      vehicle: usv
      vessel: thesis-3.1
      {HOME}
      speed_mps: 1.5
      waypoints: [[-20, -20]]
      sim: {{start: {{north_m: -20, east_m: -20, heading_deg: 0, speed_mps: 0.0}}, duration_s: 60}}
  - name: e
    system_id: 5
    mission:
      vehicle: fixedwing
      airframe: thesis-5.3
      frame: local
      {HOME}
      speed_mps: 139
      altitude_m: 300
      guidance: {{law: los, lookahead: 3000, switching: {{kind: circle, acceptance_radius_m: 600}}}}
      control: {{law: fw-lqr}}
      waypoints: [[0, 8000], [-8000, 8000]]
      sim: {{start: {{north_m: 0, east_m: 0, heading_deg: 90}}, duration_s: 60, dt_s: 0.02}}
obstacles:
  - {{name: buoy, north_m: 45, east_m: 52, radius_m: 2}}
  - {{name: ferry, north_m: 60, east_m: 90, radius_m: 5, velocity: {{north_mps: 0.2, east_mps: -0.4}}}}
"""


def _rows(trace: Trace) -> np.ndarray:
    return np.array([trace.column(name) for name in trace.names]).T


def _assert_same_runs(alone, batched) -> None:
    assert list(alone.runs) == list(batched.runs)
    for name, r in alone.runs.items():
        b = batched.runs[name]
        assert b.trace.names == r.trace.names and len(b.trace) == len(r.trace), name
        assert np.array_equal(_rows(b.trace), _rows(r.trace), equal_nan=True), name
        assert b.reached_at_s == r.reached_at_s, name
        wall = {"wall_time_s": 0.0, "real_time_factor": 0.0}  # the only figures that differ: wall clock
        assert dataclasses.replace(b.summary, **wall) == dataclasses.replace(r.summary, **wall), name
    assert batched.vehicles == alone.vehicles and batched.obstacle == alone.obstacle
    assert batched.sim_time_s == alone.sim_time_s and batched.failures == alone.failures


@pytest.fixture(scope="module")
def mixed_runs():
    fleet = parse_fleet(MIXED, "mixed.yaml", base_dir=ROOT)
    return fleet, run_fleet(fleet, batch=False), run_fleet(fleet, batch=True)


@pytest.mark.slow
def test_a_mixed_fleet_flies_the_same_traces_and_separations_batched_as_alone(mixed_runs):
    fleet, alone, batched = mixed_runs
    _assert_same_runs(alone, batched)
    # what the runs contain, so that the equality above covers the cases named at MIXED
    a, b = batched.runs["a"], batched.runs["b"]
    assert a.summary.completed and [k for k, _ in a.reached_at_s] == [0, 1, 2, 3]  # the launch point is seq 3
    # the loiter: a stays near waypoint 1 (30, 20) for 6 s after reaching it before it reaches waypoint 2
    (t1,), (t2,) = ([t for k, t in a.reached_at_s if k == i] for i in (1, 2))
    assert t2 - t1 > 6.0
    assert b.summary.completed and [k for k, _ in b.reached_at_s] == [0, 1, 2]
    # while the rudder is stuck (20-26 s) its output holds still, to the bit, at its value at 20 s
    t, rudder = b.trace.column("t_s"), b.trace.column("rudder")
    held = rudder[(t > 20.02) & (t < 25.98)]
    assert held.size > 250 and np.all(held == held[0]) and np.ptp(rudder[(t > 27) & (t < 40)]) > 0.0
    assert batched.obstacle is not None and batched.obstacle.between[0] == "b"


def test_the_run_says_which_vehicles_the_batch_took_and_why_the_others_fly_alone(mixed_runs):
    _, alone, batched = mixed_runs
    assert batched.batched == ("a", "b")
    why = batched.per_vehicle
    assert set(why) == {"c", "d", "e"}
    assert "reference engine" in why["c"] and "no leg" in why["d"] and "kind has no batched step" in why["e"]
    assert batched.describe_stepping().startswith("2 of 5 vehicles stepped in one compiled batch; per vehicle: c (")
    assert alone.batched == () and set(alone.per_vehicle) == {"a", "b", "c", "d", "e"}
    # one reason, many vehicles: the names once, cut short
    assert alone.describe_stepping(names_shown=2) == ("0 of 5 vehicles stepped in one compiled batch; "
                                                      "per vehicle: a, b and 3 more (batched stepping off)")
    assert batched.as_dict()["stepping"] == {"batched": 2, "per_vehicle": why}
    assert len(batched.tick_wall_s) == round(batched.sim_time_s / 0.02)


@pytest.mark.slow
def test_a_formation_leader_joins_the_batch_and_its_followers_fly_alone():
    # the shipped leader-follower formation, shortened: followers hear the batched leader's navigation
    fleet = load_fleet(ROOT / "missions" / "fleet-usv-formation.yaml")
    short = tuple(dataclasses.replace(m, mission=dataclasses.replace(
        m.mission, sim=dataclasses.replace(m.mission.sim, duration_s=90.0))) for m in fleet.members)
    fleet = dataclasses.replace(fleet, members=short)
    alone, batched = run_fleet(fleet, batch=False), run_fleet(fleet, batch=True)
    assert batched.batched == ("alpha",) and set(batched.per_vehicle) == {"bravo", "charlie"}
    assert all("formation follower" in why for why in batched.per_vehicle.values())
    _assert_same_runs(alone, batched)
    for name, rec in alone.formation.items():
        assert batched.formation[name].summary(30.0) == rec.summary(30.0)


def _boat(text_waypoints: str, start: str, law: str = "alos", path: str = "hermite"):
    m = parse_mission(f"""vehicle: usv
vessel: thesis-3.1
{HOME}
speed_mps: 1.5
path: {path}
guidance: {{law: {law}}}
waypoints: {text_waypoints}
sim:
  start: {start}
  duration_s: 100
  current: {{speed_mps: 0.2, direction_deg: 30}}
  faults: [{{actuator: rudder, kind: stuck, start_s: 3}}]
""", "boat.yaml", base_dir=ROOT)
    k = m.kind
    p = k.load_params(m.vessel)
    plant, pipe = k.plant(p, m.sim), k.pipeline(p, m)
    pipe.start(m.route(), plant.nav())
    return pipe, plant


def _pairs():
    return [_boat("[[40, 0], [40, 40]]", "{north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 1}"),
            _boat("[[0, 30], [30, 30]]", "{north_m: 5, east_m: 0, heading_deg: 45, speed_mps: 0}", "los", "straight")]


def _state(pipe, plant) -> list:
    k, s = plant.kernel_state(), pipe.batch_state()
    return [k[5].copy(), k[7].copy(), k[10].copy(), k[8].copy(), plant.step_index, s.pipe_s.copy(), s.fol_s.copy(),
            s.law_s.copy(), s.ctrl_s.copy(), (s.last.steering, s.last.throttle), pipe.active]


def _same(x, y) -> bool:
    return np.array_equal(np.asarray(x, dtype=float), np.asarray(y, dtype=float), equal_nan=True)


def test_boats_released_by_a_batch_stand_and_fly_on_as_boats_stepped_alone():
    # 300 periods in a batch, then 200 alone, against 500 alone: every state the same to the bit
    batched, alone = _pairs(), _pairs()
    batch = UsvFleetBatch([p for p, _ in batched], [q for _, q in batched], [1, 0], capacity=301)
    positions = np.zeros((2, 3))
    for _ in range(300):
        batch.step(positions)
    batch.release()
    for pipe, plant in alone:
        for _ in range(300):
            plant.step(pipe.step(plant.nav(), plant.dt_s).command)
    for (pb, qb), (pa, qa) in zip(batched, alone):
        assert qb.step_index == qa.step_index == 300
        for x, y in zip(_state(pb, qb), _state(pa, qa)):
            assert _same(x, y), (x, y)
    # the batch wrote each boat's position at its world place (slots 1, 0)
    assert np.array_equal(positions[1], alone[0][1].position_ned_m())
    assert np.array_equal(positions[0], alone[1][1].position_ned_m())
    for group in (batched, alone):
        for pipe, plant in group:
            for _ in range(200):
                plant.step(pipe.step(plant.nav(), plant.dt_s).command)
    for (pb, qb), (pa, qa) in zip(batched, alone):
        for x, y in zip(_state(pb, qb), _state(pa, qa)):
            assert _same(x, y), (x, y)
    # the stuck rudder froze in the batch; the released plant holds that value
    rudder_faults_b, rudder_faults_a = qb.kernel_state()[8], qa.kernel_state()[8]
    assert rudder_faults_b[0, 5] == 1.0 and rudder_faults_b[0, 4] == rudder_faults_a[0, 4]


def test_a_boat_whose_row_block_is_full_stops_the_batch_before_it_writes_past_the_block():
    batched = _pairs()
    batch = UsvFleetBatch([p for p, _ in batched], [q for _, q in batched], [0, 1], capacity=3)
    positions = np.zeros((2, 3))
    for _ in range(3):
        batch.step(positions)
    assert batch.n_rows.tolist() == [3, 3]
    before = batch.rows.copy()
    with pytest.raises(RuntimeError, match="boat 0 of the batch has filled its 3 trace rows"):
        batch.step(positions)
    assert batch.step_index == 3 and np.array_equal(batch.rows, before, equal_nan=True)  # nothing stepped
    batch.n_rows[0] = 0  # boat 0's rows taken; boat 1's block is still full
    with pytest.raises(RuntimeError, match="boat 1 of the batch"):
        batch.step(positions)
    batch.n_rows[1] = 0
    batch.step(positions)
    assert batch.n_rows.tolist() == [1, 1] and batch.step_index == 4


def test_a_batch_refuses_what_it_cannot_step_and_says_why():
    pipe, plant = _pairs()[0]
    assert batch_refusal(pipe, plant) is None
    fresh_pipe = type(pipe)(pipe.params)
    assert "no route started" in batch_refusal(fresh_pipe, plant)
    assert "pipeline is the reference engine" in batch_refusal(pipe._reference, plant)
    with pytest.raises(ValueError, match="cannot join the batch: its route is not flown compiled"):
        UsvFleetBatch([fresh_pipe], [plant], [0], capacity=10)


def test_what_a_batch_takes_is_the_pipelines_and_plants_own_state_and_resume_hands_back_the_rest():
    """batch_state and kernel_state give the live arrays (a step moves them), so a batch's write-back is what
    the next step flies from; resume_from_batch sets the held command and keeps a finished route finished."""
    pipe, plant = _pairs()[0]
    st = pipe.batch_state()
    plant_state = plant.kernel_state()[5]
    before = (st.pipe_s.copy(), st.fol_s.copy(), st.law_s.copy(), st.ctrl_s.copy(), st.out.copy(), plant_state.copy())
    for _ in range(250):  # 5 s: the sideslip estimate has moved too
        plant.step(pipe.step(plant.nav(), plant.dt_s).command)
    for live, old in zip((st.pipe_s, st.fol_s, st.law_s, st.ctrl_s, st.out, plant_state), before):
        assert not _same(live, old)  # each moved with the steps: the arrays themselves, not copies
    assert plant.state is plant_state and st.route.route_of_point == pipe.batch_state().route.route_of_point
    held = ActuatorCommand(0.25, 0.5)
    pipe.resume_from_batch(held, False, ())
    nan_nav = dataclasses.replace(plant.nav(), yaw_rad=math.nan)
    assert pipe.step(nan_nav, plant.dt_s).command == held  # a non-finite state holds the last command
    assert pipe.active
    pipe.resume_from_batch(held, True, ())
    pipe.resume_from_batch(held, False, ())
    assert not pipe.active  # the batch ended the route: a later resume does not restart it
    with pytest.raises(ValueError, match="no route started"):
        type(pipe)(pipe.params).batch_state()


def test_a_plant_with_disturbances_cannot_join_a_batch():
    from uvpilot.vehicles.usv.compiled_plant import CompiledUsv

    mission = load_mission(ROOT / "missions" / "thesis" / "sf-scenario1.yaml")  # a sway force from 60 s
    assert mission.sim.disturbances
    plant = CompiledUsv(load_vessel(mission.vessel), mission.sim)
    assert "disturbances (sim.disturbances)" in plant.batch_refusal()
    _, calm = _pairs()[0]
    assert calm.batch_refusal() is None


def test_a_batch_refuses_the_lpv_plant_and_the_adaptive_ftc_law():
    """The batch steps every boat with the los-heading GNC step and the 3-DOF plant step; the campaign's
    compiled LPV plant (178) and adaptive-ftc law must fly the per-vehicle path, which runs their kernels."""
    from uvpilot.vehicles.usv.compiled_pipeline import CompiledGncPipeline
    from uvpilot.vehicles.usv.compiled_plant import CompiledUsv
    from uvpilot.vehicles.usv.pipeline import GncParams

    mission = load_mission(ROOT / "missions" / "campaigns" / "usv-rudder.yaml")
    vessel = load_vessel(mission.vessel)
    pipe = CompiledGncPipeline(GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control))
    plant = CompiledUsv(vessel, mission.sim)
    pipe.start(mission.route(), plant.nav())
    assert "LPV model (178)" in batch_refusal(pipe, plant)
    _, los_plant = _pairs()[0]
    assert "adaptive-ftc, which the batch's GNC step (los-heading) does not fly" in batch_refusal(pipe, los_plant)


def test_a_batch_names_the_4_4_law_it_refuses():
    mission = load_mission(ROOT / "missions" / "thesis" / "lpv-scenario1.yaml")
    kind = mission.kind
    pipe = kind.pipeline(kind.load_params(kind.params_name(mission)), mission, None)
    _, los_plant = _pairs()[0]
    pipe.start(kind.mission_route(mission), los_plant.nav())
    assert "lpv-ftc, which the batch's GNC step (los-heading) does not fly" in batch_refusal(pipe, los_plant)


# ------------------------------------------------------------------ separations: compiled = numpy

def _both(names, obstacles):
    return SeparationMonitor(names, obstacles), CompiledSeparationMonitor(names, obstacles)


def test_the_compiled_separations_by_hand():
    _, mon = _both(["a", "b", "c"], [Obstacle("rock", 0.0, 10.0, 2.0)])
    # a-b 5 m apart (3-4-5); the rock centre 10 m east of a: b's clearance sqrt(3^2 + 6^2) - 2
    mon.update(0.0, np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0], [100.0, 0.0, 0.0]]))
    assert (mon.vehicles.between, mon.vehicles.distance_m) == (("a", "b"), 5.0)
    assert mon.obstacle.between == ("b", "rock") and mon.obstacle.distance_m == math.hypot(3.0, 6.0) - 2.0
    mon.update(2.5, np.array([[0.0, 9.0, 0.0], [50.0, 0.0, 0.0], [50.0, 0.0, -1.0]]))  # b over c, a in the rock
    assert (mon.vehicles.between, mon.vehicles.distance_m, mon.vehicles.t_s) == (("b", "c"), 1.0, 2.5)
    assert (mon.obstacle.between, mon.obstacle.distance_m, mon.obstacle.t_s) == (("a", "rock"), -1.0, 2.5)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_compiled_separations_equal_the_monitors_on_ties_and_random_fleets(seed):
    rng = np.random.default_rng(seed)
    n = 40
    names = [f"v{i}" for i in range(n)]
    obstacles = [Obstacle("buoy", 3.0, 4.0, 1.0), Obstacle("ferry", 50.0, -20.0, 6.0, north_mps=-2.0, east_mps=1.0)]
    ref, fast = _both(names, obstacles)
    # a shuffled 2 m lattice: dozens of pairs tie at exactly 2 m and many boats tie from the buoy;
    # then random fleets whose minima move, with 3-D offsets
    lattice = np.array([[2.0 * (i // 8), 2.0 * (i % 8), 0.0] for i in range(n)])
    frames = [rng.permutation(lattice)] + [rng.normal(scale=5.0, size=(n, 3)) for _ in range(5)]
    for k, p in enumerate(frames):
        ref.update(0.5 * k, p)
        fast.update(0.5 * k, p)
        assert fast.vehicles == ref.vehicles and fast.obstacle == ref.obstacle
    assert ref.vehicles.distance_m < 2.0 and ref.vehicles.t_s > 0.0  # a random frame came closer than the lattice


@pytest.mark.parametrize("n, spread_m", [(2, 10.0), (3, 0.0), (300, 5.0), (300, 400.0)])
def test_the_compiled_closest_pair_equals_numpys_on_large_and_coincident_fleets(n, spread_m):
    # a 300-boat cloud (many pairs swept), a spread one (few), boats on one point (every distance 0), and
    # a grid whose rows share a north coordinate (equal north gaps, equal distances)
    rng = np.random.default_rng(n)
    names = [f"v{i}" for i in range(n)]
    grid = np.array([[7.0 * (i // 17), 3.0 * (i % 17), 0.0] for i in range(n)])
    for p in (rng.normal(scale=spread_m, size=(n, 3)), rng.permutation(grid), grid[::-1].copy()):
        ref, fast = _both(names, ())
        ref.update(1.0, p)
        fast.update(1.0, p)
        assert fast.vehicles == ref.vehicles


def test_a_nan_position_is_recorded_as_numpy_finds_it():
    ref, fast = _both(["a", "b", "c"], [Obstacle("rock", 0.0, 0.0, 1.0)])
    p = np.array([[0.0, 0.0, 0.0], [math.nan, 1.0, 0.0], [3.0, 4.0, 0.0]])
    ref.update(0.0, p)
    fast.update(0.0, p)
    assert fast.vehicles.between == ref.vehicles.between == ("a", "b") and math.isnan(fast.vehicles.distance_m)
    assert fast.obstacle.between == ref.obstacle.between == ("b", "rock") and math.isnan(fast.obstacle.distance_m)


@pytest.mark.slow
@pytest.mark.parametrize("block_rows", [None, 1])
def test_a_fleet_thinned_to_a_row_each_half_second_keeps_every_25th_row_and_the_same_summaries(mixed_runs, block_rows,
                                                                                              monkeypatch):
    # trace_every_s 0.5 = 25 steps of 0.02 s: a period that does not divide the batch's blocks of 512 rows; with
    # blocks of one row each batched boat's row moves into its trace every tick, a boat's place past the block's
    # size included (a block that overflowed would write into the next boat's)
    if block_rows is not None:
        monkeypatch.setattr(world, "TRACE_BLOCK_ROWS", block_rows)
    fleet, alone, _ = mixed_runs
    thin_fleet = parse_fleet("trace_every_s: 0.5\n" + MIXED, "mixed.yaml", base_dir=ROOT)
    assert thin_fleet.trace_every_steps == 25 and fleet.trace_every_steps == 1
    for batch in (False, True):
        thin = run_fleet(thin_fleet, batch=batch)
        assert thin.batched == (("a", "b") if batch else ())
        for name, r in alone.runs.items():
            t = thin.runs[name]
            assert t.trace.names == r.trace.names and t.trace.rows_seen == len(r.trace), name
            assert np.array_equal(_rows(t.trace), _rows(r.trace)[::25], equal_nan=True), (name, batch)
            assert t.reached_at_s == r.reached_at_s, name
            got, want = t.summary.as_dict(), r.summary.as_dict()
            for k in set(got) - {"wall_time_s", "real_time_factor"}:
                # the cross-track RMS's sum of squares is added block by block: to its rounding, the rest to the bit
                if "rms" in k:
                    assert got[k] == pytest.approx(want[k], rel=1e-12, nan_ok=True), (name, k)
                else:
                    assert got[k] == want[k] or (got[k] != got[k] and want[k] != want[k]), (name, k)  # NaN: both
        assert thin.vehicles == alone.vehicles and thin.obstacle == alone.obstacle
        assert thin.sim_time_s == alone.sim_time_s and thin.failures == alone.failures
