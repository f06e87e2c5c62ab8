"""``tcm export``: a recording as tables for people without DIAdem (CSV or Parquet).

One table per group (``<group>.csv`` or ``<group>.parquet``): the ``Time`` column first, then
one column per channel, named ``NAME [UNIT]`` (``NAME`` alone for a dimensionless value or a
code). CSV: comma-separated, a header line, values with 17 significant digits (float64 round
trip), empty for NaN; ``properties.csv`` beside the tables lists every root, group and channel
property (level, group, channel, property, value). Parquet (through pyarrow): the same columns
as float64, each field's metadata holding the channel's TDMS properties (``unit_string``,
``description``, ``value_labels`` ...) and the schema's metadata the root and group properties,
as JSON text. The markers (when the file has a ``Markers`` group) are the table ``Markers``:
``Time [s]`` and ``Text``, a string column (CSV: quoted where needed; Parquet: a UTF-8 string).
"""
from __future__ import annotations

import csv
import io
import json
import math

import numpy as np

from host.analysis.compare import OutputSet
from host.errors import BadInput
from host.tdms import layout
from host.tdms.reader import Recording

FORMATS = ("csv", "parquet")
PROPERTIES_NAME = "properties.csv"


class ExportError(BadInput, ValueError):
    """Bad input to the export (existing files, an unknown format): exit code 2."""


def column_name(channel: str, unit: str) -> str:
    """``NAME [UNIT]``, or ``NAME`` without a unit."""
    return f"{channel} [{unit}]" if unit else channel


def split_column(column: str) -> tuple[str, str]:
    """(channel, unit) of a column name: the inverse of :func:`column_name`."""
    if column.endswith("]") and " [" in column:
        name, unit = column[:-1].rsplit(" [", 1)
        return name, unit
    return column, ""


def _plain(value):
    """A property value as JSON-able text or number."""
    if isinstance(value, np.generic):
        value = value.item() if not isinstance(value, np.datetime64) else str(value)
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value if isinstance(value, int | float | str | bool) else str(value)


def _columns(group) -> list[tuple[str, str, np.ndarray, dict]]:
    """(channel, unit, values, properties) of a group, Time first."""
    time_props = {"unit_string": "s", "description": layout.TIME_DESCRIPTION}
    return [(layout.TIME, "s", group.time, time_props)] + [
        (name, group.unit(name), group[name], group.properties.get(name, {})) for name in group.names]


def file_names(rec: Recording, to: str) -> list[str]:
    names = [f"{g}.{to}" for g in rec.groups] + ([f"{layout.MARKERS}.{to}"] if rec.markers is not None else [])
    return names + [PROPERTIES_NAME] if to == "csv" else names


def _marker_columns() -> list[tuple[str, str, dict]]:
    """(channel, unit, properties) of the Markers table, Time first (the layout's properties)."""
    out = []
    for name in (layout.TIME, layout.MARKER_TEXT):
        _, props = layout.channel_properties(layout.MARKERS, name)
        out.append((name, props["unit_string"], props))
    return out


def _csv_markers(rec: Recording) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([column_name(n, u) for n, u, _ in _marker_columns()])
    writer.writerows([(repr(float(t)), text) for t, text in rec.markers])
    return buf.getvalue()


def _parquet_markers(rec: Recording):
    import pyarrow as pa

    (t_name, t_unit, t_props), (x_name, x_unit, x_props) = _marker_columns()
    fields = [pa.field(column_name(t_name, t_unit), pa.float64(), metadata={"channel": t_name, **{
                  k: json.dumps(v) for k, v in t_props.items()}}),
              pa.field(column_name(x_name, x_unit), pa.string(), metadata={"channel": x_name, **{
                  k: json.dumps(v) for k, v in x_props.items()}})]
    arrays = [pa.array([t for t, _ in rec.markers], type=pa.float64()),
              pa.array([text for _, text in rec.markers], type=pa.string())]
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields, metadata={
        "tdms_file": str(rec.path.name), "tdms_group": layout.MARKERS}))


def _csv_table(group) -> str:
    columns = _columns(group)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([column_name(n, u) for n, u, _, _ in columns])
    matrix = np.column_stack([values for _, _, values, _ in columns]) if group.time.size else np.empty((0, len(columns)))
    writer.writerows([["" if math.isnan(x) else repr(float(x)) for x in row] for row in matrix.tolist()])
    return buf.getvalue()


def _properties_csv(rec: Recording) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(("level", "group", "channel", "property", "value"))
    for key, value in rec.properties.items():
        writer.writerow(("root", "", "", key, _plain(value)))
    for gname, group in rec.groups.items():
        for key, value in group.group_properties.items():
            writer.writerow(("group", gname, "", key, _plain(value)))
        for name, _, _, props in _columns(group):
            for key, value in props.items():
                writer.writerow(("channel", gname, name, key, _plain(value)))
    for name, _, props in _marker_columns() if rec.markers is not None else ():
        for key, value in props.items():
            writer.writerow(("channel", layout.MARKERS, name, key, value))
    return buf.getvalue()


def _parquet_table(rec: Recording, gname: str):
    import pyarrow as pa

    group = rec[gname]
    fields, arrays = [], []
    for name, unit, values, props in _columns(group):
        meta = {"channel": name, **{k: json.dumps(_plain(v)) for k, v in props.items()}}
        fields.append(pa.field(column_name(name, unit), pa.float64(), metadata=meta))
        arrays.append(pa.array(values, type=pa.float64()))
    schema = pa.schema(fields, metadata={
        "tdms_file": str(rec.path.name), "tdms_group": gname,
        "tdms_root_properties": json.dumps({k: _plain(v) for k, v in rec.properties.items()}),
        "tdms_group_properties": json.dumps({k: _plain(v) for k, v in group.group_properties.items()})})
    return pa.Table.from_arrays(arrays, schema=schema)


def export(rec: Recording, out_dir, to: str, force: bool = False) -> list:
    """Write one table per group of ``rec`` into ``out_dir``; return the paths written."""
    if to not in FORMATS:
        raise ExportError(f"--to {to!r}: give csv or parquet")
    outs = OutputSet(out_dir, file_names(rec, to), force=force, error=ExportError)
    outs.check()
    try:
        for gname, group in rec.groups.items():
            if to == "csv":
                outs.temp_text(f"{gname}.csv", _csv_table(group))
            else:
                import pyarrow.parquet as pq

                pq.write_table(_parquet_table(rec, gname), outs.temp(f"{gname}.parquet"))
        if rec.markers is not None and to == "csv":
            outs.temp_text(f"{layout.MARKERS}.csv", _csv_markers(rec))
        elif rec.markers is not None:
            import pyarrow.parquet as pq

            pq.write_table(_parquet_markers(rec), outs.temp(f"{layout.MARKERS}.parquet"))
        if to == "csv":
            outs.temp_text(PROPERTIES_NAME, _properties_csv(rec))
        return outs.commit()
    except BaseException:
        outs.discard()
        raise
