"""Service configuration files -> :class:`uvpilot.config.ServiceConfig` (the schema is in :mod:`uvpilot.config`).

The vehicle kind named by ``vehicle:`` reads its own part (vessel or airframe, guidance,
control); every kind shares ids, links, loop, logs and failsafes. Any problem raises
:class:`uvpilot.errors.ConfigError` with file, line and field.

One configuration is one vehicle. A daemon may host several (``uvpilot run --config A
--config B``); :func:`check_hostable` refuses a set of them that could not run side by side:
two with one system id (a ground station could not tell them apart), two links listening on
one port or opening one serial device (the second cannot bind), or one state directory (each
would overwrite the other's stored mission).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from uvpilot.config import CONFIG_KEYS, LinkConfig, ServiceConfig
from uvpilot.errors import ConfigError
from uvpilot.loading.files import read_text
from uvpilot.loading.kinds import read_vehicle
from uvpilot.yaml_source import Section, YamlMap, load_yaml

__all__ = ["load_config", "parse_config", "check_hostable"]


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


def _listening(link: LinkConfig) -> str | None:
    """What a link holds that no other link may: its listening port, or its serial device; None for a sender."""
    scheme, sep, rest = link.url.partition(":")
    if sep and scheme in ("udpin", "tcpin"):
        return f"{scheme[:3]} port {rest.rpartition(':')[2]}"  # any host: 0.0.0.0 takes the port from every address
    if sep and scheme in ("udpout", "udp", "tcp"):
        return None
    return f"serial device {link.url.partition(',')[0]}"


def _line(cfg: ServiceConfig, field: str) -> int | None:
    """The line of the dotted ``field`` in the configuration's file (None: not in a file, or not written)."""
    if not Path(cfg.source).is_file():
        return None
    node = load_yaml(read_text(cfg.source, ConfigError), cfg.source, error=ConfigError)
    line = None
    for key in field.split("."):
        if not isinstance(node, YamlMap) or key not in node:
            return line
        line, node = node.key_lines.get(key, line), node[key]
    return line


def check_hostable(configs: Sequence[ServiceConfig]) -> None:
    """Refuse configurations one daemon cannot host together; ConfigError at the later one's field.

    A field taken from the command line (``--autopilot``, ``--gcs``) has no line.
    """
    taken: dict[object, tuple[str, str]] = {}  # what -> (the file holding it, how to say it)

    def claim(what: object, cfg: ServiceConfig, field: str, said: str) -> None:
        if what in taken:
            other, _ = taken[what]
            raise ConfigError(f"{said} is also {other}'s; each vehicle of one daemon needs its own",
                              file=cfg.source, line=_line(cfg, field), field=field)
        taken[what] = (cfg.source, said)

    for cfg in configs:
        claim(("system_id", cfg.system_id), cfg, "system_id", f"system id {cfg.system_id}")
        for name in ("autopilot", "gcs"):
            held = _listening(getattr(cfg, name))
            if held is not None:
                claim(("link", held), cfg, f"{name}.url", held)
        if cfg.state_dir is not None:
            d = str(Path(cfg.state_dir).resolve())
            claim(("state", d), cfg, "state.dir", f"state directory {d}")
