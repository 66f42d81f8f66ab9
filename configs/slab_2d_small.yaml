# A flat 2D liquid film in its vapour at T = 0.6, held isothermal (~3,900 particles; < 1 min on 2 cores).
name: slab_2d_small
dim: 2
case:
  kind: slab
  dx: 0.5
  box: [107.0, 108.0]   # lateral > twice the vapour reach; the gap holds bulk vapour
  thickness: 8.0
initial:
  temperature: 0.6
  rho_liquid: binodal
  vapour_density: binodal
  relax_steps: 200   # isothermal, damped settling of the lattice before t = 0
thermal:
  isothermal: true
body:
  gravity: 0.0
run:
  steps: 600
output:
  every_steps: 100
