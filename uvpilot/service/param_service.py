"""One vehicle's parameters in the daemon: restored at start, served, put in force, stored.

At start (:meth:`VehicleParameters.restore`) the values a ground station set in an earlier run
(:class:`uvpilot.service.param_store.ParamStore`, in the vehicle's own state directory) are applied
to the configuration before its pipeline is built; each is checked as a PARAM_SET is, and one that
no longer validates (the file's ranges or a rule between fields changed) is reported and ignored.

While running, :meth:`VehicleParameters.handle` answers the parameter messages of
:class:`uvpilot.mavlink.param_protocol.ParamServer`. An accepted value is put in force between two
events of the loop, so between two GNC steps: the supervisor's configuration (failsafe thresholds
and actions, fence margins, WP_SPEED) at once, the pipeline's numbers through
:class:`uvpilot.supervisor.param_ramp.RampedPipeline`; then it is stored, before the PARAM_VALUE
saying so goes out, so a value a ground station was told is in force survives a SIGKILL.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uvpilot.config import ServiceConfig
from uvpilot.mavlink.param_protocol import ParamServer, bytewise_encoding, param_name
from uvpilot.param_table import ParamRefused, ParamTable
from uvpilot.service.param_store import ParamStore
from uvpilot.supervisor.events import Action, LogLine, Redesign, SendGcs, StatusText
from uvpilot.supervisor.param_ramp import PARAM_RAMP_S, RampedPipeline

__all__ = ["VehicleParameters"]

_WARNING = 4  # MAV_SEVERITY_WARNING


def _f32(v: float) -> float:
    return float(np.float32(v))


@dataclass
class VehicleParameters:
    """The parameter table, server and store of one vehicle, and the values of its configuration file."""

    table: ParamTable
    server: ParamServer
    store: ParamStore | None
    file_values: dict[str, float]
    report: list[tuple[int, str]] = field(default_factory=list)  # (logging level, text) of the restore
    supervisor: Any = None
    pipeline: RampedPipeline | None = None

    @classmethod
    def restore(cls, config: ServiceConfig, speed_band_mps: tuple[float, float] | None
                ) -> tuple["VehicleParameters", ServiceConfig]:
        """The vehicle's parameters and its configuration with the stored values applied
        (``speed_band_mps``: the kind's route speeds, which bound WP_SPEED)."""
        f = config.formation
        table = ParamTable.for_vehicle(config.kind.param_groups, config.kind.can_land, speed_band_mps,
                                       formation_place=f is not None and f.spec.kind == "leader_follower"
                                       and f.follows)
        store = ParamStore(config.state_dir) if config.state_dir else None
        report: list[tuple[int, str]] = []
        cfg = config
        stored: dict[str, float] = {}
        if store is not None:
            try:
                stored = store.load()
            except ValueError as exc:
                report.append((logging.ERROR, str(exc)))
        restored = []
        for name, value in stored.items():
            try:
                cfg = table.with_value(cfg, name, value)
            except ParamRefused as exc:
                report.append((logging.ERROR, f"stored parameter {name} = {value:g} ignored: {exc}"))
                continue
            restored.append(f"{name}={value:g}")
        if store is not None and restored:
            report.append((logging.INFO, f"restored {len(restored)} parameter{'s' if len(restored) != 1 else ''} "
                                         f"from {store.path}: {', '.join(restored)}"))
        server = ParamServer(table, cfg, config.system_id, config.component_id,
                             bytewise=bytewise_encoding(config.mode_encoding))
        return cls(table, server, store, table.values(config), report), cfg

    def attach(self, supervisor: Any, pipeline: RampedPipeline) -> None:
        """The running vehicle whose supervisor and pipeline take accepted values."""
        self.supervisor = supervisor
        self.pipeline = pipeline

    def handle(self, msg: Any) -> list[Action]:
        """The actions answering one parameter message (``server.for_us(msg)``)."""
        msg = self._snap(msg)
        reply = self.server.handle(msg)
        actions: list[Action] = [SendGcs(m) for m in reply.messages]
        actions += [StatusText(_WARNING, text) for text in reply.refusals]
        if reply.changed is not None:
            actions += self._put_in_force(reply.changed, reply.name)
        return actions

    def _snap(self, msg: Any) -> Any:
        """A PARAM_SET's float32 value that equals the present or the file's value (to float32) is that
        value exactly: a saved parameter file loads back without "changing" 0.1 to 0.10000000149."""
        if msg.get_type() != "PARAM_SET":
            return msg
        i = self.table.index(param_name(msg.param_id))
        if i is None:
            return msg
        name = self.table.specs[i].name
        for candidate in (self.table.specs[i].value_of(self.server.cfg), self.file_values[name]):
            if _f32(candidate) == _f32(float(msg.param_value)):
                msg.param_value = candidate
                break
        return msg

    def _put_in_force(self, cfg: ServiceConfig, name: str) -> list[Action]:
        previous = self.server.cfg
        actions = self._apply(cfg, name)
        spec = self.table.spec(name)
        law = getattr(getattr(cfg, "control", None), "law", None)
        if law in spec.redesign and spec.internal_of(cfg) != spec.internal_of(previous):
            # the law flies its present design until the new one is solved (the daemon's worker)
            actions.append(Redesign(name, spec.value_of(cfg), cfg, previous))
        return actions

    def revert(self, cfg: ServiceConfig, name: str) -> list[Action]:
        """``name`` back to its value in ``cfg`` (a re-design for a new value could not be solved), stored and
        told to the ground stations; nothing is re-designed (the design of ``cfg`` is the one flying)."""
        return self._apply(cfg, name)

    def _apply(self, cfg: ServiceConfig, name: str) -> list[Action]:
        sup = self.supervisor
        if sup is not None:
            sup.cfg = cfg
            sup.failsafe.params = cfg.failsafe
            if sup.formation is not None and cfg.formation is not None:
                sup.formation.retune(cfg.formation, PARAM_RAMP_S)  # a follower's place, moved over the ramp
        if self.pipeline is not None:
            self.pipeline.retune(cfg)
        actions: list[Action] = []
        value = self.table.spec(name).value_of(cfg)
        if self.store is not None:
            try:
                self.store.save(self.changed_values(cfg))
            except OSError as exc:  # a full or read-only disk must not stop the vehicle
                actions.append(LogLine(logging.ERROR, f"could not store parameter {name}: {exc}"))
                actions.append(StatusText(3, f"param: {name} = {value:g} in force but not stored ({exc})"))
        actions.append(LogLine(logging.INFO, f"parameter {name} = {value:g}"))
        return [*actions, *(SendGcs(m) for m in self.server.accept(cfg, name))]

    def changed_values(self, cfg: ServiceConfig) -> dict[str, float]:
        """The values of ``cfg`` that differ from the configuration file's."""
        return {n: v for n, v in self.table.values(cfg).items() if v != self.file_values[n]}
