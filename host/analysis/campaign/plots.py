"""The PNG plots of a campaign (matplotlib, Agg, through ``host.analysis.plots``' figure helpers).

- ``pmv_all``: PMV over time of every case x parameter set on one axis, with the ISO 7730
  category bands and the neutral threshold;
- ``ranking``: horizontal bars of the ranking column, best on top (at most ``MAX_BARS``);
- ``sensitivity``: for each swept parameter, the ranking column's mean over the rows with each
  value (and its range, min to max), one panel per parameter.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from host.analysis.campaign import summary as S
from host.analysis.timebase import quiet_warnings
from host.analysis.plots import PMV_BANDS, _band_patches, _figure, _grid, _no_data, _pmv_bands, _save

MAX_BARS = 40
MAX_LEGEND = 12
MAX_CASE_LINES = 30
SWEEP_COLUMNS = {"clo": S.CLO, "met": S.MET, "pressure_pa": S.PRESSURE, "weights": S.WEIGHTS,
                 "tu_window_s": S.TU_WINDOW}


def pmv_all(path, labels, traces, threshold=0.0):
    """PMV over time of every row; a legend when there are at most MAX_LEGEND lines."""
    fig = _figure(9.0, 4.8, layout="constrained")
    ax = fig.subplots()
    _pmv_bands(ax)
    drawn = 0
    for label, trace in zip(labels, traces):
        if len(trace) == 2 and trace[0].size:
            ax.plot(trace[0], trace[1], lw=1.0, label=label)
            drawn += 1
    if not drawn:
        _no_data(ax, "no case evaluated")
    ax.axhline(threshold, color="0.3", lw=0.8, ls=":")
    ax.set_ylim(-3.2, 3.2)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("PMV (-)")
    ax.set_title(f"PMV over time, {drawn} case x parameter set(s)")
    ax.grid(alpha=0.3)
    if 0 < drawn <= MAX_LEGEND:
        h, lbl = ax.get_legend_handles_labels()
        fig.legend(h + _band_patches(PMV_BANDS, "|PMV| <"), lbl + [f"ISO 7730 cat. {n}" for _, n in PMV_BANDS],
                   loc="outside right upper", fontsize=7, frameon=False)
    return _save(fig, path)


def _finite(v) -> bool:
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v)


def _bar_label(value: float) -> str:
    """A bar's value: whole numbers from 100 up (times in s: '2,912'), else three digits."""
    if not math.isfinite(value):
        return "-"
    return f"{value:,.0f}" if abs(value) >= 100 else f"{value:.3g}"


def ranking(path, labels, values, column):
    """Bars of ``values`` (best first, as ranked), labelled; '-' for a row without a value."""
    labels, values = list(labels)[:MAX_BARS], list(values)[:MAX_BARS]
    n = max(1, len(labels))
    fig = _figure(8.5, 1.3 + 0.24 * n, layout="constrained")
    ax = fig.subplots()
    vals = np.array([v if _finite(v) else np.nan for v in values], dtype=float)
    if not np.isfinite(vals).any():
        _no_data(ax, f"no row has a value of {column}")
    else:
        y = np.arange(len(labels))
        ax.barh(y, np.nan_to_num(vals), color="tab:blue")
        for yi, v in zip(y, vals):
            ax.text(0 if not math.isfinite(v) else v, yi, f" {_bar_label(v)}", va="center", fontsize=7)
        ax.set_yticks(y, labels, fontsize=7)
        ax.set_ylim(len(labels) - 0.4, -0.6)
        lo, hi = min(0.0, np.nanmin(vals)), max(0.0, np.nanmax(vals))
        ax.set_xlim(lo * 1.15, hi * 1.15 if hi > 0 else 1.0)
    ax.set_xlabel(column)
    ax.set_title(f"Ranking by {column}" + (f" (best {MAX_BARS})" if len(values) >= MAX_BARS else ""))
    ax.grid(axis="x", alpha=0.3)
    return _save(fig, path)


def sensitivity(path, swept, rows, column):
    """One panel per swept parameter: mean (and min-max range) of ``column`` over the rows with
    each of its values."""
    n = max(1, len(swept))
    nrows, ncols = _grid(n, max_cols=3)
    fig = _figure(max(6.5, 3.6 * ncols), 3.0 * nrows + 0.6, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_visible(False)
            continue
        if not swept:
            _no_data(ax, "no parameter is swept (one value each)")
            continue
        col = SWEEP_COLUMNS[swept[k]]
        values = list(dict.fromkeys(r[col] for r in rows))
        stats = []
        for v in values:
            ys = [r.get(column) for r in rows if r[col] == v and not r.get(S.ERROR)]
            ys = np.array([y for y in ys if _finite(y)], dtype=float)
            stats.append((ys.mean(), ys.min(), ys.max()) if ys.size else (np.nan,) * 3)
        mean, lo, hi = (np.array(x, dtype=float) for x in zip(*stats))
        x = np.arange(len(values))
        cases = list(dict.fromkeys(r[S.CASE] for r in rows))
        if len(cases) <= MAX_CASE_LINES:
            for case in cases:  # each case's own course, averaged over the other parameters
                with quiet_warnings():
                    ys = [np.nanmean([r[column] if _finite(r.get(column)) else np.nan for r in rows
                                      if r[S.CASE] == case and r[col] == v] or [np.nan]) for v in values]
                ax.plot(x, ys, color="0.6", lw=0.8, alpha=0.7)
            ax.plot([], [], color="0.6", lw=0.8, label="each case")
        ax.errorbar(x, mean, yerr=[mean - lo, hi - mean], fmt="o-", color="tab:blue", capsize=4,
                    label="mean, min to max")
        ax.set_xticks(x, [Path(v).name if isinstance(v, str) else f"{v:g}" for v in values], fontsize=8)
        ax.set_xlabel(col)
        if k % ncols == 0:
            ax.set_ylabel(column)
        ax.grid(alpha=0.3)
        if not np.isfinite(mean).any():
            _no_data(ax)
    if swept:
        axes.flat[0].legend(fontsize=7, loc="best")
    fig.suptitle(f"Sensitivity of {column} to the swept parameters", fontsize=11)
    return _save(fig, path)
