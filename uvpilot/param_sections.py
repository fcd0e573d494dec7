"""The ``guidance:`` and ``control:`` YAML sections, read once for missions and service configs.

Schema (every key optional; defaults are those of the parameter dataclasses;
angles in degrees in YAML become radians)::

    guidance:
      law: alos                 # los | ilos | alos
      lookahead: 4              # constant Delta (m), or {delta_m: 4}, or the
                                #   time-varying law (35): {min_m, max_m, k_e1, k_e2}
      switching: along_track    # along_track | circle, or
                                #   {kind, switch_distance_m, acceptance_radius_m}
      alos: {k_o: 100, kappa: 2.1, beta_max_deg: 20, beta_min_deg: -20}
      ilos: {sigma: 0.2}
      min_speed_mps: 0.05       # floor of U in the LOS equations
    control:
      heading: {omega_n_rad_s: 1.0, zeta: 0.9, integral_time_s: .inf, yaw_rate_filter_s: 0.5, max_yaw_rate_deg_s: 45}
      speed: {bandwidth_rad_s: 1.0, integral_time_s: 3}
      law: los-heading          # los-heading | adaptive-ftc | sf-controller-1 .. sf-controller-5 | lpv-ftc | lpv-lqr
      sf: {design_speed_mps: 0.1}   # surge speed the Serret-Frenet controllers are designed at

The path kind (``hermite`` | ``straight``) is a top-level key of the file and
is passed in.

A quadrotor (``vehicle: quadrotor``) has its own two sections::

    guidance: {lookahead_m: 2, acceptance_radius_m: 0.5, vertical_speed_mps: 0.5, max_speed_mps: 3,
               land_target_m: 0.1, landed_altitude_m: 0.03, landed_s: 1}
    control: {law: quad-baseline}   # a name of uvpilot.control.quad_tracking.QUAD_CONTROLLERS:
                                    #   quad-baseline | quad-fuzzy | quad-normal | quad-aftc | quad-lpv | quad-lqr
    control: {law: quad-lpv, lpv: {mass_kg: 1.6, effectiveness: 0.8}}   # a mission's scheduled law

``control.lpv`` is delta = (total mass, thrust effectiveness) that ``quad-lpv`` is
scheduled on, known as 4.4.5 assumes and constant for the flight (absent: the
airframe's mass and 1.0, a full battery). A mission takes it
(``read_quad_control(..., allow_schedule=True)``); a service config reads ``law`` only,
so the daemon schedules ``quad-lpv`` at the airframe's own delta.

(:class:`uvpilot.guidance.quad_reference.QuadReferenceParams`: the carrot's most lead,
the default acceptance radius, the take-off and landing speed, the highest commanded
speed, how far below the ground a landing aims and when it counts as done).
"""

from __future__ import annotations

import math

from uvpilot.control.params import (
    CONTROL_LAWS, LPV_CONTROL_LAWS, SF_CONTROL_LAWS, ControlParams, HeadingControlParams, SfControlParams,
    SpeedControlParams,
)
from uvpilot.guidance.params import (
    LAW_NAMES, AlosParams, GuidanceParams, IlosParams, LookaheadParams, SwitchingParams,
)
from uvpilot.control.quad_tracking import DEFAULT_QUAD_LAW, QUAD_CONTROL_LAWS, SCHEDULED_QUAD_LAWS
from uvpilot.guidance.quad_reference import QuadReferenceParams
from uvpilot.models.vessel import VesselParams
from uvpilot.yaml_source import Item, Section, YamlMap, describe, is_number

__all__ = [
    "GUIDANCE_KEYS", "CONTROL_KEYS",
    "read_vessel_control", "read_guidance", "read_control", "read_lookahead", "read_switching",
    "QUAD_GUIDANCE_KEYS", "QUAD_CONTROL_KEYS", "QUAD_SCHEDULE_KEYS", "read_quad_guidance", "read_quad_control",
    "read_quad_schedule",
]

#: vehicles a file may name

GUIDANCE_KEYS = ("law", "lookahead", "switching", "alos", "ilos", "min_speed_mps")
CONTROL_KEYS = ("law", "heading", "speed", "sf")
_CONSTANT_LOOKAHEAD_KEYS = ("delta_m",)
_VARYING_LOOKAHEAD_KEYS = ("min_m", "max_m", "k_e1", "k_e2")
_SWITCHING_KINDS = ("along_track", "circle")


