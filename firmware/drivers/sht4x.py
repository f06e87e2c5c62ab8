"""Sensirion SHT4x relative humidity and temperature sensor (datasheet SHT4x v6.6), I2C.

A measurement is a one-byte command, ~8.3 ms of conversion (the sensor NACKs reads meanwhile) and
six bytes: T (2) + CRC-8, RH (2) + CRC-8. The sampler pipelines it: each cycle reads the result of
the command issued by the previous cycle, then issues the next one, so nobody waits.
Results are exact integers in 2**-16 C and 2**-16 %RH.
"""
from micropython import const

ADDRESS = const(0x44)
CMD_MEASURE_HIGH = const(0xFD)
CMD_MEASURE_MEDIUM = const(0xF6)
CMD_MEASURE_LOW = const(0xE0)
CMD_SERIAL = const(0x89)
CMD_SOFT_RESET = const(0x94)
MEASURE_US = const(8300)  # high repeatability, maximum

FRAC = const(16)

OK = const(0)
CRC_ERROR = const(1)


def crc8(buf, off, n):
    """Sensirion CRC-8: polynomial 0x31, init 0xFF, no reflection; crc8(b'\\xbe\\xef') == 0x92."""
    crc = 0xFF
    for i in range(off, off + n):
        crc ^= buf[i]
        for _ in range(8):
            if crc & 0x80:
                crc = ((crc << 1) ^ 0x31) & 0xFF
            else:
                crc = (crc << 1) & 0xFF
    return crc


def temperature_fixed(raw):
    """T = -45 + 175 * raw / (2**16 - 1) C, as an int in 2**-16 C (within one LSB)."""
    p = 175 * raw
    return -45 * 65536 + p + p // 65535


def humidity_fixed(raw):
    """RH = -6 + 125 * raw / (2**16 - 1) %, in 2**-16 %, clipped to 0..100 % as advised."""
    p = 125 * raw
    v = -6 * 65536 + p + p // 65535
    if v < 0:
        return 0
    if v > 100 * 65536:
        return 100 * 65536
    return v


class SHT4x:
    """One sensor on ``i2c``; ``start()`` then, after MEASURE_US, ``read()``."""

    def __init__(self, i2c, address=ADDRESS):
        self._i2c = i2c
        self.address = address
        self._cmd = bytearray(1)
        self._buf = bytearray(6)
        self.t_raw = 0
        self.rh_raw = 0
        self.serial = 0

    def _command(self, cmd):
        self._cmd[0] = cmd
        self._i2c.writeto(self.address, self._cmd)

    def reset(self):
        """Soft reset (about 1 ms); raises OSError when no sensor answers."""
        self._command(CMD_SOFT_RESET)

    def start(self):
        """Issue a high-repeatability measurement."""
        self._command(CMD_MEASURE_HIGH)

    def read(self):
        """Fetch the six result bytes; OK or CRC_ERROR. OSError (NACK) while still measuring."""
        buf = self._buf
        self._i2c.readfrom_into(self.address, buf)
        if crc8(buf, 0, 2) != buf[2] or crc8(buf, 3, 2) != buf[5]:
            return CRC_ERROR
        self.t_raw = (buf[0] << 8) | buf[1]
        self.rh_raw = (buf[3] << 8) | buf[4]
        return OK

    def temperature(self):
        """Last temperature in 2**-16 C."""
        return temperature_fixed(self.t_raw)

    def humidity(self):
        """Last relative humidity in 2**-16 %."""
        return humidity_fixed(self.rh_raw)
