"""What a daemon's start imports: only what its vehicle flies.

A boat's daemon whose laws need no LMI design does not import the LMI machinery
(uvpilot.control.synthesis, and through it cvxpy's callers), the quadrotor's laws, or pymavlink's
ardupilotmega dialect (only a link to ArduPilot decodes in it): each is tens of milliseconds of a
start on a companion board (benchmarks/bench_start.py).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from uvpilot.control.quad_laws import QUAD_CONTROL_LAWS
from uvpilot.control.quad_tracking import QUAD_CONTROLLERS

ROOT = Path(__file__).resolve().parents[1]

_PROBE = textwrap.dedent("""
    import sys
    from uvpilot.loading.formation_member import load_vehicle_config
    from uvpilot.service.daemon import Daemon, VehicleContext
    cfg = load_vehicle_config(sys.argv[1])
    Daemon([VehicleContext.build(cfg, cfg.kind.load_params(cfg.kind.params_name(cfg)))])
    print(" ".join(m for m in sys.argv[2:] if m in sys.modules))
""")

_HEAVY = ("uvpilot.control.synthesis", "uvpilot.control.quad_tracking", "pymavlink.dialects.v20.ardupilotmega")


def _imported(config: str, *modules: str) -> list[str]:
    r = subprocess.run([sys.executable, "-c", _PROBE, str(ROOT / config), *modules], capture_output=True, text=True,
                       timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    return r.stdout.split()


def test_a_boats_daemon_imports_no_lmi_design_quadrotor_law_or_ardupilot_dialect() -> None:
    assert _imported("config/usv-sitl.yaml", *_HEAVY) == []


def test_a_quadrotor_daemon_imports_its_laws() -> None:
    assert _imported("config/quad-sitl.yaml", *_HEAVY) == ["uvpilot.control.synthesis",
                                                            "uvpilot.control.quad_tracking"]


_PLANT_PROBE = textwrap.dedent("""
    import sys
    from uvpilot.loading.missions import load_mission
    import uvpilot.sitl.world_peer  # noqa: F401
    m = load_mission(sys.argv[1])
    plant = m.kind.plant(m.kind.load_params(m.kind.params_name(m)), m.sim)
    before = set(sys.modules)
    plant.step(plant.idle_command())
    print(" ".join(sorted(set(sys.modules) - before)) or "-")
""")


@pytest.mark.parametrize("mission", ["missions/quad-example.yaml", "missions/fixedwing-square.yaml",
                                     "missions/lake-survey.yaml"])
def test_a_sitls_first_step_imports_nothing(mission: str) -> None:
    # the quadrotor's kernels built ahead of time imported scipy's LAPACK wrappers on their first call (0.2 s,
    # in the SITL's and the daemon's loops): uvpilot.kernels.aot.load imports them with the extension
    r = subprocess.run([sys.executable, "-c", _PLANT_PROBE, str(ROOT / mission)], capture_output=True, text=True,
                       timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["-"], r.stdout


_GNC_PROBE = textwrap.dedent("""
    import sys
    from uvpilot.loading.missions import load_mission
    import uvpilot.service.daemon  # noqa: F401  (what a daemon has imported before its loop)
    m = load_mission(sys.argv[1])
    params = m.kind.load_params(m.kind.params_name(m))
    gnc, plant = m.kind.pipeline(params, m), m.kind.plant(params, m.sim)
    gnc.start(m.route(), plant.nav())
    before = set(sys.modules)
    gnc.step(plant.nav(), plant.dt_s)
    print(type(gnc).__name__, " ".join(sorted(set(sys.modules) - before)) or "-")
""")


@pytest.mark.parametrize("mission", ["missions/thesis/alos-scenario1.yaml", "missions/thesis/sf-scenario1.yaml"])
def test_a_boats_first_gnc_step_imports_nothing(mission: str) -> None:
    # 3.2's laws step sf_control's np.dot, which reaches BLAS through scipy's wrappers on its first call; their
    # design imports scipy when the pipeline is built, so the first step in the loop does not
    r = subprocess.run([sys.executable, "-c", _GNC_PROBE, str(ROOT / mission)], capture_output=True, text=True,
                       timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["CompiledGncPipeline", "-"], r.stdout


def test_the_law_names_configurations_are_checked_against_are_the_quadrotors_laws() -> None:
    assert tuple(QUAD_CONTROLLERS) == QUAD_CONTROL_LAWS
