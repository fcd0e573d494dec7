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
      resynthesis: {enabled: false, threshold: 0.7, settle_s: 5, band: 0.05, rearm_change: 0.1, delay_s: 0}
                                # online re-design of lpv-ftc / lpv-lqr for a settled rudder-effectiveness
                                # estimate (delay_s: in-process runs only, the simulated solve time)

The path kind (``hermite`` | ``straight``) is a top-level key of the file and
is passed in.

A quadrotor (``vehicle: quadrotor``) has its own two sections::

    guidance: {lookahead_m: 2, acceptance_radius_m: 0.5, vertical_speed_mps: 0.5, max_speed_mps: 3,
               land_target_m: 0.1, landed_altitude_m: 0.03, landed_s: 1}
    control: {law: quad-baseline}   # a name of uvpilot.control.quad_tracking.QUAD_CONTROLLERS:
                                    #   quad-baseline | quad-fuzzy | quad-normal | quad-aftc | quad-lpv | quad-lqr
    control: {law: quad-lpv, lpv: {mass_kg: 1.6, effectiveness: 0.8}}   # a mission's scheduled law
    control: {law: quad-aftc, resynthesis: {enabled: true, threshold: 0.9, settle_s: 5}}
                                    # online re-design of quad-aftc for a settled motor-effectiveness
                                    #   estimate (the same keys as a boat's control.resynthesis)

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

from uvpilot.control.params import (
    CONTROL_LAWS, LPV_CONTROL_LAWS, RESYNTHESIS_LAWS, SF_CONTROL_LAWS, ControlParams, HeadingControlParams,
    ResynthesisParams, SfControlParams, SpeedControlParams,
)
from uvpilot.guidance.params import (
    LAW_NAMES, AlosParams, GuidanceParams, IlosParams, LookaheadParams, SwitchingParams,
)
from uvpilot.control.quad_laws import (DEFAULT_QUAD_LAW, QUAD_CONTROL_LAWS, QUAD_RESYNTHESIS_LAWS,
                                       SCHEDULED_QUAD_LAWS)
from uvpilot.guidance.quad_reference import QuadReferenceParams
from uvpilot.models.vessel import VesselParams
from uvpilot.schema_fields import DEGREES, Field, Record, degrees_of
from uvpilot.yaml_source import Item, Section, YamlMap, describe, is_number

__all__ = [
    "GUIDANCE_KEYS", "CONTROL_KEYS",
    "read_vessel_control", "read_guidance", "read_control", "read_lookahead", "read_switching",
    "QUAD_GUIDANCE_KEYS", "QUAD_CONTROL_KEYS", "QUAD_SCHEDULE_KEYS", "read_quad_guidance", "read_quad_control",
    "read_quad_schedule", "read_alos", "write_lookahead",
    "GUIDANCE_LAW", "MIN_SPEED", "LOOKAHEAD_CONSTANT", "LOOKAHEAD_VARYING", "SWITCHING", "ALOS", "ILOS",
    "CONTROL_LAW", "HEADING", "SPEED", "SF", "RESYNTHESIS", "QUAD_GUIDANCE", "QUAD_SCHEDULE", "RECORDS",
]

GUIDANCE_KEYS = ("law", "lookahead", "switching", "alos", "ilos", "min_speed_mps")
CONTROL_KEYS = ("law", "heading", "speed", "sf", "resynthesis")
_SWITCHING_KINDS = ("along_track", "circle")

# ---------------------------------------------------------------- declarations

