"""Files every TDMS reader gets right: units as DIAdem/LabVIEW write them, descriptions and value
labels from the layout table, waveform properties only where they are true, grid segments in the
root, cut-off files read to their last complete row, and files of earlier versions still read."""
import json

import numpy as np
import pytest
from nptdms import ChannelObject, GroupObject, RootObject, TdmsFile, TdmsWriter

from host.analysis.report import grid_text, markdown, summarize
from host.tdms import layout
from host.tdms.reader import LEAD_IN, RecordingError, read_recording
from tests.host_helpers import EXAMPLE_CFD, tcm, tcm_here
from tests.tdms_check import tdms_problems


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """The example export: the flow development (0.1 s / 1 s steps to 10 s) and the velocity-freeze
    phase (20 s steps) to 3600 s, i.e. two grid segments per group, in several TDMS segments."""
    out = tmp_path_factory.mktemp("tdms") / "sim.tdms"
    result = tcm("replay", EXAMPLE_CFD, "--out", out)
    assert result.returncode == 0, result.stderr
    return out


def test_every_channel_is_described_from_the_layout_table(recording):
    f = TdmsFile.read(recording)
    for group in f.groups():
        for channel in group.channels():
            dtype, expected = layout.channel_properties(group.name, channel.name)
            assert {k: channel.properties[k] for k in expected} == expected, (group.name, channel.name)
    assert f[layout.AIR_TEMPERATURE]["Forehead"].properties["unit_string"] == "°C"
    assert f[layout.COMFORT]["Vertical temperature difference"].properties["unit_string"] == "K"
    assert f[layout.VELOCITY_STATUS]["Forehead"].properties["value_labels"].startswith("0=ok;1=fault;2=not ready;3=frozen")
    bits = f[layout.COMFORT]["Applicability flags"].properties["bits"]
    assert bits.startswith("0=air temperature outside 10-30 °C;") and "9=operative temperature drifts" in bits
    assert f[layout.COMFORT]["Category PMV"].properties["value_labels"] == layout.CATEGORY_LABELS
    assert f[layout.VELOCITY_STATUS]["Forehead"].data_type.__name__ == "Uint8"


def test_every_coded_comfort_flag_has_words():
    from comfort import flags

    assert set(flags.FLAG_MEANINGS) == set(flags.FLAG_NAMES)


def test_the_check_over_written_files_finds_what_is_wrong(tmp_path):
    """tests/tdms_check.py, which runs after every test, on a file that breaks both rules."""
    path = tmp_path / "bad.tdms"
    t = np.arange(5.0)
    with TdmsWriter(str(path)) as w:
        w.write_segment([RootObject({}), GroupObject("G", {layout.GROUP_GRID_PROPERTY: "0:1"}),
                         ChannelObject("G", layout.TIME, t, {"unit_string": "s", "description": "time"}),
                         ChannelObject("G", "x", t, {"wf_increment": 0.5, "wf_start_offset": 0.0})])
    problems = tdms_problems(path)
    path.unlink()
    assert any("no unit_string" in p for p in problems) and any("no description" in p for p in problems)
    assert any("time_track()" in p for p in problems)


def _cut(data: bytes, offset: int, folder):
    path = folder / "cut.tdms"
    path.write_bytes(data[:offset])
    return path


def _segment_ends(data: bytes) -> list[int]:
    ends, position = [], 0
    while position < len(data):
        position += LEAD_IN.size + LEAD_IN.unpack_from(data, position)[3]
        ends.append(position)
    return ends


def test_a_file_cut_anywhere_reads_to_its_last_complete_row(recording, tmp_path):
    """Cut at 150 offsets spread over the file (and inside the first lead-in): every read gives
    each group's rows as a prefix of the whole file's, value for value, with one warning line.
    Data are written channel after channel in a segment (npTDMS), so a row of a group is complete
    once the group's last channel holds it: a file cut after its first data segment always reads."""
    data = recording.read_bytes()
    whole = read_recording(recording)
    assert whole.damage is None
    first_data_end = _segment_ends(data)[1]
    offsets = sorted(set(np.linspace(1, len(data) - 1, 150).astype(int)) | {10, 27, 29, 100})
    read = 0
    for offset in offsets:
        warnings = []
        try:
            rec = read_recording(_cut(data, offset, tmp_path), warn=warnings.append)
        except RecordingError as exc:  # nothing complete yet: one line naming the file
            assert offset < first_data_end, offset
            assert "cut.tdms" in str(exc) and "\n" not in str(exc)
            continue
        read += 1
        assert len(warnings) == 1 and "cut.tdms is cut off" in warnings[0], warnings
        for name, group in rec.groups.items():
            full = whole[name]
            n = group.time.size
            np.testing.assert_array_equal(group.time, full.time[:n])
            for channel, values in group.channels.items():
                assert values.size == n
                np.testing.assert_array_equal(values, full[channel][:n])
    (tmp_path / "cut.tdms").unlink()
    assert read >= sum(offset >= first_data_end for offset in offsets) > 50


