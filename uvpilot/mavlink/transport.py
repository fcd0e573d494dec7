"""MAVLink 2 endpoints over UDP, TCP and serial lines, for asyncio.

``await open_endpoint(url, source_system=..., source_component=...)`` returns a
:class:`MavlinkEndpoint`. URLs follow pymavlink's spelling:

=========================  ===================================================
``udpin:HOST:PORT``        bind; replies go to every peer that has sent us a
                           valid MAVLink packet (see Notes)
``udpout:HOST:PORT``       send to HOST:PORT, receive its replies on the same
``udp:HOST:PORT``          socket (same as udpout here; see Notes)
``tcp:HOST:PORT``          client; reconnects with back-off if the peer goes away
``tcpin:HOST:PORT``        server; any number of clients, replies go to all
``/dev/<tty>[,BAUD]``     serial line (default 115200 baud), raw 8N1
=========================  ===================================================

Each endpoint packs with its own ``pymavlink`` MAVLink instance (MAVLink 2, the
endpoint's system/component id and sequence numbers) and decodes with a second
one that never checks signatures itself. The v20 dialect module packs MAVLink 2
by itself (its ``WIRE_PROTOCOL_VERSION`` is "2.0"); no environment variable or
global switch is touched.

A listening URL without a host (``udpin::14550``) binds 127.0.0.1, never all
interfaces; another address must be written out.

Signing: give ``open_endpoint(..., signing=SigningPolicy(key, link_id))``. Every
packet sent with :meth:`MavlinkEndpoint.send` is then signed (pymavlink appends
the signature; the timestamp comes from the policy, so it never goes
backwards), and every received frame must pass :meth:`SigningPolicy.check`:
unsigned (except HEARTBEAT and RADIO_STATUS), badly signed and replayed frames
are dropped and counted in ``endpoint.signing.counters``. ``send_raw`` forwards
bytes as they are.

Received bytes go through :class:`FrameParser`, which never raises: garbage,
bad CRCs, bad lengths, unknown message ids and truncated frames are counted in
:class:`EndpointStats` and dropped, and the parser resynchronises on the next
start-of-frame byte, so a valid packet right after a corrupt one still arrives.

Notes
-----
pymavlink's own ``mavlink_connection("udp:...")`` binds (it is ``udpin`` unless
told otherwise); here ``udp:`` sends, as the uvpilot configuration documents.

A ``udpin`` endpoint learns its peers from what it receives. An address becomes a
peer only with a datagram that holds at least one valid (CRC-checked, known) packet,
so noise does not subscribe its sender. At most :data:`UDP_MAX_PEERS` are kept;
when the table is full a new address replaces the peer heard from least recently
only if that one has been silent for :data:`UDP_PEER_TIMEOUT_S`, otherwise the new
address is refused (``refused_peers``; its packets are still received). So one
packet from another host can neither take the replies away from the ground station
(unlike pymavlink's udpin, which answers the last sender) nor grow the fan-out of
every send without bound.
"""

from __future__ import annotations

import abc
import asyncio
import collections
import errno
import importlib
import logging
import os
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import TracebackType

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.errors import LinkError
from uvpilot.mavlink.signing import SigningPolicy, Verdict
from uvpilot.mavlink.tlog import TlogWriter

__all__ = [
    "DIALECTS",
    "dialect_module",
    "DEFAULT_QUEUE_SIZE",
    "DEFAULT_BAUD",
    "UDP_MAX_PEERS",
    "UDP_PEER_TIMEOUT_S",
    "EndpointUrl",
    "EndpointStats",
    "FrameParser",
    "MavlinkEndpoint",
    "parse_url",
    "open_endpoint",
]

log = logging.getLogger(__name__)

#: the dialects a link may be decoded in, by name: their pymavlink modules (imported when a link needs one:
#: ardupilotmega's takes longer to import than the rest of a daemon's links, and only ArduPilot links use it)
DIALECTS = {"common": "pymavlink.dialects.v20.common", "ardupilotmega": "pymavlink.dialects.v20.ardupilotmega"}


def dialect_module(name: str):  # type: ignore[no-untyped-def]
    """The pymavlink module of dialect ``name`` (ValueError for another name)."""
    try:
        module = DIALECTS[name]
    except KeyError:
        raise ValueError(f"unknown MAVLink dialect {name!r}; expected one of {', '.join(DIALECTS)}") from None
    return importlib.import_module(module)


