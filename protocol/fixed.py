"""Float32 bit patterns from fixed-point integers, with integer arithmetic only.

The firmware's drivers deliver readings as fixed-point small ints (value = n / 2**frac_bits);
these functions write the IEEE 754 binary32 bytes of that value into a buffer without creating a
float object, so the sample loop allocates nothing under ``micropython.heap_lock()``.
Rounding is to nearest, ties to even, exactly as a float32 conversion of the same rational.
Every intermediate stays below 2**30 for |n| < 2**30.
"""


def put_f32_fixed(buf, off, n, frac_bits):
    """Write float32(n / 2**frac_bits) little-endian at ``buf[off:off + 4]``; |n| < 2**30.

    ``frac_bits`` may be 0 to 100; results below the float32 normal range flush to zero.
    """
    if n == 0:
        buf[off] = 0
        buf[off + 1] = 0
        buf[off + 2] = 0
        buf[off + 3] = 0
        return
    sign = 0
    if n < 0:
        sign = 0x8000
        n = -n
    top = 0  # index of the most significant set bit
    m = n
    while m > 1:
        m >>= 1
        top += 1
    if top > 23:
        shift = top - 23
        mant = n >> shift
        rem = n & ((1 << shift) - 1)
        half = 1 << (shift - 1)
        if rem > half or (rem == half and (mant & 1)):
            mant += 1
            if mant == 0x1000000:
                mant >>= 1
                top += 1
    else:
        mant = n << (23 - top)
    biased = top - frac_bits + 127
    if biased <= 0:
        hi = sign
        lo = 0
    else:
        hi = sign | (biased << 7) | ((mant >> 16) & 0x7F)
        lo = mant & 0xFFFF
    buf[off] = lo & 0xFF
    buf[off + 1] = lo >> 8
    buf[off + 2] = hi & 0xFF
    buf[off + 3] = hi >> 8


def put_f32_nan(buf, off):
    """Write the quiet NaN 0x7FC00000 little-endian at ``buf[off:off + 4]``."""
    buf[off] = 0
    buf[off + 1] = 0
    buf[off + 2] = 0xC0
    buf[off + 3] = 0x7F
