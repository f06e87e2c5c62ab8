"""Writing a recording to TDMS in batches (docs/tdms-layout.md).

Rows are buffered per group and written as one segment when at least ``min_data_s`` of data is
buffered and ``flush_every_s`` of wall time has passed since the last segment, or when the
buffer holds the data limit of the segment: ``min_data_s`` for the first (a file has data at
once, however fast the source), ``max_data_s`` after it (so a fast replay writes few, large
segments), or ``max_segment_bytes`` of data, whichever comes first (a segment is held in memory
about three times while it is written: the buffered rows, their channels joined, its bytes).
npTDMS repeats every channel's index in every segment (about 13 kB for a recording, 0.2 % of an
8 MB segment), so one segment per sample would make files several times larger and far slower
to read, and more small segments would leave a full disk less data. After a crash the file
holds everything up to the last segment; when the disk is full, the data of the segment that did
not fit go in halves of what is left, as long as they fit.

``progress`` (a callable returning root properties, e.g. the recording's counters and an
``end_reason`` of ``running``) is asked with each segment; what changed since the last segment
is written in it, so a file cut off by a crash or a full disk says what it had.

What the writer knows, it writes once, in the first segment: each channel's unit, description
and value labels (``host.tdms.layout.channel_properties``) and the caller's properties. What only
the whole file can tell, it writes last: the waveform properties (``wf_increment``,
``wf_start_offset``, ``wf_start_time``) go into the final segment, and only on the channels of a
group whose rows are evenly spaced from the first to the last (one grid segment), so npTDMS's
``time_track()`` equals ``Time`` wherever a reader finds them; a file cut short has none, and
its ``Time`` channels still hold every row's time. The grid segments themselves (start, period)
are found from the ``Time`` data and written as they change, as the group property ``grid`` and
the root properties of ``layout.GRID_PROPERTIES``. The groups of ``layout.UNGRIDDED_GROUPS`` (the
user's markers) are written like the others, in the same segments, but never get grid or
waveform properties.

Each segment goes to the file in one write of its complete bytes. When a write fails (a full
disk, or a data segment would not leave room for the final root properties: the size of what
``progress`` says, and a margin), the file is cut back to its last complete segment, so it stays
readable, the data of the segment go in halves of what is left as long as they fit, the sink
writes no more data, and ``WriteFailed`` tells the recorder, which ends the recording; the final
root properties are written in the room kept for them.
"""
from __future__ import annotations

import errno
import io
import os
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

from host.errors import WriteFailed
from host.tdms import layout
from host.version import SOFTWARE_VERSION

# the properties the writer owns: a copy of another file's channels (tcm evaluate) leaves them out
WRITER_PROPERTIES = ("unit_string", "description", "value_labels", "bits", "wf_start_time", "wf_start_offset",
                     "wf_increment", "wf_samples")
MAX_SEGMENT_BYTES = 8 << 20  # data of one segment at most (module docstring)
GRID_TOLERANCE = 1e-10  # a row is on its segment's grid within this, relative to its time (or the period)
FINAL_MARGIN_BYTES = 1024  # room kept free beyond the size of the counters (the final root properties)


def _utc64(moment: datetime) -> np.datetime64:
    """A timezone-aware datetime as a naive UTC datetime64 (TDMS timestamps are UTC)."""
    return np.datetime64(moment.astimezone(timezone.utc).replace(tzinfo=None), "us")


