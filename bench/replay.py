"""Benchmark: replaying a large CFD export through the whole host, in-process and on a pty.

    .venv/bin/python bench/replay.py [--export DIR] [--rows N] [--pty-seconds S]

Makes (or takes) a large synthetic export (tools/cfd/make_example.py: a flow development of
``N`` anemometer rows at 1 kHz with the thermal probes at 1 Hz, default N = 10**6, then a one-hour
velocity freeze at 1 s) and prints, in the same run:

- ``numpy.loadtxt`` of the same CSV files (the reference: reading the numbers and nothing else);
- ``tcm replay DIR`` end to end (the CFD shim in-process, frame reader, assembler, comfort
  engine, TDMS writer): frames/s and rows/s, and its ratio to ``numpy.loadtxt``;
- ``tcm record --port cfd://DIR?speed=max`` (the shim on a pty, the frames through the kernel)
  over the first ``S`` s of simulation time, frames/s;
- ``tcm replay`` of the OpenFOAM example (examples/openfoam-thermocab), rows/s.

The target of issue 12: at least 100,000 frames/s end to end for ``tcm replay``; of issue 25: its
time within 1.5x that of ``numpy.loadtxt``, with no more than 290 MB peak memory (the maximum
resident set, printed). Times are wall clock and CPU time of the processes (a shared machine
inflates wall time only: compare the ratios, and the rates per CPU second).
"""
from __future__ import annotations

import argparse
import io
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tools.cfd.make_example import write_export  # noqa: E402

FAST_DT_S = 0.001
FREEZE_S = 3600.0
OPENFOAM_CASE = ROOT / "examples" / "openfoam-thermocab"
LOADTXT_TARGET = 1.5  # tcm replay within this many times numpy.loadtxt's time (issue 25)


def make_large(out: Path, rows: int) -> Path:
    flow_s = rows * FAST_DT_S
    return write_export(out, flow_dt=FAST_DT_S, flow_slow_dt=1.0, flow_end=flow_s, coupling=1.0,
                        freeze_end=flow_s + FREEZE_S,
                        case="LARGE synthetic benchmark export (%d rows at 1 kHz + 1 h frozen at 1 s)" % rows)


def bench_loadtxt(export: Path) -> dict:
    """numpy.loadtxt of every data file of the export, comments and header skipped."""
    files = sorted(export.glob("*/*.csv"))
    t0, c0 = time.perf_counter(), time.process_time()
    rows = 0
    for path in files:
        with open(path, "rb") as fh:
            text = fh.read()
        header = next(i for i, line in enumerate(text.splitlines()) if line.strip() and not line.startswith(b"#"))
        rows += len(np.loadtxt(io.BytesIO(text), delimiter=",", skiprows=header + 1, ndmin=2))
    return {"rows": rows, "seconds": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
            "bytes": sum(p.stat().st_size for p in files)}


def _apart(function: str, path: Path, *counts: int):
    """``function(path, *counts)`` of this module in a process of its own, its result through
    JSON. This process stays small, so the peak resident set of each ``tcm`` it starts is that
    ``tcm``'s own: Linux counts the pages a child shares with its parent until it execs (the
    130 MB the reference read, here) in the child's peak."""
    code = (f"import json, sys; from pathlib import Path; from bench.replay import {function}; "
            f"print(json.dumps({function}(Path(sys.argv[1]), *map(int, sys.argv[2:])), default=str))")
    done = subprocess.run([sys.executable, "-c", code, str(path), *map(str, counts)], cwd=ROOT,
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout)


def _tcm() -> str:
    return shutil.which("tcm", path=str(ROOT / ".venv" / "bin")) or shutil.which("tcm") or "tcm"


