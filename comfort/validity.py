"""Where PMV applies: input limits and the transient rules (ISO 7730:2005, 4.2 and clause 8).

Input limits are checked by :func:`comfort.pmv.input_flags`. This module implements the rules
for non-steady environments (ISO 7730:2005, clause 8; the seed paper, section 2) on an
operative-temperature time series, with these windows (all trailing, i.e. causal: the flag of a
sample uses only samples at or before it, so streaming and batch give the same answer):

- **Drift** (``TRANSIENT_DRIFT``): the least-squares slope of the operative temperature over
  the trailing ``drift_window_s`` = 900 s (15 min) exceeds ``drift_k_per_h`` = 2 K/h in
  magnitude (rises and falls alike). The slope is only judged once the window holds at
  least ``min_drift_span_s`` = 300 s of data; before that (the first 5 minutes of a
  recording) no drift is flagged, because sensor noise over a few seconds would look like a
  fast drift. 15 min is the shortest period ASHRAE 55 tabulates for drifts, long enough for
  0.1 K sensor noise to contribute < 0.1 K/h.
- **Cycle** (``TRANSIENT_CYCLE``): peak-to-peak of the operative temperature about its
  linear trend over the trailing ``cycle_window_s`` = 900 s exceeds ``cycle_k`` = 1 K.
  The trend is removed so that a steady ramp counts as a drift, not as a cycle; 15 min is the
  longest cycle period ASHRAE 55 treats as a cycle (slower variations are drifts). Needs >= 3
  samples.
- **Drop** (``TRANSIENT_DROP``): a drop is detected at a sample when the operative
  temperature is more than ``drop_k`` = 1 K below the maximum of the trailing
  ``drop_window_s`` = 300 s (a fall of more than 1 K within 5 minutes, i.e. faster than the
  drift rule allows by a factor of 6). The drop is dated at the first sample of that window
  lying more than 1 K below the window maximum (for a step: the step itself; for a fast
  ramp: about its end), and every sample from then until ``drop_hold_s`` = 1800 s later
  (30 min, ISO 7730 clause 8 and the paper) is flagged; a later drop restarts the 30 min.

NaN samples of the operative temperature are left out of every window; a NaN sample itself
gets no transient flag (its PMV is NaN anyway).
"""

import numpy as np

from . import flags as _f

DRIFT_WINDOW_S = 900.0
MIN_DRIFT_SPAN_S = 300.0
DRIFT_K_PER_H = 2.0
CYCLE_WINDOW_S = 900.0
CYCLE_K = 1.0
DROP_WINDOW_S = 300.0
DROP_K = 1.0
DROP_HOLD_S = 1800.0

_MAX_GATHER = 1 << 18  # elements per gathered (samples x window) block


