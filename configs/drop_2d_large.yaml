# A larger free 2D drop (~20,000 particles): the benchmark's standard 2D case.
name: drop_2d_large
dim: 2
case:
  kind: drop
  dx: 0.0625
  diameter: 8.0
  box_factor: 7.5
initial:
  temperature: 0.6
  rho_liquid: binodal
  vapour_density: binodal
body:
  gravity: 0.0
run:
  t_end: 0.5
output:
  every_time: 0.025
