"""MAVLink 2 message signing: key files, signature checks, replay rules, counters.

Pure: no sockets, no clock of its own; the current Unix time comes in as an
argument. :class:`SigningPolicy` is one link's signing state; the transport
calls :meth:`SigningPolicy.check` for every received frame and
:meth:`SigningPolicy.next_timestamp` for every frame it signs.

The rules follow mavlink.io, "Message Signing":

- a signed frame ends in 13 bytes: link id (1), timestamp (6, little endian,
  10 us units since 2015-01-01 00:00 UTC) and signature (6);
- signature = first 48 bits of SHA-256(key + header + payload + CRC + link id
  + timestamp), i.e. of the key and the whole frame up to the signature;
- a stream is (link id, system id, component id); a frame whose timestamp is
  not newer than the last accepted one of its stream is a replay;
- a stream never seen before is accepted only if its timestamp is at most one
  minute behind our own timestamp;
- our own timestamp starts at the wall clock, grows by at least one per frame
  sent, and jumps to the timestamp of a correctly signed frame that is newer.

Deliberate choices (docs/mavlink.md, "Signing"):

- The key file holds exactly 32 raw bytes, and must not be accessible by group
  or others (like ssh's private keys). The key is never logged or printed.
- The stream's last timestamp is updated only after the signature matched, so a
  forged frame with a huge timestamp cannot lock a real peer out.
- Only HEARTBEAT and RADIO_STATUS pass unsigned; a *badly* signed frame is
  rejected whatever its type (a wrong key is not the same as no key).
- A new stream that is older than the window counts as a replay.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import stat
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink2

__all__ = [
    "KEY_LEN",
    "MAVLINK_EPOCH_UNIX_S",
    "NEW_STREAM_WINDOW",
    "TIMESTAMP_MAX",
    "UNSIGNED_ALLOWED",
    "SigningKeyError",
    "SigningCounters",
    "Verdict",
    "SigningPolicy",
    "load_key",
    "mavlink_timestamp",
    "signature_of",
    "split_signature",
]

KEY_LEN = 32
#: 2015-01-01 00:00:00 UTC as a Unix time
MAVLINK_EPOCH_UNIX_S = 1_420_070_400
#: one minute in the 10 us units of the signing timestamp
NEW_STREAM_WINDOW = 60 * 100_000
TIMESTAMP_MAX = (1 << 48) - 1
#: message ids accepted without a signature on a signing link
UNSIGNED_ALLOWED = frozenset({mavlink2.MAVLINK_MSG_ID_HEARTBEAT, mavlink2.MAVLINK_MSG_ID_RADIO_STATUS})

_SIG_LEN = mavlink2.MAVLINK_SIGNATURE_BLOCK_LEN  # 13
_SIGNED = mavlink2.MAVLINK_IFLAG_SIGNED


class SigningKeyError(ValueError):
    """A signing key file that is missing, unreadable, too open or of the wrong size."""


def load_key(path: str | Path) -> bytes:
    """Read a 32-byte signing key from ``path``.

    The file must be a regular file holding exactly 32 raw bytes and must not be
    readable, writable or executable by group or others (``chmod 600``).

    Raises
    ------
    SigningKeyError
        With a message that names the file and the fix, never the key.
    """
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY)
    except FileNotFoundError:
        raise SigningKeyError(f"signing key file {p} does not exist") from None
    except OSError as exc:
        raise SigningKeyError(f"cannot open signing key file {p}: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)  # of the opened file: no race between the check and the read
        if not stat.S_ISREG(st.st_mode):
            raise SigningKeyError(f"signing key file {p} is not a regular file")
        mode = stat.S_IMODE(st.st_mode)
        if mode & 0o077:
            raise SigningKeyError(f"permissions {mode:04o} for signing key file {p} are too open: it must not be "
                                  f"accessible by group or others; run: chmod 600 {p}")
        data = os.read(fd, KEY_LEN + 1)
        size = st.st_size
    finally:
        os.close(fd)
    if len(data) != KEY_LEN:
        hint = ""
        if len(data) > KEY_LEN:
            hint = (" (a hex or text key? convert 64 hex digits with: xxd -r -p KEY.hex > KEY; "
                    "make a new key with: head -c 32 /dev/urandom > KEY)")
        raise SigningKeyError(f"signing key file {p} must hold exactly {KEY_LEN} raw bytes, "
                              f"it holds {size}{hint}")
    return data


def mavlink_timestamp(unix_s: float) -> int:
    """A Unix time as a signing timestamp: 10 us units since 2015-01-01 UTC, clipped to 0..2**48-1."""
    t = int((unix_s - MAVLINK_EPOCH_UNIX_S) * 100_000)
    return min(max(t, 0), TIMESTAMP_MAX)


def signature_of(key: bytes, signed_part: bytes | bytearray) -> bytes:
    """The 6-byte signature: the first 48 bits of SHA-256(key + header + payload + CRC + link id + timestamp).

    ``signed_part`` is the frame without its last 6 bytes (its incompatibility
    flags already carry the signed bit).
    """
    return hashlib.sha256(bytes(key) + bytes(signed_part)).digest()[:6]


def split_signature(frame: bytes | bytearray) -> tuple[int, int, bytes]:
    """(link id, timestamp, signature) of a signed MAVLink 2 frame."""
    tail = bytes(frame[-_SIG_LEN:])
    return tail[0], int.from_bytes(tail[1:7], "little"), tail[7:]


@dataclass
class SigningCounters:
    """What a signing link did with received frames.

    ``rejected_replay`` also counts new streams whose timestamp is more than
    one minute behind ours.
    """

    accepted_signed: int = 0
    rejected_unsigned: int = 0
    rejected_bad_signature: int = 0
    rejected_replay: int = 0
    passed_unsigned: int = 0

    @property
    def rejected(self) -> int:
        return self.rejected_unsigned + self.rejected_bad_signature + self.rejected_replay

    def summary(self) -> str:
        """One line for logs and STATUSTEXT (at most 50 characters for a link name up to 6)."""
        return (f"signed {self.accepted_signed}, rejected unsigned {self.rejected_unsigned} "
                f"badsig {self.rejected_bad_signature} replay {self.rejected_replay}, "
                f"unsigned ok {self.passed_unsigned}")


class Verdict(Enum):
    """The fate of one received frame."""

    ACCEPTED_SIGNED = "accepted_signed"
    PASSED_UNSIGNED = "passed_unsigned"
    REJECTED_UNSIGNED = "rejected_unsigned"
    REJECTED_BAD_SIGNATURE = "rejected_bad_signature"
    REJECTED_REPLAY = "rejected_replay"

    @property
    def accepted(self) -> bool:
        return self in (Verdict.ACCEPTED_SIGNED, Verdict.PASSED_UNSIGNED)


class SigningPolicy:
    """One link's signing state: the key, our timestamp, the streams heard, the counters.

    Parameters
    ----------
    key:
        The 32-byte secret (see :func:`load_key`).
    link_id:
        The link id we put on frames we sign (0..255).
    unsigned_allowed:
        Message ids that pass without a signature.
    """

    def __init__(self, key: bytes, link_id: int = 0, *,
                 unsigned_allowed: frozenset[int] = UNSIGNED_ALLOWED) -> None:
        if len(key) != KEY_LEN:
            raise ValueError(f"a signing key has {KEY_LEN} bytes, got {len(key)}")
        if not 0 <= link_id <= 255:
            raise ValueError(f"link_id must be in 0..255, got {link_id}")
        self._key = bytes(key)
        self.link_id = link_id
        self.unsigned_allowed = unsigned_allowed
        self.counters = SigningCounters()
        self._timestamp = 0
        self._streams: dict[tuple[int, int, int], int] = {}

    def __repr__(self) -> str:  # never show the key
        return f"SigningPolicy(link_id={self.link_id}, streams={len(self._streams)}, {self.counters})"

    @property
    def key(self) -> bytes:
        return self._key

    def reset(self) -> None:
        """Forget the streams heard and the counters (the key and our timestamp stay)."""
        self.counters = SigningCounters()
        self._streams.clear()

    # ------------------------------------------------------------ our timestamp
    def timestamp(self, now_unix_s: float) -> int:
        """Our current timestamp: the larger of the wall clock and the last one used or accepted."""
        return max(self._timestamp, mavlink_timestamp(now_unix_s))

    def next_timestamp(self, now_unix_s: float) -> int:
        """The timestamp for the next frame we sign; strictly greater than the previous one."""
        t = min(max(self._timestamp + 1, mavlink_timestamp(now_unix_s)), TIMESTAMP_MAX)
        self._timestamp = t
        return t

    def stream_timestamp(self, link_id: int, system_id: int, component_id: int) -> int | None:
        """The last accepted timestamp of a stream, or None if never heard."""
        return self._streams.get((link_id, system_id, component_id))

    # ------------------------------------------------------------ receive
    def check(self, frame: bytes | bytearray, now_unix_s: float) -> Verdict:
        """Decide on one received, CRC-valid frame (MAVLink 1 or 2) and count the verdict."""
        verdict = self._judge(frame, now_unix_s)
        name = verdict.value
        setattr(self.counters, name, getattr(self.counters, name) + 1)
        return verdict

    def _judge(self, frame: bytes | bytearray, now_unix_s: float) -> Verdict:
        v2 = frame[0] == mavlink2.PROTOCOL_MARKER_V2
        if not (v2 and frame[2] & _SIGNED):
            msg_id = (frame[7] | frame[8] << 8 | frame[9] << 16) if v2 else frame[5]
            return Verdict.PASSED_UNSIGNED if msg_id in self.unsigned_allowed else Verdict.REJECTED_UNSIGNED
        if len(frame) < mavlink2.HEADER_LEN_V2 + 2 + _SIG_LEN:
            return Verdict.REJECTED_BAD_SIGNATURE
        link_id, ts, sig = split_signature(frame)
        if not hmac.compare_digest(signature_of(self._key, frame[:-6]), sig):
            return Verdict.REJECTED_BAD_SIGNATURE
        stream = (link_id, frame[5], frame[6])
        last = self._streams.get(stream)
        if last is not None:
            if ts <= last:
                return Verdict.REJECTED_REPLAY
        elif ts + NEW_STREAM_WINDOW < self.timestamp(now_unix_s):
            return Verdict.REJECTED_REPLAY
        self._streams[stream] = ts
        self._timestamp = max(self._timestamp, ts)
        return Verdict.ACCEPTED_SIGNED
