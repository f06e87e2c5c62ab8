"""One ``--port`` for every source of bytes; the rest of the host only sees a ``Port``.

- a serial device path (``/dev/ttyACM0``, ``COM3``) or any pyserial URL (``loop://``,
  ``socket://host:port``): pyserial;
- ``auto``: the first port that looks like a manikin (``host.ports.discovery``);
- ``sim://SCENARIO?...`` and ``cfd://DIR?...``: a virtual device on a pty, opened with pyserial
  like a real port (``host.ports.virtual``);
- ``capture://FILE``: the bytes of a raw capture, as fast as they are read.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path

import serial

from host.errors import BadInput

READ_TIMEOUT_S = 0.1


class Port(ABC):
    """A byte stream to and from a device: ``read``, ``write``, ``close``.

    ``read`` returns what has arrived (waiting up to READ_TIMEOUT_S for the first byte) and
    raises ``DeviceLost`` when the device is gone; ``b""`` means nothing arrived yet.
    ``exhausted`` is True when a finite source (a capture) has no more bytes.
    """

    name: str = ""
    exhausted: bool = False
    answers_commands: bool = True
    virtual = None  # the PtyDevice behind sim:// and cfd://

    @abstractmethod
    def read(self) -> bytes:
        """See the class docstring."""

    @abstractmethod
    def write(self, data: bytes) -> None:
        """See the class docstring."""

    @abstractmethod
    def close(self) -> None:
        """See the class docstring."""

    def loss_reason(self, exc: Exception) -> tuple[str, bool]:
        """Why the port vanished, and whether it was bad input (a virtual device refusing its
        options) rather than a run failure."""
        return str(exc), False


class DeviceLost(Exception):
    """The port vanished (unplugged device, ended virtual device)."""


class SerialPort(Port):
    """A pyserial port; a vanished device shows as SerialException or a plain OSError."""

    def __init__(self, link: serial.SerialBase, name: str, virtual=None):
        self._link = link
        self.name = name
        self.virtual = virtual

    def read(self) -> bytes:
        try:
            waiting = self._link.in_waiting
            return self._link.read(waiting or 1)
        except (serial.SerialException, OSError) as exc:
            raise DeviceLost(str(exc) or type(exc).__name__) from exc

    def write(self, data: bytes) -> None:
        try:
            self._link.write(data)
        except (serial.SerialException, OSError) as exc:
            raise DeviceLost(str(exc) or type(exc).__name__) from exc

    def close(self) -> None:
        try:
            self._link.close()
        except (serial.SerialException, OSError):
            pass
        if self.virtual is not None:
            self.virtual.stop()

    def loss_reason(self, exc: Exception) -> tuple[str, bool]:
        if self.virtual is None:
            return str(exc), False
        code = self.virtual.exit_code(wait_s=1.0)
        said = self.virtual.stderr_tail(lines=1)
        if code is None:
            return str(exc), False
        return f"the virtual device exited with code {code}" + (f": {said}" if said else ""), code == 2


class CapturePort(Port):
    """Replays a raw capture file; writes (commands) are accepted and dropped."""

    CHUNK = 1 << 16
    answers_commands = False

    def __init__(self, path: Path):
        self.name = f"capture://{path}"
        try:
            self._file = open(path, "rb")
        except OSError as exc:
            raise BadInput(f"cannot open capture {path}: {exc.strerror or exc}") from exc

    def read(self) -> bytes:
        data = self._file.read(self.CHUNK)
        if not data:
            self.exhausted = True
        return data

    def write(self, data: bytes) -> None:
        pass

    def close(self) -> None:
        self._file.close()


def posix_pty():
    """The pty module of virtual devices; BadInput on a system without pseudo-terminals."""
    try:
        from host.ports import pty_device
    except ImportError as exc:  # Windows: no pty/termios
        raise BadInput("virtual devices (sim://, cfd://) need a POSIX system such as Linux or macOS") from exc
    return pty_device


def open_port(url: str, *, default_speed: str = "max") -> Port:
    """Open ``url`` (see the module docstring); BadInput for an unknown or busy port."""
    if url.startswith("capture://"):
        return CapturePort(Path(url[len("capture://"):]))
    if url.startswith(("sim://", "cfd://")):
        from host.ports import virtual

        pty_device = posix_pty()

        argv, env = virtual.command_for(url, default_speed)
        device = pty_device.PtyDevice(argv, env=env, name=url.split(":", 1)[0])
        try:
            link = serial.Serial(device.path, timeout=READ_TIMEOUT_S, write_timeout=5)
        except (serial.SerialException, OSError) as exc:
            device.stop()
            raise BadInput(f"cannot open the virtual device of {url}: {exc}") from exc
        return SerialPort(link, url, virtual=device)
    if url == "auto":
        from host.ports import discovery

        url = discovery.find_manikin()
    try:
        # exclusive: a port another program holds is refused as busy instead of shared
        link = serial.serial_for_url(url, timeout=READ_TIMEOUT_S, write_timeout=5, exclusive=True)
    except (serial.SerialException, OSError, ValueError) as exc:
        reason = str(exc)
        if "exclusively lock" in reason or "Errno 16" in reason or "busy" in reason.lower():
            raise BadInput(f"port {url} is busy (another program has it open)") from exc
        raise BadInput(f"cannot open port {url}: {reason}") from exc
    return SerialPort(link, url)
