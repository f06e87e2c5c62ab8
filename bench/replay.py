"""Benchmark: replay throughput of a large CFD export through the CFD shim.

    .venv/bin/python bench/replay.py [--export DIR] [--hours H] [--no-tcm]

Makes (or takes) a large synthetic export (tools/make_cfd_example.py --large: 10 s at 1 kHz for
all probes, then an H-hour velocity-freeze phase at 1 s; default H = 10), runs
``python -m tools.cfd_shim DIR --speed max`` on pipes, sends HELLO_REQ and START, reads
everything until END and reports frames per second, MB/s and the shim's peak RSS. Then (unless
``--no-tcm``, and when the host has ``tcm replay``) it times ``tcm replay DIR --out x.tdms``: the
whole host path, shim on a pty, frame reader, comfort engine and TDMS writer.
"""
from __future__ import annotations

import argparse
import os
import resource
import select
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from protocol import codec, constants as C  # noqa: E402
from tools.make_cfd_example import FLOW_END_S, write_export  # noqa: E402


def make_large(out: Path, hours: float) -> Path:
    return write_export(out, flow_dt=0.001, flow_slow_dt=0.001, coupling=1.0,
                        freeze_end=FLOW_END_S + 3600.0 * hours,
                        case="LARGE synthetic benchmark export (10 s at 1 kHz + %g h frozen at 1 s)" % hours)


def bench_shim(export: Path) -> dict:
    enc = codec.FrameEncoder()
    t_start = time.monotonic()
    p = subprocess.Popen([sys.executable, "-m", "tools.cfd_shim", str(export), "--speed", "max"], cwd=ROOT,
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    fd = p.stdout.fileno()
    # Wait for the boot HELLO (the shim validates the export first), then ask and start.
    first = os.read(fd, 65536)
    t_ready = time.monotonic()
    p.stdin.write(enc.frame_bytes(C.T_HELLO_REQ, ()) + enc.frame_bytes(C.T_START, ()))
    p.stdin.flush()
    n_bytes = len(first)
    n_frames = first.count(0)
    tail = b""
    t_last = t_ready
    while True:
        r, _, _ = select.select([fd], [], [], 2.0)
        if not r:
            break  # quiet: the export has ended (checked below)
        data = os.read(fd, 1 << 20)
        if not data:
            break
        t_last = time.monotonic()
        n_bytes += len(data)
        n_frames += data.count(0)
        tail = (tail + data)[-4096:]
    msgs = codec.StreamDecoder().feed(tail[tail.index(0) + 1:] if 0 in tail else tail)
    ended = any(m.type == C.T_END for m in msgs)
    p.stdin.close()
    p.wait(timeout=30)
    err = p.stderr.read().decode(errors="replace")
    rss_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    seconds = t_last - t_ready
    return {"ended": ended, "frames": n_frames, "bytes": n_bytes, "validate_s": t_ready - t_start,
            "stream_s": seconds, "frames_per_s": n_frames / seconds if seconds > 0 else float("nan"),
            "mb_per_s": n_bytes / seconds / 1e6 if seconds > 0 else float("nan"), "peak_rss_mb": rss_kb / 1024,
            "exit": p.returncode, "stderr": err.strip().splitlines()[-1:] if err else []}


def bench_tcm(export: Path, tmp: Path):
    tcm = shutil.which("tcm", path=str(ROOT / ".venv" / "bin")) or shutil.which("tcm")
    if not tcm:
        return None
    if subprocess.run([tcm, "replay", "--help"], capture_output=True).returncode != 0:
        return None
    import re
    out = tmp / "replay.tdms"
    t0 = time.monotonic()
    r = subprocess.run([tcm, "replay", str(export), "--out", str(out)], capture_output=True, text=True)
    seconds = time.monotonic() - t0
    m = re.search(r"([\d,]+) frames", r.stdout)
    frames = int(m.group(1).replace(",", "")) if m else 0
    # RUSAGE_CHILDREN: the largest of all waited-for descendants (tcm and its shim).
    rss_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return {"exit": r.returncode, "seconds": seconds, "frames": frames, "frames_per_s": frames / seconds,
            "peak_rss_mb": rss_mb, "tdms_mb": out.stat().st_size / 1e6 if out.exists() else 0.0,
            "stderr": r.stderr.strip()[-300:]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--export", type=Path, help="an existing export (default: make one in a temp dir)")
    ap.add_argument("--hours", type=float, default=10.0, help="length of the frozen phase of the made export")
    ap.add_argument("--no-tcm", dest="tcm", action="store_false", help="do not also time `tcm replay`")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="tcm-bench-") as tmp:
        tmp = Path(tmp)
        export = args.export
        if export is None:
            t0 = time.monotonic()
            export = make_large(tmp / "export", args.hours)
            size = sum(f.stat().st_size for f in export.rglob("*") if f.is_file())
            print("made %s: %.1f MB in %.1f s" % (export, size / 1e6, time.monotonic() - t0))
        res = bench_shim(export)
        print("cfd_shim --speed max: %d frames, %.1f MB in %.2f s (+ %.2f s validation): "
              "%.0f frames/s, %.2f MB/s, peak RSS %.1f MB, END seen: %s, exit %s"
              % (res["frames"], res["bytes"] / 1e6, res["stream_s"], res["validate_s"], res["frames_per_s"],
                 res["mb_per_s"], res["peak_rss_mb"], res["ended"], res["exit"]))
        if not res["ended"] or res["exit"] != 0:
            print("shim did not finish cleanly: %s" % res["stderr"], file=sys.stderr)
            return 1
        if args.tcm:
            t = bench_tcm(export, tmp)
            if t is None:
                print("tcm replay: not available yet (skipped)")
            else:
                print("tcm replay: exit %d, %d frames in %.2f s (with start-up and validation): %.0f frames/s,"
                      " peak RSS %.1f MB (largest process), TDMS %.1f MB %s"
                      % (t["exit"], t["frames"], t["seconds"], t["frames_per_s"], t["peak_rss_mb"], t["tdms_mb"],
                         t["stderr"]))
                if t["exit"] != 0:
                    return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