GUIDANCE_LAW = Field("law", type="choice", choices=LAW_NAMES, doc="the LOS law")
MIN_SPEED = Field("min_speed_mps", unit="m/s", gt=0, doc="floor of U in the LOS equations")
LOOKAHEAD_CONSTANT = Record("guidance.lookahead", LookaheadParams, (
    Field("delta_m", unit="m", gt=0, required=True, doc="constant lookahead Delta"),
), doc="a constant lookahead")
LOOKAHEAD_VARYING = Record("guidance.lookahead", LookaheadParams, (
    Field("min_m", unit="m", gt=0, doc="(35) Delta_min"),
    Field("max_m", unit="m", gt=0, doc="(35) Delta_max (>= min_m)"),
    Field("k_e1", unit="1/m^2", ge=0, doc="(35) weight of the cross-track error"),
    Field("k_e2", unit="s^2/m^2", ge=0, doc="(35) weight of its rate"),
), doc="the time-varying lookahead (35)")
SWITCHING = Record("guidance.switching", SwitchingParams, (
    Field("kind", type="choice", choices=_SWITCHING_KINDS, doc="when a waypoint counts as reached"),
    Field("switch_distance_m", unit="m", gt=0, doc="along-track distance before the waypoint"),
    Field("acceptance_radius_m", unit="m", gt=0, doc="circle of acceptance"),
), doc="waypoint switching")
ALOS = Record("guidance.alos", AlosParams, (
    Field("k_o", gt=0, doc="adaptation gain of the crab-angle estimate"),
    Field("kappa", gt=0, doc="projection smoothness"),
    Field("beta_max_deg", attr="beta_max_rad", unit="deg", gt=-90, lt=90, convert=DEGREES,
          doc="upper bound of the crab-angle estimate (> beta_min_deg)"),
    Field("beta_min_deg", attr="beta_min_rad", unit="deg", gt=-90, lt=90, convert=DEGREES,
          doc="lower bound of the crab-angle estimate"),
), doc="adaptive LOS")
ILOS = Record("guidance.ilos", IlosParams, (Field("sigma", gt=0, doc="integral gain of integral LOS"),),
              doc="integral LOS")

CONTROL_LAW = Field("law", type="choice", choices=CONTROL_LAWS, doc="the tracking controller")
HEADING = Record("control.heading", HeadingControlParams, (
    Field("omega_n_rad_s", unit="rad/s", gt=0, doc="closed-loop natural frequency"),
    Field("zeta", gt=0, doc="closed-loop damping"),
    Field("integral_time_s", unit="s", gt=0, allow_inf=True, doc="Ti (.inf: no integral action)"),
    Field("yaw_rate_filter_s", unit="s", gt=0, doc="time constant of the yaw-rate feed-forward filter"),
    Field("max_yaw_rate_deg_s", attr="max_yaw_rate_rad_s", unit="deg/s", gt=0, convert=DEGREES,
          doc="limit of the yaw-rate feed-forward"),
), doc="the PID heading autopilot")
SPEED = Record("control.speed", SpeedControlParams, (
    Field("bandwidth_rad_s", unit="rad/s", gt=0, doc="closed-loop speed bandwidth"),
    Field("integral_time_s", unit="s", gt=0, allow_inf=True, doc="Ti (.inf: no integral action)"),
), doc="the surge-speed PI")
SF = Record("control.sf", SfControlParams, (
    Field("design_speed_mps", unit="m/s", gt=0, doc="surge speed the Serret-Frenet laws are designed at"),
), doc="the Serret-Frenet controllers")
RESYNTHESIS = Record("control.resynthesis", ResynthesisParams, (
    Field("enabled", type="boolean", doc="re-design the law online for a settled actuator-effectiveness estimate "
                                        "(the 4.4 laws: the rudder's; quad-aftc: each motor's)"),
    Field("threshold", gt=0, le=1, doc="the estimated effectiveness must stay below this"),
    Field("settle_s", unit="s", gt=0, doc="for this long"),
    Field("band", ge=0, doc="with its spread within this"),
    Field("rearm_change", gt=0, doc="how far a newly settled level must lie from the last re-designed for (> band)"),
    Field("delay_s", unit="s", ge=0, doc="in-process runs: simulated time from the solve to the new gain's use"),
), doc="online re-synthesis from a settled fault estimate")

