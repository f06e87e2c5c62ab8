"""PMV and PPD of ISO 7730:2005 (Fanger), vectorised, with the clothing heat balance fully solved.

The model is that of ISO 7730:2005, clause 4 and the computer program of Annex D (the seed
paper's equations 1 and 2). Annex D finds the clothing surface temperature with a damped
fixed-point iteration that stops when two iterates differ by less than 1.5e-4 (in units of
100 K); that loose rule leaves PMV off by up to about 0.009. Here the same heat balance

    f(T) = T - 308.7 + 0.028 (M - W)
           + I_cl f_cl [3.96e-8 (T^4 - T_r^4) + h_c(T) (T - T_a)] = 0,     T in K (t + 273)

    h_c(T) = max(2.38 |T - T_a|^0.25, 12.1 sqrt(v_ar))

is solved by a vectorised Newton iteration. ``f`` is continuous and strictly increasing with
``f'(T) >= 1`` everywhere (every term but the first is non-decreasing in T), so the root is
unique and ``|T - T*| <= |f(T)|``: stopping on ``|f(T)| < 1e-8`` proves the temperature is
within 1e-8 K of the exact solution. Newton's derivative uses the active branch of the
``max`` (the kink where natural and forced convection swap), and ``d/dT (|d|^0.25 d) =
1.25 |d|^0.25`` has no singularity at ``d = 0``. Elements that have not met the tolerance
after the fixed Newton sweeps (rare: none in the Table D.1 range) continue in a bracketed
(safeguarded) Newton loop that falls back to bisection.

Work is done in blocks of :data:`BLOCK` elements so that the temporaries stay in cache.
"""

import numpy as np

from . import flags as _f
from ._util import as_arrays, scalar_or_array

#: Elements per block in the vectorised solver (temporaries of 8 * BLOCK bytes stay in L2).
BLOCK = 8192
#: Residual tolerance of the heat balance, K. Because f' >= 1 it bounds the error of t_cl.
TCL_TOL_K = 1e-8
#: Unconditional Newton sweeps before the residual check (enough for all ordinary inputs).
NEWTON_SWEEPS = 3

_K = 3.96e-8  # radiative coefficient of Annex D: 0.97 * 0.72 * 5.67e-8 W/(m2 K4)


class PMVResult:
    """Result of :func:`pmv_ppd`.

    Attributes
    ----------
    pmv : ndarray or float
        Predicted mean vote (dimensionless). NaN where ``valid`` is False when the call used
        ``limit_inputs=True``; else the raw model (NaN only for NaN or negative inputs).
    ppd : ndarray or float
        Predicted percentage dissatisfied, %, from ``pmv`` (ISO 7730, eq. 5; paper eq. 2).
    pmv_model, ppd_model : ndarray or float
        The raw model whatever ``limit_inputs`` was.
    valid : ndarray or bool
        True where every input is within the ISO 7730 (4.2) limits and |PMV| <= 2.
    flags : ndarray or int
        Integer bitmask per element: which limit was broken (bits ``LIMIT_*``, ``INPUT_NAN``,
        ``INPUT_NEGATIVE`` of :mod:`comfort.flags`; use :func:`comfort.flags.describe`).
    t_cl : ndarray or float
        Clothing surface temperature, degC (fully converged).
    """

    __slots__ = ("pmv", "ppd", "pmv_model", "ppd_model", "valid", "flags", "t_cl")

    def __init__(self, pmv, ppd, pmv_model, ppd_model, valid, flags, t_cl):
        self.pmv, self.ppd = pmv, ppd
        self.pmv_model, self.ppd_model = pmv_model, ppd_model
        self.valid, self.flags, self.t_cl = valid, flags, t_cl

    def __repr__(self):
        return f"PMVResult(pmv={self.pmv!r}, ppd={self.ppd!r}, valid={self.valid!r}, flags={self.flags!r})"


def ppd_from_pmv(pmv):
    """Predicted percentage dissatisfied (ISO 7730:2005, 5, eq. 5; the paper's eq. 2).

    ``PPD = 100 - 95 exp(-0.03353 PMV^4 - 0.2179 PMV^2)``

    Parameters
    ----------
    pmv : array_like
        Predicted mean vote.

    Returns
    -------
    ndarray or float
        PPD, %, between 5 and 100.
    """
    p = np.asarray(pmv, dtype=np.float64)
    p2 = p * p
    out = 100.0 - 95.0 * np.exp(-0.03353 * p2 * p2 - 0.2179 * p2)
    return out[()] if out.ndim == 0 else out


