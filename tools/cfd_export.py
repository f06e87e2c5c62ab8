"""Reader of the CFD export directory format (docs/cfd-export.md).

A CFD export is what a post-processing script writes from a solver's probe results: a
``manifest.csv`` listing the phases (flow development, velocity freeze) and, per phase, four CSV
files with a time column and one column per probe quantity, units in the header.

The reader streams: files are read row by row and nothing but the current row of each file is
held, so a 10-hour velocity-freeze phase costs no more memory than a 10-second one. Temperatures
in kelvin are converted to degrees Celsius. Bad input raises :class:`ExportError`, whose message
names the file and line (``path:line: what is wrong``); command lines turn it into exit code 2.

Usage::

    export = CfdExport("examples/thermocab-heatup-cfd")
    summary = export.validate()          # one streaming pass over everything
    for ev in export.events():           # time-ordered FastRow / SlowRow records
        ...

``python -m tools.cfd_export DIR`` validates an export and prints a summary.
"""
from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Sequence

from protocol import manikin
from tools.file_errors import FileLineError

FORMAT_ID = "tcm-cfd-export 1"
MANIFEST = "manifest.csv"
FILE_ANEMOMETERS = "anemometers.csv"
FILE_THERMOCOUPLES = "thermocouples.csv"
FILE_HUMIDITY = "humidity.csv"
FILE_ELLIPSOID = "ellipsoid.csv"

KIND_FLOW = "flow_development"
KIND_FREEZE = "velocity_freeze"
KINDS = (KIND_FLOW, KIND_FREEZE)

Q_VELOCITY = manikin.Q_VELOCITY
Q_AIR_TEMPERATURE = manikin.Q_AIR_TEMPERATURE
Q_RELATIVE_HUMIDITY = manikin.Q_RELATIVE_HUMIDITY
Q_SURFACE_TEMPERATURE = "surface_temperature"

KELVIN_OFFSET = 273.15
# unit string in a header -> (offset, quantity family); value_si = value + offset
_TEMPERATURE_UNITS = {"K": -KELVIN_OFFSET, "C": 0.0, "degC": 0.0, "°C": 0.0}
UNITS = {
    Q_VELOCITY: {"m/s": 0.0},
    Q_AIR_TEMPERATURE: _TEMPERATURE_UNITS,
    Q_SURFACE_TEMPERATURE: _TEMPERATURE_UNITS,
    Q_RELATIVE_HUMIDITY: {"%": 0.0},
}
# Plausibility limits after conversion; a value outside is an error (often a unit mix-up).
LIMITS = {
    Q_VELOCITY: (0.0, 50.0),
    Q_AIR_TEMPERATURE: (-60.0, 150.0),
    Q_SURFACE_TEMPERATURE: (-60.0, 150.0),
    Q_RELATIVE_HUMIDITY: (0.0, 100.0),
}
FROZEN_TOLERANCE = 1e-6  # m/s: velocities of a velocity-freeze phase may not vary more than this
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
class Phase:
    """One row of the manifest."""

    index: int
    kind: str
    t_start: float
    t_end: float
    directory: Path
    line: int

    @property
    def frozen(self) -> bool:
        return self.kind == KIND_FREEZE


@dataclass
class Manifest:
    path: Path
    meta: dict
    phases: list


@dataclass(frozen=True)
class FastRow:
    """One anemometer row: velocities (m/s) and air temperatures (C) in layout order."""

    t: float
    phase: Phase
    velocity: tuple
    air_temperature: tuple
    line: int


@dataclass(frozen=True)
class SlowRow:
    """One slow row: thermocouple air temperatures (C), operative temperature (C), RH (%) and the
    air temperature at the hygrometer (C)."""

    t: float
    phase: Phase
    thermocouples: tuple
    operative: float
    humidity: float
    humidity_air_temperature: float
    line: int
    n_nodes: int = 0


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

    @property
    def t_end(self) -> float:
        return max((p.last_t for p in self.phases), default=0.0)

    @property
    def fast_rows(self) -> int:
        return sum(p.fast_rows for p in self.phases)

    @property
    def slow_rows(self) -> int:
        return sum(p.slow_rows for p in self.phases)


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
    with open(path, encoding="utf-8") as fh:
        for lineno, raw in enumerate(fh, 1):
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
            phases.append(Phase(index, kind, t_start, t_end, sub, lineno))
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


