"""A/B of the speed tricks (issue 22): each one against its plain alternative, in one run.

    FTCBED_JIT=1 .venv/bin/python bench/bench_tricks.py [--repeats 5] [--json out.json]

Variants, interleaved (A, B, C, ... then again), CPU seconds (time.process_time), best of
N with the spread (min-max) over the repeats:
1. paper-calm flight (Flight.fly minus the plant's reset) at the default rates (1 kHz plant,
   100 Hz control) on JSBSim and on the ideal plant:
   - `as-is`: the tree as it is;
   - `bindings`: JSBSim's observed properties read through the bindings' getters instead
     of the kernel's direct reads (fdm/jsbsim/direct.py), where the tree has them;
   - `listcomp`: those getters called in a list comprehension instead of the generated
     tuple (`_raw_reader`), where the tree has it;
   - `dataclass`: Observation, Command, Diagnostics and FaultState built by their own
     constructors instead of `fast_constructor`, where the tree has it;
   - `rowgetter`: the record row read by attrgetters instead of the generated `put_row`,
     where the tree generates one; `rowloop`: its fallback in ftcbed.flight.rows (each
     column's getter called in a loop), where the tree has it.
2. the seven run figures of that flight (make + save as PNG): `as-is` against the PNG
   written by matplotlib's own writer (`fig.savefig(format="png")`), where the tree has its
   own writer; and the encoding alone (`png_encode`: the same canvases encoded by
   ftcbed.outputs.png.png_bytes and by Pillow as matplotlib calls it; `draw` is the rest of
   the seven figures' cost).
A variant the tree does not have is left out (the trick is gone: what the tree does is
the plain alternative).
"""
from __future__ import annotations

import argparse
import contextlib
import io
import functools
import inspect
import importlib.util
import json
import os
import sys
import time
from itertools import chain
from operator import attrgetter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
SCEN = ROOT / "scenarios" / "paper-calm.yaml"


@contextlib.contextmanager
def _patched(pairs):
    """Set (object, attribute, value) for the block, then restore."""
    old = [(o, a, getattr(o, a)) for o, a, _ in pairs]
    for o, a, v in pairs:
        setattr(o, a, v)
    try:
        yield
    finally:
        for o, a, v in old:
            setattr(o, a, v)


def _plain_constructors():
    """(module, name, plain class) for every fast_constructor use the tree has."""
    import importlib
    out = []
    for mod, name, cls in (("ftcbed.fdm.jsbsim.plant", "new_observation", "Observation"),
                           ("ftcbed.fdm.ideal", "new_observation", "Observation"),
                           ("ftcbed.fdm.faults", "new_fault_state", "FaultState"),
                           ("ftcbed.controller.backstepping", "new_command", "Command"),
                           ("ftcbed.controller.backstepping", "new_diagnostics", "Diagnostics")):
        m = importlib.import_module(mod)
        if hasattr(m, name) and hasattr(m, cls):
            out.append((m, name, getattr(m, cls)))
    return out


def _attrgetter_rows(buf_cls):
    """A _RowBuffer subclass whose row is read by attrgetters (no generated function)."""
    class RowGetter(buf_cls):
        def __init__(self, columns, sink):
            super().__init__(columns, sink)
            sc = [c for c in self.columns if c.path is not None and c.width == 1]
            vc = [c for c in self.columns if c.path is not None and c.width > 1]
            fs = [c for c in self.columns if c.path is None and c.width == 1]
            fv = [c for c in self.columns if c.path is None and c.width > 1]
            self.slots, lo = {}, 0
            for c in sc + vc + fs + fv:
                self.slots[c.name] = (lo, lo + c.width)
                lo += c.width
            get_s = attrgetter(*(c.path for c in sc))
            get_v = attrgetter(*(c.path for c in vc))
            f_s = [c.get for c in fs]
            f_v = [c.get for c in fv]
            pack = self._put_row.__globals__["pack"]

            def put_row(block, offset, k):
                pack(block, offset, *get_s(k), *chain.from_iterable(get_v(k)),
                     *[f(k) for f in f_s], *chain.from_iterable([f(k) for f in f_v]))
            self._put_row = put_row
    return RowGetter


def flight_variants(plant: str):
    """name -> a function flying paper-calm on `plant` in that variant: CPU s of fly()
    minus the plant's reset."""
    from ftcbed.flight import simulate as sim
    from ftcbed.flight.assemble import assemble
    from ftcbed.scenario.schema import load_scenario
    sc = load_scenario(SCEN, ("outputs.figures=false", "outputs.telemetry.enabled=false"))

    def fly(prepare=None, patches=()):
        flight = assemble(sc, plant)
        p = flight.plant
        if prepare:
            prepare(p)
        reset, spent = p.reset, [0.0]

        def timed_reset(*a, **k):
            c = time.process_time()
            out = reset(*a, **k)
            spent[0] += time.process_time() - c
            return out
        p.reset = timed_reset
        with _patched(patches):
            c0 = time.process_time()
            flight.fly()
            return time.process_time() - c0 - spent[0]

    out = {"as-is": fly}
    probe = assemble(sc, plant).plant
    if getattr(probe, "_reads", None) is not None:
        out["bindings"] = lambda: fly(lambda p: setattr(p, "_reads", None))
    if hasattr(probe, "_read_raw"):
        def listcomp(p):
            p._reads = None
            getters = p._obs_get
            p._read_raw = lambda: tuple([g() for g in getters])
        out["listcomp"] = lambda: fly(listcomp)
    plain = _plain_constructors()
    if plain:
        out["dataclass"] = lambda: fly(patches=plain)
    if "exec(" in Path(inspect.getsourcefile(sim._RowBuffer)).read_text():
        out["rowgetter"] = lambda: fly(patches=[(sim, "_RowBuffer",
                                                 _attrgetter_rows(sim._RowBuffer))])
    if "generated" in inspect.signature(sim._RowBuffer).parameters:
        out["rowloop"] = lambda: fly(patches=[(sim, "_RowBuffer", functools.partial(
            sim._RowBuffer, generated=False))])
    return out


