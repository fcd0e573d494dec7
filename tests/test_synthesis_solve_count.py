"""A design read from the synthesis cache costs no solve: every shipped law, counted by
:func:`uvpilot.control.synthesis.count_solves` (the solver calls themselves, not a stand-in)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from uvpilot.control.params import ControlParams
from uvpilot.control.quad_tracking import QUAD_CONTROL_LAWS, make_quad_controller
from uvpilot.control.synthesis import TrackingProblem, count_solves, synthesize_tracking
from uvpilot.control.tracking import make_controller
from uvpilot.loading.catalogue import load_airframe, load_vessel

#: every USV law that designs something, on a vessel it flies (sf: a rudder; lpv: an LPV model)
USV_DESIGNED_LAWS = {
    "adaptive-ftc": "thesis-3.1",
    "sf-controller-1": "thesis-3.2",
    "sf-controller-5": "thesis-3.2",
    "lpv-ftc": "thesis-4.3",
    "lpv-lqr": "thesis-4.3",
}


@pytest.fixture(scope="module")
def module_cache_home(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """This module's own XDG_CACHE_HOME: its USV designs are solved once, cold, here."""
    d = tmp_path_factory.mktemp("xdg-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("XDG_CACHE_HOME", str(d))
        yield d


def test_counter_counts_each_route_and_nests() -> None:
    A, B = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    with count_solves() as outer:
        synthesize_tracking(TrackingProblem(A, B, None, np.eye(2), np.eye(1)))  # Riccati route
        with count_solves() as inner:
            synthesize_tracking(TrackingProblem(A, B, None, np.eye(2), np.eye(1), method="lmi"))  # one LMI
    assert (inner.conic, inner.riccati) == (1, 0)
    assert (outer.conic, outer.riccati) == (1, 1) and outer.total == 2
    with count_solves() as after:
        pass
    assert after.total == 0  # a block counts only what runs inside it


@pytest.mark.parametrize("law", sorted(USV_DESIGNED_LAWS))
def test_usv_law_from_a_warm_cache_solves_nothing(law: str, module_cache_home: Path) -> None:
    vessel = load_vessel(USV_DESIGNED_LAWS[law])
    control = ControlParams(law=law)
    make_controller(vessel, control)  # solves into this module's cache, unless an earlier case did
    with count_solves() as n:
        make_controller(vessel, control)
    assert n.total == 0


def test_usv_cold_start_does_solve(module_cache_home: Path, tmp_path: Path,
                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """The counter sees the solves of a cold design (so the zeros above are not vacuous)."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    with count_solves() as n:
        make_controller(load_vessel("thesis-3.1"), ControlParams(law="adaptive-ftc"))
    # Theorem 5 by its Riccati form, then (165) as one LMI
    assert (n.riccati, n.conic) == (1, 1)
    assert len(list((tmp_path / "uvpilot" / "synthesis").glob("*.npz"))) == 2


@pytest.mark.parametrize("law", QUAD_CONTROL_LAWS)
def test_quad_law_from_a_warm_cache_solves_nothing(law: str, quad_synthesis_dir: Path) -> None:
    quad = load_airframe("thesis-4.1")
    make_quad_controller(law, quad, quad_synthesis_dir)
    with count_solves() as n:
        make_quad_controller(law, quad, quad_synthesis_dir)
    assert n.total == 0
