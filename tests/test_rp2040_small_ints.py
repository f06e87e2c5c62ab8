"""The RP2040's 31-bit small ints, tested explicitly on the device-side integer code.

On the RP2040 a MicroPython small int holds -2**30 .. 2**30-1; anything larger is a heap-allocated
big integer, so the sample loop would allocate (and, under heap_lock, fail). The unix port used by
the other firmware tests has 62-bit small ints and cannot show it. CPython is the reference here,
as in MicroPython's own test runner: the same pure-Python modules run with every integer they
compute checked against the RP2040's range, in two ways:

- ``Small``: an int whose arithmetic results are checked, fed in as the inputs, so every
  expression that involves an input (or a value derived from it) is checked, intermediates
  included;
- a line tracer that checks every int local of the functions under test after each line.

Covered: protocol/fixed.py (float32 bits from fixed point), protocol/framing.py (CRC-32 in
halves, COBS), protocol/codec.py's SAMPLES path (header with seq and device time), and
firmware/lut.py's table evaluation over whole input ranges, with the tables the firmware builds
for the Pt100 probe and the default anemometer calibrations.
"""
import importlib
import sys
import types
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from protocol import codec, fixed, framing

SMALL_MIN, SMALL_MAX = -(2**30), 2**30 - 1
FIRMWARE = Path(__file__).resolve().parents[1] / "firmware"


def check(value):
    if not SMALL_MIN <= value <= SMALL_MAX:
        raise AssertionError(f"{value} is outside the RP2040's small-int range")
    return value


class Small(int):
    """An int whose every arithmetic result is checked against the RP2040 small-int range."""

    def __new__(cls, value):
        return super().__new__(cls, check(int(value)))


def _checked(name):
    def op(self, *args):
        result = getattr(int, name)(self, *args)
        return Small(result) if isinstance(result, int) and not isinstance(result, bool) else result
    return op


for _name in ("__add__", "__radd__", "__sub__", "__rsub__", "__mul__", "__rmul__", "__floordiv__",
              "__rfloordiv__", "__mod__", "__rmod__", "__lshift__", "__rlshift__", "__rshift__",
              "__rrshift__", "__and__", "__rand__", "__or__", "__ror__", "__xor__", "__rxor__",
              "__neg__", "__abs__", "__invert__"):
    setattr(Small, _name, _checked(_name))


class SmallBytes(bytearray):
    """A buffer whose reads are Small, so the arithmetic on them is checked."""

    def __getitem__(self, index):
        value = super().__getitem__(index)
        return Small(value) if isinstance(value, int) else value


class LocalsChecked:
    """Within the block, every int local of the functions in ``codes`` is checked after each line."""

    def __init__(self, *functions):
        self._codes = {f.__code__ for f in functions}
        self.lines = 0

    def _local(self, frame, event, arg):
        self.lines += 1
        for name, value in frame.f_locals.items():
            if isinstance(value, int) and not isinstance(value, bool):
                assert SMALL_MIN <= value <= SMALL_MAX, f"{frame.f_code.co_name}: {name}={value}"
        if event == "return" and isinstance(arg, int) and not isinstance(arg, bool):
            check(arg)
        return self._local

    def _global(self, frame, event, arg):
        return self._local if frame.f_code in self._codes else None

    def __enter__(self):
        sys.settrace(self._global)
        return self

    def __exit__(self, *exc):
        sys.settrace(None)


def test_the_checks_catch_a_value_beyond_31_bits():
    # negative control: 2**29 * 4 is a big integer on the RP2040
    with pytest.raises(AssertionError):
        Small(2**29) * 4
    with pytest.raises(AssertionError):
        with LocalsChecked(_overflowing):
            _overflowing(2**29)


def _overflowing(x):
    y = x << 2
    return y - 1


@settings(max_examples=400)
@given(st.integers(SMALL_MIN + 1, SMALL_MAX), st.integers(0, 40))
def test_float32_from_fixed_point_stays_in_small_ints(n, frac_bits):
    buf = bytearray(4)
    with LocalsChecked(fixed.put_f32_fixed) as traced:
        fixed.put_f32_fixed(buf, 0, Small(n), Small(frac_bits))
    assert traced.lines > 0


@settings(max_examples=100)
@given(st.binary(min_size=14, max_size=494))
def test_crc32_and_cobs_stay_in_small_ints(data):
    src = SmallBytes(data)
    out = bytearray(4)
    encoded = bytearray(len(data) + 4)
    decoded = bytearray(len(data) + 4)
    functions = (framing.crc32_into, framing.crc32_matches, framing.cobs_encode_into, framing.cobs_decode_into)
    with LocalsChecked(*functions):
        framing.crc32_into(src, 0, len(data) - 4, out, 0)
        framing.crc32_matches(src, 0, len(data) - 4)
        n = framing.cobs_encode_into(src, len(data), encoded)
        framing.cobs_decode_into(SmallBytes(encoded[:n]), n, decoded)


@given(st.integers(0, 0xFFFF), st.integers(0, 0xFFFF), st.integers(0, 2**30 - 1))
def test_a_samples_frame_with_any_seq_and_device_time_stays_in_small_ints(seq, t_epoch, t_us):
    frame = codec.SamplesFrame(0, 16)
    encoder = codec.FrameEncoder()
    encoder.seq = seq
    for i in range(16):
        frame.set_fixed(i, Small((i - 8) * 12345), 16)
    functions = (codec.write_header, codec._put_u16, codec._put_u32, codec.FrameEncoder._finish,
                 codec.FrameEncoder.samples)
    with LocalsChecked(*functions):
        encoder.samples(frame, Small(t_epoch), Small(t_us))


@pytest.fixture
def firmware_module():
    """Import firmware modules in CPython (MicroPython's ``const`` is the identity there); the
    import path and the imported modules are restored afterwards."""
    saved_modules, saved_path = dict(sys.modules), list(sys.path)
    sys.modules.setdefault("micropython", types.SimpleNamespace(const=lambda value: value))
    sys.path.insert(0, str(FIRMWARE))
    yield importlib.import_module
    sys.path[:] = saved_path
    for name in set(sys.modules) - set(saved_modules):
        del sys.modules[name]


def _every_input(table, x_lo, x_hi):
    with LocalsChecked(type(table).eval):
        for x in range(x_lo, x_hi + 1):
            table.eval(Small(x))


def test_the_pt100_table_stays_in_small_ints_over_every_ratio_code(firmware_module):
    max31865 = firmware_module("drivers.max31865")
    table = max31865.cvd_table(100.0, 430.0)  # the default ellipsoid probe (firmware/config.py)
    _every_input(table, 0, 0x7FFF)


def test_the_default_anemometer_calibration_tables_stay_in_small_ints(firmware_module):
    lut = firmware_module("lut")
    config = firmware_module("config")
    probe = config.defaults()["anemometers"][0]
    full_scale_uv = 4_096_000  # ADS1115 at +-4.096 V (the default PGA)
    for kind in ("velocity", "temperature"):
        fn = config.check_calibration(probe[kind], kind)
        table = lut.build(lambda count: fn(count * full_scale_uv / 1e6 / 32768.0), 0, 32767, 12)
        _every_input(table, -32768, 32767)
