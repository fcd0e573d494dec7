"""Thesis scenario files -> :class:`ScenarioFile`: the runner, the plant, the controllers and the numbers of one run.

A scenario file is YAML (the shipped ones are ``uvpilot/shipped/scenarios/<section>-<name>.yaml``)::

    runner: quad_aftc_scenario     # a module of uvpilot/experiments
    model: physical                # physical: the kind's plant; design: the thesis's design model
    label: "scenario 1a: ..."      # the report's scenario column
    controllers: [normal, adaptive]
    params: {...}                  # the runner's scenario dataclass, field by field (units in the names)
    thesis: {metric: claim}        # what the thesis states, per metric: one claim, or one per controller
    claims: {metric: {controller: {lower_than: baseline}}}   # a claim in words, checkable (below)
    mission: thesis/alos-scenario1 # only for runners that fly a mission (a shipped name or a path)

``claims:`` restates a claim the thesis makes in words in one of the forms of
:mod:`uvpilot.experiments.report_claims` (``lower_than``/``higher_than``/``same_as`` a controller,
``below``/``above`` a number, ``within: [lo, hi]``, ``equals: "words"``), per metric either for
every controller (a bound or an outcome) or per controller; the row keeps showing the thesis's
words. A claim is refused where the file's thesis value for that row is a number (the number is
judged) and a comparison must name another controller of the file.

A load returns a complete :class:`ScenarioFile` or raises :class:`uvpilot.errors.MissionError`
naming the file, the 1-based line, the dotted field and what was expected; unknown keys are
refused. The runners keep their scenario dataclasses (``SfScenario``, ``QuadAftcScenario``
...); this module is the only place that builds them from files.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from uvpilot import shipped
from uvpilot.control.sf_controllers import SF_CONTROLLERS
from uvpilot.errors import MissionError
from uvpilot.experiments import (aftc_scenario, alos_scenario, fixedwing_rudder_scenario, formation_scenario,
                                 lpv_scenario, quad_aftc_scenario, quad_fuzzy_scenario, quad_lpv_scenario,
                                 sf_scenario)
from uvpilot.experiments.aftc_scenario import YawMomentFault
from uvpilot.experiments.alos_scenario import AlosScenario
from uvpilot.experiments.fixedwing_rudder_scenario import StuckSurfaceCase
from uvpilot.experiments.formation_scenario import FormationCase
from uvpilot.experiments.lpv_scenario import LpvScenario
from uvpilot.experiments.quad_aftc_scenario import QuadAftcScenario
from uvpilot.experiments.quad_fuzzy_scenario import QuadFuzzyScenario
from uvpilot.experiments.quad_lpv_scenario import QuadLpvScenario
from uvpilot.experiments.report_claims import CLAIM_KINDS, COMPARISONS, Claim
from uvpilot.experiments.sf_scenario import SfScenario
from uvpilot.loading.files import read_text
from uvpilot.models.quadrotor import MOTOR_NAMES, ForceDisturbance
from uvpilot.yaml_source import Item, Section, YamlMap, describe, is_number, load_yaml

__all__ = ["MODELS", "RUNNERS", "ScenarioFile", "load_scenario", "parse_scenario", "scenario_path",
           "shipped_scenario_names"]

#: ``model:`` physical = the vehicle kind's own plant; design = the thesis's design model of the section
MODELS = ("physical", "design")
_ROOT_KEYS = ("runner", "model", "label", "controllers", "params", "thesis", "claims", "mission")


@dataclass(frozen=True)
class ScenarioFile:
    """One scenario file, read.

    Attributes
    ----------
    name:
        The file's stem (``4.2-scenario1a``).
    source:
        The file, as errors name it.
    runner, section:
        The experiments module that flies it and the thesis section it reports under.
    model:
        ``physical`` (the kind's plant) or ``design`` (the thesis's design model).
    label:
        The report's scenario column, before the model's note (:attr:`row_label`).
    controllers:
        The controllers compared, in report order.
    params:
        The runner's scenario dataclass.
    thesis:
        metric -> the thesis's claim: a number, words or None, or a mapping controller -> claim.
    claims:
        metric -> controller -> the thesis's claim in a checkable form (``claims:`` of the file).
    mission:
        The mission file the runner starts from (runners that fly one), else None.
    model_note:
        What the row label adds for the model ("design model (178)"), or "".
    """

    name: str
    source: str
    runner: str
    section: str
    model: str
    label: str
    controllers: tuple[str, ...]
    params: Any
    thesis: Mapping[str, Any] = field(default_factory=dict)
    claims: Mapping[str, Mapping[str, Claim]] = field(default_factory=dict)
    mission: Path | None = None
    model_note: str = ""

    @property
    def row_label(self) -> str:
        """The scenario column of the report: the label, and the design model when that is what flies."""
        return f"{self.label} ({self.model_note})" if self.model_note else self.label

    def claim(self, metric: str, controller: str) -> Any:
        """The thesis's claim on ``metric`` for ``controller`` (None: the file states none)."""
        c = self.thesis.get(metric)
        return c.get(controller) if isinstance(c, Mapping) else c

    def checkable(self, metric: str, controller: str) -> Claim | None:
        """The file's checkable form of the thesis's claim on ``metric`` for ``controller`` (None: none given)."""
        return self.claims.get(metric, {}).get(controller)


