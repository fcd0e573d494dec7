"""Angle arithmetic shared by guidance and control."""

from __future__ import annotations

import math

__all__ = ["wrap_pi"]


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi
