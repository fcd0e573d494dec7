"""Hostile packets at the ground-station port while a real-time mission flies.

A second socket sends the seeded fuzz stream (uvpilot.mavlink.fuzz) at 2 000 packets/s
from mission start to completion while a proper ground station (our MAVLink 2
endpoint, pymavlink-packed) uploads, starts and watches a short mission and, at the
end, downloads it again. Run with ``-s`` to see the report line.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from conftest import load_bench_daemon

pytestmark = [pytest.mark.slow, pytest.mark.asyncio, pytest.mark.timeout(150)]

# the flight runner and traffic sender live in the benchmark, which times the same flights
bench = load_bench_daemon()

#: COMMAND_LONGs addressed to the vehicle with values it must refuse (NaN, huge, unknown ids, bad intervals)
_HOSTILE_COMMANDS = ("command_nonfinite", "command_huge", "request_unknown_message", "message_interval_bad")


async def test_fuzzed_ground_station_port_mission_completes_and_is_not_replaced(tmp_path: Path) -> None:
    f = await bench.fly(tmp_path, "fuzz", rate_hz=2000.0, seed=7)
    print("\n" + bench.fuzz_report(f))
    assert f.daemon_alive, f.logs
    assert f.exit_codes == (0, 0), f.logs  # and it still shuts down cleanly
    assert f.completed and "uvpilot: mission complete" in f.statustext, f.logs
    # nothing the fuzzer sent replaced or half-applied the mission: the download is the upload
    assert bench.same_mission(f.uploaded, f.downloaded), (f.uploaded, f.downloaded)
    assert f.final["mission"]["state"] == mavlink2.MISSION_STATE_COMPLETE
    assert f.final["mission"]["items"] == len(f.uploaded)

    sent, variants = f.sender["per_kind"], f.sender["per_variant"]
    assert f.sender["sent"] > 10_000  # about 20 s at up to 2 000/s: the test did fuzz
    link, gcs, gnc = f.final["links"]["gcs"], f.final["gcs"], f.final["gnc"]
    # every datagram of random bytes, truncated or bit-flipped frames holds no valid packet: >= 1 rx_bad each;
    # 10 % slack for datagrams the kernel may drop on a loaded machine
    corrupt = sent["random"] + sent["truncated"] + sent["bitflip"]
    assert link["rx_bad"] >= 0.9 * (corrupt + sent["unknown_id"])
    assert 0.9 * sent["unknown_id"] <= link["rx_unknown"] <= sent["unknown_id"] + sent["random"]
    # every hostile command was refused: the only accepted ones are the ground station's arm and start
    # (each may be resent once if its ACK is lost, hence <= 4)
    hostile = sum(n for k, n in variants.items()
                  if k.split(".")[0] in ("absurd", "mavlink1") and k.split(".")[-1] in _HOSTILE_COMMANDS)
    hostile += variants.get("zero_length.COMMAND_LONG", 0)  # command 0: not a MAV_CMD
    assert hostile > 1000
    assert gcs["refused"] >= 0.9 * hostile
    assert 2 <= gcs["commands"] - gcs["refused"] <= 4
    assert gcs["rejected"] == 0  # no value made the handler raise
    # a deadline miss means a tick started more than a whole 20 ms period late. A loop the fuzz overwhelmed
    # would miss nearly every tick (and skip ahead after each, see Daemon._gnc_timer); the daemon spends about
    # 0.1 ms of CPU a datagram (22 % of a core at 2 000/s, measured), so the misses left are >= 20 ms stalls from the
    # scheduler of a 2-core machine shared with the SITL, the sender and other users. Allow 2 % of ticks,
    # one stall a second: runs here saw 0.1 % at 2 000/s and 0.3-0.7 % at 3 000/s.
    assert gnc["ticks"] > 500 and gnc["deadline_misses"] <= 0.02 * gnc["ticks"]
