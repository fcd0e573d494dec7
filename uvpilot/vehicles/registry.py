"""The vehicle kinds by ``vehicle:`` name: the one place that knows which kinds exist.

Adding a kind is adding its folder under :mod:`uvpilot.vehicles` and its line here.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from uvpilot.vehicles.fixedwing.kind import FIXEDWING
from uvpilot.vehicles.kind import VehicleKind
from uvpilot.vehicles.quadrotor.kind import QUADROTOR
from uvpilot.vehicles.usv.kind import USV

__all__ = ["KINDS", "KIND_NAMES", "vehicle_kind"]

KINDS: Mapping[str, VehicleKind] = MappingProxyType({k.name: k for k in (USV, QUADROTOR, FIXEDWING)})
#: the ``vehicle:`` values, in the order error messages list them
KIND_NAMES: tuple[str, ...] = tuple(KINDS)


def vehicle_kind(name: str) -> VehicleKind:
    """The kind called ``name``.

    Raises
    ------
    LookupError
        For a name no kind has, listing the names there are.
    """
    try:
        return KINDS[name]
    except KeyError:
        raise LookupError(f"unknown vehicle {name!r}; expected one of {', '.join(KIND_NAMES)}") from None
