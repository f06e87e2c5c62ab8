"""Readers turn drivers into SAMPLES slots; groups run them. Nothing here allocates per cycle.

Every reader has ``read(frame)`` (fill its slots: a fixed-point value and ST_OK, or NaN with
ST_FAULT / ST_NOT_READY), ``reset()`` (forget pipelined state when streaming starts),
``flag`` (its STATUS fault bit), ``faulty`` (channels in fault after the last cycle) and
``bus_errors`` (OSError count). A failing sensor never stops the loop: an OSError is retried once
at once, then the sensor is skipped for 1, 3, 7, 15, 31 cycles (binary backoff) before the next try.
"""
from array import array

from micropython import const

from protocol import constants as C
from drivers import max31856, max31865, sht4x, bmp280

_MAX_BACKOFF_LOG2 = const(5)
_ADS_MAX_POLLS = const(40)


class Backoff:
    """Per-sensor retry state in two bytearrays (no allocation when used)."""

    def __init__(self, n):
        self.skip = bytearray(n)
        self.fails = bytearray(n)

    def wait(self, i):
        """True (and one cycle less to wait) while sensor ``i`` is backing off."""
        if self.skip[i]:
            self.skip[i] -= 1
            return True
        return False

    def failed(self, i):
        f = self.fails[i]
        if f < _MAX_BACKOFF_LOG2:
            f += 1
            self.fails[i] = f
        self.skip[i] = (1 << f) - 1

    def ok(self, i):
        self.fails[i] = 0

    def clear(self):
        for i in range(len(self.skip)):
            self.skip[i] = 0
            self.fails[i] = 0


def _fault(frame, slot):
    frame.set_nan(slot)
    frame.set_status(slot, C.ST_FAULT)


def _not_ready(frame, slot):
    frame.set_nan(slot)
    frame.set_status(slot, C.ST_NOT_READY)


class ThermocoupleReader:
    """MAX31856 converters in slots ``slot0 ..``; values in 1/128 C."""
    flag = C.F_THERMOCOUPLE

    def __init__(self, chips, slot0):
        self._chips = chips
        self._n = len(chips)
        self._slot0 = slot0
        self._backoff = Backoff(self._n)
        self._reinit = bytearray(self._n)
        self.faulty = 0
        self.bus_errors = 0
        self.last_sr = bytearray(self._n)  # fault status of the last reading, for diagnostics

    def init(self):
        for chip in self._chips:
            try:
                chip.init()
            except OSError:
                self.bus_errors += 1

    def reset(self):
        self._backoff.clear()

    def read(self, frame):
        faulty = 0
        backoff = self._backoff
        for i in range(self._n):
            slot = self._slot0 + i
            if backoff.wait(i):
                _fault(frame, slot)
                faulty += 1
                continue
            chip = self._chips[i]
            try:
                r = chip.read()
            except OSError:
                self.bus_errors += 1
                r = -1
            if r == max31856.OK:
                frame.set_fixed(slot, chip.raw, max31856.TC_FRAC)
                frame.set_status(slot, C.ST_OK)
                backoff.ok(i)
                self._reinit[i] = 0
                self.last_sr[i] = 0
                continue
            if r == max31856.FAULT:
                self.last_sr[i] = chip.sr
            else:  # configuration lost (reset, unplugged) or bus error: configure again
                try:
                    chip.init()
                except OSError:
                    self.bus_errors += 1
                if not self._reinit[i]:  # first time: the next conversion tells
                    self._reinit[i] = 1
                    _not_ready(frame, slot)
                    continue
                self.last_sr[i] = 0xFF
                backoff.failed(i)
            _fault(frame, slot)
            faulty += 1
        self.faulty = faulty


