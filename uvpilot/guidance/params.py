"""Parameters of the path-following guidance, built from the mission's ``guidance:`` section."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = [
    "LookaheadParams", "LosParams", "IlosParams", "AlosParams",
    "SwitchingParams", "GuidanceParams", "LAW_NAMES", "PATH_KINDS",
]

LAW_NAMES = ("los", "ilos", "alos")
PATH_KINDS = ("straight", "hermite")


@dataclass(frozen=True)
class LookaheadParams:
    """Constant lookahead ``delta_m``, or the time-varying law (35) when ``time_varying``.

    (35): Delta = (max_m - min_m) exp(-(k_e1 eps^2 + k_e2 eps_dot^2)) + min_m.
    """

    time_varying: bool = False
    delta_m: float = 4.0
    min_m: float = 2.0
    max_m: float = 6.0
    k_e1: float = 4.0
    k_e2: float = 1.0

    def __post_init__(self) -> None:
        if not self.delta_m > 0:
            raise ValueError(f"lookahead must be > 0 m, got {self.delta_m!r}")
        if not 0 < self.min_m <= self.max_m:
            raise ValueError("lookahead needs 0 < min_m <= max_m")
        if self.k_e1 < 0 or self.k_e2 < 0:
            raise ValueError("lookahead gains k_e1, k_e2 must be >= 0")


@dataclass(frozen=True)
class LosParams:
    """Proportional LOS: psi_d = gamma + atan(-eps / Delta) (25) with alpha = 0."""


@dataclass(frozen=True)
class IlosParams:
    """Integral LOS (Borhaug, Pavlov, Pettersen 2008): psi_d = gamma + atan(-(eps + sigma y_int) / Delta),
    y_int' = Delta eps / (Delta^2 + (eps + sigma y_int)^2)."""

    sigma: float = 0.2

    def __post_init__(self) -> None:
        if not self.sigma > 0:
            raise ValueError("ilos sigma must be > 0")


@dataclass(frozen=True)
class AlosParams:
    """Adaptive-observer LOS: observer (28) gain ``k_o``, adaptation (30) gain ``kappa``,
    projection bounds [beta_min_rad, beta_max_rad]. Thesis 3.1.4: K_o = 100, kappa = 2.1."""

    k_o: float = 100.0
    kappa: float = 2.1
    beta_min_rad: float = -math.radians(20.0)
    beta_max_rad: float = math.radians(20.0)

    def __post_init__(self) -> None:
        if not (self.k_o > 0 and self.kappa > 0):
            raise ValueError("alos k_o and kappa must be > 0")
        if not self.beta_min_rad < self.beta_max_rad:
            raise ValueError("alos needs beta_min_rad < beta_max_rad")


@dataclass(frozen=True)
class SwitchingParams:
    """Waypoint switching: ``along_track`` (37)-(39) with switching distance R_s,
    or ``circle`` of acceptance with ``acceptance_radius_m``."""

    kind: str = "along_track"
    switch_distance_m: float = 2.0
    acceptance_radius_m: float = 3.0

    def __post_init__(self) -> None:
        if self.kind not in ("along_track", "circle"):
            raise ValueError(f"switching must be 'along_track' or 'circle', got {self.kind!r}")
        if not (self.switch_distance_m > 0 and self.acceptance_radius_m > 0):
            raise ValueError("switching distances must be > 0 m")


@dataclass(frozen=True)
class GuidanceParams:
    law: str = "alos"
    path: str = "hermite"
    lookahead: LookaheadParams = field(default_factory=LookaheadParams)
    los: LosParams = field(default_factory=LosParams)
    ilos: IlosParams = field(default_factory=IlosParams)
    alos: AlosParams = field(default_factory=AlosParams)
    switching: SwitchingParams = field(default_factory=SwitchingParams)
    #: speed used in the LOS equations is never taken below this (division by U)
    min_speed_mps: float = 0.05

    def __post_init__(self) -> None:
        if self.law not in LAW_NAMES:
            raise ValueError(f"guidance law must be one of {LAW_NAMES}, got {self.law!r}")
        if self.path not in PATH_KINDS:
            raise ValueError(f"path must be one of {PATH_KINDS}, got {self.path!r}")
