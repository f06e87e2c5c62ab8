"""Reader of the CFD export directory format (docs/cfd-export.md), a source of the CFD shim.

A CFD export is what a post-processing script writes from a solver's probe results: a
``manifest.csv`` listing the phases (flow development, velocity freeze) and, per phase, four CSV
files with a time column and one column per probe quantity, units in the header.

The reader streams in blocks of lines parsed by pyarrow's CSV reader (``tools.cfd.text_chunks``: memory is bounded
by the block size, a line longer than 1 MB is an error), so a 10-hour velocity-freeze phase costs
no more memory than a 10-second one. Temperatures in kelvin are converted to degrees Celsius. Bad
input raises :class:`ExportError`, whose message names the file and line (``path:line: what is
wrong``); command lines turn it into exit code 2.

Usage::

    export = CfdExport("examples/thermocab-heatup-cfd")
    summary = export.validate()          # one streaming pass over everything
    for block in export.fast():          # tools.cfd.source.Block, in time order
        ...

``python -m tools.cfd.export DIR`` validates an export and prints a summary.
"""
from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from protocol import manikin
from protocol.manikin import GROUP_FAST, GROUP_SLOW
from tools.cfd import source as cfd_source
from tools.cfd.source import KIND_FLOW, KIND_FREEZE, KINDS, UNSET_BELOW, Block, Source, \
    channel_table, check_frozen, in_step, tu_from_k
from tools.cfd.read_ahead import read_ahead
from tools.cfd.timeline import Rows, Timeline
from tools.cfd.file_errors import FileLineError
from tools.cfd.text_chunks import BLOCK_BYTES, LineBlocks, comma_numbers, data_lines

FORMAT_ID = "tcm-cfd-export 1"
MANIFEST = "manifest.csv"
FILE_ANEMOMETERS = "anemometers.csv"
FILE_THERMOCOUPLES = "thermocouples.csv"
FILE_HUMIDITY = "humidity.csv"
FILE_ELLIPSOID = "ellipsoid.csv"
#: Parsed blocks a table keeps ready ahead of its reader (about 1 MB of text each): the parse and
#: the replay's work come in uneven steps: with one block ahead, a replay's main thread waited
#: for the parse 0.30 s of its 6.2 s under py-spy, with 4 it waits 0.17 s; they cost about 8 MB.
READ_AHEAD_BLOCKS = 4

Q_VELOCITY = manikin.Q_VELOCITY
Q_AIR_TEMPERATURE = manikin.Q_AIR_TEMPERATURE
Q_RELATIVE_HUMIDITY = manikin.Q_RELATIVE_HUMIDITY
Q_SURFACE_TEMPERATURE = "surface_temperature"
Q_TU = "tu"  # optional per anemometer probe: turbulence intensity of a RANS result
Q_K = "k"  # optional per anemometer probe: turbulent kinetic energy (Tu = 100 sqrt(2k/3) / |U|)

KELVIN_OFFSET = 273.15
# unit string in a header -> (offset, quantity family); value_si = value + offset
_TEMPERATURE_UNITS = {"K": -KELVIN_OFFSET, "C": 0.0, "degC": 0.0, "°C": 0.0}
UNITS = {
    Q_VELOCITY: {"m/s": 0.0},
    Q_AIR_TEMPERATURE: _TEMPERATURE_UNITS,
    Q_SURFACE_TEMPERATURE: _TEMPERATURE_UNITS,
    Q_RELATIVE_HUMIDITY: {"%": 0.0},
    Q_TU: {"%": 0.0},
    Q_K: {"m2/s2": 0.0, "m^2/s^2": 0.0, "J/kg": 0.0},
}
# Plausibility limits after conversion; a value outside is an error (often a unit mix-up).
LIMITS = {
    Q_VELOCITY: (0.0, 50.0),
    Q_AIR_TEMPERATURE: (-60.0, 150.0),
    Q_SURFACE_TEMPERATURE: (-60.0, 150.0),
    Q_RELATIVE_HUMIDITY: (0.0, 100.0),
    Q_TU: (0.0, 1000.0),
    Q_K: (0.0, 100.0),
}
TIME_TOLERANCE = 1e-9  # s: the slow files of a phase must agree on their times to this

