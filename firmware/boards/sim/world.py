"""The simulated world: the ThermoCab model, turbulence and faults, written into the fake chips.

``step_to(vt)`` is called by the board when the virtual clock has advanced (between sample
cycles, never inside one): it integrates the model, draws the fluctuations and precomputes every
register the drivers will read. Fast quantities (anemometer voltages) are refreshed at every step,
slow ones (thermocouples, Pt100, SHT4x, BMP280) at most every SLOW_REFRESH_US.
"""
from array import array

from boards.sim import chamber

SLOW_REFRESH_US = 250000
TC_NOISE = 0.04  # K, standard deviation of a thermocouple reading
ANEM_T_NOISE = 0.05  # K, air temperature fluctuation seen by an anemometer probe
RTD_NOISE = 0.005  # K
RH_NOISE = 0.08  # %RH
P_NOISE = 1.5  # Pa


class Inverse:
    """Volts for a calibrated quantity: the inverse of a calibration over the ADC range
    (closed form for a linear one, a table of float32 otherwise)."""

    def __init__(self, cal, fn, v_hi, n=128):
        self.linear = None
        if cal.get("type") == "linear":
            self.linear = (float(cal.get("offset", 0.0)), float(cal["gain"]))
            return
        self.vs = array("f", [v_hi * i / n for i in range(n + 1)])
        self.qs = array("f", [fn(v) for v in self.vs])
        self.sign = 1.0 if self.qs[n] >= self.qs[0] else -1.0

    def __call__(self, q):
        if self.linear is not None:
            a, b = self.linear
            return (q - a) / b
        qs = self.qs
        vs = self.vs
        sg = self.sign
        q *= sg
        last = len(qs) - 1
        if q <= qs[0] * sg:
            return vs[0]
        if q >= qs[last] * sg:
            return vs[last]
        lo, hi = 0, last
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if qs[mid] * sg <= q:
                lo = mid
            else:
                hi = mid
        q0 = qs[lo] * sg
        d = qs[hi] * sg - q0
        f = (q - q0) / d if d else 0.0
        return vs[lo] + f * (vs[hi] - vs[lo])


class World:
    def __init__(self, clock, chips, cab, cfg, schedule, gauss, steady_v=None):
        from config import check_calibration  # firmware's own calibration parser
        self.clock = clock
        self.chips = chips
        self.cab = cab
        self.schedule = schedule
        self.gauss = gauss
        self.vt_last = clock.vt
        self.slow_last = None
        probes = cfg["anemometers"][:cfg["n_anemometers"]]
        fs = cfg["adc"]["pga_mv"] / 1000.0
        self.inv_v = [Inverse(p["velocity"], check_calibration(p["velocity"], ""), fs)
                      for p in probes]
        self.inv_t = [Inverse(p["temperature"], check_calibration(p["temperature"], ""), fs)
                      for p in probes]
        self.probe_map = [(p["adc"], p["v_input"], p["t_input"]) for p in probes]
        self.probe_locations = [p["location"] for p in probes]
        self.tc_locations = [t["location"] for t in cfg["thermocouples"]]
        means, stds = [], []
        table = {name: (m, s) for name, m, s in chamber.TABLE2_MEASURED}
        for i, p in enumerate(probes):
            m, s = table.get(p["name"], chamber.TABLE2_MEASURED[i % 8][1:])
            if steady_v is not None:
                s = steady_v * s / m
                m = steady_v
            means.append(m)
            stds.append(s)
        cab.v_mean = sum(means) / len(means) if means else 0.1
        self.turb = chamber.Turbulence(means, stds, gauss)
        self.velocities = [0.0] * len(probes)
        self.volts = [[0.0] * 4 for _ in chips["ads"]]
        self.active_faults = []
        self.step_to(clock.vt, force=True)

    def _apply_faults(self, t):
        ch = self.chips
        active = self.schedule.active(t)
        if not active and not self.active_faults:
            return
        self.active_faults = active
        bank = ch["tc"]
        for i in range(bank.n):
            bank.open[i] = 0
        ch["rtd"].open = False
        ch["sht"].crc_fault = False
        ch["i2c"].cost_us = 0
        state = {}  # type: dict
        for f in active:
            if f.kind == "tc_open":
                bank.open[f.target] = 1
            elif f.kind == "rtd_open":
                ch["rtd"].open = True
            elif f.kind == "sht_crc":
                ch["sht"].crc_fault = True
            elif f.kind == "slow_i2c":
                ch["i2c"].cost_us = f.target
            elif f.kind == "nack":
                state.setdefault(f.target, "nack")
            elif f.kind == "removed":
                state[f.target] = "removed"
        for name, chip in self._named():
            s = state.get(name)
            chip.set_present(s != "removed", s == "nack")
        for i in range(bank.n):
            bank.set_present(i, state.get("tc%d" % i) != "removed")

    def _named(self):
        ch = self.chips
        out = [("ads%d" % i, c) for i, c in enumerate(ch["ads"])]
        out += [("sht", ch["sht"]), ("bmp", ch["bmp"]), ("rtd", ch["rtd"])]
        return out

    def step_to(self, vt, force=False):
        dt = (vt - self.vt_last) / 1e6
        if dt <= 0 and not force:
            return
        self.vt_last = vt
        cab = self.cab
        if dt > 0:
            cab.step(dt)
            self.turb.step(min(dt, 10.0))
        if self.schedule is not None:
            self._apply_faults(vt / 1e6)
        g = self.gauss
        self.turb.values(self.velocities)
        volts = self.volts
        for p, (adc, vin, tin) in enumerate(self.probe_map):
            volts[adc][vin] = self.inv_v[p](self.velocities[p])
            t = cab.local_air(self.probe_locations[p]) + ANEM_T_NOISE * g()
            volts[adc][tin] = self.inv_t[p](t)
        for i, chip in enumerate(self.chips["ads"]):
            chip.set_inputs(volts[i])
        if force or self.slow_last is None or vt - self.slow_last >= SLOW_REFRESH_US:
            self.slow_last = vt
            self._slow(g)

    def _slow(self, g):
        cab = self.cab
        ch = self.chips
        w = cab.p["tc_shell"]
        t_cj = cab.tm + 2.0  # the converters sit inside the manikin, slightly self-heated
        bank = ch["tc"]
        for i in range(bank.n):
            loc = self.tc_locations[i] if i < len(self.tc_locations) else "chest"
            t = (1.0 - w) * cab.local_air(loc) + w * cab.tm + TC_NOISE * g()
            bank.set_temperature(i, t, t_cj)
        from drivers.max31865 import rtd_resistance
        ch["rtd"].set_resistance(rtd_resistance(cab.to + RTD_NOISE * g()))
        t_sht = cab.local_air("chest") + 0.01 * g()
        rh = cab.rh(t_sht) + RH_NOISE * g()
        ch["sht"].set_values(t_sht, max(0.0, min(100.0, rh)))
        ch["bmp"].set_values(t_cj, cab.p["p"] + P_NOISE * g())

    def truth(self):
        """The model's state (for tests and stderr diagnostics)."""
        cab = self.cab
        return {"t": cab.t, "ta": cab.ta, "tr": cab.tr(), "to": cab.to, "rh": cab.rh(cab.ta),
                "v_mean": cab.v_mean, "t_in": cab.t_in}

    def __repr__(self):
        return "World(t=%.1f)" % self.cab.t

