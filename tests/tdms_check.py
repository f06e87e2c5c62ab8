"""A check over every TDMS file the test suite writes (record, replay, evaluate, export inputs...).

After each test that used ``tmp_path``, and at the end of the session for every other file under
the session's temporary folder (module fixtures, subprocesses), each ``.tdms`` file written by
the project's writer (``host.tdms.sink``: its groups carry the ``grid`` property) must hold:

- every channel, ``Time`` included, a ``unit_string`` and a non-empty ``description``;
- for every channel with ``wf_increment``: npTDMS's ``time_track()`` equal to its group's
  ``Time`` channel, relative 1e-9 (the issue's tolerance; the writer keeps rows on their grid to
  1e-10, host/tdms/sink.py);
- the groups not on a grid (``layout.UNGRIDDED_GROUPS``: ``Markers``) without ``grid`` and
  waveform properties, with the channels ``Time`` and ``Text`` (none yet in a file still being
  written) of one length (a cut file: what it holds of them).

Files cut off on purpose read with npTDMS as far as they go and are held to the same rules.
Test inputs built with npTDMS directly (no ``grid`` group property) are not the writer's and are
left alone.
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from host.tdms import layout
from host.tdms.reader import cut_off_bytes

_checked: dict[Path, float] = {}


def tdms_problems(path: Path) -> list[str]:
    """What is wrong with one file the writer wrote (empty: nothing; a file not the writer's: empty)."""
    from nptdms import TdmsFile
    from nptdms.log import log_manager

    log_manager.set_level(logging.ERROR)
    try:
        f = TdmsFile.read(path)
    except Exception:  # not a TDMS file (a test's garbage input)
        return []
    if not any(layout.GROUP_GRID_PROPERTY in g.properties for g in f.groups()):
        return []
    problems = []
    for group in f.groups():
        names = [c.name for c in group.channels()]
        time = group[layout.TIME][:] if layout.TIME in names else None
        if group.name in layout.UNGRIDDED_GROUPS:
            if layout.GROUP_GRID_PROPERTY in group.properties:
                problems.append(f"{path.name}: {group.name} is not on a grid but has a grid property")
            whole = cut_off_bytes(path) is None
            expected = [layout.TIME, layout.MARKER_TEXT]  # or none yet; a cut file: the first of them
            lengths = {len(c) for c in group.channels()}
            if (names not in ([], expected) and (whole or names != expected[:len(names)])) or (whole and len(lengths) > 1):
                problems.append(f"{path.name}: {group.name} should have Time and Text of one length, has "
                                + ", ".join(f"{c.name} ({len(c)})" for c in group.channels()))
        for channel in group.channels():
            where = f"{path.name}: {group.name}/{channel.name}"
            props = channel.properties
            if "unit_string" not in props:
                problems.append(f"{where} has no unit_string")
            if not str(props.get("description", "")).strip():
                problems.append(f"{where} has no description")
            if "wf_increment" in props:
                if group.name in layout.UNGRIDDED_GROUPS:
                    problems.append(f"{where} is not on a grid but has waveform properties")
                    continue
                if time is None:
                    problems.append(f"{where} has waveform properties but its group no Time channel")
                    continue
                n = min(len(channel), len(time))
                track = channel.time_track()[:n]
                if not np.allclose(track, time[:n], rtol=1e-9, atol=0):
                    worst = int(np.argmax(np.abs(track - time[:n])))
                    problems.append(f"{where}: time_track() {track[worst]!r} != Time {time[worst]!r} at row {worst}")
    return problems


def _check_folder(folder: Path) -> list[str]:
    problems = []
    for path in sorted(folder.rglob("*.tdms")):
        stamp = path.stat().st_mtime
        if _checked.get(path) == stamp:
            continue
        _checked[path] = stamp
        problems += tdms_problems(path)
    return problems


@pytest.fixture(autouse=True)
def _tdms_files_of_this_test(request):
    folder = request.getfixturevalue("tmp_path") if "tmp_path" in request.fixturenames else None
    yield
    if folder is not None:
        problems = _check_folder(folder)
        if problems:
            pytest.fail("TDMS files written by this test break the layout:\n" + "\n".join(problems[:20]))


@pytest.fixture(scope="session", autouse=True)
def _tdms_files_of_the_session(tmp_path_factory):
    yield
    problems = _check_folder(tmp_path_factory.getbasetemp())
    if problems:
        pytest.fail("TDMS files written during the tests break the layout:\n" + "\n".join(problems[:20]))
