"""The files of a case where the task runs: a local (shared) path as it is, an fsspec URL copied.

A campaign's workers read their cases themselves. A path must be reachable from every worker (a
shared folder); a URL (``s3://``, ``gcs://``, ``sftp://``, ``file://`` ...: any protocol fsspec
knows and the worker has the package for) is copied into a temporary folder of the worker for
the time of the task, because npTDMS and the CFD readers read local files.
"""
from __future__ import annotations

import glob
import tempfile
from contextlib import contextmanager
from pathlib import Path

from host.analysis.campaign.spec import is_url


def expand(pattern: str) -> list[str]:
    """The files a recording glob matches, sorted (URLs keep their protocol)."""
    if not is_url(pattern):
        return sorted(glob.glob(pattern))
    import fsspec

    fs, _, paths = fsspec.get_fs_token_paths(pattern)
    return sorted(fs.unstrip_protocol(p) for p in paths)


def open_file(location: str):
    """A binary file object of a path or URL (a context manager)."""
    if not is_url(location):
        return open(location, "rb")
    import fsspec

    return fsspec.open(location, "rb").open()


@contextmanager
def local(location: str):
    """A local path of ``location`` (a file or a folder) for the duration of the block."""
    if not is_url(location):
        yield Path(location)
        return
    import fsspec

    fs, path = fsspec.core.url_to_fs(location)
    if not fs.exists(path):
        raise FileNotFoundError(f"{location}: no such file or folder")
    with tempfile.TemporaryDirectory(prefix="tcm-campaign-") as tmp:
        target = Path(tmp) / Path(path.rstrip("/")).name
        if fs.isdir(path):
            fs.get(path.rstrip("/") + "/", str(target), recursive=True)
        else:
            fs.get(path, str(target))
        yield target
