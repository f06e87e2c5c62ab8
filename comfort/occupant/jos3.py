"""JOS-3, the thermoregulation model of Takahashi et al. (2021), for a batch of occupants at once.

Y. Takahashi, A. Nomoto, S. Yoda, R. Hisayama, M. Ogata, Y. Ozeki, S. Tanabe (2021),
"Thermoregulation model JOS-3 with new open source code", Energy and Buildings 231, 110575.
17 segments (:mod:`comfort.occupant.segments`), 85 nodes (:mod:`comfort.occupant.jos3_network`);
every segment has its own air temperature ``ta``, mean radiant temperature ``tr``, air velocity
``v``, relative humidity ``rh`` and clothing ``clo``; the activity is the physical activity
ratio ``par`` (metabolic rate over basal metabolic rate; 1.2 sitting quietly).

One step of ``dt`` seconds (backward Euler, as the reference code):

1. **Heat exchange with the environment** (section 2.3): convective ``hc`` (natural below
   0.2 m/s, ``a v^b`` above, per posture) and radiative ``hr`` coefficients per segment, scaled
   so their area-weighted means are the whole-body ``max(3, 8.6 v^0.53)`` and 4.7 W/(m2 K); the
   operative temperature ``(hc ta + hr tr) / (hc + hr)``; dry resistance
   ``1 / ((hc + hr) f_cl) + 0.155 clo`` and evaporative resistance
   ``1 / (16.5 hc f_cl) + 0.155 clo / (16.5 x 0.45)`` with ``f_cl = 1 + 0.2 clo`` (below
   0.5 clo) or ``1.05 + 0.1 clo``.
2. **Thermoregulation** (section 2.4) from the errors of core and skin temperature against the
   set points: sweating, skin blood flow (vasodilation and -constriction), the arteriovenous
   anastomoses of hands and feet, shivering and non-shivering thermogenesis.
3. **Heat production**: basal metabolism (Harris-Benedict) shared over the layers, work heat
   ``(par - 1) BMR``, shivering, non-shivering; respiration's sensible and latent losses from the
   chest core.
4. **The network**: conduction and blood flow between the 85 nodes, solved implicitly
   (:meth:`comfort.occupant.jos3_network.Network.solve`).

**Set points** (section 2.4.1): the thermoregulation's neutral core and skin temperatures are
the passive steady state of the same body, nude and standing at par 1.25, 50 % rh, 0.1 m/s, at
the operative temperature where ISO 7730 PMV is 0; a new :class:`Occupants` starts in that
state. The reference code finds that temperature by a damped iteration on PMV rounded to two
decimals (stopping below 0.005); here it is the exact root (bisection on
:func:`comfort.pmv.pmv_ppd`), which moves the set points by less than 0.01 K.

**Body** (:class:`Body`): height, weight, age, sex and body fat per occupant; the standard body
(1.72 m, 74.43 kg, 20 years, male, 15 % fat) is the default. Areas scale with the Du Bois body
surface area, capacities with weight (tissues) and cardiac output (blood), conductances with
weight and area; basal metabolism by Harris-Benedict; the cardiac index is 2.59 L/(min m2).
Options of the reference code that are off by default there stay off here (the shivering
threshold, the limit on the shivering rate, cold acclimation, active brown adipose tissue).

Everything is vectorised over the leading axis: ``n`` occupants (campaign parameter sets) are
stepped together. :meth:`Occupants.run` takes many steps in one call (a recording's slow rows):
their exchange with the environment (step 1) depends on the climate only, except the lying
posture's natural convection, so it is computed for all of them at once, and each step does
the rest.
"""

import dataclasses

import numpy as np

from ..air import annex_d_saturation_kpa
from ..neutral import uniform_temperature_of_pmv
from . import jos3_network as N
from . import jos3_parameters as P
from .segments import N_SEGMENTS