# ---------------------------------------------------------------- readers of each runner's params

def _xyz(item: Item, n: int, what: str) -> tuple[float, ...]:
    """A list of ``n`` finite numbers."""
    vals = list(item.items())
    if len(vals) != n:
        item.fail(f"expected {n} numbers ({what}), got {len(vals)}")
    return tuple(v.number() for v in vals)


def _motor_losses(sec: Section, key: str) -> dict[str, float]:
    """A mapping motor -> fraction of effectiveness lost, in [0, 1)."""
    losses = sec.item(key).section(MOTOR_NAMES)
    return {m: losses.number(m, ge=0.0, lt=1.0) for m in losses.value}


def _pose(sec: Section, key: str, with_yaw: bool) -> tuple[float, ...]:
    """``{x_m, y_m, z_m[, yaw_deg]}`` (QuadrotorSim's earth frame, z up) as a tuple, yaw in rad."""
    keys = ("x_m", "y_m", "z_m") + (("yaw_deg",) if with_yaw else ())
    p = sec.item(key).section(keys)
    out = tuple(p.number(k) for k in keys[:3])
    return out + ((math.radians(p.number("yaw_deg", 0.0, ge=-180.0, le=180.0)),) if with_yaw else ())


def _read_sf(sec: Section, name: str, label: str) -> SfScenario:
    d = sec.item("disturbance").section(("kind", "amplitude_mps2", "start_s", "end_s", "omega_rad_s"))
    kind = d.choice("kind", ("step", "sine"))
    start = d.number("start_s", ge=0.0)
    end = d.number("end_s", math.inf, gt=start, allow_inf=True)
    if kind == "step" and d.has("omega_rad_s"):
        d.fail_key("omega_rad_s", "a step disturbance has no omega_rad_s (only kind: sine does)")
    omega = d.number("omega_rad_s", gt=0.0) if kind == "sine" else 0.0
    st = sec.item("start").section(("north_m", "east_m", "heading_deg"))
    return sec.build(SfScenario, name=name, kind=kind, amplitude_mps2=d.number("amplitude_mps2"),
                     start_s=start, end_s=end, omega_rad_s=omega,
                     duration_s=sec.number("duration_s", gt=start), dt_s=sec.number("dt_s", gt=0.0, le=0.1),
                     surge_mps=sec.number("surge_mps", gt=0.0), path_east_m=sec.number("path_east_m"),
                     start_north_m=st.number("north_m"), start_east_m=st.number("east_m"),
                     start_heading_deg=st.number("heading_deg", ge=-180.0, le=360.0))


_SF_KEYS = ("disturbance", "duration_s", "dt_s", "surge_mps", "path_east_m", "start")


def _read_quad_fuzzy(sec: Section, name: str, label: str) -> QuadFuzzyScenario:
    noise = sec.optional("noise_variance")
    return sec.build(QuadFuzzyScenario, name=name, label=label,
                     motor_losses=tuple(_motor_losses(sec, "motor_losses").items()),
                     fault_start_s=sec.number("fault_start_s", ge=0.0),
                     noise_variance=None if noise is None else noise.number(gt=0.0),
                     noise_seed=sec.integer("noise_seed", 0, ge=0), duration_s=sec.number("duration_s", gt=0.0),
                     dt_s=sec.number("dt_s", gt=0.0, le=0.1), start_m=_pose(sec, "start", False),
                     reference=_pose(sec, "reference", True), settle_band_m=sec.number("settle_band_m", gt=0.0))


