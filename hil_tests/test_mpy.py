"""The exact device bytecode: `tcm firmware build` (mpy-cross -march=armv6m, main.py kept as
source as on the board) run by the unix port with MICROPYPATH pointing at the build only.

Expectation: the bytecode is the same program as the sources, so with the same URL (same seed,
speed=max, whose device time is reproducible: boards/sim/board.py idle()) it must send the same
channel table and bit-identical SAMPLES (values, status, timestamps). Only the free heap may differ.
"""
import subprocess

import numpy as np
import pytest

from hil_tests.conftest import running
from hil_tests.harness import FAST, SLOW, US, channel_table
from protocol import constants as C

URL = "sim://heatup"  # the heat-up moves every value, a stronger comparison than steady
RUN_S = 120


def test_build_holds_bytecode_for_the_rp2040_only(mpy_build):
    """Every module is a .mpy of format 6 with 31-bit small ints (what the RP2040 port reads);
    main.py is the one source file (MicroPython runs a source main.py at boot)."""
    files = [p for p in mpy_build.root.rglob("*") if p.is_file()]
    assert [p.name for p in files if p.suffix != ".mpy"] == ["main.py"]
    for p in files:
        if p.suffix == ".mpy":
            head = p.read_bytes()[:4]
            assert head[:2] == b"M\x06" and head[3] <= 31, (p, head)
    names = {p.relative_to(mpy_build.root).as_posix() for p in files}
    assert {"app.mpy", "link.mpy", "scheduler.mpy", "protocol/codec.mpy", "boards/sim/board.mpy"} <= names


def test_unix_port_imports_the_bytecode_not_the_sources(mpy_build, tmp_path):
    """With MICROPYPATH the build only, the modules come from the .mpy files. (Run from an empty
    folder: `-c` puts the working directory first on sys.path; a script run -- main.py -- puts the
    script's folder, the build, there instead.)"""
    argv, env = mpy_build.command(URL)
    code = "import app, link, sampler, protocol.codec, boards.sim.board as b; " \
           "print(app.__file__, link.__file__, sampler.__file__, protocol.codec.__file__, b.__file__)"
    out = subprocess.run([argv[0], "-c", code], env=env, capture_output=True, text=True, timeout=30,
                         cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    paths = out.stdout.split()
    assert len(paths) == 5 and all(p.endswith(".mpy") and p.startswith(str(mpy_build.root)) for p in paths), paths


def _run(sim):
    sim.answer(C.T_HELLO_REQ, sim.send(C.T_HELLO_REQ))
    sim.start()
    sim.run_to(RUN_S)
    return sim.stream


@pytest.fixture(scope="module")
def source_and_bytecode(mpy_build):
    with running(URL) as src:
        a = _run(src)
    argv, env = mpy_build.command(URL)
    with running(argv=argv, env=env) as mpy:
        b = _run(mpy)
    return a, b


def test_bytecode_handshake_gives_the_source_table(source_and_bytecode):
    src, mpy = source_and_bytecode
    assert channel_table(mpy) == channel_table(src) and len(channel_table(mpy)) == 52
    hello = [m.fields for m in mpy.of_type(C.T_HELLO)][-1]
    assert hello == [m.fields for m in src.of_type(C.T_HELLO)][-1]
    assert [m.fields for m in mpy.of_type(C.T_GROUP)] == [m.fields for m in src.of_type(C.T_GROUP)]


def test_bytecode_streams_the_same_samples_as_the_sources(source_and_bytecode):
    """Two minutes of the heat-up, bit for bit: timestamps, status bytes and float32 values."""
    src, mpy = source_and_bytecode
    for group, n in ((FAST, 10 * RUN_S), (SLOW, RUN_S)):
        a, b = src.samples(group), mpy.samples(group)
        k = min(len(a), len(b))
        assert k >= n
        assert np.array_equal(a.t_us[:k], b.t_us[:k])
        assert np.array_equal(a.status[:k], b.status[:k])
        assert np.array_equal(a.values[:k].view(np.uint32), b.values[:k].view(np.uint32))
        assert (a.status[1:k] == C.ST_OK).all()


def test_bytecode_runs_on_time_without_overruns(source_and_bytecode):
    _, mpy = source_and_bytecode
    for group, period in ((FAST, 100_000), (SLOW, US)):
        t = mpy.samples(group).t_us
        assert (np.diff(t) == period).all()
    st = mpy.status()
    assert len(st["overruns"]) >= RUN_S - 1 and (st["overruns"] == 0).all()


def test_bytecode_free_heap_is_stable_with_headroom(source_and_bytecode):
    """Under -X heapsize=192K the device bytecode keeps the same free heap every second (gc.collect
    runs just before mem_free in STATUS, so only live objects count; 256 B tolerance) and at least
    16 KB of it. The value is reported next to the sources' for the record."""
    src, mpy = source_and_bytecode
    heap = mpy.status()["free_heap"]
    assert heap.max() - heap.min() <= 256, np.unique(heap)
    assert heap.min() >= 16 * 1024
    print(f"free heap: bytecode {heap.min()} B, sources {src.status()['free_heap'].min()} B")
