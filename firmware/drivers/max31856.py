"""MAX31856 thermocouple-to-digital converter (Maxim/Analog Devices datasheet 19-7010), SPI mode 1.

The chip linearises the thermocouple voltage with its own cold-junction compensation; the driver
runs it in automatic (continuous) conversion with open-circuit detection and reads all sixteen
registers in one transfer, so a lost configuration (a chip that reset or was unplugged) is
detected together with the fault status. Readings are ints in 1/128 C (``TC_FRAC``).
"""
from micropython import const

_REG_CR0 = const(0x00)
_REG_CR1 = const(0x01)
_REG_MASK = const(0x02)
_REG_CJTH = const(0x0A)
_REG_LTCBH = const(0x0C)
_REG_SR = const(0x0F)
_WRITE = const(0x80)
_N_REGS = const(16)

_CR0_CMODE = const(0x80)  # automatic conversion every ~100 ms
_CR0_OCFAULT_1 = const(0x10)  # open-circuit detection, Rs < 5 kOhm
_CR0_FAULTCLR = const(0x02)
_CR0_50HZ = const(0x01)
TC_TYPE_T = const(0x07)

# Fault status register bits.
SR_CJ_RANGE = const(0x80)
SR_TC_RANGE = const(0x40)
SR_CJ_HIGH = const(0x20)
SR_CJ_LOW = const(0x10)
SR_TC_HIGH = const(0x08)
SR_TC_LOW = const(0x04)
SR_OVUV = const(0x02)
SR_OPEN = const(0x01)
# Faults that make the reading invalid; threshold bits are left to the thresholds' owner.
SR_INVALID = const(0xC3)

TC_FRAC = const(7)  # linearised TC temperature LSB: 2**-7 C
CJ_FRAC = const(6)  # cold-junction temperature LSB: 2**-6 C

# read() results besides OK
OK = const(0)
FAULT = const(1)  # a fault bit of SR_INVALID is set (see .sr)
LOST = const(2)  # the configuration registers do not read back: chip reset, absent or bus fault


class MAX31856:
    """One converter on ``spi`` selected by ``cs`` (an object with ``low()`` and ``high()``).

    The transfer buffers are shared by all instances (class attributes): the chips of a bank are
    read one after the other, and 32 converters would otherwise hold 96 small buffers.
    """
    _wr = bytearray(4)
    _tx = bytearray(1 + _N_REGS)  # all zero: a read from CR0 (0x00) onwards
    _rx = bytearray(1 + _N_REGS)

    def __init__(self, spi, cs, tc_type=TC_TYPE_T, mains_hz=50, averaging=1):
        self._spi = spi
        self._cs = cs
        avg_bits = {1: 0, 2: 1, 4: 2, 8: 3, 16: 4}[averaging]
        self._cr0 = _CR0_CMODE | _CR0_OCFAULT_1 | (_CR0_50HZ if mains_hz == 50 else 0)
        self._cr1 = (avg_bits << 4) | tc_type
        self.sr = 0
        self.raw = 0  # last linearised TC temperature, 1/128 C
        self.cj = 0  # last cold-junction temperature, 1/64 C
        cs.high()

    def init(self):
        """Write CR0, CR1 and the fault mask (faults are read from SR, the FAULT pin is unused).

        Allocates nothing, so the sampler may call it again to recover a chip that reset.
        """
        wr = self._wr
        wr[0] = _WRITE | _REG_CR0
        wr[1] = self._cr0 | _CR0_FAULTCLR
        wr[2] = self._cr1
        wr[3] = 0xFF
        self._cs.low()
        try:
            self._spi.write(wr)
        finally:
            self._cs.high()

    def read(self):
        """Read all registers; return OK, FAULT or LOST. Sets ``raw``, ``cj`` and ``sr``."""
        self._cs.low()
        try:
            self._spi.write_readinto(self._tx, self._rx)
        finally:
            self._cs.high()
        rx = self._rx
        if rx[1 + _REG_CR0] & 0xFD != self._cr0 or rx[1 + _REG_CR1] != self._cr1:
            return LOST
        self.sr = rx[1 + _REG_SR]
        cj = (rx[1 + _REG_CJTH] << 8) | rx[2 + _REG_CJTH]
        if cj & 0x8000:
            cj -= 0x10000
        self.cj = cj >> 2
        self.raw = decode_ltcb(rx[1 + _REG_LTCBH], rx[2 + _REG_LTCBH], rx[3 + _REG_LTCBH])
        if self.sr & SR_INVALID:
            return FAULT
        return OK


def decode_ltcb(hi, mid, lo):
    """Linearised TC temperature registers -> signed int in 1/128 C (19 bits, left-justified)."""
    v = (hi << 11) | (mid << 3) | (lo >> 5)
    if v & 0x40000:
        v -= 0x80000
    return v


def encode_ltcb(raw, out, off):
    """Inverse of decode_ltcb (used by the fake chip): write 3 register bytes at ``out[off]``."""
    v = (raw & 0x7FFFF) << 5
    out[off] = (v >> 16) & 0xFF
    out[off + 1] = (v >> 8) & 0xFF
    out[off + 2] = v & 0xFF