NAN_POLICIES = ("error", "skip", "keep")

_COLUMN = re.compile(r"^\s*(?P<probe>[^:\[\]]*?)\s*:\s*(?P<quantity>[A-Za-z_]+)\s*\[(?P<unit>[^\]]*)\]\s*$")
_TIME = re.compile(r"^\s*time\s*\[(?P<unit>[^\]]*)\]\s*$", re.IGNORECASE)
_META = re.compile(r"^#\s*(?P<key>[A-Za-z_][A-Za-z0-9_ ]*?)\s*:\s*(?P<value>.*?)\s*$")


class ExportError(FileLineError):
    """Bad CFD export input; ``str()`` is one line ``path:line: message``."""


@dataclass(frozen=True)
class Layout:
    """The probe names an export must contain (default: protocol/manikin.py)."""

    anemometers: tuple = tuple(name for name, _ in manikin.ANEMOMETER_PROBES)
    thermocouples: tuple = tuple(name for name, _ in manikin.THERMOCOUPLE_SITES)
    humidity: str = manikin.HUMIDITY_PROBE[0]


DEFAULT_LAYOUT = Layout()


@dataclass(frozen=True)
class Phase(cfd_source.Phase):
    """One row of the manifest: a phase with its directory and manifest line."""

    directory: Path = Path()
    line: int = 0


@dataclass
class Manifest:
    path: Path
    meta: dict
    phases: list


def read_manifest(directory) -> Manifest:
    """Parse ``DIR/manifest.csv``; raises ExportError naming the file and line."""
    directory = Path(directory)
    path = directory / MANIFEST
    if not directory.is_dir():
        raise ExportError(directory, None, "not a directory")
    if not path.is_file():
        raise ExportError(path, None, "missing (a CFD export needs a manifest.csv)")
    meta = {}
    phases = []
    header = None
    for lineno, raw in LineBlocks(path, error=ExportError).lines():
        text = raw.strip()
        if not text:
            continue
        if text.startswith("#"):
            m = _META.match(text)
            if m and header is None:
                meta[m.group("key").strip().lower()] = m.group("value")
            continue
        cells = [c.strip() for c in text.split(",")]
        if header is None:
            header = [c.lower() for c in cells]
            want = ["phase", "kind", "t_start [s]", "t_end [s]", "directory"]
            if header != want:
                raise ExportError(path, lineno, "header must be %r, got %r" % (",".join(want), text))
            continue
        if len(cells) != 5:
            raise ExportError(path, lineno, "expected 5 fields, got %d" % len(cells))
        try:
            index = int(cells[0])
        except ValueError:
            raise ExportError(path, lineno, "phase number %r is not an integer" % cells[0]) from None
        if index != len(phases) + 1:
            raise ExportError(path, lineno, "phase number %d, expected %d" % (index, len(phases) + 1))
        kind = cells[1]
        if kind not in KINDS:
            raise ExportError(path, lineno, "unknown phase kind %r (use %s)" % (kind, " or ".join(KINDS)))
        try:
            t_start = float(cells[2])
            t_end = float(cells[3])
        except ValueError:
            raise ExportError(path, lineno, "t_start/t_end must be numbers") from None
        if not (math.isfinite(t_start) and math.isfinite(t_end)) or t_end <= t_start:
            raise ExportError(path, lineno, "t_end must be greater than t_start")
        if not phases and t_start < 0:
            raise ExportError(path, lineno, "the first phase may not start before t=0")
        if phases and abs(t_start - phases[-1].t_end) > TIME_TOLERANCE:
            raise ExportError(path, lineno, "phase %d starts at %g s, the previous one ends at %g s"
                              % (index, t_start, phases[-1].t_end))
        if not phases and kind != KIND_FLOW:
            raise ExportError(path, lineno, "the first phase must be %s (a frozen field needs one)" % KIND_FLOW)
        sub = directory / cells[4]
        if not sub.is_dir():
            raise ExportError(path, lineno, "phase directory %r does not exist" % cells[4])
        phases.append(Phase(index, kind, t_start, t_end, directory=sub, line=lineno))
    if meta.get("format") != FORMAT_ID:
        raise ExportError(path, 1, "first comment must be '# format: %s'" % FORMAT_ID)
    if header is None or not phases:
        raise ExportError(path, None, "no phases listed")
    return Manifest(path, meta, phases)


