"""What one particle does in a pass: the bodies of the loop shells, written once for every
backend, one module per subject (docs/architecture.md: only the loop shells differ).

The CPU backend runs ``for a in prange(n): X_particle(a, ...)``; the CUDA backend runs one thread
per particle, ``a = cuda.grid(1); X_particle(a, ...)``.  Both compile these plain functions with
the physics (:func:`coffeering.physics.compile.compile_physics` puts them in the same namespace),
so the neighbour search, the images and the sums are the same code, and the same order of
summation, on both.

Rules, as for the physics modules: ``math`` and module-level constants only, no numpy, no
allocation (a device function cannot allocate), arrays only as arguments; a function may call
a physics function or another function here by its bare name.

Neighbour search.  The cells a particle must visit are found per axis (the cells whose slab
lies within the reach; on a periodic axis whose stencil would wrap, every cell once, at its
nearest image: axis_list) and visited in the order z, y, x, each cell kept only if the gap
between the particle and the cell's box is below the bound of the pair with the largest h the
cell holds (see the CPU module's doc).  The per-axis lists live in small scratch arrays the
loop shell passes in (NumPy per chunk on the CPU, cuda.local.array per thread on the GPU).
Recomputing the entries inside the loops instead (no scratch at all) was measured 8 % slower
per step on the CPU (2D drop of 23,324 and 3D drop of 49,744 particles).
"""

from . import children, contact_line, density, gradients, integration, neighbours, points, rates, sample, top, virial

#: every module of pass bodies, in the order physics.compile.compile_physics takes them
MODULES = (neighbours, sample, density, gradients, rates, virial, integration, top, contact_line, points, children)
