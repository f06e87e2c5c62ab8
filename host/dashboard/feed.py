"""The recorder's side of ``tcm record --dashboard``: the dashboard process and what it is sent.

:class:`DashboardFeed` binds the listening socket first (a port in use is bad input before the
recording starts; the URL is printed at once), starts ``tcm view`` as a child process on the
output file once the recorder has created it, and hands it the socket, its end of the live
channel and the token (in the environment, not on the command line). ``update(state)`` is
called by the recorder's loop as often as it likes: at most ``MAX_UPDATES_PER_S`` times a second
it sends the live state without waiting and collects the marker texts the page sent back. The
child ends with the recorder: ``close()`` at the end of the recording, and the kernel's
parent-death signal (``host.link.device_process``) if the recorder dies first.

Imports nothing heavy: the recorder's process never loads Bokeh.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from host.dashboard import live_link
from host.dashboard import server as S
from host.link.device_process import end_with_parent_hook
from protocol import constants as C

CHILD_CODE = "from host.cli import main; main()"
STOP_WAIT_S = 5.0


class DashboardFeed:
    """See the module docstring; ``url`` is what to print."""

    def __init__(self, host: str, port: int, open_browser: bool = False):
        self.host = host
        self.sock = S.listen(host, port)
        self.token = S.new_token() if S.needs_token(host) else None
        self.url = S.url_of(host, self.sock, self.token)
        self.open_browser = open_browser
        self.process: subprocess.Popen | None = None
        self._mine, self._theirs = live_link.pair()
        self._last = 0.0
        self._log = None
        self._ended = False

    def start(self, path: Path) -> None:
        """Start the dashboard process on the recording ``path`` (which exists now)."""
        env = dict(os.environ)
        if self.token:
            env[S.TOKEN_ENV] = self.token
        listen_fd, live_fd = self.sock.fileno(), self._theirs.fileno()
        self._log = tempfile.TemporaryFile(prefix="tcm-dashboard-", suffix=".log")
        self.process = subprocess.Popen(
            [sys.executable, "-c", CHILD_CODE, "view", str(path), "--listen-fd", str(listen_fd),
             "--live-fd", str(live_fd)],
            stdin=subprocess.DEVNULL, stdout=self._log, stderr=self._log, env=env, pass_fds=(listen_fd, live_fd),
            start_new_session=True, preexec_fn=end_with_parent_hook())
        self.sock.close()  # the child has it now
        self._theirs.close()
        if self.open_browser:
            import webbrowser

            webbrowser.open(self.url)

    def update(self, state) -> list[str]:
        """Send the live state (throttled, never waiting); the marker texts that came back."""
        now = time.monotonic()
        if now - self._last < 1.0 / live_link.MAX_UPDATES_PER_S or self.process is None:
            return []
        self._last = now
        if self.process.poll() is not None and not self._ended:
            self._ended = True
            state.logs.append((C.LOG_WARNING, f"the dashboard ended (exit code {self.process.returncode}); "
                                              "the recording goes on"))
        live_link.send(self._mine, message(state))
        return [str(m["marker"]) for m in live_link.receive(self._mine) if isinstance(m.get("marker"), str)]

    def close(self) -> None:
        """End the dashboard process (the page goes with the recording)."""
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(STOP_WAIT_S)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        for s in (self._mine, self._theirs, self.sock):
            s.close()
        if self._log is not None:
            self._log.close()


def message(state) -> dict:
    """The live state as the dashboard takes it (``host.recording.recorder.LiveState``)."""
    log = [text[:live_link.LOG_LINE_CHARS] for _, text in state.logs[-live_link.LOG_LINES:]]
    return {
        "t_s": state.t_s, "frames_per_s": state.frames_per_s, "lost_frames": state.lost_frames,
        "crc_errors": state.crc_errors, "restarts": state.restarts,
        "fault_classes": [name for bit, name in enumerate(C.FAULT_NAMES) if state.fault_flags & (1 << bit)],
        "faults": [[name, words, since] for name, (words, since) in state.channel_faults.items()], "log": log,
    }
