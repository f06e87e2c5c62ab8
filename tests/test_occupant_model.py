"""The occupant of a recording: start state, clothing, the manikin-to-segment mapping, held inputs,
streaming (comfort.occupant.model, start, clothing, mapping).

References: the definitions in those modules' docstrings (the room start is JOS-3 stepped in the
room; clothing scales an ensemble to the whole-body clo; a segment's climate is the area-weighted
mean of its locations), checked against direct computation.
"""
import numpy as np
import pytest

from comfort.occupant import clothing as C
from comfort.occupant.jos3 import Body, Occupants
from comfort.occupant.mapping import InputHold, SegmentInputs
from comfort.occupant.model import OccupantModel
from comfort.occupant.segments import INDEX, N_SEGMENTS, SEGMENTS
from comfort.occupant.start import StartSpec


def test_start_text_round_trips_and_bad_starts_say_why():
    default = StartSpec()
    assert default.text() == "room ta_c=22 rh_pct=50 v_m_s=0.1 minutes=60 step_s=60"
    assert StartSpec.parse(default.text()) == default
    assert StartSpec.parse("room ta_c=20 minutes=30") == StartSpec(ta_c=20.0, minutes=30.0)
    assert StartSpec.parse("neutral").text() == "neutral"
    for bad, why in (("sofa", "expected room or neutral"), ("room ta=20", "not one of"),
                     ("room minutes=abc", "not a number"), ("room rh_pct=150", "outside 0-100"),
                     ("neutral minutes=5", "neutral takes no keys")):
        with pytest.raises(ValueError, match=why):
            StartSpec.parse(bad)


def test_the_room_start_is_jos3_stepped_in_the_room():
    """Default start: the neutral state, then 60 x 60 s at 22 degC, 50 % rh, 0.1 m/s in the
    test's clothing and activity (1e-12 K against stepping it by hand)."""
    clo = C.segment_clo(1.0, "winter")
    model = OccupantModel(par=1.3, clo=1.0, clothing="winter")
    by_hand = Occupants(Body.of(), "sitting")
    for _ in range(60):
        by_hand.step(22.0, 22.0, 0.1, 50.0, clo, 1.3, 60.0)
    np.testing.assert_allclose(model.occupants.t_body_c, by_hand.t_body_c, atol=1e-12)
    neutral = OccupantModel(par=1.3, clo=1.0, clothing="winter", start=StartSpec.parse("neutral"))
    np.testing.assert_allclose(neutral.occupants.t_body_c, Occupants(Body.of(), "sitting").t_body_c, atol=1e-12)


def test_clothing_scales_an_ensemble_to_the_whole_body_clo():
    """An ensemble at its own whole-body clo is its table; at another clo every segment scales by
    the ratio; without a name the nearest ensemble (1.2 clo -> winter, 1.39)."""
    name, whole, local = "winter", C.ENSEMBLES["winter"][1], np.array(C.ENSEMBLES["winter"][2])
    np.testing.assert_allclose(C.segment_clo(whole, name), local)
    np.testing.assert_allclose(C.segment_clo(0.5 * whole, name), 0.5 * local)
    assert C.nearest_ensemble(1.2) == "winter" and C.nearest_ensemble(0.5) == "summer"
    given = dict(zip(SEGMENTS, np.linspace(0, 2, 17)))
    np.testing.assert_allclose(C.segment_clo(0.7, given), np.linspace(0, 2, 17))
    with pytest.raises(ValueError, match="expected one of"):
        C.segment_clo(1.0, "pyjamas")
    with pytest.raises(ValueError, match="no value for segment"):
        C.segment_clo(1.0, {"head": 0.1})


def test_segments_take_the_area_weighted_mean_of_their_locations():
    """The thigh is thigh and knee (17 : 2 area), the pelvis the abdomen; a location without a
    value drops out; a segment without any takes the whole-body value."""
    locations = ["head", "abdomen", "thigh", "knee", "foot"]
    spread = SegmentInputs(locations).spread(np.array([[20.0, 21.0, 22.0, 32.0, 10.0]]), np.array([25.0]))
    row = spread[0]
    assert row[INDEX["pelvis"]] == 21.0 and row[INDEX["head"]] == 20.0
    assert row[INDEX["left_thigh"]] == pytest.approx((17 * 22.0 + 2 * 32.0) / 19) == row[INDEX["right_thigh"]]
    assert row[INDEX["neck"]] == 25.0  # no neck sensors: whole body
    missing_knee = SegmentInputs(locations).spread(np.array([20.0, 21.0, 22.0, np.nan, 10.0]), 25.0)
    assert missing_knee[INDEX["left_thigh"]] == 22.0


def test_missing_inputs_hold_the_last_value():
    hold = InputHold(np.full(N_SEGMENTS, 22.0))
    rows = np.full((3, N_SEGMENTS), np.nan)
    rows[1, 0] = 10.0
    out = hold.apply(rows)
    assert out[0, 0] == 22.0 and out[1, 0] == 10.0 and out[2, 0] == 10.0 and out[2, 1] == 22.0


def test_streaming_in_pieces_equals_one_call_and_rates_start_at_zero(monkeypatch):
    """Rows fed in three calls give the same occupant as all at once (1e-12), also when a call's
    steps go to JOS-3 in several runs (here of 16 steps); the first row is the start state with
    rates 0, so its sensation is static only."""
    t = np.arange(0.0, 301.0)
    ta = 5.0 + 0.05 * t
    whole = OccupantModel(par=1.2, clo=1.0).advance(t, ta[:, None, None], ta[:, None, None], 0.2, 50.0,
                                                    np.ones(t.size, bool))
    model = OccupantModel(par=1.2, clo=1.0)
    monkeypatch.setattr(Occupants, "EXCHANGE_ROWS", 16)
    parts = [model.advance(t[a:b], ta[a:b, None, None], ta[a:b, None, None], 0.2, 50.0, np.ones(b - a, bool))
             for a, b in ((0, 1), (1, 100), (100, 301))]
    for key in whole:
        np.testing.assert_allclose(np.concatenate([p[key] for p in parts]), whole[key], atol=1e-12, err_msg=key)
    first = OccupantModel(par=1.2, clo=1.0)
    np.testing.assert_allclose(whole["t_skin_c"][0], first.occupants.t_skin_c, atol=1e-12)
    assert whole["sensation_overall"][1] < whole["sensation_overall"][0] - 1.0  # entering the cold: it drops


def test_a_held_input_is_what_the_file_says_was_given():
    """A NaN air temperature (every sensor failed) is replaced by the last finite one, and the
    returned inputs are the values JOS-3 was stepped with."""
    model = OccupantModel(par=1.2, clo=1.0)
    ta = np.array([10.0, np.nan, 12.0])[:, None, None]
    out = model.advance([0.0, 1.0, 2.0], ta, 10.0, 0.1, 50.0, np.zeros(3, bool))
    np.testing.assert_array_equal(out["ta_c"][:, 0, 0], [10.0, 10.0, 12.0])
