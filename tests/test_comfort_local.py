"""Local discomfort, radiant temperature, air properties, categories and weights."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import comfort

# The seed paper's Table 2: probe, then (v_mean m/s, Tu %, DR %) for measurement and simulation.
TABLE2 = [
    ("Forehead", (0.11, 49.5, 26.6), (0.10, 44.6, 19.8)),
    ("Neck left", (0.12, 63.2, 30.1), (0.13, 47.4, 33.0)),
    ("Neck right", (0.14, 47.0, 34.1), (0.12, 46.4, 28.2)),
    ("Torso middle", (0.33, 56.2, 100.0), (0.26, 48.9, 83.9)),
    ("Abdomen left", (0.23, 56.6, 79.1), (0.47, 37.2, 100.0)),
    ("Abdomen right", (0.39, 43.6, 100.0), (0.41, 47.9, 100.0)),
    ("Lower leg left", (0.45, 65.6, 100.0), (0.30, 31.1, 78.2)),
    ("Lower leg right", (0.32, 22.2, 73.7), (0.20, 27.2, 44.6)),
]


def _dr_range(v, tu, ta_lo=5.0, ta_hi=5.8):
    """DR over the rounding box of the printed inputs: v +- 0.005 m/s, Tu +- 0.05 %, and the
    local air temperature, which the paper does not print, in 5.0-5.8 degC (operative 5.4 degC,
    probe air temperatures within about 0.4 K of it)."""
    V, T, A = np.meshgrid(np.linspace(v - 0.005, v + 0.005, 21), np.linspace(tu - 0.05, tu + 0.05, 3),
                          np.linspace(ta_lo, ta_hi, 17))
    d = comfort.draught_rate(A, V, T)
    return d.min(), d.max()


def test_table2_forehead():
    """Paper Table 2, forehead (measured): 0.11 m/s, Tu 49.5 % at about 5.4 degC -> about 26 %.

    Tolerance: the printed 26.6 % must lie in the DR range of the inputs' rounding box
    (see _dr_range); at exactly 5.4 degC, 0.11 m/s, 49.5 % the formula gives 25.8 %.
    """
    assert float(comfort.draught_rate(5.4, 0.11, 49.5)) == pytest.approx(25.78, abs=0.05)
    lo, hi = _dr_range(0.11, 49.5)
    assert lo <= 26.6 <= hi


def test_table2_torso_middle_capped():
    """Paper Table 2, torso middle (measured): 0.33 m/s, Tu 56.2 % -> 100 % (capped, eq. 3)."""
    assert float(comfort.draught_rate(5.4, 0.33, 56.2)) == 100.0


@pytest.mark.parametrize("probe,meas,sim", TABLE2, ids=[r[0] for r in TABLE2])
def test_table2_all_rows(probe, meas, sim):
    """Every printed DR of Table 2 lies in the DR range of its rounding box (_dr_range).

    Exception: 'Neck left' measured prints 30.1 % where the box gives 30.2-35.3 %; the paper
    does not print the probe air temperature, and 30.1 % needs about 6 degC at the neck, so that
    row gets a 0.5 % margin (the only one).
    """
    for (v, tu, dr), margin in ((meas, 0.5 if probe == "Neck left" else 0.0), (sim, 0.0)):
        lo, hi = _dr_range(v, tu)
        assert lo - margin <= dr <= hi + margin, (probe, v, tu, dr, lo, hi)


def test_draught_rate_edges():
    """ISO 7730 6.2: v < 0.05 m/s is taken as 0.05 (DR = 0); DR capped at 100; ta > 34 -> 0."""
    assert comfort.draught_rate(20.0, 0.02, 40.0) == 0.0
    assert comfort.draught_rate(20.0, 0.05, 40.0) == 0.0
    assert comfort.draught_rate(10.0, 1.0, 60.0) == 100.0
    assert comfort.draught_rate(36.0, 0.3, 40.0) == 0.0
    # hand-computed: (34-20) * 0.15^0.62 * (0.37*0.2*40 + 3.14)
    assert comfort.draught_rate(20.0, 0.2, 40.0) == pytest.approx(14 * 0.15 ** 0.62 * 6.1, rel=1e-12)
    r = comfort.draught_rate([20.0, np.nan], [0.2, 0.2], 40.0)
    assert np.isnan(r[1]) and np.isfinite(r[0])
    assert np.isnan(comfort.draught_rate(20.0, -0.1, 40.0))
    with pytest.raises(ValueError, match="ta_local"):
        comfort.draught_rate(np.zeros(2), np.zeros(3), 40.0)


@settings(max_examples=300, deadline=None)
@given(ta=st.floats(10, 33), v=st.floats(0.06, 1.0), tu=st.floats(0, 80), dv=st.floats(0.001, 0.5),
       dtu=st.floats(0.1, 30))
def test_dr_rises_with_v_and_tu(ta, v, tu, dv, dtu):
    """DR is non-decreasing in v and Tu (strictly below the cap) for ta < 34 (eq. 3)."""
    d0 = float(comfort.draught_rate(ta, v, tu))
    d1 = float(comfort.draught_rate(ta, v + dv, tu))
    d2 = float(comfort.draught_rate(ta, v, tu + dtu))
    assert d1 >= d0 and d2 >= d0
    if d1 < 100.0:
        assert d1 > d0
    if d2 < 100.0:
        assert d2 > d0


def test_turbulence_intensity():
    """Eqs. 4-5: Tu = 100 * std(ddof=1) / mean; NaN samples ignored; n < 2 -> NaN."""
    rng = np.random.default_rng(1)
    v = rng.uniform(0.1, 0.5, (4, 50))
    assert np.allclose(comfort.turbulence_intensity(v),
                       100 * v.std(axis=1, ddof=1) / v.mean(axis=1), rtol=1e-12)
    w = v.copy()
    w[0, :10] = np.nan
    assert comfort.turbulence_intensity(w)[0] == pytest.approx(
        100 * v[0, 10:].std(ddof=1) / v[0, 10:].mean(), rel=1e-12)
    assert np.allclose(comfort.turbulence_intensity(v.T, axis=0), comfort.turbulence_intensity(v))
    assert np.isnan(comfort.turbulence_intensity([0.2]))
    assert comfort.turbulence_intensity([0.2, 0.2, 0.2]) == pytest.approx(0.0, abs=1e-12)


def test_vertical_pd():
    """Eq. 6 at hand-computed points; flag at >= 8 K; NaN stays NaN."""
    r = comfort.vertical_pd(np.array([0.0, 3.0, 7.99, 8.0, np.nan]))
    assert r.pd[0] == pytest.approx(100 / (1 + np.exp(5.76)), rel=1e-12)
    assert r.pd[1] == pytest.approx(100 / (1 + np.exp(5.76 - 2.568)), rel=1e-12)
    assert list(r.outside_model) == [False, False, False, True, False]
    assert np.isnan(r.pd[4])
    pd, out = comfort.vertical_pd(2.0)
    assert 1.5 < pd < 2.0 and not out


def test_mean_radiant_temperature():
    """Eqs. 7-8. Expected values: the equations evaluated by hand (forced and free branch),
    and t_r = t_o when t_o = t_a (tolerance 1e-9 K)."""
    assert comfort.mean_radiant_temperature(22.0, 22.0, 0.2) == pytest.approx(22.0, abs=1e-9)
    # forced: h = 18 * 0.2^0.55
    h = 18 * 0.2 ** 0.55
    tr = ((24 + 273.15) ** 4 + h / (0.95 * 5.670374419e-8) * 2.0) ** 0.25 - 273.15
    assert comfort.mean_radiant_temperature(24.0, 22.0, 0.2) == pytest.approx(tr, abs=1e-9)
    # free: v = 0 -> h = 3 * 2^0.25
    h = 3 * 2 ** 0.25
    tr = ((24 + 273.15) ** 4 + h / (0.95 * 5.670374419e-8) * 2.0) ** 0.25 - 273.15
    assert comfort.mean_radiant_temperature(24.0, 22.0, 0.0) == pytest.approx(tr, abs=1e-9)
    assert comfort.probe_convection_coefficient(24.0, 22.0, 0.0) == pytest.approx(3 * 2 ** 0.25)
    # operative above air means radiant above operative, and vice versa
    assert comfort.mean_radiant_temperature(20.0, 22.0, 0.1) < 20.0
    assert np.isnan(comfort.mean_radiant_temperature(20.0, 22.0, -0.1))
    with pytest.raises(ValueError, match="t_air"):
        comfort.mean_radiant_temperature(np.zeros(2), np.zeros(3), 0.1)


def test_vapour_pressure_annex_d():
    """Annex D: pa = rh*10*exp(16.6536 - 4030.183/(ta+235)); 20 degC 50 % ~ 1169 Pa (the
    saturation pressure at 20 degC is 2339 Pa, tables)."""
    assert comfort.vapour_pressure(20.0, 50.0) == pytest.approx(1169.5, abs=2.0)
    assert comfort.vapour_pressure(20.0, 100.0) == pytest.approx(2339.0, rel=0.002)


def test_moist_air_density_and_velocity_correction():
    """Dry air at 20 degC, 101325 Pa: 1.2041 kg/m3 (ISO 2533 / tables, 0.05 %); at the
    reference conditions the correction is 1; the correction is rho_ref / rho."""
    assert comfort.moist_air_density(20.0, 0.0, 101325.0) == pytest.approx(1.2041, rel=5e-4)
    assert comfort.correct_velocity(0.3, 20.0, 0.0, 101325.0) == pytest.approx(0.3, rel=1e-12)
    # lower pressure -> lower density -> a mass-flux sensor under-reads -> correction > 1
    c = comfort.correct_velocity(1.0, 20.0, 0.0, 90000.0)
    assert c == pytest.approx(101325.0 / 90000.0, rel=1e-12)
    # humid air is lighter: a small (< 1 %) upward correction at 20 degC 50 %
    h = comfort.correct_velocity(1.0, 20.0, 50.0, 101325.0)
    assert 1.0 < h < 1.01
    assert np.isnan(comfort.correct_velocity(-0.1, 20.0, 50.0, 101325.0))
    with pytest.raises(ValueError, match="v_indicated"):
        comfort.correct_velocity(np.zeros(2), np.zeros(3), 50.0, 101325.0)


def test_categories_table_a1():
    """ISO 7730 Table A.1 bands: PMV 0.2/0.5/0.7, DR 10/20/30 %, PD 3/5/10 %; NaN -> -1."""
    assert list(comfort.category_pmv([0.0, -0.19, 0.2, 0.49, -0.5, 0.69, 0.7, 2.0, np.nan])) == \
        [0, 0, 1, 1, 2, 2, 3, 3, -1]
    assert list(comfort.category_dr([5, 10, 19.9, 20, 29, 30, np.nan])) == [0, 1, 1, 2, 2, 3, -1]
    assert list(comfort.category_vertical([2.9, 3, 4.9, 5, 9.9, 10])) == [0, 1, 1, 2, 2, 3]


def test_weights_default_and_override():
    """Default table sums to 100 (Lund-Browder surface fractions); per-probe weights share a
    location's weight equally and sum to 1; user override replaces the table."""
    assert sum(comfort.DEFAULT_WEIGHTS.values()) == pytest.approx(100.0)
    w = comfort.probe_weights(["head", "neck", "neck", "chest"])
    assert w.sum() == pytest.approx(1.0)
    assert w[1] == w[2] == pytest.approx(w[0] * (2 / 2) / 7)
    w2 = comfort.probe_weights(["head", "foot"], {"head": 1.0, "foot": 3.0})
    assert list(w2) == [0.25, 0.75]
    with pytest.raises(ValueError, match="elbow"):
        comfort.probe_weights(["elbow"])
    with pytest.raises(ValueError):
        comfort.probe_weights(["head"], {"head": -1.0})
    m = comfort.weighted_mean(np.array([[10.0, 20.0], [np.nan, 20.0], [np.nan, np.nan]]), [0.25, 0.75])
    assert m[0] == pytest.approx(17.5) and m[1] == 20.0 and np.isnan(m[2])
