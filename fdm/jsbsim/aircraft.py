"""Aircraft from anywhere: resolve `plant.aircraft` and wrap a foreign JSBSim aircraft.

`plant.aircraft` is a name in the project's `aircraft/` folder (e.g. `aerosonde`), a name
of JSBSim's bundled aircraft (e.g. `c172x`), or a path to a user's aircraft folder
(anything with a `/`, or starting with `.` or `~`).

A *native* aircraft (the project's Aerosonde) includes `aircraft/systems/ftcbed_fcs.xml`
itself and is loaded as it is. Any other aircraft is *wrapped*, never edited: its files are
copied into a cache folder keyed by their sha256 and the copy of the main file gets ftcbed's
generated system (`ftcbed_wrap.xml`, ftcbed.fdm.jsbsim.fcs) and the lateral hold ahead of
its own systems. The wrapper sits between ftcbed's commands and the aircraft's own command
inputs, through the inverse of the aircraft's static elevator map, measured through JSBSim
itself on the copy: the radian command ftcbed sends is the surface it gets in the steady
state; a fly-by-wire pitch channel (no static map) is driven at its pilot input instead
(measure_pilot_map), its elevator faults applied to the surface itself; the one integrator
of such a channel that moves the surface gets a preset (integrator_presets: the trim sets
the state the FBW computes with), and an actuator's zero <lag> is dropped (drop_zero_lags).
The search order, the chains and how the map is measured: docs/aircraft.md ("How
fdm/jsbsim/aircraft.py works"; the f22 in "Survey").
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.util
import json
import math
import os
import re
import shutil
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from ftcbed.fdm.cache_home import cache_home
from ftcbed.fdm.jsbsim.fcs import (FBW_PRESET, NORM_SURFACE_RAD_PER_UNIT, WRAPPED_SURFACES,
                                   elevator_value_note,
                                   integrator_preset, integrator_preset_declarations,
                                   norm_surface_channel, surface_fault_channel, wrapper_fcs_xml)
from ftcbed.fdm.units import FT_M
from ftcbed.resources import jsbsim_root

# Light at import (the scenario schema uses locate / is_native / the native ranges without
# JSBSim): jsbsim and ftcbed.fdm.jsbsim.airframe are imported where a model is loaded.
AIRCRAFT_ROOT: Path = jsbsim_root()     # = ftcbed.fdm.jsbsim.airframe.AIRCRAFT_ROOT
PROJECT_AIRCRAFT_DIR: Path = AIRCRAFT_ROOT / "aircraft"


def _bundled_root() -> Path:
    """jsbsim.get_default_root_dir() (the installed package folder), found without importing
    jsbsim."""
    spec = importlib.util.find_spec("jsbsim")
    if spec is None or not spec.submodule_search_locations:
        return Path("/nonexistent-jsbsim")
    return Path(list(spec.submodule_search_locations)[0])


BUNDLED_ROOT: Path = _bundled_root()
WRAPPER_SYSTEM = "ftcbed_wrap"
WRAPPER_VERSION = 16         # part of the cache key: bump when the generated XML (fdm/jsbsim/fcs.py) or the cache's ftcbed-wrapper.json changes
# ftcbed's lateral hold (one copy of the law for every aircraft), copied next to the wrapper
LATERAL_SYSTEM = "ftcbed_lateral"
LATERAL_XML: Path = PROJECT_AIRCRAFT_DIR / "systems" / f"{LATERAL_SYSTEM}.xml"
_MAP_SETTLE_RUNS = 200       # FCS runs per map point at most until the surface is steady
_GRID_N = 200                # elevator map: 2 * _GRID_N + 1 points over [-1, 1]


class AircraftError(ValueError):
    """An aircraft cannot be resolved, wrapped or flown (one line, names the fix)."""


@dataclass(frozen=True)
class ElevatorMap:
    """A static surface map (measured): the aircraft's elevator fcs/elevator-cmd-norm ->
    fcs/elevator-pos-rad, or a lateral command's (measure_lateral_maps), as strictly
    increasing (rad, norm) pairs, and the travel it allows."""

    rad: tuple[float, ...]
    norm: tuple[float, ...]
    sign: int                # +1: a positive norm gives a positive (trailing edge down) surface
    # True: the elevator's pitch channel is a fly-by-wire system (no static map): the map is
    # the pilot input's (measure_pilot_map) and the faults act on the surface itself
    pilot: bool = False

    @property
    def min_rad(self) -> float:
        return self.rad[0]

    @property
    def max_rad(self) -> float:
        return self.rad[-1]

    def to_norm(self, rad: float) -> float:
        """Inverse map (linear interpolation, clamped at the travel ends like JSBSim's table)."""
        r, n = self.rad, self.norm
        if rad <= r[0]:
            return n[0]
        if rad >= r[-1]:
            return n[-1]
        lo, hi = 0, len(r) - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if r[mid] <= rad:
                lo = mid
            else:
                hi = mid
        return n[lo] + (n[hi] - n[lo]) * (rad - r[lo]) / (r[hi] - r[lo])


@dataclass(frozen=True)
class Aircraft:
    """A resolved aircraft: where JSBSim loads it from and what ftcbed knows about it."""

    spec: str                 # as the scenario gave it
    name: str                 # JSBSim model name (the XML's file name)
    origin: str               # "project" | "bundled" | "path"
    source_dir: Path          # the aircraft's own folder (never written)
    native: bool              # includes ftcbed_fcs itself (the Aerosonde)
    sha256: str               # of the files JSBSim reads (source XMLs, engines, systems)
    root: Path                # JSBSim root directory to load from
    n_engines: int = 1
    elevator: ElevatorMap | None = None   # wrapped aircraft only
    alpha_max_rad: float | None = None    # <alphalimits><max> of the aerodynamics, if any
    ranges: "Ranges | None" = None        # envelope defaults (wrapped: stored in the cache)
    # properties the aircraft reads that only FlightGear sets, created at 0 by the wrapper
    neutral_properties: tuple[str, ...] = ()
    # wrapped: the surfaces ftcbed faults after the aircraft's own FCS, (target, position
    # property, min_rad, max_rad) as measured (ftcbed.fdm.jsbsim.fcs.surface_fault_channel)
    surfaces: tuple[tuple[str, str, float, float], ...] = ()
    # wrapped: the static maps of the lateral commands, ("aileron" | "rudder", SurfaceMap)
    # (measure_lateral_maps); a law's radian command goes through their inverse
    lateral_maps: tuple[tuple[str, "ElevatorMap"], ...] = ()
    # wrapped: the aircraft's own elevator servo (ElevatorServo, measured from a JSBSim step)
    elevator_servo: "ElevatorServo | None" = None
    # wrapped: why its engines make no usable thrust (flown as a glider), None when they do
    unpowered: str | None = None
    # wrapped, a fly-by-wire pitch integrator preset: the lateral commands ("aileron",
    # "rudder") whose surface an integrator of its FCS moves (a rate-command channel: its
    # own integral holds the attitude with the command at 0)
    fbw_lateral: tuple[str, ...] = ()
    # "rad": the elevator columns are the surface angle; "norm": the aircraft declares no
    # angle, only a normalised position, flown as NORM_SURFACE_RAD_PER_UNIT rad per unit
    # (ftcbed.fdm.jsbsim.fcs.norm_surface_channel; elevator_unit_note)
    elevator_unit: str = "rad"

    @property
    def wrapped(self) -> bool:
        return not self.native

    def new_fdm(self, dt_s: float | None = None):
        """A silenced FGFDMExec with this aircraft loaded (dt set before load_model)."""
        from ftcbed.fdm.jsbsim.fgfdm import c_stdout_silenced, new_exec  # lazy: jsbsim (start-up budget)
        if self.native:
            return new_exec(AIRCRAFT_ROOT, "aircraft", "aircraft/engine", "aircraft/systems",
                         self.name, dt_s)
        base = f"aircraft/{self.name}"
        with c_stdout_silenced():       # a foreign file's load-time warnings are not ours
            fdm = new_exec(self.root, "aircraft", f"{base}/Engines", f"{base}/Systems", self.name,
                        dt_s)
        fdm.disable_output()      # the aircraft's own <output> files: not ours to write
        return fdm


# ------------------------------------------------------------------ resolution

def _is_path(spec: str) -> bool:
    return "/" in spec or "\\" in spec or spec.startswith((".", "~"))


def _model_xml(folder: Path) -> Path:
    own = folder / f"{folder.name}.xml"
    if own.is_file():
        return own
    cands = []
    for f in sorted(folder.glob("*.xml")):
        try:
            head = f.read_text(errors="replace")[:4000]
        except OSError:
            continue
        if "<fdm_config" in head:
            cands.append(f)
    if len(cands) == 1:
        return cands[0]
    if not cands:
        raise AircraftError(f"aircraft {str(folder)!r}: no JSBSim aircraft file in it "
                            f"({folder.name}.xml or one XML with <fdm_config>)")
    raise AircraftError(f"aircraft {str(folder)!r}: several <fdm_config> files "
                        f"({', '.join(c.name for c in cands)}) and none named {folder.name}.xml")


#: bundled models that are not fixed-wing aeroplanes (JSBSim 1.3.3): what each one is; the
#: one table `ftcbed aircraft list` and the survey (ftcbed.campaign.aircraft_survey) leave out
EXCLUDED = {
    "ZLT-NT": "airship", "Submarine_Scout": "airship", "ah1s": "rotorcraft",
    "F450": "multirotor", "Shuttle": "spacecraft (orbiter)", "J246": "launch vehicle",
    "ball": "test object (sphere)", "ballx": "test object (sphere)", "blank": "empty template",
    "mk82": "bomb", "weather-balloon": "balloon", "paraglider": "powered paraglider",
    "Pterosaur": "animal (a flapping-wing pterosaur: its only thrust is its wings' flapping)",
}


def project_names() -> list[str]:
    d = PROJECT_AIRCRAFT_DIR
    return sorted(p.name for p in d.iterdir() if (p / f"{p.name}.xml").is_file()) \
        if d.is_dir() else []


def bundled_names() -> list[str]:
    d = BUNDLED_ROOT / "aircraft"
    return sorted(p.name for p in d.iterdir() if (p / f"{p.name}.xml").is_file()) \
        if d.is_dir() else []


def locate(spec: str) -> tuple[str, Path, Path]:
    """(origin, folder, model xml) of an aircraft spec, cheaply (no JSBSim): AircraftError
    with one line if there is none."""
    spec = str(spec).strip()
    if not spec:
        raise AircraftError("aircraft: empty name")
    if _is_path(spec):
        try:
            folder = Path(os.path.expanduser(spec)).resolve(strict=True)
        except RuntimeError:           # Python 3.11: "Symlink loop from ..."
            raise AircraftError(f"aircraft {spec!r}: a symbolic-link loop") from None
        except OSError as exc:
            if exc.errno == 40:        # ELOOP
                raise AircraftError(f"aircraft {spec!r}: a symbolic-link loop") from None
            raise AircraftError(f"aircraft {spec!r}: no such folder") from None
        if not folder.is_dir():
            raise AircraftError(f"aircraft {spec!r}: no such folder")
        return "path", folder, _model_xml(folder)
    for origin, base in (("project", PROJECT_AIRCRAFT_DIR), ("bundled", BUNDLED_ROOT / "aircraft")):
        xml = base / spec / f"{spec}.xml"
        if xml.is_file():
            return origin, base / spec, xml
    raise AircraftError(
        f"aircraft {spec!r}: not in the project's aircraft/ ({', '.join(project_names()) or 'none'}) "
        f"nor among JSBSim's bundled aircraft ('ftcbed aircraft list'); a folder needs a path "
        f"(e.g. ./{spec})")


def is_native(xml: Path) -> bool:
    text = _strip_comments(xml.read_text(errors="replace"))
    return re.search(r'<system\s+file\s*=\s*"ftcbed_fcs(\.xml)?"', text) is not None


def _strip_comments(text: str) -> str:
    return re.sub(r"<!--.*?-->", lambda m: " " * len(m.group(0)), text, flags=re.S)


def _search_dirs(folder: Path, kind: str) -> list[Path]:
    """Where JSBSim (and we) look for an engine/thruster ('engine') or system file."""
    sub = "Engines" if kind == "engine" else "Systems"
    rootdir = "engine" if kind == "engine" else "systems"
    dirs = [folder, folder / sub]
    if folder.parent.name == "aircraft":                  # a JSBSim root layout
        dirs.append(folder.parent.parent / rootdir)
    dirs.append(BUNDLED_ROOT / rootdir)
    seen, out = set(), []
    for d in dirs:
        if d not in seen:
            seen.add(d)
            out.append(d)
    return out


def _find(name: str, dirs: list[Path]) -> Path | None:
    fname = name if name.endswith(".xml") else name + ".xml"
    for d in dirs:
        p = d / fname
        if p.is_file():
            return p
    return None


def _referenced(xml: Path) -> list[tuple[str, str]]:
    """(element, file) of every file attribute in the main XML (comments ignored)."""
    text = _strip_comments(xml.read_text(errors="replace"))
    return re.findall(r'<(\w+)\b[^>]*?\bfile\s*=\s*"([^"]+)"', text)


def _collect(folder: Path, xml: Path) -> dict[str, Path]:
    """Files to copy: relative path in the copy -> source file. AircraftError when an
    engine, thruster or system file named by the aircraft cannot be found."""
    check_xml(xml)
    files: dict[str, Path] = {}
    for f in sorted(folder.rglob("*.xml")):
        if f.is_file():
            files[f.relative_to(folder).as_posix()] = f
    for elem, name in _referenced(xml):
        if elem in ("engine", "thruster"):
            kind, sub = "engine", "Engines"
        elif elem == "system":
            kind, sub = "system", "Systems"
        else:            # other file= attributes are relative to the aircraft folder
            for cand in (folder / name, folder / f"{name}.xml"):
                if cand.is_file():
                    check_xml(cand)
                    break
            continue
        if name.removesuffix(".xml") in (WRAPPER_SYSTEM, LATERAL_SYSTEM, NEUTRAL_SYSTEM,
                                         THROTTLE_SYSTEM):
            continue
        dirs = _search_dirs(folder, kind)
        found = _find(name, dirs)
        if found is None:
            raise AircraftError(
                f"aircraft {folder.name!r}: {elem} file {name!r} not found (looked in "
                f"{', '.join(str(d) for d in dirs)})")
        check_xml(found)
        try:
            rel = found.relative_to(folder).as_posix()
        except ValueError:
            rel = f"{sub}/{found.name}"
        files.setdefault(rel, found)
    return files


def _sha256(files: dict[str, Path]) -> str:
    h = hashlib.sha256(f"ftcbed-wrapper-v{WRAPPER_VERSION}".encode())
    h.update(LATERAL_XML.read_bytes())      # the lateral hold copied into every wrapper
    for rel in sorted(files):
        h.update(rel.encode())
        h.update(b"\0")
        h.update(files[rel].read_bytes())
    return h.hexdigest()


#: the code that writes and measures a wrapper: its source is part of the cache folder's name
# trim.py: the wrapper measures whether the engines make usable thrust with it
WRAPPER_SOURCES = (Path(__file__), Path(__file__).with_name("fcs.py"),
                   Path(__file__).with_name("trim.py"))


def generator_sha256(sources=WRAPPER_SOURCES) -> str:
    """sha256 of the wrapper generator's source files (WRAPPER_SOURCES): a wrapped
    aircraft's cache folder is named with it, so an edit of the generator (without a
    WRAPPER_VERSION bump) builds the wrapper again rather than flying a stale one."""
    h = hashlib.sha256()
    for path in sources:
        h.update(path.name.encode())
        h.update(b"\0")
        h.update(path.read_bytes())
    return h.hexdigest()


def cache_dir() -> Path:
    return cache_home() / "aircraft"


def engine_count(spec: str) -> int:
    """The number of engines in the model file of `plant.aircraft` value `spec` (0 for a
    glider): what `resolve_aircraft(spec).n_engines` holds, read without wrapping the model."""
    return _count_engines(locate(spec)[2])


def _count_engines(xml: Path) -> int:
    text = _strip_comments(xml.read_text(errors="replace"))
    return len(re.findall(r"<engine\b", text))


def _alpha_max(xml: Path) -> float | None:
    text = _strip_comments(xml.read_text(errors="replace"))
    m = re.search(r"<alphalimits\b([^>]*)>(.*?)</alphalimits>", text, flags=re.S)
    if not m:
        return None
    mx = re.search(r"<max>\s*([-+0-9.eE]+)\s*</max>", m.group(2))
    if not mx:
        return None
    v = float(mx.group(1))
    return math.radians(v) if 'unit="DEG"' in m.group(1) else v


@functools.lru_cache(maxsize=None)
def resolve_aircraft(spec: str) -> Aircraft:
    """The aircraft of a `plant.aircraft` value; a foreign one is wrapped (cached)."""
    origin, folder, xml = locate(spec)
    if origin == "project" and is_native(xml):
        files = {p.relative_to(PROJECT_AIRCRAFT_DIR).as_posix(): p
                 for p in sorted(PROJECT_AIRCRAFT_DIR.rglob("*.xml"))}
        return Aircraft(spec=spec, name=xml.stem, origin=origin, source_dir=folder, native=True,
                        sha256=_sha256(files), root=AIRCRAFT_ROOT,
                        n_engines=_count_engines(xml), alpha_max_rad=_alpha_max(xml))
    files = _collect(folder, xml)
    digest = _sha256(files)
    name = xml.stem
    n_eng = _count_engines(xml)
    target = cache_dir() / f"{name}-{digest[:16]}-{generator_sha256()[:8]}"
    meta_file = target / "ftcbed-wrapper.json"
    if meta_file.is_file():
        try:
            meta = json.loads(meta_file.read_text())
            emap = ElevatorMap(tuple(meta["elevator_rad"]), tuple(meta["elevator_norm"]),
                               int(meta["elevator_sign"]), bool(meta.get("elevator_pilot", False)))
            return Aircraft(spec=spec, name=name, origin=origin, source_dir=folder, native=False,
                            sha256=digest, root=target, n_engines=n_eng, elevator=emap,
                            alpha_max_rad=_alpha_max(xml), ranges=Ranges(**meta["ranges"]),
                            neutral_properties=tuple(p for p in meta["neutral_properties"]
                                                     if p != "fcs/throttle-cmd-norm"),
                            surfaces=tuple(tuple(x) for x in meta["surfaces"]),
                            lateral_maps=tuple(
                                (k, ElevatorMap(tuple(r), tuple(n), int(sg)))
                                for k, r, n, sg in meta["lateral_maps"]),
                            elevator_servo=ElevatorServo.from_json(meta["elevator_servo"]),
                            unpowered=meta["unpowered"],
                            fbw_lateral=tuple(meta["fbw_lateral"]),
                            elevator_unit="norm" if meta["elevator_from_norm"] else "rad")
        except (ValueError, KeyError, TypeError, OSError):
            pass          # a damaged cache entry is rebuilt below
    try:
        emap, ranges, neutral, surfaces, lat_maps, servo, unpowered, fbw_lat, from_norm = \
            _build_wrapper(name, folder, xml, files, digest, target, n_eng)
    except AircraftError:
        raise
    except RuntimeError as exc:       # JSBSim refused the model (jsbsim.BaseError and kin)
        raise AircraftError(f"aircraft {name!r}: JSBSim: {' '.join(str(exc).split())}") from None
    return Aircraft(spec=spec, name=name, origin=origin, source_dir=folder, native=False,
                    sha256=digest, root=target, n_engines=n_eng, elevator=emap,
                    alpha_max_rad=_alpha_max(xml), ranges=ranges, neutral_properties=neutral,
                    surfaces=surfaces, lateral_maps=lat_maps, elevator_servo=servo,
                    unpowered=unpowered, fbw_lateral=fbw_lat,
                    elevator_unit="norm" if from_norm else "rad")


def _insert_system(text: str, systems: tuple[str, ...] = (WRAPPER_SYSTEM, LATERAL_SYSTEM)
                   ) -> str:
    """The main XML with `<system file="ftcbed_wrap"/>` and `<system file="ftcbed_lateral"/>`
    (in that order: the wrapper passes on the hold's command of the previous run()), or the
    `systems` given, ahead of the first system, autopilot or flight_control element (JSBSim
    runs FCS channels in load order)."""
    clean = _strip_comments(text)
    m = re.search(r"<(system|autopilot|flight_control)\b", clean)
    line = "".join(f'<system file="{n}"/> <!-- added by ftcbed (fdm/jsbsim/aircraft.py) -->\n  '
                   for n in systems)
    if m:
        return text[:m.start()] + line + text[m.start():]
    end = clean.rfind("</fdm_config>")
    if end < 0:
        raise AircraftError("the aircraft file has no </fdm_config>")
    return text[:end] + "  " + line + text[end:]


def _insert_fcs_channel(text: str, channel: str) -> str:
    """The main XML with ftcbed's surface-fault declarations and channel as the last part of
    its <flight_control> (after every channel of the aircraft's own; a new <flight_control>
    when it has none)."""
    clean = _strip_comments(text)
    end = clean.rfind("</flight_control>")
    if end >= 0:
        return text[:end] + channel + "  " + text[end:]
    end = clean.rfind("</fdm_config>")
    if end < 0:
        raise AircraftError("the aircraft file has no </fdm_config>")
    return text[:end] + '  <flight_control name="ftcbed">\n' + channel + \
        "  </flight_control>\n" + text[end:]


_INTEGRATOR = re.compile(r'<integrator\b[^>]*\bname\s*=\s*"([^"]+)"[^>]*>(.*?)</integrator>', re.S)
_FCS_OPEN = re.compile(r"<(flight_control|autopilot|system)\b[^>]*>")
_NUMBER = r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*"


_ZERO_LAG = re.compile(r"<lag>\s*[-+]?(?:0+\.?0*|\.0+)(?:[eE][-+]?\d+)?\s*</lag>")


def drop_zero_lags(text: str) -> tuple[str, int]:
    """The main XML without its actuators' `<lag>` elements that are the number 0, and how
    many: JSBSim (1.3.3) runs such a lag as a Tustin filter with C1 = 0, whose output never
    leaves its first value outside trim mode (the f22's elevator, ailerons and rudder
    frozen in flight at the trim's surfaces); a lag of 0 means no lag, as without the
    element. Comments are left as they are."""
    clean = _strip_comments(text)
    spans = [m.span() for m in _ZERO_LAG.finditer(clean)]
    for a, b in reversed(spans):
        text = text[:a] + "<!-- a zero lag removed by ftcbed -->" + text[b:]
    return text, len(spans)


def fcs_integrators(text: str) -> list[tuple[str, tuple[str, ...], str, float, float, int, int]]:
    """The <integrator> components of an aircraft's main XML (comments ignored), each as
    (name, output properties: its name's property and its <output>s, its <clipto> element,
    clip lo, clip hi, where its element ends, where its FCS element's opening tag ends);
    only those clipped by numbers (a preset's bounds are the clip)."""
    clean = _strip_comments(text)
    out = []
    for m in _INTEGRATOR.finditer(clean):
        name, body = m.group(1).strip(), m.group(2)
        clip = re.search(r"<clipto>\s*<min>" + _NUMBER + r"</min>\s*<max>" + _NUMBER
                         + r"</max>\s*</clipto>", body)
        opener = [o for o in _FCS_OPEN.finditer(clean, 0, m.start())]
        if clip is None or not opener:
            continue
        own = name if "/" in name else "fcs/" + name.lower().replace(" ", "-")
        outs = tuple(dict.fromkeys([own] + [o.strip() for o in
                                            re.findall(r"<output>([^<]+)</output>", body)]))
        out.append((name, outs, clip.group(0), float(clip.group(1)), float(clip.group(2)),
                    m.end(), opener[-1].end()))
    return out


def integrator_presets(text: str, which: dict[int, str]) -> str:
    """The main XML with a preset (ftcbed.fdm.jsbsim.fcs.integrator_preset) after each
    integrator of fcs_integrators(text) whose index is in `which` (index -> the preset's
    offset property), its properties declared at the top of its FCS element."""
    found = fcs_integrators(text)
    edits = []
    for k, offset in which.items():
        _, outs, clip, lo, hi, end, top = found[k]
        raw = f"  <output>{offset}-raw</output>\n            "
        edits += [(end, integrator_preset(offset, outs, clip)),
                  (end - len("</integrator>"), raw),
                  (top, "\n" + integrator_preset_declarations(offset, lo, hi))]
    for at, piece in sorted(edits, key=lambda e: e[0], reverse=True):
        text = text[:at] + piece + text[at:]
    return text


def moving_integrators(ac: "Aircraft", offsets: dict[int, str],
                       prop: str = "fcs/elevator-pos-rad") -> list[int]:
    """The integrators (index -> offset property, presets in the copy) whose state moves
    the surface `prop`: in a frozen probe, pilot inputs 0, each offset at +-10 % of its
    bound in turn moves the surface by more than 1e-6 rad."""
    fdm = _frozen_probe(ac)
    if not fdm.get_property_manager().hasNode(prop):
        return []
    fdm["fcs/elevator-cmd-norm"] = 0.0
    fdm["fcs/pitch-trim-cmd-norm"] = 0.0
    moving = []
    for k, offset in offsets.items():
        seen = []
        for frac in (0.0, -0.1, 0.1):
            fdm[offset] = frac * min(abs(fdm[offset + "-min"]), abs(fdm[offset + "-max"]))
            for _ in range(_MAP_SETTLE_RUNS):
                fdm.run()
            seen.append(float(fdm[prop]))
        fdm[offset] = 0.0
        if max(seen) - min(seen) > 1e-6 and all(math.isfinite(v) for v in seen):
            moving.append(k)
    return moving


def _frozen_probe(ac: "Aircraft"):
    """The aircraft loaded at 3000 ft, 100 ft/s, in trim mode with integration suspended: its
    FCS runs, nothing moves (where the surface maps are measured). RuntimeError if JSBSim
    refuses the model, AircraftError if its initial condition fails."""
    fdm = ac.new_fdm(1.0 / 120.0)
    fdm["ic/h-sl-ft"] = 3000.0
    fdm["ic/vt-fps"] = 100.0
    if not fdm.run_ic():
        raise AircraftError(f"aircraft {ac.name!r}: JSBSim run_ic failed")
    fdm.set_trim_status(True)
    fdm.suspend_integration()
    return fdm


def measure_surfaces(ac: "Aircraft") -> tuple[tuple[str, str, float, float], ...]:
    """The lateral surfaces of the aircraft and their travel (rad): for each position
    property of ftcbed.fdm.jsbsim.fcs.WRAPPED_SURFACES the aircraft has, the range it takes with fcs/aileron-cmd-norm or
    fcs/rudder-cmd-norm over -1, 0, 1 through its own FCS (trim mode, integration
    suspended, as measure_elevator_map), each held until the surface is steady (at most
    10 x _MAP_SETTLE_RUNS runs: a rate-command fly-by-wire's integrator saturates)."""
    fdm = _frozen_probe(ac)
    pm = fdm.get_property_manager()
    has = {t: p for t, p in WRAPPED_SURFACES if pm.hasNode(p)}
    out = []
    for target, prop in has.items():
        cmd = "fcs/rudder-cmd-norm" if target == "rudder" else "fcs/aileron-cmd-norm"
        if not pm.hasNode(cmd):
            continue
        seen = []
        for n in (-1.0, 0.0, 1.0):
            fdm[cmd] = n
            fdm.run()
            seen.append(float(fdm[prop]))
            for _ in range(_MAP_SETTLE_RUNS * 10):  # until steady: a rate-command FBW's
                fdm.run()                          # integrator takes its time
                now = float(fdm[prop])
                if now == seen[-1]:
                    break
                seen.append(now)
        fdm[cmd] = 0.0
        fdm.run()
        lo, hi = min(seen), max(seen)
        if all(math.isfinite(v) for v in seen) and hi - lo > 1e-6:
            out.append((target, prop, lo, hi))
    return tuple(out)


_TAG = re.compile(r"<(/?)([A-Za-z_][\w.:-]*)\b[^>]*?(/?)>", flags=re.S)


def _strip_io(text: str) -> tuple[str, list[str]]:
    """The main XML without its top-level <input ...> and <output ...> directives (children
    of <fdm_config>): an <input port=...> is a TCP/UDP listener taking property commands
    from the network, an <output> a socket sender or a file JSBSim would write next to the
    copy; ftcbed opens no socket unless asked (--mavlink) and writes its own record. The FCS
    components' own <input> elements sit deeper and stay. Returns (text, what was removed)."""
    clean = _strip_comments(text)
    spans, removed = [], []
    depth, start, name = 0, None, None
    for m in _TAG.finditer(clean):
        closing, tag, selfclose = m.group(1) == "/", m.group(2), m.group(3) == "/"
        if tag.startswith(("?", "!")):
            continue
        if closing:
            depth -= 1
            if start is not None and depth == 1 and tag == name:
                spans.append((start, m.end()))
                removed.append(" ".join(clean[start:clean.index(">", start) + 1].split()))
                start = None
            continue
        if depth == 1 and start is None and tag in ("input", "output"):
            if selfclose:
                spans.append(m.span())
                removed.append(" ".join(m.group(0).split()))
                continue
            start, name = m.start(), tag
        if not selfclose:
            depth += 1
    for a, b in reversed(spans):
        text = text[:a] + "<!-- network/output directive removed by ftcbed -->" + text[b:]
    return text, removed


def check_xml(path: Path, shown: Path | None = None) -> None:
    """AircraftError (one line: the user's file, line and column) when `path` is not
    well-formed XML; `shown` is the name to report (the user's file for a cache copy)."""
    try:
        ET.parse(path)
    except ET.ParseError as exc:
        line, col = exc.position
        what = str(exc).rsplit(": line", 1)[0]
        raise AircraftError(f"{shown or path}:{line}:{col + 1}: XML {what}") from None
    except OSError as exc:
        raise AircraftError(f"{shown or path}: cannot read ({exc.strerror or exc})") from None


def _user_paths(message: str, stage: Path, name: str, files: dict[str, Path]) -> str:
    """A JSBSim message with the cache copy's file names replaced by the user's."""
    acdir = stage / "aircraft" / name
    for rel, src in sorted(files.items(), key=lambda kv: -len(kv[0])):
        message = message.replace(str(acdir / rel), str(src))
    return message


NEUTRAL_SYSTEM = "ftcbed_neutral"
_MISSING = re.compile(r"The property (\S+) does not exist")
_NEUTRAL_MAX = 40


THROTTLE_SYSTEM = "ftcbed_throttle"


def feathered_pitches_deg(folder: Path, xml: Path) -> tuple[float | None, ...]:
    """Each engine's feathered blade angle (deg, its propeller's <maxpitch>: where JSBSim's
    feather command drives the blade), in engine order; None for a thruster that is no
    variable-pitch propeller (a fixed pitch, a nozzle, a rotor) or whose file is not found."""
    out: list[float | None] = []
    for elem, name in _referenced(xml):
        if elem != "thruster":
            continue
        found = _find(name, _search_dirs(folder, "engine"))
        pitch = None
        if found is not None:
            try:
                root = ET.fromstring(found.read_text(errors="replace"))
            except ET.ParseError:
                root = None
            if root is not None and root.tag == "propeller":
                lo, hi = root.findtext("minpitch"), root.findtext("maxpitch")
                if lo is not None and hi is not None and float(hi) != float(lo):
                    pitch = float(hi)
        out.append(pitch)
    return tuple(out)


def throttle_system_xml(n_engines: int, unpowered: bool = False,
                        feathered_pitch_deg: tuple[float | None, ...] = ()) -> str:
    """The last system of a wrapped aircraft: each engine's applied throttle (ftcbed's, after
    that engine's fault: ftcbed/engine<i>/applied-norm, ftcbed.fdm.jsbsim.fcs) written once
    more into its fcs/throttle-pos-norm[i] after the aircraft's own systems ran (an
    aircraft's autothrottle or FlightGear lever mapping, such as the p51d's, would otherwise
    overwrite it: the FCS runs its channels in load order, then the engines read).
    unpowered: the engines make no usable thrust (ftcbed.fdm.jsbsim.trim.unpowered_engines):
    the system declares ftcbed.fdm.jsbsim.trim.UNPOWERED_PROPERTY at 1 (the trim glides)
    and, for each engine i with a variable-pitch propeller (feathered_pitch_deg[i] not None),
    ftcbed.fdm.jsbsim.trim.FEATHERED_PITCH_PROPERTY at that angle (the glide trim feathers
    the propeller: trim.feather_propellers)."""
    outs = "\n".join(f'    <fcs_function name="ftcbed/engine{i}/throttle-last-norm">\n'
                     f"      <function><property>ftcbed/engine{i}/applied-norm</property>"
                     f"</function>\n      <output>fcs/throttle-pos-norm[{i}]</output>\n"
                     "    </fcs_function>" for i in range(max(1, n_engines)))
    # a glider: JSBSim defines no propulsive force without engines; ftcbed reads it (0)
    glider = '  <property value="0.0"> forces/fbx-prop-lbs </property>\n' if n_engines == 0 else ""
    if unpowered:
        from ftcbed.fdm.jsbsim.trim import UNPOWERED_PROPERTY  # lazy: trim loads numpy
        from ftcbed.fdm.jsbsim.trim import FEATHERED_PITCH_PROPERTY  # lazy: as above
        glider += f'  <property value="1.0"> {UNPOWERED_PROPERTY} </property>\n'
        glider += "".join(f'  <property value="{pitch!r}"> '
                          f'{FEATHERED_PITCH_PROPERTY.format(i=i)} </property>\n'
                          for i, pitch in enumerate(feathered_pitch_deg) if pitch is not None)
    return (f'<?xml version="1.0"?>\n<!-- Generated by ftcbed (fdm/jsbsim/aircraft.py): the '
            f'throttle the engines see is ftcbed\'s -->\n<system name="{THROTTLE_SYSTEM}">\n'
            f'{glider}  <channel name="ftcbed throttle last">\n'
            f'{outs}\n  </channel>\n</system>\n')


def _append_system(text: str, name: str) -> str:
    """The main XML with `<system file="name"/>` as the last element of <fdm_config>."""
    end = _strip_comments(text).rfind("</fdm_config>")
    if end < 0:
        raise AircraftError("the aircraft file has no </fdm_config>")
    return (text[:end] + f'  <system file="{name}"/> <!-- added by ftcbed '
            f'(fdm/jsbsim/aircraft.py) -->\n' + text[end:])


def neutral_system_xml(props: tuple[str, ...]) -> str:
    """Properties the aircraft reads but neither it nor JSBSim defines (FlightGear sets them:
    /sim/..., /controls/..., systems/... inputs), created at 0 (neutral: switch off, lever
    at rest, nothing folded)."""
    body = "\n".join(f'  <property value="0.0"> {p} </property>' for p in props)
    return (f'<?xml version="1.0"?>\n<!-- Generated by ftcbed (fdm/jsbsim/aircraft.py): properties '
            f'the aircraft reads that only FlightGear sets, at neutral values -->\n'
            f'<system name="{NEUTRAL_SYSTEM}">\n{body}\n</system>\n')


def _build_wrapper(name, folder, xml, files, digest, target: Path, n_eng: int):
    base = cache_dir()
    try:
        base.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=base))
    except OSError as exc:
        raise AircraftError(f"aircraft {name!r}: cannot write the wrapper cache {base} "
                            f"({exc.strerror or exc}): set FTCBED_CACHE_DIR to a writable "
                            "folder") from None
    try:
        acdir = stage / "aircraft" / name
        for rel, src in files.items():
            dst = acdir / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)
        (acdir / "Engines").mkdir(exist_ok=True)
        (acdir / "Systems").mkdir(exist_ok=True)
        main_rel = xml.relative_to(folder).as_posix()
        stripped, _ = _strip_io((acdir / main_rel).read_text(errors="replace"))
        stripped, zero_lags = drop_zero_lags(stripped)
        probe = Aircraft(spec=str(folder), name=name, origin="probe", source_dir=folder,
                         native=False, sha256=digest, root=stage, n_engines=n_eng)
        from ftcbed.fdm.jsbsim.fgfdm import c_stdout_silenced  # lazy: jsbsim (start-up budget)
        neutral: list[str] = []
        norm_only = False       # the elevator exists only as a normalised position
        integrator = None       # a fly-by-wire pitch integrator's (index, name), preset
        for _ in range(_NEUTRAL_MAX + 1):
            # properties only FlightGear sets: each one JSBSim reports missing is created
            # (neutral) and the copy loaded again
            text = _insert_system(stripped, (NEUTRAL_SYSTEM,)) if neutral else stripped
            if norm_only:
                text = _insert_fcs_channel(text, norm_surface_channel())
            if integrator is not None:
                text = integrator_presets(text, {integrator[0]: FBW_PRESET})
            (acdir / main_rel).write_text(text)
            (acdir / f"{NEUTRAL_SYSTEM}.xml").write_text(neutral_system_xml(tuple(neutral)))
            try:
                with c_stdout_silenced():
                    _probe_flight(probe)
                    if not norm_only and norm_only_elevator(probe):
                        norm_only = True
                        text = _insert_fcs_channel(text, norm_surface_channel())
                        (acdir / main_rel).write_text(text)
                    emap = _elevator_or_pilot_map(probe)
                    if emap.pilot and integrator is None:
                        integrator = _fbw_integrator(probe, acdir / main_rel, text)
                        if integrator is not None:
                            text = integrator_presets(text, {integrator[0]: FBW_PRESET})
                            (acdir / main_rel).write_text(text)
                    # a fly-by-wire pitch channel's lag is the aircraft's own FCS, not a servo
                    servo = ElevatorServo(0.0, math.inf) if emap.pilot else \
                        measure_elevator_servo(probe, emap)
                    surfaces = measure_surfaces(probe)
                    lat_maps = measure_lateral_maps(probe, surfaces)
                (acdir / f"{WRAPPER_SYSTEM}.xml").write_text(wrapper_system_xml(emap, n_eng,
                                                                                lat_maps))
                shutil.copyfile(LATERAL_XML, acdir / f"{LATERAL_SYSTEM}.xml")
                (acdir / f"{THROTTLE_SYSTEM}.xml").write_text(throttle_system_xml(n_eng))
                wrapped = text
                faulted = list(surfaces) + ([("elevator", "fcs/elevator-pos-rad", emap.min_rad,
                                              emap.max_rad)] if emap.pilot else [])
                if faulted:
                    wrapped = _insert_fcs_channel(wrapped, surface_fault_channel(faulted))
                (acdir / main_rel).write_text(_append_system(_insert_system(wrapped),
                                                             THROTTLE_SYSTEM))
                with c_stdout_silenced():
                    ranges = _compute_ranges(dataclasses.replace(probe,
                                                                 alpha_max_rad=_alpha_max(xml)))
                    unpowered = _unpowered(probe, ranges)
                if unpowered:
                    (acdir / f"{THROTTLE_SYSTEM}.xml").write_text(
                        throttle_system_xml(n_eng, unpowered=True,
                                            feathered_pitch_deg=feathered_pitches_deg(folder,
                                                                                      xml)))
                break
            except RuntimeError as exc:
                m = _MISSING.search(str(exc))
                if m is None or m.group(1) in neutral or len(neutral) >= _NEUTRAL_MAX:
                    raise RuntimeError(_user_paths(str(exc), stage, name, files)) from None
                neutral.append(m.group(1))
        (stage / "ftcbed-wrapper.json").write_text(json.dumps({
            "ranges": dataclasses.asdict(ranges),
            "source": str(folder), "model": name, "sha256": digest, "engines": n_eng,
            "files": {k: str(v) for k, v in sorted(files.items())},
            "neutral_properties": neutral,
            "elevator_rad": list(emap.rad), "elevator_norm": list(emap.norm),
            "elevator_sign": emap.sign, "elevator_pilot": emap.pilot,
            "elevator_from_norm": norm_only,
            "fbw_integrator": integrator[1] if integrator else None,
            "fbw_lateral": list(integrator[2]) if integrator else [],
            "zero_lags_removed": zero_lags,
            "surfaces": [list(x) for x in surfaces],
            "lateral_maps": [[k, list(m.rad), list(m.norm), m.sign] for k, m in lat_maps],
            "elevator_servo": servo.to_json(), "unpowered": unpowered},
            indent=1))
        if target.exists() and not (target / "ftcbed-wrapper.json").is_file():
            shutil.rmtree(target, ignore_errors=True)       # a damaged entry: replace it
        try:
            os.replace(stage, target)
        except OSError:       # another process won the race: its copy is the same
            shutil.rmtree(stage, ignore_errors=True)
        # ftcbed's own throttle input is no FlightGear property (a glider defines none)
        return (emap, ranges, tuple(p for p in neutral if p != "fcs/throttle-cmd-norm"), surfaces,
                lat_maps, servo, unpowered, integrator[2] if integrator else (), norm_only)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise


