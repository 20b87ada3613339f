"""Executors: run many independent tasks, isolate their failures, report as they finish.

    ex = LocalExecutor(jobs=2, timeout_s=600)       # or DaskExecutor(scheduler=None, jobs=2)
    ex.run(tasks, on_done)                           # tasks: [(key, fn, args)]

`on_done(key, Outcome)` is called in the calling process as each task ends, in
completion order (not submission order); it may return further tasks [(key, fn, args)],
which the same run() then runs too (before the tasks not yet started). Outcome.status:
- "ok": fn returned (Outcome.value is its return value);
- "error": fn raised (Outcome.error: 'Type: message (file:line)');
- "timeout": the task ran past timeout_s (+ grace) and was killed: locally its process;
  under Dask the task is cancelled and the worker process running it restarted (the
  clock starts when its worker reports it executing; the flight also checks its
  own deadline, ftcbed.campaign.store.fly_one, and returns a timeout where it can);
- "worker_died": the process running it died (signal, os._exit, out of memory).
A failed task never stops the others.

LocalExecutor: one fresh process per task (fork where available), at most `jobs` at
once, its own bookkeeping (no pool to break): a dead process is that task's failure
only. Children ignore SIGINT, die with the parent (PR_SET_PDEATHSIG), each leads a
process group that the parent SIGKILLs when the task ends, times out or the parent is
interrupted: nothing a worker started outlives its task. DaskExecutor: `distributed.Client(scheduler)`, or a
LocalCluster of `jobs` single-threaded worker processes when no address is given; a
task whose worker dies is retried by Dask (distributed.scheduler.allowed-failures,
default 3) and then reported as worker_died (KilledWorker).
"""
from __future__ import annotations

import ctypes
import gc
import logging
import multiprocessing as mp
import multiprocessing
import os
import signal
import sys
import time
import traceback
from dataclasses import dataclass
from multiprocessing.connection import wait
from pathlib import Path
from typing import Any, Callable

KILL_GRACE_S = 5.0


@dataclass
class Outcome:
    status: str                      # ok | error | timeout | worker_died
    value: Any = None
    error: str | None = None
    wall_time_s: float = 0.0


def _error_text(e: BaseException) -> str:
    tb = traceback.extract_tb(e.__traceback__)
    where = f" ({Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
    return f"{type(e).__name__}: {e}{where}"


def _die_with_parent(parent_pid: int) -> None:
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)          # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent_pid:             # the parent died before prctl
        os._exit(1)


def _own_group(pid: int) -> None:
    """Make process `pid` the leader of a process group of its own (called by both the
    parent and the child, whichever runs first: the usual idiom against the race)."""
    try:
        os.setpgid(pid, pid)
    except OSError:          # already so, or (spawn) the child has exec'd: its own then
        pass


def _kill_group(p) -> None:
    """SIGKILL worker `p`'s process group (the worker and what it started), then `p`
    itself should it not lead one."""
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except OSError:          # no such group (gone, or setpgid failed)
        pass
    if p.exitcode is None and p.is_alive():
        p.kill()


def _child(conn, parent_pid, fn, args):
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _own_group(0)
    _die_with_parent(parent_pid)
    try:
        value = fn(*args)
        msg: tuple = ("ok", value, None)
    except BaseException as e:                 # noqa: BLE001 - reported, not swallowed
        msg = ("error", None, _error_text(e))
    try:
        conn.send(msg)
    except Exception as e:                     # e.g. an unpicklable return value
        conn.send(("error", None, f"result not transferable: {_error_text(e)}"))
    conn.close()


def _context():
    methods = mp.get_all_start_methods()
    return mp.get_context("fork" if "fork" in methods else "spawn")


