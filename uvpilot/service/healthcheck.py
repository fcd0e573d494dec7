"""A health check from the daemon's own watchdog kicks: the Dockerfile's HEALTHCHECK.

The image starts the daemon with ``NOTIFY_SOCKET`` and ``WATCHDOG_USEC`` set, as systemd would
(:mod:`uvpilot.service.sd_notify`), but no service manager listens there. The check plays
that part for a moment: ``python -m uvpilot.service.healthcheck`` binds the socket, waits up to
one watchdog timeout for a datagram, and exits

- 0 on a ``WATCHDOG=1``: by the daemon's rule every vehicle's GNC loop has made a pass since
  the kick before (a control tick in real time; in lockstep a message from the SITL),
- 1 when none came (a stalled loop, a daemon still starting or gone), saying so on stdout,
  which Docker keeps in ``docker inspect``.

Between checks nobody is bound: the daemon's datagrams are dropped (it logs that once), and
it spends nothing on being checked. The socket is the check's own file, removed when it ends.
"""

from __future__ import annotations

import argparse
import os
import socket
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

from uvpilot.service.sd_notify import watchdog_interval_s

__all__ = ["wait_for_kick", "main"]


def _parse(datagram: bytes) -> dict[str, str]:
    out = {}
    for line in datagram.decode(errors="replace").splitlines():
        key, eq, value = line.partition("=")
        if eq:
            out[key] = value
    return out


def wait_for_kick(path: Path, timeout_s: float) -> dict[str, str] | None:
    """Bind ``path`` and wait up to ``timeout_s`` for a ``WATCHDOG=1``; its assignments, or None."""
    path.unlink(missing_ok=True)  # a check killed before it could clean up
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    try:
        sock.bind(str(path))
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            sock.settimeout(left)
            try:
                msg = _parse(sock.recv(65536))
            except socket.timeout:
                break
            if msg.get("WATCHDOG") == "1":
                return msg
        return None
    finally:
        sock.close()
        path.unlink(missing_ok=True)


def main(argv: Sequence[str] | None = None, environ: Mapping[str, str] | None = None) -> int:
    env = os.environ if environ is None else environ
    p = argparse.ArgumentParser(prog="python -m uvpilot.service.healthcheck", description=__doc__.splitlines()[0])
    p.add_argument("--socket", default=env.get("NOTIFY_SOCKET", ""),
                   help="the daemon's NOTIFY_SOCKET, a path (default: $NOTIFY_SOCKET)")
    p.add_argument("--timeout-s", type=float, default=None,
                   help="how long to wait for a kick (default: the daemon's watchdog timeout, $WATCHDOG_USEC)")
    args = p.parse_args(argv)
    timeout_s = args.timeout_s if args.timeout_s is not None else watchdog_interval_s(env, 0)
    if not args.socket.startswith("/") or timeout_s is None or not timeout_s > 0:
        print("unhealthy: no check possible: give the daemon's NOTIFY_SOCKET (a path) and WATCHDOG_USEC")
        return 1
    try:
        kick = wait_for_kick(Path(args.socket), timeout_s)
    except OSError as exc:
        print(f"unhealthy: cannot listen on {args.socket}: {exc}")
        return 1
    if kick is None:
        print(f"unhealthy: no watchdog kick in {timeout_s:g} s: a GNC loop has stalled, or the daemon is not running")
        return 1
    print(f"healthy: GNC loops running ({kick.get('X_UVPILOT_LOOP_PASSES', '?')} passes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