def _fbw_integrator(probe: "Aircraft", main: Path, text: str
                    ) -> tuple[int, str, tuple[str, ...]] | None:
    """The one integrator of a fly-by-wire pitch channel whose state moves the surface
    (moving_integrators over all of fcs_integrators(text), probed with presets in the copy
    at `main`), as (index, name, the lateral commands of LATERAL_COMMAND_MAPS whose
    surface an integrator moves: rate-command channels too); None when there is none or
    more than one (the copy at `main` is then `text` again)."""
    found = fcs_integrators(text)
    if not found:
        return None
    offsets = {k: f"ftcbed/fbw/integrator{k}-offset" for k in range(len(found))}
    main.write_text(integrator_presets(text, offsets))
    try:
        moving = moving_integrators(probe, offsets)
        lateral = tuple(what for what, _, positions in LATERAL_COMMAND_MAPS
                        if any(moving_integrators(probe, offsets, p) for p in positions))
    finally:
        main.write_text(text)
    return (moving[0], found[moving[0]][0], lateral) if len(moving) == 1 else None


UNPOWERED_CHECK_ALTITUDE_M = 1000.0
UNPOWERED_CHECK_SPEED_FACTOR = 1.5      # x the sea-level 1-g stall speed
#: the probe's rate for the thrust check: JSBSim's default rate (120 Hz), the one every
#: bundled aircraft's engines and FCS are written for; a mean thrust over seconds does not
#: depend on the step at that rate (the flown plant's own rate is the scenario's)
UNPOWERED_CHECK_RATE_HZ = 120.0