class LocalExecutor:
    name = "local"

    def __init__(self, jobs: int = 1, timeout_s: float | None = None,
                 grace_s: float = KILL_GRACE_S):
        self.jobs = max(1, int(jobs))
        self.timeout_s = timeout_s
        self.grace_s = grace_s
        self.children: list[int] = []          # pids currently running (for tests/diagnostics)

    def run(self, tasks: list[tuple], on_done: Callable[[Any, Outcome], list | None],
            on_start: Callable[[Any, int], None] | None = None,
            stop: Callable[[], bool] = lambda: False) -> bool:
        """Run the tasks (and those on_done returns); False if stop() became true first
        (the running tasks are then killed and not reported)."""
        ctx = _context()
        pending = list(reversed(tasks))

        def report(key, outcome):
            pending.extend(reversed(on_done(key, outcome) or ()))
        running: dict = {}                     # key -> (proc, conn, t_start, msg)
        me = os.getpid()
        try:
            while (pending or running) and not stop():
                while pending and len(running) < self.jobs:
                    key, fn, args = pending.pop()
                    r, w = ctx.Pipe(duplex=False)
                    p = ctx.Process(target=_child, args=(w, me, fn, args), daemon=False)
                    p.start()
                    _own_group(p.pid)
                    w.close()
                    running[key] = [p, r, time.monotonic(), None]
                    self.children = [v[0].pid for v in running.values()]
                    if on_start:
                        on_start(key, p.pid)
                limit = None if self.timeout_s is None else self.timeout_s + self.grace_s
                wait_s = 0.5
                if limit is not None:
                    now = time.monotonic()
                    wait_s = max(0.01, min([wait_s] + [v[2] + limit - now for v in running.values()]))
                objs = [v[1] for v in running.values() if v[3] is None] + \
                       [v[0].sentinel for v in running.values()]
                wait(objs, timeout=wait_s)
                now = time.monotonic()
                for key in list(running):
                    p, conn, t0, msg = running[key]
                    if msg is None and conn.poll():
                        try:
                            msg = running[key][3] = conn.recv()
                        except (EOFError, OSError):
                            msg = None
                    if p.exitcode is not None or (msg is not None and not p.is_alive()):
                        p.join()
                        _kill_group(p)         # what the finished worker left running
                        conn.close()
                        del running[key]
                        self.children = [v[0].pid for v in running.values()]
                        wall = now - t0
                        if msg is not None:
                            st, value, err = msg
                            report(key, Outcome(st, value, err, wall))
                        else:
                            code = p.exitcode
                            how = (f"killed by signal {signal.Signals(-code).name}" if code < 0
                                   else f"exited with code {code}")
                            report(key, Outcome("worker_died", None,
                                                 f"the worker process (pid {p.pid}) {how} "
                                                 "before the run finished", wall))
                    elif limit is not None and now - t0 > limit:
                        _kill_group(p)
                        p.join()
                        conn.close()
                        del running[key]
                        self.children = [v[0].pid for v in running.values()]
                        report(key, Outcome("timeout", None,
                                             f"killed after {now - t0:.1f} s (per-run timeout "
                                             f"{self.timeout_s:g} s + {self.grace_s:g} s grace)",
                                             now - t0))
            return not stop()
        finally:
            for p, _conn, _, _ in running.values():  # interrupted: no worker outlives us
                _kill_group(p)
            for p, conn, _, _ in running.values():
                p.join()
                conn.close()
            self.children = []


def _executing(dask_worker) -> list:
    """(On a Dask worker) the keys of the tasks it is executing now, not those queued."""
    return [ts.key for ts in dask_worker.state.executing]


class SchedulerUnreachable(OSError):
    """The Dask scheduler given could not be reached (one line)."""


def check_scheduler(address: str, timeout_s: float = 3.0) -> None:
    """SchedulerUnreachable unless a Dask client connects to `address` within timeout_s."""
    from distributed import Client  # lazy: optional dependency distributed (extra dask)
    quiet = [logging.getLogger(n) for n in ("distributed", "distributed.client",
                                             "distributed.comm", "tornado")]
    levels = [lg.level for lg in quiet]
    for lg in quiet:
        lg.setLevel(logging.CRITICAL)
    hook, sys.unraisablehook = sys.unraisablehook, lambda *a: None   # a failed Client's __del__
    why = None
    try:
        client = Client(address, timeout=f"{timeout_s}s", set_as_default=False)
        client.close()
    except Exception as e:               # refused, timed out, not a scheduler, bad address
        why = (str(e).splitlines()[0] if str(e) else "") or type(e).__name__
    finally:
        for lg, lv in zip(quiet, levels):
            lg.setLevel(lv)
        gc.collect()
        sys.unraisablehook = hook
    if why is not None:
        raise SchedulerUnreachable(f"--scheduler {address}: cannot reach a Dask scheduler "
                                   f"within {timeout_s:g} s ({why[:120]})")


