"""The line-keeping YAML loader and the Section readers (uvpilot.yaml_source)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.errors import ConfigError, MissionError
from uvpilot.models.signals import to_f32
from uvpilot.yaml_source import DEFAULT_PARSER, PARSERS, Section, YamlMap, YamlSeq, describe, load_yaml

#: every parser load_yaml may use: each must give the same values and report errors at the same lines
BOTH = pytest.mark.parametrize("parser", sorted(PARSERS))

DOC = """\
# a comment
top: 1
block:
  a: 2.5
  b: [x, y]

  list:
    - 1
    - {k: v}
    -
      - 3
flow: {p: 1, q: 2}
"""


def test_libyaml_parses_where_pyyaml_has_it():
    import yaml

    assert DEFAULT_PARSER == ("libyaml" if hasattr(yaml, "CSafeLoader") else "python") and "python" in PARSERS


@BOTH
def test_lines_of_keys_and_items(parser):
    doc = load_yaml(DOC, "d.yaml", parser=parser)
    assert isinstance(doc, YamlMap)
    assert doc.key_lines == {"top": 2, "block": 3, "flow": 12}
    block = doc["block"]
    assert block.key_lines == {"a": 4, "b": 5, "list": 7}
    assert isinstance(block["list"], YamlSeq)
    assert block["list"].item_lines == [8, 9, 11]
    assert block["list"][1].key_lines == {"k": 9}
    assert doc["flow"].key_lines == {"p": 12, "q": 12}
    assert doc == {"top": 1, "block": {"a": 2.5, "b": ["x", "y"], "list": [1, {"k": "v"}, [3]]},
                   "flow": {"p": 1, "q": 2}}


@BOTH
def test_duplicate_key_reports_the_second_line(parser):
    with pytest.raises(MissionError) as ei:
        load_yaml("a: 1\nb:\n  c: 1\n  d: 2\n  c: 3\n", "dup.yaml", parser=parser)
    e = ei.value
    assert (e.file, e.line) == ("dup.yaml", 5)
    assert "duplicate key 'c' (first at line 3)" in e.message


@pytest.mark.parametrize(
    "text, line",
    [
        ("a: 1\nb: [1, 2\nc: 3\n", 3),          # unclosed flow sequence, found at line 3
        ("a: 1\n  b: 2\n", 2),                    # mapping value where none may start
        ("a: 1\nb:\n\t- 1\n", 3),                 # a tab as indentation
        ("a: 'open\n", 2),                        # unterminated quote runs to the end
        ("a: 1\n---\nb: 2\n", 2),                 # two documents
        ("a: 1\nb: !custom 3\n", 2),              # unknown tag
    ],
)
@BOTH
def test_syntax_errors_carry_their_line(text, line, parser):
    with pytest.raises(MissionError) as ei:
        load_yaml(text, "s.yaml", parser=parser)
    assert ei.value.line == line
    assert ei.value.message.startswith("YAML syntax error")


@BOTH
@pytest.mark.parametrize("text, line, code", [
    ("a: 1\nb: x\x07y\n", 2, "#x0007"),
    # after lines of two-byte characters: libyaml counts bytes, the line is still the character's
    ("a: " + "\u00e9" * 30 + "\n# " + "\u00e9" * 40 + "\nb: 1\nc: \x07\n", 4, "#x0007"),
    ("a: 1\nb: x\udc80\n", 2, "#xdc80"),  # a lone surrogate (text not read from UTF-8)
])
def test_an_unacceptable_character_is_reported_with_its_line(text, line, code, parser):
    with pytest.raises(MissionError) as ei:
        load_yaml(text, "c.yaml", parser=parser)
    assert ei.value.line == line and code in ei.value.message and ei.value.message.startswith("YAML syntax error")


def test_error_class_is_the_callers():
    with pytest.raises(ConfigError):
        load_yaml("a: 1\na: 2\n", "c.yaml", error=ConfigError)


@BOTH
@pytest.mark.parametrize("text", ["", "# only a comment\n"])
def test_empty_file(text, parser):
    with pytest.raises(MissionError, match="empty"):
        load_yaml(text, "e.yaml", parser=parser)


@pytest.mark.parametrize(
    "text, value",
    [
        ("1e3", 1000.0), ("2.5e3", 2500.0), ("-1E-2", -0.01), ("1.0e+3", 1000.0),
        ("7", 7), ("0.5", 0.5), (".inf", math.inf), ("'1e3'", "1e3"), ("yes", True), ("~", None),
    ],
)
@BOTH
def test_scalars(text, value, parser):
    got = load_yaml(f"v: {text}\n", "s.yaml", parser=parser)["v"]
    assert got == value and type(got) is type(value)


@BOTH
def test_nan_is_read_as_nan(parser):
    assert math.isnan(load_yaml("v: .nan\n", "s.yaml", parser=parser)["v"])


@pytest.mark.parametrize(
    "text, line, what",
    [
        ("base: &b {x: 1}\nother:\n  <<: *b\n", 3, "merge keys"),
        ("1: a\n", 1, "expected a string key, got 1"),
        ("a: 1\n[x]: 2\n", 2, "plain string key"),
        ("a: !!set {x}\n", 1, "unsupported YAML tag"),
        ("a: &x [1, *x]\n", 1, "recursive YAML alias"),
    ],
)
@BOTH
def test_refused_constructs(text, line, what, parser):
    with pytest.raises(MissionError) as ei:
        load_yaml(text, "r.yaml", parser=parser)
    assert ei.value.line == line and what in ei.value.message


@BOTH
def test_aliases_are_built_once(parser):
    # nine levels of 10 aliases would be 1e9 items if expanded; built once it is instant
    lines = ["l0: &l0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 10):
        lines.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 10) + "]")
    doc = load_yaml("\n".join(lines) + "\n", "b.yaml", parser=parser)
    assert doc["l9"][0] is doc["l8"] and len(doc["l9"]) == 10


# ---------------------------------------------------------------- Section readers

def section(text: str, allowed=("a", "b", "c", "n", "s")) -> Section:
    return Section.root(load_yaml(text, "t.yaml"), source="t.yaml", error=MissionError, allowed=allowed)


def test_unknown_key_names_it_and_lists_the_allowed_ones():
    with pytest.raises(MissionError) as ei:
        section("a: 1\nspeed: 2\n", allowed=("a", "speed_mps", "frame"))
    e = ei.value
    assert (e.line, e.field) == (2, "speed")
    assert e.message == "unknown key 'speed' (did you mean 'speed_mps'?); allowed keys: a, speed_mps, frame"


def test_missing_required_key_is_at_the_parent_line():
    root = section("# header\n\nn:\n  a: 1\n", allowed=("n",))
    n = root.section("n", ("a", "b"), required=True)
    with pytest.raises(MissionError) as ei:
        n.number("b")
    assert (ei.value.line, ei.value.field) == (3, "n")
    assert "missing required key 'b' in n" in ei.value.message
    with pytest.raises(MissionError) as ei:
        root.number("x")
    assert ei.value.line == 3 and "at the top level" in ei.value.message


@pytest.mark.parametrize(
    "value, bounds, message",
    [
        ("'fast'", {"ge": 0}, "expected a number >= 0, got 'fast'"),
        ("yes", {}, "expected a number, got true (a boolean"),
        (".nan", {"gt": 0}, "expected a finite number > 0, got .nan"),
        (".inf", {"gt": 0}, "expected a finite number > 0, got .inf"),
        ("-.inf", {"allow_inf": True}, "expected a number or .inf, got -.inf"),
        (".nan", {"gt": 0, "allow_inf": True}, "expected a number > 0 or .inf, got .nan"),
        ("-1", {"gt": 0}, "expected a number > 0, got -1"),
        ("0.5", {"gt": 0, "le": 0.1}, "expected a number > 0 and <= 0.1, got 0.5"),
        ("[1]", {}, "expected a number, got a list"),
        ("{x: 1}", {}, "expected a number, got a mapping"),
        ("~", {}, "expected a number, got null"),
    ],
)
def test_number_refusals(value, bounds, message):
    root = section(f"a: 0\nn: {value}\n")
    with pytest.raises(MissionError) as ei:
        root.number("n", **bounds)
    assert (ei.value.line, ei.value.field) == (2, "n")
    assert message in ei.value.message


def test_number_accepts_ints_defaults_and_inf_when_allowed():
    root = section("a: 3\nb: .inf\n")
    assert root.number("a", gt=0) == 3.0 and type(root.number("a")) is float
    assert root.number("b", gt=0, allow_inf=True) == math.inf
    assert root.number("c", 0.25) == 0.25


def test_wire_rounding_is_applied_and_checked():
    root = section("a: 1.3\nb: 1.0e39\n")
    assert root.number("a", gt=0, wire=to_f32) == 1.2999999523162842  # float32(1.3)
    with np.errstate(over="ignore"), pytest.raises(MissionError, match="survives MAVLink rounding"):
        root.number("b", gt=0, wire=to_f32)  # float32 overflows above 3.4e38


@pytest.mark.parametrize("value", ["1.0", "true", "'3'", "-1", "300"])
def test_integer_refusals(value):
    with pytest.raises(MissionError, match=r"expected an integer >= 0 and <= 255"):
        section(f"n: {value}\n").integer("n", ge=0, le=255)


def test_choice_lists_the_choices():
    with pytest.raises(MissionError) as ei:
        section("s: lqr\n").choice("s", ("los", "ilos", "alos"))
    assert ei.value.message == "expected one of los, ilos, alos; got 'lqr'"


def test_build_turns_value_error_into_a_located_error():
    root = section("n:\n  a: 1\n", allowed=("n",))
    n = root.section("n", ("a",))

    def bad(**_):
        raise ValueError("lookahead needs 0 < min_m <= max_m")

    with pytest.raises(MissionError) as ei:
        n.build(bad)
    assert (ei.value.line, ei.value.field, ei.value.message) == (1, "n", "lookahead needs 0 < min_m <= max_m")


def test_null_optional_section_is_absent():
    root = section("a: ~\nb: {}\n")
    assert root.section("a", ("x",)) is None
    assert root.section("b", ("x",)).value == {}
    assert root.section("c", ("x",)) is None


@pytest.mark.parametrize(
    "value, text",
    [(None, "null"), (True, "true (a boolean: YAML reads yes/no/on/off as booleans)"),
     (1.5, "1.5"), (float("nan"), ".nan"), ("x", "'x'"), ([], "a list"), ({}, "a mapping")],
)
def test_describe(value, text):
    assert describe(value) == text
