# 2D counterpart of the study's superheat-0.3 deposition case (docs/model.md §6): a drop of D = 8 on a
# hydrophilic wall 0.3 hotter, point particles of diameter 0.25 (polystyrene) and four rigid discs placed at random
# inside it, run to the end of evaporation (liquid under 5 % of its initial volume).
# At dx = 0.25 (the 3D cases' resolution; at 0.5 the drop held ~100 liquid particles, too coarse
# for a contact line).  The cohesive range is the variational one, each particle's own H = 2 h (docs/model.md
# §3): the study's range, with the force the exact gradient of the cohesive energy, so the energy books
# close, where the study's adaptive H = 2 h missed by 12-15 % of the wall heat; a drop evaporates at
# superheat 0.1, where the default fixed range's stops; with factor 1.5 it evaporates about 4 times slower
# (docs/validation.md, issue-19 table).  It reaches 4 h of the vapour (~40 here), so the box is 16 D wide.
name: superheat_0.3_2d
dim: 2
case:
  kind: droplet_on_wall
  dx: 0.25
  diameter: 8.0
  box_factor: 16.0
  height_factor: 3.0
  initial_contact_angle: 180   # a whole drop resting on the wall, as the 3D cases start
initial:
  temperature: 0.6
  rho_liquid: 1.3875
  vapour_density: {ratio: 0.008}
  relax_steps: 500
wall:
  superheat: 0.3
  wettability: hydrophilic
  contact_line:               # contact-angle hysteresis (docs/user-guide.md, "Contact line")
    model: hysteresis
    # the hold (pinning: hold), with which the study runs in docs/validation.md were made; the
    # wettability mechanism (the default since 2026-12-18) has not been run on these cases yet
    pinning: hold
    # receding angle: water on clean glass or oxidised silicon recedes at low angles, typically
    # 5-20 degrees (Deegan et al. 1997, Nature 389:827: on glass the line stays pinned almost to
    # dryness); 15 is taken here.  Advancing angle: a real drop pins when its angle has fallen to
    # the advancing one while it spreads; the window must hold this wall's own angle, 47 degrees
    # (isothermal, validate contact_angle) and about 40 on the heated wall (2D, superheat 0.2,
    # D = 6, dx = 0.25: a free hemisphere spread to 36-41 degrees before it receded), so 50
    # (water's own on glass is 30-40: below what this model's wall gives).
    receding_angle: 15
    advancing_angle: 50
numerics:
  long_range: {mode: variational, factor: 2.0}
particles:
  points: {count: 100, diameter: 0.25, seed: 0}
  rigid:                      # the study's 1 and 0.5 (4 and 2 spacings in 3D); 4 and 3 spacings here
    - {count: 2, diameter: 1.0}
    - {count: 2, diameter: 0.75}
  seed: 0
body:
  gravity: standard
run:
  t_end: 20.0   # a ceiling; stop_liquid_fraction ends the run: dry at t = 2.1 (superheat 0.3), 5.6 (0.2), 9.5 (hydrophobic); the superheat-0.1 drop slows to a stall, V/V0 0.28 at t = 15 (docs/user-guide.md)
  stop_liquid_fraction: 0.05
output:
  every_time: 0.05
