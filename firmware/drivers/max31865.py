"""MAX31865 RTD-to-digital converter (Maxim datasheet 19-6478), SPI mode 1, for the Pt100 of the
operative-temperature ellipsoid.

Automatic conversion (VBIAS on, 50/60 Hz filter); the fault thresholds bracket the table range, so
an open RTD (code near full scale) or a short (code near zero) raises a threshold fault. The ADC
code is the ratio ``R_rtd / R_ref * 2**15``; temperature comes from a Callendar-Van Dusen table
built at configuration time (``cvd_table``) and evaluated with integer interpolation.
"""
from micropython import const

import lut

_REG_CONFIG = const(0x00)
_REG_RTD_MSB = const(0x01)
_REG_HFT_MSB = const(0x03)
_REG_FAULT = const(0x07)
_WRITE = const(0x80)
_N_REGS = const(8)

_CFG_VBIAS = const(0x80)
_CFG_AUTO = const(0x40)
_CFG_3WIRE = const(0x10)
_CFG_FAULTCLR = const(0x02)
_CFG_50HZ = const(0x01)

# Fault status register bits.
FS_HIGH = const(0x80)
FS_LOW = const(0x40)
FS_REFIN_HIGH = const(0x20)
FS_REFIN_LOW = const(0x10)
FS_RTDIN_LOW = const(0x08)
FS_OVUV = const(0x04)

OK = const(0)
FAULT = const(1)
LOST = const(2)

# Callendar-Van Dusen coefficients of IEC 60751.
CVD_A = 3.9083e-3
CVD_B = -5.775e-7
CVD_C = -4.183e-12


def rtd_resistance(t, r0=100.0):
    """Resistance of a platinum RTD at ``t`` C (IEC 60751)."""
    r = 1.0 + CVD_A * t + CVD_B * t * t
    if t < 0:
        r += CVD_C * (t - 100.0) * t * t * t
    return r0 * r


def rtd_temperature(r, r0=100.0):
    """Inverse of rtd_resistance: temperature in C (quadratic above 0 C, Newton below)."""
    ratio = r / r0
    if ratio >= 1.0:
        return (-CVD_A + (CVD_A * CVD_A - 4.0 * CVD_B * (1.0 - ratio)) ** 0.5) / (2.0 * CVD_B)
    t = (ratio - 1.0) / CVD_A
    for _ in range(20):
        f = rtd_resistance(t, 1.0) - ratio
        d = CVD_A + 2.0 * CVD_B * t + CVD_C * (4.0 * t * t * t - 300.0 * t * t)
        step = f / d
        t -= step
        if abs(step) < 1e-9:
            break
    return t


def code_for(t, r0=100.0, r_ref=430.0):
    """The ideal 15-bit ADC code at ``t`` C."""
    return int(round(rtd_resistance(t, r0) / r_ref * 32768.0))


def cvd_table(r0=100.0, r_ref=430.0, t_lo=-60.0, t_hi=160.0, shift=6):
    """A Lut from the 15-bit ratio code to temperature (C, fixed point) over ``[t_lo, t_hi]``."""
    lo = code_for(t_lo, r0, r_ref)
    hi = code_for(t_hi, r0, r_ref)

    def fn(code):
        return rtd_temperature(code * r_ref / 32768.0, r0)
    return lut.build(fn, lo, hi, shift)


class MAX31865:
    """One converter on ``spi`` selected by ``cs`` (``low()``/``high()``)."""

    def __init__(self, spi, cs, table, wires=3, mains_hz=50):
        self._spi = spi
        self._cs = cs
        self.table = table
        self._cfg = _CFG_VBIAS | _CFG_AUTO | (_CFG_3WIRE if wires == 3 else 0)
        if mains_hz == 50:
            self._cfg |= _CFG_50HZ
        hi = min(table.x_max, 0x7FFF) << 1
        lo = max(table.x0, 0) << 1
        self._wr = bytearray(5)
        self._wr_clr = bytearray(2)
        self._wr_clr[0] = _WRITE | _REG_CONFIG
        self._wr_clr[1] = self._cfg | _CFG_FAULTCLR
        self._thresholds = (hi >> 8, hi & 0xFF, lo >> 8, lo & 0xFF)
        self._tx = bytearray(1 + _N_REGS)
        self._rx = bytearray(1 + _N_REGS)
        self._tx[0] = _REG_CONFIG
        self.code = 0
        self.fault = 0
        cs.high()

    def init(self):
        """Write thresholds, then the configuration (with a fault clear). Allocates nothing."""
        wr = self._wr
        t = self._thresholds
        wr[0] = _WRITE | _REG_HFT_MSB
        wr[1] = t[0]
        wr[2] = t[1]
        wr[3] = t[2]
        wr[4] = t[3]
        self._xfer(wr)
        self._xfer(self._wr_clr)

    def _xfer(self, buf):
        self._cs.low()
        try:
            self._spi.write(buf)
        finally:
            self._cs.high()

    def read(self):
        """Read all registers; return OK, FAULT (see ``.fault``) or LOST; sets ``code``."""
        self._cs.low()
        try:
            self._spi.write_readinto(self._tx, self._rx)
        finally:
            self._cs.high()
        rx = self._rx
        if rx[1 + _REG_CONFIG] & 0xFD != self._cfg:
            return LOST
        lsb = rx[2 + _REG_RTD_MSB]
        self.code = (rx[1 + _REG_RTD_MSB] << 7) | (lsb >> 1)
        self.fault = rx[1 + _REG_FAULT]
        if lsb & 1 or self.fault:
            self._xfer(self._wr_clr)
            return FAULT
        return OK

    def temperature(self):
        """Temperature of the last code as an int in 2**-table.frac C."""
        return self.table.eval(self.code)
