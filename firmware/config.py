"""The device configuration: a JSON file merged over built-in defaults, validated, never fatal.

Keys (all optional; see docs/firmware.md for the full reference):

``device_id`` str; ``mains_hz`` 50 or 60; ``rates_mhz`` [fast, slow] in milli-hertz;
``anemometers`` list (max 8) of {name, location, adc, v_input, t_input, velocity, temperature}
where a calibration is {"type": "linear", "offset": a, "gain": b} or
{"type": "poly", "coeffs": [c0, c1, ...]} of the input voltage in volts;
``adc`` {addresses, pga}; ``thermocouples`` list (max 32) of {name, location};
``thermocouple_type`` "T" (also B E J K N R S); ``operative`` {name, location, r0, r_ref, wires};
``humidity`` {name, location, address}; ``barometer`` {name, location, enabled, address} with
``enabled`` true, false or "auto" (present when a BMP280/BME280 answers).

List entries merge over the default entry of the same index, so ``{"thermocouples": [{"name":
"Brow"}]}`` renames the first site and keeps the other 31. A file that does not parse or does not
validate is reported (``load`` returns the error texts, the app sends them as LOG errors and sets
the config fault flag) and the built-in defaults are used instead.
"""
import json

from protocol import manikin

MAX_ANEMOMETERS = 8
MAX_THERMOCOUPLES = 32
MIN_RATE_MHZ = 10  # 0.01 Hz; periods stay far below the 2**29 us reach of ticks_diff
TC_TYPES = {"B": 0, "E": 1, "J": 2, "K": 3, "N": 4, "R": 5, "S": 6, "T": 7}
ADC_PGA_MV = (6144, 4096, 2048, 1024, 512, 256)
MAX_NAME = 40


def defaults():
    """A fresh copy of the built-in configuration (the sensor layout of protocol/manikin.py)."""
    anemometers = []
    for p, (name, location) in enumerate(manikin.ANEMOMETER_PROBES):
        anemometers.append({
            "name": name, "location": location,
            "adc": p // 2, "v_input": 2 * (p % 2), "t_input": 2 * (p % 2) + 1,
            # a 0-10 V probe output through a 1:4 divider: 0-5 m/s and -20..80 C over 0-2.5 V
            "velocity": {"type": "linear", "offset": 0.0, "gain": 2.0},
            "temperature": {"type": "linear", "offset": -20.0, "gain": 40.0},
        })
    return {
        "device_id": "",
        "mains_hz": 50,
        "rates_mhz": list(manikin.DEFAULT_RATE_MHZ),
        "anemometers": anemometers,
        "adc": {"addresses": [0x48, 0x49, 0x4A, 0x4B], "pga_mv": 4096},
        "thermocouples": [{"name": n, "location": loc} for n, loc in manikin.THERMOCOUPLE_SITES],
        "thermocouple_type": "T",
        "operative": {"name": manikin.OPERATIVE_PROBE[0], "location": manikin.OPERATIVE_PROBE[1],
                      "r0": 100.0, "r_ref": 430.0, "wires": 3},
        "humidity": {"name": manikin.HUMIDITY_PROBE[0], "location": manikin.HUMIDITY_PROBE[1],
                     "address": 0x44},
        "barometer": {"name": manikin.BAROMETER[0], "location": manikin.BAROMETER[1],
                      "enabled": "auto", "address": 0x76},
    }


class ConfigError(Exception):
    pass


def _merge(base, user, path):
    if not isinstance(user, dict):
        raise ConfigError("%s: expected an object" % path)
    for key, value in user.items():
        if key not in base:
            raise ConfigError("%s: unknown key %r" % (path, key))
        old = base[key]
        if isinstance(old, dict) and key not in ("velocity", "temperature"):
            _merge(old, value, path + "." + key)
        elif isinstance(old, list) and old and isinstance(old[0], dict):
            if not isinstance(value, list):
                raise ConfigError("%s.%s: expected a list" % (path, key))
            merged = []
            for i, item in enumerate(value):
                entry = dict(old[i]) if i < len(old) else dict(old[-1])
                if i >= len(old) and "name" not in item:
                    raise ConfigError("%s.%s[%d]: a new entry needs a name" % (path, key, i))
                _merge(entry, item, "%s.%s[%d]" % (path, key, i))
                merged.append(entry)
            base[key] = merged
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


def check_calibration(cal, path):
    """Validate a calibration object; return the float function of volts it describes."""
    if not isinstance(cal, dict):
        raise ConfigError("%s: expected an object" % path)
    kind = cal.get("type")
    if kind == "linear":
        a = _num(cal.get("offset", 0.0), path + ".offset")
        b = _num(cal.get("gain"), path + ".gain")
        return lambda v: a + b * v
    if kind == "poly":
        cs = cal.get("coeffs")
        if not isinstance(cs, list) or not 1 <= len(cs) <= 6:
            raise ConfigError("%s.coeffs: expected 1 to 6 numbers" % path)
        for i, c in enumerate(cs):
            _num(c, "%s.coeffs[%d]" % (path, i))
        cs = [float(c) for c in cs]

        def fn(v):
            y = 0.0
            for c in reversed(cs):
                y = y * v + c
            return y
        return fn
    raise ConfigError("%s.type: expected \"linear\" or \"poly\"" % path)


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
    probes = cfg["anemometers"]
    if len(probes) > MAX_ANEMOMETERS:
        raise ConfigError("anemometers: at most %d" % MAX_ANEMOMETERS)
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
    if len(tcs) > MAX_THERMOCOUPLES:
        raise ConfigError("thermocouples: at most %d" % MAX_THERMOCOUPLES)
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


def load(text):
    """Parse and validate ``text`` (None: no file). Returns (config, list of error strings)."""
    cfg = defaults()
    if text is None:
        return cfg, []
    try:
        user = json.loads(text)
        _merge(cfg, user, "config")
        validate(cfg)
    except ValueError as e:  # json (MicroPython raises ValueError for syntax errors)
        return defaults(), ["config: malformed JSON (%s); using defaults" % (e,)]
    except (ConfigError, KeyError, TypeError, AttributeError) as e:
        return defaults(), ["%s; using defaults" % (e,)]
    return cfg, []


def apply_overrides(cfg, pairs):
    """Apply ``KEY=VALUE`` overrides of top-level scalar keys (sim --set); unknown keys are
    returned for the caller (the scenario takes them)."""
    rest = []
    for key, value in pairs:
        if key in ("device_id",):
            cfg[key] = value
        elif key == "mains_hz":
            cfg[key] = int(value)
        elif key == "rate_fast":
            cfg["rates_mhz"][0] = int(float(value) * 1000)
        elif key == "rate_slow":
            cfg["rates_mhz"][1] = int(float(value) * 1000)
        elif key == "barometer":
            cfg["barometer"]["enabled"] = value not in ("0", "false", "no", "off")
        else:
            rest.append((key, value))
    return rest