_W = P.STANDARD_AREA_M2 / P.STANDARD_AREA_M2.sum()  # area weights of the standard body
_MINUS_RECEPTOR = -P.RECEPTOR  # the cold signal: -min(err_skin, 0) weighted by the receptors
#: Gains of the head core error and of the skin signal in the sweating, vasodilation and
#: vasoconstriction signals.
_REGULATION_CORE = np.array([P.SWEAT_SIGNAL[0], P.DILATION_SIGNAL[0], P.CONSTRICTION_SIGNAL[0]])
_REGULATION_SKIN = np.array([P.SWEAT_SIGNAL[1], P.DILATION_SIGNAL[1], P.CONSTRICTION_SIGNAL[1]])
_AVA_TRUNK = np.asarray(P.AVA_TRUNK_WEIGHTS) / sum(P.AVA_TRUNK_WEIGHTS)  # chest, back, pelvis core
#: The AVA signals' constant part, hand and foot: ``AVA_SKIN x offset + AVA_CORE x offset + bias``.
_AVA_BIAS = np.array([P.AVA_SKIN * skin + P.AVA_CORE * core + P.AVA_BIAS for skin, core, _ in (P.AVA_HAND, P.AVA_FOOT)])
SEXES = ("male", "female")


def _row_of(x, table):
    """Which row of a ``((upper bound, value), ...)`` table each element of ``x`` is in (below the bound)."""
    return np.searchsorted(np.array([b for b, _ in table]), np.asarray(x, dtype=np.float64), side="right")


def _by_upper_bound(x, table):
    """The value of a ``((upper bound, value), ...)`` table for each element of ``x``."""
    return np.array([v for _, v in table])[_row_of(x, table)]


def du_bois_area_m2(height_m, weight_kg):
    """Body surface area of Du Bois & Du Bois (1916), ``0.202 W^0.425 H^0.725``, m2."""
    return 0.202 * np.asarray(weight_kg, dtype=np.float64) ** 0.425 * np.asarray(height_m, dtype=np.float64) ** 0.725


def mean_skin_c(t_skin_c):
    """Mean skin temperature, degC: weighted by the standard body's segment areas (as JOS-3), (...)."""
    return np.asarray(t_skin_c, dtype=np.float64) @ _W


def basal_metabolic_rate_w(height_m, weight_kg, age, sex):
    """Basal metabolic rate by Harris-Benedict (the Roza & Shizgal 1984 coefficients), W.

    ``(a + b W + c H - d age)`` kcal/day x 0.048, at least 68 W (the reference code's floor);
    H in m as JOS-3 writes it.
    """
    coef = np.array([P.HARRIS_BENEDICT[s] for s in np.atleast_1d(sex)])
    kcal = coef[:, 0] + coef[:, 1] * weight_kg + coef[:, 2] * height_m + coef[:, 3] * age
    return np.maximum(kcal * P.KCAL_DAY_TO_W, P.MIN_BMR_W)


def basal_w_m2(body):
    """Basal metabolic rate per skin area of each body, W/m2 (Harris-Benedict over Du Bois), (n,)."""
    return basal_metabolic_rate_w(body.height_m, body.weight_kg, body.age, body.sex) / du_bois_area_m2(
        body.height_m, body.weight_kg)


