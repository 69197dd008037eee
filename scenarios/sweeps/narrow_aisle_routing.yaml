# narrow_aisle_routing: how many robots can one-cell aisles take, and does
# astar-reserve's space-time planning avoid the deadlocks that astar's
# wait-and-re-plan runs into? narrow_aisle.yaml with 8 to 32 robots, both
# routings, 3 seeds.
name: narrow_aisle_routing
description: narrow_aisle.yaml, robots.count 8-32 x astar, astar-reserve x seeds 1-3.
scenario: ../narrow_aisle.yaml
parameters:
  robots.count: {start: 8, stop: 32, step: 8}
policies:
  routing: [astar, astar-reserve]
seeds: [1, 2, 3]
