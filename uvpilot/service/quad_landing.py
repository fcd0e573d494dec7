"""The quadrotor landing helpers' old address: they live in :mod:`uvpilot.supervisor.quad_landing` now."""

from uvpilot.supervisor.quad_landing import (ON_GROUND_SPEED_MPS, BlindDescent, BlindDescentParams, land_here_route,
                                             nav_on_ground, return_and_land_route)

__all__ = ["BlindDescentParams", "BlindDescent", "land_here_route", "return_and_land_route", "nav_on_ground",
           "ON_GROUND_SPEED_MPS"]
