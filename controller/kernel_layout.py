"""Layout of the arrays the tick kernel (controller/kernels.py: backstepping_tick) works on,
and the integer codes of the parts it can run. Plain numbers, no Numba: the classes
(controller/backstepping.py) build and read the arrays with these indices.
"""
from __future__ import annotations

#: filter laws, the `method` of a dynamic-surface filter in the gains array
FILTER_IMPLICIT_EULER = 0   # fixed-time filter, implicit Euler (the design)
FILTER_FORWARD_EULER = 1    # fixed-time filter, forward Euler (the stiffness demonstration)
FILTER_FIRST_ORDER = 2      # tau xc' = xd - xc, implicit Euler (the fractional law)


# layout of the state array (float64, zeros at reset)
S_STARTED = 0                 # 1.0 after the first tick
S_U_PREV, S_THR_PREV = 1, 2   # the commands that acted over the last period
S_HOLD_I = 3                  # airspeed hold's integrator
S_PRE_X, S_PRE_V, S_PRE_U = 4, 5, 6   # prefilter x1c, x1c', held input
S_OBS_S = 7                   # observer s_i (3)
S_OBS_P = 10                  # p_hat_i (3; NaN for the sign observer)
S_OBS_D = 13                  # d_hat_i (3)
S_OBS_X = 16                  # x_i at the last tick (3)
S_OBS_F = 19                  # drift F_i acting until the next tick (3)
S_OBS_SIGMA = 22              # the sign observer's sigma_i (3)
S_F2 = 25                     # filter 2: xc, xc', y
S_F3 = 28                     # filter 3: xc, xc', y
S_ACT_LAG, S_ACT_POS = 31, 32  # servo model (observer_input actuator_model)
S_X1C, S_X1C_DOT = 33, 34     # diagnostics of the last tick
S_Z = 35                      # z1, z2, z3
S_X2D, S_X3D = 38, 39
S_SIZE = 40

# layout of the gains array (float64, built once at reset)
G_DT = 0
G_MODEL = 1      # S, m, CL0, CLalpha, c, Cmalpha, Cm0, Cmq, Cmde, Iyy, g, thrust_max (12)
G_HOLD = 13      # kp, ki
G_PRE = 15       # second_order (0/1), bandwidth w
G_OBS_KIND = 17  # 0 adaptive (14)-(16), 1 sign
G_USE_OBS = 18   # 0: d_hat = 0 in the laws (ablation)
G_INPUT = 19     # 0 command, 1 actuator_model, 2 surface_sensor
G_OBS = 20       # per channel i: 7 numbers at G_OBS + 7 i (adaptive l1 l2 l3 eps delta a b;
#                   sign k l phi)
G_ACT = 41       # servo tau, rate, min, max, substeps
G_F2 = 46        # filter 2: method, k1, k2, k3, eps (first-order: method, tau, 0, 0, 0)
G_F3 = 51
G_LAW = 56       # 0 proposed, 1 fractional
G_LAW_GAINS = 57  # proposed: k11 k12 k13 eps_z1 kf23 | k21 k22 k23 eps_z2 kf33 | k31 k32 k33 eps_z3
#                   fractional: k11 k12 k13 eps_z1 | k21 k22 k23 eps_z2 | k31 k32 k33 eps_z3 | a b
G_SIZE = 73

INPUT_COMMAND, INPUT_ACTUATOR_MODEL, INPUT_SURFACE_SENSOR = 0, 1, 2
OBS_ADAPTIVE, OBS_SIGN = 0, 1
LAW_PROPOSED, LAW_FRACTIONAL = 0, 1
