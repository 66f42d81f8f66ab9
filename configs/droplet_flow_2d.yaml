# The droplet-flow validation's full case: the study's resolution (200 liquid spacings across 7.5 D)
# in a 10 D box (the default range's vapour reaches ~78 as it heats: twice that), h = 2.0 dx, superheat 0.2 (coffeering validate droplet_flow bins the velocity from it).
name: droplet_flow_2d
dim: 2
case:
  kind: droplet_on_wall
  dx: 0.3
  diameter: 8.0
  box_factor: 10.0
  height_factor: 7.5
initial:
  temperature: 0.6
  vapour_density: {ratio: 0.008}
  relax_steps: 500
wall:
  superheat: 0.2
  wettability: neutral      # w = 1: the initial hemisphere is the equilibrium shape
numerics:
  smoothing_factor: 2.0
body:
  gravity: 0.0
run:
  t_end: 0.6
output:
  every_time: 0.02
