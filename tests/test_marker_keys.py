"""Markers typed during `tcm record`, for real: a pty is the recorder's terminal (the m key in the
live view, cbreak mode, restored however the recording ends) or its stdin (--no-live: a line a
marker); the virtual manikin heats up at 5x real time; the markers are read back from the TDMS."""
import fcntl
import os
import re
import struct
import subprocess
import termios
import threading
import time

from host.tdms.reader import RecordingError, markers, read_recording
from tests.host_helpers import ROOT, TCM

DEADLINE_S = 60.0
PORT = "sim://heatup?speed=5"
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]|\x1b[()][A-Z0-9]|\r")


class Screen:
    """Everything the program wrote to the pty, read in a thread (so it never blocks on a full pty)."""

    def __init__(self, master: int):
        self._master, self._chunks = master, []
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self):
        while True:
            try:
                data = os.read(self._master, 65536)
            except OSError:
                return
            if not data:
                return
            self._chunks.append(data)

    @property
    def text(self) -> str:
        return ANSI.sub("", b"".join(self._chunks).decode("utf-8", "replace"))

    def device_time_s(self) -> float:
        times = re.findall(r"device time ([\d,]+) s", self.text)
        return float(times[-1].replace(",", "")) if times else -1.0


def _wait(condition, what):
    end = time.monotonic() + DEADLINE_S
    while not condition():
        if time.monotonic() > end:
            raise AssertionError(f"no {what} within {DEADLINE_S:.0f} s")
        time.sleep(0.02)


def _pty(rows: int = 30, columns: int = 100):
    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", rows, columns, 0, 0))
    return master, slave


def _controlling_terminal():
    """In the child: the pty (its stdin) becomes the controlling terminal of a new session, as in
    a terminal window, so Ctrl-C typed on it interrupts the recording."""
    fcntl.ioctl(0, termios.TIOCSCTTY, 0)


def test_the_m_key_adds_markers_and_the_terminal_is_restored(tmp_path):
    out = tmp_path / "keys.tdms"
    master, slave = _pty()
    before = termios.tcgetattr(slave)
    env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")}
    env["TERM"] = "xterm-256color"
    process = subprocess.Popen([str(TCM), "record", "--port", PORT, "--out", str(out), "--duration", "600"],
                               stdin=slave, stdout=slave, stderr=subprocess.PIPE, cwd=ROOT, env=env,
                               start_new_session=True, preexec_fn=_controlling_terminal)
    screen = Screen(master)
    try:
        _wait(lambda: "m: add a marker" in screen.text and screen.device_time_s() >= 5, "live view at 5 s")
        os.write(master, "mdoor opened".encode())
        _wait(lambda: "marker> door opened_" in screen.text, "the draft in the live view")
        os.write(master, b"\r")
        _wait(lambda: "marker added at" in screen.text and " s: door opened" in screen.text, "first marker added")
        _wait(lambda: screen.device_time_s() >= 15, "live view at 15 s")
        os.write(master, b"mjunk")
        _wait(lambda: "marker> junk_" in screen.text, "the second draft")
        os.write(master, b"\x1b")  # Esc: cancelled
        _wait(lambda: "marker cancelled" in screen.text, "the draft cancelled")
        os.write(master, "mHVAC 22 °Cx\x7f".encode())  # Backspace takes the x back
        _wait(lambda: "marker> HVAC 22 °C_" in screen.text, "the third draft")
        os.write(master, b"\r")
        _wait(lambda: " s: HVAC 22 °C" in screen.text, "second marker added")
        os.write(master, b"m\r")
        _wait(lambda: "marker not added: marker text is empty" in screen.text, "the empty marker refused")
        os.write(master, b"\x03")  # Ctrl-C on the terminal: the recording ends, everything written
        assert process.wait(DEADLINE_S) == 0, process.stderr.read().decode()
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        process.stderr.close()
        after = termios.tcgetattr(slave)
        os.close(slave)
        os.close(master)
    assert after == before  # cbreak mode undone: echo and line editing back
    found = markers(out)
    assert [text for _, text in found] == ["door opened", "HVAC 22 °C"]
    (t1, _), (t2, _) = found
    assert 5.0 <= t1 < 15.0 <= t2 <= read_recording(out).end_time_s  # device times, in order


def _recorded_s(out) -> float:
    try:
        return read_recording(out, warn=lambda _: None).end_time_s
    except RecordingError:  # not a complete segment yet
        return -1.0


def test_with_no_live_each_line_on_stdin_is_a_marker(tmp_path):
    out = tmp_path / "lines.tdms"
    master, slave = _pty()
    process = subprocess.Popen([str(TCM), "record", "--port", PORT, "--out", str(out), "--duration", "30",
                                "--no-live"], stdin=slave, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    try:
        for at_s, line in ((5.0, "door opened\n"), (15.0, "seat heating on\n"), (20.0, "\n")):
            _wait(lambda: out.exists() and _recorded_s(out) >= at_s, f"{at_s} s recorded")
            os.write(master, line.encode())
        stdout, stderr = process.communicate(timeout=DEADLINE_S)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
        os.close(slave)
        os.close(master)
    assert process.returncode == 0, stderr
    assert "tcm: marker not added: marker text is empty" in stderr.decode()
    found = markers(out)
    assert [text for _, text in found] == ["door opened", "seat heating on"]
    assert [f"marker at {t:,.1f} s: {text}" for t, text in found] == [
        line for line in stdout.decode().splitlines() if line.startswith("marker at")]
    (t1, _), (t2, _) = found
    assert 5.0 <= t1 < 15.0 <= t2 <= 30.0
