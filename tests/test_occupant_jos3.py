"""JOS-3 (comfort.occupant.jos3) against its reference implementation and a published validation.

References: pythermalcomfort 4.8.1's ``JOS3`` (the model's reference code, MIT; a test extra, never a
runtime dependency), and Hardy & Stolwijk (1966), J. Appl. Physiol. 21, 1799-1806, Fig. 2, the
cold-step experiment Takahashi et al. (2021) validate JOS-3 with. All tests that import
pythermalcomfort run in one xdist worker: its import compiles numba kernels (about 2 s).
"""
import importlib.util

import numpy as np
import pytest

from comfort.occupant import jos3 as J
from comfort.occupant import jos3_network as N
from comfort.occupant.clothing import segment_clo
from tests.needs import need

pytestmark = pytest.mark.xdist_group("pythermalcomfort")

BODIES = {  # (height m, weight kg, age, sex, fat %): the standard body and every branch of the tables
    "standard": (1.72, 74.43, 20, "male", 15),
    "older woman": (1.60, 58.0, 66, "female", 30),
    "tall heavy man": (1.95, 110.0, 45, "male", 10),
}


def reference(height, weight, age, sex, fat):
    """pythermalcomfort's JOS3 for one body, seated."""
    need(importlib.util.find_spec("pythermalcomfort") is not None,
         "pythermalcomfort is not installed (pip install '.[test]')")
    from pythermalcomfort.models import JOS3

    model = JOS3(height=height, weight=weight, age=age, sex=sex, fat=fat)
    model.posture = "sitting"
    return model


def ours(height, weight, age, sex, fat):
    return J.Occupants(J.Body.of(height, weight, age, sex, fat), "sitting")


def run_both(body, phases, dt):
    """Both models through ``phases`` [(ta, tr, v, rh, clo per segment, par, seconds)]."""
    ref, occ = reference(*body), ours(*body)
    for ta, tr, v, rh, clo, par, seconds in phases:
        ref.tdb, ref.tr, ref.v, ref.rh, ref.clo, ref.par = ta, tr, v, rh, clo, par
        steps = int(seconds / dt)
        ref.simulate(steps, dtime=dt)
        for _ in range(steps):
            occ.step(ta, tr, v, rh, clo, par, dt)
    return ref, occ


@pytest.mark.parametrize("name", BODIES)
def test_steady_uniform_environment_matches_pythermalcomfort(name):
    """3 h at 22 degC (air and radiant), 50 % rh, 0.1 m/s, the office ensemble at 0.8 clo, par 1.2:
    every skin and core temperature within 0.05 K of pythermalcomfort's JOS3 (the issue's bound;
    the set points differ by < 0.01 K, module jos3's docstring)."""
    clo = segment_clo(0.8, "office")
    ref, occ = run_both(BODIES[name], [(22.0, 22.0, 0.1, 50.0, clo, 1.2, 3 * 3600)], dt=60.0)
    np.testing.assert_allclose(occ.t_skin_c[0], ref.t_skin, atol=0.05)
    np.testing.assert_allclose(occ.t_core_c[0], ref.t_core, atol=0.05)
    assert occ.t_skin_mean_c[0] == pytest.approx(ref.t_skin_mean, abs=0.05)


def test_step_from_28_to_5_degc_matches_pythermalcomfort():
    """Transient: 30 min at 28 degC, then 60 min at 5 degC with 0.3 m/s on the body (forced
    convection), the winter ensemble at 1.0 clo, 10 s steps: every skin and core temperature within
    0.05 K of the reference at every minute (skin falls by about 10 K, so a wrong coefficient
    shows at once; the bound is the set points' < 0.01 K difference with margin)."""
    body = BODIES["standard"]
    clo = segment_clo(1.0, "winter")
    ref, occ = reference(*body), ours(*body)
    worst = 0.0
    for ta, v, minutes in ((28.0, 0.1, 30), (5.0, 0.3, 60)):
        ref.tdb, ref.tr, ref.v, ref.rh, ref.clo, ref.par = ta, ta, v, 50.0, clo, 1.2
        for _ in range(minutes):
            ref.simulate(6, dtime=10.0)
            for _ in range(6):
                occ.step(ta, ta, v, 50.0, clo, 1.2, 10.0)
            worst = max(worst, np.abs(occ.t_skin_c[0] - ref.t_skin).max(), np.abs(occ.t_core_c[0] - ref.t_core).max())
    assert ref.t_skin_mean < 30.0  # the cold phase cooled the skin a lot
    assert worst < 0.05


