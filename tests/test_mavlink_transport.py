"""MAVLink endpoints over real loopback sockets and a pty, and the frame parser on its own."""

from __future__ import annotations

import asyncio
import hashlib
import os
import random
import socket

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.errors import LinkError
from uvpilot.mavlink.signing import SigningCounters, SigningPolicy
from uvpilot.mavlink.tlog import TlogWriter
from uvpilot.mavlink.transport import (
    EndpointStats,
    EndpointUrl,
    FrameParser,
    open_endpoint,
    parse_url,
)

pytestmark = pytest.mark.timeout(20)


def heartbeat(custom_mode: int = 0, mav_type: int = mavlink2.MAV_TYPE_SURFACE_BOAT) -> mavlink2.MAVLink_message:
    return mavlink2.MAVLink_heartbeat_message(mav_type, mavlink2.MAV_AUTOPILOT_GENERIC, 0, custom_mode,
                                              mavlink2.MAV_STATE_ACTIVE, 3)


def packed(msg: mavlink2.MAVLink_message, sysid: int = 7, compid: int = 1, seq: int = 0,
           mavlink1: bool = False) -> bytes:
    mav = mavlink2.MAVLink(None, sysid, compid)
    mav.seq = seq
    return msg.pack(mav, force_mavlink1=mavlink1)


def parser() -> tuple[FrameParser, EndpointStats]:
    stats = EndpointStats()
    return FrameParser(mavlink2.MAVLink(None, 1, 1), stats), stats


# A heartbeat frame is 10 header + 9 payload + 2 CRC = 21 bytes in MAVLink 2.
HB_LEN = 21


def test_heartbeat_frame_length_is_21_bytes() -> None:
    # MAVLink 2: 10-byte header, 9-byte HEARTBEAT payload (no trailing zeros here), 2-byte CRC
    assert len(packed(heartbeat(custom_mode=5))) == HB_LEN


# ----------------------------------------------------------------- parser
def test_parser_byte_by_byte_stream() -> None:
    p, stats = parser()
    data = packed(heartbeat(1)) + packed(heartbeat(2))
    got = []
    for i in range(len(data)):
        got += p.feed(data[i:i + 1])
    assert [m.custom_mode for m in got] == [1, 2]
    assert stats.rx_bad == 0 and p.pending_bytes == 0


def test_parser_mavlink1_frame_is_read() -> None:
    p, _ = parser()
    (msg,) = p.feed(packed(heartbeat(9), sysid=42, mavlink1=True))
    assert msg.custom_mode == 9 and msg.get_srcSystem() == 42


@pytest.mark.parametrize("corrupt", ["payload_bit", "crc_bit", "length_up", "length_down", "truncated"])
def test_parser_resyncs_after_corrupt_frame_in_stream(corrupt: str) -> None:
    bad = bytearray(packed(heartbeat(0x1234)))
    if corrupt == "payload_bit":
        bad[12] ^= 0x04
    elif corrupt == "crc_bit":
        bad[-1] ^= 0x80
    elif corrupt == "length_up":
        bad[1] = 200  # claims 200 payload bytes: would swallow the next frame whole
    elif corrupt == "length_down":
        bad[1] = 3
    else:
        bad = bad[:15]
    p, stats = parser()
    got = p.feed(bytes(bad) + packed(heartbeat(77)))
    # "length_up" needs the 212 claimed bytes before it can reject the frame: the rest follows
    got += p.feed(packed(heartbeat(78)) * 10)
    assert [m.custom_mode for m in got] == [77] + [78] * 10
    assert stats.rx_bad == 1


def test_parser_counts_garbage_run_once() -> None:
    p, stats = parser()
    got = p.feed(b"\x00\x01hello world\x02" * 5 + packed(heartbeat(3)))
    assert [m.custom_mode for m in got] == [3]
    assert stats.rx_bad == 1


def _unknown_frame(msgid: int, payload: bytes) -> bytes:
    # a well-formed MAVLink 2 frame whose id is not in the common dialect (CRC cannot be checked)
    header = bytes([0xFD, len(payload), 0, 0, 0, 9, 1, msgid & 0xFF, (msgid >> 8) & 0xFF, msgid >> 16])
    return header + payload + b"\x00\x00"


def test_parser_unknown_message_id_counted_and_skipped() -> None:
    p, stats = parser()
    unknown = _unknown_frame(0xABCDE, b"\x11" * 20)
    got = p.feed(unknown + packed(heartbeat(5)) + unknown)
    assert [m.custom_mode for m in got] == [5]
    assert (stats.rx_unknown, stats.rx_bad) == (2, 2)


