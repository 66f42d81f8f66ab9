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
P_NORMAL_AXIS = 21  # the wall-normal axis (dim - 1): the axis of the wall and the open top
P_WALL = 22  # 1: a heated no-slip wall at P_WALL_POS (mirror images, docs/model.md §4)
P_WALL_POS = 23  # position of the wall plane on the normal axis
P_WALL_T = 24  # wall temperature T_w
P_WALL_W = 25  # wall-attraction (wettability) factor w: scales the fluid-image cohesion
P_TOP = 26  # 1: an open top at P_TOP_POS with a buffer layer above it (docs/model.md §4)
P_TOP_POS = 27  # position of the open-top plane on the normal axis
P_WALL_R0 = 28  # range of the wall's short repulsion (half the liquid lattice spacing)
P_WALL_D = 29  # its strength D (a squared velocity)
P_TOP_BUFFER = 30  # thickness of the open top's buffer layer
P_TOP_PRESSURE = 31  # > 0: the buffer's density gives this pressure (pressure outlet); 0: zero gradient
P_NOSLIP_BETA = 32  # cap of the no-slip extrapolation factor into rigid bodies (physics.boundary.noslip_factor)
P_LAP_NORM = 33  # factor of the viscous and conduction pair sums (cases.lattice.laplacian_norm; 1: the bare sums)
P_PATTERN = 34  # 1: the wall factor is a patch (wall.pattern) instead of P_WALL_W everywhere
P_PAT_RADIUS = 35  # the patch's radius about its centre, in the wall plane
P_PAT_IN = 36  # the wall factor inside the patch
P_PAT_OUT = 37  # and outside it
P_PAT_WIDTH = 38  # the width of the smooth (tanh) step between them
P_PAT_C0 = 39  # the patch's centre (its normal coordinate unused)
P_PAT_C1 = 40
P_PAT_C2 = 41
N_PAR = 42

LR_ADAPTIVE = 0
LR_FIXED = 1
LR_HYBRID = 2

#: image kinds of a pair loop: the particle's own neighbours, the wall's mirror images
IMG_NONE = 0
IMG_WALL = 1

#: particle kinds (state.kind): the fluid of the box; buffer particles above the open top, whose
#: state is the fluid's at the plane (zero normal gradient) and which are outside the box
KIND_FLUID = 0
KIND_RIGID = 1  # a child particle of a rigid body (coffeering.rigid)
KIND_BUFFER = 2

#: the open top's selections of the exchange (backends.passes.top.top_select; coffeering.boundaries)
TOP_CROSSING, TOP_BUFFERED, TOP_KEPT = 0, 1, 2

#: point particles' states (particles.points: the host's names for them, coffeering.particles)
POINT_SUSPENDED, POINT_DEPOSITED, POINT_ESCAPED = 0, 1, 2
