"""The device configuration: a JSON file merged over built-in defaults, validated, never fatal.

Keys (all optional; see docs/firmware.md for the full reference):

``device_id`` str; ``mains_hz`` 50 or 60; ``rates_mhz`` [fast, slow] in milli-hertz;
``n_anemometers`` (0..8, default 8) and ``n_thermocouples`` (0..32, default 32): how many of the
listed sensors are fitted;
``anemometers`` list (max 8) of {name, location, adc, v_input, t_input, velocity, temperature}
where a calibration is {"type": "linear", "offset": a, "gain": b} or
{"type": "poly", "coeffs": [c0, c1, ...]} of the input voltage in volts;
``adc`` {addresses, pga}; ``thermocouples`` list (max 32) of {name, location};
``thermocouple_type`` "T" (also B E J K N R S); ``operative`` {name, location, r0, r_ref, wires};
``humidity`` {name, location, address}; ``barometer`` {name, location, enabled, address} with
``enabled`` true, false or "auto" (present when a BMP280/BME280 answers).

List entries merge over the default entry of the same index, so ``{"thermocouples": [{"name":
"Brow"}]}`` renames the first site and keeps the other 31; ``n_thermocouples`` drops the tail. A file that does not parse or does not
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
        "n_anemometers": MAX_ANEMOMETERS,
        "n_thermocouples": MAX_THERMOCOUPLES,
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


def _num(value, path):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError("%s: expected a number" % path)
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


def load(text):
    """Parse and validate ``text`` (None: no file). Returns (config, list of error strings)."""
    cfg = defaults()
    if text is None:
        return cfg, []
    try:
        user = json.loads(text)
    except ValueError as e:  # MicroPython raises ValueError for JSON syntax errors
        return cfg, ["config: malformed JSON (%s); using defaults" % (e,)]
    error = validate_merged(cfg, user)
    if error:
        return defaults(), [error + "; using defaults"]
    return cfg, []


def validate_merged(cfg, user=None):
    """Merge ``user`` into ``cfg`` and validate; return an error text or None.

    The checking code lives in ``config_check``, imported only here and dropped afterwards:
    with no configuration file it never occupies the heap.
    """
    import sys
    import config_check
    try:
        if user is not None:
            config_check.merge(cfg, user, "config")
        config_check.validate(cfg)
        error = None
    except (ConfigError, KeyError, TypeError, AttributeError, IndexError) as e:
        error = str(e)
    del sys.modules["config_check"]
    return error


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