@dataclasses.dataclass(frozen=True)
class Body:
    """The bodies of a batch of occupants (arrays of shape (n,)).

    Attributes
    ----------
    height_m, weight_kg, age, fat_pct : ndarray
        Height (m), weight (kg), age (years), body fat (%).
    sex : tuple of str
        ``'male'`` or ``'female'`` per occupant.
    """

    height_m: np.ndarray
    weight_kg: np.ndarray
    age: np.ndarray
    sex: tuple
    fat_pct: np.ndarray

    @classmethod
    def of(cls, height_m=P.STANDARD_HEIGHT_M, weight_kg=P.STANDARD_WEIGHT_KG, age=P.DEFAULT_AGE, sex="male",
           fat_pct=P.DEFAULT_FAT_PCT, n=None):
        """Bodies from scalars or arrays (broadcast to each other, or to ``n`` occupants).

        Raises
        ------
        ValueError
            For a value outside the model's range (height 0.5-3 m, weight 20-200 kg, age 5-100,
            body fat 1-90 %, sex male or female), naming it.
        """
        sexes = np.atleast_1d(np.asarray(sex, dtype=object))
        arrays = [np.atleast_1d(np.asarray(x, dtype=np.float64)) for x in (height_m, weight_kg, age, fat_pct)]
        shape = np.broadcast_shapes(*(a.shape for a in arrays), sexes.shape, (1,) if n is None else (n,))
        if len(shape) != 1:
            raise ValueError(f"body parameters must be scalars or 1-d arrays, got shape {shape}")
        h, w, a, f = (np.broadcast_to(x, shape).copy() for x in arrays)
        s = tuple(str(x) for x in np.broadcast_to(sexes, shape))
        for (name, (lo, hi, unit)), x in zip(P.BODY_RANGES.items(), (h, w, a, f)):
            bad = ~((x >= lo) & (x <= hi))
            if bad.any():
                raise ValueError(f"{name} {x[bad][0]:g} {unit} is outside the model's range {lo:g}-{hi:g} {unit}")
        unknown = sorted(set(s) - set(SEXES))
        if unknown:
            raise ValueError(f"sex {unknown[0]!r}: expected male or female")
        return cls(h, w, a, s, f)

    def __len__(self):
        return int(self.height_m.shape[0])