_QUAD_FUZZY_KEYS = ("motor_losses", "fault_start_s", "noise_variance", "noise_seed", "duration_s", "dt_s", "start",
                    "reference", "settle_band_m")


def _read_force(item: Item) -> ForceDisturbance:
    f = item.section(("start_s", "end_s", "force_n"))
    start = f.number("start_s", ge=0.0)
    return f.build(ForceDisturbance, start_s=start, end_s=f.number("end_s", gt=start),
                   force_n=_xyz(f.item("force_n"), 3, "north, east, up in N"))


def _read_quad_aftc(sec: Section, name: str, label: str) -> QuadAftcScenario:
    forces = sec.optional("forces")
    return sec.build(QuadAftcScenario, label=label, losses=_motor_losses(sec, "losses"),
                     fault_start_s=sec.number("fault_start_s", ge=0.0),
                     disturbances=() if forces is None else tuple(_read_force(i) for i in forces.items()),
                     noise_variance=sec.number("noise_variance", 0.0, ge=0.0),
                     noise_seed=sec.integer("noise_seed", 0, ge=0), duration_s=sec.number("duration_s", gt=0.0),
                     dt_s=sec.number("dt_s", gt=0.0, le=0.1), reference=_pose(sec, "reference", True),
                     thrust_to_moment_m=(sec.number("thrust_to_moment_m", gt=0.0)
                                         if sec.has("thrust_to_moment_m") else None),
                     fault_on_trim_deviation=sec.boolean("fault_on_trim_deviation", False),
                     survival_seeds=sec.integer("survival_seeds", 0, ge=0))


_QUAD_AFTC_KEYS = ("losses", "fault_start_s", "forces", "noise_variance", "noise_seed", "duration_s", "dt_s",
                   "reference", "thrust_to_moment_m", "fault_on_trim_deviation", "survival_seeds")


def _read_aftc(sec: Section, name: str, label: str) -> YawMomentFault:
    f = sec.item("fault").section(("offset_nm", "amplitude_nm", "period_s", "start_s", "end_s"))
    start = f.number("start_s", ge=0.0)
    amplitude = f.number("amplitude_nm", 0.0)
    if amplitude != 0.0 and not f.has("period_s"):
        f.fail("a fault with amplitude_nm != 0 needs its period_s")
    period = f.number("period_s", math.inf, gt=0.0, allow_inf=True)
    return f.build(YawMomentFault, offset_nm=f.number("offset_nm"), amplitude_nm=amplitude,
                   omega_rad_s=2.0 * math.pi / period, start_s=start, end_s=f.number("end_s", gt=start))


def _read_alos(sec: Section, name: str, label: str) -> AlosScenario:
    return sec.build(AlosScenario, route_scale=sec.number("route_scale", 1.0, gt=0.0),
                     straight_legs=sec.boolean("straight_legs", False),
                     constant_lookahead_m=sec.number("constant_lookahead_m", 4.0, gt=0.0),
                     steady_fraction=sec.number("steady_fraction", 0.4, gt=0.0, le=1.0))


_ALOS_KEYS = ("route_scale", "straight_legs", "constant_lookahead_m", "steady_fraction")


def _read_stuck_surface(sec: Section, name: str, label: str) -> StuckSurfaceCase:
    return sec.build(StuckSurfaceCase, stuck_deg=sec.number("stuck_deg", ge=-25.0, le=25.0),
                     start_s=sec.number("start_s", ge=0.0))


def _read_formation(sec: Section, name: str, label: str) -> FormationCase:
    event = sec.number("event_s", ge=0.0) if sec.has("event_s") else None
    return sec.build(FormationCase, scale=sec.number("scale", gt=0.0), focus=sec.string("focus"),
                     window_s=sec.number("window_s", 30.0, gt=0.0), event_s=event)