class _Column:
    __slots__ = ("probe", "quantity", "offset", "index")

    def __init__(self, probe, quantity, offset, index):
        self.probe = probe
        self.quantity = quantity
        self.offset = offset
        self.index = index


class TableReader:
    """One export CSV in blocks of rows: ``for rows in reader.blocks()`` (:class:`Rows` with the
    requested columns, converted to SI with degrees Celsius).

    ``probes`` lists the wanted ``(probe, quantity)`` columns in output order; ``optional`` lists
    columns that may be absent (their values are NaN then; ``present`` says which are there);
    ``any_probe`` names a quantity for which every column is taken (the ellipsoid nodes). The
    header is read on construction. Time must increase strictly and lie in ``t_range``. NaN
    values (``nan`` or an empty cell) are returned as NaN; the caller applies the NaN policy. A
    NaN time is always an error. Blocks are parsed by pyarrow; a block with anything unusual
    (comments, empty cells, an error) is read line by line to name the line.
    """

    def __init__(self, path, probes: Sequence = (), any_probe: str | None = None,
                 t_range: tuple = (-math.inf, math.inf), optional: Sequence = (), block_bytes: int = BLOCK_BYTES):
        self.path = Path(path)
        self.probes = list(probes)
        self.optional = list(optional)
        self.any_probe = any_probe
        self.t_range = t_range
        self.columns: list = []
        self.names: list = []
        self.present: list = []
        self.n_fields = 0
        self.header_line = 0
        self._block_bytes = block_bytes
        if not self.path.is_file():
            raise ExportError(self.path, None, "missing")
        self._header()

    def _lines(self):
        return LineBlocks(self.path, block=self._block_bytes, error=ExportError)

    def _header(self):
        for number, text in self._lines().lines():
            text = text.strip()
            if not text or text.startswith("#"):
                continue
            self.header_line = number
            self._parse_header(text, number)
            return
        raise ExportError(self.path, None, "no header line")

    def _parse_header(self, text, lineno):
        cells = text.split(",")
        self.n_fields = len(cells)
        m = _TIME.match(cells[0])
        if not m:
            raise ExportError(self.path, lineno, "first column must be 'time [s]', got %r" % cells[0])
        if m.group("unit").strip() != "s":
            raise ExportError(self.path, lineno, "unknown time unit %r (use s)" % m.group("unit"))
        found = {}
        for i, cell in enumerate(cells[1:], 1):
            m = _COLUMN.match(cell)
            if not m:
                raise ExportError(self.path, lineno, "column %d %r is not 'PROBE:QUANTITY [UNIT]'" % (i + 1, cell.strip()))
            probe, quantity, unit = m.group("probe"), m.group("quantity"), m.group("unit").strip()
            if quantity not in UNITS:
                raise ExportError(self.path, lineno, "column %d: unknown quantity %r" % (i + 1, quantity))
            if unit not in UNITS[quantity]:
                raise ExportError(self.path, lineno, "column %d: unknown unit %r for %s (use %s)"
                                  % (i + 1, unit, quantity, ", ".join(UNITS[quantity])))
            key = (probe, quantity)
            if key in found:
                raise ExportError(self.path, lineno, "column %d: duplicate column %s:%s" % (i + 1, probe, quantity))
            found[key] = _Column(probe, quantity, UNITS[quantity][unit], i)
        wanted = set(self.probes) | set(self.optional)
        missing = [p for p in self.probes if p not in found]
        if missing:
            raise ExportError(self.path, lineno, "missing column%s %s" % (
                "s" if len(missing) > 1 else "", ", ".join("%s:%s" % m for m in missing)))
        extra = [k for k in found if k not in wanted and k[1] != self.any_probe]
        if extra:
            raise ExportError(self.path, lineno, "unknown probe column%s %s" % (
                "s" if len(extra) > 1 else "", ", ".join("%s:%s" % k for k in extra)))
        self.columns = [found[p] for p in self.probes]
        self.present = [p in found for p in self.optional]
        self.columns += [found.get(p) for p in self.optional]
        if self.any_probe is not None:
            nodes = [c for k, c in found.items() if k[1] == self.any_probe]
            if not nodes:
                raise ExportError(self.path, lineno, "no %s columns" % self.any_probe)
            self.columns += nodes
        self.names = [c.probe if c is not None else None for c in self.columns]

    def blocks(self, ordered: bool = True) -> Iterator[Rows]:
        """The rows; ``ordered`` False leaves the increasing-time check to the caller (files that
        must share another file's time column are compared with it first). The next blocks are
        read and parsed in a thread while the caller works on this one (:mod:`tools.cfd.read_ahead`),
        up to READ_AHEAD_BLOCKS of them."""
        return read_ahead(self._blocks(ordered), READ_AHEAD_BLOCKS)

    def _blocks(self, ordered: bool) -> Iterator[Rows]:
        last_t = -math.inf
        for first, block in self._lines():
            if first <= self.header_line:  # drop the lines up to and including the header
                for _ in range(self.header_line - first + 1):
                    cut = block.find(b"\n")
                    block = block[cut + 1:] if cut >= 0 else b""
                first = self.header_line + 1
            if not block.strip():
                continue
            t, data, lines = self._parse(first, block)
            if not len(t):
                continue
            self._check_times(t, lines, last_t if ordered else -math.inf, ordered)
            last_t = float(t[-1])
            yield Rows(t, self._values(data, lines), lines, str(self.path))

    def _parse(self, first, block):
        n_lines = block.count(b"\n") + (0 if block.endswith(b"\n") else 1)
        if b"#" not in block and b",," not in block and b",\n" not in block:
            data = comma_numbers(block, self.n_fields)
            if data is not None and data.shape == (n_lines, self.n_fields):
                return data[:, 0], data, np.arange(first, first + n_lines, dtype=np.int64)
        return self._parse_lines(first, block)

    def _parse_lines(self, first, block):
        """The slow path, naming the first bad line."""
        rows, lines = [], []
        for lineno, text in data_lines(first, block):
            cells = text.split(",")
            if len(cells) != self.n_fields:
                raise ExportError(self.path, lineno, "expected %d fields, got %d" % (self.n_fields, len(cells)))
            try:
                t = float(cells[0])
            except ValueError:
                raise ExportError(self.path, lineno, "time %r is not a number" % cells[0].strip()) from None
            row = [t]
            for index, cell in enumerate(cells[1:], 1):
                try:
                    row.append(_parse_float(cell))
                except ValueError:
                    probe = next((c.probe for c in self.columns if c is not None and c.index == index), "?")
                    raise ExportError(self.path, lineno, "column %d (%s): %r is not a number"
                                      % (index + 1, probe, cell.strip())) from None
            rows.append(row)
            lines.append(lineno)
        data = np.array(rows, dtype=np.float64).reshape(len(rows), self.n_fields)
        return data[:, 0], data, np.array(lines, dtype=np.int64)

    def _check_times(self, t, lines, last_t, ordered=True):
        bad = np.flatnonzero(~np.isfinite(t))
        if bad.size:
            i = int(bad[0])
            raise ExportError(self.path, int(lines[i]), "time is %g" % t[i])
        if not ordered:
            return
        prev = np.concatenate(([last_t], t[:-1]))
        bad = np.flatnonzero(t <= prev)
        if bad.size:
            i = int(bad[0])
            raise ExportError(self.path, int(lines[i]), "time %g s does not increase (previous row %g s)" % (t[i], prev[i]))
        t_lo, t_hi = self.t_range
        bad = np.flatnonzero((t < t_lo - TIME_TOLERANCE) | (t > t_hi + TIME_TOLERANCE))
        if bad.size:
            i = int(bad[0])
            raise ExportError(self.path, int(lines[i]), "time %g s outside the phase [%g, %g] s" % (t[i], t_lo, t_hi))

    def _values(self, data, lines):
        present = [j for j, c in enumerate(self.columns) if c is not None]
        cols = [self.columns[j] for j in present]
        v = data[:, [c.index for c in cols]] + np.array([c.offset for c in cols])
        lo = np.array([LIMITS[c.quantity][0] for c in cols])
        hi = np.array([LIMITS[c.quantity][1] for c in cols])
        bad = ~np.isnan(v) & ~((v >= lo) & (v <= hi))
        if bad.any():
            i, j = (int(a[0]) for a in np.nonzero(bad))
            c = cols[j]
            if data[i, c.index] <= UNSET_BELOW:
                raise ExportError(self.path, int(lines[i]), "column %d (%s): no value (%g): OpenFOAM writes -1e+300"
                                  " for a probe outside the mesh" % (c.index + 1, c.probe, data[i, c.index]))
            raise ExportError(self.path, int(lines[i]), "column %d (%s): %g outside [%g, %g] after conversion"
                              " (wrong unit?)" % (c.index + 1, c.probe, v[i, j], lo[j], hi[j]))
        if len(present) == len(self.columns):
            return v
        out = np.full((len(data), len(self.columns)), np.nan)
        out[:, present] = v
        return out


