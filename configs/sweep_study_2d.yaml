# The study's 2D deposition sweep: three superheats on the hydrophilic wall and the hydrophobic
# wall at 0.1, each to the end of evaporation (the same cases as configs/*_2d.yaml).
#   pip install '.[sweep]' && coffeering sweep configs/sweep_study_2d.yaml --workers 2
name: study_2d
base: superheat_0.1_2d.yaml
grid:
  wall.superheat: [0.1, 0.2, 0.3]
cases:
  - name: hydrophobic_0.1
    # the hydrophobic wall and its contact line (configs/hydrophobic_0.1_2d.yaml: water on a
    # fluoropolymer recedes at about 95 degrees)
    set:
      wall.wettability: hydrophobic
      wall.contact_line.receding_angle: 95
      wall.contact_line.advancing_angle: 140
