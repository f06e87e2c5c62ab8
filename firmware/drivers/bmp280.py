"""BMP280 (or BME280) barometric pressure sensor (Bosch datasheet BST-BMP280-DS001), I2C.

Normal mode, temperature x2 and pressure x16 oversampling, IIR filter 4, 125 ms standby. The
datasheet's compensation needs 32/64-bit intermediates, which are heap-allocated big integers on
the RP2040; instead ``setup()`` tabulates it once from the chip's trimming parameters (floats are
fine there) and ``pressure()`` evaluates it with 31-bit-safe integer interpolation:

* p0 = (2**20 - adc_P - O(adc_T)) * S(adc_T), with O and S the temperature-dependent offset and
  scale of the datasheet's double-precision formula, tabulated over adc_T;
* p = F(p0), the final quadratic correction (dig_P7..P9), tabulated over p0.
"""
from micropython import const

import lut

ADDRESSES = (0x76, 0x77)
_REG_CALIB = const(0x88)
_REG_ID = const(0xD0)
_REG_RESET = const(0xE0)
_REG_STATUS = const(0xF3)
_REG_CTRL_MEAS = const(0xF4)
_REG_CONFIG = const(0xF5)
CHIP_IDS = (0x58, 0x60)  # BMP280, BME280

_CTRL_MEAS = const(0x57)  # osrs_t x2, osrs_p x16, normal mode
_CONFIG = const(0x48)  # t_sb 125 ms, IIR filter coefficient 4

OK = const(0)
NOT_READY = const(1)  # the data registers still hold their reset value (no measurement yet)
LOST = const(2)  # ctrl_meas does not read back: the chip reset or was replaced

PRESSURE_LO = 50000.0  # the table's range: sea level to about 5500 m, and weather on top
PRESSURE_HI = 110000.0


def _u16(b, i):
    return b[i] | (b[i + 1] << 8)


def _s16(b, i):
    v = b[i] | (b[i + 1] << 8)
    return v - 0x10000 if v & 0x8000 else v


def parse_calibration(b):
    """The 24 trimming bytes at 0x88 -> (T1, T2, T3, P1, ..., P9)."""
    out = [_u16(b, 0), _s16(b, 2), _s16(b, 4), _u16(b, 6)]
    for i in range(8, 24, 2):
        out.append(_s16(b, i))
    return tuple(out)


class Compensation:
    """The datasheet's double-precision formulas (section 8.1) for one set of trimming values."""

    def __init__(self, calib):
        self.c = calib

    def t_fine(self, adc_t):
        t1, t2, t3 = self.c[0], self.c[1], self.c[2]
        var1 = (adc_t / 16384.0 - t1 / 1024.0) * t2
        d = adc_t / 131072.0 - t1 / 8192.0
        return var1 + d * d * t3

    def temperature(self, adc_t):
        return self.t_fine(adc_t) / 5120.0

    def offset_scale(self, t_fine):
        p1, p2, p3, p4, p5, p6 = self.c[3:9]
        var1 = t_fine / 2.0 - 64000.0
        var2 = var1 * var1 * p6 / 32768.0
        var2 = var2 + var1 * p5 * 2.0
        var2 = var2 / 4.0 + p4 * 65536.0
        var1 = (p3 * var1 * var1 / 524288.0 + p2 * var1) / 524288.0
        var1 = (1.0 + var1 / 32768.0) * p1
        return var2 / 4096.0, 6250.0 / var1

    def final(self, p0):
        p7, p8, p9 = self.c[9], self.c[10], self.c[11]
        return p0 + (p9 * p0 * p0 / 2147483648.0 + p0 * p8 / 32768.0 + p7) / 16.0

    def pressure(self, adc_p, adc_t):
        off, scale = self.offset_scale(self.t_fine(adc_t))
        return self.final((1048576.0 - adc_p - off) * scale)

    def adc_t_for(self, t, guess=None):
        """The raw temperature giving ``t`` C (Newton from ``guess``, else bisection)."""
        if guess is None:
            return _bisect(self.temperature, t, 0, 1 << 20)
        a = float(guess)
        for _ in range(4):
            f = self.temperature(a) - t
            d = self.temperature(a + 64.0) - self.temperature(a)
            if d == 0:
                break
            a -= f * 64.0 / d
        return a

    def adc_p_for(self, p, adc_t):
        """The raw pressure giving ``p`` Pa at raw temperature ``adc_t`` (inverts final() by
        fixed-point iteration, then the linear part exactly)."""
        p0 = p
        for _ in range(6):
            p0 = p0 - (self.final(p0) - p)
        off, scale = self.offset_scale(self.t_fine(adc_t))
        return 1048576.0 - off - p0 / scale


