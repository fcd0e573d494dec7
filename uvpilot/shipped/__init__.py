"""The files uvpilot ships, found by name: vessels, airframes, the LPV table, service configs, missions.

They are package data, read through :mod:`importlib.resources`, so they are found the same
way in a checkout and in an installed wheel::

    uvpilot/vehicles/usv/vessels/<name>.yaml          vessel: thesis-3.1
    uvpilot/vehicles/usv/lpv/<name>.yaml              lpv: {params: thesis-table-4.3}
    uvpilot/vehicles/quadrotor/airframes/<name>.yaml  airframe: thesis-4.1
    uvpilot/vehicles/fixedwing/airframes/<name>.yaml  airframe: thesis-5.3 (vehicle: fixedwing)
    uvpilot/shipped/config/<name>.yaml                uvpilot run --config usv-sitl
    uvpilot/shipped/missions/<name>.yaml              uvpilot sim thesis/alos-scenario1
    uvpilot/shipped/scenarios/<name>.yaml             uvpilot thesis-report --scenario 4.2-scenario1a
    uvpilot/shipped/campaigns/<name>.yaml             uvpilot campaign usv-rudder-faults

In a checkout the top-level ``config``, ``missions``, ``scenarios`` and ``campaigns`` are symlinks to the last four.
The vessel, airframe and LPV functions return where the file is or would be (so a
"looked for" message can name it); the loaders decide what is a name and what a path.
For the command line, :func:`mission_arg` and :func:`config_arg` turn a name into the
shipped file only when no file of that name exists: a path that exists always wins.
"""

from __future__ import annotations

import os
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

__all__ = [
    "VESSELS", "LPV_TABLES", "AIRFRAMES", "FIXEDWING_AIRFRAMES", "fixedwing_airframe_file",
    "fixedwing_airframe_names", "CONFIGS", "MISSIONS", "MISSION_SUFFIXES",
    "vessel_file", "vessel_names", "lpv_table_file", "airframe_file", "airframe_names",
    "SCENARIOS", "scenario_file", "scenario_names", "CAMPAIGNS", "campaign_file", "campaign_names",
    "mission_file", "config_file", "mission_arg", "config_arg", "shipped_name", "resource_path",
]

_PACKAGE = files("uvpilot")
# anchored at the top package, so finding a file never imports the vehicle packages' code
VESSELS: Traversable = _PACKAGE / "vehicles" / "usv" / "vessels"
LPV_TABLES: Traversable = _PACKAGE / "vehicles" / "usv" / "lpv"
AIRFRAMES: Traversable = _PACKAGE / "vehicles" / "quadrotor" / "airframes"
FIXEDWING_AIRFRAMES: Traversable = _PACKAGE / "vehicles" / "fixedwing" / "airframes"
CONFIGS: Traversable = _PACKAGE / "shipped" / "config"
MISSIONS: Traversable = _PACKAGE / "shipped" / "missions"
SCENARIOS: Traversable = _PACKAGE / "shipped" / "scenarios"
CAMPAIGNS: Traversable = _PACKAGE / "shipped" / "campaigns"
#: files a mission name may end with; a name without one means ``<name>.yaml``
MISSION_SUFFIXES = (".yaml", ".yml", ".plan", ".waypoints")
_CONFIG_SUFFIXES = (".yaml", ".yml")

def _child(directory: Traversable, relative: str) -> Traversable:
    ref = directory
    for part in relative.split("/"):
        ref = ref / part
    return ref


def resource_path(ref: Traversable) -> Path:
    """A filesystem path of the shipped file ``ref``, or the path it would have when it is absent.

    Missions keep their source path (errors and logs name it), so the package must be
    installed as files, as pip installs a wheel; a zipped package is refused with a clear
    error rather than read through temporary copies.
    """
    if not isinstance(ref, Path):
        raise RuntimeError(f"uvpilot's shipped files must be on disk (install the wheel with pip); got {ref!r}")
    return ref


def _stems(directory: Traversable) -> tuple[str, ...]:
    return tuple(sorted(p.name[:-len(".yaml")] for p in directory.iterdir() if p.name.endswith(".yaml")))


