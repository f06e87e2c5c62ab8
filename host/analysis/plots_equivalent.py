"""PNG plots of the equivalent temperature per body segment (ISO 14505-2): over time, the zone
diagram at chosen times, and measurement vs simulation. Conventions as in :mod:`host.analysis.plots`."""
from __future__ import annotations

import numpy as np

from comfort.equivalent import ZONE_NAMES
from host.analysis.plots import MEAS_COLOR, SIM_COLOR, _figure, _grid, _no_data, _save, draw_markers, label_panel

#: Zone colours, too cold .. too hot (blue to red; neutral green).
ZONE_COLORS = ("#9ecae1", "#d5e8f3", "#b7e4b0", "#fbe3c4", "#f4a582")


def _zone_bands(ax, limits, axis="y", span=(-60.0, 80.0)):
    """Shade the five zones between the four limits along ``axis``."""
    edges = [span[0], *limits, span[1]]
    shade = ax.axhspan if axis == "y" else ax.axvspan
    for k in range(5):
        shade(edges[k], edges[k + 1], color=ZONE_COLORS[k], lw=0, zorder=0)


def _zone_patches(limits):
    from matplotlib.patches import Patch

    edges = [None, *limits, None]
    labels = []
    for k in range(5):
        lo, hi = edges[k], edges[k + 1]
        where = f"< {hi:.1f}" if lo is None else (f">= {lo:.1f}" if hi is None else f"{lo:.1f}-{hi:.1f}")
        labels.append(f"{ZONE_NAMES[k + 1]} ({where} °C)")
    return [Patch(color=c) for c in ZONE_COLORS], labels


def equivalent_over_time(path, t, channels: dict, limits=None, title="Equivalent temperature per body segment",
                         markers=()):
    """teq of every segment (thin lines) and of the whole body (thick black) over time, with the
    zone bands of the whole-body limits."""
    fig = _figure(10.0, 5.2, layout="constrained")
    ax = fig.subplots()
    values = [np.asarray(y, dtype=np.float64) for y in channels.values()]
    finite = np.concatenate([v[np.isfinite(v)] for v in values]) if values else np.empty(0)
    if limits is not None:
        _zone_bands(ax, limits)
    cmap = _colormap(len(channels))
    for k, (name, y) in enumerate(channels.items()):
        whole = name == "Whole body"
        ax.plot(t, y, lw=2.2 if whole else 0.9, color="k" if whole else cmap[k], label=name, zorder=3 if whole else 2)
    if finite.size:
        pad = 2.0
        lo = min(finite.min(), limits[0] if limits is not None else finite.min()) - pad
        hi = max(finite.max(), limits[-1] if limits is not None else finite.max()) + pad
        ax.set_ylim(lo, hi)
    else:
        _no_data(ax, "no EquivalentTemperature group in this recording")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("equivalent temperature teq (°C)")
    ax.set_title(title)
    ax.grid(alpha=0.3, zorder=1)
    _legend_with_zones(ax, limits)
    draw_markers((ax,), markers)
    return _save(fig, path)


def _legend_with_zones(ax, limits):
    """The lines' legend and the zones', right of the axes."""
    h, lbl = ax.get_legend_handles_labels()
    if limits is not None:
        ph, pl = _zone_patches(limits)
        h, lbl = h + ph, lbl + pl
    ax.legend(h, lbl, fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)


def _colormap(n):
    from matplotlib import colormaps

    cmap = colormaps["tab20"]
    return [cmap(k % 20) for k in range(max(n, 1))]


def zone_diagram(path, names, times, teq, u95, limits, season="?"):
    """ISO 14505-2 style zone diagram: one row per segment, the zones along the teq axis, the
    segment's teq (with its U95 as error bar) at each chosen time as a marker."""
    n = len(names)
    fig = _figure(9.0, max(3.0, 1.0 + 0.38 * n), layout="constrained")
    ax = fig.subplots()
    if limits is not None:
        _zone_bands(ax, limits, axis="x")
    markers = "osD^v<>P*X"
    y = np.arange(n)[::-1]
    for k, t in enumerate(times):
        ax.errorbar(teq[k], y, xerr=np.nan_to_num(u95[k], nan=0.0), fmt=markers[k % len(markers)], ms=6,
                    capsize=2, lw=1, label=f"t = {t:g} s", zorder=3)
    ax.set_yticks(y, names)
    finite = teq[np.isfinite(teq)]
    if finite.size:
        lo = min(float(finite.min()), limits[0] if limits is not None else float(finite.min())) - 3
        hi = max(float(finite.max()), limits[-1] if limits is not None else float(finite.max())) + 3
        ax.set_xlim(lo, hi)
    else:
        _no_data(ax, "no equivalent temperature at these times")
    ax.set_ylim(-0.7, n - 0.3)
    ax.set_xlabel("equivalent temperature teq (°C)")
    ax.set_title(f"Zone diagram (ISO 14505-2 zones, {season} clothing)")
    ax.grid(axis="x", alpha=0.3, zorder=1)
    _legend_with_zones(ax, limits)
    return _save(fig, path)


def equivalent_compare(path, names, meas, sim, limits=None, markers=()):
    """Small multiples: teq of each segment over time, measurement and simulation.

    ``meas[name] = (t, teq)``, ``sim[name] = (t, teq)``.
    """
    nrows, ncols = _grid(max(len(names), 1), max_cols=4)
    fig = _figure(3.2 * ncols, 2.2 * nrows + 0.9, layout="constrained")
    axes = fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False)
    ys = [np.asarray(src[n][1], dtype=np.float64) for src in (meas, sim) for n in names]
    finite = np.concatenate([y[np.isfinite(y)] for y in ys]) if ys else np.empty(0)
    for k, ax in enumerate(axes.flat):
        if k >= len(names):
            ax.set_visible(False)
            continue
        name = names[k]
        if limits is not None:
            _zone_bands(ax, limits)
        ax.plot(*meas[name], color=MEAS_COLOR, lw=1.1, label="measurement")
        ax.plot(*sim[name], color=SIM_COLOR, lw=1.1, label="simulation")
        label_panel(ax, k, nrows, ncols, len(names), name, "teq (°C)")
    if finite.size:
        axes.flat[0].set_ylim(float(finite.min()) - 2.0, float(finite.max()) + 2.0)
    if not names:
        _no_data(axes.flat[0], "no common equivalent temperature")
    handles, lbls = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, lbls, loc="outside lower center", ncols=2, frameon=False)
    draw_markers(axes.flat, markers, labelled=axes[0])
    fig.suptitle("Equivalent temperature per body segment, measurement and simulation (zones of ISO 14505-2)")
    return _save(fig, path)
