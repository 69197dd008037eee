# human_density: at what density of human pickers does the floor stop working?
# human_heavy.yaml with 0 to 12 pickers and 8 to 16 robots, 3 seeds: a
# two-parameter grid, so the report draws throughput as a heatmap besides the
# curves (safety stops and near misses too).
name: human_density
description: human_heavy.yaml, humans.count 0-12 x robots.count 8, 12, 16 x seeds 1-3.
scenario: ../human_heavy.yaml
parameters:
  humans.count: [0, 4, 8, 12]
  robots.count: [8, 12, 16]
seeds: [1, 2, 3]
