"""Airframe numbers, read from the JSBSim model in aircraft/ THROUGH JSBSim.

The XML files under aircraft/ are the only copy of the airframe numbers. This module loads the
model in JSBSim (the same files the JSBSim plant flies), reads the mass, inertia, geometry and the
`aero/coef/*` properties, and converts them to SI right here. There is no coefficient number in
Python: the ideal model and the JSBSim plant therefore use the same airframe by construction.

Unit conversions are the exact SI definitions (1 ft = 0.3048 m, 1 lb = 0.45359237 kg,
g0 = 9.80665 m/s^2). JSBSim converts the XML's metric attributes to its imperial internal units
with its own, slightly rounded factors (e.g. KG*M2 -> SLUG*FT2), so a number read back can differ
from the XML text in the 5th-6th significant digit; what is returned here is what JSBSim
actually flies, which is what both plants must share.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import jsbsim

from ftcbed.fdm.jsbsim.aircraft import AircraftError, resolve_aircraft
from ftcbed.fdm.jsbsim.fgfdm import c_stdout_silenced, new_exec  # noqa: F401 (re-exported)
from ftcbed.resources import jsbsim_root

# The folder that contains ftcbed's aircraft/ (JSBSim's root directory).
AIRCRAFT_ROOT: Path = jsbsim_root()
# Paths relative to AIRCRAFT_ROOT, as JSBSim wants them.
AIRCRAFT_PATH = "aircraft"
ENGINE_PATH = "aircraft/engine"
SYSTEMS_PATH = "aircraft/systems"

# Exact conversion factors (definitions).
from ftcbed.fdm.units import (  # noqa: F401, E402 (re-exported: the JSBSim side's units)
    FT_M, G0_MPS2, LB_KG, LBF_N, SLUG_KG, SLUGFT2_KGM2, SLUGFT3_KGM3, SQFT_M2)


def new_fdm(aircraft="aerosonde", dt_s: float | None = None) -> jsbsim.FGFDMExec:
    """A silenced FGFDMExec with `aircraft` loaded: a name in this repository's aircraft/
    with this repository's paths (the Aerosonde), or anything `ftcbed.fdm.jsbsim.aircraft.resolve_aircraft`
    takes (a bundled name, a folder: the wrapped copy is loaded), or a resolved `Aircraft`.

    dt_s is set BEFORE load_model (FCS components keep the dt they were built with).
    Raises RuntimeError if JSBSim refuses the model (load_model returns False).
    """
    if not isinstance(aircraft, str):
        return aircraft.new_fdm(dt_s)
    if not (AIRCRAFT_ROOT / AIRCRAFT_PATH / aircraft / f"{aircraft}.xml").is_file():
        try:
            return resolve_aircraft(aircraft).new_fdm(dt_s)
        except AircraftError as exc:
            raise RuntimeError(str(exc)) from None
    return new_exec(AIRCRAFT_ROOT, AIRCRAFT_PATH, ENGINE_PATH, SYSTEMS_PATH, aircraft, dt_s)


@dataclass(frozen=True)
class Airframe:
    """The airframe in SI (kg, m, kg m^2, N, rad, s); coefficients per rad.

    ixz_kgm2 is the product of inertia J_xz = +integral(x z dm) in body axes (Beard's sign;
    JSBSim's inertia/ixz-slugs_ft2 reports the tensor element, -J_xz).
    CL = CL0 + CLalpha a + CLq c q/(2V) + CLde de;  CD = CDp + (CL0 + CLalpha a)^2/(pi e AR)
    (+ CDde |de|);  Cm = Cm0 + Cmalpha a + Cmq c q/(2V) + Cmde de.
    `coefficients` holds every aero/coef/<NAME> property (also the lateral ones) by NAME.
    """

    name: str
    mass_kg: float
    ixx_kgm2: float
    iyy_kgm2: float
    izz_kgm2: float
    ixz_kgm2: float
    wing_area_m2: float
    span_m: float
    chord_m: float
    CL0: float
    CLalpha: float
    CLq: float
    CLde: float
    CDp: float
    oswald: float
    Cm0: float
    Cmalpha: float
    Cmq: float
    Cmde: float
    thrust_max_n: float
    elevator_min_rad: float
    elevator_max_rad: float
    elevator_rate_max_rad_s: float
    elevator_tau_s: float
    CDde: float = 0.0
    coefficients: tuple[tuple[str, float], ...] = ()

    @property
    def aspect_ratio(self) -> float:
        return self.span_m * self.span_m / self.wing_area_m2

    def coef(self, name: str) -> float:
        """Any aero/coef/<name> value (KeyError if the model declares none)."""
        for k, v in self.coefficients:
            if k == name:
                return v
        raise KeyError(f"aero/coef/{name} is not declared by airframe {self.name!r}")


_LONGITUDINAL = ("CL0", "CLalpha", "CLq", "CLde", "CDp", "oswald", "Cm0", "Cmalpha", "Cmq",
                 "Cmde", "CDde")


def _read(fdm: jsbsim.FGFDMExec, name: str) -> float:
    pm = fdm.get_property_manager()
    node = pm.get_node(name) if pm.hasNode(name) else None
    if node is None:
        raise RuntimeError(f"the JSBSim model declares no property {name!r}")
    return float(node.get_double_value())


def load_airframe(name: str = "aerosonde") -> Airframe:
    """Load `aircraft/<name>/<name>.xml` in JSBSim and return its numbers in SI (cached:
    the same object for the same name, however it is passed)."""
    return _load_airframe(str(name))


@functools.lru_cache(maxsize=None)
def _load_airframe(name: str) -> Airframe:
    fdm = new_fdm(name)
    # Mass properties are assembled by the mass-balance model at initialisation.
    if not fdm.run_ic():
        raise RuntimeError(f"JSBSim run_ic failed for aircraft {name!r}")
    coefs = []
    for node_name in fdm.query_property_catalog("aero/coef/").split("\n"):
        node_name = node_name.strip()
        if not node_name.startswith("aero/coef/"):
            continue
        node_name = node_name.split(" ")[0]
        coefs.append((node_name[len("aero/coef/"):], _read(fdm, node_name)))
    coefs.sort()
    coef = dict(coefs)
    missing = [k for k in _LONGITUDINAL if k not in coef]
    if missing:
        raise RuntimeError(f"airframe {name!r} declares no aero/coef/{missing}")
    return Airframe(
        name=name,
        mass_kg=_read(fdm, "inertia/mass-slugs") * SLUG_KG,
        ixx_kgm2=_read(fdm, "inertia/ixx-slugs_ft2") * SLUGFT2_KGM2,
        iyy_kgm2=_read(fdm, "inertia/iyy-slugs_ft2") * SLUGFT2_KGM2,
        izz_kgm2=_read(fdm, "inertia/izz-slugs_ft2") * SLUGFT2_KGM2,
        ixz_kgm2=-_read(fdm, "inertia/ixz-slugs_ft2") * SLUGFT2_KGM2,
        wing_area_m2=_read(fdm, "metrics/Sw-sqft") * SQFT_M2,
        span_m=_read(fdm, "metrics/bw-ft") * FT_M,
        chord_m=_read(fdm, "metrics/cbarw-ft") * FT_M,
        CL0=coef["CL0"], CLalpha=coef["CLalpha"], CLq=coef["CLq"], CLde=coef["CLde"],
        CDp=coef["CDp"], oswald=coef["oswald"],
        Cm0=coef["Cm0"], Cmalpha=coef["Cmalpha"], Cmq=coef["Cmq"], Cmde=coef["Cmde"],
        # The unit motor gives 1 lbf per unit of fcs/throttle-pos-norm (see aircraft.md).
        thrust_max_n=_read(fdm, "propulsion/thrust-max-lbf") * LBF_N,
        elevator_min_rad=_read(fdm, "ftcbed/elevator/min-rad"),
        elevator_max_rad=_read(fdm, "ftcbed/elevator/max-rad"),
        elevator_rate_max_rad_s=_read(fdm, "ftcbed/elevator/rate-max-rad_sec"),
        elevator_tau_s=_read(fdm, "ftcbed/elevator/tau-sec"),
        CDde=coef["CDde"],
        coefficients=tuple(coefs),
    )


@functools.lru_cache(maxsize=4)
def _atmosphere_fdm(name: str) -> jsbsim.FGFDMExec:
    return new_fdm(name)


def atmosphere_density_kgm3(altitude_m: float, aircraft: str = "aerosonde") -> float:
    """Air density (kg/m^3) of JSBSim's standard atmosphere at `altitude_m` above sea level.

    Read from JSBSim (atmosphere/rho-slugs_ft3 after run_ic at that altitude) so the ideal model
    and the JSBSim plant use the same density. Cached per altitude.
    """
    return _density(float(altitude_m), str(aircraft))


@functools.lru_cache(maxsize=1024)
def _density(altitude_m: float, aircraft: str) -> float:
    fdm = _atmosphere_fdm(aircraft)
    fdm["ic/h-sl-ft"] = float(altitude_m) / FT_M
    fdm["ic/vt-fps"] = 25.0 / FT_M  # any airspeed: the density does not depend on it
    if not fdm.run_ic():
        raise RuntimeError("JSBSim run_ic failed while reading the atmosphere")
    return float(fdm["atmosphere/rho-slugs_ft3"]) * SLUGFT3_KGM3


@functools.lru_cache(maxsize=None)
def wingspan_m(spec: str) -> float:
    """The aircraft's reference span b (m), without trimming (the wind's pitch-rate gust)."""
    ac = resolve_aircraft(spec)
    if ac.native:
        return load_airframe(ac.name).span_m
    return float(ac.new_fdm()["metrics/bw-ft"]) * FT_M