def _unpowered(probe: Aircraft, ranges: "Ranges") -> str | None:
    """Why the aircraft's engines make no usable thrust (trim.unpowered_engines, at
    UNPOWERED_CHECK_SPEED_FACTOR x its stall speed, UNPOWERED_CHECK_ALTITUDE_M), None when
    they do or it has none."""
    if probe.n_engines == 0:
        return None
    from ftcbed.fdm.jsbsim.trim import unpowered_engines  # lazy: trim loads numpy
    return unpowered_engines(lambda: probe.new_fdm(1.0 / UNPOWERED_CHECK_RATE_HZ),
                             UNPOWERED_CHECK_SPEED_FACTOR * ranges.airspeed_min_mps,
                             UNPOWERED_CHECK_ALTITUDE_M)


def neutral_note(spec: str) -> str:
    """The run's note naming the properties the wrapper created at neutral values ('' when
    none or the aircraft is native)."""
    origin, _, xml = locate(spec)
    if origin == "project" and is_native(xml):
        return ""
    props = resolve_aircraft(spec).neutral_properties
    if not props:
        return ""
    return (f"plant.aircraft: the {xml.stem} reads {len(props)} properties only FlightGear "
            f"sets, created at 0 by ftcbed's wrapper: {', '.join(props)}")


