"""Import the firmware module by module, collecting in between.

Compiling every module inside one nested import leaves the parse trees' holes between the
bytecode and fragments the heap (measured on the unix port at 192K: the largest free block shrinks
from ~24K to ~3K). Importing in dependency order, one module per collection, avoids it.
"""
import gc

CORE = ("protocol.constants", "protocol.fixed", "protocol.framing", "protocol.messages",
        "protocol.codec", "protocol.manikin", "lut", "config", "drivers.max31856",
        "drivers.max31865", "drivers.ads1115", "drivers.sht4x", "drivers.bmp280", "sampler",
        "acquisition", "clock", "scheduler", "link", "app")
SIM = ("boards.sim.buses", "boards.sim.chips", "boards.sim.chamber", "boards.sim.world",
       "boards.sim.board")


def load(names):
    for name in names:
        gc.collect()
        __import__(name)
    gc.collect()
