"""What every kind that flies LOS-guided planar routes shares (the boat, the fixed-wing).

A mission's ``guidance:`` is a :class:`uvpilot.guidance.params.GuidanceParams`, its route is
``mission.route()``, and an uploaded mission becomes a route through
:func:`uvpilot.mavlink.mission_items.items_to_route` with the default per-item check.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["LosRouteKind"]


class LosRouteKind:
    """The route members of :class:`uvpilot.vehicles.kind.VehicleKind` for a LOS-guided planar route."""

    def with_guidance(self, mission: Any, guidance: Any | None, law: str | None) -> Any:
        """``mission`` with its LOS guidance (or only its law: los, ilos, alos) replaced."""
        from dataclasses import replace

        g = guidance or mission.guidance
        if law is not None:
            g = replace(g, law=law)
        return mission if g is mission.guidance else replace(mission, guidance=g)

    def mission_route(self, mission: Any) -> Any:
        return mission.route()

    def items_route(self, items: Sequence[Any], origin_lat_deg: float, origin_lon_deg: float,
                    default_speed_mps: float, *, home_ne: tuple[float, float], first_seq: int,
                    home_item: bool) -> Any:
        from uvpilot.mavlink.mission_items import items_to_route

        return items_to_route(list(items), origin_lat_deg, origin_lon_deg, default_speed_mps, home_ne=home_ne,
                              first_seq=first_seq, home_item=home_item)

    def accept_item(self) -> Callable[[Any], int] | None:
        return None  # the default check of the mission server
