"""The flight's own CPU time inside any process that flies (bench instrumentation only).

    import flight_cpu; flight_cpu.install(log_path)    # before the flights (or the fork)

Wraps ftcbed.flight.assemble's `simulate` (the one loop every run goes through) and the
JSBSim plant's `reset` (its trim) so that each flight appends one JSON line to `log_path`:
{"pid", "simulate_cpu_s", "trim_cpu_s" (the resets inside that flight), "flight_cpu_s"
(simulate's CPU less its trims: the loop), "simulate_wall_s"}. CPU is time.process_time()
of the flying process, so on a loaded machine it does not count the waiting. Forked
workers inherit the wrappers; each line is one write() to a file opened O_APPEND.
"""
from __future__ import annotations

import json
import os
import time


def install(log_path: str) -> None:
    import ftcbed.flight.assemble as asm
    from ftcbed.fdm.jsbsim.plant import JSBSimPlant
    if getattr(asm.simulate, "_flight_cpu", None) is not None:   # installed: a new log
        asm.simulate._flight_cpu["log"] = log_path
        return
    inner_sim, inner_reset = asm.simulate, JSBSimPlant.reset
    state = {"in_flight": False, "trim": 0.0, "log": log_path}

    def reset(self, *a, **k):
        c0 = time.process_time()
        try:
            return inner_reset(self, *a, **k)
        finally:
            if state["in_flight"]:
                state["trim"] += time.process_time() - c0

    def simulate(*a, **k):
        state["in_flight"], state["trim"] = True, 0.0
        c0, w0 = time.process_time(), time.perf_counter()
        try:
            return inner_sim(*a, **k)
        finally:
            cpu, wall = time.process_time() - c0, time.perf_counter() - w0
            state["in_flight"] = False
            line = json.dumps({"pid": os.getpid(), "simulate_cpu_s": cpu,
                               "trim_cpu_s": state["trim"], "flight_cpu_s": cpu - state["trim"],
                               "simulate_wall_s": wall}) + "\n"
            fd = os.open(state["log"], os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
            try:
                os.write(fd, line.encode())
            finally:
                os.close(fd)
    simulate._flight_cpu = state
    asm.simulate = simulate
    JSBSimPlant.reset = reset


def read(log_path: str) -> list[dict]:
    try:
        with open(log_path) as f:
            return [json.loads(x) for x in f if x.strip()]
    except FileNotFoundError:
        return []
