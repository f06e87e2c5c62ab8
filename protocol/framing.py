"""COBS framing and CRC-32, allocation-free and safe on 31-bit small integers.

Both work on caller-owned buffers with explicit lengths, so the firmware's sample loop allocates
nothing. The CRC is CRC-32/ISO-HDLC (the one of ``binascii.crc32`` and ``zlib.crc32``), computed
in two 16-bit halves because the RP2040's small ints hold 31 bits and a 32-bit value would be a
heap-allocated big integer there.
"""
from array import array

_POLY_HI = 0xEDB8
_POLY_LO = 0x8320


def _make_tables():
    hi_table = array("H", [0] * 256)
    lo_table = array("H", [0] * 256)
    for byte in range(256):
        hi = 0
        lo = byte
        for _ in range(8):
            carry = lo & 1
            lo = (lo >> 1) | ((hi & 1) << 15)
            hi = hi >> 1
            if carry:
                hi ^= _POLY_HI
                lo ^= _POLY_LO
        hi_table[byte] = hi
        lo_table[byte] = lo
    return hi_table, lo_table


_CRC_HI, _CRC_LO = _make_tables()


def crc32_into(buf, start, end, out, out_off):
    """Write the CRC-32 of ``buf[start:end]`` little-endian into ``out[out_off:out_off + 4]``."""
    hi = 0xFFFF
    lo = 0xFFFF
    hi_table = _CRC_HI
    lo_table = _CRC_LO
    for i in range(start, end):
        index = (lo ^ buf[i]) & 0xFF
        lo = ((lo >> 8) | ((hi & 0xFF) << 8)) ^ lo_table[index]
        hi = (hi >> 8) ^ hi_table[index]
    lo ^= 0xFFFF
    hi ^= 0xFFFF
    out[out_off] = lo & 0xFF
    out[out_off + 1] = lo >> 8
    out[out_off + 2] = hi & 0xFF
    out[out_off + 3] = hi >> 8


_CRC_SCRATCH = bytearray(4)


def crc32_matches(buf, start, end):
    """True when the four bytes at ``buf[end:end + 4]`` are the CRC-32 of ``buf[start:end]``."""
    crc = _CRC_SCRATCH
    crc32_into(buf, start, end, crc, 0)
    return (buf[end] == crc[0] and buf[end + 1] == crc[1] and buf[end + 2] == crc[2]
            and buf[end + 3] == crc[3])


def cobs_encode_into(src, n, dst):
    """COBS-encode ``src[:n]`` into ``dst`` (no delimiter); return the encoded length.

    The output equals that of the ``cobs`` package: a block of 254 non-zero bytes at the very end
    is not followed by an empty block.
    """
    code_at = 0
    code = 1
    o = 1
    for i in range(n):
        b = src[i]
        if b == 0:
            dst[code_at] = code
            code_at = o
            o += 1
            code = 1
        else:
            dst[o] = b
            o += 1
            code += 1
            if code == 0xFF and i + 1 < n:
                dst[code_at] = code
                code_at = o
                o += 1
                code = 1
    dst[code_at] = code
    return o


def cobs_decode_into(src, n, dst):
    """COBS-decode ``src[:n]`` (no delimiter) into ``dst``; return the length, or -1 if invalid.

    Invalid means a zero byte inside the frame, a block running past the end, or output longer
    than ``dst``.
    """
    i = 0
    o = 0
    limit = len(dst)
    while i < n:
        code = src[i]
        if code == 0:
            return -1
        i += 1
        end = i + code - 1
        if end > n or o + code - 1 > limit:
            return -1
        while i < end:
            b = src[i]
            if b == 0:
                return -1
            dst[o] = b
            o += 1
            i += 1
        if code < 0xFF and i < n:
            if o >= limit:
                return -1
            dst[o] = 0
            o += 1
    return o
