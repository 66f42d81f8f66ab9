"""The arrays each stage reads and writes, as named bundles: a bundle is a tuple of the State's
(or the point particles') arrays in the order of its names below, taken from the backend's own
arrays (the host State on the CPU, the device arrays on the GPU) and handed to a kernel whole.
Adding an array to a stage is adding its name here (and reading it in the pass body).

The numba types of the bundles, and with them the PTX check's kernel signatures
(backends.cuda.signature), are built from these names and :data:`ARRAY_TYPES`."""

from __future__ import annotations

from numba import types

_V = types.float64[::1]
_M = types.float64[:, ::1]
_I = types.int64[::1]

#: numba type (float64 precision) of every State array a bundle may name
ARRAY_TYPES = {
    **dict.fromkeys(("pos", "vel", "acc", "S", "C", "grad_rho", "ref"), _M),
    **dict.fromkeys(
        ("rho", "u", "T", "h", "m", "e", "dedt", "dudt", "lap_rho", "rho_lr", "drho_dh", "zeta", "chi"), _V
    ),
    **dict.fromkeys(("q_wall", "p_wall", "p_top", "p_solid", "friction", "friction_fluid"), _V),
    "kind": types.int32[::1],
    "pid": _I,
    "pairs": _I,
    "body": _I,
}
#: and of every point-particle array (coffeering.particles.Points)
POINT_ARRAY_TYPES = {
    **dict.fromkeys(("pos", "vel", "u", "grad_rho"), _M),
    **dict.fromkeys(("h", "event_time", "rho_f", "mu_f", "T_f", "diameter", "density", "rho_s", "rho_w"), _V),
    "state": types.int8[::1],
    "pid": _I,
    "liquid": types.boolean[::1],
}

# ---- the bundles of each stage --------------------------------------------------------------
DENSITY_IN = ("pos", "h", "m", "kind")
DENSITY_OUT = ("rho", "rho_lr", "drho_dh", "zeta", "pairs")
#: the state update (T, u, h from rho and e); "e" may be the step's predicted e
STATE = ("rho", "rho_lr", "drho_dh", "e", "u", "T", "h", "m")
GRADIENT_IN = ("pos", "kind", "h", "m", "rho", "T", "drho_dh", "zeta")
GRADIENT_OUT = ("chi", "S", "C", "grad_rho", "lap_rho", "pairs")
#: "vel" may be the step's predicted velocities
RATES_IN = ("pos", "vel", "h", "m", "kind", "rho", "T", "chi", "S", "C")
RATES_OUT = ("acc", "dedt", "dudt", "q_wall", "p_wall", "p_top", "p_solid", "friction", "friction_fluid", "pairs")
FREEZE = ("kind", "acc", "dedt", "q_wall", "p_wall", "p_top")
BUFFER = ("pos", "vel", "h", "m", "kind", "rho", "T", "e", "acc", "dedt")
#: the fluid the point particles sample, and the point arrays the sampling writes (the bundles
#: named POINT_* are point-particle arrays)
SAMPLE_FLUID = ("pos", "vel", "h", "m", "kind", "rho", "T")
POINT_SAMPLE = ("pos", "state", "h", "u", "rho_f", "mu_f", "T_f")
SURFACE_FLUID = ("pos", "m", "kind")
POINT_SURFACE = ("pos", "state", "diameter", "rho_s", "grad_rho", "rho_w")
POINT_UPDATE = (
    "pos", "vel", "state", "event_time", "u", "rho_f", "mu_f", "T_f", "diameter", "density", "pid", "liquid",
    "rho_s", "grad_rho", "rho_w",
)  # fmt: skip
STEP_LIMIT = ("h", "rho", "T", "vel", "acc", "pos", "e", "dedt", "friction", "friction_fluid", "kind")
PIN = ("pos", "vel", "acc", "rho", "kind", "m")
BOOKS = ("kind", "m", "vel", "q_wall", "p_wall", "p_top", "p_solid")
#: the cell grid (not State arrays: Backend grid bundles): lo, length, periodic, csize, ncell,
#: cell_start, hmax
GRID_TYPE = types.Tuple((_V, _V, types.boolean[::1], _V, _I, _I, _V))
#: the rigid bodies the rates pass reads: body, bX, bR, ref (bX, bR the bodies' centres and radii)
BODIES_TYPE = types.Tuple((_I, _M, _V, _M))
#: the box along each axis: lo, length, periodic
BOX_TYPE = types.Tuple((_V, _V, types.boolean[::1]))


def take(arrays, names, **instead) -> tuple:
    """The bundle ``names`` from a mapping of arrays (``instead``: arrays to take in place of some)."""
    return tuple(instead[k] if k in instead else arrays[k] for k in names)


def bundle_type(names, table=None):
    """numba type of the bundle ``names`` (State arrays, or point arrays with POINT_ARRAY_TYPES)."""
    table = ARRAY_TYPES if table is None else table
    return types.Tuple(tuple(table[k] for k in names))