def test_parser_garbage_that_looks_like_unknown_frame_does_not_swallow_packets() -> None:
    # 0xFD, length 40, flags 0: a candidate frame with a random id that would cover the heartbeat
    fake = bytes([0xFD, 40, 0, 0, 0, 0x33, 0x44, 0x99, 0x88, 0x77]) + b"\x00" * 3
    p, stats = parser()
    got = p.feed(fake + packed(heartbeat(6)) + b"\x00" * 40 + packed(heartbeat(7)))
    assert [m.custom_mode for m in got] == [6, 7]
    assert stats.rx_unknown == 0 and stats.rx_bad == 2


def test_parser_unknown_incompat_flag_rejected() -> None:
    frame = bytearray(packed(heartbeat(1)))
    frame[2] = 0x02  # no such incompatibility flag in MAVLink 2.0
    p, stats = parser()
    got = p.feed(bytes(frame) + packed(heartbeat(2)))
    assert [m.custom_mode for m in got] == [2] and stats.rx_bad == 1


def test_parser_random_noise_between_packets_never_loses_one() -> None:
    rng = random.Random(20240601)
    p, stats = parser()
    stream = bytearray()
    for i in range(300):
        noise = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 60)))
        if rng.random() < 0.3:
            noise = bytes([0xFD]) + noise  # start-of-frame bytes make the parser try harder
        stream += noise + packed(heartbeat(i), seq=i % 256)
    got = []
    pos = 0
    while pos < len(stream):  # irregular read sizes, as a serial port delivers them
        n = rng.randrange(1, 200)
        got += p.feed(bytes(stream[pos:pos + n]))
        pos += n
    got += p.feed(packed(heartbeat(999)) * 12)  # flush any candidate still waiting for bytes
    modes = [m.custom_mode for m in got]
    assert modes[:300] == list(range(300))
    assert stats.rx_bad >= 1


def test_parser_datagram_mode_drops_truncated_tail() -> None:
    p, stats = parser()
    got = p.feed_datagram(packed(heartbeat(1)) + packed(heartbeat(2))[:10])
    assert [m.custom_mode for m in got] == [1] and stats.rx_bad == 1 and p.pending_bytes == 0
    (msg,) = p.feed_datagram(packed(heartbeat(3)))
    assert msg.custom_mode == 3 and stats.rx_bad == 1


# ----------------------------------------------------------------- URLs
@pytest.mark.parametrize("url, expected", [
    ("udpin:0.0.0.0:14550", EndpointUrl("udpin", "0.0.0.0", 14550)),
    ("udpin::14550", EndpointUrl("udpin", "127.0.0.1", 14550)),  # no host: loopback, never all interfaces
    ("udpout:127.0.0.1:14551", EndpointUrl("udpout", "127.0.0.1", 14551)),
    ("udp:10.0.0.2:14550", EndpointUrl("udpout", "10.0.0.2", 14550)),
    ("tcp:localhost:5760", EndpointUrl("tcp", "localhost", 5760)),
    ("tcpin:0.0.0.0:5760", EndpointUrl("tcpin", "0.0.0.0", 5760)),
    ("/dev/ttyUSB0", EndpointUrl("serial", device="/dev/ttyUSB0", baud=115200)),
    ("/dev/ttyACM0,57600", EndpointUrl("serial", device="/dev/ttyACM0", baud=57600)),
])
def test_parse_url(url: str, expected: EndpointUrl) -> None:
    assert parse_url(url) == expected


@pytest.mark.parametrize("url", ["udpin:14550", "http://x:1", "tcp::5760", "udpout:host:99999",
                                 "/dev/ttyS0,fast", "udpin:host:port"])
def test_parse_url_rejects(url: str) -> None:
    with pytest.raises(ValueError):
        parse_url(url)


# ----------------------------------------------------------------- UDP
async def _udp_pair(**kw: object):
    server = await open_endpoint("udpin:127.0.0.1:0", source_system=1, source_component=1, name="vehicle", **kw)
    port = server.local_address[1]
    client = await open_endpoint(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190,
                                 name="gcs")
    return server, client