def read_lookahead(it: Item) -> LookaheadParams:
    """A number (constant Delta in m) or a mapping: {delta_m} or the time-varying (35) keys."""
    d = LookaheadParams()
    if is_number(it.value):
        delta = it.number(gt=0)
        return LookaheadParams(time_varying=False, delta_m=delta)
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected a number (constant lookahead in m) or a mapping, got {describe(it.value)}")
    sec = it.section(_CONSTANT_LOOKAHEAD_KEYS + _VARYING_LOOKAHEAD_KEYS)
    constant = [k for k in _CONSTANT_LOOKAHEAD_KEYS if sec.has(k)]
    varying = [k for k in _VARYING_LOOKAHEAD_KEYS if sec.has(k)]
    if constant and varying:
        sec.fail_key(varying[0], "give either delta_m (constant lookahead) or min_m/max_m/k_e1/k_e2 "
                                 "(time-varying (35)), not both")
    if constant:
        return LookaheadParams(time_varying=False, delta_m=sec.number("delta_m", gt=0))
    if not varying:
        sec.fail("expected delta_m (constant lookahead) or min_m, max_m, k_e1, k_e2 (time-varying (35))")
    min_m = sec.number("min_m", d.min_m, gt=0)
    max_m = sec.number("max_m", d.max_m, gt=0)
    if not min_m <= max_m:
        sec.fail_key("max_m" if sec.has("max_m") else "min_m",
                     f"expected min_m <= max_m, got min_m = {min_m:g} and max_m = {max_m:g}")
    return sec.build(
        LookaheadParams, time_varying=True, delta_m=d.delta_m, min_m=min_m, max_m=max_m,
        k_e1=sec.number("k_e1", d.k_e1, ge=0), k_e2=sec.number("k_e2", d.k_e2, ge=0),
    )


def read_switching(it: Item) -> SwitchingParams:
    """A kind name, or {kind, switch_distance_m, acceptance_radius_m}."""
    d = SwitchingParams()
    if isinstance(it.value, str):
        if it.value not in _SWITCHING_KINDS:
            it.fail(f"expected one of {', '.join(_SWITCHING_KINDS)}; got {describe(it.value)}")
        return SwitchingParams(kind=it.value)
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected one of {', '.join(_SWITCHING_KINDS)} or a mapping, got {describe(it.value)}")
    sec = it.section(("kind", "switch_distance_m", "acceptance_radius_m"))
    return sec.build(
        SwitchingParams,
        kind=sec.choice("kind", _SWITCHING_KINDS, d.kind),
        switch_distance_m=sec.number("switch_distance_m", d.switch_distance_m, gt=0),
        acceptance_radius_m=sec.number("acceptance_radius_m", d.acceptance_radius_m, gt=0),
    )


def _read_alos(sec: Section | None) -> AlosParams:
    d = AlosParams()
    if sec is None:
        return d
    beta_min_deg = sec.number("beta_min_deg", math.degrees(d.beta_min_rad), gt=-90, lt=90)
    beta_max_deg = sec.number("beta_max_deg", math.degrees(d.beta_max_rad), gt=-90, lt=90)
    if not beta_min_deg < beta_max_deg:
        sec.fail_key("beta_max_deg" if sec.has("beta_max_deg") else "beta_min_deg",
                     f"expected beta_min_deg < beta_max_deg, got {beta_min_deg:g} and {beta_max_deg:g}")
    return sec.build(
        AlosParams,
        k_o=sec.number("k_o", d.k_o, gt=0),
        kappa=sec.number("kappa", d.kappa, gt=0),
        beta_min_rad=math.radians(beta_min_deg),
        beta_max_rad=math.radians(beta_max_deg),
    )


def read_guidance(parent: Section, path_kind: str, key: str = "guidance") -> GuidanceParams:
    """``parent[key]`` as GuidanceParams (defaults when absent or null), with ``path_kind``."""
    d = GuidanceParams()
    sec = parent.section(key, GUIDANCE_KEYS)
    if sec is None:
        return parent.build(GuidanceParams, path=path_kind)
    la = sec.optional("lookahead")
    sw = sec.optional("switching")
    ilos = sec.section("ilos", ("sigma",))
    return sec.build(
        GuidanceParams,
        law=sec.choice("law", LAW_NAMES, d.law),
        path=path_kind,
        lookahead=d.lookahead if la is None else read_lookahead(la),
        switching=d.switching if sw is None else read_switching(sw),
        alos=_read_alos(sec.section("alos", ("k_o", "kappa", "beta_max_deg", "beta_min_deg"))),
        ilos=d.ilos if ilos is None else ilos.build(IlosParams, sigma=ilos.number("sigma", d.ilos.sigma, gt=0)),
        min_speed_mps=sec.number("min_speed_mps", d.min_speed_mps, gt=0),
    )


