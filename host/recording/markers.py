"""Markers: a user's note at a device time of a recording ("HVAC to 22 °C", "door opened").

The seed paper's operators assess "the effects of configuration changes during a measurement
session"; a marker says when a change was made. :class:`MarkerQueue` takes markers from any
thread (the terminal reader, the dashboard) without ever making the recorder wait; the recorder
takes them out in its loop and writes them to the TDMS group ``Markers`` (docs/tdms-layout.md).
"""
from __future__ import annotations

import math
import threading
from collections import deque

from host.errors import BadInput

MAX_MARKER_CHARS = 200  # a marker is a note, not a report


class MarkerError(BadInput, ValueError):
    """A marker that cannot be added (empty, too long, control characters, the recording ended)."""


def marker_text(text) -> str:
    """The text of a marker as the user typed it: one trailing line end removed, nothing else
    changed. Raises MarkerError for an empty (or blank) text, one longer than MAX_MARKER_CHARS
    characters, or one with control characters (a tab, a line end inside, an escape sequence)."""
    text = str(text)
    if text.endswith("\n"):
        text = text[:-1]
    if text.endswith("\r"):
        text = text[:-1]
    if not text.strip():
        raise MarkerError("marker text is empty: type a note, then Enter")
    if len(text) > MAX_MARKER_CHARS:
        raise MarkerError(f"marker text has {len(text)} characters; at most {MAX_MARKER_CHARS}")
    bad = next((c for c in text if ord(c) < 0x20 or 0x7F <= ord(c) < 0xA0), None)
    if bad is not None:
        raise MarkerError(f"marker text has a control character ({bad!r} at position {text.index(bad) + 1})")
    return text


class MarkerQueue:
    """Markers handed from other threads to the recorder loop.

    ``put`` and ``take`` never block each other for longer than one deque operation; ``close``
    (the recording's end) makes later ``put`` calls fail with MarkerError instead of losing the
    marker silently.
    """

    def __init__(self):
        self._pending: deque = deque()
        self._lock = threading.Lock()  # orders put() against close() only; take() never takes it
        self._closed = False

    def put(self, t_s: float, text) -> float:
        """Queue a marker at device time ``t_s`` (s); return ``t_s``."""
        text = marker_text(text)
        t_s = float(t_s)
        if not math.isfinite(t_s):
            raise MarkerError(f"marker time {t_s!r} is not a device time")
        with self._lock:
            if self._closed:
                raise MarkerError("the recording has ended: marker not added")
            self._pending.append((t_s, text))
        return t_s

    def take(self) -> list[tuple[float, str]]:
        """The markers queued since the last call, in the order they came."""
        out = []
        while self._pending:
            out.append(self._pending.popleft())
        return out

    def close(self) -> list[tuple[float, str]]:
        """Refuse further markers; return those still queued."""
        with self._lock:
            self._closed = True
        return self.take()