def _run(argv) -> dict:
    """Run ``argv``; its exit code, wall and CPU seconds, frames (from its last line) and peak
    memory (the maximum resident set of the process and its children, MB)."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=out, stderr=err, cwd=ROOT)
        _, status, usage = os.wait4(proc.pid, 0)
        seconds = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read().decode(errors="replace"), err.read().decode(errors="replace")
    m = re.search(r"([\d,]+) frames", stdout)
    frames = int(m.group(1).replace(",", "")) if m else 0
    return {"exit": proc.returncode, "seconds": seconds, "frames": frames,
            "cpu_s": usage.ru_utime + usage.ru_stime, "peak_mb": usage.ru_maxrss / 1024.0,
            "stderr": stderr.strip().splitlines()[-1:] if proc.returncode else []}


def _rows_of(tdms: Path) -> int:
    from nptdms import TdmsFile

    f = TdmsFile.read(tdms)
    return len(f["Velocity"]["Time"]) + len(f["Thermocouples"]["Time"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--export", type=Path, help="an existing export (default: make one in a temp dir)")
    ap.add_argument("--rows", type=int, default=10**6, help="anemometer rows at 1 kHz of the made export")
    ap.add_argument("--pty-seconds", type=float, default=30.0, help="simulation time replayed over the pty")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="tcm-bench-") as tmp:
        tmp = Path(tmp)
        export = args.export
        if export is None:
            t0 = time.perf_counter()
            export = Path(_apart("make_large", tmp / "export", args.rows))
            print("made %s in %.1f s" % (export, time.perf_counter() - t0))
        ref = _apart("bench_loadtxt", export)
        print("numpy.loadtxt: %d lines, %.1f MB in %.2f s (CPU %.2f s): %.0f lines/s (%.0f per CPU second)"
              % (ref["rows"], ref["bytes"] / 1e6, ref["seconds"], ref["cpu_s"], ref["rows"] / ref["seconds"],
                 ref["rows"] / ref["cpu_s"]))
        out = tmp / "replay.tdms"
        r = _run([_tcm(), "replay", str(export), "--out", str(out)])
        if r["exit"]:
            print("tcm replay failed: %s" % r["stderr"], file=sys.stderr)
            return 1
        rows = _rows_of(out)
        print("tcm replay (in-process): %d frames, %d rows in %.2f s (CPU %.2f s): %.0f frames/s (%.0f per CPU second),"
              " %.0f rows/s; %.2f x the time of numpy.loadtxt (CPU: %.2f x; target %g x); peak memory %.0f MB"
              % (r["frames"], rows, r["seconds"], r["cpu_s"], r["frames"] / r["seconds"], r["frames"] / r["cpu_s"],
                 rows / r["seconds"], r["seconds"] / ref["seconds"], r["cpu_s"] / ref["cpu_s"], LOADTXT_TARGET,
                 r["peak_mb"]))
        p = _run([_tcm(), "record", "--port", "cfd://%s?speed=max" % export, "--out", str(tmp / "pty.tdms"),
                  "--duration", str(args.pty_seconds), "--no-live"])
        if p["exit"]:
            print("tcm record cfd:// failed: %s" % p["stderr"], file=sys.stderr)
            return 1
        print("tcm record --port cfd://...?speed=max (pty), first %g s: %d frames in %.2f s (CPU %.2f s incl. shim):"
              " %.0f frames/s (%.0f per CPU second); in-process is %.1f x faster"
              % (args.pty_seconds, p["frames"], p["seconds"], p["cpu_s"], p["frames"] / p["seconds"],
                 p["frames"] / p["cpu_s"], (r["frames"] / r["seconds"]) / (p["frames"] / p["seconds"])))
        o = _run([_tcm(), "replay", str(OPENFOAM_CASE), "--rh", "52.3", "--grid", "1s", "--out", str(tmp / "of.tdms")])
        if o["exit"]:
            print("tcm replay OpenFOAM failed: %s" % o["stderr"], file=sys.stderr)
            return 1
        rows = _rows_of(tmp / "of.tdms")
        print("tcm replay %s (OpenFOAM probes, --grid 1s): %d frames, %d rows in %.2f s (CPU %.2f s, start-up"
              " included): %.0f rows/s" % (OPENFOAM_CASE.relative_to(ROOT), o["frames"], rows, o["seconds"],
                                           o["cpu_s"], rows / o["seconds"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
