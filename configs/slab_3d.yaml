# A 3D liquid film in its vapour at T = 0.8, isothermal (coarse).
name: slab_3d
dim: 3
case:
  kind: slab
  dx: 0.5
  box: [28.0, 28.0, 52.0]   # lateral > twice the default range's vapour reach (4 h_v)
  thickness: 8.0
initial:
  temperature: 0.8
  rho_liquid: binodal
  vapour_density: binodal
thermal:
  isothermal: true
body:
  gravity: 0.0
run:
  steps: 1000
output:
  every_steps: 100