DEFAULT_QUEUE_SIZE = 10_000
DEFAULT_BAUD = 115_200
#: udpin: peers a reply is sent to, at most
UDP_MAX_PEERS = 8
#: udpin: a peer silent this long may be replaced by a new one when the table is full
UDP_PEER_TIMEOUT_S = 10.0
#: bytes queued for a slow TCP/serial peer beyond which new packets are dropped
_MAX_WRITE_BUFFER = 256 * 1024

_V1 = mavlink2.PROTOCOL_MARKER_V1
_V2 = mavlink2.PROTOCOL_MARKER_V2
_SIGNED = mavlink2.MAVLINK_IFLAG_SIGNED
_SIG_LEN = mavlink2.MAVLINK_SIGNATURE_BLOCK_LEN
_DECODE_ERRORS = (mavlink2.MAVError, struct.error, ValueError, TypeError, IndexError, UnicodeDecodeError)


# ----------------------------------------------------------------- addresses
@dataclass(frozen=True)
class EndpointUrl:
    """A parsed endpoint URL; ``kind`` is udpin, udpout, tcp, tcpin or serial."""

    kind: str
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = DEFAULT_BAUD


def parse_url(url: str) -> EndpointUrl:
    """Parse a pymavlink-style endpoint URL (table in the module docstring).

    Raises
    ------
    ValueError
        If the URL has an unknown scheme, a missing host/port or a bad port/baud.
    """
    if url.startswith("/dev/") or url.startswith("serial:"):
        dev = url[len("serial:"):] if url.startswith("serial:") else url
        path, _, baud_s = dev.partition(",")
        if not path:
            raise ValueError(f"serial URL {url!r} has no device path")
        baud = DEFAULT_BAUD
        if baud_s:
            if not baud_s.isdigit() or int(baud_s) <= 0:
                raise ValueError(f"serial URL {url!r}: baud must be a positive integer, got {baud_s!r}")
            baud = int(baud_s)
        return EndpointUrl("serial", device=path, baud=baud)
    scheme, sep, rest = url.partition(":")
    kinds = {"udpin": "udpin", "udpout": "udpout", "udp": "udpout", "tcp": "tcp", "tcpin": "tcpin"}
    if not sep or scheme not in kinds:
        raise ValueError(f"endpoint URL {url!r}: expected udpin:, udpout:, udp:, tcp:, tcpin:HOST:PORT "
                         "or /dev/<tty>[,BAUD]")
    host, sep, port_s = rest.rpartition(":")
    if not sep or not port_s.isdigit() or not 0 <= int(port_s) <= 65535:
        raise ValueError(f"endpoint URL {url!r}: expected HOST:PORT with a port in 0..65535")
    kind = kinds[scheme]
    if not host:
        if kind in ("udpout", "tcp"):
            raise ValueError(f"endpoint URL {url!r}: a {scheme} endpoint needs the peer's host")
        host = "127.0.0.1"  # loopback unless the configuration names another address
    return EndpointUrl(kind, host=host, port=int(port_s))


# ----------------------------------------------------------------- counters
@dataclass
class EndpointStats:
    """Packet counters of one endpoint.

    ``rx_bad`` counts rejected input: each run of bytes between valid packets
    that did not parse (garbage, bad CRC or length, bad flags, truncated frame
    at the end of a datagram) counts once, and each well-framed packet with a
    message id unknown to the common dialect counts once (also in
    ``rx_unknown``). ``rx_overflow`` counts packets dropped from a full
    receive queue (the oldest go first). ``tx_dropped`` counts packets not sent
    because there was no peer yet or the peer could not keep up.
    """

    rx_packets: int = 0
    rx_bad: int = 0
    rx_unknown: int = 0
    rx_overflow: int = 0
    tx_packets: int = 0
    tx_dropped: int = 0


