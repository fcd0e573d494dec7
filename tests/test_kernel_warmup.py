"""What a process loads before its loop (issue 12, section 4): a USV daemon's compiled pipeline and a USV SITL's
compiled plant none of numba's (they step the GNC and the plant kernels built ahead of time,
:mod:`uvpilot.kernels.aot`, without importing numba; so do a fixed-wing's and a quadrotor's), ``uvpilot sim`` the
whole-run kernel where it flies;
and a process that steps no compiled kernels (a ground-station tool) does not import numba at all (about
0.2 s of import and 0.5 s of first load that it would never use); every vehicle kind's daemon and SITL
steps compiled kernels now, on its default engine.

Each case runs in a fresh interpreter (this session warmed every kernel at collection) and reads which
kernels hold compiled code afterwards: numba's ``Dispatcher.signatures`` lists what a process loaded or
compiled. The kernel cache is the session's (XDG_CACHE_HOME is inherited), warm by then.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

_PROBE = textwrap.dedent("""
    import json, sys
    from uvpilot.loading.missions import load_mission
    from uvpilot.vehicles.usv.pipeline import GncParams
    mission = load_mission(sys.argv[2])
    kind = mission.kind
    params = kind.load_params(kind.params_name(mission))
    if sys.argv[1] == "pipeline":
        kind.pipeline(params, mission)
    elif sys.argv[1] == "plant":
        kind.plant(params, mission.sim)
    else:
        from uvpilot.sitl.inprocess import run_mission
        run_mission(mission)
    from uvpilot.kernels import gnc, los, usv_loop, usv_plant
    print(json.dumps({"gnc_step": len(gnc.gnc_step.signatures),
                      "gnc_step_packed": len(gnc.gnc_step_packed.signatures),
                      "law_reset": len(los.law_reset.signatures),
                      "plant_step": len(usv_plant.plant_step.signatures),
                      "nav_values": len(usv_plant.nav_values.signatures), "fly": len(usv_loop.fly.signatures)}))
""")


def _loaded(role: str, mission: str) -> dict[str, int]:
    r = subprocess.run([sys.executable, "-c", _PROBE, role, str(ROOT / mission)], capture_output=True, text=True,
                       timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.splitlines()[-1])


@pytest.mark.parametrize(("role", "wanted"), [
    # a daemon steps the GNC kernels, on their build ahead of time (the session built them): numba's none
    ("pipeline", set()),
    # a SITL steps the plant, on its kernels built ahead of time (the session built them): numba's none
    ("plant", set()),
    # uvpilot sim: the whole-run kernel (the pipeline and the plant built before the run step the built kernels)
    ("sim", {"fly"}),
])
def test_a_process_loads_the_kernels_it_steps_and_no_others(role: str, wanted: set[str]) -> None:
    loaded = _loaded(role, "missions/thesis/alos-scenario1.yaml")
    assert {k for k, n in loaded.items() if n > 0} == wanted, loaded


def test_an_unknown_kernel_part_is_refused_by_name() -> None:
    import logging

    from uvpilot.vehicles.kernel_warmup import warm_announced

    with pytest.raises(ValueError, match="kernel part must be one of .*'gnc'.*got 'gcn'"):
        warm_announced(logging.getLogger("test"), "gcn")


_NUMBA_PROBE = textwrap.dedent("""
    import sys
    what, path = sys.argv[1], sys.argv[2]
    if what == "daemon":
        from uvpilot.loading.formation_member import load_vehicle_config
        from uvpilot.service.daemon import Daemon, VehicleContext
        cfg = load_vehicle_config(path)
        Daemon([VehicleContext.build(cfg, cfg.kind.load_params(cfg.kind.params_name(cfg)))])
    elif what == "plant":
        from uvpilot.loading.missions import load_mission
        import uvpilot.sitl.world_peer  # noqa: F401
        m = load_mission(path)
        m.kind.plant(m.kind.load_params(m.kind.params_name(m)), m.sim)
    elif what == "sim":  # uvpilot sim: the whole run in one call of numba's whole-run kernel
        from uvpilot.loading.missions import load_mission
        from uvpilot.sitl.inprocess import run_mission
        run_mission(load_mission(path))
    else:
        import uvpilot.cli, uvpilot.service.ground_station, uvpilot.service.param_transfer  # noqa: F401
        from uvpilot.loading.missions import load_mission
        load_mission(path)  # what `uvpilot mission validate` and `uvpilot upload` read
    print("numba" in sys.modules)
