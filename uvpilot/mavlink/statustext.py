"""STATUSTEXT of any length: one message when it fits, numbered chunks when it does not.

MAVLink 2's STATUSTEXT carries 50 bytes of text, a message ``id`` and a ``chunk_seq``
(common.xml): ``id`` 0 means the text is whole in this one message; a longer text goes
out as chunks that share one non-zero ``id`` and count ``chunk_seq`` from 0, and the
first chunk whose text holds a NUL is the last (a text whose length is a multiple of 50
therefore ends with one more, empty, chunk). Ground stations that reassemble
(MAVProxy, QGroundControl) show the whole reason; one that does not shows the chunks in
order, none of them cut.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink2

__all__ = ["TEXT_BYTES", "StatusTextIds", "StatusTextReader", "statustext_messages", "reassemble"]

#: the text field of one STATUSTEXT
TEXT_BYTES = 50


class StatusTextIds:
    """Non-zero ids for chunked texts, 1..65535 in turn (each sender keeps one)."""

    def __init__(self) -> None:
        self._last = 0

    def next(self) -> int:
        self._last = self._last % 65535 + 1
        return self._last


def statustext_messages(severity: int, text: str, ids: StatusTextIds) -> list[mavlink2.MAVLink_statustext_message]:
    """The STATUSTEXT message(s) of ``text``; the text is UTF-8, split on byte boundaries of whole characters."""
    data = text.encode("utf-8")
    if len(data) <= TEXT_BYTES:
        return [mavlink2.MAVLink_statustext_message(severity, data, 0, 0)]
    chunks: list[bytes] = []
    rest = data
    while rest:
        cut = min(TEXT_BYTES, len(rest))
        while cut < len(rest) and cut > 0 and (rest[cut] & 0xC0) == 0x80:
            cut -= 1  # never split a UTF-8 character
        chunks.append(rest[:cut])
        rest = rest[cut:]
    if len(chunks[-1]) == TEXT_BYTES:
        chunks.append(b"")  # the terminating NUL needs a chunk of its own
    if len(chunks) > 256:
        raise ValueError(f"a STATUSTEXT of {len(data)} bytes needs more than 256 chunks")
    msg_id = ids.next()
    return [mavlink2.MAVLink_statustext_message(severity, c, msg_id, i) for i, c in enumerate(chunks)]


def reassemble(messages: list) -> str:
    """The text of a sequence of received STATUSTEXT messages of one id (for tests and logs)."""
    parts = []
    for m in sorted(messages, key=lambda m: m.chunk_seq):
        t = m.text if isinstance(m.text, str) else m.text.decode("utf-8", "replace")
        parts.append(t.split("\x00", 1)[0])
    return "".join(parts)


class StatusTextReader:
    """Whole texts out of received STATUSTEXT messages, chunked ones joined (the receiver's side of the rule above).

    :meth:`feed` returns the text once it is whole: at once for ``id`` 0, at the chunk that holds
    the NUL (or is shorter than 50 bytes) for a chunked one. Chunks of several ids may interleave.
    """

    def __init__(self) -> None:
        self._parts: dict[int, dict[int, str]] = {}

    def feed(self, msg: object) -> str | None:
        raw = getattr(msg, "text")
        data = raw.encode("utf-8", "surrogateescape") if isinstance(raw, str) else bytes(raw)
        whole = b"\x00" in data or len(data) < TEXT_BYTES
        text = data.split(b"\x00", 1)[0].decode("utf-8", "replace")
        msg_id = int(getattr(msg, "id", 0))
        if msg_id == 0:
            return text
        parts = self._parts.setdefault(msg_id, {})
        parts[int(getattr(msg, "chunk_seq", 0))] = text
        if not whole:
            return None
        del self._parts[msg_id]
        return "".join(parts[k] for k in sorted(parts))
