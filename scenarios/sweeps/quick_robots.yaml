# quick_robots: the bundled small sweep, 24 points in well under a minute on 2 cores.
# Question: on the small floor, how many robots are worth having, and does
# astar-reserve need fewer? robots.count 4, 8, 12, 16 x two routings x 3
# seeds, half a simulated hour each (orders arrive at 300 per hour).
#   warehouse-ops sweep scenarios/sweeps/quick_robots.yaml                  # local processes
#   warehouse-ops sweep scenarios/sweeps/quick_robots.yaml --executor ray   # the same on Ray
name: quick_robots
description: small.yaml, robots.count 4-16 x astar, astar-reserve x seeds 1-3; half an hour each.
scenario: ../small.yaml
duration_s: 1800
set:
  warmup_s: 300
parameters:
  robots.count: {start: 4, stop: 16, step: 4}
policies:
  routing: [astar, astar-reserve]
seeds: [1, 2, 3]
