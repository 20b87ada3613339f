"""Benchmarks of issue 14, all ratios taken in one process and one run of this script.

    .venv/bin/python bench/run_bench.py [--repeats N] [--json bench/results/local.json]
                                        [--long-s 3600] [--markdown]

Costs are CPU seconds of this process (time.process_time), best of N repeats: on a shared
machine the wall clock also counts the time other processes hold the cores (at a load
average of 10 on 2 cores a wall time is 3-5 times the CPU time), the CPU time does not.
Wall times are reported next to them. The load average is printed at the start and end.

1. Ideal plant, paper-calm (40 s, control 100 Hz): CPU time of the flight (Flight.fly,
   after assemble) and the real-time factor, at the scenario's 1 kHz plant rate and in the
   fast mode `sim_rate_hz=100` (its accuracy: bench/ideal_rate_accuracy.py, docs/speed.md).
2. JSBSim (the three interleaved, best of N each): bare JSBSim (load + trim, then only
   FGFDMExec.run() for the same duration and rate), the plant wrapper alone (JSBSimPlant.step
   with the trim command, calm air) and the closed-loop paper-calm run (Flight.fly:
   controller, wind sampling, fault schedule, recording, the record built), all three timed
   from the trimmed aircraft (the closed loop's reset and trim, a fixed cost per flight, is
   subtracted and reported): the ratios closed/bare and wrapper/bare, at 1 kHz / 100 Hz and
   at 120 Hz / 120 Hz.
3. Per-call costs: controller update, wind sample (turbulence + gust field), .tlog message;
   the flight loop alone (bench/bench_loop.py: stub plant and law; per control tick and per
   further plant step, with paper-calm's step faults and with a varying fault).
4. Whole process of `ftcbed run scenarios/paper-calm.yaml` by stage (bench/stages.py in a
   fresh process: imports, load and trim, provenance, flight, record, metrics, .tlog,
   figures), and the CLI command itself (wall and CPU of the child).
   Wall-clock claims no unit test asserts (docs/testing.md): the continuous reference
   solves 40 s of flight in under 20 s; a 2 s MAVLink stream at 8x takes under 3 s.
5. Peak RSS of a 40 s and a long (--long-s, default 3600 s) paper-calm run with its outputs
   (figures off for the long one), each in a fresh process; the long one on the ideal
   plant in the fast mode (the record's size depends on the control rate, not the plant);
   the CPU time of each run's outputs against its flight's. Also a run of a tenth of the
   long one with the same (compiled) kernels (FTCBED_JIT=1: Numba's ~100 MiB is not
   a cost of the duration), to show the long run's memory is bounded: the difference; and
   the long run on JSBSim at the scenario's rates (1 kHz / 100 Hz, no figures: ~30 s), whose
   outputs against its flight are the issue's "small fraction". Each peak is split at the
   end into what the process allocated and the mapped library files resident (the latter
   depends on the page cache, not on ftcbed: compare runs of one bench). And paper-case15
   (the paper's wind (56) with Dryden) on JSBSim for a tenth of --long-s and for --long-s,
   the same kernels in both: the ratio of the peaks (issue 23: within 1.10).
6. CLI start-up (bench/bench_startup.py, --repeats of it): `ftcbed --help`, `validate
   scenarios/*.yaml`, `list`, with the bytecode compiled and from source.
And the Gymnasium figures (bench/bench_gym.py) with the optional extra `gym`. Each part's
result holds its own `measured` (bench/measured.py: machine, load at its start and end, UTC
time, git commit); the top-level `machine` is the whole run's.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))
import measured  # noqa: E402  (bench/measured.py)

PY = sys.executable
SCEN = ROOT / "scenarios" / "paper-calm.yaml"


def best_of(n, fn):
    """(best CPU s, best wall s, last result) of n calls of fn. fn may return
    (result, cpu_s, wall_s) to time only part of itself (a `Timed`)."""
    best_c = best_w = None
    out = None
    for _ in range(n):
        c0, w0 = time.process_time(), time.perf_counter()
        r = fn()
        c, w = time.process_time() - c0, time.perf_counter() - w0
        if isinstance(r, Timed):
            r, c, w = r.value, r.cpu_s, r.wall_s
        out = r
        best_c = c if best_c is None or c < best_c else best_c
        best_w = w if best_w is None or w < best_w else best_w
    return best_c, best_w, out


class Timed:
    def __init__(self, value, cpu_s, wall_s):
        self.value, self.cpu_s, self.wall_s = value, cpu_s, wall_s


def fly_timed(scenario, plant, without_trim: bool = False):
    """Assemble, then time only Flight.fly (the loop, the plant's reset/trim, the record).
    without_trim: minus the plant's reset (its trim), as bare_run and plant_run time their
    run() loops from a trimmed aircraft; the reset's own CPU s is the result's `reset_cpu_s`."""
    from ftcbed.flight.assemble import assemble
    flight = assemble(scenario, plant)
    reset, spent = flight.plant.reset, [0.0, 0.0]

    def timed_reset(*a, **k):
        c, w = time.process_time(), time.perf_counter()
        out = reset(*a, **k)
        spent[0] += time.process_time() - c
        spent[1] += time.perf_counter() - w
        return out
    flight.plant.reset = timed_reset
    c0, w0 = time.process_time(), time.perf_counter()
    rec = flight.fly()
    c, w = time.process_time() - c0, time.perf_counter() - w0
    if without_trim:
        c, w = c - spent[0], w - spent[1]
    t = Timed(rec, c, w)
    t.reset_cpu_s = spent[0]
    return t


def child(args, timeout=3600, env=None):
    """Run a child process (env: variables added to this one's); (stdout, wall s, CPU s
    of the child)."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    p = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=timeout,
                       env=dict(os.environ, **env) if env else None)
    w = time.perf_counter() - w0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(map(str, args))} failed:\n{p.stderr}")
    return p.stdout, w, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "local.json"),
                    help="where to write the results (default bench/results/local.json, not "
                         "tracked; latest.json is the run the README and docs/speed.md quote)")
    ap.add_argument("--long-s", type=float, default=3600.0)
    ap.add_argument("--markdown", action="store_true", help="also print the README table")
    args = ap.parse_args(argv)
    n = args.repeats

    from bench_jsbsim import bare_run, plant_run
    from ftcbed.scenario.schema import load_scenario

    sc = load_scenario(SCEN)
    dur = sc.duration_s
    res: dict = {"machine": {"python": platform.python_version(),
                             "cpu": platform.processor() or platform.machine(),
                             "cores": os.cpu_count(),
                             "load_average_start": os.getloadavg()},
                 "duration_s": dur, "repeats": n, "clock": "CPU s of the process (process_time)"}

    # 1. ideal plant
    for key, over in (("ideal_1000hz", ()), ("ideal_100hz_fast", ("sim_rate_hz=100",))):
        s = load_scenario(SCEN, over)
        b = measured.start()
        c, w, r = best_of(n, lambda: fly_timed(s, "ideal"))  # noqa: B023 (called at once by best_of)
        res[key] = {"cpu_s": c, "wall_s": w, "realtime_factor": dur / c,
                    "realtime_factor_wall": dur / w, "exit": r.meta.exit_status,
                    "sim_rate_hz": s.sim_rate_hz, "control_rate_hz": s.control_rate_hz,
                    "target_realtime_factor": 1000.0 if key == "ideal_100hz_fast" else None,
                    "measured": measured.stamp(b)}

    # 2. JSBSim: bare, wrapper, closed loop
    for rate, ctrl in ((sc.sim_rate_hz, sc.control_rate_hz), (120.0, 120.0)):
        s = load_scenario(SCEN, (f"sim_rate_hz={rate}", f"control_rate_hz={ctrl}"))
        # interleaved (bare, wrapper, closed loop) n times, so that all three see the same
        # spells of load; the best of each
        bc = bw = pc = pw = cc = cw = tc = float("inf")
        b = measured.start()
        for _ in range(n):
            c, w = bare_run(dur, rate)
            bc, bw = min(bc, c), min(bw, w)
            c, w = plant_run(dur, rate, ctrl)
            pc, pw = min(pc, c), min(pw, w)
            t = fly_timed(s, "jsbsim", without_trim=True)
            cc, cw, rr = min(cc, t.cpu_s), min(cw, t.wall_s), t.value
            tc = min(tc, t.reset_cpu_s)
        res[f"jsbsim_{int(rate)}hz"] = {
            "sim_rate_hz": rate, "control_rate_hz": ctrl,
            "bare_cpu_s": bc, "bare_wall_s": bw, "plant_wrapper_cpu_s": pc,
            "closed_loop_cpu_s": cc, "closed_loop_wall_s": cw, "trim_cpu_s": tc,
            "ratio": cc / bc, "ratio_wall": cw / bw, "wrapper_ratio": pc / bc,
            "target_ratio": 1.5 if rate == 1000.0 else 3.3,
            "bare_step_us": bc / (dur * rate) * 1e6,
            "wrapper_step_us": (pc - bc) / (dur * rate) * 1e6,
            "loop_tick_us": (cc - pc) / (dur * ctrl) * 1e6,
            "bare_realtime_factor": dur / bc, "closed_loop_realtime_factor": dur / cc,
            "exit": rr.meta.exit_status, "measured": measured.stamp(b)}

    # 3. per-call costs, and the loop alone
    res["per_call_us"] = measured.part(per_call, n, sc)
    from bench_loop import loop_costs
    res["loop_alone_us"] = measured.part(loop_costs, n)

    # speed claims that used to be asserted inside unit tests (tests assert no time)
    res["claims"] = measured.part(claims, sc)

    # 4. stages of `ftcbed run`, and the command itself
    b = measured.start()
    out, w, c = child([PY, str(ROOT / "bench" / "stages.py"), str(SCEN)])
    res["ftcbed_run_stages"] = dict(json.loads(out.strip().splitlines()[-1]),
                                    measured=measured.stamp(b))
    b = measured.start()
    with tempfile.TemporaryDirectory() as d:
        _, w, c = child([PY, "-m", "ftcbed.cli", "run", str(SCEN), "--out", str(Path(d) / "o")])
    res["ftcbed_run_process"] = {"wall_s": w, "cpu_s": c, "measured": measured.stamp(b)}

    # 5. peak memory, 40 s and long
    mem = {}
    long_label = f"{args.long_s:g}s_ideal_fast"
    for label, over, extra, env in (
            ("40s_jsbsim", (), [], None),
            (f"{args.long_s / 10:g}s_ideal_fast", (f"duration_s={args.long_s / 10}",
                                                   "sim_rate_hz=100"),
             ["--plant", "ideal", "--no-figures"], {"FTCBED_JIT": "1"}),
            (long_label, (f"duration_s={args.long_s}", "sim_rate_hz=100"),
             ["--plant", "ideal", "--no-figures"], None),
            # the case: a long run on JSBSim at the default rates (1 kHz / 100 Hz)
            (f"{args.long_s:g}s_jsbsim", (f"duration_s={args.long_s}",),
             ["--plant", "jsbsim", "--no-figures"], None)):
        cmd = [PY, str(ROOT / "bench" / "stages.py"), str(SCEN)] + extra
        for o in over:
            cmd += ["--set", o]
        b = measured.start()
        out, w, c = child(cmd, env=env)
        st = json.loads(out.strip().splitlines()[-1])
        mem[label] = {"peak_rss_mib": st["peak_rss_mib"],
                      "peak_rss_after_flight_mib": st["peak_rss_after_flight_mib"],
                      "rows": st["rows"], "stages": st["stages"], "wall_s": w, "cpu_s": c,
                      "outputs_vs_flight": outputs_vs_flight(st["stages"]),
                      "jit_env": (env or {}).get("FTCBED_JIT"),
                      "rss_end_mib": st.get("rss_end_mib", {}),
                      "anon_max_mib": st.get("anon_max_mib"), "measured": measured.stamp(b)}
    res["memory"] = mem
    import bench_paper_wind
    res["memory_paper_wind"] = measured.part(bench_paper_wind.measure, args.long_s / 10.0,
                                             args.long_s)
    # 6. CLI start-up (bench/bench_startup.py), compiled bytecode and from source
    import bench_startup
    res["startup"] = {}
    for label, extra in (("compiled", []), ("from_source", ["--from-source"])):
        with tempfile.TemporaryDirectory() as d:
            b = measured.start()
            bench_startup.main(["--repeats", str(n), "--json", str(Path(d) / "s.json")] + extra)
            res["startup"][label] = dict(json.loads((Path(d) / "s.json").read_text()),
                                         measured=measured.stamp(b))
    try:       # the Gymnasium figures (bench/bench_gym.py), with the optional extra `gym`
        import gymnasium  # noqa: F401
    except ImportError:
        pass
    else:
        import bench_gym
        res["gym"] = bench_gym.measure(n)
        res["aircraft_steps_per_s"] = res["gym"]["aircraft_steps_per_s"]
    res["peak_rss_bench_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    res["machine"]["load_average_end"] = os.getloadavg()

    outp = Path(args.json)
    outp.parent.mkdir(parents=True, exist_ok=True)
    outp.write_text(json.dumps(res, indent=2) + "\n")
    print(summary(res))
    if args.markdown:
        print(markdown(res))
    return 0


def per_call(n, sc) -> dict:
    from ftcbed.fdm.wind import DiscreteGust, SteadyWind, TurbulenceConfig, WindConfig, build_wind_field
    from ftcbed.flight.assemble import assemble
    from ftcbed.outputs.telemetry import TelemetryConfig, write_tlog
    out = {}
    wcfg = WindConfig(model="physical", steady=SteadyWind(3.0, 45.0),
                      turbulence=TurbulenceConfig(intensity="moderate", pitch_rate_gust=True),
                      gusts=(DiscreteGust(start_s=5.0, amplitude_mps=2.0, duration_s=1.0),))
    wf = build_wind_field(wcfg, seed=0, duration_s=60.0, airspeed_mps=25.0, altitude_m=500.0,
                          wingspan_m=2.9)
    k = 50000
    c, _, _ = best_of(n, lambda: [wf.sample(i * 0.001) for i in range(k)])
    out["wind_sample"] = c / k * 1e6
    # the controller on the observations of a recorded ideal flight
    s = load_scenario_fast(sc)
    flight = assemble(s, "ideal")
    rec = flight.fly()
    obs = _observations(flight, rec)
    ctrl, ref = flight.controller, flight.reference
    refs = [ref(t) for t in rec["t_s"]]

    def run_ctrl():
        ctrl.reset()
        for t, o, r in zip(rec["t_s"], obs, refs):
            ctrl.update(float(t), o, r)
    c, _, _ = best_of(n, run_ctrl)
    out["controller_update"] = c / len(obs) * 1e6
    with tempfile.TemporaryDirectory() as d:
        counts = write_tlog(rec.arrays, rec.meta, Path(d) / "t.tlog", TelemetryConfig())
        c, _, _ = best_of(n, lambda: write_tlog(rec.arrays, rec.meta, Path(d) / "t.tlog",
                                                 TelemetryConfig()))
        out["tlog_messages"] = sum(counts.values())
        out["tlog_message"] = c / sum(counts.values()) * 1e6
    return out


def claims(sc) -> dict:
    """Wall-clock claims no unit test asserts: the continuous reference solves the 40 s
    paper flight in under 20 s; streaming 2 s of flight over MAVLink at 8x takes under 3 s
    (pacing alone: 0.25 s)."""
    from ftcbed.outputs.telemetry import TelemetryConfig, stream_mavlink
    from validation.continuous_reference import simulate_continuous
    out = {}
    c = simulate_continuous(40.0)
    w = c["solver"]["wall_time_s"]
    out["continuous_reference_40s"] = {"solver_wall_s": w, "target_s": 20.0,
                                       "meets_target": w < 20.0}
    rec = fly_timed(sc, "ideal").value
    short = {k: v[:201] for k, v in rec.arrays.items()}
    meta2 = dict(rec.meta, exit_time_s=float(short["t_s"][-1]))
    # to a port nobody listens on: pacing alone sets the wall time (0.25 s)
    w0 = time.perf_counter()
    stream_mavlink(short, meta2, "udpout:127.0.0.1:9", TelemetryConfig(rate_hz=10.0), speedup=8.0)
    w = time.perf_counter() - w0
    out["mavlink_stream_2s_at_8x"] = {"wall_s": w, "paced_minimum_s": 0.25, "target_s": 3.0,
                                      "meets_target": w < 3.0}
    return out


def load_scenario_fast(sc):
    import dataclasses
    return dataclasses.replace(sc, sim_rate_hz=100.0)


def _observations(flight, rec):
    """The Observations of the record's rows (what the controller saw), rebuilt from the
    record's truth columns."""
    from ftcbed.fdm.plant import Observation
    a = rec.arrays
    return [Observation(t_s=float(a["t_s"][i]), gamma_rad=float(a["gamma_rad"][i]),
                        alpha_rad=float(a["alpha_rad"][i]), q_rad_s=float(a["q_rad_s"][i]),
                        theta_rad=float(a["theta_rad"][i]), airspeed_mps=float(a["airspeed_mps"][i]),
                        altitude_m=float(a["altitude_m"][i]), north_m=float(a["north_m"][i]),
                        rho_kgm3=flight.plant.params.rho_kgm3,
                        elevator_rad=float(a["elevator_rad"][i]), throttle=float(a["throttle"][i]))
            for i in range(a["t_s"].size)]


def summary(r: dict) -> str:
    m = r["machine"]
    L = [f"machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}; load average "
         f"{m['load_average_start'][0]:.1f} at the start, {m['load_average_end'][0]:.1f} at the end; "
         f"times are CPU seconds, best of {r['repeats']}"]
    for key, label in (("ideal_1000hz", "ideal, 1 kHz plant"),
                       ("ideal_100hz_fast", "ideal, 100 Hz plant (fast mode)")):
        x = r[key]
        target = "target >= 1000x; " if key == "ideal_100hz_fast" else ""
        L.append(f"{label}, paper-calm 40 s: {x['cpu_s']:.3f} s CPU = {x['realtime_factor']:.0f}x "
                 f"real time ({target}wall {x['wall_s']:.3f} s)")
    for rate in (1000, 120):
        x = r[f"jsbsim_{rate}hz"]
        L.append(f"JSBSim {rate} Hz plant / {x['control_rate_hz']:g} Hz control: closed loop "
                 f"{x['closed_loop_cpu_s']:.3f} s, bare run() {x['bare_cpu_s']:.3f} s: ratio "
                 f"{x['ratio']:.2f} (target <= {x['target_ratio']:g}; wall ratio "
                 f"{x['ratio_wall']:.2f}); wrapper alone {x['wrapper_ratio']:.2f}x bare; "
                 f"per step bare {x['bare_step_us']:.1f} us + wrapper {x['wrapper_step_us']:.1f} us, "
                 f"per control tick {x['loop_tick_us']:.1f} us more (closed loop minus the wrapper "
                 f"alone); trim excluded on both sides "
                 f"(the closed loop's reset and trim: {x['trim_cpu_s'] * 1e3:.1f} ms)")
    p = r["per_call_us"]
    L.append(f"per call: controller update {p['controller_update']:.1f} us, wind sample "
             f"{p['wind_sample']:.2f} us, .tlog {p['tlog_message']:.2f} us/message "
             f"({p['tlog_messages']} messages)")
    for case, x in r.get("loop_alone_us", {}).items():
        if case == "measured":             # the part's stamp (bench/measured.py), not a case
            continue
        L.append(f"the flight loop alone (stub plant and law, {case}): {x['per_tick_us']:.2f} us "
                 f"per control tick, +{x['per_substep_us']:.3f} us per further plant step")
    cl = r["claims"]
    L.append(f"continuous reference, 40 s: solved in {cl['continuous_reference_40s']['solver_wall_s']:.1f} s "
             f"wall (claim < 20 s); 2 s MAVLink stream at 8x: "
             f"{cl['mavlink_stream_2s_at_8x']['wall_s']:.2f} s wall (claim < 3 s, pacing 0.25 s)")
    st = r["ftcbed_run_stages"]
    parts = ", ".join(f"{k} {v['cpu_s']:.3f}" for k, v in st["stages"].items())
    L.append(f"`ftcbed run paper-calm` by stage (CPU s): {parts}; sum {st['total_cpu_s']:.2f} s "
             f"(wall {st['total_wall_s']:.2f} s); the command itself: {r['ftcbed_run_process']['cpu_s']:.2f} s "
             f"CPU, {r['ftcbed_run_process']['wall_s']:.2f} s wall")
    for label, x in r["memory"].items():
        if label == "measured":
            continue
        grew = ", ".join(f"{k} {v['peak_rss_mib']:.0f}" for k, v in x["stages"].items())
        split = x.get("rss_end_mib") or {}
        L.append(f"peak RSS, {label} run ({x['rows']} rows) with outputs: {x['peak_rss_mib']:.0f} MiB "
                 f"(after each stage, MiB: {grew}); {x['cpu_s']:.1f} s CPU"
                 + (f"; resident at the end: {split.get('anon', 0):.0f} MiB allocated + "
                    f"{split.get('file', 0):.0f} MiB of mapped library files (page-cache "
                    f"dependent)" if split else ""))
        o = outputs_vs_flight(x["stages"])
        L.append(f"  its outputs (record.npz, metrics, .tlog{', figures' if o['figures'] else ''}): "
                 f"{o['outputs_cpu_s']:.2f} s CPU against the flight's {o['flight_cpu_s']:.2f} s "
                 f"({100 * o['ratio']:.0f} %)" + (f"; FTCBED_JIT={x['jit_env']}"
                                                  if x.get("jit_env") else ""))
    ideal = sorted((x["rows"], k) for k, x in r["memory"].items() if k.endswith("ideal_fast") and k != "measured")
    if len(ideal) == 2:
        (n_a, a), (n_b, b) = ideal
        d = r["memory"][b]["peak_rss_mib"] - r["memory"][a]["peak_rss_mib"]
        da = (r["memory"][b].get("anon_max_mib") or math.nan) - \
            (r["memory"][a].get("anon_max_mib") or math.nan)
        L.append(f"memory bounded: the {b.split('_')[0]} run peaks {d:+.0f} MiB against the "
                 f"{a.split('_')[0]} run with the same kernels ({n_b / n_a:.0f}x the rows); "
                 f"allocated (RssAnon, the largest at a stage's end) {da:+.0f} MiB. The peaks "
                 f"include mapped library pages, which vary from process to process with the "
                 f"page cache (a difference of a few MiB either way is that noise); bounded "
                 f"means these differences stay small next to the rows' 472 B each "
                 f"({(n_b - n_a) * 472 / 2**20:.0f} MiB more rows here)")
    return "\n".join(L)


def bench_paper_wind_line(pw: dict) -> str:
    import bench_paper_wind
    return bench_paper_wind.line(pw)


def outputs_vs_flight(stages: dict) -> dict:
    """CPU seconds of a run's outputs (record.npz, metrics, .tlog, figures if drawn) and of
    its flight, from bench/stages.py's stages."""
    out = sum(stages[k]["cpu_s"] for k in ("record", "metrics", "tlog", "figures") if k in stages)
    fl = stages["flight"]["cpu_s"]
    return {"outputs_cpu_s": out, "flight_cpu_s": fl, "ratio": out / fl if fl > 0 else math.nan,
            "figures": "figures" in stages}


def markdown(r: dict) -> str:
    """The README's speed table."""
    j1, j2 = r["jsbsim_1000hz"], r["jsbsim_120hz"]
    i1, i2 = r["ideal_1000hz"], r["ideal_100hz_fast"]
    st = r["ftcbed_run_stages"]["stages"]
    mem = r["memory"]
    long_key = max((k for k in mem if not k.startswith("40s")), key=lambda k: mem[k]["rows"])
    rows = [
        ("bare JSBSim, 1 kHz (load and trim excluded)", f"{j1['bare_cpu_s']:.3f} s",
         f"{j1['bare_realtime_factor']:.0f}x"),
        ("closed loop on JSBSim, 1 kHz plant, 100 Hz control",
         f"{j1['closed_loop_cpu_s']:.3f} s (**{j1['ratio']:.2f} x bare**, target 1.5)",
         f"{j1['closed_loop_realtime_factor']:.0f}x"),
        ("bare JSBSim, 120 Hz", f"{j2['bare_cpu_s']:.3f} s", f"{j2['bare_realtime_factor']:.0f}x"),
        ("closed loop on JSBSim, 120 Hz plant and control",
         f"{j2['closed_loop_cpu_s']:.3f} s (**{j2['ratio']:.2f} x bare**, target 3.3)",
         f"{j2['closed_loop_realtime_factor']:.0f}x"),
        ("closed loop on the ideal model, 1 kHz plant, 100 Hz control", f"{i1['cpu_s']:.3f} s",
         f"{i1['realtime_factor']:.0f}x"),
        ("the same, 100 Hz plant (`--set sim_rate_hz=100`, docs/speed.md)", f"{i2['cpu_s']:.3f} s",
         f"**{i2['realtime_factor']:.0f}x** (target 1000x)"),
    ]
    L = ["| what | CPU time for 40 s of flight | real-time factor |", "|---|---|---|"]
    L += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    L.append("")
    L.append("| `ftcbed run scenarios/paper-calm.yaml` stage | CPU s | wall s |")
    L.append("|---|---|---|")
    for k, v in st.items():
        L.append(f"| {k} | {v['cpu_s']:.3f} | {v['wall_s']:.3f} |")
    L.append(f"| the whole command (child process) | {r['ftcbed_run_process']['cpu_s']:.3f} | "
             f"{r['ftcbed_run_process']['wall_s']:.3f} |")
    L.append("")
    L.append(f"Peak RSS: {mem['40s_jsbsim']['peak_rss_mib']:.0f} MiB for the 40 s run with its "
             f"outputs, {mem[long_key]['peak_rss_mib']:.0f} MiB for a {long_key.split('_')[0]} run "
             f"({mem[long_key]['rows']} rows; ideal plant, fast mode, no figures).")
    return "\n".join(L)


if __name__ == "__main__":
    sys.exit(main())
