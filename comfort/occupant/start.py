"""The state an occupant enters the test with (``--occupant-start``).

Nobody climbs into a 5 degC cabin in thermal steady state. Two starts:

- ``room`` (the default): JOS-3's neutral state (:class:`comfort.occupant.jos3.Occupants`),
  then ``minutes`` (60) in an indoor room, uniform ``ta = tr`` = 22 degC, 50 % rh, 0.1 m/s,
  in the recording's clothing, posture and activity, in equal steps of at most ``step_s`` (60) s: the
  body of someone who walks from the office to the car.
- ``neutral``: JOS-3's neutral state itself (the set points' steady state: nude, standing,
  par 1.25, at the operative temperature of PMV 0).

A start is written as ``room ta_c=22 rh_pct=50 v_m_s=0.1 minutes=60 step_s=60`` or
``neutral`` (:meth:`StartSpec.text`, the TDMS root property ``occupant_start``), and any key may
be given to change it (``room ta_c=20 minutes=30``; :meth:`StartSpec.parse`).
"""

import dataclasses

import numpy as np

ROOM, NEUTRAL = "room", "neutral"
KINDS = (ROOM, NEUTRAL)
#: key -> (default, lowest, highest, unit) of the room start.
ROOM_KEYS = {"ta_c": (22.0, 0.0, 40.0, "degC"), "rh_pct": (50.0, 0.0, 100.0, "%"),
             "v_m_s": (0.1, 0.0, 5.0, "m/s"), "minutes": (60.0, 0.0, 24 * 60.0, "min"),
             "step_s": (60.0, 1.0, 3600.0, "s")}


@dataclasses.dataclass(frozen=True)
class StartSpec:
    """How the occupant starts (module docstring)."""

    kind: str = ROOM
    ta_c: float = ROOM_KEYS["ta_c"][0]
    rh_pct: float = ROOM_KEYS["rh_pct"][0]
    v_m_s: float = ROOM_KEYS["v_m_s"][0]
    minutes: float = ROOM_KEYS["minutes"][0]
    step_s: float = ROOM_KEYS["step_s"][0]

    @classmethod
    def parse(cls, text):
        """A start from its text: ``neutral``, ``room`` or ``room KEY=VALUE ...``.

        Raises
        ------
        ValueError
            For an unknown kind or key, a value that is not a number, out of range, or keys with
            ``neutral``; the message names it.
        """
        words = str(text).split()
        if not words or words[0] not in KINDS:
            raise ValueError(f"occupant start {text!r}: expected {' or '.join(KINDS)}, then KEY=VALUE for room "
                             f"({', '.join(ROOM_KEYS)})")
        kind, values = words[0], {}
        for word in words[1:]:
            key, sep, value = word.partition("=")
            if kind == NEUTRAL:
                raise ValueError(f"occupant start {text!r}: neutral takes no keys")
            if not sep or key not in ROOM_KEYS:
                raise ValueError(f"occupant start {text!r}: {word!r} is not one of "
                                 f"{', '.join(k + '=VALUE' for k in ROOM_KEYS)}")
            try:
                x = float(value)
            except ValueError:
                raise ValueError(f"occupant start {text!r}: {key}={value!r} is not a number") from None
            _, lo, hi, unit = ROOM_KEYS[key]
            if not (lo <= x <= hi):
                raise ValueError(f"occupant start {text!r}: {key}={x:g} is outside {lo:g}-{hi:g} {unit}")
            values[key] = x
        return cls(kind, **values)

    def text(self):
        """The start as the text :meth:`parse` reads back (every key written)."""
        if self.kind == NEUTRAL:
            return NEUTRAL
        return " ".join([ROOM] + [f"{k}={getattr(self, k):g}" for k in ROOM_KEYS])

    def describe(self):
        """The start in words (for reports)."""
        if self.kind == NEUTRAL:
            return "JOS-3's neutral state (nude, standing, at the operative temperature of PMV 0)"
        return (f"{self.minutes:g} min in a room at {self.ta_c:g} °C (air and radiant), {self.rh_pct:g} % rh, "
                f"{self.v_m_s:g} m/s, in the test's clothing and activity")

    def apply(self, occupants, clo, par):
        """Bring ``occupants`` (a :class:`comfort.occupant.jos3.Occupants` in its neutral state)
        to this start.

        Parameters
        ----------
        clo : array_like, (17,) or (n, 17)
            Clothing per segment during the room time, clo.
        par : array_like, (n,) or scalar
            Activity during the room time.
        """
        if self.kind == NEUTRAL or self.minutes == 0:
            return
        steps = int(np.ceil(self.minutes * 60.0 / self.step_s - 1e-9))
        dt = self.minutes * 60.0 / steps
        occupants.run(self.ta_c, self.ta_c, self.v_m_s, self.rh_pct, clo, par, np.full(steps, dt))
