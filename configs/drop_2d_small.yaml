# A free 2D drop in its vapour, periodic on every side (~1,500 particles; < 1 min on 2 cores).
name: drop_2d_small
dim: 2
case:
  kind: drop
  dx: 0.25          # liquid lattice spacing
  diameter: 8.0
  box_factor: 7.5   # box side = 7.5 D: wider than twice the vapour's interaction reach
initial:
  temperature: 0.6
  rho_liquid: binodal
  vapour_density: binodal
  relax_steps: 400   # isothermal, damped settling of the lattice before t = 0
body:
  gravity: 0.0      # periodic box: no wall to rest on
run:
  steps: 600
output:
  every_steps: 100
