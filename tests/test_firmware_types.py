"""Type check of firmware/ with mypy against the MicroPython rp2 stubs.

The stubs are installed once with ``pip install micropython-rp2-rpi-pico-stubs --target DIR``
into a cache folder (``$TCM_MPY_STUBS`` or ``.venv/mpy-stubs``) and used as mypy's typeshed, so
CPython's ``time`` or ``select`` stubs cannot hide MicroPython's API (firmware/mypy.ini).
"""
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.test_firmware_support import FIRMWARE, ROOT

STUBS_PACKAGE = "micropython-rp2-rpi-pico-stubs"


@pytest.fixture(scope="session")
def stubs() -> Path:
    target = Path(os.environ.get("TCM_MPY_STUBS", ROOT / ".venv" / "mpy-stubs"))
    if not (target / "machine.pyi").exists():
        proc = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", STUBS_PACKAGE,
                               "--target", str(target)], capture_output=True, text=True, timeout=300)
        if proc.returncode != 0 or not (target / "machine.pyi").exists():
            pytest.skip(f"cannot install {STUBS_PACKAGE}: {proc.stderr.strip()[-300:]}")
    return target


def test_firmware_type_checks_against_rp2_stubs(stubs, tmp_path):
    env = dict(os.environ, MYPYPATH=f"{stubs}{os.pathsep}{ROOT}")
    proc = subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(FIRMWARE / "mypy.ini"),
                           "--custom-typeshed-dir", str(stubs), "--cache-dir", str(tmp_path / "cache"),
                           "."], cwd=FIRMWARE, capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Success" in proc.stdout


def test_the_stubs_are_what_mypy_sees(stubs, tmp_path):
    # a wrong call into machine must be caught, or the check above proves nothing
    bad = tmp_path / "bad.py"
    bad.write_text("import machine\nmachine.I2C(0).readfrom_mem_into(0x48, 1)\n"
                   "import time\ntime.ticks_diff(1)\n")
    env = dict(os.environ, MYPYPATH=str(stubs))
    proc = subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(FIRMWARE / "mypy.ini"),
                           "--custom-typeshed-dir", str(stubs), "--cache-dir", str(tmp_path / "cache"),
                           str(bad)], capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 1
    assert "readfrom_mem_into" in proc.stdout and "ticks_diff" in proc.stdout