class _Constants:
    """What a step needs of a batch of bodies, computed once (Takahashi et al. 2021, section 2.2)."""

    def __init__(self, body):
        n = len(body)
        net = N.network()
        self.area_rate = du_bois_area_m2(body.height_m, body.weight_kg) / P.STANDARD_AREA_M2.sum()  # (n,)
        self.area_m2 = self.area_rate[:, None] * P.STANDARD_AREA_M2  # (n, 17)
        weight_rate = body.weight_kg / P.STANDARD_WEIGHT_KG
        self.blood_rate = (P.DEFAULT_CARDIAC_INDEX * 60.0 * _by_upper_bound(body.age, P.CARDIAC_AGE) * self.area_rate
                           * P.STANDARD_AREA_M2.sum() / P.STANDARD_BLOOD_FLOW_L_H)  # (n,)
        # conductances of the network's conducting pairs, W/K
        core_skin = np.stack([t for _, t in P.CORE_SKIN_BY_FAT])[_row_of(body.fat_pct, P.CORE_SKIN_BY_FAT)]
        tables = {"artery_vein": P.ARTERY_VEIN, "vessel_core": P.VESSEL_CORE,
                  "superficial_vein_skin": P.SUPERFICIAL_VEIN_SKIN, "core_muscle": P.CORE_MUSCLE,
                  "muscle_fat": P.MUSCLE_FAT, "fat_skin": P.FAT_SKIN}
        # head and neck scale with weight / area, the rest with area^2 / weight (the reference code)
        scale = np.where(np.arange(N_SEGMENTS) < 2, (weight_rate / self.area_rate)[:, None],
                         (self.area_rate ** 2 / weight_rate)[:, None])  # (n, 17)
        self.conductance = np.zeros((n, len(net.pairs)))
        for kind, seg, pair in net.conduction:
            base = core_skin[:, seg] if kind == "core_skin" else tables[kind][seg]
            self.conductance[:, pair] = base * scale[:, seg]
        # heat capacities, J/K
        cap = np.zeros((n, N.N_NODES))
        cap[:, N.CENTRAL_BLOOD] = P.CENTRAL_BLOOD_CAPACITY * self.blood_rate
        for nodes, table, rate in ((N.ARTERY, P.ARTERY_CAPACITY, self.blood_rate),
                                   (N.VEIN, P.VEIN_CAPACITY, self.blood_rate),
                                   (N.CORE, P.CORE_CAPACITY, weight_rate), (N.SKIN, P.SKIN_CAPACITY, weight_rate)):
            cap[:, nodes] = rate[:, None] * table
        limbs = [i for i in range(N_SEGMENTS) if (N.SEGMENTS[i], "superficial_vein") in N.NODE]
        self.limbs = np.array(limbs)
        self.superficial_vein = np.array([N.NODE[N.SEGMENTS[i], "superficial_vein"] for i in limbs])
        cap[:, self.superficial_vein] = self.blood_rate[:, None] * P.SUPERFICIAL_VEIN_CAPACITY[limbs]
        cap[:, N.MUSCLE] = weight_rate[:, None] * P.MUSCLE_CAPACITY[N.LAYERED]
        cap[:, N.FAT] = weight_rate[:, None] * P.FAT_CAPACITY[N.LAYERED]
        self.capacity = cap * P.WH_TO_J
        # metabolism
        self.bmr_w = basal_metabolic_rate_w(body.height_m, body.weight_kg, body.age, body.sex)  # (n,)
        self.basal_core = self.bmr_w[:, None] * P.BASAL_CORE
        self.basal_muscle = self.bmr_w[:, None] * P.BASAL_MUSCLE[N.LAYERED]
        self.basal_fat = self.bmr_w[:, None] * P.BASAL_FAT[N.LAYERED]
        self.basal_skin = self.bmr_w[:, None] * P.BASAL_SKIN
        self.bmr_w_m2 = basal_w_m2(body)
        # age-dependent regulation
        aged = (body.age >= 60)[:, None]
        self.sweat = np.where(aged, P.SWEAT_AGED, 1.0) * P.SWEAT_SHARE * self.area_rate[:, None]
        self.dilation = np.where(aged, P.VASODILATION_AGED, 1.0) * P.VASODILATION
        self.shiver = (_by_upper_bound(body.age, P.SHIVER_AGE) * self.area_rate)[:, None] * P.SHIVER_SHARE
        bmi = body.weight_kg / body.height_m ** 2
        bat = (10.0 ** (P.NST_BMI[0] * bmi + P.NST_BMI[1]) * _by_upper_bound(body.age, P.NST_AGE)
               * _by_upper_bound(body.age, P.NST_BAT_POSITIVE_SHARE))
        self.nst_max_w = P.NST_THRESHOLD[0] * bat + P.NST_THRESHOLD[1]
        nst = self.area_rate[:, None] * P.NST_SHARE
        # blood flows at rest, L/h
        self.core_blood = P.CORE_BLOOD_BASAL * self.blood_rate[:, None]
        self.muscle_blood = P.MUSCLE_BLOOD_BASAL[N.LAYERED] * self.blood_rate[:, None]
        self.skin_blood = P.SKIN_BLOOD_BASAL * self.blood_rate[:, None]
        self.ava_flow = np.array([P.AVA_HAND[2], P.AVA_FOOT[2]]) * self.blood_rate[:, None]  # hand, foot
        # per unit of the shivering and non-shivering signals: heat of every node (W), of the
        # whole body (W) and the blood flow the shivering's work brings (L/h)
        self.shiver_nodes = np.zeros((n, N.N_NODES))
        self.shiver_nodes[:, N.CORE[N.UNLAYERED]] = self.shiver[:, N.UNLAYERED]
        self.shiver_nodes[:, N.MUSCLE] = self.shiver[:, N.LAYERED]
        self.shiver_total = self.shiver.sum(axis=1)
        self.shiver_blood = np.zeros((n, N.N_FLOWS))
        self.shiver_blood[:, N.CORE_FLOWS][:, N.UNLAYERED] = self.shiver[:, N.UNLAYERED] * P.WORK_BLOOD_L_H_PER_W
        self.shiver_blood[:, N.MUSCLE_FLOWS] = self.shiver[:, N.LAYERED] * P.WORK_BLOOD_L_H_PER_W
        self.nst_nodes = np.zeros((n, N.N_NODES))
        self.nst_nodes[:, N.CORE] = nst
        self.nst_total = nst.sum(axis=1)


