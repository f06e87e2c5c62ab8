"""The simulated ThermoCab seen through the real firmware: Table 2 turbulence statistics and the
heat-up case of the seed paper (section 4) with the host's comfort engine."""
import numpy as np
import pytest

import comfort
from protocol import constants as C
from protocol import manikin
from tests.test_firmware_support import Device, samples

# Table 2 of the paper, measured: mean velocity and standard deviation per probe, m/s
TABLE2 = {"Forehead": (0.11, 0.06), "Neck left": (0.12, 0.07), "Neck right": (0.14, 0.06),
          "Torso middle": (0.33, 0.19), "Abdomen left": (0.23, 0.13), "Abdomen right": (0.39, 0.17),
          "Lower leg left": (0.45, 0.29), "Lower leg right": (0.32, 0.07)}


def stream(until, *args):
    with Device("--scenario", "heatup", *args) as dev:
        dev.next()
        dev.send(C.T_START)
        return dev.until_time(until, timeout=120)


def test_velocity_statistics_follow_table_2():
    msgs = stream(600.0, "--seed", "3")
    v = np.array([m.fields["values"][:8] for m in samples(msgs, 0)])
    assert v.shape[0] == 6001  # 0 .. 600 s at 10 Hz
    assert (v >= 0).all()
    for i, (name, _) in enumerate(manikin.ANEMOMETER_PROBES):
        mean, std = TABLE2[name]
        assert v[:, i].mean() == pytest.approx(mean, rel=0.15), name
        assert v[:, i].std() == pytest.approx(std, rel=0.3), name


def test_seed_makes_runs_reproducible():
    a = [m.fields["values"] for m in samples(stream(5.0, "--seed", "9"), 0)]
    b = [m.fields["values"] for m in samples(stream(5.0, "--seed", "9"), 0)]
    c = [m.fields["values"] for m in samples(stream(5.0, "--seed", "10"), 0)]
    assert a == b and a != c


def test_heatup_reaches_neutral_pmv_near_the_papers_2984_s():
    msgs = stream(3600.0, "--set", "rate_fast=1")  # 1 Hz fast group: same physics, shorter test
    fast, slow = samples(msgs, 0), samples(msgs, 1)[1:]  # the SHT4x is pipelined: RH from 1 s
    t = np.array([m.t_us for m in slow]) / 1e6
    fv = {m.t_us: m.fields["values"] for m in fast}
    locations = [loc for _, loc in manikin.ANEMOMETER_PROBES]
    w = comfort.probe_weights(locations)
    v = np.array([fv[m.t_us][:8] for m in slow])
    ta_probe = np.array([fv[m.t_us][8:16] for m in slow])
    s = np.array([m.fields["values"] for m in slow])
    ta = ta_probe @ w
    # a 60 s moving mean of the velocities, like the host's window
    k = np.ones(60) / 60
    v_body = np.convolve(v @ w, k, mode="same")
    tr = comfort.mean_radiant_temperature(s[:, 32], ta, v_body)
    res = comfort.pmv_ppd(ta, tr, comfort.relative_air_velocity(v_body, 1.1), s[:, 33], 1.1, 1.0,
                          limit_inputs=False)
    pmv = np.clip(np.asarray(res.pmv), -3, 3)
    assert ta[0] < 6.0 and pmv[0] == -3.0  # soaked at 5 C
    assert not np.isnan(pmv).any()
    assert ta[-1] == pytest.approx(29.3, abs=0.7)
    assert (np.diff(s[::60, 32]) > 0).all()  # the operative temperature rises throughout
    assert s[-1, 33] < s[0, 33]  # constant vapour pressure: RH falls as the air warms
    cross = t[np.argmax(pmv >= 0)]
    assert 2900 <= cross <= 3100