#: the note of an aircraft whose elevator has no angle (Aircraft.elevator_unit "norm")
ELEVATOR_NORM_NOTE = ("the elevator columns of this aircraft ({name}) are its normalised "
                      "position, {per_unit:g} rad per unit: it declares no angle")


def elevator_unit_note(spec: str) -> str:
    """The run's note when the aircraft's elevator columns are a normalised position, not an
    angle (ELEVATOR_NORM_NOTE); '' otherwise."""
    if elevator_unit_of(spec) != "norm":
        return ""
    return ELEVATOR_NORM_NOTE.format(name=resolve_aircraft(spec).name,
                                     per_unit=NORM_SURFACE_RAD_PER_UNIT)


def elevator_unit_of(spec: str) -> str:
    """The elevator unit (Aircraft.elevator_unit: "rad" or "norm") of aircraft `spec`; "rad"
    for a native project aircraft. AircraftError as resolve_aircraft."""
    origin, _, xml = locate(spec)
    if origin == "project" and is_native(xml):
        return "rad"
    return resolve_aircraft(spec).elevator_unit


def record_elevator_note(meta) -> str:
    """ftcbed.fdm.jsbsim.fcs.elevator_value_note for the aircraft of a record's meta (its
    scenario's plant.aircraft); '' when it names none or it cannot be resolved (a plug-in
    plant's record)."""
    plant = ((meta.get("scenario") if hasattr(meta, "get") else None) or {}).get("plant")
    spec = plant.get("aircraft") if isinstance(plant, dict) else None
    if not spec:
        return ""
    try:
        return elevator_value_note(elevator_unit_of(str(spec)))
    except (AircraftError, OSError, ValueError):
        return ""


