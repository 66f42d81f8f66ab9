"""Layout of the parameter vector ``par`` handed to every loop shell.

The physics functions take scalars; the loop shells take one float64 array ``par`` and read
the entries below (module-level integers are compile-time constants for numba on the CPU and
on the GPU).  :func:`coffeering.sim.build_params` fills it from a validated Case.
"""

P_ALPHA = 0  # vdW attraction alpha-bar
P_BETA = 1  # vdW co-volume beta-bar
P_KBAR = 2  # gas constant k-bar
P_CV = 3  # heat capacity at constant volume per unit mass
P_ETA_L = 4  # liquid shear viscosity
P_ETA_V = 5  # vapour shear viscosity
P_KAPPA_L = 6  # liquid conductivity
P_KAPPA_V = 7  # vapour conductivity
P_RHO_L_REF = 8  # density at which the liquid transport values apply
P_RHO_V_REF = 9  # density at which the vapour transport values apply
P_KORTEWEG = 10  # Korteweg coefficient K
P_COND_EPS = 11  # conduction guard: r^2 + COND_EPS h^2 in the Cleary–Monaghan denominator
P_LR_MODE = 12  # long-range cohesion range: 0 adaptive, 1 fixed, 2 hybrid
P_LR_FACTOR = 13  # H_ab = factor * h_ab (adaptive)
P_LR_LENGTH = 14  # H for the fixed mode, the floor of H_ab in the hybrid mode
P_T_HOLD = 15  # isothermal temperature (used when P_ISOTHERMAL = 1)
P_ISOTHERMAL = 16  # 1: temperature held at P_T_HOLD
P_GX = 17  # body acceleration
P_GY = 18
P_GZ = 19
P_GRAD_H = 20  # 1: include the grad-h term of the adaptive cohesion
N_PAR = 21

LR_ADAPTIVE = 0
LR_FIXED = 1
LR_HYBRID = 2
