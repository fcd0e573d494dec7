"""The campaign axes of each vehicle kind that has them (:mod:`uvpilot.vehicles.campaign_case`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from uvpilot.vehicles.campaign_case import CampaignAxes

__all__ = ["campaign_axes"]


def campaign_axes(kind: Any) -> CampaignAxes | None:
    """The campaign axes of ``kind`` (a :class:`uvpilot.vehicles.kind.VehicleKind`), None when it has none."""
    from uvpilot.vehicles.quadrotor.campaign import QUADROTOR_AXES
    from uvpilot.vehicles.usv.campaign import USV_AXES

    found: Mapping[str, CampaignAxes] = {"usv": USV_AXES, "quadrotor": QUADROTOR_AXES}
    return found.get(kind.name)
