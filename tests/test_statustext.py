"""STATUSTEXT longer than 50 bytes: chunks with one id, reassembled whole, over real MAVLink bytes."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.statustext import StatusTextIds, reassemble, statustext_messages


def _wire(msgs: list) -> list:  # noqa: ANN001
    """Pack each message as a MAVLink 2 frame and parse it back, as a ground station receives it."""
    out = mavlink2.MAVLink(None, srcSystem=1, srcComponent=191)
    back = mavlink2.MAVLink(None)
    got = []
    for m in msgs:
        got.extend(back.parse_buffer(m.pack(out)) or [])
    return got


def test_a_short_text_is_one_message_with_id_zero() -> None:
    (m,) = _wire(statustext_messages(mavlink2.MAV_SEVERITY_INFO, "uvpilot: mission started, 4 waypoints",
                                     StatusTextIds()))
    assert (m.id, m.chunk_seq, m.text) == (0, 0, "uvpilot: mission started, 4 waypoints")


def test_a_long_reason_goes_out_whole_in_chunks() -> None:
    reason = ("uvpilot: mission rejected: mission item 0 (command 16, frame 6): latitude 91.0 deg is "
              "outside [-90, 90]")
    ids = StatusTextIds()
    msgs = _wire(statustext_messages(mavlink2.MAV_SEVERITY_ERROR, reason, ids))
    assert len(msgs) == 3                                   # 104 bytes: 50 + 50 + 4
    assert {m.id for m in msgs} == {1} and [m.chunk_seq for m in msgs] == [0, 1, 2]
    assert reassemble(msgs) == reason
    # the next long text gets the next id
    assert {m.id for m in statustext_messages(4, reason, ids)} == {2}


def test_a_text_of_exactly_a_multiple_of_50_bytes_ends_with_an_empty_chunk() -> None:
    msgs = _wire(statustext_messages(mavlink2.MAV_SEVERITY_INFO, "x" * 100, StatusTextIds()))
    assert [len(m.text) for m in msgs] == [50, 50, 0]
    assert reassemble(msgs) == "x" * 100


def test_a_character_is_never_split_between_chunks() -> None:
    text = "a" * 49 + "\u00b0" + "b" * 10       # the degree sign is two bytes, at bytes 49-50
    msgs = statustext_messages(mavlink2.MAV_SEVERITY_INFO, text, StatusTextIds())
    # each chunk is valid UTF-8 on its own (pymavlink itself decodes text as ASCII, so this is checked
    # on the bytes sent rather than on pymavlink's decoding)
    raw = [m._text_raw for m in msgs]
    assert [len(r) for r in raw] == [49, 12]
    assert b"".join(raw).decode("utf-8") == text
    assert [r.decode("utf-8") for r in raw] == ["a" * 49, "\u00b0" + "b" * 10]


def test_ids_wrap_within_1_to_65535() -> None:
    ids = StatusTextIds()
    seen = [ids.next() for _ in range(65536)]
    assert seen[0] == 1 and seen[65534] == 65535 and seen[65535] == 1
    with pytest.raises(ValueError, match="more than 256 chunks"):
        statustext_messages(4, "y" * (50 * 257), ids)


def test_the_reader_joins_interleaved_chunked_texts_and_passes_whole_ones_at_once() -> None:
    from uvpilot.mavlink.statustext import StatusTextReader

    ids = StatusTextIds()
    first = "mission item 1 refused: NAV_TAKEOFF (22) in frame GLOBAL_RELATIVE_ALT_INT (6): UNSUPPORTED"
    second = "y" * 100                                      # ends with the empty chunk
    a = _wire(statustext_messages(mavlink2.MAV_SEVERITY_WARNING, first, ids))
    b = _wire(statustext_messages(mavlink2.MAV_SEVERITY_WARNING, second, ids))
    short = _wire(statustext_messages(mavlink2.MAV_SEVERITY_INFO, "armed", ids))
    reader = StatusTextReader()
    order = [a[0], b[0], short[0], b[1], a[1], b[2]]        # a: 2 chunks, b: 3 (50 + 50 + 0)
    got = [reader.feed(m) for m in order]
    assert got == [None, None, "armed", None, first, second]
