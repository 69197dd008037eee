# narrow_aisle: one-cell aisles between long back-to-back racks, one cross
# aisle, single-cell stations, and 24 robots kept busy by a backlog.
# Question: where do narrow aisles gridlock a fleet? With `astar` (wait and
# re-plan) robots meet head-on in the aisles and wait-for cycles (deadlocks)
# follow; compare `--routing astar-reserve`, which plans around the others in
# space and time, and sweep robots.count for the fleet the aisles can take.
# What does turning cost here? With --set robots.turn_s=1 (2), both routings
# planning with the turns, 5 replications: astar 362 -> 281 (244) orders/h,
# astar-reserve 397 -> 327 (287); docs/simulation.md has the intervals, and
# sweeps/narrow_aisle_turning.yaml runs that grid.
name: narrow_aisle
description: 41x21 floor of one-cell aisles, 24 robots, always 30 open orders; deadlocks happen.
seed: 5
duration_s: 1800
layout:
  generate:
    rack_rows: 6
    rack_blocks: 2
    rack_length: 14
    rack_depth: 2
    aisle_width: 1
    cross_aisle_width: 1
    front_width: 5
    outbound_stations: 2
    inbound_stations: 1
    station_cells: 1
  slot_capacity: 40
storage:
  skus: 200
robots:
  count: 24
orders:
  mode: backlog
  backlog:
    open_orders: 30
policies:
  routing: astar
