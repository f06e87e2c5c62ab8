"""The terminal view of a recording (host/recording/live.py) at 160x50, 80x24 and 12 rows, rendered
by rich into a recording Console: every line fits, whole items are dropped by priority, nothing
is cut in the middle of a value, and device names stay text (never markup); a tall terminal also
shows every thermocouple. And the faulty
channels by name, as the recorder finds them in the stream's per-channel status."""
import io
import time

import numpy as np
import pytest
from rich.console import Console

from host.link.open import open_port
from host.link.session import Session
from host.recording.live import plain_line, render
from host.recording.recorder import LiveState, Recorder, Settings

PROBES = ["Forehead", "Neck left", "Neck right", "Torso middle", "Abdomen left", "Abdomen right",
          "Lower leg left", "Lower leg right"]
SITES = ["[bold]cold foot[/bold]"] + [f"Site {i}" for i in range(1, 31)] + ["[red]warm head"]
NOW_S = time.mktime((2026, 12, 18, 14, 2, 11, 0, 0, -1))


def _state() -> LiveState:
    return LiveState(
        t_s=1234.5, duration_s=3600.0, probe_names=PROBES, v_m_s=np.linspace(0.05, 0.3, 8),
        ta_c=np.linspace(18, 24, 8), t_op_c=21.34, rh_pct=40.2, pmv=-0.52, ppd=10.6, dr_pct=np.linspace(3, 20, 8),
        tu_pct=np.linspace(10, 40, 8), tr_c=20.71, tc_names=SITES, tc_c=np.r_[15.0, np.full(30, 21.0), 30.0],
        out_path="runs/heatup-07.tdms", started_wall_s=NOW_S - 500, markers=[(100.0, "door [i]opened")],
        channel_faults={"Site 3": ("fault", 12.0), "Neck left": ("not ready", 40.0), "Site 7": ("fault", 50.0)},
        fault_flags=3, frames_per_s=118.4)


def _screen(width: int, height: int) -> list[str]:
    console = Console(width=width, height=height, record=True, file=io.StringIO(), color_system=None)
    console.print(render(_state(), None, width=width, height=height, now_s=NOW_S))
    lines = console.export_text().rstrip("\n").split("\n")
    assert len(lines) <= height and all(len(line) <= width for line in lines), lines
    assert "…" not in "".join(lines)  # nothing shortened at these sizes
    return lines


# every value of _state() as the view writes it; at each size each one is there whole or not at all
VALUES = ["1,234 s of 3,600 s", "0:08:20", "14:02:11", "PMV -0.52", "PPD 10.6 %", "operative 21.3 °C",
          "tr 20.7 °C", "RH 40.2 %", "TC min 15.0 °C ([bold]cold foot[/bold])", "mean 21.1 °C",
          "max 30.0 °C ([red]warm head)", "Site 3 (fault since 12 s)", "last marker 100.0 s: door [i]opened",
          "file runs/heatup-07.tdms", "frames/s 118"]


@pytest.mark.parametrize("width, height, must", [
    (160, 50, VALUES + ["Neck left (not ready since 40 s)", "Site 7 (fault since 50 s)", "Tu (%)",
                        "thermocouples (°C)", "Site 17                   21.0", "[red]warm head            30.0"]),
    (80, 24, VALUES[:9] + VALUES[10:13] + ["+2 more", "file runs/heatup-07.tdms", "Tu (%)", "Lower leg right"]),
    (80, 12, ["1,234 s of 3,600 s", "PMV -0.52", "tr 20.7 °C", "TC min 15.0 °C", "max 30.0 °C",
              "Tu max 40 % (Lower leg right)", "Site 3 (fault since 12 s)", "last marker 100.0 s"]),
])
def test_the_view_fits_and_keeps_what_matters(width, height, must):
    lines = _screen(width, height)
    text = "\n".join(lines)
    for value in must:
        assert value in text, (value, text)
    assert text.count("Lower leg right") >= 1
    if height >= 24:  # the probes' table, whole: every probe, every column
        rows = [line for line in lines if line.startswith(tuple(PROBES))]
        assert [r.split("  ")[0].strip() for r in rows] == PROBES
        assert all(len(r.split()) >= 5 for r in rows)


def test_a_value_is_never_cut_at_any_width():
    """From 40 to 200 columns, 8 to 50 rows: each value is in the view whole or absent (the
    numbers of a value never appear without the rest of it)."""
    for width in range(40, 201, 7):
        for height in (8, 12, 24, 50):
            console = Console(width=width, height=height, record=True, file=io.StringIO(), color_system=None)
            console.print(render(_state(), None, width=width, height=height, now_s=NOW_S))
            lines = console.export_text().rstrip("\n").split("\n")
            assert len(lines) <= height and all(len(line) <= width for line in lines), (width, height)
            text = "\n".join(lines)
            for value, part in (("1,234 s of 3,600 s", "3,600"), ("tr 20.7 °C", "20.7"), ("PPD 10.6 %", "10.6"),
                                ("mean 21.1 °C", "21.1"), ("frames/s 118", "118")):
                assert (value in text) == (part in text), (width, height, value)


def test_the_plain_line_stays_for_no_live():
    line = plain_line(_state())
    assert line.startswith("t=1234s op=21.3C rh=40.2% PMV=-0.52 PPD=10.6%") and "\n" not in line


def test_faulty_channels_are_named_from_the_stream(tmp_path):
    """sim:// thermocouple 5 reads open circuit from 5 s to 12 s (docs/firmware.md, fault
    injection): the live state names that channel with its status, from its first faulty row,
    and drops it once it reads again."""
    device = open_port("sim://heatup?speed=max&fault=tc_open:5@5-12", default_speed="max")
    recorder = Recorder(Session(device), tmp_path / "fault.tdms", Settings(clo=1.0, met=1.1, duration_s=20.0))

    seen = {}

    class Watch:
        def update(self, state):
            seen.update({name: fault for name, fault in state.channel_faults.items()})

    recorder.display = Watch()
    try:
        recorder.run()
    finally:
        device.close()
    name = recorder.live.tc_names[5]
    assert seen.pop(name) == ("fault", pytest.approx(5.5, abs=1.0))
    assert all(words == "not ready" and since_s < 2.0 for words, since_s in seen.values()), seen  # the
    # hygrometer's first, pipelined reading is not ready yet (docs/firmware.md)
    assert recorder.live.channel_faults == {}
