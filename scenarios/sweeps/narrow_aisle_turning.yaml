# narrow_aisle_turning: what does turning cost a fleet in one-cell aisles?
# narrow_aisle.yaml with robots.turn_s 0 (free turns), 1 and 2 seconds per
# 90 degrees, both routings (each plans with the turns: astar over
# (cell, heading) states, astar-reserve with the turn's ticks reserved),
# 5 seeds. docs/simulation.md gives the figures (measured with compare,
# --set robots.turn_s=...).
name: narrow_aisle_turning
description: narrow_aisle.yaml, robots.turn_s 0, 1, 2 x astar, astar-reserve x seeds 1-5.
scenario: ../narrow_aisle.yaml
parameters:
  robots.turn_s: [0, 1, 2]
policies:
  routing: [astar, astar-reserve]
seeds: [1, 2, 3, 4, 5]