def _read_lpv(sec: Section, name: str, label: str) -> LpvScenario:
    if sec.has("speed_step_s") != sec.has("speed_ref_after_mps"):
        given, missing = ("speed_step_s", "speed_ref_after_mps")[::1 if sec.has("speed_step_s") else -1]
        sec.fail_key(given, f"a speed step needs both speed_step_s and speed_ref_after_mps; {missing} is missing")
    return sec.build(LpvScenario, name=name, duration_s=sec.number("duration_s", gt=0.0),
                     dt_s=sec.number("dt_s", gt=0.0, le=0.1), speed_ref_mps=sec.number("speed_ref_mps", ge=0.0),
                     heading_ref_deg=sec.number("heading_ref_deg", ge=-180.0, le=180.0),
                     initial_speed_mps=sec.number("initial_speed_mps", ge=0.0),
                     true_mass_kg=sec.number("true_mass_kg", gt=0.0),
                     rudder_loss=sec.number("rudder_loss", 0.0, ge=0.0, lt=1.0),
                     rudder_loss_start_s=sec.number("rudder_loss_start_s", math.inf, ge=0.0, allow_inf=True),
                     initial_heading_deg=sec.number("initial_heading_deg", 0.0, ge=-180.0, le=180.0),
                     heading_step_s=sec.number("heading_step_s", 0.0, ge=0.0),
                     mass_change_s=sec.number("mass_change_s", 0.0, ge=0.0),
                     speed_step_s=sec.number("speed_step_s", math.inf, ge=0.0, allow_inf=True),
                     speed_ref_after_mps=sec.number("speed_ref_after_mps", math.nan, ge=0.0),
                     metrics_from_s=sec.number("metrics_from_s", 0.0, ge=0.0),
                     design_weight_scale=sec.number("design_weight_scale", 1.0, gt=0.0),
                     design_bound_heading_deg=sec.number("design_bound_heading_deg", 0.0, ge=0.0, le=180.0))


_LPV_KEYS = ("duration_s", "dt_s", "speed_ref_mps", "heading_ref_deg", "initial_speed_mps", "true_mass_kg",
             "rudder_loss", "rudder_loss_start_s", "initial_heading_deg", "heading_step_s", "mass_change_s",
             "speed_step_s", "speed_ref_after_mps", "metrics_from_s", "design_weight_scale",
             "design_bound_heading_deg")


def _read_quad_lpv(sec: Section, name: str, label: str) -> QuadLpvScenario:
    duration = sec.number("duration_s", gt=0.0)
    return sec.build(QuadLpvScenario, duration_s=duration, dt_s=sec.number("dt_s", gt=0.0, le=0.1),
                     payload_kg=sec.number("payload_kg", ge=0.0), battery_start_v=sec.number("battery_start_v", gt=0.0),
                     climb_rate_mps=sec.number("climb_rate_mps", gt=0.0),
                     target_height_m=sec.number("target_height_m", gt=0.0),
                     noise_variance=sec.number("noise_variance", gt=0.0),
                     noise_period_s=sec.number("noise_period_s", gt=0.0), noise_seed=sec.integer("noise_seed", ge=0),
                     residual_window_s=sec.number("residual_window_s", gt=0.0, le=duration))


_QUAD_LPV_KEYS = ("duration_s", "dt_s", "payload_kg", "battery_start_v", "climb_rate_mps", "target_height_m",
                  "noise_variance", "noise_period_s", "noise_seed", "residual_window_s")


@dataclass(frozen=True)
class _Runner:
    """What a scenario file of one runner may hold."""

    section: str
    controllers: tuple[str, ...]
    #: model -> what the row label says of it ("" for the kind's plant)
    models: Mapping[str, str]
    params_keys: tuple[str, ...]
    #: (the params mapping, the file's name, its label) -> the runner's dataclass
    read: Callable[[Section, str, str], Any]
    thesis_keys: tuple[str, ...] = ()
    needs_mission: bool = False
    #: metrics a ``claims:`` entry may name beyond ``thesis_keys`` (rows whose words the runner holds)
    claim_keys: tuple[str, ...] = ()


