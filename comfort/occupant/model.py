"""An occupant in a recording: JOS-3 stepped at the slow rows, then the Berkeley sensation and comfort.

:class:`OccupantModel` holds the occupants' state between calls, so a live recording and a
whole file give the same numbers. At the first row the occupant enters in the start state
(:mod:`comfort.occupant.start`); each later row advances JOS-3 from the previous row's time to
its own with that row's climate (backward Euler over the whole interval, as JOS-3 steps), then:

- sensation per segment from the skin temperature, its neutral value, the mean skin temperature
  and the rates of skin and core temperature over the step (the first row: rates 0);
- the overall sensation and its rule, local comfort, overall comfort and its rule (Rule 2 where
  the caller says the conditions are transient).

**Neutral skin temperatures** (the sensation model's set points, Zhang et al. 2010 Part I: the
skin temperatures of a person feeling neutral): JOS-3's steady state, in the test's clothing,
posture and activity, in a uniform climate at the operative temperature where ISO 7730 PMV is 0
(50 % rh, 0.1 m/s): the approach of Zhao et al. (2014), Building and Environment 72, 300-308
("adaptive neutral setpoints"). **Core temperature** for the dynamic term: the pelvis core, the
node JOS-3's validation compares with rectal temperature.
"""

import dataclasses

import numpy as np

from . import berkeley, jos3_network
from .clothing import segment_clo
from .jos3 import Body, Occupants, basal_w_m2, mean_skin_c
from .mapping import InputHold
from .segments import N_SEGMENTS, INDEX
from .jos3_parameters import MET_W_M2, SETPOINT_PAR, SETPOINT_RH_PCT, SETPOINT_V_M_S
from .start import StartSpec

#: Steady state for the neutral skin temperatures: implicit steps (count, seconds).
NEUTRAL_STEPS = (12, 3600.0)
NEUTRAL_RH_PCT, NEUTRAL_V_M_S = 50.0, 0.1
CORE_SEGMENT = INDEX["pelvis"]
#: The JOS-3 nodes the sensation model reads: the skin of every segment, then the core of CORE_SEGMENT.
MEASURED = np.append(jos3_network.SKIN, jos3_network.CORE[CORE_SEGMENT])

@dataclasses.dataclass(frozen=True)
class OccupantSettings:
    """Who sits in the manikin's place: body, clothing distribution, posture and start.

    The activity comes from the recording's metabolic rate (:meth:`par_of`) and the clothing's
    whole-body insulation from its clo; the defaults are JOS-3's standard body, the clothing
    ensemble nearest the clo, seated, the room start.
    """

    height_m: float = 1.72
    weight_kg: float = 74.43
    age: float = 20.0
    sex: str = "male"
    clothing: object = None
    posture: str = "sitting"
    start: StartSpec = StartSpec()

    def body(self):
        """The :class:`~comfort.occupant.jos3.Body` (ValueError for values outside the model's range)."""
        return Body.of(self.height_m, self.weight_kg, self.age, self.sex)

    def par_of(self, met):
        """The physical activity ratio of a metabolic rate for this body: ``met x 58.15 / BMR`` (BMR
        in W/m2, Harris-Benedict over the Du Bois area; 1.1 met is par 1.36 for the standard body).

        Raises
        ------
        ValueError
            When the rate is below the body's basal metabolism (par < 1).
        """
        bmr = basal_w_m2(self.body())[0]
        par = float(met) * MET_W_M2 / bmr
        if par < 1.0:
            raise ValueError(f"met {float(met):g} is below the occupant's basal metabolism ({bmr / MET_W_M2:.2f} met)")
        return par

    def model(self, clo, met):
        """The :class:`OccupantModel` of a recording with this clothing and metabolic rate."""
        return OccupantModel(self.body(), par=self.par_of(met), clo=clo, clothing=self.clothing,
                             posture=self.posture, start=self.start)


