"""Test metadata (``--meta KEY=VALUE``, ``--meta-file FILE.toml``) for a recording's root properties.

The keys are the user's (test id, vehicle, seat, operator, HVAC setting, notes, ...); they sit
beside the layout's own root properties, whose names they may not take, and the root property
``test_metadata`` lists them (docs/tdms-layout.md), so readers can tell them apart
(``Recording.meta``). ``tcm evaluate`` keeps them.
"""
from __future__ import annotations

import datetime as dt
import re
from pathlib import Path

from host.errors import BadInput
from host.tdms import layout

KEY = re.compile(r"[A-Za-z][A-Za-z0-9_.-]{0,63}")
INT32 = (-(2 ** 31), 2 ** 31 - 1)


def _reserved() -> set:
    return {name for name, _ in layout.ROOT_PROPERTIES} | {layout.META_KEYS}


def _check_key(key: str, where: str) -> None:
    if not KEY.fullmatch(key):
        raise BadInput(f"{where}: bad key {key!r}: a letter, then letters, digits, _ . - (at most 64)")
    if key in _reserved():
        raise BadInput(f"{where}: {key!r} is a root property the recorder writes itself; choose another key")


def _value(value, where: str):
    """A TOML value as a TDMS property: text, a number, a boolean; dates as ISO 8601 text."""
    if isinstance(value, bool | str | float):
        return value
    if isinstance(value, int):
        if not INT32[0] <= value <= INT32[1]:
            return float(value)
        return value
    if isinstance(value, dt.date | dt.time):  # datetime is a date
        return value.isoformat()
    raise BadInput(f"{where}: a {type(value).__name__}; give one text, number or boolean per key")


def read_meta_file(path: Path) -> dict:
    """The KEY = VALUE pairs of a TOML file (top level only)."""
    import tomllib

    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as exc:
        raise BadInput(f"--meta-file {path}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise BadInput(f"--meta-file {path}: not TOML ({exc})") from None
    return checked(data, f"--meta-file {path}")


def checked(table: dict, where: str) -> dict:
    """The KEY = VALUE pairs of a TOML table as root properties; BadInput (``where: ...``) for a
    bad key (one of the recorder's own, or not a name) or a value that is not text, a number or a
    boolean."""
    meta = {}
    for key, value in table.items():
        _check_key(key, where)
        meta[key] = _value(value, f"{where}: key {key!r}")
    return meta


def collect(pairs: list[str] | None, meta_file: Path | None) -> dict:
    """The test metadata of the command line: the file's keys, then ``--meta`` pairs over them."""
    meta = read_meta_file(meta_file) if meta_file is not None else {}
    for pair in pairs or ():
        key, sep, value = pair.partition("=")
        key = key.strip()
        if not sep:
            raise BadInput(f"--meta {pair!r}: give KEY=VALUE")
        _check_key(key, f"--meta {pair!r}")
        meta[key] = value.strip()
    return meta


def root_properties(meta: dict) -> dict:
    """The root properties of ``meta``: its keys and ``test_metadata`` naming them."""
    if not meta:
        return {}
    return {**meta, layout.META_KEYS: ";".join(meta)}