def _convection(posture, v, ta, t_skin):
    """Convective coefficient per segment, W/(m2 K): natural below 0.2 m/s, ``a v^b`` above,
    scaled to the whole-body value; arrays of shape (..., n, 17)."""
    if posture == "lying":
        a, b = P.NATURAL_CONVECTION_LYING
        natural = a * np.abs(ta - t_skin) ** b
    else:
        natural = P.NATURAL_CONVECTION[posture]
    forced = P.FORCED_CONVECTION[0] * v ** P.FORCED_CONVECTION[1]
    hc = np.where(v < P.FORCED_FROM_M_S, natural, forced)
    low, gain, power = P.WHOLE_BODY_CONVECTION
    whole = np.maximum(low, gain * (v @ _W) ** power)
    return hc * (whole / (hc @ _W))[..., None]


def _exchange(c, fixed, posture, ta, tr, v, rh, t_skin=None):
    """The heat exchange with the environment (section 2.3) of one or many steps: inputs of shape
    (..., n, 17); the skin temperature only for the lying posture, whose natural convection
    depends on it.

    Returns the dry conductance to the environment ``A / R_dry`` (W/K), the heat it brings at the
    operative temperature ``A / R_dry x t_o`` (W), the evaporative conductance ``A / R_evap``
    (W/kPa), the air's vapour pressure (kPa), all (..., n, 17), and respiration's loss per watt
    of heat production, ``0.0014 (34 - ta) + 0.0173 (5.87 - pa)`` in the head's air (taken from
    the chest core), (..., n).
    """
    hc = _convection(posture, v, ta, t_skin)
    hr, f_cl = fixed.hr, fixed.f_cl
    to = (hc * ta + hr * tr) / (hc + hr)
    g_dry = c.area_m2 / (1.0 / ((hc + hr) * f_cl) + fixed.r_dry_clothing)
    g_evap = c.area_m2 / (1.0 / (P.LEWIS_K_KPA * hc * f_cl) + fixed.r_evap_clothing)
    pa_kpa = annex_d_saturation_kpa(ta) * rh / 100.0
    respiration = (P.RESPIRATION_SENSIBLE[0] * (P.RESPIRATION_SENSIBLE[1] - ta[..., 0])
                   + P.RESPIRATION_LATENT[0] * (P.RESPIRATION_LATENT[1] - pa_kpa[..., 0]))
    return g_dry, g_dry * to, g_evap, pa_kpa, respiration


class _Fixed:
    """The terms of a step that depend only on the bodies, the posture, the clothing (n, 17) and
    the activity (n,): radiative coefficient and clothing area factor, the clothing's part of
    the dry and evaporative resistances, and what the basal metabolism and the work heat
    ((par - 1) BMR, shared over the segments) add before any shivering: every node's heat
    (``source``, W, (n, 85)), the whole body's (``total_w``, W, (n,)) and the blood flows
    (``flows``, L/h, (n, 40), the skin and AVA flows left 0 for the step)."""

    def __init__(self, c, posture, clo, par):
        self.hr = P.RADIATION[posture] * (P.WHOLE_BODY_RADIATION / (P.RADIATION[posture] @ _W))
        self.f_cl = np.where(clo < 0.5, 1.0 + 0.2 * clo, 1.05 + 0.1 * clo)
        self.r_dry_clothing = 0.155 * clo
        self.r_evap_clothing = 0.155 * clo / (P.LEWIS_K_KPA * P.VAPOUR_PERMEATION)
        work_w = ((par - 1.0) * c.bmr_w)[:, None] * P.WORK_SHARE  # work heat, W: muscle if layered, else core
        n = len(par)
        core_w = c.basal_core.copy()
        core_w[:, N.UNLAYERED] += work_w[:, N.UNLAYERED]
        muscle_w = c.basal_muscle + work_w[:, N.LAYERED]
        self.source = np.zeros((n, N.N_NODES))
        self.source[:, N.CORE], self.source[:, N.MUSCLE] = core_w, muscle_w
        self.source[:, N.FAT], self.source[:, N.SKIN] = c.basal_fat, c.basal_skin
        self.total_w = self.source.sum(axis=1)
        bf_core = c.core_blood.copy()
        bf_core[:, N.UNLAYERED] += work_w[:, N.UNLAYERED] * P.WORK_BLOOD_L_H_PER_W
        bf_muscle = c.muscle_blood + work_w[:, N.LAYERED] * P.WORK_BLOOD_L_H_PER_W
        self.flows = np.zeros((n, N.N_FLOWS))
        self.flows[:, N.CORE_FLOWS], self.flows[:, N.MUSCLE_FLOWS] = bf_core, bf_muscle
        self.flows[:, N.FAT_FLOWS] = P.FAT_BLOOD_BASAL[N.LAYERED] * c.blood_rate[:, None]