@pytest.mark.asyncio
async def test_udp_heartbeats_both_ways() -> None:
    server, client = await _udp_pair()
    try:
        server.send(heartbeat(1))  # nobody has spoken to the udpin side yet: dropped, counted
        assert server.stats.tx_dropped == 1
        for i in range(3):
            client.send(heartbeat(10 + i, mavlink2.MAV_TYPE_GCS))
        got = [await server.recv(2.0) for _ in range(3)]
        assert [m.custom_mode for m in got] == [10, 11, 12]
        assert [m.get_seq() for m in got] == [0, 1, 2]  # the endpoint's own sequence numbers
        assert (got[0].get_srcSystem(), got[0].get_srcComponent()) == (255, 190)
        assert (server.last_src_system, server.last_src_component) == (255, 190)
        assert list(server.peers) == [client.local_address]
        server.send(heartbeat(42))
        reply = await client.recv(2.0)
        assert reply.custom_mode == 42 and reply.get_srcSystem() == 1 and reply.get_seq() == 0
        assert server.stats == EndpointStats(rx_packets=3, tx_packets=1, tx_dropped=1)
        assert client.stats == EndpointStats(rx_packets=1, tx_packets=3)
    finally:
        await server.aclose()
        await client.aclose()


@pytest.mark.asyncio
async def test_udp_bad_datagrams_counted_and_next_packet_arrives() -> None:
    server, client = await _udp_pair()
    try:
        rng = random.Random(7)
        garbage = bytes(rng.randrange(256) for _ in range(64))
        flipped = bytearray(packed(heartbeat(5)))
        flipped[13] ^= 0x10  # one payload bit: the CRC no longer matches
        truncated = packed(heartbeat(6))[:HB_LEN - 5]
        for data in (garbage, bytes(flipped), truncated):
            client.send_raw(data)
        client.send(heartbeat(77))
        msg = await server.recv(2.0)
        assert msg.custom_mode == 77
        assert server.stats.rx_bad == 3 and server.stats.rx_packets == 1
        assert await server.recv(0.05) is None
    finally:
        await server.aclose()
        await client.aclose()


@pytest.mark.asyncio
async def test_udp_receive_queue_drops_oldest() -> None:
    server, client = await _udp_pair(queue_size=4)
    try:
        for i in range(7):
            client.send(heartbeat(i))
        for _ in range(200):  # wait until all seven datagrams were taken in
            if server.stats.rx_packets == 7:
                break
            await asyncio.sleep(0.005)
        got = [await server.recv(0.5) for _ in range(4)]
        assert [m.custom_mode for m in got] == [3, 4, 5, 6]
        assert server.stats.rx_overflow == 3
    finally:
        await server.aclose()
        await client.aclose()


@pytest.mark.asyncio
async def test_recv_timeout_iterator_and_close() -> None:
    server, client = await _udp_pair()
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    assert await server.recv(0.1) is None
    assert loop.time() - t0 >= 0.099
    client.send(heartbeat(1))
    client.send(heartbeat(2))
    got = []
    async for msg in server:
        got.append(msg.custom_mode)
        if len(got) == 2:
            server.close()
    assert got == [1, 2]
    with pytest.raises(LinkError):
        await server.recv(0.1)
    await server.aclose()
    await client.aclose()


@pytest.mark.asyncio
@pytest.mark.parametrize("turns", range(8))
async def test_a_receive_cancelled_as_its_packet_arrives_ends_cancelled_and_takes_nothing(turns: int) -> None:
    # CPython 3.11's asyncio.wait_for returns the inner result when the cancel comes in the loop turns
    # between the inner wait's end and wait_for's own: the cancel is lost, and a receive loop that was
    # told to stop (a test's listener, a daemon's task at shutdown) runs on. Each parameter cancels
    # one loop turn later after the packet is in the socket, so one of them falls in that window.
    server, client = await _udp_pair()
    try:
        client.send(heartbeat(1))
        assert (await server.recv(2.0)).custom_mode == 1  # the vehicle side knows its peer
        task = asyncio.create_task(client.recv(10.0))
        await asyncio.sleep(0)  # the task waits for a packet
        server.send(heartbeat(7))  # on loopback it is in the client's socket when sendto returns
        for _ in range(turns):
            await asyncio.sleep(0)
        if task.cancel():  # not finished yet: it must end cancelled and leave the packet queued
            with pytest.raises(asyncio.CancelledError):
                await task
            assert (await client.recv(2.0)).custom_mode == 7
        else:
            assert task.result().custom_mode == 7
    finally:
        await server.aclose()
        await client.aclose()


