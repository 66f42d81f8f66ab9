# The contact-angle validation's case (coffeering validate contact_angle): an isothermal 2D
# sessile drop, no superheat; change wall.wettability (a factor, or hydrophilic / neutral /
# hydrophobic) and read contact_angle from /droplet in the output.
name: contact_angle_2d
dim: 2
case:
  kind: droplet_on_wall
  dx: 0.5
  diameter: 8.0
  box_factor: 12.5        # the default (variational) range's vapour reaches 4 h_v, ~49 here: the box must be twice that
  height_factor: 3.0
initial:
  temperature: 0.6
  vapour_density: binodal
  relax_steps: 500
thermal:
  isothermal: true
wall:
  superheat: 0.0
  wettability: 1.0
body:
  gravity: 0.0
run:
  steps: 3000
output:
  every_steps: 500
