# A flat 2D liquid film, 3 thick, covering a hydrophilic wall at superheat 0.2, open top: the
# evaporating film of `coffeering validate latent_heat` (2,880 liquid particles).
# The box must be wider than twice the vapour's interaction reach (the default variational range's
# 4 h_v: about 2 x 29 at this vapour density as it heats): hence 60 along the wall.
name: film_2d
dim: 2
case:
  kind: film_on_wall
  dx: 0.25
  width: 60.0
  height: 24.0
  thickness: 3.0
initial:
  temperature: 0.6
  vapour_density:
    ratio: 0.008
wall:
  superheat: 0.2
  wettability: hydrophilic
body:
  gravity: 0.0
run:
  t_end: 1.5
output:
  every_time: 0.05
