# A 2D drop on a heated wall: the study's droplet-on-wall case (docs/model.md §6) at a laptop size.
# 15 D box (the study's is 7.5 D: the default variational range's vapour reaches 4 h_v, ~58 at this
# vapour density, and the periodic box must be twice that), periodic sides, open top with a buffer layer.
name: droplet_2d
dim: 2
case:
  kind: droplet_on_wall
  dx: 0.5                 # liquid lattice spacing
  diameter: 8.0           # drop diameter D
  box_factor: 15.0        # box width = 15 D
  height_factor: 7.5      # wall to open top = 7.5 D
  initial_contact_angle: 90
initial:
  temperature: 0.6        # T_l
  rho_liquid: 1.3875
  vapour_density: {ratio: 0.008}   # the study's undersaturated vapour
  relax_steps: 500        # isothermal, damped settling before t = 0
wall:
  superheat: 0.2          # T_w = T_l + 0.2 (0.1 heats the drop to T_w without evaporating it in this model)
  wettability: hydrophilic
top:
  pressure: zero_gradient
body:
  gravity: standard
run:
  t_end: 0.6
output:
  every_time: 0.05