def _parse_float(cell):
    cell = cell.strip()
    if cell == "":
        return math.nan
    return float(cell)


class TableReader:
    """Streams one export CSV: ``for line, t, values in reader`` (values in requested order).

    ``probes`` lists the wanted ``(probe, quantity)`` columns in output order; ``any_probe``
    names a quantity for which every column is taken (the ellipsoid nodes). Values are converted
    to SI with degrees Celsius. Time must increase strictly, from ``t_min`` on (exclusive of the
    previous row). NaN values (``nan`` or an empty cell) are returned as NaN; the caller applies
    the NaN policy. A NaN time is always an error.
    """

    def __init__(self, path, probes: Sequence = (), any_probe: str | None = None,
                 t_range: tuple = (-math.inf, math.inf)):
        self.path = Path(path)
        self.probes = list(probes)
        self.any_probe = any_probe
        self.t_range = t_range
        self.columns: list = []
        self.names: list = []
        self.n_fields = 0
        self._fh = None
        self._lineno = 0
        if not self.path.is_file():
            raise ExportError(self.path, None, "missing")

    def _header(self, fh):
        for raw in fh:
            self._lineno += 1
            text = raw.strip()
            if not text or text.startswith("#"):
                continue
            cells = text.split(",")
            self.n_fields = len(cells)
            m = _TIME.match(cells[0])
            if not m:
                raise ExportError(self.path, self._lineno, "first column must be 'time [s]', got %r" % cells[0])
            if m.group("unit").strip() != "s":
                raise ExportError(self.path, self._lineno, "unknown time unit %r (use s)" % m.group("unit"))
            found = {}
            for i, cell in enumerate(cells[1:], 1):
                m = _COLUMN.match(cell)
                if not m:
                    raise ExportError(self.path, self._lineno,
                                      "column %d %r is not 'PROBE:QUANTITY [UNIT]'" % (i + 1, cell.strip()))
                probe, quantity, unit = m.group("probe"), m.group("quantity"), m.group("unit").strip()
                if quantity not in UNITS:
                    raise ExportError(self.path, self._lineno, "column %d: unknown quantity %r" % (i + 1, quantity))
                if unit not in UNITS[quantity]:
                    raise ExportError(self.path, self._lineno, "column %d: unknown unit %r for %s (use %s)"
                                      % (i + 1, unit, quantity, ", ".join(UNITS[quantity])))
                key = (probe, quantity)
                if key in found:
                    raise ExportError(self.path, self._lineno, "column %d: duplicate column %s:%s" % (i + 1, probe, quantity))
                found[key] = _Column(probe, quantity, UNITS[quantity][unit], i)
            wanted = set(self.probes)
            missing = [p for p in self.probes if p not in found]
            if missing:
                raise ExportError(self.path, self._lineno, "missing column%s %s" % (
                    "s" if len(missing) > 1 else "", ", ".join("%s:%s" % m for m in missing)))
            extra = [k for k in found if k not in wanted and k[1] != self.any_probe]
            if extra:
                raise ExportError(self.path, self._lineno, "unknown probe column%s %s" % (
                    "s" if len(extra) > 1 else "", ", ".join("%s:%s" % k for k in extra)))
            self.columns = [found[p] for p in self.probes]
            if self.any_probe is not None:
                nodes = [c for k, c in found.items() if k[1] == self.any_probe]
                if not nodes:
                    raise ExportError(self.path, self._lineno, "no %s columns" % self.any_probe)
                self.columns += nodes
            self.names = [c.probe for c in self.columns]
            return
        raise ExportError(self.path, self._lineno or None, "no header line")

    def __iter__(self) -> Iterator[tuple]:
        path = self.path
        cols = None
        last_t = -math.inf
        t_lo, t_hi = self.t_range
        with open(path, encoding="utf-8") as fh:
            self._header(fh)
            cols = [(c.index, c.offset, LIMITS[c.quantity], c.probe) for c in self.columns]
            n_fields = self.n_fields
            lineno = self._lineno
            for raw in fh:
                lineno += 1
                text = raw.strip()
                if not text or text[0] == "#":
                    continue
                cells = text.split(",")
                if len(cells) != n_fields:
                    raise ExportError(path, lineno, "expected %d fields, got %d" % (n_fields, len(cells)))
                try:
                    t = float(cells[0])
                except ValueError:
                    raise ExportError(path, lineno, "time %r is not a number" % cells[0].strip()) from None
                if not math.isfinite(t):
                    raise ExportError(path, lineno, "time is %s" % cells[0].strip())
                if t <= last_t:
                    raise ExportError(path, lineno, "time %g s does not increase (previous row %g s)" % (t, last_t))
                if t < t_lo - TIME_TOLERANCE or t > t_hi + TIME_TOLERANCE:
                    raise ExportError(path, lineno, "time %g s outside the phase [%g, %g] s" % (t, t_lo, t_hi))
                last_t = t
                values = []
                for index, offset, (lo, hi), probe in cols:
                    cell = cells[index]
                    try:
                        v = _parse_float(cell)
                    except ValueError:
                        raise ExportError(path, lineno, "column %d (%s): %r is not a number"
                                          % (index + 1, probe, cell.strip())) from None
                    if v == v:  # not NaN
                        v += offset
                        if not (lo <= v <= hi):
                            raise ExportError(path, lineno, "column %d (%s): %g outside [%g, %g] after conversion"
                                              " (wrong unit?)" % (index + 1, probe, v, lo, hi))
                    values.append(v)
                yield lineno, t, values


