"""What ties a result to code and data: recorded in every run's meta (`provenance`) and
keying the campaign run store (`code_version`, `aircraft_sha256`; ftcbed.campaign.store).
One function each: the git commit, the aircraft files' hash, the sources' hash."""
from __future__ import annotations

import functools
import hashlib
import platform
import subprocess
import sys
from pathlib import Path

from ftcbed.resources import aircraft_dir

REPO_ROOT = Path(__file__).resolve().parent.parent     # the checkout, when ftcbed runs from one
PACKAGES = ("jsbsim", "numpy", "numba", "scipy", "matplotlib", "pymavlink", "pyyaml", "ftcbed")


def provenance(aircraft: str = "aerosonde") -> dict:
    """Package versions, Python, the git commit of the working tree (when it is a git
    checkout; '+dirty' if it has changes) and the sha256 of the aircraft XML files.
    Computed once per process (a copy is returned); "kernels" says whether ftcbed.fdm.jit
    compiled the kernels this process loaded (ftcbed.fdm.jit.backend())."""
    out = dict(_provenance(str(aircraft)))
    jit = sys.modules.get("ftcbed.fdm.jit")   # imported only by a run whose kernels compile
    out["kernels"] = (jit.chosen() if jit is not None else None) or "none loaded"
    return out


@functools.lru_cache(maxsize=None)
def _provenance(aircraft: str) -> dict:
    import importlib.metadata as md  # lazy: start-up budget: `ftcbed validate` imports this module (through the scenario schema), not this import
    out = {"python": platform.python_version()}
    for pkg in PACKAGES:
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    commit = git_commit()
    if commit:
        out["git_commit"] = commit
    out["aircraft_xml_sha256"] = aircraft_sha256()
    return out


@functools.lru_cache(maxsize=1)
def git_commit() -> str | None:
    """HEAD of the checkout ftcbed runs from ('+dirty' with uncommitted changes), None
    outside a git checkout."""
    if not (REPO_ROOT / "pyproject.toml").is_file() or not (REPO_ROOT / "fdm").is_dir():
        return None     # an installed wheel (site-packages): no checkout of ftcbed's own
    try:
        rev = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "HEAD"],
                             capture_output=True, text=True, timeout=5)
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(["git", "-C", str(REPO_ROOT), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=5).stdout.strip()
        return rev.stdout.strip() + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return None


@functools.lru_cache(maxsize=1)
def aircraft_sha256() -> str:
    """sha256 over ftcbed's aircraft files (aircraft/**/*.xml, sorted): each file's path
    relative to the JSBSim root ('aircraft/aerosonde/aerosonde.xml') and its bytes, each
    followed by a NUL byte."""
    h = hashlib.sha256()
    root = aircraft_dir()
    for f in sorted(root.rglob("*.xml")):
        h.update(("aircraft/" + f.relative_to(root).as_posix()).encode() + b"\0")
        h.update(f.read_bytes() + b"\0")
    return h.hexdigest()


def package_roots() -> dict[str, Path]:
    """The folder of each top package of the ftcbed namespace (a checkout maps fdm/ and
    controller/ in; a wheel nests them)."""
    import importlib  # lazy: start-up budget: `ftcbed validate` imports this module, not this import
    return {top: Path(importlib.import_module(top).__path__[0])
            for top in ("ftcbed", "ftcbed.fdm", "ftcbed.controller")}


def sources_sha256(roots: dict[str, Path]) -> str:
    """sha256 over (dotted module name, bytes) of every .py file under `roots` (package name
    -> folder), sorted by name; a module reachable from two roots counts once."""
    found: dict[str, Path] = {}
    for top, root in roots.items():
        for f in Path(root).rglob("*.py"):
            rel = f.relative_to(root).with_suffix("").parts
            found.setdefault(".".join((top, *rel)).removesuffix(".__init__"), f)
    h = hashlib.sha256()
    for name, f in sorted(found.items()):
        h.update(name.encode() + b"\0")
        h.update(f.read_bytes() + b"\0")
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def code_version() -> dict:
    """{'ftcbed': the package version, 'sources_sha256': sources_sha256(package_roots())}:
    what decides a flight, in the campaign run store's key."""
    import importlib.metadata as md  # lazy: start-up budget: `ftcbed validate` imports this module (through the scenario schema), not this import
    try:
        ver = md.version("ftcbed")
    except md.PackageNotFoundError:
        ver = "not installed"
    return {"ftcbed": ver, "sources_sha256": sources_sha256(package_roots())}
