"""Benchmark: the thermophysiological occupant (issue 23), against pythermalcomfort's JOS3.

1. One occupant, a 3600 s heat-up (air 5 -> 30 degC, radiant 2 K below, 0.15 m/s, 50 % rh) at
   1 s steps: JOS-3 alone (one ``step`` call a step, and every step in one ``run``), and JOS-3
   with the Berkeley sensation and comfort
   (:class:`comfort.occupant.model.OccupantModel`) fed the whole recording at once and one row per
   call (as a live recording feeds it), as multiples of real time (goal >= 1000 x); pythermalcomfort
   4.8.1's JOS3 through the same heat-up beside it.
2. A campaign sweep: 100 occupants (10 clothing levels 0.5-1.4 clo x 10 activities par 1.0-1.9)
   through the first ``--batch-seconds`` (600) of the heat-up at 1 s steps, in one vectorised run,
   against 100 sequential JOS3 runs of the same in the same process (goal >= 20 x faster). Both
   do the same per-step work, so the ratio does not depend on the length.
3. The live budget: a live recording feeds the occupant one slow row (1 s) at a time, in the
   recorder's thread; the worst and the mean time of such a call, and the occupant's construction
   (once, at the first slow row), against the 1000 ms between rows.

Start-up costs apart: ``import`` in a fresh interpreter and building the occupants. Wall times,
best of ``--repeat`` for part 1 (the machine is shared), CPU times beside them. Run:
``.venv/bin/python bench/occupant.py`` (needs pythermalcomfort, a test extra).
"""
import argparse
import pathlib
import subprocess
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from comfort.occupant.clothing import segment_clo  # noqa: E402
from comfort.occupant.jos3 import Body, Occupants  # noqa: E402
from comfort.occupant.model import OccupantModel  # noqa: E402

HEATUP_S = 3600
REAL_TIME_GOAL, BATCH_GOAL = 1000.0, 20.0


def heatup(seconds):
    """Times and the climate of the heat-up: (t, ta, tr) with ta 5 -> 30 degC over 3600 s."""
    t = np.arange(0.0, seconds + 1.0)
    ta = 5.0 + 25.0 * t / HEATUP_S
    return t, ta, ta - 2.0


def import_seconds(module, repeat=3):
    code = f"import time; t = time.perf_counter(); import {module}; print(time.perf_counter() - t)"
    root = pathlib.Path(__file__).resolve().parents[1]
    return min(float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                                    cwd=root).stdout.split()[-1]) for _ in range(repeat))


def timed(make, run, repeat):
    """Best wall and CPU time of ``run(make())``, the construction not counted."""
    best_wall, best_cpu = np.inf, np.inf
    for _ in range(repeat):
        obj = make()
        w, c = time.perf_counter(), time.process_time()
        run(obj)
        best_wall, best_cpu = min(best_wall, time.perf_counter() - w), min(best_cpu, time.process_time() - c)
    return best_wall, best_cpu


def reference_model(jos3_class, clo, par):
    model = jos3_class()
    model.posture = "sitting"
    model.clo, model.par, model.v, model.rh = clo, par, 0.15, 50.0
    return model


