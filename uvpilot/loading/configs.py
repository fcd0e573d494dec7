"""Service configuration files -> :class:`uvpilot.config.ServiceConfig` (the schema is in :mod:`uvpilot.config`).

The vehicle kind named by ``vehicle:`` reads its own part (vessel or airframe, guidance,
control); every kind shares ids, links, loop, logs and failsafes. Any problem raises
:class:`uvpilot.errors.ConfigError` with file, line and field.
"""

from __future__ import annotations

from pathlib import Path

from uvpilot.config import CONFIG_KEYS, ServiceConfig
from uvpilot.errors import ConfigError
from uvpilot.loading.files import read_text
from uvpilot.loading.kinds import read_vehicle
from uvpilot.yaml_source import Section, load_yaml

__all__ = ["load_config", "parse_config"]


def parse_config(text: str, source: str) -> ServiceConfig:
    """Parse a service configuration from text (``source`` names it in errors)."""
    root = Section.root(load_yaml(text, source, error=ConfigError), source=source,
                        error=ConfigError, allowed=CONFIG_KEYS)
    kind = read_vehicle(root)
    base = Path(source).parent if Path(source).is_file() else None
    return kind.read_config(root, source, base)


def load_config(path: str | Path) -> ServiceConfig:
    """Read a service configuration file; raises ConfigError on any problem."""
    return parse_config(read_text(path, ConfigError), str(path))
