"""Headless Chromium (Debian's `chromium` package) for the benchmark page: its DOM after
the scripts ran, its console messages, a screenshot. No network, a fresh profile per
call. `find_chromium()` is None where no Chromium is installed (callers say so)."""
from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         "--disable-extensions", "--disable-dev-shm-usage", "--hide-scrollbars")
CONSOLE = re.compile(r"CONSOLE[:(]|Uncaught", re.I)
TIMEOUT_S = 120.0


def find_chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        p = shutil.which(name)
        if p:
            return p
    return None


def _run(html_path: Path, extra: tuple[str, ...]) -> subprocess.CompletedProcess:
    exe = find_chromium()
    if exe is None:
        raise FileNotFoundError("no Chromium found (Debian: apt-get install chromium)")
    with tempfile.TemporaryDirectory(prefix="ftcbed-chromium-") as profile:
        cmd = [exe, *FLAGS, f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0",
               *extra, Path(html_path).resolve().as_uri()]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S)


def dump_dom(html_path: Path) -> tuple[str, list[str]]:
    """(the page's DOM after its scripts ran, the console lines Chromium logged)."""
    r = _run(html_path, ("--dump-dom", "--virtual-time-budget=5000"))
    if r.returncode != 0 or not r.stdout.strip():
        raise RuntimeError(f"chromium --dump-dom failed ({r.returncode}): {r.stderr[-500:]}")
    return r.stdout, [ln for ln in r.stderr.splitlines() if CONSOLE.search(ln)]


def screenshot(html_path: Path, png_path: Path, width_px: int = 1280,
               height_px: int = 2400) -> Path:
    """A PNG of the page's first width x height pixels."""
    png_path = Path(png_path).resolve()
    png_path.parent.mkdir(parents=True, exist_ok=True)
    r = _run(html_path, (f"--screenshot={png_path}", f"--window-size={width_px},{height_px}",
                         "--virtual-time-budget=5000"))
    if not png_path.exists():
        raise RuntimeError(f"chromium --screenshot failed ({r.returncode}): {r.stderr[-500:]}")
    return png_path