""")


@pytest.mark.parametrize(("what", "path", "numba"), [
    ("daemon", "config/quad-sitl.yaml", False),  # the quadrotor's kernels built ahead of time
    ("plant", "missions/quad-example.yaml", False),
    ("daemon", "config/fixedwing-sitl.yaml", False),  # the fixed-wing's kernels built ahead of time
    ("plant", "missions/fixedwing-square.yaml", False),
    ("tools", "missions/lake-survey.yaml", False),  # a USV mission read by a ground-station tool
    ("tools", "missions/quad-example.yaml", False),
    ("daemon", "config/usv-sitl.yaml", False),  # the GNC kernels built ahead of time (uvpilot.kernels.aot)
    ("plant", "missions/lake-survey.yaml", False),  # the USV plant's kernels built ahead of time (uvpilot.kernels.aot)
    ("sim", "missions/thesis/alos-scenario1.yaml", True),  # the whole-run kernels are numba's
    ("sim", "missions/thesis/fixedwing-rudder-stuck.yaml", True),
])
def test_only_a_process_that_steps_compiled_kernels_imports_numba(what: str, path: str, numba: bool) -> None:
    r = subprocess.run([sys.executable, "-c", _NUMBA_PROBE, what, str(ROOT / path)], capture_output=True, text=True,
                       timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split()[-1] == str(numba), r.stdout


def test_a_process_that_holds_the_kernels_does_not_read_the_cache_again(monkeypatch) -> None:
    # a campaign builds a pipeline and a plant per case: the cache look (milliseconds) is paid once per process
    import uvpilot.kernels.warm as warm
    from uvpilot.loading.missions import load_mission

    mission = load_mission(ROOT / "missions/thesis/alos-scenario1.yaml")
    kind = mission.kind
    params = kind.load_params(kind.params_name(mission))
    kind.pipeline(params, mission), kind.plant(params, mission.sim)  # loaded now, whatever ran before
    looks: list[int] = []
    monkeypatch.setattr(warm, "kernels_cached", lambda: looks.append(1) or True)
    monkeypatch.setattr(warm, "part_cached", lambda part: looks.append(1) or True)
    pipeline, plant = kind.pipeline(params, mission), kind.plant(params, mission.sim)
    assert looks == []
    assert type(pipeline).__name__ == "CompiledGncPipeline" and type(plant).__name__ == "CompiledUsv"


_PART_THEN_FLY = textwrap.dedent("""
    import importlib, json, logging, pkgutil, sys
    from pathlib import Path
    from numba.core.registry import CPUDispatcher
    import uvpilot.kernels as pkg
    from uvpilot.loading.catalogue import load_vessel
    from uvpilot.loading.missions import load_mission
    from uvpilot.models.signals import ActuatorCommand
    from uvpilot.vehicles.usv.compiled_pipeline import CompiledGncPipeline
    from uvpilot.kernels import aot, usv_plant
    from uvpilot.vehicles.usv.compiled_plant import CompiledUsv
    from uvpilot.vehicles.kernel_warmup import warm_announced
    from uvpilot.vehicles.usv.pipeline import GncParams
    from uvpilot.vehicles.usv.plant import SimulatedUsv

    mods = [importlib.import_module("uvpilot.kernels." + m.name) for m in pkgutil.iter_modules(pkg.__path__)]
    kernels = {f"{m.__name__}.{k}": v for m in mods for k, v in vars(m).items() if isinstance(v, CPUDispatcher)}
    role, gained = sys.argv[1], {}
    for name in sys.argv[2:]:
        mission = load_mission(Path(name))
        vessel = load_vessel(mission.vessel)
        if role == "pipeline":  # the daemon's half where its kernels are not built ahead of time: the warm-up,
            # then numba's; the plant here is the reference
            warm_announced(logging.getLogger(), "gnc")
            pipe = CompiledGncPipeline(GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control),
                                       kernels=aot.jit_kernels("usv-gnc"))
            plant = SimulatedUsv(vessel, mission.sim)
        else:  # the SITL's half where its kernels are not built ahead of time: the warm-up, then numba's
            warm_announced(logging.getLogger(), "plant")
            pipe, plant = None, CompiledUsv(vessel, mission.sim, kernels=usv_plant)  # under a fixed demand
        before = {k: len(v.signatures) for k, v in kernels.items()}
        nav = plant.nav()
        if pipe is not None:
            pipe.start(mission.route(), nav)
        for _ in range(500):
            cmd = pipe.step(nav, plant.dt_s).command if pipe is not None else ActuatorCommand(0.3, 0.8)
            plant.step(cmd)
            nav = plant.nav()
        gained.update({k: len(v.signatures) - before[k] for k, v in kernels.items() if len(v.signatures) != before[k]})
    print(json.dumps(gained))
""")


@pytest.mark.parametrize("role", ["pipeline", "plant"])
def test_what_a_part_warms_is_all_its_loop_steps(role: str) -> None:
    # the narrower warm-up must still leave nothing to compile or load in the loop: in a fresh process, build
    # only the daemon's (or the SITL's) half, which warms its part, then step it 500 times on a straight-line
    # and a Hermite mission and on one of each other law (the 3.2, adaptive-ftc, 4.4 on the LPV model); no
    # kernel may gain a signature there.
    # Each half's: the very signatures its kernels are built ahead of time with (tests/test_aot_kernels.py,
    # tests/test_aot_gnc_kernels.py)
    missions = [str(ROOT / "missions/lake-survey.yaml"), str(ROOT / "missions/thesis/alos-scenario1.yaml")]
    missions.append(str(ROOT / "missions/thesis/sf-scenario1.yaml"))  # a 3.2 law, and a sway disturbance
    missions.append(str(ROOT / "missions/thesis/aftc-scenario1.yaml"))  # adaptive-ftc
    missions.append(str(ROOT / "missions/thesis/lpv-scenario1.yaml"))  # a 4.4 law on the LPV model
    r = subprocess.run([sys.executable, "-c", _PART_THEN_FLY, role, *missions], capture_output=True, text=True,
                       timeout=600, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout.splitlines()[-1]) == {}
