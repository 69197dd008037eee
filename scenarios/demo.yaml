# demo: the default scenario of `make demo`.
# Question: on a small rack-and-aisle floor with a few robots and people,
# how do the routing and slotting policies compare? Small enough to run in seconds.
name: demo
description: Small generated warehouse, 8 robots, 2 humans, one simulated hour of B2C orders.
seed: 7
duration_s: 3600
layout:
  generate:
    rack_rows: 4
    rack_blocks: 3
    rack_length: 6
    front_width: 6
    homes: 8
    outbound_stations: 2
    inbound_stations: 1
  slot_capacity: 40
storage:
  initial_fill: 0.5
  skus: 120
  popularity: zipf
robots:
  count: 8
humans:
  count: 2
orders:
  outbound:
    rate_per_hour: 90
  inbound:
    rate_per_hour: 30
policies:
  routing: astar
  slotting: emptiest