def _parse_float(cell):
    cell = cell.strip()
    if cell == "":
        return math.nan
    return float(cell)


@dataclass
class PhaseSummary:
    phase: Phase
    fast_rows: int = 0
    slow_rows: int = 0
    fast_dt: float = math.nan
    slow_dt: float = math.nan
    first_t: float = math.nan
    last_t: float = math.nan
    n_nodes: int = 0


@dataclass
class Summary:
    manifest: Manifest
    phases: list = field(default_factory=list)
    skipped: int = 0
    gaps: int = 0

    @property
    def t_end(self) -> float:
        return max((p.last_t for p in self.phases), default=0.0)

    @property
    def fast_rows(self) -> int:
        return sum(p.fast_rows for p in self.phases)

    @property
    def slow_rows(self) -> int:
        return sum(p.slow_rows for p in self.phases)


class CfdExport(Source):
    """A CFD export directory as a source of the CFD shim (``tools.cfd.source``).

    ``nan``: ``error`` (default), ``skip`` a row (it becomes a NaN row of the grid, with one
    warning), or ``keep`` NaN. ``grid_s``: resample onto this step (``tools.cfd.timeline``).
    Every phase's file headers are read on construction, so a bad header is reported before
    anything is replayed; the rows are checked as they stream.
    """

    def __init__(self, directory, nan: str = "error", layout: Layout = DEFAULT_LAYOUT, warn=None,
                 grid_s: float | None = None, block_bytes: int = BLOCK_BYTES):
        if nan not in NAN_POLICIES:
            raise ValueError("nan policy must be one of %s" % (NAN_POLICIES,))
        super().__init__(warn=warn)
        self.directory = Path(directory)
        self.nan = nan
        self.layout = layout
        self.grid_s = grid_s
        self.block_bytes = block_bytes
        self.manifest = read_manifest(self.directory)
        self.skipped = 0
        self.case = self.manifest.meta.get("case", "")
        turbulence = False
        self._n_nodes = {}
        for phase in self.manifest.phases:
            fast = self._anemometers(phase)
            turbulence |= any(fast.present)
            self._slow_readers(phase)
            self._n_nodes[phase.index] = len(self._slow_readers(phase)[2].columns)
        self._turbulence = turbulence
        self.fast_channels, self.slow_channels = channel_table(turbulence, pressure=False)
        self.properties = {"cfd_case": str(self.directory), "cfd_reader": FORMAT_ID,
                           "humidity_source": "the export's %s" % FILE_HUMIDITY,
                           "time_grid": ("resampled onto %g s (linear interpolation)" % grid_s if grid_s
                                         else "solver times")}

    # -- readers ---------------------------------------------------------------------------
    def _anemometers(self, phase: Phase) -> TableReader:
        names = self.layout.anemometers
        probes = [(n, Q_VELOCITY) for n in names] + [(n, Q_AIR_TEMPERATURE) for n in names]
        optional = [(n, Q_TU) for n in names] + [(n, Q_K) for n in names]
        reader = TableReader(phase.directory / FILE_ANEMOMETERS, probes, t_range=(phase.t_start, phase.t_end),
                             optional=optional, block_bytes=self.block_bytes)
        k = len(names)
        both = [names[i] for i in range(k) if reader.present[i] and reader.present[k + i]]
        if both:
            raise ExportError(reader.path, reader.header_line, "probe %s has both a tu and a k column: give one"
                              % both[0])
        return reader

    def _slow_readers(self, phase: Phase) -> tuple:
        t_range = (phase.t_start, phase.t_end)
        b = self.block_bytes
        return (TableReader(phase.directory / FILE_THERMOCOUPLES,
                            [(n, Q_AIR_TEMPERATURE) for n in self.layout.thermocouples], t_range=t_range, block_bytes=b),
                TableReader(phase.directory / FILE_HUMIDITY, [(self.layout.humidity, Q_RELATIVE_HUMIDITY),
                                                              (self.layout.humidity, Q_AIR_TEMPERATURE)],
                            t_range=t_range, block_bytes=b),
                TableReader(phase.directory / FILE_ELLIPSOID, (), any_probe=Q_SURFACE_TEMPERATURE, t_range=t_range,
                            block_bytes=b))

    def _nan_policy(self, rows: Rows, nan_rows: np.ndarray, paths) -> Rows:
        """Apply the NaN policy to rows of which ``nan_rows`` hold NaN; ``paths[i]`` names the
        file of row i's first NaN."""
        bad = np.flatnonzero(nan_rows)
        if not bad.size:
            return rows
        if self.nan == "error":
            i = int(bad[0])
            raise ExportError(paths(i), int(rows.lines[i]), "NaN value at t=%g s (use --nan skip or keep)" % rows.t_s[i])
        if self.nan == "keep":
            return rows
        self.skipped += bad.size
        for i in bad:
            self.note("%s:%d: row with NaN skipped" % (paths(int(i)), rows.lines[i]))
        return rows.take(~nan_rows)

    def _timeline(self, phase: Phase, what: str) -> Timeline:
        return Timeline(self.grid_s, warn=self.note, what="%s of phase %d" % (what, phase.index))

    def _regular(self, group, phase, timeline, rows) -> Iterator[Block]:
        if rows is not None and len(rows):
            yield Block(group, phase, rows, timeline.step_s)

    # -- the source ------------------------------------------------------------------------
    def fast(self) -> Iterator[Block]:
        k = len(self.layout.anemometers)
        last_t = -math.inf
        for phase in self.manifest.phases:
            reader = self._anemometers(phase)
            timeline = self._timeline(phase, "anemometer rows")
            frozen = None
            first = True
            for rows in reader.blocks():
                if first:
                    first = False
                    if rows.t_s[0] <= last_t:
                        raise ExportError(reader.path, int(rows.lines[0]), "time %g s does not increase over the"
                                          " previous phase (%g s)" % (rows.t_s[0], last_t))
                rows = self._nan_policy(rows, np.isnan(rows.values[:, :2 * k]).any(axis=1), lambda i: reader.path)
                if not len(rows):
                    continue
                last_t = float(rows.t_s[-1])
                v = rows.values
                if phase.frozen:
                    frozen = check_frozen(rows, v[:, :k], frozen, self.layout.anemometers, phase.index, ExportError)
                out = v[:, :2 * k] if not self._turbulence else np.concatenate(
                    [v[:, :2 * k], np.where(np.isnan(v[:, 2 * k:3 * k]), tu_from_k(v[:, 3 * k:4 * k], v[:, :k]),
                                            v[:, 2 * k:3 * k])], axis=1)
                yield from self._regular(GROUP_FAST, phase, timeline, timeline.add(Rows(rows.t_s, out, rows.lines,
                                                                                        rows.path)))
            if first:
                raise ExportError(reader.path, None, "no data rows")
            yield from self._regular(GROUP_FAST, phase, timeline, timeline.finish())

    def slow(self) -> Iterator[Block]:
        last_t = -math.inf
        n_tc = len(self.layout.thermocouples)
        for phase in self.manifest.phases:
            readers = self._slow_readers(phase)
            timeline = self._timeline(phase, "thermal rows")
            names = [str(r.path) for r in readers]
            first = True
            streams = [readers[0].blocks()] + [r.blocks(ordered=False) for r in readers[1:]]
            for tc, hu, el in in_step(streams, names, error=ExportError):
                for other, reader in ((hu, readers[1]), (el, readers[2])):
                    bad = np.flatnonzero(np.abs(other.t_s - tc.t_s) > TIME_TOLERANCE)
                    if bad.size:
                        i = int(bad[0])
                        raise ExportError(reader.path, int(other.lines[i]), "time %g s differs from %s line %d (t=%g s);"
                                          " the slow files of a phase share one time column"
                                          % (other.t_s[i], readers[0].path.name, tc.lines[i], tc.t_s[i]))
                if first:
                    first = False
                    if tc.t_s[0] <= last_t:
                        raise ExportError(readers[0].path, int(tc.lines[0]), "time %g s does not increase over the"
                                          " previous phase (%g s)" % (tc.t_s[0], last_t))
                nan_in = np.stack([np.isnan(tc.values).any(axis=1), np.isnan(hu.values).any(axis=1),
                                   np.isnan(el.values).any(axis=1)])
                which = nan_in.argmax(axis=0)
                joined = Rows(tc.t_s, np.concatenate([tc.values, hu.values, el.values], axis=1), tc.lines, tc.path)
                joined = self._nan_policy(joined, nan_in.any(axis=0), lambda i: readers[int(which[i])].path)
                if not len(joined):
                    continue
                last_t = float(joined.t_s[-1])
                v = joined.values
                with np.errstate(invalid="ignore"):
                    operative = np.nanmean(v[:, n_tc + 2:], axis=1) if np.isnan(v[:, n_tc + 2:]).any() \
                        else v[:, n_tc + 2:].mean(axis=1)
                out = np.column_stack([v[:, :n_tc], operative, v[:, n_tc], v[:, n_tc + 1]])
                yield from self._regular(GROUP_SLOW, phase, timeline, timeline.add(Rows(joined.t_s, out, joined.lines,
                                                                                        joined.path)))
            if first:
                raise ExportError(readers[0].path, None, "no data rows")
            yield from self._regular(GROUP_SLOW, phase, timeline, timeline.finish())

    def n_nodes(self, phase: Phase) -> int:
        """The number of ellipsoid nodes of a phase."""
        return self._n_nodes[phase.index]

    def validate(self) -> Summary:
        """One streaming pass over the whole export; returns row counts and time steps."""
        summary = Summary(self.manifest)
        by_phase = {}
        skipped0 = self.skipped
        for stream, attr in ((self.fast(), "fast"), (self.slow(), "slow")):
            for block in stream:
                ps = by_phase.get(block.phase.index)
                if ps is None:
                    ps = by_phase[block.phase.index] = PhaseSummary(block.phase, first_t=float(block.rows.t_s[0]),
                                                                     n_nodes=self.n_nodes(block.phase))
                setattr(ps, attr + "_rows", getattr(ps, attr + "_rows") + len(block.rows))
                setattr(ps, attr + "_dt", block.period_s)
                ps.first_t = min(ps.first_t, float(block.rows.t_s[0]))
                ps.last_t = float(np.fmax(ps.last_t, block.rows.t_s[-1]))
        summary.phases = [by_phase[i] for i in sorted(by_phase)]
        summary.skipped = self.skipped - skipped0
        return summary