# ----------------------------------------------------------------- framing
class FrameParser:
    """Splits a byte stream into MAVLink 1/2 frames and decodes them; never raises.

    Frames are decoded by the endpoint's MAVLink instance (so CRC_EXTRA is
    checked there); with a ``signing`` policy each CRC-valid frame of a known
    message must then pass :meth:`SigningPolicy.check` (``clock_unix_s`` gives
    the time it needs), and a rejected one is dropped whole, counted by the
    policy and not in ``rx_bad``. A candidate frame that fails is
    skipped by one byte only and the search for a start-of-frame byte resumes,
    so the packets that a corrupt length field would have swallowed are still
    found. A frame with an unknown message id cannot be CRC-checked; it is
    taken as a real frame (and skipped whole) only if the next byte is a
    start-of-frame byte or the data ends there, otherwise it is treated as
    garbage; so is one that has a valid known frame starting inside it.
    """

    def __init__(self, mav: mavlink2.MAVLink, stats: EndpointStats, signing: SigningPolicy | None = None,
                 clock_unix_s: Callable[[], float] = time.time) -> None:
        if signing is not None and mav.signing.secret_key is not None:
            raise ValueError("the decoding MAVLink instance must not check signatures itself")
        self._mav = mav
        self._stats = stats
        self._signing = signing
        self._clock_unix_s = clock_unix_s
        self._buf = bytearray()
        self._in_bad = False

    @property
    def pending_bytes(self) -> int:
        return len(self._buf)

    def _bad(self) -> None:
        # one count per contiguous run of rejected bytes
        if not self._in_bad:
            self._stats.rx_bad += 1
            self._in_bad = True

    def _decode(self, frame: bytearray) -> mavlink2.MAVLink_message | None:
        try:
            return self._mav.decode(frame)
        except _DECODE_ERRORS:
            return None

    def _hides_frame(self, buf: bytearray, end: int) -> bool:
        """True if a known, CRC-valid frame starts inside ``buf[1:end]``."""
        i = 1
        while True:
            j = _find_magic(buf, i)
            if j < 0 or j >= end:
                return False
            if buf[j] == _V2:
                total = (mavlink2.HEADER_LEN_V2 + 2 + buf[j + 1] + (_SIG_LEN if buf[j + 2] & _SIGNED else 0)
                         if j + 2 < len(buf) else len(buf) + 1)
            else:
                total = mavlink2.HEADER_LEN_V1 + 2 + buf[j + 1] if j + 1 < len(buf) else len(buf) + 1
            if j + total <= len(buf):
                msg = self._decode(bytearray(buf[j:j + total]))
                if msg is not None and not isinstance(msg, mavlink2.MAVLink_unknown):
                    return True
            i = j + 1

    def feed(self, data: bytes) -> list[mavlink2.MAVLink_message]:
        """Add stream bytes; returns the messages completed by them."""
        buf = self._buf
        buf += data
        out: list[mavlink2.MAVLink_message] = []
        while buf:
            start = _find_magic(buf)
            if start < 0:
                self._bad()
                buf.clear()
                break
            if start > 0:
                self._bad()
                del buf[:start]
            if buf[0] == _V2:
                if len(buf) < 3:
                    break
                if buf[2] & ~_SIGNED:
                    self._bad()  # an incompatibility flag we do not know: not a frame we can read
                    del buf[:1]
                    continue
                total = mavlink2.HEADER_LEN_V2 + 2 + buf[1] + (_SIG_LEN if buf[2] & _SIGNED else 0)
            else:
                if len(buf) < 2:
                    break
                total = mavlink2.HEADER_LEN_V1 + 2 + buf[1]
            if len(buf) < total:
                break
            msg = self._decode(bytearray(buf[:total]))
            if msg is None:
                self._bad()
                del buf[:1]
                continue
            if isinstance(msg, mavlink2.MAVLink_unknown):
                at_boundary = total == len(buf) or buf[total] in (_V1, _V2)
                if at_boundary and not self._hides_frame(buf, total):
                    self._stats.rx_bad += 1
                    self._stats.rx_unknown += 1
                    self._in_bad = False
                    del buf[:total]
                else:
                    self._bad()
                    del buf[:1]
                continue
            frame = bytes(buf[:total])
            del buf[:total]
            self._in_bad = False
            if self._signing is not None:
                verdict = self._signing.check(frame, self._clock_unix_s())
                if not verdict.accepted:
                    continue
                msg._signed = verdict is Verdict.ACCEPTED_SIGNED  # what pymavlink's get_signed() reports
            out.append(msg)
        return out

    def feed_datagram(self, data: bytes) -> list[mavlink2.MAVLink_message]:
        """Parse one datagram on its own: a frame cut short at its end is dropped and counted."""
        self.reset()
        out = self.feed(data)
        if self._buf:
            self._bad()
        self.reset()
        return out

    def reset(self) -> None:
        """Forget partial input (a new connection or datagram)."""
        self._buf.clear()
        self._in_bad = False


def _find_magic(buf: bytearray, start: int = 0) -> int:
    a = buf.find(_V2, start)
    b = buf.find(_V1, start)
    if a < 0:
        return b
    if b < 0:
        return a
    return min(a, b)