class Occupants:
    """A batch of occupants whose body temperatures JOS-3 advances step by step.

    Parameters
    ----------
    body : Body
        The n bodies.
    posture : {'sitting', 'standing', 'lying'}
        Posture during the steps (the set points are found standing, as in JOS-3).

    Attributes
    ----------
    t_body_c : ndarray, shape (n, 85)
        Every node's temperature, degC (the neutral state after construction).
    setpoint_core_c, setpoint_skin_c : ndarray, shape (n, 17)
        The thermoregulation's set points, degC.
    """

    def __init__(self, body, posture="sitting"):
        if posture not in P.POSTURES:
            raise ValueError(f"posture {posture!r}: expected one of {', '.join(P.POSTURES)}")
        self.body = body
        self.n = len(body)
        self._c = _Constants(body)
        self._net = N.network()
        self._fixed_of = None  # (posture, clo, par) of the cached _Fixed terms
        self.posture = P.SETPOINT_POSTURE
        self.t_body_c = np.full((self.n, N.N_NODES), P.INITIAL_BODY_C)
        to = self.neutral_operative_c(P.SETPOINT_PAR, 0.0, P.SETPOINT_RH_PCT, P.SETPOINT_V_M_S)
        steps, dt = P.SETPOINT_STEPS
        climate = self._climate(to[:, None], to[:, None], P.SETPOINT_V_M_S, P.SETPOINT_RH_PCT, 0.0, P.SETPOINT_PAR,
                                steps)
        self._run(*climate, np.full(steps, dt), passive=True)
        self.setpoint_core_c = self.t_core_c
        self.setpoint_skin_c = self.t_skin_c
        self.posture = posture

    @property
    def t_skin_c(self):
        """Skin temperature per segment, degC, (n, 17)."""
        return self.t_body_c[:, N.SKIN].copy()

    @property
    def t_core_c(self):
        """Core temperature per segment, degC, (n, 17)."""
        return self.t_body_c[:, N.CORE].copy()

    @property
    def t_skin_mean_c(self):
        """Area-weighted mean skin temperature (the standard body's areas), degC, (n,)."""
        return mean_skin_c(self.t_body_c[:, N.SKIN])

    def met(self, par):
        """Metabolic rate of an activity ratio, met: ``par x BMR / 58.15 W/m2``, (n,)."""
        return np.asarray(par, dtype=np.float64) * self._c.bmr_w_m2 / P.MET_W_M2

    def neutral_operative_c(self, par, clo, rh_pct=P.SETPOINT_RH_PCT, v_m_s=P.SETPOINT_V_M_S):
        """The operative temperature where ISO 7730 PMV is 0 for each occupant, degC, (n,).

        At the occupant's metabolic rate (:meth:`met`), whole-body clothing ``clo``, humidity and
        relative air velocity (:func:`comfort.neutral.uniform_temperature_of_pmv`).
        """
        return uniform_temperature_of_pmv(0.0, v_m_s, rh_pct, np.broadcast_to(self.met(par), (self.n,)), clo)

    def step(self, ta_c, tr_c, v_m_s, rh_pct, clo, par, dt_s):
        """Advance every occupant by ``dt_s`` seconds in the given climate.

        Parameters
        ----------
        ta_c, tr_c, v_m_s, rh_pct, clo : array_like, broadcastable to (n, 17)
            Air temperature (degC), mean radiant temperature (degC), air velocity (m/s, >= 0),
            relative humidity (%, 0-100) and clothing insulation (clo, >= 0) per segment.
        par : array_like, broadcastable to (n,)
            Physical activity ratio, >= 1.
        dt_s : float
            Step, s (> 0).

        Raises
        ------
        ValueError
            For a non-finite or out-of-range input or a non-positive step.
        """
        self.run(*(np.asarray(x, dtype=np.float64)[None] for x in (ta_c, tr_c, v_m_s, rh_pct)), clo, par, [dt_s])

    def run(self, ta_c, tr_c, v_m_s, rh_pct, clo, par, dt_s):
        """Advance every occupant by ``m`` steps, one per climate row, and say where each ended.

        Parameters
        ----------
        ta_c, tr_c, v_m_s, rh_pct : array_like, broadcastable to (m, n, 17)
            Each step's air temperature (degC), mean radiant temperature (degC), air velocity
            (m/s, >= 0) and relative humidity (%, 0-100) per segment.
        clo : array_like, broadcastable to (n, 17)
            Clothing insulation per segment during the steps, clo (>= 0).
        par : array_like, broadcastable to (n,)
            Physical activity ratio during the steps, >= 1.
        dt_s : array_like, (m,)
            Each step's length, s (> 0).

        Returns
        -------
        ndarray, shape (m, n, 85)
            Every node's temperature after each step, degC (the last is :attr:`t_body_c`).

        Raises
        ------
        ValueError
            For a non-finite or out-of-range input or a non-positive step, before any step.
        """
        dt = np.atleast_1d(np.asarray(dt_s, dtype=np.float64))
        climate = ta, tr, v, rh, clo, par = self._climate(ta_c, tr_c, v_m_s, rh_pct, clo, par, dt.size)
        ok = dt.size == 0 or (np.isfinite(ta.sum() + tr.sum() + v.sum() + rh.sum() + clo.sum() + par.sum())
                              and min(v.min(), rh.min(), clo.min()) >= 0.0 and rh.max() <= 100.0 and par.min() >= 1.0)
        if not ok:  # say which
            for name, x, lo, hi in zip(("ta", "tr", "v", "rh", "clo", "par"), climate, (-np.inf, -np.inf, 0, 0, 0, 1),
                                       (np.inf, np.inf, np.inf, 100, np.inf, np.inf)):
                if not np.all((x >= lo) & (x <= hi) & np.isfinite(x)):
                    raise ValueError(f"JOS-3 input {name} must be finite and within {lo:g}..{hi:g}")
        if dt.ndim != 1 or not np.all((dt > 0) & np.isfinite(dt)):
            raise ValueError(f"steps {dt_s!r} s must be positive")
        return self._run(*climate, dt)

    #: Steps whose exchange with the environment is computed at once (times the batch's size).
    EXCHANGE_ROWS = 4096

    def _run(self, ta, tr, v, rh, clo, par, dt, passive=False):
        """:meth:`run` of inputs in :meth:`_climate`'s shapes (no checks); ``passive`` for the set
        points' steady state (no thermoregulation)."""
        fixed = self._fixed(clo, par)
        c, posture, m = self._c, self.posture, dt.size
        out = np.empty((m, self.n, N.N_NODES))
        t = self.t_body_c
        rows = max(1, self.EXCHANGE_ROWS // self.n)
        shared = posture != "lying"  # the exchange does not depend on the body: a block's steps at once
        for first in range(0, m, rows):
            block = slice(first, min(m, first + rows))
            if shared:
                exchange = _exchange(c, fixed, posture, ta[block], tr[block], v[block], rh[block])
            for i in range(block.start, block.stop):
                x = ([a[i - first] for a in exchange] if shared
                     else _exchange(c, fixed, posture, ta[i], tr[i], v[i], rh[i], t[:, N.SKIN]))
                t = out[i] = self._advance(fixed, x, t, dt[i], passive)
        self.t_body_c = t
        return out

    def _climate(self, ta, tr, v, rh, clo, par, m):
        """The inputs of ``m`` steps as float arrays of shape (m, n, 17), and (n, 17) for ``clo``
        and (n,) for ``par``."""
        def full(x, shape):
            if x.__class__ is not np.ndarray or x.dtype != np.float64:
                x = np.asarray(x, dtype=np.float64)
            return x if x.shape == shape else np.broadcast_to(x, shape)
        shape = (m, self.n, N_SEGMENTS)
        return tuple(full(x, shape) for x in (ta, tr, v, rh)) + (full(clo, shape[1:]), full(par, (self.n,)))

    def _fixed(self, clo, par):
        """The :class:`_Fixed` terms of the posture, clothing and activity (computed again when
        one of them changes: a recording's occupant keeps them for all its steps)."""
        key = self._fixed_of
        if key is None or key[0] != self.posture or not ((key[1] == clo).all() and (key[2] == par).all()):
            self._fixed_of = (self.posture, clo.copy(), par.copy())
            self._fixed_terms = _Fixed(self._c, self.posture, clo, par)
        return self._fixed_terms

    def _advance(self, fixed, exchange, t, dt, passive=False):
        """The body temperatures (n, 85) one backward-Euler step of ``dt`` s after ``t`` (module
        docstring), given the step's :func:`_exchange` terms."""
        c, net = self._c, self._net
        g_dry, g_dry_to, g_evap, pa_kpa, respiration_per_w = exchange
        t_skin = t[:, N.SKIN]
        # 2. thermoregulation
        if passive:
            err_core = err_skin = np.zeros((self.n, N_SEGMENTS))
        else:
            err_core, err_skin = t[:, N.CORE] - self.setpoint_core_c, t_skin - self.setpoint_skin_c
        signal = err_skin @ P.RECEPTOR  # warm - cold
        cold = np.minimum(err_skin, 0.0) @ _MINUS_RECEPTOR
        err_head = err_core[:, 0]
        # sweating, vasodilation and vasoconstriction signals: each max(a err_head + b signal, 0)
        sweat_signal, dilation, constriction = np.maximum(
            err_head[:, None] * _REGULATION_CORE + signal[:, None] * _REGULATION_SKIN, 0.0).T[:, :, None]
        e_max = (annex_d_saturation_kpa(t_skin) - pa_kpa) * g_evap
        e_max = np.where(e_max == 0.0, 0.001, e_max)
        e_sweat = c.sweat * sweat_signal * np.exp2(err_skin / 10.0)
        e_skin = np.minimum(0.06 + 0.94 * e_sweat / e_max, 1.0) * e_max  # wettedness x maximum
        bf_skin = ((1.0 + c.dilation * dilation) / (1.0 + P.VASOCONSTRICTION * constriction)
                   * np.exp2(err_skin / 6.0) * c.skin_blood)
        if passive:
            ava = 0.0
        else:
            err_trunk, err_mean_skin = err_core[:, 2:5] @ _AVA_TRUNK, err_skin @ _W
            ava = np.minimum(np.maximum((P.AVA_SKIN * err_mean_skin + P.AVA_CORE * err_trunk)[:, None] + _AVA_BIAS,
                                        0.0), 1.0) * c.ava_flow  # one hand, one foot: clipped to 0..1
        shiver = np.maximum(P.SHIVER_GAIN * cold * -err_head, 0.0)[:, None]
        nst = np.minimum(P.NST_GAIN * cold, c.nst_max_w)[:, None]
        # 3. heat production and blood flows
        q_total = fixed.total_w + c.shiver_total * shiver[:, 0] + c.nst_total * nst[:, 0]
        flows = fixed.flows + c.shiver_blood * shiver
        flows[:, N.SKIN_FLOWS] = bf_skin
        flows[:, N.AVA_FLOWS] = ava
        # 4. the network, implicit in time
        coupling = net.couplings(c.conductance, flows)
        storage = c.capacity / dt
        diagonal = storage + net.row_sums(coupling)
        diagonal[:, N.SKIN] += g_dry
        rhs = storage * t + fixed.source + c.shiver_nodes * shiver + c.nst_nodes * nst
        rhs[:, N.SKIN] += g_dry_to - e_skin
        rhs[:, N.CORE[2]] -= q_total * respiration_per_w
        return net.solve(coupling, diagonal, rhs)