class TransientMonitor:
    """Causal transient-rule flags for an operative-temperature stream, bounded memory.

    Feed samples in time order with :meth:`update`; it returns the flags of those samples.
    Only the last ``max(window)`` seconds of samples and the time of the last drop are kept.

    Parameters
    ----------
    drift_window_s, min_drift_span_s, drift_k_per_h, cycle_window_s, cycle_k,
    drop_window_s, drop_k, drop_hold_s : float, optional
        The windows and thresholds described in :mod:`comfort.validity` (s, K/h, K).
    """

    def __init__(self, *, drift_window_s=DRIFT_WINDOW_S, min_drift_span_s=MIN_DRIFT_SPAN_S,
                 drift_k_per_h=DRIFT_K_PER_H, cycle_window_s=CYCLE_WINDOW_S, cycle_k=CYCLE_K,
                 drop_window_s=DROP_WINDOW_S, drop_k=DROP_K, drop_hold_s=DROP_HOLD_S):
        self.drift_window_s = float(drift_window_s)
        self.min_drift_span_s = float(min_drift_span_s)
        self.drift_k_per_h = float(drift_k_per_h)
        self.cycle_window_s = float(cycle_window_s)
        self.cycle_k = float(cycle_k)
        self.drop_window_s = float(drop_window_s)
        self.drop_k = float(drop_k)
        self.drop_hold_s = float(drop_hold_s)
        self._keep_s = max(self.drift_window_s, self.cycle_window_s, self.drop_window_s)
        self._t = np.empty(0)
        self._y = np.empty(0)
        self._last_drop = -np.inf

    def update(self, t_s, t_op_c):
        """Flags of new samples.

        Parameters
        ----------
        t_s : array_like, shape (m,)
            Times, s, non-decreasing and not before the previous call's samples.
        t_op_c : array_like, shape (m,)
            Operative temperature, degC (NaN for lost samples).

        Returns
        -------
        ndarray of int32, shape (m,)
            ``TRANSIENT_DRIFT | TRANSIENT_CYCLE | TRANSIENT_DROP`` bits per sample.
        """
        t_new = np.asarray(t_s, dtype=np.float64).reshape(-1)
        y_new = np.asarray(t_op_c, dtype=np.float64).reshape(-1)
        m = t_new.size
        out = np.zeros(m, dtype=np.int32)
        if m == 0:
            return out
        T = np.concatenate([self._t, t_new])
        Y = np.concatenate([self._y, y_new])
        g = np.arange(self._t.size, T.size)
        drift_lo = np.searchsorted(T, T[g] - self.drift_window_s, side="right")
        cyc_lo = np.searchsorted(T, T[g] - self.cycle_window_s, side="right")
        drop_lo = np.searchsorted(T, T[g] - self.drop_window_s, side="right")
        lo_all = np.minimum(np.minimum(drift_lo, cyc_lo), drop_lo)
        span = int((g - lo_all).max()) + 1
        rows = max(1, _MAX_GATHER // span)
        offs = np.arange(span)
        drop_time = np.full(m, -np.inf)
        for s in range(0, m, rows):
            e = min(m, s + rows)
            gi = g[s:e]
            idx = gi[:, None] - offs[None, :]                 # backwards from the sample
            inrange = idx >= lo_all[s:e, None]
            idx = np.where(inrange, idx, gi[:, None])
            tt = T[idx]
            yy = Y[idx]
            fin = inrange & np.isfinite(yy)
            own = np.isfinite(Y[gi])
            # drift and cycle: least-squares line over each window
            fl = np.zeros(e - s, dtype=np.int32)
            for lo, kind in ((drift_lo[s:e], "drift"), (cyc_lo[s:e], "cycle")):
                w = fin & (idx >= lo[:, None])
                n = w.sum(axis=1)
                tref = T[gi][:, None]
                x = np.where(w, tt - tref, 0.0)
                yv = np.where(w, yy, 0.0)
                with np.errstate(invalid="ignore", divide="ignore"):
                    xm = x.sum(axis=1) / n
                    ym = yv.sum(axis=1) / n
                    dx = np.where(w, x - xm[:, None], 0.0)
                    dy = np.where(w, yy - ym[:, None], 0.0)
                    sxx = (dx * dx).sum(axis=1)
                    b = np.where(sxx > 0, (dx * dy).sum(axis=1) / sxx, 0.0)
                if kind == "drift":
                    spanw = np.where(n > 0, -np.where(w, x, 0.0).min(axis=1), 0.0)
                    bad = (n >= 2) & (spanw >= self.min_drift_span_s) & \
                        (np.abs(b) * 3600.0 > self.drift_k_per_h)
                    fl |= np.where(bad & own, _f.TRANSIENT_DRIFT, 0).astype(np.int32)
                else:
                    r = dy - b[:, None] * dx
                    rmax = np.where(w, r, -np.inf).max(axis=1)
                    rmin = np.where(w, r, np.inf).min(axis=1)
                    bad = (n >= 3) & (rmax - rmin > self.cycle_k)
                    fl |= np.where(bad & own, _f.TRANSIENT_CYCLE, 0).astype(np.int32)
            wd = fin & (idx >= drop_lo[s:e, None])
            ymax = np.where(wd, yy, -np.inf).max(axis=1)
            det = own & (ymax - Y[gi] > self.drop_k)
            # the drop is dated at the first sample of the window that lies more than drop_k
            # below the window maximum (for a step: the step itself, not the detection time)
            below = wd & (yy < (ymax - self.drop_k)[:, None])
            first = np.where(below, tt, np.inf).min(axis=1)
            drop_time[s:e] = np.where(det, first, -np.inf)
            out[s:e] = fl
        ev_t = drop_time
        last = np.maximum.accumulate(np.maximum(ev_t, self._last_drop)) if m else ev_t
        held = np.isfinite(y_new) & (t_new - last < self.drop_hold_s)
        out |= np.where(held, _f.TRANSIENT_DROP, 0).astype(np.int32)
        self._last_drop = float(last[-1])
        keep = T > T[-1] - self._keep_s
        self._t, self._y = T[keep], Y[keep]
        return out


def transient_flags(t_s, t_op_c, **windows):
    """Transient-rule flags of a whole operative-temperature series (ISO 7730:2005, clause 8).

    Parameters
    ----------
    t_s : array_like, shape (m,)
        Times, s, non-decreasing.
    t_op_c : array_like, shape (m,)
        Operative temperature, degC.
    **windows
        Keyword overrides of the windows and thresholds (see :class:`TransientMonitor`).

    Returns
    -------
    ndarray of int32, shape (m,)
        Bits ``TRANSIENT_DRIFT``, ``TRANSIENT_CYCLE``, ``TRANSIENT_DROP`` of
        :mod:`comfort.flags`; 0 where the environment counts as steady.
    """
    t = np.asarray(t_s, dtype=np.float64).reshape(-1)
    y = np.asarray(t_op_c, dtype=np.float64).reshape(-1)
    if t.shape != y.shape:
        raise ValueError(f"t_s {t.shape} and t_op_c {y.shape} must have the same length")
    if t.size > 1 and np.any(np.diff(t) < 0):
        raise ValueError("t_s must be non-decreasing")
    return TransientMonitor(**windows).update(t, y)