class AnemometerReader:
    """ADS1115 chips converting in parallel; probe p gives velocity in slot ``v_slot0 + p`` and
    air temperature in ``t_slot0 + p`` through its calibration tables (lut.Lut of the count)."""
    flag = C.F_ANEMOMETER

    def __init__(self, adcs, probe_adc, v_inputs, t_inputs, v_luts, t_luts, v_slot0, t_slot0):
        self._adcs = adcs
        self._nadc = len(adcs)
        self._probe_adc = bytearray(probe_adc)
        self._v_in = bytearray(v_inputs)
        self._t_in = bytearray(t_inputs)
        self._v_luts = v_luts
        self._t_luts = t_luts
        self._np = len(probe_adc)
        self._v_slot0 = v_slot0
        self._t_slot0 = t_slot0
        self._raw = array("i", [0] * (4 * self._nadc))
        self._good = bytearray(self._nadc)
        self._backoff = Backoff(self._nadc)
        self.faulty = 0
        self.bus_errors = 0
        self.reason = "ADC does not answer"

    def init(self):
        pass

    def reset(self):
        self._backoff.clear()

    def _start(self, c, ch):
        adc = self._adcs[c]
        try:
            adc.start(ch)
            return True
        except OSError:
            self.bus_errors += 1
        try:
            adc.start(ch)
            return True
        except OSError:
            self.bus_errors += 1
        return False

    def _collect(self, c, ch):
        adc = self._adcs[c]
        for attempt in range(2):
            try:
                for _ in range(_ADS_MAX_POLLS):
                    if adc.ready():
                        self._raw[4 * c + ch] = adc.read()
                        return True
                self.reason = "ADC conversion timeout"
                return False
            except OSError:
                self.bus_errors += 1
                self.reason = "ADC does not answer"
        return False

    def read(self, frame):
        good = self._good
        backoff = self._backoff
        nadc = self._nadc
        for c in range(nadc):
            good[c] = 0 if backoff.wait(c) else 1
        for ch in range(4):
            for c in range(nadc):
                if good[c] and not self._start(c, ch):
                    good[c] = 0
                    backoff.failed(c)
            for c in range(nadc):
                if good[c] and not self._collect(c, ch):
                    good[c] = 0
                    backoff.failed(c)
        for c in range(nadc):
            if good[c]:
                backoff.ok(c)
        faulty = 0
        raw = self._raw
        for p in range(self._np):
            c = self._probe_adc[p]
            vs = self._v_slot0 + p
            ts = self._t_slot0 + p
            if good[c]:
                lut = self._v_luts[p]
                frame.set_fixed(vs, lut.eval(raw[4 * c + self._v_in[p]]), lut.frac)
                frame.set_status(vs, C.ST_OK)
                lut = self._t_luts[p]
                frame.set_fixed(ts, lut.eval(raw[4 * c + self._t_in[p]]), lut.frac)
                frame.set_status(ts, C.ST_OK)
            else:
                _fault(frame, vs)
                _fault(frame, ts)
                faulty += 2
        self.faulty = faulty


class _SlotReader:
    """One chip read into one slot, with the retry backoff after bus errors."""

    def __init__(self, chip, slot):
        self._chip = chip
        self._slot = slot
        self._backoff = Backoff(1)
        self.faulty = 0
        self.bus_errors = 0

    def reset(self):
        self._backoff.clear()

    def _backing_off(self, frame):
        """Mark the slot faulty; True (the slot holds a fault) while the backoff lasts."""
        self.faulty = 1
        if self._backoff.wait(0):
            _fault(frame, self._slot)
            return True
        return False


class OperativeReader(_SlotReader):
    """The MAX31865 of the operative-temperature ellipsoid in one slot."""
    flag = C.F_OPERATIVE

    def __init__(self, chip, slot):
        _SlotReader.__init__(self, chip, slot)
        self._reinit = False
        self.last_fault = 0

    def init(self):
        try:
            self._chip.init()
        except OSError:
            self.bus_errors += 1

    def read(self, frame):
        if self._backing_off(frame):
            return
        slot = self._slot
        chip = self._chip
        try:
            r = chip.read()
        except OSError:
            self.bus_errors += 1
            r = -1
        if r == max31865.OK:
            table = chip.table
            if table.inside(chip.code):
                frame.set_fixed(slot, table.eval(chip.code), table.frac)
                frame.set_status(slot, C.ST_OK)
                self._backoff.ok(0)
                self._reinit = False
                self.last_fault = 0
                self.faulty = 0
                return
            self.last_fault = 0xC0  # out of the table: as a threshold fault
        elif r == max31865.FAULT:
            self.last_fault = chip.fault
        else:  # configuration lost or bus error: configure again
            try:
                chip.init()
            except OSError:
                self.bus_errors += 1
            if not self._reinit:
                self._reinit = True
                _not_ready(frame, slot)
                self.faulty = 0
                return
            self.last_fault = 0xFF
            self._backoff.failed(0)
        _fault(frame, slot)


