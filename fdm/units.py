"""Exact unit conversions (definitions), the one place they are written: ftcbed is SI inside
and converts only where it talks to JSBSim (ft, lb, slug) or to a standard written in feet
(MIL-F-8785C turbulence)."""

FT_M = 0.3048                               # 1 ft in m
LB_KG = 0.45359237                          # 1 lb in kg
G0_MPS2 = 9.80665                           # standard gravity, m/s^2
SLUG_KG = LB_KG * G0_MPS2 / FT_M            # 1 slug in kg, 14.593902937...
LBF_N = LB_KG * G0_MPS2                     # 1 lbf in N, 4.4482216152605
SLUGFT2_KGM2 = SLUG_KG * FT_M * FT_M        # 1 slug ft^2 in kg m^2, 1.3558179483...
SQFT_M2 = FT_M * FT_M                       # 1 ft^2 in m^2
SLUGFT3_KGM3 = SLUG_KG / FT_M ** 3          # 1 slug/ft^3 in kg/m^3, 515.3788...
