# The sessile-evaporation validation's full case at one superheat (coffeering validate
# sessile_evaporation runs 0.2 and 0.3): the study's resolution (dx = D/13.3, 100 spacings across
# 7.5 D) and h = 2.0 dx, open top, periodic sides.  20 D wide: with h = 2.0 dx the default (variational)
# range's vapour reaches 4 h_v, ~78 as it heats, beyond half of a 10 D box.
name: sessile_evaporation_2d
dim: 2
case:
  kind: droplet_on_wall
  dx: 0.6
  diameter: 8.0
  box_factor: 20.0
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
  t_end: 1.5
output:
  every_time: 0.05
