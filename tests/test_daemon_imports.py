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


def test_the_law_names_configurations_are_checked_against_are_the_quadrotors_laws() -> None:
    assert tuple(QUAD_CONTROLLERS) == QUAD_CONTROL_LAWS
