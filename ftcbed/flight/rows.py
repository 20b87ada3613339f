"""The record's rows as the flight loop writes them: one row per control tick into a block.

`RowBuffer` writes each row into a block of BLOCK rows and hands the block to the column
sink (the loop's arrays in RAM, or an ftcbed.flight.record.ColumnSpool on disk) a block at
a time. A row is one `struct.pack_into` of its floats; a float64 is packed as itself, so the
columns hold what `a[name][k] = column.get(tick)` gives, bit for bit.

The row's floats are read from the tick by a function generated once from the column
declarations (a speed trick: `k_obs.gamma_rad` for the path "obs.gamma_rad",
`*k_obs.d_true` for a vector, `get_i(k)` for a column declared as a function), instead
of calling each column's getter in a loop: what it saves is in docs/speed.md ("The speed
tricks that stay"; bench/bench_tricks.py, `rowgetter`). Its fallback is that loop
(`RowBuffer(..., generated=False)`), which writes the same bytes
(tests/test_simulate_recording.py holds the two equal).
"""
from __future__ import annotations

import struct

import numpy as np


class RowBuffer:
    """Record rows, written per tick into a block of BLOCK rows and handed to `sink`
    (`write(name, start_row, values)`) a block at a time. columns: the
    ftcbed.flight.record.Column declarations (a column whose `get` is None is NaN, filled
    after the flight). generated: read the row through the generated function (True) or
    the getters' loop (False, the fallback: the same bytes)."""

    BLOCK = 1024

    def __init__(self, columns, sink, *, generated: bool = True):
        self.sink = sink
        self.columns = [c for c in columns if c.get is not None]
        self.order = [c.name for c in columns]
        self.nan = {c.name: np.full(c.width, np.nan) for c in columns if c.get is None}
        self.slots: dict[str, tuple[int, int]] = {}   # column -> [lo, hi) in a block row
        lo = 0
        for c in self.columns:
            if c.path is not None and not all(p.isidentifier() for p in c.path.split(".")):
                raise ValueError(f"column {c.name}: path {c.path!r} is not an attribute path")
            self.slots[c.name] = (lo, lo + c.width)
            lo += c.width
        self.row_bytes = 8 * lo
        self.block = np.full((self.BLOCK, lo), np.nan)
        pack = struct.Struct(f"@{lo}d").pack_into
        self.source = _row_source(self.columns)
        if generated:
            env = {"pack": pack, **{f"get_{i}": c.get for i, c in enumerate(self.columns)
                                    if c.path is None}}
            exec(self.source, env)   # noqa: S102 (generated from the declarations above only)
            self._put_row = env["put_row"]
        else:
            self._put_row = _getters_row(self.columns, pack)
        self.start = 0  # row of a that block[0] will go to

    def put(self, k: int, tick) -> None:
        i = k - self.start
        if i == self.BLOCK:
            self.flush(k)
            i = 0
        try:
            self._put_row(self.block, i * self.row_bytes, tick)
        except (struct.error, TypeError):
            raise ValueError(self._bad_value(tick)) from None

    def _bad_value(self, tick) -> str:
        """Which column of this tick is not `width` floats (the packing refused the row)."""
        for c in self.columns:
            v = c.get(tick)
            try:
                vals = (v,) if c.width == 1 else tuple(v)
                ok = len(vals) == c.width and all(isinstance(float(x), float) for x in vals)
            except (TypeError, ValueError):
                ok = False
            if not ok:
                return (f"record column {c.name}: expected {c.width} float"
                        f"{'s' if c.width > 1 else ''}, got {v!r}")
        return "a record row could not be written"

    def put_columns(self, ticks, n_rows: int) -> None:
        """Rows 0..n_rows-1 at once from `ticks`, a tick whose attributes hold every row
        (an array of n_rows values, (n_rows, w) for a vector, or one value for all rows):
        a column declared as a path (or a function declared `whole`) is read from it as
        a whole (the same floats as read row by row), another function is called on each
        row (`_Row`). For a flight flown elsewhere (ftcbed.flight.batch)."""
        write = self.sink.write
        for c in self.columns:
            if c.path is not None or c.whole:
                v = np.asarray(c.get(ticks), dtype=np.float64)
            else:
                v = np.array([c.get(_Row(ticks, i)) for i in range(n_rows)], dtype=np.float64)
            shape = (n_rows,) if c.width == 1 else (n_rows, c.width)
            write(c.name, 0, np.broadcast_to(v, shape))
        self.start = n_rows

    def flush(self, n_rows: int) -> None:
        """Hand the block's rows start..n_rows-1 to the sink, column by column."""
        s, n = self.start, n_rows - self.start
        if n > 0:
            write, b = self.sink.write, self.block
            for name, (lo, hi) in self.slots.items():
                write(name, s, b[:n, lo] if hi - lo == 1 else b[:n, lo:hi])
        self.start = n_rows

    def row(self, k: int) -> dict:
        """Row k (just put) as a dict column -> value, as the sinks get it."""
        r = self.block[k - self.start]
        out = {}
        for name in self.order:
            sl = self.slots.get(name)
            if sl is None:
                v = self.nan[name]
                out[name] = v[0] if v.size == 1 else v.copy()
            else:
                lo, hi = sl
                out[name] = r[lo] if hi - lo == 1 else r[lo:hi].copy()
        return out


class _Row:
    """Row i of a tick whose attributes hold every row (RowBuffer.put_columns): an
    attribute that is an array gives its row (a tuple for a vector), an object its row
    (another _Row), anything else itself."""

    __slots__ = ("_of", "_i")

    def __init__(self, of, i: int):
        self._of, self._i = of, i

    def __getattr__(self, name):
        v = getattr(self._of, name)
        if isinstance(v, np.ndarray):
            return v[self._i] if v.ndim == 1 else tuple(v[self._i])
        if v is None or isinstance(v, (float, int, str, tuple, dict, frozenset)):
            return v
        return _Row(v, self._i)


def _row_source(columns) -> str:
    """The source of put_row(block, offset, k): each tick attribute a path starts with read
    once into a local, then one pack of every column's value(s), in declaration order."""
    heads: dict[str, str] = {}                   # tick attribute -> local name
    args = []
    for i, c in enumerate(columns):
        if c.path is not None:
            parts = c.path.split(".")
            expr = (f"{heads.setdefault(parts[0], 'k_' + parts[0])}."
                    f"{'.'.join(parts[1:])}") if len(parts) > 1 else f"k.{parts[0]}"
        else:
            expr = f"get_{i}(k)"
        args.append(expr if c.width == 1 else "*" + expr)
    return ("def put_row(block, offset, k):\n"
            + "".join(f"    {v} = k.{h}\n" for h, v in heads.items())
            + f"    pack(block, offset, {', '.join(args)})\n")


def _getters_row(columns, pack):
    """put_row(block, offset, k) calling each column's getter in turn (the fallback)."""
    getters = [(c.get, c.width == 1) for c in columns]

    def put_row(block, offset, k):
        vals = []
        for get, scalar in getters:
            if scalar:
                vals.append(get(k))
            else:
                vals.extend(get(k))
        pack(block, offset, *vals)
    return put_row