def _bisect(fn, target, lo, hi):
    """x in [lo, hi] with fn(x) closest to target, fn increasing."""
    for _ in range(40):
        mid = (lo + hi) / 2.0
        if fn(mid) < target:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2.0


class BMP280:
    """One sensor at ``address`` on ``i2c``. Call ``setup()`` once, then ``read()`` per cycle."""

    def __init__(self, i2c, address=0x76):
        self._i2c = i2c
        self.address = address
        self._buf = bytearray(10)
        self._one = bytearray(1)
        self._tables = ()  # type: tuple
        self.adc_t = 0
        self.adc_p = 0
        self.chip_id = 0

    def setup(self, t_lo=-45.0, t_hi=90.0):
        """Check the chip id, read the trimming values, build the tables, configure (allocates)."""
        i2c = self._i2c
        i2c.readfrom_mem_into(self.address, _REG_ID, self._one)
        self.chip_id = self._one[0]
        if self.chip_id not in CHIP_IDS:
            raise OSError(19)
        raw = bytearray(24)
        i2c.readfrom_mem_into(self.address, _REG_CALIB, raw)
        comp = Compensation(parse_calibration(raw))
        a_lo = int(comp.adc_t_for(t_lo))
        a_hi = int(comp.adc_t_for(t_hi)) + 1
        t_tab = lut.build(comp.temperature, a_lo, a_hi, 12)
        o_tab = lut.build(lambda a: comp.offset_scale(comp.t_fine(a))[0], a_lo, a_hi, 12)
        s_fn = lambda a: comp.offset_scale(comp.t_fine(a))[1]  # noqa: E731
        s_max = max(abs(s_fn(a_lo)), abs(s_fn(a_hi)))
        s_frac = 22
        while s_frac > 16 and s_max * (1 << s_frac) >= (1 << 20):
            s_frac -= 1
        s_tab = lut.build(s_fn, a_lo, a_hi, 12, s_frac)
        f_tab = lut.build(lambda x: comp.final(x / 64.0), int(PRESSURE_LO * 64),
                          int(PRESSURE_HI * 64), 16)
        self._tables = (t_tab, o_tab, s_tab, f_tab)
        self.t_tab = t_tab
        self.p_tab = f_tab
        self.comp = comp
        self.init()

    def init(self):
        """Write config and ctrl_meas (normal mode). Allocates nothing."""
        one = self._one
        one[0] = _CONFIG
        self._i2c.writeto_mem(self.address, _REG_CONFIG, one)
        one[0] = _CTRL_MEAS
        self._i2c.writeto_mem(self.address, _REG_CTRL_MEAS, one)

    def read(self):
        """Read status, control and the raw values in one transfer; OK, NOT_READY or LOST."""
        b = self._buf
        self._i2c.readfrom_mem_into(self.address, _REG_STATUS, b)
        if b[1] != _CTRL_MEAS:
            return LOST
        self.adc_p = (b[4] << 12) | (b[5] << 4) | (b[6] >> 4)
        self.adc_t = (b[7] << 12) | (b[8] << 4) | (b[9] >> 4)
        if self.adc_p == 0x80000 or self.adc_t == 0x80000:
            return NOT_READY
        return OK

    def temperature(self):
        """Last temperature as an int in 2**-t_tab.frac C."""
        return self.t_tab.eval(self.adc_t)

    def pressure(self):
        """Last pressure as an int in 2**-p_tab.frac Pa, or -1 when out of range."""
        t_tab, o_tab, s_tab, f_tab = self._tables
        a = self.adc_t
        x = 1048576 - self.adc_p - (o_tab.eval(a) >> o_tab.frac)
        if x <= 0 or x >= 1048576:
            return -1
        s = s_tab.eval(a)
        fs = s_tab.frac
        p0 = ((x >> 10) * s >> (fs - 16)) + ((x & 1023) * s >> (fs - 6))
        if not f_tab.inside(p0):
            return -1
        return f_tab.eval(p0)