QUAD_GUIDANCE = Record("guidance", QuadReferenceParams, (
    Field("lookahead_m", unit="m", gt=0, doc="most lead of the carrot"),
    Field("acceptance_radius_m", unit="m", gt=0, doc="default acceptance radius"),
    Field("vertical_speed_mps", unit="m/s", gt=0, doc="take-off and landing speed"),
    Field("max_speed_mps", unit="m/s", gt=0, doc="highest commanded speed"),
    Field("land_target_m", unit="m", gt=0, doc="how far below the ground a landing aims"),
    Field("landed_altitude_m", unit="m", gt=0, doc="below this a landing may count as done"),
    Field("landed_s", unit="s", gt=0, doc="for this long"),
), doc="a quadrotor's outer loop (the carrot reference)")
QUAD_SCHEDULE = Record("control.lpv", None, (
    Field("mass_kg", unit="kg", gt=0, required=True, doc="total mass of the scheduling delta"),
    Field("effectiveness", gt=0, le=1, required=True, doc="thrust effectiveness of the scheduling delta"),
), doc="the scheduling parameters of quad-lpv (4.4.5)")

QUAD_GUIDANCE_KEYS = QUAD_GUIDANCE.keys
QUAD_CONTROL_KEYS = ("law", "lpv", "resynthesis")
QUAD_SCHEDULE_KEYS = QUAD_SCHEDULE.keys

#: the records declared here
RECORDS = (LOOKAHEAD_CONSTANT, LOOKAHEAD_VARYING, SWITCHING, ALOS, ILOS, HEADING, SPEED, SF, RESYNTHESIS,
           QUAD_GUIDANCE, QUAD_SCHEDULE)


def read_lookahead(it: Item) -> LookaheadParams:
    """A number (constant Delta in m) or a mapping: {delta_m} or the time-varying (35) keys."""
    if is_number(it.value):
        return LookaheadParams(time_varying=False, delta_m=LOOKAHEAD_CONSTANT.field("delta_m").read_item(it))
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected a number (constant lookahead in m) or a mapping, got {describe(it.value)}")
    sec = it.section(LOOKAHEAD_CONSTANT.keys + LOOKAHEAD_VARYING.keys)
    constant = [k for k in LOOKAHEAD_CONSTANT.keys if sec.has(k)]
    varying = [k for k in LOOKAHEAD_VARYING.keys if sec.has(k)]
    if constant and varying:
        sec.fail_key(varying[0], "give either delta_m (constant lookahead) or min_m/max_m/k_e1/k_e2 "
                                 "(time-varying (35)), not both")
    if constant:
        return LOOKAHEAD_CONSTANT.read(sec, time_varying=False)
    if not varying:
        sec.fail("expected delta_m (constant lookahead) or min_m, max_m, k_e1, k_e2 (time-varying (35))")
    values = LOOKAHEAD_VARYING.read_values(sec)
    if not values["min_m"] <= values["max_m"]:
        sec.fail_key("max_m" if sec.has("max_m") else "min_m",
                     f"expected min_m <= max_m, got min_m = {values['min_m']:g} and max_m = {values['max_m']:g}")
    return sec.build(LookaheadParams, time_varying=True, **values)


def write_lookahead(la: LookaheadParams) -> str:
    """The flow mapping :func:`read_lookahead` reads back equal."""
    return LOOKAHEAD_VARYING.flow(la) if la.time_varying else LOOKAHEAD_CONSTANT.flow(la)


def read_switching(it: Item) -> SwitchingParams:
    """A kind name, or {kind, switch_distance_m, acceptance_radius_m}."""
    if isinstance(it.value, str):
        if it.value not in _SWITCHING_KINDS:
            it.fail(f"expected one of {', '.join(_SWITCHING_KINDS)}; got {describe(it.value)}")
        return SwitchingParams(kind=it.value)
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected one of {', '.join(_SWITCHING_KINDS)} or a mapping, got {describe(it.value)}")
    return SWITCHING.read(it.section(SWITCHING.keys))


def read_alos(sec: Section) -> AlosParams:
    """``alos``: its fields, and beta_min_deg < beta_max_deg."""
    values = ALOS.read_values(sec)
    if not values["beta_min_rad"] < values["beta_max_rad"]:
        sec.fail_key("beta_max_deg" if sec.has("beta_max_deg") else "beta_min_deg",
                     f"expected beta_min_deg < beta_max_deg, got {degrees_of(values['beta_min_rad']):g} and "
                     f"{degrees_of(values['beta_max_rad']):g}")
    return sec.build(AlosParams, **values)


