"""Thermal comfort manikin firmware: entry point on the Raspberry Pi Pico and on a laptop.

On the Pico (MicroPython >= 1.22, ``sys.platform == 'rp2'``) this file runs at boot and uses
``boards/pico.py``. On a laptop the same files run under the MicroPython unix port with the
simulated board; the launch contract (the host's ``sim://`` port builds exactly this)::

    MICROPYPATH=<repo>/firmware:<repo> micropython -X heapsize=192K <repo>/firmware/main.py \\
        --board sim [--scenario heatup|steady] [--speed max|N] [--seed N] [--ticks-start N] \\
        [--fault SPEC]... [--set KEY=VALUE]... [--config PATH]

stdin/stdout carry the binary protocol only; diagnostics go to stderr. Exit status: 0 when the
host closes stdin, 1 after an internal error (traceback on stderr), 2 for bad options (one line on
stderr). ``--speed max`` jumps the virtual clock to each deadline, ``--speed N`` runs N times real
time (default 1). ``--ticks-start`` sets the first value of the 2**30-wrapping ticks_us.
``--set`` takes scenario values (heatup: t0, t_end, ramp_s, foil_w, mdot, rh0, p, c_wall, ...;
steady: ta, tr, v, rh, p) and firmware settings (rate_fast, rate_slow in Hz, barometer=0|1,
device_id, mains_hz). Fault grammar: boards/sim/faults.py and docs/firmware.md.
"""
import sys

import preload


def _main():
    if sys.platform == "rp2":
        preload.load(preload.CORE)
        from boards import pico
        board = pico.PicoBoard()
    else:
        preload.load(preload.CORE + preload.SIM)
        if "--fault" in sys.argv:
            preload.load(("boards.sim.faults",))
        from boards.sim import board as sim
        try:
            opts = sim.parse_args(sys.argv[1:])
            if opts.board != "sim":
                raise sim.UsageError("only --board sim runs on this port")
            board = sim.SimBoard(opts)
        except sim.UsageError as e:
            sys.stderr.write("main.py: %s\n" % e)
            sys.exit(2)
    import app
    try:
        app.run(board)
    except KeyboardInterrupt:
        pass
    except Exception as e:  # never a traceback on the protocol stream
        sys.print_exception(e, sys.stderr)  # type: ignore[arg-type]
        if sys.platform == "rp2":
            import machine
            machine.reset()
        sys.exit(1)


_main()
