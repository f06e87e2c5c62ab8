"""The firmware compiles for the RP2040 (mpy-cross -march=armv6m), `tcm firmware build` and
`deploy` produce what a board needs, and the device bytecode runs under the unix port."""
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from host.commands import firmware as fw
from host.errors import BadInput
from tests.test_firmware_support import FIRMWARE, ROOT, micropython

SOURCES = sorted(p for p in FIRMWARE.rglob("*.py")) + sorted(
    p for p in (ROOT / "protocol").glob("*.py") if p.name != "doc.py")


def mpy_cross() -> str:
    beside = Path(sys.executable).with_name("mpy-cross")
    return str(beside) if beside.exists() else "mpy-cross"


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_compiles_for_armv6m(path, tmp_path):
    out = tmp_path / "x.mpy"
    proc = subprocess.run([mpy_cross(), "-march=armv6m", "-o", str(out), str(path)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[:1] == b"M"


def test_build_command(tmp_path):
    out = tmp_path / "fw"
    result = CliRunner().invoke(fw.app, ["build", "--out", str(out)])
    assert result.exit_code == 0, result.output
    files = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert "main.py" in files and "app.mpy" in files and "boards/pico.mpy" in files
    assert {"protocol/codec.mpy", "protocol/framing.mpy", "drivers/max31856.mpy"} <= files
    assert not any(f.startswith("selftest") or f.endswith(".py") and f != "main.py" for f in files)
    again = CliRunner().invoke(fw.app, ["build", "--out", str(out)])
    assert isinstance(again.exception, BadInput)
    assert CliRunner().invoke(fw.app, ["build", "--out", str(out), "--force"]).exit_code == 0


def test_device_bytecode_runs_under_the_unix_port(tmp_path):
    out = tmp_path / "fw"
    fw.build_to(out)
    proc = subprocess.run([micropython(), "-X", "heapsize=192K", str(out / "main.py"), "--board", "sim",
                           "--speed", "max"], input=b"", capture_output=True, timeout=60,
                          env={"MICROPYPATH": str(out), "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr
    from protocol import codec
    msgs = codec.StreamDecoder().feed(proc.stdout)
    assert msgs[0].name == "HELLO" and msgs[0].fields["board"] == "sim"


def test_deploy_dry_run(tmp_path):
    out = tmp_path / "fw"
    fw.build_to(out)
    cfg = tmp_path / "config.json"
    cfg.write_text("{}")
    result = CliRunner().invoke(fw.app, ["deploy", "--port", "/dev/ttyACM0", "--build", str(out),
                                         "--config", str(cfg), "--dry-run"])
    assert result.exit_code == 0, result.output
    lines = result.output.strip().splitlines()
    assert all("connect /dev/ttyACM0" in line for line in lines)
    assert ":drivers" in lines[0] and ":boards" in lines[0]
    assert ":app.mpy" in lines[1] and ":main.py" in lines[1] and ":config.json" in lines[1]
    assert "boards/sim" not in result.output
    assert lines[-1].endswith("reset")
    bad = CliRunner().invoke(fw.app, ["deploy", "--port", "x", "--build", str(tmp_path)])
    assert isinstance(bad.exception, BadInput)