def _solve_tcl(tak, hcf, a, c0, tkr):
    """Clothing surface temperature in K for flat arrays (see the module docstring).

    ``f(T) = T - c0 + a (K T^4 + h_c(T) (T - tak))`` with ``c0 = 308.7 - 0.028 MW + a K Tr^4``.
    ``tkr`` is the radiant temperature in K, used only for the starting value.
    """
    # Start: the heat balance linearised with h_r = 4 K Tm^3 (Tm between skin and radiant
    # temperature) and h_c = max(h_cf, 3.5); usually within a few tenths of a kelvin.
    tm = 0.5 * (tkr + 306.0)
    hr = 4.0 * _K * tm * tm * tm
    hc0 = np.maximum(hcf, 3.5)
    # c0 contains a K Tr^4 = a K tkr^4; linearise K (T^4 - Tr^4) ~ hr (T - Tr)
    rhs = c0 - a * (_K * tkr ** 4) + a * (hr * tkr + hc0 * tak)
    t = rhs / (1.0 + a * (hr + hc0))
    for _ in range(NEWTON_SWEEPS):
        d = t - tak
        q = np.sqrt(np.sqrt(np.abs(d)))
        hn = 2.38 * q
        nat = hn > hcf
        hc = np.where(nat, hn, hcf)
        t2 = t * t
        fval = t - c0 + a * (_K * t2 * t2 + hc * d)
        fp = 1.0 + a * (4.0 * _K * t2 * t + np.where(nat, 1.25 * hn, hcf))
        t = t - fval / fp
    fval = _residual(t, tak, hcf, a, c0)
    bad = ~(np.abs(fval) < TCL_TOL_K) & np.isfinite(fval)
    if bad.any():
        idx = np.flatnonzero(bad)
        t[idx] = _safeguarded(t[idx], fval[idx], tak[idx], hcf[idx], a[idx], c0[idx])
    return t


def _residual(t, tak, hcf, a, c0):
    d = t - tak
    hc = np.maximum(2.38 * np.sqrt(np.sqrt(np.abs(d))), hcf)
    t2 = t * t
    return t - c0 + a * (_K * t2 * t2 + hc * d)


def _safeguarded(t, fval, tak, hcf, a, c0, max_iter=200):
    """Bracketed Newton with bisection fallback for the few stragglers (flat arrays)."""
    # f' >= 1 puts the root within |f| of t, on the side of -sign(f).
    lo = np.where(fval > 0, t - fval, t)
    hi = np.where(fval > 0, t, t - fval)
    for _ in range(max_iter):
        d = t - tak
        q = np.sqrt(np.sqrt(np.abs(d)))
        hn = 2.38 * q
        nat = hn > hcf
        hc = np.where(nat, hn, hcf)
        fval = t - c0 + a * (_K * t ** 4 + hc * d)
        done = (np.abs(fval) < TCL_TOL_K) | (hi - lo < 1e-12)
        if done.all():
            break
        lo = np.where(fval < 0, t, lo)
        hi = np.where(fval > 0, t, hi)
        fp = 1.0 + a * (4.0 * _K * t ** 3 + np.where(nat, 1.25 * hn, hcf))
        tn = t - fval / fp
        tn = np.where((tn > lo) & (tn < hi), tn, 0.5 * (lo + hi))
        t = np.where(done, t, tn)
    return t