def read_control(parent: Section, key: str = "control") -> ControlParams:
    """``parent[key]`` as ControlParams (defaults when absent or null)."""
    sec = parent.section(key, CONTROL_KEYS)
    if sec is None:
        return ControlParams()
    dh, ds = HeadingControlParams(), SpeedControlParams()
    heading, speed = dh, ds
    h = sec.section("heading", ("omega_n_rad_s", "zeta", "integral_time_s", "yaw_rate_filter_s",
                                "max_yaw_rate_deg_s"))
    if h is not None:
        heading = h.build(
            HeadingControlParams,
            omega_n_rad_s=h.number("omega_n_rad_s", dh.omega_n_rad_s, gt=0),
            zeta=h.number("zeta", dh.zeta, gt=0),
            integral_time_s=h.number("integral_time_s", dh.integral_time_s, gt=0, allow_inf=True),
            yaw_rate_filter_s=h.number("yaw_rate_filter_s", dh.yaw_rate_filter_s, gt=0),
            max_yaw_rate_rad_s=math.radians(h.number("max_yaw_rate_deg_s", math.degrees(dh.max_yaw_rate_rad_s),
                                                     gt=0)),
        )
    s = sec.section("speed", ("bandwidth_rad_s", "integral_time_s"))
    if s is not None:
        speed = s.build(
            SpeedControlParams,
            bandwidth_rad_s=s.number("bandwidth_rad_s", ds.bandwidth_rad_s, gt=0),
            integral_time_s=s.number("integral_time_s", ds.integral_time_s, gt=0, allow_inf=True),
        )
    dsf = SfControlParams()
    sf = dsf
    f = sec.section("sf", ("design_speed_mps",))
    if f is not None:
        sf = f.build(SfControlParams, design_speed_mps=f.number("design_speed_mps", dsf.design_speed_mps, gt=0))
    law = sec.choice("law", CONTROL_LAWS, ControlParams().law)
    return sec.build(ControlParams, heading=heading, speed=speed, law=law, sf=sf)


QUAD_GUIDANCE_KEYS = ("lookahead_m", "acceptance_radius_m", "vertical_speed_mps", "max_speed_mps",
                      "land_target_m", "landed_altitude_m", "landed_s")
QUAD_CONTROL_KEYS = ("law", "lpv")
QUAD_SCHEDULE_KEYS = ("mass_kg", "effectiveness")



def read_vessel_control(root: Section, vessel: str, params: VesselParams) -> ControlParams:
    """``control`` of a boat's mission or configuration, checked against the vessel it will steer.

    The Serret-Frenet laws steer with a rudder (model (40)-(43)); the 4.4 laws are designed
    on the vessel's LPV model (178). A law the vessel cannot fly is an error at ``control.law``.
    """
    control = read_control(root)
    why = None
    if control.law in SF_CONTROL_LAWS and params.steering.kind != "rudder":
        why = (f"control law {control.law} steers with a rudder (Serret-Frenet model (40)-(43)); "
               f"vessel {vessel} steers with {params.steering.kind}")
    elif control.law in LPV_CONTROL_LAWS and params.lpv is None:
        why = (f"control law {control.law} is designed on the vessel's LPV model (178); vessel {vessel} has none "
               f"(its file needs dynamics: lpv-178 and an lpv: table)")
    if why is not None:
        ctrl = root.section("control", CONTROL_KEYS)
        assert ctrl is not None  # a non-default law was read from it
        ctrl.fail_key("law", why)
    return control

def read_quad_guidance(parent: Section, key: str = "guidance") -> QuadReferenceParams:
    """A quadrotor's ``parent[key]`` as QuadReferenceParams (defaults when absent or null)."""
    d = QuadReferenceParams()
    sec = parent.section(key, QUAD_GUIDANCE_KEYS)
    if sec is None:
        return d
    return sec.build(QuadReferenceParams, **{k: sec.number(k, getattr(d, k), gt=0) for k in QUAD_GUIDANCE_KEYS})


def read_quad_control(parent: Section, key: str = "control", *, allow_schedule: bool = False) -> str:
    """A quadrotor's ``parent[key]``: the inner controller's name (default quad-baseline).

    ``allow_schedule``: the section may also hold ``lpv`` (read by :func:`read_quad_schedule`).
    """
    sec = parent.section(key, QUAD_CONTROL_KEYS if allow_schedule else ("law",))
    if sec is None:
        return DEFAULT_QUAD_LAW
    return sec.choice("law", QUAD_CONTROL_LAWS, DEFAULT_QUAD_LAW)


def read_quad_schedule(parent: Section, key: str = "control") -> tuple[float, float] | None:
    """``parent[key].lpv`` as delta = (mass_kg, effectiveness), or None when absent.

    Both keys are required (a known payload and battery, as 4.4.5 assumes); mass > 0,
    effectiveness in (0, 1]. Only a scheduled law (``quad-lpv``) takes it.
    """
    sec = parent.section(key, QUAD_CONTROL_KEYS)
    if sec is None:
        return None
    lpv = sec.section("lpv", QUAD_SCHEDULE_KEYS)
    if lpv is None:
        return None
    law = sec.choice("law", QUAD_CONTROL_LAWS, DEFAULT_QUAD_LAW)
    if law not in SCHEDULED_QUAD_LAWS:
        sec.fail_key("lpv", f"lpv holds the scheduling parameters of {', '.join(SCHEDULED_QUAD_LAWS)}; "
                            f"law {law} is not scheduled")
    return (lpv.number("mass_kg", gt=0), lpv.number("effectiveness", gt=0, le=1))
