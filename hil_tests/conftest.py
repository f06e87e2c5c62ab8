"""Fixtures of the HIL suite: firmware processes on ptys, the firmware's own default
configuration, the one 60-minute heat-up recording, and the armv6m bytecode build.

Every firmware process and pty a fixture opens is closed by its finalizer; a firmware that wrote a
traceback on stderr fails the test that ran it (main.py prints one for any internal error).
"""
from __future__ import annotations

import contextlib
import json
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from hil_tests import harness
from hil_tests.harness import Sim
from host.ports import virtual
from host.tdms_read import read_recording


def _check_stderr(sim: Sim) -> None:
    text = sim.close()
    assert "Traceback" not in text, f"the firmware crashed ({sim.url}):\n{text}"


@contextlib.contextmanager
def running(url: str | None = None, **kw):
    """A firmware process for a ``with`` block (module-scoped fixtures)."""
    sim = Sim(url, **kw)
    try:
        yield sim
    finally:
        _check_stderr(sim)


@pytest.fixture
def sim():
    """Factory: ``sim(url)`` starts the firmware of a ``sim://`` URL (speed=max unless given)."""
    opened = []

    def open_(url: str | None = None, **kw) -> Sim:
        s = Sim(url, **kw)
        opened.append(s)
        return s
    yield open_
    errors = []
    for s in opened:
        try:
            _check_stderr(s)
        except AssertionError as e:
            errors.append(str(e))
    assert not errors, "\n".join(errors)


@pytest.fixture(scope="session")
def firmware_defaults() -> dict:
    """The firmware's built-in configuration, as the firmware itself computes it (config.defaults()
    run by the MicroPython unix port with the sim:// environment)."""
    argv, env = virtual.sim_command("sim://steady")
    out = subprocess.run([argv[0], "-c", "import json, config; print(json.dumps(config.defaults()))"],
                         env=env, capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


# ---- the one long end-to-end run ----------------------------------------------------------------
HEATUP_URL = "sim://heatup?speed=max"
HEATUP_S = 3600


@dataclass
class Recorded:
    result: subprocess.CompletedProcess
    out: Path
    raw: Path
    rec: object  # host.tdms_read.Recording
    capture: harness.Stream
    reader: object  # FrameReader of the capture


@pytest.fixture(scope="session")
def heatup(tmp_path_factory) -> Recorded:
    """`tcm record --port sim://heatup?speed=max --duration 3600 --raw`: the whole 60-minute
    virtual heat-up, run once for the end-to-end and the memory tests."""
    d = tmp_path_factory.mktemp("heatup")
    out, raw = d / "heatup.tdms", d / "heatup.cap"
    result = harness.tcm("record", "--port", HEATUP_URL, "--out", out, "--duration", HEATUP_S,
                         "--no-live", "--raw", raw, timeout=240)
    assert result.returncode == 0, result.stderr
    capture, reader = harness.decode_capture(raw.read_bytes())
    return Recorded(result, out, raw, read_recording(out), capture, reader)


# ---- the exact device bytecode --------------------------------------------------------------------
@dataclass
class MpyBuild:
    root: Path  # holds firmware/ and protocol/ as .mpy files only
    how: str  # "tcm firmware build" or "mpy-cross -march=armv6m (fallback)"

    @property
    def micropypath(self) -> str:
        return f"{self.root / 'firmware'}:{self.root}"


def _mpy_cross_build(dest: Path) -> None:
    """What `tcm firmware build` does (until it exists): every firmware and protocol module
    compiled by mpy-cross for the RP2040's Cortex-M0+ (armv6m), bytecode only."""
    import shutil
    mpy_cross = Path(virtual.micropython_binary()).with_name("mpy-cross")
    cross = str(mpy_cross) if mpy_cross.exists() else shutil.which("mpy-cross")
    assert cross, "mpy-cross not installed"
    sources = [p for top in ("firmware", "protocol") for p in (harness.ROOT / top).rglob("*.py")
               if "vectors" not in p.parts and "__pycache__" not in p.parts]
    for src in sources:
        rel = src.relative_to(harness.ROOT)
        target = (dest / rel).with_suffix(".mpy")
        target.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run([cross, "-march=armv6m", "-o", str(target), "-s", str(rel), str(src)],
                       check=True, capture_output=True, timeout=60)


@pytest.fixture(scope="session")
def mpy_build(tmp_path_factory) -> MpyBuild:
    dest = tmp_path_factory.mktemp("mpy")
    try:
        from host.commands import firmware as fw_cmd  # the firmware author's `tcm firmware build`
    except ImportError:
        fw_cmd = None
    if fw_cmd is not None and hasattr(fw_cmd, "build"):
        result = harness.tcm("firmware", "build", "--out", dest, timeout=120)
        assert result.returncode == 0, result.stderr
        how = "tcm firmware build"
    else:
        _mpy_cross_build(dest)
        how = "mpy-cross -march=armv6m (fallback: host/commands/firmware.py not there yet)"
    assert not list(dest.rglob("*.py")), "the bytecode build must hold no source files"
    return MpyBuild(dest, how)