def read_guidance(parent: Section, path_kind: str, key: str = "guidance") -> GuidanceParams:
    """``parent[key]`` as GuidanceParams (defaults when absent or null), with ``path_kind``."""
    d = GuidanceParams()
    sec = parent.section(key, GUIDANCE_KEYS)
    if sec is None:
        return parent.build(GuidanceParams, path=path_kind)
    la = sec.optional("lookahead")
    sw = sec.optional("switching")
    ilos = ILOS.section(sec, "ilos")
    alos = ALOS.section(sec, "alos")
    return sec.build(
        GuidanceParams,
        law=GUIDANCE_LAW.read(sec, d.law),
        path=path_kind,
        lookahead=d.lookahead if la is None else read_lookahead(la),
        switching=d.switching if sw is None else read_switching(sw),
        alos=d.alos if alos is None else read_alos(alos),
        ilos=d.ilos if ilos is None else ILOS.read(ilos),
        min_speed_mps=MIN_SPEED.read(sec, d.min_speed_mps),
    )


def read_control(parent: Section, key: str = "control") -> ControlParams:
    """``parent[key]`` as ControlParams (defaults when absent or null)."""
    sec = parent.section(key, CONTROL_KEYS)
    if sec is None:
        return ControlParams()
    return sec.build(ControlParams, heading=HEADING.read_or_default(sec, "heading"),
                     speed=SPEED.read_or_default(sec, "speed"), law=CONTROL_LAW.read(sec, ControlParams().law),
                     sf=SF.read_or_default(sec, "sf"), resynthesis=RESYNTHESIS.read_or_default(sec, "resynthesis"))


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
    if control.resynthesis.enabled and control.law not in RESYNTHESIS_LAWS:
        ctrl = root.section("control", CONTROL_KEYS)
        rs = None if ctrl is None else ctrl.section("resynthesis", RESYNTHESIS.keys)
        assert rs is not None  # enabled was read from it
        rs.fail_key("enabled", f"online re-synthesis re-designs a law whose design takes the estimated rudder "
                               f"effectiveness ({', '.join(RESYNTHESIS_LAWS)}); control law {control.law} has none")
    return control

def read_quad_guidance(parent: Section, key: str = "guidance") -> QuadReferenceParams:
    """A quadrotor's ``parent[key]`` as QuadReferenceParams (defaults when absent or null)."""
    return QUAD_GUIDANCE.read_or_default(parent, key)


def read_quad_control(parent: Section, key: str = "control", *, allow_schedule: bool = False) -> str:
    """A quadrotor's ``parent[key]``: the inner controller's name (default quad-baseline).

    ``allow_schedule``: the section may also hold ``lpv`` (read by :func:`read_quad_schedule`); it may
    always hold ``resynthesis`` (read by :func:`read_quad_resynthesis`).
    """
    sec = parent.section(key, QUAD_CONTROL_KEYS if allow_schedule else ("law", "resynthesis"))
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
    values = QUAD_SCHEDULE.read_values(lpv)
    return (values["mass_kg"], values["effectiveness"])


def read_quad_resynthesis(parent: Section, key: str = "control") -> ResynthesisParams:
    """A quadrotor's ``parent[key].resynthesis`` (defaults, off, when absent); enabled only for a law that can
    re-design from its motor-effectiveness estimate (:data:`QUAD_RESYNTHESIS_LAWS`), an error at ``enabled``
    otherwise, as a boat's law that cannot re-design is refused."""
    sec = parent.section(key, QUAD_CONTROL_KEYS)
    if sec is None:
        return ResynthesisParams()
    rs = RESYNTHESIS.read_or_default(sec, "resynthesis")
    law = sec.choice("law", QUAD_CONTROL_LAWS, DEFAULT_QUAD_LAW)
    if rs.enabled and law not in QUAD_RESYNTHESIS_LAWS:
        it = sec.section("resynthesis", RESYNTHESIS.keys)
        assert it is not None  # enabled was read from it
        it.fail_key("enabled", f"online re-synthesis re-designs a law whose design takes the estimated motor "
                               f"effectiveness ({', '.join(QUAD_RESYNTHESIS_LAWS)}); control law {law} has none")
    return rs
