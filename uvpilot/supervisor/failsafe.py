"""The failsafe state machine: causes in, one action out. Pure: time and inputs are arguments.

Each cause has a detection condition and a configured action. A cause becomes active
as soon as its condition holds (link and navigation timeouts are the detection
delay), and clears only after its condition has been false for ``clear_after_s``
(hysteresis in time; battery and geofence also have hysteresis in value). While
several causes are active the most severe action wins:
CONTINUE < RETURN < HOLD < LAND < STOP_THRUST. Every change yields a STATUSTEXT-ready
event (at most 50 characters, the STATUSTEXT text field).

The actions differ by vehicle: each kind states its defaults
(``VehicleKind.failsafe_defaults``) and what an action means where the vehicle is
(``VehicleKind.failsafe_action``). A boat's defaults cut the thrust when the autopilot
link or the navigation is lost (it drifts to a stop). A quadrotor cannot: there LAND
(descend where it is, idle the motors on the ground) is the default for those causes, and
a configured STOP_THRUST is applied only on the ground; in the air it becomes LAND, as
ArduCopter cuts the motors in flight only on an explicit emergency stop. LAND means
nothing to a boat: :class:`FailsafeParams` refuses it unless ``can_land``, so a boat's
monitor never selects it.

The default action for a lost ground station is CONTINUE (a warning only), as ArduPilot
Rover's FS_GCS_ENABLE defaults to 0: one-shot ground-station tools (``uvpilot mission
upload --start``) send no heartbeats after they leave, and a vehicle must not turn home
because of that unless it was configured to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

from uvpilot.vehicles.failsafe_actions import Action, Cause
from uvpilot.vehicles.usv.failsafe_defaults import USV_FAILSAFE_DEFAULTS

__all__ = ["Cause", "Action", "RESUMES_ON_CLEAR", "FailsafeParams", "FailsafeInputs",
           "FailsafeDecision", "FailsafeMonitor"]


#: causes whose clearing resumes a mission that a STOP_THRUST paused: they are gaps in the
#: autopilot's data path, after which the vehicle is where it was; any other cause that
#: stopped the thrust leaves the vehicle in HOLD when it clears (the ground station restarts)
RESUMES_ON_CLEAR = frozenset({Cause.AUTOPILOT_LOST, Cause.NAV_STALE})
#: a duration this close to its bound has reached it: simulated times are whole milliseconds, and their
#: difference in floating point may fall short by an ulp (3.3 - 1.3 < 2.0)
_TIME_EPS_S = 1e-9


@dataclass(frozen=True)
class FailsafeParams:
    """Timeouts as ArduPilot's defaults where it has one (FS_GCS_TIMEOUT 5 s).

    ``actuator_min_effectiveness`` and ``actuator_max_fault_fraction`` define an
    unrecoverable actuator fault (see :func:`uvpilot.fdd.steering_authority.steering_authority_lost`);
    ``actuator_persist_s`` is how long that condition must hold without a break before actuator_fault
    is raised. The condition is read off an estimator, whose start and fault-onset transients are not a
    fault: the 4.4 laws' rudder estimate dips below 0.1 for up to 0.31 s after a route start and after a
    50 % loss (lpv-scenario1/2). 1 s follows ArduPilot's EKF failsafe, which acts on a bad estimate
    after 1 s.
    ``can_land`` (the vehicle kind's) only guards ``actions``: LAND is refused for a
    vehicle that cannot land. The default ``actions`` are a boat's; another kind's come
    from its ``failsafe_defaults`` (the configuration loader passes them).
    """

    gcs_timeout_s: float = 5.0
    autopilot_timeout_s: float = 3.0
    nav_stale_s: float = 0.5
    battery_low_fraction: float = 0.2
    battery_clear_fraction: float = 0.25
    fence_margin_m: float = 2.0
    fence_clear_m: float = 1.0  # the clearance must exceed margin + this to clear
    clear_after_s: float = 2.0
    actuator_min_effectiveness: float = 0.1
    actuator_max_fault_fraction: float = 0.9
    actuator_persist_s: float = 1.0
    actions: Mapping[Cause, Action] = field(default_factory=lambda: USV_FAILSAFE_DEFAULTS)
    can_land: bool = False

    def __post_init__(self) -> None:
        for name in ("gcs_timeout_s", "autopilot_timeout_s", "nav_stale_s", "clear_after_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0")
        if not 0 <= self.battery_low_fraction < self.battery_clear_fraction <= 1:
            raise ValueError("battery thresholds need 0 <= low < clear <= 1")
        if self.fence_margin_m < 0 or self.fence_clear_m < 0:
            raise ValueError("fence margin and clear distance must be >= 0")
        if not 0 <= self.actuator_min_effectiveness < 1:
            raise ValueError("actuator_min_effectiveness must be in [0, 1)")
        if not 0 < self.actuator_max_fault_fraction:
            raise ValueError("actuator_max_fault_fraction must be > 0")
        if not (math.isfinite(self.actuator_persist_s) and self.actuator_persist_s >= 0):
            raise ValueError("actuator_persist_s must be a finite number >= 0")
        missing = set(Cause) - set(self.actions)
        if missing:
            raise ValueError(f"no action configured for {sorted(c.name for c in missing)}")
        landing = sorted(c.name.lower() for c, a in self.actions.items() if a == Action.LAND)
        if not self.can_land and landing:
            raise ValueError(f"this vehicle cannot land: action land for {', '.join(landing)}")


@dataclass(frozen=True)
class FailsafeInputs:
    """What the monitor sees at ``t_s``. A last-heard time of -inf means never heard.

    ``gcs_required``: the GCS-loss failsafe applies only once a ground station has been
    heard (a vehicle flying a mission with no ground station at all is not "lost").
    """

    t_s: float
    last_gcs_heartbeat_s: float = -math.inf
    last_autopilot_heartbeat_s: float = -math.inf
    last_nav_s: float = -math.inf
    battery_fraction: float = 1.0
    fence_clearance_m: float = math.inf
    actuator_fault_unrecoverable: bool = False
    gcs_required: bool = True


@dataclass(frozen=True)
class FailsafeDecision:
    action: Action
    active: frozenset[Cause]
    events: tuple[tuple[str, Cause, bool], ...]  # (text, cause, True when raised / False when cleared)


class FailsafeMonitor:
    def __init__(self, params: FailsafeParams | None = None) -> None:
        self.params = params or FailsafeParams()
        self.reset()

    def reset(self) -> None:
        self._active: set[Cause] = set()
        self._ok_since: dict[Cause, float] = {}
        self._actuator_bad_since: float | None = None

    @property
    def active(self) -> frozenset[Cause]:
        return frozenset(self._active)

    def _conditions(self, x: FailsafeInputs, causes: frozenset[Cause]) -> dict[Cause, tuple[bool, bool]]:
        """cause -> (bad now, good enough to start clearing), for ``causes``."""
        p, t = self.params, x.t_s
        gcs_bad = x.gcs_required and math.isfinite(x.last_gcs_heartbeat_s) and t - x.last_gcs_heartbeat_s > p.gcs_timeout_s
        ap_bad = t - x.last_autopilot_heartbeat_s > p.autopilot_timeout_s
        nav_bad = not math.isfinite(x.last_nav_s) or t - x.last_nav_s > p.nav_stale_s
        bat = x.battery_fraction
        bat_bad = math.isnan(bat) or bat < p.battery_low_fraction
        bat_good = not math.isnan(bat) and bat >= p.battery_clear_fraction
        fence = x.fence_clearance_m
        fence_bad = math.isnan(fence) or fence < p.fence_margin_m
        fence_good = not math.isnan(fence) and fence >= p.fence_margin_m + p.fence_clear_m
        out = {
            Cause.GCS_LOST: (gcs_bad, not gcs_bad),
            Cause.AUTOPILOT_LOST: (ap_bad, not ap_bad),
            Cause.NAV_STALE: (nav_bad, not nav_bad),
            Cause.BATTERY_LOW: (bat_bad, bat_good),
            Cause.GEOFENCE: (fence_bad, fence_good),
        }
        if Cause.ACTUATOR_FAULT in causes:  # its persistence counts on the clock it is judged with only
            out[Cause.ACTUATOR_FAULT] = (self._actuator_persisted(x), not x.actuator_fault_unrecoverable)
        return {c: v for c, v in out.items() if c in causes}

    def _actuator_persisted(self, x: FailsafeInputs) -> bool:
        """The unrecoverable-actuator condition, once it has held ``actuator_persist_s`` without a break."""
        if not x.actuator_fault_unrecoverable:
            self._actuator_bad_since = None
            return False
        if self._actuator_bad_since is None:
            self._actuator_bad_since = x.t_s
        return x.t_s - self._actuator_bad_since >= self.params.actuator_persist_s - _TIME_EPS_S

    def step(self, x: FailsafeInputs, causes: frozenset[Cause] | None = None) -> FailsafeDecision:
        """Judge ``causes`` (None: every cause) at ``x.t_s``; the others stand as they were.

        Each cause's hysteresis counts on the clock it is stepped with, so a cause is always stepped on
        one clock (:mod:`uvpilot.supervisor.monitor_clock`: the link causes on the wall clock, the
        vehicle causes on the simulated one in lockstep).
        """
        events: list[tuple[str, Cause, bool]] = []
        for cause, (bad, good) in self._conditions(x, frozenset(Cause) if causes is None else causes).items():
            if bad:
                self._ok_since.pop(cause, None)
                if cause not in self._active:
                    self._active.add(cause)
                    act = self.params.actions[cause]
                    events.append((f"failsafe: {cause.value}: {act.name.lower().replace('_', ' ')}", cause, True))
            elif cause in self._active:
                if not good:
                    self._ok_since.pop(cause, None)  # inside the hysteresis band: keep it
                    continue
                since = self._ok_since.setdefault(cause, x.t_s)
                if x.t_s - since >= self.params.clear_after_s - _TIME_EPS_S:
                    self._active.discard(cause)
                    self._ok_since.pop(cause, None)
                    events.append((f"failsafe cleared: {cause.value}", cause, False))
        action = max((self.params.actions[c] for c in self._active), default=Action.CONTINUE)
        return FailsafeDecision(action=action, active=frozenset(self._active), events=tuple(events))
