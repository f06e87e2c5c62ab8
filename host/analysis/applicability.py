"""Where the comfort indices of a recording hold, in words: for ``tcm report`` and ``tcm compare``.

Everything is read from the recording's comfort groups (written by ``comfort.evaluate``):

- why PMV is not applicable: each broken ISO 7730 rule with its intervals and share of the run
  (:func:`not_applicable_lines`, from ``Comfort/Applicability flags``);
- what stood in for a failed sensor (:func:`substitution_lines`);
- where DR is outside its own model range, per probe (:func:`draught_lines`);
- the share of the run where PMV applies (:func:`applicable_share`);
- the time to neutral: the first PMV >= threshold with the rules broken at that moment beside
  it (:func:`pmv_neutral`), and the time the whole-body equivalent temperature enters its
  neutral zone (:func:`teq_neutral_s`), which is valid in a transient cabin where PMV is not.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from comfort import flags as F
from comfort.equivalent import ZONE_NEUTRAL
from comfort import reasons as R
from host.tdms import layout
from host.tdms.reader import Recording

APPLICABILITY_CHANNEL = "Applicability flags"


def _flags(rec: Recording):
    c = rec.group(layout.COMFORT)
    if c is None or APPLICABILITY_CHANNEL not in c:
        return None
    return c.time, c[APPLICABILITY_CHANNEL]


def not_applicable_lines(rec: Recording) -> list:
    """Each broken ISO 7730 rule (input limits, no value, transient rules) with its intervals."""
    got = _flags(rec)
    return R.not_applicable_lines(*got) if got else []


def substitution_lines(rec: Recording) -> list:
    """Each substitution for a failed sensor with its intervals."""
    got = _flags(rec)
    return R.substitution_lines(*got) if got else []


def draught_lines(rec: Recording) -> list:
    """Per probe: where DR is outside its model's range (ISO 7730 6.2)."""
    g = rec.group(layout.DRAUGHT_FLAGS)
    if g is None:
        return []
    return [f"{probe}: {line}" for probe in g.names for line in R.draught_lines(g.time, g[probe])]


def applicable_share(rec: Recording) -> float | None:
    """Share (0..1) of the Comfort rows where PMV applies (``PMV applicable`` = 1); None without them."""
    c = rec.group(layout.COMFORT)
    if c is None or "PMV applicable" not in c or not c.time.size:
        return None
    return float(np.mean(c["PMV applicable"] == 1))


def rules_at(rec: Recording, t_s: float) -> list:
    """Short names of the ISO 7730 rules broken at sample time ``t_s`` (the caveat of a time)."""
    got = _flags(rec)
    if got is None:
        return []
    t, m = got
    k = int(np.searchsorted(t, t_s))
    if k >= t.size or not np.isfinite(m[k]):
        return []
    mask = int(m[k]) & F.NOT_APPLICABLE
    return [text for b, text in F.FLAG_TEXT.items() if b & mask]


@dataclass
class Neutral:
    """The time to neutral PMV, and whether PMV applied then."""

    t_s: float | None
    caveat: list  # rules broken at t_s (empty: PMV applicable there)

    def text(self) -> str:
        if self.t_s is None:
            return "not reached"
        if not self.caveat:
            return f"{self.t_s:g} s (PMV applicable there)"
        return f"{self.t_s:g} s, but PMV is not applicable there ({'; '.join(self.caveat)})"


def time_to_neutral(t: np.ndarray, pmv: np.ndarray, threshold: float = 0.0) -> float | None:
    """First sample time at which PMV >= ``threshold`` (NaN samples never count); None if never."""
    hit = np.flatnonzero(np.asarray(pmv, dtype=np.float64) >= threshold)
    return float(t[hit[0]]) if hit.size else None


def pmv_neutral(rec: Recording, threshold: float = 0.0) -> Neutral:
    """First sample time with ``Comfort/PMV >= threshold`` and the rules broken at that moment."""
    c = rec.group(layout.COMFORT)
    if c is None or "PMV" not in c:
        return Neutral(None, [])
    t = time_to_neutral(c.time, c["PMV"], threshold)
    return Neutral(t, rules_at(rec, t) if t is not None else [])


def teq_neutral_s(rec: Recording, channel: str = layout.WHOLE_BODY) -> float | None:
    """First sample time at which an equivalent temperature's zone is neutral (None: never)."""
    g = rec.group(layout.EQUIVALENT_TEMPERATURE)
    zone = layout.zone(channel)
    if g is None or zone not in g:
        return None
    hit = np.flatnonzero(g[zone] == ZONE_NEUTRAL)
    return float(g.time[hit[0]]) if hit.size else None


def zone_limits(rec: Recording) -> list | None:
    """The zone boundaries the recording's zones were classified with, °C (root property)."""
    text = rec.prop("zone_limits_c")
    if not text:
        return None
    try:
        return [float(x) for x in str(text).split(";")]
    except ValueError:
        return None


def teq_neutral_text(rec: Recording) -> str:
    """"3129 s (winter clothing: neutral 20.2-24.3 °C)" or "not reached"."""
    t = teq_neutral_s(rec)
    limits = zone_limits(rec)
    season = rec.prop("zone_season", "?")
    zone = f" ({season} clothing: neutral {limits[1]:.1f}-{limits[2]:.1f} °C)" if limits else ""
    return ("not reached" if t is None else f"{t:g} s") + zone