class GridSegments:
    """The grid segments of one group's ``Time``: runs of rows evenly spaced, found from the data."""

    def __init__(self):
        self.segments: list[list] = []  # [start_s, period_s (NaN while the segment has one row), rows]
        self._last_t = np.nan

    def add(self, t_s: np.ndarray) -> None:
        rest = np.asarray(t_s, dtype=np.float64)
        while rest.size:
            if not self.segments:
                self.segments.append([float(rest[0]), np.nan, 1])
                self._last_t, rest = float(rest[0]), rest[1:]
                continue
            segment = self.segments[-1]
            start, period, rows = segment
            if np.isnan(period):
                period = float(rest[0]) - self._last_t
                if not period > 0:  # not increasing: a segment of its own
                    self.segments.append([float(rest[0]), np.nan, 1])
                    self._last_t, rest = float(rest[0]), rest[1:]
                    continue
                segment[1] = period
            expected = start + period * np.arange(rows, rows + rest.size)
            off = np.abs(rest - expected) > GRID_TOLERANCE * np.maximum(np.abs(expected), period)
            k = int(np.argmax(off)) if off.any() else rest.size
            segment[2] += k
            if k:
                self._last_t = float(rest[k - 1])
            rest = rest[k:]
            if rest.size:
                self.segments.append([float(rest[0]), np.nan, 1])
                self._last_t, rest = float(rest[0]), rest[1:]

    def copy(self) -> "GridSegments":
        other = GridSegments()
        other.segments, other._last_t = [list(seg) for seg in self.segments], self._last_t
        return other

    def as_pairs(self) -> list[tuple[float, float]]:
        """(start_s, period_s) of each segment; the period of a one-row segment is NaN."""
        return [(start, period) for start, period, _ in self.segments]

    def waveform(self) -> tuple[float, float] | None:
        """(wf_start_offset, wf_increment) if every row is on one grid, else None."""
        if len(self.segments) != 1 or self.segments[0][2] < 2:
            return None
        start, _, rows = self.segments[0]
        return start, (self._last_t - start) / (rows - 1)


