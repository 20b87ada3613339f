"""Controller selection: the scenario's `controller:` section and the controller registry.

`ControllerSpec` is the schema of that section; the built-in laws are entries of
`ftcbed.registry.CONTROLLERS`, registered like plug-ins (a factory `law(setup, params)`
with its `Params` dataclass, read from the section's keys of the same names), and
`build_controller(spec, setup)` turns a spec into a `controller.base.Controller` at the
scenario's control period.

Built-in laws (docs/baselines.md): proposed (the paper's law (30), (36), (43) with filters
(37), (44); `gains:` (54)), fractional (fixed-time DSC backstepping with fractional powers,
ref. [21] class; `fractional:`), pid (cascaded gamma -> pitch -> elevator; `pid:`).
observer_kind pairs the backstepping laws with an observer: adaptive (the paper's
(14)-(16), `observer:`, default), sign (ref. [31] class, `sign_observer:`) or none
(d_hat = 0; the old `use_observer: false`). observer_input says what elevator the
observer's channel 3 uses: command (default), actuator_model or surface_sensor
(docs/baselines.md, section 5).

controller.lateral (optional; absent: the plant's own lateral hold flies aileron and rudder):
`{name: hold | "module:Class", params: {...}}`, a lateral law of `ftcbed.registry.
LATERAL_LAWS` flown with the longitudinal law (ftcbed.controller.lateral.FullAxis); the
built-in `hold` is the bank/heading hold with yaw damper (params: LateralGains).

Plug-ins: `name: "module:Class"` (or an entry-point name of the group
`ftcbed.controllers`) with `params: {...}` checked through the class's `Params` dataclass;
built as `Class(setup, params)` (params None when it declares no Params). docs/extending.md.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Literal, get_type_hints

from ftcbed.controller.actuator_model import ActuatorParams
from ftcbed.controller.airspeed_hold import AirspeedHoldGains
from ftcbed.controller.base import ControllerSetup
from ftcbed.controller.fractional import FractionalConfig, FractionalController, FractionalGains
from ftcbed.controller.lateral import FullAxis, LateralHold
from ftcbed.controller.observer import ObserverGains
from ftcbed.controller.pid import PidConfig, PidController, PidGains
from ftcbed.controller.proposed import ProposedConfig, ProposedController, ProposedGains
from ftcbed.controller.sign_observer import SignObserverGains
from ftcbed.registry import (CONTROLLERS, LATERAL_LAWS, PLUGIN, Entry, RegistryError,  # noqa: F401
                             entry_of)

OBSERVER_KINDS = ("adaptive", "sign", "none")
BUILTIN_LAWS = ("proposed", "fractional", "pid")     # registered at the end of this module


@dataclass(frozen=True, slots=True)
class LateralSpec:
    """The lateral law a controller flies with: a LATERAL_LAWS name (`hold`) or a plug-in
    'module:Class', and its params (checked through the law's Params dataclass)."""

    name: str = "hold"
    params: Any = None

    def __post_init__(self):
        if not LATERAL_LAWS.is_known_form(self.name):
            raise ValueError(f"name: unknown lateral law {self.name!r} (built-in: "
                             f"{', '.join(LATERAL_LAWS.builtin_names())}; or a plug-in "
                             "'module:Class')")


class ControllerSpecBase:
    """What every `ControllerSpec` has besides the sections (the class itself is derived from
    the registry at the end of this module: `derive_controller_spec`).

    name: a built-in law or a plug-in 'module:Class'; params: a plug-in law's Params (from
    `params:`); lateral: the lateral law. The sections: every field of every built-in law's
    Params (`gains`, `observer`, `pid`, ...; a section of the same name in two laws is one
    section), each converted and checked through its type as a plug-in's `params` are; the
    law that flies builds its Params from the sections of its fields (`law_params`)."""

    __slots__ = ()
    name: str
    params: Any
    lateral: LateralSpec | None

    if TYPE_CHECKING:        # what the derived dataclass adds, as the type checker sees it
        __dataclass_fields__: ClassVar[dict[str, dataclasses.Field[Any]]]

        def __getattr__(self, section: str) -> Any: ...

    def __post_init__(self):
        if not CONTROLLERS.is_known_form(self.name):
            close = difflib.get_close_matches(self.name, CONTROLLERS.builtin_names(), 1, 0.6)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(f"name: unknown {self.name!r}{hint} (built-in: "
                             f"{', '.join(CONTROLLERS.builtin_names())}; or a plug-in "
                             "'module:Class')")
        if self.is_plugin:
            return
        own = {f.name for f in dataclasses.fields(CONTROLLERS.get(self.name).spec)}
        if self.observer_kind == "sign" and "observer_kind" not in own:
            raise ValueError(f"observer_kind: the {self.name} law uses no disturbance observer")
        if self.observer_input != "command" and "observer_input" not in own:
            raise ValueError(f"observer_input: only for the observer-based laws, not "
                             f"{self.name!r}")
        if self.params is not None:
            raise ValueError(f"params: the built-in law {self.name!r} takes its parameters in "
                             f"its own sections ({', '.join(sorted(own))}), not in params")
        self.law_params()          # its Params' own checks, at the key they name

    @property
    def is_plugin(self) -> bool:
        return self.name not in CONTROLLERS.builtin_names()

    @property
    def effective_observer_kind(self) -> str:
        """observer_kind with the legacy use_observer: false folded in."""
        return "none" if not self.use_observer else self.observer_kind

    def law_params(self):
        """The Params of the law that flies: a built-in law's from the sections of this spec
        named like its Params fields (gains, observer, pid, ...), a plug-in's `params`."""
        entry = CONTROLLERS.get(self.name)
        if entry.builtin:
            return entry.spec(**{f.name: getattr(self, f.name)
                                 for f in dataclasses.fields(entry.spec)})
        return self.params

    def parameters(self) -> dict:
        """The parameters of the law that flies (for the record's meta)."""
        p = self.law_params()
        if hasattr(p, "meta"):
            out = p.meta()
        else:
            out = dataclasses.asdict(p) if dataclasses.is_dataclass(p) else (p or {})
        if self.lateral is not None:
            lp = self.lateral.params
            out = {**out, "lateral": {"name": self.lateral.name, "params": (
                dataclasses.asdict(lp) if dataclasses.is_dataclass(lp) else lp)}}
        return out

    def fixed_time_bound_s(self) -> float | None:
        """The law's fixed-time settling bound, s, for a built-in law whose Params give one
        (`fixed_time_bound_s()`: the proposed law's Theorem 12), else None."""
        if self.is_plugin:
            return None
        bound = getattr(self.law_params(), "fixed_time_bound_s", None)
        return bound() if bound is not None else None


def derive_controller_spec(registry=CONTROLLERS) -> type:
    """The `controller:` section's dataclass: name, then every field of the built-in laws'
    Params in registration order (a field two laws share must have the same type and
    default), then params and lateral; methods and checks from ControllerSpecBase."""
    sections: dict[str, tuple] = {}
    for law in registry.builtin_names():
        spec = registry.get(law).spec
        hints = get_type_hints(spec)
        for f in dataclasses.fields(spec):
            default = (field(default_factory=f.default_factory)
                       if f.default_factory is not dataclasses.MISSING else field(default=f.default))
            got = sections.get(f.name)
            if got is not None:
                same_default = (got[2].default_factory is f.default_factory
                                if f.default_factory is not dataclasses.MISSING
                                else got[2].default == f.default)
                if got[1] != hints[f.name] or not same_default:
                    raise TypeError(f"controller section {f.name!r}: the laws {got[0]!r} and "
                                    f"{law!r} declare it differently")
                continue
            sections[f.name] = (law, hints[f.name], default)
    fields: list[tuple[str, Any, Any]] = [("name", str, field(default="proposed"))]
    fields += [(n, tp, d) for n, (_, tp, d) in sections.items()]
    fields += [("params", Any, field(default=None)),
               ("lateral", LateralSpec | None, field(default=None))]
    cls = dataclasses.make_dataclass("ControllerSpec", fields, bases=(ControllerSpecBase,),
                                     frozen=True, slots=True)
    cls.__module__ = __name__
    cls.__doc__ = ("Which controller flies, with gain overrides (proposed defaults: the "
                   "paper's (54); fractional and pid defaults: tuned by "
                   "bench/tune_baselines.py); `params` for a plug-in law. Derived from the "
                   "registry: ControllerSpecBase.")
    return cls


def resolve_params(entry: Entry, raw, convert) -> Any:
    """A plug-in's params: converted through entry.spec by `convert(spec_cls, raw)` (the
    strict schema converter, so errors carry file:line), or None."""
    if entry.spec is None:
        if raw not in (None, {}):
            raise RegistryError(f"{entry.name} declares no Params dataclass: it takes no params")
        return None
    return convert(entry.spec, raw or {})


def build_controller(spec: ControllerSpec, setup: ControllerSetup):
    """The controller of `spec` at setup.period_s (built-in or plug-in). RegistryError /
    ValueError for a plug-in that cannot be built or does not meet the protocol."""
    ctrl = _build_longitudinal(spec, setup)
    if spec.lateral is None:
        return ctrl
    return FullAxis(ctrl, build_lateral(spec.lateral, setup))


def build_lateral(spec: LateralSpec, setup: ControllerSetup):
    """The lateral law of `spec` (built-in or plug-in) as Class(setup, params); params a
    dict is converted through the law's Params dataclass."""
    entry = LATERAL_LAWS.get(spec.name)
    cls = entry.load()
    params = spec.params
    pcls = getattr(cls, "Params", None)
    if isinstance(params, dict):
        if pcls is None:
            raise RegistryError(f"lateral law {spec.name} declares no Params: it takes no params")
        try:
            params = pcls(**params)
        except TypeError as e:
            raise ValueError(f"controller.lateral.params: {e}") from None
    try:
        law = cls(setup, params)
    except (RegistryError, ValueError):
        raise
    except Exception as e:
        raise RegistryError(f"lateral law {spec.name}({type(e).__name__}): {e}") from None
    for attr in ("reset", "update"):
        if not callable(getattr(law, attr, None)):
            raise RegistryError(f"lateral law {spec.name} has no {attr}() (ftcbed.controller."
                                "lateral: reset(), update(t_s, obs, reference) -> "
                                "(aileron_cmd_rad, rudder_cmd_rad))")
    return law


def _build_longitudinal(spec: ControllerSpec, setup: ControllerSetup):
    """The longitudinal law of `spec` at setup.period_s, built as entry.factory(setup,
    params) for built-in and plug-in laws alike. RegistryError / ValueError for a law that
    cannot be built, does not meet the protocol or was built for another period."""
    entry = CONTROLLERS.get(spec.name)
    params = spec.law_params()
    if params is not None and entry.spec is not None and not isinstance(params, entry.spec):
        params = entry.spec(**params) if isinstance(params, dict) else params
    ctrl = entry.build("controller", setup, params)
    per = getattr(ctrl, "period_s", None)
    if not isinstance(per, (int, float)) or abs(per - setup.period_s) > 1e-9 * setup.period_s:
        raise RegistryError(f"{spec.name} was built for a {per!r} s period, the control "
                            f"period is {setup.period_s:g} s (period_s must be setup.period_s)")
    return ctrl


# ------------------------------------------------------------------ the built-in laws
# Each is a factory `law(setup, params)` with its `Params` dataclass and `capabilities`,
# registered through ftcbed.registry.entry_of exactly as a plug-in class is.

def _observer_meta(p) -> dict:
    """The observer part of a backstepping law's meta: the kind and its gains."""
    kind = p.effective_observer_kind
    out = {}
    if kind == "adaptive":
        out["observer"] = dataclasses.asdict(p.observer)
    elif kind == "sign":
        out["sign_observer"] = dataclasses.asdict(p.sign_observer)
    return out


@dataclass(frozen=True)
class _BacksteppingParams:
    """What the observer-based laws share: the observer (kind, gains, input elevator) and
    the airspeed hold (the scenario's controller sections of these names)."""

    observer_kind: Literal["adaptive", "sign", "none"] = "adaptive"
    use_observer: bool = True
    observer: ObserverGains = field(default_factory=ObserverGains)
    sign_observer: SignObserverGains = field(default_factory=SignObserverGains)
    observer_input: Literal["command", "actuator_model", "surface_sensor"] = "command"
    airspeed_hold: AirspeedHoldGains = field(default_factory=AirspeedHoldGains)

    def __post_init__(self):
        if self.observer_kind not in OBSERVER_KINDS:
            raise ValueError(f"observer_kind: unknown {self.observer_kind!r} "
                             f"({', '.join(OBSERVER_KINDS)})")
        if not self.use_observer and self.observer_kind == "sign":
            raise ValueError("use_observer: false contradicts observer_kind 'sign' "
                             "(use observer_kind: none)")

    @property
    def effective_observer_kind(self) -> str:
        """observer_kind with the legacy use_observer: false folded in."""
        return "none" if not self.use_observer else self.observer_kind


@dataclass(frozen=True)
class ProposedParams(_BacksteppingParams):
    """The proposed law's parameters; `gains` are (54) by default."""

    gains: ProposedGains = field(default_factory=ProposedGains)

    def fixed_time_bound_s(self) -> float:
        """Theorem 12's settling bound of the gains, s."""
        return self.gains.fixed_time_bound_s()

    def meta(self) -> dict:
        return {"observer_kind": self.effective_observer_kind,
                "observer_input": self.observer_input, "gains": dataclasses.asdict(self.gains),
                **_observer_meta(self), "airspeed_hold": dataclasses.asdict(self.airspeed_hold)}


@dataclass(frozen=True)
class FractionalParams(_BacksteppingParams):
    """The fractional-power baseline's parameters (bench/tune_baselines.py defaults)."""

    fractional: FractionalGains = field(default_factory=FractionalGains)

    def meta(self) -> dict:
        return {"observer_kind": self.effective_observer_kind,
                "observer_input": self.observer_input,
                "fractional": dataclasses.asdict(self.fractional), **_observer_meta(self),
                "airspeed_hold": dataclasses.asdict(self.airspeed_hold)}


@dataclass(frozen=True)
class PidParams:
    """The PID autopilot's parameters (bench/tune_baselines.py defaults)."""

    pid: PidGains = field(default_factory=PidGains)
    airspeed_hold: AirspeedHoldGains = field(default_factory=AirspeedHoldGains)

    def meta(self) -> dict:
        return {"pid": dataclasses.asdict(self.pid),
                "airspeed_hold": dataclasses.asdict(self.airspeed_hold)}


def _actuator(p: _BacksteppingParams, setup: ControllerSetup):
    """The servo model's numbers for observer_input: actuator_model (else None)."""
    if p.observer_input != "actuator_model":
        return None
    if not (math.isfinite(setup.elevator_tau_s) and math.isfinite(setup.elevator_rate_max_rad_s)):
        raise ValueError("observer_input: actuator_model needs the aircraft's elevator servo "
                         "(tau, rate limit), and this setup has none")
    return ActuatorParams(setup.elevator_tau_s, setup.elevator_rate_max_rad_s,
                          setup.elevator_min_rad, setup.elevator_max_rad)


def proposed(setup: ControllerSetup, params: ProposedParams):
    """the paper's observer + fixed-time dynamic-surface backstepping"""
    p = params if params is not None else ProposedParams()
    kind = p.effective_observer_kind
    cfg = ProposedConfig(gains=p.gains, observer=p.observer, prefilter=setup.prefilter,
                         prefilter_bandwidth_rad_s=setup.prefilter_bandwidth_rad_s,
                         airspeed_hold=p.airspeed_hold, use_observer=kind != "none",
                         observer_input=p.observer_input, actuator=_actuator(p, setup))
    observer = p.sign_observer if kind == "sign" else None
    return ProposedController(setup.model, cfg, setup.period_s, observer=observer)


proposed.Params = ProposedParams
proposed.capabilities = frozenset({"observer", "fixed_time_bound", "model_based"})
_BACKSTEPPING_DIAGNOSTICS = frozenset({"gamma_ref_rad", "gamma_ref_dot_rad_s", "d_hat", "p_hat",
                                       "z", "y", "x2d_rad", "x3d_rad_s"})
proposed.diagnostics_fields = _BACKSTEPPING_DIAGNOSTICS


def fractional(setup: ControllerSetup, params: FractionalParams):
    """fixed-time backstepping with fractional powers (ref. [21] class)"""
    p = params if params is not None else FractionalParams()
    cfg = FractionalConfig(gains=p.fractional, observer_kind=p.effective_observer_kind,
                           observer=p.observer, sign_observer=p.sign_observer,
                           prefilter=setup.prefilter,
                           prefilter_bandwidth_rad_s=setup.prefilter_bandwidth_rad_s,
                           airspeed_hold=p.airspeed_hold,
                           observer_input=p.observer_input, actuator=_actuator(p, setup))
    return FractionalController(setup.model, cfg, setup.period_s)


fractional.Params = FractionalParams
fractional.capabilities = frozenset({"observer", "model_based"})
fractional.diagnostics_fields = _BACKSTEPPING_DIAGNOSTICS


def pid(setup: ControllerSetup, params: PidParams):
    """cascaded gamma -> pitch -> elevator PID"""
    p = params if params is not None else PidParams()
    cfg = PidConfig(gains=p.pid, prefilter=setup.prefilter,
                    prefilter_bandwidth_rad_s=setup.prefilter_bandwidth_rad_s,
                    airspeed_hold=p.airspeed_hold)
    return PidController(setup.elevator_min_rad, setup.elevator_max_rad, setup.model.Cmde, cfg,
                         setup.period_s)


pid.Params = PidParams
pid.capabilities = frozenset()
pid.diagnostics_fields = frozenset({"gamma_ref_rad", "gamma_ref_dot_rad_s", "z"})

for _name, _law in zip(BUILTIN_LAWS, (proposed, fractional, pid)):
    CONTROLLERS.register(entry_of(_name, _law, builtin=True))
CONTROLLER_NAMES = CONTROLLERS.builtin_names()
if TYPE_CHECKING:
    ControllerSpec = ControllerSpecBase      # for the type checker: the sections are Any
else:
    #: the `controller:` section, its sections derived from the built-in laws' Params
    ControllerSpec = derive_controller_spec()
# the built-in lateral law, registered as a plug-in lateral law is (its class, Params)
LATERAL_LAWS.register(entry_of("hold", LateralHold, builtin=True))
