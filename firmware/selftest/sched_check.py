"""Clock and deadline scheduler across the 2**30 wrap of the sim's ticks_us; prints JSON."""
import json

from boards.sim.board import MASK, ticks_add, ticks_diff
from clock import Clock
from scheduler import Deadline, period_us

out = {}


class Ticks:
    """A board stand-in whose ticks the check moves by hand."""

    def __init__(self, t):
        self.t = t & MASK
        self.ticks_add = ticks_add
        self.ticks_diff = ticks_diff

    def ticks_us(self):
        return self.t


out["ticks_diff_wrap"] = ticks_diff(5, MASK - 4)  # 10 us across the wrap
out["ticks_add_wrap"] = ticks_add(MASK - 4, 10)
out["period_10hz"] = period_us(10000)
out["period_20hz"] = period_us(20000)
out["period_10mhz"] = period_us(10)

b = Ticks(MASK + 1 - 250000)  # a quarter second before the wrap
clock = Clock(b)
d = Deadline(b, 100000)
d.start(clock.now())
fired = []
times = []
for _ in range(2000):  # 1 ms steps over two seconds, through the wrap
    now = clock.now()
    if d.due(now):
        fired.append(clock.t_epoch * (MASK + 1) + now)
        d.advance(clock.now())
    times.append(clock.t_epoch * (MASK + 1) + clock.t_us)
    b.t = (b.t + 1000) & MASK
out["fired"] = len(fired)
out["fired_steps"] = sorted(set(fired[i + 1] - fired[i] for i in range(len(fired) - 1)))
out["monotonic"] = all(times[i + 1] > times[i] for i in range(len(times) - 1))
out["epoch_after"] = clock.t_epoch
out["overruns_clean"] = d.overruns

# a cycle that ends 2.5 periods late: two deadlines skipped, the grid kept
b.t = 1000
clock = Clock(b)
d = Deadline(b, 100000)
d.start(clock.now())
b.t = 1000 + 250000
d.advance(clock.now())
out["overruns_late"] = d.overruns
out["next_after_late"] = d.next
out["until_after_late"] = d.until(b.t)
print(json.dumps(out))
