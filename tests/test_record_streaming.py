"""A run with an output folder records to disk (ftcbed.flight.record.ColumnSpool: RAM holds one
block of rows) and writes record.npz from the columns in chunks; the files are what the
in-RAM run gives, column for column and bit for bit, for a flight of several blocks, one
that ends early (ground impact), one cut by Ctrl-C (also in the middle of writing a block);
plain numpy.load reads them; the loop's memory does not grow with the duration; a disk
that fills up mid-flight is an output error (exit 3) that leaves the previous folder.
(Planted: ColumnSpool.write at offset 0 -> every equality fails; the spool ignored
(spool_dir not passed on by Flight.fly) -> the memory test fails; KeyboardInterrupt inside
a block write not re-written (flush advancing `start` before the writes) -> the
interrupted-in-a-block test fails.)"""
from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import numpy as np
import pytest

import ftcbed
from ftcbed.flight.fly import scenario_of
from ftcbed.flight.assemble import assemble
from ftcbed.cli.main import main
from ftcbed.flight.metrics import compute_metrics
from ftcbed.flight.record import ColumnFiles, ColumnSpool, Record, save_record
from ftcbed.flight.simulate import _RowBuffer

ROOT = Path(__file__).resolve().parent.parent
MINI = ROOT / "tests" / "data" / "mini.yaml"
CALM = ROOT / "scenarios" / "paper-calm.yaml"
# paper-calm on the ideal plant, 30 s: 3001 rows = three blocks (two full, one partial)
SEVERAL_BLOCKS = {"duration_s": 30.0}
# a dive from 30 m: ground impact after ~5 s (the run ends early, exit 1)
GROUND = {"initial.altitude_m": 30.0, "reference.initial_deg": -15.0, "reference.segments": [],
          "faults": [], "duration_s": 15.0}


def _sets(over: dict) -> list[str]:
    out = []
    for k, v in over.items():
        out += ["--set", f"{k}={json.dumps(v)}"]
    return out


def _same_columns(a, b) -> None:
    assert list(a) == list(b)
    for k in a:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        assert x.dtype == y.dtype == np.float64 and x.shape == y.shape, k
        assert x.tobytes() == y.tobytes(), k


@pytest.mark.parametrize("over, status, code", [(SEVERAL_BLOCKS, "completed", 0),
                                                (GROUND, "ground_impact", 1)])
def test_a_streamed_run_writes_the_in_ram_record(tmp_path, over, status, code):
    out = tmp_path / "o"
    assert main(["run", str(CALM), "--plant", "ideal", "--out", str(out), "--no-figures",
                 *_sets(over)]) == code
    ram = ftcbed.fly(CALM, plant="ideal", set=over)
    assert ram.meta.exit_status == status and not ram.on_disk
    if status == "completed":
        assert ram.n_rows > 2 * _RowBuffer.BLOCK
    # plain numpy reads the streamed archive; every column is the in-RAM run's, bit for bit
    with np.load(out / "record.npz", allow_pickle=False) as z:
        assert sorted(z.files) == sorted(list(ram) + ["meta"])
        _same_columns({k: z[k] for k in ram}, ram)
        meta = json.loads(str(z["meta"]))
    assert meta["exit_status"] == status and meta["exit_time_s"] == ram.meta.exit_time_s
    # and the metrics the run wrote are those of the in-RAM record
    m = json.loads((out / "metrics.json").read_text())
    want = json.loads(json.dumps(compute_metrics(ram, ram.meta, m["wall_time_s"],
                                                 ram.meta.fixed_time_bound_s)))
    m.pop("realtime_factor"), want.pop("realtime_factor")
    assert m == want
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]      # nothing else left


def _interrupt_at(t_stop: float):
    def progress(t, duration):
        if t >= t_stop:
            raise KeyboardInterrupt
    return progress


def test_an_interrupted_flight_on_disk_is_the_in_ram_one(tmp_path):
    sc = scenario_of(CALM, SEVERAL_BLOCKS, None)
    ram = assemble(sc, "ideal").fly(progress=_interrupt_at(12.0))
    disk = assemble(sc, "ideal").fly(progress=_interrupt_at(12.0), spool_dir=tmp_path)
    assert disk.on_disk and disk.meta.partial and disk.meta.exit_status == "interrupted"
    assert disk.n_rows == ram.n_rows == 1201
    _same_columns(disk, ram)
    save_record(tmp_path / "r.npz", disk.arrays, disk.meta)
    with np.load(tmp_path / "r.npz") as z:
        _same_columns({k: z[k] for k in ram}, ram)


def test_an_interrupt_inside_a_block_write_keeps_every_column_whole(tmp_path, monkeypatch):
    """Ctrl-C after some columns of a block were written and before the others: the
    record holds whole rows, the first rows of the uninterrupted flight."""
    sc = scenario_of(CALM, SEVERAL_BLOCKS, None)
    full = assemble(sc, "ideal").fly()
    write = ColumnSpool.write
    state = {"calls": 0}

    def cut(self, name, start, values):
        write(self, name, start, values)
        state["calls"] += 1
        if start == _RowBuffer.BLOCK and name == "q_rad_s" and state["calls"] < 10_000:
            state["calls"] = 10_000              # once
            raise KeyboardInterrupt

    monkeypatch.setattr(ColumnSpool, "write", cut)
    disk = assemble(sc, "ideal").fly(spool_dir=tmp_path)
    n = 2 * _RowBuffer.BLOCK                    # the second block was being written
    assert disk.meta.partial and disk.n_rows == n
    _same_columns(disk, {k: v[:n] for k, v in full.items()})


