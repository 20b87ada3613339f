"""The paper's longitudinal model in strict-feedback form (5)-(6).

    x1' = f1 + g1 x2 + d1,  x2' = f2 + g2 x3 + d2,  x3' = f3 + g3 u0 + d3

with x = (gamma, alpha, q) in rad, rad, rad/s and u0 the elevator command (rad).
The numbers come from `ModelParams.from_airframe`, i.e. from the aircraft XML;
nothing here holds a coefficient.
"""
from __future__ import annotations

from dataclasses import dataclass

from ftcbed.controller.record import record_of
from ftcbed.fdm.paper_model import G0_MPS2  # noqa: E402


@dataclass(frozen=True, slots=True)
class ModelParams:
    """Airframe numbers the paper's model uses (SI, coefficients per rad)."""

    mass_kg: float
    iyy_kgm2: float
    wing_area_m2: float
    chord_m: float
    CL0: float
    CLalpha: float
    Cm0: float
    Cmalpha: float
    Cmq: float
    Cmde: float
    thrust_max_n: float
    g_mps2: float = G0_MPS2

    @classmethod
    def from_airframe(cls, af) -> "ModelParams":
        """Take the fields of an `ftcbed.fdm.jsbsim.airframe.Airframe` (duck-typed: no fdm import)."""
        return cls(
            mass_kg=af.mass_kg, iyy_kgm2=af.iyy_kgm2, wing_area_m2=af.wing_area_m2,
            chord_m=af.chord_m, CL0=af.CL0, CLalpha=af.CLalpha, Cm0=af.Cm0,
            Cmalpha=af.Cmalpha, Cmq=af.Cmq, Cmde=af.Cmde, thrust_max_n=af.thrust_max_n,
        )


#: the airframe numbers as the kernels read them (ModelParams' fields)
ModelRecord = record_of(ModelParams, name="ModelRecord")


# the f_i, g_i of (6) are written once, in fdm/paper_model.py (the plants' d_true uses them too)
from ftcbed.fdm.paper_model import ModelTerms, model_terms  # noqa: E402,F401
