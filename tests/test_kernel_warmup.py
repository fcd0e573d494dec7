"""What a process loads before its loop: a daemon's compiled pipeline only the GNC step kernels, a SITL's
compiled plant only the plant kernels, ``uvpilot sim`` the whole-run kernel where it flies (issue 12, 4).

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
    print(json.dumps({"gnc_step": len(gnc.gnc_step.signatures), "law_reset": len(los.law_reset.signatures),
                      "plant_step": len(usv_plant.plant_step.signatures),
                      "nav_values": len(usv_plant.nav_values.signatures), "fly": len(usv_loop.fly.signatures)}))
""")


def _loaded(role: str, mission: str) -> dict[str, int]:
    r = subprocess.run([sys.executable, "-c", _PROBE, role, str(ROOT / mission)], capture_output=True, text=True,
                       timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.splitlines()[-1])


@pytest.mark.parametrize(("role", "wanted"), [
    ("pipeline", {"gnc_step", "law_reset"}),  # a daemon steps the GNC kernels, never the plant or a whole run
    ("plant", {"plant_step", "nav_values"}),  # a SITL steps the plant
    ("sim", {"gnc_step", "law_reset", "plant_step", "nav_values", "fly"}),  # uvpilot sim: the whole-run kernel
])
def test_a_process_loads_the_kernels_it_steps_and_no_others(role: str, wanted: set[str]) -> None:
    loaded = _loaded(role, "missions/thesis/alos-scenario1.yaml")
    assert {k for k, n in loaded.items() if n > 0} == wanted, loaded


def test_an_unknown_kernel_part_is_refused_by_name() -> None:
    import logging

    from uvpilot.vehicles.usv.kernel_warmup import warm_announced

    with pytest.raises(ValueError, match="kernel part must be one of .*'gnc'.*got 'gcn'"):
        warm_announced(logging.getLogger("test"), "gcn")
