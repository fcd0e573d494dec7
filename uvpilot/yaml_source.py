"""YAML with line numbers, and typed reading of it with file:line:field errors.

``load_yaml`` composes a document with ``yaml.CSafeLoader`` (libyaml, which PyYAML's
wheels carry; ``yaml.SafeLoader`` where it is missing) and builds plain values in
which every mapping is a :class:`YamlMap` (a ``dict`` that also knows the 1-based
line of each of its keys) and every sequence a :class:`YamlSeq` (a ``list`` that
knows the line of each item). Syntax errors and duplicate keys raise the caller's
error class (``MissionError`` or ``ConfigError``) with the line.

Two departures from plain ``yaml.safe_load``, both on purpose:

- Numbers in exponent form without a dot or without an exponent sign
  (``1e3``, ``2.5e3``) are read as floats, as YAML 1.2 and every
  engineer expect; PyYAML's YAML 1.1 rules would read them as strings.
- Merge keys (``<<``), non-string keys and explicit tags on collections are
  rejected, so a file means exactly what it shows.

:class:`Section` reads one mapping: it rejects unknown keys when built, and
its readers (``number``, ``integer``, ``choice`` ...) check type and range
and raise with the file, the line of the key and the dotted field path, e.g.
``missions/x.yaml:12: sim.current.speed_mps: expected a number >= 0, got 'fast'``.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Iterator, Sequence
from typing import Any, NoReturn

import yaml

from uvpilot.errors import MissionError

__all__ = ["YamlMap", "YamlSeq", "load_yaml", "PARSERS", "DEFAULT_PARSER", "Section", "Item", "describe", "is_number",
           "MISSING", "bounds_text"]


class _Missing:
    """Sentinel for "no default: the key is required"."""

    def __repr__(self) -> str:
        return "MISSING"


MISSING: Any = _Missing()

_MAP_TAG = "tag:yaml.org,2002:map"
_SEQ_TAG = "tag:yaml.org,2002:seq"
_MERGE_TAG = "tag:yaml.org,2002:merge"
_FLOAT_TAG = "tag:yaml.org,2002:float"


class YamlMap(dict):
    """A mapping from YAML; ``line`` is where it starts, ``key_lines[k]`` where key k is."""

    __slots__ = ("line", "key_lines")

    def __init__(self, line: int) -> None:
        super().__init__()
        self.line = line
        self.key_lines: dict[str, int] = {}


class YamlSeq(list):
    """A sequence from YAML; ``line`` is where it starts, ``item_lines[i]`` where item i is."""

    __slots__ = ("line", "item_lines")

    def __init__(self, line: int) -> None:
        super().__init__()
        self.line = line
        self.item_lines: list[int] = []


def _float_loader(base: type) -> type:
    """``base`` (a safe loader) that also reads ``1e3`` and ``2.5e3`` as floats (YAML 1.2 syntax)."""
    loader = type(f"_Float{base.__name__}", (base,), {})
    loader.add_implicit_resolver(
        _FLOAT_TAG,
        re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
        list("-+0123456789."),
    )
    return loader


#: the parsers load_yaml may use: libyaml's (where PyYAML has it: its wheels do), about 16 times as fast as
#: PyYAML's own on a vessel file, and PyYAML's. They read the shipped and tested files alike; on odd text they
#: may not: of 20,000 mission files with 1-4 random characters changed, 2.2 % were accepted by one and refused
#: by the other (nearly all libyaml accepting a tab inside a line or a ``?`` in a flow sequence, which YAML
#: allows), 0.8 % were refused at another line (each error names one) and 0.01 % read otherwise (an empty
#: scalar as '' instead of null, which the readers then refuse or default).
PARSERS: dict[str, type] = {"python": _float_loader(yaml.SafeLoader)}
if hasattr(yaml, "CSafeLoader"):
    PARSERS["libyaml"] = _float_loader(yaml.CSafeLoader)
#: the parser load_yaml uses unless told
DEFAULT_PARSER = "libyaml" if "libyaml" in PARSERS else "python"


def _line(node: yaml.Node) -> int:
    return node.start_mark.line + 1


def load_yaml(text: str, source: str, *, error: type[MissionError] = MissionError,
              parser: str = DEFAULT_PARSER) -> Any:
    """Parse one YAML document, keeping the line of every key and item.

    Parameters
    ----------
    text:
        The document.
    source:
        File name used in error messages.
    error:
        Exception class raised on any problem (``MissionError`` or a subclass).
    parser:
        A key of :data:`PARSERS`.

    Returns
    -------
    The document's value: ``YamlMap``, ``YamlSeq`` or a scalar.
    """
    loader: Any = None
    libyaml = parser == "libyaml"
    try:
        # PyYAML's reader scans for unprintable characters as soon as it is built; libyaml's parser encodes the
        # text as UTF-8 then (a lone surrogate cannot be encoded)
        loader = PARSERS[parser](text)
        node = loader.get_single_node()
        if node is None:
            raise error("the file is empty; expected a YAML mapping", file=source, line=1)
        return _Builder(loader, source, error).build(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        what = exc.problem or exc.context or "invalid YAML"
        if exc.context and exc.problem:
            what = f"{exc.context}, {exc.problem}"
        raise error(f"YAML syntax error: {what}", file=source, line=line) from None
    except yaml.reader.ReaderError as exc:
        line = None
        if isinstance(exc.position, int):  # libyaml's: an offset into the UTF-8 bytes; PyYAML's: into the text
            before = text.encode("utf-8")[:exc.position].count(b"\n") if libyaml else text.count("\n", 0, exc.position)
            line = before + 1
        raise error(f"YAML syntax error: unacceptable character #x{exc.character:04x}",
                    file=source, line=line) from None
    except UnicodeEncodeError as exc:  # libyaml reads UTF-8: a lone surrogate cannot be one
        raise error(f"YAML syntax error: unacceptable character #x{ord(text[exc.start]):04x}",
                    file=source, line=text.count("\n", 0, exc.start) + 1) from None
    finally:
        if loader is not None:
            loader.dispose()


class _Builder:
    """Turns composed nodes into YamlMap / YamlSeq / scalars; shared nodes are built once."""

    def __init__(self, loader: Any, source: str, error: type[MissionError]) -> None:
        self._loader = loader
        self._source = source
        self._error = error
        self._done: dict[int, Any] = {}
        self._active: set[int] = set()

    def _fail(self, node: yaml.Node, message: str) -> NoReturn:
        raise self._error(message, file=self._source, line=_line(node))

    def build(self, node: yaml.Node) -> Any:
        key = id(node)
        if key in self._done:
            # aliases point at one node: building it once keeps "billion laughs" linear
            return self._done[key]
        if key in self._active:
            self._fail(node, "recursive YAML alias")
        self._active.add(key)
        try:
            if isinstance(node, yaml.MappingNode):
                value: Any = self._mapping(node)
            elif isinstance(node, yaml.SequenceNode):
                value = self._sequence(node)
            else:
                value = self._loader.construct_object(node, deep=True)
        finally:
            self._active.discard(key)
        self._done[key] = value
        return value

    def _mapping(self, node: yaml.MappingNode) -> YamlMap:
        if node.tag != _MAP_TAG:
            self._fail(node, f"unsupported YAML tag {node.tag!r} on a mapping")
        out = YamlMap(_line(node))
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE_TAG:
                self._fail(key_node, "YAML merge keys (<<) are not supported; write the keys out")
            if not isinstance(key_node, yaml.ScalarNode):
                self._fail(key_node, "expected a plain string key, got a collection")
            key = self._loader.construct_object(key_node, deep=True)
            if not isinstance(key, str):
                self._fail(key_node, f"expected a string key, got {describe(key)}")
            if key in out:
                self._fail(key_node, f"duplicate key {key!r} (first at line {out.key_lines[key]})")
            out.key_lines[key] = _line(key_node)
            out[key] = self.build(value_node)
        return out

    def _sequence(self, node: yaml.SequenceNode) -> YamlSeq:
        if node.tag != _SEQ_TAG:
            self._fail(node, f"unsupported YAML tag {node.tag!r} on a sequence")
        out = YamlSeq(_line(node))
        for item in node.value:
            out.item_lines.append(_line(item))
            out.append(self.build(item))
        return out


#: strings longer than this are quoted only in part in an error (a 100 kB value makes a short error)
_LONGEST_QUOTED = 80


def describe(value: Any) -> str:
    """How a YAML value reads in an error message ("got ...")."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean: YAML reads yes/no/on/off as booleans)"
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return f"{value:g}"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        if len(value) > _LONGEST_QUOTED:
            return f"{value[:_LONGEST_QUOTED // 2]!r}... (a string of {len(value)} characters)"
        return repr(value)
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return f"a {type(value).__name__} ({value!s})"


