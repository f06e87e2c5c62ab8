"""`tcm record` replaying long captures through capture:// to TDMS with comfort values.

For 1 hour and 10 hours of manikin data: frames per second and the peak RSS of the `tcm` process.
The pipeline streams, so the peak RSS of the two should be about the same.
"""
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from bench.manikin_capture import write_capture  # noqa: E402

TCM = Path(sys.executable).with_name("tcm")
PEAK_RSS = ("import resource, subprocess, sys; r = subprocess.run(sys.argv[1:], capture_output=True); "
            "sys.stderr.write(r.stderr.decode()); "
            "print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")


def run(capture, out):
    start = time.perf_counter()
    result = subprocess.run([sys.executable, "-c", PEAK_RSS, str(TCM), "record", "--port", f"capture://{capture}",
                             "--out", str(out), "--no-live", "--force"], capture_output=True, text=True)
    seconds = time.perf_counter() - start
    code, rss_kb = result.stdout.split()
    if code != "0":
        raise SystemExit(f"tcm record failed: {result.stderr}")
    return seconds, int(rss_kb) / 1024


def main():
    with tempfile.TemporaryDirectory() as folder:
        for hours in (1, 10):
            capture = Path(folder) / f"{hours}h.raw"
            frames = write_capture(capture, hours)
            seconds, rss_mb = run(capture, Path(folder) / f"{hours}h.tdms")
            print(f"{hours:3d} h: {frames:9,} frames in {seconds:6.1f} s = {frames / seconds:9,.0f} frames/s "
                  f"({hours * 3600 / seconds:6.0f} x real time), peak RSS {rss_mb:6.1f} MB, "
                  f"TDMS {os.path.getsize(Path(folder) / f'{hours}h.tdms') / 1e6:.1f} MB")
            capture.unlink()


if __name__ == "__main__":
    main()
