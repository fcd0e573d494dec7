"""The USV plant's kernels built ahead of time (:mod:`uvpilot.kernels.aot`, part ``usv-plant``).

A built kernel does not check its arguments' types, so what makes it safe is tested here: it is built
with exactly the signatures the plant's warm-up gives numba's JIT (so are the GNC step's part, the
fixed-wing's and the quadrotor's, whose other tests are tests/test_aot_gnc_kernels.py,
tests/test_aot_fixedwing_kernels.py and tests/test_aot_quad_kernels.py; and ``tests/test_kernel_warmup.py`` requires the compiled plant's own calls to have those: a loop stepped after the warm-up compiles
nothing); the plant steps the built kernels when they are there; and they fly every kind of world the
compiled plant takes (both models, a current, disturbances constant and sine, each kind of fault,
scheduled and injected, a payload change) to the same state as numba's kernels, to the bit, at every
step. Then what happens where they cannot be built (no C compiler): the JIT flies, the reason is kept,
and no later process tries again. The session built them at collection (tests/conftest.py warms every
part; a failed build fails these tests, as a machine that cannot build them is not this kind).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import uvpilot.shipped
from uvpilot.kernels import aot
from uvpilot.kernels import usv_plant
from uvpilot.loading.missions import load_mission
from uvpilot.models.faults import FaultSpec
from uvpilot.models.signals import ActuatorCommand
from uvpilot.vehicles.usv.compiled_plant import CompiledUsv, plant_kernels

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions"


@pytest.mark.parametrize(("part", "warm_up"), [("usv-plant", "warm_plant_kernels"), ("usv-gnc", "warm_gnc_kernels"),
                                              ("fixedwing", "warm_fixedwing_kernels"), ("quadrotor", "warm_quad_kernels")])
def test_each_part_is_built_with_the_signatures_its_warm_up_gives_the_jit(part: str, warm_up: str) -> None:
    # the plant's here, the GNC step's in tests/test_aot_gnc_kernels.py, the fixed-wing's and the quadrotor's in
    # tests/test_aot_fixedwing_kernels.py and tests/test_aot_quad_kernels.py
    built = aot.signatures(part)
    assert built is not None, f"the session's warm-up did not build {part} ahead of time"
    assert set(built) == set(aot.exported_names(part))
    probe = textwrap.dedent(f"""
        import json
        from uvpilot.kernels import aot, warm
        warm.{warm_up}()
        k = aot.jit_kernels("{part}")
        print(json.dumps({{n: [str(getattr(k, n).overloads[s].signature) for s in getattr(k, n).signatures]
                           for n in aot.exported_names("{part}")}}))
    """)
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout.splitlines()[-1]) == {name: [sig] for name, sig in built.items()}


def test_a_compiled_plant_steps_the_built_kernels_when_they_are_there() -> None:
    m = load_mission(MISSIONS / "lake-survey.yaml")
    built = aot.load("usv-plant")
    assert built is not None and plant_kernels().source is built
    plant = CompiledUsv(m.kind.load_params(m.kind.params_name(m)), m.sim)
    assert plant._k.source is built
    # a copy (copy.deepcopy: a fork of a run) steps the same kernels, where a module cannot be copied, and flies on
    # as the plant it was copied from
    twin = copy.deepcopy(plant)
    assert twin._k is plant._k
    for _ in range(50):
        plant.step(ActuatorCommand(0.1, 0.5))
        twin.step(ActuatorCommand(0.1, 0.5))
    assert twin.nav() == plant.nav()


def _every_fault(mission):  # type: ignore[no-untyped-def]
    """``mission`` with each kind of fault on each actuator, one after the other (and one overlapping)."""
    faults = (FaultSpec("rudder", "loe", 20.0, 60.0, 0.4), FaultSpec("rudder", "bias", 50.0, 90.0, 0.05),
              FaultSpec("rudder", "stuck", 100.0, 140.0), FaultSpec("rudder", "outage", 150.0, 170.0),
              FaultSpec("thrust", "loe", 30.0, 80.0, 0.5), FaultSpec("thrust", "bias", 70.0, 120.0, -20.0),
              FaultSpec("thrust", "stuck", 130.0, 160.0), FaultSpec("thrust", "outage", 180.0, 190.0))
    return dataclasses.replace(mission, sim=dataclasses.replace(mission.sim, faults=faults))


#: a world of each kind the compiled plant takes: (mission, what it adds, a change to it)
WORLDS = [
    ("lake-survey.yaml", "3dof, a current, a rudder loss of effectiveness", None),
    ("thesis/aftc-scenario2.yaml", "3dof, sine disturbances", None),
    ("thesis/sf-scenario1.yaml", "3dof, a constant sway force", None),
    ("thesis/alos-scenario1.yaml", "3dof, every kind of fault on both actuators", _every_fault),
    ("thesis/lpv-scenario1.yaml", "lpv-178, payload changes", None),
    ("thesis/lpv-scenario2.yaml", "lpv-178, a rudder loss of effectiveness", None),
    ("thesis/lpv-scenario2.yaml", "lpv-178, every kind of fault on both actuators", _every_fault),
]


@pytest.mark.parametrize(("name", "what", "change"), WORLDS, ids=[f"{n}: {w}" for n, w, _ in WORLDS])
def test_the_built_kernels_fly_as_numbas_to_the_bit_at_every_step(name: str, what: str, change) -> None:
    m = load_mission(MISSIONS / name)
    if change is not None:
        m = change(m)
    params = m.kind.load_params(m.kind.params_name(m))
    built = aot.load("usv-plant")
    assert built is not None
    a, b = CompiledUsv(params, m.sim, kernels=built), CompiledUsv(params, m.sim, kernels=usv_plant)
    pipe = m.kind.pipeline(params, m)
    nav = a.nav()
    pipe.start(m.kind.mission_route(m), nav)
    n = int(m.sim.duration_s * 1000.0 / a.dt_ms)
    injected = FaultSpec("rudder", "stuck", a.t_s + 0.5 * m.sim.duration_s)
    for k in range(n):
        if k == n // 3:  # MAV_CMD_INJECT_FAILURE and a repair, as a ground station's fault test sends them
            a.inject_fault(injected), b.inject_fault(injected)
        if k == 2 * n // 3:
            a.clear_faults("thrust"), b.clear_faults("thrust")
        cmd = pipe.step(nav, a.dt_s).command
        a.step(cmd), b.step(cmd)
        assert np.array_equal(a.state, b.state), (k, a.state, b.state)
        assert a.actuator_outputs() == b.actuator_outputs(), k
        if a._lpv:
            assert a.mass_kg == b.mass_kg, k
        nav = a.nav()
        assert nav == b.nav(), k
    assert a.truth() == b.truth()


_NO_COMPILER = textwrap.dedent("""
    import json, logging, os, sys
    logging.basicConfig(level=logging.WARNING, stream=sys.stdout, format="%(name)s %(message)s")
    from uvpilot.kernels import aot, warm
    from uvpilot.loading.missions import load_mission
    from uvpilot.vehicles.usv.compiled_plant import CompiledUsv
    from uvpilot.kernels import usv_plant
    warm.warm_plant_kernels()  # numba's kernels, from the session's cache
    os.environ["XDG_CACHE_HOME"] = sys.argv[1]  # the built kernels' directory only: numba keeps its own
    os.environ.pop("NUMBA_CACHE_DIR")
    os.environ["CC"] = os.path.join(sys.argv[1], "no-such-compiler")
    first = aot.build("usv-plant")
    again = aot.build("usv-plant")  # the failure is kept: no second try
    m = load_mission(sys.argv[2])
    plant = CompiledUsv(m.kind.load_params(m.kind.params_name(m)), m.sim)
    print(json.dumps({"first": first, "again": again, "settled": aot.settled("usv-plant"),
                      "jit": plant._k.plant_step is usv_plant.plant_step, "cached": warm.part_cached("plant")}))
""")


def test_without_a_c_compiler_the_jit_flies_says_why_and_no_later_process_tries_again(tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, "-c", _NO_COMPILER, str(tmp_path), str(MISSIONS / "lake-survey.yaml")],
                       capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    lines = r.stdout.splitlines()
    assert json.loads(lines[-1]) == {"first": None, "again": None, "settled": True, "jit": True, "cached": True}
    warned = [line for line in lines if line.startswith("uvpilot.kernels.aot ")]
    assert len(warned) == 1 and "not built ahead of time (numba's JIT steps it)" in warned[0], lines
    failed = list(tmp_path.glob("uvpilot/kernels/*/aot/usv-plant.*.failed"))
    assert len(failed) == 1 and failed[0].read_text(encoding="utf-8").strip(), failed