class OccupantModel:
    """The occupants of a recording (module docstring); ``n`` of them, from the batch of ``body``.

    Parameters
    ----------
    body : Body
        The occupants' bodies.
    par : float or array_like (n,)
        Physical activity ratio (>= 1).
    clo : float
        Whole-body clothing insulation, clo.
    clothing : str or dict or None
        Ensemble name, per-segment dict or None (:func:`comfort.occupant.clothing.segment_clo`).
    posture : str
        JOS-3 posture (default sitting).
    start : StartSpec
        How the occupants enter.

    Raises
    ------
    ValueError
        For bad body, posture, clothing or activity.
    """

    def __init__(self, body=None, *, par, clo, clothing=None, posture="sitting", start=StartSpec()):
        self.body = Body.of() if body is None else body
        self.n = len(self.body)
        self.par = np.broadcast_to(np.asarray(par, dtype=np.float64), (self.n,)).copy()
        if not np.all(self.par >= 1.0):
            raise ValueError(f"activity ratio par {self.par.min():g} must be 1 or more")
        self.clo = segment_clo(clo, clothing)
        self.posture, self.start = posture, start
        neutral = Occupants(self.body, posture)
        to = neutral.neutral_operative_c(self.par, float(clo), NEUTRAL_RH_PCT, NEUTRAL_V_M_S)
        neutral.run(to[:, None], to[:, None], NEUTRAL_V_M_S, NEUTRAL_RH_PCT, self.clo, self.par,
                    np.full(NEUTRAL_STEPS[0], NEUTRAL_STEPS[1]))
        self.t_skin_neutral_c = neutral.t_skin_c
        self.t_skin_mean_neutral_c = neutral.t_skin_mean_c
        self.occupants = Occupants(self.body, posture)
        start.apply(self.occupants, self.clo, self.par)
        # before the first finite input: the start's climate (the room's, or JOS-3's neutral one)
        if start.kind == "neutral":
            room = self.occupants.neutral_operative_c(SETPOINT_PAR, 0.0)[:, None]
            v0, rh0 = SETPOINT_V_M_S, SETPOINT_RH_PCT
        else:
            room, v0, rh0 = start.ta_c, start.v_m_s, start.rh_pct
        self._hold = [InputHold(np.broadcast_to(x, (self.n, N_SEGMENTS))) for x in (room, room, v0, rh0)]
        self._last_t = None  # time of the previous row, s

    def advance(self, t_s, ta_c, tr_c, v_m_s, rh_pct, transient):
        """The occupants at the next rows.

        Parameters
        ----------
        t_s : array_like, (m,)
            Times, s, increasing, after the previous call's.
        ta_c, tr_c, v_m_s, rh_pct : array_like, broadcastable to (m, n, 17)
            The climate per segment (NaN: hold the previous input).
        transient : array_like of bool, (m,)
            Transient conditions at each row (overall comfort Rule 2).

        Returns
        -------
        dict of str to ndarray
            ``t_skin_c``, ``t_skin_mean_c``, ``t_core_c``, ``sensation``, ``sensation_overall``,
            ``sensation_rule``, ``comfort``, ``comfort_overall``, ``comfort_rule`` and the inputs as
            given to JOS-3, ``ta_c``, ``tr_c``, ``v_m_s``, ``rh_pct``, ``clo``: (m, n, 17) per
            segment, (m, n) otherwise.
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
        m, n, shape = t.size, self.n, (t.size, self.n, N_SEGMENTS)
        given = [np.broadcast_to(np.asarray(x, dtype=np.float64), shape) for x in (ta_c, tr_c, v_m_s, rh_pct)]
        given[2], given[3] = np.maximum(given[2], 0.0), np.clip(given[3], 0.0, 100.0)  # NaN stays NaN
        ta, tr, v, rh = (h.apply(x) for h, x in zip(self._hold, given))
        occ = self.occupants
        # a step to every row after the previous one (the first row ever has none)
        dt = np.diff(t, prepend=t[:1] if self._last_t is None else self._last_t)
        steps = dt > 0
        stepped = np.flatnonzero(steps)
        rows = max(1, occ.EXCHANGE_ROWS // n)  # steps per run: every node's path is held for these only
        states = np.concatenate([occ.t_body_c[None, :, MEASURED]] + [  # before the call, after each step
            occ.run(ta[k], tr[k], v[k], rh[k], self.clo, self.par, dt[k])[..., MEASURED]
            for k in (stepped[first:first + rows] for first in range(0, stepped.size, rows))])
        at_rows = states[np.cumsum(steps)]  # each row's: after as many steps as rows up to it stepped
        skin, core = at_rows[..., :N_SEGMENTS], at_rows[..., N_SEGMENTS]
        rate = np.zeros(at_rows.shape)
        rate[stepped] = np.diff(states, axis=0) / dt[stepped][:, None, None]
        rate_skin, rate_core = rate[..., :N_SEGMENTS], rate[..., N_SEGMENTS]
        if m:
            self._last_t = t[-1]
        mean = mean_skin_c(skin)
        local = berkeley.local_sensation(skin, self.t_skin_neutral_c, mean, self.t_skin_mean_neutral_c,
                                         rate_skin, rate_core)
        overall, rule = berkeley.overall_sensation(local)
        comfort = berkeley.local_comfort(local, overall)
        transient = np.broadcast_to(np.asarray(transient, dtype=bool)[:, None], (m, n))
        comfort_overall, comfort_rule = berkeley.overall_comfort(comfort, transient)
        return dict(t_skin_c=skin, t_skin_mean_c=mean, t_core_c=core, sensation=local, sensation_overall=overall,
                    sensation_rule=rule, comfort=comfort, comfort_overall=comfort_overall,
                    comfort_rule=comfort_rule, ta_c=ta, tr_c=tr, v_m_s=v, rh_pct=rh,
                    clo=np.broadcast_to(self.clo, shape).copy())