def _bounds_text(gt: float | None, ge: float | None, lt: float | None, le: float | None) -> str:
    parts = []
    if gt is not None:
        parts.append(f"> {gt:g}")
    if ge is not None:
        parts.append(f">= {ge:g}")
    if lt is not None:
        parts.append(f"< {lt:g}")
    if le is not None:
        parts.append(f"<= {le:g}")
    return " and ".join(parts)


#: the bounds as error messages write them (``> 0 and <= 1``), for field descriptions too
bounds_text = _bounds_text


def _in_bounds(v: float, gt: float | None, ge: float | None, lt: float | None, le: float | None) -> bool:
    return ((gt is None or v > gt) and (ge is None or v >= ge)
            and (lt is None or v < lt) and (le is None or v <= le))


def is_number(value: Any) -> bool:
    """True for YAML ints and floats, False for booleans (``yes`` is not a number)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _kind_of(value: Any) -> str:
    if isinstance(value, str):
        return f"text ({len(value)} characters), not YAML keys"
    if isinstance(value, list):
        return "a list"
    return describe(value)


class Item:
    """One value read from YAML with where it came from (for errors about it)."""

    __slots__ = ("value", "line", "path", "source", "error")

    def __init__(self, value: Any, line: int, path: str, source: str, error: type[MissionError]) -> None:
        self.value = value
        self.line = line
        self.path = path
        self.source = source
        self.error = error

    def fail(self, message: str) -> NoReturn:
        raise self.error(message, file=self.source, line=self.line, field=self.path or None)

    def section(self, allowed: Sequence[str]) -> "Section":
        """This value as a mapping with only ``allowed`` keys."""
        if not isinstance(self.value, YamlMap):
            self.fail(f"expected a mapping, got {describe(self.value)}")
        return Section(self.value, path=self.path, line=self.line, source=self.source,
                       error=self.error, allowed=allowed)

    def items(self) -> Iterator["Item"]:
        """The items of this value, which must be a list."""
        if not isinstance(self.value, YamlSeq):
            self.fail(f"expected a list, got {describe(self.value)}")
        for i, (v, ln) in enumerate(zip(self.value, self.value.item_lines)):
            yield Item(v, ln, f"{self.path}[{i}]", self.source, self.error)

    def number(
        self,
        *,
        gt: float | None = None,
        ge: float | None = None,
        lt: float | None = None,
        le: float | None = None,
        allow_inf: bool = False,
        wire: Callable[[float], float] | None = None,
    ) -> float:
        """This value as a float within the bounds; NaN always, inf unless ``allow_inf``, fails.

        ``wire`` rounds the value to what a MAVLink field carries; the bounds
        are checked on the rounded value too, so e.g. a float32 overflow fails.
        """
        v = self.value
        bounds = _bounds_text(gt, ge, lt, le)
        expected = "a number" + (f" {bounds}" if bounds else "") + (" or .inf" if allow_inf else "")
        if not is_number(v):
            self.fail(f"expected {expected}, got {describe(v)}")
        x = float(v)
        if math.isnan(x) or (math.isinf(x) and not (allow_inf and x > 0)):
            self.fail(f"expected {expected if allow_inf else 'a finite ' + expected[2:]}, got {describe(x)}")
        if not _in_bounds(x, gt, ge, lt, le):
            self.fail(f"expected {expected}, got {describe(x)}")
        if wire is not None:
            r = wire(x)
            if not (math.isfinite(r) or (allow_inf and math.isinf(x))) or not _in_bounds(r, gt, ge, lt, le):
                self.fail(f"expected {expected} that survives MAVLink rounding, got {describe(x)} -> {describe(r)}")
            x = r
        return x


class Section:
    """One YAML mapping being read: knows its dotted path, its line and its allowed keys.

    Building it rejects any key not in ``allowed`` at that key's line, naming
    the key and listing the allowed ones. A required key that is missing is
    reported at the mapping's own line.
    """

    def __init__(
        self,
        value: YamlMap,
        *,
        path: str,
        line: int,
        source: str,
        error: type[MissionError],
        allowed: Sequence[str],
    ) -> None:
        self.value = value
        self.path = path
        self.line = line
        self.source = source
        self.error = error
        self.allowed = tuple(allowed)
        for key in value:
            if key not in self.allowed:
                close = difflib.get_close_matches(key, self.allowed, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                self.fail_key(key, f"unknown key {key!r}{hint}; allowed keys: {', '.join(self.allowed)}")

    @classmethod
    def root(cls, value: Any, *, source: str, error: type[MissionError], allowed: Sequence[str]) -> "Section":
        """The top-level mapping of a file."""
        line = getattr(value, "line", 1)
        if not isinstance(value, YamlMap):
            # the kind of value only: a file named by mistake (a path to anything) is not quoted
            raise error(f"expected a mapping of keys at the top level, got {_kind_of(value)}", file=source, line=line)
        return Item(value, line, "", source, error).section(allowed)

    def field(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def has(self, key: str) -> bool:
        return key in self.value

    def line_of(self, key: str) -> int:
        return self.value.key_lines.get(key, self.line)

    def fail(self, message: str) -> NoReturn:
        """An error about this mapping as a whole (at its line)."""
        raise self.error(message, file=self.source, line=self.line, field=self.path or None)

    def fail_key(self, key: str, message: str) -> NoReturn:
        raise self.error(message, file=self.source, line=self.line_of(key), field=self.field(key))

    def item(self, key: str) -> Item:
        """The value under ``key``, which must be present."""
        if key not in self.value:
            where = f"in {self.path}" if self.path else "at the top level"
            self.fail(f"missing required key {key!r} {where}")
        return Item(self.value[key], self.line_of(key), self.field(key), self.source, self.error)

    def optional(self, key: str) -> Item | None:
        """The value under ``key``, or None when the key is absent or null."""
        if key not in self.value or self.value[key] is None:
            return None
        return self.item(key)

    def section(self, key: str, allowed: Sequence[str], *, required: bool = False) -> "Section | None":
        """The mapping under ``key``; None when optional and absent or null."""
        if required:
            return self.item(key).section(allowed)
        it = self.optional(key)
        return None if it is None else it.section(allowed)

    def number(self, key: str, default: Any = MISSING, **bounds: Any) -> float:
        """A number (see :meth:`Item.number`); ``default`` when absent, required when MISSING."""
        if default is not MISSING and key not in self.value:
            return default
        return self.item(key).number(**bounds)

    def integer(self, key: str, default: Any = MISSING, *, ge: int | None = None, le: int | None = None) -> int:
        """An integer within [ge, le]; floats such as 1.0 and booleans are refused."""
        if default is not MISSING and key not in self.value:
            return default
        it = self.item(key)
        bounds = _bounds_text(None, ge, None, le)
        expected = "an integer" + (f" {bounds}" if bounds else "")
        v = it.value
        if not isinstance(v, int) or isinstance(v, bool) or not _in_bounds(v, None, ge, None, le):
            it.fail(f"expected {expected}, got {describe(v)}")
        return int(v)

    def string(self, key: str, default: Any = MISSING) -> str:
        """A non-empty string."""
        if default is not MISSING and key not in self.value:
            return default
        it = self.item(key)
        if not isinstance(it.value, str) or not it.value.strip():
            it.fail(f"expected a non-empty string, got {describe(it.value)}")
        return it.value

    def choice(self, key: str, choices: Sequence[str], default: Any = MISSING) -> str:
        """One of ``choices``; the error lists them."""
        if default is not MISSING and key not in self.value:
            return default
        it = self.item(key)
        if not isinstance(it.value, str) or it.value not in choices:
            it.fail(f"expected one of {', '.join(choices)}; got {describe(it.value)}")
        return it.value

    def boolean(self, key: str, default: Any = MISSING) -> bool:
        if default is not MISSING and key not in self.value:
            return default
        it = self.item(key)
        if not isinstance(it.value, bool):
            it.fail(f"expected true or false, got {describe(it.value)}")
        return it.value

    def build(self, cls: Callable[..., Any], **kwargs: Any) -> Any:
        """``cls(**kwargs)``, with a ValueError from its checks reported at this mapping."""
        try:
            return cls(**kwargs)
        except ValueError as exc:
            self.fail(str(exc))
