"""Mean radiant temperature from the ellipsoid operative-temperature probe (paper eqs. 7-8)."""

import numpy as np

from ._util import as_arrays, scalar_or_array

#: Stefan-Boltzmann constant, W/(m2 K4) (CODATA 2018).
STEFAN_BOLTZMANN = 5.670374419e-8


def probe_convection_coefficient(t_op, t_air, v_air):
    """Convective heat transfer coefficient of the operative-temperature probe (paper eq. 8).

    ``h_c,o = max(18 v_a^0.55, 3 |t_o - t_a|^0.25)`` W/(m2 K): forced and free convection,
    whichever is larger.

    Parameters
    ----------
    t_op : array_like
        Operative (probe) temperature, degC.
    t_air : array_like
        Air temperature, degC.
    v_air : array_like
        Air velocity at the probe, m/s (>= 0).

    Returns
    -------
    ndarray or float
        h_c,o in W/(m2 K).
    """
    shape, (to, ta, v) = as_arrays(t_op=t_op, t_air=t_air, v_air=v_air)
    hc = np.maximum(18.0 * np.maximum(v, 0.0) ** 0.55, 3.0 * np.abs(to - ta) ** 0.25)
    return scalar_or_array(np.where(np.isnan(v) | (v < 0), np.nan, hc), shape)


def mean_radiant_temperature(t_op, t_air, v_air, emissivity=0.95):
    """Mean radiant temperature from an operative-temperature probe (the paper's eqs. 7-8).

    The probe (a grey ellipsoid, ISO 7726:1998 Annex B and the paper's section 3.1) exchanges
    heat by radiation with the surroundings and by convection with the air; its balance gives

    ``t_r = [(t_o + 273.15)^4 + h_c,o / (eps sigma) (t_o - t_a)]^(1/4) - 273.15``

    with ``h_c,o`` from :func:`probe_convection_coefficient`. (The paper prints the
    ``- 273.15`` under the root by a typesetting slip; it belongs outside.)

    Parameters
    ----------
    t_op : array_like
        Operative temperature measured by the probe, degC. The paper's probe is accurate to
        0.2 K within 10-40 degC.
    t_air : array_like
        Air temperature, degC.
    v_air : array_like
        Air velocity at the probe, m/s (>= 0; negative gives NaN).
    emissivity : array_like, optional
        Emissivity of the probe surface (0.95 for the paper's grey probe).

    Returns
    -------
    ndarray or float
        Mean radiant temperature, degC. NaN for NaN or negative-velocity inputs.

    Raises
    ------
    ValueError
        When the input shapes do not broadcast.
    """
    shape, (to, ta, v, eps) = as_arrays(t_op=t_op, t_air=t_air, v_air=v_air,
                                        emissivity=emissivity)
    hc = np.maximum(18.0 * np.abs(v) ** 0.55, 3.0 * np.abs(to - ta) ** 0.25)
    tk = to + 273.15
    t2 = tk * tk
    x = t2 * t2 + hc / (eps * STEFAN_BOLTZMANN) * (to - ta)
    with np.errstate(invalid="ignore"):
        tr = np.sqrt(np.sqrt(x)) - 273.15
    tr = np.where(v < 0, np.nan, tr)
    return scalar_or_array(tr, shape)