def _pmv_flat(ta, tr, vr, rh, met, clo, wme):
    """Raw PMV, PPD and t_cl (degC) for flat float64 arrays of one length."""
    m = met * 58.15
    mw = m - wme * 58.15
    icl = 0.155 * clo
    fcl = np.where(icl <= 0.078, 1.0 + 1.29 * icl, 1.05 + 0.645 * icl)
    a = icl * fcl
    hcf = 12.1 * np.sqrt(vr)
    tak = ta + 273.0
    tkr = tr + 273.0
    tr2 = tkr * tkr
    tr4 = tr2 * tr2
    c0 = 308.7 - 0.028 * mw + a * (_K * tr4)
    tcl = _solve_tcl(tak, hcf, a, c0, tkr)
    d = tcl - tak
    hc = np.maximum(2.38 * np.sqrt(np.sqrt(np.abs(d))), hcf)
    pa = rh * 10.0 * np.exp(16.6536 - 4030.183 / (ta + 235.0))
    t2 = tcl * tcl
    # ISO 7730 Annex D: HL1..HL6 (skin diffusion, sweating, latent and dry respiration,
    # radiation, convection), TS the sensitivity coefficient.
    loss = (3.05e-3 * (5733.0 - 6.99 * mw - pa)
            + 0.42 * np.maximum(mw - 58.15, 0.0)
            + 1.7e-5 * m * (5867.0 - pa)
            + 0.0014 * m * (34.0 - ta)
            + fcl * (_K * (t2 * t2 - tr4) + hc * d))
    ts = 0.303 * np.exp(-0.036 * m) + 0.028
    pmv = ts * (mw - loss)
    p2 = pmv * pmv
    ppd = 100.0 - 95.0 * np.exp(-0.03353 * p2 * p2 - 0.2179 * p2)
    return pmv, ppd, tcl - 273.0


def pmv_ppd(ta, tr, vr, rh, met, clo, wme=0.0, *, limit_inputs=True):
    """Predicted mean vote and predicted percentage dissatisfied (ISO 7730:2005, 4-5, Annex D).

    The seed paper's equations 1 (PMV) and 2 (PPD), with the clothing surface temperature
    solved to better than 1e-8 K (see :mod:`comfort.pmv`). Nothing is rounded.

    Parameters
    ----------
    ta : array_like
        Air temperature, degC. ISO 7730 limit: 10-30 degC.
    tr : array_like
        Mean radiant temperature, degC. Limit: 10-40 degC.
    vr : array_like
        Relative air velocity, m/s (the air speed relative to the body: for activities above
        1 met add ``0.3 (met - 1)``, see :func:`comfort.relative_air_velocity`). Limit: 0-1 m/s.
        Negative values give NaN and the ``INPUT_NEGATIVE`` bit, with or without limits.
    rh : array_like
        Relative humidity, %. The water vapour pressure is computed as in Annex D
        (:func:`comfort.vapour_pressure`); limit: 0-2700 Pa. Negative values: as for ``vr``.
    met : array_like
        Metabolic rate, met (1 met = 58.15 W/m2). Limit: 0.8-4 met.
    clo : array_like
        Clothing insulation, clo (1 clo = 0.155 m2 K/W). Limit: 0-2 clo.
    wme : array_like, optional
        External work, met (0 for most activities).
    limit_inputs : bool, optional
        True (default): elements outside the ISO 7730 (4.2) limits or with |PMV| > 2 get NaN
        in ``pmv`` and ``ppd``. False: ``pmv`` and ``ppd`` are the raw model. The flags and
        ``valid`` are computed either way; nothing is printed.

    Returns
    -------
    PMVResult
        ``pmv``, ``ppd``, ``pmv_model``, ``ppd_model``, ``valid``, ``flags``, ``t_cl``; numpy
        scalars when every input is a scalar, else arrays of the broadcast shape.

    Raises
    ------
    ValueError
        When the input shapes do not broadcast (the message names the arguments).

    Notes
    -----
    NaN in any input gives NaN in that element only (bit ``INPUT_NAN``).

    Examples
    --------
    >>> r = pmv_ppd(22.0, 22.0, 0.1, 60.0, 1.2, 0.5)   # ISO 7730 Table D.1, run 1
    >>> round(float(r.pmv), 2), round(float(r.ppd))
    (-0.75, 17)
    """
    shape, arrs = as_arrays(ta=ta, tr=tr, vr=vr, rh=rh, met=met, clo=clo, wme=wme)
    n = int(np.prod(shape))
    flat = [np.ascontiguousarray(x).reshape(n) if x.size == n else np.broadcast_to(x, (n,))
            for x in (np.broadcast_to(a, shape) for a in arrs)]
    ta_, tr_, vr_, rh_, met_, clo_, wme_ = flat
    pmv = np.empty(n)
    ppd = np.empty(n)
    tcl = np.empty(n)
    neg = (vr_ < 0) | (rh_ < 0)
    anyneg = bool(neg.any())
    for s in range(0, n, BLOCK):
        e = min(n, s + BLOCK)
        vblk = vr_[s:e]
        if anyneg:
            vblk = np.where(vblk < 0, np.nan, vblk)
        pmv[s:e], ppd[s:e], tcl[s:e] = _pmv_flat(ta_[s:e], tr_[s:e], vblk, rh_[s:e],
                                                 met_[s:e], clo_[s:e], wme_[s:e])
    if anyneg:
        pmv[neg] = np.nan
        ppd[neg] = np.nan
        tcl[neg] = np.nan
    fl = input_flags(ta_, tr_, vr_, rh_, met_, clo_, wme_, pmv)
    valid = fl == 0
    if limit_inputs:
        pmv_out = np.where(valid, pmv, np.nan)
        ppd_out = np.where(valid, ppd, np.nan)
    else:
        pmv_out, ppd_out = pmv, ppd
    return PMVResult(scalar_or_array(pmv_out, shape), scalar_or_array(ppd_out, shape),
                     scalar_or_array(pmv, shape), scalar_or_array(ppd, shape),
                     scalar_or_array(valid, shape), scalar_or_array(fl, shape),
                     scalar_or_array(tcl, shape))