@pytest.mark.asyncio
async def test_every_packet_goes_to_tlog(tmp_path) -> None:
    with TlogWriter(tmp_path / "link.tlog") as tlog:
        server = await open_endpoint("udpin:127.0.0.1:0", source_system=1, source_component=1, tlog=tlog,
                                     clock_usec=lambda: 1_700_000_000_000_000)
        client = await open_endpoint(f"udpout:127.0.0.1:{server.local_address[1]}", source_system=2,
                                     source_component=1)
        try:
            client.send(heartbeat(3))
            assert (await server.recv(2.0)).custom_mode == 3
            server.send(heartbeat(4))
            await client.recv(2.0)
        finally:
            await server.aclose()
            await client.aclose()
    data = (tmp_path / "link.tlog").read_bytes()
    stamp = (1_700_000_000_000_000).to_bytes(8, "big")
    rx = packed(heartbeat(3), sysid=2, compid=1, seq=0)
    tx = packed(heartbeat(4), sysid=1, compid=1, seq=0)
    assert data == stamp + rx + stamp + tx


# ----------------------------------------------------------------- TCP
@pytest.mark.asyncio
async def test_tcpin_server_with_two_clients() -> None:
    server = await open_endpoint("tcpin:127.0.0.1:0", source_system=1, source_component=1)
    port = server.local_address[1]
    c1 = await open_endpoint(f"tcp:127.0.0.1:{port}", source_system=201, source_component=190)
    c2 = await open_endpoint(f"tcp:127.0.0.1:{port}", source_system=202, source_component=190)
    try:
        for _ in range(200):
            if server.clients == 2:
                break
            await asyncio.sleep(0.005)
        assert server.clients == 2
        c1.send(heartbeat(1))
        c2.send(heartbeat(2))
        got = {(await server.recv(2.0)).get_srcSystem() for _ in range(2)}
        assert got == {201, 202}
        server.send(heartbeat(9))
        for c in (c1, c2):
            msg = await c.recv(2.0)
            assert msg.custom_mode == 9 and msg.get_srcSystem() == 1
        assert server.stats.tx_packets == 1 and server.stats.rx_packets == 2
    finally:
        for ep in (c1, c2, server):
            await ep.aclose()


@pytest.mark.asyncio
async def test_tcp_client_reconnects_after_server_restart() -> None:
    server = await open_endpoint("tcpin:127.0.0.1:0", source_system=1, source_component=1)
    port = server.local_address[1]
    client = await open_endpoint(f"tcp:127.0.0.1:{port}", source_system=9, source_component=1,
                                 reconnect_min_s=0.02, reconnect_max_s=0.1)
    server2 = None
    try:
        client.send(heartbeat(1))
        assert (await server.recv(2.0)).custom_mode == 1
        await server.aclose()
        for _ in range(200):
            if not client.connected:
                break
            await asyncio.sleep(0.005)
        assert not client.connected
        client.send(heartbeat(2))
        assert client.stats.tx_dropped == 1  # nobody to send to while the peer is away
        server2 = await open_endpoint(f"tcpin:127.0.0.1:{port}", source_system=1, source_component=1)
        for _ in range(400):
            if client.connected and server2.clients:
                break
            await asyncio.sleep(0.005)
        client.send(heartbeat(3))
        assert (await server2.recv(2.0)).custom_mode == 3
        assert client.reconnects == 1
    finally:
        await client.aclose()
        if server2 is not None:
            await server2.aclose()


@pytest.mark.asyncio
async def test_tcp_connect_refused_is_link_error() -> None:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # a port nobody listens on
    with pytest.raises(LinkError):
        await open_endpoint(f"tcp:127.0.0.1:{port}", source_system=1, source_component=1)


# ----------------------------------------------------------------- serial
@pytest.mark.asyncio
async def test_serial_over_pty() -> None:
    master, slave = os.openpty()
    path = os.ttyname(slave)
    os.set_blocking(master, False)
    ep = await open_endpoint(f"{path},57600", source_system=1, source_component=1)
    try:
        frame = packed(heartbeat(21), sysid=3)
        os.write(master, b"\x00\xfe\x13garbage" + frame[:8])  # noise, then half a frame
        await asyncio.sleep(0.02)
        os.write(master, frame[8:] + packed(heartbeat(22), sysid=3, seq=1))
        got = [await ep.recv(2.0) for _ in range(2)]
        assert [m.custom_mode for m in got] == [21, 22]
        assert ep.stats.rx_bad == 1
        ep.send(heartbeat(5))
        data = b""
        for _ in range(200):
            try:
                data += os.read(master, 1024)
            except BlockingIOError:
                pass
            if len(data) >= HB_LEN:
                break
            await asyncio.sleep(0.005)
        p, _ = parser()
        (echo,) = p.feed(data)
        assert echo.custom_mode == 5 and echo.get_srcSystem() == 1  # raw mode: bytes pass unaltered
    finally:
        await ep.aclose()
        os.close(slave)
        os.close(master)