def _has_nan(values) -> bool:
    for v in values:
        if v != v:
            return True
    return False


class CfdExport:
    """A CFD export directory. ``nan``: ``error`` (default), ``skip`` a row, or ``keep`` NaN."""

    def __init__(self, directory, nan: str = "error", layout: Layout = DEFAULT_LAYOUT, warn=None):
        if nan not in NAN_POLICIES:
            raise ValueError("nan policy must be one of %s" % (NAN_POLICIES,))
        self.directory = Path(directory)
        self.nan = nan
        self.layout = layout
        self.manifest = read_manifest(self.directory)
        self.skipped = 0
        self._warn = warn

    # -- per-phase streams ---------------------------------------------------------------
    def _nan_row(self, path, line, t) -> bool:
        """Apply the NaN policy to a row holding NaN: True to skip it."""
        if self.nan == "error":
            raise ExportError(path, line, "NaN value at t=%g s (use --nan skip or keep)" % t)
        if self.nan == "skip":
            self.skipped += 1
            if self._warn is not None:
                self._warn("%s:%d: row with NaN skipped" % (path, line))
            return True
        return False

    def fast_rows(self, phase: Phase) -> Iterator[FastRow]:
        names = self.layout.anemometers
        probes = [(n, Q_VELOCITY) for n in names] + [(n, Q_AIR_TEMPERATURE) for n in names]
        reader = TableReader(phase.directory / FILE_ANEMOMETERS, probes, t_range=(phase.t_start, phase.t_end))
        k = len(names)
        frozen = None
        for line, t, values in reader:
            if _has_nan(values) and self._nan_row(reader.path, line, t):
                continue
            velocity = tuple(values[:k])
            if phase.frozen:
                if frozen is None:
                    frozen = velocity
                else:
                    for i in range(k):
                        a, b = velocity[i], frozen[i]
                        if a == a and b == b and abs(a - b) > FROZEN_TOLERANCE:
                            raise ExportError(reader.path, line, "velocity of %s changes in a %s phase"
                                              " (%g -> %g m/s)" % (names[i], KIND_FREEZE, b, a))
            yield FastRow(t, phase, velocity, tuple(values[k:]), line)

    def slow_rows(self, phase: Phase) -> Iterator[SlowRow]:
        t_range = (phase.t_start, phase.t_end)
        tc = TableReader(phase.directory / FILE_THERMOCOUPLES,
                         [(n, Q_AIR_TEMPERATURE) for n in self.layout.thermocouples], t_range=t_range)
        hu = TableReader(phase.directory / FILE_HUMIDITY, [(self.layout.humidity, Q_RELATIVE_HUMIDITY),
                                                           (self.layout.humidity, Q_AIR_TEMPERATURE)],
                         t_range=t_range)
        el = TableReader(phase.directory / FILE_ELLIPSOID, (), any_probe=Q_SURFACE_TEMPERATURE, t_range=t_range)
        it_tc, it_hu, it_el = iter(tc), iter(hu), iter(el)
        while True:
            a = next(it_tc, None)
            b = next(it_hu, None)
            c = next(it_el, None)
            if a is None and b is None and c is None:
                return
            rows = ((tc, a), (hu, b), (el, c))
            for reader, row in rows:
                if row is None:
                    other = next(r for r in rows if r[1] is not None)
                    raise ExportError(reader.path, None, "ends before %s (which goes on at line %d, t=%g s)"
                                      % (other[0].path.name, other[1][0], other[1][1]))
            if abs(b[1] - a[1]) > TIME_TOLERANCE or abs(c[1] - a[1]) > TIME_TOLERANCE:
                bad_reader, bad = (hu, b) if abs(b[1] - a[1]) > TIME_TOLERANCE else (el, c)
                raise ExportError(bad_reader.path, bad[0], "time %g s differs from %s line %d (t=%g s);"
                                  " the slow files of a phase share one time column"
                                  % (bad[1], tc.path.name, a[0], a[1]))
            skip = False
            for reader, row in rows:
                if _has_nan(row[2]) and self._nan_row(reader.path, row[0], row[1]):
                    skip = True
                    break
            if skip:
                continue
            nodes = [v for v in c[2] if v == v]
            operative = math.fsum(nodes) / len(nodes) if nodes else math.nan
            yield SlowRow(a[1], phase, tuple(a[2]), operative, b[2][0], b[2][1], a[0], len(c[2]))

    def time_steps(self, phase: Phase) -> tuple:
        """``(fast_dt, slow_dt)`` of a phase in s from its first two rows (NaN with fewer rows)."""
        fast = [r.t for _, r in zip(range(2), self.fast_rows(phase))]
        slow = [r.t for _, r in zip(range(2), self.slow_rows(phase))]
        return (fast[1] - fast[0] if len(fast) == 2 else math.nan,
                slow[1] - slow[0] if len(slow) == 2 else math.nan)

    # -- whole export ----------------------------------------------------------------------
    def events(self) -> Iterator:
        """All FastRow and SlowRow records in time order (fast first at equal times).

        Times increase strictly across phases within each stream.
        """
        last_fast = last_slow = -math.inf
        for phase in self.manifest.phases:
            fast = self.fast_rows(phase)
            slow = self.slow_rows(phase)
            f = next(fast, None)
            s = next(slow, None)
            if f is not None and f.t <= last_fast:
                raise ExportError(phase.directory / FILE_ANEMOMETERS, f.line,
                                  "time %g s does not increase over the previous phase (%g s)" % (f.t, last_fast))
            if s is not None and s.t <= last_slow:
                raise ExportError(phase.directory / FILE_THERMOCOUPLES, s.line,
                                  "time %g s does not increase over the previous phase (%g s)" % (s.t, last_slow))
            if f is None:
                raise ExportError(phase.directory / FILE_ANEMOMETERS, None, "no data rows")
            if s is None:
                raise ExportError(phase.directory / FILE_THERMOCOUPLES, None, "no data rows")
            while f is not None or s is not None:
                if s is None or (f is not None and f.t <= s.t):
                    last_fast = f.t
                    yield f
                    f = next(fast, None)
                else:
                    last_slow = s.t
                    yield s
                    s = next(slow, None)

    def validate(self) -> Summary:
        """One streaming pass over the whole export; returns row counts and time steps."""
        summary = Summary(self.manifest)
        by_phase = {}
        prev = {}
        skipped0 = self.skipped
        for ev in self.events():
            ps = by_phase.get(ev.phase.index)
            if ps is None:
                ps = by_phase[ev.phase.index] = PhaseSummary(ev.phase, first_t=ev.t)
                summary.phases.append(ps)
                prev = {}
            kind = type(ev)
            if kind is FastRow:
                ps.fast_rows += 1
                if ps.fast_rows == 2:
                    ps.fast_dt = ev.t - prev[kind]
            else:
                ps.slow_rows += 1
                ps.n_nodes = ev.n_nodes
                if ps.slow_rows == 2:
                    ps.slow_dt = ev.t - prev[kind]
            prev[kind] = ev.t
            ps.last_t = ev.t  # events come in time order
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

    parser = argparse.ArgumentParser(prog="python -m tools.cfd_export",
                                     description="Validate a CFD export directory and print a summary.")
    parser.add_argument("directory")
    parser.add_argument("--nan", choices=NAN_POLICIES, default="error")
    args = parser.parse_args(argv)
    try:
        export = CfdExport(args.directory, nan=args.nan)
        summary = export.validate()
    except ExportError as exc:
        print("error: %s" % exc, file=sys.stderr)
        return 2
    print(describe(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
