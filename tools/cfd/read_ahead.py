"""Reading a table blocks ahead, in a thread: the next blocks are read from the file and parsed
while the caller works on this one.

What a CFD reader spends its time on, reading the file and pyarrow's CSV parse, runs without
Python's global lock, so on a machine with a free core a replay's parse (about a second for a
120 MB export) overlaps with the framing, the evaluation and the TDMS writing instead of adding
to them. The blocks, their order and the errors are exactly those of the plain iteration: an
error met on the way is raised where the caller asks for the block it stopped, with its
traceback.
"""
from __future__ import annotations

import queue
import threading
from typing import Iterable, Iterator, TypeVar

T = TypeVar("T")

_END = object()
_POLL_S = 0.1  # how often a waiting worker checks whether the caller has gone


def read_ahead(blocks: Iterable[T], depth: int = 1) -> Iterator[T]:
    """The items of ``blocks``, up to ``depth`` of them produced ahead by a worker thread.

    The thread starts at the first ``next()``; when the caller stops early (``close()``, an
    exception, garbage collection), the worker stops after the item it is making and closes
    ``blocks`` (a generator's ``finally`` and ``with`` blocks run, its file is closed).
    """
    handoff: queue.Queue = queue.Queue(maxsize=depth)
    stop = threading.Event()

    def put(item) -> bool:
        while not stop.is_set():
            try:
                handoff.put(item, timeout=_POLL_S)
                return True
            except queue.Full:
                continue
        return False

    def work() -> None:
        it = iter(blocks)
        try:
            for item in it:
                if not put((item, None)):
                    return
            put((_END, None))
        except BaseException as exc:  # handed to the caller, raised there
            put((_END, exc))
        finally:
            close = getattr(it, "close", None)
            if close is not None:
                close()

    worker = threading.Thread(target=work, name="read-ahead", daemon=True)
    worker.start()
    try:
        while True:
            item, exc = handoff.get()
            if exc is not None:
                raise exc
            if item is _END:
                return
            yield item
    finally:
        stop.set()
        worker.join()