#: runner (a module of uvpilot/experiments) -> its schema
RUNNERS: Mapping[str, _Runner] = MappingProxyType({
    "sf_scenario": _Runner("3.2", tuple(SF_CONTROLLERS), {"physical": "", "design": "design model (40)-(41)"},
                           _SF_KEYS, _read_sf, sf_scenario.THESIS_KEYS),
    "quad_fuzzy_scenario": _Runner("4.1", quad_fuzzy_scenario.CONTROLLERS, {"physical": ""}, _QUAD_FUZZY_KEYS,
                                   _read_quad_fuzzy, quad_fuzzy_scenario.THESIS_KEYS,
                                   claim_keys=quad_fuzzy_scenario.CLAIM_KEYS),
    "quad_aftc_scenario": _Runner("4.2", quad_aftc_scenario.CONTROLLERS, {"physical": ""}, _QUAD_AFTC_KEYS,
                                  _read_quad_aftc, quad_aftc_scenario.THESIS_KEYS,
                                  claim_keys=quad_aftc_scenario.CLAIM_KEYS),
    "aftc_scenario": _Runner("4.3", aftc_scenario.CONTROLLERS, {"physical": ""}, ("fault",), _read_aftc,
                             needs_mission=True, claim_keys=aftc_scenario.CLAIM_KEYS),
    "lpv_scenario": _Runner("4.4", lpv_scenario.CONTROLLERS, {"design": "design model (178)"}, _LPV_KEYS,
                            _read_lpv, tuple(lpv_scenario.METRICS)),
    "quad_lpv_scenario": _Runner("4.4.5", quad_lpv_scenario.CONTROLLERS, {"physical": ""}, _QUAD_LPV_KEYS,
                                 _read_quad_lpv, quad_lpv_scenario.METRIC_KEYS),
    "alos_scenario": _Runner("3.1.4", alos_scenario.CONTROLLERS, {"physical": ""}, _ALOS_KEYS, _read_alos,
                             alos_scenario.THESIS_KEYS, needs_mission=True),
    "fixedwing_rudder_scenario": _Runner("5.3", fixedwing_rudder_scenario.CONTROLLERS, {"physical": ""},
                                         ("stuck_deg", "start_s"), _read_stuck_surface, needs_mission=True),
    "formation_scenario": _Runner("5.3", formation_scenario.CONTROLLERS, {"physical": ""},
                                  ("scale", "focus", "window_s", "event_s"), _read_formation, formation_scenario.THESIS_KEYS,
                                  needs_mission=True),
})


# ---------------------------------------------------------------- the file

def _controllers(root: Section, known: tuple[str, ...]) -> tuple[str, ...]:
    out: list[str] = []
    for it in root.item("controllers").items():
        if not isinstance(it.value, str) or it.value not in known:
            it.fail(f"expected one of {', '.join(known)}; got {describe(it.value)}")
        if it.value in out:
            it.fail(f"controller {it.value!r} is listed twice")
        out.append(it.value)
    if not out:
        root.fail_key("controllers", "expected at least one controller")
    return tuple(out)


def _claim(item: Item) -> Any:
    v = item.value
    if v is None or isinstance(v, str) or is_number(v):
        if is_number(v) and not math.isfinite(float(v)):
            item.fail(f"expected a finite number or words, got {describe(v)}")
        return v
    item.fail(f"expected a number, words or null (the thesis's claim), got {describe(v)}")


def _thesis(root: Section, keys: tuple[str, ...], controllers: tuple[str, ...]) -> dict[str, Any]:
    sec = root.section("thesis", keys)
    if sec is None:
        return {}
    out: dict[str, Any] = {}
    for metric in sec.value:
        it = sec.item(metric)
        if isinstance(it.value, YamlMap):
            per = it.section(controllers)
            out[metric] = {c: _claim(per.item(c)) for c in per.value}
        else:
            out[metric] = _claim(it)
    return out


def _one_claim(item: Item) -> Claim:
    """``{KIND: OPERAND}``, one of the closed set of claim forms."""
    sec = item.section(CLAIM_KINDS)
    if len(sec.value) != 1:
        item.fail(f"expected one claim, a mapping of one of {', '.join(CLAIM_KINDS)}; got {len(sec.value)} keys")
    kind = next(iter(sec.value))
    op = sec.item(kind)
    if kind in COMPARISONS or kind == "equals":
        if not isinstance(op.value, str) or not op.value.strip():
            what = "a controller" if kind in COMPARISONS else "words in quotes"
            op.fail(f"expected {what}, got {describe(op.value)}")
        return Claim(kind, op.value)
    if kind == "within":
        lo, hi = (v.number() for v in _pair(op))
        if lo > hi:
            op.fail(f"expected [lo, hi] with lo <= hi, got [{lo:g}, {hi:g}]")
        return Claim(kind, (lo, hi))
    return Claim(kind, op.number())


def _pair(item: Item) -> list[Item]:
    vals = list(item.items())
    if len(vals) != 2:
        item.fail(f"expected [lo, hi], two numbers; got {len(vals)}")
    return vals