# ----------------------------------------------------------------- signing
SIGN_KEY = bytes(range(100, 132))
#: the frozen clock of the signing tests: 2026-01-01 00:00:00 UTC
SIGN_NOW_US = 1_767_225_600 * 1_000_000
SIGN_NOW_TS = (1_767_225_600 - 1_420_070_400) * 100_000


def _signed(msg: mavlink2.MAVLink_message, ts: int, key: bytes = SIGN_KEY, sysid: int = 7) -> bytes:
    mav = mavlink2.MAVLink(None, sysid, 1)
    mav.signing.secret_key, mav.signing.timestamp, mav.signing.sign_outgoing = key, ts, True
    return msg.pack(mav)


def _arm() -> mavlink2.MAVLink_message:
    return mavlink2.MAVLink_command_long_message(1, 1, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)


def test_parser_with_signing_delivers_only_what_the_policy_accepts() -> None:
    policy = SigningPolicy(SIGN_KEY)
    stats = EndpointStats()
    p = FrameParser(mavlink2.MAVLink(None, 1, 1), stats, policy, lambda: SIGN_NOW_US / 1e6)
    good = _signed(_arm(), SIGN_NOW_TS)
    stream = (good + packed(_arm())                         # signed: in; unsigned command: out
              + good                                         # the same bytes again: a replay
              + _signed(_arm(), SIGN_NOW_TS + 1, key=bytes(32))  # signed with another key
              + packed(heartbeat(9))                         # unsigned HEARTBEAT: allowed
              + _signed(heartbeat(10), SIGN_NOW_TS + 2))
    got = p.feed(stream)
    assert [(m.get_type(), m.get_signed()) for m in got] == [
        ("COMMAND_LONG", True), ("HEARTBEAT", False), ("HEARTBEAT", True)]
    assert policy.counters == SigningCounters(accepted_signed=2, rejected_unsigned=1, rejected_bad_signature=1,
                                              rejected_replay=1, passed_unsigned=1)
    assert stats.rx_bad == 0 and p.pending_bytes == 0  # rejected frames are real frames, skipped whole


def test_parser_refuses_a_decoder_that_checks_signatures_itself() -> None:
    mav = mavlink2.MAVLink(None, 1, 1)
    mav.signing.secret_key = SIGN_KEY
    with pytest.raises(ValueError):
        FrameParser(mav, EndpointStats(), SigningPolicy(SIGN_KEY))


@pytest.mark.asyncio
async def test_udp_signed_link_signs_everything_and_rejects_unsigned_commands() -> None:
    clock = lambda: SIGN_NOW_US  # noqa: E731
    server = await open_endpoint("udpin:127.0.0.1:0", source_system=1, source_component=1, name="vehicle",
                                 signing=SigningPolicy(SIGN_KEY, link_id=1), clock_usec=clock)
    port = server.local_address[1]
    signed_gcs = await open_endpoint(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190,
                                     signing=SigningPolicy(SIGN_KEY, link_id=4), clock_usec=clock)
    plain_gcs = await open_endpoint(f"udpout:127.0.0.1:{port}", source_system=254, source_component=190)
    try:
        signed_gcs.send(_arm())
        msg = await server.recv(2.0)
        assert msg.get_type() == "COMMAND_LONG" and msg.get_signed()
        raw = bytes(msg.get_msgbuf())
        assert raw[2] == mavlink2.MAVLINK_IFLAG_SIGNED and raw[-13] == 4
        assert int.from_bytes(raw[-12:-6], "little") == SIGN_NOW_TS  # the first timestamp is the clock's
        assert hashlib.sha256(SIGN_KEY + raw[:-6]).digest()[:6] == raw[-6:]
        plain_gcs.send(_arm())
        plain_gcs.send(heartbeat(3, mavlink2.MAV_TYPE_GCS))
        hb = await server.recv(2.0)
        assert hb.get_type() == "HEARTBEAT" and hb.custom_mode == 3 and not hb.get_signed()
        assert server.signing is not None
        assert server.signing.counters == SigningCounters(accepted_signed=1, rejected_unsigned=1, passed_unsigned=1)
        assert server.stats.rx_packets == 2 and server.stats.rx_bad == 0
        server.send(heartbeat(42))  # to both peers, signed; the frozen clock: timestamps still grow by one
        server.send(heartbeat(43))
        replies = [await signed_gcs.recv(2.0), await signed_gcs.recv(2.0)]
        assert [(m.custom_mode, m.get_signed()) for m in replies] == [(42, True), (43, True)]
        stamps = [int.from_bytes(bytes(m.get_msgbuf())[-12:-6], "little") for m in replies]
        assert stamps == [SIGN_NOW_TS + 1, SIGN_NOW_TS + 2]  # after the accepted SIGN_NOW_TS: strictly newer
        seen_plain = await plain_gcs.recv(2.0)  # an unsigned peer can read signed traffic, not command
        assert seen_plain.custom_mode == 42 and not seen_plain.get_signed()
    finally:
        for ep in (server, signed_gcs, plain_gcs):
            await ep.aclose()
