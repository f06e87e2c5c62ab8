"""`tcm evaluate`: a recording's comfort groups computed again, same layout, sensor data unchanged."""
import numpy as np
import pytest
from nptdms import TdmsFile

from host.tdms import layout
from tests.host_helpers import EXAMPLE_CFD, tcm


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    out = tmp_path_factory.mktemp("evaluate") / "sim.tdms"
    result = tcm("replay", EXAMPLE_CFD, "--out", out)
    assert result.returncode == 0, result.stderr
    return out


def test_same_inputs_give_the_streamed_comfort_values(recording, tmp_path):
    # Reference: the recorder's streaming evaluation of the same file; batch and streaming are one
    # implementation, so they agree to float round-off (1e-9).
    out = tmp_path / "again.tdms"
    assert tcm("evaluate", recording, "--out", out).returncode == 0
    a, b = TdmsFile.read(recording), TdmsFile.read(out)
    assert [g.name for g in a.groups()] == [g.name for g in b.groups()]
    for group in a.groups():
        for channel in group.channels():
            if group.name in layout.UNGRIDDED_GROUPS:  # the markers' text: copied as it is
                np.testing.assert_array_equal(b[group.name][channel.name][:], channel[:])
                continue
            np.testing.assert_allclose(b[group.name][channel.name][:], channel[:], atol=1e-9, equal_nan=True)
    assert b.properties["source"] == layout.SOURCE_SIMULATION


def test_other_clothing_changes_pmv_only(recording, tmp_path):
    out = tmp_path / "warmer.tdms"
    assert tcm("evaluate", recording, "--out", out, "--clo", "1.5").returncode == 0
    a, b = TdmsFile.read(recording), TdmsFile.read(out)
    pmv_a, pmv_b = a[layout.COMFORT]["PMV model"][:], b[layout.COMFORT]["PMV model"][:]
    finite = np.isfinite(pmv_a)
    assert np.all(pmv_b[finite] > pmv_a[finite])  # more clothing is warmer (ISO 7730 model monotonic in clo)
    np.testing.assert_array_equal(a[layout.THERMOCOUPLES]["Forehead"][:], b[layout.THERMOCOUPLES]["Forehead"][:])
    np.testing.assert_allclose(b[layout.DRAUGHT]["Forehead"][:], a[layout.DRAUGHT]["Forehead"][:], atol=1e-9)
    assert b.properties["clothing_clo"] == 1.5


@pytest.mark.parametrize("make_args, message", [
    (lambda rec, tmp: [rec, "--out", rec], "must not be the input"),
    (lambda rec, tmp: [tmp / "none.tdms", "--out", tmp / "o.tdms"], "no such file"),
    (lambda rec, tmp: [rec, "--out", tmp / "o.tdms", "--clo", "3"], "clo"),
])
def test_bad_input(recording, tmp_path, make_args, message):
    result = tcm("evaluate", *make_args(recording, tmp_path))
    assert result.returncode == 2 and message in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "o.tdms").exists()
