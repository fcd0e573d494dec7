"""One stepping loop and one result type for the thesis scenario runners.

A runner declares its scenario (plant, controller, reference, what is scheduled and
injected, duration) and its metrics; :func:`fly` runs the closed loop

    for k in 0 .. n - 1:   t_k = k dt
        before_step(t_k)                       (scheduling, injected events)
        y_k = plant.measure()
        u_k, diag_k = controller.step(dt, y_k, reference(t_k))
        u_k is None: the controller has finished (a mission's end), stop, step k unrecorded
        x_{k+1} = plant.step(u_k, dt)
        record one sample; stop early if stop(plant, x_{k+1})

and returns a :class:`ScenarioResult`: time, state, input, reference, and the estimates
and other signals as named arrays, one row per step, preallocated (never stacked in the loop).

Runners differ in where a sample is taken, and their metrics were written against it;
the loop keeps each convention instead of imposing one:

- ``sample="after"``: the state after the step; ``sample="before"``: the state the
  controller was measured on (the plant's ``state`` before it steps).
- ``clock="steps"``: stamps ``(k + 1) dt`` (after) or ``k dt`` (before);
  ``clock="plant"``: the plant's own ``t_s`` at the sampled instant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Callable, Literal, Mapping, Protocol, TypeVar

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["Plant", "Controller", "ScenarioResult", "fly", "result_as", "crashed_or_diverged"]

R = TypeVar("R", bound="ScenarioResult")


class Plant(Protocol):
    """What the loop needs of a simulated vehicle (``QuadrotorSim`` is one)."""

    @property
    def t_s(self) -> float: ...

    @property
    def state(self) -> np.ndarray: ...

    def measure(self) -> np.ndarray: ...

    def step(self, u: ArrayLike, dt_s: float) -> np.ndarray: ...


class Controller(Protocol):
    """``step(dt_s, measurement, reference) -> (input, diagnostics)``, the argument order of every law.

    An input of None says the controller has finished (its mission is complete).
    """

    def step(self, dt_s: float, measurement: Any, reference: Any) -> tuple[Any, Mapping[str, Any]]: ...


@dataclass(frozen=True)
class ScenarioResult:
    """Time histories of one run, one row per control step (cut where the run stopped).

    Attributes
    ----------
    t_s:
        (n,) sample times, s.
    state:
        (n, n_x) true plant state.
    input:
        (n, n_u) input the controller applied.
    reference:
        (n, ...) reference the controller was given; (n, 0) when the controller holds its
        own (a route).
    estimates:
        Named (n, ...) arrays of what the controller's estimators reported.
    signals:
        Named (n, ...) arrays of anything else the runner records (references, flags,
        injected faults).
    stopped:
        True if ``stop`` or the controller's finishing ended the run before its duration.
    stop_time_s:
        When ``stop`` ended the run, the time stamp of its last (the stopping) sample; when
        the controller finished, the start of the step it declined, on the same clock;
        else ``inf``.
    """

    t_s: np.ndarray
    state: np.ndarray
    input: np.ndarray
    reference: np.ndarray
    estimates: Mapping[str, np.ndarray]
    signals: Mapping[str, np.ndarray]
    stopped: bool
    stop_time_s: float


class _Columns:
    """Named columns of ``n`` rows, allocated at the first value each receives."""

    def __init__(self, n: int) -> None:
        self._n = n
        self._cols: dict[str, np.ndarray] = {}

    def put(self, k: int, values: Mapping[str, ArrayLike]) -> None:
        for name, v in values.items():
            col = self._cols.get(name)
            if col is None:
                a = np.asarray(v)
                col = self._cols[name] = np.empty((self._n,) + a.shape, dtype=a.dtype)
            col[k] = v

    def cut(self, n: int) -> dict[str, np.ndarray]:
        return {name: col[:n] for name, col in self._cols.items()}


def _no_values(*_: Any) -> Mapping[str, ArrayLike]:
    return {}


def crashed_or_diverged(plant: Any, state: np.ndarray) -> bool:
    """The quadrotor runners' stop rule: the plant reports a crash, or its state is not finite."""
    return bool(plant.crashed() or not np.isfinite(state).all())


def fly(
    plant: Plant,
    controller: Controller,
    reference: Callable[[float], Any] | None,
    *,
    dt_s: float,
    n_steps: int,
    sample: Literal["after", "before"] = "after",
    clock: Literal["steps", "plant"] = "steps",
    before_step: Callable[[float], None] | None = None,
    estimates: Callable[[Mapping[str, Any]], Mapping[str, ArrayLike]] = _no_values,
    signals: Callable[[Mapping[str, Any], Any], Mapping[str, ArrayLike]] = _no_values,
    stop: Callable[[Any, np.ndarray], bool] | None = None,
) -> ScenarioResult:
    """Run the closed loop of the module docstring for ``n_steps`` steps of ``dt_s``.

    Parameters
    ----------
    plant, controller:
        Reset by the caller, in their initial condition.
    reference:
        ``t_k -> reference`` handed to the controller at the start of step k; None when the
        controller holds its own (it is handed None).
    dt_s, n_steps:
        Control period (s, > 0) and the number of steps.
    sample, clock:
        Which state and which time stamp a sample holds (module docstring).
    before_step:
        Called with ``t_k`` before the measurement (gain scheduling, injected events).
    estimates, signals:
        Named values to record from the step's diagnostics (``signals`` also gets the
        plant, after its step).
    stop:
        ``(plant, state after the step) -> True`` ends the run after recording the step.
    """
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
    if n_steps < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps!r}")
    if sample not in ("after", "before") or clock not in ("steps", "plant"):
        raise ValueError(f"sample must be 'after' or 'before' and clock 'steps' or 'plant', got {sample!r}, {clock!r}")
    core = _Columns(n_steps)
    est = _Columns(n_steps)
    sig = _Columns(n_steps)
    n, stopped, stop_t = n_steps, False, math.inf
    for k in range(n_steps):
        t0 = k * dt_s
        if before_step is not None:
            before_step(t0)
        if sample == "before":
            x_sample = plant.state
            t_sample = t0 if clock == "steps" else plant.t_s
        r = None if reference is None else reference(t0)
        u, diag = controller.step(dt_s, plant.measure(), r)
        if u is None:
            n, stopped = k, True
            stop_t = float(t0 if clock == "steps" else plant.t_s)  # the start of the step it declined
            break
        x = plant.step(u, dt_s)
        if sample == "after":
            x_sample = x
            t_sample = (k + 1) * dt_s if clock == "steps" else plant.t_s
        core.put(k, {"t_s": t_sample, "state": x_sample, "input": u,
                     "reference": np.empty(0) if reference is None else r})
        est.put(k, estimates(diag))
        sig.put(k, signals(diag, plant))
        if stop is not None and stop(plant, x):
            n, stopped, stop_t = k + 1, True, float(t_sample)
            break
    c = core.cut(n)
    if not c:  # finished before the first step: empty histories
        c = {name: np.empty(0) for name in ("t_s", "state", "input", "reference")}
    return ScenarioResult(t_s=c["t_s"], state=c["state"], input=c["input"], reference=c["reference"],
                          estimates=est.cut(n), signals=sig.cut(n), stopped=stopped, stop_time_s=stop_t)


def result_as(cls: type[R], result: ScenarioResult, **extra: Any) -> R:
    """``result`` as the runner's subclass ``cls`` of :class:`ScenarioResult`, with its ``extra`` fields."""
    return cls(**{f.name: getattr(result, f.name) for f in fields(ScenarioResult)}, **extra)
