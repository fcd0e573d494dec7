"""The clock the failsafe monitors read: simulated in lockstep, the daemon's monotonic clock otherwise.

Pure: times come in as arguments. The causes fall in two families (docs/mavlink.md "Failsafes"):

- The link causes (``gcs_lost``, ``autopilot_lost``, ``nav_stale``) ask whether another process is
  still there. A process lives on the wall clock: a SITL that died or a dead downlink stops the
  simulated clock, and must still be seen; a ground station beats in wall seconds whatever the
  world's speed. They are judged on the daemon's monotonic clock every 0.1 s, in either loop.
- The vehicle causes (``geofence``, ``battery_low``, ``actuator_fault``) ask about the vehicle's
  state: where it is, what its battery says, what its fault estimate has done for how long. They
  are judged on the vehicle's own clock. In real time that is the same monotonic 0.1 s tick. In
  lockstep it is the simulated time of the navigation frames (``time_boot_ms``): they are judged on
  the first frame at or after each 0.1 s of simulated time, before that frame's GNC step, so a
  lockstep run detects, holds and clears them at the same simulated moments whatever the machine's
  speed (and ``clear_after_s``, ``actuator_persist_s`` count simulated seconds). While the vehicle is
  disarmed the world stands still and sends no new frame: the wall tick then judges them too, at
  the last frame's simulated time (which does not pass, so nothing clears until it arms, but a
  breach is still reported).
"""

from __future__ import annotations

from uvpilot.vehicles.failsafe_actions import Cause

__all__ = ["MonitorClock", "LINK_CAUSES", "VEHICLE_CAUSES", "MONITOR_PERIOD_S"]

#: the monitors' tick, on either clock
MONITOR_PERIOD_S = 0.1
#: causes about another process being there: always on the wall clock
LINK_CAUSES = frozenset({Cause.GCS_LOST, Cause.AUTOPILOT_LOST, Cause.NAV_STALE})
#: causes about the vehicle's state: on the vehicle's clock (simulated in lockstep)
VEHICLE_CAUSES = frozenset(Cause) - LINK_CAUSES


class MonitorClock:
    """Which causes a wall-clock tick judges, and which navigation frames are the vehicle causes' ticks.

    ``simulated``: the loop is in lockstep, so the vehicle causes run on the frames' simulated time.
    """

    def __init__(self, simulated: bool, period_s: float = MONITOR_PERIOD_S) -> None:
        if not period_s > 0:
            raise ValueError("period_s must be > 0")
        self.simulated = simulated
        self.period_ms = int(round(period_s * 1000.0))  # frames carry whole milliseconds
        self.reset()

    def reset(self) -> None:
        self._next_ms: int | None = None

    @property
    def wall_causes(self) -> frozenset[Cause]:
        """What a tick of the monotonic clock judges: the link causes, and in real time every cause."""
        return LINK_CAUSES if self.simulated else frozenset(Cause)

    def frame_tick(self, t_s: float) -> bool:
        """Whether the frame at simulated ``t_s`` is a tick of the vehicle causes (lockstep only).

        The first frame is one, then the first at or after each further ``period_s``; a clock that went
        back (the SITL restarted) starts over.
        """
        if not self.simulated:
            return False
        t_ms = int(round(t_s * 1000.0))
        nxt = self._next_ms
        if nxt is not None and nxt - self.period_ms <= t_ms < nxt:
            return False
        self._next_ms = (t_ms // self.period_ms + 1) * self.period_ms
        return True

    def standing_tick(self, armed: bool) -> bool:
        """Whether a wall-clock tick also judges the vehicle causes, at the last frame's simulated time.

        In lockstep while the vehicle is disarmed: the world stands still until a vehicle arms, so no new
        frame comes to tick on, yet a fence uploaded meanwhile (or a global one whose origin has just come)
        must still be reported. Simulated time does not pass, so nothing clears before the arming.
        """
        return self.simulated and not armed