def _probe_flight(ac: "Aircraft") -> None:
    """Load the copy and fly it a few steps (what the aircraft reads in flight, not only in
    trim mode): JSBSim raises on a property that does not exist."""
    try:
        fdm = ac.new_fdm(1.0 / 120.0)
    except RuntimeError as exc:
        if _MISSING.search(str(exc)):
            raise
        raise AircraftError(str(exc)) from exc
    fdm["ic/h-sl-ft"] = 3000.0
    fdm["ic/vt-fps"] = 150.0
    if not fdm.run_ic():
        raise AircraftError(f"aircraft {ac.name!r}: JSBSim run_ic failed")
    for _ in range(5):
        fdm.run()


@dataclass(frozen=True)
class ElevatorServo:
    """An aircraft's own elevator servo as a first-order lag then a rate limit (what
    ftcbed.fdm.actuator.ElevatorActuator models): tau_s (s, 0 = none) and rate_max_rad_s
    (rad/s, inf = none), measured from JSBSim (measure_elevator_servo)."""

    tau_s: float
    rate_max_rad_s: float

    def to_json(self) -> dict:
        return {"tau_s": self.tau_s,
                "rate_max_rad_s": None if math.isinf(self.rate_max_rad_s) else self.rate_max_rad_s}

    @classmethod
    def from_json(cls, d: dict) -> "ElevatorServo":
        r = d["rate_max_rad_s"]
        return cls(float(d["tau_s"]), math.inf if r is None else float(r))


