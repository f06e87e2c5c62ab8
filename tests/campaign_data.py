"""Short recordings for the campaign tests, made in this process in a few seconds.

A measurement: the virtual manikin's heat-up (sim://heatup, speed=max) for RECORD_S of device
time; a simulation: the packaged CFD export replayed for the same time. Both carry the test
metadata test_id=HU-07, so a campaign can pair them by that key.
"""
from __future__ import annotations

import math
from pathlib import Path

from tests.host_helpers import EXAMPLE_CFD, tcm_here

RECORD_S = 240
TEST_ID = "HU-07"


def make_recordings(folder: Path) -> tuple[Path, Path]:
    """(measurement.tdms, simulation.tdms) in ``folder``."""
    meas, sim = folder / "measurement.tdms", folder / "simulation.tdms"
    code, _, err = tcm_here("record", "--port", "sim://heatup?speed=max", "--out", meas, "--duration", RECORD_S,
                            "--no-live", "--draws", 0, "--meta", f"test_id={TEST_ID}")
    assert code == 0, err
    code, _, err = tcm_here("replay", EXAMPLE_CFD, "--out", sim, "--duration", RECORD_S, "--draws", 0,
                            "--meta", f"test_id={TEST_ID}")
    assert code == 0, err
    return meas, sim


def same(a, b) -> bool:
    """Value for value: equal, or both NaN."""
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def read_summary(folder: Path) -> list:
    import pyarrow.parquet as pq

    return pq.read_table(folder / "summary.parquet").to_pylist()
