# lifelong_robots: where does the lifelong capacity benchmark saturate?
# lifelong_wfi.yaml (the generated wfi_warehouse) with 32 to 192 robots,
# astar, astar-reserve and pibt, 3 seeds: goals reached per 256 steps, and the knee
# (the fleet beyond which more robots add less than 5%). astar-reserve at 192
# robots takes about 15 s a point.
name: lifelong_robots
description: lifelong_wfi.yaml, robots.count 32-192 x astar, astar-reserve, pibt x seeds 0-2.
scenario: ../lifelong_wfi.yaml
parameters:
  robots.count: {start: 32, stop: 192, step: 32}
policies:
  routing: [astar, astar-reserve, pibt]
seeds: [0, 1, 2]
