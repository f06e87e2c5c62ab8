"""ISO 7730:2005 Annex A, Table A.1: categories A, B, C of the thermal environment.

==========  ================  ========  =================
category    PMV               DR        PD (vertical dt)
==========  ================  ========  =================
A (0)       -0.2 < PMV < 0.2  < 10 %    < 3 %
B (1)       -0.5 < PMV < 0.5  < 20 %    < 5 %
C (2)       -0.7 < PMV < 0.7  < 30 %    < 10 %
==========  ================  ========  =================

(PPD < 6, 10, 15 % follows from the PMV bands.) Every function returns int8 codes:
0 = A, 1 = B, 2 = C, 3 = outside C, and ``CATEGORY_NAN`` (-1) where the input is NaN.
"""

import numpy as np

CATEGORY_A, CATEGORY_B, CATEGORY_C, CATEGORY_OUTSIDE = 0, 1, 2, 3
#: Code for a NaN input.
CATEGORY_NAN = -1
CATEGORY_NAMES = {0: "A", 1: "B", 2: "C", 3: "-", -1: "?"}

PMV_LIMITS = (0.2, 0.5, 0.7)
DR_LIMITS_PCT = (10.0, 20.0, 30.0)
PD_VERTICAL_LIMITS_PCT = (3.0, 5.0, 10.0)


def _classify(x, limits):
    x = np.asarray(x, dtype=np.float64)
    cat = np.full(x.shape, CATEGORY_OUTSIDE, dtype=np.int8)
    for code in (2, 1, 0):
        cat[x < limits[code]] = code
    cat[np.isnan(x)] = CATEGORY_NAN
    return cat[()] if cat.ndim == 0 else cat


def category_pmv(pmv):
    """Category of a PMV value: A if |PMV| < 0.2, B if < 0.5, C if < 0.7, else 3 (Table A.1).

    Parameters
    ----------
    pmv : array_like
        Predicted mean vote.

    Returns
    -------
    ndarray of int8 or int8
        0-3, or -1 for NaN.
    """
    return _classify(np.abs(np.asarray(pmv, dtype=np.float64)), PMV_LIMITS)


def category_dr(dr):
    """Category of a draught rate: A if DR < 10 %, B if < 20 %, C if < 30 %, else 3 (Table A.1).

    Parameters
    ----------
    dr : array_like
        Draught rate, %.

    Returns
    -------
    ndarray of int8 or int8
        0-3, or -1 for NaN.
    """
    return _classify(dr, DR_LIMITS_PCT)


def category_vertical(pd):
    """Category of the PD due to vertical temperature difference: A < 3 %, B < 5 %, C < 10 %.

    Parameters
    ----------
    pd : array_like
        Percentage dissatisfied from :func:`comfort.vertical_pd`, %.

    Returns
    -------
    ndarray of int8 or int8
        0-3, or -1 for NaN.
    """
    return _classify(pd, PD_VERTICAL_LIMITS_PCT)
