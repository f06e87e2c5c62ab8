"""Markers typed during a recording: the ``m`` key of the live view, or lines on stdin.

Two readers, each a thread that hands what the user typed to ``add_marker`` (the recorder's) and
never makes the recording wait:

- :class:`KeyMarkers`, when the live view is shown and stdin is a terminal (POSIX): stdin in
  cbreak mode (no echo, one key at a time; Ctrl-C still interrupts); ``m`` starts a marker, the
  text is shown in the live view as it is typed (Backspace deletes), Enter adds it, Esc cancels.
  The terminal's settings are restored however the recording ends (the context manager's exit).
- :class:`LineMarkers` otherwise (``--no-live``, a pipe, Windows): each line on stdin is a marker;
  what became of it is one line on stdout (added) or stderr (refused).

This module holds what is OS-specific about reading the keyboard (termios, select).
"""
from __future__ import annotations

import codecs
import os
import sys
import threading

from host.recording.markers import MarkerError

POLL_S = 0.1  # how often a reader looks whether it should stop
ESC = "\x1b"
BACKSPACE = ("\x7f", "\b")
ENTER = ("\r", "\n")


def _termios():
    try:
        import termios
        import tty
    except ImportError:  # Windows
        return None
    return termios, tty


def in_background(fd: int) -> bool:
    """Whether ``fd`` is a terminal this process does not own (``tcm record ... &``): reading it
    would stop the process (SIGTTIN), so the readers leave it alone."""
    try:
        return os.isatty(fd) and hasattr(os, "tcgetpgrp") and os.tcgetpgrp(fd) != os.getpgrp()
    except OSError:  # not this process's controlling terminal: nobody's job control to mind
        return False


def keys_available(stdin=None) -> bool:
    """Whether :class:`KeyMarkers` can read ``stdin`` (default sys.stdin): a terminal this
    process has in the foreground, on POSIX."""
    stdin = stdin or sys.stdin
    try:
        fd = stdin.fileno()
        return _termios() is not None and os.isatty(fd) and not in_background(fd)
    except (AttributeError, OSError, ValueError):  # replaced or closed stdin
        return False


class KeyMarkers:
    """The ``m`` key in the live view. ``draft`` is the text being typed (None when not typing),
    ``notice`` the last marker added or refused, for the live view to show."""

    def __init__(self, add_marker, fd: int | None = None):
        self._add = add_marker
        self._fd = sys.stdin.fileno() if fd is None else fd
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="marker keys", daemon=True)
        self._saved = None
        self.draft: str | None = None
        self.notice = "m: add a marker"

    def __enter__(self):
        termios, tty = _termios()
        self._saved = termios.tcgetattr(self._fd)
        try:
            tty.setcbreak(self._fd)
            self._thread.start()
        except BaseException:
            self._restore()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(2 * POLL_S + 1.0)
        self._restore()

    def _restore(self) -> None:
        termios, _ = _termios()
        termios.tcsetattr(self._fd, termios.TCSADRAIN, self._saved)

    def _run(self) -> None:
        import select

        decoder = codecs.getincrementaldecoder("utf-8")(errors="replace")
        while not self._stop.is_set():
            ready, _, _ = select.select([self._fd], [], [], POLL_S)
            if not ready:
                continue
            try:
                data = os.read(self._fd, 256)
            except OSError:
                return
            if not data:
                return
            self.keys(decoder.decode(data))

    def keys(self, chunk: str) -> None:
        """Handle what one read gave: keys, or one escape sequence (an arrow key: ignored)."""
        if chunk.startswith(ESC) and len(chunk) > 1:
            return
        for key in chunk:
            self._key(key)

    def _key(self, key: str) -> None:
        if self.draft is None:
            if key in ("m", "M"):
                self.draft = ""
            return
        if key in ENTER:
            text, self.draft = self.draft, None
            try:
                t_s = self._add(text)
            except MarkerError as exc:
                self.notice = f"marker not added: {exc}"
            else:
                self.notice = f"marker added at {t_s:,.1f} s"
        elif key == ESC:
            self.draft, self.notice = None, "marker cancelled"
        elif key in BACKSPACE:
            self.draft = self.draft[:-1]
        elif key.isprintable():
            self.draft += key


class LineMarkers:
    """Each line on stdin a marker (``--no-live``). The thread reads the file descriptor (not
    ``sys.stdin``) and ends at the end of input; it is a daemon, so a read that never returns does
    not hold up the end of the program."""

    def __init__(self, add_marker, fd: int | None = None, out=None, err=None):
        self._add = add_marker
        self._fd = sys.stdin.fileno() if fd is None else fd
        self._out, self._err = out or sys.stdout, err or sys.stderr
        self._thread = threading.Thread(target=self._run, name="marker lines", daemon=True)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        pass  # the thread may be waiting for a line: it ends with the program

    def _run(self) -> None:
        decoder = codecs.getincrementaldecoder("utf-8")(errors="replace")
        pending = ""
        while True:
            if in_background(self._fd):  # a background job: look again later
                threading.Event().wait(POLL_S)
                continue
            try:
                data = os.read(self._fd, 4096)
            except OSError:
                return
            if not data:
                return
            pending += decoder.decode(data)
            *lines, pending = pending.split("\n")
            for line in lines:
                self.line(line)

    def line(self, line: str) -> None:
        """Add one line as a marker; say what became of it."""
        try:
            t_s = self._add(line)
        except MarkerError as exc:
            print(f"tcm: marker not added: {exc}", file=self._err, flush=True)
        else:
            print(f"marker at {t_s:,.1f} s: {line.rstrip(chr(13))}", file=self._out, flush=True)


def marker_reader(add_marker, live_view: bool):
    """The reader for a recording: keys in the live view when it is shown and stdin is a
    terminal, else lines on stdin (none when there is no stdin to read)."""
    import contextlib

    if live_view and keys_available():
        return KeyMarkers(add_marker)
    try:
        return LineMarkers(add_marker, fd=sys.stdin.fileno())
    except (AttributeError, OSError, ValueError):  # no stdin, or one replaced (a test runner's)
        return contextlib.nullcontext()