def test_every_command_reads_a_cut_file_with_one_warning(recording, tmp_path):
    data = recording.read_bytes()
    cut = tmp_path / "cut.tdms"
    cut.write_bytes(data[: int(len(data) * 0.7)])
    runs = {
        "report": ("report", cut, "--out", tmp_path / "report"),
        "evaluate": ("evaluate", cut, "--out", tmp_path / "evaluated.tdms"),
        "compare": ("compare", recording, cut, "--out", tmp_path / "compare"),
        "export": ("export", cut, "--to", "csv", "--out", tmp_path / "csv"),
    }
    for name, args in runs.items():
        code, _, stderr = tcm_here(*args)
        assert code == 0, (name, stderr)
        warnings = [line for line in stderr.splitlines() if line.startswith("tcm: warning:")]
        assert len(warnings) == 1 and "cut.tdms is cut off" in warnings[0], (name, stderr)
    assert "damaged file" in (tmp_path / "report" / "report.md").read_text()
    cut.unlink()


def test_files_of_earlier_versions_still_read(recording, tmp_path):
    """Temperatures in "C" and rates as rate_fast_hz/rate_slow_hz, as files before this version
    were written: every reader takes "C" as °C (compare and report get units from the reader);
    the report states the rates; evaluate writes °C."""
    old = tmp_path / "old.tdms"
    f = TdmsFile.read(recording)
    root = {k: v for k, v in f.properties.items() if not k.startswith("grid")}
    root.update(rate_fast_hz=10.0, rate_slow_hz=1.0)
    objects = [RootObject(root)]
    for group in f.groups():
        objects.append(GroupObject(group.name, {}))
        for channel in group.channels():
            props = {k: v for k, v in channel.properties.items() if k != "description"}
            if props.get("unit_string") == "°C":
                props["unit_string"] = "C"
            objects.append(ChannelObject(group.name, channel.name, channel[:], props))
    with TdmsWriter(str(old)) as w:
        w.write_segment(objects)
    rec = read_recording(old)
    assert rec[layout.AIR_TEMPERATURE].unit("Forehead") == "°C"
    assert grid_text(rec) == "sample grids fast 10.0 Hz; slow 1.0 Hz"  # the report's line of them
    code, _, stderr = tcm_here("evaluate", old, "--out", tmp_path / "new.tdms")
    assert code == 0, stderr
    new = TdmsFile.read(tmp_path / "new.tdms")
    assert new[layout.THERMOCOUPLES]["Forehead"].properties["unit_string"] == "°C"
    old.unlink()


def test_grid_text_round_trips():
    segments = [(0.1, 0.1), (20.0, 20.0)]
    assert layout.parse_grid(layout.format_grid(segments)) == segments
    assert layout.parse_grid("junk") == []


def test_the_writer_finds_grid_segments_from_the_data():
    from host.tdms.sink import GridSegments

    grid = GridSegments()
    grid.add(np.arange(1, 101) * 0.1)  # 0.1 .. 10.0 s
    grid.add(np.array([10.1, 10.2]))
    grid.add(np.arange(1, 5) * 20.0)  # the freeze phase from 20 s
    assert [(round(s, 9), round(p, 9)) for s, p in grid.as_pairs()] == [(0.1, 0.1), (20.0, 20.0)]
    assert grid.waveform() is None
    one = GridSegments()
    one.add(1e4 + np.arange(36000) * 0.1)
    offset, increment = one.waveform()
    assert offset == 1e4 and increment == pytest.approx(0.1, rel=1e-12)


def test_a_fast_source_writes_segments_of_at_most_the_byte_limit(tmp_path):
    """However fast rows come (here 40 s of 1 kHz velocity in 0.1 s pieces, with no wall time for
    the timed flush), no data segment holds more than ``max_segment_bytes`` of data plus the last
    piece added, which the sink holds about three times while it writes it; the rows read back
    whole. Before the limit, everything after the first 1 s went into one segment (600 s cap)."""
    from datetime import datetime, timezone

    from host.tdms.reader import segment_ends
    from host.tdms.sink import TdmsSink

    limit, probes = 64 << 10, ["P1", "P2"]
    sink = TdmsSink(tmp_path / "fast.tdms", {"start_time": datetime.now(timezone.utc)},
                    {layout.VELOCITY: probes}, flush_every_s=1e9, max_segment_bytes=limit)
    t = np.arange(1, 40001) * 1e-3
    for piece in np.split(np.arange(t.size), 400):
        sink.add(layout.VELOCITY, t[piece], [np.sin(t[piece]), np.cos(t[piece])])
    sink.close({"end_reason": "end of stream"})
    piece_bytes = 100 * 8 * 3  # Time and two probes, float64
    path = tmp_path / "fast.tdms"
    with open(path, "rb") as f:
        sizes = [end - position for position, _, end in segment_ends(f, 0, path.stat().st_size)]
    assert len(sizes) > 40 * 8 * 3 * 1000 // (limit + piece_bytes), sizes
    overhead = 4096  # lead-in, metadata and the channels' index
    assert max(sizes) <= limit + piece_bytes + overhead, sizes
    read = TdmsFile.read(path)[layout.VELOCITY]
    np.testing.assert_array_equal(read[layout.TIME][:], t)
    np.testing.assert_array_equal(read["P2"][:], np.cos(t))


