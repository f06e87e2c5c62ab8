"""Device time that never wraps: ``(t_epoch, t_us)`` over a wrapping ``ticks_us``.

``t_us`` is the raw ticks value (0 .. 2**30-1 on the RP2040 and the sim board) and ``t_epoch``
counts the completed wraps, so the host sees ``t = t_epoch * 2**30 + t_us`` microseconds and both
parts stay small ints. ``now()`` must run at least once per wrap (17.9 minutes); the main loop runs
it continuously.
"""


class Clock:
    """``board`` supplies ``ticks_us``, ``ticks_add`` and ``ticks_diff`` (period 2**30)."""

    def __init__(self, board):
        self._ticks = board.ticks_us
        self.t_us = self._ticks()
        self.t_epoch = 0
        self.boot_epoch = 0
        self.boot_us = self.t_us

    def now(self):
        """Read the ticks, count a wrap if one happened since the last call; return the ticks."""
        t = self._ticks()
        if t < self.t_us:  # the raw ticks only decrease at a wrap
            self.t_epoch += 1
        self.t_us = t
        return t

    def uptime_s(self):
        """Whole seconds since boot (may allocate a big int on the RP2040; not for the loop)."""
        total = (self.t_epoch - self.boot_epoch) * 0x40000000 + self.t_us - self.boot_us
        return total // 1000000
