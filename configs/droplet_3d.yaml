# A 3D drop (hemisphere, D = 8) on a heated wall in a 7.5 D box: ~15,000 particles at dx = 0.5.
# A few hundred steps on a laptop; the study's resolution (~80,000 particles) is dx ~ 0.3.
name: droplet_3d
dim: 3
case:
  kind: droplet_on_wall
  dx: 0.5
  diameter: 8.0
  box_factor: 7.5
  height_factor: 7.5
initial:
  temperature: 0.6
  rho_liquid: 1.3875
  vapour_density: {ratio: 0.008}
  relax_steps: 200
wall:
  superheat: 0.2
  wettability: hydrophilic
body:
  gravity: standard
run:
  steps: 300
output:
  every_steps: 50