def _claims(root: Section, keys: tuple[str, ...], controllers: tuple[str, ...],
            thesis: Mapping[str, Any]) -> dict[str, dict[str, Claim]]:
    """``claims:``: metric -> one claim for every controller (a bound or an outcome), or controller -> claim."""
    sec = root.section("claims", keys)
    if sec is None:
        return {}
    out: dict[str, dict[str, Claim]] = {}
    for metric in sec.value:
        it = sec.item(metric)
        if isinstance(it.value, YamlMap) and len(it.value) == 1 and next(iter(it.value)) in CLAIM_KINDS:
            claim = _one_claim(it)
            if claim.kind in COMPARISONS:
                it.fail(f"{claim.kind} names a controller: give the claim per controller "
                        f"({metric}: {{CONTROLLER: {{{claim.kind}: ...}}}})")
            per = {c: (claim, it) for c in controllers}
        else:
            psec = it.section(controllers)
            per = {c: (_one_claim(psec.item(c)), psec.item(c)) for c in psec.value}
        for c, (claim, where) in per.items():
            stated = thesis.get(metric)
            stated = stated.get(c) if isinstance(stated, Mapping) else stated
            if is_number(stated):
                where.fail(f"the thesis gives a number here ({describe(stated)}), which is judged as a number; "
                           "a claim is for words")
            if claim.against is not None and (claim.against not in controllers or claim.against == c):
                where.fail(f"{claim.kind} must name another controller of this file "
                           f"({', '.join(x for x in controllers if x != c)}); got {claim.against!r}")
        out[metric] = {c: claim for c, (claim, _) in per.items()}
    return out


def _mission(root: Section, base_dir: Path | None) -> Path:
    name = root.string("mission")
    p = Path(name).expanduser()
    if not p.is_absolute() and base_dir is not None:
        p = base_dir / p
    if p.is_file():
        return p
    found = shipped.mission_file(name)
    if found is None:
        root.fail_key("mission", f"no mission file or shipped mission {name!r} (looked for {p})")
    return found


def parse_scenario(text: str, source: str, *, base_dir: str | Path | None = None) -> ScenarioFile:
    """Parse a scenario from YAML text (``source`` names it in errors; a relative mission is taken from ``base_dir``)."""
    root = Section.root(load_yaml(text, source), source=source, error=MissionError, allowed=_ROOT_KEYS)
    runner_name = root.choice("runner", tuple(RUNNERS))
    spec = RUNNERS[runner_name]
    model = root.choice("model", MODELS)
    if model not in spec.models:
        root.fail_key("model", f"runner {runner_name} flies only the {' or '.join(spec.models)} model")
    label = root.string("label")
    controllers = _controllers(root, spec.controllers)
    stem = Path(source).name
    for suffix in (".yaml", ".yml"):
        stem = stem.removesuffix(suffix)
    value = spec.read(root.item("params").section(spec.params_keys), stem, label)
    if spec.needs_mission:
        mission: Path | None = _mission(root, Path(base_dir) if base_dir is not None else None)
    else:
        if root.has("mission"):
            root.fail_key("mission", f"runner {runner_name} flies no mission file")
        mission = None
    thesis = _thesis(root, spec.thesis_keys, controllers)
    claims = _claims(root, (*spec.thesis_keys, *spec.claim_keys), controllers, thesis)
    return ScenarioFile(name=stem, source=source, runner=runner_name, section=spec.section, model=model,
                        label=label, controllers=controllers, params=value, thesis=thesis, claims=claims,
                        mission=mission, model_note=spec.models[model])


def shipped_scenario_names() -> tuple[str, ...]:
    """Names of the shipped scenario files (``uvpilot/shipped/scenarios``)."""
    return shipped.scenario_names()


def scenario_path(name_or_path: str | os.PathLike[str]) -> Path:
    """The file of a scenario: ``name_or_path`` when that file exists, else the shipped scenario of that name.

    Raises MissionError (naming it and the shipped names) when neither exists.
    """
    p = Path(name_or_path).expanduser()
    if p.is_file():
        return p
    found = shipped.scenario_file(str(name_or_path))
    if found is None:
        raise MissionError(f"no such file, and no shipped scenario of that name; shipped: "
                           f"{', '.join(shipped_scenario_names())}", file=str(name_or_path))
    return found


def load_scenario(name_or_path: str | os.PathLike[str]) -> ScenarioFile:
    """Load a scenario file, or the shipped scenario ``name`` (e.g. ``4.2-scenario1a``)."""
    path = scenario_path(name_or_path)
    return parse_scenario(read_text(path), str(path), base_dir=path.parent)