def test_evaluate_keeps_the_layout_and_the_test_metadata(tmp_path):
    source = tmp_path / "meta.tdms"
    meta_file = tmp_path / "test.toml"
    meta_file.write_text('test_id = "HU-07"\nvehicle = "ID.3"\nseat = 2\nhvac = "auto 22 °C"\n')
    code, _, stderr = tcm_here("replay", EXAMPLE_CFD, "--out", source, "--duration", "20", "--meta-file", meta_file,
                               "--meta", "operator=J. Doe", "--meta", "seat=driver")
    assert code == 0, stderr
    rec = read_recording(source)
    assert rec.meta == {"test_id": "HU-07", "vehicle": "ID.3", "seat": "driver", "hvac": "auto 22 °C",
                        "operator": "J. Doe"}
    again = tmp_path / "again.tdms"
    assert tcm_here("evaluate", source, "--out", again, "--clo", "0.7")[0] == 0
    assert read_recording(again).meta == rec.meta
    assert "test: test_id HU-07; vehicle ID.3" in markdown(summarize(read_recording(again)))


@pytest.mark.parametrize("args, message", [
    (["--meta", "source=x"], "'source' is a root property the recorder writes"),
    (["--meta", "novalue"], "give KEY=VALUE"),
    (["--meta", "9lives=x"], "bad key '9lives'"),
    (["--meta-file", "{folder}/nested.toml"], "give one text, number or boolean per key"),
    (["--meta-file", "{folder}/broken.toml"], "not TOML"),
    (["--meta-file", "{folder}/none.toml"], "No such file"),
])
def test_bad_metadata_is_one_line_and_exit_2(tmp_path, args, message):
    (tmp_path / "nested.toml").write_text("[car]\nmodel = 'x'\n")
    (tmp_path / "broken.toml").write_text("key = \n")
    out = tmp_path / "x.tdms"
    code, _, stderr = tcm_here("replay", EXAMPLE_CFD, "--out", out, *[a.format(folder=tmp_path) for a in args])
    assert code == 2 and message in stderr, stderr
    assert len(stderr.strip().splitlines()) == 1 and not out.exists()


def test_export_round_trips_csv_and_parquet(recording, tmp_path):
    import csv

    import pyarrow.parquet as pq

    from host.analysis.export import split_column

    rec = read_recording(recording)
    assert tcm_here("export", recording, "--to", "csv", "--out", tmp_path / "csv")[0] == 0
    assert tcm_here("export", recording, "--to", "parquet", "--out", tmp_path / "pq")[0] == 0
    for name, group in rec.groups.items():
        with open(tmp_path / "csv" / f"{name}.csv", newline="") as f:
            rows = list(csv.reader(f))
        header, body = rows[0], np.array([[float(x) if x else np.nan for x in r] for r in rows[1:]])
        assert [split_column(h) for h in header] == [(layout.TIME, "s")] + [(n, group.unit(n)) for n in group.names]
        np.testing.assert_array_equal(body[:, 0], group.time)
        for i, channel in enumerate(group.names, start=1):  # float64 round trip: exact, NaN kept
            np.testing.assert_array_equal(body[:, i], group[channel])
        table = pq.read_table(tmp_path / "pq" / f"{name}.parquet")
        assert table.column_names == header
        for i, channel in enumerate(group.names, start=1):
            np.testing.assert_array_equal(table.column(i).to_numpy(), group[channel])
            meta = table.schema.field(i).metadata
            assert meta[b"channel"].decode() == channel
            assert json.loads(meta[b"unit_string"]) == group.unit(channel)
            assert json.loads(meta[b"description"]) == group.properties[channel]["description"]
        root = json.loads(table.schema.metadata[b"tdms_root_properties"])
        assert root["source"] == "simulation" and root["grid_fast"] == rec.prop("grid_fast")
    props = (tmp_path / "csv" / "properties.csv").read_text()
    assert "root,,,source,simulation" in props and "channel,Velocity,Forehead,unit_string,m/s" in props
    code, _, stderr = tcm_here("export", recording, "--to", "csv", "--out", tmp_path / "csv")
    assert code == 2 and "--force" in stderr
    assert tcm_here("export", recording, "--to", "xlsx", "--out", tmp_path / "x")[0] == 2