def vessel_file(name: str) -> Path:
    """The shipped vessel file of ``name`` (``vehicles/usv/vessels/<name>.yaml``); it may not exist."""
    return resource_path(VESSELS / f"{name}.yaml")


def vessel_names() -> tuple[str, ...]:
    """Names of the shipped vessel files."""
    return _stems(VESSELS)


def lpv_table_file(name: str) -> Path:
    """The shipped LPV parameter table of ``name`` (``vehicles/usv/lpv/<name>.yaml``); it may not exist."""
    return resource_path(LPV_TABLES / f"{name}.yaml")


def airframe_file(name: str) -> Path:
    """The shipped airframe of ``name`` (``vehicles/quadrotor/airframes/<name>.yaml``); it may not exist."""
    return resource_path(AIRFRAMES / f"{name}.yaml")


def airframe_names() -> tuple[str, ...]:
    """Names of the shipped airframes."""
    return _stems(AIRFRAMES)


def fixedwing_airframe_file(name: str) -> Path:
    """The shipped fixed-wing airframe of ``name`` (``vehicles/fixedwing/airframes/<name>.yaml``); it may not exist."""
    return resource_path(FIXEDWING_AIRFRAMES / f"{name}.yaml")


def fixedwing_airframe_names() -> tuple[str, ...]:
    """Names of the shipped fixed-wing airframes."""
    return _stems(FIXEDWING_AIRFRAMES)


def _named_file(directory: Traversable, name: str, suffixes: tuple[str, ...]) -> Path | None:
    """The shipped file ``name`` (``name`` plus ``.yaml`` when it has none of ``suffixes``), or None."""
    if not name or name.startswith("/") or "\\" in name or ".." in name.split("/"):
        return None  # a name stays inside the shipped directory
    relative = name if name.endswith(suffixes) else f"{name}.yaml"
    ref = _child(directory, relative)
    return resource_path(ref) if ref.is_file() else None


def mission_file(name: str) -> Path | None:
    """The shipped mission ``name`` (e.g. ``thesis/alos-scenario1`` or ``lake-survey.yaml``), or None."""
    return _named_file(MISSIONS, name, MISSION_SUFFIXES)


def config_file(name: str) -> Path | None:
    """The shipped service configuration ``name`` (e.g. ``usv-sitl`` or ``examples/px4.yaml``), or None."""
    return _named_file(CONFIGS, name, _CONFIG_SUFFIXES)


def scenario_file(name: str) -> Path | None:
    """The shipped thesis scenario ``name`` (e.g. ``4.2-scenario1a``), or None."""
    return _named_file(SCENARIOS, name, _CONFIG_SUFFIXES)


def scenario_names() -> tuple[str, ...]:
    """Names of the shipped thesis scenario files."""
    return _stems(SCENARIOS)


def campaign_file(name: str) -> Path | None:
    """The shipped campaign spec ``name`` (e.g. ``usv-rudder-faults``), or None."""
    return _named_file(CAMPAIGNS, name, _CONFIG_SUFFIXES)


def campaign_names() -> tuple[str, ...]:
    """Names of the shipped campaign specs."""
    return _stems(CAMPAIGNS)


def mission_arg(text: str) -> str:
    """A command-line mission: ``text`` when that file exists, else the shipped mission of that name.

    When neither exists ``text`` comes back unchanged, so the loader reports the missing file.
    """
    if os.path.exists(text):
        return text
    found = mission_file(text)
    return text if found is None else str(found)


def config_arg(text: str) -> str:
    """A command-line service configuration, as :func:`mission_arg` finds a mission."""
    if os.path.exists(text):
        return text
    found = config_file(text)
    return text if found is None else str(found)


def shipped_name(path: str | os.PathLike[str]) -> str | None:
    """``config/<name>`` or ``missions/<name>`` when ``path`` is a shipped config or mission, else None."""
    p = Path(path).resolve()
    for label, directory in (("config", CONFIGS), ("missions", MISSIONS)):
        root = Path(str(directory)).resolve()
        if p.is_relative_to(root):
            return f"{label}/{p.relative_to(root).as_posix()}"
    return None