def test_same_arithmetic_as_pythermalcomfort_given_its_setpoint_temperature(monkeypatch):
    """With the operative temperature pythermalcomfort's set-point search ends at (its damped
    iteration on PMV rounded to 0.01), all 85 node temperatures agree to 1e-9 K after the set-point
    search and after 2 h of mixed steps (the same equations; what remains is float rounding)."""
    body = BODIES["older woman"]
    ref = reference(*body)
    monkeypatch.setattr(J.Occupants, "neutral_operative_c", lambda self, *a, **k: np.full(self.n, ref.tdb[0]))
    occ = ours(*body)
    np.testing.assert_allclose(occ.t_body_c[0], ref._t_body, atol=1e-9)
    v = np.linspace(0.05, 0.8, 17)  # natural and forced convection on different segments
    clo = segment_clo(0.6, "summer")
    for ta, tr, rh, par in ((15.0, 25.0, 30.0, 1.4), (38.0, 45.0, 70.0, 1.2)):
        ref.tdb, ref.tr, ref.v, ref.rh, ref.clo, ref.par = ta, tr, v, rh, clo, par
        ref.simulate(60, dtime=60.0)
        for _ in range(60):
            occ.step(ta, tr, v, rh, clo, par, 60.0)
    np.testing.assert_allclose(occ.t_body_c[0], ref._t_body, atol=1e-9)


def test_a_batch_is_its_occupants_one_by_one_and_both_solvers_agree(monkeypatch):
    """Ten bodies stepped together equal each stepped alone (1e-10 K: the batch only vectorises),
    through the tree elimination (a batch of 10) and the dense LU (one occupant)."""
    h, w = np.linspace(1.5, 2.0, 10), np.linspace(50.0, 120.0, 10)
    age, fat = np.linspace(18, 85, 10), np.linspace(5, 35, 10)
    sex = ["male", "female"] * 5
    batch = J.Occupants(J.Body.of(h, w, age, sex, fat))
    assert len(batch.body) >= N.Network.DENSE_BELOW
    single = [J.Occupants(J.Body.of(h[i], w[i], age[i], sex[i], fat[i])) for i in range(10)]
    ta = np.linspace(5.0, 30.0, 17)
    for _ in range(20):
        batch.step(ta, ta + 2.0, 0.3, 40.0, 0.7, np.linspace(1.0, 2.0, 10), 30.0)
        for i, one in enumerate(single):
            one.step(ta, ta + 2.0, 0.3, 40.0, 0.7, 1.0 + i / 9.0, 30.0)
    np.testing.assert_allclose(batch.t_body_c, np.vstack([s.t_body_c for s in single]), atol=1e-10)


def test_changed_clothing_activity_or_posture_take_effect_at_the_next_step():
    """The terms kept between steps for a fixed clothing, activity and posture are made again
    when one of them changes: the same temperatures, exactly, as an occupant whose terms are
    made anew at every step."""
    ta = np.linspace(15.0, 30.0, 17)
    kept, anew = ours(*BODIES["standard"]), ours(*BODIES["standard"])
    for clo, par, posture in ((0.5, 1.2, "sitting"), (0.5, 1.2, "sitting"), (1.2, 1.2, "sitting"),
                              (1.2, 1.8, "sitting"), (1.2, 1.8, "standing")):
        kept.posture = anew.posture = posture
        anew._fixed_of = None
        kept.step(ta, ta, 0.3, 40.0, clo, par, 60.0)
        anew.step(ta, ta, 0.3, 40.0, clo, par, 60.0)
        assert np.array_equal(kept.t_body_c, anew.t_body_c), (clo, par, posture)


# Hardy & Stolwijk (1966), Fig. 2: three seated men in shorts, 60 min at 28 degC, 120 min at
# 18 degC, 60 min at 28 degC (40 % rh); mean skin and rectal temperature at the end of each
# period, read off the figure (as digitised for JOS-3's validation, to 0.1 K).
HARDY_STOLWIJK_SUBJECTS = ([1.91, 1.91, 1.88], [77.2, 84.5, 92.7], [25, 26, 22])
HARDY_STOLWIJK = {60: (34.1, 37.1), 180: (28.4, 37.0), 240: (32.3, 36.6)}


