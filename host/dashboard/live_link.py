"""The small channel between a recorder and its dashboard process: what is not in the file yet.

One Unix datagram socket pair (private to the two processes: the dashboard inherits its end as
a file descriptor). The recorder sends the live state (latest device time, frames/s, lost
frames, restarts, faults by channel, the device's log lines) as one JSON datagram at most
``MAX_UPDATES_PER_S`` times a second; the page sends marker texts back the same way. Every
send is non-blocking: when the dashboard is slow and the socket's buffer is full, the update is
dropped (the next one carries the whole state again), so the recorder never waits for it.
Datagrams arrive whole or not at all, so there is no framing to get wrong.
"""
from __future__ import annotations

import json
import math
import socket

MAX_UPDATES_PER_S = 4.0
MAX_DATAGRAM = 65_000  # bytes; a longer state is cut to its last log lines (see LiveFeed)
LOG_LINES = 50  # the device's last log lines in each update
LOG_LINE_CHARS = 300


def pair() -> tuple[socket.socket, socket.socket]:
    """(recorder end, dashboard end), both non-blocking."""
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_DGRAM)
    for s in (a, b):
        s.setblocking(False)
    return a, b


def _finite(value):
    """JSON has no NaN: None in its place (the page shows "-")."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    return value


def send(sock: socket.socket, message: dict) -> bool:
    """Send one message without waiting; False when it was dropped (buffer full, peer gone)."""
    data = json.dumps(_finite(message), ensure_ascii=False, allow_nan=False).encode()
    if len(data) > MAX_DATAGRAM:
        return False
    try:
        sock.send(data)
    except (BlockingIOError, InterruptedError, OSError):
        return False
    return True


def receive(sock: socket.socket) -> list[dict]:
    """Every message waiting on ``sock`` (none: an empty list), without waiting."""
    out = []
    while True:
        try:
            data = sock.recv(MAX_DATAGRAM + 1)
        except (BlockingIOError, InterruptedError):
            return out
        except OSError:
            return out
        if not data:
            return out
        try:
            message = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, ValueError):
            continue
        if isinstance(message, dict):
            out.append(message)


def from_fd(fd: int) -> socket.socket:
    """The dashboard's end, from the descriptor it inherited."""
    sock = socket.socket(fileno=fd)
    sock.setblocking(False)
    return sock