# ----------------------------------------------------------------- endpoint
class MavlinkEndpoint(abc.ABC):
    """One MAVLink link: receive queue, packing, counters and an optional tlog.

    Use :func:`open_endpoint`; the subclasses are private. ``recv`` and the
    async iterator yield decoded messages; ``send`` packs and transmits without
    blocking. After :meth:`close`, ``recv`` raises :class:`LinkError` once the
    queue is empty and the iterator stops.
    """

    def __init__(self, name: str, source_system: int, source_component: int, *,
                 tlog: TlogWriter | None = None, queue_size: int = DEFAULT_QUEUE_SIZE,
                 clock_usec: Callable[[], int] | None = None, signing: SigningPolicy | None = None,
                 dialect: str = "common") -> None:
        if queue_size < 1:
            raise ValueError(f"queue_size must be >= 1, got {queue_size}")
        self.name = name
        self.stats = EndpointStats()
        self._mav = mavlink2.MAVLink(None, source_system, source_component)
        self._mav.robust_parsing = True
        # decodes (never holds the key), in the link's dialect: ArduPilot's messages need ardupilotmega
        self._rx_mav = dialect_module(dialect).MAVLink(None, source_system, source_component)
        self._rx_mav.robust_parsing = True
        self._signing = signing
        if signing is not None:
            self._mav.signing.secret_key = signing.key
            self._mav.signing.link_id = signing.link_id
            self._mav.signing.sign_outgoing = True
        self._tlog = tlog
        self._clock_usec = clock_usec or (lambda: time.time_ns() // 1000)
        self._rx: collections.deque[mavlink2.MAVLink_message] = collections.deque()
        self._queue_size = queue_size
        self._rx_event = asyncio.Event()
        self._closed = False
        self._tasks: set[asyncio.Task[None]] = set()
        self.last_src_system: int | None = None
        self.last_src_component: int | None = None

    # ------------------------------------------------------------ public
    @property
    def mav(self) -> mavlink2.MAVLink:
        """This endpoint's packing MAVLink instance (sequence numbers, ids, outgoing signing)."""
        return self._mav

    @property
    def signing(self) -> SigningPolicy | None:
        """The link's signing policy and its counters; None on an unsigned link."""
        return self._signing

    @property
    def source_system(self) -> int:
        return int(self._mav.srcSystem)

    @property
    def source_component(self) -> int:
        return int(self._mav.srcComponent)

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def local_address(self) -> tuple[str, int] | None:
        """The bound (host, port) of a socket endpoint; None for serial."""
        return None

    @property
    def connected(self) -> bool:
        """True when there is somebody to send to."""
        return False

    async def recv(self, timeout_s: float | None = None) -> mavlink2.MAVLink_message | None:
        """The next received message, or None after ``timeout_s`` (None: wait as long as it takes).

        Raises
        ------
        LinkError
            If the endpoint is closed and nothing is left in the queue.
        """
        loop = asyncio.get_running_loop()
        deadline = None if timeout_s is None else loop.time() + timeout_s
        while not self._rx:
            if self._closed:
                raise LinkError(f"MAVLink endpoint {self.name or '?'} is closed")
            self._rx_event.clear()
            if deadline is None:
                await self._rx_event.wait()
                continue
            remaining = deadline - loop.time()
            if remaining <= 0:
                return None
            try:
                # not asyncio.wait_for: in CPython 3.11 it swallows a cancel that comes as the wait ends
                async with asyncio.timeout(remaining):
                    await self._rx_event.wait()
            except TimeoutError:
                if not self._rx:
                    return None
        return self._rx.popleft()

    def __aiter__(self) -> "MavlinkEndpoint":
        return self

    async def __anext__(self) -> mavlink2.MAVLink_message:
        try:
            msg = await self.recv()
        except LinkError:
            raise StopAsyncIteration from None
        assert msg is not None
        return msg

    def send(self, msg: mavlink2.MAVLink_message) -> None:
        """Pack ``msg`` (our ids, next sequence number) and transmit it; never blocks.

        Dropped and counted in ``stats.tx_dropped`` when there is no peer yet.

        Raises
        ------
        ValueError
            If a field does not fit its wire type (a programming error).
        """
        if self._closed or not self.connected:
            self.stats.tx_dropped += 1
            return
        if self._signing is not None:
            # pymavlink signs with this timestamp; ours never goes backwards
            self._mav.signing.timestamp = self._signing.next_timestamp(self._clock_usec() / 1e6)
        try:
            data = msg.pack(self._mav)
        except struct.error as exc:
            raise ValueError(f"cannot pack {msg.get_type()}: {exc}") from exc
        self._mav.seq = (self._mav.seq + 1) % 256
        self._mav.total_packets_sent += 1
        self._mav.total_bytes_sent += len(data)
        self._emit(data)

    def send_raw(self, data: bytes) -> None:
        """Transmit already-packed packet bytes as they are (e.g. when forwarding)."""
        if self._closed or not self.connected:
            self.stats.tx_dropped += 1
            return
        self._emit(bytes(data))

    def _emit(self, data: bytes) -> None:
        if self._transmit(data):
            self.stats.tx_packets += 1
            if self._tlog is not None and not self._tlog.closed:
                self._tlog.write(data, self._clock_usec())
        else:
            self.stats.tx_dropped += 1

    def close(self) -> None:
        """Close sockets/devices and cancel internal tasks; idempotent, does not block."""
        if self._closed:
            return
        self._closed = True
        self._close_transport()
        for task in self._tasks:
            task.cancel()
        self._rx_event.set()  # wake receivers so they see the closed state

    async def aclose(self) -> None:
        """Close and wait until the internal tasks have finished."""
        self.close()
        tasks = list(self._tasks)
        if tasks:
            await asyncio.gather(*tasks, return_exceptions=True)
        await asyncio.sleep(0)  # let transports run their connection_lost callbacks

    async def __aenter__(self) -> "MavlinkEndpoint":
        return self

    async def __aexit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                        tb: TracebackType | None) -> None:
        await self.aclose()

    # ------------------------------------------------------------ for subclasses
    @abc.abstractmethod
    def _transmit(self, data: bytes) -> bool:
        """Hand ``data`` to the transport; False when it could not be sent (no peer, closed)."""

    @abc.abstractmethod
    def _close_transport(self) -> None:
        """Release the socket or device."""

    def _spawn(self, coro: object, name: str) -> None:
        task = asyncio.get_running_loop().create_task(coro, name=f"mavlink-{self.name}-{name}")  # type: ignore[arg-type]
        self._tasks.add(task)
        task.add_done_callback(self._task_done)

    def _task_done(self, task: asyncio.Task[None]) -> None:
        self._tasks.discard(task)
        if not task.cancelled() and task.exception() is not None:
            log.error("endpoint %s: task %s failed", self.name, task.get_name(), exc_info=task.exception())

    def _new_parser(self) -> FrameParser:
        return FrameParser(self._rx_mav, self.stats, self._signing, lambda: self._clock_usec() / 1e6)

    def _deliver(self, msgs: list[mavlink2.MAVLink_message]) -> None:
        if self._closed:
            return
        for msg in msgs:
            self.stats.rx_packets += 1
            self.last_src_system = msg.get_srcSystem()
            self.last_src_component = msg.get_srcComponent()
            if self._tlog is not None and not self._tlog.closed:
                self._tlog.write(bytes(msg.get_msgbuf()), self._clock_usec())
            if len(self._rx) >= self._queue_size:
                self._rx.popleft()
                self.stats.rx_overflow += 1
            self._rx.append(msg)
        if msgs:
            self._rx_event.set()