def test_hardy_and_stolwijk_1966_cold_step_as_in_the_jos3_validation():
    """Takahashi et al. (2021) validate JOS-3 with this experiment (the three subjects' bodies,
    10 x 600 s at 28 degC before, nude, par 1.2); the model follows the measurement within 1.0 K
    mean skin and 0.3 K rectal (pelvis core) temperature at the end of each period. The bounds are
    what the reference implementation reaches here (0.3-0.8 K and 0.1-0.25 K), rounded up: the
    test shows the published comparison reproduced, not a new accuracy claim."""
    occ = J.Occupants(J.Body.of(*HARDY_STOLWIJK_SUBJECTS), "sitting")
    for _ in range(10):
        occ.step(28.0, 28.0, 0.1, 40.0, 0.0, 1.2, 600.0)
    at = {}
    minute = 0
    for ta, minutes in ((28.0, 60), (18.0, 120), (28.0, 60)):
        for _ in range(minutes):
            occ.step(ta, ta, 0.1, 40.0, 0.0, 1.2, 60.0)
            minute += 1
            at[minute] = (occ.t_skin_mean_c.mean(), occ.t_core_c[:, 4].mean())
    for minute, (skin, rectal) in HARDY_STOLWIJK.items():
        assert at[minute][0] == pytest.approx(skin, abs=1.0), minute
        assert at[minute][1] == pytest.approx(rectal, abs=0.3), minute
    assert at[180][0] < at[60][0] - 4.0  # the cold period cools the skin by several kelvin


@pytest.mark.parametrize("posture", ["sitting", "lying"])  # lying: the exchange depends on the skin, step by step
def test_a_run_is_its_steps_one_by_one(monkeypatch, posture):
    """``Occupants.run`` (the exchange with the environment of many steps at once, in blocks of
    ``EXCHANGE_ROWS`` steps) ends every step where a ``step`` call after the other does, within
    1e-12 K (the order of a sum may differ between one row and many)."""
    monkeypatch.setattr(J.Occupants, "EXCHANGE_ROWS", 7)  # several blocks, the last one short
    ta = np.linspace(5.0, 30.0, 50)[:, None, None] + np.linspace(0.0, 2.0, 17)  # (50, 1, 17)
    v = np.linspace(0.05, 0.8, 17)  # natural and forced convection
    dt = np.linspace(1.0, 120.0, 50)
    at_once, one_by_one = ours(*BODIES["standard"]), ours(*BODIES["standard"])
    at_once.posture = one_by_one.posture = posture
    path = at_once.run(ta, ta - 2.0, v, 50.0, 0.7, 1.3, dt)
    assert path.shape == (50, 1, 85)
    for k in range(50):
        one_by_one.step(ta[k], ta[k] - 2.0, v, 50.0, 0.7, 1.3, dt[k])
        np.testing.assert_allclose(path[k], one_by_one.t_body_c, atol=1e-12, rtol=0, err_msg=k)
    np.testing.assert_array_equal(at_once.t_body_c, path[-1])


def test_bad_inputs_are_refused_by_name():
    occ = J.Occupants(J.Body.of())
    with pytest.raises(ValueError, match="rh"):
        occ.step(20.0, 20.0, 0.1, 120.0, 0.5, 1.2, 1.0)
    with pytest.raises(ValueError, match="par"):
        occ.step(20.0, 20.0, 0.1, 50.0, 0.5, 0.9, 1.0)
    with pytest.raises(ValueError, match="ta"):
        occ.step(np.nan, 20.0, 0.1, 50.0, 0.5, 1.2, 1.0)
    before = occ.t_body_c.copy()
    with pytest.raises(ValueError, match="steps"):  # a run is checked whole, before its first step
        occ.run(20.0, 20.0, 0.1, 50.0, 0.5, 1.2, [60.0, 0.0])
    with pytest.raises(ValueError, match="tr"):
        occ.run(20.0, np.array([20.0, np.inf])[:, None, None], 0.1, 50.0, 0.5, 1.2, [60.0, 60.0])
    np.testing.assert_array_equal(occ.t_body_c, before)
    with pytest.raises(ValueError, match="height"):
        J.Body.of(height_m=3.5)
    with pytest.raises(ValueError, match="sex"):
        J.Body.of(sex="other")
    with pytest.raises(ValueError, match="posture"):
        J.Occupants(J.Body.of(), "kneeling")
