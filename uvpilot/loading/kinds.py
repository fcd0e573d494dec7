"""The ``vehicle:`` key of a mission or configuration: the registered kind it names."""

from __future__ import annotations

from uvpilot.vehicles.kind import VehicleKind
from uvpilot.vehicles.registry import KIND_NAMES, vehicle_kind
from uvpilot.yaml_source import Section

__all__ = ["read_vehicle"]


def read_vehicle(sec: Section) -> VehicleKind:
    """The required ``vehicle`` key: the name of a registered vehicle kind (usv, quadrotor)."""
    return vehicle_kind(sec.choice("vehicle", KIND_NAMES))
