"""The output side touches nothing of the user's (issue 23): never writes through or
replaces a non-regular file (a device, a FIFO), a name over the system's limit is one line
(exit 3 for an output, 2 for an input), `plot` and `compare` write as a unit (a full disk
leaves no partial figure and no empty new folder)."""
from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

import pytest

from ftcbed.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
MINI = ROOT / "tests" / "data" / "mini.yaml"
LONG = "x" * 300                       # a file name over every common system's 255 bytes


def _run(*args) -> int:
    return main([str(a) for a in args])


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("r") / "run"
    assert _run("run", MINI, "--out", out, "--no-figures") == 0
    return out


def _one_error(capsys) -> str:
    err = [e for e in capsys.readouterr().err.splitlines() if e.strip()]
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize("force", [[], ["--force"]])
def test_export_never_replaces_a_device_or_a_fifo(run_folder, tmp_path, capsys, force):
    """Never the system's own /dev/null: a broken ftcbed would replace it. A FIFO, and as
    root a character device of its own (the null device's numbers) in tmp_path."""
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    targets = [(fifo, "a FIFO")]
    if os.geteuid() == 0:
        dev = tmp_path / "null"
        os.mknod(dev, stat.S_IFCHR | 0o666, os.makedev(1, 3))
        targets.append((dev, "a device"))
    for target, kind in targets:
        before = os.lstat(target)
        assert _run("export", run_folder / "record.npz", "--tlog", target, *force) == 2
        assert f"is {kind}, not a regular file" in _one_error(capsys)
        after = os.lstat(target)
        assert stat.S_IFMT(after.st_mode) == stat.S_IFMT(before.st_mode)
        assert after.st_ino == before.st_ino
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(t.name for t, _ in targets)


def test_export_replaces_a_symlink_not_what_it_points_to(run_folder, tmp_path, capsys):
    target = tmp_path / "mine.txt"
    target.write_text("mine\n")
    link = tmp_path / "t.tlog"
    link.symlink_to(target)
    assert _run("export", run_folder / "record.npz", "--tlog", link, "--force") == 0
    assert target.read_text() == "mine\n" and not link.is_symlink() and link.stat().st_size > 0


@pytest.mark.parametrize("cmd", ["run", "export", "plot", "compare"])
def test_a_name_over_the_limit_is_one_line(run_folder, tmp_path, capsys, cmd):
    long_out = tmp_path / LONG
    args = {"run": ("run", MINI, "--out", long_out, "--no-figures"),
            "export": ("export", run_folder / "record.npz", "--tlog", long_out),
            "plot": ("plot", run_folder, "--out", long_out),
            "compare": ("compare", MINI, "--plants", "ideal", "--controllers", "proposed,pid",
                        "--out", long_out, "--no-figures")}[cmd]
    assert _run(*args) == 3
    assert "File name too long" in _one_error(capsys)
    assert list(tmp_path.iterdir()) == []
    # the same as an input path: exit 2
    if cmd in ("run", "export", "plot"):
        inp = {"run": ("run", tmp_path / (LONG + ".yaml")),
               "export": ("export", tmp_path / (LONG + ".npz"), "--tlog", tmp_path / "t.tlog"),
               "plot": ("plot", tmp_path / LONG)}[cmd]
        assert _run(*inp) == 2
        assert "File name too long" in _one_error(capsys)


def _full_after(n: int):
    """A save_figure that writes n figures, then finds the disk full."""
    import ftcbed.outputs.figures as figs
    real = figs.save_figure
    count = [0]

    def save(fig, path, *a, **k):
        count[0] += 1
        if count[0] > n:
            Path(path).write_bytes(b"\x89PNG partial")
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fig, path, *a, **k)
    return save


def test_plot_on_a_full_disk_leaves_no_partial_figure(run_folder, tmp_path, capsys,
                                                      monkeypatch):
    import shutil
    import ftcbed.outputs.figures as figs
    folder = tmp_path / "run"
    shutil.copytree(run_folder, folder)
    before = sorted(p.name for p in folder.iterdir())
    monkeypatch.setattr(figs, "save_figure", _full_after(2))
    assert _run("plot", folder) == 3
    assert "No space left on device" in _one_error(capsys)
    assert sorted(p.name for p in folder.iterdir()) == before


def test_compare_that_fails_to_write_leaves_no_new_folder(tmp_path, capsys, monkeypatch):
    import ftcbed.outputs.figures as figs
    monkeypatch.setattr(figs, "save_figure", _full_after(3))
    out = tmp_path / "cmp"
    assert _run("compare", MINI, "--plants", "ideal", "--controllers", "proposed,pid",
                "--out", out) == 3
    assert "No space left on device" in _one_error(capsys)
    assert list(tmp_path.iterdir()) == []
    # over an earlier comparison: that one is left as it was
    monkeypatch.undo()
    assert _run("compare", MINI, "--plants", "ideal", "--controllers", "proposed,pid",
                "--out", out, "--no-figures") == 0
    capsys.readouterr()
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    monkeypatch.setattr(figs, "save_figure", _full_after(3))
    assert _run("compare", MINI, "--plants", "ideal", "--controllers", "proposed,pid",
                "--out", out) == 3
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before and sorted(p.name for p in tmp_path.iterdir()) == ["cmp"]
