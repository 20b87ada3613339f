"""The paper's longitudinal model in strict-feedback form (5)-(6).

    x1' = f1 + g1 x2 + d1,  x2' = f2 + g2 x3 + d2,  x3' = f3 + g3 u0 + d3

with x = (gamma, alpha, q) in rad, rad, rad/s and u0 the elevator command (rad).
The numbers come from `ModelParams.from_airframe`, i.e. from the aircraft XML;
nothing here holds a coefficient. The terms f_i, g_i of (6) are written once, in
ftcbed.fdm.paper_model (the plants use them as Python); `terms` is that function as a
kernel and `model_at` the tick's call of it on the airframe record.
"""
from __future__ import annotations

from dataclasses import dataclass

from ftcbed.controller.record import record_of
from ftcbed.fdm import paper_model
from ftcbed.fdm.jit import kernel
from ftcbed.fdm.paper_model import G0_MPS2, ModelTerms, model_terms

__all__ = ["ModelParams", "ModelRecord", "ModelTerms", "model_terms", "terms", "model_at"]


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


#: f1, g1, f3, g3 of (6): ftcbed.fdm.paper_model.terms, compiled for the tick
terms = kernel(paper_model.terms)


@kernel
def model_at(m, x1, x2, x3, v, rho, throttle):
    """(6): (f1, g1, f3, g3) at the measured state with the thrust of `throttle`; m: the
    airframe record (ModelParams' fields)."""
    return terms(x1, x2, x3, v, rho, m.thrust_max_n * throttle, m.wing_area_m2, m.mass_kg,
                 m.CL0, m.CLalpha, m.chord_m, m.Cmalpha, m.Cm0, m.Cmq, m.Cmde, m.iyy_kgm2,
                 m.g_mps2)
