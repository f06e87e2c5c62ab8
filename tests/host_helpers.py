"""Running the real `tcm` CLI in tests, and a tiny scripted peer on a pty for protocol failures."""
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TCM = Path(sys.executable).with_name("tcm")
EXAMPLE_CFD = ROOT / "examples" / "thermocab-heatup-cfd"


def tcm(*args, timeout=120, **kwargs):
    """Run `tcm ARGS...` as a user would; return the CompletedProcess."""
    return subprocess.run([str(TCM), *map(str, args)], capture_output=True, text=True, timeout=timeout,
                          cwd=kwargs.pop("cwd", ROOT), env=kwargs.pop("env", dict(os.environ)), **kwargs)
