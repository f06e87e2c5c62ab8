"""Validation of a configuration (imported only when there is a file or an override to check)."""
from protocol import manikin

from config import (ADC_PGA_MV, MAX_ANEMOMETERS, MAX_NAME, MAX_THERMOCOUPLES, MIN_RATE_MHZ,
                    TC_TYPES, ConfigError, check_calibration)


def merge(base, user, path):
    if not isinstance(user, dict):
        raise ConfigError("%s: expected an object" % path)
    for key, value in user.items():
        if key not in base:
            raise ConfigError("%s: unknown key %r" % (path, key))
        old = base[key]
        if isinstance(old, dict) and key not in ("velocity", "temperature"):
            merge(old, value, path + "." + key)
        elif isinstance(old, list) and old and isinstance(old[0], dict):
            if not isinstance(value, list):
                raise ConfigError("%s.%s: expected a list" % (path, key))
            if len(value) > len(old):
                raise ConfigError("%s.%s: at most %d entries" % (path, key, len(old)))
            for i, item in enumerate(value):
                entry = dict(old[i])
                merge(entry, item, "%s.%s[%d]" % (path, key, i))
                old[i] = entry
        else:
            base[key] = value


def _num(value, path, lo=None, hi=None):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError("%s: expected a number" % path)
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ConfigError("%s: %s out of range [%s, %s]" % (path, value, lo, hi))
    return value


def _int(value, path, lo, hi):
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError("%s: expected an integer" % path)
    return _num(value, path, lo, hi)


def _str(value, path):
    if not isinstance(value, str) or not value or len(value) > MAX_NAME:
        raise ConfigError("%s: expected a string of 1 to %d characters" % (path, MAX_NAME))
    return value


def validate(cfg):
    """Raise ConfigError on the first problem of a merged configuration."""
    if not isinstance(cfg["device_id"], str) or len(cfg["device_id"]) > MAX_NAME:
        raise ConfigError("device_id: expected a string")
    if cfg["mains_hz"] not in (50, 60):
        raise ConfigError("mains_hz: expected 50 or 60")
    rates = cfg["rates_mhz"]
    if not isinstance(rates, list) or len(rates) != 2:
        raise ConfigError("rates_mhz: expected [fast, slow]")
    for g in range(2):
        _int(rates[g], "rates_mhz[%d]" % g, MIN_RATE_MHZ, manikin.MAX_RATE_MHZ[g])
    adc = cfg["adc"]
    addrs = adc["addresses"]
    if not isinstance(addrs, list) or not 1 <= len(addrs) <= 4:
        raise ConfigError("adc.addresses: expected 1 to 4 addresses")
    for i, a in enumerate(addrs):
        _int(a, "adc.addresses[%d]" % i, 0x48, 0x4B)
    if adc["pga_mv"] not in ADC_PGA_MV:
        raise ConfigError("adc.pga_mv: expected one of %s" % (ADC_PGA_MV,))
    _int(cfg["n_anemometers"], "n_anemometers", 0, MAX_ANEMOMETERS)
    _int(cfg["n_thermocouples"], "n_thermocouples", 0, MAX_THERMOCOUPLES)
    probes = cfg["anemometers"]
    for i, p in enumerate(probes):
        path = "anemometers[%d]" % i
        _str(p["name"], path + ".name")
        _str(p["location"], path + ".location")
        _int(p["adc"], path + ".adc", 0, len(addrs) - 1)
        _int(p["v_input"], path + ".v_input", 0, 3)
        _int(p["t_input"], path + ".t_input", 0, 3)
        check_calibration(p["velocity"], path + ".velocity")
        check_calibration(p["temperature"], path + ".temperature")
    tcs = cfg["thermocouples"]
    for i, t in enumerate(tcs):
        _str(t["name"], "thermocouples[%d].name" % i)
        _str(t["location"], "thermocouples[%d].location" % i)
    if cfg["thermocouple_type"] not in TC_TYPES:
        raise ConfigError("thermocouple_type: expected one of B E J K N R S T")
    op = cfg["operative"]
    _str(op["name"], "operative.name")
    _str(op["location"], "operative.location")
    _num(op["r0"], "operative.r0", 50.0, 1500.0)
    _num(op["r_ref"], "operative.r_ref", 1.5 * op["r0"], 20.0 * op["r0"])
    if op["wires"] not in (2, 3, 4):
        raise ConfigError("operative.wires: expected 2, 3 or 4")
    hum = cfg["humidity"]
    _str(hum["name"], "humidity.name")
    _str(hum["location"], "humidity.location")
    _int(hum["address"], "humidity.address", 0x44, 0x46)
    baro = cfg["barometer"]
    _str(baro["name"], "barometer.name")
    _str(baro["location"], "barometer.location")
    if baro["enabled"] not in (True, False, "auto"):
        raise ConfigError("barometer.enabled: expected true, false or \"auto\"")
    _int(baro["address"], "barometer.address", 0x76, 0x77)


