"""Vertical air temperature difference between head and ankles (ISO 7730:2005, 6.3)."""

import numpy as np


class VerticalPD:
    """Result of :func:`vertical_pd`: ``pd`` (%) and ``outside_model`` (bool, delta_t >= 8 K)."""

    __slots__ = ("pd", "outside_model")

    def __init__(self, pd, outside_model):
        self.pd, self.outside_model = pd, outside_model

    def __iter__(self):
        return iter((self.pd, self.outside_model))

    def __repr__(self):
        return f"VerticalPD(pd={self.pd!r}, outside_model={self.outside_model!r})"


def vertical_pd(delta_t):
    """Percentage dissatisfied due to a vertical air temperature difference (paper eq. 6).

    ``PD = 100 / (1 + exp(5.76 - 0.856 dt))`` (ISO 7730:2005, 6.3, eq. 7), for the difference
    between head (1.1 m seated) and ankles (0.1 m), head warmer.

    Parameters
    ----------
    delta_t : array_like
        Head minus ankle air temperature, K. The model holds for ``delta_t < 8 K``.

    Returns
    -------
    VerticalPD
        ``pd``: PD in % (computed for every finite input, NaN for NaN);
        ``outside_model``: True where ``delta_t >= 8`` K. Unpacks as ``pd, outside = ...``.
    """
    dt = np.asarray(delta_t, dtype=np.float64)
    pd = 100.0 / (1.0 + np.exp(5.76 - 0.856 * dt))
    out = dt >= 8.0
    if pd.ndim == 0:
        return VerticalPD(pd[()], out[()])
    return VerticalPD(pd, out)
