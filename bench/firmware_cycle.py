"""Cost of one firmware sample cycle under the MicroPython unix port, and its allocations.

Runs firmware/selftest/cycle_bench.py with the real firmware and the simulated board
(``-X heapsize=192K``) and prints: the mean time of one fast-group cycle (8 probes = 16 channels:
16 ADS1115 conversions over the fake I2C bus, calibration tables, SAMPLES encoding with COBS and
CRC-32, one write), its split into reading and encoding, the slow-group cycle (32 MAX31856,
MAX31865, SHT4x, BMP280; 36 channels), the bytes allocated per cycle (micropython.mem_total), how
many cycles ran under heap_lock(), and the chamber model's step (outside the cycle).

"Garbage" is what a cycle leaves for the collector (the mem_free drop without a collection): zero.
``mem_total`` also counts the interpreter's call frames of functions with more than 11 locals and
stack slots, which MicroPython puts on the heap and frees again on return when the heap is
unlocked (and on the C stack, via alloca, when it is locked): heap traffic, not garbage, and the
reason a cycle runs faster under heap_lock().

The RP2040 runs MicroPython roughly 10-20 times slower than a laptop core, and its real buses add
transfer time (16 x 3 I2C transactions at 400 kHz, about 5 ms, plus the conversions): the fast
cycle's budget at 20 Hz is 50 ms.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def micropython() -> str:
    beside = Path(sys.executable).with_name("micropython")
    return str(beside) if beside.exists() else "micropython"


def main(n: int = 2000) -> dict:
    env = dict(os.environ, MICROPYPATH=f"{ROOT / 'firmware'}:{ROOT}")
    proc = subprocess.run([micropython(), "-X", "heapsize=192K",
                           str(ROOT / "firmware" / "selftest" / "cycle_bench.py"), str(n)],
                          capture_output=True, text=True, env=env, timeout=600)
    if proc.returncode != 0:
        sys.exit("cycle_bench failed: " + proc.stderr)
    r = json.loads(proc.stdout.strip().splitlines()[-1])
    print(f"firmware sample cycle, MicroPython unix port ({r['cycles']} cycles, best of 5)")
    print(f"  fast group ({r['fast_channels']} ch): {r['fast_cycle_us']:8.1f} us/cycle "
          f"({r['fast_cycle_locked_us']:.1f} us under heap_lock)")
    print(f"    reading {r['fast_readers_us']:.1f} us, encoding + write {r['fast_encode_write_us']:.1f} us")
    print(f"    garbage {r['fast_garbage_bytes']:.0f} bytes/cycle; {r['fast_transient_bytes']:.0f} bytes/cycle "
          f"of interpreter frames freed on return")
    print(f"  slow group ({r['slow_channels']} ch): {r['slow_cycle_us']:8.1f} us/cycle, garbage "
          f"{r['slow_garbage_bytes']:.0f} bytes/cycle, frames {r['slow_transient_bytes']:.0f} bytes/cycle")
    print(f"  under heap_lock(): {r['heap_locked_fast_cycles']} of {r['cycles']} fast cycles and "
          f"{r['cycles'] // 10} slow cycles ({'ok' if r['slow_locked_ok'] else 'MemoryError'})")
    print(f"  chamber step (between cycles, floats allowed): {r['world_step_us']:.1f} us")
    print(f"  free heap after the run: {r['free_heap']} bytes of 192K")
    return r


if __name__ == "__main__":
    main()