SERVO_DT_S = 1.0 / 2000.0     # step response sampled at 2 kHz
SERVO_RUN_S = 3.0             # response flown for at most 3 s after the step
#: the large step's peak slope below this fraction of the lag's own (amplitude / tau):
#: a rate limit, read as that slope
SERVO_RATE_FRACTION = 0.8


def _servo_response(fdm, n_from: float, n_to: float, n_steps: int) -> list[float]:
    """fcs/elevator-pos-rad after each of n_steps runs from a steady n_from to n_to."""
    fdm["fcs/elevator-cmd-norm"] = n_from
    for _ in range(int(round(SERVO_RUN_S / SERVO_DT_S))):
        fdm.run()
    out = [float(fdm["fcs/elevator-pos-rad"])]
    fdm["fcs/elevator-cmd-norm"] = n_to
    for _ in range(n_steps):
        fdm.run()
        out.append(float(fdm["fcs/elevator-pos-rad"]))
    return out


def lag_time_constant_s(x: list[float], dt_s: float) -> float | None:
    """The first-order time constant (s) of a step response x sampled every dt_s, from the
    decay of its remaining error (xf - x) between 30 % and 5 % of the step: exp(-t / tau)
    there whatever dead time or hysteresis comes before. 0.0 when the surface is within 5 %
    of the step one sample after it starts moving (no lag worth modelling); None when x
    does not move."""
    x0, xf = x[0], x[-1]
    amp = xf - x0
    if abs(amp) < 1e-9:
        return None

    def crossing(frac: float) -> float:
        for k in range(1, len(x)):
            e0, e1 = (xf - x[k - 1]) / amp - frac, (xf - x[k]) / amp - frac
            if e1 <= 0.0:
                return (k - 1 + (e0 / (e0 - e1) if e0 != e1 else 1.0)) * dt_s
        return len(x) * dt_s

    t30, t5 = crossing(0.30), crossing(0.05)
    if t5 - t30 <= dt_s:
        return 0.0
    return (t5 - t30) / math.log(0.30 / 0.05)


def measure_elevator_servo(ac: Aircraft, emap: ElevatorMap) -> ElevatorServo:
    """The aircraft's own elevator servo from JSBSim step responses of
    fcs/elevator-cmd-norm through its FCS (integration running at SERVO_DT_S, the airframe
    held by forces/hold-down): tau_s from the decay of a step over a quarter of the travel
    from the middle (lag_time_constant_s); a step over the whole travel whose peak slope is
    under SERVO_RATE_FRACTION of what that lag gives has a rate limit, read as its peak
    slope. Hysteresis, bias and dead time of the aircraft's actuator are not kept."""
    fdm = ac.new_fdm(SERVO_DT_S)
    fdm["ic/h-sl-ft"] = 3000.0
    fdm["ic/vt-fps"] = 100.0
    if not fdm.run_ic():
        raise AircraftError(f"aircraft {ac.name!r}: JSBSim run_ic failed")
    fdm["forces/hold-down"] = 1.0
    fdm["fcs/pitch-trim-cmd-norm"] = 0.0
    n = int(round(SERVO_RUN_S / SERVO_DT_S))
    mid = emap.to_norm(0.5 * (emap.min_rad + emap.max_rad))
    hi = emap.norm[-1] if emap.sign > 0 else emap.norm[0]
    small = _servo_response(fdm, mid, 0.5 * (mid + hi), n)
    big = _servo_response(fdm, emap.norm[0], emap.norm[-1], n)
    fdm["fcs/elevator-cmd-norm"] = 0.0

    tau = lag_time_constant_s(small, SERVO_DT_S)
    if tau is None:
        raise AircraftError(f"aircraft {ac.name!r}: the elevator does not follow a step "
                            "of fcs/elevator-cmd-norm in flight")
    amp = abs(big[-1] - big[0])
    slope = max(abs(big[k + 1] - big[k]) for k in range(len(big) - 1)) / SERVO_DT_S
    lag_slope = amp * (1.0 - math.exp(-SERVO_DT_S / tau)) / SERVO_DT_S if tau > 0 else \
        amp / SERVO_DT_S
    rate = slope if slope < SERVO_RATE_FRACTION * lag_slope else math.inf
    return ElevatorServo(tau, rate)