class DaskExecutor:
    """Tasks on a Dask cluster: the scheduler's (`scheduler` address) or a LocalCluster of
    `jobs` single-threaded worker processes. The local cluster's workers are forked from
    this process where the platform can fork (`forks_local_workers`), so they start with
    what the campaign preloaded (ftcbed.campaign.store.preload: imports, compiled kernels),
    also when one is restarted after a timeout, instead of paying it again in each fresh
    interpreter (the cost: docs/speed.md,
    bench/bench_campaign.py); elsewhere Dask's default start method."""

    name = "dask"

    def __init__(self, scheduler: str | None = None, jobs: int = 1,
                 timeout_s: float | None = None):
        self.scheduler = scheduler
        self.jobs = max(1, int(jobs))
        self.timeout_s = timeout_s

    @property
    def shares_store(self) -> bool:
        """The workers run on this machine (a LocalCluster): they write into the store
        themselves instead of sending every file back through the scheduler."""
        return self.scheduler is None

    @property
    def forks_local_workers(self) -> bool:
        return self.scheduler is None and "fork" in multiprocessing.get_all_start_methods()

    def local_cluster(self):
        """The LocalCluster (its workers started as `worker_start_method` says; run()
        holds that for the cluster's life, so that a worker restarted after a timeout is
        forked warm too, not spawned cold)."""
        from distributed import LocalCluster  # lazy: optional dependency distributed (extra dask)
        with self.worker_start_method():
            return LocalCluster(n_workers=self.jobs, threads_per_worker=1, processes=True,
                                dashboard_address=None, silence_logs=40)

    def worker_start_method(self):
        """A dask.config context: fork the local workers where they fork (Dask reads the
        method each time a nanny starts a worker process)."""
        import dask  # lazy: optional dependency dask (extra dask)
        return dask.config.set({"distributed.worker.multiprocessing-method": "fork"}
                               if self.forks_local_workers else {})

    def run(self, tasks: list[tuple], on_done: Callable[[Any, Outcome], list | None],
            on_start=None, stop: Callable[[], bool] = lambda: False) -> bool:
        from distributed import Client  # lazy: optional dependency distributed (extra dask)
        from distributed import wait as dask_wait  # lazy: optional dependency distributed (extra dask)
        try:
            from distributed.scheduler import KilledWorker  # lazy: optional dependency distributed (extra dask)
        except ImportError:                      # pragma: no cover - older distributed
            from distributed import KilledWorker  # lazy: optional dependency distributed (extra dask)
        with self.worker_start_method():     # for the cluster's life (restarts included)
            return self._run(tasks, on_done, stop, Client, dask_wait, KilledWorker)

    def _run(self, tasks, on_done, stop, Client, dask_wait, KilledWorker) -> bool:
        cluster = None
        if self.scheduler:
            client = Client(self.scheduler, timeout="10s")
        else:
            cluster = self.local_cluster()
            client = Client(cluster)
        futures: dict = {}
        t0: dict = {}
        left: set = set()

        def submit(more):
            for key, fn, args in more or ():
                f = client.submit(fn, *args, key=f"ftcbed-{key}", pure=False)
                futures[f] = key
                t0[key] = time.monotonic()
                left.add(f)

        def report(key, outcome):
            submit(on_done(key, outcome))

        try:
            submit(tasks)
            started: dict = {}                   # future -> when it was first seen processing
            limit = None if self.timeout_s is None else self.timeout_s + KILL_GRACE_S
            while left and not stop():
                try:
                    done, _ = dask_wait(list(left), timeout=0.5, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                if limit is not None and left - set(done):
                    left -= set(self._expire(client, left - set(done), started, limit,
                                             futures, report))
                for f in sorted(done, key=lambda f: f.key):
                    left.discard(f)
                    key = futures[f]
                    wall = time.monotonic() - t0[key]
                    try:
                        out = Outcome("ok", f.result(), None, wall)
                    except KilledWorker as e:
                        out = Outcome("worker_died", None, "Dask KilledWorker: the workers "
                                      f"running this task died repeatedly ({e})", wall)
                    except Exception as e:       # the task raised on the worker
                        out = Outcome("error", None, _error_text(e), wall)
                    f.release()
                    report(key, out)
            return not stop()
        finally:
            try:
                client.cancel(list(futures), force=True)
            except Exception:
                pass
            client.close()
            if cluster is not None:
                cluster.close()

    def _expire(self, client, waiting, started, limit, futures, on_done) -> list:
        """Cancel every task processing for longer than `limit` s and restart the worker
        process running it (a hung flight never returns to check its own deadline);
        report each as a timeout. Returns the expired futures."""
        now = time.monotonic()
        try:
            processing = client.run(_executing)   # worker -> keys it is running now
        except Exception:                         # the scheduler is busy: next time
            return []
        where = {k: w for w, keys in processing.items() for k in keys}
        expired, workers = [], set()
        for f in waiting:
            if f.key not in where:
                continue
            t0 = started.setdefault(f, now)
            if now - t0 > limit:
                expired.append(f)
                workers.add(where[f.key])
        if not expired:
            return []
        client.cancel(expired, force=True)
        try:
            client.restart_workers(sorted(workers), raise_for_error=False)
        except Exception:                         # a worker without a nanny: it stays
            pass
        for f in expired:
            on_done(futures[f], Outcome("timeout", None,
                                        f"cancelled after {now - started[f]:.1f} s on its Dask "
                                        f"worker (per-run timeout {self.timeout_s:g} s + "
                                        f"{KILL_GRACE_S:g} s grace); the worker was restarted",
                                        now - started[f]))
        return expired
