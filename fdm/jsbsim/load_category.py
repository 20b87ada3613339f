"""Limit manoeuvring load factors of a certification category, and the categories of the
bundled aircraft where the category is documented fact (docs/aircraft.md, "Load limits").

A flight's overload limit (envelope.load_factor_max/min, g, 1 in level flight) comes from the
scenario's own keys, else from its envelope.category, else from BUNDLED_CATEGORIES; an
aircraft in none of them (military, research, unknown, ftcbed's Aerosonde) has no load limit.
The rules and their sources are in docs/scenarios.md ("envelope")."""
from __future__ import annotations

from ftcbed.fdm.units import LB_KG

#: the categories envelope.category accepts
CATEGORIES = ("normal", "utility", "aerobatic", "commuter", "transport", "sailplane")
#: categories whose positive limit load factor depends on the design maximum weight
WEIGHT_DEPENDENT = ("normal", "commuter", "transport")

#: (n_max, n_min / n_max) of the categories with fixed values: former 14 CFR 23.337 (before
#: amendment 23-64; now ASTM F3116 / CS-23 amdt 4 and earlier) utility 4.4 and aerobatic 6.0,
#: negative 0.4 and 0.5 of it; CS-22.337 sailplane (utility) +5.3 / -2.65
_FIXED = {"utility": (4.4, -0.4, "former 14 CFR 23.337(a)(2), (b)(1) utility category"),
          "aerobatic": (6.0, -0.5, "former 14 CFR 23.337(a)(3), (b)(2) aerobatic category"),
          "sailplane": (5.3, -0.5, "CS-22.337 utility category (sailplane)")}

#: bundled aircraft (JSBSim model name) -> (category, design maximum take-off weight lbf);
#: each a documented certification basis and MTOW (docs/aircraft.md, "Load limits")
BUNDLED_CATEGORIES: dict[str, tuple[str, float | None]] = {
    "737": ("transport", 139500.0), "787-8": ("transport", 502500.0),
    "A320": ("transport", 169756.0), "B747": ("transport", 833000.0),
    "MD11": ("transport", 630500.0), "global5000": ("transport", 92500.0),
    "fokker100": ("transport", 98000.0), "fokker50": ("transport", 45900.0),
    "c172p": ("normal", 2400.0), "c172r": ("normal", 2450.0), "c172x": ("normal", 2450.0),
    "c182": ("normal", 3100.0), "pa28": ("normal", 2550.0),
    "sgs126": ("sailplane", None), "sgs233": ("sailplane", None),
}


def limit_load_factors(category: str, design_weight_lbf: float | None = None
                       ) -> tuple[float, float, str]:
    """(n_max, n_min in g, the rule) of a category. normal and commuter (former 14 CFR
    23.337(a)(1), (b)(1)): n = 2.1 + 24000 / (W + 10000), need not exceed 3.8, negative
    0.4 n; transport (14 CFR 25.337(b), (c)(1)): the same formula, at least 2.5 and at most
    3.8, negative -1.0; W the design maximum take-off weight (lbf), required for these
    three. The others fixed (_FIXED). ValueError names what is missing."""
    if category in _FIXED:
        n, neg, rule = _FIXED[category]
        return n, neg * n, rule
    if category not in WEIGHT_DEPENDENT:
        raise ValueError(f"envelope.category: {category!r} is not one of {list(CATEGORIES)}")
    if design_weight_lbf is None:
        raise ValueError(f"envelope.category: {category} needs envelope.design_weight_kg (its "
                         "limit load factor depends on the design maximum weight)")
    n = 2.1 + 24000.0 / (design_weight_lbf + 10000.0)
    w = f"at a design weight of {design_weight_lbf:.0f} lbf"
    if category == "transport":
        return min(max(n, 2.5), 3.8), -1.0, f"14 CFR 25.337 transport category {w}"
    n = min(n, 3.8)
    return n, -0.4 * n, f"former 14 CFR 23.337(a)(1) {category} category {w}"


def aircraft_load_factors(model: str | None, category: str | None = None,
                          design_weight_kg: float | None = None
                          ) -> tuple[float, float, str] | None:
    """The limit load factors of an aircraft: the scenario's category (and design weight,
    else the table's) when given, else its BUNDLED_CATEGORIES entry (model: the bundled
    JSBSim model name, None for any other aircraft), else None (no limit)."""
    entry = BUNDLED_CATEGORIES.get(model) if model is not None else None
    if category is None:
        if entry is None:
            return None
        category = entry[0]
    w_lbf: float | None
    if design_weight_kg is not None:
        w_lbf = design_weight_kg / LB_KG      # a mass in kg is a weight in lbf / LB_KG
    else:
        w_lbf = entry[1] if entry is not None and entry[0] == category else None
    return limit_load_factors(category, w_lbf)