class TdmsSink:
    """Append-only writer of one recording.

    ``channels`` maps group -> [name] or [(name, properties)]: units, descriptions, value
    labels and the data type come from ``host.tdms.layout``; the given properties (such as a
    probe's body location) are written beside them with the channel's first segment.
    """

    def __init__(self, path: Path, root_properties: dict, channels: dict,
                 *, flush_every_s: float = 1.0, min_data_s: float = 1.0, max_data_s: float = 600.0,
                 max_segment_bytes: int = MAX_SEGMENT_BYTES, progress=None):
        self.path = Path(path)
        self._channels = {g: [(c, {}) if isinstance(c, str) else (c[0], c[1]) for c in chs]
                          for g, chs in channels.items()}
        self._start = _utc64(root_properties["start_time"])
        self._buffers: dict = {g: [] for g in channels}
        self._buffered_bytes = 0
        self._max_segment_bytes = max_segment_bytes
        self._started: set = set()
        self._grids = {g: GridSegments() for g in channels if g not in layout.UNGRIDDED_GROUPS}
        self._grid_written: dict = {}
        self._flush_every_s = flush_every_s
        self._min_data_s = min_data_s
        self._max_data_s = max_data_s
        self._limit_s = min_data_s  # the data limit of the next segment: min_data_s for the first
        self._progress = progress
        self._progress_written: dict = {}
        self._last_flush = time.monotonic()
        self.kept_s = 0.0  # device time up to which complete segments hold data
        self.failed: WriteFailed | None = None
        self._open_output()
        root = dict(root_properties, start_time=self._start)
        root.setdefault("software_version", SOFTWARE_VERSION)
        if progress is not None:
            self._progress_written = progress()
            root.update(self._progress_written)
        try:
            self._write([RootObject(properties=root)] + [GroupObject(g, properties={}) for g in channels])
        except WriteFailed:
            self._close_output()
            raise

    def _open_output(self) -> None:
        """Where the segments go: the file (``host.tdms.memory`` keeps them in memory instead, and
        overrides this, :meth:`_close_output` and :meth:`_write`)."""
        self._file = open(self.path, "wb", buffering=0)
        self._size = 0  # bytes of complete segments in the file
        self._segment = io.BytesIO()  # npTDMS writes a segment here; it goes to the file in one piece
        self._writer = TdmsWriter(self._segment)

    def _close_output(self) -> None:
        self._file.close()

    def _write(self, objects: list, until_s: float | None = None, keep_free: int = 0) -> None:
        """One segment, all of it or nothing: see the module docstring. With ``keep_free`` (bytes),
        a segment that would leave less free space on the file's disk is not written (as if the
        disk were full): the room for the final root properties after a full disk."""
        self._writer.write_segment(objects)
        data = memoryview(self._segment.getvalue())
        self._segment.seek(0)
        self._segment.truncate()
        try:
            if keep_free and hasattr(os, "statvfs"):  # POSIX; elsewhere the write itself tells
                disk = os.statvfs(self._file.fileno())
                if len(data) + keep_free > disk.f_bavail * disk.f_frsize:
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            while data:
                data = data[self._file.write(data):]
        except OSError as exc:
            os.ftruncate(self._file.fileno(), self._size)
            self._file.seek(self._size)
            self.failed = WriteFailed(self.path, exc)
            raise self.failed from exc
        self._size = self._file.tell()
        if until_s is not None:
            self.kept_s = max(self.kept_s, until_s)

    def add(self, group: str, t_s: np.ndarray, columns: list) -> None:
        """Append rows: ``columns`` holds one array per channel of the group, in order."""
        if len(t_s) == 0 or self.failed is not None:
            return
        t_s = np.asarray(t_s, dtype=np.float64)
        self._buffers[group].append((t_s, columns))
        self._buffered_bytes += t_s.nbytes + sum(np.asarray(c).nbytes for c in columns)
        self.maybe_flush()

    def _buffered_s(self, group: str) -> float:
        parts = self._buffers[group]
        return float(parts[-1][0][-1] - parts[0][0][0]) if parts else 0.0

    def maybe_flush(self) -> None:
        data_s = max(self._buffered_s(g) for g in self._buffers)
        waited = time.monotonic() - self._last_flush
        if (data_s >= self._limit_s or self._buffered_bytes >= self._max_segment_bytes
                or (data_s >= self._min_data_s and waited >= self._flush_every_s)):
            self.flush()

    def flush(self) -> None:
        """Write everything buffered as one segment. When the disk is full, as much of it as fits
        goes in smaller segments (halves of what is left, down to ``min_data_s`` of data), then
        WriteFailed is raised."""
        rows = {}
        for group, parts in self._buffers.items():
            if parts:
                rows[group] = (np.concatenate([p[0] for p in parts]),
                               [np.concatenate([np.asarray(p[1][i]) for p in parts])
                                for i in range(len(self._channels[group]))])
                self._buffers[group] = []
        self._buffered_bytes = 0
        try:
            if rows:
                self._write_rows(rows)
                self._limit_s = self._max_data_s  # the first segment small, the others as large as they come
        except WriteFailed as failure:
            if failure.disk_full:
                self._write_what_fits(rows)
            raise
        finally:
            self._last_flush = time.monotonic()

    def _write_rows(self, rows: dict) -> None:
        """One segment of ``rows`` (group -> (Time, columns)), leaving room on the disk for the
        final root properties; the sink's state moves on only once it is on the disk."""
        objects, until_s = [], None
        for group, (t_s, columns) in rows.items():
            if len(t_s):
                until_s = max(until_s or 0.0, float(t_s[-1]))
            objects.append(self._channel(group, layout.TIME, t_s, {}))
            for (name, extra), data in zip(self._channels[group], columns):
                objects.append(self._channel(group, name, data, extra))
        grids = {g: self._grids[g].copy() for g in rows if g in self._grids}
        for group, grid in grids.items():
            grid.add(rows[group][0])
        props = self._progress() if self._progress is not None else {}
        progress, written = self._progress_changes(props), dict(self._grid_written)
        try:
            self._write(self._grid_objects(progress, grids) + objects, until_s, self._final_room(props))
        except WriteFailed:
            self._grid_written = written
            raise
        self._grids.update(grids)
        self._progress_written.update(progress)
        self._started.update(rows)

    def _write_what_fits(self, rows: dict) -> None:
        """After a full disk: the rows in segments of half of what is left, as long as they fit."""
        start = min(float(t[0]) for t, _ in rows.values() if len(t))
        end = max(float(t[-1]) for t, _ in rows.values() if len(t))
        span = (end - start) / 2
        while span >= self._min_data_s:
            cut = start + span
            part = {g: (t[t <= cut], [c[t <= cut] for c in cols]) for g, (t, cols) in rows.items()}
            try:
                self._write_rows({g: r for g, r in part.items() if len(r[0])})
            except WriteFailed:
                span /= 2
                continue
            rows = {g: (t[t > cut], [c[t > cut] for c in cols]) for g, (t, cols) in rows.items()}
            start = cut
            span = (end - start) / 2

    @staticmethod
    def _final_room(props: dict) -> int:
        """Bytes to leave free for the final root properties: about the size of the counters
        ``props`` (``progress`` now)."""
        return FINAL_MARGIN_BYTES + sum(len(str(k)) + len(str(v)) + 16 for k, v in props.items())

    def _progress_changes(self, props: dict) -> dict:
        """The root properties of ``props`` (``progress`` now) that changed since the last segment
        written."""
        return {k: v for k, v in props.items() if self._progress_written.get(k) != v}

    def _channel(self, group: str, name: str, data: np.ndarray, extra: dict) -> ChannelObject:
        dtype, properties = layout.channel_properties(group, name)
        if group in self._started:
            properties = {}
        else:
            properties.update(extra)
        return ChannelObject(group, name, np.asarray(data).astype(dtype, copy=False), properties=properties)

    def _grid_objects(self, root: dict | None = None, grids: dict | None = None) -> list:
        """Group and root properties of the grid segments that changed since they were written
        (``grids``: the groups' grid segments with the rows about to be written), with the root
        properties ``root``."""
        objects, root = [], dict(root or {})
        for group, grid in {**self._grids, **(grids or {})}.items():
            text = layout.format_grid(grid.as_pairs())
            if grid.segments and self._grid_written.get(group) != text:
                self._grid_written[group] = text
                objects.append(GroupObject(group, properties={layout.GROUP_GRID_PROPERTY: text}))
                root.update({name: text for name, g in layout.GRID_PROPERTIES.items() if g == group})
        return ([RootObject(properties=root)] if root else []) + objects

    def close(self, final_root_properties=None) -> None:
        """Write what is buffered, the waveform properties and the final root properties (a dict,
        or a callable that returns it, asked once the data are written or have failed); close.
        When a write fails (now or before), the final root properties are still tried, in a
        segment of their own (the failed segment was cut off, so they often fit), so the file says
        why it ended; WriteFailed is raised as usual."""
        final = final_root_properties if callable(final_root_properties) else lambda: final_root_properties
        try:
            if self.failed is None:
                try:
                    self._close(final())
                except WriteFailed:
                    self._final_only(final())
                    raise
            else:
                self._final_only(final())
        finally:
            self._close_output()

    def _final_only(self, properties: dict | None) -> None:
        if properties:
            try:
                self._write([RootObject(properties=properties)])
            except WriteFailed:
                pass  # the file stays as it was: its last segment's properties say what it had

    def _close(self, final_root_properties: dict | None) -> None:
        for group in self._channels:  # a group that never got rows still has its channels
            if group not in self._started:
                self._buffers[group].append((np.empty(0), [np.empty(0)] * len(self._channels[group])))
        self.flush()
        final = self._grid_objects(final_root_properties)
        for group, grid in self._grids.items():
            waveform = grid.waveform()
            if waveform is None:
                continue
            offset, increment = waveform
            properties = {"wf_start_time": self._start, "wf_start_offset": offset, "wf_increment": increment,
                          "wf_samples": 1}
            for name in [layout.TIME] + [n for n, _ in self._channels[group]]:
                dtype, _ = layout.channel_properties(group, name)
                final.append(ChannelObject(group, name, np.empty(0, dtype=dtype), properties=properties))
        if final:
            self._write(final)
