# The study's 3D hydrophobic deposition case (superheat 0.1; docs/model.md §6): a drop of D = 8 (a hemisphere)
# on a hydrophobic wall 0.1 hotter than the liquid at T_l = 0.6, vapour at 0.008 rho_l, a 7.5 D box
# with an open top; 8000 point particles of diameter 0.25 and 14 rigid particles (7 of diameter
# 1, 7 of 0.5) of polystyrene, placed at random inside the drop.  ~130,000 particles at dx = 0.25:
# a GPU case (issue 5); on a CPU use it to check a setup (--steps 10).
# The cohesive range is the variational one, each particle's own H = 2 h (docs/model.md §3): the study's
# range with the force the exact gradient of the cohesive energy, so the energy books close (the study's
# adaptive H = 2 h does not close them), and a drop evaporates at superheat 0.1 (the default fixed range's
# does not).  It costs 25.8 s per step here on 2 cores, about 1.6 times adaptive's (docs/validation.md,
# issue-19 table).
name: hydrophobic_0.1
dim: 3
case:
  kind: droplet_on_wall
  dx: 0.25
  diameter: 8.0
  box_factor: 7.5
  height_factor: 7.5
  initial_contact_angle: 180   # a whole sphere resting on the wall (docs/model.md §6): 8000 particles fit in it
initial:
  temperature: 0.6
  rho_liquid: 1.3875
  vapour_density: {ratio: 0.008}
  relax_steps: 500
wall:
  superheat: 0.1
  wettability: hydrophobic
  contact_line:               # contact-angle hysteresis (docs/user-guide.md, "Contact line")
    model: hysteresis
    # the hold (pinning: hold), with which the study runs in docs/validation.md were made; the
    # wettability mechanism (the default since 2026-12-18) has not been run on these cases yet
    pinning: hold
    # receding angle: water on a fluoropolymer (PTFE-like) surface recedes at about 90-100
    # degrees (Extrand & Kumagai 1997, J Colloid Interface Sci 191:378, water on polymers); 95
    # here.  Advancing angle 140: just above the 131 degrees this wall's isothermal drop rests at
    # (validate contact_angle), so the drop spreading from 180 degrees pins as it stops spreading.
    receding_angle: 95
    advancing_angle: 140
numerics:
  long_range: {mode: variational, factor: 2.0}
particles:
  points: {count: 8000, diameter: 0.25, seed: 0}
  rigid:
    - {count: 7, diameter: 1.0}
    - {count: 7, diameter: 0.5}
  seed: 0
body:
  gravity: standard
run:
  t_end: 20.0
  stop_liquid_fraction: 0.05
output:
  every_time: 0.1
