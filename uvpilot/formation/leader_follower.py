"""The PI leader-follower formation law (240), in the convention of :mod:`.leader_frame`.

With the errors ``e_f = d_f - d_f^d`` and ``e_l = d_l - d_l^d`` of the control point's offset
(230') from its desired value, (231') is ``e' = a + M(e_psi) [v, w]`` with the drift
``a = [-v_L + d_l w_L, -d_f w_L]``. The law

    [v*, w*] = M^-1(e_psi) ( -a + [-(k_1P e_f + k_1I int e_f), -(k_2P e_l + k_2I int e_l)] )    (240')

makes each error channel ``e'' + k_P e' + k_I e = 0`` while no limit is reached: two
decoupled second-order loops, whatever the headings. (240) as printed uses csc/sec of
e_psi, which is singular at e_psi = 0 (the formation's own equilibrium); (240') uses
the true inverse of (231')'s matrix, ``[[cos e, sin e], [-sin e / D, cos e / D]]``.

The commands are limited to the vehicle's speed band and turn rate. While a limit
holds, the integrators stop (conditional integration, Astrom and Hagglund, *Advanced
PID Control*, 2006, section 3.5), so a long saturation does not wind them up.

Gains. The thesis gives no k_1P, k_1I, k_2P, k_2I or D. :meth:`FormationPiParams.from_spacing`
is the rule used for the shipped formations, written down before any formation run:
the error poles form a critically damped pair (zeta = 1) at omega_n = v_L / s, where s is
the formation's spacing (the largest desired offset), so an error decays in about the
time the leader takes to fly one spacing; k_P = 2 omega_n, k_I = omega_n^2. D is the
larger of d_min / 5 (small beside the closest separation the collision avoidance allows)
and 3 v_L / omega_h, omega_h the bandwidth of the vehicle's own heading loop: steering a
point D ahead leaves the heading as internal dynamics of rate v / D (its zero dynamics,
e_psi' = -(v_L / D) sin e_psi on a straight leader), and the inner loop can only keep up
with them if they are a few times slower than it. (The first shakedown of the rule with
D = d_min / 5 alone, 1 m for boats at 1.5 m/s, asked a 1 rad/s heading loop for 1.5 rad/s
internal dynamics and the followers weaved; see docs/thesis-deviations.md.)

The desired offset is the vehicle's, as a mission gives it; the law aims the control
point at ``offset + (D, 0)``, where it lies when the follower flies the leader's heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uvpilot.formation.leader_frame import UnicycleState, control_point_offset, input_matrix_inverse

__all__ = ["FormationPiParams", "FormationCommand", "FormationPiLaw", "control_point_rule"]


def _positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


@dataclass(frozen=True)
class FormationPiParams:
    """Gains and limits of (240').

    ``forward_offset_m``/``lateral_offset_m``: the vehicle's desired place in the leader's
    frame (lateral positive to the leader's right); ``control_point_m``: D; ``k_1p``,
    ``k_1i`` (forward) and ``k_2p``, ``k_2i`` (lateral), 1/s and 1/s^2; the speed band and
    the largest turn rate the vehicle may be asked for.
    """

    forward_offset_m: float
    lateral_offset_m: float
    k_1p: float
    k_1i: float
    k_2p: float
    k_2i: float
    control_point_m: float
    min_speed_mps: float
    max_speed_mps: float
    max_turn_rate_rad_s: float

    def __post_init__(self) -> None:
        for name in ("forward_offset_m", "lateral_offset_m"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)!r}")
        for name in ("k_1p", "k_2p", "control_point_m", "max_speed_mps", "max_turn_rate_rad_s"):
            _positive(name, getattr(self, name))
        for name in ("k_1i", "k_2i", "min_speed_mps"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if self.min_speed_mps >= self.max_speed_mps:
            raise ValueError(f"min_speed_mps ({self.min_speed_mps}) must be below max_speed_mps "
                             f"({self.max_speed_mps})")

    @classmethod
    def from_spacing(cls, forward_offset_m: float, lateral_offset_m: float, *, leader_speed_mps: float,
                     spacing_m: float, d_min_m: float, heading_bandwidth_rad_s: float, min_speed_mps: float,
                     max_speed_mps: float, max_turn_rate_rad_s: float,
                     natural_frequency_rad_s: float | None = None) -> "FormationPiParams":
        """The rule of the module docstring: omega_n = v_L / spacing (unless given), zeta = 1,
        D = max(d_min / 5, 3 v_L / omega_h)."""
        _positive("leader_speed_mps", leader_speed_mps)
        _positive("spacing_m", spacing_m)
        w = natural_frequency_rad_s or leader_speed_mps / spacing_m
        D = control_point_rule(leader_speed_mps, d_min_m, heading_bandwidth_rad_s)
        return cls(forward_offset_m, lateral_offset_m, 2.0 * w, w * w, 2.0 * w, w * w, D,
                   min_speed_mps, max_speed_mps, max_turn_rate_rad_s)


def control_point_rule(speed_mps: float, d_min_m: float, heading_bandwidth_rad_s: float) -> float:
    """D = max(d_min / 5, 3 v / omega_h): the control point's distance (module docstring)."""
    _positive("speed_mps", speed_mps)
    _positive("d_min_m", d_min_m)
    _positive("heading_bandwidth_rad_s", heading_bandwidth_rad_s)
    return max(d_min_m / 5.0, 3.0 * speed_mps / heading_bandwidth_rad_s)


@dataclass(frozen=True)
class FormationCommand:
    """What the outer loop asks of the vehicle's inner loop: forward speed and turn rate."""

    speed_mps: float
    turn_rate_rad_s: float


class FormationPiLaw:
    """(240'): the leader's and the follower's states -> speed and turn-rate references."""

    def __init__(self, params: FormationPiParams) -> None:
        self.params = params
        self.reset()

    def reset(self) -> None:
        """Zero both error integrals."""
        self._int_f_ms = 0.0
        self._int_l_ms = 0.0

    def errors(self, follower: UnicycleState, leader: UnicycleState) -> tuple[float, float]:
        """``(e_f, e_l)``: the control point's offset less its target ``offset + (D, 0)``, m."""
        p = self.params
        d_f, d_l = control_point_offset(follower, leader, p.control_point_m)
        return d_f - (p.forward_offset_m + p.control_point_m), d_l - p.lateral_offset_m

    def unlimited(self, follower: UnicycleState, leader: UnicycleState) -> tuple[float, float]:
        """(240') before the limits, with the present integrals."""
        p = self.params
        d_f, d_l = control_point_offset(follower, leader, p.control_point_m)
        e_f = d_f - (p.forward_offset_m + p.control_point_m)
        e_l = d_l - p.lateral_offset_m
        u_f = leader.speed_mps - d_l * leader.turn_rate_rad_s - (p.k_1p * e_f + p.k_1i * self._int_f_ms)
        u_l = d_f * leader.turn_rate_rad_s - (p.k_2p * e_l + p.k_2i * self._int_l_ms)
        (a, b), (c, d) = input_matrix_inverse(follower.heading_rad - leader.heading_rad, p.control_point_m)
        return a * u_f + b * u_l, c * u_f + d * u_l

    def integrate(self, dt_s: float, e_f_m: float, e_l_m: float) -> None:
        """Advance both integrals over ``dt_s`` (forward Euler) with the errors of this step."""
        self._int_f_ms += e_f_m * dt_s
        self._int_l_ms += e_l_m * dt_s

    def step(self, dt_s: float, follower: UnicycleState, leader: UnicycleState
             ) -> tuple[FormationCommand, dict[str, float]]:
        """The command for the next ``dt_s``; then the integrals advance over ``dt_s`` (forward Euler)."""
        if not (math.isfinite(dt_s) and dt_s >= 0):
            raise ValueError(f"dt_s must be finite and >= 0, got {dt_s!r}")
        p = self.params
        e_f, e_l = self.errors(follower, leader)
        v, w = self.unlimited(follower, leader)
        v_cmd = min(max(v, p.min_speed_mps), p.max_speed_mps)
        w_cmd = min(max(w, -p.max_turn_rate_rad_s), p.max_turn_rate_rad_s)
        limited = v_cmd != v or w_cmd != w
        if not limited:
            self.integrate(dt_s, e_f, e_l)
        diag = {"e_f_m": e_f, "e_l_m": e_l, "int_e_f_ms": self._int_f_ms, "int_e_l_ms": self._int_l_ms,
                "limited": float(limited)}
        return FormationCommand(v_cmd, w_cmd), diag