# ----------------------------------------------------------------- UDP
class _UdpProtocol(asyncio.DatagramProtocol):
    def __init__(self, endpoint: "_UdpEndpoint") -> None:
        self._endpoint = endpoint

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        self._endpoint._on_datagram(data, addr)

    def error_received(self, exc: Exception) -> None:
        # ICMP port unreachable on a udpout socket: the peer is not up yet; keep going
        log.debug("endpoint %s: %r", self._endpoint.name, exc)


class _UdpEndpoint(MavlinkEndpoint):
    def __init__(self, name: str, source_system: int, source_component: int, *, server: bool,
                 **kw: object) -> None:
        super().__init__(name, source_system, source_component, **kw)  # type: ignore[arg-type]
        self._server = server
        self._transport: asyncio.DatagramTransport | None = None
        self._parser = self._new_parser()
        self.peers: dict[tuple[str, int], float] = {}
        """udpin: address -> loop time it last sent a valid packet."""
        self.max_peers = UDP_MAX_PEERS
        self.peer_timeout_s = UDP_PEER_TIMEOUT_S
        self.refused_peers = 0
        """udpin: datagrams with valid packets from an address not taken as a peer (table full)."""

    async def _open(self, host: str, port: int) -> None:
        loop = asyncio.get_running_loop()
        try:
            if self._server:
                transport, _ = await loop.create_datagram_endpoint(
                    lambda: _UdpProtocol(self), local_addr=(host, port))
            else:
                transport, _ = await loop.create_datagram_endpoint(
                    lambda: _UdpProtocol(self), remote_addr=(host, port))
        except OSError as exc:
            raise LinkError(f"cannot open UDP {'bind' if self._server else 'peer'} {host}:{port}: {exc}") from exc
        self._transport = transport

    @property
    def local_address(self) -> tuple[str, int] | None:
        if self._transport is None:
            return None
        return self._transport.get_extra_info("sockname")[:2]

    @property
    def connected(self) -> bool:
        return self._transport is not None and (not self._server or bool(self.peers))

    def _on_datagram(self, data: bytes, addr: tuple[str, int]) -> None:
        msgs = self._parser.feed_datagram(data)
        if self._server and msgs:
            self._note_peer(addr[:2], asyncio.get_running_loop().time())
        self._deliver(msgs)

    def _note_peer(self, addr: tuple[str, int], now: float) -> None:
        """Refresh a known peer; admit a new one if there is room or a stale peer to replace."""
        if addr in self.peers or len(self.peers) < self.max_peers:
            self.peers[addr] = now
            return
        oldest = min(self.peers, key=self.peers.__getitem__)
        if now - self.peers[oldest] >= self.peer_timeout_s:
            del self.peers[oldest]
            self.peers[addr] = now
        else:
            self.refused_peers += 1  # never evict a live ground station for a newcomer

    def _transmit(self, data: bytes) -> bool:
        t = self._transport
        if t is None or t.is_closing():
            return False
        if self._server:
            for addr in self.peers:
                t.sendto(data, addr)
        else:
            t.sendto(data)
        return True

    def _close_transport(self) -> None:
        if self._transport is not None:
            self._transport.close()


