"""The parameters every loop shell reads, as one named record (:class:`Params`), and the constants
shared by the host and the compiled code.

The physics functions take scalars; the loop shells take one :class:`Params` record ``par`` and
read its fields by name.  :func:`coffeering.sim.build_params` fills it from a validated Case.
Module-level integers below are compile-time constants for numba on the CPU and on the GPU.
"""

from typing import NamedTuple

import numpy as np


class Params(NamedTuple):
    """Everything the loop shells read besides the arrays, by name (``par.wall_pos``), typed
    (flags are booleans, modes and axes integers).  numba passes a NamedTuple whole: a struct on
    the CPU, kernel arguments on the GPU.  One flat record, its fields grouped by the case file's
    sections (:data:`SECTIONS`): numba's parallel loops take a tuple argument one level deep
    (a record of records fails to compile in a prange shell: 'scalar type ... given for non
    scalar argument', numba 0.68).  Immutable: a change is a new record (:func:`replace`)."""

    # fluid: the material constants
    alpha: float  # vdW attraction alpha-bar
    beta: float  # vdW co-volume beta-bar
    kbar: float  # gas constant k-bar
    cv: float  # heat capacity at constant volume per unit mass
    eta_l: float  # liquid shear viscosity
    eta_v: float  # vapour shear viscosity
    kappa_l: float  # liquid conductivity
    kappa_v: float  # vapour conductivity
    rho_l_ref: float  # density at which the liquid transport values apply
    rho_v_ref: float  # density at which the vapour transport values apply
    korteweg: float  # Korteweg coefficient K
    # numerics
    cond_eps: float  # conduction guard: r^2 + cond_eps h^2 in the Cleary–Monaghan denominator
    lap_norm: float  # factor of the viscous and conduction pair sums (cases.lattice.laplacian_norm; 1: the bare sums)
    noslip_beta: float  # cap of the no-slip extrapolation factor into rigid bodies (physics.boundary.noslip_factor)
    # numerics.long_range: the cohesive sum's range
    lr_mode: int  # LR_ADAPTIVE, LR_FIXED, LR_HYBRID or LR_VARIATIONAL
    lr_factor: float  # H_ab = factor * h_ab (adaptive)
    lr_length: float  # H of the fixed mode, the floor of H_ab in the hybrid mode
    grad_h: bool  # include the grad-h term of the adaptive cohesion
    # thermal
    isothermal: bool  # the temperature is held at t_hold
    t_hold: float
    # body: the body acceleration (gravity) per axis
    gx: float
    gy: float
    gz: float
    # wall: the heated no-slip wall (docs/model.md §4) and its wettability patch (wall.pattern)
    normal_axis: int  # the wall-normal axis (dim - 1): the axis of the wall and of the open top
    wall_on: bool  # a wall at wall_pos (mirror images)
    wall_pos: float
    wall_t: float  # wall temperature T_w
    wall_w: float  # wall-attraction (wettability) factor: scales the fluid-image cohesion
    wall_r0: float  # range of the wall's short repulsion (half the liquid lattice spacing)
    wall_d: float  # its strength D (a squared velocity)
    pattern: bool  # the wall factor is a patch instead of wall_w everywhere
    pat_radius: float  # the patch's radius about its centre, in the wall plane
    pat_in: float  # the wall factor inside the patch
    pat_out: float  # and outside it
    pat_width: float  # the width of the smooth (tanh) step between them
    pat_c0: float  # the patch's centre (its normal coordinate unused)
    pat_c1: float
    pat_c2: float
    # top: the open top (docs/model.md §4)
    top_on: bool  # an open top at top_pos with a buffer layer above it
    top_pos: float
    top_buffer: float  # thickness of the buffer layer
    top_pressure: float  # > 0: the buffer's density gives this pressure (pressure outlet); 0: zero gradient


#: the case file's section each field belongs to (checkpoints store the fields grouped so)
SECTIONS = {
    "fluid": (
        "alpha", "beta", "kbar", "cv", "eta_l", "eta_v", "kappa_l", "kappa_v", "rho_l_ref", "rho_v_ref", "korteweg",
    ),
    "numerics": ("cond_eps", "lap_norm", "noslip_beta", "lr_mode", "lr_factor", "lr_length", "grad_h"),
    "thermal": ("isothermal", "t_hold"),
    "body": ("gx", "gy", "gz"),
    "wall": (
        "normal_axis", "wall_on", "wall_pos", "wall_t", "wall_w", "wall_r0", "wall_d", "pattern",
        "pat_radius", "pat_in", "pat_out", "pat_width", "pat_c0", "pat_c1", "pat_c2",
    ),
    "top": ("top_on", "top_pos", "top_buffer", "top_pressure"),
}  # fmt: skip


def make_params(**fields) -> Params:
    """A Params record, every field converted to its annotated type (numba types a record by its
    fields' types: one compiled version whatever the values); fields left out are 0 / False."""
    unknown = set(fields) - set(Params._fields)
    if unknown:
        raise KeyError(f"Params has no field {', '.join(sorted(unknown))}")
    return Params(**{k: t(fields.get(k, 0)) for k, t in Params.__annotations__.items()})


def replace(par: Params, **fields) -> Params:
    """par with some fields changed (types kept)."""
    return make_params(**{**par._asdict(), **fields})


def as_sections(par: Params) -> dict:
    """{section: {field: value}} (checkpoints store the record so)."""
    return {sec: {k: getattr(par, k) for k in names} for sec, names in SECTIONS.items()}


def from_sections(data: dict) -> Params:
    return make_params(**{k: v for sec in data.values() for k, v in sec.items()})


def gravity(par: Params):
    """The body acceleration as a 3-vector."""
    return np.array([par.gx, par.gy, par.gz])


#: where each field stood in the parameter vector of the checkpoints written before the record
#: (they hold it as /par; from_legacy_vector reads them)
LEGACY_VECTOR = (
    "alpha beta kbar cv eta_l eta_v kappa_l kappa_v rho_l_ref rho_v_ref korteweg cond_eps lr_mode lr_factor "
    "lr_length t_hold isothermal gx gy gz grad_h normal_axis wall_on wall_pos wall_t wall_w top_on top_pos "
    "wall_r0 wall_d top_buffer top_pressure noslip_beta lap_norm pattern pat_radius pat_in pat_out pat_width "
    "pat_c0 pat_c1 pat_c2"
).split()


def from_legacy_vector(vec) -> Params:
    """Params from the old parameter vector (its flags were 1.0 / 0.0, tested as > 0.5)."""
    if len(vec) != len(LEGACY_VECTOR):
        raise ValueError(f"a parameter vector of {len(vec)} entries (the last layout had {len(LEGACY_VECTOR)})")
    kinds = Params.__annotations__
    return make_params(**{k: (v > 0.5 if kinds[k] is bool else v) for k, v in zip(LEGACY_VECTOR, vec, strict=True)})


LR_ADAPTIVE = 0
LR_FIXED = 1
LR_HYBRID = 2
#: each particle's own range H_a = factor h_a with h_a its gather smoothing length, the force the
#: exact gradient of the cohesive energy (physics.pairs.cohesion_variational_pair)
LR_VARIATIONAL = 3
#: the config's names of the modes (numerics.long_range.mode)
LR_MODES = {"adaptive": LR_ADAPTIVE, "fixed": LR_FIXED, "hybrid": LR_HYBRID, "variational": LR_VARIATIONAL}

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
