"""The tool as a user installs it: the wheel in a fresh venv, used from a folder outside the checkout.

One test (the suite's longest: about a minute, scheduled first so that it runs beside the others):
build the wheel, install it with its dependencies into a new venv (pip takes them from the
registries or its cache), then from an empty temporary folder run `tcm demo --out ...`,
`tcm replay` of the packaged example, the packaged example campaign and `tcm firmware build`, and look at what they wrote.
"""
import os
import subprocess
import sys
import venv
from pathlib import Path

import pytest
from nptdms import TdmsFile

from tests.host_helpers import ROOT


def _run(argv, cwd, timeout=300, env=None):
    result = subprocess.run([str(a) for a in argv], cwd=cwd, capture_output=True, text=True, timeout=timeout,
                            env=env)
    assert result.returncode == 0, f"{argv}: exit {result.returncode}\n{result.stdout[-2000:]}\n{result.stderr[-2000:]}"
    return result


@pytest.mark.long
def test_the_wheel_installs_the_whole_tool(tmp_path):
    wheels = tmp_path / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "--wheel-dir", wheels, ROOT], cwd=tmp_path)
    wheel = next(wheels.glob("thermal_comfort_manikin-*.whl"))
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", python, "install", "--quiet", "--no-compile", wheel], cwd=tmp_path)
    tcm = env_dir / "bin" / "tcm"
    user = tmp_path / "user"  # an empty folder outside the checkout; no PYTHONPATH pointing into it
    user.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{env_dir / 'bin'}{os.pathsep}{env.get('PATH', '')}"

    installed = _run([python, "-c", "import host, protocol; print(host.__file__)"], cwd=user, env=env).stdout
    assert str(env_dir) in installed and str(ROOT) not in installed

    _run([tcm, "firmware", "build", "--out", "fw"], cwd=user, env=env)
    built = {p.relative_to(user / "fw").as_posix() for p in (user / "fw").rglob("*") if p.is_file()}
    assert {"main.py", "app.mpy", "sampler.mpy", "boards/pico.mpy", "protocol/codec.mpy"} <= built

    listed = _run([tcm, "examples"], cwd=user, env=env).stdout
    example = Path(next(line.split("\t")[1] for line in listed.splitlines()
                        if line.startswith("thermocab-heatup-cfd\t")))
    assert example.is_dir() and str(env_dir) in str(example)
    _run([tcm, "replay", example, "--out", "sim.tdms", "--duration", "60"], cwd=user, env=env)
    replayed = TdmsFile.read(user / "sim.tdms")
    assert replayed.properties["source"] == "simulation" and replayed["Velocity"]["Time"][-1] == pytest.approx(60.0)

    campaign = example.parent / "campaign-thermocab" / "campaign.toml"  # paths relative to the package data
    _run([tcm, "campaign", "run", campaign, "--out", "campaign", "--scheduler", "serial"], cwd=user, env=env)
    assert "| 1 | " in (user / "campaign" / "summary.md").read_text()

    _run([tcm, "demo", "--out", "demo"], cwd=user, env=env, timeout=600)
    demo = user / "demo"
    measured = TdmsFile.read(demo / "measurement.tdms")
    assert measured.properties["board"] == "sim" and measured.properties["end_reason"] == "duration"
    assert (demo / "compare" / "compare.md").read_text().startswith("#")
    assert (demo / "report-measurement" / "pmv_ppd.png").read_bytes()[:4] == b"\x89PNG"