def figure_variants():
    """name -> a function making and saving the seven run figures of a paper-calm flight
    on JSBSim as PNG (ftcbed.outputs.figures.plot_run; CPU s)."""
    import tempfile
    from ftcbed.flight.assemble import assemble
    from ftcbed.outputs import figures as F
    from ftcbed.scenario.schema import load_scenario
    sc = load_scenario(SCEN, ("outputs.telemetry.enabled=false",))
    rec = assemble(sc, "jsbsim").fly()
    arrays, meta = rec.arrays, rec.meta.to_dict()
    out_dir = Path(tempfile.mkdtemp(prefix="ftcbed-bench-tricks-"))

    def plot(patches=()):
        with _patched(patches):
            c0 = time.process_time()
            F.plot_run(arrays, meta, out_dir)
            return time.process_time() - c0

    def mpl_save(fig, path, fmt, dpi, metadata=None):
        fig.savefig(path, dpi=dpi, format=fmt, metadata=metadata)
        return Path(path)

    out = {"as-is": plot}
    if hasattr(F, "png_bytes") or hasattr(F, "save_png"):
        out["matplotlib-png"] = lambda: plot([(F, "save_figure", mpl_save)])
    return out


def png_encode_variants():
    """name -> a function encoding the canvases of the seven run figures of a paper-calm
    flight on JSBSim (drawn once, before): `as-is` by ftcbed.outputs.png.png_bytes,
    `pillow` as matplotlib's writer does (PIL.Image.fromarray(rgba).save(format="png")).
    The whole-figure A/B above moves by more than the encoding under load; this isolates
    it. Also `draw`: making and drawing the seven figures (the rest of their cost)."""
    from PIL import Image
    from ftcbed.flight.assemble import assemble
    from ftcbed.outputs import figures as F
    from ftcbed.outputs import png
    from ftcbed.scenario.schema import load_scenario
    sc = load_scenario(SCEN, ("outputs.telemetry.enabled=false",))
    rec = assemble(sc, "jsbsim").fly()
    arrays, meta = rec.arrays, rec.meta.to_dict()
    canvases = []

    def draw():
        c0 = time.process_time()
        canvases.clear()
        for stem in F.RUN_STEMS:
            canvases.append(png._canvas(F.run_figure(stem, arrays, meta), F.DPI))
        return time.process_time() - c0
    draw()

    def own():
        c0 = time.process_time()
        for rgba in canvases:
            png.png_bytes(rgba, {"Software": "matplotlib"}, F.DPI)
        return time.process_time() - c0

    def pillow():
        c0 = time.process_time()
        for rgba in canvases:
            Image.fromarray(rgba).save(io.BytesIO(), format="png", dpi=(F.DPI, F.DPI))
        return time.process_time() - c0
    return {"as-is": own, "pillow": pillow, "draw": draw}


def interleaved(variants: dict, repeats: int) -> dict:
    times = {k: [] for k in variants}
    for _k, fn in variants.items():     # once each, not timed: first-call costs
        fn()
    for _ in range(repeats):
        for k, fn in variants.items():
            times[k].append(fn())
    base = min(times["as-is"])
    return {k: {"best_s": min(v), "min_s": min(v), "max_s": max(v),
                "vs_as_is": min(v) / base - 1.0, "all_s": v} for k, v in times.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=None)
    ap.add_argument("--only", choices=("flights", "figures", "png"), default=None)
    a = ap.parse_args(argv)
    from ftcbed.fdm import jit
    res = {"kernels": jit.backend(), "load_start": os.getloadavg()}
    if a.only in (None, "flights"):
        for plant in ("jsbsim", "ideal"):
            res[f"flight_{plant}"] = interleaved(flight_variants(plant), a.repeats)
    if a.only in (None, "figures"):
        res["figures"] = interleaved(figure_variants(), a.repeats)
    if a.only in (None, "png") and importlib.util.find_spec("ftcbed.outputs.png") is not None:
        res["png_encode"] = interleaved(png_encode_variants(), a.repeats)
    res["load_end"] = os.getloadavg()
    for sect, v in res.items():
        if not isinstance(v, dict):
            print(f"{sect}: {v}")
            continue
        print(sect)
        for k, t in v.items():
            print(f"  {k:15s} best {t['best_s'] * 1e3:8.1f} ms  (spread {t['min_s'] * 1e3:.1f}"
                  f"-{t['max_s'] * 1e3:.1f})  {t['vs_as_is'] * 100:+6.1f} % against as-is")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