def period_us(dt: float) -> int:
    """A sample interval in s as a GROUP period in whole microseconds (0 for none)."""
    if not dt > 0:
        return 0
    return max(1, int(round(dt * 1e6)))


def describe(summary: Summary) -> str:
    lines = ["%s: %s" % (summary.manifest.path.parent, summary.manifest.meta.get("case", "(no case)"))]
    for ps in summary.phases:
        p = ps.phase
        lines.append("  phase %d %-16s %8.3f..%-9.3f s  fast %6d rows dt %-8g slow %6d rows dt %-8g ellipsoid %d nodes"
                     % (p.index, p.kind, p.t_start, p.t_end, ps.fast_rows, ps.fast_dt, ps.slow_rows, ps.slow_dt,
                        ps.n_nodes))
    if summary.skipped:
        lines.append("  %d rows with NaN skipped" % summary.skipped)
    return "\n".join(lines)


def main(argv=None) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m tools.cfd.export",
                                     description="Validate a CFD export directory and print a summary.")
    parser.add_argument("directory")
    parser.add_argument("--nan", choices=NAN_POLICIES, default="error")
    args = parser.parse_args(argv)
    try:
        export = CfdExport(args.directory, nan=args.nan)
        summary = export.validate()
    except FileLineError as exc:
        print("error: %s" % exc, file=sys.stderr)
        return 2
    print(describe(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
