"""Whole-body weighting of local temperatures and velocities by body part (the paper's outlook).

The default weights are the body-surface-area fractions of an adult from the Lund and Browder
chart (Lund & Browder 1944, "The estimation of areas of burns", Surg. Gynecol. Obstet. 79),
in % of the body surface:

- head 7, neck 2;
- anterior trunk 13, split into chest 6.5 and abdomen 6.5 (+ 1 genitalia = 7.5);
- posterior trunk 13 + buttocks 5 = back 18;
- upper arms 8, forearms 6, hands 5;
- thighs 19, split into thigh 17 and knee 2; lower legs 14, split into lower_leg 12 and
  ankle 2 (knee and ankle are not separate segments in the chart; 2 % each is the
  band around the joint); feet 7.

They sum to 100. Surface area is what a heat balance such as PMV integrates over; the paper's
outlook proposes weights by thermal *sensitivity* instead, which users can supply as a dict
``location -> weight`` (any positive scale). Weights are shared equally among the probes at one
location, and renormalised over the probes that have a valid value at each instant, so a lost
probe does not bias the mean towards zero.
"""

import numpy as np

DEFAULT_WEIGHTS = {
    "head": 7.0,
    "neck": 2.0,
    "chest": 6.5,
    "abdomen": 7.5,
    "back": 18.0,
    "upper_arm": 8.0,
    "forearm": 6.0,
    "hand": 5.0,
    "thigh": 17.0,
    "knee": 2.0,
    "lower_leg": 12.0,
    "ankle": 2.0,
    "foot": 7.0,
}


def probe_weights(locations, weights=None):
    """Weight of each probe for the whole-body mean.

    Parameters
    ----------
    locations : sequence of str
        Body location of each probe (e.g. ``'head'``, ``'lower_leg'``).
    weights : dict of str to float, optional
        Weight per location; overrides (and replaces) :data:`DEFAULT_WEIGHTS` when given.

    Returns
    -------
    ndarray
        One non-negative weight per probe, summing to 1: the location's weight divided by the
        number of probes at that location, normalised.

    Raises
    ------
    ValueError
        When a location has no weight, a weight is negative or not finite, or all are zero.
    """
    table = DEFAULT_WEIGHTS if weights is None else dict(weights)
    locations = list(locations)
    missing = sorted({loc for loc in locations if loc not in table})
    if missing:
        raise ValueError(f"no whole-body weight for location(s) {missing}; "
                         f"pass weights={{location: weight}} (known: {sorted(table)})")
    w = np.array([float(table[loc]) for loc in locations], dtype=np.float64)
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("whole-body weights must be finite and >= 0")
    counts = {loc: locations.count(loc) for loc in set(locations)}
    w = w / np.array([counts[loc] for loc in locations], dtype=np.float64)
    if w.sum() <= 0:
        raise ValueError("whole-body weights of the given locations are all zero")
    return w / w.sum()


def weighted_mean(values, w, axis=-1):
    """Weighted mean over probes, ignoring NaN values (weights renormalised per row).

    Parameters
    ----------
    values : array_like
        Local values (e.g. air temperature degC or velocity m/s), probes along ``axis``.
    w : array_like
        One weight per probe (:func:`probe_weights`).
    axis : int, optional
        The probe axis.

    Returns
    -------
    ndarray or float
        The weighted mean; NaN where every probe is NaN (or has zero weight).
    """
    x = np.moveaxis(np.asarray(values, dtype=np.float64), axis, -1)
    w = np.asarray(w, dtype=np.float64)
    ok = ~np.isnan(x)
    wx = np.where(ok, w, 0.0)
    s = wx.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(s > 0, (np.where(ok, x, 0.0) * wx).sum(axis=-1) / s, np.nan)
    return out[()] if out.ndim == 0 else out
