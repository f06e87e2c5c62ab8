"""Transient rules on the operative temperature (ISO 7730:2005 clause 8; windows: comfort.validity)."""

import numpy as np
import pytest

import comfort
from comfort import flags
from comfort.validity import TransientMonitor, transient_flags

T = np.arange(0.0, 5400.0, 1.0)  # 1.5 h at 1 Hz


def test_steady_has_no_flags():
    rng = np.random.default_rng(0)
    y = 22.0 + 0.1 * rng.standard_normal(T.size)  # 0.1 K sensor noise
    assert not transient_flags(T, y).any()


def test_drift_threshold():
    """4 K/h is flagged once 300 s of history exist; 1 K/h never (threshold 2 K/h)."""
    f = transient_flags(T, 20.0 + 4.0 * T / 3600.0)
    assert not (f[:299] & flags.TRANSIENT_DRIFT).any()
    assert (f[300:] & flags.TRANSIENT_DRIFT).all()
    assert not (f[300:] & (flags.TRANSIENT_CYCLE | flags.TRANSIENT_DROP)).any()
    assert not transient_flags(T, 20.0 + 1.0 * T / 3600.0).any()
    # falling drifts count too (but 4 K/h falling is 0.33 K per 5 min: no drop)
    f = transient_flags(T, 20.0 - 4.0 * T / 3600.0)
    assert (f[300:] & flags.TRANSIENT_DRIFT).all() and not (f & flags.TRANSIENT_DROP).any()


def test_cycle_threshold():
    """Cycles of 1.5 K peak-to-peak (10 min period) are flagged; 0.8 K are not."""
    big = transient_flags(T, 22.0 + 0.75 * np.sin(2 * np.pi * T / 600.0))
    assert (big[900:] & flags.TRANSIENT_CYCLE).all()
    small = transient_flags(T, 22.0 + 0.4 * np.sin(2 * np.pi * T / 600.0))
    assert not (small & flags.TRANSIENT_CYCLE).any()


def test_drop_holds_30_minutes():
    """A 2 K step down at t = 1000 s flags [1000, 2800) s (30 min); a step up flags nothing."""
    y = np.where(T < 1000, 24.0, 22.0)
    f = transient_flags(T, y)
    drop = (f & flags.TRANSIENT_DROP) != 0
    assert not drop[T < 1000].any()
    assert drop[(T >= 1000) & (T < 2800)].all()
    assert not drop[T >= 2800].any()
    up = transient_flags(T, np.where(T < 1000, 22.0, 24.0))
    assert not (up & flags.TRANSIENT_DROP).any()


def test_streaming_equals_batch_and_bounded():
    rng = np.random.default_rng(3)
    y = 22 + 0.75 * np.sin(2 * np.pi * T / 700) + np.where(T > 3000, -2, 0) + 0.05 * rng.standard_normal(T.size)
    ref = transient_flags(T, y)
    mon = TransientMonitor()
    out, i = [], 0
    while i < T.size:
        k = int(rng.integers(1, 200))
        out.append(mon.update(T[i:i + k], y[i:i + k]))
        i += k
        assert mon._t.size <= 901
    assert np.array_equal(np.concatenate(out), ref)


def test_nan_samples_skipped():
    y = 20.0 + 4.0 * T / 3600.0
    y[500:510] = np.nan
    f = transient_flags(T, y)
    assert (f[500:510] == 0).all() and (f[600:] & flags.TRANSIENT_DRIFT).all()


def test_bad_input():
    with pytest.raises(ValueError):
        transient_flags([0, 1, 2], [1.0, 2.0])
    with pytest.raises(ValueError):
        transient_flags([0, 2, 1], [1.0, 2.0, 3.0])