# ----------------------------------------------------------------- TCP
async def _read_stream(endpoint: MavlinkEndpoint, reader: asyncio.StreamReader) -> None:
    """Feed a stream into a fresh parser until EOF or a connection error."""
    parser = endpoint._new_parser()
    try:
        while True:
            data = await reader.read(65536)
            if not data:
                return
            endpoint._deliver(parser.feed(data))
    except (ConnectionError, OSError) as exc:
        log.info("endpoint %s: connection lost: %r", endpoint.name, exc)


def _write_stream(writer: asyncio.StreamWriter, data: bytes) -> bool:
    if writer.is_closing() or writer.transport.get_write_buffer_size() > _MAX_WRITE_BUFFER:
        return False
    writer.write(data)
    return True


class _TcpClientEndpoint(MavlinkEndpoint):
    def __init__(self, name: str, source_system: int, source_component: int, *,
                 reconnect_min_s: float, reconnect_max_s: float, **kw: object) -> None:
        super().__init__(name, source_system, source_component, **kw)  # type: ignore[arg-type]
        self._writer: asyncio.StreamWriter | None = None
        self._reconnect_min_s = reconnect_min_s
        self._reconnect_max_s = reconnect_max_s
        self._host = ""
        self._port = 0
        self.reconnects = 0

    async def _open(self, host: str, port: int, connect_timeout_s: float) -> None:
        self._host, self._port = host, port
        try:
            async with asyncio.timeout(connect_timeout_s):
                reader, writer = await asyncio.open_connection(host, port)
        except (OSError, TimeoutError) as exc:
            raise LinkError(f"cannot connect to tcp:{host}:{port}: {exc!r}") from exc
        self._writer = writer
        self._spawn(self._run(reader, writer), "tcp")

    @property
    def local_address(self) -> tuple[str, int] | None:
        if self._writer is None:
            return None
        return self._writer.get_extra_info("sockname")[:2]

    @property
    def connected(self) -> bool:
        return self._writer is not None and not self._writer.is_closing()

    async def _run(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        delay = self._reconnect_min_s
        while True:
            self._writer = writer
            await _read_stream(self, reader)
            self._writer = None
            writer.close()
            log.warning("endpoint %s: tcp:%s:%d went away; reconnecting", self.name, self._host, self._port)
            while True:
                await asyncio.sleep(delay)
                try:
                    reader, writer = await asyncio.open_connection(self._host, self._port)
                except OSError:
                    delay = min(2.0 * delay, self._reconnect_max_s)  # exponential back-off
                    continue
                delay = self._reconnect_min_s
                self.reconnects += 1
                break

    def _transmit(self, data: bytes) -> bool:
        return self._writer is not None and _write_stream(self._writer, data)

    def _close_transport(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None


class _TcpServerEndpoint(MavlinkEndpoint):
    def __init__(self, name: str, source_system: int, source_component: int, **kw: object) -> None:
        super().__init__(name, source_system, source_component, **kw)  # type: ignore[arg-type]
        self._server: asyncio.base_events.Server | None = None
        self._clients: dict[asyncio.StreamWriter, asyncio.Task[None]] = {}

    async def _open(self, host: str, port: int) -> None:
        try:
            self._server = await asyncio.start_server(self._on_client, host, port)
        except OSError as exc:
            raise LinkError(f"cannot listen on tcpin:{host}:{port}: {exc}") from exc

    @property
    def local_address(self) -> tuple[str, int] | None:
        if self._server is None or not self._server.sockets:
            return None
        return self._server.sockets[0].getsockname()[:2]

    @property
    def clients(self) -> int:
        return len(self._clients)

    @property
    def connected(self) -> bool:
        return bool(self._clients)

    async def _on_client(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        task = asyncio.current_task()
        assert task is not None
        if self._closed:
            writer.close()
            return
        self._clients[writer] = task
        try:
            await _read_stream(self, reader)
        finally:
            self._clients.pop(writer, None)
            writer.close()

    def _transmit(self, data: bytes) -> bool:
        sent = False
        for writer in list(self._clients):
            sent = _write_stream(writer, data) or sent
        return sent

    def _close_transport(self) -> None:
        if self._server is not None:
            self._server.close()
        for writer, task in list(self._clients.items()):
            writer.close()
            task.cancel()
            self._tasks.add(task)  # so aclose() waits for it
        self._clients.clear()


# ----------------------------------------------------------------- serial
def _configure_tty(fd: int, baud: int) -> None:
    """Raw 8N1 at ``baud``, no flow control, no echo or line editing (cfmakeraw)."""
    import termios

    speed = getattr(termios, f"B{baud}", None)
    if speed is None:
        raise ValueError(f"unsupported baud rate {baud}")
    iflag, oflag, cflag, lflag, _, _, cc = termios.tcgetattr(fd)
    iflag &= ~(termios.IGNBRK | termios.BRKINT | termios.PARMRK | termios.ISTRIP | termios.INLCR
               | termios.IGNCR | termios.ICRNL | termios.IXON | termios.IXOFF | termios.IXANY)
    oflag &= ~termios.OPOST
    lflag &= ~(termios.ECHO | termios.ECHONL | termios.ICANON | termios.ISIG | termios.IEXTEN)
    cflag &= ~(termios.CSIZE | termios.PARENB | termios.CSTOPB | getattr(termios, "CRTSCTS", 0))
    cflag |= termios.CS8 | termios.CREAD | termios.CLOCAL
    cc[termios.VMIN] = 1
    cc[termios.VTIME] = 0
    termios.tcsetattr(fd, termios.TCSANOW, [iflag, oflag, cflag, lflag, speed, speed, cc])


class _SerialEndpoint(MavlinkEndpoint):
    def __init__(self, name: str, source_system: int, source_component: int, *,
                 reconnect_min_s: float, reconnect_max_s: float, **kw: object) -> None:
        super().__init__(name, source_system, source_component, **kw)  # type: ignore[arg-type]
        self._device = ""
        self._baud = DEFAULT_BAUD
        self._fd: int | None = None
        self._out = bytearray()
        self._parser = self._new_parser()
        self._reconnect_min_s = reconnect_min_s
        self._reconnect_max_s = reconnect_max_s
        self.reconnects = 0

    def _open_fd(self) -> None:
        fd = os.open(self._device, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        try:
            _configure_tty(fd, self._baud)
        except (OSError, ValueError):
            os.close(fd)
            raise
        self._fd = fd
        self._out.clear()
        self._parser.reset()
        asyncio.get_running_loop().add_reader(fd, self._on_readable)

    async def _open(self, device: str, baud: int) -> None:
        self._device, self._baud = device, baud
        try:
            self._open_fd()
        except OSError as exc:
            raise LinkError(f"cannot open serial device {device}: {exc}") from exc

    @property
    def connected(self) -> bool:
        return self._fd is not None

    def _on_readable(self) -> None:
        assert self._fd is not None
        try:
            data = os.read(self._fd, 4096)
        except BlockingIOError:
            return
        except OSError as exc:
            self._lost(exc)
            return
        if not data:
            self._lost(None)  # hang-up
            return
        self._deliver(self._parser.feed(data))

    def _lost(self, exc: OSError | None) -> None:
        log.warning("endpoint %s: serial %s lost (%r); reopening", self.name, self._device, exc)
        self._release_fd()
        if not self._closed:
            self._spawn(self._reopen(), "serial-reopen")

    def _release_fd(self) -> None:
        if self._fd is None:
            return
        loop = asyncio.get_running_loop()
        loop.remove_reader(self._fd)
        loop.remove_writer(self._fd)
        os.close(self._fd)
        self._fd = None

    async def _reopen(self) -> None:
        delay = self._reconnect_min_s
        while self._fd is None and not self._closed:
            await asyncio.sleep(delay)
            try:
                self._open_fd()
                self.reconnects += 1
            except (OSError, ValueError):
                delay = min(2.0 * delay, self._reconnect_max_s)  # exponential back-off

    def _transmit(self, data: bytes) -> bool:
        if self._fd is None or len(self._out) + len(data) > _MAX_WRITE_BUFFER:
            return False
        pending = bool(self._out)
        self._out += data
        if not pending:
            self._flush_out()
        return True

    def _flush_out(self) -> None:
        if self._fd is None:
            return
        loop = asyncio.get_running_loop()
        try:
            n = os.write(self._fd, self._out)
        except BlockingIOError:
            n = 0
        except OSError as exc:
            if exc.errno in (errno.EAGAIN, errno.EINTR):
                n = 0
            else:
                self._lost(exc)
                return
        del self._out[:n]
        if self._out:
            loop.add_writer(self._fd, self._flush_out)
        else:
            loop.remove_writer(self._fd)

    def _close_transport(self) -> None:
        self._release_fd()


# ----------------------------------------------------------------- factory
async def open_endpoint(
    url: str,
    *,
    source_system: int,
    source_component: int,
    tlog: TlogWriter | None = None,
    name: str = "",
    queue_size: int = DEFAULT_QUEUE_SIZE,
    clock_usec: Callable[[], int] | None = None,
    connect_timeout_s: float = 5.0,
    reconnect_min_s: float = 0.1,
    reconnect_max_s: float = 5.0,
    signing: SigningPolicy | None = None,
    dialect: str = "common",
) -> MavlinkEndpoint:
    """Open a MAVLink 2 endpoint (URL forms in the module docstring).

    Parameters
    ----------
    url:
        Where to talk.
    source_system, source_component:
        Our MAVLink ids, put on every packet sent.
    tlog:
        Every packet sent or received is appended to it.
    name:
        For log messages.
    queue_size:
        Received messages kept before the oldest is dropped.
    clock_usec:
        Unix microseconds (default: the system clock), for the tlog and the
        signing timestamps.
    connect_timeout_s:
        tcp: the first connection must succeed within this; later losses reconnect.
    reconnect_min_s, reconnect_max_s:
        tcp and serial: back-off between reconnection attempts, doubling from
        min to max.
    signing:
        Sign every packet sent and accept only what the policy accepts
        (module docstring); None: an unsigned link.
    dialect:
        What received packets are decoded with: ``common`` or ``ardupilotmega``
        (:data:`DIALECTS`; the latter holds common and ArduPilot's own messages).

    Raises
    ------
    ValueError
        For a malformed URL or unsupported baud rate.
    LinkError
        If the socket cannot be bound/connected or the device cannot be opened.
    """
    if not (0 <= source_system <= 255 and 0 <= source_component <= 255):
        raise ValueError(f"source ids must be in 0..255, got {source_system}/{source_component}")
    u = parse_url(url)
    name = name or url
    dialect_module(dialect)  # an unknown dialect is refused before anything is opened
    kw: dict[str, object] = {"tlog": tlog, "queue_size": queue_size, "clock_usec": clock_usec,
                             "signing": signing, "dialect": dialect}
    ep: MavlinkEndpoint
    if u.kind in ("udpin", "udpout"):
        udp = _UdpEndpoint(name, source_system, source_component, server=(u.kind == "udpin"), **kw)
        await udp._open(u.host, u.port)
        ep = udp
    elif u.kind == "tcp":
        tcp = _TcpClientEndpoint(name, source_system, source_component, reconnect_min_s=reconnect_min_s,
                                 reconnect_max_s=reconnect_max_s, **kw)
        await tcp._open(u.host, u.port, connect_timeout_s)
        ep = tcp
    elif u.kind == "tcpin":
        srv = _TcpServerEndpoint(name, source_system, source_component, **kw)
        await srv._open(u.host, u.port)
        ep = srv
    else:
        ser = _SerialEndpoint(name, source_system, source_component, reconnect_min_s=reconnect_min_s,
                              reconnect_max_s=reconnect_max_s, **kw)
        await ser._open(u.device, u.baud)
        ep = ser
    return ep