# ----------------------------------------------------------------- udpin peer selection
async def _wait_rx(ep, n: int) -> None:  # type: ignore[no-untyped-def]
    for _ in range(400):
        if ep.stats.rx_packets + ep.stats.rx_bad >= n:
            return
        await asyncio.sleep(0.005)


@pytest.mark.asyncio
async def test_udpin_noise_does_not_make_its_sender_a_peer() -> None:
    server, client = await _udp_pair()
    noise = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        noise.bind(("127.0.0.1", 0))
        noise.sendto(bytes(range(40)) + packed(heartbeat())[:-3], server.local_address)  # no valid packet
        await _wait_rx(server, 1)
        assert server.stats.rx_bad == 1 and server.peers == {} and not server.connected
        server.send(heartbeat(1))
        assert server.stats.tx_dropped == 1  # still nobody to answer
    finally:
        noise.close()
        await server.aclose()
        await client.aclose()


@pytest.mark.asyncio
async def test_udpin_a_second_sender_cannot_take_the_replies_away() -> None:
    # pymavlink's udpin answers the last address it heard: one packet from another host would hijack the link
    server, gcs = await _udp_pair()
    intruder = await open_endpoint(f"udpout:127.0.0.1:{server.local_address[1]}", source_system=66,
                                   source_component=1, name="intruder")
    try:
        gcs.send(heartbeat(1, mavlink2.MAV_TYPE_GCS))
        await _wait_rx(server, 1)
        intruder.send(heartbeat(2, mavlink2.MAV_TYPE_GCS))
        await _wait_rx(server, 2)
        assert set(server.peers) == {gcs.local_address, intruder.local_address}
        server.send(heartbeat(42))
        assert (await gcs.recv(2.0)).custom_mode == 42  # the first ground station still gets every reply
        assert (await intruder.recv(2.0)).custom_mode == 42
    finally:
        await server.aclose()
        await gcs.aclose()
        await intruder.aclose()


@pytest.mark.asyncio
async def test_udpin_peer_table_is_bounded_and_only_stale_peers_are_replaced() -> None:
    server, first = await _udp_pair()
    server.max_peers, server.peer_timeout_s = 2, 0.3
    port = server.local_address[1]
    others = [await open_endpoint(f"udpout:127.0.0.1:{port}", source_system=60 + i, source_component=1)
              for i in range(3)]
    try:
        first.send(heartbeat(0))
        others[0].send(heartbeat(1))
        await _wait_rx(server, 2)
        others[1].send(heartbeat(2))  # table full, both peers fresh: refused as a peer, packet still received
        await _wait_rx(server, 3)
        assert set(server.peers) == {first.local_address, others[0].local_address}
        assert server.refused_peers == 1 and server.stats.rx_packets == 3
        await asyncio.sleep(0.35)  # both go stale
        first.send(heartbeat(3))  # the ground station refreshes itself
        await _wait_rx(server, 4)
        others[2].send(heartbeat(4))  # replaces the peer silent longest (others[0]), not the live one
        await _wait_rx(server, 5)
        assert set(server.peers) == {first.local_address, others[2].local_address}
        assert server.refused_peers == 1
    finally:
        await server.aclose()
        await first.aclose()
        for o in others:
            await o.aclose()