def norm_only_elevator(ac: Aircraft) -> bool:
    """True when the aircraft's elevator exists only as a normalised position: in a frozen
    probe, fcs/elevator-cmd-norm held at -1 and at +1 moves fcs/elevator-pos-norm but not
    fcs/elevator-pos-rad (nothing writes it; the aerodynamics read the norm). The
    wrapper then gives the position an angle (ftcbed.fdm.jsbsim.fcs.norm_surface_channel)."""
    fdm = _frozen_probe(ac)
    pm = fdm.get_property_manager()
    if not (pm.hasNode("fcs/elevator-pos-norm") and pm.hasNode("fcs/elevator-pos-rad")):
        return False
    fdm["fcs/pitch-trim-cmd-norm"] = 0.0
    ends = []
    for n in (-1.0, 1.0):
        fdm["fcs/elevator-cmd-norm"] = n
        for _ in range(_MAP_SETTLE_RUNS):
            fdm.run()
        ends.append((float(fdm["fcs/elevator-pos-norm"]), float(fdm["fcs/elevator-pos-rad"])))
    fdm["fcs/elevator-cmd-norm"] = 0.0
    (na, ra), (nb, rb) = ends
    return abs(nb - na) > 1e-6 and abs(rb - ra) < 1e-12


def measure_elevator_map(ac: Aircraft) -> ElevatorMap:
    """fcs/elevator-cmd-norm -> fcs/elevator-pos-rad through the aircraft's own FCS (trim
    mode: actuators pass through; integration suspended: nothing moves)."""
    try:
        fdm = _frozen_probe(ac)
    except RuntimeError as exc:
        raise AircraftError(str(exc)) from None
    pm = fdm.get_property_manager()
    if not pm.hasNode("fcs/elevator-pos-rad"):
        raise AircraftError(f"aircraft {ac.name!r}: no elevator (fcs/elevator-pos-rad)")
    fdm["fcs/pitch-trim-cmd-norm"] = 0.0
    return _measure_map(fdm, ac.name, "elevator", "fcs/elevator-cmd-norm", "fcs/elevator-pos-rad")


def _elevator_or_pilot_map(ac: Aircraft) -> ElevatorMap:
    """The static elevator map (measure_elevator_map), or, where the surface is no static
    function of fcs/elevator-cmd-norm (a fly-by-wire pitch channel), the pilot input's map
    (measure_pilot_map); AircraftError naming both when neither exists."""
    try:
        return measure_elevator_map(ac)
    except AircraftError as exc:
        if "not monotonic" not in str(exc) and "does not move" not in str(exc):
            raise
        static = str(exc)
    try:
        return measure_pilot_map(ac)
    except AircraftError as exc:
        raise AircraftError(f"{static}; as a fly-by-wire pilot input: {exc}") from None


def measure_pilot_map(ac: Aircraft) -> ElevatorMap:
    """A fly-by-wire pitch channel's pilot input fcs/elevator-cmd-norm, as the map a law's
    elevator angle goes through: in a frozen probe (as measure_elevator_map) the pilot input
    held at -1, then +1, with the FCS run until the surface is steady (its integrators
    saturate) gives the surface's travel lo..hi (rad) and the sign of the pilot input's
    effect; the map is then piecewise linear, lo -> -sign, 0 -> 0, hi -> +sign (norm). The
    law's angle is thus a pilot command scaled to the surface travel; what it does in flight
    (the FBW's closed loop) is what the identification measures. AircraftError when the
    pilot input does not move the surface or the travel does not contain 0."""
    fdm = _frozen_probe(ac)
    pm = fdm.get_property_manager()
    cmd, pos = "fcs/elevator-cmd-norm", "fcs/elevator-pos-rad"
    if not pm.hasNode(pos):
        raise AircraftError(f"aircraft {ac.name!r}: no elevator ({pos})")
    fdm["fcs/pitch-trim-cmd-norm"] = 0.0

    def held(n: float) -> tuple[float, float]:
        fdm[cmd] = n
        seen = []
        for _ in range(_MAP_SETTLE_RUNS * 10):
            fdm.run()
            seen.append(float(fdm[pos]))
        return min(seen), max(seen)

    lo_a, hi_a = held(-1.0)
    lo_b, hi_b = held(1.0)
    fdm[cmd] = 0.0
    fdm.run()
    end_a, end_b = 0.5 * (lo_a + hi_a), 0.5 * (lo_b + hi_b)
    lo, hi = min(lo_a, lo_b), max(hi_a, hi_b)
    if not all(math.isfinite(v) for v in (lo, hi)) or abs(end_b - end_a) < 1e-6:
        raise AircraftError(f"aircraft {ac.name!r}: no elevator: {cmd} held at -1 and +1 "
                            f"does not move {pos} through its flight control system")
    if not lo < 0.0 < hi:
        raise AircraftError(f"aircraft {ac.name!r}: the elevator travel "
                            f"{math.degrees(lo):.3g}..{math.degrees(hi):.3g} deg reached "
                            f"through {cmd} does not contain 0")
    sign = 1 if end_b > end_a else -1
    return ElevatorMap((lo, 0.0, hi), (-1.0 * sign, 0.0, 1.0 * sign), sign, pilot=True)


#: a wrapped aircraft's lateral command inputs and the surface position a radian command
#: means (the first the aircraft has): the record's aileron_rad / rudder_rad are the same
LATERAL_COMMAND_MAPS = (("aileron", "fcs/aileron-cmd-norm",
                         ("fcs/left-aileron-pos-rad", "fcs/aileron-pos-rad")),
                        ("rudder", "fcs/rudder-cmd-norm", ("fcs/rudder-pos-rad",)))


def measure_lateral_maps(ac: Aircraft, surfaces) -> tuple[tuple[str, ElevatorMap], ...]:
    """The static maps fcs/{aileron,rudder}-cmd-norm -> the surface of LATERAL_COMMAND_MAPS
    (the left aileron where the aircraft has separate ones: + trailing edge down, rolls
    right; the rudder: + trailing edge left) through the aircraft's own FCS, as
    measure_elevator_map; only the surfaces measure_surfaces found move (`surfaces`)."""
    fdm = _frozen_probe(ac)
    pm = fdm.get_property_manager()
    moving = {p for _, p, _, _ in surfaces}
    out = []
    for what, cmd, positions in LATERAL_COMMAND_MAPS:
        pos = next((p for p in positions if pm.hasNode(p)), None)
        if pos is None or pos not in moving or not pm.hasNode(cmd):
            continue
        try:
            out.append((what, _measure_map(fdm, ac.name, what, cmd, pos)))
        except AircraftError:
            continue            # not invertible: the law cannot command this surface
    return tuple(out)


def _measure_map(fdm, name: str, what: str, cmd: str, pos: str) -> ElevatorMap:
    """The static map `cmd` (norm, -1..1) -> `pos` (rad) in a frozen probe (trim mode,
    integration suspended), its travel ends found by bisection: AircraftError when the
    surface does not move or the map is not monotonic."""

    def f(n: float) -> float:
        # run the FCS until the surface is steady: a gearing scheduled on the surface's own
        # position (the X-15's pitch gain) is a feedback, its steady state the static map
        fdm[cmd] = n
        fdm.run()
        prev = float(fdm[pos])
        for _ in range(_MAP_SETTLE_RUNS):
            fdm.run()
            now = float(fdm[pos])
            if now == prev:
                break
            prev = now
        return prev

    ns = [k / _GRID_N for k in range(-_GRID_N, _GRID_N + 1)]
    rs = [f(n) for n in ns]
    f(0.0)
    if not all(math.isfinite(r) for r in rs) or max(rs) - min(rs) < 1e-6:
        raise AircraftError(f"aircraft {name!r}: no {what}: {cmd} does not "
                            f"move {pos} through its flight control system")
    sign = 1 if rs[-1] > rs[0] else -1
    # exact ends of the travel (clip kinks) by bisection from the saturated ends
    pts = dict(zip(ns, rs))
    for end_n in (-1.0, 1.0):
        r_end = pts[end_n]
        a, b = 0.0, end_n          # f(a) != r_end (inside), f(b) == r_end
        if abs(f(a) - r_end) < 1e-12:
            continue
        for _ in range(50):
            m = 0.5 * (a + b)
            if abs(f(m) - r_end) < 1e-13:
                b = m
            else:
                a = m
        pts[b] = r_end         # f(b) is r_end to 1e-13: the exact start of the clip
    f(0.0)
    best: dict[float, float] = {}
    for n, r in pts.items():         # one norm per surface value: the one nearest 0
        if r not in best or abs(n) < abs(best[r]):
            best[r] = n
    rad = sorted(best)
    norm = [best[r] for r in rad]
    mono = all((norm[i + 1] - norm[i]) * sign > 0 for i in range(len(norm) - 1))
    if not mono:
        raise AircraftError(f"aircraft {name!r}: the {what} map {cmd} -> "
                            f"{pos} is not monotonic: ftcbed cannot invert it")
    return ElevatorMap(tuple(rad), tuple(norm), sign)