class HumidityReader:
    """SHT4x, pipelined: RH in ``rh_slot``, its temperature in ``t_slot`` (both 2**-16 units)."""
    flag = C.F_HUMIDITY

    def __init__(self, chip, rh_slot, t_slot):
        self._chip = chip
        self._rh = rh_slot
        self._t = t_slot
        self._pending = False
        self._failing = False  # until the next good reading, a cycle without a result is a fault
        self._backoff = Backoff(1)
        self.faulty = 0
        self.bus_errors = 0
        self.crc_errors = 0
        self.reason = ""

    def init(self):
        try:
            self._chip.reset()
        except OSError:
            self.bus_errors += 1

    def reset(self):
        self._backoff.clear()
        self._pending = False
        self._failing = False

    def _fault(self, frame):
        _fault(frame, self._rh)
        _fault(frame, self._t)
        self.faulty = 2
        self._failing = True

    def read(self, frame):
        chip = self._chip
        self.faulty = 0
        if self._backoff.wait(0):
            self._pending = False
            self._fault(frame)
            return
        if self._pending:
            try:
                r = chip.read()
                if r == sht4x.OK:
                    frame.set_fixed(self._rh, chip.humidity(), sht4x.FRAC)
                    frame.set_status(self._rh, C.ST_OK)
                    frame.set_fixed(self._t, chip.temperature(), sht4x.FRAC)
                    frame.set_status(self._t, C.ST_OK)
                    self._backoff.ok(0)
                    self._failing = False
                else:
                    self.crc_errors += 1
                    self.reason = "CRC mismatch"
                    self._fault(frame)
            except OSError:
                self.bus_errors += 1
                self.reason = "sensor does not answer"
                self._fault(frame)
                self._backoff.failed(0)
                self._pending = False
                return
        elif self._failing:
            self._fault(frame)
        else:
            _not_ready(frame, self._rh)
            _not_ready(frame, self._t)
        try:
            chip.start()
            self._pending = True
        except OSError:
            self.bus_errors += 1
            try:
                chip.start()
                self._pending = True
            except OSError:
                self.bus_errors += 1
                self.reason = "sensor does not answer"
                self._pending = False
                self._backoff.failed(0)


class BarometerReader(_SlotReader):
    """BMP280/BME280 pressure (Pa) in one slot."""
    flag = C.F_BAROMETER

    def __init__(self, chip, slot):
        _SlotReader.__init__(self, chip, slot)
        self.reason = ""

    def init(self):
        pass

    def read(self, frame):
        if self._backing_off(frame):
            return
        slot = self._slot
        chip = self._chip
        try:
            r = chip.read()
            if r == bmp280.LOST:
                chip.init()
            if r != bmp280.OK:
                _not_ready(frame, slot)
                self.faulty = 0
                return
        except OSError:
            self.bus_errors += 1
            self.reason = "sensor does not answer"
            self._backoff.failed(0)
            _fault(frame, slot)
            return
        p = chip.pressure()
        if p < 0:
            self.reason = "pressure out of range"
            _fault(frame, slot)
            return
        frame.set_fixed(slot, p, chip.p_tab.frac)
        frame.set_status(slot, C.ST_OK)
        self._backoff.ok(0)
        self.faulty = 0


class Group:
    """One acquisition group: its readers, its preallocated SAMPLES frame and its rate."""

    def __init__(self, gid, name, rate_mhz, count, readers, frame):
        self.gid = gid
        self.name = name
        self.rate_mhz = rate_mhz
        self.count = count
        self.readers = readers
        self.frame = frame
        self.prev_status = bytearray(count)

    def cycle(self):
        """Run every reader into the frame (the part of the sample cycle before encoding)."""
        frame = self.frame
        for r in self.readers:
            r.read(frame)

    def reset(self):
        for r in self.readers:
            r.reset()

    def fault_flags(self):
        flags = 0
        for r in self.readers:
            if r.faulty:
                flags |= r.flag
        return flags

    def bus_errors(self):
        n = 0
        for r in self.readers:
            n += r.bus_errors
        return n
