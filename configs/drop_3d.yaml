# A free 3D drop (~50,000 particles): the benchmark's standard 3D case.
name: drop_3d
dim: 3
case:
  kind: drop
  dx: 0.25
  diameter: 8.0
  box_factor: 4.5
initial:
  temperature: 0.6
  rho_liquid: binodal
  vapour_density: binodal
body:
  gravity: 0.0
run:
  steps: 200
output:
  every_steps: 20
