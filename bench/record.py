"""`tcm record` replaying long captures through capture:// to TDMS with comfort values.

For 1 hour and 10 hours of manikin data: frames per second and the peak RSS of the `tcm` process.
The pipeline streams, so the peak RSS of the two should be about the same.

Then the same recording with ``--dashboard`` and a client connected, against the run without,
in this benchmark run (issue 15: at least 90 %): headless Chromium (Debian's chromium and
chromedriver) showing the page, drawing on the same cores as the recorder. (A Bokeh client
session cannot stand in: the server signs its session ids, so only its own pages connect.)
Rates are counted from the moment the client has the page (the same moment in the run without):
device time recorded after it, over the wall time after it, so the client's start-up does not
flatter the ratio. Each variant runs ROUNDS times, alternately with a run without; the best
run of each counts (a shared machine only ever makes a run slower).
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


DASHBOARD_HOURS = 8  # long enough that the recording outlasts the measuring window
WINDOW_S = 15.0  # the rates are measured over this much wall time after the client has the page
START_S = 3.0  # and at least this long after the start
ROUNDS = 3


def recorded_s(path) -> float:
    """Device time in the file so far (complete segments)."""
    from host.dashboard.follow import TdmsFollower

    follower = TdmsFollower(path)
    follower.poll()
    return follower.end_time_s


class BrowserClient:
    """Headless Chromium showing the page (tests/browser.py)."""

    def __init__(self, url, folder, kind):
        from tests import browser

        self.kind = kind
        self.driver = browser.chromium(Path(folder) / "profile")
        self.driver.get(url)
        browser.wait_for(lambda: self.driver.execute_script(
            "return Bokeh.documents.length > 0 && Bokeh.documents[0].get_model_by_name('body_map') !== null"),
            120.0, what="the page")

    def close(self):
        self.driver.quit()


def dashboard_run(capture, out, folder, dashboard, start_s: float):
    """(device s recorded per wall s over WINDOW_S from ``start_s`` after the start, or from when
    the client has the page if later; that moment; the client's kind or None)."""
    argv = [str(TCM), "record", "--port", f"capture://{capture}", "--out", str(out), "--no-live", "--force"]
    start = time.perf_counter()
    p = subprocess.Popen(argv + (["--dashboard"] if dashboard else []), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    client = None
    try:
        if dashboard:
            client = BrowserClient(p.stdout.readline().split()[-1], folder, dashboard)
        begin = max(start_s, time.perf_counter() - start)
        time.sleep(max(0.0, start + begin - time.perf_counter()))
        t0, done0 = time.perf_counter(), recorded_s(out)
        time.sleep(WINDOW_S)
        t1, done1 = time.perf_counter(), recorded_s(out)
    finally:
        p.terminate()  # SIGTERM: the recorder writes what it has and ends
        _, err = p.communicate()
        if client is not None:
            client.close()
    if p.poll() not in (0, -15) or "(interrupted)" not in _:
        raise SystemExit(f"tcm record did not run through the window (make DASHBOARD_HOURS longer): {err}")
    return (done1 - done0) / (t1 - t0), begin, client.kind if client else None


CHROMIUM = "headless Chromium"


def compare_dashboard(folder):
    from tests import browser

    capture = Path(folder) / "dashboard.raw"
    write_capture(capture, DASHBOARD_HOURS)
    if not browser.have_chromium():
        print("dashboard: not measured (apt-get install chromium chromium-driver)")
        return
    kinds = [CHROMIUM]
    rates = {kind: [] for kind in [None] + kinds}
    start_s = START_S
    for _ in range(ROUNDS):
        for kind in kinds + [None]:  # the runs without are measured from the latest such moment
            rate, begin, _ = dashboard_run(capture, Path(folder) / "dashboard.tdms", folder, kind, start_s)
            start_s = max(start_s, begin)
            rates[kind].append(rate)
    capture.unlink()
    without = max(rates[None])
    print(f"dashboard: without {without:5.0f} x real time (runs " + ", ".join(f"{r:.0f}" for r in rates[None])
          + f"; over {WINDOW_S:.0f} s from {start_s:.1f} s after the start)")
    for kind in kinds:
        best = max(rates[kind])
        print(f"           with --dashboard and {kind} connected {best:5.0f} x real time = "
              f"{100 * best / without:5.1f} % (runs " + ", ".join(f"{r:.0f}" for r in rates[kind]) + ")")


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
        compare_dashboard(folder)


if __name__ == "__main__":
    main()