def input_flags(ta, tr, vr, rh, met, clo, wme=0.0, pmv=None):
    """Bitmask of the ISO 7730:2005 (4.2) input limits each element breaks.

    Parameters
    ----------
    ta, tr, vr, rh, met, clo, wme : array_like
        As for :func:`pmv_ppd` (degC, degC, m/s, %, met, clo, met).
    pmv : array_like, optional
        PMV values; where given, |PMV| > 2 sets ``LIMIT_PMV``.

    Returns
    -------
    ndarray of int32
        Bits ``LIMIT_TA`` ... ``LIMIT_PMV``, ``INPUT_NAN``, ``INPUT_NEGATIVE`` of
        :mod:`comfort.flags`; 0 where PMV applies.
    """
    ta, tr, vr, rh, met, clo, wme = (np.asarray(x, dtype=np.float64)
                                     for x in (ta, tr, vr, rh, met, clo, wme))
    pa = rh * 10.0 * np.exp(16.6536 - 4030.183 / (ta + 235.0))
    fl = ((~((ta >= 10.0) & (ta <= 30.0))) * _f.LIMIT_TA
          | (~((tr >= 10.0) & (tr <= 40.0))) * _f.LIMIT_TR
          | (~((vr >= 0.0) & (vr <= 1.0))) * _f.LIMIT_VR
          | (~((pa >= 0.0) & (pa <= 2700.0))) * _f.LIMIT_PA
          | (~((met >= 0.8) & (met <= 4.0))) * _f.LIMIT_MET
          | (~((clo >= 0.0) & (clo <= 2.0))) * _f.LIMIT_CLO)
    nan = np.isnan(ta) | np.isnan(tr) | np.isnan(vr) | np.isnan(rh) | np.isnan(met) \
        | np.isnan(clo) | np.isnan(wme)
    fl = fl | nan * _f.INPUT_NAN | ((vr < 0) | (rh < 0)) * _f.INPUT_NEGATIVE
    if pmv is not None:
        p = np.asarray(pmv, dtype=np.float64)
        fl = fl | (np.abs(p) > 2.0) * _f.LIMIT_PMV
    return np.asarray(fl, dtype=np.int32)


def relative_air_velocity(v_air, met):
    """Relative air velocity for PMV: ``v_ar = v_a + 0.3 (M - 1)`` for M > 1 met.

    The body's own movement adds to the air speed (ISO 7730:2005, the note on relative air
    velocity under clause 4 / Annex C; also ASHRAE 55-2020, 5.3.2 "elevated activity").
    For M <= 1 met, ``v_ar = v_a``.

    Parameters
    ----------
    v_air : array_like
        Air velocity (whole-body mean), m/s.
    met : array_like
        Metabolic rate, met.

    Returns
    -------
    ndarray or float
        Relative air velocity, m/s.
    """
    v = np.asarray(v_air, dtype=np.float64)
    met = np.asarray(met, dtype=np.float64)
    out = v + 0.3 * np.maximum(met - 1.0, 0.0)
    return out[()] if out.ndim == 0 else out