def reference_run(model, t, ta, tr):
    """A pythermalcomfort JOS3 through the climate at 1 s steps; its final skin temperatures."""
    for k in range(1, t.size):
        model.tdb, model.tr = ta[k], tr[k]
        model.simulate(1, dtime=1.0)
    return model.t_skin


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--batch-seconds", type=int, default=600)
    ap.add_argument("--reference-runs", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    print("start-up (fresh interpreter, best of 3):")
    ours_import = import_seconds("comfort.occupant.model")
    print(f"  import comfort.occupant.model   : {ours_import * 1000:7.0f} ms")
    try:
        ref_import = import_seconds("pythermalcomfort.models")
        from pythermalcomfort.models import JOS3
    except (subprocess.CalledProcessError, ImportError):
        print("  pythermalcomfort is not installed: pip install '.[test]'")
        return 1
    print(f"  import pythermalcomfort.models  : {ref_import * 1000:7.0f} ms")
    w = time.perf_counter()
    OccupantModel(par=1.2, clo=1.0)
    print(f"  OccupantModel(par=1.2, clo=1.0) : {(time.perf_counter() - w) * 1000:7.0f} ms "
          "(set points, neutral skin, 60 min room start)")
    w = time.perf_counter()
    JOS3()
    print(f"  pythermalcomfort JOS3()         : {(time.perf_counter() - w) * 1000:7.0f} ms")

    t, ta, tr = heatup(HEATUP_S)
    clo = segment_clo(1.0)
    print(f"\n1. one occupant, {HEATUP_S} s heat-up at 1 s steps (wall, best of {args.repeat}; CPU)")

    def jos3_alone(occ):
        for k in range(1, t.size):
            occ.step(ta[k], tr[k], 0.15, 50.0, clo, 1.2, 1.0)

    def jos3_run(occ):
        occ.run(ta[1:, None, None], tr[1:, None, None], 0.15, 50.0, clo, 1.2, np.ones(t.size - 1))

    def model_whole(model):
        model.advance(t, ta[:, None, None], tr[:, None, None], 0.15, 50.0, np.ones(t.size, bool))

    def model_live(model):
        for k in range(t.size):
            model.advance(t[k:k + 1], ta[k], tr[k], 0.15, 50.0, [True])

    def new_model():
        return OccupantModel(par=1.2, clo=1.0)

    rows = []
    for label, make, run in (("JOS-3 (comfort.occupant.jos3)", lambda: Occupants(Body.of()), jos3_alone),
                             ("JOS-3, every step in one run()", lambda: Occupants(Body.of()), jos3_run),
                             ("JOS-3 + Berkeley, whole recording", new_model, model_whole),
                             ("JOS-3 + Berkeley, one row a call", new_model, model_live)):
        rows.append((label, *timed(make, run, args.repeat)))
    rows.append(("pythermalcomfort 4.8.1 JOS3", *timed(lambda: reference_model(JOS3, clo, 1.2),
                                                       lambda m: reference_run(m, t, ta, tr), 1)))
    for label, wall, cpu in rows:
        print(f"  {label:36s}: {wall:7.2f} s wall ({HEATUP_S / wall:6.0f} x real time), {cpu:7.2f} s CPU "
              f"({HEATUP_S / cpu:6.0f} x)")
    best = rows[2][1]
    print(f"  goal >= {REAL_TIME_GOAL:.0f} x real time (JOS-3 + Berkeley, whole recording): "
          f"{HEATUP_S / best:.0f} x -> {'met' if HEATUP_S / best >= REAL_TIME_GOAL else 'NOT met'}")

    n = 100
    clos, pars = np.meshgrid(np.linspace(0.5, 1.4, 10), np.linspace(1.0, 1.9, 10))
    clos, pars = clos.ravel(), pars.ravel()
    clo_batch = np.stack([segment_clo(c, "office") for c in clos])
    tb, tab, trb = heatup(args.batch_seconds)
    print(f"\n2. campaign sweep: {n} occupants (clo 0.5-1.4 x par 1.0-1.9), {args.batch_seconds} s at 1 s steps")
    batch = Occupants(Body.of(n=n))
    w, c = time.perf_counter(), time.process_time()
    for k in range(1, tb.size):
        batch.step(tab[k], trb[k], 0.15, 50.0, clo_batch, pars, 1.0)
    ours_w, ours_c = time.perf_counter() - w, time.process_time() - c
    runs = min(args.reference_runs, n)
    models = [reference_model(JOS3, clo_batch[i], pars[i]) for i in range(runs)]
    w, c = time.perf_counter(), time.process_time()
    final = [reference_run(model, tb, tab, trb) for model in models]
    ref_w, ref_c = (time.perf_counter() - w) * n / runs, (time.process_time() - c) * n / runs
    worst = np.abs(batch.t_skin_c[:runs] - np.array(final)).max()
    scaled = "" if runs == n else f" (measured {runs}, scaled to {n})"
    print(f"  one vectorised run (comfort)    : {ours_w:7.2f} s wall, {ours_c:7.2f} s CPU")
    print(f"  {n} sequential JOS3 runs        : {ref_w:7.2f} s wall, {ref_c:7.2f} s CPU{scaled}")
    print(f"  faster by                       : {ref_w / ours_w:7.1f} x wall, {ref_c / ours_c:7.1f} x CPU "
          f"(goal >= {BATCH_GOAL:.0f} x -> {'met' if ref_w / ours_w >= BATCH_GOAL else 'NOT met'})")
    print(f"  final skin temperatures agree within {worst:.4f} K")

    print("\n3. live budget: one row a call (a live recording at 1 Hz), the whole heat-up")
    w = time.perf_counter()
    model = OccupantModel(par=1.2, clo=1.0)
    build_ms = (time.perf_counter() - w) * 1000
    calls = np.empty(t.size)
    for k in range(t.size):
        w = time.perf_counter()
        model.advance(t[k:k + 1], ta[k], tr[k], 0.15, 50.0, [True])
        calls[k] = time.perf_counter() - w
    print(f"  per row: mean {calls.mean() * 1000:.2f} ms, 99th percentile {np.percentile(calls, 99) * 1000:.2f} ms, "
          f"worst {calls.max() * 1000:.1f} ms of the 1000 ms between rows ({calls.max() * 100:.2f} %)")
    print(f"  construction (once, at the first slow row): {build_ms:.0f} ms")
    return 0 if HEATUP_S / best >= REAL_TIME_GOAL and ref_w / ours_w >= BATCH_GOAL else 1


if __name__ == "__main__":
    sys.exit(main())
