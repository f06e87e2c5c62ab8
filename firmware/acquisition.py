"""Build the drivers, readers, groups and the channel table from a configuration and a board.

Channel order (index = position in the CHANNEL table; slot = position in its group's SAMPLES):
``protocol.manikin.channel_descriptors`` (fast group 0: velocities, then air temperatures of the
probes; slow group 1: thermocouples, operative temperature, humidity, the humidity sensor's
temperature, the pressure when a barometer is present). The readers' slots follow that order.
"""
import json

from protocol import codec, manikin

import config
import lut
import sampler
from drivers import ads1115, bmp280, max31856, max31865, sht4x

LINEAR_SHIFT = 12  # calibration table step for a linear calibration: 4096 counts (exact)
POLY_SHIFT = 8  # and for a polynomial: 256 counts (interpolation error far below the noise)


def calibration_lut(cal, full_scale_uv, path, cache=None):
    """A Lut from the ADS1115 count (0..32767) to the calibrated quantity; probes with the same
    calibration share one table (``cache``: dict keyed by the calibration's JSON text)."""
    key = None
    if cache is not None:
        key = json.dumps(cal)
        if key in cache:
            return cache[key]
    fn = config.check_calibration(cal, path)
    volts_per_count = full_scale_uv / 1e6 / 32768.0
    shift = LINEAR_SHIFT if cal.get("type") == "linear" else POLY_SHIFT
    table = lut.build(lambda count: fn(count * volts_per_count), 0, 32767, shift)
    if cache is not None:
        cache[key] = table
    return table


class Acquisition:
    """Everything the app needs: ``groups`` (fast, slow), ``channels`` (CHANNEL field tuples)
    and ``errors`` (texts of problems found while setting up, sent as LOG warnings)."""

    def __init__(self, board, cfg):
        self.errors = []  # type: list
        self.channels = []  # type: list
        # The tables first, while the heap still has large free blocks; small objects after.
        baro = cfg["barometer"]
        barometer = None
        if baro["enabled"]:
            chip = bmp280.BMP280(board.i2c, baro["address"])
            try:
                chip.setup()
                barometer = chip
            except (OSError, ValueError) as e:
                if baro["enabled"] is True:
                    self.errors.append("barometer at 0x%02x: not found (%s)" % (baro["address"], e))
        op = cfg["operative"]
        table = max31865.cvd_table(op["r0"], op["r_ref"])
        pga = config.ADC_PGA_MV.index(cfg["adc"]["pga_mv"])
        adcs = [ads1115.ADS1115(board.i2c, a, pga=pga) for a in cfg["adc"]["addresses"]]
        probes = cfg["anemometers"][:cfg["n_anemometers"]]
        v_luts, t_luts = [], []
        cache = {}  # type: dict
        for i, p in enumerate(probes):
            path = "anemometers[%d]" % i
            v_luts.append(calibration_lut(p["velocity"], adcs[0].full_scale_uv, path + ".velocity",
                                          cache))
            t_luts.append(calibration_lut(p["temperature"], adcs[0].full_scale_uv,
                                          path + ".temperature", cache))
        del cache
        n_p = len(probes)
        anem = sampler.AnemometerReader(
            adcs, [p["adc"] for p in probes], [p["v_input"] for p in probes],
            [p["t_input"] for p in probes], v_luts, t_luts, 0, n_p)

        tc_type = config.TC_TYPES[cfg["thermocouple_type"]]
        tcs = []
        tc_cfg = cfg["thermocouples"][:cfg["n_thermocouples"]]
        for i in range(len(tc_cfg)):
            tcs.append(max31856.MAX31856(board.spi, board.tc_cs(i), tc_type, cfg["mains_hz"]))
        tc_reader = sampler.ThermocoupleReader(tcs, 0)

        rtd = max31865.MAX31865(board.spi, board.rtd_cs(), table, op["wires"], cfg["mains_hz"])
        n_tc = len(tcs)
        op_reader = sampler.OperativeReader(rtd, n_tc)

        hum = cfg["humidity"]
        sht = sht4x.SHT4x(board.i2c, hum["address"])
        hum_reader = sampler.HumidityReader(sht, n_tc + 1, n_tc + 2)
        slow_readers = [tc_reader, op_reader, hum_reader]  # type: list

        if barometer is not None:
            slow_readers.append(sampler.BarometerReader(barometer, n_tc + 3))
        fast, slow = manikin.channel_descriptors(
            [(p["name"], p["location"]) for p in probes], [(t["name"], t["location"]) for t in tc_cfg],
            (op["name"], op["location"]), (hum["name"], hum["location"]),
            (baro["name"], baro["location"]) if barometer is not None else None)

        for reader in [anem] + slow_readers:
            reader.init()
        rates = cfg["rates_mhz"]
        self.groups = []
        self.channels = [None] * (len(fast) + len(slow))
        index = 0
        for gid, (readers, descs) in enumerate(((
                [anem], fast), (slow_readers, slow))):
            frame = codec.SamplesFrame(gid, len(descs))
            self.groups.append(sampler.Group(gid, manikin.GROUP_NAMES[gid], rates[gid],
                                             len(descs), readers, frame))
            for slot, (name, quantity, location, sensor) in enumerate(descs):
                self.channels[index] = (index, gid, slot, name, quantity, manikin.UNITS[quantity],
                                        location, sensor)
                index += 1
        # STATUS flag of each slot, for fault-change logs
        self.tc_reader = tc_reader
        self.op_reader = op_reader
        self.hum_reader = hum_reader
        self.anem_reader = anem
        self.n_tc = len(tcs)
        self.op_slot = op_reader._slot

    def describe(self, gid, slot):
        """A short reason for a channel's fault (for LOG messages; allocates)."""
        if gid == 0:
            return self.anem_reader.reason
        if slot < self.n_tc:
            sr = self.tc_reader.last_sr[slot]
            if sr == 0xFF:
                return "converter does not answer"
            names = []
            for bit, name in ((max31856.SR_OPEN, "open circuit"), (max31856.SR_OVUV, "over/under voltage"),
                              (max31856.SR_TC_RANGE, "thermocouple out of range"),
                              (max31856.SR_CJ_RANGE, "cold junction out of range")):
                if sr & bit:
                    names.append(name)
            return ", ".join(names) or "fault status 0x%02x" % sr
        if slot == self.op_slot:
            f = self.op_reader.last_fault
            if f == 0xFF:
                return "converter does not answer"
            return "RTD fault status 0x%02x" % f
        for r in self.groups[1].readers:
            if getattr(r, "_slot", None) == slot or getattr(r, "_rh", None) == slot \
                    or getattr(r, "_t", None) == slot:
                return r.reason
        return "fault"
