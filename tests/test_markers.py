"""Markers: added from another thread while the real recorder records the virtual manikin, written
to the TDMS group Markers as they come, read back, kept by a cut file, by tcm evaluate and by
tcm export (docs/tdms-layout.md, "Markers")."""
import csv
import threading
import time

import numpy as np
import pytest
from nptdms import TdmsFile

from host.link.open import open_port
from host.link.session import Session
from host.recording.markers import MAX_MARKER_CHARS, MarkerError, MarkerQueue, marker_text
from host.recording.recorder import Recorder, Settings
from host.tdms import layout
from host.tdms.reader import LEAD_IN, markers, read_recording
from tests.host_helpers import tcm_here

DEADLINE_S = 60.0
TEXTS = ("door opened", "HVAC to 22 °C | fan <3>, \"auto\"", "seat heating *on*")


def _wait(condition, what: str) -> None:
    end = time.monotonic() + DEADLINE_S
    while not condition():
        if time.monotonic() > end:
            raise AssertionError(f"no {what} within {DEADLINE_S:.0f} s")
        time.sleep(0.01)


@pytest.fixture(scope="module")
def marked(tmp_path_factory):
    """A 30 s heat-up (device time) with three markers from another thread at about 5, 15 and 25 s,
    and one given an explicit time; what add_marker returned; and the recorder (ended)."""
    out = tmp_path_factory.mktemp("markers") / "marked.tdms"
    device = open_port("sim://heatup?speed=20", default_speed="max")
    recorder = Recorder(Session(device), out, Settings(clo=1.0, met=1.1, duration_s=30.0))
    stamped = []

    def operator():
        for at_s, text in zip((5.0, 15.0, 25.0), TEXTS):
            _wait(lambda: recorder.live.t_s >= at_s, f"row at {at_s} s")
            stamped.append((recorder.add_marker(text + "\n"), text))
        stamped.append((recorder.add_marker("noted later", t_s=2.5), "noted later"))

    thread = threading.Thread(target=operator, daemon=True)
    thread.start()
    try:
        result = recorder.run()
    finally:
        device.close()
    thread.join(DEADLINE_S)
    assert result.end_reason == "duration"
    return out, stamped, recorder


def test_markers_are_written_at_the_device_time_of_the_latest_row(marked):
    out, stamped, recorder = marked
    assert [text for _, text in stamped] == [*TEXTS, "noted later"]
    f = TdmsFile.read(out)
    group = f[layout.MARKERS]
    assert [c.name for c in group.channels()] == [layout.TIME, layout.MARKER_TEXT]
    assert list(group[layout.MARKER_TEXT][:]) == [*TEXTS, "noted later"]  # as typed, the line end trimmed
    np.testing.assert_array_equal(group[layout.TIME][:], [t for t, _ in stamped])
    assert layout.GROUP_GRID_PROPERTY not in group.properties
    assert not any("wf_increment" in c.properties for c in group.channels())
    # the time of a row: each stamp is a Time of the fast or slow group, and they come in order
    rows = np.concatenate([f[layout.VELOCITY][layout.TIME][:], f[layout.OPERATIVE_TEMPERATURE][layout.TIME][:]])
    times = [t for t, _ in stamped[:3]]
    assert all(np.isin(times, rows)) and times == sorted(times)
    assert [5.0 <= t for t in times] == [True] * 3 and times[2] <= 30.0
    assert markers(out) == read_recording(out).markers == stamped
    assert recorder.live.markers == stamped


@pytest.mark.parametrize("text, message", [
    ("", "empty"), ("  \n", "empty"), ("x" * (MAX_MARKER_CHARS + 1), f"at most {MAX_MARKER_CHARS}"),
    ("two\nlines", "control character"), ("\x1b[2J", "control character"),
])
def test_bad_marker_text_is_refused_in_one_line(text, message):
    with pytest.raises(MarkerError, match=message) as exc:
        marker_text(text)
    assert "\n" not in str(exc.value)


def test_marker_text_is_kept_as_typed():
    assert marker_text("  spaced  out \r\n") == "  spaced  out "
    assert marker_text("x" * MAX_MARKER_CHARS) == "x" * MAX_MARKER_CHARS


def test_a_marker_after_the_end_or_at_no_time_is_refused(marked):
    _, _, recorder = marked
    with pytest.raises(MarkerError, match="ended"):
        recorder.add_marker("too late")
    with pytest.raises(MarkerError, match="not a device time"):
        MarkerQueue().put(float("nan"), "x")


def test_a_cut_file_keeps_the_markers_already_written(marked, tmp_path):
    """Markers go out with the next segment of data (about one a second of wall time): a file cut
    inside any segment still reads every marker of the segments before it (with the cut warning)."""
    out, stamped, _ = marked
    data = out.read_bytes()
    ends, position = [], 0
    while position < len(data):
        position += LEAD_IN.size + LEAD_IN.unpack_from(data, position)[3]
        ends.append(position)
    kept = []
    for end in ends[2:]:  # inside the second segment (the first with data) and every one after
        cut = tmp_path / "cut.tdms"
        cut.write_bytes(data[:end - 20])
        warnings = []
        rec = read_recording(cut, warn=warnings.append)
        assert len(warnings) == 1
        assert rec.markers == stamped[:len(rec.markers)] == markers(cut)
        kept.append(len(rec.markers))
    assert kept == sorted(kept) and 0 < max(kept) and min(kept) < len(stamped), kept


def test_evaluate_and_export_keep_the_markers(marked, tmp_path):
    import pyarrow.parquet as pq

    out, stamped, _ = marked
    evaluated = tmp_path / "evaluated.tdms"
    assert tcm_here("evaluate", out, "--out", evaluated, "--clo", "0.7")[0] == 0
    assert markers(evaluated) == stamped
    assert tcm_here("export", out, "--to", "csv", "--out", tmp_path / "csv")[0] == 0
    with open(tmp_path / "csv" / "Markers.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["Time [s]", "Text"]
    assert [(float(t), text) for t, text in rows[1:]] == stamped  # float64 round trip, text as typed
    assert "channel,Markers,Text,description," in (tmp_path / "csv" / "properties.csv").read_text(encoding="utf-8")
    assert tcm_here("export", out, "--to", "parquet", "--out", tmp_path / "pq")[0] == 0
    table = pq.read_table(tmp_path / "pq" / "Markers.parquet")
    assert table.column_names == ["Time [s]", "Text"]
    assert list(zip(table.column(0).to_pylist(), table.column(1).to_pylist())) == stamped


def test_the_report_lists_the_markers_literally(marked, tmp_path):
    """report.md and compare.md: a Markers table whose text is Markdown-literal ("|", "<", "*" of
    the second marker escaped, host/analysis/markdown.py); the PNGs are drawn with the lines."""
    out, stamped, _ = marked
    code, _, stderr = tcm_here("report", out, "--out", tmp_path / "report")
    assert code == 0, stderr
    report = (tmp_path / "report" / "report.md").read_text(encoding="utf-8")
    assert "## Markers" in report
    assert r"| HVAC to 22 °C \| fan \<3\>, \"auto\" |".replace(r"\"", '"') in report
    assert f"| {stamped[0][0]:,.1f} | door opened |" in report


def test_compare_lists_the_markers_of_both_sources(marked, tmp_path):
    out, stamped, _ = marked
    code, _, stderr = tcm_here("compare", out, out, "--out", tmp_path / "compare")
    assert code == 0, stderr
    compare = (tmp_path / "compare" / "compare.md").read_text(encoding="utf-8")
    assert f"| {stamped[2][0]:,.1f} | simulation | seat heating \\*on\\* |" in compare