_PEAKS = """
import json, sys, tempfile, tracemalloc
import ftcbed.flight.record as record_mod
from ftcbed.flight.fly import scenario_of
from ftcbed.flight.assemble import assemble
record_mod.CHUNK_ROWS = 512

def peak(duration_s, spool_dir):
    sc = scenario_of(sys.argv[1], {"duration_s": duration_s}, None)
    flight = assemble(sc, "ideal")
    tracemalloc.start()
    rec = flight.fly(spool_dir=spool_dir)
    out = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert rec.n_rows == round(duration_s * sc.control_rate_hz) + 1
    return out

d = tempfile.mkdtemp()
for spool in (None, d):                 # once-per-process allocations: not measured
    peak(2.0, spool)
print(json.dumps({"ram": peak(40.0, None) - peak(10.0, None),
                  "disk": peak(40.0, d) - peak(10.0, d)}))
"""


@pytest.mark.slow
def test_the_loops_memory_does_not_grow_with_the_duration():
    """Bytes allocated (tracemalloc peak) while flying 10 s and 40 s, in a fresh process
    (no other test's threads allocating meanwhile): in RAM the record grows ~470 bytes per
    row (measured 472); on disk the loop holds one block of rows and the column filled
    after the flight is written in chunks (CHUNK_ROWS set to 512 here), so the peak is the
    same to a few bytes per row (measured 0.0)."""
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-c", _PEAKS, str(MINI)], capture_output=True,
                       text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    grew = json.loads(r.stdout.strip().splitlines()[-1])
    rows = 3000                                                  # 40 s - 10 s at 100 Hz
    assert grew["ram"] > 300 * rows            # the measure sees the record in RAM
    assert grew["disk"] < 10 * rows, f"{grew['disk'] / rows:.1f} bytes per row"


def test_a_disk_that_fills_up_mid_flight_is_exit_3_and_leaves_the_old_folder(
        tmp_path, monkeypatch, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "record.npz").write_bytes(b"old record")
    (out / ".ftcbed-run").write_text("{}\n")
    real = os.pwrite
    state = {"n": 0}

    def full(fd, data, offset):
        state["n"] += 1
        if state["n"] > 60:                    # the first block's columns, then ENOSPC
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data, offset)

    monkeypatch.setattr(os, "pwrite", full)
    code = main(["run", str(CALM), "--plant", "ideal", "--out", str(out), "--no-figures",
                 *_sets(SEVERAL_BLOCKS)])
    monkeypatch.setattr(os, "pwrite", real)
    assert code == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"ftcbed: error: could not write the record to {tmp_path}/: "
                   "No space left on device"]
    assert (out / "record.npz").read_bytes() == b"old record"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def test_open_reads_columns_from_the_file_when_asked(tmp_path):
    """Record.open: every column equal to Record.load's, read when asked for (a new array
    each time, nothing kept), row ranges without the rest; the .tlog of a record on disk is
    byte for byte that of the record in RAM."""
    from ftcbed.outputs.telemetry import TelemetryConfig
    from ftcbed.outputs.telemetry import write_tlog
    ram = ftcbed.fly(MINI, set={"duration_s": 25.0})
    path = save_record(tmp_path / "r.npz", ram.arrays, ram.meta)
    lazy, eager = Record.open(path), Record.load(path)
    assert lazy.on_disk and isinstance(lazy.arrays, ColumnFiles) and not eager.on_disk
    _same_columns(lazy, eager)
    _same_columns(lazy, ram)
    assert lazy["t_s"] is not lazy["t_s"]
    assert lazy.read_rows("d_hat", 1000, 1010).tobytes() == ram["d_hat"][1000:1010].tobytes()
    assert lazy.read_rows("t_s", 2490, 9999).tobytes() == ram["t_s"][2490:].tobytes()
    assert lazy.shape_of("z") == (2501, 3) and lazy.n_rows == 2501
    assert lazy.meta.to_dict() == eager.meta.to_dict()
    cfg = TelemetryConfig()
    write_tlog(lazy, lazy.meta, tmp_path / "lazy.tlog", cfg)
    write_tlog(ram, ram.meta, tmp_path / "ram.tlog", cfg)
    assert (tmp_path / "lazy.tlog").read_bytes() == (tmp_path / "ram.tlog").read_bytes()


def test_a_compressed_archive_opens_in_ram(tmp_path):
    ram = ftcbed.fly(MINI)
    path = tmp_path / "c.npz"
    np.savez_compressed(path, **ram.arrays, meta=np.array(json.dumps(ram.meta.to_dict(),
                                                                     default=str)))
    rec = Record.open(path)
    assert not rec.on_disk
    _same_columns(rec, ram)


def test_a_record_of_no_rows_streams_and_opens(tmp_path):
    """A flight that ends before its first row (the law raising at t = 0) records nothing:
    the spool, the archive and Record.open hold empty columns of the right shapes.
    (Planted: the size-0 guard in the reads removed -> TypeError.)"""
    spool = ColumnSpool({"t_s": 1, "z": 3}, tmp_path)
    spool.write("z", 0, np.zeros((0, 3)))
    path = save_record(tmp_path / "r.npz", spool.columns(0), {"exit_status": "controller_error"})
    with np.load(path) as z:
        assert z["t_s"].shape == (0,) and z["z"].shape == (0, 3)
    rec = Record.open(path)
    assert rec.on_disk and rec.n_rows == 0 and rec["z"].shape == (0, 3)
    assert rec.read_rows("z", 0, 5).shape == (0, 3)