def wrapper_system_xml(emap: ElevatorMap, n_engines: int,
                       lateral_maps: tuple[tuple[str, ElevatorMap], ...] = ()) -> str:
    """ftcbed's fault-and-actuator system for a wrapped aircraft (see the module docstring),
    generated by ftcbed.fdm.jsbsim.fcs (the one source of both FCS files).

    Servo parameters are properties (set by the plant from the scenario before the trim):
    tau 0 means no lag (the lagged branch is bypassed), the rate limits default to 1e9
    (none), the position limits to the aircraft's own travel."""
    return wrapper_fcs_xml(list(zip(emap.rad, emap.norm)), (emap.min_rad, emap.max_rad),
                           n_engines, WRAPPER_VERSION, LATERAL_SYSTEM,
                           {k: list(zip(m.rad, m.norm)) for k, m in lateral_maps},
                           pilot=emap.pilot)


# ------------------------------------------------------------------ actuators

@dataclass(frozen=True)
class Actuators:
    """ftcbed's servo settings (None: the aircraft's own). SI: s, rad, rad/s; the throttle
    in fractions of full throttle (rate in 1/s). tau 0 = no lag; no rate limit = None."""

    elevator_tau_s: float | None = None
    elevator_rate_max_rad_s: float | None = None
    elevator_min_rad: float | None = None
    elevator_max_rad: float | None = None
    throttle_tau_s: float | None = None
    throttle_rate_max_1_s: float | None = None
    throttle_min: float | None = None
    throttle_max: float | None = None

    _PROPS = {"elevator_tau_s": "ftcbed/elevator/tau-sec",
              "elevator_rate_max_rad_s": "ftcbed/elevator/rate-max-rad_sec",
              "elevator_min_rad": "ftcbed/elevator/min-rad",
              "elevator_max_rad": "ftcbed/elevator/max-rad",
              "throttle_tau_s": "ftcbed/throttle/tau-sec",
              "throttle_rate_max_1_s": "ftcbed/throttle/rate-max-1_sec",
              "throttle_min": "ftcbed/throttle/min",
              "throttle_max": "ftcbed/throttle/max"}

    def given(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in self._PROPS if getattr(self, k) is not None}

    def properties(self) -> dict[str, float]:
        """{JSBSim property: value} of the settings given."""
        return {self._PROPS[k]: float(v) for k, v in self.given().items()}


NO_ACTUATOR_CHANGE = Actuators()


def apply_actuators(fdm, ac: Aircraft, act: Actuators) -> None:
    """Write the servo settings given into a freshly loaded exec (before run_ic and trim).
    AircraftError when the aircraft cannot take one (names the key)."""
    pm = fdm.get_property_manager()
    if ac.elevator is not None and ac.elevator.pilot and act.elevator_tau_s:
        raise AircraftError(f"elevator_tau_s: aircraft {ac.name!r} has a fly-by-wire pitch "
                            "channel: its surface's lag is its own actuator's (only the rate and "
                            "travel can be set)")
    for field_name, value in act.given().items():
        prop = Actuators._PROPS[field_name]
        if not pm.hasNode(prop):
            raise AircraftError(f"{field_name}: aircraft {ac.name!r} has no {prop} (its own "
                                "flight control system has no such servo setting)")
        fdm[prop] = float(value)
    lo, hi = fdm["ftcbed/elevator/min-rad"], fdm["ftcbed/elevator/max-rad"]
    if not lo < hi:
        raise AircraftError(f"elevator limits: min {math.degrees(lo):.3g} deg is not below max "
                            f"{math.degrees(hi):.3g} deg")
    if ac.elevator is not None:
        tol = 1e-9
        if lo < ac.elevator.min_rad - tol or hi > ac.elevator.max_rad + tol:
            raise AircraftError(
                f"elevator limits {math.degrees(lo):.3g}..{math.degrees(hi):.3g} deg: beyond the "
                f"{ac.name}'s own travel {math.degrees(ac.elevator.min_rad):.3g}.."
                f"{math.degrees(ac.elevator.max_rad):.3g} deg")
    if pm.hasNode("ftcbed/throttle/min"):
        tlo, thi = fdm["ftcbed/throttle/min"], fdm["ftcbed/throttle/max"]
        if not 0.0 <= tlo < thi <= 1.0:
            raise AircraftError(f"throttle limits: need 0 <= min < max <= 1, got {tlo:g}, {thi:g}")


def actuator_values(fdm) -> dict[str, float]:
    """The servo settings in force in an exec (SI; a rate of 1e9 or more reads as inf)."""
    out = {}
    pm = fdm.get_property_manager()
    for k, prop in Actuators._PROPS.items():
        if pm.hasNode(prop):
            v = float(fdm[prop])
            out[k] = math.inf if k.endswith(("rate_max_rad_s", "rate_max_1_s")) and v >= 1e9 else v
    return out


# ------------------------------------------------------------------ ranges

@dataclass(frozen=True)
class Ranges:
    """Per-aircraft defaults of a scenario's envelope (SI) and where they came from."""

    airspeed_min_mps: float
    airspeed_max_mps: float
    alpha_stall_rad: float
    source: str


STALL_TO_MAX_SPEED = 3.5        # wrapped aircraft: airspeed_max = 3.5 x the 1-g stall speed
ALPHA_STALL_DEFAULT_RAD = math.radians(18.0)
def aircraft_ranges(spec: str) -> Ranges:
    """Envelope defaults of an aircraft: a native one declares ftcbed/envelope/* properties in
    its XML; a wrapped one gets the stall angle of its <alphalimits> (else 18 deg), a minimum
    airspeed at its sea-level 1-g stall speed (CL at that angle, read through JSBSim) and a
    maximum of 3.5 times that (a sanity bound, not the aircraft's V_NE: set
    envelope.airspeed_max_mps for a real limit). Load limits: ftcbed.fdm.jsbsim.load_category."""
    return _ranges(str(spec))


@functools.lru_cache(maxsize=None)
def _ranges(spec: str) -> Ranges:
    origin, folder, xml = locate(spec)
    if origin == "project" and is_native(xml):
        text = _strip_comments(xml.read_text(errors="replace"))
        vals = {}
        for name in ("airspeed-min-mps", "airspeed-max-mps", "alpha-stall-rad"):
            m = re.search(r'<property\s+value="([^"]+)"\s*>\s*ftcbed/envelope/' + name, text)
            if not m:
                raise AircraftError(f"aircraft {spec!r}: declares no ftcbed/envelope/{name}")
            vals[name] = float(m.group(1))
        return Ranges(vals["airspeed-min-mps"], vals["airspeed-max-mps"],
                      vals["alpha-stall-rad"], f"{xml.name} ftcbed/envelope/*")
    ac = resolve_aircraft(spec)
    return ac.ranges if ac.ranges is not None else _compute_ranges(ac)


def _compute_ranges(ac: Aircraft) -> Ranges:
    """A wrapped aircraft's envelope defaults, read through JSBSim (see aircraft_ranges)."""
    spec = ac.name
    a_st = ac.alpha_max_rad if ac.alpha_max_rad is not None else ALPHA_STALL_DEFAULT_RAD
    fdm = ac.new_fdm(1.0 / 120.0)
    fdm["forces/hold-down"] = 1.0          # static: no alpha-dot terms
    fdm["ic/h-sl-ft"] = 0.0
    fdm["ic/vt-fps"] = 150.0
    fdm["ic/alpha-rad"] = a_st
    fdm.set_trim_status(True)
    if not fdm.run_ic():
        raise AircraftError(f"aircraft {spec!r}: JSBSim run_ic failed")
    a = fdm["aero/alpha-rad"]
    fx, fz = fdm["forces/fbx-aero-lbs"], fdm["forces/fbz-aero-lbs"]
    cl = (fx * math.sin(a) - fz * math.cos(a)) / (fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"])
    w_lbf = fdm["inertia/weight-lbs"]
    rho = fdm["atmosphere/rho-slugs_ft3"]
    if not cl > 0.05:
        raise AircraftError(f"aircraft {spec!r}: no lift at its stall angle "
                            f"{math.degrees(a_st):.1f} deg (CL {cl:.3g})")
    vs = math.sqrt(2.0 * w_lbf / (rho * fdm["metrics/Sw-sqft"] * cl)) * FT_M
    src = ("<alphalimits>" if ac.alpha_max_rad is not None else "18 deg default") + \
        f", CL {cl:.3f} there: 1-g stall speed {vs:.1f} m/s at sea level"
    return Ranges(vs, STALL_TO_MAX_SPEED * vs, a_st, src)
